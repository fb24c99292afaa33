//! `carbody chart`: a stability chart, the largest Floquet multiplier
//! modulus of the periodic response over a grid of excitations, and the
//! engine behind it.
//!
//! # Grid
//! A chart is a grid of `rows x columns` ([`Grid`]). Each cell is one
//! excitation of a known period (`case(row value, column value)`), and
//! one Floquet analysis of the periodic response under it. Rows are
//! independent: they are the unit of parallel work (rayon) and of
//! sharding. Along a row the columns are analysed in order, each
//! continued from the periodic orbit and monodromy of the previous column
//! (`model_core::analysis::floquet_from_neighbour`: quasi-Newton on plain
//! period maps, one variational map at the end) and from the initial
//! guess with a transient for the first column, and again after an
//! escape, so that one branch of responses is followed. Where that branch ends (a fold of the forced
//! response) shooting is tried once more from the initial guess after a
//! longer transient ([`ChartOptions::retry_transient_periods`]), which
//! finds the response a run from rest settles on: the chart then shows
//! the jump. A row's result does not depend on which other
//! rows are computed, nor on the thread count: the chart, and each shard
//! of it, is the same byte for byte whatever the parallelism.
//!
//! `carbody chart` uses frequency rows and amplitude columns with the
//! bogie frame bounce `z0 = A cos(2 pi f t)`; another grid (speed x track
//! wavelength, with phased wheelset inputs) plugs in as another [`Grid`]
//! and another `case` closure.
//!
//! # Files
//! In the output directory:
//! - `chart.csv`: header `<row axis>,<column axis>,max_multiplier,growth_rate_per_s,stable`
//!   (`frequency_hz,amplitude_m,...` here), one line per cell, rows in
//!   grid order, columns in grid order within a row. `max_multiplier` is
//!   the largest modulus of the Floquet multipliers, `growth_rate_per_s`
//!   `ln(max_multiplier) / T` (1/s), `stable` `true` when
//!   `max_multiplier < 1`. A cell without a periodic response (the
//!   integration diverges, or shooting finds no periodic orbit from the
//!   previous column's orbit nor from the initial guess, as near a fold of
//!   the forced response) has both numbers empty and `stable` `false`. Numbers are written in Rust's
//!   shortest round-trip form.
//! - `chart.json`: what the chart was computed from (model, preset,
//!   resolved parameters, excitation, both axes with their values, the
//!   initial state's roll, Floquet settings, `"shard": null`).
//! - `chart.svg`, `chart.png`: a heat map of `max_multiplier` with the
//!   stability boundary `|mu| = 1` traced by marching squares; cells
//!   without a periodic response grey.
//!
//! # Shards
//! `--shard K/N` (`1 <= K <= N`) computes only the rows `r` (0-based grid
//! order) with `r % N == K - 1`, interleaved so that shards of a chart
//! whose cost varies along the rows take similar times, and writes
//! `chart.shard-K-of-N.csv` and `chart.shard-K-of-N.json` (the same
//! metadata with `"shard": {"index": K, "count": N}`), no figures.
//! `carbody merge` checks and joins the shards into the files above, equal
//! byte for byte to an unsharded run.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use model_core::analysis::{floquet_grid_rows, AnalysisError, FloquetOptions, GridOutcome};
use model_core::nalgebra::SVector;
use model_core::number::Shortest;
use model_core::{Excitation, Harmonic, Model};
use serde::{Deserialize, Serialize};

use super::common::{
    count_in, each, json_text, non_negative, parse_range, positive, ten_dof, three_dof, ModelArgs,
    ModelName, MAX_THREADS,
};
use super::error::CliError;
use super::sway_args::MAX_STEPS_PER_PERIOD;
use crate::figures::{Figure, HeatMap};
use crate::output::write_atomic;
use crate::sway::{param_values, rolled_equilibrium, NamedValues};
use crate::track_sway::{SineTrack, TrackPitch};
use model_core::analysis::continuation::MAX_TRANSIENT_PERIODS;

/// Version tag of the chart metadata format.
pub const FORMAT: &str = "carbody-chart-1";

/// One axis of a chart grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// CSV column name, with its unit (`frequency_hz`, `amplitude_m`).
    pub name: String,
    /// Figure axis description, with its unit.
    pub label: String,
    /// The grid values, in grid order.
    pub values: Vec<f64>,
}

/// A chart grid: rows (independent, parallel, sharded) by columns
/// (followed in order with warm starts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// The row axis (the figure's x axis).
    pub rows: Axis,
    /// The column axis (the figure's y axis).
    pub columns: Axis,
}

impl Grid {
    /// Excitation frequency (Hz) rows by amplitude (m) columns.
    pub fn frequency_amplitude(frequencies_hz: Vec<f64>, amplitudes_m: Vec<f64>) -> Self {
        Self {
            rows: Axis {
                name: "frequency_hz".into(),
                label: "excitation frequency f [Hz]".into(),
                values: frequencies_hz,
            },
            columns: Axis {
                name: "amplitude_m".into(),
                label: "bogie frame bounce amplitude A [m]".into(),
                values: amplitudes_m,
            },
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.rows.values.len() * self.columns.values.len()
    }

    /// The CSV header line (without newline).
    pub fn header(&self) -> String {
        format!(
            "{},{},max_multiplier,growth_rate_per_s,stable",
            self.rows.name, self.columns.name
        )
    }
}

/// What the Floquet analysis found at one cell.
#[derive(Debug, Clone, PartialEq)]
pub enum CellValue {
    /// A periodic response.
    Periodic {
        /// Largest Floquet multiplier modulus.
        max_multiplier: f64,
        /// `ln(max_multiplier) / T` (1/s).
        growth_rate_per_s: f64,
    },
    /// The forced response escaped.
    Escapes {
        /// The failure, as text (empty when read back from a CSV).
        reason: String,
    },
}

impl CellValue {
    /// The largest multiplier modulus, for a periodic response.
    pub fn max_multiplier(&self) -> Option<f64> {
        match self {
            Self::Periodic { max_multiplier, .. } => Some(*max_multiplier),
            Self::Escapes { .. } => None,
        }
    }
}

/// The cells of one grid row.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartRow {
    /// Row index in the grid.
    pub index: usize,
    /// One value per column, in grid order.
    pub cells: Vec<CellValue>,
}

/// A part of the grid rows: shard `index` (1-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, from 1 to `count`.
    pub index: usize,
    /// N, at least 1.
    pub count: usize,
}

impl Shard {
    /// Parses `K/N`.
    ///
    /// # Errors
    /// [`CliError::BadInput`] unless `1 <= K <= N`.
    pub fn parse(s: &str) -> Result<Self, CliError> {
        let bad = || CliError::BadInput(format!("`--shard` `{s}`: expected K/N with 1 <= K <= N"));
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// True when grid row `r` (0-based) belongs to this shard.
    pub fn has_row(&self, r: usize) -> bool {
        r % self.count == self.index - 1
    }

    /// The file stem `chart.shard-K-of-N`.
    pub fn stem(&self) -> String {
        format!("chart.shard-{}-of-{}", self.index, self.count)
    }
}

/// Floquet settings as recorded in the metadata.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FloquetMeta {
    /// Minimum RK4 steps per period.
    pub steps_per_period: usize,
    /// Largest `h |lambda|`.
    pub max_h_lambda: f64,
    /// Periods integrated before shooting.
    pub transient_periods: usize,
    /// Newton iterations allowed.
    pub max_newton_iterations: usize,
    /// Shooting tolerance.
    pub tolerance: f64,
    /// Periods integrated from the guess before a retry.
    pub retry_transient_periods: usize,
}

impl From<&ChartOptions> for FloquetMeta {
    fn from(c: &ChartOptions) -> Self {
        let o = &c.floquet;
        Self {
            steps_per_period: o.steps_per_period,
            max_h_lambda: o.max_h_lambda,
            transient_periods: o.transient_periods,
            max_newton_iterations: o.max_newton_iterations,
            tolerance: o.tolerance,
            retry_transient_periods: c.retry_transient_periods,
        }
    }
}

/// What a chart (or a shard of it) was computed from: `chart.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChartMeta {
    /// [`FORMAT`].
    pub format: String,
    /// Model name.
    pub model: String,
    /// Preset name.
    pub preset: String,
    /// Resolved parameters, name -> SI value, a JSON object of numbers in
    /// declaration order; read them typed with [`ChartMeta::param_values`].
    /// This field becomes [`NamedValues`] at the next format version
    /// (`carbody-chart-2`).
    pub params: serde_json::Value,
    /// The excitation of a cell, in words.
    pub excitation: String,
    /// The grid.
    pub grid: Grid,
    /// Roll of the initial guess of each row's first analysis (rad).
    pub initial_roll_rad: f64,
    /// Floquet settings.
    pub floquet: FloquetMeta,
    /// The shard, or `None` for the whole chart.
    pub shard: Option<Shard>,
}

impl ChartMeta {
    /// The resolved parameters, typed: name -> SI value in their order.
    ///
    /// # Errors
    /// When `params` is not a JSON object of numbers (the error names the
    /// offending entry).
    pub fn param_values(&self) -> Result<NamedValues, serde_json::Error> {
        NamedValues::deserialize(&self.params)
    }
}

/// Settings of a chart's analyses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartOptions {
    /// Settings of each Floquet analysis.
    pub floquet: FloquetOptions,
    /// When no periodic orbit is found from the previous column's orbit,
    /// shooting starts again from the initial guess after this many
    /// periods of integration (default 40): where the followed branch
    /// ends at a fold, this finds the response that a run from rest
    /// settles on. 0 disables the retry.
    pub retry_transient_periods: usize,
}

impl Default for ChartOptions {
    fn default() -> Self {
        Self {
            floquet: FloquetOptions::default(),
            retry_transient_periods: 40,
        }
    }
}

impl ChartOptions {
    /// Sets [`Self::floquet`].
    #[must_use]
    pub fn floquet(mut self, options: FloquetOptions) -> Self {
        self.floquet = options;
        self
    }

    /// Sets [`Self::retry_transient_periods`].
    #[must_use]
    pub fn retry_transient_periods(mut self, n: usize) -> Self {
        self.retry_transient_periods = n;
        self
    }
}

/// The Floquet analyses of the grid rows `rows` (in the given order):
/// `case(row value, column value)` gives a cell's excitation and its
/// period (s). See the module docs for the warm starts and determinism.
/// `progress` advances by one per cell. The analyses are those of
/// [`floquet_grid_rows`] with the default RK4
/// ([`FloquetOptions::spectral_rk4`]) and, when
/// [`ChartOptions::retry_transient_periods`] is above the options'
/// [`FloquetOptions::transient_periods`], a retry with that transient.
///
/// # Errors
/// Those of [`floquet_grid_rows`]: the errors of the Floquet analyses
/// that do not mean an escaping response (of the first failing row in
/// `rows` order); [`AnalysisError::InvalidSetting`] for a row index
/// outside the grid or more than `MAX_CHART_CELLS` cells to compute.
#[allow(clippy::too_many_arguments)]
pub fn compute_rows<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    grid: &Grid,
    rows: &[usize],
    case: F,
    guess: &SVector<f64, NX>,
    options: &ChartOptions,
    progress: &ProgressBar,
) -> Result<Vec<ChartRow>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> (E, f64) + Sync,
{
    let fo = &options.floquet;
    let retry = fo.transient_periods(options.retry_transient_periods);
    let retry = (options.retry_transient_periods > fo.transient_periods).then_some(&retry);
    let computed = floquet_grid_rows(
        model,
        &grid.rows.values,
        &grid.columns.values,
        rows,
        case,
        guess,
        fo,
        &fo.spectral_rk4(),
        retry,
        &|| progress.inc(1),
    )?;
    Ok(chart_rows(rows, computed))
}

/// The rows `rows` of a chart from their cells' outcomes.
fn chart_rows(rows: &[usize], computed: Vec<Vec<GridOutcome>>) -> Vec<ChartRow> {
    rows.iter()
        .zip(computed)
        .map(|(&index, cells)| ChartRow {
            index,
            cells: cells
                .into_iter()
                .map(|cell| match cell {
                    GridOutcome::Periodic {
                        max_modulus,
                        growth_rate,
                    } => CellValue::Periodic {
                        max_multiplier: max_modulus,
                        growth_rate_per_s: growth_rate,
                    },
                    GridOutcome::Escapes { reason } => CellValue::Escapes { reason },
                })
                .collect(),
        })
        .collect()
}

/// The CSV text of `rows` (each with all its columns), header first.
pub fn csv_text(grid: &Grid, rows: &[ChartRow]) -> String {
    let mut s = grid.header();
    s.push('\n');
    for row in rows {
        let rv = grid.rows.values.get(row.index).copied().unwrap_or(f64::NAN);
        for (cv, cell) in grid.columns.values.iter().zip(&row.cells) {
            let _ = match cell {
                CellValue::Periodic {
                    max_multiplier,
                    growth_rate_per_s,
                } => writeln!(
                    s,
                    "{},{},{},{},{}",
                    Shortest(rv),
                    Shortest(*cv),
                    Shortest(*max_multiplier),
                    Shortest(*growth_rate_per_s),
                    *max_multiplier < 1.0
                ),
                CellValue::Escapes { .. } => {
                    writeln!(s, "{},{},,,false", Shortest(rv), Shortest(*cv))
                }
            };
        }
    }
    s
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    write_atomic(path, text.as_bytes())
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

/// The heat map of a whole chart.
pub fn heat_map(meta: &ChartMeta, rows: &[ChartRow]) -> HeatMap {
    let values: Vec<Option<f64>> = rows
        .iter()
        .flat_map(|r| r.cells.iter().map(CellValue::max_multiplier))
        .collect();
    HeatMap::new(
        format!(
            "{} (preset {}): largest |Floquet multiplier|",
            meta.model, meta.preset
        ),
        meta.grid.rows.label.clone(),
        meta.grid.columns.label.clone(),
        meta.grid.rows.values.clone(),
        meta.grid.columns.values.clone(),
        values,
    )
    .value_label("max |multiplier|")
    .contour(1.0, "|mu| = 1 (stability boundary)")
    .missing_label("no periodic response found")
}

/// Writes `chart.csv`, `chart.json` and the figures of a whole chart
/// (`rows` complete, in grid order) into `dir`; returns the paths.
///
/// # Errors
/// [`CliError::Failed`] when a file cannot be written or the figure
/// cannot be drawn.
pub fn write_chart(
    dir: &Path,
    meta: &ChartMeta,
    rows: &[ChartRow],
) -> Result<Vec<PathBuf>, CliError> {
    let meta = ChartMeta {
        shard: None,
        ..meta.clone()
    };
    let csv = dir.join("chart.csv");
    let json = dir.join("chart.json");
    let json_text = meta_text(&meta)?;
    // The figure first: it is what fails on the data (no cell with a
    // periodic response); a failed run leaves none of its files behind.
    let [svg, png] = heat_map(&meta, rows)
        .write(&dir.join("chart"))
        .map_err(|e| CliError::Failed(e.to_string()))?;
    let mut written = vec![svg, png];
    for (path, text) in [(csv, csv_text(&meta.grid, rows)), (json, json_text)] {
        if let Err(e) = write_file(&path, &text) {
            for f in &written {
                let _ = std::fs::remove_file(f);
            }
            return Err(e);
        }
        written.push(path);
    }
    // The order of the files as before: tables, then the figure.
    written.rotate_left(2);
    Ok(written)
}

/// The metadata as JSON text.
pub fn meta_text(meta: &ChartMeta) -> Result<String, CliError> {
    let v = serde_json::to_value(meta)
        .map_err(|e| CliError::Failed(format!("cannot format JSON: {e}")))?;
    json_text(&v)
}

#[derive(Debug, Args)]
pub struct ChartArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Excitation frequencies F0:F1:N [Hz] (the rows, 3-DOF): N values, both ends included.
    #[arg(long, value_name = "F0:F1:N", allow_hyphen_values = true)]
    frequency_hz: Option<String>,
    /// Amplitudes A0:A1:K of z0 = A cos(2 pi f t) [m] (the columns, 3-DOF,
    /// and of `--input` for other models, in its unit); for the 10-DOF one
    /// track amplitude A0 [m].
    #[arg(
        long,
        visible_alias = "amplitude",
        value_name = "A0:A1:K",
        allow_hyphen_values = true
    )]
    amplitude_m: String,
    /// Vehicle speeds V0:V1:N [km/h] (the rows, 10-DOF).
    #[arg(long, value_name = "V0:V1:N", allow_hyphen_values = true)]
    speed_kmh: Option<String>,
    /// Track wavelengths L0:L1:K [m] (the columns, 10-DOF).
    #[arg(long, value_name = "L0:L1:K", allow_hyphen_values = true)]
    wavelength_m: Option<String>,
    /// The input moved by A cos(2 pi f t) (models other than ten-dof;
    /// default: the first input); the amplitudes are in its unit.
    #[arg(long, value_name = "NAME")]
    input: Option<String>,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    output: PathBuf,
    /// Compute only shard K of N: the rows r (0-based) with r % N == K - 1.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Roll of the initial guess of each row's first analysis [rad].
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 1e-4,
        allow_hyphen_values = true
    )]
    initial_roll_rad: f64,
    /// Minimum RK4 steps per excitation period of the Floquet analyses (at most 200 000).
    #[arg(long, value_name = "N", default_value_t = 256)]
    steps_per_period: usize,
    /// Periods integrated from the initial guess before shooting again
    /// where no periodic orbit is found from the previous amplitude's; if
    /// that fails too, once more with twice the steps per period (0: no
    /// retry; at most 100 000).
    #[arg(long, value_name = "N", default_value_t = 40)]
    retry_transient_periods: usize,
    /// Worker threads (0: rayon's default, all cores or RAYON_NUM_THREADS), at most 1024.
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
}

/// The shard, options and thread pool of a chart command.
fn setup(a: &ChartArgs) -> Result<(Option<Shard>, ChartOptions, rayon::ThreadPool), CliError> {
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    if !a.initial_roll_rad.is_finite() {
        return Err(CliError::BadInput(
            "`--initial-roll-rad` must be finite".into(),
        ));
    }
    count_in(
        "--steps-per-period",
        a.steps_per_period,
        1,
        MAX_STEPS_PER_PERIOD,
    )?;
    count_in(
        "--retry-transient-periods",
        a.retry_transient_periods,
        0,
        MAX_TRANSIENT_PERIODS,
    )?;
    let options = ChartOptions::default()
        .floquet(FloquetOptions::default().steps_per_period(a.steps_per_period))
        .retry_transient_periods(a.retry_transient_periods);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(count_in("--threads", a.threads, 0, MAX_THREADS)?)
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
    Ok((shard, options, pool))
}

/// The frequency x amplitude grid of a harmonic chart.
fn harmonic_grid(a: &ChartArgs) -> Result<Grid, CliError> {
    if a.speed_kmh.is_some() || a.wavelength_m.is_some() {
        return Err(CliError::BadInput(
            "`--speed-kmh` and `--wavelength-m` are for `--model ten-dof`; this chart takes `--frequency-hz F0:F1:N`".into(),
        ));
    }
    let f = a
        .frequency_hz
        .as_deref()
        .ok_or_else(|| CliError::BadInput("the chart needs `--frequency-hz F0:F1:N`".into()))?;
    let freqs = parse_range(f, "--frequency-hz")?;
    each(&freqs, |f| positive("--frequency-hz", f))?;
    let amps = parse_range(&a.amplitude_m, "--amplitude-m")?;
    each(&amps, |x| non_negative("--amplitude-m", x))?;
    Ok(Grid::frequency_amplitude(freqs, amps))
}

/// `chart` for any registered model: frequency rows and amplitude
/// columns of `u = A cos(2 pi f t)` on `--input`.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    a: &ChartArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    let (shard, options, pool) = setup(a)?;
    let input = super::common::input_index::<M, NQ, NX, NU>(a.input.as_deref())?;
    let grid = harmonic_grid(a)?;
    model_core::parallel::install(&pool, || input_chart(b, input, a, grid, shard, &options))
}

pub fn run(a: &ChartArgs) -> Result<(), CliError> {
    let (shard, options, pool) = setup(a)?;
    match a.model.builtin()? {
        ModelName::ThreeDof => {
            if a.input.is_some() {
                return Err(CliError::BadInput(
                    "the 3-DOF has one input, z0; `--input` is for other models".into(),
                ));
            }
            let grid = harmonic_grid(a)?;
            let model = three_dof(&a.model)?;
            model_core::parallel::install(&pool, || {
                harmonic_chart(&model, a, grid, shard, &options)
            })
        }
        ModelName::TenDof => {
            let (Some(v), Some(l)) = (a.speed_kmh.as_deref(), a.wavelength_m.as_deref()) else {
                return Err(CliError::BadInput(
                    "the 10-DOF chart needs `--speed-kmh V0:V1:N` and `--wavelength-m L0:L1:K` (and one `--amplitude-m A`)".into(),
                ));
            };
            if a.frequency_hz.is_some() {
                return Err(CliError::BadInput(
                    "`--frequency-hz` is for the 3-DOF chart; the 10-DOF chart takes speeds and wavelengths".into(),
                ));
            }
            let speeds = parse_range(v, "--speed-kmh")?;
            each(&speeds, |x| positive("--speed-kmh", x))?;
            let lengths = parse_range(l, "--wavelength-m")?;
            each(&lengths, |x| positive("--wavelength-m", x))?;
            let amp = a.amplitude_m.trim().parse::<f64>().map_err(|_| {
                CliError::BadInput(format!(
                    "the 10-DOF chart takes one track amplitude, `--amplitude-m A`; found `{}`",
                    a.amplitude_m
                ))
            })?;
            let amp = positive("--amplitude-m", amp)?;
            let model = ten_dof(&a.model)?;
            model_core::parallel::install(&pool, || {
                track_chart(&model, a, speeds, lengths, amp, shard, &options)
            })
        }
    }
}

/// A speed x wavelength chart of the 10-DOF on a sine track of amplitude
/// `amplitude_m`: each cell's wheelset inputs lag by the wheelset
/// distances over the wavelength, with period `L / v`.
fn track_chart(
    model: &crate::models::TenDof,
    a: &ChartArgs,
    speeds_kmh: Vec<f64>,
    wavelengths_m: Vec<f64>,
    amplitude_m: f64,
    shard: Option<Shard>,
    options: &ChartOptions,
) -> Result<(), CliError> {
    let guess = rolled_equilibrium(model, a.initial_roll_rad)?;
    let grid = Grid {
        rows: Axis {
            name: "speed_kmh".into(),
            label: "vehicle speed v [km/h]".into(),
            values: speeds_kmh,
        },
        columns: Axis {
            name: "wavelength_m".into(),
            label: "track wavelength L [m]".into(),
            values: wavelengths_m,
        },
    };
    let distances = super::track::distances(model);
    // Validate every cell's track before the parallel work.
    for &v in &grid.rows.values {
        for &l in &grid.columns.values {
            SineTrack::new(model, v, TrackPitch::WavelengthM(l), false)?;
        }
    }
    let meta = ChartMeta {
        format: FORMAT.into(),
        model: "TenDof".into(),
        preset: a.model.preset.clone(),
        params: param_values(model)?.to_json_value(),
        excitation: format!(
            "z_tk = {amplitude_m} sin(2 pi v t / L - beta_k), beta_k = 2 pi d_k / L, d = {distances:?} m; v from the rows [km/h], L from the columns [m], period L / v"
        ),
        grid,
        initial_roll_rad: a.initial_roll_rad,
        floquet: FloquetMeta::from(options),
        shard,
    };
    // Every cell was validated above; the fallback is never used.
    let fallback = SineTrack::new(model, 1.0, TrackPitch::FrequencyHz(1.0), true)?;
    run_chart(model, &meta, &a.output, &guess, options, |v, l| {
        let shape = SineTrack::new(model, v, TrackPitch::WavelengthM(l), false).unwrap_or(fallback);
        (shape.at(amplitude_m), shape.period_s())
    })
    .map(drop)
}

/// A frequency x amplitude chart of a single-input model under
/// `u = A cos(2 pi f t)`.
fn harmonic_chart<M, const NQ: usize, const NX: usize>(
    model: &M,
    a: &ChartArgs,
    grid: Grid,
    shard: Option<Shard>,
    options: &ChartOptions,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, 1>,
{
    let request = HarmonicChart {
        preset: a.model.preset.clone(),
        grid,
        initial_roll_rad: a.initial_roll_rad,
        options: *options,
        shard,
    };
    harmonic_chart_into(model, &request, &a.output).map(drop)
}

/// A frequency x amplitude chart of a single-input model: what to compute.
#[derive(Debug, Clone)]
pub struct HarmonicChart {
    /// The preset's name (for `chart.json`).
    pub preset: String,
    /// Frequency rows (Hz) and amplitude columns (m).
    pub grid: Grid,
    /// Roll of the initial guess of each row's first analysis (rad).
    pub initial_roll_rad: f64,
    /// Settings of the analyses.
    pub options: ChartOptions,
    /// Only this shard, or the whole chart.
    pub shard: Option<Shard>,
}

/// Computes the chart of `request` for `model` under
/// `u = A cos(2 pi f t)`, writes its files into `dir` (see the module
/// docs), and returns the metadata and the rows.
///
/// # Errors
/// [`CliError::BadInput`] for an invalid grid or setting,
/// [`CliError::Failed`] when an analysis or a write fails.
pub fn harmonic_chart_into<M, const NQ: usize, const NX: usize>(
    model: &M,
    request: &HarmonicChart,
    dir: &Path,
) -> Result<(ChartMeta, Vec<ChartRow>), CliError>
where
    M: Model<NQ, NX, 1>,
{
    for &f in &request.grid.rows.values {
        positive("--frequency-hz", f)?;
    }
    for &x in &request.grid.columns.values {
        non_negative("--amplitude-m", x)?;
    }
    if !request.initial_roll_rad.is_finite() {
        return Err(CliError::BadInput(
            "`--initial-roll-rad` must be finite".into(),
        ));
    }
    let guess = rolled_equilibrium(model, request.initial_roll_rad)?;
    let input = M::INPUT_NAMES[0];
    let meta = ChartMeta {
        format: FORMAT.into(),
        model: M::NAME.into(),
        preset: request.preset.clone(),
        params: param_values(model)?.to_json_value(),
        excitation: format!(
            "{input} = A cos(2 pi f t), period 1 / f; f from the rows, A from the columns"
        ),
        grid: request.grid.clone(),
        initial_roll_rad: request.initial_roll_rad,
        floquet: FloquetMeta::from(&request.options),
        shard: request.shard,
    };
    let rows = run_chart(model, &meta, dir, &guess, &request.options, |f, amp| {
        (Harmonic::from_hz(amp, f), 1.0 / f)
    })?;
    Ok((meta, rows))
}

/// A frequency x amplitude chart of any model under `u = A cos(2 pi f t)`
/// on its input `input`.
fn input_chart<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    input: usize,
    a: &ChartArgs,
    grid: Grid,
    shard: Option<Shard>,
    options: &ChartOptions,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    let model = &b.model;
    let guess = rolled_equilibrium(model, a.initial_roll_rad)?;
    let meta = input_meta(
        M::NAME,
        &b.preset,
        param_values(model)?,
        M::INPUT_NAMES[input],
        grid,
        a,
        options,
        shard,
    );
    run_chart(model, &meta, &a.output, &guess, options, |f, amp| {
        (Harmonic::from_hz(amp, f).on_input::<NU>(input), 1.0 / f)
    })
    .map(drop)
}

fn run_chart<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    meta: &ChartMeta,
    dir: &Path,
    guess: &SVector<f64, NX>,
    options: &ChartOptions,
    case: F,
) -> Result<Vec<ChartRow>, CliError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> (E, f64) + Sync,
{
    let rows = shard_rows(meta);
    let cells = rows.len() * meta.grid.columns.values.len();
    let progress = cell_progress(cells);
    let computed = compute_rows(model, &meta.grid, &rows, case, guess, options, &progress);
    progress.finish_and_clear();
    report_chart(meta, dir, &rows, computed?)
}

/// The chart's meta of any model (`name`, with `preset`) under
/// `u = A cos(2 pi f t)` on the input `input`.
#[allow(clippy::too_many_arguments)]
fn input_meta(
    name: &str,
    preset: &str,
    params: crate::sway::NamedValues,
    input: &str,
    grid: Grid,
    a: &ChartArgs,
    options: &ChartOptions,
    shard: Option<Shard>,
) -> ChartMeta {
    ChartMeta {
        format: FORMAT.into(),
        model: name.into(),
        preset: preset.to_owned(),
        params: params.to_json_value(),
        excitation: format!(
            "{input} = A cos(2 pi f t), other inputs at rest, period 1 / f; f from the rows, A from the columns"
        ),
        grid,
        initial_roll_rad: a.initial_roll_rad,
        floquet: FloquetMeta::from(options),
        shard,
    }
}

/// The grid rows of `meta`'s shard (all rows without one).
fn shard_rows(meta: &ChartMeta) -> Vec<usize> {
    (0..meta.grid.rows.values.len())
        .filter(|r| meta.shard.map_or(true, |s| s.has_row(*r)))
        .collect()
}

/// The progress bar of `cells` cells on stderr.
fn cell_progress(cells: usize) -> ProgressBar {
    let progress = ProgressBar::with_draw_target(Some(cells as u64), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} cells, eta {eta}")
    {
        progress.set_style(style.progress_chars("=> "));
    }
    progress
}

/// The files and the report of a chart whose rows `rows` are `computed`.
fn report_chart(
    meta: &ChartMeta,
    dir: &Path,
    rows: &[usize],
    computed: Vec<ChartRow>,
) -> Result<Vec<ChartRow>, CliError> {
    let grid = &meta.grid;
    let cells = rows.len() * grid.columns.values.len();
    let (unstable, escaped) = computed
        .iter()
        .flat_map(|r| &r.cells)
        .fold((0, 0), |(u, e), c| match c {
            CellValue::Periodic { max_multiplier, .. } => {
                (u + usize::from(*max_multiplier >= 1.0), e)
            }
            CellValue::Escapes { .. } => (u, e + 1),
        });
    if let Some(reason) = computed
        .iter()
        .flat_map(|r| &r.cells)
        .find_map(|c| match c {
            CellValue::Escapes { reason } => Some(reason),
            CellValue::Periodic { .. } => None,
        })
    {
        eprintln!("note: no periodic response at {escaped} cells; first: {reason}");
    }
    let written = match meta.shard {
        Some(s) => {
            let csv = dir.join(format!("{}.csv", s.stem()));
            let json = dir.join(format!("{}.json", s.stem()));
            write_file(&csv, &csv_text(grid, &computed))?;
            write_file(&json, &meta_text(meta)?)?;
            vec![csv, json]
        }
        None => write_chart(dir, meta, &computed)?,
    };
    eprintln!(
        "{cells} cells ({} rows x {} columns{}): {unstable} unstable, {escaped} without a periodic response; wrote {}",
        rows.len(),
        grid.columns.values.len(),
        meta.shard
            .map(|s| format!(", shard {}/{}", s.index, s.count))
            .unwrap_or_default(),
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(computed)
}
