//! `score` on measured traces: synthetic recordings with a known truth (CSV and COMTRADE, with
//! and without recorder noise, at 10, 50 and 1000 samples/s), the simulate → score round trip,
//! the real COMTRADE recordings of ../shared/reference/comtrade, and bad input.

use assert_cmd::Command;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bundled(rel: &str) -> PathBuf {
    root().join("test-profiles").join(rel)
}

fn bin() -> Command {
    Command::cargo_bin("inertia-score").unwrap()
}

/// Runs `score` and returns (exit code, stdout, stderr, scores.json when written).
fn score(args: &[&str], out: &Path) -> (i32, String, String, Option<Value>) {
    let o = bin().arg("score").args(args).arg("--out").arg(out).output().unwrap();
    let scores = std::fs::read_to_string(out.join("scores.json")).ok().map(|s| serde_json::from_str(&s).unwrap());
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        scores,
    )
}

/// Deterministic Gaussian noise (xorshift64* and Box–Muller): no flaky tests.
pub struct Noise(u64);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn gauss(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

// ---------------------------------------------------------------------------------------------
// A synthetic unit response with a known truth.
//
// Unit: the variable-speed test unit below (400 MW, 50 Hz, declared τ = K_d = 8 s, speed set
// point 365 rpm, steady 350–381, transient 340–391 rpm). Event: the rocof-2hz-1s profile,
// 50 Hz → 48 Hz over [1, 2] s and back over [2, 3] s. Response: the unit delivers
// τ_true·(−df/dt)/f₀·P_n through a pure delay d and a first-order lag T:
//   ΔP(t) = Σ_k c_k·A·g(t − t_k),  g(s) = 1 − exp(−(s − d)/T) for s ≥ d, else 0,
// with steps c = (+1, −2, +1) at t_k = (1, 2, 3) s and A = τ_true·(2/50)·400 MW. Its exact
// window mean uses G(s) = ∫₀ˢ g = (s − d) − T·(1 − exp(−(s − d)/T)) for s ≥ d. The rotor
// speed dips linearly to 349.5 rpm at 2 s and returns at 3 s (model-spec V3's ν_min).
// ---------------------------------------------------------------------------------------------

pub const TAU_TRUE: f64 = 11.0;
pub const DELAY_S: f64 = 0.1;
pub const LAG_S: f64 = 0.2;
pub const P0_MW: f64 = 280.0;
pub const RATED_MW: f64 = 400.0;
pub const F0: f64 = 50.0;
pub const DECLARED_TAU: f64 = 8.0;
pub const SPEED_MIN: f64 = 349.5;
const STEPS: [(f64, f64); 3] = [(1.0, 1.0), (2.0, -2.0), (3.0, 1.0)];

pub const VS_UNIT: &str = r#"
id = "vs-test"
name = "Variable-speed test unit for measured-trace scoring"
technology = "variable-speed"
mode = "turbine"
rated_power_mw = 400.0
nominal_frequency_hz = 50.0
tau_m_s = 7.9
rated_speed_rpm = 375.0
initial_power_mw = 280.0
[speed]
setpoint_rpm = 365.0
steady_range_rpm = [350.0, 381.0]
transient_range_rpm = [340.0, 391.0]
[controller]
kd_s = 8.0
tau_d_s = 0.1
"#;

fn amplitude() -> f64 {
    TAU_TRUE * 2.0 / F0 * RATED_MW
}

fn g(s: f64) -> f64 {
    if s < DELAY_S {
        0.0
    } else {
        1.0 - (-(s - DELAY_S) / LAG_S).exp()
    }
}

fn big_g(s: f64) -> f64 {
    if s < DELAY_S {
        0.0
    } else {
        (s - DELAY_S) - LAG_S * (1.0 - (-(s - DELAY_S) / LAG_S).exp())
    }
}

fn true_dp(t: f64) -> f64 {
    STEPS.iter().map(|&(tk, c)| c * amplitude() * g(t - tk)).sum()
}

/// Exact τ_eff over [a, b] with the window's RoCoF `r` Hz/s.
pub fn true_tau_eff(a: f64, b: f64, r: f64) -> f64 {
    let mean: f64 =
        STEPS.iter().map(|&(tk, c)| c * amplitude() * (big_g(b - tk) - big_g(a - tk))).sum::<f64>() / (b - a);
    (mean / RATED_MW) / (-r / F0)
}

/// Exact response time of the first window: ΔP reaches 90 % of the declared-τ prediction.
pub fn true_response_s() -> f64 {
    let target = 0.9 * DECLARED_TAU * 2.0 / F0 * RATED_MW;
    DELAY_S - LAG_S * (1.0 - target / amplitude()).ln()
}

pub struct Synthetic {
    pub t: Vec<f64>,
    pub f: Vec<f64>,
    pub p: Vec<f64>,
    pub n: Vec<f64>,
}

/// The synthetic recording at `fs` samples/s over 6 s; with `noise`, 5 mHz frequency noise and
/// 1 % power noise (σ = 1 % of the pre-event power), Gaussian, seeded.
pub fn synthetic(fs: f64, noise: bool, seed: u64) -> Synthetic {
    let mut rng = Noise::new(seed);
    let samples = (6.0 * fs).round() as usize;
    let t: Vec<f64> = (0..=samples).map(|i| i as f64 / fs).collect();
    let (sf, sp) = if noise { (0.005, 0.01 * P0_MW) } else { (0.0, 0.0) };
    let mut f = Vec::with_capacity(t.len());
    let mut p = Vec::with_capacity(t.len());
    let mut n = Vec::with_capacity(t.len());
    for &x in &t {
        let dev = -2.0 * (1.0 - (x - 2.0).abs()).max(0.0);
        f.push(F0 + dev + sf * rng.gauss());
        p.push(P0_MW + true_dp(x) + sp * rng.gauss());
        n.push(365.0 - (365.0 - SPEED_MIN) * (1.0 - (x - 2.0).abs()).max(0.0));
    }
    Synthetic { t, f, p, n }
}

pub fn write_csv(path: &Path, s: &Synthetic) {
    let mut text = String::from("time_s,frequency_hz,power_mw,speed_rpm\n");
    for i in 0..s.t.len() {
        let _ = writeln!(text, "{},{},{},{}", s.t[i], s.f[i], s.p[i], s.n[i]);
    }
    std::fs::write(path, text).unwrap();
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// Checks one scored synthetic trace against the truth; returns the first window's τ_eff error.
fn check_truth(sc: &Value, fs: f64, noise: bool) -> f64 {
    let case = &sc["cases"][0];
    let w = case["windows"].as_array().unwrap();
    assert_eq!(w.len(), 2, "{fs}/s: {w:?}");
    let mut err0 = 0.0;
    for (i, win) in w.iter().enumerate() {
        let (a, b) = (num(&win["start_s"]).unwrap(), num(&win["end_s"]).unwrap());
        let r = num(&win["rocof_hz_per_s"]).unwrap();
        // The truth over the window as scored, with the RoCoF the scorer measured.
        let tau = num(&win["tau_eff_s"]).unwrap();
        let truth = true_tau_eff(a, b, r);
        let rel = (tau - truth) / truth;
        // The trapezoid rule on samples h apart misses ≈ h²/12 × (jump of dΔP/dt) of the integral
        // at each response kink: the exact-sampling limit, negligible at 50/s, but at 10/s on
        // the reversal window (kink of 2A/T at 2.1 s against a mean ΔP of only 0.41 A) it is
        // itself 2 %. The tolerance is 2 % plus that bound.
        let kinks: f64 =
            STEPS.iter().filter(|&&(tk, _)| tk + DELAY_S > a && tk + DELAY_S < b).map(|&(_, c)| c.abs()).sum();
        let h = 1.0 / fs;
        let mean_dp = truth * (-r / F0) * RATED_MW;
        let discretisation = h * h / 12.0 * kinks * amplitude() / LAG_S / (b - a) / mean_dp.abs();
        // The first window (the one the grid codes score) is held to the plain 2 % at every rate.
        let tol = if i == 0 { 0.02 } else { 0.02 + discretisation };
        assert!(
            rel.abs() < tol,
            "{fs}/s noise {noise} window {i}: τ_eff {tau} vs truth {truth} ({:.2} %)",
            100.0 * rel
        );
        // And against the nominal window [1, 2] / [2, 3] at exactly ∓2 Hz/s.
        let nominal = true_tau_eff(1.0 + i as f64, 2.0 + i as f64, if i == 0 { -2.0 } else { 2.0 });
        let rel_nominal = (tau - nominal) / nominal;
        assert!(rel_nominal.abs() < tol, "{fs}/s noise {noise} window {i}: τ_eff {tau} vs {nominal}");
        if i == 0 {
            err0 = rel_nominal;
        }
    }
    let w0 = &w[0];
    let rt = &w0["response_time_s"];
    if fs >= 20.0 {
        let got = num(rt).unwrap_or_else(|| panic!("{fs}/s: response time null: {w0}"));
        let want = true_response_s();
        // First sample at or after the true crossing: within one sample period, late.
        if noise {
            // 1 % noise on a ΔP rising at A/T·e^{−…} ≈ 310 MW/s at the crossing shifts it by
            // about σ/slope ≈ 9 ms; allow three of those or one sample, whichever is larger.
            assert!((got - want).abs() <= (3.0 * 0.01 * P0_MW / 310.0).max(1.0 / fs) + 1e-9, "{fs}/s: {got} vs {want}");
        } else {
            assert!(got >= want - 1e-9 && got - want <= 1.0 / fs + 1e-9, "{fs}/s: {got} vs {want}");
        }
    } else {
        assert!(rt.is_null(), "{fs}/s: {w0}");
        let notes = w0["notes"].as_array().unwrap();
        assert!(notes.iter().any(|n| n.as_str().unwrap().contains("samples/s")), "{notes:?}");
        let checks = case["data_quality"]["checks"].as_array().unwrap();
        let rate = checks.iter().find(|c| c["check"] == "sample rate").unwrap();
        assert_eq!(rate["status"], "warn");
    }
    // X-Val: model-spec V3 (ν_min 349.5 rpm ⇒ 103 % of the steady and 63 % of the transient margin).
    assert!((num(&w0["speed_min_rpm"]).unwrap() - SPEED_MIN).abs() < 1e-9);
    assert!((num(&w0["speed_margin_use_steady"]).unwrap() - 1.0326).abs() < 1e-3);
    assert!((num(&w0["speed_margin_use_transient"]).unwrap() - 0.6284).abs() < 1e-3);
    err0
}

fn vs_unit(dir: &Path) -> PathBuf {
    let p = dir.join("vs-test.toml");
    std::fs::write(&p, VS_UNIT).unwrap();
    p
}

#[test]
fn csv_synthetic_truth_is_recovered_at_50_and_1000_per_s_with_detected_windows() {
    let dir = tempdir();
    let unit = vs_unit(dir.path());
    for fs in [50.0, 1000.0] {
        for noise in [false, true] {
            let s = synthetic(fs, noise, 42);
            let csv = dir.path().join(format!("syn-{fs}-{noise}.csv"));
            write_csv(&csv, &s);
            let out = dir.path().join(format!("out-{fs}-{noise}"));
            let (code, stdout, stderr, sc) =
                score(&["--trace", csv.to_str().unwrap(), "--unit", unit.to_str().unwrap()], &out);
            assert!(code == 0 || code == 1, "{stdout}{stderr}");
            let sc = sc.unwrap();
            let q = &sc["cases"][0]["data_quality"];
            assert_eq!(q["windows_from"], "detected");
            // Detected windows within a few samples of the profile's [1, 2] and [2, 3] s.
            let w = sc["cases"][0]["windows"].as_array().unwrap();
            for (win, (a, b)) in w.iter().zip([(1.0, 2.0), (2.0, 3.0)]) {
                let tol = if noise { 3.0 } else { 0.0 } / fs + 1e-9;
                assert!((num(&win["start_s"]).unwrap() - a).abs() <= tol, "{fs} {noise}: {win}");
                assert!((num(&win["end_s"]).unwrap() - b).abs() <= tol, "{fs} {noise}: {win}");
            }
            check_truth(&sc, fs, noise);
        }
    }
}

#[test]
fn csv_synthetic_truth_at_10_per_s_with_the_profile() {
    let dir = tempdir();
    let unit = vs_unit(dir.path());
    let profile = bundled("profiles/rocof-2hz-1s.toml");
    let s = synthetic(10.0, false, 1);
    let csv = dir.path().join("syn10.csv");
    write_csv(&csv, &s);
    let args =
        ["--trace", csv.to_str().unwrap(), "--unit", unit.to_str().unwrap(), "--profile", profile.to_str().unwrap()];
    let (code, _, _, sc) = score(&args, &dir.path().join("o"));
    // No response time can be shown at 10 samples/s, and a null fails its verdict.
    assert_eq!(code, 1);
    check_truth(&sc.unwrap(), 10.0, false);
    // Without a profile the ramps are still found, on their exact samples.
    let (_, _, _, sc) = score(&args[..4], &dir.path().join("o2"));
    let w = &sc.unwrap()["cases"][0]["windows"];
    assert_eq!((num(&w[0]["start_s"]), num(&w[0]["end_s"])), (Some(1.0), Some(2.0)));
    assert_eq!((num(&w[1]["start_s"]), num(&w[1]["end_s"])), (Some(2.0), Some(3.0)));
}

/// With 1 % power noise at 10 samples/s the τ_eff of one recording scatters by
/// σ ≈ 1.1 %: trapezoid weights over 11 window samples and 6 baseline samples give
/// σ_ΔP = σ_P·√(0.095 + 0.18) = 0.52·2.8 MW = 1.47 MW on a mean ΔP of 137 MW. The 2 % bound of
/// one recording is thus a 1.8σ event; the test checks the estimator over 32 seeded recordings
/// instead: unbiased, with the predicted scatter, and none beyond 4σ.
#[test]
fn noisy_10_per_s_tau_eff_is_unbiased_with_the_predicted_scatter() {
    use inertia_metrics::{score_window, window::baseline, Window, WindowKind};
    let dir = tempdir();
    let unit = inertia_score::config::UnitFile::load(&vs_unit(dir.path())).unwrap();
    let decl = inertia_score::runner::declaration(&unit, None);
    let w = Window { kind: WindowKind::Ramp, start_s: 1.0, end_s: 2.0 };
    let truth = true_tau_eff(1.0, 2.0, -2.0);
    let mut errs = Vec::new();
    for seed in 0..32 {
        let s = synthetic(10.0, true, 1000 + seed);
        let tr = inertia_metrics::Trace::new(s.t, s.f, s.p).unwrap();
        let b = baseline(&tr, &[w]).unwrap();
        let tau = score_window(&tr, &decl, &b, &w).tau_eff_s.unwrap();
        errs.push((tau - truth) / truth);
    }
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let sd = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let sigma = 0.011;
    assert!(mean.abs() < 3.0 * sigma / n.sqrt() + 0.006, "bias {mean}");
    assert!(sd > 0.5 * sigma && sd < 1.5 * sigma, "scatter {sd}");
    assert!(errs.iter().all(|e| e.abs() < 4.0 * sigma), "{errs:?}");
}

// ---------------------------------------------------------------------------------------------
// simulate → score gives the metrics of run.
// ---------------------------------------------------------------------------------------------

/// The bundled fixed-speed unit on rocof-2hz-1s: `simulate` writes trace.csv with Rust's
/// shortest round-trip formatting, `score` reads back the same doubles, and with the profile's
/// windows every metric and verdict must equal `run`'s exactly (tolerance 0: same trace, same
/// windows, same code). Without the profile, the detected windows must be the profile's own
/// (the frequency is exactly piecewise linear on a 1 ms grid that steps onto the breakpoints),
/// so the numbers are again identical.
#[test]
fn simulate_then_score_gives_the_metrics_of_run() {
    let dir = tempdir();
    let unit = bundled("units/frades2-fixed-speed.toml");
    let profile = bundled("profiles/rocof-2hz-1s.toml");
    let trace = dir.path().join("sim.csv");
    bin()
        .args(["simulate", "--unit"])
        .arg(&unit)
        .arg("--profile")
        .arg(&profile)
        .arg("--out")
        .arg(&trace)
        .assert()
        .code(0);
    let run_out = dir.path().join("run");
    bin().arg("run").arg(bundled("suites/frades2-paper.toml")).arg("--out").arg(&run_out).assert().code(0);
    let run: Value = serde_json::from_str(&std::fs::read_to_string(run_out.join("scores.json")).unwrap()).unwrap();
    let want = run["cases"].as_array().unwrap().iter().find(|c| c["profile"] == "rocof-2hz-1s").unwrap().clone();

    let t = trace.to_str().unwrap();
    let (u, p) = (unit.to_str().unwrap(), profile.to_str().unwrap());
    let (code, _, _, sc) = score(&["--trace", t, "--unit", u, "--profile", p], &dir.path().join("s1"));
    assert_eq!(code, 0);
    let got = &sc.unwrap()["cases"][0];
    assert_eq!(got["id"], want["id"]);
    assert_eq!(got["windows"], want["windows"]);
    assert_eq!(got["verdicts"], want["verdicts"]);
    assert_eq!(got["data_quality"]["windows_from"], "profile rocof-2hz-1s");

    let (code, _, _, sc) = score(&["--trace", t, "--unit", u], &dir.path().join("s2"));
    assert_eq!(code, 0);
    let got = &sc.unwrap()["cases"][0];
    assert_eq!(got["windows"], want["windows"]);
    assert_eq!(got["verdicts"], want["verdicts"]);
    let ev = got["data_quality"]["events"].as_array().unwrap();
    assert_eq!(ev.len(), 2);
    assert!((num(&ev[0]["rocof_500ms_hz_per_s"]).unwrap() + 2.0).abs() < 1e-9);

    // Deterministic: the same command twice gives byte-identical scores.json.
    let again = dir.path().join("s3");
    score(&["--trace", t, "--unit", u], &again);
    assert_eq!(
        std::fs::read(dir.path().join("s2/scores.json")).unwrap(),
        std::fs::read(again.join("scores.json")).unwrap()
    );
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit 2, the file and the line named, no report left behind.
// ---------------------------------------------------------------------------------------------

fn expect_exit_2(dir: &Path, trace: &Path, extra: &[&str], needles: &[&str]) {
    let unit = bundled("units/frades2-fixed-speed.toml");
    let out = dir.join(format!("out-{}", trace.file_name().unwrap().to_string_lossy()));
    let mut args = vec!["--trace", trace.to_str().unwrap(), "--unit", unit.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (code, stdout, stderr, sc) = score(&args, &out);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(sc.is_none() && !out.exists(), "no report for bad input");
    assert!(stderr.contains(&format!("`{}`", trace.display())), "file not named: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "`{n}` not in: {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn bad_csv_input_exits_2_naming_file_and_line() {
    let dir = tempdir();
    let w = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let good_rows = "0,50,280\n0.5,50,280\n1,50,280\n";
    let p = w("missing.csv", &format!("time_s,frequency_hz\n{good_rows}"));
    expect_exit_2(dir.path(), &p, &[], &["line 1", "no column `power_mw`"]);
    let p = w("cell.csv", "time_s,frequency_hz,power_mw\n0,50,280\n0.5,50,2x80\n1,50,280\n");
    expect_exit_2(dir.path(), &p, &[], &["line 3", "column `power_mw`", "`2x80` is not a number"]);
    let p = w("back.csv", "time_s,frequency_hz,power_mw\n0,50,280\n0.5,50,280\n0.4,50,280\n1,50,280\n");
    expect_exit_2(dir.path(), &p, &[], &["line 4", "time goes backwards: 0.4 s after 0.5 s on line 3"]);
    let p = w("nan.csv", "time_s,frequency_hz,power_mw\n0,50,280\n0.5,NaN,280\n1,50,280\n");
    expect_exit_2(dir.path(), &p, &[], &["line 3", "frequency (`frequency_hz`) is NaN"]);
    let p = w("pu.csv", "time_s,frequency_hz,power_mw\n0,1,280\n0.5,1,280\n1,1,280\n");
    expect_exit_2(dir.path(), &p, &[], &["line 2", "far from the unit's nominal 50 Hz"]);
    // Recording starts 0.2 s before the profile's first window: ΔP has no reference.
    let rows = (8..=30).fold(String::new(), |mut s, i| {
        let _ = writeln!(s, "{},50,280", f64::from(i) / 10.0);
        s
    });
    let p = w("short.csv", &format!("time_s,frequency_hz,power_mw\n{rows}"));
    let profile = bundled("profiles/rocof-2hz-1s.toml");
    expect_exit_2(dir.path(), &p, &["--profile", profile.to_str().unwrap()], &["too few pre-event samples"]);
    let p = w("mapped.csv", "t;f;p\n0;50;280\n");
    expect_exit_2(dir.path(), &p, &["--columns", "time=t,frequency=f,power=P"], &["no column `P`", "t, f, p"]);
}

#[test]
fn csv_options_semicolon_decimal_comma_per_unit_and_mapping() {
    // The synthetic 50/s truth written as a European export: `;`, decimal commas, pu values,
    // other column names. It must score exactly like the plain CSV.
    let dir = tempdir();
    let unit = vs_unit(dir.path());
    let s = synthetic(50.0, false, 1);
    let plain = dir.path().join("plain.csv");
    write_csv(&plain, &s);
    let mut text = String::from("Zeit;f_pu;P_pu;n_pu;Kommentar\n");
    for i in 0..s.t.len() {
        let row = format!("{};{};{};{};ok\n", s.t[i], s.f[i] / F0, s.p[i] / RATED_MW, s.n[i] / 375.0);
        text.push_str(&row.replace('.', ","));
    }
    let euro = dir.path().join("euro.csv");
    std::fs::write(&euro, text).unwrap();
    let u = unit.to_str().unwrap();
    let (_, _, _, a) = score(&["--trace", plain.to_str().unwrap(), "--unit", u], &dir.path().join("a"));
    let (code, out, err, b) = score(
        &[
            "--trace",
            euro.to_str().unwrap(),
            "--unit",
            u,
            "--columns",
            "time=Zeit,frequency=f_pu,power=P_pu,speed=n_pu",
            "--units",
            "frequency=pu,power=pu,speed=pu",
            "--decimal-comma",
        ],
        &dir.path().join("b"),
    );
    assert!(code < 2, "{out}{err}");
    let (a, b) = (a.unwrap(), b.unwrap());
    for (wa, wb) in
        a["cases"][0]["windows"].as_array().unwrap().iter().zip(b["cases"][0]["windows"].as_array().unwrap())
    {
        for m in ["rocof_hz_per_s", "tau_eff_s", "mean_dp_mw", "speed_min_rpm"] {
            let (x, y) = (num(&wa[m]).unwrap(), num(&wb[m]).unwrap());
            // pu → physical multiplies by the base again: a few ulps at most.
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{m}: {x} vs {y}");
        }
    }
    let checks = b["cases"][0]["data_quality"]["checks"].as_array().unwrap();
    assert!(checks.iter().any(|c| c["detail"].as_str().unwrap().contains("`Kommentar` is not numeric")));
}
