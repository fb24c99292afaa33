//! Dynamic stiffness of the thermodynamic air spring: the frequency sweep
//! of Fig. 2, the amplitude sweeps at 1 Hz (Fig. 3) and 2 Hz, the quadratic
//! fit of Fig. 4 / Eq. 7 in the paper's possible units, the paper's
//! qualitative statements checked, and what the results mean for the
//! vehicle model's `k_z` and `a`.
//!
//! `cargo run --release -p model-core --example airspring_stiffness`

use model_core::airspring::{
    amplitude_sweep, fit_quadratic, frequency_sweep, log_space, AirSpring, AirSpringError,
    AirSpringParams, DynamicStiffness, GasModel, StiffnessOptions,
};

fn main() -> Result<(), AirSpringError> {
    let p = AirSpringParams::default();
    let spring = AirSpring::new(p)?;
    let opts = StiffnessOptions::default().with_tolerance(1e-5);
    let (tau_b, tau_f) = spring.thermal_time_constants();
    println!("Air spring, Table 1 defaults (energy balance with heat transfer)");
    println!(
        "  static pressure {:.0} Pa abs ({:.0} Pa gauge), thermal time constants {tau_b:.2} s / \
         {tau_f:.2} s, pipe Helmholtz frequency {:.1} Hz",
        p.static_pressure(),
        p.static_pressure() - p.atmospheric_pressure,
        p.pipe_helmholtz_hz()
    );
    println!(
        "  limits: closed chamber adiabatic {:.0} N/m, isothermal {:.0} N/m; combined volume \
         adiabatic {:.0} N/m, isothermal {:.0} N/m",
        p.closed_chamber_stiffness(1.4),
        p.closed_chamber_stiffness(1.0),
        p.combined_volume_stiffness(1.4),
        p.combined_volume_stiffness(1.0)
    );
    println!(
        "  quasi-static quadratic a = (1/2) F'': main chamber {:.4e} N/m^2, combined {:.4e} N/m^2 \
         (adiabatic)",
        p.quasi_static_quadratic(1.4, p.volume_main),
        p.quasi_static_quadratic(1.4, p.volume_main + p.volume_reservoir)
    );

    // Fig. 2: frequency sweep.
    let freqs = log_space(0.05, 10.0, 31);
    for &x in &[0.005, 0.01, 0.02] {
        println!("\nFrequency sweep, X = {} mm", 1e3 * x);
        println!("  f [Hz]     |K| [N/m]  loss [deg]  a_2nd [N/m^2]  periods");
        let r = frequency_sweep(&spring, x, &freqs, &opts)?;
        for d in &r {
            row(d);
        }
        let at = [0.05, 0.1, 0.3, 0.5, 1.0, 1.5, 2.0, 3.0, 10.0];
        let r = frequency_sweep(&spring, x, &at, &opts)?;
        println!("  selected:");
        for d in &r {
            row(d);
        }
        let k = |i: usize| r[i].magnitude();
        let pct = |a: usize, b: usize| 100.0 * (k(b) - k(a)) / k(a);
        println!(
            "  paper: little change 0-0.3 Hz and 1.5-3 Hz, strong 0.3-1.5 Hz. Model: \
             0.05-0.3 Hz {:+.1} %, 0.3-1.5 Hz {:+.1} %, 1.5-3 Hz {:+.1} %, 2-10 Hz {:+.1} %",
            pct(0, 2),
            pct(2, 5),
            pct(5, 7),
            pct(6, 8)
        );
    }

    // Fig. 3 and Fig. 4: amplitude sweeps and the Eq. 7 fits.
    let amps: Vec<f64> = (1..=20).map(|i| 1e-3 * f64::from(i)).collect();
    for &f in &[1.0, 2.0] {
        println!("\nAmplitude sweep at {f} Hz");
        println!("  X [mm]     |K| [N/m]  loss [deg]  a_2nd [N/m^2]  periods");
        let r = amplitude_sweep(&spring, f, &amps, &opts)?;
        for d in &r {
            println!(
                "  {:6.1}  {:12.0}  {:9.2}  {:13.4e}  {:7}",
                1e3 * d.amplitude,
                d.magnitude(),
                d.loss_angle_deg(),
                d.quadratic_coefficient(),
                d.periods
            );
        }
        let k: Vec<f64> = r.iter().map(DynamicStiffness::magnitude).collect();
        let spread = k.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            / k.iter().cloned().fold(f64::INFINITY, f64::min);
        println!("  max/min |K| over 1-20 mm: {spread:.3}");
        for (lo, hi) in [(0, 20), (1, 10), (4, 20)] {
            let fit = fit_quadratic(&amps[lo..hi], &k[lo..hi])?;
            println!(
                "  fit over {:.0}-{:.0} mm at {f} Hz:",
                1e3 * amps[lo],
                1e3 * amps[hi - 1]
            );
            for line in fit.report().lines() {
                println!("    {line}");
            }
            let (best, diff) = fit.closest_reading();
            println!(
                "    closest reading of Eq. 7: X in {}, K in MN/m (RMS difference {:.3e} N/m = \
                 {:.1} % of c0)",
                best.unit(),
                diff,
                100.0 * diff / fit.c0
            );
        }
    }

    // The polytropic gas model for comparison.
    let poly = AirSpring::new(AirSpringParams {
        gas: GasModel::Polytropic,
        ..p
    })?;
    println!("\nPolytropic gas model (n = 1.32), X = 10 mm");
    let r = frequency_sweep(&poly, 0.01, &[0.05, 0.1, 0.5, 1.0, 2.0, 3.0, 10.0], &opts)?;
    for d in &r {
        row(d);
    }
    Ok(())
}

fn row(d: &DynamicStiffness) {
    println!(
        "  {:6.3}  {:12.0}  {:9.2}  {:13.4e}  {:7}{}",
        d.frequency_hz,
        d.magnitude(),
        d.loss_angle_deg(),
        d.quadratic_coefficient(),
        d.periods,
        if d.converged { "" } else { "  (not converged)" }
    );
}
