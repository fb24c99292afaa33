//! Work-precision of carbody's DOPRI5 against diffsol's Tsit45 on the
//! 3-DOF sweep.
//!
//! The problem: the `tuned` 3-DOF car body, `z0 = A cos(2 pi f t)` with
//! `A = 4 mm` at [`FREQUENCIES_HZ`], 100 s from rest with a roll of
//! `1e-4` rad. Both integrators evaluate the same function: the generated
//! `Model::rhs` under the same `Harmonic` excitation, which diffsol calls
//! through its closure API (copying the state into and out of the
//! fixed-size vector the model takes).
//!
//! The reference is carbody's fixed-step RK4 at 0.1 ms. The error of a
//! run is the largest over the six final state components of
//! `|x_i - ref_i| / scale_i`, with `scale_i` the largest `|ref_i(t)|`
//! along the reference run; the error of a sweep is the largest over its
//! frequencies.

use std::cell::Cell;

use carbody::models::ThreeDof;
use carbody::presets;
use diffsol::{FaerMat, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason};
use model_core::integrate::{Dopri5, Outcome, Rk4};
use model_core::nalgebra::SVector;
use model_core::{Excitation, Harmonic, Model};

/// State of the 3-DOF: `z_c, y_c, theta_c` and their rates.
pub type State = SVector<f64, 6>;

/// The excitation frequencies of the sweep (Hz).
pub const FREQUENCIES_HZ: [f64; 5] = [0.5, 1.0, 1.5, 2.0, 2.5];
/// Bogie bounce amplitude (m).
pub const AMPLITUDE_M: f64 = 4e-3;
/// Length of each run (s).
pub const DURATION_S: f64 = 100.0;
/// Initial roll (rad); the rest of the state is zero.
pub const ROLL_RAD: f64 = 1e-4;
/// Step of the RK4 reference (s).
pub const REFERENCE_DT_S: f64 = 1e-4;
/// The relative tolerances of the comparison.
pub const RTOLS: [f64; 3] = [1e-6, 1e-8, 1e-10];
/// The relative tolerances of the work-precision curves: those of
/// [`RTOLS`] and the points between and beyond them, so that each side's
/// error at one of [`RTOLS`] falls within the other's curve.
pub const CURVE_RTOLS: [f64; 7] = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11];
/// `atol = ATOL_PER_RTOL * rtol` for every component: the smallest
/// reference scale of the sweep is about `1e-4` (the roll in rad, the
/// lateral displacement in m), so the absolute tolerance is the relative
/// one at that scale.
pub const ATOL_PER_RTOL: f64 = 1e-4;
/// Step attempts allowed to either integrator (far above what a run
/// takes: a run that needs more is an error, not a result).
pub const MAX_STEPS: usize = 10_000_000;

/// The `tuned` 3-DOF preset.
pub fn model() -> ThreeDof {
    match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("tuned preset: {e}"),
    }
}

/// The excitation at `frequency_hz`.
pub fn excitation(frequency_hz: f64) -> Harmonic {
    Harmonic::from_hz(AMPLITUDE_M, frequency_hz)
}

/// The initial state.
pub fn start() -> State {
    SVector::from([0.0, 0.0, ROLL_RAD, 0.0, 0.0, 0.0])
}

/// The final state of one run and the work it took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// Final state at `DURATION_S`.
    pub x: State,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
}

/// The reference final state at one frequency and the scale of each
/// component (its largest magnitude along the run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Final state.
    pub x: State,
    /// Largest `|x_i(t)|` over the run, per component.
    pub scale: State,
}

/// The 0.1 ms RK4 reference at `frequency_hz`.
pub fn reference(model: &ThreeDof, frequency_hz: f64) -> Reference {
    reference_with_dt(model, frequency_hz, REFERENCE_DT_S)
}

/// An RK4 run at step `dt` (s), with the component scales.
pub fn reference_with_dt(model: &ThreeDof, frequency_hz: f64, dt: f64) -> Reference {
    let mut scale = State::zeros();
    let end = Rk4::new(dt).integrate_observe(
        model,
        &excitation(frequency_hz),
        0.0,
        start(),
        DURATION_S,
        |_, x| {
            for i in 0..6 {
                scale[i] = scale[i].max(x[i].abs());
            }
        },
    );
    match end {
        Ok(end) => Reference {
            frequency_hz,
            x: end.x,
            scale,
        },
        Err(e) => panic!("reference at {frequency_hz} Hz: {e}"),
    }
}

/// The references of the sweep.
pub fn references(model: &ThreeDof) -> Vec<Reference> {
    FREQUENCIES_HZ
        .iter()
        .map(|&f| reference(model, f))
        .collect()
}

/// `max_i |x_i - ref_i| / scale_i`.
pub fn error(x: &State, reference: &Reference) -> f64 {
    (0..6)
        .map(|i| (x[i] - reference.x[i]).abs() / reference.scale[i])
        .fold(0.0, f64::max)
}

/// carbody's DOPRI5 at `rtol` (atol `ATOL_PER_RTOL * rtol`).
pub fn dopri5(rtol: f64) -> Dopri5 {
    Dopri5::default()
        .with_rtol(rtol)
        .with_atol(ATOL_PER_RTOL * rtol)
        .with_max_steps(MAX_STEPS)
}

/// One carbody DOPRI5 run (`Dopri5::integrate_final`).
pub fn carbody_run(model: &ThreeDof, method: &Dopri5, frequency_hz: f64) -> Run {
    match method.integrate_final(model, &excitation(frequency_hz), 0.0, start(), DURATION_S) {
        Ok(end) if end.outcome == Outcome::Reached => Run {
            x: end.x,
            steps: end.stats.steps,
            rejected: end.stats.rejected,
            rhs_evals: end.stats.rhs_evals,
        },
        Ok(_) => panic!("carbody at {frequency_hz} Hz: step limit"),
        Err(e) => panic!("carbody at {frequency_hz} Hz: {e}"),
    }
}

/// Defines a function that makes one diffsol Tsit45 run with the matrix
/// (and so vector) type `$mat` at `rtol` (the same atol for every
/// component), stepped with `step()` to a stop time at `DURATION_S`,
/// which it lands on; its initial step is its own estimate, as carbody's
/// is.
macro_rules! tsit45_run {
    ($(#[$doc:meta])* $name:ident, $mat:ty) => {
        $(#[$doc])*
        pub fn $name(model: &ThreeDof, rtol: f64, frequency_hz: f64) -> Run {
            let exc = excitation(frequency_hz);
            let evals = Cell::new(0usize);
            let x0 = start();
            let built = OdeBuilder::<$mat>::new()
                .rtol(rtol)
                .atol([ATOL_PER_RTOL * rtol; 6])
                .rhs(|x: &[f64], _p: &[f64], t: f64, dx: &mut [f64]| {
                    evals.set(evals.get() + 1);
                    let state = State::from_column_slice(x);
                    let rate = model.rhs(&state, &exc.sample(t));
                    dx.copy_from_slice(rate.as_slice());
                })
                .init(
                    |_p: &[f64], _t: f64, x: &mut [f64]| x.copy_from_slice(x0.as_slice()),
                    6,
                )
                .build();
            let mut problem = match built {
                Ok(p) => p,
                Err(e) => panic!("diffsol problem: {e}"),
            };
            problem.ode_options.max_number_timesteps = MAX_STEPS;
            let mut solver = match problem.tsit45() {
                Ok(s) => s,
                Err(e) => panic!("diffsol solver: {e}"),
            };
            if let Err(e) = solver.set_stop_time(DURATION_S) {
                panic!("diffsol stop time: {e}");
            }
            loop {
                match solver.step() {
                    Ok(OdeSolverStopReason::TstopReached) => break,
                    Ok(_) => {}
                    Err(e) => panic!("diffsol at {frequency_hz} Hz: {e}"),
                }
            }
            let state = solver.state();
            assert_eq!(state.t, DURATION_S, "diffsol stopped at {}", state.t);
            let x = State::from_fn(|i, _| state.y[i]);
            let stats = solver.get_statistics();
            Run {
                x,
                steps: stats.number_of_steps,
                rejected: stats.number_of_error_test_failures,
                rhs_evals: evals.get(),
            }
        }
    };
}

tsit45_run!(
    /// One diffsol Tsit45 run on the nalgebra backend (`NalgebraMat`).
    diffsol_run,
    NalgebraMat<f64>
);
tsit45_run!(
    /// One diffsol Tsit45 run on the faer backend (`FaerMat`).
    diffsol_faer_run,
    FaerMat<f64>
);

/// The integrators compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// carbody's `Dopri5`.
    Carbody,
    /// diffsol's `Tsit45`, nalgebra backend.
    Diffsol,
    /// diffsol's `Tsit45`, faer backend.
    DiffsolFaer,
}

/// Every side, carbody first.
pub const SIDES: [Side; 3] = [Side::Carbody, Side::Diffsol, Side::DiffsolFaer];

impl Side {
    /// Its name on the command line.
    pub fn token(self) -> &'static str {
        match self {
            Self::Carbody => "carbody",
            Self::Diffsol => "diffsol",
            Self::DiffsolFaer => "diffsol-faer",
        }
    }

    /// The side with that command-line name.
    pub fn from_token(token: &str) -> Option<Self> {
        SIDES.into_iter().find(|s| s.token() == token)
    }

    /// Its name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Carbody => "carbody DOPRI5",
            Self::Diffsol => "diffsol Tsit45 (nalgebra)",
            Self::DiffsolFaer => "diffsol Tsit45 (faer)",
        }
    }
}

/// The whole sweep (every frequency) by one side at `rtol`.
pub fn sweep(model: &ThreeDof, side: Side, rtol: f64) -> Vec<Run> {
    match side {
        Side::Carbody => {
            let method = dopri5(rtol);
            FREQUENCIES_HZ
                .iter()
                .map(|&f| carbody_run(model, &method, f))
                .collect()
        }
        Side::Diffsol => FREQUENCIES_HZ
            .iter()
            .map(|&f| diffsol_run(model, rtol, f))
            .collect(),
        Side::DiffsolFaer => FREQUENCIES_HZ
            .iter()
            .map(|&f| diffsol_faer_run(model, rtol, f))
            .collect(),
    }
}

/// The largest error of a sweep against the references.
pub fn sweep_error(runs: &[Run], references: &[Reference]) -> f64 {
    runs.iter()
        .zip(references)
        .map(|(r, reference)| error(&r.x, reference))
        .fold(0.0, f64::max)
}

/// The rtol at which `side`'s sweep error is `target` within 1 %, by
/// bisection on `log rtol` between `rtol_lo` and `rtol_hi` (the error
/// grows with rtol over this problem's range; the bracket must hold the
/// target). Returns the rtol and the error it gives; after 40 halvings,
/// the last midpoint.
pub fn matched_rtol(
    model: &ThreeDof,
    refs: &[Reference],
    side: Side,
    target: f64,
    rtol_lo: f64,
    rtol_hi: f64,
) -> (f64, f64) {
    let (mut lo, mut hi) = (rtol_lo.ln(), rtol_hi.ln());
    let mut best = (f64::NAN, f64::NAN);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        let rtol = mid.exp();
        let e = sweep_error(&sweep(model, side, rtol), refs);
        best = (rtol, e);
        if (e / target).ln().abs() < 0.01 {
            break;
        }
        if e > target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    best
}

/// The median of `values` (the mean of the middle two for an even count).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    assert!(n > 0, "median of nothing");
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The time at `error` on a work-precision curve, interpolating
/// `log(time)` linearly in `log(error)` between the two points that
/// bracket it; `None` outside the curve's range of errors. `points` are
/// `(error, time)` in any order.
pub fn time_at_error(points: &[(f64, f64)], error: f64) -> Option<f64> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let le = error.ln();
    p.windows(2).find_map(|w| {
        let (e0, t0) = (w[0].0.ln(), w[0].1.ln());
        let (e1, t1) = (w[1].0.ln(), w[1].1.ln());
        if le >= e0 && le <= e1 && e1 > e0 {
            Some((t0 + (t1 - t0) * (le - e0) / (e1 - e0)).exp())
        } else if le == e0 {
            Some(w[0].1)
        } else {
            None
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }

    #[test]
    fn interpolation_is_linear_in_the_logs() {
        let curve = [(1e-6, 1.0), (1e-8, 4.0)];
        let t = time_at_error(&curve, 1e-7).map(|t| (t - 2.0).abs() < 1e-12);
        assert_eq!(t, Some(true));
        assert_eq!(time_at_error(&curve, 1e-9), None);
        assert_eq!(time_at_error(&curve, 1e-6), Some(1.0));
    }

    #[test]
    fn both_sides_integrate_the_same_problem() {
        // One frequency, a loose tolerance: the two final states agree with
        // each other to about the tolerance, so they solve the same ODE.
        let m = model();
        let f = FREQUENCIES_HZ[2];
        let a = carbody_run(&m, &dopri5(1e-8), f);
        let b = diffsol_run(&m, 1e-8, f);
        let reference = reference_with_dt(&m, f, 1e-3);
        assert!(error(&a.x, &reference) < 1e-5);
        assert!(error(&b.x, &reference) < 1e-5);
    }
}
