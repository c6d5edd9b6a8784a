//! The `Trace`: one time-series record of a unit's response, simulated or measured.
//!
//! Columns follow the trace-file contract: `time_s, frequency_hz, power_mw, speed_rpm`, then any
//! further named channels. Construction checks the record (equal lengths, strictly increasing
//! time, finite values), so every metric may assume a well-formed trace.

use crate::channels as ch;
use std::fmt;

/// A named extra channel; the name carries its unit (`mech_power_mw`, `rotor_angle_deg`, …).
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub name: String,
    pub values: Vec<f64>,
}

/// A checked time-series record.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    time_s: Vec<f64>,
    frequency_hz: Vec<f64>,
    power_mw: Vec<f64>,
    speed_rpm: Option<Vec<f64>>,
    channels: Vec<Channel>,
    /// The median sample step, s: computed once, asked for by every window's metrics.
    step_s: f64,
}

/// Why a set of columns is not a usable trace. `row` is the 0-based sample index.
#[derive(Debug, Clone, PartialEq)]
pub enum TraceError {
    TooShort { samples: usize },
    LengthMismatch { channel: String, expected: usize, found: usize },
    TimeNotIncreasing { row: usize, previous_s: f64, time_s: f64 },
    NotFinite { channel: String, row: usize },
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooShort { samples } => write!(f, "a trace needs at least 2 samples, got {samples}"),
            Self::LengthMismatch { channel, expected, found } => {
                write!(f, "channel `{channel}` has {found} samples, time has {expected}")
            }
            Self::TimeNotIncreasing { row, previous_s, time_s } => {
                write!(f, "time does not increase at sample {row}: {time_s} s after {previous_s} s")
            }
            Self::NotFinite { channel, row } => {
                write!(f, "channel `{channel}` is not a finite number at sample {row}")
            }
        }
    }
}

impl std::error::Error for TraceError {}

/// Whether every value is finite. A sum with a NaN or an infinity among its terms is never
/// finite (inf + x is inf or NaN, NaN + x is NaN), and a sum of finite values is finite unless it
/// overflows: so a finite sum proves every value finite, and only a sum that is not (a value that
/// is not finite, or an overflow) has the values looked at one by one. The sum runs in eight
/// independent lanes (no branch, no chain from one value to the next: the loop vectorises, lane i
/// taking the values at i mod 8), one addition a value: the former sum of v·0, exact without
/// the second look, cost a multiplication a value more (≈ 0.5 instruction a value).
fn all_finite(values: &[f64]) -> bool {
    let mut lanes = [0.0_f64; 8];
    let chunks = values.chunks_exact(8);
    let tail = chunks.remainder().iter().sum::<f64>();
    for c in chunks {
        for (lane, v) in lanes.iter_mut().zip(c) {
            *lane += v;
        }
    }
    (lanes.iter().sum::<f64>() + tail).is_finite() || values.iter().all(|v| v.is_finite())
}

fn check_channel(name: &str, values: &[f64], n: usize) -> Result<(), TraceError> {
    if values.len() != n {
        return Err(TraceError::LengthMismatch { channel: name.to_owned(), expected: n, found: values.len() });
    }
    if !all_finite(values) {
        let row = values.iter().position(|v| !v.is_finite()).unwrap_or_default();
        return Err(TraceError::NotFinite { channel: name.to_owned(), row });
    }
    Ok(())
}

impl Trace {
    /// Builds a trace from its three mandatory columns.
    pub fn new(time_s: Vec<f64>, frequency_hz: Vec<f64>, power_mw: Vec<f64>) -> Result<Self, TraceError> {
        let n = time_s.len();
        if n < 2 {
            return Err(TraceError::TooShort { samples: n });
        }
        // Times that increase strictly (`t > before` at every sample, which is false next to a
        // NaN) between finite ends are all finite: the one pass proves both (counted over the
        // whole column, no branch: the loop vectorises), and the time column's own finiteness
        // pass (≈ 1.2 instructions a sample) runs only when it fails, to name the error as
        // before: a time that is not finite first, then the first that does not increase.
        let (later, earlier) = (&time_s[1..], &time_s[..n - 1]);
        let increasing = later.iter().zip(earlier).filter(|(t, before)| !(t > before)).count() == 0;
        if !(increasing && time_s[0].is_finite() && time_s[n - 1].is_finite()) {
            check_channel(ch::TIME_S, &time_s, n)?;
            let row = 1 + later.iter().zip(earlier).position(|(t, before)| t <= before).unwrap_or_default();
            return Err(TraceError::TimeNotIncreasing { row, previous_s: time_s[row - 1], time_s: time_s[row] });
        }
        check_channel(ch::FREQUENCY_HZ, &frequency_hz, n)?;
        check_channel(ch::POWER_MW, &power_mw, n)?;
        let step_s = crate::numeric::median_step(&time_s);
        Ok(Self { time_s, frequency_hz, power_mw, speed_rpm: None, channels: Vec::new(), step_s })
    }

    /// Adds the rotor-speed column.
    pub fn with_speed(mut self, speed_rpm: Vec<f64>) -> Result<Self, TraceError> {
        check_channel(ch::SPEED_RPM, &speed_rpm, self.len())?;
        self.speed_rpm = Some(speed_rpm);
        Ok(self)
    }

    /// Adds a named channel (replacing one of the same name).
    pub fn with_channel(mut self, name: &str, values: Vec<f64>) -> Result<Self, TraceError> {
        check_channel(name, &values, self.len())?;
        self.channels.retain(|c| c.name != name);
        self.channels.push(Channel { name: name.to_owned(), values });
        Ok(self)
    }

    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// The median step between samples, s ([`crate::numeric::median_step`] of the time column).
    pub fn median_step_s(&self) -> f64 {
        self.step_s
    }

    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    pub fn frequency_hz(&self) -> &[f64] {
        &self.frequency_hz
    }

    pub fn power_mw(&self) -> &[f64] {
        &self.power_mw
    }

    pub fn speed_rpm(&self) -> Option<&[f64]> {
        self.speed_rpm.as_deref()
    }

    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels.iter().find(|c| c.name == name).map(|c| c.values.as_slice())
    }

    /// First and last sample time.
    pub fn span_s(&self) -> (f64, f64) {
        (self.time_s[0], self.time_s[self.len() - 1])
    }

    /// Column names in file order: the four standard ones (speed only when present), then the
    /// extra channels.
    pub fn column_names(&self) -> Vec<&str> {
        let mut names = vec![ch::TIME_S, ch::FREQUENCY_HZ, ch::POWER_MW];
        if self.speed_rpm.is_some() {
            names.push(ch::SPEED_RPM);
        }
        names.extend(self.channels.iter().map(|c| c.name.as_str()));
        names
    }

    /// The columns in the order of [`Trace::column_names`].
    pub fn columns(&self) -> Vec<&[f64]> {
        let mut cols: Vec<&[f64]> = vec![&self.time_s, &self.frequency_hz, &self.power_mw];
        if let Some(s) = &self.speed_rpm {
            cols.push(s);
        }
        cols.extend(self.channels.iter().map(|c| c.values.as_slice()));
        cols
    }

    /// The columns, named, in the order of [`Trace::column_names`], moved out of the trace (no
    /// copy): for a host that hands them on, e.g. as numpy arrays.
    pub fn into_columns(self) -> Vec<(String, Vec<f64>)> {
        let mut cols = vec![
            (ch::TIME_S.to_owned(), self.time_s),
            (ch::FREQUENCY_HZ.to_owned(), self.frequency_hz),
            (ch::POWER_MW.to_owned(), self.power_mw),
        ];
        if let Some(s) = self.speed_rpm {
            cols.push((ch::SPEED_RPM.to_owned(), s));
        }
        cols.extend(self.channels.into_iter().map(|c| (c.name, c.values)));
        cols
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step measured at construction is the median of the time column's differences: a
    /// change-only export's long holds and short bursts give the burst's step, not the mean.
    #[test]
    fn the_median_step_is_measured_once_from_the_time_column() {
        let t = vec![0.0, 0.001, 0.002, 0.003, 20.0, 20.001, 20.002, 100.0];
        let n = t.len();
        let tr = Trace::new(t.clone(), vec![50.0; n], vec![0.0; n]).unwrap();
        assert_eq!(tr.median_step_s(), crate::numeric::median_step(&t));
        assert!((tr.median_step_s() - 0.001).abs() < 1e-12, "{}", tr.median_step_s());
        let tr = tr.with_speed(vec![375.0; n]).unwrap().with_channel("x", vec![1.0; n]).unwrap();
        assert!((tr.median_step_s() - 0.001).abs() < 1e-12, "kept by the builders");
    }

    #[test]
    fn rejects_backwards_time_naming_the_sample() {
        let err = Trace::new(vec![0.0, 1.0, 0.5], vec![50.0; 3], vec![0.0; 3]).unwrap_err();
        assert_eq!(err, TraceError::TimeNotIncreasing { row: 2, previous_s: 1.0, time_s: 0.5 });
    }

    #[test]
    fn rejects_nan_and_length_mismatch() {
        let err = Trace::new(vec![0.0, 1.0], vec![50.0, f64::NAN], vec![0.0; 2]).unwrap_err();
        assert!(matches!(err, TraceError::NotFinite { row: 1, .. }));
        let err = Trace::new(vec![0.0, 1.0], vec![50.0; 2], vec![0.0; 3]).unwrap_err();
        assert!(matches!(err, TraceError::LengthMismatch { found: 3, .. }));
    }

    /// Every kind of non-finite value is found wherever it sits (in a lane of four or in the
    /// tail), and the extremes of finite values (±0, the largest and the smallest) are not.
    #[test]
    fn the_finiteness_check_finds_every_non_finite_value_and_only_those() {
        let finite = [0.0, -0.0, f64::MAX, f64::MIN, f64::MIN_POSITIVE, 5e-324, -1.0];
        for n in [1, 3, 4, 5, 8, 11, 16, 19] {
            let v: Vec<f64> = (0..n).map(|i| finite[i % finite.len()]).collect();
            assert!(all_finite(&v), "{v:?}");
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for at in 0..n {
                    let mut w = v.clone();
                    w[at] = bad;
                    assert!(!all_finite(&w), "{bad} at {at} of {n}");
                    let err = Trace::new((0..=n).map(|i| i as f64).collect(), vec![50.0; n + 1], {
                        let mut p = w.clone();
                        p.push(0.0);
                        p
                    })
                    .unwrap_err();
                    assert_eq!(err, TraceError::NotFinite { channel: ch::POWER_MW.to_owned(), row: at });
                }
            }
        }
        assert!(all_finite(&[]));
    }

    /// The check as it was (the sum of v·0 in eight lanes is ±0 exactly when every value is
    /// finite), the reference of the sum that replaced it.
    fn all_finite_by_zero_products(values: &[f64]) -> bool {
        let mut lanes = [0.0_f64; 8];
        let chunks = values.chunks_exact(8);
        let tail = chunks.remainder().iter().fold(0.0, |a, v| a + v * 0.0);
        for c in chunks {
            for (lane, v) in lanes.iter_mut().zip(c) {
                *lane += v * 0.0;
            }
        }
        lanes.iter().sum::<f64>() + tail == 0.0
    }

    /// The plain sum gives the old check's answer on random columns of every length up to 70,
    /// of ordinary values, of huge ones whose sum overflows (the case it looks at again), and
    /// with a NaN or an infinity (or two of opposite signs) anywhere.
    #[test]
    fn the_summed_finiteness_check_answers_as_the_zero_products_did() {
        let mut next = crate::test_random::xorshift(0x2545_f491_4f6c_dd1d_u64);
        for n in 0..70 {
            for scale in [1.0, 1e300, f64::MAX] {
                for _ in 0..20 {
                    let mut v: Vec<f64> =
                        (0..n).map(|_| (f64::from((next() % 2001) as u32) - 1000.0) / 1000.0 * scale).collect();
                    if n > 0 && next() % 2 == 0 {
                        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][(next() % 3) as usize];
                        v[(next() % n as u64) as usize] = bad;
                        if next() % 2 == 0 {
                            v[(next() % n as u64) as usize] = -bad;
                        }
                    }
                    assert_eq!(all_finite(&v), all_finite_by_zero_products(&v), "{v:?}");
                    assert_eq!(all_finite(&v), v.iter().all(|x| x.is_finite()), "{v:?}");
                }
            }
        }
    }

    /// The time column's checks as they were: its finiteness, then the first time that does
    /// not increase.
    fn time_checked_as_before(t: &[f64]) -> Result<(), TraceError> {
        check_channel(ch::TIME_S, t, t.len())?;
        let (later, earlier) = (&t[1..], &t[..t.len() - 1]);
        if let Some(i) = later.iter().zip(earlier).position(|(t, before)| t <= before) {
            return Err(TraceError::TimeNotIncreasing { row: i + 1, previous_s: t[i], time_s: t[i + 1] });
        }
        Ok(())
    }

    /// A time column is accepted or refused with the same error as by the checks it replaced:
    /// on increasing columns of every length to 40 with NaNs, infinities, zeros of both signs,
    /// extremes and repeated or earlier times put anywhere (the ends included), one to three of
    /// them.
    #[test]
    fn the_time_column_is_judged_as_before() {
        let mut next = crate::test_random::xorshift(0x4f6c_dd1d_2545_f491_u64);
        let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, f64::MAX, f64::MIN, 5e-324];
        for n in 2..40_usize {
            for round in 0..300 {
                let mut t: Vec<f64> = (0..n).map(|i| i as f64 * 0.5 - 3.0).collect();
                for _ in 0..(round % 4) {
                    let (i, r) = ((next() % n as u64) as usize, next());
                    t[i] = if r % 2 == 0 {
                        specials[(r >> 8) as usize % specials.len()]
                    } else {
                        t[(r >> 8) as usize % n]
                    };
                }
                let now = Trace::new(t.clone(), vec![50.0; n], vec![0.0; n]).map(|_| ());
                assert_eq!(now, time_checked_as_before(&t), "{t:?}");
            }
        }
    }

    #[test]
    fn columns_follow_the_file_contract() {
        let tr = Trace::new(vec![0.0, 1.0], vec![50.0; 2], vec![1.0; 2])
            .unwrap()
            .with_speed(vec![375.0; 2])
            .unwrap()
            .with_channel("mech_power_mw", vec![1.0; 2])
            .unwrap();
        assert_eq!(tr.column_names(), ["time_s", "frequency_hz", "power_mw", "speed_rpm", "mech_power_mw"]);
        assert_eq!(tr.columns().len(), 5);
        let moved = tr.clone().into_columns();
        let names: Vec<&str> = moved.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, tr.column_names());
        assert!(moved.iter().zip(tr.columns()).all(|((_, v), c)| v.as_slice() == c));
    }
}
