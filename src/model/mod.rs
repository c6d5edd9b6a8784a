//! Physics: one file per component, and the assembly of a unit with a grid into one
//! [`CaseModel`] that the integrator drives.
//!
//! Invariants: this module does no I/O, and once [`build_case`] has accepted a unit and a
//! profile, simulating cannot fail. Every number comes from the unit or profile file (or a
//! documented default of model-spec.md); nothing assumes a particular plant or 50 Hz.

pub mod controls;
pub mod dfim;
pub mod governor;
pub mod grid;
pub mod pump_turbine;
pub mod rotor;
pub mod synchronous;
pub mod variable_speed;
pub mod waterway;

use crate::config::profile::GridSection;
use crate::config::unit::{MachineModel, Technology};
use crate::config::{ProfileFile, UnitFile};
use crate::error::Problem;
use crate::solver::Dynamics;
use grid::infinite::FrequencyProfile;
use synchronous::{Damping, SyncMachine, SyncParams};
use variable_speed::VariableSpeedStation;

/// The four trace signals every model provides, in SI units.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Signals {
    pub frequency_hz: f64,
    pub power_mw: f64,
    pub speed_rpm: f64,
}

/// A unit on a grid, ready to integrate.
pub trait CaseModel: Dynamics {
    /// The steady state at t = 0.
    fn initial_state(&self) -> Vec<f64>;
    /// Names of the model's internal signals, each carrying its unit.
    fn channel_names(&self) -> Vec<&'static str>;
    /// Standard signals and the internal ones (in `channel_names` order) at a state.
    fn signals(&self, t: f64, x: &[f64], extra: &mut [f64]) -> Signals;
    /// Analytic natural frequency of the electromechanical mode, Hz, where the model has one.
    fn natural_frequency_hz(&self) -> Option<f64> {
        None
    }
}

/// A fixed-speed synchronous machine on an infinite bus with imposed frequency.
pub struct SyncOnInfiniteBus {
    machine: SyncMachine,
    grid: FrequencyProfile,
    rated_mw: f64,
    rated_rpm: f64,
}

impl Dynamics for SyncOnInfiniteBus {
    fn dim(&self) -> usize {
        self.machine.dim()
    }

    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.machine.derivatives(x, self.grid.nu_g(t), dx);
    }
}

impl CaseModel for SyncOnInfiniteBus {
    fn initial_state(&self) -> Vec<f64> {
        self.machine.initial_state()
    }

    fn channel_names(&self) -> Vec<&'static str> {
        let mut names = vec!["rotor_angle_deg", "mech_power_mw", "damping_power_mw", "kinetic_energy_mj"];
        if self.machine.params().model == MachineModel::OneAxis {
            names.push("eq_transient_pu");
        }
        names
    }

    fn signals(&self, t: f64, x: &[f64], extra: &mut [f64]) -> Signals {
        let nu_g = self.grid.nu_g(t);
        let pb = self.rated_mw;
        extra[0] = x[synchronous::DELTA].to_degrees();
        extra[1] = self.machine.mechanical_power(x) * pb;
        extra[2] = self.machine.damping_power(x, nu_g) * pb;
        extra[3] = rotor::kinetic_energy_pu_s(self.machine.params().tau_m_s, x[synchronous::NU]) * pb;
        if self.machine.params().model == MachineModel::OneAxis {
            extra[4] = x[synchronous::EQ];
        }
        Signals {
            frequency_hz: nu_g * self.grid.nominal_hz(),
            power_mw: self.machine.electrical_power(x, nu_g) * pb,
            speed_rpm: x[synchronous::NU] * self.rated_rpm,
        }
    }

    fn natural_frequency_hz(&self) -> Option<f64> {
        Some(self.machine.natural_frequency_rad_s() / (2.0 * std::f64::consts::PI))
    }
}

/// A variable-speed station (one or two DFIM units on their waterway) on an infinite bus with
/// imposed frequency.
pub struct VariableSpeedOnInfiniteBus {
    station: VariableSpeedStation,
    grid: FrequencyProfile,
    rated_mw: f64,
    rated_rpm: f64,
}

impl VariableSpeedOnInfiniteBus {
    pub fn station(&self) -> &VariableSpeedStation {
        &self.station
    }
}

impl Dynamics for VariableSpeedOnInfiniteBus {
    fn dim(&self) -> usize {
        self.station.dim()
    }

    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.station.derivatives(t, x, self.grid.nu_g(t), dx);
    }

    fn after_step(&mut self, t: f64, x: &mut [f64]) {
        let nu_g = self.grid.nu_g(t);
        self.station.after_step(t, x, nu_g);
    }
}

impl CaseModel for VariableSpeedOnInfiniteBus {
    fn initial_state(&self) -> Vec<f64> {
        self.station.initial_state()
    }

    fn channel_names(&self) -> Vec<&'static str> {
        self.station.channel_names()
    }

    fn signals(&self, t: f64, x: &[f64], extra: &mut [f64]) -> Signals {
        let nu_g = self.grid.nu_g(t);
        let (power_mw, speed_rpm) = self.station.trace_signals(t, x, nu_g, self.rated_mw, self.rated_rpm, extra);
        Signals { frequency_hz: nu_g * self.grid.nominal_hz(), power_mw, speed_rpm }
    }
}

/// Largest |dx/dt| accepted at the initial state (model-spec §10).
pub const MAX_INITIAL_DERIVATIVE: f64 = 1e-9;

/// Assembles a unit and a profile into a model. Problems are keyed by the file they concern:
/// `unit.<key>` or `profile.<key>`.
pub fn build_case(unit: &UnitFile, profile: &ProfileFile, step_s: f64) -> Result<Box<dyn CaseModel>, Vec<Problem>> {
    let mut problems = Vec::new();
    let f0 = unit.nominal_frequency_hz;
    if let Some(pf) = profile.nominal_frequency_hz {
        if (pf - f0).abs() > 1e-9 * f0 {
            problems.push(Problem::new(
                "profile.nominal_frequency_hz",
                format!("the profile is for {pf} Hz grids, unit `{}` is a {f0} Hz unit", unit.id),
            ));
        }
    }
    let GridSection::Infinite(g) = &profile.grid;
    let grid = FrequencyProfile::new(&g.deviation_hz, f0);
    if grid.max_abs_deviation_hz() >= 0.5 * f0 {
        problems.push(Problem::new(
            "profile.grid.deviation_hz",
            format!(
                "a deviation of {} Hz is half the unit's {f0} Hz nominal frequency or more",
                grid.max_abs_deviation_hz()
            ),
        ));
    }
    let model: Box<dyn CaseModel> = match unit.technology {
        Technology::FixedSpeed => {
            let section = unit.machine();
            let params =
                SyncParams::from_section(&section, unit.rated_power_mw, f0, unit.tau_m_s, unit.initial_power_mw);
            let damping = match (section.damping_ratio, section.damping_pu) {
                (_, Some(d)) => Damping::Coefficient(d),
                (Some(z), None) => Damping::Ratio(z),
                (None, None) => Damping::Ratio(crate::config::unit::MachineSection::DEFAULT_DAMPING_RATIO),
            };
            let machine = SyncMachine::new(params, damping);
            let omega_n = machine.natural_frequency_rad_s();
            if !omega_n.is_finite() || omega_n <= 0.0 {
                problems.push(Problem::new(
                    "unit.initial_power_mw",
                    format!("no stable operating point at {} MW with this machine data", unit.initial_power_mw),
                ));
            } else if omega_n * step_s > 0.2 {
                problems.push(Problem::new(
                    "suite.solver.step_s",
                    format!(
                        "step {step_s} s is too long for the {:.2} Hz electromechanical mode of unit `{}` (needs ≤ {:.4} s)",
                        omega_n / (2.0 * std::f64::consts::PI),
                        unit.id,
                        0.2 / omega_n
                    ),
                ));
            }
            Box::new(SyncOnInfiniteBus {
                machine,
                grid,
                rated_mw: unit.rated_power_mw,
                rated_rpm: unit.rated_speed_rpm,
            })
        }
        Technology::VariableSpeed => {
            let station = match VariableSpeedStation::from_unit(unit) {
                Ok(s) => s,
                Err(mut p) => {
                    problems.append(&mut p);
                    return Err(problems);
                }
            };
            // model-spec §11: never integrate a time constant shorter than two steps explicitly.
            for (key, tau) in station.time_constants() {
                if tau < 2.0 * step_s {
                    problems.push(Problem::new(
                        format!("unit.{key}"),
                        format!(
                            "{tau} s is shorter than two integration steps (2 × {step_s} s, the suite's \
                             solver.step_s or --step): explicit RK4 cannot resolve it"
                        ),
                    ));
                }
            }
            Box::new(VariableSpeedOnInfiniteBus {
                station,
                grid,
                rated_mw: unit.rated_power_mw,
                rated_rpm: unit.rated_speed_rpm,
            })
        }
    };
    if !problems.is_empty() {
        return Err(problems);
    }
    let x0 = model.initial_state();
    let mut dx = vec![0.0; x0.len()];
    model.derivatives(0.0, &x0, &mut dx);
    let worst = dx.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    if !(worst < MAX_INITIAL_DERIVATIVE) {
        return Err(vec![Problem::new(
            "unit.initial_power_mw",
            format!("the initial operating point is not a steady state (max |dx/dt| = {worst:e})"),
        )]);
    }
    Ok(model)
}
