//! WagonGroup: the multibody model of four heavy-haul wagons inside the train.
//!
//! Stages: `contact` (wheel-rail profiles, contact geometry, normal and creep forces), `data`
//! (the wagon data file), `elements` (the bogie's force elements), more to come (`track`,
//! `bodies`, `pipeline`).

pub mod contact;
pub mod data;
pub mod elements;
