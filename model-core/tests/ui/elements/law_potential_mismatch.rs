// A law's potential must integrate its conservative part, dV/dd = f(d, 0).
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0, k3: f64 = 5.0 }
        dofs { x: m }
        elements {
            s: law(|d, v| k * d + k3 * d.powi(3) + v, x, potential = |d| 0.5 * k * d.powi(2) + k3 * d.powi(4)),
            t: law(|d, v| k * d, x, energy = |d| 0.5 * k * d.powi(2)),
            u: law(|d, v| k * d, x, potential = |d, v| 0.5 * k * d.powi(2)),
        }
    }
}

fn main() {}
