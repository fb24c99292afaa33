//! The explicit integrators against closed-form solutions, their order,
//! their work counts, and their error paths.

use approx::{assert_abs_diff_eq, assert_relative_eq};
use model_core::integrate::{
    rk4_step, rk4_step_inplace, Dopri5, DopriOutput, Outcome, Rk4, Rodas4, Stats, StepControl,
    Stepper, Tolerances, Trajectory,
};
use model_core::nalgebra::{Complex, SMatrix, SVector};
use model_core::{
    Excitation, Harmonic, InputJacobian, InputSample, IntegrationError, LinearMck, Model,
    ParamError, ParamInfo, Rest,
};

// ---------------------------------------------------------------------------
// Test models
// ---------------------------------------------------------------------------

/// Exponential decay `s' = -lambda s` of one internal state (no DOF).
#[derive(Debug, Clone)]
struct Decay {
    lambda: f64,
}

impl Model<0, 1, 0> for Decay {
    type Params = Self;
    const NAME: &'static str = "Decay";
    const DOF_NAMES: [&'static str; 0] = [];
    const STATE_NAMES: [&'static str; 1] = ["s"];
    const INPUT_NAMES: [&'static str; 0] = [];
    const PARAMS: &'static [ParamInfo] = &[ParamInfo {
        name: "lambda",
        unit: "1/s",
        doc: "decay rate",
        default: 1.0,
    }];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        match name {
            "lambda" => Ok(self.lambda),
            _ => Err(ParamError::unknown(name, &["lambda"])),
        }
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        match name {
            "lambda" => {
                self.lambda = value;
                Ok(())
            }
            _ => Err(ParamError::unknown(name, &["lambda"])),
        }
    }
    fn rhs(&self, x: &SVector<f64, 1>, _u: &InputSample<0>) -> SVector<f64, 1> {
        SVector::from([-self.lambda * x[0]])
    }
    fn jacobian(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> SMatrix<f64, 1, 1> {
        SMatrix::from([[-self.lambda]])
    }
    fn input_jacobian(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> InputJacobian<1, 0> {
        InputJacobian {
            value: SMatrix::zeros(),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 1>) -> SMatrix<f64, 0, 0> {
        SMatrix::zeros()
    }
    fn linear_mck(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> LinearMck<0> {
        LinearMck {
            M: SMatrix::zeros(),
            C: SMatrix::zeros(),
            K: SMatrix::zeros(),
        }
    }
    fn energy(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> f64 {
        0.0
    }
}

/// A mass on a spring and a damper over a base that moves with the input:
/// `m z'' + c (z' - u') + k (z - u) = 0`.
#[derive(Debug, Clone)]
struct BaseOscillator {
    m: f64,
    c: f64,
    k: f64,
}

const OSC_PARAMS: [&str; 3] = ["m", "c", "k"];

impl Model<1, 2, 1> for BaseOscillator {
    type Params = Self;
    const NAME: &'static str = "BaseOscillator";
    const DOF_NAMES: [&'static str; 1] = ["z"];
    const STATE_NAMES: [&'static str; 2] = ["z", "z_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["u"];
    const PARAMS: &'static [ParamInfo] = &[
        ParamInfo {
            name: "m",
            unit: "kg",
            doc: "mass",
            default: 1.0,
        },
        ParamInfo {
            name: "c",
            unit: "N s/m",
            doc: "damping",
            default: 0.0,
        },
        ParamInfo {
            name: "k",
            unit: "N/m",
            doc: "stiffness",
            default: 1.0,
        },
    ];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        match name {
            "m" => Ok(self.m),
            "c" => Ok(self.c),
            "k" => Ok(self.k),
            _ => Err(ParamError::unknown(name, &OSC_PARAMS)),
        }
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let slot = match name {
            "m" => &mut self.m,
            "c" => &mut self.c,
            "k" => &mut self.k,
            _ => return Err(ParamError::unknown(name, &OSC_PARAMS)),
        };
        *slot = value;
        Ok(())
    }
    fn rhs(&self, x: &SVector<f64, 2>, u: &InputSample<1>) -> SVector<f64, 2> {
        let force = -self.c * (x[1] - u.rate[0]) - self.k * (x[0] - u.value[0]);
        SVector::from([x[1], force / self.m])
    }
    fn jacobian(&self, _x: &SVector<f64, 2>, _u: &InputSample<1>) -> SMatrix<f64, 2, 2> {
        // Column-major arrays: columns d/dz and d/dz_dot.
        SMatrix::from([[0.0, -self.k / self.m], [1.0, -self.c / self.m]])
    }
    fn input_jacobian(&self, _x: &SVector<f64, 2>, _u: &InputSample<1>) -> InputJacobian<2, 1> {
        InputJacobian {
            value: SMatrix::from([[0.0, self.k / self.m]]),
            rate: SMatrix::from([[0.0, self.c / self.m]]),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
        SMatrix::from([[self.m]])
    }
    fn linear_mck(&self, _x: &SVector<f64, 2>, _u: &InputSample<1>) -> LinearMck<1> {
        LinearMck {
            M: SMatrix::from([[self.m]]),
            C: SMatrix::from([[self.c]]),
            K: SMatrix::from([[self.k]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 2>, u: &InputSample<1>) -> f64 {
        let stretch = x[0] - u.value[0];
        0.5 * self.m * x[1] * x[1] + 0.5 * self.k * stretch * stretch
    }
}

/// `s' = s^2`: from `s(0) = 1` the solution `1 / (1 - t)` blows up at 1 s.
#[derive(Debug, Clone)]
struct Blowup;

impl Model<0, 1, 0> for Blowup {
    type Params = Self;
    const NAME: &'static str = "Blowup";
    const DOF_NAMES: [&'static str; 0] = [];
    const STATE_NAMES: [&'static str; 1] = ["s"];
    const INPUT_NAMES: [&'static str; 0] = [];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn rhs(&self, x: &SVector<f64, 1>, _u: &InputSample<0>) -> SVector<f64, 1> {
        SVector::from([x[0] * x[0]])
    }
    fn jacobian(&self, x: &SVector<f64, 1>, _u: &InputSample<0>) -> SMatrix<f64, 1, 1> {
        SMatrix::from([[2.0 * x[0]]])
    }
    fn input_jacobian(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> InputJacobian<1, 0> {
        InputJacobian {
            value: SMatrix::zeros(),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 1>) -> SMatrix<f64, 0, 0> {
        SMatrix::zeros()
    }
    fn linear_mck(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> LinearMck<0> {
        LinearMck {
            M: SMatrix::zeros(),
            C: SMatrix::zeros(),
            K: SMatrix::zeros(),
        }
    }
    fn energy(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> f64 {
        0.0
    }
}

// ---------------------------------------------------------------------------
// Closed-form problems
// ---------------------------------------------------------------------------

/// An initial value problem with its exact solution.
struct Problem<M, E, const NX: usize> {
    name: &'static str,
    model: M,
    excitation: E,
    x0: SVector<f64, NX>,
    t_end: f64,
    exact: Box<dyn Fn(f64) -> SVector<f64, NX>>,
}

/// Free response of `m z'' + c z' + k z = 0` (underdamped or undamped)
/// from `z(0) = z0`, `z'(0) = v0`.
fn free_response(o: &BaseOscillator, z0: f64, v0: f64, t: f64) -> SVector<f64, 2> {
    let w0 = (o.k / o.m).sqrt();
    let zeta = o.c / (2.0 * (o.k * o.m).sqrt());
    assert!(zeta < 1.0, "closed form is for the underdamped case");
    let sigma = zeta * w0;
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let a = z0;
    let b = (v0 + sigma * z0) / wd;
    let (s, c) = (wd * t).sin_cos();
    let decay = (-sigma * t).exp();
    SVector::from([
        decay * (a * c + b * s),
        decay * ((wd * b - sigma * a) * c - (wd * a + sigma * b) * s),
    ])
}

/// Steady-state response to the base motion `u = A cos(w t + phi)`:
/// `z_p = Re(H A e^{i(w t + phi)})`, `H = (k + i c w) / (k - m w^2 + i c w)`.
fn steady_response(o: &BaseOscillator, h: &Harmonic, t: f64) -> SVector<f64, 2> {
    let w = h.omega;
    let transfer = Complex::new(o.k, o.c * w) / Complex::new(o.k - o.m * w * w, o.c * w);
    let z = transfer * h.amplitude * Complex::new(0.0, w * t + h.phase).exp();
    let v = Complex::new(0.0, w) * z;
    SVector::from([z.re, v.re])
}

fn undamped() -> Problem<BaseOscillator, Rest, 2> {
    let o = BaseOscillator {
        m: 1.0,
        c: 0.0,
        k: 4.0,
    };
    let x0 = SVector::from([1.0, 0.0]);
    let model = o.clone();
    Problem {
        name: "undamped oscillator",
        model,
        excitation: Rest,
        x0,
        t_end: 10.0,
        exact: Box::new(move |t| free_response(&o, x0[0], x0[1], t)),
    }
}

fn damped() -> Problem<BaseOscillator, Rest, 2> {
    let o = BaseOscillator {
        m: 1.0,
        c: 0.4,
        k: 4.0,
    };
    let x0 = SVector::from([1.0, 0.5]);
    let model = o.clone();
    Problem {
        name: "damped oscillator",
        model,
        excitation: Rest,
        x0,
        t_end: 10.0,
        exact: Box::new(move |t| free_response(&o, x0[0], x0[1], t)),
    }
}

fn decay() -> Problem<Decay, Rest, 1> {
    let lambda = 1.5;
    let s0 = 2.0;
    Problem {
        name: "exponential decay",
        model: Decay { lambda },
        excitation: Rest,
        x0: SVector::from([s0]),
        t_end: 5.0,
        exact: Box::new(move |t| SVector::from([s0 * (-lambda * t).exp()])),
    }
}

fn forced() -> Problem<BaseOscillator, Harmonic, 2> {
    let o = BaseOscillator {
        m: 1.0,
        c: 0.4,
        k: 4.0,
    };
    let h = Harmonic {
        amplitude: 0.5,
        omega: 3.0,
        phase: 0.3,
    };
    let x0 = SVector::from([0.2, -0.1]);
    let model = o.clone();
    Problem {
        name: "harmonically forced oscillator",
        model,
        excitation: h,
        x0,
        t_end: 10.0,
        exact: Box::new(move |t| {
            // Particular solution plus the free response that fixes x0.
            let p0 = steady_response(&o, &h, 0.0);
            steady_response(&o, &h, t) + free_response(&o, x0[0] - p0[0], x0[1] - p0[1], t)
        }),
    }
}

// ---------------------------------------------------------------------------
// The harness
// ---------------------------------------------------------------------------

/// An integrator under test.
#[derive(Debug, Clone)]
enum Method {
    Rk4(Rk4),
    Dopri5(Dopri5),
}

impl Method {
    fn integrate<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        p: &Problem<M, E, NX>,
    ) -> Trajectory<NX>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        let result = match self {
            Method::Rk4(m) => m.integrate(&p.model, &p.excitation, 0.0, p.x0, p.t_end),
            Method::Dopri5(m) => m.integrate(&p.model, &p.excitation, 0.0, p.x0, p.t_end),
        };
        match result {
            Ok(traj) => traj,
            Err(e) => panic!("{} with {self:?}: {e}", p.name),
        }
    }
}

/// The largest error over all samples and components, each component's
/// error divided by `atol + rtol * peak`, `peak` the largest magnitude of
/// that component of the exact solution at the samples.
fn scaled_error<const NX: usize>(
    traj: &Trajectory<NX>,
    exact: &dyn Fn(f64) -> SVector<f64, NX>,
    tol: Tolerances,
) -> f64 {
    let exact_x: Vec<_> = traj.t.iter().map(|&t| exact(t)).collect();
    let mut peak = [0.0f64; NX];
    for x in &exact_x {
        for i in 0..NX {
            peak[i] = peak[i].max(x[i].abs());
        }
    }
    let mut worst = 0.0f64;
    for (x, xe) in traj.x.iter().zip(&exact_x) {
        for i in 0..NX {
            worst = worst.max((x[i] - xe[i]).abs() / (tol.atol + tol.rtol * peak[i]));
        }
    }
    worst
}

/// RK4 step of the harness (s); about 30 steps per period of the
/// oscillators (2 rad/s and 3 rad/s).
const RK4_DT: f64 = 1e-2;
/// RK4 error bound relative to each component's peak. For an oscillator
/// of `w` rad/s RK4's phase error is `w t (w dt)^4 / 120`: 2.7e-8 for the
/// undamped one over 10 s (measured 2.5e-8, the largest of the problems).
const RK4_BOUND: f64 = 1e-7;

/// DP5's global error over the measure of `scaled_error`, in units of the
/// tolerance. The controller keeps the *local* error estimate of the
/// embedded 4th-order pair below the tolerance per step; the propagated
/// 5th-order solution is more accurate than that estimate, and over the few
/// periods of these problems (35 to 510 steps) the local errors
/// accumulate to about the tolerance (measured 0.04 to 1.8). 20 leaves
/// room for the undamped oscillator's linear error growth and round-off
/// at rtol 1e-9 without hiding a wrong coefficient, which costs orders of
/// magnitude.
const DP5_BOUND: f64 = 20.0;

/// Off-step sample spacing for dense output (s); 0.0137 s is commensurate
/// with no step.
const DENSE_DT: f64 = 0.0137;

/// Runs every method over one closed-form problem and checks each against
/// its stated bound; checks the order of RK4 on it too.
fn check_problem<M, E, const NQ: usize, const NX: usize, const NU: usize>(p: &Problem<M, E, NX>)
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let relative = Tolerances::new(1.0, 0.0);
    let rk4 = Method::Rk4(Rk4::new(RK4_DT));
    let traj = rk4.integrate(p);
    assert_eq!(traj.names, M::STATE_NAMES);
    assert_eq!(traj.outcome, Outcome::Reached);
    assert_eq!(traj.last().map(|(t, _)| t), Some(p.t_end));
    let e = scaled_error(&traj, &*p.exact, relative);
    eprintln!("{}: RK4 dt = {RK4_DT}: error/peak {e:.3e}", p.name);
    assert!(e <= RK4_BOUND, "{}: RK4 error {e:.3e}", p.name);

    for rtol in [1e-6, 1e-9] {
        let tol = Tolerances::new(rtol, rtol * 1e-3);
        let outputs = [
            ("steps", DopriOutput::Steps),
            ("dense grid", DopriOutput::Grid { dt: DENSE_DT }),
        ];
        for (label, output) in outputs {
            let method = Method::Dopri5(Dopri5::new(tol).with_output(output));
            let traj = method.integrate(p);
            assert_eq!(traj.outcome, Outcome::Reached);
            assert_eq!(traj.last().map(|(t, _)| t), Some(p.t_end));
            let e = scaled_error(&traj, &*p.exact, tol);
            eprintln!(
                "{}: DP5 rtol {rtol:e} {label}: error {e:.2} x tol ({} steps, {} rejected)",
                p.name, traj.stats.steps, traj.stats.rejected
            );
            assert!(e <= DP5_BOUND, "{}: DP5 {rtol:e} {label}: {e:.3e}", p.name);
        }
    }

    // Order: error at t_end for dt and dt/2, coarse enough to stay far
    // above round-off.
    let end_error = |dt: f64| {
        let traj = Method::Rk4(Rk4::new(dt).with_every(usize::MAX)).integrate(p);
        let Some((t, x)) = traj.last() else {
            panic!("{}: empty trajectory", p.name)
        };
        assert_eq!(t, p.t_end);
        (x - (p.exact)(t)).norm()
    };
    let ratio = end_error(0.04) / end_error(0.02);
    eprintln!(
        "{}: RK4 error ratio for dt 0.04 -> 0.02: {ratio:.2}",
        p.name
    );
    assert!(
        (14.0..=18.0).contains(&ratio),
        "{}: RK4 order ratio {ratio}",
        p.name
    );
}

#[test]
fn closed_form_undamped_oscillator() {
    check_problem(&undamped());
}

#[test]
fn closed_form_damped_oscillator() {
    check_problem(&damped());
}

#[test]
fn closed_form_exponential_decay() {
    check_problem(&decay());
}

#[test]
fn closed_form_forced_oscillator() {
    check_problem(&forced());
}

#[test]
fn closed_forms_solve_their_equations() {
    // The harness is only as good as its exact solutions: check that each
    // satisfies x' = f(x, u) by central differences.
    fn residual<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        p: &Problem<M, E, NX>,
    ) -> f64
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        let h = 1e-5;
        let mut worst = ((p.exact)(0.0) - p.x0).norm();
        for i in 1..50 {
            let t = p.t_end * f64::from(i) / 50.0;
            let fd = ((p.exact)(t + h) - (p.exact)(t - h)) / (2.0 * h);
            let f = p.model.rhs(&(p.exact)(t), &p.excitation.sample(t));
            worst = worst.max((fd - f).norm());
        }
        worst
    }
    assert!(residual(&undamped()) < 1e-8);
    assert!(residual(&damped()) < 1e-8);
    assert!(residual(&decay()) < 1e-8);
    assert!(residual(&forced()) < 1e-8);
}

#[test]
fn test_models_jacobians_match_finite_differences() {
    let o = damped().model;
    let x = SVector::from([0.3, -0.7]);
    let u = InputSample::new(SVector::from([0.1]), SVector::from([0.2]));
    let h = 1e-6;
    let j = o.jacobian(&x, &u);
    for col in 0..2 {
        let mut dx = SVector::zeros();
        dx[col] = h;
        let fd = (o.rhs(&(x + dx), &u) - o.rhs(&(x - dx), &u)) / (2.0 * h);
        assert_abs_diff_eq!(j.column(col).into_owned(), fd, epsilon = 1e-8);
    }
    let ju = o.input_jacobian(&x, &u);
    let du = InputSample::new(SVector::from([0.1 + h]), SVector::from([0.2]));
    let fd = (o.rhs(&x, &du) - o.rhs(&x, &u)) / h;
    assert_abs_diff_eq!(ju.value.column(0).into_owned(), fd, epsilon = 1e-6);
    let du = InputSample::new(SVector::from([0.1]), SVector::from([0.2 + h]));
    let fd = (o.rhs(&x, &du) - o.rhs(&x, &u)) / h;
    assert_abs_diff_eq!(ju.rate.column(0).into_owned(), fd, epsilon = 1e-6);
}

// ---------------------------------------------------------------------------
// RK4 specifics
// ---------------------------------------------------------------------------

#[test]
fn rk4_samples_every_n_steps_and_always_t_end() {
    let p = decay();
    let traj = Rk4::new(0.1)
        .with_every(3)
        .integrate(&p.model, &p.excitation, 0.0, p.x0, 1.05)
        .unwrap_or_else(|e| panic!("{e}"));
    // 10.5 steps -> 11, the last one half as long.
    let expected = [0.0, 0.3, 0.6, 0.9, 1.05];
    assert_eq!(traj.len(), expected.len());
    for (t, e) in traj.t.iter().zip(expected) {
        assert_relative_eq!(*t, e, max_relative = 1e-15);
    }
    assert_eq!(traj.t[4], 1.05);
    assert_eq!(
        traj.stats,
        Stats {
            steps: 11,
            rhs_evals: 44,
            ..Stats::default()
        }
    );
    assert_eq!(traj.names, ["s"]);
}

#[test]
fn rk4_leaves_no_sliver_step_from_rounding() {
    // 2.1 / 0.3 rounds to just above 7; a plain ceil would take 8 steps.
    let (t_end, dt) = (2.1_f64, 0.3);
    assert!(t_end / dt > 7.0);
    let p = decay();
    let traj = Rk4::new(dt)
        .integrate(&p.model, &p.excitation, 0.0, p.x0, t_end)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(traj.stats.steps, 7);
    assert_eq!(traj.len(), 8);
    assert_eq!(traj.t[7], 2.1);
    // Times from the index, not a running sum.
    for (i, t) in traj.t[..7].iter().enumerate() {
        assert_eq!(*t, i as f64 * 0.3);
    }
}

#[test]
fn rk4_final_observe_and_single_steps_agree_bitwise() {
    let p = forced();
    let rk4 = Rk4::new(0.01).with_every(7);
    let traj = rk4
        .integrate(&p.model, &p.excitation, 0.5, p.x0, 2.345)
        .unwrap_or_else(|e| panic!("{e}"));
    let fin = rk4
        .integrate_final(&p.model, &p.excitation, 0.5, p.x0, 2.345)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut seen = 0;
    let obs = rk4
        .integrate_observe(&p.model, &p.excitation, 0.5, p.x0, 2.345, |_, _| seen += 1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(traj.last(), Some((2.345, &fin.x)));
    assert_eq!(fin, obs);
    assert_eq!(fin.t, 2.345);
    assert_eq!(fin.outcome, Outcome::Reached);
    assert_eq!(seen, fin.stats.steps + 1);
    assert_eq!(traj.stats, fin.stats);

    // The same grid stepped by hand.
    let n = fin.stats.steps;
    let mut x = p.x0;
    let mut y = p.x0;
    let mut t = 0.5;
    for i in 1..=n {
        let t_next = if i == n { 2.345 } else { 0.5 + i as f64 * 0.01 };
        y = rk4_step(&p.model, &p.excitation, t, &y, t_next - t);
        rk4_step_inplace(&p.model, &p.excitation, t, &mut x, t_next - t);
        t = t_next;
    }
    assert_eq!(x, fin.x);
    assert_eq!(y, fin.x);
}

#[test]
fn rk4_empty_span_gives_the_initial_state() {
    let p = damped();
    let traj = Rk4::default()
        .integrate(&p.model, &p.excitation, 3.0, p.x0, 3.0)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(traj.t, vec![3.0]);
    assert_eq!(traj.x, vec![p.x0]);
    assert_eq!(traj.stats, Stats::default());
}

#[test]
fn rk4_rejects_invalid_settings() {
    let p = damped();
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let rk4 = Rk4::new(dt);
        let full = rk4.integrate(&p.model, &p.excitation, 0.0, p.x0, 1.0);
        let fin = rk4.integrate_final(&p.model, &p.excitation, 0.0, p.x0, 1.0);
        for err in [full.err(), fin.err()] {
            assert!(
                matches!(
                    err,
                    Some(IntegrationError::InvalidSetting { name: "dt", .. })
                ),
                "dt = {dt}: {err:?}"
            );
        }
    }
    let every0 = Rk4::new(0.01).with_every(0);
    assert!(matches!(
        every0.integrate(&p.model, &p.excitation, 0.0, p.x0, 1.0),
        Err(IntegrationError::InvalidSetting { name: "every", .. })
    ));
    for (t0, t_end) in [
        (1.0, 0.5),
        (0.0, f64::NAN),
        (0.0, f64::INFINITY),
        (f64::NAN, 1.0),
    ] {
        let r = Rk4::new(0.01).integrate(&p.model, &p.excitation, t0, p.x0, t_end);
        assert!(
            matches!(r, Err(IntegrationError::InvalidSetting { .. })),
            "[{t0}, {t_end}]: {r:?}"
        );
    }
    // A dt too small to count the steps of the span.
    let r = Rk4::new(1e-300).integrate_final(&p.model, &p.excitation, 0.0, p.x0, 1e10);
    assert!(matches!(
        r,
        Err(IntegrationError::InvalidSetting { name: "dt", .. })
    ));
}

#[test]
fn non_finite_initial_state_names_the_component() {
    let p = damped();
    let x0 = SVector::from([0.0, f64::NAN]);
    let expected = IntegrationError::NonFinite {
        t: 0.25,
        component: "z_dot",
    };
    let rk4 = Rk4::new(0.01).integrate(&p.model, &p.excitation, 0.25, x0, 1.0);
    assert_eq!(rk4.err(), Some(expected.clone()));
    let dp5 = Dopri5::default().integrate(&p.model, &p.excitation, 0.25, x0, 1.0);
    assert_eq!(dp5.err(), Some(expected));
}

// ---------------------------------------------------------------------------
// DP5 specifics
// ---------------------------------------------------------------------------

#[test]
fn dp5_work_counts_snapshot() {
    // Regression snapshot of the work done, not a correctness check
    // (accuracy is checked by the harness): the counts are deterministic,
    // and a change shows that the controller, the initial step or the
    // counting changed. Every attempt costs 6 evaluations (FSAL), plus one
    // for f(t0, x0) and one for the initial step estimate.
    let p = damped();
    let traj = Dopri5::default()
        .integrate(&p.model, &p.excitation, 0.0, p.x0, p.t_end)
        .unwrap_or_else(|e| panic!("{e}"));
    let s = traj.stats;
    eprintln!("damped oscillator, default DP5: {s:?}");
    assert_eq!(s.rhs_evals, 2 + 6 * (s.steps + s.rejected));
    assert_eq!(
        s,
        Stats {
            steps: 104,
            rejected: 11,
            rhs_evals: 692,
            ..Stats::default()
        }
    );
}

#[test]
fn dp5_dense_output_at_off_step_times() {
    // The continuous extension is 4th order, one below the steps: inside a
    // step it must still meet the tolerance to the harness's factor.
    let p = forced();
    for rtol in [1e-6, 1e-9] {
        let tol = Tolerances::new(rtol, rtol * 1e-3);
        let dense = Dopri5::new(tol)
            .integrate_dense(&p.model, &p.excitation, 0.0, p.x0, p.t_end)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(dense.outcome, Outcome::Reached);
        assert_eq!(dense.t_last(), p.t_end);
        assert_eq!(dense.names, ["z", "z_dot"]);
        // Midpoints and quarter points of every step.
        let mut traj = Trajectory::new(dense.names);
        for s in &dense.steps {
            for f in [0.25, 0.5, 0.75] {
                let t = s.t_start() + f * s.h();
                traj.push(t, dense.at(t).unwrap_or_else(|| panic!("{t} uncovered")));
            }
        }
        let e = scaled_error(&traj, &*p.exact, tol);
        eprintln!("forced oscillator: DP5 rtol {rtol:e} dense at step fractions: {e:.2} x tol");
        assert!(e <= DP5_BOUND, "dense error {e}");

        // Ends of steps are the step states exactly.
        for s in &dense.steps {
            assert_eq!(dense.at(s.t_end()), Some(*s.x_end()));
            assert_eq!(s.at(s.t_start()), *s.x_start());
        }
        assert_eq!(dense.at(0.0), Some(p.x0));
        assert_eq!(dense.at(-1e-9), None);
        assert_eq!(dense.at(p.t_end + 1e-9), None);
        assert_eq!(dense.at(f64::NAN), None);

        // The same run as stored steps.
        let steps = Dopri5::new(tol)
            .integrate(&p.model, &p.excitation, 0.0, p.x0, p.t_end)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(steps.stats, dense.stats);
        assert_eq!(steps.len(), dense.steps.len() + 1);
    }
}

#[test]
fn dp5_dense_interpolant_is_fourth_order() {
    // With fixed, unrejected steps of h and h/2 (tolerances so loose that
    // every step is accepted, and h_max forcing the size), the midpoint
    // interpolation error of the first step falls by about 2^5 = 32 (local
    // error of the 4th-order interpolant is O(h^5)).
    let p = damped();
    let mid_error = |h: f64| {
        let dense = Dopri5::new(Tolerances::new(1e3, 1e3))
            .with_h0(h)
            .with_h_max(h)
            .integrate_dense(&p.model, &p.excitation, 0.0, p.x0, 4.0 * h)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(dense.stats.rejected, 0);
        let t = 0.5 * h;
        let x = dense.at(t).unwrap_or_default();
        (x - (p.exact)(t)).norm()
    };
    let ratio = mid_error(0.2) / mid_error(0.1);
    eprintln!("damped oscillator: DP5 dense midpoint error ratio h 0.2 -> 0.1: {ratio:.1}");
    assert!((26.0..=38.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn dp5_given_sample_times() {
    let p = damped();
    let times = vec![0.0, 0.0, 0.123, 1.0, 4.56789, 9.999, 10.0];
    let traj = Dopri5::default()
        .with_output(DopriOutput::Times(times.clone()))
        .integrate(&p.model, &p.excitation, 0.0, p.x0, p.t_end)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(traj.t, times);
    for (t, x) in traj.t.iter().zip(&traj.x) {
        assert_abs_diff_eq!(*x, (p.exact)(*t), epsilon = 2e-6);
    }
    assert_eq!(traj.x[0], p.x0);

    let fin = Dopri5::default()
        .integrate_final(&p.model, &p.excitation, 0.0, p.x0, p.t_end)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(traj.x.last(), Some(&fin.x));
    assert_eq!(traj.stats, fin.stats);
}

#[test]
fn dp5_uniform_grid_has_no_sliver_and_ends_on_t_end() {
    let p = decay();
    let traj = Dopri5::default()
        .with_output(DopriOutput::Grid { dt: 0.3 })
        .integrate(&p.model, &p.excitation, 0.0, p.x0, 2.1)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(traj.len(), 8);
    assert_eq!(traj.t[7], 2.1);
    for (i, t) in traj.t[..7].iter().enumerate() {
        assert_eq!(*t, i as f64 * 0.3);
    }
    for (t, x) in traj.t.iter().zip(&traj.x) {
        assert_relative_eq!(*x, (p.exact)(*t), max_relative = 1e-5);
    }
}

#[test]
fn dp5_step_limit_is_an_error_in_every_entry_point() {
    let p = undamped();
    let dp = Dopri5::default().with_max_steps(5);
    let limit = |r: Result<Outcome, IntegrationError>| match r {
        Err(IntegrationError::StepLimit { max_steps: 5, t }) => t,
        other => panic!("expected the step limit, got {other:?}"),
    };
    let run = |d: &Dopri5| d.integrate(&p.model, &p.excitation, 0.0, p.x0, p.t_end);
    let t_last = limit(run(&dp).map(|tr| tr.outcome));
    assert!(t_last > 0.0 && t_last < p.t_end, "{t_last}");
    let fin = dp.integrate_final(&p.model, &p.excitation, 0.0, p.x0, p.t_end);
    assert_eq!(limit(fin.map(|f| f.outcome)), t_last);
    let dense = dp.integrate_dense(&p.model, &p.excitation, 0.0, p.x0, p.t_end);
    assert_eq!(limit(dense.map(|d| d.outcome)), t_last);
    let observed = dp.integrate_observe(&p.model, &p.excitation, 0.0, p.x0, p.t_end, |_| {});
    assert_eq!(limit(observed.map(|f| f.outcome)), t_last);
    let grid = dp.clone().with_output(DopriOutput::Grid { dt: 0.01 });
    assert_eq!(limit(run(&grid).map(|tr| tr.outcome)), t_last);
    // The generic stepper stops at the same accepted step.
    let mut work = Stepper::<2>::work(&dp);
    let (mut t, mut x) = (0.0, p.x0);
    let r = dp.advance_inplace(&p.model, &p.excitation, &mut t, &mut x, p.t_end, &mut work);
    assert_eq!(limit(r.map(|()| Outcome::Reached)), t_last);
    assert_eq!(t, t_last);
    // Enough attempts: the same run reaches the end.
    let enough = run(&Dopri5::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(enough.outcome, Outcome::Reached);
    // No attempt at all is an invalid setting, not a limit.
    assert!(matches!(
        run(&Dopri5::default().with_max_steps(0)),
        Err(IntegrationError::InvalidSetting {
            name: "max_steps",
            ..
        })
    ));
}

#[test]
fn dp5_step_size_bounds() {
    let p = damped();
    // h_min far above what rtol 1e-9 needs.
    let r = Dopri5::new(Tolerances::new(1e-9, 1e-12))
        .with_h_min(0.5)
        .integrate_final(&p.model, &p.excitation, 0.0, p.x0, p.t_end);
    assert!(
        matches!(r, Err(IntegrationError::StepSizeTooSmall { .. })),
        "{r:?}"
    );

    // A span shorter than h_min is one (cut) step, not an error.
    let r = Dopri5::default()
        .with_h_min(0.01)
        .integrate_final(&p.model, &p.excitation, 0.0, p.x0, 1e-3)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.t, 1e-3);

    // h_max bounds every step.
    let traj = Dopri5::default()
        .with_h_max(0.05)
        .integrate(&p.model, &p.excitation, 0.0, p.x0, p.t_end)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(traj
        .t
        .windows(2)
        .all(|w| w[1] - w[0] <= 0.05 * (1.0 + 1e-12)));
    assert!(traj.stats.steps >= 200);
}

#[test]
fn dp5_rejects_invalid_settings() {
    let p = damped();
    let cases: Vec<(Dopri5, &str)> = vec![
        (Dopri5::default().with_rtol(f64::NAN), "rtol"),
        (Dopri5::default().with_rtol(-1e-6), "rtol"),
        (Dopri5::default().with_atol(0.0), "atol"),
        (Dopri5::default().with_atol(f64::INFINITY), "atol"),
        (Dopri5::default().with_h0(0.0), "h0"),
        (Dopri5::default().with_h0(-1e-3), "h0"),
        (Dopri5::default().with_h0(f64::NAN), "h0"),
        (Dopri5::default().with_h_min(-1.0), "h_min"),
        (Dopri5::default().with_h_min(1.0).with_h_max(0.1), "h_min"),
        (Dopri5::default().with_h_max(0.0), "h_max"),
        (Dopri5::default().with_h_max(f64::NAN), "h_max"),
        (
            Dopri5::default().with_output(DopriOutput::Grid { dt: 0.0 }),
            "output.dt",
        ),
        (
            Dopri5::default().with_output(DopriOutput::Grid { dt: f64::NAN }),
            "output.dt",
        ),
        (
            Dopri5::default().with_output(DopriOutput::Times(vec![0.5, 0.2])),
            "output.times",
        ),
        (
            Dopri5::default().with_output(DopriOutput::Times(vec![0.5, 11.0])),
            "output.times",
        ),
        (
            Dopri5::default().with_output(DopriOutput::Times(vec![f64::NAN])),
            "output.times",
        ),
    ];
    for (dp, setting) in cases {
        let r = dp.integrate(&p.model, &p.excitation, 0.0, p.x0, p.t_end);
        match r {
            Err(IntegrationError::InvalidSetting { name, .. }) if name == setting => {}
            other => panic!("{setting}: expected InvalidSetting, got {other:?}"),
        }
    }
    let r = Dopri5::default().integrate_final(&p.model, &p.excitation, 1.0, p.x0, 0.0);
    assert!(matches!(
        r,
        Err(IntegrationError::InvalidSetting { name: "t_end", .. })
    ));
}

/// Asserts that `r` is the `InvalidSetting` error with this name, value
/// (bit for bit, so NaN compares) and reason.
#[track_caller]
fn assert_invalid<T: std::fmt::Debug>(
    r: Result<T, IntegrationError>,
    name: &str,
    value: f64,
    reason: &str,
) {
    match r {
        Err(IntegrationError::InvalidSetting {
            name: n,
            value: v,
            reason: why,
        }) if n == name && v.to_bits() == value.to_bits() && why == reason => {}
        other => panic!("expected `{name}` = {value}: {reason}, got {other:?}"),
    }
}

#[test]
fn invalid_settings_report_name_value_and_reason() {
    let p = damped();
    let (m, e, x0) = (&p.model, &p.excitation, p.x0);

    // RK4: `every` before `dt`, `dt` before the span.
    let rk4 = |r: Rk4, t0: f64, t_end: f64| r.integrate(m, e, t0, x0, t_end);
    let positive = "must be finite and positive";
    assert_invalid(rk4(Rk4::new(0.0), 0.0, 1.0), "dt", 0.0, positive);
    assert_invalid(rk4(Rk4::new(-1e-3), 0.0, 1.0), "dt", -1e-3, positive);
    assert_invalid(rk4(Rk4::new(f64::NAN), 0.0, 1.0), "dt", f64::NAN, positive);
    let inf = f64::INFINITY;
    assert_invalid(rk4(Rk4::new(inf), 0.0, 1.0), "dt", inf, positive);
    let every0 = Rk4::new(0.0).with_every(0);
    assert_invalid(rk4(every0, 0.0, 1.0), "every", 0.0, "must be at least 1");
    let finite = "must be finite";
    assert_invalid(rk4(Rk4::new(0.01), f64::NAN, 1.0), "t0", f64::NAN, finite);
    assert_invalid(rk4(Rk4::new(0.01), -inf, 1.0), "t0", -inf, finite);
    assert_invalid(rk4(Rk4::new(0.01), 0.0, inf), "t_end", inf, finite);
    assert_invalid(
        rk4(Rk4::new(0.01), 0.0, f64::NAN),
        "t_end",
        f64::NAN,
        finite,
    );
    let before = "must not be before t0";
    assert_invalid(rk4(Rk4::new(0.01), 1.0, 0.5), "t_end", 0.5, before);
    let too_small = "too small for the time span";
    assert_invalid(rk4(Rk4::new(1e-300), 0.0, 1e10), "dt", 1e-300, too_small);
    let fin = Rk4::new(0.0).integrate_final(m, e, 0.0, x0, 1.0);
    assert_invalid(fin, "dt", 0.0, positive);
    let obs = Rk4::new(0.01).integrate_observe(m, e, 1.0, x0, 0.5, |_, _| {});
    assert_invalid(obs, "t_end", 0.5, before);

    // DOPRI5: the grid spacing first, then tolerances, controller, step
    // sizes, the span and the sample times.
    let dp = |d: Dopri5, t0: f64, t_end: f64| d.integrate(m, e, t0, x0, t_end);
    let dp5 = Dopri5::default;
    let non_negative = "must be finite and non-negative";
    assert_invalid(
        dp(dp5().with_rtol(-1.0), 0.0, 1.0),
        "rtol",
        -1.0,
        non_negative,
    );
    assert_invalid(
        dp(dp5().with_rtol(inf), 0.0, 1.0),
        "rtol",
        inf,
        non_negative,
    );
    assert_invalid(dp(dp5().with_atol(0.0), 0.0, 1.0), "atol", 0.0, positive);
    assert_invalid(
        dp(dp5().with_atol(f64::NAN), 0.0, 1.0),
        "atol",
        f64::NAN,
        positive,
    );
    let control = |c: StepControl| dp(dp5().with_control(c), 0.0, 1.0);
    let c0 = StepControl::default;
    let unit = "must be in (0, 1]";
    assert_invalid(control(c0().with_safety(0.0)), "control.safety", 0.0, unit);
    assert_invalid(control(c0().with_safety(1.5)), "control.safety", 1.5, unit);
    let nan_min = c0().with_factors(f64::NAN, 10.0);
    assert_invalid(control(nan_min), "control.fac_min", f64::NAN, unit);
    let small_max = c0().with_factors(0.2, 0.5);
    let at_least = "must be finite and at least 1";
    assert_invalid(control(small_max), "control.fac_max", 0.5, at_least);
    let inf_max = c0().with_factors(0.2, inf);
    assert_invalid(control(inf_max), "control.fac_max", inf, at_least);
    let beta = "must be in [0, 0.2)";
    assert_invalid(control(c0().with_beta(0.2)), "control.beta", 0.2, beta);
    assert_invalid(control(c0().with_beta(-0.1)), "control.beta", -0.1, beta);
    assert_invalid(dp(dp5().with_h0(0.0), 0.0, 1.0), "h0", 0.0, positive);
    assert_invalid(dp(dp5().with_h0(inf), 0.0, 1.0), "h0", inf, positive);
    assert_invalid(
        dp(dp5().with_h_min(-1.0), 0.0, 1.0),
        "h_min",
        -1.0,
        non_negative,
    );
    assert_invalid(
        dp(dp5().with_h_min(inf), 0.0, 1.0),
        "h_min",
        inf,
        non_negative,
    );
    let h_max = "must be positive";
    assert_invalid(dp(dp5().with_h_max(0.0), 0.0, 1.0), "h_max", 0.0, h_max);
    let nan_max = dp5().with_h_max(f64::NAN);
    assert_invalid(dp(nan_max, 0.0, 1.0), "h_max", f64::NAN, h_max);
    let above = dp5().with_h_min(1.0).with_h_max(0.1);
    assert_invalid(dp(above, 0.0, 1.0), "h_min", 1.0, "must not exceed h_max");
    assert_invalid(dp(dp5(), f64::NAN, 1.0), "t0", f64::NAN, finite);
    assert_invalid(dp(dp5(), 0.0, inf), "t_end", inf, finite);
    assert_invalid(dp(dp5(), 1.0, 0.5), "t_end", 0.5, before);
    let grid = |dt: f64| dp5().with_output(DopriOutput::Grid { dt });
    assert_invalid(dp(grid(0.0), 0.0, 1.0), "output.dt", 0.0, positive);
    let grid_first = grid(f64::NAN).with_rtol(-1.0);
    assert_invalid(dp(grid_first, 1.0, 0.5), "output.dt", f64::NAN, positive);
    assert_invalid(
        dp(grid(0.1).with_rtol(-1.0), 0.0, 1.0),
        "rtol",
        -1.0,
        non_negative,
    );
    assert_invalid(dp(grid(1e-300), 0.0, 1e10), "output.dt", 1e-300, too_small);
    let times = |t: Vec<f64>| dp5().with_output(DopriOutput::Times(t));
    let within = "sample times must be finite and within [t0, t_end]";
    let decreasing = "sample times must be non-decreasing";
    let bad_times = times(vec![0.5, 2.0]);
    assert_invalid(dp(bad_times, 0.0, 1.0), "output.times", 2.0, within);
    let nan_times = times(vec![f64::NAN]);
    assert_invalid(dp(nan_times, 0.0, 1.0), "output.times", f64::NAN, within);
    let back_times = times(vec![0.5, 0.2]);
    assert_invalid(dp(back_times, 0.0, 1.0), "output.times", 0.2, decreasing);
    let times_late = times(vec![0.5]).with_rtol(-1.0);
    assert_invalid(dp(times_late, 0.0, 1.0), "rtol", -1.0, non_negative);
    let fin = dp5().with_h0(-1.0).integrate_final(m, e, 0.0, x0, 1.0);
    assert_invalid(fin, "h0", -1.0, positive);
    let obs = dp5().integrate_observe(m, e, 0.0, x0, f64::NAN, |_| {});
    assert_invalid(obs, "t_end", f64::NAN, finite);
    let dense = dp5().integrate_dense(m, e, 2.0, x0, 1.0);
    assert_invalid(dense, "t_end", 1.0, before);

    // RODAS4: `validate` in field order (the tolerances shared with
    // DOPRI5, with its messages), then the start and the end.
    let ro = |r: Rodas4, t0: f64, t_end: f64| r.integrate(m, e, t0, x0, t_end);
    let r0 = Rodas4::default;
    let ge0 = "must be finite and >= 0";
    assert_invalid(r0().with_rtol(-1.0).validate(), "rtol", -1.0, non_negative);
    assert_invalid(
        ro(r0().with_rtol(f64::NAN), 0.0, 1.0),
        "rtol",
        f64::NAN,
        non_negative,
    );
    assert_invalid(ro(r0().with_atol(-1.0), 0.0, 1.0), "atol", -1.0, positive);
    assert_invalid(ro(r0().with_atol(inf), 0.0, 1.0), "atol", inf, positive);
    let zeros = r0().with_rtol(0.0).with_atol(0.0);
    assert_invalid(ro(zeros, 0.0, 1.0), "atol", 0.0, positive);
    assert_invalid(ro(r0().with_h_init(-1.0), 0.0, 1.0), "h_init", -1.0, ge0);
    assert_invalid(ro(r0().with_h_init(inf), 0.0, 1.0), "h_init", inf, ge0);
    assert_invalid(ro(r0().with_h_min(-1.0), 0.0, 1.0), "h_min", -1.0, ge0);
    assert_invalid(ro(r0().with_h_min(inf), 0.0, 1.0), "h_min", inf, ge0);
    let h_max = "must be > 0 and >= h_min";
    assert_invalid(ro(r0().with_h_max(0.0), 0.0, 1.0), "h_max", 0.0, h_max);
    let nan_max = r0().with_h_max(f64::NAN);
    assert_invalid(ro(nan_max, 0.0, 1.0), "h_max", f64::NAN, h_max);
    let below = r0().with_h_min(1.0).with_h_max(0.5);
    assert_invalid(ro(below, 0.0, 1.0), "h_max", 0.5, h_max);
    let steps0 = r0().with_max_steps(0);
    assert_invalid(ro(steps0, 0.0, 1.0), "max_steps", 0.0, "must be at least 1");
    assert_invalid(ro(r0(), f64::NAN, 1.0), "t0", f64::NAN, finite);
    assert_invalid(ro(r0(), inf, 1.0), "t0", inf, finite);
    let not_before = "must be finite and not before the start time";
    assert_invalid(ro(r0(), 1.0, 0.5), "t_end", 0.5, not_before);
    assert_invalid(ro(r0(), 0.0, inf), "t_end", inf, not_before);
    assert_invalid(ro(r0(), 0.0, f64::NAN), "t_end", f64::NAN, not_before);
    let at = |times: &[f64]| r0().integrate_at(m, e, x0, times);
    assert_invalid(at(&[]), "times", 0.0, "needs at least one time");
    assert_invalid(at(&[f64::NAN, 1.0]), "t0", f64::NAN, finite);
    assert_invalid(at(&[0.0, 1.0, 0.5]), "t_end", 0.5, not_before);
    assert_invalid(at(&[0.0, 1.0, inf]), "t_end", inf, not_before);
    let mut stepper = r0()
        .stepper(m, e, 1.0, x0)
        .unwrap_or_else(|err| panic!("{err}"));
    assert_invalid(stepper.step(0.5), "t_end", 0.5, not_before);
    assert_invalid(stepper.advance_to(f64::NAN), "t_end", f64::NAN, not_before);

    // The message shows the same three parts.
    let Err(err) = Rk4::new(-1e-3).integrate(m, e, 0.0, x0, 1.0) else {
        panic!("dt = -1e-3 accepted")
    };
    assert_eq!(
        err.to_string(),
        "invalid integration setting `dt` = -1e-3: must be finite and positive"
    );
}

// ---------------------------------------------------------------------------
// Divergence
// ---------------------------------------------------------------------------

#[test]
fn blowup_is_an_error_not_a_panic() {
    let x0 = SVector::from([1.0]);
    let rk4 = Rk4::new(0.01).integrate(&Blowup, &Rest, 0.0, x0, 2.0);
    eprintln!("x' = x^2, RK4: {rk4:?}");
    assert!(
        matches!(
            rk4,
            Err(IntegrationError::NonFinite { component: "s", .. })
                | Err(IntegrationError::StepSizeTooSmall { .. })
        ),
        "{rk4:?}"
    );
    let dp5 = Dopri5::default().integrate(&Blowup, &Rest, 0.0, x0, 2.0);
    eprintln!("x' = x^2, DP5: {:?}", dp5.as_ref().err());
    match dp5 {
        Err(IntegrationError::NonFinite { t, .. })
        | Err(IntegrationError::StepSizeTooSmall { t, .. }) => {
            // It gets stuck at the singularity, not before.
            assert_relative_eq!(t, 1.0, max_relative = 1e-3);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn every_output_ends_exactly_on_t_end() {
    // `t + (t_end - t)` is not always `t_end` in floating point (it is
    // when `t >= t_end / 2`), so short spans far from 0 that one step
    // covers: the last sample and the dense solution must still end on
    // `t_end` exactly.
    let p = damped();
    let mut inexact = 0;
    for k in 1..200 {
        let t0 = 0.1 * f64::from(k) / 7.0;
        let t_end = 3.3 * t0;
        if t0 + (t_end - t0) != t_end {
            inexact += 1;
        }
        let one_step = Dopri5::default().with_h0(1.0);
        let steps = one_step
            .integrate(&p.model, &p.excitation, t0, p.x0, t_end)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(steps.t.last(), Some(&t_end));
        let steps = Dopri5::default()
            .integrate(&p.model, &p.excitation, t0, p.x0, t_end)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(steps.t.last(), Some(&t_end));
        let times = Dopri5::default()
            .with_output(DopriOutput::Times(vec![t0, t_end]))
            .integrate(&p.model, &p.excitation, t0, p.x0, t_end)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(times.t, vec![t0, t_end]);
        assert_eq!(times.x.last(), steps.x.last());
        let dense = Dopri5::default()
            .integrate_dense(&p.model, &p.excitation, t0, p.x0, t_end)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(dense.t_last(), t_end);
        assert_eq!(dense.at(t_end).as_ref(), steps.x.last());
        let rk4 = Rk4::new(0.01)
            .integrate(&p.model, &p.excitation, t0, p.x0, t_end)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(rk4.t.last(), Some(&t_end));
    }
    assert!(inexact > 10, "the loop must exercise the rounding");
}

// ---------------------------------------------------------------------------
// The stepper trait: every method on the same closed forms
// ---------------------------------------------------------------------------

/// Advances the damped oscillator with `method` through the trait, the
/// state alone and with its variational matrix, and returns the largest
/// errors of the state and of `X(t) = [x(t; e1), x(t; e2)]` (the free
/// responses from the unit initial states, by linearity).
fn stepper_errors<S: Stepper<2>>(method: &S) -> (f64, f64, Stats) {
    let p = damped();
    let o = p.model.clone();
    let mut work = method.work();
    let (mut t, mut x) = (0.0, p.x0);
    method
        .advance_inplace(&p.model, &Rest, &mut t, &mut x, p.t_end, &mut work)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(t, p.t_end);
    let state_error = (x - (p.exact)(p.t_end)).amax();

    let mut work = method.work();
    let (mut t, mut x) = (0.0, p.x0);
    let mut phi = SMatrix::<f64, 2, 2>::identity();
    method
        .advance_variational_inplace(
            &p.model, &Rest, &mut t, &mut x, &mut phi, p.t_end, &mut work,
        )
        .unwrap_or_else(|e| panic!("{e}"));
    let exact = SMatrix::<f64, 2, 2>::from_columns(&[
        free_response(&o, 1.0, 0.0, p.t_end),
        free_response(&o, 0.0, 1.0, p.t_end),
    ]);
    let phi_error = (phi - exact).amax().max((x - (p.exact)(p.t_end)).amax());
    (state_error, phi_error, S::stats(&work))
}

/// RK4 at h = 1e-3 (w0 = 2): global error about `t (h w0)^4 w0 / 120`,
/// below 1e-11 over 10 s; the adaptive methods at `rtol = 1e-10`,
/// `atol = 1e-12` keep the global error under 1e-7 (a hundred local
/// tolerances over the few hundred steps of the run).
#[test]
fn every_stepper_matches_the_closed_forms_with_and_without_the_variational_matrix() {
    let tol = Tolerances::new(1e-10, 1e-12);
    let (rk4_x, rk4_phi, rk4_stats) = stepper_errors(&Rk4::new(1e-3));
    let (dp_x, dp_phi, dp_stats) = stepper_errors(&Dopri5::new(tol));
    let (ro_x, ro_phi, ro_stats) = stepper_errors(&Rodas4::new(tol));
    println!(
        "stepper errors: rk4 {rk4_x:.2e}/{rk4_phi:.2e} ({} steps), dopri5 {dp_x:.2e}/{dp_phi:.2e} \
         ({} steps), rodas4 {ro_x:.2e}/{ro_phi:.2e} ({} steps)",
        rk4_stats.steps, dp_stats.steps, ro_stats.steps
    );
    assert!(rk4_x < 1e-11 && rk4_phi < 1e-11);
    assert!(dp_x < 1e-7 && dp_phi < 1e-7);
    assert!(ro_x < 1e-7 && ro_phi < 1e-7);
    assert_eq!(rk4_stats.steps, 10_000);
}

/// The RK4 stepper takes the steps of `Rk4::integrate_final` on the same
/// grid (the last one, landing on `t_end`, may differ in its last bits).
#[test]
fn the_rk4_stepper_follows_the_rk4_grid() {
    let p = forced();
    let rk4 = Rk4::new(1e-2);
    let fin = rk4
        .integrate_final(&p.model, &p.excitation, 0.0, p.x0, p.t_end)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut work = Stepper::<2>::work(&rk4);
    let (mut t, mut x) = (0.0, p.x0);
    rk4.advance_inplace(&p.model, &p.excitation, &mut t, &mut x, p.t_end, &mut work)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(t, p.t_end);
    assert_eq!(work.stats().steps, fin.stats.steps);
    assert_relative_eq!(x, fin.x, max_relative = 1e-13);
}

/// The CSV of a trajectory reads back bit for bit, and tiny or huge
/// values are written with an exponent, not as long decimals.
#[test]
fn trajectory_csv_reads_back_bit_for_bit() {
    let p = forced();
    let mut traj = Rk4::new(1e-2)
        .with_every(7)
        .integrate(&p.model, &p.excitation, 0.0, p.x0, 1.0)
        .unwrap_or_else(|e| panic!("{e}"));
    traj.push(1.5, SVector::from([-4.879400565618164e-143, 1e-300]));
    traj.push(2.0, SVector::from([5e-324, -1.7976931348623157e308]));
    let mut buf = Vec::new();
    traj.write_csv(&mut buf).unwrap_or_else(|e| panic!("{e}"));
    let text = String::from_utf8(buf).unwrap_or_default();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,z,z_dot"));
    let mut n = 0;
    for (line, (t, x)) in lines.zip(traj.t.iter().zip(&traj.x)) {
        let fields: Vec<f64> = line
            .split(',')
            .map(|f| f.parse().unwrap_or(f64::NAN))
            .collect();
        assert_eq!(fields.len(), 3, "{line}");
        assert_eq!(fields[0].to_bits(), t.to_bits(), "{line}");
        assert_eq!(fields[1].to_bits(), x[0].to_bits(), "{line}");
        assert_eq!(fields[2].to_bits(), x[1].to_bits(), "{line}");
        n += 1;
    }
    assert_eq!(n, traj.len());
    assert!(
        text.contains("1.5,-4.879400565618164e-143,1e-300\n"),
        "{text}"
    );
    assert!(
        text.contains("2,5e-324,-1.7976931348623157e308\n"),
        "{text}"
    );
}

/// A run that would store more than `MAX_SAMPLES` samples is refused
/// before any step (no allocation by the caller's count).
#[test]
fn sample_counts_are_bounded() {
    let p = damped();
    let r = Rk4::new(1e-9).integrate(&p.model, &p.excitation, 0.0, p.x0, 1e3);
    assert!(
        matches!(
            r,
            Err(IntegrationError::InvalidSetting { name: "every", .. })
        ),
        "{r:?}"
    );
    let r = Dopri5::default()
        .with_output(DopriOutput::Grid { dt: 1e-9 })
        .integrate(&p.model, &p.excitation, 0.0, p.x0, 1e3);
    assert!(
        matches!(
            r,
            Err(IntegrationError::InvalidSetting {
                name: "output.dt",
                ..
            })
        ),
        "{r:?}"
    );
    // Storing only every 10^5th sample of the same run is accepted
    // (checked on a short span: the bound is on the count, not the span).
    let ok = Rk4::new(1e-3)
        .with_every(100_000)
        .integrate(&p.model, &p.excitation, 0.0, p.x0, 1.0);
    assert!(ok.is_ok());
}

/// A counting wrapper: how many times the integrator sampled the input.
struct Counted<'a> {
    inner: &'a Harmonic,
    calls: std::sync::atomic::AtomicUsize,
}

impl Excitation<1> for Counted<'_> {
    fn sample(&self, t: f64) -> InputSample<1> {
        self.calls
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.inner.sample(t)
    }
}

/// RK4's `advance_inplace` and `advance_variational_inplace` reuse the
/// end sample of a step as the next one's first where the two times are
/// the same number; the steps must stay those of `step_inplace` and
/// `variational_step_inplace` called one by one (the trait's default
/// loops), bit for bit, and the reuse must actually happen.
#[test]
fn rk4_advance_reuses_end_samples_without_changing_a_bit() {
    let p = forced();
    // 0.1 s steps from 0 to 7.3 s: `i dt + dt` and `(i + 1) dt` differ
    // at some steps of this grid, so both branches run.
    let rk4 = Rk4::new(0.1);
    let (t0, t_end) = (0.0, 7.3);
    let by_steps = |variational: bool| {
        let mut work = Stepper::<2>::work(&rk4);
        let (mut t, mut x, mut phi) = (t0, p.x0, SMatrix::<f64, 2, 2>::identity());
        while t < t_end {
            let r = if variational {
                rk4.variational_step_inplace(
                    &p.model,
                    &p.excitation,
                    &mut t,
                    &mut x,
                    &mut phi,
                    t_end,
                    &mut work,
                )
            } else {
                rk4.step_inplace(&p.model, &p.excitation, &mut t, &mut x, t_end, &mut work)
            };
            assert!(r.is_ok());
        }
        (t, x, phi)
    };
    let counted = Counted {
        inner: &p.excitation,
        calls: std::sync::atomic::AtomicUsize::new(0),
    };
    let mut work = Stepper::<2>::work(&rk4);
    let (mut t, mut x) = (t0, p.x0);
    assert!(rk4
        .advance_inplace(&p.model, &counted, &mut t, &mut x, t_end, &mut work)
        .is_ok());
    let (ts, xs, _) = by_steps(false);
    assert_eq!((t, x), (ts, xs));
    let steps = <Rk4 as Stepper<2>>::stats(&work).steps;
    let plain_calls = counted.calls.swap(0, std::sync::atomic::Ordering::Relaxed);
    assert_eq!(steps, 73);
    assert!(
        plain_calls < 3 * steps && plain_calls > 2 * steps,
        "{plain_calls} samples in {steps} steps"
    );

    let mut work = Stepper::<2>::work(&rk4);
    let (mut t, mut x, mut phi) = (t0, p.x0, SMatrix::<f64, 2, 2>::identity());
    assert!(rk4
        .advance_variational_inplace(&p.model, &counted, &mut t, &mut x, &mut phi, t_end, &mut work)
        .is_ok());
    assert_eq!((t, x, phi), by_steps(true));
    let calls = counted.calls.load(std::sync::atomic::Ordering::Relaxed);
    assert_eq!(calls, plain_calls);
}
