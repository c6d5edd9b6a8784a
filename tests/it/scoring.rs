//! Score the unit, not the scorer (issue 12): material nobody here wrote, made with known truth by
//! tests/it/synth.rs: events on any clock and sample rate, curved onsets, recorded profiles,
//! steepening ramps, overdamped responses, other simulators' recording conventions, a missing
//! speed column. Each test is named after the defect it pins and failed on main at 9d3c722.

use crate::common::*;
use crate::synth::*;
use inertia_metrics::detect::{detect_events, DetectOptions};
use inertia_metrics::window::{baseline, Baseline};
use inertia_metrics::{score_window, ScoreOptions, Thresholds, Trace, Window, WindowKind};
use inertia_score::runner;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

fn bin() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("inertia-score").unwrap()
}

/// Runs `score` and returns (exit code, stderr, scores.json when written).
fn score_cli(args: &[&str], out: &Path) -> (i32, String, Option<Value>) {
    let o = bin().arg("score").args(args).arg("--out").arg(out).output().unwrap();
    let scores = std::fs::read_to_string(out.join("scores.json")).ok().map(|s| serde_json::from_str(&s).unwrap());
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned(), scores)
}

/// The bundled unit's text.
fn unit_text(id: &str) -> String {
    std::fs::read_to_string(bundled(&format!("units/{id}.toml"))).unwrap()
}

// ---------------------------------------------------------------------------------------------
// Event detection independent of absolute time.
// ---------------------------------------------------------------------------------------------

/// Regression: a 2 Hz/s ramp lasting 0.25 s was found when the trace started at 16, 18 or 25 s
/// and missed ("no RoCoF event of at least 0.1000 Hz/s") at 0, 10 or 30 s: the ramp's own start
/// and end edges, 0.25 s apart, were merged into one breakpoint whenever rounding put them a hair
/// closer than the 250 ms window.
#[test]
fn a_ramp_is_found_wherever_it_sits_on_the_clock() {
    let mut missed = Vec::new();
    for rate in [10.0, 50.0, 100.0, 1000.0] {
        for clock in [-1.0, 0.0, 10.0, 16.0, 18.0, 25.0, 30.0, 3600.0] {
            for (len, rocof) in [(0.25, -2.0), (0.25, 0.5), (0.3, -0.5), (1.0, 2.0)] {
                // A start on a sample, and one 0.37 of a sample period off the grid.
                for offset in [0.0, 0.37] {
                    let dt = 1.0 / rate;
                    let start = clock + 2.0 + offset * dt;
                    let ev = Event::ramp(start, rocof, len);
                    let tr = ideal_trace(
                        &ev,
                        &IdealUnit::new(8.0, 0.0, 0.0),
                        &Clock { start_s: clock, rate_hz: rate, duration_s: 5.0 },
                        0.0,
                        0.0,
                        1,
                    );
                    let (w, _) = detect_events(&tr, &DetectOptions::new(50.0));
                    let ok = w.len() == 1
                        && (w[0].start_s - start).abs() <= dt + 1e-9
                        && (w[0].end_s - (start + len)).abs() <= dt + 1e-9;
                    if !ok {
                        missed.push(format!("{rate}/s clock {clock} s, {len} s at {rocof} Hz/s +{offset}: {w:?}"));
                    }
                }
            }
        }
    }
    assert!(missed.is_empty(), "{} of 256 missed or misplaced:\n{}", missed.len(), missed.join("\n"));
}

/// Other tools put the event at t = 0 with the curve from t = −1 s: `score` must work on such a
/// clock, with and without recorder noise, and give what the same samples on a clock from 0 give.
#[test]
fn a_clock_that_starts_at_minus_one_second_scores_like_one_from_zero() {
    let dir = tempfile::tempdir().unwrap();
    let unit = bundled("units/frades2-dfim-kd8.toml");
    let zero = ideal_trace(
        &Event::ramp(1.0, -1.0, 1.0),
        &IdealUnit::new(8.0, 0.05, 0.1),
        &Clock { start_s: 0.0, rate_hz: 1000.0, duration_s: 4.0 },
        0.0,
        0.0,
        3,
    );
    let minus = shifted(&zero, -1.0);
    let mut got = Vec::new();
    for (name, tr, event_s, noisy) in [
        ("zero", zero.clone(), 1.0, false),
        ("minus", minus.clone(), 0.0, false),
        ("minus-noisy", with_noise(&minus, 0.005, 2.8, 3), 0.0, true),
    ] {
        let csv = dir.path().join(format!("{name}.csv"));
        write_csv(&csv, &tr);
        let (code, err, sc) =
            score_cli(&["--trace", csv.to_str().unwrap(), "--unit", unit.to_str().unwrap()], &dir.path().join(name));
        assert!(code == 0 || code == 1, "{name}: exit {code}: {err}");
        let w = &sc.unwrap()["cases"][0]["windows"][0];
        let start = w["start_s"].as_f64().unwrap() - event_s;
        assert!(start.abs() <= if noisy { 3e-3 } else { 1e-9 }, "{name}: window starts {start} s off");
        got.push((w["tau_eff_s"].as_f64().unwrap(), w["response_time_s"].as_f64().unwrap()));
    }
    let (a, b, c) = (got[0], got[1], got[2]);
    assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9, "{a:?} vs {b:?}");
    assert!(rel(c.0, a.0) < 0.02 && (c.1 - a.1).abs() < 0.01, "noisy {c:?} vs clean {a:?}");
}

// ---------------------------------------------------------------------------------------------
// A baseline that ends before the response begins.
// ---------------------------------------------------------------------------------------------

/// Two curved onsets of a real event: the RoCoF rising as 1 − e^{−t/0.3 s} over 1.2 s, and as a
/// sigmoid centred 0.7 s in, before 1 s of steep ramp at 1 Hz/s.
fn curved_events() -> [Event; 2] {
    [
        Event {
            start_s: 2.0,
            rocof_hz_per_s: -1.0,
            onset: Onset::Exponential { tau_s: 0.3 },
            curve_s: 1.2,
            steep_s: 1.0,
        },
        Event {
            start_s: 2.0,
            rocof_hz_per_s: -1.0,
            onset: Onset::Sigmoid { centre_s: 0.7, width_s: 0.15 },
            curve_s: 1.4,
            steep_s: 1.0,
        },
    ]
}

/// Regression: on a real event whose frequency curves in over a second before the steep part, the
/// detected window's 0.5 s pre-event baseline lay already inside the response, and dp_ratio read
/// about half of what the same trace scored with its profile gives. The synchronous machine (a
/// unit that follows τ·df/dt) on both curved onsets, clean and with 5 mHz / 1 % recorder noise:
/// `score` without a profile agrees with `run` with the profile within 2 % on dp_ratio and τ_eff.
#[test]
fn a_curved_onset_keeps_the_pre_event_reference_out_of_the_response() {
    let dir = tempfile::tempdir().unwrap();
    let unit_path = bundled("units/frades2-fixed-speed.toml");
    for (k, ev) in curved_events().iter().enumerate() {
        let pts = ev.profile_points(0.05, 0.0, 10.0);
        let (unit, profile, trace) =
            model_run(&unit_text("frades2-fixed-speed"), &profile_toml("curved", 10.0, &pts), 1e-3);
        let run =
            runner::score_profile("run", &trace, &runner::declaration(&unit, None), &profile, &Thresholds::default())
                .unwrap();
        let (a, _) = ev.steep_span_s();
        let truth = run.windows.iter().find(|w| (w.start_s - a).abs() < 1e-9).expect("the steep window");
        for noise in [false, true] {
            let tr = if noise { with_noise(&trace, 0.005, 2.8, 11 + k as u64) } else { trace.clone() };
            let csv = dir.path().join(format!("curved-{k}-{noise}.csv"));
            write_csv(&csv, &tr);
            let (code, err, sc) = score_cli(
                &["--trace", csv.to_str().unwrap(), "--unit", unit_path.to_str().unwrap()],
                &dir.path().join(format!("out-{k}-{noise}")),
            );
            assert!(code < 2, "{err}");
            let sc = sc.unwrap();
            let case = &sc["cases"][0];
            // The window that holds the steep part.
            let w = case["windows"]
                .as_array()
                .unwrap()
                .iter()
                .find(|w| w["start_s"].as_f64().unwrap() < a + 0.1 && w["end_s"].as_f64().unwrap() > a + 0.5)
                .unwrap_or_else(|| panic!("no detected window over the steep part: {}", case["windows"]));
            for m in ["dp_ratio", "tau_eff_s"] {
                let (got, want) = (w[m].as_f64().unwrap(), truth.metric(m).flatten().unwrap());
                assert!(rel(got, want) < 0.02, "onset {k}, noise {noise}: {m} {got} vs run's {want}");
            }
            // The reference ends before the frequency starts to move.
            let end = case["pre_event"]["end_s"].as_f64().unwrap();
            assert!(end < ev.start_s, "onset {k}: the reference ends at {end} s, the event starts at {} s", ev.start_s);
        }
    }
}

/// The same with a converter unit that lags (the bundled DFIM, K_d = 8 s behind τ_d + τ_c):
/// the detected window, which reaches back into the curve, is scored against the operating point
/// before the event, as if that reference had been given: ΔP within 0.05 MW of that truth.
#[test]
fn a_lagging_unit_on_a_curved_onset_is_scored_against_its_undisturbed_operating_point() {
    for ev in curved_events() {
        let pts = ev.profile_points(0.05, 0.0, 10.0);
        let (unit, _, trace) = model_run(&unit_text("frades2-dfim-kd8"), &profile_toml("curved", 10.0, &pts), 1e-3);
        let decl = runner::declaration(&unit, None);
        let (windows, _) = detect_events(&trace, &DetectOptions::new(50.0));
        let got = runner::score_trace("c", &trace, &decl, "d", &windows, &Thresholds::default()).unwrap();
        // Truth: the operating point over [start − 1 s, start − 0.5 s], long before any response.
        let t = trace.time_s();
        let p0 = inertia_metrics::numeric::mean_over(t, trace.power_mw(), ev.start_s - 1.0, ev.start_s - 0.5);
        let base = baseline(&trace, &windows).unwrap();
        let truth = Baseline { power_mw: p0, ..base };
        for (w, scored) in windows.iter().zip(&got.windows) {
            let want = score_window(&trace, &decl, &truth, w, &ScoreOptions::default());
            let (g, e) = (scored.mean_dp_mw.unwrap(), want.mean_dp_mw.unwrap());
            assert!((g - e).abs() < 0.05, "window {w:?}: mean ΔP {g} vs {e} MW from the undisturbed reference");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// No windows on noise.
// ---------------------------------------------------------------------------------------------

/// A recorded profile: 1 sample/s of a grid frequency with 5 mHz of recorder noise from 2 s to
/// 40 s, and an event at 20 s falling 0.5 Hz/s for 2 s. Every segment of it is a window.
fn recorded_profile() -> String {
    let mut rng = Noise::new(5);
    let mut pts = vec![[0.0, 0.0], [1.0, 0.0]];
    for k in 2..=40 {
        let t = f64::from(k);
        let event = -0.5 * (t - 20.0).clamp(0.0, 2.0);
        pts.push([t, event + 0.005 * rng.gauss()]);
    }
    profile_toml("recorded", 41.0, &pts)
}

/// Regression: a recorded profile produced hundreds of windows with |RoCoF| below 0.01 Hz/s, and
/// their verdicts failed the case. They are listed as not scored, with the reason, and get no
/// verdicts; the event's windows are scored as before. The suite's `[thresholds]
/// min_rocof_hz_per_s` sets the limit, and `score --min-rocof` does too.
#[test]
fn a_recorded_profiles_noise_windows_are_not_scored() {
    let dir = tempfile::tempdir().unwrap();
    let files = Files::new();
    let profile = files.write("recorded.toml", &recorded_profile());
    let unit = bundled("units/frades2-fixed-speed.toml");
    let suite = files.write(
        "suite.toml",
        &format!(
            "id = \"recorded\"\ntitle = \"t\"\n[[case]]\nunit = {:?}\nprofiles = [\"recorded.toml\"]\n\
             [thresholds]\nmin_rocof_hz_per_s = 0.05\n",
            unit.display().to_string()
        ),
    );
    let out = dir.path().join("run");
    let o = bin().arg("run").arg(&suite).arg("--out").arg(&out).args(["--format", "json"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    let sc: Value = serde_json::from_str(&std::fs::read_to_string(out.join("scores.json")).unwrap()).unwrap();
    let case = &sc["cases"][0];
    let windows = case["windows"].as_array().unwrap();
    let spans: Vec<(f64, f64)> =
        windows.iter().map(|w| (w["start_s"].as_f64().unwrap(), w["end_s"].as_f64().unwrap())).collect();
    assert_eq!(spans, [(20.0, 21.0), (21.0, 22.0)], "only the event is scored");
    let unscored = case["not_scored"].as_array().unwrap();
    assert_eq!(unscored.len(), 37, "{unscored:?}");
    for u in unscored {
        let r = u["rocof_hz_per_s"].as_f64().unwrap().abs();
        assert!(
            r < 0.05 && u["reason"].as_str().unwrap().contains("below the minimum scored RoCoF of 0.05 Hz/s"),
            "{u}"
        );
    }
    let verdict_windows: Vec<i64> =
        case["verdicts"].as_array().unwrap().iter().filter_map(|v| v["window"].as_i64()).collect();
    assert!(verdict_windows.iter().all(|&w| w == 0 || w == 1), "{verdict_windows:?}");
    assert!(stdout.contains("37 window(s) not scored"), "{stdout}");
    // `check` reads the new file, unscored windows and all.
    let scores = out.join("scores.json");
    bin().args(["check", "--baseline"]).arg(&scores).arg(&scores).assert().code(0);

    // `score` with the profile: the default minimum (0.1 Hz/s at 50 Hz) gives the same split;
    // --min-rocof above the event's 0.5 Hz/s leaves nothing to score, said so, exit 2.
    let (_, _, trace) = model_run(&unit_text("frades2-fixed-speed"), &recorded_profile(), 1e-3);
    let csv = dir.path().join("rec.csv");
    write_csv(&csv, &trace);
    let args =
        ["--trace", csv.to_str().unwrap(), "--unit", unit.to_str().unwrap(), "--profile", profile.to_str().unwrap()];
    let (code, err, sc) = score_cli(&args, &dir.path().join("s1"));
    assert_eq!(code, 0, "{err}");
    assert_eq!(sc.unwrap()["cases"][0]["windows"].as_array().unwrap().len(), 2);
    let mut high = args.to_vec();
    high.extend(["--min-rocof", "0.6"]);
    let (code, err, _) = score_cli(&high, &dir.path().join("s2"));
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("nothing to score") && err.contains("0.6 Hz/s") && err.contains("the steepest has 0.5"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------------
// Response time on curved ramps.
// ---------------------------------------------------------------------------------------------

/// A steepening ramp: the RoCoF rises linearly from 0 to 2 Hz/s over 1.5 s, then holds; the
/// scored window is [0.3 s, 1.5 s] of it (RoCoF 0.4 → 2 Hz/s).
fn steepening() -> (Event, Window) {
    let ev =
        Event { start_s: 2.0, rocof_hz_per_s: -2.0, onset: Onset::Linear { rise_s: 1.5 }, curve_s: 1.5, steep_s: 0.0 };
    (ev, Window { kind: WindowKind::Ramp, start_s: 2.3, end_s: 3.5 })
}

/// Regression: judged against the window's mean RoCoF, an ideal synchronous machine on a
/// steepening real ramp "responded" after 1.1 s. Against the local (500 ms) RoCoF the synchronous
/// machine and an ideal τ·df/dt unit behind a 20 ms delay respond at once; a slow unit (0.3 s
/// delay, 0.5 s lag) still fails.
#[test]
fn the_response_time_on_a_steepening_ramp_is_judged_against_the_local_rocof() {
    let (ev, w) = steepening();
    let pts = ev.profile_points(0.02, 0.0, 8.0);
    let (unit, _, machine) = model_run(&unit_text("frades2-fixed-speed"), &profile_toml("steep", 8.0, &pts), 1e-3);
    let decl = runner::declaration(&unit, None);
    let sm = runner::score_trace("sm", &machine, &decl, "p", &[w], &Thresholds::default()).unwrap();
    let rt = sm.windows[0].response_time_s.unwrap_or(f64::NAN);
    assert!(rt < 0.1, "synchronous machine: {rt} s {:?}", sm.windows[0].notes);
    let clock = Clock { start_s: 0.0, rate_hz: 1000.0, duration_s: 6.0 };
    let vs = unit_text("frades2-dfim-kd8");
    let vs_unit: inertia_score::config::UnitFile = toml::from_str(&vs).unwrap();
    let vs_decl = runner::declaration(&vs_unit, None);
    for (name, unit, pass) in
        [("ideal", IdealUnit::new(8.0, 0.02, 0.0), true), ("slow", IdealUnit::new(8.0, 0.3, 0.5), false)]
    {
        let tr = ideal_trace(&ev, &unit, &clock, 0.0, 0.0, 1);
        let s = runner::score_trace(name, &tr, &vs_decl, "p", &[w], &Thresholds::default()).unwrap();
        let rt = s.windows[0].response_time_s;
        let verdict = s.verdicts.iter().find(|v| v.metric == "response_time_s").unwrap();
        assert_eq!(verdict.pass, pass, "{name}: {rt:?}");
        if pass {
            // 20 ms behind a RoCoF that grows by 0.4 Hz/s in 0.3 s costs 5 %: met at once.
            assert!(rt.unwrap() < 0.05, "{name}: {rt:?}");
        }
    }
}

/// On a constant ramp the local RoCoF is the window's own, so the response time is the first
/// sample at 90 % of the plain prediction: for a unit behind delay d and lag T, d + T·ln 10.
#[test]
fn on_a_constant_ramp_the_local_definition_is_the_plain_one() {
    let ev = Event::ramp(1.0, -2.0, 1.0);
    let tr = ideal_trace(
        &ev,
        &IdealUnit::new(8.0, 0.1, 0.2),
        &Clock { start_s: 0.0, rate_hz: 1000.0, duration_s: 4.0 },
        0.0,
        0.0,
        1,
    );
    let w = Window { kind: WindowKind::Ramp, start_s: 1.0, end_s: 2.0 };
    let b = baseline(&tr, &[w]).unwrap();
    let unit = runner::declaration(&toml::from_str(&unit_text("frades2-dfim-kd8")).unwrap(), None);
    let s = score_window(&tr, &unit, &b, &w, &ScoreOptions::default());
    // X-Val: analytic, the first sample at or after 0.1 + 0.2·ln 10 = 0.5605 s.
    assert_eq!(s.response_time_s, Some(0.561));
}

// ---------------------------------------------------------------------------------------------
// Oscillation: only when there is one, and accurate.
// ---------------------------------------------------------------------------------------------

/// Regression: a 1.80 Hz mode at ζ 0.43 was reported on an overdamped curve. The bundled
/// machine with ζ = 1.2 (overdamped: no swing at all) and ζ = 0.9 (0.69 Hz damped, two thirds of
/// a cycle in the 1 s window) gets `null` with the reason; with ζ = 0.7 the swing is there (an
/// overshoot of 5 %, 1.13 Hz) and is reported.
#[test]
fn an_overdamped_response_has_no_oscillation() {
    let p = std::fs::read_to_string(bundled("profiles/rocof-1hz-1s.toml")).unwrap();
    for (zeta, present) in [(1.2_f64, false), (0.9, false), (0.7, true)] {
        let u = fixed_speed_unit(&[("damping_ratio = 0.2", &format!("damping_ratio = {zeta}"))]);
        let (c, _) = run_case(&u, &p, 1e-3);
        for w in &c.windows {
            assert_eq!(w.oscillation_hz.is_some(), present, "ζ {zeta}: {:?} {:?}", w.oscillation_hz, w.notes);
            if present {
                // X-Val: model-spec §8.2 f_n = 1.587 Hz; damped f_n·√(1 − 0.7²) = 1.133 Hz.
                assert!(rel(w.oscillation_hz.unwrap(), 1.587 * (1.0 - zeta * zeta).sqrt()) < 0.05, "{w:?}");
                assert!((w.damping_ratio.unwrap() - zeta).abs() < 0.03, "{w:?}");
            } else {
                assert!(w.damping_ratio.is_none());
                assert!(
                    w.notes.iter().any(|n| n.starts_with("oscillation_hz, damping_ratio: no oscillation")),
                    "{:?}",
                    w.notes
                );
            }
        }
    }
}

/// Regression: 1.04 and 0.66 Hz modes were reported on real windows where the machine's mode is
/// 1.55 Hz. On noise alone (a recorder's 1 % power noise on a flat response, no swing) and on a
/// smooth first-order response (an ideal unit behind a 0.2 s lag, scored as a fixed-speed unit),
/// nothing is reported.
#[test]
fn noise_and_smooth_responses_have_no_oscillation() {
    let fixed = runner::declaration(&toml::from_str(&unit_text("frades2-fixed-speed")).unwrap(), None);
    let clock = Clock { start_s: 0.0, rate_hz: 1000.0, duration_s: 4.0 };
    let w = Window { kind: WindowKind::Ramp, start_s: 1.0, end_s: 2.0 };
    for (name, unit, noise) in [
        ("noise on no response", IdealUnit::new(0.0, 0.0, 0.0), 2.8),
        ("lagging response", IdealUnit::new(7.9, 0.05, 0.2), 0.0),
        ("lagging response with noise", IdealUnit::new(7.9, 0.05, 0.2), 2.8),
    ] {
        for seed in 1..=4 {
            let tr = ideal_trace(&Event::ramp(1.0, -1.0, 1.0), &unit, &clock, 0.005, noise, seed);
            let s = score_window(&tr, &fixed, &baseline(&tr, &[w]).unwrap(), &w, &ScoreOptions::default());
            assert!(
                s.oscillation_hz.is_none(),
                "{name}, seed {seed}: {:?} Hz at ζ {:?}",
                s.oscillation_hz,
                s.damping_ratio
            );
        }
    }
}

/// The classical machine on an infinite bus: its damped mode f_n·√(1 − ζ²) follows from its data
/// (the model's small-signal f_n and the configured ζ = 0.2). On a straight 0.5 Hz/s ramp, and on a
/// ramp that steepens from 0.2 to 0.6 Hz/s as the square of time (a curved background under the
/// swing, which a straight-line background bent by 1 %), the fit is within 0.5 % of it.
#[test]
fn the_swing_of_the_machine_on_an_infinite_bus_is_its_analytic_mode() {
    let text = unit_text("frades2-fixed-speed");
    let straight = Event::ramp(1.0, -0.5, 2.0);
    let curved = Event {
        start_s: 1.0,
        rocof_hz_per_s: -0.6,
        onset: Onset::Accelerating { initial: 1.0 / 3.0, rise_s: 1.5 },
        curve_s: 1.5,
        steep_s: 0.0,
    };
    for (name, ev, w) in [("straight", straight, (1.0, 3.0)), ("curved", curved, (1.0, 2.5))] {
        let pts = ev.profile_points(0.01, 0.0, 8.0);
        let mut toml_p = profile_toml("swing", 8.0, &pts);
        let _ = std::fmt::Write::write_fmt(
            &mut toml_p,
            format_args!("[[window]]\nstart_s = {:?}\nend_s = {:?}\n", w.0, w.1),
        );
        let (unit, profile, trace) = model_run(&text, &toml_p, 1e-3);
        let m = inertia_score::model::build_case(&unit, &profile, 1e-3).unwrap();
        let f_d = m.natural_frequency_hz().unwrap() * (1.0 - 0.2_f64.powi(2)).sqrt();
        let c = runner::score_profile("c", &trace, &runner::declaration(&unit, None), &profile, &Thresholds::default())
            .unwrap();
        let got = c.windows[0].oscillation_hz.unwrap_or_else(|| panic!("{name}: {:?}", c.windows[0].notes));
        // X-Val: analytic, the model's small-signal mode with the configured ζ = 0.2.
        assert!(rel(got, f_d) < 0.005, "{name}: {got} Hz vs {f_d} Hz");
        assert!((c.windows[0].damping_ratio.unwrap() - 0.2).abs() < 0.01, "{name}: {:?}", c.windows[0].damping_ratio);
    }
}

/// The network island's swing on a small load step (±1 %, where the small-signal mode holds):
/// within 0.5 % of the network's analytic mode (ANDES's eigenvalue analysis of the same network:
/// 1.5957 Hz undamped, ζ 0.201). On the ±20 % steps the swing runs at 1.53 / 1.58 Hz: the machine
/// then swings about an operating point 64 MW away, whose mode is that much slower or faster.
#[test]
fn the_island_swing_on_a_small_step_is_the_networks_small_signal_mode() {
    let unit_text = fixed_speed_unit(&[]);
    let base = std::fs::read_to_string(bundled("profiles/island-load-plus20.toml")).unwrap();
    for step in ["0.01", "-0.01"] {
        let p = base.replacen("load_step_pu = 0.20", &format!("load_step_pu = {step}"), 1);
        let (unit, profile, trace) = model_run(&unit_text, &p, 1e-3);
        // A 44 MW step moves the frequency by 0.054 Hz/s: below the default minimum scored RoCoF.
        let thresholds = Thresholds { min_rocof_hz_per_s: Some(0.01), ..Thresholds::default() };
        let c = runner::score_profile("c", &trace, &runner::declaration(&unit, None), &profile, &thresholds).unwrap();
        let f_n = inertia_score::model::build_case(&unit, &profile, 1e-3).unwrap().natural_frequency_hz().unwrap();
        let w = &c.windows[0];
        let (f_d, zeta) = (w.oscillation_hz.unwrap(), w.damping_ratio.unwrap());
        // X-Val: ANDES eigenvalue analysis of the network island, 1.5957 Hz undamped (the model's
        // own small-signal f_n is checked against it), ζ 0.201.
        assert!(rel(f_n, 1.5957) < 0.005, "model f_n {f_n}");
        assert!(rel(f_d / (1.0 - zeta * zeta).sqrt(), f_n) < 0.005, "step {step}: {f_d} Hz at ζ {zeta} vs f_n {f_n}");
        assert!((zeta - 0.201).abs() < 0.01, "step {step}: ζ {zeta}");
    }
}

// ---------------------------------------------------------------------------------------------
// Other simulators' conventions.
// ---------------------------------------------------------------------------------------------

/// ANDES's convention: the sample at the switching instant holds the pre-switch power, and the
/// jump appears one sample later (a trace cannot hold two samples at one time).
fn andes_convention(trace: &Trace, step_s: f64) -> Trace {
    let t = trace.time_s();
    let k = t.iter().position(|&x| x == step_s).expect("a sample at the step");
    let mut p = trace.power_mw().to_vec();
    p[k] = p[k - 1];
    Trace::new(t.to_vec(), trace.frequency_hz().to_vec(), p)
        .unwrap()
        .with_speed(trace.speed_rpm().unwrap().to_vec())
        .unwrap()
}

/// Regression: at ANDES's default 30 samples/s `rocof_initial_hz_per_s` was always null, and the
/// 10 ms box means of the mode fit (and the window's integral) picked up the jump that ANDES
/// records one sample after the switching instant. The +20 % load step on the network island,
/// recorded both ways at 1000 and at 30 samples/s, scores like this tool's own 1 kHz trace: the
/// initial RoCoF from the step's instant and the first sample after it, the mean ΔP with the
/// jump at the instant, the mode from the first sample that shows the jump.
#[test]
fn a_load_step_recorded_at_its_instant_either_way_scores_alike_at_30_per_s() {
    let island = std::fs::read_to_string(bundled("profiles/island-load-plus20.toml")).unwrap();
    let (unit, profile, trace) = model_run(&fixed_speed_unit(&[]), &island, 1e-3);
    let decl = runner::declaration(&unit, None);
    let score = |tr: &Trace| {
        runner::score_profile("c", tr, &decl, &profile, &Thresholds::default()).unwrap().windows[0].clone()
    };
    let reference = score(&trace);
    let fast_andes = andes_convention(&trace, 1.0);
    let slow = resampled(&trace, 30.0);
    let slow_andes = andes_convention(&slow, 1.0);
    for (name, tr, tol_rocof, tol_mean) in [
        ("ANDES 1000/s", &fast_andes, 1e-3, 1e-3),
        ("this tool 30/s", &slow, 0.03, 3e-3),
        ("ANDES 30/s", &slow_andes, 0.03, 3e-3),
    ] {
        let w = score(tr);
        let r0 = w.rocof_initial_hz_per_s.unwrap_or_else(|| panic!("{name}: {:?}", w.notes));
        assert!(
            rel(r0, reference.rocof_initial_hz_per_s.unwrap()) < tol_rocof,
            "{name}: initial RoCoF {r0} vs {:?}",
            reference.rocof_initial_hz_per_s
        );
        assert!(
            rel(w.mean_dp_mw.unwrap(), reference.mean_dp_mw.unwrap()) < tol_mean,
            "{name}: mean ΔP {:?} vs {:?}",
            w.mean_dp_mw,
            reference.mean_dp_mw
        );
        let f = w.oscillation_hz.unwrap_or_else(|| panic!("{name}: {:?}", w.notes));
        assert!(rel(f, reference.oscillation_hz.unwrap()) < 0.005, "{name}: {f} Hz vs {:?}", reference.oscillation_hz);
        // The machine's power jumps with the load: a response at the switching instant.
        assert_eq!(w.response_time_s, Some(0.0), "{name}");
    }
    // Fewer than one sample within 100 ms of the step: null, with the reason.
    let coarse = resampled(&trace, 5.0);
    let w = score(&coarse);
    assert!(w.rocof_initial_hz_per_s.is_none());
    assert!(w.notes.iter().any(|n| n.starts_with("rocof_initial_hz_per_s: no sample within 0.1 s")), "{:?}", w.notes);
}

// ---------------------------------------------------------------------------------------------
// Warnings that mean something; a missing measurement is not a pass.
// ---------------------------------------------------------------------------------------------

fn check_of<'a>(sc: &'a Value, name: &str) -> &'a Value {
    sc["cases"][0]["data_quality"]["checks"].as_array().unwrap().iter().find(|c| c["check"] == name).unwrap()
}

/// Regression: "holds its extreme for 3 samples" fired on a flat pre-event start. A unit behind
/// a 0.1 s delay starts every window flat: no clipping. The pump unit at 2 Hz/s rising, whose
/// power is held at the converter's −420 MW for 0.88 s, is clipping, and the warning says where
/// the limit comes from.
#[test]
fn clipping_is_a_value_held_at_a_declared_limit_not_a_steady_signal() {
    let dir = tempfile::tempdir().unwrap();
    let unit = bundled("units/frades2-dfim-kd8.toml");
    let tr = ideal_trace(
        &Event::ramp(1.0, -1.0, 1.0),
        &IdealUnit::new(8.0, 0.1, 0.05),
        &Clock { start_s: 0.0, rate_hz: 1000.0, duration_s: 4.0 },
        0.0,
        0.0,
        1,
    );
    let csv = dir.path().join("delayed.csv");
    write_csv(&csv, &tr);
    let (code, err, sc) =
        score_cli(&["--trace", csv.to_str().unwrap(), "--unit", unit.to_str().unwrap()], &dir.path().join("a"));
    assert!(code < 2, "{err}");
    let clip = check_of(sc.as_ref().unwrap(), "clipping").clone();
    assert_eq!(clip["status"], "pass", "{clip}");

    let pump = simulated_csv(dir.path(), "frades2-dfim-pump-kd8", "rocof-2hz-1s");
    let (pump_unit, profile) = (bundled("units/frades2-dfim-pump-kd8.toml"), bundled("profiles/rocof-2hz-1s.toml"));
    let (code, err, sc) = score_cli(
        &[
            "--trace",
            pump.to_str().unwrap(),
            "--unit",
            pump_unit.to_str().unwrap(),
            "--profile",
            profile.to_str().unwrap(),
        ],
        &dir.path().join("b"),
    );
    assert_eq!(code, 1, "{err}");
    let clip = check_of(sc.as_ref().unwrap(), "clipping").clone();
    assert_eq!(clip["status"], "warn", "{clip}");
    let detail = clip["detail"].as_str().unwrap();
    assert!(
        detail.contains("`power_mw` held at -420 (the converter's power range in the unit file)")
            && detail.contains("window 1"),
        "{detail}"
    );
}

/// Regression: a variable-speed unit scored with `speed=none` dropped its speed-margin verdict
/// and passed `speed_limit_violations = 0` with no speed measured. The verdicts stay, `null`,
/// with "no speed measured", and fail: what cannot be shown is not met.
#[test]
fn a_speed_not_measured_fails_its_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let csv = simulated_csv(dir.path(), "frades2-dfim-kd8", "rocof-0.5hz-2s");
    let unit = bundled("units/frades2-dfim-kd8.toml");
    let base = ["--trace", csv.to_str().unwrap(), "--unit", unit.to_str().unwrap()];
    let (code, err, _) = score_cli(&base, &dir.path().join("with"));
    assert_eq!(code, 0, "with speed every verdict passes: {err}");
    let mut none = base.to_vec();
    none.extend(["--columns", "speed=none"]);
    let (code, err, sc) = score_cli(&none, &dir.path().join("without"));
    assert_eq!(code, 1, "{err}");
    let case = &sc.unwrap()["cases"][0];
    let verdicts = case["verdicts"].as_array().unwrap();
    for (metric, count) in [("speed_margin_use_transient", 2), ("speed_limit_violations", 1)] {
        let vs: Vec<&Value> = verdicts.iter().filter(|v| v["metric"] == metric).collect();
        assert_eq!(vs.len(), count, "{metric}: {verdicts:?}");
        assert!(vs.iter().all(|v| v["value"].is_null() && v["pass"] == false), "{vs:?}");
    }
    let notes = case["windows"][0]["notes"].as_array().unwrap();
    assert!(notes.iter().any(|n| n.as_str().unwrap().contains("no speed measured")), "{notes:?}");
    assert!(verdicts.iter().filter(|v| v["pass"] == false).all(|v| v["value"].is_null()), "{verdicts:?}");
}

/// A chain of events: a −0.5 Hz/s drop at 100 s, ±0.15 Hz/s ramps every 20 s from 120 to 380 s,
/// the unit redispatched from 280 to 300 MW between 200 and 300 s, and another −0.5 Hz/s drop at
/// 400 s; the unit answers every ramp with τ·RoCoF exactly. Every window away from the
/// redispatch reads the unit's τ_eff, and the last drop's reference is taken at most 30 s before
/// it, not before the first. Failed on 50ee81e:
/// every window within 30 s of the previous one shared the reference of 99 s, and the last drop
/// read τ_eff 12.8 for 7.9 (the small ramps after the redispatch −8.8).
#[test]
fn a_chain_of_events_does_not_carry_the_first_reference_on_for_minutes() {
    let dir = tempfile::tempdir().unwrap();
    let (tau, pr, f0) = (7.9, 400.0, 50.0);
    let mut ramps: Vec<(f64, f64)> = vec![(100.0, -0.5)];
    for (k, start) in (120..=380).step_by(20).enumerate() {
        ramps.push((f64::from(start), if k % 2 == 0 { 0.15 } else { -0.15 }));
    }
    ramps.push((400.0, -0.5));
    let rocof = |x: f64| ramps.iter().filter(|(s, _)| x >= *s && x < s + 1.0).map(|(_, r)| r).sum::<f64>();
    let dev = |x: f64| ramps.iter().map(|(s, r)| r * (x - s).clamp(0.0, 1.0)).sum::<f64>();
    let mut csv = String::from("time_s,frequency_hz,power_mw\n");
    for i in 0..=(450 * 50) {
        let x = f64::from(i) / 50.0;
        let dispatch = 280.0 + 20.0 * ((x - 200.0) / 100.0).clamp(0.0, 1.0);
        let p = dispatch - tau * rocof(x) / f0 * pr;
        let _ = writeln!(csv, "{x},{},{p}", f0 + dev(x));
    }
    let rec = dir.path().join("chain.csv");
    std::fs::write(&rec, csv).unwrap();
    let unit = bundled("units/frades2-fixed-speed.toml");
    let (code, err, sc) = score_cli(
        &["--trace", rec.to_str().unwrap(), "--unit", unit.to_str().unwrap(), "--format", "json"],
        &dir.path().join("o"),
    );
    assert!(code < 2, "{err}");
    let sc = sc.unwrap();
    let windows = sc["cases"][0]["windows"].as_array().unwrap();
    assert_eq!(windows.len(), ramps.len(), "{windows:?}");
    // Outside the redispatch and the 30 s after it (a reference up to 30 s old reads what the
    // unit was redispatched by since), every window reads the unit's τ.
    for w in windows {
        let (start, t) = (w["start_s"].as_f64().unwrap(), w["tau_eff_s"].as_f64().unwrap());
        if !(200.0..340.0).contains(&start) {
            assert!((t / tau - 1.0).abs() < 0.02, "window at {start} s: τ_eff {t}");
        }
    }
    let last = windows.last().unwrap();
    let note = last["notes"].as_array().unwrap().iter().filter_map(Value::as_str).find(|n| n.contains("reference"));
    assert!(note.is_some_and(|n| n.contains("not from the first event's")), "{last}");
}

/// A record whose first detected event starts 0.2 s in (too early for its 0.5 s pre-event
/// reference) scores its other events and lists that one as not scored, with the reason. On
/// e67e2e2 the whole record exited 2 ("too few pre-event samples") and hid the real event.
#[test]
fn an_event_too_early_for_its_reference_is_not_scored_and_the_rest_are() {
    let dir = tempfile::tempdir().unwrap();
    let (tau, pr, f0) = (7.9, 400.0, 50.0);
    let ramps = [(0.2, 0.05, 0.6), (60.0, -0.5, 1.0)];
    let rocof = |x: f64| ramps.iter().filter(|(s, _, l)| x >= *s && x < s + l).map(|(_, r, _)| r).sum::<f64>();
    let dev = |x: f64| ramps.iter().map(|(s, r, l)| r * (x - s).clamp(0.0, *l)).sum::<f64>();
    let mut csv = String::from("time_s,frequency_hz,power_mw\n");
    for i in 0..=(120 * 50) {
        let x = f64::from(i) / 50.0;
        let _ = writeln!(csv, "{x},{},{}", f0 + dev(x), 280.0 - tau * rocof(x) / f0 * pr);
    }
    let rec = dir.path().join("early.csv");
    std::fs::write(&rec, csv).unwrap();
    let unit = bundled("units/frades2-fixed-speed.toml");
    let (code, err, sc) = score_cli(
        &[
            "--trace",
            rec.to_str().unwrap(),
            "--unit",
            unit.to_str().unwrap(),
            "--format",
            "json",
            "--min-rocof",
            "0.02",
        ],
        &dir.path().join("o"),
    );
    assert!(code < 2, "{err}");
    let case = &sc.unwrap()["cases"][0];
    let windows = case["windows"].as_array().unwrap();
    assert_eq!(windows.len(), 1, "{windows:?}");
    assert!((windows[0]["start_s"].as_f64().unwrap() - 60.0).abs() < 0.03, "{windows:?}");
    assert!((windows[0]["tau_eff_s"].as_f64().unwrap() / tau - 1.0).abs() < 0.02, "{windows:?}");
    let early = case["not_scored"].as_array().unwrap();
    assert!(
        early.iter().any(|w| w["start_s"].as_f64().unwrap() < 1.0
            && w["reason"].as_str().unwrap().contains("no pre-event reference for this event")),
        "{early:?}"
    );
}
