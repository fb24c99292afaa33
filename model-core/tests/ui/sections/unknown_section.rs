model_macros::vehicle_model! {
    struct Osc {
        parms { m: f64 = 1.0 }
        dofs { z: m }
    }
}

fn main() {}
