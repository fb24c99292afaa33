// An inertia that is not positive with the default parameters.
model_macros::vehicle_model! {
    struct Osc {
        params { m: f64 = 1.0, k: f64 = 100.0 }
        dofs { z: m - 1.0, y: -2.0 }
        elements {
            spring: spring(k, z),
            other: spring(k, y),
        }
    }
}

fn main() {}
