//! `carbody simulate --model ten-dof` and `carbody compare` end to end.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_carbody"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn ten_dof_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "simulate",
        "--model",
        "ten-dof",
        "--preset",
        "paper",
        "--duration-s",
        "0.05",
        "--dt-s",
        "0.001",
        "--output",
        out,
    ];
    v.extend_from_slice(extra);
    v
}

const SINE: [&str; 6] = [
    "--speed-kmh",
    "250",
    "--frequency-hz",
    "2.5",
    "--amplitude-m",
    "0.02",
];

#[test]
fn simulate_ten_dof_writes_the_documented_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("run.csv");
    let out_s = out.to_str().expect("utf8");
    let mut extra = SINE.to_vec();
    extra.extend(["--every", "10"]);
    let (code, _, err) = run(&ten_dof_args(out_s, &extra));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("theta_c=0.0001"), "initial state: {err}");
    assert!(err.contains("L_r = 27.778 m"), "track: {err}");
    let text = std::fs::read_to_string(&out).expect("csv");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    let names: Vec<&str> = header.split(',').collect();
    assert_eq!(names.len(), 21);
    assert_eq!(names[0], "t");
    assert_eq!(names[1], "z_b1");
    assert_eq!(names[10], "theta_c");
    assert_eq!(names[11], "z_b1_dot");
    assert_eq!(names[20], "theta_c_dot");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), 6);
    assert_eq!(rows[0][10], 1e-4);
    // At first the mean input under bogie 1, (z_t1 + z_t2) / 2 =
    // A0 cos(beta_1 / 2) sin(w t - beta_1 / 2), is negative: it moves down.
    assert!(rows[1][1] < 0.0);
}

#[test]
fn the_wavelength_and_the_in_phase_limit_are_accepted() {
    let dir = tempfile::tempdir().expect("tempdir");
    let a = dir.path().join("a.csv");
    let (code, _, err) = run(&ten_dof_args(
        a.to_str().expect("utf8"),
        &[
            "--speed-kmh",
            "250",
            "--wavelength-m",
            "28.74",
            "--amplitude-m",
            "0.02",
        ],
    ));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("f = 2.4163 Hz"), "{err}");
    let b = dir.path().join("b.csv");
    let (code, _, err) = run(&ten_dof_args(
        b.to_str().expect("utf8"),
        &[
            "--in-phase",
            "--frequency-hz",
            "2.5",
            "--amplitude-m",
            "0.02",
        ],
    ));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("in phase"), "{err}");
}

#[test]
fn a_track_profile_drives_the_ten_dof() {
    let dir = tempfile::tempdir().expect("tempdir");
    let profile = dir.path().join("track.csv");
    let mut csv = String::from("distance_m,irregularity_m\n");
    for i in 0..=400 {
        let s = 0.1 * f64::from(i);
        csv.push_str(&format!("{s},{}\n", 0.005 * (0.3 * s).sin()));
    }
    std::fs::write(&profile, csv).expect("write");
    let out = dir.path().join("run.csv");
    let (code, _, err) = run(&ten_dof_args(
        out.to_str().expect("utf8"),
        &[
            "--speed-kmh",
            "36",
            "--track-profile",
            profile.to_str().expect("utf8"),
        ],
    ));
    assert_eq!(code, 0, "{err}");
    assert!(out.exists());
}

/// Each bad input exits with 2, a one-line message naming the problem,
/// and leaves no output file.
#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("never.csv");
    let out_s = out.to_str().expect("utf8");
    let bad_profile = dir.path().join("bad.csv");
    std::fs::write(&bad_profile, "s,r\n0,0\n1,oops\n").expect("write");
    let short_profile = dir.path().join("short.csv");
    std::fs::write(&short_profile, "0,0\n20.7,0\n").expect("write");
    let bad = bad_profile.to_str().expect("utf8");
    let short = short_profile.to_str().expect("utf8");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            ten_dof_args(out_s, &["--frequency-hz", "2.5", "--amplitude-m", "0.02"]),
            "`--speed-kmh` is required",
        ),
        (
            ten_dof_args(out_s, &["--speed-kmh", "250", "--amplitude-m", "0.02"]),
            "`--frequency-hz` or `--wavelength-m`",
        ),
        (
            ten_dof_args(
                out_s,
                &[
                    "--speed-kmh",
                    "250",
                    "--frequency-hz",
                    "2.5",
                    "--wavelength-m",
                    "28",
                    "--amplitude-m",
                    "0.02",
                ],
            ),
            "not both",
        ),
        (
            ten_dof_args(
                out_s,
                &[
                    "--speed-kmh",
                    "-1",
                    "--frequency-hz",
                    "2.5",
                    "--amplitude-m",
                    "0.02",
                ],
            ),
            "`--speed-kmh` must be finite and positive",
        ),
        (
            ten_dof_args(
                out_s,
                &[
                    "--speed-kmh",
                    "250",
                    "--wavelength-m",
                    "0",
                    "--amplitude-m",
                    "0.02",
                ],
            ),
            "`--wavelength-m` must be finite and positive",
        ),
        (
            ten_dof_args(out_s, &["--speed-kmh", "36", "--track-profile", bad]),
            "line 3",
        ),
        (
            ten_dof_args(out_s, &["--speed-kmh", "36", "--track-profile", short]),
            "leaves the track profile",
        ),
        (
            ten_dof_args(
                out_s,
                &[
                    "--speed-kmh",
                    "36",
                    "--track-profile",
                    short,
                    "--amplitude-m",
                    "0.01",
                ],
            ),
            "cannot be used with `--track-profile`",
        ),
        (
            ten_dof_args(out_s, &[&SINE[..], &["--init", "theta=1"]].concat()),
            "unknown state `theta`",
        ),
        (
            ten_dof_args(out_s, &[&SINE[..], &["--set", "h=1"]].concat()),
            "unknown parameter `h`",
        ),
        (
            vec![
                "simulate",
                "--amplitude-m",
                "0.01",
                "--frequency-hz",
                "1",
                "--speed-kmh",
                "250",
                "--duration-s",
                "0.01",
                "--output",
                out_s,
            ],
            "`--speed-kmh` applies to the ten-dof model only",
        ),
    ];
    for (args, want) in cases {
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: expected `{want}` in {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left an output file");
    }
}

#[test]
fn params_prints_the_ten_dof_presets() {
    let (code, out, err) = run(&[
        "params", "--model", "ten-dof", "--preset", "tuned", "--format", "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["a"].as_f64(), Some(4.13e6));
    assert_eq!(v["c_y"].as_f64(), Some(15e3));
    assert_eq!(v["l_b"].as_f64(), Some(1.25));
}

#[test]
fn compare_reports_both_models_and_writes_fig11() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("cmp");
    let (code, stdout, err) = run(&[
        "compare",
        "--speed-kmh",
        "250",
        "--frequency-hz",
        "2.5",
        "--amplitude-m",
        "0.02",
        "--duration-s",
        "4",
        "--periods",
        "4",
        "--format",
        "json",
        "--output",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("json");
    let e = &v["excitation"];
    let l = e["wavelength_m"].as_f64().expect("wavelength");
    assert!((l - 27.7778).abs() < 1e-3, "{l}");
    assert_eq!(e["paper_wavelength_m"].as_f64(), Some(28.74));
    let lags = e["phase_lags_rad"].as_array().expect("lags");
    assert!((lags[2].as_f64().expect("f64") - 4.0715).abs() < 1e-4);
    for model in ["three_dof", "ten_dof"] {
        let z = v[model]["car_body_bounce_m"]["amplitude"]
            .as_f64()
            .expect("bounce");
        assert!(z > 1e-4 && z < 0.02, "{model}: {z}");
    }
    let lag = v["ten_dof"]["bogie_2_lag_behind_bogie_1_deg"]
        .as_f64()
        .expect("lag");
    assert!((0.0..360.0).contains(&lag), "{lag}");
    for f in [
        "compare.json",
        "three_dof.csv",
        "ten_dof.csv",
        "fig11_lateral.svg",
        "fig11_lateral.png",
        "fig11_bounce.svg",
        "fig11_bounce.png",
        "fig11_bogie_bounce.svg",
        "fig11_bogie_bounce.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The text report names the wavelengths side by side.
    let (code, text, err) = run(&[
        "compare",
        "--speed-kmh",
        "250",
        "--frequency-hz",
        "2.5",
        "--amplitude-m",
        "0.02",
        "--duration-s",
        "2",
        "--periods",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        text.contains("27.778 m (the paper prints 28.74 m)"),
        "{text}"
    );
    // Too short a run for the steady window is bad input.
    let (code, _, err) = run(&[
        "compare",
        "--speed-kmh",
        "250",
        "--frequency-hz",
        "2.5",
        "--amplitude-m",
        "0.02",
        "--duration-s",
        "1",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("shorter than the 10 periods"), "{err}");
}

#[test]
fn speed_wavelength_chart_of_the_ten_dof() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("chart");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_carbody"))
            .args(args)
            .output()
            .expect("runs")
    };
    let o = run(&[
        "chart",
        "--model",
        "ten-dof",
        "--preset",
        "paper",
        "--speed-kmh",
        "200:250:2",
        "--wavelength-m",
        "25:30:2",
        "--amplitude-m",
        "0.01",
        "--output",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(out.join("chart.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("speed_kmh,wavelength_m,max_multiplier,growth_rate_per_s,stable")
    );
    assert_eq!(lines.count(), 4);
    // The 3-DOF flags and the 10-DOF flags do not mix.
    let bad = dir.path().join("bad");
    for args in [
        vec![
            "chart",
            "--model",
            "ten-dof",
            "--frequency-hz",
            "1:2:2",
            "--amplitude-m",
            "0.01",
        ],
        vec![
            "chart",
            "--model",
            "ten-dof",
            "--speed-kmh",
            "200:250:2",
            "--wavelength-m",
            "25:30:2",
            "--amplitude-m",
            "0:0.01:2",
        ],
        vec![
            "chart",
            "--model",
            "three-dof",
            "--speed-kmh",
            "200:250:2",
            "--amplitude-m",
            "0:0.01:2",
        ],
    ] {
        let mut args = args;
        args.extend(["--output", bad.to_str().expect("utf8")]);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(!bad.exists(), "{args:?} wrote output");
    }
}
