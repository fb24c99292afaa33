//! The `carbody` command end to end.

use std::path::Path;

use crate::cli_support::{
    argv, argv_with, assert_one_line, json, run_expecting, run_ok, run_refused, tempdir, utf8, Csv,
};

fn simulate_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = argv_with(
        "simulate --model three-dof --preset paper --amplitude-m 0.004 --frequency-hz 1.0 \
         --duration-s 0.05 --dt-s 0.001 --output",
        &[out],
    );
    // A flag already present takes the new value; others are appended.
    let mut i = 0;
    while i < extra.len() {
        let flag = extra[i];
        let value = extra.get(i + 1).copied();
        match (v.iter().position(|a| *a == flag), value) {
            (Some(k), Some(val)) if flag != "--set" && flag != "--init" => {
                v[k + 1] = val;
            }
            _ => {
                v.push(flag);
                if let Some(val) = value {
                    v.push(val);
                }
            }
        }
        i += 2;
    }
    v
}

#[test]
fn simulate_writes_the_documented_csv() {
    let dir = tempdir();
    let out = dir.path().join("run.csv");
    let (_, err) = run_ok(&simulate_args(
        utf8(&out),
        &["--every", "10", "--init", "y_c=0.001"],
    ));
    assert!(
        err.contains("theta_c=0.0001"),
        "initial state stated: {err}"
    );
    let csv = Csv::read(&out);
    assert_eq!(csv.header, "t,z_c,y_c,theta_c,z_c_dot,y_c_dot,theta_c_dot");
    let rows = csv.numbers();
    // 50 steps, a row every 10: t = 0, 0.01, ..., 0.05.
    assert_eq!(rows.len(), 6);
    assert_eq!(rows[0], vec![0.0, 0.0, 0.001, 1e-4, 0.0, 0.0, 0.0]);
    assert!((rows[5][0] - 0.05).abs() < 1e-15);
    // The input z0 = A cos(w t) starts at its amplitude: the car body is
    // pulled upward from rest.
    assert!(rows[1][1] > 0.0);
}

#[test]
fn simulate_with_dopri5_agrees_with_rk4() {
    let dir = tempdir();
    let a = dir.path().join("rk4.csv");
    let b = dir.path().join("dp5.csv");
    run_ok(&simulate_args(utf8(&a), &[]));
    run_ok(&simulate_args(utf8(&b), &["--integrator", "dopri5"]));
    let last = |p: &Path| Csv::read(p).numbers().pop().expect("row");
    let (ra, rb) = (last(&a), last(&b));
    for (x, y) in ra.iter().zip(&rb) {
        assert!((x - y).abs() <= 1e-8 * (1.0 + x.abs()), "{ra:?} vs {rb:?}");
    }
}

/// The tuned `k_z` against an independent solution of the 2:1
/// condition of the hand-written Eq. 13 linearized at rest: the bounce
/// `w_b^2 = 4 k_z / m_c` and the lower root of the lateral-roll pair
/// `M = diag(m_c, J)`,
/// `K = [[4 k_y, -4 k_y h], [-4 k_y h, 4 k_z b^2 + 4 k_y h^2 - m_c g h + 2 k]]`
/// in closed form, `w_b = 2 w_s` bisected on `k_z` to 1e-14. Both sides
/// solve the same condition to rounding (the program's bisection stops at
/// 1e-15 in `ln k_z`, its eigen-solve is good to some 1e-14), so 1e-9
/// relative excludes any other reading of the equations (a factor in
/// `K` changes the root by far more) with a wide margin.
#[test]
fn params_prints_the_solved_tuned_kz() {
    let v = json(&argv(
        "params --model three-dof --preset tuned --format json",
    ));
    let kz = v["k_z"].as_f64().expect("k_z");
    let p = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let (mc, j, h, b, ky, k, g) = (
        p("m_c"),
        p("j_cx"),
        p("h"),
        p("b"),
        p("k_y"),
        p("k_arb"),
        p("g"),
    );
    let residual = |kz: f64| {
        let wb2 = 4.0 * kz / mc;
        // Lower eigenvalue of M^-1 K for the lateral-roll pair.
        let (a11, a12) = (4.0 * ky / mc, -4.0 * ky * h / mc);
        let (a21, a22) = (
            -4.0 * ky * h / j,
            (4.0 * kz * b * b + 4.0 * ky * h * h - mc * g * h + 2.0 * k) / j,
        );
        let (tr, det) = (a11 + a22, a11 * a22 - a12 * a21);
        let ws2 = 0.5 * (tr - (tr * tr - 4.0 * det).sqrt());
        wb2.sqrt() - 2.0 * ws2.sqrt()
    };
    let (mut lo, mut hi) = (1e4, 1e7);
    assert!(residual(lo) < 0.0 && residual(hi) > 0.0, "not bracketed");
    while hi - lo > 1e-14 * hi {
        let mid = 0.5 * (lo + hi);
        if residual(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let expected = 0.5 * (lo + hi);
    println!("tuned k_z {kz} N/m, independent {expected} N/m");
    assert!(
        (kz - expected).abs() < 1e-9 * expected,
        "{kz} vs {expected}"
    );
    assert_eq!(v["a"].as_f64(), Some(4.13e6));
    let v = json(&argv("params --preset paper"));
    assert_eq!(v["k_z"].as_f64(), Some(2.526e5));
}

#[test]
fn a_params_file_overrides_some_parameters() {
    let dir = tempdir();
    let f = dir.path().join("p.toml");
    std::fs::write(&f, "c_y = 15000.0\nk_arb = 1e6\n").expect("write");
    let v = json(&argv_with("params --set b=1.1 --params", &[utf8(&f)]));
    assert_eq!(v["c_y"].as_f64(), Some(15000.0));
    assert_eq!(v["k_arb"].as_f64(), Some(1e6));
    assert_eq!(v["b"].as_f64(), Some(1.1));
    assert_eq!(v["m_c"].as_f64(), Some(56000.0));
}

#[test]
fn the_toml_template_reads_back() {
    let dir = tempdir();
    let (toml_text, _) = run_ok(&argv("params --preset tuned --format toml"));
    let f = dir.path().join("tuned.toml");
    std::fs::write(&f, &toml_text).expect("write");
    let (a, _) = run_ok(&argv_with("params --preset paper --params", &[utf8(&f)]));
    let (b, _) = run_ok(&argv("params --preset tuned"));
    assert_eq!(a, b);
}

/// Each bad input exits with 2, a one-line message naming the problem,
/// and leaves no output file.
#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempdir();
    let out = dir.path().join("never.csv");
    let bad_toml = dir.path().join("bad.toml");
    std::fs::write(&bad_toml, "k_z = [1").expect("write");
    let unknown_key = dir.path().join("unknown.toml");
    std::fs::write(&unknown_key, "k_zz = 1.0").expect("write");
    let missing = dir.path().join("missing.toml");
    let positive = |flag: &str| format!("`{flag}` must be finite and positive");
    let cases: Vec<(Vec<&str>, String)> = vec![
        (argv("--preset tunde"), "unknown preset `tunde`".into()),
        (argv("--set k_zz=1"), "unknown parameter `k_zz`".into()),
        (argv("--set k_z"), "expected NAME=VALUE".into()),
        (argv("--set k_z=abc"), "not a number".into()),
        (argv("--dt-s 0"), positive("--dt-s")),
        (argv("--dt-s -1e-3"), positive("--dt-s")),
        (argv("--dt-s NaN"), positive("--dt-s")),
        (argv("--duration-s -1"), positive("--duration-s")),
        (argv("--amplitude-m 0"), positive("--amplitude-m")),
        (argv("--amplitude-m inf"), positive("--amplitude-m")),
        (argv("--init theta=1"), "unknown state `theta`".into()),
        (vec!["--params", utf8(&bad_toml)], "malformed TOML".into()),
        (
            vec!["--params", utf8(&unknown_key)],
            "unknown parameter `k_zz`".into(),
        ),
        (vec!["--params", utf8(&missing)], "cannot read".into()),
        (argv("--model nine-dof"), "invalid value 'nine-dof'".into()),
        // Sizes are bounded before any work starts, the limit stated.
        (
            argv("--duration-s 1e6 --dt-s 1e-6"),
            "time steps (`--duration-s` / `--dt-s`): 1e12 requested".into(),
        ),
        // With an estimate of the time: 1e12 steps at 40 ns = 4e4 s.
        (
            argv("--duration-s 1e6 --dt-s 1e-6"),
            "at least 11.1 h of computing".into(),
        ),
        (
            argv("--frequency-hz 0.5:2.5:100000000000"),
            "would take 800 GB of memory".into(),
        ),
        (
            argv("--duration-s 1e4 --dt-s 1e-3"),
            "output rows (`--duration-s` / `--dt-s` / `--every`): 1e7 requested".into(),
        ),
        (argv("--dt-s 1e-300"), "above the limit of 1e9".into()),
        (
            argv("--integrator dopri5 --max-steps 0"),
            "`--max-steps` must be at least 1".into(),
        ),
    ];
    for (extra, want) in cases {
        let args = simulate_args(utf8(&out), &extra);
        run_refused(&args, &want);
        assert!(!out.exists(), "{args:?} left an output file");
    }
    // A one-line message for our own errors.
    let (_, err) = run_expecting(2, &simulate_args(utf8(&out), &["--set", "k_zz=1"]));
    assert_one_line(&err);
}

/// Reaching the step limit of an adaptive method fails the run (exit 1)
/// with the limit's name and value, and writes nothing; with enough
/// steps the same run succeeds.
#[test]
fn the_step_limit_of_an_adaptive_run_is_a_failure() {
    let dir = tempdir();
    let out = dir.path().join("never.csv");
    for integrator in ["dopri5", "rodas4"] {
        let args = simulate_args(
            utf8(&out),
            &[
                "--integrator",
                integrator,
                "--max-steps",
                "3",
                "--duration-s",
                "2",
            ],
        );
        let (_, err) = run_expecting(1, &args);
        assert!(
            err.contains("step limit `--max-steps` = 3 reached"),
            "{err}"
        );
        // One error line (after the note on the initial state).
        let errors = err.lines().filter(|l| l.contains("error")).count();
        assert_eq!(errors, 1, "{err}");
        assert!(!out.exists(), "{integrator} left an output file");
        let enough = simulate_args(
            utf8(&out),
            &["--integrator", integrator, "--duration-s", "2"],
        );
        run_ok(&enough);
        assert!(out.exists());
        std::fs::remove_file(&out).expect("remove");
    }
}

#[test]
fn a_diverging_run_fails_without_output() {
    let dir = tempdir();
    let out = dir.path().join("never.csv");
    // A negative roll stiffness large enough to make the roll unstable:
    // the response grows without bound.
    let (_, err) = run_expecting(
        1,
        &argv_with(
            "simulate --amplitude-m 0.01 --frequency-hz 1 --duration-s 200 --dt-s 0.01 \
             --set g=2000 --output",
            &[utf8(&out)],
        ),
    );
    assert!(err.contains("non-finite state"), "{err}");
    assert!(!out.exists());
}
