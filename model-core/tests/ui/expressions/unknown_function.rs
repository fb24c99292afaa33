model_macros::vehicle_model! {
    struct Pendulum {
        params { m: f64 = 1.0, k: f64 = 10.0 }
        dofs { phi: m }
        elements {
            s: spring(k, sinh(phi)),
        }
    }
}

fn main() {}
