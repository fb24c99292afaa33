//! `carbody params`: the resolved parameters of a model and preset.

use clap::{Args, ValueEnum};
use model_core::Model;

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
        ParamsFormat::Json => {
            let values = crate::sway::param_values(model)?;
            emit(&json_text(&values)?, None)
        }
        ParamsFormat::Toml => {
            let mut s = format!(
                "# Parameters of {} (preset `{preset}`), SI units.\n\
                 # Pass with --params FILE.toml; keys may be left out.\n",
                M::NAME
            );
            for p in M::PARAMS {
                let v = model.param(p.name)?;
                s.push_str(&format!(
                    "\n# {} [{}]\n{} = {:?}\n",
                    p.doc, p.unit, p.name, v
                ));
            }
            emit(&s, None)
        }
    }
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
