//! The one number formatter of the project: the shortest text that reads back as exactly the
//! same double, for modelDescription.xml (xs:double), CSV cells and messages.

use std::fmt::Write as _;

/// How infinities and NaN are spelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NonFinite {
    /// `NaN`, `inf`, `-inf`: what Python's `float()` (fmpy, numpy) reads.
    Python,
    /// `NaN`, `INF`, `-INF`: the xs:double lexical space.
    XsDouble,
}

/// Appends a text that reads back as exactly `v`, with the shortest round-trip digits (Rust's
/// `Display`, never an exponent); outside 1e-4 <= |v| < 1e15 the same digits with an exponent
/// (`LowerExp`) when that is shorter (`1e-7`, `1e300`), as Python's `repr` switches to exponents
/// only for very small and very large magnitudes. Inside that range the plain form is kept even
/// where an exponent would save a few characters (`100000`, not `1e5`). No allocation once `out`
/// has grown (the CSV writer calls it per cell).
pub fn write_shortest(out: &mut String, v: f64, non_finite: NonFinite) {
    if !v.is_finite() {
        out.push_str(match (v.is_nan(), v > 0.0, non_finite) {
            (true, _, _) => "NaN",
            (false, true, NonFinite::Python) => "inf",
            (false, false, NonFinite::Python) => "-inf",
            (false, true, NonFinite::XsDouble) => "INF",
            (false, false, NonFinite::XsDouble) => "-INF",
        });
        return;
    }
    let start = out.len();
    let _ = write!(out, "{v}");
    let plain = out.len() - start;
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e15).contains(&a) {
        // Written behind the plain form and moved in place.
        let _ = write!(out, "{v:e}");
        let exp = out.len() - start - plain;
        if exp < plain {
            out.replace_range(start..start + plain, "");
        } else {
            out.truncate(start + plain);
        }
    }
}

/// [`write_shortest`] into a new string.
pub fn shortest(v: f64, non_finite: NonFinite) -> String {
    let mut s = String::new();
    write_shortest(&mut s, v, non_finite);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shortest_round_trips_and_switches_to_exponents_only_at_the_extremes() {
        for v in [
            0.1,
            1.0 / 3.0,
            1e-7,
            1e300,
            -2.5e-320,
            123456.0,
            1e15,
            9.99e14,
            0.0,
            -0.0,
        ] {
            let s = shortest(v, NonFinite::Python);
            assert_eq!(
                s.parse::<f64>().unwrap().to_bits(),
                v.to_bits(),
                "{v} -> {s}"
            );
        }
        assert_eq!(shortest(1e-7, NonFinite::Python), "1e-7");
        assert_eq!(shortest(1e300, NonFinite::Python), "1e300");
        assert_eq!(shortest(100000.0, NonFinite::Python), "100000");
        assert_eq!(shortest(0.0001, NonFinite::Python), "0.0001");
        assert_eq!(shortest(f64::INFINITY, NonFinite::Python), "inf");
        assert_eq!(shortest(f64::NEG_INFINITY, NonFinite::XsDouble), "-INF");
        assert_eq!(shortest(f64::NAN, NonFinite::XsDouble), "NaN");
    }
}
