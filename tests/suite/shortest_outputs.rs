//! Every table that a subcommand writes (its CSV files, its text on
//! stdout) gives its numbers in shortest round-trip form: each numeric
//! CSV field reads back as an `f64` whose shortest digits are its own, no
//! longer than the shorter of the plain and exponent forms; a tiny value
//! (a state of 4.9e-143) is written with an exponent, not as a decimal of
//! 150 characters. The checks of the form are `cli_support`'s
//! `assert_shortest`, written from Rust's `{:e}` (the shortest digits
//! that read back) and the lengths of the two forms, not from the
//! program's `Shortest`.

use std::path::Path;

use crate::cli_support::{argv, argv_with, assert_shortest, run_ok, tempdir};

/// The tiny value of the issue, as given on the command line.
const TINY: &str = "4.9e-143";

/// The longest numeric field allowed: 17 significant digits, a sign, a
/// point and an exponent of four characters make 24.
const LONGEST_NUMBER: usize = 24;

/// A field is numeric when it starts like a number; then it must read as
/// an `f64` (a word such as `up`, `true`, `found` or a label is not
/// numeric).
fn is_numeric(field: &str) -> bool {
    field
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit() || c == '-' || c == '.')
}

/// Checks a CSV file: every numeric field of every row reads back and is
/// in shortest form; returns the numeric fields.
fn check_csv(path: &Path) -> Vec<String> {
    let name = path.display().to_string();
    let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut numeric = Vec::new();
    let mut rows = 0;
    for (n, record) in reader.records().enumerate() {
        // Records of unequal length are an error of the reader.
        let record = record.unwrap_or_else(|e| panic!("{name} record {}: {e}", n + 1));
        rows += 1;
        for f in record.iter().filter(|f| is_numeric(f)) {
            assert!(
                f.parse::<f64>().is_ok(),
                "{name} record {}: `{f}` does not read back as a number",
                n + 1
            );
            assert!(
                f.len() <= LONGEST_NUMBER,
                "{name} record {}: `{f}` is {} characters long",
                n + 1,
                f.len()
            );
            numeric.push(f.to_owned());
        }
    }
    assert!(rows > 0, "{name} has no rows");
    assert_shortest(&name, &numeric.join("\n"));
    numeric
}

/// The fields with a tiny value (below 1e-100 in magnitude, not zero)
/// are written with an exponent; at least one is there.
fn assert_tiny_with_exponent(what: &str, fields: &[String]) {
    let tiny: Vec<&String> = fields
        .iter()
        .filter(|f| f.parse::<f64>().is_ok_and(|v| v != 0.0 && v.abs() < 1e-100))
        .collect();
    assert!(!tiny.is_empty(), "{what}: no tiny value in {fields:?}");
    for f in tiny {
        assert!(f.contains('e'), "{what}: `{f}` has no exponent");
    }
}

#[test]
fn every_subcommand_writes_its_numbers_in_shortest_round_trip_form() {
    let root = tempdir();
    let dir = |name: &str| root.path().join(name);
    let d = |name: &str| dir(name).display().to_string();

    // sweep of the 3-DOF and of a generic model, each from a tiny roll:
    // the roll and lateral columns hold values of order 1e-143.
    let out = d("sweep");
    run_ok(&argv_with(
        "sweep --preset tuned --over amplitude --from 0.001 --to 0.002 --steps 2 \
         --frequency-hz 1 --dt-s 0.01 --max-time-s 2 --min-time-s 1 --initial-roll-rad",
        &[TINY, "--output", &out],
    ));
    let fields = check_csv(&dir("sweep/sweep.csv"));
    assert_tiny_with_exponent("sweep.csv", &fields);
    check_csv(&dir("sweep/sweep_mms.csv"));
    let out = d("sweep_air");
    run_ok(&argv_with(
        "sweep --model three-dof-air --over amplitude --from 0.001 --to 0.002 --steps 2 \
         --frequency-hz 1 --dt-s 0.01 --max-time-s 2 --min-time-s 1 --initial-roll-rad",
        &[TINY, "--output", &out],
    ));
    let fields = check_csv(&dir("sweep_air/sweep.csv"));
    assert_tiny_with_exponent("generic sweep.csv", &fields);

    // study: the 3-DOF's multiple scales and a generic Floquet study.
    let out = d("study");
    run_ok(&argv_with(
        "study --preset tuned --vary h=0.5:0.6:3 --method mms --frequency-hz 1 --format csv --output",
        &[&out],
    ));
    check_csv(&dir("study/study.csv"));
    let out = d("study_air");
    run_ok(&argv_with(
        "study --model three-dof-air --vary h=0.5:0.6:2 --method floquet --frequency-hz 1 \
         --amplitude-max-m 0.01 --steps-per-period 32 --scan-points 3 --relative-tolerance 0.1 \
         --format csv --output",
        &[&out],
    ));
    check_csv(&dir("study_air/study.csv"));

    // chart, in two shards, merged.
    for k in ["1/2", "2/2"] {
        let out = d(&format!("chart_{}", &k[..1]));
        run_ok(&argv_with(
            "chart --preset tuned --frequency-hz 0.9:1.1:3 --amplitude-m 0:0.01:2 \
             --steps-per-period 32 --shard",
            &[k, "--output", &out],
        ));
    }
    let (s1, s2, merged) = (d("chart_1"), d("chart_2"), d("chart"));
    run_ok(&argv_with("merge --output", &[&merged, &s1, &s2]));
    check_csv(&dir("chart_1/chart.shard-1-of-2.csv"));
    check_csv(&dir("chart/chart.csv"));

    // An ensemble from a tiny roll, in two shards, merged: the roll's
    // largest value and RMS are of order 1e-143.
    let mut shards = Vec::new();
    for k in ["1/2", "2/2"] {
        let file = d(&format!("ens_{}.csv", &k[..1]));
        let init = format!("theta_c={TINY}");
        run_ok(&argv_with(
            "simulate --preset tuned --frequency-hz 0.9:1.1:2 --amplitude-m 0.001:0.002:2 \
             --duration-s 1 --dt-s 0.01 --init",
            &[&init, "--shard", k, "--output", &file],
        ));
        shards.push(file);
    }
    let fields = check_csv(Path::new(&shards[0]));
    assert_tiny_with_exponent("ensemble shard", &fields);
    let merged = d("ensemble");
    run_ok(&argv_with(
        "merge --output",
        &[&merged, &shards[0], &shards[1]],
    ));
    let fields = check_csv(&dir("ensemble/ensemble.csv"));
    assert_tiny_with_exponent("ensemble.csv", &fields);

    // A time history from a tiny roll.
    let file = d("history.csv");
    run_ok(&argv_with(
        "simulate --preset tuned --amplitude-m 0.001 --frequency-hz 1 --duration-s 0.5 \
         --dt-s 0.01 --init",
        &[&format!("theta_c={TINY}"), "--output", &file],
    ));
    let fields = check_csv(Path::new(&file));
    assert_tiny_with_exponent("simulate csv", &fields);

    // continue: points.csv and the text summary.
    let out = d("cont");
    let (text, _) = run_ok(&argv_with(
        "continue --preset tuned --param frequency --from 0.9 --to 1.0 --amplitude 0.001 \
         --max-points 3 --format text --output",
        &[&out],
    ));
    check_csv(&dir("cont/points.csv"));
    assert_shortest("continue text", &text);

    // response as CSV, from every input to every DOF of both models.
    for model in ["three-dof", "ten-dof"] {
        let file = d(&format!("response_{model}.csv"));
        run_ok(&argv_with(
            "response --frequency-hz 0.5:2:4 --format csv --model",
            &[model, "--output", &file],
        ));
        check_csv(Path::new(&file));
    }

    // The text tables on stdout.
    for line in [
        "modes --preset tuned",
        "modes --model ten-dof",
        "resonances --preset tuned --frequency-hz 1",
        "threshold --preset tuned --frequency-hz 1 --method mms",
        "threshold --preset tuned --frequency-hz 1 --method floquet --amplitude-max-m 0.01 \
         --steps-per-period 32 --scan-points 3",
        "tune --param k_z --ratio 0.5 --mode 1 --mode 2",
    ] {
        let (text, _) = run_ok(&argv(line));
        assert!(!text.trim().is_empty(), "{line}: no output");
        assert_shortest(line, &text);
    }

    // The air spring's fit as CSV.
    let file = d("fit.csv");
    run_ok(&argv_with(
        "airspring fit --amplitude-m 0.01:0.02:3 --max-periods 3 --samples-per-period 8 \
         --tolerance 0.1 --format csv --output",
        &[&file],
    ));
    check_csv(Path::new(&file));

    // A data table of reproduce.
    let out = d("rep");
    run_ok(&argv_with("reproduce --quick --only modes --out", &[&out]));
    for preset in ["paper", "tuned"] {
        check_csv(&dir(&format!("rep/modes_three_dof_{preset}.csv")));
    }
}
