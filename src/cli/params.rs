//! `carbody params`: the resolved parameters of a model and preset.

use clap::{Args, ValueEnum};
use model_core::{Model, ParamInfo};

use super::common::{emit, json_text, ten_dof, three_dof, ModelArgs, ModelName};
use super::error::CliError;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ParamsFormat {
    /// One JSON object, name -> SI value.
    Json,
    /// A TOML parameter file with each parameter's doc and unit.
    Toml,
}

#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "json")]
    format: ParamsFormat,
}
pub fn run(a: &ParamsArgs) -> Result<(), CliError> {
    match a.model.builtin()? {
        ModelName::ThreeDof => {
            let model = three_dof(&a.model)?;
            print_params(&model, &a.model.preset, a.format)
        }
        ModelName::TenDof => {
            let model = ten_dof(&a.model)?;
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
        ParamsFormat::Json => print_json(crate::sway::param_values(model)?),
        ParamsFormat::Toml => {
            let mut values = Vec::with_capacity(M::PARAMS.len());
            for p in M::PARAMS {
                values.push(model.param(p.name)?);
            }
            emit(&params_toml(M::NAME, preset, M::PARAMS, &values), None)
        }
    }
}

/// Prints the parameters as a JSON object.
fn print_json(values: crate::sway::NamedValues) -> Result<(), CliError> {
    emit(&json_text(&values)?, None)
}

/// The TOML of a model's parameters `params` at `values`, each with its
/// doc and unit.
fn params_toml(model: &str, preset: &str, params: &[ParamInfo], values: &[f64]) -> String {
    let mut s = format!(
        "# Parameters of {model} (preset `{preset}`), SI units.\n\
         # Pass with --params FILE.toml; keys may be left out.\n",
    );
    for (p, v) in params.iter().zip(values) {
        s.push_str(&format!(
            "\n# {} [{}]\n{} = {:?}\n",
            p.doc, p.unit, p.name, v
        ));
    }
    s
}

/// `params` for any registered model.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    a: &ParamsArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    print_params(&b.model, &b.preset, a.format)
}
