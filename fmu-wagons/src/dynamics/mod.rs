//! Multibody dynamics of the wagon group: bodies in track-following frames, the integrator and
//! the static equilibrium.

pub mod body;
pub mod integrator;
pub mod statics;
