//! Tutorial: a vehicle variant of your own, with the whole `carbody`
//! command line.
//!
//! `SwayBody` is the paper's 3-DOF car body (Eq. 13) declared again with
//! other names: bounce `zb`, lateral `lat`, roll `phi`, bogie input `base`.
//! Registered with [`carbody::cli::App`], it gets every generic
//! subcommand:
//!
//! ```text
//! cargo run --release --example my_vehicles -- modes --model sway-body
//! cargo run --release --example my_vehicles -- tune --model sway-body \
//!     --param kz --ratio 2 --mode bounce --mode lower-sway
//! cargo run --release --example my_vehicles -- threshold --model sway-body \
//!     --preset tuned --frequency-hz 1.0194130127711776 --method floquet --format json
//! cargo run --release --example my_vehicles -- chart --model sway-body --preset tuned \
//!     --frequency-hz 0.98:1.06:9 --amplitude 0:0.01:11 --output out/sway-body
//! ```

use carbody::cli::{App, ModelSpec};
use carbody::model_core::analysis::{tune_frequency_ratio, ModeSelector, TuneOptions};

carbody::vehicle_model! {
    /// The 3-DOF car body of Eq. 13 under other names.
    pub struct SwayBody {
        params {
            /// car body mass [kg]
            mass: f64 = 56_000.0,
            /// roll moment of inertia [kg m^2]
            inertia: f64 = 110_000.0,
            /// centre of gravity above the secondary suspension [m]
            height: f64 = 0.6,
            /// half lateral span of the air springs [m]
            span: f64 = 1.0,
            /// air spring stiffness [N/m]
            kz: f64 = 2.526e5,
            /// air spring quadratic coefficient [N/m^2]
            quad: f64 = 4.13e6,
            /// vertical damping [N s/m]
            cz: f64 = 10e3,
            /// lateral stiffness [N/m]
            ky: f64 = 0.15e6,
            /// lateral damping [N s/m]
            cy: f64 = 200.0,
            /// anti-roll bar [N m/rad]
            bar: f64 = 2e6,
            /// gravity [m/s^2]
            grav: f64 = 9.81,
        }
        inputs { /// bogie frame bounce [m]
            base }
        dofs { /// bounce [m]
            zb: mass, /// lateral [m]
            lat: mass, /// roll [rad]
            phi: inertia }
        elements {
            spring[s = -1.0, 1.0] * 2: quadratic_spring(kz, quad, zb - base + s * span * phi),
            damper[s = -1.0, 1.0] * 2: damper(cz, zb - base + s * span * phi),
            lateral * 4: spring_damper(ky, cy, lat - height * phi),
            anti_roll: torsion(2.0 * bar, phi),
            gravity: torsion(-mass * grav * height, phi),
        }
        // The car body's motions, for labels, the sway radius and the
        // lateral-roll block of a sway instability.
        roles { bounce: zb, lateral: lat, roll: phi }
    }
}

carbody::vehicle_model! {
    /// A quarter car: sprung and unsprung mass on a road input.
    pub struct QuarterCar {
        params {
            /// sprung mass [kg]
            ms: f64 = 400.0,
            /// unsprung mass [kg]
            mu: f64 = 40.0,
            /// suspension stiffness [N/m]
            ks: f64 = 20_000.0,
            /// suspension damping [N s/m]
            cs: f64 = 1_500.0,
            /// tyre stiffness [N/m]
            kt: f64 = 200_000.0,
        }
        inputs { /// road profile [m]
            road }
        dofs { /// sprung mass [m]
            z_s: ms, /// unsprung mass [m]
            z_u: mu }
        elements {
            suspension: spring_damper(ks, cs, z_s - z_u),
            tyre: spring(kt, z_u - road),
        }
    }
}

carbody::vehicle_model! {
    /// A damped Mathieu oscillator: stiffness k0 (1 + u) for the input u.
    pub struct Mathieu {
        params {
            /// mass [kg]
            m: f64 = 1.0,
            /// mean stiffness [N/m]
            k0: f64 = 39.47841760435743,
            /// damping [N s/m]
            c: f64 = 0.12566370614359174,
        }
        inputs { /// relative stiffness modulation [1]
            u }
        dofs { /// displacement [m]
            x: m }
        elements {
            /// a parametric stiffness: force k0 (1 + u) x
            modulated: spring(k0 * (1.0 + u), x),
            damping: damper(c, x),
        }
    }
}

/// `kz` solved for bounce = 2 x lower-centre sway.
fn tuned() -> Result<SwayBody, String> {
    let mut m = SwayBody::default();
    tune_frequency_ratio(
        &mut m,
        "kz",
        2.0,
        &ModeSelector::parse("bounce"),
        &ModeSelector::parse("lower-sway"),
        &TuneOptions::default(),
    )
    .map_err(|e| e.to_string())?;
    Ok(m)
}

fn main() -> std::process::ExitCode {
    App::new("my-vehicles")
        .model_with::<SwayBody>(
            "sway-body",
            ModelSpec::new()
                .about("the 3-DOF car body, renamed")
                .preset("tuned", tuned),
        )
        .model::<QuarterCar>("quarter-car")
        .model::<Mathieu>("mathieu")
        .run()
}
