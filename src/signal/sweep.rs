//! Block-parallel sweeps of a second-order-section cascade: the `sosfilt`
//! recursion of [`super::filter`], exact to rounding, over long signals in
//! chunks that run side by side.
//!
//! The cascade of `N` sections is a linear system with a `2·N` state `s`.
//! By superposition, its output over a chunk that starts in state `T` is
//! the output from the zero state plus the zero-input response from `T`:
//!
//! ```text
//! y[k] = y₀[k] + zir_T[k],    s_end = s₀_end + zir_T_end
//! ```
//!
//! So the chunks are filtered from the zero state at the same time (four
//! chunks in the lanes of one loop, groups of four on the rayon pool), and
//! then, in order, each chunk gets the zero-input response from the true
//! state at its start, which is the true state at the end of the chunk
//! before it. For a stable filter the response decays geometrically (by the
//! largest pole radius per sample), so it is run only until the state has
//! fallen below 2⁻⁷⁰ of where it started, and for the rest of the chunk it
//! is below the rounding of the output. A filter whose slowest pole would not
//! decay well within a chunk is swept serially instead.
//!
//! The chunk layout depends only on the signal length (never on the thread
//! count), so the output is the same on every machine with the same
//! floating point. What a sweep runs over (the signal, its direction, the
//! transform before the filter) is in `stream.rs`.

use rayon::prelude::*;

use super::butterworth::Sos;
use super::stream::{Dir, Identity, Pre, Stream};

/// Chunks run four to a loop.
const LANES: usize = 4;
/// The shortest chunk worth running in parallel.
const MIN_CHUNK: usize = 1 << 16;
/// At most this many groups of [`LANES`] chunks; fixed so that the layout
/// does not depend on the thread count.
const MAX_GROUPS: usize = 4;
/// The zero-input response is followed until its state is this fraction of
/// its start (2⁻⁷⁰ ≈ 8.5e-22).
const DECAY: f64 = 8.470329472543003e-22;

/// Run the cascade over `io` in direction `dir` from the state `zi` (one
/// `[s0, s1]` per section, sections normalised to `a0 = 1`), leaving the
/// final state in `zi`. Equal to the serial recursion to rounding.
pub fn sweep<S: Stream>(sos: &Sos, io: S, zi: &mut [[f64; 2]], dir: Dir) {
    sweep_with(sos, io, zi, dir, &|_| Identity);
}

/// [`sweep`] of the samples transformed by a [`Pre`]: `pre_at(i)` gives its
/// state before sample `i` (for any `i` at which a chunk may start). A
/// stateful `Pre` is only meaningful forward.
pub fn sweep_with<S: Stream, P: Pre>(
    sos: &Sos,
    io: S,
    zi: &mut [[f64; 2]],
    dir: Dir,
    pre_at: &(dyn Fn(usize) -> P + Sync),
) {
    assert_eq!(zi.len(), sos.sections.len(), "one state per section");
    match sos.sections.len() {
        0 => copy_through(io, pre_at(0), dir),
        1 => sweep_n::<1, S, P>(sos, io, zi, dir, pre_at),
        2 => sweep_n::<2, S, P>(sos, io, zi, dir, pre_at),
        3 => sweep_n::<3, S, P>(sos, io, zi, dir, pre_at),
        4 => sweep_n::<4, S, P>(sos, io, zi, dir, pre_at),
        5 => sweep_n::<5, S, P>(sos, io, zi, dir, pre_at),
        _ => serial_dyn(sos, io, zi, dir, pre_at(0)),
    }
}

fn copy_through<S: Stream, P: Pre>(mut io: S, mut pre: P, dir: Dir) {
    let n = io.len();
    for k in 0..n {
        let i = match dir {
            Dir::Forward => k,
            Dir::Backward => n - 1 - k,
        };
        let v = pre.apply(io.read(i));
        io.write(i, v);
    }
}

type Coefs<const N: usize> = [[f64; 5]; N];

fn coefs<const N: usize>(sos: &Sos) -> Coefs<N> {
    let mut c = [[0.0; 5]; N];
    for (cj, q) in c.iter_mut().zip(&sos.sections) {
        *cj = [q[0], q[1], q[2], q[4], q[5]];
    }
    c
}

/// Samples the zero-input response needs to decay by [`DECAY`], from the
/// largest pole radius (`None` if a pole is on or outside the unit circle).
fn decay_length(sos: &Sos) -> Option<usize> {
    let mut r_max: f64 = 0.0;
    for s in &sos.sections {
        let (a1, a2) = (s[4], s[5]);
        let disc = a1 * a1 - 4.0 * a2;
        let r = if disc < 0.0 {
            a2.sqrt()
        } else {
            let q = disc.sqrt();
            ((-a1 + q) / 2.0).abs().max(((-a1 - q) / 2.0).abs())
        };
        r_max = r_max.max(r);
    }
    if r_max.is_nan() || r_max >= 1.0 {
        return None;
    }
    if r_max == 0.0 {
        return Some(2);
    }
    // A double pole's response carries a factor k; allow for it with 2x.
    let k = 2.0 * DECAY.ln() / r_max.ln();
    (k.is_finite() && k < 1e15).then(|| k.ceil() as usize + 64)
}

/// How many chunks a sweep of `n` samples through `sos` runs in parallel
/// (0: serially). Chunks come in groups of four, at least 2^16 samples
/// each, at most 16; a filter whose zero-input response needs more than an
/// eighth of a chunk to decay (or is not stable) runs serially.
pub fn parallel_chunks(sos: &Sos, n: usize) -> usize {
    let groups = (n / (LANES * MIN_CHUNK)).min(MAX_GROUPS);
    let fits = |d: usize| d.saturating_mul(8) < n / (groups.max(1) * LANES);
    if groups > 0 && decay_length(sos).is_some_and(fits) {
        groups * LANES
    } else {
        0
    }
}

/// [`sweep_with`] for a cascade of `N` sections: serially, or in the
/// chunks of [`parallel_chunks`] with the zero-input correction.
fn sweep_n<const N: usize, S: Stream, P: Pre>(
    sos: &Sos,
    io: S,
    zi: &mut [[f64; 2]],
    dir: Dir,
    pre_at: &(dyn Fn(usize) -> P + Sync),
) {
    let c = coefs::<N>(sos);
    let mut state = [[0.0; 2]; N];
    state.copy_from_slice(zi);
    let n = io.len();
    let k_chunks = parallel_chunks(sos, n);
    if k_chunks == 0 {
        let start = if dir == Dir::Forward {
            0
        } else {
            n.saturating_sub(1)
        };
        serial::<N, S, P>(&c, io, &mut state, dir, pre_at(start));
        zi.copy_from_slice(&state);
        return;
    }
    let m = n / k_chunks;
    let layout = Layout {
        dir,
        n,
        head: n - k_chunks * m,
        m,
        chunks: k_chunks,
    };
    let mut it = layout.split(io).into_iter();
    let head_io = it.next().expect("head piece");
    let mut chunks: Vec<S> = it.collect();
    serial::<N, S, P>(&c, head_io, &mut state, dir, pre_at(layout.first_index(0)));
    let ends = zero_state_sweeps::<N, S, P>(&c, &mut chunks, state, &layout, pre_at);
    let truth = correct_chunks::<N, S>(&c, &mut chunks, &ends, dir);
    zi.copy_from_slice(&truth);
}

/// How a parallel sweep cuts `n` samples: a head of `head` samples swept
/// first, then `chunks` chunks of `m`, all in sweep order.
#[derive(Clone, Copy)]
struct Layout {
    dir: Dir,
    n: usize,
    head: usize,
    m: usize,
    chunks: usize,
}

impl Layout {
    /// The pieces in processing order: the head, then chunk 0, 1, ...
    #[inline(always)]
    fn split<S: Stream>(&self, io: S) -> Vec<S> {
        let (n, head, m) = (self.n, self.head, self.m);
        let mut pieces: Vec<S> = Vec::with_capacity(self.chunks + 1);
        match self.dir {
            Dir::Forward => {
                let (h, mut r) = io.split_at(head);
                pieces.push(h);
                for _ in 0..self.chunks - 1 {
                    let (a, b) = r.split_at(m);
                    pieces.push(a);
                    r = b;
                }
                pieces.push(r);
            }
            Dir::Backward => {
                let (mut r, h) = io.split_at(n - head);
                pieces.push(h);
                for _ in 0..self.chunks - 1 {
                    let at = r.len() - m;
                    let (a, b) = r.split_at(at);
                    pieces.push(b);
                    r = a;
                }
                pieces.push(r);
            }
        }
        pieces
    }

    /// The first sample (in sweep order) of piece p (0 = the head).
    #[inline(always)]
    fn first_index(&self, p: usize) -> usize {
        let (n, head, m) = (self.n, self.head, self.m);
        match self.dir {
            Dir::Forward => {
                if p == 0 {
                    0
                } else {
                    head + (p - 1) * m
                }
            }
            Dir::Backward => {
                if p == 0 {
                    n - 1
                } else {
                    n - head - (p - 1) * m - 1
                }
            }
        }
    }
}

/// The chunks swept from the zero state, side by side; returns each
/// chunk's end state.
#[inline(always)]
fn zero_state_sweeps<const N: usize, S: Stream, P: Pre>(
    c: &Coefs<N>,
    chunks: &mut [S],
    start0: [[f64; 2]; N],
    layout: &Layout,
    pre_at: &(dyn Fn(usize) -> P + Sync),
) -> Vec<[[f64; 2]; N]> {
    // Zero-state sweeps, four chunks per loop; chunk 0 starts from the true
    // state, so its end state is already exact.
    let mut ends = vec![[[0.0; 2]; N]; layout.chunks];
    chunks
        .par_chunks_mut(LANES)
        .zip(ends.par_chunks_mut(LANES))
        .enumerate()
        .for_each(|(g, (ios, ends))| {
            let mut st = [[[0.0; LANES]; 2]; N];
            if g == 0 {
                for j in 0..N {
                    st[j][0][0] = start0[j][0];
                    st[j][1][0] = start0[j][1];
                }
            }
            let pre: [P; LANES] =
                std::array::from_fn(|l| pre_at(layout.first_index(1 + g * LANES + l)));
            lanes::<N, S, P>(c, ios, &mut st, layout.m, layout.dir, pre);
            for (l, e) in ends.iter_mut().enumerate() {
                for j in 0..N {
                    e[j] = [st[j][0][l], st[j][1][l]];
                }
            }
        });
    ends
}

/// Each chunk after the first corrected by its zero-input response from
/// its true start, in order; returns the true state at the end.
#[inline(always)]
fn correct_chunks<const N: usize, S: Stream>(
    c: &Coefs<N>,
    chunks: &mut [S],
    ends: &[[[f64; 2]; N]],
    dir: Dir,
) -> [[f64; 2]; N] {
    // In order: add each chunk's zero-input response from its true start.
    let mut truth = ends[0];
    for (chunk, end) in chunks.iter_mut().zip(ends).skip(1) {
        let residual = add_zero_input::<N>(c, chunk.out(), truth, dir);
        for j in 0..N {
            truth[j] = [end[j][0] + residual[j][0], end[j][1] + residual[j][1]];
        }
    }
    truth
}

/// One section step of the transposed direct form II.
#[inline(always)]
fn step(c: &[f64; 5], s: &mut [f64; 2], u: f64) -> f64 {
    let [b0, b1, b2, a1, a2] = *c;
    let y = b0 * u + s[0];
    s[0] = b1 * u - a1 * y + s[1];
    s[1] = b2 * u - a2 * y;
    y
}

/// The serial recursion, sample-major through the sections.
fn serial<const N: usize, S: Stream, P: Pre>(
    c: &Coefs<N>,
    mut io: S,
    s: &mut [[f64; 2]; N],
    dir: Dir,
    mut pre: P,
) {
    let n = io.len();
    for k in 0..n {
        let i = match dir {
            Dir::Forward => k,
            Dir::Backward => n - 1 - k,
        };
        let mut u = pre.apply(io.read(i));
        for j in 0..N {
            u = step(&c[j], &mut s[j], u);
        }
        io.write(i, u);
    }
}

fn serial_dyn<S: Stream, P: Pre>(sos: &Sos, mut io: S, zi: &mut [[f64; 2]], dir: Dir, mut pre: P) {
    let n = io.len();
    let c: Vec<[f64; 5]> = sos
        .sections
        .iter()
        .map(|q| [q[0], q[1], q[2], q[4], q[5]])
        .collect();
    for k in 0..n {
        let i = match dir {
            Dir::Forward => k,
            Dir::Backward => n - 1 - k,
        };
        let mut u = pre.apply(io.read(i));
        for (cj, s) in c.iter().zip(zi.iter_mut()) {
            u = step(cj, s, u);
        }
        io.write(i, u);
    }
}

/// Four equal chunks of length `m` in the lanes of one loop; the state is
/// laid out lane-minor so that each step is one vector operation. On x86-64
/// with AVX2 and FMA (detected at run time) the loop is compiled for them,
/// which halves its cost; elsewhere it is the same loop in SSE2.
fn lanes<const N: usize, S: Stream, P: Pre>(
    c: &Coefs<N>,
    ios: &mut [S],
    s: &mut [[[f64; LANES]; 2]; N],
    m: usize,
    dir: Dir,
    pre: [P; LANES],
) {
    let ios: &mut [S; LANES] = ios.try_into().expect("a full group of chunks");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has been checked for both features just above.
        unsafe { lanes_avx2_fma::<N, S, P>(c, ios, s, m, dir, pre) };
        return;
    }
    lanes_body::<N, S, P, false>(c, ios, s, m, dir, pre);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn lanes_avx2_fma<const N: usize, S: Stream, P: Pre>(
    c: &Coefs<N>,
    ios: &mut [S; LANES],
    s: &mut [[[f64; LANES]; 2]; N],
    m: usize,
    dir: Dir,
    pre: [P; LANES],
) {
    lanes_body::<N, S, P, true>(c, ios, s, m, dir, pre);
}

/// `a·b + c`, fused where the loop is compiled for FMA.
#[inline(always)]
fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

#[inline(always)]
fn lanes_body<const N: usize, S: Stream, P: Pre, const FMA: bool>(
    c: &Coefs<N>,
    ios: &mut [S; LANES],
    s: &mut [[[f64; LANES]; 2]; N],
    m: usize,
    dir: Dir,
    pre: [P; LANES],
) {
    let [mut p0, mut p1, mut p2, mut p3] = pre;
    for k in 0..m {
        let i = match dir {
            Dir::Forward => k,
            Dir::Backward => m - 1 - k,
        };
        let x = [
            ios[0].read(i),
            ios[1].read(i),
            ios[2].read(i),
            ios[3].read(i),
        ];
        let mut u = [
            p0.apply(x[0]),
            p1.apply(x[1]),
            p2.apply(x[2]),
            p3.apply(x[3]),
        ];
        for j in 0..N {
            let [b0, b1, b2, a1, a2] = c[j];
            let sj = &mut s[j];
            let mut y = [0.0; LANES];
            for l in 0..LANES {
                y[l] = madd::<FMA>(b0, u[l], sj[0][l]);
                sj[0][l] = madd::<FMA>(-a1, y[l], madd::<FMA>(b1, u[l], sj[1][l]));
                sj[1][l] = madd::<FMA>(-a2, y[l], b2 * u[l]);
            }
            u = y;
        }
        for (ul, io) in u.iter().zip(ios.iter_mut()) {
            io.write(i, *ul);
        }
    }
}

/// Add the zero-input response from state `t` to `out` (swept in `dir`)
/// until it has decayed; returns the response's state at the end of `out`
/// (zero when it decayed before).
fn add_zero_input<const N: usize>(
    c: &Coefs<N>,
    out: &mut [f64],
    t: [[f64; 2]; N],
    dir: Dir,
) -> [[f64; 2]; N] {
    let scale = t.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut s = t;
    if scale == 0.0 {
        return [[0.0; 2]; N];
    }
    let n = out.len();
    let tol = scale * DECAY;
    let mut k = 0;
    while k < n {
        let stop = (k + 64).min(n);
        for kk in k..stop {
            let i = match dir {
                Dir::Forward => kk,
                Dir::Backward => n - 1 - kk,
            };
            let mut u = 0.0;
            for j in 0..N {
                u = step(&c[j], &mut s[j], u);
            }
            out[i] += u;
        }
        k = stop;
        if s.iter().flatten().all(|v| v.abs() <= tol) {
            return [[0.0; 2]; N];
        }
    }
    s
}

#[cfg(test)]
mod tests {
    //! The sweeps themselves against the plain serial recursion, on signals
    //! long enough to take the parallel path, from a non-zero state, in both
    //! directions, in place and copied. The public paths over them are
    //! tested in tests/signal/parallel.rs (same tolerance: 1e-12 of the
    //! output's peak).

    use super::super::stream::{Copied, InPlace};
    use super::*;
    use crate::signal::butterworth::{butter, Band};
    use crate::signal::filter::sosfilt_zi;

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
    fn textbook(sos: &Sos, x: &[f64], zi: &mut [[f64; 2]], backward: bool) -> Vec<f64> {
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

    #[test]
    fn parallel_sweeps_equal_the_serial_recursion() {
        let n = (1 << 20) + 12_345;
        let x = signal(n, 7);
        for (name, sos) in designs() {
            let chunks = parallel_chunks(&sos, n);
            assert_eq!(chunks == 0, name == "hp4-slow", "{name}: {chunks} chunks");
            let zi0: Vec<[f64; 2]> = sosfilt_zi(&sos)
                .into_iter()
                .map(|[a, b]| [a * 0.3, b * 0.3])
                .collect();
            for backward in [false, true] {
                let dir = if backward {
                    Dir::Backward
                } else {
                    Dir::Forward
                };
                let mut z_ref = zi0.clone();
                let want = textbook(&sos, &x, &mut z_ref, backward);

                let mut z = zi0.clone();
                let mut got = vec![0.0; n];
                sweep(
                    &sos,
                    Copied {
                        src: &x,
                        dst: &mut got,
                    },
                    &mut z,
                    dir,
                );
                let e = max_rel(&got, &want);
                assert!(e < 1e-12, "{name} backward={backward}: {e:e} of peak");
                let es = z
                    .iter()
                    .flatten()
                    .zip(z_ref.iter().flatten())
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(es < 1e-10, "{name}: final state off by {es:e}");

                let mut inplace = x.clone();
                let mut z2 = zi0.clone();
                sweep(&sos, InPlace(&mut inplace), &mut z2, dir);
                assert_eq!(inplace, got, "{name}: in place and copied differ");
            }
        }
    }

    /// The lengths of tests/signal/parallel.rs's long sosfilt, filtfilt and
    /// chain take the widest layout.
    #[test]
    fn the_integration_tests_lengths_run_in_sixteen_chunks() {
        let sos = butter(6, Band::Highpass(2.0), 200.0).unwrap();
        assert_eq!(parallel_chunks(&sos, 3 * (1 << 19) + 1), 16);
        assert_eq!(parallel_chunks(&sos, 5 * (1 << 18) + 77), 16);
        // Below four chunks of 2^16 samples: serial.
        assert_eq!(parallel_chunks(&sos, 4 * (1 << 16) - 1), 0);
        assert_eq!(parallel_chunks(&sos, 4 * (1 << 16)), 4);
    }
}
