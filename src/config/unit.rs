//! Unit files: a modelled generating unit and everything it owns (rating, inertia, speed band,
//! machine data, controller, converter and store). Defaults are those of
//! shared/design/model-spec.md; every number may be overridden in the file, and nothing here
//! assumes a particular plant, technology's numbers or frequency: the one plant's data (Frades 2's
//! waterway and pump-turbine) are used only as a named preset, and [`UnitFile::defaults_used`]
//! says when a file left them to it. Ranges of the numbers are in `bounds.rs`; the model's
//! step-size checks are in `model`.
//!
//! Five technologies: machines with a rotor (`fixed-speed`, `variable-speed`,
//! `synchronous-condenser`) declare `tau_m_s` and `rated_speed_rpm`; converters (`grid-forming`,
//! `grid-following`) declare their inertia in their own section and draw it from `[storage]`.

use super::bounds as b;
use super::converter::{CondenserSection, GridFollowingSection, GridFormingSection, StorageSection};
use super::variable_speed::{
    AfrrSection, ConverterSection, FcrFile, FcrSection, FfrFile, FfrSection, GovernorSection, MeasurementSection,
    PumpTurbineFile, PumpTurbineSection, SecondUnitSection, WaterwayFile, WaterwaySection,
};
use super::{check, read_toml, Checker};
use crate::error::{num, nums, Result};
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Technology {
    FixedSpeed,
    VariableSpeed,
    /// A virtual synchronous machine behind X_eff with an energy store (model-spec §17.1).
    GridForming,
    /// A PLL-synchronised converter with synthetic inertia and an energy store (§17.2).
    GridFollowing,
    /// The fixed-speed machine at P₀ = 0 without a prime mover, optional flywheel (§17.3).
    SynchronousCondenser,
}

impl Technology {
    /// The name a unit file uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::FixedSpeed => "fixed-speed",
            Self::VariableSpeed => "variable-speed",
            Self::GridForming => "grid-forming",
            Self::GridFollowing => "grid-following",
            Self::SynchronousCondenser => "synchronous-condenser",
        }
    }

    /// Whether the unit has a rotor (and so `tau_m_s` and `rated_speed_rpm`).
    pub fn has_rotor(self) -> bool {
        matches!(self, Self::FixedSpeed | Self::VariableSpeed | Self::SynchronousCondenser)
    }

    /// Whether it is a synchronous machine on the grid (an electromechanical swing, no speed band).
    pub fn is_synchronous_machine(self) -> bool {
        matches!(self, Self::FixedSpeed | Self::SynchronousCondenser)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    Turbine,
    Pump,
}

/// A unit file.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UnitFile {
    pub id: String,
    pub name: String,
    pub technology: Technology,
    /// Turbine or pump: fixed- and variable-speed units only.
    pub mode: Option<Mode>,
    /// Power base of τ_m, K_d, H and every per-unit value of the file, MW.
    pub rated_power_mw: f64,
    pub nominal_frequency_hz: f64,
    /// Mechanical time constant J·ω_b²/P_b, s (units with a rotor).
    pub tau_m_s: Option<f64>,
    /// Speed base (ν = 1), rpm; the synchronous speed of a synchronous machine (units with a rotor).
    pub rated_speed_rpm: Option<f64>,
    /// Electrical power at the start, MW (negative in pump mode or while charging; 0 for a
    /// condenser).
    pub initial_power_mw: f64,
    /// Electrical base angular frequency ω_b of every angle equation, rad/s; default 2π·f₀.
    pub base_angular_frequency_rad_s: Option<f64>,
    pub speed: Option<SpeedSection>,
    pub controller: Option<ControllerSection>,
    pub machine: Option<MachineSection>,
    // Variable-speed units only (config/variable_speed.rs); model-spec defaults when absent,
    // Frades 2's preset for the waterway and the pump-turbine (reported by `defaults_used`).
    pub converter: Option<ConverterSection>,
    pub governor: Option<GovernorSection>,
    pub waterway: Option<WaterwayFile>,
    pub pump_turbine: Option<PumpTurbineFile>,
    pub fcr: Option<FcrFile>,
    pub ffr: Option<FfrFile>,
    pub afrr: Option<AfrrSection>,
    pub measurement: Option<MeasurementSection>,
    /// A second machine on the same waterway: the file then describes a station of two.
    pub second_unit: Option<SecondUnitSection>,
    // Converters and the condenser (config/converter.rs).
    pub grid_forming: Option<GridFormingSection>,
    pub grid_following: Option<GridFollowingSection>,
    pub storage: Option<StorageSection>,
    pub condenser: Option<CondenserSection>,
}

/// Speed set-point and ranges of a variable-speed unit.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpeedSection {
    pub setpoint_rpm: f64,
    #[serde(deserialize_with = "super::pair")]
    pub steady_range_rpm: [f64; 2],
    #[serde(deserialize_with = "super::pair")]
    pub transient_range_rpm: [f64; 2],
}

/// Grid-support branches of a variable-speed unit.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Synthetic-inertia gain, s; 0 disables the branch.
    pub kd_s: f64,
    /// Filter time constant of the derivative, s.
    pub tau_d_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MachineModel {
    /// E' behind X'_d (model-spec §8.2).
    #[default]
    Classical,
    /// Flux decay on the d axis, E'_d ≡ 0 (model-spec §8.3).
    OneAxis,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Mechanical {
    /// P_m held at its initial value (governor frozen; the verification setting).
    #[default]
    ConstantPower,
    /// T_m held at its initial value: P_m falls with speed.
    ConstantTorque,
}

/// Synchronous-machine data of a fixed-speed unit. Reactances are per unit on `rating_mva`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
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
        let p_ok = c.bounded(&b::RATED_POWER, self.rated_power_mw);
        let f_ok = c.bounded(&b::NOMINAL_FREQUENCY, self.nominal_frequency_hz);
        let n_ok = self.rated_speed_rpm.is_none_or(|n| b::RATED_SPEED.holds(n));
        c.finite("initial_power_mw", self.initial_power_mw);
        if let Some(w) = self.base_angular_frequency_rad_s {
            // Within 10 % of 2π·f₀: a rounded value (DyCoV's 314) is fine, a wrong unit is not.
            let nominal = 2.0 * std::f64::consts::PI * self.nominal_frequency_hz;
            if !(w.is_finite() && (w - nominal).abs() <= 0.1 * nominal) {
                c.push(
                    "base_angular_frequency_rad_s",
                    format!("{} rad/s is not within 10 % of 2π·f₀ = {} rad/s", num(w), num(nominal)),
                );
            }
        }
        self.rotor_problems(&mut c);
        // Checks against the bases only once the bases themselves are sound.
        let bases_ok = p_ok && f_ok && n_ok;
        match self.technology {
            Technology::FixedSpeed => self.machine_problems(&mut c, bases_ok),
            Technology::VariableSpeed => self.variable_speed_problems(&mut c, bases_ok),
            Technology::SynchronousCondenser => self.condenser_problems(&mut c, bases_ok),
            Technology::GridForming | Technology::GridFollowing => self.converter_problems(&mut c),
        }
        c.problems
    }

    /// Time constants of the unit file that the integrator must resolve, with their keys: the
    /// model checks each against two steps once the step is known. (The variable-speed station
    /// lists its own, `VariableSpeedStation::time_constants`.)
    pub fn time_constants(&self) -> Vec<(&'static str, f64)> {
        let m = self.machine();
        match (self.technology, m.model) {
            (Technology::FixedSpeed, MachineModel::OneAxis) => vec![("machine.t_d0_transient_s", m.t_d0_transient_s)],
            _ => Vec::new(),
        }
    }

    /// What the file left to a preset of plant data, in words, for the scorecard's `notes`:
    /// a variable-speed unit without `[waterway]` or `[pump_turbine]` runs Frades 2's.
    pub fn defaults_used(&self) -> Vec<String> {
        if self.technology != Technology::VariableSpeed {
            return Vec::new();
        }
        let mut out = Vec::new();
        if self.waterway.is_none() {
            out.push(format!(
                "unit `{}` has no [waterway]: Frades 2's waterway (preset = \"frades2\", model-spec §3.4) was \
                 simulated",
                self.id
            ));
        }
        if self.pump_turbine.is_none() {
            out.push(format!(
                "unit `{}` has no [pump_turbine]: Frades 2's characteristic (preset = \"frades2\", model-spec §4) \
                 was simulated",
                self.id
            ));
        }
        out
    }

    /// The keys every technology has or must not have: a rotor's `tau_m_s` and `rated_speed_rpm`,
    /// a turbine or pump `mode`, and each technology's own sections.
    fn rotor_problems(&self, c: &mut Checker) {
        let tech = self.technology;
        if tech.has_rotor() {
            match self.tau_m_s {
                Some(t) => {
                    c.bounded(&b::TAU_M, t);
                }
                None => c.push("tau_m_s", format!("a {} unit has a rotor: give its tau_m_s", tech.name())),
            }
            match self.rated_speed_rpm {
                Some(n) => {
                    c.bounded(&b::RATED_SPEED, n);
                }
                None => {
                    c.push("rated_speed_rpm", format!("a {} unit has a rotor: give its rated_speed_rpm", tech.name()));
                }
            }
        } else {
            for (key, given) in
                [("tau_m_s", self.tau_m_s.is_some()), ("rated_speed_rpm", self.rated_speed_rpm.is_some())]
            {
                if given {
                    c.push(
                        key,
                        format!(
                            "a {} unit has no rotor: its inertia is declared in [{}] and drawn from [storage]",
                            tech.name(),
                            tech.name().replace('-', "_")
                        ),
                    );
                }
            }
        }
        match (tech, self.mode) {
            (Technology::FixedSpeed | Technology::VariableSpeed, None) => {
                c.push("mode", "give the mode: \"turbine\" (power > 0) or \"pump\" (power < 0)");
            }
            (Technology::FixedSpeed | Technology::VariableSpeed, Some(Mode::Turbine))
                if self.initial_power_mw <= 0.0 =>
            {
                c.push(
                    "initial_power_mw",
                    format!("a unit in turbine mode delivers power: must be > 0, got {}", num(self.initial_power_mw)),
                );
            }
            (Technology::FixedSpeed | Technology::VariableSpeed, Some(Mode::Pump)) if self.initial_power_mw >= 0.0 => {
                c.push(
                    "initial_power_mw",
                    format!("a unit in pump mode absorbs power: must be < 0, got {}", num(self.initial_power_mw)),
                );
            }
            (Technology::FixedSpeed | Technology::VariableSpeed, Some(_)) | (_, None) => {}
            (_, Some(_)) => c.push(
                "mode",
                format!(
                    "turbine or pump is for hydro units; a {} unit's sign of initial_power_mw says whether it \
                     delivers or absorbs",
                    tech.name()
                ),
            ),
        }
        let own: &[&str] = match tech {
            Technology::FixedSpeed => &["machine"],
            Technology::SynchronousCondenser => &["machine", "condenser"],
            Technology::VariableSpeed => &[
                "speed",
                "controller",
                "converter",
                "governor",
                "waterway",
                "pump_turbine",
                "fcr",
                "ffr",
                "afrr",
                "measurement",
                "second_unit",
            ],
            Technology::GridForming => &["grid_forming", "storage"],
            Technology::GridFollowing => &["grid_following", "storage"],
        };
        for (key, given) in self.sections_given() {
            if given && !own.contains(&key) {
                let belongs = match key {
                    "machine" => "the synchronous-machine data of fixed-speed units and condensers",
                    "condenser" => "synchronous condensers",
                    "grid_forming" => "grid-forming units",
                    "grid_following" => "grid-following units",
                    "storage" => "the store of converter units (grid-forming, grid-following)",
                    _ => "the variable-speed model",
                };
                c.push(key, format!("[{key}] belongs to {belongs}: not used by a {} unit", tech.name()));
            }
        }
    }

    /// Which optional sections the file gives, by key.
    fn sections_given(&self) -> [(&'static str, bool); 16] {
        [
            ("speed", self.speed.is_some()),
            ("controller", self.controller.is_some()),
            ("machine", self.machine.is_some()),
            ("converter", self.converter.is_some()),
            ("governor", self.governor.is_some()),
            ("waterway", self.waterway.is_some()),
            ("pump_turbine", self.pump_turbine.is_some()),
            ("fcr", self.fcr.is_some()),
            ("ffr", self.ffr.is_some()),
            ("afrr", self.afrr.is_some()),
            ("measurement", self.measurement.is_some()),
            ("second_unit", self.second_unit.is_some()),
            ("grid_forming", self.grid_forming.is_some()),
            ("grid_following", self.grid_following.is_some()),
            ("storage", self.storage.is_some()),
            ("condenser", self.condenser.is_some()),
        ]
    }

    fn condenser_problems(&self, c: &mut Checker, bases_ok: bool) {
        if self.initial_power_mw != 0.0 {
            c.push(
                "initial_power_mw",
                format!(
                    "a synchronous condenser has no prime mover: its active power is 0, got {}",
                    num(self.initial_power_mw)
                ),
            );
        }
        self.condenser.unwrap_or_default().problems(c);
        self.machine_problems(c, bases_ok);
    }

    fn converter_problems(&self, c: &mut Checker) {
        let (pb, p0, f0) = (self.rated_power_mw, self.initial_power_mw, self.nominal_frequency_hz);
        match (self.technology, self.grid_forming, self.grid_following) {
            (Technology::GridForming, Some(g), _) => g.problems(c, pb, p0, f0),
            (Technology::GridForming, None, _) => c.push(
                "grid_forming",
                "a grid-forming unit needs a [grid_forming] section (inertia_h_s or tau_s, damping_pu, x_eff_pu)",
            ),
            (_, _, Some(g)) => g.problems(c, pb, p0, f0),
            (_, _, None) => c.push("grid_following", "a grid-following unit needs a [grid_following] section (kd_s)"),
        }
        match &self.storage {
            Some(s) => s.problems(c),
            None => c.push(
                "storage",
                "a converter draws every MWh of inertial power from a store: give [storage] (capacity_mwh)",
            ),
        }
    }

    /// The synchronous machine of a fixed-speed unit or a condenser.
    fn machine_problems(&self, c: &mut Checker, bases_ok: bool) {
        let n_b = self.rated_speed_rpm.unwrap_or(0.0);
        if bases_ok {
            let pole_pairs = 60.0 * self.nominal_frequency_hz / n_b;
            if (pole_pairs - pole_pairs.round()).abs() > 1e-6 || pole_pairs.round() < 1.0 {
                c.push(
                    "rated_speed_rpm",
                    format!(
                        "{} rpm is not a synchronous speed at {} Hz (60·f/n = {pole_pairs:.4} pole pairs)",
                        num(n_b),
                        num(self.nominal_frequency_hz)
                    ),
                );
            }
        }
        let m = self.machine();
        let p_b = self.rated_power_mw;
        let mut rating = p_b;
        if let Some(s) = m.rating_mva {
            let f = b::RATING_FACTOR;
            if !bases_ok
                || c.within(
                    "machine.rating_mva",
                    s,
                    [p_b / f, f * p_b],
                    "MVA",
                    "within a factor of 10 of rated_power_mw: the reactances are converted by their ratio",
                )
            {
                rating = s.max(p_b);
            }
        }
        c.bounded(&b::X_D, m.x_d_pu);
        c.bounded(&b::X_Q, m.x_q_pu);
        let xt_ok = c.bounded(&b::X_D_TRANSIENT, m.x_d_transient_pu);
        c.bounded(&b::TRANSFORMER_X, m.transformer_x_pu);
        c.bounded(&b::X_GRID, m.x_grid_pu);
        c.bounded(&b::BUS_VOLTAGE, m.bus_voltage_pu);
        if m.model == MachineModel::OneAxis {
            c.bounded(&b::T_D0, m.t_d0_transient_s);
            if xt_ok && m.x_d_transient_pu >= m.x_d_pu {
                c.push(
                    "machine.x_d_transient_pu",
                    format!(
                        "{} must be below x_d_pu {} (transient reactance < synchronous)",
                        num(m.x_d_transient_pu),
                        num(m.x_d_pu)
                    ),
                );
            }
        }
        match (m.damping_ratio, m.damping_pu) {
            (Some(_), Some(_)) => c.push("machine.damping_pu", "give damping_ratio or damping_pu, not both"),
            (Some(z), None) => {
                c.bounded(&b::DAMPING_RATIO, z);
            }
            (None, Some(d)) => {
                c.bounded(&b::DAMPING_PU, d);
            }
            (None, None) => {}
        }
        if bases_ok {
            c.within(
                "machine.initial_reactive_mvar",
                m.initial_reactive_mvar,
                [-1.1 * rating, 1.1 * rating],
                "Mvar",
                "within the machine's rating",
            );
            if self.initial_power_mw.abs() > 1.1 * rating {
                c.push(
                    "initial_power_mw",
                    format!("{} MW is beyond the machine's rating of {} MVA", num(self.initial_power_mw), num(rating)),
                );
            }
        }
    }

    /// `[speed]` of a variable-speed unit: set-point and ranges within 10–200 % of rated.
    fn speed_problems(&self, c: &mut Checker, bases_ok: bool) {
        match &self.speed {
            None => c.push(
                "speed",
                "a variable-speed unit needs a [speed] section (setpoint_rpm, steady_range_rpm, transient_range_rpm)",
            ),
            Some(s) if bases_ok => {
                let n_b = self.rated_speed_rpm.unwrap_or(0.0);
                let [lo, hi] = b::SPEED_SHARE;
                let band = [lo * n_b, hi * n_b];
                let why = "an operating speed is 10–200 % of rated_speed_rpm";
                let set_ok = c.within("speed.setpoint_rpm", s.setpoint_rpm, band, "rpm", why);
                let mut in_band = |key: &str, r: [f64; 2]| {
                    if r.iter().all(|v| (band[0]..=band[1]).contains(v)) {
                        c.ordered(key, r)
                    } else {
                        c.push(
                            key,
                            format!(
                                "both ends must be in [{}, {}] rpm ({why}), got {}",
                                num(band[0]),
                                num(band[1]),
                                nums(&r)
                            ),
                        );
                        false
                    }
                };
                let steady = in_band("speed.steady_range_rpm", s.steady_range_rpm);
                let transient = in_band("speed.transient_range_rpm", s.transient_range_rpm);
                if steady
                    && transient
                    && (s.transient_range_rpm[0] > s.steady_range_rpm[0]
                        || s.transient_range_rpm[1] < s.steady_range_rpm[1])
                {
                    c.push(
                        "speed.transient_range_rpm",
                        format!(
                            "{} must contain the steady range {}",
                            nums(&s.transient_range_rpm),
                            nums(&s.steady_range_rpm)
                        ),
                    );
                }
                if set_ok && steady && !(s.steady_range_rpm[0]..=s.steady_range_rpm[1]).contains(&s.setpoint_rpm) {
                    c.push(
                        "speed.setpoint_rpm",
                        format!(
                            "{} rpm is outside the steady range {}",
                            num(s.setpoint_rpm),
                            nums(&s.steady_range_rpm)
                        ),
                    );
                }
            }
            Some(_) => {}
        }
    }

    fn variable_speed_problems(&self, c: &mut Checker, bases_ok: bool) {
        if self.machine.is_some() {
            c.push("machine", "[machine] holds synchronous-machine data: it is for fixed-speed units");
        }
        self.speed_problems(c, bases_ok);
        match &self.controller {
            None => c.push("controller", "a variable-speed unit needs a [controller] section (kd_s, tau_d_s)"),
            Some(k) => {
                c.bounded(&b::KD, k.kd_s);
                c.bounded(&b::TAU_D, k.tau_d_s);
            }
        }
        if !bases_ok {
            return;
        }
        super::variable_speed::problems(
            c,
            super::variable_speed::UnitBases { p_b: self.rated_power_mw, f0: self.nominal_frequency_hz },
            &super::variable_speed::Sections {
                converter: self.converter(),
                governor: self.governor(),
                waterway: self.waterway.as_ref(),
                pump_turbine: self.pump_turbine.as_ref(),
                fcr: self.fcr.unwrap_or_default(),
                ffr: self.ffr.unwrap_or_default(),
                afrr: self.afrr(),
                measurement: self.measurement(),
                second: self.second_unit.as_ref(),
            },
        );
        let range = self.converter_power_range_mw(self.mode());
        if !c.has("converter.power_range_mw")
            && range[0] < range[1]
            && !(range[0]..=range[1]).contains(&self.initial_power_mw)
        {
            c.push(
                "initial_power_mw",
                format!("{} MW is outside the converter's power range {} MW", num(self.initial_power_mw), nums(&range)),
            );
        }
        if let Some(s) = self.second_unit {
            let range = self.converter_power_range_mw(s.mode);
            if !c.has("converter.power_range_mw")
                && range[0] < range[1]
                && !(range[0]..=range[1]).contains(&s.initial_power_mw)
            {
                c.push(
                    "second_unit.initial_power_mw",
                    format!(
                        "{} MW is outside the converter's power range {} MW",
                        num(s.initial_power_mw),
                        nums(&range)
                    ),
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

    /// The waterway the model runs: the file's, with its preset; Frades 2's when absent.
    pub fn waterway(&self) -> WaterwaySection {
        self.waterway.map_or_else(WaterwaySection::default, |w| w.resolve())
    }

    /// The pump-turbine characteristic the model runs: the file's, with its preset; Frades 2's
    /// when absent.
    pub fn pump_turbine(&self) -> PumpTurbineSection {
        self.pump_turbine.map_or_else(PumpTurbineSection::default, |p| p.resolve())
    }

    /// The FCR branch, its default deadband scaled to the nominal frequency.
    pub fn fcr(&self) -> FcrSection {
        self.fcr.unwrap_or_default().resolve(self.nominal_frequency_hz)
    }

    /// The FFR branch, its default trigger scaled to the nominal frequency.
    pub fn ffr(&self) -> FfrSection {
        self.ffr.unwrap_or_default().resolve(self.nominal_frequency_hz)
    }

    pub fn afrr(&self) -> AfrrSection {
        self.afrr.unwrap_or_default()
    }

    pub fn measurement(&self) -> MeasurementSection {
        self.measurement.unwrap_or_default()
    }

    /// Turbine or pump (validated present for hydro units; `Turbine` for the other technologies,
    /// where it means nothing).
    pub fn mode(&self) -> Mode {
        self.mode.unwrap_or(Mode::Turbine)
    }

    /// Mechanical time constant of the rotor, s: τ_m plus a condenser's flywheel; 0 for a unit
    /// without a rotor.
    pub fn rotor_tau_s(&self) -> f64 {
        self.tau_m_s.unwrap_or(0.0) + self.condenser.map_or(0.0, |c| c.flywheel_tau_s)
    }

    /// Whether a measured operating point `p_mw` has the sign of the file's `initial_power_mw`
    /// (generating, or pumping and charging); `None` when either is below 5 % of the rating,
    /// where the sign says nothing (a condenser, a store at rest).
    pub fn power_sign_agrees(&self, p_mw: f64) -> Option<bool> {
        let material = |p: f64| p.abs() >= 0.05 * self.rated_power_mw;
        (material(p_mw) && material(self.initial_power_mw)).then(|| p_mw.signum() == self.initial_power_mw.signum())
    }

    /// Speed base of a unit with a rotor, rpm.
    pub fn speed_base_rpm(&self) -> Option<f64> {
        self.rated_speed_rpm
    }

    /// Base angular frequency ω_b of the angle equations, rad/s: the file's, or 2π·f₀.
    pub fn omega_b(&self) -> f64 {
        self.base_angular_frequency_rad_s.unwrap_or(2.0 * std::f64::consts::PI * self.nominal_frequency_hz)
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
