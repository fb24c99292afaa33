//! Tutorial: declare a vehicle variant, find its 2:1 resonances and draw
//! its stability chart.
//!
//! The variant is the paper's 3-DOF car body with a 50 % stiffer anti-roll
//! bar. Run with
//!
//! ```text
//! cargo run --release --example stiff_anti_roll_bar
//! ```
//!
//! It prints the modes and the resonance table and writes
//! `out/variant/chart.svg` and `.png`.

use carbody::figures::{Figure, HeatMap};
use carbody::model_core::analysis::{
    modal_analysis, modal_quadratics, stability_chart, FloquetOptions, InputPattern, ModalOptions,
    ResonanceOptions, SwayKind,
};
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{Harmonic, InputSample, Model};

carbody::vehicle_model! {
    /// The 3-DOF car body of Eq. 13 with a 50 % stiffer anti-roll bar.
    pub struct StiffBar {
        params {
            /// car body mass [kg]
            m_c: f64 = 56_000.0,
            /// roll moment of inertia [kg m^2]
            j_cx: f64 = 110_000.0,
            /// centre of gravity above the secondary suspension [m]
            h: f64 = 0.6,
            /// half lateral span of the air springs [m]
            b: f64 = 1.0,
            /// air spring stiffness, tuned below [N/m]
            k_z: f64 = 2.526e5,
            /// air spring quadratic coefficient [N/m^2]
            a: f64 = 4.13e6,
            /// vertical damping [N s/m]
            c_z: f64 = 10e3,
            /// lateral stiffness [N/m]
            k_y: f64 = 0.15e6,
            /// lateral damping [N s/m]
            c_y: f64 = 200.0,
            /// anti-roll bar, 1.5 x the paper's [N m/rad]
            k_arb: f64 = 3e6,
            /// gravity [m/s^2]
            g: f64 = 9.81,
        }
        inputs { /// bogie frame bounce [m]
            z0 }
        dofs { z_c: m_c, y_c: m_c, theta_c: j_cx }
        elements {
            air_spring[side = -1.0, 1.0] * 2: quadratic_spring(k_z, a, z_c - z0 + side * b * theta_c),
            vertical_damper[side = -1.0, 1.0] * 2: damper(c_z, z_c - z0 + side * b * theta_c),
            lateral * 4: spring_damper(k_y, c_y, y_c - h * theta_c),
            anti_roll_bar: torsion(2.0 * k_arb, theta_c),
            gravity_roll: torsion(-m_c * g * h, theta_c),
        }
    }
}

/// Bounce and lower-centre sway frequencies (Hz) from the modal analysis.
fn frequencies(m: &StiffBar) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let modes = modal_analysis(
        m,
        &SVector::zeros(),
        &InputSample::zero(),
        &ModalOptions::default(),
    )?;
    let bounce = modes
        .modes
        .iter()
        .find(|x| x.dominant_dof == "z_c")
        .ok_or("no bounce mode")?;
    let sway = modes
        .modes
        .iter()
        .find(|x| matches!(&x.sway, Some(s) if s.kind == SwayKind::LowerCentre))
        .ok_or("no lower-centre sway mode")?;
    Ok((bounce.frequency_hz, sway.frequency_hz))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 1. Tune k_z so that the bounce is at twice the lower-centre sway
    //    frequency (bisection on ln k_z).
    let mut model = StiffBar::default();
    let (mut lo, mut hi) = (1e4f64.ln(), 1e8f64.ln());
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        model.set_param("k_z", mid.exp())?;
        let (fb, fs) = frequencies(&model)?;
        if fb < 2.0 * fs {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (fb, fs) = frequencies(&model)?;
    println!(
        "k_z = {:.0} N/m: bounce {fb:.4} Hz, lower-centre sway {fs:.4} Hz",
        model.params.k_z
    );

    // 2. The resonance finder: pairs near 2:1 and their thresholds.
    let mq = modal_quadratics(
        &model,
        &SVector::zeros(),
        &InputSample::zero(),
        &ModalOptions::default(),
    )?;
    let table = mq.internal_resonances(&InputPattern::in_phase(), &ResonanceOptions::default())?;
    for p in &table.pairs {
        println!(
            "{} x {}: ratio {:.3}, threshold {}",
            p.driver.label,
            p.parametric.label,
            p.frequency_ratio,
            p.threshold
                .map(|a| format!("{:.2} mm", a * 1e3))
                .unwrap_or_else(|| "none".into())
        );
    }

    // 3. The stability chart around the bounce frequency.
    let freqs: Vec<f64> = (0..41)
        .map(|i| fb * (0.97 + 0.06 * f64::from(i) / 40.0))
        .collect();
    // Up to 24 mm: the first-order (MMS) threshold printed above is
    // 7.1 mm, but the Floquet threshold of this variant at its bounce
    // frequency is 14.7 mm (`carbody threshold --method floquet`), a
    // difference of the first-order approximation that grows with it.
    let amps: Vec<f64> = (0..25).map(|j| 0.024 * f64::from(j) / 24.0).collect();
    let mut guess = SVector::<f64, 6>::zeros();
    guess[2] = 1e-4;
    let chart = stability_chart(
        &model,
        &freqs,
        &amps,
        |f, a| Harmonic::from_hz(a, f),
        &guess,
        &FloquetOptions::default(),
    )?;
    let mut values = Vec::with_capacity(freqs.len() * amps.len());
    for i in 0..freqs.len() {
        for j in 0..amps.len() {
            values.push(chart.cell(i, j).and_then(|c| c.max_modulus()));
        }
    }
    let unstable = values.iter().flatten().filter(|m| **m > 1.0).count();
    println!("{unstable} of {} chart cells unstable", values.len());
    HeatMap::new(
        "StiffBar: largest |Floquet multiplier|",
        "excitation frequency [Hz]",
        "bogie bounce amplitude [m]",
        freqs,
        amps,
        values,
    )
    .value_label("max |multiplier|")
    .contour(1.0, "|mu| = 1")
    .write(std::path::Path::new("out/variant/chart"))?;
    println!("wrote out/variant/chart.svg and out/variant/chart.png");
    Ok(())
}
