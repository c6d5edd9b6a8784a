//! The windows a validation compares in, as IEC 61400-27-2 and DyCoV lay them out around each
//! event (before, during, after, with exclusion zones after the discontinuities), the errors
//! per window (ME, MAE, MXE in pu of rated power), and τ_eff of a trace over an event with its
//! confidence interval. Pure numbers: nothing here reads, simulates or writes.

use super::thresholds::ThresholdTable;
use inertia_metrics::numeric::finite;
use inertia_metrics::Window;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Which part of an event a window is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Part {
    Before,
    During,
    After,
}

impl Part {
    pub fn name(self) -> &'static str {
        match self {
            Self::Before => "before",
            Self::During => "during",
            Self::After => "after",
        }
    }
}

/// One comparison window: samples with `start_s <= t < end_s` outside `excluded`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompareWindow {
    /// 1-based event number.
    pub event: usize,
    pub part: Part,
    pub start_s: f64,
    pub end_s: f64,
    /// Exclusion zones `[from, to)` inside the window (after the event's start, kinks and end).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub excluded: Vec<[f64; 2]>,
}

impl CompareWindow {
    pub fn holds(&self, t: f64) -> bool {
        t >= self.start_s && t < self.end_s && !self.excluded.iter().any(|z| t >= z[0] && t < z[1])
    }

    /// `event 1 during`.
    pub fn label(&self) -> String {
        format!("event {} {}", self.event, self.part.name())
    }
}

/// One event: the detected ramps that belong together, from the frequency's onset to the end of
/// the last ramp.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventSpan {
    /// Where the frequency starts to move (the onset before the first ramp), s.
    pub onset_s: f64,
    /// The kinks: start of each ramp and the end of the last, s.
    pub kinks_s: Vec<f64>,
    pub end_s: f64,
}

/// Ramps closer than this belong to one event, s.
const SAME_EVENT_GAP_S: f64 = 1.0;

/// Groups detected ramps into events; `onset` gives where the frequency starts to move before
/// a ramp.
pub fn events(ramps: &[Window], onset: impl Fn(&Window) -> f64) -> Vec<EventSpan> {
    let mut out: Vec<EventSpan> = Vec::new();
    for w in ramps {
        match out.last_mut() {
            Some(e) if w.start_s - e.end_s <= SAME_EVENT_GAP_S => {
                e.kinks_s.push(w.start_s);
                e.end_s = e.end_s.max(w.end_s);
            }
            _ => {
                let prev_end = out.last().map_or(f64::NEG_INFINITY, |e| e.end_s);
                out.push(EventSpan {
                    onset_s: onset(w).min(w.start_s).max(prev_end),
                    kinks_s: vec![w.start_s],
                    end_s: w.end_s,
                });
            }
        }
    }
    for e in &mut out {
        e.kinks_s.push(e.end_s);
        e.kinks_s.dedup();
    }
    out
}

/// The comparison windows of a record `[t0, t1]` with these events: `before` the first event
/// (from the record's start), then per event `during` (onset to end, an exclusion after the
/// onset and after each kink) and `after` (from the end, after its exclusion, to the next
/// event's onset or the record's end). The span between two events is the first one's `after`
/// and the next one's `before`; it is compared once, as `after`.
pub fn compare_windows(t0: f64, t1: f64, events: &[EventSpan], th: &ThresholdTable) -> Vec<CompareWindow> {
    let mut out = Vec::new();
    for (i, e) in events.iter().enumerate() {
        let n = i + 1;
        if i == 0 && e.onset_s > t0 {
            out.push(CompareWindow { event: n, part: Part::Before, start_s: t0, end_s: e.onset_s, excluded: vec![] });
        }
        let mut excluded = vec![[e.onset_s, e.onset_s + th.exclusion_after_start_s]];
        for &k in &e.kinks_s[..e.kinks_s.len() - 1] {
            excluded.push([k, k + th.exclusion_after_start_s]);
        }
        out.push(CompareWindow { event: n, part: Part::During, start_s: e.onset_s, end_s: e.end_s, excluded });
        // Past the last sample, also on a wall clock (at 1.8e9 s, 1e-9 s is below the rounding).
        let past_end = t1 + (t1.abs() * f64::EPSILON).max(1e-9);
        let next = events.get(i + 1).map_or(past_end, |x| x.onset_s);
        if next > e.end_s {
            out.push(CompareWindow {
                event: n,
                part: Part::After,
                start_s: e.end_s,
                end_s: next,
                excluded: vec![[e.end_s, e.end_s + th.exclusion_after_end_s]],
            });
        }
    }
    out
}

/// ME, MAE and MXE of `sim − meas` over a window's samples, pu of `base`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Errors {
    pub samples: usize,
    pub me: Option<f64>,
    pub mae: Option<f64>,
    pub mxe: Option<f64>,
}

pub fn errors(t: &[f64], sim: &[f64], meas: &[f64], w: &CompareWindow, base: f64) -> Errors {
    let (mut n, mut sum, mut abs, mut max) = (0_usize, 0.0, 0.0, 0.0_f64);
    for i in (0..t.len()).filter(|&i| w.holds(t[i])) {
        let e = (sim[i] - meas[i]) / base;
        n += 1;
        sum += e;
        abs += e.abs();
        max = max.max(e.abs());
    }
    if n == 0 {
        return Errors { samples: 0, me: None, mae: None, mxe: None };
    }
    Errors { samples: n, me: finite(sum / n as f64), mae: finite(abs / n as f64), mxe: finite(max) }
}

/// τ_eff of a trace over an event: the least-squares slope, through the origin, of
/// ΔP/P_n against −(df/dt)/f_n over the event's samples, with its confidence interval from the
/// residuals (Student's t with n − 1 degrees of freedom).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TauFit {
    pub tau_s: f64,
    /// Half-width of the interval, s.
    pub half_width_s: f64,
    pub samples: usize,
}

impl TauFit {
    pub fn low(&self) -> f64 {
        self.tau_s - self.half_width_s
    }
    pub fn high(&self) -> f64 {
        self.tau_s + self.half_width_s
    }
}

/// Fewest samples with a RoCoF that a τ_eff fit takes.
pub const MIN_TAU_SAMPLES: usize = 3;

/// `dp_pu[i]` and `rocof_pu[i]` (None where the RoCoF is undefined) over the samples `idx`.
pub fn tau_fit(idx: &[usize], dp_pu: &[f64], rocof_pu: &[Option<f64>], confidence: f64) -> Option<TauFit> {
    let pts: Vec<(f64, f64)> = idx.iter().filter_map(|&i| rocof_pu[i].map(|r| (-r, dp_pu[i]))).collect();
    let n = pts.len();
    if n < MIN_TAU_SAMPLES {
        return None;
    }
    let sxx: f64 = pts.iter().map(|(x, _)| x * x).sum();
    let sxy: f64 = pts.iter().map(|(x, y)| x * y).sum();
    let tau = finite(sxy / sxx)?;
    let ssr: f64 = pts.iter().map(|(x, y)| (y - tau * x).powi(2)).sum();
    let se = (ssr / (n - 1) as f64 / sxx).sqrt();
    let t = StudentsT::new(0.0, 1.0, (n - 1) as f64).ok()?.inverse_cdf(0.5 + confidence / 2.0);
    Some(TauFit { tau_s: tau, half_width_s: finite(t * se)?, samples: n })
}

/// Whether two τ_eff agree: their intervals overlap, or they differ by at most `tol_pu` of the
/// recording's.
pub fn consistent(model: &TauFit, recording: &TauFit, tol_pu: f64) -> bool {
    let overlap = model.low() <= recording.high() && recording.low() <= model.high();
    overlap || (model.tau_s - recording.tau_s).abs() <= tol_pu * recording.tau_s.abs()
}

#[cfg(test)]
mod tests {
    use super::*;
    use inertia_metrics::WindowKind;

    #[test]
    fn windows_lie_around_each_event_with_exclusions_after_the_discontinuities() {
        let ramp = |a, b| Window { kind: WindowKind::Ramp, start_s: a, end_s: b };
        // A down-then-up event (two ramps sharing a kink) and a later one.
        let ev = events(&[ramp(10.0, 11.0), ramp(11.0, 12.0), ramp(30.0, 31.0)], |w| w.start_s - 0.5);
        assert_eq!(ev.len(), 2);
        assert_eq!(ev[0].kinks_s, vec![10.0, 11.0, 12.0]);
        assert_eq!(ev[0].onset_s, 9.5);
        let th = ThresholdTable::simulation();
        let w = compare_windows(0.0, 60.0, &ev, &th);
        let parts: Vec<_> = w.iter().map(|w| (w.event, w.part, w.start_s, w.end_s)).collect();
        assert_eq!(
            parts,
            vec![
                (1, Part::Before, 0.0, 9.5),
                (1, Part::During, 9.5, 12.0),
                (1, Part::After, 12.0, 29.5),
                (2, Part::During, 29.5, 31.0),
                (2, Part::After, 31.0, 60.0 + 1e-9),
            ]
        );
        // 20 ms after the onset and after each kink, 60 ms after the end (DyCoV's defaults).
        assert!(!w[1].holds(9.51) && w[1].holds(9.53) && !w[1].holds(11.01) && w[1].holds(11.03));
        assert!(!w[2].holds(12.05) && w[2].holds(12.07));
    }

    #[test]
    fn errors_are_signed_mean_absolute_mean_and_maximum_in_pu() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let w = CompareWindow { event: 1, part: Part::Before, start_s: 0.0, end_s: 3.0, excluded: vec![] };
        let e = errors(&t, &[10.0, 12.0, 6.0, 0.0], &[10.0, 10.0, 10.0, 99.0], &w, 100.0);
        assert_eq!(e.samples, 3);
        assert!((e.me.unwrap() - (-0.02 / 3.0)).abs() < 1e-15);
        assert!((e.mae.unwrap() - 0.02).abs() < 1e-15);
        assert!((e.mxe.unwrap() - 0.04).abs() < 1e-15);
    }

    #[test]
    fn tau_fit_recovers_the_slope_and_its_interval_covers_it() {
        // ΔP = 8·(−RoCoF) exactly, then with alternating residuals of ±0.001 pu.
        let r: Vec<Option<f64>> = (0..20).map(|i| Some(-0.01 - 0.001 * f64::from(i))).collect();
        let dp: Vec<f64> = r.iter().map(|x| -8.0 * x.unwrap()).collect();
        let idx: Vec<usize> = (0..20).collect();
        let exact = tau_fit(&idx, &dp, &r, 0.95).unwrap();
        assert!((exact.tau_s - 8.0).abs() < 1e-12 && exact.half_width_s < 1e-9);
        let noisy: Vec<f64> = dp.iter().enumerate().map(|(i, d)| d + if i % 2 == 0 { 1e-3 } else { -1e-3 }).collect();
        let f = tau_fit(&idx, &noisy, &r, 0.95).unwrap();
        assert!(f.low() < 8.0 && f.high() > 8.0 && f.half_width_s > 0.0, "{f:?}");
        // t(0.975, 19) = 2.093: the half-width is that many standard errors.
        let sxx: f64 = r.iter().map(|x| x.unwrap().powi(2)).sum();
        let ssr: f64 = idx.iter().map(|&i| (noisy[i] + f.tau_s * r[i].unwrap()).powi(2)).sum();
        let se = (ssr / 19.0 / sxx).sqrt();
        assert!((f.half_width_s / se - 2.093).abs() < 1e-3, "{}", f.half_width_s / se);
        assert!(tau_fit(&idx[..2], &dp, &r, 0.95).is_none());
        let other = TauFit { tau_s: 4.0, half_width_s: 0.1, samples: 20 };
        assert!(!consistent(&other, &f, 0.0) && consistent(&other, &f, 0.6));
    }
}
