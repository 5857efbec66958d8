//! Replacement of a broken sphere by two equal spheres of the same total volume.

use crate::dynamics::particles::{NewParticle, ParticleSet};
use crate::error::InvalidValue;
use crate::math::*;
use serde::{Deserialize, Serialize};

/// Fragment-to-parent radius (and diameter) ratio 2^(-1/3) = 0.7937: two spheres of radius
/// r_f = r 2^(-1/3) have the volume of one of radius r (2 r_f^3 = r^3). The literal is the f64
/// nearest to 2^(-1/3).
pub const FRAGMENT_RATIO: f64 = 0.793_700_525_984_099_8;

/// Overlap of the two sibling fragments relative to the parent radius,
/// (2 r_f - 2 (r - r_f)) / r = 4 * 2^(-1/3) - 2 = 1.1748 (dimensionless).
pub const SIBLING_OVERLAP_RATIO: f64 = 4.0 * FRAGMENT_RATIO - 2.0;

/// Radius of each of the two fragments of a sphere of radius `radius` (m): r_f = r 2^(-1/3), m.
#[inline]
pub fn fragment_radius(radius: f64) -> f64 {
    radius * FRAGMENT_RATIO
}

/// Overlap of the two sibling fragments of a parent of radius `radius` (m), m:
/// delta = 2 r_f - |c1 - c2| = 2 r_f - 2 (r - r_f) = (4 * 2^(-1/3) - 2) r = 1.1748 r
/// (1.175 mm for a 2 mm grain). It stores a large elastic energy that the loading procedure
/// must release in a controlled way.
#[inline]
pub fn sibling_overlap(radius: f64) -> f64 {
    let rf = fragment_radius(radius);
    2.0 * rf - 2.0 * (radius - rf)
}

/// Geometry of the split of a sphere (centre `position`, m; radius `radius`, m) along
/// `minor_axis` (the minor principal stress direction n3, any non-zero length; normalised here):
/// two spheres of radius r_f = r 2^(-1/3) centred at x +/- (r - r_f) n3.
///
/// Total volume is conserved (2 r_f^3 = r^3 to round-off); each fragment lies inside the parent
/// and touches its boundary internally (|c - x| + r_f = r); the two overlap each other by
/// [`sibling_overlap`]. A zero or non-finite `minor_axis` is replaced by the z axis.
///
/// Returns `[(x + (r - r_f) n3, r_f), (x - (r - r_f) n3, r_f)]`.
pub fn split_in_two(position: Vec3, radius: f64, minor_axis: Vec3) -> [(Vec3, f64); 2] {
    let l = norm(minor_axis);
    let n = if l > 0.0 && l.is_finite() && is_finite(minor_axis) {
        scale(minor_axis, 1.0 / l)
    } else {
        [0.0, 0.0, 1.0]
    };
    let rf = fragment_radius(radius);
    let off = radius - rf;
    [(axpy(position, off, n), rf), (axpy(position, -off, n), rf)]
}

/// The state of a grain about to break, as needed to create its fragments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParentGrain {
    /// Centre, m.
    pub position: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Velocity, m/s (inherited by both fragments).
    pub velocity: Vec3,
    /// Angular velocity, rad/s (inherited by both fragments).
    pub omega: Vec3,
    /// Stable id (becomes the fragments' `parent`).
    pub id: u64,
    /// Generation in the breakage lineage (the fragments get `generation + 1`).
    pub generation: u32,
}

impl ParentGrain {
    /// The grain in slot `slot` of `set`.
    pub fn from_set(set: &ParticleSet, slot: usize) -> Self {
        Self {
            position: set.position[slot],
            radius: set.radius[slot],
            velocity: set.velocity[slot],
            omega: set.omega[slot],
            id: set.id[slot],
            generation: set.generation[slot],
        }
    }
}

/// The two fragments of `parent` split along `minor_axis` (see [`split_in_two`]), ready for
/// [`crate::pipeline::World::modify_particles`]: velocity and spin inherited from the parent,
/// `parent` = its id, `generation` = its generation + 1, `strength` = `strengths[k]` (Pa; the
/// caller draws them, e.g. with [`super::WeibullStrength::draw`] and the ids the fragments will
/// receive, and passes `f64::INFINITY` for a fragment that may not break).
pub fn fragment_particles(
    parent: &ParentGrain,
    minor_axis: Vec3,
    strengths: [f64; 2],
) -> [NewParticle; 2] {
    let split = split_in_two(parent.position, parent.radius, minor_axis);
    let make = |k: usize| NewParticle {
        position: split[k].0,
        velocity: parent.velocity,
        omega: parent.omega,
        radius: split[k].1,
        strength: strengths[k],
        parent: parent.id,
        generation: parent.generation + 1,
    };
    [make(0), make(1)]
}

/// Optional limits on breakage; the default imposes none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BreakageLimits {
    /// Smallest fragment diameter allowed, m (0 = no limit). A particle of diameter d whose
    /// fragments would be smaller, d 2^(-1/3) < `min_fragment_diameter`, is unbreakable.
    pub min_fragment_diameter: f64,
}

impl BreakageLimits {
    /// Checks the parameters; the error names the field (without a section: the caller adds
    /// it), its value and the allowed range.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let v = self.min_fragment_diameter;
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(InvalidValue::new(
                "min_fragment_diameter",
                v,
                "must be finite and >= 0 (m)",
            ))
        }
    }

    /// True when a particle of diameter `diameter` (m) may break under these limits:
    /// d 2^(-1/3) >= `min_fragment_diameter`.
    pub fn can_break(&self, diameter: f64) -> bool {
        diameter * FRAGMENT_RATIO >= self.min_fragment_diameter
    }
}
