//! Every construct of the language in one model that compiles and runs.
//!
//! A plain integration test rather than a trybuild pass case: a pass case
//! turns off trybuild's one-batch check of the compile-fail cases.

use model_core::nalgebra::SVector;
use model_core::{InputSample, Model};

model_macros::vehicle_model! {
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
            lateral: law(|d, v| k * d + k3 * d.powi(3) + c * v, y, potential = |d| 0.5 * k * d.powi(2) + 0.25 * k3 * d.powi(4)),
        }
        roles { bounce: z, roll: phi, pitch: chi, lateral: y }
    }
}

model_macros::vehicle_model! {
    /// The elements added for forced, parametric and clearance problems.
    pub struct Stops {
        params {
            /// mass [kg]
            m: f64 = 10.0,
            /// stiffness [N/m]
            k: f64 = 100.0,
            /// bump stop stiffness [N/m]
            kb: f64 = 1.0e5,
            /// free travel [m]
            gap: f64 = 0.04,
            /// force amplitude [N]
            f0: f64 = 5.0,
        }
        inputs { /// force signal [1]
            w, /// base motion [m]
            base }
        dofs { /// lateral [m]
            y: m }
        elements {
            drive: force(f0 * w, y),
            spring: polynomial_spring([k * (1.0 + 0.1 * w), 0.0, 1.0e3], y - base),
            stops: bump_stop(kb, gap, y),
            upper: bump_stop_upper(kb, 2.0 * gap, y),
            lower: bump_stop_lower(kb, 2.0 * gap, y),
        }
    }
}

#[test]
fn every_construct_of_the_language_compiles_and_runs() {
    let model = Corners::default();
    let x = SVector::<f64, 8>::from([0.01, 0.02, -0.01, 0.003, 0.0, 0.1, 0.0, -0.2]);
    let u = InputSample::<0>::zero();
    let dx = model.rhs(&x, &u);
    let jac = model.jacobian(&x, &u);
    assert!(dx.iter().all(|v| v.is_finite()));
    assert!(jac.iter().all(|v| v.is_finite()));
    assert_eq!(dx[0], x[4]);
    assert_eq!((Corners::Z, Corners::Y_DOT, Corners::NX), (0, 7, 8));
    assert_eq!(<Corners as Model<4, 8, 0>>::ROLES.pitch, Some(2));
    let s = Stops::default();
    let f = s.element_forces(&SVector::from([0.05, 0.0]), &InputSample::zero());
    assert!(f[2] > 0.0 && f[3] == 0.0);
}
