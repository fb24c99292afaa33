//! The settings of the threshold searches shared by `threshold` and
//! `study`: the amplitude search ([`SearchArgs`]), the multiple-scales
//! and numerical settings ([`SwayMethodArgs`]), and the conversion of a
//! [`SwayError`] into a [`CliError`].

use clap::{Args, ValueEnum};
use model_core::analysis::{
    Detuning, FloquetOptions, Projection, SwayKind, ThresholdOptions, MAX_RETRY_REFINEMENTS,
    MAX_SCAN_POINTS,
};

use super::common::{bounded_steps, count_in, non_negative, positive, time_steps, MAX_STEPS};
use super::error::CliError;
use crate::sway::{self, NumericalSettings, SwayError, ThresholdMethod, ThresholdRequest};

/// The largest `--steps-per-period` of a Floquet analysis: 200 000, the
/// limit of the analysis itself (`FloquetOptions::max_steps_per_period`).
pub const MAX_STEPS_PER_PERIOD: usize = 200_000;

/// The largest `--refine-rounds` of a numerical threshold: 64 (each
/// round narrows the bracket at least twofold; 53 reach the last bit).
pub const MAX_REFINE_ROUNDS: usize = 64;

/// The largest `--refine-points` of a numerical threshold: 1000, each a
/// long time integration.
pub const MAX_REFINE_POINTS: usize = 1000;

impl From<SwayError> for CliError {
    fn from(e: SwayError) -> Self {
        if e.is_bad_input() {
            CliError::BadInput(e.to_string())
        } else {
            CliError::Failed(e.to_string())
        }
    }
}

/// Which sway mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SwayArg {
    /// Lower-centre sway (lateral and roll in phase).
    Lower,
    /// Upper-centre sway (lateral and roll in anti-phase).
    Upper,
}

impl From<SwayArg> for SwayKind {
    fn from(s: SwayArg) -> Self {
        match s {
            SwayArg::Lower => SwayKind::LowerCentre,
            SwayArg::Upper => SwayKind::UpperCentre,
        }
    }
}

/// The one-mode projection of the multiple-scales analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProjectionArg {
    /// Exact projection on the sway mode (lever `rho - h`).
    Exact,
    /// The paper's Eqs. 14/15 as printed.
    Literal,
}

impl From<ProjectionArg> for Projection {
    fn from(p: ProjectionArg) -> Self {
        match p {
            ProjectionArg::Exact => Projection::Exact,
            ProjectionArg::Literal => Projection::Literal,
        }
    }
}

/// The detuning of the coupled branch (Eqs. 35-37).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DetuningArg {
    /// `sigma1 + sigma2`, consistent with Eq. 31.
    Consistent,
    /// `sigma1 - sigma2` as printed.
    Literal,
}

impl From<DetuningArg> for Detuning {
    fn from(d: DetuningArg) -> Self {
        match d {
            DetuningArg::Consistent => Detuning::Consistent,
            DetuningArg::Literal => Detuning::Literal,
        }
    }
}

/// Settings of the multiple-scales and numerical thresholds (shared by
/// `threshold` and `study`).
#[derive(Debug, Clone, Args)]
pub struct SwayMethodArgs {
    /// Sway mode: the projection of `mms`, the initial shape of `numerical`.
    #[arg(long, value_enum, default_value = "lower")]
    pub sway: SwayArg,
    /// Projection of Eq. 13 on the sway mode (mms).
    #[arg(long, value_enum, default_value = "exact")]
    pub projection: ProjectionArg,
    /// Detuning of Eqs. 35-37 (mms).
    #[arg(long, value_enum, default_value = "consistent")]
    pub detuning: DetuningArg,
    /// Largest RK4 step of each run (numerical) [s].
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1e-3,
        allow_hyphen_values = true
    )]
    pub dt_s: f64,
    /// Length of each run (numerical) [s]; at most 1e9 steps of `--dt-s`.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1200.0,
        allow_hyphen_values = true
    )]
    pub duration_s: f64,
    /// Start of the windows whose roll envelope is fitted (numerical) [s].
    #[arg(
        long,
        value_name = "S",
        default_value_t = 700.0,
        allow_hyphen_values = true
    )]
    pub fit_from_s: f64,
    /// Refinements of the bracket of the first sign change (numerical), at most 64.
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub refine_rounds: usize,
    /// Amplitudes inside the bracket per refinement (numerical), from 1 to 1000.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub refine_points: usize,
}

impl SwayMethodArgs {
    /// Fills the multiple-scales and numerical settings of `r`;
    /// `scan_points` is the scan of the amplitude range (floquet and
    /// numerical).
    ///
    /// # Errors
    /// [`CliError::BadInput`] for the numerical method's counts above
    /// their limits: `--duration-s` over `--dt-s` above [`MAX_STEPS`]
    /// (also counted as whole steps per excitation period),
    /// more than [`MAX_REFINE_ROUNDS`] rounds or [`MAX_REFINE_POINTS`]
    /// points.
    pub fn apply(&self, r: &mut ThresholdRequest, scan_points: usize) -> Result<(), CliError> {
        if r.method == ThresholdMethod::Numerical {
            time_steps("--duration-s", self.duration_s, "--dt-s", self.dt_s)?;
            // Each run takes a whole number of steps per excitation period,
            // at least one: at a period shorter than `--dt-s` the count is
            // that of the periods.
            let f = r.frequency_hz;
            if f.is_finite() && f > 0.0 {
                let per_period = (1.0 / (f * self.dt_s)).ceil().max(1.0);
                bounded_steps(
                    "time steps (`--duration-s` x `--frequency-hz` x steps per period)",
                    (self.duration_s * f).ceil() * per_period,
                    MAX_STEPS,
                )?;
            }
            count_in("--refine-rounds", self.refine_rounds, 0, MAX_REFINE_ROUNDS)?;
            count_in("--refine-points", self.refine_points, 1, MAX_REFINE_POINTS)?;
        }
        r.sway = self.sway.into();
        r.projection = self.projection.into();
        r.detuning = self.detuning.into();
        r.numerical = NumericalSettings {
            dt_s: self.dt_s,
            duration_s: self.duration_s,
            fit_from_s: self.fit_from_s,
            scan_points,
            refine_rounds: self.refine_rounds,
            refine_points: self.refine_points,
            ..NumericalSettings::default()
        };
        Ok(())
    }
}

/// The amplitude search of the Floquet and numerical thresholds, shared
/// by `threshold` and `study`.
#[derive(Debug, Args)]
pub struct SearchArgs {
    /// Smallest amplitude searched (floquet, numerical) [m, or the unit of `--input`].
    #[arg(
        long,
        visible_alias = "amplitude-min",
        value_name = "A",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub amplitude_min_m: f64,
    /// Largest amplitude searched (floquet, numerical) [m, or the unit of `--input`].
    #[arg(
        long,
        visible_alias = "amplitude-max",
        value_name = "A",
        default_value_t = 0.05,
        allow_hyphen_values = true
    )]
    pub amplitude_max_m: f64,
    /// Roll of the initial state [rad]: the start of the shooting (floquet)
    /// or the perturbation whose growth is measured (numerical).
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 1e-4,
        allow_hyphen_values = true
    )]
    pub initial_roll_rad: f64,
    /// Minimum RK4 steps per excitation period (floquet), at most 200 000.
    #[arg(long, value_name = "N", default_value_t = 256)]
    pub steps_per_period: usize,
    /// Equally spaced amplitudes scanned before bisecting (floquet, numerical), from 2 to 1 000 000.
    #[arg(long, value_name = "N", default_value_t = 9)]
    pub scan_points: usize,
    /// Bisection stops when the bracket is below this fraction of the amplitude (floquet).
    #[arg(long, value_name = "TOL", default_value_t = 1e-4)]
    pub relative_tolerance: f64,
    /// Times an analysis whose periodic response is not found is run again, each time with
    /// twice the steps per period (floquet), from 0 (none) to 16.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub retry_refinements: usize,
}

impl SearchArgs {
    /// Checks the settings and writes them into `request`.
    ///
    /// # Errors
    /// [`CliError::BadInput`] for an invalid setting.
    pub fn apply(&self, request: &mut sway::ThresholdRequest) -> Result<(), CliError> {
        let amplitude_min_m = non_negative("--amplitude-min-m", self.amplitude_min_m)?;
        let amplitude_max_m = positive("--amplitude-max-m", self.amplitude_max_m)?;
        if amplitude_max_m <= amplitude_min_m {
            return Err(CliError::BadInput(format!(
                "`--amplitude-max-m` ({amplitude_max_m}) must be above `--amplitude-min-m` \
                 ({amplitude_min_m})"
            )));
        }
        if !self.initial_roll_rad.is_finite() {
            return Err(CliError::BadInput(
                "`--initial-roll-rad` must be finite".into(),
            ));
        }
        count_in(
            "--steps-per-period",
            self.steps_per_period,
            1,
            MAX_STEPS_PER_PERIOD,
        )?;
        count_in("--scan-points", self.scan_points, 2, MAX_SCAN_POINTS)?;
        positive("--relative-tolerance", self.relative_tolerance)?;
        count_in(
            "--retry-refinements",
            self.retry_refinements,
            0,
            MAX_RETRY_REFINEMENTS,
        )?;
        request.amplitude_min_m = amplitude_min_m;
        request.amplitude_max_m = amplitude_max_m;
        request.initial_roll_rad = self.initial_roll_rad;
        request.floquet = ThresholdOptions::default()
            .floquet(FloquetOptions::default().steps_per_period(self.steps_per_period))
            .scan_points(self.scan_points)
            .relative_tolerance(self.relative_tolerance)
            .retry_refinements(self.retry_refinements);
        Ok(())
    }
}
