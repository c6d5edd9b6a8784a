//! The files and text of a validation: validation.json, trace.csv (measured and simulated
//! samples), overlay.png (measured against simulated power, with the frequency), index.html
//! (the error table, the τ_eff comparison, the verdicts and the overlay as inline SVG), and the
//! calibrated unit file of a fit, written together into one report folder (staged and swapped
//! in whole, as `run`'s). The terminal summary too. Nothing here computes a result.

use super::{fmt3, Validation, VALIDATION_FILE};
use crate::error::{Error, Result};
use crate::report::plot::{register_font, BLUE, FONT, GREEN, VERMILLION};
use crate::report::write::{write_atomic, StagedDir};
use crate::report::Formats;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub const TRACE_FILE: &str = "trace.csv";
pub const OVERLAY_PNG: &str = "overlay.png";
pub const PAGE_FILE: &str = "index.html";
pub const CALIBRATED_FILE: &str = "calibrated-unit.toml";
const SIZE: (u32, u32) = (1280, 860);

/// validation.json: the result, deterministic (struct order, shortest round-trip floats).
pub fn to_json(v: &Validation) -> String {
    serde_json::to_string_pretty(v).expect("a validation serialises") + "\n"
}

fn cell(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), fmt3)
}

/// The terminal summary: the error table, the τ_eff rows, the fit and the verdict.
pub fn summary(v: &Validation, written: Option<&Path>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "validate {} against {} (thresholds: {})", v.unit, v.recording, v.thresholds.name);
    let _ = writeln!(
        s,
        "  start: {} MW{}",
        crate::error::num(v.initial_power_mw),
        v.initial_speed_rpm.map_or_else(String::new, |r| format!(", {} rpm", crate::error::num(r)))
    );
    let _ = writeln!(
        s,
        "  {:<18} {:>8} {:>8} {:>8} {:>7}  {:<6} limits MXE/ME/MAE",
        "window", "MXE pu", "ME pu", "MAE pu", "samples", "result"
    );
    for w in &v.windows {
        let e = w.power_fitted.unwrap_or(w.power);
        let _ = writeln!(
            s,
            "  {:<18} {:>8} {:>8} {:>8} {:>7}  {:<6} {}/{}/{}",
            w.window.label(),
            cell(e.mxe),
            cell(e.me),
            cell(e.mae),
            e.samples,
            if w.pass { "PASS" } else { "FAIL" },
            w.limits.mxe,
            w.limits.me,
            w.limits.mae
        );
    }
    for i in &v.inertia {
        let f = |t: &Option<super::windows::TauFit>| {
            t.map_or_else(|| "–".to_owned(), |t| format!("{} ± {} s", fmt3(t.tau_s), fmt3(t.half_width_s)))
        };
        let _ = writeln!(
            s,
            "  event {} τ_eff: model {}, recording {}: {}",
            i.event,
            f(&i.model),
            f(&i.recording),
            i.verdict
        );
    }
    if let Some(fit) = &v.fit {
        for k in &fit.keys {
            let ci = k.half_width.map_or_else(
                || " (no interval: singular Jacobian)".to_owned(),
                |h| format!(" ± {}", crate::error::num(h)),
            );
            let _ =
                writeln!(s, "  fit {}: {} → {}{ci}", k.key, crate::error::num(k.initial), crate::error::num(k.value));
        }
        let _ = writeln!(
            s,
            "  fit RMS power error: {} → {} pu ({} replays)",
            fmt3(fit.rms_before_pu),
            fmt3(fit.rms_after_pu),
            fit.evaluations
        );
        if let Some(reason) = &fit.first_refusal {
            let _ = writeln!(
                s,
                "  fit: the model refused {} of the {} trial values (first: {reason}); a shorter --step or narrower \
                 trial values let the fit try them",
                fit.refused, fit.evaluations
            );
        }
    }
    for f in &v.failures {
        let _ = writeln!(s, "  FAIL {f}");
    }
    let _ = writeln!(
        s,
        "{}",
        if v.pass {
            "PASS: the model reproduces the recording"
        } else {
            "FAIL: the model does not reproduce the recording"
        }
    );
    if let Some(dir) = written {
        let _ = writeln!(s, "wrote {}", dir.display());
    }
    s
}

fn trace_csv(v: &Validation) -> Vec<u8> {
    let s = &v.series;
    let mut out = String::from("time_s,frequency_hz,measured_power_mw,simulated_power_mw");
    if s.fitted_mw.is_some() {
        out.push_str(",calibrated_power_mw");
    }
    if s.measured_rpm.is_some() && s.simulated_rpm.is_some() {
        out.push_str(",measured_speed_rpm,simulated_speed_rpm");
    }
    out.push('\n');
    let mut b = ryu::Buffer::new();
    for i in 0..s.time_s.len() {
        let mut row = vec![s.time_s[i], s.frequency_hz[i], s.measured_mw[i], s.simulated_mw[i]];
        if let Some(f) = &s.fitted_mw {
            row.push(f[i]);
        }
        if let (Some(m), Some(x)) = (&s.measured_rpm, &s.simulated_rpm) {
            row.push(m[i]);
            row.push(x[i]);
        }
        let cells: Vec<String> = row.iter().map(|x| b.format(*x).to_owned()).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out.into_bytes()
}

fn plot_error<E: std::fmt::Display>(path: &Path, e: E) -> Error {
    Error::Write { path: path.to_owned(), source: std::io::Error::other(e.to_string()) }
}

fn range(ys: &[&[f64]]) -> (f64, f64) {
    let (lo, hi) =
        ys.iter().flat_map(|y| y.iter()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
    let pad = ((hi - lo) * 0.05).max(1e-6 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// The overlay: frequency above, measured and simulated power below, the windows shaded.
fn draw<DB: DrawingBackend>(v: &Validation, root: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let s = &v.series;
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (top, bottom) = root.split_vertically(300);
    let t = (s.time_s[0], s.time_s[s.time_s.len() - 1].max(s.time_s[0] + 1e-6));
    let (flo, fhi) = range(&[&s.frequency_hz]);
    let mut fc = ChartBuilder::on(&top)
        .caption(format!("{}: recorded frequency", v.unit), (FONT, 22))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(80)
        .build_cartesian_2d(t.0..t.1, flo..fhi)
        .map_err(|x| e(&x))?;
    fc.configure_mesh().y_desc("f (Hz)").label_style((FONT, 14)).draw().map_err(|x| e(&x))?;
    fc.draw_series(LineSeries::new(s.time_s.iter().copied().zip(s.frequency_hz.iter().copied()), &BLUE))
        .map_err(|x| e(&x))?;
    let mut series: Vec<&[f64]> = vec![&s.measured_mw, &s.simulated_mw];
    if let Some(f) = &s.fitted_mw {
        series.push(f);
    }
    let (plo, phi) = range(&series);
    let mut pc = ChartBuilder::on(&bottom)
        .caption("active power: measured against simulated", (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(t.0..t.1, plo..phi)
        .map_err(|x| e(&x))?;
    pc.configure_mesh().x_desc("t (s)").y_desc("P (MW)").label_style((FONT, 14)).draw().map_err(|x| e(&x))?;
    for w in v.windows.iter().filter(|w| w.window.part == super::windows::Part::During) {
        let shade = if w.pass { RGBColor(226, 232, 240) } else { RGBColor(250, 215, 200) };
        pc.draw_series(std::iter::once(Rectangle::new(
            [(w.window.start_s, plo), (w.window.end_s, phi)],
            shade.filled(),
        )))
        .map_err(|x| e(&x))?;
    }
    let pts = |y: &[f64]| s.time_s.iter().copied().zip(y.iter().copied()).collect::<Vec<_>>();
    pc.draw_series(LineSeries::new(pts(&s.measured_mw), BLACK.stroke_width(1)))
        .map_err(|x| e(&x))?
        .label("measured")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    pc.draw_series(LineSeries::new(pts(&s.simulated_mw), VERMILLION.stroke_width(2)))
        .map_err(|x| e(&x))?
        .label("simulated (unit as given)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], VERMILLION));
    if let Some(f) = &s.fitted_mw {
        pc.draw_series(LineSeries::new(pts(f), GREEN.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label("simulated (calibrated)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN));
    }
    pc.configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

fn png(v: &Validation, path: &Path) -> Result<Vec<u8>> {
    register_font();
    let mut canvas = vec![0; SIZE.0 as usize * SIZE.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut canvas, SIZE).into_drawing_area();
        draw(v, &root).map_err(|m| plot_error(path, m))?;
    }
    crate::report::png::encode(&canvas, SIZE.0, SIZE.1).map_err(|e| plot_error(path, e))
}

fn svg(v: &Validation, path: &Path) -> Result<String> {
    register_font();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        draw(v, &root).map_err(|m| plot_error(path, m))?;
    }
    Ok(out)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn page(v: &Validation, chart: &str) -> String {
    let mut h = String::new();
    let verdict = if v.pass { "PASS" } else { "FAIL" };
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Validation of {u}</title>\
         <style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:3px 8px;text-align:right}}\
         svg{{max-width:100%;height:auto}}.FAIL{{color:#b00}}.PASS{{color:#070}}</style></head><body>\n<h1>Validation of {u}: <span class=\"{verdict}\">{verdict}</span></h1>\n\
         <p>Unit file <code>{up}</code>, recording <code>{r}</code>, thresholds <b>{th}</b>; the replay starts at {p0} MW and \
         integrates with a step of {step} s.</p>\n",
        u = esc(&v.unit),
        up = esc(&v.unit_path),
        r = esc(&v.recording),
        th = esc(&v.thresholds.name),
        p0 = crate::error::num(v.initial_power_mw),
        step = crate::error::num(v.step_s),
    );
    h.push_str("<h2>Active power errors (pu of rated power)</h2>\n<table><tr><th>window</th><th>from (s)</th><th>to (s)</th><th>samples</th><th>MXE</th><th>ME</th><th>MAE</th><th>limits MXE/ME/MAE</th>");
    let fitted = v.fit.is_some();
    if fitted {
        h.push_str("<th>MXE/ME/MAE before the fit</th>");
    }
    h.push_str("<th>result</th></tr>\n");
    for w in &v.windows {
        let e = w.power_fitted.unwrap_or(w.power);
        let r = if w.pass { "PASS".to_owned() } else { format!("FAIL: {}", w.failures.join("; ")) };
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}/{}/{}</td>",
            esc(&w.window.label()),
            fmt3(w.window.start_s),
            fmt3(w.window.end_s),
            e.samples,
            cell(e.mxe),
            cell(e.me),
            cell(e.mae),
            w.limits.mxe,
            w.limits.me,
            w.limits.mae
        );
        if fitted {
            let _ = write!(h, "<td>{}/{}/{}</td>", cell(w.power.mxe), cell(w.power.me), cell(w.power.mae));
        }
        let _ = writeln!(h, "<td class=\"{}\">{}</td></tr>", if w.pass { "PASS" } else { "FAIL" }, esc(&r));
    }
    h.push_str("</table>\n<h2>Inertia reconciliation (τ_eff per event)</h2>\n<table><tr><th>event</th><th>from (s)</th><th>to (s)</th><th>model τ_eff (s)</th><th>recording τ_eff (s)</th><th>verdict</th></tr>\n");
    for i in &v.inertia {
        let f = |t: &Option<super::windows::TauFit>| {
            t.map_or_else(|| "–".to_owned(), |t| format!("{} ± {}", fmt3(t.tau_s), fmt3(t.half_width_s)))
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
            i.event,
            fmt3(i.start_s),
            fmt3(i.end_s),
            f(&i.model),
            f(&i.recording),
            if i.pass { "PASS" } else { "FAIL" },
            esc(&i.verdict)
        );
    }
    h.push_str("</table>\n");
    if let Some(fit) = &v.fit {
        h.push_str("<h2>Calibration</h2>\n<table><tr><th>key</th><th>from</th><th>fitted</th><th>95 % interval ±</th><th>bounds</th></tr>\n");
        for k in &fit.keys {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>[{}, {}]</td></tr>",
                esc(&k.key),
                crate::error::num(k.initial),
                crate::error::num(k.value),
                k.half_width.map_or_else(|| "–".to_owned(), crate::error::num),
                crate::error::num(k.bounds[0]),
                crate::error::num(k.bounds[1])
            );
        }
        let _ = writeln!(
            h,
            "</table>\n<p>RMS power error {} → {} pu; calibrated unit file <a href=\"{CALIBRATED_FILE}\">{CALIBRATED_FILE}</a>.</p>",
            fmt3(fit.rms_before_pu),
            fmt3(fit.rms_after_pu)
        );
    }
    h.push_str("<h2>Measured against simulated</h2>\n");
    h.push_str(chart);
    h.push_str("\n</body></html>\n");
    h
}

/// Writes the report folder (default `reports/validate-<recording>/`): validation.json always,
/// the others as `formats` asks, and the calibrated unit file of a fit.
pub fn write(v: &Validation, out: &Path, formats: Formats) -> Result<PathBuf> {
    let staged = StagedDir::with_marker(out, VALIDATION_FILE)?;
    let dir = staged.path().to_owned();
    if formats.csv {
        write_atomic(&dir.join(TRACE_FILE), &trace_csv(v))?;
    }
    if formats.png {
        let p = dir.join(OVERLAY_PNG);
        write_atomic(&p, &png(v, &p)?)?;
    }
    if formats.html {
        let p = dir.join(PAGE_FILE);
        let chart = svg(v, &p)?;
        write_atomic(&p, page(v, &chart).as_bytes())?;
    }
    if let Some(fit) = &v.fit {
        write_atomic(&dir.join(CALIBRATED_FILE), fit.calibrated_toml.as_bytes())?;
    }
    write_atomic(&dir.join(VALIDATION_FILE), to_json(v).as_bytes())?;
    staged.commit()
}
