model_macros::vehicle_model! {
    struct Osc {
        params { m: f64 = 1.0, k: f64 = 10.0 }
        dofs { z: m }
        elements {
            s: law(|d| k * d, z),
        }
    }
}

fn main() {}
