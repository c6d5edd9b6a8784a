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

/// Fits the dominant mode of `y(t)` over `[a, b]`. `None` when the interval holds fewer than
/// 16 resampled points or the fit finds no oscillatory pair.
pub fn dominant_mode(t: &[f64], y: &[f64], a: f64, b: f64) -> Option<Mode> {
    let span = b - a;
    if !(span > 0.0) || t.len() < 4 {
        return None;
    }
    let native_dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let dt = native_dt.max(0.01);
    let n = (span / dt).floor() as usize + 1;
    if n < 16 {
        return None;
    }
    let x: Vec<f64> = (0..n).map(|i| interpolate(t, y, a + i as f64 * dt)).collect();
    let scale = x.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-12);
    // Normal equations for [a1, a2, c0, c1].
    let mut ata = [0.0; 16];
    let mut atb = [0.0; 4];
    let m = (n - 2) as f64;
    for k in 2..n {
        let row = [x[k - 1] / scale, x[k - 2] / scale, 1.0, (k - 2) as f64 / m];
        let rhs = x[k] / scale;
        for i in 0..4 {
            atb[i] += row[i] * rhs;
            for j in 0..4 {
                ata[i * 4 + j] += row[i] * row[j];
            }
        }
    }
    solve_dense(&mut ata, &mut atb, 4)?;
    let (a1, a2) = (atb[0], atb[1]);
    let disc = a1 * a1 + 4.0 * a2;
    if disc >= 0.0 {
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
    fn recovers_a_damped_sinusoid_on_a_ramp() {
        let (fn_hz, zeta) = (1.587_f64, 0.2_f64);
        let wn = 2.0 * std::f64::consts::PI * fn_hz;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let t: Vec<f64> = (0..=1000).map(|i| f64::from(i) * 1e-3).collect();
        let y: Vec<f64> =
            t.iter().map(|&ti| 126.0 + 3.0 * ti - 126.0 * (-zeta * wn * ti).exp() * (wd * ti).cos()).collect();
        let m = dominant_mode(&t, &y, 0.0, 1.0).unwrap();
        assert!((m.natural_hz - fn_hz).abs() < 1e-6 * fn_hz, "{m:?}");
        assert!((m.damping_ratio - zeta).abs() < 1e-6, "{m:?}");
        assert!((m.damped_hz - wd / (2.0 * std::f64::consts::PI)).abs() < 1e-6);
    }

    #[test]
    fn a_pure_exponential_has_no_mode() {
        let t: Vec<f64> = (0..=1000).map(|i| f64::from(i) * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&ti| 1.0 - (-ti / 0.1).exp()).collect();
        assert!(dominant_mode(&t, &y, 0.0, 1.0).is_none());
    }
}
