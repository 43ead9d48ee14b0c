//! Running, curving and grade resistance of one vehicle.
//!
//! Running resistance (railway form): w [N/kN] = C0 + C1 V + C2 V^2 with V in km/h, where
//! C_k = c_k + d_k / q0 (q0 the axle load in t); the force is w 1e-3 m g, opposing the motion.
//! Curving resistance: w = coefficient * mean |curvature| over the vehicle's length (N/kN), i.e.
//! 700/R over the part of the vehicle in the curve, transitions by their curvature.
//! Grade: m g dz/ds at the vehicle's centre (the slope line), positive uphill.

use crate::scenario::RunningResistanceData;

/// Running resistance in force form: |F| = r0 + r1 |v| + r2 v^2 (N, v in m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningResistance {
    pub r0: f64,
    pub r1: f64,
    pub r2: f64,
}

impl RunningResistance {
    /// From the railway coefficients, for a vehicle of `mass` kg on `axles` axles under `gravity`.
    pub fn new(d: &RunningResistanceData, mass: f64, axles: u32, gravity: f64) -> Self {
        let q0 = mass / axles as f64 / 1000.0; // t per axle
        let weight_kn = mass * gravity * 1e-3; // kN
        let kmh = 3.6;
        let c = |k: usize| d.coefficients[k] + d.per_axle_load_coefficients[k] / q0;
        RunningResistance {
            r0: weight_kn * c(0),
            r1: weight_kn * c(1) * kmh,
            r2: weight_kn * c(2) * kmh * kmh,
        }
    }

    /// Magnitude at speed v (m/s), N.
    #[inline]
    pub fn magnitude(&self, v: f64) -> f64 {
        let a = v.abs();
        self.r0 + a * (self.r1 + a * self.r2)
    }

    /// A blend: (1 - w) self + w other.
    pub fn blend(&self, other: &RunningResistance, w: f64) -> RunningResistance {
        RunningResistance {
            r0: self.r0 + w * (other.r0 - self.r0),
            r1: self.r1 + w * (other.r1 - self.r1),
            r2: self.r2 + w * (other.r2 - self.r2),
        }
    }
}

/// Curving resistance of a vehicle per unit mean |curvature| over its length, N m: the
/// specific resistance `coefficient / R` (N/kN, R in m) times the weight in kN. Divided by the
/// vehicle's length it is the force per rad of |curvature| integral over the vehicle.
#[inline]
pub fn curving_coefficient(coefficient: f64, mass: f64, gravity: f64) -> f64 {
    coefficient * 1e-3 * mass * gravity
}

/// The direction factor of a resistance at speed v: -sign(v), linear through zero below the
/// regularisation speed v_reg (m/s) so that the force does not jump at standstill; the
/// argument is 1 / v_reg (s/m).
#[inline]
pub fn opposing(v: f64, inv_v_reg: f64) -> f64 {
    -(v * inv_v_reg).clamp(-1.0, 1.0)
}
