//! carbody's DOPRI5 against diffsol's Tsit45 (nalgebra backend) on the
//! 3-DOF sweep of this crate (`src/lib.rs`), in one criterion run: one
//! group per relative tolerance of carbody, `wp_rtol_1e-6`,
//! `wp_rtol_1e-8`, `wp_rtol_1e-10`, each with
//!
//! - `carbody_dopri5`: carbody at that rtol;
//! - `diffsol_tsit45`: diffsol at the same rtol (a smaller error: Tsit45
//!   lands at about half of DOPRI5's error at equal tolerances);
//! - `diffsol_tsit45_equal_error`: diffsol at the rtol whose sweep error
//!   equals carbody's within 1 % (found by bisection before timing and
//!   printed with both errors), the comparison at equal accuracy.
//!
//! An iteration is the whole sweep (5 runs of 100 s). Compare the
//! medians within a group (`estimates.json`, `median`).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use work_precision::{
    matched_rtol, model, references, sweep, sweep_error, Side, ATOL_PER_RTOL, RTOLS,
};

fn bench(c: &mut Criterion) {
    let m = model();
    let refs = references(&m);
    for &rtol in &RTOLS {
        let e_carbody = sweep_error(&sweep(&m, Side::Carbody, rtol), &refs);
        let (rtol_peer, e_peer) =
            matched_rtol(&m, &refs, Side::Diffsol, e_carbody, 0.3 * rtol, 30.0 * rtol);
        println!(
            "rtol {rtol:e} (atol {ATOL_PER_RTOL:e} rtol): carbody error {e_carbody:.3e}; \
             diffsol at rtol {rtol_peer:.4e}: error {e_peer:.3e}"
        );
        let mut g = c.benchmark_group(format!("wp_rtol_{rtol:e}"));
        g.measurement_time(Duration::from_secs(5))
            .warm_up_time(Duration::from_secs(1));
        g.bench_function("carbody_dopri5", |b| {
            b.iter(|| sweep(black_box(&m), Side::Carbody, black_box(rtol)))
        });
        g.bench_function("diffsol_tsit45", |b| {
            b.iter(|| sweep(black_box(&m), Side::Diffsol, black_box(rtol)))
        });
        g.bench_function("diffsol_tsit45_equal_error", |b| {
            b.iter(|| sweep(black_box(&m), Side::Diffsol, black_box(rtol_peer)))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
