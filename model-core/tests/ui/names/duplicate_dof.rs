model_macros::vehicle_model! {
    struct Osc {
        params { m: f64 = 1.0, k: f64 = 10.0 }
        dofs { z: m, z: m }
        elements {
            s: spring(k, z),
        }
    }
}

fn main() {}
