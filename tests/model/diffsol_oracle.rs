//! diffsol as an independent oracle on the drum itself: its explicit
//! Tsitouras 5(4) solver on the same right-hand side, at tight tolerance,
//! agrees with drumval's Dormand–Prince 5(4) and Adams to 1e-7 of each signal's peak
//! over the first 2 s of run-up with the paper's excitation (diffsol stops at 5000 steps).

use diffsol::matrix::DenseMatrix;
use diffsol::{NalgebraMat, OdeBuilder, OdeSolverMethod};
use drumval::model::dynamics::Drum;
use drumval::model::excitation::Direction;
use drumval::model::params::Params;
use drumval::model::simulate::{simulate, uniform_times};
use drumval::ode::{Method, SolverOptions};

type M = NalgebraMat<f64>;

#[test]
fn diffsol_tsit45_agrees_with_dopri5_on_the_drum() {
    for (dir, s) in [(Direction::Ccw, 1.0), (Direction::Cw, -1.0)] {
        let params = Params::paper();
        let drum = Drum::new(params, s);
        let rhs = move |x: &[f64], t: f64, dy: &mut [f64]| {
            let xs: [f64; 6] = std::array::from_fn(|i| x[i]);
            let mut d = [0.0; 6];
            drum.rhs(t, &xs, &mut d);
            dy.copy_from_slice(&d);
        };
        let problem = OdeBuilder::<M>::new()
            .rtol(1e-10)
            .atol([1e-13])
            .rhs_implicit(
                move |x, _p, t, dy| {
                    let xs: Vec<f64> = (0..6).map(|i| x[i]).collect();
                    let mut d = [0.0; 6];
                    rhs(&xs, t, &mut d);
                    #[allow(clippy::manual_memcpy)] // dy is a diffsol vector, not a slice
                    for i in 0..6 {
                        dy[i] = d[i];
                    }
                },
                move |x, _p, t, v, jv| {
                    // Jacobian-vector product by a central difference (the
                    // explicit solver does not need it to be exact).
                    let h = 1e-7;
                    let xp: Vec<f64> = (0..6).map(|i| x[i] + h * v[i]).collect();
                    let xm: Vec<f64> = (0..6).map(|i| x[i] - h * v[i]).collect();
                    let (mut fp, mut fm) = ([0.0; 6], [0.0; 6]);
                    rhs(&xp, t, &mut fp);
                    rhs(&xm, t, &mut fm);
                    for i in 0..6 {
                        jv[i] = (fp[i] - fm[i]) / (2.0 * h);
                    }
                },
            )
            .init(|_p, _t, y| y.fill(0.0), 6)
            .build()
            .unwrap();
        let times = uniform_times(2.0, 200.0).unwrap();
        let mut solver = problem.tsit45().unwrap();
        let (sol, _) = solver.solve_dense(&times[1..]).unwrap();
        for method in [Method::Dp54, Method::Adams] {
            let ours = simulate(
                &params,
                dir,
                &times,
                &SolverOptions {
                    method,
                    rtol: 1e-11,
                    atol: 1e-13,
                    ..Default::default()
                },
            )
            .unwrap();
            for j in 0..3 {
                let mine = ours.column(j);
                let peak = mine.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let mut d = 0.0f64;
                for k in 0..times.len() - 1 {
                    d = d.max((sol.get_index(j, k) - mine[k + 1]).abs());
                }
                println!(
                    "{dir:?} {method} state {j}: max |diffsol − drumval| {d:.3e} = {:.3e} of peak",
                    d / peak
                );
                assert!(
                    d <= 1e-7 * peak,
                    "{dir:?} {method} state {j}: {d:e} vs peak {peak:e}"
                );
            }
        }
    }
}
