//! `carbody airspring` end to end: the JSON and CSV contracts of
//! `stiffness` and `fit`, the closed-orifice limit against the closed
//! form, bad input, and the `reproduce` section `airspring`.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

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

fn json(args: &[&str]) -> Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

/// Light settings for the test profile.
const FAST: [&str; 4] = ["--tolerance", "1e-3", "--samples-per-period", "32"];

fn stiffness(extra: &[&str]) -> Value {
    let mut args = vec!["airspring", "stiffness", "--format", "json"];
    args.extend_from_slice(&FAST);
    args.extend_from_slice(extra);
    json(&args)
}

#[test]
fn a_frequency_sweep_has_the_documented_json() {
    let v = stiffness(&["--frequency-hz", "0.5:2:4", "--amplitude-m", "0.01"]);
    assert_eq!(v["command"], "airspring stiffness");
    assert_eq!(v["gas_model"], "energy-balance");
    assert_eq!(num(&v["params"], "orifice_diameter"), 0.014);
    assert_eq!(num(&v["settings"], "tolerance"), 1e-3);
    let points = v["points"].as_array().expect("points");
    let f: Vec<f64> = points.iter().map(|p| num(p, "frequency_hz")).collect();
    assert_eq!(f, [0.5, 1.0, 1.5, 2.0]);
    let lim = &v["limits_n_per_m"];
    let (lo, hi) = (
        num(lim, "combined_volume_isothermal"),
        num(lim, "closed_chamber_adiabatic"),
    );
    let mut last = 0.0;
    for p in points {
        for key in [
            "amplitude_m",
            "stiffness_n_per_m",
            "loss_angle_deg",
            "storage_n_per_m",
            "loss_n_per_m",
            "mean_force_change_n",
            "quadratic_coefficient_n_per_m2",
            "periods",
        ] {
            assert!(p[key].is_number(), "{key} in {p}");
        }
        assert_eq!(p["converged"], true);
        assert_eq!(num(p, "amplitude_m"), 0.01);
        let k = num(p, "stiffness_n_per_m");
        assert!(k > lo && k < hi && k > last, "{k}");
        last = k;
        // |K| and the loss angle from the storage and loss parts.
        let (ks, kl) = (num(p, "storage_n_per_m"), num(p, "loss_n_per_m"));
        assert!((ks.hypot(kl) - k).abs() < 1e-9 * k);
        assert!((kl.atan2(ks).to_degrees() - num(p, "loss_angle_deg")).abs() < 1e-9);
    }
    // The model's 1 Hz, 10 mm value (556.8 kN/m at the default accuracy).
    let k1 = num(&points[1], "stiffness_n_per_m");
    assert!((k1 - 556.8e3).abs() < 0.005 * 556.8e3, "{k1}");
}

#[test]
fn an_amplitude_sweep_and_a_log_range() {
    let v = stiffness(&["--frequency-hz", "1", "--amplitude-m", "0.002:0.01:3"]);
    let points = v["points"].as_array().expect("points");
    let x: Vec<f64> = points.iter().map(|p| num(p, "amplitude_m")).collect();
    assert_eq!(x, [0.002, 0.006, 0.01]);
    let k: Vec<f64> = points.iter().map(|p| num(p, "stiffness_n_per_m")).collect();
    assert!(k[0] < k[1] && k[1] < k[2], "{k:?}");
    let v = stiffness(&[
        "--frequency-hz",
        "0.1:10:3",
        "--log",
        "--amplitude-m",
        "0.005",
    ]);
    let f: Vec<f64> = v["points"]
        .as_array()
        .expect("points")
        .iter()
        .map(|p| num(p, "frequency_hz"))
        .collect();
    assert_eq!(f.len(), 3);
    assert!(
        f[0] == 0.1 && (f[1] - 1.0).abs() < 1e-12 && f[2] == 10.0,
        "{f:?}"
    );
}

#[test]
fn csv_output_matches_the_json_points() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("k.csv");
    let p = path.to_str().expect("utf-8 path");
    let mut args = vec![
        "airspring",
        "stiffness",
        "--frequency-hz",
        "0.3:3:3",
        "--amplitude-m",
        "0.005",
        "--format",
        "csv",
        "--output",
        p,
    ];
    args.extend_from_slice(&FAST);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty());
    let text = std::fs::read_to_string(&path).expect("csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(
        header,
        [
            "frequency_hz",
            "amplitude_m",
            "stiffness_n_per_m",
            "loss_angle_deg",
            "storage_n_per_m",
            "loss_n_per_m",
            "mean_force_change_n",
            "quadratic_coefficient_n_per_m2",
            "periods",
            "converged"
        ]
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    let v = stiffness(&["--frequency-hz", "0.3:3:3", "--amplitude-m", "0.005"]);
    for (row, point) in rows.iter().zip(v["points"].as_array().expect("points")) {
        assert_eq!(row.len(), header.len());
        for (i, key) in header.iter().enumerate().take(8) {
            let x: f64 = row[i].parse().expect("number");
            assert_eq!(x, num(point, key), "{key}");
        }
        assert_eq!(row[9], "true");
    }
}

/// `mu p_0 A_0^2 / V_b0 + (p_0 - p_atm) dA/dz` from the reported
/// parameters, `p_0 = p_atm + F_static / A_0`.
fn closed_chamber_adiabatic(params: &Value) -> f64 {
    let g = |k: &str| num(params, k);
    let p0 = g("atmospheric_pressure") + g("static_load") / g("area");
    g("heat_capacity_ratio") * p0 * g("area").powi(2) / g("volume_main")
        + (p0 - g("atmospheric_pressure")) * g("area_rate")
}

#[test]
fn a_closed_orifice_gives_the_closed_chamber_stiffness() {
    // Without heat transfer: adiabatic at any frequency.
    let v = stiffness(&[
        "--frequency-hz",
        "1",
        "--amplitude-m",
        "0.001",
        "--set",
        "orifice_diameter=0",
        "--set",
        "heat_transfer_coefficient=0",
    ]);
    assert_eq!(num(&v["params"], "orifice_diameter"), 0.0);
    let want = closed_chamber_adiabatic(&v["params"]);
    let k = num(&v["points"][0], "stiffness_n_per_m");
    println!("closed, adiabatic: {k:.1} N/m vs {want:.1} N/m");
    assert!((k - want).abs() < 0.01 * want);
    assert!(num(&v["points"][0], "loss_angle_deg").abs() < 0.1);

    // The same from a parameter file, with heat transfer, well above the
    // thermal corner (time constants of seconds).
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("closed.toml");
    std::fs::write(&file, "orifice_diameter = 0\n").expect("write");
    let v = stiffness(&[
        "--frequency-hz",
        "5",
        "--amplitude-m",
        "0.001",
        "--params",
        file.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(num(&v["params"], "heat_transfer_coefficient"), 200.0);
    let want = closed_chamber_adiabatic(&v["params"]);
    let k = num(&v["points"][0], "stiffness_n_per_m");
    println!("closed, heat transfer, 5 Hz: {k:.1} N/m vs {want:.1} N/m");
    assert!((k - want).abs() < 0.01 * want);
}

#[test]
fn the_fit_reports_si_and_the_eq7_readings() {
    let mut args = vec![
        "airspring",
        "fit",
        "--frequency-hz",
        "2",
        "--amplitude-m",
        "0.002:0.02:4",
        "--format",
        "json",
    ];
    args.extend_from_slice(&FAST);
    let v = json(&args);
    assert_eq!(v["command"], "airspring fit");
    assert_eq!(num(&v, "frequency_hz"), 2.0);
    let si = &v["si"];
    assert_eq!(si["a0"]["unit"], "N/m");
    assert_eq!(si["k_z"]["unit"], "N/m^2");
    assert_eq!(si["a"]["unit"], "N/m^3");
    let (c0, c1, c2) = (
        num(&si["a0"], "value"),
        num(&si["k_z"], "value"),
        num(&si["a"], "value"),
    );
    // The residuals are those of the reported points and coefficients.
    let points = v["points"].as_array().expect("points");
    let residuals = v["residuals_n_per_m"].as_array().expect("residuals");
    assert_eq!(points.len(), 4);
    assert_eq!(residuals.len(), 4);
    for (p, r) in points.iter().zip(residuals) {
        let x = num(p, "amplitude_m");
        let k = num(p, "stiffness_n_per_m");
        let r = r.as_f64().expect("number");
        assert!((k - (c0 + c1 * x + c2 * x * x) - r).abs() < 1e-6 * k);
    }
    // Eq. 7 with X in cm and K in MN/m.
    let cm = &v["eq7_cm"];
    assert_eq!(cm["a0"]["unit"], "MN/m");
    assert_eq!(cm["k_z"]["unit"], "MN/m/cm");
    assert_eq!(cm["a"]["unit"], "MN/m/cm^2");
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
    assert!(close(num(&cm["a0"], "value"), c0 * 1e-6));
    assert!(close(num(&cm["k_z"], "value"), c1 * 1e-8));
    assert!(close(num(&cm["a"], "value"), c2 * 1e-10));
    assert_eq!(num(&v["paper_eq7"], "a0"), 0.2526);
    assert_eq!(num(&v["paper_eq7"], "k_z"), -0.0008);
    assert_eq!(num(&v["paper_eq7"], "a"), 0.0413);
    // The closest reading is the one with the smallest RMS difference.
    let readings = v["readings"].as_array().expect("readings");
    let units: Vec<&str> = readings
        .iter()
        .map(|r| r["x_unit"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(units, ["m", "cm", "mm"]);
    let best = readings
        .iter()
        .min_by(|a, b| {
            num(a, "rms_difference_to_paper_n_per_m")
                .total_cmp(&num(b, "rms_difference_to_paper_n_per_m"))
        })
        .expect("readings");
    assert_eq!(v["closest_reading"]["x_unit"], best["x_unit"]);
    // The computed stiffness at 2 Hz is concave in the amplitude, unlike
    // Eq. 7 in any reading.
    assert!(c0 > 0.0 && c1 > 0.0 && c2 < 0.0, "{c0} {c1} {c2}");
    assert!(num(&v["closest_reading"], "relative_to_a0") > 0.1);
    let odd = &v["odd_force_law"];
    assert_eq!(num(odd, "k_n_per_m"), c0);
    assert!((num(odd, "gamma_n_per_m3") - 4.0 * c2 / 3.0).abs() < 1e-9 * c2.abs());

    // Text and CSV forms.
    let mut args = vec![
        "airspring",
        "fit",
        "--amplitude-m",
        "0.002:0.02:4",
        "--format",
        "csv",
    ];
    args.extend_from_slice(&FAST);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out
        .lines()
        .next()
        .is_some_and(|h| h.ends_with(",fitted_n_per_m,residual_n_per_m")));
    assert_eq!(out.lines().count(), 5);
    let mut args = vec![
        "airspring",
        "fit",
        "--amplitude-m",
        "0.002:0.02:4",
        "--format",
        "text",
    ];
    args.extend_from_slice(&FAST);
    let (code, out, _) = run(&args);
    assert_eq!(code, 0);
    assert!(out.contains("Closest reading of Eq. 7"), "{out}");
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let target = dir.path().join("out.json");
    let t = target.to_str().expect("utf-8 path");
    let missing = dir.path().join("missing.toml");
    let m = missing.to_str().expect("utf-8 path");
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "stiffness",
            "--frequency-hz",
            "1",
            "--amplitude-m",
            "0.01",
            "--set",
            "bogus=1",
        ],
        vec![
            "stiffness",
            "--frequency-hz",
            "1",
            "--amplitude-m",
            "0.01",
            "--set",
            "area=-1",
        ],
        vec![
            "stiffness",
            "--frequency-hz",
            "1",
            "--amplitude-m",
            "0.01",
            "--set",
            "area",
        ],
        vec![
            "stiffness",
            "--frequency-hz",
            "1",
            "--amplitude-m",
            "0.01",
            "--params",
            m,
        ],
        vec!["stiffness", "--frequency-hz", "0", "--amplitude-m", "0.01"],
        vec!["stiffness", "--frequency-hz", "-1", "--amplitude-m", "0.01"],
        vec![
            "stiffness",
            "--frequency-hz",
            "1:2",
            "--amplitude-m",
            "0.01",
        ],
        vec!["stiffness", "--frequency-hz", "x", "--amplitude-m", "0.01"],
        vec!["stiffness", "--frequency-hz", "1", "--amplitude-m", "0.1"],
        vec![
            "stiffness",
            "--frequency-hz",
            "1",
            "--amplitude-m",
            "0.01",
            "--tolerance",
            "0",
        ],
        vec![
            "stiffness",
            "--frequency-hz",
            "1",
            "--amplitude-m",
            "0.01",
            "--format",
            "xml",
        ],
        vec!["stiffness", "--frequency-hz", "1"],
        vec!["fit", "--amplitude-m", "0.01:0.02:2"],
        vec![
            "fit",
            "--frequency-hz",
            "1:2:3",
            "--amplitude-m",
            "0.01:0.02:3",
        ],
        vec!["fit", "--amplitude-m", "0.01"],
    ];
    for case in cases {
        let mut args = vec!["airspring"];
        args.extend_from_slice(&case);
        args.extend_from_slice(&["--output", t]);
        let (code, out, err) = run(&args);
        assert_eq!(code, 2, "{case:?}: {err}");
        assert!(out.is_empty(), "{case:?}: {out}");
        assert!(!err.is_empty(), "{case:?}");
        assert!(!target.exists(), "{case:?} wrote {}", target.display());
    }
    // An unknown name lists the valid ones.
    let (_, _, err) = run(&[
        "airspring",
        "stiffness",
        "--frequency-hz",
        "1",
        "--amplitude-m",
        "0.01",
        "--set",
        "orifice=0",
    ]);
    assert!(
        err.contains("unknown parameter `orifice`") && err.contains("orifice_diameter"),
        "{err}"
    );
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    (header, rows)
}

#[test]
fn the_reproduce_section_writes_sane_files_in_quick_mode() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let o = out.to_str().expect("utf-8 path");
    let (code, stdout, err) = run(&["reproduce", "--quick", "--only", "airspring", "--out", o]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("airspring_eq7_coefficients"), "{stdout}");

    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let sections = summary["sections"].as_array().expect("sections");
    assert_eq!(sections.len(), 1);
    let s = &sections[0];
    assert_eq!(s["name"], "airspring");
    let files: Vec<&str> = s["files"]
        .as_array()
        .expect("files")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    for f in &files {
        let p = out.join(f);
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(!bytes.is_empty(), "{f}");
        if f.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f}");
        } else if f.ends_with(".svg") {
            assert!(String::from_utf8_lossy(&bytes).contains("<svg"), "{f}");
        }
    }
    for stem in [
        "fig2_stiffness",
        "fig2_loss_angle",
        "fig3_stiffness_1hz",
        "fig4_fit_2hz",
    ] {
        assert!(files.contains(&format!("{stem}.svg").as_str()), "{stem}");
        assert!(files.contains(&format!("{stem}.png").as_str()), "{stem}");
    }

    // Fig. 2: two amplitudes x seven frequencies, stiffness between the
    // physical limits, rising with frequency.
    let (h, rows) = csv_rows(&out.join("fig2_stiffness_vs_frequency.csv"));
    assert_eq!(
        h[..4],
        [
            "frequency_hz",
            "amplitude_m",
            "stiffness_n_per_m",
            "loss_angle_deg"
        ]
    );
    assert_eq!(rows.len(), 14);
    let k: Vec<f64> = rows.iter().map(|r| r[2].parse().expect("number")).collect();
    assert!(k.iter().all(|k| *k > 1.5e5 && *k < 8.5e5), "{k:?}");
    assert!(k[..7].windows(2).all(|w| w[1] > w[0]));
    // Fig. 4: the fitted stiffness and the residual add up.
    let (h, rows) = csv_rows(&out.join("fig4_fit_2hz.csv"));
    let col = |n: &str| {
        h.iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (ik, ifit, ires) = (
        col("stiffness_n_per_m"),
        col("fitted_n_per_m"),
        col("residual_n_per_m"),
    );
    assert_eq!(rows.len(), 5);
    for r in &rows {
        let v = |i: usize| -> f64 { r[i].parse().expect("number") };
        assert!((v(ik) - v(ifit) - v(ires)).abs() < 1e-6 * v(ik));
    }
    // The vehicle comparison.
    let (h, rows) = csv_rows(&out.join("airspring_vehicle_thresholds.csv"));
    assert_eq!(h[0], "model");
    assert!(rows
        .iter()
        .any(|r| r[0] == "air spring" && r[1] == "2 f_sway"));
    assert!(rows
        .iter()
        .any(|r| r[0] == "quadratic tuned" && r[3] == "found"));
    let c: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("airspring_vehicle.json")).expect("json"),
    )
    .expect("json");
    assert_eq!(
        c["air_modes"]["eigenvalues"].as_array().map(Vec::len),
        Some(14)
    );

    let claims = s["claims"].as_array().expect("claims");
    let ids: Vec<&str> = claims.iter().filter_map(|c| c["id"].as_str()).collect();
    for id in [
        "airspring_fig2_bands",
        "airspring_above_2hz",
        "airspring_fig3_amplitude_1hz",
        "airspring_eq7_coefficients",
        "airspring_vehicle_two_to_one",
        "airspring_vehicle_threshold",
    ] {
        assert!(ids.contains(&id), "{id} in {ids:?}");
    }
    for c in claims {
        for key in ["claim", "paper", "computed", "criterion", "preset"] {
            assert!(
                c[key].as_str().is_some_and(|s| !s.is_empty()),
                "{key} in {c}"
            );
        }
    }
    let eq7 = claims
        .iter()
        .find(|c| c["id"] == "airspring_eq7_coefficients")
        .expect("eq7");
    assert_eq!(eq7["status"], "differs");
    assert_eq!(eq7["preset"], "Table 1");
    let notes = s["notes"].as_array().expect("notes");
    assert!(notes
        .iter()
        .filter_map(Value::as_str)
        .any(|n| n.contains("second harmonic")));
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(report.contains("## airspring"));
}
