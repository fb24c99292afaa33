//! Every construct of the language in one model that compiles and runs.

use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{InputSample, Model};

carbody::vehicle_model! {
    /// A rigid body on four corner springs and a nonlinear lateral law.
    pub struct Corners {
        params {
            /// mass [kg]
            m: f64 = 1000.0,
            /// roll inertia [kg m^2]
            j: f64 = 500.0,
            /// corner stiffness [N/m]
            k: f64 = 1.0e4,
            /// cubic coefficient [N/m^3]
            k3: f64 = 2.0e5,
            /// damping [N s/m]
            c: f64 = 50.0,
            /// half track [m]
            b: f64 = 0.8,
            /// half wheelbase [m]
            l: f64 = 1.2,
        }
        derived {
            k_half = 0.5 * k,
            pitch_inertia = 2.0 * j,
        }
        inputs {}
        dofs {
            /// bounce [m]
            z: m,
            /// roll [rad]
            phi: j,
            /// pitch [rad]
            chi: pitch_inertia,
            /// lateral [m]
            y: m,
        }
        elements {
            corner[side = -1.0, 1.0; end = -1.0, 1.0]: spring(k_half, z + side * b * sin(phi) + end * l * chi.sin()),
            roll_bar: torsion(k, (1.0 + phi.powi(2)).sqrt() - 1.0 + phi),
            pitch_damper: damper(c, cos(chi) * l + chi - l),
            lateral: law(|d, v| k * d + k3 * d.powi(3) + c * v, y),
        }
    }
}

fn main() {
    let model = Corners::default();
    let x = SVector::<f64, 8>::from([0.01, 0.02, -0.01, 0.003, 0.0, 0.1, 0.0, -0.2]);
    let u = InputSample::<0>::zero();
    let dx = model.rhs(&x, &u);
    let jac = model.jacobian(&x, &u);
    assert!(dx.iter().all(|v| v.is_finite()));
    assert!(jac.iter().all(|v| v.is_finite()));
    assert_eq!(dx[0], x[4]);
}
