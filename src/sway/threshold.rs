//! The threshold request, its methods and outcomes, the multiple-scales method, and the typed report.

use super::*;

/// How the threshold is computed (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ThresholdMethod {
    /// First-order multiple scales.
    Mms,
    /// Floquet multipliers of the periodic response.
    Floquet,
    /// Growth of the roll envelope in long RK4 runs.
    Numerical,
}

impl ThresholdMethod {
    /// `mms`, `floquet` or `numerical`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mms => "mms",
            Self::Floquet => "floquet",
            Self::Numerical => "numerical",
        }
    }
}

/// What a threshold search found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Outcome {
    /// A threshold.
    Found,
    /// The response stays stable (the sway decays) up to the largest
    /// amplitude searched.
    StableUpToMax,
    /// Already unstable at the smallest amplitude searched.
    UnstableAtMin,
    /// The forced response itself escapes before any sway instability.
    ResponseEscapes,
    /// No quadratic coupling (`a = 0`): the sway is never excited (MMS).
    NoCoupling,
    /// The forced bounce response itself loses stability (a bounce
    /// multiplier leaves the unit circle, the sway's stay inside) before
    /// the sway does (floquet): no sway threshold below that amplitude.
    BounceUnstable,
}

impl Outcome {
    /// The kebab-case name used in the JSON and CSV outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Found => "found",
            Self::StableUpToMax => "stable-up-to-max",
            Self::UnstableAtMin => "unstable-at-min",
            Self::ResponseEscapes => "response-escapes",
            Self::NoCoupling => "no-coupling",
            Self::BounceUnstable => "bounce-unstable",
        }
    }
}

/// Settings of the numerical threshold (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NumericalSettings {
    /// Largest RK4 step (s), default `1e-3`.
    pub dt_s: f64,
    /// Length of each run (s), default 1200.
    pub duration_s: f64,
    /// Start of the fitted windows (s), default 700.
    pub fit_from_s: f64,
    /// Amplitudes of the first scan over the range, ends included
    /// (default 9, at least 2).
    pub scan_points: usize,
    /// Refinements of the bracket (default 2).
    pub refine_rounds: usize,
    /// Amplitudes inside the bracket per refinement (default 4, at least 1).
    pub refine_points: usize,
    /// A run stops as growing when its roll envelope exceeds this times the
    /// initial roll (default 10).
    pub cap_factor: f64,
}

impl Default for NumericalSettings {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            duration_s: 1200.0,
            fit_from_s: 700.0,
            scan_points: 9,
            refine_rounds: 2,
            refine_points: 4,
            cap_factor: 10.0,
        }
    }
}

impl NumericalSettings {
    fn validate(&self) -> Result<(), SwayError> {
        check_positive("--dt-s", self.dt_s)?;
        check_positive("--duration-s", self.duration_s)?;
        check_non_negative("--fit-from-s", self.fit_from_s)?;
        if self.fit_from_s >= self.duration_s {
            return Err(invalid(
                "--fit-from-s",
                self.fit_from_s,
                format!("must be below `--duration-s` ({})", self.duration_s),
            ));
        }
        if self.scan_points < 2 {
            return Err(invalid(
                "--scan-points",
                self.scan_points as f64,
                "must be at least 2",
            ));
        }
        if self.refine_points == 0 {
            return Err(invalid("--refine-points", 0.0, "must be at least 1"));
        }
        if !(self.cap_factor.is_finite() && self.cap_factor > 1.0) {
            return Err(invalid("cap_factor", self.cap_factor, "must be above 1"));
        }
        Ok(())
    }
}

/// What to compute: one threshold at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThresholdRequest {
    /// The method.
    pub method: ThresholdMethod,
    /// Excitation frequency `f` (Hz).
    pub frequency_hz: f64,
    /// The sway mode (MMS projection; the numerical runs' initial shape).
    pub sway: SwayKind,
    /// Smallest amplitude searched (m; floquet, numerical).
    pub amplitude_min_m: f64,
    /// Largest amplitude searched (m; floquet, numerical).
    pub amplitude_max_m: f64,
    /// Initial roll (rad): the shooting's start (floquet), the
    /// perturbation whose growth is measured (numerical).
    pub initial_roll_rad: f64,
    /// The MMS projection.
    pub projection: Projection,
    /// The MMS detuning.
    pub detuning: Detuning,
    /// Floquet settings.
    pub floquet: ThresholdOptions,
    /// Numerical settings.
    pub numerical: NumericalSettings,
}

impl ThresholdRequest {
    /// Method `method` at `frequency_hz` (Hz) with the defaults: lower-centre
    /// sway, amplitudes 0 to 0.05 m, initial roll `1e-4` rad, exact
    /// projection, consistent detuning, default Floquet and numerical
    /// settings.
    pub fn new(method: ThresholdMethod, frequency_hz: f64) -> Self {
        Self {
            method,
            frequency_hz,
            sway: SwayKind::LowerCentre,
            amplitude_min_m: 0.0,
            amplitude_max_m: 0.05,
            initial_roll_rad: 1e-4,
            projection: Projection::Exact,
            detuning: Detuning::Consistent,
            floquet: ThresholdOptions::default(),
            numerical: NumericalSettings::default(),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), SwayError> {
        check_positive("--frequency-hz", self.frequency_hz)?;
        check_non_negative("--amplitude-min-m", self.amplitude_min_m)?;
        check_positive("--amplitude-max-m", self.amplitude_max_m)?;
        if self.amplitude_max_m <= self.amplitude_min_m {
            return Err(invalid(
                "--amplitude-max-m",
                self.amplitude_max_m,
                format!(
                    "must be above `--amplitude-min-m` ({})",
                    self.amplitude_min_m
                ),
            ));
        }
        if !self.initial_roll_rad.is_finite() {
            return Err(invalid(
                "--initial-roll-rad",
                self.initial_roll_rad,
                "must be finite",
            ));
        }
        match self.method {
            ThresholdMethod::Numerical => {
                check_initial_roll(self.initial_roll_rad)?;
                self.numerical.validate()?;
            }
            ThresholdMethod::Floquet => {
                if self.floquet.floquet.steps_per_period == 0 {
                    return Err(invalid("--steps-per-period", 0.0, "must be at least 1"));
                }
                if self.floquet.scan_points < 2 {
                    return Err(invalid(
                        "--scan-points",
                        self.floquet.scan_points as f64,
                        "must be at least 2",
                    ));
                }
                check_positive("--relative-tolerance", self.floquet.relative_tolerance)?;
                if self.floquet.retry_refinements > MAX_RETRY_REFINEMENTS {
                    return Err(invalid(
                        "--retry-refinements",
                        self.floquet.retry_refinements as f64,
                        format!("must be at most {MAX_RETRY_REFINEMENTS}"),
                    ));
                }
            }
            ThresholdMethod::Mms => {}
        }
        Ok(())
    }
}

pub(super) fn check_initial_roll(roll: f64) -> Result<(), SwayError> {
    if roll.is_finite() && roll != 0.0 && roll.abs() <= MAX_INITIAL_ROLL_RAD {
        Ok(())
    } else {
        Err(invalid(
            "--initial-roll-rad",
            roll,
            format!(
                "numerical runs need a non-zero initial roll of at most {MAX_INITIAL_ROLL_RAD} rad \
                 in magnitude (theta_c = y_c = 0 is invariant: without it the sway never grows)"
            ),
        ))
    }
}

/// One reading of the MMS threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsReading {
    /// `exact` or `literal`.
    pub projection: &'static str,
    /// `consistent` or `literal`.
    pub detuning: &'static str,
    /// The threshold (m), `None` when there is none or the reading fails.
    pub threshold_amplitude_m: Option<f64>,
    /// Why there is none.
    pub reason: Option<String>,
}

/// Details of an MMS threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsDetails {
    /// `exact` or `literal`.
    pub projection: &'static str,
    /// `consistent` or `literal`.
    pub detuning: &'static str,
    /// The threshold forcing `F_c = A_c w^2` (m/s^2).
    pub threshold_forcing_m_s2: Option<f64>,
    /// The saturated relative bounce amplitude of the coupled branch (m).
    pub saturated_relative_bounce_m: Option<f64>,
    /// The fold of a subcritical onset (m): the sway, once excited,
    /// persists down to it; `None` when supercritical.
    pub fold_amplitude_m: Option<f64>,
    /// `sigma1 = w - w1` (rad/s).
    pub sigma1_rad_s: f64,
    /// `sigma2 = w1 - 2 w2` (rad/s).
    pub sigma2_rad_s: f64,
    /// The detuning `S` used (rad/s).
    pub detuning_sum_rad_s: f64,
    /// The coefficients of Eq. 16 (physical units).
    pub coefficients: MmsCoefficients,
    /// All four readings (exact/literal projection x consistent/literal detuning).
    pub readings: Vec<MmsReading>,
}

/// Details of a Floquet threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloquetDetails {
    /// Largest `|multiplier|` at the largest stable amplitude.
    pub max_multiplier_below: Option<f64>,
    /// The same at the smallest unstable amplitude.
    pub max_multiplier_above: Option<f64>,
    /// Where the forced response escaped (m).
    pub escape_amplitude_m: Option<f64>,
    /// The largest stable amplitude below an escape (m).
    pub last_stable_amplitude_m: Option<f64>,
    /// Floquet analyses performed (the two that classify the instability
    /// included).
    pub evaluations: Option<usize>,
    /// Which block of the monodromy matrix leaves the unit circle at the
    /// smallest unstable amplitude: `sway` (`y_c, theta_c` and rates) or
    /// `bounce` (`z_c, z_c'`). On the periodic response `theta_c = y_c = 0`
    /// the two blocks are uncoupled.
    pub unstable_block: Option<&'static str>,
    /// Largest `|multiplier|` of the sway block at the largest stable and
    /// the smallest unstable amplitude.
    pub sway_multipliers: Option<[f64; 2]>,
    /// Largest `|multiplier|` of the bounce block at the same two amplitudes.
    pub bounce_multipliers: Option<[f64; 2]>,
    /// The DOFs of the critical Floquet vector at the smallest unstable
    /// amplitude, by decreasing share: how a model without roles tells
    /// what loses stability.
    pub critical_dofs: Option<Vec<CriticalDof>>,
    /// The shooting residual `|x(T) - x(0)|max` (state units) of the
    /// periodic orbit at the smallest unstable amplitude, the orbit whose
    /// monodromy matrix gives `critical_dofs`; `None` without a threshold
    /// or when that orbit was not found again.
    pub orbit_residual: Option<f64>,
    /// The same relative to the orbit's scale
    /// ([`model_core::analysis::PeriodicOrbit::relative_residual`]): at
    /// most the shooting tolerance.
    pub orbit_relative_residual: Option<f64>,
    /// Settings used.
    pub steps_per_period: usize,
    /// `h |lambda|max` limit of the step.
    pub max_h_lambda: f64,
    /// Shooting tolerance.
    pub shooting_tolerance: f64,
    /// Scan points.
    pub scan_points: usize,
    /// Bisection tolerance (relative).
    pub relative_tolerance: f64,
    /// The analyses whose response escaped and that were run again on
    /// finer grids, in the order run; empty when none escaped.
    pub retries: Vec<AnalysisRetry>,
}

/// An analysis whose response escaped and that was run again on finer
/// grids ([`ThresholdOptions::retry_refinements`]), by the search or by
/// the classification of the instability it found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalysisRetry {
    /// The amplitude analysed (m, or the unit of the input).
    pub amplitude_m: f64,
    /// Why the first analysis failed.
    pub reason: String,
    /// Analyses run again, each with twice the steps per period of the
    /// one before.
    pub attempts: usize,
    /// RK4 steps per period of the orbit that the last of them found;
    /// `None` when none found it (the escape stands).
    pub recovered_steps_per_period: Option<usize>,
    /// Why the last of them failed, when none found the orbit.
    pub retry_reason: Option<String>,
}

impl From<&model_core::analysis::EscapeRetry> for AnalysisRetry {
    fn from(r: &model_core::analysis::EscapeRetry) -> Self {
        Self {
            amplitude_m: r.amplitude,
            reason: r.reason.clone(),
            attempts: r.attempts,
            recovered_steps_per_period: r.recovered_steps_per_period,
            retry_reason: r.retry_reason.clone(),
        }
    }
}

/// One numerical run of [`ThresholdMethod::Numerical`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GrowthSample {
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// Growth rate of the roll envelope (1/s); `None` when it cannot be
    /// fitted (an escape, or fewer than 3 windows, not counting those
    /// where the envelope has decayed below [`DECAYED_ROLL_FRACTION`] of
    /// the initial roll).
    pub growth_rate_per_s: Option<f64>,
    /// True when the sway grows: a positive rate, or the envelope reached
    /// the cap.
    pub grows: bool,
    /// Time the envelope reached the cap (s), if it did.
    pub cap_reached_s: Option<f64>,
    /// Roll envelope of the last window (rad).
    pub final_roll_rad: f64,
    /// Time integrated (s).
    pub t_end_s: f64,
    /// Why the run escaped (non-finite state), if it did.
    pub escaped: Option<String>,
}

/// Details of a numerical threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NumericalDetails {
    /// The settings.
    pub settings: NumericalSettings,
    /// Initial roll (rad), along the sway mode (`y_c = rho theta_c`).
    pub initial_roll_rad: f64,
    /// Every run, by increasing amplitude.
    pub samples: Vec<GrowthSample>,
    /// `linear` (the rate between the bracket's ends) or `midpoint` (an end
    /// without a fitted rate).
    pub interpolation: Option<&'static str>,
    /// Where the forced response escaped (m).
    pub escape_amplitude_m: Option<f64>,
    /// The largest amplitude whose sway decayed below an escape (m).
    pub last_stable_amplitude_m: Option<f64>,
}

/// The first-order theory of the 2:1 finder behind a generic model's
/// `mms` threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceDetails {
    /// `pair` (a driver and a parametric mode, Eq. 39 in modal form) or
    /// `parametric` (one mode under the full linear response).
    pub theory: &'static str,
    /// The pair used.
    pub pair: Option<ResonancePair>,
    /// The parametric mode used.
    pub parametric: Option<ParametricResonance>,
}

/// One DOF of a critical Floquet vector.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CriticalDof {
    /// The DOF's declared name.
    pub dof: &'static str,
    /// `|v_q|^2 + |v_q'|^2` relative to the largest DOF's (1 for it).
    pub share: f64,
}

/// Method-specific details of a threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ThresholdDetails {
    /// MMS.
    Mms(MmsDetails),
    /// Floquet.
    Floquet(FloquetDetails),
    /// Numerical.
    Numerical(NumericalDetails),
    /// The first-order theory of the 2:1 finder (`mms` of a generic
    /// model).
    Resonance(Box<ResonanceDetails>),
}

/// The threshold at one frequency, whatever the method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdReport {
    /// The method.
    pub method: ThresholdMethod,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// The threshold bogie frame bounce amplitude (m), `None` when there is
    /// none (see `reason`).
    pub threshold_amplitude_m: Option<f64>,
    /// What the search found.
    pub outcome: Outcome,
    /// Why there is no threshold.
    pub reason: Option<String>,
    /// `[largest stable, smallest unstable]` amplitude (m) of the final
    /// bracket (floquet, numerical).
    pub bracket_m: Option<[f64; 2]>,
    /// The sway mode.
    pub sway: SwayMode,
    /// Method-specific details.
    pub details: ThresholdDetails,
}

/// The threshold of `model` by `request.method` (module docs).
///
/// # Errors
/// [`SwayError::InvalidSetting`] for invalid settings; the errors of the
/// modal analysis, [`CarBodyParams::mms_coefficients`] and the Floquet analysis that
/// do not mean an escaping response.
pub fn threshold(
    model: &ThreeDof,
    request: &ThresholdRequest,
) -> Result<ThresholdReport, SwayError> {
    request.validate()?;
    let sway = sway_mode(model, request.sway)?;
    let f = request.frequency_hz;
    let family = move |a: f64| Harmonic::from_hz(a, f);
    match request.method {
        ThresholdMethod::Mms => mms_method(model, request, sway),
        ThresholdMethod::Floquet => floquet_search(model, family, 1.0 / f, request, sway),
        ThresholdMethod::Numerical => numerical_search(model, family, 1.0 / f, request, sway),
    }
}

/// The Floquet or numerical threshold of any model under
/// `u = A cos(2 pi f t)` on its input `input` (the others at rest), `A`
/// in that input's unit. The sway mode is the model's (by its roles); a
/// model without bounce, lateral and roll roles reports no sway mode
/// (`NaN` fields, `null` in JSON) and its instability is not classified
/// by blocks.
///
/// # Errors
/// As [`threshold`]; [`SwayError::InvalidSetting`] for method `mms`.
pub fn generic_threshold<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    input: usize,
    request: &ThresholdRequest,
) -> Result<ThresholdReport, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    request.validate()?;
    let sway = match sway_mode(model, request.sway) {
        Ok(s) => s,
        Err(SwayError::NoSwayMode { .. }) => SwayMode {
            kind: request.sway,
            rho_m: f64::NAN,
            frequency_hz: f64::NAN,
            bounce_frequency_hz: f64::NAN,
        },
        Err(e) => return Err(e),
    };
    let f = request.frequency_hz;
    let family = move |a: f64| Harmonic::from_hz(a, f).on_input::<NU>(input);
    match request.method {
        ThresholdMethod::Floquet => floquet_search(model, family, 1.0 / f, request, sway),
        ThresholdMethod::Numerical => numerical_search(model, family, 1.0 / f, request, sway),
        ThresholdMethod::Mms => pair_threshold(model, input, request, sway),
    }
}

/// The first-order multiple-scales threshold of any model from its
/// modal quadratics ([`model_core::analysis::ModalQuadratics`]) at the
/// excitation frequency: the ranked 2:1 pairs (a driver near `f`, a
/// parametric mode near `f / 2`; for the car body Eq. 39 in modal form)
/// first; when no pair has a threshold, the parametric modes under the
/// full linear response (a one-mode Mathieu-type resonance). A model with
/// a sway mode (roles) takes the pair of its bounce and sway modes when
/// the finder lists it.
fn pair_threshold<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    input: usize,
    request: &ThresholdRequest,
    sway: SwayMode,
) -> Result<ThresholdReport, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let f = request.frequency_hz;
    let mq = modal_quadratics(
        model,
        &model.rest_state(),
        &InputSample::zero(),
        &ModalOptions::default(),
    )?;
    let pattern = InputPattern::single(input)?;
    let table = mq.resonances_at_hz(f, &pattern, &ResonanceOptions::default())?;
    Ok(pair_report(f, &table, sway))
}

/// The report of [`pair_threshold`] from the resonances at `f` (Hz).
fn pair_report(
    f: f64,
    table: &model_core::analysis::ResonanceTable,
    sway: SwayMode,
) -> ThresholdReport {
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    let roles_pair = table.pairs.iter().find(|p| {
        same(p.parametric.frequency_hz, sway.frequency_hz)
            && same(p.driver.frequency_hz, sway.bounce_frequency_hz)
    });
    let pair = roles_pair
        .or_else(|| table.pairs.iter().find(|p| p.threshold.is_some()))
        .cloned();
    let parametric = match &pair {
        Some(p) if p.threshold.is_some() => None,
        _ => table
            .parametric
            .iter()
            .find(|p| p.threshold.is_some())
            .cloned(),
    };
    let (threshold, reason) = match (&pair, &parametric) {
        (Some(p), _) if p.threshold.is_some() => (p.threshold, None),
        (_, Some(p)) => (p.threshold, None),
        (Some(p), None) => (
            None,
            Some(format!(
                "the 2:1 pair of modes {} and {} has no first-order threshold ({:?})",
                p.driver.label, p.parametric.label, p.no_threshold
            )),
        ),
        (None, None) => (
            None,
            Some(format!(
                "no mode pair or parametric mode in 2:1 resonance at {} Hz (frequency \
                 tolerance {} of the excitation frequency)",
                Shortest(f),
                Shortest(ResonanceOptions::default().frequency_tolerance)
            )),
        ),
    };
    let outcome = match threshold {
        Some(_) => Outcome::Found,
        None => Outcome::NoCoupling,
    };
    ThresholdReport {
        method: ThresholdMethod::Mms,
        frequency_hz: f,
        threshold_amplitude_m: threshold,
        outcome,
        reason,
        bracket_m: None,
        sway,
        details: ThresholdDetails::Resonance(Box::new(ResonanceDetails {
            theory: if parametric.is_some() {
                "parametric"
            } else {
                "pair"
            },
            pair: pair.filter(|_| parametric.is_none()),
            parametric,
        })),
    }
}

/// The threshold JSON of [`generic_threshold`] (the contract of
/// `carbody threshold`; [`generic_threshold_output`]).
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn generic_threshold_json<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    preset: &str,
    input: usize,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<Value, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    Ok(to_json_value(&generic_threshold_output(
        model, preset, input, request, report,
    )?))
}

/// The typed output of `carbody threshold` for [`generic_threshold`].
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn generic_threshold_output<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    preset: &str,
    input: usize,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<ThresholdOutput, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let name = M::INPUT_NAMES.get(input).copied().unwrap_or("?");
    let head = ThresholdHead {
        model: M::NAME,
        preset,
        params: param_values(model)?,
        excitation: ExcitationJson::harmonic(name),
        track: None,
    };
    Ok(ThresholdOutput::new(head, request, report))
}

pub(super) fn mms_method(
    model: &ThreeDof,
    r: &ThresholdRequest,
    sway: SwayMode,
) -> Result<ThresholdReport, SwayError> {
    let omega = 2.0 * PI * r.frequency_hz;
    let c = mms_coefficients(model, &sway, r.projection)?;
    let t = mms_threshold(&c, omega, r.detuning)?;
    let mut readings = Vec::with_capacity(4);
    for projection in [Projection::Exact, Projection::Literal] {
        for detuning in [Detuning::Consistent, Detuning::Literal] {
            let (a, reason) = match mms_coefficients(model, &sway, projection)
                .and_then(|c| Ok(mms_threshold(&c, omega, detuning)?))
            {
                Ok(Some(t)) => (Some(t.a0), None),
                Ok(None) => (None, Some("no quadratic coupling (a = 0)".to_owned())),
                Err(e) => (None, Some(e.to_string())),
            };
            readings.push(MmsReading {
                projection: projection_name(projection),
                detuning: detuning_name(detuning),
                threshold_amplitude_m: a,
                reason,
            });
        }
    }
    let sigma1 = omega - c.omega1();
    let details = MmsDetails {
        projection: projection_name(r.projection),
        detuning: detuning_name(r.detuning),
        threshold_forcing_m_s2: t.map(|t| t.forcing),
        saturated_relative_bounce_m: t.map(|t| t.saturated_a1),
        fold_amplitude_m: t.and_then(|t| t.fold.map(|f| f.a0)),
        sigma1_rad_s: sigma1,
        sigma2_rad_s: c.internal_detuning(),
        detuning_sum_rad_s: c.detuning_sum(omega, r.detuning),
        coefficients: c,
        readings,
    };
    let (threshold, outcome, reason) = match t {
        Some(t) => (Some(t.a0), Outcome::Found, None),
        None => (
            None,
            Outcome::NoCoupling,
            Some("no quadratic coupling (a = 0): the multiple-scales sway is never excited".into()),
        ),
    };
    Ok(ThresholdReport {
        method: ThresholdMethod::Mms,
        frequency_hz: r.frequency_hz,
        threshold_amplitude_m: threshold,
        outcome,
        reason,
        bracket_m: None,
        sway,
        details: ThresholdDetails::Mms(details),
    })
}
