//! The rotor: swing equation in power form and kinetic energy (model-spec §1.3), shared by
//! every machine model so that energy bookkeeping is identical everywhere.

/// dν/dt from τ_m·ν·dν/dt = P_m − P_e (all per unit on the unit's power base).
#[inline]
pub fn acceleration(tau_m_s: f64, nu: f64, p_mech: f64, p_elec: f64) -> f64 {
    (p_mech - p_elec) / (tau_m_s * nu)
}

/// Kinetic energy ½·τ_m·ν², per unit on the power base (multiply by P_b in MW for MJ).
#[inline]
pub fn kinetic_energy_pu_s(tau_m_s: f64, nu: f64) -> f64 {
    0.5 * tau_m_s * nu * nu
}
