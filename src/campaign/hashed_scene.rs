//! The resolved scene as the campaign hash reads it ([`super::Campaign::hash`]).
//!
//! The hash is of the JSON of every resolved scene, so a new setting would change the hash of
//! every campaign, and a folder written by an earlier dembreak would be refused as "a
//! different campaign" although nothing in it differs. So a setting added after campaign
//! folders were first written enters the JSON only when it differs from the value every
//! scene had before it existed. Invariant: a campaign whose added settings all hold those
//! values hashes as it did before they were added (tested with a campaign's hash written by
//! the binary before `numerics.sort_after_breakage`).
//!
//! Added so far: `numerics.sort_after_breakage` (2026-12-21) and the section `procedure`
//! (2026-12-22), each left out while at its default; `numerics.fines_impact_guard`
//! (2026-12-22), left out where it changes nothing or is off, the runs before it: without
//! fines scaling, or with the guard off. With fines scaling and the guard on (its default) it
//! enters the hash, so that a folder of fines-scaled runs made before the guard is not
//! continued with it. `numerics.equilibrium_test` (with `load_change_tolerance`) and
//! `numerics.relaxation` (2026-12-22) are left out at their defaults.
//!
//! The views below serialise the fields of [`SceneConfig`] and [`NumericsConfig`] in their
//! declaration order; each is built by destructuring, so a new field does not compile until
//! it is placed here (in the JSON as is, or left out at its old value as the added ones are).

use crate::dynamics::Material;
use crate::oedometer::config::{
    BreakageConfig, EquilibriumTest, LoadingConfig, NumericsConfig, OutputConfig, Relaxation,
    SampleConfig, StopConfig, WallsConfig,
};
use crate::oedometer::procedure::ProcedureConfig;
use crate::oedometer::SceneConfig;
use serde::Serialize;

/// [`SceneConfig`] for the hash.
#[derive(Serialize)]
pub(super) struct HashedScene<'a> {
    seed: u64,
    sample: &'a SampleConfig,
    material: &'a Material,
    walls: &'a WallsConfig,
    loading: &'a LoadingConfig,
    breakage: &'a BreakageConfig,
    /// Added 2026-12-22; before it, every run had the default loop.
    #[serde(skip_serializing_if = "ProcedureConfig::is_default")]
    procedure: &'a ProcedureConfig,
    numerics: HashedNumerics<'a>,
    stop: &'a StopConfig,
    output: &'a OutputConfig,
}

/// [`NumericsConfig`] for the hash.
#[derive(Serialize)]
struct HashedNumerics<'a> {
    dt_safety: f64,
    density_scale: f64,
    local_damping: f64,
    gravity: bool,
    skin_factor: f64,
    fines_inertia_diameter: &'a Option<f64>,
    /// Added 2026-12-21; before it, no run sorted after breakage.
    #[serde(skip_serializing_if = "is_false")]
    sort_after_breakage: bool,
    /// Added 2026-12-22; before it, fines-scaled runs had no guard.
    #[serde(skip_serializing_if = "is_false")]
    fines_impact_guard: bool,
    /// Added 2026-12-22; left out without fines scaling or without a bound (before it).
    #[serde(skip_serializing_if = "Option::is_none")]
    fines_inertia_max_factor: Option<f64>,
    /// Added 2026-12-22 with `load_change_tolerance`; both left out at the unbalanced-force
    /// test, which every run had before.
    #[serde(skip_serializing_if = "Option::is_none")]
    equilibrium_test: Option<(EquilibriumTest, f64)>,
    /// Added 2026-12-22; left out at `damping`, what every run had before.
    #[serde(skip_serializing_if = "is_damping")]
    relaxation: Relaxation,
}

fn is_damping(r: &Relaxation) -> bool {
    *r == Relaxation::Damping
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl<'a> HashedScene<'a> {
    /// The view of `scene`.
    pub(super) fn of(scene: &'a SceneConfig) -> Self {
        let SceneConfig {
            seed,
            sample,
            material,
            walls,
            loading,
            breakage,
            procedure,
            numerics,
            stop,
            output,
        } = scene;
        let NumericsConfig {
            dt_safety,
            density_scale,
            local_damping,
            gravity,
            skin_factor,
            fines_inertia_diameter,
            sort_after_breakage,
            fines_impact_guard,
            fines_inertia_max_factor,
            equilibrium_test,
            load_change_tolerance,
            relaxation,
        } = numerics;
        Self {
            seed: *seed,
            sample,
            material,
            walls,
            loading,
            breakage,
            procedure,
            numerics: HashedNumerics {
                dt_safety: *dt_safety,
                density_scale: *density_scale,
                local_damping: *local_damping,
                gravity: *gravity,
                skin_factor: *skin_factor,
                fines_inertia_diameter,
                sort_after_breakage: *sort_after_breakage,
                fines_impact_guard: *fines_impact_guard && fines_inertia_diameter.is_some(),
                fines_inertia_max_factor: fines_inertia_diameter.and(*fines_inertia_max_factor),
                equilibrium_test: (*equilibrium_test != EquilibriumTest::UnbalancedForce)
                    .then_some((*equilibrium_test, *load_change_tolerance)),
                relaxation: *relaxation,
            },
            stop,
            output,
        }
    }
}
