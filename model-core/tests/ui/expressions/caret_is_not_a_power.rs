// `^` is an exclusive or in Rust, not a power.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0, a: f64 = 3.0 }
        dofs { x: m }
        elements {
            s: spring(k, x^2),
            q: law(|d, v| k * d^3 + a * (d - v)^2, x),
        }
    }
}

fn main() {}
