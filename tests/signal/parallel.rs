//! The public filters and integrals on signals long enough to take the
//! parallel path (4·2^16 samples or more: block-parallel sweeps and the
//! chunked cumtrapz), against the plain serial recursions written out here.
//! Only the public API is used; the sweeps themselves (both directions, in
//! place and copied, their final states, the chunk counts of the lengths
//! used here) are tested inside src/signal/sweep.rs.
//!
//! Tolerance: 1e-12 of the output's peak (1e-11 for the whole chain, whose
//! integrals are summed in blocks). The two differ only by the
//! rounding of the superposed zero-input responses (measured ~1e-15).

use drumval::signal::{
    butter, cumtrapz, sosfilt, sosfilt_zi, sosfiltfilt, Band, Chain, ChainConfig, FiltFilt, Sos,
};

fn signal(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|i| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
            let t = i as f64 / 200.0;
            (2.0 * std::f64::consts::PI * 17.55 * t).sin() + 0.4 + 3e-5 * t + noise
        })
        .collect()
}

/// The textbook recursion, one sample at a time, in either direction.
fn serial(sos: &Sos, x: &[f64], zi: &mut [[f64; 2]], backward: bool) -> Vec<f64> {
    let n = x.len();
    let mut y = vec![0.0; n];
    for k in 0..n {
        let i = if backward { n - 1 - k } else { k };
        let mut u = x[i];
        for (q, s) in sos.sections.iter().zip(zi.iter_mut()) {
            let v = q[0] * u + s[0];
            s[0] = q[1] * u - q[4] * v + s[1];
            s[1] = q[2] * u - q[5] * v;
            u = v;
        }
        y[i] = u;
    }
    y
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / peak
}

fn designs() -> Vec<(String, Sos)> {
    let mut v = Vec::new();
    for order in 1..=10 {
        v.push((
            format!("hp{order}"),
            butter(order, Band::Highpass(4.0), 200.0).unwrap(),
        ));
    }
    v.push(("lp3".into(), butter(3, Band::Lowpass(20.0), 200.0).unwrap()));
    v.push((
        "bp4".into(),
        butter(4, Band::Bandpass(2.0, 30.0), 200.0).unwrap(),
    ));
    // A pole so slow that its response outlives a chunk: swept serially.
    v.push((
        "hp4-slow".into(),
        butter(4, Band::Highpass(0.0005), 200.0).unwrap(),
    ));
    v
}

/// `sosfilt` (forward, from rest) and `sosfiltfilt` (forward and backward,
/// each from the steady state `zi` scaled by the padded signal's end) for
/// every design; all but the slow pole are swept in parallel chunks.
#[test]
fn parallel_sweeps_equal_the_serial_recursion() {
    let n = (1 << 20) + 12_345;
    let x = signal(n, 7);
    for (name, sos) in designs() {
        let mut zeros = vec![[0.0; 2]; sos.n_sections()];
        let want = serial(&sos, &x, &mut zeros, false);
        let got = sosfilt(&sos, &x);
        let e = max_rel(&got, &want);
        println!("{name} sosfilt: {e:.1e} of peak");
        assert!(e < 1e-12, "{name} sosfilt: {e:e} of peak");

        let want = serial_filtfilt(&sos, &x);
        let got = sosfiltfilt(&sos, &x, None).unwrap();
        let e = max_rel(&got, &want);
        println!("{name} sosfiltfilt: {e:.1e} of peak");
        assert!(e < 1e-12, "{name} sosfiltfilt: {e:e} of peak");
    }
}

#[test]
fn long_sosfilt_and_filtfilt_match_the_serial_forms() {
    // 16 parallel chunks (held in src/signal/sweep.rs).
    let n = 3 * (1 << 19) + 1;
    let x = signal(n, 11);
    let sos = butter(6, Band::Highpass(2.0), 200.0).unwrap();
    let y = sosfilt(&sos, &x);
    let want = serial(&sos, &x, &mut [[0.0; 2]; 3], false);
    assert!(max_rel(&y, &want) < 1e-12);

    let want = serial_filtfilt(&sos, &x);
    let mut ff = FiltFilt::new(sos, None);
    let got = ff.apply(&x).unwrap();
    let e = max_rel(&got, &want);
    println!("filtfilt: {e:.1e} of peak");
    assert!(e < 1e-12, "filtfilt {e:e} of peak");
    // Planned once, run again into a caller's buffer: the same numbers.
    let mut again = vec![0.0; n];
    ff.apply_into(&x, &mut again).unwrap();
    assert_eq!(again, got);
}

/// sosfiltfilt written out serially: odd pad, zi·x_ext[0], reverse.
fn serial_filtfilt(sos: &Sos, x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let pl = sos.default_padlen();
    let mut ext: Vec<f64> = (0..pl).map(|i| 2.0 * x[0] - x[pl - i]).collect();
    ext.extend_from_slice(x);
    ext.extend((0..pl).map(|i| 2.0 * x[n - 1] - x[n - 2 - i]));
    let zi = sosfilt_zi(sos);
    let scaled = |v: f64| zi.iter().map(|[a, b]| [a * v, b * v]).collect::<Vec<_>>();
    let f = serial(sos, &ext, &mut scaled(ext[0]), false);
    let b = serial(sos, &f, &mut scaled(f[f.len() - 1]), true);
    b[pl..pl + n].to_vec()
}

fn running_cumtrapz(x: &[f64], dx: f64) -> Vec<f64> {
    let mut acc = 0.0;
    let mut y = vec![0.0; x.len()];
    for i in 1..x.len() {
        acc += (x[i] + x[i - 1]) * 0.5 * dx;
        y[i] = acc;
    }
    y
}

/// The chain filters each integral as it is summed (never written out);
/// it must equal the chain built from the serial pieces.
#[test]
fn long_chain_equals_the_serial_chain() {
    // 16 parallel chunks (held in src/signal/sweep.rs).
    let n = 5 * (1 << 18) + 77;
    let fs = 200.0;
    let x = signal(n, 3);
    let sos = butter(6, Band::Highpass(2.0), fs).unwrap();
    let a = serial_filtfilt(&sos, &x);
    let v = serial_filtfilt(&sos, &running_cumtrapz(&a, 1.0 / fs));
    let d = serial_filtfilt(&sos, &running_cumtrapz(&v, 1.0 / fs));
    let cfg = ChainConfig {
        order: 6,
        cutoff_hz: 2.0,
        ..Default::default()
    };
    let mut chain = Chain::new(cfg, fs).unwrap();
    let mut out = chain.run(&x, 2).unwrap();
    let (ev, ed) = (max_rel(&out.velocity, &v), max_rel(&out.displacement, &d));
    println!("chain: velocity {ev:.1e}, displacement {ed:.1e} of peak");
    assert!(
        ev < 1e-11 && ed < 1e-11,
        "velocity {ev:e}, displacement {ed:e}"
    );
    // Run again into the same vectors: the same numbers.
    let first = out.displacement.clone();
    chain.run_into(&x, 2, &mut out).unwrap();
    assert_eq!(out.displacement, first);
    // Velocity only.
    chain.run_into(&x, 1, &mut out).unwrap();
    assert!(out.displacement.is_empty());
    assert!(max_rel(&out.velocity, &v) < 1e-11);
}

#[test]
fn chunked_cumtrapz_equals_the_running_sum() {
    let n = (1 << 21) + 3;
    let x = signal(n, 5);
    let got = cumtrapz(&x, 0.005);
    let want = running_cumtrapz(&x, 0.005);
    assert_eq!(got[0], 0.0);
    let e = max_rel(&got, &want);
    println!("cumtrapz: {e:.1e} of peak");
    assert!(e < 1e-13, "cumtrapz {e:e} of peak");
}
