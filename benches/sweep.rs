//! A 3-DOF frequency sweep through the generated model and model-core's
//! RK4, against a hand-written RK4 loop over the hand-written Eq. 13, in
//! one run; and the generated sweep on two threads.
//!
//! `cargo bench --bench sweep`. The sweep: 200 excitation frequencies
//! from 0.5 to 2.5 Hz, `z0 = 4 mm cos(2 pi f t)`, 100 s each with 1 ms
//! RK4 steps (`2e7` steps, `8e7` right-hand sides per sweep), from rest
//! with a roll of `1e-4` rad; the result is the final state of every run.
//! Both paths do the same work per step: the excitation samples (value
//! and rate, one `sin_cos` each: three per step by hand, two in
//! model-core's loop, which reuses the sample at a step's end as the next
//! step's first, the same number), four right-hand sides, the RK4
//! combination, step times from the index, and a finiteness check of the
//! state.
//!
//! - `sweep/generated_1_thread`: `Rk4::integrate_final` of the
//!   `vehicle_model!` 3-DOF under a `Harmonic`, frequencies in sequence;
//! - `sweep/hand_written_1_thread`: the same loop written out over
//!   `[f64; 6]` with the hand-written Eq. 13 (`tests/suite/common/mod.rs`);
//! - `sweep/generated_2_threads`: the generated sweep with the
//!   frequencies shared by a rayon pool of two threads;
//! - `sweep/generated_recurrent_1_thread`: the generated sweep with the
//!   input evaluated by the rotation recurrence (`Recurrent(Harmonic)`,
//!   two rotations per step instead of three `sin_cos`), as
//!   `carbody simulate --frequency-hz 0.5:2.5:200` runs it (which also
//!   keeps every state's max and RMS over the last 20 %).
//!
//! The issue asks for generated within 1.10x of hand-written on one
//! thread and a speed-up of at least 1.8x on two threads; compare the
//! medians. Each iteration is a whole sweep (about a second), so the
//! sample size is 10.

#[path = "../tests/suite/common/mod.rs"]
mod hand;

use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

use carbody::model_core::integrate::Rk4;
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{Harmonic, Recurrent};
use carbody::models::{ThreeDof, ThreeDofParams};
use carbody::presets;
use criterion::{criterion_group, criterion_main, Criterion};
use rayon::prelude::*;

const FREQUENCIES: usize = 200;
const AMPLITUDE_M: f64 = 4e-3;
const DURATION_S: f64 = 100.0;
const DT_S: f64 = 1e-3;
const ROLL_RAD: f64 = 1e-4;

fn frequencies() -> Vec<f64> {
    (0..FREQUENCIES)
        .map(|i| 0.5 + 2.0 * i as f64 / (FREQUENCIES - 1) as f64)
        .collect()
}

fn start() -> [f64; 6] {
    [0.0, 0.0, ROLL_RAD, 0.0, 0.0, 0.0]
}

/// One run through the generated model and model-core.
fn generated_run(model: &ThreeDof, f: f64) -> [f64; 6] {
    let x0 = SVector::from(start());
    match Rk4::new(DT_S).integrate_final(
        model,
        &Harmonic::from_hz(AMPLITUDE_M, f),
        0.0,
        x0,
        DURATION_S,
    ) {
        Ok(end) => end.x.into(),
        Err(_) => [f64::NAN; 6],
    }
}

/// The generated run with the input by the rotation recurrence.
fn recurrent_run(model: &ThreeDof, f: f64) -> [f64; 6] {
    let x0 = SVector::from(start());
    match Rk4::new(DT_S).integrate_final(
        model,
        &Recurrent(Harmonic::from_hz(AMPLITUDE_M, f)),
        0.0,
        x0,
        DURATION_S,
    ) {
        Ok(end) => end.x.into(),
        Err(_) => [f64::NAN; 6],
    }
}

/// The same run written out by hand: the grid of `Rk4` (`t_i = i dt`,
/// the last point exactly `DURATION_S`), `z0 = A cos(w t)`,
/// `z0' = -A w sin(w t)`.
fn hand_run(p: &ThreeDofParams, f: f64) -> [f64; 6] {
    let omega = 2.0 * PI * f;
    let z0 = |t: f64| {
        let (s, c) = (omega * t).sin_cos();
        (AMPLITUDE_M * c, -AMPLITUDE_M * omega * s)
    };
    let n = ((DURATION_S / DT_S) - 1e-9).ceil() as usize;
    let mut x = start();
    let mut t = 0.0;
    let axpy = |x: &[f64; 6], k: &[f64; 6], h: f64| std::array::from_fn(|i| x[i] + h * k[i]);
    for i in 1..=n {
        let t_next = if i == n { DURATION_S } else { i as f64 * DT_S };
        let h = t_next - t;
        let half = 0.5 * h;
        let (u0, r0) = z0(t);
        let (um, rm) = z0(t + half);
        let (u1, r1) = z0(t + h);
        let k1 = hand::eq13_rhs(p, &x, u0, r0);
        let k2 = hand::eq13_rhs(p, &axpy(&x, &k1, half), um, rm);
        let k3 = hand::eq13_rhs(p, &axpy(&x, &k2, half), um, rm);
        let k4 = hand::eq13_rhs(p, &axpy(&x, &k3, h), u1, r1);
        for j in 0..6 {
            x[j] += (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * (h / 6.0);
        }
        t = t_next;
        if x.iter().any(|v| !v.is_finite()) {
            return [f64::NAN; 6];
        }
    }
    x
}

fn bench(c: &mut Criterion) {
    let model = match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let p = model.params;
    let fs = frequencies();
    // Same work, same answer.
    for &f in [fs[0], fs[FREQUENCIES / 2], fs[FREQUENCIES - 1]].iter() {
        let (a, b) = (generated_run(&model, f), hand_run(&p, f));
        for j in 0..6 {
            let scale = a[j].abs().max(b[j].abs()).max(1e-12);
            assert!(
                (a[j] - b[j]).abs() <= 1e-9 * scale,
                "f = {f}: component {j}: {} vs {}",
                a[j],
                b[j]
            );
        }
    }
    for &f in [fs[0], fs[FREQUENCIES / 2], fs[FREQUENCIES - 1]].iter() {
        let (a, b) = (generated_run(&model, f), recurrent_run(&model, f));
        for j in 0..6 {
            let scale = a[j].abs().max(1e-12);
            assert!(
                (a[j] - b[j]).abs() <= 1e-12 * scale,
                "f = {f}: component {j}"
            );
        }
    }
    let two = match rayon::ThreadPoolBuilder::new().num_threads(2).build() {
        Ok(pool) => pool,
        Err(e) => panic!("{e}"),
    };

    let mut g = c.benchmark_group("sweep");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(2));
    g.bench_function("generated_1_thread", |b| {
        b.iter(|| {
            fs.iter()
                .map(|&f| generated_run(black_box(&model), f))
                .collect::<Vec<_>>()
        })
    });
    g.bench_function("hand_written_1_thread", |b| {
        b.iter(|| {
            fs.iter()
                .map(|&f| hand_run(black_box(&p), f))
                .collect::<Vec<_>>()
        })
    });
    g.bench_function("generated_recurrent_1_thread", |b| {
        b.iter(|| {
            fs.iter()
                .map(|&f| recurrent_run(black_box(&model), f))
                .collect::<Vec<_>>()
        })
    });
    g.bench_function("generated_2_threads", |b| {
        b.iter(|| {
            two.install(|| {
                fs.par_iter()
                    .map(|&f| generated_run(black_box(&model), f))
                    .collect::<Vec<_>>()
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
