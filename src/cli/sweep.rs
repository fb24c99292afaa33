//! `carbody sweep`: steady amplitudes of the 3-DOF under
//! `z0 = A cos(2 pi f t)` along a sweep of the frequency (at a fixed `A`)
//! or of the amplitude (at a fixed `f`), up, down or both, with the
//! first-order multiple-scales curves beside them (paper Figs. 7-8).
//!
//! Each point of a direction starts from the final state of the previous
//! one (jumps and hysteresis show); the first starts at rest with the
//! initial roll along the sway mode, and a point whose sway has decayed
//! below that perturbation is re-seeded with it (see [`crate::sway`]).
//! A point is integrated window by window (two excitation periods) until
//! every amplitude changes by less than `--rel-tol` per window in three
//! windows in a row after `--min-time-s`, or `--max-time-s` passes
//! (`converged` false). Directions run in parallel; a progress bar is
//! drawn on stderr when it is a terminal.
//!
//! # Files
//! In `--output DIR`:
//! - `sweep.csv`: `direction,frequency_hz,amplitude_m,relative_bounce_m,bounce_m,roll_rad,lateral_m,relative_bounce_hpp_m,roll_hpp_rad,lateral_hpp_m,converged,reseeded,t_end_s,initial_roll_rad`,
//!   one line per point in the order visited (all `up` points first).
//!   `relative_bounce_m` and `bounce_m` are the amplitudes of the harmonic
//!   at `f` of `z_c - z0` and `z_c`, `roll_rad` and `lateral_m` those of
//!   the harmonic at `f / 2` of `theta_c` and `y_c` (the sway responds at
//!   half the excitation frequency), over the last window; `_hpp` are half
//!   peak-to-peak values. SI units.
//! - `sweep_mms.csv`: the multiple-scales steady states on a grid ten
//!   times finer over the same range: `frequency_hz,amplitude_m,threshold_amplitude_m,coupled_solutions,single_relative_bounce_m,single_stable,plus_relative_bounce_m,plus_roll_rad,plus_lateral_m,plus_stable,minus_relative_bounce_m,minus_roll_rad,minus_lateral_m,minus_stable`
//!   (empty cells where a branch does not exist).
//! - `sweep.json`: the settings (model, preset, parameters, the sweep,
//!   the initial roll, the integration and convergence settings, the sway
//!   mode) and the counts of converged and re-seeded points.
//! - `sweep.svg`/`.png` (roll), `sweep_relative_bounce.svg`/`.png`,
//!   `sweep_lateral.svg`/`.png`: the numerical points of each direction
//!   and the MMS branches (stable as lines, unstable as markers).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use model_core::analysis::{
    steady_sweep, PeriodicForcing, Probe, Reseed, SteadyOptions, SwayKind, SweepDirection,
};
use model_core::number::Shortest;
use model_core::{Harmonic, Model};
use serde::Serialize;

use super::common::{
    count_in, csv_text, input_index, json_text, three_dof, time_steps, Built, Excited, ModelArgs,
    ModelName, MAX_POINTS, MAX_THREADS,
};
use super::error::CliError;
use super::sway_args::{DetuningArg, ProjectionArg, SwayArg};
use crate::figures::{Figure, LinePlot, Series, SeriesStyle};
use crate::models::ThreeDof;
use crate::output::write_atomic;
use crate::sway::{self, kind_name, NamedValues, Quantity, SwayJson, SweepOver, SweepSettings};

/// What is swept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OverArg {
    /// The excitation frequency [Hz] (give `--amplitude-m`).
    Frequency,
    /// The excitation amplitude [m] (give `--frequency-hz`).
    Amplitude,
}

/// Sweep direction(s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DirectionArg {
    /// Ascending values.
    Up,
    /// Descending values.
    Down,
    /// Up, then down (run in parallel).
    Both,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// The swept quantity.
    #[arg(long, value_enum)]
    over: OverArg,
    /// First value of the sweep [Hz or m].
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    from: f64,
    /// Last value of the sweep [Hz or m].
    #[arg(long, value_name = "Y", allow_hyphen_values = true)]
    to: f64,
    /// Number of equally spaced values, ends included (at most 10 000).
    #[arg(long, value_name = "N")]
    steps: usize,
    /// Direction(s).
    #[arg(long, value_enum, default_value = "both")]
    direction: DirectionArg,
    /// Excitation amplitude A of a frequency sweep [m; for another model
    /// in the unit of its `--input`].
    #[arg(
        long,
        value_name = "A",
        allow_hyphen_values = true,
        visible_alias = "amplitude"
    )]
    amplitude_m: Option<f64>,
    /// The excited input of a model other than the paper's (default: its
    /// first input); the others stay at rest.
    #[arg(long, value_name = "NAME")]
    input: Option<String>,
    /// Excitation frequency f of an amplitude sweep [Hz].
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    frequency_hz: Option<f64>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    output: PathBuf,
    /// Largest RK4 step [s].
    #[arg(
        long,
        value_name = "S",
        default_value_t = 2e-3,
        allow_hyphen_values = true
    )]
    dt_s: f64,
    /// Longest run of one point [s]; at most 1e9 steps of `--dt-s`.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1500.0,
        allow_hyphen_values = true
    )]
    max_time_s: f64,
    /// No point is declared converged before this time [s].
    #[arg(
        long,
        value_name = "S",
        default_value_t = 100.0,
        allow_hyphen_values = true
    )]
    min_time_s: f64,
    /// Largest relative change of an amplitude per window for convergence.
    #[arg(
        long,
        value_name = "TOL",
        default_value_t = 1e-4,
        allow_hyphen_values = true
    )]
    rel_tol: f64,
    /// Initial roll along the sway mode, and the re-seed level [rad].
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 1e-4,
        allow_hyphen_values = true
    )]
    initial_roll_rad: f64,
    /// Sway mode of the initial perturbation and of the MMS curves.
    #[arg(long, value_enum, default_value = "lower")]
    sway: SwayArg,
    /// Projection of the MMS curves.
    #[arg(long, value_enum, default_value = "exact")]
    projection: ProjectionArg,
    /// Detuning of the MMS curves.
    #[arg(long, value_enum, default_value = "consistent")]
    detuning: DetuningArg,
    /// Worker threads (0: rayon's default, all cores or RAYON_NUM_THREADS), at most 1024.
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
}

/// `n` equally spaced values from `a` to `b`, ends exact.
fn values(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    let m = (n - 1) as f64;
    (0..n)
        .map(|i| match i {
            0 => a,
            _ if i + 1 == n => b,
            _ => (a * (m - i as f64) + b * i as f64) / m,
        })
        .collect()
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    write_atomic(path, text.as_bytes())
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

/// The directions of `--direction`.
fn directions(d: DirectionArg) -> Vec<SweepDirection> {
    match d {
        DirectionArg::Up => vec![SweepDirection::Up],
        DirectionArg::Down => vec![SweepDirection::Down],
        DirectionArg::Both => vec![SweepDirection::Up, SweepDirection::Down],
    }
}

/// The checked sweep: what is swept, its values and the fixed value.
fn sweep_values(a: &SweepArgs) -> Result<(SweepOver, Vec<f64>, f64), CliError> {
    if !(a.from.is_finite() && a.to.is_finite()) {
        return Err(CliError::BadInput(
            "`--from` and `--to` must be finite".into(),
        ));
    }
    count_in("--steps", a.steps, 1, MAX_POINTS)?;
    time_steps("--max-time-s", a.max_time_s, "--dt-s", a.dt_s)?;
    if a.steps > 1 && a.from == a.to {
        return Err(CliError::BadInput(
            "`--from` and `--to` must differ when `--steps` is above 1".into(),
        ));
    }
    let vs = values(a.from, a.to, a.steps);
    let (over, fixed) = match a.over {
        OverArg::Frequency => {
            if a.frequency_hz.is_some() {
                return Err(CliError::BadInput(
                    "`--over frequency` sweeps the frequency: give `--amplitude-m`, not \
                     `--frequency-hz`"
                        .into(),
                ));
            }
            let Some(amp) = a.amplitude_m else {
                return Err(CliError::BadInput(
                    "`--over frequency` needs `--amplitude-m`".into(),
                ));
            };
            if !(amp.is_finite() && amp >= 0.0) {
                return Err(CliError::BadInput(format!(
                    "`--amplitude-m` must be finite and not negative, got {amp}"
                )));
            }
            if let Some(f) = vs.iter().find(|f| **f <= 0.0) {
                return Err(CliError::BadInput(format!(
                    "the frequencies must be positive, got {f} Hz"
                )));
            }
            (SweepOver::Frequency, amp)
        }
        OverArg::Amplitude => {
            if a.amplitude_m.is_some() {
                return Err(CliError::BadInput(
                    "`--over amplitude` sweeps the amplitude: give `--frequency-hz`, not \
                     `--amplitude-m`"
                        .into(),
                ));
            }
            let Some(f) = a.frequency_hz else {
                return Err(CliError::BadInput(
                    "`--over amplitude` needs `--frequency-hz`".into(),
                ));
            };
            if !(f.is_finite() && f > 0.0) {
                return Err(CliError::BadInput(format!(
                    "`--frequency-hz` must be finite and positive, got {f}"
                )));
            }
            if let Some(x) = vs.iter().find(|x| **x < 0.0) {
                return Err(CliError::BadInput(format!(
                    "the amplitudes must not be negative, got {x} m"
                )));
            }
            (SweepOver::Amplitude, f)
        }
    };
    Ok((over, vs, fixed))
}

pub fn run(a: &SweepArgs) -> Result<(), CliError> {
    let (over, vs, fixed) = sweep_values(a)?;
    if a.model.builtin()? == ModelName::TenDof {
        return Err(CliError::BadInput(
            "`sweep` drives the 3-DOF bogie frame bounce z0 = A cos(2 pi f t); `--model \
             ten-dof` has four wheelset inputs (use `compare` or `simulate` for it)"
                .into(),
        ));
    }
    let settings = settings_of(a);
    if a.input.is_some() {
        return Err(CliError::BadInput(
            "`--input` names the excited input of a model other than the paper's; the 3-DOF \
             sweep drives z0"
                .into(),
        ));
    }
    let directions = directions(a.direction);
    let model = three_dof(&a.model)?;
    let kind: SwayKind = a.sway.into();
    // The MMS curve first: it checks the model (sway mode, projection)
    // before the long runs.
    let fine = if vs.len() > 1 {
        values(a.from, a.to, (10 * (vs.len() - 1) + 1).min(4001))
    } else {
        vs.clone()
    };
    let mms = sway::mms_curve(
        &model,
        kind,
        a.projection.into(),
        a.detuning.into(),
        over,
        &fine,
        fixed,
    )?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(count_in("--threads", a.threads, 0, MAX_THREADS)?)
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
    let total = (vs.len() * directions.len()) as u64;
    let progress = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} points, eta {eta}")
    {
        progress.set_style(style.progress_chars("=> "));
    }
    let tick = || progress.inc(1);
    let rows = model_core::parallel::install(&pool, || {
        sway::sweep(
            &model,
            over,
            &vs,
            fixed,
            &directions,
            kind,
            &settings,
            &tick,
        )
    });
    progress.finish_and_clear();
    let rows = rows?;
    let sway_mode = sway::sway_mode(&model, kind)?;
    let converged = rows.iter().filter(|r| r.converged).count();
    let reseeded = rows.iter().filter(|r| r.reseeded).count();
    let meta = ThreeDofSweepMeta {
        model: ThreeDof::NAME,
        preset: &a.model.preset,
        params: sway::param_values(&model)?,
        excitation: Excited::of("z0"),
        over: match over {
            SweepOver::Frequency => "frequency",
            _ => "amplitude",
        },
        values: &vs,
        fixed: match over {
            SweepOver::Frequency => FixedSi::Amplitude { amplitude_m: fixed },
            _ => FixedSi::Frequency {
                frequency_hz: fixed,
            },
        },
        directions: directions
            .iter()
            .map(|d| sway::direction_name(*d))
            .collect(),
        initial_roll_rad: settings.initial_roll_rad,
        initial_state: "rest with theta_c = initial_roll_rad and y_c = rho initial_roll_rad \
                        (along the sway mode); re-seeded when the sway decays below it",
        settings: &settings,
        sway: SwayJson::from(&sway_mode),
        mms: SweepMms {
            projection: sway::projection_name(a.projection.into()),
            detuning: sway::detuning_name(a.detuning.into()),
            points: fine.len(),
        },
        points: rows.len(),
        converged_points: converged,
        reseeded_points: reseeded,
    };
    let title = |what: &str| {
        format!(
            "3-DOF (preset {}): {what}, {}",
            a.model.preset,
            match over {
                SweepOver::Frequency => format!("A = {} mm", fixed * 1e3),
                _ => format!("f = {fixed} Hz"),
            }
        )
    };
    // Figures are rendered before any file is written, so that a failed
    // figure leaves no partial output.
    let figures: Vec<(&str, String, crate::figures::LinePlot)> = [
        ("sweep", Quantity::Roll, "roll amplitude"),
        (
            "sweep_relative_bounce",
            Quantity::RelativeBounce,
            "relative bounce amplitude",
        ),
        ("sweep_lateral", Quantity::Lateral, "lateral amplitude"),
    ]
    .into_iter()
    .map(|(stem, q, what)| {
        let plot = sway::sweep_figure(&title(what), over, q, &rows, &mms);
        (stem, title(what), plot)
    })
    .collect();
    for (_, _, plot) in &figures {
        plot.to_svg().map_err(|e| CliError::Failed(e.to_string()))?;
    }
    let mut written = Vec::new();
    for (name, text) in [
        (
            "sweep.csv",
            sway::sweep_csv(&rows, settings.initial_roll_rad),
        ),
        ("sweep_mms.csv", sway::mms_csv(&mms)),
        ("sweep.json", json_text(&meta)?),
    ] {
        let path = a.output.join(name);
        write_file(&path, &text)?;
        written.push(path);
    }
    for (stem, _, plot) in &figures {
        let [svg, png] = plot
            .write(&a.output.join(stem))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        written.push(svg);
        written.push(png);
    }
    eprintln!(
        "{} points ({converged} converged, {reseeded} re-seeded; {} sway, initial roll {} rad); wrote {}",
        rows.len(),
        kind_name(kind),
        settings.initial_roll_rad,
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    unconverged_hint(rows.len() - converged, a.max_time_s);
    Ok(())
}

/// One DOF's amplitudes at a point of a generic sweep (in the DOF's
/// unit), over the last window of two excitation periods.
#[derive(Debug, Clone, Serialize)]
pub struct DofAmplitudes {
    /// The DOF's declared name.
    pub dof: &'static str,
    /// Amplitude of the harmonic at the excitation frequency `f`.
    pub first_harmonic: f64,
    /// Amplitude of the harmonic at `f / 2` (a parametrically excited
    /// DOF responds there).
    pub half_harmonic: f64,
    /// Half peak-to-peak value.
    pub half_peak_to_peak: f64,
}

/// One point of a generic sweep.
#[derive(Debug, Clone, Serialize)]
pub struct GenericSweepRow {
    /// `up` or `down`.
    pub direction: &'static str,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude, in the input's unit.
    pub amplitude: f64,
    /// Every DOF's amplitudes, in declaration order.
    pub dofs: Vec<DofAmplitudes>,
    /// True when every amplitude settled.
    pub converged: bool,
    /// True when the start was re-seeded with the initial sway.
    pub reseeded: bool,
    /// Time integrated (s).
    pub t_end_s: f64,
}

/// The summary JSON of the 3-DOF's sweep (`sweep.json`).
#[derive(Debug, Serialize)]
struct ThreeDofSweepMeta<'a> {
    model: &'a str,
    preset: &'a str,
    params: NamedValues,
    excitation: Excited<'a>,
    over: &'static str,
    values: &'a [f64],
    fixed: FixedSi,
    directions: Vec<&'static str>,
    initial_roll_rad: f64,
    initial_state: &'static str,
    settings: &'a SweepSettings,
    sway: SwayJson,
    mms: SweepMms,
    points: usize,
    converged_points: usize,
    reseeded_points: usize,
}

/// The fixed excitation of the 3-DOF's sweep, in SI units.
#[derive(Debug, Serialize)]
#[serde(untagged)]
enum FixedSi {
    Amplitude { amplitude_m: f64 },
    Frequency { frequency_hz: f64 },
}

/// The multiple-scales curve beside the 3-DOF's sweep.
#[derive(Debug, Serialize)]
struct SweepMms {
    projection: &'static str,
    detuning: &'static str,
    points: usize,
}

/// The summary JSON of a generic sweep (`sweep.json`).
#[derive(Debug, Serialize)]
struct GenericSweepMeta<'a> {
    model: &'a str,
    preset: &'a str,
    params: NamedValues,
    excitation: Excited<'a>,
    over: &'static str,
    values: &'a [f64],
    fixed: Fixed,
    directions: Vec<&'static str>,
    initial_state: String,
    initial_roll_rad: Option<f64>,
    settings: &'a SweepSettings,
    points: usize,
    converged_points: usize,
    reseeded_points: usize,
}

#[derive(Debug, Serialize)]
#[serde(untagged)]
enum Fixed {
    Amplitude { amplitude: f64 },
    Frequency { frequency_hz: f64 },
}

/// The CSV of a generic sweep: `direction,frequency_hz,amplitude`, then
/// for every DOF `<dof>_h1,<dof>_h05,<dof>_hpp`, then
/// Says on stderr how many points stopped at `--max-time-s` before their
/// amplitudes settled, and how to give them longer; nothing when all
/// converged.
fn unconverged_hint(unconverged: usize, max_time_s: f64) {
    if unconverged > 0 {
        eprintln!(
            "note: {unconverged} point(s) stopped at --max-time-s {} s before their amplitudes \
             settled (`converged` false in sweep.csv); their amplitudes are the last window's. \
             Raise --max-time-s or loosen --rel-tol to settle them",
            Shortest(max_time_s)
        );
    }
}

/// `converged,reseeded,t_end_s`.
fn generic_sweep_csv(dofs: &[&str], rows: &[GenericSweepRow]) -> Result<String, CliError> {
    let mut header: Vec<String> = ["direction", "frequency_hz", "amplitude"]
        .map(String::from)
        .to_vec();
    for d in dofs {
        header.extend([format!("{d}_h1"), format!("{d}_h05"), format!("{d}_hpp")]);
    }
    header.extend(["converged", "reseeded", "t_end_s"].map(String::from));
    let records = rows.iter().map(|r| {
        let mut rec = vec![
            r.direction.to_owned(),
            Shortest(r.frequency_hz).to_string(),
            Shortest(r.amplitude).to_string(),
        ];
        for d in &r.dofs {
            rec.extend(
                [d.first_harmonic, d.half_harmonic, d.half_peak_to_peak]
                    .map(|v| Shortest(v).to_string()),
            );
        }
        rec.extend([
            r.converged.to_string(),
            r.reseeded.to_string(),
            Shortest(r.t_end_s).to_string(),
        ]);
        rec
    });
    csv_text("the sweep table", &header, records)
}

/// `sweep` for any registered model: the steady amplitudes of every DOF
/// under `u = A cos(2 pi f t)` on `--input` (the other inputs at rest)
/// along a sweep of `f` or `A`, up and/or down. A model with lateral and
/// roll roles starts with the initial roll along its sway mode and is
/// re-seeded when its sway decays below it; any other model starts from
/// its rest state and is never re-seeded.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &Built<M>,
    a: &SweepArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU> + Sync,
{
    let (over, vs, fixed) = sweep_values(a)?;
    let input = input_index::<M, NQ, NX, NU>(a.input.as_deref())?;
    let settings = generic_settings(a)?;
    let directions = directions(a.direction);
    let model = &b.model;
    let kind: SwayKind = a.sway.into();
    let seed = settings.initial_roll_rad;
    // The start, and the re-seeding of a collapsed sway, from the roles.
    let (x0, reseed, initial_state, initial_roll) =
        match (M::ROLES.sway_pair(), sway::sway_mode(model, kind)) {
            (Some((iy, it)), Ok(s)) => {
                let x0 = sway::seeded_rest_state(model, &s, seed)?;
                let (reseed, text) = seeded_start(
                    seed,
                    (iy, M::STATE_NAMES[iy]),
                    (it, M::STATE_NAMES[it]),
                    s.rho_m,
                    kind,
                );
                (x0, Some(reseed), text, Some(seed))
            }
            _ => (model.rest_state(), None, rest_start(), None),
        };
    let probes = dof_probes(NQ);
    let options = steady_options(&settings);
    let family = move |v: f64| {
        let (f, amp) = over.point(v, fixed);
        PeriodicForcing::new(Harmonic::from_hz(amp, f).on_input::<NU>(input), 1.0 / f)
    };
    let pool = worker_pool(a.threads)?;
    let branches = model_core::parallel::install(&pool, || {
        steady_sweep(
            model,
            &vs,
            family,
            &x0,
            &probes,
            &options,
            &directions,
            reseed.as_ref(),
        )
    })
    .map_err(failed)?;
    let params = sway::param_values(model)?;
    let mut points = Vec::new();
    for branch in &branches {
        for p in &branch.points {
            points.push(Swept {
                direction: branch.direction,
                value: p.value,
                reseeded: p.reseeded,
                last: &p.response.last,
                converged: p.response.is_converged(),
                t_end_s: p.response.t_end,
            });
        }
    }
    write_generic(GenericSweep {
        args: a,
        name: &b.name,
        preset: &b.preset,
        dofs: &M::DOF_NAMES,
        input: M::INPUT_NAMES[input],
        params,
        over,
        values: &vs,
        fixed,
        directions: &directions,
        initial_state,
        initial_roll,
        settings: &settings,
        points: &points,
    })
}

fn failed(e: model_core::analysis::AnalysisError) -> CliError {
    CliError::Failed(e.to_string())
}

/// The sweep settings the flags give.
fn settings_of(a: &SweepArgs) -> SweepSettings {
    SweepSettings {
        dt_s: a.dt_s,
        max_time_s: a.max_time_s,
        min_time_s: a.min_time_s,
        rel_tol: a.rel_tol,
        initial_roll_rad: a.initial_roll_rad,
        ..SweepSettings::default()
    }
}

/// The settings of a generic sweep, checked.
fn generic_settings(a: &SweepArgs) -> Result<SweepSettings, CliError> {
    let settings = settings_of(a);
    settings.validate()?;
    Ok(settings)
}

/// The re-seeding of a collapsed sway and the description of the seeded
/// start, for the lateral state `(index, name)` and the roll state
/// `(index, name)` of a sway mode of radius `rho`.
fn seeded_start(
    seed: f64,
    (iy, lateral): (usize, &str),
    (it, roll): (usize, &str),
    rho: f64,
    kind: SwayKind,
) -> (Reseed, String) {
    let reseed =
        Reseed::new(vec![(it, seed), (iy, rho * seed)]).below(seed.abs() * rho.abs().max(1.0));
    let text = format!(
        "rest with the roll {} = initial_roll_rad and the lateral {} = rho \
                     initial_roll_rad (rho = {} m, the {} sway mode); re-seeded when both \
                     fall to at most initial_roll_rad max(1, |rho|)",
        roll,
        lateral,
        Shortest(rho),
        kind_name(kind)
    );
    (reseed, text)
}

/// The description of a start at rest.
fn rest_start() -> String {
    "the model's rest state (no lateral and roll roles: no initial sway)".to_owned()
}

/// One probe per DOF, with the floor of a generic sweep.
fn dof_probes(nq: usize) -> Vec<Probe> {
    (0..nq).map(|i| Probe::state(i).with_floor(1e-12)).collect()
}

/// The steady-state options of `settings`.
fn steady_options(settings: &SweepSettings) -> SteadyOptions {
    SteadyOptions::default()
        .rk4(settings.dt_s)
        .rel_tol(settings.rel_tol)
        .consecutive(settings.consecutive)
        .min_time(settings.min_time_s)
        .max_time(settings.max_time_s)
}

/// The worker threads of `--threads`.
fn worker_pool(threads: usize) -> Result<rayon::ThreadPool, CliError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(count_in("--threads", threads, 0, MAX_THREADS)?)
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))
}

/// What a generic sweep found at one point, apart from the state size.
struct Swept<'a> {
    direction: SweepDirection,
    value: f64,
    reseeded: bool,
    last: &'a [model_core::analysis::WindowAmplitude],
    converged: bool,
    t_end_s: f64,
}

/// Everything the files of a generic sweep are written from.
struct GenericSweep<'a> {
    args: &'a SweepArgs,
    name: &'a str,
    preset: &'a str,
    dofs: &'a [&'static str],
    input: &'a str,
    params: NamedValues,
    over: SweepOver,
    values: &'a [f64],
    fixed: f64,
    directions: &'a [SweepDirection],
    initial_state: String,
    initial_roll: Option<f64>,
    settings: &'a SweepSettings,
    points: &'a [Swept<'a>],
}

/// The files and the report of a generic sweep (`sweep.csv`,
/// `sweep.json`, one figure per DOF).
fn write_generic(g: GenericSweep<'_>) -> Result<(), CliError> {
    let (a, over, fixed, directions) = (g.args, g.over, g.fixed, g.directions);
    let mut rows = Vec::new();
    for p in g.points {
        let (f, amp) = over.point(p.value, fixed);
        let dofs = (0..g.dofs.len())
            .map(|i| {
                let w = p.last.get(i).copied().unwrap_or_default();
                DofAmplitudes {
                    dof: g.dofs[i],
                    first_harmonic: w.first_harmonic,
                    half_harmonic: w.half_harmonic,
                    half_peak_to_peak: w.half_peak_to_peak,
                }
            })
            .collect();
        rows.push(GenericSweepRow {
            direction: sway::direction_name(p.direction),
            frequency_hz: f,
            amplitude: amp,
            dofs,
            converged: p.converged,
            reseeded: p.reseeded,
            t_end_s: p.t_end_s,
        });
    }
    let converged = rows.iter().filter(|r| r.converged).count();
    let reseeded = rows.iter().filter(|r| r.reseeded).count();
    let meta = GenericSweepMeta {
        model: g.name,
        preset: g.preset,
        params: g.params,
        excitation: Excited::of(g.input),
        over: match over {
            SweepOver::Frequency => "frequency",
            _ => "amplitude",
        },
        values: g.values,
        fixed: match over {
            SweepOver::Frequency => Fixed::Amplitude { amplitude: fixed },
            _ => Fixed::Frequency {
                frequency_hz: fixed,
            },
        },
        directions: directions
            .iter()
            .map(|d| sway::direction_name(*d))
            .collect(),
        initial_state: g.initial_state,
        initial_roll_rad: g.initial_roll,
        settings: g.settings,
        points: rows.len(),
        converged_points: converged,
        reseeded_points: reseeded,
    };
    let x_label = match over {
        SweepOver::Frequency => "excitation frequency f [Hz]",
        _ => "excitation amplitude A",
    };
    let plots: Vec<(String, LinePlot)> = (0..g.dofs.len())
        .map(|i| {
            let dof = g.dofs[i];
            let mut plot = LinePlot::new(
                format!("{} (preset {}): {dof}, half peak-to-peak", g.name, g.preset),
                x_label,
                format!("{dof} amplitude [SI]"),
            );
            for d in directions {
                let name = sway::direction_name(*d);
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|r| r.direction == name)
                    .map(|r| {
                        let x = match over {
                            SweepOver::Frequency => r.frequency_hz,
                            _ => r.amplitude,
                        };
                        (x, r.dofs[i].half_peak_to_peak)
                    })
                    .collect();
                plot = plot.series(Series::points(name, pts).style(SeriesStyle::LinePoints));
            }
            (format!("sweep_{dof}"), plot)
        })
        .collect();
    for (_, plot) in &plots {
        plot.to_svg().map_err(|e| CliError::Failed(e.to_string()))?;
    }
    let table = generic_sweep_csv(g.dofs, &rows)?;
    let mut written = Vec::new();
    for (name, text) in [("sweep.csv", table), ("sweep.json", json_text(&meta)?)] {
        let path = a.output.join(name);
        write_file(&path, &text)?;
        written.push(path);
    }
    for (stem, plot) in &plots {
        let [svg, png] = plot
            .write(&a.output.join(stem))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        written.push(svg);
        written.push(png);
    }
    eprintln!(
        "{} points ({converged} converged, {reseeded} re-seeded); wrote {}",
        rows.len(),
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    unconverged_hint(rows.len() - converged, a.max_time_s);
    Ok(())
}
