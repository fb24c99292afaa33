//! `carbody simulate --model ten-dof` and `carbody compare` end to end.

use crate::cli_support::{
    argv, argv_with, assert_one_line, json, run_expecting, run_ok, run_refused, tempdir, utf8, Csv,
};

fn ten_dof_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = argv_with(
        "simulate --model ten-dof --preset paper --duration-s 0.05 --dt-s 0.001 --output",
        &[out],
    );
    v.extend_from_slice(extra);
    v
}

const SINE: &str = "--speed-kmh 250 --frequency-hz 2.5 --amplitude-m 0.02";

#[test]
fn simulate_ten_dof_writes_the_documented_csv() {
    let dir = tempdir();
    let out = dir.path().join("run.csv");
    let (_, err) = run_ok(&ten_dof_args(
        utf8(&out),
        &argv(&format!("{SINE} --every 10")),
    ));
    assert!(err.contains("theta_c=0.0001"), "initial state: {err}");
    // 250 km/h over the 2.5 Hz input: L_r = v / f = (250 / 3.6) / 2.5 m.
    let l_r = number_after(&err, "L_r = ");
    assert!(
        (l_r - 250.0 / 3.6 / 2.5).abs() <= 1e-12 * l_r,
        "track: {err}"
    );
    let csv = Csv::read(&out);
    let names = csv.columns();
    assert_eq!(names.len(), 21);
    assert_eq!(names[0], "t");
    assert_eq!(names[1], "z_b1");
    assert_eq!(names[10], "theta_c");
    assert_eq!(names[11], "z_b1_dot");
    assert_eq!(names[20], "theta_c_dot");
    let rows = csv.numbers();
    assert_eq!(rows.len(), 6);
    assert_eq!(rows[0][10], 1e-4);
    // At first the mean input under bogie 1, (z_t1 + z_t2) / 2 =
    // A0 cos(beta_1 / 2) sin(w t - beta_1 / 2), is negative: it moves down.
    assert!(rows[1][1] < 0.0);
}

#[test]
fn the_wavelength_and_the_in_phase_limit_are_accepted() {
    let dir = tempdir();
    for (file, excitation, stated) in [
        (
            "a.csv",
            "--speed-kmh 250 --wavelength-m 28.74 --amplitude-m 0.02",
            // f = v / L_r = (250 / 3.6) / 28.74 Hz.
            Some(250.0 / 3.6 / 28.74),
        ),
        (
            "b.csv",
            "--in-phase --frequency-hz 2.5 --amplitude-m 0.02",
            None,
        ),
    ] {
        let out = dir.path().join(file);
        let (_, err) = run_ok(&ten_dof_args(utf8(&out), &argv(excitation)));
        match stated {
            Some(f) => {
                let got = number_after(&err, "f = ");
                assert!((got - f).abs() <= 1e-12 * f, "{err}");
            }
            None => assert!(err.contains("in phase"), "{err}"),
        }
    }
}

#[test]
fn a_track_profile_drives_the_ten_dof() {
    let dir = tempdir();
    let profile = dir.path().join("track.csv");
    let mut csv = String::from("distance_m,irregularity_m\n");
    for i in 0..=400 {
        let s = 0.1 * f64::from(i);
        csv.push_str(&format!("{s},{}\n", 0.005 * (0.3 * s).sin()));
    }
    std::fs::write(&profile, csv).expect("write");
    let out = dir.path().join("run.csv");
    run_ok(&ten_dof_args(
        utf8(&out),
        &argv_with("--speed-kmh 36 --track-profile", &[utf8(&profile)]),
    ));
    assert!(out.exists());
}

/// Each bad input exits with 2, a one-line message naming the problem,
/// and leaves no output file.
#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempdir();
    let out = dir.path().join("never.csv");
    let out_s = utf8(&out);
    let bad_profile = dir.path().join("bad.csv");
    std::fs::write(&bad_profile, "s,r\n0,0\n1,oops\n").expect("write");
    let short_profile = dir.path().join("short.csv");
    std::fs::write(&short_profile, "0,0\n20.7,0\n").expect("write");
    let (bad, short) = (utf8(&bad_profile), utf8(&short_profile));
    let track = "--speed-kmh 36 --track-profile";
    let (init, set) = (
        format!("{SINE} --init theta=1"),
        format!("{SINE} --set h=1"),
    );
    let flags: Vec<(Vec<&str>, &str)> = vec![
        (
            argv("--frequency-hz 2.5 --amplitude-m 0.02"),
            "`--speed-kmh` is required",
        ),
        (
            argv("--speed-kmh 250 --amplitude-m 0.02"),
            "`--frequency-hz` or `--wavelength-m`",
        ),
        (
            argv("--speed-kmh 250 --frequency-hz 2.5 --wavelength-m 28 --amplitude-m 0.02"),
            "not both",
        ),
        (
            argv("--speed-kmh -1 --frequency-hz 2.5 --amplitude-m 0.02"),
            "`--speed-kmh` must be finite and positive",
        ),
        (
            argv("--speed-kmh 250 --wavelength-m 0 --amplitude-m 0.02"),
            "`--wavelength-m` must be finite and positive",
        ),
        (argv_with(track, &[bad]), "line 3"),
        (argv_with(track, &[short]), "leaves the track profile"),
        (
            argv_with(track, &[short, "--amplitude-m", "0.01"]),
            "cannot be used with `--track-profile`",
        ),
        (argv(&init), "unknown state `theta`"),
        (argv(&set), "unknown parameter `h`"),
    ];
    let mut cases: Vec<(Vec<&str>, &str)> = flags
        .into_iter()
        .map(|(extra, want)| (ten_dof_args(out_s, &extra), want))
        .collect();
    cases.push((
        argv_with(
            "simulate --amplitude-m 0.01 --frequency-hz 1 --speed-kmh 250 --duration-s 0.01 --output",
            &[out_s],
        ),
        "`--speed-kmh` applies to the ten-dof model only",
    ));
    for (args, want) in cases {
        let (_, err) = run_refused(&args, want);
        assert_one_line(&err);
        assert!(!out.exists(), "{args:?} left an output file");
    }
}

#[test]
fn params_prints_the_ten_dof_presets() {
    let v = json(&argv("params --model ten-dof --preset tuned --format json"));
    assert_eq!(v["a"].as_f64(), Some(4.13e6));
    assert_eq!(v["c_y"].as_f64(), Some(15e3));
    assert_eq!(v["l_b"].as_f64(), Some(1.25));
}

#[test]
fn compare_reports_both_models_and_writes_fig11() {
    let dir = tempdir();
    let out = dir.path().join("cmp");
    let compare = |rest: &str| format!("compare {SINE} {rest}");
    let v = json(&argv_with(
        &compare("--duration-s 4 --periods 4 --format json --output"),
        &[utf8(&out)],
    ));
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
    let (text, _) = run_ok(&argv(&compare("--duration-s 2 --periods 2")));
    assert!(
        text.contains("27.778 m (the paper prints 28.74 m)"),
        "{text}"
    );
    // Too short a run for the steady window is bad input.
    run_refused(
        &argv(&compare("--duration-s 1")),
        "shorter than the 10 periods",
    );
}

#[test]
fn speed_wavelength_chart_of_the_ten_dof() {
    let dir = tempdir();
    let out = dir.path().join("chart");
    run_ok(&argv_with(
        "chart --model ten-dof --preset paper --speed-kmh 200:250:2 --wavelength-m 25:30:2 \
         --amplitude-m 0.01 --output",
        &[utf8(&out)],
    ));
    let csv = Csv::read(&out.join("chart.csv"));
    assert_eq!(
        csv.header,
        "speed_kmh,wavelength_m,max_multiplier,growth_rate_per_s,stable"
    );
    assert_eq!(csv.rows.len(), 4);
    // The 3-DOF flags and the 10-DOF flags do not mix.
    let bad = dir.path().join("bad");
    for line in [
        "chart --model ten-dof --frequency-hz 1:2:2 --amplitude-m 0.01",
        "chart --model ten-dof --speed-kmh 200:250:2 --wavelength-m 25:30:2 --amplitude-m 0:0.01:2",
        "chart --model three-dof --speed-kmh 200:250:2 --amplitude-m 0:0.01:2",
    ] {
        let args = argv_with(line, &["--output", utf8(&bad)]);
        run_expecting(2, &args);
        assert!(!bad.exists(), "{args:?} wrote output");
    }
}

/// The number that follows `key` in `text` (up to the next space or comma).
fn number_after(text: &str, key: &str) -> f64 {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("no `{key}` in {text}"))
        + key.len();
    let rest = &text[at..];
    let end = rest.find([' ', ',']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("`{}` after `{key}`: {e}", &rest[..end]))
}
