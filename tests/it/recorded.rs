//! Recorded profiles: `[grid] recording = "file"` imposes a measured frequency on the modelled
//! unit. It scores like the same samples transcribed into `deviation_hz`, its windows come
//! from event detection, a sweep and `score --profile` take it, and every broken one is refused
//! at load with the profile, the key and the reason (exit 2).

use crate::common::{bin, bundled, rel, Files};
use crate::synth::{Clock, Event, Noise, Onset};
use inertia_score::runner;
use std::fmt::Write as _;

/// A 60-s record at `rate_hz` of a dip with a sigmoid onset (the steep part −0.5 Hz/s for 1 s
/// after 20 s), with `noise_hz` of recorder noise: (time, frequency in Hz).
fn dip(rate_hz: f64, noise_hz: f64) -> (Vec<f64>, Vec<f64>) {
    let event = Event {
        start_s: 20.0,
        rocof_hz_per_s: -0.5,
        onset: Onset::Sigmoid { centre_s: 0.6, width_s: 0.15 },
        curve_s: 1.2,
        steep_s: 1.0,
    };
    let t = Clock { start_s: 0.0, rate_hz, duration_s: 60.0 }.times();
    let mut rng = Noise::new(7);
    let f = t.iter().map(|&x| 50.0 + event.deviation_hz(x) + noise_hz * rng.gauss()).collect();
    (t, f)
}

fn csv_mhz(t: &[f64], f: &[f64]) -> String {
    let mut s = String::from("t,f_mhz,p\n");
    for (a, b) in t.iter().zip(f) {
        let _ = writeln!(s, "{a},{},0", b * 1000.0);
    }
    s
}

const RECORDED: &str = "id = \"recorded-dip\"\ntitle = \"a recorded dip\"\nsource = \"tests/it/recorded.rs\"\n\
                        duration_s = 60.0\nnominal_frequency_hz = 50.0\n\n[grid]\nkind = \"infinite\"\n";

fn recorded(extra: &str) -> String {
    format!(
        "{RECORDED}recording = \"rec.csv\"\ncolumns = \"time=t,frequency=f_mhz\"\nunits = \"frequency=mHz\"\n{extra}"
    )
}

/// The recorded samples as a `deviation_hz` list, as a user would transcribe them.
fn transcribed(t: &[f64], f: &[f64]) -> String {
    let pts: Vec<String> = t.iter().zip(f).map(|(a, b)| format!("[{a:?}, {:?}]", b * 1000.0 / 1000.0 - 50.0)).collect();
    format!("{RECORDED}deviation_hz = [{}]\n", pts.join(", "))
}

fn score(profile: &std::path::Path, unit: &str) -> inertia_metrics::CaseScore {
    let unit = bundled(&format!("units/{unit}.toml"));
    let (u, p, trace) = runner::simulate_files(&unit, profile, 1e-3).unwrap();
    let decl = runner::declaration(&u, None);
    runner::score_profile("case", &trace, &decl, &p, &inertia_metrics::Thresholds::default()).unwrap()
}

#[test]
fn a_recorded_profile_scores_as_its_transcription_with_detected_windows() {
    for rate in [50.0, 1.0] {
        let (t, f) = dip(rate, 0.005);
        let files = Files::new();
        files.write("rec.csv", &csv_mhz(&t, &f));
        let rec = files.write("recorded.toml", &recorded(""));
        let list = files.write("list.toml", &transcribed(&t, &f));
        for unit in ["frades2-fixed-speed", "frades2-dfim-kd8"] {
            let a = score(&rec, unit);
            let b = score(&list, unit);
            assert_eq!(a.windows.len(), 1, "{rate}/s {unit}: one event, no windows on the noise: {:?}", a.windows);
            assert_eq!(a.windows.len(), b.windows.len());
            let (wa, wb) = (&a.windows[0], &b.windows[0]);
            // The window lies on the steep part (20.0 + 1.2 … 22.2 s), within a sample.
            let dt = 1.0 / rate + 0.3;
            assert!(wa.start_s > 20.6 - dt && wa.end_s < 22.2 + dt, "{rate}/s {unit}: window {wa:?}");
            for (x, y) in [(wa.mean_dp_mw, wb.mean_dp_mw), (wa.tau_eff_s, wb.tau_eff_s), (wa.dp_ratio, wb.dp_ratio)] {
                let (x, y) = (x.unwrap(), y.unwrap());
                assert!(rel(x, y) < 1e-9, "{rate}/s {unit}: recorded {x} vs transcribed {y}");
            }
            // The unit follows τ·RoCoF on the recorded ramp (the 50/s record; at 1/s the
            // window holds two samples and the machine's swing dominates).
            if rate == 50.0 {
                let r = wa.dp_ratio.unwrap();
                assert!((0.85..1.15).contains(&r), "{unit}: dp_ratio {r} on a recorded ramp");
            }
        }
    }
}

#[test]
fn run_and_score_and_sweep_take_a_recorded_profile() {
    let (t, f) = dip(50.0, 0.005);
    let files = Files::new();
    files.write("rec.csv", &csv_mhz(&t, &f));
    let rec = files.write("recorded.toml", &recorded(""));
    let unit = bundled("units/frades2-dfim-kd8.toml");
    let suite = files.write(
        "suite.toml",
        &format!(
            "id = \"rec\"\ntitle = \"recorded\"\n[solver]\nstep_s = 0.001\n[[case]]\nunit = \"{}\"\nprofiles = \
             [\"recorded.toml\"]\n",
            unit.display()
        ),
    );
    let out = files.path().join("out");
    let o = bin()
        .args(["run", suite.to_str().unwrap(), "--format", "json", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let scores: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("scores.json")).unwrap()).unwrap();
    assert_eq!(scores["cases"][0]["windows"].as_array().unwrap().len(), 1);

    // The same event scored from the model's own trace with the recorded profile.
    let trace = files.path().join("trace.csv");
    let o = bin()
        .args(["simulate", "--unit", unit.to_str().unwrap(), "--profile", rec.to_str().unwrap()])
        .args(["--out", trace.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin()
        .args([
            "score",
            "--trace",
            trace.to_str().unwrap(),
            "--unit",
            unit.to_str().unwrap(),
            "--profile",
            rec.to_str().unwrap(),
        ])
        .args(["--format", "json", "--out", files.path().join("score").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));

    let o = bin()
        .args(["sweep", "--unit", unit.to_str().unwrap(), "--profile", rec.to_str().unwrap()])
        .args(["--param", "controller.kd_s=4,8", "--out", files.path().join("sweep").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(files.path().join("sweep/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(!csv.contains("invalid"), "{csv}");
}

#[test]
fn broken_recorded_profiles_are_refused_with_key_and_reason() {
    let (t, f) = dip(50.0, 0.0);
    let flat: Vec<f64> = vec![50.0; t.len()];
    let cases: [(&str, String, &str); 8] = [
        (
            "both",
            format!("{}deviation_hz = [[0.0, 0.0], [1.0, 0.0]]\n", recorded("")),
            "give either `deviation_hz` or `recording`",
        ),
        (
            "no nominal",
            recorded("").replace("nominal_frequency_hz = 50.0\n", ""),
            "nominal_frequency_hz: a recorded profile names the nominal frequency",
        ),
        ("missing file", recorded("").replace("rec.csv", "absent.csv"), "grid.recording: cannot read"),
        ("bad mapping", recorded("").replace("time=t", "clock=t"), "grid.columns: unknown key `clock`"),
        (
            "bad unit",
            recorded("").replace("frequency=mHz", "frequency=MHz"),
            "grid.units: `MHz` is not a frequency unit",
        ),
        ("no column", recorded("").replace("frequency=f_mhz", "frequency=f"), "no column `f` for frequency"),
        (
            // Regression: one problem per sample after the end (2 500 lines for a 60-s record
            // at 50/s against a 10-s duration).
            "longer than the run",
            recorded("").replace("duration_s = 60.0", "duration_s = 10.0"),
            "time 10.02 s is after the end of the run at 10 s (first point 0 s + duration_s 10), and 2499 more \
             points are, to 60 s: a duration_s of 60 s covers them all",
        ),
        (
            "columns alone",
            format!("{RECORDED}deviation_hz = [[0.0, 0.0], [1.0, 0.0]]\ncolumns = \"time=t\"\n"),
            "`columns` maps the columns of a `recording`",
        ),
    ];
    for (what, text, message) in cases {
        let files = Files::new();
        files.write("rec.csv", &csv_mhz(&t, &f));
        let p = files.write("recorded.toml", &text);
        let o = bin()
            .args(["simulate", "--unit", bundled("units/frades2-fixed-speed.toml").to_str().unwrap()])
            .args(["--profile", p.to_str().unwrap(), "--out", files.path().join("t.csv").to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(message) && err.contains("recorded.toml"), "{what}: `{message}` not in {err}");
        assert!(err.lines().count() <= 4, "{what}: one problem, not one per sample: {err}");
        assert!(!files.path().join("t.csv").exists(), "{what}: no trace written");
    }
    // A recording without an event may be simulated, but has nothing to score.
    let files = Files::new();
    files.write("rec.csv", &csv_mhz(&t, &flat));
    files.write("recorded.toml", &recorded(""));
    let suite = files.write(
        "suite.toml",
        &format!(
            "id = \"flat\"\ntitle = \"flat\"\n[solver]\nstep_s = 0.001\n[[case]]\nunit = \"{}\"\nprofiles = \
             [\"recorded.toml\"]\n",
            bundled("units/frades2-fixed-speed.toml").display()
        ),
    );
    let o = bin()
        .args(["run", suite.to_str().unwrap(), "--out", files.path().join("out").to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("recorded.toml") && err.contains("no scoring window"), "{err}");
}
