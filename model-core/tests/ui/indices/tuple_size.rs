// A tuple index value with the wrong number of entries.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        dofs { z1: m, z2: m }
        elements {
            s[(z, w) = (z1, 1.0), (z2)]: spring(k, w * z),
        }
    }
}

fn main() {}
