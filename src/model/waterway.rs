//! Waterway with rigid water columns (model-spec §3.1–§3.2): upper reservoir → headrace →
//! upper surge tank → shared penstock → one branch per running unit (each containing its
//! machine) → shared downstream conduit → lower surge tank → tailrace → lower reservoir.
//!
//! The manifold heads h_m, h_d are algebraic and eliminated explicitly (eq. 4), so the states
//! are the headrace flow, both tank levels, the tailrace flow and one flow per unit; no
//! algebraic loop and no iteration inside the right-hand side. Heads in pu of the head base
//! (measured from the lower reservoir level), flows in pu of one unit's rated flow.
//!
//! What this file does not do: elastic (lumped RLC) conduits (§3.3) and surge-tank throttles.

use crate::config::variable_speed::WaterwaySection;

/// Most units a station may have on one waterway.
pub const MAX_UNITS: usize = 2;

/// Offsets of the waterway states inside its slice of the state vector.
pub const Q_HR: usize = 0;
pub const H_U: usize = 1;
pub const H_L: usize = 2;
pub const Q_TR: usize = 3;
/// First unit flow; unit i's flow is at `Q_UNIT + i`.
pub const Q_UNIT: usize = 4;

/// Rigid-column network parameters (per unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waterway {
    pub n_units: usize,
    /// Upper and lower reservoir heads h_ur, h_lr.
    pub h_ur: f64,
    pub h_lr: f64,
    pub t_hr: f64,
    pub r_hr: f64,
    pub c_u: f64,
    pub t_s: f64,
    pub r_s: f64,
    pub t_b: f64,
    pub r_b: f64,
    pub t_d: f64,
    pub r_d: f64,
    pub c_l: f64,
    pub t_tr: f64,
    pub r_tr: f64,
}

/// Signed square q·|q| of the friction laws.
#[inline]
fn sq(q: f64) -> f64 {
    q * q.abs()
}

impl Waterway {
    pub fn from_section(s: &WaterwaySection, n_units: usize) -> Self {
        assert!((1..=MAX_UNITS).contains(&n_units));
        Self {
            n_units,
            h_ur: s.gross_head_m / s.head_base_m,
            h_lr: 0.0,
            t_hr: s.headrace.water_time_s,
            r_hr: s.headrace.loss_pu,
            c_u: s.upper_tank.capacity_s,
            t_s: s.penstock.water_time_s,
            r_s: s.penstock.loss_pu,
            t_b: s.branch.water_time_s,
            r_b: s.branch.loss_pu,
            t_d: s.downstream.water_time_s,
            r_d: s.downstream.loss_pu,
            c_l: s.lower_tank.capacity_s,
            t_tr: s.tailrace.water_time_s,
            r_tr: s.tailrace.loss_pu,
        }
    }

    /// Number of states: four shared plus one flow per unit.
    pub fn dim(&self) -> usize {
        Q_UNIT + self.n_units
    }

    /// Net flow Q = Σ q_i through the shared conduits.
    #[inline]
    pub fn net_flow(&self, x: &[f64]) -> f64 {
        x[Q_UNIT..Q_UNIT + self.n_units].iter().sum()
    }

    /// Derivatives of the waterway states `x` (its own slice) given each unit's machine head
    /// `h_t[i]` (eq. 4, explicit junction elimination).
    #[inline]
    pub fn derivatives(&self, x: &[f64], h_t: &[f64; MAX_UNITS], dx: &mut [f64]) {
        let n = self.n_units as f64;
        let q_total = self.net_flow(x);
        let mut sum_branch = 0.0;
        for i in 0..self.n_units {
            sum_branch += h_t[i] + self.r_b * sq(x[Q_UNIT + i]);
        }
        let sum_dot = (x[H_U] - x[H_L] - (self.r_s + self.r_d) * sq(q_total) - sum_branch / n)
            / (self.t_s + self.t_d + self.t_b / n);
        let delta = (self.t_b * sum_dot + sum_branch) / n;
        for i in 0..self.n_units {
            dx[Q_UNIT + i] = (delta - h_t[i] - self.r_b * sq(x[Q_UNIT + i])) / self.t_b;
        }
        dx[Q_HR] = (self.h_ur - x[H_U] - self.r_hr * sq(x[Q_HR])) / self.t_hr;
        dx[H_U] = (x[Q_HR] - q_total) / self.c_u;
        dx[H_L] = (q_total - x[Q_TR]) / self.c_l;
        dx[Q_TR] = (x[H_L] - self.h_lr - self.r_tr * sq(x[Q_TR])) / self.t_tr;
    }

    /// Steady heads for given unit flows (model-spec §10.1): tank levels and the head available
    /// to each branch, h_u − h_l − (r_s + r_d)·Q|Q| (the branch loss is the unit's own).
    pub fn steady_heads(&self, q_total: f64) -> (f64, f64, f64) {
        let h_u = self.h_ur - self.r_hr * sq(q_total);
        let h_l = self.h_lr + self.r_tr * sq(q_total);
        (h_u, h_l, h_u - h_l - (self.r_s + self.r_d) * sq(q_total))
    }

    /// Steady state of the waterway states for the given unit flows.
    pub fn steady_state(&self, flows: &[f64], x: &mut [f64]) {
        let q_total: f64 = flows.iter().sum();
        let (h_u, h_l, _) = self.steady_heads(q_total);
        x[Q_HR] = q_total;
        x[H_U] = h_u;
        x[H_L] = h_l;
        x[Q_TR] = q_total;
        x[Q_UNIT..Q_UNIT + flows.len()].copy_from_slice(flows);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_unit_reduces_to_the_series_column() {
        // model-spec §3.2: for one running unit (T_s+T_b+T_d)·dq/dt = h_u − h_l − h_t − (r_s+r_b+r_d)q|q|.
        let w = Waterway::from_section(&WaterwaySection::default(), 1);
        let x = [0.7, 1.02, 0.001, 0.7, 0.72];
        let mut dx = [0.0; 5];
        w.derivatives(&x, &[0.98, 0.0], &mut dx);
        let expect = (1.02 - 0.001 - 0.98 - (w.r_s + w.r_b + w.r_d) * 0.72 * 0.72) / (w.t_s + w.t_b + w.t_d);
        assert!((dx[Q_UNIT] - expect).abs() < 1e-14);
    }

    #[test]
    fn derived_time_constants_match_model_spec() {
        // X-Val: model-spec §3.4 [D]: T_w,eff = 0.62 s for one unit between the tanks; upper
        // mass-oscillation period 2π√(T_hr·C_u) = 116 s, lower 136 s.
        let w = Waterway::from_section(&WaterwaySection::default(), 1);
        assert!((w.t_s + w.t_b + w.t_d - 0.623).abs() < 1e-9);
        let tau = 2.0 * std::f64::consts::PI;
        assert!(((tau * (w.t_hr * w.c_u).sqrt()) - 116.0).abs() < 0.5);
        assert!(((tau * (w.t_tr * w.c_l).sqrt()) - 136.0).abs() < 0.5);
    }

    #[test]
    fn steady_state_has_zero_derivatives_for_two_units() {
        let w = Waterway::from_section(&WaterwaySection::default(), 2);
        let flows = [0.73, -0.69];
        let mut x = [0.0; 6];
        w.steady_state(&flows, &mut x);
        let (_, _, avail) = w.steady_heads(0.04);
        let h_t = [avail - w.r_b * sq(0.73), avail - w.r_b * sq(-0.69)];
        let mut dx = [0.0; 6];
        w.derivatives(&x, &h_t, &mut dx);
        assert!(dx.iter().all(|d| d.abs() < 1e-14), "{dx:?}");
    }
}
