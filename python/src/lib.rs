//! `inertia_score._native`: the Python package's native module, a thin PyO3 layer over the Rust
//! core's public functions (`app`, `runner`, `check`, `report`). Every error is the core's own
//! error, raised as `InertiaScoreError` with the text the command prints after `error:` on exit 2.
//!
//! Here: argument conversion, the in-process command line ([`cli_main`]), columns of a host's
//! table written as CSV bytes for the core's CSV reader, and traces handed to numpy without a
//! copy. Not here: any scoring, simulation or message of its own beyond argument types (those
//! live in the core), nor the Python-side classes and input handling (`inertia_score/*.py`).

use inertia_metrics::regression::Tolerances;
use inertia_metrics::Scorecard;
use inertia_score::app::{self, NoProgress};
use inertia_score::cli::{Command, PhasorArgs, PhasorClass, ReportFormat, ScoreArgs, VerdictFamily};
use inertia_score::config::Limits;
use inertia_score::error::Error;
use inertia_score::results::SuiteRun;
use inertia_score::{check, report, runner};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

pyo3::create_exception!(
    _native,
    InertiaScoreError,
    pyo3::exceptions::PyException,
    "Bad input or any other error: the message the command prints on exit 2 (file, key or line, reason)."
);

fn raise(e: &Error) -> PyErr {
    InertiaScoreError::new_err(e.to_string())
}

fn usage(msg: String) -> PyErr {
    raise(&Error::Usage(msg))
}

/// Runs `f` under the work limits asked for (`--max-steps`, `--max-memory-mb`), then restores
/// the limits in force before. The limits are process-wide, as in the binary.
fn with_limits<T>(max_steps: Option<u64>, max_memory_mb: Option<u64>, f: impl FnOnce() -> T) -> T {
    if max_steps.is_none() && max_memory_mb.is_none() {
        return f();
    }
    let before = Limits::current();
    let mut asked = Limits::from_flags(max_steps, max_memory_mb);
    if max_steps.is_none() {
        asked.max_steps = before.max_steps;
    }
    if max_memory_mb.is_none() {
        asked.max_memory_bytes = before.max_memory_bytes;
    }
    asked.set();
    let out = f();
    before.set();
    out
}

fn limit(name: &str, v: Option<u64>) -> PyResult<Option<u64>> {
    match v {
        Some(0) => Err(usage(format!("{name}: must be at least 1"))),
        other => Ok(other),
    }
}

/// `--format` values (`json`, `csv`, `png`, `html`) as report flags; an empty list means all.
fn report_formats(formats: &[String]) -> PyResult<report::Formats> {
    use clap::ValueEnum as _;
    let parsed = formats
        .iter()
        .map(|f| {
            ReportFormat::from_str(f, true)
                .map_err(|_| usage(format!("--format: `{f}` is not one of json, csv, png, html")))
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok(app::formats(&parsed))
}

/// What a scored run gives Python: scores.json's text and the summary matrix (HTML).
fn card_of(run: &SuiteRun) -> (String, String) {
    (report::json::to_string(&run.scorecard), report::html::summary_matrix(run))
}

/// Writes the report folder of a run when one was asked for.
fn write_reports(run: &SuiteRun, out: Option<&Path>, formats: report::Formats) -> Result<(), Error> {
    if let Some(out) = out {
        report::write_run(run, out, formats)?;
    }
    Ok(())
}

/// The command line in process: `argv` as `sys.argv` (the first is the program name); returns
/// the exit code. The `inertia-score` command of the wheel.
#[pyfunction]
fn cli_main(py: Python<'_>, argv: Vec<OsString>) -> u8 {
    py.detach(|| app::main_with_args(argv, &mut std::io::stdout(), &mut std::io::stderr()))
}

/// The paper's predictions as the JSON of `predict --json`.
#[pyfunction]
#[pyo3(signature = (tau_m_s, rated_mw, rocof_hz_per_s, window_s, omega1, nominal_hz))]
fn predict(
    tau_m_s: f64,
    rated_mw: f64,
    rocof_hz_per_s: f64,
    window_s: f64,
    omega1: Option<f64>,
    nominal_hz: f64,
) -> PyResult<String> {
    let cmd = Command::Predict {
        tau_m: tau_m_s,
        rated_mw,
        rocof: rocof_hz_per_s,
        window: window_s,
        omega1,
        nominal_hz,
        json: true,
    };
    let outcome = app::execute(cmd, &NoProgress).map_err(|e| raise(&e))?;
    String::from_utf8(outcome.stdout).map_err(|e| usage(e.to_string()))
}

/// `run`: every case of a suite; the report folder only when `out` is given.
#[pyfunction]
#[pyo3(signature = (suite, out, formats, max_steps=None, max_memory_mb=None))]
fn run(
    py: Python<'_>,
    suite: PathBuf,
    out: Option<PathBuf>,
    formats: Vec<String>,
    max_steps: Option<u64>,
    max_memory_mb: Option<u64>,
) -> PyResult<(String, String)> {
    let formats = report_formats(&formats)?;
    let (steps, mem) = (limit("--max-steps", max_steps)?, limit("--max-memory-mb", max_memory_mb)?);
    py.detach(|| {
        with_limits(steps, mem, || {
            if let Some(out) = &out {
                report::write::check_report_target(out, report::SCORES_FILE)?;
            }
            let run = runner::run_suite(&suite)?;
            write_reports(&run, out.as_deref(), formats)?;
            Ok(card_of(&run))
        })
    })
    .map_err(|e: Error| raise(&e))
}

/// `simulate`: one unit on one profile; the trace's columns, named, as numpy arrays that take
/// over the Rust vectors (no copy).
#[pyfunction]
#[pyo3(signature = (unit, profile, step_s, max_steps=None, max_memory_mb=None))]
fn simulate(
    py: Python<'_>,
    unit: PathBuf,
    profile: PathBuf,
    step_s: f64,
    max_steps: Option<u64>,
    max_memory_mb: Option<u64>,
) -> PyResult<Vec<(String, Bound<'_, PyArray1<f64>>)>> {
    let (steps, mem) = (limit("--max-steps", max_steps)?, limit("--max-memory-mb", max_memory_mb)?);
    let trace = py
        .detach(|| {
            with_limits(steps, mem, || {
                app::check_step_flag(step_s)?;
                runner::simulate_files(&unit, &profile, step_s).map(|(_, _, trace)| trace)
            })
        })
        .map_err(|e| raise(&e))?;
    Ok(trace.into_columns().into_iter().map(|(name, values)| (name, PyArray1::from_vec(py, values))).collect())
}

/// How a trace is read and scored: `score`'s flags.
struct ScoreFlags {
    unit: PathBuf,
    profile: Option<PathBuf>,
    columns: Option<String>,
    units: Option<String>,
    separator: Option<String>,
    decimal_comma: bool,
    secondary: bool,
    min_rocof: Option<f64>,
    min_rocof_pu: Option<f64>,
    required_tau: Option<f64>,
    three_phase: Option<String>,
    rate: Option<f64>,
    class: PhasorClass,
    verdicts: Option<VerdictFamily>,
    resample: Option<String>,
    span: Option<String>,
    power_sign: Option<String>,
}

/// `--verdicts FAMILY` by its name on the command line.
fn verdict_family(name: Option<&str>) -> PyResult<Option<VerdictFamily>> {
    let Some(name) = name else { return Ok(None) };
    Ok(Some(match name {
        "paper" => VerdictFamily::Paper,
        "rte-gfm-envelope" => VerdictFamily::RteGfmEnvelope,
        "ffr" => VerdictFamily::Ffr,
        "withstand" => VerdictFamily::Withstand,
        other => {
            return Err(usage(format!(
                "--verdicts: `{other}` is not a verdict family (paper, rte-gfm-envelope, ffr, withstand)"
            )))
        }
    }))
}

impl ScoreFlags {
    fn args(self, trace: PathBuf, out: Option<PathBuf>) -> ScoreArgs {
        ScoreArgs {
            trace,
            unit: self.unit,
            profile: self.profile,
            out,
            format: Vec::new(),
            columns: self.columns,
            units: self.units,
            separator: self.separator,
            decimal_comma: self.decimal_comma,
            secondary: self.secondary,
            min_rocof: self.min_rocof,
            min_rocof_pu: self.min_rocof_pu,
            required_tau: self.required_tau,
            phasor: PhasorArgs { three_phase: self.three_phase, rate: self.rate, class: self.class },
            resample: self.resample,
            span: self.span,
            power_sign: self.power_sign,
            verdicts: self.verdicts,
        }
    }
}

fn phasor_class(class: &str) -> PyResult<PhasorClass> {
    match class {
        "P" | "p" => Ok(PhasorClass::P),
        "M" | "m" => Ok(PhasorClass::M),
        other => Err(usage(format!("--class: `{other}` is not P or M"))),
    }
}

/// Scores with `score`'s checks of its flags, then `read` (a file, or bytes in memory).
fn score_with(
    py: Python<'_>,
    args: &ScoreArgs,
    formats: report::Formats,
    limits: (Option<u64>, Option<u64>),
    read: impl FnOnce(&runner::ScoreRequest) -> Result<SuiteRun, Error> + Send,
) -> PyResult<(String, String)> {
    py.detach(|| {
        with_limits(limits.0, limits.1, || {
            if let Some(out) = &args.out {
                report::write::check_report_target(out, report::SCORES_FILE)?;
            }
            let req = app::score_request(args)?;
            let run = read(&req)?;
            write_reports(&run, args.out.as_deref(), formats)?;
            Ok(card_of(&run))
        })
    })
    .map_err(|e: Error| raise(&e))
}

/// `score --trace FILE`: a CSV or COMTRADE recording.
#[pyfunction]
#[pyo3(signature = (trace, unit, profile=None, out=None, formats=Vec::new(), columns=None, units=None,
    separator=None, decimal_comma=false, secondary=false, min_rocof=None, min_rocof_pu=None, required_tau=None,
    three_phase=None, rate=None, phasor_class="P", max_steps=None, max_memory_mb=None, verdicts=None, resample=None,
    span=None, power_sign=None))]
fn score_file(
    py: Python<'_>,
    trace: PathBuf,
    unit: PathBuf,
    profile: Option<PathBuf>,
    out: Option<PathBuf>,
    formats: Vec<String>,
    columns: Option<String>,
    units: Option<String>,
    separator: Option<String>,
    decimal_comma: bool,
    secondary: bool,
    min_rocof: Option<f64>,
    min_rocof_pu: Option<f64>,
    required_tau: Option<f64>,
    three_phase: Option<String>,
    rate: Option<f64>,
    phasor_class: &str,
    max_steps: Option<u64>,
    max_memory_mb: Option<u64>,
    verdicts: Option<String>,
    resample: Option<String>,
    span: Option<String>,
    power_sign: Option<String>,
) -> PyResult<(String, String)> {
    let flags = ScoreFlags {
        unit,
        profile,
        columns,
        units,
        separator,
        decimal_comma,
        secondary,
        min_rocof,
        min_rocof_pu,
        required_tau,
        three_phase,
        rate,
        class: self::phasor_class(phasor_class)?,
        verdicts: verdict_family(verdicts.as_deref())?,
        resample,
        span,
        power_sign,
    };
    let formats = report_formats(&formats)?;
    let limits = (limit("--max-steps", max_steps)?, limit("--max-memory-mb", max_memory_mb)?);
    score_with(py, &flags.args(trace, out), formats, limits, runner::score_recording)
}

/// One column of a host's table: numbers (a float64 numpy array) or text cells.
enum Column<'py> {
    Numbers(PyReadonlyArray1<'py, f64>),
    Text(Vec<String>),
}

/// A table's columns as CSV bytes, as a CSV file of the same values would hold them: the header
/// through the csv writer (quoted where needed), numbers in shortest round-trip form (so they
/// read back to the same doubles), text cells quoted where needed. NaN and infinities are
/// written as `NaN`, `inf`, `-inf`: the reader refuses them as it refuses them in a file.
fn table_csv(columns: &[(String, Column<'_>)]) -> PyResult<Vec<u8>> {
    let Some((_, first)) = columns.first() else {
        return Err(usage("the table has no columns".to_owned()));
    };
    let len = |c: &Column<'_>| match c {
        Column::Numbers(a) => a.as_array().len(),
        Column::Text(t) => t.len(),
    };
    let rows = len(first);
    if let Some((name, c)) = columns.iter().find(|(_, c)| len(c) != rows) {
        return Err(usage(format!("column `{name}` has {} values, the first column has {rows}", len(c))));
    }
    let views: Vec<_> = columns
        .iter()
        .map(|(_, c)| match c {
            Column::Numbers(a) => Ok(Some(a.as_array())),
            Column::Text(_) => Ok(None),
        })
        .collect::<PyResult<_>>()?;
    let mut w = csv::WriterBuilder::new().from_writer(Vec::with_capacity(rows * columns.len() * 20));
    let bad = |e: csv::Error| usage(format!("cannot write the table as CSV: {e}"));
    w.write_record(columns.iter().map(|(n, _)| n.as_str())).map_err(bad)?;
    let mut num = ryu::Buffer::new();
    let mut cells: Vec<String> = vec![String::new(); columns.len()];
    for i in 0..rows {
        for (k, (_, c)) in columns.iter().enumerate() {
            cells[k].clear();
            match (c, &views[k]) {
                (_, Some(view)) => cells[k].push_str(num.format(view[i])),
                (Column::Text(t), None) => cells[k].push_str(&t[i]),
                (Column::Numbers(_), None) => unreachable!("a number column has a view"),
            }
        }
        w.write_record(&cells).map_err(bad)?;
    }
    w.into_inner().map_err(|e| usage(format!("cannot write the table as CSV: {}", e.error())))
}

/// `score` on a table in memory (a DataFrame's or a `Trace`'s columns, in order): written as CSV
/// and read by the same reader as a file named `name`, so it scores exactly as that file.
#[pyfunction]
#[pyo3(signature = (name, columns, unit, profile=None, out=None, formats=Vec::new(), column_map=None,
    units=None, min_rocof=None, min_rocof_pu=None, required_tau=None, verdicts=None, resample=None, span=None,
    power_sign=None))]
fn score_table(
    py: Python<'_>,
    name: PathBuf,
    columns: Vec<(String, Bound<'_, PyAny>)>,
    unit: PathBuf,
    profile: Option<PathBuf>,
    out: Option<PathBuf>,
    formats: Vec<String>,
    column_map: Option<String>,
    units: Option<String>,
    min_rocof: Option<f64>,
    min_rocof_pu: Option<f64>,
    required_tau: Option<f64>,
    verdicts: Option<String>,
    resample: Option<String>,
    span: Option<String>,
    power_sign: Option<String>,
) -> PyResult<(String, String)> {
    let columns: Vec<(String, Column<'_>)> = columns
        .into_iter()
        .map(|(n, v)| {
            let col = match v.extract::<PyReadonlyArray1<'_, f64>>() {
                Ok(a) => Column::Numbers(a),
                Err(_) => Column::Text(
                    v.extract::<Vec<String>>()
                        .map_err(|_| usage(format!("column `{n}`: neither a float64 array nor a list of strings")))?,
                ),
            };
            Ok((n, col))
        })
        .collect::<PyResult<_>>()?;
    let bytes = table_csv(&columns)?;
    drop(columns);
    let flags = ScoreFlags {
        unit,
        profile,
        columns: column_map,
        units,
        separator: Some(",".to_owned()),
        decimal_comma: false,
        secondary: false,
        min_rocof,
        min_rocof_pu,
        required_tau,
        three_phase: None,
        rate: None,
        class: PhasorClass::P,
        verdicts: verdict_family(verdicts.as_deref())?,
        resample,
        span,
        power_sign,
    };
    let formats = report_formats(&formats)?;
    score_with(py, &flags.args(name, out), formats, (None, None), |req| runner::score_recording_csv(req, &bytes))
}

/// `validate`: the unit replayed under the recording's frequency and compared with it (and
/// calibrated with `fit`); validation.json's text, whether it validates, and the summary. The
/// report folder only when `out` is given.
#[pyfunction]
#[pyo3(signature = (unit, recording, columns=None, units=None, thresholds="field-test".to_owned(),
    fit=Vec::new(), out=None, formats=Vec::new(), step_s=None, min_rocof_pu=None, max_steps=None,
    max_memory_mb=None, power_sign=None))]
fn validate(
    py: Python<'_>,
    unit: PathBuf,
    recording: PathBuf,
    columns: Option<String>,
    units: Option<String>,
    thresholds: String,
    fit: Vec<String>,
    out: Option<PathBuf>,
    formats: Vec<String>,
    step_s: Option<f64>,
    min_rocof_pu: Option<f64>,
    max_steps: Option<u64>,
    max_memory_mb: Option<u64>,
    power_sign: Option<String>,
) -> PyResult<(String, bool, String)> {
    use inertia_score::validate as v;
    let formats = report_formats(&formats)?;
    let (steps, mem) = (limit("--max-steps", max_steps)?, limit("--max-memory-mb", max_memory_mb)?);
    let args = inertia_score::cli::ValidateArgs {
        unit,
        recording,
        columns,
        units,
        power_sign,
        thresholds,
        out: out.clone(),
        format: Vec::new(),
        fit,
        step: step_s,
        min_rocof_pu,
    };
    py.detach(|| {
        with_limits(steps, mem, || {
            if let Some(out) = &out {
                report::write::check_report_target(out, v::VALIDATION_FILE)?;
            }
            let req = app::validate_request(&args)?;
            let result = v::validate(&req)?;
            let dir = match &out {
                Some(out) => Some(v::render::write(&result, out, formats)?),
                None => None,
            };
            Ok((v::render::to_json(&result), result.pass, v::render::summary(&result, dir.as_deref())))
        })
    })
    .map_err(|e: Error| raise(&e))
}

/// A scorecard from a file, or from scores.json text held in memory (labelled `label`).
fn scorecard(path: Option<PathBuf>, text: Option<String>, label: &Path) -> Result<Scorecard, Error> {
    match (path, text) {
        (Some(p), _) => check::load_scorecard(&p),
        (None, Some(t)) => serde_json::from_str(&t).map_err(|e| Error::Parse {
            path: label.to_owned(),
            kind: "scorecard (scores.json)",
            message: e.to_string(),
        }),
        (None, None) => Err(Error::Usage(format!("{}: no scorecard given", label.display()))),
    }
}

/// `check`: (regressed, the terminal table, Markdown, JUnit XML).
#[pyfunction]
#[pyo3(signature = (baseline_path, baseline_text, new_path, new_text, tolerances=None))]
fn check_scores(
    baseline_path: Option<PathBuf>,
    baseline_text: Option<String>,
    new_path: Option<PathBuf>,
    new_text: Option<String>,
    tolerances: Option<PathBuf>,
) -> PyResult<(bool, String, String, String)> {
    let tol: Tolerances =
        tolerances.as_deref().map(check::load_tolerances).transpose().map_err(|e| raise(&e))?.unwrap_or_default();
    let base_label = baseline_path.clone().unwrap_or_else(|| PathBuf::from("<baseline Scorecard>"));
    let new_label = new_path.clone().unwrap_or_else(|| PathBuf::from("<new Scorecard>"));
    let base = scorecard(baseline_path, baseline_text, &base_label).map_err(|e| raise(&e))?;
    let new = scorecard(new_path, new_text, &new_label).map_err(|e| raise(&e))?;
    let result = inertia_metrics::regression::compare(&base, &new, &tol, &base_label, &new_label);
    Ok((
        result.regressed(),
        report::check::to_text(&result),
        report::check::to_markdown(&result),
        report::check::to_junit(&result),
    ))
}

/// A dict (as JSON text) as TOML text, for a unit or profile given as a dict.
#[pyfunction]
fn toml_of_json(json: &str) -> PyResult<String> {
    let value: serde_json::Value = serde_json::from_str(json).map_err(|e| usage(e.to_string()))?;
    let table = toml::Value::try_from(value).map_err(|e| usage(format!("not expressible as TOML: {e}")))?;
    toml::to_string(&table).map_err(|e| usage(format!("not expressible as TOML: {e}")))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InertiaScoreError", m.py().get_type::<InertiaScoreError>())?;
    m.add("__version__", runner::tool_info().version)?;
    m.add_function(wrap_pyfunction!(cli_main, m)?)?;
    m.add_function(wrap_pyfunction!(predict, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(score_file, m)?)?;
    m.add_function(wrap_pyfunction!(score_table, m)?)?;
    m.add_function(wrap_pyfunction!(check_scores, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(toml_of_json, m)?)?;
    Ok(())
}
