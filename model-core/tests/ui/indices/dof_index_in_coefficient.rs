// An index variable that stands for a DOF cannot be a coefficient.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0 }
        dofs { z1: m, z2: m }
        elements {
            s[z = z1, z2]: spring(z, z2 - z1),
        }
    }
}

fn main() {}
