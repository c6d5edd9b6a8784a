//! The oscillation fit as it was before its caching (issue 16), kept verbatim as the oracle of
//! the test that the fast fit in `oscillation.rs` reports the same modes on a set of signals
//! (the same bits until the fast fit changed its arithmetic: an orthonormal background, carried
//! columns, the rival's critically damped limit).
//!
//! Test code only: nothing outside the tests calls it. What does not live here: the resampling
//! (shared with the parent), the constants and the result types (the parent's).

use super::{
    resample, Background, Mode, NoMode, APERIODIC_RATIO, MAX_HZ, MIN_CYCLES, MIN_RELATIVE_AMPLITUDE, NOISE_FACTOR,
    SIGNIFICANCE, TERM_RATIO,
};
use crate::numeric::solve_dense;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};
use std::f64::consts::PI;

/// The resampled signal: `x[j]` at `j·dt` from the span's start.
struct Series {
    x: Vec<f64>,
    dt: f64,
    degree: usize,
}

/// Least-squares fit of `x` on the polynomial background plus two extra columns: the residuals
/// and the two extra columns' coefficients.
fn project(s: &Series, extra: &dyn Fn(f64) -> [f64; 2]) -> Option<(Vec<f64>, [f64; 2])> {
    let n = s.x.len();
    let m = s.degree + 3;
    let mut rows = vec![0.0; n * m];
    for (j, row) in rows.chunks_exact_mut(m).enumerate() {
        let u = 2.0 * j as f64 / (n - 1) as f64 - 1.0;
        let mut pw = 1.0;
        for r in row.iter_mut().take(s.degree + 1) {
            *r = pw;
            pw *= u;
        }
        let [c, d] = extra(j as f64 * s.dt);
        row[s.degree + 1] = c;
        row[s.degree + 2] = d;
    }
    let mut ata = vec![0.0; m * m];
    let mut atb = vec![0.0; m];
    for (row, &x) in rows.chunks_exact(m).zip(&s.x) {
        for a in 0..m {
            atb[a] += row[a] * x;
            for b in a..m {
                ata[a * m + b] += row[a] * row[b];
            }
        }
    }
    for a in 0..m {
        for b in 0..a {
            ata[a * m + b] = ata[b * m + a];
        }
    }
    solve_dense(&mut ata, &mut atb, m)?;
    let res: Vec<f64> = rows
        .chunks_exact(m)
        .zip(&s.x)
        .map(|(row, &x)| x - row.iter().zip(&atb).map(|(r, c)| r * c).sum::<f64>())
        .collect();
    res.iter().all(|r| r.is_finite()).then_some((res, [atb[s.degree + 1], atb[s.degree + 2]]))
}

fn sum_sq(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// Residual sum of squares of the background alone.
fn background_rss(s: &Series) -> f64 {
    let n = s.x.len();
    let m = s.degree + 1;
    let mut ata = vec![0.0; m * m];
    let mut atb = vec![0.0; m];
    let poly = |j: usize| {
        let u = 2.0 * j as f64 / (n - 1) as f64 - 1.0;
        (0..m).scan(1.0, move |pw, _| {
            let v = *pw;
            *pw *= u;
            Some(v)
        })
    };
    for j in 0..n {
        let row: Vec<f64> = poly(j).collect();
        for a in 0..m {
            atb[a] += row[a] * s.x[j];
            for b in 0..m {
                ata[a * m + b] += row[a] * row[b];
            }
        }
    }
    if solve_dense(&mut ata, &mut atb, m).is_none() {
        return f64::INFINITY;
    }
    (0..n).map(|j| (s.x[j] - poly(j).zip(&atb).map(|(r, c)| r * c).sum::<f64>()).powi(2)).sum()
}

/// The damped-sinusoid columns for (σ, ω).
fn sinusoid(sigma: f64, omega: f64) -> impl Fn(f64) -> [f64; 2] {
    move |t| {
        let e = (-sigma * t).exp();
        [e * (omega * t).cos(), e * (omega * t).sin()]
    }
}

/// Two real exponentials e^{−λ₁t}, e^{−λ₂t}.
fn real_pair(l1: f64, l2: f64) -> impl Fn(f64) -> [f64; 2] {
    move |t| [(-l1 * t).exp(), (-l2 * t).exp()]
}

/// Minimises the sum of squares of `residuals(p)` over two parameters from `start` by
/// Levenberg–Marquardt (forward-difference Jacobian); returns the parameters and the sum.
fn minimise(residuals: &dyn Fn([f64; 2]) -> Option<Vec<f64>>, start: [f64; 2], scale: [f64; 2]) -> ([f64; 2], f64) {
    let Some(mut r) = residuals(start) else { return (start, f64::INFINITY) };
    let mut p = start;
    let mut f0 = sum_sq(&r);
    let mut lambda = 1e-3;
    for _ in 0..60 {
        let mut jac = [Vec::new(), Vec::new()];
        let mut h = [0.0; 2];
        for k in 0..2 {
            h[k] = 1e-7 * scale[k].max(p[k].abs());
            let mut q = p;
            q[k] += h[k];
            let Some(rq) = residuals(q) else { return (p, f0) };
            jac[k] = rq.iter().zip(&r).map(|(a, b)| (a - b) / h[k]).collect();
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let (a00, a01, a11) = (dot(&jac[0], &jac[0]), dot(&jac[0], &jac[1]), dot(&jac[1], &jac[1]));
        let (g0, g1) = (dot(&jac[0], &r), dot(&jac[1], &r));
        let mut improved = false;
        while lambda < 1e10 {
            let (d0, d1) = (a00 * (1.0 + lambda) + 1e-300, a11 * (1.0 + lambda) + 1e-300);
            let det = d0 * d1 - a01 * a01;
            if !(det > 0.0) {
                lambda *= 10.0;
                continue;
            }
            let step = [-(d1 * g0 - a01 * g1) / det, -(d0 * g1 - a01 * g0) / det];
            let trial = [p[0] + step[0], p[1] + step[1]];
            if let Some(rt) = residuals(trial) {
                let f1 = sum_sq(&rt);
                if f1 < f0 {
                    let converged = f0 - f1 <= 1e-12 * f0;
                    p = trial;
                    r = rt;
                    f0 = f1;
                    lambda = (lambda * 0.1).max(1e-12);
                    improved = !converged;
                    break;
                }
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (p, f0)
}

/// The best damped sinusoid on the series' background: a grid over frequency and damping,
/// refined by Levenberg–Marquardt; (σ, ω) and the residual sum of squares.
fn fit_sinusoid(s: &Series, omega_lo: f64, omega_hi: f64) -> Option<([f64; 2], f64)> {
    let res_c = |p: [f64; 2]| project(s, &sinusoid(p[0], p[1])).map(|r| r.0);
    let rss_c = |p: [f64; 2]| res_c(p).map_or(f64::INFINITY, |r| sum_sq(&r));
    let mut best = ([0.0, omega_lo], f64::INFINITY);
    let steps = 40;
    for i in 0..=steps {
        let omega = omega_lo * (omega_hi / omega_lo).powf(f64::from(i) / f64::from(steps));
        for zeta in [0.05, 0.2, 0.45] {
            let p = [zeta / (1.0_f64 - zeta * zeta).sqrt() * omega, omega];
            let r = rss_c(p);
            if r < best.1 {
                best = (p, r);
            }
        }
    }
    if !best.1.is_finite() {
        return None;
    }
    let (p, rss) = minimise(&res_c, best.0, [best.0[1], best.0[1]]);
    rss.is_finite().then_some((p, rss))
}

/// The residual sum of squares of the aperiodic rival: the background plus two real
/// exponentials, decaying or growing (as many parameters as the damped sinusoid).
fn aperiodic_rss(s: &Series, span: f64) -> f64 {
    let res_r = |p: [f64; 2]| {
        if (p[0] - p[1]).abs() < 1e-6 * (p[0].abs() + p[1].abs()).max(1e-9) {
            return None;
        }
        project(s, &real_pair(p[0], p[1])).map(|r| r.0)
    };
    let rss_r = |p: [f64; 2]| res_r(p).map_or(f64::INFINITY, |r| sum_sq(&r));
    let rates: Vec<f64> = [-2.0, -0.5, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0].iter().map(|r| r / span).collect();
    let mut best = ([0.0, 0.0], f64::INFINITY);
    for (i, &l1) in rates.iter().enumerate() {
        for &l2 in &rates[i + 1..] {
            let r = rss_r([l1, l2]);
            if r < best.1 {
                best = ([l1, l2], r);
            }
        }
    }
    if !best.1.is_finite() {
        return f64::INFINITY;
    }
    let scale = [best.0[0].abs().max(1.0 / span), best.0[1].abs().max(1.0 / span)];
    minimise(&res_r, best.0, scale).1
}

/// Whether the mode's reduction of the background-only residual is significant: an F-test with
/// the mode's 4 parameters at [`SIGNIFICANCE`]; also the share of that residual it explains.
fn significant(s: &Series, rss_mode: f64, floor: f64) -> (bool, f64) {
    let rss_bg = background_rss(s);
    let dof = s.x.len().saturating_sub(s.degree + 5);
    let explained = if rss_bg > 0.0 { 1.0 - rss_mode / rss_bg } else { 0.0 };
    let yes = dof > 0
        && FisherSnedecor::new(4.0, dof as f64).is_ok_and(|fd| {
            let f_stat = ((rss_bg - rss_mode) / 4.0) / ((rss_mode + floor) / dof as f64);
            f_stat > fd.inverse_cdf(1.0 - SIGNIFICANCE)
        });
    (yes, explained)
}

/// Fits the dominant mode of `y(t)` over `[a, b]` on the given background. `noise` is the
/// recorder's noise, σ of one sample in the unit of `y` (0 for a simulation).
pub fn dominant_mode(t: &[f64], y: &[f64], a: f64, b: f64, background: Background, noise: f64) -> Result<Mode, NoMode> {
    let (raw, dt, boxed) = resample(t, y, a, b)?;
    let n = raw.len();
    let offset = raw.iter().sum::<f64>() / n as f64;
    let range = raw.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)) - raw.iter().fold(f64::INFINITY, |m, v| m.min(*v));
    if !(range > 0.0) {
        return Err(NoMode::NoFit);
    }
    let x: Vec<f64> = raw.iter().map(|v| (v - offset) / range).collect();
    let fitted_span = (n - 1) as f64 * dt;
    let omega_lo = 2.0 * PI * 0.5 / fitted_span;
    let omega_hi = 2.0 * PI * MAX_HZ.min(0.25 / dt);
    if !(omega_hi > omega_lo) {
        return Err(NoMode::NoFit);
    }
    // The background's degree: from a straight line up to the background's highest, each term
    // kept only when it explains the signal [`TERM_RATIO`] times better (a curving ramp needs its
    // quadratic; a large swing's slow drift in frequency must not be bent into one).
    let mut chosen: Option<(Series, [f64; 2], f64)> = None;
    for degree in 1..=background.degree() {
        let s = Series { x: x.clone(), dt, degree };
        let Some((p, rss)) = fit_sinusoid(&s, omega_lo, omega_hi) else { continue };
        match &chosen {
            Some((_, _, best)) if rss * TERM_RATIO > *best => break,
            _ => chosen = Some((s, p, rss)),
        }
    }
    let Some((s, p, rss_mode)) = chosen else { return Err(NoMode::NoFit) };
    let (sigma, omega) = (p[0], p[1].abs());
    let Some((_, [ca, cb])) = project(&s, &sinusoid(sigma, omega)) else { return Err(NoMode::NoFit) };
    let omega_n = sigma.hypot(omega);
    // A box mean of e^{st} over [t, t + T] is e^{st}·(e^{sT} − 1)/(sT): undo that gain.
    let gain = if boxed {
        let (re, im) = (-sigma * dt, omega * dt);
        let e = re.exp();
        (e * im.cos() - 1.0).hypot(e * im.sin()) / re.hypot(im)
    } else {
        1.0
    };
    let mode = Mode {
        damped_hz: omega / (2.0 * PI),
        natural_hz: omega_n / (2.0 * PI),
        damping_ratio: sigma / omega_n,
        amplitude: ca.hypot(cb) * range / gain,
        cycles: omega / (2.0 * PI) * (b - a),
    };
    if !(mode.damped_hz.is_finite() && mode.damping_ratio.is_finite() && omega > 0.0) {
        return Err(NoMode::NoFit);
    }
    let damped_hz = mode.damped_hz;
    if mode.cycles < MIN_CYCLES {
        return Err(NoMode::FewCycles { damped_hz, cycles: mode.cycles });
    }
    // A floor for exact fits: rounding of the normalised signal.
    let floor = 1e-24 * n as f64;
    let ratio = (aperiodic_rss(&s, fitted_span) + floor) / (rss_mode + floor);
    if ratio < APERIODIC_RATIO {
        return Err(NoMode::Aperiodic { damped_hz, ratio });
    }
    let (yes, explained) = significant(&s, rss_mode, floor);
    if !yes {
        return Err(NoMode::Insignificant { damped_hz, explained });
    }
    let noise_floor = (NOISE_FACTOR * noise).max(MIN_RELATIVE_AMPLITUDE * range);
    if !(mode.amplitude > noise_floor) {
        return Err(NoMode::Small { damped_hz, amplitude: mode.amplitude, floor: noise_floor });
    }
    Ok(mode)
}
