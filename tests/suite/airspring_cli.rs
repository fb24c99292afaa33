//! `carbody airspring` end to end: the JSON and CSV contracts of
//! `stiffness` and `fit`, the closed-orifice limit against the closed
//! form, bad input, and the `reproduce` section `airspring`.

use crate::cli_support::{
    argv, argv_with, assert_sane_file, json, num_at, quick_reproduction, read, read_json,
    run_expecting, run_ok, run_refused, tempdir, utf8, Csv,
};
use serde_json::Value;

/// Light settings for the test profile.
const FAST: &str = "--tolerance 1e-3 --samples-per-period 32";

/// `carbody airspring`, the flags of `line` and `tail`, then the light
/// settings.
fn airspring_args<'a>(line: &'a str, tail: &[&'a str]) -> Vec<&'a str> {
    [vec!["airspring"], argv_with(line, tail), argv(FAST)].concat()
}

/// The numbers of a stiffness point after its frequency, in the order
/// of the CSV columns.
const POINT_NUMBERS: [&str; 8] = [
    "amplitude_m",
    "stiffness_n_per_m",
    "loss_angle_deg",
    "storage_n_per_m",
    "loss_n_per_m",
    "mean_force_change_n",
    "quadratic_coefficient_n_per_m2",
    "periods",
];

fn stiffness(flags: &str) -> Value {
    let line = format!("stiffness --format json {flags}");
    json(&airspring_args(&line, &[]))
}

#[test]
fn a_frequency_sweep_has_the_documented_json() {
    let v = stiffness("--frequency-hz 0.5:2:4 --amplitude-m 0.01");
    assert_eq!(v["command"], "airspring stiffness");
    assert_eq!(v["gas_model"], "energy-balance");
    assert_eq!(num_at(&v["params"], "orifice_diameter"), 0.014);
    assert_eq!(num_at(&v["settings"], "tolerance"), 1e-3);
    let points = v["points"].as_array().expect("points");
    let f: Vec<f64> = points.iter().map(|p| num_at(p, "frequency_hz")).collect();
    assert_eq!(f, [0.5, 1.0, 1.5, 2.0]);
    let lim = &v["limits_n_per_m"];
    let (lo, hi) = (
        num_at(lim, "combined_volume_isothermal"),
        num_at(lim, "closed_chamber_adiabatic"),
    );
    let mut last = 0.0;
    for p in points {
        for key in POINT_NUMBERS {
            assert!(p[key].is_number(), "{key} in {p}");
        }
        assert_eq!(p["converged"], true);
        assert_eq!(num_at(p, "amplitude_m"), 0.01);
        let k = num_at(p, "stiffness_n_per_m");
        assert!(k > lo && k < hi && k > last, "{k}");
        last = k;
        // |K| and the loss angle from the storage and loss parts.
        let (ks, kl) = (num_at(p, "storage_n_per_m"), num_at(p, "loss_n_per_m"));
        assert!((ks.hypot(kl) - k).abs() < 1e-9 * k);
        assert!((kl.atan2(ks).to_degrees() - num_at(p, "loss_angle_deg")).abs() < 1e-9);
    }
}

/// A regression check against the program's own earlier output, not an
/// independent number: the 1 Hz, 10 mm stiffness was 556.8 kN/m when the
/// model was first checked (at the default accuracy) against the
/// closed-chamber and combined-volume limits and the describing-function
/// estimate of model-core's air-spring tests; 0.5 % guards against an
/// unintended change of the model.
#[test]
fn the_1hz_10mm_stiffness_is_the_programs_earlier_556_8_kn_per_m() {
    let v = stiffness("--frequency-hz 1 --amplitude-m 0.01");
    let k1 = num_at(&v["points"][0], "stiffness_n_per_m");
    assert!((k1 - 556.8e3).abs() < 0.005 * 556.8e3, "{k1}");
}

#[test]
fn an_amplitude_sweep_and_a_log_range() {
    let v = stiffness("--frequency-hz 1 --amplitude-m 0.002:0.01:3");
    let points = v["points"].as_array().expect("points");
    let x: Vec<f64> = points.iter().map(|p| num_at(p, "amplitude_m")).collect();
    assert_eq!(x, [0.002, 0.006, 0.01]);
    let k: Vec<f64> = points
        .iter()
        .map(|p| num_at(p, "stiffness_n_per_m"))
        .collect();
    assert!(k[0] < k[1] && k[1] < k[2], "{k:?}");
    let v = stiffness("--frequency-hz 0.1:10:3 --log --amplitude-m 0.005");
    let f: Vec<f64> = v["points"]
        .as_array()
        .expect("points")
        .iter()
        .map(|p| num_at(p, "frequency_hz"))
        .collect();
    assert_eq!(f.len(), 3);
    assert!(
        f[0] == 0.1 && (f[1] - 1.0).abs() < 1e-12 && f[2] == 10.0,
        "{f:?}"
    );
}

#[test]
fn csv_output_matches_the_json_points() {
    let dir = tempdir();
    let path = dir.path().join("k.csv");
    let (out, _) = run_ok(&airspring_args(
        "stiffness --frequency-hz 0.3:3:3 --amplitude-m 0.005 --format csv --output",
        &[utf8(&path)],
    ));
    assert!(out.is_empty());
    let csv = Csv::read(&path);
    let header = csv.columns();
    assert_eq!(
        header,
        [&["frequency_hz"][..], &POINT_NUMBERS, &["converged"]].concat()
    );
    let rows = &csv.rows;
    assert_eq!(rows.len(), 3);
    let v = stiffness("--frequency-hz 0.3:3:3 --amplitude-m 0.005");
    for (row, point) in rows.iter().zip(v["points"].as_array().expect("points")) {
        assert_eq!(row.len(), header.len());
        for (i, key) in header.iter().enumerate().take(8) {
            let x: f64 = row[i].parse().expect("number");
            assert_eq!(x, num_at(point, key), "{key}");
        }
        assert_eq!(row[9], "true");
    }
}

/// `mu p_0 A_0^2 / V_b0 + (p_0 - p_atm) dA/dz` from the reported
/// parameters, `p_0 = p_atm + F_static / A_0`.
fn closed_chamber_adiabatic(params: &Value) -> f64 {
    let g = |k: &str| num_at(params, k);
    let p0 = g("atmospheric_pressure") + g("static_load") / g("area");
    g("heat_capacity_ratio") * p0 * g("area").powi(2) / g("volume_main")
        + (p0 - g("atmospheric_pressure")) * g("area_rate")
}

#[test]
fn a_closed_orifice_gives_the_closed_chamber_stiffness() {
    // Without heat transfer: adiabatic at any frequency.
    let v = stiffness(
        "--frequency-hz 1 --amplitude-m 0.001 --set orifice_diameter=0 \
         --set heat_transfer_coefficient=0",
    );
    assert_eq!(num_at(&v["params"], "orifice_diameter"), 0.0);
    let want = closed_chamber_adiabatic(&v["params"]);
    let k = num_at(&v["points"][0], "stiffness_n_per_m");
    println!("closed, adiabatic: {k:.1} N/m vs {want:.1} N/m");
    assert!((k - want).abs() < 0.01 * want);
    assert!(num_at(&v["points"][0], "loss_angle_deg").abs() < 0.1);

    // The same from a parameter file, with heat transfer, well above the
    // thermal corner (time constants of seconds).
    let dir = tempdir();
    let file = dir.path().join("closed.toml");
    std::fs::write(&file, "orifice_diameter = 0\n").expect("write");
    let v = json(&airspring_args(
        "stiffness --format json --frequency-hz 5 --amplitude-m 0.001 --params",
        &[utf8(&file)],
    ));
    assert_eq!(num_at(&v["params"], "heat_transfer_coefficient"), 200.0);
    let want = closed_chamber_adiabatic(&v["params"]);
    let k = num_at(&v["points"][0], "stiffness_n_per_m");
    println!("closed, heat transfer, 5 Hz: {k:.1} N/m vs {want:.1} N/m");
    assert!((k - want).abs() < 0.01 * want);
}

#[test]
fn the_fit_reports_si_and_the_eq7_readings() {
    let v = json(&airspring_args(
        "fit --frequency-hz 2 --amplitude-m 0.002:0.02:4 --format json",
        &[],
    ));
    assert_eq!(v["command"], "airspring fit");
    assert_eq!(num_at(&v, "frequency_hz"), 2.0);
    let si = &v["si"];
    assert_eq!(si["a0"]["unit"], "N/m");
    assert_eq!(si["k_z"]["unit"], "N/m^2");
    assert_eq!(si["a"]["unit"], "N/m^3");
    let (c0, c1, c2) = (
        num_at(&si["a0"], "value"),
        num_at(&si["k_z"], "value"),
        num_at(&si["a"], "value"),
    );
    // The residuals are those of the reported points and coefficients.
    let points = v["points"].as_array().expect("points");
    let residuals = v["residuals_n_per_m"].as_array().expect("residuals");
    assert_eq!(points.len(), 4);
    assert_eq!(residuals.len(), 4);
    for (p, r) in points.iter().zip(residuals) {
        let x = num_at(p, "amplitude_m");
        let k = num_at(p, "stiffness_n_per_m");
        let r = r.as_f64().expect("number");
        assert!((k - (c0 + c1 * x + c2 * x * x) - r).abs() < 1e-6 * k);
    }
    // Eq. 7 with X in cm and K in MN/m.
    let cm = &v["eq7_cm"];
    assert_eq!(cm["a0"]["unit"], "MN/m");
    assert_eq!(cm["k_z"]["unit"], "MN/m/cm");
    assert_eq!(cm["a"]["unit"], "MN/m/cm^2");
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
    assert!(close(num_at(&cm["a0"], "value"), c0 * 1e-6));
    assert!(close(num_at(&cm["k_z"], "value"), c1 * 1e-8));
    assert!(close(num_at(&cm["a"], "value"), c2 * 1e-10));
    assert_eq!(num_at(&v["paper_eq7"], "a0"), 0.2526);
    assert_eq!(num_at(&v["paper_eq7"], "k_z"), -0.0008);
    assert_eq!(num_at(&v["paper_eq7"], "a"), 0.0413);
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
            num_at(a, "rms_difference_to_paper_n_per_m")
                .total_cmp(&num_at(b, "rms_difference_to_paper_n_per_m"))
        })
        .expect("readings");
    assert_eq!(v["closest_reading"]["x_unit"], best["x_unit"]);
    // The computed stiffness at 2 Hz is concave in the amplitude, unlike
    // Eq. 7 in any reading.
    assert!(c0 > 0.0 && c1 > 0.0 && c2 < 0.0, "{c0} {c1} {c2}");
    assert!(num_at(&v["closest_reading"], "relative_to_a0") > 0.1);
    let odd = &v["odd_force_law"];
    assert_eq!(num_at(odd, "k_n_per_m"), c0);
    assert!((num_at(odd, "gamma_n_per_m3") - 4.0 * c2 / 3.0).abs() < 1e-9 * c2.abs());

    // Text and CSV forms.
    let (out, _) = run_ok(&airspring_args(
        "fit --amplitude-m 0.002:0.02:4 --format csv",
        &[],
    ));
    assert!(out
        .lines()
        .next()
        .is_some_and(|h| h.ends_with(",fitted_n_per_m,residual_n_per_m")));
    assert_eq!(out.lines().count(), 5);
    let (out, _) = run_ok(&airspring_args(
        "fit --amplitude-m 0.002:0.02:4 --format text",
        &[],
    ));
    assert!(out.contains("Closest reading of Eq. 7"), "{out}");
}

/// `carbody airspring stiffness` at 1 Hz and 10 mm, then `flags`.
fn stiffness_at_1hz<'a>(flags: &[&'a str]) -> Vec<&'a str> {
    argv_with(
        "airspring stiffness --frequency-hz 1 --amplitude-m 0.01",
        flags,
    )
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempdir();
    let target = dir.path().join("out.json");
    let missing = dir.path().join("missing.toml");
    let cases: Vec<Vec<&str>> = vec![
        stiffness_at_1hz(&["--set", "bogus=1"]),
        stiffness_at_1hz(&["--set", "area=-1"]),
        stiffness_at_1hz(&["--set", "area"]),
        stiffness_at_1hz(&["--params", utf8(&missing)]),
        argv("airspring stiffness --frequency-hz 0 --amplitude-m 0.01"),
        argv("airspring stiffness --frequency-hz -1 --amplitude-m 0.01"),
        argv("airspring stiffness --frequency-hz 1:2 --amplitude-m 0.01"),
        argv("airspring stiffness --frequency-hz x --amplitude-m 0.01"),
        argv("airspring stiffness --frequency-hz 1 --amplitude-m 0.1"),
        stiffness_at_1hz(&["--tolerance", "0"]),
        stiffness_at_1hz(&["--format", "xml"]),
        argv("airspring stiffness --frequency-hz 1"),
        argv("airspring fit --amplitude-m 0.01:0.02:2"),
        argv("airspring fit --frequency-hz 1:2:3 --amplitude-m 0.01:0.02:3"),
        argv("airspring fit --amplitude-m 0.01"),
    ];
    for mut args in cases {
        args.extend(["--output", utf8(&target)]);
        let (out, err) = run_expecting(2, &args);
        assert!(out.is_empty(), "{args:?}: {out}");
        assert!(!err.is_empty(), "{args:?}");
        assert!(!target.exists(), "{args:?} wrote {}", target.display());
    }
    // An unknown name lists the valid ones.
    let (_, err) = run_refused(
        &stiffness_at_1hz(&["--set", "orifice=0"]),
        "unknown parameter `orifice`",
    );
    assert!(err.contains("orifice_diameter"), "{err}");
}

#[test]
fn the_reproduce_section_writes_sane_files_in_quick_mode() {
    let (out, stdout) = quick_reproduction();
    assert!(stdout.contains("airspring_eq7_coefficients"), "{stdout}");

    let summary = read_json(&out.join("summary.json"));
    let sections = summary["sections"].as_array().expect("sections");
    let s = sections
        .iter()
        .find(|s| s["name"] == "airspring")
        .expect("the airspring section");
    let files: Vec<&str> = s["files"]
        .as_array()
        .expect("files")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    for f in &files {
        assert_sane_file(&out.join(f));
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
    let fig2 = Csv::read(&out.join("fig2_stiffness_vs_frequency.csv"));
    let rows = &fig2.rows;
    assert_eq!(
        fig2.columns()[..4],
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
    let fig4 = Csv::read(&out.join("fig4_fit_2hz.csv"));
    let rows = &fig4.rows;
    let (ik, ifit, ires) = (
        fig4.column("stiffness_n_per_m"),
        fig4.column("fitted_n_per_m"),
        fig4.column("residual_n_per_m"),
    );
    assert_eq!(rows.len(), 5);
    for r in rows {
        let v = |i: usize| -> f64 { r[i].parse().expect("number") };
        assert!((v(ik) - v(ifit) - v(ires)).abs() < 1e-6 * v(ik));
    }
    // The vehicle comparison.
    let vehicle = Csv::read(&out.join("airspring_vehicle_thresholds.csv"));
    let rows = &vehicle.rows;
    assert_eq!(vehicle.columns()[0], "model");
    assert!(rows
        .iter()
        .any(|r| r[0] == "air spring" && r[1] == "2 f_sway"));
    assert!(rows
        .iter()
        .any(|r| r[0] == "quadratic tuned" && r[3] == "found"));
    let c = read_json(&out.join("airspring_vehicle.json"));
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
    let report = read(&out.join("report.md"));
    assert!(report.contains("## airspring"));
}
