//! Model-spec V6 invariants on the fixed-speed unit: flat start, energy balance, symmetry,
//! step-size convergence, linearity in RoCoF, determinism.

use crate::common::*;
use inertia_metrics::WindowScore;

#[test]
fn v6_1_flat_start_does_not_drift_over_100_s() {
    let flat = profile("flat", 100.0, &[[0.0, 0.0], [100.0, 0.0]]);
    for model in ["classical", "one-axis"] {
        let unit = fixed_speed_unit(&[("model = \"classical\"", &format!("model = \"{model}\""))]);
        let files = Files::new();
        let u = files.write("u.toml", &unit);
        let p = files.write("p.toml", &flat);
        let (_, _, trace) = inertia_score::runner::simulate_files(&u, &p, 1e-3).unwrap();
        let (n, p_mw) = (trace.speed_rpm().unwrap(), trace.power_mw());
        let speed_drift = n.iter().map(|v| (v / 375.0 - 1.0).abs()).fold(0.0, f64::max);
        let power_drift = p_mw.iter().map(|v| (v / 400.0 - 0.7).abs()).fold(0.0, f64::max);
        let angle = trace.channel("rotor_angle_deg").unwrap();
        let angle_drift = angle.iter().map(|a| (a - angle[0]).to_radians().abs()).fold(0.0, f64::max);
        assert!(
            speed_drift < 1e-7 && power_drift < 1e-7 && angle_drift < 1e-7,
            "{model}: {speed_drift:e} {power_drift:e} {angle_drift:e}"
        );
        assert_eq!(*trace.time_s().last().unwrap(), 100.0);
    }
}

#[test]
fn v6_2_energy_balance_closes() {
    // ∫ΔP_e dt = ΔE_rot + ∫ΔP_m dt; with P_m constant the rotor alone pays. Checked per window
    // and over the whole run from the trace's own kinetic-energy channel.
    for mech in ["constant-power", "constant-torque"] {
        let unit = fixed_speed_unit(&[("mechanical = \"constant-power\"", &format!("mechanical = \"{mech}\""))]);
        let (c, trace) = run_case(&unit, &ramp_hold(2.0, 1.0, 10.0), 1e-3);
        let w = first_window(&c);
        let delivered = w.energy_delivered_mj.unwrap();
        let rotor = w.energy_rotor_mj.unwrap();
        let hydraulic = w.energy_hydraulic_mj.unwrap();
        assert!(delivered > 100.0, "{mech}: {delivered} MJ");
        assert!(
            ((rotor + hydraulic) - delivered).abs() < 1e-3 * delivered,
            "{mech}: {delivered} vs {rotor} + {hydraulic}"
        );
        if mech == "constant-power" {
            assert!(hydraulic.abs() < 1e-9);
        } else {
            assert!(hydraulic < -1.0, "constant torque: P_m falls with speed, {hydraulic} MJ");
        }
        let t = trace.time_s();
        let p = trace.power_mw();
        let pm = trace.channel("mech_power_mw").unwrap();
        let ek = trace.channel("kinetic_energy_mj").unwrap();
        let n = t.len() - 1;
        let int = |y: &[f64], y0: f64| {
            inertia_metrics::numeric::integrate(t, &y.iter().map(|v| v - y0).collect::<Vec<_>>(), 0.0, t[n])
        };
        let lhs = int(p, p[0]);
        let rhs = (ek[0] - ek[n]) + int(pm, pm[0]);
        assert!((lhs - rhs).abs() < 1e-3 * lhs.abs().max(1.0), "{mech}: {lhs} vs {rhs}");
    }
}

#[test]
fn v6_5_plus_and_minus_ramps_are_symmetric() {
    // X-Val: model-spec V6.5: ±0.5 Hz/s give opposite ΔP of equal magnitude within 2 % (SM +31.6 / −31.9).
    let (down, _) = run_case(&fixed_speed_unit(&[]), &ramp_hold(0.5, 1.0, 10.0), 1e-3);
    let (up, _) = run_case(&fixed_speed_unit(&[]), &ramp_hold(-0.5, 1.0, 10.0), 1e-3);
    let (a, b) = (first_window(&down).mean_dp_mw.unwrap(), first_window(&up).mean_dp_mw.unwrap());
    assert!(a > 0.0 && b < 0.0);
    assert!(rel(-b, a) < 0.02, "{a} vs {b}");
}

fn scored(w: &WindowScore) -> Vec<(&'static str, f64)> {
    ["mean_dp_mw", "tau_eff_s", "peak_dp_mw", "dp_ratio", "energy_delivered_mj", "oscillation_hz"]
        .into_iter()
        .map(|m| (m, w.metric(m).flatten().unwrap()))
        .collect()
}

#[test]
fn v6_4_step_size_convergence_1_ms_vs_quarter_ms() {
    let text = std::fs::read_to_string(bundled("profiles/rocof-2hz-1s.toml")).unwrap();
    let (fine, _) = run_case(&fixed_speed_unit(&[]), &text, 2.5e-4);
    let (coarse, _) = run_case(&fixed_speed_unit(&[]), &text, 1e-3);
    for (wf, wc) in fine.windows.iter().zip(&coarse.windows) {
        for ((name, f), (_, c)) in scored(wf).into_iter().zip(scored(wc)) {
            assert!(rel(c, f) < 1e-3, "{name}: {c} at 1 ms vs {f} at 0.25 ms");
        }
    }
}

#[test]
fn mean_dp_is_linear_in_rocof_and_tau() {
    let base = first_window(&run_case(&fixed_speed_unit(&[]), &ramp_hold(0.5, 1.0, 10.0), 1e-3).0).mean_dp_mw.unwrap();
    let double =
        first_window(&run_case(&fixed_speed_unit(&[]), &ramp_hold(1.0, 1.0, 10.0), 1e-3).0).mean_dp_mw.unwrap();
    // X-Val: model-spec V2: 31.6 → 62.8 MW; the ω² and sin δ nonlinearities keep it within 1 %.
    assert!(rel(double, 2.0 * base) < 0.01, "{double} vs 2×{base}");
    let half_tau = fixed_speed_unit(&[("tau_m_s = 7.9", "tau_m_s = 3.95")]);
    let half = first_window(&run_case(&half_tau, &ramp_hold(1.0, 1.0, 10.0), 1e-3).0).mean_dp_mw.unwrap();
    assert!(rel(2.0 * half, double) < 0.02, "τ_m/2: {half} vs {double}/2");
}

/// The integrator's default (Adams steps where their error estimate allows, RK4 elsewhere:
/// src/solver.rs) against RK4 at every step, on every technology and kind of event that ships:
/// each unit under a ramp, the islands' load step, grid-code signals with a 50-ms frequency step
/// and FFR triggers, the RTE phase jump on a stiff grid, the station's two units and the
/// pump. Every trace sample of power and frequency agrees within 1e-6 of the unit's rating and
/// every score within 1e-6 relative (of values above 1e-6, a ratio of noise being noise),
/// where RK4's own difference between 1 ms and 0.5 ms is up to 1e-3. The grid-code suite that
/// first showed a blind step (the GFM under the Nordic FFR step, 3e-3) is among them.
#[test]
fn the_default_integrator_gives_rk4s_answer_on_every_bundled_technology() {
    use inertia_metrics::Thresholds;
    use inertia_score::config::UnitFile;
    use inertia_score::solver::Method;
    use inertia_score::{model, runner};
    let cases = [
        ("units/frades2-fixed-speed.toml", "profiles/rocof-2hz-1s.toml"),
        ("units/frades2-fixed-speed.toml", "profiles/island-load-plus20.toml"),
        ("units/frades2-dfim-kd8.toml", "profiles/rocof-2hz-1s.toml"),
        ("units/frades2-dfim-kd8.toml", "profiles/island-load-minus20.toml"),
        ("units/frades2-dfim-pump-kd8.toml", "profiles/rocof-1hz-1s.toml"),
        ("units/frades2-hsc-kd8.toml", "profiles/rocof-2hz-1s.toml"),
        ("units/gfm-bess-h5.toml", "grid-codes/nordic/nordic-ffr-495hz.toml"),
        ("units/gfm-bess-h5.toml", "grid-codes/rte/rte-igfm4-s-rocof1-stiff.toml"),
        ("units/gfl-bess-si.toml", "grid-codes/nordic/nordic-ffr-495hz.toml"),
        ("units/gfl-bess-si.toml", "grid-codes/gb/gb-gbgf-rocof-1hz-500ms-down.toml"),
        ("units/sc-flywheel.toml", "profiles/rocof-1hz-1s.toml"),
        ("units/frades2-dfim-kd8.toml", "grid-codes/eirgrid/eirgrid-ds3-ffr.toml"),
    ];
    let mut failures = Vec::new();
    for (u, p) in cases {
        let unit = UnitFile::load(&bundled(u)).unwrap();
        let (prof, _) = runner::load_profile(&bundled(p)).unwrap();
        let run = |method| {
            let mut m = model::build_case(&unit, &prof, 1e-3).unwrap();
            let trace = runner::simulate_model_with(m.as_mut(), &prof, 1e-3, method).unwrap();
            let score =
                runner::score_profile("case", &trace, &runner::declaration(&unit, None), &prof, &Thresholds::default())
                    .unwrap();
            (trace, score)
        };
        let ((t_rk, s_rk), (t_ad, s_ad)) = (run(Method::Rk4), run(Method::Adaptive));
        let rated = unit.rated_power_mw;
        let dp = t_rk.power_mw().iter().zip(t_ad.power_mw()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let df = t_rk.frequency_hz().iter().zip(t_ad.frequency_hz()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        if dp > 1e-6 * rated || df > 1e-9 {
            failures.push(format!("{u} × {p}: trace differs by {dp:e} MW, {df:e} Hz"));
        }
        assert_eq!(s_rk.windows.len(), s_ad.windows.len(), "{u} × {p}");
        let metrics = [
            "mean_dp_mw",
            "tau_eff_s",
            "peak_dp_mw",
            "dp_ratio",
            "energy_delivered_mj",
            "oscillation_hz",
            "damping_ratio",
            "speed_margin_use_transient",
            "energy_margin_use",
            "rocof_initial_hz_per_s",
        ];
        for (a, b) in s_rk.windows.iter().zip(&s_ad.windows) {
            for name in metrics {
                match (a.metric(name).flatten(), b.metric(name).flatten()) {
                    (Some(x), Some(y)) if x.abs() > 1e-6 && !(rel(y, x) < 1e-6) => {
                        failures.push(format!("{u} × {p}: {name} {y} against RK4's {x}"));
                    }
                    (x, y) if x.is_some() != y.is_some() => {
                        failures.push(format!("{u} × {p}: {name} {y:?} against RK4's {x:?}"));
                    }
                    _ => {}
                }
            }
            for name in ["response_time_s"] {
                if let (Some(x), Some(y)) = (a.metric(name).flatten(), b.metric(name).flatten()) {
                    if (x - y).abs() > 1.5e-3 {
                        failures.push(format!("{u} × {p}: {name} {y} against RK4's {x}"));
                    }
                }
            }
        }
        assert_eq!(s_rk.pass, s_ad.pass, "{u} × {p}: the verdict");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
