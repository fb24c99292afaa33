//! `carbody simulate` ensembles end to end: a run's summary row against
//! the single run's time history, a linear run against its closed form,
//! threads, shards and `merge`, and the bad-input rules.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn carbody(args: &[&str]) -> Output {
    match Command::new(env!("CARGO_BIN_EXE_carbody"))
        .args(args)
        .output()
    {
        Ok(o) => o,
        Err(e) => panic!("cannot run carbody: {e}"),
    }
}

fn ok(args: &[&str]) -> String {
    let o = carbody(args);
    assert!(
        o.status.success(),
        "carbody {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn refused(args: &[&str]) -> String {
    let o = carbody(args);
    assert_eq!(o.status.code(), Some(2), "carbody {}", args.join(" "));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("carbody-ensemble-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    if let Err(e) = std::fs::create_dir_all(&d) {
        panic!("{e}");
    }
    d
}

fn read(p: &Path) -> String {
    match std::fs::read_to_string(p) {
        Ok(s) => s,
        Err(e) => panic!("{}: {e}", p.display()),
    }
}

fn s(p: &Path) -> &str {
    match p.to_str() {
        Some(s) => s,
        None => panic!("path"),
    }
}

fn numbers(line: &str) -> Vec<f64> {
    line.split(',')
        .map(|f| f.parse::<f64>().unwrap_or(f64::NAN))
        .collect()
}

const BASE: [&str; 10] = [
    "simulate",
    "--model",
    "three-dof",
    "--preset",
    "tuned",
    "--duration-s",
    "20",
    "--dt-s",
    "0.002",
    "--integrator",
];

fn args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v: Vec<&str> = BASE.to_vec();
    v.push("rk4");
    v.extend_from_slice(extra);
    v
}

/// Every row of a frequency ensemble equals the max |x| and RMS over the
/// last 20 % of the states (steps 8000..=10000 of 10000) of the single
/// run's full time history, computed here from its CSV.
#[test]
fn an_ensemble_row_is_the_summary_of_the_single_run() {
    let d = dir("rows");
    let ens = d.join("ens.csv");
    ok(&args(&[
        "--amplitude-m",
        "0.008",
        "--frequency-hz",
        "0.98:1.06:3",
        "--output",
        s(&ens),
    ]));
    let text = read(&ens);
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    assert!(header.starts_with("frequency_hz,amplitude_m,z_c_max_abs,z_c_rms,y_c_max_abs"));
    let rows: Vec<Vec<f64>> = lines.map(numbers).collect();
    assert_eq!(rows.len(), 3);
    for row in &rows {
        let f = row[0].to_string();
        let one = d.join(format!("one-{f}.csv"));
        ok(&args(&[
            "--amplitude-m",
            "0.008",
            "--frequency-hz",
            &f,
            "--output",
            s(&one),
        ]));
        let hist = read(&one);
        let states: Vec<Vec<f64>> = hist.lines().skip(1).map(numbers).collect();
        assert_eq!(states.len(), 10_001);
        let window = &states[8000..];
        for j in 0..6 {
            let max = window.iter().map(|r| r[1 + j].abs()).fold(0.0, f64::max);
            let rms = (window.iter().map(|r| r[1 + j] * r[1 + j]).sum::<f64>()
                / window.len() as f64)
                .sqrt();
            assert_eq!(row[2 + 2 * j], max, "f = {f}, state {j}: max");
            let d = (row[3 + 2 * j] - rms).abs();
            assert!(
                d <= 1e-13 * rms,
                "f = {f}, state {j}: rms {} vs {rms}",
                row[3 + 2 * j]
            );
        }
    }
    // Not trivially small: near the bounce resonance the car body moves
    // more than the bogie frame.
    assert!(rows.iter().all(|r| r[2] > 0.008), "{rows:?}");
}

/// With the roll at rest and the air springs linear (`a = 0`) the bounce
/// is the linear base-excited oscillator `m z'' + 4 c (z' - z0') +
/// 4 k (z - z0) = 0`: after the transient (damping ratio about 0.05,
/// decay time under 3 s) its amplitude is `A |H|`,
/// `H = (4 k + 4 i c w) / (4 k - m w^2 + 4 i c w)`, and its RMS
/// `A |H| / sqrt 2` over the last 20 s, whole periods at 1 and 1.5 Hz.
#[test]
fn a_linear_ensemble_meets_the_closed_form() {
    let d = dir("linear");
    let ens = d.join("lin.csv");
    let p = ok(&[
        "params",
        "--model",
        "three-dof",
        "--preset",
        "tuned",
        "--set",
        "a=0",
        "--format",
        "json",
    ]);
    let get = |name: &str| -> f64 {
        let key = format!("\"{name}\":");
        let Some(at) = p.find(&key) else {
            panic!("{name} in {p}")
        };
        let rest = &p[at + key.len()..];
        let end = rest.find([',', '\n', '}']).unwrap_or(rest.len());
        rest[..end].trim().parse().unwrap_or(f64::NAN)
    };
    let (m, k, c) = (get("m_c"), get("k_z"), get("c_z"));
    let o = carbody(&[
        "simulate",
        "--model",
        "three-dof",
        "--preset",
        "tuned",
        "--set",
        "a=0",
        "--init",
        "theta_c=0",
        "--duration-s",
        "100",
        "--dt-s",
        "0.001",
        "--amplitude-m",
        "0.002:0.004:2",
        "--frequency-hz",
        "1:1.5:2",
        "--threads",
        "2",
        "--output",
        s(&ens),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = read(&ens);
    let rows: Vec<Vec<f64>> = text.lines().skip(1).map(numbers).collect();
    assert_eq!(rows.len(), 4);
    for row in &rows {
        let (f, a) = (row[0], row[1]);
        let w = 2.0 * std::f64::consts::PI * f;
        let (nr, ni) = (4.0 * k, 4.0 * c * w);
        let (dr, di) = (4.0 * k - m * w * w, 4.0 * c * w);
        let gain = ((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt();
        let amp = a * gain;
        assert!(
            (row[2] - amp).abs() <= 1e-4 * amp,
            "f = {f}, A = {a}: max {} vs {amp}",
            row[2]
        );
        let rms = amp / 2f64.sqrt();
        assert!(
            (row[3] - rms).abs() <= 1e-3 * rms,
            "f = {f}, A = {a}: rms {} vs {rms}",
            row[3]
        );
        // The sway stays in its invariant plane.
        assert_eq!(row[4], 0.0);
        assert_eq!(row[6], 0.0);
    }
}

/// The rows do not depend on the thread count, and shards merged equal
/// the whole ensemble byte for byte (the CSV and the metadata).
#[test]
fn threads_and_shards_give_the_same_ensemble() {
    let d = dir("shards");
    let grid = [
        "--amplitude-m",
        "0.004:0.008:2",
        "--frequency-hz",
        "0.95:1.05:3",
    ];
    let run = |out: &Path, extra: &[&str]| {
        let mut v = args(&grid);
        v.extend_from_slice(&["--output", s(out)]);
        v.extend_from_slice(extra);
        ok(&v);
    };
    let one = d.join("one.csv");
    let two = d.join("two.csv");
    run(&one, &["--threads", "1"]);
    run(&two, &["--threads", "2"]);
    assert_eq!(read(&one), read(&two));
    assert_eq!(read(&one).lines().count(), 7);
    let s1 = d.join("s1.csv");
    let s2 = d.join("s2.csv");
    run(&s1, &["--shard", "1/2"]);
    run(&s2, &["--shard", "2/2"]);
    assert_eq!(read(&s1).lines().count(), 4);
    assert_eq!(read(&s2).lines().count(), 4);
    let merged = d.join("merged");
    ok(&["merge", "--output", s(&merged), s(&s2), s(&s1)]);
    assert_eq!(read(&merged.join("ensemble.csv")), read(&one));
    assert_eq!(
        read(&merged.join("ensemble.json")),
        read(&one.with_extension("json"))
    );
    // One shard missing, or given twice: refused.
    let e = refused(&["merge", "--output", s(&merged), s(&s1)]);
    assert!(e.contains("in no shard"), "{e}");
    let e = refused(&["merge", "--output", s(&merged), s(&s1), s(&s1)]);
    assert!(e.contains("twice"), "{e}");
    // Metadata whose parameters are not numbers are refused, naming them.
    let json = s2.with_extension("json");
    let mut meta: serde_json::Value = serde_json::from_str(&read(&json)).expect("json");
    meta["params"]["m_c"] = serde_json::json!([1.0]);
    std::fs::write(&json, serde_json::to_string(&meta).expect("text")).expect("write");
    let e = refused(&["merge", "--output", s(&merged), s(&s1), s(&s2)]);
    assert!(e.contains("params: `m_c`"), "{e}");
}

/// Bad input is refused with exit code 2 before any work.
#[test]
fn bad_ensembles_are_refused() {
    let d = dir("bad");
    let out = d.join("x.csv");
    let o = s(&out);
    for (extra, why) in [
        (vec!["--frequency-hz", "1:2:3", "--window", "0"], "--window"),
        (
            vec!["--frequency-hz", "1:2:3", "--window", "1.5"],
            "--window",
        ),
        (vec!["--frequency-hz", "1", "--shard", "1/2"], "--shard"),
        (vec!["--frequency-hz", "1:2:3", "--shard", "3/2"], "--shard"),
        (
            vec![
                "--frequency-hz",
                "1:2:1000",
                "--amplitude-m",
                "0.001:0.002:1000",
            ],
            "limit",
        ),
        (vec!["--frequency-hz", "1:2:0"], "count"),
        (vec!["--frequency-hz", "0:2:3"], "--frequency-hz"),
    ] {
        let mut v = args(&["--output", o]);
        if !extra.contains(&"--amplitude-m") {
            v.extend_from_slice(&["--amplitude-m", "0.004"]);
        }
        v.extend_from_slice(&extra);
        let e = refused(&v);
        assert!(e.contains(why), "{extra:?}: {e}");
        assert!(!out.exists());
    }
    let mut v = args(&[
        "--amplitude-m",
        "0.004",
        "--frequency-hz",
        "1:2:3",
        "--output",
        o,
    ]);
    let at = v.iter().position(|a| *a == "rk4").unwrap_or(0);
    v[at] = "dopri5";
    let e = refused(&v);
    assert!(e.contains("rk4"), "{e}");
}
