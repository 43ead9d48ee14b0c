//! TrainLTD: the longitudinal dynamics of the whole heavy-haul train (one DOF per vehicle), as
//! a model crate (rlib) of the `TrainLTD` FMI 2.0 Co-Simulation FMU.
//!
//! * [`scenario`]: the TOML data model and its validation (every physical value from the file);
//! * [`route`]: chainage -> curvature (clothoid transitions), cant, grade (vertical curves),
//!   elevation, heading and plan position; reused by the wagon crate for its track frames;
//! * [`draft_gear`]: the hysteretic draft gear with slack, envelopes, locked branch, solid stop;
//! * [`resistance`], [`traction`]: running/curving/grade resistance; notches, dynamic brake, schedule;
//! * [`bodies`]: blocks of consecutive vehicles as 1-DOF bodies, their forces on a borrowed
//!   state (strategies b and c inside WagonGroup);
//! * [`train`]: the assembled train, its state, forces and the fixed-step integrator;
//! * [`initial`]: the quasi-static initial state of uniform acceleration;
//! * [`energy`]: the energy accumulators and report;
//! * [`fmu`]: [`TrainLtdModel`], the `model_description::export::Model` implementation.
//!
//! Vehicles are numbered from the tail (1-based in names, 0-based in indices); coupler c joins
//! vehicle c (rear) and c + 1 (front); forces are tension positive; SI units.

pub mod bodies;
pub mod draft_gear;
pub mod energy;
pub mod fmu;
pub mod initial;
pub mod resistance;
pub mod route;
pub mod scenario;
pub mod traction;
pub mod train;

pub use fmu::TrainLtdModel;
pub use scenario::{Scenario, ScenarioError};
pub use train::{GroupMotion, Train};
