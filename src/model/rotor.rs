//! The rotor: swing equation in power form and kinetic energy (model-spec §1.3), shared by
//! every machine model so that energy bookkeeping is identical everywhere.

/// dν/dt from τ_m·ν·dν/dt = P_m − P_e (all per unit on the unit's power base).
///
/// As the power difference times 1/(τ_m·ν), not divided by τ_m·ν: the electrical power is the
/// last input of an evaluation to be ready (after the machine's sine, or a network's solution),
/// and the state's next step waits on this result. A division there (13 to 20 cycles of latency)
/// stood on that chain at every evaluation; the reciprocal is taken while the power is still being
/// computed, and only a multiplication follows it. For a normal τ_m·ν the result differs from
/// the quotient by at most an ulp (two roundings instead of one); README, Performance, has what
/// it saved and how far the scores moved.
#[inline]
pub fn acceleration(tau_m_s: f64, nu: f64, p_mech: f64, p_elec: f64) -> f64 {
    (p_mech - p_elec) * (1.0 / (tau_m_s * nu))
}

/// Kinetic energy ½·τ_m·ν², per unit on the power base (multiply by P_b in MW for MJ).
#[inline]
pub fn kinetic_energy_pu_s(tau_m_s: f64, nu: f64) -> f64 {
    0.5 * tau_m_s * nu * nu
}
