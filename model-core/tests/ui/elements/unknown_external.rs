// A stateful element naming an external that is not declared.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0 }
        dofs { z: m }
        externals {
            air: model_core::airspring::AirSpringElement { m_b, t_b, m_f, t_f },
        }
        elements {
            s: stateful(air_spring, z),
        }
    }
}

fn main() {}
