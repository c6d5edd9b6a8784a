//! Infinite bus with an imposed frequency (model-spec §8.5): ν_g(t) = 1 + Δf(t)/f₀, Δf piecewise
//! linear through the profile's points and held after the last one. Evaluated analytically,
//! never integrated. What does not live here: reading the profile (config) and the grid's
//! impedance (the units that have an angle take it).
//!
//! The integrator asks for times that move forward by a step at most (the RK stages of one step,
//! then the next step), so the segment is found by a cursor that starts where the last lookup
//! ended and walks on to the segment holding `t` (`numeric::interpolate_from`, a binary search
//! when `t` goes back): O(1) per evaluation however many points the profile has, and the same
//! segment (hence the same bits) as a binary search.

use inertia_metrics::numeric::interpolate_from;
use std::cell::Cell;

#[derive(Debug, Clone)]
pub struct FrequencyProfile {
    times_s: Vec<f64>,
    deviation_hz: Vec<f64>,
    nominal_hz: f64,
    /// The last point (t, Δf), from which the deviation is held; NaN without points.
    held: (f64, f64),
    /// The grid speed from the last point on, `1 + Δf/f₀` of the held deviation: computed once,
    /// the same bits as every evaluation there computed (most of a run is the hold).
    held_nu: f64,
    /// Index of the segment of the last lookup (`times_s[i] <= t < times_s[i + 1]`).
    cursor: Cell<usize>,
    /// The segment at the cursor, its operands ready (see [`Segment`]).
    segment: Cell<Segment>,
    /// The last (t, ν_g) asked for: the post-step hook and the next step's first stage ask for
    /// the time the step's last evaluation asked for.
    last: Cell<(f64, f64)>,
}

/// A segment between two points, `(t0, Δf0)` and `(t1, Δf1)`, with the differences
/// `interpolate`'s line between samples takes of them: a lookup strictly inside it is
/// `Δf0 + (t − t0)/dt · dΔf`, those very operations on those very operands, without the cursor's
/// walk and the slice reads and bounds checks of `interpolate_from` (40 instructions a lookup on
/// the 10-s fixed-speed case, nearly all of them spent finding again the segment of the last).
#[derive(Debug, Clone, Copy)]
struct Segment {
    t0: f64,
    t1: f64,
    dt: f64,
    d0: f64,
    dd: f64,
}

impl Segment {
    /// Holds no time: NaN bounds no `t` lies strictly between.
    const NONE: Self = Self { t0: f64::NAN, t1: f64::NAN, dt: f64::NAN, d0: f64::NAN, dd: f64::NAN };

    /// The segment from point `i` to point `i + 1`; [`Segment::NONE`] when there is no such
    /// segment.
    fn at(times_s: &[f64], deviation_hz: &[f64], i: usize) -> Self {
        match (times_s.get(i..i + 2), deviation_hz.get(i..i + 2)) {
            (Some(&[t0, t1]), Some(&[d0, d1])) => Self { t0, t1, dt: t1 - t0, d0, dd: d1 - d0 },
            _ => Self::NONE,
        }
    }

    /// The deviation at `t` when `t` lies strictly between the segment's points (where the
    /// segment is the one `interpolate` takes: its last point at or before `t` is `t0`, and
    /// `t` is inside the record), `None` otherwise. Strictly: at a point itself `interpolate`
    /// may answer otherwise (the first point's value, clamped, not `Δf0 + 0·dΔf`, which is +0
    /// for a Δf0 of −0).
    #[inline]
    fn inside(&self, t: f64) -> Option<f64> {
        (self.t0 < t && t < self.t1).then(|| self.d0 + (t - self.t0) / self.dt * self.dd)
    }
}

/// Two profiles are equal when their points and nominal frequency are; the cursor and the last
/// value are caches.
impl PartialEq for FrequencyProfile {
    fn eq(&self, other: &Self) -> bool {
        self.times_s == other.times_s && self.deviation_hz == other.deviation_hz && self.nominal_hz == other.nominal_hz
    }
}

impl FrequencyProfile {
    /// `points` have strictly increasing times (checked at load time) and may start at any time
    /// and deviation; before the first point the deviation is that of the first point.
    pub fn new(points: &[[f64; 2]], nominal_hz: f64) -> Self {
        let held = points.last().map_or((f64::NAN, f64::NAN), |p| (p[0], p[1]));
        Self {
            times_s: points.iter().map(|p| p[0]).collect(),
            deviation_hz: points.iter().map(|p| p[1]).collect(),
            nominal_hz,
            held,
            held_nu: 1.0 + held.1 / nominal_hz,
            cursor: Cell::new(0),
            segment: Cell::new(Segment::NONE),
            last: Cell::new((f64::NAN, f64::NAN)),
        }
    }

    /// Grid frequency deviation at `t`, Hz: linear between the points, held before the first
    /// and after the last (as `inertia_metrics::numeric::interpolate`, bit for bit).
    pub fn deviation_hz(&self, t: f64) -> f64 {
        // Held from the last point on (most of a run, once the event is over): the interpolation's
        // value there, without its search. (Never with no points: nothing is at or after NaN.)
        let (t_end, d_end) = self.held;
        if t >= t_end {
            return d_end;
        }
        // Inside the last lookup's segment (all but the first lookup of each segment): the
        // line from its operands, kept.
        if let Some(d) = self.segment.get().inside(t) {
            return d;
        }
        let mut i = self.cursor.get();
        let d = interpolate_from(&self.times_s, &self.deviation_hz, t, &mut i);
        self.cursor.set(i);
        self.segment.set(Segment::at(&self.times_s, &self.deviation_hz, i));
        d
    }

    /// Grid speed ν_g at `t`, per unit of nominal frequency.
    #[inline]
    pub fn nu_g(&self, t: f64) -> f64 {
        // Held from the last point on: the value without the lookups (never without points).
        if t >= self.held.0 {
            return self.held_nu;
        }
        let (t_last, nu_last) = self.last.get();
        if t.to_bits() == t_last.to_bits() {
            return nu_last;
        }
        let nu = 1.0 + self.deviation_hz(t) / self.nominal_hz;
        self.last.set((t, nu));
        nu
    }

    pub fn nominal_hz(&self) -> f64 {
        self.nominal_hz
    }

    /// Largest |Δf| of the profile, Hz.
    pub fn max_abs_deviation_hz(&self) -> f64 {
        self.deviation_hz.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

#[cfg(test)]
mod tests {
    use super::FrequencyProfile;
    use inertia_metrics::numeric::interpolate;
    use inertia_metrics::numeric::interpolate_from;

    /// The cursor finds the same segment as a search, whichever way and however far `t` moves,
    /// so the deviation is the interpolation's to the bit.
    #[test]
    fn the_cursor_gives_the_interpolation_bit_for_bit_in_any_order() {
        let points: Vec<[f64; 2]> =
            (0..200).map(|i| [f64::from(i) * 0.37 - 5.0, (f64::from(i) * 0.9).sin() * 0.4]).collect();
        let (ts, ys): (Vec<f64>, Vec<f64>) = points.iter().map(|p| (p[0], p[1])).unzip();
        let g = FrequencyProfile::new(&points, 60.0);
        let mut probes: Vec<f64> = (0..4000).map(|k| f64::from(k) * 0.0197 - 7.0).collect();
        probes.extend(ts.iter().copied());
        probes.extend([80.0, -9.0, 30.0, 30.0, 1e-3, 73.0 - 5.0, ts[57], ts[3]]);
        for &t in &probes {
            assert_eq!(g.deviation_hz(t).to_bits(), interpolate(&ts, &ys, t).to_bits(), "t = {t}");
            // The grid speed too, in the hold (computed once) as before it.
            assert_eq!(g.nu_g(t).to_bits(), (1.0 + interpolate(&ts, &ys, t) / 60.0).to_bits(), "t = {t}");
        }
        assert_eq!(g.nu_g(ts[10]), 1.0 + ys[10] / 60.0);
        assert_eq!(FrequencyProfile::new(&[], 50.0).deviation_hz(1.0).is_nan(), interpolate(&[], &[], 1.0).is_nan());
    }

    /// The kept segment gives the deviation the cursor's lookup alone gave (the code it
    /// replaced), bit for bit: on random profiles with repeated values and signed zeros, probed
    /// at random, at the points themselves, just beside them and backwards, in time order as
    /// the integrator asks and shuffled.
    #[test]
    fn the_kept_segment_gives_the_cursor_lookup_bit_for_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let values = [0.0, -0.0, 0.5, -2.0, 1e-310, -1e-310, 3.25];
        for n in 0..12 {
            let mut t0 = -1.0;
            let points: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    t0 += 1e-3 + (next() % 1000) as f64 * 1e-3;
                    [t0, values[(next() % values.len() as u64) as usize]]
                })
                .collect();
            let (ts, ys): (Vec<f64>, Vec<f64>) = points.iter().map(|p| (p[0], p[1])).unzip();
            let mut probes: Vec<f64> = (0..3000).map(|k| f64::from(k) * 4.1e-3 - 2.0).collect();
            for &p in &ts {
                probes.extend([p, p - 1e-9, p + 1e-9]);
            }
            probes.sort_by(f64::total_cmp);
            let mut shuffled = probes.clone();
            for i in (1..shuffled.len()).rev() {
                shuffled.swap(i, (next() % (i as u64 + 1)) as usize);
            }
            for order in [&probes, &shuffled] {
                let g = FrequencyProfile::new(&points, 50.0);
                let mut cursor = 0;
                for &t in order {
                    // The replaced lookup: the hold, then the cursor's interpolation.
                    let before =
                        if n > 0 && t >= ts[n - 1] { ys[n - 1] } else { interpolate_from(&ts, &ys, t, &mut cursor) };
                    assert_eq!(g.deviation_hz(t).to_bits(), before.to_bits(), "t = {t}, {points:?}");
                }
            }
        }
    }
}
