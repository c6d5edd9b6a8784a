//! The integration tests, one binary with a module per subject (faster to link on a small
//! machine than one crate per file).

mod architecture;
mod bad_input;
mod channels;
mod check;
mod cli;
mod common;
mod dfim;
mod embed;
mod exports;
mod fixed_speed;
mod grid_codes;
mod harness;
mod import;
mod invariants;
mod island;
mod offnominal;
mod phasors;
mod recorded;
mod reports;
mod repros;
mod schema;
mod scoring;
mod snapshots;
mod sweep;
mod synth;
mod technologies;
mod validate;
mod writes;
