//! The Eq. 47 torque from a log (docs/model.md §5): the bias `B` from the
//! measured alpha bias through the linearised static compliance
//! `α = s·B·(K⁻¹)_αα`, and the swing `A sin Ωt` from the largest peak of the
//! alpha spectrum between 0.3 Hz and 0.8× through the linear response
//! `|H_αα(Ω)|`, `H = (K − Ω²M + jΩC)⁻¹`.

use nalgebra::{Complex, Matrix3, Vector3};

use super::reconstruct::Measured;
use super::statistics::index_range;
use crate::model::{modes, Direction, Drum, Params};

/// The linearised stiffness and damping of the suspension about the static
/// state.
fn linear_system(params: &Params, dir: Direction) -> (Matrix3<f64>, Matrix3<f64>) {
    let drum = Drum::new(*params, dir.sign());
    let mo = modes::modes(&drum);
    (
        Matrix3::from_fn(|i, j| mo.stiffness[i][j]),
        Matrix3::from_fn(|i, j| mo.damping[i][j]),
    )
}

/// `(K⁻¹)_αα`: the static tilt a unit torque gives, rad/(N·m); `None` for
/// a singular stiffness (the paper's literal model without preload).
pub fn static_compliance(params: &Params, dir: Direction) -> Option<f64> {
    let (k, _) = linear_system(params, dir);
    k.try_inverse().map(|kinv| kinv[(2, 2)])
}

/// The bias torque `B` (for ccw; the run's torque is `s·B`) that makes a
/// static alpha bias of `bias_rad` on a run of direction `dir`.
pub fn bias_torque_for(params: &Params, dir: Direction, bias_rad: f64) -> Option<f64> {
    static_compliance(params, dir).map(|c| bias_rad / (dir.sign() * c))
}

/// The torque's swing `(A, Ω)` from the alpha oscillation in the steady
/// window: the largest spectral peak between 0.3 Hz and 0.8·`f1`, scaled
/// by the linear response there.
pub fn fit_swing(
    params: &Params,
    dir: Direction,
    m: &Measured,
    steady: (f64, f64),
    f1: f64,
) -> Option<(f64, f64)> {
    let (k, c) = linear_system(params, dir);
    let (lo, hi) = index_range(&m.t, steady.0, steady.1);
    let seg = &m.alpha_osc[lo..hi];
    let (f, a) = crate::signal::amplitude_spectrum(seg, m.fs);
    let df = f.get(1).copied().unwrap_or(1.0);
    let fp = crate::signal::spectrum::peak_in_band(&a, df, 0.3, 0.8 * f1)?;
    let w = 2.0 * std::f64::consts::PI * fp;
    let (amp, _) = super::compare::component(&m.t[lo..hi], seg, fp);
    let mass = Matrix3::from_diagonal(&Vector3::new(params.M, params.M, params.I));
    let dynamic = k.map(|v| Complex::new(v, 0.0)) - mass.map(|v| Complex::new(v * w * w, 0.0))
        + c.map(|v| Complex::new(0.0, v * w));
    let h = dynamic.try_inverse()?;
    Some((amp / h[(2, 2)].norm(), w))
}
