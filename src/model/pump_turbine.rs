//! Pump-turbine characteristic (model-spec §4): given the flow q, speed ν and guide-vane
//! opening y it returns the machine head h_t and the mechanical power P_m on the shaft.
//!
//! Sign conventions of model-spec §1.2: q > 0 in the turbine direction, h_t > 0 in both modes,
//! P_m > 0 delivered to the shaft (turbine), P_m < 0 in pump mode. Everything per unit of the
//! head, one-unit flow and power bases.
//!
//! The seam for tabulated (Suter) characteristics (§4.3) is the [`Characteristic`] trait: the
//! waterway and the rotor only call `operate(q, ν, y)`. [`PumpTurbine`] is an enum over the
//! implementations, so the right-hand side dispatches by `match`, not through a vtable.

use crate::config::unit::Mode;
use crate::config::variable_speed::PumpTurbineSection;

/// Smallest opening used in the turbine head inversion (model-spec §4.1 guard).
const MIN_OPENING: f64 = 1e-4;
/// Smallest √h used in the turbine power law (model-spec §4.1 guard).
const MIN_SQRT_HEAD: f64 = 1e-3;

/// What the machine does at one operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MachinePoint {
    /// Machine head h_t, pu.
    pub head: f64,
    /// Mechanical power on the shaft P_m, pu (generator sign).
    pub power: f64,
}

/// A hydraulic machine characteristic: inputs q, ν, y; outputs head and shaft power.
pub trait Characteristic {
    fn operate(&self, mode: Mode, q: f64, nu: f64, y: f64) -> MachinePoint;
}

/// The explicit homologous characteristic of model-spec §4.1 (turbine) and §4.2 (pump).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parametric {
    pub q_nl: f64,
    pub c_q: f64,
    pub k_n: f64,
    pub n11_opt: f64,
    pub a0: f64,
    pub a2: f64,
    pub b0: f64,
    pub b1: f64,
    pub y_p: f64,
    pub k_yp: f64,
    /// 1/(1 − c_q) and 1/(1 − q_nl), computed once by [`Parametric::from_section`].
    head_gain: f64,
    power_gain: f64,
}

impl Parametric {
    pub fn from_section(s: &PumpTurbineSection) -> Self {
        Self {
            q_nl: s.no_load_flow_pu,
            c_q: s.flow_speed_slope,
            k_n: s.efficiency_curvature,
            n11_opt: s.optimum_unit_speed,
            a0: s.pump_a0,
            a2: s.pump_a2,
            b0: s.pump_b0,
            b1: s.pump_b1,
            y_p: s.pump_opening_pu,
            k_yp: s.pump_opening_sensitivity,
            head_gain: 1.0 / (1.0 - s.flow_speed_slope),
            power_gain: 1.0 / (1.0 - s.no_load_flow_pu),
        }
    }

    /// Turbine quadrant: √h_t from the flow law (6), inverted explicitly.
    #[inline]
    pub fn turbine_sqrt_head(&self, q: f64, nu: f64, y: f64) -> f64 {
        ((q / y.max(MIN_OPENING) - self.c_q * nu) * self.head_gain).max(MIN_SQRT_HEAD)
    }

    /// Turbine shaft power (7) at flow q, head h (through √h) and speed ν.
    #[inline]
    pub fn turbine_power(&self, q: f64, sqrt_h: f64, nu: f64) -> f64 {
        let x = nu / sqrt_h - self.n11_opt;
        sqrt_h * sqrt_h * (q - self.q_nl * sqrt_h) * (1.0 - self.k_n * x * x) * self.power_gain
    }

    /// Opening that passes flow q at head h and speed ν (inverse of the flow law).
    pub fn turbine_opening(&self, q: f64, sqrt_h: f64, nu: f64) -> f64 {
        q / ((1.0 - self.c_q) * sqrt_h + self.c_q * nu)
    }

    /// Pump loss coefficient a_2(y).
    #[inline]
    pub fn pump_a2(&self, y: f64) -> f64 {
        self.a2 * (1.0 + self.k_yp * (self.y_p - y))
    }

    /// Pump head (8) at pumped flow Q_p = −q.
    #[inline]
    pub fn pump_head(&self, qp: f64, nu: f64, y: f64) -> f64 {
        self.a0 * nu * nu - self.pump_a2(y) * qp * qp.abs()
    }

    /// Pump shaft power absorbed (8), P_shaft > 0.
    #[inline]
    pub fn pump_shaft_power(&self, qp: f64, nu: f64) -> f64 {
        self.b0 * nu * nu * nu + self.b1 * nu * nu * qp
    }
}

impl Characteristic for Parametric {
    #[inline]
    fn operate(&self, mode: Mode, q: f64, nu: f64, y: f64) -> MachinePoint {
        match mode {
            Mode::Turbine => {
                let s = self.turbine_sqrt_head(q, nu, y);
                MachinePoint { head: s * s, power: self.turbine_power(q, s, nu) }
            }
            Mode::Pump => {
                let qp = -q;
                MachinePoint { head: self.pump_head(qp, nu, y), power: -self.pump_shaft_power(qp, nu) }
            }
        }
    }
}

/// The characteristics the model knows; a tabulated Suter variant slots in here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PumpTurbine {
    Parametric(Parametric),
}

impl Characteristic for PumpTurbine {
    #[inline]
    fn operate(&self, mode: Mode, q: f64, nu: f64, y: f64) -> MachinePoint {
        match self {
            Self::Parametric(p) => p.operate(mode, q, nu, y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt() -> Parametric {
        Parametric::from_section(&PumpTurbineSection::default())
    }

    #[test]
    fn rated_turbine_sensitivities_match_model_spec() {
        // X-Val: model-spec §4.1 [D]: e_qy = 1.0, e_qh = 0.65, e_qx = −0.30 at the rated point
        // (y = 1, h = 1, ν = 1 ⇒ q = 1). Taken from the model's own head law h(q, ν, y) by the
        // implicit-function rule: ∂q/∂h = 1/h_q, ∂q/∂y = −h_y/h_q, ∂q/∂ν = −h_ν/h_q.
        let p = pt();
        let h = |q: f64, nu: f64, y: f64| p.turbine_sqrt_head(q, nu, y).powi(2);
        let d = 1e-6;
        let diff = |f: &dyn Fn(f64) -> f64| (f(1.0 + d) - f(1.0 - d)) / (2.0 * d);
        let h_q = diff(&|q| h(q, 1.0, 1.0));
        let h_nu = diff(&|nu| h(1.0, nu, 1.0));
        let h_y = diff(&|y| h(1.0, 1.0, y));
        assert!((h(1.0, 1.0, 1.0) - 1.0).abs() < 1e-12, "the rated point is at rated head");
        assert!((-h_y / h_q - 1.0).abs() < 1e-6, "e_qy = {}", -h_y / h_q);
        assert!((1.0 / h_q - 0.65).abs() < 1e-6, "e_qh = {}", 1.0 / h_q);
        assert!((-h_nu / h_q + 0.30).abs() < 1e-6, "e_qx = {}", -h_nu / h_q);
        // The opening law is the head law's inverse.
        let y = p.turbine_opening(0.7, 1.02_f64.sqrt(), 0.973);
        assert!((h(0.7, 0.973, y) - 1.02).abs() < 1e-12);
        // At the rated point P_m = 1 (A_t normalises the no-load flow away).
        let mp = p.operate(Mode::Turbine, 1.0, 1.0, 1.0);
        assert!((mp.power - 1.0).abs() < 1e-12 && (mp.head - 1.0).abs() < 1e-12);
    }

    #[test]
    fn pump_quadrant_has_generator_sign_and_positive_head() {
        let p = pt();
        let mp = p.operate(Mode::Pump, -0.7, 0.966, p.y_p);
        assert!(mp.head > 0.0 && mp.power < 0.0, "{mp:?}");
        // Closing the vanes raises the loss coefficient, so the head falls at a given flow.
        assert!(p.pump_head(0.7, 0.966, p.y_p - 0.1) < mp.head);
    }
}
