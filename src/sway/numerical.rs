//! The numerical threshold search: growth rates of the roll envelope in long RK4 runs.

use super::*;
use model_core::number::Shortest;

/// `n >= 2` equally spaced values from `lo` to `hi`, ends exact.
pub(super) fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let m = (n.max(2) - 1) as f64;
    (0..n.max(2))
        .map(|i| match i {
            0 => lo,
            _ if i + 1 == n.max(2) => hi,
            _ => (lo * (m - i as f64) + hi * i as f64) / m,
        })
        .collect()
}

/// Least-squares slope of `ln a` against `t` over `pts` (`(t, a)`, every
/// `a > 0`); `None` with fewer than 3 points. The growth-rate fit of the
/// numerical method; public for the crate's tests.
#[doc(hidden)]
pub fn log_slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 3 || pts.iter().any(|p| !(p.1 > 0.0 && p.1.is_finite())) {
        return None;
    }
    let n = pts.len() as f64;
    let tm = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let ym = pts.iter().map(|p| p.1.ln()).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - tm) * (p.1.ln() - ym)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - tm).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Steps per period `ceil(T / dt)` and the step `T / n` (s).
pub(super) fn period_steps(period: f64, dt: f64) -> Result<(usize, f64), SwayError> {
    let n = (period / dt - 1e-9).ceil();
    if !(1.0..1e9).contains(&n) {
        return Err(invalid(
            "--dt-s",
            dt,
            format!("gives no usable number of steps in the period {period} s"),
        ));
    }
    Ok((n as usize, period / n))
}

/// One numerical run of the threshold method under `excitation` of
/// period `period` (s) from `x0`: the envelope of the roll (state
/// `roll`) per window of two periods, its growth rate (module docs).
#[allow(clippy::too_many_arguments)]
pub(super) fn growth_sample<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    excitation: &E,
    period: f64,
    amplitude: f64,
    x0: &SVector<f64, NX>,
    roll: usize,
    roll0: f64,
    s: &NumericalSettings,
) -> Result<GrowthSample, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let (n, h) = period_steps(period, s.dt_s)?;
    let per_window = 2 * n;
    let window = 2.0 * period;
    let windows = (s.duration_s / window + 1e-9).floor() as usize;
    let cap = s.cap_factor * roll0.abs();
    let floor = DECAYED_ROLL_FRACTION * roll0.abs();
    let mut x = *x0;
    let mut envelope: Vec<(f64, f64)> = Vec::with_capacity(windows);
    let mut cap_reached = None;
    let mut escaped = None;
    let mut t_end = 0.0;
    'windows: for k in 0..windows {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let first = k * per_window;
        for j in 0..per_window {
            let t = (first + j) as f64 * h;
            let th = x[roll];
            lo = lo.min(th);
            hi = hi.max(th);
            rk4_step_inplace(model, excitation, t, &mut x, h);
        }
        t_end = (first + per_window) as f64 * h;
        if x.iter().any(|v| !v.is_finite()) {
            escaped = Some(format!("non-finite state before t = {t_end} s"));
            break 'windows;
        }
        let amp = 0.5 * (hi - lo);
        envelope.push((k as f64 * window + 0.5 * window, amp));
        if amp > cap {
            cap_reached = Some(t_end);
            break;
        }
    }
    let rate = if escaped.is_some() {
        None
    } else if let Some(tc) = cap_reached {
        let pts: Vec<(f64, f64)> = envelope
            .iter()
            .copied()
            .filter(|p| p.0 >= 0.5 * tc)
            .collect();
        log_slope(&pts)
    } else {
        let pts: Vec<(f64, f64)> = envelope
            .iter()
            .copied()
            .filter(|p| p.0 >= s.fit_from_s && p.1 > floor)
            .collect();
        log_slope(&pts)
    };
    let grows = escaped.is_none() && (cap_reached.is_some() || rate.is_some_and(|r| r > 0.0));
    Ok(GrowthSample {
        amplitude_m: amplitude,
        growth_rate_per_s: rate,
        grows,
        cap_reached_s: cap_reached,
        final_roll_rad: envelope.last().map_or(f64::NAN, |p| p.1),
        t_end_s: t_end,
        escaped,
    })
}

/// The runs of a numerical search (in parallel) at `amplitudes`.
pub(super) fn growth_samples<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    drive: &Drive<'_, M, F, NX>,
    r: &ThresholdRequest,
    amplitudes: &[f64],
) -> Result<Vec<GrowthSample>, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E + Sync,
{
    model_core::parallel::try_map_slice(amplitudes, |&a| {
        growth_sample(
            drive.model,
            &(drive.family)(a),
            drive.period,
            a,
            &drive.x0,
            drive.roll,
            r.initial_roll_rad,
            &r.numerical,
        )
    })
}

/// What the runs of a numerical search integrate: `model` under
/// `family(A)` of period `period` (s) from `x0`, the roll being state
/// `roll`.
pub(super) struct Drive<'m, M, F, const NX: usize> {
    model: &'m M,
    family: F,
    period: f64,
    x0: SVector<f64, NX>,
    roll: usize,
}

/// The first sample in amplitude order that grows or escapes.
pub(super) fn first_change(samples: &[GrowthSample]) -> Option<usize> {
    samples.iter().position(|s| s.grows || s.escaped.is_some())
}

/// The numerical threshold (module docs) of `model` under the excitations
/// `family(A)` of period `period` (s), each run from
/// [`seeded_rest_state`] with `r.initial_roll_rad` along `sway`; the
/// report carries `r.frequency_hz`.
pub(crate) fn numerical_search<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    family: F,
    period: f64,
    r: &ThresholdRequest,
    sway: SwayMode,
) -> Result<ThresholdReport, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E + Sync,
{
    check_windows(r, period)?;
    let x0 = seeded_rest_state(model, &sway, r.initial_roll_rad)?;
    let roll = M::state_index("theta_c").ok_or_else(|| no_roll(sway.kind))?;
    let drive = Drive {
        model,
        family,
        period,
        x0,
        roll,
    };
    let sample = |amplitudes: &[f64]| growth_samples(&drive, r, amplitudes);
    search_growth(r, sway, &sample)
}

/// The windows of `r.numerical` after the fit start: at least 3 of two
/// periods `period` (s).
fn check_windows(r: &ThresholdRequest, period: f64) -> Result<(), SwayError> {
    let s = r.numerical;
    let window = 2.0 * period;
    if s.duration_s - s.fit_from_s < 3.0 * window {
        return Err(invalid(
            "--duration-s",
            s.duration_s,
            format!(
                "leaves fewer than 3 windows of two excitation periods ({window} s each) after \
                 `--fit-from-s` ({} s) to fit the growth rate",
                s.fit_from_s
            ),
        ));
    }
    Ok(())
}

fn no_roll(kind: SwayKind) -> SwayError {
    SwayError::NoSwayMode {
        kind: kind_name(kind),
        detail: ": the model lacks `theta_c`".into(),
    }
}

/// Runs the model at the amplitudes it is given.
type Sampler<'a> = dyn Fn(&[f64]) -> Result<Vec<GrowthSample>, SwayError> + 'a;

/// The scan and the refinement of a numerical search (module docs),
/// `sample` running the model at the amplitudes it is given.
fn search_growth(
    r: &ThresholdRequest,
    sway: SwayMode,
    sample: &Sampler<'_>,
) -> Result<ThresholdReport, SwayError> {
    let s = r.numerical;
    let scan = linspace(r.amplitude_min_m, r.amplitude_max_m, s.scan_points);
    let mut all = sample(&scan)?;
    let mut current = all.clone();
    let mut details = NumericalDetails {
        settings: s,
        initial_roll_rad: r.initial_roll_rad,
        samples: Vec::new(),
        interpolation: None,
        escape_amplitude_m: None,
        last_stable_amplitude_m: None,
    };
    let report = |threshold,
                  outcome,
                  reason,
                  bracket,
                  mut details: NumericalDetails,
                  mut all: Vec<GrowthSample>| {
        model_core::order::sort_by(&mut all, |a: &GrowthSample, b: &GrowthSample| {
            a.amplitude_m.total_cmp(&b.amplitude_m)
        });
        details.samples = all;
        ThresholdReport {
            method: ThresholdMethod::Numerical,
            frequency_hz: r.frequency_hz,
            threshold_amplitude_m: threshold,
            outcome,
            reason,
            bracket_m: bracket,
            sway,
            details: ThresholdDetails::Numerical(details),
        }
    };
    let escape = |k: usize, set: &[GrowthSample], mut details: NumericalDetails| {
        let amplitude = set[k].amplitude_m;
        details.escape_amplitude_m = Some(amplitude);
        details.last_stable_amplitude_m = k.checked_sub(1).map(|i| set[i].amplitude_m);
        let why = set[k].escaped.clone().unwrap_or_default();
        (
            Some(format!(
                "the forced response escapes at {} m before any growth of the sway \
                 was seen: {why}",
                Shortest(amplitude)
            )),
            details,
        )
    };
    let Some(k) = first_change(&current) else {
        let last = current.last().map_or(f64::NAN, |c| c.amplitude_m);
        let reason = format!(
            "the sway decays at every amplitude up to the largest {last} m; raise --amplitude-max-m"
        );
        return Ok(report(
            None,
            Outcome::StableUpToMax,
            Some(reason),
            None,
            details,
            all,
        ));
    };
    if current[k].escaped.is_some() {
        let (reason, details) = escape(k, &current, details);
        return Ok(report(
            None,
            Outcome::ResponseEscapes,
            reason,
            None,
            details,
            all,
        ));
    }
    if k == 0 {
        let reason = format!(
            "the sway already grows at the smallest amplitude {} m; lower --amplitude-min-m",
            current[0].amplitude_m
        );
        return Ok(report(
            None,
            Outcome::UnstableAtMin,
            Some(reason),
            None,
            details,
            all,
        ));
    }
    let (mut lo, mut hi) = (current[k - 1].clone(), current[k].clone());
    for _ in 0..s.refine_rounds {
        let inner: Vec<f64> = (1..=s.refine_points)
            .map(|j| {
                lo.amplitude_m
                    + (hi.amplitude_m - lo.amplitude_m) * j as f64 / (s.refine_points + 1) as f64
            })
            .collect();
        let fresh = sample(&inner)?;
        all.extend(fresh.iter().cloned());
        current = std::iter::once(lo.clone())
            .chain(fresh)
            .chain(std::iter::once(hi.clone()))
            .collect();
        // `lo` neither grows nor escapes, `hi` grows: a change exists.
        let k = first_change(&current).unwrap_or(current.len() - 1);
        if current[k].escaped.is_some() {
            let (reason, details) = escape(k, &current, details);
            return Ok(report(
                None,
                Outcome::ResponseEscapes,
                reason,
                None,
                details,
                all,
            ));
        }
        let k = k.max(1);
        lo = current[k - 1].clone();
        hi = current[k].clone();
    }
    let (a_lo, a_hi) = (lo.amplitude_m, hi.amplitude_m);
    let estimate = match (lo.growth_rate_per_s, hi.growth_rate_per_s, hi.cap_reached_s) {
        (Some(r_lo), Some(r_hi), None) if r_lo <= 0.0 && r_hi > 0.0 => {
            details.interpolation = Some("linear");
            a_lo - r_lo * (a_hi - a_lo) / (r_hi - r_lo)
        }
        _ => {
            details.interpolation = Some("midpoint");
            0.5 * (a_lo + a_hi)
        }
    };
    Ok(report(
        Some(estimate),
        Outcome::Found,
        None,
        Some([a_lo, a_hi]),
        details,
        all,
    ))
}
