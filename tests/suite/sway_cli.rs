//! The sway commands end to end: one JSON contract for the three
//! threshold methods (`threshold --method mms|floquet|numerical`), the
//! `sweep` and `study` files, bad inputs, and the reproduction's sway
//! section in quick mode.

use std::collections::BTreeSet;

use crate::cli_support::{
    argv, argv_with, assert_one_line, assert_sane_file, files, json, keys, num, quick_reproduction,
    read_json, run_ok, run_refused, tempdir, tuned_bounce_hz, utf8, Csv,
};
use carbody::sway::{MMS_CSV_HEADER, STUDY_CSV_COLUMNS, SWEEP_CSV_HEADER};
use serde_json::Value;

/// Short numerical runs (900 s of 2 ms steps, fit after 500 s) over a
/// bracket around the threshold: the same estimate as the defaults to
/// about 1e-4 (the rate is nearly linear in the amplitude there).
const FAST_NUMERICAL: &str = "--amplitude-min-m 0.003 --amplitude-max-m 0.006 --scan-points 4 \
    --refine-rounds 1 --refine-points 3 --dt-s 2e-3 --duration-s 900 --fit-from-s 500";

/// The lower-centre sway mode `(rho, 1)` of `M_L = diag(M, J)` and the
/// `K_L` of the hand-written Eq. 13 (see `eq39_threshold_m`): its `w^2`
/// from the quadratic `M J w^4 - (k11 J + k22 M) w^2 + (k11 k22 - k12^2) = 0`
/// and its radius `rho > 0` from the first row of `(K_L - w^2 M_L) (rho, 1) = 0`.
fn lower_centre_mode(p: &Value) -> (f64, f64) {
    let (m, j, h, b) = (num(&p["m_c"]), num(&p["j_cx"]), num(&p["h"]), num(&p["b"]));
    let (k_z, k_y, k, g) = (
        num(&p["k_z"]),
        num(&p["k_y"]),
        num(&p["k_arb"]),
        num(&p["g"]),
    );
    let (k11, k12) = (4.0 * k_y, -4.0 * k_y * h);
    let k22 = 4.0 * k_z * b * b + 4.0 * k_y * h * h - m * g * h + 2.0 * k;
    let (qa, qb, qc) = (m * j, -(k11 * j + k22 * m), k11 * k22 - k12 * k12);
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    [(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)]
        .into_iter()
        .map(|w2sq| (w2sq, -k12 / (k11 - w2sq * m)))
        .find(|(_, rho)| *rho > 0.0)
        .expect("a lower-centre sway mode")
}

/// The first-order multiple-scales threshold of Eq. 39 at the exact 2:1
/// point (`sigma1 = sigma2 = 0`), from the parameters of `params` and the
/// hand-written Eq. 13 (see `model_core::analysis::mms`): the bounce
/// `w1^2 = 4 k_z / M`, `mu1 = 4 c_z / M`; the lower-centre sway mode
/// `(rho, 1)` of `M_L = diag(M, J)` and
///
/// ```text
/// K_L = [[4 k_y, -4 k_y h], [-4 k_y h, 4 k_z b^2 + 4 k_y h^2 - M g h + 2 K]]
/// ```
///
/// by the quadratic in `w^2`; its modal inertia `I = J + M rho^2`,
/// damping `mu2 = (4 c_y (rho - h)^2 + 4 c_z b^2) / I` and coupling
/// `alpha3 = 8 a b^2 / I`; `F_c = 2 w1 w2 mu1 mu2 / alpha3` and
/// `A0 = F_c / w1^2`.
fn eq39_threshold_m(p: &Value) -> f64 {
    let (m, j, h, b) = (num(&p["m_c"]), num(&p["j_cx"]), num(&p["h"]), num(&p["b"]));
    let (k_z, a, c_z, c_y) = (num(&p["k_z"]), num(&p["a"]), num(&p["c_z"]), num(&p["c_y"]));
    let w1 = (4.0 * k_z / m).sqrt();
    let mu1 = 4.0 * c_z / m;
    let (w2sq, rho) = lower_centre_mode(p);
    let inertia = j + m * rho * rho;
    let mu2 = (4.0 * c_y * (rho - h).powi(2) + 4.0 * c_z * b * b) / inertia;
    let alpha3 = 8.0 * a * b * b / inertia;
    let f_c = 2.0 * w1 * w2sq.sqrt() * mu1 * mu2 / alpha3;
    f_c / (w1 * w1)
}

/// The first-order multiple-scales threshold in the literal projection
/// of Eqs. 14/15 as printed (the lever `R1 + h` in place of the exact
/// `R1 - h`, `R1 = rho` of the exact lower-centre mode), at the
/// excitation frequency `f_hz`, from the first-order theory of the 2:1
/// resonance written out here: the bounce answers `F cos(w t)` with
/// `a1 = F / (2 w1 sqrt((mu1 / 2)^2 + s1^2))` and the sway is the
/// damped Mathieu equation `theta'' + mu2 theta' + (w2^2 + alpha3 a1 cos(w t)) theta = 0`,
/// which grows when `(alpha3 a1 / (4 w2))^2 > (mu2 / 2)^2 + ((s1 + s2) / 2)^2`
/// (`w / 2 - w2 = (s1 + s2) / 2`, with `s1 = w - w1`, `s2 = w1 - 2 w2`);
/// `F = A0 w^2`. In the literal projection `w2^2` is the projected
/// stiffness over `I = J + M R1^2`, no longer `w1^2 / 4`, so `s2` is not
/// zero at the tuned bounce frequency.
fn literal_threshold_m(p: &Value, f_hz: f64) -> f64 {
    let (m, j, h, b) = (num(&p["m_c"]), num(&p["j_cx"]), num(&p["h"]), num(&p["b"]));
    let (k_z, a, c_z) = (num(&p["k_z"]), num(&p["a"]), num(&p["c_z"]));
    let (k_y, c_y, k, g) = (
        num(&p["k_y"]),
        num(&p["c_y"]),
        num(&p["k_arb"]),
        num(&p["g"]),
    );
    let w1 = (4.0 * k_z / m).sqrt();
    let mu1 = 4.0 * c_z / m;
    // The exact lower-centre sway radius R1, as in `eq39_threshold_m`.
    let (_, r1) = lower_centre_mode(p);
    let lever = r1 + h;
    let inertia = j + m * r1 * r1;
    let w2 =
        ((4.0 * k_z * b * b + 4.0 * k_y * lever * lever - m * g * h + 2.0 * k) / inertia).sqrt();
    let mu2 = (4.0 * c_y * lever * lever + 4.0 * c_z * b * b) / inertia;
    let alpha3 = 8.0 * a * b * b / inertia;
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let (s1, s2) = (w - w1, w1 - 2.0 * w2);
    let a1 = 4.0 * w2 / alpha3 * ((mu2 / 2.0).powi(2) + ((s1 + s2) / 2.0).powi(2)).sqrt();
    let f_c = a1 * 2.0 * w1 * ((mu1 / 2.0).powi(2) + s1 * s1).sqrt();
    f_c / (w * w)
}

#[test]
fn the_three_threshold_methods_share_one_json_contract() {
    let f = tuned_bounce_hz();
    let with = |method: &str, extra: &str| {
        json(&argv(&format!(
            "threshold --preset tuned --frequency-hz {f} --format json --method {method} {extra}"
        )))
    };
    let mms = with("mms", "");
    let floquet = with("floquet", "");
    let numerical = with("numerical", FAST_NUMERICAL);
    let reports = [&mms, &floquet, &numerical];
    for (r, m) in reports.iter().zip(["mms", "floquet", "numerical"]) {
        assert_eq!(r["method"], m);
        assert_eq!(r["outcome"], "found", "{m}: {}", r["reason"]);
        assert_eq!(r["reason"], Value::Null);
        assert_eq!(keys(r), keys(&mms), "{m}: top-level keys");
        assert_eq!(
            keys(&r["settings"]),
            keys(&mms["settings"]),
            "{m}: settings"
        );
        assert_eq!(keys(&r["sway"]), keys(&mms["sway"]), "{m}: sway");
        assert_eq!(r["sway"]["kind"], "lower-centre");
        assert!((num(&r["sway"]["frequency_ratio"]) - 2.0).abs() < 1e-9);
    }
    // Method-specific objects: present for their method, null otherwise.
    for (name, owner) in [("mms", 0), ("floquet", 1), ("numerical", 2)] {
        for (k, r) in reports.iter().enumerate() {
            assert_eq!(r[name].is_null(), k != owner, "`{name}` of report {k}");
        }
    }
    assert_eq!(mms["settings"]["projection"], "exact");
    assert_eq!(mms["mms"]["readings"].as_array().map(Vec::len), Some(4));
    assert_eq!(floquet["floquet"]["unstable_block"], "sway");
    assert_orbit_residual(&floquet["floquet"], &floquet["settings"]);
    assert!(numerical["numerical"]["samples"]
        .as_array()
        .is_some_and(|s| s.len() == 7));
    assert_eq!(num(&numerical["initial_roll_rad"]), 1e-4);

    let a_mms = num(&mms["threshold_amplitude_m"]);
    let a_floquet = num(&floquet["threshold_amplitude_m"]);
    let a_numerical = num(&numerical["threshold_amplitude_m"]);
    println!("thresholds: mms {a_mms:.6e}, floquet {a_floquet:.6e}, numerical {a_numerical:.6e} m");
    // Eq. 39 evaluated here from the tuned parameters (the 3.990 mm of
    // the reports).
    let eq39 = eq39_threshold_m(&json(&argv("params --preset tuned --format json")));
    // The program evaluates the same first-order formula through its
    // scaled branch formulas; at the tuned 2:1 point the detunings are
    // rounding (sigma1 from f's shortest form, sigma2 from the 1e-12 root
    // find of k_z) and enter F_c only squared against mu2, so both agree
    // to rounding; 1e-9 relative is far below any change of a coefficient
    // (a factor in alpha3, mu2 or the lever moves it by 1e-2 and more).
    assert!(
        (a_mms / eq39 - 1.0).abs() < 1e-9,
        "{a_mms} vs Eq. 39 {eq39}"
    );
    assert!((eq39 - 3.990e-3).abs() < 0.5e-6, "{eq39}");
    // The first-order MMS leaves out second-order terms that are large
    // for this car body: the bent bounce backbone and the mean bounce that
    // detunes the sway, about 10 % at the saturated bounce (alpha1 a1 /
    // w1^2 ~ 0.25 with the 14 m sway radius). Measured: MMS 3.990 mm,
    // Floquet 4.488 mm, 12.5 % apart; allowed 15 %.
    assert!(
        (a_floquet / a_mms - 1.0).abs() < 0.15,
        "{a_floquet} vs {a_mms}"
    );
    assert!(a_floquet > a_mms);
    // Floquet and the growth of long runs measure the same instability
    // (their difference is the interpolation and the fit, 1e-4 here).
    assert!((a_numerical / a_floquet - 1.0).abs() < 0.01);
    let bracket = numerical["bracket_m"].as_array().expect("bracket");
    assert!(num(&bracket[0]) <= a_numerical && a_numerical <= num(&bracket[1]));

    // The literal projection, as printed in Eqs. 14/15.
    let literal = with("mms", "--projection literal");
    let a_literal = num(&literal["threshold_amplitude_m"]);
    // Against the theory evaluated here; both are the same first-order
    // formula, so they agree to rounding (1e-9 is far below the effect of
    // any coefficient: the lever's sign alone moves it from 4 mm to
    // 142 mm).
    let expected = literal_threshold_m(&json(&argv("params --preset tuned --format json")), f);
    assert!(
        (a_literal / expected - 1.0).abs() < 1e-9,
        "{a_literal} vs {expected}"
    );
    assert!((a_literal / 0.142 - 1.0).abs() < 0.01, "{a_literal}");
    assert_eq!(literal["settings"]["projection"], "literal");
}

#[test]
fn sweep_writes_both_directions_and_the_mms_curve() {
    let dir = tempdir();
    let out = dir.path().join("sweep");
    let f = tuned_bounce_hz();
    let (stdout, _) = run_ok(&argv_with(
        &format!(
            "sweep --model three-dof --preset tuned --over amplitude --from 0 --to 0.008 \
             --steps 3 --frequency-hz {f} --direction both --dt-s 5e-3 --max-time-s 300 \
             --min-time-s 50 --output"
        ),
        &[utf8(&out)],
    ));
    assert!(stdout.is_empty());
    let want = [
        "sweep.csv",
        "sweep.json",
        "sweep.png",
        "sweep.svg",
        "sweep_lateral.png",
        "sweep_lateral.svg",
        "sweep_mms.csv",
        "sweep_relative_bounce.png",
        "sweep_relative_bounce.svg",
    ];
    assert_eq!(files(&out), want);
    for f in want {
        assert_sane_file(&out.join(f));
    }
    let csv = Csv::read(&out.join("sweep.csv"));
    assert_eq!(csv.header, SWEEP_CSV_HEADER);
    let rows = &csv.rows;
    assert_eq!(rows.len(), 6);
    let columns = SWEEP_CSV_HEADER.split(',').count();
    assert!(rows.iter().all(|r| r.len() == columns));
    let amps = |dir: &str| -> Vec<f64> {
        rows.iter()
            .filter(|r| r[0] == dir)
            .map(|r| r[2].parse::<f64>().expect("amplitude"))
            .collect()
    };
    assert_eq!(amps("up"), [0.0, 0.004, 0.008]);
    assert_eq!(amps("down"), [0.008, 0.004, 0.0]);
    // Every row states the initial roll; the first point of each
    // direction starts re-seeded from rest.
    assert!(rows
        .iter()
        .all(|r| r[columns - 1].parse::<f64>() == Ok(1e-4)));
    assert!(rows[0][11] == "true" && rows[3][11] == "true");

    let mms = Csv::read(&out.join("sweep_mms.csv"));
    assert_eq!(mms.header, MMS_CSV_HEADER);
    assert_eq!(mms.rows.len(), 21);
    let meta = read_json(&out.join("sweep.json"));
    assert_eq!(num(&meta["initial_roll_rad"]), 1e-4);
    assert_eq!(meta["over"], "amplitude");
    assert_eq!(meta["points"], 6);
}

/// The shooting residual of the Floquet orbit at the threshold, as a
/// Floquet output reports it: present, and its relative value at most the
/// documented shooting tolerance (`FloquetOptions::tolerance`, relative
/// `1e-12` by default), which the shooting's stopping test guarantees.
fn assert_orbit_residual(floquet: &Value, settings: &Value) {
    let tolerance = num(&settings["shooting_tolerance"]);
    assert_eq!(tolerance, 1e-12, "the documented default");
    let absolute = num(&floquet["orbit_residual"]);
    let relative = num(&floquet["orbit_relative_residual"]);
    assert!(absolute >= 0.0 && relative >= 0.0, "{floquet}");
    assert!(relative <= tolerance, "{floquet}");
    // The relative residual is the absolute one over `|x(0)|max`: both
    // zero or both not.
    assert_eq!(absolute == 0.0, relative == 0.0, "{floquet}");
}

#[test]
fn study_writes_json_or_csv_and_a_figure() {
    let dir = tempdir();
    let out = dir.path().join("json");
    run_ok(&argv_with(
        "study --preset tuned --vary c_z=5e3:1.5e4:3 --at-resonance --method mms --format json \
         --output",
        &[utf8(&out)],
    ));
    let v = read_json(&out.join("study.json"));
    assert_eq!(files(&out), ["study.json", "study.png", "study.svg"]);
    assert_eq!(v["vary"]["name"], "c_z");
    assert_eq!(v["vary"]["unit"], "N s/m");
    assert_eq!(v["method"], "mms");
    assert_eq!(v["kz"], "retuned");
    assert_eq!(v["frequency"]["mode"], "at-resonance");
    let points = v["points"].as_array().expect("points");
    assert_eq!(points.len(), 3);
    let t: Vec<f64> = points
        .iter()
        .map(|p| num(&p["threshold_amplitude_m"]))
        .collect();
    // Eq. 39 at 2:1 and resonance: A_c = mu1 mu2 / alpha3 with mu1 and
    // mu2 growing with c_z; c_z = 1e4 N s/m is the preset's 3.990 mm.
    assert!(t[0] < t[1] && t[1] < t[2], "{t:?}");
    assert!((t[1] - 3.990e-3).abs() < 1e-6);
    for p in points {
        assert!(
            (num(&p["frequency_hz"]) - 2.0 * num(&p["sway_frequency_hz"])).abs() < 1e-9,
            "{p}"
        );
    }

    // CSV, Floquet, a fixed frequency and the preset's k_z held.
    let out = dir.path().join("csv");
    let f = tuned_bounce_hz().to_string();
    run_ok(&argv_with(
        &format!(
            "study --preset tuned --vary k_arb=1.8e6:2.2e6:3 --frequency-hz {f} --hold-kz \
             --method floquet --format csv --threads 2 --output"
        ),
        &[utf8(&out)],
    ));
    assert_eq!(files(&out), ["study.csv", "study.png", "study.svg"]);
    let csv = Csv::read(&out.join("study.csv"));
    assert_eq!(csv.header, format!("k_arb,{STUDY_CSV_COLUMNS}"));
    let rows = &csv.rows;
    assert_eq!(rows.len(), 3);
    let kz: BTreeSet<&str> = rows.iter().map(|r| r[1].as_str()).collect();
    assert_eq!(kz.len(), 1, "k_z held: {kz:?}");
    assert!(rows.iter().all(|r| r[2] == f && r[8] == "found"), "{csv:?}");
    // At a fixed frequency the threshold is least where the sway is tuned
    // to 2:1 (the preset's own k_arb): detuning either way raises it.
    let t: Vec<f64> = rows
        .iter()
        .map(|r| r[6].parse().expect("threshold"))
        .collect();
    assert!(t[1] < t[0] && t[1] < t[2], "{t:?}");

    // JSON and Floquet: every point carries the residual of its orbit.
    let out = dir.path().join("floquet-json");
    run_ok(&argv_with(
        &format!(
            "study --preset tuned --vary k_arb=1.9e6:2.1e6:2 --frequency-hz {f} --hold-kz \
             --method floquet --format json --output"
        ),
        &[utf8(&out)],
    ));
    let v = read_json(&out.join("study.json"));
    let points = v["points"].as_array().expect("points");
    assert_eq!(points.len(), 2);
    for p in points {
        assert_eq!(p["outcome"], "found", "{p}");
        assert_orbit_residual(p, &v["settings"]);
    }
}

#[test]
fn bad_inputs_exit_2_and_write_nothing() {
    let dir = tempdir();
    let out = dir.path().join("out");
    let o = utf8(&out);
    let frequency_sweep = "sweep --preset tuned --over frequency --from";
    let amplitude_sweep = "sweep --preset tuned --over amplitude --from 0 --to 0.01";
    let study = "study --preset tuned --vary";
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{frequency_sweep} 1 --to 1.1 --steps 3"),
            "needs `--amplitude-m`",
        ),
        (
            format!("{amplitude_sweep} --steps 3 --frequency-hz 1 --amplitude-m 0.004"),
            "not `--amplitude-m`",
        ),
        (
            format!("{amplitude_sweep} --steps 0 --frequency-hz 1"),
            "`--steps`",
        ),
        (
            format!("{frequency_sweep} 1 --to 1 --steps 3 --amplitude-m 0.004"),
            "must differ",
        ),
        (
            format!("{frequency_sweep} -1 --to 1 --steps 3 --amplitude-m 0.004"),
            "positive",
        ),
        (
            format!("{amplitude_sweep} --steps 3 --frequency-hz 1 --dt-s -1"),
            "`--dt-s`",
        ),
        (
            format!("{amplitude_sweep} --steps 3 --frequency-hz 1 --initial-roll-rad 0"),
            "`--initial-roll-rad`",
        ),
        (
            "sweep --model ten-dof --over amplitude --from 0 --to 0.01 --steps 3 --frequency-hz 1"
                .into(),
            "ten-dof",
        ),
        (
            "sweep --preset tunde --over amplitude --from 0 --to 0.01 --steps 3 --frequency-hz 1"
                .into(),
            "unknown preset",
        ),
        (
            format!("{study} k_q=1:2:3 --at-resonance"),
            "unknown parameter `k_q`",
        ),
        (format!("{study} c_z=1:2 --at-resonance"), "`--vary`"),
        (format!("{study} c_z --at-resonance"), "NAME=FROM:TO:N"),
        (
            format!("{study} c_z=1e4:2e4:3 --frequency-hz -1"),
            "`--frequency-hz`",
        ),
        (
            format!("{study} c_z=1e4:2e4:3 --at-resonance --method numerical --initial-roll-rad 0"),
            "`--initial-roll-rad`",
        ),
        (
            format!("{study} c_z=1e4:2e4:3 --at-resonance --frequency-hz 1"),
            "cannot be used with",
        ),
        (format!("{study} c_z=1e4:2e4:3"), "--frequency-hz"),
    ];
    for (line, want) in &cases {
        let args = argv_with(line, &["--output", o]);
        let (stdout, _) = run_refused(&args, want);
        assert!(stdout.is_empty());
        assert!(!out.exists(), "{args:?} left output");
    }
    // The threshold command writes to stdout: nothing there on bad input.
    let f = tuned_bounce_hz();
    for (flags, want) in [
        (
            "--method numerical --initial-roll-rad 0",
            "`--initial-roll-rad`",
        ),
        ("--method numerical --fit-from-s 2000", "`--fit-from-s`"),
        ("--method numerical --refine-points 0", "`--refine-points`"),
        ("--method mms --amplitude-max-m -1", "`--amplitude-max-m`"),
        (
            "--method floquet --retry-refinements 17",
            "`--retry-refinements` 17 is above the limit of 16",
        ),
    ] {
        let line = format!("threshold --preset tuned --frequency-hz {f} {flags} --format json");
        let (stdout, err) = run_refused(&argv(&line), want);
        assert_one_line(&err);
        assert!(stdout.is_empty());
    }
}

#[test]
fn the_quick_sway_section_writes_its_files_and_claims() {
    let (out, _) = quick_reproduction();
    let summary = read_json(&out.join("summary.json"));
    let report = summary["sections"]
        .as_array()
        .expect("sections")
        .iter()
        .find(|s| s["name"] == "sway")
        .expect("the sway section");
    let files: Vec<&str> = report["files"]
        .as_array()
        .expect("files")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(files.len() > 60, "{} files", files.len());
    for f in &files {
        assert_sane_file(&out.join(f));
    }
    for stem in [
        "fig6_relative_bounce",
        "fig6_roll",
        "fig6_lateral",
        "fig7_8mm_roll",
        "fig7_4_5mm_roll",
        "fig8_roll",
        "fig9_4_5mm_roll",
        "fig9_8mm_lateral",
    ] {
        for ext in ["svg", "png"] {
            let name = format!("{stem}.{ext}");
            assert!(files.contains(&name.as_str()), "{name} not written");
        }
    }
    let claims = report["claims"].as_array().expect("claims");
    let claim = |id: &str| match claims.iter().find(|c| c["id"] == id) {
        Some(c) => c,
        None => panic!("claim {id} missing"),
    };
    let text = |c: &Value, key: &str| c[key].as_str().unwrap_or_default().to_owned();
    for id in [
        "threshold_3_1_mm_mms_exact",
        "threshold_3_1_mm_mms_literal",
        "threshold_3_1_mm_floquet",
        "threshold_3_1_mm_numerical",
        "relative_bounce_saturates",
        "lateral_grows_with_excitation",
        "mms_matches_rk4_8_mm",
        "narrow_excitation_band",
        "fig9_energy_transfer_4_5mm",
        "fig9_energy_transfer_8mm",
        "threshold_grows_with_secondary_damping",
        "threshold_grows_with_sway_frequency",
        "lower_sway_needs_small_lateral_damping",
    ] {
        let c = claim(id);
        for key in ["computed", "criterion", "paper"] {
            assert!(!text(c, key).is_empty(), "{key} in {c}");
        }
        assert_eq!(c["preset"], "tuned");
    }
    // The thresholds are those of the CLI test above, and none is 3.1 mm.
    assert!(text(claim("threshold_3_1_mm_mms_exact"), "computed").starts_with("3.990 mm"));
    assert!(text(claim("threshold_3_1_mm_floquet"), "computed").starts_with("4.488 mm"));
    for id in ["mms_exact", "mms_literal", "floquet", "numerical"] {
        assert_eq!(
            claim(&format!("threshold_3_1_mm_{id}"))["status"],
            "differs"
        );
    }
    // 4.5 mm is within 0.3 % of the tuned preset's threshold: no sway grows.
    assert_eq!(claim("fig9_energy_transfer_4_5mm")["status"], "differs");
}
