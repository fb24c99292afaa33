//! Validation of the continuation of periodic orbits against independent
//! results derived here:
//!
//! - the forced Duffing oscillator's folds against a harmonic balance of
//!   high order (odd harmonics to the 21st), its response curve followed
//!   in the phase of the forcing;
//! - the damped Mathieu oscillator's tongue boundary, continued in two
//!   parameters from a period doubling, against Hill's determinant and
//!   against the Floquet threshold found by bisection
//!   ([`threshold_amplitude`]).

use std::f64::consts::PI;

use crate::common::hill::hill_boundary;
use model_core::analysis::{
    continue_bifurcation, continue_orbits, threshold_amplitude, BifurcationKind, ContinuationError,
    ContinuationOptions, Forcing, Parameter, StopReason, Threshold, ThresholdOptions,
};
use model_core::nalgebra::{DMatrix, DVector, SMatrix, SVector};
use model_core::{Harmonic, InputJacobian, InputSample, LinearMck, Model, ParamError, ParamInfo};

// ---------------------------------------------------------------------------
// Test models, written by hand
// ---------------------------------------------------------------------------

/// `x'' + 2 zeta w0 x' + w0^2 (x + gamma x^3) = w0^2 u`: the forced
/// Duffing oscillator, `u = F cos(w t)`.
#[derive(Debug, Clone, Copy)]
struct Duffing {
    w0: f64,
    zeta: f64,
    gamma: f64,
}

/// `x'' + 2 zeta w0 x' + w0^2 (1 + u) x = 0`: the damped Mathieu
/// oscillator, `u = eps cos(w t)`.
#[derive(Debug, Clone, Copy)]
struct Mathieu {
    w0: f64,
    zeta: f64,
}

const DUFFING_PARAMS: [&str; 3] = ["w0", "zeta", "gamma"];
const MATHIEU_PARAMS: [&str; 2] = ["w0", "zeta"];

impl Duffing {
    fn slot(&mut self, name: &str) -> Result<&mut f64, ParamError> {
        match name {
            "w0" => Ok(&mut self.w0),
            "zeta" => Ok(&mut self.zeta),
            "gamma" => Ok(&mut self.gamma),
            _ => Err(ParamError::unknown(name, &DUFFING_PARAMS)),
        }
    }
}

impl Model<1, 2, 1> for Duffing {
    type Params = Self;
    const NAME: &'static str = "Duffing";
    const DOF_NAMES: [&'static str; 1] = ["x"];
    const STATE_NAMES: [&'static str; 2] = ["x", "x_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["u"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        let mut c = *self;
        c.slot(name).map(|v| *v)
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        *self.slot(name)? = value;
        Ok(())
    }
    fn rhs(&self, x: &SVector<f64, 2>, u: &InputSample<1>) -> SVector<f64, 2> {
        let w2 = self.w0 * self.w0;
        SVector::from([
            x[1],
            w2 * u.value[0]
                - 2.0 * self.zeta * self.w0 * x[1]
                - w2 * (x[0] + self.gamma * x[0].powi(3)),
        ])
    }
    fn jacobian(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> SMatrix<f64, 2, 2> {
        let w2 = self.w0 * self.w0;
        SMatrix::from_row_slice(&[
            0.0,
            1.0,
            -w2 * (1.0 + 3.0 * self.gamma * x[0] * x[0]),
            -2.0 * self.zeta * self.w0,
        ])
    }
    fn input_jacobian(&self, _x: &SVector<f64, 2>, _u: &InputSample<1>) -> InputJacobian<2, 1> {
        InputJacobian {
            value: SMatrix::from([[0.0, self.w0 * self.w0]]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> LinearMck<1> {
        LinearMck {
            M: SMatrix::identity(),
            C: SMatrix::from([[2.0 * self.zeta * self.w0]]),
            K: SMatrix::from([[self.w0 * self.w0 * (1.0 + 3.0 * self.gamma * x[0] * x[0])]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> f64 {
        0.5 * x[1] * x[1]
            + self.w0 * self.w0 * (0.5 * x[0] * x[0] + 0.25 * self.gamma * x[0].powi(4))
    }
}

impl Mathieu {
    fn slot(&mut self, name: &str) -> Result<&mut f64, ParamError> {
        match name {
            "w0" => Ok(&mut self.w0),
            "zeta" => Ok(&mut self.zeta),
            _ => Err(ParamError::unknown(name, &MATHIEU_PARAMS)),
        }
    }
}

impl Model<1, 2, 1> for Mathieu {
    type Params = Self;
    const NAME: &'static str = "Mathieu";
    const DOF_NAMES: [&'static str; 1] = ["x"];
    const STATE_NAMES: [&'static str; 2] = ["x", "x_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["u"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        let mut c = *self;
        c.slot(name).map(|v| *v)
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        *self.slot(name)? = value;
        Ok(())
    }
    fn rhs(&self, x: &SVector<f64, 2>, u: &InputSample<1>) -> SVector<f64, 2> {
        let w2 = self.w0 * self.w0;
        SVector::from([
            x[1],
            -2.0 * self.zeta * self.w0 * x[1] - w2 * (1.0 + u.value[0]) * x[0],
        ])
    }
    fn jacobian(&self, _x: &SVector<f64, 2>, u: &InputSample<1>) -> SMatrix<f64, 2, 2> {
        let w2 = self.w0 * self.w0;
        SMatrix::from_row_slice(&[
            0.0,
            1.0,
            -w2 * (1.0 + u.value[0]),
            -2.0 * self.zeta * self.w0,
        ])
    }
    fn input_jacobian(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> InputJacobian<2, 1> {
        InputJacobian {
            value: SMatrix::from([[0.0, -self.w0 * self.w0 * x[0]]]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, _x: &SVector<f64, 2>, u: &InputSample<1>) -> LinearMck<1> {
        LinearMck {
            M: SMatrix::identity(),
            C: SMatrix::from([[2.0 * self.zeta * self.w0]]),
            K: SMatrix::from([[self.w0 * self.w0 * (1.0 + u.value[0])]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> f64 {
        0.5 * x[1] * x[1] + 0.5 * self.w0 * self.w0 * x[0] * x[0]
    }
}

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

fn harmonic(frequency_hz: f64, amplitude: f64) -> Harmonic {
    Harmonic::from_hz(amplitude, frequency_hz)
}

// ---------------------------------------------------------------------------
// Harmonic balance of the Duffing oscillator
// ---------------------------------------------------------------------------

/// Odd harmonics `1, 3, .., HB_ORDER` of the harmonic balance.
const HB_ORDER: usize = 21;
/// Collocation points per period: the cubic term has degree `3 HB_ORDER`,
/// its products with the test functions degree `4 HB_ORDER < HB_POINTS`,
/// so the rectangle sums are exact.
const HB_POINTS: usize = 4 * HB_ORDER + 8;

/// The harmonic balance of the Duffing oscillator in the phase `phi` of
/// the forcing: `x(tau) = a_1 cos tau + sum_(k = 3, 5, ..) (a_k cos k tau
/// + b_k sin k tau)`, `tau = w t`, under `w0^2 F cos(tau + phi)` (a shift
/// of time, so that `b_1 = 0`). Unknowns
/// `z = (a_1, w, a_3, b_3, a_5, b_5, ..)`; equations: the `cos k tau` and
/// `sin k tau` components of
/// `w^2 x_tt + 2 zeta w0 w x_t + w0^2 (x + gamma x^3) - w0^2 F cos(tau + phi)`.
struct Balance {
    model: Duffing,
    force: f64,
}

impl Balance {
    fn unknowns() -> usize {
        HB_ORDER + 1
    }

    fn residual(&self, phi: f64, z: &DVector<f64>) -> DVector<f64> {
        let d = self.model;
        let (a1, w) = (z[0], z[1]);
        let harmonics = HB_ORDER.div_ceil(2);
        let coefficient = |k: usize| -> (f64, f64) {
            if k == 0 {
                (a1, 0.0)
            } else {
                (z[2 * k], z[2 * k + 1])
            }
        };
        let w2 = d.w0 * d.w0;
        let mut out = DVector::<f64>::zeros(Self::unknowns());
        for j in 0..HB_POINTS {
            let tau = 2.0 * PI * j as f64 / HB_POINTS as f64;
            let (mut x, mut xt, mut xtt) = (0.0, 0.0, 0.0);
            for h in 0..harmonics {
                let k = (2 * h + 1) as f64;
                let (a, b) = coefficient(h);
                let (s, c) = (k * tau).sin_cos();
                x += a * c + b * s;
                xt += k * (-a * s + b * c);
                xtt += -k * k * (a * c + b * s);
            }
            let r = w * w * xtt + 2.0 * d.zeta * d.w0 * w * xt + w2 * (x + d.gamma * x.powi(3))
                - w2 * self.force * (tau + phi).cos();
            for h in 0..harmonics {
                let k = (2 * h + 1) as f64;
                let (s, c) = (k * tau).sin_cos();
                out[2 * h] += 2.0 * r * c / HB_POINTS as f64;
                out[2 * h + 1] += 2.0 * r * s / HB_POINTS as f64;
            }
        }
        out
    }

    /// Newton with a central-difference Jacobian, to a residual of `1e-12`.
    fn solve(&self, phi: f64, guess: &DVector<f64>) -> DVector<f64> {
        let mut z = guess.clone();
        for _ in 0..50 {
            let r = self.residual(phi, &z);
            if r.amax() < 1e-12 {
                return z;
            }
            let n = z.len();
            let mut j = DMatrix::<f64>::zeros(n, n);
            for c in 0..n {
                let h = 1e-7 * z[c].abs().max(1e-3);
                let mut zp = z.clone();
                zp[c] += h;
                let mut zm = z.clone();
                zm[c] -= h;
                let col = (self.residual(phi, &zp) - self.residual(phi, &zm)) / (2.0 * h);
                j.set_column(c, &col);
            }
            let step = ok(j.lu().solve(&(-r)).ok_or("singular harmonic balance"));
            z += step;
        }
        panic!("harmonic balance did not converge at phi = {phi}");
    }

    /// First-order start at `phi = pi / 2`: `w^2 = w0^2 (1 + 3/4 gamma a^2)`,
    /// `a w = w0 F / (2 zeta)`, by fixed point.
    fn start(&self) -> DVector<f64> {
        let d = self.model;
        let mut w = d.w0;
        let mut a = 0.0;
        for _ in 0..200 {
            a = d.w0 * self.force / (2.0 * d.zeta * w);
            w = d.w0 * (1.0 + 0.75 * d.gamma * a * a).sqrt();
        }
        let mut z = DVector::<f64>::zeros(Self::unknowns());
        z[0] = a;
        z[1] = w;
        z
    }

    /// `(phi, w, a_1)` of the folds: the local extrema of `w(phi)` over
    /// `phi` in (0, pi), bracketed on a grid of `phi` followed from
    /// `pi / 2` both ways, refined by golden-section search.
    fn folds(&self) -> Vec<(f64, f64, f64)> {
        let steps = 400;
        let grid: Vec<f64> = (1..steps).map(|i| PI * i as f64 / steps as f64).collect();
        let mid = grid.len() / 2;
        let mut z: Vec<DVector<f64>> = vec![DVector::zeros(0); grid.len()];
        let s = self.solve(grid[mid], &self.start());
        z[mid] = s;
        for i in (0..mid).rev() {
            z[i] = self.solve(grid[i], &z[i + 1].clone());
        }
        for i in mid + 1..grid.len() {
            z[i] = self.solve(grid[i], &z[i - 1].clone());
        }
        let mut out = Vec::new();
        for i in 1..grid.len() - 1 {
            let (l, c, r) = (z[i - 1][1], z[i][1], z[i + 1][1]);
            let is_max = c > l && c > r;
            let is_min = c < l && c < r;
            if !(is_max || is_min) {
                continue;
            }
            let sign = if is_max { -1.0 } else { 1.0 };
            let (mut a, mut b) = (grid[i - 1], grid[i + 1]);
            let mut guess = z[i].clone();
            let g = (5f64.sqrt() - 1.0) / 2.0;
            let eval = |phi: f64, guess: &mut DVector<f64>| {
                let s = self.solve(phi, guess);
                *guess = s.clone();
                (sign * s[1], s)
            };
            let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
            let (mut f1, _) = eval(x1, &mut guess);
            let (mut f2, _) = eval(x2, &mut guess);
            while b - a > 1e-10 {
                if f1 < f2 {
                    b = x2;
                    x2 = x1;
                    f2 = f1;
                    x1 = b - g * (b - a);
                    f1 = eval(x1, &mut guess).0;
                } else {
                    a = x1;
                    x1 = x2;
                    f1 = f2;
                    x2 = a + g * (b - a);
                    f2 = eval(x2, &mut guess).0;
                }
            }
            let phi = 0.5 * (a + b);
            let (_, s) = eval(phi, &mut guess);
            out.push((phi, s[1], s[0]));
        }
        out
    }
}

/// The folds of the forced Duffing oscillator's frequency response: the
/// continuation in frequency (Hz) finds two folds (jump down at the end of
/// the resonant branch, jump up at the start of the non-resonant one) at
/// the frequencies and amplitudes of the harmonic balance. Tolerances:
/// the RK4 with 256 steps per period shifts the orbit's phase by about
/// `256 (2 pi / 256)^5 / 120 = 2e-8` rad per period, so `1e-6` relative on
/// the fold frequency and `1e-5` on the first-harmonic amplitude leave a
/// margin of about 50; the golden-section search on the balance locates
/// the extremum's phase to `1e-10`.
#[test]
fn duffing_folds_match_harmonic_balance() {
    let model = Duffing {
        w0: 2.0 * PI,
        zeta: 0.05,
        gamma: 0.5,
    };
    let force = 0.1;
    let balance = Balance { model, force };
    let mut hb = balance.folds();
    hb.sort_by(|a, b| b.1.total_cmp(&a.1));
    assert_eq!(hb.len(), 2, "{hb:?}");
    let started = std::time::Instant::now();
    let branch = ok(continue_orbits(
        &model,
        harmonic,
        Forcing::new(0.5, force),
        &Parameter::Frequency,
        0.5,
        1.6,
        &SVector::zeros(),
        &ContinuationOptions::default(),
    ));
    let elapsed = started.elapsed();
    assert!(
        matches!(branch.stop, StopReason::RangeLeft { bound, .. } if bound == 1.6),
        "{:?}",
        branch.stop
    );
    let folds: Vec<_> = branch.of_kind(BifurcationKind::Fold).collect();
    assert_eq!(folds.len(), 2, "{:?}", branch.bifurcations);
    assert!(branch
        .of_kind(BifurcationKind::PeriodDoubling)
        .next()
        .is_none());
    assert!(branch
        .of_kind(BifurcationKind::NeimarkSacker)
        .next()
        .is_none());
    // The first fold met going up in frequency is the jump-down fold, the
    // highest frequency of the resonant branch.
    for (fold, (phi, w, a1)) in folds.iter().zip(&hb) {
        let f_hb = w / (2.0 * PI);
        assert!(fold.located);
        assert!((fold.critical.re - 1.0).abs() < 1e-6 && fold.critical.im == 0.0);
        // The first harmonic of x at the fold.
        let amplitude = fold.measures[0].first_harmonic;
        println!(
            "duffing fold: continuation {:.10} Hz, a1 {:.8}; harmonic balance {f_hb:.10} Hz, \
             a1 {a1:.8} (phi {phi:.6}); relative {:.2e}, {:.2e}",
            fold.parameter,
            amplitude,
            (fold.parameter - f_hb) / f_hb,
            (amplitude - a1) / a1
        );
        assert!((fold.parameter - f_hb).abs() < 1e-6 * f_hb);
        assert!((amplitude - a1).abs() < 1e-5 * a1);
    }
    // Stability changes at each fold: stable, unstable between, stable.
    let stable_between = branch
        .points
        .iter()
        .filter(|p| {
            let f = p.parameter;
            let (lo, hi) = (folds[1].parameter, folds[0].parameter);
            f > lo
                && f < hi
                && p.arclength > branch.points[folds[0].after_point].arclength
                && p.arclength < branch.points[folds[1].after_point].arclength
        })
        .all(|p| !p.stable);
    assert!(stable_between);
    println!(
        "duffing: {} points, {:?} (opt-level of the test profile)",
        branch.points.len(),
        elapsed
    );
}

/// The tongue of the damped Mathieu oscillator from a two-parameter
/// continuation of the period doubling found by amplitude continuation at
/// `f = 2 f0`. Every point of the curve is checked against Hill's
/// determinant at its frequency (tolerance `1e-6` relative on `eps`: the
/// RK4 error of the multipliers is about `1e-9`, the truncation of Hill's
/// determinant after 12 harmonics below `1e-12`) and against the Floquet
/// threshold by bisection at its frequency (same discretization:
/// `1e-7`, the bisection stops at `1e-10`).
#[test]
fn mathieu_tongue_matches_hill_and_floquet() {
    let model = Mathieu {
        w0: 2.0 * PI,
        zeta: 0.01,
    };
    let f0 = 1.0;
    let started = std::time::Instant::now();
    let options = ContinuationOptions::default();
    let branch = ok(continue_orbits(
        &model,
        harmonic,
        Forcing::new(2.0 * f0, 0.0),
        &Parameter::Amplitude,
        0.0,
        0.2,
        &SVector::zeros(),
        &options,
    ));
    let pds: Vec<_> = branch.of_kind(BifurcationKind::PeriodDoubling).collect();
    assert_eq!(pds.len(), 1, "{:?}", branch.bifurcations);
    let pd = pds[0];
    assert!((pd.critical.re + 1.0).abs() < 1e-6, "{:?}", pd.critical);
    let hill_c = hill_boundary(model.w0, model.zeta, 4.0 * PI * f0, 0.2);
    println!(
        "mathieu at 2 f0: period doubling at eps {:.12}, hill {:.12}, first order 4 zeta = {}",
        pd.parameter,
        hill_c,
        4.0 * model.zeta
    );
    assert!((pd.parameter - hill_c).abs() < 1e-6 * hill_c);

    let curve = ok(continue_bifurcation(
        &model,
        harmonic,
        &branch,
        pd,
        &Parameter::Frequency,
        1.8,
        2.2,
        &options,
    ));
    let elapsed = started.elapsed();
    assert_eq!(curve.kind, BifurcationKind::PeriodDoubling);
    for stop in &curve.stops {
        assert!(
            matches!(stop, StopReason::RangeLeft { parameter, bound } if parameter == "amplitude" && *bound == 0.2),
            "{stop:?}"
        );
    }
    let freqs: Vec<f64> = curve.points.iter().map(|p| p.second).collect();
    // One way through the bottom of the tongue: the frequency is monotonic.
    assert!(
        freqs.windows(2).all(|w| w[1] > w[0]) || freqs.windows(2).all(|w| w[1] < w[0]),
        "{freqs:?}"
    );
    assert!(curve.points.len() >= 10);
    let threshold_options = ThresholdOptions::default().relative_tolerance(1e-10);
    let mut worst = [0.0f64; 2];
    for p in &curve.points {
        let (f, eps) = (p.second, p.first);
        assert!((p.critical.re + 1.0).abs() < 1e-6, "{:?}", p.critical);
        let hill = hill_boundary(model.w0, model.zeta, 2.0 * PI * f, 0.25);
        let floquet = match ok(threshold_amplitude(
            &model,
            |a| harmonic(f, a),
            1.0 / f,
            &SVector::zeros(),
            0.0,
            0.25,
            &threshold_options,
        )) {
            Threshold::Found { amplitude, .. } => amplitude,
            other => panic!("{other:?}"),
        };
        let (e_hill, e_floquet) = ((eps - hill) / hill, (eps - floquet) / floquet);
        worst[0] = worst[0].max(e_hill.abs());
        worst[1] = worst[1].max(e_floquet.abs());
        assert!(e_hill.abs() < 1e-6, "f = {f}: eps {eps} vs hill {hill}");
        assert!(
            e_floquet.abs() < 1e-7,
            "f = {f}: eps {eps} vs floquet {floquet}"
        );
    }
    let ends = (&curve.points[0], &curve.points[curve.points.len() - 1]);
    println!(
        "mathieu tongue: {} points from ({:.6} Hz, {:.4}) to ({:.6} Hz, {:.4}); largest relative \
         difference {:.2e} to hill, {:.2e} to floquet; {:?}",
        curve.points.len(),
        ends.0.second,
        ends.0.first,
        ends.1.second,
        ends.1.first,
        worst[0],
        worst[1],
        elapsed
    );
}

/// Every count has a documented limit, every bad setting a typed error.
#[test]
fn bad_settings_are_typed_errors() {
    let model = Mathieu {
        w0: 2.0 * PI,
        zeta: 0.01,
    };
    let run = |options: &ContinuationOptions, parameter: &Parameter, from: f64, to: f64| {
        continue_orbits(
            &model,
            harmonic,
            Forcing::new(2.0, 0.0),
            parameter,
            from,
            to,
            &SVector::zeros(),
            options,
        )
    };
    let d = ContinuationOptions::default();
    let a = Parameter::Amplitude;
    assert!(matches!(
        run(&d.segments(65), &a, 0.0, 0.1),
        Err(ContinuationError::TooLarge {
            name: "segments",
            value: 65,
            limit: 64
        })
    ));
    assert!(matches!(
        run(&d.max_points(100_001), &a, 0.0, 0.1),
        Err(ContinuationError::TooLarge {
            name: "max_points",
            ..
        })
    ));
    assert!(matches!(
        run(&d.segments(0), &a, 0.0, 0.1),
        Err(ContinuationError::InvalidSetting {
            name: "segments",
            ..
        })
    ));
    assert!(matches!(
        run(&d.min_step(0.1), &a, 0.0, 0.1),
        Err(ContinuationError::InvalidSetting {
            name: "initial_step",
            ..
        })
    ));
    assert!(matches!(
        run(&d.tolerance(f64::NAN), &a, 0.0, 0.1),
        Err(ContinuationError::InvalidSetting {
            name: "tolerance",
            ..
        })
    ));
    assert!(matches!(
        run(&d, &a, 0.1, 0.1),
        Err(ContinuationError::InvalidSetting { name: "to", .. })
    ));
    assert!(matches!(
        run(&d, &Parameter::parse("omega_0"), 1.0, 2.0),
        Err(ContinuationError::Param(ParamError::Unknown { .. }))
    ));
    assert!(matches!(
        run(&d.max_steps_per_period(100), &a, 0.0, 0.1),
        Err(ContinuationError::Analysis(_))
    ));
}

/// A model parameter by name; the step limit: a short branch ends with
/// `MaxPoints`; multiple shooting gives the same multipliers as single
/// shooting.
#[test]
fn model_parameter_multiple_shooting_and_max_points() {
    let model = Duffing {
        w0: 2.0 * PI,
        zeta: 0.05,
        gamma: 0.5,
    };
    let options = ContinuationOptions::default().max_points(5);
    let short = ok(continue_orbits(
        &model,
        harmonic,
        Forcing::new(1.0, 0.05),
        &Parameter::parse("gamma"),
        0.0,
        1.0,
        &SVector::zeros(),
        &options,
    ));
    assert_eq!(short.points.len(), 5);
    assert!(matches!(short.stop, StopReason::MaxPoints { points: 5 }));
    // At gamma = 0 the oscillator is linear: x = Re(w0^2 F / (w0^2 - w^2 + 2 i zeta w0 w)).
    let w = 2.0 * PI;
    let h = model_core::nalgebra::Complex::new(
        model.w0 * model.w0 - w * w,
        2.0 * model.zeta * model.w0 * w,
    );
    let linear = model.w0 * model.w0 * 0.05 / h.norm();
    let a0 = short.points[0].measures[0].first_harmonic;
    assert!((a0 - linear).abs() < 1e-6 * linear, "{a0} vs {linear}");

    let multi = ok(continue_orbits(
        &model,
        harmonic,
        Forcing::new(1.0, 0.05),
        &Parameter::parse("gamma"),
        0.0,
        1.0,
        &SVector::zeros(),
        &options.segments(4),
    ));
    let (p1, p4) = (&short.points[0], &multi.points[0]);
    for (a, b) in p1.multipliers.iter().zip(&p4.multipliers) {
        assert!((a.re - b.re).abs() < 1e-9 && (a.im - b.im).abs() < 1e-9);
    }
}

/// A Neimark-Sacker point in closed form: the forced linear oscillator
/// (the Duffing model with `gamma = 0`) continued in its damping ratio
/// from 0.1 to -0.1. Its multipliers are `exp(lambda T)`,
/// `lambda = w0 (-zeta +- i sqrt(1 - zeta^2))`, so the complex pair
/// crosses the unit circle at `zeta = 0` with the angle `w0 T = 2 pi f0 / f`
/// (mod 2 pi). With 256 RK4 steps per period, `|h lambda| = 0.0189`:
/// RK4's own damping `(h w0)^6 / 144` per step moves the crossing by
/// about `1e-10` in `zeta`, and its phase error `(h w0)^5 / 120` per step
/// shifts the angle by about `5e-9`: tolerance `1e-8` on both.
#[test]
fn neimark_sacker_of_the_undamped_linear_oscillator() {
    let model = Duffing {
        w0: 2.0 * PI,
        zeta: 0.1,
        gamma: 0.0,
    };
    let f = 1.3;
    let branch = ok(continue_orbits(
        &model,
        harmonic,
        Forcing::new(f, 0.05),
        &Parameter::parse("zeta"),
        0.1,
        -0.1,
        &SVector::zeros(),
        &ContinuationOptions::default(),
    ));
    assert!(
        matches!(branch.stop, StopReason::RangeLeft { .. }),
        "{:?}",
        branch.stop
    );
    let ns: Vec<_> = branch.of_kind(BifurcationKind::NeimarkSacker).collect();
    assert_eq!(ns.len(), 1, "{:?}", branch.bifurcations);
    assert_eq!(branch.bifurcations.len(), 1);
    let angle = ns[0].critical.im.atan2(ns[0].critical.re);
    let expected = {
        let a = (2.0 * PI * 1.0 / f).rem_euclid(2.0 * PI);
        if a > PI {
            2.0 * PI - a
        } else {
            a
        }
    };
    println!(
        "neimark-sacker at zeta = {:.3e}, |mu| - 1 = {:.2e}, angle {angle:.10} (closed form {expected:.10})",
        ns[0].parameter,
        ns[0].critical.modulus - 1.0
    );
    assert!(ns[0].parameter.abs() < 1e-8);
    assert!((angle - expected).abs() < 1e-8);
    for p in &branch.points {
        assert_eq!(
            p.stable,
            p.parameter > ns[0].parameter,
            "zeta = {}",
            p.parameter
        );
    }
}
