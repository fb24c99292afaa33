//! The 10-DOF vehicle on a track: two bogies (bounce, lateral, pitch) and
//! the car body (bounce, lateral, pitch, roll), driven by the vertical
//! track inputs of the four wheelsets (paper Section 5, Eqs. 42-57, with
//! the signs resolved by virtual work; see `docs/PAPER_READING.md`).
//!
//! DOFs: `z_b1, y_b1, phi_b1, z_b2, y_b2, phi_b2, z_c, y_c, phi_c,
//! theta_c` (a bogie's `phi_bi` and the car body's `phi_c` are pitch,
//! `theta_c` is the car body roll). Inputs: `z_t1 .. z_t4`, the vertical
//! displacements of wheelsets 1-4 (1 and 2 under bogie 1, front first).
//! Deflections are measured from static equilibrium, so gravity is
//! balanced by the static suspension loads and only the moments of
//! gravity in pitch and roll remain. Lever arms, from the heights of
//! Table 3: `e = H1 - H3` (car body centre of gravity above the
//! secondary suspension), `e_b = H2 - H4` (bogie centre of gravity above
//! the lower air spring surface), `d5 = H5 - H2` (primary suspension
//! surface relative to the bogie centre of gravity; negative).
//!
//! # Element mapping
//! Each element has a deflection `d(q, u)`, a multiplicity `n` and a
//! force `f(d, d')`; virtual work gives `Q_i = -n f dd/dq_i`. The table
//! lists what each element reproduces of the resolved Eqs. 42-57
//! (`F_p(front)`, `F_p(rear)` are the two primary vertical forces of a
//! bogie, `F_ri`, `F_li` its right and left air springs):
//!
//! | element | instances x `n` | deflection | force | generalized forces |
//! |---|---|---|---|---|
//! | `primary_vertical` | 4 wheelsets x 2 | `z_bi -/+ l_b phi_bi - z_tk` (front `-`) | `k_pz d + c_pz d'` = `F_pk` | `z_bi: -2F_p(front) - 2F_p(rear)`, `phi_bi: 2 l_b (F_p(front) - F_p(rear))` |
//! | `primary_lateral` | 2 bogies x 4 | `y_bi` | `k_py d + c_py d'` = `F_pyi` | `y_bi: -4F_pyi` |
//! | `primary_longitudinal` | 2 bogies x 4 | `d5 phi_bi` | `k_px d + c_px d'` = `F_pxi` | `phi_bi: -4F_pxi d5` |
//! | `air_spring` | 2 bogies x 2 sides x 1 | `z_c + s b theta_c -/+ l_c phi_c - z_bi` (bogie 1 `-`, right `s = +1`) | `k_z d + a d^2 + c_z d'` = `F_ri`/`F_li` | `z_bi: +F`, `z_c: -F`, `phi_c: +/- l_c F`, `theta_c: -s b F` |
//! | `secondary_lateral` | 2 bogies x 2 | `y_c - e theta_c - y_bi` | `k_y d + c_y d'` = `F_yi` | `y_bi: +2F_yi`, `y_c: -2F_yi`, `theta_c: +2 e F_yi` |
//! | `secondary_longitudinal` | 2 bogies x 2 | `e phi_c - e_b phi_bi` | `k_x d + c_x d'` = `F_xi` | `phi_bi: +2 e_b F_xi`, `phi_c: -2 e F_xi` |
//! | `anti_roll_bar` | 1 | `theta_c` | `2K d` | `theta_c: -2K theta_c` |
//! | `gravity_bogie_pitch` | 2 bogies x 1 | `phi_bi` | `(m_b g d5) d` | `phi_bi: -m_b g d5 phi_bi` |
//! | `gravity_pitch` | 1 | `phi_c` | `(-m_c g e) d` | `phi_c: +m_c g e phi_c` |
//! | `gravity_roll` | 1 | `theta_c` | `(-m_c g e) d` | `theta_c: +m_c g e theta_c` |
//!
//! Summed per DOF these are exactly the resolved equations, e.g.
//! `J_by phi_bi'' = 2 l_b (F_p(front) - F_p(rear)) - (4F_pxi + m_b g phi_bi) d5 + 2F_xi e_b`
//! and
//! `J_cx theta_c'' = -b (F_r1 - F_l1 + F_r2 - F_l2) + (2F_y1 + 2F_y2 + m_c g theta_c) e - 2K theta_c`.
//! Every deflection is linear in the DOFs, so the linear stiffness and
//! damping matrices are symmetric.
//!
//! With the bogies held still (`z_b1 = z_b2 = z0`, all other bogie states
//! zero) and no car body pitch, the car body rows are Eq. 13 of the 3-DOF
//! with `h = e`: the four air springs and dampers are the 3-DOF's four,
//! and the two lateral elements per bogie are its four lateral elements.

crate::vehicle_model! {
    /// 10-DOF vehicle: two bogies and the car body on four wheelset inputs
    /// (paper Eqs. 42-57, resolved).
    pub struct TenDof {
        params {
            /// bogie frame mass m_b [kg]
            m_b: f64 = 3000.0,
            /// car body mass m_c [kg]
            m_c: f64 = 56_000.0,
            /// bogie frame pitch moment of inertia J_by [kg m^2]
            j_by: f64 = 2500.0,
            /// car body roll moment of inertia J_cx [kg m^2]
            j_cx: f64 = 110_000.0,
            /// car body pitch moment of inertia J_cy [kg m^2]
            j_cy: f64 = 300_000.0,
            /// height of the car body centre of gravity above the rail H1 [m]
            h_1: f64 = 1.525,
            /// height of the bogie frame centre of gravity above the rail H2 [m]
            h_2: f64 = 0.925,
            /// height of the upper air spring surface above the rail H3 (as printed) [m]
            h_3: f64 = 0.45,
            /// height of the lower air spring surface above the rail H4 (as printed) [m]
            h_4: f64 = 0.51,
            /// height of the primary suspension surface above the rail H5 [m]
            h_5: f64 = 0.76,
            /// half lateral span of the secondary suspension b [m]
            b: f64 = 1.0,
            /// half distance between the bogie centres l_c [m]
            l_c: f64 = 9.0,
            /// half wheelbase of a bogie l_b [m]
            l_b: f64 = 1.25,
            /// linear vertical stiffness of one air spring k_z (from the 3-DOF) [N/m]
            k_z: f64 = 2.526e5,
            /// quadratic coefficient of one air spring's force a (from the 3-DOF) [N/m^2]
            a: f64 = 4.13e4,
            /// vertical damping of one secondary damper c_sz [N s/m]
            c_z: f64 = 10.0e3,
            /// lateral stiffness of one secondary lateral element k_sy [N/m]
            k_y: f64 = 0.15e6,
            /// lateral damping of one secondary lateral element c_sy [N s/m]
            c_y: f64 = 15.0e3,
            /// longitudinal stiffness of one secondary longitudinal element k_sx [N/m]
            k_x: f64 = 0.15e6,
            /// longitudinal damping of one secondary longitudinal element c_sx [N s/m]
            c_x: f64 = 2.0e3,
            /// vertical stiffness of one primary spring k_pz [N/m]
            k_pz: f64 = 1.2e6,
            /// vertical damping of one primary damper c_pz [N s/m]
            c_pz: f64 = 15.0e3,
            /// lateral stiffness of one primary element k_py [N/m]
            k_py: f64 = 10.0e6,
            /// lateral damping of one primary element c_py [N s/m]
            c_py: f64 = 15.0e3,
            /// longitudinal stiffness of one primary element k_px [N/m]
            k_px: f64 = 10.0e6,
            /// longitudinal damping of one primary element c_px [N s/m]
            c_px: f64 = 15.0e3,
            /// stiffness of the anti-roll torsion bar K (acting twice: 2K) [N m/rad]
            k_arb: f64 = 2.0e6,
            /// gravitational acceleration g [m/s^2]
            g: f64 = 9.81,
        }
        derived {
            /// car body centre of gravity above the secondary suspension, H1 - H3 [m]
            e = h_1 - h_3,
            /// bogie centre of gravity above the lower air spring surface, H2 - H4 [m]
            e_b = h_2 - h_4,
            /// primary suspension surface relative to the bogie centre of gravity, H5 - H2 [m]
            d5 = h_5 - h_2,
        }
        inputs {
            /// vertical track input of wheelset 1 (front of bogie 1) [m]
            z_t1,
            /// vertical track input of wheelset 2 (rear of bogie 1) [m]
            z_t2,
            /// vertical track input of wheelset 3 (front of bogie 2) [m]
            z_t3,
            /// vertical track input of wheelset 4 (rear of bogie 2) [m]
            z_t4,
        }
        dofs {
            /// bogie 1 bounce [m]
            z_b1: m_b,
            /// bogie 1 lateral displacement [m]
            y_b1: m_b,
            /// bogie 1 pitch [rad]
            phi_b1: j_by,
            /// bogie 2 bounce [m]
            z_b2: m_b,
            /// bogie 2 lateral displacement [m]
            y_b2: m_b,
            /// bogie 2 pitch [rad]
            phi_b2: j_by,
            /// car body bounce [m]
            z_c: m_c,
            /// car body lateral displacement [m]
            y_c: m_c,
            /// car body pitch [rad]
            phi_c: j_cy,
            /// car body roll [rad]
            theta_c: j_cx,
        }
        elements {
            /// Eq. 42: two primary vertical springs and dampers per wheelset
            /// (`end = -1` the front wheelset of a bogie, `+1` the rear).
            primary_vertical[(zb, pb, zt, end) = (z_b1, phi_b1, z_t1, -1.0), (z_b1, phi_b1, z_t2, 1.0),
                                                 (z_b2, phi_b2, z_t3, -1.0), (z_b2, phi_b2, z_t4, 1.0)] * 2:
                spring_damper(k_pz, c_pz, zb + end * l_b * pb - zt),
            /// Eq. 43: four primary lateral spring-dampers per bogie.
            primary_lateral[yb = y_b1, y_b2] * 4: spring_damper(k_py, c_py, yb),
            /// Eq. 44: four primary longitudinal spring-dampers per bogie on the lever d5.
            primary_longitudinal[pb = phi_b1, phi_b2] * 4: spring_damper(k_px, c_px, d5 * pb),
            /// Eq. 45: one quadratic air spring with its vertical damper per
            /// side per bogie (`end = -1` bogie 1, at `-l_c`; `side = +1` right).
            air_spring[(zb, end) = (z_b1, -1.0), (z_b2, 1.0); side = -1.0, 1.0]:
                quadratic_spring_damper(k_z, a, c_z, z_c + side * b * theta_c + end * l_c * phi_c - zb),
            /// Eq. 46: two secondary lateral spring-dampers per bogie.
            secondary_lateral[yb = y_b1, y_b2] * 2: spring_damper(k_y, c_y, y_c - e * theta_c - yb),
            /// Eq. 47: two secondary longitudinal spring-dampers per bogie.
            secondary_longitudinal[pb = phi_b1, phi_b2] * 2: spring_damper(k_x, c_x, e * phi_c - e_b * pb),
            /// Eq. 57: the anti-roll bar, 2K.
            anti_roll_bar: torsion(2.0 * k_arb, theta_c),
            /// Eqs. 50, 53: the pitch moment of the bogie's gravity, -m_b g d5 phi_bi.
            gravity_bogie_pitch[pb = phi_b1, phi_b2]: torsion(m_b * g * d5, pb),
            /// Eq. 56: the pitch moment of the car body's gravity, +m_c g e phi_c.
            gravity_pitch: torsion(-m_c * g * e, phi_c),
            /// Eq. 57: the overturning moment of the car body's gravity, +m_c g e theta_c.
            gravity_roll: torsion(-m_c * g * e, theta_c),
        }
        // The car body DOFs, for the analyses.
        roles { bounce: z_c, lateral: y_c, roll: theta_c, pitch: phi_c }
    }
}
