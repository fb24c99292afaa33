//! Models with linear first integrals in the Floquet analysis, against
//! results that do not depend on them.
//!
//! The damped Mathieu oscillator under a static load,
//! `x'' + 2 zeta w0 x' + w0^2 (1 + u) x = w0^2 L` with `u = eps cos(w t)`,
//! is extended by two internal states that exchange a conserved quantity,
//! driven by the oscillator and not acting back on it:
//!
//! ```text
//! s1' = -k (s1 - s2) + g x,   s2' = k (s1 - s2) - g x
//! ```
//!
//! `s1 + s2` is conserved (`w = (0, 0, 1, 1) / sqrt 2`), so every
//! monodromy matrix has a multiplier exactly 1 and the plain shooting
//! Jacobian `M - I` is singular. The system is block triangular: its
//! oscillator part is the plain oscillator's, whose periodic orbit and
//! two multipliers are the reference (found by the analysis of the plain
//! model, which has no invariant), its tongue boundary is Hill's
//! determinant's, and the difference `d = s1 - s2` obeys
//! `d' = -2 k d + 2 g x`, so its multiplier is `exp(-2 k T)` in closed
//! form. The extended model must give the same orbit (with `s1 + s2` at
//! the level of the guess), the same nontrivial multipliers plus
//! `exp(-2 k T)`, one trivial multiplier 1, and the same threshold.
//!
//! The continuation of the periodic responses in the amplitude must
//! find the period doubling of the plain oscillator (Hill's determinant)
//! with the same nontrivial multipliers at every point, the invariant's
//! multiplier 1 apart, and no fold (the trivial multiplier is not a
//! bifurcation); continued in two parameters, the period doubling must
//! follow Hill's boundary.
//!
//! Two models with a singular Jacobian at rest but no invariant check
//! that the detection is not fooled.

use std::f64::consts::PI;

use crate::common::hill::hill_boundary;
use crate::common::mathieu::LoadedMathieu;
use model_core::analysis::{
    continue_bifurcation, continue_orbits, floquet, stability_chart, threshold_amplitude,
    BifurcationKind, ContinuationOptions, FloquetAnalysis, FloquetOptions, Forcing,
    LinearInvariants, Parameter, StopReason, Threshold, ThresholdOptions,
};
use model_core::nalgebra::{SMatrix, SVector};
use model_core::{Harmonic, InputJacobian, InputSample, LinearMck, Model, ParamError, ParamInfo};

// ---------------------------------------------------------------------------
// Test models, written by hand
// ---------------------------------------------------------------------------

/// [`LoadedMathieu`] with the exchanging states `s1, s2` (module docs).
#[derive(Debug, Clone, Copy)]
struct Exchange {
    oscillator: LoadedMathieu,
    /// exchange rate (1/s)
    k: f64,
    /// drive of the exchange by the oscillator (1/s per unit of x)
    g: f64,
}

fn no_param(name: &str) -> ParamError {
    ParamError::unknown(name, &[])
}

impl Model<1, 4, 1> for Exchange {
    type Params = Self;
    const NAME: &'static str = "Exchange";
    const DOF_NAMES: [&'static str; 1] = ["x"];
    const STATE_NAMES: [&'static str; 4] = ["x", "x_dot", "s1", "s2"];
    const INPUT_NAMES: [&'static str; 1] = ["u"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        Err(no_param(name))
    }
    fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
        Err(no_param(name))
    }
    fn rhs(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> SVector<f64, 4> {
        let flow = -self.k * (x[2] - x[3]) + self.g * x[0];
        SVector::from([
            x[1],
            self.oscillator.acceleration(x[0], x[1], u.value[0]),
            flow,
            -flow,
        ])
    }
    fn jacobian(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> SMatrix<f64, 4, 4> {
        let j = self
            .oscillator
            .jacobian(&x.fixed_rows::<2>(0).into_owned(), u);
        SMatrix::from_row_slice(&[
            j[(0, 0)],
            j[(0, 1)],
            0.0,
            0.0,
            j[(1, 0)],
            j[(1, 1)],
            0.0,
            0.0,
            self.g,
            0.0,
            -self.k,
            self.k,
            -self.g,
            0.0,
            self.k,
            -self.k,
        ])
    }
    fn input_jacobian(&self, x: &SVector<f64, 4>, _u: &InputSample<1>) -> InputJacobian<4, 1> {
        InputJacobian {
            value: SMatrix::from([[
                0.0,
                -self.oscillator.w0 * self.oscillator.w0 * x[0],
                0.0,
                0.0,
            ]]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 4>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn linear_mck(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> LinearMck<1> {
        self.oscillator
            .linear_mck(&x.fixed_rows::<2>(0).into_owned(), u)
    }
    fn energy(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> f64 {
        self.oscillator
            .energy(&x.fixed_rows::<2>(0).into_owned(), u)
    }
}

/// `x'' + c x' + k3 x^3 = 0` (the input does not enter), and, when
/// `integrate_input`, a third state `s' = u`. At rest the Jacobian is
/// singular (no linear stiffness; the row of `s` is zero), yet
/// `w^T f = 0` holds for no `w`: `w = (c, 1, 0)` annuls `A` at rest only,
/// `w = (0, 0, 1)` annuls `A` everywhere but not `B`.
#[derive(Debug, Clone, Copy)]
struct Singular {
    c: f64,
    k3: f64,
    integrate_input: bool,
}

impl Model<1, 3, 1> for Singular {
    type Params = Self;
    const NAME: &'static str = "Singular";
    const DOF_NAMES: [&'static str; 1] = ["x"];
    const STATE_NAMES: [&'static str; 3] = ["x", "x_dot", "s"];
    const INPUT_NAMES: [&'static str; 1] = ["u"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        Err(no_param(name))
    }
    fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
        Err(no_param(name))
    }
    fn rhs(&self, x: &SVector<f64, 3>, u: &InputSample<1>) -> SVector<f64, 3> {
        let s_rate = if self.integrate_input {
            u.value[0]
        } else {
            -x[2]
        };
        SVector::from([x[1], -self.c * x[1] - self.k3 * x[0].powi(3), s_rate])
    }
    fn jacobian(&self, x: &SVector<f64, 3>, _u: &InputSample<1>) -> SMatrix<f64, 3, 3> {
        let s_s = if self.integrate_input { 0.0 } else { -1.0 };
        SMatrix::from_row_slice(&[
            0.0,
            1.0,
            0.0,
            -3.0 * self.k3 * x[0] * x[0],
            -self.c,
            0.0,
            0.0,
            0.0,
            s_s,
        ])
    }
    fn input_jacobian(&self, _x: &SVector<f64, 3>, _u: &InputSample<1>) -> InputJacobian<3, 1> {
        let b = if self.integrate_input { 1.0 } else { 0.0 };
        InputJacobian {
            value: SMatrix::from([[0.0, 0.0, b]]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 3>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, x: &SVector<f64, 3>, _u: &InputSample<1>) -> LinearMck<1> {
        LinearMck {
            M: SMatrix::identity(),
            C: SMatrix::from([[self.c]]),
            K: SMatrix::from([[3.0 * self.k3 * x[0] * x[0]]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 3>, _u: &InputSample<1>) -> f64 {
        0.5 * x[1] * x[1] + 0.25 * self.k3 * x[0].powi(4)
    }
}

// ---------------------------------------------------------------------------
// The checks
// ---------------------------------------------------------------------------

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    r.unwrap_or_else(|e| panic!("{e}"))
}

const F0: f64 = 1.0;

fn oscillator() -> LoadedMathieu {
    LoadedMathieu {
        w0: 2.0 * PI * F0,
        zeta: 0.02,
        load: 0.01,
        u_max: f64::INFINITY,
    }
}

fn exchange() -> Exchange {
    Exchange {
        oscillator: oscillator(),
        k: 1.5,
        g: 3.0,
    }
}

/// The states of the exchange at rest on the level `s1 + s2 = 3`, `s1`
/// off its rest value so that the transient moves it.
fn exchange_guess() -> SVector<f64, 4> {
    SVector::from([oscillator().load, 0.0, 2.0, 1.0])
}

fn oscillator_guess() -> SVector<f64, 2> {
    SVector::from([oscillator().load, 0.0])
}

#[test]
fn the_exchanged_quantity_is_the_one_invariant() {
    let inv = LinearInvariants::detect(&exchange(), &exchange_guess(), &InputSample::zero());
    assert_eq!(inv.len(), 1, "{inv:?}");
    let s = 0.5f64.sqrt();
    let expected = SVector::from([0.0, 0.0, s, s]);
    assert!((inv.vectors()[0] - expected).amax() < 1e-14, "{inv:?}");
    assert!((inv.values(&exchange_guess())[0] - 3.0 * s).abs() < 1e-14);
    assert!(
        LinearInvariants::detect(&oscillator(), &oscillator_guess(), &InputSample::zero())
            .is_empty()
    );
}

#[test]
fn accidental_singularities_are_not_invariants() {
    for integrate_input in [false, true] {
        let model = Singular {
            c: 0.3,
            k3: 1.0,
            integrate_input,
        };
        let a = model.jacobian(&SVector::zeros(), &InputSample::zero());
        assert!(a.determinant().abs() < 1e-300, "singular at rest");
        let inv = LinearInvariants::detect(&model, &SVector::zeros(), &InputSample::zero());
        assert!(inv.is_empty(), "integrate_input {integrate_input}: {inv:?}");
    }
}

/// The orbit, the nontrivial multipliers and the trivial one at the
/// centre of the tongue, at half the threshold.
#[test]
fn the_orbit_and_multipliers_are_those_of_the_oscillator_without_the_exchange() {
    let omega = 4.0 * PI * F0;
    let period = 2.0 * PI / omega;
    let eps = 0.5 * hill_boundary(oscillator().w0, oscillator().zeta, omega, 0.5);
    let excitation = Harmonic {
        amplitude: eps,
        omega,
        phase: 0.0,
    };
    let options = FloquetOptions::default();
    let plain: FloquetAnalysis<2> = ok(floquet(
        &oscillator(),
        &excitation,
        period,
        &oscillator_guess(),
        &options,
    ));
    let extended: FloquetAnalysis<4> = ok(floquet(
        &exchange(),
        &excitation,
        period,
        &exchange_guess(),
        &options,
    ));
    let x = extended.orbit.x0;
    let scale = plain.orbit.x0.amax();
    assert!(
        (x[0] - plain.orbit.x0[0]).abs() < 1e-10 * scale,
        "{x:?} vs {:?}",
        plain.orbit.x0
    );
    assert!((x[1] - plain.orbit.x0[1]).abs() < 1e-10 * scale * oscillator().w0);
    // The level of the guess, conserved by the transient and the shooting.
    assert!((x[2] + x[3] - 3.0).abs() < 1e-13, "{x:?}");
    assert!(extended.orbit.relative_residual <= options.tolerance);

    // Nontrivial: the oscillator's two and exp(-2 k T), by modulus.
    assert_eq!(extended.multipliers.len(), 3);
    assert_eq!(extended.trivial_multipliers.len(), 1);
    let decay = (-2.0 * exchange().k * period).exp();
    let mut expected: Vec<(f64, f64)> = plain.multipliers.iter().map(|m| (m.re, m.im)).collect();
    expected.push((decay, 0.0));
    for (re, im) in expected {
        let close = extended
            .multipliers
            .iter()
            .any(|m| (m.re - re).abs() < 1e-9 && (m.im - im).abs() < 1e-9);
        assert!(close, "{re} {im} not in {:?}", extended.multipliers);
    }
    assert!((extended.max_modulus - plain.max_modulus).abs() < 1e-12);
    assert!(extended.max_modulus < 1.0 && extended.is_stable());
    let trivial = extended.trivial_multipliers[0];
    assert!(
        (trivial.re - 1.0).abs() < 1e-12 && trivial.im.abs() < 1e-12,
        "{trivial:?}"
    );
    assert_eq!(extended.invariants.len(), 1);
    // The plain model is as before: nothing trivial.
    assert!(plain.trivial_multipliers.is_empty() && plain.invariants.is_empty());
}

/// The threshold amplitude over the tongue: the exchange's equals the
/// oscillator's (same discrete problem on the oscillator's states, same
/// bisection) and Hill's boundary (the RK4 error of the multipliers is
/// about `1e-9`, the bisection stops at `1e-7` relative).
#[test]
fn the_threshold_is_the_oscillators_and_hills() {
    let options = ThresholdOptions::default().relative_tolerance(1e-7);
    for f in [1.9, 2.0, 2.05] {
        let omega = 2.0 * PI * f;
        let period = 1.0 / f;
        let family = |eps: f64| Harmonic {
            amplitude: eps,
            omega,
            phase: 0.0,
        };
        let found = |t: Threshold| match t {
            Threshold::Found { amplitude, .. } => amplitude,
            other => panic!("at {f} Hz: {other:?}"),
        };
        let plain = found(ok(threshold_amplitude(
            &oscillator(),
            family,
            period,
            &oscillator_guess(),
            0.0,
            0.4,
            &options,
        )));
        let extended = found(ok(threshold_amplitude(
            &exchange(),
            family,
            period,
            &exchange_guess(),
            0.0,
            0.4,
            &options,
        )));
        let hill = hill_boundary(oscillator().w0, oscillator().zeta, omega, 0.4);
        println!("{f} Hz: exchange {extended:.9}, oscillator {plain:.9}, hill {hill:.9}");
        assert!(
            (extended - plain).abs() < 1e-9 * plain,
            "{extended} vs {plain}"
        );
        assert!(
            (extended - hill).abs() < 2e-7 * hill,
            "{extended} vs hill {hill}"
        );
    }
}

/// A chart continues each cell from its neighbour: with the invariant the
/// largest multipliers are the oscillator's too.
#[test]
fn a_stability_chart_of_the_exchange_is_the_oscillators() {
    let frequencies = [1.95, 2.0, 2.1];
    let amplitudes = [0.0, 0.04, 0.08, 0.12, 0.16];
    let family = |f: f64, eps: f64| Harmonic::from_hz(eps, f);
    let options = FloquetOptions::default();
    let plain = ok(stability_chart(
        &oscillator(),
        &frequencies,
        &amplitudes,
        family,
        &oscillator_guess(),
        &options,
    ));
    let extended = ok(stability_chart(
        &exchange(),
        &frequencies,
        &amplitudes,
        family,
        &exchange_guess(),
        &options,
    ));
    let mut unstable = 0;
    for (p, e) in plain.cells.iter().zip(&extended.cells) {
        let (p, e) = (p.max_modulus(), e.max_modulus());
        let (Some(p), Some(e)) = (p, e) else {
            panic!("a cell escaped: {p:?} {e:?}");
        };
        assert!((p - e).abs() < 1e-9, "{p} vs {e}");
        unstable += usize::from(e > 1.0);
    }
    assert!(unstable > 0 && unstable < plain.cells.len());
}

/// Continuation in the amplitude at the centre of the tongue, by single
/// and by double shooting: the period doubling of the exchange is the
/// oscillator's, at Hill's boundary (`1e-6` relative, the tolerance of
/// the continuation tests: the RK4 error of the multipliers is about
/// `1e-9`), with no fold or Neimark-Sacker point; at every point the
/// level `s1 + s2` of the guess is kept, the nontrivial multipliers are
/// the oscillator's (its Floquet analysis at the point's amplitude) plus
/// `exp(-2 k T)`, and the trivial one is 1.
#[test]
fn continuation_finds_the_oscillators_period_doubling() {
    let f = 2.0 * F0;
    let omega = 2.0 * PI * f;
    let period = 1.0 / f;
    let family = |f: f64, eps: f64| Harmonic::from_hz(eps, f);
    let hill = hill_boundary(oscillator().w0, oscillator().zeta, omega, 0.4);
    let plain = ok(continue_orbits(
        &oscillator(),
        family,
        Forcing::new(f, 0.0),
        &Parameter::Amplitude,
        0.0,
        0.2,
        &oscillator_guess(),
        &ContinuationOptions::default(),
    ));
    let plain_pd: Vec<_> = plain.of_kind(BifurcationKind::PeriodDoubling).collect();
    assert_eq!(plain_pd.len(), 1, "{:?}", plain.bifurcations);
    assert!((plain_pd[0].parameter - hill).abs() < 1e-6 * hill);
    let decay = (-2.0 * exchange().k * period).exp();
    let floquet_options = FloquetOptions::default();
    for segments in [1, 2] {
        let options = ContinuationOptions::default().segments(segments);
        let started = std::time::Instant::now();
        let branch = ok(continue_orbits(
            &exchange(),
            family,
            Forcing::new(f, 0.0),
            &Parameter::Amplitude,
            0.0,
            0.2,
            &exchange_guess(),
            &options,
        ));
        let elapsed = started.elapsed();
        assert!(
            matches!(&branch.stop, StopReason::RangeLeft { bound, .. } if *bound == 0.2),
            "{:?}",
            branch.stop
        );
        let kinds: Vec<_> = branch.bifurcations.iter().map(|b| b.kind).collect();
        assert_eq!(kinds, [BifurcationKind::PeriodDoubling], "{kinds:?}");
        let pd = &branch.bifurcations[0];
        println!(
            "exchange, {segments} segment(s): period doubling at eps {:.12}, oscillator {:.12}, \
             hill {hill:.12}; {} points, {elapsed:?}",
            pd.parameter,
            plain_pd[0].parameter,
            branch.points.len()
        );
        assert!(pd.located);
        assert!(
            (pd.parameter - hill).abs() < 1e-6 * hill,
            "{} vs {hill}",
            pd.parameter
        );
        assert!((pd.parameter - plain_pd[0].parameter).abs() < 1e-9 * hill);
        assert!((pd.critical.re + 1.0).abs() < 1e-6, "{:?}", pd.critical);
        assert_eq!(pd.trivial_multipliers.len(), 1);
        assert!(branch.points.len() >= 5);
        for p in &branch.points {
            for x in &p.nodes {
                assert!((x[2] + x[3] - 3.0).abs() < 1e-12, "{x:?}");
            }
            assert_eq!(p.multipliers.len(), 3);
            assert_eq!(p.trivial_multipliers.len(), 1);
            let t = p.trivial_multipliers[0];
            assert!((t.re - 1.0).abs() < 1e-12 && t.im.abs() < 1e-12, "{t:?}");
            let excitation = Harmonic::from_hz(p.amplitude, f);
            let reference: FloquetAnalysis<2> = ok(floquet(
                &oscillator(),
                &excitation,
                period,
                &oscillator_guess(),
                &floquet_options,
            ));
            let mut expected: Vec<(f64, f64)> =
                reference.multipliers.iter().map(|m| (m.re, m.im)).collect();
            expected.push((decay, 0.0));
            for (re, im) in expected {
                assert!(
                    p.multipliers
                        .iter()
                        .any(|m| (m.re - re).abs() < 1e-9 && (m.im - im).abs() < 1e-9),
                    "eps {}: {re} {im} not in {:?}",
                    p.amplitude,
                    p.multipliers
                );
            }
            assert!((p.max_modulus - reference.max_modulus).abs() < 1e-9);
            assert!((p.state[0] - reference.orbit.x0[0]).abs() < 1e-10);
            assert_eq!(p.stable, reference.max_modulus < 1.0);
        }
        if segments == 1 {
            two_parameter_tongue(&branch);
        }
    }
}

/// The tongue boundary of the exchange from the two-parameter
/// continuation of its period doubling in the frequency: Hill's boundary
/// of the plain oscillator at every point, to the `1e-6` of the
/// continuation tests.
fn two_parameter_tongue(branch: &model_core::analysis::Branch<4>) {
    let family = |f: f64, eps: f64| Harmonic::from_hz(eps, f);
    let pd = &branch.bifurcations[0];
    let curve = ok(continue_bifurcation(
        &exchange(),
        family,
        branch,
        pd,
        &Parameter::Frequency,
        1.9,
        2.1,
        &ContinuationOptions::default(),
    ));
    assert!(curve.points.len() >= 10, "{:?}", curve.stops);
    let mut worst = 0.0f64;
    for p in &curve.points {
        let hill = hill_boundary(
            oscillator().w0,
            oscillator().zeta,
            2.0 * PI * p.second,
            0.25,
        );
        let e = (p.first - hill) / hill;
        worst = worst.max(e.abs());
        assert!(
            e.abs() < 1e-6,
            "f = {}: eps {} vs hill {hill}",
            p.second,
            p.first
        );
        assert!((p.critical.re + 1.0).abs() < 1e-6, "{:?}", p.critical);
        assert_eq!(p.trivial_multipliers.len(), 1);
        assert!((p.state[2] + p.state[3] - 3.0).abs() < 1e-12);
    }
    println!(
        "exchange tongue: {} points from {:.4} to {:.4} Hz, largest relative difference to \
         hill {worst:.2e}; stops {:?}",
        curve.points.len(),
        curve.points[0].second,
        curve.points[curve.points.len() - 1].second,
        curve.stops
    );
}
