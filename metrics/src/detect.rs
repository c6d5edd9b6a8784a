//! RoCoF event detection on a measured frequency, for traces scored without a profile.
//!
//! Two steps, as grid codes measure RoCoF and as a profile would have placed the windows:
//!
//! 1. **Find** events with the sliding-window RoCoF: the least-squares slope of the frequency
//!    over centred windows of 250 ms and 500 ms (grid-codes.md §10.1: "sliding-window mean,
//!    default windows 250 ms, 500 ms, …"). A sample belongs to an event where the 500 ms RoCoF
//!    reaches the threshold; the 250 ms RoCoF, sharper, gives rough ramp edges (where it crosses
//!    half its peak).
//! 2. **Locate** each ramp's start and end with a continuous piecewise-linear least-squares fit
//!    of the frequency whose breakpoints are searched on the sample grid (coordinate descent,
//!    coarse to fine). A threshold crossing lags the true start by threshold/RoCoF; the fit does
//!    not, and lands on the kink within a few samples even with recorder noise.
//!
//! Every segment of the fit whose slope reaches the threshold is a [`Window`] of kind `Ramp`, so
//! a down-then-up event gives two windows sharing their middle breakpoint, like the profile.

use crate::numeric::{median_in_place, noise_sigma, partition_from, prefix_line_sums, solve_dense};
use crate::scorecard::DetectedEvent;
use crate::trace::Trace;
use crate::window::{Window, WindowKind};

/// The sliding RoCoF windows of grid practice, s.
pub const ROCOF_WINDOWS_S: [f64; 2] = [0.25, 0.5];
/// Default threshold: 0.002 pu/s of nominal frequency (0.1 Hz/s at 50 Hz, 0.12 Hz/s at 60 Hz),
/// twenty times the 500 ms RoCoF noise of a 10 samples/s recorder with 5 mHz noise.
pub const DEFAULT_MIN_ROCOF_PU_PER_S: f64 = 0.002;
/// Data on each side of an event's outer breakpoints that the fit uses, s.
const FIT_MARGIN_S: f64 = 0.5;
/// The onset threshold is this many standard deviations of the onset window's RoCoF noise...
pub const ONSET_NOISE_FACTOR: f64 = 4.0;
/// ...and at least this fraction of the event's own |RoCoF|.
pub const ONSET_MIN_FRACTION: f64 = 0.01;

/// What counts as an event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectOptions {
    pub nominal_frequency_hz: f64,
    /// Smallest |RoCoF| of an event, pu of nominal frequency per second.
    pub min_rocof_pu_per_s: f64,
}

impl DetectOptions {
    pub fn new(nominal_frequency_hz: f64) -> Self {
        Self { nominal_frequency_hz, min_rocof_pu_per_s: DEFAULT_MIN_ROCOF_PU_PER_S }
    }

    fn threshold_hz_per_s(&self) -> f64 {
        self.min_rocof_pu_per_s * self.nominal_frequency_hz
    }
}

/// Least-squares slope of `y` over the centred window `[t_i − w/2, t_i + w/2]` at every sample;
/// `None` where the window does not fit inside the record or holds fewer than two samples.
/// O(n) through prefix sums of shifted values (t − t₀, y − y₀), which keeps the cancellation
/// well below the slopes of interest for records of any practical length.
pub fn sliding_rocof(t: &[f64], y: &[f64], window_s: f64) -> Vec<Option<f64>> {
    let n = t.len();
    if n < 2 || !(window_s > 0.0) {
        return vec![None; n];
    }
    let sums = SlidingRocof::new(t, y, window_s);
    let (mut lo, mut hi) = (0usize, 0usize);
    (0..n)
        .map(|i| {
            let (from, to) = sums.edges(i)?;
            // The edges only move forward: walked on from the last sample's (not by `at`, whose
            // walk also looks back: 4 % more instructions in a one-hour recording's detection).
            while t[lo] < from {
                lo += 1;
            }
            while hi < n && t[hi] <= to {
                hi += 1;
            }
            sums.slope(lo, hi)
        })
        .collect()
}

/// The prefix sums behind [`sliding_rocof`], for a caller that asks for a few samples' RoCoF
/// only (the onset search going back from a window's start stops within a window's length):
/// the same number at each sample, without the slopes nobody reads.
struct SlidingRocof<'a> {
    t: &'a [f64],
    /// [`prefix_line_sums`] of the samples.
    sums: Vec<[f64; 4]>,
    half: f64,
    eps: f64,
}

impl<'a> SlidingRocof<'a> {
    /// At least two samples and a positive window.
    fn new(t: &'a [f64], y: &[f64], window_s: f64) -> Self {
        Self { t, sums: prefix_line_sums(t, y), half: 0.5 * window_s, eps: 1e-9 * window_s }
    }

    /// The times between which the samples of sample `i`'s window lie (`from` ≤ t ≤ `to`);
    /// `None` where the window reaches outside the record.
    fn edges(&self, i: usize) -> Option<(f64, f64)> {
        let (t, half, eps) = (self.t, self.half, self.eps);
        if t[i] - half < t[0] - eps || t[i] + half > t[t.len() - 1] + eps {
            return None;
        }
        Some((t[i] - half - eps, t[i] + half + eps))
    }

    /// The slope over the samples `lo..hi`.
    fn slope(&self, lo: usize, hi: usize) -> Option<f64> {
        let m = (hi - lo) as f64;
        if m < 2.0 {
            return None;
        }
        let (a, b) = (self.sums[lo], self.sums[hi]);
        let (s_t, s_y) = (b[0] - a[0], b[1] - a[1]);
        let sxx = (b[2] - a[2]) - s_t * s_t / m;
        let sxy = (b[3] - a[3]) - s_t * s_y / m;
        if sxx > 0.0 {
            Some(sxy / sxx).filter(|v| v.is_finite())
        } else {
            None
        }
    }

    /// [`sliding_rocof`] at sample `i`, its window's samples walked to from `near` (the last
    /// sample's, kept there for the next).
    fn at(&self, i: usize, near: &mut (usize, usize)) -> Option<f64> {
        let (from, to) = self.edges(i)?;
        self.slope(partition_from(self.t, &mut near.0, |x| x < from), partition_from(self.t, &mut near.1, |x| x <= to))
    }
}

/// A sliding RoCoF window of `window_s`, widened on a coarse record to hold at least three
/// samples (two sample periods), so a 1 sample/s recording still has a RoCoF.
pub fn effective_window_s(median_step_s: f64, window_s: f64) -> f64 {
    window_s.max(2.0 * median_step_s)
}

/// The length of the sliding RoCoF window that places an event's onset: the shorter grid-code
/// window (250 ms), or three samples on a coarse record. It is also the guard between the
/// onset and the pre-event interval.
pub fn onset_window_s(trace: &Trace) -> f64 {
    effective_window_s(trace.median_step_s(), ROCOF_WINDOWS_S[0])
}

/// The onset of the event whose first window starts at `start_s`: going back from the window's
/// start, the last time at which the sliding RoCoF (centred, [`onset_window_s`]) is still below
/// a noise-based threshold, [`ONSET_NOISE_FACTOR`] standard deviations of that RoCoF's noise
/// (from the recorder's noise, [`noise_sigma`]) and at least [`ONSET_MIN_FRACTION`] of the
/// event's `rocof_hz_per_s`. On a curved onset this is where the frequency starts to move, not
/// where the steep part begins, so a pre-event interval that ends before it lies outside the
/// response. Where the sliding window runs out of data before the threshold is met, the onset
/// is the earliest time with a full window.
pub fn onset_before(trace: &Trace, start_s: f64, rocof_hz_per_s: f64) -> f64 {
    if let Some(onset) = onset_on_quiet_noise(trace, start_s, rocof_hz_per_s) {
        return onset;
    }
    let t = trace.time_s();
    let f = trace.frequency_hz();
    let w = onset_window_s(trace);
    let dt = trace.median_step_s();
    let samples = if dt > 0.0 { (w / dt).floor() + 1.0 } else { 2.0 };
    let sigma_rocof = noise_sigma(f) * (12.0 / (samples * w * w)).sqrt();
    let threshold = (ONSET_NOISE_FACTOR * sigma_rocof).max(ONSET_MIN_FRACTION * rocof_hz_per_s.abs());
    let hi = t.partition_point(|&x| x <= start_s + w).max(2).min(t.len());
    // Only the samples from the window's start back to the onset are asked for.
    let r = SlidingRocof::new(&t[..hi], &f[..hi], w);
    let i0 = t.partition_point(|&x| x <= start_s).saturating_sub(1).min(hi - 1);
    let mut onset = t[i0];
    let mut near = (i0, i0);
    for i in (0..=i0).rev() {
        match r.at(i, &mut near) {
            Some(v) if v.abs() >= threshold => onset = t[i],
            Some(_) => return t[i],
            None => break,
        }
    }
    onset
}

/// The quiet stretch whose RoCoF noise sets the onset threshold: from this long before the
/// window's start...
pub const QUIET_FROM_S: f64 = 12.0;
/// ...to this long before it, s.
pub const QUIET_TO_S: f64 = 2.0;
/// The onset's RoCoF window is the shortest of 1, 2, 4 and 8 × [`onset_window_s`] whose noise
/// (four standard deviations on the quiet stretch) is at most this fraction of the event's
/// |RoCoF|: a noisy record is searched with a longer window, which sees a small RoCoF.
pub const ONSET_NOISE_MAX_FRACTION: f64 = 0.1;

/// The onset where the record has a quiet stretch ([`QUIET_FROM_S`] to [`QUIET_TO_S`] before the
/// window, at least 20 RoCoF values): the RoCoF noise is measured there (1.4826 × the median
/// absolute deviation of the sliding RoCoF), the same whether the samples are a recorder's or a
/// simulation's interpolation of them, and the sliding window is widened until that noise lets a
/// tenth of the event's RoCoF be seen. Going back from the window's start, the onset is the last
/// time the RoCoF is still below four standard deviations of its noise (at least
/// [`ONSET_MIN_FRACTION`] of the event's RoCoF). `None` without such a stretch (a profile whose
/// event starts a second into the run): [`onset_before`] then estimates the noise from the
/// samples themselves.
fn onset_on_quiet_noise(trace: &Trace, start_s: f64, rocof_hz_per_s: f64) -> Option<f64> {
    let t = trace.time_s();
    let f = trace.frequency_hz();
    let r_abs = rocof_hz_per_s.abs();
    if !(r_abs > 0.0) || start_s - QUIET_FROM_S < t[0] {
        return None;
    }
    let w0 = onset_window_s(trace);
    for k in [1.0, 2.0, 4.0, 8.0] {
        let w = k * w0;
        let lo = t.partition_point(|&x| x < start_s - QUIET_FROM_S - w);
        let hi = t.partition_point(|&x| x <= start_s + w).max(lo + 2).min(t.len());
        let r = sliding_rocof(&t[lo..hi], &f[lo..hi], w);
        let quiet: Vec<f64> = (lo..hi)
            .filter(|&i| t[i] >= start_s - QUIET_FROM_S && t[i] <= start_s - QUIET_TO_S)
            .filter_map(|i| r[i - lo])
            .collect();
        if quiet.len() < 20 {
            return None;
        }
        let mut dev = quiet.clone();
        let med = median_in_place(&mut dev)?;
        let mut abs: Vec<f64> = quiet.iter().map(|v| (v - med).abs()).collect();
        let sigma = 1.4826 * median_in_place(&mut abs).unwrap_or(0.0);
        let noise = ONSET_NOISE_FACTOR * sigma;
        if noise > ONSET_NOISE_MAX_FRACTION * r_abs && k < 8.0 {
            continue;
        }
        let threshold = noise.max(ONSET_MIN_FRACTION * r_abs);
        let i0 = t.partition_point(|&x| x <= start_s).saturating_sub(1).clamp(lo, hi - 1);
        let mut onset = t[i0];
        for i in (lo..=i0).rev() {
            match r[i - lo] {
                Some(v) if v.abs() >= threshold => onset = t[i],
                Some(_) => return Some(t[i]),
                None => break,
            }
        }
        return Some(onset);
    }
    None
}

/// A continuous piecewise-linear least-squares fit over samples `lo..hi` with breakpoints at
/// the sample indices `knots`; returns the sum of squared residuals and the segment slopes
/// (`knots.len() + 1` of them, the first before the first knot).
fn hinge_fit(t: &[f64], y: &[f64], lo: usize, hi: usize, knots: &[usize]) -> Option<(f64, Vec<f64>)> {
    #[cfg(test)]
    tests::FITTED.with(|n| n.set(n.get() + hi - lo));
    let m = knots.len() + 2;
    let (ta, ya) = (t[lo], y[lo]);
    let kt: Vec<f64> = knots.iter().map(|&k| t[k] - ta).collect();
    let mut a = vec![0.0; m * m];
    let mut b = vec![0.0; m];
    let mut phi = vec![0.0; m];
    let basis = |x: f64, phi: &mut [f64]| {
        phi[0] = 1.0;
        phi[1] = x;
        for (p, &k) in phi[2..].iter_mut().zip(&kt) {
            *p = (x - k).max(0.0);
        }
    };
    for i in lo..hi {
        basis(t[i] - ta, &mut phi);
        let v = y[i] - ya;
        for r in 0..m {
            b[r] += phi[r] * v;
            for c in 0..m {
                a[r * m + c] += phi[r] * phi[c];
            }
        }
    }
    solve_dense(&mut a, &mut b, m)?;
    let mut sse = 0.0;
    for i in lo..hi {
        basis(t[i] - ta, &mut phi);
        let fit: f64 = phi.iter().zip(&b).map(|(p, c)| p * c).sum();
        let e = y[i] - ya - fit;
        sse += e * e;
    }
    let mut slopes = Vec::with_capacity(knots.len() + 1);
    let mut s = b[1];
    slopes.push(s);
    for c in &b[2..] {
        s += c;
        slopes.push(s);
    }
    Some((sse, slopes))
}

/// Moves each knot, one at a time, to the sample index in its search range that minimises the
/// fit's residual, coarse to fine, until no knot moves.
fn refine_knots(t: &[f64], y: &[f64], lo: usize, hi: usize, knots: &mut [usize], reach: &[(usize, usize)]) {
    let sse_of = |knots: &[usize]| hinge_fit(t, y, lo, hi, knots).map_or(f64::INFINITY, |(s, _)| s);
    for _sweep in 0..20 {
        let mut moved = false;
        for k in 0..knots.len() {
            let prev = if k == 0 { lo + 1 } else { knots[k - 1] + 2 };
            let next = if k + 1 == knots.len() { hi.saturating_sub(2) } else { knots[k + 1].saturating_sub(2) };
            let a = reach[k].0.max(prev);
            let b = reach[k].1.min(next);
            if a > b {
                continue;
            }
            let mut trial = knots.to_vec();
            let mut best = (sse_of(knots), knots[k]);
            let mut step = ((b - a) / 32).max(1);
            let (mut from, mut to) = (a, b);
            loop {
                let mut j = from;
                while j <= to {
                    trial[k] = j;
                    let s = sse_of(&trial);
                    if s < best.0 {
                        best = (s, j);
                    }
                    j += step;
                }
                if step == 1 {
                    break;
                }
                from = best.1.saturating_sub(step).max(a);
                to = (best.1 + step).min(b);
                step = (step / 4).max(1);
            }
            if best.1 != knots[k] {
                knots[k] = best.1;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
}

/// A run of the 500 ms RoCoF that reached the detection threshold lasts while it stays above
/// this fraction of it.
pub const HOLD_FRACTION: f64 = 0.5;

/// Whether a segment's fitted slope stands out of the recorder's noise: at least
/// [`ONSET_NOISE_FACTOR`] standard deviations of the slope that a least-squares line through
/// `samples` samples over `span_s` fits to white noise of `sigma` (σ·√(12 / (n·L²)), from the
/// samples' spread). A 140 ms fragment at −0.15 Hz/s on 5 mHz of noise at 50 samples/s is 3.3
/// such deviations: noise. A 50 ms test-signal step of 12 Hz/s is 60.
fn significant(slope: f64, samples: usize, span_s: f64, sigma: f64) -> bool {
    let n = samples as f64;
    if !(sigma > 0.0) || samples < 3 || !(span_s > 0.0) {
        return true;
    }
    slope.abs() >= ONSET_NOISE_FACTOR * sigma * (12.0 / (n * span_s * span_s)).sqrt()
}

/// Re-places the start of each ramp that follows a quiet segment (|slope| below half of `thr`
/// before the knot, over the fit's margin before a cluster's first knot or four short windows
/// or more between ramps; at or above `thr` after) by a fit of the samples near it only: a single knot between two
/// straight lines, over the short RoCoF window before the knot and the same after it, then,
/// from the knot so found, half of it after (at least three samples), within the midpoints to
/// the neighbouring knots. The fit of the whole event draws a straight line through a curved ramp
/// (a trip's RoCoF, steepest at the onset and decaying), which meets the flat pre-event line
/// before the onset: 26 ms early for a decay of τ = 1 s at 1000 samples/s, 114 ms for τ = 3 s, and
/// a lag-free unit read 5 % low over the samples before its event. Over the short window the
/// curve bends little, and the knot lands within a few milliseconds. Whether a knot moved.
#[allow(clippy::too_many_arguments)]
fn sharpen_onsets(
    t: &[f64],
    y: &[f64],
    lo: usize,
    hi: usize,
    knots: &mut [usize],
    slopes: &[f64],
    thr: f64,
    short: f64,
) -> bool {
    let mut moved = false;
    for j in 0..knots.len() {
        // A quiet segment before the knot: the fit's margin before a cluster's first knot (no
        // event within twice the margin), or a segment of four short windows or more between
        // two ramps; not an oscillation's turning point between two half-cycles, whose knots
        // the whole fit places better.
        let long = j == 0 || t[knots[j]] - t[knots[j - 1]] >= 4.0 * short;
        let quiet = slopes[j].abs() < 0.5 * thr && long;
        if !(quiet && slopes.get(j + 1).is_some_and(|s| s.abs() >= thr)) {
            continue;
        }
        let k0 = knots[j];
        let left = if j == 0 { lo } else { usize::midpoint(knots[j - 1], k0) };
        let right = knots.get(j + 1).map_or(hi, |&next| usize::midpoint(k0, next) + 1);
        // First over the short window after the knot, which reaches the onset from a knot the
        // whole fit placed early; then over half of it (at least three samples) after the knot so
        // found: the curve's bias on the knot grows with the square of that span.
        let mut k = k0;
        for after in [short, (0.5 * short).max(3.0 * (t[k0.min(t.len() - 2) + 1] - t[k0]))] {
            let a = t.partition_point(|&x| x < t[k] - short).max(left);
            let b = t.partition_point(|&x| x <= t[k] + after).min(right).min(hi);
            if b < a + 6 {
                break;
            }
            let mut local = [k];
            refine_knots(t, y, a, b, &mut local, &[(a + 1, b - 2)]);
            k = local[0];
        }
        if k != k0 {
            knots[j] = k;
            moved = true;
        }
    }
    moved
}

/// A fitted segment shorter than this fraction of the short RoCoF window is not a ramp: its
/// slope is the recorder's noise (a 40 ms "window" at −0.56 Hz/s inside a −0.1 Hz/s event).
pub const MIN_SEGMENT_FRACTION: f64 = 0.5;

/// Within a cluster of more than one ramp, removes the knots of segments shorter than
/// [`MIN_SEGMENT_FRACTION`] × `short`, shortest first: of the two knots of such a segment the
/// one whose removal leaves the smaller residual goes, and the rest are refitted. A cluster of
/// one ramp keeps its start and end, however short (every ramp of ≥ 0.25 s is found).
fn merge_short_segments(
    t: &[f64],
    y: &[f64],
    lo: usize,
    hi: usize,
    knots: &mut Vec<usize>,
    reach: &mut Vec<(usize, usize)>,
    short: f64,
) {
    let min_s = MIN_SEGMENT_FRACTION * short;
    while knots.len() > 2 {
        let shortest = (0..knots.len() - 1)
            .map(|j| (j, t[knots[j + 1]] - t[knots[j]]))
            .filter(|&(_, d)| d < min_s)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((j, _)) = shortest else { break };
        let sse_without = |k: usize| {
            let mut trial = knots.clone();
            trial.remove(k);
            hinge_fit(t, y, lo, hi, &trial).map_or(f64::INFINITY, |(s, _)| s)
        };
        let drop = if sse_without(j) <= sse_without(j + 1) { j } else { j + 1 };
        knots.remove(drop);
        reach.remove(drop);
        refine_knots(t, y, lo, hi, knots, reach);
    }
}

/// Whether the last segment between knots of a fit that reaches the record's end is a ramp that
/// runs into that end: the fit without its last knot, the segment then running to the last
/// sample with the same sign, explains the samples as well (its residual at most 9 σ² of the
/// noise larger, a 3-σ change on the one degree of freedom the knot adds). Then the slopes of
/// that fit, the last segment's last; otherwise `None`. A ramp that ends before the record
/// does, with a hold after it, needs its knot and keeps it.
fn runs_into_the_end(
    t: &[f64],
    y: &[f64],
    lo: usize,
    knots: &[usize],
    sse: f64,
    slopes: &[f64],
    sigma: f64,
) -> Option<Vec<f64>> {
    let (&last, rest) = knots.split_last()?;
    if rest.is_empty() {
        return None;
    }
    let hi = t.len();
    let (sse_without, slopes_without) = hinge_fit(t, y, lo, hi, rest)?;
    let before = slopes[knots.len() - 1];
    let after = *slopes_without.last()?;
    let floor = 1e-12 * (hi - lo) as f64;
    let same = before.signum() == after.signum() && sse_without - sse <= 9.0 * sigma * sigma + floor;
    (same && last + 1 < hi).then_some(slopes_without)
}

/// The rough edges of the ramps in `signed` (sample, 250 ms RoCoF of the run's sign): the span
/// above half its peak, then the same beyond a gap on either side (the RoCoF below the
/// threshold `thr` between that span's shoulders and the side's ramp), where that holds a ramp
/// of its own: at least the short RoCoF window `short` of samples at or above the threshold.
fn rough_edges(t: &[f64], signed: &[(usize, f64)], thr: f64, short: f64, edges: &mut Vec<(usize, usize)>) {
    let peak = signed.iter().map(|&(_, r)| r).fold(0.0, f64::max);
    if !(peak > 0.0) {
        return;
    }
    let Some(s) = signed.iter().position(|&(_, r)| r >= 0.5 * peak) else { return };
    let e = signed.iter().rposition(|&(_, r)| r >= 0.5 * peak).unwrap_or(s);
    if signed[e].0 <= signed[s].0 {
        return;
    }
    edges.push((signed[s].0, signed[e].0));
    // Beyond the span's shoulders (half the window on either side), a side holds a ramp of its
    // own when at least the short window of its samples is above the threshold and either a
    // gap, the RoCoF below the threshold, separates it from the span (a plateau between two
    // drops) or its RoCoF is steady (a staircase: −1 Hz/s, then −0.4 Hz/s with no plateau). A
    // RoCoF that only decays from the peak (a dip towards its nadir) is one ramp: it falls on
    // through the side, from below half the peak down to the threshold, and is not steady.
    let ramp_in = |side: &[(usize, f64)]| above(side, thr).is_some_and(|(a, b)| t[side[b].0] - t[side[a].0] >= short);
    let left = signed.partition_point(|&(i, _)| t[i] < t[signed[s].0] - 0.5 * short);
    let right = signed.partition_point(|&(i, _)| t[i] <= t[signed[e].0] + 0.5 * short);
    let (before, after) = (&signed[..left], &signed[right..]);
    let gap_before = before.iter().rposition(|&(_, r)| r >= thr).is_some_and(|j| j + 1 < before.len());
    let gap_after = after.iter().position(|&(_, r)| r >= thr).is_some_and(|j| j > 0);
    for (side, gap) in [(before, gap_before), (after, gap_after)] {
        if ramp_in(side) && (gap || steady(t, side, thr, short)) {
            rough_edges(t, side, thr, short, edges);
        }
    }
}

/// The positions in `side` (sample, RoCoF) of its first and last RoCoF at or above `thr`.
fn above(side: &[(usize, f64)], thr: f64) -> Option<(usize, usize)> {
    Some((side.iter().position(|&(_, r)| r >= thr)?, side.iter().rposition(|&(_, r)| r >= thr)?))
}

/// Largest ratio between the mean RoCoF of the two halves of a steady ramp ([`steady`]). A
/// RoCoF that decays exponentially from a peak P down to the threshold θ has √(P/2θ) between
/// the halves of its tail, so a dip of 3θ or more is never steady; a staircase's ramp is 1.
pub const STEADY_RATIO: f64 = 1.2;

/// Whether the RoCoF of `side` (sample, RoCoF of the run's sign) holds one level: inside its
/// first and last samples at or above `thr`, half the short window in from each (where the
/// sliding window straddles the ramp's ends), over at least the short window, the mean RoCoF of
/// the first half and of the second are within [`STEADY_RATIO`] of each other (means over
/// halves, so that the recorder's noise on single values does not decide).
fn steady(t: &[f64], side: &[(usize, f64)], thr: f64, short: f64) -> bool {
    let Some((a, b)) = above(side, thr) else { return false };
    let (ta, tb) = (t[side[a].0] + 0.5 * short, t[side[b].0] - 0.5 * short);
    if tb - ta < short {
        return false;
    }
    let mid = 0.5 * (ta + tb);
    let mean = |from: f64, to: f64| {
        let (sum, n) = side[a..=b]
            .iter()
            .filter(|&&(i, _)| t[i] >= from && t[i] <= to)
            .fold((0.0, 0usize), |(s, n), &(_, r)| (s + r, n + 1));
        (n > 0).then(|| sum / n as f64)
    };
    let (Some(m1), Some(m2)) = (mean(ta, mid), mean(mid, tb)) else { return false };
    let (lo, hi) = (m1.min(m2), m1.max(m2));
    lo >= thr && hi <= STEADY_RATIO * lo
}

/// Most knots fitted together. A continuous piecewise-linear fit costs (samples × knots²) per
/// trial position and refining takes (knots × positions) trials, so a forced oscillation whose
/// every half-cycle crosses the threshold (one cluster of hundreds of knots) took 20 minutes for
/// two minutes of record. Longer clusters are fitted in groups of this many knots, each sharing
/// its first knot with the previous group's last, over the samples between the midpoints to the
/// neighbouring knots: the cost grows with the record's length, not with its cube.
pub const MAX_KNOTS_PER_FIT: usize = 16;

/// The knot groups of the clusters, each with the span of time it is fitted over: a cluster's
/// knots with its fit margin (cut at the midpoint to the next cluster), or, for a cluster of
/// more than [`MAX_KNOTS_PER_FIT`] knots, groups of that many.
fn fit_groups(t: &[f64], clusters: &[Vec<usize>], margin: f64) -> Vec<(Vec<usize>, f64, f64)> {
    let mut groups = Vec::new();
    for (ci, cluster) in clusters.iter().enumerate() {
        let first = cluster[0];
        let last = *cluster.last().expect("non-empty");
        let mut lo_t = t[first] - margin;
        let mut hi_t = t[last] + margin;
        if ci > 0 {
            lo_t = lo_t.max(0.5 * (t[*clusters[ci - 1].last().expect("non-empty")] + t[first]));
        }
        if let Some(next) = clusters.get(ci + 1) {
            hi_t = hi_t.min(0.5 * (t[last] + t[next[0]]));
        }
        if cluster.len() <= MAX_KNOTS_PER_FIT {
            groups.push((cluster.clone(), lo_t, hi_t));
            continue;
        }
        // Groups overlap by one knot: the segment that starts at a group's last knot is the
        // next group's first.
        let mut a = 0;
        while a + 1 < cluster.len() {
            let b = (a + MAX_KNOTS_PER_FIT - 1).min(cluster.len() - 1);
            let from = if a == 0 { lo_t } else { 0.5 * (t[cluster[a - 1]] + t[cluster[a]]) };
            let to = if b + 1 == cluster.len() { hi_t } else { 0.5 * (t[cluster[b]] + t[cluster[b + 1]]) };
            groups.push((cluster[a..=b].to_vec(), from, to));
            a = b;
        }
    }
    groups
}

/// The largest-magnitude value of a sliding RoCoF over samples `a..=b`.
fn extreme(r: &[Option<f64>], a: usize, b: usize) -> Option<f64> {
    r[a..=b].iter().flatten().copied().max_by(|x, y| x.abs().total_cmp(&y.abs()))
}

/// Runs of one sign where the 500 ms RoCoF `r500` reaches the threshold `thr`, each held for as
/// long as it stays above [`HOLD_FRACTION`] of it (hysteresis: a ramp at the threshold is one
/// run, not the fragments where the noise lifts it over): (first, last sample, sign).
fn threshold_runs(r500: &[Option<f64>], thr: f64) -> Vec<(usize, usize, f64)> {
    let n = r500.len();
    let mut runs: Vec<(usize, usize, f64)> = Vec::new();
    for (i, r) in r500.iter().enumerate() {
        let Some(r) = r.filter(|r| r.abs() >= thr) else { continue };
        let sign = r.signum();
        match runs.last_mut() {
            Some((_, end, s)) if *end + 1 == i && *s == sign => *end = i,
            _ => runs.push((i, i, sign)),
        }
    }
    let held = |i: usize, sign: f64| r500[i].is_some_and(|r| r * sign >= HOLD_FRACTION * thr);
    for run in &mut runs {
        while run.0 > 0 && held(run.0 - 1, run.2) {
            run.0 -= 1;
        }
        while run.1 + 1 < n && held(run.1 + 1, run.2) {
            run.1 += 1;
        }
    }
    runs.dedup_by(|b, a| {
        let joined = b.2 == a.2 && b.0 <= a.1 + 1;
        if joined {
            a.1 = a.1.max(b.1);
        }
        joined
    });
    runs
}

/// Whether a run of the 500 ms RoCoF over the threshold (samples `a..=b`) is more than the
/// recorder's noise: the slope of a line through the frequency over the run and the half
/// window `half` on either side (the RoCoF is centred) passes [`significant`]. A threshold set
/// within the noise (0.01 Hz/s on 5 mHz at 50 samples/s, where the 500 ms RoCoF of noise alone
/// has σ = 0.007 Hz/s) lifts the noise over it every second; those runs made one cluster of
/// the whole record, fitted knot by knot (an hour took minutes), and the final test dropped
/// their segments anyway. A slow ramp is a long run, and its slope stands out over its length.
fn stands_out(t: &[f64], f: &[f64], a: usize, b: usize, half: f64, sigma: f64) -> bool {
    let (from, to) = (t[a] - half, t[b] + half);
    let Some(line) = crate::numeric::fit_line(t, f, from, to) else { return true };
    let samples = crate::numeric::sample_range(t, from, to, true).len();
    significant(line.slope, samples, to.min(t[t.len() - 1]) - from.max(t[0]), sigma)
}

/// RoCoF events of the trace's frequency, each ramp a scoring window, with what was measured.
pub fn detect_events(trace: &Trace, opts: &DetectOptions) -> (Vec<Window>, Vec<DetectedEvent>) {
    let t = trace.time_s();
    let f = trace.frequency_hz();
    let n = t.len();
    let thr = opts.threshold_hz_per_s();
    if n < 4 || !(thr > 0.0) {
        return (Vec::new(), Vec::new());
    }
    // The grid-code windows, widened to three samples on a coarse record.
    let step = trace.median_step_s();
    let short = effective_window_s(step, ROCOF_WINDOWS_S[0]);
    let margin = FIT_MARGIN_S.max(effective_window_s(step, ROCOF_WINDOWS_S[1]));
    let r250 = sliding_rocof(t, f, short);
    let r500 = sliding_rocof(t, f, effective_window_s(step, ROCOF_WINDOWS_S[1]));

    // A fitted slope this many standard deviations of the recorder's noise is a ramp.
    let sigma = noise_sigma(f);
    let half = 0.5 * effective_window_s(step, ROCOF_WINDOWS_S[1]);
    let runs: Vec<_> =
        threshold_runs(&r500, thr).into_iter().filter(|&(a, b, _)| stands_out(t, f, a, b, half, sigma)).collect();
    // Rough edges: where the 250 ms RoCoF, of the run's sign, is above half its peak, and the
    // ramps of their own beyond a gap (a second drop after a plateau), by `rough_edges`.
    let mut edges: Vec<(usize, usize)> = Vec::new();
    for (k, &(a, b, sign)) in runs.iter().enumerate() {
        // Half a window's reach beyond the run, but not into a neighbouring run (whose shoulder
        // would pass for a ramp of this one).
        let prev_end = k.checked_sub(1).map_or(0, |j| runs[j].1 + 1);
        let next_start = runs.get(k + 1).map_or(n - 1, |r| r.0.saturating_sub(1));
        let from = t.partition_point(|&x| x < t[a] - short).max(prev_end).min(a);
        let to = t.partition_point(|&x| x <= t[b] + short).saturating_sub(1).min(next_start).max(b);
        let signed: Vec<(usize, f64)> = (from..=to).filter_map(|i| r250[i].map(|r| (i, r * sign))).collect();
        let before = edges.len();
        rough_edges(t, &signed, thr, short, &mut edges);
        if edges.len() == before {
            edges.push((a, b.max(a + 1).min(n - 1)));
        }
    }
    edges.sort_unstable();
    // Clusters of ramps fitted together: those whose fit margins overlap. Within a cluster,
    // edges closer than the short RoCoF window are one breakpoint (a down-then-up kink).
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    let mut cluster_end = f64::NEG_INFINITY;
    for (s, e) in edges {
        if t[s] - cluster_end >= 2.0 * margin || clusters.is_empty() {
            clusters.push(Vec::new());
        }
        cluster_end = cluster_end.max(t[e]);
        let c = clusters.last_mut().expect("pushed above");
        // A ramp's start meets the previous ramp's end at a down-then-up kink: the two edges are
        // one breakpoint. A ramp's own start and end are never merged, however short the ramp.
        match c.last_mut() {
            Some(last) if t[s] - t[*last] < short => *last = usize::midpoint(*last, s),
            _ => c.push(s),
        }
        c.push(e.max(*c.last().expect("pushed above") + 1));
    }
    let mut windows = Vec::new();
    let mut events = Vec::new();
    for (cluster, lo_t, hi_t) in fit_groups(t, &clusters, margin) {
        let lo = t.partition_point(|&x| x < lo_t);
        let hi = t.partition_point(|&x| x <= hi_t);
        if hi - lo < cluster.len() + 3 {
            continue;
        }
        let reach: Vec<(usize, usize)> = cluster
            .iter()
            .map(|&k| {
                (t.partition_point(|&x| x < t[k] - short), t.partition_point(|&x| x <= t[k] + short).saturating_sub(1))
            })
            .collect();
        let mut ks = cluster.clone();
        let mut reach = reach;
        refine_knots(t, f, lo, hi, &mut ks, &reach);
        merge_short_segments(t, f, lo, hi, &mut ks, &mut reach, short);
        let Some((mut sse, mut slopes)) = hinge_fit(t, f, lo, hi, &ks) else { continue };
        let plain = ks.clone();
        if sharpen_onsets(t, f, lo, hi, &mut ks, &slopes, thr, short) {
            // A refit that does not solve keeps the knots as the whole fit placed them.
            match hinge_fit(t, f, lo, hi, &ks) {
                Some((s, refit)) => (sse, slopes) = (s, refit),
                None => ks = plain,
            }
        }
        if hi == n {
            if let Some(tail) = runs_into_the_end(t, f, lo, &ks, sse, &slopes, sigma) {
                // The ramp's last knot is where the fit happened to cut it: it runs on to the
                // record's last sample (a knot there has no samples after it to fit).
                ks.pop();
                ks.push(n - 1);
                slopes = tail;
            }
        }
        for (j, pair) in ks.windows(2).enumerate() {
            let slope = slopes[j + 1];
            if slope.abs() < thr {
                continue;
            }
            let (a, b) = (pair[0], pair[1]);
            if !significant(slope, b + 1 - a, t[b] - t[a], sigma) {
                continue;
            }
            windows.push(Window { kind: WindowKind::Ramp, start_s: t[a], end_s: t[b] });
            events.push(DetectedEvent {
                start_s: t[a],
                end_s: t[b],
                rocof_fit_hz_per_s: slope,
                rocof_250ms_hz_per_s: extreme(&r250, a, b),
                rocof_500ms_hz_per_s: extreme(&r500, a, b),
            });
        }
    }
    (windows, events)
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        /// Samples passed through [`hinge_fit`] on this thread: the detector's work.
        pub(super) static FITTED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    /// Deterministic Gaussian noise (xorshift64* and Box–Muller) so the tests never flake.
    struct Noise(u64);
    impl Noise {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn gauss(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
        }
    }

    /// 50 Hz, down at `rate` Hz/s from `t1` for `len` s, then back up at the same rate.
    fn down_up(rate_hz: f64, t1: f64, len: f64, fs: f64, noise_hz: f64, seed: u64) -> Trace {
        let n = (8.0 * fs) as usize;
        let mut g = Noise(seed);
        let t: Vec<f64> = (0..=n).map(|i| i as f64 / fs).collect();
        let f: Vec<f64> = t
            .iter()
            .map(|&x| {
                let d = if x < t1 {
                    0.0
                } else if x < t1 + len {
                    -rate_hz * (x - t1)
                } else if x < t1 + 2.0 * len {
                    -rate_hz * (t1 + 2.0 * len - x)
                } else {
                    0.0
                };
                50.0 + d + noise_hz * g.gauss()
            })
            .collect();
        let p = vec![100.0; t.len()];
        Trace::new(t, f, p).unwrap()
    }

    #[test]
    fn sliding_rocof_is_the_ramp_slope_inside_and_none_at_the_ends() {
        let tr = down_up(2.0, 1.0, 1.0, 100.0, 0.0, 1);
        let r = sliding_rocof(tr.time_s(), tr.frequency_hz(), 0.25);
        assert!(r[0].is_none() && r[tr.len() - 1].is_none());
        // t = 1.5 s: the whole window lies on the down ramp.
        assert!((r[150].unwrap() + 2.0).abs() < 1e-9);
        assert!((r[250].unwrap() - 2.0).abs() < 1e-9);
        assert!(r[50].unwrap().abs() < 1e-12);
    }

    #[test]
    fn exact_ramps_are_located_on_their_breakpoints() {
        for fs in [10.0, 50.0, 1000.0] {
            let tr = down_up(2.0, 1.0, 1.0, fs, 0.0, 1);
            let (w, ev) = detect_events(&tr, &DetectOptions::new(50.0));
            let spans: Vec<(f64, f64)> = w.iter().map(|w| (w.start_s, w.end_s)).collect();
            assert_eq!(spans.len(), 2, "{fs}: {spans:?}");
            for ((a, b), (ea, eb)) in spans.iter().zip([(1.0, 2.0), (2.0, 3.0)]) {
                assert!((a - ea).abs() < 1e-9 && (b - eb).abs() < 1e-9, "{fs}: {spans:?}");
            }
            assert!((ev[0].rocof_fit_hz_per_s + 2.0).abs() < 1e-6);
            assert!((ev[1].rocof_fit_hz_per_s - 2.0).abs() < 1e-6);
        }
    }

    #[test]
    fn noisy_ramps_are_located_within_a_few_samples() {
        // 5 mHz frequency noise (the recorder noise), three rates, an off-grid start.
        for (fs, seed) in [(10.0, 7), (50.0, 8), (1000.0, 9)] {
            let tr = down_up(1.0, 1.3, 0.8, fs, 0.005, seed);
            let (w, _) = detect_events(&tr, &DetectOptions::new(50.0));
            assert_eq!(w.len(), 2, "{fs}: {w:?}");
            let tol = 3.0 / fs;
            for (got, want) in [(w[0].start_s, 1.3), (w[0].end_s, 2.1), (w[1].start_s, 2.1), (w[1].end_s, 2.9)] {
                assert!((got - want).abs() <= tol + 1e-9, "{fs}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn noise_alone_and_slow_drift_are_not_events() {
        let mut tr = down_up(0.0, 1.0, 1.0, 50.0, 0.005, 3);
        let (w, _) = detect_events(&tr, &DetectOptions::new(50.0));
        assert!(w.is_empty(), "{w:?}");
        // 0.05 Hz/s is below the 0.1 Hz/s threshold of a 50 Hz unit.
        tr = down_up(0.05, 1.0, 1.0, 50.0, 0.0, 3);
        assert!(detect_events(&tr, &DetectOptions::new(50.0)).0.is_empty());
    }

    /// A threshold set within the recorder's noise (0.01 Hz/s on 5 mHz at 50 samples/s, where the
    /// 500 ms RoCoF of noise alone has σ = 0.007 Hz/s) finds the events it finds above the
    /// noise, one window a ramp, and fits no knot in the noise between them: the detector's work
    /// stays within 3 times what it is at the default threshold (2 here: the events' runs are
    /// longer). Before, the noise over the threshold made the record one cluster fitted knot by
    /// knot: 68 M samples through the fits here against 46 k at the default, 47 s for an hour at
    /// 50 samples/s, and a window of noise (242.32–243.18 s here).
    #[test]
    fn a_threshold_within_the_noise_fits_no_noise() {
        let fs = 50.0;
        let mut g = Noise(11);
        let t: Vec<f64> = (0..=(300.0 * fs) as usize).map(|i| i as f64 / fs).collect();
        let event = |x: f64| {
            let s = (x - 60.0).rem_euclid(120.0);
            if !(60.0..=250.0).contains(&x) || s >= 7.0 {
                0.0
            } else if s < 1.0 {
                -s
            } else if s < 6.0 {
                -1.0
            } else {
                -1.0 + (s - 6.0)
            }
        };
        let f: Vec<f64> = t.iter().map(|&x| 50.0 + event(x) + 0.005 * g.gauss()).collect();
        let tr = Trace::new(t.clone(), f, vec![100.0; t.len()]).unwrap();
        let work = |hz_per_s: f64| {
            FITTED.with(|n| n.set(0));
            let (w, _) =
                detect_events(&tr, &DetectOptions { nominal_frequency_hz: 50.0, min_rocof_pu_per_s: hz_per_s / 50.0 });
            (w, FITTED.with(std::cell::Cell::get))
        };
        let (at_default, default_work) = work(0.1);
        let (low, low_work) = work(0.01);
        let spans = |w: &[Window]| w.iter().map(|w| (w.start_s, w.end_s)).collect::<Vec<_>>();
        assert_eq!(low.len(), 4, "{:?}", spans(&low));
        for (w, (a, b)) in low.iter().zip([(60.0, 61.0), (66.0, 67.0), (180.0, 181.0), (186.0, 187.0)]) {
            assert!((w.start_s - a).abs() <= 3.0 / fs && (w.end_s - b).abs() <= 3.0 / fs, "{:?}", spans(&low));
        }
        assert_eq!(spans(&low), spans(&at_default));
        assert!(low_work <= 3 * default_work, "{low_work} samples fitted at 0.01 Hz/s, {default_work} at 0.1 Hz/s");
    }

    #[test]
    fn a_single_ramp_then_hold_gives_one_window() {
        let t: Vec<f64> = (0..=600).map(|i| f64::from(i) * 0.01).collect();
        let f: Vec<f64> = t.iter().map(|&x| 60.0 - 0.5 * (x - 2.0).clamp(0.0, 2.0)).collect();
        let tr = Trace::new(t, f, vec![1.0; 601]).unwrap();
        let (w, ev) = detect_events(&tr, &DetectOptions::new(60.0));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!((w[0].start_s - 2.0).abs() < 1e-9 && (w[0].end_s - 4.0).abs() < 1e-9, "{w:?}");
        assert!((ev[0].rocof_500ms_hz_per_s.unwrap() + 0.5).abs() < 1e-9);
    }

    /// 50 Hz falling at `rate_hz` for 4 s from 2 s, then held, at 50 samples/s with 5 mHz of
    /// recorder noise (the grid's frequency as a PMU gives it).
    fn four_second_ramp(rate_hz: f64, seed: u64) -> Trace {
        let mut g = Noise(seed);
        let t: Vec<f64> = (0..=500).map(|i| f64::from(i) / 50.0).collect();
        let f: Vec<f64> = t.iter().map(|&x| 50.0 - rate_hz * (x - 2.0).clamp(0.0, 4.0) + 0.005 * g.gauss()).collect();
        let p = vec![100.0; t.len()];
        Trace::new(t, f, p).unwrap()
    }

    /// A ramp just above the detection threshold (0.105 against 0.1 Hz/s) is one window over
    /// the ramp, on every draw of the noise, not the fragments where the noise lifts its 500 ms
    /// RoCoF over the threshold (on 9415ea5: four windows of 0.34–1.2 s on the first draw).
    #[test]
    fn a_ramp_near_the_threshold_is_one_window_not_fragments() {
        for seed in 1..=20 {
            let (w, _) = detect_events(&four_second_ramp(0.105, seed), &DetectOptions::new(50.0));
            assert_eq!(w.len(), 1, "seed {seed}: {w:?}");
            assert!(w[0].start_s < 2.3 && w[0].end_s > 5.7, "seed {seed}: {w:?}");
        }
    }

    /// Exactly at the threshold a ramp is one window or none, never a window on noise: every
    /// window found holds most of the 4-s ramp (on 9415ea5: three fragments of 0.36–0.72 s on
    /// the first draw, and on a 10-minute record a 0.14 s window at −0.146 Hz/s, a slope of the
    /// noise, that a verdict then failed).
    #[test]
    fn a_ramp_at_the_threshold_gives_no_window_of_noise() {
        for seed in 1..=20 {
            let (w, _) = detect_events(&four_second_ramp(0.1, seed), &DetectOptions::new(50.0));
            assert!(w.len() <= 1 && w.iter().all(|w| w.end_s - w.start_s > 3.0), "seed {seed}: {w:?}");
        }
    }

    /// The significance rule keeps a 50-ms test-signal step (12 Hz/s over three samples at
    /// 50/s, 60 noise deviations) and refuses a 0.14 s fragment at −0.146 Hz/s (3.3).
    #[test]
    fn a_slope_is_significant_against_the_noise_of_its_own_samples() {
        assert!(significant(12.0, 3, 0.04, 0.005));
        assert!(!significant(0.146, 8, 0.14, 0.005));
        assert!(significant(0.102, 35, 0.68, 0.005));
        assert!(significant(0.1, 3, 0.04, 0.0), "no noise: every slope");
    }

    /// A minute of triangle wave (±0.5 Hz/s ramps of 1 s, no hold between them) at 50 samples/s:
    /// one cluster of 121 knots, fitted in groups of [`MAX_KNOTS_PER_FIT`]. Every ramp is a
    /// window on its own samples with its slope, the groups' seams included (on 269c58e the
    /// whole cluster was one fit: twenty minutes for two minutes of such a record).
    #[test]
    fn a_long_oscillation_is_fitted_in_groups_and_every_ramp_is_found() {
        const RAMPS: f64 = 60.0;
        let t: Vec<f64> = (0..=3300).map(|i| f64::from(i) / 50.0).collect();
        let tri = |x: f64| {
            let k = x.floor();
            let up = (k as i64) % 2 == 0;
            let frac = x - k;
            if up {
                0.5 * frac
            } else {
                0.5 * (1.0 - frac)
            }
        };
        // 2 s quiet, then 60 one-second ramps, then 4 s quiet.
        let f: Vec<f64> = t.iter().map(|&x| 50.0 - tri((x - 2.0).clamp(0.0, RAMPS))).collect();
        let tr = Trace::new(t, f, vec![100.0; 3301]).unwrap();
        let (w, ev) = detect_events(&tr, &DetectOptions::new(50.0));
        assert_eq!(w.len(), RAMPS as usize, "{w:?}");
        for (k, (w, e)) in w.iter().zip(&ev).enumerate() {
            let start = 2.0 + k as f64;
            assert!((w.start_s - start).abs() <= 0.02 && (w.end_s - start - 1.0).abs() <= 0.02, "ramp {k}: {w:?}");
            let want = if k % 2 == 0 { -0.5 } else { 0.5 };
            assert!((e.rocof_fit_hz_per_s - want).abs() < 1e-4, "ramp {k}: {e:?}");
        }
    }

    /// The groups of a long cluster hold at most [`MAX_KNOTS_PER_FIT`] knots, each sharing its
    /// first knot with the previous group's last (so every segment between two knots is in one
    /// group), and meet at the midpoint between neighbouring knots; a short cluster is one group
    /// over its margin.
    #[test]
    fn a_long_cluster_is_fitted_in_overlapping_groups() {
        let t: Vec<f64> = (0..=1000).map(f64::from).collect();
        let cluster: Vec<usize> = (10..=130).collect();
        let groups = fit_groups(&t, &[cluster.clone(), vec![500, 510]], 5.0);
        assert!(groups.iter().all(|g| g.0.len() <= MAX_KNOTS_PER_FIT), "{groups:?}");
        let long: Vec<_> = groups.iter().filter(|g| g.0[0] < 500).collect();
        assert_eq!(long.len(), 8);
        for pair in long.windows(2) {
            assert_eq!(pair[0].0.last(), pair[1].0.first());
            assert_eq!(pair[0].2, pair[1].1 + 1.0, "the seams: {pair:?}");
        }
        let covered: std::collections::BTreeSet<usize> = long.iter().flat_map(|g| g.0.iter().copied()).collect();
        assert_eq!(covered.into_iter().collect::<Vec<_>>(), cluster);
        assert_eq!((long[0].1, long[7].2), (5.0, 135.0));
        assert_eq!(groups.last().unwrap(), &(vec![500, 510], 495.0, 515.0));
    }

    /// A ramp that runs into the record's end (a recorder stopped, `--span` cut it) is a window
    /// to the last sample, with and without noise (on 269c58e: the window ended 0.18–0.38 s early,
    /// where the fit happened to put its knot, and a unit with a 0.1 s lag read 0.70 for 0.80);
    /// a ramp followed by a 0.3 s hold before the end keeps its own end.
    #[test]
    fn a_ramp_into_the_end_of_the_record_is_a_window_to_its_last_sample() {
        for (hold_s, noise) in [(0.0, 0.0), (0.0, 0.002), (0.3, 0.0), (0.3, 0.002)] {
            let mut g = Noise(5);
            let end: f64 = 20.0 + hold_s;
            let n = (end * 50.0).round() as usize;
            let t: Vec<f64> = (0..=n).map(|i| i as f64 / 50.0).collect();
            let f: Vec<f64> = t.iter().map(|&x| 50.0 - 0.5 * (x - 19.0).clamp(0.0, 1.0) + noise * g.gauss()).collect();
            let tr = Trace::new(t, f, vec![100.0; n + 1]).unwrap();
            let (w, _) = detect_events(&tr, &DetectOptions::new(50.0));
            assert_eq!(w.len(), 1, "hold {hold_s} noise {noise}: {w:?}");
            assert!(
                (w[0].start_s - 19.0).abs() <= 0.02 && (w[0].end_s - 20.0).abs() <= 0.02,
                "hold {hold_s} noise {noise}: {w:?}"
            );
        }
    }

    /// Two ramps of one sign with a plateau between them, one at half the other's slope or less:
    /// each is a window with its own slope, the slow one first or last (on 269c58e the slower
    /// ramp was dropped, and the plateau's 0.3 s read −0.42 Hz/s inside one window). A RoCoF that
    /// only falls from its peak, without a gap, stays one ramp (a dip towards its nadir).
    #[test]
    fn a_slower_ramp_beyond_a_plateau_is_a_window_of_its_own() {
        // (first slope, its length, plateau, second slope, its length)
        for (r1, l1, gap, r2, l2) in
            [(-0.5, 1.0, 0.3, -1.0, 1.0), (-1.0, 1.0, 0.4, -0.4, 2.0), (-0.3, 2.0, 0.5, -1.0, 1.0)]
        {
            let t: Vec<f64> = (0..=600).map(|i| f64::from(i) / 50.0).collect();
            let f: Vec<f64> = t
                .iter()
                .map(|&x| {
                    let a = (x - 5.0).clamp(0.0, l1);
                    let b = (x - 5.0 - l1 - gap).clamp(0.0, l2);
                    50.0 + r1 * a + r2 * b
                })
                .collect();
            let tr = Trace::new(t, f, vec![100.0; 601]).unwrap();
            let (w, ev) = detect_events(&tr, &DetectOptions::new(50.0));
            let case = format!("{r1} for {l1} s, {gap} s, {r2} for {l2} s: {w:?}");
            assert_eq!(w.len(), 2, "{case}");
            let second = 5.0 + l1 + gap;
            assert!((w[0].start_s - 5.0).abs() <= 0.02 && (w[0].end_s - 5.0 - l1).abs() <= 0.02, "{case}");
            assert!((w[1].start_s - second).abs() <= 0.02 && (w[1].end_s - second - l2).abs() <= 0.02, "{case}");
            assert!(
                (ev[0].rocof_fit_hz_per_s - r1).abs() < 1e-3 && (ev[1].rocof_fit_hz_per_s - r2).abs() < 1e-3,
                "{case}"
            );
        }
        // −1 Hz/s decaying with τ = 1 s: one window, from the start.
        let t: Vec<f64> = (0..=600).map(|i| f64::from(i) / 50.0).collect();
        let f: Vec<f64> = t.iter().map(|&x| 50.0 - (1.0 - (-(x - 2.0).max(0.0)).exp())).collect();
        let (w, _) = detect_events(&Trace::new(t, f, vec![100.0; 601]).unwrap(), &DetectOptions::new(50.0));
        assert!(w.len() == 1 && (w[0].start_s - 2.0).abs() <= 0.021, "{w:?}");
    }

    /// A trip's frequency, steepest at the onset and decaying (f = 50 − P·τ·(1 − e^{−(t−10)/τ})):
    /// the window starts within 5 ms of the onset (one sample at 50/s), and its fitted slope,
    /// over a window that starts there, is at least the mean RoCoF from the onset to the window's
    /// end. On 7926c06 the start was 26 ms early at 1000/s for τ = 1 s and 114 ms for τ = 3 s (the
    /// whole event's straight line through the curve meets the flat line before the onset), and a
    /// lag-free unit read 5 % low.
    #[test]
    fn a_trip_shaped_event_starts_at_its_onset() {
        for fs in [1000.0, 50.0] {
            for (peak, tau) in [(0.5, 1.0), (0.5, 3.0), (1.5, 0.5), (0.25, 2.0)] {
                for (noise, seed) in [(0.0, 1), (0.002, 5)] {
                    let n = (20.0 * fs) as usize;
                    let mut g = Noise(seed);
                    let t: Vec<f64> = (0..=n).map(|i| i as f64 / fs).collect();
                    let f: Vec<f64> = t
                        .iter()
                        .map(|&x| 50.0 - peak * tau * (1.0 - (-(x - 10.0).max(0.0) / tau).exp()) + noise * g.gauss())
                        .collect();
                    let (w, _) =
                        detect_events(&Trace::new(t, f, vec![100.0; n + 1]).unwrap(), &DetectOptions::new(50.0));
                    let case = format!("{fs}/s, {peak} Hz/s decaying with τ = {tau} s, noise {noise}: {w:?}");
                    assert!(!w.is_empty(), "{case}");
                    let tol = if noise > 0.0 { 0.012_f64 } else { 0.005 }.max(1.0 / fs);
                    assert!((w[0].start_s - 10.0).abs() <= tol, "{case}");
                }
            }
        }
    }

    /// Review of 50ee81e: a noisy ramp that runs into the record's end keeps its window when its
    /// onset is re-placed (the refit with the end knot did not solve, and the whole fit group was
    /// dropped), and an oscillation's half-cycles are not re-placed at their turning points (a
    /// 0.5 Hz swing read fragments of 0.2 s and lost two half-cycles).
    #[test]
    fn re_placing_onsets_keeps_a_ramp_into_the_end_and_an_oscillations_half_cycles() {
        for (fs, seed) in [(1000.0, 3), (1000.0, 4), (50.0, 3), (50.0, 4)] {
            let n = (12.0 * fs) as usize;
            let mut g = Noise(seed);
            let t: Vec<f64> = (0..=n).map(|i| i as f64 / fs).collect();
            let f: Vec<f64> = t.iter().map(|&x| 50.0 - 0.3 * (x - 10.0).max(0.0) + 0.005 * g.gauss()).collect();
            let (w, _) = detect_events(&Trace::new(t, f, vec![100.0; n + 1]).unwrap(), &DetectOptions::new(50.0));
            assert!(
                w.len() == 1 && (w[0].start_s - 10.0).abs() < 0.05 && (w[0].end_s - 12.0).abs() < 1e-9,
                "{fs}/s seed {seed}: {w:?}"
            );
        }
        for seed in [3, 4] {
            let n = 30 * 50;
            let mut g = Noise(seed);
            let t: Vec<f64> = (0..=n).map(|i| f64::from(i) / 50.0).collect();
            let f: Vec<f64> = t
                .iter()
                .map(|&x| 50.0 + 0.05 * (std::f64::consts::PI * (x - 10.0).max(0.0)).sin() + 0.005 * g.gauss())
                .collect();
            let (w, _) =
                detect_events(&Trace::new(t, f, vec![100.0; n as usize + 1]).unwrap(), &DetectOptions::new(50.0));
            assert!(w.iter().all(|w| w.end_s - w.start_s >= 0.3), "seed {seed}: a fragment in {w:?}");
            assert!(
                w.len() >= 10,
                "seed {seed}: {} windows for 20 half-cycles of which most exceed the threshold: {w:?}",
                w.len()
            );
        }
    }

    /// A staircase, two ramps of one sign without a plateau between (−1 Hz/s, then −0.4 Hz/s),
    /// is two windows whichever comes first, with and without 5 mHz of noise; a RoCoF that decays
    /// from its peak (a dip towards its nadir, from 0.5 to 2 Hz/s, τ from 0.5 to 3 s) stays one
    /// ramp. On a951ac8 the staircase's slower ramp was left out with no word.
    #[test]
    fn a_staircase_is_a_window_per_ramp_and_a_dip_one_window() {
        let t: Vec<f64> = (0..=1000).map(|i| f64::from(i) / 50.0).collect();
        for (r1, l1, r2, l2) in
            [(-1.0, 1.0, -0.4, 2.0), (-0.4, 2.0, -1.0, 1.0), (0.8, 1.5, 0.3, 3.0), (-0.5, 2.0, -0.2, 3.0)]
        {
            for (noise, seed) in [(0.0, 1), (0.005, 7), (0.005, 8)] {
                let mut g = Noise(seed);
                let f: Vec<f64> = t
                    .iter()
                    .map(|&x| {
                        50.0 + r1 * (x - 5.0).clamp(0.0, l1) + r2 * (x - 5.0 - l1).clamp(0.0, l2) + noise * g.gauss()
                    })
                    .collect();
                let (w, ev) =
                    detect_events(&Trace::new(t.clone(), f, vec![100.0; t.len()]).unwrap(), &DetectOptions::new(50.0));
                let case = format!("{r1} for {l1} s, then {r2} for {l2} s, noise {noise}: {w:?}");
                assert_eq!(w.len(), 2, "{case}");
                let tol = if noise > 0.0 { 0.06 } else { 0.021 };
                assert!((w[0].start_s - 5.0).abs() <= tol && (w[0].end_s - 5.0 - l1).abs() <= tol, "{case}");
                assert!((w[1].start_s - 5.0 - l1).abs() <= tol && (w[1].end_s - 5.0 - l1 - l2).abs() <= tol, "{case}");
                let slope_tol = if noise > 0.0 { 0.03 } else { 1e-3 };
                assert!(
                    (ev[0].rocof_fit_hz_per_s - r1).abs() < slope_tol
                        && (ev[1].rocof_fit_hz_per_s - r2).abs() < slope_tol,
                    "{case} {ev:?}"
                );
            }
        }
        for peak in [0.5, 1.0, 2.0] {
            for tau in [0.5, 1.0, 3.0] {
                for (noise, seed) in [(0.0, 1), (0.005, 3)] {
                    let mut g = Noise(seed);
                    let f: Vec<f64> = t
                        .iter()
                        .map(|&x| 50.0 - peak * tau * (1.0 - (-(x - 2.0).max(0.0) / tau).exp()) + noise * g.gauss())
                        .collect();
                    let (w, _) = detect_events(
                        &Trace::new(t.clone(), f, vec![100.0; t.len()]).unwrap(),
                        &DetectOptions::new(50.0),
                    );
                    assert_eq!(w.len(), 1, "dip of {peak} Hz/s, τ {tau} s, noise {noise}: {w:?}");
                }
            }
        }
    }
}
