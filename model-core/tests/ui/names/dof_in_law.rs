// A force law sees the state only through its deflection and rate.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        inputs { u }
        dofs { x: m, y: m }
        elements { s: law(|d, v| k * (1.0 + u) * d + y, x) }
    }
}

fn main() {}
