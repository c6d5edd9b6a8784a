//! Results of a run: what the runner produces and every report writer reads.
//!
//! A neutral home between the two: the runner (simulation and scoring) writes these types,
//! `report/` renders them, and neither depends on the other. Nothing here computes or writes.

use inertia_metrics::{CaseScore, Scorecard, Thresholds, Trace, UnitDeclaration};
use std::path::PathBuf;

/// One scored case: the scores, the trace they came from, and what a report needs to say where
/// they came from.
pub struct CaseRun {
    pub score: CaseScore,
    /// What the reports draw: for a suite run, the samples at the suite's `trace_interval_s`
    /// (the runner thins the trace once the case is scored; the metrics saw every sample); for a
    /// measured trace, every sample.
    pub trace: Trace,
    pub declaration: UnitDeclaration,
    pub unit_name: String,
    pub unit_path: PathBuf,
    /// The profile file, or `None` for a measured trace scored without one.
    pub profile_path: Option<PathBuf>,
    pub profile_source: String,
    /// The trace file, for a measured trace.
    pub trace_path: Option<PathBuf>,
    pub natural_frequency_hz: Option<f64>,
}

/// An input file of a run as it was loaded: the SHA-256 of the bytes parsed, so the result can be
/// reproduced from the same files and a report never re-reads a file to hash it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputFile {
    /// `suite`, `unit`, `profile` or `trace`.
    pub role: &'static str,
    pub path: PathBuf,
    /// Lower-case hex.
    pub sha256: String,
}

/// The results of one run (`run` over a suite, or `score` over a trace): what every report
/// writer reads.
pub struct SuiteRun {
    pub id: String,
    pub title: String,
    /// The suite file, when the run came from one.
    pub suite_path: Option<PathBuf>,
    /// Integration step, for simulated runs.
    pub step_s: Option<f64>,
    /// Interval of the rows kept in each case's trace and written to trace.csv (`None`: every
    /// sample). Metrics use the full trace.
    pub trace_interval_s: Option<f64>,
    pub thresholds: Thresholds,
    pub scorecard: Scorecard,
    pub cases: Vec<CaseRun>,
    /// Every file the run read, each once, in the order it was first read.
    pub inputs: Vec<InputFile>,
}

impl SuiteRun {
    /// Adds an input file unless that path is already listed.
    pub fn add_input(inputs: &mut Vec<InputFile>, role: &'static str, path: &std::path::Path, sha256: &str) {
        if inputs.iter().all(|f| f.path != path) {
            inputs.push(InputFile { role, path: path.to_owned(), sha256: sha256.to_owned() });
        }
    }
}
