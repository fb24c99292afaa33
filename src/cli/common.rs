//! Arguments and helpers shared by the subcommands.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use model_core::integrate::Trajectory;
use model_core::Model;

use super::CliError;
use crate::models::ThreeDof;
use crate::output::write_atomic;
use crate::presets;

/// The models the command knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelName {
    /// The 3-DOF car body of the paper (Eqs. 8-13).
    ThreeDof,
}

#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Model to use.
    #[arg(long, value_enum, default_value = "three-dof")]
    pub model: ModelName,
    /// Parameter preset: `paper` (Table 2 as printed) or `tuned` (2:1 tuned, see docs).
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// TOML file of parameter values (SI), all or some of them, applied after the preset.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,
    /// Override one parameter (SI), applied last; repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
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

pub fn positive(name: &str, v: f64) -> Result<f64, CliError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CliError::BadInput(format!(
            "`{name}` must be finite and positive, got {v}"
        )))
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
