//! The commands behind the CLI. Each returns what to print and the exit status; none prints, so
//! the binary stays a thin shell and the commands are testable as functions.

use crate::cli::{Command, ReportFormat};
use crate::error::{Error, Result};
use crate::report;
use crate::runner::{self, SuiteRun};
use inertia_metrics::predict::{predict, PredictionInput};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Exit status of a command that ran (errors are always 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Done; every verdict passed.
    Pass = 0,
    /// Scored, and some verdict failed.
    Fail = 1,
}

/// What a command produced.
#[derive(Debug)]
pub struct Outcome {
    pub stdout: Vec<u8>,
    pub status: Status,
}

impl Outcome {
    fn text(s: String, status: Status) -> Self {
        Self { stdout: s.into_bytes(), status }
    }
}

/// Runs a parsed command.
pub fn execute(cmd: Command) -> Result<Outcome> {
    match cmd {
        Command::Predict { tau_m, rated_mw, rocof, window, omega1, nominal_hz, json } => {
            predict_cmd(tau_m, rated_mw, rocof, window, omega1, nominal_hz, json)
        }
        Command::Simulate { unit, profile, out, step } => simulate_cmd(&unit, &profile, out.as_deref(), step),
        Command::Run { suite, out, format } => run_cmd(&suite, out, ReportFormat::selection(&format)),
    }
}

fn predict_cmd(
    tau_m: f64,
    rated_mw: f64,
    rocof: f64,
    window: f64,
    omega1: Option<f64>,
    nominal_hz: f64,
    json: bool,
) -> Result<Outcome> {
    if !(nominal_hz.is_finite() && nominal_hz > 0.0) {
        return Err(Error::Usage(format!("--nominal-hz: must be a positive number, got {nominal_hz}")));
    }
    let input = PredictionInput {
        tau_m_s: tau_m,
        rated_mw,
        rocof_hz_per_s: rocof,
        window_s: window,
        omega1_rad_per_s: omega1.unwrap_or(2.0 * std::f64::consts::PI * nominal_hz),
        nominal_hz,
    };
    let p = predict(&input).map_err(|e| Error::Usage(format!("--{}: {}", e.field.replace('_', "-"), e.reason)))?;
    if json {
        let doc = serde_json::json!({ "input": input, "prediction": p });
        let mut s = serde_json::to_string_pretty(&doc).expect("finite numbers");
        s.push('\n');
        return Ok(Outcome::text(s, Status::Pass));
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "τ_m {} s, {} MW, RoCoF {} Hz/s for {} s, ω₁ {} rad/s, f₀ {} Hz",
        input.tau_m_s,
        input.rated_mw,
        input.rocof_hz_per_s.abs(),
        input.window_s,
        input.omega1_rad_per_s,
        input.nominal_hz
    );
    let _ = writeln!(
        s,
        "  eq. (7), rising frequency   ΔP = {:7.1} MW  ({:4.1} %)",
        p.eq7_rising_mw,
        100.0 * p.eq7_rising_fraction
    );
    let _ = writeln!(
        s,
        "  eq. (7), falling frequency  ΔP = {:7.1} MW  ({:4.1} %)",
        p.eq7_falling_mw,
        100.0 * p.eq7_falling_fraction
    );
    let _ = writeln!(
        s,
        "  eq. (5), linearised         ΔP = {:7.1} MW  ({:4.1} %)",
        p.linearised_mw,
        100.0 * p.linearised_fraction
    );
    Ok(Outcome::text(s, Status::Pass))
}

fn simulate_cmd(unit: &Path, profile: &Path, out: Option<&Path>, step: f64) -> Result<Outcome> {
    if !(step.is_finite() && step > 0.0 && step <= crate::config::SolverSection::MAX_STEP_S) {
        return Err(Error::Usage(format!(
            "--step: must be in (0, {}] s, got {step}",
            crate::config::SolverSection::MAX_STEP_S
        )));
    }
    let (_, _, trace) = runner::simulate_files(unit, profile, step)?;
    let bytes = report::csv::to_bytes(&trace);
    match out {
        Some(path) => {
            report::write_atomic(path, &bytes)?;
            Ok(Outcome::text(format!("wrote {} ({} samples)\n", path.display(), trace.len()), Status::Pass))
        }
        None => Ok(Outcome { stdout: bytes, status: Status::Pass }),
    }
}

fn run_cmd(suite: &Path, out: Option<PathBuf>, formats: report::Formats) -> Result<Outcome> {
    let run = runner::run_suite(suite)?;
    let out = out.unwrap_or_else(|| Path::new("reports").join(&run.id));
    let written = report::write_run(&run, &out, formats)?;
    let mut s = summary(&run);
    let _ = writeln!(s, "reports: {}", written.display());
    let status = if run.scorecard.pass { Status::Pass } else { Status::Fail };
    Ok(Outcome::text(s, status))
}

/// Writes every report file of a run (scores.json, traces, plots, HTML), atomically as a folder.
pub fn write_reports(run: &SuiteRun, out: &Path) -> Result<PathBuf> {
    report::write_run(run, out, report::Formats::ALL)
}

fn fmt_opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "—".to_owned(), |x| format!("{x:.prec$}"))
}

/// A terminal table: one row per window, then the suite verdict.
pub fn summary(run: &SuiteRun) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "suite {} — {}", run.id, run.title);
    let _ = writeln!(
        s,
        "{:<44} {:>9} {:>10} {:>10} {:>7} {:>7} {:>8}  verdict",
        "case [window]", "RoCoF", "mean ΔP", "τ·RoCoF", "ratio", "τ_eff", "t_resp"
    );
    for c in &run.scorecard.cases {
        for (i, w) in c.windows.iter().enumerate() {
            let ok = c.verdicts.iter().filter(|v| v.window == Some(i)).all(|v| v.pass);
            let _ = writeln!(
                s,
                "{:<44} {:>9} {:>10} {:>10} {:>7} {:>7} {:>8}  {}",
                format!("{} [{:.1}–{:.1} s]", c.id, w.start_s, w.end_s),
                fmt_opt(w.rocof_hz_per_s, 3),
                fmt_opt(w.mean_dp_mw, 2),
                fmt_opt(w.predicted_dp_mw, 2),
                fmt_opt(w.dp_ratio, 3),
                fmt_opt(w.tau_eff_s, 2),
                fmt_opt(w.response_time_s, 3),
                if ok { "pass" } else { "FAIL" }
            );
        }
    }
    let failed = run.scorecard.cases.iter().filter(|c| !c.pass).count();
    let _ = writeln!(
        s,
        "{} of {} cases pass{}",
        run.scorecard.cases.len() - failed,
        run.scorecard.cases.len(),
        if failed == 0 { String::new() } else { format!("; {failed} fail") }
    );
    s
}
