//! `carbody reproduce --quick` end to end: every promised file, sane
//! contents, the report equal to the JSON, reruns and refusals.

use std::path::Path;
use std::process::Command;

fn carbody(args: &[&str]) -> (i32, String, String) {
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

#[test]
fn quick_reproduction_writes_every_promised_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let out_s = out.to_str().expect("utf8");
    let (code, stdout, err) = carbody(&["reproduce", "--quick", "--out", out_s]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("claims:"), "{stdout}");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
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
            let f = f.as_str().expect("path");
            let p = out.join(f);
            let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 0, "{f} missing or empty");
            if f.ends_with(".png") {
                let bytes = std::fs::read(&p).expect("png");
                assert_eq!(&bytes[1..4], b"PNG", "{f} is not a PNG");
            }
            if f.ends_with(".svg") {
                let text = std::fs::read_to_string(&p).expect("svg");
                assert!(text.contains("<svg"), "{f} is not an SVG");
            }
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
    let head = |p: &str| {
        std::fs::read_to_string(out.join(p))
            .expect("csv")
            .lines()
            .next()
            .unwrap_or_default()
            .to_owned()
    };
    assert_eq!(
        head("modes_three_dof_paper.csv"),
        "mode,label,frequency_hz,damped_frequency_hz,damping_ratio,dominant_dof,sway_radius_m"
    );
    assert_eq!(
        head("chart/chart.csv"),
        "frequency_hz,amplitude_m,max_multiplier,growth_rate_per_s,stable"
    );

    // A rerun replaces the files cleanly (the directory is carbody's).
    let (code, _, err) = carbody(&["reproduce", "--quick", "--out", out_s, "--only", "modes"]);
    assert_eq!(code, 0, "{err}");
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .expect("ls")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn a_foreign_directory_is_not_overwritten() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("notes.txt"), b"mine").expect("write");
    let (code, _, err) = carbody(&[
        "reproduce",
        "--quick",
        "--out",
        dir.path().to_str().expect("utf8"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not written by carbody"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let files: Vec<_> = std::fs::read_dir(dir.path()).expect("ls").collect();
    assert_eq!(files.len(), 1, "nothing may be added");
    assert!(!Path::new(&dir.path().join("summary.json")).exists());
}

#[test]
fn an_unknown_section_exits_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("o");
    let (code, _, err) = carbody(&[
        "reproduce",
        "--out",
        out.to_str().expect("utf8"),
        "--only",
        "modez",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown section `modez`"), "{err}");
    assert!(!out.exists());
}
