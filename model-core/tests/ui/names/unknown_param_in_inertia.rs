model_macros::vehicle_model! {
    struct Osc {
        params { m_c: f64 = 1.0, k: f64 = 10.0 }
        dofs { z: m_cc }
        elements {
            s: spring(k, z),
        }
    }
}

fn main() {}
