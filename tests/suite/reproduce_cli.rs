//! `carbody reproduce --quick` end to end: every promised file, sane
//! contents, the report equal to the JSON, reruns and refusals.

use crate::cli_support::{
    argv_with, assert_one_line, assert_sane_file, files, quick_reproduction, read, read_json,
    run_ok, run_refused, tempdir, utf8, Csv,
};

#[test]
fn quick_reproduction_writes_every_promised_file() {
    let (out, stdout) = quick_reproduction();
    assert!(stdout.contains("claims:"), "{stdout}");

    let summary = read_json(&out.join("summary.json"));
    let report = read(&out.join("report.md"));
    let sections = summary["sections"].as_array().expect("sections");
    let names: Vec<&str> = sections.iter().filter_map(|s| s["name"].as_str()).collect();
    for want in ["modes", "compare", "chart"] {
        assert!(
            names.contains(&want),
            "section {want} missing from {names:?}"
        );
    }
    let mut n_files = 0;
    for s in sections {
        for f in s["files"].as_array().expect("files") {
            assert_sane_file(&out.join(f.as_str().expect("path")));
            n_files += 1;
        }
        for c in s["claims"].as_array().expect("claims") {
            let computed = c["computed"].as_str().expect("computed");
            // The report shows the same numbers as the JSON.
            assert!(
                report.contains(&computed.replace('|', "\\|")),
                "report.md lacks `{computed}`"
            );
            let status = c["status"].as_str().expect("status");
            assert!(["reproduced", "differs", "partly"].contains(&status));
            if status != "reproduced" {
                assert!(
                    !c["reason"].as_str().unwrap_or_default().is_empty(),
                    "claim {} differs without a reason",
                    c["id"]
                );
            }
        }
    }
    assert!(n_files >= 10, "only {n_files} files");
    // Documented CSV headers.
    let head = |p: &str| Csv::read(&out.join(p)).header;
    assert_eq!(
        head("modes_three_dof_paper.csv"),
        "mode,label,frequency_hz,damped_frequency_hz,damping_ratio,dominant_dof,sway_radius_m"
    );
    assert_eq!(
        head("chart/chart.csv"),
        "frequency_hz,amplitude_m,max_multiplier,growth_rate_per_s,stable"
    );
}

/// `--only` writes one section; a rerun into the same directory replaces
/// the files cleanly (the directory is carbody's).
#[test]
fn only_one_section_and_a_clean_rerun() {
    let dir = tempdir();
    let out = dir.path().join("out");
    let out_s = utf8(&out);
    for _ in 0..2 {
        run_ok(&argv_with("reproduce --quick --only modes --out", &[out_s]));
        let summary = read_json(&out.join("summary.json"));
        let sections = summary["sections"].as_array().expect("sections");
        assert_eq!(sections.len(), 1);
        assert_eq!(sections[0]["name"], "modes");
        for f in sections[0]["files"].as_array().expect("files") {
            assert_sane_file(&out.join(f.as_str().expect("path")));
        }
        let leftovers: Vec<_> = std::fs::read_dir(&out)
            .expect("ls")
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    }
}

#[test]
fn a_foreign_directory_is_not_overwritten() {
    let dir = tempdir();
    std::fs::write(dir.path().join("notes.txt"), b"mine").expect("write");
    let (_, err) = run_refused(
        &argv_with("reproduce --quick --out", &[utf8(dir.path())]),
        "not written by carbody",
    );
    assert_one_line(&err);
    assert_eq!(files(dir.path()).len(), 1, "nothing may be added");
    assert!(!dir.path().join("summary.json").exists());
}

#[test]
fn an_unknown_section_exits_2() {
    let dir = tempdir();
    let out = dir.path().join("o");
    run_refused(
        &argv_with("reproduce --only modez --out", &[utf8(&out)]),
        "unknown section `modez`",
    );
    assert!(!out.exists());
}
