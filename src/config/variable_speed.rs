//! Unit-file sections of a variable-speed (DFIM) unit beyond `[speed]` and `[controller]`:
//! converter, speed governor, waterway, pump-turbine characteristic, the FCR / FFR / aFRR
//! branches, the frequency measurement, and an optional second unit on the same waterway.
//!
//! Every section and every key is optional; the defaults are those of
//! shared/design/model-spec.md (§3.4, §4, §5, §6, §7, §14). Powers are in MW and frequencies in
//! Hz at the file's edge; the model converts them to per unit of the unit's own rating and
//! nominal frequency. Validation returns every problem, each keyed by its dotted TOML path.

use super::unit::Mode;
use super::Checker;
use serde::Deserialize;

/// Converter power control (model-spec §6).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConverterSection {
    /// Closed-loop power response time constant τ_c, s.
    pub tau_c_s: f64,
    /// Electrical power limits [P_min, P_max], MW. Default: [0, 1.05·P_b] in turbine mode,
    /// [−1.05·P_b, 0] in pump mode.
    pub power_range_mw: Option<[f64; 2]>,
    /// Speed-margin soft limiter k_ν on the grid-support power (model-spec §6).
    pub soft_limiter: bool,
}

impl Default for ConverterSection {
    fn default() -> Self {
        Self { tau_c_s: 0.02, power_range_mw: None, soft_limiter: true }
    }
}

/// Speed governor on the guide vanes (model-spec §5.1, pump mode §5.2).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GovernorSection {
    /// Speed loop on or off. Default: on in turbine mode (control strategy 2), off in pump mode
    /// (guide vanes held at the pump opening, §5.2). In pump mode the loop acts with reversed sign.
    pub enabled: Option<bool>,
    /// Proportional gain K_p, pu opening per pu speed.
    pub kp: f64,
    /// Integral time T_i, s.
    pub ti_s: f64,
    /// Servo time constant T_y, s.
    pub servo_s: f64,
    /// Guide-vane rate limit R_y, pu opening per s.
    pub rate_pu_per_s: f64,
    /// Guide-vane position limits [y_min, y_max], pu.
    pub opening_range_pu: [f64; 2],
    /// Speed measurement lag τ_n, s (0 = none).
    pub speed_filter_s: f64,
}

impl Default for GovernorSection {
    fn default() -> Self {
        Self {
            enabled: None,
            kp: 3.0,
            ti_s: 6.0,
            servo_s: 0.2,
            rate_pu_per_s: 0.1,
            opening_range_pu: [0.0, 1.15],
            speed_filter_s: 0.0,
        }
    }
}

/// One conduit of the waterway (model-spec §3.1, §3.3), on the one-unit flow base. Every key
/// is optional: the conduit's model-spec default (§3.4) fills what is not given.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ConduitSection {
    /// Water starting time T_w = L·Q_b/(g·A·H_b), s.
    pub water_time_s: Option<f64>,
    /// Head loss at one-unit rated flow, pu of the head base.
    pub loss_pu: Option<f64>,
    /// Number of lumped RLC segments of the elastic model (§3.3); 0 = rigid column (default).
    pub segments: Option<u32>,
    /// Length L, m (elastic model: wave travel time L/a).
    pub length_m: Option<f64>,
    /// Pressure-wave speed a, m/s (elastic model).
    pub wave_speed_m_s: Option<f64>,
}

/// A conduit with every value resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conduit {
    pub water_time_s: f64,
    pub loss_pu: f64,
    pub segments: u32,
    pub length_m: f64,
    pub wave_speed_m_s: f64,
}

impl ConduitSection {
    /// The file's values over the conduit's defaults.
    pub fn resolve(&self, default: Conduit) -> Conduit {
        Conduit {
            water_time_s: self.water_time_s.unwrap_or(default.water_time_s),
            loss_pu: self.loss_pu.unwrap_or(default.loss_pu),
            segments: self.segments.unwrap_or(default.segments),
            length_m: self.length_m.unwrap_or(default.length_m),
            wave_speed_m_s: self.wave_speed_m_s.unwrap_or(default.wave_speed_m_s),
        }
    }
}

/// A surge tank (model-spec §3.1, eq. 3).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TankSection {
    /// C_s = A_s·H_b/Q_b, s.
    pub capacity_s: Option<f64>,
}

/// Rigid-column waterway between two reservoirs (model-spec §3.2, §3.4); any conduit but the
/// unit branch may be elastic (§3.3).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaterwaySection {
    /// Head base H_b, m.
    pub head_base_m: f64,
    /// Flow base Q_b (one unit), m³/s.
    pub flow_base_m3_s: f64,
    /// Gross head H_g between the reservoirs, m.
    pub gross_head_m: f64,
    pub headrace: ConduitSection,
    pub upper_tank: TankSection,
    /// Shared penstock (with the sandtrap).
    pub penstock: ConduitSection,
    /// Each unit's branch (spiral case, runner, draft tube, valves); rigid.
    pub branch: ConduitSection,
    /// Shared draft-tube manifold to the lower surge tank.
    pub downstream: ConduitSection,
    pub lower_tank: TankSection,
    pub tailrace: ConduitSection,
}

impl Default for WaterwaySection {
    fn default() -> Self {
        Self {
            head_base_m: 412.0,
            flow_base_m3_s: 108.0,
            gross_head_m: 422.0,
            headrace: ConduitSection::default(),
            upper_tank: TankSection::default(),
            penstock: ConduitSection::default(),
            branch: ConduitSection::default(),
            downstream: ConduitSection::default(),
            lower_tank: TankSection::default(),
            tailrace: ConduitSection::default(),
        }
    }
}

/// The five conduits of a waterway, resolved, in flow order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conduits {
    pub headrace: Conduit,
    pub penstock: Conduit,
    pub branch: Conduit,
    pub downstream: Conduit,
    pub tailrace: Conduit,
}

impl WaterwaySection {
    /// model-spec §3.4 (Frades 2 / Venda Nova III, partly [A]): T_w, r, L; wave speed 1100 m/s
    /// for the steel-lined penstock, 1000 m/s elsewhere (§3.3, [A]); all rigid by default.
    pub fn conduits(&self) -> Conduits {
        let d = |water_time_s, loss_pu, length_m, wave_speed_m_s| Conduit {
            water_time_s,
            loss_pu,
            segments: 0,
            length_m,
            wave_speed_m_s,
        };
        Conduits {
            headrace: self.headrace.resolve(d(0.671, 0.0020, 2840.0, 1000.0)),
            penstock: self.penstock.resolve(d(0.272, 0.0015, 450.0, 1100.0)),
            branch: self.branch.resolve(d(0.267, 0.0040, 150.0, 1000.0)),
            downstream: self.downstream.resolve(d(0.084, 0.0005, 200.0, 1000.0)),
            tailrace: self.tailrace.resolve(d(0.307, 0.0005, 1300.0, 1000.0)),
        }
    }

    /// Upper and lower surge-tank capacities C_u, C_l, s (model-spec §3.4: 506 s, 1526 s).
    pub fn tank_capacities_s(&self) -> (f64, f64) {
        (self.upper_tank.capacity_s.unwrap_or(506.0), self.lower_tank.capacity_s.unwrap_or(1526.0))
    }
}

/// Most segments an elastic conduit may have.
pub const MAX_SEGMENTS: u32 = 64;

/// Which pump-turbine characteristic. Only the parametric one of §4.1–§4.2 exists; tabulated
/// Suter characteristics (§4.3) will be another variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CharacteristicKind {
    #[default]
    Parametric,
}

/// Pump-turbine characteristic coefficients (model-spec §4.1 turbine, §4.2 pump).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PumpTurbineSection {
    pub characteristic: CharacteristicKind,
    /// No-load flow at rated head q_nl, pu.
    pub no_load_flow_pu: f64,
    /// ∂q11/∂n11, c_q.
    pub flow_speed_slope: f64,
    /// Efficiency curvature k_n versus unit speed.
    pub efficiency_curvature: f64,
    /// Normalised optimum unit speed n11*.
    pub optimum_unit_speed: f64,
    /// Pump shut-off head coefficient a_0.
    pub pump_a0: f64,
    /// Pump head-flow curvature a_2.
    pub pump_a2: f64,
    /// Pump shaft-power law b_0, b_1.
    pub pump_b0: f64,
    pub pump_b1: f64,
    /// Pump design opening y_p, pu.
    pub pump_opening_pu: f64,
    /// Guide-vane sensitivity of the pump loss coefficient k_yp.
    pub pump_opening_sensitivity: f64,
}

impl Default for PumpTurbineSection {
    fn default() -> Self {
        Self {
            characteristic: CharacteristicKind::Parametric,
            no_load_flow_pu: 0.12,
            flow_speed_slope: -0.30,
            efficiency_curvature: 8.0,
            optimum_unit_speed: 1.0,
            pump_a0: 1.352,
            pump_a2: 0.4875,
            pump_b0: 0.5898,
            pump_b1: 0.4915,
            pump_opening_pu: 0.80,
            pump_opening_sensitivity: 0.5,
        }
    }
}

/// Frequency containment reserve branch (model-spec §7.2).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FcrSection {
    pub enabled: bool,
    /// Permanent droop B_s, pu frequency per pu power.
    pub droop: f64,
    /// First-order lag τ_P, s.
    pub tau_s: f64,
    /// Capacity R_FCR, MW; default 0.1·P_b.
    pub capacity_mw: Option<f64>,
    /// Apply the capacity clamp (mandatory in practice; off only for the negative test of V3).
    pub clamp: bool,
    /// Deadband ε, Hz.
    pub deadband_hz: f64,
}

impl Default for FcrSection {
    fn default() -> Self {
        Self { enabled: false, droop: 0.04, tau_s: 2.0, capacity_mw: None, clamp: true, deadband_hz: 0.01 }
    }
}

/// Fast frequency reserve branch: a power step on under-frequency (model-spec §7.3).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FfrSection {
    pub enabled: bool,
    /// Trigger: measured frequency below nominal + this deviation, Hz (negative).
    pub trigger_deviation_hz: f64,
    /// Time to full activation T_act, s.
    pub activation_s: f64,
    /// Support (hold) duration T_sup, s.
    pub support_s: f64,
    /// Support power P_FFR, MW; default 0.1·P_b.
    pub power_mw: Option<f64>,
    /// Ramp-down rate, MW/s; default 0.2·P_FFR per s.
    pub ramp_down_mw_per_s: Option<f64>,
    /// Lockout after deactivation before the branch re-arms, s.
    pub lockout_s: f64,
}

impl Default for FfrSection {
    fn default() -> Self {
        Self {
            enabled: false,
            trigger_deviation_hz: -0.3,
            activation_s: 1.3,
            support_s: 5.0,
            power_mw: None,
            ramp_down_mw_per_s: None,
            lockout_s: 900.0,
        }
    }
}

/// Automatic frequency restoration reserve: a rate-limited set-point change (model-spec §7.4).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AfrrSection {
    pub enabled: bool,
    /// Time the set-point change starts, s.
    pub start_s: f64,
    /// Set-point change, MW (signed, generator convention).
    pub change_mw: f64,
    /// Time for full activation, s.
    pub full_activation_s: f64,
}

impl Default for AfrrSection {
    fn default() -> Self {
        Self { enabled: false, start_s: 0.0, change_mw: 0.0, full_activation_s: 300.0 }
    }
}

/// Grid-frequency measurement feeding the grid-support branches (model-spec §7).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeasurementSection {
    /// First-order lag τ_f of the PLL / measurement, s (0 = ideal; the verification setting).
    pub tau_f_s: f64,
}

impl Default for MeasurementSection {
    fn default() -> Self {
        Self { tau_f_s: 0.02 }
    }
}

/// A second, identical machine on the same waterway. With a different mode it makes the
/// hydraulic short circuit (one unit pumping, one turbining).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SecondUnitSection {
    pub mode: Mode,
    /// Electrical power of the second unit at the start, MW (negative in pump mode).
    pub initial_power_mw: f64,
}

/// Validation of the sections above; `p_b` is the unit's rated power, MW.
#[allow(clippy::too_many_arguments)]
pub(crate) fn problems(
    c: &mut Checker,
    p_b: f64,
    converter: &ConverterSection,
    governor: &GovernorSection,
    waterway: &WaterwaySection,
    pt: &PumpTurbineSection,
    fcr: &FcrSection,
    ffr: &FfrSection,
    afrr: &AfrrSection,
    measurement: MeasurementSection,
    second: Option<&SecondUnitSection>,
) {
    c.positive("converter.tau_c_s", converter.tau_c_s);
    if let Some(r) = converter.power_range_mw {
        c.range("converter.power_range_mw", r);
    }
    c.positive("governor.kp", governor.kp);
    c.positive("governor.ti_s", governor.ti_s);
    c.positive("governor.servo_s", governor.servo_s);
    c.positive("governor.rate_pu_per_s", governor.rate_pu_per_s);
    if c.range("governor.opening_range_pu", governor.opening_range_pu) && governor.opening_range_pu[0] < 0.0 {
        c.push("governor.opening_range_pu", format!("an opening cannot be negative: {:?}", governor.opening_range_pu));
    }
    c.non_negative("governor.speed_filter_s", governor.speed_filter_s);

    waterway_problems(c, waterway);

    c.non_negative("pump_turbine.no_load_flow_pu", pt.no_load_flow_pu);
    if pt.no_load_flow_pu >= 1.0 {
        c.push("pump_turbine.no_load_flow_pu", format!("must be below 1 (rated flow), got {}", pt.no_load_flow_pu));
    }
    if !(pt.flow_speed_slope.is_finite() && pt.flow_speed_slope < 1.0) {
        c.push("pump_turbine.flow_speed_slope", format!("must be below 1, got {}", pt.flow_speed_slope));
    }
    c.non_negative("pump_turbine.efficiency_curvature", pt.efficiency_curvature);
    c.positive("pump_turbine.optimum_unit_speed", pt.optimum_unit_speed);
    c.positive("pump_turbine.pump_a0", pt.pump_a0);
    c.positive("pump_turbine.pump_a2", pt.pump_a2);
    c.positive("pump_turbine.pump_b0", pt.pump_b0);
    c.non_negative("pump_turbine.pump_b1", pt.pump_b1);
    c.positive("pump_turbine.pump_opening_pu", pt.pump_opening_pu);
    c.non_negative("pump_turbine.pump_opening_sensitivity", pt.pump_opening_sensitivity);

    if fcr.enabled {
        c.positive("fcr.droop", fcr.droop);
        c.positive("fcr.tau_s", fcr.tau_s);
        c.non_negative("fcr.deadband_hz", fcr.deadband_hz);
        if let Some(r) = fcr.capacity_mw {
            c.positive("fcr.capacity_mw", r);
        }
    }
    if ffr.enabled {
        if !(ffr.trigger_deviation_hz.is_finite() && ffr.trigger_deviation_hz < 0.0) {
            c.push(
                "ffr.trigger_deviation_hz",
                format!("FFR answers under-frequency: must be below 0, got {}", ffr.trigger_deviation_hz),
            );
        }
        c.positive("ffr.activation_s", ffr.activation_s);
        c.non_negative("ffr.support_s", ffr.support_s);
        c.non_negative("ffr.lockout_s", ffr.lockout_s);
        if let Some(p) = ffr.power_mw {
            c.positive("ffr.power_mw", p);
        }
        if let Some(r) = ffr.ramp_down_mw_per_s {
            c.positive("ffr.ramp_down_mw_per_s", r);
        }
    }
    if afrr.enabled {
        c.non_negative("afrr.start_s", afrr.start_s);
        c.finite("afrr.change_mw", afrr.change_mw);
        c.positive("afrr.full_activation_s", afrr.full_activation_s);
    }
    c.non_negative("measurement.tau_f_s", measurement.tau_f_s);

    if let Some(s) = second {
        c.finite("second_unit.initial_power_mw", s.initial_power_mw);
        match s.mode {
            Mode::Turbine if s.initial_power_mw <= 0.0 => c.push(
                "second_unit.initial_power_mw",
                format!("a unit in turbine mode delivers power: must be > 0, got {}", s.initial_power_mw),
            ),
            Mode::Pump if s.initial_power_mw >= 0.0 => c.push(
                "second_unit.initial_power_mw",
                format!("a unit in pump mode absorbs power: must be < 0, got {}", s.initial_power_mw),
            ),
            _ => {}
        }
        if s.initial_power_mw.abs() > 1.1 * p_b {
            c.push(
                "second_unit.initial_power_mw",
                format!("{} MW is beyond the unit's rating of {p_b} MW", s.initial_power_mw),
            );
        }
    }
}

fn waterway_problems(c: &mut Checker, waterway: &WaterwaySection) {
    c.positive("waterway.head_base_m", waterway.head_base_m);
    c.positive("waterway.flow_base_m3_s", waterway.flow_base_m3_s);
    c.positive("waterway.gross_head_m", waterway.gross_head_m);
    let k = waterway.conduits();
    for (name, k) in [
        ("headrace", k.headrace),
        ("penstock", k.penstock),
        ("branch", k.branch),
        ("downstream", k.downstream),
        ("tailrace", k.tailrace),
    ] {
        c.positive(&format!("waterway.{name}.water_time_s"), k.water_time_s);
        c.non_negative(&format!("waterway.{name}.loss_pu"), k.loss_pu);
        if k.segments > 0 {
            c.positive(&format!("waterway.{name}.length_m"), k.length_m);
            c.positive(&format!("waterway.{name}.wave_speed_m_s"), k.wave_speed_m_s);
        }
        if k.segments > MAX_SEGMENTS {
            c.push(format!("waterway.{name}.segments"), format!("at most {MAX_SEGMENTS}, got {}", k.segments));
        }
    }
    if k.branch.segments > 0 {
        c.push(
            "waterway.branch.segments",
            "the unit branch holds the machine and is modelled as a rigid column; make the penstock or the \
             downstream conduit elastic instead",
        );
    }
    let (c_u, c_l) = waterway.tank_capacities_s();
    c.positive("waterway.upper_tank.capacity_s", c_u);
    c.positive("waterway.lower_tank.capacity_s", c_l);
}
