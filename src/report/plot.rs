//! The charts of a report, drawn once for any plotters backend, so a PNG file ([`super::png`])
//! and the inline SVG of an HTML page ([`super::svg`]) are the same drawing.
//!
//! Charts only read a run's results: the trace, the scorecard and the unit's declaration. The
//! one number they need that is not in the scorecard, the pre-event baseline ΔP is drawn from,
//! comes from `inertia_metrics::window::baseline`, the same function the scorer used; the
//! prediction line of the suite chart is `inertia_metrics::predict::linearised_dp`. What is
//! computed here is presentation only: view ranges, decimation to the pixel grid, layout.
//!
//! Any finite numbers draw in bounded time: before drawing, every value is clamped to
//! ±[`VALUE_LIMIT`] (so axis spans and their padding stay finite, which plotters' tick search
//! needs to end) and a degenerate range is widened; a non-finite value is refused with a
//! [`PlotError`] naming the series. A chart of absurd values is unreadable, never a hang.
//!
//! Colours are the Okabe–Ito palette (distinguishable with the common colour-vision
//! deficiencies); lines also differ by dash pattern and markers by shape, so nothing depends
//! on colour alone.

// Pixel coordinates of charts a few thousand pixels wide: u32/usize → i32 cannot wrap.
#![allow(clippy::cast_possible_wrap)]

use crate::results::{CaseRun, SuiteRun};
use inertia_metrics::channels as ch;
use inertia_metrics::predict::linearised_dp;
use inertia_metrics::window::{baseline, SpeedBands};
use inertia_metrics::{Window, WindowScore};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::OnceLock;

/// Family name the bundled font is registered under; the SVG text asks the browser for the
/// same generic family.
pub const FONT: &str = "sans-serif";
static FONT_TTF: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// Registers the bundled font with plotters (once per process). Text cannot be laid out
/// before this, in either backend.
pub fn register_font() {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, FONT_TTF).is_ok());
    assert!(ok, "the bundled DejaVu Sans font parses");
}

// Okabe & Ito (2008), "Color Universal Design".
pub const BLUE: RGBColor = RGBColor(0, 114, 178);
pub const VERMILLION: RGBColor = RGBColor(213, 94, 0);
pub const GREEN: RGBColor = RGBColor(0, 158, 115);
pub const PURPLE: RGBColor = RGBColor(204, 121, 167);
pub const ORANGE: RGBColor = RGBColor(230, 159, 0);
pub const SKY: RGBColor = RGBColor(86, 180, 233);
const INK: RGBColor = RGBColor(30, 30, 30);
const GRID: RGBColor = RGBColor(222, 222, 222);
const SHADE: RGBColor = RGBColor(226, 232, 240);
const EDGE: RGBColor = RGBColor(150, 160, 175);
/// One colour per unit on the suite charts, in order of first appearance.
pub const UNIT_COLOURS: [RGBColor; 7] = [BLUE, VERMILLION, GREEN, PURPLE, ORANGE, SKY, INK];

const LABEL_PX: u32 = 18;
const DESC_PX: u32 = 20;
const TITLE_PX: u32 = 24;
const LEGEND_W: u32 = 320;

/// A drawing failed (a backend error); the message names the cause.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlotError {}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Self(e.to_string())
    }
}

type Drawn = Result<(), PlotError>;

/// A chart of a report, ready to draw on any backend.
pub enum Chart {
    /// One case: ΔP, rotor speed and grid frequency on a shared time axis.
    Case(Box<CasePlot>),
    /// Mean ΔP against RoCoF for every unit, with each unit's prediction line.
    Linearity(SuitePlot),
    /// τ_eff of every window beside each unit's declared τ.
    TauEff(SuitePlot),
}

impl Chart {
    /// Size in pixels (the PNG's size and the SVG's view box).
    pub fn size(&self) -> (u32, u32) {
        match self {
            Self::Case(_) => (1280, 960),
            Self::Linearity(_) => (1280, 720),
            Self::TauEff(s) => {
                let rows: usize = tau_layout(s).iter().map(TauRows::rows).sum();
                let h = TAU_HEAD_PX + TAU_UNIT_PX * s.units.len() + TAU_ROW_PX * rows;
                (1280, (h.max(320) as u32).min(MAX_CHART_PX))
            }
        }
    }

    /// Draws the chart. Refuses a non-finite value; clamps finite ones to ±[`VALUE_LIMIT`].
    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        root.fill(&WHITE)?;
        match self {
            Self::Case(c) => draw_case(root, &c.limited()?),
            Self::Linearity(s) => draw_linearity(root, &s.limited()?),
            Self::TauEff(s) => draw_tau(root, &s.limited()?),
        }
    }
}

/// No chart is larger than this in either dimension, px, whatever the number of windows: the
/// τ_eff chart shows the steepest windows of each unit that fit and counts the rest (every
/// window is in scores.json).
pub const MAX_CHART_PX: u32 = 4000;
/// τ_eff chart layout: title and axis, each unit's gap, each window's row, px.
const TAU_HEAD_PX: usize = 150;
const TAU_UNIT_PX: usize = 40;
const TAU_ROW_PX: usize = 22;

/// What one unit shows on the τ_eff chart: the indices of the points drawn (in their order) and
/// how many are left out.
#[derive(Debug, Clone, PartialEq)]
pub struct TauRows {
    pub shown: Vec<usize>,
    pub hidden: usize,
}

impl TauRows {
    /// Rows it takes: one per point shown (at least one), and one for the count of the rest.
    pub fn rows(&self) -> usize {
        self.shown.len().max(1) + usize::from(self.hidden > 0)
    }
}

/// Every point when the chart fits [`MAX_CHART_PX`]; else, per unit, the steepest windows (by
/// |RoCoF|) that fit its share of the rows, in their order, and a count of the rest.
pub fn tau_layout(s: &SuitePlot) -> Vec<TauRows> {
    let units = s.units.len().max(1);
    let budget = (MAX_CHART_PX as usize).saturating_sub(TAU_HEAD_PX + TAU_UNIT_PX * units) / TAU_ROW_PX;
    let total: usize = s.units.iter().map(|u| u.points.len().max(1)).sum();
    if total <= budget {
        return s.units.iter().map(|u| TauRows { shown: (0..u.points.len()).collect(), hidden: 0 }).collect();
    }
    let share = (budget / units).saturating_sub(1).max(1);
    s.units
        .iter()
        .map(|u| {
            let mut idx: Vec<usize> = (0..u.points.len()).collect();
            idx.sort_by(|&a, &b| {
                u.points[b].rocof_hz_per_s.abs().total_cmp(&u.points[a].rocof_hz_per_s.abs()).then(a.cmp(&b))
            });
            idx.truncate(share);
            idx.sort_unstable();
            let hidden = u.points.len() - idx.len();
            TauRows { shown: idx, hidden }
        })
        .collect()
}

/// The largest magnitude a chart draws: larger finite values are drawn at this value. Far
/// beyond any physical quantity, and small enough that a span and its padding stay finite.
pub const VALUE_LIMIT: f64 = 1e300;

/// `v` clamped to ±[`VALUE_LIMIT`], or an error naming `what` when it is not finite.
fn lim(v: f64, what: &str) -> Result<f64, PlotError> {
    if v.is_finite() {
        Ok(v.clamp(-VALUE_LIMIT, VALUE_LIMIT))
    } else {
        Err(PlotError(format!("cannot draw a non-finite value ({v}) in {what}")))
    }
}

fn lim_opt(v: Option<f64>, what: &str) -> Result<Option<f64>, PlotError> {
    v.map(|x| lim(x, what)).transpose()
}

fn lim_points(points: &[(f64, f64)], what: &str) -> Result<Vec<(f64, f64)>, PlotError> {
    points.iter().map(|&(x, y)| Ok((lim(x, what)?, lim(y, what)?))).collect()
}

/// A range that plotters can lay out: finite, increasing, and wider than the rounding of its
/// ends (a zero-width range is widened around its centre).
fn drawable(range: (f64, f64)) -> (f64, f64) {
    let (a, b) = (range.0.clamp(-VALUE_LIMIT, VALUE_LIMIT), range.1.clamp(-VALUE_LIMIT, VALUE_LIMIT));
    let (a, b) = if a.is_nan() || b.is_nan() { (-1.0, 1.0) } else { (a.min(b), a.max(b)) };
    let scale = a.abs().max(b.abs());
    if b - a > 1e-9 * scale && b - a > 1e-200 {
        (a, b)
    } else {
        let mid = 0.5 * a + 0.5 * b;
        let half = (1e-6 * scale).max(1e-9);
        (mid - half, mid + half)
    }
}

impl CasePlot {
    /// A copy with every value checked finite and clamped to ±[`VALUE_LIMIT`].
    fn limited(&self) -> Result<Self, PlotError> {
        let bands = match self.speed_bands {
            Some(b) => Some(SpeedBands {
                steady_rpm: [
                    lim(b.steady_rpm[0], "the steady speed range")?,
                    lim(b.steady_rpm[1], "the steady speed range")?,
                ],
                transient_rpm: [
                    lim(b.transient_rpm[0], "the transient speed range")?,
                    lim(b.transient_rpm[1], "the transient speed range")?,
                ],
            }),
            None => None,
        };
        let windows = self
            .windows
            .iter()
            .map(|w| {
                Ok(WindowMark {
                    start_s: lim(w.start_s, "a window start")?,
                    end_s: lim(w.end_s, "a window end")?,
                    predicted_dp_mw: lim_opt(w.predicted_dp_mw, "a predicted ΔP")?,
                    mean_dp_mw: lim_opt(w.mean_dp_mw, "a mean ΔP")?,
                })
            })
            .collect::<Result<Vec<_>, PlotError>>()?;
        let view = (lim(self.view_s.0, "the time axis")?, lim(self.view_s.1, "the time axis")?);
        Ok(Self {
            title: self.title.clone(),
            view_s: drawable(view),
            span_s: (lim(self.span_s.0, "the time span")?, lim(self.span_s.1, "the time span")?),
            declared_tau_s: lim(self.declared_tau_s, "the declared τ")?,
            windows,
            dp_mw: lim_points(&self.dp_mw, "ΔP")?,
            dp_mech_mw: self.dp_mech_mw.as_deref().map(|m| lim_points(m, "mechanical ΔP")).transpose()?,
            speed_rpm: self.speed_rpm.as_deref().map(|m| lim_points(m, "the rotor speed")).transpose()?,
            speed_bands: bands,
            soc: self.soc.as_deref().map(|m| lim_points(m, "the state of charge")).transpose()?,
            soc_range: self.soc_range,
            frequency_hz: lim_points(&self.frequency_hz, "the frequency")?,
            nominal_hz: lim(self.nominal_hz, "the nominal frequency")?,
            envelope: match &self.envelope {
                Some((lo, hi, name)) => Some((lim_points(lo, "the envelope")?, lim_points(hi, "the envelope")?, *name)),
                None => None,
            },
        })
    }
}

impl SuitePlot {
    /// A copy with every value checked finite and clamped to ±[`VALUE_LIMIT`].
    fn limited(&self) -> Result<Self, PlotError> {
        let units = self
            .units
            .iter()
            .map(|u| {
                let what = format!("unit `{}`", u.id);
                Ok(SuiteUnit {
                    id: u.id.clone(),
                    declared_tau_s: lim(u.declared_tau_s, &what)?,
                    nominal_hz: lim(u.nominal_hz, &what)?,
                    rated_mw: lim(u.rated_mw, &what)?,
                    points: u
                        .points
                        .iter()
                        .map(|p| {
                            Ok(SuitePoint {
                                profile: p.profile.clone(),
                                rocof_hz_per_s: lim(p.rocof_hz_per_s, &what)?,
                                mean_dp_mw: lim_opt(p.mean_dp_mw, &what)?,
                                tau_eff_s: lim_opt(p.tau_eff_s, &what)?,
                            })
                        })
                        .collect::<Result<Vec<_>, PlotError>>()?,
                })
            })
            .collect::<Result<Vec<_>, PlotError>>()?;
        Ok(Self { title: self.title.clone(), units })
    }
}

/// A scoring window as the case chart marks it.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowMark {
    pub start_s: f64,
    pub end_s: f64,
    pub predicted_dp_mw: Option<f64>,
    pub mean_dp_mw: Option<f64>,
}

/// What the case chart draws, prepared from a [`CaseRun`].
#[derive(Debug, Clone, PartialEq)]
pub struct CasePlot {
    pub title: String,
    /// Time range shown, s.
    pub view_s: (f64, f64),
    /// Time range of the whole trace, s.
    pub span_s: (f64, f64),
    pub declared_tau_s: f64,
    pub windows: Vec<WindowMark>,
    pub dp_mw: Vec<(f64, f64)>,
    pub dp_mech_mw: Option<Vec<(f64, f64)>>,
    pub speed_rpm: Option<Vec<(f64, f64)>>,
    pub speed_bands: Option<SpeedBands>,
    /// A converter's state of charge and its limits, drawn where a rotor's speed would be.
    pub soc: Option<Vec<(f64, f64)>>,
    pub soc_range: Option<[f64; 2]>,
    pub frequency_hz: Vec<(f64, f64)>,
    pub nominal_hz: f64,
    /// The verdict family's envelope, where it has one (`rte-gfm-envelope`).
    pub envelope: Option<EnvelopeMark>,
}

/// A verdict family's envelope as the ΔP panel draws it: lower and upper edge as ΔP from the
/// pre-event power, MW, and the family's name.
pub type EnvelopeMark = (Vec<(f64, f64)>, Vec<(f64, f64)>, &'static str);

/// Time shown before the first window and after the last, s: the pre-event level, the
/// response and the first swings after it. The whole trace is in trace.csv.
pub const VIEW_BEFORE_S: f64 = 1.0;
pub const VIEW_AFTER_S: f64 = 7.0;
/// Samples are reduced to at most two per pixel column (min and max); the plot area is about
/// 860 px wide.
const PLOT_COLUMNS: usize = 900;

impl CasePlot {
    pub fn new(case: &CaseRun) -> Result<Self, PlotError> {
        let tr = &case.trace;
        let windows: Vec<Window> =
            case.score.windows.iter().map(|w| Window { kind: w.kind, start_s: w.start_s, end_s: w.end_s }).collect();
        let base = baseline(tr, &windows).map_err(|e| PlotError(format!("case `{}`: {e}", case.score.id)))?;
        let span = tr.span_s();
        let first = windows.iter().map(|w| w.start_s).fold(f64::INFINITY, f64::min);
        let last = windows.iter().map(|w| w.end_s).fold(f64::NEG_INFINITY, f64::max);
        let view = ((first - VIEW_BEFORE_S).max(span.0), (last + VIEW_AFTER_S).min(span.1));
        let t = tr.time_s();
        let dp: Vec<f64> = tr.power_mw().iter().map(|p| p - base.power_mw).collect();
        let dp_mech = match (tr.channel(ch::MECH_POWER_MW), base.mech_power_mw) {
            (Some(pm), Some(pm0)) => {
                let d: Vec<f64> = pm.iter().map(|p| p - pm0).collect();
                Some(decimate(t, &d, view, PLOT_COLUMNS))
            }
            _ => None,
        };
        Ok(Self {
            title: format!("{}: inertial response", case.score.id),
            view_s: view,
            span_s: span,
            declared_tau_s: case.declaration.declared_tau_s,
            windows: case
                .score
                .windows
                .iter()
                .map(|w| WindowMark {
                    start_s: w.start_s,
                    end_s: w.end_s,
                    predicted_dp_mw: w.predicted_dp_mw,
                    mean_dp_mw: w.mean_dp_mw,
                })
                .collect(),
            dp_mw: decimate(t, &dp, view, PLOT_COLUMNS),
            dp_mech_mw: dp_mech,
            speed_rpm: tr.speed_rpm().map(|s| decimate(t, s, view, PLOT_COLUMNS)),
            speed_bands: case.declaration.speed_bands,
            soc: tr.channel(ch::SOC_PU).map(|s| decimate(t, s, view, PLOT_COLUMNS)),
            soc_range: case.declaration.energy_store.map(|s| s.soc_range),
            frequency_hz: decimate(t, tr.frequency_hz(), view, PLOT_COLUMNS),
            nominal_hz: case.declaration.nominal_frequency_hz,
            envelope: case.score.family.as_ref().and_then(|f| {
                let e = f.envelope.as_ref()?;
                let rel = |y: &[f64]| -> Vec<f64> { y.iter().map(|p| p - base.power_mw).collect() };
                Some((
                    decimate(&e.time_s, &rel(&e.lower_mw), view, PLOT_COLUMNS),
                    decimate(&e.time_s, &rel(&e.upper_mw), view, PLOT_COLUMNS),
                    f.family.name(),
                ))
            }),
        })
    }
}

/// One measured point of the suite charts: a window of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct SuitePoint {
    pub profile: String,
    pub rocof_hz_per_s: f64,
    pub mean_dp_mw: Option<f64>,
    pub tau_eff_s: Option<f64>,
}

/// One unit (as declared in one suite case) on the suite charts.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteUnit {
    pub id: String,
    pub declared_tau_s: f64,
    pub nominal_hz: f64,
    pub rated_mw: f64,
    pub points: Vec<SuitePoint>,
}

/// What the suite charts draw: every unit with its windows.
#[derive(Debug, Clone, PartialEq)]
pub struct SuitePlot {
    pub title: String,
    pub units: Vec<SuiteUnit>,
}

impl SuitePlot {
    /// Groups the windows by unit (and declared τ, which a suite may override per case), in
    /// order of first appearance. Windows without a RoCoF (nothing to predict) are left out.
    pub fn new(run: &SuiteRun) -> Self {
        let mut units: Vec<SuiteUnit> = Vec::new();
        for case in &run.cases {
            let d = &case.declaration;
            let idx =
                units.iter().position(|u| u.id == d.id && u.declared_tau_s == d.declared_tau_s).unwrap_or_else(|| {
                    units.push(SuiteUnit {
                        id: d.id.clone(),
                        declared_tau_s: d.declared_tau_s,
                        nominal_hz: d.nominal_frequency_hz,
                        rated_mw: d.rated_power_mw,
                        points: Vec::new(),
                    });
                    units.len() - 1
                });
            for w in &case.score.windows {
                if let (Some(r), Some(_)) = (w.rocof_hz_per_s, w.predicted_dp_mw) {
                    units[idx].points.push(point(&case.score.profile, r, w));
                }
            }
        }
        Self { title: run.title.clone(), units }
    }
}

fn point(profile: &str, rocof: f64, w: &WindowScore) -> SuitePoint {
    SuitePoint { profile: profile.to_owned(), rocof_hz_per_s: rocof, mean_dp_mw: w.mean_dp_mw, tau_eff_s: w.tau_eff_s }
}

/// Reduces a series to the samples a plot of `columns` pixel columns over `view` can show:
/// per column the lowest and the highest sample, in time order, so peaks and oscillations
/// survive. One sample either side of the view is kept so lines reach its edges.
pub fn decimate(t: &[f64], y: &[f64], view: (f64, f64), columns: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    let lo = t[..n].partition_point(|&ti| ti < view.0).saturating_sub(1);
    let hi = (t[..n].partition_point(|&ti| ti <= view.1) + 1).min(n);
    if hi <= lo {
        return Vec::new();
    }
    // Column of a sample as an integer, so the grouping below always advances (a NaN column
    // from an infinite or zero width would never compare equal).
    let width = (view.1 / columns.max(1) as f64) - (view.0 / columns.max(1) as f64);
    let column = |ti: f64| {
        let c = if width > 0.0 { (ti / width - view.0 / width).floor() } else { 0.0 };
        if c.is_finite() {
            c.clamp(-1.0, columns as f64 + 1.0) as i64
        } else {
            0
        }
    };
    let mut out = Vec::with_capacity(2 * columns + 4);
    let mut i = lo;
    while i < hi {
        let col = column(t[i]);
        let mut j = i;
        let (mut imin, mut imax) = (i, i);
        while j < hi && (j == i || column(t[j]) == col) {
            if y[j] < y[imin] {
                imin = j;
            }
            if y[j] > y[imax] {
                imax = j;
            }
            j += 1;
        }
        let (a, b) = if imin <= imax { (imin, imax) } else { (imax, imin) };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
        i = j;
    }
    // The first and last samples of the view, so lines reach both edges.
    if out.first().is_some_and(|p| p.0 != t[lo]) {
        out.insert(0, (t[lo], y[lo]));
    }
    if out.last().is_some_and(|p| p.0 != t[hi - 1]) {
        out.push((t[hi - 1], y[hi - 1]));
    }
    out
}

/// A range covering `values` with 8 % padding, never empty.
fn padded<I: IntoIterator<Item = f64>>(values: I) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let (lo, hi) = (lo.clamp(-VALUE_LIMIT, VALUE_LIMIT), hi.clamp(-VALUE_LIMIT, VALUE_LIMIT));
    let span = hi - lo;
    let pad =
        if span > 1e-9 * hi.abs().max(lo.abs()).max(1e-12) { 0.08 * span } else { 0.5 * lo.abs().max(1.0) * 0.01 };
    drawable((lo - pad, hi + pad))
}

fn font(px: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, px).into_font()).color(&INK)
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy)]
enum Swatch {
    Line(RGBColor, u32),
    Dashed(RGBColor, u32),
    Block(RGBColor),
    Marker(usize, RGBColor),
}

fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, top: i32, entries: &[(Swatch, String)]) -> Drawn {
    let row = 26;
    for (k, (swatch, label)) in entries.iter().enumerate() {
        let y = top + row * k as i32;
        let (x0, x1) = (8, 44);
        match *swatch {
            Swatch::Line(c, w) => area.draw(&PathElement::new(vec![(x0, y), (x1, y)], c.stroke_width(w)))?,
            Swatch::Dashed(c, w) => {
                for s in (x0..x1).step_by(12) {
                    area.draw(&PathElement::new(vec![(s, y), ((s + 7).min(x1), y)], c.stroke_width(w)))?;
                }
            }
            Swatch::Block(c) => area.draw(&Rectangle::new([(x0, y - 8), (x1, y + 8)], c.filled()))?,
            Swatch::Marker(shape, c) => draw_marker(area, shape, ((x0 + x1) / 2, y), c)?,
        }
        area.draw(&Text::new(label.clone(), (x1 + 10, y), font(LABEL_PX).pos(Pos::new(HPos::Left, VPos::Center))))?;
    }
    Ok(())
}

/// Marker shapes by index: circle, triangle, square, diamond, cross (then repeating).
fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    shape: usize,
    (x, y): (i32, i32),
    c: RGBColor,
) -> Drawn {
    let r = 7;
    match shape % 5 {
        0 => area.draw(&Circle::new((x, y), r, c.filled()))?,
        1 => {
            area.draw(&Polygon::new(vec![(x, y - r - 1), (x + r + 1, y + r - 1), (x - r - 1, y + r - 1)], c.filled()))?;
        }
        2 => area.draw(&Rectangle::new([(x - r + 1, y - r + 1), (x + r - 1, y + r - 1)], c.filled()))?,
        3 => area.draw(&Polygon::new(vec![(x, y - r - 2), (x + r, y), (x, y + r + 2), (x - r, y)], c.filled()))?,
        _ => {
            area.draw(&PathElement::new(vec![(x - r, y - r), (x + r, y + r)], c.stroke_width(3)))?;
            area.draw(&PathElement::new(vec![(x - r, y + r), (x + r, y - r)], c.stroke_width(3)))?;
        }
    }
    Ok(())
}

/// An axis tick: as short as the value allows.
#[allow(clippy::trivially_copy_pass_by_ref)] // plotters hands formatters a reference
fn tick(v: &f64) -> String {
    fmt_num(*v)
}

/// Up to two decimals, with a typographic minus.
fn fmt_num(v: f64) -> String {
    inertia_metrics::format::decimals(v, 2).replace('-', "−")
}

fn draw_case<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &CasePlot) -> Drawn {
    let (w, h) = root.dim_in_pixel();
    let (head, body) = root.split_vertically(64);
    head.draw(&Text::new(c.title.clone(), (20, 10), font(TITLE_PX)))?;
    let shown = if c.view_s == c.span_s {
        format!("whole trace, {}–{} s", fmt_time(c.span_s.0), fmt_time(c.span_s.1))
    } else {
        format!(
            "{}–{} s shown of the trace's {}–{} s (whole trace in trace.csv)",
            fmt_time(c.view_s.0),
            fmt_time(c.view_s.1),
            fmt_time(c.span_s.0),
            fmt_time(c.span_s.1)
        )
    };
    head.draw(&Text::new(
        format!("declared τ = {} s; shaded: scoring windows; {shown}", fmt_num(c.declared_tau_s)),
        (20, 38),
        font(LABEL_PX),
    ))?;
    let body_h = h - 64;
    let panel = (body_h - 40) / 3;
    let panels = body.split_by_breakpoints([] as [u32; 0], [panel + 20, 2 * panel + 20]);
    let legend_x = w - LEGEND_W;
    dp_panel(&panels[0], legend_x, c)?;
    speed_panel(&panels[1], legend_x, panel, c)?;
    frequency_panel(&panels[2], legend_x, c)
}

fn dp_panel<DB: DrawingBackend>(panel: &DrawingArea<DB, Shift>, legend_x: u32, c: &CasePlot) -> Drawn {
    let (area, legend) = panel.split_horizontally(legend_x);
    let mut ys: Vec<f64> = vec![0.0];
    ys.extend(c.dp_mw.iter().map(|p| p.1));
    if let Some(m) = &c.dp_mech_mw {
        ys.extend(m.iter().map(|p| p.1));
    }
    ys.extend(c.windows.iter().flat_map(|w| [w.predicted_dp_mw, w.mean_dp_mw]).flatten());
    if let Some((lo, hi, _)) = &c.envelope {
        ys.extend(lo.iter().chain(hi).map(|p| p.1));
    }
    let yr = padded(ys);
    let mut chart = panel_chart(&area, c.view_s, yr, false)?;
    mesh(&mut chart, None, "ΔP (MW)")?;
    shade_windows(&mut chart, &c.windows, yr)?;
    chart.draw_series(LineSeries::new([(c.view_s.0, 0.0), (c.view_s.1, 0.0)], GRID.stroke_width(2)))?;
    if let Some(m) = &c.dp_mech_mw {
        chart.draw_series(DashedLineSeries::new(m.iter().copied(), 7, 5, ORANGE.stroke_width(2)))?;
    }
    if let Some((lo, hi, _)) = &c.envelope {
        for edge in [lo, hi] {
            chart.draw_series(DashedLineSeries::new(edge.iter().copied(), 5, 4, GREEN.stroke_width(2)))?;
        }
    }
    chart.draw_series(LineSeries::new(c.dp_mw.iter().copied(), BLUE.stroke_width(2)))?;
    // The mean first and thick, the prediction's dashes over it: both stay visible when equal.
    for wm in &c.windows {
        if let Some(m) = wm.mean_dp_mw {
            chart.draw_series(LineSeries::new([(wm.start_s, m), (wm.end_s, m)], VERMILLION.stroke_width(6)))?;
        }
        if let Some(p) = wm.predicted_dp_mw {
            chart.draw_series(DashedLineSeries::new([(wm.start_s, p), (wm.end_s, p)], 9, 6, INK.stroke_width(2)))?;
        }
    }
    let mut entries = vec![(Swatch::Line(BLUE, 2), "ΔP electrical".to_owned())];
    if c.dp_mech_mw.is_some() {
        entries.push((Swatch::Dashed(ORANGE, 2), "ΔP mechanical".to_owned()));
    }
    entries.push((Swatch::Dashed(INK, 2), format!("τ·RoCoF/f0·P, τ = {} s", fmt_num(c.declared_tau_s))));
    entries.push((Swatch::Line(VERMILLION, 6), "mean ΔP in window".to_owned()));
    if let Some((_, _, name)) = &c.envelope {
        entries.push((Swatch::Dashed(GREEN, 2), format!("envelope ({name})")));
    }
    entries.push((Swatch::Block(SHADE), "scoring window".to_owned()));
    draw_legend(&legend, 24, &entries)
}

fn speed_panel<DB: DrawingBackend>(
    panel_area: &DrawingArea<DB, Shift>,
    legend_x: u32,
    panel: u32,
    c: &CasePlot,
) -> Drawn {
    let (area, legend) = panel_area.split_horizontally(legend_x);
    if let Some(speed) = &c.speed_rpm {
        let mut ys: Vec<f64> = speed.iter().map(|p| p.1).collect();
        if let Some(b) = c.speed_bands {
            ys.extend(b.steady_rpm.iter().chain(&b.transient_rpm).copied());
        }
        let yr = padded(ys);
        let mut chart = panel_chart(&area, c.view_s, yr, false)?;
        mesh(&mut chart, None, "rotor speed (rpm)")?;
        shade_windows(&mut chart, &c.windows, yr)?;
        let mut entries = vec![(Swatch::Line(BLUE, 2), "rotor speed".to_owned())];
        if let Some(b) = c.speed_bands {
            for lim in b.transient_rpm {
                chart.draw_series(DashedLineSeries::new(
                    [(c.view_s.0, lim), (c.view_s.1, lim)],
                    4,
                    4,
                    VERMILLION.stroke_width(2),
                ))?;
            }
            for lim in b.steady_rpm {
                chart.draw_series(DashedLineSeries::new(
                    [(c.view_s.0, lim), (c.view_s.1, lim)],
                    10,
                    5,
                    GREEN.stroke_width(2),
                ))?;
            }
            entries.push((
                Swatch::Dashed(GREEN, 2),
                format!("steady range {}–{} rpm", fmt_num(b.steady_rpm[0]), fmt_num(b.steady_rpm[1])),
            ));
            entries.push((
                Swatch::Dashed(VERMILLION, 2),
                format!("transient range {}–{} rpm", fmt_num(b.transient_rpm[0]), fmt_num(b.transient_rpm[1])),
            ));
        }
        chart.draw_series(LineSeries::new(speed.iter().copied(), BLUE.stroke_width(2)))?;
        draw_legend(&legend, 24, &entries)?;
    } else if let Some(soc) = &c.soc {
        let mut ys: Vec<f64> = soc.iter().map(|p| p.1).collect();
        ys.extend(c.soc_range.iter().flatten().copied());
        let yr = padded(ys);
        let mut chart = panel_chart(&area, c.view_s, yr, false)?;
        mesh(&mut chart, None, "state of charge")?;
        shade_windows(&mut chart, &c.windows, yr)?;
        let mut entries = vec![(Swatch::Line(BLUE, 2), "state of charge".to_owned())];
        if let Some(r) = c.soc_range {
            for lim in r {
                chart.draw_series(DashedLineSeries::new(
                    [(c.view_s.0, lim), (c.view_s.1, lim)],
                    4,
                    4,
                    VERMILLION.stroke_width(2),
                ))?;
            }
            entries.push((Swatch::Dashed(VERMILLION, 2), format!("SoC limits {}–{}", fmt_num(r[0]), fmt_num(r[1]))));
        }
        chart.draw_series(LineSeries::new(soc.iter().copied(), BLUE.stroke_width(2)))?;
        draw_legend(&legend, 24, &entries)?;
    } else {
        area.draw(&Text::new(
            "no rotor-speed channel in this trace",
            (120, (panel / 2) as i32),
            font(DESC_PX).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}

fn frequency_panel<DB: DrawingBackend>(panel: &DrawingArea<DB, Shift>, legend_x: u32, c: &CasePlot) -> Drawn {
    let (area, legend) = panel.split_horizontally(legend_x);
    let mut ys: Vec<f64> = c.frequency_hz.iter().map(|p| p.1).collect();
    ys.push(c.nominal_hz);
    let yr = padded(ys);
    let mut chart = panel_chart(&area, c.view_s, yr, true)?;
    let origin = time_origin(c.view_s);
    mesh_from(&mut chart, Some(&time_desc(origin)), origin, "grid frequency (Hz)")?;
    shade_windows(&mut chart, &c.windows, yr)?;
    chart.draw_series(DashedLineSeries::new(
        [(c.view_s.0, c.nominal_hz), (c.view_s.1, c.nominal_hz)],
        4,
        4,
        INK.stroke_width(1),
    ))?;
    chart.draw_series(LineSeries::new(c.frequency_hz.iter().copied(), BLUE.stroke_width(2)))?;
    draw_legend(
        &legend,
        24,
        &[
            (Swatch::Line(BLUE, 2), "grid frequency".to_owned()),
            (Swatch::Dashed(INK, 1), format!("nominal {} Hz", fmt_num(c.nominal_hz))),
        ],
    )?;
    Ok(())
}

type Chart2d<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

fn panel_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x: (f64, f64),
    y: (f64, f64),
    bottom: bool,
) -> Result<Chart2d<'_, DB>, PlotError> {
    Ok(ChartBuilder::on(area)
        .margin_top(10)
        .margin_left(14)
        .margin_right(16)
        .x_label_area_size(if bottom { 56 } else { 8 })
        .y_label_area_size(96)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?)
}

/// Where the time axis counts from: 0, or for a trace on a wall clock (a Unix-time or
/// time-of-day column, |t| ≥ 10⁴ s) the round hundred of seconds at or before the view's start,
/// so that the ticks read 20, 22, … instead of one 1.7679e9 under every tick.
fn time_origin(view: (f64, f64)) -> f64 {
    if view.0.abs() < 1e4 {
        0.0
    } else {
        (view.0 / 100.0).floor() * 100.0
    }
}

/// A time for the chart's header: to the hundredth, never in scientific notation.
fn fmt_time(v: f64) -> String {
    let s = inertia_metrics::format::fixed(v, 2);
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s };
    s.replace('-', "−")
}

/// The time axis' description for `origin` ([`time_origin`]).
fn time_desc(origin: f64) -> String {
    if origin == 0.0 {
        "time (s)".to_owned()
    } else {
        format!("time (s) from {}", fmt_time(origin))
    }
}

fn mesh<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, x_desc: Option<&str>, y_desc: &str) -> Drawn {
    mesh_from(chart, x_desc, 0.0, y_desc)
}

/// [`mesh`] with the x ticks counted from `origin`.
fn mesh_from<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    x_desc: Option<&str>,
    origin: f64,
    y_desc: &str,
) -> Drawn {
    let mut m = chart.configure_mesh();
    m.label_style(font(LABEL_PX))
        .axis_desc_style(font(DESC_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(INK.stroke_width(1))
        .x_labels(12)
        .y_labels(6)
        .y_label_formatter(&tick)
        .y_desc(y_desc);
    let blank = |_: &f64| String::new();
    let from = |v: &f64| fmt_num(*v - origin);
    if let Some(d) = x_desc {
        m.x_desc(d).x_label_formatter(&from);
        m.draw()?;
    } else {
        m.x_label_formatter(&blank);
        m.draw()?;
    }
    Ok(())
}

fn shade_windows<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, windows: &[WindowMark], y: (f64, f64)) -> Drawn {
    let x = chart.x_range();
    let shown = || windows.iter().filter(|w| w.end_s > x.start && w.start_s < x.end);
    chart.draw_series(
        shown().map(|w| Rectangle::new([(w.start_s.max(x.start), y.0), (w.end_s.min(x.end), y.1)], SHADE.filled())),
    )?;
    // Edges, so adjacent windows (a ramp down, then up) read as two.
    for w in shown() {
        for edge in [w.start_s, w.end_s] {
            chart.draw_series(LineSeries::new([(edge, y.0), (edge, y.1)], EDGE.stroke_width(1)))?;
        }
    }
    Ok(())
}

/// Label of a unit on the suite charts, shortened so the legend column holds it.
fn unit_label(id: &str, max_chars: usize) -> String {
    if id.chars().count() <= max_chars {
        id.to_owned()
    } else {
        let mut s: String = id.chars().take(max_chars - 1).collect();
        s.push('…');
        s
    }
}

fn draw_linearity<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &SuitePlot) -> Drawn {
    let (w, _) = root.dim_in_pixel();
    let (head, body) = root.split_vertically(64);
    head.draw(&Text::new("Mean ΔP against RoCoF, every unit and window", (20, 10), font(TITLE_PX)))?;
    head.draw(&Text::new(
        "markers: measured mean ΔP in each scoring window; dashed: the unit's τ·RoCoF/f0·P with its declared τ",
        (20, 38),
        font(LABEL_PX),
    ))?;
    let (area, legend) = body.split_horizontally(w - LEGEND_W - 40);
    let rmax = s.units.iter().flat_map(|u| &u.points).map(|p| p.rocof_hz_per_s.abs()).fold(0.0, f64::max);
    let rmax = if rmax > 0.0 { rmax * 1.12 } else { 1.0 };
    let line = |u: &SuiteUnit, r: f64| {
        let v = -linearised_dp(u.declared_tau_s, r, u.nominal_hz, u.rated_mw);
        if v.is_nan() {
            0.0
        } else {
            v.clamp(-VALUE_LIMIT, VALUE_LIMIT)
        }
    };
    let ys = s
        .units
        .iter()
        .flat_map(|u| [line(u, -rmax), line(u, rmax)].into_iter().chain(u.points.iter().filter_map(|p| p.mean_dp_mw)))
        .chain([0.0]);
    let yr = padded(ys);
    let mut chart = ChartBuilder::on(&area)
        .margin_top(10)
        .margin_left(14)
        .margin_right(16)
        .margin_bottom(8)
        .x_label_area_size(56)
        .y_label_area_size(96)
        .build_cartesian_2d(-rmax..rmax, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .label_style(font(LABEL_PX))
        .axis_desc_style(font(DESC_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(INK.stroke_width(1))
        .x_desc("RoCoF (Hz/s)")
        .y_desc("mean ΔP (MW)")
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_labels(10)
        .y_labels(8)
        .draw()?;
    chart.draw_series(LineSeries::new([(-rmax, 0.0), (rmax, 0.0)], INK.mix(0.5).stroke_width(1)))?;
    chart.draw_series(LineSeries::new([(0.0, yr.0), (0.0, yr.1)], INK.mix(0.5).stroke_width(1)))?;
    let mut entries = Vec::new();
    for (k, u) in s.units.iter().enumerate() {
        let c = UNIT_COLOURS[k % UNIT_COLOURS.len()];
        chart.draw_series(DashedLineSeries::new(
            [(-rmax, line(u, -rmax)), (rmax, line(u, rmax))],
            10,
            6,
            c.stroke_width(2),
        ))?;
        entries.push((Swatch::Marker(k, c), unit_label(&u.id, 24)));
        entries.push((Swatch::Dashed(c, 2), format!("τ·RoCoF, τ = {} s", fmt_num(u.declared_tau_s))));
    }
    // Markers last, so no line hides a point.
    for (k, u) in s.units.iter().enumerate() {
        let c = UNIT_COLOURS[k % UNIT_COLOURS.len()];
        for p in &u.points {
            if let Some(dp) = p.mean_dp_mw {
                let px = chart.backend_coord(&(p.rocof_hz_per_s, dp));
                draw_marker(root, k, px, c)?;
            }
        }
    }
    if s.units.is_empty() {
        area.draw(&Text::new("no window with a frequency change", (140, 60), font(DESC_PX)))?;
    }
    draw_legend(&legend, 24, &entries)?;
    Ok(())
}

/// Each unit's first and last row on the τ_eff chart (a gap before each, a smaller one after),
/// and the rows in all.
fn tau_row_spans(shown: &[TauRows]) -> (f64, Vec<(f64, f64)>) {
    let mut rows = 0.0;
    let mut spans = Vec::with_capacity(shown.len());
    for r in shown {
        rows += 0.8;
        let first = rows;
        rows += r.rows() as f64;
        spans.push((first, rows));
        rows += 0.4;
    }
    (rows, spans)
}

/// The row that counts a unit's windows left off the τ_eff chart, with the range of all of them.
fn draw_hidden_count<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    u: &SuiteUnit,
    hidden: usize,
    at: (i32, i32),
) -> Drawn {
    let taus: Vec<f64> = u.points.iter().filter_map(|p| p.tau_eff_s).collect();
    let lo = taus.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = taus.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let range = if lo <= hi {
        format!(", τ_eff of all {} from {} to {} s", u.points.len(), fmt_num(lo), fmt_num(hi))
    } else {
        String::new()
    };
    root.draw(&Text::new(
        format!("… and {hidden} more windows, less steep{range}: every window is in scores.json"),
        (at.0 + 6, at.1),
        font(LABEL_PX - 2).pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    Ok(())
}

fn draw_tau<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &SuitePlot) -> Drawn {
    let (w, h) = root.dim_in_pixel();
    let (head, body) = root.split_vertically(64);
    head.draw(&Text::new("Effective τ of every window beside the unit's declared τ", (20, 10), font(TITLE_PX)))?;
    head.draw(&Text::new(
        "bars: τ_eff = (mean ΔP / P) / (−RoCoF / f0), labelled with the window's RoCoF; black dashes: declared τ",
        (20, 38),
        font(LABEL_PX),
    ))?;
    let label_w = 250;
    let (labels, area) = body.split_horizontally(label_w);
    // Rows from the top: a gap, then one row per window shown (and one counting the rest), per unit.
    let shown = tau_layout(s);
    let (rows, layout) = tau_row_spans(&shown);
    let rows = rows.max(1.0);
    let xmax = s
        .units
        .iter()
        .flat_map(|u| u.points.iter().filter_map(|p| p.tau_eff_s).chain([u.declared_tau_s]))
        .fold(1.0, f64::max)
        * 1.3;
    let xmin = s.units.iter().flat_map(|u| u.points.iter().filter_map(|p| p.tau_eff_s)).fold(0.0, f64::min) * 1.2;
    let (xmin, xmax) = drawable((xmin, xmax));
    let mut chart = ChartBuilder::on(&area)
        .margin_top(10)
        .margin_right(30)
        .margin_bottom(8)
        .x_label_area_size(56)
        .y_label_area_size(0)
        .build_cartesian_2d(xmin..xmax, 0.0..rows)?;
    chart
        .configure_mesh()
        .label_style(font(LABEL_PX))
        .axis_desc_style(font(DESC_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(INK.stroke_width(1))
        .disable_y_mesh()
        .y_labels(0)
        .x_desc("τ (s)")
        .x_label_formatter(&tick)
        .x_labels(10)
        .draw()?;
    let y = |r: f64| rows - r;
    let base = labels.get_base_pixel();
    for (k, ((u, &(first, last)), rows)) in s.units.iter().zip(&layout).zip(&shown).enumerate() {
        let c = UNIT_COLOURS[k % UNIT_COLOURS.len()];
        if rows.hidden > 0 {
            let at = chart.backend_coord(&(0.0, y(first + rows.shown.len().max(1) as f64 + 0.5)));
            draw_hidden_count(root, u, rows.hidden, at)?;
        }
        for (i, p) in rows.shown.iter().map(|&j| &u.points[j]).enumerate() {
            let top = first + i as f64 + 0.15;
            let bottom = first + i as f64 + 0.85;
            let label = format!("{} Hz/s", fmt_num(p.rocof_hz_per_s));
            if let Some(t) = p.tau_eff_s {
                chart.draw_series([Rectangle::new([(0.0, y(top)), (t, y(bottom))], c.filled())])?;
                let end = chart.backend_coord(&(t.max(u.declared_tau_s).max(0.0), y(first + i as f64 + 0.5)));
                root.draw(&Text::new(
                    format!("{} s at {label}", fmt_num(t)),
                    (end.0 + 10, end.1),
                    font(LABEL_PX - 2).pos(Pos::new(HPos::Left, VPos::Center)),
                ))?;
            } else {
                let at = chart.backend_coord(&(0.0, y(first + i as f64 + 0.5)));
                root.draw(&Text::new(
                    format!("τ_eff not available at {label}"),
                    (at.0 + 6, at.1),
                    font(LABEL_PX - 2).pos(Pos::new(HPos::Left, VPos::Center)),
                ))?;
            }
        }
        chart.draw_series(DashedLineSeries::new(
            [(u.declared_tau_s, y(first - 0.2)), (u.declared_tau_s, y(last + 0.2))],
            6,
            4,
            INK.stroke_width(3),
        ))?;
        let mid = chart.backend_coord(&(xmin, y(0.5 * (first + last))));
        let top = chart.backend_coord(&(u.declared_tau_s, y(first - 0.2)));
        root.draw(&Text::new(
            format!("declared {} s", fmt_num(u.declared_tau_s)),
            (top.0 + 6, top.1 - 2),
            font(LABEL_PX - 2).pos(Pos::new(HPos::Left, VPos::Bottom)),
        ))?;
        root.draw(&Rectangle::new([(base.0 + 10, mid.1 - 8), (base.0 + 26, mid.1 + 8)], c.filled()))?;
        root.draw(&Text::new(
            unit_label(&u.id, 22),
            (base.0 + 34, mid.1),
            font(LABEL_PX).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    if s.units.is_empty() {
        area.draw(&Text::new("no window with a frequency change", (40, (h / 3) as i32), font(DESC_PX)))?;
    }
    let _ = w;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_and_order() {
        let t: Vec<f64> = (0..=10_000).map(|i| f64::from(i) * 1e-3).collect();
        let y: Vec<f64> =
            t.iter().map(|&ti| (40.0 * ti).sin() + if (ti - 3.3).abs() < 5e-4 { 5.0 } else { 0.0 }).collect();
        let d = decimate(&t, &y, (1.0, 9.0), 100);
        assert!(d.len() <= 2 * 101 + 2, "{}", d.len());
        assert!(d.windows(2).all(|p| p[0].0 < p[1].0), "time order");
        // The one-sample spike survives decimation to 100 columns.
        assert!(d.iter().any(|p| p.1 > 4.5));
        // The view is covered from edge to edge.
        assert!(d[0].0 <= 1.0 && d[d.len() - 1].0 >= 9.0);
    }

    #[test]
    fn decimation_of_a_view_outside_the_data_is_empty_or_edge() {
        let t = [0.0, 1.0, 2.0];
        let y = [1.0, 2.0, 3.0];
        assert!(decimate(&t, &y, (5.0, 6.0), 10).len() <= 1);
        assert_eq!(decimate(&t, &y, (0.0, 2.0), 10).len(), 3);
    }

    #[test]
    fn padded_range_is_never_empty() {
        let (a, b) = padded([3.0, 3.0]);
        assert!(a < 3.0 && b > 3.0);
        let (a, b) = padded(std::iter::empty());
        assert!(a < b);
    }
}

#[cfg(test)]
mod extreme_tests {
    //! Regression: values of 1.8e308 sent plotters' tick search into an endless loop (an axis
    //! span of +inf); any finite value must draw, and a non-finite one is refused.
    use super::*;

    fn case(y: f64, t: (f64, f64)) -> CasePlot {
        CasePlot {
            title: "t".into(),
            view_s: t,
            span_s: t,
            declared_tau_s: y,
            windows: vec![WindowMark { start_s: t.0, end_s: t.1, predicted_dp_mw: Some(y), mean_dp_mw: Some(-y) }],
            dp_mw: vec![(t.0, 0.0), (t.1, y), (t.1, -y)],
            dp_mech_mw: Some(vec![(t.0, -y), (t.1, y)]),
            speed_rpm: Some(vec![(t.0, 1.0), (t.1, y)]),
            speed_bands: Some(SpeedBands { steady_rpm: [0.0, y], transient_rpm: [-y, y] }),
            soc: Some(vec![(t.0, 0.5), (t.1, y)]),
            soc_range: Some([0.1, 0.9]),
            frequency_hz: vec![(t.0, 50.0), (t.1, y)],
            nominal_hz: y,
            envelope: Some((vec![(t.0, -y), (t.1, y)], vec![(t.0, y), (t.1, y)], "rte-gfm-envelope")),
        }
    }

    fn suite(y: f64) -> SuitePlot {
        SuitePlot {
            title: "s".into(),
            units: vec![SuiteUnit {
                id: "u".into(),
                declared_tau_s: y,
                nominal_hz: 50.0,
                rated_mw: y,
                points: vec![SuitePoint {
                    profile: "p".into(),
                    rocof_hz_per_s: y,
                    mean_dp_mw: Some(-y),
                    tau_eff_s: Some(y),
                }],
            }],
        }
    }

    const EXTREMES: [f64; 6] = [f64::MAX, -f64::MAX, 1e300, 1e-300, 0.0, f64::MIN_POSITIVE];

    #[test]
    fn any_finite_values_draw() {
        for y in EXTREMES {
            for t in [(0.0, 10.0), (0.0, 0.0), (-f64::MAX, f64::MAX), (1e300, 1e300), (5.0, 5.0 + 1e-15)] {
                let svg = super::super::svg::render(&Chart::Case(Box::new(case(y, t)))).unwrap();
                assert!(svg.starts_with("<svg"), "{y} {t:?}");
            }
            for chart in [Chart::Linearity(suite(y)), Chart::TauEff(suite(y))] {
                assert!(super::super::svg::render(&chart).is_ok(), "{y}");
            }
        }
        // The raster backend too (its own line and area code).
        assert!(super::super::png::render(&Chart::Case(Box::new(case(f64::MAX, (0.0, 10.0))))).is_ok());
    }

    #[test]
    fn non_finite_values_are_refused_with_the_series_named() {
        let mut c = case(1.0, (0.0, 10.0));
        c.speed_rpm = Some(vec![(0.0, f64::NAN)]);
        let err = super::super::svg::render(&Chart::Case(Box::new(c))).unwrap_err();
        assert!(err.0.contains("rotor speed"), "{err}");
        let err = super::super::svg::render(&Chart::TauEff(suite(f64::INFINITY))).unwrap_err();
        assert!(err.0.contains("unit `u`"), "{err}");
    }

    #[test]
    fn decimation_of_a_huge_time_span_ends() {
        let t = [-f64::MAX, 0.0, f64::MAX];
        let y = [1.0, 2.0, 3.0];
        let d = decimate(&t, &y, (-f64::MAX, f64::MAX), 900);
        assert_eq!(d.len(), 3);
    }

    #[test]
    fn huge_and_tiny_ticks_are_short() {
        assert_eq!(fmt_num(f64::MAX), "1.7977e308");
        assert!(fmt_num(-1e-300).chars().count() <= 10, "{}", fmt_num(-1e-300));
        assert_eq!(fmt_num(-49.5), "−49.5");
    }
}
