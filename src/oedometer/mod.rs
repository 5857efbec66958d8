//! The paper's experiment: one-dimensional compression in an oedometer with particle
//! breakage.
//!
//! - [`config`]: the scene configuration (YAML schema, defaults, validation);
//! - [`sample`]: sample preparation;
//! - [`simulation`]: the stress-controlled loading procedure with breakage.

pub mod config;
pub mod sample;
pub mod simulation;

pub use config::SceneConfig;
pub use simulation::{Simulation, StageRecord, StopReason};
