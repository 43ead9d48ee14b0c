//! The bogie's force elements: adapter pads, spring nests, friction wedges, bolster gibs, centre
//! plate, side bearings. Each is one small type built from the wagon data (`from_data`).
//!
//! # Convention shared by every element
//! An element joins body A and body B at its point. Its input is the [`RelativeMotion`] of B
//! relative to A at that point, in A's axes (x forward, y left, z up), measured from the
//! element's reference position: the nominal assembly of the data file, with every element
//! undeformed (a preloaded element says so and states its reference force). Its output is the
//! [`Wrench`] it applies to B at that point, in A's axes; A receives the opposite wrench at the
//! same point.
//!
//! Stateless elements have `fn wrench(&self, m: &RelativeMotion) -> Wrench`. Elements with hidden
//! state (friction sliders) have `fn evaluate(&self, state: &S, m: &RelativeMotion) ->
//! (Wrench, S)`: no side effect, the returned trial state is committed by the caller only at an
//! accepted step (so multi-stage and Newton trial evaluations are harmless). Nothing allocates.
//!
//! Friction is an elasto-plastic slider with a finite stick stiffness k (a data value): the
//! force is -k (u - u_slip) in stick; in slip it is capped at mu N and the slip coordinate
//! follows, u_slip = u - F_cap / k. Never a tanh.

use nalgebra::Vector3;

pub mod adapter_pad;
pub mod bolster_gib;
pub mod centre_plate;
pub mod friction_wedge;
pub mod side_bearing;
pub mod spring_nest;

pub use adapter_pad::AdapterPad;
pub use bolster_gib::BolsterGib;
pub use centre_plate::{CentrePlate, CentrePlateState};
pub use friction_wedge::{ColumnSide, FrictionWedge, WedgeForces, WedgeState};
pub use side_bearing::SideBearing;
pub use spring_nest::SpringNest;

/// Motion of the element's body B relative to its body A at the element's point, in A's axes
/// (x forward, y left, z up), measured from the element's reference (nominal, undeformed
/// assembly) position: m, m/s, small rotation vector rad, rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RelativeMotion {
    /// Displacement of B's point relative to A's, m.
    pub displacement: Vector3<f64>,
    /// Velocity of B's point relative to A's, m/s.
    pub velocity: Vector3<f64>,
    /// Small rotation vector of B relative to A, rad.
    pub rotation: Vector3<f64>,
    /// Angular velocity of B relative to A, rad/s.
    pub angular_velocity: Vector3<f64>,
}

impl RelativeMotion {
    /// A pure displacement (no velocity, no rotation), m.
    pub fn displaced(displacement: Vector3<f64>) -> RelativeMotion {
        RelativeMotion {
            displacement,
            ..RelativeMotion::default()
        }
    }
}

/// The element's action on B at the element's point, in A's axes; A receives the opposite.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Force on B, N.
    pub force: Vector3<f64>,
    /// Moment on B about the element's point, N m.
    pub moment: Vector3<f64>,
}

/// One elasto-plastic friction slider along one direction: the force on B opposes B's
/// displacement `u` from its slip coordinate `slip`; in stick F = -k (u - slip), in slip
/// |F| = cap and the slip coordinate follows. Returns (force, new slip coordinate).
#[inline]
pub(crate) fn slider(stiffness: f64, u: f64, slip: f64, cap: f64) -> (f64, f64) {
    let trial = -stiffness * (u - slip);
    let cap = cap.max(0.0);
    if trial.abs() <= cap {
        (trial, slip)
    } else {
        let f = cap.copysign(trial);
        (f, u + f / stiffness)
    }
}

/// A one-sided spring beyond a clearance, symmetric: the force on B for a displacement `u`
/// (zero within +-clearance, then -k (|u| - clearance) against the motion), N.
#[inline]
pub(crate) fn clearance_spring(stiffness: f64, clearance: f64, u: f64) -> f64 {
    let over = u.abs() - clearance;
    if over > 0.0 {
        -stiffness * over.copysign(u)
    } else {
        0.0
    }
}
