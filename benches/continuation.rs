//! The frequency response of the tuned 3-DOF at 8 mm over 0.98-1.06 Hz
//! by continuation, against an RK4 up/down sweep of the same range, in
//! one run, both on one thread.
//!
//! `cargo bench --bench continuation`.
//!
//! - `continuation/frequency_response_8mm`: the forced (period-T) branch
//!   from 0.98 to 1.06 Hz with its bifurcations located (the two period
//!   doublings at the edges of the 2:1 tongue), then the switch at each
//!   period doubling onto the swaying (period-2T) branch, followed until
//!   it leaves the range: every branch, stable and unstable, with the
//!   Floquet multipliers and the orbit measures of every point.
//! - `continuation/rk4_sweep_8mm`: `carbody::sway::sweep` up and down over
//!   9 equally spaced frequencies of the same range with the CLI's default
//!   settings (2 ms RK4, at least 100 s and at most 1500 s per point, each
//!   point from the last state), which finds only the stable branches.
//!
//! Each iteration is a whole response (about a second), so the sample
//! size is 10.

use std::hint::black_box;
use std::time::Duration;

use carbody::model_core::analysis::{
    continue_orbits, switch_at_period_doubling, BifurcationKind, ContinuationOptions, Forcing,
    Parameter, SwayKind, SweepDirection,
};
use carbody::model_core::Harmonic;
use carbody::presets;
use carbody::sway::{rolled_equilibrium, sweep, SweepOver, SweepSettings};
use criterion::{criterion_group, criterion_main, Criterion};

const AMPLITUDE_M: f64 = 0.008;
const FROM_HZ: f64 = 0.98;
const TO_HZ: f64 = 1.06;
const SWEEP_POINTS: usize = 9;

fn harmonic(frequency_hz: f64, amplitude: f64) -> Harmonic {
    Harmonic::from_hz(amplitude, frequency_hz)
}

/// The number of points of all branches and the period doublings found.
fn continuation(model: &carbody::models::ThreeDof) -> (usize, usize) {
    let options = ContinuationOptions::default();
    let guess = match rolled_equilibrium(model, 1e-4) {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    };
    let branch = match continue_orbits(
        model,
        harmonic,
        Forcing::new(FROM_HZ, AMPLITUDE_M),
        &Parameter::Frequency,
        FROM_HZ,
        TO_HZ,
        &guess,
        &options,
    ) {
        Ok(b) => b,
        Err(e) => panic!("{e}"),
    };
    let mut points = branch.points.len();
    let mut pds = 0;
    for pd in branch.of_kind(BifurcationKind::PeriodDoubling) {
        pds += 1;
        match switch_at_period_doubling(model, harmonic, &branch, pd, &options) {
            Ok(s) => points += s.points.len(),
            Err(e) => panic!("{e}"),
        }
    }
    (points, pds)
}

fn rk4_sweep(model: &carbody::models::ThreeDof) -> usize {
    let values: Vec<f64> = (0..SWEEP_POINTS)
        .map(|i| FROM_HZ + (TO_HZ - FROM_HZ) * i as f64 / (SWEEP_POINTS - 1) as f64)
        .collect();
    match sweep(
        model,
        SweepOver::Frequency,
        &values,
        AMPLITUDE_M,
        &[SweepDirection::Up, SweepDirection::Down],
        SwayKind::LowerCentre,
        &SweepSettings::default(),
        &|| {},
    ) {
        Ok(rows) => rows.len(),
        Err(e) => panic!("{e}"),
    }
}

fn bench(c: &mut Criterion) {
    let model = match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let (points, pds) = continuation(&model);
    assert_eq!(pds, 2, "the 8 mm response has two period doublings");
    assert!(points > 0);
    let one = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => pool,
        Err(e) => panic!("{e}"),
    };
    let mut g = c.benchmark_group("continuation");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("frequency_response_8mm", |b| {
        b.iter(|| one.install(|| continuation(black_box(&model))))
    });
    g.bench_function("rk4_sweep_8mm", |b| {
        b.iter(|| one.install(|| rk4_sweep(black_box(&model))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
