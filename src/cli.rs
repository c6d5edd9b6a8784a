//! Command-line definitions (clap derive). Parsing only; the commands live in `app`.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(name = "inertia-score", version, about = "Scores how well a generating unit delivers inertia to the grid")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The paper's analytic predictions: eq. (5) linearised and eq. (7) in both directions.
    Predict {
        /// Mechanical time constant τ_m = J·ω²/P, s.
        #[arg(long = "tau-m", value_name = "S")]
        tau_m: f64,
        /// Rated power the prediction is expressed on (Σ|P_n| for several units), MW.
        #[arg(long = "rated-mw", value_name = "MW")]
        rated_mw: f64,
        /// Rate of change of frequency, Hz/s (magnitude; both directions are reported).
        #[arg(long, value_name = "HZ_PER_S", allow_hyphen_values = true)]
        rocof: f64,
        /// Duration of the frequency change, s.
        #[arg(long, value_name = "S", default_value_t = 1.0)]
        window: f64,
        /// Initial electrical angular speed ω₁, rad/s (default 2π·nominal).
        #[arg(long, value_name = "RAD_S")]
        omega1: Option<f64>,
        /// Nominal grid frequency, Hz.
        #[arg(long = "nominal-hz", value_name = "HZ", default_value_t = 50.0)]
        nominal_hz: f64,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Simulate one unit on one profile and write the trace (CSV).
    Simulate {
        #[arg(long, value_name = "UNIT.toml")]
        unit: PathBuf,
        #[arg(long, value_name = "PROFILE.toml")]
        profile: PathBuf,
        /// Trace file to write (default: standard output).
        #[arg(long, value_name = "trace.csv")]
        out: Option<PathBuf>,
        /// Integration step, s.
        #[arg(long, value_name = "S", default_value_t = 1e-3)]
        step: f64,
    },
    /// Simulate and score every case of a suite; write the report folder (scores.json, traces,
    /// plots, HTML scorecards).
    Run {
        #[arg(value_name = "SUITE.toml")]
        suite: PathBuf,
        /// Report folder (default: reports/<suite id>/).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Report files to write: json, csv (trace.csv per case), png (plots), html (index.html
        /// per suite and per case); repeat or separate with commas [default: all]. scores.json is
        /// always written, since it marks a complete report folder.
        #[arg(long, value_enum, value_name = "FORMAT", value_delimiter = ',')]
        format: Vec<ReportFormat>,
    },
}

/// A kind of report file (`run --format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReportFormat {
    /// scores.json (always written).
    Json,
    /// trace.csv per case.
    Csv,
    /// PNG plots: response.png per case, linearity.png and tau-eff.png per suite.
    Png,
    /// Self-contained HTML scorecards: index.html per suite and per case.
    Html,
}

impl ReportFormat {
    /// The selection as report flags; none selected means all.
    pub fn selection(formats: &[Self]) -> crate::report::Formats {
        if formats.is_empty() {
            return crate::report::Formats::ALL;
        }
        crate::report::Formats {
            csv: formats.contains(&Self::Csv),
            png: formats.contains(&Self::Png),
            html: formats.contains(&Self::Html),
        }
    }
}
