//! Multibody dynamics of the wagon group: bodies in track-following frames.

pub mod body;
