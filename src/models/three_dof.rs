//! The 3-DOF car body on its secondary suspension (paper Eqs. 8-13).
//!
//! The bogie frame bounce `z0` is the input. Deflections are measured from
//! static equilibrium, so gravity is balanced by the static air spring
//! load and only the roll moment of gravity (`-M_c g h theta_c`) remains.
//! Sign convention (Eq. 9): a point at height `eta` above the centre of
//! gravity moves laterally by `y_c + theta_c eta`; the secondary
//! suspension sits at `eta = -h`.

crate::vehicle_model! {
    /// 3-DOF car body: bounce `z_c`, lateral `y_c`, roll `theta_c` (Eq. 13).
    pub struct ThreeDof {
        params {
            /// car body mass M_c [kg]
            m_c: f64 = 56_000.0,
            /// car body roll moment of inertia J_cx [kg m^2]
            j_cx: f64 = 110_000.0,
            /// height of the car body centre of gravity above the secondary suspension h [m]
            h: f64 = 0.6,
            /// half lateral span of the secondary suspension b [m]
            b: f64 = 1.0,
            /// linear vertical stiffness of one air spring k_z (Eq. 7's a0) [N/m]
            k_z: f64 = 2.526e5,
            /// quadratic coefficient of one air spring's force a [N/m^2]
            a: f64 = 4.13e4,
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
        elements {
            /// Eq. 8: two quadratic air springs on each side (F_zl at side -1, F_zr at +1).
            air_spring[side = -1.0, 1.0] * 2: quadratic_spring(k_z, a, z_c - z0 + side * b * theta_c),
            /// Eq. 8: the vertical damping beside each air spring.
            vertical_damper[side = -1.0, 1.0] * 2: damper(c_z, z_c - z0 + side * b * theta_c),
            /// Eq. 9: four lateral spring-dampers at the suspension height.
            lateral * 4: spring_damper(k_y, c_y, y_c - h * theta_c),
            /// Eq. 12: the anti-roll bar, 2K.
            anti_roll_bar: torsion(2.0 * k_arb, theta_c),
            /// Eq. 12: the overturning moment of gravity, -M_c g h.
            gravity_roll: torsion(-m_c * g * h, theta_c),
        }
        // What the car body DOFs are, for the analyses.
        roles { bounce: z_c, lateral: y_c, roll: theta_c }
    }
}
