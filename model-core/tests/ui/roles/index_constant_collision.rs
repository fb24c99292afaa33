// The state-index constants (`X`, `X_DOT`) must not collide with each
// other or with the model's associated items.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        dofs { nq: m, x: m, x_dot: m }
        elements { s: spring(k, nq), t: spring(k, x), u: spring(k, x_dot) }
    }
}

fn main() {}
