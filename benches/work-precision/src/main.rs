//! The work-precision report (see README.md beside Cargo.toml).
//!
//! ```text
//! work-precision [report] [--rounds N]   accuracy, steps and alternating timings (default 11 rounds)
//! work-precision time SIDE [--repeat N]  N sweeps at each rtol of the comparison by one side
//!                                        (carbody | diffsol | diffsol-faer), for alternating
//!                                        whole-process runs
//! ```

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use carbody::models::ThreeDof;
use work_precision::{
    error, median, model, reference_with_dt, references, sweep, sweep_error, time_at_error,
    Reference, Run, Side, ATOL_PER_RTOL, CURVE_RTOLS, FREQUENCIES_HZ, REFERENCE_DT_S, RTOLS, SIDES,
};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        None | Some("report") => count_flag(&args, "--rounds", 11).map(report),
        Some("time") => {
            let side = match args.get(1).map(String::as_str) {
                Some("carbody") => Ok(Side::Carbody),
                Some("diffsol") => Ok(Side::Diffsol),
                Some("diffsol-faer") => Ok(Side::DiffsolFaer),
                _ => Err("time: expected `carbody`, `diffsol` or `diffsol-faer`".to_string()),
            };
            side.and_then(|s| count_flag(&args, "--repeat", 20).map(|n| time(s, n)))
        }
        Some(other) => Err(format!("unknown command `{other}`; valid: report, time")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The positive count after `flag`, or `default` when the flag is absent.
fn count_flag(args: &[String], flag: &str, default: usize) -> Result<usize, String> {
    match args.iter().position(|a| a == flag) {
        None => Ok(default),
        Some(i) => match args.get(i + 1).map(|v| v.parse::<usize>()) {
            Some(Ok(n)) if n > 0 => Ok(n),
            _ => Err(format!("{flag} takes a positive integer")),
        },
    }
}

/// The 1, 5 and 15 minute load averages, when the system tells them.
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "unknown".to_string())
}

/// Wall time (s) of one whole sweep by `side` at `rtol`.
fn timed_sweep(model: &ThreeDof, side: Side, rtol: f64) -> f64 {
    let start = Instant::now();
    black_box(sweep(black_box(model), side, rtol));
    start.elapsed().as_secs_f64()
}

fn time(side: Side, repeat: usize) {
    let m = model();
    for &rtol in &RTOLS {
        let start = Instant::now();
        for _ in 0..repeat {
            black_box(sweep(black_box(&m), side, rtol));
        }
        let s = start.elapsed().as_secs_f64();
        println!(
            "{} rtol={rtol:e} repeat={repeat} seconds={s:.6}",
            side.name()
        );
    }
}

/// The accuracy and work of one side at one rtol.
#[derive(Debug, Clone, Copy)]
struct Accuracy {
    error: f64,
    steps: usize,
    rejected: usize,
    rhs_evals: usize,
}

fn accuracy(runs: &[Run], refs: &[Reference]) -> Accuracy {
    Accuracy {
        error: sweep_error(runs, refs),
        steps: runs.iter().map(|r| r.steps).sum(),
        rejected: runs.iter().map(|r| r.rejected).sum(),
        rhs_evals: runs.iter().map(|r| r.rhs_evals).sum(),
    }
}

/// The index of `rtol` in [`CURVE_RTOLS`].
fn curve_index(rtol: f64) -> usize {
    match CURVE_RTOLS.iter().position(|&r| r == rtol) {
        Some(k) => k,
        None => panic!("rtol {rtol:e} is not on the curves"),
    }
}

fn report(rounds: usize) {
    println!("load at start: {}", load());
    let m = model();
    let f_list: Vec<String> = FREQUENCIES_HZ.iter().map(|f| f.to_string()).collect();
    println!(
        "problem: tuned 3-DOF, 4 mm at {} Hz, 100 s each from rest with theta_c = 1e-4 rad",
        f_list.join(", ")
    );

    // The reference and its own error (Richardson: RK4 at 2 dt differs
    // from RK4 at dt by about 15 times the error at dt).
    let refs = references(&m);
    let ref_error = refs
        .iter()
        .map(|r| {
            error(
                &reference_with_dt(&m, r.frequency_hz, 2.0 * REFERENCE_DT_S).x,
                r,
            ) / 15.0
        })
        .fold(0.0, f64::max);
    println!(
        "reference: RK4 at {REFERENCE_DT_S:e} s; its own error estimated as \
         |RK4(2 dt) - RK4(dt)| / 15 in the same norm: {ref_error:.2e}"
    );
    for r in &refs {
        println!(
            "  {} Hz scales: z_c {:.3e} m, y_c {:.3e} m, theta_c {:.3e} rad, \
             rates {:.3e} m/s, {:.3e} m/s, {:.3e} rad/s",
            r.frequency_hz, r.scale[0], r.scale[1], r.scale[2], r.scale[3], r.scale[4], r.scale[5]
        );
    }

    println!(
        "\naccuracy (atol = {ATOL_PER_RTOL:e} rtol; error = max over runs and components \
         of |x - ref| / scale; work summed over the 5 runs):"
    );
    println!("| solver | rtol | error | steps | rejected | rhs evals |");
    println!("| --- | --- | --- | --- | --- | --- |");
    let mut acc = vec![Vec::new(); SIDES.len()];
    for &rtol in &CURVE_RTOLS {
        for (s, &side) in SIDES.iter().enumerate() {
            let a = accuracy(&sweep(&m, side, rtol), &refs);
            println!(
                "| {} | {rtol:e} | {:.2e} | {} | {} | {} |",
                side.name(),
                a.error,
                a.steps,
                a.rejected,
                a.rhs_evals
            );
            acc[s].push(a);
        }
    }

    // Alternating timings: in each round every (rtol, side) sweep once,
    // the order of the sides rotating from round to round.
    for &side in &SIDES {
        for &rtol in &CURVE_RTOLS {
            timed_sweep(&m, side, rtol);
        }
    }
    // times[side][rtol][round]
    let mut times = vec![vec![Vec::new(); CURVE_RTOLS.len()]; SIDES.len()];
    for round in 0..rounds {
        for (k, &rtol) in CURVE_RTOLS.iter().enumerate() {
            for i in 0..SIDES.len() {
                let s = (i + round) % SIDES.len();
                times[s][k].push(timed_sweep(&m, SIDES[s], rtol));
            }
        }
    }

    println!(
        "\ntimes at equal rtol ({rounds} alternating rounds, one whole sweep of 5 runs \
         each; median wall time; median of the per-round ratios):"
    );
    println!("| rtol | solver | median [ms] | ratio carbody / solver |");
    println!("| --- | --- | --- | --- |");
    for &rtol in &RTOLS {
        let k = curve_index(rtol);
        for s in 0..SIDES.len() {
            let ratio = if s == 0 {
                "-".to_string()
            } else {
                let r: Vec<f64> = (0..rounds)
                    .map(|j| times[0][k][j] / times[s][k][j])
                    .collect();
                format!("{:.3}", median(&r))
            };
            println!(
                "| {rtol:e} | {} | {:.3} | {ratio} |",
                SIDES[s].name(),
                1e3 * median(&times[s][k])
            );
        }
    }

    println!(
        "\nat equal accuracy: the other solver's time at the anchor's error, interpolated \
         on its work-precision curve of the same round (log time linear in log error); \
         ratio = carbody time / peer time, median (min, max) over the rounds:"
    );
    println!("| anchor | rtol | error | carbody [ms] | peer | peer [ms] | ratio (min, max) |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for &rtol in &RTOLS {
        let k = curve_index(rtol);
        for (peer, peer_side) in SIDES.iter().enumerate().skip(1) {
            for anchor in [0, peer] {
                let other = if anchor == 0 { peer } else { 0 };
                let e = acc[anchor][k].error;
                let errors: Vec<f64> = acc[other].iter().map(|a| a.error).collect();
                let (other_times, ratios) = at_error(e, &times[anchor][k], &errors, &times[other]);
                if ratios.is_empty() {
                    println!(
                        "| {} | {rtol:e} | {e:.2e} | outside the other curve | | | |",
                        SIDES[anchor].name()
                    );
                    continue;
                }
                // The ratios are anchor / other; the table gives carbody / peer.
                let ratios: Vec<f64> = if anchor == 0 {
                    ratios
                } else {
                    ratios.iter().map(|r| 1.0 / r).collect()
                };
                let anchor_ms = 1e3 * median(&times[anchor][k]);
                let other_ms = 1e3 * median(&other_times);
                let (carbody_ms, peer_ms) = if anchor == 0 {
                    (anchor_ms, other_ms)
                } else {
                    (other_ms, anchor_ms)
                };
                let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                println!(
                    "| {} | {rtol:e} | {e:.2e} | {carbody_ms:.3} | {} | {peer_ms:.3} | \
                     {:.3} ({lo:.3}, {hi:.3}) |",
                    SIDES[anchor].name(),
                    peer_side.name(),
                    median(&ratios)
                );
            }
        }
    }
    println!("\nload at end: {}", load());
}

/// For each round `j`: the other side's time at `error`, interpolated on
/// its curve of that round (`errors[q]`, `other[q][j]` over the curve's
/// tolerances `q`), and the ratio `anchor[j] / that time`; rounds where
/// `error` is outside the curve are left out.
fn at_error(
    error: f64,
    anchor: &[f64],
    errors: &[f64],
    other: &[Vec<f64>],
) -> (Vec<f64>, Vec<f64>) {
    let mut times = Vec::new();
    let mut ratios = Vec::new();
    for (j, &t_anchor) in anchor.iter().enumerate() {
        let curve: Vec<(f64, f64)> = errors.iter().zip(other).map(|(&e, t)| (e, t[j])).collect();
        if let Some(t) = time_at_error(&curve, error) {
            times.push(t);
            ratios.push(t_anchor / t);
        }
    }
    (times, ratios)
}
