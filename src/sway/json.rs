//! The JSON outputs of the threshold analyses.

use super::*;

/// The excitation text of the JSON outputs.
pub(super) fn excitation_json() -> Value {
    let input = ThreeDof::INPUT_NAMES[0];
    json!({"input": input, "form": format!("{input} = A cos(2 pi f t)")})
}

/// The sway mode as JSON.
pub fn sway_json(s: &SwayMode) -> Value {
    json!({
        "kind": kind_name(s.kind),
        "rho_m": s.rho_m,
        "radius_m": s.rho_m.abs(),
        "frequency_hz": s.frequency_hz,
        "bounce_frequency_hz": s.bounce_frequency_hz,
        "frequency_ratio": s.bounce_frequency_hz / s.frequency_hz,
    })
}

/// The resolved parameters of a model as a JSON object, name -> SI value.
///
/// # Errors
/// [`SwayError::Param`] (not expected: the names are the model's own).
pub fn params_json<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<Value, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let mut map = serde_json::Map::new();
    for p in M::PARAMS {
        map.insert(p.name.to_owned(), json!(model.param(p.name)?));
    }
    Ok(Value::Object(map))
}

/// The `settings` object of the threshold JSON for `request`'s method:
/// every key present, `null` where it does not apply to the method.
pub fn settings_json(request: &ThresholdRequest) -> Value {
    let method = request.method;
    let o = &request.floquet;
    let n = &request.numerical;
    let only = |m: ThresholdMethod, v: Value| if method == m { v } else { Value::Null };
    let floquet = |v| only(ThresholdMethod::Floquet, v);
    let numerical = |v| only(ThresholdMethod::Numerical, v);
    let mms = |v| only(ThresholdMethod::Mms, v);
    json!({
        "steps_per_period": floquet(json!(o.floquet.steps_per_period)),
        "max_h_lambda": floquet(json!(o.floquet.max_h_lambda)),
        "shooting_tolerance": floquet(json!(o.floquet.tolerance)),
        "scan_points": match method {
            ThresholdMethod::Floquet => json!(o.scan_points),
            ThresholdMethod::Numerical => json!(n.scan_points),
            _ => Value::Null,
        },
        "relative_tolerance": floquet(json!(o.relative_tolerance)),
        "projection": mms(json!(projection_name(request.projection))),
        "detuning": mms(json!(detuning_name(request.detuning))),
        "dt_s": numerical(json!(n.dt_s)),
        "duration_s": numerical(json!(n.duration_s)),
        "fit_from_s": numerical(json!(n.fit_from_s)),
        "refine_rounds": numerical(json!(n.refine_rounds)),
        "refine_points": numerical(json!(n.refine_points)),
        "cap_factor": numerical(json!(n.cap_factor)),
    })
}

/// The JSON of `carbody threshold` (one contract for every method; see
/// the command's docs): every key is present for every method, `null`
/// where it does not apply.
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn threshold_json(
    model: &ThreeDof,
    preset: &str,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<Value, SwayError> {
    let head = ThresholdHead {
        model: ThreeDof::NAME,
        preset,
        params: params_json(model)?,
        excitation: excitation_json(),
        extra: Vec::new(),
    };
    Ok(threshold_json_of(head, request, report))
}

/// What the threshold JSON says about the model and its excitation.
pub(crate) struct ThresholdHead<'a> {
    /// Model name.
    pub model: &'static str,
    /// Preset name.
    pub preset: &'a str,
    /// Resolved parameters.
    pub params: Value,
    /// The `excitation` object.
    pub excitation: Value,
    /// Further fields of this kind of excitation, placed after
    /// `frequency_hz`.
    pub extra: Vec<(&'static str, Value)>,
}

/// The threshold JSON of [`threshold_json`] for any model and excitation.
pub(crate) fn threshold_json_of(
    head: ThresholdHead<'_>,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Value {
    let null = Value::Null;
    let (mut below, mut above, mut escape, mut last_stable, mut evaluations) = (
        null.clone(),
        null.clone(),
        null.clone(),
        null.clone(),
        null.clone(),
    );
    let (mut mms, mut numerical, mut floquet_json) = (null.clone(), null.clone(), null.clone());
    let method = report.method;
    match &report.details {
        ThresholdDetails::Floquet(d) => {
            below = json!(d.max_multiplier_below);
            above = json!(d.max_multiplier_above);
            escape = json!(d.escape_amplitude_m);
            last_stable = json!(d.last_stable_amplitude_m);
            evaluations = json!(d.evaluations);
            floquet_json = json!({
                "unstable_block": d.unstable_block,
                "sway_multipliers": d.sway_multipliers,
                "bounce_multipliers": d.bounce_multipliers,
                "critical_dofs": d.critical_dofs,
            });
        }
        ThresholdDetails::Numerical(d) => {
            escape = json!(d.escape_amplitude_m);
            last_stable = json!(d.last_stable_amplitude_m);
            evaluations = json!(d.samples.len());
            numerical = json!({
                "samples": d.samples,
                "interpolation": d.interpolation,
                "initial_state": "rest with theta_c = initial_roll_rad and y_c = rho initial_roll_rad (along the sway mode)",
                "envelope": "half peak-to-peak theta_c over windows of two excitation periods",
            });
        }
        ThresholdDetails::Resonance(d) => {
            mms = json!({
                "theory": d.theory,
                "pair": d.pair,
                "parametric": d.parametric,
            });
        }
        ThresholdDetails::Mms(d) => {
            mms = json!({
                "threshold_forcing_m_s2": d.threshold_forcing_m_s2,
                "saturated_relative_bounce_m": d.saturated_relative_bounce_m,
                "fold_amplitude_m": d.fold_amplitude_m,
                "sigma1_rad_s": d.sigma1_rad_s,
                "sigma2_rad_s": d.sigma2_rad_s,
                "detuning_sum_rad_s": d.detuning_sum_rad_s,
                "coefficients": {
                    "lever_m": d.coefficients.lever_m,
                    "modal_inertia_kg_m2": d.coefficients.modal_inertia,
                    "mu1_per_s": d.coefficients.mu1,
                    "omega1_rad_s": d.coefficients.omega1(),
                    "alpha2": d.coefficients.alpha2,
                    "mu2_per_s": d.coefficients.mu2,
                    "omega2_rad_s": d.coefficients.omega2(),
                    "alpha3": d.coefficients.alpha3,
                },
                "readings": d.readings,
            });
        }
    }
    let initial_roll = if method == ThresholdMethod::Mms {
        null.clone()
    } else {
        json!(request.initial_roll_rad)
    };
    let mut out = serde_json::Map::new();
    out.insert("model".into(), json!(head.model));
    out.insert("preset".into(), json!(head.preset));
    out.insert("params".into(), head.params);
    out.insert("method".into(), json!(method.name()));
    out.insert("frequency_hz".into(), json!(report.frequency_hz));
    for (k, v) in head.extra {
        out.insert(k.into(), v);
    }
    out.insert("excitation".into(), head.excitation);
    let rest = json!({
        "amplitude_min_m": request.amplitude_min_m,
        "amplitude_max_m": request.amplitude_max_m,
        "initial_roll_rad": initial_roll,
        "threshold_amplitude_m": report.threshold_amplitude_m,
        "bracket_m": report.bracket_m,
        "outcome": report.outcome.name(),
        "reason": report.reason,
        "max_multiplier_below": below,
        "max_multiplier_above": above,
        "escape_amplitude_m": escape,
        "last_stable_amplitude_m": last_stable,
        "evaluations": evaluations,
        "settings": settings_json(request),
        "sway": sway_json(&report.sway),
        "floquet": floquet_json,
        "mms": mms,
        "numerical": numerical,
    });
    if let Value::Object(rest) = rest {
        out.extend(rest);
    }
    Value::Object(out)
}
