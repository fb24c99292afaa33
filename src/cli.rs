//! The `carbody` command line.
//!
//! Exit codes: 0 success, 1 a run that failed (a diverging integration,
//! an I/O error while writing), 2 bad input (unknown model, preset or
//! parameter; invalid numbers; unreadable or malformed files). Errors are
//! one line on stderr; no partial output file is ever left behind.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use model_core::integrate::{Dopri5, DopriOutput, Rk4, Trajectory};
use model_core::nalgebra::SVector;
use model_core::{Harmonic, IntegrationError, Model, ParamError};

use crate::models::ThreeDof;
use crate::output::write_atomic;
use crate::presets::{self, PresetError};

/// A failure of a command, with its exit code.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// The input is invalid (exit code 2).
    #[error("{0}")]
    BadInput(String),
    /// The run failed (exit code 1).
    #[error("{0}")]
    Failed(String),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Failed(_) => 1,
        }
    }
}

impl From<ParamError> for CliError {
    fn from(e: ParamError) -> Self {
        CliError::BadInput(e.to_string())
    }
}

impl From<PresetError> for CliError {
    fn from(e: PresetError) -> Self {
        match e {
            PresetError::Unknown { .. } => CliError::BadInput(e.to_string()),
            _ => CliError::Failed(e.to_string()),
        }
    }
}

impl From<IntegrationError> for CliError {
    fn from(e: IntegrationError) -> Self {
        match e {
            IntegrationError::InvalidSetting { .. } => CliError::BadInput(e.to_string()),
            _ => CliError::Failed(format!("integration failed: {e}")),
        }
    }
}

/// carbody: generated railway vehicle models and the analyses of car
/// body sway.
#[derive(Debug, Parser)]
#[command(name = "carbody", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Integrate a model under a harmonic input and write the time history as CSV.
    Simulate(SimulateArgs),
    /// Print the resolved parameters of a model and preset.
    Params(ParamsArgs),
}

/// The models the command knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ModelName {
    /// The 3-DOF car body of the paper (Eqs. 8-13).
    ThreeDof,
}

#[derive(Debug, Args)]
struct ModelArgs {
    /// Model to use.
    #[arg(long, value_enum, default_value = "three-dof")]
    model: ModelName,
    /// Parameter preset: `paper` (Table 2 as printed) or `tuned` (2:1 tuned, see docs).
    #[arg(long, default_value = "paper")]
    preset: String,
    /// TOML file of parameter values (SI), all or some of them, applied after the preset.
    #[arg(long, value_name = "FILE.toml")]
    params: Option<PathBuf>,
    /// Override one parameter (SI), applied last; repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum IntegratorName {
    /// Fixed-step classic Runge-Kutta (the paper's method).
    Rk4,
    /// Adaptive Dormand-Prince 5(4), output on the `--dt-s` grid by dense output.
    Dopri5,
}

#[derive(Debug, Args)]
struct SimulateArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Amplitude A0 of the bogie frame bounce z0 = A0 cos(2 pi f t) [m].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    amplitude_m: f64,
    /// Excitation frequency f [Hz].
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    frequency_hz: f64,
    /// Simulated time [s].
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    duration_s: f64,
    /// Time step (RK4) or output interval (dopri5) [s].
    #[arg(
        long,
        value_name = "H",
        default_value_t = 1e-3,
        allow_hyphen_values = true
    )]
    dt_s: f64,
    /// Integration method.
    #[arg(long, value_enum, default_value = "rk4")]
    integrator: IntegratorName,
    /// Relative tolerance of dopri5.
    #[arg(long, default_value_t = 1e-8)]
    rtol: f64,
    /// Absolute tolerance of dopri5.
    #[arg(long, default_value_t = 1e-11)]
    atol: f64,
    /// Initial value of a state component (SI); repeatable. The default
    /// initial state is at rest with a small roll, theta_c = 1e-4 rad,
    /// because theta_c = y_c = 0 is invariant and sway can only grow from
    /// a perturbation.
    #[arg(long = "init", value_name = "NAME=VALUE")]
    init: Vec<String>,
    /// Write one row every N steps (plus the last one).
    #[arg(long, value_name = "N", default_value_t = 1)]
    every: usize,
    /// Output CSV file: header `t` then the state names.
    #[arg(long, value_name = "FILE.csv")]
    output: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ParamsFormat {
    /// One JSON object, name -> SI value.
    Json,
    /// A TOML parameter file with each parameter's doc and unit.
    Toml,
}

#[derive(Debug, Args)]
struct ParamsArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "json")]
    format: ParamsFormat,
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Simulate(a) => simulate(&a),
        Command::Params(a) => params(&a),
    }
}

fn parse_assignment(s: &str, what: &str) -> Result<(String, f64), CliError> {
    let Some((name, value)) = s.split_once('=') else {
        return Err(CliError::BadInput(format!(
            "malformed {what} `{s}`: expected NAME=VALUE"
        )));
    };
    let v: f64 = value.trim().parse().map_err(|_| {
        CliError::BadInput(format!("malformed {what} `{s}`: `{value}` is not a number"))
    })?;
    if !v.is_finite() {
        return Err(CliError::BadInput(format!(
            "{what} `{s}`: the value must be finite"
        )));
    }
    Ok((name.trim().to_owned(), v))
}

/// Reads a parameter file: a TOML table of `name = number`.
fn read_params_file(path: &PathBuf) -> Result<Vec<(String, f64)>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::BadInput(format!("cannot read `{}`: {e}", path.display())))?;
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let msg = e.message().to_owned();
        CliError::BadInput(format!("malformed TOML in `{}`: {msg}", path.display()))
    })?;
    let mut out = Vec::new();
    for (k, v) in table {
        let x = match v {
            toml::Value::Float(f) => f,
            toml::Value::Integer(i) => i as f64,
            other => {
                return Err(CliError::BadInput(format!(
                    "`{}`: parameter `{k}` must be a number, found {}",
                    path.display(),
                    other.type_str()
                )))
            }
        };
        out.push((k, x));
    }
    Ok(out)
}

/// The overrides of a command, in the order they apply.
fn overrides(args: &ModelArgs) -> Result<Vec<(String, f64)>, CliError> {
    let mut all = Vec::new();
    if let Some(p) = &args.params {
        all.extend(read_params_file(p)?);
    }
    for s in &args.set {
        all.push(parse_assignment(s, "--set")?);
    }
    Ok(all)
}

/// The 3-DOF model of a preset with the overrides applied. For `tuned`,
/// `k_z` is solved again after the overrides unless they set it.
fn three_dof(args: &ModelArgs) -> Result<ThreeDof, CliError> {
    let mut model = presets::three_dof(&args.preset)?;
    let ov = overrides(args)?;
    for (k, v) in &ov {
        model.set_param(k, *v)?;
    }
    if args.preset == "tuned" && !ov.is_empty() && !ov.iter().any(|(k, _)| k == "k_z") {
        presets::retune(&mut model)?;
    }
    Ok(model)
}

fn positive(name: &str, v: f64) -> Result<f64, CliError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CliError::BadInput(format!(
            "`{name}` must be finite and positive, got {v}"
        )))
    }
}

fn simulate(a: &SimulateArgs) -> Result<(), CliError> {
    let amplitude = positive("--amplitude-m", a.amplitude_m)?;
    let frequency = positive("--frequency-hz", a.frequency_hz)?;
    let duration = positive("--duration-s", a.duration_s)?;
    let dt = positive("--dt-s", a.dt_s)?;
    if a.every == 0 {
        return Err(CliError::BadInput("`--every` must be at least 1".into()));
    }
    if a.integrator == IntegratorName::Dopri5 {
        positive("--rtol", a.rtol)?;
        positive("--atol", a.atol)?;
    }
    match a.model.model {
        ModelName::ThreeDof => {
            let model = three_dof(&a.model)?;
            let mut x0 = SVector::<f64, 6>::zeros();
            x0[2] = 1e-4;
            let traj = run_harmonic(&model, a, x0, amplitude, frequency, duration, dt)?;
            write_trajectory(&traj, &a.output)
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_harmonic<M, const NQ: usize, const NX: usize>(
    model: &M,
    a: &SimulateArgs,
    mut x0: SVector<f64, NX>,
    amplitude: f64,
    frequency: f64,
    duration: f64,
    dt: f64,
) -> Result<Trajectory<NX>, CliError>
where
    M: Model<NQ, NX, 1>,
{
    for s in &a.init {
        let (name, v) = parse_assignment(s, "--init")?;
        let i = M::state_index(&name).ok_or_else(|| {
            CliError::BadInput(format!(
                "unknown state `{name}` in --init; valid: {}",
                M::STATE_NAMES.join(", ")
            ))
        })?;
        x0[i] = v;
    }
    let init: Vec<String> = M::STATE_NAMES
        .iter()
        .zip(x0.iter())
        .filter(|(_, v)| **v != 0.0)
        .map(|(n, v)| format!("{n}={v}"))
        .collect();
    eprintln!(
        "initial state: {} (all others 0)",
        if init.is_empty() {
            "all 0".to_owned()
        } else {
            init.join(", ")
        }
    );
    let exc = Harmonic::from_hz(amplitude, frequency);
    let traj = match a.integrator {
        IntegratorName::Rk4 => Rk4::new(dt)
            .with_every(a.every)
            .integrate(model, &exc, 0.0, x0, duration)?,
        IntegratorName::Dopri5 => Dopri5::default()
            .with_rtol(a.rtol)
            .with_atol(a.atol)
            .with_max_steps(usize::MAX)
            .with_output(DopriOutput::Grid {
                dt: dt * a.every as f64,
            })
            .integrate(model, &exc, 0.0, x0, duration)?,
    };
    Ok(traj)
}

fn write_trajectory<const NX: usize>(
    traj: &Trajectory<NX>,
    path: &PathBuf,
) -> Result<(), CliError> {
    let mut buf = Vec::new();
    traj.write_csv(&mut buf)
        .map_err(|e| CliError::Failed(format!("cannot format CSV: {e}")))?;
    write_atomic(path, &buf)
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

fn params(a: &ParamsArgs) -> Result<(), CliError> {
    match a.model.model {
        ModelName::ThreeDof => {
            let model = three_dof(&a.model)?;
            print_params(&model, &a.model.preset, a.format)
        }
    }
}

fn print_params<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    preset: &str,
    format: ParamsFormat,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    match format {
        ParamsFormat::Json => {
            let mut map = serde_json::Map::new();
            for p in M::PARAMS {
                let v = model.param(p.name)?;
                map.insert(p.name.to_owned(), serde_json::json!(v));
            }
            let s = serde_json::to_string_pretty(&serde_json::Value::Object(map))
                .map_err(|e| CliError::Failed(e.to_string()))?;
            println!("{s}");
        }
        ParamsFormat::Toml => {
            println!("# Parameters of {} (preset `{preset}`), SI units.", M::NAME);
            println!("# Pass with --params FILE.toml; keys may be left out.");
            for p in M::PARAMS {
                let v = model.param(p.name)?;
                println!();
                println!("# {} [{}]", p.doc, p.unit);
                println!("{} = {:?}", p.name, v);
            }
        }
    }
    Ok(())
}
