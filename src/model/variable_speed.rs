//! The variable-speed station: one or two DFIM pump-turbine units on a shared waterway, each
//! with its speed governor and grid-support controller (model-spec §3–§7, §10). Grid-agnostic:
//! given the grid speed ν_g at time t it computes its derivatives and its electrical power, so
//! the infinite bus (`model::VariableSpeedOnInfiniteBus`) and an islanded grid wrap the same
//! component.
//!
//! State vector: `[u_meas, waterway (h_u, h_l, q_1[, q_2], conduits), unit 1, unit 2]`, each
//! unit `[ν, P_e, x_I, y, ν_meas, x_d, x_P]`. The RHS order follows model-spec §2.1: measurement,
//! grid-support branches ⇒ k_ν ⇒ P_cmd, machine head and power, junction elimination, swing,
//! governor / converter / filter derivatives. It allocates nothing and dispatches nothing
//! dynamically. Per unit on one machine's rating; station totals are sums.

use super::controls::{Afrr, Fcr, Ffr, SyntheticInertia};
use super::dfim::Converter;
use super::governor::Governor;
use super::pump_turbine::{Characteristic, Parametric, PumpTurbine};
use super::rotor;
use super::steady_state::solve_operating_points;
use super::waterway::{self, Waterway, MAX_UNITS};
use super::{no_negative_zero, set_state};
use crate::config::unit::Mode;
use crate::config::variable_speed::CharacteristicKind;
use crate::config::UnitFile;
use crate::error::Problem;
use inertia_metrics::channels as ch;

/// Offsets inside one unit's block of states.
pub const NU: usize = 0;
pub const PE: usize = 1;
pub const XI: usize = 2;
pub const Y: usize = 3;
pub const NU_MEAS: usize = 4;
pub const XD: usize = 5;
pub const XP: usize = 6;
const UNIT_DIM: usize = 7;
/// Offset of the measurement state, and of the waterway block.
const U_MEAS: usize = 0;
const WATERWAY: usize = 1;

/// One machine with its controls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitModel {
    pub mode: Mode,
    /// Dispatch P_0, pu.
    pub p0: f64,
    pub tau_m_s: f64,
    pub governor: Governor,
    pub converter: Converter,
    pub si: SyntheticInertia,
    pub fcr: Fcr,
    pub ffr: Ffr,
    pub afrr: Afrr,
}

/// The steady operating point of one machine (model-spec §10.1–§10.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatingPoint {
    pub q: f64,
    pub nu: f64,
    pub y: f64,
    pub head: f64,
}

/// Everything a unit does at one state: what the trace shows.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UnitSignals {
    pub p_e: f64,
    pub p_m: f64,
    pub nu: f64,
    pub y: f64,
    pub head: f64,
    pub q: f64,
    pub dp_si: f64,
    pub dp_fcr: f64,
    pub dp_ffr: f64,
    pub dp_afrr: f64,
    pub p_cmd: f64,
    pub k_nu: f64,
    pub soft_limiter_active: bool,
    pub clipped: bool,
    pub fcr_clamped: bool,
}

/// Floor of the rotor speed, pu: the model's validity ends long before (the characteristic and
/// the swing's 1/ν), and a run without any limiter (the negative test of V3) must stay finite.
/// Reached only far beyond every speed limit, where the run has already failed its verdict.
const MIN_SPEED_PU: f64 = 0.05;
/// Grid-support power below which the soft limiter is not counted as acting, pu.
const LIMITER_ACTIVITY_FLOOR: f64 = 1e-6;

/// A station of one or two variable-speed units.
#[derive(Debug, Clone, PartialEq)]
pub struct VariableSpeedStation {
    n: usize,
    units: [UnitModel; MAX_UNITS],
    waterway: Waterway,
    machine: PumpTurbine,
    tau_f_s: f64,
    /// 1/τ_f (used only when τ_f > 0).
    filter_per_s: f64,
    x0: Vec<f64>,
    operating_points: [OperatingPoint; MAX_UNITS],
}

impl VariableSpeedStation {
    /// Builds the station from a validated unit file and finds its steady state with the grid at
    /// the frequency deviation `u0` (pu; 0 at nominal). Problems are keyed `unit.<key>` (the
    /// operating point does not exist, or lies outside the speed band).
    ///
    /// The steady state off nominal frequency: the synthetic-inertia filter is at rest (x_d = u0,
    /// no output), FCR delivers its steady droop output −(u0 ∓ deadband)/R (clamped to its
    /// capacity when the clamp is on) added to the dispatch within the converter's range, the
    /// waterway and the governor carry that power at the speed set-point (a pump at the speed its
    /// power needs), aFRR is at its set-point, and FFR is armed only once the frequency has been
    /// inside its trigger level (a start beyond the trigger does not fire it).
    pub fn from_unit(unit: &UnitFile, u0: f64) -> Result<Self, Vec<Problem>> {
        let speed = unit.speed.expect("validated: variable-speed units have [speed]");
        let ctrl = unit.controller.expect("validated: variable-speed units have [controller]");
        let pb = unit.rated_power_mw;
        let f0 = unit.nominal_frequency_hz;
        let n_b = unit.speed_base_rpm().expect("validated: a variable-speed unit has rated_speed_rpm");
        let pt_section = unit.pump_turbine();
        let machine = match pt_section.characteristic {
            CharacteristicKind::Parametric => PumpTurbine::Parametric(Parametric::from_section(&pt_section)),
        };
        let gov_section = unit.governor();
        let mut specs = vec![(unit.mode(), unit.initial_power_mw, "initial_power_mw")];
        if let Some(s) = unit.second_unit {
            specs.push((s.mode, s.initial_power_mw, "second_unit.initial_power_mw"));
        }
        let n = specs.len();
        let waterway = Waterway::from_section(&unit.waterway(), n);
        let nu_set = speed.setpoint_rpm / n_b;
        let modes: Vec<Mode> = specs.iter().map(|s| s.0).collect();
        let conv = unit.converter();
        let fcr = Fcr::new(&unit.fcr(), pb, f0);
        let dp_fcr0 = if fcr.enabled { fcr.demand(u0).0 } else { 0.0 };
        let powers: Vec<f64> = specs
            .iter()
            .map(|s| {
                let range = unit.converter_power_range_mw(s.0);
                (s.1 / pb + dp_fcr0).clamp(range[0] / pb, range[1] / pb)
            })
            .collect();
        let points = match solve_operating_points(&waterway, &machine, &modes, &powers, nu_set) {
            Ok(p) => p,
            Err((i, reason)) => return Err(vec![Problem::new(format!("unit.{}", specs[i].2), reason)]),
        };
        let problems = operating_point_problems(&points, &specs, unit);
        if !problems.is_empty() {
            return Err(problems);
        }
        let build = |i: usize| {
            let mode = modes[i];
            let range = unit.converter_power_range_mw(mode);
            let pump = mode == Mode::Pump;
            UnitModel {
                mode,
                p0: specs[i].1 / pb,
                tau_m_s: unit.rotor_tau_s(),
                governor: Governor::new(&gov_section, gov_section.enabled.unwrap_or(!pump), pump, points[i].nu),
                converter: Converter::new(
                    conv.tau_c_s,
                    [range[0] / pb, range[1] / pb],
                    conv.soft_limiter,
                    [speed.steady_range_rpm[0] / n_b, speed.steady_range_rpm[1] / n_b],
                    [speed.transient_range_rpm[0] / n_b, speed.transient_range_rpm[1] / n_b],
                ),
                si: SyntheticInertia::new(ctrl.kd_s, ctrl.tau_d_s),
                fcr,
                ffr: Ffr::new(&unit.ffr(), pb, f0).starting_at(u0),
                afrr: Afrr::new(&unit.afrr(), pb),
            }
        };
        let first = build(0);
        let units = [first, if n > 1 { build(1) } else { first }];
        let mut station = Self {
            n,
            units,
            waterway,
            machine,
            tau_f_s: unit.measurement().tau_f_s,
            filter_per_s: 1.0 / unit.measurement().tau_f_s,
            x0: Vec::new(),
            operating_points: [points[0], *points.get(1).unwrap_or(&points[0])],
        };
        station.x0 = station.steady_state(u0, &powers);
        Ok(station)
    }

    fn steady_state(&self, u0: f64, powers: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; self.dim()];
        x[U_MEAS] = u0;
        let flows: Vec<f64> = self.operating_points[..self.n].iter().map(|p| p.q).collect();
        self.waterway.steady_state(&flows, &mut x[WATERWAY..][..self.waterway.dim()]);
        for (k, &p_e0) in powers.iter().enumerate().take(self.n) {
            let b = self.base(k);
            let p = self.operating_points[k];
            x[b + NU] = p.nu;
            x[b + PE] = p_e0;
            x[b + XI] = p.y;
            x[b + Y] = p.y;
            x[b + NU_MEAS] = p.nu;
            x[b + XD] = u0;
            x[b + XP] = if self.units[k].fcr.enabled { self.units[k].fcr.demand(u0).0 } else { 0.0 };
        }
        x
    }

    #[inline]
    fn base(&self, k: usize) -> usize {
        WATERWAY + self.waterway.dim() + UNIT_DIM * k
    }

    /// Number of machines.
    pub fn unit_count(&self) -> usize {
        self.n
    }

    pub fn units(&self) -> &[UnitModel] {
        &self.units[..self.n]
    }

    pub fn waterway(&self) -> &Waterway {
        &self.waterway
    }

    /// Steady operating points found at initialisation.
    pub fn operating_points(&self) -> &[OperatingPoint] {
        &self.operating_points[..self.n]
    }

    pub fn dim(&self) -> usize {
        WATERWAY + self.waterway.dim() + UNIT_DIM * self.n
    }

    /// The steady state at the start of the run (for the deviation given to `from_unit`).
    pub fn initial_state(&self) -> Vec<f64> {
        self.x0.clone()
    }

    /// Measured grid-frequency deviation u, pu.
    #[inline]
    fn measured(&self, x: &[f64], nu_g: f64) -> f64 {
        if self.tau_f_s > 0.0 {
            x[U_MEAS]
        } else {
            nu_g - 1.0
        }
    }

    /// The controller and machine of unit k at state x. Always inlined: returned through memory,
    /// the signals were stored field by field and re-read in pairs by the caller's copy, a load
    /// that cannot be forwarded from the stores (a tenth of the right-hand side's time).
    #[allow(clippy::inline_always)] // measured: case_dfim_waterway 0.975 → 0.944 ms
    #[inline(always)]
    fn unit_signals(&self, k: usize, t: f64, x: &[f64], u: f64) -> UnitSignals {
        let m = &self.units[k];
        let b = self.base(k);
        let nu = x[b + NU].max(MIN_SPEED_PU);
        let y = x[b + Y];
        let q = x[WATERWAY + waterway::Q_UNIT + k];
        let dp_si = m.si.power(u, x[b + XD]);
        let dp_fcr = if m.fcr.enabled { x[b + XP] } else { 0.0 };
        let dp_ffr = m.ffr.power(t);
        let dp_aux = dp_si + dp_fcr + dp_ffr;
        let dp_afrr = m.afrr.setpoint_change(t);
        let cmd = m.converter.command(m.p0 + dp_afrr, dp_aux, nu);
        let mp = self.machine.operate(m.mode, q, nu, y);
        UnitSignals {
            p_e: x[b + PE],
            p_m: mp.power,
            nu,
            y,
            head: mp.head,
            q,
            dp_si,
            dp_fcr,
            dp_ffr,
            dp_afrr,
            p_cmd: cmd.p_cmd,
            k_nu: cmd.k_nu,
            soft_limiter_active: cmd.k_nu < 1.0 && dp_aux.abs() > LIMITER_ACTIVITY_FLOOR,
            clipped: cmd.clipped,
            fcr_clamped: m.fcr.enabled && m.fcr.demand(u).1,
        }
    }

    /// dx/dt at time t for grid speed ν_g.
    #[inline]
    pub fn derivatives(&self, t: f64, x: &[f64], nu_g: f64, dx: &mut [f64]) {
        let mut us = [UnitSignals::default(); MAX_UNITS];
        self.derivatives_with_signals(t, x, nu_g, dx, &mut us);
    }

    /// dx/dt at time t for grid speed ν_g, and every unit's signals at the same point (what
    /// the trace records, computed once).
    #[inline]
    fn derivatives_with_signals(
        &self,
        t: f64,
        x: &[f64],
        nu_g: f64,
        dx: &mut [f64],
        us: &mut [UnitSignals; MAX_UNITS],
    ) {
        let u = self.measured(x, nu_g);
        dx[U_MEAS] = if self.tau_f_s > 0.0 { (nu_g - 1.0 - x[U_MEAS]) * self.filter_per_s } else { 0.0 };
        let mut heads = [0.0; MAX_UNITS];
        for (k, head) in heads.iter_mut().enumerate().take(self.n) {
            let m = &self.units[k];
            let b = self.base(k);
            let s = self.unit_signals(k, t, x, u);
            us[k] = s;
            *head = s.head;
            dx[b + PE] = m.converter.rate(s.p_cmd, s.p_e);
            dx[b + NU] = rotor::acceleration(m.tau_m_s, s.nu, s.p_m, s.p_e);
            let g = m.governor.rates(s.nu, x[b + XI], s.y, x[b + NU_MEAS]);
            dx[b + XI] = g.x_i;
            dx[b + Y] = g.y;
            dx[b + NU_MEAS] = g.nu_meas;
            dx[b + XD] = m.si.rate(u, x[b + XD]);
            dx[b + XP] = m.fcr.rate(u, x[b + XP]);
        }
        let w = self.waterway.dim();
        self.waterway.derivatives(&x[WATERWAY..][..w], &heads, &mut dx[WATERWAY..][..w]);
    }

    /// Post-step clamps and discrete transitions (once per completed step).
    pub fn after_step(&mut self, t: f64, x: &mut [f64], nu_g: f64) {
        let u = self.measured(x, nu_g);
        for k in 0..self.n {
            let b = self.base(k);
            let c = &self.units[k].converter;
            let (y, nu, p_e) = (
                self.units[k].governor.clamp_opening(x[b + Y]),
                x[b + NU].max(MIN_SPEED_PU),
                x[b + PE].clamp(c.p_min, c.p_max),
            );
            set_state(&mut x[b + Y], y);
            set_state(&mut x[b + NU], nu);
            set_state(&mut x[b + PE], p_e);
            self.units[k].ffr.after_step(t, u);
        }
    }

    /// Station electrical power, pu of one machine's rating.
    #[inline]
    pub fn electrical_power(&self, x: &[f64]) -> f64 {
        (0..self.n).map(|k| x[self.base(k) + PE]).sum()
    }

    /// Every unit's signals at a state.
    pub fn signals(&self, t: f64, x: &[f64], nu_g: f64, out: &mut [UnitSignals; MAX_UNITS]) {
        let u = self.measured(x, nu_g);
        for (k, o) in out.iter_mut().enumerate().take(self.n) {
            *o = self.unit_signals(k, t, x, u);
        }
    }

    /// Names of the trace channels, each carrying its unit: per-unit power and speed columns
    /// first for a station of two, then the internal signals.
    pub fn channel_names(&self) -> Vec<&'static str> {
        if self.n == 1 {
            VS_SINGLE_CHANNELS.to_vec()
        } else {
            let mut v = VS_STATION_CHANNELS.to_vec();
            v.extend(VS_UNIT_CHANNELS.iter().flatten());
            v
        }
    }

    /// Fills the channels of [`Self::channel_names`] (SI units, powers on `rated_mw`) and returns
    /// the station's electrical power, MW, and its speed, rpm: the unit's own, or for a
    /// station the speed whose kinetic energy on the summed rating equals the rotors' total.
    pub fn trace_signals(
        &self,
        t: f64,
        x: &[f64],
        nu_g: f64,
        rated_mw: f64,
        rated_rpm: f64,
        extra: &mut [f64],
    ) -> (f64, f64) {
        let mut us = [UnitSignals::default(); MAX_UNITS];
        self.signals(t, x, nu_g, &mut us);
        self.trace_from(x, &us, rated_mw, rated_rpm, extra)
    }

    /// [`Self::trace_signals`] from the units' signals at the state `x`.
    fn trace_from(
        &self,
        x: &[f64],
        us: &[UnitSignals; MAX_UNITS],
        rated_mw: f64,
        rated_rpm: f64,
        extra: &mut [f64],
    ) -> (f64, f64) {
        let pb = rated_mw;
        let n = self.n;
        let us = &us[..n];
        let w = &x[WATERWAY..];
        // Whether any unit's soft limiter acts, its command clips, its FCR clamps: one pass.
        let any =
            us.iter().fold([false; 3], |[a, b, c], s| [a | s.soft_limiter_active, b | s.clipped, c | s.fcr_clamped]);
        let flags = any.map(|f| if f { 1.0 } else { 0.0 });
        let ww = &self.waterway;
        let tanks = [ww.headrace_flow(w), w[waterway::H_U], w[waterway::H_L], ww.tailrace_flow(w)];
        let energy = self.kinetic_energy(x) * pb;
        if n == 1 {
            let s = us[0];
            let vals = [
                s.p_m * pb,
                s.y,
                s.head,
                s.q,
                tanks[0],
                tanks[1],
                tanks[2],
                tanks[3],
                s.dp_si * pb,
                s.dp_fcr * pb,
                s.dp_ffr * pb,
                s.dp_afrr * pb,
                s.k_nu,
                energy,
                flags[0],
                flags[1],
                flags[2],
            ];
            extra[..vals.len()].copy_from_slice(&vals.map(no_negative_zero));
        } else {
            let head = [
                us[0].p_e * pb,
                us[0].nu * rated_rpm,
                us[1].p_e * pb,
                us[1].nu * rated_rpm,
                (us[0].p_m + us[1].p_m) * pb,
                energy,
                tanks[0],
                tanks[1],
                tanks[2],
                tanks[3],
                flags[0],
                flags[1],
                flags[2],
            ];
            extra[..head.len()].copy_from_slice(&head.map(no_negative_zero));
            for (k, s) in us.iter().enumerate() {
                let vals =
                    [s.p_m * pb, s.y, s.head, s.q, s.dp_si * pb, s.dp_fcr * pb, s.dp_ffr * pb, s.dp_afrr * pb, s.k_nu];
                let at = head.len() + k * vals.len();
                extra[at..at + vals.len()].copy_from_slice(&vals.map(no_negative_zero));
            }
        }
        // Station speed: the speed whose kinetic energy on the station rating equals the sum
        // of the rotors' (the unit's own speed for a single unit).
        let mean_sq = us.iter().map(|s| s.nu * s.nu).sum::<f64>() / n as f64;
        (self.electrical_power(x) * pb, mean_sq.sqrt() * rated_rpm)
    }

    /// Kinetic energy of all rotors, pu·s (× P_b for MJ).
    pub fn kinetic_energy(&self, x: &[f64]) -> f64 {
        (0..self.n).map(|k| rotor::kinetic_energy_pu_s(self.units[k].tau_m_s, x[self.base(k) + NU])).sum()
    }

    /// The smallest time constant that is integrated explicitly, with its unit-file key, for
    /// the step check of model-spec §11 (τ ≥ 2h).
    pub fn time_constants(&self) -> Vec<(&'static str, f64)> {
        let m = &self.units[0];
        let mut out = vec![
            ("controller.tau_d_s", m.si.tau_d_s),
            ("converter.tau_c_s", m.converter.tau_c_s),
            ("governor.servo_s", m.governor.servo_s),
        ];
        if self.tau_f_s > 0.0 {
            out.push(("measurement.tau_f_s", self.tau_f_s));
        }
        if m.governor.tau_n_s > 0.0 {
            out.push(("governor.speed_filter_s", m.governor.tau_n_s));
        }
        if m.fcr.enabled {
            out.push(("fcr.tau_s", m.fcr.tau_s));
        }
        // An elastic conduit of N segments rings at up to ≈ 2N/T_e rad/s (model-spec §11).
        let w = &self.waterway;
        for (key, pipe) in [
            ("waterway.headrace.segments", w.headrace),
            ("waterway.penstock.segments", w.penstock),
            ("waterway.downstream.segments", w.downstream),
            ("waterway.tailrace.segments", w.tailrace),
        ] {
            if pipe.elastic() {
                let t_e = (pipe.c_e * pipe.t_w).sqrt();
                out.push((key, t_e / (2.0 * pipe.n as f64)));
            }
        }
        out
    }
}

/// Problems of the steady operating points: each must turn inside the steady speed band with a
/// guide-vane opening inside the governor's range. `specs` holds (mode, power MW, key) per unit.
fn operating_point_problems(points: &[OperatingPoint], specs: &[(Mode, f64, &str)], unit: &UnitFile) -> Vec<Problem> {
    let speed = unit.speed.expect("validated: variable-speed units have [speed]");
    let gov_section = unit.governor();
    let n_b = unit.speed_base_rpm().expect("validated: a variable-speed unit has rated_speed_rpm");
    let mut problems = Vec::new();
    let [lo, hi] = speed.steady_range_rpm;
    for (i, p) in points.iter().enumerate() {
        let rpm = p.nu * n_b;
        if !(lo..=hi).contains(&rpm) {
            problems.push(Problem::new(
                format!("unit.{}", specs[i].2),
                format!(
                    "the {} operating point at {} MW turns at {rpm:.1} rpm, outside the steady speed band \
                         {:?} rpm",
                    if specs[i].0 == Mode::Pump { "pump" } else { "turbine" },
                    specs[i].1,
                    speed.steady_range_rpm
                ),
            ));
        }
        let [y_min, y_max] = gov_section.opening_range_pu;
        if !(y_min..=y_max).contains(&p.y) {
            problems.push(Problem::new(
                format!("unit.{}", specs[i].2),
                format!(
                    "the operating point at {} MW needs a guide-vane opening of {:.3} pu, outside \
                         governor.opening_range_pu {:?}",
                    specs[i].1, p.y, gov_section.opening_range_pu
                ),
            ));
        }
    }
    problems
}

/// Trace channels of a single-unit station, in order.
const VS_SINGLE_CHANNELS: [&str; 17] = [
    ch::MECH_POWER_MW,
    ch::GUIDE_VANE_PU,
    ch::HEAD_PU,
    ch::FLOW_PU,
    ch::HEADRACE_FLOW_PU,
    ch::UPPER_TANK_HEAD_PU,
    ch::LOWER_TANK_HEAD_PU,
    ch::TAILRACE_FLOW_PU,
    ch::DP_SI_MW,
    ch::DP_FCR_MW,
    ch::DP_FFR_MW,
    ch::DP_AFRR_MW,
    ch::K_NU,
    ch::KINETIC_ENERGY_MJ,
    ch::SOFT_LIMITER_ACTIVE,
    ch::POWER_CLIPPED,
    ch::FCR_CLAMPED,
];

/// Station-level channels of a two-unit station, then per-unit ones.
const VS_STATION_CHANNELS: [&str; 13] = [
    ch::POWER_U1_MW,
    ch::SPEED_U1_RPM,
    ch::POWER_U2_MW,
    ch::SPEED_U2_RPM,
    ch::MECH_POWER_MW,
    ch::KINETIC_ENERGY_MJ,
    ch::HEADRACE_FLOW_PU,
    ch::UPPER_TANK_HEAD_PU,
    ch::LOWER_TANK_HEAD_PU,
    ch::TAILRACE_FLOW_PU,
    ch::SOFT_LIMITER_ACTIVE,
    ch::POWER_CLIPPED,
    ch::FCR_CLAMPED,
];
const VS_UNIT_CHANNELS: [[&str; 9]; 2] = [
    [
        ch::MECH_POWER_U1_MW,
        ch::GUIDE_VANE_U1_PU,
        ch::HEAD_U1_PU,
        ch::FLOW_U1_PU,
        ch::DP_SI_U1_MW,
        ch::DP_FCR_U1_MW,
        ch::DP_FFR_U1_MW,
        ch::DP_AFRR_U1_MW,
        ch::K_NU_U1,
    ],
    [
        ch::MECH_POWER_U2_MW,
        ch::GUIDE_VANE_U2_PU,
        ch::HEAD_U2_PU,
        ch::FLOW_U2_PU,
        ch::DP_SI_U2_MW,
        ch::DP_FCR_U2_MW,
        ch::DP_FFR_U2_MW,
        ch::DP_AFRR_U2_MW,
        ch::K_NU_U2,
    ],
];

impl super::BusUnit for VariableSpeedStation {
    fn dim(&self) -> usize {
        VariableSpeedStation::dim(self)
    }

    fn initial_state(&self) -> Vec<f64> {
        VariableSpeedStation::initial_state(self)
    }

    fn derivatives(&self, t: f64, x: &[f64], nu_g: f64, dx: &mut [f64]) {
        VariableSpeedStation::derivatives(self, t, x, nu_g, dx);
    }

    fn derivatives_recorded(
        &self,
        t: f64,
        x: &[f64],
        nu_g: f64,
        dx: &mut [f64],
        bases: super::Bases,
        extra: &mut [f64],
    ) -> f64 {
        let mut us = [UnitSignals::default(); MAX_UNITS];
        self.derivatives_with_signals(t, x, nu_g, dx, &mut us);
        self.trace_from(x, &us, bases.power_mw, bases.speed_rpm, extra);
        self.electrical_power(x)
    }

    fn discrete_state(&self) -> u64 {
        self.units.iter().fold(0u64, |acc, m| acc.rotate_left(17) ^ m.ffr.discrete_state())
    }

    fn after_step(&mut self, t: f64, x: &mut [f64], nu_g: f64) {
        VariableSpeedStation::after_step(self, t, x, nu_g);
    }

    /// Station total, pu of one machine's rating.
    fn electrical_power_pu(&self, _t: f64, x: &[f64], _nu_g: f64) -> f64 {
        self.electrical_power(x)
    }

    /// The unit's speed; for a station, the speed of equal total kinetic energy.
    fn speed_pu(&self, x: &[f64]) -> f64 {
        let sum: f64 = (0..self.n).map(|k| x[self.base(k) + NU] * x[self.base(k) + NU]).sum();
        (sum / self.n as f64).sqrt()
    }

    fn channel_names(&self) -> Vec<&'static str> {
        VariableSpeedStation::channel_names(self)
    }

    fn record(&self, t: f64, x: &[f64], nu_g: f64, bases: super::Bases, extra: &mut [f64]) {
        self.trace_signals(t, x, nu_g, bases.power_mw, bases.speed_rpm, extra);
    }

    fn state_name(&self, i: usize) -> String {
        let w = self.waterway.dim();
        if i == U_MEAS {
            return "the measured frequency deviation".to_owned();
        }
        if i < WATERWAY + w {
            return format!("waterway state {} (heads and flows)", i - WATERWAY);
        }
        let k = (i - WATERWAY - w) / UNIT_DIM;
        let what = [
            "rotor speed ν",
            "electrical power P_e",
            "governor integral x_I",
            "guide-vane opening y",
            "measured speed ν_meas",
            "synthetic-inertia filter x_d",
            "FCR lag x_P",
        ][(i - WATERWAY - w) % UNIT_DIM];
        if self.n == 1 {
            format!("the unit's {what}")
        } else {
            format!("unit {}'s {what}", k + 1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{integrate, Dynamics, StepGrid};

    fn frades_text(kd: f64) -> String {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("test-profiles/units/frades2-dfim-kd8.toml");
        std::fs::read_to_string(path).unwrap().replace("kd_s = 8.0", &format!("kd_s = {kd}"))
    }

    fn frades(kd: f64) -> VariableSpeedStation {
        VariableSpeedStation::from_unit(&toml::from_str(&frades_text(kd)).unwrap(), 0.0).unwrap()
    }

    #[test]
    fn an_off_nominal_start_is_a_steady_state_with_fcr_at_its_droop_output() {
        // 49.5 Hz on 50 Hz: u0 = −0.01 pu. FCR droop 0.04 with a 10 mHz deadband and its default
        // capacity of 0.1 pu: −(−0.01 + 0.0002)/0.04 = 0.245 pu, clamped to 0.1 pu (40 MW).
        let text = frades_text(8.0) + "\n[fcr]\nenabled = true\n";
        let unit: UnitFile = toml::from_str(&text).unwrap();
        // u0 as the grid computes it from ν_g, so that the measured deviation equals it exactly.
        let nu_g0: f64 = 1.0 - 0.5 / 50.0;
        let u0 = nu_g0 - 1.0;
        let s = VariableSpeedStation::from_unit(&unit, u0).unwrap();
        let x = s.initial_state();
        let mut dx = vec![0.0; x.len()];
        s.derivatives(0.0, &x, nu_g0, &mut dx);
        let worst = dx.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
        assert!(worst < 1e-9, "not steady: {dx:?}");
        assert!((s.electrical_power(&x) - (0.7 + 0.1)).abs() < 1e-12, "{}", s.electrical_power(&x));
        let mut out = [UnitSignals::default(); MAX_UNITS];
        s.signals(0.0, &x, nu_g0, &mut out);
        assert_eq!(out[0].dp_si, 0.0, "the synthetic-inertia filter is at rest");
        assert!(out[0].fcr_clamped);
        // Without FCR the dispatch is unchanged and the state is steady too.
        let plain = VariableSpeedStation::from_unit(&toml::from_str(&frades_text(8.0)).unwrap(), u0).unwrap();
        let x = plain.initial_state();
        plain.derivatives(0.0, &x, nu_g0, &mut dx);
        assert!(dx.iter().all(|d| d.abs() < 1e-9), "{dx:?}");
        assert!((plain.electrical_power(&x) - 0.7).abs() < 1e-12);
    }

    /// The islanded use of model-spec §9.2 (Level A, P_mg constant, D_L = 0): the same station
    /// with ν_g as a grid state, τ_g·ν_g·dν_g/dt = P_mg − P_L + P_e (pu of the grid rating).
    struct Island {
        station: VariableSpeedStation,
        s_g: f64,
        tau_g: f64,
        step: f64,
        p_e0: f64,
    }

    impl Dynamics for Island {
        fn dim(&self) -> usize {
            self.station.dim() + 1
        }
        fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            let g = self.station.dim();
            let nu_g = x[g];
            self.station.derivatives(t, &x[..g], nu_g, &mut dx[..g]);
            let load = if t >= 1.0 { self.step } else { 0.0 };
            let frades = (self.station.electrical_power(&x[..g]) - self.p_e0) / self.s_g;
            dx[g] = super::rotor::acceleration(self.tau_g, nu_g, frades, load);
        }
        fn after_step(&mut self, t: f64, x: &mut [f64]) {
            let g = self.station.dim();
            let nu_g = x[g];
            self.station.after_step(t, &mut x[..g], nu_g);
        }
    }

    #[test]
    fn the_station_runs_on_a_grid_whose_speed_is_a_state() {
        // 4.4 GW on the 400 MW base = 11 pu, τ_g = 7.9 s, +20 % load step at 1 s (model-spec §9).
        let run = |kd: f64| {
            let station = frades(kd);
            let p_e0 = station.electrical_power(&station.initial_state());
            let mut sys = Island { station, s_g: 11.0, tau_g: 7.9, step: 0.2, p_e0 };
            let mut x = sys.station.initial_state();
            x.push(1.0);
            let grid = StepGrid::new(0.0, 2.0, 1e-3, &[1.0]);
            let mut f = Vec::new();
            integrate(&mut sys, &mut x, &grid, |_, t, x| f.push((t, x[x.len() - 1]))).unwrap();
            (f, sys.station.electrical_power(&x[..x.len() - 1]) - p_e0)
        };
        let (f0, dp0) = run(0.0);
        let (f8, dp8) = run(8.0);
        // X-Val: model-spec V5 analytic anchor: initial RoCoF = −ΔP/(τ_g S_g)·50 = −1.266 Hz/s.
        let slope = |f: &[(f64, f64)]| (f[1050].1 - f[1001].1) / (f[1050].0 - f[1001].0) * 50.0;
        assert!((slope(&f0) + 1.266).abs() < 2e-3, "{}", slope(&f0));
        // K_d = 8 injects and slows the fall; K_d = 0 leaves the power untouched.
        assert!(dp0.abs() < 1e-12 && dp8 > 0.1, "{dp0} {dp8}");
        assert!(f8.last().unwrap().1 > f0.last().unwrap().1);
    }
}
