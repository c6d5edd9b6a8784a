//! Test support: realistic frequency events and unit responses with a known truth.
//!
//! What lives here: frequency events with a sharp, exponential or sigmoid onset before their
//! steep part ([`Event`]), sampling on any clock and rate ([`Clock`]: 1, 50 or 1000 samples/s,
//! clocks starting at −1, 0, 10, 16 or 30 s), seeded recorder noise ([`Noise`]), an ideal inertial
//! unit τ·(−df/dt)/f₀·P through a pure delay and a first-order lag ([`IdealUnit`]), profiles
//! that replay an event on the infinite grid (a dense `deviation_hz`, the way a recorded
//! profile is written) and a model run of a bundled unit on such a profile ([`model_run`]).
//! What does not: assertions (each test module states its own truth).

use inertia_metrics::Trace;
use inertia_score::config::{ProfileFile, UnitFile};
use inertia_score::{model, runner};
use std::fmt::Write as _;

/// Deterministic Gaussian noise (xorshift64* and Box–Muller): no flaky tests.
pub struct Noise(u64);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    pub fn gauss(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// How the RoCoF builds up to the event's steep rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Onset {
    /// At full rate from the start.
    Sharp,
    /// RoCoF r·(1 − e^{−s/T}): the frequency curves in over a few T.
    Exponential { tau_s: f64 },
    /// RoCoF r·σ((s − c)/w), a logistic sigmoid centred `centre_s` after the start.
    Sigmoid { centre_s: f64, width_s: f64 },
    /// RoCoF rising linearly to r over `rise_s` (a steepening ramp), then r.
    Linear { rise_s: f64 },
    /// RoCoF jumping to `initial`·r, then rising as the square of time to r over `rise_s` (a
    /// steepening ramp with a sharp start).
    Accelerating { initial: f64, rise_s: f64 },
}

/// A frequency event: from `start_s` the RoCoF builds up (its onset) to `rocof_hz_per_s`,
/// runs for `curve_s` of curved onset and then `steep_s` of exactly linear steep ramp, then the
/// frequency holds. Times on the trace's own clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    pub start_s: f64,
    pub rocof_hz_per_s: f64,
    pub onset: Onset,
    /// Duration of the curved onset (0 for a sharp onset), s.
    pub curve_s: f64,
    /// Duration of the linear steep part, s.
    pub steep_s: f64,
}

impl Event {
    /// A ramp at full rate from `start_s` for `len_s`, then hold.
    pub fn ramp(start_s: f64, rocof_hz_per_s: f64, len_s: f64) -> Self {
        Self { start_s, rocof_hz_per_s, onset: Onset::Sharp, curve_s: 0.0, steep_s: len_s }
    }

    /// Start and end of the linear steep part.
    pub fn steep_span_s(&self) -> (f64, f64) {
        let a = self.start_s + self.curve_s;
        (a, a + self.steep_s)
    }

    fn onset_rocof(&self, s: f64) -> f64 {
        let r = self.rocof_hz_per_s;
        match self.onset {
            Onset::Sharp => r,
            Onset::Exponential { tau_s } => r * (1.0 - (-s / tau_s).exp()),
            Onset::Sigmoid { centre_s, width_s } => r / (1.0 + (-(s - centre_s) / width_s).exp()),
            Onset::Linear { rise_s } => r * (s / rise_s).min(1.0),
            Onset::Accelerating { initial, rise_s } => r * (initial + (1.0 - initial) * (s / rise_s).min(1.0).powi(2)),
        }
    }

    /// Frequency deviation during the curved onset, `0 ≤ s ≤ curve_s`.
    fn onset_deviation(&self, s: f64) -> f64 {
        let r = self.rocof_hz_per_s;
        match self.onset {
            Onset::Sharp => r * s,
            Onset::Exponential { tau_s } => r * (s - tau_s * (1.0 - (-s / tau_s).exp())),
            Onset::Sigmoid { centre_s, width_s } => {
                let softplus = |x: f64| if x > 30.0 { x } else { x.exp().ln_1p() };
                r * width_s * (softplus((s - centre_s) / width_s) - softplus(-centre_s / width_s))
            }
            Onset::Linear { rise_s } if s <= rise_s => r * s * s / (2.0 * rise_s),
            Onset::Linear { rise_s } => r * (rise_s / 2.0 + (s - rise_s)),
            Onset::Accelerating { initial, rise_s } if s <= rise_s => {
                r * (initial * s + (1.0 - initial) * s.powi(3) / (3.0 * rise_s * rise_s))
            }
            Onset::Accelerating { initial, rise_s } => {
                r * (initial * rise_s + (1.0 - initial) * rise_s / 3.0 + (s - rise_s))
            }
        }
    }

    /// df/dt at `t`, Hz/s. The steep part's rate is the onset's at its end, so the steep part is
    /// continuous with the curve when the onset has reached the full rate.
    pub fn rocof(&self, t: f64) -> f64 {
        let s = t - self.start_s;
        if s < 0.0 || s > self.curve_s + self.steep_s {
            0.0
        } else if s <= self.curve_s {
            self.onset_rocof(s)
        } else {
            self.onset_rocof(self.curve_s)
        }
    }

    /// Deviation from nominal at `t`, Hz.
    pub fn deviation_hz(&self, t: f64) -> f64 {
        let s = (t - self.start_s).min(self.curve_s + self.steep_s);
        if s <= 0.0 {
            0.0
        } else if s <= self.curve_s {
            self.onset_deviation(s)
        } else {
            self.onset_deviation(self.curve_s) + self.onset_rocof(self.curve_s) * (s - self.curve_s)
        }
    }

    /// `deviation_hz` points of a profile replaying the event on the grid's clock: the trace
    /// clock's `t` is the profile's `t − clock_offset_s`. The curved onset is written every
    /// `point_s` (a recorded profile), the steep part as one segment.
    pub fn profile_points(&self, point_s: f64, clock_offset_s: f64, duration_s: f64) -> Vec<[f64; 2]> {
        let at = |t: f64| [t - clock_offset_s, self.deviation_hz(t)];
        let mut pts = vec![[0.0, 0.0], at(self.start_s)];
        let n = (self.curve_s / point_s).round() as usize;
        for k in 1..n {
            pts.push(at(self.start_s + self.curve_s * k as f64 / n as f64));
        }
        let (a, b) = self.steep_span_s();
        if self.curve_s > 0.0 {
            pts.push(at(a));
        }
        if b > a {
            pts.push(at(b));
        }
        if b - clock_offset_s < duration_s {
            pts.push([duration_s, self.deviation_hz(b)]);
        }
        pts
    }
}

/// Sample times: `rate_hz` samples per second from `start_s` for `duration_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    pub start_s: f64,
    pub rate_hz: f64,
    pub duration_s: f64,
}

impl Clock {
    pub fn times(&self) -> Vec<f64> {
        let n = (self.duration_s * self.rate_hz).round() as usize;
        // Each time from its index, never accumulated: the same clock gives the same samples.
        (0..=n).map(|i| self.start_s + i as f64 / self.rate_hz).collect()
    }
}

/// An ideal inertial unit: ΔP = τ·(−df/dt)/f₀·P_rated, through a pure delay and a first-order lag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealUnit {
    pub tau_s: f64,
    pub delay_s: f64,
    pub lag_s: f64,
    pub rated_mw: f64,
    pub nominal_hz: f64,
    pub initial_mw: f64,
}

impl IdealUnit {
    /// A unit with τ = 8 s on 400 MW at 50 Hz, 280 MW before the event.
    pub fn new(tau_s: f64, delay_s: f64, lag_s: f64) -> Self {
        Self { tau_s, delay_s, lag_s, rated_mw: 400.0, nominal_hz: 50.0, initial_mw: 280.0 }
    }

    /// Power at each of `t` for the event: the lag integrated exactly on a 0.1 ms grid for an
    /// input linear between its points (first-order hold), then read at the sample times.
    pub fn power_mw(&self, event: &Event, t: &[f64]) -> Vec<f64> {
        let h = 1e-4;
        let (t0, t1) = (t[0], t[t.len() - 1]);
        let n = ((t1 - t0) / h).ceil() as usize + 1;
        let k = self.tau_s / self.nominal_hz * self.rated_mw;
        let input = |x: f64| -k * event.rocof(x - self.delay_s);
        let mut y = vec![0.0; n + 1];
        let a = if self.lag_s > 0.0 { (-h / self.lag_s).exp() } else { 0.0 };
        let mut u_prev = input(t0);
        y[0] = u_prev;
        for i in 1..=n {
            let u = input(t0 + i as f64 * h);
            y[i] = if self.lag_s > 0.0 {
                a * y[i - 1] + u - a * u_prev - (u - u_prev) * (self.lag_s / h) * (1.0 - a)
            } else {
                u
            };
            u_prev = u;
        }
        t.iter()
            .map(|&x| {
                let s = (x - t0) / h;
                let i = (s.floor() as usize).min(n - 1);
                let w = s - i as f64;
                self.initial_mw + y[i] + w * (y[i + 1] - y[i])
            })
            .collect()
    }
}

/// A trace of the event on `clock`: nominal + deviation (+ `f_noise_hz` Gaussian), and the
/// power of `unit` (+ `p_noise_mw`).
pub fn ideal_trace(
    event: &Event,
    unit: &IdealUnit,
    clock: &Clock,
    f_noise_hz: f64,
    p_noise_mw: f64,
    seed: u64,
) -> Trace {
    let t = clock.times();
    let mut rng = Noise::new(seed);
    let f: Vec<f64> = t.iter().map(|&x| unit.nominal_hz + event.deviation_hz(x) + f_noise_hz * rng.gauss()).collect();
    let p: Vec<f64> = unit.power_mw(event, &t).into_iter().map(|v| v + p_noise_mw * rng.gauss()).collect();
    Trace::new(t, f, p).unwrap()
}

/// Adds seeded Gaussian noise to a trace's frequency and power (speed kept).
pub fn with_noise(trace: &Trace, f_noise_hz: f64, p_noise_mw: f64, seed: u64) -> Trace {
    let mut rng = Noise::new(seed);
    let f = trace.frequency_hz().iter().map(|v| v + f_noise_hz * rng.gauss()).collect();
    let p = trace.power_mw().iter().map(|v| v + p_noise_mw * rng.gauss()).collect();
    let mut out = Trace::new(trace.time_s().to_vec(), f, p).unwrap();
    if let Some(s) = trace.speed_rpm() {
        out = out.with_speed(s.to_vec()).unwrap();
    }
    out
}

/// Shifts a trace's clock by `offset_s` (a recorder whose time starts elsewhere).
pub fn shifted(trace: &Trace, offset_s: f64) -> Trace {
    let t = trace.time_s().iter().map(|x| x + offset_s).collect();
    let mut out = Trace::new(t, trace.frequency_hz().to_vec(), trace.power_mw().to_vec()).unwrap();
    if let Some(s) = trace.speed_rpm() {
        out = out.with_speed(s.to_vec()).unwrap();
    }
    out
}

/// The trace read at `rate_hz` (linear interpolation; exact where a sample falls on the grid).
pub fn resampled(trace: &Trace, rate_hz: f64) -> Trace {
    use inertia_metrics::numeric::interpolate;
    let (a, b) = trace.span_s();
    let t = Clock { start_s: a, rate_hz, duration_s: b - a }.times();
    let t: Vec<f64> = t.into_iter().filter(|&x| x <= b).collect();
    let at = |y: &[f64]| t.iter().map(|&x| interpolate(trace.time_s(), y, x)).collect::<Vec<f64>>();
    let mut out = Trace::new(t.clone(), at(trace.frequency_hz()), at(trace.power_mw())).unwrap();
    if let Some(s) = trace.speed_rpm() {
        out = out.with_speed(at(s)).unwrap();
    }
    out
}

/// An infinite-grid profile TOML through `points`, scored on the windows of its segments (the
/// truth these tests compare with; a long list would otherwise be detected, see recorded.rs).
pub fn profile_toml(id: &str, duration_s: f64, points: &[[f64; 2]]) -> String {
    let pts: Vec<String> = points.iter().map(|p| format!("[{:?}, {:?}]", p[0], p[1])).collect();
    format!(
        "id = \"{id}\"\ntitle = \"synthetic event\"\nsource = \"tests/it/synth.rs\"\nduration_s = {duration_s:?}\n\n\
         [grid]\nkind = \"infinite\"\nwindows_from = \"segments\"\ndeviation_hz = [{}]\n",
        pts.join(", ")
    )
}

/// A model run: the unit file's text on the profile's text at `step_s`, the full trace.
pub fn model_run(unit_toml: &str, profile_toml: &str, step_s: f64) -> (UnitFile, ProfileFile, Trace) {
    let unit: UnitFile = toml::from_str(unit_toml).unwrap();
    let profile: ProfileFile = toml::from_str(profile_toml).unwrap();
    assert!(unit.problems().is_empty(), "{:?}", unit.problems());
    assert!(profile.problems().is_empty(), "{:?}", profile.problems());
    let mut m = model::build_case(&unit, &profile, step_s).unwrap_or_else(|p| panic!("{p:?}"));
    let trace = runner::simulate_model(m.as_mut(), &profile, step_s).unwrap();
    (unit, profile, trace)
}

/// The trace as a CSV file in the trace-file contract (speed when present).
pub fn write_csv(path: &std::path::Path, trace: &Trace) {
    let mut text = String::from(if trace.speed_rpm().is_some() {
        "time_s,frequency_hz,power_mw,speed_rpm\n"
    } else {
        "time_s,frequency_hz,power_mw\n"
    });
    for i in 0..trace.len() {
        let _ = write!(text, "{},{},{}", trace.time_s()[i], trace.frequency_hz()[i], trace.power_mw()[i]);
        if let Some(s) = trace.speed_rpm() {
            let _ = write!(text, ",{}", s[i]);
        }
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}
