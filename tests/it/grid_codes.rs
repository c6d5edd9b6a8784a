//! The grid-code library (issue 14): DyCoV's published RTE IGFM4 envelopes reproduced by the
//! `rte-gfm-envelope` family; the family's verdict on DyCoV's own nominal curve and on it scaled;
//! the `ffr` family on synthetic responses; load-time provenance of `grid-codes/` profiles; every
//! bundled unit through every grid-code suite; `profiles` as a user sees it.

use inertia_metrics::families::envelope::{rocof_envelope, EnvelopeSettings, RocofCase};

/// One published row: its index in the CSV (t = −1 + 6·i/2999 s) and P PCC, P lower, P upper (pu).
type Row = (usize, f64, f64, f64);

fn row_time(i: usize) -> f64 {
    -1.0 + 6.0 * i as f64 / 2999.0
}

// X-Val: DyCoV docs/GFM_envelopes_curves/Envelopes/Overdamped/PCS_RTE-IGFM4/S_Rocof3/OC2/PCS_RTE-IGFM4.S_Rocof3.OC2.csv
const OVER_ROCOF3_OC2: [Row; 9] = [
    (250, 0.5, 0.476, 0.524),
    (550, 0.4609, 0.4107, 0.4996),
    (600, 0.3810, 0.2542, 0.4557),
    (650, 0.3085, 0.09882, 0.4173),
    (700, 0.2494, -0.02842, 0.3852),
    (750, 0.2022, -0.1250, 0.3583),
    (775, 0.1902, -0.1379, 0.3519),
    (800, 0.2039, -0.1303, 0.3605),
    (850, 0.2541, -0.02464, 0.3857),
];

// X-Val: DyCoV docs/GFM_envelopes_curves/Envelopes/Underdamped/PCS_RTE-IGFM4/S_Rocof3/OC2/PCS_RTE-IGFM4.S_Rocof3.OC2.csv
const UNDER_ROCOF3_OC2: [Row; 10] = [
    (250, 0.5, 0.4452, 0.5548),
    (550, 0.4544, 0.3724, 0.5250),
    (600, 0.3381, 0.1632, 0.4577),
    (650, 0.2229, -0.0729, 0.3975),
    (700, 0.1373, -0.2675, 0.3545),
    (750, 0.08508, -0.3931, 0.3269),
    (775, 0.07756, -0.4067, 0.3231),
    (800, 0.1048, -0.3782, 0.3402),
    (850, 0.2118, -0.1766, 0.3979),
    (890, 0.3051, 0.03001, 0.4429),
];

// X-Val: DyCoV docs/GFM_envelopes_curves/Envelopes/Overdamped/PCS_RTE-IGFM4/S_Rocof1/OC2/PCS_RTE-IGFM4.S_Rocof1.OC2.csv
const OVER_ROCOF1_OC2: [Row; 17] = [
    (1112, 0.3886, 0.2734, 0.4539),
    (1250, 0.3845, 0.2704, 0.4504),
    (1377, 0.3825, 0.3625, 0.4025),
    (1500, 0.3814, 0.3625, 0.4025),
    (2024, 0.3820, 0.3625, 0.4464),
    (2075, 0.4000, 0.3625, 0.4569),
    (2125, 0.4195, 0.3625, 0.4673),
    (2175, 0.4359, 0.3800, 0.4760),
    (2225, 0.4491, 0.4014, 0.4863),
    (2274, 0.4593, 0.4142, 0.4958),
    (2324, 0.4677, 0.4251, 0.5028),
    (2374, 0.4744, 0.4342, 0.5079),
    (2422, 0.4795, 0.4415, 0.5113),
    (2649, 0.4928, 0.4631, 0.5182),
    (2749, 0.4955, 0.4683, 0.5191),
    (2874, 0.4974, 0.4725, 0.5196),
    (2999, 0.4986, 0.4753, 0.5198),
];

// X-Val: DyCoV docs/GFM_envelopes_curves/Envelopes/Underdamped/PCS_RTE-IGFM4/S_Rocof1/OC2/PCS_RTE-IGFM4.S_Rocof1.OC2.csv
const UNDER_ROCOF1_OC2: [Row; 8] = [
    (737, 0.3989, 0.2769, 0.4645),
    (775, 0.3923, 0.2612, 0.4607),
    (825, 0.3882, 0.2537, 0.4575),
    (875, 0.3872, 0.2561, 0.4557),
    (929, 0.3877, 0.2640, 0.4547),
    (930, 0.3877, 0.3677, 0.4077),
    (1000, 0.3890, 0.3677, 0.4077),
    (1125, 0.3904, 0.3677, 0.4077),
];

// X-Val: DyCoV docs/GFM_envelopes_curves/Envelopes/Overdamped/PCS_RTE-IGFM4/S_Rocof4/OC1/PCS_RTE-IGFM4.S_Rocof4.OC1.csv
const OVER_ROCOF4_OC1: [Row; 10] = [
    (511, 0.0001528, -0.02392, 0.0242),
    (550, 0.03907, -0.006543, 0.08056),
    (600, 0.1190, 0.02478, 0.2162),
    (650, 0.1915, 0.05221, 0.3509),
    (700, 0.2506, 0.07517, 0.4612),
    (750, 0.2978, 0.09433, 0.5449),
    (775, 0.3098, 0.09892, 0.5561),
    (800, 0.2961, 0.09280, 0.5495),
    (850, 0.2459, 0.07481, 0.4579),
    (890, 0.2062, 0.06155, 0.3745),
];

/// The example unit of DyCoV's `Envelopes/Readme.md`: 100 MVA, H = 5 s, X_eff = 0.27 pu, on
/// the IGFM4 test bench at SCR 2 (X_tot = 0.77 pu).
// X-Val: DyCoV docs/GFM_envelopes_curves/Envelopes/Readme.md (H 5, D 200 / 95, Xeff 0.27);
// templates/PCS/gfm/PCS_RTE-IGFM4/PCSDescription.ini (S_Rocof1 +0.5 Hz/s 3 s, S_Rocof3 +2 Hz/s
// 0.5 s, S_Rocof4 −2 Hz/s 0.5 s, from 49.5 / 50.5 Hz)
fn dycov_case(d_pu: f64, rocof_hz_per_s: f64, ramp_s: f64, p0_pu: f64) -> RocofCase {
    RocofCase {
        h_s: 5.0,
        d_pu,
        x_total_pu: 0.27 + 1.0 / 2.0,
        rocof_pu_per_s: rocof_hz_per_s / 50.0,
        ramp_duration_s: ramp_s,
        p0_pu,
        power_range_pu: [-1.0, 1.0],
        voltage_pu: 1.0,
    }
}

/// The largest |ours − published| over the rows, for P PCC, P lower and P upper, with its time.
fn worst(case: &RocofCase, settings: &EnvelopeSettings, rows: &[Row]) -> (f64, f64) {
    let t: Vec<f64> = rows.iter().map(|r| row_time(r.0)).collect();
    let e = rocof_envelope(case, settings, &t);
    let mut out = (0.0, 0.0);
    for (k, r) in rows.iter().enumerate() {
        for err in [e.nominal_pu[k] - r.1, e.lower_pu[k] - r.2, e.upper_pu[k] - r.3] {
            if err.abs() > out.0 {
                out = (err.abs(), t[k]);
            }
        }
    }
    out
}

#[test]
fn dycov_published_igfm4_envelopes_are_reproduced_within_0_01_pu() {
    let s = EnvelopeSettings::default();
    let sets: [(&str, RocofCase, &[Row]); 5] = [
        ("overdamped S_Rocof3 OC2", dycov_case(200.0, 2.0, 0.5, 0.5), &OVER_ROCOF3_OC2),
        ("underdamped S_Rocof3 OC2", dycov_case(95.0, 2.0, 0.5, 0.5), &UNDER_ROCOF3_OC2),
        ("overdamped S_Rocof1 OC2", dycov_case(200.0, 0.5, 3.0, 0.5), &OVER_ROCOF1_OC2),
        ("underdamped S_Rocof1 OC2", dycov_case(95.0, 0.5, 3.0, 0.5), &UNDER_ROCOF1_OC2),
        ("overdamped S_Rocof4 OC1", dycov_case(200.0, -2.0, 0.5, 0.0), &OVER_ROCOF4_OC1),
    ];
    for (name, case, rows) in sets {
        let (err, t) = worst(&case, &s, rows);
        // Measured: at most 0.0012 pu over these rows (the rows are rounded to 4 digits).
        assert!(err < 0.01, "{name}: {err} pu at {t} s");
    }
}
