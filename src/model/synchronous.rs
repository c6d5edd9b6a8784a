//! Fixed-speed synchronous machine behind a transformer on a bus of known frequency
//! (model-spec §8.2 classical, §8.3 one-axis), with constant excitation and mechanical power or
//! torque held at its initial value (governor frozen). The synchronous condenser is a mode of
//! this machine (model-spec §17.3): P₀ = 0, no prime mover (P_m ≡ 0), its τ_m plus any flywheel.
//!
//! States: δ (rotor angle against the bus voltage phasor, rad), ν (rotor speed, pu) and, for the
//! one-axis model, E'_q (pu). Damping is asynchronous power D·(ν − ν_g)·ν referenced to the
//! grid speed, part of P_e so that the energy balance closes. Per unit on the unit's power base.

use super::rotor;
use crate::config::unit::{MachineModel, MachineSection, Mechanical};
use inertia_metrics::channels as ch;

/// Parameters on the unit's power base, derived from the unit file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyncParams {
    pub model: MachineModel,
    pub mechanical: Mechanical,
    pub tau_m_s: f64,
    /// Electrical base angular speed 2π·f₀, rad/s.
    pub omega0: f64,
    /// X'_d + x_e: the classical model's transient reactance to the bus.
    pub x_transient: f64,
    /// X_d + x_e and X_q + x_e (one-axis).
    pub x_d: f64,
    pub x_q: f64,
    pub t_d0_s: f64,
    pub bus_voltage: f64,
    pub p0: f64,
    pub q0: f64,
    /// A synchronous condenser: no prime mover, P_m = 0 (model-spec §17.3).
    pub condenser: bool,
}

impl SyncParams {
    /// Converts the machine section (reactances on `rating_mva`) to the power base.
    pub fn from_section(m: &MachineSection, rated_mw: f64, nominal_hz: f64, tau_m_s: f64, p0_mw: f64) -> Self {
        let to_base = rated_mw / m.rating_mva.unwrap_or(rated_mw);
        let x_e = (m.transformer_x_pu + m.x_grid_pu) * to_base;
        Self {
            model: m.model,
            mechanical: m.mechanical,
            tau_m_s,
            omega0: 2.0 * std::f64::consts::PI * nominal_hz,
            x_transient: m.x_d_transient_pu * to_base + x_e,
            x_d: m.x_d_pu * to_base + x_e,
            x_q: m.x_q_pu * to_base + x_e,
            t_d0_s: m.t_d0_transient_s,
            bus_voltage: m.bus_voltage_pu,
            p0: p0_mw / rated_mw,
            q0: m.initial_reactive_mvar / rated_mw,
            condenser: false,
        }
    }

    /// The same machine behind `x_pu` more reactance to the bus (a grid of finite strength,
    /// X_g = 1/SCR on the power base), in series with the transformer and `x_grid_pu`.
    #[must_use]
    pub fn with_series_reactance(mut self, x_pu: f64) -> Self {
        self.x_transient += x_pu;
        self.x_d += x_pu;
        self.x_q += x_pu;
        self
    }
}

/// The machine with its steady-state operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct SyncMachine {
    p: SyncParams,
    /// Classical: |E'|; one-axis: E_fd (both held constant).
    excitation: f64,
    delta0: f64,
    eq0: f64,
    /// Damping coefficient D, pu power per pu slip.
    damping: f64,
    p_mech0: f64,
    /// Rotor speed of the steady state, pu: the grid speed at the start of the run.
    nu0: f64,
    /// Synchronising coefficient ∂P_e/∂δ at the operating point (K_s or K_1).
    k_sync: f64,
    /// The classical model's peak power |E'|·V/X, so that an evaluation multiplies the sine by
    /// one factor: the same bits as `|E'| * V / X * sin δ`, which is evaluated left to right.
    p_peak: f64,
    /// The shaft's mechanical power, decided once from `condenser` and `mechanical` (and updated
    /// with the speed it refers to): an evaluation no longer tests both.
    shaft: Shaft,
}

/// The prime mover as an evaluation sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shaft {
    /// A constant power: the dispatch's (governor frozen), or none for a condenser.
    Power(f64),
    /// A constant torque: the power `p_mech0 · ν / ν₀` (in that order, for the bits).
    Torque { p_mech0: f64, nu0: f64 },
}

/// State indices.
pub const DELTA: usize = 0;
pub const NU: usize = 1;
pub const EQ: usize = 2;

impl SyncMachine {
    /// Steady-state initialisation of model-spec §10.4. `damping` is either a ratio of the
    /// electromechanical mode (`Ok`) or a coefficient (`Err`).
    pub fn new(p: SyncParams, damping: Damping) -> Self {
        let v = p.bus_voltage;
        // Stator current phasor I = conj(S / V) with V on the real axis.
        let (i_re, i_im) = (p.p0 / v, -p.q0 / v);
        let (excitation, delta0, eq0, k_sync) = match p.model {
            MachineModel::Classical => {
                // E' = V + jX·I
                let (e_re, e_im) = (v - p.x_transient * i_im, p.x_transient * i_re);
                let e = e_re.hypot(e_im);
                let d0 = e_im.atan2(e_re);
                (e, d0, e, e * v * d0.cos() / p.x_transient)
            }
            MachineModel::OneAxis => {
                let (eq_re, eq_im) = (v - p.x_q * i_im, p.x_q * i_re);
                let d0 = eq_im.atan2(eq_re);
                let phi = i_im.atan2(i_re);
                let i_mag = i_re.hypot(i_im);
                let i_d = i_mag * (d0 - phi).sin();
                let eq0 = v * d0.cos() + p.x_transient * i_d;
                let e_fd = eq0 + (p.x_d - p.x_transient) * i_d;
                let k1 =
                    eq0 * v / p.x_transient * d0.cos() + v * v * (1.0 / p.x_q - 1.0 / p.x_transient) * (2.0 * d0).cos();
                (e_fd, d0, eq0, k1)
            }
        };
        let p_peak = excitation * v / p.x_transient;
        let mut m = Self {
            p,
            excitation,
            delta0,
            eq0,
            damping: 0.0,
            p_mech0: 0.0,
            nu0: 1.0,
            k_sync,
            p_peak,
            shaft: Shaft::Power(0.0),
        };
        m.damping = match damping {
            Damping::Ratio(zeta) => 2.0 * zeta * m.natural_frequency_rad_s() * p.tau_m_s,
            Damping::Coefficient(d) => d,
        };
        m.p_mech0 = m.synchronous_power(&m.initial_state());
        m.shaft = m.shaft();
        m
    }

    /// The prime mover of the parameters, the dispatch's power and the steady speed.
    fn shaft(&self) -> Shaft {
        match (self.p.condenser, self.p.mechanical) {
            (true, _) => Shaft::Power(0.0),
            (false, Mechanical::ConstantPower) => Shaft::Power(self.p_mech0),
            (false, Mechanical::ConstantTorque) => Shaft::Torque { p_mech0: self.p_mech0, nu0: self.nu0 },
        }
    }

    pub fn dim(&self) -> usize {
        match self.p.model {
            MachineModel::Classical => 2,
            MachineModel::OneAxis => 3,
        }
    }

    /// The same machine in steady state on a grid that runs at `nu_g0` (pu) when the run starts:
    /// the rotor turns with the grid, the angle and the power are those of the dispatch, and a
    /// constant-torque prime mover holds the torque of that speed.
    #[must_use]
    pub fn at_grid_speed(mut self, nu_g0: f64) -> Self {
        self.nu0 = nu_g0;
        self.shaft = self.shaft();
        self
    }

    pub fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![self.delta0, self.nu0];
        if self.p.model == MachineModel::OneAxis {
            x.push(self.eq0);
        }
        x
    }

    /// Undamped natural frequency of the electromechanical mode, √(ω₀K/τ_m), rad/s.
    pub fn natural_frequency_rad_s(&self) -> f64 {
        (self.p.omega0 * self.k_sync / self.p.tau_m_s).sqrt()
    }

    /// Damping ratio of the electromechanical mode, D/(2τ_m ω_n).
    pub fn damping_ratio(&self) -> f64 {
        self.damping / (2.0 * self.p.tau_m_s * self.natural_frequency_rad_s())
    }

    pub fn damping_coefficient(&self) -> f64 {
        self.damping
    }

    /// d-axis stator current (one-axis model).
    fn i_d(&self, x: &[f64]) -> f64 {
        (x[EQ] - self.p.bus_voltage * x[DELTA].cos()) / self.p.x_transient
    }

    /// Electrical power without the damping term.
    pub fn synchronous_power(&self, x: &[f64]) -> f64 {
        match self.p.model {
            MachineModel::Classical => self.p_peak * x[DELTA].sin(),
            MachineModel::OneAxis => {
                // Loaded here only: the classical evaluation does not keep it across the sine.
                let v = self.p.bus_voltage;
                let (vd, vq) = (v * x[DELTA].sin(), v * x[DELTA].cos());
                vd * self.i_d(x) + vq * vd / self.p.x_q
            }
        }
    }

    /// Asynchronous (damper) power D·(ν − ν_g)·ν.
    pub fn damping_power(&self, x: &[f64], nu_g: f64) -> f64 {
        self.damping * (x[NU] - nu_g) * x[NU]
    }

    /// Electrical power delivered to the bus, pu.
    pub fn electrical_power(&self, x: &[f64], nu_g: f64) -> f64 {
        self.synchronous_power(x) + self.damping_power(x, nu_g)
    }

    /// Mechanical power on the shaft, pu.
    pub fn mechanical_power(&self, x: &[f64]) -> f64 {
        match self.shaft {
            Shaft::Power(p) => p,
            Shaft::Torque { p_mech0, nu0 } => p_mech0 * x[NU] / nu0,
        }
    }

    pub fn derivatives(&self, x: &[f64], nu_g: f64, dx: &mut [f64]) {
        dx[DELTA] = self.p.omega0 * (x[NU] - nu_g);
        dx[NU] = rotor::acceleration(self.p.tau_m_s, x[NU], self.mechanical_power(x), self.electrical_power(x, nu_g));
        if self.p.model == MachineModel::OneAxis {
            dx[EQ] = (self.excitation - x[EQ] - (self.p.x_d - self.p.x_transient) * self.i_d(x)) / self.p.t_d0_s;
        }
    }

    pub fn params(&self) -> &SyncParams {
        &self.p
    }
}

impl super::BusUnit for SyncMachine {
    fn dim(&self) -> usize {
        SyncMachine::dim(self)
    }

    fn initial_state(&self) -> Vec<f64> {
        SyncMachine::initial_state(self)
    }

    fn derivatives(&self, _t: f64, x: &[f64], nu_g: f64, dx: &mut [f64]) {
        SyncMachine::derivatives(self, x, nu_g, dx);
    }

    /// One sine per evaluation: the electrical power of the swing equation is the one recorded.
    #[inline]
    fn derivatives_recorded(
        &self,
        _t: f64,
        x: &[f64],
        nu_g: f64,
        dx: &mut [f64],
        bases: super::Bases,
        extra: &mut [f64],
    ) -> f64 {
        // One bounds check for δ and ν (the sine's argument would check δ's alone first).
        let &[_, _, ..] = x else { panic!("the machine's state holds δ and ν") };
        // The sine first: little is live across its call.
        let p_sync = self.synchronous_power(x);
        let p_m = self.mechanical_power(x);
        let p_damp = self.damping_power(x, nu_g);
        let p_e = p_sync + p_damp;
        // Written a slice at a time: one bounds check each.
        dx[..2]
            .copy_from_slice(&[self.p.omega0 * (x[NU] - nu_g), rotor::acceleration(self.p.tau_m_s, x[NU], p_m, p_e)]);
        let pb = bases.power_mw;
        extra[..4].copy_from_slice(&[
            x[DELTA].to_degrees(),
            p_m * pb,
            p_damp * pb,
            rotor::kinetic_energy_pu_s(self.p.tau_m_s, x[NU]) * pb,
        ]);
        if self.p.model == MachineModel::OneAxis {
            dx[EQ] = (self.excitation - x[EQ] - (self.p.x_d - self.p.x_transient) * self.i_d(x)) / self.p.t_d0_s;
            extra[4] = x[EQ];
        }
        p_e
    }

    /// No clamp and no discrete state: the machine has no post-step hook.
    fn hook_active(&self) -> bool {
        false
    }

    fn electrical_power_pu(&self, _t: f64, x: &[f64], nu_g: f64) -> f64 {
        self.electrical_power(x, nu_g)
    }

    fn speed_pu(&self, x: &[f64]) -> f64 {
        x[NU]
    }

    fn channel_names(&self) -> Vec<&'static str> {
        let mut names = vec![ch::ROTOR_ANGLE_DEG, ch::MECH_POWER_MW, ch::DAMPING_POWER_MW, ch::KINETIC_ENERGY_MJ];
        if self.p.model == MachineModel::OneAxis {
            names.push(ch::EQ_TRANSIENT_PU);
        }
        names
    }

    fn record(&self, _t: f64, x: &[f64], nu_g: f64, bases: super::Bases, extra: &mut [f64]) {
        let pb = bases.power_mw;
        extra[0] = x[DELTA].to_degrees();
        extra[1] = self.mechanical_power(x) * pb;
        extra[2] = self.damping_power(x, nu_g) * pb;
        extra[3] = rotor::kinetic_energy_pu_s(self.p.tau_m_s, x[NU]) * pb;
        if self.p.model == MachineModel::OneAxis {
            extra[4] = x[EQ];
        }
    }

    fn natural_frequency_hz(&self) -> Option<f64> {
        Some(self.natural_frequency_rad_s() / (2.0 * std::f64::consts::PI))
    }

    fn state_name(&self, i: usize) -> String {
        ["the rotor angle δ", "the rotor speed ν", "the transient EMF E'q"][i.min(2)].to_owned()
    }
}

/// How damping is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    Ratio(f64),
    Coefficient(f64),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frades(model: MachineModel) -> SyncMachine {
        let section = MachineSection { model, rating_mva: Some(420.0), ..MachineSection::default() };
        SyncMachine::new(SyncParams::from_section(&section, 400.0, 50.0, 7.9, 280.0), Damping::Ratio(0.2))
    }

    #[test]
    fn classical_operating_point_and_mode_match_model_spec() {
        let m = frades(MachineModel::Classical);
        // X-Val: model-spec §8.2: X = 0.400, K_s = 2.5, f_n = 1.59 Hz, D = 31.5.
        assert!((m.params().x_transient - 0.4).abs() < 1e-12);
        assert!((m.k_sync - 2.5).abs() < 1e-12);
        assert!((m.natural_frequency_rad_s() / (2.0 * std::f64::consts::PI) - 1.587).abs() < 1e-3);
        assert!((m.damping_coefficient() - 31.5).abs() < 0.05);
    }

    #[test]
    fn one_axis_operating_point_matches_model_spec() {
        let m = frades(MachineModel::OneAxis);
        // X-Val: model-spec §10.4: δ₀ = 27.2°, E_fd = 1.231, K_1 = 1.60; §8.4: f_n = 1.270 Hz.
        assert!((m.delta0.to_degrees() - 27.2).abs() < 0.05, "{}", m.delta0.to_degrees());
        assert!((m.excitation - 1.231).abs() < 1e-3, "{}", m.excitation);
        assert!((m.k_sync - 1.60).abs() < 0.005, "{}", m.k_sync);
        assert!((m.natural_frequency_rad_s() / (2.0 * std::f64::consts::PI) - 1.270).abs() < 2e-3);
    }

    #[test]
    fn an_off_nominal_grid_start_is_steady_for_both_mechanical_options() {
        for mechanical in [Mechanical::ConstantPower, Mechanical::ConstantTorque] {
            for model in [MachineModel::Classical, MachineModel::OneAxis] {
                let section =
                    MachineSection { model, mechanical, rating_mva: Some(420.0), ..MachineSection::default() };
                let m =
                    SyncMachine::new(SyncParams::from_section(&section, 400.0, 60.0, 7.9, 280.0), Damping::Ratio(0.2))
                        .at_grid_speed(0.99);
                let x = m.initial_state();
                assert_eq!(x[NU], 0.99);
                let mut dx = vec![0.0; m.dim()];
                m.derivatives(&x, 0.99, &mut dx);
                assert!(dx.iter().all(|d| d.abs() < 1e-12), "{model:?} {mechanical:?}: {dx:?}");
                assert!((m.electrical_power(&x, 0.99) - 0.7).abs() < 1e-12);
            }
        }
    }

    /// The precomputed peak power and shaft give the bits of the formulas they replace, for
    /// every kind of shaft, with and without the condenser, at states off the operating point.
    #[test]
    fn the_precomputed_powers_are_the_formulas_to_the_bit() {
        for condenser in [false, true] {
            for mechanical in [Mechanical::ConstantPower, Mechanical::ConstantTorque] {
                let section = MachineSection {
                    model: MachineModel::Classical,
                    mechanical,
                    rating_mva: Some(420.0),
                    ..MachineSection::default()
                };
                let mut p = SyncParams::from_section(&section, 400.0, 50.0, 7.9, 280.0);
                p.condenser = condenser;
                let m = SyncMachine::new(p, Damping::Ratio(0.2)).at_grid_speed(0.996);
                for k in 0..50 {
                    let x = [0.03 * f64::from(k) - 0.4, 0.99 + 0.0007 * f64::from(k)];
                    let sync = m.excitation * m.p.bus_voltage / m.p.x_transient * x[DELTA].sin();
                    assert_eq!(m.synchronous_power(&x).to_bits(), sync.to_bits());
                    let mech = match (condenser, mechanical) {
                        (true, _) => 0.0,
                        (false, Mechanical::ConstantPower) => m.p_mech0,
                        (false, Mechanical::ConstantTorque) => m.p_mech0 * x[NU] / m.nu0,
                    };
                    assert_eq!(m.mechanical_power(&x).to_bits(), mech.to_bits(), "{condenser} {mechanical:?}");
                }
            }
        }
    }

    #[test]
    fn both_models_start_in_steady_state_at_the_dispatch() {
        for model in [MachineModel::Classical, MachineModel::OneAxis] {
            let m = frades(model);
            let x = m.initial_state();
            let mut dx = vec![0.0; m.dim()];
            m.derivatives(&x, 1.0, &mut dx);
            assert!(dx.iter().all(|d| d.abs() < 1e-9), "{model:?}: {dx:?}");
            assert!((m.electrical_power(&x, 1.0) - 0.7).abs() < 1e-12);
        }
    }
}
