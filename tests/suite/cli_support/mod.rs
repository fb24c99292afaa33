//! What the end-to-end tests of the `carbody` command share: running the
//! binary, checking its exit code, and reading the JSON, CSV and figure
//! files it writes.
//!
//! Each `tests/*_cli.rs` file is a crate of its own that includes this
//! module with `mod cli_support;` and uses only part of it, so the
//! dead-code lint, which sees one crate at a time, is silenced here once.
#![allow(dead_code)]

use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

use serde_json::Value;
use tempfile::TempDir;

/// The arguments of a command line written as one string of words
/// separated by whitespace (flags and values without spaces; paths go
/// through [`argv_with`]).
pub fn argv(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

/// [`argv`] of `line`, then `tail` as it is (paths, computed values).
pub fn argv_with<'a>(line: &'a str, tail: &[&'a str]) -> Vec<&'a str> {
    let mut args = argv(line);
    args.extend_from_slice(tail);
    args
}

/// Exit code (-1 when a signal ended the process), stdout and stderr of
/// one run of `carbody` with `args`.
pub fn run(args: &[&str]) -> (i32, String, String) {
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

/// Runs `carbody` and asserts the exit code; returns stdout and stderr.
pub fn run_expecting(code: i32, args: &[&str]) -> (String, String) {
    let (got, stdout, stderr) = run(args);
    assert_eq!(got, code, "{args:?}: {stderr}");
    (stdout, stderr)
}

/// A run that succeeds (exit 0); returns stdout and stderr.
pub fn run_ok(args: &[&str]) -> (String, String) {
    run_expecting(0, args)
}

/// A run refused as bad input: exit 2 with `want` in the message.
/// Returns stdout and stderr for the checks that differ by command.
pub fn run_refused(args: &[&str], want: &str) -> (String, String) {
    let (stdout, stderr) = run_expecting(2, args);
    assert!(
        stderr.contains(want),
        "{args:?}: expected `{want}` in {stderr}"
    );
    (stdout, stderr)
}

/// Our own errors are reported in one line.
pub fn assert_one_line(stderr: &str) {
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
}

/// The JSON that a successful run prints on stdout.
pub fn json(args: &[&str]) -> Value {
    parse_json(&run_ok(args).0)
}

pub fn parse_json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

pub fn read_json(path: &Path) -> Value {
    parse_json(&read(path))
}

pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The number under `key` of the object `v`.
pub fn num_at(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

/// The keys of the object `v`; none if it is no object.
pub fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default()
}

/// The tuned preset's bounce frequency `sqrt(4 k_z / M_c) / 2 pi` (Hz)
/// from `carbody params`.
pub fn tuned_bounce_hz() -> f64 {
    let p = json(&argv("params --preset tuned --format json"));
    (4.0 * num(&p["k_z"]) / num(&p["m_c"])).sqrt() / (2.0 * PI)
}

pub fn tempdir() -> TempDir {
    tempfile::tempdir().expect("tempdir")
}

/// A path as a command-line argument.
pub fn utf8(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The sorted names of the entries of `dir`; none if it does not exist.
pub fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

const PNG_SIGNATURE: &[u8; 8] = b"\x89PNG\r\n\x1a\n";

/// A written file is not empty, and a `.png` or `.svg` one is an image
/// of its kind.
pub fn assert_sane_file(path: &Path) {
    let name = path.display();
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(!bytes.is_empty(), "{name} is empty");
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") => assert!(bytes.starts_with(PNG_SIGNATURE), "{name} is not a PNG"),
        Some("svg") => assert!(
            String::from_utf8_lossy(&bytes).contains("<svg"),
            "{name} is not an SVG"
        ),
        _ => {}
    }
}

/// A CSV file as `carbody` writes it: a header line, then rows of
/// comma-separated cells without quoting.
#[derive(Debug)]
pub struct Csv {
    pub header: String,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Self {
        let text = read(path);
        let mut lines = text.lines();
        let header = lines.next().unwrap_or_default().to_owned();
        let rows = lines
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect();
        Self { header, rows }
    }

    pub fn columns(&self) -> Vec<&str> {
        self.header.split(',').collect()
    }

    /// The index of the column `name`.
    pub fn column(&self, name: &str) -> usize {
        self.columns()
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no column `{name}` in {}", self.header))
    }

    /// Every cell as a number.
    pub fn numbers(&self) -> Vec<Vec<f64>> {
        self.rows
            .iter()
            .map(|r| r.iter().map(|v| v.parse().expect("number")).collect())
            .collect()
    }
}

/// The numeric tokens of a text: maximal runs that read as a number,
/// not part of a name (`z_t1`, `fig11`).
pub fn numbers(text: &str) -> Vec<&str> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let name_char = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    while i < b.len() {
        let start = i;
        let prev_is_name = start > 0 && (name_char(b[start - 1]) || b[start - 1] == b'.');
        if b[i] == b'-' {
            i += 1;
        }
        let digits_from = i;
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
            i += 1;
        }
        if i == digits_from || !b[digits_from..i].iter().any(u8::is_ascii_digit) {
            i = start + 1;
            continue;
        }
        if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
            let mut j = i + 1;
            if j < b.len() && (b[j] == b'-' || b[j] == b'+') {
                j += 1;
            }
            let exp_from = j;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            if j > exp_from {
                i = j;
            }
        }
        let next_is_name = i < b.len() && name_char(b[i]);
        if !prev_is_name && !next_is_name {
            out.push(&text[start..i]);
        }
        i = i.max(start + 1);
    }
    out
}

/// The significant digits of a decimal token, without sign, point,
/// exponent and leading or trailing zeros.
pub fn significant(token: &str) -> String {
    let mantissa = token.split(['e', 'E']).next().unwrap_or("");
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    digits
        .trim_start_matches('0')
        .trim_end_matches('0')
        .to_owned()
}

/// Checks that every number of `text` is in shortest round-trip form:
/// it reads back to an `f64` whose shortest digits (Rust's `{:e}`, the
/// shortest decimal that reads back to the same bits) are its own, and it
/// is no longer than the shorter of the plain and exponent forms, or (JSON)
/// it is serde_json's own form of that `f64` (the same digits, with `.0`
/// on an integral value and plain decimals down to 1e-5).
pub fn assert_shortest(what: &str, text: &str) {
    assert_shortest_in(what, text, false);
}

/// [`assert_shortest`] for JSON text.
pub fn assert_shortest_json(what: &str, text: &str) {
    assert_shortest_in(what, text, true);
}

fn assert_shortest_in(what: &str, text: &str, json: bool) {
    for t in numbers(text) {
        let Ok(v) = t.parse::<f64>() else {
            panic!("{what}: `{t}` does not read as a number");
        };
        let exp = format!("{v:e}");
        let plain = format!("{v}");
        assert_eq!(
            significant(t),
            significant(&exp),
            "{what}: `{t}` is not the shortest round-trip digits of {exp}"
        );
        let json_form = json
            .then(|| serde_json::to_string(&v).ok())
            .flatten()
            .is_some_and(|j| j == t);
        assert!(
            t.len() <= exp.len().min(plain.len()) || json_form,
            "{what}: `{t}` ({} characters) is longer than `{exp}`",
            t.len()
        );
    }
}

/// One `carbody reproduce --quick` run shared by the tests that check its
/// sections (`reproduce_cli`, `airspring_cli`, `sway_cli`): the output
/// directory and stdout. The run takes most of a minute in the test
/// profile, so it is made once, on first use, in a directory of its own
/// under cargo's temporary directory for tests (named by the process id;
/// those of finished processes are removed first). No test may write
/// into it.
pub fn quick_reproduction() -> &'static (std::path::PathBuf, String) {
    static RUN: std::sync::OnceLock<(std::path::PathBuf, String)> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let parent = Path::new(env!("CARGO_TARGET_TMPDIR")).join("quick-reproduction");
        if let Ok(entries) = std::fs::read_dir(&parent) {
            for e in entries.flatten() {
                let pid = e.file_name().to_string_lossy().into_owned();
                let alive = Path::new("/proc").exists() && Path::new("/proc").join(&pid).exists();
                if !alive && Path::new("/proc").exists() {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let out = parent.join(std::process::id().to_string());
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&parent).expect("create the shared directory");
        let (stdout, _) = run_ok(&["reproduce", "--quick", "--out", utf8(&out)]);
        (out, stdout)
    })
}
