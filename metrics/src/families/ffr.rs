//! The `ffr` family: fast frequency response judged as the Nordic FFR requirements judge it
//! (grid-codes.md §8.1): the time from the frequency crossing the activation level to full FFR
//! power, how long full power is held, the rate it is withdrawn at (a support of 5 s suffices at
//! no more than 20 % of the capacity per second, else 30 s), and no second dip below the
//! pre-event power beyond a declared limit. The test's own numbers come from its profile's
//! `[requirement]`, or the suite's `[verdicts.ffr.requirement]`.

use super::CaseContext;
use crate::numeric::finite;
use crate::scorecard::CaseScore;
use crate::trace::Trace;
use crate::verdict::{Comparison, Verdict};
use crate::window::UnitDeclaration;
use serde::{Deserialize, Serialize};

/// Activation level when neither the test nor the unit gives one, pu of the nominal frequency
/// (model-spec §7.3: −0.3 Hz at 50 Hz).
pub const DEFAULT_TRIGGER_PU: f64 = -0.006;

/// The FFR test's requirement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FfrRequirement {
    /// Activation level, Hz from nominal (negative: under-frequency). Absent: the unit's own
    /// `[ffr]` trigger, else −0.006 of the nominal frequency.
    pub trigger_deviation_hz: Option<f64>,
    /// Longest time from the trigger to full FFR power, s.
    pub activation_s: f64,
    /// Shortest support at full power when withdrawn at no more than `max_deactivation_pu_per_s`, s.
    pub support_s: f64,
    /// Shortest support when withdrawn faster, s.
    pub support_fast_deactivation_s: f64,
    /// Deactivation rate up to which `support_s` suffices, fraction of the capacity per second.
    pub max_deactivation_pu_per_s: f64,
    /// Largest dip below the pre-event power after the support, pu of the unit's rating.
    pub max_second_dip_pu: f64,
    /// EirGrid DS3's energy rule, `[a, b, c]` s after the trigger: the extra energy over
    /// `[T + a, T + b]` must be greater than any energy lost over `[T + b, T + c]` (DS3: `[2, 10,
    /// 20]`). Absent: not judged.
    #[serde(deserialize_with = "opt_triple")]
    pub energy_windows_s: Option<[f64; 3]>,
}

/// Three numbers, refusing any other count (serde's array impl would drop extra elements).
fn opt_triple<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 3]>::try_from(v.as_slice())
        .map(Some)
        .map_err(|_| serde::de::Error::custom(format!("expected 3 times [a, b, c] in s, got {} numbers", v.len())))
}

impl Default for FfrRequirement {
    fn default() -> Self {
        // X-Val: grid-codes.md §8.1 (Fingrid, ✔): 49.7 Hz within 1.3 s; support 5 s at ≤ 20 %/s,
        // else 30 s. The second-dip limit is HQ's recovery dip ≤ 20 % of rated power (§4.2, ✱).
        Self {
            trigger_deviation_hz: None,
            activation_s: 1.3,
            support_s: 5.0,
            support_fast_deactivation_s: 30.0,
            max_deactivation_pu_per_s: 0.2,
            max_second_dip_pu: 0.2,
            energy_windows_s: None,
        }
    }
}

impl FfrRequirement {
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        let mut check = |key, v: f64, lo: f64, hi: f64| {
            if !(v.is_finite() && v >= lo && v <= hi) {
                out.push((key, format!("must be in [{lo}, {hi}], got {v}")));
            }
        };
        check("activation_s", self.activation_s, 0.0, 600.0);
        check("support_s", self.support_s, 0.0, 3600.0);
        check("support_fast_deactivation_s", self.support_fast_deactivation_s, 0.0, 3600.0);
        check("max_deactivation_pu_per_s", self.max_deactivation_pu_per_s, 0.0, 1000.0);
        check("max_second_dip_pu", self.max_second_dip_pu, 0.0, 10.0);
        if let Some(w) = self.energy_windows_s {
            if !(w.iter().all(|x| x.is_finite()) && 0.0 <= w[0] && w[0] < w[1] && w[1] < w[2] && w[2] <= 3600.0) {
                out.push(("energy_windows_s", format!("must be increasing times in [0, 3600] s, got {w:?}")));
            }
        }
        if let Some(t) = self.trigger_deviation_hz {
            if !(t.is_finite() && t != 0.0 && t.abs() <= 10.0) {
                out.push(("trigger_deviation_hz", format!("must be non-zero and within ±10 Hz, got {t}")));
            }
        }
        out
    }
}

/// The suite's settings of the FFR assessment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FfrSettings {
    /// FFR capacity, pu of the rating. Absent: the unit's declared `[ffr]` power, else 0.1.
    pub capacity_pu: Option<f64>,
    /// Fraction of the capacity that counts as full power (1 less a numerical tolerance).
    pub full_fraction: f64,
    /// The requirement of a profile without its own `[requirement]`.
    pub requirement: FfrRequirement,
}

impl Default for FfrSettings {
    fn default() -> Self {
        Self { capacity_pu: None, full_fraction: 0.99, requirement: FfrRequirement::default() }
    }
}

impl FfrSettings {
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> =
            self.requirement.problems().into_iter().map(|(k, r)| (format!("requirement.{k}"), r)).collect();
        if let Some(c) = self.capacity_pu {
            if !(c.is_finite() && c > 0.0 && c <= 10.0) {
                out.push(("capacity_pu".into(), format!("must be in (0, 10], got {c}")));
            }
        }
        if !(self.full_fraction.is_finite() && self.full_fraction > 0.5 && self.full_fraction <= 1.0) {
            out.push(("full_fraction".into(), format!("must be in (0.5, 1], got {}", self.full_fraction)));
        }
        out
    }
}

/// What the FFR assessment measured.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FfrMeasurement {
    pub trigger_s: Option<f64>,
    pub activation_s: Option<f64>,
    pub support_s: Option<f64>,
    pub deactivation_pu_per_s: Option<f64>,
    pub second_dip_pu: Option<f64>,
}

/// Measures an FFR response: ΔP = P − `p0_mw` against `capacity_mw`.
pub fn measure(
    trace: &Trace,
    p0_mw: f64,
    capacity_mw: f64,
    trigger_hz: f64,
    f0: f64,
    full: f64,
    rated: f64,
) -> FfrMeasurement {
    let (t, f, p) = (trace.time_s(), trace.frequency_hz(), trace.power_mw());
    let mut m = FfrMeasurement::default();
    let under = trigger_hz < 0.0;
    let crossed = |fi: f64| if under { fi - f0 <= trigger_hz } else { fi - f0 >= trigger_hz };
    let Some(it) = (0..t.len()).find(|&i| crossed(f[i])) else { return m };
    m.trigger_s = Some(t[it]);
    // Over-frequency FFR gives less: the response is measured in the direction asked for.
    let sign = if under { 1.0 } else { -1.0 };
    let dp = |i: usize| sign * (p[i] - p0_mw);
    let level = full * capacity_mw;
    let Some(ifull) = (it..t.len()).find(|&i| dp(i) >= level) else { return m };
    m.activation_s = finite(t[ifull] - t[it]);
    let iend = (ifull..t.len()).find(|&i| dp(i) < level).unwrap_or(t.len() - 1);
    m.support_s = finite(t[iend] - t[ifull]);
    // Deactivation: from 90 % to 10 % of the capacity after the support.
    let i90 = (iend..t.len()).find(|&i| dp(i) <= 0.9 * capacity_mw);
    let i10 = i90.and_then(|a| (a..t.len()).find(|&i| dp(i) <= 0.1 * capacity_mw));
    m.deactivation_pu_per_s = match (i90, i10) {
        (Some(a), Some(b)) if t[b] > t[a] => finite(0.8 / (t[b] - t[a])),
        // Not withdrawn within the record: no rate to hold against it.
        _ => Some(0.0),
    };
    let dip = (iend..t.len()).map(|i| -dp(i)).fold(0.0_f64, f64::max);
    m.second_dip_pu = finite(dip / rated);
    m
}

/// The family's verdicts and notes for one case.
pub fn verdicts(
    s: &FfrSettings,
    score: &CaseScore,
    trace: &Trace,
    unit: &UnitDeclaration,
    ctx: &CaseContext,
) -> (Vec<Verdict>, Vec<String>) {
    let req = ctx.requirement.unwrap_or(s.requirement);
    let rated = unit.rated_power_mw;
    let f0 = unit.nominal_frequency_hz;
    let trigger = req.trigger_deviation_hz.or(ctx.ffr_trigger_deviation_hz).unwrap_or(DEFAULT_TRIGGER_PU * f0);
    let capacity = s.capacity_pu.map(|c| c * rated).or(ctx.ffr_capacity_mw).unwrap_or(0.1 * rated);
    let p0 = score.pre_event.map_or(trace.power_mw()[0], |b| b.power_mw);
    let m = measure(trace, p0, capacity, trigger, f0, s.full_fraction, rated);
    let mut notes = vec![format!(
        "FFR of {} MW measured from the frequency crossing {} Hz from nominal{}",
        crate::numfmt::num(capacity),
        crate::numfmt::num(trigger),
        m.trigger_s.map_or_else(String::new, |t| format!(" at {} s", crate::numfmt::num((t * 1e3).round() / 1e3)))
    )];
    if m.trigger_s.is_none() {
        notes.push("ffr_activation_s: the frequency never reached the activation level".into());
    } else if m.activation_s.is_none() {
        notes.push(format!("ffr_activation_s: ΔP never reached {} % of the capacity", s.full_fraction * 100.0));
    }
    // Held for the long support: how fast it is withdrawn does not matter. Otherwise the short
    // support suffices only at a slow enough withdrawal.
    let long = m.support_s.is_some_and(|s| s >= req.support_fast_deactivation_s);
    if let Some(r) = m.deactivation_pu_per_s {
        notes.push(format!(
            "deactivation at {} of the capacity per second",
            crate::numfmt::num((r * 1e3).round() / 1e3)
        ));
    }
    let mut verdicts =
        vec![Verdict::new("ffr_activation_s", None, m.activation_s, Comparison::AtMost, req.activation_s)];
    if long {
        verdicts.push(Verdict::new(
            "ffr_support_s",
            None,
            m.support_s,
            Comparison::AtLeast,
            req.support_fast_deactivation_s,
        ));
    } else {
        verdicts.push(Verdict::new("ffr_support_s", None, m.support_s, Comparison::AtLeast, req.support_s));
        verdicts.push(Verdict::new(
            "ffr_deactivation_pu_per_s",
            None,
            m.deactivation_pu_per_s,
            Comparison::AtMost,
            req.max_deactivation_pu_per_s,
        ));
    }
    verdicts.push(Verdict::new("ffr_second_dip_pu", None, m.second_dip_pu, Comparison::AtMost, req.max_second_dip_pu));
    if let Some(w) = req.energy_windows_s {
        let ratio = energy_loss_ratio(trace, p0, trigger, m.trigger_s, w, &mut notes);
        verdicts.push(Verdict::new("ffr_energy_loss_ratio", None, ratio, Comparison::Below, 1.0));
    }
    (verdicts, notes)
}

/// DS3's energy rule as a ratio: the energy lost below the pre-event power over `[T + w₁, T + w₂]`
/// (none when the unit stays above it) over the extra energy of `[T + w₀, T + w₁]`; the rule holds
/// below 1. `None` (which fails) when the trigger is never reached, the record ends before
/// `T + w₂`, or there is no extra energy.
fn energy_loss_ratio(
    trace: &Trace,
    p0_mw: f64,
    trigger_hz: f64,
    trigger_s: Option<f64>,
    w: [f64; 3],
    notes: &mut Vec<String>,
) -> Option<f64> {
    use crate::numfmt::num;
    let ts = trigger_s?;
    let t = trace.time_s();
    let end = t[t.len() - 1];
    if ts + w[2] > end {
        notes.push(format!(
            "ffr_energy_loss_ratio: the record ends at {} s, before T + {} s = {} s",
            num(end),
            num(w[2]),
            num(ts + w[2])
        ));
        return None;
    }
    let sign = if trigger_hz < 0.0 { 1.0 } else { -1.0 };
    let dp: Vec<f64> = trace.power_mw().iter().map(|p| sign * (p - p0_mw)).collect();
    let extra = crate::numeric::integrate(t, &dp, ts + w[0], ts + w[1]);
    let lost = (-crate::numeric::integrate(t, &dp, ts + w[1], ts + w[2])).max(0.0);
    notes.push(format!(
        "energy: {} MWs extra over T + {}–{} s, {} MWs lost over T + {}–{} s",
        num(extra),
        num(w[0]),
        num(w[1]),
        num(lost),
        num(w[1]),
        num(w[2])
    ));
    if extra > 0.0 {
        finite(lost / extra)
    } else {
        notes.push("ffr_energy_loss_ratio: no extra energy in the support window".into());
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic FFR response: frequency steps below the trigger at 1 s, power ramps linearly
    /// to `cap` over `act` s, holds `hold` s, then falls at `rate` of the capacity per second.
    fn response(act: f64, hold: f64, rate: f64) -> Trace {
        let t: Vec<f64> = (0..4000).map(|i| f64::from(i) * 0.01).collect();
        let f: Vec<f64> = t.iter().map(|&x| if x < 1.0 { 50.0 } else { 49.5 }).collect();
        let p: Vec<f64> = t
            .iter()
            .map(|&x| {
                let r = x - 1.0;
                10.0 * if r < 0.0 {
                    0.0
                } else if r < act {
                    r / act
                } else if r < act + hold {
                    1.0
                } else {
                    (1.0 - rate * (r - act - hold)).max(0.0)
                }
            })
            .collect();
        Trace::new(t, f, p).unwrap()
    }

    #[test]
    fn activation_support_and_rate_are_measured() {
        let m = measure(&response(0.9, 4.0, 0.1), 0.0, 10.0, -0.4, 50.0, 0.99, 100.0);
        assert!((m.trigger_s.unwrap() - 1.0).abs() < 1e-9);
        // 99 % of the capacity is reached at 0.99 · 0.9 s, on the 10 ms grid.
        assert!((m.activation_s.unwrap() - 0.9).abs() < 0.015, "{m:?}");
        assert!((m.support_s.unwrap() - 4.0).abs() < 0.12, "{m:?}");
        assert!((m.deactivation_pu_per_s.unwrap() - 0.1).abs() < 0.002, "{m:?}");
        assert_eq!(m.second_dip_pu, Some(0.0));
    }
}
