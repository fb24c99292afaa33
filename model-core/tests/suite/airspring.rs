//! The thermodynamic air spring against closed-form limits, its
//! conservation laws, an independent describing-function estimate, and
//! the paper's qualitative statements (reported, not assumed).

use std::f64::consts::PI;

use model_core::airspring::{
    amplitude_sweep, dynamic_stiffness, fit_quadratic, frequency_sweep, AirSpring, AirSpringParams,
    DynamicStiffness, GasModel, StiffnessOptions,
};
use model_core::integrate::{Outcome, Rodas4};
use model_core::nalgebra::{SMatrix, SVector};
use model_core::{
    Excitation, Harmonic, InputJacobian, InputSample, LinearMck, Model, ParamError, ParamInfo,
};

fn spring(p: AirSpringParams) -> AirSpring {
    AirSpring::new(p).unwrap_or_else(|e| panic!("{e}"))
}

/// Settings light enough for the test profile.
fn quick() -> StiffnessOptions {
    StiffnessOptions::default()
        .with_samples_per_period(32)
        .with_tolerance(1e-4)
        .with_integrator(
            Rodas4::default()
                .with_rtol(1e-8)
                .with_atol(1e-10)
                .with_max_steps(2_000_000),
        )
}

fn stiffness(s: &AirSpring, x: f64, f: f64, opts: &StiffnessOptions) -> DynamicStiffness {
    match dynamic_stiffness(s, x, f, opts) {
        Ok(d) => {
            assert!(d.converged, "not converged at {f} Hz, {x} m: {d:?}");
            d
        }
        Err(e) => panic!("{f} Hz, {x} m: {e}"),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn adiabatic(orifice_diameter: f64) -> AirSpringParams {
    AirSpringParams {
        orifice_diameter,
        heat_transfer_coefficient: 0.0,
        ..AirSpringParams::default()
    }
}

#[test]
fn the_static_pressure_carries_the_static_load() {
    let p = AirSpringParams::default();
    let s = spring(p);
    let x0 = s.static_state();
    let u0 = InputSample::zero();
    let load = 56_000.0 * 9.81 / 4.0;
    assert!((p.static_pressure() - (101_325.0 + load / 0.2)).abs() < 1e-9);
    assert!((s.force(&x0, &u0) - load).abs() < 1e-8);
    let (pb, pf) = s.pressures(&x0, 0.0);
    assert!(rel(pb, p.static_pressure()) < 1e-14 && rel(pf, p.static_pressure()) < 1e-14);
    // An equilibrium: no flow, no heating, nothing moves.
    assert!(s.rhs(&x0, &u0).abs().max() < 1e-12);
    println!(
        "static pressure {:.1} Pa absolute, {:.1} Pa gauge; masses {:.5} kg, {:.5} kg",
        pb,
        pb - p.atmospheric_pressure,
        x0[0],
        x0[2]
    );
}

#[test]
fn closed_orifice_gives_the_closed_chamber_stiffness() {
    let opts = quick();
    // Adiabatic: n = mu.
    let p = adiabatic(0.0);
    let k_an = p.closed_chamber_stiffness(p.heat_capacity_ratio);
    let d = stiffness(&spring(p), 0.001, 1.0, &opts);
    println!(
        "closed, adiabatic: |K| {:.1} N/m vs mu p A^2 / V + p_g dA/dz = {k_an:.1} N/m, \
         loss angle {:.2e} deg",
        d.magnitude(),
        d.loss_angle_deg()
    );
    assert!(rel(d.magnitude(), k_an) < 1e-3);
    assert!(d.loss_angle_deg().abs() < 1e-3);

    // Polytropic gas model: n = 1.32.
    let p = AirSpringParams {
        gas: GasModel::Polytropic,
        ..adiabatic(0.0)
    };
    let k_an = p.closed_chamber_stiffness(p.polytropic_exponent);
    let d = stiffness(&spring(p), 0.001, 1.0, &opts);
    println!(
        "closed, polytropic: |K| {:.1} N/m vs {k_an:.1} N/m",
        d.magnitude()
    );
    assert!(rel(d.magnitude(), k_an) < 1e-3);

    // With heat transfer: adiabatic far above, isothermal far below the
    // thermal corner 1 / (2 pi 2.3 s) = 0.07 Hz.
    let p = AirSpringParams {
        orifice_diameter: 0.0,
        ..AirSpringParams::default()
    };
    let s = spring(p);
    let high = stiffness(&s, 0.001, 20.0, &opts);
    let low = stiffness(&s, 0.001, 0.0005, &opts);
    let (k_ad, k_iso) = (
        p.closed_chamber_stiffness(1.4),
        p.closed_chamber_stiffness(1.0),
    );
    println!(
        "closed, heat transfer: 20 Hz {:.1} N/m (adiabatic {k_ad:.1}), 0.0005 Hz {:.1} N/m \
         (isothermal {k_iso:.1})",
        high.magnitude(),
        low.magnitude()
    );
    assert!(rel(high.magnitude(), k_ad) < 1e-2);
    assert!(rel(low.magnitude(), k_iso) < 1e-2);
}

#[test]
fn a_very_large_orifice_tends_to_the_combined_volume_stiffness() {
    let opts = quick();
    let p0 = adiabatic(0.0);
    let k_comb = p0.combined_volume_stiffness(p0.heat_capacity_ratio);
    let mut last_angle = f64::INFINITY;
    for d_o in [0.05, 0.1, 0.2] {
        let d = stiffness(&spring(adiabatic(d_o)), 0.002, 1.0, &opts);
        let e = rel(d.magnitude(), k_comb);
        println!(
            "orifice {d_o} m: |K| {:.1} N/m, combined-volume value {k_comb:.1} N/m, \
             difference {:.3} %, loss angle {:.3} deg",
            d.magnitude(),
            100.0 * e,
            d.loss_angle_deg()
        );
        assert!(e < 1e-3);
        assert!(d.loss_angle_deg() < last_angle);
        last_angle = d.loss_angle_deg();
    }
}

#[test]
fn gas_mass_is_conserved() {
    let s = spring(AirSpringParams::default());
    let exc = Harmonic {
        amplitude: 0.02,
        omega: 2.0 * PI,
        phase: -0.5 * PI,
    };
    let x0 = s.static_state();
    let times: Vec<f64> = (0..=200).map(|k| 0.025 * f64::from(k)).collect();
    let tr = Rodas4::default()
        .with_rtol(1e-6)
        .with_atol(1e-9)
        .integrate_at(&s, &exc, x0, &times)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(tr.outcome, Outcome::Reached);
    let m0 = AirSpring::gas_mass(&x0);
    let worst =
        tr.x.iter()
            .map(|x| rel(AirSpring::gas_mass(x), m0))
            .fold(0.0, f64::max);
    let moved =
        tr.x.iter()
            .map(|x| (x[0] - x0[0]).abs())
            .fold(0.0, f64::max);
    println!(
        "gas mass: worst relative drift {worst:.1e} over {} steps; up to {moved:.2e} kg moved",
        tr.stats.steps
    );
    assert!(moved > 1e-3);
    assert!(worst < 1e-14);
}

/// The air spring with the work done on the gas as a fifth state,
/// `w' = -p_b V_b' = p_b A(z) z'`: without heat transfer
/// `U_b + U_f - w` is constant, with or without throttling.
struct WithWork(AirSpring);

impl Model<0, 5, 1> for WithWork {
    type Params = AirSpringParams;
    const NAME: &'static str = "WithWork";
    const DOF_NAMES: [&'static str; 0] = [];
    const STATE_NAMES: [&'static str; 5] = ["m_main", "T_main", "m_res", "T_res", "work"];
    const INPUT_NAMES: [&'static str; 1] = ["z"];
    const PARAMS: &'static [ParamInfo] = AirSpring::PARAMS;
    fn params(&self) -> &AirSpringParams {
        self.0.params()
    }
    fn params_mut(&mut self) -> &mut AirSpringParams {
        self.0.params_mut()
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        self.0.param(name)
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        self.0.set_param(name, value)
    }
    fn rhs(&self, x: &SVector<f64, 5>, u: &InputSample<1>) -> SVector<f64, 5> {
        let inner = self.0.rhs(&x.fixed_rows::<4>(0).into_owned(), u);
        let (pb, _) = self
            .0
            .pressures(&x.fixed_rows::<4>(0).into_owned(), u.value[0]);
        let w = pb * self.0.effective_area(u.value[0]) * u.rate[0];
        SVector::from([inner[0], inner[1], inner[2], inner[3], w])
    }
    fn jacobian(&self, x: &SVector<f64, 5>, u: &InputSample<1>) -> SMatrix<f64, 5, 5> {
        let xi = x.fixed_rows::<4>(0).into_owned();
        let mut j = SMatrix::<f64, 5, 5>::zeros();
        j.fixed_view_mut::<4, 4>(0, 0)
            .copy_from(&self.0.jacobian(&xi, u));
        let (pb, _) = self.0.pressures(&xi, u.value[0]);
        let c = self.0.effective_area(u.value[0]) * u.rate[0];
        j[(4, 0)] = c * pb / xi[0];
        j[(4, 1)] = c * pb / xi[1];
        j
    }
    fn input_jacobian(&self, x: &SVector<f64, 5>, u: &InputSample<1>) -> InputJacobian<5, 1> {
        let xi = x.fixed_rows::<4>(0).into_owned();
        let inner = self.0.input_jacobian(&xi, u);
        let z = u.value[0];
        let (pb, _) = self.0.pressures(&xi, z);
        let a = self.0.effective_area(z);
        let v = self.0.volume_main(z);
        let dpb_dz = pb * a / v;
        let da = self.0.params().area_rate;
        let mut value = SMatrix::<f64, 5, 1>::zeros();
        let mut rate = SMatrix::<f64, 5, 1>::zeros();
        value.fixed_view_mut::<4, 1>(0, 0).copy_from(&inner.value);
        rate.fixed_view_mut::<4, 1>(0, 0).copy_from(&inner.rate);
        value[4] = (dpb_dz * a + pb * da) * u.rate[0];
        rate[4] = pb * a;
        InputJacobian { value, rate }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 5>) -> SMatrix<f64, 0, 0> {
        SMatrix::zeros()
    }
    fn linear_mck(&self, _x: &SVector<f64, 5>, _u: &InputSample<1>) -> LinearMck<0> {
        LinearMck {
            M: SMatrix::zeros(),
            C: SMatrix::zeros(),
            K: SMatrix::zeros(),
        }
    }
    fn energy(&self, x: &SVector<f64, 5>, u: &InputSample<1>) -> f64 {
        self.0.energy(&x.fixed_rows::<4>(0).into_owned(), u) - x[4]
    }
}

#[test]
fn energy_is_conserved_without_heat_transfer() {
    let exc = Harmonic {
        amplitude: 0.02,
        omega: 2.0 * PI * 1.5,
        phase: -0.5 * PI,
    };
    let period = 1.0 / 1.5;
    for d_o in [0.0, 0.014] {
        let m = WithWork(spring(adiabatic(d_o)));
        let x0 = m.0.static_state();
        let x0 = SVector::from([x0[0], x0[1], x0[2], x0[3], 0.0]);
        let times: Vec<f64> = (0..=120).map(|k| period * f64::from(k) / 40.0).collect();
        let tr = Rodas4::default()
            .with_rtol(1e-10)
            .with_atol(1e-12)
            .integrate_at(&m, &exc, x0, &times)
            .unwrap_or_else(|e| panic!("{e}"));
        let e0 = m.energy(&x0, &exc.sample(0.0));
        let mut worst: f64 = 0.0;
        let mut swing: f64 = 0.0;
        for (t, x) in tr.t.iter().zip(&tr.x) {
            worst = worst.max((m.energy(x, &exc.sample(*t)) - e0).abs());
            swing = swing.max(x[4].abs());
        }
        // After three whole cycles: the work done on the gas over the cycles
        // is what the orifice dissipated (zero when it is closed).
        let Some((_, end)) = tr.last() else {
            panic!("empty trajectory")
        };
        println!(
            "orifice {d_o} m, no heat transfer: |U - U0 - W| <= {worst:.2e} J (U0 = {e0:.4e} J, \
             work swing {swing:.1} J); net work over 3 cycles {:.4} J",
            end[4]
        );
        assert!(worst < 1e-9 * e0);
        if d_o == 0.0 {
            assert!(end[4].abs() < 1e-6 * swing);
        } else {
            assert!(end[4] > 1e-3 * swing);
        }
    }
}

#[test]
fn the_flow_regularization_barely_changes_the_stiffness() {
    let opts = quick().with_tolerance(1e-6);
    for (x, f) in [(0.002, 1.0), (0.01, 2.0)] {
        let base = stiffness(&spring(AirSpringParams::default()), x, f, &opts);
        let finer = stiffness(
            &spring(AirSpringParams {
                flow_linear_band: 1e-6,
                ..AirSpringParams::default()
            }),
            x,
            f,
            &opts,
        );
        let dk = rel(base.magnitude(), finer.magnitude());
        let da = (base.loss_angle_deg() - finer.loss_angle_deg()).abs();
        println!(
            "{x} m, {f} Hz: band 1e-5 -> 1e-6 changes |K| by {dk:.1e} and the loss angle by \
             {da:.1e} deg (steps {} -> {})",
            base.stats.steps, finer.stats.steps
        );
        assert!(dk < 1e-4 && da < 1e-2);
    }
}

/// First-harmonic stiffness of the spring with gas exponent `n` and the
/// orifice replaced by its describing function: a linear conductance
/// `G = 1.11285 c / sqrt(P)` for the incompressible law
/// `Q = c sqrt(|dp|)`, `c = C_q(1) A_o sqrt(2 rho)`, at the amplitude `P`
/// of the pressure difference, found by fixed-point iteration. With the
/// capacitances `C = V / (n R T)`:
/// `K = p_g dA/dz + rho A^2 / (C_b + C_f G / (i w C_f + G))`.
fn describing_function_stiffness(p: &AirSpringParams, n: f64, x: f64, f: f64) -> (f64, f64) {
    use model_core::nalgebra::Complex;
    let p0 = p.static_pressure();
    let rt = p.gas_constant * p.ambient_temperature;
    let rho = p0 / rt;
    let (cb, cf) = (p.volume_main / (n * rt), p.volume_reservoir / (n * rt));
    let c = 0.6001 * p.orifice_area() * (2.0 * rho).sqrt();
    let w = 2.0 * PI * f;
    let iw = Complex::new(0.0, w);
    let a = p.area;
    let mut big_p: f64 = 1e3;
    let mut k = Complex::new(0.0, 0.0);
    for _ in 0..200 {
        let g = 1.11285 * c / big_p.sqrt();
        let g = Complex::new(g, 0.0);
        let gas = rho * a * a / (cb + cf * g / (iw * cf + g));
        k = gas + (p0 - p.atmospheric_pressure) * p.area_rate;
        // p_b = gas x / A; p_b - p_f = p_b i w C_f / (i w C_f + G).
        let pb = gas * x / a;
        let next = (pb * iw * cf / (iw * cf + g)).norm();
        big_p = 0.5 * (big_p + next);
    }
    (k.norm(), k.arg().to_degrees())
}

#[test]
fn the_simulation_agrees_with_a_describing_function_estimate() {
    // Without heat transfer the energy balance has no periodic state (the
    // throttling heats the gas for ever); the polytropic model with
    // n = mu is its loss-free counterpart.
    let opts = quick();
    let p = AirSpringParams {
        gas: GasModel::Polytropic,
        polytropic_exponent: 1.4,
        ..AirSpringParams::default()
    };
    let s = spring(p);
    for (x, f) in [
        (0.005, 0.5),
        (0.005, 1.0),
        (0.01, 1.0),
        (0.02, 1.0),
        (0.01, 2.0),
    ] {
        let d = stiffness(&s, x, f, &opts);
        let (k_df, ang_df) = describing_function_stiffness(&p, 1.4, x, f);
        println!(
            "polytropic 1.4, {x} m {f} Hz: simulated |K| {:.0} N/m, {:.1} deg; describing function \
             {k_df:.0} N/m, {ang_df:.1} deg",
            d.magnitude(),
            d.loss_angle_deg()
        );
        assert!(rel(d.magnitude(), k_df) < 0.03);
        assert!((d.loss_angle_deg() - ang_df).abs() < 2.5);
    }
}

#[test]
fn frequency_sweep_limits_and_the_papers_statements() {
    let p = AirSpringParams::default();
    let s = spring(p);
    let x = 0.01;
    let freqs = [0.05, 0.3, 1.5, 3.0];
    let r = frequency_sweep(&s, x, &freqs, &quick()).unwrap_or_else(|e| panic!("{e}"));
    let k: Vec<f64> = r.iter().map(DynamicStiffness::magnitude).collect();
    for d in &r {
        println!(
            "{x} m, {:5} Hz: |K| {:9.0} N/m, loss angle {:5.2} deg",
            d.frequency_hz,
            d.magnitude(),
            d.loss_angle_deg()
        );
    }
    let change = |i: usize, j: usize| 100.0 * (k[j] - k[i]) / k[i];
    println!(
        "paper: little change over 0-0.3 Hz and 1.5-3 Hz, strong over 0.3-1.5 Hz; model at \
         {x} m: 0.05-0.3 Hz {:+.1} %, 0.3-1.5 Hz {:+.1} %, 1.5-3 Hz {:+.1} %",
        change(0, 1),
        change(1, 2),
        change(2, 3)
    );
    // Independent limits: at 0.05 Hz between the isothermal and the
    // adiabatic combined volume; never above the closed main chamber.
    assert!(k[0] > p.combined_volume_stiffness(1.0) && k[0] < p.combined_volume_stiffness(1.4));
    assert!(k[3] < p.closed_chamber_stiffness(1.4));
    assert!(k.windows(2).all(|w| w[1] > w[0]));

    let amps = [0.002, 0.005, 0.01, 0.02];
    let r = amplitude_sweep(&s, 1.0, &amps, &quick()).unwrap_or_else(|e| panic!("{e}"));
    let line: Vec<String> = r
        .iter()
        .map(|d| format!("{} mm: {:.0} N/m", 1e3 * d.amplitude, d.magnitude()))
        .collect();
    println!(
        "paper: amplitude dependence at 1 Hz; model: {}",
        line.join(", ")
    );
    // The orifice's conductance falls with the pressure amplitude, so the
    // stiffness rises with the amplitude (the describing-function test
    // checks the size of the effect).
    assert!(r.windows(2).all(|w| w[1].magnitude() > w[0].magnitude()));
}

#[test]
fn quadratic_fit_at_2_hz() {
    let s = spring(AirSpringParams::default());
    let amps = [0.002, 0.006, 0.01, 0.014, 0.018];
    let r = amplitude_sweep(&s, 2.0, &amps, &quick()).unwrap_or_else(|e| panic!("{e}"));
    let k: Vec<f64> = r.iter().map(DynamicStiffness::magnitude).collect();
    let fit = fit_quadratic(&amps, &k).unwrap_or_else(|e| panic!("{e}"));
    print!("{}", fit.report());
    let (best, diff) = fit.closest_reading();
    println!(
        "closest Eq. 7 reading: X in {}, RMS difference {diff:.3e} N/m",
        best.unit()
    );
    // The least-squares residuals are orthogonal to 1, X and X^2.
    for pow in 0..3 {
        let dot: f64 = fit
            .residuals
            .iter()
            .zip(&amps)
            .map(|(r, x)| r * x.powi(pow))
            .sum();
        let scale: f64 = k.iter().zip(&amps).map(|(k, x)| k * x.powi(pow)).sum();
        assert!(dot.abs() < 1e-10 * scale, "{pow}: {dot:e}");
    }
    assert!(fit.rms_residual() < 0.05 * fit.c0);
}

#[test]
fn the_orifice_makes_the_spring_stiff_for_an_explicit_method() {
    use model_core::integrate::Dopri5;
    let s = spring(AirSpringParams::default());
    let exc = Harmonic {
        amplitude: 0.01,
        omega: 2.0 * PI * 0.05,
        phase: -0.5 * PI,
    };
    let x0 = s.static_state();
    // Eigenvalues of the Jacobian at rest: the orifice mode is the stiff one.
    let lam = s
        .jacobian(&x0, &InputSample::zero())
        .complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max);
    let t_end = 20.0;
    let implicit = Rodas4::default()
        .with_rtol(1e-6)
        .with_atol(1e-9)
        .integrate(&s, &exc, 0.0, x0, t_end)
        .unwrap_or_else(|e| panic!("{e}"));
    let explicit = Dopri5::default()
        .with_rtol(1e-6)
        .with_atol(1e-9)
        .with_max_steps(1_000_000)
        .integrate(&s, &exc, 0.0, x0, t_end)
        .unwrap_or_else(|e| panic!("{e}"));
    println!(
        "one period at 0.05 Hz, 10 mm: largest |eigenvalue| at rest {lam:.0} 1/s; RODAS4 {} \
         steps ({} rejected), DOPRI5 {} steps ({} rejected)",
        implicit.stats.steps,
        implicit.stats.rejected,
        explicit.stats.steps,
        explicit.stats.rejected
    );
    assert!(5 * implicit.stats.steps < explicit.stats.steps);
}
