//! The 3-DOF on thermodynamic air springs: the generated equations
//! against the element and the quadratic-spring model.

use carbody::model_core::airspring::AirSpringElement;
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{InputSample, Model, StatefulElement};
use carbody::models::{ThreeDof, ThreeDofAirSpring};

#[test]
fn at_rest_nothing_moves() {
    let m = ThreeDofAirSpring::default();
    let x = m.rest_state();
    assert_eq!(ThreeDofAirSpring::NX, 14);
    assert_eq!(ThreeDofAirSpring::STATE_NAMES[6], "air_spring.0.m_main");
    assert!(m.rhs(&x, &InputSample::zero()).abs().max() < 1e-9);
}

#[test]
fn rhs_assembles_the_element_forces_by_virtual_work() {
    let m = ThreeDofAirSpring::default();
    let el = AirSpringElement::default();
    let p = m.params;
    let mut x = m.rest_state();
    x[0] = 0.01;
    x[2] = 0.004;
    x[3] = 0.05;
    x[5] = -0.02;
    x[6] *= 1.002;
    x[10] *= 0.998;
    let (z0, z0d) = (0.003, 0.01);
    let u = InputSample::new(SVector::from([z0]), SVector::from([z0d]));
    let f = m.rhs(&x, &u);
    let mut fz = 0.0;
    let mut mth = 0.0;
    for (i, side) in [-1.0, 1.0].iter().enumerate() {
        let d = x[0] - z0 + side * p.b * x[2];
        let v = x[3] - z0d + side * p.b * x[5];
        let s = SVector::<f64, 4>::from_fn(|k, _| x[6 + 4 * i + k]);
        let fa = el.force(&s, d, v);
        let fd = p.c_z * v;
        fz -= 2.0 * (fa + fd);
        mth -= 2.0 * (fa + fd) * side * p.b;
        let g = el.state_rate(&s, d, v);
        for k in 0..4 {
            assert!((f[6 + 4 * i + k] - g[k]).abs() <= 1e-12 * g[k].abs().max(1e-12));
        }
    }
    assert!((f[3] - fz / p.m_c).abs() <= 1e-10 * (fz / p.m_c).abs());
    // Roll: the air springs' moment plus the lateral, anti-roll and gravity terms.
    let fy = p.k_y * (x[1] - p.h * x[2]) + p.c_y * (x[4] - p.h * x[5]);
    let mroll = mth + 4.0 * fy * p.h - 2.0 * p.k_arb * x[2] + p.m_c * p.g * p.h * x[2];
    assert!((f[5] - mroll / p.j_cx).abs() <= 1e-10 * (mroll / p.j_cx).abs());
}

#[test]
fn jacobian_matches_central_differences() {
    let m = ThreeDofAirSpring::default();
    let mut x = m.rest_state();
    x[0] = 0.01;
    x[1] = -0.003;
    x[2] = 0.004;
    x[6] *= 1.002;
    x[9] += 1.5;
    let u = InputSample::new(SVector::from([0.002]), SVector::from([0.03]));
    let j = m.jacobian(&x, &u);
    for c in 0..14 {
        let h = 1e-7 * x[c].abs().max(1e-2);
        let mut xp = x;
        xp[c] += h;
        let mut xm = x;
        xm[c] -= h;
        let fd = (m.rhs(&xp, &u) - m.rhs(&xm, &u)) / (2.0 * h);
        for r in 0..14 {
            let scale = fd.abs().max().max(j.column(c).abs().max()).max(1e-9);
            assert!(
                (j[(r, c)] - fd[r]).abs() <= 1e-5 * scale,
                "({r}, {c}): {} vs {}",
                j[(r, c)],
                fd[r]
            );
        }
    }
}

#[test]
fn frozen_state_stiffness_exceeds_the_quadratic_fit() {
    // With the gas states frozen the air spring is a closed chamber at
    // constant temperature, far stiffer than Eq. 7's 0.2526 MN/m: the
    // quadratic fit is a dynamic (flow- and heat-softened) stiffness.
    let air = ThreeDofAirSpring::default();
    let quad = ThreeDof::default();
    let k_air = air.linear_mck(&air.rest_state(), &InputSample::zero()).K[(0, 0)];
    let k_quad = quad.linear_mck(&SVector::zeros(), &InputSample::zero()).K[(0, 0)];
    assert!(k_air > 2.0 * k_quad, "{k_air} vs {k_quad}");
}

/// The analyses linearise about the zero-input equilibrium, which is
/// searched from the rest state: from the zero state the gas masses and
/// temperatures are zero and the residual is not finite (`modes`,
/// `response`, `threshold`, `chart` and `tune` of `three-dof-air` failed
/// so). The rest state already is the equilibrium.
#[test]
fn the_zero_input_equilibrium_is_found_from_the_rest_state() {
    let m = ThreeDofAirSpring::default();
    let x = carbody::sway::zero_input_equilibrium(&m).expect("equilibrium");
    let rest = m.rest_state();
    assert!(m.rhs(&x, &InputSample::zero()).abs().max() < 1e-9);
    assert!(
        (x - rest).abs().max() <= 1e-9 * rest.abs().max(),
        "{x} {rest}"
    );
    let modes = crate::cli_support::json(&crate::cli_support::argv(
        "modes --model three-dof-air --format json",
    ));
    let n = modes["modes"].as_array().map_or(0, Vec::len);
    assert!(n >= 3, "{modes}");
}

/// At 1.0202 Hz the default scan of `threshold --method floquet` ends at
/// 50 mm, above the threshold, where the shooting on the default 256
/// steps per period stalls at a residual of 2e-6 (the flow reversal of
/// the orifice, a feature much shorter than a step, falls on a stage of
/// the grid, and the discrete period map has no fixed point there). The
/// analysis is run again with 512 steps, finds the unstable response, and
/// the search the threshold. The reference is the search with 512 steps
/// throughout: the two grids discretise the orifice's kink differently,
/// and near the threshold the largest multiplier wavers by a few 1e-4
/// within 0.1 mm, so the crossings agree to 0.1 mm (measured: 46.33 mm
/// and 46.37 mm).
#[test]
fn the_default_threshold_at_1_0202_hz_runs_the_escape_at_50_mm_again() {
    use crate::cli_support::{argv, json, num, run_ok};
    let line = "threshold --model three-dof-air --frequency-hz 1.0202 --method floquet";
    let threshold = |extra: &str| json(&argv(&format!("{line} --format json {extra}")));
    let default = threshold("");
    assert_eq!(default["outcome"], "found", "{default}");
    let fine = threshold("--steps-per-period 512");
    assert_eq!(fine["outcome"], "found", "{fine}");
    let (a, a512) = (
        num(&default["threshold_amplitude_m"]),
        num(&fine["threshold_amplitude_m"]),
    );
    println!("threshold {a} m (256 steps, one retry), {a512} m (512 steps)");
    assert!((a - a512).abs() < 1e-4, "{a} vs {a512}");
    // The one retry, where the scan ended.
    let retries = default["floquet"]["retries"]
        .as_array()
        .unwrap_or_else(|| panic!("no retries: {default}"));
    assert_eq!(retries.len(), 1, "{retries:?}");
    let r = &retries[0];
    assert_eq!(num(&r["amplitude_m"]), 0.05);
    assert_eq!(r["attempts"], 1);
    assert_eq!(r["recovered_steps_per_period"], 512);
    assert!(r["retry_reason"].is_null(), "{r}");
    let reason = r["reason"].as_str().unwrap_or("");
    assert!(reason.contains("not found"), "{reason}");
    assert_eq!(default["settings"]["steps_per_period"], 256);
    // Nothing escaped with 512 steps: no retries, no key.
    assert!(fine["floquet"].get("retries").is_none(), "{fine}");
    // Without the retry, the escape at 50 mm as before.
    let off = threshold("--retry-refinements 0");
    assert_eq!(off["outcome"], "response-escapes", "{off}");
    assert_eq!(num(&off["escape_amplitude_m"]), 0.05);
    assert!(off["floquet"].get("retries").is_none(), "{off}");
    // The text says what was run again.
    let (text, _) = run_ok(&argv(line));
    assert!(
        text.contains("the analysis at 0.05 m escaped")
            && text.contains("run again with 512 steps per period"),
        "{text}"
    );
}

/// The chart meets the same stall: its cell at (1.0202 Hz, 50 mm) is run
/// again from the guess with the longer transient (which stalls the
/// same way), then on a grid twice as fine, which finds the unstable
/// response. Its largest multiplier is that of the chart on 512 steps
/// per period throughout (whose cell is continued from the one before:
/// the same orbit by another Newton path), to 1e-9. Without retries the
/// cell has no periodic response, as before.
#[test]
fn the_chart_cell_at_50_mm_is_run_again_on_a_finer_grid() {
    use crate::cli_support::{argv_with, read, run_ok, tempdir, utf8};
    let tmp = tempdir();
    let cells = |name: &str, extra: &[&str]| -> Vec<(f64, bool)> {
        let dir = tmp.path().join(name);
        let mut tail = vec!["--output", utf8(&dir)];
        tail.extend_from_slice(extra);
        let line = "chart --model three-dof-air --frequency-hz 1.0202:1.0202:1 \
                    --amplitude-m 0.04375:0.05:2";
        let _ = run_ok(&argv_with(line, &tail));
        read(&dir.join("chart.csv"))
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                (f[2].parse().unwrap_or(f64::NAN), f[4] == "true")
            })
            .collect()
    };
    let default = cells("default", &[]);
    let fine = cells("fine", &["--steps-per-period", "512"]);
    assert_eq!(default.len(), 2);
    assert!(default[0].1 && !default[1].1, "{default:?}");
    let (m, m512) = (default[1].0, fine[1].0);
    assert!(m > 1.0 && (m - m512).abs() < 1e-9 * m512, "{m} vs {m512}");
    let off = cells("off", &["--retry-transient-periods", "0"]);
    assert!(off[1].0.is_nan(), "{off:?}");
}
