// One DOF per role, one role per DOF.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        dofs { z_c: m, y_c: m, theta_c: m }
        elements { s: spring(k, z_c), t: spring(k, y_c), r: spring(k, theta_c) }
        roles { bounce: z_c, lateral: z_c, roll: theta_c, roll: y_c }
    }
}

fn main() {}
