//! The work-precision report (see README.md beside Cargo.toml).
//!
//! ```text
//! work-precision [report] [--rounds N]   accuracy, steps and alternating timings (default 11 rounds)
//! work-precision time SIDE [--repeat N]  N sweeps at each rtol of the curves by one side
//!                                        (carbody | diffsol | diffsol-faer), then its errors
//! work-precision combine < LINES         the ratios at equal accuracy of alternating `time` runs
//! ```
//!
//! Times are the CPU time of the measuring thread where the system
//! reports it (`/proc/thread-self/schedstat`), else wall time; the output
//! says which.

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use carbody::models::ThreeDof;
use work_precision::{
    error, matched_rtol, median, model, reference_with_dt, references, sweep, sweep_error,
    time_at_error, Reference, Run, Side, ATOL_PER_RTOL, CURVE_RTOLS, FREQUENCIES_HZ,
    REFERENCE_DT_S, RTOLS, SIDES,
};

/// The CPU time (s) of the calling thread, where the system reports it.
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

/// A stopwatch on the thread's CPU time, or on wall time where that is
/// not reported.
#[derive(Debug, Clone, Copy)]
enum Stopwatch {
    Cpu(f64),
    Wall(Instant),
}

impl Stopwatch {
    fn start() -> Self {
        match cpu_seconds() {
            Some(s) => Self::Cpu(s),
            None => Self::Wall(Instant::now()),
        }
    }

    /// Seconds since the start.
    fn seconds(self) -> f64 {
        match self {
            Self::Cpu(s0) => cpu_seconds().map_or(f64::NAN, |s| s - s0),
            Self::Wall(t0) => t0.elapsed().as_secs_f64(),
        }
    }

    fn clock_name(self) -> &'static str {
        match self {
            Self::Cpu(_) => "thread CPU time",
            Self::Wall(_) => "wall time",
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        None | Some("report") => count_flag(&args, "--rounds", 11).map(report),
        Some("time") => match args.get(1).and_then(|a| Side::from_token(a)) {
            Some(side) => count_flag(&args, "--repeat", 20).map(|n| time(side, n)),
            None => Err("time: expected `carbody`, `diffsol` or `diffsol-faer`".to_string()),
        },
        Some("combine") => combine(std::io::stdin().lines().map_while(Result::ok)),
        Some(other) => Err(format!(
            "unknown command `{other}`; valid: report, time, combine"
        )),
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

/// Time (s) of one whole sweep by `side` at `rtol`.
fn timed_sweep(model: &ThreeDof, side: Side, rtol: f64) -> f64 {
    let watch = Stopwatch::start();
    black_box(sweep(black_box(model), side, rtol));
    watch.seconds()
}

/// One line per rtol of the curves: the side, the rtol, the error of
/// its sweep and the time of `repeat` sweeps (s), as `combine` reads them.
fn time(side: Side, repeat: usize) {
    let m = model();
    let clock = Stopwatch::start().clock_name();
    // One untimed sweep at each rtol first (the first touches of the
    // code and data would otherwise go to the first timing).
    for &rtol in &CURVE_RTOLS {
        black_box(sweep(black_box(&m), side, rtol));
    }
    let mut seconds = Vec::new();
    for &rtol in &CURVE_RTOLS {
        let watch = Stopwatch::start();
        for _ in 0..repeat {
            black_box(sweep(black_box(&m), side, rtol));
        }
        seconds.push(watch.seconds());
    }
    let refs = references(&m);
    for (&rtol, s) in CURVE_RTOLS.iter().zip(seconds) {
        let e = sweep_error(&sweep(&m, side, rtol), &refs);
        println!(
            "side={} rtol={rtol:e} error={e:e} repeat={repeat} seconds={s:.6} clock={}",
            side.token(),
            clock.replace(' ', "_")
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
    println!("clock: {}", Stopwatch::start().clock_name());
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

    println!(
        "\nthe peers' work at carbody's error (their rtol found by bisection to 1 % of the error):"
    );
    println!("| rtol | carbody error | peer | peer rtol | peer error | steps | rejected | rhs evals | carbody rhs evals |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for &rtol in &RTOLS {
        let k = curve_index(rtol);
        let target = acc[0][k].error;
        for &side in &SIDES[1..] {
            let (r, e) = matched_rtol(&m, &refs, side, target, 0.3 * rtol, 30.0 * rtol);
            let a = accuracy(&sweep(&m, side, r), &refs);
            println!(
                "| {rtol:e} | {target:.3e} | {} | {r:.4e} | {e:.3e} | {} | {} | {} | {} |",
                side.name(),
                a.steps,
                a.rejected,
                a.rhs_evals,
                acc[0][k].rhs_evals
            );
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
         each; median time; median of the per-round ratios):"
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

/// One `time` process: its side, and per rtol of the curves the error
/// and the time of one sweep (s).
#[derive(Debug, Clone)]
struct Process {
    side: Side,
    curve: Vec<(f64, f64)>,
}

/// The value of `key=` in a `time` line.
fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(key)?.strip_prefix('='))
}

/// Reads the lines of `time` processes (each a block of one line per
/// rtol of the curves) and prints, for the i-th carbody process paired
/// with the i-th process of each peer, the ratio carbody / peer at equal
/// accuracy at each rtol of the comparison, anchored on either side.
fn combine(lines: impl Iterator<Item = String>) -> Result<(), String> {
    let mut processes: Vec<Process> = Vec::new();
    let mut clock = None;
    for line in lines {
        let Some(token) = field(&line, "side") else {
            continue;
        };
        let side = Side::from_token(token).ok_or(format!("unknown side in `{line}`"))?;
        let num = |key: &str| -> Result<f64, String> {
            field(&line, key)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or(format!("no {key} in `{line}`"))
        };
        let (rtol, e, repeat, s) = (num("rtol")?, num("error")?, num("repeat")?, num("seconds")?);
        clock = field(&line, "clock").map(str::to_string).or(clock);
        let k = curve_index(rtol);
        let fresh = match processes.last() {
            Some(p) => p.side != side || p.curve.len() == CURVE_RTOLS.len(),
            None => true,
        };
        if fresh {
            if k != 0 {
                return Err(format!(
                    "a process block must start at rtol {:e}",
                    CURVE_RTOLS[0]
                ));
            }
            processes.push(Process {
                side,
                curve: Vec::new(),
            });
        }
        let Some(p) = processes.last_mut() else {
            return Err("no process".to_string());
        };
        if p.curve.len() != k {
            return Err(format!("rtol {rtol:e} out of order"));
        }
        p.curve.push((e, s / repeat));
    }
    if processes.iter().any(|p| p.curve.len() != CURVE_RTOLS.len()) {
        return Err("an incomplete process block".to_string());
    }
    let of =
        |side: Side| -> Vec<&Process> { processes.iter().filter(|p| p.side == side).collect() };
    let carbody = of(Side::Carbody);
    println!("clock: {}", clock.unwrap_or_else(|| "unknown".to_string()));
    println!("| peer | pairs | anchor | rtol | error | carbody [ms] | peer [ms] | ratio carbody / peer (min, max) |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for &peer in &SIDES[1..] {
        let peers = of(peer);
        let pairs = carbody.len().min(peers.len());
        if pairs == 0 {
            continue;
        }
        for &rtol in &RTOLS {
            let k = curve_index(rtol);
            for anchor_is_carbody in [true, false] {
                let mut ratios = Vec::new();
                let (mut tc, mut tp) = (Vec::new(), Vec::new());
                let mut e = f64::NAN;
                for (c, p) in carbody.iter().zip(&peers) {
                    let (anchor, other) = if anchor_is_carbody { (c, p) } else { (p, c) };
                    let (ea, ta) = anchor.curve[k];
                    e = ea;
                    if let Some(to) = time_at_error(&other.curve, ea) {
                        let (a, b) = if anchor_is_carbody {
                            (ta, to)
                        } else {
                            (to, ta)
                        };
                        tc.push(a);
                        tp.push(b);
                        ratios.push(a / b);
                    }
                }
                let name = if anchor_is_carbody {
                    Side::Carbody
                } else {
                    peer
                }
                .name();
                if ratios.is_empty() {
                    println!("| {} | {pairs} | {name} | {rtol:e} | {e:.2e} | outside the other curve | | |", peer.name());
                    continue;
                }
                let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                println!(
                    "| {} | {} | {name} | {rtol:e} | {e:.2e} | {:.3} | {:.3} | {:.3} ({lo:.3}, {hi:.3}) |",
                    peer.name(),
                    ratios.len(),
                    1e3 * median(&tc),
                    1e3 * median(&tp),
                    median(&ratios)
                );
            }
        }
    }
    Ok(())
}
