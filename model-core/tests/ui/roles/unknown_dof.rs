// A role names a declared degree of freedom.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        dofs { z_c: m, y_c: m }
        elements { s: spring(k, z_c), t: spring(k, y_c) }
        roles { bounce: z_cc, lateral: y_c }
    }
}

fn main() {}
