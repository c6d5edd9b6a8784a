//! Small numerical helpers on sampled signals: interpolation, trapezoidal integration over an
//! arbitrary interval, least-squares line fits, the median sample step and a robust estimate of
//! a recorder's noise. Every function works on a non-uniform, strictly increasing time grid and
//! never divides by a zero-length interval.

/// `Some(x)` when `x` is finite, `None` otherwise: the one gate through which every reported
/// number passes, so NaN and infinity never reach a report.
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Index of the last sample with `t[i] <= at` (0 when `at` precedes the first sample).
pub fn index_at_or_before(t: &[f64], at: f64) -> usize {
    t.partition_point(|&ti| ti <= at).saturating_sub(1)
}

/// Linear interpolation of `y(t)` at `at`, clamped to the ends of the record.
pub fn interpolate(t: &[f64], y: &[f64], at: f64) -> f64 {
    clamped(t, y, at).unwrap_or_else(|| between(t, y, index_at_or_before(t, at), at))
}

/// The value of [`interpolate`] outside `(t[0], t[n − 1])`: NaN for no samples, else the nearest
/// end's; `None` inside.
fn clamped(t: &[f64], y: &[f64], at: f64) -> Option<f64> {
    let n = t.len();
    if n == 0 {
        Some(f64::NAN)
    } else if at <= t[0] {
        Some(y[0])
    } else if at >= t[n - 1] {
        Some(y[n - 1])
    } else {
        None
    }
}

/// The straight line between samples `i` and `i + 1` at `at`.
#[inline]
fn between(t: &[f64], y: &[f64], i: usize, at: f64) -> f64 {
    let (t0, t1) = (t[i], t[i + 1]);
    let w = (at - t0) / (t1 - t0);
    y[i] + w * (y[i + 1] - y[i])
}

/// [`interpolate`] for a run of queries in time order: the bracketing sample is found by walking
/// on from the last query's (a binary search per query when it goes back), and the value is the
/// same number `interpolate` gives.
#[derive(Debug, Clone)]
pub struct Interpolator<'a> {
    t: &'a [f64],
    y: &'a [f64],
    i: usize,
}

impl<'a> Interpolator<'a> {
    pub fn new(t: &'a [f64], y: &'a [f64]) -> Self {
        Self { t, y, i: 0 }
    }

    /// `interpolate(t, y, at)`.
    pub fn at(&mut self, at: f64) -> f64 {
        interpolate_from(self.t, self.y, at, &mut self.i)
    }
}

/// [`interpolate`] with the bracketing sample searched from `*cursor` (the last query's, kept
/// there for the next): walking on for a query later in time, a binary search for an earlier
/// one. The same number as `interpolate` wherever the cursor starts.
pub fn interpolate_from(t: &[f64], y: &[f64], at: f64, cursor: &mut usize) -> f64 {
    if let Some(v) = clamped(t, y, at) {
        return v;
    }
    // Here t[0] < at < t[n − 1]: the last sample at or before `at` is below n − 1.
    let mut i = (*cursor).min(t.len() - 2);
    if t[i] > at {
        i = index_at_or_before(t, at);
    }
    while t[i + 1] <= at {
        i += 1;
    }
    *cursor = i;
    between(t, y, i, at)
}

/// ∫ y dt over `[a, b]` by the trapezoidal rule on the sample grid, with the end points
/// interpolated linearly so that a window need not fall on samples. `t` increases (a trace's
/// times, checked when it is built): the samples inside are found by binary search.
pub fn integrate(t: &[f64], y: &[f64], a: f64, b: f64) -> f64 {
    if b <= a || t.len() < 2 {
        return 0.0;
    }
    let ya = interpolate(t, y, a);
    let yb = interpolate(t, y, b);
    // The samples strictly inside: from the first after `a` to the last before `b`. Between
    // them, the intervals of consecutive samples, summed in order (no index checked a sample).
    let start = t.partition_point(|&ti| ti <= a);
    let end = start + t[start..].partition_point(|&ti| ti < b);
    let Some(last) = end.checked_sub(1).filter(|&l| l >= start) else {
        return 0.0 + 0.5 * (ya + yb) * (b - a);
    };
    // (`0.0 +`: a sum started at zero, whose first term −0 gives +0.)
    let mut sum = 0.0 + 0.5 * (ya + y[start]) * (t[start] - a);
    for (tw, yw) in t[start..end].windows(2).zip(y[start..end].windows(2)) {
        sum += 0.5 * (yw[0] + yw[1]) * (tw[1] - tw[0]);
    }
    sum + 0.5 * (y[last] + yb) * (b - t[last])
}

/// Mean of `y` over `[a, b]`: the integral divided by the interval length.
pub fn mean_over(t: &[f64], y: &[f64], a: f64, b: f64) -> f64 {
    integrate(t, y, a, b) / (b - a)
}

/// Sample index range `[lo, hi)` of the samples with `a <= t < b` (or `<= b` when `inclusive`).
pub fn sample_range(t: &[f64], a: f64, b: f64, inclusive: bool) -> std::ops::Range<usize> {
    let lo = t.partition_point(|&ti| ti < a);
    let hi = if inclusive { t.partition_point(|&ti| ti <= b) } else { t.partition_point(|&ti| ti < b) };
    lo..hi.max(lo)
}

/// `ts.partition_point(below)` (`ts` increasing, `below` true on a prefix of it), walked to from
/// `*near` (the last answer, kept there for the next): the same index whichever way, and however
/// far, the edge moved since.
pub fn partition_from(ts: &[f64], near: &mut usize, below: impl Fn(f64) -> bool) -> usize {
    let mut i = (*near).min(ts.len());
    while i < ts.len() && below(ts[i]) {
        i += 1;
    }
    while i > 0 && !below(ts[i - 1]) {
        i -= 1;
    }
    *near = i;
    i
}

/// A least-squares straight line `y = intercept + slope·(t − t_mean)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    pub t_mean: f64,
    pub y_mean: f64,
}

impl LineFit {
    pub fn at(&self, t: f64) -> f64 {
        self.y_mean + self.slope * (t - self.t_mean)
    }

    /// Standard error of the slope of this [`fit_line`] of `y` over `[a, b]` (0 for an exact
    /// fit, `NaN` with fewer than 3 points). On request: it takes a pass of its own over the
    /// samples, and the fits of a window's RoCoF do not need it.
    pub fn slope_std_error(&self, t: &[f64], y: &[f64], a: f64, b: f64) -> f64 {
        let r = sample_range(t, a, b, true);
        if r.len() < 3 {
            return f64::NAN;
        }
        let (ts, ys) = (&t[r.clone()], &y[r]);
        let n = ts.len() as f64;
        let var_t = ts.iter().map(|&ti| (ti - self.t_mean) * (ti - self.t_mean)).sum::<f64>() / n;
        let sse: f64 = ts.iter().zip(ys).map(|(&ti, &yi)| (yi - self.at(ti)).powi(2)).sum();
        (sse / (n - 2.0) / (var_t * n)).sqrt()
    }
}

/// Least-squares line through the samples of `y` with `a <= t <= b`. `None` with fewer than two
/// samples or a degenerate time spread.
pub fn fit_line(t: &[f64], y: &[f64], a: f64, b: f64) -> Option<LineFit> {
    let r = sample_range(t, a, b, true);
    if r.len() < 2 {
        return None;
    }
    let ts = &t[r.clone()];
    let ys = &y[r];
    // Two-pass means and moments (statrs is kept for the distributions, not for sums), a pass's
    // two sums side by side: each added in the order `Iterator::sum` adds it, from its −0.
    let n = ts.len() as f64;
    let (mut sum_t, mut sum_y) = (-0.0, -0.0);
    for (&ti, &yi) in ts.iter().zip(ys) {
        sum_t += ti;
        sum_y += yi;
    }
    let (t_mean, y_mean) = (sum_t / n, sum_y / n);
    let (mut sum_tt, mut sum_ty) = (-0.0, -0.0);
    for (&ti, &yi) in ts.iter().zip(ys) {
        sum_tt += (ti - t_mean) * (ti - t_mean);
        sum_ty += (ti - t_mean) * (yi - y_mean);
    }
    let var_t = sum_tt / n;
    if !(var_t > 0.0) {
        return None;
    }
    Some(LineFit { slope: (sum_ty / n) / var_t, t_mean, y_mean })
}

/// Prefix sums of a least-squares line's moments through `(t, y)`, shifted to the first sample
/// (x = t − t₀, v = y − y₀, which keeps a difference of two sums well above its rounding): entry
/// `k` is [Σx, Σv, Σx², Σxv] over the first `k` samples, so `t.len() + 1` entries from zeros.
pub fn prefix_line_sums(t: &[f64], y: &[f64]) -> Vec<[f64; 4]> {
    let mut s = [0.0; 4];
    let mut sums = Vec::with_capacity(t.len() + 1);
    sums.push(s);
    let (Some(&t0), Some(&y0)) = (t.first(), y.first()) else { return sums };
    // Extended from an iterator of known length: no zeroed buffer to overwrite, no capacity check
    // per entry.
    sums.extend(t.iter().zip(y).map(|(&ti, &yi)| {
        let (x, v) = (ti - t0, yi - y0);
        s = [s[0] + x, s[1] + v, s[2] + x * x, s[3] + x * v];
        s
    }));
    sums
}

/// Least-squares line through the frequency *as read between samples*: the straight line between
/// each two samples (linear interpolation), fitted over the whole of `[a, b]` as a continuous
/// signal rather than at its samples. On a fine grid it is [`fit_line`]; on a coarse record it
/// weights each interval by its length, and a window edge between samples counts only the part
/// of its interval inside. Exact: each interval's moment ∫(t − t̄)·y dt has a quadratic
/// integrand, which Simpson's rule integrates exactly. `None` for an empty interval or fewer
/// than two samples.
pub fn fit_interpolant(t: &[f64], y: &[f64], a: f64, b: f64) -> Option<LineFit> {
    if !(b > a) || t.len() < 2 {
        return None;
    }
    let len = b - a;
    let c = 0.5 * (a + b);
    let mut moment = 0.0;
    let mut area = 0.0;
    let mut prev = (a, interpolate(t, y, a));
    let knots = sample_range(t, a, b, false).filter(|&i| t[i] > a).map(|i| (t[i], y[i]));
    for (t1, y1) in knots.chain(std::iter::once((b, interpolate(t, y, b)))) {
        let (t0, y0) = prev;
        let h = t1 - t0;
        let (tm, ym) = (0.5 * (t0 + t1), 0.5 * (y0 + y1));
        moment += h / 6.0 * ((t0 - c) * y0 + 4.0 * (tm - c) * ym + (t1 - c) * y1);
        area += 0.5 * h * (y0 + y1);
        prev = (t1, y1);
    }
    // ∫(t − t̄)² dt over [a, b].
    let slope = moment / (len * len * len / 12.0);
    Some(LineFit { slope, t_mean: c, y_mean: area / len })
}

/// Median of the sample steps, s (the sample period of a recorder, robust to gaps); 0 for fewer
/// than two samples. The value [`median_in_place`] gives on the steps, selected among their
/// [`total_order_key`]s: integers that compare as [`f64::total_cmp`] does, in one instruction.
///
/// A step grid's steps take few distinct values (each segment's `a + (b − a)·i/n`, rounded,
/// differs from its neighbour by the segment's step give or take a few ulps of the time: 14 to 18
/// values on grids of 10 s at 1 ms to 105 s at 0.5 ms with breakpoints), so the steps are first
/// counted ([`counted_step_keys`]: one pass, no vector of keys; 11 instructions a step on the
/// 10-s case, against 22 for the selection and 4.5 to collect its keys) and the median is the key
/// at its rank in their sorted table. Steps of more than [`COUNTED_STEPS`] values (a recording's
/// jitter) are selected as before, after a pass that stops at the first value too many. Either
/// way it is the same key: the `k`-th smallest of the integers.
pub fn median_step(t: &[f64]) -> f64 {
    let n = t.len().saturating_sub(1);
    if n == 0 {
        return 0.0;
    }
    let k = n / 2;
    let key = if let Some(counted) = counted_step_keys(t) {
        key_at_rank(&counted, k)
    } else {
        let mut keys: Vec<i64> = t.windows(2).map(|w| total_order_key(w[1] - w[0])).collect();
        *keys.select_nth_unstable(k).1
    };
    from_total_order_key(key)
}

/// Distinct steps [`median_step`] counts before it gives up for a selection (the step grids
/// measured had 14 to 18).
const COUNTED_STEPS: usize = 32;

/// Slots of the counting table: twice [`COUNTED_STEPS`], so that it is at most half full and
/// a key finds its slot or an empty one in a probe or two.
const STEP_SLOTS: usize = 2 * COUNTED_STEPS;

/// The steps' [`total_order_key`]s with the number of steps of each, in key order, when there
/// are at most [`COUNTED_STEPS`] distinct ones; `None` (at the first step beyond them) otherwise.
/// The steps are counted by their bits (one key per value as well, turned into
/// [`total_order_key`]s once counted) in a [`StepCounts`] table, four steps a pass: the four
/// share the loop's test and index, and the steps left over (fewer than four) are counted one
/// at a time. With the count's one increment in memory ([`StepCounts`]), 153 k instructions →
/// 114 k on the 10-s case's 10 000 steps two a pass, 109 k four a pass.
fn counted_step_keys(t: &[f64]) -> Option<Vec<(i64, usize)>> {
    let mut table = StepCounts::new();
    // Each sample read twice, as `now` and as `before`: fewer instructions than one read kept.
    let (now, before) = (t.get(1..).unwrap_or_default(), t);
    for (n, b) in now.chunks_exact(4).zip(before.chunks_exact(4)) {
        if !(table.count((n[0] - b[0]).to_bits())
            && table.count((n[1] - b[1]).to_bits())
            && table.count((n[2] - b[2]).to_bits())
            && table.count((n[3] - b[3]).to_bits()))
        {
            return None;
        }
    }
    let done = now.len() / 4 * 4;
    for (n, b) in now[done..].iter().zip(&before[done..]) {
        if !table.count((n - b).to_bits()) {
            return None;
        }
    }
    Some(table.into_keys())
}

/// The counting table of [`counted_step_keys`]: open addressing, a step's slot the Fibonacci
/// hash of its bits ([`step_slot`]), a slot taken by another step sending it on to the next one.
///
/// Nearly every step finds its own bits in its own slot, and that test alone counts it: a free
/// slot holds bits that belong in another slot (0, whose slot is 0, and 1 in slot 0), so it never
/// matches a step whose slot it is. Only a step that does not find itself there looks at the
/// counts, which tell the free slots, out of line ([`StepCounts::count_probed`]): the hit is then
/// the count's one increment in memory, where with the probe inline the compiler read the count
/// before the test (the probe's first read too) and wrote it back after.
struct StepCounts {
    bits: [u64; STEP_SLOTS],
    /// 0: the slot is free.
    counts: [usize; STEP_SLOTS],
    distinct: usize,
}

impl StepCounts {
    fn new() -> Self {
        Self { bits: FREE_SLOTS, counts: [0; STEP_SLOTS], distinct: 0 }
    }

    /// Counts a step's bits; false when it is one distinct value beyond [`COUNTED_STEPS`].
    #[inline]
    fn count(&mut self, step: u64) -> bool {
        let slot = step_slot(step);
        if self.bits[slot] == step {
            self.counts[slot] += 1;
            true
        } else {
            self.count_probed(step, slot)
        }
    }

    /// [`StepCounts::count`] of a step not in its own slot: on along the slots to its own or to
    /// a free one.
    #[cold]
    #[inline(never)]
    fn count_probed(&mut self, step: u64, mut slot: usize) -> bool {
        loop {
            if self.counts[slot] == 0 {
                if self.distinct == COUNTED_STEPS {
                    return false;
                }
                self.distinct += 1;
                self.bits[slot] = step;
                self.counts[slot] = 1;
                return true;
            }
            if self.bits[slot] == step {
                self.counts[slot] += 1;
                return true;
            }
            slot = (slot + 1) % STEP_SLOTS;
        }
    }

    /// The counted steps' [`total_order_key`]s with their counts, in key order.
    fn into_keys(self) -> Vec<(i64, usize)> {
        let mut counted: Vec<(i64, usize)> = (self.bits.into_iter().zip(self.counts))
            .filter(|&(_, c)| c > 0)
            .map(|(b, c)| (total_order_key(f64::from_bits(b)), c))
            .collect();
        counted.sort_unstable();
        counted
    }
}

/// The bits of the free slots of [`counted_step_keys`]'s table: bits whose own slot is another
/// (0 belongs in slot 0, 1 elsewhere), so that no step finds them in its slot.
const FREE_SLOTS: [u64; STEP_SLOTS] = {
    let mut bits = [0; STEP_SLOTS];
    bits[0] = 1;
    bits
};

/// The slot of a step's bits in the table of [`counted_step_keys`]: the top bits of the bits
/// times 2⁶⁴/φ, which spreads steps a few ulps apart (a grid's steps) over the whole table.
fn step_slot(bits: u64) -> usize {
    const SLOT_BITS: u32 = STEP_SLOTS.trailing_zeros();
    (bits.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (64 - SLOT_BITS)) as usize
}

/// The key of rank `k` (0 for the smallest) among the counted keys, sorted by key.
fn key_at_rank(counted: &[(i64, usize)], k: usize) -> i64 {
    let mut below = 0;
    for &(key, count) in counted {
        below += count;
        if below > k {
            return key;
        }
    }
    unreachable!("the rank {k} is below the number of steps, {below}")
}

/// The bits of `v` as an integer ordered as [`f64::total_cmp`] orders the values (the
/// transformation `total_cmp` itself applies): one value per key, and back by
/// [`from_total_order_key`].
fn total_order_key(v: f64) -> i64 {
    let bits = i64::from_ne_bytes(v.to_bits().to_ne_bytes());
    // A negative value's magnitude bits are flipped, so that a larger magnitude orders lower.
    bits ^ ((bits >> 63) & i64::MAX)
}

/// The value of a [`total_order_key`] (the transformation is its own inverse).
fn from_total_order_key(key: i64) -> f64 {
    f64::from_bits(u64::from_ne_bytes((key ^ ((key >> 63) & i64::MAX)).to_ne_bytes()))
}

/// Median of the values (the upper one of an even count), reordering them; `None` when empty.
pub fn median_in_place(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let k = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(k, f64::total_cmp);
    Some(*m)
}

/// Second differences [`noise_sigma`] counts between its checks of the count.
const ZERO_COUNT_BLOCK: usize = 64;

/// Standard deviation of the white noise on `y`, from the median absolute second difference
/// (1.4826·MAD/√6): a smooth signal hardly moves a second difference, an event's kinks are too
/// few to move a median, so the estimate is the recorder's noise alone (0 for a simulation).
pub fn noise_sigma(y: &[f64]) -> f64 {
    let second_difference = |w: &[f64]| w[2] - 2.0 * w[1] + w[0];
    let of_median = |m: f64| 1.4826 * m / 6f64.sqrt();
    let n = y.len().saturating_sub(2);
    if n == 0 {
        return 0.0;
    }
    let k = n / 2;
    // A simulation's signal is mostly exactly flat: where more than `k` second differences are
    // exactly 0, so is the median (the k-th smallest magnitude), which a count finds without
    // the selection. The count alone decides, so it runs a block of samples at a time without
    // a branch each (it vectorises), and gives up after the block where too few are left to be
    // zeros (a recorder's noise). (Three shifted slices, not `windows(3)`: the same numbers.)
    let (mut zeros, mut others) = (0, 0);
    let shifted = |from: usize| y[from..from + n].chunks(ZERO_COUNT_BLOCK);
    for ((a, b), c) in shifted(0).zip(shifted(1)).zip(shifted(2)) {
        let z = a.iter().zip(b).zip(c).filter(|((&y0, &y1), &y2)| second_difference(&[y0, y1, y2]) == 0.0).count();
        zeros += z;
        others += a.len() - z;
        if zeros > k {
            return of_median(0.0);
        }
        if others > n - k - 1 {
            break;
        }
    }
    // The magnitudes as their bit patterns: for non-negative floats (NaN excepted) the integer
    // order is the numeric order, and an integer selection is cheaper than `total_cmp`'s.
    let mut d2: Vec<u64> = y.windows(3).map(|w| second_difference(w).abs().to_bits()).collect();
    let (_, m, _) = d2.select_nth_unstable(k);
    of_median(f64::from_bits(*m))
}

/// Solves the dense linear system `a·x = b` (row-major `n×n`) by Gaussian elimination with
/// partial pivoting. `None` when the matrix is singular to working precision.
pub fn solve_dense(a: &mut [f64], b: &mut [f64], n: usize) -> Option<()> {
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))?;
        if a[pivot * n + col].abs() < 1e-300 {
            return None;
        }
        if pivot != col {
            for k in 0..n {
                a.swap(col * n + k, pivot * n + k);
            }
            b.swap(col, pivot);
        }
        for row in col + 1..n {
            let f = a[row * n + col] / a[col * n + col];
            for k in col..n {
                a[row * n + k] -= f * a[col * n + k];
            }
            b[row] -= f * b[col];
        }
    }
    for row in (0..n).rev() {
        let mut s = b[row];
        for k in row + 1..n {
            s -= a[row * n + k] * b[k];
        }
        b[row] = s / a[row * n + row];
    }
    b.iter().all(|v| v.is_finite()).then_some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walk finds `partition_point`'s index from any start, edges moving either way.
    #[test]
    fn partition_from_is_partition_point_from_anywhere() {
        let ts: Vec<f64> = (0..50).map(|i| f64::from(i) * 0.1).collect();
        let mut near = 0;
        for edge in [-1.0, 0.0, 0.25, 0.3, 2.0, 1.95, 4.9, 9.0, 0.05, 4.85] {
            let want = ts.partition_point(|&x| x < edge);
            assert_eq!(partition_from(&ts, &mut near, |x| x < edge), want, "edge {edge}");
            assert_eq!(near, want);
            for start in [0, 7, 50, 99] {
                let mut from = start;
                assert_eq!(partition_from(&ts, &mut from, |x| x <= edge), ts.partition_point(|&x| x <= edge));
            }
        }
    }

    /// The count of exact zeros gives the selection's median, to the bit: with one zero too few
    /// for the median, just enough, and on noise with no zero at all.
    #[test]
    fn noise_sigma_is_the_median_whether_counted_or_selected() {
        let selected = |y: &[f64]| {
            let mut d2: Vec<f64> = y.windows(3).map(|w| (w[2] - 2.0 * w[1] + w[0]).abs()).collect();
            1.4826 * median_in_place(&mut d2).unwrap() / 6f64.sqrt()
        };
        let noise = |i: usize| ((i * 7919) % 13) as f64 * 1e-3;
        for n in [3, 4, 11, 12, 101, 130, 131, 1000] {
            let d = n - 2;
            for flat in [d / 2, d / 2 + 1, 0, d] {
                // `flat` samples' worth of exact zeros, then noise; the same after the noise.
                let y: Vec<f64> = (0..n).map(|i| if i < flat + 2 { 50.0 } else { 50.0 + noise(i) }).collect();
                assert_eq!(noise_sigma(&y).to_bits(), selected(&y).to_bits(), "{n} samples, {flat} flat");
                let y: Vec<f64> = (0..n).map(|i| if i + flat + 2 >= n { 50.0 } else { 50.0 + noise(i) }).collect();
                assert_eq!(noise_sigma(&y).to_bits(), selected(&y).to_bits(), "{n} samples, {flat} flat last");
            }
            // Flat stretches between noisy ones, around half of the differences zero.
            for period in [2, 3, 5, 64, 65] {
                let y: Vec<f64> = (0..n).map(|i| if (i / period) % 2 == 0 { 50.0 } else { 50.0 + noise(i) }).collect();
                assert_eq!(noise_sigma(&y).to_bits(), selected(&y).to_bits(), "{n} samples, period {period}");
            }
        }
    }

    /// The median step is the one `median_in_place` selects among the steps, to the bit: on a
    /// step grid's rounded steps, on steps of both signs, zeros of both signs, infinities and NaNs.
    #[test]
    fn the_median_step_is_the_median_of_the_steps_to_the_bit() {
        let reference = |t: &[f64]| {
            let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
            median_in_place(&mut dt).unwrap_or(0.0)
        };
        let grid: Vec<f64> = (0..=10_000).map(|i| 10.0 * f64::from(i) / 10_000.0).collect();
        let mut next = crate::test_random::xorshift(0x2545_f491_4f6c_dd1d_u64);
        let specials = [0.0, -0.0, 1.0, -1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN, 5e-324];
        for n in [0, 1, 2, 3, 4, 7, 64, 1001] {
            let t: Vec<f64> = (0..n)
                .map(|_| {
                    let r = next();
                    if r % 5 == 0 {
                        specials[(r >> 8) as usize % specials.len()]
                    } else {
                        f64::from_bits(r >> 2) * if r & 2 == 0 { 1.0 } else { -1.0 }
                    }
                })
                .collect();
            assert_eq!(median_step(&t).to_bits(), reference(&t).to_bits(), "{n} samples");
        }
        assert_eq!(median_step(&grid).to_bits(), reference(&grid).to_bits());
        assert_eq!(median_step(&[1.0]), 0.0);
    }

    /// [`counted_step_keys`] as it was, a step at a time with the probe inline: the reference
    /// of the table counted several steps a pass.
    fn counted_step_keys_one_at_a_time(t: &[f64]) -> Option<Vec<(i64, usize)>> {
        let mut bits = FREE_SLOTS;
        let mut counts = [0_usize; STEP_SLOTS];
        let mut distinct = 0;
        for (now, before) in t.iter().skip(1).zip(t) {
            let step = (now - before).to_bits();
            let mut slot = step_slot(step);
            if bits[slot] == step {
                counts[slot] += 1;
                continue;
            }
            loop {
                if counts[slot] == 0 {
                    if distinct == COUNTED_STEPS {
                        return None;
                    }
                    distinct += 1;
                    bits[slot] = step;
                    counts[slot] = 1;
                    break;
                }
                if bits[slot] == step {
                    counts[slot] += 1;
                    break;
                }
                slot = (slot + 1) % STEP_SLOTS;
            }
        }
        let mut counted: Vec<(i64, usize)> = (bits.into_iter().zip(counts))
            .filter(|&(_, c)| c > 0)
            .map(|(b, c)| (total_order_key(f64::from_bits(b)), c))
            .collect();
        counted.sort_unstable();
        Some(counted)
    }

    /// Counted four steps a pass, the table is the one counted a step at a time (the same keys,
    /// counts and giving up), and so is the median: at every length to 80 (every count of steps
    /// left over), of few distinct steps (counted) and of many (given up), with NaNs of both
    /// signs, infinities, zeros of both signs and subnormals among the steps.
    #[test]
    fn the_steps_counted_four_a_pass_are_the_steps_counted_one_at_a_time() {
        let mut next = crate::test_random::xorshift(0x853c_49e6_748f_ea9b_u64);
        let specials = [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN, 5e-324, -5e-324, 1e-310];
        for len in 0..80 {
            for kinds in [1, 3, 17, 32, 33, 1000] {
                for _ in 0..10 {
                    let mut t = vec![0.0];
                    while t.len() < len {
                        let r = next();
                        let step = if r % 7 == 0 {
                            specials[(r >> 8) as usize % specials.len()]
                        } else {
                            1e-3 + f64::from((r >> 16) as u32 % kinds) * 1e-18
                        };
                        let last = t[t.len() - 1];
                        // A time of the specials themselves now and then: NaN and infinite steps
                        // from the samples too.
                        t.push(if r % 11 == 0 { specials[(r >> 20) as usize % specials.len()] } else { last + step });
                    }
                    t.truncate(len);
                    assert_eq!(counted_step_keys(&t), counted_step_keys_one_at_a_time(&t), "{t:?}");
                    if let (Some(old), true) = (counted_step_keys_one_at_a_time(&t), len >= 2) {
                        let key = key_at_rank(&old, (len - 1) / 2);
                        assert_eq!(median_step(&t).to_bits(), from_total_order_key(key).to_bits(), "{t:?}");
                    }
                }
            }
        }
    }

    /// The counted median (few distinct steps) is the selected one to the bit, and so is the
    /// selection it falls back to beyond `COUNTED_STEPS` distinct steps: on step grids with
    /// uneven segments, on repeated, negative, random and hash-colliding steps, at every count
    /// of distinct steps around the limit and with the one too many first, inside or last.
    #[test]
    fn the_counted_median_step_is_the_selected_one_to_the_bit() {
        let reference = |t: &[f64]| {
            let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
            median_in_place(&mut dt).unwrap_or(0.0)
        };
        let distinct = |t: &[f64]| {
            let mut keys: Vec<i64> = t.windows(2).map(|w| total_order_key(w[1] - w[0])).collect();
            keys.sort_unstable();
            keys.dedup();
            keys.len()
        };
        assert!(FREE_SLOTS.iter().enumerate().all(|(slot, &b)| step_slot(b) != slot), "a free slot's bits are its own");
        // Each input says whether it is counted or selected, so both paths are compared.
        let check = |t: &[f64], what: &str| {
            assert_eq!(median_step(t).to_bits(), reference(t).to_bits(), "{what}: {} samples", t.len());
            assert_eq!(counted_step_keys(t).is_some(), distinct(t) <= COUNTED_STEPS, "{what}");
        };
        // A time column of the steps `steps` exactly: multiples of 2⁻¹⁰ summed well within the
        // 53 bits of the significand.
        let summed = |steps: &[i32]| -> Vec<f64> {
            let mut t = vec![0.0];
            for &s in steps {
                t.push(t[t.len() - 1] + f64::from(s) / 1024.0);
            }
            t
        };
        let mut next = crate::test_random::xorshift(0x9e37_79b9_7f4a_7c15_u64);
        // Step grids as `StepGrid::new` lays them: segments of unequal lengths and steps.
        for (start, cuts, step) in [
            (0.0, &[1.0, 2.0, 3.0, 10.0][..], 1e-3),
            (-5.0, &[0.137, 3.3, 100.0][..], 1e-3),
            (0.0, &[1.0, 2.0, 3.0, 10.3, 60.0][..], 5e-4),
            (2.5, &[2.75, 7.0, 7.001, 12.0][..], 2e-3),
        ] {
            let mut t = vec![start];
            let mut a: f64 = start;
            for &b in cuts {
                let n = ((b - a) / step - 1e-9).ceil().max(1.0) as usize;
                t.extend((1..n).map(|i| a + (b - a) * i as f64 / n as f64));
                t.push(b);
                a = b;
            }
            assert!(counted_step_keys(&t).is_some(), "a step grid's steps are counted");
            check(&t, "step grid");
            let reversed: Vec<f64> = t.iter().rev().copied().collect();
            check(&reversed, "step grid backwards");
        }
        // Repeated steps: constant, all equal times (steps of zero), zeros of both signs.
        check(&(0..1000).map(f64::from).collect::<Vec<_>>(), "equal steps");
        check(&[3.0; 50], "zero steps");
        check(&[0.0, -0.0, 0.0, -0.0, -0.0, 0.0, 0.0], "zeros of both signs");
        // Few distinct steps of either sign in random order and multiplicity, around the limit.
        for kinds in [1, 2, 3, 16, 31, 32, 33, 34, 40] {
            let values: Vec<i32> = (0..kinds).map(|i| (i + 1) * if i % 3 == 0 { -7 } else { 5 }).collect();
            for n in [kinds as usize, 63, 64, 65, 1000] {
                let mut steps: Vec<i32> = values.clone();
                steps.extend((kinds as usize..n).map(|_| values[next() as usize % values.len()]));
                check(&summed(&steps), "few distinct");
                steps.reverse();
                check(&summed(&steps), "few distinct, reversed");
            }
        }
        // One step too many, first, inside or last.
        for position in [0, 10, 32, 500, 999] {
            let mut steps: Vec<i32> = (0..1000).map(|i| i % 32 + 1).collect();
            steps[position] = 100;
            check(&summed(&steps), "a 33rd step");
        }
        // Keys that share a slot (and those after it): the probing keeps them apart, and wraps
        // at the table's end.
        for slot in [7, STEP_SLOTS - 1] {
            let colliding: Vec<f64> = (1_u64..)
                .map(|i| f64::from_bits(1e-3_f64.to_bits() + i))
                .filter(|v| step_slot(v.to_bits()) == slot)
                .take(COUNTED_STEPS)
                .collect();
            // The steps v − 0 and 0 − v are exact: a column 0, v₁, 0, v₂, … steps by ±vᵢ.
            for n in [1, 8, 15, 16, 17, 200] {
                let mut t = vec![0.0];
                for _ in 0..n {
                    t.push(colliding[next() as usize % 16]);
                    t.push(0.0);
                }
                check(&t, "colliding keys");
            }
            let mut t = vec![0.0];
            t.extend(&colliding);
            check(&t, "colliding keys, increasing");
        }
        // Random finite times (many distinct steps: the selection).
        for n in [2, 3, 100, 4097] {
            let t: Vec<f64> = (0..n).map(|_| (f64::from_bits(next() >> 2) - 1.0) * 1e3).collect();
            check(&t, "random");
        }
    }

    /// The walking interpolator gives `interpolate`'s number, to the bit, for queries in order
    /// (on samples, between them, before and after the record), after a query that goes back,
    /// and on an empty or one-sample record.
    #[test]
    fn the_interpolator_is_interpolate_to_the_bit() {
        let t: Vec<f64> = (0..200).map(|i| f64::from(i) * 0.013 + (f64::from(i) * 0.7).sin() * 0.004).collect();
        let y: Vec<f64> = t.iter().map(|x| (3.0 * x).cos() * 50.0).collect();
        let mut queries: Vec<f64> = (0..700).map(|k| -0.2 + f64::from(k) * 0.0041).collect();
        queries.extend(t.iter().copied());
        queries.extend([1.0, 0.5, 0.5, 2.0, -1.0, 9.0, t[57]]);
        let mut ordered = queries[..700].to_vec();
        ordered.extend(t.iter().copied());
        for qs in [&ordered, &queries] {
            let mut ip = Interpolator::new(&t, &y);
            for &q in qs {
                assert_eq!(ip.at(q).to_bits(), interpolate(&t, &y, q).to_bits(), "at {q}");
            }
        }
        assert!(Interpolator::new(&[], &[]).at(1.0).is_nan());
        assert_eq!(Interpolator::new(&[1.0], &[7.0]).at(3.0), 7.0);
    }

    #[test]
    fn trapezoid_is_exact_for_piecewise_linear_and_interpolates_ends() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [0.0, 2.0, 2.0, 0.0];
        assert!((integrate(&t, &y, 0.0, 3.0) - 4.0).abs() < 1e-12);
        // [0.5, 2.5]: 0.5·(1+2)/2 + 2 + 0.5·(2+1)/2 = 3.5
        assert!((integrate(&t, &y, 0.5, 2.5) - 3.5).abs() < 1e-12);
        assert!((mean_over(&t, &y, 1.0, 2.0) - 2.0).abs() < 1e-12);
    }

    /// The trapezoid over the slices' windows gives the bits of the sample-by-sample loop it
    /// replaced: on uneven grids, ends on samples, between them and outside the record, empty and
    /// one-sample spans, and signals whose terms are all −0.
    #[test]
    fn the_trapezoid_is_the_sample_loop_s_to_the_bit() {
        fn reference(t: &[f64], y: &[f64], a: f64, b: f64) -> f64 {
            if b <= a || t.len() < 2 {
                return 0.0;
            }
            let (ya, yb) = (interpolate(t, y, a), interpolate(t, y, b));
            let (mut sum, mut prev_t, mut prev_y) = (0.0, a, ya);
            for i in t.partition_point(|&ti| ti <= a)..t.len() {
                if t[i] >= b {
                    break;
                }
                sum += 0.5 * (prev_y + y[i]) * (t[i] - prev_t);
                (prev_t, prev_y) = (t[i], y[i]);
            }
            sum + 0.5 * (prev_y + yb) * (b - prev_t)
        }
        let mut next = crate::test_random::uniform(5_u64);
        for n in [0_usize, 1, 2, 3, 10, 57] {
            let mut t = Vec::with_capacity(n);
            let mut x = -1.0;
            for _ in 0..n {
                x += 0.01 + next();
                t.push(x);
            }
            let y: Vec<f64> = t.iter().map(|_| 100.0 * (next() - 0.5)).collect();
            let zeros = vec![-0.0; n];
            let mut ends: Vec<f64> = t.clone();
            ends.extend((0..40).map(|_| 3.0 + 0.25 * n as f64 * (next() - 0.3)));
            for &a in &ends {
                for &b in &ends {
                    for y in [&y, &zeros] {
                        let (got, want) = (integrate(&t, y, a, b), reference(&t, y, a, b));
                        assert_eq!(got.to_bits(), want.to_bits(), "{n} samples over [{a}, {b}]: {got} vs {want}");
                    }
                }
            }
        }
    }

    #[test]
    fn line_fit_recovers_slope_and_reports_its_error() {
        let t: Vec<f64> = (0..101).map(|i| f64::from(i) * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|&ti| 50.0 - 2.0 * ti).collect();
        let fit = fit_line(&t, &y, 0.0, 1.0).unwrap();
        assert!((fit.slope + 2.0).abs() < 1e-12);
        assert!(fit.slope_std_error(&t, &y, 0.0, 1.0) < 1e-9);
        assert!((fit.at(1.0) - 48.0).abs() < 1e-12);
        assert!(fit_line(&t, &y, 2.0, 3.0).is_none());
    }

    /// The interpolant's fit is the limit of the sample fit on a finer and finer grid, and on a
    /// coarse steepening ramp differs from the fit at the samples (which weights the end
    /// samples as much as the middle ones).
    #[test]
    fn the_interpolant_fit_is_the_dense_fit_of_the_straight_lines_between_samples() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.0, -0.1, -0.4, -0.9, -1.4];
        let (a, b) = (0.0, 4.0);
        let dense: Vec<f64> = (0..=40_000).map(|i| f64::from(i) * 1e-4).collect();
        let yd: Vec<f64> = dense.iter().map(|&x| interpolate(&t, &y, x)).collect();
        for (a, b) in [(a, b), (0.3, 3.6), (1.0, 2.0), (1.2, 1.7)] {
            let want = fit_line(&dense, &yd, a, b).unwrap();
            let got = fit_interpolant(&t, &y, a, b).unwrap();
            assert!((got.slope - want.slope).abs() < 1e-5, "[{a}, {b}]: {} vs {}", got.slope, want.slope);
            assert!((got.at(a) - want.at(a)).abs() < 1e-5 && (got.at(b) - want.at(b)).abs() < 1e-5);
        }
        // At the five samples the slope is −0.36; the lines between them give −0.36875.
        assert!((fit_line(&t, &y, a, b).unwrap().slope + 0.36).abs() < 1e-12);
        assert!((fit_interpolant(&t, &y, a, b).unwrap().slope + 0.36875).abs() < 1e-12);
        assert!(fit_interpolant(&t, &y, 2.0, 2.0).is_none());
    }

    #[test]
    fn dense_solver_solves_and_detects_singularity() {
        let mut a = [2.0, 1.0, 1.0, 3.0];
        let mut b = [3.0, 5.0];
        solve_dense(&mut a, &mut b, 2).unwrap();
        assert!((b[0] - 0.8).abs() < 1e-12 && (b[1] - 1.4).abs() < 1e-12);
        let mut s = [1.0, 2.0, 2.0, 4.0];
        let mut c = [1.0, 2.0];
        assert!(solve_dense(&mut s, &mut c, 2).is_none());
    }
}
