//! The paper's experiment: one-dimensional compression in an oedometer with particle
//! breakage.
//!
//! - [`config`]: the scene configuration (YAML schema, defaults, validation);
//! - [`sample`]: sample preparation;
//! - [`simulation`]: the stress-controlled loading procedure with breakage;
//! - [`snapshot`]: the HDF5 records (series rows, snapshots) of a simulation.

pub mod config;
pub mod sample;
pub mod simulation;
pub mod snapshot;

pub use config::SceneConfig;
pub use simulation::{Simulation, StageProgress, StageRecord, StopReason};
