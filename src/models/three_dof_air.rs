//! The 3-DOF car body on four thermodynamic air springs (paper Sec. 2.1)
//! in place of the quadratic fit of Eq. 7.
//!
//! Each pair of air springs on a side is one `stateful` element with the
//! four internal states of [`model_core::airspring::AirSpringElement`]
//! (main chamber and reservoir gas masses and temperatures); the two
//! springs of a pair share their states, being identical and equally
//! deflected. Everything else is the 3-DOF of Eqs. 8-13.

crate::vehicle_model! {
    /// 3-DOF car body (bounce `z_c`, lateral `y_c`, roll `theta_c`) on
    /// thermodynamic air springs with orifice and reservoir.
    pub struct ThreeDofAirSpring {
        params {
            /// car body mass M_c [kg]
            m_c: f64 = 56_000.0,
            /// car body roll moment of inertia J_cx [kg m^2]
            j_cx: f64 = 110_000.0,
            /// height of the car body centre of gravity above the secondary suspension h [m]
            h: f64 = 0.6,
            /// half lateral span of the secondary suspension b [m]
            b: f64 = 1.0,
            /// vertical damping of one secondary damper c_z [N s/m]
            c_z: f64 = 10.0e3,
            /// lateral stiffness of one air spring k_y [N/m]
            k_y: f64 = 0.15e6,
            /// lateral damping of one secondary lateral element c_y [N s/m]
            c_y: f64 = 0.2e3,
            /// stiffness of the anti-roll torsion bar K (acting twice: 2K) [N m/rad]
            k_arb: f64 = 2.0e6,
            /// gravitational acceleration g [m/s^2]
            g: f64 = 9.81,
        }
        inputs {
            /// bogie frame bounce z0 [m]
            z0,
        }
        dofs {
            /// car body bounce [m]
            z_c: m_c,
            /// car body lateral displacement [m]
            y_c: m_c,
            /// car body roll angle [rad]
            theta_c: j_cx,
        }
        externals {
            /// the thermodynamic air spring of Table 1
            air: ::model_core::airspring::AirSpringElement { m_main, t_main, m_res, t_res },
        }
        elements {
            /// two thermodynamic air springs on each side
            air_spring[side = -1.0, 1.0] * 2: stateful(air, z_c - z0 + side * b * theta_c),
            /// the vertical damping beside each air spring
            vertical_damper[side = -1.0, 1.0] * 2: damper(c_z, z_c - z0 + side * b * theta_c),
            /// four lateral spring-dampers at the suspension height
            lateral * 4: spring_damper(k_y, c_y, y_c - h * theta_c),
            /// the anti-roll bar, 2K
            anti_roll_bar: torsion(2.0 * k_arb, theta_c),
            /// the overturning moment of gravity, -M_c g h
            gravity_roll: torsion(-m_c * g * h, theta_c),
        }
        // What the car body DOFs are, for the analyses.
        roles { bounce: z_c, lateral: y_c, roll: theta_c }
    }
}
