//! Verdict families: the pass rules a suite (`[verdicts] family = …`) or `score --verdicts`
//! chooses. `paper` is the Frades 2 paper's criterion (mean ΔP against τ·RoCoF, response time,
//! speed margin: `verdict.rs`) and stays the default; the others are grid codes' rules, each in
//! its own module: `rte` (the RTE grid-forming RoCoF envelope, the curves themselves in
//! `envelope`), `ffr` (fast frequency response: activation, support, deactivation, second dip)
//! and `withstand` (the unit stays in operation, and by how much). Each family turns a scored
//! case, its trace and what the unit declares into verdicts; none does I/O.

pub mod envelope;
pub mod ffr;
pub mod rte;
pub mod withstand;

use crate::scorecard::CaseScore;
use crate::trace::Trace;
use crate::verdict::Verdict;
use crate::window::UnitDeclaration;
use serde::{Deserialize, Serialize};

/// A verdict family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// The Frades 2 paper: mean ΔP against τ·RoCoF, response time, speed and energy margins.
    #[default]
    Paper,
    /// RTE's grid-forming RoCoF envelope (DTR fiche I18, IGFM4) as DyCoV computes it.
    RteGfmEnvelope,
    /// Fast frequency response: activation time, support duration, deactivation, second dip.
    Ffr,
    /// RoCoF withstand: the unit stays in operation through the profile.
    Withstand,
}

impl Family {
    pub const ALL: [Family; 4] = [Family::Paper, Family::RteGfmEnvelope, Family::Ffr, Family::Withstand];

    /// The name a suite and `--verdicts` use.
    pub fn name(self) -> &'static str {
        match self {
            Family::Paper => "paper",
            Family::RteGfmEnvelope => "rte-gfm-envelope",
            Family::Ffr => "ffr",
            Family::Withstand => "withstand",
        }
    }

    pub fn from_name(name: &str) -> Option<Family> {
        Family::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Where the rule comes from.
    pub fn source(self) -> &'static str {
        match self {
            Family::Paper => {
                "Frades 2 paper (Nicolet et al., XFLEX HYDRO) §4: ΔP against τ·RoCoF (eq. 5/7); metrics.md"
            }
            Family::RteGfmEnvelope => {
                "RTE DTR fiche I18 test IGFM4 as DyCoV computes it (github dynawo/dyn-grid-compliance-verification: \
                 gfm/calculators/rocof.py, gfm_calculator.py, templates/PCS/gfm/PCS_RTE-IGFM4); grid-codes.md §2"
            }
            Family::Ffr => {
                "Nordic FFR technical requirements (Fingrid, Svenska kraftnät; grid-codes.md §8.1): activation time, \
                 support 5 s at ≤ 20 %/s deactivation, else 30 s; second-dip limit as the suite declares it"
            }
            Family::Withstand => {
                "ENTSO-E IGD RoCoF withstand capability (RfG Art. 13(1)(b); grid-codes.md §3.4): stay connected \
                 through the profile"
            }
        }
    }

    /// What passes, in one sentence.
    pub fn passes(self) -> &'static str {
        match self {
            Family::Paper => {
                "mean ΔP within [0.8, 1.2] of τ·RoCoF, response within 0.5 s, no speed or store limit reached"
            }
            Family::RteGfmEnvelope => {
                "ΔP inside the envelope of the declared H, D, X_eff (H, D swept ×/÷ 1.2 / 0.8, margins 30 % / 50 %, \
                 tunnel) within 0.005 pu, and every 0.1–10 Hz mode damped at ζ ≥ 0.4"
            }
            Family::Ffr => {
                "full FFR power within the activation time after the trigger, held for the support time (the short \
                 one only at a slow enough withdrawal), and no second dip below the declared limit"
            }
            Family::Withstand => {
                "no excursion beyond the transient speed band, no store empty or full, no limiter holding the \
                 power; the smallest margin is reported"
            }
        }
    }
}

/// A suite's `[verdicts]` table: the family and the settings of each.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct VerdictsSection {
    pub family: Family,
    /// `rte-gfm-envelope`: DyCoV's parameters.
    pub envelope: envelope::EnvelopeSettings,
    /// `rte-gfm-envelope`: what stands in for a unit that is not grid forming.
    pub equivalent: rte::EquivalentSettings,
    /// `ffr`: the tolerances of the FFR assessment.
    pub ffr: ffr::FfrSettings,
}

impl VerdictsSection {
    /// Problems with the settings, as (key, reason) with the key below `[verdicts]`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> =
            self.envelope.problems().into_iter().map(|(k, r)| (format!("envelope.{k}"), r)).collect();
        out.extend(self.equivalent.problems().into_iter().map(|(k, r)| (format!("equivalent.{k}"), r)));
        out.extend(self.ffr.problems().into_iter().map(|(k, r)| (format!("ffr.{k}"), r)));
        out
    }
}

/// The result of a family on one case: its verdicts, what it says in words, and the curve it
/// judged against where it has one (for the case plot; not in scores.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FamilyOutcome {
    pub family: Family,
    /// How the family read the case (the parameters it used, what it could not judge).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// The envelope, absolute time (s) and MW, for the plot.
    #[serde(skip)]
    pub envelope: Option<EnvelopeCurve>,
}

/// An envelope in the trace's own time and MW.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnvelopeCurve {
    pub time_s: Vec<f64>,
    pub nominal_mw: Vec<f64>,
    pub lower_mw: Vec<f64>,
    pub upper_mw: Vec<f64>,
}

/// What the families need beyond the trace and the declaration, from the unit and profile files
/// (the runner fills it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CaseContext {
    /// `rte-gfm-envelope`: the unit's own grid-forming parameters, when it has them.
    pub grid_forming: Option<rte::GridFormingDeclaration>,
    /// SCR of the test's grid, when it states one.
    pub scr: Option<f64>,
    /// The unit's power range, MW, where its file gives one.
    pub power_range_mw: Option<[f64; 2]>,
    /// `ffr`: the FFR power the unit declares, MW.
    pub ffr_capacity_mw: Option<f64>,
    /// `ffr`: the trigger the unit declares, Hz from nominal.
    pub ffr_trigger_deviation_hz: Option<f64>,
    /// The test's own requirement (a grid-code profile's `[requirement]`).
    pub requirement: Option<ffr::FfrRequirement>,
}

/// Replaces the paper's verdicts of `score` with `family`'s (the window metrics stay), and sets
/// `pass`. `paper` leaves the score as it is.
pub fn apply(
    family: Family,
    settings: &VerdictsSection,
    score: &mut CaseScore,
    trace: &Trace,
    unit: &UnitDeclaration,
    ctx: &CaseContext,
) {
    let (verdicts, notes, envelope): (Vec<Verdict>, Vec<String>, Option<EnvelopeCurve>) = match family {
        Family::Paper => return,
        Family::RteGfmEnvelope => rte::verdicts(&settings.envelope, &settings.equivalent, score, trace, unit, ctx),
        Family::Ffr => {
            let (v, n) = ffr::verdicts(&settings.ffr, score, trace, unit, ctx);
            (v, n, None)
        }
        Family::Withstand => {
            let (v, n) = withstand::verdicts(score, unit);
            (v, n, None)
        }
    };
    score.pass = verdicts.iter().all(|v| v.pass);
    score.verdicts = verdicts;
    score.family = Some(FamilyOutcome { family, notes, envelope });
}
