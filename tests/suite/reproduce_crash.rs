//! Crash safety of `carbody reproduce`: a run killed with SIGKILL part-way
//! leaves no truncated file under a final name, and the next run
//! succeeds; two runs into one directory at once either both finish
//! with complete files or one refuses with a clear message.
//!
//! Self-contained: the helpers live in this file.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn carbody() -> Command {
    Command::new(env!("CARGO_BIN_EXE_carbody"))
}

/// Every file under `dir` whose name does not start with a dot (the
/// temporary files of atomic writes, the marker and the lock do).
fn final_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            if e.file_name().to_string_lossy().starts_with('.') {
                continue;
            }
            if path.is_dir() {
                stack.push(path);
            } else {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// Checks that a file is complete by its format: CSV rows all as wide
/// as the header and ending in a newline, JSON that parses, SVG closed,
/// PNG ending in its IEND chunk, Markdown ending in a newline.
fn assert_complete(path: &Path) {
    let bytes = std::fs::read(path).expect("read");
    let name = path.display();
    assert!(!bytes.is_empty(), "{name} is empty");
    match path.extension().and_then(|e| e.to_str()) {
        Some("csv") => {
            let text = String::from_utf8(bytes).expect("utf-8");
            assert!(text.ends_with('\n'), "{name}: no final newline");
            let mut lines = text.lines();
            let width = lines.next().map(|h| h.split(',').count()).unwrap_or(0);
            for (i, l) in lines.enumerate() {
                assert_eq!(l.split(',').count(), width, "{name}: row {i} `{l}`");
            }
        }
        Some("json") => {
            serde_json::from_slice::<serde_json::Value>(&bytes)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        Some("svg") => {
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.trim_end().ends_with("</svg>"), "{name}: not closed");
        }
        Some("png") => {
            assert!(
                bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
                "{name}: no PNG signature"
            );
            // The last chunk: length 0, type IEND, its CRC.
            assert!(
                bytes.len() >= 12 && &bytes[bytes.len() - 12..bytes.len() - 4] == b"\0\0\0\0IEND",
                "{name}: no IEND chunk at the end"
            );
        }
        Some("md") => {
            assert!(bytes.ends_with(b"\n"), "{name}: no final newline");
        }
        _ => {}
    }
}

fn start(out: &Path, only: &[&str]) -> Child {
    let mut cmd = carbody();
    cmd.arg("reproduce").arg("--quick").arg("--out").arg(out);
    for s in only {
        cmd.args(["--only", s]);
    }
    cmd.stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns")
}

#[test]
fn a_killed_run_leaves_only_complete_files_and_the_next_run_succeeds() {
    let root = tempfile::tempdir().expect("tempdir");
    let out = root.path().join("out");
    // The modes take well under a second; the air spring's sweeps run
    // much longer, writing a file after each figure.
    let mut child = start(&out, &["modes", "airspring"]);
    let deadline = Instant::now() + Duration::from_secs(300);
    let mut killed_running = false;
    loop {
        let written = final_files(&out)
            .iter()
            .any(|p| p.to_string_lossy().contains("fig2"));
        if written {
            killed_running = child.try_wait().expect("try_wait").is_none();
            // SIGKILL on Unix: no destructor, no handler runs.
            let _ = child.kill();
            break;
        }
        if child.try_wait().expect("try_wait").is_some() || Instant::now() > deadline {
            let _ = child.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.wait();
    assert!(
        killed_running,
        "the run ended before it could be killed part-way"
    );
    let files = final_files(&out);
    assert!(
        files
            .iter()
            .any(|p| p.ends_with("modes_three_dof_paper.csv")),
        "{files:?}"
    );
    for f in &files {
        assert_complete(f);
    }
    // The killed run's lock is stale: its process is gone.
    assert!(
        out.join(".carbody-lock").exists(),
        "the killed run held the lock"
    );

    let next = carbody()
        .args(["reproduce", "--quick", "--only", "modes", "--out"])
        .arg(&out)
        .output()
        .expect("runs");
    assert_eq!(
        next.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&next.stderr)
    );
    for f in &final_files(&out) {
        assert_complete(f);
    }
    assert!(
        !out.join(".carbody-lock").exists(),
        "the lock is removed at the end"
    );
}

#[test]
fn two_runs_into_one_directory_finish_complete_or_one_refuses() {
    let root = tempfile::tempdir().expect("tempdir");
    let out = root.path().join("out");
    std::fs::create_dir_all(&out).expect("mkdir");
    let a = start(&out, &["modes"]);
    let b = start(&out, &["modes"]);
    let results: Vec<_> = [a, b]
        .into_iter()
        .map(|c| c.wait_with_output().expect("runs"))
        .collect();
    let mut finished = 0;
    for r in &results {
        let stderr = String::from_utf8_lossy(&r.stderr);
        match r.status.code() {
            Some(0) => finished += 1,
            Some(1) => assert!(
                stderr.contains("is being written by another `carbody reproduce`"),
                "{stderr}"
            ),
            other => panic!("exit {other:?}: {stderr}"),
        }
    }
    assert!(finished >= 1, "at least one run finishes");
    let files = final_files(&out);
    assert!(
        files.iter().any(|p| p.ends_with("summary.json")),
        "{files:?}"
    );
    for f in &files {
        assert_complete(f);
    }
    assert!(
        !out.join(".carbody-lock").exists(),
        "the lock is removed at the end"
    );
}
