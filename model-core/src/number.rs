//! Numbers as text: the shortest decimal that reads back to the same
//! `f64`, in exponent form where that is shorter.
//!
//! Rust's `{}` prints the shortest round-trip digits but never an
//! exponent (`1e-300` becomes a 300-digit decimal); `{:e}` prints the same
//! digits always with one (`0.5` becomes `5e-1`). [`Shortest`] picks the
//! shorter of the two, so every number written by the crate is both exact
//! and compact:
//!
//! ```
//! use model_core::number::Shortest;
//! assert_eq!(Shortest(1e-300).to_string(), "1e-300");
//! assert_eq!(Shortest(-4.879400565618164e-143).to_string(), "-4.879400565618164e-143");
//! assert_eq!(Shortest(0.5).to_string(), "0.5");
//! assert_eq!(Shortest(250.0).to_string(), "250");
//! assert_eq!(Shortest(1e21).to_string(), "1e21");
//! let x = 0.1 + 0.2;
//! assert_eq!(Shortest(x).to_string().parse::<f64>(), Ok(x));
//! ```

use std::fmt;

/// Displays an `f64` in shortest round-trip form (see the module docs);
/// `NaN`, `inf` and `-inf` as Rust prints them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shortest(pub f64);

impl fmt::Display for Shortest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let plain = format!("{}", self.0);
        if !self.0.is_finite() {
            return f.write_str(&plain);
        }
        let exp = format!("{:e}", self.0);
        // Ties keep the plain form: `100` rather than `1e2`.
        f.write_str(if exp.len() < plain.len() {
            &exp
        } else {
            &plain
        })
    }
}

/// [`Shortest`] as a `String`.
pub fn shortest(v: f64) -> String {
    Shortest(v).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every value reads back bit for bit, and no form is longer than the
    /// plain decimal.
    #[test]
    fn shortest_round_trips_bit_for_bit() {
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-300,
            -4.879400565618164e-143,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            123_456_789.0,
            1e15,
            1e16,
            0.001,
            0.000_1,
            std::f64::consts::PI,
        ];
        // A deterministic spread over the whole exponent range.
        let mut bits: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let v = f64::from_bits(bits);
            if v.is_finite() {
                values.push(v);
            }
        }
        for v in values {
            let s = shortest(v);
            let back: f64 = s.parse().unwrap_or(f64::NAN);
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} -> {s}");
            assert!(s.len() <= format!("{v}").len(), "{s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert_eq!(shortest(f64::NAN), "NaN");
        assert_eq!(shortest(f64::NEG_INFINITY), "-inf");
    }
}
