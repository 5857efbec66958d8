//! The complete dynamic state of a [`World`], for checkpoints: restoring it and stepping on
//! gives bitwise the same trajectory as never having stopped.
//!
//! The neighbour list is not stored: it is rebuilt on restore, which lists the same touching
//! pairs in the same (sorted) order, so every force sum is taken in the same order; pairs that
//! do not touch contribute exact zeros.

use super::release::SiblingRelease;
use super::world::World;
use crate::dynamics::{IntegrationParameters, Material, ParticleSet};
use crate::error::InvalidValue;
use crate::geometry::{PairKey, Wall};
use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Everything a world needs to continue exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldState {
    /// Particles with forces of the last evaluation (the next half kick reads them).
    pub particles: ParticleSet,
    /// Walls with position, velocity, and the last force and stiffness (read by servos).
    pub walls: Vec<Wall>,
    /// Material.
    pub material: Material,
    /// Integration parameters.
    pub params: IntegrationParameters,
    /// Keys of the listed pairs with tangential history (serialized as `(i << 32) | j`).
    pub pair_keys: Vec<PairKey>,
    /// Tangential history per pair (empty without friction), m.
    pub pair_shear: Vec<Vec3>,
    /// Sphere–wall tangential history.
    pub wall_shear: Vec<Vec3>,
    /// Sibling releases in progress.
    pub release: Vec<SiblingRelease>,
    /// Time step, s.
    pub dt: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
}

impl World {
    /// A copy of the state (see [`WorldState`]).
    pub fn state(&self) -> WorldState {
        WorldState {
            particles: self.particles.clone(),
            walls: self.walls.clone(),
            material: self.material.clone(),
            params: self.params.clone(),
            pair_keys: self.pairs.keys.clone(),
            pair_shear: self.pairs.shear.clone(),
            wall_shear: self.wall_shear.clone(),
            release: self.release.clone(),
            dt: self.dt,
            time: self.time,
            steps: self.steps,
        }
    }

    /// A world continuing from `s`.
    pub fn from_state(s: WorldState) -> Result<World, InvalidValue> {
        let mut w = World::new(s.material, s.params, s.walls)?;
        w.particles = s.particles;
        w.pairs.keys = s.pair_keys;
        w.pairs.shear = s.pair_shear;
        w.wall_shear = s.wall_shear;
        w.release = s.release;
        w.dt = s.dt;
        w.time = s.time;
        w.steps = s.steps;
        w.rebuild_neighbours();
        Ok(w)
    }
}
