model_macros::vehicle_model! {
    struct Osc {
        params { m: f64 = 1.0, k: f64 = 10.0, z: f64 = 0.5 }
        dofs { z: m }
        elements {
            s: spring(k, z),
        }
    }
}

fn main() {}
