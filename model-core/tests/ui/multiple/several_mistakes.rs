// Independent mistakes in one model, all reported by a single compile.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = abc, c: f64 = 2.0, m: f64 = 3.0 }
        inputs { z0 }
        dofs { z: m, theta: j }
        elements {
            a: sprung(k, z),
            b: damper(c, z, theta),
            d: spring(k, z0 * 2.0),
            e: spring(k, thetaa),
            f: spring(k, sinh(z)),
        }
    }
}

fn main() {}
