//! `carbody airspring`: the thermodynamic air spring of the paper's
//! Sec. 2.1 (Table 1) on its own: dynamic stiffness under an imposed
//! harmonic compression `z = X sin(2 pi f t)` (Figs. 2-3), and the
//! quadratic fit of the stiffness against the amplitude (Fig. 4, Eq. 7).
//!
//! `carbody airspring stiffness --frequency-hz F --amplitude-m X`: each of
//! the two takes one value or an inclusive range `START:END:COUNT`
//! (equally spaced, or logarithmically with `--log`); a range in one and
//! a value in the other is a frequency or an amplitude sweep, ranges in
//! both a grid (frequency-major). JSON (`--format json`):
//! ```text
//! { "command": "airspring stiffness",
//!   "params": {name: SI value}, "gas_model": "energy-balance" | "polytropic",
//!   "settings": {"tolerance", "samples_per_period", "max_periods", "rtol", "atol"},
//!   "limits_n_per_m": {"closed_chamber_adiabatic", "closed_chamber_isothermal",
//!                      "combined_volume_adiabatic", "combined_volume_isothermal"},
//!   "points": [ { "frequency_hz", "amplitude_m",
//!                 "stiffness_n_per_m": |K|, "loss_angle_deg",
//!                 "storage_n_per_m": K', "loss_n_per_m": K'',
//!                 "mean_force_change_n", "quadratic_coefficient_n_per_m2",
//!                 "periods", "converged" }, .. ] }
//! ```
//! CSV (`--format csv`): one row per point with the columns of `points`.
//! `|K|` and the loss angle `atan2(K'', K')` are those of the force's
//! first harmonic after the transient; `quadratic_coefficient_n_per_m2`
//! is `a = -2 F_2c / X^2` from its second harmonic (the `a` of a force law
//! `k d + a d^2` with the same asymmetry), see `model_core::airspring`.
//!
//! `carbody airspring fit --frequency-hz F --amplitude-m A0:A1:N`: the
//! least-squares quadratic `K(X) = c0 + c1 X + c2 X^2` of `|K|` (the form
//! of Eq. 7, `a0 + k_z x + a x^2`). JSON:
//! ```text
//! { "command": "airspring fit", "frequency_hz", "params", "gas_model", "settings",
//!   "si": {"a0": {"value", "unit": "N/m"}, "k_z": {.., "unit": "N/m^2"},
//!          "a": {.., "unit": "N/m^3"}},
//!   "eq7_cm": {"a0": {.., "unit": "MN/m"}, "k_z": {.., "unit": "MN/m/cm"},
//!              "a": {.., "unit": "MN/m/cm^2"}},           X in cm, K in MN/m
//!   "paper_eq7": {"a0": 0.2526, "k_z": -0.0008, "a": 0.0413},
//!   "readings": [ {"x_unit": "m" | "cm" | "mm", "a0", "k_z", "a",
//!                  "rms_difference_to_paper_n_per_m"}, .. ],
//!   "closest_reading": {"x_unit", "rms_difference_to_paper_n_per_m",
//!                       "relative_to_a0"},
//!   "residuals_n_per_m": [..], "rms_residual_n_per_m", "r_squared",
//!   "odd_force_law": {"k_n_per_m", "beta_n_per_m2", "gamma_n_per_m3"},
//!   "points": [ as for stiffness ] }
//! ```
//! `readings` expresses the fit in every unit reading of Eq. 7 (`K` in
//! MN/m, `X` in m, cm or mm) beside the RMS difference between the
//! paper's Eq. 7 in that reading and the fit over the fitted amplitudes;
//! `odd_force_law` is the force law `F = k d + beta |d| d + gamma d^3`
//! whose first-harmonic stiffness is exactly the fit. `--format text`
//! prints the fit's report, `--format csv` the points with the fitted
//! value and the residual.
//!
//! Both take the air spring's own parameters (the `f64` fields of
//! `AirSpringParams`, SI) through `--params FILE.toml` and `--set
//! NAME=VALUE`, and the gas model through `--gas`. Bad input (unknown
//! parameter, malformed range, non-positive frequency or amplitude, an
//! amplitude of a quarter of `V_b0 / A_0` or more) exits with code 2
//! before anything is computed or written.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};
use model_core::airspring::{
    amplitude_sweep, fit_quadratic, log_space, AirSpring, AirSpringError, AirSpringParams,
    DynamicStiffness, Eq7Reading, GasModel, QuadraticFit, StiffnessOptions, EQ7_PAPER,
};
use model_core::number::Shortest;
use model_core::Model;
use rayon::prelude::*;
use serde::Serialize;

use super::common::{count_in, emit, json_text, parse_assignment, parse_range, read_params_file};
use super::error::CliError;
use crate::sway::{param_values, NamedValues};

impl From<AirSpringError> for CliError {
    fn from(e: AirSpringError) -> Self {
        match e {
            AirSpringError::Param(_) | AirSpringError::InvalidInput { .. } => {
                CliError::BadInput(e.to_string())
            }
            _ => CliError::Failed(format!("air spring computation failed: {e}")),
        }
    }
}

#[derive(Debug, Args)]
pub struct AirspringArgs {
    #[command(subcommand)]
    command: AirspringCommand,
}

#[derive(Debug, Subcommand)]
enum AirspringCommand {
    /// Dynamic stiffness |K| and loss angle over frequencies and/or amplitudes (Figs. 2-3).
    Stiffness(StiffnessArgs),
    /// Quadratic fit of |K| against the amplitude at one frequency (Fig. 4, Eq. 7).
    Fit(FitArgs),
}

/// The gas model of the chambers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum GasArg {
    /// Mass and energy balance with heat transfer (the default).
    EnergyBalance,
    /// Polytropic change with `polytropic_exponent`, no heat transfer.
    Polytropic,
}

impl GasArg {
    fn model(self) -> GasModel {
        match self {
            Self::EnergyBalance => GasModel::EnergyBalance,
            Self::Polytropic => GasModel::Polytropic,
        }
    }
}

fn gas_name(g: GasModel) -> &'static str {
    match g {
        GasModel::Polytropic => "polytropic",
        _ => "energy-balance",
    }
}

/// The air spring and the accuracy of the stiffness computation.
#[derive(Debug, Args)]
struct SpringArgs {
    /// TOML file of air spring parameters (SI; names as in `AirSpringParams`), all or some.
    #[arg(long, value_name = "FILE.toml")]
    params: Option<PathBuf>,
    /// Override one air spring parameter (SI), applied last; repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Gas model of the chambers.
    #[arg(long, value_enum, default_value = "energy-balance")]
    gas: GasArg,
    /// Relative convergence tolerance of |K| between periods.
    #[arg(long, value_name = "TOL", default_value_t = 1e-4)]
    tolerance: f64,
    /// Force samples per period of the Fourier projection (from 8 to 100 000).
    #[arg(long, value_name = "N", default_value_t = 64)]
    samples_per_period: usize,
    /// Largest number of excitation periods integrated per point (at most 100 000).
    #[arg(long, value_name = "N", default_value_t = 400)]
    max_periods: usize,
    /// Space the values of a range logarithmically (both ends > 0).
    #[arg(long)]
    log: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum StiffnessFormat {
    /// One JSON object (see the module docs of `carbody airspring`).
    Json,
    /// One row per point.
    Csv,
}

#[derive(Debug, Args)]
pub struct StiffnessArgs {
    /// Excitation frequency [Hz]: a value or START:END:COUNT.
    #[arg(long, value_name = "F|F0:F1:N", allow_hyphen_values = true)]
    frequency_hz: String,
    /// Compression amplitude X of z = X sin(2 pi f t) [m]: a value or START:END:COUNT.
    #[arg(long, value_name = "X|X0:X1:N", allow_hyphen_values = true)]
    amplitude_m: String,
    #[command(flatten)]
    spring: SpringArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "json")]
    format: StiffnessFormat,
    /// Output file (written atomically); standard output without it.
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FitFormat {
    /// One JSON object (see the module docs of `carbody airspring`).
    Json,
    /// The points with the fitted stiffness and the residual.
    Csv,
    /// A readable report.
    Text,
}

#[derive(Debug, Args)]
pub struct FitArgs {
    /// Excitation frequency [Hz] (the paper fits at 2 Hz).
    #[arg(
        long,
        value_name = "F",
        default_value = "2",
        allow_hyphen_values = true
    )]
    frequency_hz: String,
    /// Amplitudes fitted [m], START:END:COUNT with COUNT >= 3.
    #[arg(long, value_name = "X0:X1:N", allow_hyphen_values = true)]
    amplitude_m: String,
    #[command(flatten)]
    spring: SpringArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "json")]
    format: FitFormat,
    /// Output file (written atomically); standard output without it.
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
}

pub fn run(a: &AirspringArgs) -> Result<(), CliError> {
    match &a.command {
        AirspringCommand::Stiffness(s) => stiffness(s),
        AirspringCommand::Fit(f) => fit(f),
    }
}

/// The air spring of the overrides (file first, then `--set`, in order).
///
/// # Errors
/// [`CliError::BadInput`] for an unreadable file, an unknown name (the
/// message lists the valid ones) or an invalid value.
fn spring(args: &SpringArgs) -> Result<AirSpring, CliError> {
    let mut s = AirSpring::new(AirSpringParams {
        gas: args.gas.model(),
        ..AirSpringParams::default()
    })?;
    let mut overrides = Vec::new();
    if let Some(p) = &args.params {
        overrides.extend(read_params_file(p)?);
    }
    for a in &args.set {
        overrides.push(parse_assignment(a, "--set")?);
    }
    for (name, value) in &overrides {
        s.set_param(name, *value)?;
    }
    Ok(AirSpring::new(*s.params())?)
}

/// The largest `--samples-per-period`: 100 000 (32 bytes each).
const MAX_SAMPLES_PER_PERIOD: usize = 100_000;

/// The largest `--max-periods`: 100 000 periods of every point.
const MAX_PERIODS: usize = 100_000;

fn options(args: &SpringArgs) -> Result<StiffnessOptions, CliError> {
    if !(args.tolerance.is_finite() && args.tolerance > 0.0) {
        return Err(CliError::BadInput(format!(
            "`--tolerance` must be finite and positive, got {}",
            args.tolerance
        )));
    }
    count_in(
        "--samples-per-period",
        args.samples_per_period,
        8,
        MAX_SAMPLES_PER_PERIOD,
    )?;
    count_in("--max-periods", args.max_periods, 3, MAX_PERIODS)?;
    Ok(StiffnessOptions::default()
        .with_tolerance(args.tolerance)
        .with_samples_per_period(args.samples_per_period)
        .with_max_periods(args.max_periods))
}

/// A value or a range `A:B:N` of positive values (log-spaced with
/// `log`); `flag` names the option in messages. Re-exported (hidden) as
/// `cli::airspring_values` for the crate's tests.
pub fn values(s: &str, flag: &str, log: bool) -> Result<Vec<f64>, CliError> {
    let v = if s.contains(':') {
        parse_range(s, flag)?
    } else {
        let x: f64 = s.trim().parse().map_err(|_| {
            CliError::BadInput(format!(
                "`{flag}` `{s}`: expected a number or START:END:COUNT"
            ))
        })?;
        vec![x]
    };
    if let Some(bad) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        return Err(CliError::BadInput(format!(
            "`{flag}` `{s}`: every value must be finite and positive, got {bad}"
        )));
    }
    match (log, v.first(), v.last()) {
        (true, Some(&lo), Some(&hi)) if v.len() > 1 => {
            let mut l = log_space(lo, hi, v.len());
            // exp(ln x) is not always x: keep the ends exact.
            let n = l.len();
            l[0] = lo;
            l[n - 1] = hi;
            Ok(l)
        }
        _ => Ok(v),
    }
}

/// Checks the amplitudes against the volume limit before any work.
fn check_amplitudes(spring: &AirSpring, amplitudes: &[f64], flag: &str) -> Result<(), CliError> {
    let p = spring.params();
    let limit = 0.25 * p.volume_main / p.area;
    match amplitudes.iter().find(|x| **x >= limit) {
        Some(x) => Err(CliError::BadInput(format!(
            "`{flag}`: amplitude {x} m must be below V_b0 / (4 A_0) = {limit} m"
        ))),
        None => Ok(()),
    }
}

/// The `settings` object of the stiffness and fit JSON.
#[derive(Debug, Serialize)]
struct SettingsJson {
    tolerance: f64,
    samples_per_period: usize,
    max_periods: usize,
    rtol: f64,
    atol: f64,
}

fn settings_json(o: &StiffnessOptions) -> SettingsJson {
    SettingsJson {
        tolerance: o.tolerance,
        samples_per_period: o.samples_per_period,
        max_periods: o.max_periods,
        rtol: o.integrator.tol.rtol,
        atol: o.integrator.tol.atol,
    }
}

/// One point of the stiffness and fit JSON (the columns of the CSV).
#[derive(Debug, Serialize)]
struct PointJson {
    frequency_hz: f64,
    amplitude_m: f64,
    stiffness_n_per_m: f64,
    loss_angle_deg: f64,
    storage_n_per_m: f64,
    loss_n_per_m: f64,
    mean_force_change_n: f64,
    quadratic_coefficient_n_per_m2: f64,
    periods: usize,
    converged: bool,
}

fn point_json(d: &DynamicStiffness) -> PointJson {
    PointJson {
        frequency_hz: d.frequency_hz,
        amplitude_m: d.amplitude,
        stiffness_n_per_m: d.magnitude(),
        loss_angle_deg: d.loss_angle_deg(),
        storage_n_per_m: d.storage,
        loss_n_per_m: d.loss,
        mean_force_change_n: d.mean_force_change,
        quadratic_coefficient_n_per_m2: d.quadratic_coefficient(),
        periods: d.periods,
        converged: d.converged,
    }
}

const CSV_HEADER: &str = "frequency_hz,amplitude_m,stiffness_n_per_m,loss_angle_deg,storage_n_per_m,loss_n_per_m,mean_force_change_n,quadratic_coefficient_n_per_m2,periods,converged";

fn point_csv(d: &DynamicStiffness) -> String {
    format!(
        "{},{},{},{},{},{},{},{},{},{}",
        Shortest(d.frequency_hz),
        Shortest(d.amplitude),
        Shortest(d.magnitude()),
        Shortest(d.loss_angle_deg()),
        Shortest(d.storage),
        Shortest(d.loss),
        Shortest(d.mean_force_change),
        Shortest(d.quadratic_coefficient()),
        d.periods,
        d.converged
    )
}

fn warn_unconverged(points: &[DynamicStiffness]) {
    let n = points.iter().filter(|d| !d.converged).count();
    if n > 0 {
        eprintln!(
            "warning: {n} of {} points did not converge within `--max-periods` (marked \
             `converged: false`)",
            points.len()
        );
    }
}

/// Every `(frequency, amplitude)` pair, frequency-major, in parallel.
fn grid(
    spring: &AirSpring,
    frequencies: &[f64],
    amplitudes: &[f64],
    opts: &StiffnessOptions,
) -> Result<Vec<DynamicStiffness>, CliError> {
    let rows: Vec<Result<Vec<DynamicStiffness>, AirSpringError>> = frequencies
        .par_iter()
        .map(|&f| amplitude_sweep(spring, f, amplitudes, opts))
        .collect();
    let mut out = Vec::with_capacity(frequencies.len() * amplitudes.len());
    for r in rows {
        out.extend(r?);
    }
    Ok(out)
}

/// The `limits_n_per_m` object of the stiffness JSON: the stiffness of
/// the main chamber closed and of the combined volume, each adiabatic and
/// isothermal.
#[derive(Debug, Serialize)]
struct LimitsJson {
    closed_chamber_adiabatic: f64,
    closed_chamber_isothermal: f64,
    combined_volume_adiabatic: f64,
    combined_volume_isothermal: f64,
}

fn limits_json(p: &AirSpringParams) -> LimitsJson {
    LimitsJson {
        closed_chamber_adiabatic: p.closed_chamber_stiffness(p.heat_capacity_ratio),
        closed_chamber_isothermal: p.closed_chamber_stiffness(1.0),
        combined_volume_adiabatic: p.combined_volume_stiffness(p.heat_capacity_ratio),
        combined_volume_isothermal: p.combined_volume_stiffness(1.0),
    }
}

/// The JSON of `airspring stiffness` (see the module docs).
#[derive(Debug, Serialize)]
struct StiffnessJson {
    command: &'static str,
    params: NamedValues,
    gas_model: &'static str,
    settings: SettingsJson,
    limits_n_per_m: LimitsJson,
    points: Vec<PointJson>,
}

fn stiffness(a: &StiffnessArgs) -> Result<(), CliError> {
    let spring = spring(&a.spring)?;
    let opts = options(&a.spring)?;
    let freqs = values(&a.frequency_hz, "--frequency-hz", a.spring.log)?;
    let amps = values(&a.amplitude_m, "--amplitude-m", a.spring.log)?;
    check_amplitudes(&spring, &amps, "--amplitude-m")?;
    let points = grid(&spring, &freqs, &amps, &opts)?;
    warn_unconverged(&points);
    let text = match a.format {
        StiffnessFormat::Json => json_text(&StiffnessJson {
            command: "airspring stiffness",
            params: param_values(&spring)?,
            gas_model: gas_name(spring.params().gas),
            settings: settings_json(&opts),
            limits_n_per_m: limits_json(spring.params()),
            points: points.iter().map(point_json).collect(),
        })?,
        StiffnessFormat::Csv => {
            let mut s = String::from(CSV_HEADER);
            s.push('\n');
            for d in &points {
                s.push_str(&point_csv(d));
                s.push('\n');
            }
            s
        }
    };
    emit(&text, a.output.as_deref())
}

/// A number with its unit in the fit JSON.
#[derive(Debug, Serialize)]
struct UnitValue<'a> {
    value: f64,
    unit: &'a str,
}

fn unit_value(value: f64, unit: &str) -> UnitValue<'_> {
    UnitValue { value, unit }
}

/// The three coefficients of Eq. 7, `a0 + k_z x + a x^2`.
#[derive(Debug, Serialize)]
struct Eq7Json<T> {
    a0: T,
    k_z: T,
    a: T,
}

/// The fit in one unit reading of Eq. 7 (an entry of `readings`).
#[derive(Debug, Serialize)]
struct ReadingJson {
    x_unit: &'static str,
    k_unit: &'static str,
    a0: f64,
    k_z: f64,
    a: f64,
    rms_difference_to_paper_n_per_m: f64,
}

/// The `closest_reading` object of the fit JSON.
#[derive(Debug, Serialize)]
struct ClosestReadingJson {
    x_unit: &'static str,
    rms_difference_to_paper_n_per_m: f64,
    relative_to_a0: f64,
}

/// The `odd_force_law` object of the fit JSON: `F = k d + beta |d| d +
/// gamma d^3`.
#[derive(Debug, Serialize)]
struct OddForceLawJson {
    k_n_per_m: f64,
    beta_n_per_m2: f64,
    gamma_n_per_m3: f64,
}

/// The JSON of `airspring fit` (see the module docs).
#[derive(Debug, Serialize)]
struct FitJson<'a> {
    command: &'static str,
    frequency_hz: f64,
    params: NamedValues,
    gas_model: &'static str,
    settings: SettingsJson,
    si: Eq7Json<UnitValue<'static>>,
    eq7_cm: Eq7Json<UnitValue<'static>>,
    paper_eq7: Eq7Json<f64>,
    readings: Vec<ReadingJson>,
    closest_reading: ClosestReadingJson,
    residuals_n_per_m: &'a [f64],
    rms_residual_n_per_m: f64,
    r_squared: f64,
    odd_force_law: OddForceLawJson,
    points: Vec<PointJson>,
}

/// The JSON report of a fit at `frequency_hz` of `points` (see the module
/// docs).
fn fit_json<'a>(
    spring: &AirSpring,
    opts: &StiffnessOptions,
    frequency_hz: f64,
    fit: &'a QuadraticFit,
    points: &[DynamicStiffness],
) -> Result<FitJson<'a>, CliError> {
    let [pa0, pkz, pa] = EQ7_PAPER;
    let readings = Eq7Reading::ALL
        .iter()
        .map(|&r| {
            let [a0, k_z, a] = fit.in_reading(r);
            ReadingJson {
                x_unit: r.unit(),
                k_unit: "MN/m",
                a0,
                k_z,
                a,
                rms_difference_to_paper_n_per_m: fit.rms_difference_to_paper(r),
            }
        })
        .collect();
    let (best, diff) = fit.closest_reading();
    let [a0, kz, a] = fit.in_reading(Eq7Reading::Centimetres);
    let [k, beta, gamma] = fit.odd_force_coefficients();
    Ok(FitJson {
        command: "airspring fit",
        frequency_hz,
        params: param_values(spring)?,
        gas_model: gas_name(spring.params().gas),
        settings: settings_json(opts),
        si: Eq7Json {
            a0: unit_value(fit.c0, "N/m"),
            k_z: unit_value(fit.c1, "N/m^2"),
            a: unit_value(fit.c2, "N/m^3"),
        },
        eq7_cm: Eq7Json {
            a0: unit_value(a0, "MN/m"),
            k_z: unit_value(kz, "MN/m/cm"),
            a: unit_value(a, "MN/m/cm^2"),
        },
        paper_eq7: Eq7Json {
            a0: pa0,
            k_z: pkz,
            a: pa,
        },
        readings,
        closest_reading: ClosestReadingJson {
            x_unit: best.unit(),
            rms_difference_to_paper_n_per_m: diff,
            relative_to_a0: diff / fit.c0,
        },
        residuals_n_per_m: &fit.residuals,
        rms_residual_n_per_m: fit.rms_residual(),
        r_squared: fit.r_squared(),
        odd_force_law: OddForceLawJson {
            k_n_per_m: k,
            beta_n_per_m2: beta,
            gamma_n_per_m3: gamma,
        },
        points: points.iter().map(point_json).collect(),
    })
}

fn fit(a: &FitArgs) -> Result<(), CliError> {
    let spring = spring(&a.spring)?;
    let opts = options(&a.spring)?;
    let freqs = values(&a.frequency_hz, "--frequency-hz", false)?;
    let [f] = freqs[..] else {
        return Err(CliError::BadInput(format!(
            "`--frequency-hz` `{}`: the fit takes one frequency",
            a.frequency_hz
        )));
    };
    let amps = values(&a.amplitude_m, "--amplitude-m", a.spring.log)?;
    if amps.len() < 3 {
        return Err(CliError::BadInput(format!(
            "`--amplitude-m` `{}`: a quadratic fit needs at least 3 amplitudes",
            a.amplitude_m
        )));
    }
    check_amplitudes(&spring, &amps, "--amplitude-m")?;
    let points = amplitude_sweep(&spring, f, &amps, &opts)?;
    warn_unconverged(&points);
    let k: Vec<f64> = points.iter().map(DynamicStiffness::magnitude).collect();
    let fit = fit_quadratic(&amps, &k)?;
    let text = match a.format {
        FitFormat::Json => json_text(&fit_json(&spring, &opts, f, &fit, &points)?)?,
        FitFormat::Csv => {
            let mut s = String::from(CSV_HEADER);
            s.push_str(",fitted_n_per_m,residual_n_per_m\n");
            for (d, r) in points.iter().zip(&fit.residuals) {
                let _ = writeln!(
                    s,
                    "{},{},{}",
                    point_csv(d),
                    Shortest(fit.eval(d.amplitude)),
                    Shortest(*r)
                );
            }
            s
        }
        FitFormat::Text => {
            let mut s = format!(
                "Quadratic fit of |K| at {} Hz over {} amplitudes from {} to {} m\n",
                Shortest(f),
                amps.len(),
                Shortest(amps[0]),
                Shortest(amps[amps.len() - 1])
            );
            s.push_str(&fit.report());
            let (best, diff) = fit.closest_reading();
            let _ = writeln!(
                s,
                "Closest reading of Eq. 7: X in {}, K in MN/m (RMS difference {} N/m, \
                 {} % of a0)",
                best.unit(),
                Shortest(diff),
                Shortest(100.0 * diff / fit.c0)
            );
            s
        }
    };
    emit(&text, a.output.as_deref())
}
