//! Recorded profiles: a profile whose `[grid] recording = "file"` names a measured frequency
//! (CSV or COMTRADE, mapped as `score` maps a trace) is read here into the profile's
//! `deviation_hz`, so that every later step (simulation, windows, reports) sees an ordinary
//! piecewise-linear profile. What the file holds besides time and frequency is not read.
//!
//! Interpolation between samples is linear (first-order hold): a recorder samples a continuous
//! frequency, and the straight line between two samples is the reconstruction that keeps the
//! imposed RoCoF finite and equal to the recorded slope; a zero-order hold would put a phase
//! step on the unit at every sample. The windows of a recorded profile are detected in the
//! recorded frequency, as in a measured trace (`windows_from`, default `detection`).
//!
//! A recording whose rows are not uniform (another tool's change-only or variable-step export)
//! is first put on a uniform grid by the same rule as `score` ([`super::resample`], applied by
//! [`super::import`]): linear between close rows, held across a long gap, so a value written
//! once at the start is a steady start and not a slow drift to the next row.

use super::{Bases, ColumnMap, ImportOptions, Unit, Units};
use crate::config::{load_hashed, GridSection, ProfileFile};
use crate::error::{num, Error, Problem, Result};
use std::path::{Path, PathBuf};

/// A profile file, with its recording (if it names one) read into `deviation_hz`, and every
/// file read with its SHA-256: the profile first, then the recording's files.
pub fn load_profile(path: &Path) -> Result<(ProfileFile, Vec<(PathBuf, String)>)> {
    let (mut profile, sha) = load_hashed::<ProfileFile>(path)?;
    let mut sources = vec![(path.to_owned(), sha)];
    let GridSection::Infinite(grid) = &profile.grid else { return Ok((profile, sources)) };
    let Some(rec) = grid.recording.clone() else { return Ok((profile, sources)) };
    // `problems` refuses a recorded profile without a nominal frequency.
    let f0 = profile.nominal_frequency_hz.unwrap_or_default();
    let invalid = |key: &str, reason: String| Error::Invalid {
        path: path.to_owned(),
        kind: "profile",
        problems: vec![Problem::new(format!("grid.{key}"), reason)],
    };
    let usage = |key: &str, e: Error| match e {
        Error::Usage(m) => invalid(key, m.replace("--columns: ", "").replace("--units: ", "")),
        other => other,
    };
    let file = path.parent().unwrap_or(Path::new(".")).join(&rec.path);
    let mut columns = match &rec.columns {
        Some(spec) => ColumnMap::parse(spec).map_err(|e| usage("columns", e))?,
        None => ColumnMap::default(),
    };
    // Only time and frequency are read: the power column is pointed at the frequency (never
    // used), and no speed is taken.
    columns.power.clone_from(&columns.frequency);
    columns.speed = None;
    columns.speed_explicit = false;
    columns.mech_power = None;
    let units = match &rec.units {
        Some(spec) => Units::parse(spec).map_err(|e| usage("units", e))?,
        None => Units::default(),
    };
    // The power "column" is the frequency channel again: read in MW (factor 1, never used), so a
    // COMTRADE channel in Hz is not refused as a power unit.
    let opts = ImportOptions {
        columns,
        units: Units { power: Some(Unit::MW), speed: None, ..units },
        ..ImportOptions::default()
    };
    let bases = Bases { nominal_frequency_hz: f0, rated_power_mw: f64::INFINITY, rated_speed_rpm: 0.0 };
    let imported = super::import(&file, &opts, &bases).map_err(|e| recording_error(path, &file, e))?;
    sources.extend(imported.sources);
    let trace = imported.trace;
    let points: Vec<[f64; 2]> = trace.time_s().iter().zip(trace.frequency_hz()).map(|(&t, &f)| [t, f - f0]).collect();
    if let GridSection::Infinite(g) = &mut profile.grid {
        g.deviation_hz = points;
    }
    let problems: Vec<Problem> = profile
        .problems()
        .into_iter()
        .map(|p| match p.key.strip_prefix("grid.deviation_hz") {
            Some(rest) => {
                let at = rest
                    .trim_start_matches('[')
                    .split(']')
                    .next()
                    .and_then(|i| i.parse::<usize>().ok())
                    .and_then(|i| trace.time_s().get(i))
                    .map_or_else(String::new, |t| format!("the sample at {} s: ", num(*t)));
                Problem::new("grid.recording", format!("`{}`: {at}{}", file.display(), p.reason))
            }
            None => p,
        })
        .collect();
    if !problems.is_empty() {
        return Err(Error::Invalid { path: path.to_owned(), kind: "profile", problems });
    }
    Ok((profile, sources))
}

/// An error reading the recording, said as an error of the profile that names it.
fn recording_error(profile: &Path, file: &Path, e: Error) -> Error {
    match e {
        Error::Read { .. } | Error::Parse { .. } | Error::Invalid { .. } => Error::Invalid {
            path: profile.to_owned(),
            kind: "profile",
            problems: vec![Problem::new("grid.recording", e.to_string())],
        },
        Error::Usage(m) => Error::Invalid {
            path: profile.to_owned(),
            kind: "profile",
            problems: vec![Problem::new("grid.recording", format!("`{}`: {m}", file.display()))],
        },
        other => other,
    }
}
