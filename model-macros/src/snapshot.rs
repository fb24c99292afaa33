//! Expansion snapshot of a small model: shows in review what a change to
//! the code generator does to the generated code. Refresh with
//! `UPDATE_SNAPSHOTS=1 cargo test -p model-macros snapshot`.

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
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/src/snapshots/two_mass.expanded.txt"
    );
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(path, &out).expect("writes the snapshot");
        return;
    }
    let want = std::fs::read_to_string(path).expect("reads the snapshot");
    if want != out {
        let first = want
            .lines()
            .zip(out.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(want.lines().count().min(out.lines().count()));
        panic!(
            "the expansion differs from {path} from line {}; review and refresh with UPDATE_SNAPSHOTS=1\n--- expected: {:?}\n+++ actual:   {:?}",
            first + 1,
            want.lines().nth(first),
            out.lines().nth(first)
        );
    }
}
