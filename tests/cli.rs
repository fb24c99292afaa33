//! The `carbody` command end to end.

use std::path::Path;
use std::process::Command;

fn carbody() -> Command {
    Command::new(env!("CARGO_BIN_EXE_carbody"))
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = carbody().args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn simulate_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "simulate",
        "--model",
        "three-dof",
        "--preset",
        "paper",
        "--amplitude-m",
        "0.004",
        "--frequency-hz",
        "1.0",
        "--duration-s",
        "0.05",
        "--dt-s",
        "0.001",
        "--output",
        out,
    ];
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
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("run.csv");
    let out_s = out.to_str().expect("utf8");
    let (code, _, err) = run(&simulate_args(
        out_s,
        &["--every", "10", "--init", "y_c=0.001"],
    ));
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("theta_c=0.0001"),
        "initial state stated: {err}"
    );
    let text = std::fs::read_to_string(&out).expect("csv");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,z_c,y_c,theta_c,z_c_dot,y_c_dot,theta_c_dot")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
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
    let dir = tempfile::tempdir().expect("tempdir");
    let a = dir.path().join("rk4.csv");
    let b = dir.path().join("dp5.csv");
    let (ca, _, ea) = run(&simulate_args(a.to_str().expect("utf8"), &[]));
    let (cb, _, eb) = run(&simulate_args(
        b.to_str().expect("utf8"),
        &["--integrator", "dopri5"],
    ));
    assert_eq!((ca, cb), (0, 0), "{ea} {eb}");
    let last = |p: &Path| -> Vec<f64> {
        let t = std::fs::read_to_string(p).expect("csv");
        t.lines()
            .last()
            .expect("row")
            .split(',')
            .map(|v| v.parse().expect("number"))
            .collect()
    };
    let (ra, rb) = (last(&a), last(&b));
    for (x, y) in ra.iter().zip(&rb) {
        assert!((x - y).abs() <= 1e-8 * (1.0 + x.abs()), "{ra:?} vs {rb:?}");
    }
}

#[test]
fn params_prints_the_solved_tuned_kz() {
    let (code, out, err) = run(&[
        "params",
        "--model",
        "three-dof",
        "--preset",
        "tuned",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let kz = v["k_z"].as_f64().expect("k_z");
    assert!(kz > 1e5 && kz < 2e6, "{kz}");
    assert_eq!(v["a"].as_f64(), Some(4.13e6));
    let (code, out, _) = run(&["params", "--preset", "paper"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["k_z"].as_f64(), Some(2.526e5));
}

#[test]
fn a_params_file_overrides_some_parameters() {
    let dir = tempfile::tempdir().expect("tempdir");
    let f = dir.path().join("p.toml");
    std::fs::write(&f, "c_y = 15000.0\nk_arb = 1e6\n").expect("write");
    let (code, out, err) = run(&[
        "params",
        "--params",
        f.to_str().expect("utf8"),
        "--set",
        "b=1.1",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["c_y"].as_f64(), Some(15000.0));
    assert_eq!(v["k_arb"].as_f64(), Some(1e6));
    assert_eq!(v["b"].as_f64(), Some(1.1));
    assert_eq!(v["m_c"].as_f64(), Some(56000.0));
}

#[test]
fn the_toml_template_reads_back() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (code, toml_text, _) = run(&["params", "--preset", "tuned", "--format", "toml"]);
    assert_eq!(code, 0);
    let f = dir.path().join("tuned.toml");
    std::fs::write(&f, &toml_text).expect("write");
    let (code, a, err) = run(&[
        "params",
        "--preset",
        "paper",
        "--params",
        f.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, b, _) = run(&["params", "--preset", "tuned"]);
    assert_eq!(a, b);
}

/// Each bad input exits with 2, a one-line message naming the problem,
/// and leaves no output file.
#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("never.csv");
    let out_s = out.to_str().expect("utf8");
    let bad_toml = dir.path().join("bad.toml");
    std::fs::write(&bad_toml, "k_z = [1").expect("write");
    let unknown_key = dir.path().join("unknown.toml");
    std::fs::write(&unknown_key, "k_zz = 1.0").expect("write");
    let missing = dir.path().join("missing.toml");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            simulate_args(out_s, &["--preset", "tunde"]),
            "unknown preset `tunde`",
        ),
        (
            simulate_args(out_s, &["--set", "k_zz=1"]),
            "unknown parameter `k_zz`",
        ),
        (
            simulate_args(out_s, &["--set", "k_z"]),
            "expected NAME=VALUE",
        ),
        (simulate_args(out_s, &["--set", "k_z=abc"]), "not a number"),
        (
            simulate_args(out_s, &["--dt-s", "0"]),
            "`--dt-s` must be finite and positive",
        ),
        (
            simulate_args(out_s, &["--dt-s", "-1e-3"]),
            "`--dt-s` must be finite and positive",
        ),
        (
            simulate_args(out_s, &["--dt-s", "NaN"]),
            "`--dt-s` must be finite and positive",
        ),
        (
            simulate_args(out_s, &["--duration-s", "-1"]),
            "`--duration-s` must be finite and positive",
        ),
        (
            simulate_args(out_s, &["--amplitude-m", "0"]),
            "`--amplitude-m` must be finite and positive",
        ),
        (
            simulate_args(out_s, &["--amplitude-m", "inf"]),
            "`--amplitude-m` must be finite and positive",
        ),
        (
            simulate_args(out_s, &["--init", "theta=1"]),
            "unknown state `theta`",
        ),
        (
            simulate_args(out_s, &["--params", bad_toml.to_str().expect("utf8")]),
            "malformed TOML",
        ),
        (
            simulate_args(out_s, &["--params", unknown_key.to_str().expect("utf8")]),
            "unknown parameter `k_zz`",
        ),
        (
            simulate_args(out_s, &["--params", missing.to_str().expect("utf8")]),
            "cannot read",
        ),
        (
            simulate_args(out_s, &["--model", "nine-dof"]),
            "invalid value 'nine-dof'",
        ),
    ];
    for (args, want) in cases {
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: expected `{want}` in {err}");
        assert!(!out.exists(), "{args:?} left an output file");
    }
    // A one-line message for our own errors.
    let (_, _, err) = run(&simulate_args(out_s, &["--set", "k_zz=1"]));
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn a_diverging_run_fails_without_output() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("never.csv");
    // A negative roll stiffness large enough to make the roll unstable:
    // the response grows without bound.
    let (code, _, err) = run(&[
        "simulate",
        "--amplitude-m",
        "0.01",
        "--frequency-hz",
        "1",
        "--duration-s",
        "200",
        "--dt-s",
        "0.01",
        "--set",
        "g=2000",
        "--output",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("non-finite state"), "{err}");
    assert!(!out.exists());
}
