//! Geometry: the walls that bound a scene, the broad phase (neighbour list) and the contact
//! pairs with their shear history.
//!
//! - [`walls`]: planar platens and the inside of a vertical cylinder, with the force and
//!   moment the particles exert on each.
//! - [`broad_phase`]: a hierarchical grid that builds a Verlet neighbour list whose cost per
//!   particle does not grow with the size ratio.
//! - [`pairs`]: the listed sphere–sphere pairs, sorted, with per-pair tangential history.
//! - [`volume`]: lens and cap volumes of overlapping spheres, the solid volume net of them.

pub mod broad_phase;
pub mod pairs;
pub mod volume;
pub mod walls;

pub use broad_phase::HierarchicalGrid;
pub use pairs::{PairKey, PairList};
pub use walls::{Wall, WallShape};
