//! Shared helpers: the repository root, the binary, bundled file paths, temporary input files,
//! one-call simulate-and-score, relative differences. Every test module uses these; none
//! defines its own.

use inertia_metrics::{CaseScore, Thresholds, Trace, WindowScore};
use inertia_score::config::{ProfileFile, UnitFile};
use inertia_score::{model, runner};
use std::path::{Path, PathBuf};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The binary as a user runs it.
pub fn bin() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("inertia-score").unwrap()
}

/// `../shared/<rel>` beside the repository (reference data read from there, never copied), when
/// `marker` exists inside it. Absent, a test skips visibly (a notice on stderr) — except under
/// `CI=true`, where CI lays ../shared beside the clone and its absence fails the test.
#[allow(clippy::print_stderr)] // the skip notice is the one thing a test prints on purpose
pub fn shared(rel: &str, marker: &str) -> Option<PathBuf> {
    let d = root().join("../shared").join(rel);
    if d.join(marker).is_file() {
        return Some(d);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "{} is absent, and CI=true: CI provides ../shared beside the clone",
        d.join(marker).display()
    );
    eprintln!("skipped: {} is absent (reference data lives outside the repository)", d.display());
    None
}

pub fn bundled(rel: &str) -> PathBuf {
    root().join("test-profiles").join(rel)
}

/// A temporary folder holding the given files.
pub struct Files {
    pub dir: tempfile::TempDir,
}

impl Files {
    pub fn new() -> Self {
        Self { dir: tempfile::tempdir().unwrap() }
    }

    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }
}

/// The bundled fixed-speed unit's file text with `replace` substitutions applied.
pub fn fixed_speed_unit(replace: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(bundled("units/frades2-fixed-speed.toml")).unwrap();
    for (a, b) in replace {
        assert!(text.contains(a), "`{a}` not in the bundled unit file");
        text = text.replacen(a, b, 1);
    }
    text
}

/// An infinite-grid profile through the given (t, Δf) points.
pub fn profile(id: &str, duration_s: f64, points: &[[f64; 2]]) -> String {
    let pts: Vec<String> = points.iter().map(|p| format!("[{:?}, {:?}]", p[0], p[1])).collect();
    format!(
        "id = \"{id}\"\ntitle = \"test profile\"\nsource = \"integration test\"\nduration_s = {duration_s:?}\n\n\
         [grid]\nkind = \"infinite\"\ndeviation_hz = [{}]\n",
        pts.join(", ")
    )
}

/// Ramp of `r` Hz/s (positive = falling) from t = 1 s for `t_r` s, then hold (model-spec V2).
pub fn ramp_hold(r: f64, t_r: f64, duration_s: f64) -> String {
    profile("ramp-hold", duration_s, &[[0.0, 0.0], [1.0, 0.0], [1.0 + t_r, -r * t_r]])
}

/// Simulates and scores one unit × profile given as file texts.
pub fn run_case(unit_toml: &str, profile_toml: &str, step_s: f64) -> (CaseScore, Trace) {
    run_case_with(unit_toml, profile_toml, step_s, &Thresholds::default())
}

/// [`run_case`] with the given thresholds (e.g. a lower minimum RoCoF for a slow ramp).
pub fn run_case_with(unit_toml: &str, profile_toml: &str, step_s: f64, thresholds: &Thresholds) -> (CaseScore, Trace) {
    let files = Files::new();
    let u = files.write("unit.toml", unit_toml);
    let p = files.write("profile.toml", profile_toml);
    let unit = UnitFile::load(&u).unwrap();
    let prof = ProfileFile::load(&p).unwrap();
    let mut m = model::build_case(&unit, &prof, step_s).unwrap();
    let trace = runner::simulate_model(m.as_mut(), &prof, step_s).unwrap();
    let decl = runner::declaration(&unit, None);
    let score = runner::score_profile("case", &trace, &decl, &prof, thresholds).unwrap();
    (score, trace)
}

pub fn first_window(c: &CaseScore) -> &WindowScore {
    &c.windows[0]
}

/// |a/b − 1|
pub fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

/// Simulates a bundled unit on a bundled profile with `simulate` and returns the CSV written.
pub fn simulated_csv(dir: &Path, unit: &str, profile: &str) -> PathBuf {
    let csv = dir.join(format!("{unit}-{profile}.csv"));
    bin()
        .args(["simulate", "--unit"])
        .arg(bundled(&format!("units/{unit}.toml")))
        .arg("--profile")
        .arg(bundled(&format!("profiles/{profile}.toml")))
        .arg("--out")
        .arg(&csv)
        .assert()
        .code(0);
    csv
}
