//! Ensembles of `carbody simulate`: independent RK4 runs over ranges of
//! the excitation frequency and/or amplitude, in parallel, each reduced
//! to one summary row.
//!
//! `--frequency-hz F0:F1:N` and/or `--amplitude-m A0:A1:K` (the values of
//! [`super::common::parse_range`]) make a grid of runs, frequencies outer,
//! amplitudes inner (run `r = i K + j` for frequency `i` and amplitude
//! `j`); a single value is a range of one. Every run starts from the same
//! initial state (that of a single `simulate`, `--init` included) and is
//! integrated by RK4 with the input's rotation recurrence. Over the last
//! `--window` fraction of the run (the states `i >= n - floor(w n)` of
//! the states `0..=n`; `0.2` by default) each state's largest modulus
//! and root mean square are kept.
//!
//! # Files
//! - `FILE.csv` (`--output`): header `frequency_hz,amplitude_m` (the
//!   generic models: `frequency_hz,amplitude`), then for every state
//!   `<state>_max_abs,<state>_rms`; one row per run in grid order, numbers
//!   in shortest round-trip form. A run that diverges has its summary
//!   fields empty (a note on stderr names the first).
//! - `FILE.json` beside it: what the ensemble was computed from (model,
//!   preset, resolved parameters, excitation, both value lists, duration,
//!   step, window, initial state, `"shard": null`).
//!
//! `--shard K/N` computes only the runs `r` with `r % N == K - 1` into the
//! same two files with `"shard": {"index": K, "count": N}`; `carbody
//! merge --output DIR SHARD.csv...` checks that the shards cover the grid
//! exactly once and writes `DIR/ensemble.csv` and `DIR/ensemble.json`,
//! the CSV byte for byte that of an unsharded run. The rows do not depend
//! on the thread count nor on the shard.

use std::fmt::Write as _;
use std::path::Path;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use model_core::integrate::Rk4;
use model_core::nalgebra::SVector;
use model_core::number::Shortest;
use model_core::{Excitation, Model};
use serde::{Deserialize, Serialize};

use super::chart::Shard;
use super::common::{json_text, MAX_RANGE_COUNT};
use super::error::CliError;
use crate::output::write_atomic;
use crate::sway::NamedValues;

/// Version tag of the ensemble metadata format.
pub const FORMAT: &str = "carbody-ensemble-1";

/// The default `--window`: the last fifth of each run.
pub const DEFAULT_WINDOW: f64 = 0.2;

/// What an ensemble (or a shard of it) was computed from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnsembleMeta {
    /// [`FORMAT`].
    pub format: String,
    /// Model name.
    pub model: String,
    /// Preset name.
    pub preset: String,
    /// Resolved parameters, name to SI value, a JSON object of numbers in
    /// declaration order; read them typed with
    /// [`EnsembleMeta::param_values`]. This field becomes
    /// [`NamedValues`] at the next format version (`carbody-ensemble-2`).
    pub params: serde_json::Value,
    /// The excitation, in words.
    pub excitation: String,
    /// Name of the amplitude column (`amplitude_m`, or `amplitude`).
    pub amplitude_column: String,
    /// Excitation frequencies (Hz), the outer index.
    pub frequencies_hz: Vec<f64>,
    /// Amplitudes, the inner index.
    pub amplitudes: Vec<f64>,
    /// Simulated time of each run (s).
    pub duration_s: f64,
    /// RK4 step (s).
    pub dt_s: f64,
    /// Fraction of each run summarized.
    pub window: f64,
    /// State names, in state order.
    pub states: Vec<String>,
    /// The initial state of every run.
    pub initial_state: Vec<f64>,
    /// The shard, or `None` for the whole ensemble.
    pub shard: Option<Shard>,
}

impl EnsembleMeta {
    /// The resolved parameters, typed: name -> SI value in their order.
    ///
    /// # Errors
    /// When `params` is not a JSON object of numbers (the error names the
    /// offending entry).
    pub fn param_values(&self) -> Result<NamedValues, serde_json::Error> {
        NamedValues::deserialize(&self.params)
    }

    /// Number of runs of the whole grid.
    pub fn runs(&self) -> usize {
        self.frequencies_hz.len() * self.amplitudes.len()
    }

    /// Frequency and amplitude of run `r`.
    pub fn values(&self, r: usize) -> (f64, f64) {
        let k = self.amplitudes.len();
        (self.frequencies_hz[r / k], self.amplitudes[r % k])
    }

    /// The CSV header line (without newline).
    pub fn header(&self) -> String {
        let mut h = format!("frequency_hz,{}", self.amplitude_column);
        for s in &self.states {
            let _ = write!(h, ",{s}_max_abs,{s}_rms");
        }
        h
    }
}

/// One run's summary: for every state its largest modulus and RMS over
/// the window, or `None` when the run diverged.
pub type Summary = Option<Vec<(f64, f64)>>;

/// The index of the first state in the window of a run of `n` steps.
pub fn window_start(n: usize, window: f64) -> usize {
    // window in (0, 1]: the cast of a value in [0, n] cannot truncate.
    n - ((n as f64 * window).floor() as usize).min(n)
}

/// One RK4 run of `model` under `excitation` from `x0` over `duration`
/// with step `dt`, summarized over the last `window` fraction.
///
/// # Errors
/// The integration's: a non-finite state, an invalid setting.
pub fn summarize<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    excitation: &E,
    x0: SVector<f64, NX>,
    duration: f64,
    dt: f64,
    window: f64,
) -> Result<Vec<(f64, f64)>, model_core::IntegrationError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let rk4 = Rk4::new(dt);
    // The step count of the run: integrate_observe calls back once per
    // state, 0..=n.
    let n = (((duration / dt) - 1e-9).ceil() as usize).max(1);
    let start = window_start(n, window);
    let mut max = [0.0f64; NX];
    let mut sq = [0.0f64; NX];
    let mut i = 0usize;
    let mut count = 0usize;
    let end = rk4.integrate_observe(model, excitation, 0.0, x0, duration, |_, x| {
        if i >= start {
            for j in 0..NX {
                let v = x[j];
                max[j] = max[j].max(v.abs());
                sq[j] += v * v;
            }
            count += 1;
        }
        i += 1;
    })?;
    debug_assert_eq!(end.stats.steps, n);
    let c = count.max(1) as f64;
    Ok((0..NX).map(|j| (max[j], (sq[j] / c).sqrt())).collect())
}

/// The CSV line of run `r` (without newline).
pub fn csv_line(meta: &EnsembleMeta, r: usize, summary: &Summary) -> String {
    let (f, a) = meta.values(r);
    let mut line = format!("{},{}", Shortest(f), Shortest(a));
    match summary {
        Some(s) => {
            for (m, q) in s {
                let _ = write!(line, ",{},{}", Shortest(*m), Shortest(*q));
            }
        }
        None => {
            for _ in &meta.states {
                line.push_str(",,");
            }
        }
    }
    line
}

/// The CSV text of the runs `rows` (run index, summary), header first.
pub fn csv_text(meta: &EnsembleMeta, rows: &[(usize, Summary)]) -> String {
    let mut text = meta.header();
    text.push('\n');
    for (r, s) in rows {
        text.push_str(&csv_line(meta, *r, s));
        text.push('\n');
    }
    text
}

/// Checks the size of an ensemble before any work starts.
///
/// # Errors
/// [`CliError::BadInput`] above [`MAX_RANGE_COUNT`] runs.
pub fn check_size(frequencies: usize, amplitudes: usize) -> Result<(), CliError> {
    let runs = frequencies.saturating_mul(amplitudes);
    if runs > MAX_RANGE_COUNT {
        return Err(CliError::BadInput(format!(
            "an ensemble of {frequencies} x {amplitudes} = {runs} runs is above the limit of \
             {MAX_RANGE_COUNT} runs"
        )));
    }
    Ok(())
}

/// `--window`: a fraction in `(0, 1]`.
///
/// # Errors
/// [`CliError::BadInput`] otherwise.
pub fn check_window(w: f64) -> Result<f64, CliError> {
    if w.is_finite() && w > 0.0 && w <= 1.0 {
        Ok(w)
    } else {
        Err(CliError::BadInput(format!(
            "`--window` must be a fraction in (0, 1], got {}",
            Shortest(w)
        )))
    }
}

/// Runs the ensemble of `meta` (its shard's runs), in parallel on `pool`,
/// `excitations[r]` the excitation of run `r`, and writes `output` and
/// its `.json`.
///
/// # Errors
/// [`CliError::Failed`] when a file cannot be written.
pub fn run<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    meta: &EnsembleMeta,
    x0: SVector<f64, NX>,
    excitations: &[E],
    pool: &rayon::ThreadPool,
    output: &Path,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let (runs, progress) = ensemble_runs(meta);
    let rows: Vec<(usize, Summary, Option<String>)> = model_core::parallel::install(pool, || {
        model_core::parallel::map_slice(&runs, |&r| {
            let result = summarize(
                model,
                &excitations[r],
                x0,
                meta.duration_s,
                meta.dt_s,
                meta.window,
            );
            progress.inc(1);
            match result {
                Ok(s) => (r, Some(s), None),
                Err(e) => (r, None, Some(e.to_string())),
            }
        })
    });
    finish_ensemble(meta, rows, &progress, output)
}

/// The runs of `meta`'s shard and their progress bar.
fn ensemble_runs(meta: &EnsembleMeta) -> (Vec<usize>, ProgressBar) {
    let runs: Vec<usize> = (0..meta.runs())
        .filter(|r| meta.shard.map_or(true, |s| s.has_row(*r)))
        .collect();
    let progress =
        ProgressBar::with_draw_target(Some(runs.len() as u64), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}")
    {
        progress.set_style(style.progress_chars("=> "));
    }
    (runs, progress)
}

/// The note on diverged runs, the files and the report of an ensemble.
fn finish_ensemble(
    meta: &EnsembleMeta,
    rows: Vec<(usize, Summary, Option<String>)>,
    progress: &ProgressBar,
    output: &Path,
) -> Result<(), CliError> {
    progress.finish_and_clear();
    let failed = rows.iter().filter(|(_, _, e)| e.is_some()).count();
    if let Some((r, _, Some(e))) = rows.iter().find(|(_, _, e)| e.is_some()) {
        let (f, a) = meta.values(*r);
        eprintln!(
            "note: {failed} runs diverged (summary fields empty); first: f = {} Hz, {} = {}: {e}",
            Shortest(f),
            meta.amplitude_column,
            Shortest(a)
        );
    }
    let rows: Vec<(usize, Summary)> = rows.into_iter().map(|(r, s, _)| (r, s)).collect();
    write_files(meta, &rows, output)?;
    eprintln!(
        "{} runs of {} s{}; wrote {} and {}",
        rows.len(),
        Shortest(meta.duration_s),
        meta.shard
            .map(|s| format!(", shard {}/{}", s.index, s.count))
            .unwrap_or_default(),
        output.display(),
        output.with_extension("json").display()
    );
    Ok(())
}

/// Writes the CSV of `rows` to `csv` and the metadata to its `.json`.
///
/// # Errors
/// [`CliError::Failed`] when a file cannot be written.
pub fn write_files(
    meta: &EnsembleMeta,
    rows: &[(usize, Summary)],
    csv: &Path,
) -> Result<(), CliError> {
    let write = |path: &Path, text: &str| {
        write_atomic(path, text.as_bytes())
            .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
    };
    let json = serde_json::to_value(meta)
        .map_err(|e| CliError::Failed(format!("cannot format the metadata: {e}")))?;
    write(csv, &csv_text(meta, rows))?;
    write(&csv.with_extension("json"), &json_text(&json)?)
}

/// Reads the metadata beside an ensemble CSV, `None` when it is not an
/// ensemble's (another format, or no JSON).
pub fn read_meta(csv: &Path) -> Option<EnsembleMeta> {
    let text = std::fs::read_to_string(csv.with_extension("json")).ok()?;
    let meta: EnsembleMeta = serde_json::from_str(&text).ok()?;
    (meta.format == FORMAT).then_some(meta)
}

/// Parses the summary fields of a CSV line of `meta`'s ensemble.
fn parse_line(meta: &EnsembleMeta, line: &str, at: &str) -> Result<(usize, Summary), CliError> {
    let bad = |why: String| CliError::BadInput(format!("{at}: {why}"));
    let fields: Vec<&str> = line.split(',').collect();
    if fields.len() != 2 + 2 * meta.states.len() {
        return Err(bad(format!(
            "{} fields, expected {}",
            fields.len(),
            2 + 2 * meta.states.len()
        )));
    }
    let number = |s: &str| {
        s.parse::<f64>()
            .map_err(|_| bad(format!("`{s}` is not a number")))
    };
    let (f, a) = (number(fields[0])?, number(fields[1])?);
    let fi = meta
        .frequencies_hz
        .iter()
        .position(|v| v.to_bits() == f.to_bits());
    let ai = meta
        .amplitudes
        .iter()
        .position(|v| v.to_bits() == a.to_bits());
    let (Some(fi), Some(ai)) = (fi, ai) else {
        return Err(bad(format!("run ({f}, {a}) is not in the grid")));
    };
    let r = fi * meta.amplitudes.len() + ai;
    let rest = &fields[2..];
    let summary = if rest.iter().all(|s| s.is_empty()) {
        None
    } else {
        let mut s = Vec::with_capacity(meta.states.len());
        for pair in rest.chunks(2) {
            s.push((number(pair[0])?, number(pair[1])?));
        }
        Some(s)
    };
    Ok((r, summary))
}

/// Joins the ensemble shards `files` into `dir/ensemble.csv` and
/// `dir/ensemble.json`.
///
/// # Errors
/// [`CliError::BadInput`] unless every shard is of the same ensemble and
/// shard count, none is given twice, every line is a run of its own shard
/// and every run of the grid is present exactly once.
pub fn merge(files: &[std::path::PathBuf], dir: &Path) -> Result<(), CliError> {
    let bad = |m: String| CliError::BadInput(m);
    let mut first: Option<EnsembleMeta> = None;
    let mut seen_shards = Vec::new();
    let mut rows: Vec<Option<Summary>> = Vec::new();
    for file in files {
        let meta = read_meta(file).ok_or_else(|| {
            bad(format!(
                "`{}`: no ensemble metadata `{}` beside it",
                file.display(),
                file.with_extension("json").display()
            ))
        })?;
        if let Err(e) = meta.param_values() {
            return Err(bad(format!(
                "malformed ensemble metadata `{}`: params: {e}",
                file.with_extension("json").display()
            )));
        }
        let shard = meta.shard.ok_or_else(|| {
            bad(format!(
                "`{}` is a whole ensemble, not a shard",
                file.display()
            ))
        })?;
        match &first {
            None => {
                rows = vec![None; meta.runs()];
                first = Some(meta.clone());
            }
            Some(f) => {
                let mut same = meta.clone();
                same.shard = f.shard;
                if &same != f {
                    return Err(bad(format!(
                        "`{}` was computed from other settings than `{}`",
                        file.display(),
                        files[0].display()
                    )));
                }
                if f.shard.map(|s| s.count) != Some(shard.count) {
                    return Err(bad(format!(
                        "`{}` is shard {}/{}, the others are of {}",
                        file.display(),
                        shard.index,
                        shard.count,
                        f.shard.map_or(0, |s| s.count)
                    )));
                }
            }
        }
        if seen_shards.contains(&shard.index) {
            return Err(bad(format!(
                "shard {}/{} is given twice",
                shard.index, shard.count
            )));
        }
        seen_shards.push(shard.index);
        let text = std::fs::read_to_string(file)
            .map_err(|e| bad(format!("cannot read `{}`: {e}", file.display())))?;
        let mut lines = text.lines();
        if lines.next() != Some(meta.header().as_str()) {
            return Err(bad(format!(
                "`{}`: not the ensemble's header",
                file.display()
            )));
        }
        for (k, line) in lines.enumerate() {
            let at = format!("`{}` line {}", file.display(), k + 2);
            let (r, s) = parse_line(&meta, line, &at)?;
            if !shard.has_row(r) {
                return Err(bad(format!(
                    "{at}: run {r} is not of shard {}",
                    shard.index
                )));
            }
            if rows[r].is_some() {
                return Err(bad(format!("{at}: run {r} appears twice")));
            }
            rows[r] = Some(s);
        }
    }
    let Some(mut meta) = first else {
        return Err(bad("no ensemble shard given".into()));
    };
    if let Some(r) = rows.iter().position(Option::is_none) {
        let (f, a) = meta.values(r);
        return Err(bad(format!(
            "run {r} (f = {} Hz, {} = {}) is in no shard",
            Shortest(f),
            meta.amplitude_column,
            Shortest(a)
        )));
    }
    meta.shard = None;
    let rows: Vec<(usize, Summary)> = rows
        .into_iter()
        .enumerate()
        .map(|(r, s)| (r, s.flatten()))
        .collect();
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::Failed(format!("cannot create `{}`: {e}", dir.display())))?;
    let csv = dir.join("ensemble.csv");
    write_files(&meta, &rows, &csv)?;
    eprintln!(
        "merged {} shards, {} runs; wrote {} and {}",
        seen_shards.len(),
        rows.len(),
        csv.display(),
        csv.with_extension("json").display()
    );
    Ok(())
}
