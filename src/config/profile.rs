//! Profile files: a test event applied to a unit (an imposed frequency ramp on an infinite grid,
//! …), with its source. Scoring windows are derived from the profile unless the file names them.

use super::{check, read_toml, Checker};
use crate::error::Result;
use inertia_metrics::{windows_from_deviation, Window, WindowKind};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileFile {
    pub id: String,
    pub title: String,
    /// Provenance: the paper figure, grid code or test procedure the profile comes from.
    pub source: String,
    pub duration_s: f64,
    /// When given, the profile applies only to units of this nominal frequency.
    pub nominal_frequency_hz: Option<f64>,
    pub grid: GridSection,
    /// Explicit scoring windows; derived from the grid event when absent.
    pub window: Option<Vec<WindowSpec>>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum GridSection {
    /// An infinite bus whose frequency is imposed.
    Infinite(InfiniteGrid),
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InfiniteGrid {
    /// Frequency deviation from nominal, piecewise linear: `[[t_s, Δf_Hz], …]`; held after the
    /// last point.
    pub deviation_hz: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowSpec {
    pub start_s: f64,
    pub end_s: f64,
}

impl ProfileFile {
    pub fn load(path: &Path) -> Result<Self> {
        let profile: Self = read_toml(path, "profile")?;
        check(path, "profile", profile.problems())?;
        Ok(profile)
    }

    /// Times at which the imposed signal has a kink or a jump: the integrator steps onto each.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut out: Vec<f64> = match &self.grid {
            GridSection::Infinite(g) => g.deviation_hz.iter().map(|p| p[0]).collect(),
        };
        out.extend(self.windows().iter().flat_map(|w| [w.start_s, w.end_s]));
        out.retain(|&t| t > 0.0 && t < self.duration_s);
        out
    }

    /// The scoring windows: the file's own, or those derived from the event.
    pub fn windows(&self) -> Vec<Window> {
        if let Some(ws) = &self.window {
            let kind = match self.grid {
                GridSection::Infinite(_) => WindowKind::Ramp,
            };
            return ws.iter().map(|w| Window { kind, start_s: w.start_s, end_s: w.end_s }).collect();
        }
        match &self.grid {
            GridSection::Infinite(g) => windows_from_deviation(&g.deviation_hz),
        }
    }

    pub fn problems(&self) -> Vec<crate::error::Problem> {
        let mut c = Checker::default();
        c.id("id", &self.id);
        if self.source.trim().is_empty() {
            c.push("source", "every profile states where it comes from");
        }
        c.positive("duration_s", self.duration_s);
        if let Some(f) = self.nominal_frequency_hz {
            c.positive("nominal_frequency_hz", f);
        }
        match &self.grid {
            GridSection::Infinite(g) => {
                let pts = &g.deviation_hz;
                if pts.len() < 2 {
                    c.push("grid.deviation_hz", format!("needs at least two [t_s, Δf_Hz] points, got {}", pts.len()));
                }
                if let Some(first) = pts.first() {
                    if first[0] != 0.0 {
                        c.push("grid.deviation_hz", format!("must start at t = 0 s, starts at {} s", first[0]));
                    }
                    if first[1] != 0.0 {
                        c.push(
                            "grid.deviation_hz",
                            format!("must start at Δf = 0 (the steady state), starts at {} Hz", first[1]),
                        );
                    }
                }
                for (i, p) in pts.iter().enumerate() {
                    if !(p[0].is_finite() && p[1].is_finite()) {
                        c.push(format!("grid.deviation_hz[{i}]"), format!("must be finite, got {p:?}"));
                    }
                }
                for (i, w) in pts.windows(2).enumerate() {
                    if w[1][0] <= w[0][0] {
                        c.push(
                            format!("grid.deviation_hz[{}]", i + 1),
                            format!("times must increase: {} s follows {} s", w[1][0], w[0][0]),
                        );
                    }
                }
                if let Some(last) = pts.last() {
                    if last[0] > self.duration_s {
                        c.push(
                            "grid.deviation_hz",
                            format!("last point at {} s is after duration_s {}", last[0], self.duration_s),
                        );
                    }
                }
            }
        }
        if let Some(ws) = &self.window {
            for (i, w) in ws.iter().enumerate() {
                if !(w.start_s.is_finite() && w.end_s.is_finite() && w.start_s < w.end_s) {
                    c.push(format!("window[{i}]"), format!("start_s {} must be before end_s {}", w.start_s, w.end_s));
                } else if w.end_s > self.duration_s {
                    c.push(
                        format!("window[{i}].end_s"),
                        format!("{} s is after duration_s {}", w.end_s, self.duration_s),
                    );
                }
            }
        }
        if c.problems.is_empty() {
            // A profile without windows may be simulated (a flat start); scoring it is refused
            // where the windows are needed.
            let ws = self.windows();
            let first = ws.iter().map(|w| w.start_s).fold(f64::INFINITY, f64::min);
            if first.is_finite() && first < inertia_metrics::window::PRE_EVENT_S {
                c.push(
                    "grid",
                    format!(
                        "the first window starts at {first} s: at least {} s of undisturbed time are needed before it",
                        inertia_metrics::window::PRE_EVENT_S
                    ),
                );
            }
        }
        c.problems
    }
}
