//! The JSON outputs of the threshold analyses, as typed values: each
//! struct serializes to the keys of the contract, in its order.

use serde::ser::SerializeMap;

use super::*;

/// Values by name, serialized as a JSON object in their order (the
/// resolved parameters of a model, a mode shape by DOF), and read back
/// from one: a JSON object whose values are numbers, in its order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NamedValues(pub Vec<(String, f64)>);

impl NamedValues {
    /// `names` paired with `values` (the shorter of the two decides).
    pub fn zip<S: AsRef<str>>(names: &[S], values: &[f64]) -> Self {
        Self(
            names
                .iter()
                .zip(values)
                .map(|(n, v)| (n.as_ref().to_owned(), *v))
                .collect(),
        )
    }

    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }

    /// The values as a JSON object, name -> value in their order (the
    /// untyped `params` of the chart and ensemble metadata).
    pub fn to_json_value(&self) -> Value {
        to_json_value(self)
    }
}

impl<'de> serde::Deserialize<'de> for NamedValues {
    /// A JSON object of numbers, in its order. A value that is not a
    /// number and a name given twice are errors that name it.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(NamedValuesVisitor)
    }
}

struct NamedValuesVisitor;

impl<'de> serde::de::Visitor<'de> for NamedValuesVisitor {
    type Value = NamedValues;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("an object of numbers by name")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<NamedValues, A::Error> {
        use serde::de::Error as _;
        let mut out: Vec<(String, f64)> = Vec::with_capacity(map.size_hint().unwrap_or(0));
        while let Some(name) = map.next_key::<String>()? {
            let value = map
                .next_value::<Number>()
                .map_err(|e| A::Error::custom(format!("`{name}`: {e}")))?;
            if out.iter().any(|(n, _)| *n == name) {
                return Err(A::Error::custom(format!("`{name}` given twice")));
            }
            out.push((name, value.0));
        }
        Ok(NamedValues(out))
    }
}

/// One value of [`NamedValues`]: any JSON number.
struct Number(f64);

impl<'de> serde::Deserialize<'de> for Number {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Number;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Number, E> {
                Ok(Number(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Number, E> {
                Ok(Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Number, E> {
                Ok(Number(v as f64))
            }
        }
        d.deserialize_f64(V)
    }
}

impl Serialize for NamedValues {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// A typed output as a JSON value (`null` in the impossible case that it
/// does not serialize: every output here has string keys only).
pub(crate) fn to_json_value<T: Serialize + ?Sized>(v: &T) -> Value {
    serde_json::to_value(v).unwrap_or(Value::Null)
}

/// The `excitation` object of the threshold JSON: the input moved and the
/// form of its motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExcitationJson {
    /// The input (or inputs, comma-separated).
    pub input: String,
    /// Its motion, as a formula.
    pub form: String,
    /// The distances of the wheelsets from the first (m): a track only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheelset_distances_m: Option<[f64; 4]>,
    /// The phase lags `beta_k` of the wheelsets (rad): a track only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phase_lags_rad: Option<[f64; 4]>,
}

impl ExcitationJson {
    /// `input = A cos(2 pi f t)`.
    pub fn harmonic(input: &str) -> Self {
        Self {
            input: input.to_owned(),
            form: format!("{input} = A cos(2 pi f t)"),
            wheelset_distances_m: None,
            phase_lags_rad: None,
        }
    }
}

/// The `sway` object of the JSON outputs: the sway mode with its radius
/// and the bounce-to-sway frequency ratio.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwayJson {
    /// `lower-centre` or `upper-centre`.
    pub kind: &'static str,
    /// Signed sway radius `rho = y_c / theta_c` (m/rad).
    pub rho_m: f64,
    /// `|rho|` (m).
    pub radius_m: f64,
    /// Sway frequency (Hz).
    pub frequency_hz: f64,
    /// Bounce frequency (Hz).
    pub bounce_frequency_hz: f64,
    /// Bounce over sway frequency.
    pub frequency_ratio: f64,
}

impl From<&SwayMode> for SwayJson {
    fn from(s: &SwayMode) -> Self {
        Self {
            kind: kind_name(s.kind),
            rho_m: s.rho_m,
            radius_m: s.rho_m.abs(),
            frequency_hz: s.frequency_hz,
            bounce_frequency_hz: s.bounce_frequency_hz,
            frequency_ratio: s.bounce_frequency_hz / s.frequency_hz,
        }
    }
}

/// The sway mode as JSON.
pub fn sway_json(s: &SwayMode) -> Value {
    to_json_value(&SwayJson::from(s))
}

/// The resolved parameters of a model, name -> SI value, in declaration
/// order.
///
/// # Errors
/// [`SwayError::Param`] (not expected: the names are the model's own).
pub fn param_values<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<NamedValues, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let mut out = Vec::with_capacity(M::PARAMS.len());
    for p in M::PARAMS {
        out.push((p.name.to_owned(), model.param(p.name)?));
    }
    Ok(NamedValues(out))
}

/// The resolved parameters of a model as a JSON object, name -> SI value
/// ([`param_values`]).
///
/// # Errors
/// [`SwayError::Param`] (not expected: the names are the model's own).
#[deprecated(
    since = "0.1.0",
    note = "use the typed `param_values(model)` (and `NamedValues::to_json_value` where a \
            JSON value is needed)"
)]
pub fn params_json<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<Value, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    Ok(param_values(model)?.to_json_value())
}

/// The `settings` object of the threshold JSON: every key present for
/// every method, `null` where it does not apply to the method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThresholdSettings {
    /// RK4 steps per period (floquet).
    pub steps_per_period: Option<usize>,
    /// `h |lambda|max` limit of the step (floquet).
    pub max_h_lambda: Option<f64>,
    /// Relative shooting tolerance (floquet).
    pub shooting_tolerance: Option<f64>,
    /// Amplitudes of the first scan (floquet, numerical).
    pub scan_points: Option<usize>,
    /// Bisection tolerance, relative (floquet).
    pub relative_tolerance: Option<f64>,
    /// `exact` or `literal` (mms).
    pub projection: Option<&'static str>,
    /// `consistent` or `literal` (mms).
    pub detuning: Option<&'static str>,
    /// RK4 step (s, numerical).
    pub dt_s: Option<f64>,
    /// Run length (s, numerical).
    pub duration_s: Option<f64>,
    /// Start of the fitted windows (s, numerical).
    pub fit_from_s: Option<f64>,
    /// Refinements of the bracket (numerical).
    pub refine_rounds: Option<usize>,
    /// Amplitudes per refinement (numerical).
    pub refine_points: Option<usize>,
    /// Cap of the roll envelope over the initial roll (numerical).
    pub cap_factor: Option<f64>,
}

impl From<&ThresholdRequest> for ThresholdSettings {
    fn from(request: &ThresholdRequest) -> Self {
        let method = request.method;
        let o = &request.floquet;
        let n = &request.numerical;
        let floquet = method == ThresholdMethod::Floquet;
        let numerical = method == ThresholdMethod::Numerical;
        let mms = method == ThresholdMethod::Mms;
        Self {
            steps_per_period: floquet.then_some(o.floquet.steps_per_period),
            max_h_lambda: floquet.then_some(o.floquet.max_h_lambda),
            shooting_tolerance: floquet.then_some(o.floquet.tolerance),
            scan_points: match method {
                ThresholdMethod::Floquet => Some(o.scan_points),
                ThresholdMethod::Numerical => Some(n.scan_points),
                _ => None,
            },
            relative_tolerance: floquet.then_some(o.relative_tolerance),
            projection: mms.then_some(projection_name(request.projection)),
            detuning: mms.then_some(detuning_name(request.detuning)),
            dt_s: numerical.then_some(n.dt_s),
            duration_s: numerical.then_some(n.duration_s),
            fit_from_s: numerical.then_some(n.fit_from_s),
            refine_rounds: numerical.then_some(n.refine_rounds),
            refine_points: numerical.then_some(n.refine_points),
            cap_factor: numerical.then_some(n.cap_factor),
        }
    }
}

/// The `settings` object of the threshold JSON for `request`'s method
/// ([`ThresholdSettings`]).
pub fn settings_json(request: &ThresholdRequest) -> Value {
    to_json_value(&ThresholdSettings::from(request))
}

/// The JSON of `carbody threshold` (one contract for every method; see
/// the command's docs): every key is present for every method, `null`
/// where it does not apply ([`ThresholdOutput`]).
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn threshold_json(
    model: &ThreeDof,
    preset: &str,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<Value, SwayError> {
    Ok(to_json_value(&threshold_output(
        model, preset, request, report,
    )?))
}

/// The typed output of `carbody threshold` for the 3-DOF.
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn threshold_output(
    model: &ThreeDof,
    preset: &str,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<ThresholdOutput, SwayError> {
    let head = ThresholdHead {
        model: ThreeDof::NAME,
        preset,
        params: param_values(model)?,
        excitation: ExcitationJson::harmonic(ThreeDof::INPUT_NAMES[0]),
        track: None,
    };
    Ok(ThresholdOutput::new(head, request, report))
}

/// What the threshold JSON says about the model and its excitation.
pub(crate) struct ThresholdHead<'a> {
    /// Model name.
    pub model: &'static str,
    /// Preset name.
    pub preset: &'a str,
    /// Resolved parameters.
    pub params: NamedValues,
    /// The `excitation` object.
    pub excitation: ExcitationJson,
    /// The track's fields, placed after `frequency_hz`.
    pub track: Option<TrackJson>,
}

/// The fields of a sine track in the threshold JSON of the 10-DOF.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackJson {
    /// Speed (km/h).
    pub speed_kmh: f64,
    /// Wavelength `L = v / f` (m).
    pub wavelength_m: f64,
    /// All wheelsets in phase.
    pub in_phase: bool,
}

/// The `floquet` object of the threshold JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloquetJson {
    /// `sway` or `bounce`, the block that leaves the unit circle.
    pub unstable_block: Option<&'static str>,
    /// Largest sway-block `|multiplier|` below and above.
    pub sway_multipliers: Option<[f64; 2]>,
    /// Largest bounce-block `|multiplier|` below and above.
    pub bounce_multipliers: Option<[f64; 2]>,
    /// The DOFs of the critical Floquet vector.
    pub critical_dofs: Option<Vec<CriticalDof>>,
    /// The shooting residual of the orbit at the smallest unstable
    /// amplitude (state units).
    pub orbit_residual: Option<f64>,
    /// The same relative to the orbit's scale: at most
    /// `settings.shooting_tolerance`.
    pub orbit_relative_residual: Option<f64>,
    /// The analyses whose response escaped and that were run again with
    /// twice the steps per period; absent when none escaped, so that a
    /// search without escapes prints what it printed before the retries.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub retries: Vec<AnalysisRetry>,
}

/// The coefficients of Eq. 16 in the threshold JSON (physical units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MmsCoefficientsJson {
    /// Lever of the air springs' roll moment (m).
    pub lever_m: f64,
    /// Modal inertia of the sway (kg m^2).
    pub modal_inertia_kg_m2: f64,
    /// Bounce damping `mu1` (1/s).
    pub mu1_per_s: f64,
    /// Bounce frequency `omega1` (rad/s).
    pub omega1_rad_s: f64,
    /// Sway coupling `alpha2`.
    pub alpha2: f64,
    /// Sway damping `mu2` (1/s).
    pub mu2_per_s: f64,
    /// Sway frequency `omega2` (rad/s).
    pub omega2_rad_s: f64,
    /// Bounce coupling `alpha3`.
    pub alpha3: f64,
}

impl From<&MmsCoefficients> for MmsCoefficientsJson {
    fn from(c: &MmsCoefficients) -> Self {
        Self {
            lever_m: c.lever_m,
            modal_inertia_kg_m2: c.modal_inertia,
            mu1_per_s: c.mu1,
            omega1_rad_s: c.omega1(),
            alpha2: c.alpha2,
            mu2_per_s: c.mu2,
            omega2_rad_s: c.omega2(),
            alpha3: c.alpha3,
        }
    }
}

/// The `mms` object of the threshold JSON of the 3-DOF (Eq. 16 theory).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsJson {
    /// The threshold forcing `F_c = A_c w^2` (m/s^2).
    pub threshold_forcing_m_s2: Option<f64>,
    /// The saturated relative bounce amplitude (m).
    pub saturated_relative_bounce_m: Option<f64>,
    /// The fold of a subcritical onset (m).
    pub fold_amplitude_m: Option<f64>,
    /// `sigma1` (rad/s).
    pub sigma1_rad_s: f64,
    /// `sigma2` (rad/s).
    pub sigma2_rad_s: f64,
    /// The detuning used (rad/s).
    pub detuning_sum_rad_s: f64,
    /// The coefficients of Eq. 16.
    pub coefficients: MmsCoefficientsJson,
    /// The four readings.
    pub readings: Vec<MmsReading>,
}

/// The `mms` object of the threshold JSON: the 3-DOF's Eq. 16 theory or
/// the 2:1 finder's first-order theory of a generic model.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
#[non_exhaustive]
pub enum MmsOutput {
    /// The 3-DOF's theory.
    CarBody(MmsJson),
    /// The 2:1 finder's (`theory`, `pair`, `parametric`).
    Resonance(Box<ResonanceDetails>),
}

/// The `numerical` object of the threshold JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NumericalJson {
    /// Every run, by increasing amplitude.
    pub samples: Vec<GrowthSample>,
    /// `linear` or `midpoint`.
    pub interpolation: Option<&'static str>,
    /// How the runs start.
    pub initial_state: &'static str,
    /// How the envelope is measured.
    pub envelope: &'static str,
}

/// The output of `carbody threshold`, key for key in the order of the
/// contract (the command's docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdOutput {
    /// Model name.
    pub model: &'static str,
    /// Preset name.
    pub preset: String,
    /// Resolved parameters.
    pub params: NamedValues,
    /// `mms`, `floquet` or `numerical`.
    pub method: &'static str,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// The track of the 10-DOF (its keys, flattened; absent otherwise).
    #[serde(flatten)]
    pub track: Option<TrackJson>,
    /// The excitation.
    pub excitation: ExcitationJson,
    /// Smallest amplitude searched.
    pub amplitude_min_m: f64,
    /// Largest amplitude searched.
    pub amplitude_max_m: f64,
    /// Initial roll (rad); `None` for mms.
    pub initial_roll_rad: Option<f64>,
    /// The threshold.
    pub threshold_amplitude_m: Option<f64>,
    /// The final bracket.
    pub bracket_m: Option<[f64; 2]>,
    /// The outcome's name.
    pub outcome: &'static str,
    /// Why there is no threshold.
    pub reason: Option<String>,
    /// Largest `|multiplier|` at the largest stable amplitude.
    pub max_multiplier_below: Option<f64>,
    /// The same at the smallest unstable amplitude.
    pub max_multiplier_above: Option<f64>,
    /// Where the response escaped.
    pub escape_amplitude_m: Option<f64>,
    /// The largest stable amplitude below an escape.
    pub last_stable_amplitude_m: Option<f64>,
    /// Analyses or runs performed.
    pub evaluations: Option<usize>,
    /// The settings.
    pub settings: ThresholdSettings,
    /// The sway mode.
    pub sway: SwayJson,
    /// Floquet details.
    pub floquet: Option<FloquetJson>,
    /// Multiple-scales details.
    pub mms: Option<MmsOutput>,
    /// Numerical details.
    pub numerical: Option<NumericalJson>,
}

impl ThresholdOutput {
    /// The output of `report` (computed for `request`) with `head`.
    pub(crate) fn new(
        head: ThresholdHead<'_>,
        request: &ThresholdRequest,
        report: &ThresholdReport,
    ) -> Self {
        let method = report.method;
        let mut out = Self {
            model: head.model,
            preset: head.preset.to_owned(),
            params: head.params,
            method: method.name(),
            frequency_hz: report.frequency_hz,
            track: head.track,
            excitation: head.excitation,
            amplitude_min_m: request.amplitude_min_m,
            amplitude_max_m: request.amplitude_max_m,
            initial_roll_rad: (method != ThresholdMethod::Mms).then_some(request.initial_roll_rad),
            threshold_amplitude_m: report.threshold_amplitude_m,
            bracket_m: report.bracket_m,
            outcome: report.outcome.name(),
            reason: report.reason.clone(),
            max_multiplier_below: None,
            max_multiplier_above: None,
            escape_amplitude_m: None,
            last_stable_amplitude_m: None,
            evaluations: None,
            settings: ThresholdSettings::from(request),
            sway: SwayJson::from(&report.sway),
            floquet: None,
            mms: None,
            numerical: None,
        };
        match &report.details {
            ThresholdDetails::Floquet(d) => {
                out.max_multiplier_below = d.max_multiplier_below;
                out.max_multiplier_above = d.max_multiplier_above;
                out.escape_amplitude_m = d.escape_amplitude_m;
                out.last_stable_amplitude_m = d.last_stable_amplitude_m;
                out.evaluations = d.evaluations;
                out.floquet = Some(FloquetJson {
                    unstable_block: d.unstable_block,
                    sway_multipliers: d.sway_multipliers,
                    bounce_multipliers: d.bounce_multipliers,
                    critical_dofs: d.critical_dofs.clone(),
                    orbit_residual: d.orbit_residual,
                    orbit_relative_residual: d.orbit_relative_residual,
                    retries: d.retries.clone(),
                });
            }
            ThresholdDetails::Numerical(d) => {
                out.escape_amplitude_m = d.escape_amplitude_m;
                out.last_stable_amplitude_m = d.last_stable_amplitude_m;
                out.evaluations = Some(d.samples.len());
                out.numerical = Some(NumericalJson {
                    samples: d.samples.clone(),
                    interpolation: d.interpolation,
                    initial_state: "rest with theta_c = initial_roll_rad and y_c = rho \
                                    initial_roll_rad (along the sway mode)",
                    envelope: "half peak-to-peak theta_c over windows of two excitation periods",
                });
            }
            ThresholdDetails::Resonance(d) => {
                out.mms = Some(MmsOutput::Resonance(d.clone()));
            }
            ThresholdDetails::Mms(d) => {
                out.mms = Some(MmsOutput::CarBody(MmsJson {
                    threshold_forcing_m_s2: d.threshold_forcing_m_s2,
                    saturated_relative_bounce_m: d.saturated_relative_bounce_m,
                    fold_amplitude_m: d.fold_amplitude_m,
                    sigma1_rad_s: d.sigma1_rad_s,
                    sigma2_rad_s: d.sigma2_rad_s,
                    detuning_sum_rad_s: d.detuning_sum_rad_s,
                    coefficients: MmsCoefficientsJson::from(&d.coefficients),
                    readings: d.readings.clone(),
                }));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    use super::*;

    #[test]
    fn named_values_round_trip_through_json_in_order() {
        let values = NamedValues(vec![
            ("m_c".to_owned(), 56_000.0),
            ("a".to_owned(), 4.13e6),
            ("h".to_owned(), 0.6),
            ("k_arb".to_owned(), -1.5e-300),
            ("c_y".to_owned(), 0.1 + 0.2),
        ]);
        let text = match serde_json::to_string(&values) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        assert!(
            text.starts_with(r#"{"m_c":56000.0,"a":4130000.0,"h":0.6,"#),
            "{text}"
        );
        let back: NamedValues = match serde_json::from_str(&text) {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(back, values);
        // Through a JSON value, as the chart metadata holds them; integers
        // are numbers too.
        let value = values.to_json_value();
        assert_eq!(NamedValues::deserialize(&value).ok(), Some(values));
        let ints: Result<NamedValues, _> = serde_json::from_str(r#"{"n": 3, "m": -2}"#);
        assert_eq!(ints.ok(), Some(NamedValues::zip(&["n", "m"], &[3.0, -2.0])));
    }

    #[test]
    fn named_values_reject_what_is_not_a_number() {
        let err = |text: &str| match serde_json::from_str::<NamedValues>(text) {
            Ok(v) => panic!("{text} read as {v:?}"),
            Err(e) => e.to_string(),
        };
        let e = err(r#"{"m_c": 56000.0, "h": "tall"}"#);
        assert!(e.contains("`h`") && e.contains("expected a number"), "{e}");
        let e = err(r#"{"h": null}"#);
        assert!(e.contains("`h`") && e.contains("expected a number"), "{e}");
        let e = err(r#"{"h": 1.0, "h": 2.0}"#);
        assert!(e.contains("`h` given twice"), "{e}");
        let e = err("[1.0, 2.0]");
        assert!(e.contains("an object of numbers by name"), "{e}");
    }
}
