//! `carbody continue` through its library entry
//! (`carbody::continuation_cli::run_continue`): the amplitude continuation
//! of the tuned 3-DOF writes its points, JSON and diagrams, and bad input
//! is refused.

use clap::Parser;
use serde_json::Value;

use carbody::cli::CliError;
use carbody::continuation_cli::{run_continue, ContinueArgs, POINTS_CSV_COLUMNS};

#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: ContinueArgs,
}

fn parse(line: &[&str]) -> Result<ContinueArgs, clap::Error> {
    Cli::try_parse_from(std::iter::once("continue").chain(line.iter().copied())).map(|c| c.args)
}

/// The amplitude continuation of the tuned 3-DOF at its bounce
/// frequency writes the three kinds of output; the JSON names the
/// period doubling, the switched branch has period 2T, and a missing
/// `--frequency-hz` is bad input.
#[test]
fn writes_points_json_and_diagrams() {
    let dir = match tempfile::tempdir() {
        Ok(d) => d,
        Err(e) => panic!("{e}"),
    };
    let out = dir.path().join("out");
    let out_text = out.to_string_lossy().into_owned();
    let args = match parse(&[
        "--param",
        "amplitude",
        "--from",
        "0.001",
        "--to",
        "0.006",
        "--frequency-hz",
        "1.0194130127711776",
        "--switch-at-pd",
        "--output",
        &out_text,
        "--format",
        "json",
    ]) {
        Ok(a) => a,
        Err(e) => panic!("{e}"),
    };
    let model = match carbody::presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    if let Err(e) = run_continue(&model, 0, &args) {
        panic!("{e}");
    }
    let text = match std::fs::read_to_string(out.join("continuation.json")) {
        Ok(t) => t,
        Err(e) => panic!("{e}"),
    };
    let v: Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    };
    let bifurcations = v["bifurcations"].as_array().cloned().unwrap_or_default();
    assert_eq!(bifurcations.len(), 1, "{bifurcations:?}");
    assert_eq!(bifurcations[0]["kind"], "period-doubling");
    let a = bifurcations[0]["parameter"].as_f64().unwrap_or(f64::NAN);
    assert!(a > 0.001 && a < 0.006, "{a}");
    assert_eq!(v["stop"]["kind"], "range-left");
    assert_eq!(v["branches"][1]["period_multiple"], 2);
    // Every point carries its shooting residual; the corrector stops at
    // `tolerance (1 + |x|max)` (1e-10 by default) on the same RK4 grid,
    // so the residual integrated again stays below it.
    let points = v["points"].as_array().cloned().unwrap_or_default();
    assert!(!points.is_empty());
    for p in &points {
        let r = p["residual"].as_f64().unwrap_or(f64::NAN);
        let rel = p["relative_residual"].as_f64().unwrap_or(f64::NAN);
        let xmax = p["state"]
            .as_array()
            .map(|s| {
                s.iter()
                    .filter_map(Value::as_f64)
                    .fold(0.0_f64, |m, x| m.max(x.abs()))
            })
            .unwrap_or(f64::NAN);
        assert!((0.0..=1e-10 * (1.0 + xmax)).contains(&r), "{p}");
        assert!(
            (rel * xmax.max(1.491_668_146_240_041_3e-154) - r).abs() <= 1e-15 * r,
            "{p}"
        );
    }
    let csv = std::fs::read_to_string(out.join("points.csv")).unwrap_or_default();
    assert!(csv.starts_with(POINTS_CSV_COLUMNS));
    assert!(csv.lines().any(|l| l.starts_with("1,2,")));
    for dof in ["z_c", "y_c", "theta_c"] {
        for ext in ["svg", "png"] {
            assert!(out.join(format!("diagram_{dof}.{ext}")).is_file());
        }
    }

    let missing = match parse(&[
        "--param",
        "amplitude",
        "--from",
        "0.001",
        "--to",
        "0.01",
        "--output",
        "x",
    ]) {
        Ok(a) => a,
        Err(e) => panic!("{e}"),
    };
    assert!(matches!(
        run_continue(&model, 0, &missing),
        Err(CliError::BadInput(_))
    ));
    assert!(matches!(
        run_continue(&model, 1, &args),
        Err(CliError::BadInput(_))
    ));
    assert!(parse(&[
        "--param",
        "frequency",
        "--from",
        "1",
        "--to",
        "2",
        "--output",
        "x",
        "--two-param",
        "amplitude"
    ])
    .is_err());
}
