//! Parameter studies of the threshold.

use super::*;

/// The excitation frequency of each point of a study.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum StudyFrequency {
    /// The same frequency (Hz) at every point.
    Fixed(f64),
    /// Twice the sway frequency of each point (the principal parametric
    /// resonance, moving with the parameter).
    AtResonance,
}

/// One point of a parameter study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyPoint {
    /// The parameter's value (SI).
    pub value: f64,
    /// `k_z` used (N/m): re-solved for 2:1 when the study re-tunes.
    pub k_z: f64,
    /// Excitation frequency (Hz).
    pub frequency_hz: Option<f64>,
    /// Bounce natural frequency (Hz).
    pub bounce_frequency_hz: Option<f64>,
    /// Sway natural frequency (Hz).
    pub sway_frequency_hz: Option<f64>,
    /// Sway radius (m/rad).
    pub sway_radius_m: Option<f64>,
    /// The threshold (m).
    pub threshold_amplitude_m: Option<f64>,
    /// Without a threshold: the sway is stable at every amplitude searched
    /// up to this one (m; the largest amplitude, or where the bounce
    /// response lost stability first), so a threshold, if any, lies above.
    pub no_threshold_below_m: Option<f64>,
    /// `found`, another [`Outcome`] name, or `failed`.
    pub outcome: String,
    /// Why there is no threshold.
    pub reason: Option<String>,
    /// Method floquet: the shooting residual of the orbit at the smallest
    /// unstable amplitude ([`FloquetDetails::orbit_residual`]).
    pub orbit_residual: Option<f64>,
    /// Its relative residual: at most the shooting tolerance.
    pub orbit_relative_residual: Option<f64>,
}

/// The threshold of `base` with parameter `name` set to each of `values`
/// (SI), in parallel (rayon; the points in the order of `values`, the
/// same whatever the number of threads). With `retune`, `k_z` is solved
/// again for the 2:1 condition at every point (unless `name` is `k_z`).
/// `template` gives the method and its settings; its frequency is
/// replaced by `frequency`. A point whose analysis fails (no sway mode, no
/// tuning) is recorded with outcome `failed` and the reason.
///
/// # Errors
/// [`SwayError::Param`] for an unknown parameter or a non-finite value,
/// [`SwayError::InvalidSetting`] for an empty study or invalid settings.
pub fn study(
    base: &ThreeDof,
    name: &str,
    values: &[f64],
    frequency: StudyFrequency,
    retune: bool,
    template: &ThresholdRequest,
) -> Result<Vec<StudyPoint>, SwayError> {
    if values.is_empty() {
        return Err(invalid("--vary", 0.0, "a study needs at least one value"));
    }
    if let StudyFrequency::Fixed(f) = frequency {
        check_positive("--frequency-hz", f)?;
    }
    // Unknown names and non-finite values are input errors, found before
    // any work.
    let mut probe = *base;
    for &v in values {
        probe.set_param(name, v)?;
    }
    let mut check = *template;
    check.frequency_hz = 1.0;
    check.validate()?;
    let retune = retune && name != "k_z";
    Ok(values
        .par_iter()
        .map(|&v| study_point(base, name, v, frequency, retune, template))
        .collect())
}

pub(super) fn study_point(
    base: &ThreeDof,
    name: &str,
    value: f64,
    frequency: StudyFrequency,
    retune: bool,
    template: &ThresholdRequest,
) -> StudyPoint {
    let mut model = *base;
    let mut point = StudyPoint {
        value,
        k_z: model.params.k_z,
        frequency_hz: None,
        bounce_frequency_hz: None,
        sway_frequency_hz: None,
        sway_radius_m: None,
        threshold_amplitude_m: None,
        no_threshold_below_m: None,
        outcome: "failed".into(),
        reason: None,
        orbit_residual: None,
        orbit_relative_residual: None,
    };
    let result = (|| -> Result<ThresholdReport, SwayError> {
        model.set_param(name, value)?;
        if retune {
            presets::retune(&mut model)?;
        }
        point.k_z = model.params.k_z;
        let sway = sway_mode(&model, template.sway)?;
        point.bounce_frequency_hz = Some(sway.bounce_frequency_hz);
        point.sway_frequency_hz = Some(sway.frequency_hz);
        point.sway_radius_m = Some(sway.rho_m);
        let f = match frequency {
            StudyFrequency::Fixed(f) => f,
            StudyFrequency::AtResonance => sway.resonance_hz(),
        };
        point.frequency_hz = Some(f);
        let mut request = *template;
        request.frequency_hz = f;
        threshold(&model, &request)
    })();
    let o = PointOutcome::of(result, template);
    point.threshold_amplitude_m = o.threshold;
    point.no_threshold_below_m = o.no_threshold_below;
    point.outcome = o.outcome;
    point.reason = o.reason;
    (point.orbit_residual, point.orbit_relative_residual) = o.residuals;
    point
}

/// What a study point records of its threshold run: the threshold, the
/// amplitude below which there is none (stable up to the maximum, or
/// bounce-unstable first), the outcome's name, the reason and the orbit
/// residuals; a run that failed records `failed` and its error.
struct PointOutcome {
    threshold: Option<f64>,
    no_threshold_below: Option<f64>,
    outcome: String,
    reason: Option<String>,
    residuals: (Option<f64>, Option<f64>),
}

impl PointOutcome {
    fn of(result: Result<ThresholdReport, SwayError>, template: &ThresholdRequest) -> Self {
        match result {
            Ok(r) => Self {
                threshold: r.threshold_amplitude_m,
                no_threshold_below: match r.outcome {
                    Outcome::StableUpToMax => Some(template.amplitude_max_m),
                    Outcome::BounceUnstable => r.bracket_m.map(|b| b[1]),
                    _ => None,
                },
                outcome: r.outcome.name().into(),
                residuals: orbit_residuals(&r),
                reason: r.reason,
            },
            Err(e) => Self {
                threshold: None,
                no_threshold_below: None,
                outcome: "failed".into(),
                reason: Some(e.to_string()),
                residuals: (None, None),
            },
        }
    }
}

/// The orbit residuals of a Floquet threshold (`None` for the other
/// methods).
fn orbit_residuals(r: &ThresholdReport) -> (Option<f64>, Option<f64>) {
    match &r.details {
        ThresholdDetails::Floquet(d) => (d.orbit_residual, d.orbit_relative_residual),
        _ => (None, None),
    }
}

/// The header of [`study_csv`] after the parameter's column.
pub const STUDY_CSV_COLUMNS: &str = "k_z,frequency_hz,bounce_frequency_hz,sway_frequency_hz,sway_radius_m,threshold_amplitude_m,no_threshold_below_m,outcome,reason";

/// A study as CSV: the parameter's name, then [`STUDY_CSV_COLUMNS`] (SI;
/// empty cells for missing values; the reason quoted).
pub fn study_csv(name: &str, points: &[StudyPoint]) -> String {
    let mut s = format!("{name},{STUDY_CSV_COLUMNS}\n");
    let opt = |v: Option<f64>| v.map(|v| Shortest(v).to_string()).unwrap_or_default();
    for p in points {
        let reason = p
            .reason
            .as_deref()
            .map(|r| format!("\"{}\"", r.replace('"', "\"\"")))
            .unwrap_or_default();
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            Shortest(p.value),
            Shortest(p.k_z),
            opt(p.frequency_hz),
            opt(p.bounce_frequency_hz),
            opt(p.sway_frequency_hz),
            opt(p.sway_radius_m),
            opt(p.threshold_amplitude_m),
            opt(p.no_threshold_below_m),
            p.outcome,
            reason
        ));
    }
    s
}

/// One point of a parameter study of any model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GenericStudyPoint {
    /// The parameter's value (SI).
    pub value: f64,
    /// Excitation frequency (Hz).
    pub frequency_hz: Option<f64>,
    /// Bounce natural frequency (Hz), for a model with a sway mode.
    pub bounce_frequency_hz: Option<f64>,
    /// Sway natural frequency (Hz), for a model with a sway mode.
    pub sway_frequency_hz: Option<f64>,
    /// Sway radius (m/rad), for a model with a sway mode.
    pub sway_radius_m: Option<f64>,
    /// The threshold, in the input's unit.
    pub threshold_amplitude: Option<f64>,
    /// Without a threshold: stable at every amplitude searched up to this.
    pub no_threshold_below: Option<f64>,
    /// `found`, another [`Outcome`] name, or `failed`.
    pub outcome: String,
    /// Why there is no threshold.
    pub reason: Option<String>,
    /// Method floquet: the shooting residual of the orbit at the smallest
    /// unstable amplitude ([`FloquetDetails::orbit_residual`]).
    pub orbit_residual: Option<f64>,
    /// Its relative residual: at most the shooting tolerance.
    pub orbit_relative_residual: Option<f64>,
}

/// The threshold ([`generic_threshold`], method Floquet or numerical) of
/// `base` with parameter `name` set to each of `values` (SI), under
/// `u = A cos(2 pi f t)` on its input `input`, in parallel (the points in
/// the order of `values`). [`StudyFrequency::AtResonance`] excites each
/// point at twice its own sway frequency, which needs the model's bounce,
/// lateral and roll roles. A point whose analysis fails is recorded with
/// outcome `failed` and the reason.
///
/// # Errors
/// [`SwayError::Param`] for an unknown parameter or a non-finite value,
/// [`SwayError::InvalidSetting`] for an empty study or invalid settings.
pub fn generic_study<M, const NQ: usize, const NX: usize, const NU: usize>(
    base: &M,
    input: usize,
    name: &str,
    values: &[f64],
    frequency: StudyFrequency,
    template: &ThresholdRequest,
) -> Result<Vec<GenericStudyPoint>, SwayError>
where
    M: Model<NQ, NX, NU> + Clone + Sync,
{
    check_generic_values(values, frequency)?;
    let mut probe = base.clone();
    for &v in values {
        probe.set_param(name, v)?;
    }
    check_generic_template(template)?;
    Ok(model_core::parallel::map_slice(values, |&value| {
        let mut point = GenericStudyPoint::unfinished(value);
        let result = (|| -> Result<ThresholdReport, SwayError> {
            let mut model = base.clone();
            model.set_param(name, value)?;
            let sway = sway_mode(&model, template.sway);
            if let Ok(s) = &sway {
                point.bounce_frequency_hz = Some(s.bounce_frequency_hz);
                point.sway_frequency_hz = Some(s.frequency_hz);
                point.sway_radius_m = Some(s.rho_m);
            }
            let f = match frequency {
                StudyFrequency::Fixed(f) => f,
                StudyFrequency::AtResonance => sway?.resonance_hz(),
            };
            point.frequency_hz = Some(f);
            let mut request = *template;
            request.frequency_hz = f;
            generic_threshold(&model, input, &request)
        })();
        point.finish(result, template);
        point
    }))
}

/// The checks of a generic study's values and frequency before the model
/// takes the values.
fn check_generic_values(values: &[f64], frequency: StudyFrequency) -> Result<(), SwayError> {
    if values.is_empty() {
        return Err(invalid("--vary", 0.0, "a study needs at least one value"));
    }
    if let StudyFrequency::Fixed(f) = frequency {
        check_positive("--frequency-hz", f)?;
    }
    Ok(())
}

/// The check of a generic study's search settings.
fn check_generic_template(template: &ThresholdRequest) -> Result<(), SwayError> {
    let mut check = *template;
    check.frequency_hz = 1.0;
    check.validate()
}

impl GenericStudyPoint {
    /// The point at `value` before its analysis: outcome `failed`,
    /// nothing known.
    fn unfinished(value: f64) -> Self {
        Self {
            value,
            frequency_hz: None,
            bounce_frequency_hz: None,
            sway_frequency_hz: None,
            sway_radius_m: None,
            threshold_amplitude: None,
            no_threshold_below: None,
            outcome: "failed".into(),
            reason: None,
            orbit_residual: None,
            orbit_relative_residual: None,
        }
    }

    /// Records the outcome of the point's threshold analysis.
    fn finish(&mut self, result: Result<ThresholdReport, SwayError>, template: &ThresholdRequest) {
        let o = PointOutcome::of(result, template);
        self.threshold_amplitude = o.threshold;
        self.no_threshold_below = o.no_threshold_below;
        self.outcome = o.outcome;
        self.reason = o.reason;
        (self.orbit_residual, self.orbit_relative_residual) = o.residuals;
    }
}
