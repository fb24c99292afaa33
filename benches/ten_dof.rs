//! Generated 10-DOF equations against the hand-written resolved Eqs.
//! 42-57, in one run.
//!
//! `cargo bench --bench ten_dof`; compare the medians of
//! `ten_dof_rhs/generated` with `ten_dof_rhs/hand_written` and of the
//! `ten_dof_jacobian`s. The hand-written Jacobian is analytic (each
//! equation's forces replaced by their gradients);
//! `ten_dof_jacobian/hand_written_fd` is central finite differences of the
//! hand-written rhs (40 rhs evaluations), for scale. (The group names
//! differ from the 3-DOF's of `benches/equations.rs`, so criterion never
//! compares one model's timings with the other's baseline.)
//!
//! `ten_dof_track_sweep/*` integrates the vehicle on a sine track at 20 speeds
//! (150-300 km/h, 30 m wavelength, 10 mm, the wheelset lags of the
//! paper's geometry), 20 s each with 1 ms RK4 steps (`4e5` steps):
//! `generated` through model-core's `Rk4::integrate_final` under a
//! `PhasedHarmonic`, `hand_written` the same grid and arithmetic written
//! out over `[f64; 20]` with the hand-written equations,
//! `generated_recurrent` the generated run with the track input evaluated
//! by the rotation recurrence (`Recurrent`, as `carbody simulate` runs
//! it). Inside an
//! integrator's loop the parameter-only parts of the generated equations
//! are computed once, which the single-call `rhs` bench cannot show.

#[path = "../tests/suite/common/ten_dof.rs"]
mod hand;

use std::hint::black_box;
use std::time::Duration;

use carbody::model_core::integrate::Rk4;
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{InputSample, Model, PhasedHarmonic, Recurrent};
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

    let mut g = c.benchmark_group("ten_dof_rhs");
    g.bench_function("generated", |b| {
        b.iter(|| black_box(&model).rhs(black_box(&x), black_box(&us)))
    });
    g.bench_function("hand_written", |b| {
        b.iter(|| hand::ten_dof_rhs(black_box(&p), black_box(&xs), black_box(&u), black_box(&ud)))
    });
    g.finish();

    let mut g = c.benchmark_group("ten_dof_jacobian");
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

const SPEEDS: usize = 20;
const WAVELENGTH_M: f64 = 30.0;
const AMPLITUDE_M: f64 = 0.01;
const DURATION_S: f64 = 20.0;
const DT_S: f64 = 1e-3;

/// The excitation at speed `v` (m/s): `u_k = A cos(w t - beta_k)` with
/// the lags of wheelsets 2 l_b, 2 l_c, 2 (l_b + l_c) behind the first.
fn track(p: &TenDofParams, v: f64) -> PhasedHarmonic<4> {
    let omega = 2.0 * std::f64::consts::PI * v / WAVELENGTH_M;
    let d = [0.0, 2.0 * p.l_b, 2.0 * p.l_c, 2.0 * (p.l_b + p.l_c)];
    PhasedHarmonic {
        amplitude: [AMPLITUDE_M; 4],
        omega,
        phase: d.map(|dk| -omega * dk / v),
    }
}

fn speeds() -> Vec<f64> {
    (0..SPEEDS)
        .map(|i| (150.0 + 150.0 * i as f64 / (SPEEDS - 1) as f64) / 3.6)
        .collect()
}

fn start() -> [f64; hand::NX] {
    let mut x = [0.0; hand::NX];
    x[9] = 1e-4;
    x
}

fn generated_run(model: &TenDof, v: f64) -> [f64; hand::NX] {
    let e = track(&model.params, v);
    match Rk4::new(DT_S).integrate_final(model, &e, 0.0, SVector::from(start()), DURATION_S) {
        Ok(end) => end.x.into(),
        Err(_) => [f64::NAN; hand::NX],
    }
}

/// The generated run with the track input by the rotation recurrence.
fn recurrent_run(model: &TenDof, v: f64) -> [f64; hand::NX] {
    let e = Recurrent(track(&model.params, v));
    match Rk4::new(DT_S).integrate_final(model, &e, 0.0, SVector::from(start()), DURATION_S) {
        Ok(end) => end.x.into(),
        Err(_) => [f64::NAN; hand::NX],
    }
}

/// The same run written out: `Rk4`'s grid, `PhasedHarmonic`'s samples.
fn hand_run(p: &TenDofParams, v: f64) -> [f64; hand::NX] {
    let e = track(p, v);
    let sample = |t: f64| {
        let mut u = [0.0; 4];
        let mut ud = [0.0; 4];
        for k in 0..4 {
            let (s, c) = (e.omega * t + e.phase[k]).sin_cos();
            u[k] = e.amplitude[k] * c;
            ud[k] = -e.amplitude[k] * e.omega * s;
        }
        (u, ud)
    };
    let n = ((DURATION_S / DT_S) - 1e-9).ceil() as usize;
    let mut x = start();
    let mut t = 0.0;
    let axpy =
        |x: &[f64; hand::NX], k: &[f64; hand::NX], h: f64| std::array::from_fn(|i| x[i] + h * k[i]);
    for i in 1..=n {
        let t_next = if i == n { DURATION_S } else { i as f64 * DT_S };
        let h = t_next - t;
        let half = 0.5 * h;
        let (u0, r0) = sample(t);
        let (um, rm) = sample(t + half);
        let (u1, r1) = sample(t + h);
        let k1 = hand::ten_dof_rhs(p, &x, &u0, &r0);
        let k2 = hand::ten_dof_rhs(p, &axpy(&x, &k1, half), &um, &rm);
        let k3 = hand::ten_dof_rhs(p, &axpy(&x, &k2, half), &um, &rm);
        let k4 = hand::ten_dof_rhs(p, &axpy(&x, &k3, h), &u1, &r1);
        for j in 0..hand::NX {
            x[j] += (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * (h / 6.0);
        }
        t = t_next;
        if x.iter().any(|v| !v.is_finite()) {
            return [f64::NAN; hand::NX];
        }
    }
    x
}

fn sweep(c: &mut Criterion) {
    let p = TenDofParams {
        a: 4.13e6,
        ..TenDofParams::default()
    };
    let model = TenDof::new(p);
    let vs = speeds();
    // Same work, same answer (to rounding: the two sum the forces in
    // different orders).
    for &v in [vs[0], vs[SPEEDS - 1]].iter() {
        let (a, b) = (generated_run(&model, v), hand_run(&p, v));
        let scale = a.iter().chain(&b).fold(0.0f64, |m, x| m.max(x.abs()));
        for j in 0..hand::NX {
            assert!(
                (a[j] - b[j]).abs() <= 1e-9 * scale,
                "v = {v}: component {j}: {} vs {}",
                a[j],
                b[j]
            );
        }
    }
    for &v in [vs[0], vs[SPEEDS - 1]].iter() {
        let (a, b) = (generated_run(&model, v), recurrent_run(&model, v));
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for j in 0..hand::NX {
            assert!(
                (a[j] - b[j]).abs() <= 1e-12 * scale,
                "v = {v}: component {j}"
            );
        }
    }
    let mut g = c.benchmark_group("ten_dof_track_sweep");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("generated", |b| {
        b.iter(|| {
            vs.iter()
                .map(|&v| generated_run(black_box(&model), v))
                .collect::<Vec<_>>()
        })
    });
    g.bench_function("hand_written", |b| {
        b.iter(|| {
            vs.iter()
                .map(|&v| hand_run(black_box(&p), v))
                .collect::<Vec<_>>()
        })
    });
    g.bench_function("generated_recurrent", |b| {
        b.iter(|| {
            vs.iter()
                .map(|&v| recurrent_run(black_box(&model), v))
                .collect::<Vec<_>>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench, sweep);
criterion_main!(benches);
