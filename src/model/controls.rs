//! Grid-support controller of a variable-speed unit (model-spec §7, the paper's Fig. 6): the
//! branches that add to the converter's power set-point.
//!
//! * synthetic inertia ΔP_SI = −K_d·s/(1 + τ_d·s)·u, realised with a filter state x_d — never a
//!   numerical derivative (eq. 11);
//! * FCR: droop with deadband, capacity clamp and first-order lag (eq. 12);
//! * FFR: a state machine ARMED → RAMP_UP → HOLD → RAMP_DOWN → LOCKOUT → ARMED. Its only
//!   discrete event, the trigger, is evaluated once per completed step; the ramps are analytic
//!   in the time since the trigger, so every RK stage sees the same function of time;
//! * aFRR: a rate-limited set-point ramp, analytic in time.
//!
//! u = Δf_pu (measured grid speed minus 1). All powers per unit of the unit's rating.

use crate::config::variable_speed::{AfrrSection, FcrSection, FfrSection};

/// Synthetic inertia, eq. (11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticInertia {
    pub kd_s: f64,
    pub tau_d_s: f64,
    /// 1/τ_d, computed once (the right-hand side multiplies instead of dividing).
    per_s: f64,
}

impl SyntheticInertia {
    pub fn new(kd_s: f64, tau_d_s: f64) -> Self {
        Self { kd_s, tau_d_s, per_s: 1.0 / tau_d_s }
    }

    /// ΔP_SI at input u and filter state x_d.
    #[inline]
    pub fn power(&self, u: f64, x_d: f64) -> f64 {
        -self.kd_s * self.rate(u, x_d)
    }

    /// dx_d/dt.
    #[inline]
    pub fn rate(&self, u: f64, x_d: f64) -> f64 {
        (u - x_d) * self.per_s
    }
}

/// FCR branch, eq. (12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fcr {
    pub enabled: bool,
    pub droop: f64,
    pub tau_s: f64,
    /// Capacity R_FCR, pu.
    pub capacity: f64,
    pub clamp: bool,
    /// Deadband, pu frequency.
    pub deadband: f64,
    /// 1/droop and 1/τ, computed once by [`Fcr::new`].
    gain: f64,
    per_s: f64,
}

impl Fcr {
    pub fn new(s: &FcrSection, rated_mw: f64, nominal_hz: f64) -> Self {
        Self {
            enabled: s.enabled,
            droop: s.droop,
            tau_s: s.tau_s,
            capacity: s.capacity_mw.map_or(0.1, |c| c / rated_mw),
            clamp: s.clamp,
            deadband: s.deadband_hz / nominal_hz,
            gain: 1.0 / s.droop,
            per_s: 1.0 / s.tau_s,
        }
    }

    /// Droop demand before the lag, and whether the capacity clamp binds.
    #[inline]
    pub fn demand(&self, u: f64) -> (f64, bool) {
        let excess = if u > self.deadband {
            u - self.deadband
        } else if u < -self.deadband {
            u + self.deadband
        } else {
            0.0
        };
        let raw = -excess * self.gain;
        if self.clamp && raw.abs() > self.capacity {
            (raw.clamp(-self.capacity, self.capacity), true)
        } else {
            (raw, false)
        }
    }

    /// dx_P/dt (0 when the branch is off).
    #[inline]
    pub fn rate(&self, u: f64, x_p: f64) -> f64 {
        if self.enabled {
            (self.demand(u).0 - x_p) * self.per_s
        } else {
            0.0
        }
    }
}

/// The FFR state machine's modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FfrMode {
    Armed,
    RampUp,
    Hold,
    RampDown,
    Lockout,
}

/// FFR branch: parameters and the trigger time (the machine's only discrete state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ffr {
    pub enabled: bool,
    /// Trigger threshold on u, pu (negative).
    pub threshold: f64,
    pub activation_s: f64,
    pub support_s: f64,
    /// Support power, pu.
    pub power: f64,
    /// Ramp-down rate, pu/s.
    pub ramp_down: f64,
    pub lockout_s: f64,
    /// Time of the last trigger, while not re-armed.
    triggered_at: Option<f64>,
    /// Whether the frequency has been above the trigger level since the start: a run that
    /// starts beyond the trigger (a steady off-nominal start) does not fire at once.
    armed: bool,
}

impl Ffr {
    pub fn new(s: &FfrSection, rated_mw: f64, nominal_hz: f64) -> Self {
        let power = s.power_mw.map_or(0.1, |p| p / rated_mw);
        Self {
            enabled: s.enabled,
            threshold: s.trigger_deviation_hz / nominal_hz,
            activation_s: s.activation_s,
            support_s: s.support_s,
            power,
            ramp_down: s.ramp_down_mw_per_s.map_or(0.2 * power, |r| r / rated_mw),
            lockout_s: s.lockout_s,
            triggered_at: None,
            armed: true,
        }
    }

    /// The branch at the start of a run whose measured deviation is `u0`: armed when `u0` is
    /// above the trigger level, otherwise armed once the frequency has come back above it.
    #[must_use]
    pub fn starting_at(mut self, u0: f64) -> Self {
        self.armed = u0 >= self.threshold;
        self
    }

    fn ramp_down_s(&self) -> f64 {
        self.power / self.ramp_down
    }

    /// Mode at time t.
    pub fn mode(&self, t: f64) -> FfrMode {
        let Some(t0) = self.triggered_at else { return FfrMode::Armed };
        let tau = t - t0;
        if tau < self.activation_s {
            FfrMode::RampUp
        } else if tau < self.activation_s + self.support_s {
            FfrMode::Hold
        } else if tau < self.activation_s + self.support_s + self.ramp_down_s() {
            FfrMode::RampDown
        } else {
            FfrMode::Lockout
        }
    }

    /// ΔP_FFR at time t, pu.
    #[inline]
    pub fn power(&self, t: f64) -> f64 {
        let Some(t0) = self.triggered_at else { return 0.0 };
        let tau = t - t0;
        if tau <= 0.0 {
            0.0
        } else if tau < self.activation_s {
            self.power * tau / self.activation_s
        } else if tau < self.activation_s + self.support_s {
            self.power
        } else {
            (self.power - self.ramp_down * (tau - self.activation_s - self.support_s)).max(0.0)
        }
    }

    /// A fingerprint of the trigger's state (armed, the time it fired), for the integrator.
    pub fn discrete_state(&self) -> u64 {
        self.triggered_at.map_or(0, f64::to_bits) ^ u64::from(self.armed)
    }

    /// Discrete transitions after a completed step at time t with measured deviation u.
    pub fn after_step(&mut self, t: f64, u: f64) {
        if !self.enabled {
            return;
        }
        if !self.armed {
            self.armed = u >= self.threshold;
            return;
        }
        match self.triggered_at {
            None if u < self.threshold => self.triggered_at = Some(t),
            Some(t0) if t - t0 >= self.activation_s + self.support_s + self.ramp_down_s() + self.lockout_s => {
                self.triggered_at = None;
                if u < self.threshold {
                    self.triggered_at = Some(t);
                }
            }
            _ => {}
        }
    }
}

/// aFRR set-point change, a ramp from `start_s` over `full_activation_s` (model-spec §7.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Afrr {
    pub enabled: bool,
    pub start_s: f64,
    /// Set-point change, pu.
    pub change: f64,
    pub full_activation_s: f64,
}

impl Afrr {
    pub fn new(s: &AfrrSection, rated_mw: f64) -> Self {
        Self {
            enabled: s.enabled,
            start_s: s.start_s,
            change: s.change_mw / rated_mw,
            full_activation_s: s.full_activation_s,
        }
    }

    /// ΔP_aFRR at time t, pu.
    #[inline]
    pub fn setpoint_change(&self, t: f64) -> f64 {
        if self.enabled && t > self.start_s {
            self.change * ((t - self.start_s) / self.full_activation_s).min(1.0)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_inertia_plateau_is_kd_times_rocof() {
        // X-Val: model-spec §7.1: for a ramp of r Hz/s the plateau is K_d·r/f₀ pu, reached with
        // the filter's lag τ_d. The filter state is integrated here (RK4, 1 ms) through a ramp
        // u = −ρt from rest: after 10 τ_d the output is within e⁻¹⁰ of the plateau, and after
        // one τ_d it is 1 − e⁻¹ of it.
        let si = SyntheticInertia::new(8.0, 0.1);
        let rho = 2.0 / 50.0;
        let (dt, mut x_d) = (1e-3, 0.0);
        let u = |t: f64| -rho * t;
        let mut at = Vec::new();
        for k in 0..1000 {
            let t = f64::from(k) * dt;
            let k1 = si.rate(u(t), x_d);
            let k2 = si.rate(u(t + dt / 2.0), x_d + dt / 2.0 * k1);
            let k3 = si.rate(u(t + dt / 2.0), x_d + dt / 2.0 * k2);
            let k4 = si.rate(u(t + dt), x_d + dt * k3);
            x_d += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            at.push(si.power(u(t + dt), x_d));
        }
        let plateau = 8.0 * rho;
        assert!((at[999] - plateau).abs() < 1e-4 * plateau, "{} vs {plateau}", at[999]);
        assert!((at[99] / plateau - (1.0 - (-1.0_f64).exp())).abs() < 1e-6, "{}", at[99] / plateau);
    }

    #[test]
    fn fcr_clamps_at_capacity_and_respects_the_deadband() {
        let fcr = Fcr::new(&FcrSection { enabled: true, ..FcrSection::default() }, 400.0, 50.0);
        assert_eq!(fcr.demand(-0.005 / 50.0), (0.0, false));
        let (d, clamped) = fcr.demand(-2.0 / 50.0);
        assert!(clamped && (d - 0.1).abs() < 1e-12);
        let open = Fcr { clamp: false, deadband: 0.0, ..fcr };
        // A 2 Hz dip asks 1 pu from a 4 % droop (model-spec §7.2).
        assert!((open.demand(-2.0 / 50.0).0 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ffr_runs_its_state_machine_once_then_locks_out() {
        let mut ffr = Ffr::new(&FfrSection { enabled: true, ..FfrSection::default() }, 400.0, 50.0);
        ffr.after_step(1.0, -0.1 / 50.0);
        assert_eq!(ffr.mode(1.5), FfrMode::Armed);
        ffr.after_step(2.0, -0.4 / 50.0);
        assert_eq!(ffr.mode(2.5), FfrMode::RampUp);
        assert!((ffr.power(2.65) - 0.05).abs() < 1e-12);
        assert_eq!(ffr.mode(5.0), FfrMode::Hold);
        assert!((ffr.power(5.0) - 0.1).abs() < 1e-12);
        // Ramp-down at 0.2·P per s: 5 s long.
        assert_eq!(ffr.mode(2.0 + 1.3 + 5.0 + 2.5), FfrMode::RampDown);
        assert!((ffr.power(2.0 + 1.3 + 5.0 + 2.5) - 0.05).abs() < 1e-12);
        assert_eq!(ffr.mode(20.0), FfrMode::Lockout);
        ffr.after_step(20.0, -0.4 / 50.0);
        assert_eq!(ffr.mode(20.0), FfrMode::Lockout, "no re-trigger during lockout");
        assert_eq!(ffr.power(20.0), 0.0);
    }

    #[test]
    fn ffr_started_beyond_its_trigger_waits_for_the_frequency_to_come_back() {
        // Default trigger −0.2 Hz; a steady start at 49.5 Hz is beyond it and must not fire.
        let mut ffr =
            Ffr::new(&FfrSection { enabled: true, ..FfrSection::default() }, 400.0, 50.0).starting_at(-0.5 / 50.0);
        ffr.after_step(0.1, -0.5 / 50.0);
        assert_eq!(ffr.mode(0.2), FfrMode::Armed);
        assert_eq!(ffr.power(0.2), 0.0);
        ffr.after_step(1.0, 0.0);
        ffr.after_step(2.0, -0.4 / 50.0);
        assert_eq!(ffr.mode(2.5), FfrMode::RampUp, "a crossing after the return fires it");
    }

    #[test]
    fn afrr_ramps_to_its_change() {
        let a =
            Afrr::new(&AfrrSection { enabled: true, start_s: 1.0, change_mw: 40.0, full_activation_s: 300.0 }, 400.0);
        assert_eq!(a.setpoint_change(0.5), 0.0);
        assert!((a.setpoint_change(151.0) - 0.05).abs() < 1e-12);
        assert!((a.setpoint_change(1000.0) - 0.1).abs() < 1e-12);
    }
}
