// A bump stop's gap and stiffness must be non-negative.
model_macros::vehicle_model! {
    struct Body {
        params { m: f64 = 1.0, k: f64 = 2.0e5, gap: f64 = 0.03 }
        dofs { y: m }
        elements {
            stop: bump_stop(k, -gap, y),
            upper: bump_stop_upper(-k, gap, y),
        }
    }
}

fn main() {}
