//! The paper's loading procedure with breakage, as a resumable state machine.
//!
//! Stage k: the target vertical stress is raised by the increment; the servo runs to
//! equilibrium; every particle whose characteristic stress is at or above its strength breaks
//! (all together); after a breakage, `separation_steps` steps without breakage let the
//! fragments move apart, the target is re-applied and the check repeated. When a check finds
//! nothing, the stage is recorded. The run stops at the first stop condition met.
//!
//! A stage can be interrupted and resumed between two breakage checks: [`StageProgress`]
//! holds what the stage has accumulated so far, and a checkpoint taken there (see
//! [`Simulation::run_stage_with`]) continues the stage bit for bit.

use super::checkpoint_layout5::{Checkpoint5, Checkpoint6};
use super::config::{
    CapBasis, EquilibriumTest, Relaxation, ReleaseConfig, ReleaseMode, SceneConfig,
};
use super::procedure::{RoundCheck, RoundPlaten, SiblingContact};
use super::sample::{self, platen_gap, PrepReport, WALL_TOP};
use super::search_trace::{SearchKind, SearchTrace};
use crate::breakage::fragment::{fragment_particles, sibling_overlap, ParentGrain};
use crate::breakage::inherit::inherited_overlaps;
use crate::breakage::{principal_stresses, WeibullStrength};
use crate::dynamics::integration::fines_inertia_factor;
use crate::dynamics::particles::NewParticle;
use crate::dynamics::relaxation::Fire;
use crate::error::{CheckpointError, Error, InvalidValue};
use crate::geometry::volume::{solid_volume, SolidVolume};
use crate::io::{wall_contact_id, BreakageRow, PartnerKind};
use crate::math::norm;
use crate::pipeline::loads::{LoadOptions, ParticleLoads, Partner};
use crate::pipeline::world::SiblingRelease;
use crate::pipeline::{StepError, World, WorldState};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::time::Instant;

/// Why a simulation ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The target stress reached `stop.max_stress`.
    MaxStress,
    /// The time step fell below `stop.min_time_step`.
    MinTimeStep,
    /// The particle count exceeded `stop.max_particles`.
    MaxParticles,
    /// The wall-clock budget `stop.wall_clock_s` was spent.
    WallClock,
    /// The simulation failed (NaN, escape, invalid state); the message says which particle,
    /// step and cause.
    Failed(String),
}

impl StopReason {
    /// Short machine name: max_stress, min_time_step, max_particles, wall_clock, failed.
    pub fn name(&self) -> &'static str {
        match self {
            StopReason::MaxStress => "max_stress",
            StopReason::MinTimeStep => "min_time_step",
            StopReason::MaxParticles => "max_particles",
            StopReason::WallClock => "wall_clock",
            StopReason::Failed(_) => "failed",
        }
    }
}

/// One recorded stage (equilibrium with no further breakage at a target stress).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    /// Target vertical stress, Pa.
    pub target: f64,
    /// Measured vertical stress on the top platen, Pa.
    pub sigma_v: f64,
    /// Void ratio, solid volume net of overlaps ([`Simulation::void_ratio`]).
    pub void_ratio: f64,
    /// Void ratio with the plain sum of sphere volumes ([`Simulation::void_ratio_nominal`]).
    pub void_ratio_nominal: f64,
    /// Whether the stage ended at an equilibrium with no breakage left (false: stopped by
    /// the wall-clock budget, the particle or time-step limit, or at
    /// `loading.max_equilibrium_steps`).
    pub equilibrium: bool,
    /// Axial strain since the start of loading, (h0 - h) / h0.
    pub axial_strain: f64,
    /// Number of particles.
    pub n_particles: u64,
    /// Cumulative number of breakages.
    pub n_broken: u64,
    /// Breakages during this stage.
    pub stage_broken: u64,
    /// Mean contacts per particle (walls included).
    pub mean_coordination: f64,
    /// Plastic work per unit volume of solids, sum of sigma_mean |delta e| over stages, J/m3.
    pub work_per_solid_volume: f64,
    /// Total surface area of the particles, sum of pi d^2, m2.
    pub surface_area: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps since the start of preparation.
    pub steps: u64,
    /// Wall-clock time since the start (preparation included), s.
    pub wall_s: f64,
    /// Time step at the end of the stage, s.
    pub dt: f64,
    /// Largest kinetic energy during the separation phases of this stage, J, of the
    /// integrated dynamics (density scaling included:
    /// [`crate::dynamics::ParticleSet::kinetic_energy_integrated`]).
    pub release_ke_peak: f64,
    /// Kinetic energy of the integrated dynamics just before the breakages of this stage, J
    /// (largest over its checks).
    pub release_ke_before: f64,
    /// Equilibrium searches of this stage that hit `loading.max_equilibrium_steps`.
    pub equilibrium_timeouts: u64,
}

/// How a search for equilibrium ([`Simulation::equilibrate`]) ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Equilibrium {
    /// Platen stress within `loading.stress_tolerance` of the target and unbalanced-force
    /// ratio within `loading.unbalanced_force_tolerance`.
    Reached,
    /// `loading.max_equilibrium_steps` were spent first.
    StepLimit,
    /// The wall-clock budget (`stop.wall_clock_s`) ran out first.
    Deadline,
}

/// A grain a check found breaking: its slot, the unit direction of its minor principal
/// stress (sigma3) and its largest contact force, N.
pub type Breaking = (usize, [f64; 3], f64);

/// What one breakage check found ([`Simulation::breakage_check`]).
#[derive(Clone, Debug, Default)]
pub struct BreakageCheck {
    /// The grains at or above their strength: slot, minor principal direction, largest
    /// contact force (N), in slot order (the argument of [`Simulation::break_particles`]).
    pub broken: Vec<Breaking>,
    /// Their characteristic stresses, Pa, in the same order.
    pub char_stress: Vec<f64>,
    /// The loads of every particle that the check saw.
    pub loads: ParticleLoads,
}

/// The state of a loading stage between two of its breakage checks: the target is already
/// raised, some rounds of breakage and separation are done. Saved in mid-stage checkpoints.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageProgress {
    /// Cumulative breakages when the stage began.
    pub broken_before: u64,
    /// Largest kinetic energy during the separation phases so far, J.
    pub ke_peak: f64,
    /// Largest kinetic energy just before a breakage so far, J.
    pub ke_before: f64,
    /// Equilibrium searches so far that hit `loading.max_equilibrium_steps`.
    pub timeouts: u64,
    /// Rounds (equilibrium, breakage, separation) done in this stage.
    pub rounds: u64,
}

/// A running or finished oedometer simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// The configuration it runs.
    pub config: SceneConfig,
    /// The DEM world.
    pub world: World,
    /// Strength distribution (None when breakage is off).
    pub weibull: Option<WeibullStrength>,
    /// Current target vertical stress, Pa.
    pub target: f64,
    /// Cumulative breakages.
    pub n_broken: u64,
    /// Accumulated plastic work per solid volume, J/m3.
    pub work: f64,
    /// Platen gap at the start of loading, m.
    pub h0: f64,
    /// Recorded stages.
    pub series: Vec<StageRecord>,
    /// Set when the run has ended.
    pub stop: Option<StopReason>,
    /// Wall-clock seconds spent so far (over all sessions).
    pub wall_s: f64,
    /// Preparation report.
    pub prep: PrepReport,
    /// The stage in progress, when the simulation was saved (or is) between two breakage
    /// checks of a stage; None between stages.
    pub stage: Option<StageProgress>,
    /// The breakage record: one row per broken grain since the start, in the order of
    /// breakage (`/breakage` of the HDF5 file).
    pub breakage: Vec<BreakageRow>,
    /// The record of every equilibrium search ([`SearchTrace`]) when `Some`; `None` (the
    /// default, also after loading a checkpoint) records nothing. Not saved in checkpoints.
    pub search_trace: Option<Vec<SearchTrace>>,
}

/// The ratios of the previous check of an equilibrium search with the `load_change` test
/// ([`Simulation::load_ratios`]); empty before its first check. Not part of a checkpoint:
/// a search is never saved in the middle.
#[derive(Default)]
struct LoadRatios(Vec<f64>);

/// Everything a simulation needs to continue exactly where it stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Configuration, encoded as its YAML text (layout 7), so that a setting added later
    /// with a default reads from an earlier checkpoint without a new layout.
    #[serde(with = "config_as_yaml")]
    pub config: SceneConfig,
    /// DEM state.
    pub world: WorldState,
    /// Target stress, Pa.
    pub target: f64,
    /// Cumulative breakages.
    pub n_broken: u64,
    /// Work per solid volume, J/m3.
    pub work: f64,
    /// Initial platen gap, m.
    pub h0: f64,
    /// Stages so far.
    pub series: Vec<StageRecord>,
    /// Stop reason if ended.
    pub stop: Option<StopReason>,
    /// Wall-clock seconds so far.
    pub wall_s: f64,
    /// Preparation report.
    pub prep: PrepReport,
    /// The stage in progress (mid-stage checkpoint), None between stages.
    pub stage: Option<StageProgress>,
    /// The breakage record so far (empty for a run continued from layout 6 or before, whose
    /// earlier breakages were not recorded).
    pub breakage: Vec<BreakageRow>,
}

/// The scene of a layout-7 checkpoint as YAML text: every f64 is written in its shortest
/// exact decimal form, so the configuration reads back bit for bit; a key missing from an
/// older checkpoint takes its default.
mod config_as_yaml {
    use super::SceneConfig;
    use serde::{de::Error as _, ser::Error as _, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(c: &SceneConfig, s: S) -> Result<S::Ok, S::Error> {
        let text = serde_yaml::to_string(c).map_err(S::Error::custom)?;
        s.serialize_str(&text)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<SceneConfig, D::Error> {
        let text = String::deserialize(d)?;
        serde_yaml::from_str(&text).map_err(D::Error::custom)
    }
}

/// First bytes of a checkpoint file of the current layout (version 7: [`Checkpoint`] with the
/// breakage record, its configuration as YAML text, encoded with postcard 1).
///
/// A checkpoint file is the 8-byte magic of its layout, then the encoding of [`Checkpoint`]
/// and nothing after it. Postcard 1 writes varint integers and lengths, and each f64 as its
/// 8 little-endian bytes, so every float comes back bit for bit, NaN payloads included.
const CHECKPOINT_MAGIC: &[u8; 8] = b"DBCKPT07";
/// First bytes of layout 6: the configuration encoded positionally, with
/// `numerics.sort_after_breakage` and without the section `procedure`, and no breakage
/// record ([`super::checkpoint_layout5::Checkpoint6`]); still read, never written.
const CHECKPOINT_MAGIC_V6: &[u8; 8] = b"DBCKPT06";
/// First bytes of layout 5: the checkpoint before `numerics.sort_after_breakage`, encoded
/// with postcard 1 ([`super::checkpoint_layout5`]); still read, so that runs checkpointed by
/// the binaries before layout 6 continue; never written.
const CHECKPOINT_MAGIC_V5: &[u8; 8] = b"DBCKPT05";
/// First bytes of layout 4 (the release's `cap_basis` in the configuration): the content of
/// layout 5 encoded with bincode 1 (fixed-width little-endian integers), still read; never
/// written.
const CHECKPOINT_MAGIC_V4: &[u8; 8] = b"DBCKPT04";
/// First bytes of layout 3 (stage records with the net and nominal void ratios and the
/// equilibrium flag, the fines inertia scaling, the paper release mode), no longer read.
const CHECKPOINT_MAGIC_V3: &[u8; 8] = b"DBCKPT03";
/// First bytes of layout 2, no longer read.
const CHECKPOINT_MAGIC_V2: &[u8; 8] = b"DBCKPT02";

/// The strength distribution of a scene's criterion (None when breakage is off).
fn strength_distribution(cfg: &SceneConfig) -> Result<Option<WeibullStrength>, InvalidValue> {
    let b = &cfg.breakage;
    if !b.enabled {
        return Ok(None);
    }
    WeibullStrength::for_criterion(
        b.criterion,
        b.fmax_strength,
        b.reference_diameter,
        b.weibull_modulus,
        b.size_effect,
    )
    .map(Some)
}

/// Cross-section of the cylinder, m2.
/// Factor on the force cap of a release made at a breakage ([`CapBasis`]): 1 for `force`;
/// (d_f / d_p)^2 = 2^(-2/3) for `stress`, so that a fragment held at the cap carries the F/d^2
/// its parent carried (also for an inherited cap, one factor per breakage).
fn cap_scale(r: &ReleaseConfig) -> f64 {
    match r.cap_basis {
        CapBasis::Force => 1.0,
        CapBasis::Stress => 2f64.powf(-2.0 / 3.0),
    }
}

fn area(cfg: &SceneConfig) -> f64 {
    std::f64::consts::PI * 0.25 * cfg.sample.cylinder_diameter.powi(2)
}

impl Simulation {
    /// Prepares the sample and assigns the strengths; loading starts at the first `run_stage`.
    pub fn new(config: SceneConfig) -> Result<Self, Error> {
        let t0 = Instant::now();
        let (mut world, prep) = sample::prepare(&config)?;
        let weibull = strength_distribution(&config)?;
        let seed = config.seed;
        for k in 0..world.particles.len() {
            let d = 2.0 * world.particles.radius[k];
            let id = world.particles.id[k];
            world.particles.strength[k] = match &weibull {
                Some(w) => w.draw(d, seed, id),
                None => f64::INFINITY,
            };
        }
        let h0 = platen_gap(&world);
        Ok(Self {
            config,
            world,
            weibull,
            target: 0.0,
            n_broken: 0,
            work: 0.0,
            h0,
            series: Vec::new(),
            stop: None,
            wall_s: t0.elapsed().as_secs_f64(),
            prep,
            stage: None,
            breakage: Vec::new(),
            search_trace: None,
        })
    }

    /// The state to save (see [`Checkpoint`]).
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            config: self.config.clone(),
            world: self.world.state(),
            target: self.target,
            n_broken: self.n_broken,
            work: self.work,
            h0: self.h0,
            series: self.series.clone(),
            stop: self.stop.clone(),
            wall_s: self.wall_s,
            prep: self.prep.clone(),
            stage: self.stage.clone(),
            breakage: self.breakage.clone(),
        }
    }

    /// A simulation continuing from a checkpoint.
    pub fn from_checkpoint(c: Checkpoint) -> Result<Self, InvalidValue> {
        let weibull = strength_distribution(&c.config)?;
        let mut world = World::from_state(c.world)?;
        world.set_fines_impact_guard(c.config.numerics.fines_impact_guard);
        world.set_fines_max_factor(
            c.config
                .numerics
                .fines_inertia_max_factor
                .unwrap_or(f64::INFINITY),
        );
        Ok(Self {
            world,
            config: c.config,
            weibull,
            target: c.target,
            n_broken: c.n_broken,
            work: c.work,
            h0: c.h0,
            series: c.series,
            stop: c.stop,
            wall_s: c.wall_s,
            prep: c.prep,
            stage: c.stage,
            breakage: c.breakage,
            search_trace: None,
        })
    }

    /// Writes the checkpoint to `path` atomically (temporary file, fsync, rename): the
    /// 8-byte header `DBCKPT07`, then the postcard encoding of [`Checkpoint`] (layout 7).
    pub fn save_checkpoint(&self, path: &std::path::Path) -> Result<(), Error> {
        let bytes =
            postcard::to_extend(&self.checkpoint(), CHECKPOINT_MAGIC.to_vec()).map_err(|e| {
                Error::Checkpoint {
                    path: path.to_path_buf(),
                    source: CheckpointError::Encode(e),
                }
            })?;
        Ok(crate::io_util::write_atomic(path, &bytes)?)
    }

    /// Reads a checkpoint written by [`Simulation::save_checkpoint`] (layout 7), or by the
    /// binaries before it (layout 6, without the section `procedure`, which it continues at
    /// its defaults, and without a breakage record; layout 5, postcard; layout 4, bincode;
    /// both also without `numerics.sort_after_breakage`, which they continue without). A checkpoint of an
    /// earlier layout is refused with a message that says so: its stages hold the void ratio
    /// of another definition, or its configuration lacks a setting, and a run continued from
    /// it would mix the two.
    pub fn load_checkpoint(path: &std::path::Path) -> Result<Self, Error> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let c = decode_checkpoint(&bytes).map_err(|source| Error::Checkpoint {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self::from_checkpoint(c)?)
    }

    /// Target of the last recorded stage, Pa (0 before the first): the target the next
    /// recorded stage raises, also while a stage is in progress.
    pub fn recorded_target(&self) -> f64 {
        self.series.last().map(|r| r.target).unwrap_or(0.0)
    }

    /// Vertical stress on the top platen, Pa.
    pub fn sigma_v(&self) -> f64 {
        self.world.walls[WALL_TOP].force[2] / area(&self.config)
    }

    /// The solid volume of the current state, nominal and net of the overlaps
    /// ([`crate::geometry::volume::solid_volume`] over the listed pairs, which hold every
    /// touching pair).
    pub fn solid_volume(&self) -> SolidVolume {
        let w = &self.world;
        let p = &w.particles;
        let pairs = (0..w.pairs.keys.len()).map(|k| (w.pairs.i(k), w.pairs.j(k)));
        solid_volume(&p.position, &p.radius, pairs, &w.walls)
    }

    /// Current void ratio e = (V - V_s) / V_s, V the volume between the platens and V_s the
    /// solid volume net of the overlaps of spheres with each other and with the walls
    /// (`docs/physics.md`, "Void ratio").
    pub fn void_ratio(&self) -> f64 {
        let vs = self.solid_volume().net();
        (self.cell_volume() - vs) / vs
    }

    /// Void ratio with V_s the plain sum of the sphere volumes (every overlap counted twice).
    pub fn void_ratio_nominal(&self) -> f64 {
        let vs = self.solid_volume().nominal;
        (self.cell_volume() - vs) / vs
    }

    /// Volume between the platens inside the cylinder, m3.
    pub fn cell_volume(&self) -> f64 {
        area(&self.config) * platen_gap(&self.world)
    }

    /// True once a stop condition was met.
    pub fn is_done(&self) -> bool {
        self.stop.is_some()
    }

    /// With the paper's release (`breakage.release.mode: paper`), bounds the time step by
    /// the stiffest contact: dt = min(automatic step, dt_safety x
    /// [`World::contact_critical_step`]). Other modes keep the automatic step.
    fn bound_time_step(&mut self) {
        if self.config.breakage.release.mode == ReleaseMode::Paper {
            let contact = self.config.numerics.dt_safety * self.world.contact_critical_step();
            self.world.dt = self.world.automatic_time_step().min(contact);
        }
    }

    /// Runs `n` steps with the servo driving the top platen towards the target (the time
    /// step bounded first, see [`Simulation::bound_time_step`]).
    pub fn servo_steps(&mut self, n: u64) -> Result<(), StepError> {
        self.platen_steps(n, RoundPlaten::Servo)
    }

    /// Runs `n` steps with the top platen moved as `mode` says ([`RoundPlaten`]): the servo
    /// towards the target, held still, or the servo only away from the sample.
    pub fn platen_steps(&mut self, n: u64, mode: RoundPlaten) -> Result<(), StepError> {
        self.relaxed_steps(n, mode, None)
    }

    /// [`Simulation::platen_steps`], with the FIRE rule applied before each step where
    /// `fire` holds its state ([`crate::dynamics::relaxation`]), and then without local
    /// damping (the rule is the relaxation; the scene's damping is restored after the steps,
    /// whatever their outcome).
    fn relaxed_steps(
        &mut self,
        n: u64,
        mode: RoundPlaten,
        mut fire: Option<&mut Fire>,
    ) -> Result<(), StepError> {
        self.bound_time_step();
        let target = self.target;
        let a = area(&self.config);
        let gain = self.config.loading.servo_gain;
        let vmax = self.config.loading.max_platen_speed;
        let damping = self.world.params.local_damping;
        if fire.is_some() {
            self.world.params.local_damping = 0.0;
        }
        let r = self.world.run_with(n, move |w| {
            let top = &w.walls[WALL_TOP];
            let sigma = top.force[2] / a;
            let err = target - sigma;
            // v > 0 moves the platen toward the sample.
            let v = if top.stiffness > 0.0 {
                (gain * err * a / (top.stiffness * w.dt)).clamp(-vmax, vmax)
            } else {
                vmax
            };
            let v = match mode {
                RoundPlaten::Servo => v,
                RoundPlaten::Hold => 0.0,
                RoundPlaten::Retract => v.min(0.0),
            };
            w.walls[WALL_TOP].velocity = [0.0, 0.0, -v];
            if let Some(f) = fire.as_deref_mut() {
                f.apply(&mut w.particles);
            }
        });
        self.world.params.local_damping = damping;
        r
    }

    /// Lets the packing settle with the platen as `mode` says until the unbalanced-force
    /// ratio is within `loading.unbalanced_force_tolerance`, the step limit
    /// `loading.max_equilibrium_steps` or the wall-clock `deadline` (the check `at_rest`).
    fn settle(
        &mut self,
        mode: RoundPlaten,
        deadline: Option<Instant>,
    ) -> Result<Equilibrium, StepError> {
        self.search(SearchKind::Rest, mode, true, deadline)
    }

    /// Runs the servo until equilibrium, the step limit `loading.max_equilibrium_steps` or the
    /// wall-clock `deadline`, and says which ended it.
    pub fn equilibrate(&mut self, deadline: Option<Instant>) -> Result<Equilibrium, StepError> {
        self.search(SearchKind::Target, RoundPlaten::Servo, false, deadline)
    }

    /// An equilibrium search: steps with the platen as `mode` says, checked every
    /// `loading.check_interval` steps, until the unbalanced-force ratio is within its
    /// tolerance (and, for [`SearchKind::Target`], the platen stress within
    /// `loading.stress_tolerance` of the target), the step limit or the `deadline`. Recorded
    /// in [`Simulation::search_trace`] when it is on, as following a round when `after_round`.
    fn search(
        &mut self,
        kind: SearchKind,
        mode: RoundPlaten,
        after_round: bool,
        deadline: Option<Instant>,
    ) -> Result<Equilibrium, StepError> {
        let l = self.config.loading.clone();
        let mut trace = self
            .search_trace
            .is_some()
            .then(|| SearchTrace::start(kind, after_round));
        let mut ke_peak = f64::NEG_INFINITY;
        let mut steps = 0u64;
        let mut ratios = LoadRatios::default();
        let mut fire = (self.config.numerics.relaxation == Relaxation::Fire).then(Fire::default);
        let eq = loop {
            self.relaxed_steps(l.check_interval, mode, fire.as_mut())?;
            steps += l.check_interval;
            let stress_ok = kind == SearchKind::Target
                && (self.sigma_v() - self.target).abs() <= l.stress_tolerance * self.target;
            let ufr_ok = self.balance_reached(&mut ratios);
            if let Some(t) = trace.as_mut() {
                let ke = self.world.particles.kinetic_energy_integrated();
                t.check(
                    steps,
                    stress_ok,
                    ufr_ok,
                    ke,
                    &mut ke_peak,
                    self.platen_at_cap(),
                );
            }
            if ufr_ok && (stress_ok || kind == SearchKind::Rest) {
                break Equilibrium::Reached;
            }
            if steps >= l.max_equilibrium_steps {
                break Equilibrium::StepLimit;
            }
            if deadline.is_some_and(|d| Instant::now() > d) {
                break Equilibrium::Deadline;
            }
        };
        if let (Some(mut t), Some(all)) = (trace, self.search_trace.as_mut()) {
            t.reached = eq == Equilibrium::Reached;
            all.push(t);
        }
        Ok(eq)
    }

    /// The balance half of an equilibrium test (`numerics.equilibrium_test`): the
    /// unbalanced-force ratio within `loading.unbalanced_force_tolerance`, or, with
    /// `load_change`, no grain's characteristic stress over strength changed by more than
    /// `numerics.load_change_tolerance` since the previous check of the same search, whose
    /// ratios `prev` holds (never at a search's first check, nor after the particle count
    /// changed). Without breakage (no strengths), the unbalanced force.
    fn balance_reached(&self, prev: &mut LoadRatios) -> bool {
        let n = &self.config.numerics;
        if n.equilibrium_test == EquilibriumTest::UnbalancedForce || self.weibull.is_none() {
            return self.world.unbalanced_force_ratio()
                <= self.config.loading.unbalanced_force_tolerance;
        }
        let now = self.load_ratios();
        let ok = prev.0.len() == now.len()
            && !now.is_empty()
            && prev
                .0
                .iter()
                .zip(&now)
                .all(|(a, b)| (a - b).abs() <= n.load_change_tolerance);
        prev.0 = now;
        ok
    }

    /// Each grain's characteristic stress over its strength as a breakage check sees it
    /// (0 for a grain that cannot break), in slot order.
    pub fn load_ratios(&self) -> Vec<f64> {
        let loads = self.check_loads();
        let p = &self.world.particles;
        let crit = self.config.breakage.criterion;
        (0..p.len())
            .into_par_iter()
            .map(|i| {
                if !p.strength[i].is_finite() {
                    return 0.0;
                }
                let pr = principal_stresses(loads.stress[i]);
                crit.characteristic_stress(&pr.values, loads.fmax[i], 2.0 * p.radius[i])
                    / p.strength[i]
            })
            .collect()
    }

    /// Whether the top platen moves at `loading.max_platen_speed` (the servo's cap).
    fn platen_at_cap(&self) -> bool {
        self.world.walls[WALL_TOP].velocity[2].abs() >= self.config.loading.max_platen_speed
    }

    /// Slots of the particles at or above their strength, each with its minor principal
    /// direction and largest contact force.
    pub fn find_breaking(&self) -> Vec<Breaking> {
        self.breakage_check().broken
    }

    /// The loads a breakage check sees: every contact, or all but the siblings' with
    /// `procedure.sibling_contact: exclude`.
    pub fn check_loads(&self) -> ParticleLoads {
        self.world.particle_loads_with(LoadOptions {
            exclude_siblings: self.config.procedure.sibling_contact == SiblingContact::Exclude,
        })
    }

    /// A breakage check: the grains that break ([`Simulation::find_breaking`]), with their
    /// characteristic stresses and the loads it saw.
    pub fn breakage_check(&self) -> BreakageCheck {
        if self.weibull.is_none() {
            return BreakageCheck::default();
        }
        let b = &self.config.breakage;
        let loads = self.check_loads();
        let p = &self.world.particles;
        let crit = b.criterion;
        let found: Vec<(Breaking, f64)> = (0..p.len())
            .into_par_iter()
            .filter_map(|i| {
                if !p.strength[i].is_finite() {
                    return None;
                }
                let d = 2.0 * p.radius[i];
                let pr = principal_stresses(loads.stress[i]);
                let cs = crit.characteristic_stress(&pr.values, loads.fmax[i], d);
                (cs >= p.strength[i]).then_some(((i, pr.directions[2], loads.fmax[i]), cs))
            })
            .collect();
        let (broken, char_stress) = found.into_iter().unzip();
        BreakageCheck {
            broken,
            char_stress,
            loads,
        }
    }

    /// The rows of the breakage record for the grains of `check` about to break in `round`
    /// of the stage in progress (their fragments get the next ids, two per grain in order,
    /// as [`Simulation::break_particles`] gives them).
    fn breakage_rows(&self, check: &BreakageCheck, round: u64) -> Vec<BreakageRow> {
        let w = &self.world;
        let p = &w.particles;
        let sigma_v = self.sigma_v();
        let stage = self.series.len() as u32;
        let released = |id: u64| w.release.iter().any(|r| r.id_a == id || r.id_b == id);
        check
            .broken
            .iter()
            .zip(&check.char_stress)
            .enumerate()
            .map(|(k, (&(slot, _, fmax), &cs))| {
                let (kind, partner, partner_d) = match check.loads.fmax_partner[slot] {
                    Partner::None => (PartnerKind::None, -1, f64::NAN),
                    Partner::Wall(wi) => (PartnerKind::Wall, wall_contact_id(wi), f64::NAN),
                    Partner::Grain(j) => {
                        let sibling = p.parent[slot] != crate::dynamics::particles::NO_PARENT
                            && p.parent[j] == p.parent[slot];
                        let kind = if sibling {
                            PartnerKind::Sibling
                        } else {
                            PartnerKind::Grain
                        };
                        (kind, p.id[j] as i64, 2.0 * p.radius[j])
                    }
                };
                let first = p.next_id + 2 * k as u64;
                BreakageRow {
                    stage,
                    round: round as u32,
                    step: w.steps,
                    time: w.time,
                    id: p.id[slot],
                    parent: p.parent[slot],
                    generation: p.generation[slot],
                    diameter: 2.0 * p.radius[slot],
                    char_stress: cs,
                    strength: p.strength[slot],
                    coordination: check.loads.coordination[slot],
                    fmax,
                    fmax_partner_kind: kind,
                    fmax_partner: partner,
                    fmax_partner_diameter: partner_d,
                    sibling_force: w.sibling_contact_force(slot),
                    release_active: released(p.id[slot]),
                    sigma_v,
                    target: self.target,
                    fragments: [first, first + 1],
                }
            })
            .collect()
    }

    /// Replaces the given particles by their fragments.
    pub fn break_particles(&mut self, broken: &[Breaking]) {
        let b = self.config.breakage.clone();
        let w = self.weibull.expect("breakage on");
        let seed = self.config.seed;
        let p = &self.world.particles;
        let mut keep = vec![true; p.len()];
        let mut new: Vec<NewParticle> = Vec::with_capacity(2 * broken.len());
        let mut releases = Vec::new();
        let mut next_id = p.next_id;
        for &(slot, axis, fmax) in broken {
            keep[slot] = false;
            let parent = ParentGrain::from_set(p, slot);
            let d_f = 2.0 * crate::breakage::fragment::fragment_radius(parent.radius);
            let breakable = b.min_diameter.is_none_or(|m| d_f >= m)
                && b.max_generation.is_none_or(|g| parent.generation + 1 < g);
            let strengths = [next_id, next_id + 1].map(|id| {
                if breakable {
                    w.draw(d_f, seed, id)
                } else {
                    f64::INFINITY
                }
            });
            new.extend(fragment_particles(&parent, axis, strengths));
            if b.release.mode == ReleaseMode::Ramp {
                releases.push(SiblingRelease::new(
                    next_id,
                    next_id + 1,
                    sibling_overlap(parent.radius),
                    b.release.steps,
                    b.release.force_cap_factor * fmax.max(1e-12) * cap_scale(&b.release),
                ));
            }
            next_id += 2;
        }
        if b.release.mode == ReleaseMode::Ramp {
            releases.extend(self.inherited_releases(broken, &new));
        }
        self.world.modify_particles(Some(&keep), &new);
        if self.config.numerics.sort_after_breakage {
            self.world.sort_spatially();
        }
        self.world.release.extend(releases);
        self.n_broken += broken.len() as u64;
    }

    /// The releases the fragments `new` (two per entry of `broken`, in order) inherit from
    /// the sibling releases in progress of their parents ([`inherited_overlaps`]): the
    /// overlap with the parent's sibling (or its fragments) is released over
    /// `breakage.release.steps` with the cap of the parent's release.
    fn inherited_releases(&self, broken: &[Breaking], new: &[NewParticle]) -> Vec<SiblingRelease> {
        let w = &self.world;
        let p = &w.particles;
        if w.release.is_empty() {
            return Vec::new();
        }
        let mut frags = HashMap::new();
        for (k, &(slot, _, _)) in broken.iter().enumerate() {
            let id = p.next_id + 2 * k as u64;
            let f = |j: usize| {
                (
                    id + j as u64,
                    new[2 * k + j].position,
                    new[2 * k + j].radius,
                )
            };
            frags.insert(p.id[slot], [f(0), f(1)]);
        }
        let active: Vec<(u64, u64, f64)> = w
            .release
            .iter()
            .filter(|r| frags.contains_key(&r.id_a) || frags.contains_key(&r.id_b))
            .map(|r| (r.id_a, r.id_b, r.force_cap))
            .collect();
        if active.is_empty() {
            return Vec::new();
        }
        let mut slot_of = HashMap::new();
        for &(a, b, _) in &active {
            slot_of.insert(a, usize::MAX);
            slot_of.insert(b, usize::MAX);
        }
        for (k, id) in p.id.iter().enumerate() {
            if let Some(s) = slot_of.get_mut(id) {
                *s = k;
            }
        }
        let survivor = |id: u64| {
            slot_of
                .get(&id)
                .filter(|&&k| k != usize::MAX)
                .map(|&k| (p.position[k], p.radius[k]))
        };
        let steps = self.config.breakage.release.steps;
        let scale = cap_scale(&self.config.breakage.release);
        inherited_overlaps(&active, &frags, survivor)
            .into_iter()
            .map(|o| SiblingRelease::new(o.id_a, o.id_b, o.overlap, steps, o.force_cap * scale))
            .collect()
    }

    /// Runs one loading stage (or the rest of the stage in progress) and records it; sets
    /// [`Simulation::stop`] when a stop condition is met. A failure (NaN, escape) ends the
    /// run with [`StopReason::Failed`] and records nothing (returns `None`).
    pub fn run_stage(&mut self) -> Option<&StageRecord> {
        self.run_stage_with(&mut |_| {})
    }

    /// [`Simulation::run_stage`], calling `between_rounds` after each round of breakage and
    /// separation that does not end the stage. There `self.stage` holds the stage's
    /// progress and `wall_s` the time spent so far: a checkpoint saved by the callback
    /// continues the stage exactly as if it had not been interrupted.
    pub fn run_stage_with(
        &mut self,
        between_rounds: &mut dyn FnMut(&Simulation),
    ) -> Option<&StageRecord> {
        let t0 = Instant::now();
        let start_wall = self.wall_s;
        let deadline = self
            .config
            .stop
            .wall_clock_s
            .map(|b| t0 + std::time::Duration::from_secs_f64((b - start_wall).max(0.0)));
        let mut cb = |s: &mut Simulation| {
            s.wall_s = start_wall + t0.elapsed().as_secs_f64();
            between_rounds(s);
        };
        let r = self.stage_inner(deadline, &mut cb);
        self.wall_s = start_wall + t0.elapsed().as_secs_f64();
        self.stage = None;
        match r {
            Ok(mut rec) => {
                // The record is built before this stage's time is added.
                rec.wall_s = self.wall_s;
                self.series.push(rec);
                self.check_stop();
            }
            Err(e) => {
                self.stop = Some(StopReason::Failed(self.failure_message(&e)));
                return None;
            }
        }
        self.series.last()
    }

    /// The message of a failed step: the error, and for an escape the particle's diameter,
    /// speed and integration inertia, which say whether a fast fine scaled by
    /// `numerics.fines_inertia_diameter` went through the wall (docs/physics.md, "Inertia
    /// scaling of the fines", the impact condition).
    fn failure_message(&self, e: &StepError) -> String {
        let StepError::Escaped { id, .. } = e else {
            return e.to_string();
        };
        let p = &self.world.particles;
        let Some(k) = p.id.iter().position(|x| x == id) else {
            return e.to_string();
        };
        let r = p.radius[k];
        let fines = fines_inertia_factor(r, p.fines_inertia_radius);
        let mut msg = format!(
            "{e} (diameter {:.3e} m, speed {:.3} m/s, integration inertia x{} = density_scale {} x fines factor {})",
            2.0 * r,
            norm(p.velocity[k]),
            p.density_scale * fines,
            p.density_scale,
            fines
        );
        if fines > 1.0 {
            msg.push_str(
                "; a fine with scaled inertia hit at speed is buried deeper than its radius \
                 (docs/physics.md, \"Inertia scaling of the fines\": the impact condition)",
            );
        }
        msg
    }

    fn stage_inner(
        &mut self,
        deadline: Option<Instant>,
        between_rounds: &mut dyn FnMut(&mut Simulation),
    ) -> Result<StageRecord, StepError> {
        // The void ratio the stage starts from: the last stage's, or the prepared sample's
        // (not the current one: a stage resumed mid-way has moved on).
        let e_prev = self
            .series
            .last()
            .map(|s| s.void_ratio)
            .unwrap_or(self.prep.void_ratio);
        let s_prev = self.series.last().map(|s| s.sigma_v).unwrap_or(0.0);
        let mut prog = match self.stage.take() {
            Some(p) => p,
            None => {
                self.target += self.config.loading.stress_increment;
                StageProgress {
                    broken_before: self.n_broken,
                    ..StageProgress::default()
                }
            }
        };
        // Whether the stage ends at an equilibrium with no breakage left; false when a limit
        // ends it first (mid-cascade or short of equilibrium).
        let mut equilibrium = false;
        let proc = self.config.procedure.clone();
        // Whether the next check is made at the target's equilibrium (the servo runs to it
        // first): always at the stage's first check and with `check: equilibrium`; with the
        // other checks after a round, only once such a check has found nothing. (A stage
        // resumed mid-way resumes after a round, so `rounds` alone says which.)
        let mut at_target = prog.rounds == 0 || proc.check == RoundCheck::Equilibrium;
        // Whether a breakage round came just before the next search (the search trace's
        // `after_round`).
        let mut after_round = prog.rounds > 0;
        loop {
            let t = self.world.counters.start();
            let eq = if at_target {
                self.search(
                    SearchKind::Target,
                    RoundPlaten::Servo,
                    after_round,
                    deadline,
                )?
            } else if proc.check == RoundCheck::AtRest {
                self.settle(proc.round_platen, deadline)?
            } else {
                Equilibrium::Reached
            };
            self.world.counters.add_since(t, |c| &mut c.equilibrate);
            if eq == Equilibrium::StepLimit {
                prog.timeouts += 1;
            }
            if eq == Equilibrium::Deadline {
                break;
            }
            let t = self.world.counters.start();
            let check = self.breakage_check();
            self.world.counters.add_since(t, |c| &mut c.breakage_check);
            if check.broken.is_empty() {
                if at_target {
                    equilibrium = eq == Equilibrium::Reached;
                    break;
                }
                // Nothing broke in the relaxed state: re-apply the stress, check again.
                at_target = true;
                after_round = false;
                continue;
            }
            let t = self.world.counters.start();
            prog.ke_before = prog
                .ke_before
                .max(self.world.particles.kinetic_energy_integrated());
            let rows = self.breakage_rows(&check, prog.rounds);
            self.breakage.extend(rows);
            self.break_particles(&check.broken);
            self.world.counters.add_since(t, |c| &mut c.fragmentation);
            let t = self.world.counters.start();
            let sep = self.config.breakage.separation_steps;
            let mut done = 0;
            while done < sep {
                let n = 100.min(sep - done);
                self.platen_steps(n, proc.round_platen)?;
                done += n;
                prog.ke_peak = prog
                    .ke_peak
                    .max(self.world.particles.kinetic_energy_integrated());
            }
            self.world.counters.add_since(t, |c| &mut c.separation);
            prog.rounds += 1;
            after_round = true;
            at_target = proc.check == RoundCheck::Equilibrium;
            // The particle-count and time-step limits end the stage at once (recorded
            // without equilibrium): each further round of a comminution cascade would cost
            // more than the last.
            if self.world.particles.len() > self.config.stop.max_particles
                || self.world.dt < self.config.stop.min_time_step
            {
                break;
            }
            if deadline.is_some_and(|d| Instant::now() > d) {
                break;
            }
            self.stage = Some(prog.clone());
            between_rounds(self);
            self.stage = None;
        }
        let sigma = self.sigma_v();
        let e = self.void_ratio();
        let e_nominal = self.void_ratio_nominal();
        self.work += 0.5 * (sigma + s_prev) * (e_prev - e).abs();
        let gap = platen_gap(&self.world);
        let p = &self.world.particles;
        Ok(StageRecord {
            target: self.target,
            sigma_v: sigma,
            void_ratio: e,
            void_ratio_nominal: e_nominal,
            equilibrium,
            axial_strain: (self.h0 - gap) / self.h0,
            n_particles: p.len() as u64,
            n_broken: self.n_broken,
            stage_broken: self.n_broken - prog.broken_before,
            mean_coordination: self.world.mean_contacts(),
            work_per_solid_volume: self.work,
            surface_area: p
                .radius
                .iter()
                .map(|r| 4.0 * std::f64::consts::PI * r * r)
                .sum(),
            time: self.world.time,
            steps: self.world.steps,
            wall_s: self.wall_s,
            dt: self.world.dt,
            release_ke_peak: prog.ke_peak,
            release_ke_before: prog.ke_before,
            equilibrium_timeouts: prog.timeouts,
        })
    }

    fn check_stop(&mut self) {
        let s = &self.config.stop;
        self.stop = if self.target >= s.max_stress * (1.0 - 1e-12) {
            Some(StopReason::MaxStress)
        } else if self.world.dt < s.min_time_step {
            Some(StopReason::MinTimeStep)
        } else if self.world.particles.len() > s.max_particles {
            Some(StopReason::MaxParticles)
        } else if s.wall_clock_s.is_some_and(|b| self.wall_s >= b) {
            Some(StopReason::WallClock)
        } else {
            None
        };
    }
}

/// The [`Checkpoint`] in the bytes of a checkpoint file of layout 7, 6, 5 or 4; the error says
/// which layout an older file has, or why its body cannot be decoded.
fn decode_checkpoint(bytes: &[u8]) -> Result<Checkpoint, CheckpointError> {
    if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC.as_slice()) {
        let (c, rest) =
            postcard::take_from_bytes::<Checkpoint>(body).map_err(CheckpointError::Decode)?;
        if !rest.is_empty() {
            return Err(CheckpointError::Trailing(rest.len()));
        }
        return Ok(c);
    }
    if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC_V6.as_slice()) {
        let (c, rest) =
            postcard::take_from_bytes::<Checkpoint6>(body).map_err(CheckpointError::Decode)?;
        if !rest.is_empty() {
            return Err(CheckpointError::Trailing(rest.len()));
        }
        return Ok(c.into());
    }
    if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC_V5.as_slice()) {
        let (c, rest) =
            postcard::take_from_bytes::<Checkpoint5>(body).map_err(CheckpointError::Decode)?;
        if !rest.is_empty() {
            return Err(CheckpointError::Trailing(rest.len()));
        }
        return Ok(c.into());
    }
    if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC_V4.as_slice()) {
        return bincode::deserialize::<Checkpoint5>(body)
            .map(Checkpoint::from)
            .map_err(CheckpointError::DecodeLayout4);
    }
    let layout = if bytes.starts_with(CHECKPOINT_MAGIC_V3) {
        "layout 3, written by an earlier dembreak (before `breakage.release.cap_basis`)"
    } else if bytes.starts_with(CHECKPOINT_MAGIC_V2) {
        "layout 2, written by an earlier dembreak whose void ratio counted sphere overlaps \
         twice"
    } else {
        "an unknown layout (or layout 1, without a header)"
    };
    Err(CheckpointError::OldLayout { layout })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_are_read_back_exactly_and_older_layouts_are_refused() {
        let mut c = SceneConfig::default();
        c.sample.n_particles = 150;
        c.sample.cylinder_diameter = 0.012;
        c.sample.prep_platen_speed = 2.0;
        c.numerics.density_scale = 100.0;
        let mut sim = Simulation::new(c).unwrap();
        sim.stage = Some(StageProgress {
            broken_before: 3,
            ke_peak: 1e-9,
            ke_before: 2e-10,
            timeouts: 1,
            rounds: 2,
        });
        let dir = std::env::temp_dir().join(format!("dembreak-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.ckpt");
        // Current layout, with a stage in progress.
        sim.save_checkpoint(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], CHECKPOINT_MAGIC);
        let back = Simulation::load_checkpoint(&path).unwrap();
        assert_eq!(back.checkpoint(), sim.checkpoint());
        // The layout before: refused with a message that names the file and the layout.
        let mut old = CHECKPOINT_MAGIC_V2.to_vec();
        old.extend_from_slice(&bytes[8..]);
        std::fs::write(&path, &old).unwrap();
        let e = Simulation::load_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains("a.ckpt") && e.contains("layout 2"), "{e}");
        let mut old = CHECKPOINT_MAGIC_V3.to_vec();
        old.extend_from_slice(&bytes[8..]);
        std::fs::write(&path, &old).unwrap();
        let e = Simulation::load_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains("a.ckpt") && e.contains("layout 3"), "{e}");
        // A truncated file is an error that names it.
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let e = Simulation::load_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains("a.ckpt"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A layout-4 file (bincode, written by the binaries before layout 5) is read:
    /// `data/checkpoints/crush.ckpt` is kept in layout 4 for this test (and for `dembreak bench
    /// --scene crush`, whose fingerprint it fixes). Its content, re-encoded through the mirror
    /// of layouts 4 and 5, gives the file's own bytes (so the mirror is the old layout field
    /// for field); the same content in layouts 5 and 6 reads to the same checkpoint, with
    /// `sort_after_breakage` off, the procedure at its defaults and an empty breakage record;
    /// and a simulation saved in layout 7 reads back to the same state, bit for bit.
    #[test]
    fn layout_4_5_and_6_checkpoints_are_read_and_a_layout_7_round_trip_is_exact() {
        let file =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/checkpoints/crush.ckpt");
        let bytes = std::fs::read(&file).unwrap();
        assert_eq!(
            &bytes[..8],
            CHECKPOINT_MAGIC_V4,
            "crush.ckpt is no longer layout 4"
        );
        let c4 = decode_checkpoint(&bytes).unwrap();
        assert!(!c4.config.numerics.sort_after_breakage);
        assert!(c4.config.procedure.is_default() && c4.breakage.is_empty());
        let mirror: Checkpoint5 = bincode::deserialize(&bytes[8..]).unwrap();
        assert!(
            bincode::serialize(&mirror).unwrap() == bytes[8..],
            "the layout-5 mirror does not re-encode the layout-4 file"
        );
        let mut v5 = CHECKPOINT_MAGIC_V5.to_vec();
        v5.extend(postcard::to_stdvec(&mirror).unwrap());
        let c5 = decode_checkpoint(&v5).unwrap();
        assert!(c5 == c4, "layout 5 does not read to the layout-4 content");
        let mut v6 = CHECKPOINT_MAGIC_V6.to_vec();
        v6.extend(postcard::to_stdvec(&Checkpoint6::of(&c4)).unwrap());
        let c6 = decode_checkpoint(&v6).unwrap();
        assert!(c6 == c4, "layout 6 does not read to the layout-4 content");
        let mut v7 = CHECKPOINT_MAGIC.to_vec();
        v7.extend(postcard::to_stdvec(&c4).unwrap());
        assert!(decode_checkpoint(&v7).unwrap() == c4);
        // Layout 7 holds the settings added since, and the breakage record.
        let mut on = c4.clone();
        on.config.numerics.sort_after_breakage = true;
        on.config.procedure.sibling_contact = super::super::procedure::SiblingContact::Exclude;
        on.config.procedure.check = super::super::procedure::RoundCheck::AtRest;
        on.breakage.push(crate::io::BreakageRow {
            stage: 3,
            round: 1,
            step: 12_345,
            time: 1.5e-3,
            id: 7,
            parent: crate::io::NO_PARENT,
            generation: 0,
            diameter: 1.9e-3,
            char_stress: 2.5e7,
            strength: 2.4e7,
            coordination: 4,
            fmax: 12.0,
            fmax_partner_kind: crate::io::PartnerKind::Wall,
            fmax_partner: 2,
            fmax_partner_diameter: f64::NAN,
            sibling_force: 0.0,
            release_active: false,
            sigma_v: 4.0e5,
            target: 5.0e5,
            fragments: [900, 901],
        });
        let mut v7 = CHECKPOINT_MAGIC.to_vec();
        v7.extend(postcard::to_stdvec(&on).unwrap());
        let back = decode_checkpoint(&v7).unwrap();
        assert!(
            postcard::to_stdvec(&back).unwrap() == postcard::to_stdvec(&on).unwrap(),
            "layout 7 does not hold the procedure or the record"
        );
        // Through the files: layout 4 read, saved in layout 7, read again.
        let sim = Simulation::load_checkpoint(&file).unwrap();
        let dir = std::env::temp_dir().join(format!("dembreak-ckpt6-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("b.ckpt");
        sim.save_checkpoint(&path).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[..8], CHECKPOINT_MAGIC);
        let back = Simulation::load_checkpoint(&path).unwrap();
        let enc = |s: &Simulation| postcard::to_stdvec(&s.checkpoint()).unwrap();
        assert!(
            enc(&back) == enc(&sim),
            "layout 7 file round trip not exact"
        );
        // Trailing bytes after a layout-7, 6 or 5 body are refused.
        for mut body in [v7, v6, v5] {
            body.push(0);
            let e = decode_checkpoint(&body).unwrap_err().to_string();
            assert!(e.contains("after the end"), "{e}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
