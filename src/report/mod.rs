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
use crate::results::SuiteRun;
use std::path::{Path, PathBuf};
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
    let staged = StagedDir::new(out)?;
    let suite_plot = (formats.png || formats.html).then(|| plot::SuitePlot::new(run));
    let provenance = formats.html.then(|| html::Provenance::of(run));
    let mut canvas = Vec::new();
    for case in &run.cases {
        // A case folder only holds case files: none for `--format json`.
        if !(formats.csv || formats.png || formats.html) {
            continue;
        }
        let dir = staged.subdir(Path::new(&case.score.id))?;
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
                write_atomic(&path, &png::render_on(&chart, &mut canvas).map_err(|e| render_error(&path, &e))?)?;
            }
            if let Some(prov) = &provenance {
                let page = dir.join(PAGE_FILE);
                let svg = svg::render(&chart).map_err(|e| render_error(&page, &e))?;
                write_atomic(&page, html::case_page(run, case, &svg, prov).as_bytes())?;
            }
        }
    }
    if let Some(sp) = suite_plot {
        let lin = plot::Chart::Linearity(sp.clone());
        let tau = plot::Chart::TauEff(sp);
        if formats.png {
            for (chart, name) in [(&lin, LINEARITY_PNG), (&tau, TAU_PNG)] {
                let path = staged.path().join(name);
                write_atomic(&path, &png::render_on(chart, &mut canvas).map_err(|e| render_error(&path, &e))?)?;
            }
        }
        if let Some(prov) = &provenance {
            let page = staged.path().join(PAGE_FILE);
            let lin_svg = svg::render(&lin).map_err(|e| render_error(&page, &e))?;
            let tau_svg = svg::render(&tau).map_err(|e| render_error(&page, &e))?;
            write_atomic(&page, html::index_page(run, &lin_svg, &tau_svg, prov).as_bytes())?;
        }
    }
    write_atomic(&staged.path().join(SCORES_FILE), json::to_string(&run.scorecard).as_bytes())?;
    staged.commit()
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
