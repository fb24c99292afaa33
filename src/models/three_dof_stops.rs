//! The 3-DOF car body of [`super::three_dof`] with lateral bump stops on
//! its secondary suspension.
//!
//! The physics of [`super::ThreeDof`] (paper Eqs. 8-13) unchanged, plus
//! one bump stop per bogie on the lateral travel of the secondary
//! suspension, the deflection `y_c - h theta_c` of the lateral springs
//! (the suspension sits at `eta = -h` below the centre of gravity, Eq. 9):
//! no force while `|y_c - h theta_c| <= gap_y`, `k_stop (|d| - gap_y)
//! sign(d)` per stop beyond.
//!
//! # The stop's gap and stiffness (an assumption)
//! The paper gives no bump stop, and no source at hand gives the stops of
//! its vehicle. The values here are assumptions of typical magnitude, not
//! data of a particular vehicle:
//! - `gap_y = 40 mm` free lateral travel on each side. A passenger
//!   coach's secondary suspension lets the body move a few centimetres
//!   laterally on its air springs before a stop is touched, so that it
//!   can follow curves and track irregularities without contact; 40 mm
//!   is the middle of that range.
//! - `k_stop = 2 MN/m` per stop, two stops (one per bogie). A rubber stop
//!   is progressive: its stiffness rises from a few hundred kN/m at first
//!   contact to several MN/m when compressed by a few centimetres. One
//!   linear stiffness of 2 MN/m per stop stands for it: 6.7 times the
//!   car body's total lateral suspension stiffness `4 k_y = 0.6 MN/m`,
//!   so that beyond the gap the lateral-roll mode's stiffness is several
//!   times its free value and the sway is detuned far from the 2:1
//!   resonance.
//!
//! Both are parameters (`Model::set_param`), so other gaps and
//! stiffnesses need no new declaration.

crate::vehicle_model! {
    /// 3-DOF car body (Eq. 13) with two lateral bump stops on the
    /// secondary suspension's lateral travel `y_c - h theta_c`.
    pub struct ThreeDofBumpStops {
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
            /// free lateral travel of the secondary suspension before a bump stop, each side (an assumption, module docs) [m]
            gap_y: f64 = 0.04,
            /// stiffness of one lateral bump stop beyond its gap (an assumption, module docs) [N/m]
            k_stop: f64 = 2.0e6,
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
            /// One lateral bump stop per bogie on the same travel.
            lateral_stop * 2: bump_stop(k_stop, gap_y, y_c - h * theta_c),
            /// Eq. 12: the anti-roll bar, 2K.
            anti_roll_bar: torsion(2.0 * k_arb, theta_c),
            /// Eq. 12: the overturning moment of gravity, -M_c g h.
            gravity_roll: torsion(-m_c * g * h, theta_c),
        }
        roles { bounce: z_c, lateral: y_c, roll: theta_c }
    }
}

impl ThreeDofBumpStops {
    /// The car body of `body` (every parameter of [`super::ThreeDof`]
    /// copied) with lateral bump stops of free travel `gap_y` (m, each
    /// side) and stiffness `k_stop` (N/m per stop, two stops).
    pub fn with_car_body(body: &super::ThreeDofParams, gap_y: f64, k_stop: f64) -> Self {
        let p = ThreeDofBumpStopsParams {
            m_c: body.m_c,
            j_cx: body.j_cx,
            h: body.h,
            b: body.b,
            k_z: body.k_z,
            a: body.a,
            c_z: body.c_z,
            k_y: body.k_y,
            c_y: body.c_y,
            k_arb: body.k_arb,
            g: body.g,
            gap_y,
            k_stop,
        };
        Self { params: p }
    }
}
