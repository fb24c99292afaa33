//! Secs. 3-4, Figs. 6-9 and Conclusion 2: the sway threshold by three
//! methods, the multiple-scales response against the excitation
//! amplitude (Fig. 6), numerical sweeps over frequency (Fig. 7) and
//! amplitude (Fig. 8) beside the multiple-scales curves, time histories
//! (Fig. 9), and parameter studies of the threshold.
//!
//! Figs. 6-8 also show the branches found by numerical continuation
//! ([`super::continued`]): the forced response and, from each of its
//! period doublings, the swaying (period-2T) branch, stable solid and
//! unstable dashed, the period doublings marked. A table compares the
//! period doublings with the Floquet and multiple-scales thresholds, and
//! the swaying branch with the multiple-scales coupled branch and the RK4
//! steady states of Fig. 8.
//!
//! Everything is computed for the `tuned` preset (`a = 4.13e6 N/m^2`,
//! `k_z` solved for the 2:1 condition the analysis assumes) at its bounce
//! natural frequency, where the paper puts Fig. 6 (`sigma1 = 0`). Every
//! numerical run starts at rest with a roll of `1e-4` rad along the
//! lower-centre sway mode (`y_c = rho theta_c`; `theta_c = y_c = 0` is
//! invariant and would never sway).

use model_core::analysis::{Detuning, Parameter, Projection, SwayKind, SweepDirection};
use model_core::number::{shortest, Shortest};

use super::continued::{self, Response};
use super::{sig, Claim, Context, ReproduceError, SectionReport, Status};
use crate::figures::{LinePlot, Series, SeriesStyle};
use crate::models::ThreeDof;
use crate::presets;
use crate::sway::{
    self, MmsRow, NumericalSettings, Quantity, StudyFrequency, StudyPoint, SwayMode, SweepOver,
    SweepRow, SweepSettings, ThresholdDetails, ThresholdMethod, ThresholdReport, ThresholdRequest,
    TimeHistory,
};

const SECTION: &str = "sway";
const PRESET: &str = "tuned";
/// The paper's threshold (Sec. 3, Conclusion 2), m.
const PAPER_THRESHOLD_M: f64 = 3.1e-3;
/// The paper's amplitude of Figs. 7-9, m.
const PAPER_AMPLITUDE_M: f64 = 4.5e-3;
/// A clearly supercritical amplitude for the tuned preset, m.
#[doc(hidden)]
pub const LARGE_AMPLITUDE_M: f64 = 8e-3;
/// The initial roll of every numerical run, rad.
const SEED_RAD: f64 = 1e-4;
/// Largest amplitude of Figs. 6 and 8, m.
#[doc(hidden)]
pub const FIG_MAX_AMPLITUDE_M: f64 = 12e-3;
/// A sway counts as excited when its roll exceeds this times the seed.
const EXCITED_FACTOR: f64 = 10.0;

fn fail(e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::analysis(SECTION, e)
}

/// Grid sizes and run lengths, full or quick. An implementation detail of
/// the section; public (with the fields the tests read) for the crate's
/// tests.
#[doc(hidden)]
#[derive(Debug)]
pub struct Grids {
    numerical: NumericalSettings,
    numerical_range_m: (f64, f64),
    fig6_points: usize,
    /// Number of frequencies of the sweeps of Fig. 7.
    pub fig7_points: usize,
    fig7_half_span_hz: f64,
    /// Number of amplitudes of the sweep of Fig. 8.
    pub fig8_points: usize,
    /// Settings of every sweep.
    pub sweep: SweepSettings,
    fig9_duration_s: f64,
    fig9_every: usize,
    study_points: usize,
}

impl Grids {
    /// The quick grids with `quick`, else the full ones.
    pub fn new(quick: bool) -> Self {
        let sweep = SweepSettings {
            initial_roll_rad: SEED_RAD,
            ..SweepSettings::default()
        };
        if quick {
            Self {
                numerical: NumericalSettings {
                    dt_s: 2e-3,
                    duration_s: 900.0,
                    fit_from_s: 500.0,
                    scan_points: 4,
                    refine_rounds: 1,
                    refine_points: 3,
                    ..NumericalSettings::default()
                },
                numerical_range_m: (2e-3, 8e-3),
                fig6_points: 61,
                fig7_points: 9,
                fig7_half_span_hz: 0.008,
                fig8_points: 7,
                sweep: SweepSettings {
                    max_time_s: 1500.0,
                    ..sweep
                },
                fig9_duration_s: 2500.0,
                fig9_every: 50,
                study_points: 4,
            }
        } else {
            Self {
                numerical: NumericalSettings::default(),
                numerical_range_m: (0.0, FIG_MAX_AMPLITUDE_M),
                fig6_points: 241,
                fig7_points: 41,
                fig7_half_span_hz: 0.015,
                fig8_points: 25,
                sweep: SweepSettings {
                    max_time_s: 3000.0,
                    ..sweep
                },
                fig9_duration_s: 3000.0,
                fig9_every: 50,
                study_points: 9,
            }
        }
    }
}

/// `n` (at least 2) evenly spaced values from `a` to `b`, both ends exact.
#[doc(hidden)]
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    let m = (n.max(2) - 1) as f64;
    (0..n.max(2))
        .map(|i| match i {
            0 => a,
            _ if i + 1 == n.max(2) => b,
            _ => (a * (m - i as f64) + b * i as f64) / m,
        })
        .collect()
}

fn mm(x: f64) -> String {
    format!("{} mm", sig(1e3 * x, 4))
}

fn opt_mm(x: Option<f64>) -> String {
    x.map_or_else(|| "none".to_owned(), mm)
}

/// `tag` of an amplitude for file names: `4_5mm`, `8mm`.
#[doc(hidden)]
pub fn tag(a: f64) -> String {
    let hundredths = (1e5 * a).round() / 100.0;
    format!("{hundredths}mm").replace('.', "_")
}

/// The section (module docs).
///
/// # Errors
/// [`ReproduceError`] from the analyses or the writes.
pub fn run(ctx: &Context) -> Result<SectionReport, ReproduceError> {
    let mut report = SectionReport::new(SECTION);
    let grids = Grids::new(ctx.quick);
    let model = presets::three_dof(PRESET).map_err(fail)?;
    let mode = sway::sway_mode(&model, SwayKind::LowerCentre).map_err(fail)?;
    let f_b = mode.bounce_frequency_hz;
    report.notes.push(format!(
        "Preset `{PRESET}`: k_z = {} N/m, bounce {} Hz, lower-centre sway {} Hz (ratio {}), \
         sway radius rho = {} m. All runs excite z0 = A cos(2 pi f t) at f = {} Hz unless \
         stated, and start at rest with theta_c = {SEED_RAD} rad, y_c = rho theta_c.",
        sig(model.params.k_z, 6),
        sig(f_b, 6),
        sig(mode.frequency_hz, 6),
        sig(f_b / mode.frequency_hz, 6),
        sig(mode.rho_m, 4),
        sig(f_b, 6),
    ));

    ctx.say("[reproduce] sway: thresholds ...");
    let th = thresholds(ctx, &mut report, &model, &mode, &grids)?;
    ctx.say("[reproduce] sway: continuation ...");
    let (by_amplitude, by_frequency) = continuation(ctx, &mut report, &model, f_b, &grids)?;
    ctx.say("[reproduce] sway: Figs. 6 and 8 ...");
    let fig6 = fig6(ctx, &mut report, &model, f_b, &grids, &by_amplitude)?;
    let fig8_rows = fig8(
        ctx,
        &mut report,
        &model,
        f_b,
        &grids,
        &fig6,
        &th,
        &by_amplitude,
    )?;
    ctx.say("[reproduce] sway: Fig. 7 ...");
    fig7(ctx, &mut report, &model, f_b, &grids, &by_frequency)?;
    let started = std::time::Instant::now();
    let frequency: Vec<(f64, &Response)> = by_frequency.iter().map(|(a, r)| (*a, r)).collect();
    let table = continued::comparison_table(
        &model,
        &by_amplitude,
        &frequency,
        &[
            PAPER_AMPLITUDE_M,
            LARGE_AMPLITUDE_M,
            10e-3,
            FIG_MAX_AMPLITUDE_M,
        ],
        &fig8_rows,
        grids.sweep.rel_tol,
        EXCITED_FACTOR * SEED_RAD,
        SECTION,
    )?;
    report.tables.push(table);
    report.notes.push(format!(
        "The comparison table below: {} s (the Floquet threshold searches at the period \
         doublings' frequencies, bisected to {:e} relative, and the continued orbits at the \
         check amplitudes). The RK4 sweep points stop when every amplitude changes by less \
         than {:e} per window of two periods; where the sway settles slowly that leaves a \
         drift of a few 1e-3, the size of their differences to the continued orbits (runs \
         settled to 1e-6, in the bump-stops section, agree with them to about 1e-4).",
        sig(started.elapsed().as_secs_f64(), 2),
        continued::FLOQUET_TOLERANCE,
        grids.sweep.rel_tol
    ));
    ctx.say("[reproduce] sway: Fig. 9 ...");
    fig9(ctx, &mut report, &model, f_b, &grids, &th)?;
    ctx.say("[reproduce] sway: parameter studies ...");
    studies(ctx, &mut report, &model, &grids)?;
    paper_preset_note(&mut report)?;
    Ok(report)
}

/// The thresholds used by the later parts of the section.
struct Thresholds {
    mms: ThresholdReport,
    floquet: ThresholdReport,
}

impl Thresholds {
    fn floquet_m(&self) -> f64 {
        self.floquet.threshold_amplitude_m.unwrap_or(f64::NAN)
    }
}

fn thresholds(
    ctx: &Context,
    report: &mut SectionReport,
    model: &ThreeDof,
    mode: &SwayMode,
    grids: &Grids,
) -> Result<Thresholds, ReproduceError> {
    let f_b = mode.bounce_frequency_hz;
    let mut req = ThresholdRequest::new(ThresholdMethod::Mms, f_b);
    let mms = sway::threshold(model, &req).map_err(fail)?;
    req.projection = Projection::Literal;
    let literal = sway::threshold(model, &req).map_err(fail)?;
    let floquet = sway::threshold(model, &ThresholdRequest::new(ThresholdMethod::Floquet, f_b))
        .map_err(fail)?;
    let mut nreq = ThresholdRequest::new(ThresholdMethod::Numerical, f_b);
    nreq.initial_roll_rad = SEED_RAD;
    nreq.amplitude_min_m = grids.numerical_range_m.0;
    nreq.amplitude_max_m = grids.numerical_range_m.1;
    nreq.numerical = grids.numerical;
    let numerical = sway::threshold(model, &nreq).map_err(fail)?;

    let mut csv = String::from("method,projection,detuning,threshold_amplitude_m,outcome,reason\n");
    if let ThresholdDetails::Mms(d) = &mms.details {
        for r in &d.readings {
            csv.push_str(&format!(
                "mms,{},{},{},{},{}\n",
                r.projection,
                r.detuning,
                r.threshold_amplitude_m.map(shortest).unwrap_or_default(),
                if r.threshold_amplitude_m.is_some() {
                    "found"
                } else {
                    "none"
                },
                r.reason.as_deref().unwrap_or("").replace(',', ";")
            ));
        }
    }
    for r in [&floquet, &numerical] {
        csv.push_str(&format!(
            "{},,,{},{},{}\n",
            r.method.name(),
            r.threshold_amplitude_m.map(shortest).unwrap_or_default(),
            r.outcome.name(),
            r.reason.as_deref().unwrap_or("").replace(',', ";")
        ));
    }
    ctx.write(report, "thresholds.csv", csv.as_bytes())?;
    if let ThresholdDetails::Numerical(d) = &numerical.details {
        let mut s = String::from(
            "amplitude_m,growth_rate_per_s,grows,cap_reached_s,final_roll_rad,t_end_s,escaped\n",
        );
        for g in &d.samples {
            s.push_str(&format!(
                "{},{},{},{},{},{},{}\n",
                Shortest(g.amplitude_m),
                g.growth_rate_per_s.map(shortest).unwrap_or_default(),
                g.grows,
                g.cap_reached_s.map(shortest).unwrap_or_default(),
                Shortest(g.final_roll_rad),
                Shortest(g.t_end_s),
                g.escaped.as_deref().unwrap_or("").replace(',', ";")
            ));
        }
        ctx.write(report, "threshold_numerical_runs.csv", s.as_bytes())?;
        let pts: Vec<(f64, f64)> = d
            .samples
            .iter()
            .filter_map(|g| g.growth_rate_per_s.map(|r| (1e3 * g.amplitude_m, r)))
            .collect();
        let plot = LinePlot::new(
            format!(
                "3-DOF ({PRESET}): roll envelope growth rate at f = {} Hz",
                sig(f_b, 6)
            ),
            "bogie frame bounce amplitude A [mm]",
            "growth rate of the roll envelope [1/s]",
        )
        .series(Series::points("RK4 runs", pts))
        .series(Series::line(
            "zero",
            vec![
                (1e3 * grids.numerical_range_m.0, 0.0),
                (1e3 * grids.numerical_range_m.1, 0.0),
            ],
        ));
        ctx.figure(report, "threshold_growth_rates", &plot)?;
    }

    let within = |a: Option<f64>| a.is_some_and(|a| (a / PAPER_THRESHOLD_M - 1.0).abs() <= 0.1);
    let status = |a: Option<f64>| {
        if within(a) {
            Status::Reproduced
        } else {
            Status::Differs
        }
    };
    let common = format!(
        "preset `{PRESET}` at its bounce frequency {} Hz (sigma1 = 0, sigma2 = 0); the paper \
         states neither its k_z nor the units of Eq. 7's quadratic coefficient, so its 3.1 mm \
         belongs to another parameter set",
        sig(f_b, 6)
    );
    let fl = floquet.threshold_amplitude_m;
    let second = match (mms.threshold_amplitude_m, fl) {
        (Some(m), Some(f)) => format!(
            "; the first-order MMS is {} % below Floquet: it neglects the second-order bending \
             of the bounce backbone and the mean bounce that detunes the sway (about 10 % for a \
             sway radius of {} m)",
            sig(100.0 * (1.0 - m / f), 2),
            sig(mode.rho_m, 3)
        ),
        _ => String::new(),
    };
    report.claims.push(Claim {
        id: "threshold_3_1_mm_mms_exact".into(),
        claim: "the lateral motion is excited above a bogie frame bounce amplitude of 3.1 mm (MMS, Eq. 38, Fig. 6)".into(),
        paper: "3.1 mm".into(),
        computed: format!("{} (MMS, exact projection, consistent detuning)", opt_mm(mms.threshold_amplitude_m)),
        status: status(mms.threshold_amplitude_m),
        criterion: "within 10 % of 3.1 mm".into(),
        reason: format!("{common}{second}"),
        preset: PRESET.into(),
    });
    let (lit_w2, exact_w2) = match (&literal.details, &mms.details) {
        (ThresholdDetails::Mms(l), ThresholdDetails::Mms(e)) => (
            l.coefficients.omega2() / (2.0 * std::f64::consts::PI),
            e.coefficients.omega2() / (2.0 * std::f64::consts::PI),
        ),
        _ => (f64::NAN, f64::NAN),
    };
    report.claims.push(Claim {
        id: "threshold_3_1_mm_mms_literal".into(),
        claim: "the same threshold with the paper's printed Eqs. 14/15 (lever R1 + h)".into(),
        paper: "3.1 mm".into(),
        computed: format!("{} (MMS, literal projection)", opt_mm(literal.threshold_amplitude_m)),
        status: status(literal.threshold_amplitude_m),
        criterion: "within 10 % of 3.1 mm".into(),
        reason: format!(
            "{common}; the printed lever R1 + h (the exact one is R1 - h) projects the sway at {} Hz \
             instead of the modal {} Hz, far from 2:1 with the bounce, so the threshold becomes \
             that of a detuned resonance",
            sig(lit_w2, 4),
            sig(exact_w2, 4)
        ),
        preset: PRESET.into(),
    });
    let fl_reason = match &floquet.details {
        ThresholdDetails::Floquet(d) => format!(
            "largest Floquet multiplier of the periodic response crosses 1 (bracket {:?} m, \
             {} analyses, {} RK4 steps per period)",
            floquet.bracket_m.unwrap_or([f64::NAN; 2]),
            d.evaluations.unwrap_or(0),
            d.steps_per_period
        ),
        _ => String::new(),
    };
    report.claims.push(Claim {
        id: "threshold_3_1_mm_floquet".into(),
        claim: "the same threshold from the stability of the periodic response (Floquet)".into(),
        paper: "3.1 mm".into(),
        computed: opt_mm(fl),
        status: status(fl),
        criterion: "within 10 % of 3.1 mm".into(),
        reason: format!("{common}; {fl_reason}"),
        preset: PRESET.into(),
    });
    let nu = numerical.threshold_amplitude_m;
    let agreement = match (nu, fl) {
        (Some(n), Some(f)) => format!(
            "; it agrees with Floquet to {} %",
            sig(100.0 * (n / f - 1.0).abs(), 2)
        ),
        _ => String::new(),
    };
    let n = &grids.numerical;
    report.claims.push(Claim {
        id: "threshold_3_1_mm_numerical".into(),
        claim: "the same threshold from long RK4 runs (zero of the roll envelope growth rate)"
            .into(),
        paper: "3.1 mm".into(),
        computed: opt_mm(nu),
        status: status(nu),
        criterion: "within 10 % of 3.1 mm".into(),
        reason: format!(
            "{common}; runs of {} s with {} ms steps from rest with theta_c = {SEED_RAD} rad along \
             the sway mode, rate fitted after {} s, bracket {:?} m interpolated{agreement}",
            n.duration_s,
            1e3 * n.dt_s,
            n.fit_from_s,
            numerical.bracket_m.unwrap_or([f64::NAN; 2])
        ),
        preset: PRESET.into(),
    });
    report.notes.push(format!(
        "Thresholds at {} Hz: MMS exact {}, MMS literal projection {}, Floquet {}, numerical {} \
         (thresholds.csv; the four MMS readings, exact/literal projection x consistent/literal \
         detuning, are listed there: at exact 2:1 tuning and sigma1 = 0 the two detunings agree).",
        sig(f_b, 6),
        opt_mm(mms.threshold_amplitude_m),
        opt_mm(literal.threshold_amplitude_m),
        opt_mm(fl),
        opt_mm(nu)
    ));
    Ok(Thresholds { mms, floquet })
}

/// The continued branches of Figs. 6-8: the amplitude response at the
/// bounce frequency up to the largest amplitude of Figs. 6 and 8, the
/// frequency responses of Fig. 7 at 4.5 and 8 mm over its range, each
/// with the swaying branches from its period doublings.
fn continuation(
    ctx: &Context,
    report: &mut SectionReport,
    model: &ThreeDof,
    f_b: f64,
    grids: &Grids,
) -> Result<(Response, Vec<(f64, Response)>), ReproduceError> {
    let by_amplitude = continued::response(
        model,
        Parameter::Amplitude,
        1e-3,
        FIG_MAX_AMPLITUDE_M,
        f_b,
        SECTION,
    )?;
    ctx.write(
        report,
        "fig8_continuation.csv",
        continued::branches_csv(&by_amplitude).as_bytes(),
    )?;
    ctx.write(
        report,
        "fig8_continuation_bifurcations.csv",
        continued::bifurcations_csv(&by_amplitude).as_bytes(),
    )?;
    report.notes.push(format!(
        "Continuation (Figs. 6 and 8) in the amplitude from 1 to {} mm at f = {} Hz, from rest \
         with theta_c = {SEED_RAD} rad: {} (fig8_continuation.csv; the same branches are drawn \
         in Figs. 6 and 8, stable solid, unstable dashed).",
        sig(1e3 * FIG_MAX_AMPLITUDE_M, 3),
        sig(f_b, 17),
        continued::summary(&by_amplitude)
    ));
    let span = grids.fig7_half_span_hz;
    let mut by_frequency = Vec::new();
    for amp in [PAPER_AMPLITUDE_M, LARGE_AMPLITUDE_M] {
        let r = continued::response(
            model,
            Parameter::Frequency,
            f_b - span,
            f_b + span,
            amp,
            SECTION,
        )?;
        let t = tag(amp);
        ctx.write(
            report,
            &format!("fig7_{t}_continuation.csv"),
            continued::branches_csv(&r).as_bytes(),
        )?;
        ctx.write(
            report,
            &format!("fig7_{t}_continuation_bifurcations.csv"),
            continued::bifurcations_csv(&r).as_bytes(),
        )?;
        report.notes.push(format!(
            "Continuation (Fig. 7) in the frequency from {} to {} Hz at A = {} mm: {} \
             (fig7_{t}_continuation.csv).",
            sig(f_b - span, 8),
            sig(f_b + span, 8),
            sig(1e3 * amp, 3),
            continued::summary(&r)
        ));
        by_frequency.push((amp, r));
    }
    Ok((by_amplitude, by_frequency))
}

fn fig6(
    ctx: &Context,
    report: &mut SectionReport,
    model: &ThreeDof,
    f_b: f64,
    grids: &Grids,
    branches: &Response,
) -> Result<Vec<MmsRow>, ReproduceError> {
    let amps = linspace(0.0, FIG_MAX_AMPLITUDE_M, grids.fig6_points);
    let rows = sway::mms_curve(
        model,
        SwayKind::LowerCentre,
        Projection::Exact,
        Detuning::Consistent,
        SweepOver::Amplitude,
        &amps,
        f_b,
    )
    .map_err(fail)?;
    ctx.write(report, "fig6_mms.csv", sway::mms_csv(&rows).as_bytes())?;
    for q in Quantity::ALL {
        let plot = sway::mms_figure(
            &format!(
                "Fig. 6: MMS response vs excitation amplitude, f = {} Hz ({PRESET}), and continuation",
                sig(f_b, 6)
            ),
            SweepOver::Amplitude,
            q,
            &rows,
        );
        let plot = continued::add_to_figure(plot, SweepOver::Amplitude, q, branches);
        ctx.figure(report, &format!("fig6_{}", q.stem()), &plot)?;
    }
    Ok(rows)
}

fn sweep_rows(
    model: &ThreeDof,
    over: SweepOver,
    values: &[f64],
    fixed: f64,
    settings: &SweepSettings,
) -> Result<Vec<SweepRow>, ReproduceError> {
    sway::sweep(
        model,
        over,
        values,
        fixed,
        &[SweepDirection::Up, SweepDirection::Down],
        SwayKind::LowerCentre,
        settings,
        &|| {},
    )
    .map_err(fail)
}

fn excited(r: &SweepRow) -> bool {
    r.roll_rad > EXCITED_FACTOR * SEED_RAD
}

#[allow(clippy::too_many_arguments)]
fn fig8(
    ctx: &Context,
    report: &mut SectionReport,
    model: &ThreeDof,
    f_b: f64,
    grids: &Grids,
    mms: &[MmsRow],
    th: &Thresholds,
    branches: &Response,
) -> Result<Vec<SweepRow>, ReproduceError> {
    let amps = linspace(0.0, FIG_MAX_AMPLITUDE_M, grids.fig8_points);
    let rows = sweep_rows(model, SweepOver::Amplitude, &amps, f_b, &grids.sweep)?;
    ctx.write(
        report,
        "fig8.csv",
        sway::sweep_csv(&rows, SEED_RAD).as_bytes(),
    )?;
    for q in Quantity::ALL {
        let plot = sway::sweep_figure(
            &format!(
                "Fig. 8: response vs excitation amplitude, f = {} Hz, RK4 sweeps, MMS, continuation",
                sig(f_b, 6)
            ),
            SweepOver::Amplitude,
            q,
            &rows,
            mms,
        );
        let plot = continued::add_to_figure(plot, SweepOver::Amplitude, q, branches);
        ctx.figure(report, &format!("fig8_{}", q.stem()), &plot)?;
    }
    let unconverged = rows.iter().filter(|r| !r.converged).count();
    report.notes.push(format!(
        "Fig. 8: {} RK4 points up and down (each from the previous point's final state, at most \
         {} s, dt {} ms), {unconverged} not converged (flagged in fig8.csv; near the threshold the \
         sway grows or decays at rates near zero). The MMS curves are fig6_mms.csv.",
        rows.len(),
        grids.sweep.max_time_s,
        1e3 * grids.sweep.dt_s
    ));

    // Saturation: the converged swaying points well above the threshold.
    let floquet = th.floquet_m();
    let above: Vec<&SweepRow> = rows
        .iter()
        .filter(|r| r.converged && excited(r) && r.amplitude_m >= 1.2 * floquet)
        .collect();
    let mms_sat = match &th.mms.details {
        ThresholdDetails::Mms(d) => d.saturated_relative_bounce_m,
        _ => None,
    };
    let mms_plus: Vec<f64> = mms
        .iter()
        .filter_map(|r| r.plus.map(|p| p.relative_bounce_m))
        .collect();
    let mms_flat = mms_plus.len() >= 2
        && mms_plus.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            / mms_plus.iter().cloned().fold(f64::INFINITY, f64::min)
            - 1.0
            < 1e-9;
    let (computed, status, reason) = if above.len() >= 2 {
        let b: Vec<f64> = above.iter().map(|r| r.relative_bounce_m).collect();
        let a: Vec<f64> = above.iter().map(|r| r.amplitude_m).collect();
        let bmax = b.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let bmin = b.iter().cloned().fold(f64::INFINITY, f64::min);
        let amax = a.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let amin = a.iter().cloned().fold(f64::INFINITY, f64::min);
        let spread = bmax / bmin - 1.0;
        let growth = amax / amin;
        // b ~ A^p over the range: p = 1 for the single-mode response.
        let p = (bmax / bmin).ln() / growth.ln();
        let status = if p < 0.5 && growth >= 1.3 && mms_flat {
            Status::Reproduced
        } else if p < 1.0 {
            Status::Partly
        } else {
            Status::Differs
        };
        (
            format!(
                "RK4: relative bounce {} to {} over A = {} to {} ({} converged swaying points; \
                 a spread of {} %, b ~ A^{} where the single-mode response has A^1); MMS: \
                 constant {} above the threshold",
                mm(bmin),
                mm(bmax),
                mm(amin),
                mm(amax),
                above.len(),
                sig(100.0 * spread, 2),
                sig(p, 2),
                opt_mm(mms_sat)
            ),
            status,
            "the coupled-branch a1 = (2 w2 / alpha3) sqrt(mu2^2 + S^2) does not depend on the \
             forcing at first order; numerically it drifts with the second-order mean bounce, \
             which detunes the sway as a2 grows"
                .to_owned(),
        )
    } else {
        (
            format!(
                "{} converged swaying RK4 points at A >= 1.2 x the Floquet threshold; MMS constant {}",
                above.len(),
                opt_mm(mms_sat)
            ),
            Status::Partly,
            "too few converged RK4 points above the threshold to test the saturation numerically"
                .to_owned(),
        )
    };
    report.claims.push(Claim {
        id: "relative_bounce_saturates".into(),
        claim: "above the threshold the relative bounce between car body and bogie frame stays constant (saturation, Fig. 6)".into(),
        paper: "constant relative bounce amplitude above 3.1 mm".into(),
        computed,
        status,
        criterion: "MMS coupled-branch a1 constant; the converged swaying RK4 points at A >= 1.2 x the Floquet threshold, over a range of A of at least 1.3x, fit b ~ A^p with p < 0.5".into(),
        reason,
        preset: PRESET.into(),
    });

    // Roll and lateral grow with the excitation.
    // One converged swaying point per amplitude (the first found, up
    // before down).
    let mut up: Vec<&SweepRow> = Vec::new();
    for r in &above {
        if !up.iter().any(|u| u.amplitude_m == r.amplitude_m) {
            up.push(r);
        }
    }
    up.sort_by(|a, b| a.amplitude_m.total_cmp(&b.amplitude_m));
    let rk_growing = up.len() >= 2
        && up
            .windows(2)
            .all(|w| w[1].lateral_m > w[0].lateral_m && w[1].roll_rad > w[0].roll_rad);
    let mms_lat: Vec<f64> = mms
        .iter()
        .filter_map(|r| r.plus.map(|p| p.lateral_m))
        .collect();
    let mms_growing = mms_lat.len() >= 2 && mms_lat.windows(2).all(|w| w[1] > w[0]);
    let at = |a: f64| {
        mms.iter()
            .min_by(|x, y| {
                (x.amplitude_m - a)
                    .abs()
                    .total_cmp(&(y.amplitude_m - a).abs())
            })
            .and_then(|r| r.plus)
    };
    let lat8 = at(LARGE_AMPLITUDE_M);
    let lat12 = at(FIG_MAX_AMPLITUDE_M);
    report.claims.push(Claim {
        id: "lateral_grows_with_excitation".into(),
        claim: "as the excitation grows beyond the threshold the lateral (and roll) amplitude grows (Fig. 6)".into(),
        paper: "lateral amplitude increases with the excitation amplitude".into(),
        computed: format!(
            "MMS lateral {} at 8 mm, {} at 12 mm ({}); RK4 lateral and roll {} over {} amplitudes with a converged sway",
            opt_mm(lat8.map(|b| b.lateral_m)),
            opt_mm(lat12.map(|b| b.lateral_m)),
            if mms_growing { "increasing" } else { "not monotone" },
            if rk_growing { "increasing" } else { "not monotone" },
            up.len()
        ),
        status: match (mms_growing, rk_growing) {
            (true, true) => Status::Reproduced,
            (false, false) => Status::Differs,
            _ => Status::Partly,
        },
        criterion: "strictly increasing with A along the MMS coupled branch and over the converged swaying RK4 points (either direction) at A >= 1.2 x the Floquet threshold".into(),
        reason: "a2^2 = -P1 + sqrt((2F / alpha2)^2 - P2^2) grows with the forcing F".into(),
        preset: PRESET.into(),
    });

    // The MMS steady state at 8 mm against RK4.
    // The down sweep arrives from the swaying state; the up sweep is the
    // fallback.
    let at8 = |dir: &str| {
        rows.iter().find(|r| {
            r.direction == dir
                && (r.amplitude_m - LARGE_AMPLITUDE_M).abs() < 1e-12
                && r.converged
                && excited(r)
        })
    };
    let rk = at8("down").or_else(|| at8("up"));
    let mms8 = sway::mms_curve(
        model,
        SwayKind::LowerCentre,
        Projection::Exact,
        Detuning::Consistent,
        SweepOver::Amplitude,
        &[LARGE_AMPLITUDE_M],
        f_b,
    )
    .map_err(fail)?;
    let plus = mms8.first().and_then(|r| r.plus);
    let (computed, status) = match (rk, plus) {
        (Some(r), Some(p)) => {
            let rel = [
                r.relative_bounce_m / p.relative_bounce_m - 1.0,
                r.roll_rad / p.roll_rad - 1.0,
                r.lateral_m / p.lateral_m - 1.0,
            ];
            let worst = rel.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            (
                format!(
                    "MMS: relative bounce {}, roll {} rad, lateral {}; RK4 ({} sweep): {}, {} rad, {} \
                     (largest difference {} %)",
                    mm(p.relative_bounce_m),
                    sig(p.roll_rad, 3),
                    mm(p.lateral_m),
                    r.direction,
                    mm(r.relative_bounce_m),
                    sig(r.roll_rad, 3),
                    mm(r.lateral_m),
                    sig(100.0 * worst, 2)
                ),
                if worst <= 0.1 {
                    Status::Reproduced
                } else {
                    Status::Partly
                },
            )
        }
        (None, Some(p)) => (
            format!(
                "MMS: relative bounce {}, roll {} rad, lateral {}; no converged swaying RK4 point at 8 mm",
                mm(p.relative_bounce_m),
                sig(p.roll_rad, 3),
                mm(p.lateral_m)
            ),
            Status::Partly,
        ),
        _ => ("no MMS coupled branch at 8 mm".into(), Status::Differs),
    };
    report.claims.push(Claim {
        id: "mms_matches_rk4_8_mm".into(),
        claim: "the numerical (RK4) solution validates the analytical steady state (Sec. 4, Figs. 7-8)".into(),
        paper: "RK4 and MMS agree".into(),
        computed,
        status,
        criterion: "RK4 harmonic amplitudes (z_c - z0 at f, theta_c and y_c at f/2) within 10 % of the MMS coupled branch at 8 mm".into(),
        reason: "the first-order MMS neglects second-order terms of about 10 % here (backbone bending, mean bounce)".into(),
        preset: PRESET.into(),
    });
    Ok(rows)
}

fn fig7(
    ctx: &Context,
    report: &mut SectionReport,
    model: &ThreeDof,
    f_b: f64,
    grids: &Grids,
    branches: &[(f64, Response)],
) -> Result<(), ReproduceError> {
    let span = grids.fig7_half_span_hz;
    let freqs = linspace(f_b - span, f_b + span, grids.fig7_points);
    let fine = linspace(f_b - span, f_b + span, 10 * (grids.fig7_points - 1) + 1);
    for amp in [PAPER_AMPLITUDE_M, LARGE_AMPLITUDE_M] {
        let t = tag(amp);
        let rows = sweep_rows(model, SweepOver::Frequency, &freqs, amp, &grids.sweep)?;
        let mms = sway::mms_curve(
            model,
            SwayKind::LowerCentre,
            Projection::Exact,
            Detuning::Consistent,
            SweepOver::Frequency,
            &fine,
            amp,
        )
        .map_err(fail)?;
        ctx.write(
            report,
            &format!("fig7_{t}.csv"),
            sway::sweep_csv(&rows, SEED_RAD).as_bytes(),
        )?;
        ctx.write(
            report,
            &format!("fig7_{t}_mms.csv"),
            sway::mms_csv(&mms).as_bytes(),
        )?;
        for q in Quantity::ALL {
            let plot = sway::sweep_figure(
                &format!(
                    "Fig. 7: response vs excitation frequency, A = {} mm, RK4 sweeps, MMS, continuation",
                    sig(1e3 * amp, 3)
                ),
                SweepOver::Frequency,
                q,
                &rows,
                &mms,
            );
            let plot = match branches.iter().find(|(a, _)| *a == amp) {
                Some((_, r)) => continued::add_to_figure(plot, SweepOver::Frequency, q, r),
                None => plot,
            };
            ctx.figure(report, &format!("fig7_{t}_{}", q.stem()), &plot)?;
        }
        // The band where the sway is excited.
        let band = |pred: &dyn Fn(&SweepRow) -> bool| {
            let fs: Vec<f64> = rows
                .iter()
                .filter(|r| pred(r))
                .map(|r| r.frequency_hz)
                .collect();
            (
                fs.iter().cloned().fold(f64::INFINITY, f64::min),
                fs.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            )
        };
        let (lo, hi) = band(&excited);
        let mms_f: Vec<f64> = mms
            .iter()
            .filter(|r| r.plus.is_some_and(|p| p.stable))
            .map(|r| r.frequency_hz)
            .collect();
        let (mlo, mhi) = (
            mms_f.iter().cloned().fold(f64::INFINITY, f64::min),
            mms_f.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        );
        let hysteresis: Vec<f64> = freqs
            .iter()
            .filter(|f| {
                let pick = |d: &str| {
                    rows.iter()
                        .find(|r| r.direction == d && r.frequency_hz == **f)
                        .map(excited)
                };
                matches!((pick("up"), pick("down")), (Some(a), Some(b)) if a != b)
            })
            .copied()
            .collect();
        let unconverged = rows.iter().filter(|r| !r.converged).count();
        let band_text = |lo: f64, hi: f64| {
            if lo.is_finite() {
                format!(
                    "{} to {} Hz ({} Hz wide)",
                    sig(lo, 6),
                    sig(hi, 6),
                    sig(hi - lo, 2)
                )
            } else {
                "none".to_owned()
            }
        };
        report.notes.push(format!(
            "Fig. 7 at A = {} mm: {} frequencies from {} to {} Hz, up and down; sway excited \
             (RK4 roll > {} rad) at {}; MMS coupled branch stable at {}; up and down differ at \
             {} frequencies{}; {unconverged} points not converged.",
            sig(1e3 * amp, 3),
            freqs.len(),
            sig(f_b - span, 6),
            sig(f_b + span, 6),
            EXCITED_FACTOR * SEED_RAD,
            band_text(lo, hi),
            band_text(mlo, mhi),
            hysteresis.len(),
            if hysteresis.is_empty() {
                String::new()
            } else {
                format!(
                    " ({})",
                    hysteresis
                        .iter()
                        .map(|f| sig(*f, 6))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        ));
        if amp == LARGE_AMPLITUDE_M {
            let inside = lo.is_finite() && lo > freqs[0] && hi < freqs[freqs.len() - 1];
            let narrow = lo.is_finite() && hi - lo < 0.02 * f_b;
            report.claims.push(Claim {
                id: "narrow_excitation_band".into(),
                claim: "the frequency band that excites the parametric resonance is narrow (Conclusion 2, Fig. 7)".into(),
                paper: "narrow band near twice the sway frequency".into(),
                computed: format!(
                    "at A = 8 mm: RK4 {}, MMS {} (around {} Hz = 2 x the sway frequency)",
                    band_text(lo, hi),
                    band_text(mlo, mhi),
                    sig(f_b, 6)
                ),
                status: if narrow && inside {
                    Status::Reproduced
                } else if lo.is_finite() {
                    Status::Partly
                } else {
                    Status::Differs
                },
                criterion: "the RK4 band is narrower than 2 % of the bounce frequency and ends inside the sweep".into(),
                reason: "the threshold rises with the detuning as sqrt(mu2^2 + S^2) sqrt(mu1^2 + 4 sigma1^2), and mu2 of the lightly damped sway is small".into(),
                preset: PRESET.into(),
            });
        }
    }
    Ok(())
}

/// What a time history shows, against the paper's description of Fig. 9.
struct Behaviour {
    bounce_first: bool,
    roll_grows: bool,
    bounce_decreases: bool,
    steady: bool,
    text: String,
}

fn behaviour(h: &TimeHistory) -> Behaviour {
    let env = &h.envelope;
    let n = env.len();
    let rb_max = env
        .iter()
        .map(|e| e.relative_bounce_m)
        .fold(0.0f64, f64::max);
    let t_rb = env
        .iter()
        .find(|e| e.relative_bounce_m >= 0.9 * rb_max)
        .map_or(f64::NAN, |e| e.t_s);
    let t_roll = env
        .iter()
        .find(|e| e.roll_rad >= EXCITED_FACTOR * SEED_RAD)
        .map(|e| e.t_s);
    let last = env.last().copied();
    let final_rb = last.map_or(f64::NAN, |e| e.relative_bounce_m);
    let final_roll = last.map_or(f64::NAN, |e| e.roll_rad);
    let final_lat = last.map_or(f64::NAN, |e| e.lateral_m);
    let tail = &env[n - (n / 10).max(2).min(n)..];
    let spread = |f: &dyn Fn(&sway::EnvelopePoint) -> f64| {
        let v: Vec<f64> = tail.iter().map(f).collect();
        let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
        (max - min) / max.max(1e-300)
    };
    let s_rb = spread(&|e| e.relative_bounce_m);
    let s_roll = spread(&|e| e.roll_rad);
    let roll_grows = final_roll >= EXCITED_FACTOR * SEED_RAD;
    let duration = env.last().map_or(0.0, |e| e.t_s);
    let rate = h.roll_growth_rate(0.5 * duration, duration);
    Behaviour {
        bounce_first: t_roll.map_or(true, |t| t_rb < t),
        roll_grows,
        bounce_decreases: final_rb <= 0.9 * rb_max,
        steady: roll_grows && s_rb < 0.02 && s_roll < 0.02,
        text: format!(
            "relative bounce reaches 90 % of its peak {} at {} s{}; at {} s: relative bounce {}, \
             roll {} rad (from {SEED_RAD}), lateral {}; the last 10 % of the run varies by {} % \
             (bounce) and {} % (roll); roll envelope growth rate over the second half {} 1/s",
            mm(rb_max),
            sig(t_rb, 3),
            t_roll.map_or_else(
                || format!(", the roll never exceeds {} rad", EXCITED_FACTOR * SEED_RAD),
                |t| format!(
                    ", the roll exceeds {} rad at {} s",
                    EXCITED_FACTOR * SEED_RAD,
                    sig(t, 3)
                )
            ),
            sig(duration, 4),
            mm(final_rb),
            sig(final_roll, 3),
            mm(final_lat),
            sig(100.0 * s_rb, 2),
            sig(100.0 * s_roll, 2),
            rate.map_or_else(|| "n/a".to_owned(), |r| format!("{r:.2e}"))
        ),
    }
}

fn fig9(
    ctx: &Context,
    report: &mut SectionReport,
    model: &ThreeDof,
    f_b: f64,
    grids: &Grids,
    th: &Thresholds,
) -> Result<(), ReproduceError> {
    let floquet = th.floquet_m();
    for amp in [PAPER_AMPLITUDE_M, LARGE_AMPLITUDE_M] {
        let t = tag(amp);
        let h = sway::time_history(
            model,
            amp,
            f_b,
            grids.fig9_duration_s,
            2e-3,
            grids.fig9_every,
            SwayKind::LowerCentre,
            SEED_RAD,
        )
        .map_err(fail)?;
        ctx.write(report, &format!("fig9_{t}.csv"), h.csv().as_bytes())?;
        ctx.write(
            report,
            &format!("fig9_{t}_envelope.csv"),
            h.envelope_csv().as_bytes(),
        )?;
        for q in Quantity::ALL {
            let plot = sway::history_figure(
                &format!(
                    "Fig. 9: time history at A = {} mm, f = {} Hz (RK4, {PRESET})",
                    sig(1e3 * amp, 3),
                    sig(f_b, 6)
                ),
                q,
                &h,
            );
            ctx.figure(report, &format!("fig9_{t}_{}", q.stem()), &plot)?;
        }
        let b = behaviour(&h);
        let all = b.bounce_first && b.roll_grows && b.bounce_decreases && b.steady;
        let status = if all {
            Status::Reproduced
        } else if !b.roll_grows {
            Status::Differs
        } else {
            Status::Partly
        };
        let ratio = amp / floquet;
        let reason = if amp == PAPER_AMPLITUDE_M {
            format!(
                "4.5 mm is {} x the Floquet threshold {} of the tuned preset (the paper's 4.5 mm \
                 is 1.45 x its 3.1 mm): the sway grows so slowly that it stays near its initial \
                 {SEED_RAD} rad for the whole run; the behaviour is shown at 8 mm as well",
                sig(ratio, 4),
                mm(floquet)
            )
        } else {
            format!(
                "8 mm is {} x the Floquet threshold {}: the amplitude at which the tuned preset \
                 shows the paper's Fig. 9",
                sig(ratio, 3),
                mm(floquet)
            )
        };
        report.claims.push(Claim {
            id: format!("fig9_energy_transfer_{t}"),
            claim: format!(
                "at {} mm the bounce dominates first, then roll and lateral grow while the bounce decreases, and all converge to a steady state (Sec. 4, Fig. 9)",
                sig(1e3 * amp, 3)
            ),
            paper: "bounce first; roll and lateral grow, bounce decreases; steady state (at 4.5 mm)".into(),
            computed: format!(
                "{} (bounce first {}, roll grows {}, bounce decreases {}, steady {})",
                b.text, b.bounce_first, b.roll_grows, b.bounce_decreases, b.steady
            ),
            status,
            criterion: format!(
                "the relative bounce reaches 90 % of its peak before the roll exceeds {} x its \
                 initial value; the final roll is above that; the final relative bounce is at most \
                 90 % of its peak; the bounce and roll envelopes vary by less than 2 % over the \
                 last 10 % of the {} s run",
                EXCITED_FACTOR,
                grids.fig9_duration_s
            ),
            reason,
            preset: PRESET.into(),
        });
    }
    Ok(())
}

/// One parameter study.
struct StudyCase {
    id: &'static str,
    name: &'static str,
    values: Vec<f64>,
    retune: bool,
}

/// What a study point says about the threshold.
#[derive(Debug, Clone, Copy)]
enum Known {
    /// The threshold (m).
    Value(f64),
    /// No threshold up to this amplitude (m): it is above, if it exists.
    Above(f64),
    /// Nothing.
    Unknown,
}

fn known(p: &StudyPoint) -> Known {
    match (p.threshold_amplitude_m, p.no_threshold_below_m) {
        (Some(v), _) => Known::Value(v),
        (None, Some(b)) => Known::Above(b),
        _ => Known::Unknown,
    }
}

/// Whether the thresholds increase with `x`: every found value above
/// every earlier found value and every earlier lower bound ("no threshold
/// up to b"). `None` unless at least two points carry information and one
/// is a found value.
fn increasing(points: &[(f64, Known)]) -> Option<bool> {
    let mut v: Vec<(f64, Known)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && !matches!(p.1, Known::Unknown))
        .collect();
    if v.len() < 2 || !v.iter().any(|p| matches!(p.1, Known::Value(_))) {
        return None;
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (j, (_, later)) in v.iter().enumerate() {
        let Known::Value(t) = later else { continue };
        for (_, earlier) in &v[..j] {
            let floor = match earlier {
                Known::Value(x) | Known::Above(x) => *x,
                Known::Unknown => continue,
            };
            if *t <= floor {
                return Some(false);
            }
        }
    }
    Some(true)
}

fn studies(
    ctx: &Context,
    report: &mut SectionReport,
    model: &ThreeDof,
    grids: &Grids,
) -> Result<(), ReproduceError> {
    let n = grids.study_points;
    let cases = [
        StudyCase {
            id: "c_z",
            name: "c_z",
            values: linspace(5e3, 20e3, n),
            retune: true,
        },
        StudyCase {
            id: "c_y",
            name: "c_y",
            values: linspace(100.0, 2000.0, n),
            retune: true,
        },
        StudyCase {
            id: "k_arb_held_kz",
            name: "k_arb",
            values: linspace(1e6, 3e6, n),
            retune: false,
        },
        StudyCase {
            id: "k_arb_retuned_kz",
            name: "k_arb",
            values: linspace(1e6, 3e6, n),
            retune: true,
        },
        StudyCase {
            id: "k_y_held_kz",
            name: "k_y",
            values: linspace(0.1e6, 0.3e6, n),
            retune: false,
        },
        StudyCase {
            id: "k_y_retuned_kz",
            name: "k_y",
            values: linspace(0.1e6, 0.3e6, n),
            retune: true,
        },
    ];
    let mms_t = ThresholdRequest::new(ThresholdMethod::Mms, 1.0);
    let floquet_t = ThresholdRequest::new(ThresholdMethod::Floquet, 1.0);
    let mut results: Vec<(&StudyCase, Vec<StudyPoint>, Vec<StudyPoint>)> = Vec::new();
    for c in &cases {
        let run = |t: &ThresholdRequest| {
            sway::study(
                model,
                c.name,
                &c.values,
                StudyFrequency::AtResonance,
                c.retune,
                t,
            )
            .map_err(fail)
        };
        let m = run(&mms_t)?;
        let f = run(&floquet_t)?;
        let mut csv = format!(
            "{},k_z,sway_frequency_hz,sway_radius_m,frequency_hz,mms_threshold_amplitude_m,floquet_threshold_amplitude_m,floquet_outcome\n",
            c.name
        );
        let opt = |v: Option<f64>| v.map(shortest).unwrap_or_default();
        for (a, b) in m.iter().zip(&f) {
            csv.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                Shortest(a.value),
                Shortest(a.k_z),
                opt(a.sway_frequency_hz),
                opt(a.sway_radius_m),
                opt(a.frequency_hz),
                opt(a.threshold_amplitude_m),
                opt(b.threshold_amplitude_m),
                b.outcome
            ));
        }
        ctx.write(report, &format!("study_{}.csv", c.id), csv.as_bytes())?;
        let unit = unit_of(c.name);
        let series = |label: &str, pts: &[StudyPoint]| {
            Series::points(
                label,
                pts.iter()
                    .map(|p| {
                        (
                            p.value,
                            p.threshold_amplitude_m.map_or(f64::NAN, |a| 1e3 * a),
                        )
                    })
                    .collect(),
            )
            .style(SeriesStyle::LinePoints)
        };
        let plot = LinePlot::new(
            format!(
                "Threshold vs {} at f = 2 f_sway, k_z {} ({PRESET})",
                c.name,
                if c.retune { "re-tuned to 2:1" } else { "held" }
            ),
            format!("{} [{unit}]", c.name),
            "threshold amplitude A_c [mm]",
        )
        .series(series("MMS (exact)", &m))
        .series(series("Floquet", &f));
        ctx.figure(report, &format!("study_{}", c.id), &plot)?;
        results.push((c, m, f));
    }
    let summary = |pts: &[StudyPoint]| {
        let found: Vec<&StudyPoint> = pts
            .iter()
            .filter(|p| p.threshold_amplitude_m.is_some())
            .collect();
        let mut text = match (found.first(), found.last()) {
            (Some(a), Some(_)) if found.len() == 1 => opt_mm(a.threshold_amplitude_m),
            (Some(a), Some(b)) => format!(
                "{} -> {}",
                opt_mm(a.threshold_amplitude_m),
                opt_mm(b.threshold_amplitude_m)
            ),
            _ => "none".into(),
        };
        let missing: Vec<String> = pts
            .iter()
            .filter(|p| p.threshold_amplitude_m.is_none())
            .map(|p| match p.no_threshold_below_m {
                Some(b) => format!(
                    "{} at {} (none up to {})",
                    p.outcome,
                    sig(p.value, 3),
                    mm(b)
                ),
                None => format!("{} at {}", p.outcome, sig(p.value, 3)),
            })
            .collect();
        if !missing.is_empty() {
            text.push_str(&format!(" (no sway threshold: {})", missing.join(", ")));
        }
        text
    };
    let by_value = |pts: &[StudyPoint]| -> Vec<(f64, Known)> {
        pts.iter().map(|p| (p.value, known(p))).collect()
    };
    let by_frequency = |pts: &[StudyPoint]| -> Vec<(f64, Known)> {
        pts.iter()
            .map(|p| (p.sway_frequency_hz.unwrap_or(f64::NAN), known(p)))
            .collect()
    };

    // Damping.
    let damping: Vec<String> = results[..2]
        .iter()
        .map(|(c, m, f)| {
            format!(
                "{} {}..{} N s/m: MMS {}, Floquet {}",
                c.name,
                sig(c.values[0], 3),
                sig(c.values[c.values.len() - 1], 3),
                summary(m),
                summary(f)
            )
        })
        .collect();
    let damping_up: Vec<Option<bool>> = results[..2]
        .iter()
        .flat_map(|(_, m, f)| [increasing(&by_value(m)), increasing(&by_value(f))])
        .collect();
    report.claims.push(Claim {
        id: "threshold_grows_with_secondary_damping".into(),
        claim: "the threshold is positively correlated with the secondary suspension damping (Conclusion 2)".into(),
        paper: "threshold increases with c_z and c_y".into(),
        computed: damping.join("; "),
        status: if damping_up.iter().all(|u| *u == Some(true)) {
            Status::Reproduced
        } else if damping_up.contains(&Some(true)) {
            Status::Partly
        } else {
            Status::Differs
        },
        criterion: "MMS and Floquet thresholds strictly increasing in c_z and in c_y (excited at twice the sway frequency, k_z re-tuned to 2:1)".into(),
        reason: "at 2:1 and resonance Eq. 39 gives A_c = mu1 mu2 / alpha3 = (4 c_z / M_c)(4 c_z b^2 + 4 c_y (rho - h)^2) / (8 a b^2): quadratic in c_z, linear in c_y".into(),
        preset: PRESET.into(),
    });

    // Sway frequency.
    let freq: Vec<(String, Option<bool>, Option<bool>)> = results[2..]
        .iter()
        .map(|(c, m, f)| {
            let fs = |pts: &[StudyPoint]| {
                format!(
                    "{}..{} Hz",
                    sig(
                        pts.first()
                            .and_then(|p| p.sway_frequency_hz)
                            .unwrap_or(f64::NAN),
                        4
                    ),
                    sig(
                        pts.last()
                            .and_then(|p| p.sway_frequency_hz)
                            .unwrap_or(f64::NAN),
                        4
                    )
                )
            };
            (
                format!(
                    "{} (k_z {}; sway {}): MMS {}, Floquet {}",
                    c.name,
                    if c.retune { "re-tuned" } else { "held" },
                    fs(m),
                    summary(m),
                    summary(f)
                ),
                increasing(&by_frequency(m)),
                increasing(&by_frequency(f)),
            )
        })
        .collect();
    let ups: Vec<Option<bool>> = freq.iter().flat_map(|(_, a, b)| [*a, *b]).collect();
    let positive = ups.iter().filter(|u| **u == Some(true)).count();
    report.claims.push(Claim {
        id: "threshold_grows_with_sway_frequency".into(),
        claim: "the threshold is positively correlated with the natural frequency of the sway (Conclusion 2)".into(),
        paper: "threshold increases with the sway frequency".into(),
        computed: format!(
            "{} ({positive} of {} studies increasing with the sway frequency)",
            freq.iter().map(|f| f.0.clone()).collect::<Vec<_>>().join("; "),
            ups.len()
        ),
        status: if positive == ups.len() {
            Status::Reproduced
        } else if positive > 0 {
            Status::Partly
        } else {
            Status::Differs
        },
        criterion: "MMS and Floquet thresholds strictly increasing with the lower-centre sway frequency when k_arb or k_y is varied, excited at twice the sway frequency, with k_z held and with k_z re-tuned to 2:1".into(),
        reason: "the sway frequency enters through the sway radius rho (the lever rho - h of the lateral damping in mu2 and the modal inertia in alpha3) and, with k_z held, through the bounce detuning sigma1 = 2 w2 - w1; the paper does not say which parameter it varied".into(),
        preset: PRESET.into(),
    });

    // Lower-centre sway needs a small lateral damping: Table 3's c_y.
    let mut heavy = *model;
    heavy.params.c_y = 15e3;
    let mut req = ThresholdRequest::new(ThresholdMethod::Mms, 1.0);
    let light_mode = sway::sway_mode(model, SwayKind::LowerCentre).map_err(fail)?;
    let heavy_mode = sway::sway_mode(&heavy, SwayKind::LowerCentre).map_err(fail)?;
    req.frequency_hz = light_mode.resonance_hz();
    let light = sway::threshold(model, &req).map_err(fail)?;
    req.frequency_hz = heavy_mode.resonance_hz();
    let heavy_mms = sway::threshold(&heavy, &req).map_err(fail)?;
    req.method = ThresholdMethod::Floquet;
    let heavy_floquet = sway::threshold(&heavy, &req).map_err(fail)?;
    let lt = light.threshold_amplitude_m.unwrap_or(f64::NAN);
    let ht = heavy_mms.threshold_amplitude_m.unwrap_or(f64::NAN);
    report.claims.push(Claim {
        id: "lower_sway_needs_small_lateral_damping".into(),
        claim: "the lower-centre sway is excited only when the secondary lateral damping is small (Conclusion 2)".into(),
        paper: "c_y = 0.2 kN s/m (Table 2) sways; larger lateral damping suppresses it".into(),
        computed: format!(
            "MMS threshold {} at c_y = 0.2 kN s/m, {} ({}x) at Table 3's 15 kN s/m; Floquet at 15 kN s/m: {}",
            mm(lt),
            mm(ht),
            sig(ht / lt, 3),
            match heavy_floquet.threshold_amplitude_m {
                Some(a) => mm(a),
                None => heavy_floquet.reason.clone().unwrap_or_default(),
            }
        ),
        status: if ht > 10.0 * lt && ht > 0.02 {
            Status::Reproduced
        } else {
            Status::Differs
        },
        criterion: "at c_y = 15 kN s/m the threshold is more than 10x that at 0.2 kN s/m and above 20 mm".into(),
        reason: "with a 14 m sway radius the lateral damper acts on a lever rho - h of 13.4 m, so it dominates mu2".into(),
        preset: PRESET.into(),
    });
    Ok(())
}

/// The unit of a 3-DOF parameter, from the model's metadata.
fn unit_of(name: &str) -> &'static str {
    use model_core::Model;
    ThreeDof::PARAMS
        .iter()
        .find(|p| p.name == name)
        .map_or("", |p| p.unit)
}

/// The `paper` preset's MMS threshold at its own bounce frequency, for
/// the notes.
fn paper_preset_note(report: &mut SectionReport) -> Result<(), ReproduceError> {
    let model = presets::three_dof("paper").map_err(fail)?;
    let mode = sway::sway_mode(&model, SwayKind::LowerCentre).map_err(fail)?;
    let mut req = ThresholdRequest::new(ThresholdMethod::Mms, mode.bounce_frequency_hz);
    let at_bounce = sway::threshold(&model, &req).map_err(fail)?;
    req.frequency_hz = mode.resonance_hz();
    let at_sway = sway::threshold(&model, &req).map_err(fail)?;
    report.notes.push(format!(
        "Preset `paper` (a = 4.13e4 N/m^2, k_z = 2.526e5 N/m; bounce {} Hz, lower-centre sway {} Hz, \
         ratio {}): MMS threshold {} at the bounce frequency and {} at twice the sway frequency; \
         the paper's 3.1 mm cannot come from Table 2 read this way.",
        sig(mode.bounce_frequency_hz, 4),
        sig(mode.frequency_hz, 4),
        sig(mode.bounce_frequency_hz / mode.frequency_hz, 4),
        opt_mm(at_bounce.threshold_amplitude_m),
        opt_mm(at_sway.threshold_amplitude_m)
    ));
    Ok(())
}
