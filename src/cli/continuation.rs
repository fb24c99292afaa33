//! `carbody continue`: numerical continuation of the periodic response of
//! any registered model (see [`crate::continuation_cli`]), under
//! `u = A cos(2 pi f t)` on `--input` (default: the first input).

use clap::Args;
use model_core::Model;

use super::common::Built;
use super::common::ModelArgs;
use super::error::CliError;
use crate::continuation_cli::{run_continue, ContinueArgs};

#[derive(Debug, Args)]
pub struct ContinueCmd {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// The input moved by A cos(2 pi f t) (default: the first input); the
    /// amplitude is in its unit, the other inputs stay at rest.
    #[arg(long, value_name = "NAME")]
    input: Option<String>,
    #[command(flatten)]
    args: ContinueArgs,
}

/// `continue` for any registered model.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &Built<M>,
    a: &ContinueCmd,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU> + Clone,
{
    let input = super::common::input_index::<M, NQ, NX, NU>(a.input.as_deref())?;
    run_continue(&b.model, input, &a.args)
}
