//! Expansion snapshot of a small model: shows in review what a change to
//! the code generator does to the generated code. Refresh with
//! `UPDATE_EXPECT=1 cargo test -p model-macros snapshot`.

use quote::quote;

#[test]
fn expansion_of_a_two_dof_model() {
    let out = crate::expand_pretty(quote! {
        crate = ::model_core;
        /// Two masses on springs, the first driven through its base.
        pub struct TwoMass {
            params {
                /// first mass [kg]
                m1: f64 = 1.0,
                /// second mass [kg]
                m2: f64 = 2.0,
                /// base spring [N/m]
                k1: f64 = 100.0,
                /// coupling spring-damper stiffness [N/m]
                k2: f64 = 50.0,
                /// coupling damping [N s/m]
                c2: f64 = 0.5,
                /// quadratic coefficient [N/m^2]
                a: f64 = 10.0,
            }
            inputs { /// base displacement [m]
                base }
            dofs { /// first mass [m]
                x1: m1, /// second mass [m]
                x2: m2 }
            elements {
                ground: quadratic_spring(k1, a, x1 - base),
                coupling: spring_damper(k2, c2, x2 - x1),
            }
        }
    });
    expect_test::expect_file!["snapshots/two_mass.expanded.txt"].assert_eq(&out);
}
