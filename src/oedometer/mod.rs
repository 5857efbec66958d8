//! The paper's experiment: one-dimensional compression in an oedometer with particle
//! breakage.
//!
//! - [`config`]: the scene configuration (YAML schema, defaults, validation);
//! - [`procedure`]: the settings of a stage's breakage loop;
//! - [`sample`]: sample preparation;
//! - [`search_trace`]: the optional record of where the equilibrium searches' steps go;
//! - [`simulation`]: the stress-controlled loading procedure with breakage;
//! - [`snapshot`]: the HDF5 records (series rows, snapshots) of a simulation;
//! - `checkpoint_layout5`: the checkpoint content of the layouts before 6, still read.

mod checkpoint_layout5;
pub mod config;
pub mod procedure;
pub mod sample;
pub mod search_trace;
pub mod simulation;
pub mod snapshot;

pub use config::SceneConfig;
pub use simulation::{Simulation, StageProgress, StageRecord, StopReason};
