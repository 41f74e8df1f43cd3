//! The ODE driver: [`solve_at`] integrates across the right-hand side's
//! breaks (the tub start) and serves the states at requested output times
//! from each method's dense output, dispatching each segment to the chosen
//! method, one file each: `dp54.rs` (Dormand–Prince 5(4)), `dop853.rs` and
//! `adams.rs`. The system trait and options are in `system.rs`, the step
//! helpers the methods share in `step.rs`.

use super::step::Run;
use super::system::{Method, OdeSystem, SolverOptions, SolverStats, MIN_RTOL};
use crate::error::OdeError;

/// Integrate from `(t_start, y0)` and report the state at each of `times`
/// (ascending, ≥ `t_start`) through `out(index, state)`. `breaks` are times
/// where the right-hand side is discontinuous (the tub start): a step never
/// crosses one, and the method restarts there.
pub fn solve_at<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t_start: f64,
    y0: [f64; N],
    times: &[f64],
    breaks: &[f64],
    opts: &SolverOptions,
    mut out: impl FnMut(usize, &[f64; N]),
) -> Result<SolverStats, OdeError> {
    if !(opts.rtol >= MIN_RTOL && opts.atol >= 0.0) {
        return Err(OdeError::Tolerance {
            rtol: opts.rtol,
            atol: opts.atol,
        });
    }
    if times.windows(2).any(|w| w[1] < w[0]) || times.first().is_some_and(|&t| t < t_start) {
        return Err(OdeError::OutputTimes);
    }
    let Some(&t_end) = times.last() else {
        return Ok(SolverStats::default());
    };
    let mut next = 0;
    while next < times.len() && times[next] == t_start {
        out(next, &y0);
        next += 1;
    }
    if next == times.len() {
        // Every output is at the start: nothing to integrate.
        return Ok(SolverStats::default());
    }
    let mut segs: Vec<f64> = breaks
        .iter()
        .copied()
        .filter(|&b| b > t_start && b < t_end)
        .collect();
    segs.push(t_end);
    let mut run = Run::new(times, opts);
    run.next = next;
    // One function per method (the constant), so that each is compiled
    // and register-allocated on its own.
    macro_rules! dispatch {
        ($m:literal) => {{
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has just been checked for AVX2.
                unsafe { segments_avx2::<$m, N, S>(sys, t_start, y0, &segs, &mut run, &mut out)? };
                return Ok(run.stats);
            }
            segments::<$m, N, S, false>(sys, t_start, y0, &segs, &mut run, &mut out)?;
        }};
    }
    match opts.method {
        Method::Dp54 => dispatch!(0),
        Method::Dop853 => dispatch!(1),
        Method::Adams => dispatch!(2),
    }
    Ok(run.stats)
}

/// The segments between breaks, one after another, by method `M`
/// (0: DP5(4), 1: DOP853, 2: Adams).
#[inline(always)]
fn segments<const M: u8, const N: usize, S: OdeSystem<N>, const V: bool>(
    sys: &S,
    mut t: f64,
    mut y: [f64; N],
    segs: &[f64],
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<(), OdeError> {
    let mut h = 0.0;
    for &seg_end in segs {
        let (ny, nh) = match M {
            0 => super::dp54::segment(sys, t, y, seg_end, h, run, out)?,
            1 => super::dop853::segment(sys, t, y, seg_end, h, run, out)?,
            _ => super::adams::segment::<N, S, V>(sys, t, y, seg_end, h, run, out)?,
        };
        y = ny;
        h = nh;
        t = seg_end;
    }
    Ok(())
}

/// [`segments`] compiled for AVX2: the stage sums of the 6-state drum run
/// four lanes wide, and the Adams rows through the intrinsics of
/// `rows.rs`. Only the instruction selection changes: Rust fuses no
/// multiply–add by itself and the sums keep their order, so the results are
/// bit for bit those of the baseline build.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn segments_avx2<const M: u8, const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    y: [f64; N],
    segs: &[f64],
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<(), OdeError> {
    segments::<M, N, S, true>(sys, t, y, segs, run, out)
}

#[cfg(test)]
mod tests {
    use super::super::system::Rhs;
    use super::*;

    struct Osc {
        w: f64,
        zeta: f64,
        f: f64,
        wf: f64,
    }
    impl Rhs<2> for Osc {
        fn rhs(&self, t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
            dx[0] = x[1];
            dx[1] = -self.w * self.w * x[0] - 2.0 * self.zeta * self.w * x[1]
                + self.f * (self.wf * t).sin();
        }
    }

    /// A run longer than the step budget says where it stood, how much was
    /// left, and what to do, not only that the model may be unstable.
    #[test]
    fn a_spent_step_budget_says_how_much_of_the_run_was_left() {
        let s = Osc {
            w: 2.0,
            zeta: 0.0,
            f: 0.0,
            wf: 0.0,
        };
        for method in [Method::Dp54, Method::Dop853, Method::Adams] {
            let opts = SolverOptions {
                method,
                max_steps: 50,
                ..Default::default()
            };
            let e =
                solve_at(&s, 0.0, [1.0, 0.0], &[0.0, 100.0], &[], &opts, |_, _| {}).unwrap_err();
            let OdeError::TooManySteps { t, t_end, h, .. } = e else {
                panic!("{e}");
            };
            assert_eq!(t_end, 100.0);
            let more = ((t_end - t) / h).ceil();
            assert!(more > 100.0, "{method:?}: {more}");
            assert_eq!(
                e.to_string(),
                format!(
                    "gave up after 50 steps at t = {t} s of a stretch to 100 s (step {h:e} s; the rest would take about {} more at that step): split the run into shorter parts, or, if that step is far too small for the model, these parameters may make the run unstable",
                    crate::error::Shown(more)
                )
            );
        }
    }

    #[test]
    fn undamped_oscillator_to_tolerance() {
        let s = Osc {
            w: 2.0,
            zeta: 0.0,
            f: 0.0,
            wf: 0.0,
        };
        let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.01).collect();
        let mut maxe = 0.0f64;
        solve_at(
            &s,
            0.0,
            [1.0, 0.0],
            &times,
            &[],
            &SolverOptions {
                rtol: 1e-10,
                atol: 1e-12,
                ..Default::default()
            },
            |i, x| {
                maxe = maxe.max((x[0] - (2.0 * times[i]).cos()).abs());
            },
        )
        .unwrap();
        assert!(maxe < 1e-8, "{maxe}");
    }

    #[test]
    fn a_tolerance_below_rounding_is_refused_before_any_step() {
        let s = Osc {
            w: 2.0,
            zeta: 0.0,
            f: 0.0,
            wf: 0.0,
        };
        for (rtol, ok) in [
            (1e-20, false),
            (0.0, false),
            (2.19e-14, false),
            (2.2e-14, true),
        ] {
            let opts = SolverOptions {
                rtol,
                atol: 1e-15,
                ..Default::default()
            };
            let r = solve_at(&s, 0.0, [1.0, 0.0], &[0.1], &[], &opts, |_, _| {});
            match r {
                Ok(_) => assert!(ok, "rtol {rtol} passed"),
                Err(e) => {
                    assert!(!ok, "rtol {rtol}: {e}");
                    assert!(e.to_string().contains("expected rtol ≥ 2.2e-14"), "{e}");
                }
            }
        }
    }

    #[test]
    fn outputs_only_at_the_start_take_no_step() {
        // A run shorter than half a sample period has its one sample at
        // the start: the initial state, by every method, with no step.
        let s = Osc {
            w: 2.0,
            zeta: 0.1,
            f: 1.0,
            wf: 3.0,
        };
        for method in [Method::Dp54, Method::Dop853, Method::Adams] {
            let mut got = Vec::new();
            let opts = SolverOptions {
                method,
                ..Default::default()
            };
            let stats = solve_at(&s, 0.5, [1.0, -2.0], &[0.5, 0.5], &[0.7], &opts, |i, x| {
                got.push((i, *x))
            })
            .unwrap();
            assert_eq!(got, vec![(0, [1.0, -2.0]), (1, [1.0, -2.0])], "{method:?}");
            assert_eq!((stats.steps, stats.evaluations), (0, 0), "{method:?}");
        }
    }
}
