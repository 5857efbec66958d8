//! The seam between the force pass ([`crate::pipeline`]) and a contact law: what the pass
//! gives a law (the packed state of two spheres, or of a sphere and a wall contact) and what
//! it gets back (the contact's force, torque arms and record values). The pass is generic over
//! [`ContactModel`] and monomorphised, with the friction and viscous switches as const
//! parameters of the kernels, so a law's kernels inline into the pass's loops; a second
//! contact law is a new type implementing the trait, and the force pass is not edited.
//!
//! Invariant (bitwise determinism): a kernel is a pure function of its arguments (and of the
//! history it is handed), so the pass's fixed summation order alone decides the results.
//!
//! The Hertz–Mindlin law of [`super::ContactLaw`] is the one implementation.

use crate::geometry::walls::WallContact;
use crate::math::Vec3;

/// The particle fields a contact evaluation reads, packed (96 bytes), loaded each step by the
/// first half kick from the [`crate::dynamics::ParticleSet`].
#[derive(Clone, Copy, Debug, Default)]
#[repr(C)]
pub(crate) struct Body {
    /// Centre, m.
    pub x: Vec3,
    /// Radius, m.
    pub r: f64,
    /// Velocity (after the first half kick), m/s.
    pub v: Vec3,
    /// Inverse integration mass, 1/kg.
    pub inv_m: f64,
    /// Angular velocity (after the first half kick), rad/s.
    pub w: Vec3,
    pub _pad: f64,
}

/// A sphere–sphere contact as a law evaluates it.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Contact {
    /// Total force on the first sphere i, N.
    pub force: Vec3,
    /// n × Ft_i, N (torque on i is `arm_i` times it, on j `arm_j` times it).
    pub torque_dir: Vec3,
    /// r_i - delta/2, m.
    pub arm_i: f64,
    /// r_j - delta/2, m.
    pub arm_j: f64,
    /// Normal force magnitude (elastic plus damping, >= 0), N.
    pub normal_force: f64,
    /// Overlap delta > 0, m.
    pub overlap: f64,
}

/// A sphere–wall contact as a law evaluates it.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct WallForce {
    /// Force on the sphere (normal plus tangential), N.
    pub force: Vec3,
    /// Torque on the sphere, N m (zero without friction history).
    pub torque: Vec3,
    /// Lever arm r - delta/2 from the centre to the contact point, m.
    pub arm: f64,
    /// Normal contact stiffness dFn/d delta, N/m (for the servo's stiffness of the wall).
    pub stiffness: f64,
}

/// A contact law as the force pass uses it.
pub(crate) trait ContactModel: Copy + Send + Sync {
    /// Per-pair constants, computed at each neighbour-list build.
    type PairConst: Copy + Default + PartialEq + Send + Sync;
    /// The scene-wide inputs of one step's pair evaluations.
    type Step: Copy + Send + Sync;

    /// The constants of spheres of radii `ri`, `rj` (m) and inverse integration masses
    /// `inv_mi`, `inv_mj` (1/kg).
    fn pair_const(&self, ri: f64, rj: f64, inv_mi: f64, inv_mj: f64) -> Self::PairConst;

    /// The inputs of a step of `dt` seconds.
    fn step(&self, dt: f64) -> Self::Step;

    /// The contact of spheres `bi` and `bj` (i < j) with constants `pk`, acting on the overlap
    /// minus `allowance` (m); `None` when they do not touch. With `FRICTION`, updates the
    /// tangential history `shear` (cleared when not touching).
    fn pair<const FRICTION: bool, const VISCOUS: bool>(
        st: &Self::Step,
        pk: &Self::PairConst,
        bi: &Body,
        bj: &Body,
        shear: &mut Vec3,
        allowance: f64,
    ) -> Option<Contact>;

    /// The force of wall contact `cw` on sphere `b`, the wall's friction coefficient
    /// `wall_friction`; with `FRICTION` and a history `shear` (a frictional wall), the
    /// tangential force and the history's update over `dt`.
    fn wall<const FRICTION: bool, const VISCOUS: bool>(
        &self,
        b: &Body,
        cw: &WallContact,
        wall_friction: f64,
        dt: f64,
        shear: Option<&mut Vec3>,
    ) -> WallForce;
}
