//! carbody's DOPRI5 against diffsol's Tsit45 on the 3-DOF sweep of this
//! crate (`src/lib.rs`): one criterion group per relative tolerance,
//! `wp_rtol_1e-6`, `wp_rtol_1e-8`, `wp_rtol_1e-10`, each with the two
//! functions `carbody_dopri5` and `diffsol_tsit45`; an iteration is the
//! whole sweep (5 runs of 100 s). Compare the medians within a group; the
//! accuracy of each point is printed by `cargo run --release` (the
//! report).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use work_precision::{model, sweep, Side, RTOLS};

fn bench(c: &mut Criterion) {
    let m = model();
    for &rtol in &RTOLS {
        let mut g = c.benchmark_group(format!("wp_rtol_{rtol:e}"));
        g.measurement_time(Duration::from_secs(5))
            .warm_up_time(Duration::from_secs(1));
        g.bench_function("carbody_dopri5", |b| {
            b.iter(|| sweep(black_box(&m), Side::Carbody, black_box(rtol)))
        });
        g.bench_function("diffsol_tsit45", |b| {
            b.iter(|| sweep(black_box(&m), Side::Diffsol, black_box(rtol)))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
