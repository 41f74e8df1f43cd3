//! `drumval integrate` and `drumval filter` on the reference cases reproduce
//! SciPy's chain displacement and zero-phase filter output to 1e-9 of peak.

use crate::common;

fn header_params(path: &std::path::Path) -> (String, String, String) {
    let first = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    let get = |k: &str| {
        first
            .split_whitespace()
            .find_map(|w| w.strip_prefix(&format!("{k}=")).map(str::to_string))
            .unwrap()
    };
    (get("order"), get("cutoff_hz"), get("fs_hz"))
}

#[test]
fn integrate_reproduces_chain_displacement() {
    let tmp = std::env::temp_dir().join(format!("drumval-int-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    for case in common::reference_filter_cases() {
        let (order, fc, fs) = header_params(&case);
        let out = tmp.join("out.csv");
        let (code, _, err) = common::drumval(&[
            "integrate",
            case.to_str().unwrap(),
            "--column",
            "x",
            "--highpass",
            &fc,
            "--order",
            &order,
            "--fs",
            &fs,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let (h, c) = common::read_csv(&out);
        assert_eq!(h, ["t", "input", "velocity", "displacement"]);
        let (rh, rc) = common::read_csv(&case);
        let want = common::col(&rh, &rc, "chain_displacement");
        let d = common::max_abs_diff(common::col(&h, &c, "displacement"), want);
        assert!(d <= 1e-9 * common::peak(want), "{}: {d:e}", case.display());
        // Without --fs the rate comes from the t column.
        let (code, _, err) = common::drumval(&[
            "integrate",
            case.to_str().unwrap(),
            "--column",
            "x",
            "--highpass",
            &fc,
            "--order",
            &order,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let (h, c) = common::read_csv(&out);
        let d = common::max_abs_diff(common::col(&h, &c, "displacement"), want);
        assert!(
            d <= 1e-9 * common::peak(want),
            "{} (t column): {d:e}",
            case.display()
        );
    }
    std::fs::remove_dir_all(&tmp).ok();
}

#[test]
fn filter_reproduces_sosfiltfilt_and_sosfilt() {
    let tmp = std::env::temp_dir().join(format!("drumval-filt-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    for case in common::reference_filter_cases() {
        let (order, fc, fs) = header_params(&case);
        let (rh, rc) = common::read_csv(&case);
        let x = common::col(&rh, &rc, "x");
        for (flag, col) in [(None, "sosfiltfilt"), (Some("--causal"), "sosfilt")] {
            let out = tmp.join("f.csv");
            let mut args = vec![
                "filter",
                case.to_str().unwrap(),
                "--column",
                "x",
                "--highpass",
                &fc,
                "--order",
                &order,
                "--fs",
                &fs,
                "--out",
                out.to_str().unwrap(),
            ];
            args.extend(flag);
            let (code, _, err) = common::drumval(&args);
            assert_eq!(code, 0, "{err}");
            let (h, c) = common::read_csv(&out);
            assert_eq!(h, ["t", "filtered"]);
            let d =
                common::max_abs_diff(common::col(&h, &c, "filtered"), common::col(&rh, &rc, col));
            assert!(d <= 1e-9 * common::peak(x), "{col}: {d:e}");
        }
    }
    std::fs::remove_dir_all(&tmp).ok();
}

#[test]
fn integrate_velocity_only_and_bad_options() {
    let case = common::fixture("good/plxdaq_command_words.csv");
    let out = std::env::temp_dir().join(format!("drumval-v-{}.csv", std::process::id()));
    let (code, _, err) = common::drumval(&[
        "integrate",
        case.to_str().unwrap(),
        "--column",
        "AcX",
        "--highpass",
        "1",
        "--order",
        "2",
        "--times",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (h, _) = common::read_csv(&out);
    assert_eq!(h, ["t", "input", "velocity"]);
    std::fs::remove_file(&out).ok();
    // An impossible filter is a clear error with exit code 2, and no output.
    let (code, _, err) = common::drumval(&[
        "integrate",
        case.to_str().unwrap(),
        "--column",
        "AcX",
        "--highpass",
        "150",
        "--order",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("cutoff 150 Hz at fs 200"), "{err}");
    assert!(!out.exists());
    let (code, _, err) = common::drumval(&[
        "filter",
        case.to_str().unwrap(),
        "--column",
        "Nope",
        "--lowpass",
        "5",
        "--order",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no column 'Nope'; expected one of: AcX"),
        "{err}"
    );
    let (code, _, err) = common::drumval(&[
        "filter",
        case.to_str().unwrap(),
        "--column",
        "AcX",
        "--lowpass",
        "5",
        "--order",
        "12",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("invalid value '12' for '--order <ORDER>': 12 is not in 1..=10"),
        "{err}"
    );
    // A taper past 1 is refused, not clamped to a Hann window.
    let (code, _, err) = common::drumval(&[
        "integrate",
        case.to_str().unwrap(),
        "--column",
        "AcX",
        "--highpass",
        "1",
        "--order",
        "2",
        "--method",
        "spectral",
        "--taper",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("invalid value '2' for '--taper <TAPER>': '2' is not a fraction from 0 to 1"),
        "{err}"
    );
    assert!(!out.exists());
}
