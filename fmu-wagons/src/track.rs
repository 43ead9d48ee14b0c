//! Track-following frames: the moving reference of every body (as SIMPACK's track joint).
//!
//! A body's coordinates are taken relative to the frame at its own arc length `s`: the frame's
//! origin is the centreline point r0(s), its axes are x along the tangent (forward), y to the
//! left in the track plane, z normal to the track plane (up). The frame rotates with s; its
//! angular velocity is `Omega(s) * ds/dt` (track axes), and `Omega' = dOmega/ds` gives the Euler
//! terms in transitions. Everything here is SI.

use nalgebra::{Matrix3, Vector3};

/// The track frame at one arc length and its rates along the track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Arc length (chainage) of the frame origin, m.
    pub s: f64,
    /// Centreline point in global axes (plan x, plan y, elevation z), m.
    pub position: Vector3<f64>,
    /// Rotation global <- track.
    pub rotation: Matrix3<f64>,
    /// Angular velocity of the frame per unit arc length, in track axes, 1/m
    /// (`R^T dR/ds = [Omega]x`).
    pub omega: Vector3<f64>,
    /// `dOmega/ds` in track axes, 1/m^2.
    pub omega_rate: Vector3<f64>,
    /// Signed curvature, 1/m (positive: left-hand curve).
    pub curvature: f64,
    /// Cant angle, rad (positive: right rail raised; the track plane is rolled by -phi).
    pub cant_angle: f64,
    /// Gradient dz/ds (positive uphill).
    pub grade: f64,
}

impl Frame {
    /// The frame of a straight level track along global x, at arc length s.
    pub fn tangent(s: f64) -> Frame {
        Frame {
            s,
            position: Vector3::new(s, 0.0, 0.0),
            rotation: Matrix3::identity(),
            omega: Vector3::zeros(),
            omega_rate: Vector3::zeros(),
            curvature: 0.0,
            cant_angle: 0.0,
            grade: 0.0,
        }
    }

    /// The frame of a level circular curve of signed curvature `kappa` (1/m) starting at the
    /// origin heading along global x, with a constant cant angle `cant_angle` (rad, positive
    /// raises the right rail). Used by tests as an analytic frame.
    pub fn circle(s: f64, kappa: f64, cant_angle: f64) -> Frame {
        let heading = kappa * s;
        let position = if kappa == 0.0 {
            Vector3::new(s, 0.0, 0.0)
        } else {
            Vector3::new(heading.sin() / kappa, (1.0 - heading.cos()) / kappa, 0.0)
        };
        let roll = -cant_angle;
        let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), heading);
        let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
        let rotation = (rz * rx).into_inner();
        // Omega = Rx^T e_z kappa (the heading rate seen in the rolled track axes).
        let omega = rx.inverse() * Vector3::new(0.0, 0.0, kappa);
        Frame {
            s,
            position,
            rotation,
            omega,
            omega_rate: Vector3::zeros(),
            curvature: kappa,
            cant_angle,
            grade: 0.0,
        }
    }

    /// A point given in track coordinates (x along, y left, z up) in global axes, m.
    #[inline]
    pub fn to_global(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.position + self.rotation * p
    }

    /// Gravity (m/s^2) in track axes, for gravitational acceleration `g` (m/s^2) along global -z.
    #[inline]
    pub fn gravity(&self, g: f64) -> Vector3<f64> {
        self.rotation.transpose() * Vector3::new(0.0, 0.0, -g)
    }
}
