//! The scorecard: the `scores.json` contract of shared/design/architecture.md.
//!
//! Field order is the serialisation order, so the same scores give byte-identical JSON. Every
//! metric is an `Option<f64>`: `null` when it does not apply or the data cannot support it.

use crate::flags::CaseFlags;
use crate::verdict::Verdict;
use crate::window::{Window, WindowKind};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolInfo {
    pub name: String,
    pub version: String,
}

/// Scores of one run (`run` over a suite, or `score` over one trace).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scorecard {
    pub tool: ToolInfo,
    pub suite: String,
    pub pass: bool,
    pub cases: Vec<CaseScore>,
    /// Cases set against a reference case on the same event (a variable-speed unit against the
    /// synchronous machine, as the paper's islanded experiment does).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub comparisons: Vec<crate::compare::ReferenceComparison>,
}

/// One unit × profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseScore {
    pub id: String,
    pub unit: String,
    pub profile: String,
    pub pass: bool,
    pub windows: Vec<WindowScore>,
    pub verdicts: Vec<Verdict>,
    /// Limiter activity and limit violations over the whole case (absent in older scores).
    #[serde(default)]
    pub flags: CaseFlags,
    /// For a measured or imported trace (`score`): where it came from and what the data-quality
    /// checks found. Absent for simulated cases.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data_quality: Option<DataQuality>,
}

/// The data-quality record of an imported trace. Fatal findings never get here: they stop the
/// command with exit 2 and a message naming the file and line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DataQuality {
    /// The trace file as given on the command line.
    pub source: String,
    /// `csv`, `comtrade-1999-ascii`, `comtrade-2013-binary32`, …
    pub format: String,
    pub samples: usize,
    /// Median sample rate, samples per second.
    pub sample_rate_hz: Option<f64>,
    /// `profile <id>` or `detected`.
    pub windows_from: String,
    pub checks: Vec<QualityCheck>,
    /// The RoCoF events found in the frequency when no profile was given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<DetectedEvent>,
}

/// One data-quality check and its outcome, in words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QualityCheck {
    pub check: String,
    pub status: QualityStatus,
    pub detail: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QualityStatus {
    Pass,
    Warn,
}

/// A frequency ramp found by [`crate::detect::detect_events`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectedEvent {
    pub start_s: f64,
    pub end_s: f64,
    /// Slope of the piecewise-linear fit over the ramp.
    pub rocof_fit_hz_per_s: f64,
    /// Largest sliding-window RoCoF (centred 250 ms / 500 ms least-squares windows) inside the
    /// ramp, signed; `null` where the ramp is too short or too near the trace's ends.
    pub rocof_250ms_hz_per_s: Option<f64>,
    pub rocof_500ms_hz_per_s: Option<f64>,
}

/// Metrics of one scoring window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowScore {
    pub kind: WindowKind,
    pub start_s: f64,
    pub end_s: f64,
    pub rocof_hz_per_s: Option<f64>,
    pub mean_dp_mw: Option<f64>,
    pub predicted_dp_mw: Option<f64>,
    pub predicted_dp_eq7_mw: Option<f64>,
    pub dp_ratio: Option<f64>,
    pub tau_eff_s: Option<f64>,
    pub peak_dp_mw: Option<f64>,
    pub response_time_s: Option<f64>,
    pub speed_min_rpm: Option<f64>,
    pub speed_max_rpm: Option<f64>,
    pub speed_margin_use_steady: Option<f64>,
    pub speed_margin_use_transient: Option<f64>,
    /// From window start until the speed is back within ±0.5 rpm of its pre-event value for
    /// good, s (model-spec §13 "time for ν to return"); absent in older scores.
    #[serde(default)]
    pub speed_settling_s: Option<f64>,
    pub energy_delivered_mj: Option<f64>,
    pub energy_rotor_mj: Option<f64>,
    pub energy_hydraulic_mj: Option<f64>,
    pub oscillation_hz: Option<f64>,
    pub damping_ratio: Option<f64>,
    /// Load steps: slope of the frequency over the first 50 ms after the step.
    #[serde(default)]
    pub rocof_initial_hz_per_s: Option<f64>,
    /// Load steps: (f(t_s + 0.5 s) − f_pre) / 0.5 s.
    #[serde(default)]
    pub rocof_500ms_hz_per_s: Option<f64>,
    /// Load steps: (f(t_s + 1 s) − f_pre) / 1 s.
    #[serde(default)]
    pub rocof_1s_hz_per_s: Option<f64>,
    /// Load increase: lowest frequency after the step, and when (trace time).
    #[serde(default)]
    pub nadir_hz: Option<f64>,
    #[serde(default)]
    pub nadir_time_s: Option<f64>,
    /// Load loss: highest frequency after the step, and when (trace time).
    #[serde(default)]
    pub zenith_hz: Option<f64>,
    #[serde(default)]
    pub zenith_time_s: Option<f64>,
    /// Load steps: the unit's mean ΔP over the window as a fraction of the load step.
    #[serde(default)]
    pub share_of_step: Option<f64>,
    /// Why a metric is null, in words.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

impl WindowScore {
    pub fn empty(w: &Window) -> Self {
        Self {
            kind: w.kind,
            start_s: w.start_s,
            end_s: w.end_s,
            rocof_hz_per_s: None,
            mean_dp_mw: None,
            predicted_dp_mw: None,
            predicted_dp_eq7_mw: None,
            dp_ratio: None,
            tau_eff_s: None,
            peak_dp_mw: None,
            response_time_s: None,
            speed_min_rpm: None,
            speed_max_rpm: None,
            speed_margin_use_steady: None,
            speed_margin_use_transient: None,
            speed_settling_s: None,
            energy_delivered_mj: None,
            energy_rotor_mj: None,
            energy_hydraulic_mj: None,
            oscillation_hz: None,
            damping_ratio: None,
            rocof_initial_hz_per_s: None,
            rocof_500ms_hz_per_s: None,
            rocof_1s_hz_per_s: None,
            nadir_hz: None,
            nadir_time_s: None,
            zenith_hz: None,
            zenith_time_s: None,
            share_of_step: None,
            notes: Vec::new(),
        }
    }

    /// A metric by its `scores.json` name, for verdicts, reports and baseline comparison.
    pub fn metric(&self, name: &str) -> Option<Option<f64>> {
        Some(match name {
            "rocof_hz_per_s" => self.rocof_hz_per_s,
            "mean_dp_mw" => self.mean_dp_mw,
            "predicted_dp_mw" => self.predicted_dp_mw,
            "predicted_dp_eq7_mw" => self.predicted_dp_eq7_mw,
            "dp_ratio" => self.dp_ratio,
            "tau_eff_s" => self.tau_eff_s,
            "peak_dp_mw" => self.peak_dp_mw,
            "response_time_s" => self.response_time_s,
            "speed_min_rpm" => self.speed_min_rpm,
            "speed_max_rpm" => self.speed_max_rpm,
            "speed_margin_use_steady" => self.speed_margin_use_steady,
            "speed_margin_use_transient" => self.speed_margin_use_transient,
            "speed_settling_s" => self.speed_settling_s,
            "energy_delivered_mj" => self.energy_delivered_mj,
            "energy_rotor_mj" => self.energy_rotor_mj,
            "energy_hydraulic_mj" => self.energy_hydraulic_mj,
            "oscillation_hz" => self.oscillation_hz,
            "damping_ratio" => self.damping_ratio,
            "rocof_initial_hz_per_s" => self.rocof_initial_hz_per_s,
            "rocof_500ms_hz_per_s" => self.rocof_500ms_hz_per_s,
            "rocof_1s_hz_per_s" => self.rocof_1s_hz_per_s,
            "nadir_hz" => self.nadir_hz,
            "nadir_time_s" => self.nadir_time_s,
            "zenith_hz" => self.zenith_hz,
            "zenith_time_s" => self.zenith_time_s,
            "share_of_step" => self.share_of_step,
            _ => return None,
        })
    }

    /// Names of all metrics, in `scores.json` order.
    pub const METRICS: [&'static str; 26] = [
        "rocof_hz_per_s",
        "mean_dp_mw",
        "predicted_dp_mw",
        "predicted_dp_eq7_mw",
        "dp_ratio",
        "tau_eff_s",
        "peak_dp_mw",
        "response_time_s",
        "speed_min_rpm",
        "speed_max_rpm",
        "speed_margin_use_steady",
        "speed_margin_use_transient",
        "speed_settling_s",
        "energy_delivered_mj",
        "energy_rotor_mj",
        "energy_hydraulic_mj",
        "oscillation_hz",
        "damping_ratio",
        "rocof_initial_hz_per_s",
        "rocof_500ms_hz_per_s",
        "rocof_1s_hz_per_s",
        "nadir_hz",
        "nadir_time_s",
        "zenith_hz",
        "zenith_time_s",
        "share_of_step",
    ];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_metric_is_addressable_and_null_serialises_as_null() {
        let w = WindowScore::empty(&Window { kind: WindowKind::Ramp, start_s: 1.0, end_s: 2.0 });
        for m in WindowScore::METRICS {
            assert_eq!(w.metric(m), Some(None), "{m}");
        }
        let json = serde_json::to_string(&w).unwrap();
        assert!(json.contains("\"tau_eff_s\":null"));
        assert!(!json.contains("notes"));
    }
}
