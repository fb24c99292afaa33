//! `carbody simulate`: a time history under a harmonic input, as CSV.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use model_core::integrate::{Dopri5, DopriOutput, Rk4, Trajectory};
use model_core::nalgebra::SVector;
use model_core::{Harmonic, Model};

use super::common::{
    parse_assignment, positive, three_dof, write_trajectory, ModelArgs, ModelName,
};
use super::CliError;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum IntegratorName {
    /// Fixed-step classic Runge-Kutta (the paper's method).
    Rk4,
    /// Adaptive Dormand-Prince 5(4), output on the `--dt-s` grid by dense output.
    Dopri5,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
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
pub fn run(a: &SimulateArgs) -> Result<(), CliError> {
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
