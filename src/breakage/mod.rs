//! The pure-mathematics parts of the particle-breakage model (physics reference, section 2).
//!
//! No simulation loop lives here: these are the functions a loading procedure calls.
//!
//! - [`stress`]: the average stress tensor of a particle from its contacts,
//!   sigma_ij = -(1/V) sum_c (x_c - x_p)_i F_j^c (compression positive), and its principal
//!   values sigma1 >= sigma2 >= sigma3 with their directions;
//! - [`criteria`]: the four characteristic stresses (q, p, sigma1, Fmax/d^2), their value under
//!   a diametric load (derived from the formulas), and the 2 mm reference strengths;
//! - [`weibull`]: Weibull strengths with a size effect, and a reproducible per-particle stream of
//!   uniform numbers that does not depend on scheduling;
//! - [`fragment`]: replacement of a broken sphere by two equal spheres of the same total volume,
//!   placed on the minor principal stress direction inside the parent;
//! - [`inherit`]: the overlaps fragments inherit from a sibling contact still being released.
//!
//! Units are SI (m, N, Pa).

pub mod criteria;
pub mod fragment;
pub mod inherit;
pub mod stress;
pub mod weibull;

pub use criteria::{Criterion, EXPERIMENTAL_STRENGTH_2MM, REFERENCE_DIAMETER};
pub use fragment::{
    fragment_particles, fragment_radius, sibling_overlap, split_in_two, BreakageLimits,
    ParentGrain, FRAGMENT_RATIO, SIBLING_OVERLAP_RATIO,
};
pub use stress::{
    max_normal_force, principal_stresses, stress_from_contacts, Principal, StressSum,
};
pub use weibull::{strength_uniform, SizeEffect, WeibullStrength, PAPER_MODULUS};
