//! Verdict families: the pass rules a suite (or `score --verdicts`) chooses. `paper` is the
//! Frades 2 paper's criterion (mean ΔP against τ·RoCoF, response time, speed margin: `verdict.rs`,
//! the default); the others are grid codes' rules, each in its own module: `rte` (the RTE
//! grid-forming RoCoF envelope, with the envelope itself in `envelope`), `ffr` (fast frequency
//! response: activation, support, deactivation, second dip) and `withstand` (the unit stays in
//! operation). Each family turns a trace and what the unit declares into verdicts; none does I/O.

pub mod envelope;
