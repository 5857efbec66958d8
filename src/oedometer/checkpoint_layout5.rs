//! The checkpoint content of layouts 4, 5 and 6, read so that runs checkpointed by the
//! binaries before layout 7 continue.
//!
//! Layout 6 is postcard 1 of the [`Checkpoint`] of its time: a configuration without the
//! section `procedure`, encoded positionally, and no breakage record. It reads through
//! [`Checkpoint6`], converted with `procedure` at its defaults (the loop those runs ran) and
//! an empty record. From layout 7 on the configuration is stored as YAML text, where a new
//! setting with a default needs no mirror.
//!
//! Layouts 4 (bincode 1) and 5 (postcard 1) encode the same content: the [`Checkpoint`] of
//! their time, whose configuration had no `numerics.sort_after_breakage`. Both formats are
//! positional (a struct is its fields in declaration order, without names), so the content
//! is read through mirrors of the types that changed, field for field in the old order, and
//! converted with the new field at its default (off: those runs never sorted after
//! breakage, and continue so). Invariant: a mirror re-encoded gives the bytes it was read
//! from (tested on `data/checkpoints/crush.ckpt`, layout 4).

use super::config::{
    BreakageConfig, LoadingConfig, NumericsConfig, OutputConfig, SampleConfig, SceneConfig,
    StopConfig, WallsConfig,
};
use super::procedure::ProcedureConfig;
use super::sample::PrepReport;
use super::simulation::{Checkpoint, StageProgress, StageRecord, StopReason};
use crate::dynamics::Material;
use crate::pipeline::WorldState;
use serde::{Deserialize, Serialize};

/// [`NumericsConfig`] of layouts 4 and 5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Numerics5 {
    dt_safety: f64,
    density_scale: f64,
    local_damping: f64,
    gravity: bool,
    skin_factor: f64,
    fines_inertia_diameter: Option<f64>,
}

/// [`SceneConfig`] of layouts 4 and 5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Scene5 {
    seed: u64,
    sample: SampleConfig,
    material: Material,
    walls: WallsConfig,
    loading: LoadingConfig,
    breakage: BreakageConfig,
    numerics: Numerics5,
    stop: StopConfig,
    output: OutputConfig,
}

/// [`Checkpoint`] of layouts 4 and 5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Checkpoint5 {
    config: Scene5,
    world: WorldState,
    target: f64,
    n_broken: u64,
    work: f64,
    h0: f64,
    series: Vec<StageRecord>,
    stop: Option<StopReason>,
    wall_s: f64,
    prep: PrepReport,
    stage: Option<StageProgress>,
}

impl From<Checkpoint5> for Checkpoint {
    fn from(c: Checkpoint5) -> Self {
        let s = c.config;
        let n = s.numerics;
        Checkpoint {
            config: SceneConfig {
                seed: s.seed,
                sample: s.sample,
                material: s.material,
                walls: s.walls,
                loading: s.loading,
                breakage: s.breakage,
                procedure: ProcedureConfig::default(),
                numerics: NumericsConfig {
                    dt_safety: n.dt_safety,
                    density_scale: n.density_scale,
                    local_damping: n.local_damping,
                    gravity: n.gravity,
                    skin_factor: n.skin_factor,
                    fines_inertia_diameter: n.fines_inertia_diameter,
                    sort_after_breakage: false,
                    fines_impact_guard: n.fines_inertia_diameter.is_none(),
                    fines_inertia_max_factor: n.fines_inertia_diameter.is_none().then_some(1000.0),
                    ..NumericsConfig::default()
                },
                stop: s.stop,
                output: s.output,
            },
            world: c.world,
            target: c.target,
            n_broken: c.n_broken,
            work: c.work,
            h0: c.h0,
            series: c.series,
            stop: c.stop,
            wall_s: c.wall_s,
            prep: c.prep,
            stage: c.stage,
            breakage: Vec::new(),
        }
    }
}

/// [`NumericsConfig`] of layout 6 (before `fines_impact_guard`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Numerics6 {
    dt_safety: f64,
    density_scale: f64,
    local_damping: f64,
    gravity: bool,
    skin_factor: f64,
    fines_inertia_diameter: Option<f64>,
    sort_after_breakage: bool,
}

impl From<Numerics6> for NumericsConfig {
    /// Without the impact guard where fines are scaled: the runs of layout 6 had none, and
    /// continue so (without fines scaling the guard does nothing and takes its default).
    fn from(n: Numerics6) -> Self {
        NumericsConfig {
            dt_safety: n.dt_safety,
            density_scale: n.density_scale,
            local_damping: n.local_damping,
            gravity: n.gravity,
            skin_factor: n.skin_factor,
            fines_inertia_diameter: n.fines_inertia_diameter,
            sort_after_breakage: n.sort_after_breakage,
            fines_impact_guard: n.fines_inertia_diameter.is_none(),
            fines_inertia_max_factor: n.fines_inertia_diameter.is_none().then_some(1000.0),
            ..NumericsConfig::default()
        }
    }
}

/// [`SceneConfig`] of layout 6.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Scene6 {
    seed: u64,
    sample: SampleConfig,
    material: Material,
    walls: WallsConfig,
    loading: LoadingConfig,
    breakage: BreakageConfig,
    numerics: Numerics6,
    stop: StopConfig,
    output: OutputConfig,
}

/// [`Checkpoint`] of layout 6.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Checkpoint6 {
    config: Scene6,
    world: WorldState,
    target: f64,
    n_broken: u64,
    work: f64,
    h0: f64,
    series: Vec<StageRecord>,
    stop: Option<StopReason>,
    wall_s: f64,
    prep: PrepReport,
    stage: Option<StageProgress>,
}

impl From<Checkpoint6> for Checkpoint {
    fn from(c: Checkpoint6) -> Self {
        let s = c.config;
        Checkpoint {
            config: SceneConfig {
                seed: s.seed,
                sample: s.sample,
                material: s.material,
                walls: s.walls,
                loading: s.loading,
                breakage: s.breakage,
                procedure: ProcedureConfig::default(),
                numerics: s.numerics.into(),
                stop: s.stop,
                output: s.output,
            },
            world: c.world,
            target: c.target,
            n_broken: c.n_broken,
            work: c.work,
            h0: c.h0,
            series: c.series,
            stop: c.stop,
            wall_s: c.wall_s,
            prep: c.prep,
            stage: c.stage,
            breakage: Vec::new(),
        }
    }
}

impl Checkpoint6 {
    /// The layout-6 content of `c` (its record and `procedure` dropped): what the binaries
    /// before layout 7 wrote, for the tests of the reader.
    #[cfg(test)]
    pub(super) fn of(c: &Checkpoint) -> Self {
        let s = c.config.clone();
        Self {
            config: Scene6 {
                seed: s.seed,
                sample: s.sample,
                material: s.material,
                walls: s.walls,
                loading: s.loading,
                breakage: s.breakage,
                numerics: Numerics6 {
                    dt_safety: s.numerics.dt_safety,
                    density_scale: s.numerics.density_scale,
                    local_damping: s.numerics.local_damping,
                    gravity: s.numerics.gravity,
                    skin_factor: s.numerics.skin_factor,
                    fines_inertia_diameter: s.numerics.fines_inertia_diameter,
                    sort_after_breakage: s.numerics.sort_after_breakage,
                },
                stop: s.stop,
                output: s.output,
            },
            world: c.world.clone(),
            target: c.target,
            n_broken: c.n_broken,
            work: c.work,
            h0: c.h0,
            series: c.series.clone(),
            stop: c.stop.clone(),
            wall_s: c.wall_s,
            prep: c.prep.clone(),
            stage: c.stage.clone(),
        }
    }
}
