model_macros::vehicle_model! {
    struct Osc {
        params { m: f64 = 1.0, k: f64 = 10.0 }
        derived { k2 = 2.0 * k4, k4 = 4.0 * k }
        dofs { z: m }
        elements {
            s: spring(k2, z),
        }
    }
}

fn main() {}
