//! Gap filling (docs/model.md §7.2): every data column is put on the grid
//! `0..len`, and each dropped row and empty cell is filled by least squares
//! from a local model of its channel, an offset and the 1×–3× harmonics of
//! the tone's local frequency. That frequency is searched from 0.2 to 1.1
//! times the channel's dominant one (a run-up's tone is slower than the
//! plateau's), and the model is fitted to two of its periods each side of
//! the gap (at least 7 samples, at most 400); harmonics at or above 0.45
//! cycles per sample are dropped. Where the fit is under-determined or no
//! tone is found, the gap is interpolated linearly. Empty cells are warned
//! about: filling makes up data.

use rayon::prelude::*;

use super::index::SampleIndex;
use crate::ingest::spec::{ColumnSpec, Role};
use crate::ingest::spec::{IngestOptions, TimeBaseInfo};
use crate::processing::ProcessingLog;

/// The longest gap filled from the local model: longer ones are an
/// interrupted log, closed up to one sample period and reported.
pub const MAX_FILL_S: f64 = 1.0;

/// Put every data column on the grid `0..len` (row `i` at `k[i]`), filling
/// dropped rows and empty cells from the local harmonic model.
#[allow(clippy::too_many_arguments)]
pub(super) fn fill_columns(
    cols: &[ColumnSpec],
    data: &mut [Vec<f64>],
    k: &mut SampleIndex,
    len: usize,
    fs: f64,
    opts: &IngestOptions,
    info: &mut TimeBaseInfo,
    log: &mut ProcessingLog,
) {
    let dropped = info.filled_rows;
    let mut freqs = Vec::new();
    let mut empty_cells = Vec::new();
    for (col, spec) in data.iter_mut().zip(cols) {
        if col.len() != k.len() || matches!(spec.role, Role::Time(_) | Role::Text) {
            continue;
        }
        let empties = col.par_iter().filter(|v| v.is_nan()).count();
        if dropped == 0 && empties == 0 {
            continue;
        }
        let (kk, vv): (Vec<i64>, Vec<f64>) = k
            .list()
            .iter()
            .zip(col.iter())
            .filter(|(_, v)| !v.is_nan())
            .map(|(a, b)| (*a, *b))
            .unzip();
        if vv.is_empty() {
            continue;
        }
        let f1 = opts
            .fill_frequency_hz
            .or_else(|| crate::signal::spectrum::dominant_frequency(&vv, fs, 0.5));
        if let Some(f) = f1 {
            freqs.push(format!("{}: {:.3} Hz", spec.name, f));
        }
        if empties > 0 {
            empty_cells.push(format!("{} in '{}'", empties, spec.name));
            info.filled_cells += empties;
            warn_empty_cells(&spec.name, col, empties, fs, log);
        }
        *col = fill_gaps(&kk, &vv, len, f1.map(|f| f / fs));
    }
    let how = if freqs.is_empty() {
        "by linear interpolation (no dominant tone found)".to_string()
    } else {
        format!(
            "by a local least-squares fit of an offset and the 1x-3x harmonics of the tone's local frequency, searched below each channel's dominant frequency ({})",
            freqs.join(", ")
        )
    };
    if dropped > 0 {
        log.repair(
            "ingest",
            format!(
                "filled {dropped} dropped row(s) in {} gap(s) {how}",
                info.gaps.len()
            ),
        );
    }
    if !empty_cells.is_empty() {
        log.repair(
            "ingest",
            format!("filled empty cells ({}) {how}", empty_cells.join(", ")),
        );
    }
}

/// A warning for the empty cells of the column `name` (`col`, NaN where
/// empty, `empties` of them) about to be filled: how many, what share, and
/// the longest stretch in seconds at `fs`. Filling makes up data, so it is
/// never only a repair in the processing log.
fn warn_empty_cells(name: &str, col: &[f64], empties: usize, fs: f64, log: &mut ProcessingLog) {
    let (mut run, mut longest) = (0usize, 0usize);
    for v in col {
        run = if v.is_nan() { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    let share = 100.0 * empties as f64 / col.len().max(1) as f64;
    let span = longest as f64 / fs;
    let judged = if span > MAX_FILL_S || share > 5.0 {
        "far more than a repair can make up: the values there are made up, not measured; trim the log to where the column was recorded"
    } else {
        "made up from the neighbouring samples"
    };
    log.warn(
        "ingest",
        format!(
            "'{name}': {empties} of {} cells ({share:.1} %) were empty and are filled, the longest stretch {longest} sample(s) ({span:.3} s): {judged}",
            col.len()
        ),
    );
}

/// Fill missing samples `k` of `x` (known at `known_k`) on the grid 0..len.
fn fill_gaps(
    known_k: &[i64],
    x: &[f64],
    len: usize,
    f1_cycles_per_sample: Option<f64>,
) -> Vec<f64> {
    let mut out = vec![f64::NAN; len];
    for (&k, &v) in known_k.iter().zip(x) {
        out[k as usize] = v;
    }
    let mut i = 0;
    let mut pos = 0usize; // index into known_k of the first known sample after the gap
    while i < len {
        if !out[i].is_nan() {
            i += 1;
            continue;
        }
        let start = i;
        while i < len && out[i].is_nan() {
            i += 1;
        }
        let end = i; // [start, end) missing
        while pos < known_k.len() && (known_k[pos] as usize) < end {
            pos += 1;
        }
        let after = pos; // first known at or after end
        let before = after.saturating_sub(1); // last known before start
        let filled = f1_cycles_per_sample
            .and_then(|f| harmonic_fill(known_k, x, before, after, start, end, f));
        match filled {
            Some(vals) => out[start..end].copy_from_slice(&vals),
            None => {
                let (k0, v0) = (known_k[before] as f64, x[before]);
                let (k1, v1) = if after < known_k.len() {
                    (known_k[after] as f64, x[after])
                } else {
                    (k0 + 1.0, v0)
                };
                for (j, o) in out[start..end].iter_mut().enumerate() {
                    let kk = (start + j) as f64;
                    *o = v0 + (v1 - v0) * (kk - k0) / (k1 - k0);
                }
            }
        }
    }
    out
}

/// The known samples `lo..hi` around a gap, and the gap `[start, end)`.
struct Neighbourhood<'a> {
    k: &'a [i64],
    x: &'a [f64],
    lo: usize,
    hi: usize,
    start: usize,
    end: usize,
}

impl Neighbourhood<'_> {
    /// The least-squares fit of an offset and `harmonics` (cycles per
    /// sample) to the known samples: the coefficients and the residual sum
    /// of squares; `None` when under-determined.
    fn fit(&self, harmonics: &[f64]) -> Option<(nalgebra::DVector<f64>, f64)> {
        let p = 1 + 2 * harmonics.len();
        if self.hi - self.lo < 2 * p {
            return None;
        }
        let mut ata = nalgebra::DMatrix::<f64>::zeros(p, p);
        let mut atb = nalgebra::DVector::<f64>::zeros(p);
        let mut r = vec![0.0; p];
        let mut xx = 0.0;
        for idx in self.lo..self.hi {
            self.row(harmonics, self.k[idx] as f64, &mut r);
            let x = self.x[idx];
            xx += x * x;
            for a in 0..p {
                atb[a] += r[a] * x;
                for b in a..p {
                    ata[(a, b)] += r[a] * r[b];
                }
            }
        }
        for a in 0..p {
            for b in 0..a {
                ata[(a, b)] = ata[(b, a)];
            }
        }
        let coef = ata.cholesky()?.solve(&atb);
        // The least-squares residual: Σx² − cᵀAᵀx.
        let rss = (xx - coef.dot(&atb)).max(0.0);
        Some((coef, rss))
    }

    /// One row of the design: 1, then `cos`, `sin` of each harmonic, the
    /// harmonics `h·f` by angle multiplication from the first (they are the
    /// 1×, 2×, 3× of one tone).
    fn row(&self, harmonics: &[f64], k: f64, out: &mut [f64]) {
        out[0] = 1.0;
        let Some(&f) = harmonics.first() else {
            return;
        };
        let (s1, c1) = (2.0 * std::f64::consts::PI * f * (k - self.start as f64)).sin_cos();
        let (mut s, mut c) = (s1, c1);
        for j in 0..harmonics.len() {
            out[1 + 2 * j] = c;
            out[2 + 2 * j] = s;
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
        }
    }

    /// The neighbourhood of two periods of `f` (cycles per sample) each
    /// side, at least 7 samples, at most 400.
    fn around(&self, f: f64, before: usize, after: usize) -> Self {
        let side = ((2.0 / f).ceil() as usize).clamp(7, 400);
        Neighbourhood {
            lo: (before + 1).saturating_sub(side),
            hi: (after + side).min(self.k.len()),
            ..*self
        }
    }

    /// The part of the neighbourhood's variance one harmonic of `f` leaves
    /// unexplained.
    fn unexplained(&self, f: f64) -> f64 {
        let n = (self.hi - self.lo) as f64;
        let xs = &self.x[self.lo..self.hi];
        let mean = xs.iter().sum::<f64>() / n;
        let var: f64 = xs.iter().map(|v| (v - mean).powi(2)).sum();
        self.fit(&[f])
            .map_or(f64::INFINITY, |(_, r)| r / var.max(1e-300))
    }
}

impl Clone for Neighbourhood<'_> {
    fn clone(&self) -> Self {
        *self
    }
}

impl Copy for Neighbourhood<'_> {}

/// The tone's local frequency near a gap: of 0.2–1.1 times the channel's
/// dominant `f` (a run-up's tone is slower than the plateau's), the one
/// whose single harmonic explains most of two of its periods each side: a
/// grid of 0.05·f, then of 0.005·f about its best.
fn local_frequency(hood: &Neighbourhood, f: f64, before: usize, after: usize) -> f64 {
    let best_of = |grid: &[f64]| -> f64 {
        grid.iter()
            .map(|&g| (g, hood.around(g, before, after).unexplained(g)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(f, |(g, _)| g)
    };
    let coarse: Vec<f64> = (0..=18).map(|i| f * (0.2 + 0.05 * i as f64)).collect();
    let g = best_of(&coarse);
    let fine: Vec<f64> = (-10..=10).map(|i| g + f * 0.005 * i as f64).collect();
    best_of(&fine)
}

/// Least-squares fit of an offset and harmonics 1..=3 of the tone's local
/// frequency (near `f`, cycles per sample) to the known samples around a
/// gap; `None` when under-determined.
fn harmonic_fill(
    known_k: &[i64],
    x: &[f64],
    before: usize,
    after: usize,
    start: usize,
    end: usize,
    f: f64,
) -> Option<Vec<f64>> {
    if after == 0 || f <= 0.0 {
        return None;
    }
    let gap = Neighbourhood {
        k: known_k,
        x,
        lo: 0,
        hi: 0,
        start,
        end,
    };
    let f_local = local_frequency(&gap, f, before, after);
    let hood = gap.around(f_local, before, after);
    let harmonics: Vec<f64> = (1..=3)
        .map(|h| h as f64 * f_local)
        .filter(|&hf| hf < 0.45)
        .collect();
    if harmonics.is_empty() {
        return None;
    }
    let (coef, _) = hood.fit(&harmonics)?;
    let mut r = vec![0.0; coef.len()];
    Some(
        (hood.start..hood.end)
            .map(|k| {
                hood.row(&harmonics, k as f64, &mut r);
                r.iter().zip(coef.iter()).map(|(a, b)| a * b).sum()
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_fill_recovers_a_tone() {
        let f = 17.55 / 100.0;
        let full: Vec<f64> = (0..400)
            .map(|k| 0.3 + (2.0 * std::f64::consts::PI * f * k as f64).sin())
            .collect();
        let known_k: Vec<i64> = (0..400).filter(|k| *k != 200 && *k != 201).collect();
        let x: Vec<f64> = known_k.iter().map(|&k| full[k as usize]).collect();
        let out = fill_gaps(&known_k, &x, 400, Some(f));
        assert!((out[200] - full[200]).abs() < 1e-9);
        assert!((out[201] - full[201]).abs() < 1e-9);
    }
}
