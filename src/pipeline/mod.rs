//! Pipeline: the [`World`] that owns a scene and advances it one time step at a time, and
//! the per-particle loads (stress tensors, contact counts) the breakage model reads.

mod contact_step;
pub mod error;
mod force_pass;
pub mod loads;
mod release;
pub mod state;
pub mod world;

pub use error::StepError;
pub use loads::ParticleLoads;
pub use state::WorldState;
pub use world::World;
