// A declaration that does not parse still declares its struct, so that
// code naming the model reports only the declaration's mistake.
model_macros::vehicle_model! {
    pub struct Osc {
        params { m: f64 = 1.0 }
        dofs { z: m }
        elements {
            spring: spring(100.0 z),
        }
    }
}

fn uses(_model: &Osc) {}

fn main() {}
