//! The command line of a user's own models (`examples/my_vehicles.rs`,
//! built with `carbody::cli::App`), end to end, against numbers derived
//! here independently of the code under test: the closed-form modes and
//! frequency response of a quarter car, a damped Mathieu oscillator's
//! Floquet threshold from a hand-written monodromy, and the built-in
//! `carbody` command on the same physics under other names.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

/// The example binary, built by `cargo test` beside this test's binary.
fn example() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("target profile directory");
    let path = dir
        .join("examples")
        .join(format!("my_vehicles{}", std::env::consts::EXE_SUFFIX));
    assert!(
        path.exists(),
        "{} is missing: run the tests with `cargo test` (which builds the examples), \
         or `cargo build --example my_vehicles` first",
        path.display()
    );
    path
}

fn run(bin: &PathBuf, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(bin).args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(bin: &PathBuf, args: &[&str]) -> Value {
    let (code, out, err) = run(bin, args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}\n{out}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The quarter car's undamped frequencies: `det(K - w^2 M) = 0`,
/// `ms mu w^4 - (ks mu + (ks + kt) ms) w^2 + ks kt = 0`.
fn quarter_car_frequencies_hz() -> [f64; 2] {
    let (ms, mu, ks, kt) = (400.0f64, 40.0f64, 20_000.0f64, 200_000.0f64);
    let a = ms * mu;
    let b = -(ks * mu + (ks + kt) * ms);
    let c = ks * kt;
    let disc = (b * b - 4.0 * a * c).sqrt();
    let w2 = [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)];
    w2.map(|w| w.sqrt() / (2.0 * std::f64::consts::PI))
}

#[test]
fn quarter_car_modes_match_the_closed_form() {
    let bin = example();
    let m = json(
        &bin,
        &["modes", "--model", "quarter-car", "--format", "json"],
    );
    let want = quarter_car_frequencies_hz();
    let modes = m["modes"].as_array().expect("modes");
    assert_eq!(modes.len(), 2);
    for (mode, f) in modes.iter().zip(want) {
        let got = mode["frequency_hz"].as_f64().expect("frequency");
        // Both from a 2 x 2 eigenproblem in double precision.
        assert!(rel(got, f) < 1e-10, "{got} vs {f}");
    }
    // DOFs that are not railway bodies keep their own names in labels.
    assert_eq!(modes[0]["label"], "z_s");
    assert_eq!(modes[1]["label"], "z_u");
    assert_eq!(m["model"], "QuarterCar");
}

#[test]
fn quarter_car_frequency_response_matches_the_closed_form() {
    let bin = example();
    let r = json(
        &bin,
        &[
            "response",
            "--model",
            "quarter-car",
            "--frequency-hz",
            "0.5:15:30",
            "--format",
            "json",
        ],
    );
    let (ms, mu, ks, cs, kt) = (400.0f64, 40.0f64, 20_000.0f64, 1_500.0f64, 200_000.0f64);
    let freqs: Vec<f64> = r["frequency_hz"]
        .as_array()
        .expect("frequencies")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    let mags = |dof: &str| -> Vec<f64> {
        r["response"]["road"][dof]["magnitude"]
            .as_array()
            .expect("magnitudes")
            .iter()
            .map(|v| v.as_f64().expect("number"))
            .collect()
    };
    let (zs, zu) = (mags("z_s"), mags("z_u"));
    for (k, f) in freqs.iter().enumerate() {
        // Complex amplitudes by Cramer's rule on
        // [ks + i w cs - w^2 ms, -(ks + i w cs); -(ks + i w cs), ks + kt + i w cs - w^2 mu] z = [0; kt].
        let w = 2.0 * std::f64::consts::PI * f;
        let (sr, si) = (ks, w * cs);
        let (a_r, a_i) = (sr - w * w * ms, si);
        let (d_r, d_i) = (sr + kt - w * w * mu, si);
        let det_r = a_r * d_r - a_i * d_i - (sr * sr - si * si);
        let det_i = a_r * d_i + a_i * d_r - 2.0 * sr * si;
        let det = (det_r * det_r + det_i * det_i).sqrt();
        let hs = kt * (sr * sr + si * si).sqrt() / det;
        let hu = kt * (a_r * a_r + a_i * a_i).sqrt() / det;
        assert!(rel(zs[k], hs) < 1e-9, "z_s at {f} Hz: {} vs {hs}", zs[k]);
        assert!(rel(zu[k], hu) < 1e-9, "z_u at {f} Hz: {} vs {hu}", zu[k]);
    }
}

/// The Mathieu oscillator's declared damping (N s/m).
const MATHIEU_C: f64 = 0.12566370614359174;

/// The largest Floquet multiplier modulus of
/// `x'' + (c/m) x' + (k0/m)(1 + A cos(W t)) x = 0` over one period, from
/// a hand-written RK4 monodromy with `n` steps.
fn mathieu_max_multiplier_damped(c: f64, amplitude: f64, omega: f64, n: usize) -> f64 {
    let (m, k0) = (1.0f64, 39.47841760435743f64);
    let f = |t: f64, x: [f64; 2]| -> [f64; 2] {
        let k = k0 * (1.0 + amplitude * (omega * t).cos());
        [x[1], -(c * x[1] + k * x[0]) / m]
    };
    let period = 2.0 * std::f64::consts::PI / omega;
    let h = period / n as f64;
    let mut cols = [[1.0, 0.0], [0.0, 1.0]];
    for col in &mut cols {
        let mut t = 0.0;
        let mut x = *col;
        for _ in 0..n {
            let k1 = f(t, x);
            let k2 = f(
                t + h / 2.0,
                [x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]],
            );
            let k3 = f(
                t + h / 2.0,
                [x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]],
            );
            let k4 = f(t + h, [x[0] + h * k3[0], x[1] + h * k3[1]]);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
        }
        *col = x;
    }
    // Eigenvalues of the 2 x 2 monodromy [[a, b], [c, d]] (columns above).
    let (a, b, cc, d) = (cols[0][0], cols[1][0], cols[0][1], cols[1][1]);
    let tr = a + d;
    let det = a * d - b * cc;
    let disc = tr * tr / 4.0 - det;
    if disc >= 0.0 {
        (tr / 2.0).abs() + disc.sqrt()
    } else {
        det.sqrt()
    }
}

/// The Mathieu oscillator's threshold at 2 Hz: bisection of the
/// hand-written monodromy's largest multiplier = 1.
fn mathieu_threshold() -> f64 {
    mathieu_threshold_damped(MATHIEU_C)
}

/// [`mathieu_threshold`] with the damping `c`.
fn mathieu_threshold_damped(c: f64) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * 2.0;
    let (mut lo, mut hi) = (0.0, 0.2);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if mathieu_max_multiplier_damped(c, mid, omega, 4000) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn mathieu_threshold_matches_an_independent_floquet_bisection() {
    let bin = example();
    // The first-order theory gives 4 zeta = 0.04.
    let want = mathieu_threshold();
    assert!((want - 0.04).abs() < 1e-3, "first-order check: {want}");
    let t = json(
        &bin,
        &[
            "threshold",
            "--model",
            "mathieu",
            "--frequency-hz",
            "2",
            "--method",
            "floquet",
            "--amplitude-max",
            "0.2",
            "--relative-tolerance",
            "1e-9",
            "--steps-per-period",
            "2048",
            "--format",
            "json",
        ],
    );
    let got = t["threshold_amplitude_m"].as_f64().expect("a threshold");
    // Two RK4 monodromies (4000 and >= 2048 steps per period) agree to
    // ~1e-9 in the multiplier; 1e-6 relative in the amplitude is far
    // above that and far below the 2e-5 of the first-order formula.
    assert!(rel(got, want) < 1e-6, "{got} vs {want}");
    assert_eq!(t["outcome"], "found");
    assert_eq!(t["excitation"]["input"], "u");
    // The orbit at the threshold (the oscillator's rest, a model without
    // sway states) carries its shooting residual, at most the documented
    // relative tolerance 1e-12 of the shooting.
    let floquet = &t["floquet"];
    assert_eq!(t["settings"]["shooting_tolerance"].as_f64(), Some(1e-12));
    let relative = floquet["orbit_relative_residual"]
        .as_f64()
        .expect("a relative residual");
    assert!(floquet["orbit_residual"].as_f64().is_some(), "{floquet}");
    assert!((0.0..=1e-12).contains(&relative), "{floquet}");
}

#[test]
fn a_renamed_car_body_gets_the_built_in_numbers() {
    let bin = example();
    let carbody = PathBuf::from(env!("CARGO_BIN_EXE_carbody"));
    // tune: the renamed model's kz against the built-in preset's k_z,
    // solved by the preset's own bisection.
    let t = json(
        &bin,
        &[
            "tune",
            "--model",
            "sway-body",
            "--param",
            "kz",
            "--ratio",
            "2",
            "--mode",
            "2",
            "--mode",
            "1",
            "--format",
            "json",
        ],
    );
    let p = json(
        &carbody,
        &["params", "--model", "three-dof", "--preset", "tuned"],
    );
    let kz = t["value"].as_f64().expect("value");
    let k_z = p["k_z"].as_f64().expect("k_z");
    // Two bisections to 1e-12 of the same root.
    assert!(rel(kz, k_z) < 1e-9, "{kz} vs {k_z}");
    assert!(rel(t["ratio"].as_f64().expect("ratio"), 2.0) < 1e-9);
    // modes: the same frequencies and damping in the same order.
    let mine = json(
        &bin,
        &[
            "modes",
            "--model",
            "sway-body",
            "--preset",
            "tuned",
            "--format",
            "json",
        ],
    );
    let built = json(
        &carbody,
        &[
            "modes",
            "--model",
            "three-dof",
            "--preset",
            "tuned",
            "--format",
            "json",
        ],
    );
    for (a, b) in mine["modes"]
        .as_array()
        .expect("modes")
        .iter()
        .zip(built["modes"].as_array().expect("modes"))
    {
        for key in ["frequency_hz", "damped_frequency_hz", "damping_ratio"] {
            let (x, y) = (a[key].as_f64().expect(key), b[key].as_f64().expect(key));
            assert!(rel(x, y) < 1e-9, "{key}: {x} vs {y}");
        }
        // The roles give the same labels and sway radii as the built-in
        // model's.
        assert_eq!(a["label"], b["label"]);
        assert_eq!(a["sway_kind"], b["sway_kind"]);
        match (a["sway_radius_m"].as_f64(), b["sway_radius_m"].as_f64()) {
            (Some(x), Some(y)) => assert!(rel(x, y) < 1e-9, "rho: {x} vs {y}"),
            (x, y) => assert_eq!(x, y),
        }
    }
    let two = &mine["two_to_one"];
    assert!(
        rel(two["ratio"].as_f64().expect("ratio"), 2.0) < 1e-9,
        "{two}"
    );
    // threshold: the Floquet threshold at the tuned bounce frequency.
    let args = |model: &'static str| {
        vec![
            "threshold",
            "--model",
            model,
            "--preset",
            "tuned",
            "--method",
            "floquet",
            "--frequency-hz",
            "1.0194130127711776",
            "--format",
            "json",
        ]
    };
    let mine = json(&bin, &args("sway-body"));
    let built = json(&carbody, &args("three-dof"));
    let (x, y) = (
        mine["threshold_amplitude_m"].as_f64().expect("threshold"),
        built["threshold_amplitude_m"].as_f64().expect("threshold"),
    );
    // Same equations, same search: equal to the bisection's tolerance.
    assert!(rel(x, y) < 1e-6, "{x} vs {y}");
    assert_eq!(mine["outcome"], built["outcome"]);
    assert_eq!(mine["floquet"]["unstable_block"], "sway");
    let (x, y) = (
        mine["sway"]["rho_m"].as_f64().expect("rho"),
        built["sway"]["rho_m"].as_f64().expect("rho"),
    );
    assert!(rel(x, y) < 1e-9, "{x} vs {y}");
}

#[test]
fn a_user_command_line_refuses_bad_input_with_exit_code_2() {
    let bin = example();
    for args in [
        vec!["modes", "--model", "no-such-model"],
        vec!["modes", "--model", "mathieu", "--preset", "tuned"],
        vec!["modes", "--model", "mathieu", "--set", "k9=1"],
        vec![
            "tune", "--model", "mathieu", "--param", "k0", "--ratio", "2", "--mode", "1",
        ],
        vec![
            "threshold",
            "--model",
            "mathieu",
            "--frequency-hz",
            "2",
            "--input",
            "v",
        ],
        vec![
            "threshold",
            "--model",
            "mathieu",
            "--frequency-hz",
            "2",
            "--speed-kmh",
            "250",
        ],
        vec!["reproduce"],
    ] {
        let (code, _, err) = run(&bin, &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(!err.trim().is_empty(), "{args:?}: no message");
    }
}

#[test]
fn continuation_of_a_user_model_locates_the_mathieu_period_doubling() {
    let bin = example();
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("cont");
    let out_s = out.to_str().expect("utf-8 path");
    let c = json(
        &bin,
        &[
            "continue",
            "--model",
            "mathieu",
            "--param",
            "amplitude",
            "--frequency-hz",
            "2",
            "--from",
            "0.01",
            "--to",
            "0.1",
            "--output",
            out_s,
            "--format",
            "json",
        ],
    );
    let want = mathieu_threshold();
    let pd: Vec<f64> = c["bifurcations"]
        .as_array()
        .expect("bifurcations")
        .iter()
        .filter(|b| b["kind"] == "period-doubling")
        .map(|b| b["parameter"].as_f64().expect("parameter"))
        .collect();
    assert_eq!(pd.len(), 1, "{}", c["bifurcations"]);
    // Two RK4 monodromies of the same equation: see the threshold test.
    assert!(rel(pd[0], want) < 1e-6, "{} vs {want}", pd[0]);
    assert_eq!(c["stop"]["kind"], "range-left");
    for f in [
        "points.csv",
        "continuation.json",
        "diagram_x.svg",
        "diagram_x.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn a_renamed_car_body_draws_the_built_in_chart() {
    let bin = example();
    let carbody = PathBuf::from(env!("CARGO_BIN_EXE_carbody"));
    let dir = tempfile::tempdir().expect("tempdir");
    let chart = |b: &PathBuf, model: &str, sub: &str| -> String {
        let out = dir.path().join(sub);
        let out_s = out.to_str().expect("utf-8 path").to_owned();
        let (code, _, err) = run(
            b,
            &[
                "chart",
                "--model",
                model,
                "--preset",
                "tuned",
                "--frequency-hz",
                "1.01:1.03:3",
                "--amplitude",
                "0:0.01:3",
                "--output",
                &out_s,
            ],
        );
        assert_eq!(code, 0, "{err}");
        std::fs::read_to_string(out.join("chart.csv")).expect("chart.csv")
    };
    let mine = chart(&bin, "sway-body", "mine");
    let built = chart(&carbody, "three-dof", "built");
    let cells = |t: &str| -> Vec<(f64, bool)> {
        t.lines()
            .skip(1)
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                (c[2].parse().expect("multiplier"), c[4] == "true")
            })
            .collect()
    };
    let (a, b) = (cells(&mine), cells(&built));
    assert_eq!(a.len(), 9);
    assert_eq!(mine.lines().next(), built.lines().next());
    for ((x, sx), (y, sy)) in a.iter().zip(&b) {
        // The same equations under other names; the tuned kz of each
        // preset comes from its own bisection (3e-13 apart).
        assert!(rel(*x, *y) < 1e-9, "{x} vs {y}");
        assert_eq!(sx, sy);
    }
    assert!(a.iter().any(|c| !c.1), "the grid reaches into the tongue");
}

/// `sweep` of a user model: the quarter car's steady first harmonics
/// over frequency against the closed-form frequency response.
#[test]
fn quarter_car_sweep_reaches_the_closed_form_steady_state() {
    let bin = example();
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("sweep");
    let (code, _, err) = run(
        &bin,
        &[
            "sweep",
            "--model",
            "quarter-car",
            "--over",
            "frequency",
            "--from",
            "0.5",
            "--to",
            "6",
            "--steps",
            "4",
            "--amplitude",
            "0.01",
            "--direction",
            "both",
            "--dt-s",
            "1e-3",
            "--min-time-s",
            "30",
            "--max-time-s",
            "200",
            "--rel-tol",
            "1e-10",
            "--output",
            out.to_str().expect("utf-8 path"),
        ],
    );
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(out.join("sweep.csv")).expect("sweep.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (cf, czs, czu, cconv) = (
        col("frequency_hz"),
        col("z_s_h1"),
        col("z_u_h1"),
        col("converged"),
    );
    let (ms, mu, ks, cs, kt) = (400.0f64, 40.0f64, 20_000.0f64, 1_500.0f64, 200_000.0f64);
    let mut rows = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let num = |i: usize| cells[i].parse::<f64>().expect("number");
        let f = num(cf);
        let w = 2.0 * std::f64::consts::PI * f;
        let (sr, si) = (ks, w * cs);
        let (a_r, a_i) = (sr - w * w * ms, si);
        let (d_r, d_i) = (sr + kt - w * w * mu, si);
        let det_r = a_r * d_r - a_i * d_i - (sr * sr - si * si);
        let det_i = a_r * d_i + a_i * d_r - 2.0 * sr * si;
        let det = (det_r * det_r + det_i * det_i).sqrt();
        let hs = 0.01 * kt * (sr * sr + si * si).sqrt() / det;
        let hu = 0.01 * kt * (a_r * a_r + a_i * a_i).sqrt() / det;
        assert_eq!(cells[cconv], "true", "{line}");
        // RK4 at 1 ms has a phase error of order (w dt)^4 / 120 < 1e-9
        // here; after 30 s the transients (decay rates above 1.5 1/s)
        // have fallen below 1e-19 of the start. The window harmonic of a
        // sampled sine is exact up to the sampling, so 1e-6 is generous.
        assert!(
            rel(num(czs), hs) < 1e-6,
            "z_s at {f} Hz: {} vs {hs}",
            num(czs)
        );
        assert!(
            rel(num(czu), hu) < 1e-6,
            "z_u at {f} Hz: {} vs {hu}",
            num(czu)
        );
        rows += 1;
    }
    assert_eq!(rows, 8, "4 frequencies up and down");
    let meta: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).expect("json"))
            .expect("sweep.json parses");
    assert_eq!(meta["excitation"]["input"], "road");
    assert_eq!(meta["points"], 8);
    assert!(out.join("sweep_z_s.svg").exists());
}

/// `study` of a user model: the Mathieu oscillator's Floquet threshold
/// against its damping, each point against a hand-written bisection.
#[test]
fn mathieu_study_follows_an_independent_threshold_per_damping() {
    let bin = example();
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("study");
    let (c1, c2) = (MATHIEU_C, 2.0 * MATHIEU_C);
    let vary = format!("c={c1}:{c2}:2");
    let (code, _, err) = run(
        &bin,
        &[
            "study",
            "--model",
            "mathieu",
            "--vary",
            &vary,
            "--frequency-hz",
            "2",
            "--method",
            "floquet",
            "--amplitude-max-m",
            "0.2",
            "--relative-tolerance",
            "1e-9",
            "--steps-per-period",
            "2048",
            "--output",
            out.to_str().expect("utf-8 path"),
        ],
    );
    assert_eq!(code, 0, "{err}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).expect("json"))
            .expect("study.json parses");
    let points = v["points"].as_array().expect("points");
    assert_eq!(points.len(), 2);
    for (p, c) in points.iter().zip([c1, c2]) {
        let got = p["threshold_amplitude"].as_f64().expect("a threshold");
        let want = mathieu_threshold_damped(c);
        // As in the threshold test: two RK4 monodromies agree to ~1e-9.
        assert!(rel(got, want) < 1e-6, "c = {c}: {got} vs {want}");
        assert_eq!(p["outcome"], "found");
    }
    // The first-order theory: A_c = 4 zeta = 2 c / sqrt(k0 m), to 1e-3.
    let first = points[1]["threshold_amplitude"].as_f64().expect("number");
    assert!((first - 0.08).abs() < 2e-3, "{first}");
    assert_eq!(v["vary"]["name"], "c");
}

/// `threshold --method mms` of user models, from the first-order theory
/// of the 2:1 finder: the Mathieu oscillator's closed form `A_c = 4 zeta`
/// (a one-mode parametric resonance at `f = 2 f0`), and the renamed car
/// body's 2:1 pair against the built-in car body's Eq. 39, a different
/// derivation (the car-body coefficients of Eq. 16 in closed form, not
/// the modal quadratics of the generated equations).
#[test]
fn mms_thresholds_of_user_models_match_the_closed_forms() {
    let bin = example();
    let t = json(
        &bin,
        &[
            "threshold",
            "--model",
            "mathieu",
            "--frequency-hz",
            "2",
            "--method",
            "mms",
            "--format",
            "json",
        ],
    );
    // zeta = c / (2 sqrt(k0 m)) = 0.01; f = 2 f0 exactly, so S = 0. The
    // modal damping comes from a 2 x 2 eigen-solve: 1e-9 is far above
    // its rounding.
    let zeta = MATHIEU_C / (2.0 * 39.47841760435743f64.sqrt());
    let got = t["threshold_amplitude_m"].as_f64().expect("a threshold");
    assert!(rel(got, 4.0 * zeta) < 1e-9, "{got} vs {}", 4.0 * zeta);
    assert_eq!(t["mms"]["theory"], "parametric");
    let f = "1.0194130127711776";
    let user = json(
        &bin,
        &[
            "threshold",
            "--model",
            "sway-body",
            "--preset",
            "tuned",
            "--frequency-hz",
            f,
            "--method",
            "mms",
            "--format",
            "json",
        ],
    );
    let carbody = PathBuf::from(env!("CARGO_BIN_EXE_carbody"));
    let builtin = json(
        &carbody,
        &[
            "threshold",
            "--model",
            "three-dof",
            "--preset",
            "tuned",
            "--frequency-hz",
            f,
            "--method",
            "mms",
            "--format",
            "json",
        ],
    );
    let (a, b) = (
        user["threshold_amplitude_m"].as_f64().expect("a threshold"),
        builtin["threshold_amplitude_m"]
            .as_f64()
            .expect("a threshold"),
    );
    // Both first-order results of the same quadratic coupling; they
    // differ only by the rounding of two eigen-solves (~1e-13 seen).
    assert!(rel(a, b) < 1e-9, "{a} vs {b}");
    assert_eq!(user["mms"]["theory"], "pair");
}

/// The critical Floquet vector tells what loses stability: the Mathieu
/// oscillator's one DOF; for the renamed car body the lateral and roll
/// DOFs only (on the periodic response without sway the bounce decouples
/// from the sway block, so the sway's critical vector has no bounce),
/// lateral first (the sway radius is about 14 m/rad), with the roll's
/// share of an independently computed critical vector.
#[test]
fn the_critical_floquet_vector_names_the_unstable_dofs() {
    let bin = example();
    let t = json(
        &bin,
        &[
            "threshold",
            "--model",
            "mathieu",
            "--frequency-hz",
            "2",
            "--method",
            "floquet",
            "--amplitude-max",
            "0.2",
            "--format",
            "json",
        ],
    );
    let dofs = t["floquet"]["critical_dofs"]
        .as_array()
        .expect("critical dofs");
    assert_eq!(dofs.len(), 1);
    assert_eq!(dofs[0]["dof"], "x");
    let s = json(
        &bin,
        &[
            "threshold",
            "--model",
            "sway-body",
            "--preset",
            "tuned",
            "--frequency-hz",
            "1.0194130127711776",
            "--method",
            "floquet",
            "--format",
            "json",
        ],
    );
    let dofs = s["floquet"]["critical_dofs"]
        .as_array()
        .expect("critical dofs");
    let names: Vec<&str> = dofs
        .iter()
        .map(|d| d["dof"].as_str().expect("name"))
        .collect();
    assert_eq!(names, ["lat", "phi"], "{dofs:?}");
    assert_eq!(dofs[0]["share"].as_f64(), Some(1.0), "{dofs:?}");
    // The roll's share against an independent one: the critical vector
    // of the sway block's monodromy of the hand-written Eq. 13, on the
    // same RK4 grid (the default 256 steps a period) at the amplitude of
    // the vector's monodromy (the upper end of the bracket). The two
    // differ by rounding and the shooting tolerance of the program's
    // periodic orbit (1e-12), divided by the gap between the critical
    // multiplier (-1) and its partner of the lightly damped lower sway
    // (about -0.98, the pair's product being e^(-2 zeta w T) with zeta
    // 0.0026): below 1e-10, so 1e-9.
    let amplitude = s["bracket_m"][1].as_f64().expect("bracket");
    let f = s["frequency_hz"].as_f64().expect("frequency");
    let steps = s["settings"]["steps_per_period"]
        .as_u64()
        .and_then(|n| usize::try_from(n).ok())
        .expect("steps per period");
    let p = carbody::presets::three_dof("tuned").expect("tuned").params;
    let r = sway_floquet_vector(&p, f, amplitude, steps);
    let [y, th, yd, thd] = r.vector;
    let reference = (th * th + thd * thd) / (y * y + yd * yd);
    let share = dofs[1]["share"].as_f64().expect("share");
    assert!(
        rel(share, reference) < 1e-9,
        "roll share {share} against {reference}"
    );
    assert!((r.multiplier + 1.0).abs() < 1e-5, "{r:?}");
    // Why the share is not 1 / rho^2 (a ratio of 9.98, not the sway
    // radius of 14.04 m): the vector is a state, positions and rates.
    // The Floquet solution's harmonics at f/2 stand in the sway mode's
    // ratio, lateral / roll = rho (to the small phase of the damping),
    // but its roll also carries a harmonic at 3 f / 2 of 14 % (the
    // parametric term 8 a b^2 z theta of Eq. 13 makes it of f and f/2;
    // the lateral has 0.1 %), which enters the roll rate three times
    // over: the rate's share is twice the positions'.
    let rho = crate::common::lower_sway_radius(&p);
    assert!(rel(r.lateral[0] / r.roll[0], rho) < 0.02, "{r:?} rho {rho}");
    assert!(r.roll[1] > 0.1 * r.roll[0], "{r:?}");
    assert!(r.lateral[1] < 0.01 * r.lateral[0], "{r:?}");
    assert!(share > 1.5 / (rho * rho), "{share} against 1/rho^2");
    let (position, rate) = (y / th, yd / thd);
    assert!(rel(position, rho) < 0.1 && rate < 0.7 * rho, "{r:?}");
}

/// The critical Floquet vector of the sway block and the harmonics of
/// its Floquet solution over one period.
#[derive(Debug)]
struct SwayFloquet {
    /// The multiplier of largest modulus (real here).
    multiplier: f64,
    /// Its eigenvector `(v_y, v_theta, v_y', v_theta')`, unit length.
    vector: [f64; 4],
    /// Amplitudes of the harmonics at f/2, 3 f/2 and 5 f/2 of `y_c` along
    /// the solution from the vector (anti-periodic over the period, so
    /// only odd harmonics of f/2 and one period determines them).
    lateral: [f64; 3],
    /// The same of `theta_c`.
    roll: [f64; 3],
}

/// The critical Floquet vector of the lateral-roll block of the tuned
/// 3-DOF about its forced bounce under `z0 = A cos(2 pi f t)`, from the
/// hand-written Eq. 13 (`common::eq13_rhs`, `common::eq13_jacobian`) with
/// RK4 of `n` steps a period: the bounce's periodic orbit by running 400
/// periods from rest (its transient falls by e^-140), then the 4 x 4
/// variational matrix of `(y_c, theta_c, y_c', theta_c')` over one period
/// beside the bounce, the stages of the matrix at the stages of the
/// bounce.
fn sway_floquet_vector(
    p: &carbody::models::ThreeDofParams,
    frequency_hz: f64,
    amplitude: f64,
    n: usize,
) -> SwayFloquet {
    use crate::common::{eq13_jacobian, eq13_rhs};
    use carbody::model_core::nalgebra::{Matrix4, Vector4};
    let w = 2.0 * std::f64::consts::PI * frequency_hz;
    let period = 1.0 / frequency_hz;
    let h = period / n as f64;
    let input = |t: f64| (amplitude * (w * t).cos(), -amplitude * w * (w * t).sin());
    let rhs = |t: f64, x: &[f64; 6]| {
        let (z0, z0d) = input(t);
        eq13_rhs(p, x, z0, z0d)
    };
    // The sway block of the Jacobian at the state x (rows y'', theta''
    // and the kinematic rows), in the order (y, theta, y', theta').
    let block = |t: f64, x: &[f64; 6]| {
        let j = eq13_jacobian(p, x, input(t).0);
        let idx = [1, 2, 4, 5];
        Matrix4::from_fn(|r, c| j[idx[r]][idx[c]])
    };
    let add = |a: &[f64; 6], k: &[f64; 6], s: f64| std::array::from_fn(|i| a[i] + s * k[i]);
    let mut x = [0.0; 6];
    for i in 0..400 * n {
        let t = (i % n) as f64 * h;
        let k1 = rhs(t, &x);
        let k2 = rhs(t + 0.5 * h, &add(&x, &k1, 0.5 * h));
        let k3 = rhs(t + 0.5 * h, &add(&x, &k2, 0.5 * h));
        let k4 = rhs(t + h, &add(&x, &k3, h));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    let mut m = Matrix4::<f64>::identity();
    let mut path = Vec::with_capacity(n);
    for i in 0..n {
        path.push(m);
        let t = i as f64 * h;
        let k1 = rhs(t, &x);
        let x2 = add(&x, &k1, 0.5 * h);
        let k2 = rhs(t + 0.5 * h, &x2);
        let x3 = add(&x, &k2, 0.5 * h);
        let k3 = rhs(t + 0.5 * h, &x3);
        let x4 = add(&x, &k3, h);
        let k4 = rhs(t + h, &x4);
        let m1 = block(t, &x) * m;
        let m2 = block(t + 0.5 * h, &x2) * (m + m1 * (0.5 * h));
        let m3 = block(t + 0.5 * h, &x3) * (m + m2 * (0.5 * h));
        let m4 = block(t + h, &x4) * (m + m3 * h);
        m += (m1 + m2 * 2.0 + m3 * 2.0 + m4) * (h / 6.0);
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    let mu = m
        .complex_eigenvalues()
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .expect("eigenvalues");
    assert!(
        mu.im.abs() < 1e-9 * mu.norm(),
        "a real critical multiplier: {mu}"
    );
    // The eigenvector: the null vector of M - mu I, the right singular
    // vector of its smallest singular value.
    let svd = (m - Matrix4::identity() * mu.re).svd(false, true);
    let v_t = svd.v_t.expect("v^T");
    let k = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(k, _)| k)
        .expect("singular values");
    let v: Vector4<f64> = v_t.row(k).transpose();
    // The solution q(t) = X(t) v at the step points of the period; the
    // harmonic at k f/2 over one period T of an anti-periodic function
    // (k odd): 2/n |sum q_j exp(-i pi k j / n)|.
    let q: Vec<Vector4<f64>> = path.iter().map(|x| x * v).collect();
    let harmonic = |c: usize, k: usize| {
        let (mut re, mut im) = (0.0, 0.0);
        for (j, x) in q.iter().enumerate() {
            let phase = std::f64::consts::PI * (k * j) as f64 / n as f64;
            re += x[c] * phase.cos();
            im += x[c] * phase.sin();
        }
        2.0 / n as f64 * re.hypot(im)
    };
    SwayFloquet {
        multiplier: mu.re,
        vector: [v[0], v[1], v[2], v[3]],
        lateral: [1, 3, 5].map(|k| harmonic(0, k)),
        roll: [1, 3, 5].map(|k| harmonic(1, k)),
    }
}
