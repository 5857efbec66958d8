//! Failures detected while stepping: they stop a simulation cleanly with the particle, the
//! step and the cause.

use std::fmt;

/// Why a step could not be completed.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// A force, torque, position, velocity or spin became NaN or infinite.
    NonFinite {
        /// Stable id of the particle: the lowest-slot one whose own position, velocity or spin
        /// was non-finite (the source), else the lowest-slot one whose force or torque was.
        id: u64,
        /// Step number at which it was found.
        step: u64,
        /// Which quantity.
        what: &'static str,
    },
    /// A particle lies wholly beyond a wall (overlap larger than its diameter): it left the
    /// domain. A sphere whose centre has crossed a wall but which still reaches inside is
    /// pushed back (walls are half-spaces, docs/physics.md).
    Escaped {
        /// Stable id of the first (lowest-slot) particle affected.
        id: u64,
        /// Step number at which it was found.
        step: u64,
        /// Index of the wall it crossed.
        wall: usize,
    },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::NonFinite { id, step, what } => {
                write!(f, "particle {id}: non-finite {what} at step {step}")
            }
            StepError::Escaped { id, step, wall } => {
                write!(
                    f,
                    "particle {id}: escaped through wall {wall} at step {step}"
                )
            }
        }
    }
}

impl std::error::Error for StepError {}
