//! The signal chain against tests/data/reference (SciPy 1.17) and against
//! SciPy values embedded here for designs the reference files do not cover.
//! Tolerances: SOS coefficients 1e-12 absolute; filtered and integrated
//! signals 1e-9 of the signal's peak; Welch 1e-9 relative.

use crate::common;

use std::path::Path;

use drumval::signal::butterworth::{biquad_cascade, butter, Band, Sos};
use drumval::signal::filter::{sosfilt, sosfiltfilt};
use drumval::signal::integrate::{cumtrapz, Chain, ChainConfig, Method};
use drumval::signal::spectrum::welch;

struct Case {
    order: usize,
    cutoff: f64,
    fs: f64,
    sos: Vec<[f64; 6]>,
    cols: (Vec<String>, Vec<Vec<f64>>),
}

fn parse_header(path: &Path) -> (usize, f64, f64, Vec<[f64; 6]>) {
    let text = std::fs::read_to_string(path).unwrap();
    let first = text.lines().next().unwrap();
    let get = |key: &str| -> String {
        first
            .split_whitespace()
            .find_map(|w| w.strip_prefix(&format!("{key}=")).map(str::to_string))
            .unwrap_or_else(|| panic!("{key} in header"))
    };
    let order = get("order").parse().unwrap();
    let cutoff = get("cutoff_hz").parse().unwrap();
    let fs = get("fs_hz").parse().unwrap();
    let sos_line = text.lines().find(|l| l.starts_with("# sos (")).unwrap();
    let json = &sos_line[sos_line.find("[[").unwrap()..];
    let rows: Vec<Vec<f64>> = serde_json::from_str(json).unwrap();
    let sos = rows
        .iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
        .collect();
    (order, cutoff, fs, sos)
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let names = common::reference_filter_cases();
    for p in names {
        let (order, cutoff, fs, sos) = parse_header(&p);
        out.push(Case {
            order,
            cutoff,
            fs,
            sos,
            cols: common::read_csv(&p),
        });
    }
    out
}

fn assert_close(name: &str, got: &[f64], want: &[f64], tol: f64) {
    let d = common::max_abs_diff(got, want);
    println!("{name}: max |diff| {d:.3e} (tolerance {tol:.3e})");
    assert!(d <= tol, "{name}: max |diff| {d:e} > {tol:e}");
}

#[test]
fn butter_matches_the_reference_sos() {
    for c in cases() {
        let sos = butter(c.order, Band::Highpass(c.cutoff), c.fs).unwrap();
        assert_eq!(sos.sections.len(), c.sos.len());
        for (a, b) in sos.sections.iter().zip(&c.sos) {
            for j in 0..6 {
                assert!(
                    (a[j] - b[j]).abs() < 1e-12,
                    "order {} row {a:?} vs {b:?}",
                    c.order
                );
            }
        }
    }
}

#[test]
fn sosfiltfilt_sosfilt_cumtrapz_and_chain_match_the_reference() {
    for c in cases() {
        let (h, cols) = &c.cols;
        let x = common::col(h, cols, "x");
        let tol = 1e-9 * common::peak(x);
        let sos = Sos {
            sections: c.sos.clone(),
        };
        assert_close(
            "sosfiltfilt",
            &sosfiltfilt(&sos, x, None).unwrap(),
            common::col(h, cols, "sosfiltfilt"),
            tol,
        );
        assert_close(
            "sosfilt",
            &sosfilt(&sos, x),
            common::col(h, cols, "sosfilt"),
            tol,
        );
        let dt = 1.0 / c.fs;
        assert_close(
            "cumtrapz",
            &cumtrapz(x, dt),
            common::col(h, cols, "cumtrapz"),
            1e-9 * common::peak(common::col(h, cols, "cumtrapz")),
        );
        let cfg = ChainConfig {
            order: c.order,
            cutoff_hz: c.cutoff,
            zero_phase: true,
            method: Method::Trapezoid,
            taper: 0.0,
            padlen: None,
        };
        let out = Chain::new(cfg, c.fs).unwrap().run(x, 2).unwrap();
        let want = common::col(h, cols, "chain_displacement");
        // 1e-9 of the displacement's own peak (far stricter than of x's).
        assert_close(
            "chain_displacement",
            &out.displacement,
            want,
            1e-9 * common::peak(want),
        );
    }
}

#[test]
fn welch_matches_the_reference() {
    let dir = common::data("reference");
    let (h, cols) = common::read_csv(&dir.join("welch_input.csv"));
    let x = common::col(&h, &cols, "x");
    let (fh, fcols) = common::read_csv(&dir.join("welch_psd.csv"));
    let want_f = common::col(&fh, &fcols, "f_hz");
    let want = common::col(&fh, &fcols, "psd");
    let (f, psd) = welch(x, 256.0, 512, 256).unwrap();
    assert_eq!(f.len(), want.len());
    for k in 0..f.len() {
        assert!((f[k] - want_f[k]).abs() < 1e-12);
        let rel = (psd[k] - want[k]).abs() / want[k].abs().max(1e-300);
        assert!(
            rel < 1e-9,
            "bin {k}: {} vs {} (rel {rel:e})",
            psd[k],
            want[k]
        );
    }
}

/// `scipy.signal.butter(order, Wn, btype, fs=fs, output='sos')`, SciPy 1.17.1.
fn scipy_designs() -> Vec<(usize, Band, f64, Vec<[f64; 6]>)> {
    vec![
        (
            1,
            Band::Highpass(2.0),
            100.0,
            vec![[
                0.9408092961815945,
                -0.9408092961815945,
                0.0,
                1.0,
                -0.881618592363189,
                0.0,
            ]],
        ),
        (
            3,
            Band::Highpass(0.5),
            200.0,
            vec![
                [
                    0.9844146043678856,
                    -0.9844146043678856,
                    0.0,
                    1.0,
                    -0.9844141274160969,
                    0.0,
                ],
                [1.0, -2.0, 1.0, 1.0, -1.9841702689557368, 0.9844150813196745],
            ],
        ),
        (
            5,
            Band::Lowpass(10.0),
            200.0,
            vec![
                [
                    5.979578037000323e-05,
                    0.00011959156074000646,
                    5.979578037000323e-05,
                    1.0,
                    -0.726542528005361,
                    0.0,
                ],
                [1.0, 2.0, 1.0, 1.0, -1.521690426072246, 0.6000000000000001],
                [1.0, 1.0, 0.0, 1.0, -1.7363101655347295, 0.8256645486206606],
            ],
        ),
        (
            3,
            Band::Lowpass(40.0),
            100.0,
            vec![
                [
                    0.5276243825019432,
                    0.5276243825019432,
                    0.0,
                    1.0,
                    0.5095254494944288,
                    0.0,
                ],
                [1.0, 2.0, 1.0, 1.0, 1.2505164308487398, 0.5457233155094575],
            ],
        ),
        (
            2,
            Band::Bandpass(1.0, 20.0),
            200.0,
            vec![
                [
                    0.061869497462970414,
                    0.12373899492594083,
                    0.061869497462970414,
                    1.0,
                    -1.1954325155143637,
                    0.4505552336613235,
                ],
                [1.0, -2.0, 1.0, 1.0, -1.9559289715351784, 0.9569862817098911],
            ],
        ),
        (
            3,
            Band::Bandpass(0.5, 30.0),
            500.0,
            vec![
                [
                    0.004540501072216004,
                    0.009081002144432007,
                    0.004540501072216004,
                    1.0,
                    -1.580169256344879,
                    0.6975767476288172,
                ],
                [1.0, 0.0, -1.0, 1.0, -1.6821842422410298, 0.6842016931664603],
                [1.0, -2.0, 1.0, 1.0, -1.9938043469923385, 0.9938443299142052],
            ],
        ),
        (
            4,
            Band::Bandpass(5.0, 40.0),
            100.0,
            vec![
                [
                    0.27541328807230425,
                    0.5508265761446085,
                    0.27541328807230425,
                    1.0,
                    0.9848845416542327,
                    0.2716609417678652,
                ],
                [1.0, -2.0, 1.0, 1.0, -1.442226855307611, 0.532042622294325],
                [1.0, 2.0, 1.0, 1.0, 1.3327461278002666, 0.6564753232965039],
                [1.0, -2.0, 1.0, 1.0, -1.7125873150952529, 0.8030566967609962],
            ],
        ),
        (
            10,
            Band::Highpass(0.3),
            100.0,
            vec![
                [
                    0.941530419826404,
                    -1.883060839652808,
                    0.941530419826404,
                    1.0,
                    -1.9630989014961127,
                    0.963447703306011,
                ],
                [1.0, -2.0, 1.0, 1.0, -1.9666171732031148, 0.9669666001366573],
                [1.0, -2.0, 1.0, 1.0, -1.9733442497812987, 0.9736948719763148],
                [1.0, -2.0, 1.0, 1.0, -1.9826788965302427, 0.9830311772976711],
                [1.0, -2.0, 1.0, 1.0, -1.9937659948425481, 0.9941202455565518],
            ],
        ),
        (
            7,
            Band::Lowpass(45.0),
            100.0,
            vec![
                [
                    0.4918060582998078,
                    0.4918060582998078,
                    0.0,
                    1.0,
                    0.7265425280053609,
                    0.0,
                ],
                [1.0, 2.0, 1.0, 1.0, 1.4878685649588583, 0.56443759068584],
                [1.0, 2.0, 1.0, 1.0, 1.5948373949135584, 0.6769112745541739],
                [1.0, 2.0, 1.0, 1.0, 1.779733652057257, 0.8713227043438179],
            ],
        ),
    ]
}

#[test]
fn butter_matches_scipy_for_lowpass_bandpass_and_odd_orders() {
    for (order, band, fs, want) in scipy_designs() {
        let sos = butter(order, band, fs).unwrap();
        assert_eq!(sos.sections.len(), want.len(), "{order} {band:?}");
        for (a, b) in sos.sections.iter().zip(&want) {
            for j in 0..6 {
                assert!(
                    (a[j] - b[j]).abs() < 1e-12,
                    "{order} {band:?}: {a:?} vs {b:?}"
                );
            }
        }
    }
}

#[test]
fn biquad_cascade_equals_butter() {
    for order in 1..=10 {
        for (band, fs) in [
            (Band::Highpass(0.5), 100.0),
            (Band::Lowpass(12.0), 200.0),
            (Band::Highpass(3.0), 500.0),
        ] {
            let a = butter(order, band, fs).unwrap();
            let b = biquad_cascade(order, band, fs).unwrap();
            // Same transfer function everywhere on the unit circle.
            for f in [0.01, 0.3, 0.5, 1.0, 3.0, 10.0, 12.0, 30.0, 49.0] {
                let (ha, hb) = (a.response(f, fs), b.response(f, fs));
                assert!(
                    (ha - hb).norm() <= 1e-12 * ha.norm().max(1e-3),
                    "{order} {band:?} {f}: {ha} vs {hb}"
                );
            }
            // Even orders: the same rows as SciPy.
            if order % 2 == 0 {
                for (ra, rb) in a.sections.iter().zip(&b.sections) {
                    for j in 0..6 {
                        assert!(
                            (ra[j] - rb[j]).abs() < 1e-12,
                            "{order} {band:?}: {ra:?} vs {rb:?}"
                        );
                    }
                }
            }
        }
    }
}
