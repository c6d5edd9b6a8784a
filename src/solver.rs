//! The integrator: fixed-step RK4 (model-spec §11), with fourth-order Adams steps where their
//! own error check says they are as good, generic over the model.
//!
//! Every breakpoint (profile kink, event time, window edge) is placed exactly on the step grid:
//! the grid is laid segment by segment between breakpoints, each segment split into equal steps
//! no longer than the nominal step. With breakpoints on multiples of the step (the usual case),
//! every step is exactly the nominal one. Times are computed from the segment ends, never by
//! accumulation, so the grid is the same on every run. Nothing allocates inside a step, and the
//! trace is recorded from an evaluation the step needs anyway ([`integrate_recorded`]): the
//! signals of a state are computed once, by the evaluation at that state.
//!
//! **Two methods, one answer.** RK4 evaluates the model four times a step. Away from the
//! transients (the hold after a ramp, the slow waterway and governor: most of a case) the
//! derivatives of the last steps already say where the state goes. There a step is predicted by
//! fourth-order Adams–Bashforth from the last four derivatives (on equal steps, none across a
//! breakpoint, a clamp or a discrete switch of the model: [`Dynamics::discrete_state`]), and the
//! model is evaluated once, at the predicted end, with the recorder. The Adams–Moulton corrector
//! through that evaluation gives Milne's estimate of the prediction's local error; when it is
//! below [`AB_TOLERANCE`] × max(1, |x|) for every state, the prediction is the step and its
//! evaluation the next step's first stage and trace row: one evaluation a step instead of
//! four. Otherwise (a fast transient, a kink inside the step, the parasitic growth of a mode too
//! fast for the Adams method's stability region) the step is RK4 from the same first stage, and
//! the evaluation at the prediction is the only one wasted. The check is an evaluation at the
//! step's end, so whatever changes inside a step (a profile's kink, a timer's ramp) is seen
//! before the step is accepted. The choice depends on the numbers only: the same inputs give the
//! same steps and the same bytes. [`Method::Rk4`] takes RK4 at every step (the reference).
//!
//! Integration can fail: a state that becomes non-finite (a gain far too large, a bus that stops
//! solving) stops the run at the step where it happened, and [`integrate`] returns a
//! [`Diverged`] naming the time, the state and, where the model can tell, the likely cause.

use std::fmt;

/// A continuous-time model `dx/dt = f(t, x)` with an optional post-step hook for limiters
/// (clamp a state after the completed step) and discrete transitions.
pub trait Dynamics {
    fn dim(&self) -> usize;
    /// dx/dt at `(t, x)`. `x` and `dx` hold at least [`Dynamics::dim`] values: the integrator
    /// steps a state of 9 to 32 values on arrays of the next multiple of 8, zeros past the state
    /// (see [`integrate_with`]), so a model indexes its states and never takes the slices' length
    /// as its own.
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]);
    /// dx/dt at `(t, x)` and, in `row`, the signals a recorder keeps at the same point, from
    /// the same evaluation: [`integrate_recorded`] takes the first stage of every step from here,
    /// so a recorded signal is computed once and never recomputed for the trace. `row` is never
    /// empty here. The default records nothing.
    fn derivatives_recorded(&self, t: f64, x: &[f64], dx: &mut [f64], _row: &mut [f64]) {
        self.derivatives(t, x, dx);
    }
    fn after_step(&mut self, _t: f64, _x: &mut [f64]) {}
    /// A fingerprint of the model's discrete state (a trigger armed or fired, a support stage, a
    /// load switched on): whatever [`Dynamics::after_step`] switches besides `x`. When it changes
    /// across a step the derivatives before it no longer describe the model after it, and the
    /// integrator starts its history again. A model without discrete state keeps the default.
    fn discrete_state(&self) -> u64 {
        0
    }
    /// Whether [`Dynamics::after_step`] can still change anything (clamp a state, switch the
    /// discrete state). Once it says false (a model without a hook, or whose one-off event has
    /// fired) the integrator no longer calls the hook nor compares the state and the fingerprint
    /// across it. It may turn false only with a switch of [`Dynamics::discrete_state`] (the
    /// integrator asks again then) and never turns back. The default, true, is always right.
    fn hook_active(&self) -> bool {
        true
    }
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

/// One state-sized vector of the integrator: a `[f64; N]` with N at least the state's length
/// (every loop over it then has a length known to the compiler: unrolled or vectorised without
/// bounds checks, alias checks or a remainder), a `Vec<f64>` of the state's length for any state
/// ([`integrate_with`] chooses). The loops run over the whole buffer; the values past the state
/// stay zero (each step maps zeros to zeros, and they pass the Adams check), and the model is
/// only ever handed the state's part.
trait Buffer: AsRef<[f64]> + AsMut<[f64]> {
    fn zeros(dim: usize) -> Self;
}

impl<const N: usize> Buffer for [f64; N] {
    fn zeros(dim: usize) -> Self {
        debug_assert!(dim <= N);
        [0.0; N]
    }
}

impl Buffer for Vec<f64> {
    fn zeros(dim: usize) -> Self {
        vec![0.0; dim]
    }
}

/// RK4's stages after the first, and the scratch state they are evaluated at.
struct Stages<B> {
    k2: B,
    k3: B,
    k4: B,
    stage: B,
    /// The state's length (the buffers may be longer, see [`Buffer`]).
    dim: usize,
}

impl<B: Buffer> Stages<B> {
    fn new(dim: usize) -> Self {
        Self { k2: B::zeros(dim), k3: B::zeros(dim), k4: B::zeros(dim), stage: B::zeros(dim), dim }
    }

    /// The other three stages and the update of `x` from `t` to `t + h`, with the first stage
    /// `k1` evaluated at `(t, x)` ([`integrate_with`]'s is the newest derivative of its Adams
    /// history).
    fn finish<D: Dynamics + ?Sized>(&mut self, sys: &D, t: f64, h: f64, x: &mut [f64], k1: &[f64]) {
        let (k2, k3, k4, stage) = (self.k2.as_mut(), self.k3.as_mut(), self.k4.as_mut(), self.stage.as_mut());
        let d = self.dim;
        let half = 0.5 * h;
        axpy(stage, x, half, k1);
        sys.derivatives(t + half, &stage[..d], &mut k2[..d]);
        axpy(stage, x, half, k2);
        sys.derivatives(t + half, &stage[..d], &mut k3[..d]);
        axpy(stage, x, h, k3);
        sys.derivatives(t + h, &stage[..d], &mut k4[..d]);
        let sixth = h / 6.0;
        for ((((xi, &a), &b), &c), &d) in x.iter_mut().zip(k1).zip(&*k2).zip(&*k3).zip(&*k4) {
            *xi += sixth * (a + 2.0 * (b + c) + d);
        }
    }
}

/// RK4 scratch space for a state of fixed dimension.
pub struct Rk4 {
    k1: Vec<f64>,
    stages: Stages<Vec<f64>>,
}

impl Rk4 {
    pub fn new(dim: usize) -> Self {
        Self { k1: vec![0.0; dim], stages: Stages::new(dim) }
    }

    /// Advances `x` from `t` to `t + h`.
    pub fn step<D: Dynamics + ?Sized>(&mut self, sys: &D, t: f64, h: f64, x: &mut [f64]) {
        sys.derivatives(t, x, &mut self.k1);
        self.stages.finish(sys, t, h, x, &self.k1);
    }
}

/// `out = x + a·k`, element by element (slices of one length: no bounds checks, no allocation).
#[inline]
fn axpy(out: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    for ((s, &xi), &ki) in out.iter_mut().zip(x).zip(k) {
        *s = xi + a * ki;
    }
}

/// dx/dt at `(t, x)` into `dx`, with the recorded signals of that point in `row` (none when
/// `row` is empty).
#[inline]
fn evaluate<D: Dynamics + ?Sized>(sys: &D, t: f64, x: &[f64], dx: &mut [f64], row: &mut [f64]) {
    if row.is_empty() {
        sys.derivatives(t, x, dx);
    } else {
        sys.derivatives_recorded(t, x, dx, row);
    }
}

/// Bound of the Adams step's estimated local error, relative to max(1, |x|) of each state (the
/// states are per-unit quantities, heads, angles and energies of order one): a step whose
/// estimate is larger is taken by RK4. 1e-10 is below RK4's own local error on the fastest
/// transient of the bundled units at 1 ms (a 20-ms converter lag after a kink: (h/τ)⁵/120 ≈
/// 3e-9 of its transient), not on smooth motion: on a 1.6 Hz swing the accepted steps' error
/// is 40 times RK4's (6.4e-10 against 1.5e-11 of a response of order one over 2 s at 1 ms). Both
/// are far below what the step itself costs on the bundled events, whose kinks set RK4's error
/// (its own difference between 1 ms and 0.5 ms is up to 1e-3 of a score): against RK4 at every
/// step every bundled technology stays within 1.7e-9 of its rating at every sample and every
/// score within 3.5e-8 (measured; `tests/it/invariants.rs` asserts 1e-6). The first bound,
/// 1e-12, sat at the rounding of the derivatives and sent a third of the steps of a ramp (the
/// converter lag ringing down after each kink) and the fixed-speed machine's whole swing back to
/// RK4. Where the Adams steps keep being refused (a swing too fast for them at the step), the
/// tries back off ([`MAX_BACKOFF`]) and the default costs at most a few percent more than RK4.
pub const AB_TOLERANCE: f64 = 1e-10;

/// How a run's steps are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// RK4, with Adams steps where their error estimate allows (the default).
    #[default]
    Adaptive,
    /// RK4 at every step (the reference: model-spec §11's classical scheme).
    Rk4,
}

/// Adams–Bashforth 4 weights of f_n, f_{n−1}, f_{n−2}, f_{n−3}.
const AB4: [f64; 4] = [55.0 / 24.0, -59.0 / 24.0, 37.0 / 24.0, -9.0 / 24.0];
/// Milne's device: the predictor's local error is 251/270 of corrector − predictor.
const MILNE: f64 = 251.0 / 270.0;

/// Buffers of the history's ring: a power of two above the four derivatives and the free buffer,
/// so that an index wraps by a mask.
const RING: usize = 8;

/// The last four derivatives on the grid, newest first, how many of them are usable, and a free
/// buffer for the next, in a ring of [`RING`] buffers: f_{n−j} is `f[(head + j) % RING]`, the
/// free buffer the one before f_n. Every evaluation on the grid (a step's first stage, the Adams
/// step's check at its end) writes its derivatives into the free buffer; taking them as the
/// newest moves the head onto it, and no derivative is copied or swapped.
struct History<B> {
    f: [B; RING],
    /// Index of f_n in `f`.
    head: usize,
    /// How many consecutive derivatives on steps of length `h` are held (0..=4).
    valid: usize,
    h: f64,
    /// The tolerance of a step's length against `h`, 1e-9·h (set with it).
    tol: f64,
}

impl<B: Buffer> History<B> {
    fn new(dim: usize) -> Self {
        Self { f: std::array::from_fn(|_| B::zeros(dim)), head: 0, valid: 0, h: 0.0, tol: 0.0 }
    }

    /// Index in `f` of the free buffer.
    fn free_at(&self) -> usize {
        (self.head + RING - 1) % RING
    }

    /// The free buffer, where the next evaluation on the grid writes its derivatives.
    fn free(&mut self) -> &mut [f64] {
        let i = self.free_at();
        self.f[i].as_mut()
    }

    /// Takes the derivatives in the free buffer as f_n, reached by a step of length `h_prev` (0:
    /// the history starts again here).
    fn push(&mut self, h_prev: f64) {
        self.head = self.free_at();
        // The usual case first: one more step of the same length.
        if h_prev > 0.0 && self.valid > 1 && !((h_prev - self.h).abs() > self.tol) {
            self.valid = (self.valid + 1).min(4);
        } else if !(h_prev > 0.0) || self.valid == 0 {
            self.valid = 1;
        } else {
            (self.h, self.tol) = (h_prev, 1e-9 * h_prev);
            self.valid = 2;
        }
    }

    /// f_{n−j}.
    fn at(&self, j: usize) -> &[f64] {
        self.f[(self.head + j) % RING].as_ref()
    }
}

/// Most steps taken by RK4 without trying Adams after a refused try (see [`Adams::try_step`]).
const MAX_BACKOFF: u32 = 8;

/// The Adams step's history and scratch.
struct Adams<B> {
    history: History<B>,
    predicted: B,
    /// The state's length (the buffers may be longer, see [`Buffer`]).
    dim: usize,
    /// Steps still to take by RK4 before the next try, and how many the last refusal set.
    skip: u32,
    backoff: u32,
}

impl<B: Buffer> Adams<B> {
    fn new(dim: usize) -> Self {
        Self { history: History::new(dim), predicted: B::zeros(dim), dim, skip: 0, backoff: 0 }
    }

    /// Predicts the step of length `h` from `x` to `t_next`, evaluates the model there (the
    /// derivatives into the history's free buffer, the recorded signals into `row` unless it is
    /// empty) and, when Milne's estimate is within [`AB_TOLERANCE`] for every state, takes it:
    /// `x` becomes the prediction, the free buffer holds its derivatives, `row` the row of the
    /// new state, and the result is true. Otherwise `x` is left as it was.
    fn try_step<D: Dynamics + ?Sized>(&mut self, sys: &D, t_next: f64, h: f64, x: &mut [f64], row: &mut [f64]) -> bool {
        let hist = &mut self.history;
        if hist.valid < 4 || (h - hist.h).abs() > hist.tol {
            (self.skip, self.backoff) = (0, 0);
            return false;
        }
        // After a refused try the next ones would likely be refused too (a transient rings on
        // for tens of steps), each an evaluation wasted beside RK4's four: skip 1, 2, 4, then 8
        // tries while they keep being refused.
        if self.skip > 0 {
            self.skip -= 1;
            return false;
        }
        // Every slice cut to the buffers' length: the loops know their bounds.
        let n = x.len();
        // The ring's indices, taken once: f_n … f_{n−3} and the free buffer.
        let (head, free) = (hist.head, hist.free_at());
        let ring = &mut hist.f;
        let predicted = &mut self.predicted.as_mut()[..n];
        {
            let at = |j: usize| &ring[(head + j) % RING].as_ref()[..n];
            let (f0, f1, f2, f3) = (at(0), at(1), at(2), at(3));
            // The oldest derivative first: f_n, the one the last evaluation has just given, joins
            // the sum last, so the step waits on one product and one addition after it, not three.
            for (((((p, &xi), a), b), c), d) in predicted.iter_mut().zip(&*x).zip(f0).zip(f1).zip(f2).zip(f3) {
                *p = xi + h * (AB4[3] * d + AB4[2] * c + AB4[1] * b + AB4[0] * a);
            }
        }
        let d = self.dim;
        evaluate(sys, t_next, &predicted[..d], &mut ring[free].as_mut()[..d], row);
        let at = |j: usize| &ring[(head + j) % RING].as_ref()[..n];
        let (f0, f1, f2, f3, k) = (at(0), at(1), at(2), at(3), at(RING - 1));
        // Corrector − predictor is (9h/24)·(f_{n+1} − 4f_n + 6f_{n−1} − 4f_{n−2} + f_{n−3}), the
        // AM4 and AB4 weights subtracted: the fourth difference of the derivatives, without the
        // cancellation of x in (x + …) − (x + …).
        let scale = MILNE * 9.0 / 24.0 * h;
        // Every state is tested (no early exit: the loop stays branch-free).
        let accepted =
            predicted.iter().zip(k).zip(f0).zip(f1).zip(f2).zip(f3).fold(true, |ok, (((((&p, &k), a), b), c), d)| {
                let fourth = (k + d) - 4.0 * (a + c) + 6.0 * b;
                // A non-finite value fails the test: RK4 then takes the step (and the run stops
                // there, naming the state).
                ok & p.is_finite() & ((scale * fourth).abs() <= AB_TOLERANCE * p.abs().max(1.0))
            });
        if accepted {
            x.copy_from_slice(predicted);
            self.backoff = 0;
        } else {
            self.backoff = (2 * self.backoff).clamp(1, MAX_BACKOFF);
            self.skip = self.backoff;
        }
        accepted
    }
}

/// The time grid of a run: `start = t_0 < t_1 < … < t_n = end`, with every breakpoint on it.
#[derive(Debug, Clone, PartialEq)]
pub struct StepGrid {
    times: Vec<f64>,
    /// Indices of the grid points that are breakpoints (the end excluded), ascending.
    breaks: Vec<usize>,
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
        let mut breaks = Vec::with_capacity(cuts.len());
        for &b in &cuts {
            let n = ((b - a) / step - 1e-9).ceil().max(1.0) as usize;
            // The index as an f64 from an i32 where the segment allows (always, short of 2³¹
            // steps): the same exact value, converted two at a time by one instruction (from a
            // usize, six instructions for two).
            if let Ok(n_i32) = i32::try_from(n) {
                times.extend((1..n_i32).map(|i| a + (b - a) * f64::from(i) / n as f64));
            } else {
                times.extend((1..n).map(|i| a + (b - a) * i as f64 / n as f64));
            }
            breaks.push(times.len());
            times.push(b);
            a = b;
        }
        breaks.pop();
        Self { times, breaks }
    }

    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The times, moved out of the grid (no copy): a trace's time column.
    pub fn into_times(self) -> Vec<f64> {
        self.times
    }

    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}

/// Where the rows of a recorded integration go ([`integrate_recorded`]): the evaluation at grid
/// point `k` that is also the first RK stage of the step from there (or the Adams step's check
/// at its end) writes the signals of that point ([`Dynamics::derivatives_recorded`]) into
/// `row(k)`. A row may be written more than once (an Adams step refused, or a clamp that moved
/// the state it evaluated: the point is evaluated again); its last write is from the state
/// observed at `k`. Points are asked for in order, never one back, and once `row(k + 1)` is
/// asked for, the rows up to `k` are final.
pub trait Recorder {
    /// The row of grid point `k`, of the model's row length (empty: nothing recorded).
    fn row(&mut self, k: usize) -> &mut [f64];
}

/// Records nothing: the evaluations are [`Dynamics::derivatives`].
impl Recorder for () {
    fn row(&mut self, _k: usize) -> &mut [f64] {
        &mut []
    }
}

/// Rows the recorder gathers before it moves them into the columns (a block of 24 channels is
/// 48 KiB).
const ROWS_PER_BLOCK: usize = 256;

/// The recorder of a simulation: every channel's column (a trace's: frequency, power, speed,
/// then the model's), filled from a block of rows at a time. The model writes each row into the
/// block directly, and a block that is complete is transposed into the columns while it stays in
/// cache.
pub struct ColumnRecorder {
    width: usize,
    block: Vec<f64>,
    /// Grid index of the block's first row.
    first: usize,
    columns: Vec<Vec<f64>>,
}

impl ColumnRecorder {
    /// A recorder into `columns`, one per value of a row, each empty and with room for every
    /// grid point (so that no step allocates): they grow as blocks are moved in.
    pub fn new(columns: Vec<Vec<f64>>) -> Self {
        debug_assert!(columns.iter().all(Vec::is_empty), "a recorder's columns start empty");
        let width = columns.len();
        Self { width, block: vec![0.0; ROWS_PER_BLOCK * width], first: 0, columns }
    }

    /// Moves the first `rows` rows of the block into the columns, four columns a pass over the
    /// rows: all grown first, each row's four values are read together and written in place.
    /// A pass costs its loop's test and pointers every row whatever its width, so wider passes
    /// share them (a column alone costs most of what three do); four rather than two saved only
    /// 2 k instructions of the 10-s fixed-speed case's 256 k (its 7 columns: 4 + 3 where they were
    /// 2 + 2 + 3), 23 k on the 10-s two-unit station's. The passes end on two or three columns,
    /// never one: five left take three, then two.
    /// Out of line, so that [`Recorder::row`] is small enough to be inlined into the
    /// integrator's step.
    #[inline(never)]
    fn flush(&mut self, rows: usize) {
        let w = self.width;
        let block = &self.block[..rows * w];
        let mut j = 0;
        let mut cols = &mut self.columns[..];
        while !cols.is_empty() {
            let take = if cols.len() == 5 { 3 } else { cols.len().min(4) };
            let (now, rest) = cols.split_at_mut(take);
            match now {
                [a, b, c, d] => {
                    let at = a.len();
                    for col in [&mut *a, &mut *b, &mut *c, &mut *d] {
                        col.resize(at + rows, 0.0);
                    }
                    let cells = a[at..].iter_mut().zip(&mut b[at..]).zip(&mut c[at..]).zip(&mut d[at..]);
                    for ((((a, b), c), d), r) in cells.zip(block.chunks_exact(w)) {
                        (*a, *b, *c, *d) = (r[j], r[j + 1], r[j + 2], r[j + 3]);
                    }
                }
                [a, b, c] => {
                    let at = a.len();
                    for col in [&mut *a, &mut *b, &mut *c] {
                        col.resize(at + rows, 0.0);
                    }
                    let cells = a[at..].iter_mut().zip(&mut b[at..]).zip(&mut c[at..]);
                    for (((a, b), c), r) in cells.zip(block.chunks_exact(w)) {
                        (*a, *b, *c) = (r[j], r[j + 1], r[j + 2]);
                    }
                }
                [a, b] => {
                    let at = a.len();
                    a.resize(at + rows, 0.0);
                    b.resize(at + rows, 0.0);
                    for ((a, b), r) in a[at..].iter_mut().zip(&mut b[at..]).zip(block.chunks_exact(w)) {
                        (*a, *b) = (r[j], r[j + 1]);
                    }
                }
                [a] => a.extend(block.chunks_exact(w).map(|r| r[j])),
                _ => unreachable!("passes of one to four columns"),
            }
            j += take;
            cols = rest;
        }
    }

    /// The columns, with the rows of the points up to `last` moved in.
    pub fn finish(mut self, last: usize) -> Vec<Vec<f64>> {
        self.flush(last + 1 - self.first);
        self.columns
    }
}

impl Recorder for ColumnRecorder {
    #[inline]
    fn row(&mut self, k: usize) -> &mut [f64] {
        // The rows before `k` are final: a block is complete when its successor's first row is
        // asked for.
        if k == self.first + ROWS_PER_BLOCK {
            self.flush(ROWS_PER_BLOCK);
            self.first = k;
        }
        let at = (k - self.first) * self.width;
        &mut self.block[at..at + self.width]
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
    observe: impl FnMut(&D, f64, &[f64]),
) -> Result<(), Diverged> {
    integrate_recorded(sys, x, grid, &mut (), observe)
}

/// [`integrate`] with a [`Recorder`]: the row of every grid point is filled by the evaluation at
/// that point that is also the first RK stage of the step from there (one more evaluation at the
/// last point), so the signals are those of the state observed, computed once.
pub fn integrate_recorded<D: Dynamics + ?Sized, R: Recorder + ?Sized>(
    sys: &mut D,
    x: &mut [f64],
    grid: &StepGrid,
    rec: &mut R,
    observe: impl FnMut(&D, f64, &[f64]),
) -> Result<(), Diverged> {
    integrate_with(sys, x, grid, rec, Method::default(), observe)
}

/// [`integrate_recorded`] with the steps taken by `method`.
pub fn integrate_with<D: Dynamics + ?Sized, R: Recorder + ?Sized>(
    sys: &mut D,
    x: &mut [f64],
    grid: &StepGrid,
    rec: &mut R,
    method: Method,
    observe: impl FnMut(&D, f64, &[f64]),
) -> Result<(), Diverged> {
    assert_eq!(x.len(), sys.dim(), "the state has the model's dimension");
    // A state of up to 8 values is stepped on arrays of its own size, one of up to 32 on arrays
    // of the next multiple of 8 (zeros past the state); a larger one on vectors. The same
    // operations on the state's values either way.
    match x.len() {
        1 => steps::<[f64; 1], _, _>(sys, x, grid, rec, method, observe),
        2 => steps::<[f64; 2], _, _>(sys, x, grid, rec, method, observe),
        3 => steps::<[f64; 3], _, _>(sys, x, grid, rec, method, observe),
        4 => steps::<[f64; 4], _, _>(sys, x, grid, rec, method, observe),
        5 => steps::<[f64; 5], _, _>(sys, x, grid, rec, method, observe),
        6 => steps::<[f64; 6], _, _>(sys, x, grid, rec, method, observe),
        7 => steps::<[f64; 7], _, _>(sys, x, grid, rec, method, observe),
        8 => steps::<[f64; 8], _, _>(sys, x, grid, rec, method, observe),
        9..=16 => steps::<[f64; 16], _, _>(sys, x, grid, rec, method, observe),
        17..=24 => steps::<[f64; 24], _, _>(sys, x, grid, rec, method, observe),
        25..=32 => steps::<[f64; 32], _, _>(sys, x, grid, rec, method, observe),
        _ => steps::<Vec<f64>, _, _>(sys, x, grid, rec, method, observe),
    }
}

/// [`integrate_with`] on buffers `B` (see [`Buffer`]): the state is stepped in a buffer of its
/// own and written back to `x` at the end (on failure, the last good state).
fn steps<B: Buffer, D: Dynamics + ?Sized, R: Recorder + ?Sized>(
    sys: &mut D,
    x_io: &mut [f64],
    grid: &StepGrid,
    rec: &mut R,
    method: Method,
    mut observe: impl FnMut(&D, f64, &[f64]),
) -> Result<(), Diverged> {
    let dim = x_io.len();
    let mut rk = Stages::<B>::new(dim);
    let mut adams = Adams::<B>::new(dim);
    let (mut state, mut good) = (B::zeros(dim), B::zeros(dim));
    state.as_mut()[..dim].copy_from_slice(x_io);
    let x = state.as_mut();
    // Whether the history's free buffer and the recorder's row of (t, x) already hold the
    // evaluation at (t, x): an accepted Adams step's.
    let mut evaluated = false;
    // Length of the step that reached x with the history still smooth (0: start it again).
    let mut h_prev = 0.0;
    // The grid points that are breakpoints, ascending, and the next of them (usize::MAX: none).
    let mut breaks = grid.breaks.iter().copied();
    let mut next_break = breaks.next().unwrap_or(usize::MAX);
    // The model's discrete state as the last post-step hook left it (only the hook switches it),
    // and whether the hook can still change anything.
    let mut fingerprint = sys.discrete_state();
    let mut hooked = sys.hook_active();
    let ts = grid.times();
    let adaptive = method == Method::Adaptive;
    for (n, w) in ts.windows(2).enumerate() {
        let (t, t_next) = (w[0], w[1]);
        if !evaluated {
            evaluate(sys, t, &x[..dim], &mut adams.history.free()[..dim], rec.row(n));
        }
        observe(sys, t, &x[..dim]);
        if n == next_break {
            h_prev = 0.0;
            next_break = breaks.next().unwrap_or(usize::MAX);
        }
        let h = t_next - t;
        // The evaluation at (t, x) becomes f_n: the first RK stage, and the Adams step's newest.
        adams.history.push(h_prev);
        evaluated = adaptive && adams.try_step(sys, t_next, h, x, rec.row(n + 1));
        // An accepted Adams step is finite (a non-finite value fails its check); RK4's is checked.
        if !evaluated {
            good.as_mut().copy_from_slice(x);
            rk.finish(sys, t, h, x, adams.history.at(0));
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                x_io.copy_from_slice(&good.as_ref()[..dim]);
                return Err(Diverged {
                    t_good_s: t,
                    t_s: t_next,
                    state: sys.state_name(i),
                    cause: sys.diagnose(t, t_next, x_io),
                });
            }
        }
        // The post-step hook, while it can still change anything. A clamp that moved the state or
        // a discrete switch breaks the history's smoothness, and the evaluation at the prediction
        // no longer describes the state observed.
        let same = !hooked || {
            // The state before the hook: an accepted prediction is still in `adams.predicted`.
            let unhooked: &[f64] = if evaluated {
                adams.predicted.as_ref()
            } else {
                rk.stage.as_mut().copy_from_slice(x);
                rk.stage.as_ref()
            };
            sys.after_step(t_next, &mut x[..dim]);
            let before = std::mem::replace(&mut fingerprint, sys.discrete_state());
            if fingerprint == before {
                // Bit by bit, without an early exit: the comparison vectorises.
                unhooked.iter().zip(x.iter()).fold(true, |ok, (a, b)| ok & (a.to_bits() == b.to_bits()))
            } else {
                hooked = sys.hook_active();
                false
            }
        };
        if same {
            h_prev = h;
        } else {
            h_prev = 0.0;
            evaluated = false;
        }
    }
    let last = ts.len() - 1;
    if !evaluated {
        let row = rec.row(last);
        // Without a recorder the last point needs no evaluation.
        if !row.is_empty() {
            sys.derivatives_recorded(ts[last], &x[..dim], &mut adams.history.free()[..dim], row);
        }
    }
    observe(sys, ts[last], &x[..dim]);
    x_io.copy_from_slice(&x[..dim]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The recorder's columns are its rows transposed, as a column at a time gave them (the
    /// passes of two and three columns they replaced too): at every width to 13 (passes of four,
    /// three and two, and the one column alone), over whole blocks and a last one cut short.
    #[test]
    fn the_recorder_transposes_its_rows_at_every_width() {
        for width in 1..=13 {
            for n in [1, 7, ROWS_PER_BLOCK, ROWS_PER_BLOCK + 1, 3 * ROWS_PER_BLOCK - 5] {
                let value = |k: usize, c: usize| (k * 100 + c) as f64 + 0.25;
                let mut rec = ColumnRecorder::new(vec![Vec::new(); width]);
                for k in 0..n {
                    for (c, v) in rec.row(k).iter_mut().enumerate() {
                        *v = value(k, c);
                    }
                }
                let columns = rec.finish(n - 1);
                let expected: Vec<Vec<f64>> = (0..width).map(|c| (0..n).map(|k| value(k, c)).collect()).collect();
                assert_eq!(columns, expected, "{width} columns, {n} rows");
            }
        }
    }

    struct Decay;
    impl Dynamics for Decay {
        fn dim(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
        }
    }

    /// A damped oscillator (ω = 10 rad/s, ζ = 0.2, the machine's swing) driven by an input
    /// with a kink at `kink_s` that is not a breakpoint, and a discrete switch: when x₀ first
    /// crosses `switch_at`, after_step turns on a ramp of the forcing (continuous in value, so
    /// only its slope changes). Counts its evaluations.
    struct Driven {
        kink_s: f64,
        switch_at: f64,
        switched_s: Option<f64>,
        evaluations: std::cell::Cell<usize>,
    }
    impl Driven {
        fn new(kink_s: f64, switch_at: f64) -> Self {
            Self { kink_s, switch_at, switched_s: None, evaluations: std::cell::Cell::new(0) }
        }
    }
    impl Dynamics for Driven {
        fn dim(&self) -> usize {
            2
        }
        fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            self.evaluations.set(self.evaluations.get() + 1);
            let input = 0.5 * (t - self.kink_s).max(0.0) + self.switched_s.map_or(0.0, |t0| 2.0 * (t - t0));
            dx[0] = x[1];
            dx[1] = -100.0 * x[0] - 4.0 * x[1] + 100.0 * input;
        }
        fn after_step(&mut self, t: f64, x: &mut [f64]) {
            if self.switched_s.is_none() && x[0] > self.switch_at {
                self.switched_s = Some(t);
            }
        }
        fn discrete_state(&self) -> u64 {
            self.switched_s.map_or(0, f64::to_bits)
        }
    }

    fn driven(method: Method, kink_s: f64, switch_at: f64) -> (Vec<[f64; 2]>, usize, Option<f64>) {
        driven_at(method, kink_s, switch_at, 1e-3)
    }

    fn driven_at(method: Method, kink_s: f64, switch_at: f64, h: f64) -> (Vec<[f64; 2]>, usize, Option<f64>) {
        let mut sys = Driven::new(kink_s, switch_at);
        let g = StepGrid::new(0.0, 20.0, h, &[]);
        let mut x = [0.0, 0.0];
        let mut out = Vec::new();
        integrate_with(&mut sys, &mut x, &g, &mut (), method, |_, _, x| out.push([x[0], x[1]])).unwrap();
        (out, sys.evaluations.get(), sys.switched_s)
    }

    /// The default takes one evaluation a step where the motion is smooth (here once the swing
    /// has rung down, about 2 s after each disturbance) and agrees with RK4 at every step within
    /// 1e-7 (of a response of order one), under a fiftieth of RK4's own difference between 1 ms
    /// and 0.5 ms, through a kink of its input inside a step (1.0005 s, not on the grid) and a
    /// discrete switch of the model.
    #[test]
    fn adams_steps_agree_with_rk4_through_kinks_and_switches_at_half_the_cost() {
        let (rk, rk_evals, rk_switch) = driven(Method::Rk4, 1.0005, 0.3);
        let (ad, ad_evals, ad_switch) = driven(Method::Adaptive, 1.0005, 0.3);
        let (rk_half, _, _) = driven_at(Method::Rk4, 1.0005, 0.3, 5e-4);
        assert_eq!(rk_evals, 4 * 20_000);
        assert!(
            rk_switch.is_some() && rk_switch == ad_switch,
            "the switch at the same step: {rk_switch:?} {ad_switch:?}"
        );
        let apart = |a: &[[f64; 2]], b: &[[f64; 2]], stride: usize| {
            a.iter()
                .zip(b.iter().step_by(stride))
                .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
                .fold(0.0, f64::max)
        };
        let (worst, own) = (apart(&rk, &ad, 1), apart(&rk, &rk_half, 2));
        // RK4's own difference between 1 ms and 0.5 ms is 2e-6 here; the Adams steps move the
        // answer by 1.5e-8.
        assert!(worst < 1e-7 && worst < own / 50.0, "largest difference from RK4: {worst:e} (RK4's own: {own:e})");
        assert!(ad_evals < rk_evals / 2, "{ad_evals} evaluations against RK4's {rk_evals}");
    }

    /// A state is stepped on arrays of its size, on longer arrays (zeros past it) or on vectors:
    /// the same operations on its values, so the same bits, step by step, through the Adams
    /// steps, their refusals and the switch.
    #[test]
    fn arrays_padded_arrays_and_vectors_step_to_the_same_bits() {
        let run = |storage: usize| {
            let mut sys = Driven::new(1.0005, 0.3);
            let g = StepGrid::new(0.0, 20.0, 1e-3, &[]);
            let mut x = [0.0, 0.0];
            let mut out = Vec::new();
            let observe = |_: &Driven, _: f64, x: &[f64]| out.push(x.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
            let method = Method::Adaptive;
            match storage {
                2 => steps::<[f64; 2], _, _>(&mut sys, &mut x, &g, &mut (), method, observe),
                8 => steps::<[f64; 8], _, _>(&mut sys, &mut x, &g, &mut (), method, observe),
                _ => steps::<Vec<f64>, _, _>(&mut sys, &mut x, &g, &mut (), method, observe),
            }
            .unwrap();
            (out, sys.evaluations.get(), x)
        };
        let on_vectors = run(0);
        assert_eq!(run(2), on_vectors);
        assert_eq!(run(8), on_vectors);
    }

    /// Without the switch's fingerprint (a model that forgets [`Dynamics::discrete_state`]) the
    /// step after the switch would be extrapolated from derivatives of the model before it; the
    /// evaluation at the predicted end still sees the new forcing and refuses the step.
    #[test]
    fn a_switch_the_model_does_not_declare_is_still_caught_by_the_check() {
        struct Silent(Driven);
        impl Dynamics for Silent {
            fn dim(&self) -> usize {
                2
            }
            fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
                self.0.derivatives(t, x, dx);
            }
            fn after_step(&mut self, t: f64, x: &mut [f64]) {
                self.0.after_step(t, x);
            }
        }
        let run = |method| {
            let mut sys = Silent(Driven::new(1.0005, 0.3));
            let g = StepGrid::new(0.0, 6.0, 1e-3, &[]);
            let mut x = [0.0, 0.0];
            integrate_with(&mut sys, &mut x, &g, &mut (), method, |_, _, _| {}).unwrap();
            x
        };
        let (a, b) = (run(Method::Rk4), run(Method::Adaptive));
        assert!((a[0] - b[0]).abs() < 1e-8 && (a[1] - b[1]).abs() < 1e-8, "{a:?} vs {b:?}");
    }

    /// Adams steps are fourth order too: halving the step from 1 ms divides the error on a smooth
    /// motion by 16 (the steps taken by RK4 near the start are as well). At 4 ms against 2 ms
    /// the ratio is 2.3: at 4 ms no Adams step is accepted (the result is RK4's to the bit), at
    /// 2 ms some are, and their error is larger than RK4's there.
    #[test]
    fn the_default_is_fourth_order() {
        let run = |h: f64| {
            let mut sys = Driven::new(-1.0, f64::INFINITY);
            let g = StepGrid::new(0.0, 2.0, h, &[]);
            let mut x = [0.0, 0.0];
            integrate_with(&mut sys, &mut x, &g, &mut (), Method::Adaptive, |_, _, _| {}).unwrap();
            x[0]
        };
        let fine = run(1e-4);
        let (e1, e2) = ((run(1e-3) - fine).abs(), (run(5e-4) - fine).abs());
        assert!(e1 > 0.0 && e2 > 0.0);
        let ratio = e1 / e2;
        assert!(ratio > 8.0, "error ratio {ratio} ({e1:e}, {e2:e})");
    }

    /// A swing the Adams steps cannot take at this step (the driven oscillator, ω = 10 rad/s, its
    /// ramp from 0 s, at 4 ms) costs no more than RK4: after a refused try the next ones are skipped, 1, 2, 4 and
    /// then 8 at a time. Trying every step cost 2 429 evaluations against RK4's 2 000.
    #[test]
    fn refused_tries_are_not_repeated_at_every_step() {
        let evaluations = |method| {
            let mut sys = Driven::new(0.0, f64::INFINITY);
            let g = StepGrid::new(0.0, 2.0, 4e-3, &[]);
            integrate_with(&mut sys, &mut [0.0, 0.0], &g, &mut (), method, |_, _, _| {}).unwrap();
            sys.evaluations.get()
        };
        let (rk4, default) = (evaluations(Method::Rk4), evaluations(Method::Adaptive));
        assert_eq!(rk4, 2000);
        assert!(default <= rk4 + rk4 / 50, "{default} evaluations against RK4's {rk4}");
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

    /// The times are `a + (b − a)·i/n` with `i` and `n` converted from usize, to the bit,
    /// whichever integer type the grid converts its index from.
    #[test]
    fn the_grid_times_are_the_segment_formula_to_the_bit() {
        for (start, end, step, breaks) in [
            (0.0, 10.0, 1e-3, &[1.0, 2.0, 3.0][..]),
            (-5.0, 100.0, 1e-3, &[0.137, 3.3][..]),
            (2.5, 12.0, 7e-4, &[2.75, 7.0, 7.001][..]),
            (0.0, 1.0, 0.3, &[][..]),
        ] {
            let g = StepGrid::new(start, end, step, breaks);
            let mut cuts: Vec<f64> = breaks.iter().copied().filter(|&b| b > start && b < end).collect();
            cuts.push(end);
            let mut expected = vec![start];
            let mut a: f64 = start;
            for b in cuts {
                let n = ((b - a) / step - 1e-9).ceil().max(1.0) as usize;
                expected.extend((1..n).map(|i| a + (b - a) * i as f64 / n as f64));
                expected.push(b);
                a = b;
            }
            let bits = |t: &[f64]| t.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(g.times()), bits(&expected), "{start}..{end} by {step}");
        }
    }

    #[test]
    fn rk4_is_fourth_order() {
        let run = |h: f64| {
            let g = StepGrid::new(0.0, 1.0, h, &[]);
            let mut x = [1.0];
            integrate_with(&mut Decay, &mut x, &g, &mut (), Method::Rk4, |_, _, _| {}).unwrap();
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
