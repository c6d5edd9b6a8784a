//! trace.csv: one row per sample, columns `time_s, frequency_hz, power_mw, speed_rpm`, then the
//! model's internal signals. Numbers use Rust's shortest round-trip formatting, so a trace read
//! back gives the same doubles.

use inertia_metrics::Trace;
use std::io::Write;

/// Writes the trace as CSV to any writer.
pub fn write_trace<W: Write>(trace: &Trace, out: W) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(trace.column_names())?;
    let cols = trace.columns();
    let mut fields: Vec<String> = vec![String::new(); cols.len()];
    for i in 0..trace.len() {
        for (field, col) in fields.iter_mut().zip(&cols) {
            field.clear();
            std::fmt::Write::write_fmt(field, format_args!("{}", col[i])).expect("writing to a String");
        }
        w.write_record(&fields)?;
    }
    w.flush()
}

/// The trace as CSV bytes.
pub fn to_bytes(trace: &Trace) -> Vec<u8> {
    let mut buf = Vec::new();
    write_trace(trace, &mut buf).expect("writing to memory");
    buf
}
