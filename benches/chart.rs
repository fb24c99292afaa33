//! A 100 x 100 stability chart (frequency x amplitude) of the 3-DOF
//! `tuned` preset, on 1 and on 2 worker threads, in one run.
//!
//! `cargo bench --bench chart`; compare the medians of
//! `chart_100x100/threads/1` and `chart_100x100/threads/2`.
//!
//! The grid is 0.9..1.15 Hz by 0..0.02 m around the principal
//! bounce-sway tongue, as `carbody chart --preset tuned --frequency-hz
//! 0.9:1.15:100 --amplitude-m 0:0.02:100` computes it (without writing
//! files), but each Floquet analysis uses 64 RK4 steps per excitation
//! period instead of the command's default 256, and criterion takes 10
//! samples (`sample_size(10)`): at 256 steps one chart takes several
//! seconds per iteration on one thread. The work per cell scales with
//! the step count, so the 1 : 2 thread ratio is the same.
//! Before timing, the bench checks that both thread counts give the same
//! chart.

use std::hint::black_box;
use std::time::Duration;

use carbody::cli::chart::{compute_rows, ChartOptions, ChartRow, Grid};
use carbody::model_core::analysis::FloquetOptions;
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::Harmonic;
use carbody::models::ThreeDof;
use carbody::presets;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use indicatif::ProgressBar;

fn range(a: f64, b: f64, n: usize) -> Vec<f64> {
    let m = (n - 1) as f64;
    (0..n)
        .map(|i| (a * (m - i as f64) + b * i as f64) / m)
        .collect()
}

fn chart(model: &ThreeDof, grid: &Grid, options: &ChartOptions) -> Vec<ChartRow> {
    let rows: Vec<usize> = (0..grid.rows.values.len()).collect();
    let mut guess = SVector::<f64, 6>::zeros();
    guess[2] = 1e-4;
    let result = compute_rows(
        model,
        grid,
        &rows,
        |f, a| (Harmonic::from_hz(a, f), 1.0 / f),
        &guess,
        options,
        &ProgressBar::hidden(),
    );
    match result {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    }
}

fn bench(c: &mut Criterion) {
    let model = match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let grid = Grid::frequency_amplitude(range(0.9, 1.15, 100), range(0.0, 0.02, 100));
    let options = ChartOptions::default().floquet(FloquetOptions::default().steps_per_period(64));
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, 2]
        .into_iter()
        .map(
            |n| match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
                Ok(p) => (n, p),
                Err(e) => panic!("{e}"),
            },
        )
        .collect();
    let charts: Vec<Vec<ChartRow>> = pools
        .iter()
        .map(|(_, p)| p.install(|| chart(&model, &grid, &options)))
        .collect();
    assert!(
        charts.windows(2).all(|w| w[0] == w[1]),
        "the chart depends on the thread count"
    );

    let mut g = c.benchmark_group("chart_100x100");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    for (n, pool) in &pools {
        g.bench_with_input(BenchmarkId::new("threads", n), n, |b, _| {
            b.iter(|| pool.install(|| black_box(chart(&model, &grid, &options))))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
