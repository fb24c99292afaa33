// The second instance uses a DOF in a coefficient: it is reported, naming
// the instance, and never silently left out of the model.
model_macros::vehicle_model! {
    pub struct Probe {
        params { k: f64 = 1.0, m: f64 = 1.0 }
        inputs { u }
        dofs { x: m, y: m }
        elements { s[c = 1.0, y]: spring(c * k, x - u) }
    }
}

fn main() {}
