//! Doubly-fed induction machine as a power-controlled source (model-spec §6, RMS reduced order).
//!
//! The rotor-side converter closes its current loops in tens of milliseconds, so for
//! electromechanical studies the machine is a first-order lag from the power command to the
//! electrical power P_e, with torque T_e = P_e/ν on the rotor. The command is the dispatch plus
//! the grid-support power, faded out by the speed-margin soft limiter k_ν near the speed limits,
//! and clamped to the converter's power range. Both limiters are plain functions evaluated
//! identically in every RK stage.
//!
//! What this file does not do: the 5th-order dq machine model, reactive power, tripping.

/// Converter and speed-band data of one machine, per unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Converter {
    pub tau_c_s: f64,
    pub p_min: f64,
    pub p_max: f64,
    pub soft_limiter: bool,
    /// Steady and transient speed bands, pu of the speed base.
    pub nu_min_ss: f64,
    pub nu_max_ss: f64,
    pub nu_min_tr: f64,
    pub nu_max_tr: f64,
    /// 1/τ_c and the reciprocal widths of the fade-out bands, computed once by
    /// [`Converter::new`] (the right-hand side multiplies instead of dividing).
    rate_per_s: f64,
    fade_down: f64,
    fade_up: f64,
}

/// The converter's power command and the limiter states that produced it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub p_cmd: f64,
    pub k_nu: f64,
    /// The command hit the converter's power range.
    pub clipped: bool,
}

impl Converter {
    /// A converter with lag τ_c, power range [p_min, p_max] and the steady and transient speed
    /// bands `[ν_min,ss, ν_max,ss]`, `[ν_min,tr, ν_max,tr]`, pu.
    pub fn new(tau_c_s: f64, power_range: [f64; 2], soft_limiter: bool, steady: [f64; 2], transient: [f64; 2]) -> Self {
        Self {
            tau_c_s,
            p_min: power_range[0],
            p_max: power_range[1],
            soft_limiter,
            nu_min_ss: steady[0],
            nu_max_ss: steady[1],
            nu_min_tr: transient[0],
            nu_max_tr: transient[1],
            rate_per_s: 1.0 / tau_c_s,
            fade_down: 1.0 / (steady[0] - transient[0]),
            fade_up: 1.0 / (transient[1] - steady[1]),
        }
    }

    /// Speed-margin soft limiter (model-spec §6): full support inside the steady band, linear
    /// fade-out to zero at the transient limit, in the direction the support drives the rotor.
    #[inline]
    pub fn k_nu(&self, nu: f64, dp_aux: f64) -> f64 {
        if !self.soft_limiter {
            return 1.0;
        }
        if dp_aux > 0.0 {
            ((nu - self.nu_min_tr) * self.fade_down).clamp(0.0, 1.0)
        } else if dp_aux < 0.0 {
            ((self.nu_max_tr - nu) * self.fade_up).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// P_cmd = clamp(P_0 + k_ν·ΔP_aux, P_min, P_max), eq. (10).
    #[inline]
    pub fn command(&self, p0: f64, dp_aux: f64, nu: f64) -> Command {
        let k_nu = self.k_nu(nu, dp_aux);
        let wanted = p0 + k_nu * dp_aux;
        let p_cmd = wanted.clamp(self.p_min, self.p_max);
        Command { p_cmd, k_nu, clipped: p_cmd != wanted }
    }

    /// dP_e/dt.
    #[inline]
    pub fn rate(&self, p_cmd: f64, p_e: f64) -> f64 {
        (p_cmd - p_e) * self.rate_per_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frades() -> Converter {
        // model-spec §6: 350–381 rpm steady, 340–391 rpm transient, on 375 rpm.
        Converter::new(0.02, [0.0, 1.05], true, [350.0 / 375.0, 381.0 / 375.0], [340.0 / 375.0, 391.0 / 375.0])
    }

    #[test]
    fn soft_limiter_fades_support_between_the_bands() {
        let c = frades();
        assert_eq!(c.k_nu(365.0 / 375.0, 0.3), 1.0);
        assert!((c.k_nu(345.0 / 375.0, 0.3) - 0.5).abs() < 1e-12);
        assert_eq!(c.k_nu(339.0 / 375.0, 0.3), 0.0);
        // Absorbing at low speed accelerates the rotor: no fade.
        assert_eq!(c.k_nu(345.0 / 375.0, -0.3), 1.0);
        assert!((c.k_nu(386.0 / 375.0, -0.3) - 0.5).abs() < 1e-12);
        let off = Converter { soft_limiter: false, ..c };
        assert_eq!(off.k_nu(339.0 / 375.0, 0.3), 1.0);
    }

    #[test]
    fn command_clips_at_the_power_range() {
        // X-Val: model-spec V3 saturation test: P_0 = 0.8 pu plus 0.32 pu clips at 1.05 pu.
        let cmd = frades().command(0.8, 0.32, 0.97);
        assert!(cmd.clipped && cmd.p_cmd == 1.05);
        assert!(!frades().command(0.7, 0.32, 0.97).clipped);
    }
}
