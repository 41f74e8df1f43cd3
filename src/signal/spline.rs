//! The natural cubic spline through samples at arbitrary, increasing
//! abscissae: the interpolant that resamples a log whose samples were taken
//! at irregular times onto a uniform grid (docs/model.md §7.2), as SciPy's
//! `CubicSpline(x, y, bc_type="natural")`.
//!
//! On each interval `[x_i, x_{i+1}]` of width `h_i` the spline is the cubic
//! with second derivatives `M_i`, `M_{i+1}` at its ends,
//! `S(x) = A y_i + B y_{i+1} + ((A³ − A) M_i + (B³ − B) M_{i+1}) h_i² / 6`,
//! `A = (x_{i+1} − x)/h_i`, `B = 1 − A`; continuity of the first derivative
//! gives the tridiagonal system
//! `h_{i−1} M_{i−1} + 2 (h_{i−1} + h_i) M_i + h_i M_{i+1} = 6 (Δ_i − Δ_{i−1})`,
//! `Δ_i = (y_{i+1} − y_i)/h_i`, with `M_0 = M_{n−1} = 0` (natural ends),
//! solved by the Thomas algorithm in O(n). Its error on a smooth signal
//! falls as `h⁴` (de Boor, *A Practical Guide to Splines*, 2001, ch. IV).

/// A natural cubic spline, built once and evaluated many times.
#[derive(Debug, Clone)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl CubicSpline {
    /// The natural spline through `(x[i], y[i])`; `x` strictly increasing.
    /// `None` with fewer than two points, unequal lengths or a non-increasing
    /// `x`.
    pub fn natural(x: &[f64], y: &[f64]) -> Option<Self> {
        let n = x.len();
        if n < 2
            || y.len() != n
            || x.windows(2)
                .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return None;
        }
        let mut m = vec![0.0; n];
        if n > 2 {
            // Thomas algorithm on the interior knots 1..n-1.
            let mut c = vec![0.0; n];
            let mut d = vec![0.0; n];
            for i in 1..n - 1 {
                let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
                let rhs = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
                let diag = 2.0 * (h0 + h1) - h0 * c[i - 1];
                c[i] = h1 / diag;
                d[i] = (rhs - h0 * d[i - 1]) / diag;
            }
            for i in (1..n - 1).rev() {
                m[i] = d[i] - c[i] * m[i + 1];
            }
        }
        Some(Self {
            x: x.to_vec(),
            y: y.to_vec(),
            m,
        })
    }

    /// The spline at the increasing abscissae `at`, into `out`; outside the
    /// knots it holds the end values (no extrapolation).
    pub fn eval_sorted(&self, at: &[f64], out: &mut [f64]) {
        let (x, y, m) = (&self.x, &self.y, &self.m);
        let n = x.len();
        let mut i = 0;
        for (o, &t) in out.iter_mut().zip(at) {
            if t <= x[0] {
                *o = y[0];
                continue;
            }
            if t >= x[n - 1] {
                *o = y[n - 1];
                continue;
            }
            while x[i + 1] < t {
                i += 1;
            }
            let h = x[i + 1] - x[i];
            let a = (x[i + 1] - t) / h;
            let b = 1.0 - a;
            *o = a * y[i]
                + b * y[i + 1]
                + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * h * h / 6.0;
        }
    }

    /// The spline at the increasing abscissae `at`.
    pub fn eval(&self, at: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; at.len()];
        self.eval_sorted(at, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A natural spline reproduces a straight line exactly, and its knots.
    #[test]
    fn lines_and_knots_are_exact() {
        let x = [0.0, 0.3, 1.1, 1.5, 2.9];
        let y: Vec<f64> = x.iter().map(|v| 2.0 - 0.5 * v).collect();
        let s = CubicSpline::natural(&x, &y).unwrap();
        let at = [0.0, 0.2, 0.3, 1.4, 2.5, 2.9];
        for (t, v) in at.iter().zip(s.eval(&at)) {
            assert!((v - (2.0 - 0.5 * t)).abs() < 1e-14, "{t}: {v}");
        }
    }

    /// SciPy 1.17: `CubicSpline([0, 1, 2.5, 3, 4.2], [0, 2, -1, 0.5, 3],
    /// bc_type="natural")` at 0.5, 1.7, 2.75, 3.9.
    #[test]
    fn matches_scipy() {
        let s =
            CubicSpline::natural(&[0.0, 1.0, 2.5, 3.0, 4.2], &[0.0, 2.0, -1.0, 0.5, 3.0]).unwrap();
        let got = s.eval(&[0.5, 1.7, 2.75, 3.9]);
        let want = [
            1.504_996_827_411_167_6,
            0.259_701_823_651_062_3,
            -0.370_432_793_993_231_87,
            2.556_432_423_857_868,
        ];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{g} vs {w}");
        }
    }

    #[test]
    fn refuses_bad_knots() {
        assert!(CubicSpline::natural(&[0.0], &[1.0]).is_none());
        assert!(CubicSpline::natural(&[0.0, 0.0, 1.0], &[1.0, 2.0, 3.0]).is_none());
    }
}
