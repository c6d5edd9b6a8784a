//! Unit files: a modelled generating unit and everything it owns (rating, inertia, speed band,
//! machine data, controller). Defaults are those of shared/design/model-spec.md; every number
//! may be overridden in the file, and nothing here assumes a particular plant or frequency.

use super::variable_speed::{
    AfrrSection, ConverterSection, FcrSection, FfrSection, GovernorSection, MeasurementSection, PumpTurbineSection,
    SecondUnitSection, WaterwaySection,
};
use super::{check, read_toml, Checker};
use crate::error::Result;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Technology {
    FixedSpeed,
    VariableSpeed,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    Turbine,
    Pump,
}

/// A unit file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitFile {
    pub id: String,
    pub name: String,
    pub technology: Technology,
    pub mode: Mode,
    /// Power base of τ_m and K_d, MW.
    pub rated_power_mw: f64,
    pub nominal_frequency_hz: f64,
    /// Mechanical time constant J·ω_b²/P_b, s.
    pub tau_m_s: f64,
    /// Speed base (ν = 1), rpm; the synchronous speed of a fixed-speed unit.
    pub rated_speed_rpm: f64,
    /// Electrical power at the start, MW (negative in pump mode).
    pub initial_power_mw: f64,
    pub speed: Option<SpeedSection>,
    pub controller: Option<ControllerSection>,
    pub machine: Option<MachineSection>,
    // Variable-speed units only (config/variable_speed.rs); model-spec defaults when absent.
    pub converter: Option<ConverterSection>,
    pub governor: Option<GovernorSection>,
    pub waterway: Option<WaterwaySection>,
    pub pump_turbine: Option<PumpTurbineSection>,
    pub fcr: Option<FcrSection>,
    pub ffr: Option<FfrSection>,
    pub afrr: Option<AfrrSection>,
    pub measurement: Option<MeasurementSection>,
    /// A second machine on the same waterway: the file then describes a station of two.
    pub second_unit: Option<SecondUnitSection>,
}

/// Speed set-point and ranges of a variable-speed unit.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedSection {
    pub setpoint_rpm: f64,
    pub steady_range_rpm: [f64; 2],
    pub transient_range_rpm: [f64; 2],
}

/// Grid-support branches of a variable-speed unit.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Synthetic-inertia gain, s; 0 disables the branch.
    pub kd_s: f64,
    /// Filter time constant of the derivative, s.
    pub tau_d_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MachineModel {
    /// E' behind X'_d (model-spec §8.2).
    #[default]
    Classical,
    /// Flux decay on the d axis, E'_d ≡ 0 (model-spec §8.3).
    OneAxis,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Mechanical {
    /// P_m held at its initial value (governor frozen; the verification setting).
    #[default]
    ConstantPower,
    /// T_m held at its initial value: P_m falls with speed.
    ConstantTorque,
}

/// Synchronous-machine data of a fixed-speed unit. Reactances are per unit on `rating_mva`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MachineSection {
    pub model: MachineModel,
    /// Base of the reactances below, MVA; defaults to the unit's rated power.
    pub rating_mva: Option<f64>,
    pub x_d_pu: f64,
    pub x_q_pu: f64,
    pub x_d_transient_pu: f64,
    pub t_d0_transient_s: f64,
    /// Step-up transformer reactance.
    pub transformer_x_pu: f64,
    /// Extra grid reactance, a calibration knob for the swing frequency (model-spec §8.4).
    pub x_grid_pu: f64,
    /// Damping as a ratio of the electromechanical mode; exclusive with `damping_pu`.
    pub damping_ratio: Option<f64>,
    /// Damping coefficient D on the unit's power base, pu power per pu slip.
    pub damping_pu: Option<f64>,
    pub bus_voltage_pu: f64,
    pub initial_reactive_mvar: f64,
    pub mechanical: Mechanical,
}

impl Default for MachineSection {
    fn default() -> Self {
        // model-spec §8.1 (typical large hydro, [A]) and §8.2 (ζ = 0.2).
        Self {
            model: MachineModel::Classical,
            rating_mva: None,
            x_d_pu: 1.0,
            x_q_pu: 0.65,
            x_d_transient_pu: 0.30,
            t_d0_transient_s: 7.0,
            transformer_x_pu: 0.12,
            x_grid_pu: 0.0,
            damping_ratio: None,
            damping_pu: None,
            bus_voltage_pu: 1.0,
            initial_reactive_mvar: 0.0,
            mechanical: Mechanical::ConstantPower,
        }
    }
}

impl MachineSection {
    /// The damping ratio when neither form is given.
    pub const DEFAULT_DAMPING_RATIO: f64 = 0.2;
}

impl UnitFile {
    /// Reads and validates a unit file.
    pub fn load(path: &Path) -> Result<Self> {
        let unit: Self = read_toml(path, "unit")?;
        check(path, "unit", unit.problems())?;
        Ok(unit)
    }

    /// The machine section with defaults.
    pub fn machine(&self) -> MachineSection {
        self.machine.unwrap_or_default()
    }

    /// Every problem of the file, each naming its key.
    pub fn problems(&self) -> Vec<crate::error::Problem> {
        let mut c = Checker::default();
        c.id("id", &self.id);
        c.positive("rated_power_mw", self.rated_power_mw);
        c.positive("nominal_frequency_hz", self.nominal_frequency_hz);
        c.positive("tau_m_s", self.tau_m_s);
        c.positive("rated_speed_rpm", self.rated_speed_rpm);
        c.finite("initial_power_mw", self.initial_power_mw);
        match self.mode {
            Mode::Turbine if self.initial_power_mw <= 0.0 => c.push(
                "initial_power_mw",
                format!("a unit in turbine mode delivers power: must be > 0, got {}", self.initial_power_mw),
            ),
            Mode::Pump if self.initial_power_mw >= 0.0 => c.push(
                "initial_power_mw",
                format!("a unit in pump mode absorbs power: must be < 0, got {}", self.initial_power_mw),
            ),
            _ => {}
        }
        match self.technology {
            Technology::FixedSpeed => self.fixed_speed_problems(&mut c),
            Technology::VariableSpeed => self.variable_speed_problems(&mut c),
        }
        c.problems
    }

    fn fixed_speed_problems(&self, c: &mut Checker) {
        if self.speed.is_some() {
            c.push("speed", "a fixed-speed unit turns at its synchronous speed: [speed] is for variable-speed units");
        }
        if self.controller.is_some() {
            c.push(
                "controller",
                "a fixed-speed unit has no grid-support controller: [controller] is for variable-speed units",
            );
        }
        for (key, present) in [
            ("converter", self.converter.is_some()),
            ("governor", self.governor.is_some()),
            ("waterway", self.waterway.is_some()),
            ("pump_turbine", self.pump_turbine.is_some()),
            ("fcr", self.fcr.is_some()),
            ("ffr", self.ffr.is_some()),
            ("afrr", self.afrr.is_some()),
            ("measurement", self.measurement.is_some()),
            ("second_unit", self.second_unit.is_some()),
        ] {
            if present {
                c.push(key, format!("[{key}] belongs to the variable-speed model: not used by a fixed-speed unit"));
            }
        }
        if self.nominal_frequency_hz > 0.0 && self.rated_speed_rpm > 0.0 {
            let pole_pairs = 60.0 * self.nominal_frequency_hz / self.rated_speed_rpm;
            if (pole_pairs - pole_pairs.round()).abs() > 1e-6 || pole_pairs.round() < 1.0 {
                c.push(
                    "rated_speed_rpm",
                    format!(
                        "{} rpm is not a synchronous speed at {} Hz (60·f/n = {pole_pairs:.4} pole pairs)",
                        self.rated_speed_rpm, self.nominal_frequency_hz
                    ),
                );
            }
        }
        let m = self.machine();
        if let Some(s) = m.rating_mva {
            c.positive("machine.rating_mva", s);
        }
        c.positive("machine.x_d_pu", m.x_d_pu);
        c.positive("machine.x_q_pu", m.x_q_pu);
        c.positive("machine.x_d_transient_pu", m.x_d_transient_pu);
        c.non_negative("machine.transformer_x_pu", m.transformer_x_pu);
        c.non_negative("machine.x_grid_pu", m.x_grid_pu);
        c.positive("machine.bus_voltage_pu", m.bus_voltage_pu);
        c.finite("machine.initial_reactive_mvar", m.initial_reactive_mvar);
        if m.model == MachineModel::OneAxis {
            c.positive("machine.t_d0_transient_s", m.t_d0_transient_s);
            if m.x_d_transient_pu >= m.x_d_pu {
                c.push(
                    "machine.x_d_transient_pu",
                    format!(
                        "{} must be below x_d_pu {} (transient reactance < synchronous)",
                        m.x_d_transient_pu, m.x_d_pu
                    ),
                );
            }
        }
        match (m.damping_ratio, m.damping_pu) {
            (Some(_), Some(_)) => c.push("machine.damping_pu", "give damping_ratio or damping_pu, not both"),
            (Some(z), None) => c.non_negative("machine.damping_ratio", z),
            (None, Some(d)) => c.non_negative("machine.damping_pu", d),
            (None, None) => {}
        }
        let rating = m.rating_mva.unwrap_or(self.rated_power_mw).max(self.rated_power_mw);
        if self.initial_power_mw.abs() > 1.1 * rating {
            c.push(
                "initial_power_mw",
                format!("{} MW is beyond the machine's rating of {rating} MVA", self.initial_power_mw),
            );
        }
    }

    fn variable_speed_problems(&self, c: &mut Checker) {
        if self.machine.is_some() {
            c.push("machine", "[machine] holds synchronous-machine data: it is for fixed-speed units");
        }
        match &self.speed {
            None => c.push(
                "speed",
                "a variable-speed unit needs a [speed] section (setpoint_rpm, steady_range_rpm, transient_range_rpm)",
            ),
            Some(s) => {
                c.positive("speed.setpoint_rpm", s.setpoint_rpm);
                let steady = c.range("speed.steady_range_rpm", s.steady_range_rpm);
                let transient = c.range("speed.transient_range_rpm", s.transient_range_rpm);
                if steady
                    && transient
                    && (s.transient_range_rpm[0] > s.steady_range_rpm[0]
                        || s.transient_range_rpm[1] < s.steady_range_rpm[1])
                {
                    c.push(
                        "speed.transient_range_rpm",
                        format!("{:?} must contain the steady range {:?}", s.transient_range_rpm, s.steady_range_rpm),
                    );
                }
                if steady && !(s.steady_range_rpm[0]..=s.steady_range_rpm[1]).contains(&s.setpoint_rpm) {
                    c.push(
                        "speed.setpoint_rpm",
                        format!("{} rpm is outside the steady range {:?}", s.setpoint_rpm, s.steady_range_rpm),
                    );
                }
            }
        }
        match &self.controller {
            None => c.push("controller", "a variable-speed unit needs a [controller] section (kd_s, tau_d_s)"),
            Some(k) => {
                if !(k.kd_s.is_finite() && k.kd_s >= 0.0) {
                    c.push(
                        "controller.kd_s",
                        format!(
                            "the synthetic-inertia gain must be 0 (branch off) or more, got {}: a negative gain \
                             would push the frequency further",
                            k.kd_s
                        ),
                    );
                }
                c.positive("controller.tau_d_s", k.tau_d_s);
            }
        }
        super::variable_speed::problems(
            c,
            self.rated_power_mw,
            &self.converter(),
            &self.governor(),
            &self.waterway(),
            &self.pump_turbine(),
            &self.fcr(),
            &self.ffr(),
            &self.afrr(),
            self.measurement(),
            self.second_unit.as_ref(),
        );
        let range = self.converter_power_range_mw(self.mode);
        if range[0] < range[1] && !(range[0]..=range[1]).contains(&self.initial_power_mw) {
            c.push(
                "initial_power_mw",
                format!("{} MW is outside the converter's power range {range:?} MW", self.initial_power_mw),
            );
        }
        if let Some(s) = self.second_unit {
            let range = self.converter_power_range_mw(s.mode);
            if range[0] < range[1] && !(range[0]..=range[1]).contains(&s.initial_power_mw) {
                c.push(
                    "second_unit.initial_power_mw",
                    format!("{} MW is outside the converter's power range {range:?} MW", s.initial_power_mw),
                );
            }
        }
    }

    pub fn converter(&self) -> ConverterSection {
        self.converter.unwrap_or_default()
    }

    pub fn governor(&self) -> GovernorSection {
        self.governor.unwrap_or_default()
    }

    pub fn waterway(&self) -> WaterwaySection {
        self.waterway.unwrap_or_default()
    }

    pub fn pump_turbine(&self) -> PumpTurbineSection {
        self.pump_turbine.unwrap_or_default()
    }

    pub fn fcr(&self) -> FcrSection {
        self.fcr.unwrap_or_default()
    }

    pub fn ffr(&self) -> FfrSection {
        self.ffr.unwrap_or_default()
    }

    pub fn afrr(&self) -> AfrrSection {
        self.afrr.unwrap_or_default()
    }

    pub fn measurement(&self) -> MeasurementSection {
        self.measurement.unwrap_or_default()
    }

    /// Number of machines the file describes (1, or 2 with `[second_unit]`).
    pub fn unit_count(&self) -> usize {
        1 + usize::from(self.second_unit.is_some())
    }

    /// The converter's electrical power limits for a machine in `mode`, MW (model-spec §6:
    /// [0, 1.05·P_b] turbine, [−1.05·P_b, 0] pump, unless the file gives them).
    pub fn converter_power_range_mw(&self, mode: Mode) -> [f64; 2] {
        self.converter().power_range_mw.unwrap_or(match mode {
            Mode::Turbine => [0.0, 1.05 * self.rated_power_mw],
            Mode::Pump => [-1.05 * self.rated_power_mw, 0.0],
        })
    }
}
