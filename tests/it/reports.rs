//! The report folder as a user gets it: HTML pages that agree with scores.json, reference
//! nothing outside themselves, escape what input files say, and are never left half written;
//! `--format` choosing the files; PNG charts that decode; and a real browser rendering the page.
// The report's own file names, lower case by construction.
#![allow(clippy::case_sensitive_file_extension_comparisons)]

use crate::common::{bin, root};
use inertia_metrics::window::{windows_from_deviation, SpeedBands};
use inertia_metrics::{Scorecard, Thresholds, Trace, UnitDeclaration, Verdict};
use inertia_score::report::{self, Formats};
use inertia_score::results::{CaseRun, SuiteRun};
use inertia_score::runner::{score_trace, tool_info};
use scraper::{ElementRef, Html, Selector};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn bundled_suite() -> PathBuf {
    root().join("test-profiles/suites/frades2-paper.toml")
}

fn sel(s: &str) -> Selector {
    Selector::parse(s).expect("a valid selector")
}

/// Every file under `dir` whose name ends with `ext`, sorted.
fn files_with(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with(ext) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn all_files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    files_with(dir, "")
        .into_iter()
        .map(|p| (p.strip_prefix(dir).unwrap().to_owned(), std::fs::read(&p).unwrap()))
        .collect()
}

/// Entries of `dir` that are staging or backup folders of a report.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".partial-") || n.contains(".old-"))
        .collect()
}

/// Runs the bundled suite into `out`. Its exit code is 1 (it scores the DFIM's known failing
/// windows) exactly when its scores.json says the suite fails.
fn run_bundled(out: &Path, args: &[&str]) {
    let code = bin().arg("run").arg(bundled_suite()).arg("--out").arg(out).args(args).output().unwrap().status.code();
    let card: Value = serde_json::from_slice(&std::fs::read(out.join("scores.json")).unwrap()).unwrap();
    let expected = i32::from(!card["pass"].as_bool().unwrap());
    assert_eq!(code, Some(expected), "run's exit code follows the suite verdict");
}

/// Runs the bundled suite into a fresh folder; returns (tempdir guard, report folder).
fn bundled_report(args: &[&str]) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    run_bundled(&out, args);
    (tmp, out)
}

fn json_num(v: &Value) -> Option<f64> {
    v.as_f64()
}

/// The `data-value` of a cell: the exact number, or `None` for `null`.
fn data_value(cell: ElementRef<'_>) -> Option<f64> {
    let s = cell.value().attr("data-value").expect("a number cell carries data-value");
    if s == "null" {
        None
    } else {
        Some(s.parse().expect("data-value is a number or null"))
    }
}

/// The number a cell shows, parsed back (unit suffix and sign marks stripped).
fn shown_value(cell: ElementRef<'_>) -> Option<f64> {
    let text: String = cell.text().collect();
    let first = text.split_whitespace().next()?;
    first.trim_start_matches('+').replace('−', "-").parse().ok()
}

fn assert_shown_matches(cell: ElementRef<'_>, exact: Option<f64>, what: &str) {
    match exact {
        None => assert_eq!(cell.text().collect::<String>().trim(), "—", "{what}: null shows as a dash"),
        Some(x) => {
            let shown = shown_value(cell).unwrap_or_else(|| panic!("{what}: shows no number"));
            // Four significant digits: within half a unit of the fourth digit.
            assert!((shown - x).abs() <= 5e-4 * x.abs().max(1e-12), "{what}: shows {shown} for {x}");
        }
    }
}

/// Checks a page's verdict table row by row against the verdicts scores.json holds for it.
fn assert_verdict_table(doc: &Html, expected: &[(String, Verdict)], page: &Path) {
    assert_verdict_rows(doc, "table#verdicts tr.verdict", expected, page);
}

fn assert_verdict_rows(doc: &Html, selector: &str, expected: &[(String, Verdict)], page: &Path) {
    let rows: Vec<_> = doc.select(&sel(selector)).collect();
    assert_eq!(rows.len(), expected.len(), "{}: one row per verdict", page.display());
    for (row, (case, v)) in rows.iter().zip(expected) {
        let what = format!("{} {case} {} window {:?}", page.display(), v.metric, v.window);
        let attr = |a: &str| row.value().attr(a).unwrap_or_default().to_owned();
        assert_eq!(attr("data-case"), *case, "{what}");
        assert_eq!(attr("data-metric"), v.metric, "{what}");
        assert_eq!(attr("data-window"), v.window.map_or_else(String::new, |w| w.to_string()), "{what}");
        assert_eq!(attr("data-pass"), v.pass.to_string(), "{what}");
        let cell = |c: &str| row.select(&sel(&format!("td.{c}"))).next().unwrap_or_else(|| panic!("{what}: no {c}"));
        assert_eq!(data_value(cell("value")), v.value, "{what}: value");
        assert_eq!(data_value(cell("limit")), Some(v.limit), "{what}: limit");
        assert_eq!(data_value(cell("margin")), v.margin(), "{what}: margin");
        assert_shown_matches(cell("value"), v.value, &format!("{what}: value"));
        assert_shown_matches(cell("limit"), Some(v.limit), &format!("{what}: limit"));
        assert_shown_matches(cell("margin"), v.margin(), &format!("{what}: margin"));
        let badge: String = cell("badge").text().collect();
        assert!(badge.contains(if v.pass { "PASS" } else { "FAIL" }), "{what}: badge {badge}");
    }
}

#[test]
fn html_verdict_and_metric_tables_hold_the_numbers_of_scores_json() {
    let (_tmp, out) = bundled_report(&[]);
    let card: Scorecard = serde_json::from_slice(&std::fs::read(out.join("scores.json")).unwrap()).unwrap();
    let raw: Value = serde_json::from_slice(&std::fs::read(out.join("scores.json")).unwrap()).unwrap();

    let index = out.join("index.html");
    let doc = Html::parse_document(&std::fs::read_to_string(&index).unwrap());
    let all: Vec<(String, Verdict)> =
        card.cases.iter().flat_map(|c| c.verdicts.iter().map(|v| (c.id.clone(), v.clone()))).collect();
    assert!(!all.is_empty());
    assert_verdict_table(&doc, &all, &index);
    // The failing checks come first, in their own table, and only those.
    let failing: Vec<(String, Verdict)> = all.iter().filter(|(_, v)| !v.pass).cloned().collect();
    assert_eq!(failing.is_empty(), card.pass);
    assert_verdict_rows(&doc, "table#failing tr.verdict", &failing, &index);
    let banner: String = doc.select(&sel("#suite-verdict")).next().unwrap().text().collect();
    assert!(banner.contains(if card.pass { "PASS" } else { "FAIL" }), "{banner}");
    let case_rows: Vec<_> = doc.select(&sel("table#cases tbody tr")).collect();
    assert_eq!(case_rows.len(), card.cases.len());
    for (row, c) in case_rows.iter().zip(&card.cases) {
        assert_eq!(row.value().attr("data-case"), Some(c.id.as_str()));
        assert_eq!(row.value().attr("data-pass"), Some(c.pass.to_string().as_str()));
    }

    // Key metrics on the suite page, every metric on each case page, against the raw JSON.
    let key_rows: Vec<_> = doc.select(&sel("table#key-metrics tbody tr")).collect();
    assert_eq!(key_rows.len(), card.cases.iter().map(|c| c.windows.len()).sum::<usize>());
    let mut k = 0;
    for (ci, c) in card.cases.iter().enumerate() {
        for wi in 0..c.windows.len() {
            let cells: Vec<_> = key_rows[k].select(&sel("td[data-value]")).collect();
            for (cell, m) in cells.iter().zip(report::html::KEY_METRICS) {
                let expected = json_num(&raw["cases"][ci]["windows"][wi][m]);
                assert_eq!(data_value(*cell), expected, "{} window {wi} {m}", c.id);
                assert_shown_matches(*cell, expected, &format!("{} window {wi} {m}", c.id));
            }
            k += 1;
        }

        let page = out.join(&c.id).join("index.html");
        let doc = Html::parse_document(&std::fs::read_to_string(&page).unwrap());
        let mine: Vec<(String, Verdict)> = c.verdicts.iter().map(|v| (c.id.clone(), v.clone())).collect();
        assert_verdict_table(&doc, &mine, &page);
        for m in inertia_metrics::WindowScore::METRICS {
            let row = doc
                .select(&sel(&format!("table#metric-table tr[data-metric=\"{m}\"]")))
                .next()
                .unwrap_or_else(|| panic!("{}: no row for {m}", page.display()));
            let cells: Vec<_> = row.select(&sel("td[data-value]")).collect();
            assert_eq!(cells.len(), c.windows.len());
            for (wi, cell) in cells.iter().enumerate() {
                let expected = json_num(&raw["cases"][ci]["windows"][wi][m]);
                assert_eq!(data_value(*cell), expected, "{} window {wi} {m}", c.id);
                assert_shown_matches(*cell, expected, &format!("{} window {wi} {m}", c.id));
            }
        }
    }
    // One page per case and one for the suite, nothing else.
    assert_eq!(files_with(&out, ".html").len(), card.cases.len() + 1);
}

/// Every link in `page` is a `#` anchor or a relative link to an HTML page of the same report.
fn assert_self_contained(page: &Path, report: &Path) {
    let text = std::fs::read_to_string(page).unwrap();
    let lower = text.to_lowercase();
    for bad in ["http://", "https://", "url(", "@import", "<script", "<link", "<iframe", "<object", "<embed", "<img"] {
        assert!(!lower.contains(bad), "{}: contains `{bad}`", page.display());
    }
    let doc = Html::parse_document(&text);
    let mut links = 0;
    for el in doc.root_element().descendants().filter_map(ElementRef::wrap) {
        for (name, value) in el.value().attrs() {
            let name = name.to_lowercase();
            assert!(
                !matches!(name.as_str(), "src" | "srcset" | "action" | "poster" | "data" | "xlink:href" | "formaction"),
                "{}: <{}> has `{name}`",
                page.display(),
                el.value().name()
            );
            if name == "href" {
                links += 1;
                if value.starts_with('#') {
                    continue;
                }
                assert!(
                    !value.contains(':') && !value.starts_with('/') && !value.contains('\\'),
                    "{}: href `{value}` leaves the report",
                    page.display()
                );
                let target = page.parent().unwrap().join(value);
                let target =
                    target.canonicalize().unwrap_or_else(|_| panic!("{}: dead link `{value}`", page.display()));
                assert!(
                    target.starts_with(report.canonicalize().unwrap()),
                    "{}: `{value}` leaves the report",
                    page.display()
                );
                assert!(value.ends_with(".html"), "{}: `{value}` is not a page", page.display());
            }
        }
    }
    assert!(links > 0, "{}: a page links to its neighbours", page.display());
}

#[test]
fn html_pages_reference_nothing_outside_the_report() {
    let (_tmp, out) = bundled_report(&["--format", "html"]);
    let pages = files_with(&out, ".html");
    assert!(pages.len() >= 2);
    for page in &pages {
        assert_self_contained(page, &out);
    }
}

/// A copy of the bundled suite with one case, whose unit name and profile source are hostile.
fn hostile_suite(dir: &Path) -> PathBuf {
    for sub in ["units", "profiles", "suites"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    let unit = std::fs::read_to_string(root().join("test-profiles/units/frades2-fixed-speed.toml")).unwrap();
    let unit = unit.replace(
        "name = \"Frades 2, one unit as a fixed-speed synchronous machine, turbine mode\"",
        "name = \"<script>alert(1)</script>\"",
    );
    assert!(unit.contains("<script>"), "the fixture found the name line");
    std::fs::write(dir.join("units/u.toml"), unit).unwrap();
    let profile = std::fs::read_to_string(root().join("test-profiles/profiles/rocof-1hz-1s.toml")).unwrap();
    let mut lines: Vec<String> = profile.lines().map(str::to_owned).collect();
    let at = lines.iter().position(|l| l.starts_with("source = ")).expect("the profile has a source line");
    r#"source = "<img src=x onerror=alert(2)> & \"quotes\"""#.clone_into(&mut lines[at]);
    std::fs::write(dir.join("profiles/p.toml"), lines.join("\n") + "\n").unwrap();
    let suite = "id = \"hostile\"\ntitle = \"<b>bold</b> title\"\n\n[[case]]\nunit = \"../units/u.toml\"\nprofiles = [\"../profiles/p.toml\"]\n";
    std::fs::write(dir.join("suites/s.toml"), suite).unwrap();
    dir.join("suites/s.toml")
}

#[test]
fn script_in_a_unit_name_appears_escaped_never_as_markup() {
    let tmp = tempfile::tempdir().unwrap();
    let suite = hostile_suite(tmp.path());
    let out = tmp.path().join("report");
    bin().arg("run").arg(&suite).arg("--out").arg(&out).assert().code(0);
    let pages = files_with(&out, ".html");
    assert_eq!(pages.len(), 2);
    for page in &pages {
        let raw = std::fs::read_to_string(page).unwrap();
        assert!(!raw.contains("<script"), "{}: an unescaped script tag", page.display());
        assert!(!raw.contains("<img"), "{}: an unescaped img tag", page.display());
        assert!(!raw.contains("<b>bold"), "{}: unescaped markup from the suite title", page.display());
        let doc = Html::parse_document(&raw);
        for tag in ["script", "img", "b"] {
            assert_eq!(doc.select(&sel(tag)).count(), 0, "{}: a <{tag}> element", page.display());
        }
        let text: String = doc.root_element().text().collect();
        assert!(text.contains("<b>bold</b> title"), "{}: the title reads as written", page.display());
        assert!(text.contains("<script>alert(1)</script>"), "{}: the name reads as written", page.display());
        assert_self_contained(page, &out);
    }
    let case_page = std::fs::read_to_string(out.join("frades2-fixed-speed/rocof-1hz-1s/index.html")).unwrap();
    let text: String = Html::parse_document(&case_page).root_element().text().collect();
    assert!(text.contains("<img src=x onerror=alert(2)> & \"quotes\""), "the profile source reads as written");
}

#[test]
fn format_selects_the_files_and_scores_json_is_always_written() {
    let names = |out: &Path| -> Vec<String> {
        let mut v: Vec<String> = all_files(out)
            .into_iter()
            .map(|(p, _)| p.to_string_lossy().into_owned())
            .filter(|p| p != report::MANIFEST_FILE)
            .collect();
        v.sort();
        v
    };
    let (_a, out) = bundled_report(&["--format", "json"]);
    assert_eq!(names(&out), ["scores.json"]);
    let cases =
        serde_json::from_slice::<Scorecard>(&std::fs::read(out.join("scores.json")).unwrap()).unwrap().cases.len();
    let (_b, out) = bundled_report(&["--format", "png"]);
    let n = names(&out);
    assert!(n.contains(&"linearity.png".to_owned()) && n.contains(&"tau-eff.png".to_owned()), "{n:?}");
    assert_eq!(n.iter().filter(|f| f.ends_with("response.png")).count(), cases, "{n:?}");
    assert_eq!(n.len(), 2 + cases + 1, "{n:?}");
    let (_c, out) = bundled_report(&["--format", "csv,html"]);
    let n = names(&out);
    assert_eq!(n.iter().filter(|f| f.ends_with(".csv")).count(), cases, "{n:?}");
    assert_eq!(n.iter().filter(|f| f.ends_with(".html")).count(), cases + 1, "{n:?}");
    assert!(!n.iter().any(|f| f.ends_with(".png")), "{n:?}");
    // Repeated flags add up.
    let (_d, out) = bundled_report(&["--format", "csv", "--format", "png"]);
    let n = names(&out);
    assert!(n.iter().any(|f| f.ends_with(".csv")) && n.iter().any(|f| f.ends_with(".png")), "{n:?}");
    assert!(!n.iter().any(|f| f.ends_with(".html")), "{n:?}");

    let tmp = tempfile::tempdir().unwrap();
    let assert = bin()
        .arg("run")
        .arg(bundled_suite())
        .arg("--out")
        .arg(tmp.path().join("r"))
        .args(["--format", "pdf"])
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
    assert!(stderr.contains("pdf") && stderr.contains("html"), "{stderr}");
    assert!(!tmp.path().join("r").exists());
}

#[test]
fn reports_are_deterministic_and_every_png_decodes() {
    let (_a, out_a) = bundled_report(&[]);
    let tmp = tempfile::tempdir().unwrap();
    let out_b = tmp.path().join("report");
    // Same inputs, other folder: byte-identical files (no timestamps, no absolute output paths).
    run_bundled(&out_b, &[]);
    let a = all_files(&out_a);
    let b = all_files(&out_b);
    assert_eq!(a.len(), b.len());
    for ((pa, ba), (pb, bb)) in a.iter().zip(&b) {
        assert_eq!(pa, pb);
        assert!(ba == bb, "{} differs between two runs", pa.display());
    }
    for png_path in files_with(&out_a, ".png") {
        let (w, h, rgb) = decode_png(&png_path);
        assert!(w >= 1000 && h >= 300, "{}: {w}×{h}", png_path.display());
        assert!(non_white_fraction(&rgb) > 0.02, "{}: blank", png_path.display());
    }
}

fn decode_png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let px = buf[..info.buffer_size()].chunks(channels).map(|c| [c[0], c[1 % channels], c[2 % channels]]).collect();
    (info.width, info.height, px)
}

fn non_white_fraction(px: &[[u8; 3]]) -> f64 {
    px.iter().filter(|p| p.iter().any(|&c| c < 240)).count() as f64 / px.len() as f64
}

#[test]
fn a_failing_case_leaves_the_previous_report_intact_and_no_staging_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    run_bundled(&out, &[]);
    let before = all_files(&out);

    // A suite whose second case names a missing profile: exit 2 after the first case ran.
    let suite = tmp.path().join("broken.toml");
    let units = root().join("test-profiles/units/frades2-fixed-speed.toml");
    let good = root().join("test-profiles/profiles/rocof-1hz-1s.toml");
    std::fs::write(
        &suite,
        format!(
            "id = \"frades2-paper\"\ntitle = \"t\"\n[[case]]\nunit = {:?}\nprofiles = [{:?}, \"missing.toml\"]\n",
            units.display().to_string(),
            good.display().to_string()
        ),
    )
    .unwrap();
    let assert = bin().arg("run").arg(&suite).arg("--out").arg(&out).assert().code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
    assert!(stderr.contains("missing.toml"), "{stderr}");
    assert!(all_files(&out) == before, "the earlier report changed");
    assert_eq!(leftovers(tmp.path()), Vec::<String>::new());
}

#[test]
fn an_unwritable_target_fails_with_exit_2_and_leaves_nothing_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let assert = bin().arg("run").arg(bundled_suite()).arg("--out").arg(file.join("report")).assert().code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
    assert!(stderr.contains("a-file"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder");

    // A folder of someone's files is not a report: refused, untouched.
    let theirs = tmp.path().join("theirs");
    std::fs::create_dir(&theirs).unwrap();
    std::fs::write(theirs.join("notes.txt"), "keep").unwrap();
    bin().arg("run").arg(bundled_suite()).arg("--out").arg(&theirs).assert().code(2);
    assert_eq!(std::fs::read_to_string(theirs.join("notes.txt")).unwrap(), "keep");
    assert_eq!(leftovers(tmp.path()), Vec::<String>::new());
}

#[test]
fn a_failure_at_the_final_swap_leaves_the_previous_report_and_no_staging_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    let run = synthetic_run(tmp.path(), "unit name");
    report::write_run(&run, &out, Formats::JSON_ONLY).unwrap();
    let before = all_files(&out);
    // A file of the user's appears in the report folder while the new report is being built: the
    // swap re-checks the target at the last step, after every file of the new one was written,
    // and refuses.
    let staged = report::StagedDir::new(&out).unwrap();
    std::fs::write(staged.path().join("scores.json"), "{}").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let err = staged.commit().unwrap_err();
    assert!(err.to_string().contains("notes.txt"), "{err}");
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    assert!(all_files(&out) == before, "the earlier report changed");
    assert_eq!(leftovers(tmp.path()), Vec::<String>::new());
}

// ---------------------------------------------------------------------------------------------
// Variable-speed units: hand-made traces until the models land.

struct Unit {
    id: &'static str,
    fixed: bool,
    kd_s: f64,
}

/// A hand-made response to the 1 Hz/s down-and-up ramp of rocof-1hz-1s (and 2 Hz/s): a fixed-
/// speed machine as a damped second-order swing on τ_m, a variable-speed unit as K_d·RoCoF
/// behind a 50 ms filter, its rotor speed following the energy balance and a slow mechanical
/// power change in the `mech_power_mw` channel.
fn synthetic_case(dir: &Path, u: &Unit, rocof: f64, name: &str) -> CaseRun {
    let (pb, f0, tau_m, p0, n_rated) = (400.0, 50.0, 7.9, 280.0, 375.0);
    let n0 = if u.fixed { n_rated } else { 365.0 };
    let dt = 1e-3;
    let points = [[0.0, 0.0], [1.0, 0.0], [2.0, -rocof], [3.0, 0.0]];
    let freq = |t: f64| {
        f0 + if t < 1.0 {
            0.0
        } else if t < 2.0 {
            -rocof * (t - 1.0)
        } else if t < 3.0 {
            -rocof * (3.0 - t)
        } else {
            0.0
        }
    };
    let n = 10_001;
    let (mut t, mut f, mut p, mut s, mut pm) = (vec![], vec![], vec![], vec![], vec![]);
    let (mut x, mut v) = (0.0, 0.0); // fixed: ΔP state and its rate
    let mut nu2 = (n0 / n_rated) * (n0 / n_rated);
    let (wn, zeta) = (2.0 * std::f64::consts::PI * 1.55, 0.2);
    for i in 0..n {
        let ti = f64::from(i) * dt;
        let df = (freq(ti + dt) - freq(ti)) / dt;
        let target = if u.fixed { tau_m } else { u.kd_s } * (-df) / f0 * pb;
        let mech = if u.fixed || ti < 1.0 { p0 } else { p0 + 8.0 * (1.0 - (-(ti - 1.0) / 2.0).exp()) };
        if u.fixed {
            let a = wn * wn * (target - x) - 2.0 * zeta * wn * v;
            v += a * dt;
            x += v * dt;
        } else {
            x += (target - x) * dt / 0.05;
        }
        let pe = p0 + x;
        // Rotor: d(½ τ_m P ν²)/dt = P_m − P_e (turbine mode).
        nu2 += 2.0 * (mech - pe) / (tau_m * pb) * dt;
        t.push(ti);
        f.push(freq(ti));
        p.push(pe);
        s.push(if u.fixed { n_rated * freq(ti) / f0 } else { n_rated * nu2.sqrt() });
        pm.push(mech);
    }
    let mut trace = Trace::new(t, f, p).unwrap().with_speed(s).unwrap();
    if !u.fixed {
        trace = trace.with_channel("mech_power_mw", pm).unwrap();
    }
    let decl = UnitDeclaration {
        id: u.id.to_owned(),
        rated_power_mw: pb,
        nominal_frequency_hz: f0,
        tau_m_s: tau_m,
        rated_speed_rpm: n_rated,
        declared_tau_s: if u.fixed { tau_m } else { u.kd_s },
        fixed_speed: u.fixed,
        speed_bands: (!u.fixed).then_some(SpeedBands { steady_rpm: [350.0, 381.0], transient_rpm: [340.0, 391.0] }),
        electromechanical_mode: u.fixed,
        technology: if u.fixed { "fixed-speed" } else { "variable-speed" }.to_owned(),
        ..UnitDeclaration::default()
    };
    let profile_id = format!("rocof-{rocof}hz");
    let id = format!("{}/{profile_id}", u.id);
    let score = score_trace(&id, &trace, &decl, &profile_id, &windows_from_deviation(&points), &Thresholds::default())
        .expect("the synthetic trace has a pre-event baseline");
    let unit_path = dir.join(format!("{}.toml", u.id));
    let profile_path = dir.join(format!("{profile_id}.toml"));
    std::fs::write(&unit_path, format!("# synthetic unit {}\n", u.id)).unwrap();
    std::fs::write(&profile_path, format!("# synthetic profile {profile_id}\n")).unwrap();
    CaseRun {
        score,
        trace,
        declaration: decl,
        unit_name: name.to_owned(),
        unit_path,
        profile_path: Some(profile_path),
        profile_source: "hand-made test trace".to_owned(),
        trace_path: None,
        natural_frequency_hz: u.fixed.then_some(1.55),
    }
}

fn synthetic_run(dir: &Path, name: &str) -> SuiteRun {
    let units = [
        Unit { id: "sm-fixed", fixed: true, kd_s: 0.0 },
        Unit { id: "dfim-kd8", fixed: false, kd_s: 8.0 },
        Unit { id: "dfim-kd4", fixed: false, kd_s: 4.0 },
        Unit { id: "dfim-kd0", fixed: false, kd_s: 0.0 },
    ];
    let cases: Vec<CaseRun> = units.iter().flat_map(|u| [1.0, 2.0].map(|r| synthetic_case(dir, u, r, name))).collect();
    let scorecard = Scorecard {
        tool: tool_info(),
        suite: "synthetic".to_owned(),
        pass: cases.iter().all(|c| c.score.pass),
        cases: cases.iter().map(|c| c.score.clone()).collect(),
        comparisons: Vec::new(),
    };
    SuiteRun {
        id: "synthetic".to_owned(),
        title: "Hand-made fixed- and variable-speed responses".to_owned(),
        suite_path: None,
        step_s: Some(1e-3),
        trace_interval_s: None,
        thresholds: Thresholds::default(),
        scorecard,
        cases,
        inputs: Vec::new(),
    }
}

#[test]
fn variable_speed_units_get_speed_bands_mechanical_power_and_a_place_on_the_suite_charts() {
    // Written where it can be looked at: target/tmp/synthetic-report.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("synthetic-inputs");
    std::fs::create_dir_all(&dir).unwrap();
    let run = synthetic_run(&dir, "hand-made unit");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("synthetic-report");
    report::write_run(&run, &out, Formats::ALL).unwrap();
    for c in &run.cases {
        let page = std::fs::read_to_string(out.join(&c.score.id).join("index.html")).unwrap();
        let fixed = c.declaration.fixed_speed;
        assert_eq!(page.contains("steady range 350–381 rpm"), !fixed, "{}: speed bands iff declared", c.score.id);
        assert_eq!(page.contains("transient range 340–391 rpm"), !fixed, "{}", c.score.id);
        assert_eq!(page.contains("ΔP mechanical"), !fixed, "{}: mech_power_mw iff in the trace", c.score.id);
        let (w, h, px) = decode_png(&out.join(&c.score.id).join("response.png"));
        assert_eq!((w, h), (1280, 960));
        assert!(non_white_fraction(&px) > 0.02);
    }
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    let doc = Html::parse_document(&index);
    let svgs: Vec<_> = doc.select(&sel("figure svg")).collect();
    assert_eq!(svgs.len(), 2, "linearity and τ_eff charts");
    for svg in &svgs {
        let text: String = svg.text().collect();
        for id in ["sm-fixed", "dfim-kd8", "dfim-kd4", "dfim-kd0"] {
            assert!(text.contains(id), "every unit is on each suite chart: {id}");
        }
    }
    // One prediction line per unit, with its declared τ in the legend.
    let lin: String = svgs[0].text().collect();
    for tau in ["τ = 7.9 s", "τ = 8 s", "τ = 4 s", "τ = 0 s"] {
        assert!(lin.contains(tau), "{tau}");
    }
    for page in files_with(&out, ".html") {
        assert_self_contained(&page, &out);
    }
}

// ---------------------------------------------------------------------------------------------
// A real browser.

fn find_chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).flat_map(|d| ["chromium", "chromium-browser"].map(|n| d.join(n))).find(|p| p.is_file())
}

#[test]
#[allow(clippy::print_stderr)] // the notice that the browser test did not run must be seen
fn chromium_renders_the_suite_page_from_disk() {
    let Some(chromium) = find_chromium() else {
        // CI installs Chromium and sets this, so there a missing browser fails instead of skipping.
        assert!(std::env::var_os("INERTIA_SCORE_REQUIRE_CHROMIUM").is_none(), "chromium is required but not found");
        eprintln!("notice: chromium not found on PATH; browser test skipped (.ci/run installs it)");
        return;
    };
    let (tmp, out) = bundled_report(&["--format", "html"]);
    let shot = tmp.path().join("index.png");
    let profile = tmp.path().join("chromium-profile");
    let url = format!("file://{}", out.join("index.html").canonicalize().unwrap().display());
    let mut child = std::process::Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg("--window-size=1280,2000")
        .arg(&url)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("chromium starts");
    // A guard against a hung browser, not a timing assertion.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(180);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("chromium did not finish within 180 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    assert!(status.success(), "chromium exited with {status}");
    let (w, h, px) = decode_png(&shot);
    assert_eq!((w, h), (1280, 2000));
    let ink = non_white_fraction(&px);
    assert!(ink > 0.03 && ink < 0.9, "the screenshot is blank or solid: {ink:.3} of pixels are not white");
    // The inline SVG chart rendered: its Okabe–Ito blue is on screen.
    let blue = px.iter().filter(|p| p[0] < 40 && (90..140).contains(&p[1]) && (150..205).contains(&p[2])).count();
    assert!(blue > 500, "no chart colour on screen ({blue} pixels)");
}

#[test]
fn provenance_hashes_the_bytes_that_were_loaded_not_the_files_at_report_time() {
    // Regression: report/html.rs re-read every input to hash it when the pages were written, so
    // a file edited (or removed) between loading and reporting gave a hash of other bytes (or
    // failed the report).
    use sha2::Digest as _;
    let tmp = tempfile::tempdir().unwrap();
    let unit = tmp.path().join("unit.toml");
    let text = std::fs::read_to_string(root().join("test-profiles/units/frades2-fixed-speed.toml")).unwrap();
    std::fs::write(&unit, &text).unwrap();
    std::fs::copy(root().join("test-profiles/profiles/rocof-1hz-1s.toml"), tmp.path().join("p.toml")).unwrap();
    let suite = tmp.path().join("s.toml");
    std::fs::write(&suite, "id = \"prov\"\ntitle = \"t\"\n[[case]]\nunit = \"unit.toml\"\nprofiles = [\"p.toml\"]\n")
        .unwrap();
    let run = inertia_score::runner::run_suite(&suite).unwrap();
    let loaded = format!("{:x}", sha2::Sha256::digest(text.as_bytes()));
    let roles: Vec<&str> = run.inputs.iter().map(|f| f.role).collect();
    assert_eq!(roles, ["suite", "unit", "profile"]);
    assert_eq!(run.inputs[1].sha256, loaded);
    std::fs::write(&unit, "edited after loading").unwrap();
    std::fs::remove_file(tmp.path().join("p.toml")).unwrap();
    let out = tmp.path().join("out");
    report::write_run(&run, &out, Formats::ALL).unwrap();
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains(&loaded), "the suite page shows the hash of the unit as loaded");
    let edited = format!("{:x}", sha2::Sha256::digest(b"edited after loading"));
    assert!(!page.contains(&edited));
}

/// Every file of a report folder, by path relative to it, with its bytes.
fn folder_bytes(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut todo = vec![dir.to_owned()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().map(Result::unwrap) {
            if e.file_type().unwrap().is_dir() {
                todo.push(e.path());
            } else {
                out.insert(e.path().strip_prefix(dir).unwrap().to_owned(), std::fs::read(e.path()).unwrap());
            }
        }
    }
    out
}

#[test]
fn a_suite_on_one_thread_and_on_several_writes_the_same_bytes() {
    // The cases run in parallel and each is thinned as it finishes; the report must not depend on
    // the thread count or on which case finished first. Two units on a load step (a comparison,
    // which needs the full-resolution frequencies) and a ramp.
    let tmp = tempfile::tempdir().unwrap();
    let suite = tmp.path().join("s.toml");
    let b = root().join("test-profiles");
    let text = format!(
        "id = \"par\"\ntitle = \"t\"\n[report]\ntrace_interval_s = 0.01\n\
         [[case]]\nunit = \"{u1}\"\nprofiles = [\"{island}\", \"{ramp}\"]\n\
         [[case]]\nunit = \"{u2}\"\nprofiles = [\"{island}\", \"{ramp}\"]\n",
        u1 = b.join("units/frades2-fixed-speed.toml").display(),
        u2 = b.join("units/frades2-dfim-kd8.toml").display(),
        island = b.join("profiles/island-load-plus20.toml").display(),
        ramp = b.join("profiles/rocof-1hz-1s.toml").display(),
    );
    std::fs::write(&suite, text).unwrap();
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let run = pool.install(|| inertia_score::runner::run_suite(&suite)).unwrap();
        let out = tmp.path().join(format!("out-{threads}"));
        report::write_run(&run, &out, Formats::ALL).unwrap();
        (run, folder_bytes(&out))
    };
    let (one, a) = on(1);
    let (_, b) = on(3);
    assert_eq!(one.scorecard.comparisons.len(), 1, "the DFIM set against the fixed-speed machine on the load step");
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (path, bytes) in &a {
        assert!(bytes == &b[path], "{} differs between 1 and 3 threads", path.display());
    }
    // Each case keeps the rows of trace.csv only: 30 s of the island every 10 ms, both ends.
    assert_eq!(one.cases[0].trace.len(), 3001);
    // A scores.json-only run keeps each trace's two ends, and scores the same.
    let lean = inertia_score::runner::run_suite_keeping(&suite, inertia_score::runner::Keep::Scores).unwrap();
    assert!(lean.cases.iter().all(|c| c.trace.len() == 2));
    assert_eq!(report::json::to_string(&lean.scorecard), report::json::to_string(&one.scorecard));
}

#[test]
fn the_report_written_case_by_case_is_the_report_of_the_finished_run() {
    // `run` writes each case's folder as soon as its batch is scored and lets its trace go
    // (issue 16: memory that does not grow with the suite); the folder must be the one written
    // from the whole run at the end, byte for byte. Six cases on one thread: batches of 4 and 2,
    // a load-step comparison across the batches.
    let tmp = tempfile::tempdir().unwrap();
    let suite = tmp.path().join("s.toml");
    let b = root().join("test-profiles");
    let mut text = "id = \"streamed\"\ntitle = \"t\"\n[report]\ntrace_interval_s = 0.01\n".to_owned();
    for unit in ["frades2-fixed-speed", "frades2-dfim-kd8", "frades2-dfim-kd4"] {
        let (unit, island, ramp) = (
            b.join(format!("units/{unit}.toml")),
            b.join("profiles/island-load-plus20.toml"),
            b.join("profiles/rocof-1hz-1s.toml"),
        );
        let lines = [
            format!("unit = \"{}\"", unit.display()),
            format!("profiles = [\"{}\", \"{}\"]", island.display(), ramp.display()),
        ];
        text += "[[case]]\n";
        text += &lines.join("\n");
        text += "\n";
    }
    std::fs::write(&suite, text).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let whole = pool.install(|| inertia_score::runner::run_suite(&suite)).unwrap();
    report::write_run(&whole, &tmp.path().join("whole"), Formats::ALL).unwrap();
    let streamed_out = tmp.path().join("streamed");
    let mut writer = report::ReportWriter::new(&streamed_out, Formats::ALL).unwrap();
    let mut handed = Vec::new();
    let streamed = pool
        .install(|| {
            inertia_score::runner::run_suite_reporting(
                &suite,
                inertia_score::runner::Keep::Reports,
                &mut |run, cases| {
                    // The run so far: the cases before this batch, every input file already.
                    assert_eq!(run.cases.len(), handed.len());
                    assert_eq!(run.inputs.len(), whole.inputs.len());
                    assert!(!cases.is_empty());
                    handed.extend(cases.iter().map(|c| c.score.id.clone()));
                    writer.cases(run, cases)
                },
            )
        })
        .unwrap();
    writer.finish(&streamed).unwrap();
    assert_eq!(handed, whole.cases.iter().map(|c| c.score.id.clone()).collect::<Vec<_>>(), "in suite order");
    assert_eq!(streamed.scorecard.comparisons.len(), 2, "both DFIM units against the machine on the load step");
    // Once written, a case keeps the two ends of its trace only.
    assert!(streamed.cases.iter().all(|c| c.trace.len() == 2));
    let (a, b) = (folder_bytes(&tmp.path().join("whole")), folder_bytes(&streamed_out));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    assert_eq!(a.len(), 6 * 3 + 5, "three files a case; the suite's two charts, page, scores.json and manifest");
    for (path, bytes) in &a {
        assert!(bytes == &b[path], "{} differs between the whole run's report and the streamed one", path.display());
    }
}

/// `dir/small.toml`: the bundled island load step on a grid smaller than the fixed-speed unit,
/// a case that cannot be built.
fn write_small_island(dir: &Path) {
    let small = std::fs::read_to_string(root().join("test-profiles/profiles/island-load-plus20.toml"))
        .unwrap()
        .replace("rated_power_mw = 4400.0", "rated_power_mw = 300.0");
    assert!(small.contains("rated_power_mw = 300.0"), "the bundled island names its rating");
    std::fs::write(dir.join("small.toml"), small).unwrap();
}

#[test]
fn the_first_error_in_suite_order_is_reported_though_later_cases_run_alongside() {
    // The first case cannot be built (a grid smaller than the unit), the second names a profile
    // that does not exist: run one after another, the first case's error came first.
    let tmp = tempfile::tempdir().unwrap();
    let b = root().join("test-profiles");
    write_small_island(tmp.path());
    let suite = tmp.path().join("s.toml");
    let text = format!(
        "id = \"err\"\ntitle = \"t\"\n[[case]]\nunit = \"{u}\"\nprofiles = [\"small.toml\"]\n\
         [[case]]\nunit = \"{u}\"\nprofiles = [\"missing.toml\"]\n",
        u = b.join("units/frades2-fixed-speed.toml").display()
    );
    std::fs::write(&suite, text).unwrap();
    let err = inertia_score::runner::run_suite(&suite).err().expect("the suite fails").to_string();
    assert!(err.contains("small.toml") && err.contains("must be larger than the unit"), "{err}");
}

/// Regression (review of the parallel reports): a batch's cases were all unwrapped before any was
/// reported, so a later case's error in the same batch hid an earlier case's report error, and
/// which one came out depended on the pool's size. The first error in suite order wins again.
#[test]
fn a_report_error_before_a_failing_case_of_the_same_batch_comes_first() {
    let tmp = tempfile::tempdir().unwrap();
    let b = root().join("test-profiles");
    write_small_island(tmp.path());
    let suite = tmp.path().join("s.toml");
    let text = format!(
        "id = \"err\"\ntitle = \"t\"\n[[case]]\nunit = \"{u}\"\nprofiles = [\"{p}\", \"small.toml\"]\n",
        u = b.join("units/frades2-fixed-speed.toml").display(),
        p = b.join("profiles/rocof-2hz-1s.toml").display()
    );
    std::fs::write(&suite, text).unwrap();
    for threads in [1, 2, 8] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut handed = Vec::new();
        let err = pool
            .install(|| {
                inertia_score::runner::run_suite_reporting(
                    &suite,
                    inertia_score::runner::Keep::Reports,
                    &mut |_, cases| {
                        handed.extend(cases.iter().map(|c| c.score.id.clone()));
                        Err(inertia_score::error::Error::Usage("the report folder refuses".to_owned()))
                    },
                )
            })
            .err()
            .expect("the suite fails")
            .to_string();
        assert!(err.contains("the report folder refuses"), "{threads} threads: {err}");
        assert_eq!(
            handed,
            ["frades2-fixed-speed/rocof-2hz-1s"],
            "{threads} threads: only the case before the failing one"
        );
    }
}

/// Regression: a record on the Unix clock (seconds since 1970, as a historian writes them) drew
/// every time tick of its case chart as `1.7679e9` and its header as `1.7679e9–1.7679e9 s`. The
/// time axis now counts from a round hundred of seconds before the view, which its description
/// names, and the header gives the times in full; a record on its own clock keeps `time (s)`.
#[test]
fn a_record_on_the_unix_clock_gets_readable_time_ticks() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim.csv");
    let unit = root().join("test-profiles/units/frades2-fixed-speed.toml");
    let o = bin()
        .args(["simulate", "--unit"])
        .arg(&unit)
        .arg("--profile")
        .arg(root().join("test-profiles/profiles/rocof-2hz-1s.toml"))
        .arg("--out")
        .arg(&sim)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&sim).unwrap();
    let mut lines = text.lines();
    let mut unix = lines.next().unwrap().to_owned() + "\n";
    for line in lines {
        let (t, rest) = line.split_once(',').unwrap();
        let t: f64 = t.parse().unwrap();
        let _ = writeln!(unix, "{:.3},{rest}", 1_767_880_020.0 + t);
    }
    let rec = dir.path().join("unix.csv");
    std::fs::write(&rec, unix).unwrap();
    let page_text = |trace: &Path, out: &str| -> String {
        let out = dir.path().join(out);
        let o = bin()
            .args(["score", "--trace"])
            .arg(trace)
            .arg("--unit")
            .arg(&unit)
            .arg("--out")
            .arg(&out)
            .args(["--format", "html"])
            .output()
            .unwrap();
        assert!(o.status.code().unwrap() < 2, "{}", String::from_utf8_lossy(&o.stderr));
        let pages: Vec<PathBuf> = files_with(&out, ".html").into_iter().filter(|p| p.parent() != Some(&out)).collect();
        assert_eq!(pages.len(), 1, "{pages:?}");
        let doc = Html::parse_document(&std::fs::read_to_string(&pages[0]).unwrap());
        doc.select(&sel("svg text")).map(|t| t.text().collect::<String>() + "\n").collect()
    };
    let texts = page_text(&rec, "unix");
    assert!(texts.contains("time (s) from 1767880000"), "{texts}");
    assert!(!texts.contains("e9"), "a tick or header in scientific notation:\n{texts}");
    assert!(texts.contains("1767880020–1767880030 s shown of the trace's 1767880020–1767880040 s"), "{texts}");
    let ticks: Vec<&str> =
        texts.lines().filter(|l| l.parse::<f64>().is_ok_and(|v| (20.0..=32.0).contains(&v))).collect();
    assert!(ticks.len() >= 4, "time ticks counted from 1767880000: {texts}");
    let own = page_text(&sim, "own");
    assert!(own.contains("time (s)\n") && !own.contains("from"), "{own}");
}
