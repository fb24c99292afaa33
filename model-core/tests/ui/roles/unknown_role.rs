// The roles are bounce, lateral, roll, pitch and yaw.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        dofs { z_c: m, y_c: m }
        elements { s: spring(k, z_c), t: spring(k, y_c) }
        roles { bounse: z_c, sway: y_c }
    }
}

fn main() {}
