//! The adaptive integrators of model-core on the models they serve: DOPRI5
//! on the 3-DOF `tuned` preset, RODAS4 on the thermodynamic air spring.
//!
//! `cargo bench --bench adaptive`; compare the medians before and after a
//! change of the integrators.
//!
//! - `dopri5/final`: `Dopri5::integrate_final` at `rtol = 1e-8`,
//!   `atol = 1e-10`, 10 excitation frequencies from 0.8 to 1.3 Hz,
//!   `z0 = 4 mm cos(2 pi f t)`, 50 s each from rest with a roll of
//!   `1e-4` rad (no dense output);
//! - `dopri5/grid`: the same runs through `Dopri5::integrate` with a 10 ms
//!   output grid (dense output on every accepted step);
//! - `rodas4/air_spring`: `Rodas4Stepper::advance_to` over 5 periods of a
//!   10 mm, 1 Hz deflection of the default air spring from its static
//!   state, with the tolerances of the dynamic stiffness (`rtol = 1e-8`,
//!   `atol = 1e-10`).
//!
//! Before timing, the bench checks that every run reaches its end.

use std::hint::black_box;
use std::time::Duration;

use carbody::model_core::airspring::AirSpring;
use carbody::model_core::integrate::{Dopri5, DopriOutput, Outcome, Rodas4};
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::Harmonic;
use carbody::models::ThreeDof;
use carbody::presets;
use criterion::{criterion_group, criterion_main, Criterion};

const FREQUENCIES: usize = 10;
const AMPLITUDE_M: f64 = 4e-3;
const DURATION_S: f64 = 50.0;
const ROLL_RAD: f64 = 1e-4;
const GRID_S: f64 = 1e-2;

const SPRING_AMPLITUDE_M: f64 = 1e-2;
const SPRING_HZ: f64 = 1.0;
const SPRING_PERIODS: f64 = 5.0;

fn frequencies() -> Vec<f64> {
    (0..FREQUENCIES)
        .map(|i| 0.8 + 0.5 * i as f64 / (FREQUENCIES - 1) as f64)
        .collect()
}

fn start() -> SVector<f64, 6> {
    SVector::from([0.0, 0.0, ROLL_RAD, 0.0, 0.0, 0.0])
}

fn dopri5() -> Dopri5 {
    Dopri5::default().with_rtol(1e-8).with_atol(1e-10)
}

/// The final states of the `integrate_final` runs.
fn dopri5_final(model: &ThreeDof, fs: &[f64]) -> Vec<SVector<f64, 6>> {
    let dp = dopri5();
    fs.iter()
        .map(|&f| {
            let exc = Harmonic::from_hz(AMPLITUDE_M, f);
            match dp.integrate_final(model, &exc, 0.0, start(), DURATION_S) {
                Ok(end) if end.outcome == Outcome::Reached => end.x,
                Ok(_) => panic!("f = {f}: step limit"),
                Err(e) => panic!("f = {f}: {e}"),
            }
        })
        .collect()
}

/// The number of grid samples of the `integrate` runs.
fn dopri5_grid(model: &ThreeDof, fs: &[f64]) -> usize {
    let dp = dopri5().with_output(DopriOutput::Grid { dt: GRID_S });
    fs.iter()
        .map(|&f| {
            let exc = Harmonic::from_hz(AMPLITUDE_M, f);
            match dp.integrate(model, &exc, 0.0, start(), DURATION_S) {
                Ok(tr) if tr.outcome == Outcome::Reached => tr.len(),
                Ok(_) => panic!("f = {f}: step limit"),
                Err(e) => panic!("f = {f}: {e}"),
            }
        })
        .sum()
}

/// The state of the air spring after the deflection periods.
fn rodas4_spring(spring: &AirSpring) -> SVector<f64, 4> {
    let exc = Harmonic::from_hz(SPRING_AMPLITUDE_M, SPRING_HZ);
    let method = Rodas4::default()
        .with_rtol(1e-8)
        .with_atol(1e-10)
        .with_max_steps(1_000_000);
    let mut stepper = match method.stepper(spring, &exc, 0.0, spring.static_state()) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    match stepper.advance_to(SPRING_PERIODS / SPRING_HZ) {
        Ok(Outcome::Reached) => *stepper.x(),
        Ok(_) => panic!("air spring: step limit"),
        Err(e) => panic!("air spring: {e}"),
    }
}

fn bench(c: &mut Criterion) {
    let model = match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let spring = AirSpring::default();
    let fs = frequencies();
    // Every run reaches its end (the helpers panic otherwise).
    dopri5_final(&model, &fs);
    dopri5_grid(&model, &fs);
    rodas4_spring(&spring);

    let mut g = c.benchmark_group("dopri5");
    g.measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(2));
    g.bench_function("final", |b| {
        b.iter(|| dopri5_final(black_box(&model), black_box(&fs)))
    });
    g.bench_function("grid", |b| {
        b.iter(|| dopri5_grid(black_box(&model), black_box(&fs)))
    });
    g.finish();

    let mut g = c.benchmark_group("rodas4");
    g.measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(2));
    g.bench_function("air_spring", |b| {
        b.iter(|| rodas4_spring(black_box(&spring)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
