//! The `withstand` family: RoCoF withstand (ENTSO-E IGD, RfG Art. 13(1)(b); grid-codes.md §3.4)
//! judged on what a model or a recording shows — the unit stays in operation through the profile:
//! no excursion beyond its transient speed band, no store run empty or full, and the report gives
//! its smallest margin (the largest use of the speed or energy margin over the windows; 1 is the
//! limit). A unit with neither a speed band nor a store has no margin to run out of: it is held
//! to having run through the profile, which a simulation that ends has.

use crate::scorecard::CaseScore;
use crate::verdict::{Comparison, Verdict};
use crate::window::UnitDeclaration;

/// The family's verdicts and notes for one case.
pub fn verdicts(score: &CaseScore, unit: &UnitDeclaration) -> (Vec<Verdict>, Vec<String>) {
    let mut out = Vec::new();
    let mut notes = Vec::new();
    if unit.speed_bands.is_some() {
        out.push(Verdict::new(
            "speed_limit_violations",
            None,
            Some(score.flags.speed_limit_violations.len() as f64),
            Comparison::AtMost,
            0.0,
        ));
    }
    if let Some(s) = score.flags.store_limited_s {
        out.push(Verdict::new("store_limited_s", None, Some(s), Comparison::AtMost, 0.0));
    }
    let uses: Vec<f64> =
        score.windows.iter().flat_map(|w| [w.speed_margin_use_transient, w.energy_margin_use]).flatten().collect();
    let has_margin = unit.speed_bands.is_some() || unit.energy_store.is_some();
    if has_margin {
        let worst = uses.iter().copied().reduce(f64::max);
        out.push(Verdict::new("withstand_margin_use", None, worst, Comparison::Below, 1.0));
        if let Some(u) = worst {
            notes.push(format!(
                "smallest margin: {} % of the speed or energy margin left",
                crate::numfmt::num(((1.0 - u) * 1e3).round() / 10.0)
            ));
        }
    } else {
        notes.push("no speed band or store: the unit ran through the profile, which is all it can be held to".into());
    }
    (out, notes)
}
