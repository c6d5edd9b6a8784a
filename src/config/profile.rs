//! Profile files: a test event applied to a unit (an imposed frequency ramp on an infinite grid,
//! …), with its source. Scoring windows are derived from the profile unless the file names them.
//! Ranges of the numbers are in `bounds.rs`; what depends on the unit (a deviation against its
//! nominal frequency, the grid against its rating) is checked when the case is assembled.

use super::bounds as b;
use super::{check, read_toml, Checker};
use crate::error::{num, nums, Result};
use inertia_metrics::detect::DetectOptions;
use inertia_metrics::window::PRE_EVENT_S;
use inertia_metrics::{windows_from_deviation, Window, WindowKind};
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfileFile {
    pub id: String,
    pub title: String,
    /// Provenance: the paper figure, grid code or test procedure the profile comes from.
    pub source: String,
    /// Length of the run, s: it spans `[start_s(), start_s() + duration_s]`, where the start is
    /// the first point of an infinite grid's `deviation_hz` (0 for an island).
    pub duration_s: f64,
    /// When given, the profile applies only to units of this nominal frequency.
    pub nominal_frequency_hz: Option<f64>,
    #[schemars(with = "GridSchema")]
    pub grid: GridSection,
    /// Explicit scoring windows; derived from the grid event when absent.
    pub window: Option<Vec<WindowSpec>>,
    /// The clause of `source` the test comes from (required for a grid-code profile).
    pub clause: Option<String>,
    /// How sure the values are: `verified`, `secondary` or `unverified` (required for a grid-code
    /// profile; as grid-codes.md marks them ✔ / ◐ / ✱).
    pub confidence: Option<Confidence>,
    /// What the test requires of an FFR response (the `ffr` verdict family).
    pub requirement: Option<inertia_metrics::families::ffr::FfrRequirement>,
}

/// How sure a grid-code profile's values are (shared/reference/grid-codes.md's marks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Confidence {
    /// ✔: read in a named source.
    Verified,
    /// ◐: read in a secondary source, or inferred from a verified fact.
    Secondary,
    /// ✱: from memory or domain knowledge, not re-verified.
    Unverified,
}

impl Confidence {
    pub fn name(self) -> &'static str {
        match self {
            Confidence::Verified => "verified",
            Confidence::Secondary => "secondary",
            Confidence::Unverified => "unverified",
        }
    }
}

/// The folder whose profiles are grid-code tests: each must state `source`, `clause` and
/// `confidence`.
pub const GRID_CODES_DIR: &str = "grid-codes";

/// `[grid]`: the event. Deserialised through [`GridKeys`] (a plain struct, so that an error
/// names its key, `grid.deviation_hz[1]`, where serde's tagged enums only name `[grid]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "GridKeys")]
pub enum GridSection {
    /// An infinite bus whose frequency is imposed.
    Infinite(InfiniteGrid),
    /// An islanded grid: one equivalent synchronous generator with a droop governor, and a
    /// load step (model-spec §9).
    Island(IslandGrid),
}

/// The schema of `[grid]`: one of the two kinds, told apart by `kind`.
#[derive(JsonSchema)]
#[serde(tag = "kind", rename_all = "kebab-case")]
#[allow(dead_code)]
enum GridSchema {
    /// An infinite bus whose frequency is imposed.
    Infinite(InfiniteGrid),
    /// An islanded grid: one equivalent synchronous generator with a droop governor, and a
    /// load step (model-spec §9).
    Island(IslandGrid),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum GridKind {
    Infinite,
    Island,
}

/// Every key either kind of `[grid]` may hold.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GridKeys {
    kind: GridKind,
    #[serde(default, deserialize_with = "opt_pairs")]
    deviation_hz: Option<Vec<[f64; 2]>>,
    recording: Option<String>,
    columns: Option<String>,
    units: Option<String>,
    windows_from: Option<WindowsFrom>,
    scr: Option<f64>,
    x_over_r: Option<f64>,
    rated_power_mw: Option<f64>,
    tau_m_s: Option<f64>,
    droop: Option<f64>,
    load_step_pu: Option<f64>,
    load_step_at_s: Option<f64>,
    initial_loading_pu: Option<f64>,
    load_damping: Option<f64>,
    #[serde(default, deserialize_with = "super::opt_pair")]
    valve_limits_pu: Option<[f64; 2]>,
    reactance_pu: Option<f64>,
    level: Option<IslandLevel>,
    governor: Option<Tgov1Section>,
}

fn opt_pairs<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Option<Vec<[f64; 2]>>, D::Error> {
    super::pairs(d).map(Some)
}

impl TryFrom<GridKeys> for GridSection {
    type Error = String;

    fn try_from(k: GridKeys) -> std::result::Result<Self, String> {
        let island_keys = [
            ("rated_power_mw", k.rated_power_mw.is_some()),
            ("tau_m_s", k.tau_m_s.is_some()),
            ("droop", k.droop.is_some()),
            ("load_step_pu", k.load_step_pu.is_some()),
            ("load_step_at_s", k.load_step_at_s.is_some()),
            ("initial_loading_pu", k.initial_loading_pu.is_some()),
            ("load_damping", k.load_damping.is_some()),
            ("valve_limits_pu", k.valve_limits_pu.is_some()),
            ("reactance_pu", k.reactance_pu.is_some()),
            ("level", k.level.is_some()),
            ("governor", k.governor.is_some()),
        ];
        // A key of the other kind, named with the kind it belongs to.
        let stray = |other: &str, keys: &[(&str, bool)]| {
            let s: Vec<String> = keys.iter().filter(|k| k.1).map(|k| format!("`{}`", k.0)).collect();
            (!s.is_empty()).then(|| {
                let verb = if s.len() == 1 { "belongs" } else { "belong" };
                format!("{} {verb} to kind = \"{other}\"", s.join(", "))
            })
        };
        match k.kind {
            GridKind::Infinite => {
                if let Some(e) = stray("island", &island_keys) {
                    return Err(e);
                }
                let recording = match (k.recording, k.deviation_hz.is_some()) {
                    (Some(_), true) => {
                        return Err("give either `deviation_hz` or `recording`, not both (kind = \"infinite\")".into())
                    }
                    (Some(path), false) => Some(Recording { path, columns: k.columns, units: k.units }),
                    (None, _) => {
                        if let Some(key) = [("columns", k.columns.is_some()), ("units", k.units.is_some())]
                            .iter()
                            .find_map(|(key, set)| set.then_some(key))
                        {
                            return Err(format!("`{key}` maps the columns of a `recording`: give `recording` too"));
                        }
                        None
                    }
                };
                if recording.is_none() && k.deviation_hz.is_none() {
                    return Err("missing field `deviation_hz` or `recording` (kind = \"infinite\")".into());
                }
                Ok(Self::Infinite(InfiniteGrid {
                    deviation_hz: k.deviation_hz.unwrap_or_default(),
                    recording,
                    windows_from: k.windows_from,
                    scr: k.scr,
                    x_over_r: k.x_over_r,
                }))
            }
            GridKind::Island => {
                let infinite_keys = [
                    ("deviation_hz", k.deviation_hz.is_some()),
                    ("recording", k.recording.is_some()),
                    ("columns", k.columns.is_some()),
                    ("units", k.units.is_some()),
                    ("windows_from", k.windows_from.is_some()),
                    ("scr", k.scr.is_some()),
                    ("x_over_r", k.x_over_r.is_some()),
                ];
                if let Some(e) = stray("infinite", &infinite_keys) {
                    return Err(e);
                }
                let need = |v: Option<f64>, key: &str| v.ok_or(format!("missing field `{key}` (kind = \"island\")"));
                Ok(Self::Island(IslandGrid {
                    rated_power_mw: need(k.rated_power_mw, "rated_power_mw")?,
                    tau_m_s: need(k.tau_m_s, "tau_m_s")?,
                    droop: need(k.droop, "droop")?,
                    load_step_pu: need(k.load_step_pu, "load_step_pu")?,
                    load_step_at_s: need(k.load_step_at_s, "load_step_at_s")?,
                    initial_loading_pu: k.initial_loading_pu.unwrap_or_else(IslandGrid::default_loading),
                    load_damping: k.load_damping.unwrap_or(0.0),
                    valve_limits_pu: k.valve_limits_pu,
                    reactance_pu: k.reactance_pu.unwrap_or_else(IslandGrid::default_reactance),
                    level: k.level.unwrap_or_default(),
                    governor: k.governor.unwrap_or_default(),
                }))
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InfiniteGrid {
    /// Frequency deviation from nominal, piecewise linear: `[[t_s, Δf_Hz], …]`; held after the
    /// last point. The first point may be at any time (negative included) and any Δf: the run
    /// starts there, with the unit in steady state at that frequency. With `recording`, these
    /// are the recording's samples (filled in when the recording is read).
    #[serde(default)]
    pub deviation_hz: Vec<[f64; 2]>,
    /// A recorded frequency imposed instead of `deviation_hz`: a CSV file or a COMTRADE `.cfg`,
    /// relative to the profile file, read with the same mapping as `score` (`columns`, `units`).
    /// Needs `nominal_frequency_hz`. Interpolated linearly between samples.
    #[serde(flatten)]
    pub recording: Option<Recording>,
    /// Where the scoring windows come from: the segments of `deviation_hz`, or the event
    /// detection used on measured traces. Default: `detection` for a recording or a list of more
    /// than 32 points (a transcribed record), `segments` otherwise.
    pub windows_from: Option<WindowsFrom>,
    /// Short-circuit ratio of the grid on the unit's rating: an infinite bus behind
    /// |Z_g| = 1/SCR, so a voltage-source unit's angle against the grid is a real dynamic
    /// (synchronising power). Absent: the unit sits on a stiff bus (as before).
    pub scr: Option<f64>,
    /// X/R of the grid impedance; purely reactive when absent.
    pub x_over_r: Option<f64>,
}

/// A recorded frequency a profile imposes (`[grid] recording = …`).
#[derive(Debug, Clone, PartialEq, Eq, JsonSchema)]
pub struct Recording {
    /// The file, relative to the profile file: CSV, or a COMTRADE `.cfg` with its `.dat` beside it.
    #[serde(rename = "recording")]
    pub path: String,
    /// Which columns hold time and frequency, as `score --columns`: `time=t,frequency=f_hz`.
    pub columns: Option<String>,
    /// Units of the frequency column, as `score --units`: `frequency=mHz`.
    pub units: Option<String>,
}

/// Where a profile's scoring windows come from (`[grid] windows_from`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum WindowsFrom {
    /// Every segment of `deviation_hz` with a slope, collinear neighbours merged.
    Segments,
    /// The RoCoF events found by the same detection as a measured trace's.
    Detection,
}

/// A `deviation_hz` list longer than this is taken for a transcribed record: its windows are
/// detected unless `windows_from = "segments"`.
pub const SEGMENT_WINDOWS_MAX_POINTS: usize = 32;

/// How the island is modelled (model-spec §9.2, §9.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "kebab-case")]
pub enum IslandLevel {
    /// Aggregated for converter-interfaced units, network for fixed-speed machines.
    #[default]
    Auto,
    /// Level A: one bus, one frequency (converter-interfaced units).
    Aggregated,
    /// Level B: a load bus solved by Newton at every evaluation (fixed-speed machines).
    Network,
}

#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IslandGrid {
    /// Rating S_g of the equivalent generator, MW (its power base).
    pub rated_power_mw: f64,
    /// Mechanical time constant of the equivalent generator on S_g, s.
    pub tau_m_s: f64,
    /// Permanent droop R of the equivalent governor, pu/pu.
    pub droop: f64,
    /// Load step, pu of `rated_power_mw`; negative is a load loss.
    pub load_step_pu: f64,
    pub load_step_at_s: f64,
    /// Pre-event output of the equivalent generator, pu of S_g (model-spec §9.1: 0.7).
    #[serde(default = "IslandGrid::default_loading")]
    pub initial_loading_pu: f64,
    /// Frequency dependence of the load D_L, pu power per pu frequency (0 for verification).
    #[serde(default)]
    pub load_damping: f64,
    /// Valve position limits of the equivalent governor, pu of S_g; none when absent.
    #[serde(default)]
    pub valve_limits_pu: Option<[f64; 2]>,
    /// Transient reactance of the equivalent generator (x'_d + step-up) on S_g, for the network level.
    #[serde(default = "IslandGrid::default_reactance")]
    pub reactance_pu: f64,
    #[serde(default)]
    pub level: IslandLevel,
    #[serde(default)]
    pub governor: Tgov1Section,
}

impl IslandGrid {
    fn default_loading() -> f64 {
        0.7
    }

    fn default_reactance() -> f64 {
        0.35
    }
}

/// TGOV1-structure governor–turbine of the equivalent generator (model-spec §9.1).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Tgov1Section {
    pub t1_s: f64,
    pub t2_s: f64,
    pub t3_s: f64,
    /// Turbine damping D_t, pu power per pu speed.
    pub turbine_damping_pu: f64,
}

impl Default for Tgov1Section {
    fn default() -> Self {
        Self { t1_s: 0.5, t2_s: 2.1, t3_s: 7.0, turbine_damping_pu: 0.0 }
    }
}

/// Length of the scoring window after a load step (metrics.md: the first second).
pub const LOAD_STEP_WINDOW_S: f64 = 1.0;

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WindowSpec {
    pub start_s: f64,
    pub end_s: f64,
}

impl InfiniteGrid {
    /// Where the windows come from: the file's `windows_from`, else detection for a recording
    /// or a long list, segments otherwise.
    pub fn windows_source(&self) -> WindowsFrom {
        self.windows_from.unwrap_or(
            if self.recording.is_some() || self.deviation_hz.len() > SEGMENT_WINDOWS_MAX_POINTS {
                WindowsFrom::Detection
            } else {
                WindowsFrom::Segments
            },
        )
    }
}

impl ProfileFile {
    pub fn load(path: &Path) -> Result<Self> {
        let profile: Self = read_toml(path, "profile")?;
        let mut problems = profile.problems();
        problems.extend(profile.provenance_problems(path));
        check(path, "profile", problems)?;
        Ok(profile)
    }

    /// Time at which the profile (and the simulation) starts, s: the first point of an infinite
    /// grid's `deviation_hz`, 0 for an island.
    pub fn start_s(&self) -> f64 {
        match &self.grid {
            GridSection::Infinite(g) => g.deviation_hz.first().map_or(0.0, |p| p[0]),
            GridSection::Island(_) => 0.0,
        }
    }

    /// Time at which the profile ends, s: `start_s() + duration_s`.
    pub fn end_s(&self) -> f64 {
        self.start_s() + self.duration_s
    }

    /// Times at which the imposed signal has a kink or a jump: the integrator steps onto each.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut out: Vec<f64> = match &self.grid {
            GridSection::Infinite(g) => g.deviation_hz.iter().map(|p| p[0]).collect(),
            GridSection::Island(g) => vec![g.load_step_at_s],
        };
        out.extend(self.windows().iter().flat_map(|w| [w.start_s, w.end_s]));
        let (start, end) = (self.start_s(), self.end_s());
        out.retain(|&t| t > start && t < end);
        out
    }

    /// The scoring windows: the file's own, or those derived from the event.
    pub fn windows(&self) -> Vec<Window> {
        if let Some(ws) = &self.window {
            let kind = match self.grid {
                GridSection::Infinite(_) => WindowKind::Ramp,
                GridSection::Island(_) => WindowKind::LoadStep,
            };
            return ws.iter().map(|w| Window { kind, start_s: w.start_s, end_s: w.end_s }).collect();
        }
        match &self.grid {
            GridSection::Infinite(g) => match g.windows_source() {
                WindowsFrom::Segments => windows_from_deviation(&g.deviation_hz),
                WindowsFrom::Detection => self.detected_windows(g),
            },
            GridSection::Island(g) => vec![Window {
                kind: WindowKind::LoadStep,
                start_s: g.load_step_at_s,
                end_s: g.load_step_at_s + LOAD_STEP_WINDOW_S,
            }],
        }
    }

    /// The RoCoF events of the imposed frequency, found as in a measured trace (on the
    /// profile's nominal frequency; none without one, which `problems` refuses).
    fn detected_windows(&self, g: &InfiniteGrid) -> Vec<Window> {
        let Some(f0) = self.nominal_frequency_hz else { return Vec::new() };
        let t: Vec<f64> = g.deviation_hz.iter().map(|p| p[0]).collect();
        let f: Vec<f64> = g.deviation_hz.iter().map(|p| f0 + p[1]).collect();
        let zeros = vec![0.0; t.len()];
        match inertia_metrics::Trace::new(t, f, zeros) {
            Ok(trace) => inertia_metrics::detect::detect_events(&trace, &DetectOptions::new(f0)).0,
            Err(_) => Vec::new(),
        }
    }

    /// Whether the imposed frequency is a recording not read yet (`import::load_profile`
    /// reads it): such a profile cannot be simulated.
    pub fn recording_pending(&self) -> bool {
        matches!(&self.grid, GridSection::Infinite(g) if g.recording.is_some() && g.deviation_hz.is_empty())
    }

    /// Whether `path` lies in a `grid-codes/` folder (the grid-code library).
    pub fn is_grid_code_path(path: &Path) -> bool {
        path.parent().is_some_and(|d| d.components().any(|c| c.as_os_str() == GRID_CODES_DIR))
    }

    /// The problems only a grid-code profile has: its provenance keys missing.
    pub fn provenance_problems(&self, path: &Path) -> Vec<crate::error::Problem> {
        let mut c = Checker::default();
        if !Self::is_grid_code_path(path) {
            return c.problems;
        }
        let why = "a profile under grid-codes/ states its source, clause and confidence";
        if self.clause.as_deref().is_none_or(|s| s.trim().is_empty()) {
            c.push("clause", format!("missing: {why}"));
        }
        if self.confidence.is_none() {
            c.push("confidence", format!("missing (`verified`, `secondary` or `unverified`): {why}"));
        }
        c.problems
    }

    pub fn problems(&self) -> Vec<crate::error::Problem> {
        let mut c = Checker::default();
        c.id("id", &self.id);
        if let Some(r) = &self.requirement {
            for (key, reason) in r.problems() {
                c.push(format!("requirement.{key}"), reason);
            }
        }
        if self.source.trim().is_empty() {
            c.push("source", "every profile states where it comes from");
        }
        let d_ok = c.bounded(&b::DURATION, self.duration_s);
        let d = if d_ok { self.duration_s } else { b::DURATION.max };
        let mut f0 = None;
        if let Some(f) = self.nominal_frequency_hz {
            if c.bounded(&b::PROFILE_NOMINAL_FREQUENCY, f) {
                f0 = Some(f);
            }
        }
        match &self.grid {
            GridSection::Infinite(g) => {
                if g.windows_source() == WindowsFrom::Detection && self.nominal_frequency_hz.is_none() {
                    let why = if g.recording.is_some() {
                        "a recorded profile names the nominal frequency of the grid it was recorded on".to_owned()
                    } else {
                        format!(
                            "the windows of this profile are detected (windows_from = \"detection\", the default \
                             beyond {SEGMENT_WINDOWS_MAX_POINTS} points), on the nominal frequency: give it, or \
                             windows_from = \"segments\""
                        )
                    };
                    c.push("nominal_frequency_hz", why);
                }
                if !self.recording_pending() {
                    infinite_problems(g, d, f0, &mut c);
                }
            }
            GridSection::Island(g) => island_problems(g, d, &mut c),
        }
        let (start, end) = (self.start_s(), self.end_s());
        if let Some(ws) = &self.window {
            for (i, w) in ws.iter().enumerate() {
                if !(w.start_s.is_finite() && w.end_s.is_finite() && w.start_s < w.end_s) {
                    c.push(
                        format!("window[{i}]"),
                        format!("start_s {} must be before end_s {}", num(w.start_s), num(w.end_s)),
                    );
                } else if w.end_s > end {
                    c.push(
                        format!("window[{i}].end_s"),
                        format!(
                            "{} s is after the end of the run at {} s (start {} s + duration_s)",
                            num(w.end_s),
                            num(end),
                            num(start)
                        ),
                    );
                } else if w.start_s - start < PRE_EVENT_S {
                    c.push(
                        format!("window[{i}].start_s"),
                        format!(
                            "{} s leaves less than the {} s of undisturbed time after the start at {} s that ΔP is \
                             measured from",
                            num(w.start_s),
                            num(PRE_EVENT_S),
                            num(start)
                        ),
                    );
                }
            }
        }
        if c.problems.is_empty() && self.window.is_none() {
            // A profile without windows may be simulated (a flat start); scoring it is refused
            // where the windows are needed.
            let ws = self.windows();
            let first = ws.iter().map(|w| w.start_s).fold(f64::INFINITY, f64::min);
            if first.is_finite() && first - start < PRE_EVENT_S {
                c.push(
                    "grid.deviation_hz",
                    format!(
                        "the first window starts at {} s, {} s after the start of the run at {} s: at least {} s \
                         of undisturbed time are needed before it",
                        num(first),
                        num(first - start),
                        num(start),
                        num(PRE_EVENT_S)
                    ),
                );
            }
        }
        c.problems
    }
}

fn island_problems(g: &IslandGrid, duration_s: f64, c: &mut Checker) {
    c.bounded(&b::GRID_RATED_POWER, g.rated_power_mw);
    c.bounded(&b::GRID_TAU_M, g.tau_m_s);
    c.bounded(&b::GRID_DROOP, g.droop);
    let step = g.load_step_pu;
    let step_ok = step.is_finite() && step.abs() >= b::MIN_LOAD_STEP_PU && step.abs() <= 1.0;
    if !step_ok {
        c.push(
            "grid.load_step_pu",
            format!(
                "its magnitude must be in [{}, 1] pu of the grid's rating (a smaller step is lost in the noise; \
                 negative is a load loss), got {}",
                num(b::MIN_LOAD_STEP_PU),
                num(step)
            ),
        );
    }
    c.within(
        "grid.load_step_at_s",
        g.load_step_at_s,
        [PRE_EVENT_S, (duration_s - LOAD_STEP_WINDOW_S).max(PRE_EVENT_S)],
        "s",
        &format!(
            "ΔP is measured from the {} s before the step, and the {} s scoring window after it must end by \
             duration_s {}",
            num(PRE_EVENT_S),
            num(LOAD_STEP_WINDOW_S),
            num(duration_s)
        ),
    );
    c.bounded(&b::GRID_LOAD_DAMPING, g.load_damping);
    c.bounded(&b::GRID_REACTANCE, g.reactance_pu);
    let l = g.initial_loading_pu;
    let l_ok = c.bounded(&b::GRID_LOADING, l);
    let mut capacity = 1.0;
    if let Some(v) = g.valve_limits_pu {
        if c.range("grid.valve_limits_pu", v, &b::GRID_VALVE) {
            capacity = v[1];
            if l_ok && !(v[0]..=v[1]).contains(&l) {
                c.push("grid.valve_limits_pu", format!("{} must contain the initial loading {}", nums(&v), num(l)));
            }
        }
    }
    if step_ok && l_ok && c.problems.iter().all(|p| p.key != "grid.rated_power_mw") {
        let after = l + step;
        if after > capacity {
            c.push(
                "grid.load_step_pu",
                format!(
                    "after the step the load needs {} MW of generation, more than the grid's capacity of {} MW",
                    num((after * g.rated_power_mw).round()),
                    num((capacity * g.rated_power_mw).round())
                ),
            );
        } else if after < 0.0 {
            c.push(
                "grid.load_step_pu",
                format!("a load loss of {} pu is larger than the grid's load of {} pu", num(-step), num(l)),
            );
        }
    }
    let gov = g.governor;
    c.bounded(&b::GRID_T1, gov.t1_s);
    let t2_ok = c.bounded(&b::GRID_T2, gov.t2_s);
    let t3_ok = c.bounded(&b::GRID_T3, gov.t3_s);
    c.bounded(&b::GRID_TURBINE_DAMPING, gov.turbine_damping_pu);
    if t2_ok && t3_ok && gov.t2_s > gov.t3_s {
        c.push(
            "grid.governor.t2_s",
            format!("{} s must not exceed t3_s {} s (T2/T3 is the fast fraction)", num(gov.t2_s), num(gov.t3_s)),
        );
    }
}

fn infinite_problems(g: &InfiniteGrid, duration_s: f64, f0: Option<f64>, c: &mut Checker) {
    if let Some(scr) = g.scr {
        if !(scr.is_finite() && scr > 0.0 && scr <= 1000.0) {
            c.push(
                "grid.scr",
                format!("the short-circuit ratio must be greater than 0 and at most 1000, got {}", num(scr)),
            );
        }
    }
    match (g.x_over_r, g.scr) {
        (Some(_), None) => c.push("grid.x_over_r", "X/R describes the grid impedance: give scr too"),
        (Some(xr), Some(_)) if !(xr.is_finite() && xr > 0.0 && xr <= 1000.0) => {
            c.push("grid.x_over_r", format!("must be greater than 0 and at most 1000, got {}", num(xr)));
        }
        _ => {}
    }
    let pts = &g.deviation_hz;
    if pts.len() < 2 {
        c.push("grid.deviation_hz", format!("needs at least two [t_s, Δf_Hz] points, got {}", pts.len()));
    }
    // The run spans [first point, first point + duration_s]: a profile may start at any time,
    // negative included, and at any Δf (the unit starts in steady state there); one from
    // t = 0 s means what it always meant.
    let start = pts.first().map_or(0.0, |p| p[0]);
    let end = start + duration_s;
    // |Δf| below half the nominal frequency: the profile's own when it names one, else the
    // largest nominal frequency of a unit (the unit's is checked when the case is built).
    let df_max = 0.5 * f0.unwrap_or(b::NOMINAL_FREQUENCY.max);
    let mut finite = true;
    // Points after the end are one problem, however many (a recording longer than the run).
    let mut after_end = false;
    for (i, p) in pts.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            c.push(format!("grid.deviation_hz[{i}]"), format!("must be finite, got {}", nums(p)));
            finite = false;
        } else if p[0] > end || p[0].abs() > b::DURATION.max {
            if !after_end {
                let rest = pts[i..].iter().filter(|q| q[0] > end || q[0].abs() > b::DURATION.max).count();
                let last = pts.iter().map(|q| q[0]).filter(|t| t.is_finite()).fold(p[0], f64::max);
                c.push(
                    format!("grid.deviation_hz[{i}]"),
                    format!(
                        "time {} s is after the end of the run at {} s (first point {} s + duration_s {}){}",
                        num(p[0]),
                        num(end),
                        num(start),
                        num(duration_s),
                        if rest > 1 {
                            format!(
                                ", and {} more points are, to {} s: a duration_s of {} s covers them all",
                                rest - 1,
                                num(last),
                                num(last - start)
                            )
                        } else {
                            String::new()
                        }
                    ),
                );
            }
            after_end = true;
            finite = false;
        } else if p[1].abs() >= df_max {
            c.push(
                format!("grid.deviation_hz[{i}]"),
                format!(
                    "Δf = {} Hz is half the nominal frequency or more ({} Hz{})",
                    num(p[1]),
                    num(2.0 * df_max),
                    if f0.is_some() { "" } else { ", the largest a unit may have" }
                ),
            );
            finite = false;
        }
    }
    if !finite {
        return;
    }
    for (i, w) in pts.windows(2).enumerate() {
        let key = format!("grid.deviation_hz[{}]", i + 1);
        if w[1][0] <= w[0][0] {
            c.push(key, format!("times must increase: {} s follows {} s", num(w[1][0]), num(w[0][0])));
            continue;
        }
        // Any slow drift is allowed (a transcribed recording); faster than this is a phase jump.
        let slope = (w[1][1] - w[0][1]) / (w[1][0] - w[0][0]);
        if slope.abs() > b::MAX_ROCOF_HZ_PER_S {
            c.push(
                key,
                format!(
                    "the segment from {} s to {} s changes at {} Hz/s: faster than {} Hz/s is a phase jump, not a \
                     frequency ramp",
                    num(w[0][0]),
                    num(w[1][0]),
                    num(slope),
                    num(b::MAX_ROCOF_HZ_PER_S)
                ),
            );
        }
    }
}
