//! Sine and cosine of the small angles of the step loop (body attitudes, wheelset yaw and
//! roll, lead angles: a few 10 mrad) without a libm call.

/// Below this |a| (rad) the power series is used; above it libm.
const SERIES_LIMIT: f64 = 0.1;

/// `(sin a, cos a)`: for |a| <= 0.1 rad from their power series to the 11th and 10th power
/// (truncation below a^12 / 12! = 2e-21, so exact to rounding), otherwise `f64::sin_cos`. The
/// series costs a third of libm's general routine, and the step loop calls it some 300 times
/// per force evaluation.
#[inline]
pub fn sin_cos(a: f64) -> (f64, f64) {
    if a.abs() > SERIES_LIMIT || a.is_nan() {
        return a.sin_cos();
    }
    // Horner in a^2 with the reciprocals of the factorial ratios (no division).
    const C: [f64; 5] = [1.0 / 2.0, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0];
    const S: [f64; 5] = [1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0, 1.0 / 110.0];
    let a2 = a * a;
    let c = 1.0
        - a2 * C[0] * (1.0 - a2 * C[1] * (1.0 - a2 * C[2] * (1.0 - a2 * C[3] * (1.0 - a2 * C[4]))));
    let s = a
        * (1.0
            - a2 * S[0]
                * (1.0 - a2 * S[1] * (1.0 - a2 * S[2] * (1.0 - a2 * S[3] * (1.0 - a2 * S[4])))));
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against libm over [-0.2, 0.2] (both branches and the switch): within 2 ulp (the series'
    /// truncation is 1e-5 ulp; the rest is the Horner scheme's rounding).
    #[test]
    fn equals_libm_to_rounding() {
        let n = 200_001;
        for k in 0..n {
            let a = -0.2 + 0.4 * k as f64 / (n - 1) as f64;
            let (s, c) = sin_cos(a);
            let (s0, c0) = a.sin_cos();
            assert!(
                (s - s0).abs() <= 2.0 * f64::EPSILON * s0.abs(),
                "sin {a}: {s} vs {s0}"
            );
            assert!(
                (c - c0).abs() <= 2.0 * f64::EPSILON * c0.abs(),
                "cos {a}: {c} vs {c0}"
            );
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }
}
