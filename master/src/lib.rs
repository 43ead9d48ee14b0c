//! railcosim: the co-simulation master. Loads FMI 2.0 Co-Simulation FMUs from any tool through
//! their shared library (no model crate is linked), runs one at a fixed communication step or
//! couples several from an SSP 1.0 system description, and writes the CSV time series and the
//! run summary of DESIGN.md.
//!
//! * [`fmi`]: the 34 FMI 2.0 Co-Simulation functions, probed at once; checked calls.
//! * [`fmu`]: unpacking an `.fmu`, its modelDescription, instantiation.
//! * [`ssp`]: reading and validating `.ssd` / `.ssp` system descriptions.
//! * [`system`]: an SSP system as a run setup (connectors checked against the FMUs).
//! * [`engine`]: initialization (with connected-value propagation) and the step loop (Jacobi
//!   on one thread per component); an [`engine::Observer`] sees the outputs at every
//!   communication point.
//! * [`railway`]: the railway summary (peak Y/Q per wagon and curve), such an observer.
//! * [`strategy`]: `railcosim strategy a|b|c|d`, the four strategies on the reference scenario.
//! * [`study`]: `railcosim study`, the seed study's comparison (runs, summary), with
//!   [`report`] (`report.md`, the columns it reads) and [`plot`] (the PNG plots).
//! * [`progress`]: the simulated time of the run under way, for a progress display.
//! * [`input`], [`output`], [`value`], [`info`]: CSV inputs, CSV/JSON outputs, typed values,
//!   the `info` report.

pub mod cputime;
pub mod engine;
pub mod fmi;
pub mod fmu;
pub mod info;
pub mod input;
pub mod output;
pub mod plot;
pub mod progress;
pub mod railway;
pub mod report;
pub mod ssp;
pub mod strategy;
pub mod study;
pub mod system;
pub mod value;
pub use model_description::xmltree;
