// The coefficients of a polynomial spring are a bracketed list.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        dofs { z: m }
        elements {
            s: polynomial_spring(k, z),
            t: polynomial_spring([], z),
        }
    }
}

fn main() {}
