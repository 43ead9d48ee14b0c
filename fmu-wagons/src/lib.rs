//! WagonGroup: the multibody model of four heavy-haul wagons inside the train.
//!
//! Stages: `contact` (wheel-rail profiles, contact geometry, normal and creep forces), `data`
//! (the wagon data file), `elements` (the bogie's force elements), `track` (track-following
//! frames), `dynamics` (bodies in their frames, integrator, statics), `group` (the assembled
//! four-wagon model).

pub mod angle;
pub mod contact;
pub mod data;
pub mod dynamics;
pub mod elements;
pub mod fmu;
pub mod group;
pub mod signal;
pub mod track;

pub use fmu::WagonGroupModel;
