//! The bump-stop study: the tuned 3-DOF with and without lateral bump
//! stops on its secondary suspension ([`crate::models::ThreeDofBumpStops`],
//! gap and stiffness assumed, see its docs), excited at its bounce
//! frequency at 4.5, 8 and 12 mm: the steady relative bounce, roll and
//! lateral amplitudes, and the suspension's lateral travel; for the
//! figures, the model with stops also at 5, 6, 7, 9, 10 and 11 mm.
//!
//! Steady states come from long RK4 runs (2 ms steps) with the
//! convergence test of the sweeps (every probe's half peak-to-peak value
//! over windows of two excitation periods settled to `1e-6` relative in
//! three windows in a row), from two starts: rest with a roll of
//! `1e-4` rad along the sway mode, and the orbit of the continued swaying
//! branch without stops at the same amplitude (near the threshold the
//! sway grows from rest too slowly for a run of a few thousand seconds).
//! Where that orbit's travel is beyond the gap (at 8 and 12 mm it is ten
//! times the gap), the run with stops starts from it with the sway scaled
//! down to 90 % of the gap instead: from the orbit itself, 0.37 m deep in
//! the stops, the stops' kick throws the roll so far that the quadratic
//! air springs pass the end of their range (`k_z d + a d^2` falls back
//! to zero at `d = -k_z / a`, 0.14 m) and the model escapes, a state no
//! suspension with stops reaches.
//! The swaying branches are also continued for both models: the stops'
//! branch ends where its orbit first touches the stops (a grazing
//! contact, where the period map is not differentiable and the corrector
//! fails; module docs of [`crate::models::three_dof_stops`] and the
//! README on kinks).

use std::time::Instant;

use model_core::analysis::{
    steady_response, Convergence, NotConverged, Parameter, PeriodicForcing, Probe, SteadyOptions,
    SteadyResponse, SwayKind,
};
use model_core::nalgebra::SVector;
use model_core::number::Shortest;
use model_core::{Harmonic, Model};
use rayon::prelude::*;

use super::continued::{self, orbit_amplitudes};
use super::{sig, Context, ReproduceError, SectionReport, Table};
use crate::figures::{LinePlot, Series, SeriesStyle};
use crate::models::{ThreeDof, ThreeDofBumpStops};
use crate::presets;
use crate::sway::{self, Quantity, SweepOver};

const SECTION: &str = "bump-stops";
const PRESET: &str = "tuned";
/// Free lateral travel of the secondary suspension each side (m), an
/// assumption (see [`crate::models::three_dof_stops`]).
pub const GAP_M: f64 = 0.04;
/// Stiffness of one of the two lateral bump stops (N/m), an assumption.
pub const K_STOP_N_PER_M: f64 = 2.0e6;
/// The excitation amplitudes of the study (m).
pub const AMPLITUDES_M: [f64; 3] = [4.5e-3, 8e-3, 12e-3];
/// Further amplitudes of the model with stops, for the figures (m).
pub const CURVE_M: [f64; 6] = [5e-3, 6e-3, 7e-3, 9e-3, 10e-3, 11e-3];
/// Initial roll of the runs from rest (rad).
const SEED_RAD: f64 = 1e-4;
/// RK4 step (s).
const DT_S: f64 = 2e-3;
/// Convergence: relative change per window, windows in a row.
const REL_TOL: f64 = 1e-6;
const CONSECUTIVE: usize = 3;

fn fail(e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::analysis(SECTION, e)
}

/// Where a run starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Start {
    Rest,
    /// The swaying orbit without stops.
    Orbit,
    /// The swaying orbit without stops, its sway (`y_c`, `theta_c` and
    /// their rates) scaled down to a travel of 90 % of the gap: the
    /// orbit itself lies deep inside the stops there (module docs).
    ScaledOrbit,
}

impl Start {
    fn name(self) -> &'static str {
        match self {
            Self::Rest => "rest, theta_c = 1e-4 rad",
            Self::Orbit => "swaying orbit without stops",
            Self::ScaledOrbit => "swaying orbit without stops, sway scaled to 90 % of the gap",
        }
    }
}

/// `x` with its sway scaled so that its lateral travel is `travel`.
fn scaled_sway(x: &SVector<f64, 6>, h: f64, travel: f64) -> SVector<f64, 6> {
    let now = (x[ThreeDof::Y_C] - h * x[ThreeDof::THETA_C]).abs();
    let mut y = *x;
    if now > 0.0 {
        let s = travel / now;
        for i in [
            ThreeDof::Y_C,
            ThreeDof::THETA_C,
            ThreeDof::Y_C_DOT,
            ThreeDof::THETA_C_DOT,
        ] {
            y[i] *= s;
        }
    }
    y
}

/// One steady-state run.
#[derive(Debug, Clone)]
struct Run {
    amplitude_m: f64,
    stops: bool,
    start: Start,
    converged: bool,
    t_end_s: f64,
    relative_bounce_m: f64,
    roll_rad: f64,
    lateral_m: f64,
    peak_travel_m: f64,
    /// Largest relative change of a probe over the last two windows.
    last_change: f64,
    x_end: SVector<f64, 6>,
    /// Why the run escaped, if it did.
    escaped: Option<String>,
}

fn last_change(r: &SteadyResponse<6>) -> f64 {
    r.history
        .iter()
        .filter_map(|h| match h.as_slice() {
            [.., a, b] if *a != 0.0 => Some((b / a - 1.0).abs()),
            _ => None,
        })
        .fold(0.0, f64::max)
}

fn run_one<M: Model<3, 6, 1>>(
    model: &M,
    f_b: f64,
    a: f64,
    x0: &SVector<f64, 6>,
    max_time_s: f64,
) -> Result<(SteadyResponse<6>, continued::OrbitAmplitudes), ReproduceError> {
    let forcing = PeriodicForcing::new(Harmonic::from_hz(a, f_b), 1.0 / f_b);
    let probes = [
        Probe::relative(ThreeDof::Z_C, 0),
        Probe::state(ThreeDof::THETA_C),
        Probe::state(ThreeDof::Y_C),
    ];
    let options = SteadyOptions::default()
        .rk4(DT_S)
        .rel_tol(REL_TOL)
        .consecutive(CONSECUTIVE)
        .min_time(200.0)
        .max_time(max_time_s);
    let r = steady_response(model, &forcing, 0.0, x0, &probes, &options).map_err(fail)?;
    // The travel over two more periods from the end state; the windows
    // start at t = 0 and last two periods, so the end is at phase zero.
    let steps = (1.0 / (f_b * DT_S)).ceil() as usize;
    let x: Vec<f64> = r.x_end.iter().copied().collect();
    let amp = orbit_amplitudes(model, f_b, a, steps, &x);
    Ok((r, amp))
}

/// The section (module docs).
///
/// # Errors
/// [`ReproduceError`] from the analyses or the writes.
pub fn run(ctx: &Context) -> Result<SectionReport, ReproduceError> {
    let mut report = SectionReport::new(SECTION);
    let free = presets::three_dof(PRESET).map_err(fail)?;
    let stopped = ThreeDofBumpStops::with_car_body(&free.params, GAP_M, K_STOP_N_PER_M);
    let mode = sway::sway_mode(&free, SwayKind::LowerCentre).map_err(fail)?;
    let f_b = mode.bounce_frequency_hz;
    let max_time_s = if ctx.quick { 3000.0 } else { 4000.0 };
    report.notes.push(format!(
        "Preset `{PRESET}` at its bounce frequency {} Hz, with and without two lateral bump \
         stops on the secondary suspension's lateral travel y_c - h theta_c: free gap {} mm each \
         side, {} MN/m per stop beyond it. Both values are assumptions of typical magnitude \
         (the paper has no stops; a coach's secondary suspension allows a few centimetres of free \
         lateral travel, and a progressive rubber stop is represented by one linear stiffness), \
         documented in the model `ThreeDofBumpStops`.",
        sig(f_b, 17),
        sig(1e3 * GAP_M, 3),
        sig(1e-6 * K_STOP_N_PER_M, 3)
    ));
    report.notes.push(
        "At the stop's kink the force is continuous and its stiffness jumps. RK4 steps across it \
         with a lower local order in the step that contains it; the Floquet analysis and the \
         shooting integrate the variational equations with the Jacobian of the side each stage is \
         on (no jump term is missing, the force being continuous). Continuation follows smooth \
         branches only: where the orbit first grazes the stop, the period map is not \
         differentiable and the corrector stalls, so the steady states with stops come from RK4."
            .to_owned(),
    );

    ctx.say("[reproduce] bump-stops: continuation ...");
    let started = Instant::now();
    let cont_free = continued::response(
        &free,
        Parameter::Amplitude,
        1e-3,
        AMPLITUDES_M[2],
        f_b,
        SECTION,
    )?;
    let cont_stops = continued::response(
        &stopped,
        Parameter::Amplitude,
        1e-3,
        AMPLITUDES_M[2],
        f_b,
        SECTION,
    )?;
    let t_cont = started.elapsed().as_secs_f64();
    for (name, r) in [("without stops", &cont_free), ("with stops", &cont_stops)] {
        report.notes.push(format!(
            "Continuation {name}, amplitude 1 to 12 mm: {}.",
            continued::summary(r)
        ));
    }
    ctx.write(
        &mut report,
        "bump_stops_continuation_free.csv",
        continued::branches_csv(&cont_free).as_bytes(),
    )?;
    ctx.write(
        &mut report,
        "bump_stops_continuation_stops.csv",
        continued::branches_csv(&cont_stops).as_bytes(),
    )?;

    ctx.say("[reproduce] bump-stops: RK4 steady states ...");
    let started = Instant::now();
    let rest = sway::seeded_state(&mode, SEED_RAD);
    let mut orbits = Vec::new();
    for a in AMPLITUDES_M {
        orbits.push(cont_free.swaying_at(&free, a, SECTION)?);
    }
    let mut jobs: Vec<(f64, bool, Start, SVector<f64, 6>)> = Vec::new();
    for a in CURVE_M {
        if let Some(o) = cont_free.swaying_at(&free, a, SECTION)? {
            let x = scaled_sway(&SVector::from(o.state), free.params.h, 0.9 * GAP_M);
            jobs.push((a, true, Start::ScaledOrbit, x));
        }
    }
    for (a, orbit) in AMPLITUDES_M.iter().zip(&orbits) {
        for stops in [false, true] {
            jobs.push((*a, stops, Start::Rest, rest));
            if let Some(o) = orbit {
                let x = SVector::from(o.state);
                if stops && o.amplitudes.peak_travel_m >= GAP_M {
                    jobs.push((
                        *a,
                        stops,
                        Start::ScaledOrbit,
                        scaled_sway(&x, free.params.h, 0.9 * GAP_M),
                    ));
                } else {
                    jobs.push((*a, stops, Start::Orbit, x));
                }
            }
        }
    }
    let runs: Vec<Run> = jobs
        .par_iter()
        .map(|&(a, stops, start, x0)| {
            let (r, amp) = if stops {
                run_one(&stopped, f_b, a, &x0, max_time_s)?
            } else {
                run_one(&free, f_b, a, &x0, max_time_s)?
            };
            let w = |i: usize| r.last.get(i).copied().unwrap_or_default();
            Ok(Run {
                amplitude_m: a,
                stops,
                start,
                converged: r.is_converged(),
                t_end_s: r.t_end,
                relative_bounce_m: w(0).first_harmonic,
                roll_rad: w(1).half_harmonic,
                lateral_m: w(2).half_harmonic,
                peak_travel_m: amp.peak_travel_m,
                last_change: last_change(&r),
                x_end: r.x_end,
                escaped: match &r.status {
                    Convergence::NotConverged {
                        reason: NotConverged::Escaped { t, reason },
                    } => Some(format!("at {} s, {reason}", sig(*t, 4))),
                    _ => None,
                },
            })
        })
        .collect::<Result<_, ReproduceError>>()?;
    let t_rk4 = started.elapsed().as_secs_f64();

    // The table.
    let mut table = Table::new(
        "Bump stops: steady amplitudes at the bounce frequency, with and without stops",
        &[
            "A [mm]",
            "model",
            "method (start)",
            "converged",
            "relative bounce [mm]",
            "roll [mrad]",
            "lateral y_c [mm]",
            "peak lateral travel [mm]",
            "peak force per stop [kN]",
            "change over the last two windows",
        ],
    );
    let force = |travel: f64| 1e-3 * K_STOP_N_PER_M * (travel - GAP_M).max(0.0);
    let mut csv = String::from(
        "amplitude_m,stops,method,start,converged,t_end_s,relative_bounce_m,roll_rad,lateral_m,peak_travel_m,peak_stop_force_n,last_window_change\n",
    );
    for (i, a) in AMPLITUDES_M.iter().enumerate() {
        for stops in [false, true] {
            let name = if stops { "with stops" } else { "without stops" };
            let cont = if stops {
                cont_stops.swaying_at(&stopped, *a, SECTION)?
            } else {
                orbits[i]
            };
            if let Some(c) = cont {
                let p = &c.amplitudes;
                table.row(vec![
                    sig(1e3 * a, 3),
                    name.into(),
                    format!(
                        "continuation, swaying branch ({})",
                        if c.stable { "stable" } else { "unstable" }
                    ),
                    "corrector to 1e-10".into(),
                    sig(1e3 * p.relative_bounce_m, 6),
                    sig(1e3 * p.roll_rad, 6),
                    sig(1e3 * p.lateral_m, 6),
                    sig(1e3 * p.peak_travel_m, 6),
                    sig(if stops { force(p.peak_travel_m) } else { 0.0 }, 4),
                    "-".into(),
                ]);
                csv.push_str(&format!(
                    "{},{stops},continuation,swaying branch,true,,{},{},{},{},{},\n",
                    Shortest(*a),
                    Shortest(p.relative_bounce_m),
                    Shortest(p.roll_rad),
                    Shortest(p.lateral_m),
                    Shortest(p.peak_travel_m),
                    Shortest(if stops {
                        1e3 * force(p.peak_travel_m)
                    } else {
                        0.0
                    })
                ));
            }
            for r in runs
                .iter()
                .filter(|r| r.amplitude_m == *a && r.stops == stops)
            {
                let f = if stops { force(r.peak_travel_m) } else { 0.0 };
                table.row(vec![
                    sig(1e3 * a, 3),
                    name.into(),
                    format!("RK4 ({})", r.start.name()),
                    match &r.escaped {
                        Some(e) => format!("escaped: {e}"),
                        None if r.converged => format!("yes, at {} s", sig(r.t_end_s, 4)),
                        None => format!("no, after {} s", sig(r.t_end_s, 4)),
                    },
                    sig(1e3 * r.relative_bounce_m, 6),
                    sig(1e3 * r.roll_rad, 6),
                    sig(1e3 * r.lateral_m, 6),
                    sig(1e3 * r.peak_travel_m, 6),
                    sig(f, 4),
                    format!("{:.1e}", r.last_change),
                ]);
                csv.push_str(&format!(
                    "{},{stops},rk4,{},{},{},{},{},{},{},{},{}\n",
                    Shortest(*a),
                    r.start.name().replace(',', ";"),
                    r.converged,
                    Shortest(r.t_end_s),
                    Shortest(r.relative_bounce_m),
                    Shortest(r.roll_rad),
                    Shortest(r.lateral_m),
                    Shortest(r.peak_travel_m),
                    Shortest(1e3 * f),
                    Shortest(r.last_change)
                ));
            }
        }
    }
    for r in runs
        .iter()
        .filter(|r| !AMPLITUDES_M.contains(&r.amplitude_m))
    {
        csv.push_str(&format!(
            "{},{},rk4,{},{},{},{},{},{},{},{},{}\n",
            Shortest(r.amplitude_m),
            r.stops,
            r.start.name().replace(',', ";"),
            r.converged,
            Shortest(r.t_end_s),
            Shortest(r.relative_bounce_m),
            Shortest(r.roll_rad),
            Shortest(r.lateral_m),
            Shortest(r.peak_travel_m),
            Shortest(1e3 * force(r.peak_travel_m)),
            Shortest(r.last_change)
        ));
    }
    report.tables.push(table);
    ctx.write(&mut report, "bump_stops.csv", csv.as_bytes())?;

    // Inside the gap the two models are the same system.
    for a in AMPLITUDES_M {
        let pick = |stops: bool| {
            runs.iter()
                .find(|r| r.amplitude_m == a && r.stops == stops && r.start == Start::Orbit)
        };
        if let (Some(f), Some(s)) = (pick(false), pick(true)) {
            if f.peak_travel_m < GAP_M {
                let d = (f.x_end - s.x_end).amax();
                report.notes.push(format!(
                    "At {} mm the sway without stops stays inside the gap (peak travel {} mm < {} \
                     mm): the runs with and without stops from the same orbit end in states that \
                     differ by {d:e} (largest component).",
                    sig(1e3 * a, 3),
                    sig(1e3 * f.peak_travel_m, 4),
                    sig(1e3 * GAP_M, 3)
                ));
            }
        }
    }
    report.notes.push(format!(
        "Wall time: continuation {} s, {} RK4 runs of up to {} s simulated {} s.",
        sig(t_cont, 2),
        runs.len(),
        max_time_s,
        sig(t_rk4, 2)
    ));

    // Figures: the continued branches without stops (and with, up to the
    // grazing contact), the RK4 steady states of both models.
    // The converged runs by amplitude, the first start of each.
    let rk4_points = |stops: bool, v: &dyn Fn(&Run) -> f64| -> Vec<(f64, f64)> {
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for r in runs.iter().filter(|r| r.stops == stops && r.converged) {
            if !pts.iter().any(|p| p.0 == 1e3 * r.amplitude_m) {
                pts.push((1e3 * r.amplitude_m, v(r)));
            }
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts
    };
    let stops_label = format!(
        "with stops ({} mm gap, 2 x {} MN/m)",
        sig(1e3 * GAP_M, 3),
        sig(1e-6 * K_STOP_N_PER_M, 3)
    );
    for q in Quantity::ALL {
        let value = |r: &Run| {
            1e3 * match q {
                Quantity::RelativeBounce => r.relative_bounce_m,
                Quantity::Roll => r.roll_rad,
                Quantity::Lateral => r.lateral_m,
            }
        };
        let plot = LinePlot::new(
            format!(
                "Bump stops: steady response at f = {} Hz ({PRESET}), with and without stops",
                sig(f_b, 6)
            ),
            "bogie frame bounce amplitude A [mm]",
            q.label(),
        );
        let plot = continued::add_labelled(plot, SweepOver::Amplitude, q, &cont_free, ", no stops");
        let plot =
            continued::add_labelled(plot, SweepOver::Amplitude, q, &cont_stops, ", with stops")
                .series(Series::points(
                    "RK4 steady state, no stops",
                    rk4_points(false, &value),
                ))
                .series(
                    Series::points(
                        format!("RK4 steady state, {stops_label}"),
                        rk4_points(true, &value),
                    )
                    .style(SeriesStyle::LinePoints),
                );
        ctx.figure(&mut report, &format!("bump_stops_{}", q.stem()), &plot)?;
    }
    let travel = |b: &continued::ContinuedBranch| -> Vec<(f64, f64)> {
        b.points
            .iter()
            .map(|p| (1e3 * p.amplitude_m, 1e3 * p.amplitudes.peak_travel_m))
            .collect()
    };
    let mut plot = LinePlot::new(
        format!(
            "Bump stops: peak lateral travel of the secondary suspension at f = {} Hz",
            sig(f_b, 6)
        ),
        "bogie frame bounce amplitude A [mm]",
        "peak |y_c - h theta_c| [mm]",
    );
    for s in &cont_free.swaying {
        plot = plot.series(Series::line(
            "continuation, swaying (2T), no stops",
            travel(s),
        ));
    }
    plot = plot
        .series(
            Series::points(
                "RK4 steady state, no stops",
                rk4_points(false, &|r| 1e3 * r.peak_travel_m),
            )
            .style(SeriesStyle::Points),
        )
        .series(
            Series::points(
                format!("RK4 steady state, {stops_label}"),
                rk4_points(true, &|r| 1e3 * r.peak_travel_m),
            )
            .style(SeriesStyle::LinePoints),
        )
        .series(
            Series::line(
                "free gap",
                vec![(0.0, 1e3 * GAP_M), (1e3 * AMPLITUDES_M[2], 1e3 * GAP_M)],
            )
            .style(SeriesStyle::Dashed),
        );
    ctx.figure(&mut report, "bump_stops_travel", &plot)?;
    Ok(report)
}
