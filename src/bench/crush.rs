//! The crushing benchmark (`dembreak bench --scene crush`): a fixed, seeded crushing workload
//! timed the way a crushing run spends its time.
//!
//! The workload: the paper's sample (857 grains of 2 mm, 20 mm cylinder, e0 = 0.75), criterion
//! p, m = 3.3, seed 1, in the paper's 125 kPa stages with the numerics of the quick campaign
//! (density scaling x1000, dt_safety 0.2, equilibrium tolerances 2 %, 200 separation steps;
//! [`crush_config`], the `ref` of `campaigns/fines-scaling.yaml`), started from the checkpoint
//! shipped in `data/checkpoints/crush.ckpt` (the state after the stage of
//! [`CRUSH_START_TARGET`], made by [`make_crush_checkpoint`], deterministic) and run for
//! [`CRUSH_STAGES`] stages: stages with many breakage rounds, sibling releases, fines of
//! several generations, a growing particle set.
//!
//! After every stage the benchmark does what a campaign does with it, and times it as output:
//! the series row, a snapshot when the target reaches a new multiple of
//! `output.snapshot_interval` (built in memory, not written: HDF5 writing is not the engine's
//! cost), and a checkpoint saved to a temporary file (atomic write with fsync).
//!
//! Reported ([`CrushResult`]): wall and CPU seconds, particle-steps (the sum over steps of the
//! particles stepped) and particle-steps per second, steps per breakage, and the split of the
//! wall time between the phases of a stage (equilibration, separation steps, breakage checks,
//! fragmentation, output; see [`crate::counters::Counters`]) and, inside them, the neighbour
//! rebuilds and the force passes. The timers stay on for the whole run (two `Instant::now()`
//! per step stage: well under 1 % of a step of about a thousand grains).
//!
//! Invariant: the trajectory is that of the simulation run as a campaign (same code path,
//! [`Simulation::run_stage`]); it does not depend on the number of threads, so the final
//! particle count, breakages and void ratio are the same for any `--threads-list` (checked
//! by the report's `fingerprint`).

use super::{pool, process_cpu_seconds};
use crate::breakage::Criterion;
use crate::campaign::expand::apply_settings;
use crate::counters::Counters;
use crate::error::Error;
use crate::oedometer::config::CapBasis;
use crate::oedometer::search_trace::{summarize, SearchGroup};
use crate::oedometer::snapshot::{series_row, snapshot};
use crate::oedometer::{SceneConfig, Simulation};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Target of the last recorded stage of the shipped checkpoint, Pa.
pub const CRUSH_START_TARGET: f64 = 5.125e6;
/// Stages the benchmark runs from the checkpoint (125 kPa each).
pub const CRUSH_STAGES: u32 = 8;

/// Directory of the shipped checkpoints (`data/checkpoints` of the source tree).
pub fn checkpoint_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/checkpoints")
}

/// The scene of the crushing benchmark (see the module documentation): the paper's sample,
/// p criterion, seed 1, 125 kPa stages, quick numerics; no stop limit below 25 MPa.
pub fn crush_config() -> SceneConfig {
    let mut c = SceneConfig {
        seed: 1,
        ..SceneConfig::default()
    };
    c.sample.n_particles = 857;
    c.loading.stress_increment = 125.0e3;
    c.loading.stress_tolerance = 0.02;
    c.loading.unbalanced_force_tolerance = 0.02;
    c.breakage.criterion = Criterion::P;
    c.breakage.separation_steps = 200;
    // The workload is fixed across versions: the force cap it was made with (the default
    // until 2026-12-18), whatever the default is now.
    c.breakage.release.cap_basis = CapBasis::Force;
    c.numerics.dt_safety = 0.2;
    c.numerics.density_scale = 1000.0;
    c.stop.max_stress = 25.0e6;
    c.stop.max_particles = 1_000_000;
    c.stop.wall_clock_s = None;
    c.output.snapshot_interval = 1.0e6;
    c.output.contacts = false;
    c
}

/// Prepares the sample of [`crush_config`] and loads it stage by stage up to
/// [`CRUSH_START_TARGET`], then writes the checkpoint `dir/crush.ckpt`. Deterministic (the
/// engine gives bitwise the same result for any thread count), so this reproduces the file.
pub fn make_crush_checkpoint(dir: &Path, mut log: impl FnMut(&str)) -> Result<PathBuf, Error> {
    let mut sim = Simulation::new(crush_config())?;
    log(&format!(
        "prepared: {} grains, e0 = {:.4}",
        sim.world.particles.len(),
        sim.prep.void_ratio
    ));
    while sim.recorded_target() < CRUSH_START_TARGET * (1.0 - 1e-12) {
        let Some(r) = sim.run_stage().cloned() else {
            return Err(Error::Failed(format!("stage failed: {:?}", sim.stop)));
        };
        log(&format!(
            "stage {:.3} MPa: sigma_v {:.3} MPa, e {:.4}, N {}, broken {} (+{}), dt {:.3e} s",
            r.target / 1e6,
            r.sigma_v / 1e6,
            r.void_ratio,
            r.n_particles,
            r.n_broken,
            r.stage_broken,
            r.dt
        ));
        if sim.is_done() {
            return Err(Error::Failed(format!(
                "stopped before the start stress: {:?}",
                sim.stop
            )));
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = dir.join("crush.ckpt");
    sim.save_checkpoint(&path)?;
    Ok(path)
}

/// What [`run_crush`] runs.
#[derive(Clone, Debug, PartialEq)]
pub struct CrushOptions {
    /// Threads of the rayon pool.
    pub threads: usize,
    /// Stages to run from the checkpoint (default [`CRUSH_STAGES`]).
    pub stages: u32,
    /// Scene settings applied to the checkpoint's scene, as `(dotted key path, YAML value)`,
    /// e.g. `numerics.fines_inertia_diameter = 0.5e-3`. Only `numerics`, `loading`,
    /// `breakage.separation_steps` and `breakage.release` keys: the sample, material and
    /// strengths of a stored state cannot change.
    pub settings: Vec<(String, serde_yaml::Value)>,
    /// The checkpoint (default `data/checkpoints/crush.ckpt`).
    pub checkpoint: PathBuf,
    /// Segments of the pair-force pass whatever `threads` (default `None`: one per thread;
    /// [`crate::pipeline::World::set_pair_segments`]). Changes the cost, not the results.
    pub segments: Option<usize>,
    /// Record where the equilibrium searches' steps go
    /// ([`crate::oedometer::search_trace`]; default false). Changes neither the results nor
    /// the steps; adds a kinetic-energy sum per check (every `loading.check_interval` steps).
    pub search_trace: bool,
}

impl Default for CrushOptions {
    fn default() -> Self {
        Self {
            threads: 1,
            stages: CRUSH_STAGES,
            settings: Vec::new(),
            checkpoint: checkpoint_dir().join("crush.ckpt"),
            segments: None,
            search_trace: false,
        }
    }
}

/// Parses `KEY=VALUE` (VALUE a YAML scalar) into a setting for [`CrushOptions::settings`].
pub fn parse_setting(s: &str) -> Result<(String, serde_yaml::Value), Error> {
    let (k, v) = s.split_once('=').ok_or_else(|| {
        Error::input(format!(
            "--set {s}: expected KEY=VALUE, e.g. numerics.fines_inertia_diameter=0.5e-3"
        ))
    })?;
    let k = k.trim();
    let allowed = k.starts_with("numerics.")
        || k.starts_with("loading.")
        || k == "breakage.separation_steps"
        || k.starts_with("breakage.release.");
    if !allowed {
        return Err(Error::Input(format!(
            "--set {k}: only numerics.*, loading.*, breakage.separation_steps and breakage.release.* can change on a stored state"
        )));
    }
    let v: serde_yaml::Value = serde_yaml::from_str(v.trim())
        .map_err(|e| Error::input(format!("--set {k}: value: {e}")))?;
    Ok((k.to_string(), v))
}

/// Wall seconds of each phase of the run (see [`crate::counters::Counters`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct CrushPhases {
    /// Servo steps to equilibrium and their checks.
    pub equilibrate_s: f64,
    /// Separation steps after breakages.
    pub separation_s: f64,
    /// Breakage checks (stress tensors, criterion).
    pub breakage_check_s: f64,
    /// Replacing broken grains by fragments.
    pub fragmentation_s: f64,
    /// Stage output (series row, snapshots, checkpoints).
    pub output_s: f64,
    /// Wall time outside these phases (loading the checkpoint is not counted).
    pub other_s: f64,
    /// Neighbour-list rebuilds (inside equilibration and separation).
    pub neighbour_rebuild_s: f64,
    /// Pair force pass (inside equilibration and separation).
    pub pair_forces_s: f64,
    /// Of the pair force pass: the cross pairs' phase, when it runs as several tasks.
    pub pair_cross_s: f64,
    /// Kick, drift, walls and second kick (inside equilibration and separation).
    pub integrate_gather_s: f64,
}

/// How the pair pass split its pairs between tasks over a run
/// ([`crate::counters::PairSplit`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PairSplitReport {
    /// Splits made (one per neighbour list while the pass runs as several tasks).
    pub splits: u64,
    /// Tasks of the last split.
    pub tasks: u64,
    /// Cross pairs over listed pairs, summed over the splits (`null` without a split).
    pub cross_fraction: Option<f64>,
    /// The busiest segment's internal pairs over all internal pairs, summed over the
    /// splits: 1/tasks when balanced (`null` without a split).
    pub busiest_share: Option<f64>,
    /// Load balance of the cross-pair phase's tasks: their mean busy time over the slowest's
    /// ([`crate::counters::TaskBusy::balance`]; 1 when balanced, `null` without a split).
    pub cross_balance: Option<f64>,
    /// The same for the segments' phase.
    pub segment_balance: Option<f64>,
    /// Slowest task's busy time, summed over the cross-pair phase's runs, s.
    pub cross_slowest_s: f64,
    /// The same for the segments' phase, s.
    pub segment_slowest_s: f64,
}

/// One crushing-benchmark run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CrushResult {
    /// `crush`.
    pub scene: String,
    /// Threads of the pool.
    pub threads: usize,
    /// The `--set` settings, as `key=value`.
    pub settings: Vec<String>,
    /// Target of the checkpoint's last stage and of the last stage run, Pa.
    pub start_target_pa: f64,
    /// Target of the last stage run, Pa.
    pub end_target_pa: f64,
    /// Stages run.
    pub stages: u32,
    /// Breakage rounds (breakage, separation) over the stages.
    pub rounds: u64,
    /// Rounds of the stage with the most.
    pub max_rounds_per_stage: u64,
    /// Breakages over the stages.
    pub breakages: u64,
    /// Particles at the start and at the end.
    pub particles_start: usize,
    /// Particles at the end.
    pub particles_end: usize,
    /// Smallest grain diameter at the end, m.
    pub d_min_end_m: f64,
    /// Highest fragment generation at the end.
    pub max_generation_end: u32,
    /// Time step at the start and at the end, s.
    pub dt_start_s: f64,
    /// Time step at the end, s.
    pub dt_end_s: f64,
    /// Steps run.
    pub steps: u64,
    /// Steps of the separation phases (rounds × `breakage.separation_steps`).
    pub separation_steps: u64,
    /// Steps of the equilibrium searches (all the other steps).
    pub equilibrate_steps: u64,
    /// Sum over the steps of the particles stepped.
    pub particle_steps: u64,
    /// Wall seconds of the stages (with their output).
    pub wall_s: f64,
    /// CPU seconds of the process over the same time (`null` where unavailable).
    pub cpu_s: Option<f64>,
    /// particle_steps / wall_s.
    pub particle_steps_per_s: f64,
    /// particle_steps / cpu_s.
    pub particle_steps_per_cpu_s: Option<f64>,
    /// steps / breakages (`null` without breakage).
    pub steps_per_breakage: Option<f64>,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
    /// Where the wall time went.
    pub phases: CrushPhases,
    /// How the pair pass split its pairs between parallel tasks (all zero on one thread, or
    /// while the particles are too few for a second task).
    pub pair_split: PairSplitReport,
    /// sigma_v and void ratio at the end (the mechanics, a check).
    pub end_sigma_v_pa: f64,
    /// Void ratio at the end.
    pub end_void_ratio: f64,
    /// `N/broken/e` at the end: equal for any thread count.
    pub fingerprint: String,
    /// Where the equilibrium searches' steps went, by kind of search (with
    /// [`CrushOptions::search_trace`]; `null` without).
    pub searches: Option<Vec<SearchGroup>>,
}

/// Runs the crushing benchmark: loads the checkpoint, applies the settings, runs the stages
/// with their output in a pool of `threads` threads, timers on. `on_stage` is called after
/// each stage with a progress line.
pub fn run_crush(
    opts: &CrushOptions,
    mut on_stage: impl FnMut(&str) + Send,
) -> Result<CrushResult, Error> {
    let mut sim = Simulation::load_checkpoint(&opts.checkpoint)?;
    if !opts.settings.is_empty() {
        // One at a time, so that a value of the wrong type is reported with its key.
        let mut cfg = sim.config.clone();
        for (k, v) in &opts.settings {
            cfg = apply_settings(&cfg, &[(k.clone(), v.clone())]).map_err(|e| {
                let shown = serde_yaml::to_string(v).unwrap_or_default();
                Error::input(format!("--set {k}={}: {e}", shown.trim()))
            })?;
        }
        cfg.validate()?;
        sim.world.set_params(cfg.numerics.integration())?;
        sim.config = cfg;
    }
    sim.world.set_pair_segments(opts.segments);
    sim.search_trace = opts.search_trace.then(Vec::new);
    sim.config.stop.max_stress = f64::INFINITY;
    sim.config.stop.max_particles = usize::MAX;
    sim.config.stop.wall_clock_s = None;
    sim.world.counters = Counters {
        enabled: true,
        ..Counters::default()
    };
    let tmp = std::env::temp_dir().join(format!("dembreak-crush-{}.ckpt", std::process::id()));
    let p0 = &sim.world.particles;
    let (particles_start, dt_start, start_target) = (p0.len(), sim.world.dt, sim.recorded_target());
    let broken0 = sim.n_broken;
    let interval = sim.config.output.snapshot_interval;
    let mut snapshots = 0u32;
    let mut max_rounds = 0u64;
    let pool = pool(opts.threads.max(1))?;
    let c0 = process_cpu_seconds();
    let t0 = Instant::now();
    pool.install(|| -> Result<(), Error> {
        for k in 0..opts.stages {
            let rounds_before = sim.world.counters.fragmentation.calls;
            let prev = sim.recorded_target();
            let Some(rec) = sim.run_stage().cloned() else {
                return Err(Error::Failed(format!("stage failed: {:?}", sim.stop)));
            };
            let rounds = sim.world.counters.fragmentation.calls - rounds_before;
            max_rounds = max_rounds.max(rounds);
            let t = sim.world.counters.start();
            let _row = series_row(&rec);
            if (rec.target / interval + 1e-9).floor() > (prev / interval + 1e-9).floor() {
                snapshots += 1;
                let _snap = snapshot(&sim, snapshots, sim.config.output.particles, false);
            }
            sim.save_checkpoint(&tmp)?;
            sim.world.counters.add_since(t, |c| &mut c.output);
            on_stage(&format!(
                "stage {}/{}: target {:.3} MPa, sigma_v {:.3} MPa, e {:.4}, N {}, +{} broken in {rounds} rounds, dt {:.3e} s, {:.1} s",
                k + 1,
                opts.stages,
                rec.target / 1e6,
                rec.sigma_v / 1e6,
                rec.void_ratio,
                rec.n_particles,
                rec.stage_broken,
                rec.dt,
                t0.elapsed().as_secs_f64()
            ));
        }
        Ok(())
    })?;
    let wall_s = t0.elapsed().as_secs_f64();
    let cpu_s = match (c0, process_cpu_seconds()) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let _ = std::fs::remove_file(&tmp);
    let c = &sim.world.counters;
    let phase_sum = c.equilibrate.seconds()
        + c.separation.seconds()
        + c.breakage_check.seconds()
        + c.fragmentation.seconds()
        + c.output.seconds();
    let phases = CrushPhases {
        equilibrate_s: c.equilibrate.seconds(),
        separation_s: c.separation.seconds(),
        breakage_check_s: c.breakage_check.seconds(),
        fragmentation_s: c.fragmentation.seconds(),
        output_s: c.output.seconds(),
        other_s: wall_s - phase_sum,
        neighbour_rebuild_s: c.neighbour_rebuild.seconds(),
        pair_forces_s: c.pair_forces.seconds(),
        pair_cross_s: c.pair_cross.seconds(),
        integrate_gather_s: c.integrate.seconds() + c.gather.seconds(),
    };
    let p = &sim.world.particles;
    let breakages = sim.n_broken - broken0;
    let ps = c.particle_steps;
    let e = sim.void_ratio();
    let sep_steps = c.fragmentation.calls * sim.config.breakage.separation_steps;
    Ok(CrushResult {
        scene: "crush".into(),
        threads: opts.threads.max(1),
        settings: opts
            .settings
            .iter()
            .map(|(k, v)| {
                format!(
                    "{k}={}",
                    serde_yaml::to_string(v).unwrap_or_default().trim()
                )
            })
            .collect(),
        start_target_pa: start_target,
        end_target_pa: sim.recorded_target(),
        stages: opts.stages,
        rounds: c.fragmentation.calls,
        max_rounds_per_stage: max_rounds,
        breakages,
        particles_start,
        particles_end: p.len(),
        d_min_end_m: 2.0 * p.min_radius(),
        max_generation_end: p.generation.iter().copied().max().unwrap_or(0),
        dt_start_s: dt_start,
        dt_end_s: sim.world.dt,
        steps: c.steps,
        separation_steps: sep_steps,
        equilibrate_steps: c.steps - sep_steps,
        particle_steps: ps,
        wall_s,
        cpu_s,
        particle_steps_per_s: ps as f64 / wall_s,
        particle_steps_per_cpu_s: cpu_s.map(|c| ps as f64 / c),
        steps_per_breakage: (breakages > 0).then(|| c.steps as f64 / breakages as f64),
        rebuilds: c.rebuilds,
        phases,
        pair_split: PairSplitReport {
            splits: c.pair_split.splits,
            tasks: c.pair_split.tasks,
            cross_fraction: c.pair_split.cross_fraction(),
            busiest_share: c.pair_split.busiest_share(),
            cross_balance: c.cross_tasks.balance(),
            segment_balance: c.segment_tasks.balance(),
            cross_slowest_s: c.cross_tasks.slowest.as_secs_f64(),
            segment_slowest_s: c.segment_tasks.slowest.as_secs_f64(),
        },
        end_sigma_v_pa: sim.sigma_v(),
        end_void_ratio: e,
        fingerprint: format!("N {} broken {} e {e:.12}", p.len(), sim.n_broken),
        searches: sim.search_trace.as_deref().map(summarize),
    })
}
