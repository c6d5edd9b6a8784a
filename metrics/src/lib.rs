//! `inertia-metrics`: everything that turns a time trace into inertia scores.
//!
//! The crate holds the [`Trace`] type shared by simulated and measured data, the scoring
//! [`Window`]s, the analytic predictions of the Frades 2 paper ([`predict`]), the per-window
//! metrics ([`score_window`]), verdicts against thresholds ([`verdict`]) and the scorecard
//! types serialised as `scores.json` ([`scorecard`]), the comparison of a scorecard with a
//! baseline ([`regression`]) and the formatting of numbers for people ([`format`]).
//!
//! Invariant: this crate depends on no simulator code. It only reads traces and declarations,
//! so a field recording and a model run are scored by identical code. Metrics that do not
//! apply, or that the data cannot support, are `None` (serialised as `null`), never `0` or NaN.

pub mod channels;
pub mod compare;
pub mod detect;
pub mod energy;
pub mod families;
pub mod flags;
pub mod format;
pub mod numeric;
pub mod numfmt;
pub mod oscillation;
pub mod predict;
pub mod regression;
pub mod scorecard;
pub mod trace;
pub mod verdict;
pub mod window;

pub use families::{Family, VerdictsSection};
pub use flags::{case_flags, CaseFlags};
pub use scorecard::{
    CaseScore, DataQuality, DetectedEvent, PreEvent, QualityCheck, QualityStatus, Scorecard, ToolInfo, UnscoredWindow,
    WindowScore,
};
pub use trace::{Trace, TraceError};
pub use verdict::{Comparison, Thresholds, Verdict};
pub use window::{
    score_window, screen, windows_from_deviation, Baseline, EnergyStore, ScoreOptions, UnitDeclaration, Window,
    WindowKind,
};

/// Seeded random sources of the tests' random inputs: the same sequence on every run.
#[cfg(test)]
pub(crate) mod test_random {
    /// Marsaglia's xorshift64 (13, 7, 17) from `state` (not 0).
    pub fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    /// Uniform in [0, 1): the top 53 bits of a 64-bit linear congruential generator (Knuth's
    /// MMIX constants) from `state`.
    pub fn uniform(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }
}
