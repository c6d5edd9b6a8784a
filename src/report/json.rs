//! scores.json: the scorecard, pretty-printed with a trailing newline. Byte-identical for the
//! same scores (serde's field order, shortest round-trip float formatting).

use inertia_metrics::Scorecard;

pub fn to_string(card: &Scorecard) -> String {
    let mut s = serde_json::to_string_pretty(card).expect("a scorecard holds only finite numbers and strings");
    s.push('\n');
    s
}
