//! Sibling releases: the artificial initial overlap of two fresh fragments, let go gradually.
//!
//! A release is state (it is saved in checkpoints, [`super::WorldState`]); the force pass
//! advances every release by one step before the pair forces and acts on the released
//! pairs' overlap minus their allowance ([`super::force_pass`]). The pair index a release
//! caches is not saved: it is looked up again after every neighbour-list build.

use serde::{Deserialize, Serialize};

/// A pair of sibling fragments whose artificial initial overlap is being released.
///
/// While it is active the siblings' contact acts on the overlap minus `allowance`, with
/// allowance = max(ramp, delta - delta_cap, 0): `ramp` starts at the initial overlap and
/// falls by `rate` every step, and delta_cap is the overlap at which the Hertz force equals
/// `force_cap`. So the siblings push each other apart no faster than the ramp allows and never
/// with more than `force_cap`; the sibling contact is frictionless meanwhile. The entry ends
/// when both the ramp and the allowance reach zero, or on the first step the siblings do not
/// touch (delta <= 0): a separation ends it whatever the neighbour list holds, so a run does
/// not depend on the Verlet skin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SiblingRelease {
    /// Stable id of the first sibling.
    pub id_a: u64,
    /// Stable id of the second sibling.
    pub id_b: u64,
    /// Remaining ramp, m.
    pub ramp: f64,
    /// Ramp decrement per step, m.
    pub rate: f64,
    /// Largest force the released contact may carry, N.
    pub force_cap: f64,
    /// Current allowance, m.
    pub allowance: f64,
    #[serde(skip, default = "unresolved")]
    pub(super) pair: usize,
}

fn unresolved() -> usize {
    usize::MAX
}

impl SiblingRelease {
    /// A release of two siblings overlapping by `overlap` (m) over `steps` steps, with the
    /// sibling force capped at `force_cap` (N).
    pub fn new(id_a: u64, id_b: u64, overlap: f64, steps: u64, force_cap: f64) -> Self {
        Self {
            id_a,
            id_b,
            ramp: overlap,
            rate: overlap / steps.max(1) as f64,
            force_cap,
            allowance: overlap,
            pair: usize::MAX,
        }
    }
}
