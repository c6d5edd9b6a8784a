//! Throughput benchmarks: `cargo bench --bench throughput`.
//!
//! divan rather than criterion: one attribute per benchmark, `args` for the thread counts and an
//! items counter that prints cases/s directly, far fewer dependencies to build on a 2-core
//! machine (criterion pulls plotters with default features, rayon, regex, …), and its statistics
//! (fastest/slowest/median/mean over samples) are enough for throughput figures; we do not need
//! criterion's change detection, since regressions of *scores* are what `check` gates.
//!
//! Each kind of case is one function calling [`bench_case`] with a unit and a profile of
//! test-profiles/. Cases are 10 s of simulated time at the suite's 1 ms step, the throughput
//! target's definition (issue 7: a 10-s DFIM case in under 2 ms).
//!
//! `phasors_10s_at_10khz`: 10 s of three voltages and three currents at 10 kHz turned into
//! phasors, frequency, RoCoF, P and Q (issue 18: under 50 ms on one core).

use divan::counter::ItemsCount;
use divan::Bencher;
use inertia_metrics::detect::{detect_events, DetectOptions};
use inertia_metrics::{Thresholds, Trace};
use inertia_score::config::{ProfileFile, UnitFile};
use inertia_score::model::build_case;
use inertia_score::report::{write_run, Formats};
use inertia_score::runner::{declaration, recycle, run_suite, score_profile, score_trace, simulate_model};
use inertia_score::sweep::{Param, SweepSpec};
use std::path::PathBuf;

fn main() {
    divan::main();
}

const STEP_S: f64 = 1e-3;
const CASE_S: f64 = 10.0;

fn profiles() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("test-profiles")
}

/// A unit and a profile, loaded once, with the profile cut to 10 s.
struct Case {
    unit: UnitFile,
    profile: ProfileFile,
}

fn load(unit: &str, profile: &str) -> Case {
    let unit = UnitFile::load(&profiles().join(unit)).expect("bundled unit loads");
    let mut profile = ProfileFile::load(&profiles().join(profile)).expect("bundled profile loads");
    profile.duration_s = CASE_S;
    Case { unit, profile }
}

/// Assemble and integrate one case.
fn simulate(c: &Case) -> Trace {
    let mut model = build_case(&c.unit, &c.profile, STEP_S).expect("bundled case builds");
    simulate_model(model.as_mut(), &c.profile, STEP_S).expect("the bundled cases simulate")
}

/// Score one simulated case as `run` does.
fn score(c: &Case, trace: &Trace) -> inertia_metrics::CaseScore {
    score_profile("bench", trace, &declaration(&c.unit, None), &c.profile, &Thresholds::default())
        .expect("bundled case scores")
}

/// Assemble, simulate and score one case: what one point of a sweep costs, its trace's buffers
/// kept for the next case as a sweep keeps them ([`recycle`]). Freed instead, the trace is
/// faulted in afresh whenever glibc trims its heap, which depends on where the run's other
/// allocations happen to lie: the same code took its 10-s fixed-speed case in 0.72 ms in one
/// build and 1.03 ms in another.
fn run_case(c: &Case) -> inertia_metrics::CaseScore {
    let trace = simulate(c);
    let score = score(c, &trace);
    recycle(trace);
    score
}

/// Benchmarks the simulation of one case alone (assembly and integration, no scoring), its
/// buffers recycled as in [`run_case`].
fn bench_simulate(b: Bencher, unit: &str, profile: &str) {
    let c = load(unit, profile);
    b.bench(|| recycle(simulate(&c)));
}

/// Benchmarks the scoring of one already simulated case alone.
fn bench_score(b: Bencher, unit: &str, profile: &str) {
    let c = load(unit, profile);
    let trace = simulate(&c);
    b.bench(|| score(&c, &trace));
}

/// Benchmarks one kind of case end to end.
fn bench_case(b: Bencher, unit: &str, profile: &str) {
    let c = load(unit, profile);
    b.counter(ItemsCount::new(1_usize)).bench(|| run_case(&c));
}

#[divan::bench]
fn case_fixed_speed(b: Bencher) {
    bench_case(b, "units/frades2-fixed-speed.toml", "profiles/rocof-2hz-1s.toml");
}

/// The variable-speed unit with its waterway, governor and grid-support controller (the issue's
/// throughput target: 10 s at 1 ms in under 2 ms).
#[divan::bench]
fn case_dfim_waterway(b: Bencher) {
    bench_case(b, "units/frades2-dfim-kd8.toml", "profiles/rocof-2hz-1s.toml");
}

/// The DFIM case's simulation alone.
#[divan::bench]
fn dfim_simulate_only(b: Bencher) {
    bench_simulate(b, "units/frades2-dfim-kd8.toml", "profiles/rocof-2hz-1s.toml");
}

/// The DFIM case's scoring alone.
#[divan::bench]
fn dfim_score_only(b: Bencher) {
    bench_score(b, "units/frades2-dfim-kd8.toml", "profiles/rocof-2hz-1s.toml");
}

/// The two-unit hydraulic short circuit on the shared waterway.
#[divan::bench]
fn case_dfim_hsc_station(b: Bencher) {
    bench_case(b, "units/frades2-hsc-kd8.toml", "profiles/rocof-2hz-1s.toml");
}

/// The DFIM on the aggregated island (grid speed, governor and load as states).
#[divan::bench]
fn case_islanded_dfim(b: Bencher) {
    bench_case(b, "units/frades2-dfim-kd8.toml", "profiles/island-load-plus20.toml");
}

/// The fixed-speed machine on the network island: a Newton solution of the load bus at every
/// right-hand-side evaluation.
#[divan::bench]
fn case_islanded_fixed_speed_network(b: Bencher) {
    bench_case(b, "units/frades2-fixed-speed.toml", "profiles/island-load-plus20.toml");
}

/// The fixed-speed case split into its two halves, to say what bounds it.
#[divan::bench]
fn fixed_speed_simulate_only(b: Bencher) {
    bench_simulate(b, "units/frades2-fixed-speed.toml", "profiles/rocof-2hz-1s.toml");
}

#[divan::bench]
fn fixed_speed_score_only(b: Bencher) {
    bench_score(b, "units/frades2-fixed-speed.toml", "profiles/rocof-2hz-1s.toml");
}

/// The whole bundled suite as `run` does it: load, simulate, score, write scores.json and the
/// traces, without plots.
#[divan::bench(sample_count = 10)]
fn suite_without_plots(b: Bencher) {
    suite(b, Formats { csv: true, png: false, html: false });
}

/// The same with every report: PNG plots and HTML pages with inline SVG.
#[divan::bench(sample_count = 10)]
fn suite_with_plots(b: Bencher) {
    suite(b, Formats::ALL);
}

/// Only the reports of an already simulated suite: what the plots and pages cost on their own.
#[divan::bench(sample_count = 10)]
fn suite_reports_only(b: Bencher) {
    let run = run_suite(&profiles().join("suites/frades2-paper.toml")).expect("bundled suite runs");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = dir.path().join("report");
    b.bench(|| write_run(&run, &out, Formats { csv: false, png: true, html: true }).expect("reports write"));
}

fn suite(b: Bencher, formats: Formats) {
    let suite = profiles().join("suites/frades2-paper.toml");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = dir.path().join("report");
    b.bench(|| {
        let run = run_suite(&suite).expect("bundled suite runs");
        write_run(&run, &out, formats).expect("reports write")
    });
}

/// A sweep of the ten-second grid points `params` span, of `unit` on the 2 Hz/s ramp, timed in
/// cases/s on a rayon pool of `threads`.
fn bench_sweep(b: Bencher, threads: usize, unit: &str, params: [&str; 3]) {
    let spec = SweepSpec {
        unit_path: profiles().join(unit),
        profile_path: profiles().join("profiles/rocof-2hz-1s.toml"),
        step_s: STEP_S,
        params: params.iter().map(|p| Param::parse(p).expect("valid parameter")).collect(),
        metrics: Vec::new(),
        heatmap: None,
    };
    let points: usize = spec.params.iter().map(|p| p.values.len()).product();
    b.counter(ItemsCount::new(points))
        .bench(|| inertia_score::sweep::run(&spec, None, Some(threads), &|| {}).expect("sweep runs"));
}

/// Sweep throughput in cases/s on 1 and 2 threads: the fixed-speed case, 4 damping ratios × 2
/// RoCoFs.
#[divan::bench(args = [1, 2], sample_count = 10)]
fn sweep_cases_per_second(b: Bencher, threads: usize) {
    let params = ["machine.damping_ratio=0.1,0.15,0.2,0.25", "rocof=1,2", "profile.duration_s=10"];
    bench_sweep(b, threads, "units/frades2-fixed-speed.toml", params);
}

/// The issue-16 sweep target (≥ 100 000 ten-second DFIM cases per minute on 2 threads): the DFIM
/// case, 4 values of K_d × 2 RoCoFs, on 1 and 2 threads.
#[divan::bench(args = [1, 2], sample_count = 10)]
fn sweep_dfim_cases_per_second(b: Bencher, threads: usize) {
    bench_sweep(
        b,
        threads,
        "units/frades2-dfim-kd8.toml",
        ["controller.kd_s=2,4,6,8", "rocof=1,2", "profile.duration_s=10"],
    );
}

/// The same target on a sweep of 128 points (64 values of K_d × 2 RoCoFs): a sweep's steady
/// rate, where the 8-point one also pays, per 8 cases, for reading the files, starting the pool's
/// threads and their first case's fresh columns.
#[divan::bench(args = [2], sample_count = 10)]
fn sweep_dfim_128_points_cases_per_second(b: Bencher, threads: usize) {
    bench_sweep(
        b,
        threads,
        "units/frades2-dfim-kd8.toml",
        ["controller.kd_s=2:8:64", "rocof=1,2", "profile.duration_s=10"],
    );
}

/// A 1-hour recording at 50 samples/s (180 000 rows): 5 mHz frequency noise and 1 % power noise,
/// and 20 events 180 s apart, each a fall of 1 Hz/s for 1 s, a hold of 5 s and a rise back, met
/// by a τ = 8 s response behind a 0.1 s delay and a 0.2 s lag, with the rotor speed dipping.
fn hour_recording() -> Trace {
    let fs = 50.0;
    let n = 3600 * 50;
    let mut state = 0x2545_F491_4F6C_DD1D_u64;
    let mut gauss = move || {
        (0..12)
            .map(|_| {
                state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            })
            .sum::<f64>()
            - 6.0
    };
    let event = |t: f64| {
        let s = (t - 60.0).rem_euclid(180.0);
        if (t - 60.0) < 0.0 || t > 60.0 + 20.0 * 180.0 {
            (0.0, 0.0)
        } else if s < 1.0 {
            (-s, -1.0)
        } else if s < 6.0 {
            (-1.0, 0.0)
        } else if s < 7.0 {
            (-1.0 + (s - 6.0), 1.0)
        } else {
            (0.0, 0.0)
        }
    };
    let (mut t, mut f, mut p, mut speed) = (Vec::with_capacity(n), Vec::new(), Vec::new(), Vec::new());
    let mut lagged = 0.0;
    for i in 0..n {
        let x = i as f64 / fs;
        let (dev, _) = event(x);
        let (_, rocof_delayed) = event(x - 0.1);
        let target = 8.0 * (-rocof_delayed) / 50.0 * 400.0;
        lagged += (target - lagged) * (1.0 - (-1.0 / (fs * 0.2)).exp());
        t.push(x);
        f.push(50.0 + dev + 0.005 * gauss());
        p.push(280.0 + lagged + 2.8 * gauss());
        speed.push(365.0 + 8.0 * dev);
    }
    Trace::new(t, f, p).and_then(|tr| tr.with_speed(speed)).expect("a valid recording")
}

/// Scoring the 1-hour recording as `score` does without a profile: event detection over the
/// whole record, then every window's metrics, the flags and the verdicts (issue 12's target: under
/// 1 s on one core).
#[divan::bench(sample_count = 10)]
fn score_one_hour_recording_with_20_events(b: Bencher) {
    let trace = hour_recording();
    let unit = UnitFile::load(&profiles().join("units/frades2-dfim-kd8.toml")).expect("bundled unit loads");
    let decl = declaration(&unit, None);
    b.bench(|| {
        let (windows, _) = detect_events(&trace, &DetectOptions::new(decl.nominal_frequency_hz));
        let score = score_trace("hour", &trace, &decl, "detected", &windows, &Thresholds::default()).expect("scores");
        assert_eq!(score.windows.len() + score.not_scored.len(), 40, "two ramps per event");
        score
    });
}

/// The same at a detection threshold within the recorder's noise (`score --min-rocof 0.01`:
/// 0.01 Hz/s, where the 500 ms RoCoF of the 5 mHz noise has σ = 0.007 Hz/s).
#[divan::bench(sample_count = 10)]
fn score_one_hour_recording_at_a_threshold_within_the_noise(b: Bencher) {
    let trace = hour_recording();
    let unit = UnitFile::load(&profiles().join("units/frades2-dfim-kd8.toml")).expect("bundled unit loads");
    let decl = declaration(&unit, None);
    let f0 = decl.nominal_frequency_hz;
    b.bench(|| {
        let (windows, _) =
            detect_events(&trace, &DetectOptions { nominal_frequency_hz: f0, min_rocof_pu_per_s: 0.01 / f0 });
        let score = score_trace("hour", &trace, &decl, "detected", &windows, &Thresholds::default()).expect("scores");
        assert_eq!(score.windows.len() + score.not_scored.len(), 40, "two ramps per event");
        score
    });
}

/// A COMTRADE FLOAT32 recording of 10 s of 3 × V and 3 × I at 10 kHz: 50 Hz falling at 1 Hz/s
/// from 2 s to 4 s, 400 kV, 0.5 kA at cos φ = 0.95, channels labelled by phase.
fn three_phase_recording(dir: &std::path::Path) -> PathBuf {
    use std::f64::consts::PI;
    use std::fmt::Write as _;
    let fs = 10_000.0;
    let n = 100_001;
    let mut cfg = String::from("bench,phasors,1999\n6,6A,0D\n");
    for (k, (id, ph, unit)) in [
        ("VA", "A", "kV"),
        ("VB", "B", "kV"),
        ("VC", "C", "kV"),
        ("IA", "A", "kA"),
        ("IB", "B", "kA"),
        ("IC", "C", "kA"),
    ]
    .iter()
    .enumerate()
    {
        let _ = writeln!(cfg, "{},{id},{ph},,{unit},1,0,0,-1e9,1e9,1,1,P", k + 1);
    }
    let _ = writeln!(cfg, "50\n1\n{fs},{n}\n01/01/2024,00:00:00.000000\n01/01/2024,00:00:00.000000\nFLOAT32\n1");
    let mut dat = Vec::with_capacity(n * 32);
    let mut theta = 0.0f64;
    let (v, i, phi) = (2f64.sqrt() * 400.0 / 3f64.sqrt(), 2f64.sqrt() * 0.5, 0.95f64.acos());
    for k in 0..n {
        let t = k as f64 / fs;
        dat.extend_from_slice(&(k as u32 + 1).to_le_bytes());
        dat.extend_from_slice(&0u32.to_le_bytes());
        for (amp, lag) in [(v, 0.0), (i, phi)] {
            for p in 0..3 {
                let x = amp * (theta - lag - f64::from(p) * 2.0 * PI / 3.0).cos();
                dat.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        theta += 2.0 * PI * (50.0 - (t - 2.0).clamp(0.0, 2.0)) / fs;
    }
    let path = dir.join("bench.cfg");
    std::fs::write(&path, cfg).expect("writes the .cfg");
    std::fs::write(dir.join("bench.dat"), dat).expect("writes the .dat");
    path
}

/// 10 s of 3 × V and 3 × I at 10 kHz to phasors at 100/s (P class, frequency tracking), with
/// the channel mapping, the waveform checks and the dead-bus flags; the file is read once.
#[divan::bench(sample_count = 20)]
fn phasors_10s_at_10khz(b: Bencher) {
    use inertia_score::import::phasor::{derive, PhasorOptions};
    use inertia_score::import::{comtrade, Units, ValueSide};
    let dir = tempfile::tempdir().expect("a temporary folder");
    let rec = comtrade::read(&three_phase_recording(dir.path())).expect("the recording reads");
    let opts = PhasorOptions::default();
    b.bench(|| derive(&rec, &opts, ValueSide::Primary, &Units::default(), 50.0, true, &[]).expect("phasors derive"));
}
