//! Everything FMI 2.0 knows, written once.
//!
//! * [`description`]: the modelDescription data model (what a `modelDescription.xml` says).
//! * [`variables`]: the variable table a model declares; its builder refuses every combination
//!   FMI 2.0 forbids, so a model cannot export an illegal interface.
//! * [`xml`]: the writer and reader of `modelDescription.xml` (quick-xml).
//! * [`guid`]: the deterministic GUID of a variable table.
//! * [`export`]: the Co-Simulation export layer: the [`export::Model`] trait a model implements and
//!   the [`export_fmu!`] macro a thin FMU crate invokes to emit all 34 `fmi2*` C symbols.
//! * [`state`]: byte (de)serialization helpers for FMU states.
//! * [`number`]: the one shortest-round-trip number formatter (XML, CSV, messages).
//! * [`uri`]: `file:` URIs <-> local paths (POSIX and Windows forms), for every crate.
//! * [`xmltree`]: the namespace-aware XML element tree both XML readers of the project walk.

pub mod description;
pub mod export;
pub mod guid;
pub mod number;
pub mod state;
pub mod units;
pub mod uri;
pub mod variables;
pub mod xml;
pub mod xmltree;

pub use description::*;
pub use variables::{VarBuilder, VariableTable, VariableTableError};
