//! `carbody threshold --model ten-dof`: the threshold track amplitude of
//! the 10-DOF on a sine track against `carbody chart` at the same cell,
//! bad input, and the JSON contract shared with the 3-DOF.

use std::sync::OnceLock;

use crate::cli_support::{
    argv, argv_with, assert_one_line, json, keys, num, run, run_expecting, run_ok, run_refused,
    tempdir, utf8, Csv,
};
use serde_json::Value;

/// One chart cell: a model (preset and overrides), a speed and a wavelength.
struct Cell {
    model: &'static [&'static str],
    speed_kmh: &'static str,
    wavelength_m: &'static str,
}

/// The tuned 10-DOF with the 3-DOF's lateral damping `c_y = 0.2 kN s/m`
/// (Table 2), at the wavelength whose frequency is twice its lower-centre
/// sway frequency at 250 km/h: the sway loses stability first.
const SWAY_CELL: Cell = Cell {
    model: &["--preset", "tuned", "--set", "c_y=200"],
    speed_kmh: "250",
    wavelength_m: "71.66",
};

/// The tuned 10-DOF as preset (`c_y = 15 kN s/m`) at 250 km/h on an 82 m
/// wavelength, below its bounce frequency: the vertical response loses
/// stability first.
const BOUNCE_CELL: Cell = Cell {
    model: &["--preset", "tuned"],
    speed_kmh: "250",
    wavelength_m: "82",
};

impl Cell {
    /// The largest Floquet multiplier `carbody chart` reports at amplitude
    /// `a` (m); `None` without a periodic response.
    fn chart_multiplier(&self, a: f64) -> Option<f64> {
        let dir = tempdir();
        let out = dir.path().join("chart");
        let (v, l, amp) = (
            format!("{0}:{0}:1", self.speed_kmh),
            format!("{0}:{0}:1", self.wavelength_m),
            format!("{a}"),
        );
        let mut args = argv_with("chart --model ten-dof", self.model);
        args.extend([
            "--speed-kmh",
            &v,
            "--wavelength-m",
            &l,
            "--amplitude-m",
            &amp,
            "--output",
            utf8(&out),
        ]);
        let (code, _, err) = run(&args);
        if code != 0 {
            // A chart whose only cell has no periodic response has
            // nothing to draw: the figure fails (exit 1) and the run
            // leaves no file behind.
            assert!(
                code == 1 && err.contains("no periodic response at 1 cells"),
                "{args:?}: {err}"
            );
            assert!(!out.join("chart.csv").exists(), "{args:?}");
            return None;
        }
        let csv = Csv::read(&out.join("chart.csv"));
        let row = csv.rows.first().expect("one cell");
        let field = row
            .get(csv.column("max_multiplier"))
            .expect("max_multiplier");
        Some(field.parse().expect("a number"))
    }

    /// `carbody threshold --format json` at this cell with the options
    /// `extra` (words separated by whitespace).
    fn threshold(&self, extra: &str) -> Value {
        let mut args = argv_with("threshold --model ten-dof", self.model);
        args.extend([
            "--speed-kmh",
            self.speed_kmh,
            "--wavelength-m",
            self.wavelength_m,
            "--format",
            "json",
        ]);
        args.extend(argv(extra));
        json(&args)
    }

    /// The first of `amplitudes` (increasing) where the chart is not
    /// stable, and the one before it, where it is: `(A1, A2)`.
    fn chart_bracket(&self, amplitudes: &[f64]) -> (f64, f64) {
        let mut last_stable = None;
        for &a in amplitudes {
            match self.chart_multiplier(a) {
                Some(m) if m < 1.0 => last_stable = Some(a),
                other => {
                    let a1 = last_stable.unwrap_or_else(|| {
                        panic!("the chart is not stable at the first amplitude {a}: {other:?}")
                    });
                    return (a1, a);
                }
            }
        }
        panic!("the chart is stable at every amplitude of {amplitudes:?}");
    }
}

/// The Floquet threshold at [`SWAY_CELL`] over the default range, computed once.
fn sway_threshold() -> &'static Value {
    static V: OnceLock<Value> = OnceLock::new();
    V.get_or_init(|| SWAY_CELL.threshold("--method floquet"))
}

fn steps(step: f64, n: usize) -> Vec<f64> {
    (1..=n).map(|k| k as f64 * step).collect()
}

#[test]
fn the_threshold_lies_between_a_stable_and_an_unstable_chart_amplitude() {
    let (v, (a1, a2)) = std::thread::scope(|s| {
        let v = s.spawn(sway_threshold);
        let bracket = SWAY_CELL.chart_bracket(&steps(1.5e-3, 6));
        (v.join().expect("threshold"), bracket)
    });
    assert_eq!(v["outcome"], "found", "{v}");
    assert_eq!(v["floquet"]["unstable_block"], "sway");
    let a = num(&v["threshold_amplitude_m"]);
    println!("sway cell: chart stable at {a1} m, unstable at {a2} m; threshold {a:.6e} m");
    assert!(a1 <= a && a <= a2, "{a} outside [{a1}, {a2}]");
}

/// Where the vertical response loses stability first the crossing is
/// bracketed the same way, but it is no sway threshold.
#[test]
fn a_vertical_loss_of_stability_lies_between_the_same_chart_amplitudes() {
    let (v, (b1, b2)) = std::thread::scope(|s| {
        let v = s.spawn(|| BOUNCE_CELL.threshold("--method floquet --relative-tolerance 1e-3"));
        let bracket = BOUNCE_CELL.chart_bracket(&steps(5e-3, 6));
        (v.join().expect("threshold"), bracket)
    });
    assert_eq!(v["outcome"], "bounce-unstable", "{v}");
    assert_eq!(v["threshold_amplitude_m"], Value::Null);
    assert_eq!(v["floquet"]["unstable_block"], "bounce");
    let bracket = v["bracket_m"].as_array().expect("bracket");
    let (lo, hi) = (num(&bracket[0]), num(&bracket[1]));
    println!(
        "bounce cell: chart stable at {b1} m, not at {b2} m; loses stability in [{lo}, {hi}] m"
    );
    assert!(
        b1 <= lo && lo < hi && hi <= b2,
        "[{lo}, {hi}] outside [{b1}, {b2}]"
    );
    // The reason names the amplitude in mm, to 4 significant digits.
    let reason = v["reason"].as_str().expect("reason");
    let stated = reason
        .split_once("loses stability at ")
        .and_then(|(_, rest)| rest.split_once(" mm "))
        .map(|(a, _)| a)
        .unwrap_or_else(|| panic!("no amplitude in mm: {reason}"));
    let digits = stated.trim_start_matches(['0', '.']).replace('.', "");
    assert!(digits.len() <= 4, "{stated}: more than 4 digits");
    let a_mm: f64 = stated.parse().expect("a number");
    assert!(
        1e3 * lo * (1.0 - 5e-4) <= a_mm && a_mm <= 1e3 * hi * (1.0 + 5e-4),
        "{a_mm} mm outside [{lo}, {hi}] m"
    );
}

#[test]
fn the_chart_agrees_just_below_and_just_above_the_threshold() {
    let v = sway_threshold();
    let a = num(&v["threshold_amplitude_m"]);
    let (below, above) = (
        num(&v["max_multiplier_below"]),
        num(&v["max_multiplier_above"]),
    );
    assert!(below < 1.0 && above > 1.0, "{below} {above}");
    // Ten times the bisection tolerance on either side.
    let lower = SWAY_CELL
        .chart_multiplier(a * (1.0 - 1e-3))
        .expect("periodic");
    let upper = SWAY_CELL
        .chart_multiplier(a * (1.0 + 1e-3))
        .expect("periodic");
    assert!(lower < 1.0, "chart just below {a}: {lower}");
    assert!(upper >= 1.0, "chart just above {a}: {upper}");
}

#[test]
fn bad_input_exits_with_2_and_one_line() {
    let ten = "threshold --model ten-dof";
    let track = "--speed-kmh 250 --wavelength-m 28.74";
    let mms = format!("{ten} {track} --method mms");
    let mut cases: Vec<(String, &str)> = [
        ("--speed-kmh -250 --wavelength-m 28.74", "--speed-kmh"),
        ("--speed-kmh 0 --frequency-hz 2.5", "--speed-kmh"),
        ("--speed-kmh 250 --wavelength-m 0", "--wavelength-m"),
        ("--speed-kmh 250 --frequency-hz NaN", "--frequency-hz"),
        (
            "--speed-kmh 250 --wavelength-m 28.74 --frequency-hz 2.5",
            "not both",
        ),
        ("--speed-kmh 250", "--wavelength-m"),
        ("--speed-kmh 250 --in-phase", "--wavelength-m"),
        ("--wavelength-m 28.74", "--speed-kmh"),
    ]
    .into_iter()
    .map(|(extra, want)| (format!("{ten} {extra}"), want))
    .collect();
    cases.extend(
        [
            ("--amplitude-max-m -0.01", "--amplitude-max-m"),
            ("--preset tunde", "tunde"),
            ("--set k_q=1", "k_q"),
            (
                "--method numerical --initial-roll-rad 0",
                "--initial-roll-rad",
            ),
        ]
        .into_iter()
        .map(|(extra, want)| (format!("{ten} {track} {extra}"), want)),
    );
    cases.extend(
        [
            (
                "threshold --model three-dof --frequency-hz 1 --speed-kmh 250",
                "ten-dof",
            ),
            (
                "threshold --model three-dof --wavelength-m 28.74",
                "ten-dof",
            ),
            ("threshold --model three-dof", "--frequency-hz"),
        ]
        .map(|(line, want)| (line.to_owned(), want)),
    );
    // The multiple-scales theory is the 3-DOF's: the message names the
    // methods that work.
    cases.push((mms.clone(), "floquet"));
    for (line, want) in &cases {
        let args = argv(line);
        let (stdout, err) = run_refused(&args, want);
        assert!(stdout.is_empty(), "{args:?} printed a result");
        assert_one_line(&err);
    }
    let (_, err) = run_expecting(2, &argv(&mms));
    assert!(
        err.contains("numerical") && err.contains("Eq. 16") && err.contains("three-dof"),
        "{err}"
    );
}

#[test]
fn the_json_is_the_three_dof_contract_with_the_track() {
    let three = json(&argv(
        "threshold --model three-dof --preset tuned --frequency-hz 1 --method mms --format json",
    ));
    let cell = Cell {
        model: &["--preset", "paper"],
        speed_kmh: "250",
        wavelength_m: "28.74",
    };
    let ten = cell.threshold("--method floquet --amplitude-max-m 0.01");
    let mut expected = keys(&three);
    expected.extend(["speed_kmh", "wavelength_m", "in_phase"].map(String::from));
    assert_eq!(keys(&ten), expected, "top-level keys");
    for nested in ["settings", "sway"] {
        assert_eq!(keys(&ten[nested]), keys(&three[nested]), "{nested}");
    }
    assert_eq!(ten["model"], "TenDof");
    assert_eq!(ten["preset"], "paper");
    assert_eq!(ten["method"], "floquet");
    assert_eq!(num(&ten["speed_kmh"]), 250.0);
    assert_eq!(num(&ten["wavelength_m"]), 28.74);
    assert_eq!(ten["in_phase"], false);
    let f = 250.0 / 3.6 / 28.74;
    assert!(
        (num(&ten["frequency_hz"]) / f - 1.0).abs() < 1e-12,
        "{}",
        ten["frequency_hz"]
    );
    assert_eq!(num(&ten["amplitude_max_m"]), 0.01);
    assert_eq!(num(&ten["initial_roll_rad"]), 1e-4);
    let lags = ten["excitation"]["phase_lags_rad"]
        .as_array()
        .expect("lags");
    assert_eq!(lags.len(), 4);
    assert_eq!(num(&lags[0]), 0.0);
    assert!(num(&lags[3]) > 0.0);
    assert_eq!(
        num(&ten["params"]["c_y"]),
        15e3,
        "the 10-DOF's own parameters"
    );
    assert_eq!(ten["sway"]["kind"], "lower-centre");
    // Far from any resonance: stable up to the small maximum, no number.
    assert_eq!(ten["outcome"], "stable-up-to-max", "{ten}");
    assert_eq!(ten["threshold_amplitude_m"], Value::Null);
    assert!(ten["reason"].as_str().is_some_and(|r| r.contains("0.01")));
    assert!(num(&ten["max_multiplier_below"]) < 1.0);
    assert_eq!(ten["mms"], Value::Null);
    assert_eq!(ten["numerical"], Value::Null);

    // In phase: the same frequency, no lags.
    let p = cell.threshold("--in-phase --amplitude-max-m 0.01");
    assert_eq!(p["in_phase"], true);
    assert_eq!(num(&p["wavelength_m"]), 28.74);
    assert!((num(&p["frequency_hz"]) / f - 1.0).abs() < 1e-12);
    let lags = p["excitation"]["phase_lags_rad"].as_array().expect("lags");
    assert!(lags.iter().all(|b| num(b) == 0.0), "{lags:?}");

    // Given by its frequency, the wavelength is v / f.
    let g = json(&argv(
        "threshold --model ten-dof --speed-kmh 250 --frequency-hz 2.5 --amplitude-max-m 0.01 \
         --format json",
    ));
    assert!((num(&g["wavelength_m"]) - 250.0 / 3.6 / 2.5).abs() < 1e-9);
    assert!((num(&g["frequency_hz"]) - 2.5).abs() < 1e-12);

    // The numerical method shares the contract (short runs: the contract,
    // not the number).
    let n = cell.threshold(
        "--method numerical --amplitude-max-m 0.01 --scan-points 2 --refine-rounds 0 \
         --duration-s 10 --fit-from-s 5 --dt-s 0.005",
    );
    assert_eq!(keys(&n), expected, "numerical keys");
    assert_eq!(n["method"], "numerical");
    assert_eq!(n["numerical"]["samples"].as_array().map(Vec::len), Some(2));
    assert_eq!(n["floquet"], Value::Null);
    assert_eq!(n["evaluations"], 2);
    assert!(
        [
            "found",
            "stable-up-to-max",
            "unstable-at-min",
            "response-escapes"
        ]
        .contains(&n["outcome"].as_str().unwrap_or("")),
        "{}",
        n["outcome"]
    );
}

#[test]
fn text_names_the_track() {
    let (text, _) = run_ok(&argv(
        "threshold --model ten-dof --speed-kmh 250 --wavelength-m 28.74 --in-phase \
         --amplitude-max-m 0.01",
    ));
    assert!(text.starts_with("TenDof (preset `paper`)"), "{text}");
    assert!(
        text.contains("250 km/h") && text.contains("in phase"),
        "{text}"
    );
    assert!(text.contains("no threshold"), "{text}");
}
