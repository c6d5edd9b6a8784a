//! Suite files: which units run which profiles, with which solver settings and thresholds.
//! Paths inside a suite are relative to the suite file. Ranges of the numbers are in
//! `bounds.rs`; the work a case asks for (steps, memory) is checked by the runner against
//! `limits.rs` once the unit and the profile are known.

use super::bounds as b;
use super::{check, read_toml, Checker};
use crate::error::{num, Result};
use inertia_metrics::Thresholds;
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    pub id: String,
    pub title: String,
    #[serde(default)]
    pub solver: SolverSection,
    #[serde(default)]
    pub report: ReportSection,
    pub case: Vec<CaseSpec>,
    #[serde(default)]
    pub thresholds: Thresholds,
    /// Per-metric tolerances of `check` against a baseline (defaults in
    /// `inertia_metrics::regression::RULES`).
    #[serde(default)]
    #[schemars(schema_with = "crate::schema::tolerances")]
    pub tolerances: inertia_metrics::regression::Tolerances,
    /// The verdict family and its settings (`paper` when absent).
    #[serde(default)]
    pub verdicts: inertia_metrics::VerdictsSection,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSection {
    /// The fixed integration step, s (model-spec §11: 1 ms): RK4, or an Adams step where its
    /// error estimate is below 1e-12.
    pub step_s: f64,
}

impl Default for SolverSection {
    fn default() -> Self {
        Self { step_s: 1e-3 }
    }
}

impl SolverSection {
    /// Largest step accepted: 10 ms (model-spec §11: ≤ 5 ms is accurate, 10 ms still converges).
    pub const MAX_STEP_S: f64 = b::STEP.max;
    /// Smallest step accepted: 1 µs (and the step count is bounded by `--max-steps`).
    pub const MIN_STEP_S: f64 = b::STEP.min;

    /// The one rule for an integration step, wherever it comes from (`[solver] step_s`,
    /// `--step`): in [`Self::MIN_STEP_S`], [`Self::MAX_STEP_S`]] s. `Err` is the reason, for the
    /// caller to key.
    pub fn check_step(step_s: f64) -> std::result::Result<(), String> {
        if b::STEP.holds(step_s) {
            Ok(())
        } else {
            Err(b::STEP.reason(step_s))
        }
    }
}

/// Why a trace interval `interval_s` (within its bounds) does not fit the step `step_s`: shorter
/// than it, or not a whole number of steps. `None` when it fits.
fn interval_off_the_steps(interval_s: f64, step_s: f64) -> Option<String> {
    if interval_s < step_s {
        Some(format!("must be at least the step {} s, got {}", num(step_s), num(interval_s)))
    } else if ((interval_s / step_s).round() * step_s - interval_s).abs() > 1e-9 * interval_s {
        Some(format!("{} s is not a whole number of {} s steps", num(interval_s), num(step_s)))
    } else {
        None
    }
}

/// The rule of `[report] trace_interval_s` for an interval given elsewhere (`simulate
/// --interval`) with a valid step: within its bounds and a whole number of steps.
pub fn check_trace_interval(interval_s: f64, step_s: f64) -> std::result::Result<(), String> {
    if !b::TRACE_INTERVAL.holds(interval_s) {
        return Err(b::TRACE_INTERVAL.reason(interval_s));
    }
    interval_off_the_steps(interval_s, step_s).map_or(Ok(()), Err)
}

/// Why a τ the unit must show (`required_tau_s`, `score --required-tau`) cannot be used:
/// `None` when it is in the range of [`b::REQUIRED_TAU`]. (A unit may declare τ = 0, K_d = 0:
/// a suite requiring 0 would leave a fixed-speed case without any verdict.)
pub fn required_tau_problem(tau_s: f64) -> Option<String> {
    (!b::REQUIRED_TAU.holds(tau_s)).then(|| b::REQUIRED_TAU.reason(tau_s))
}

/// What goes into the report folder.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ReportSection {
    /// Interval of the rows of each trace.csv, s; every integration step when absent. The
    /// metrics and plots always use the full-resolution trace.
    pub trace_interval_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    pub unit: PathBuf,
    pub profiles: Vec<PathBuf>,
    /// τ the unit must show, when the suite requires one other than its declaration.
    pub required_tau_s: Option<f64>,
}

impl SuiteFile {
    pub fn load(path: &Path) -> Result<Self> {
        let suite: Self = read_toml(path, "suite")?;
        check(path, "suite", suite.problems())?;
        Ok(suite)
    }

    pub fn problems(&self) -> Vec<crate::error::Problem> {
        let mut c = Checker::default();
        c.id("id", &self.id);
        let h = self.solver.step_s;
        let h_ok = c.bounded(&b::STEP, h);
        if let Some(i) = self.report.trace_interval_s {
            if c.bounded(&b::TRACE_INTERVAL, i) && h_ok {
                if let Some(reason) = interval_off_the_steps(i, h) {
                    c.push("report.trace_interval_s", reason);
                }
            }
        }
        if self.case.is_empty() {
            c.push("case", "a suite needs at least one [[case]]");
        }
        for (i, case) in self.case.iter().enumerate() {
            if case.profiles.is_empty() {
                c.push(format!("case[{i}].profiles"), "lists no profile");
            }
            if let Some(t) = case.required_tau_s {
                c.bounded_as(&format!("case[{i}].required_tau_s"), &b::REQUIRED_TAU, t);
            }
        }
        let t = &self.thresholds;
        for (bound, v) in [
            (&b::RESPONSE_TIME, t.response_time_s),
            (&b::DP_RATIO_MIN, t.dp_ratio_min),
            (&b::DP_RATIO_MAX, t.dp_ratio_max),
            (&b::MARGIN_USE, t.speed_margin_use_transient),
            (&b::VIOLATIONS, t.speed_limit_violations),
        ] {
            if let Some(v) = v {
                c.bounded(bound, v);
            }
        }
        // The metrics crate's own rules (an inverted band, …) on what is in range.
        for (key, reason) in self.thresholds.problems() {
            let key = format!("thresholds.{key}");
            if !c.has(&key) {
                c.push(key, reason);
            }
        }
        for (key, reason) in self.tolerances.problems() {
            c.push(format!("tolerances.{key}"), reason);
        }
        for (key, reason) in self.verdicts.problems() {
            c.push(format!("verdicts.{key}"), reason);
        }
        c.problems
    }
}
