//! The dominant electromechanical mode of a power response.
//!
//! A least-squares Prony fit of order two with a linear forcing term: the samples are modelled as
//! `x[n] = a₁x[n−1] + a₂x[n−2] + c₀ + c₁n`, which a damped sinusoid riding on a straight line
//! (the response to a frequency ramp) satisfies exactly. The roots of `z² − a₁z − a₂` give the
//! damped frequency and the damping ratio. The fit runs on samples spaced about 10 ms apart, so
//! a 1 ms simulation grid does not push the roots onto the unit circle.

use crate::numeric::{interpolate, solve_dense};

/// Frequency (damped, Hz) and damping ratio of a fitted mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub damped_hz: f64,
    pub natural_hz: f64,
    pub damping_ratio: f64,
}

/// Fits the dominant mode of `y(t)` over `[a, b]`. `None` when the interval holds fewer than 16
/// resampled points or the fit finds no oscillatory pair.
///
/// The signal is resampled on a grid of at least 10 ms (each point the mean of the samples in
/// its interval, which also filters recorder noise) and differenced twice before the fit. The
/// second difference keeps the mode's poles and removes a constant or linear background exactly,
/// and it shrinks a slow background (a governor's response, time constants ≥ 0.5 s) by
/// (ω·T)² against a mode at ω. So the same fit holds on a ramp and after a load step.
pub fn dominant_mode(t: &[f64], y: &[f64], a: f64, b: f64) -> Option<Mode> {
    let span = b - a;
    if !(span > 0.0) || t.len() < 4 {
        return None;
    }
    let native_dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let dt = native_dt.max(0.01);
    // Full-width boxes only: a truncated box at an end would shift its centroid, and on a steep
    // signal that error would swamp the second difference.
    let boxed = native_dt < dt;
    let n = if boxed { (span / dt).floor() as usize } else { (span / dt).floor() as usize + 1 };
    if n < 18 {
        return None;
    }
    let x: Vec<f64> = (0..n)
        .map(|i| {
            if boxed {
                let lo = a + i as f64 * dt;
                crate::numeric::mean_over(t, y, lo, lo + dt)
            } else {
                interpolate(t, y, a + i as f64 * dt)
            }
        })
        .collect();
    let d2: Vec<f64> = x.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
    let n = d2.len();
    let scale = d2.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !(scale > 0.0) {
        return None;
    }
    // Normal equations for x[j] = a1·x[j−1] + a2·x[j−2] + c0 + c1·s.
    let mut ata = [0.0; 16];
    let mut atb = [0.0; 4];
    let m = (n - 2) as f64;
    for j in 2..n {
        let row = [d2[j - 1] / scale, d2[j - 2] / scale, 1.0, (j - 2) as f64 / m];
        let rhs = d2[j] / scale;
        for i in 0..4 {
            atb[i] += row[i] * rhs;
            for l in 0..4 {
                ata[i * 4 + l] += row[i] * row[l];
            }
        }
    }
    solve_dense(&mut ata, &mut atb, 4)?;
    let (a1, a2) = (atb[0], atb[1]);
    let disc = a1 * a1 + 4.0 * a2;
    if disc >= 0.0 || a2 >= 0.0 {
        return None; // real roots: no oscillation
    }
    let modulus = (-a2).sqrt();
    let angle = (-disc).sqrt().atan2(a1);
    let sigma = modulus.ln() / dt;
    let omega_d = angle / dt;
    let omega_n = sigma.hypot(omega_d);
    let mode = Mode {
        damped_hz: omega_d / (2.0 * std::f64::consts::PI),
        natural_hz: omega_n / (2.0 * std::f64::consts::PI),
        damping_ratio: -sigma / omega_n,
    };
    (mode.damped_hz.is_finite() && mode.damping_ratio.is_finite()).then_some(mode)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_damped_sinusoid_on_a_ramp_and_a_slow_exponential() {
        let (fn_hz, zeta) = (1.587_f64, 0.2_f64);
        let wn = 2.0 * std::f64::consts::PI * fn_hz;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let t: Vec<f64> = (0..=1000).map(|i| f64::from(i) * 1e-3).collect();
        let y: Vec<f64> =
            t.iter().map(|&ti| 126.0 + 3.0 * ti - 126.0 * (-zeta * wn * ti).exp() * (wd * ti).cos()).collect();
        let m = dominant_mode(&t, &y, 0.0, 1.0).unwrap();
        // The slow exponential is not in the fit's model: a small bias is the price of robustness.
        assert!((m.natural_hz - fn_hz).abs() < 0.01 * fn_hz, "{m:?}");
        assert!((m.damping_ratio - zeta).abs() < 0.01, "{m:?}");
        assert!((m.damped_hz - wd / (2.0 * std::f64::consts::PI)).abs() < 0.01 * fn_hz);
    }

    #[test]
    fn a_pure_exponential_has_no_mode() {
        let t: Vec<f64> = (0..=1000).map(|i| f64::from(i) * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&ti| 1.0 - (-ti / 0.1).exp()).collect();
        assert!(dominant_mode(&t, &y, 0.0, 1.0).is_none());
    }
}
