//! Car body sway of the 3-DOF model (paper Secs. 3-4): the threshold
//! bogie frame bounce amplitude by three methods, numerical sweeps over
//! frequency or amplitude beside the multiple-scales curves, time
//! histories, and parameter studies of the threshold.
//!
//! The excitation is always the bogie frame bounce `z0 = A cos(2 pi f t)`
//! of the [`ThreeDof`] (input `z0`), `A` in m, `f` in Hz. The Floquet and
//! numerical searches themselves take any model and any family of
//! excitations of one period indexed by their amplitude;
//! [`crate::track_sway`] runs them on the 10-DOF over a sine track.
//!
//! # Threshold methods ([`threshold`])
//! - [`ThresholdMethod::Mms`]: the first-order multiple-scales threshold
//!   of `model_core::analysis::mms` (Eq. 39 generalized to any detuning),
//!   from the model's parameters ([`car_body_params`]) and the sway radius
//!   of its modal analysis ([`sway_mode`]). The exact one-mode projection
//!   by default, the paper's printed Eqs. 14/15 with
//!   [`Projection::Literal`]; the consistent detuning `sigma1 + sigma2` by
//!   default, the printed `sigma1 - sigma2` with [`Detuning::Literal`].
//!   Every run also lists the four readings side by side
//!   ([`MmsDetails::readings`]).
//! - [`ThresholdMethod::Floquet`]: the largest Floquet multiplier of the
//!   periodic response crosses 1 ([`model_core::analysis::threshold_amplitude`]:
//!   a scan over the amplitude range, then bisection). On the periodic
//!   response `theta_c = y_c = 0` the monodromy matrix splits into a
//!   bounce block `(z_c, z_c')` and a sway block; the block that leaves
//!   the unit circle is reported, and a bounce block first (the forced
//!   bounce itself loses stability, as it does near 26 mm for the `tuned`
//!   preset) is [`Outcome::BounceUnstable`], not a sway threshold.
//! - [`ThresholdMethod::Numerical`]: the zero crossing of the growth rate
//!   of the roll envelope in long RK4 runs ([`NumericalSettings`]). Each
//!   run starts at rest with a small sway along the mode shape,
//!   `theta_c = theta_s` (`initial_roll_rad`, default `1e-4` rad) and
//!   `y_c = rho theta_s`, and lasts `duration_s` (default 1200 s) with
//!   steps of `dt_s` (default 1 ms, shortened to a whole number of steps
//!   per period). The roll envelope is half the peak-to-peak `theta_c`
//!   over each window of two excitation periods (one sway period: the
//!   parametric resonance responds at `f / 2`); its growth rate is the
//!   least-squares slope of `ln` envelope against time over the windows
//!   after `fit_from_s` (default 700 s: the decaying partner of the sway
//!   exponent, rate about `-mu2`, has then fallen by `e^-11` for the
//!   `tuned` preset). A run whose envelope exceeds `cap_factor` times the
//!   initial roll is stopped there and counts as growing (its rate is
//!   fitted over the second half of the windows before the cap). Windows
//!   whose envelope has fallen below [`DECAYED_ROLL_FRACTION`] (`1e-9`)
//!   of the initial roll are not fitted: that sway has decayed, and the
//!   envelope of a roll near the rounding of the deflections stops
//!   falling without growing; a run without 3 windows left has no rate
//!   and does not grow. The amplitudes of a scan over the range are run
//!   first (in parallel); the bracket of the first sign change is then
//!   refined `refine_rounds` times with `refine_points` amplitudes inside
//!   it, and the threshold is the linear interpolation of the rate
//!   between the final bracket's ends.
//!
//! The invariant manifold `theta_c = y_c = 0` (no sway) would hide the
//! instability from a time integration: numerical runs always carry the
//! initial roll, and every output states it.
//!
//! # Sweeps ([`sweep`])
//! The steady amplitudes at a sequence of frequencies or amplitudes, up
//! and/or down; within a direction each point starts from the final
//! state of the previous one, so jumps and hysteresis show. A point whose
//! sway has fallen below the initial perturbation (`|theta_c| <= theta_s`
//! and `|y_c| <= |rho| theta_s`) is re-seeded with it before it is run:
//! the perturbation stands for the imperfections that are always present.
//!
//! # Layout
//! One module per concern, re-exported here: `error` (errors, setting
//! checks, names of the analysis enums), `mode` (the car body's
//! multiple-scales parameters, the sway mode from the roles, seeded and
//! equilibrium states), `threshold` (the request, methods, outcomes and
//! report; the multiple-scales method), `floquet_search` and `numerical`
//! (the two generic searches), `json` (the threshold outputs), `sweep`,
//! `mms_curve`, `history`, `study` and `figures`.

use std::f64::consts::PI;

use model_core::analysis::{
    floquet, mms_steady_states, mms_threshold, modal_analysis, modal_quadratics,
    static_equilibrium, steady_response, threshold_amplitude, AnalysisError, CarBodyParams,
    CoupledExistence, Detuning, EquilibriumOptions, InputPattern, LabelRule, MmsCoefficients,
    MmsSteadyState, ModalOptions, Motion, ParametricResonance, PeriodicForcing, Probe, Projection,
    RailwayNames, ResonanceOptions, ResonancePair, SteadyOptions, SwayKind, SwayShape,
    SweepDirection, Threshold, ThresholdOptions,
};
use model_core::integrate::rk4_step_inplace;
use model_core::nalgebra::{DMatrix, SMatrix, SVector};
use model_core::number::Shortest;
use model_core::{Excitation, Harmonic, InputSample, Model, ParamError, Roles};
use rayon::prelude::*;
use serde::Serialize;
use serde_json::Value;

use crate::figures::{LinePlot, Series, SeriesStyle};
use crate::format::sig;
use crate::models::{ThreeDof, ThreeDofParams};
use crate::presets::{self, PresetError};

/// State indices of [`ThreeDof`], as generated from its declaration.
const Z_C: usize = ThreeDof::Z_C;
const Y_C: usize = ThreeDof::Y_C;
const THETA_C: usize = ThreeDof::THETA_C;
const Y_C_DOT: usize = ThreeDof::Y_C_DOT;
const THETA_C_DOT: usize = ThreeDof::THETA_C_DOT;

mod error;
mod figures;
mod floquet_search;
mod history;
mod json;
mod mms_curve;
mod mode;
mod numerical;
mod study;
mod sweep;
mod threshold;
pub use self::error::*;
pub use self::figures::*;
pub(crate) use self::floquet_search::*;
pub use self::history::*;
pub use self::json::*;
pub use self::mms_curve::*;
pub use self::mode::*;
pub(crate) use self::numerical::*;
pub use self::study::*;
pub use self::sweep::*;
pub use self::threshold::*;

#[cfg(test)]
mod tests {
    use super::*;

    fn ok<T>(r: Result<T, SwayError>) -> T {
        match r {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    fn tuned() -> ThreeDof {
        match presets::three_dof("tuned") {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn state_indices_are_the_models() {
        assert_eq!(ThreeDof::STATE_NAMES[Z_C], "z_c");
        assert_eq!(ThreeDof::STATE_NAMES[Y_C], "y_c");
        assert_eq!(ThreeDof::STATE_NAMES[THETA_C], "theta_c");
        assert_eq!(ThreeDof::STATE_NAMES[Y_C_DOT], "y_c_dot");
        assert_eq!(ThreeDof::STATE_NAMES[THETA_C_DOT], "theta_c_dot");
        assert_eq!(ThreeDof::INPUT_NAMES, ["z0"]);
    }

    #[test]
    fn the_modal_sway_mode_is_the_closed_form_one() {
        let m = tuned();
        let p = car_body_params(&m.params);
        for kind in [SwayKind::LowerCentre, SwayKind::UpperCentre] {
            let modal = ok(sway_mode(&m, kind));
            let closed = match p.sway_shape(kind) {
                Ok(s) => s,
                Err(e) => panic!("{e}"),
            };
            assert_eq!(modal.kind, kind);
            assert!((modal.rho_m - closed.rho_m).abs() < 1e-9 * closed.rho_m.abs());
            let c = ok(mms_coefficients(&m, &modal, Projection::Exact));
            let f = c.omega2() / (2.0 * PI);
            assert!(
                (f - modal.frequency_hz).abs() < 1e-9 * f,
                "{f} vs {modal:?}"
            );
        }
        // The tuned preset meets 2:1 for the lower-centre sway.
        let s = ok(sway_mode(&m, SwayKind::LowerCentre));
        assert!((s.bounce_frequency_hz / s.frequency_hz - 2.0).abs() < 1e-9);
    }

    /// The known first-order numbers of the tuned preset at its bounce
    /// frequency (model-core's tests): 3.990 mm exact, about 142 mm
    /// literal.
    #[test]
    fn mms_thresholds_of_the_tuned_preset() {
        let m = tuned();
        let f = ok(sway_mode(&m, SwayKind::LowerCentre)).bounce_frequency_hz;
        let mut r = ThresholdRequest::new(ThresholdMethod::Mms, f);
        let exact = ok(threshold(&m, &r));
        r.projection = Projection::Literal;
        let literal = ok(threshold(&m, &r));
        let a = exact.threshold_amplitude_m.unwrap_or(f64::NAN);
        let b = literal.threshold_amplitude_m.unwrap_or(f64::NAN);
        assert!((a - 3.990e-3).abs() < 0.001e-3, "{a}");
        assert!((b / 0.142 - 1.0).abs() < 0.01, "{b}");
        assert_eq!(exact.outcome, Outcome::Found);
        let ThresholdDetails::Mms(d) = &exact.details else {
            panic!("details");
        };
        assert_eq!(d.readings.len(), 4);
        assert_eq!(d.readings[0].threshold_amplitude_m, Some(a));
        // At exact 2:1 tuning and sigma1 = 0 the two detunings agree.
        let lit = d.readings[1].threshold_amplitude_m.unwrap_or(f64::NAN);
        assert!((lit - a).abs() < 1e-6 * a);
    }

    #[test]
    fn bad_settings_are_input_errors() {
        let m = tuned();
        let mut r = ThresholdRequest::new(ThresholdMethod::Numerical, 1.0);
        r.initial_roll_rad = 0.0;
        let e = threshold(&m, &r).expect_err("zero roll");
        assert!(e.is_bad_input(), "{e}");
        r.initial_roll_rad = 1e-4;
        r.numerical.fit_from_s = 2000.0;
        assert!(threshold(&m, &r).is_err_and(|e| e.is_bad_input()));
        let r = ThresholdRequest::new(ThresholdMethod::Mms, -1.0);
        assert!(threshold(&m, &r).is_err_and(|e| e.is_bad_input()));
        let e = study(
            &m,
            "k_q",
            &[1.0],
            StudyFrequency::AtResonance,
            false,
            &ThresholdRequest::new(ThresholdMethod::Mms, 1.0),
        )
        .expect_err("unknown");
        assert!(e.is_bad_input() && e.to_string().contains("k_q"), "{e}");
    }

    #[test]
    fn log_slope_of_an_exponential() {
        let pts: Vec<(f64, f64)> = (0..10)
            .map(|k| (k as f64, 2.0 * (0.1 * k as f64).exp()))
            .collect();
        let s = log_slope(&pts).unwrap_or(f64::NAN);
        assert!((s - 0.1).abs() < 1e-12);
        assert_eq!(log_slope(&pts[..2]), None);
    }

    #[test]
    fn studies_are_deterministic_whatever_the_threads() {
        let m = tuned();
        let template = ThresholdRequest::new(ThresholdMethod::Mms, 1.0);
        let values = [5e3, 1e4, 2e4];
        let run = |threads: usize| {
            let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                Ok(p) => p,
                Err(e) => panic!("{e}"),
            };
            ok(pool.install(|| {
                study(
                    &m,
                    "c_z",
                    &values,
                    StudyFrequency::AtResonance,
                    true,
                    &template,
                )
            }))
        };
        let one = run(1);
        assert_eq!(one, run(2));
        let t: Vec<f64> = one
            .iter()
            .map(|p| p.threshold_amplitude_m.unwrap_or(f64::NAN))
            .collect();
        // At 2:1 and resonance A_c = mu1 mu2 / alpha3 grows with c_z.
        assert!(t[0] < t[1] && t[1] < t[2], "{t:?}");
    }
}
