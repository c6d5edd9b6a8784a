//! Waterway (model-spec §3): upper reservoir → headrace → upper surge tank → shared penstock →
//! one branch per running unit (each containing its machine) → shared downstream conduit →
//! lower surge tank → tailrace → lower reservoir.
//!
//! Default: rigid water columns (§3.1–§3.2). The manifold heads h_m, h_d are algebraic and
//! eliminated explicitly (eq. 4): no algebraic loop, no iteration inside the right-hand side.
//! Per conduit, the elastic option (§3.3) replaces the column by N lumped RLC segments; the
//! junction at an elastic conduit's end then gets its half-segment compliance, so its head
//! becomes a state, and the elimination covers only the rigid part that remains. The unit
//! branch stays rigid.
//!
//! Heads in pu of the head base (from the lower reservoir level), flows in pu of one unit's
//! rated flow. State layout: `[h_u, h_l, q_1[, q_2], headrace, penstock, downstream, tailrace,
//! h_m?, h_d?]`, a conduit's block being its segment flows then its interior node heads (a rigid
//! headrace or tailrace is one flow; a rigid penstock or downstream conduit carries Q = Σ q_i
//! and has no state).

use crate::config::variable_speed::{Conduit, WaterwaySection};

/// Most units a station may have on one waterway.
pub const MAX_UNITS: usize = 2;

/// Offsets of the fixed states inside the waterway's slice of the state vector.
pub const H_U: usize = 0;
pub const H_L: usize = 1;
/// First unit flow; unit i's flow is at `Q_UNIT + i`.
pub const Q_UNIT: usize = 2;

/// Signed square q·|q| of the friction laws.
#[inline]
fn sq(q: f64) -> f64 {
    q * q.abs()
}

/// A conduit as a ladder of `n` segments (n = 1 and no compliance: a rigid column).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pipe {
    /// Segments; 0 for a shared rigid conduit without a state of its own.
    pub n: usize,
    /// Total water starting time and loss.
    pub t_w: f64,
    pub r: f64,
    /// Total compliance C_e = T_e²/T_w (0 when rigid), eq. (5).
    pub c_e: f64,
    /// Offset of the first segment flow.
    pub off: usize,
    /// Per segment: 1/L, the loss, and 1/C of an interior node (0 when rigid), computed once
    /// by [`Pipe::new`] (the right-hand side multiplies instead of dividing).
    inv_l_seg: f64,
    r_seg: f64,
    inv_c_node: f64,
}

impl Pipe {
    fn new(c: &Conduit, shared_rigid: bool, off: usize) -> Self {
        let elastic = c.segments > 0;
        let n = if elastic { c.segments as usize } else { usize::from(!shared_rigid) };
        let t_e = c.length_m / c.wave_speed_m_s;
        let c_e = if elastic { t_e * t_e / c.water_time_s } else { 0.0 };
        // A shared rigid conduit (n = 0) has no segment: its coefficients stay 0.
        let nf = n as f64;
        let per_segment = |v: f64| if n == 0 { 0.0 } else { v };
        Self {
            n,
            t_w: c.water_time_s,
            r: c.loss_pu,
            c_e,
            off,
            inv_l_seg: per_segment(nf / c.water_time_s),
            r_seg: per_segment(c.loss_pu / nf),
            inv_c_node: if elastic { nf / c_e } else { 0.0 },
        }
    }

    pub fn elastic(&self) -> bool {
        self.c_e > 0.0
    }

    /// States: n flows and n − 1 interior heads.
    pub fn dim(&self) -> usize {
        if self.n == 0 {
            0
        } else {
            2 * self.n - 1
        }
    }

    /// Compliance the conduit adds to each of its end nodes.
    pub fn end_compliance(&self) -> f64 {
        if self.elastic() {
            self.c_e / (2.0 * self.n as f64)
        } else {
            0.0
        }
    }

    #[inline]
    pub fn first_flow(&self, x: &[f64]) -> f64 {
        x[self.off]
    }

    #[inline]
    pub fn last_flow(&self, x: &[f64]) -> f64 {
        x[self.off + self.n - 1]
    }

    /// Segment and interior-node derivatives between end heads h_a (upstream) and h_b.
    #[inline]
    fn derivatives(&self, x: &[f64], h_a: f64, h_b: f64, dx: &mut [f64]) {
        let n = self.n;
        let heads = self.off + n;
        for k in 0..n {
            let up = if k == 0 { h_a } else { x[heads + k - 1] };
            let down = if k + 1 == n { h_b } else { x[heads + k] };
            let q = x[self.off + k];
            dx[self.off + k] = (up - down - self.r_seg * sq(q)) * self.inv_l_seg;
        }
        for j in 1..n {
            dx[heads + j - 1] = (x[self.off + j - 1] - x[self.off + j]) * self.inv_c_node;
        }
    }

    /// Steady state carrying flow q from head h_a.
    fn steady(&self, q: f64, h_a: f64, x: &mut [f64]) {
        for k in 0..self.n {
            x[self.off + k] = q;
        }
        for j in 1..self.n {
            x[self.off + self.n + j - 1] = h_a - j as f64 * self.r_seg * sq(q);
        }
    }
}

/// The waterway's parameters and state layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waterway {
    pub n_units: usize,
    /// Upper and lower reservoir heads h_ur, h_lr.
    pub h_ur: f64,
    pub h_lr: f64,
    pub headrace: Pipe,
    pub penstock: Pipe,
    /// Unit branch (rigid) T_b, r_b.
    pub t_b: f64,
    pub r_b: f64,
    pub downstream: Pipe,
    pub tailrace: Pipe,
    /// Tank capacities including the end compliances of adjacent elastic conduits.
    pub c_u: f64,
    pub c_l: f64,
    /// Manifold node compliances (elastic penstock / downstream conduit) and their offsets.
    pub c_m: f64,
    pub c_d: f64,
    h_m: usize,
    h_d: usize,
    dim: usize,
    /// 1/n, 1/T_b, 1/C_u, 1/C_l, 1/C_m, 1/C_d (0 for a node without compliance) and the
    /// inverse of the rigid column's water time T_up + T_dn + T_b/n of eq. (4), computed once by
    /// [`Waterway::from_section`]: the right-hand side multiplies instead of dividing.
    inv_n: f64,
    inv_t_b: f64,
    inv_c_u: f64,
    inv_c_l: f64,
    inv_c_m: f64,
    inv_c_d: f64,
    inv_column: f64,
}

impl Waterway {
    pub fn from_section(s: &WaterwaySection, n_units: usize) -> Self {
        assert!((1..=MAX_UNITS).contains(&n_units));
        let k = s.conduits();
        let (c_u, c_l) = s.tank_capacities_s();
        let mut off = Q_UNIT + n_units;
        let mut next = |c: &Conduit, shared_rigid: bool| {
            let p = Pipe::new(c, shared_rigid, off);
            off += p.dim();
            p
        };
        let headrace = next(&k.headrace, false);
        let penstock = next(&k.penstock, true);
        let downstream = next(&k.downstream, true);
        let tailrace = next(&k.tailrace, false);
        let h_m = off;
        off += usize::from(penstock.elastic());
        let h_d = off;
        off += usize::from(downstream.elastic());
        let nf = n_units as f64;
        let t_b = k.branch.water_time_s;
        let t_up = if penstock.elastic() { 0.0 } else { penstock.t_w };
        let t_dn = if downstream.elastic() { 0.0 } else { downstream.t_w };
        let inv = |c: f64| if c > 0.0 { 1.0 / c } else { 0.0 };
        let (c_u, c_l) = (
            c_u + headrace.end_compliance() + penstock.end_compliance(),
            c_l + downstream.end_compliance() + tailrace.end_compliance(),
        );
        Self {
            n_units,
            h_ur: s.gross_head_m / s.head_base_m,
            h_lr: 0.0,
            headrace,
            penstock,
            t_b,
            r_b: k.branch.loss_pu,
            downstream,
            tailrace,
            c_u,
            c_l,
            c_m: penstock.end_compliance(),
            c_d: downstream.end_compliance(),
            h_m,
            h_d,
            dim: off,
            inv_n: 1.0 / nf,
            inv_t_b: 1.0 / t_b,
            inv_c_u: 1.0 / c_u,
            inv_c_l: 1.0 / c_l,
            inv_c_m: inv(penstock.end_compliance()),
            inv_c_d: inv(downstream.end_compliance()),
            inv_column: 1.0 / (t_up + t_dn + t_b / nf),
        }
    }

    /// Number of states.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Net flow Q = Σ q_i through the unit manifolds.
    #[inline]
    pub fn net_flow(&self, x: &[f64]) -> f64 {
        x[Q_UNIT..Q_UNIT + self.n_units].iter().sum()
    }

    /// Flow from the headrace into the upper surge tank.
    #[inline]
    pub fn headrace_flow(&self, x: &[f64]) -> f64 {
        self.headrace.last_flow(x)
    }

    /// Flow from the lower surge tank into the tailrace.
    #[inline]
    pub fn tailrace_flow(&self, x: &[f64]) -> f64 {
        self.tailrace.first_flow(x)
    }

    /// Flow leaving the upper tank towards the units, and arriving in the lower tank.
    #[inline]
    pub fn tank_flows(&self, x: &[f64]) -> (f64, f64) {
        let q = self.net_flow(x);
        let out_u = if self.penstock.elastic() { self.penstock.first_flow(x) } else { q };
        let in_l = if self.downstream.elastic() { self.downstream.last_flow(x) } else { q };
        (out_u, in_l)
    }

    /// Derivatives of the waterway states `x` (its own slice) given each unit's machine head
    /// `h_t[i]`: eq. (4) on the rigid part between the nearest state heads.
    #[inline]
    pub fn derivatives(&self, x: &[f64], h_t: &[f64; MAX_UNITS], dx: &mut [f64]) {
        let q_total = self.net_flow(x);
        let (h_u, h_l) = (x[H_U], x[H_L]);
        let (h_up, r_up) = if self.penstock.elastic() { (x[self.h_m], 0.0) } else { (h_u, self.penstock.r) };
        let (h_dn, r_dn) = if self.downstream.elastic() { (x[self.h_d], 0.0) } else { (h_l, self.downstream.r) };
        let mut sum_branch = 0.0;
        for i in 0..self.n_units {
            sum_branch += h_t[i] + self.r_b * sq(x[Q_UNIT + i]);
        }
        let sum_dot = (h_up - h_dn - (r_up + r_dn) * sq(q_total) - sum_branch * self.inv_n) * self.inv_column;
        let delta = (self.t_b * sum_dot + sum_branch) * self.inv_n;
        for i in 0..self.n_units {
            dx[Q_UNIT + i] = (delta - h_t[i] - self.r_b * sq(x[Q_UNIT + i])) * self.inv_t_b;
        }
        self.headrace.derivatives(x, self.h_ur, h_u, dx);
        self.tailrace.derivatives(x, h_l, self.h_lr, dx);
        if self.penstock.elastic() {
            self.penstock.derivatives(x, h_u, x[self.h_m], dx);
            dx[self.h_m] = (self.penstock.last_flow(x) - q_total) * self.inv_c_m;
        }
        if self.downstream.elastic() {
            self.downstream.derivatives(x, x[self.h_d], h_l, dx);
            dx[self.h_d] = (q_total - self.downstream.first_flow(x)) * self.inv_c_d;
        }
        let (out_u, in_l) = self.tank_flows(x);
        dx[H_U] = (self.headrace_flow(x) - out_u) * self.inv_c_u;
        dx[H_L] = (in_l - self.tailrace_flow(x)) * self.inv_c_l;
    }

    /// Steady heads for a net flow (model-spec §10.1): tank levels and the head available to
    /// each branch, h_u − h_l − (r_s + r_d)·Q|Q| (the branch loss is the unit's own).
    pub fn steady_heads(&self, q_total: f64) -> (f64, f64, f64) {
        let h_u = self.h_ur - self.headrace.r * sq(q_total);
        let h_l = self.h_lr + self.tailrace.r * sq(q_total);
        (h_u, h_l, h_u - h_l - (self.penstock.r + self.downstream.r) * sq(q_total))
    }

    /// Steady state of the waterway states for the given unit flows.
    pub fn steady_state(&self, flows: &[f64], x: &mut [f64]) {
        let q = flows.iter().sum::<f64>();
        let (h_u, h_l, _) = self.steady_heads(q);
        x[H_U] = h_u;
        x[H_L] = h_l;
        x[Q_UNIT..Q_UNIT + flows.len()].copy_from_slice(flows);
        self.headrace.steady(q, self.h_ur, x);
        self.penstock.steady(q, h_u, x);
        self.downstream.steady(q, h_l + self.downstream.r * sq(q), x);
        self.tailrace.steady(q, h_l, x);
        if self.penstock.elastic() {
            x[self.h_m] = h_u - self.penstock.r * sq(q);
        }
        if self.downstream.elastic() {
            x[self.h_d] = h_l + self.downstream.r * sq(q);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::variable_speed::ConduitSection;
    use crate::solver::{integrate, Dynamics, StepGrid};

    fn elastic(segments: u32) -> ConduitSection {
        ConduitSection { segments: Some(segments), ..ConduitSection::default() }
    }

    #[test]
    fn one_unit_reduces_to_the_series_column() {
        // model-spec §3.2: for one running unit (T_s+T_b+T_d)·dq/dt = h_u − h_l − h_t − (r_s+r_b+r_d)q|q|.
        let w = Waterway::from_section(&WaterwaySection::default(), 1);
        assert_eq!(w.dim(), 5);
        let mut x = [0.0; 5];
        x[H_U] = 1.02;
        x[H_L] = 0.001;
        x[Q_UNIT] = 0.72;
        let mut dx = [0.0; 5];
        w.derivatives(&x, &[0.98, 0.0], &mut dx);
        let (s, d) = (w.penstock, w.downstream);
        let expect = (1.02 - 0.001 - 0.98 - (s.r + w.r_b + d.r) * 0.72 * 0.72) / (s.t_w + w.t_b + d.t_w);
        assert!((dx[Q_UNIT] - expect).abs() < 1e-14);
    }

    #[test]
    fn the_surge_tanks_oscillate_with_the_periods_of_model_spec() {
        // X-Val: model-spec §3.4 [D]: upper mass-oscillation period 2π√(T_hr·C_u) = 116 s,
        // lower 136 s. Measured on the dynamics: the unit closed (its machine head holds its
        // flow at 0), both tank levels raised by 1 cm of head, 600 s of RK4.
        let w = Waterway::from_section(&WaterwaySection::default(), 1);
        let mut x = vec![0.0; w.dim()];
        w.steady_state(&[0.0], &mut x);
        let rest = (x[H_U], x[H_L]);
        x[H_U] += 0.01;
        x[H_L] += 0.01;
        let f = |x: &[f64]| {
            let mut dx = vec![0.0; x.len()];
            w.derivatives(x, &[x[H_U] - x[H_L], 0.0], &mut dx);
            dx
        };
        let dt = 0.05;
        let mut crossings: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for k in 0..12_000 {
            let k1 = f(&x);
            let step = |a: &[f64], k: &[f64], h: f64| a.iter().zip(k).map(|(a, k)| a + h * k).collect::<Vec<_>>();
            let k2 = f(&step(&x, &k1, dt / 2.0));
            let k3 = f(&step(&x, &k2, dt / 2.0));
            let k4 = f(&step(&x, &k3, dt));
            let before = (x[H_U] - rest.0, x[H_L] - rest.1);
            for i in 0..x.len() {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            assert!(x[Q_UNIT].abs() < 1e-9, "the closed unit passes no flow");
            let after = (x[H_U] - rest.0, x[H_L] - rest.1);
            let t = f64::from(k + 1) * dt;
            for (c, (b, a)) in crossings.iter_mut().zip([(before.0, after.0), (before.1, after.1)]) {
                if b < 0.0 && a >= 0.0 {
                    c.push(t - dt * a / (a - b));
                }
            }
        }
        for (c, period) in crossings.iter().zip([116.0, 136.0]) {
            let measured = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
            assert!(c.len() >= 3 && (measured - period).abs() < 0.01 * period, "{measured} s vs {period} s: {c:?}");
        }
    }

    fn steady_derivatives(section: &WaterwaySection) -> Vec<f64> {
        let w = Waterway::from_section(section, 2);
        let flows = [0.73, -0.69];
        let mut x = vec![0.0; w.dim()];
        w.steady_state(&flows, &mut x);
        let (_, _, avail) = w.steady_heads(0.04);
        let h_t = [avail - w.r_b * sq(0.73), avail - w.r_b * sq(-0.69)];
        let mut dx = vec![0.0; w.dim()];
        w.derivatives(&x, &h_t, &mut dx);
        dx
    }

    #[test]
    fn steady_state_has_zero_derivatives_rigid_and_elastic() {
        let dx = steady_derivatives(&WaterwaySection::default());
        assert!(dx.iter().all(|d| d.abs() < 1e-14), "{dx:?}");
        let all = WaterwaySection {
            headrace: elastic(4),
            penstock: elastic(8),
            downstream: elastic(2),
            tailrace: elastic(3),
            ..WaterwaySection::default()
        };
        let w = Waterway::from_section(&all, 2);
        assert_eq!(w.dim(), 4 + 7 + 15 + 3 + 5 + 2);
        let dx = steady_derivatives(&all);
        assert!(dx.iter().all(|d| d.abs() < 1e-13), "{dx:?}");
    }

    /// A closed-end elastic penstock fed from a constant head: its lowest mode.
    struct ClosedPenstock(Waterway);
    impl Dynamics for ClosedPenstock {
        fn dim(&self) -> usize {
            self.0.penstock.dim() + 1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            let p = Pipe { off: 0, ..self.0.penstock };
            let end = p.dim();
            p.derivatives(x, 1.0, x[end], dx);
            dx[end] = p.last_flow(x) / self.0.c_m;
        }
    }

    #[test]
    fn elastic_penstock_rings_at_its_quarter_wave_frequency() {
        // X-Val: model-spec V6.6 / §3.3: first mode of a pipe closed at one end ≈ a/(4L).
        let section = WaterwaySection {
            penstock: ConduitSection { segments: Some(16), loss_pu: Some(0.0), ..ConduitSection::default() },
            ..WaterwaySection::default()
        };
        let sys = ClosedPenstock(Waterway::from_section(&section, 1));
        // Start in the shape of the lowest mode: zero flow, head 1 + 0.01·sin(π·s/2L).
        let mut x = vec![0.0; sys.dim()];
        let end = x.len() - 1;
        for j in 1..=16 {
            x[16 + j - 1] = 1.0 + 0.01 * (std::f64::consts::FRAC_PI_2 * f64::from(j as u8) / 16.0).sin();
        }
        let grid = StepGrid::new(0.0, 10.0, 1e-4, &[]);
        let mut crossings = Vec::new();
        let mut prev = 0.01;
        let mut sys = sys;
        integrate(&mut sys, &mut x, &grid, |_, t, x| {
            let v = x[end] - 1.0;
            if prev > 0.0 && v <= 0.0 {
                crossings.push(t);
            }
            prev = v;
        })
        .unwrap();
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let expected = 4.0 * 450.0 / 1100.0;
        assert!((period - expected).abs() < 0.02 * expected, "{period} vs {expected}");
    }
}
