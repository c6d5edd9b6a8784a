//! Grid-following converter with synthetic inertia and an energy store (model-spec §17.2). A
//! `BusUnit`: given the grid speed ν_g it returns its derivatives and the power it injects.
//!
//! States `[φ, x_pll, x_r, P_e, SoC, E_si]`:
//!
//! ```text
//! α, u      = angle and magnitude of the PCC voltage against the grid voltage, from P_e through
//!             the grid impedance R + jX (unity power factor; α = 0, u = 1 on a stiff bus)
//! v_q       = u·sin(α − φ)                          PLL error (φ: PLL angle against the grid)
//! ω_pll     = 1 + K_p·v_q + x_pll,  dx_pll/dt = K_i·v_q,  dφ/dt = ω_b·(ω_pll − ν_g)
//! RoCoF     = (ω_pll − x_r)/T_r,    dx_r/dt = RoCoF    a first-order filter, s/(1 + T_r·s)
//! ΔP_SI     = −K·RoCoF where |RoCoF| > deadband (0 inside: an activation threshold, so the
//!             response is K's in full once active), shaped by the time-limited support below
//! ΔP_droop  = −dead(ω_pll − 1, deadband)/R
//! P_cmd     = clamp(P_0 + ΔP_SI + ΔP_droop, limits),  dP_e/dt = (P_cmd − P_e)/τ_c
//! dSoC/dt   = −P_e/C (storage.rs),  dE_si/dt = ΔP_SI (the support's energy, for the recovery)
//! ```
//!
//! The PI gains follow from the declared bandwidth f_bw and damping ζ of the linearised loop,
//! s² + ω_b·u₀·K_p·s + ω_b·u₀·K_i: ω_n = 2π·f_bw, K_p = 2ζω_n/(ω_b·u₀), K_i = ω_n²/(ω_b·u₀). With a
//! grid impedance the PCC angle moves with the unit's own power, so the PLL sees the unit's
//! response as well as the grid's frequency: the weak-grid interaction, not an aggregate.
//!
//! Boost and recovery (grid-codes.md §3.5, §4: Hydro-Québec, ENTSO-E): with `support_s` the
//! synthetic inertia answers for that long after it activates, then ramps at the declared rate
//! to the recovery level (−recovery power, the dip in which the store takes back what the support
//! delivered) or to 0, holds the dip until the support's energy is back, ramps to 0 and waits for
//! the RoCoF to return inside the deadband before it re-arms. The stages switch once per completed
//! step (like FFR); within a stage the output is analytic in time, so every RK stage sees the same
//! function.
//!
//! Limits: [P_min, P_max], U·I_p,max of the current limit (priority as for the grid-forming unit),
//! the grid's transfer limit at unity power factor, and 0 when the store is empty or full; each
//! is flagged when it clips the command.

use super::grid_forming::{dead, GridImpedance, LimitKind};
use super::storage::Store;
use super::{Bases, BusUnit};
use crate::config::converter::{CurrentPriority, GridFollowingSection};
use crate::config::UnitFile;
use crate::error::Problem;
use inertia_metrics::channels as ch;

pub const PHI: usize = 0;
pub const XPLL: usize = 1;
pub const XR: usize = 2;
pub const PE: usize = 3;
pub const SOC: usize = 4;
pub const ESI: usize = 5;
const DIM: usize = 6;

/// Synthetic-inertia power below which the branch counts as inactive, pu.
const ACTIVITY_FLOOR: f64 = 1e-6;

/// Time-limited support: how long, how fast it ramps down, and the recovery dip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    pub support_s: f64,
    /// Ramp rate, pu/s.
    pub ramp: f64,
    /// Recovery power, pu (≥ 0).
    pub recovery: f64,
}

/// Stage of the boost-and-recovery shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stage {
    Armed,
    /// Answering since `t_on`; `sign` of the first response, `e_on` the support energy then.
    Active {
        t_on: f64,
        sign: f64,
        e_on: f64,
    },
    /// Ramping from `from` (at `t_off`) to the recovery level.
    RampDown {
        t_off: f64,
        from: f64,
        sign: f64,
        e_on: f64,
    },
    /// Holding the recovery dip until the support's energy is back.
    Recovery {
        sign: f64,
        e_on: f64,
    },
    /// Ramping from the recovery level back to 0 since `t_back`.
    RampBack {
        t_back: f64,
        sign: f64,
    },
    /// Done: nothing until the RoCoF is back inside the deadband.
    Done,
}

/// Parameters per unit of the rating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridFollowingParams {
    pub omega_b: f64,
    pub kp: f64,
    pub ki: f64,
    pub rocof_filter_s: f64,
    pub kd_s: f64,
    /// RoCoF deadband, pu/s.
    pub rocof_deadband: f64,
    pub droop: Option<f64>,
    pub droop_deadband: f64,
    pub tau_c_s: f64,
    pub p0: f64,
    pub p_min: f64,
    pub p_max: f64,
    /// Active current limit I_p,max, pu (infinite without a current limit).
    pub i_p_max: f64,
    pub z: GridImpedance,
    pub support: Option<Support>,
    pub f0: f64,
}

/// Everything the unit does at one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GflSignals {
    pub alpha: f64,
    pub u: f64,
    pub v_q: f64,
    pub omega_pll: f64,
    pub rocof_pu: f64,
    /// The synthetic inertia before the support shaping, and after it.
    pub si_raw: f64,
    pub si: f64,
    pub droop: f64,
    pub p_cmd: f64,
    /// Which limit clipped the command.
    pub clipped: Option<LimitKind>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GridFollowing {
    p: GridFollowingParams,
    store: Store,
    stage: Stage,
    x0: [f64; DIM],
}

/// PCC voltage angle and magnitude against a grid voltage of 1∠0 behind R + jX when `p` flows
/// at unity power factor: u⁴ − (2Rp + 1)u² + |Z|²p² = 0 (the larger root), sin α = Xp/u.
/// Beyond the transfer limit the discriminant is held at 0 (the nose of the PV curve).
#[inline]
pub fn pcc_voltage(z: GridImpedance, p: f64) -> (f64, f64) {
    let (r, x) = (z.r_pu, z.x_pu);
    if r == 0.0 && x == 0.0 {
        return (0.0, 1.0);
    }
    let b = 2.0 * r * p + 1.0;
    let disc = (b * b - 4.0 * (r * r + x * x) * p * p).max(0.0);
    let u = (0.5 * (b + disc.sqrt())).sqrt();
    ((x * p / u).atan2(u - r * p / u), u)
}

/// The largest power that reaches a grid of impedance `z` at unity power factor, pu.
pub fn transfer_limit(z: GridImpedance) -> f64 {
    let zm = z.r_pu.hypot(z.x_pu);
    if zm - z.r_pu <= 0.0 {
        f64::INFINITY
    } else {
        1.0 / (2.0 * (zm - z.r_pu))
    }
}

impl GridFollowing {
    pub fn from_unit(unit: &UnitFile, z: GridImpedance, nu_g0: f64, step_s: f64) -> Result<Self, Vec<Problem>> {
        let g: GridFollowingSection =
            unit.grid_following.expect("validated: a grid-following unit has [grid_following]");
        let s = unit.storage.expect("validated: a converter has [storage]");
        let pb = unit.rated_power_mw;
        let f0 = unit.nominal_frequency_hz;
        let omega_b = unit.omega_b();
        let [p_min, p_max] = g.power_range_mw.map_or([-1.0, 1.0], |r| [r[0] / pb, r[1] / pb]);
        let i_p_max = g.current_limit_pu.map_or(f64::INFINITY, |i| {
            let q = g.reactive_power_mvar / pb;
            match g.current_priority {
                CurrentPriority::Active => i,
                CurrentPriority::Reactive => (i * i - q * q).max(0.0).sqrt(),
            }
        });
        let mut p = GridFollowingParams {
            omega_b,
            kp: 0.0,
            ki: 0.0,
            rocof_filter_s: g.rocof_filter_s,
            kd_s: g.kd_s,
            rocof_deadband: g.rocof_deadband_hz_per_s / f0,
            droop: g.droop,
            droop_deadband: g.droop_deadband_hz / f0,
            tau_c_s: g.tau_c_s,
            p0: unit.initial_power_mw / pb,
            p_min,
            p_max,
            i_p_max,
            z,
            support: g.support_s.map(|support_s| Support {
                support_s,
                ramp: g.ramp_down_mw_per_s.unwrap_or(f64::INFINITY) / pb,
                recovery: g.recovery_power_mw.unwrap_or(0.0) / pb,
            }),
            f0,
        };
        let store = Store::new(&s, pb);
        let mut problems = Vec::new();
        let p_e0 = p.p0 + droop_power(&p, nu_g0);
        let limit = transfer_limit(z);
        if p_e0 >= limit {
            problems.push(Problem::new(
                "unit.initial_power_mw",
                format!(
                    "{:.4} MW cannot reach the grid through its impedance (at most {:.4} MW at unity power factor: \
                     check the profile's scr)",
                    p_e0 * pb,
                    limit * pb
                ),
            ));
        }
        let (alpha0, u0) = pcc_voltage(z, p_e0);
        let (lo, hi) = (p.p_min.max(-u0 * p.i_p_max), p.p_max.min(u0 * p.i_p_max));
        if !(lo..=hi).contains(&p_e0) {
            problems.push(Problem::new(
                "unit.initial_power_mw",
                format!(
                    "at the start frequency the unit would deliver {:.4} MW (dispatch plus droop), outside its \
                     limits [{:.4}, {:.4}] MW",
                    p_e0 * pb,
                    lo * pb,
                    hi * pb
                ),
            ));
        }
        let omega_n = 2.0 * std::f64::consts::PI * g.pll_bandwidth_hz;
        p.kp = 2.0 * g.pll_damping_ratio * omega_n / (omega_b * u0);
        p.ki = omega_n * omega_n / (omega_b * u0);
        let fastest = omega_n * (g.pll_damping_ratio + (g.pll_damping_ratio.powi(2) - 1.0).max(0.0).sqrt()).max(1.0);
        if fastest * step_s > 0.2 {
            problems.push(Problem::new(
                "suite.solver.step_s",
                format!(
                    "step {step_s} s is too long for the {} Hz PLL of unit `{}` (needs ≤ {:.5} s)",
                    g.pll_bandwidth_hz,
                    unit.id,
                    0.2 / fastest
                ),
            ));
        }
        for (key, tau) in [("grid_following.rocof_filter_s", p.rocof_filter_s), ("grid_following.tau_c_s", p.tau_c_s)] {
            if tau < 2.0 * step_s {
                problems.push(Problem::new(
                    format!("unit.{key}"),
                    format!(
                        "{tau} s is shorter than two integration steps (2 × {step_s} s, the suite's solver.step_s or \
                         --step): explicit RK4 cannot resolve it"
                    ),
                ));
            }
        }
        if !problems.is_empty() {
            return Err(problems);
        }
        let x0 = [alpha0, nu_g0 - 1.0, nu_g0, p_e0, store.initial_soc(), 0.0];
        Ok(Self { p, store, stage: Stage::Armed, x0 })
    }

    pub fn params(&self) -> &GridFollowingParams {
        &self.p
    }

    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// The support-shaped synthetic inertia at time t from the unshaped `raw` and the stage.
    #[inline]
    fn shaped(&self, t: f64, raw: f64) -> f64 {
        let Some(s) = self.p.support else { return raw };
        let toward = |from: f64, to: f64, dt: f64| {
            let step = s.ramp * dt.max(0.0);
            if from > to {
                (from - step).max(to)
            } else {
                (from + step).min(to)
            }
        };
        match self.stage {
            Stage::Armed | Stage::Active { .. } => raw,
            Stage::RampDown { t_off, from, sign, .. } => toward(from, -sign * s.recovery, t - t_off),
            Stage::Recovery { sign, .. } => -sign * s.recovery,
            Stage::RampBack { t_back, sign } => toward(-sign * s.recovery, 0.0, t - t_back),
            Stage::Done => 0.0,
        }
    }

    /// The unit's signals at a state.
    #[inline]
    pub fn signals(&self, t: f64, x: &[f64]) -> GflSignals {
        let p = &self.p;
        let (alpha, u) = pcc_voltage(p.z, x[PE]);
        let v_q = u * (alpha - x[PHI]).sin();
        let omega_pll = 1.0 + p.kp * v_q + x[XPLL];
        let rocof_pu = (omega_pll - x[XR]) / p.rocof_filter_s;
        // An activation threshold: nothing inside the deadband, the full −K·RoCoF outside it.
        let si_raw = if rocof_pu.abs() > p.rocof_deadband { -p.kd_s * rocof_pu } else { 0.0 };
        let si = self.shaped(t, si_raw);
        let droop = droop_power(p, omega_pll);
        let wanted = p.p0 + si + droop;
        let limits = self.store.limits(x[SOC]);
        let mut hi = (p.p_max, LimitKind::Power);
        let mut lo = (p.p_min, LimitKind::Power);
        let current = u * p.i_p_max;
        if current < hi.0 {
            hi = (current, LimitKind::Current);
        }
        if -current > lo.0 {
            lo = (-current, LimitKind::Current);
        }
        let grid = transfer_limit(p.z) * (1.0 - 1e-6);
        if grid < hi.0 {
            hi = (grid, LimitKind::Power);
        }
        if limits.empty && hi.0 > 0.0 {
            hi = (0.0, LimitKind::Store);
        }
        if limits.full && lo.0 < 0.0 {
            lo = (0.0, LimitKind::Store);
        }
        let (p_cmd, clipped) = if wanted > hi.0 {
            (hi.0, Some(hi.1))
        } else if wanted < lo.0 {
            (lo.0, Some(lo.1))
        } else {
            (wanted, None)
        };
        GflSignals { alpha, u, v_q, omega_pll, rocof_pu, si_raw, si, droop, p_cmd, clipped }
    }
}

#[inline]
fn droop_power(p: &GridFollowingParams, omega: f64) -> f64 {
    p.droop.map_or(0.0, |r| -dead(omega - 1.0, p.droop_deadband) / r)
}

const CHANNELS: [&str; 11] = [
    ch::PLL_FREQUENCY_HZ,
    ch::MEASURED_ROCOF_HZ_PER_S,
    ch::PCC_ANGLE_DEG,
    ch::DP_SI_MW,
    ch::DP_DROOP_MW,
    ch::STORED_ENERGY_MWH,
    ch::SOC_PU,
    ch::POWER_CLIPPED,
    ch::CURRENT_LIMITED,
    ch::STORE_LIMITED,
    ch::SUPPORT_STAGE,
];

impl BusUnit for GridFollowing {
    fn dim(&self) -> usize {
        DIM
    }

    fn initial_state(&self) -> Vec<f64> {
        self.x0.to_vec()
    }

    fn derivatives(&self, t: f64, x: &[f64], nu_g: f64, dx: &mut [f64]) {
        let p = &self.p;
        let s = self.signals(t, x);
        dx[PHI] = p.omega_b * (s.omega_pll - nu_g);
        dx[XPLL] = p.ki * s.v_q;
        dx[XR] = s.rocof_pu;
        dx[PE] = (s.p_cmd - x[PE]) / p.tau_c_s;
        dx[SOC] = self.store.rate(x[PE]);
        dx[ESI] = s.si;
    }

    fn discrete_state(&self) -> u64 {
        match self.stage {
            Stage::Armed => 0,
            Stage::Active { .. } => 1,
            Stage::RampDown { .. } => 2,
            Stage::Recovery { .. } => 3,
            Stage::RampBack { .. } => 4,
            Stage::Done => 5,
        }
    }

    fn after_step(&mut self, t: f64, x: &mut [f64], _nu_g: f64) {
        let soc = self.store.clamp(x[SOC]);
        super::set_state(&mut x[SOC], soc);
        let Some(sup) = self.p.support else { return };
        let s = self.signals(t, x);
        let reached = |v: f64, target: f64| (v - target).abs() <= 1e-12;
        self.stage = match self.stage {
            Stage::Armed if s.si_raw.abs() > ACTIVITY_FLOOR => {
                Stage::Active { t_on: t, sign: s.si_raw.signum(), e_on: x[ESI] }
            }
            Stage::Active { t_on, sign, e_on } if t - t_on >= sup.support_s => {
                Stage::RampDown { t_off: t, from: s.si_raw, sign, e_on }
            }
            Stage::RampDown { sign, e_on, .. } if reached(s.si, -sign * sup.recovery) => {
                if sup.recovery > 0.0 {
                    Stage::Recovery { sign, e_on }
                } else {
                    Stage::Done
                }
            }
            Stage::Recovery { sign, e_on } if sign * (x[ESI] - e_on) <= 0.0 => Stage::RampBack { t_back: t, sign },
            Stage::RampBack { .. } if reached(s.si, 0.0) => Stage::Done,
            Stage::Done if s.si_raw.abs() <= ACTIVITY_FLOOR => Stage::Armed,
            other => other,
        };
    }

    fn electrical_power_pu(&self, _t: f64, x: &[f64], _nu_g: f64) -> f64 {
        x[PE]
    }

    fn speed_pu(&self, _x: &[f64]) -> f64 {
        1.0
    }

    fn has_rotor(&self) -> bool {
        false
    }

    fn accumulating_states(&self) -> Vec<usize> {
        vec![SOC]
    }

    fn channel_names(&self) -> Vec<&'static str> {
        CHANNELS.to_vec()
    }

    fn state_name(&self, i: usize) -> String {
        [
            "the PLL angle φ",
            "the PLL integrator",
            "the RoCoF filter state",
            "the converter power P_e",
            "the state of charge",
            "the support energy",
        ][i.min(5)]
        .to_owned()
    }

    fn record(&self, t: f64, x: &[f64], _nu_g: f64, bases: Bases, extra: &mut [f64]) {
        let pb = bases.power_mw;
        let f0 = self.p.f0;
        let s = self.signals(t, x);
        let flag = |k: LimitKind| if s.clipped == Some(k) { 1.0 } else { 0.0 };
        let stage = match self.stage {
            Stage::Armed => 0.0,
            Stage::Active { .. } => 1.0,
            Stage::RampDown { .. } => 2.0,
            Stage::Recovery { .. } => 3.0,
            Stage::RampBack { .. } => 4.0,
            Stage::Done => 5.0,
        };
        let vals = [
            s.omega_pll * f0,
            s.rocof_pu * f0,
            s.alpha.to_degrees(),
            s.si * pb,
            s.droop * pb,
            self.store.energy_mwh(x[SOC]),
            x[SOC],
            flag(LimitKind::Power),
            flag(LimitKind::Current),
            flag(LimitKind::Store),
            stage,
        ];
        for (e, v) in extra.iter_mut().zip(vals) {
            *e = v + 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pcc_voltage_solves_the_network() {
        let z = GridImpedance { r_pu: 0.05, x_pu: 0.5 };
        for p in [0.0, 0.3, 0.8] {
            let (alpha, u) = pcc_voltage(z, p);
            // V_pcc − Z·I = V_g with I = p/u in phase with V_pcc: back to 1∠−α in the PCC frame.
            let (re, im) = (u - z.r_pu * p / u, -z.x_pu * p / u);
            assert!((re.hypot(im) - 1.0).abs() < 1e-12, "p {p}");
            assert!((im.atan2(re) + alpha).abs() < 1e-12);
        }
        assert_eq!(pcc_voltage(GridImpedance::default(), 0.7), (0.0, 1.0));
        // Lossless SCR 2: at most 1 pu reaches the grid at unity power factor.
        assert!((transfer_limit(GridImpedance { r_pu: 0.0, x_pu: 0.5 }) - 1.0).abs() < 1e-12);
    }
}
