//! Sec. 2.1, Figs. 2-4 and Eq. 7: the dynamic stiffness of the
//! thermodynamic air spring (Table 1) over frequency and amplitude, the
//! quadratic fit at 2 Hz, what the fit means for the vehicle's `k_z` and
//! `a`; and the 3-DOF car body on these air springs against the 3-DOF on
//! quadratic springs (modes, sway threshold, steady response; see
//! [`crate::airspring_vehicle`]).
//!
//! Files (CSV with a header row; figures as SVG and PNG):
//! - `fig2_stiffness_vs_frequency.csv`: `frequency_hz, amplitude_m,
//!   stiffness_n_per_m, loss_angle_deg, storage_n_per_m, loss_n_per_m,
//!   periods, converged`, figures `fig2_stiffness` and `fig2_loss_angle`
//!   (log frequency axis);
//! - `fig3_stiffness_vs_amplitude_1hz.csv` (same columns), figure
//!   `fig3_stiffness_1hz`;
//! - `fig4_fit_2hz.csv`: the 2 Hz points with the fitted stiffness, the
//!   residual and the paper's Eq. 7 in the closest unit reading, figure
//!   `fig4_fit_2hz`;
//! - `airspring_vehicle_modes.csv`, `airspring_vehicle_thresholds.csv`,
//!   `airspring_vehicle_steady.csv`, `airspring_vehicle.json` (everything
//!   of the comparison), figure `airspring_vehicle_thresholds` (threshold
//!   against excitation frequency) when a threshold is found.

use std::fmt::Write as _;

use model_core::airspring::{
    amplitude_sweep, fit_quadratic, frequency_sweep, log_space, AirSpring, AirSpringParams,
    DynamicStiffness, Eq7Reading, QuadraticFit, StiffnessOptions, EQ7_PAPER,
};
use model_core::analysis::Threshold;
use model_core::integrate::Rodas4;
use model_core::number::{shortest, Shortest};
use model_core::Model as _;

use super::{sig, Claim, Context, ReproduceError, SectionReport, Status};
use crate::airspring_vehicle::{compare, Comparison, ComparisonOptions, ModelSummary};
use crate::figures::{LinePlot, Series, SeriesStyle};
use crate::models::ThreeDofAirSpring;
use crate::presets;

const SECTION: &str = "airspring";
const PRESET: &str = "Table 1";

/// Amplitude of the frequency claims (m).
const CLAIM_AMPLITUDE: f64 = 0.01;
/// Frequencies of the band claims (Hz): the paper's band edges (0.05 Hz
/// standing in for 0), and 2 and 10 Hz for "little change above 2 Hz".
const CLAIM_FREQUENCIES: [f64; 6] = [0.05, 0.3, 1.5, 2.0, 3.0, 10.0];

fn err(e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::analysis(SECTION, e)
}

/// The grids of the section.
struct Grids {
    frequencies_hz: Vec<f64>,
    fig2_amplitudes_m: Vec<f64>,
    amplitudes_m: Vec<f64>,
    options: StiffnessOptions,
    vehicle: ComparisonOptions,
}

impl Grids {
    fn new(quick: bool) -> Self {
        if quick {
            Self {
                frequencies_hz: log_space(0.05, 10.0, 7),
                fig2_amplitudes_m: vec![0.005, 0.02],
                amplitudes_m: vec![0.001, 0.005, 0.01, 0.015, 0.02],
                options: StiffnessOptions::default()
                    .with_samples_per_period(32)
                    .with_tolerance(1e-3)
                    .with_integrator(
                        Rodas4::default()
                            .with_rtol(1e-7)
                            .with_atol(1e-9)
                            .with_max_steps(2_000_000),
                    ),
                vehicle: ComparisonOptions::quick(),
            }
        } else {
            Self {
                frequencies_hz: log_space(0.05, 10.0, 31),
                fig2_amplitudes_m: vec![0.005, 0.01, 0.02],
                amplitudes_m: (1..=20).map(|i| 1e-3 * f64::from(i)).collect(),
                options: StiffnessOptions::default(),
                vehicle: ComparisonOptions::default(),
            }
        }
    }
}

const POINT_HEADER: &str = "frequency_hz,amplitude_m,stiffness_n_per_m,loss_angle_deg,storage_n_per_m,loss_n_per_m,periods,converged";

fn point_row(d: &DynamicStiffness) -> String {
    format!(
        "{},{},{},{},{},{},{},{}",
        Shortest(d.frequency_hz),
        Shortest(d.amplitude),
        Shortest(d.magnitude()),
        Shortest(d.loss_angle_deg()),
        Shortest(d.storage),
        Shortest(d.loss),
        d.periods,
        d.converged
    )
}

fn points_csv(points: &[DynamicStiffness]) -> String {
    let mut s = format!("{POINT_HEADER}\n");
    for d in points {
        s.push_str(&point_row(d));
        s.push('\n');
    }
    s
}

fn kn(x: f64) -> String {
    format!("{} kN/m", sig(x * 1e-3, 4))
}

fn pct(a: f64, b: f64) -> f64 {
    100.0 * (b - a) / a
}

/// Relative change (%) of `|K|` from `f0` to `f1` among the claim points.
fn band_change(points: &[DynamicStiffness], f0: f64, f1: f64) -> Result<f64, ReproduceError> {
    let k = |f: f64| {
        points
            .iter()
            .find(|d| d.frequency_hz == f)
            .map(DynamicStiffness::magnitude)
            .ok_or_else(|| err(format!("no stiffness computed at {f} Hz")))
    };
    Ok(pct(k(f0)?, k(f1)?))
}

/// Figs. 2-3: the sweeps, their files, and the claims on them.
fn sweeps(
    ctx: &Context,
    report: &mut SectionReport,
    spring: &AirSpring,
    grids: &Grids,
) -> Result<(), ReproduceError> {
    let opts = &grids.options;
    ctx.say("[reproduce] airspring: Fig. 2 frequency sweeps ...");
    let mut fig2 = Vec::new();
    for &x in &grids.fig2_amplitudes_m {
        fig2.push(frequency_sweep(spring, x, &grids.frequencies_hz, opts).map_err(err)?);
    }
    let claim_points =
        frequency_sweep(spring, CLAIM_AMPLITUDE, &CLAIM_FREQUENCIES, opts).map_err(err)?;
    let all: Vec<DynamicStiffness> = fig2.iter().flatten().copied().collect();
    ctx.write(
        report,
        "fig2_stiffness_vs_frequency.csv",
        points_csv(&all).as_bytes(),
    )?;
    let label = |x: f64| format!("X = {} mm", sig(1e3 * x, 3));
    let mut mag = LinePlot::new(
        "Fig. 2: dynamic stiffness of the air spring against frequency",
        "excitation frequency [Hz]",
        "|K| [kN/m]",
    )
    .log_x(true);
    let mut angle = LinePlot::new(
        "Fig. 2: loss angle of the air spring against frequency",
        "excitation frequency [Hz]",
        "loss angle [deg]",
    )
    .log_x(true);
    for (x, sweep) in grids.fig2_amplitudes_m.iter().zip(&fig2) {
        let pts = |f: fn(&DynamicStiffness) -> f64| -> Vec<(f64, f64)> {
            sweep.iter().map(|d| (d.frequency_hz, f(d))).collect()
        };
        mag = mag.series(
            Series::line(label(*x), pts(|d| 1e-3 * d.magnitude())).style(SeriesStyle::LinePoints),
        );
        angle = angle.series(
            Series::line(label(*x), pts(DynamicStiffness::loss_angle_deg))
                .style(SeriesStyle::LinePoints),
        );
    }
    ctx.figure(report, "fig2_stiffness", &mag)?;
    ctx.figure(report, "fig2_loss_angle", &angle)?;

    let low = band_change(&claim_points, 0.05, 0.3)?;
    let mid = band_change(&claim_points, 0.3, 1.5)?;
    let high = band_change(&claim_points, 1.5, 3.0)?;
    let above2 = band_change(&claim_points, 2.0, 10.0)?;
    let k_at = |f: f64| {
        claim_points
            .iter()
            .find(|d| d.frequency_hz == f)
            .map_or(f64::NAN, DynamicStiffness::magnitude)
    };
    let p = spring.params();
    let shape_holds = mid.abs() >= 5.0 * low.abs().max(high.abs());
    report.claims.push(Claim {
        id: "airspring_fig2_bands".into(),
        claim: "dynamic stiffness changes little over 0-0.3 Hz and 1.5-3 Hz, strongly over 0.3-1.5 Hz (Fig. 2)".into(),
        paper: "small / strong / small (no values)".into(),
        computed: format!(
            "X = 10 mm: 0.05-0.3 Hz {:+.1} %, 0.3-1.5 Hz {:+.1} %, 1.5-3 Hz {:+.1} % ({} -> {} -> {} -> {})",
            low,
            mid,
            high,
            kn(k_at(0.05)),
            kn(k_at(0.3)),
            kn(k_at(1.5)),
            kn(k_at(3.0))
        ),
        status: if shape_holds { Status::Reproduced } else { Status::Differs },
        criterion: "relative change of |K| over 0.3-1.5 Hz at least 5 times that over each outer band".into(),
        reason: format!(
            "the orifice closes dynamically between the reservoir-connected (low frequency) and the closed-chamber (high \
             frequency) regime, so the strong change is real, but the outer bands are not flat; 0.05 Hz stands in for 0 Hz, and \
             from the static isothermal combined-volume value {} to 0.3 Hz the change is {:+.0} %",
            kn(p.combined_volume_stiffness(1.0)),
            pct(p.combined_volume_stiffness(1.0), k_at(0.3))
        ),
        preset: PRESET.into(),
    });
    report.claims.push(Claim {
        id: "airspring_above_2hz".into(),
        claim: "the dynamic stiffness does not change significantly above 2 Hz (Sec. 2.1, the reason to fit at 2 Hz)".into(),
        paper: "no significant change".into(),
        computed: format!(
            "X = 10 mm: {} at 2 Hz, {} at 10 Hz ({:+.1} %); adiabatic closed chamber {}",
            kn(k_at(2.0)),
            kn(k_at(10.0)),
            above2,
            kn(p.closed_chamber_stiffness(p.heat_capacity_ratio))
        ),
        status: if above2.abs() < 15.0 { Status::Reproduced } else { Status::Partly },
        criterion: "|change from 2 to 10 Hz| < 15 %".into(),
        reason: "above 2 Hz the orifice barely passes gas and |K| approaches the closed-chamber value".into(),
        preset: PRESET.into(),
    });

    ctx.say("[reproduce] airspring: Fig. 3 amplitude sweep at 1 Hz ...");
    let fig3 = amplitude_sweep(spring, 1.0, &grids.amplitudes_m, opts).map_err(err)?;
    ctx.write(
        report,
        "fig3_stiffness_vs_amplitude_1hz.csv",
        points_csv(&fig3).as_bytes(),
    )?;
    let plot = LinePlot::new(
        "Fig. 3: dynamic stiffness of the air spring against amplitude, 1 Hz",
        "amplitude X [mm]",
        "|K| [kN/m]",
    )
    .series(
        Series::line(
            "|K| at 1 Hz",
            fig3.iter()
                .map(|d| (1e3 * d.amplitude, 1e-3 * d.magnitude()))
                .collect(),
        )
        .style(SeriesStyle::LinePoints),
    );
    ctx.figure(report, "fig3_stiffness_1hz", &plot)?;
    let (first, last) = match (fig3.first(), fig3.last()) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(err("empty amplitude grid")),
    };
    let ratio = last.magnitude() / first.magnitude();
    report.claims.push(Claim {
        id: "airspring_fig3_amplitude_1hz".into(),
        claim: "at 1 Hz the dynamic stiffness differs with the excitation amplitude (Fig. 3)".into(),
        paper: "depends on amplitude (no values)".into(),
        computed: format!(
            "{} at {} mm, {} at {} mm (x {}); loss angle {} -> {} deg",
            kn(first.magnitude()),
            sig(1e3 * first.amplitude, 3),
            kn(last.magnitude()),
            sig(1e3 * last.amplitude, 3),
            sig(ratio, 3),
            sig(first.loss_angle_deg(), 3),
            sig(last.loss_angle_deg(), 3)
        ),
        status: if (ratio - 1.0).abs() > 0.1 { Status::Reproduced } else { Status::Differs },
        criterion: "|K| changes by more than 10 % over the amplitudes".into(),
        reason: "the orifice's flow grows like the square root of the pressure difference, so its conductance falls with the amplitude and the spring stiffens towards the closed chamber".into(),
        preset: PRESET.into(),
    });
    Ok(())
}

/// Fig. 4 / Eq. 7: the fit at 2 Hz, its files, the claim and the
/// force-law note.
fn fig4(
    ctx: &Context,
    report: &mut SectionReport,
    spring: &AirSpring,
    grids: &Grids,
) -> Result<(), ReproduceError> {
    ctx.say("[reproduce] airspring: Fig. 4 amplitude sweep and fit at 2 Hz ...");
    let points = amplitude_sweep(spring, 2.0, &grids.amplitudes_m, &grids.options).map_err(err)?;
    let k: Vec<f64> = points.iter().map(DynamicStiffness::magnitude).collect();
    let fit = fit_quadratic(&grids.amplitudes_m, &k).map_err(err)?;
    let (best, diff) = fit.closest_reading();
    let mut csv = format!("{POINT_HEADER},fitted_n_per_m,residual_n_per_m,eq7_paper_n_per_m\n");
    for (d, r) in points.iter().zip(&fit.residuals) {
        let _ = writeln!(
            csv,
            "{},{},{},{}",
            point_row(d),
            Shortest(fit.eval(d.amplitude)),
            Shortest(*r),
            Shortest(best.paper_stiffness(d.amplitude))
        );
    }
    ctx.write(report, "fig4_fit_2hz.csv", csv.as_bytes())?;
    let (x0, x1) = match (grids.amplitudes_m.first(), grids.amplitudes_m.last()) {
        (Some(a), Some(b)) => (*a, *b),
        _ => return Err(err("empty amplitude grid")),
    };
    let fine: Vec<f64> = (0..=50)
        .map(|i| x0 + (x1 - x0) * f64::from(i) / 50.0)
        .collect();
    let curve = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        fine.iter().map(|&x| (1e3 * x, 1e-3 * f(x))).collect()
    };
    let plot = LinePlot::new(
        "Fig. 4: quadratic fit of the dynamic stiffness at 2 Hz",
        "amplitude X [mm]",
        "|K| [kN/m]",
    )
    .series(Series::points(
        "computed |K|",
        points
            .iter()
            .map(|d| (1e3 * d.amplitude, 1e-3 * d.magnitude()))
            .collect(),
    ))
    .series(Series::line("quadratic fit", curve(&|x| fit.eval(x))))
    .series(Series::line(
        format!("paper Eq. 7, X in {}, K in MN/m", best.unit()),
        curve(&|x| best.paper_stiffness(x)),
    ));
    ctx.figure(report, "fig4_fit_2hz", &plot)?;
    eq7_claim(report, &fit, best, diff);
    force_law_note(report, spring, &fit, &points)?;
    Ok(())
}

fn eq7_claim(report: &mut SectionReport, fit: &QuadraticFit, best: Eq7Reading, diff: f64) {
    let [a0, kz, a] = fit.in_reading(best);
    let [pa0, pkz, pa] = EQ7_PAPER;
    let close = |c: f64, p: f64| (c - p).abs() <= 0.1 * p.abs();
    let all_close = close(a0, pa0) && close(a, pa) && (kz - pkz).abs() <= 0.1 * pa0;
    let u = best.unit();
    report.claims.push(Claim {
        id: "airspring_eq7_coefficients".into(),
        claim: "Eq. 7: the 2 Hz stiffness is a x^2 + k_z x + a0".into(),
        paper: format!("a0 = {pa0}, a = {pa}, k_z = {pkz}"),
        computed: format!(
            "closest reading (x in {u}, K in MN/m): a0 = {}, a = {}, k_z = {}; SI: K = {:.4e} X^2 + {:.4e} X + {:.4e} N/m",
            sig(a0, 4),
            sig(a, 4),
            sig(kz, 4),
            fit.c2,
            fit.c1,
            fit.c0
        ),
        status: if all_close { Status::Reproduced } else { Status::Differs },
        criterion: "a0 and a within 10 %, k_z within 0.1 a0, in the closest unit reading (m, cm or mm)".into(),
        reason: format!(
            "the computed K(X) at 2 Hz rises from {} to {} over {}-{} mm and is concave (a < 0); Eq. 7 is in no unit reading \
             (RMS difference in the closest, x in {u}: {} = {} % of a0); RMS residual of the fit {}, R^2 = {}",
            kn(fit.k.first().copied().unwrap_or(f64::NAN)),
            kn(fit.k.last().copied().unwrap_or(f64::NAN)),
            sig(1e3 * fit.x.first().copied().unwrap_or(f64::NAN), 3),
            sig(1e3 * fit.x.last().copied().unwrap_or(f64::NAN), 3),
            kn(diff),
            sig(100.0 * diff / fit.c0, 3),
            kn(fit.rms_residual()),
            sig(fit.r_squared(), 5)
        ),
        preset: PRESET.into(),
    });
}

fn force_law_note(
    report: &mut SectionReport,
    spring: &AirSpring,
    fit: &QuadraticFit,
    points: &[DynamicStiffness],
) -> Result<(), ReproduceError> {
    let p = spring.params();
    let at = points
        .iter()
        .min_by(|a, b| {
            (a.amplitude - CLAIM_AMPLITUDE)
                .abs()
                .total_cmp(&(b.amplitude - CLAIM_AMPLITUDE).abs())
        })
        .ok_or_else(|| err("empty amplitude grid"))?;
    let a2 = at.quadratic_coefficient();
    let [k, beta, gamma] = fit.odd_force_coefficients();
    let paper = presets::three_dof("paper").map_err(err)?;
    let tuned = presets::three_dof("tuned").map_err(err)?;
    report.notes.push(format!(
        "Force law of the fit (see `model_core::airspring`): Eq. 7 fits the first-harmonic stiffness K(X), but in the vehicle's \
         force law k_z d + a d^2 (Eq. 8) the quadratic term has no first harmonic (it gives a mean force a X^2/2 and a second \
         harmonic), so the fit's quadratic coefficient is not the vehicle's a. The law whose first-harmonic stiffness is exactly \
         the fit is the odd F(d) = k d + beta |d| d + gamma d^3 with k = {} N/m, beta = {:.4e} N/m^2, gamma = {:.4e} N/m^3: its \
         tangent at d = 0 gives k_z = c0 = {} (the `paper` preset uses Eq. 7's a0 = {}; the `tuned` preset solves {} for 2:1). \
         The vehicle's a is the spring's asymmetry, measured from the \
         second harmonic: at 2 Hz and {} mm, a = -2 F_2c / X^2 = {:.4e} N/m^2 with compression positive, i.e. a = {:.4e} N/m^2 in \
         the vehicle's convention (extension positive: a gas spring stiffens in compression); the quasi-static closed-chamber value \
         (1/2) F'' is {:.4e} N/m^2 (adiabatic) and the combined volume's {:.4e} N/m^2. The presets use a = {:.3e} (`paper`) and \
         {:.3e} N/m^2 (`tuned`), both positive.",
        sig(k, 5),
        beta,
        gamma,
        kn(fit.c0),
        kn(paper.params.k_z),
        kn(tuned.params.k_z),
        sig(1e3 * at.amplitude, 3),
        a2,
        -a2,
        p.quasi_static_quadratic(p.heat_capacity_ratio, p.volume_main),
        p.quasi_static_quadratic(p.heat_capacity_ratio, p.volume_main + p.volume_reservoir),
        paper.params.a,
        tuned.params.a
    ));
    Ok(())
}

fn outcome_fields(t: &Threshold) -> (&'static str, String, String, String) {
    let num = shortest;
    match t {
        Threshold::Found {
            amplitude,
            lower,
            upper,
            ..
        } => ("found", num(*amplitude), num(*lower), num(*upper)),
        Threshold::NoneBelow { .. } => (
            "stable-up-to-max",
            String::new(),
            String::new(),
            String::new(),
        ),
        Threshold::UnstableAtMin { amplitude, .. } => (
            "unstable-at-min",
            String::new(),
            String::new(),
            num(*amplitude),
        ),
        Threshold::ResponseEscapes { amplitude, .. } => (
            "response-escapes",
            String::new(),
            String::new(),
            num(*amplitude),
        ),
        _ => ("other", String::new(), String::new(), String::new()),
    }
}

fn all_models(c: &Comparison) -> impl Iterator<Item = &ModelSummary> {
    std::iter::once(&c.air).chain(&c.quadratic)
}

/// The vehicle comparison's files.
fn vehicle_files(
    ctx: &Context,
    report: &mut SectionReport,
    c: &Comparison,
) -> Result<(), ReproduceError> {
    let mut modes = String::from("kind,label,eigenvalue_re_per_s,eigenvalue_im_per_s,frequency_hz,damping_ratio,time_constant_s,sway_radius_m\n");
    for m in &c.air_modes.mechanical {
        let _ = writeln!(
            modes,
            "state-space,{},{},{},{},{},,{}",
            m.label,
            Shortest(m.eigenvalue[0]),
            Shortest(m.eigenvalue[1]),
            Shortest(m.frequency_hz),
            Shortest(m.damping_ratio),
            m.sway_radius_m.map(shortest).unwrap_or_default()
        );
    }
    for g in &c.air_modes.gas {
        let kind = serde_json::to_value(g.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        let tau = if g.time_constant_s.is_finite() {
            shortest(g.time_constant_s)
        } else {
            String::new()
        };
        let _ = writeln!(
            modes,
            "state-space,{kind},{},0,,,{tau},",
            Shortest(g.eigenvalue)
        );
    }
    for m in &c.air_modes.frozen {
        let _ = writeln!(
            modes,
            "frozen-state,{},,,{},,,",
            m.label,
            Shortest(m.frequency_hz)
        );
    }
    ctx.write(report, "airspring_vehicle_modes.csv", modes.as_bytes())?;

    let mut th = String::from(
        "model,at,frequency_hz,outcome,threshold_m,stable_m,unstable_m,relative_bounce_m\n",
    );
    for s in all_models(c) {
        for t in &s.thresholds {
            let (o, a, lo, hi) = outcome_fields(&t.outcome);
            let _ = writeln!(
                th,
                "{},{},{},{o},{a},{lo},{hi},{}",
                s.name,
                t.at,
                Shortest(t.frequency_hz),
                t.relative_bounce_m.map(shortest).unwrap_or_default()
            );
        }
    }
    ctx.write(report, "airspring_vehicle_thresholds.csv", th.as_bytes())?;

    let mut st = String::from(
        "model,frequency_hz,amplitude_m,outcome,t_end_s,relative_bounce_m,lateral_m,roll_rad\n",
    );
    for s in all_models(c) {
        for p in &s.steady {
            let _ = writeln!(
                st,
                "{},{},{},{},{},{},{},{}",
                s.name,
                Shortest(p.frequency_hz),
                Shortest(p.amplitude_m),
                p.outcome,
                Shortest(p.t_end_s),
                Shortest(p.relative_bounce_m),
                Shortest(p.lateral_m),
                Shortest(p.roll_rad)
            );
        }
    }
    ctx.write(report, "airspring_vehicle_steady.csv", st.as_bytes())?;
    let json = serde_json::to_string_pretty(c).map_err(err)?;
    ctx.write(report, "airspring_vehicle.json", json.as_bytes())?;

    let found = |s: &ModelSummary| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = s
            .thresholds
            .iter()
            .filter_map(|t| t.amplitude().map(|a| (t.frequency_hz, 1e3 * a)))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v.dedup();
        v
    };
    let mut plot = LinePlot::new(
        "Sway threshold against excitation frequency: air spring vs quadratic spring",
        "excitation frequency [Hz]",
        "threshold bogie bounce amplitude [mm]",
    );
    let mut top: f64 = 0.0;
    for s in all_models(c) {
        let pts = found(s);
        if !pts.is_empty() {
            top = pts.iter().fold(top, |m, p| m.max(p.1));
            plot = plot.series(Series::line(s.name.clone(), pts).style(SeriesStyle::LinePoints));
        }
    }
    if top > 0.0 {
        plot = plot.y_range(0.0, 1.1 * top);
        ctx.figure(report, "airspring_vehicle_thresholds", &plot)?;
    }
    Ok(())
}

fn settled(p: &crate::airspring_vehicle::SteadyPoint) -> String {
    if p.converged {
        String::new()
    } else {
        format!(" (still changing at {} s)", sig(p.t_end_s, 3))
    }
}

fn mm(x: f64) -> String {
    format!("{} mm", sig(1e3 * x, 3))
}

/// Claims and notes of the vehicle comparison.
fn vehicle_claims(report: &mut SectionReport, c: &Comparison) {
    let m = &c.air_modes;
    let air = &c.air;
    let ratio = air.bounce_hz / air.lower_sway_hz;
    report.notes.push(format!(
        "Air-spring 3-DOF ({} states) about rest, from the state matrix including the gas states: {}; gas: {}. \
         The frozen-state K of `linear_mck` holds gas mass and temperature (closed main chamber, isothermal: {} per spring) \
         and gives {} — not used. At rest the orifice law is linearized and wide open, so the spring acts as main chamber plus \
         reservoir: M_c w_b^2 / 4 = {} per spring. Frequencies used: |lambda| / 2 pi of the state-space modes; for the quadratic \
         3-DOF the undamped modal frequencies.",
        m.eigenvalues.len(),
        m.mechanical
            .iter()
            .map(|x| format!(
                "{} {} Hz (zeta {})",
                x.label,
                sig(x.frequency_hz, 4),
                sig(x.damping_ratio, 2)
            ))
            .collect::<Vec<_>>()
            .join(", "),
        m.gas
            .iter()
            .map(|g| if g.time_constant_s.is_finite() {
                format!("{} tau = {} s", serde_json::to_value(g.kind).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default(), sig(g.time_constant_s, 3))
            } else {
                "conserved mass (lambda = 0)".to_owned()
            })
            .collect::<Vec<_>>()
            .join(", "),
        kn(m.frozen_spring_stiffness_n_per_m),
        m.frozen
            .iter()
            .map(|x| format!("{} {} Hz", x.label, sig(x.frequency_hz, 4)))
            .collect::<Vec<_>>()
            .join(", "),
        kn(m.equivalent_spring_stiffness_n_per_m)
    ));
    report.claims.push(Claim {
        id: "airspring_vehicle_two_to_one".into(),
        claim: "the analysis assumes w_bounce = 2 w_sway (Eq. 31); air-spring 3-DOF at rest".into(),
        paper: "w1 = 2 w2".into(),
        computed: format!(
            "bounce {} Hz, lower-centre sway {} Hz, ratio {}",
            sig(air.bounce_hz, 4),
            sig(air.lower_sway_hz, 4),
            sig(ratio, 4)
        ),
        status: if (ratio - 2.0).abs() < 0.02 { Status::Reproduced } else { Status::Differs },
        criterion: "|ratio - 2| < 0.02".into(),
        reason: "on the thermodynamic air springs of Table 1 with Table 2 the small-amplitude bounce is far below twice the sway; \
                 the spring stiffens with amplitude, so the bounce resonance moves towards 2 f_sway only at large amplitudes".into(),
        preset: "Table 1 + Table 2".into(),
    });

    let describe = |s: &ModelSummary| -> String {
        let at = |label: &str| {
            s.at(label)
                .map(|t| {
                    format!(
                        "{} at {} ({} Hz)",
                        t.describe(),
                        label,
                        sig(t.frequency_hz, 4)
                    )
                })
                .unwrap_or_default()
        };
        let lowest = s
            .lowest()
            .map(|t| {
                format!(
                    "; lowest {} at {} Hz (relative bounce {})",
                    t.describe(),
                    sig(t.frequency_hz, 4),
                    t.relative_bounce_m.map(mm).unwrap_or_else(|| "-".into())
                )
            })
            .unwrap_or_default();
        format!("{}: {}, {}{lowest}", s.name, at("2 f_sway"), at("f_bounce"))
    };
    let quad: Vec<String> = c.quadratic.iter().map(describe).collect();
    let air_found = air.lowest().is_some();
    report.claims.push(Claim {
        id: "airspring_vehicle_threshold".into(),
        claim: "sway sets in above a bogie bounce amplitude of 3.1 mm (Fig. 6); air springs vs quadratic springs".into(),
        paper: "3.1 mm (quadratic spring, 2:1)".into(),
        computed: format!("{}; {}", describe(air), quad.join("; ")),
        status: Status::Differs,
        criterion: "Floquet threshold (largest multiplier crossing 1) on z0 = A cos(2 pi f t), A up to the search limit".into(),
        reason: format!(
            "{}the air-spring 3-DOF is not 2:1 tuned (bounce / sway {}), so its bounce is not resonantly amplified at 2 f_sway, and \
             its sway becomes unstable only at a large secondary deflection; its tongue leans to higher frequencies because the \
             sway frequency rises with the bounce amplitude (the spring stiffens). The `paper` preset (a = 4.13e4 N/m^2) has no \
             threshold in range either; only the `tuned` one (a = 4.13e6 N/m^2, 2:1) comes near the paper's value",
            if air_found {
                ""
            } else {
                "no air-spring threshold below the search limit; "
            },
            sig(ratio, 3)
        ),
        preset: "Table 1 + Table 2; presets `paper`, `tuned`".into(),
    });

    let checks: Vec<String> = all_models(c)
        .flat_map(|s| {
            s.cross_checks.iter().map(move |g| {
                format!(
                    "{} {} at {} Hz: Floquet {:+.5}/s, RK4 {}",
                    s.name,
                    mm(g.amplitude_m),
                    sig(g.frequency_hz, 4),
                    g.floquet_growth_per_s,
                    g.rk4_growth_per_s
                        .map(|r| format!("{r:+.5}/s"))
                        .unwrap_or_else(|| "-".into())
                )
            })
        })
        .collect();
    let agree = all_models(c).flat_map(|s| &s.cross_checks).all(|g| {
        g.rk4_growth_per_s.is_some_and(|r| {
            r.signum() == g.floquet_growth_per_s.signum()
                && (r - g.floquet_growth_per_s).abs() <= 0.05 * g.floquet_growth_per_s.abs() + 1e-5
        })
    });
    if !checks.is_empty() {
        report.claims.push(Claim {
            id: "airspring_vehicle_rk4_check".into(),
            claim: "time integration confirms the threshold (cf. the numerical solutions of Figs. 7-9)".into(),
            paper: "sway grows above the threshold".into(),
            computed: checks.join("; "),
            status: if agree { Status::Reproduced } else { Status::Differs },
            criterion: "roll envelope growth rate of an RK4 run (full 14 states for the air spring) equals ln|mu|max / T within 5 % (+1e-5/s), same sign".into(),
            reason: "below and above each model's lowest threshold; RK4 from rest with roll 1e-4 rad, growth fitted over the last 40 % of the run".into(),
            preset: "Table 1 + Table 2; preset `tuned`".into(),
        });
    }
    for s in all_models(c) {
        if s.steady.is_empty() {
            continue;
        }
        report.notes.push(format!(
            "Steady response of the {} 3-DOF at {} Hz (from rest with roll 1e-3 rad, RK4; half peak-to-peak): {}.",
            s.name,
            sig(s.steady[0].frequency_hz, 4),
            s.steady
                .iter()
                .map(|p| match p.outcome.as_str() {
                    "escaped" if p.t_end_s > 0.0 => format!(
                        "A = {}: the response diverges after {} s",
                        mm(p.amplitude_m),
                        sig(p.t_end_s, 3)
                    ),
                    "escaped" => format!("A = {}: the response diverges at once", mm(p.amplitude_m)),
                    _ if p.lateral_m < 1e-6 => format!(
                        "A = {}: z_c - z0 {}, sway decays{}",
                        mm(p.amplitude_m),
                        mm(p.relative_bounce_m),
                        settled(p)
                    ),
                    _ => format!(
                        "A = {}: z_c - z0 {}, y_c {}, theta_c {} rad{}",
                        mm(p.amplitude_m),
                        mm(p.relative_bounce_m),
                        mm(p.lateral_m),
                        sig(p.roll_rad, 3),
                        settled(p)
                    ),
                })
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    report.notes.push(
        "Above the threshold the relative bounce saturates (it hardly grows with the input) and the sway takes the extra energy, \
         in both models: the energy transfer of Figs. 7-9. The air-spring threshold and saturation come at secondary deflections of \
         well over 100 mm, beyond the travel of a real air spring; the model has no bump stop."
            .into(),
    );
}

/// The section (see the module docs).
///
/// # Errors
/// [`ReproduceError`] from the computations or the writes.
pub fn run(ctx: &Context) -> Result<SectionReport, ReproduceError> {
    let mut report = SectionReport::new(SECTION);
    let grids = Grids::new(ctx.quick);
    let spring = AirSpring::new(AirSpringParams::default()).map_err(err)?;
    sweeps(ctx, &mut report, &spring, &grids)?;
    fig4(ctx, &mut report, &spring, &grids)?;
    let o = &grids.options;
    report.notes.push(format!(
        "Dynamic stiffness: first harmonic of the force under z = X sin(2 pi f t) after the transient (RODAS4, rtol {:e}, {} samples \
         per period, converged to {} relative); energy balance with heat transfer (Table 1's h = 200 W/(m^2 K)); limits: isothermal \
         combined volume {}, adiabatic closed chamber {}.",
        o.integrator.tol.rtol,
        o.samples_per_period,
        o.tolerance,
        kn(spring.params().combined_volume_stiffness(1.0)),
        kn(spring.params().closed_chamber_stiffness(spring.params().heat_capacity_ratio))
    ));

    ctx.say("[reproduce] airspring: air-spring vehicle against the quadratic-spring 3-DOF ...");
    let quadratic = [
        ("paper", presets::three_dof("paper").map_err(err)?),
        ("tuned", presets::three_dof("tuned").map_err(err)?),
    ];
    let c = compare(&ThreeDofAirSpring::default(), &quadratic, &grids.vehicle).map_err(err)?;
    vehicle_files(ctx, &mut report, &c)?;
    vehicle_claims(&mut report, &c);
    let tuned = &quadratic[1].1.params;
    report.notes.push(format!(
        "The quadratic law k_z d + a d^2 with a > 0 loses its restoring force in extension beyond k_z / a ({} for `tuned`), \
         where a large response diverges.",
        mm(tuned.k_z / tuned.a)
    ));
    Ok(report)
}
