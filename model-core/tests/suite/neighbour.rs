//! `floquet_from_neighbour` (a case continued from its solved neighbour by
//! quasi-Newton iterations on plain period maps) against `floquet_with`
//! (a transient, then Newton with the variational equations), on a
//! base-excited Duffing oscillator, a model of neither the paper nor the
//! crate.

use model_core::analysis::{
    floquet_from_neighbour, floquet_with, stability_chart, FloquetAnalysis, FloquetOptions,
    Neighbour,
};
use model_core::nalgebra::{SMatrix, SVector};
use model_core::Harmonic;

model_macros::vehicle_model! {
    crate = model_core;
    /// A mass on a hardening spring and a damper to a moving base.
    pub struct Duffing {
        params {
            m: f64 = 10.0,
            k: f64 = 4.0e3,
            k3: f64 = 1.0e6,
            c: f64 = 40.0,
        }
        inputs { base, }
        dofs { x: m, }
        elements {
            spring: polynomial_spring([k, 0.0, k3], x - base),
            damper: damper(c, x - base),
        }
    }
}

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    r.unwrap_or_else(|e| panic!("{e}"))
}

/// The bound on the distance between two starts that both meet the
/// shooting tolerance: `G(x) = P(x) - x` is at most `tol s` at each
/// (`s` the orbit's scale), so `|x1 - x2| <= |(M - I)^-1| 2 tol s` to
/// first order; twice that for the second-order terms and the rounding.
fn start_bound(a: &FloquetAnalysis<2>, tolerance: f64) -> f64 {
    let inverse = (a.orbit.monodromy - SMatrix::<f64, 2, 2>::identity())
        .try_inverse()
        .expect("no multiplier 1");
    let norm = inverse
        .row_iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    2.0 * norm * 2.0 * tolerance * a.orbit.x0.amax()
}

/// Along a line of amplitudes near the resonance, each orbit continued from the one before is the orbit found anew
/// from rest, within the bound that both tolerances allow; the
/// multipliers agree to 1e-9 (a multiplier moves by `|dM| <= |dx| |d2P|`,
/// with `|dx|` below 1e-10 of the scale here). The line is nonlinear:
/// the linear natural frequency is `sqrt(k / m) / 2 pi = 3.18` Hz with a
/// damping ratio of 0.1, so the linear relative deflection at 3.6 Hz
/// reaches 3 cm at the top of the line, where `k3 d^2` is `k` at 6.3 cm.
/// The damping keeps the response single-valued (no jump): with a
/// damping ratio of 0.02 and `k3` four times larger, two stable orbits
/// coexist near 4 Hz with an unstable one between them, and the chart
/// follows the branch of the cell before while a start from rest may
/// end on another orbit (at 4 Hz and 4 mm, the unstable one).
#[test]
fn an_orbit_continued_from_its_neighbour_is_the_orbit_found_anew() {
    let model = Duffing::default();
    let options = FloquetOptions::default();
    let method = options.spectral_rk4();
    let f = 3.6;
    let mut neighbour: Option<Neighbour<2>> = None;
    let mut continued = 0;
    for i in 0..25 {
        let amplitude = 5e-4 + 5e-4 * f64::from(i);
        let excitation = Harmonic::from_hz(amplitude, f);
        let anew = ok(floquet_with(
            &model,
            &excitation,
            1.0 / f,
            &SVector::zeros(),
            &options,
            &method,
        ));
        let got = match &neighbour {
            Some(n) => {
                continued += 1;
                ok(floquet_from_neighbour(
                    &model,
                    &excitation,
                    1.0 / f,
                    n,
                    &options,
                    &method,
                ))
            }
            None => anew.clone(),
        };
        assert!(got.orbit.relative_residual <= options.tolerance);
        let bound = start_bound(&anew, options.tolerance);
        let distance = (got.orbit.x0 - anew.orbit.x0).amax();
        assert!(
            distance <= bound,
            "A = {amplitude}: starts differ by {distance:e}, bound {bound:e}"
        );
        assert!(
            (got.max_modulus - anew.max_modulus).abs() <= 1e-9,
            "A = {amplitude}: {} vs {}",
            got.max_modulus,
            anew.max_modulus
        );
        neighbour = Some(match &neighbour {
            Some(n) => n.then(&got),
            None => Neighbour::of(&got),
        });
    }
    assert_eq!(continued, 24);
}

/// A neighbour whose monodromy has a multiplier exactly 1 (no chord
/// matrix) falls back to `floquet_with` from the neighbour's start: the
/// same result bit for bit.
#[test]
fn a_singular_neighbour_falls_back_to_the_analysis_from_its_start() {
    let model = Duffing::default();
    let options = FloquetOptions::default();
    let method = options.spectral_rk4();
    let excitation = Harmonic::from_hz(0.01, 3.0);
    let start = SVector::<f64, 2>::new(0.004, -0.02);
    let neighbour = Neighbour {
        x0: start,
        monodromy: SMatrix::identity(),
        previous_x0: [None, None],
    };
    let fallback = ok(floquet_from_neighbour(
        &model,
        &excitation,
        1.0 / 3.0,
        &neighbour,
        &options,
        &method,
    ));
    let direct = ok(floquet_with(
        &model,
        &excitation,
        1.0 / 3.0,
        &start,
        &options,
        &method,
    ));
    assert_eq!(fallback, direct);
}

/// `stability_chart` continues each cell from the one before it; before,
/// each cell ran `floquet_with` (a transient, then Newton) from the
/// orbit of the cell before. The multipliers of both agree to 1e-9 over
/// frequencies across the resonance. (The line stops at 8 mm: at 4 Hz
/// and 10 mm the transient and Newton fail to converge, a residual of
/// 3e-2 after 11 iterations, where the continued cell is found.)
#[test]
fn the_chart_cells_are_those_of_the_transient_and_newton() {
    let model = Duffing::default();
    let options = FloquetOptions::default();
    let method = options.spectral_rk4();
    let freqs = [2.5, 3.2, 4.0];
    let amps: Vec<f64> = (0..8).map(|i| 1e-3 + 1e-3 * f64::from(i)).collect();
    let chart = ok(stability_chart(
        &model,
        &freqs,
        &amps,
        |f, a| Harmonic::from_hz(a, f),
        &SVector::zeros(),
        &options,
    ));
    for (i, f) in freqs.iter().enumerate() {
        let mut warm = SVector::<f64, 2>::zeros();
        for (j, a) in amps.iter().enumerate() {
            let cell = chart.cell(i, j).and_then(|c| c.max_modulus());
            let before = ok(floquet_with(
                &model,
                &Harmonic::from_hz(*a, *f),
                1.0 / f,
                &warm,
                &options,
                &method,
            ));
            warm = before.orbit.x0;
            let cell = cell.expect("a periodic response");
            assert!(
                (cell - before.max_modulus).abs() <= 1e-9,
                "f = {f}, A = {a}: {cell} vs {}",
                before.max_modulus
            );
        }
    }
}

/// `GridSamples` returns the excitation's own sample at every time, on
/// the grid (start, midpoint and end of each step, as a fixed-step grid
/// computes them) and off it, bit for bit.
#[test]
fn grid_samples_are_the_excitations_samples() {
    use model_core::{Excitation, GridSamples};
    let excitation = Harmonic::from_hz(0.012, 1.0194130127711776);
    let period = 1.0 / 1.0194130127711776;
    let n = 257;
    let dt = period / n as f64;
    let table = GridSamples::new(&excitation, dt, n).expect("a table");
    let mut times = Vec::new();
    for i in 0..n {
        let t = if i == 0 { 0.0 } else { 0.0 + i as f64 * dt };
        times.extend([t, t + 0.5 * dt, t + dt]);
    }
    times.extend([period, -dt, 0.3 * dt, period + dt, 1e9, f64::NAN]);
    for t in times {
        let (a, b) = (table.sample(t), excitation.sample(t));
        assert!(
            a.value[0].to_bits() == b.value[0].to_bits()
                && a.rate[0].to_bits() == b.rate[0].to_bits(),
            "t = {t}"
        );
    }
    assert!(GridSamples::new(&excitation, 0.0, n).is_none());
    assert!(GridSamples::new(&excitation, f64::NAN, n).is_none());
    let limit = GridSamples::<Harmonic, 1>::MAX_STEPS;
    assert!(GridSamples::new(&excitation, dt, limit + 1).is_none());
}
