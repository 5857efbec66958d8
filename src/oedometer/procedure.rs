//! The settings of a stage's breakage loop (`procedure:` in a scene file): what the platen
//! does during the rounds of breakage and separation, what state a breakage check sees, and
//! which contacts a fragment's stress counts.
//!
//! The paper describes the loop in two sentences: "Any particles that break are replaced by
//! fragments, which are then allowed to move apart, releasing the energy induced by the
//! artificial overlap. This continues until no further breakages occur, after which the
//! macroscopic stress is re-applied." and "After achieving a macroscopic stress with no
//! subsequent breakage, the next stress increment is applied." It leaves open what the
//! platen does while the fragments move apart and in which state the next check is made;
//! each reading is a setting here. The defaults are dembreak's loop before these settings
//! existed (servo on in the rounds, every check at the target's equilibrium, every contact
//! counted), so a scene that names none of them runs as it did.
//!
//! Invariant: with every setting at its default, a run is bitwise the run of the binaries
//! before this section existed (tested on the quick scene's first breakages).

use serde::{Deserialize, Serialize};

/// What the top platen does during the separation steps of a breakage round (and while a
/// check `at_rest` settles the packing).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoundPlaten {
    /// The servo drives the platen to the stage's target, as between rounds (the default).
    #[default]
    Servo,
    /// The platen stands still: the stress relaxes as grains break and is re-applied only
    /// when a check finds no breakage.
    Hold,
    /// The servo law, but the platen may only move away from the sample (its speed toward
    /// the sample clamped at 0): the stress may fall as grains break, and a cell the
    /// fragments pressurise above the target is let out.
    Retract,
}

/// The state in which the breakage check after a round is made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoundCheck {
    /// At equilibrium at the stage's target: the servo runs to the stress and unbalanced-force
    /// tolerances before every check (the default).
    #[default]
    Equilibrium,
    /// Right after the separation steps, whatever the packing's motion; the target is
    /// re-applied (the servo to equilibrium) only when such a check finds nothing, and the
    /// check is made again there.
    AfterSeparation,
    /// At rest with the platen as in the rounds (`round_platen`): the packing settles until
    /// the unbalanced-force ratio is within `loading.unbalanced_force_tolerance` (at most
    /// `loading.max_equilibrium_steps`), then the check; when it finds nothing, the target
    /// is re-applied and the check made again there.
    AtRest,
}

/// Whether the contact of two sibling fragments (the two fragments of one parent) enters
/// their stress, largest contact force and contact count at a breakage check.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SiblingContact {
    /// Counted like any contact (the default).
    #[default]
    Include,
    /// Left out: a fragment breaks on the forces of its other contacts only, so the
    /// artificial overlap of its birth (whose force per squared diameter does not depend on
    /// size: about 15.8 GPa at full overlap for the paper's silica) cannot break it. The
    /// siblings still push each other apart; only the check ignores their contact.
    Exclude,
}

/// The breakage loop of a stage (`procedure:`). Default: every field at its default.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProcedureConfig {
    /// The platen during the separation steps: `servo`, `hold` or `retract`. Default `servo`.
    pub round_platen: RoundPlaten,
    /// The state of the check after a round: `equilibrium`, `after_separation` or `at_rest`.
    /// Default `equilibrium`.
    pub check: RoundCheck,
    /// The siblings' contact at a check: `include` or `exclude`. Default `include`.
    pub sibling_contact: SiblingContact,
}

impl ProcedureConfig {
    /// Whether every setting is at its default (the loop before this section existed).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}
