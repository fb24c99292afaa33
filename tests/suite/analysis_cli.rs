//! The analysis commands end to end (`modes`, `response`, `threshold`,
//! `chart`, `merge`), and the Floquet threshold against the growth of the
//! sway in long time integrations.

use crate::common;
use std::f64::consts::PI;

use crate::cli_support::{
    argv, argv_with, assert_one_line, assert_sane_file, files, json, num, read, run_expecting,
    run_ok, run_refused, tempdir, tuned_bounce_hz, utf8, Csv,
};
use carbody::model_core::analysis::{threshold_amplitude, Threshold, ThresholdOptions};
use carbody::model_core::integrate::Rk4;
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::Harmonic;
use carbody::presets;
use serde_json::Value;

/// Undamped frequencies (Hz) and sway radii `y / theta` of Eq. 13's
/// `K q = w^2 M q`, solved by hand: the bounce `4 k_z / M_c`, and the
/// lateral-roll pair from the quadratic `det(K - w^2 M) = 0` with
/// `K = [[4 k_y, -4 k_y h], [-4 k_y h, 4 k_z b^2 + 4 k_y h^2 - M_c g h + 2 K]]`,
/// `M = diag(M_c, J_cx)`; the first row gives `y / theta = 4 k_y h / (4 k_y - w^2 M_c)`.
/// Returns `(bounce, [(f, rho); 2])`, the pair by increasing frequency.
fn eq13_modes(p: &Value) -> (f64, [(f64, f64); 2]) {
    let g = |k: &str| num(&p[k]);
    let (m, j, h, b) = (g("m_c"), g("j_cx"), g("h"), g("b"));
    let (kz, ky, k, grav) = (g("k_z"), g("k_y"), g("k_arb"), g("g"));
    let hz = |w2: f64| w2.sqrt() / (2.0 * PI);
    let k11 = 4.0 * ky;
    let k12 = -4.0 * ky * h;
    let k22 = 4.0 * kz * b * b + 4.0 * ky * h * h - m * grav * h + 2.0 * k;
    // m j w^4 - (m k22 + j k11) w^2 + (k11 k22 - k12^2) = 0
    let (qa, qb, qc) = (m * j, -(m * k22 + j * k11), k11 * k22 - k12 * k12);
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let roots = [(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)];
    let rho = |w2: f64| -k12 / (k11 - w2 * m);
    (
        hz(4.0 * kz / m),
        [(hz(roots[0]), rho(roots[0])), (hz(roots[1]), rho(roots[1]))],
    )
}

#[test]
fn modes_json_follows_the_contract_and_eq13() {
    for preset in ["paper", "tuned"] {
        let v = json(&["modes", "--preset", preset, "--format", "json"]);
        assert_eq!(v["model"], "ThreeDof");
        assert_eq!(v["preset"], preset);
        let dofs = ["z_c", "y_c", "theta_c"];
        assert_eq!(v["dof_names"], serde_json::json!(dofs));
        let modes = v["modes"].as_array().expect("modes");
        assert_eq!(modes.len(), 3);
        let freqs: Vec<f64> = modes.iter().map(|m| num(&m["frequency_hz"])).collect();
        assert!(freqs.windows(2).all(|w| w[0] <= w[1]), "{freqs:?}");
        for m in modes {
            for key in [
                "frequency_hz",
                "damped_frequency_hz",
                "damping_ratio",
                "label",
                "dominant_dof",
                "sway_radius_m",
                "sway_kind",
                "shape",
                "energy_share",
            ] {
                assert!(m.get(key).is_some(), "{preset}: mode without `{key}`: {m}");
            }
            let keys: Vec<&str> = m["shape"]
                .as_object()
                .expect("shape")
                .keys()
                .map(String::as_str)
                .collect();
            assert_eq!(keys, dofs);
            let zeta = num(&m["damping_ratio"]);
            assert!(zeta > 0.0 && zeta < 0.2, "{zeta}");
        }
        let (bounce, pair) = eq13_modes(&v["params"]);
        let find = |kind: &str| {
            modes
                .iter()
                .find(|m| m["sway_kind"] == kind)
                .unwrap_or_else(|| panic!("{preset}: no {kind} mode"))
        };
        let lower = find("lower-centre");
        let upper = find("upper-centre");
        let bounce_mode = modes
            .iter()
            .find(|m| m["label"] == "car body bounce")
            .expect("bounce mode");
        assert_eq!(bounce_mode["sway_radius_m"], Value::Null);
        assert_eq!(bounce_mode["dominant_dof"], "z_c");
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(rel(num(&bounce_mode["frequency_hz"]), bounce) < 1e-10);
        // The lower-centre sway is the lower root, rho > 0; the upper-centre
        // sway the higher one, rho < 0.
        let (rho_l, rho_u) = (num(&lower["sway_radius_m"]), num(&upper["sway_radius_m"]));
        assert!(rho_l > 0.0 && rho_u < 0.0, "{rho_l} {rho_u}");
        assert!(rel(num(&lower["frequency_hz"]), pair[0].0) < 1e-10);
        assert!(rel(num(&upper["frequency_hz"]), pair[1].0) < 1e-10);
        assert!(rel(rho_l, pair[0].1) < 1e-8, "{rho_l} vs {}", pair[0].1);
        assert!(rel(rho_u, pair[1].1) < 1e-8, "{rho_u} vs {}", pair[1].1);
        let t = &v["two_to_one"];
        assert!(rel(num(&t["ratio"]), bounce / pair[0].0) < 1e-10);
        println!(
            "{preset}: bounce {bounce:.5} Hz, lower sway {:.5} Hz (rho {rho_l:.4} m), \
             upper sway {:.5} Hz (rho {rho_u:.4} m), ratio {:.4}",
            pair[0].0,
            pair[1].0,
            num(&t["ratio"])
        );
        if preset == "tuned" {
            assert!((num(&t["ratio"]) - 2.0).abs() < 1e-9);
        }
    }
    let (table, _) = run_ok(&argv("modes --preset paper"));
    assert!(
        table.contains("lower-centre") && table.contains("2:1 check"),
        "{table}"
    );
}

#[test]
fn response_gives_the_bounce_transmissibility() {
    let dir = tempdir();
    let out = dir.path().join("h.csv");
    run_ok(&argv_with(
        "response --preset paper --frequency-hz 0.1:2:20 --output",
        &[utf8(&out)],
    ));
    let csv = Csv::read(&out);
    assert_eq!(
        csv.header,
        "frequency_hz,input,dof,magnitude,phase_rad,re,im"
    );
    let rows = &csv.rows;
    assert_eq!(rows.len(), 20 * 3);
    let p = json(&argv("params --preset paper"));
    let (kz, cz, m) = (num(&p["k_z"]), num(&p["c_z"]), num(&p["m_c"]));
    for r in rows.iter().filter(|r| r[2] == "z_c") {
        assert_eq!(r[1], "z0");
        let f: f64 = r[0].parse().expect("f");
        let w = 2.0 * PI * f;
        // H = (4 k_z + 4 c_z i w) / (4 k_z - M w^2 + 4 c_z i w)
        let (nr, ni) = (4.0 * kz, 4.0 * cz * w);
        let (dr, di) = (4.0 * kz - m * w * w, 4.0 * cz * w);
        let mag = ((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt();
        let phase = ni.atan2(nr) - di.atan2(dr);
        let got: f64 = r[3].parse().expect("magnitude");
        let got_phase: f64 = r[4].parse().expect("phase");
        assert!((got - mag).abs() < 1e-12 * mag, "{f} Hz: {got} vs {mag}");
        assert!(
            (got_phase - phase).abs() < 1e-12,
            "{f} Hz: {got_phase} vs {phase}"
        );
    }
    // The linear bounce input does not reach the sway DOFs.
    for r in rows.iter().filter(|r| r[2] != "z_c") {
        assert_eq!(r[3].parse::<f64>().ok(), Some(0.0), "{r:?}");
    }
    let v = json(&argv(
        "response --preset tuned --frequency-hz 0.5:1.5:3 --format json",
    ));
    assert_eq!(v["frequency_hz"], serde_json::json!([0.5, 1.0, 1.5]));
    assert_eq!(
        v["response"]["z0"]["z_c"]["magnitude"]
            .as_array()
            .map(Vec::len),
        Some(3)
    );
}

/// The largest Floquet multiplier modulus of the sway of the hand-written
/// Eq. 13 (`tests/common`) under `z0 = A cos(w t)`, written here apart
/// from the program's Floquet analysis. On the invariant manifold
/// `y = theta = 0` the bounce settles on its periodic response (a
/// transient of 100 s: the bounce decays as `exp(-2 c_z t / M_c)`, below
/// 1e-15 by then); the lateral-roll rows of Eq. 13 are linear in
/// `(y, theta, y', theta')` for a given bounce, so their monodromy over
/// one period is the flow of the four unit vectors, integrated with the
/// bounce by classic RK4 at 1024 steps a period. The 6x6 monodromy is
/// block triangular (the bounce row's `theta^2` has no first-order part
/// at `theta = 0`), so this block decides the sway's stability.
fn hand_sway_radius(p: &carbody::models::ThreeDofParams, f_hz: f64, amp: f64) -> f64 {
    use carbody::model_core::nalgebra::Matrix4;
    let w = 2.0 * PI * f_hz;
    let period = 1.0 / f_hz;
    let n = 1024;
    let h = period / n as f64;
    // State: bounce (z_c, z_c'), then the four columns of the sway block.
    let f = |t: f64, s: &[f64; 18]| -> [f64; 18] {
        let (z0, z0d) = (amp * (w * t).cos(), -amp * w * (w * t).sin());
        let bounce = common::eq13_rhs(p, &[s[0], 0.0, 0.0, s[1], 0.0, 0.0], z0, z0d);
        let mut d = [0.0; 18];
        d[0] = bounce[0];
        d[1] = bounce[3];
        for c in 0..4 {
            let q = &s[2 + 4 * c..6 + 4 * c];
            let r = common::eq13_rhs(p, &[s[0], q[0], q[1], s[1], q[2], q[3]], z0, z0d);
            d[2 + 4 * c..6 + 4 * c].copy_from_slice(&[r[1], r[2], r[4], r[5]]);
        }
        d
    };
    let step = |t: f64, s: &[f64; 18]| -> [f64; 18] {
        let add = |a: &[f64; 18], k: &[f64; 18], c: f64| -> [f64; 18] {
            std::array::from_fn(|i| a[i] + c * k[i])
        };
        let k1 = f(t, s);
        let k2 = f(t + h / 2.0, &add(s, &k1, h / 2.0));
        let k3 = f(t + h / 2.0, &add(s, &k2, h / 2.0));
        let k4 = f(t + h, &add(s, &k3, h));
        std::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    };
    let mut s = [0.0; 18];
    let transient = (100.0 / period).ceil() as usize;
    let mut t = 0.0;
    for _ in 0..transient * n {
        s = step(t, &s);
        t += h;
    }
    // Restart the columns at the identity at the start of a period.
    let t0 = (transient as f64) * period;
    for c in 0..4 {
        for r in 0..4 {
            s[2 + 4 * c + r] = if r == c { 1.0 } else { 0.0 };
        }
    }
    for i in 0..n {
        s = step(t0 + i as f64 * h, &s);
    }
    let m = Matrix4::from_fn(|r, c| s[2 + 4 * c + r]);
    m.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// The sway threshold of the hand-written Eq. 13: the first of nine
/// amplitudes over `0..0.05` m (the program's default scan) whose sway
/// multiplier leaves the unit circle, bisected to 1e-7 relative.
fn hand_floquet_threshold_m(p: &carbody::models::ThreeDofParams, f_hz: f64) -> f64 {
    let unstable = |a: f64| hand_sway_radius(p, f_hz, a) > 1.0;
    let scan: Vec<f64> = (0..9).map(|i| 0.05 * i as f64 / 8.0).collect();
    let k = scan
        .iter()
        .position(|a| unstable(*a))
        .expect("an unstable amplitude below 0.05 m");
    assert!(k > 0, "unstable at rest");
    let (mut lo, mut hi) = (scan[k - 1], scan[k]);
    while hi - lo > 1e-7 * hi {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn threshold_json_for_the_tuned_bounce_frequency() {
    let f = format!("{}", tuned_bounce_hz());
    let threshold = |flags: &str| {
        json(&argv(&format!(
            "threshold --preset tuned --frequency-hz {f} {flags}"
        )))
    };
    let v = threshold("--model three-dof --method floquet --format json");
    let a = num(&v["threshold_amplitude_m"]);
    // The program's bisection stops at a bracket of 1e-4 of the amplitude
    // (the default `--relative-tolerance`); the hand-written search below
    // is bisected to 1e-7, and both RK4 grids (256 steps a period and
    // more) resolve the period to far better than 1e-6: 2e-4 relative.
    let by_hand = hand_floquet_threshold_m(
        &presets::three_dof("tuned").expect("tuned").params,
        num(&v["frequency_hz"]),
    );
    println!("floquet threshold: program {a:e} m, by hand {by_hand:e} m");
    assert!((a / by_hand - 1.0).abs() < 2e-4, "{a} vs by hand {by_hand}");
    assert_eq!(v["method"], "floquet");
    assert_eq!(v["outcome"], "found");
    assert_eq!(v["reason"], Value::Null);
    assert_eq!(num(&v["frequency_hz"]).to_string(), f);
    assert_eq!(num(&v["initial_roll_rad"]), 1e-4);
    let (below, above) = (
        num(&v["max_multiplier_below"]),
        num(&v["max_multiplier_above"]),
    );
    assert!(below <= 1.0 && above > 1.0, "{below} {above}");
    let bracket = v["bracket_m"].as_array().expect("bracket");
    assert!(num(&bracket[0]) <= a && a <= num(&bracket[1]));
    println!("tuned threshold at {f} Hz: {a:.6e} m");

    // No instability below a small maximum: null with a reason, exit 0.
    let v = threshold("--amplitude-max-m 0.002 --format json");
    assert_eq!(v["threshold_amplitude_m"], Value::Null);
    assert_eq!(v["outcome"], "stable-up-to-max");
    // The reason names the largest amplitude in shortest round-trip form.
    assert!(v["reason"].as_str().is_some_and(|r| r.contains(" 2e-3 m ")));
    assert!(num(&v["max_multiplier_below"]) < 1.0);

    // The other methods share the contract (tests/sway_cli.rs checks it).
    let v = threshold("--method mms --format json");
    assert_eq!(v["method"], "mms");
    assert_eq!(v["outcome"], "found");
}

/// `carbody chart` over the given frequency and amplitude ranges.
fn chart_ranges<'a>(frequencies: &'a str, amplitudes: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "chart",
        "--frequency-hz",
        frequencies,
        "--amplitude-m",
        amplitudes,
        "--output",
        out,
    ]
}

/// The 3-DOF's chart near the tuned bounce frequency.
fn chart_args<'a>(preset: &'a str, out: &'a str, amplitudes: &'a str) -> Vec<&'a str> {
    let mut args = chart_ranges("1.0:1.04:5", amplitudes, out);
    args.extend(["--model", "three-dof", "--preset", preset]);
    args
}

#[test]
fn chart_shards_merge_into_the_unsharded_chart() {
    let tmp = tempdir();
    let whole = tmp.path().join("whole");
    let shards = tmp.path().join("shards");
    let merged = tmp.path().join("merged");
    let (w, s, m) = (utf8(&whole), utf8(&shards), utf8(&merged));
    let amps = "0:0.009:4";
    let mut args = chart_args("tuned", w, amps);
    args.extend(["--threads", "2"]);
    run_ok(&args);
    assert_eq!(
        files(&whole),
        ["chart.csv", "chart.json", "chart.png", "chart.svg"]
    );
    let csv = read(&whole.join("chart.csv"));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "frequency_hz,amplitude_m,max_multiplier,growth_rate_per_s,stable"
    );
    assert_eq!(lines.len(), 1 + 5 * 4);
    // Frequency-major, amplitudes within a frequency.
    let cell = |l: &str, k: usize| -> f64 {
        l.split(',')
            .nth(k)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    };
    assert_eq!((cell(lines[1], 0), cell(lines[1], 1)), (1.0, 0.0));
    assert_eq!(cell(lines[4], 1), 0.009);
    assert_eq!(cell(lines[5], 0), 1.01);
    // The principal tongue is unstable at the larger amplitudes near the
    // bounce frequency, stable at small amplitudes.
    assert!(lines.iter().any(|l| l.ends_with(",false")));
    assert!(lines.iter().any(|l| l.ends_with(",true")));
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        let mu: f64 = f[2].parse().expect("multiplier");
        assert_eq!(f[4], if mu < 1.0 { "true" } else { "false" });
    }
    assert_sane_file(&whole.join("chart.png"));

    for k in ["2/2", "1/2"] {
        let mut args = chart_args("tuned", s, amps);
        args.extend(["--shard", k, "--threads", "1"]);
        run_ok(&args);
    }
    assert_eq!(
        files(&shards),
        [
            "chart.shard-1-of-2.csv",
            "chart.shard-1-of-2.json",
            "chart.shard-2-of-2.csv",
            "chart.shard-2-of-2.json"
        ]
    );
    let first = read(&shards.join("chart.shard-1-of-2.csv"));
    // Rows 0, 2, 4 of 5: 3 x 4 cells.
    assert_eq!(first.lines().count(), 1 + 3 * 4);
    run_ok(&["merge", "--output", m, s]);
    for f in ["chart.csv", "chart.json", "chart.svg", "chart.png"] {
        let a = std::fs::read(whole.join(f)).expect("whole");
        let b = std::fs::read(merged.join(f)).expect("merged");
        assert!(a == b, "{f} differs after the merge");
    }

    // Refused merges exit 2 and write nothing.
    let bad = tmp.path().join("bad");
    let b = utf8(&bad);
    let one = shards.join("chart.shard-1-of-2.csv");
    let one = utf8(&one);
    let other_grid = tmp.path().join("other");
    let o = utf8(&other_grid);
    for (amplitudes, shard) in [("0:0.006:4", "2/2"), (amps, "1/3")] {
        let mut args = chart_args("tuned", o, amplitudes);
        args.extend(["--shard", shard]);
        run_ok(&args);
    }
    let two_other = other_grid.join("chart.shard-2-of-2.csv");
    let three = other_grid.join("chart.shard-1-of-3.csv");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["merge", "--output", b, one], "cells missing"),
        (vec!["merge", "--output", b, one, one], "given twice"),
        (vec!["merge", "--output", b, one, utf8(&two_other)], "grids"),
        (
            vec!["merge", "--output", b, one, utf8(&three)],
            "of 2 shards",
        ),
        (
            vec!["merge", "--output", b, utf8(tmp.path())],
            "no chart.shard",
        ),
    ];
    for (args, want) in cases {
        run_refused(&args, want);
        assert!(files(&bad).is_empty(), "{args:?} wrote {:?}", files(&bad));
    }
    // A shard whose cells were tampered with is refused too.
    let tampered = tmp.path().join("tampered");
    std::fs::create_dir_all(&tampered).expect("mkdir");
    for f in files(&shards) {
        std::fs::copy(shards.join(&f), tampered.join(&f)).expect("copy");
    }
    let path = tampered.join("chart.shard-2-of-2.csv");
    let text = read(&path);
    let mut lines: Vec<&str> = text.lines().collect();
    let duplicate = lines[1];
    lines.push(duplicate);
    std::fs::write(&path, lines.join("\n") + "\n").expect("write");
    run_refused(&["merge", "--output", b, utf8(&tampered)], "appears twice");
    assert!(files(&bad).is_empty());
    // Metadata whose parameters are not numbers, or other numbers, are
    // refused, naming the parameters.
    let retouched = tmp.path().join("retouched");
    std::fs::create_dir_all(&retouched).expect("mkdir");
    for f in files(&shards) {
        std::fs::copy(shards.join(&f), retouched.join(&f)).expect("copy");
    }
    let json = retouched.join("chart.shard-2-of-2.json");
    let original = read(&json);
    for (value, want) in [
        (serde_json::json!("tall"), "params: `h`: invalid type"),
        (serde_json::json!(0.7), "the parameters of"),
    ] {
        let mut meta: serde_json::Value = serde_json::from_str(&original).expect("json");
        meta["params"]["h"] = value;
        std::fs::write(&json, serde_json::to_string(&meta).expect("text")).expect("write");
        run_refused(&["merge", "--output", b, utf8(&retouched)], want);
        assert!(files(&bad).is_empty());
    }
}

#[test]
fn bad_ranges_exit_2_without_output() {
    let tmp = tempdir();
    let out = tmp.path().join("out");
    let o = utf8(&out);
    let file = tmp.path().join("h.csv");
    let f = utf8(&file);
    let shard =
        |k: &'static str| [chart_ranges("1:2:3", "0:0.01:3", o), vec!["--shard", k]].concat();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            chart_ranges("1:2", "0:0.01:3", o),
            "expected START:END:COUNT",
        ),
        (chart_ranges("1:2:0", "0:0.01:3", o), "at least 1"),
        (chart_ranges("1:2:x", "0:0.01:3", o), "not a whole number"),
        (chart_ranges("1:1:3", "0:0.01:3", o), "must differ"),
        (chart_ranges("-1:2:3", "0:0.01:3", o), "finite and positive"),
        (chart_ranges("1:2:3", "-0.01:0.01:3", o), "not negative"),
        (chart_ranges("1:inf:3", "0:0.01:3", o), "finite"),
        (shard("3/2"), "K/N"),
        (shard("0/2"), "K/N"),
        (
            argv_with("response --frequency-hz 0.5:a:3 --output", &[f]),
            "not a number",
        ),
        (
            argv_with("response --frequency-hz -0.5:1:3 --output", &[f]),
            "not negative",
        ),
        (argv("threshold --frequency-hz 0"), "finite and positive"),
        (
            argv("threshold --frequency-hz 1 --amplitude-max-m -1"),
            "finite and positive",
        ),
    ];
    for (args, want) in cases {
        let (stdout, err) = run_refused(&args, want);
        assert_one_line(&err);
        assert!(stdout.is_empty());
        assert!(!out.exists() && !file.exists(), "{args:?} left output");
    }
}

/// Growth rate (1/s) of the roll envelope of an RK4 run (dt 1 ms) of the
/// tuned 3-DOF under `z0 = A cos(2 pi f t)` from rest with
/// `theta_c = 1e-4 rad`: the peak `|theta_c|` of each sway period `2 / f`
/// (the parametric resonance halves the frequency), least-squares slope of
/// its logarithm over the periods from `fit_from` to `t_end` (s).
fn roll_growth_rate(amplitude: f64, f: f64, t_end: f64, fit_from: f64) -> f64 {
    let model = match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let window = 2.0 / f;
    let mut x0 = SVector::<f64, 6>::zeros();
    x0[2] = 1e-4;
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    let mut current = (0usize, 0.0f64);
    let run = Rk4::new(1e-3).integrate_observe(
        &model,
        &Harmonic::from_hz(amplitude, f),
        0.0,
        x0,
        t_end,
        |t, x| {
            let k = (t / window).floor() as usize;
            if k != current.0 {
                peaks.push((current.0 as f64 * window, current.1));
                current = (k, 0.0);
            }
            current.1 = current.1.max(x[2].abs());
        },
    );
    if let Err(e) = run {
        panic!("{e}");
    }
    let pts: Vec<(f64, f64)> = peaks
        .into_iter()
        .filter(|(t, p)| *t >= fit_from && *p > 0.0)
        .map(|(t, p)| (t, p.ln()))
        .collect();
    let n = pts.len() as f64;
    let (st, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mt, my) = (st / n, sy / n);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + (p.0 - mt) * (p.1 - my), a.1 + (p.0 - mt) * (p.0 - mt))
    });
    sxy / sxx
}

/// The Floquet threshold at the tuned bounce frequency against the zero
/// of the growth rate of the sway in long RK4 runs at four amplitudes
/// around it (0.9, 0.95, 1.05 and 1.1 times), found on the cubic through
/// the four rates. The runs last 1200 s and the fit starts at 700 s: the
/// decaying partner of the growing sway exponent (rate about
/// `-2 zeta w_sway = -0.017 1/s`) has then fallen by `e^-11`.
#[test]
fn floquet_threshold_matches_the_growth_of_long_rk4_runs() {
    let model = match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let f = (4.0 * model.params.k_z / model.params.m_c).sqrt() / (2.0 * PI);
    let mut guess = SVector::<f64, 6>::zeros();
    guess[2] = 1e-4;
    let floquet = match threshold_amplitude(
        &model,
        |a| Harmonic::from_hz(a, f),
        1.0 / f,
        &guess,
        0.0,
        0.05,
        &ThresholdOptions::default(),
    ) {
        Ok(Threshold::Found { amplitude, .. }) => amplitude,
        other => panic!("{other:?}"),
    };
    let scales = [0.9, 0.95, 1.05, 1.1];
    let amps: Vec<f64> = scales.iter().map(|s| s * floquet).collect();
    let rates: Vec<f64> = std::thread::scope(|s| {
        let handles: Vec<_> = amps
            .iter()
            .map(|&a| s.spawn(move || roll_growth_rate(a, f, 1200.0, 700.0)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("thread"))
            .collect()
    });
    assert!(rates[0] < rates[1] && rates[1] < 0.0 && rates[2] > 0.0 && rates[2] < rates[3]);
    // The cubic through the four (amplitude, rate) points, its root between
    // the middle two by bisection.
    let cubic = |x: f64| -> f64 {
        (0..4)
            .map(|i| {
                (0..4)
                    .filter(|j| *j != i)
                    .fold(rates[i], |acc, j| acc * (x - amps[j]) / (amps[i] - amps[j]))
            })
            .sum()
    };
    let (mut lo, mut hi) = (amps[1], amps[2]);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if cubic(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let rk4 = 0.5 * (lo + hi);
    let linear = amps[1] - rates[1] * (amps[2] - amps[1]) / (rates[2] - rates[1]);
    let rel = rk4 / floquet - 1.0;
    println!(
        "tuned at {f:.6} Hz: floquet {floquet:.6e} m, rk4 growth zero {rk4:.6e} m \
         (relative {rel:+.2e}; linear interpolation {linear:.6e} m); rates {rates:?} 1/s"
    );
    assert!(rel.abs() < 0.01, "{rel}");
}

#[test]
fn resonances_ranks_the_tuned_bounce_sway_pair_first() {
    let v = json(&argv("resonances --preset tuned --format json"));
    let first = &v["internal"]["pairs"][0];
    assert_eq!(first["driver"]["dominant_dof"], "z_c");
    let ratio = first["frequency_ratio"].as_f64().expect("ratio");
    assert!((ratio - 2.0).abs() < 1e-6, "{ratio}");
    let a = first["threshold"].as_f64().expect("threshold");
    // The exact-projection MMS threshold at the bounce frequency.
    assert!((a - 3.99e-3).abs() < 0.02e-3, "{a}");
    run_expecting(2, &argv("resonances --ratio-tolerance -1"));
}
