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
//!   from the model's parameters ([`CarBodyParams`], with the projection of
//!   Eq. 13 on the sway mode) and the sway radius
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
//! One module per concern, re-exported here: `car_body` (the car body's
//! parameters, its closed-form sway modes and its projections on one sway
//! mode, exact and as Eqs. 14/15 print them, giving Eq. 16's
//! coefficients), `error` (errors, setting checks, names of the analysis
//! enums), `mode` (the coefficients of a [`ThreeDof`], the sway mode from
//! the roles, seeded and equilibrium states), `threshold` (the request, methods, outcomes and
//! report; the multiple-scales method), `floquet_search` and `numerical`
//! (the two generic searches), `json` (the threshold outputs), `sweep`,
//! `mms_curve`, `history`, `study` and `figures`.

use std::f64::consts::PI;

use model_core::analysis::{
    mms_steady_states, mms_threshold, modal_analysis, modal_quadratics, static_equilibrium,
    steady_response, AnalysisError, CoupledExistence, Detuning, EquilibriumOptions, InputPattern,
    LabelRule, MmsCoefficients, MmsSteadyState, ModalOptions, Motion, PairEquations,
    ParametricResonance, PeriodicForcing, Probe, Projection, RailwayNames, ResonanceOptions,
    ResonancePair, SteadyOptions, SwayKind, SwayShape, SweepDirection, Threshold, ThresholdOptions,
    MAX_RETRY_REFINEMENTS,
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

mod car_body;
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
pub use self::car_body::*;
pub use self::error::*;
pub use self::figures::*;
pub(crate) use self::floquet_search::*;
pub use self::history::*;
pub use self::json::*;
pub use self::mms_curve::*;
pub use self::mode::*;
#[doc(hidden)]
pub use self::numerical::log_slope;
pub(crate) use self::numerical::*;
pub use self::study::*;
pub use self::sweep::*;
pub use self::threshold::*;
