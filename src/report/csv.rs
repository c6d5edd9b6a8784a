//! trace.csv: one row per sample, columns `time_s, frequency_hz, power_mw, speed_rpm`, then the
//! model's internal signals. Numbers use the shortest round-trip formatting (ryu), so a trace
//! read back gives the same doubles; the header goes through the csv writer, which quotes a
//! column name that needs it.
//!
//! A long trace is thinned ([`trace_stride`]): without `[report] trace_interval_s`, every
//! k-th sample is written so that the file holds at most [`MAX_TRACE_CELLS`] numbers (a 10-minute
//! run at 1 ms: every 5th sample of the machine's 8 columns, about 17 MB). The scores are
//! computed on the full trace; the thinned one is for charts and for reading.

use inertia_metrics::Trace;
use std::io::Write;

/// Writes every `stride`-th sample of the trace (1: every sample; the last sample is always
/// written) as CSV.
pub fn write_trace<W: Write>(trace: &Trace, out: W, stride: usize) -> std::io::Result<()> {
    let mut header = csv::Writer::from_writer(Vec::new());
    header.write_record(trace.column_names())?;
    let mut out = std::io::BufWriter::with_capacity(1 << 16, out);
    out.write_all(&header.into_inner().map_err(csv::IntoInnerError::into_error)?)?;
    let cols = trace.columns();
    let mut num = ryu::Buffer::new();
    let mut line: Vec<u8> = Vec::with_capacity(cols.len() * 24);
    let last = trace.len() - 1;
    let stride = stride.max(1);
    for i in (0..trace.len()).filter(|&i| i % stride == 0 || i == last) {
        line.clear();
        for (k, col) in cols.iter().enumerate() {
            if k > 0 {
                line.push(b',');
            }
            // Traces are checked finite at construction, so ryu never sees NaN or infinity.
            line.extend_from_slice(num.format_finite(col[i]).as_bytes());
        }
        line.push(b'\n');
        out.write_all(&line)?;
    }
    out.flush()
}

/// The trace as CSV bytes, every `stride`-th sample.
pub fn to_bytes(trace: &Trace, stride: usize) -> Vec<u8> {
    let mut buf = Vec::new();
    write_trace(trace, &mut buf, stride).expect("writing to memory");
    buf
}

/// Numbers a trace.csv holds at most when no interval is asked (about 18 MB): 20 minutes of a
/// 4-column recording at 50 samples/s, or a 2-minute run of a 8-column model at 1 ms, in full.
pub const MAX_TRACE_CELLS: usize = 1_000_000;

/// The stride of a case's trace.csv: `interval_s` when the suite asks for one, else the
/// smallest that keeps the file within [`MAX_TRACE_CELLS`].
pub fn trace_stride(trace: &Trace, interval_s: Option<f64>, step_s: Option<f64>) -> usize {
    if interval_s.is_some() {
        return stride(interval_s, step_s);
    }
    let cells = trace.len() * trace.columns().len();
    cells.div_ceil(MAX_TRACE_CELLS).max(1)
}

/// The stride that writes a sample every `interval_s` on a trace sampled every `step_s`.
pub fn stride(interval_s: Option<f64>, step_s: Option<f64>) -> usize {
    match (interval_s, step_s) {
        (Some(i), Some(h)) if h > 0.0 => ((i / h).round() as usize).max(1),
        _ => 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_and_the_stride_keeps_the_last_sample() {
        let t: Vec<f64> = (0..=10).map(|i| f64::from(i) * 0.1).collect();
        let f: Vec<f64> = t.iter().map(|x| 50.0 - x / 3.0).collect();
        let tr = Trace::new(t.clone(), f.clone(), vec![1e-7; 11]).unwrap();
        let text = String::from_utf8(to_bytes(&tr, 1)).unwrap();
        let rows: Vec<Vec<f64>> =
            text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        assert_eq!(text.lines().next(), Some("time_s,frequency_hz,power_mw"));
        assert_eq!(rows.len(), 11);
        assert!(rows.iter().zip(&f).all(|(r, fv)| r[1] == *fv && r[2] == 1e-7), "exact round trip");
        let thin = String::from_utf8(to_bytes(&tr, 4)).unwrap();
        let times: Vec<f64> = thin.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
        assert_eq!(times, [t[0], t[4], t[8], t[10]]);
        assert_eq!(stride(Some(0.01), Some(0.001)), 10);
        assert_eq!(stride(None, Some(0.001)), 1);
        // A long trace is thinned to the cell budget; an asked interval wins.
        let n = 600_001;
        let long = Trace::new((0..n).map(|i| i as f64 * 1e-3).collect(), vec![50.0; n], vec![1.0; n]).unwrap();
        assert_eq!(trace_stride(&long, None, Some(0.001)), 2);
        assert_eq!(trace_stride(&long, Some(0.001), Some(0.001)), 1);
        assert_eq!(trace_stride(&tr, None, None), 1);
    }
}
