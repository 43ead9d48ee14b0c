//! The centre plate: the carbody's pivot on the bolster (vertical ring support with lift-off,
//! the bowl's rim as a lateral and longitudinal stop, yaw friction).
//!
//! A: bolster. B: carbody. Point: the centre of the bearing surface, (0, 0,
//! centre_plate_height) from the bogie centre at rail level. Reference: the nominal assembly,
//! plate resting unloaded in the bowl, centred. Laws:
//! - vertical: a ring of radius R = bowl_diameter / 2 with the total stiffness K spread evenly
//!   along it (K / (2 pi R) per metre of ring), compression only. At ring angle phi (point
//!   (R cos phi, R sin phi, 0)) the compression is delta = -(u_z + R (theta_x sin phi - theta_y
//!   cos phi)) = a + b cos(phi - phi0); the force and the roll/pitch moments are the integrals
//!   of K/(2 pi) max(0, delta) over the ring, taken in closed form: with alpha = acos(-a/b) the
//!   half-angle in contact, int max(0, delta) = 2 (a alpha + b sin alpha) and int max(0,
//!   delta) cos(phi - phi0) = 2 a sin alpha + b (alpha + sin alpha cos alpha) (alpha = pi in full
//!   contact: 2 pi a and pi b). In full contact this is a vertical spring K and a roll and pitch
//!   stiffness K R^2 / 2; beyond that one side lifts off and the moment saturates.
//! - horizontal: the plate's friction in its bowl, an isotropic elasto-plastic slider on
//!   (u_x, u_y) with stick stiffness k_h, capped at mu N; in parallel the rim, free within the
//!   radial clearance c, then -k_rim (rho - c) along the radial direction of (u_x, u_y). Without
//!   the friction the carbody would float freely within the clearance (no stiffness at all on
//!   tangent track, a singular static equilibrium).
//! - yaw: an elasto-plastic slider on the relative yaw angle, stick stiffness k_psi, breakaway
//!   torque mu N (2/3) R (a disc of radius R under uniform pressure), N the ring's vertical force.
//!   The yaw and horizontal sliders share mu but not their capacity (the coupling of sliding and
//!   turning on one face is neglected).

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::{slider, RelativeMotion, Wrench};
use crate::data::WagonData;

/// The hidden state of the centre plate: its friction sliders' slip coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CentrePlateState {
    /// Relative yaw angle at which the yaw slider is unstressed, rad.
    pub yaw_slip: f64,
    /// Horizontal position (x, y) at which the horizontal slider is unstressed, m.
    pub horizontal_slip: [f64; 2],
}

/// One centre plate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentrePlate {
    /// Radius of the ring support (the bowl's rim), m.
    pub radius: f64,
    /// Total vertical stiffness of the ring, N/m.
    pub vertical_stiffness: f64,
    /// Radial play in the bowl, m.
    pub rim_clearance: f64,
    /// Stiffness of the rim beyond the play, N/m.
    pub rim_stiffness: f64,
    /// Yaw friction coefficient.
    pub yaw_friction: f64,
    /// Stick stiffness of the yaw slider, N m/rad.
    pub yaw_stick_stiffness: f64,
    /// Stick stiffness of the horizontal slider, N/m.
    pub horizontal_stick_stiffness: f64,
}

/// The centre plate's forces, for tests and outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentrePlateForces {
    /// The wrench on the carbody.
    pub wrench: Wrench,
    /// The ring's vertical force (N >= 0), N.
    pub normal_force: f64,
    /// Half-angle of the ring in contact, rad (pi: full contact, 0: lifted off).
    pub contact_half_angle: f64,
    /// The yaw friction's breakaway torque mu N (2/3) R at this normal force, N m.
    pub breakaway_torque: f64,
    /// The horizontal friction force on the carbody (x, y), N (the rest of the horizontal
    /// force is the rim's).
    pub horizontal_friction: [f64; 2],
}

impl CentrePlate {
    /// From the wagon data.
    pub fn from_data(d: &WagonData) -> CentrePlate {
        let c = &d.centre_plate;
        CentrePlate {
            radius: c.bowl_diameter / 2.0,
            vertical_stiffness: c.vertical_stiffness,
            rim_clearance: c.rim_clearance,
            rim_stiffness: c.rim_stiffness,
            yaw_friction: c.yaw_friction,
            yaw_stick_stiffness: c.yaw_stick_stiffness,
            horizontal_stick_stiffness: c.horizontal_stick_stiffness,
        }
    }

    /// The centre plate point in bogie coordinates.
    pub fn point(d: &WagonData) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, d.geometry.centre_plate_height)
    }

    /// The slider state in which the plate, at motion `m`, has no friction force or torque: every
    /// slip coordinate at the current displacement (for the initial state after a static solve).
    pub fn unstressed_state(&self, m: &RelativeMotion) -> CentrePlateState {
        CentrePlateState {
            yaw_slip: m.rotation.z,
            horizontal_slip: [m.displacement.x, m.displacement.y],
        }
    }

    /// The wrench on the carbody (B) in the bolster's axes and the next slider state.
    pub fn evaluate(
        &self,
        state: &CentrePlateState,
        m: &RelativeMotion,
    ) -> (Wrench, CentrePlateState) {
        let (f, s) = self.evaluate_detailed(state, m);
        (f.wrench, s)
    }

    /// As [`CentrePlate::evaluate`], with the normal force, contact angle and breakaway torque.
    pub fn evaluate_detailed(
        &self,
        state: &CentrePlateState,
        m: &RelativeMotion,
    ) -> (CentrePlateForces, CentrePlateState) {
        let r = self.radius;
        let (u, th) = (&m.displacement, &m.rotation);
        // delta(phi) = a + b cos(phi - phi0), b cos phi0 = R theta_y, b sin phi0 = -R theta_x
        let a = -u.z;
        let (bc, bs) = (r * th.y, -r * th.x);
        let b = (bc * bc + bs * bs).sqrt(); // (no hypot: mm and mrad cannot overflow)
        let (i0, ic, alpha) = if a >= b {
            (2.0 * PI * a, PI * b, PI)
        } else if a <= -b {
            (0.0, 0.0, 0.0)
        } else {
            let alpha = (-a / b).acos();
            let (sa, ca) = alpha.sin_cos();
            (
                2.0 * (a * alpha + b * sa),
                2.0 * a * sa + b * (alpha + sa * ca),
                alpha,
            )
        };
        let per_radian = self.vertical_stiffness / (2.0 * PI);
        let normal = per_radian * i0;
        // int f cos(phi) = cos(phi0) Ic, int f sin(phi) = sin(phi0) Ic; moment of an upward
        // force f at (R cos phi, R sin phi): (R sin phi f, -R cos phi f, 0).
        let (cos0, sin0) = if b > 0.0 {
            (bc / b, bs / b)
        } else {
            (1.0, 0.0)
        };
        let mx = per_radian * r * sin0 * ic;
        let my = -per_radian * r * cos0 * ic;

        // rim: a radial stop beyond the play
        let rho = (u.x * u.x + u.y * u.y).sqrt();
        let over = rho - self.rim_clearance;
        let (fx, fy) = if over > 0.0 {
            let k = -self.rim_stiffness * over / rho;
            (k * u.x, k * u.y)
        } else {
            (0.0, 0.0)
        };

        // horizontal friction: isotropic slider, capped at mu N
        let kh = self.horizontal_stick_stiffness;
        let [sx, sy] = state.horizontal_slip;
        let (tx, ty) = (-kh * (u.x - sx), -kh * (u.y - sy));
        let trial = (tx * tx + ty * ty).sqrt();
        let cap = self.yaw_friction * normal;
        let (hx, hy, horizontal_slip) = if trial <= cap {
            (tx, ty, state.horizontal_slip)
        } else {
            let (hx, hy) = (tx * cap / trial, ty * cap / trial);
            (hx, hy, [u.x + hx / kh, u.y + hy / kh])
        };

        let breakaway = self.yaw_friction * normal * (2.0 / 3.0) * r;
        let (mz, yaw_slip) = slider(self.yaw_stick_stiffness, th.z, state.yaw_slip, breakaway);
        (
            CentrePlateForces {
                wrench: Wrench {
                    force: Vector3::new(fx + hx, fy + hy, normal),
                    moment: Vector3::new(mx, my, mz),
                },
                normal_force: normal,
                contact_half_angle: alpha,
                breakaway_torque: breakaway,
                horizontal_friction: [hx, hy],
            },
            CentrePlateState {
                yaw_slip,
                horizontal_slip,
            },
        )
    }
}
