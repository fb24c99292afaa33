//! `carbody continue`: the continuation of a model's periodic responses
//! ([`model_core::analysis::continuation`]) for any model the command
//! line registers. This module holds the arguments and a generic runner;
//! the model (its preset and parameters) and the input the harmonic
//! excitation drives come from the caller.
//!
//! The excitation is `u_input = A cos(2 pi f t)` (every other input at
//! rest). The branch starts at the model's rest state, continues in
//! `--param` from `--from` to `--to`, and, with `--switch-at-pd`, follows
//! the period-doubled branch from every period doubling; with
//! `--two-param NAME2`, the first period doubling (or, without one, the
//! first fold) is continued in the two parameters, `NAME2` over
//! `--two-param-from` to `--two-param-to`. `--segments` sets the
//! shooting segments, `--steps-per-period` the minimum RK4 steps per
//! excitation period (256 by default, as `threshold`'s).
//!
//! Written to `--output DIR`, each file atomically:
//! - `points.csv`: one row per point of every branch ([`POINTS_CSV_COLUMNS`],
//!   then per state its mean, peak-to-peak and harmonic amplitudes at `f`
//!   and `f / 2`);
//! - `continuation.json`: `{"parameter", "points": [{..., "residual",
//!   "relative_residual"}, ...], "bifurcations":
//!   [{"kind": "fold" | "period-doubling" | "neimark-sacker", "parameter",
//!   ...}], "stop", "branches": [...], "curve"}`;
//! - `diagram_<dof>.svg` and `.png` per DOF: half the peak-to-peak value
//!   against the parameter, stable solid, unstable dashed, bifurcations
//!   marked.
//!
//! `--format json` prints `continuation.json` to stdout, `text` a
//! summary.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use model_core::analysis::continuation::{MAX_POINTS, MAX_SEGMENTS, MAX_STEPS_PER_PERIOD};
use model_core::analysis::{
    continue_bifurcation, continue_orbits, switch_at_period_doubling, Bifurcation,
    BifurcationCurve, BifurcationKind, Branch, ContinuationError, ContinuationOptions,
    ContinuationPoint, Forcing, Parameter, StopReason,
};
use model_core::{Model, PhasedHarmonic};
use serde::Serialize;
use serde_json::Value;

use crate::cli::common::emit;
use crate::cli::error::CliError;
use crate::figures::{Figure, LinePlot, Series, SeriesStyle};
use crate::output::write_atomic;
use model_core::number::Shortest;

/// What `carbody continue` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ContinueFormat {
    /// `continuation.json` on stdout.
    Json,
    /// A summary of the branches and bifurcations.
    Text,
}

/// Arguments of `carbody continue` (module docs).
#[derive(Debug, Clone, Args)]
pub struct ContinueArgs {
    /// The continuation parameter: `frequency` (Hz), `amplitude` (input
    /// units, m for a displacement) or a model parameter name.
    #[arg(long)]
    pub param: String,
    /// Start of the parameter range.
    #[arg(long, allow_hyphen_values = true)]
    pub from: f64,
    /// End of the parameter range.
    #[arg(long, allow_hyphen_values = true)]
    pub to: f64,
    /// Excitation frequency (Hz), unless `--param frequency`.
    #[arg(long = "frequency-hz")]
    pub frequency_hz: Option<f64>,
    /// Excitation amplitude, unless `--param amplitude`.
    #[arg(long)]
    pub amplitude: Option<f64>,
    /// Follow the period-doubled branch from every period doubling.
    #[arg(long = "switch-at-pd")]
    pub switch_at_pd: bool,
    /// Continue the first period doubling (or fold) in this second
    /// parameter too.
    #[arg(long = "two-param", requires_all = ["two_param_from", "two_param_to"])]
    pub two_param: Option<String>,
    /// Start of the second parameter's range.
    #[arg(long = "two-param-from", allow_hyphen_values = true)]
    pub two_param_from: Option<f64>,
    /// End of the second parameter's range.
    #[arg(long = "two-param-to", allow_hyphen_values = true)]
    pub two_param_to: Option<f64>,
    /// Largest number of points per branch (at most 100 000).
    #[arg(long = "max-points", default_value_t = 2000)]
    pub max_points: usize,
    /// Shooting segments (1: single shooting; at most 64).
    #[arg(long, default_value_t = 1)]
    pub segments: usize,
    /// Minimum RK4 steps per excitation period (at most 1 000 000; more
    /// when the Jacobian at the rest state needs them, as in `threshold`).
    #[arg(long = "steps-per-period", default_value_t = 256)]
    pub steps_per_period: usize,
    /// Output directory.
    #[arg(long)]
    pub output: PathBuf,
    /// What to print.
    #[arg(long, value_enum, default_value_t = ContinueFormat::Text)]
    pub format: ContinueFormat,
}

/// The leading columns of `points.csv`.
pub const POINTS_CSV_COLUMNS: &str =
    "branch,period_multiple,parameter,frequency_hz,amplitude,stable,max_multiplier,arclength";

fn cli_error(e: ContinuationError) -> CliError {
    match e {
        ContinuationError::InvalidSetting { .. }
        | ContinuationError::TooLarge { .. }
        | ContinuationError::Param(_)
        | ContinuationError::SameParameters { .. }
        | ContinuationError::WrongKind { .. } => CliError::BadInput(e.to_string()),
        other => CliError::Failed(other.to_string()),
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    write_atomic(path, bytes)
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

/// The forcing of the parameters that are not continued.
fn forcing_of(args: &ContinueArgs, parameter: &Parameter) -> Result<Forcing, CliError> {
    let need = |v: Option<f64>, flag: &str| {
        v.ok_or_else(|| {
            CliError::BadInput(format!(
                "`{flag}` is required when `--param` is `{}`",
                parameter.name()
            ))
        })
    };
    let (f, a) = match parameter {
        Parameter::Frequency => (args.from, need(args.amplitude, "--amplitude")?),
        Parameter::Amplitude => (need(args.frequency_hz, "--frequency-hz")?, args.from),
        Parameter::Model(_) => (
            need(args.frequency_hz, "--frequency-hz")?,
            need(args.amplitude, "--amplitude")?,
        ),
    };
    if !(f.is_finite() && f > 0.0) {
        return Err(CliError::BadInput(format!(
            "the excitation frequency must be finite and positive, got {f} Hz"
        )));
    }
    if !a.is_finite() {
        return Err(CliError::BadInput(format!(
            "the excitation amplitude must be finite, got {a}"
        )));
    }
    Ok(Forcing::new(f, a))
}

/// Runs `carbody continue` on `model` with the harmonic excitation on
/// input `input` (module docs).
///
/// # Errors
/// [`CliError::BadInput`] for invalid arguments (an input index out of
/// range, a missing `--frequency-hz` or `--amplitude`, an unknown
/// parameter, a count above its limit); [`CliError::Failed`] when no
/// first orbit is found or a file cannot be written.
pub fn run_continue<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    input: usize,
    args: &ContinueArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU> + Clone,
{
    let (parameter, forcing, options) = checked(args, input, NU)?;
    let family = move |f: f64, a: f64| {
        let mut amplitude = [0.0; NU];
        amplitude[input] = a;
        PhasedHarmonic {
            amplitude,
            omega: 2.0 * std::f64::consts::PI * f,
            phase: [0.0; NU],
        }
    };
    let main = continue_orbits(
        model,
        family,
        forcing,
        &parameter,
        args.from,
        args.to,
        &model.rest_state(),
        &options,
    )
    .map_err(cli_error)?;
    let mut branches = vec![main];
    if args.switch_at_pd {
        let pds: Vec<_> = branches[0]
            .of_kind(BifurcationKind::PeriodDoubling)
            .cloned()
            .collect();
        for pd in &pds {
            let b = switch_at_period_doubling(model, family, &branches[0], pd, &options)
                .map_err(cli_error)?;
            branches.push(b);
        }
    }
    let curve = match two_param(args)? {
        Some((name, lo, hi)) => {
            let main = &branches[0];
            let start = main
                .of_kind(BifurcationKind::PeriodDoubling)
                .next()
                .or_else(|| main.of_kind(BifurcationKind::Fold).next());
            match start {
                Some(b) => Some(
                    continue_bifurcation(
                        model,
                        family,
                        main,
                        b,
                        &Parameter::parse(name),
                        lo,
                        hi,
                        &options,
                    )
                    .map_err(cli_error)?,
                ),
                None => return Err(no_start(name)),
            }
        }
        None => None,
    };
    let mut plain = Vec::with_capacity(branches.len());
    for b in branches {
        plain.push(b.without_nodes());
    }
    write_outputs(
        args,
        &parameter,
        &plain,
        curve.as_ref(),
        &M::STATE_NAMES,
        &M::DOF_NAMES,
    )
}

/// The checks of `run_continue`'s arguments, in its order, and what they
/// give: the parameter, the forcing and the options.
fn checked(
    args: &ContinueArgs,
    input: usize,
    inputs: usize,
) -> Result<(Parameter, Forcing, ContinuationOptions), CliError> {
    if input >= inputs {
        return Err(CliError::BadInput(format!(
            "input index {input} out of range: the model has {inputs} inputs"
        )));
    }
    if args.max_points > MAX_POINTS {
        return Err(CliError::BadInput(format!(
            "--max-points {} is above the limit {MAX_POINTS}",
            args.max_points
        )));
    }
    if args.segments > MAX_SEGMENTS {
        return Err(CliError::BadInput(format!(
            "--segments {} is above the limit {MAX_SEGMENTS}",
            args.segments
        )));
    }
    if args.steps_per_period == 0 || args.steps_per_period > MAX_STEPS_PER_PERIOD {
        return Err(CliError::BadInput(format!(
            "--steps-per-period {} must be from 1 to {MAX_STEPS_PER_PERIOD}",
            args.steps_per_period
        )));
    }
    let parameter = Parameter::parse(&args.param);
    let forcing = forcing_of(args, &parameter)?;
    let options = ContinuationOptions::default()
        .max_points(args.max_points)
        .segments(args.segments)
        .steps_per_period(args.steps_per_period);
    Ok((parameter, forcing, options))
}

/// The second parameter and its range, when `--two-param` asks for one.
fn two_param(args: &ContinueArgs) -> Result<Option<(&str, f64, f64)>, CliError> {
    match (&args.two_param, args.two_param_from, args.two_param_to) {
        (Some(name), Some(lo), Some(hi)) => Ok(Some((name, lo, hi))),
        (Some(_), _, _) => Err(CliError::BadInput(
            "`--two-param` needs `--two-param-from` and `--two-param-to`".into(),
        )),
        _ => Ok(None),
    }
}

fn no_start(name: &str) -> CliError {
    CliError::Failed(format!(
        "no period doubling or fold on the branch to continue in `{name}`"
    ))
}

/// The files and the printout of `continue` (module docs).
fn write_outputs(
    args: &ContinueArgs,
    parameter: &Parameter,
    branches: &[Branch<0>],
    curve: Option<&BifurcationCurve>,
    state_names: &[&str],
    dof_names: &[&str],
) -> Result<(), CliError> {
    let dir = &args.output;
    write(
        &dir.join("points.csv"),
        points_csv_named(state_names, branches).as_bytes(),
    )?;
    let document = continuation_report(parameter, branches, curve);
    let text = serde_json::to_string_pretty(&document)
        .map_err(|e| CliError::Failed(format!("cannot encode the JSON: {e}")))?;
    write(&dir.join("continuation.json"), text.as_bytes())?;
    for (q, dof) in dof_names.iter().enumerate() {
        let plot = diagram(parameter, branches, q, dof);
        plot.write(&dir.join(format!("diagram_{dof}")))
            .map_err(|e| CliError::Failed(e.to_string()))?;
    }
    match args.format {
        ContinueFormat::Json => emit(&format!("{text}\n"), None),
        ContinueFormat::Text => emit(&summary(parameter, branches, curve), None),
    }
}

/// `points.csv` (module docs).
pub fn points_csv<M, const NQ: usize, const NX: usize, const NU: usize>(
    branches: &[Branch<NX>],
) -> String
where
    M: Model<NQ, NX, NU>,
{
    points_csv_named(&M::STATE_NAMES, branches)
}

/// [`points_csv`] with the state names given.
fn points_csv_named<const NX: usize>(state_names: &[&str], branches: &[Branch<NX>]) -> String {
    let mut out = String::from(POINTS_CSV_COLUMNS);
    for name in state_names {
        let _ = write!(
            out,
            ",{name}_mean,{name}_peak_to_peak,{name}_first_harmonic,{name}_half_harmonic"
        );
    }
    out.push('\n');
    for (k, b) in branches.iter().enumerate() {
        for p in &b.points {
            let _ = write!(
                out,
                "{k},{},{},{},{},{},{},{}",
                b.period_multiple,
                Shortest(p.parameter),
                Shortest(p.frequency_hz),
                Shortest(p.amplitude),
                p.stable,
                Shortest(p.max_modulus),
                Shortest(p.arclength)
            );
            for m in &p.measures {
                let _ = write!(
                    out,
                    ",{},{},{},{}",
                    Shortest(m.mean),
                    Shortest(m.peak_to_peak),
                    Shortest(m.first_harmonic),
                    Shortest(m.half_harmonic)
                );
            }
            out.push('\n');
        }
    }
    out
}

/// `continuation.json` (module docs): the points and bifurcations of all
/// branches, each tagged with its branch index, and the main branch's
/// stop reason. The typed document is [`continuation_report`]; this is
/// its JSON value.
pub fn continuation_json<const NX: usize>(
    parameter: &Parameter,
    branches: &[Branch<NX>],
    curve: Option<&BifurcationCurve>,
) -> Value {
    serde_json::to_value(continuation_report(parameter, branches, curve)).unwrap_or(Value::Null)
}

/// The document of `continuation.json` (module docs), typed.
#[derive(Debug, Serialize)]
pub struct ContinuationReport<'a, const NX: usize> {
    /// The continued parameter's name.
    pub parameter: &'a str,
    /// Every point of every branch, in branch order.
    pub points: Vec<Tagged<'a, ContinuationPoint<NX>>>,
    /// Every bifurcation of every branch, in branch order.
    pub bifurcations: Vec<Tagged<'a, Bifurcation<NX>>>,
    /// Why the main (first) branch stopped.
    pub stop: Option<&'a StopReason>,
    /// One summary per branch.
    pub branches: Vec<BranchSummary<'a>>,
    /// The two-parameter curve, when one was continued.
    pub curve: Option<&'a BifurcationCurve>,
}

/// An item of a branch with the branch's index (its fields, then
/// `branch`).
#[derive(Debug, Serialize)]
pub struct Tagged<'a, T> {
    /// The point or bifurcation.
    #[serde(flatten)]
    pub item: &'a T,
    /// The index of its branch.
    pub branch: usize,
}

/// What `continuation.json` says of one branch besides its points.
#[derive(Debug, Serialize)]
pub struct BranchSummary<'a> {
    /// The period of its orbits in forcing periods.
    pub period_multiple: usize,
    /// Where it started (parameter value).
    pub from: f64,
    /// The end of the requested range.
    pub to: f64,
    /// The forcing it was continued under.
    pub forcing: &'a Forcing,
    /// RK4 steps per forcing period.
    pub steps_per_period: usize,
    /// Multiple-shooting segments.
    pub segments: usize,
    /// Its number of points.
    pub points: usize,
    /// Why it stopped.
    pub stop: &'a StopReason,
}

/// [`ContinuationReport`] of `branches`.
pub fn continuation_report<'a, const NX: usize>(
    parameter: &'a Parameter,
    branches: &'a [Branch<NX>],
    curve: Option<&'a BifurcationCurve>,
) -> ContinuationReport<'a, NX> {
    ContinuationReport {
        parameter: parameter.name(),
        points: branches
            .iter()
            .enumerate()
            .flat_map(|(k, b)| b.points.iter().map(move |item| Tagged { item, branch: k }))
            .collect(),
        bifurcations: branches
            .iter()
            .enumerate()
            .flat_map(|(k, b)| {
                b.bifurcations
                    .iter()
                    .map(move |item| Tagged { item, branch: k })
            })
            .collect(),
        stop: branches.first().map(|b| &b.stop),
        branches: branches
            .iter()
            .map(|b| BranchSummary {
                period_multiple: b.period_multiple,
                from: b.from,
                to: b.to,
                forcing: &b.forcing,
                steps_per_period: b.steps_per_period,
                segments: b.segments,
                points: b.points.len(),
                stop: &b.stop,
            })
            .collect(),
        curve,
    }
}

/// The bifurcation diagram of DOF `q`: half the peak-to-peak value
/// against the parameter, stable runs solid, unstable dashed, the
/// bifurcations as markers.
pub fn diagram<const NX: usize>(
    parameter: &Parameter,
    branches: &[Branch<NX>],
    q: usize,
    dof: &str,
) -> LinePlot {
    let mut stable = Vec::new();
    let mut unstable = Vec::new();
    for b in branches {
        let mut previous: Option<bool> = None;
        for p in &b.points {
            let point = (p.parameter, 0.5 * p.measures[q].peak_to_peak);
            match previous {
                Some(s) if s != p.stable => {
                    // Close the run at this point so that the line is
                    // continuous, then break the other run.
                    let (run, other) = if s {
                        (&mut stable, &mut unstable)
                    } else {
                        (&mut unstable, &mut stable)
                    };
                    run.push(point);
                    run.push((f64::NAN, f64::NAN));
                    other.push(point);
                }
                _ => {
                    if p.stable {
                        stable.push(point);
                    } else {
                        unstable.push(point);
                    }
                }
            }
            previous = Some(p.stable);
        }
        stable.push((f64::NAN, f64::NAN));
        unstable.push((f64::NAN, f64::NAN));
    }
    let mut plot = LinePlot::new(
        format!("continuation in {parameter}: {dof}"),
        match parameter {
            Parameter::Frequency => "frequency [Hz]".to_owned(),
            other => other.name().to_owned(),
        },
        format!("{dof}: half peak-to-peak"),
    )
    .series(Series::line("stable", stable))
    .series(Series::line("unstable", unstable).style(SeriesStyle::Dashed));
    for kind in [
        BifurcationKind::Fold,
        BifurcationKind::PeriodDoubling,
        BifurcationKind::NeimarkSacker,
    ] {
        let marks: Vec<(f64, f64)> = branches
            .iter()
            .flat_map(|b| b.of_kind(kind))
            .map(|f| (f.parameter, 0.5 * f.measures[q].peak_to_peak))
            .collect();
        if !marks.is_empty() {
            plot = plot.series(Series::points(kind.name(), marks));
        }
    }
    plot
}

/// The text summary.
pub fn summary<const NX: usize>(
    parameter: &Parameter,
    branches: &[Branch<NX>],
    curve: Option<&BifurcationCurve>,
) -> String {
    let mut out = String::new();
    for (k, b) in branches.iter().enumerate() {
        let _ = writeln!(
            out,
            "branch {k} (period {} T): {} points in {parameter} from {} to {}, stop: {}",
            b.period_multiple,
            b.points.len(),
            Shortest(b.from),
            Shortest(b.to),
            serde_json::to_string(&b.stop).unwrap_or_default()
        );
        for f in &b.bifurcations {
            let _ = writeln!(
                out,
                "  {} at {parameter} = {} (frequency {} Hz, amplitude {}), multiplier {} {}{}i",
                f.kind,
                Shortest(f.parameter),
                Shortest(f.frequency_hz),
                Shortest(f.amplitude),
                Shortest(f.critical.re),
                if f.critical.im.is_sign_negative() {
                    "-"
                } else {
                    "+"
                },
                Shortest(f.critical.im.abs())
            );
        }
    }
    if let Some(c) = curve {
        let _ = writeln!(
            out,
            "{} curve in ({}, {}): {} points, stops: {}",
            c.kind,
            c.first,
            c.second,
            c.points.len(),
            serde_json::to_string(&c.stops).unwrap_or_default()
        );
    }
    out
}
