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
