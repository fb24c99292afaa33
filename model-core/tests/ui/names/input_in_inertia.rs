// An input cannot set an inertia; the error says where inputs can appear.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        inputs { u }
        dofs { x: m * u }
        elements { s: spring(k * (1.0 + u), x - u) }
    }
}

fn main() {}
