//! Bounded nonlinear least squares: the `levenberg-marquardt` crate (a
//! port of MINPACK's `lmder`) over residuals given as a function of the
//! parameters, with the Jacobian by central differences, evaluated in
//! parallel across parameters.
//!
//! Bounds are kept by a change of variable (MINUIT's): a parameter bounded
//! on both sides is `x = lo + (hi − lo)(sin u + 1)/2`, bounded below only
//! `x = lo − 1 + √(u² + 1)`, free `x = u`. The solver works in `u`; the
//! result, the Jacobian and the covariance are given in `x`.

use nalgebra_lm::{DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;

/// A parameter's bounds; `f64::INFINITY`s for none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Bounds {
    /// No bounds.
    pub const FREE: Bounds = Bounds {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `x ≥ lo`.
    pub fn at_least(lo: f64) -> Self {
        Self {
            lo,
            hi: f64::INFINITY,
        }
    }

    /// `lo ≤ x ≤ hi`.
    pub fn between(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    fn to_internal(self, x: f64) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => (2.0 * (x - self.lo) / (self.hi - self.lo) - 1.0)
                .clamp(-1.0, 1.0)
                .asin(),
            (true, false) => ((x - self.lo + 1.0).powi(2) - 1.0).max(0.0).sqrt(),
            (false, true) => ((self.hi - x + 1.0).powi(2) - 1.0).max(0.0).sqrt(),
            (false, false) => x,
        }
    }

    fn to_external(self, u: f64) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => self.lo + (self.hi - self.lo) * (u.sin() + 1.0) / 2.0,
            (true, false) => self.lo - 1.0 + (u * u + 1.0).sqrt(),
            (false, true) => self.hi + 1.0 - (u * u + 1.0).sqrt(),
            (false, false) => u,
        }
    }

    /// Whether `x` lies on (within `rel` of the span or of |x|) a bound.
    pub fn touches(self, x: f64, rel: f64) -> bool {
        let tol = |b: f64| rel * (self.hi - self.lo).abs().min(b.abs().max(1.0));
        (self.lo.is_finite() && (x - self.lo).abs() <= tol(self.lo))
            || (self.hi.is_finite() && (self.hi - x).abs() <= tol(self.hi))
    }
}

/// The outcome of a fit.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The parameters found.
    pub x: Vec<f64>,
    /// The residuals there.
    pub residuals: Vec<f64>,
    /// `∂r_i/∂x_j` there, row-major (`residuals.len()` rows).
    pub jacobian: Vec<Vec<f64>>,
    /// Residual evaluations, the Jacobian's included.
    pub evaluations: usize,
    /// The solver's own residual evaluations (its iterations).
    pub iterations: usize,
    /// Whether the solver reports success.
    pub converged: bool,
    /// The solver's reason for stopping.
    pub termination: String,
}

impl Fit {
    /// The sum of squared residuals.
    pub fn cost(&self) -> f64 {
        self.residuals.iter().map(|r| r * r).sum()
    }
}

/// How hard to try.
#[derive(Debug, Clone, Copy)]
pub struct FitOptions {
    /// Relative step of the central differences, of `max(|x|, scale)`.
    pub step: f64,
    /// The solver's tolerance on the cost, the step and the gradient.
    pub tol: f64,
    /// Most solver iterations (in residual evaluations of the solver's own).
    pub patience: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            step: 1e-5,
            tol: 1e-10,
            patience: 100,
        }
    }
}

struct Problem<'a, F> {
    f: &'a F,
    bounds: &'a [Bounds],
    scale: &'a [f64],
    u: DVector<f64>,
    step: f64,
    evaluations: std::sync::atomic::AtomicUsize,
}

impl<F> Problem<'_, F>
where
    F: Fn(&[f64]) -> Option<Vec<f64>> + Sync,
{
    fn external(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.bounds)
            .map(|(u, b)| b.to_external(*u))
            .collect()
    }

    fn eval(&self, u: &[f64]) -> Option<Vec<f64>> {
        self.evaluations
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        (self.f)(&self.external(u)).filter(|r| r.iter().all(|v| v.is_finite()))
    }

    /// Central differences in `u`, one column a parameter, in parallel.
    fn jacobian_u(&self) -> Option<Vec<Vec<f64>>> {
        let u: Vec<f64> = self.u.iter().copied().collect();
        (0..u.len())
            .into_par_iter()
            .map(|j| {
                let h = self.step * u[j].abs().max(self.scale[j]);
                let (mut up, mut dn) = (u.clone(), u.clone());
                up[j] += h;
                dn[j] -= h;
                let (rp, rm) = (self.eval(&up)?, self.eval(&dn)?);
                Some(
                    rp.iter()
                        .zip(&rm)
                        .map(|(a, b)| (a - b) / (2.0 * h))
                        .collect(),
                )
            })
            .collect()
    }
}

impl<F> levenberg_marquardt::LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, F>
where
    F: Fn(&[f64]) -> Option<Vec<f64>> + Sync,
{
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let u: Vec<f64> = self.u.iter().copied().collect();
        self.eval(&u).map(DVector::from_vec)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let cols = self.jacobian_u()?;
        let m = cols.first().map_or(0, Vec::len);
        Some(DMatrix::from_fn(m, cols.len(), |i, j| cols[j][i]))
    }
}

/// Minimise `Σ r_i(x)²` from `x0` within `bounds`; `scale` gives each
/// parameter's typical size (for the difference step at `x = 0`). `f`
/// returns `None` where the residuals cannot be computed (the solver then
/// steps back).
pub fn least_squares<F>(
    f: &F,
    x0: &[f64],
    bounds: &[Bounds],
    scale: &[f64],
    opts: &FitOptions,
) -> Option<Fit>
where
    F: Fn(&[f64]) -> Option<Vec<f64>> + Sync,
{
    let u0: Vec<f64> = x0
        .iter()
        .zip(bounds)
        .map(|(x, b)| b.to_internal(*x))
        .collect();
    let problem = Problem {
        f,
        bounds,
        scale,
        u: DVector::from_vec(u0),
        step: opts.step,
        evaluations: 0.into(),
    };
    let (problem, report) = levenberg_marquardt::LevenbergMarquardt::new()
        .with_tol(opts.tol)
        .with_patience(opts.patience)
        .minimize(problem);
    let u: Vec<f64> = problem.u.iter().copied().collect();
    let x = problem.external(&u);
    let residuals = f(&x)?;
    let jacobian = jacobian_x(f, &x, scale, opts.step)?;
    Some(Fit {
        x,
        residuals,
        jacobian,
        evaluations: problem.evaluations.into_inner() + 1 + 2 * x0.len(),
        iterations: report.number_of_evaluations,
        converged: report.termination.was_successful(),
        termination: format!("{:?}", report.termination),
    })
}

/// `∂r/∂x` by central differences in `x` itself, rows the residuals.
pub fn jacobian_x<F>(f: &F, x: &[f64], scale: &[f64], step: f64) -> Option<Vec<Vec<f64>>>
where
    F: Fn(&[f64]) -> Option<Vec<f64>> + Sync,
{
    let cols: Vec<Vec<f64>> = (0..x.len())
        .into_par_iter()
        .map(|j| {
            let h = step * x[j].abs().max(scale[j]);
            let (mut up, mut dn) = (x.to_vec(), x.to_vec());
            up[j] += h;
            dn[j] -= h;
            let (rp, rm) = (f(&up)?, f(&dn)?);
            Some(
                rp.iter()
                    .zip(&rm)
                    .map(|(a, b)| (a - b) / (2.0 * h))
                    .collect(),
            )
        })
        .collect::<Option<_>>()?;
    let m = cols.first().map_or(0, Vec::len);
    Some(
        (0..m)
            .map(|i| cols.iter().map(|c| c[i]).collect())
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exponential decay recovered from exact data, one parameter held
    /// to a bound.
    #[test]
    fn fits_a_decay_within_bounds() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.5 * (-t / 1.7).exp() + 0.3).collect();
        let f = |x: &[f64]| -> Option<Vec<f64>> {
            Some(
                t.iter()
                    .zip(&y)
                    .map(|(t, y)| x[0] * (-t / x[1]).exp() + x[2] - y)
                    .collect(),
            )
        };
        let b = [
            Bounds::FREE,
            Bounds::at_least(0.01),
            Bounds::between(-1.0, 1.0),
        ];
        let fit =
            least_squares(&f, &[1.0, 1.0, 0.0], &b, &[1.0; 3], &FitOptions::default()).unwrap();
        assert!(fit.converged, "{}", fit.termination);
        for (got, want) in fit.x.iter().zip([2.5, 1.7, 0.3]) {
            assert!((got - want).abs() < 1e-7, "{:?}", fit.x);
        }
        let held = [
            Bounds::FREE,
            Bounds::at_least(0.01),
            Bounds::between(0.5, 1.0),
        ];
        let fit = least_squares(
            &f,
            &[1.0, 1.0, 0.7],
            &held,
            &[1.0; 3],
            &FitOptions::default(),
        )
        .unwrap();
        assert!(held[2].touches(fit.x[2], 1e-6), "{:?}", fit.x);
    }
}
