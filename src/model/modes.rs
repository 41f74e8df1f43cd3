//! Linear modes about the static state (docs/model.md §3): stiffness
//! `K = −∂F/∂q` and damping `C = −∂F/∂q'` of the suspension force by central
//! differences, then the undamped problem `K φ = ω² M φ` with
//! `M = diag(M, M, I)` (solved as the symmetric `M^{-1/2} K M^{-1/2}`), and
//! modal damping ratios `ζ = φᵀCφ / (2 ω φᵀMφ)`.
//!
//! Table I: 1.2783, 2.5791, 7.7987 Hz with gravity; 0, 2.5591, 6.8118 Hz
//! without (two springs cannot hold three degrees of freedom: one y–α
//! combination has no stiffness until the preload's geometric stiffness
//! `T0/l` supplies it).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::Serialize;

use super::dynamics::{Drum, State};

/// One mode.
#[derive(Debug, Clone, Serialize)]
pub struct Mode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// `None` for a rigid-body (zero-frequency) mode.
    pub damping_ratio: Option<f64>,
    /// `(y, z, alpha)` components, scaled so the largest is ±1.
    pub shape: [f64; 3],
}

/// The linearised system and its modes.
#[derive(Debug, Clone, Serialize)]
pub struct Modes {
    /// Stiffness `K = −∂F/∂q` about the static state: rows `(F_y, F_z, τ)`,
    /// columns `(y, z, α)`, in N/m, N/rad, N·m/m and N·m/rad.
    pub stiffness: [[f64; 3]; 3],
    /// Damping `C = −∂F/∂q'`, laid out as `stiffness`, per unit rate
    /// (N·s/m, N·s/rad, N·m·s/m, N·m·s/rad).
    pub damping: [[f64; 3]; 3],
    /// Largest |K − Kᵀ| relative to max |K| (0 for a conservative suspension).
    pub stiffness_asymmetry: f64,
    /// Ascending by frequency.
    pub modes: Vec<Mode>,
}

/// Generalised suspension force as a function of `(q, q')`.
pub type ForceFn<'a> = dyn Fn(&State) -> [f64; 3] + 'a;

/// Central-difference Jacobians of `force` about the state `x0`.
pub fn linearise(force: &ForceFn, x0: &State) -> (Matrix3<f64>, Matrix3<f64>) {
    let mut k = Matrix3::zeros();
    let mut c = Matrix3::zeros();
    for j in 0..6 {
        let h = if j < 3 { 1e-6 } else { 1e-5 };
        let mut xp = *x0;
        let mut xm = *x0;
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (force(&xp), force(&xm));
        for i in 0..3 {
            let d = -(fp[i] - fm[i]) / (2.0 * h);
            if j < 3 {
                k[(i, j)] = d;
            } else {
                c[(i, j - 3)] = d;
            }
        }
    }
    (k, c)
}

/// Modes of a drum from a given linearisation.
pub fn modes_from(k: Matrix3<f64>, c: Matrix3<f64>, mass: [f64; 3]) -> Modes {
    let kmax = k.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    let asym = (k - k.transpose())
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        / kmax;
    let ks = (k + k.transpose()) * 0.5;
    let minv = Vector3::new(
        mass[0].sqrt().recip(),
        mass[1].sqrt().recip(),
        mass[2].sqrt().recip(),
    );
    let a = Matrix3::from_fn(|i, j| minv[i] * ks[(i, j)] * minv[j]);
    let eig = SymmetricEigen::new(a);
    let lmax = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut modes: Vec<Mode> = (0..3)
        .map(|m| {
            let lam = eig.eigenvalues[m];
            let rigid = lam.abs() <= 1e-9 * lmax;
            let w = if rigid { 0.0 } else { lam.max(0.0).sqrt() };
            let v = eig.eigenvectors.column(m);
            let phi = Vector3::new(v[0] * minv[0], v[1] * minv[1], v[2] * minv[2]);
            let big = phi
                .iter()
                .fold(0.0f64, |a, x| if x.abs() > a.abs() { *x } else { a });
            let shape = [phi[0] / big, phi[1] / big, phi[2] / big];
            let pm =
                phi[0] * phi[0] * mass[0] + phi[1] * phi[1] * mass[1] + phi[2] * phi[2] * mass[2];
            let pc = (phi.transpose() * c * phi)[(0, 0)];
            let zeta = (!rigid).then(|| pc / (2.0 * w * pm));
            Mode {
                frequency_hz: w / (2.0 * std::f64::consts::PI),
                damping_ratio: zeta,
                shape,
            }
        })
        .collect();
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let to_arr = |m: Matrix3<f64>| {
        [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ]
    };
    Modes {
        stiffness: to_arr(k),
        damping: to_arr(c),
        stiffness_asymmetry: asym,
        modes,
    }
}

/// Modes of the exact form about the static state.
pub fn modes(drum: &Drum) -> Modes {
    let f = |x: &State| drum.suspension(x).0;
    let (k, c) = linearise(&f, &[0.0; 6]);
    let q = &drum.params;
    modes_from(k, c, [q.M, q.M, q.I])
}
/// The geometry of the elements against the drum radius.
#[derive(Debug, Clone, Serialize)]
pub struct GeometryReport {
    /// The drum radius `a` of Table I, m.
    pub radius_a_m: f64,
    /// `|r_i|`: each element's attachment radius, m.
    pub attachment_radii_m: [f64; 4],
    /// `|r_i| − a`, m: zero where the table's geometry closes.
    pub closure_m: [f64; 4],
    /// Static element lengths `L_i` (Eqs. 14–15), m.
    pub static_lengths_m: [f64; 4],
}

/// The paper's trigonometric form (docs/model.md §4) against the exact one.
#[derive(Debug, Clone, Serialize)]
pub struct PaperFormReport {
    /// Its linearised natural frequencies, Hz.
    pub natural_frequencies_hz: Vec<f64>,
    /// The largest relative difference of its forces from the exact form's.
    pub max_relative_force_difference: f64,
    /// What the comparison covers.
    pub note: &'static str,
}

/// The `modes` report: frequencies, damping, shapes, geometry closure, and
/// how far the paper's form is from the exact form on these parameters.
#[derive(Debug, Clone, Serialize)]
pub struct ModesReport {
    /// Undamped natural frequencies, ascending, Hz.
    pub natural_frequencies_hz: Vec<f64>,
    /// Modal damping ratios (`None` for a rigid-body mode).
    pub damping_ratios: Vec<Option<f64>>,
    /// Mode shapes `(y, z, α)`, the largest component ±1.
    pub mode_shapes_y_z_alpha: Vec<[f64; 3]>,
    /// Whether gravity and the springs' preload are on.
    pub gravity: bool,
    /// The springs' static preload `T0`, N.
    pub spring_preload_n: f64,
    /// The linearised stiffness `K`.
    pub stiffness: [[f64; 3]; 3],
    /// The linearised damping `C`.
    pub damping: [[f64; 3]; 3],
    /// The elements against the drum radius.
    pub geometry: GeometryReport,
    /// The paper's form against the exact one.
    pub paper_form: PaperFormReport,
}

/// States around the static one, within ±5 mm, ±0.01 rad and moderate
/// rates, from a fixed generator (so the report is the same on every run).
fn probe_states() -> Vec<State> {
    let mut s: u64 = 12345;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    (0..200)
        .map(|_| {
            [
                0.005 * next(),
                0.005 * next(),
                0.01 * next(),
                0.1 * next(),
                0.1 * next(),
                0.5 * next(),
            ]
        })
        .collect()
}

/// The `modes` report of `params`.
pub fn report(params: &super::params::Params) -> ModesReport {
    use super::paper_form;
    let drum = Drum::new(*params, 1.0);
    let m = modes(&drum);
    let f = |x: &State| paper_form::suspension(&drum, x);
    let (kp, cp) = linearise(&f, &[0.0; 6]);
    let mp = modes_from(kp, cp, [params.M, params.M, params.I]);
    let diff = paper_form::max_relative_difference(&drum, &probe_states());
    let g = drum.geometry;
    ModesReport {
        natural_frequencies_hz: m.modes.iter().map(|x| x.frequency_hz).collect(),
        damping_ratios: m.modes.iter().map(|x| x.damping_ratio).collect(),
        mode_shapes_y_z_alpha: m.modes.iter().map(|x| x.shape).collect(),
        gravity: params.gravity,
        spring_preload_n: drum.preload[0],
        stiffness: m.stiffness,
        damping: m.damping,
        geometry: GeometryReport {
            radius_a_m: params.a,
            attachment_radii_m: g.radii(),
            closure_m: g.closure(params.a),
            static_lengths_m: g.l0,
        },
        paper_form: PaperFormReport {
            natural_frequencies_hz: mp.modes.iter().map(|x| x.frequency_hz).collect(),
            max_relative_force_difference: diff,
            note: "the paper's trigonometric form (Eqs. 21-46, corrected per docs/model.md §4) against the exact form, over 200 states within ±5 mm, ±0.01 rad; it is exact only where every |r_i| = a",
        },
    }
}
