//! The integrator: classical fixed-step RK4 (model-spec §11), generic over the model.
//!
//! Every breakpoint (profile kink, event time, window edge) is placed exactly on the step grid:
//! the grid is laid segment by segment between breakpoints, each segment split into equal steps
//! no longer than the nominal step. With breakpoints on multiples of the step (the usual case),
//! every step is exactly the nominal one. Times are computed from the segment ends, never by
//! accumulation, so the grid is the same on every run. Nothing allocates inside a step, and the
//! trace is recorded from the first stage of each step ([`integrate_recorded`]): the signals of
//! a state are computed by the one evaluation that also drives the step from it.
//!
//! Integration can fail: a state that becomes non-finite (a gain far too large, a bus that stops
//! solving) stops the run at the step where it happened, and [`integrate`] returns a
//! [`Diverged`] naming the time, the state and, where the model can tell, the likely cause.

use std::fmt;

/// A continuous-time model `dx/dt = f(t, x)` with an optional post-step hook for limiters
/// (clamp a state after the completed step) and discrete transitions.
pub trait Dynamics {
    fn dim(&self) -> usize;
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]);
    /// dx/dt at `(t, x)` and, in `row`, the signals a recorder keeps at the same point, from
    /// the same evaluation: [`integrate_recorded`] takes the first stage of every step from here,
    /// so a recorded signal is computed once and never recomputed for the trace. `row` is never
    /// empty here. The default records nothing.
    fn derivatives_recorded(&self, t: f64, x: &[f64], dx: &mut [f64], _row: &mut [f64]) {
        self.derivatives(t, x, dx);
    }
    fn after_step(&mut self, _t: f64, _x: &mut [f64]) {}
    /// What state `i` is, in words, for a message ("rotor speed ν").
    fn state_name(&self, i: usize) -> String {
        format!("state {i}")
    }
    /// The likely cause when the step from the good state `x` at `t` to `t_next` failed, where the
    /// model can tell (a bus without solution, a parameter out of its range), else `None`.
    fn diagnose(&self, _t: f64, _t_next: f64, _x: &[f64]) -> Option<String> {
        None
    }
}

/// Why an integration stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Diverged {
    /// Time of the last good state, s.
    pub t_good_s: f64,
    /// Time of the step that failed, s.
    pub t_s: f64,
    /// The first state that became non-finite, in words.
    pub state: String,
    /// The model's diagnosis, when it has one.
    pub cause: Option<String>,
}

impl fmt::Display for Diverged {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the simulation diverged between t = {} s and t = {} s: {} is no longer a finite number",
            crate::error::num(self.t_good_s),
            crate::error::num(self.t_s),
            self.state
        )?;
        if let Some(c) = &self.cause {
            write!(f, "; {c}")?;
        }
        Ok(())
    }
}

/// RK4 scratch space for a state of fixed dimension.
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    stage: Vec<f64>,
}

impl Rk4 {
    pub fn new(dim: usize) -> Self {
        Self { k1: vec![0.0; dim], k2: vec![0.0; dim], k3: vec![0.0; dim], k4: vec![0.0; dim], stage: vec![0.0; dim] }
    }

    /// Advances `x` from `t` to `t + h`.
    pub fn step<D: Dynamics + ?Sized>(&mut self, sys: &D, t: f64, h: f64, x: &mut [f64]) {
        sys.derivatives(t, x, &mut self.k1);
        self.finish(sys, t, h, x);
    }

    /// The first stage at `(t, x)`, with the recorded signals of that point in `row` (none when
    /// `row` is empty).
    fn first_stage<D: Dynamics + ?Sized>(&mut self, sys: &D, t: f64, x: &[f64], row: &mut [f64]) {
        if row.is_empty() {
            sys.derivatives(t, x, &mut self.k1);
        } else {
            sys.derivatives_recorded(t, x, &mut self.k1, row);
        }
    }

    /// The other three stages and the update, with `k1` already evaluated at `(t, x)`.
    fn finish<D: Dynamics + ?Sized>(&mut self, sys: &D, t: f64, h: f64, x: &mut [f64]) {
        let half = 0.5 * h;
        axpy(&mut self.stage, x, half, &self.k1);
        sys.derivatives(t + half, &self.stage, &mut self.k2);
        axpy(&mut self.stage, x, half, &self.k2);
        sys.derivatives(t + half, &self.stage, &mut self.k3);
        axpy(&mut self.stage, x, h, &self.k3);
        sys.derivatives(t + h, &self.stage, &mut self.k4);
        let sixth = h / 6.0;
        for ((((xi, &a), &b), &c), &d) in x.iter_mut().zip(&self.k1).zip(&self.k2).zip(&self.k3).zip(&self.k4) {
            *xi += sixth * (a + 2.0 * (b + c) + d);
        }
    }
}

/// `out = x + a·k`, element by element (slices of one length: no bounds checks, no allocation).
#[inline]
fn axpy(out: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    for ((s, &xi), &ki) in out.iter_mut().zip(x).zip(k) {
        *s = xi + a * ki;
    }
}

/// The time grid of a run: `start = t_0 < t_1 < … < t_n = end`, with every breakpoint on it.
#[derive(Debug, Clone, PartialEq)]
pub struct StepGrid {
    times: Vec<f64>,
}

impl StepGrid {
    /// Number of grid points [`StepGrid::new`] lays for these arguments (before it allocates),
    /// so a caller can refuse a run that would need absurd memory.
    pub fn points(start: f64, end: f64, step: f64, breakpoints: &[f64]) -> f64 {
        ((end - start) / step).ceil() + breakpoints.len() as f64 + 1.0
    }

    /// Lays the grid from `start` to `end`. `step` and `end − start` must be positive;
    /// breakpoints outside `(start, end)` are ignored.
    pub fn new(start: f64, end: f64, step: f64, breakpoints: &[f64]) -> Self {
        let span = end - start;
        let mut cuts: Vec<f64> = breakpoints.iter().copied().filter(|&b| b > start && b < end).collect();
        cuts.push(end);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * span.max(1.0).max(end.abs()));
        let mut times = Vec::with_capacity((span / step).ceil() as usize + cuts.len() + 1);
        times.push(start);
        let mut a = start;
        for &b in &cuts {
            let n = ((b - a) / step - 1e-9).ceil().max(1.0) as usize;
            for i in 1..n {
                times.push(a + (b - a) * i as f64 / n as f64);
            }
            times.push(b);
            a = b;
        }
        Self { times }
    }

    pub fn times(&self) -> &[f64] {
        &self.times
    }

    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}

/// Integrates `sys` over the grid from state `x`, calling `observe(sys, t, x)` at every grid
/// point (the initial one included), after the post-step hook: what is observed at `t` has its
/// clamps applied and the discrete events due at `t` switched.
///
/// A step whose result is not finite stops the integration: `x` is left at the last good state,
/// nothing is observed for the failed step, and the error says when and what.
pub fn integrate<D: Dynamics + ?Sized>(
    sys: &mut D,
    x: &mut [f64],
    grid: &StepGrid,
    mut observe: impl FnMut(&D, f64, &[f64]),
) -> Result<(), Diverged> {
    integrate_recorded(sys, x, grid, &mut [], |d, t, x, _| observe(d, t, x))
}

/// [`integrate`] with a recorder: at every grid point `observe(sys, t, x, row)` gets the row
/// [`Dynamics::derivatives_recorded`] filled at `(t, x)` in the evaluation that is also the first
/// RK stage of the step from there (one more evaluation at the last point). The signals are
/// those of the state observed, computed once. `row` is the caller's scratch, of the model's
/// row length (empty: nothing recorded, plain [`integrate`]).
pub fn integrate_recorded<D: Dynamics + ?Sized>(
    sys: &mut D,
    x: &mut [f64],
    grid: &StepGrid,
    row: &mut [f64],
    mut observe: impl FnMut(&D, f64, &[f64], &[f64]),
) -> Result<(), Diverged> {
    let mut rk = Rk4::new(sys.dim());
    let mut good = x.to_vec();
    let ts = grid.times();
    for w in ts.windows(2) {
        rk.first_stage(sys, w[0], x, row);
        observe(sys, w[0], x, row);
        good.copy_from_slice(x);
        rk.finish(sys, w[0], w[1] - w[0], x);
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            x.copy_from_slice(&good);
            return Err(Diverged {
                t_good_s: w[0],
                t_s: w[1],
                state: sys.state_name(i),
                cause: sys.diagnose(w[0], w[1], x),
            });
        }
        sys.after_step(w[1], x);
    }
    let last = ts[ts.len() - 1];
    if !row.is_empty() {
        rk.first_stage(sys, last, x, row);
    }
    observe(sys, last, x, row);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl Dynamics for Decay {
        fn dim(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
        }
    }

    #[test]
    fn breakpoints_land_on_the_grid_and_steps_stay_nominal() {
        let g = StepGrid::new(0.0, 3.0, 1e-3, &[1.0, 2.0, 2.0, 5.0]);
        assert_eq!(g.len(), 3001);
        assert!(g.times().contains(&1.0) && g.times().contains(&2.0));
        assert_eq!(*g.times().last().unwrap(), 3.0);
        let off = StepGrid::new(0.0, 1.0, 1e-3, &[0.5005]);
        assert!(off.times().contains(&0.5005));
        assert!(off.times().windows(2).all(|w| w[1] - w[0] <= 1e-3 + 1e-15));
    }

    #[test]
    fn rk4_is_fourth_order() {
        let run = |h: f64| {
            let g = StepGrid::new(0.0, 1.0, h, &[]);
            let mut x = [1.0];
            integrate(&mut Decay, &mut x, &g, |_, _, _| {}).unwrap();
            (x[0] - (-1.0_f64).exp()).abs()
        };
        let ratio = run(0.1) / run(0.05);
        assert!((ratio - 16.0).abs() < 1.0, "error ratio {ratio}");
    }

    /// dx/dt = x²: finite-time blow-up at t = 1/x₀.
    struct BlowUp;
    impl Dynamics for BlowUp {
        fn dim(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[0] * x[0];
        }
        fn state_name(&self, _i: usize) -> String {
            "x".into()
        }
    }

    #[test]
    fn a_grid_may_start_before_zero_and_keeps_its_breakpoints() {
        let g = StepGrid::new(-1.0, 2.0, 1e-3, &[-0.5, 0.0, 0.25]);
        assert_eq!(g.times()[0], -1.0);
        assert_eq!(*g.times().last().unwrap(), 2.0);
        assert!(g.times().contains(&-0.5) && g.times().contains(&0.0) && g.times().contains(&0.25));
        assert_eq!(g.len(), 3001);
    }

    #[test]
    fn a_state_that_blows_up_stops_the_run_at_its_time_with_the_last_good_state() {
        // x(t) = 1/(1/x₀ − t) with x₀ = 1e150 blows up at t ≈ 1e-150: RK4 overflows at once.
        let g = StepGrid::new(0.0, 1.0, 1e-3, &[]);
        let mut x = [1e150];
        let mut seen = 0;
        let err = integrate(&mut BlowUp, &mut x, &g, |_, _, _| seen += 1).unwrap_err();
        assert_eq!((err.t_good_s, err.t_s, err.state.as_str()), (0.0, 1e-3, "x"));
        assert_eq!(x[0], 1e150, "the last good state is kept");
        assert_eq!(seen, 1, "the failed step is not observed");
    }
}
