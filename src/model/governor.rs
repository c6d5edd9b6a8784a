//! Speed governor on the guide vanes (model-spec §5.1, control strategy 2: the converter
//! controls power, the governor controls speed; pump mode §5.2).
//!
//! PI with conditional integration (the integrator freezes while the reference is clamped and
//! the error pushes further), a servo lag with rate and position limits and no wind-up. In pump
//! mode the loop, when enabled, acts with reversed sign (speed too low ⇒ close the vanes ⇒
//! less pump torque); by default the pump's vanes are held at their opening.
//!
//! States (per unit): x_I, y, and ν_meas when a speed-measurement lag is set.

use crate::config::variable_speed::GovernorSection;

/// Governor parameters and reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Governor {
    pub enabled: bool,
    /// +1 in turbine mode, −1 in pump mode.
    pub sign: f64,
    pub kp: f64,
    pub ti_s: f64,
    pub servo_s: f64,
    pub rate: f64,
    pub y_min: f64,
    pub y_max: f64,
    pub tau_n_s: f64,
    /// Speed reference ν_ref, pu.
    pub nu_ref: f64,
    /// K_p/T_i, 1/T_servo and 1/τ_n (0 without a speed filter), computed once by
    /// [`Governor::new`]: the right-hand side multiplies instead of dividing.
    ki: f64,
    servo_per_s: f64,
    filter_per_s: f64,
}

/// Derivatives of the governor's states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GovernorRates {
    pub x_i: f64,
    pub y: f64,
    pub nu_meas: f64,
}

impl Governor {
    pub fn new(s: &GovernorSection, enabled: bool, pump: bool, nu_ref: f64) -> Self {
        Self {
            enabled,
            sign: if pump { -1.0 } else { 1.0 },
            kp: s.kp,
            ti_s: s.ti_s,
            servo_s: s.servo_s,
            rate: s.rate_pu_per_s,
            y_min: s.opening_range_pu[0],
            y_max: s.opening_range_pu[1],
            tau_n_s: s.speed_filter_s,
            nu_ref,
            ki: s.kp / s.ti_s,
            servo_per_s: 1.0 / s.servo_s,
            filter_per_s: if s.speed_filter_s > 0.0 { 1.0 / s.speed_filter_s } else { 0.0 },
        }
    }

    /// Guide-vane reference before the clamp, and the error e.
    #[inline]
    fn reference(&self, x_i: f64, nu_meas: f64) -> (f64, f64) {
        let e = self.sign * (self.nu_ref - nu_meas);
        (x_i + self.kp * e, e)
    }

    /// Derivatives at rotor speed ν with states x_I, y, ν_meas (ignored when τ_n = 0).
    #[inline]
    pub fn rates(&self, nu: f64, x_i: f64, y: f64, nu_meas_state: f64) -> GovernorRates {
        let (nu_meas, d_meas) =
            if self.tau_n_s > 0.0 { (nu_meas_state, (nu - nu_meas_state) * self.filter_per_s) } else { (nu, 0.0) };
        if !self.enabled {
            return GovernorRates { x_i: 0.0, y: 0.0, nu_meas: d_meas };
        }
        let (raw, e) = self.reference(x_i, nu_meas);
        let frozen = (raw > self.y_max && e > 0.0) || (raw < self.y_min && e < 0.0);
        let dx_i = if frozen { 0.0 } else { self.ki * e };
        let y_ref = raw.clamp(self.y_min, self.y_max);
        let mut dy = ((y_ref - y) * self.servo_per_s).clamp(-self.rate, self.rate);
        if (y >= self.y_max && dy > 0.0) || (y <= self.y_min && dy < 0.0) {
            dy = 0.0;
        }
        GovernorRates { x_i: dx_i, y: dy, nu_meas: d_meas }
    }

    /// Post-step clamp of the opening to its position limits.
    #[inline]
    pub fn clamp_opening(&self, y: f64) -> f64 {
        y.clamp(self.y_min, self.y_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gov() -> Governor {
        Governor::new(&GovernorSection::default(), true, false, 0.97333)
    }

    #[test]
    fn no_wind_up_at_the_opening_limit() {
        let g = gov();
        // Far below the reference with the vanes fully open: integrator and servo both hold.
        let r = g.rates(0.9, 1.2, 1.15, 0.0);
        assert_eq!((r.x_i, r.y), (0.0, 0.0));
        // Same error with room to open: the servo opens at its rate limit.
        let r = g.rates(0.9, 0.7, 0.7, 0.0);
        assert!(r.x_i > 0.0 && (r.y - 0.1).abs() < 1e-12);
    }

    #[test]
    fn pump_loop_acts_with_reversed_sign() {
        let g = Governor::new(&GovernorSection::default(), true, true, 0.966);
        // Speed too low in pump mode: close the vanes.
        assert!(g.rates(0.95, 0.8, 0.8, 0.0).y < 0.0);
        let off = Governor::new(&GovernorSection::default(), false, true, 0.966);
        assert_eq!(off.rates(0.95, 0.8, 0.8, 0.0).y, 0.0);
    }
}
