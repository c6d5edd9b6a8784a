//! `inertia-score`: simulate a generating unit's inertial response to standard grid events and
//! score it. The binary (`main.rs`) only parses arguments, calls [`app::execute`] and maps the
//! result to an exit code; everything else is library code that never prints.
//!
//! Map: `config` (input files) → `model` (physics) → `solver` (RK4) → `runner` (suite → cases →
//! traces → scorecards, using the `inertia-metrics` crate) → `results` → `report` (files and
//! text); `import` (measured traces), `check` (the files of a baseline comparison), `sweep`
//! (parameter grids) and `app` (the commands). Which module may use which is the dependency rule
//! of ARCHITECTURE.md, enforced by `tests/it/architecture.rs`.

pub mod app;
pub mod check;
pub mod cli;
pub mod config;
pub mod error;
pub mod import;
pub mod model;
pub mod report;
pub mod results;
pub mod runner;
pub mod schema;
pub mod solver;
pub mod sweep;
pub mod validate;

pub use error::{Error, Result};
