//! Dynamics: what particles are made of, how they touch, and how they move.
//!
//! - [`material`]: elastic constants, density, friction and restitution, with the derived
//!   Hertz–Mindlin effective moduli.
//! - [`particles`]: the structure-of-arrays particle store.
//! - [`contact_law`]: the Hertz–Mindlin contact force with Coulomb sliding and optional
//!   viscous damping, for sphere–sphere and sphere–wall contacts.
//! - [`integration`]: [`IntegrationParameters`] (time step, damping, gravity, mass scaling),
//!   and the bound of the fines' inertia factor by the impact condition.
//! - [`relaxation`]: the FIRE rule an equilibrium search may relax the packing with.

pub mod contact_law;
pub mod contact_model;
pub mod integration;
pub mod material;
pub mod particles;
pub mod relaxation;

pub use contact_law::ContactLaw;
pub use integration::IntegrationParameters;
pub use material::Material;
pub use particles::ParticleSet;
