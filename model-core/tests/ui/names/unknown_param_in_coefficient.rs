model_macros::vehicle_model! {
    struct Osc {
        params { m: f64 = 1.0, k_z: f64 = 10.0 }
        dofs { z: m }
        elements {
            s: spring(k_zz, z),
        }
    }
}

fn main() {}
