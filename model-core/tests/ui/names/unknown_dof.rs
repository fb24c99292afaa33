model_macros::vehicle_model! {
    struct Roll {
        params { m: f64 = 1.0, j: f64 = 1.0, k: f64 = 10.0 }
        dofs { z_c: m, y_c: m, theta_c: j }
        elements {
            bar: torsion(k, theta_cc),
        }
    }
}

fn main() {}
