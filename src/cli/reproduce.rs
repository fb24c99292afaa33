//! `carbody reproduce`: every result of the paper into one directory.

use std::path::PathBuf;

use clap::Args;

use super::error::CliError;
use crate::reproduce::{self, Context, ReproduceError, Status};

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
    /// CI-sized grids and shorter runs.
    #[arg(long)]
    quick: bool,
    /// Write into a non-empty directory that carbody did not write.
    #[arg(long)]
    force: bool,
    /// Run only these sections (repeatable): modes, airspring, sway, compare, chart,
    /// bump-stops.
    #[arg(long = "only", value_name = "SECTION")]
    only: Vec<String>,
}

/// Runs `reproduce` and prints the claims table.
///
/// # Errors
/// [`CliError::BadInput`] for an unknown section or a foreign directory,
/// [`CliError::Failed`] when a section fails.
pub fn run(a: &ReproduceArgs) -> Result<(), CliError> {
    let known: Vec<&str> = reproduce::sections().iter().map(|(n, _)| *n).collect();
    for o in &a.only {
        if !known.contains(&o.as_str()) {
            return Err(CliError::BadInput(format!(
                "unknown section `{o}`; valid: {}",
                known.join(", ")
            )));
        }
    }
    let ctx = Context {
        out: a.out.clone(),
        quick: a.quick,
        progress: true,
    };
    let summary = reproduce::run(&ctx, a.force, &a.only).map_err(|e| match e {
        ReproduceError::NotOurs { .. } => CliError::BadInput(e.to_string()),
        _ => CliError::Failed(e.to_string()),
    })?;
    let mut n = [0usize; 3];
    for s in &summary.sections {
        for c in &s.claims {
            let k = match c.status {
                Status::Reproduced => 0,
                Status::Partly => 1,
                Status::Differs => 2,
            };
            n[k] += 1;
            println!(
                "{:<11} {:<44} paper: {:<28} computed: {}",
                match c.status {
                    Status::Reproduced => "reproduced",
                    Status::Partly => "partly",
                    Status::Differs => "differs",
                },
                c.id,
                c.paper,
                c.computed
            );
        }
    }
    println!(
        "{} claims: {} reproduced, {} partly, {} differ; report: {}",
        n.iter().sum::<usize>(),
        n[0],
        n[1],
        n[2],
        a.out.join("report.md").display()
    );
    Ok(())
}
