//! `carbody merge`: joins the shards of a chart (`carbody chart --shard
//! K/N`) into `chart.csv`, `chart.json` and the figures, the same bytes
//! as an unsharded run; and the shards of a `simulate` ensemble
//! (`carbody simulate --frequency-hz F0:F1:N --shard K/N`, given as their
//! CSV files) into `ensemble.csv` and `ensemble.json`
//! ([`super::ensemble`]).
//!
//! Inputs are shard CSV files (`chart.shard-K-of-N.csv`, each with its
//! `.json` beside it) or directories, from which every
//! `chart.shard-*-of-*.csv` is taken. The merge is refused (exit 2) unless
//! every shard was computed from the same metadata (model, parameters,
//! excitation, grid, settings), all shards are of the same count `N`, no
//! shard is given twice, every line of a shard is a cell of its own rows
//! in the grid, and every cell of the grid is present exactly once.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use clap::Args;

use super::chart::{write_chart, CellValue, ChartMeta, ChartRow, Shard, FORMAT};
use super::error::CliError;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output directory for chart.csv, chart.json, chart.svg, chart.png (created if missing).
    #[arg(long, value_name = "DIR")]
    output: PathBuf,
    /// Shard CSV files, or directories holding them (chart shards); the
    /// CSV files of `simulate` ensemble shards.
    #[arg(value_name = "SHARD", required = true)]
    inputs: Vec<PathBuf>,
}

fn bad(msg: String) -> CliError {
    CliError::BadInput(msg)
}

/// The shard CSV files named by `inputs`, in the given order (each
/// directory's files sorted by name).
fn shard_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let entries = std::fs::read_dir(input)
                .map_err(|e| bad(format!("cannot read `{}`: {e}", input.display())))?;
            let mut found = Vec::new();
            for entry in entries {
                let entry =
                    entry.map_err(|e| bad(format!("cannot read `{}`: {e}", input.display())))?;
                let name = entry.file_name().to_string_lossy().into_owned();
                if name.starts_with("chart.shard-") && name.ends_with(".csv") {
                    found.push(entry.path());
                }
            }
            if found.is_empty() {
                return Err(bad(format!(
                    "no chart.shard-K-of-N.csv in `{}`",
                    input.display()
                )));
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(input.clone());
        }
    }
    Ok(files)
}

fn read(path: &Path) -> Result<String, CliError> {
    std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read `{}`: {e}", path.display())))
}

/// The metadata beside a shard CSV.
fn read_meta(csv: &Path) -> Result<ChartMeta, CliError> {
    let json = csv.with_extension("json");
    let meta: ChartMeta = serde_json::from_str(&read(&json)?).map_err(|e| {
        bad(format!(
            "malformed chart metadata `{}`: {e}",
            json.display()
        ))
    })?;
    if let Some(s) = meta.shard {
        if s.index == 0 || s.index > s.count {
            return Err(bad(format!(
                "`{}`: shard {}/{} is not one of 1..{}",
                json.display(),
                s.index,
                s.count,
                s.count
            )));
        }
    }
    if meta.format != FORMAT {
        return Err(bad(format!(
            "`{}`: format `{}`, expected `{FORMAT}`",
            json.display(),
            meta.format
        )));
    }
    if let Err(e) = meta.param_values() {
        return Err(bad(format!(
            "malformed chart metadata `{}`: params: {e}",
            json.display()
        )));
    }
    Ok(meta)
}

/// Index of each value by its bits: the CSV holds the grid values in
/// round-trip form, so they parse back to exactly the same numbers.
fn index_of(values: &[f64]) -> HashMap<u64, usize> {
    values
        .iter()
        .enumerate()
        .map(|(i, v)| (v.to_bits(), i))
        .collect()
}

fn parse_number(field: &str, what: &str, at: &str) -> Result<f64, CliError> {
    field
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| bad(format!("{at}: {what} `{field}` is not a finite number")))
}

/// Parses one cell line's value fields.
fn parse_cell(mu: &str, growth: &str, stable: &str, at: &str) -> Result<CellValue, CliError> {
    match (mu.is_empty(), growth.is_empty()) {
        (true, true) => {
            if stable != "false" {
                return Err(bad(format!(
                    "{at}: a cell without a multiplier must have `stable` false"
                )));
            }
            Ok(CellValue::Escapes {
                reason: String::new(),
            })
        }
        (false, false) => {
            let max_multiplier = parse_number(mu, "max_multiplier", at)?;
            let growth_rate_per_s = parse_number(growth, "growth_rate_per_s", at)?;
            let expected = if max_multiplier < 1.0 {
                "true"
            } else {
                "false"
            };
            if stable != expected {
                return Err(bad(format!(
                    "{at}: `stable` is `{stable}` for max_multiplier {max_multiplier}"
                )));
            }
            Ok(CellValue::Periodic {
                max_multiplier,
                growth_rate_per_s,
            })
        }
        _ => Err(bad(format!(
            "{at}: max_multiplier and growth_rate_per_s must both be given or both empty"
        ))),
    }
}

pub fn run(a: &MergeArgs) -> Result<(), CliError> {
    // Shards of a `simulate` ensemble are CSV files with ensemble
    // metadata beside them.
    if a.inputs
        .first()
        .is_some_and(|f| f.is_file() && super::ensemble::read_meta(f).is_some())
    {
        return super::ensemble::merge(&a.inputs, &a.output);
    }
    let files = shard_files(&a.inputs)?;
    let mut first: Option<(ChartMeta, PathBuf)> = None;
    let mut seen_shards: HashMap<usize, PathBuf> = HashMap::new();
    let mut cells: Vec<Option<(CellValue, usize)>> = Vec::new();
    for (file_no, csv) in files.iter().enumerate() {
        let meta = read_meta(csv)?;
        let shard = meta
            .shard
            .ok_or_else(|| bad(format!("`{}` is a whole chart, not a shard", csv.display())))?;
        let (reference, reference_path) = match &first {
            Some((m, p)) => (m.clone(), p.clone()),
            None => {
                cells = vec![None; meta.grid.cells()];
                first = Some((meta.clone(), csv.clone()));
                (meta.clone(), csv.clone())
            }
        };
        let reference_shard = reference.shard.unwrap_or(shard);
        if shard.count != reference_shard.count {
            return Err(bad(format!(
                "`{}` is shard {}/{} but `{}` is of {} shards",
                csv.display(),
                shard.index,
                shard.count,
                reference_path.display(),
                reference_shard.count
            )));
        }
        let unsharded = |m: &ChartMeta| ChartMeta {
            shard: None,
            ..m.clone()
        };
        if unsharded(&meta) != unsharded(&reference) {
            let what = if meta.grid != reference.grid {
                "grids"
            } else if meta.param_values().ok() != reference.param_values().ok() {
                "parameters"
            } else {
                "models, parameters or settings"
            };
            return Err(bad(format!(
                "the {what} of `{}` and `{}` differ; shards of one chart must come from \
                 the same command",
                csv.display(),
                reference_path.display()
            )));
        }
        if let Some(other) = seen_shards.insert(shard.index, csv.clone()) {
            return Err(bad(format!(
                "shard {}/{} given twice: `{}` and `{}`",
                shard.index,
                shard.count,
                other.display(),
                csv.display()
            )));
        }
        read_shard(csv, &meta, shard, file_no, &files, &mut cells)?;
    }
    let Some((meta, _)) = first else {
        return Err(bad("no shard given".into()));
    };
    let grid = &meta.grid;
    let nc = grid.columns.values.len();
    let missing: Vec<usize> = (0..cells.len()).filter(|i| cells[*i].is_none()).collect();
    if let Some(&m) = missing.first() {
        let count = meta.shard.map_or(1, |s| s.count);
        let mut present: Vec<usize> = seen_shards.keys().copied().collect();
        present.sort_unstable();
        return Err(bad(format!(
            "{} of {} cells missing, first ({} = {}, {} = {}); shards given: {} of {count}",
            missing.len(),
            cells.len(),
            grid.rows.name,
            grid.rows.values[m / nc],
            grid.columns.name,
            grid.columns.values[m % nc],
            present
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let rows: Vec<ChartRow> = cells
        .chunks(nc.max(1))
        .enumerate()
        .map(|(index, chunk)| ChartRow {
            index,
            cells: chunk.iter().flatten().map(|(c, _)| c.clone()).collect(),
        })
        .collect();
    let written = write_chart(&a.output, &meta, &rows)?;
    eprintln!(
        "merged {} shards ({} cells); wrote {}",
        seen_shards.len(),
        cells.len(),
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// Reads one shard's cells into `cells` (grid order), recording the file
/// each came from.
fn read_shard(
    csv: &Path,
    meta: &ChartMeta,
    shard: Shard,
    file_no: usize,
    files: &[PathBuf],
    cells: &mut [Option<(CellValue, usize)>],
) -> Result<(), CliError> {
    let grid = &meta.grid;
    let rows = index_of(&grid.rows.values);
    let cols = index_of(&grid.columns.values);
    let nc = grid.columns.values.len();
    let text = read(csv)?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    if header != grid.header() {
        return Err(bad(format!(
            "`{}`: header `{header}`, expected `{}`",
            csv.display(),
            grid.header()
        )));
    }
    for (n, line) in lines.enumerate() {
        let at = format!("`{}` line {}", csv.display(), n + 2);
        let fields: Vec<&str> = line.split(',').collect();
        let [rv, cv, mu, growth, stable] = fields[..] else {
            return Err(bad(format!(
                "{at}: expected 5 fields, found {}",
                fields.len()
            )));
        };
        let r = parse_number(rv, &grid.rows.name, &at)?;
        let c = parse_number(cv, &grid.columns.name, &at)?;
        let (Some(&i), Some(&j)) = (rows.get(&r.to_bits()), cols.get(&c.to_bits())) else {
            return Err(bad(format!(
                "{at}: ({} = {rv}, {} = {cv}) is not a point of the grid",
                grid.rows.name, grid.columns.name
            )));
        };
        if !shard.has_row(i) {
            return Err(bad(format!(
                "{at}: row {} = {rv} does not belong to shard {}/{}",
                grid.rows.name, shard.index, shard.count
            )));
        }
        let value = parse_cell(mu, growth, stable, &at)?;
        let slot = &mut cells[i * nc + j];
        if let Some((_, from)) = slot {
            return Err(bad(format!(
                "{at}: cell ({} = {rv}, {} = {cv}) appears twice (also in `{}`)",
                grid.rows.name,
                grid.columns.name,
                files[*from].display()
            )));
        }
        *slot = Some((value, file_no));
    }
    Ok(())
}
