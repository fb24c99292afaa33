//! The Floquet threshold search when an analysis escapes, against Hill's
//! determinant of the damped Mathieu oscillator.
//!
//! The oscillator under a static load,
//! `x'' + 2 zeta w0 x' + w0^2 (1 + u) x = w0^2 L` with `u = eps cos(w t)`,
//! has a periodic response at every `eps`; its monodromy is the Mathieu
//! equation's, so its threshold is Hill's boundary whatever the load.
//!
//! - A grid that fails at one amplitude: a period stepper that is RK4 on
//!   256 steps per period except that, at the amplitudes of a chosen
//!   window, its shooting fails as the coarse grid of `three-dof-air`
//!   does at 50 mm (a stall at a residual of 2e-6); its refinement is RK4
//!   on 512 steps, which never fails. With the retries off the search
//!   must stop at that amplitude as `ResponseEscapes`; with the default
//!   retry it must find Hill's boundary, to the tolerance of the
//!   threshold tests of `invariants` (`2e-7` relative for a bisection to
//!   `1e-7`), and report the one retry.
//! - A genuine escape: the oscillator defined for `|u| <= u_max` only (its
//!   right-hand side is NaN beyond), `u_max` below Hill's boundary. No
//!   grid helps; the search must report the escape at the first amplitude
//!   above `u_max`, with the retries that were tried.

use std::f64::consts::PI;

use crate::common::hill::hill_boundary;
use crate::common::mathieu::LoadedMathieu;
use model_core::analysis::{
    threshold_amplitude_with, threshold_search, threshold_search_with, AnalysisError,
    PeriodStepper, Threshold, ThresholdOptions, ThresholdSearch, MAX_RETRY_REFINEMENTS,
};
use model_core::integrate::Rk4;
use model_core::nalgebra::SVector;
use model_core::{Excitation, Harmonic, Model};

// ---------------------------------------------------------------------------
// The stepper, written by hand (the model: `common::mathieu`)
// ---------------------------------------------------------------------------

/// RK4 on `steps` equal steps per period; while `coarse`, the shooting
/// fails at the amplitudes `eps = u(0)` of `fails` (ends included) as a
/// stall of Newton's iterations does. Its refinement is RK4 on twice the
/// steps, which never fails.
#[derive(Debug, Clone, Copy)]
struct FailsOnTheCoarseGrid {
    steps: usize,
    coarse: bool,
    fails: [f64; 2],
}

impl PeriodStepper<2> for FailsOnTheCoarseGrid {
    type Stepper = Rk4;

    fn for_period<Mo, E, const NQ: usize, const NU: usize>(
        &self,
        _model: &Mo,
        excitation: &E,
        period: f64,
        _x0: &SVector<f64, 2>,
    ) -> Result<Rk4, AnalysisError>
    where
        Mo: Model<NQ, 2, NU>,
        E: Excitation<NU>,
    {
        let eps = excitation.sample(0.0).value[0];
        if self.coarse && (self.fails[0]..=self.fails[1]).contains(&eps) {
            return Err(AnalysisError::ShootingNotConverged {
                iterations: 16,
                residual: 2e-6,
                tolerance: 1e-12,
            });
        }
        Ok(Rk4::new(period / self.steps as f64))
    }

    fn refined(&self) -> Option<Self> {
        Some(Self {
            steps: 2 * self.steps,
            coarse: false,
            ..*self
        })
    }
}

// ---------------------------------------------------------------------------
// The checks
// ---------------------------------------------------------------------------

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    r.unwrap_or_else(|e| panic!("{e}"))
}

const F0: f64 = 1.0;
const EPS_MAX: f64 = 0.4;
/// The scan of the searches: 0, 0.05, .., 0.4.
const SCAN_POINTS: usize = 9;

fn oscillator(u_max: f64) -> LoadedMathieu {
    LoadedMathieu {
        w0: 2.0 * PI * F0,
        zeta: 0.02,
        load: 0.01,
        u_max,
    }
}

fn guess() -> SVector<f64, 2> {
    SVector::from([0.01, 0.0])
}

fn options() -> ThresholdOptions {
    ThresholdOptions::default()
        .relative_tolerance(1e-7)
        .scan_points(SCAN_POINTS)
}

fn family(f: f64) -> impl Fn(f64) -> Harmonic {
    move |eps| Harmonic::from_hz(eps, f)
}

fn search(f: f64, options: &ThresholdOptions, fails: [f64; 2]) -> ThresholdSearch {
    ok(threshold_search_with(
        &oscillator(f64::INFINITY),
        family(f),
        1.0 / f,
        &guess(),
        0.0,
        EPS_MAX,
        options,
        &FailsOnTheCoarseGrid {
            steps: 256,
            coarse: true,
            fails,
        },
    ))
}

/// The scan amplitude `k`.
fn scan(k: usize) -> f64 {
    EPS_MAX * k as f64 / (SCAN_POINTS - 1) as f64
}

/// Escapes provoked on the coarse grid at the scan point just above
/// Hill's boundary (the case of `three-dof-air` at 50 mm) and at the
/// first midpoint of the bisection: without retries the search stops
/// there; with the default retry it finds Hill's boundary, as the search
/// on a grid that never fails does, and reports the retry.
#[test]
fn a_retry_on_a_finer_grid_recovers_hills_boundary() {
    for f in [1.9, 2.0, 2.05] {
        let omega = 2.0 * PI * f;
        let hill = hill_boundary(oscillator(0.0).w0, oscillator(0.0).zeta, omega, EPS_MAX);
        let above = (1..SCAN_POINTS)
            .find(|&k| scan(k) > hill)
            .unwrap_or_else(|| panic!("Hill's boundary {hill} above the scan"));
        let midpoint = 0.5 * (scan(above - 1) + scan(above));
        // On a grid that never fails.
        let plain = match ok(threshold_amplitude_with(
            &oscillator(f64::INFINITY),
            family(f),
            1.0 / f,
            &guess(),
            0.0,
            EPS_MAX,
            &options(),
            &Rk4::new(1.0 / (256.0 * f)),
        )) {
            Threshold::Found { amplitude, .. } => amplitude,
            other => panic!("at {f} Hz: {other:?}"),
        };
        for failing in [scan(above), midpoint] {
            let fails = [failing - 1e-12, failing + 1e-12];
            let off = search(f, &options().retry_refinements(0), fails);
            match off.threshold {
                Threshold::ResponseEscapes {
                    amplitude,
                    last_stable,
                    ref reason,
                } => {
                    assert_eq!(amplitude, failing, "at {f} Hz");
                    assert_eq!(last_stable, Some(scan(above - 1)), "at {f} Hz");
                    assert!(reason.contains("2e-6"), "{reason}");
                }
                ref other => panic!("at {f} Hz, escape at {failing}: {other:?}"),
            }
            assert!(off.retries.is_empty(), "{:?}", off.retries);

            let on = search(f, &options(), fails);
            let Threshold::Found {
                amplitude,
                lower,
                upper,
                evaluations,
                ..
            } = on.threshold
            else {
                panic!("at {f} Hz, escape at {failing}: {:?}", on.threshold);
            };
            println!(
                "{f} Hz, escape at {failing}: {amplitude:.9} (hill {hill:.9}, plain {plain:.9}), \
                 {evaluations} analyses"
            );
            assert!(
                (amplitude - hill).abs() < 2e-7 * hill,
                "at {f} Hz: {amplitude} vs hill {hill}"
            );
            assert!(lower < upper && upper - lower <= 1e-7 * upper);
            assert!(
                (amplitude - plain).abs() < 1e-7 * plain,
                "{amplitude} vs {plain}"
            );
            assert_eq!(evaluations, on.evaluations);
            assert_eq!(on.retries.len(), 1, "{:?}", on.retries);
            let retry = &on.retries[0];
            assert_eq!(retry.amplitude, failing);
            assert_eq!(retry.attempts, 1);
            assert!(retry.recovered());
            assert_eq!(retry.recovered_steps_per_period, Some(512));
            assert_eq!(retry.retry_reason, None);
            assert!(retry.reason.contains("not found"), "{}", retry.reason);
        }
    }
}

/// The response leaves the model's range (`|u| > u_max`) below Hill's
/// boundary: every grid fails, and the escape is reported at the first
/// scan amplitude beyond `u_max`, after the retries asked for.
#[test]
fn a_genuine_escape_survives_the_retries() {
    let f = 2.0;
    let omega = 2.0 * PI * f;
    let hill = hill_boundary(oscillator(0.0).w0, oscillator(0.0).zeta, omega, EPS_MAX);
    let u_max = 0.9 * hill;
    let first_beyond = (0..SCAN_POINTS)
        .find(|&k| scan(k) > u_max)
        .unwrap_or(SCAN_POINTS);
    assert!(first_beyond >= 2 && scan(first_beyond) < EPS_MAX);
    for refinements in [0, 1, 3] {
        let t = ok(threshold_search(
            &oscillator(u_max),
            family(f),
            1.0 / f,
            &guess(),
            0.0,
            EPS_MAX,
            &options().retry_refinements(refinements),
        ));
        match t.threshold {
            Threshold::ResponseEscapes {
                amplitude,
                last_stable,
                ref reason,
            } => {
                assert_eq!(amplitude, scan(first_beyond));
                assert_eq!(last_stable, Some(scan(first_beyond - 1)));
                assert!(reason.contains("non-finite"), "{reason}");
            }
            ref other => panic!("{refinements} retries: {other:?}"),
        }
        // The scan up to the escape, then the retries there.
        assert_eq!(t.evaluations, first_beyond + 1 + refinements);
        if refinements == 0 {
            assert!(t.retries.is_empty());
            continue;
        }
        assert_eq!(t.retries.len(), 1, "{:?}", t.retries);
        let retry = &t.retries[0];
        assert_eq!(retry.amplitude, scan(first_beyond));
        assert_eq!(retry.attempts, refinements);
        assert!(!retry.recovered());
        let why = retry.retry_reason.as_deref().unwrap_or("");
        assert!(why.contains("non-finite"), "{why}");
    }
    // The retries are bounded.
    let e = threshold_search(
        &oscillator(u_max),
        family(f),
        1.0 / f,
        &guess(),
        0.0,
        EPS_MAX,
        &options().retry_refinements(MAX_RETRY_REFINEMENTS + 1),
    );
    assert!(
        matches!(
            e,
            Err(AnalysisError::InvalidSetting {
                name: "retry_refinements",
                ..
            })
        ),
        "{e:?}"
    );
}
