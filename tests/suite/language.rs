//! Features of the model language, each checked against hand-written
//! equations.

use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{InputSample, Model};

carbody::vehicle_model! {
    /// Two bogies (bounce, pitch) under one beam, on four wheel inputs:
    /// exercises tuple index variables that stand for DOFs and inputs,
    /// a cartesian product with a numeric index, and derived quantities.
    pub struct TwoBogies {
        params {
            /// bogie mass [kg]
            m_b: f64 = 3000.0,
            /// bogie pitch inertia [kg m^2]
            j_b: f64 = 2500.0,
            /// beam mass [kg]
            m_c: f64 = 40000.0,
            /// primary stiffness per wheel [N/m]
            k_p: f64 = 1.2e6,
            /// primary damping per wheel [N s/m]
            c_p: f64 = 1.5e4,
            /// secondary stiffness per bogie [N/m]
            k_s: f64 = 4e5,
            /// half wheelbase [m]
            l_b: f64 = 1.25,
        }
        derived {
            /// twice the secondary stiffness, split over two springs
            k_half = 0.5 * k_s,
        }
        inputs { z_t1, z_t2, z_t3, z_t4 }
        dofs { z_b1: m_b, phi_b1: j_b, z_b2: m_b, phi_b2: j_b, z_c: m_c }
        elements {
            primary[(zb, pb, zf, zr) = (z_b1, phi_b1, z_t1, z_t2), (z_b2, phi_b2, z_t3, z_t4); end = -1.0, 1.0]:
                spring_damper(k_p, c_p, zb + end * l_b * pb - (0.5 - 0.5 * end) * zf - (0.5 + 0.5 * end) * zr),
            secondary[zb = z_b1, z_b2] * 2: spring(k_half, z_c - zb),
        }
    }
}

/// The same equations by hand.
fn hand(p: &TwoBogiesParams, x: &[f64; 10], u: &[f64; 4], ud: &[f64; 4]) -> [f64; 10] {
    let (zb, pb, zc) = ([x[0], x[2]], [x[1], x[3]], x[4]);
    let (zbd, pbd, _zcd) = ([x[5], x[7]], [x[6], x[8]], x[9]);
    let mut acc = [0.0; 5];
    let mut fc = 0.0;
    for i in 0..2 {
        let (front, rear) = (2 * i, 2 * i + 1);
        // end = -1 uses the front input, end = +1 the rear one.
        let d_f = zb[i] - p.l_b * pb[i] - u[front];
        let v_f = zbd[i] - p.l_b * pbd[i] - ud[front];
        let d_r = zb[i] + p.l_b * pb[i] - u[rear];
        let v_r = zbd[i] + p.l_b * pbd[i] - ud[rear];
        let f_f = p.k_p * d_f + p.c_p * v_f;
        let f_r = p.k_p * d_r + p.c_p * v_r;
        let f_s = p.k_s * (zc - zb[i]);
        acc[2 * i] = (-f_f - f_r + f_s) / p.m_b;
        acc[2 * i + 1] = (p.l_b * f_f - p.l_b * f_r) / p.j_b;
        fc -= f_s;
    }
    acc[4] = fc / p.m_c;
    [
        x[5], x[6], x[7], x[8], x[9], acc[0], acc[1], acc[2], acc[3], acc[4],
    ]
}

#[test]
fn tuple_indices_expand_to_the_hand_written_equations() {
    let m = TwoBogies::default();
    assert_eq!(TwoBogies::NE, 6);
    assert_eq!(
        TwoBogies::ELEMENT_NAMES[0],
        "primary[zb=z_b1,pb=phi_b1,zf=z_t1,zr=z_t2;end=-1]"
    );
    for k in 0..20 {
        let s = f64::from(k);
        let x: [f64; 10] = std::array::from_fn(|i| 0.01 * (0.7 * s + i as f64).sin());
        let u: [f64; 4] = std::array::from_fn(|i| 0.005 * (1.3 * s + i as f64).cos());
        let ud: [f64; 4] = std::array::from_fn(|i| 0.05 * (0.4 * s - i as f64).sin());
        let got = m.rhs(
            &SVector::from(x),
            &InputSample::new(SVector::from(u), SVector::from(ud)),
        );
        let want = hand(&m.params, &x, &u, &ud);
        for i in 0..10 {
            assert!(
                (got[i] - want[i]).abs() <= 1e-12 * want[i].abs().max(1e-3),
                "row {i}: {} vs {}",
                got[i],
                want[i]
            );
        }
    }
}

#[test]
fn the_stiffness_matrix_of_a_conservative_model_is_symmetric() {
    let m = TwoBogies::default();
    let mck = m.linear_mck(&SVector::zeros(), &InputSample::zero());
    assert!((mck.K - mck.K.transpose()).abs().max() < 1e-9 * mck.K.abs().max());
    assert!((mck.C - mck.C.transpose()).abs().max() < 1e-9 * mck.C.abs().max());
}

carbody::vehicle_model! {
    /// A pendulum: nonlinear deflections (sin, cos) and a user force law.
    pub struct Pendulum {
        params {
            /// mass [kg]
            m: f64 = 2.0,
            /// length [m]
            l: f64 = 0.5,
            /// gravity [m/s^2]
            g: f64 = 9.81,
            /// cubic damping coefficient [N s^3/m^3]
            c3: f64 = 0.3,
            /// spring stiffness at the bob [N/m]
            k: f64 = 40.0,
        }
        inputs {}
        dofs { /// angle [rad]
            phi: m * l * l }
        elements {
            /// gravity: a constant force m g along the bob's height
            gravity: law(|d, v| m * g + 0.0 * d * v, l * (1.0 - phi.cos())),
            /// horizontal spring at the bob
            spring: spring(k, l * phi.sin()),
            /// cubic damper on the horizontal velocity
            damper: law(|d, v| c3 * v.powi(3) + 0.0 * d, l * phi.sin()),
        }
    }
}

#[test]
fn nonlinear_deflections_differentiate_correctly() {
    let m = Pendulum::default();
    let p = m.params;
    for k in 0..20 {
        let phi = -1.2 + 0.12 * f64::from(k);
        let phid = 0.8 - 0.1 * f64::from(k);
        let x = SVector::from([phi, phid]);
        let got = m.rhs(&x, &InputSample::zero());
        // Virtual work, Q = -f dd/dphi: gravity f = m g on h = l (1 - cos phi)
        // restores, Q = -m g l sin(phi).
        let q_gravity = -p.m * p.g * p.l * phi.sin();
        let xs = p.l * phi.sin();
        let vs = p.l * phi.cos() * phid;
        let q_spring = -p.k * xs * p.l * phi.cos();
        let q_damper = -p.c3 * vs.powi(3) * p.l * phi.cos();
        let want = (q_gravity + q_spring + q_damper) / (p.m * p.l * p.l);
        assert!(
            (got[1] - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{} vs {want}",
            got[1]
        );
        // And the Jacobian against central differences.
        let j = m.jacobian(&x, &InputSample::zero());
        for c in 0..2 {
            let h = 1e-6;
            let mut xp = x;
            xp[c] += h;
            let mut xm = x;
            xm[c] -= h;
            let fd =
                (m.rhs(&xp, &InputSample::zero()) - m.rhs(&xm, &InputSample::zero())) / (2.0 * h);
            assert!((j.column(c) - fd).abs().max() < 1e-6 * fd.abs().max().max(1.0));
        }
    }
}

/// A Maxwell element (spring `k` in series with damper `c`) as a stateful
/// element: the internal state `s` is the damper's stroke.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Maxwell {
    k: f64,
    c: f64,
}

impl Default for Maxwell {
    fn default() -> Self {
        Self { k: 5e4, c: 2e3 }
    }
}

impl carbody::model_core::StatefulElement<1> for Maxwell {
    fn rest_state(&self) -> SVector<f64, 1> {
        SVector::from([0.0])
    }
    fn force(&self, s: &SVector<f64, 1>, d: f64, _v: f64) -> f64 {
        self.k * (d - s[0])
    }
    fn force_partials(
        &self,
        _s: &SVector<f64, 1>,
        _d: f64,
        _v: f64,
    ) -> carbody::model_core::ForcePartials<1> {
        carbody::model_core::ForcePartials {
            ds: SVector::from([-self.k]),
            dd: self.k,
            dv: 0.0,
        }
    }
    fn state_rate(&self, s: &SVector<f64, 1>, d: f64, _v: f64) -> SVector<f64, 1> {
        SVector::from([self.k * (d - s[0]) / self.c])
    }
    fn state_partials(
        &self,
        _s: &SVector<f64, 1>,
        _d: f64,
        _v: f64,
    ) -> carbody::model_core::StatePartials<1> {
        carbody::model_core::StatePartials {
            ds: carbody::model_core::nalgebra::SMatrix::from([[-self.k / self.c]]),
            dd: SVector::from([self.k / self.c]),
            dv: SVector::from([0.0]),
        }
    }
}

carbody::vehicle_model! {
    /// A beam on two Maxwell mounts (bounce and pitch), base-excited.
    pub struct MaxwellBeam {
        params {
            /// mass [kg]
            m: f64 = 1000.0,
            /// pitch inertia [kg m^2]
            j: f64 = 800.0,
            /// half span [m]
            l: f64 = 1.5,
            /// parallel spring per mount [N/m]
            k: f64 = 2e4,
        }
        inputs { /// base [m]
            base }
        dofs { z: m, phi: j }
        externals {
            /// the series spring-damper of each mount
            mount_model: Maxwell { stroke },
        }
        elements {
            mount[side = -1.0, 1.0]: stateful(mount_model, z + side * l * phi - base),
            spring[side = -1.0, 1.0]: spring(k, z + side * l * phi - base),
        }
    }
}

#[test]
fn stateful_elements_carry_internal_states_and_their_jacobian() {
    let m = MaxwellBeam::default();
    assert_eq!(MaxwellBeam::NX, 6);
    assert_eq!(
        MaxwellBeam::STATE_NAMES,
        [
            "z",
            "phi",
            "z_dot",
            "phi_dot",
            "mount.0.stroke",
            "mount.1.stroke"
        ]
    );
    let (mk, mc) = (m.mount_model.k, m.mount_model.c);
    let p = m.params;
    let x = SVector::from([0.01, -0.004, 0.1, 0.05, 0.002, -0.001]);
    let u = InputSample::new(SVector::from([0.003]), SVector::from([0.02]));
    let f = m.rhs(&x, &u);
    // By hand.
    let mut fz = 0.0;
    let mut fphi = 0.0;
    let mut srate = [0.0; 2];
    for (i, side) in [-1.0, 1.0].iter().enumerate() {
        let d = x[0] + side * p.l * x[1] - 0.003;
        let fm = mk * (d - x[4 + i]);
        let fs = p.k * d;
        fz -= fm + fs;
        fphi -= (fm + fs) * side * p.l;
        srate[i] = fm / mc;
    }
    let want = [x[2], x[3], fz / p.m, fphi / p.j, srate[0], srate[1]];
    for i in 0..6 {
        assert!(
            (f[i] - want[i]).abs() <= 1e-12 * want[i].abs().max(1e-6),
            "row {i}: {} vs {}",
            f[i],
            want[i]
        );
    }
    // Jacobian and input Jacobian against central differences.
    let j = m.jacobian(&x, &u);
    for c in 0..6 {
        let h = 1e-7;
        let mut xp = x;
        xp[c] += h;
        let mut xm = x;
        xm[c] -= h;
        let fd = (m.rhs(&xp, &u) - m.rhs(&xm, &u)) / (2.0 * h);
        assert!(
            (j.column(c) - fd).abs().max() <= 1e-6 * fd.abs().max().max(1.0),
            "column {c}"
        );
    }
    let ju = m.input_jacobian(&x, &u);
    let h = 1e-7;
    let up = InputSample::new(SVector::from([0.003 + h]), SVector::from([0.02]));
    let um = InputSample::new(SVector::from([0.003 - h]), SVector::from([0.02]));
    let fd = (m.rhs(&x, &up) - m.rhs(&x, &um)) / (2.0 * h);
    assert!((ju.value.column(0) - fd).abs().max() <= 1e-6 * fd.abs().max());
    // At rest the internal states take the element's rest values.
    assert_eq!(m.rest_state(), SVector::<f64, 6>::zeros());
    // The stiffness with the strokes held: both springs of each mount.
    let mck = m.linear_mck(&x, &u);
    assert!((mck.K[(0, 0)] - 2.0 * (mk + p.k)).abs() < 1e-6);
}

carbody::vehicle_model! {
    /// A mass on one air spring with its damper: `k d + a d^2 + c d'`.
    pub struct AirMount {
        params {
            /// mass [kg]
            m: f64 = 1500.0,
            /// stiffness [N/m]
            k: f64 = 2.0e5,
            /// quadratic coefficient [N/m^2]
            q: f64 = 3.0e6,
            /// damping [N s/m]
            c: f64 = 4.0e3,
        }
        inputs { /// base [m]
            base }
        dofs { /// mass [m]
            z: m }
        elements {
            mount: quadratic_spring_damper(k, q, c, z - base),
        }
    }
}

#[test]
fn a_quadratic_spring_damper_is_the_quadratic_spring_and_the_damper() {
    let model = AirMount::new(AirMountParams::default());
    let p = model.params;
    for (z, zd, u, ud) in [
        (0.01, -0.2, 0.003, 0.1),
        (-0.03, 0.5, 0.01, -0.4),
        (0.0, 0.0, 0.02, 0.0),
    ] {
        let x = SVector::from([z, zd]);
        let s = InputSample::new(SVector::from([u]), SVector::from([ud]));
        let (d, v) = (z - u, zd - ud);
        let f = p.k * d + p.q * d * d + p.c * v;
        let acc = model.rhs(&x, &s)[1];
        assert!((acc + f / p.m).abs() <= 1e-12 * (f / p.m).abs().max(1e-12));
        // Jacobian: d acc / dz = -(k + 2 q d) / m, d acc / dz' = -c / m.
        let j = model.jacobian(&x, &s);
        let kz = -(p.k + 2.0 * p.q * d) / p.m;
        assert!((j[(1, 0)] - kz).abs() <= 1e-12 * kz.abs());
        assert!((j[(1, 1)] + p.c / p.m).abs() <= 1e-12 * p.c / p.m);
        // Energy: kinetic plus k d^2 / 2 + q d^3 / 3 (the damper stores none).
        let e = 0.5 * p.m * zd * zd + 0.5 * p.k * d * d + p.q * d * d * d / 3.0;
        assert!((model.energy(&x, &s) - e).abs() <= 1e-12 * e.abs().max(1e-9));
    }
}

carbody::vehicle_model! {
    /// A damped Mathieu oscillator: the stiffness follows the input.
    pub struct Mathieu {
        params { m: f64 = 2.0, k0: f64 = 50.0, c: f64 = 0.3 }
        inputs { u }
        dofs { x: m }
        elements {
            spring: spring(k0 * (1.0 + u), x),
            damper: damper(c, x),
        }
    }
}

#[test]
fn a_parametric_stiffness_gives_the_mathieu_equation_and_its_energy() {
    let m = Mathieu::default();
    let p = m.params;
    for k in 0..12 {
        let (x, v) = (-0.3 + 0.05 * f64::from(k), 0.7 - 0.11 * f64::from(k));
        let (u, ud) = (0.4 * (f64::from(k) * 0.7).sin(), 1.3 - 0.2 * f64::from(k));
        let s = InputSample {
            value: SVector::from([u]),
            rate: SVector::from([ud]),
        };
        let st = SVector::from([x, v]);
        // m x'' + c x' + k0 (1 + u) x = 0
        let want = -(p.k0 * (1.0 + u) * x + p.c * v) / p.m;
        let got = m.rhs(&st, &s);
        assert_eq!(got[0], v);
        assert!(
            (got[1] - want).abs() <= 1e-13 * want.abs().max(1.0),
            "{} vs {want}",
            got[1]
        );
        let e = 0.5 * p.m * v * v + 0.5 * p.k0 * (1.0 + u) * x * x;
        assert!((m.energy(&st, &s) - e).abs() <= 1e-13 * e.max(1.0));
        let j = m.jacobian(&st, &s);
        assert!((j[(1, 0)] + p.k0 * (1.0 + u) / p.m).abs() <= 1e-13 * p.k0);
        assert!((j[(1, 1)] + p.c / p.m).abs() <= 1e-15);
        // The input enters the stiffness, not the deflection: no rate term.
        let ju = m.input_jacobian(&st, &s);
        assert!((ju.value[(1, 0)] + p.k0 * x / p.m).abs() <= 1e-13 * p.k0);
        assert_eq!(ju.rate[(1, 0)], 0.0);
    }
}

carbody::vehicle_model! {
    /// A forced Duffing oscillator with a quadratic term.
    pub struct Duffing {
        params {
            m: f64 = 1.5, k: f64 = 20.0, k2: f64 = -3.0, k3: f64 = 400.0,
            c: f64 = 0.2, f0: f64 = 7.0,
        }
        inputs { w }
        dofs { x: m }
        elements {
            drive: force(f0 * w, x),
            spring: polynomial_spring([k, k2, k3], x),
            damper: damper(c, x),
        }
    }
}

#[test]
fn a_forced_duffing_oscillator_has_its_closed_form_rhs_and_energy() {
    let m = Duffing::default();
    let p = m.params;
    for k in 0..12 {
        let (x, v) = (-0.25 + 0.045 * f64::from(k), -0.4 + 0.09 * f64::from(k));
        let w = (0.9 * f64::from(k)).cos();
        let s = InputSample {
            value: SVector::from([w]),
            rate: SVector::from([0.3]),
        };
        let st = SVector::from([x, v]);
        // m x'' + c x' + k x + k2 x^2 + k3 x^3 = f0 w
        let spring = p.k * x + p.k2 * x * x + p.k3 * x.powi(3);
        let want = (p.f0 * w - spring - p.c * v) / p.m;
        let got = m.rhs(&st, &s);
        assert!(
            (got[1] - want).abs() <= 1e-13 * want.abs().max(1.0),
            "{} vs {want}",
            got[1]
        );
        let e =
            0.5 * p.m * v * v + p.k * x * x / 2.0 + p.k2 * x.powi(3) / 3.0 + p.k3 * x.powi(4) / 4.0;
        assert!((m.energy(&st, &s) - e).abs() <= 1e-13 * e.abs().max(1.0));
        let dk = p.k + 2.0 * p.k2 * x + 3.0 * p.k3 * x * x;
        let j = m.jacobian(&st, &s);
        assert!((j[(1, 0)] + dk / p.m).abs() <= 1e-12 * dk.abs().max(1.0));
        let ju = m.input_jacobian(&st, &s);
        assert!((ju.value[(1, 0)] - p.f0 / p.m).abs() <= 1e-14);
        assert_eq!(ju.rate[(1, 0)], 0.0);
        let f = m.element_forces(&st, &s);
        assert!((f[0] - p.f0 * w).abs() <= 1e-14);
        assert!((f[1] - spring).abs() <= 1e-13 * spring.abs().max(1.0));
    }
}

carbody::vehicle_model! {
    /// Bump stops: both ways, and one-sided ones at other gaps.
    pub struct Stops {
        params { m: f64 = 1.0, kb: f64 = 1000.0, gap: f64 = 0.05, gu: f64 = 0.02, gl: f64 = 0.08 }
        dofs { y: m }
        elements {
            both: bump_stop(kb, gap, y),
            upper: bump_stop_upper(2.0 * kb, gu, y),
            lower: bump_stop_lower(3.0 * kb, gl, y),
        }
    }
}

#[test]
fn bump_stops_act_beyond_their_gaps_with_the_jacobian_of_each_side() {
    let m = Stops::default();
    let p = m.params;
    let ramp = |x: f64| x.max(0.0);
    for k in 0..40 {
        // Never exactly at a kink.
        let y = -0.15 + 0.0077 * f64::from(k);
        let st = SVector::from([y, 0.0]);
        let s = InputSample::zero();
        let both = p.kb * ramp(y.abs() - p.gap) * y.signum();
        let upper = 2.0 * p.kb * ramp(y - p.gu);
        let lower = -3.0 * p.kb * ramp(-y - p.gl);
        let want = -(both + upper + lower) / p.m;
        let got = m.rhs(&st, &s)[1];
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "y = {y}: {got} vs {want}"
        );
        let f = m.element_forces(&st, &s);
        assert!(
            (f[0] - both).abs() <= 1e-12
                && (f[1] - upper).abs() <= 1e-12
                && (f[2] - lower).abs() <= 1e-12
        );
        let e = 0.5 * p.kb * ramp(y.abs() - p.gap).powi(2)
            + p.kb * ramp(y - p.gu).powi(2)
            + 1.5 * p.kb * ramp(-y - p.gl).powi(2);
        assert!((m.energy(&st, &s) - e).abs() <= 1e-12 * e.max(1.0));
        let stiff = p.kb * f64::from(u8::from(y.abs() > p.gap))
            + 2.0 * p.kb * f64::from(u8::from(y > p.gu))
            + 3.0 * p.kb * f64::from(u8::from(-y > p.gl));
        let j = m.jacobian(&st, &s);
        assert!(
            (j[(1, 0)] + stiff / p.m).abs() <= 1e-9,
            "y = {y}: {} vs {}",
            j[(1, 0)],
            -stiff
        );
    }
}

carbody::vehicle_model! {
    /// A hardening law with its potential.
    pub struct Hardening {
        params { m: f64 = 1.0, k: f64 = 30.0, k3: f64 = 500.0, c: f64 = 0.4 }
        dofs { x: m }
        elements {
            spring: law(
                |d, v| k * d + k3 * d.powi(3) + c * v,
                2.0 * x,
                potential = |d| 0.5 * k * d.powi(2) + 0.25 * k3 * d.powi(4)
            ),
        }
    }
}

#[test]
fn the_potential_of_a_law_enters_the_energy_and_is_the_integral_of_its_conservative_part() {
    let m = Hardening::default();
    let p = m.params;
    for k in 0..10 {
        let x = -0.2 + 0.043 * f64::from(k);
        let s = InputSample::zero();
        let d = 2.0 * x;
        let v_pot = 0.5 * p.k * d * d + 0.25 * p.k3 * d.powi(4);
        let e = m.energy(&SVector::from([x, 0.0]), &s);
        assert!((e - v_pot).abs() <= 1e-13 * v_pot.max(1.0));
        // dV/dd = f(d, 0): central differences of the energy over the
        // deflection (d = 2 x) against the element force at rest.
        let h = 1e-6;
        let ep = m.energy(&SVector::from([x + h, 0.0]), &s);
        let em = m.energy(&SVector::from([x - h, 0.0]), &s);
        let dv_dd = (ep - em) / (2.0 * h) / 2.0;
        let f0 = m.element_forces(&SVector::from([x, 0.0]), &s)[0];
        assert!(
            (dv_dd - f0).abs() <= 1e-6 * f0.abs().max(1.0),
            "{dv_dd} vs {f0}"
        );
    }
}

#[test]
fn parameters_serialize_and_a_missing_field_takes_its_default() {
    let p = DuffingParams {
        k3: 123.0,
        ..DuffingParams::default()
    };
    let json = serde_json::to_string(&p).expect("serializes");
    let back: DuffingParams = serde_json::from_str(&json).expect("deserializes");
    assert_eq!(back, p);
    let partial: DuffingParams = serde_json::from_str(r#"{"k": 1.5}"#).expect("deserializes");
    assert_eq!(partial.k, 1.5);
    assert_eq!(partial.k3, DuffingParams::default().k3);
    assert!(serde_json::from_str::<DuffingParams>(r#"{"kk": 1.0}"#).is_err());
}
