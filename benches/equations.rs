//! Generated 3-DOF equations against the hand-written Eq. 13, in one run.
//!
//! `cargo bench --bench equations`; compare the medians of
//! `three_dof_rhs/generated` with `three_dof_rhs/hand_written` (one
//! right-hand side of the tuned-`a` 3-DOF at a fixed state and input) and
//! of the two `three_dof_jacobian`s (the analytic Jacobian `d rhs/dx`).
//! The group names are unique across the benches, so criterion compares
//! each with its own baseline only.

#[path = "../tests/suite/common/mod.rs"]
mod common;

use std::hint::black_box;

use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{InputSample, Model};
use carbody::models::{ThreeDof, ThreeDofParams};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let p = ThreeDofParams {
        a: 4.13e6,
        ..ThreeDofParams::default()
    };
    let model = ThreeDof::new(p);
    let xs = [0.011, -0.02, 0.013, 0.2, -0.1, 0.05];
    let x = SVector::from(xs);
    let u = InputSample::new(SVector::from([0.004]), SVector::from([0.03]));

    let mut g = c.benchmark_group("three_dof_rhs");
    g.bench_function("generated", |b| {
        b.iter(|| black_box(&model).rhs(black_box(&x), black_box(&u)))
    });
    g.bench_function("hand_written", |b| {
        b.iter(|| {
            common::eq13_rhs(
                black_box(&p),
                black_box(&xs),
                black_box(0.004),
                black_box(0.03),
            )
        })
    });
    g.finish();

    let mut g = c.benchmark_group("three_dof_jacobian");
    g.bench_function("generated", |b| {
        b.iter(|| black_box(&model).jacobian(black_box(&x), black_box(&u)))
    });
    g.bench_function("hand_written", |b| {
        b.iter(|| common::eq13_jacobian(black_box(&p), black_box(&xs), black_box(0.004)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
