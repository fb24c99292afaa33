//! `carbody simulate`: a time history as CSV, of the 3-DOF under the
//! bogie frame bounce `z0 = A0 cos(2 pi f t)` or of the 10-DOF on a track
//! (sinusoidal with the wheelset phase lags of Eqs. 40-41, all wheelsets
//! in phase, or a sampled profile).

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use model_core::integrate::{Dopri5, DopriOutput, Rk4, Rodas4, Trajectory};
use model_core::nalgebra::{Const, DimMin, SVector};
use model_core::number::Shortest;
use model_core::{Excitation, Harmonic, IntegrationError, Model, Recurrent, WheelsetTrack};

use super::common::{
    bounded, bounded_steps, parse_assignment, positive, ten_dof, three_dof, write_trajectory,
    ModelArgs, ModelName, MAX_ROWS, MAX_STEPS,
};
use super::error::CliError;
use super::track::{describe, profile_track, sine_track, SineTrackArgs};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum IntegratorName {
    /// Fixed-step classic Runge-Kutta (the paper's method).
    Rk4,
    /// Adaptive Dormand-Prince 5(4), output on the `--dt-s` grid by dense output.
    Dopri5,
    /// Adaptive L-stable Rosenbrock RODAS4 (stiff models), its steps
    /// landing on the `--dt-s` grid.
    Rodas4,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Amplitude A0, in the unit of the excited input: of the bogie frame
    /// bounce z0 = A0 cos(2 pi f t) [m] (three-dof, and any model's
    /// `--input`), or of the track z_tk = A0 sin(w t - beta_k) [m] (ten-dof).
    /// A range `A0:A1:K` runs an ensemble (see `--frequency-hz`).
    #[arg(
        long,
        visible_alias = "amplitude",
        value_name = "A",
        allow_hyphen_values = true
    )]
    amplitude_m: Option<String>,
    /// The input moved by the harmonic excitation (models other than
    /// ten-dof; default: the model's first input); the others stay at rest.
    #[arg(long, value_name = "NAME")]
    input: Option<String>,
    #[command(flatten)]
    track: SimTrackArgs,
    /// All four wheelsets in phase, z_tk = A0 sin(2 pi f t): the limit of
    /// an infinite wavelength (ten-dof; with `--frequency-hz`, no speed).
    #[arg(long)]
    in_phase: bool,
    /// Sampled track profile (ten-dof, with `--speed-kmh`): CSV of
    /// distance [m], vertical irregularity [m], linearly interpolated; the
    /// last wheelset starts on the first sample, and the run must stay on
    /// the profile.
    #[arg(long, value_name = "FILE.csv")]
    track_profile: Option<PathBuf>,
    /// Simulated time [s]. At most 1e9 time steps (T / H) and 1e6 output
    /// rows (T / H / N) are accepted.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    duration_s: f64,
    /// Time step (RK4) or output interval (dopri5, rodas4) [s].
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
    /// Relative tolerance of dopri5 and rodas4.
    #[arg(long, default_value_t = 1e-8)]
    rtol: f64,
    /// Absolute tolerance of dopri5 and rodas4.
    #[arg(long, default_value_t = 1e-11)]
    atol: f64,
    /// Step attempts (accepted plus rejected) of dopri5 and rodas4, at most
    /// 1e9; reaching it before `--duration-s` fails the run (exit 1).
    #[arg(long, value_name = "N", default_value_t = 10_000_000)]
    max_steps: usize,
    /// Initial value of a state component (SI); repeatable. The default
    /// initial state is at rest with a small roll, theta_c = 1e-4 rad,
    /// because theta_c = y_c = 0 is invariant and sway can only grow from
    /// a perturbation.
    #[arg(long = "init", value_name = "NAME=VALUE")]
    init: Vec<String>,
    /// Write one row every N steps (plus the last one).
    #[arg(long, value_name = "N", default_value_t = 1)]
    every: usize,
    /// Output CSV file: header `t` then the state names (an ensemble: one
    /// summary row per run, and its metadata in FILE.json).
    #[arg(long, value_name = "FILE.csv")]
    output: PathBuf,
    /// Ensembles: the fraction of each run, at its end, over which every
    /// state's largest modulus and RMS are taken.
    #[arg(long, value_name = "W", default_value_t = super::ensemble::DEFAULT_WINDOW)]
    window: f64,
    /// Ensembles: compute only shard K of N, the runs r (0-based, grid
    /// order) with r % N == K - 1; `carbody merge` joins the shards.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Ensembles: worker threads (0: rayon's default, all cores or
    /// RAYON_NUM_THREADS).
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
    /// RK4: evaluate the harmonic input by sin/cos at every stage time,
    /// on the step times rounded to numbers, instead of the rotation
    /// recurrence on the exact grid t = i H (the default; the two agree
    /// to the rounding of the input's argument).
    #[arg(long)]
    plain_input: bool,
}

/// The sine track flags of `simulate`: those of [`SineTrackArgs`], the
/// frequency also as a range `F0:F1:N` (an ensemble).
#[derive(Debug, Args)]
pub struct SimTrackArgs {
    /// Excitation frequency f [Hz]: of the bogie frame bounce
    /// z0 = A cos(2 pi f t) (three-dof), or of the track, whose wavelength
    /// is then L = v / f (ten-dof, instead of `--wavelength-m`). A range
    /// `F0:F1:N` (and/or one of `--amplitude-m`) runs an ensemble of
    /// independent runs in parallel, one summary row each.
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    pub frequency_hz: Option<String>,
    /// Vehicle speed v on the track [km/h] (ten-dof).
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    pub speed_kmh: Option<f64>,
    /// Track wavelength L [m] (ten-dof, instead of `--frequency-hz`):
    /// f = v / L.
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    pub wavelength_m: Option<f64>,
}

/// A value flag that may also be a range `START:END:COUNT`.
#[derive(Debug, Clone, PartialEq)]
enum Values {
    One(f64),
    Range(Vec<f64>),
}

fn values(s: Option<&str>, flag: &str) -> Result<Option<Values>, CliError> {
    let Some(s) = s else { return Ok(None) };
    if s.contains(':') {
        return Ok(Some(Values::Range(super::common::parse_range(s, flag)?)));
    }
    s.trim()
        .parse::<f64>()
        .map(|v| Some(Values::One(v)))
        .map_err(|_| CliError::BadInput(format!("`{flag}` `{s}`: not a number")))
}

/// The flags of a single run: one frequency and one amplitude, or `None`
/// when one of them is a range.
struct Single {
    amplitude_m: Option<f64>,
    track: SineTrackArgs,
}

fn single(a: &SimulateArgs) -> Result<Option<Single>, CliError> {
    let amp = values(a.amplitude_m.as_deref(), "--amplitude-m")?;
    let freq = values(a.track.frequency_hz.as_deref(), "--frequency-hz")?;
    let one = |v: Option<Values>| match v {
        None => Some(None),
        Some(Values::One(x)) => Some(Some(x)),
        Some(Values::Range(_)) => None,
    };
    Ok(match (one(amp), one(freq)) {
        (Some(amplitude_m), Some(frequency_hz)) => Some(Single {
            amplitude_m,
            track: SineTrackArgs {
                frequency_hz,
                speed_kmh: a.track.speed_kmh,
                wavelength_m: a.track.wavelength_m,
            },
        }),
        _ => None,
    })
}

/// The values of an ensemble flag: a range, or one value as a range of one.
fn ensemble_values(s: Option<&str>, flag: &str) -> Result<Vec<f64>, CliError> {
    match values(s, flag)? {
        None => Err(CliError::BadInput(format!(
            "`{flag}` is required for this model"
        ))),
        Some(Values::One(v)) => Ok(vec![v]),
        Some(Values::Range(v)) => Ok(v),
    }
}
pub fn run(a: &SimulateArgs) -> Result<(), CliError> {
    let Some(one) = single(a)? else {
        return run_ensemble(a);
    };
    if a.shard.is_some() {
        return Err(CliError::BadInput(
            "`--shard` applies to ensembles (a range `--frequency-hz F0:F1:N` or `--amplitude-m A0:A1:K`)".into(),
        ));
    }
    let duration = positive("--duration-s", a.duration_s)?;
    let dt = positive("--dt-s", a.dt_s)?;
    if a.every == 0 {
        return Err(CliError::BadInput("`--every` must be at least 1".into()));
    }
    // Bounded before any work starts: the steps, the rows kept in memory
    // (8 bytes per state and the time, plus some 20 bytes of CSV each).
    let steps = duration / dt;
    bounded_steps("time steps (`--duration-s` / `--dt-s`)", steps, MAX_STEPS)?;
    let row_bytes = 28.0
        * (1.0
            + if a.model.model == ModelName::TenDof.name() {
                20.0
            } else {
                6.0
            });
    bounded(
        "output rows (`--duration-s` / `--dt-s` / `--every`)",
        steps / a.every as f64,
        MAX_ROWS,
        row_bytes,
    )?;
    if a.integrator != IntegratorName::Rk4 {
        positive("--rtol", a.rtol)?;
        positive("--atol", a.atol)?;
        if a.max_steps == 0 {
            return Err(CliError::BadInput(
                "`--max-steps` must be at least 1".into(),
            ));
        }
        bounded("`--max-steps`", a.max_steps as f64, MAX_STEPS, 0.0)?;
    }
    match a.model.builtin()? {
        ModelName::ThreeDof => {
            for (given, flag) in [
                (one.track.speed_kmh.is_some(), "--speed-kmh"),
                (one.track.wavelength_m.is_some(), "--wavelength-m"),
                (a.in_phase, "--in-phase"),
                (a.track_profile.is_some(), "--track-profile"),
            ] {
                if given {
                    return Err(CliError::BadInput(format!(
                        "`{flag}` applies to the ten-dof model only"
                    )));
                }
            }
            let amplitude = positive("--amplitude-m", required(one.amplitude_m, "--amplitude-m")?)?;
            let frequency = positive(
                "--frequency-hz",
                required(one.track.frequency_hz, "--frequency-hz")?,
            )?;
            let model = three_dof(&a.model)?;
            let mut x0 = SVector::<f64, 6>::zeros();
            x0[2] = 1e-4;
            let exc = Harmonic::from_hz(amplitude, frequency);
            let traj = run_model_with(&model, a, x0, &Recurrent(exc), None, duration, dt)?;
            write_trajectory(&traj, &a.output)
        }
        ModelName::TenDof => {
            let model = ten_dof(&a.model)?;
            let mut x0 = SVector::<f64, 20>::zeros();
            x0[9] = 1e-4;
            let traj = if let Some(path) = &a.track_profile {
                for (given, flag) in [
                    (one.amplitude_m.is_some(), "--amplitude-m"),
                    (one.track.frequency_hz.is_some(), "--frequency-hz"),
                    (one.track.wavelength_m.is_some(), "--wavelength-m"),
                    (a.in_phase, "--in-phase"),
                ] {
                    if given {
                        return Err(CliError::BadInput(format!(
                            "`{flag}` cannot be used with `--track-profile`"
                        )));
                    }
                }
                let speed = required(one.track.speed_kmh, "--speed-kmh")?;
                let track = profile_track(&model, path, speed, duration)?;
                let note = format!(
                    "track: profile `{}` ({} samples over [{} m, {} m]) at v = {} m/s",
                    path.display(),
                    track.profile().len(),
                    Shortest(track.profile().start_m()),
                    Shortest(track.profile().end_m()),
                    Shortest(track.speed_mps())
                );
                run_model_with(&model, a, x0, &track, Some(&note), duration, dt)?
            } else {
                let amplitude = required(one.amplitude_m, "--amplitude-m")?;
                let track = if a.in_phase {
                    if one.track.speed_kmh.is_some() || one.track.wavelength_m.is_some() {
                        return Err(CliError::BadInput(
                            "`--in-phase` takes `--frequency-hz` only, not `--speed-kmh` or `--wavelength-m`".into(),
                        ));
                    }
                    let f = positive(
                        "--frequency-hz",
                        required(one.track.frequency_hz, "--frequency-hz")?,
                    )?;
                    WheelsetTrack::in_phase(positive("--amplitude-m", amplitude)?, f)?
                } else {
                    let speed = required(one.track.speed_kmh, "--speed-kmh")?;
                    sine_track(
                        &model,
                        speed,
                        one.track.frequency_hz,
                        one.track.wavelength_m,
                        amplitude,
                    )?
                };
                let note = describe(&track);
                run_model_with(&model, a, x0, &Recurrent(track), Some(&note), duration, dt)?
            };
            write_trajectory(&traj, &a.output)
        }
    }
}

/// Applies `--init` to `x0` and states the initial state on stderr.
fn initial_state<M, const NQ: usize, const NX: usize, const NU: usize>(
    a: &SimulateArgs,
    x0: &mut SVector<f64, NX>,
    note: Option<&str>,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    initial_state_of(a, &M::STATE_NAMES, M::state_index, x0.as_mut_slice(), note)
}

/// [`initial_state`] on a model's state names and its lookup by name.
fn initial_state_of(
    a: &SimulateArgs,
    names: &[&str],
    state_index: fn(&str) -> Option<usize>,
    x0: &mut [f64],
    note: Option<&str>,
) -> Result<(), CliError> {
    for s in &a.init {
        let (name, v) = parse_assignment(s, "--init")?;
        let i = state_index(&name).ok_or_else(|| {
            CliError::BadInput(format!(
                "unknown state `{name}` in --init; valid: {}",
                names.join(", ")
            ))
        })?;
        x0[i] = v;
    }
    let init: Vec<String> = names
        .iter()
        .zip(x0.iter())
        .filter(|(_, v)| **v != 0.0)
        .map(|(n, v)| format!("{n}={v}"))
        .collect();
    // After the checks: bad input prints its one message line only.
    if let Some(note) = note {
        eprintln!("{note}");
    }
    eprintln!(
        "initial state: {} (all others 0)",
        if init.is_empty() {
            "all 0".to_owned()
        } else {
            init.join(", ")
        }
    );
    Ok(())
}

/// The settings of an ensemble shared by every model.
struct EnsembleSetup {
    frequencies: Vec<f64>,
    amplitudes: Vec<f64>,
    duration: f64,
    dt: f64,
    window: f64,
    shard: Option<super::chart::Shard>,
    pool: rayon::ThreadPool,
}

fn ensemble_setup(a: &SimulateArgs, amplitude_flag: &str) -> Result<EnsembleSetup, CliError> {
    if a.integrator != IntegratorName::Rk4 {
        return Err(CliError::BadInput(
            "ensembles integrate with `--integrator rk4`".into(),
        ));
    }
    if a.plain_input {
        return Err(CliError::BadInput(
            "`--plain-input` applies to single runs, not ensembles".into(),
        ));
    }
    let frequencies = ensemble_values(a.track.frequency_hz.as_deref(), "--frequency-hz")?;
    super::common::each(&frequencies, |f| positive("--frequency-hz", f))?;
    let amplitudes = ensemble_values(a.amplitude_m.as_deref(), amplitude_flag)?;
    super::common::each(&amplitudes, |v| positive(amplitude_flag, v))?;
    super::ensemble::check_size(frequencies.len(), amplitudes.len())?;
    let duration = positive("--duration-s", a.duration_s)?;
    let dt = positive("--dt-s", a.dt_s)?;
    bounded_steps(
        "time steps (`--duration-s` / `--dt-s`)",
        duration / dt,
        MAX_STEPS,
    )?;
    let window = super::ensemble::check_window(a.window)?;
    let shard = a
        .shard
        .as_deref()
        .map(super::chart::Shard::parse)
        .transpose()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
    Ok(EnsembleSetup {
        frequencies,
        amplitudes,
        duration,
        dt,
        window,
        shard,
        pool,
    })
}

impl EnsembleSetup {
    #[allow(clippy::too_many_arguments)]
    fn run<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        self,
        model: &M,
        names: (&str, &str),
        excitation: String,
        amplitude_column: &str,
        x0: SVector<f64, NX>,
        excitations: impl Fn(f64, f64) -> Result<E, CliError>,
        output: &std::path::Path,
    ) -> Result<(), CliError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        let mut excs = Vec::with_capacity(self.frequencies.len() * self.amplitudes.len());
        for &f in &self.frequencies {
            for &amp in &self.amplitudes {
                excs.push(excitations(f, amp)?);
            }
        }
        let params =
            crate::sway::param_values(model).map_err(|e| CliError::Failed(e.to_string()))?;
        let (meta, pool) = self.meta(
            names,
            params,
            excitation,
            amplitude_column,
            &M::STATE_NAMES,
            x0.as_slice(),
        );
        super::ensemble::run(model, &meta, x0, &excs, &pool, output)
    }

    /// The `meta.json` of an ensemble and its worker threads.
    fn meta(
        self,
        names: (&str, &str),
        params: crate::sway::NamedValues,
        excitation: String,
        amplitude_column: &str,
        states: &[&str],
        x0: &[f64],
    ) -> (super::ensemble::EnsembleMeta, rayon::ThreadPool) {
        let meta = super::ensemble::EnsembleMeta {
            format: super::ensemble::FORMAT.into(),
            model: names.0.into(),
            preset: names.1.into(),
            params: params.to_json_value(),
            excitation,
            amplitude_column: amplitude_column.into(),
            frequencies_hz: self.frequencies,
            amplitudes: self.amplitudes,
            duration_s: self.duration,
            dt_s: self.dt,
            window: self.window,
            states: states.iter().map(|s| (*s).to_owned()).collect(),
            initial_state: x0.to_vec(),
            shard: self.shard,
        };
        (meta, self.pool)
    }
}

/// `simulate` with a range of frequencies and/or amplitudes, the paper's
/// models.
fn run_ensemble(a: &SimulateArgs) -> Result<(), CliError> {
    match a.model.builtin()? {
        ModelName::ThreeDof => {
            refuse_track_flags(
                a,
                a.track.speed_kmh.is_some(),
                a.track.wavelength_m.is_some(),
            )?;
            let setup = ensemble_setup(a, "--amplitude-m")?;
            let model = three_dof(&a.model)?;
            let mut x0 = SVector::<f64, 6>::zeros();
            x0[2] = 1e-4;
            initial_state::<crate::models::ThreeDof, 3, 6, 1>(a, &mut x0, None)?;
            setup.run(
                &model,
                (ModelName::ThreeDof.name(), &a.model.preset),
                "bogie frame bounce z0 = A cos(2 pi f t)".into(),
                "amplitude_m",
                x0,
                |f, amp| Ok(Recurrent(Harmonic::from_hz(amp, f))),
                &a.output,
            )
        }
        ModelName::TenDof => {
            if a.track_profile.is_some() || a.track.wavelength_m.is_some() {
                return Err(CliError::BadInput(
                    "ensembles of the ten-dof take `--frequency-hz` with `--speed-kmh` or `--in-phase`,                      not `--wavelength-m` or `--track-profile`"
                        .into(),
                ));
            }
            let setup = ensemble_setup(a, "--amplitude-m")?;
            let model = ten_dof(&a.model)?;
            let mut x0 = SVector::<f64, 20>::zeros();
            x0[9] = 1e-4;
            initial_state::<crate::models::TenDof, 10, 20, 4>(a, &mut x0, None)?;
            let (excitation, speed) = if a.in_phase {
                if a.track.speed_kmh.is_some() {
                    return Err(CliError::BadInput(
                        "`--in-phase` takes `--frequency-hz` only, not `--speed-kmh`".into(),
                    ));
                }
                (
                    "track: all wheelsets in phase, z_tk = A sin(2 pi f t)".to_owned(),
                    None,
                )
            } else {
                let v = required(a.track.speed_kmh, "--speed-kmh")?;
                super::track::speed_mps(v)?;
                (
                    format!("track: z_tk = A sin(2 pi f t - beta_k) at {v} km/h, L_r = v / f"),
                    Some(v),
                )
            };
            setup.run(
                &model,
                (ModelName::TenDof.name(), &a.model.preset),
                excitation,
                "amplitude_m",
                x0,
                |f, amp| {
                    Ok(Recurrent(match speed {
                        None => WheelsetTrack::in_phase(amp, f)?,
                        Some(v) => sine_track(&model, v, Some(f), None, amp)?,
                    }))
                },
                &a.output,
            )
        }
    }
}

/// `simulate` with a range of frequencies and/or amplitudes, any
/// registered model.
fn run_model_ensemble<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    a: &SimulateArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    let (setup, input, excitation) = generic_ensemble_setup(a, M::NAME, &M::INPUT_NAMES)?;
    let mut x0 = b.model.rest_state();
    if let Some(roll) = crate::sway::roles_of::<M, NQ, NX, NU>().roll {
        x0[roll] += 1e-4;
    }
    initial_state::<M, NQ, NX, NU>(a, &mut x0, None)?;
    setup.run(
        &b.model,
        (&b.name, &b.preset),
        excitation,
        "amplitude",
        x0,
        |f, amp| Ok(Recurrent(Harmonic::from_hz(amp, f).on_input::<NU>(input))),
        &a.output,
    )
}

/// The checks and settings of a generic ensemble on the model's name and
/// inputs: the settings, the excited input and the excitation in words.
fn generic_ensemble_setup(
    a: &SimulateArgs,
    model: &str,
    inputs: &[&str],
) -> Result<(EnsembleSetup, usize, String), CliError> {
    refuse_track_flags(
        a,
        a.track.speed_kmh.is_some(),
        a.track.wavelength_m.is_some(),
    )?;
    let setup = ensemble_setup(a, "--amplitude")?;
    let input = super::common::input_index_in(model, inputs, a.input.as_deref())?;
    let excitation = format!("{} = A cos(2 pi f t), other inputs at rest", inputs[input]);
    Ok((setup, input, excitation))
}

/// An excitation without its recurrence: sampled at every stage time.
struct Sampled<'a, E>(&'a E);

impl<const NU: usize, E: Excitation<NU>> Excitation<NU> for Sampled<'_, E> {
    fn sample(&self, t: f64) -> model_core::InputSample<NU> {
        self.0.sample(t)
    }
}

fn required(v: Option<f64>, flag: &str) -> Result<f64, CliError> {
    v.ok_or_else(|| CliError::BadInput(format!("`{flag}` is required for this model")))
}

#[allow(clippy::too_many_arguments)]
fn run_model_with<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    a: &SimulateArgs,
    mut x0: SVector<f64, NX>,
    exc: &E,
    note: Option<&str>,
    duration: f64,
    dt: f64,
) -> Result<Trajectory<NX>, CliError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
{
    initial_state::<M, NQ, NX, NU>(a, &mut x0, note)?;
    let spacing = dt * a.every as f64;
    let traj = match a.integrator {
        IntegratorName::Rk4 if a.plain_input => {
            Rk4::new(dt)
                .with_every(a.every)
                .integrate(model, &Sampled(exc), 0.0, x0, duration)
        }
        IntegratorName::Rk4 => Rk4::new(dt)
            .with_every(a.every)
            .integrate(model, exc, 0.0, x0, duration),
        IntegratorName::Dopri5 => Dopri5::default()
            .with_rtol(a.rtol)
            .with_atol(a.atol)
            .with_max_steps(a.max_steps)
            .with_output(DopriOutput::Grid { dt: spacing })
            .integrate(model, exc, 0.0, x0, duration),
        IntegratorName::Rodas4 => {
            // The grid of `Rk4`/`DopriOutput::Grid`: no sliver at the end.
            let n = ((duration / spacing - 1e-9).ceil() as usize).max(1);
            let times: Vec<f64> = (0..=n)
                .map(|i| if i == n { duration } else { i as f64 * spacing })
                .collect();
            Rodas4::default()
                .with_rtol(a.rtol)
                .with_atol(a.atol)
                .with_max_steps(a.max_steps)
                .integrate_at(model, exc, x0, &times)
        }
    };
    match traj {
        Ok(traj) => Ok(traj),
        Err(IntegrationError::StepLimit { max_steps, t }) => Err(CliError::Failed(format!(
            "integration failed: step limit `--max-steps` = {max_steps} reached at t = {} s, \
             before `--duration-s` = {} s",
            Shortest(t),
            Shortest(duration)
        ))),
        Err(e) => Err(e.into()),
    }
}

/// `simulate` for any registered model: `--input` moved by
/// `A cos(2 pi f t)`, from rest with the roll role (when declared) at
/// 1e-4 rad.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    a: &SimulateArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
    Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
{
    let Some(run) = single_run(a, M::NAME, &M::INPUT_NAMES)? else {
        return run_model_ensemble(b, a);
    };
    let mut x0 = b.model.rest_state();
    if let Some(roll) = crate::sway::roles_of::<M, NQ, NX, NU>().roll {
        x0[roll] += 1e-4;
    }
    let exc = Harmonic::from_hz(run.amplitude, run.frequency).on_input::<NU>(run.input);
    let traj = run_model_with(
        &b.model,
        a,
        x0,
        &Recurrent(exc),
        Some(&run.note),
        run.duration,
        run.dt,
    )?;
    write_trajectory(&traj, &a.output)
}

/// The checked settings of a single generic run.
struct SingleRun {
    duration: f64,
    dt: f64,
    input: usize,
    amplitude: f64,
    frequency: f64,
    note: String,
}

/// The checks of a single generic run on the model's name and inputs;
/// `None` for an ensemble.
fn single_run(
    a: &SimulateArgs,
    model: &str,
    inputs: &[&str],
) -> Result<Option<SingleRun>, CliError> {
    let Some(one) = single(a)? else {
        return Ok(None);
    };
    if a.shard.is_some() {
        return Err(CliError::BadInput(
            "`--shard` applies to ensembles (a range `--frequency-hz F0:F1:N` or `--amplitude A0:A1:K`)".into(),
        ));
    }
    let duration = positive("--duration-s", a.duration_s)?;
    let dt = positive("--dt-s", a.dt_s)?;
    if a.every == 0 {
        return Err(CliError::BadInput("`--every` must be at least 1".into()));
    }
    if a.integrator == IntegratorName::Dopri5 {
        positive("--rtol", a.rtol)?;
        positive("--atol", a.atol)?;
    }
    refuse_track_flags(
        a,
        one.track.speed_kmh.is_some(),
        one.track.wavelength_m.is_some(),
    )?;
    let input = super::common::input_index_in(model, inputs, a.input.as_deref())?;
    let amplitude = required(one.amplitude_m, "--amplitude")?;
    if !amplitude.is_finite() {
        return Err(CliError::BadInput(format!(
            "`--amplitude` must be finite, got {amplitude}"
        )));
    }
    let frequency = positive(
        "--frequency-hz",
        required(one.track.frequency_hz, "--frequency-hz")?,
    )?;
    let note = format!(
        "excitation: {} = {amplitude} cos(2 pi {frequency} t), other inputs at rest",
        inputs[input]
    );
    Ok(Some(SingleRun {
        duration,
        dt,
        input,
        amplitude,
        frequency,
        note,
    }))
}

/// Refuses the track flags (speed, wavelength, `--in-phase`,
/// `--track-profile`) for a model without the 10-DOF's track.
fn refuse_track_flags(a: &SimulateArgs, speed: bool, wavelength: bool) -> Result<(), CliError> {
    super::common::no_track_flags(&[
        (speed, "--speed-kmh"),
        (wavelength, "--wavelength-m"),
        (a.in_phase, "--in-phase"),
        (a.track_profile.is_some(), "--track-profile"),
    ])
}
