//! Reports: files written from scorecards and traces. Reports only read results; they compute
//! no metric.
//!
//! A report folder holds `scores.json` (always: it marks a complete report), then by
//! [`Formats`]: per case `<unit>/<profile>/trace.csv`, `response.png` and `index.html`; per
//! suite `linearity.png`, `tau-eff.png` and `index.html`. The charts are drawn once
//! ([`plot`]) for both the PNG files and the HTML pages' inline SVG.
//!
//! Every file is written through [`write`]: a report folder is staged beside its target and
//! swapped into place when complete ([`StagedDir`]), with a manifest of the files it holds, so an
//! interrupted run never leaves a half report that looks whole and a folder holding anything
//! the tool did not write is never replaced; single files go through [`write_file`].

pub mod check;
pub mod csv;
pub mod heatmap;
pub mod html;
pub mod json;
pub mod plot;
pub mod png;
pub mod predict;
pub mod summary;
pub mod svg;
pub mod write;

use crate::error::{Error, Result};
use crate::results::{CaseRun, SuiteRun};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
pub use write::{write_atomic, write_file, StagedDir, MANIFEST_FILE};

/// The scorecard, always written; the marker of a finished report folder of versions before
/// the manifest ([`MANIFEST_FILE`]).
pub const SCORES_FILE: &str = "scores.json";
/// Per case: the trace, the response chart and the case page.
pub const TRACE_FILE: &str = "trace.csv";
pub const RESPONSE_PNG: &str = "response.png";
pub const PAGE_FILE: &str = "index.html";
/// Per suite: the linearity and τ_eff charts (the suite page is [`PAGE_FILE`] at the top).
pub const LINEARITY_PNG: &str = "linearity.png";
pub const TAU_PNG: &str = "tau-eff.png";

/// Which files a report gets besides scores.json, which is always written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Formats {
    pub csv: bool,
    pub png: bool,
    pub html: bool,
}

impl Formats {
    pub const ALL: Self = Self { csv: true, png: true, html: true };
    pub const JSON_ONLY: Self = Self { csv: false, png: false, html: false };
}

fn render_error(path: &Path, e: &plot::PlotError) -> Error {
    Error::Write { path: path.to_owned(), source: std::io::Error::other(e.to_string()) }
}

/// Writes a run's report folder: into a staging folder, moved into place when every file is
/// written. On any error the staging folder is removed and an earlier report stays as it was.
pub fn write_run(run: &SuiteRun, out: &Path, formats: Formats) -> Result<PathBuf> {
    let mut writer = ReportWriter::new(out, formats)?;
    writer.cases(run, &run.cases)?;
    writer.finish(run)
}

/// A report folder written case by case: [`ReportWriter::case`] writes a case's folder (its
/// trace.csv, response.png and page) as soon as the case is scored, so its trace can be let go,
/// and [`ReportWriter::finish`] the suite's files and scores.json, then moves the staged folder
/// into place. The files are the same, byte for byte, as [`write_run`]'s of the finished run.
/// Dropped without `finish` (an error), the staging folder is removed and an earlier report
/// stays as it was.
pub struct ReportWriter {
    staged: StagedDir,
    formats: Formats,
    /// Where the run's results came from, taken from the run when its first page is written
    /// (the input files and settings are complete before any case runs).
    provenance: Option<html::Provenance>,
    /// The rasters the PNGs are drawn on, each reused from chart to chart: one per chart drawn
    /// at once (as many as the threads that render), not a fresh few megabytes for each.
    canvases: Mutex<Vec<Vec<u8>>>,
}

impl ReportWriter {
    /// Stages the report folder `out` (refused as [`StagedDir::new`] refuses).
    pub fn new(out: &Path, formats: Formats) -> Result<Self> {
        Ok(Self { staged: StagedDir::new(out)?, formats, provenance: None, canvases: Mutex::new(Vec::new()) })
    }

    fn provenance(&mut self, run: &SuiteRun) -> Option<&html::Provenance> {
        if self.formats.html && self.provenance.is_none() {
            self.provenance = Some(html::Provenance::of(run));
        }
        self.provenance.as_ref()
    }

    /// Writes the folder of one case of `run` (none for `--format json`).
    pub fn case(&mut self, run: &SuiteRun, case: &CaseRun) -> Result<()> {
        self.cases(run, std::slice::from_ref(case))
    }

    /// Writes the folders of `cases` of `run` (none for `--format json`), the cases drawn and
    /// written in parallel on the current rayon pool: each case's files are its own, so they
    /// are the same, byte for byte, on any number of threads. On errors, the first case's in
    /// the order given.
    pub fn cases(&mut self, run: &SuiteRun, cases: &[CaseRun]) -> Result<()> {
        use rayon::prelude::*;
        let formats = self.formats;
        // A case folder only holds case files: none for `--format json`.
        if !(formats.csv || formats.png || formats.html) {
            return Ok(());
        }
        self.provenance(run);
        let this = &*self;
        // Two ids that differ only in case are one folder on a case-insensitive file system
        // (macOS, Windows): such a batch is written one case after another, never the same
        // files from two threads at once.
        let folded: std::collections::HashSet<String> = cases.iter().map(|c| c.score.id.to_ascii_lowercase()).collect();
        if folded.len() < cases.len() {
            return cases.iter().try_for_each(|case| this.case_files(run, case));
        }
        let done: Vec<Result<()>> = cases.par_iter().map(|case| this.case_files(run, case)).collect();
        done.into_iter().collect()
    }

    /// A case's folder: its trace.csv, response.png and page, as the formats ask.
    fn case_files(&self, run: &SuiteRun, case: &CaseRun) -> Result<()> {
        let formats = self.formats;
        let dir = self.staged.subdir(Path::new(&case.score.id))?;
        if formats.csv {
            // The runner keeps a suite case's trace at `trace_interval_s` already; without one, a
            // long trace (a recording, a long run) is thinned to `csv::MAX_TRACE_CELLS` numbers.
            let stride = if run.trace_interval_s.is_some() { 1 } else { csv::trace_stride(&case.trace, None, None) };
            write_atomic(&dir.join(TRACE_FILE), &csv::to_bytes(&case.trace, stride))?;
        }
        if formats.png || formats.html {
            let path = dir.join(RESPONSE_PNG);
            let chart = plot::Chart::Case(Box::new(plot::CasePlot::new(case).map_err(|e| render_error(&path, &e))?));
            if formats.png {
                let png = self.png(&chart).map_err(|e| render_error(&path, &e))?;
                write_atomic(&path, &png)?;
            }
            if let Some(prov) = &self.provenance {
                let page = dir.join(PAGE_FILE);
                let svg = svg::render(&chart).map_err(|e| render_error(&page, &e))?;
                write_atomic(&page, html::case_page(run, case, &svg, prov).as_bytes())?;
            }
        }
        Ok(())
    }

    /// The chart as PNG bytes, drawn on a canvas of the writer's that no other thread is using.
    fn png(&self, chart: &plot::Chart) -> std::result::Result<Vec<u8>, plot::PlotError> {
        let lock = || self.canvases.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut canvas = lock().pop().unwrap_or_default();
        let png = png::render_on(chart, &mut canvas);
        lock().push(canvas);
        png
    }

    /// Writes the suite's charts and page and scores.json of the finished `run`, whose cases have
    /// each been written by [`ReportWriter::case`] (their traces are not read again), and moves
    /// the folder into place.
    pub fn finish(mut self, run: &SuiteRun) -> Result<PathBuf> {
        write::check_inputs_outside(self.staged.target(), run.inputs.iter().map(|i| i.path.as_path()))?;
        let formats = self.formats;
        if formats.png || formats.html {
            let sp = plot::SuitePlot::new(run);
            let lin = plot::Chart::Linearity(sp.clone());
            let tau = plot::Chart::TauEff(sp);
            if formats.png {
                for (chart, name) in [(&lin, LINEARITY_PNG), (&tau, TAU_PNG)] {
                    let path = self.staged.path().join(name);
                    let png = self.png(chart).map_err(|e| render_error(&path, &e))?;
                    write_atomic(&path, &png)?;
                }
            }
            let page = self.staged.path().join(PAGE_FILE);
            if let Some(prov) = self.provenance(run) {
                let lin_svg = svg::render(&lin).map_err(|e| render_error(&page, &e))?;
                let tau_svg = svg::render(&tau).map_err(|e| render_error(&page, &e))?;
                write_atomic(&page, html::index_page(run, &lin_svg, &tau_svg, prov).as_bytes())?;
            }
        }
        write_atomic(&self.staged.path().join(SCORES_FILE), json::to_string(&run.scorecard).as_bytes())?;
        self.staged.commit()
    }
}

/// A non-finite number written as text: `NaN`, `inf` or `Infinity` followed by a unit (` MW`, ` Hz`,
/// ` s`, …) or standing alone in an HTML element or a JSON string, not a word of prose such as
/// "channel `p` is NaN at line 9" describing the input. The check behind "no NaN or infinity
/// reaches a report": the fuzzer and the reproducer tests scan every report file with it.
pub fn non_finite_number(text: &str) -> Option<String> {
    const WORDS: [&str; 5] = ["NaN", "nan", "inf", "Infinity", "infinity"];
    const UNITS: [&str; 9] = [" MW", " Hz", " s", " rpm", " pu", " %", " MJ", " Hz/s", " rad/s"];
    for w in WORDS {
        for (i, _) in text.match_indices(w) {
            let before = text[..i].chars().next_back();
            let after = &text[i + w.len()..];
            let word_start = !before.is_some_and(char::is_alphanumeric);
            let word_end = !after.chars().next().is_some_and(char::is_alphanumeric);
            if !(word_start && word_end) {
                continue;
            }
            let unit = UNITS
                .iter()
                .any(|u| after.starts_with(u) && !after[u.len()..].chars().next().is_some_and(char::is_alphanumeric));
            let alone =
                matches!(before, Some('>' | '"' | '-' | '−')) && matches!(after.chars().next(), Some('<' | '"'));
            if unit || alone {
                return Some(text[i.saturating_sub(40)..(i + w.len() + 10).min(text.len())].to_owned());
            }
        }
    }
    None
}
