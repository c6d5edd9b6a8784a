//! The error limits a validation is judged by: the two bundled tables of RTE's DyCoV (a
//! simulated reference, and a field test), or a TOML file with DyCoV's own key names. Also the
//! exclusion zones after discontinuities and the τ_eff tolerance. Loading and checking only;
//! the errors themselves are computed in `windows.rs`.

use crate::error::{num, Error, Problem, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The three errors of one window, pu of rated power.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorLimits {
    /// Maximum error MXE = max |sim − meas|.
    pub mxe: f64,
    /// Mean error ME = |mean(sim − meas)|.
    pub me: f64,
    /// Mean absolute error MAE = mean |sim − meas|.
    pub mae: f64,
}

/// A threshold table: limits per window kind, exclusion zones, and the τ_eff rule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdTable {
    /// `simulation`, `field-test`, or the file's path.
    pub name: String,
    pub before: ErrorLimits,
    pub during: ErrorLimits,
    pub after: ErrorLimits,
    /// Excluded after the start of an event and after each kink inside it, s (DyCoV's
    /// `t_faultQS_excl`: the transient at fault insertion).
    pub exclusion_after_start_s: f64,
    /// Excluded after the end of an event, s (DyCoV's `t_clearQS_excl`: at fault clearing).
    pub exclusion_after_end_s: f64,
    /// τ_eff of model and recording also agree when they differ by at most this share of the
    /// recording's τ_eff (0: only the confidence intervals decide).
    pub tau_tolerance_pu: f64,
    /// Confidence level of the τ_eff intervals.
    pub confidence: f64,
}

// X-Val: dynawo/dyn-grid-compliance-verification src/dycov/configuration/defaultConfig.ini
// ([GridCode] t_faultQS_excl = 0.020, t_clearQS_excl = 0.060; IEC 61400-27-2 caps them at
// 140 ms and 500 ms).
const FAULT_EXCL_S: f64 = 0.020;
const CLEAR_EXCL_S: f64 = 0.060;
/// IEC 61400-27-2's caps on the exclusion zones, s.
const MAX_FAULT_EXCL_S: f64 = 0.140;
const MAX_CLEAR_EXCL_S: f64 = 0.500;

impl ThresholdTable {
    /// The reference is a simulation: DyCoV's `thr_P_*` (active power, pu of S_n).
    pub fn simulation() -> Self {
        // X-Val: dynawo/dyn-grid-compliance-verification src/dycov/configuration/defaultConfig.ini
        // thr_P_mxe_before = 0.05, thr_P_me_before = 0.02, thr_P_mae_before = 0.03,
        // thr_P_mxe_during = 0.08, thr_P_me_during = 0.05, thr_P_mae_during = 0.07,
        // thr_P_mxe_after = 0.05, thr_P_me_after = 0.02, thr_P_mae_after = 0.03
        Self {
            name: "simulation".into(),
            before: ErrorLimits { mxe: 0.05, me: 0.02, mae: 0.03 },
            during: ErrorLimits { mxe: 0.08, me: 0.05, mae: 0.07 },
            after: ErrorLimits { mxe: 0.05, me: 0.02, mae: 0.03 },
            exclusion_after_start_s: FAULT_EXCL_S,
            exclusion_after_end_s: CLEAR_EXCL_S,
            tau_tolerance_pu: 0.0,
            confidence: DEFAULT_CONFIDENCE,
        }
    }

    /// The reference is a field test: DyCoV's `thr_FT_P_*`.
    pub fn field_test() -> Self {
        // X-Val: dynawo/dyn-grid-compliance-verification src/dycov/configuration/defaultConfig.ini
        // thr_FT_P_mxe_before = 0.08, thr_FT_P_me_before = 0.04, thr_FT_P_mae_before = 0.07,
        // thr_FT_P_mxe_during = 0.10, thr_FT_P_me_during = 0.05, thr_FT_P_mae_during = 0.08,
        // thr_FT_P_mxe_after = 0.08, thr_FT_P_me_after = 0.04, thr_FT_P_mae_after = 0.07
        Self {
            name: "field-test".into(),
            before: ErrorLimits { mxe: 0.08, me: 0.04, mae: 0.07 },
            during: ErrorLimits { mxe: 0.10, me: 0.05, mae: 0.08 },
            after: ErrorLimits { mxe: 0.08, me: 0.04, mae: 0.07 },
            ..Self::simulation()
        }
    }

    /// `simulation`, `field-test` or a TOML file.
    pub fn from_arg(arg: &str) -> Result<Self> {
        match arg {
            "simulation" => Ok(Self::simulation()),
            "field-test" => Ok(Self::field_test()),
            path => Self::load(Path::new(path)),
        }
    }

    /// A threshold file: DyCoV's key names for active power (`thr_P_mxe_before`, … all nine
    /// required), optionally `t_faultQS_excl`, `t_clearQS_excl`, `tau_tolerance_pu`, `confidence`.
    pub fn load(path: &Path) -> Result<Self> {
        let f: ThresholdFile = crate::config::read_toml(path, "thresholds")?;
        let mut problems = Vec::new();
        let mut limit = |key: &str, v: f64| {
            if !(v.is_finite() && v > 0.0 && v <= 10.0) {
                problems.push(Problem::new(key, format!("must be in (0, 10] pu of rated power, got {}", num(v))));
            }
            v
        };
        let before = ErrorLimits {
            mxe: limit("thr_P_mxe_before", f.thr_p_mxe_before),
            me: limit("thr_P_me_before", f.thr_p_me_before),
            mae: limit("thr_P_mae_before", f.thr_p_mae_before),
        };
        let during = ErrorLimits {
            mxe: limit("thr_P_mxe_during", f.thr_p_mxe_during),
            me: limit("thr_P_me_during", f.thr_p_me_during),
            mae: limit("thr_P_mae_during", f.thr_p_mae_during),
        };
        let after = ErrorLimits {
            mxe: limit("thr_P_mxe_after", f.thr_p_mxe_after),
            me: limit("thr_P_me_after", f.thr_p_me_after),
            mae: limit("thr_P_mae_after", f.thr_p_mae_after),
        };
        let fault = f.t_fault_qs_excl.unwrap_or(FAULT_EXCL_S);
        if !(0.0..=MAX_FAULT_EXCL_S).contains(&fault) {
            problems.push(Problem::new(
                "t_faultQS_excl",
                format!("must be in [0, 0.14] s (IEC 61400-27-2's limit), got {}", num(fault)),
            ));
        }
        let clear = f.t_clear_qs_excl.unwrap_or(CLEAR_EXCL_S);
        if !(0.0..=MAX_CLEAR_EXCL_S).contains(&clear) {
            problems.push(Problem::new(
                "t_clearQS_excl",
                format!("must be in [0, 0.5] s (IEC 61400-27-2's limit), got {}", num(clear)),
            ));
        }
        let tol = f.tau_tolerance_pu.unwrap_or(0.0);
        if !(0.0..=1.0).contains(&tol) {
            problems.push(Problem::new("tau_tolerance_pu", format!("must be in [0, 1], got {}", num(tol))));
        }
        let confidence = f.confidence.unwrap_or(DEFAULT_CONFIDENCE);
        if !(0.5..1.0).contains(&confidence) {
            problems.push(Problem::new("confidence", format!("must be in [0.5, 1), got {}", num(confidence))));
        }
        if !problems.is_empty() {
            return Err(Error::Invalid { path: path.to_owned(), kind: "thresholds", problems });
        }
        Ok(Self {
            name: path.display().to_string(),
            before,
            during,
            after,
            exclusion_after_start_s: fault,
            exclusion_after_end_s: clear,
            tau_tolerance_pu: tol,
            confidence,
        })
    }
}

/// Confidence level of the τ_eff intervals by default.
pub const DEFAULT_CONFIDENCE: f64 = 0.95;

/// A threshold file as written (DyCoV's names).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThresholdFile {
    #[serde(rename = "thr_P_mxe_before")]
    thr_p_mxe_before: f64,
    #[serde(rename = "thr_P_me_before")]
    thr_p_me_before: f64,
    #[serde(rename = "thr_P_mae_before")]
    thr_p_mae_before: f64,
    #[serde(rename = "thr_P_mxe_during")]
    thr_p_mxe_during: f64,
    #[serde(rename = "thr_P_me_during")]
    thr_p_me_during: f64,
    #[serde(rename = "thr_P_mae_during")]
    thr_p_mae_during: f64,
    #[serde(rename = "thr_P_mxe_after")]
    thr_p_mxe_after: f64,
    #[serde(rename = "thr_P_me_after")]
    thr_p_me_after: f64,
    #[serde(rename = "thr_P_mae_after")]
    thr_p_mae_after: f64,
    #[serde(rename = "t_faultQS_excl")]
    t_fault_qs_excl: Option<f64>,
    #[serde(rename = "t_clearQS_excl")]
    t_clear_qs_excl: Option<f64>,
    tau_tolerance_pu: Option<f64>,
    confidence: Option<f64>,
}
