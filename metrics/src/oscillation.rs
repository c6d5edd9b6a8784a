//! The dominant electromechanical mode of a power response, and whether there is one.
//!
//! A variable-projection least-squares fit: the signal over the span is modelled as a
//! polynomial background plus one damped sinusoid, `Σ c_k·u^k + e^{−σt}(a·cos ωt + b·sin ωt)`.
//! For each (σ, ω) the linear coefficients follow by least squares, so only the mode's two
//! nonlinear parameters are searched (a grid, then Levenberg–Marquardt on the projected residual).
//! The background is an orthonormal polynomial basis, so a grid candidate's fit is one pass over
//! its two columns and a 2 × 2 solve, for every degree at once (a refined fit's takes two passes,
//! which keep the digits of columns close to the background, then its residuals); the columns
//! are carried from sample to sample by one complex (or hyperbolic) multiplication, exact every
//! 16 samples (the grid's, which only rank its candidates, two samples at a time throughout).
//! What the grids need of a series' shape alone (its length, step and basis), not of its signal,
//! is computed once per shape on a thread and kept for the next window of that shape (a plan).
//! The background is a straight line, or up to a quadratic on a ramp (a curving ramp) and up to a
//! cubic after a load step (the grid's governor response), each further term kept only where it
//! divides the residual by [`TERM_RATIO`]: the background a signal needs and no more, so neither a
//! curve bends the mode nor a spare term eats part of a swing.
//!
//! The fit runs on means over full 10 ms boxes (on traces sampled faster than that): a box mean
//! of a damped exponential is the same exponential times a constant, and of a polynomial a
//! polynomial of the same degree, so the resampling keeps the model exact while it filters
//! recorder noise and keeps a 1 ms grid from pushing the poles onto the unit circle.
//!
//! A mode is reported only when the signal shows one ([`NoMode`] says why not):
//! at least [`MIN_CYCLES`] cycles of it in the span; the damped sinusoid must leave at most
//! 1/[`APERIODIC_RATIO`] of the residual that the best pair of real exponentials (or their
//! critically damped limit) leaves (an overdamped curve is fitted as well by two real poles, an
//! oscillation is not); its reduction of the background-only residual must be significant
//! (F-test at [`SIGNIFICANCE`]); and its amplitude must stand above the recorder noise and above
//! 1 % of the signal's range.
//!
//! What does not live here: which span of the trace is fitted (window.rs), verdicts.

use crate::numeric::{index_at_or_before, interpolate_from};
use statrs::distribution::{ContinuousCDF, FisherSnedecor};
use std::cell::{OnceCell, RefCell};
use std::f64::consts::PI;
use std::fmt;
use std::rc::Rc;
use wide::f64x2;

/// A mode needs at least this many of its cycles inside the fitted span.
pub const MIN_CYCLES: f64 = 1.0;
/// The damped sinusoid must explain the signal this many times better (residual sum of squares)
/// than two real exponentials or their critically damped limit, the aperiodic model with as many
/// parameters.
pub const APERIODIC_RATIO: f64 = 4.0;
/// Level of the F-test of the mode against the background alone.
pub const SIGNIFICANCE: f64 = 0.01;
/// The amplitude must exceed this multiple of the recorder's noise (σ of one sample).
pub const NOISE_FACTOR: f64 = 2.0;
/// ... and this fraction of the signal's range over the span.
pub const MIN_RELATIVE_AMPLITUDE: f64 = 0.01;
/// A further background term is kept only when it divides the residual by at least this.
pub const TERM_RATIO: f64 = 4.0;
/// Box length of the resampling, s.
const BOX_S: f64 = 0.01;
/// Fewest resampled points a fit needs.
const MIN_POINTS: usize = 18;
/// At most this many resampled points (longer spans get longer boxes).
const MAX_POINTS: usize = 400;
/// Highest mode frequency searched, Hz (electromechanical modes are below 3 Hz).
const MAX_HZ: f64 = 10.0;

/// Frequency (damped, Hz), damping ratio and size of a fitted mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub damped_hz: f64,
    pub natural_hz: f64,
    pub damping_ratio: f64,
    /// Envelope of the mode at the start of the span, in the signal's unit.
    pub amplitude: f64,
    /// Cycles of the damped frequency inside the span.
    pub cycles: f64,
}

/// What the mode rides on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Background {
    /// Up to a quadratic: the forced response to a ramp, straight or curving.
    Ramp,
    /// Up to a cubic: the slow exponentials of a grid's governor after a load step.
    LoadStep,
}

impl Background {
    fn degree(self) -> usize {
        match self {
            Self::Ramp => 2,
            Self::LoadStep => 3,
        }
    }
}

/// Why no mode is reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoMode {
    /// The span holds too few resampled points for the fit.
    TooFewPoints { points: usize, needed: usize },
    /// The search found no damped sinusoid at all.
    NoFit,
    /// The fitted mode completes fewer than [`MIN_CYCLES`] cycles in the span.
    FewCycles { damped_hz: f64, cycles: f64 },
    /// Two real exponentials fit nearly as well: the curve is aperiodic (overdamped).
    Aperiodic { damped_hz: f64, ratio: f64 },
    /// The mode does not reduce the background-only residual significantly.
    Insignificant { damped_hz: f64, explained: f64 },
    /// The mode's amplitude is lost in the noise or negligible against the signal.
    Small { damped_hz: f64, amplitude: f64, floor: f64 },
}

impl fmt::Display for NoMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::TooFewPoints { points, needed } => {
                write!(f, "{points} resampled points in the window, the mode fit needs {needed}")
            }
            Self::NoFit => write!(f, "no damped sinusoid fits the window"),
            Self::FewCycles { damped_hz, cycles } if cycles < 0.5 => write!(
                f,
                "the curve is aperiodic: the best-fitting damped sinusoid flattens to {damped_hz:.3} Hz \
                 ({cycles:.2} cycles in the window)"
            ),
            Self::FewCycles { damped_hz, cycles } => write!(
                f,
                "the best fit, {damped_hz:.3} Hz, completes only {cycles:.2} cycles in the window (at least \
                 {MIN_CYCLES} needed)"
            ),
            Self::Aperiodic { damped_hz, ratio } => write!(
                f,
                "the curve is aperiodic: two real exponentials fit it within a factor {ratio:.2} of the best \
                 damped sinusoid ({damped_hz:.3} Hz); {APERIODIC_RATIO} is needed"
            ),
            Self::Insignificant { damped_hz, explained } => write!(
                f,
                "the best fit, {damped_hz:.3} Hz, explains {:.1} % of what the background leaves, not significant \
                 at {} %",
                100.0 * explained,
                100.0 * SIGNIFICANCE
            ),
            Self::Small { damped_hz, amplitude, floor } => write!(
                f,
                "the best fit, {damped_hz:.3} Hz, has an amplitude of {amplitude:.3}, below {floor:.3} (the noise \
                 or 1 % of the signal's range)"
            ),
        }
    }
}

/// Background terms of the highest background (a cubic: u⁰ … u³).
const MAX_POWERS: usize = 4;
/// Samples between exact evaluations of a column's exponential: in between, each sample is the
/// one before times the step's factor (a complex one for a sinusoid), so a column costs one
/// multiplication per sample and its rounding stays within that of 16 products.
const RESYNC: usize = 16;

/// The resampled signal, `x[j]` at `t_j = j·dt` from the span's start, with what every candidate
/// of the search shares: an orthonormal basis of the polynomial background up to the
/// background's degree and the signal's coordinates on it. The basis is nested (its first
/// `d + 1` columns span the polynomials of degree `d`), so one pass over a candidate's columns
/// serves every degree, and a least-squares fit on the background plus two columns reduces to a
/// 2 × 2 system on the columns' parts outside the background.
struct Series {
    x: Vec<f64>,
    dt: f64,
    /// Row `j` of the basis (the highest degree's `D + 1` columns, then zeros): fixed-size rows
    /// keep every loop over them unrolled.
    q: Vec<[f64; MAX_POWERS]>,
    /// `D + 1`: the fit's passes ([`Sums::of`], [`project`]) take only these columns of a row (the
    /// zeros after them add nothing).
    powers: usize,
    /// `q_k·x`, the part `x⊥` of `x` outside the whole basis (its residuals on it) and `|x⊥|²`.
    qx: [f64; MAX_POWERS],
    x_perp: Vec<f64>,
    x_out: f64,
    /// The basis and `x⊥` (last) of rows `2i` and `2i + 1` side by side, for every full pair: the
    /// two lanes of the grid's pass ([`grid_sums`]), each one aligned two-lane load.
    pairs: Vec<[f64x2; MAX_POWERS + 1]>,
}

impl Series {
    fn new(x: Vec<f64>, dt: f64, max_degree: usize) -> Self {
        let n = x.len();
        let powers = max_degree + 1;
        // Gram–Schmidt of u⁰ … u^D (u from −1 to 1), twice over for orthogonality to rounding.
        let u: Vec<f64> = (0..n).map(|j| 2.0 * j as f64 / (n - 1) as f64 - 1.0).collect();
        let mut power = vec![1.0; n];
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(powers);
        for _ in 0..powers {
            let mut v = power.clone();
            for _ in 0..2 {
                for q in &cols {
                    let c = dot(q, &v);
                    for (vj, qj) in v.iter_mut().zip(q) {
                        *vj -= c * qj;
                    }
                }
            }
            let norm = dot(&v, &v).sqrt();
            for vj in &mut v {
                *vj /= norm;
            }
            cols.push(v);
            for (p, uj) in power.iter_mut().zip(&u) {
                *p *= uj;
            }
        }
        let q: Vec<[f64; MAX_POWERS]> = (0..n)
            .map(|j| {
                let mut row = [0.0; MAX_POWERS];
                row.iter_mut().zip(&cols).for_each(|(r, c)| *r = c[j]);
                row
            })
            .collect();
        let mut qx = [0.0; MAX_POWERS];
        for (k, c) in cols.iter().enumerate() {
            qx[k] = dot(c, &x);
        }
        let x_perp: Vec<f64> = x.iter().zip(&q).map(|(&xj, row)| xj - dot4(row, &qx)).collect();
        let x_out = x_perp.iter().map(|v| v.powi(2)).sum();
        let pairs = q
            .chunks_exact(2)
            .zip(x_perp.chunks_exact(2))
            .map(|(rows, xp)| {
                let mut pair = [f64x2::ZERO; MAX_POWERS + 1];
                for (k, lanes) in pair.iter_mut().take(MAX_POWERS).enumerate() {
                    *lanes = f64x2::new([rows[0][k], rows[1][k]]);
                }
                pair[MAX_POWERS] = f64x2::new([xp[0], xp[1]]);
                pair
            })
            .collect();
        Self { x, dt, q, powers, qx, x_perp, x_out, pairs }
    }

    fn len(&self) -> usize {
        self.x.len()
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A basis row's value with the coefficients `beta` (zero beyond the degree).
fn dot4(row: &[f64; MAX_POWERS], beta: &[f64; MAX_POWERS]) -> f64 {
    row[0] * beta[0] + row[1] * beta[1] + row[2] * beta[2] + row[3] * beta[3]
}

/// The same on the first `P` columns, the same number where the rest are zero.
fn row_dot<const P: usize>(row: &[f64; MAX_POWERS], beta: &[f64; MAX_POWERS]) -> f64 {
    (1..P).fold(row[0] * beta[0], |sum, k| sum + row[k] * beta[k])
}

/// What a least-squares fit on the background plus the columns `c` and `d` needs of them: their
/// coordinates on the basis, and the products of their parts outside the whole basis (`c⊥`,
/// `d⊥`, from their residuals on it) with each other and with the signal. A lower degree's
/// products add back the basis columns above it, sums of the coordinates' squares: no
/// difference of two large numbers, where `c·c − Σ q_k·c²` would lose the digits of a column
/// that lies close to the background (a slow exponential on a cubic: 5 % of the residual).
#[derive(Clone, Copy)]
struct Sums {
    qc: [f64; MAX_POWERS],
    qd: [f64; MAX_POWERS],
    cc: f64,
    cd: f64,
    dd: f64,
    cx: f64,
    dx: f64,
}

/// A column's coordinates on the first `P` columns of the basis (the rest: zero).
fn coordinates<const P: usize>(s: &Series, c: &[f64]) -> [f64; MAX_POWERS] {
    let mut qc = [0.0; MAX_POWERS];
    for (&cj, row) in c.iter().zip(&s.q) {
        for k in 0..P {
            qc[k] += row[k] * cj;
        }
    }
    qc
}

/// A column's part outside the basis, from its residuals on it (`qc`: its coordinates).
fn outside<'a, const P: usize>(
    s: &'a Series,
    c: &'a [f64],
    qc: &'a [f64; MAX_POWERS],
) -> impl Iterator<Item = f64> + 'a {
    c.iter().zip(&s.q).map(move |(&cj, row)| cj - row_dot::<P>(row, qc))
}

impl Sums {
    /// The coordinates of `c` and `d`, then the products of their parts outside the basis.
    fn of(s: &Series, c: &[f64], d: &[f64]) -> Self {
        if s.powers == 3 {
            Self::on::<3>(s, c, d)
        } else {
            Self::on::<MAX_POWERS>(s, c, d)
        }
    }

    /// [`Sums::of`] on a basis of `P` columns.
    fn on<const P: usize>(s: &Series, c: &[f64], d: &[f64]) -> Self {
        debug_assert_eq!((c.len(), d.len()), (s.len(), s.len()), "columns of the series' length");
        // Both columns' coordinates (as `coordinates` gives them) in one pass.
        let (mut qc, mut qd) = ([0.0; MAX_POWERS], [0.0; MAX_POWERS]);
        for (row, (&cj, &dj)) in s.q.iter().zip(c.iter().zip(d)) {
            for (k, &v) in row.iter().enumerate().take(P) {
                qc[k] += v * cj;
                qd[k] += v * dj;
            }
        }
        let mut m = Self { qc, qd, cc: 0.0, cd: 0.0, dd: 0.0, cx: 0.0, dx: 0.0 };
        // The parts outside the basis two rows at a time, from the rows' pair in `s.pairs` (one
        // load a column and one packed multiplication for both rows; each row's numbers those of
        // `outside`), while the products are still added row after row: 27 instructions a row on
        // a ramp's basis, 30 one row at a time.
        let on_pair = |q: &[f64; MAX_POWERS], pair: &[f64x2; MAX_POWERS + 1], v: &[f64]| {
            let dot = (1..P).fold(pair[0] * f64x2::splat(q[0]), |sum, k| sum + pair[k] * f64x2::splat(q[k]));
            (f64x2::new([v[0], v[1]]) - dot).to_array()
        };
        let pairs = s.pairs.iter().zip(c.chunks_exact(2).zip(d.chunks_exact(2))).zip(s.x.chunks_exact(2));
        for ((pair, (c, d)), x) in pairs {
            let ([c0, c1], [d0, d1]) = (on_pair(&qc, pair, c), on_pair(&qd, pair, d));
            m.add(c0, d0, x[0]);
            m.add(c1, d1, x[1]);
        }
        let n = s.len();
        if n % 2 == 1 {
            let (c, d) = (c[n - 1] - row_dot::<P>(&s.q[n - 1], &qc), d[n - 1] - row_dot::<P>(&s.q[n - 1], &qd));
            m.add(c, d, s.x[n - 1]);
        }
        m
    }

    /// Adds a row's products of the columns' parts outside the basis, `c` and `d`, with each
    /// other and with the signal `x`.
    #[inline]
    fn add(&mut self, c: f64, d: f64, x: f64) {
        self.cc += c * c;
        self.cd += c * d;
        self.dd += d * d;
        self.cx += c * x;
        self.dx += d * x;
    }

    /// The coefficients of `c` and `d` in the fit on the background of `degree` (the 2 × 2 normal
    /// equations of their parts outside it) and the residual sum of squares those equations give,
    /// `|x⊥|² − b·G⁻¹·b` (exact in exact arithmetic; within the rounding of `|x⊥|²` here, enough
    /// to rank a search's candidates, while a fit's own residuals come from its rows); `None` when
    /// the columns are dependent on each other and the background, or the sums are not finite.
    fn solve(&self, s: &Series, degree: usize) -> Option<([f64; 2], f64)> {
        let above = degree + 1..MAX_POWERS;
        let add = |base: f64, a: &[f64; MAX_POWERS], b: &[f64; MAX_POWERS]| {
            above.clone().fold(base, |sum, k| sum + a[k] * b[k])
        };
        let g00 = add(self.cc, &self.qc, &self.qc);
        let g01 = add(self.cd, &self.qc, &self.qd);
        let g11 = add(self.dd, &self.qd, &self.qd);
        let b0 = add(self.cx, &self.qc, &s.qx);
        let b1 = add(self.dx, &self.qd, &s.qx);
        let x_out = add(s.x_out, &s.qx, &s.qx);
        let det = g00 * g11 - g01 * g01;
        if !(g00 > 0.0 && g11 > 0.0 && det > 0.0) {
            return None;
        }
        let (a, b) = ((g11 * b0 - g01 * b1) / det, (g00 * b1 - g01 * b0) / det);
        let rss = x_out - (a * b0 + b * b1);
        // Below zero only by rounding, on a fit that leaves nothing.
        (a.is_finite() && b.is_finite() && rss.is_finite()).then_some(([a, b], rss.max(0.0)))
    }
}

/// The least share `|c⊥|²/|c|²` of a column outside the basis for which [`OnePass`] takes its
/// products from differences: their rounding is about 1e-15 of `|x|²` over that share (3e-11 at
/// 3.6e-5, the least share on the 800 000 candidates of 7 200 test fits), so at this share at most
/// 1e-10 of `|x|²` in a candidate's residual.
const WELL_OUTSIDE: f64 = 1e-5;

/// The sums of [`Sums`] from one pass over the rows: the coordinates of `c` and `d` on the basis
/// and their products with each other and with `x⊥`. The outside parts' products follow from
/// `c⊥·d⊥ = c·d − qc·qd` and `c⊥·x = c·x⊥`; the first loses the digits of a column close to the
/// background (what [`Sums::of`] avoids), so there are none where `|c⊥|²` or `|d⊥|²` is below
/// [`WELL_OUTSIDE`] of its column's square. Only the grid ranks candidates by these; a fit's own
/// coefficients and residuals come from [`Sums::of`] and its rows.
type OnePass = Moments<f64>;

/// The sums a pass over the rows adds for a candidate's columns `c` and `d`: their products with
/// each basis column (`qc`, `qd`), with each other and with `x⊥`. On `f64` they are [`OnePass`];
/// on [`f64x2`] the grid's two lanes ([`Lanes`]).
#[derive(Default)]
struct Moments<T> {
    qc: [T; MAX_POWERS],
    qd: [T; MAX_POWERS],
    cc: T,
    cd: T,
    dd: T,
    cx: T,
    dx: T,
}

impl OnePass {
    /// Adds a row: its basis values, `x⊥` and the columns' values there.
    #[inline]
    fn add(&mut self, row: &[f64; MAX_POWERS], x_perp: f64, c: f64, d: f64) {
        for (k, &v) in row.iter().enumerate() {
            self.qc[k] += v * c;
            self.qd[k] += v * d;
        }
        self.cc += c * c;
        self.cd += c * d;
        self.dd += d * d;
        self.cx += c * x_perp;
        self.dx += d * x_perp;
    }

    /// The products of the parts outside the basis, where both columns stand far enough from it.
    fn sums(&self) -> Option<Sums> {
        let (qc, qd) = (&self.qc, &self.qd);
        let cc = self.cc - dot4(qc, qc);
        let dd = self.dd - dot4(qd, qd);
        let well = cc >= WELL_OUTSIDE * self.cc && dd >= WELL_OUTSIDE * self.dd;
        well.then(|| Sums { qc: *qc, qd: *qd, cc, cd: self.cd - dot4(qc, qd), dd, cx: self.cx, dx: self.dx })
    }
}

/// Least-squares fit of `x` on the background of `degree` plus the columns `c` and `d`: the
/// residuals, each computed from its row, into `res` and the two columns' coefficients; `None`
/// when the columns are dependent or a residual is not finite.
fn project(s: &Series, degree: usize, c: &[f64], d: &[f64], res: &mut Vec<f64>) -> Option<[f64; 2]> {
    if s.powers == 3 {
        project_on::<3>(s, degree, c, d, res)
    } else {
        project_on::<MAX_POWERS>(s, degree, c, d, res)
    }
}

/// [`project`] on a basis of `P` columns.
fn project_on<const P: usize>(s: &Series, degree: usize, c: &[f64], d: &[f64], res: &mut Vec<f64>) -> Option<[f64; 2]> {
    let sums = Sums::on::<P>(s, c, d);
    let ([a, b], _) = sums.solve(s, degree)?;
    // The background's coefficients on the basis (zero beyond `degree`).
    let mut beta = [0.0; MAX_POWERS];
    for (k, bk) in beta.iter_mut().enumerate().take(degree + 1) {
        *bk = s.qx[k] - a * sums.qc[k] - b * sums.qd[k];
    }
    res.resize(s.len(), 0.0);
    let mut finite = true;
    for (r, ((&xj, row), (&cj, &dj))) in res.iter_mut().zip(s.x.iter().zip(&s.q).zip(c.iter().zip(d))) {
        *r = xj - row_dot::<P>(row, &beta) - a * cj - b * dj;
        finite &= r.is_finite();
    }
    finite.then_some([a, b])
}

fn sum_sq(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// Residual sum of squares of the background of `degree` alone, each residual from its row.
fn background_rss(s: &Series, degree: usize) -> f64 {
    let mut beta = [0.0; MAX_POWERS];
    beta[..=degree].copy_from_slice(&s.qx[..=degree]);
    s.x.iter().zip(&s.q).map(|(&xj, row)| (xj - dot4(row, &beta)).powi(2)).sum()
}

/// The two columns of the candidate mode, reused by every candidate of a search.
#[derive(Default)]
struct Columns {
    c: Vec<f64>,
    d: Vec<f64>,
}

impl Columns {
    /// The damped sinusoid `e^{−σt}·cos ωt`, `e^{−σt}·sin ωt` at `t_j = j·dt`, `n` samples.
    fn sinusoid(&mut self, n: usize, dt: f64, sigma: f64, omega: f64) {
        let exact = |j: usize| {
            let tj = j as f64 * dt;
            let e = (-sigma * tj).exp();
            let (sin, cos) = (omega * tj).sin_cos();
            [e * cos, e * sin]
        };
        let [zr, zi] = exact(1);
        fill(&mut self.c, &mut self.d, n, exact, |[re, im]| [re * zr - im * zi, re * zi + im * zr], |v| v);
    }

    /// Two real exponentials of rates `μ ± δ`, as the basis of the same span that stays one at
    /// `δ = 0`: `e^{−μt}·cosh δt` and `e^{−μt}·sinh(δt)/δ` (`t·e^{−μt}` at `δ = 0`, the
    /// critically damped pair). Both by the hyperbolic rotation from one sample to the next (at
    /// `δ = 0` a rotation that keeps cosh at 1 and adds `dt` to `t`, carried as just that).
    fn real_pair(&mut self, n: usize, dt: f64, mu: f64, delta: f64) {
        let z = (-mu * dt).exp();
        if delta == 0.0 {
            // The critically damped pair, where the rival's search mostly runs (the same numbers
            // as the rotation's).
            let exact = |j: usize| {
                let tj = j as f64 * dt;
                [(-mu * tj).exp(), tj]
            };
            fill(&mut self.c, &mut self.d, n, exact, |[e, t]| [e * z, t + dt], |[e, t]| [e, e * t]);
            return;
        }
        let shc = |t: f64| (delta * t).sinh() / delta;
        let (ch, sh) = ((delta * dt).cosh(), shc(dt));
        let kappa = delta * delta;
        let exact = |j: usize| {
            let tj = j as f64 * dt;
            [(-mu * tj).exp(), (delta * tj).cosh(), shc(tj)]
        };
        let next = |[e, cosh, sinh]: [f64; 3]| [e * z, cosh * ch + kappa * sinh * sh, sinh * ch + cosh * sh];
        fill(&mut self.c, &mut self.d, n, exact, next, |[e, cosh, sinh]| [e * cosh, e * sinh]);
    }
}

/// `n` samples of two columns from a state that `exact(j)` gives at any sample and `next` carries
/// to the one after: exact at every [`RESYNC`]-th sample, carried in between; `out` maps a state
/// to the two columns' values.
fn fill<S: Copy>(
    c: &mut Vec<f64>,
    d: &mut Vec<f64>,
    n: usize,
    exact: impl Fn(usize) -> S,
    next: impl Fn(S) -> S,
    out: impl Fn(S) -> [f64; 2],
) {
    c.resize(n, 0.0);
    d.resize(n, 0.0);
    for (b, (cb, db)) in c.chunks_mut(RESYNC).zip(d.chunks_mut(RESYNC)).enumerate() {
        let mut state = exact(b * RESYNC);
        for (cj, dj) in cb.iter_mut().zip(db.iter_mut()) {
            [*cj, *dj] = out(state);
            state = next(state);
        }
    }
}

/// `e^{−λ·j·dt}` for `j < n` into `out`, by the same blocks as [`fill`].
fn exponential(out: &mut Vec<f64>, n: usize, dt: f64, lambda: f64) {
    let z = (-lambda * dt).exp();
    out.resize(n, 0.0);
    for (b, block) in out.chunks_mut(RESYNC).enumerate() {
        let mut e = (-lambda * (b * RESYNC) as f64 * dt).exp();
        for v in block {
            *v = e;
            e *= z;
        }
    }
}

/// Minimises the sum of squares of the residuals that `residuals(p, out)` writes (false when
/// there are none) over two parameters from `start` by Levenberg–Marquardt (forward-difference
/// Jacobian); returns the parameters and the sum. The residuals depend on `p` only through
/// `effective(p)`: a difference step that leaves it alone (the rival's δ² below 0) is a zero
/// column of the Jacobian, taken as such without evaluating the residuals again.
fn minimise(
    residuals: &mut dyn FnMut([f64; 2], &mut Vec<f64>) -> bool,
    effective: fn([f64; 2]) -> [f64; 2],
    start: [f64; 2],
    scale: [f64; 2],
    line_search: bool,
) -> ([f64; 2], f64) {
    let (mut r, mut rt) = (Vec::new(), Vec::new());
    let mut rq = [Vec::new(), Vec::new()];
    if !residuals(start, &mut r) {
        return (start, f64::INFINITY);
    }
    let mut p = start;
    let mut f0 = sum_sq(&r);
    let mut lambda = 1e-3;
    for _ in 0..60 {
        let mut h = [0.0; 2];
        for (k, rq) in rq.iter_mut().enumerate() {
            h[k] = 1e-7 * scale[k].max(p[k].abs());
            let mut q = p;
            q[k] += h[k];
            if effective(q) == effective(p) {
                rq.clone_from(&r);
            } else if !residuals(q, rq) {
                return (p, f0);
            }
        }
        // JᵀJ and Jᵀr, each Jacobian entry `(r(p + h_k) − r(p))/h_k` summed as it is formed.
        let (mut a00, mut a01, mut a11, mut g0, mut g1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for ((&r0, &r1), &rj) in rq[0].iter().zip(&rq[1]).zip(&r) {
            let (j0, j1) = ((r0 - rj) / h[0], (r1 - rj) / h[1]);
            a00 += j0 * j0;
            a01 += j0 * j1;
            a11 += j1 * j1;
            g0 += j0 * rj;
            g1 += j1 * rj;
        }
        let mut improved = false;
        while lambda < 1e10 {
            let (d0, d1) = (a00 * (1.0 + lambda) + 1e-300, a11 * (1.0 + lambda) + 1e-300);
            let det = d0 * d1 - a01 * a01;
            if !(det > 0.0) {
                lambda *= 10.0;
                continue;
            }
            let step = [-(d1 * g0 - a01 * g1) / det, -(d0 * g1 - a01 * g0) / det];
            let trial = [p[0] + step[0], p[1] + step[1]];
            if residuals(trial, &mut rt) {
                let mut f1 = sum_sq(&rt);
                if f1 < f0 {
                    let mut trial = trial;
                    // The parabola through f0, its slope along the step and f1: where a
                    // Gauss–Newton step overshoots or falls short (a large residual's curvature
                    // that JᵀJ misses), one more evaluation at its minimum saves the iterations of
                    // a zigzag.
                    let slope = 2.0 * (g0 * step[0] + g1 * step[1]);
                    let curvature = f1 - f0 - slope;
                    if line_search && slope < 0.0 && curvature > 0.0 {
                        let alpha = (-slope / (2.0 * curvature)).min(4.0);
                        let better = [p[0] + alpha * step[0], p[1] + alpha * step[1]];
                        if !(0.7..=1.5).contains(&alpha) && residuals(better, &mut rq[0]) {
                            let fa = sum_sq(&rq[0]);
                            if fa < f1 {
                                (trial, f1) = (better, fa);
                                std::mem::swap(&mut rt, &mut rq[0]);
                            }
                        }
                    }
                    let converged = f0 - f1 <= 1e-12 * f0;
                    p = trial;
                    std::mem::swap(&mut r, &mut rt);
                    f0 = f1;
                    lambda = (lambda * 0.1).max(1e-12);
                    improved = !converged;
                    break;
                }
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (p, f0)
}

/// The start of the search for each background degree `1..=max_degree` (index `degree − 1`): the
/// best (σ, ω) of a grid over frequency and damping and its residual sum of squares. One pass
/// over the rows per candidate gives every background's fit ([`grid_sums`]); where the series'
/// shape has been searched before on this thread, the candidates' sums that do not depend on the
/// signal are the plan's ([`GridCandidate`]), and the pass sums only the signal's products
/// ([`signal_sums`]), the same numbers. Out of line, as is the rare fallback: the pass, the
/// search's hottest loop, compiles to the same code whatever its callers become (inlined into a
/// larger body, it once took 60 % more instructions, spilling registers).
#[inline(never)]
fn sinusoid_grid(s: &Series, plan: &Plan, max_degree: usize, omega_lo: f64, omega_hi: f64) -> Vec<([f64; 2], f64)> {
    debug_assert!(plan.fits(s) && plan.key.omega_lo == omega_lo.to_bits() && plan.key.omega_hi == omega_hi.to_bits());
    let mut best = vec![([0.0, omega_lo], f64::INFINITY); max_degree];
    let mut cols = Columns::default();
    let mut rank = |p: [f64; 2], sums: Option<Sums>| {
        let sums = sums.unwrap_or_else(|| two_passes(s, p, &mut cols));
        for (degree, best) in (1..=max_degree).zip(best.iter_mut()) {
            let r = sums.solve(s, degree).map_or(f64::INFINITY, |(_, rss)| rss);
            if r < best.1 {
                *best = (p, r);
            }
        }
    };
    if let Some(known) = plan.grid.get() {
        for c in known {
            rank(c.p, c.sums.map(|partial| signal_sums(s, c, partial)));
        }
        return best;
    }
    let steps = 40;
    let mut learned = Vec::new();
    for i in 0..=steps {
        let omega = omega_lo * (omega_hi / omega_lo).powf(f64::from(i) / f64::from(steps));
        for zeta in [0.05, 0.2, 0.45] {
            let p = [zeta / (1.0_f64 - zeta * zeta).sqrt() * omega, omega];
            let walk = Walk::new(s.dt, p[0], omega);
            // The basis of a ramp has three columns, of a load step four.
            let (one, last) = if max_degree == 2 { grid_sums::<3>(s, &walk) } else { grid_sums::<4>(s, &walk) };
            let sums = one.sums();
            learned.push(GridCandidate { p, walk, last, sums: sums.map(Sums::without_signal) });
            rank(p, sums);
        }
    }
    // Set once: nothing else searches with this plan between the `get` above and here.
    let set = plan.grid.set(learned);
    debug_assert!(set.is_ok(), "a plan's grid is learned once");
    best
}

/// The two passes of [`Sums::of`] on the closed-form columns of the candidate `p`, into `cols`.
#[cold]
#[inline(never)]
fn two_passes(s: &Series, p: [f64; 2], cols: &mut Columns) -> Sums {
    cols.sinusoid(s.len(), s.dt, p[0], p[1]);
    Sums::of(s, &cols.c, &cols.d)
}

/// The sums of [`OnePass`] in two lanes, the even rows' in one and the odd rows' in the other
/// (added at the end), as [`f64x2`] vectors: one packed multiplication or addition serves both
/// lanes, and SSE2's `mulpd`/`addpd`/`subpd` are the scalar IEEE operations lane by lane, so each
/// lane's numbers are those of the same steps on plain `f64`. Left to itself on `[f64; 2]` lanes,
/// LLVM pairs a row's cosine with its sine instead and spends as many shuffles as arithmetic (58
/// instructions a pair of rows on a ramp's basis, 45 as vectors).
type Lanes = Moments<f64x2>;

impl Lanes {
    /// Adds a pair of rows' products with the first `P` columns of the basis.
    #[inline]
    fn add_basis<const P: usize>(&mut self, pair: &[f64x2; MAX_POWERS + 1], re: f64x2, im: f64x2) {
        // The first column of the basis is a constant: the columns' sums, times it at the end.
        self.qc[0] += re;
        self.qd[0] += im;
        for (k, &v) in pair.iter().enumerate().take(P).skip(1) {
            self.qc[k] += v * re;
            self.qd[k] += v * im;
        }
    }

    /// Adds a pair of rows' products of the columns with each other and with `x⊥`.
    #[inline]
    fn add_products(&mut self, pair: &[f64x2; MAX_POWERS + 1], re: f64x2, im: f64x2) {
        self.cx += pair[MAX_POWERS] * re;
        self.dx += pair[MAX_POWERS] * im;
        self.cc += re * re;
        self.cd += re * im;
        self.dd += im * im;
    }

    /// The sums of both lanes added: the even rows' and the odd rows' of [`OnePass`].
    fn total(&self) -> OnePass {
        OnePass {
            qc: self.qc.map(lane_sum),
            qd: self.qd.map(lane_sum),
            cc: lane_sum(self.cc),
            cd: lane_sum(self.cd),
            dd: lane_sum(self.dd),
            cx: lane_sum(self.cx),
            dx: lane_sum(self.dx),
        }
    }
}

/// A two-lane sum's lanes added: the even rows' and the odd rows'.
fn lane_sum(a: f64x2) -> f64 {
    let [even, odd] = a.to_array();
    even + odd
}

/// Walks the candidate's columns over the pairs of rows, both lanes carried by the complex
/// multiplication by `(wr, wi)` from `(re, im)` at the first pair, and hands each pair and the
/// columns' values there to `add`; returns the columns' values after the last pair. Every walk
/// from the same start computes the same numbers, so two walks that sum different things see the
/// same columns.
#[inline]
fn walk_pairs(
    s: &Series,
    (mut re, mut im): (f64x2, f64x2),
    (wr, wi): (f64x2, f64x2),
    mut add: impl FnMut(&[f64x2; MAX_POWERS + 1], f64x2, f64x2),
) -> (f64x2, f64x2) {
    for pair in &s.pairs {
        add(pair, re, im);
        (re, im) = (re * wr - im * wi, re * wi + im * wr);
    }
    (re, im)
}

/// A grid candidate's columns `e^{−σt}·cos ωt`, `e^{−σt}·sin ωt` as the pass walks them: their
/// values at the first pair of rows (rows 0 and 1, as two lanes) and the complex factor
/// `e^{(−σ + iω)·2dt}` from one pair to the next.
#[derive(Clone, Copy)]
struct Walk {
    start: (f64x2, f64x2),
    w: (f64x2, f64x2),
}

impl Walk {
    fn new(dt: f64, sigma: f64, omega: f64) -> Self {
        let step = |t: f64| {
            let (sin, cos) = (omega * t).sin_cos();
            let e = (-sigma * t).exp();
            [e * cos, e * sin]
        };
        let (first, [wr, wi]) = (step(dt), step(2.0 * dt));
        Self {
            start: (f64x2::new([1.0, first[0]]), f64x2::new([0.0, first[1]])),
            w: (f64x2::splat(wr), f64x2::splat(wi)),
        }
    }
}

/// The one pass ([`OnePass`]) over the grid candidate `e^{−σt}·cos ωt`, `e^{−σt}·sin ωt` on the
/// first `P` columns of the basis, two rows at a time ([`Lanes`]), each lane's columns carried
/// from pair to pair by one complex multiplication ([`Walk`]) and never restarted (within 4e-14
/// of the envelope over 400 rows: enough to rank the candidates); also the columns' values after
/// the last pair (the last row's, on an odd number of rows). On a ramp's basis (three columns)
/// one walk over the rows sums everything; on a load step's (four), the thirteen sums and the two
/// columns no longer fit in the 16 vector registers of x86_64, and one walk that holds them all
/// spills and shuffles registers (74 instructions a pair of rows): the basis's sums and the
/// products are then two walks (34 and 27), each carrying the columns anew.
fn grid_sums<const P: usize>(s: &Series, walk: &Walk) -> (OnePass, [f64; 2]) {
    let (start, w) = (walk.start, walk.w);
    let mut lanes = Lanes::default();
    let (re, im) = if P <= 3 {
        // Products first, and those with `x⊥` first among them: the order in which the register
        // allocator keeps all fifteen vectors with a single spill (47 or 49 instructions a pair
        // in the other orders tried).
        walk_pairs(s, start, w, |pair, re, im| {
            lanes.add_products(pair, re, im);
            lanes.add_basis::<P>(pair, re, im);
        })
    } else {
        walk_pairs(s, start, w, |pair, re, im| lanes.add_basis::<P>(pair, re, im));
        walk_pairs(s, start, w, |pair, re, im| lanes.add_products(pair, re, im))
    };
    let last = [re.to_array()[0], im.to_array()[0]];
    let mut one = lanes.total();
    one.qc[0] *= s.q[0][0];
    one.qd[0] *= s.q[0][0];
    let n = s.len();
    if n % 2 == 1 {
        one.add(&s.q[n - 1], s.x_perp[n - 1], last[0], last[1]);
    }
    (one, last)
}

/// A candidate of the grid as a plan keeps it: (σ, ω), its walk, its columns after the last pair,
/// and the sums of [`OnePass::sums`] that do not depend on the signal (`cx`, `dx` zero; `None`
/// where the candidate is left to [`two_passes`]).
struct GridCandidate {
    p: [f64; 2],
    walk: Walk,
    last: [f64; 2],
    sums: Option<Sums>,
}

impl Sums {
    /// The sums without the signal's products: what a plan keeps of a candidate.
    fn without_signal(self) -> Self {
        Self { cx: 0.0, dx: 0.0, ..self }
    }
}

/// The candidate's sums on this series: the plan's `partial` with the products of the columns
/// and `x⊥`, the lanes walked and added, and the odd row added, exactly as in [`grid_sums`], so
/// the same bits (a test holds them to it).
fn signal_sums(s: &Series, c: &GridCandidate, partial: Sums) -> Sums {
    let (mut cx, mut dx) = (f64x2::ZERO, f64x2::ZERO);
    walk_pairs(s, c.walk.start, c.walk.w, |pair, re, im| {
        cx += pair[MAX_POWERS] * re;
        dx += pair[MAX_POWERS] * im;
    });
    let (mut cx, mut dx) = (lane_sum(cx), lane_sum(dx));
    let n = s.len();
    if n % 2 == 1 {
        cx += c.last[0] * s.x_perp[n - 1];
        dx += c.last[1] * s.x_perp[n - 1];
    }
    Sums { cx, dx, ..partial }
}

/// The best damped sinusoid on the background of `degree` from the grid's start `grid`, refined by
/// Levenberg–Marquardt; (σ, ω), the residual sum of squares and the coefficients of the cosine
/// and the sine there (kept from the search's own evaluation of that point).
fn fit_sinusoid(s: &Series, degree: usize, grid: ([f64; 2], f64)) -> Option<([f64; 2], f64, [f64; 2])> {
    if !grid.1.is_finite() {
        return None;
    }
    let mut cols = Columns::default();
    let mut evaluated = Vec::new();
    let mut res_c = |p: [f64; 2], out: &mut Vec<f64>| {
        cols.sinusoid(s.len(), s.dt, p[0], p[1]);
        let coefficients = project(s, degree, &cols.c, &cols.d, out);
        evaluated.extend(coefficients.map(|ab| (p, ab)));
        coefficients.is_some()
    };
    let (p, rss) = minimise(&mut res_c, |p| p, grid.0, [grid.0[1], grid.0[1]], false);
    let &(_, coefficients) = evaluated.iter().rev().find(|(q, _)| *q == p)?;
    rss.is_finite().then_some((p, rss, coefficients))
}

/// The signal over `[a, b]` on the fit's grid: means over full boxes of at least 10 ms (a
/// truncated box at an end would shift its centroid), or the samples themselves on a coarser
/// record; `(values, step, boxed)`.
fn resample(t: &[f64], y: &[f64], a: f64, b: f64) -> Result<(Vec<f64>, f64, bool), NoMode> {
    let span = b - a;
    if !(span > 0.0) || t.len() < 4 {
        return Err(NoMode::TooFewPoints { points: 0, needed: MIN_POINTS });
    }
    let native_dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let dt = native_dt.max(BOX_S).max(span / MAX_POINTS as f64);
    let boxed = native_dt < dt;
    let n = if boxed { (span / dt).floor() as usize } else { (span / dt).floor() as usize + 1 };
    if n < MIN_POINTS {
        return Err(NoMode::TooFewPoints { points: n, needed: MIN_POINTS });
    }
    let mut means = BoxMeans::new(t, y, a);
    let x = (0..n)
        .map(|i| {
            let lo = a + i as f64 * dt;
            if boxed {
                means.over(lo, lo + dt)
            } else {
                interpolate_from(t, y, lo, &mut means.cursor)
            }
        })
        .collect();
    Ok((x, dt, boxed))
}

/// `numeric::mean_over(t, y, lo, hi)` (the trapezoidal integral over the box, ends interpolated,
/// over its length) for boxes in time order from `from`, the same numbers: where `mean_over`
/// searches the whole record three times a box, the first sample inside a box and its ends'
/// brackets are taken from where the last box ended.
struct BoxMeans<'a> {
    t: &'a [f64],
    y: &'a [f64],
    /// The first sample after the last box's start; the cursor of `interpolate_from`, at the
    /// last box's end; that end and the first sample at or after it.
    next: usize,
    cursor: usize,
    last_hi: f64,
    last_end: usize,
}

impl<'a> BoxMeans<'a> {
    fn new(t: &'a [f64], y: &'a [f64], from: f64) -> Self {
        let next = t.partition_point(|&ti| ti <= from);
        Self { t, y, next, cursor: index_at_or_before(t, from), last_hi: f64::NEG_INFINITY, last_end: next }
    }

    /// The mean over `[lo, hi]`, `lo` at or after the last box's.
    fn over(&mut self, lo: f64, hi: f64) -> f64 {
        let (t, y) = (self.t, self.y);
        if hi <= lo || t.len() < 2 {
            return 0.0 / (hi - lo);
        }
        // A box that starts at or after the last one's end has every sample before that end
        // before its start.
        if lo >= self.last_hi {
            self.next = self.next.max(self.last_end);
        }
        while self.next < t.len() && t[self.next] <= lo {
            self.next += 1;
        }
        let y_lo = interpolate_from(t, y, lo, &mut self.cursor);
        let (mut sum, mut prev_t, mut prev_y) = (0.0, lo, y_lo);
        let mut end = self.next;
        for (&ti, &yi) in t[self.next..].iter().zip(&y[self.next..]) {
            if ti >= hi {
                break;
            }
            sum += 0.5 * (prev_y + yi) * (ti - prev_t);
            prev_t = ti;
            prev_y = yi;
            end += 1;
        }
        // The end's bracket from the last sample before it.
        self.cursor = end.saturating_sub(1);
        let y_hi = interpolate_from(t, y, hi, &mut self.cursor);
        (self.last_hi, self.last_end) = (hi, end);
        (sum + 0.5 * (prev_y + y_hi) * (hi - prev_t)) / (hi - lo)
    }
}

/// What the aperiodic rival's grid needs of a series' shape, not of its signal: the rates, each
/// exponential's coordinates on the basis and its part outside it, and the products of the parts
/// (on and above the diagonal; the pairs below are not asked for).
struct RivalPlan {
    rates: Vec<f64>,
    on_basis: Vec<[f64; MAX_POWERS]>,
    parts: Vec<Vec<f64>>,
    gram: Vec<Vec<f64>>,
}

impl RivalPlan {
    fn new(s: &Series, span: f64) -> Self {
        let rates: Vec<f64> =
            [-2.0, -0.5, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0].iter().map(|r| r / span).collect();
        let (n, dt) = (s.len(), s.dt);
        let exps: Vec<Vec<f64>> = rates
            .iter()
            .map(|&l| {
                let mut e = Vec::with_capacity(n);
                exponential(&mut e, n, dt, l);
                e
            })
            .collect();
        // Each exponential's coordinates on the basis and its part outside it (what `Sums::of`
        // sums for a pair), once per rate.
        let on_basis: Vec<[f64; MAX_POWERS]> = exps.iter().map(|e| coordinates::<MAX_POWERS>(s, e)).collect();
        let parts: Vec<Vec<f64>> =
            exps.iter().zip(&on_basis).map(|(e, qe)| outside::<MAX_POWERS>(s, e, qe).collect()).collect();
        let gram = parts.iter().enumerate().map(|(i, a)| parts[i..].iter().map(|b| dot(a, b)).collect()).collect();
        Self { rates, on_basis, parts, gram }
    }
}

/// The residual sum of squares of the aperiodic rival: the background of `degree` plus two real
/// exponentials, decaying or growing, or their critically damped limit (as many parameters as
/// the damped sinusoid). The grid's exponentials, their coordinates on the background and the
/// products of their parts outside it are computed once per rate, and once per series shape on a
/// thread ([`RivalPlan`]): a pair costs no pass over the rows, and a rate one, its part's product
/// with the signal.
fn aperiodic_rss(s: &Series, plan: &Plan, degree: usize, span: f64) -> f64 {
    debug_assert!(plan.fits(s) && plan.key.span == span.to_bits());
    let RivalPlan { rates, on_basis, parts, gram } = plan.rival.get_or_init(|| RivalPlan::new(s, span));
    let (n, dt) = (s.len(), s.dt);
    let with_x: Vec<f64> = parts.iter().map(|e| dot(e, &s.x)).collect();
    let mut best = ([0.0, 0.0], f64::INFINITY);
    for (i, &l1) in rates.iter().enumerate() {
        for (m, &l2) in rates.iter().enumerate().skip(i + 1) {
            let sums = Sums {
                qc: on_basis[i],
                qd: on_basis[m],
                cc: gram[i][0],
                cd: gram[i][m - i],
                dd: gram[m][0],
                cx: with_x[i],
                dx: with_x[m],
            };
            let r = sums.solve(s, degree).map_or(f64::INFINITY, |(_, rss)| rss);
            if r < best.1 {
                best = ([l1, l2], r);
            }
        }
    }
    if !best.1.is_finite() {
        return f64::INFINITY;
    }
    // Refined as (μ, δ²), the pair's mean rate and their half-difference squared (δ² < 0 is
    // taken as 0). An oscillation's best aperiodic fit is the critically damped limit δ → 0,
    // which the rates themselves only crawl towards (the fit is even in δ, flat across the
    // diagonal); on δ² the search reaches it in a step or two, and distinct rates as before.
    let mut cols = Columns::default();
    let mut res_r = |p: [f64; 2], out: &mut Vec<f64>| {
        cols.real_pair(n, dt, p[0], p[1].max(0.0).sqrt());
        project(s, degree, &cols.c, &cols.d, out).is_some()
    };
    let [l1, l2] = best.0;
    let start = [0.5 * (l1 + l2), (0.5 * (l2 - l1)).powi(2)];
    let scale = [start[0].abs().max(1.0 / span), start[1].max(1.0 / (span * span))];
    minimise(&mut res_r, |p| [p[0], p[1].max(0.0)], start, scale, true).1
}

/// What the searches of a series need of its shape alone, not of its signal: the grid's
/// candidates ([`GridCandidate`]) and the rival's exponentials ([`RivalPlan`]), each computed by
/// the first search that needs it and kept for the next series of the same shape on the thread
/// (the windows of one length in a suite or a sweep). A shape is the key's: the series' length,
/// step and basis, and the span of frequencies and time searched. The numbers do not depend on
/// whether the plan was new: the kept sums are the ones the search computes, in the same order.
struct Plan {
    key: PlanKey,
    grid: OnceCell<Vec<GridCandidate>>,
    rival: OnceCell<RivalPlan>,
}

impl Plan {
    /// Whether the plan is of this series' length, step and basis.
    fn fits(&self, s: &Series) -> bool {
        (self.key.n, self.key.powers, self.key.dt) == (s.len(), s.powers, s.dt.to_bits())
    }
}

/// A series' shape: everything a [`Plan`] is computed from (the floats by their bits).
#[derive(Clone, Copy, PartialEq, Eq)]
struct PlanKey {
    n: usize,
    powers: usize,
    dt: u64,
    omega_lo: u64,
    omega_hi: u64,
    span: u64,
}

/// Plans a thread keeps, the most recently used: the bundled suites' windows come in at most 5
/// shapes a thread. A plan of 400 rows holds about 60 kB, so a thread keeps at most 0.5 MB for
/// the life of the process (the bundled suite's peak memory, 30 MB, runs on 2 threads).
const PLANS_KEPT: usize = 8;

thread_local! {
    static PLANS: RefCell<Vec<Rc<Plan>>> = const { RefCell::new(Vec::new()) };
}

/// The thread's plan of this shape, new (and kept, the least recently used one dropped) if none is.
fn plan_for(key: PlanKey) -> Rc<Plan> {
    PLANS.with_borrow_mut(|plans| {
        let plan = if let Some(i) = plans.iter().position(|p| p.key == key) {
            plans.remove(i)
        } else {
            if plans.len() == PLANS_KEPT {
                plans.remove(0);
            }
            Rc::new(Plan { key, grid: OnceCell::new(), rival: OnceCell::new() })
        };
        plans.push(Rc::clone(&plan));
        plan
    })
}

/// Whether the mode's reduction of the background-only residual is significant: an F-test with
/// the mode's 4 parameters at [`SIGNIFICANCE`]; also the share of that residual it explains.
fn significant(s: &Series, degree: usize, rss_mode: f64, floor: f64) -> (bool, f64) {
    let rss_bg = background_rss(s, degree);
    let dof = s.len().saturating_sub(degree + 5);
    let explained = if rss_bg > 0.0 { 1.0 - rss_mode / rss_bg } else { 0.0 };
    let yes = dof > 0
        && FisherSnedecor::new(4.0, dof as f64).is_ok_and(|fd| {
            let f_stat = ((rss_bg - rss_mode) / 4.0) / ((rss_mode + floor) / dof as f64);
            f_stat > fd.inverse_cdf(1.0 - SIGNIFICANCE)
        });
    (yes, explained)
}

/// Fits the dominant mode of `y(t)` over `[a, b]` on the given background. `noise` is the
/// recorder's noise, σ of one sample in the unit of `y` (0 for a simulation).
pub fn dominant_mode(t: &[f64], y: &[f64], a: f64, b: f64, background: Background, noise: f64) -> Result<Mode, NoMode> {
    let (raw, dt, boxed) = resample(t, y, a, b)?;
    let n = raw.len();
    let offset = raw.iter().sum::<f64>() / n as f64;
    let range = raw.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)) - raw.iter().fold(f64::INFINITY, |m, v| m.min(*v));
    if !(range > 0.0) {
        return Err(NoMode::NoFit);
    }
    let x: Vec<f64> = raw.iter().map(|v| (v - offset) / range).collect();
    let fitted_span = (n - 1) as f64 * dt;
    let omega_lo = 2.0 * PI * 0.5 / fitted_span;
    let omega_hi = 2.0 * PI * MAX_HZ.min(0.25 / dt);
    if !(omega_hi > omega_lo) {
        return Err(NoMode::NoFit);
    }
    let s = Series::new(x, dt, background.degree());
    let bits = f64::to_bits;
    let plan = plan_for(PlanKey {
        n,
        powers: s.powers,
        dt: bits(dt),
        omega_lo: bits(omega_lo),
        omega_hi: bits(omega_hi),
        span: bits(fitted_span),
    });
    // The background's degree: from a straight line up to the background's highest, each term
    // kept only when it explains the signal [`TERM_RATIO`] times better (a curving ramp needs its
    // quadratic; a large swing's slow drift in frequency must not be bent into one).
    let grid = sinusoid_grid(&s, &plan, background.degree(), omega_lo, omega_hi);
    let mut chosen: Option<(usize, [f64; 2], f64, [f64; 2])> = None;
    for (degree, &start) in (1..=background.degree()).zip(&grid) {
        let Some((p, rss, coefficients)) = fit_sinusoid(&s, degree, start) else { continue };
        match &chosen {
            Some((_, _, best, _)) if rss * TERM_RATIO > *best => break,
            _ => chosen = Some((degree, p, rss, coefficients)),
        }
    }
    // (A negative ω is the same mode, its sine's coefficient negated.)
    let Some((degree, p, rss_mode, [ca, cb])) = chosen else { return Err(NoMode::NoFit) };
    let (sigma, omega) = (p[0], p[1].abs());
    let omega_n = sigma.hypot(omega);
    // A box mean of e^{st} over [t, t + T] is e^{st}·(e^{sT} − 1)/(sT): undo that gain.
    let gain = if boxed {
        let (re, im) = (-sigma * dt, omega * dt);
        let e = re.exp();
        (e * im.cos() - 1.0).hypot(e * im.sin()) / re.hypot(im)
    } else {
        1.0
    };
    let mode = Mode {
        damped_hz: omega / (2.0 * PI),
        natural_hz: omega_n / (2.0 * PI),
        damping_ratio: sigma / omega_n,
        amplitude: ca.hypot(cb) * range / gain,
        cycles: omega / (2.0 * PI) * (b - a),
    };
    if !(mode.damped_hz.is_finite() && mode.damping_ratio.is_finite() && omega > 0.0) {
        return Err(NoMode::NoFit);
    }
    let damped_hz = mode.damped_hz;
    if mode.cycles < MIN_CYCLES {
        return Err(NoMode::FewCycles { damped_hz, cycles: mode.cycles });
    }
    // A floor for exact fits: rounding of the normalised signal.
    let floor = 1e-24 * n as f64;
    let ratio = (aperiodic_rss(&s, &plan, degree, fitted_span) + floor) / (rss_mode + floor);
    if ratio < APERIODIC_RATIO {
        return Err(NoMode::Aperiodic { damped_hz, ratio });
    }
    let (yes, explained) = significant(&s, degree, rss_mode, floor);
    if !yes {
        return Err(NoMode::Insignificant { damped_hz, explained });
    }
    let noise_floor = (NOISE_FACTOR * noise).max(MIN_RELATIVE_AMPLITUDE * range);
    if !(mode.amplitude > noise_floor) {
        return Err(NoMode::Small { damped_hz, amplitude: mode.amplitude, floor: noise_floor });
    }
    Ok(mode)
}

#[cfg(test)]
#[path = "oscillation_reference.rs"]
mod reference;

#[cfg(test)]
mod tests {
    use super::*;

    /// A damped sinusoid of f_n 1.587 Hz and ζ 0.2 (the bundled machine's analytic mode) on a
    /// polynomial background, sampled at `fs`.
    fn mode_on(background: &dyn Fn(f64) -> f64, fs: f64) -> (Vec<f64>, Vec<f64>, f64) {
        let (fn_hz, zeta) = (1.587_f64, 0.2_f64);
        let wn = 2.0 * PI * fn_hz;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let t: Vec<f64> = (0..=(3.0 * fs) as usize).map(|i| i as f64 / fs).collect();
        let y = t.iter().map(|&x| background(x) - 60.0 * (-zeta * wn * x).exp() * (wd * x).cos()).collect();
        (t, y, wd / (2.0 * PI))
    }

    #[test]
    fn recovers_the_mode_exactly_on_linear_and_quadratic_backgrounds_at_any_rate() {
        // X-Val: analytic (the synthetic signal's own f_d = f_n·√(1 − ζ²) and ζ).
        for fs in [1000.0, 100.0, 50.0, 30.0] {
            for (name, bg) in [
                ("linear", &(|x: f64| 126.0 + 30.0 * x) as &dyn Fn(f64) -> f64),
                ("quadratic", &|x: f64| 126.0 + 30.0 * x + 40.0 * x * x),
            ] {
                let (t, y, fd) = mode_on(bg, fs);
                let m = dominant_mode(&t, &y, 0.0, 1.0, Background::Ramp, 0.0).unwrap();
                assert!((m.damped_hz / fd - 1.0).abs() < 1e-6, "{fs}/s {name}: {m:?} vs {fd}");
                assert!((m.damping_ratio - 0.2).abs() < 1e-6, "{fs}/s {name}: {m:?}");
                assert!((m.amplitude - 60.0).abs() < 1e-3, "{fs}/s {name}: {m:?}");
            }
        }
    }

    /// A fit's numbers do not depend on whether its series' plan was new: the same signals fitted
    /// each on a fresh thread (every plan new) and on one thread after other signals of the same
    /// shapes (every plan kept, none added), bit for bit, modes and refusals alike, on ramp and
    /// load-step bases, sampled at 1 kHz (boxed) and 50 Hz.
    #[test]
    fn a_kept_plan_gives_the_numbers_of_a_new_one() {
        type Signal = (Vec<f64>, Vec<f64>, Background);
        fn signals(scale: f64) -> Vec<Signal> {
            let mut all = Vec::new();
            for fs in [1000.0, 50.0] {
                for bg in [Background::Ramp, Background::LoadStep] {
                    let (t, y, _) = mode_on(&|x: f64| scale * (126.0 + 30.0 * x + 9.0 * x * x), fs);
                    let wobble: Vec<f64> = t.iter().zip(&y).map(|(&x, v)| v + scale * (37.0 * x).sin()).collect();
                    let over: Vec<f64> = t.iter().map(|&x| scale * 50.0 * (1.0 - 1.5 * (-3.0 * x).exp())).collect();
                    all.extend([(t.clone(), y, bg), (t.clone(), wobble, bg), (t, over, bg)]);
                }
            }
            all
        }
        let fit = |(t, y, bg): &Signal| format!("{:?}", dominant_mode(t, y, 0.0, 1.0, *bg, 0.0));
        let fresh: Vec<String> =
            signals(1.0).into_iter().map(|sig| std::thread::spawn(move || fit(&sig)).join().unwrap()).collect();
        let (kept, plans) = std::thread::spawn(move || {
            for sig in &signals(0.37) {
                drop(fit(sig));
            }
            let before = PLANS.with_borrow(Vec::len);
            let kept: Vec<String> = signals(1.0).iter().map(fit).collect();
            (kept, [before, PLANS.with_borrow(Vec::len)])
        })
        .join()
        .unwrap();
        assert_eq!(kept, fresh);
        assert!(plans[0] >= 2 && plans[0] == plans[1], "plans kept before and after: {plans:?}");
        assert!(fresh.iter().any(|r| r.starts_with("Ok")) && fresh.iter().any(|r| r.starts_with("Err")), "{fresh:?}");
    }

    /// A plan learned on one signal gives the grid's starts and residuals and the rival's
    /// residual of a new plan on other signals of the same shape, bit for bit: the searches
    /// themselves compared, not only the fit they lead to. Random signals (modes, drifts, noise)
    /// on ramp and load-step bases, odd and even lengths.
    #[test]
    fn a_plan_learned_on_one_signal_serves_another_bit_for_bit() {
        let mut uniform = crate::test_random::uniform(0x0DDB_A11C_AFE5_F00D_u64);
        let mut random_series = |n: usize, dt: f64, max_degree: usize| {
            let (w, z, a, b) = (2.0 + 40.0 * uniform(), 0.4 * uniform(), uniform() - 0.5, 3.0 * uniform() - 1.5);
            let x: Vec<f64> = (0..n)
                .map(|j| {
                    let t = j as f64 * dt;
                    a * (-z * w * t).exp() * (w * t).cos() + b * t * t - 0.3 * t + 0.05 * (uniform() - 0.5)
                })
                .collect();
            Series::new(x, dt, max_degree)
        };
        let mut compared = 0;
        for (n, dt, max_degree) in [(100, 0.01, 2), (101, 0.01, 3), (57, 0.02, 2), (400, 0.005, 3)] {
            let span = (n - 1) as f64 * dt;
            let (lo, hi) = (PI / span, 2.0 * PI * MAX_HZ.min(0.25 / dt));
            let new_plan = || Plan {
                key: PlanKey {
                    n,
                    powers: max_degree + 1,
                    dt: dt.to_bits(),
                    omega_lo: lo.to_bits(),
                    omega_hi: hi.to_bits(),
                    span: span.to_bits(),
                },
                grid: OnceCell::new(),
                rival: OnceCell::new(),
            };
            let kept = new_plan();
            let first = random_series(n, dt, max_degree);
            sinusoid_grid(&first, &kept, max_degree, lo, hi);
            aperiodic_rss(&first, &kept, max_degree, span);
            assert!(kept.grid.get().is_some() && kept.rival.get().is_some());
            for _ in 0..6 {
                let s = random_series(n, dt, max_degree);
                let fresh = new_plan();
                let bits = |grid: Vec<([f64; 2], f64)>| -> Vec<u64> {
                    grid.iter().flat_map(|(p, r)| [p[0], p[1], *r]).map(f64::to_bits).collect()
                };
                assert_eq!(
                    bits(sinusoid_grid(&s, &kept, max_degree, lo, hi)),
                    bits(sinusoid_grid(&s, &fresh, max_degree, lo, hi)),
                    "grid, n {n}"
                );
                for degree in 1..=max_degree {
                    let (a, b) = (aperiodic_rss(&s, &kept, degree, span), aperiodic_rss(&s, &fresh, degree, span));
                    assert_eq!(a.to_bits(), b.to_bits(), "rival, n {n}, degree {degree}");
                }
                compared += 1;
            }
        }
        assert_eq!(compared, 24);
    }

    #[test]
    fn a_cubic_background_after_a_load_step_leaves_the_mode_exact() {
        let (t, y, fd) = mode_on(&|x: f64| 64.0 + 20.0 * x - 9.0 * x * x + 2.0 * x * x * x, 1000.0);
        let m = dominant_mode(&t, &y, 0.0, 1.0, Background::LoadStep, 0.0).unwrap();
        assert!((m.damped_hz / fd - 1.0).abs() < 1e-6 && (m.damping_ratio - 0.2).abs() < 1e-6, "{m:?}");
    }

    #[test]
    fn overdamped_and_flat_curves_have_no_mode() {
        // Regression: a 1.80 Hz mode at ζ 0.43 was reported on an overdamped response.
        let t: Vec<f64> = (0..=2000).map(|i| f64::from(i) * 1e-3).collect();
        // A critically damped second-order step response riding on a ramp, and a first-order lag.
        let crit: Vec<f64> = t.iter().map(|&x| 100.0 * (1.0 - (1.0 + 8.0 * x) * (-8.0 * x).exp()) + 5.0 * x).collect();
        let lag: Vec<f64> = t.iter().map(|&x| 128.0 * (1.0 - (-x / 0.2).exp())).collect();
        let over: Vec<f64> =
            t.iter().map(|&x| 50.0 * (1.0 - 1.5 * (-3.0 * x).exp() + 0.5 * (-9.0 * x).exp())).collect();
        for (name, y) in [("critical", &crit), ("lag", &lag), ("overdamped", &over)] {
            for bg in [Background::Ramp, Background::LoadStep] {
                let r = dominant_mode(&t, y, 0.0, 1.0, bg, 0.0);
                assert!(r.is_err(), "{name} {bg:?}: {r:?}");
            }
        }
        assert!(dominant_mode(&t, &vec![3.0; t.len()], 0.0, 1.0, Background::Ramp, 0.0).is_err());
    }

    #[test]
    fn less_than_a_cycle_is_not_a_mode() {
        // A 0.66 Hz swing in a 1 s window: two thirds of a cycle (the "0.66 Hz" on real data).
        let t: Vec<f64> = (0..=1000).map(|i| f64::from(i) * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&x| 30.0 * (2.0 * PI * 0.66 * x).sin() * (-0.3 * x).exp()).collect();
        let r = dominant_mode(&t, &y, 0.0, 1.0, Background::Ramp, 0.0);
        assert!(matches!(r, Err(NoMode::FewCycles { .. } | NoMode::Aperiodic { .. })), "{r:?}");
    }

    #[test]
    fn a_mode_buried_in_noise_is_not_reported_and_a_clear_one_is() {
        let mut uniform = crate::test_random::uniform(7_u64);
        // Sum of 12 uniforms: close enough to a normal for a noise floor.
        let mut gauss = || (0..12).map(|_| uniform()).sum::<f64>() - 6.0;
        let (t, clean, fd) = mode_on(&|x: f64| 126.0 + 30.0 * x, 1000.0);
        let sigma = 2.8;
        let noise: Vec<f64> = t.iter().map(|_| sigma * gauss()).collect();
        let noisy: Vec<f64> = clean.iter().zip(&noise).map(|(c, e)| c + e).collect();
        let m = dominant_mode(&t, &noisy, 0.0, 1.0, Background::Ramp, sigma).unwrap();
        assert!((m.damped_hz / fd - 1.0).abs() < 0.01, "{m:?} vs {fd}");
        // Noise alone on the same background: nothing.
        let flat: Vec<f64> = t.iter().zip(&noise).map(|(&x, e)| 126.0 + 30.0 * x + e).collect();
        assert!(dominant_mode(&t, &flat, 0.0, 1.0, Background::Ramp, sigma).is_err());
    }

    /// The columns carried from sample to sample (issue 16) stay within the rounding of their
    /// closed forms over 403 samples (a last block of 3), relative to the column's largest value: 1e-15 per radian or
    /// e-fold of the largest argument (the closed form's own error, `ω·t` and `λ·t` rounded), plus
    /// 1e-15. Damped, undamped and growing sinusoids; distinct, growing and equal real rates
    /// (`t·e^{−μt}` at δ = 0).
    #[test]
    fn carried_columns_are_their_closed_forms() {
        let (n, dt) = (403, 0.0175);
        let close = |got: &[f64], want: &dyn Fn(f64) -> f64, rate: f64, what: &str| {
            let want: Vec<f64> = (0..n).map(|j| want(j as f64 * dt)).collect();
            let top = want.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let err = got.iter().zip(&want).fold(0.0_f64, |m, (g, w)| m.max((g - w).abs()));
            let bound = 1e-15 * (1.0 + rate * n as f64 * dt);
            assert!(err <= bound * top, "{what}: {:e} of the largest value, above {bound:e}", err / top);
        };
        let mut cols = Columns::default();
        for (sigma, omega) in [(2.0, 9.7), (0.0, 62.8), (-0.3, 1.1), (30.0, 3.0)] {
            cols.sinusoid(n, dt, sigma, omega);
            let rate = f64::abs(sigma).max(omega);
            close(&cols.c, &|t| (-sigma * t).exp() * (omega * t).cos(), rate, "cos");
            close(&cols.d, &|t| (-sigma * t).exp() * (omega * t).sin(), rate, "sin");
        }
        for (mu, delta) in [(2.5, 0.0), (3.0, 1e-9), (26.7, 8.9), (-0.2, 0.1), (8.0, 40.0)] {
            cols.real_pair(n, dt, mu, delta);
            let (l1, l2) = (mu - delta, mu + delta);
            let rate = l1.abs().max(l2.abs());
            close(&cols.c, &|t| 0.5 * ((-l1 * t).exp() + (-l2 * t).exp()), rate, "cosh");
            let sinh =
                |t: f64| if delta == 0.0 { t * (-mu * t).exp() } else { (-mu * t).exp() * (delta * t).sinh() / delta };
            close(&cols.d, &sinh, rate, "sinh");
        }
    }

    /// The grid's pass (two rows at a time, columns carried throughout, products from differences)
    /// ranks a candidate by the residual the two passes give on its closed-form columns, within
    /// 1e-12 of `|x|²`, or leaves it to them where a column lies all but inside the background: on
    /// ramp and load-step bases, odd and even lengths, slow and fast modes.
    #[test]
    fn the_grid_pass_gives_the_residuals_of_the_two_passes() {
        let dt = 0.01;
        for (n, max_degree) in [(100, 2), (403, 3), (57, 2), (400, 3)] {
            let x: Vec<f64> = (0..n)
                .map(|j| {
                    let t = j as f64 * dt;
                    0.4 * (7.0 * t).cos() * (-0.8 * t).exp() + 0.3 * t * t - 0.2 * t + 0.01 * (53.0 * t).sin()
                })
                .collect();
            let x2: f64 = x.iter().map(|v| v * v).sum();
            let s = Series::new(x, dt, max_degree);
            let mut cols = Columns::default();
            let mut compared = 0;
            for (sigma, omega) in [(0.5, 3.0), (4.0, 25.0), (0.05, 1.0), (1.3, 7.1), (9.0, 62.0)] {
                let walk = Walk::new(dt, sigma, omega);
                let (one, _) = if max_degree == 2 { grid_sums::<3>(&s, &walk) } else { grid_sums::<4>(&s, &walk) };
                cols.sinusoid(n, dt, sigma, omega);
                let two = Sums::of(&s, &cols.c, &cols.d);
                let Some(one) = one.sums() else {
                    // Left to the two passes: a column all but inside the background.
                    let share = (two.cc / dot(&cols.c, &cols.c)).min(two.dd / dot(&cols.d, &cols.d));
                    assert!(share < 2.0 * WELL_OUTSIDE, "n {n}, ({sigma}, {omega}): {share:e} outside");
                    continue;
                };
                compared += 1;
                for degree in 1..=max_degree {
                    let (a, b) = (one.solve(&s, degree).unwrap().1, two.solve(&s, degree).unwrap().1);
                    assert!((a - b).abs() <= 1e-12 * x2, "n {n}, degree {degree}, ({sigma}, {omega}): {a:e} vs {b:e}");
                }
            }
            assert!(compared >= 4, "n {n}: {compared}");
        }
    }

    /// The grid's pass on [`f64x2`] lanes (one walk or two) gives the very bits of the same steps
    /// on plain `f64`, row by row from the basis and `x⊥` (not from the pairs): every sum of
    /// [`OnePass`], on ramp and load-step bases, odd and even lengths, random series and modes.
    /// The scores' bit-identity rests on it, on every target (SSE2, NEON or the arrays of
    /// `wide`'s fallback).
    #[test]
    fn the_grid_pass_on_vectors_is_the_scalar_pass_bit_for_bit() {
        /// The pass as scalar steps: lane `l` holds rows `2i + l`, both lanes added at the end.
        fn scalar<const P: usize>(s: &Series, sigma: f64, omega: f64) -> OnePass {
            let step = |t: f64| {
                let (sin, cos) = (omega * t).sin_cos();
                let e = (-sigma * t).exp();
                [e * cos, e * sin]
            };
            let (first, [wr, wi]) = (step(s.dt), step(2.0 * s.dt));
            let (mut re, mut im) = ([1.0, first[0]], [0.0, first[1]]);
            let mut lanes = [OnePass::default(), OnePass::default()];
            for i in 0..s.len() / 2 {
                for (l, sums) in lanes.iter_mut().enumerate() {
                    let (row, x_perp) = (&s.q[2 * i + l], s.x_perp[2 * i + l]);
                    sums.qc[0] += re[l];
                    sums.qd[0] += im[l];
                    for (k, &v) in row.iter().enumerate().take(P).skip(1) {
                        sums.qc[k] += v * re[l];
                        sums.qd[k] += v * im[l];
                    }
                    sums.cc += re[l] * re[l];
                    sums.cd += re[l] * im[l];
                    sums.dd += im[l] * im[l];
                    sums.cx += x_perp * re[l];
                    sums.dx += x_perp * im[l];
                    (re[l], im[l]) = (re[l] * wr - im[l] * wi, re[l] * wi + im[l] * wr);
                }
            }
            let [even, odd] = lanes;
            let mut one = OnePass {
                qc: std::array::from_fn(|k| even.qc[k] + odd.qc[k]),
                qd: std::array::from_fn(|k| even.qd[k] + odd.qd[k]),
                cc: even.cc + odd.cc,
                cd: even.cd + odd.cd,
                dd: even.dd + odd.dd,
                cx: even.cx + odd.cx,
                dx: even.dx + odd.dx,
            };
            one.qc[0] *= s.q[0][0];
            one.qd[0] *= s.q[0][0];
            let n = s.len();
            if n % 2 == 1 {
                one.add(&s.q[n - 1], s.x_perp[n - 1], re[0], im[0]);
            }
            one
        }
        let bits = |one: &OnePass| {
            let mut all: Vec<u64> = one.qc.iter().chain(&one.qd).map(|v| v.to_bits()).collect();
            all.extend([one.cc, one.cd, one.dd, one.cx, one.dx].map(f64::to_bits));
            all
        };
        let mut uniform = crate::test_random::uniform(0x2545_F491_4F6C_DD1D_u64);
        let mut compared = 0;
        for (n, max_degree) in [(100, 2), (101, 3), (57, 2), (400, 3), (18, 3), (399, 2)] {
            let x: Vec<f64> = (0..n).map(|_| uniform() - 0.5).collect();
            let s = Series::new(x, 0.01 + 0.02 * uniform(), max_degree);
            for _ in 0..20 {
                let (sigma, omega) = (10.0 * uniform() - 1.0, 60.0 * uniform());
                let walk = Walk::new(s.dt, sigma, omega);
                let ((fast, last), slow) = if max_degree == 2 {
                    (grid_sums::<3>(&s, &walk), scalar::<3>(&s, sigma, omega))
                } else {
                    (grid_sums::<4>(&s, &walk), scalar::<4>(&s, sigma, omega))
                };
                assert_eq!(bits(&fast), bits(&slow), "n {n}, degree {max_degree}, ({sigma}, {omega})");
                // A plan's candidate, its signal's products walked alone: the same sums.
                let c = GridCandidate { p: [sigma, omega], walk, last, sums: None };
                let partial =
                    Sums { qc: fast.qc, qd: fast.qd, cc: fast.cc, cd: fast.cd, dd: fast.dd, cx: 0.0, dx: 0.0 };
                let again = signal_sums(&s, &c, partial);
                assert_eq!([again.cx, again.dx].map(f64::to_bits), [fast.cx, fast.dx].map(f64::to_bits));
                compared += 1;
            }
        }
        assert_eq!(compared, 120);
    }

    /// The sums of the two passes, the outside parts two rows at a time, are those of the same
    /// passes row by row (`coordinates`, then `outside`), bit for bit: on ramp and load-step
    /// bases, odd and even lengths, random series and columns.
    #[test]
    fn the_two_passes_by_pairs_of_rows_are_the_passes_row_by_row() {
        fn by_rows<const P: usize>(s: &Series, c: &[f64], d: &[f64]) -> Vec<u64> {
            let (qc, qd) = (coordinates::<P>(s, c), coordinates::<P>(s, d));
            let (mut cc, mut cd, mut dd, mut cx, mut dx) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for ((c, d), &x) in outside::<P>(s, c, &qc).zip(outside::<P>(s, d, &qd)).zip(&s.x) {
                cc += c * c;
                cd += c * d;
                dd += d * d;
                cx += c * x;
                dx += d * x;
            }
            let mut all: Vec<u64> = qc.iter().chain(&qd).map(|v| v.to_bits()).collect();
            all.extend([cc, cd, dd, cx, dx].map(f64::to_bits));
            all
        }
        let mut uniform = crate::test_random::uniform(0x8BAD_F00D_1234_5678_u64);
        for (n, max_degree) in [(100, 2), (101, 3), (57, 2), (400, 3), (18, 3), (399, 2)] {
            let x: Vec<f64> = (0..n).map(|_| uniform() - 0.5).collect();
            let s = Series::new(x, 0.01, max_degree);
            for _ in 0..10 {
                let c: Vec<f64> = (0..n).map(|_| 2.0 * uniform() - 1.0).collect();
                let d: Vec<f64> = (0..n).map(|_| 2.0 * uniform() - 1.0).collect();
                let m = Sums::of(&s, &c, &d);
                let mut fast: Vec<u64> = m.qc.iter().chain(&m.qd).map(|v| v.to_bits()).collect();
                fast.extend([m.cc, m.cd, m.dd, m.cx, m.dx].map(f64::to_bits));
                let slow = if max_degree == 2 { by_rows::<3>(&s, &c, &d) } else { by_rows::<4>(&s, &c, &d) };
                assert_eq!(fast, slow, "n {n}, degree {max_degree}");
            }
        }
    }

    /// The resampling's box means are `mean_over`'s, bit for bit, on uneven and repeated sample
    /// times, boxes that hold no sample, and spans that run past either end of the record.
    #[test]
    fn box_means_are_mean_over() {
        let mut uniform = crate::test_random::uniform(11_u64);
        let mut t = vec![0.0];
        for _ in 0..3000 {
            let step = if uniform() < 0.05 { 0.0 } else { 0.004 * uniform() };
            t.push(t[t.len() - 1] + step);
        }
        let y: Vec<f64> = t.iter().map(|&x| (7.0 * x).sin() + 0.1 * uniform()).collect();
        for (from, width) in [(-0.3, 0.01), (0.0, 0.001), (0.7, 0.0173), (2.0, 0.5), (5.5, 0.01)] {
            let mut means = BoxMeans::new(&t, &y, from);
            for i in 0..400_u32 {
                let lo = from + f64::from(i) * width;
                let want = crate::numeric::mean_over(&t, &y, lo, lo + width);
                assert_eq!(means.over(lo, lo + width).to_bits(), want.to_bits(), "box {i} from {from}, {width} wide");
            }
        }
    }

    #[test]
    fn too_short_a_span_says_how_many_points_it_needs() {
        let t: Vec<f64> = (0..=100).map(|i| f64::from(i) * 0.1).collect();
        let y = vec![1.0; t.len()];
        let e = dominant_mode(&t, &y, 0.0, 1.0, Background::Ramp, 0.0).unwrap_err();
        assert!(e.to_string().contains("11 resampled points") && e.to_string().contains("needs 18"), "{e}");
    }

    /// Regression guard of the fast fit (issue 16) against the fit before it (`reference.rs`, the
    /// normal equations on powers of u, every column from `exp` and `sin_cos`, the rival's rates
    /// searched as such), on modes of every frequency and damping the search covers, on straight,
    /// curved and cubic backgrounds and a governor's exponential, at recorder rates from 1 kHz to
    /// 30 /s, over short and long spans (longer boxes), with and without noise, and on aperiodic
    /// curves, flat and too short spans. Where the reference reports a mode the fast fit reports
    /// the same one, every number within 1e-6 relative (the two differ by rounding and by where
    /// each search stops, measured at most 5.4e-8 over 6 000 such fits); where it reports none,
    /// so does the fast fit. The reason may differ where there is none: where a search passes
    /// through ω = 0, rounding decides where it goes on (a bare background fits every candidate
    /// to rounding; on a grid-forming unit's RoCoF window of the RTE suite the quadratic
    /// background's fit now settles on a 0.98-cycle swing, ten times closer, where the reference
    /// flattened to 0 Hz). On 6 000 fits one verdict differs: a clean ζ = 0.7 mode at 30 /s that
    /// the rival, now reaching its critically damped limit, fits within a factor 2.97.
    #[test]
    fn the_fast_fit_finds_the_modes_of_the_fit_before_it() {
        let mut uniform = crate::test_random::uniform(0x9E37_79B9_7F4A_7C15_u64);
        let mut kinds = std::collections::BTreeSet::new();
        let mut compared = 0;
        for case in 0..90_u32 {
            let fs = [1000.0, 500.0, 100.0, 50.0, 30.0][case as usize % 5];
            let span = [1.0, 2.0, 3.0, 6.0, 12.0][(case / 5) as usize % 5];
            let fn_hz = 0.3 + 6.0 * uniform();
            let zeta = [0.01, 0.05, 0.2, 0.45, 0.7, 1.2][(case / 3) as usize % 6];
            let amplitude = match case % 11 {
                0 => 0.0,
                5 => 0.05 * uniform(),
                _ => 5.0 + 60.0 * uniform(),
            };
            let cubic = if case % 2 == 0 { 1.0 } else { 0.0 };
            let (c1, c2, c3) = (60.0 * (uniform() - 0.5), 40.0 * (uniform() - 0.5), cubic * 10.0 * (uniform() - 0.5));
            let noise = match case % 4 {
                1 => 0.5 + 3.0 * uniform(),
                3 if case % 9 == 0 => 0.3 * amplitude,
                _ => 0.0,
            };
            let lag = case % 7 == 3;
            let wn = 2.0 * PI * fn_hz;
            let t: Vec<f64> = (0..=(span * fs) as usize).map(|i| i as f64 / fs).collect();
            let mut gauss = || (0..12).map(|_| uniform()).sum::<f64>() - 6.0;
            let y: Vec<f64> = t
                .iter()
                .map(|&x| {
                    let u = x / span;
                    let background = if lag {
                        80.0 * (1.0 - (-x / 0.4).exp()) + c1 * u
                    } else {
                        126.0 + c1 * u + c2 * u * u + c3 * u * u * u
                    };
                    let mode = if zeta < 1.0 {
                        amplitude * (-zeta * wn * x).exp() * (wn * (1.0 - zeta * zeta).sqrt() * x).cos()
                    } else {
                        amplitude * (1.0 - 1.5 * (-wn * x).exp() + 0.5 * (-3.0 * wn * x).exp())
                    };
                    background + mode + noise * gauss()
                })
                .collect();
            let from = match case % 3 {
                _ if case % 17 == 8 => span - 0.4,
                2 => 0.1 * span,
                _ => 0.0,
            };
            let y = if case % 19 == 4 { vec![y[0]; y.len()] } else { y };
            for background in [Background::Ramp, Background::LoadStep] {
                let new = dominant_mode(&t, &y, from, span, background, noise);
                let old = reference::dominant_mode(&t, &y, from, span, background, noise);
                let at = format!("case {case}, {background:?}, {fs}/s over {span} s: {new:?} against {old:?}");
                match (&new, &old) {
                    (Ok(n), Ok(o)) => {
                        let pairs = [
                            (n.damped_hz, o.damped_hz),
                            (n.natural_hz, o.natural_hz),
                            (n.damping_ratio, o.damping_ratio),
                            (n.amplitude, o.amplitude),
                            (n.cycles, o.cycles),
                        ];
                        assert!(pairs.iter().all(|(a, b)| (a - b).abs() <= 1e-6 * b.abs()), "{at}");
                    }
                    (Err(_), Err(_)) => {}
                    _ => panic!("{at}"),
                }
                kinds.insert(match &new {
                    Ok(_) => "a mode".to_owned(),
                    Err(why) => format!("{why:?}").split([' ', '{']).next().unwrap_or_default().to_owned(),
                });
                compared += 1;
            }
        }
        assert_eq!(compared, 180);
        // Every way out of the fit but the F-test (whose two sums every reported mode passes through).
        for kind in ["a mode", "Aperiodic", "FewCycles", "NoFit", "Small", "TooFewPoints"] {
            assert!(kinds.contains(kind), "the set reaches no {kind}: {kinds:?}");
        }
    }
}
