//! The scorecard: the `scores.json` contract of shared/design/architecture.md.
//!
//! Field order is the serialisation order, so the same scores give byte-identical JSON. Every
//! metric is an `Option<f64>`: `null` when it does not apply or the data cannot support it.

use crate::flags::CaseFlags;
use crate::verdict::Verdict;
use crate::window::{Window, WindowKind};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ToolInfo {
    pub name: String,
    pub version: String,
}

/// Scores of one run (`run` over a suite, or `score` over one trace).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CaseScore {
    pub id: String,
    pub unit: String,
    pub profile: String,
    pub pass: bool,
    pub windows: Vec<WindowScore>,
    /// Windows left unscored (|RoCoF| below the minimum scored RoCoF), with the reason: no
    /// metrics, no verdicts. Absent when every window is scored, and in older scores.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub not_scored: Vec<UnscoredWindow>,
    pub verdicts: Vec<Verdict>,
    /// The pre-event reference ΔP is measured from (absent in older scores).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pre_event: Option<PreEvent>,
    /// Limiter activity and limit violations over the whole case (absent in older scores).
    #[serde(default)]
    pub flags: CaseFlags,
    /// For a measured or imported trace (`score`): where it came from and what the data-quality
    /// checks found. Absent for simulated cases.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data_quality: Option<DataQuality>,
    /// What the inputs left to defaults that describe one plant (a unit file without
    /// `[waterway]` runs Frades 2's), in words; absent when there is nothing to say.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// The verdict family that gave `verdicts`, when not the paper's (absent: `paper`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub family: Option<crate::families::FamilyOutcome>,
}

/// Where the pre-event reference was taken: the mean over `[start_s, end_s]`, which ends one
/// onset window before the event's onset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PreEvent {
    pub start_s: f64,
    pub end_s: f64,
    /// Where the frequency starts to move, going back from the first scored window.
    pub onset_s: f64,
    pub power_mw: f64,
}

/// A window that was not scored, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct UnscoredWindow {
    pub kind: WindowKind,
    pub start_s: f64,
    pub end_s: f64,
    /// Least-squares slope of the frequency over the window; `null` where it has too few samples.
    pub rocof_hz_per_s: Option<f64>,
    pub reason: String,
}

/// The data-quality record of an imported trace. Fatal findings never get here: they stop the
/// command with exit 2 and a message naming the file and line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct QualityCheck {
    pub check: String,
    pub status: QualityStatus,
    pub detail: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum QualityStatus {
    Pass,
    Warn,
}

/// A frequency ramp found by [`crate::detect::detect_events`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DetectedEvent {
    pub start_s: f64,
    pub end_s: f64,
    /// Slope of the piecewise-linear fit over the ramp.
    pub rocof_fit_hz_per_s: f64,
    /// Largest sliding-window RoCoF (centred 250 ms / 500 ms least-squares windows, widened to
    /// three samples on a record coarser than 8 samples/s) inside the ramp, signed; `null` where
    /// the ramp is too short or too near the trace's ends.
    pub rocof_250ms_hz_per_s: Option<f64>,
    pub rocof_500ms_hz_per_s: Option<f64>,
}

/// Declares the per-window metrics once: the `WindowScore` fields (in scores.json order), their
/// names, labels and units for reports, and lookup by name. A new metric is one line here and the
/// function in `window.rs` that computes it (`check` needs its rule too; a test says so).
macro_rules! window_metrics {
    ($( $(#[$doc:meta])* $name:ident: $label:literal, $unit:literal; )*) => {
        /// Metrics of one scoring window.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
        pub struct WindowScore {
            pub kind: WindowKind,
            pub start_s: f64,
            pub end_s: f64,
            $( $(#[$doc])* #[serde(default)] pub $name: Option<f64>, )*
            /// Why a metric is null, in words.
            #[serde(default, skip_serializing_if = "Vec::is_empty")]
            pub notes: Vec<String>,
        }

        impl WindowScore {
            pub fn empty(w: &Window) -> Self {
                Self { kind: w.kind, start_s: w.start_s, end_s: w.end_s, $( $name: None, )* notes: Vec::new() }
            }

            /// A metric by its `scores.json` name, for verdicts, reports and baseline comparison.
            pub fn metric(&self, name: &str) -> Option<Option<f64>> {
                match name {
                    $( stringify!($name) => Some(self.$name), )*
                    _ => None,
                }
            }

            /// Names of all metrics, in `scores.json` order.
            pub const METRICS: &'static [&'static str] = &[ $( stringify!($name), )* ];

            /// Every metric with the label and unit a report shows for it, in `scores.json` order.
            pub const INFO: &'static [MetricInfo] =
                &[ $( MetricInfo { name: stringify!($name), label: $label, unit: $unit }, )* ];
        }
    };
}

/// How a report names a metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricInfo {
    pub name: &'static str,
    pub label: &'static str,
    /// Unit symbol; "—" for a ratio.
    pub unit: &'static str,
}

impl MetricInfo {
    pub fn of(name: &str) -> Option<&'static MetricInfo> {
        WindowScore::INFO.iter().find(|m| m.name == name)
    }
}

window_metrics! {
    /// Least-squares slope of the frequency over a ramp window; the secant after a load step.
    rocof_hz_per_s: "RoCoF", "Hz/s";
    mean_dp_mw: "mean ΔP", "MW";
    predicted_dp_mw: "predicted ΔP, τ·RoCoF/f₀·P (eq. 5)", "MW";
    predicted_dp_eq7_mw: "predicted ΔP, kinetic energy (eq. 7)", "MW";
    dp_ratio: "mean ΔP / predicted ΔP", "—";
    tau_eff_s: "effective τ", "s";
    peak_dp_mw: "peak ΔP", "MW";
    response_time_s: "response time (90 % of prediction)", "s";
    speed_min_rpm: "lowest rotor speed", "rpm";
    speed_max_rpm: "highest rotor speed", "rpm";
    speed_margin_use_steady: "steady speed-margin use", "—";
    speed_margin_use_transient: "transient speed-margin use", "—";
    /// From window start until the speed is back within ±0.5 rpm of its pre-event value for
    /// good, s (model-spec §13 "time for ν to return").
    speed_settling_s: "speed settling time", "s";
    /// Converters: energy drawn from (or put into) the store from the window's start to the end
    /// of the trace, over the energy between the pre-event state of charge and the limit in that
    /// direction; ≥ 1 reached the limit (the twin of speed_margin_use_transient).
    #[serde(skip_serializing_if = "Option::is_none")]
    energy_margin_use: "energy-margin use (store)", "—";
    /// Converters: lowest state of charge over the same span, fraction of the capacity.
    #[serde(skip_serializing_if = "Option::is_none")]
    soc_min: "lowest state of charge", "—";
    /// Converters: highest state of charge over the same span.
    #[serde(skip_serializing_if = "Option::is_none")]
    soc_max: "highest state of charge", "—";
    energy_delivered_mj: "energy delivered", "MJ";
    energy_rotor_mj: "energy from the rotor", "MJ";
    energy_hydraulic_mj: "energy from the hydraulics", "MJ";
    oscillation_hz: "power oscillation frequency", "Hz";
    damping_ratio: "damping ratio", "—";
    /// Load steps: slope of the frequency over the first 50 ms after the step.
    rocof_initial_hz_per_s: "initial RoCoF (first 50 ms)", "Hz/s";
    /// Load steps: (f(t_s + 0.5 s) − f_pre) / 0.5 s.
    rocof_500ms_hz_per_s: "mean RoCoF over 0.5 s", "Hz/s";
    /// Load steps: (f(t_s + 1 s) − f_pre) / 1 s.
    rocof_1s_hz_per_s: "mean RoCoF over 1 s", "Hz/s";
    /// Load increase: lowest frequency after the step, and when (trace time).
    nadir_hz: "frequency nadir", "Hz";
    nadir_time_s: "time of the nadir", "s";
    /// Load loss: highest frequency after the step, and when (trace time).
    zenith_hz: "frequency zenith", "Hz";
    zenith_time_s: "time of the zenith", "s";
    /// Load steps: the unit's mean ΔP over the window as a fraction of the load step.
    share_of_step: "share of the load step", "—";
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
        assert_eq!(WindowScore::INFO.len(), WindowScore::METRICS.len());
        assert!(WindowScore::INFO.iter().all(|m| !m.label.is_empty() && !m.unit.is_empty()));
        let json = serde_json::to_string(&w).unwrap();
        assert!(json.contains("\"tau_eff_s\":null"));
        assert!(!json.contains("notes"));
    }
}
