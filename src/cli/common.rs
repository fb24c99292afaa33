//! Arguments and helpers shared by the subcommands.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use model_core::integrate::Trajectory;
use model_core::number::Shortest;
use model_core::Model;

use super::error::CliError;
use crate::models::{TenDof, ThreeDof};
use crate::output::write_atomic;
use crate::presets;

/// The models the command knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelName {
    /// The 3-DOF car body of the paper (Eqs. 8-13).
    ThreeDof,
    /// The 10-DOF vehicle on four wheelset inputs (Eqs. 42-57, resolved).
    TenDof,
}

impl ModelName {
    /// The name on the command line (`three-dof`, `ten-dof`).
    pub fn name(self) -> &'static str {
        match self {
            Self::ThreeDof => "three-dof",
            Self::TenDof => "ten-dof",
        }
    }
}

/// The model of a command, its preset and parameter overrides.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Model to use (see the list of models below).
    #[arg(long, default_value = "three-dof")]
    pub model: String,
    /// Parameter preset: `default` (the declared values) and each model's
    /// own; carbody's models: `paper` (Table 2 as printed for the 3-DOF,
    /// Table 3 for the 10-DOF) or `tuned` (2:1 tuned 3-DOF; the 10-DOF
    /// takes its k_z and a, see docs).
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// TOML file of parameter values (SI), all or some of them, applied after the preset.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,
    /// Override one parameter (SI), applied last; repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}
/// A model built for one command: the model, its registered name and
/// the preset it came from.
#[derive(Debug, Clone)]
pub(crate) struct Built<M> {
    /// The model with the overrides applied.
    pub model: M,
    /// The name it is registered under (`--model`).
    pub name: String,
    /// The preset's name.
    pub preset: String,
}

/// The input of a generic model's harmonic excitation: `--input NAME`
/// or the first.
pub fn input_index<M, const NQ: usize, const NX: usize, const NU: usize>(
    name: Option<&str>,
) -> Result<usize, CliError>
where
    M: Model<NQ, NX, NU>,
{
    input_index_in(M::NAME, &M::INPUT_NAMES, name)
}

/// [`input_index`] on a model's name and input names.
pub fn input_index_in(model: &str, inputs: &[&str], name: Option<&str>) -> Result<usize, CliError> {
    if inputs.is_empty() {
        return Err(CliError::BadInput(format!(
            "model `{model}` has no inputs to excite"
        )));
    }
    match name {
        None => Ok(0),
        Some(n) => inputs.iter().position(|i| *i == n).ok_or_else(|| {
            CliError::BadInput(format!(
                "unknown input `{n}` in --input; declared: {}",
                inputs.join(", ")
            ))
        }),
    }
}

/// Refuses the flags of the 10-DOF's track excitation for a model
/// excited harmonically through one input.
pub fn no_track_flags(flags: &[(bool, &str)]) -> Result<(), CliError> {
    match flags.iter().find(|(given, _)| *given) {
        Some((_, flag)) => Err(CliError::BadInput(format!(
            "`{flag}` is for the sine track of `--model ten-dof`; this model takes \
             `--input NAME --amplitude A --frequency-hz F`"
        ))),
        None => Ok(()),
    }
}

impl ModelArgs {
    /// The paper's model named by `--model`.
    ///
    /// # Errors
    /// [`CliError::BadInput`] for any other model.
    pub fn builtin(&self) -> Result<ModelName, CliError> {
        <ModelName as ValueEnum>::from_str(&self.model, false).map_err(|_| {
            CliError::BadInput(format!(
                "model `{}` has no built-in implementation of this command",
                self.model
            ))
        })
    }
}

pub fn parse_assignment(s: &str, what: &str) -> Result<(String, f64), CliError> {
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
pub fn read_params_file(path: &Path) -> Result<Vec<(String, f64)>, CliError> {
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
pub fn overrides(args: &ModelArgs) -> Result<Vec<(String, f64)>, CliError> {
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
pub fn three_dof(args: &ModelArgs) -> Result<ThreeDof, CliError> {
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

/// The 10-DOF model of a preset with the overrides applied. Nothing is
/// re-solved: the 10-DOF `tuned` preset takes the 3-DOF's tuned `k_z`.
pub fn ten_dof(args: &ModelArgs) -> Result<TenDof, CliError> {
    let mut model = presets::ten_dof(&args.preset)?;
    for (k, v) in &overrides(args)? {
        model.set_param(k, *v)?;
    }
    Ok(model)
}

pub fn positive(name: &str, v: f64) -> Result<f64, CliError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CliError::BadInput(format!(
            "`{name}` must be finite and positive, got {}",
            Shortest(v)
        )))
    }
}

/// The largest count of a range `START:END:COUNT` (of grid points,
/// frequencies, amplitudes, parameter values): 100 000.
pub const MAX_RANGE_COUNT: usize = 100_000;

/// The largest number of time steps of one run (`--duration-s` over
/// `--dt-s`): 10^9, some minutes of RK4 on the 10-DOF.
pub const MAX_STEPS: f64 = 1e9;

/// The largest number of rows of a time history (steps over `--every`):
/// 10^6, about 0.2 GB of samples and CSV for the 10-DOF.
pub const MAX_ROWS: f64 = 1e6;

/// The largest number of worker threads (`--threads`): 1024.
pub const MAX_THREADS: usize = 1024;

/// The largest number of amplitude or parameter values of a `sweep` or a
/// `study` (`--steps`, the count of `--vary`): 10 000, each a time
/// integration or a threshold search of its own.
pub const MAX_POINTS: usize = 10_000;

/// `n` unless it is outside `min..=max`: [`CliError::BadInput`] naming
/// the flag and the allowed range.
pub fn count_in(flag: &str, n: usize, min: usize, max: usize) -> Result<usize, CliError> {
    if (min..=max).contains(&n) {
        Ok(n)
    } else if n < min {
        Err(CliError::BadInput(format!(
            "`{flag}` must be at least {min}, got {n}"
        )))
    } else {
        Err(CliError::BadInput(format!(
            "`{flag}` {n} is above the limit of {max}"
        )))
    }
}

/// The number of time steps `duration / dt`, checked against
/// [`MAX_STEPS`] (both must be finite and positive first).
pub fn time_steps(
    duration_flag: &str,
    duration: f64,
    dt_flag: &str,
    dt: f64,
) -> Result<f64, CliError> {
    let duration = positive(duration_flag, duration)?;
    let dt = positive(dt_flag, dt)?;
    let steps = (duration / dt).ceil();
    bounded_steps(
        &format!("time steps (`{duration_flag}` / `{dt_flag}`)"),
        steps,
        MAX_STEPS,
    )?;
    Ok(steps)
}

/// Checks a requested number of time steps against its limit before any
/// work starts, like [`bounded`], with an estimate of the time: at least
/// four right-hand sides of 10 ns (the 3-DOF's) a step.
pub fn bounded_steps(what: &str, steps: f64, limit: f64) -> Result<(), CliError> {
    if steps <= limit {
        return Ok(());
    }
    Err(CliError::BadInput(format!(
        "{what}: {} requested (at least {} of computing at 40 ns a step), above the limit of {}",
        Shortest(steps.ceil()),
        human_duration(steps * 4e-8),
        Shortest(limit)
    )))
}

/// Checks a requested count against its limit before any work starts:
/// [`CliError::BadInput`] naming the request, the limit and what the
/// request would need (`bytes_each` per item, 0 for none).
pub fn bounded(what: &str, count: f64, limit: f64, bytes_each: f64) -> Result<(), CliError> {
    if count <= limit {
        return Ok(());
    }
    let need = if bytes_each > 0.0 && count.is_finite() {
        format!(
            " (about {} GB)",
            Shortest((count * bytes_each / 1e9).ceil())
        )
    } else {
        String::new()
    };
    Err(CliError::BadInput(format!(
        "{what}: {} requested{need}, above the limit of {}",
        Shortest(count.ceil()),
        Shortest(limit)
    )))
}

/// A duration in seconds as text with a readable unit (s, h, days or
/// years), 3 significant digits: for the estimates in error messages.
pub fn human_duration(seconds: f64) -> String {
    const UNITS: [(f64, &str); 4] = [
        (365.25 * 86_400.0, "years"),
        (86_400.0, "days"),
        (3_600.0, "h"),
        (1.0, "s"),
    ];
    let (scale, unit) = UNITS
        .iter()
        .copied()
        .find(|(scale, _)| seconds >= *scale)
        .unwrap_or((1.0, "s"));
    format!("{} {unit}", crate::format::sig(seconds / scale, 3))
}

/// A size in bytes as text in kB, MB, GB or TB (3 significant digits):
/// for the estimates in error messages.
pub fn human_bytes(bytes: f64) -> String {
    const UNITS: [(f64, &str); 4] = [(1e12, "TB"), (1e9, "GB"), (1e6, "MB"), (1e3, "kB")];
    match UNITS.iter().copied().find(|(scale, _)| bytes >= *scale) {
        Some((scale, unit)) => format!("{} {unit}", crate::format::sig(bytes / scale, 3)),
        None => format!("{} B", Shortest(bytes)),
    }
}

pub fn write_trajectory<const NX: usize>(
    traj: &Trajectory<NX>,
    path: &Path,
) -> Result<(), CliError> {
    let mut buf = Vec::new();
    traj.write_csv(&mut buf)
        .map_err(|e| CliError::Failed(format!("cannot format CSV: {e}")))?;
    write_atomic(path, &buf)
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

/// Parses an inclusive range `A:B:N` of `N >= 1` equally spaced values
/// from `A` to `B`, value `i` being `(A (N - 1 - i) + B i) / (N - 1)`
/// (`N = 1` gives `A` alone; the first and last values are exactly `A`
/// and `B`); `flag` names the option in messages.
///
/// # Errors
/// [`CliError::BadInput`] unless there are three fields, finite bounds, a
/// whole count from 1 to [`MAX_RANGE_COUNT`], and distinct values.
pub fn parse_range(s: &str, flag: &str) -> Result<Vec<f64>, CliError> {
    let bad = |why: &str| CliError::BadInput(format!("`{flag}` `{s}`: {why}"));
    let parts: Vec<&str> = s.split(':').collect();
    let [a, b, n] = parts[..] else {
        return Err(bad("expected START:END:COUNT, e.g. 0.5:2.5:41"));
    };
    let number = |t: &str| -> Result<f64, CliError> {
        let v: f64 = t
            .trim()
            .parse()
            .map_err(|_| bad(&format!("`{t}` is not a number")))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad("the bounds must be finite"))
        }
    };
    let (a, b) = (number(a)?, number(b)?);
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| bad(&format!("the count `{n}` is not a whole number")))?;
    if n == 0 {
        return Err(bad("the count must be at least 1"));
    }
    if n > MAX_RANGE_COUNT {
        return Err(bad(&format!(
            "the count {n} is above the limit of {MAX_RANGE_COUNT} values \
             (the values alone would take {} of memory)",
            human_bytes(n as f64 * 8.0)
        )));
    }
    if n == 1 {
        return Ok(vec![a]);
    }
    if a == b {
        return Err(bad("START and END must differ when COUNT > 1"));
    }
    // The weighted mean stays within [A, B] and gives round decimals more
    // often than `A + i (B - A) / (N - 1)`; the ends are exact.
    let m = (n - 1) as f64;
    let values: Vec<f64> = (0..n)
        .map(|i| match i {
            0 => a,
            _ if i + 1 == n => b,
            _ => (a * (m - i as f64) + b * i as f64) / m,
        })
        .collect();
    let increasing = b > a;
    if values
        .windows(2)
        .any(|w| (w[1] > w[0]) != increasing || w[1] == w[0])
    {
        return Err(bad("the values are not distinct at this count"));
    }
    Ok(values)
}

/// Checks that every value of a range passes `check` (e.g. [`positive`]).
pub fn each(values: &[f64], check: impl Fn(f64) -> Result<f64, CliError>) -> Result<(), CliError> {
    for v in values {
        check(*v)?;
    }
    Ok(())
}

/// `v` if it is finite and not negative.
pub fn non_negative(name: &str, v: f64) -> Result<f64, CliError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(CliError::BadInput(format!(
            "`{name}` must be finite and not negative, got {v}"
        )))
    }
}

/// Pretty JSON text with a final newline.
pub fn json_text<T: serde::Serialize + ?Sized>(v: &T) -> Result<String, CliError> {
    let mut s = serde_json::to_string_pretty(v)
        .map_err(|e| CliError::Failed(format!("cannot format JSON: {e}")))?;
    s.push('\n');
    Ok(s)
}

/// Writes `text` to `path` atomically, or to stdout without a path.
pub fn emit(text: &str, path: Option<&Path>) -> Result<(), CliError> {
    match path {
        Some(p) => write_atomic(p, text.as_bytes())
            .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", p.display()))),
        None => {
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes())
                .and_then(|()| out.flush())
                .map_err(|e| CliError::Failed(format!("cannot write to stdout: {e}")))
        }
    }
}

/// A table as CSV text through the `csv` crate (quoting as needed):
/// `header`, then one record per row.
pub fn csv_text<R>(what: &str, header: &[String], rows: R) -> Result<String, CliError>
where
    R: IntoIterator<Item = Vec<String>>,
{
    let fail = |e: &dyn std::fmt::Display| CliError::Failed(format!("cannot write {what}: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(|e| fail(&e))?;
    for rec in rows {
        w.write_record(&rec).map_err(|e| fail(&e))?;
    }
    let bytes = w.into_inner().map_err(|e| fail(&e))?;
    String::from_utf8(bytes).map_err(|e| fail(&e))
}

/// The harmonic excitation of a generic model's JSON outputs.
#[derive(Debug, serde::Serialize)]
pub struct Excited<'a> {
    /// The excited input.
    pub input: &'a str,
    /// `u = A cos(2 pi f t)`.
    pub form: String,
}

impl<'a> Excited<'a> {
    /// The excitation of `input`.
    pub fn of(input: &'a str) -> Self {
        Self {
            input,
            form: format!("{input} = A cos(2 pi f t)"),
        }
    }
}
