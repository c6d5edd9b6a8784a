//! CSV traces: a header row, then one row per sample.
//!
//! Columns are found by name (`--columns`, defaults `time_s, frequency_hz, power_mw,
//! speed_rpm`); every further numeric column is kept as a named channel (`mech_power_mw`, …).
//! The separator is `,`, `;` or a tab, detected from the header line unless given; with
//! `--decimal-comma` numbers are read as `49,98` (the separator must then be `;` or a tab).
//! Lines starting with `#` are comments (simulator exports often carry a preamble). A UTF-8
//! byte-order mark is ignored. Time is in seconds.

use super::{Bases, Columns, ImportOptions, Locator, Quantity, Unit};
use crate::error::{Error, Result};
use inertia_metrics::channels as ch;
use inertia_metrics::{QualityCheck, QualityStatus};
use sha2::Digest as _;
use std::path::Path;

fn parse_error(path: &Path, message: String) -> Error {
    Error::Parse { path: path.to_owned(), kind: "CSV trace", message }
}

/// The separator: `;` or a tab when the header line holds one, else `,`.
pub fn detect_separator(header_line: &str) -> u8 {
    if header_line.contains(';') {
        b';'
    } else if header_line.contains('\t') {
        b'\t'
    } else {
        b','
    }
}

/// A number from a cell, with a decimal comma when asked.
fn number(cell: &str, decimal_comma: bool) -> Option<f64> {
    let cell = cell.trim();
    if decimal_comma {
        cell.replace(',', ".").parse().ok()
    } else {
        cell.parse().ok()
    }
}

/// The header and where the mapped columns are in it.
struct Layout {
    headers: Vec<String>,
    i_time: usize,
    i_freq: usize,
    i_power: usize,
    i_speed: Option<usize>,
    i_mech: Option<usize>,
}

fn layout(path: &Path, reader: &mut ::csv::Reader<&[u8]>, opts: &ImportOptions) -> Result<Layout> {
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| parse_error(path, format!("cannot read the header row: {e}")))?
        .iter()
        .map(str::to_owned)
        .collect();
    if headers.iter().all(String::is_empty) {
        return Err(parse_error(path, "no header row: the first line must name the columns".into()));
    }
    for (i, h) in headers.iter().enumerate() {
        if let Some(j) = headers[..i].iter().position(|o| o == h) {
            return Err(parse_error(path, format!("column `{h}` appears twice (columns {} and {})", j + 1, i + 1)));
        }
    }
    let cols = &opts.columns;
    let find = |name: &str, key: &str| -> Result<usize> {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            parse_error(
                path,
                format!(
                    "line 1: no column `{name}` for {key} (the header has: {}); map it with --columns {key}=NAME",
                    headers.join(", ")
                ),
            )
        })
    };
    let i_time = find(&cols.time, "time")?;
    let i_freq = find(&cols.frequency, "frequency")?;
    let i_power = find(&cols.power, "power")?;
    let i_speed = match &cols.speed {
        Some(name) if cols.speed_explicit => Some(find(name, "speed")?),
        Some(name) => headers.iter().position(|h| h == name),
        None => None,
    };
    let i_mech = cols.mech_power.as_deref().map(|n| find(n, "mech_power")).transpose()?;
    Ok(Layout { headers, i_time, i_freq, i_power, i_speed, i_mech })
}

/// Reads the columns of a CSV trace (units converted, not yet checked).
pub fn read(path: &Path, opts: &ImportOptions, bases: &Bases) -> Result<(Columns, String, Vec<QualityCheck>)> {
    let limit = crate::config::Limits::current().max_memory_bytes;
    let bytes = crate::config::read_bounded(path, limit, "a trace file", " (raise it with --max-memory-mb)")?;
    read_bytes(path, &bytes, opts, bases)
}

/// As [`read`], on the bytes of a CSV trace already in memory; `path` names them in messages and
/// in the provenance (a host's in-memory table, scored exactly as the same bytes in a file).
pub fn read_bytes(
    path: &Path,
    bytes: &[u8],
    opts: &ImportOptions,
    bases: &Bases,
) -> Result<(Columns, String, Vec<QualityCheck>)> {
    let sources = vec![(path.to_owned(), format!("{:x}", sha2::Sha256::digest(bytes)))];
    let text = std::str::from_utf8(bytes)
        .map_err(|e| parse_error(path, format!("not UTF-8 text (byte {})", e.valid_up_to())))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let header_line = text.lines().find(|l| !l.trim().is_empty() && !l.starts_with('#')).unwrap_or("");
    let sep = opts.separator.unwrap_or_else(|| detect_separator(header_line));
    if opts.decimal_comma && sep == b',' {
        return Err(Error::Usage("--decimal-comma: the fields must then be separated by `;` or a tab, not `,`".into()));
    }
    let mut reader = ::csv::ReaderBuilder::new()
        .delimiter(sep)
        .comment(Some(b'#'))
        .trim(::csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let Layout { headers, i_time, i_freq, i_power, i_speed, i_mech } = layout(path, &mut reader, opts)?;
    let mapped = [Some(i_time), Some(i_freq), Some(i_power), i_speed, i_mech];

    let n_cols = headers.len();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); n_cols];
    // Extra columns that hold something other than numbers: (first line, cell).
    let mut not_numeric: Vec<Option<(usize, String)>> = vec![None; n_cols];
    let mut lines = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, ::csv::Position::line);
            parse_error(path, format!("line {line}: {e}"))
        })?;
        let line = rec.position().map_or(0, ::csv::Position::line) as usize;
        if rec.iter().all(str::is_empty) {
            continue;
        }
        if rec.len() != n_cols {
            return Err(parse_error(
                path,
                format!("line {line}: {} fields, the header has {n_cols} (separator `{}`)", rec.len(), sep as char),
            ));
        }
        for (c, cell) in rec.iter().enumerate() {
            match number(cell, opts.decimal_comma) {
                Some(v) => values[c].push(v),
                None if mapped.contains(&Some(c)) => {
                    let hint = if !opts.decimal_comma && cell.contains(',') {
                        " (for a decimal comma use --decimal-comma)"
                    } else {
                        ""
                    };
                    return Err(parse_error(
                        path,
                        format!("line {line}, column `{}`: `{cell}` is not a number{hint}", headers[c]),
                    ));
                }
                None => {
                    values[c].push(f64::NAN);
                    if not_numeric[c].is_none() {
                        not_numeric[c] = Some((line, cell.to_owned()));
                    }
                }
            }
        }
        lines.push(line);
    }
    let unit_of = |q: Quantity, given: Option<Unit>, default: Unit| given.unwrap_or(default).factor(q, bases);
    let scale = |v: &[f64], k: f64| -> Vec<f64> { v.iter().map(|x| x * k).collect() };
    let mut checks = Vec::new();
    let mut extra = Vec::new();
    for (c, name) in headers.iter().enumerate() {
        if mapped.contains(&Some(c)) && Some(c) != i_mech {
            continue;
        }
        if let Some((line, cell)) = &not_numeric[c] {
            checks.push(QualityCheck {
                check: "extra columns".into(),
                status: QualityStatus::Warn,
                detail: format!("column `{name}` is not numeric (`{cell}` on line {line}): left out of the trace"),
            });
            continue;
        }
        let out_name = if Some(c) == i_mech { ch::MECH_POWER_MW.to_owned() } else { name.clone() };
        let k = if Some(c) == i_mech { unit_of(Quantity::Power, opts.units.power, Unit::MW) } else { 1.0 };
        extra.push((out_name, scale(&values[c], k)));
    }
    let columns = Columns {
        time_s: std::mem::take(&mut values[i_time]),
        frequency_hz: scale(&values[i_freq], unit_of(Quantity::Frequency, opts.units.frequency, Unit::Hz)),
        power_mw: scale(&values[i_power], unit_of(Quantity::Power, opts.units.power, Unit::MW)),
        speed_rpm: i_speed.map(|i| scale(&values[i], unit_of(Quantity::Speed, opts.units.speed, Unit::Rpm))),
        extra,
        names: [
            headers[i_freq].clone(),
            headers[i_power].clone(),
            i_speed.map_or_else(String::new, |i| headers[i].clone()),
        ],
        locator: Locator::Lines { file: path.to_owned(), lines },
        sources,
    };
    Ok((columns, "csv".into(), checks))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::ColumnMap;

    const BASES: Bases = Bases { nominal_frequency_hz: 50.0, rated_power_mw: 400.0, rated_speed_rpm: 375.0 };

    fn read_str(text: &str, opts: &ImportOptions) -> Result<(Columns, String, Vec<QualityCheck>)> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        std::fs::write(&p, text).unwrap();
        read(&p, opts, &BASES)
    }

    #[test]
    fn semicolons_decimal_commas_mapping_and_per_unit() {
        let opts = ImportOptions {
            columns: ColumnMap::parse("time=t,frequency=f,power=p,speed=n").unwrap(),
            units: crate::import::Units::parse("frequency=pu,power=pu,speed=pu").unwrap(),
            decimal_comma: true,
            ..ImportOptions::default()
        };
        let (c, _, checks) =
            read_str("# exported\nt;f;p;n;status\n0;1;0,7;1;ok\n0,01;0,999;0,71;0,99;ok\n", &opts).unwrap();
        assert_eq!(c.time_s, [0.0, 0.01]);
        assert!((c.frequency_hz[1] - 49.95).abs() < 1e-12);
        assert!((c.power_mw[0] - 280.0).abs() < 1e-12);
        assert!((c.speed_rpm.as_ref().unwrap()[1] - 371.25).abs() < 1e-12);
        assert!(checks[0].detail.contains("`status`"), "{checks:?}");
        assert_eq!(c.locator.describe(1), "line 4");
    }

    #[test]
    fn missing_column_and_bad_cell_name_the_line() {
        let e = read_str("time_s,frequency_hz\n0,50\n", &ImportOptions::default()).unwrap_err().to_string();
        assert!(e.contains("no column `power_mw`") && e.contains("line 1"), "{e}");
        let e = read_str("time_s,frequency_hz,power_mw\n0,50,1\n0.1,fifty,1\n", &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3, column `frequency_hz`: `fifty` is not a number"), "{e}");
        let e = read_str("time_s,frequency_hz,power_mw\n0,50,1\n0.1,50\n", &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3: 2 fields"), "{e}");
    }

    #[test]
    fn extra_columns_are_kept_and_speed_is_optional() {
        let (c, _, _) =
            read_str("time_s,frequency_hz,power_mw,mech_power_mw\n0,50,1,2\n1,50,1,3\n", &ImportOptions::default())
                .unwrap();
        assert!(c.speed_rpm.is_none());
        assert_eq!(c.extra, [("mech_power_mw".to_owned(), vec![2.0, 3.0])]);
    }
}
