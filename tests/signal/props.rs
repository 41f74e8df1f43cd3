//! Property tests of the signal stage: linearity, a high-pass removes DC,
//! zero-phase output commutes with time reversal, cumtrapz is exact on
//! linear input, the spectral integrator is exact on a band-limited sine;
//! and the gain helpers against their analytic values.

use drumval::signal::butterworth::{butter, Band};
use drumval::signal::filter::{sosfilt, FiltFilt};
use drumval::signal::integrate::{cumtrapz, cumtrapz_t, integrate_spectral, trapezoid_gain};
use proptest::prelude::*;

fn signal(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn filtfilt_is_linear(order in 1usize..=8, fc in 0.2f64..20.0, a in -3.0f64..3.0, b in -3.0f64..3.0, seed in 0u64..1000) {
        let sos = butter(order, Band::Highpass(fc), 100.0).unwrap();
        let mut ff = FiltFilt::new(sos, None);
        let x = signal(seed, 600);
        let y = signal(seed + 1, 600);
        let mix: Vec<f64> = x.iter().zip(&y).map(|(p, q)| a * p + b * q).collect();
        let fx = ff.apply(&x).unwrap();
        let fy = ff.apply(&y).unwrap();
        let fm = ff.apply(&mix).unwrap();
        for i in 0..600 {
            prop_assert!((fm[i] - (a * fx[i] + b * fy[i])).abs() < 1e-9);
        }
    }

    #[test]
    fn highpass_removes_dc(order in 1usize..=6, fc in 0.5f64..10.0, dc in -100.0f64..100.0) {
        let sos = butter(order, Band::Highpass(fc), 100.0).unwrap();
        // Zero-phase from steady-state initial conditions: DC out exactly.
        let y = FiltFilt::new(sos.clone(), None).apply(&vec![dc; 400]).unwrap();
        prop_assert!(y.iter().all(|v| v.abs() < 1e-9 * dc.abs().max(1.0)));
        // Causal from rest: the step decays; gain at DC is zero.
        prop_assert!(sos.gain(0.0, 100.0) < 1e-12);
        let c = sosfilt(&sos, &vec![dc; 20000]);
        prop_assert!(c[19999].abs() < 1e-6 * dc.abs().max(1.0));
    }

    #[test]
    fn zero_phase_commutes_with_time_reversal(order in 1usize..=6, fc in 2.0f64..20.0, seed in 0u64..1000) {
        // Away from the ends (where the padding's transients live), the
        // zero-phase filter is a symmetric kernel and commutes with reversal.
        let sos = butter(order, Band::Lowpass(fc), 100.0).unwrap();
        let mut ff = FiltFilt::new(sos, None);
        let n = 4000;
        let x = signal(seed, n);
        let mut xr = x.clone();
        xr.reverse();
        let y = ff.apply(&x).unwrap();
        let mut yr = ff.apply(&xr).unwrap();
        yr.reverse();
        for i in 1500..2500 {
            prop_assert!((y[i] - yr[i]).abs() < 1e-10, "{} vs {}", y[i], yr[i]);
        }
    }

    #[test]
    fn cumtrapz_is_exact_on_linear_input(a in -10.0f64..10.0, b in -10.0f64..10.0, dt in 1e-3f64..1.0) {
        let n = 200;
        let x: Vec<f64> = (0..n).map(|i| a + b * i as f64 * dt).collect();
        let y = cumtrapz(&x, dt);
        let t: Vec<f64> = (0..n).map(|i| (i as f64 * dt).powf(1.1)).collect();
        let xt: Vec<f64> = t.iter().map(|t| a + b * t).collect();
        let yt = cumtrapz_t(&xt, &t);
        for i in 0..n {
            let ti = i as f64 * dt;
            prop_assert!((y[i] - (a * ti + 0.5 * b * ti * ti)).abs() < 1e-9 * (1.0 + y[i].abs()));
            let exact = a * t[i] + 0.5 * b * t[i] * t[i];
            prop_assert!((yt[i] - exact).abs() < 1e-9 * (1.0 + exact.abs()));
        }
    }

    #[test]
    fn spectral_integrator_is_exact_on_a_band_limited_sine(cycles in 3usize..60, amp in 0.1f64..10.0, phase in 0.0f64..std::f64::consts::TAU) {
        let (n, fs) = (1000usize, 100.0);
        let f = cycles as f64 * fs / n as f64;
        let w = 2.0 * std::f64::consts::PI * f;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let acc: Vec<f64> = t.iter().map(|t| amp * (w * t + phase).sin()).collect();
        let vel = integrate_spectral(&acc, fs, 0.1, 1, 0.0);
        let disp = integrate_spectral(&acc, fs, 0.1, 2, 0.0);
        for i in 0..n {
            prop_assert!((vel[i] + amp / w * (w * t[i] + phase).cos()).abs() < 1e-9 * amp / w);
            prop_assert!((disp[i] + amp / (w * w) * (w * t[i] + phase).sin()).abs() < 1e-9 * amp / (w * w));
        }
    }
}

#[test]
fn trapezoid_gain_matches_model_md() {
    // docs/model.md §7.4: 17.55 Hz at 100 Hz is 0.896 per integration, 0.80 after two.
    let g = trapezoid_gain(17.55, 100.0);
    assert!((g - 0.896).abs() < 1e-3, "{g}");
    assert!((g * g - 0.80).abs() < 5e-3, "{}", g * g);
    // And it is what the trapezoid actually does to a sinusoid.
    let (fs, f) = (100.0, 17.55);
    let w = 2.0 * std::f64::consts::PI * f;
    let x: Vec<f64> = (0..20000).map(|i| (w * i as f64 / fs).cos()).collect();
    let y = cumtrapz(&x, 1.0 / fs);
    let tail = &y[10000..];
    let amp = (tail.iter().cloned().fold(f64::MIN, f64::max)
        - tail.iter().cloned().fold(f64::MAX, f64::min))
        / 2.0;
    assert!((amp * w - g).abs() < 2e-3, "{} vs {g}", amp * w);
}

#[test]
fn highpass_gain_is_butterworth() {
    // |H(fc)| = 1/√2 at the cutoff for every order.
    for order in 1..=10 {
        let sos = butter(order, Band::Highpass(2.0), 200.0).unwrap();
        assert!(
            (sos.gain(2.0, 200.0) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12,
            "{order}"
        );
    }
}
