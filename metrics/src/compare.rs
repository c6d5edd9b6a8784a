//! One case set against a reference case on the same event: the ratio of their mean ΔP and how
//! far apart their frequency traces run (the paper's islanded question: does the variable-speed
//! unit with K_d = τ_m hold the frequency as a synchronous machine would?).

use crate::numeric::{finite, sample_range, Interpolator};
use crate::scorecard::CaseScore;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ReferenceComparison {
    pub profile: String,
    /// Case id of the reference (the synchronous machine).
    pub reference: String,
    pub case: String,
    /// Mean ΔP of the case over the first window / that of the reference.
    pub mean_dp_ratio: Option<f64>,
    /// Largest |f_case − f_reference| from the first window's start to the end of the shorter trace.
    pub frequency_max_difference_hz: Option<f64>,
    /// RMS of the same difference.
    pub frequency_rms_difference_hz: Option<f64>,
}

/// Compares `case` with `reference`, both scored on the same profile, from each one's times and
/// frequencies (the times increasing; a longer column is read as long as the other).
pub fn compare(reference: (&CaseScore, &[f64], &[f64]), case: (&CaseScore, &[f64], &[f64])) -> ReferenceComparison {
    let (rs, rt, rf) = reference;
    let (cs, ct, cf) = case;
    let (rn, cn) = (rt.len().min(rf.len()), ct.len().min(cf.len()));
    let (rt, rf, ct, cf) = (&rt[..rn], &rf[..rn], &ct[..cn], &cf[..cn]);
    let mean = |c: &CaseScore| c.windows.first().and_then(|w| w.mean_dp_mw);
    let ratio = match (mean(cs), mean(rs)) {
        (Some(a), Some(b)) if b.abs() > 0.0 => finite(a / b + 0.0),
        _ => None,
    };
    let (mut max, mut sum, mut n) = (None::<f64>, 0.0, 0usize);
    if let (Some(w), Some(&c_end), Some(&r_end)) = (cs.windows.first(), ct.last(), rt.last()) {
        let end = c_end.min(r_end);
        let mut reference = Interpolator::new(rt, rf);
        for i in sample_range(ct, w.start_s, end, true) {
            let d = (cf[i] - reference.at(ct[i])).abs();
            max = Some(max.map_or(d, |m| m.max(d)));
            sum += d * d;
            n += 1;
        }
    }
    ReferenceComparison {
        profile: cs.profile.clone(),
        reference: rs.id.clone(),
        case: cs.id.clone(),
        mean_dp_ratio: ratio,
        frequency_max_difference_hz: max.and_then(finite),
        frequency_rms_difference_hz: if n > 0 { finite((sum / n as f64).sqrt()) } else { None },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scorecard::WindowScore;
    use crate::window::{Window, WindowKind};

    fn case(id: &str, mean: f64) -> CaseScore {
        let mut w = WindowScore::empty(&Window { kind: WindowKind::LoadStep, start_s: 1.0, end_s: 2.0 });
        w.mean_dp_mw = Some(mean);
        CaseScore {
            id: id.into(),
            unit: id.into(),
            profile: "p".into(),
            pass: true,
            windows: vec![w],
            not_scored: vec![],
            verdicts: vec![],
            pre_event: None,
            flags: crate::flags::CaseFlags::default(),
            data_quality: None,
            notes: Vec::new(),
            family: None,
        }
    }

    #[test]
    fn ratio_and_frequency_difference() {
        let t: Vec<f64> = (0..=300).map(|i| f64::from(i) * 0.01).collect();
        let fa: Vec<f64> = t.iter().map(|&x| if x < 1.0 { 50.0 } else { 50.0 - (x - 1.0) }).collect();
        let fb: Vec<f64> = fa.iter().zip(&t).map(|(f, &x)| if x < 1.0 { *f } else { f + 0.01 }).collect();
        let c = compare((&case("sm", 68.0), &t, &fa), (&case("dfim", 63.0), &t, &fb));
        assert!((c.mean_dp_ratio.unwrap() - 63.0 / 68.0).abs() < 1e-12);
        assert!((c.frequency_max_difference_hz.unwrap() - 0.01).abs() < 1e-12);
        assert!((c.frequency_rms_difference_hz.unwrap() - 0.01).abs() < 1e-12);
        assert_eq!((c.reference.as_str(), c.case.as_str()), ("sm", "dfim"));
    }
}
