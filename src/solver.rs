//! The integrator: classical fixed-step RK4 (model-spec §11), generic over the model.
//!
//! Every breakpoint (profile kink, event time, window edge) is placed exactly on the step grid:
//! the grid is laid segment by segment between breakpoints, each segment split into equal steps
//! no longer than the nominal step. With breakpoints on multiples of the step (the usual case),
//! every step is exactly the nominal one. Times are computed from the segment ends, never by
//! accumulation, so the grid is the same on every run. Nothing allocates inside a step.

/// A continuous-time model `dx/dt = f(t, x)` with an optional post-step hook for limiters
/// (clamp a state after the completed step) and discrete transitions.
pub trait Dynamics {
    fn dim(&self) -> usize;
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]);
    fn after_step(&mut self, _t: f64, _x: &mut [f64]) {}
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
        let half = 0.5 * h;
        sys.derivatives(t, x, &mut self.k1);
        for ((s, &xi), &k) in self.stage.iter_mut().zip(x.iter()).zip(&self.k1) {
            *s = xi + half * k;
        }
        sys.derivatives(t + half, &self.stage, &mut self.k2);
        for ((s, &xi), &k) in self.stage.iter_mut().zip(x.iter()).zip(&self.k2) {
            *s = xi + half * k;
        }
        sys.derivatives(t + half, &self.stage, &mut self.k3);
        for ((s, &xi), &k) in self.stage.iter_mut().zip(x.iter()).zip(&self.k3) {
            *s = xi + h * k;
        }
        sys.derivatives(t + h, &self.stage, &mut self.k4);
        let sixth = h / 6.0;
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += sixth * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
    }
}

/// The time grid of a run: `0 = t_0 < t_1 < … < t_n = duration`, with every breakpoint on it.
#[derive(Debug, Clone, PartialEq)]
pub struct StepGrid {
    times: Vec<f64>,
}

impl StepGrid {
    /// Lays the grid. `step` and `duration` must be positive; breakpoints outside
    /// `(0, duration)` are ignored.
    pub fn new(duration: f64, step: f64, breakpoints: &[f64]) -> Self {
        let mut cuts: Vec<f64> = breakpoints.iter().copied().filter(|&b| b > 0.0 && b < duration).collect();
        cuts.push(duration);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * duration.max(1.0));
        let mut times = Vec::with_capacity((duration / step).ceil() as usize + cuts.len() + 1);
        times.push(0.0);
        let mut a = 0.0;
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
pub fn integrate<D: Dynamics + ?Sized>(
    sys: &mut D,
    x: &mut [f64],
    grid: &StepGrid,
    mut observe: impl FnMut(&D, f64, &[f64]),
) {
    let mut rk = Rk4::new(sys.dim());
    let ts = grid.times();
    observe(sys, ts[0], x);
    for w in ts.windows(2) {
        rk.step(sys, w[0], w[1] - w[0], x);
        sys.after_step(w[1], x);
        observe(sys, w[1], x);
    }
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
        let g = StepGrid::new(3.0, 1e-3, &[1.0, 2.0, 2.0, 5.0]);
        assert_eq!(g.len(), 3001);
        assert!(g.times().contains(&1.0) && g.times().contains(&2.0));
        assert_eq!(*g.times().last().unwrap(), 3.0);
        let off = StepGrid::new(1.0, 1e-3, &[0.5005]);
        assert!(off.times().contains(&0.5005));
        assert!(off.times().windows(2).all(|w| w[1] - w[0] <= 1e-3 + 1e-15));
    }

    #[test]
    fn rk4_is_fourth_order() {
        let run = |h: f64| {
            let g = StepGrid::new(1.0, h, &[]);
            let mut x = [1.0];
            integrate(&mut Decay, &mut x, &g, |_, _, _| {});
            (x[0] - (-1.0_f64).exp()).abs()
        };
        let ratio = run(0.1) / run(0.05);
        assert!((ratio - 16.0).abs() < 1.0, "error ratio {ratio}");
    }
}
