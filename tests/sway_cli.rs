//! The sway commands end to end: one JSON contract for the three
//! threshold methods (`threshold --method mms|floquet|numerical`), the
//! `sweep` and `study` files, bad inputs, and the reproduction's sway
//! section in quick mode.

use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

use carbody::reproduce::{self, Context, Status};
use carbody::sway::{MMS_CSV_HEADER, STUDY_CSV_COLUMNS, SWEEP_CSV_HEADER};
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
    serde_json::from_str(&out).expect("json")
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default()
}

/// The tuned preset's bounce frequency (Hz) from `carbody params`.
fn tuned_bounce_hz() -> String {
    let p = json(&["params", "--preset", "tuned", "--format", "json"]);
    format!(
        "{}",
        (4.0 * num(&p["k_z"]) / num(&p["m_c"])).sqrt() / (2.0 * PI)
    )
}

/// Short numerical runs (900 s of 2 ms steps, fit after 500 s) over a
/// bracket around the threshold: the same estimate as the defaults to
/// about 1e-4 (the rate is nearly linear in the amplitude there).
const FAST_NUMERICAL: [&str; 16] = [
    "--amplitude-min-m",
    "0.003",
    "--amplitude-max-m",
    "0.006",
    "--scan-points",
    "4",
    "--refine-rounds",
    "1",
    "--refine-points",
    "3",
    "--dt-s",
    "2e-3",
    "--duration-s",
    "900",
    "--fit-from-s",
    "500",
];

#[test]
fn the_three_threshold_methods_share_one_json_contract() {
    let f = tuned_bounce_hz();
    let base = [
        "threshold",
        "--preset",
        "tuned",
        "--frequency-hz",
        &f,
        "--format",
        "json",
        "--method",
    ];
    let with = |method: &str, extra: &[&str]| {
        let mut args: Vec<&str> = base.to_vec();
        args.push(method);
        args.extend_from_slice(extra);
        json(&args)
    };
    let mms = with("mms", &[]);
    let floquet = with("floquet", &[]);
    let numerical = with("numerical", &FAST_NUMERICAL);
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
    assert!(numerical["numerical"]["samples"]
        .as_array()
        .is_some_and(|s| s.len() == 7));
    assert_eq!(num(&numerical["initial_roll_rad"]), 1e-4);

    let a_mms = num(&mms["threshold_amplitude_m"]);
    let a_floquet = num(&floquet["threshold_amplitude_m"]);
    let a_numerical = num(&numerical["threshold_amplitude_m"]);
    println!("thresholds: mms {a_mms:.6e}, floquet {a_floquet:.6e}, numerical {a_numerical:.6e} m");
    // The first-order value of model-core's tests.
    assert!((a_mms - 3.990e-3).abs() < 1e-6, "{a_mms}");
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
    let literal = with("mms", &["--projection", "literal"]);
    let a_literal = num(&literal["threshold_amplitude_m"]);
    assert!((a_literal / 0.142 - 1.0).abs() < 0.01, "{a_literal}");
    assert_eq!(literal["settings"]["projection"], "literal");
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn non_empty(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.len() > 0)
}

#[test]
fn sweep_writes_both_directions_and_the_mms_curve() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("sweep");
    let f = tuned_bounce_hz();
    let (code, stdout, err) = run(&[
        "sweep",
        "--model",
        "three-dof",
        "--preset",
        "tuned",
        "--over",
        "amplitude",
        "--from",
        "0",
        "--to",
        "0.008",
        "--steps",
        "3",
        "--frequency-hz",
        &f,
        "--direction",
        "both",
        "--dt-s",
        "5e-3",
        "--max-time-s",
        "300",
        "--min-time-s",
        "50",
        "--output",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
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
        assert!(non_empty(&out.join(f)), "{f} is empty");
    }
    let csv = std::fs::read_to_string(out.join("sweep.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(SWEEP_CSV_HEADER));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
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
    assert!(rows.iter().all(|r| r[columns - 1] == "0.0001"));
    assert!(rows[0][11] == "true" && rows[3][11] == "true");

    let mms = std::fs::read_to_string(out.join("sweep_mms.csv")).expect("mms");
    let mut lines = mms.lines();
    assert_eq!(lines.next(), Some(MMS_CSV_HEADER));
    assert_eq!(lines.count(), 21);
    let meta: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).expect("json"))
            .expect("json");
    assert_eq!(num(&meta["initial_roll_rad"]), 1e-4);
    assert_eq!(meta["over"], "amplitude");
    assert_eq!(meta["points"], 6);
}

#[test]
fn study_writes_json_or_csv_and_a_figure() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("json");
    let v = {
        let (code, _, err) = run(&[
            "study",
            "--preset",
            "tuned",
            "--vary",
            "c_z=5e3:1.5e4:3",
            "--at-resonance",
            "--method",
            "mms",
            "--format",
            "json",
            "--output",
            out.to_str().expect("utf8"),
        ]);
        assert_eq!(code, 0, "{err}");
        let text = std::fs::read_to_string(out.join("study.json")).expect("study.json");
        serde_json::from_str::<Value>(&text).expect("json")
    };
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
    let f = tuned_bounce_hz();
    let (code, _, err) = run(&[
        "study",
        "--preset",
        "tuned",
        "--vary",
        "k_arb=1.8e6:2.2e6:3",
        "--frequency-hz",
        &f,
        "--hold-kz",
        "--method",
        "floquet",
        "--format",
        "csv",
        "--threads",
        "2",
        "--output",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(files(&out), ["study.csv", "study.png", "study.svg"]);
    let csv = std::fs::read_to_string(out.join("study.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(format!("k_arb,{STUDY_CSV_COLUMNS}").as_str())
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    let kz: BTreeSet<&str> = rows.iter().map(|r| r[1]).collect();
    assert_eq!(kz.len(), 1, "k_z held: {kz:?}");
    assert!(rows.iter().all(|r| r[2] == f && r[8] == "found"), "{csv}");
    // At a fixed frequency the threshold is least where the sway is tuned
    // to 2:1 (the preset's own k_arb): detuning either way raises it.
    let t: Vec<f64> = rows
        .iter()
        .map(|r| r[6].parse().expect("threshold"))
        .collect();
    assert!(t[1] < t[0] && t[1] < t[2], "{t:?}");
}

#[test]
fn bad_inputs_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let o = out.to_str().expect("utf8");
    let sweep = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec!["sweep", "--preset", "tuned"];
        v.extend_from_slice(extra);
        v
    };
    let study = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec!["study", "--preset", "tuned"];
        v.extend_from_slice(extra);
        v
    };
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            sweep(&[
                "--over",
                "frequency",
                "--from",
                "1",
                "--to",
                "1.1",
                "--steps",
                "3",
            ]),
            "needs `--amplitude-m`",
        ),
        (
            sweep(&[
                "--over",
                "amplitude",
                "--from",
                "0",
                "--to",
                "0.01",
                "--steps",
                "3",
                "--frequency-hz",
                "1",
                "--amplitude-m",
                "0.004",
            ]),
            "not `--amplitude-m`",
        ),
        (
            sweep(&[
                "--over",
                "amplitude",
                "--from",
                "0",
                "--to",
                "0.01",
                "--steps",
                "0",
                "--frequency-hz",
                "1",
            ]),
            "`--steps`",
        ),
        (
            sweep(&[
                "--over",
                "frequency",
                "--from",
                "1",
                "--to",
                "1",
                "--steps",
                "3",
                "--amplitude-m",
                "0.004",
            ]),
            "must differ",
        ),
        (
            sweep(&[
                "--over",
                "frequency",
                "--from",
                "-1",
                "--to",
                "1",
                "--steps",
                "3",
                "--amplitude-m",
                "0.004",
            ]),
            "positive",
        ),
        (
            sweep(&[
                "--over",
                "amplitude",
                "--from",
                "0",
                "--to",
                "0.01",
                "--steps",
                "3",
                "--frequency-hz",
                "1",
                "--dt-s",
                "-1",
            ]),
            "`--dt-s`",
        ),
        (
            sweep(&[
                "--over",
                "amplitude",
                "--from",
                "0",
                "--to",
                "0.01",
                "--steps",
                "3",
                "--frequency-hz",
                "1",
                "--initial-roll-rad",
                "0",
            ]),
            "`--initial-roll-rad`",
        ),
        (
            vec![
                "sweep",
                "--model",
                "ten-dof",
                "--over",
                "amplitude",
                "--from",
                "0",
                "--to",
                "0.01",
                "--steps",
                "3",
                "--frequency-hz",
                "1",
            ],
            "ten-dof",
        ),
        (
            vec![
                "sweep",
                "--preset",
                "tunde",
                "--over",
                "amplitude",
                "--from",
                "0",
                "--to",
                "0.01",
                "--steps",
                "3",
                "--frequency-hz",
                "1",
            ],
            "unknown preset",
        ),
        (
            study(&["--vary", "k_q=1:2:3", "--at-resonance"]),
            "unknown parameter `k_q`",
        ),
        (study(&["--vary", "c_z=1:2", "--at-resonance"]), "`--vary`"),
        (
            study(&["--vary", "c_z", "--at-resonance"]),
            "NAME=FROM:TO:N",
        ),
        (
            study(&["--vary", "c_z=1e4:2e4:3", "--frequency-hz", "-1"]),
            "`--frequency-hz`",
        ),
        (
            study(&[
                "--vary",
                "c_z=1e4:2e4:3",
                "--at-resonance",
                "--method",
                "numerical",
                "--initial-roll-rad",
                "0",
            ]),
            "`--initial-roll-rad`",
        ),
        (
            study(&[
                "--vary",
                "c_z=1e4:2e4:3",
                "--at-resonance",
                "--frequency-hz",
                "1",
            ]),
            "cannot be used with",
        ),
        (study(&["--vary", "c_z=1e4:2e4:3"]), "--frequency-hz"),
    ];
    for (mut args, want) in cases {
        args.extend_from_slice(&["--output", o]);
        let (code, stdout, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: expected `{want}` in {err}");
        assert!(stdout.is_empty());
        assert!(!out.exists(), "{args:?} left output");
    }
    // The threshold command writes to stdout: nothing there on bad input.
    let f = tuned_bounce_hz();
    for (extra, want) in [
        (
            vec!["--method", "numerical", "--initial-roll-rad", "0"],
            "`--initial-roll-rad`",
        ),
        (
            vec!["--method", "numerical", "--fit-from-s", "2000"],
            "`--fit-from-s`",
        ),
        (
            vec!["--method", "numerical", "--refine-points", "0"],
            "`--refine-points`",
        ),
        (
            vec!["--method", "mms", "--amplitude-max-m", "-1"],
            "`--amplitude-max-m`",
        ),
    ] {
        let mut args = vec!["threshold", "--preset", "tuned", "--frequency-hz", &f];
        args.extend_from_slice(&extra);
        args.extend_from_slice(&["--format", "json"]);
        let (code, stdout, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: expected `{want}` in {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(stdout.is_empty());
    }
}

#[test]
fn the_quick_sway_section_writes_its_files_and_claims() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ctx = Context {
        out: dir.path().to_path_buf(),
        quick: true,
        progress: false,
    };
    let report = match reproduce::sway::run(&ctx) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(report.name, "sway");
    assert!(report.files.len() > 60, "{} files", report.files.len());
    for f in &report.files {
        assert!(
            non_empty(&dir.path().join(f)),
            "{} missing or empty",
            f.display()
        );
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
            assert!(
                report
                    .files
                    .iter()
                    .any(|f| f.to_str() == Some(name.as_str())),
                "{name} not written"
            );
        }
    }
    let claim = |id: &str| match report.claims.iter().find(|c| c.id == id) {
        Some(c) => c,
        None => panic!("claim {id} missing"),
    };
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
        assert!(
            !c.computed.is_empty() && !c.criterion.is_empty() && !c.paper.is_empty(),
            "{c:?}"
        );
        assert_eq!(c.preset, "tuned");
    }
    // The thresholds are those of the CLI test above, and none is 3.1 mm.
    assert!(claim("threshold_3_1_mm_mms_exact")
        .computed
        .starts_with("3.990 mm"));
    assert!(claim("threshold_3_1_mm_floquet")
        .computed
        .starts_with("4.488 mm"));
    for id in ["mms_exact", "mms_literal", "floquet", "numerical"] {
        assert_eq!(
            claim(&format!("threshold_3_1_mm_{id}")).status,
            Status::Differs
        );
    }
    // 4.5 mm is within 0.3 % of the tuned preset's threshold: no sway grows.
    assert_eq!(claim("fig9_energy_transfer_4_5mm").status, Status::Differs);
}
