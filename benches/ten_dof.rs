//! Generated 10-DOF equations against the hand-written resolved Eqs.
//! 42-57, in one run.
//!
//! `cargo bench --bench ten_dof`; compare the medians of `rhs/generated`
//! with `rhs/hand_written` and of the `jacobian`s. The hand-written
//! Jacobian is analytic (each equation's forces replaced by their
//! gradients); `jacobian/hand_written_fd` is central finite differences
//! of the hand-written rhs (40 rhs evaluations), for scale.

#[path = "../tests/common/ten_dof.rs"]
mod hand;

use std::hint::black_box;

use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{InputSample, Model};
use carbody::models::{TenDof, TenDofParams};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let p = TenDofParams {
        a: 4.13e6,
        ..TenDofParams::default()
    };
    let model = TenDof::new(p);
    let xs: [f64; hand::NX] = std::array::from_fn(|i| 0.01 * (1.0 + i as f64).sin());
    let x = SVector::from(xs);
    let (u, ud) = ([0.004, -0.002, 0.003, 0.001], [0.03, 0.01, -0.02, 0.04]);
    let us = InputSample::new(SVector::from(u), SVector::from(ud));

    let mut g = c.benchmark_group("rhs");
    g.bench_function("generated", |b| {
        b.iter(|| black_box(&model).rhs(black_box(&x), black_box(&us)))
    });
    g.bench_function("hand_written", |b| {
        b.iter(|| hand::ten_dof_rhs(black_box(&p), black_box(&xs), black_box(&u), black_box(&ud)))
    });
    g.finish();

    let mut g = c.benchmark_group("jacobian");
    g.bench_function("generated", |b| {
        b.iter(|| black_box(&model).jacobian(black_box(&x), black_box(&us)))
    });
    g.bench_function("hand_written", |b| {
        b.iter(|| hand::ten_dof_jacobian(black_box(&p), black_box(&xs)))
    });
    g.bench_function("hand_written_fd", |b| {
        b.iter(|| {
            hand::ten_dof_jacobian_fd(black_box(&p), black_box(&xs), black_box(&u), black_box(&ud))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
