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
    /// The last (t, ν_g) asked for: the post-step hook and the next step's first stage ask for
    /// the time the step's last evaluation asked for.
    last: Cell<(f64, f64)>,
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
        let mut i = self.cursor.get();
        let d = interpolate_from(&self.times_s, &self.deviation_hz, t, &mut i);
        self.cursor.set(i);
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
}
