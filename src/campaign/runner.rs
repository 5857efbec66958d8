//! Running a campaign: output folder, thread pools, one simulation's output and checkpoints,
//! and resume. The folder's manifest and campaign copy are [`super::manifest`]'s, its locks
//! [`super::lock`]'s.
//!
//! Files of a campaign folder `<out>/`:
//! - `campaign.yaml`: a copy of the campaign file; `manifest.json`: the campaign hash and the
//!   simulations ([`Manifest`]);
//! - `<name>.h5` (+ `<name>.h5.d/` while it runs): the HDF5 output of each simulation
//!   (`docs/hdf5-layout.md`);
//! - `<name>.vtkhdf`: the ParaView file of a finished simulation ([`crate::io::vtkhdf`]),
//!   written after its HDF5 file is consolidated (`dembreak export DIR` makes it for any
//!   simulation, also one that is still running or was killed);
//! - `<name>.ckpt`: the checkpoint of an unfinished simulation, rewritten atomically after
//!   every stage, and within a long stage between two of its breakage rounds at most every
//!   [`MID_STAGE_CHECKPOINT_S`] seconds; removed when the simulation ends;
//! - `.dembreak.lock`: the process id of a whole-campaign run in progress (one machine);
//! - `.locks/<name>.lock`: the lock of one simulation ([`SimLock`], an advisory `flock`
//!   that works across the machines of a shared file system with locks, e.g. NFSv4), held
//!   by the process that runs it and released by the kernel when that process dies.
//!
//! Concurrency: any number of processes, on any machines, may run simulations of one
//! campaign in one folder at once (`dembreak run FILE --out DIR --sim K`, one per Slurm array
//! task). Invariants: a simulation is run, resumed or consolidated only by the holder of its
//! lock ([`super::lock`]); the manifest and the campaign copy are written only with the same
//! content (the folder's campaign hash is checked first) and through a temporary file unique
//! to the writer, renamed into place, so readers see one whole version or the other, never a
//! mix ([`super::manifest`]).
//!
//! Order of the writes after each stage: the snapshot (if due), the main HDF5 file with the
//! whole series, then the checkpoint. A SIGKILL at any moment therefore leaves a checkpoint
//! that is at most one stage behind the HDF5 file; resuming rewrites the file's series from
//! the checkpoint and runs the lost stage (or the lost rounds of a stage) again, which
//! reproduces them bit for bit (a snapshot of the same index is replaced by an identical
//! one). The final snapshot is written before the status "done", and the checkpoint is
//! removed only after consolidation, so a finished simulation is never run again.

use super::expand::Campaign;
use super::manifest::write_manifest;
use super::progress::{Outcome, Progress};
use crate::error::Error;
use crate::io::{self, RunInfo, SeriesRow, SimulationFile, Status};
use crate::oedometer::snapshot::{series_row, snapshot};
use crate::oedometer::{SceneConfig, Simulation, StageRecord, StopReason};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

// The folder's locks, manifest and ParaView export have their own modules; their items are
// also named here,
// where they were first, so that `campaign::runner::` paths keep working.
pub use super::lock::{
    dembreak_process_alive, host_name, lock_holder, sim_lock_holder, sim_lock_path, FolderLock,
    LockHolder, SimLock, LOCK, LOCKS_DIR,
};
pub use super::manifest::{
    check_extension, check_folder, difference_outside_stop, Manifest, ManifestSim, CAMPAIGN_COPY,
    MANIFEST, MANIFEST_FORMAT,
};
pub use super::paraview::export_paraview;

/// Least wall-clock time between two checkpoints taken inside one stage (between its
/// breakage rounds), s. Stages without breakage, and short ones, are checkpointed only at
/// their end; a cascade of breakage rounds that runs for hours loses at most this much
/// when the process is killed.
pub const MID_STAGE_CHECKPOINT_S: f64 = 120.0;

/// Options of [`run_campaign`].
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads in all; 0 = all cores.
    pub threads: usize,
    /// Discard previous results in `out` (also those of a different campaign) and start over.
    pub restart: bool,
    /// Accept a campaign that differs from the folder's only in the stop limits (`stop.*`)
    /// of its simulations: unfinished simulations continue from their checkpoints under the
    /// new limits; finished ones are kept as they are.
    pub extend: bool,
    /// Run only this simulation (its index in expansion order), beside other processes that
    /// may be running other simulations of the campaign in the same folder; None: all.
    pub only: Option<usize>,
}

/// How one simulation of a run ended.
#[derive(Clone, Debug, PartialEq)]
pub struct SimResult {
    /// Simulation name.
    pub name: String,
    /// Outcome.
    pub outcome: Outcome,
    /// Its last recorded stage (None when skipped or nothing was recorded).
    pub last: Option<StageRecord>,
}

/// What a campaign run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// The output folder.
    pub out: PathBuf,
    /// One result per simulation, in expansion order.
    pub results: Vec<SimResult>,
}

impl RunSummary {
    /// Number of results matching `f`.
    pub fn count(&self, f: impl Fn(&Outcome) -> bool) -> usize {
        self.results.iter().filter(|r| f(&r.outcome)).count()
    }

    /// True when no simulation failed or stopped on an error.
    pub fn all_ok(&self) -> bool {
        self.count(|o| matches!(o, Outcome::Failed(_) | Outcome::Error(_))) == 0
    }
}

/// The files of simulation `name` in `dir`: main HDF5 file, checkpoint.
pub fn sim_paths(dir: &Path, name: &str) -> (PathBuf, PathBuf) {
    (
        dir.join(format!("{name}.h5")),
        dir.join(format!("{name}.ckpt")),
    )
}

/// Removes every file of simulation `name` in `dir` (main file, side folder, checkpoint and
/// their temporaries).
fn remove_sim_files(dir: &Path, name: &str) -> Result<(), Error> {
    let (h5, ck) = sim_paths(dir, name);
    let side = dir.join(format!("{name}.h5.d"));
    let rm = |p: &Path| -> Result<(), Error> {
        let r = if p.is_dir() {
            fs::remove_dir_all(p)
        } else if p.exists() {
            fs::remove_file(p)
        } else {
            Ok(())
        };
        r.map_err(|e| Error::input(format!("{}: cannot remove: {e}", p.display())))
    };
    rm(&h5)?;
    rm(&io::vtkhdf::vtkhdf_path(&h5))?;
    rm(&side)?;
    rm(&ck)?;
    rm(&dir.join(format!(".{name}.h5.tmp")))?;
    rm(&dir.join(format!("{name}.ckpt.tmp")))
}

/// Target-stress level of the snapshot schedule: floor(target / interval), with a relative
/// allowance of 1e-9 for the rounding of summed increments.
fn level(target: f64, interval: f64) -> u64 {
    (target / interval + 1e-9).floor().max(0.0) as u64
}

/// The snapshot schedule replayed over a recorded series: (index of the next snapshot,
/// series length at the last snapshot). Snapshot 0 is the prepared sample; a further one
/// follows each stage whose target stress reaches a new multiple of the interval.
fn replay_schedule(series: &[StageRecord], interval: f64) -> (u32, usize) {
    let mut next = 1u32;
    let mut at = 0usize;
    let mut prev = 0u64;
    for (i, r) in series.iter().enumerate() {
        let l = level(r.target, interval);
        if l > prev {
            next += 1;
            at = i + 1;
        }
        prev = l;
    }
    (next, at)
}

fn rows(sim: &Simulation) -> Vec<SeriesRow> {
    sim.series.iter().map(series_row).collect()
}

fn run_info(name: &str, scene: &SceneConfig) -> RunInfo {
    RunInfo {
        name: name.to_string(),
        criterion: scene.breakage.criterion.name().to_string(),
        seed: scene.seed,
        weibull_modulus: scene.breakage.weibull_modulus,
        config_yaml: serde_yaml::to_string(scene).unwrap_or_default(),
    }
}

fn remove_if_exists(p: &Path) -> Result<(), Error> {
    match fs::remove_file(p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::input(format!("{}: cannot remove: {e}", p.display()))),
    }
}

/// The outcome of a simulation whose file says it has ended ("done" or "failed"), after
/// completing its last steps if a kill interrupted them (consolidation, checkpoint removal);
/// None when it has to run.
pub fn finished_outcome(
    dir: &Path,
    name: &str,
) -> Result<Option<(Outcome, Option<SeriesRow>)>, Error> {
    let (h5, ck) = sim_paths(dir, name);
    if !h5.exists() {
        return Ok(None);
    }
    let Ok(header) = io::read_header(&h5) else {
        return Ok(None);
    };
    let outcome = match header.status {
        Status::Done => Outcome::Skipped(format!("done, {}", header.stop_reason)),
        Status::Failed => Outcome::Skipped(format!("failed: {}", header.status_message)),
        Status::Running | Status::Interrupted => return Ok(None),
    };
    if !header.consolidated {
        SimulationFile::open_existing(&h5).and_then(|f| f.consolidate())?;
    }
    if !io::vtkhdf::vtkhdf_path(&h5).exists() {
        export_paraview(&h5)?;
    }
    remove_if_exists(&ck)?;
    let last = io::read_series(&h5).ok().and_then(|s| s.last().copied());
    Ok(Some((outcome, last)))
}

/// Runs one simulation; with `out`, writes `<out>/<name>.h5` and `<out>/<name>.ckpt` and
/// continues from the checkpoint if there is one (of the same scene). Runs in the current
/// rayon pool. Never panics on a simulation failure: it is the [`Outcome::Failed`] result.
pub fn run_simulation(
    name: &str,
    scene: &SceneConfig,
    out: Option<&Path>,
    progress: &dyn Progress,
) -> SimResult {
    match run_inner(name, scene, out, progress) {
        Ok(r) => r,
        Err(e) => {
            let outcome = Outcome::Error(e.to_string());
            progress.finish(name, &outcome, None);
            SimResult {
                name: name.into(),
                outcome,
                last: None,
            }
        }
    }
}

fn run_inner(
    name: &str,
    scene: &SceneConfig,
    out: Option<&Path>,
    progress: &dyn Progress,
) -> Result<SimResult, Error> {
    let ckpt = out.map(|d| sim_paths(d, name).1);
    let info = run_info(name, scene);
    let mut run = match resumable(ckpt.as_deref(), scene)? {
        Some(sim) => Run::resumed(name, scene, out, ckpt, progress, &info, sim)?,
        None => match Run::prepared(name, scene, out, ckpt, progress, &info)? {
            Ok(run) => run,
            Err(failed) => return Ok(failed),
        },
    };
    while !run.sim.is_done() {
        if let Some(failed) = run.stage()? {
            return Ok(failed);
        }
    }
    run.finish()
}

/// The simulation a checkpoint at `ckpt` continues, if there is one of the same scene (or
/// of the same scene under other stop limits: an extended campaign).
fn resumable(ckpt: Option<&Path>, scene: &SceneConfig) -> Result<Option<Simulation>, Error> {
    let Some(ck) = ckpt.filter(|c| c.exists()) else {
        return Ok(None);
    };
    let mut sim = Simulation::load_checkpoint(ck).map_err(|e| {
        Error::input(format!(
            "cannot resume from the checkpoint: {e} (use --restart)"
        ))
    })?;
    if sim.config == *scene {
        return Ok(Some(sim));
    }
    if difference_outside_stop(&sim.config, scene).is_none() {
        // New stop limits (an extended campaign): they only decide when to stop, so
        // the continued run is the one an uninterrupted run with them would give.
        sim.config.stop = scene.stop.clone();
        return Ok(Some(sim));
    }
    Ok(None)
}

/// One simulation while it runs: its state, its open file (with an output folder) and where
/// its snapshot schedule stands.
struct Run<'a> {
    name: &'a str,
    progress: &'a dyn Progress,
    /// Stress between two snapshots, Pa.
    interval: f64,
    /// Whether snapshots hold the particle and contact arrays.
    want: (bool, bool),
    /// The checkpoint's path (with an output folder).
    ckpt: Option<PathBuf>,
    sim: Simulation,
    file: Option<SimulationFile>,
    /// Index of the next snapshot.
    next_index: u32,
    /// Length of the series at the last snapshot.
    snap_len: usize,
    /// False right after a resume: the state before the first stage then has its snapshot
    /// already (or is between snapshots), and is not kept for a failure.
    live: bool,
    /// When the last checkpoint was written.
    last_ck: Instant,
}

impl<'a> Run<'a> {
    /// A run continuing from checkpointed `sim`: its file is reopened (or made anew) and
    /// its series rewritten from the checkpoint.
    fn resumed(
        name: &'a str,
        scene: &SceneConfig,
        out: Option<&Path>,
        ckpt: Option<PathBuf>,
        progress: &'a dyn Progress,
        info: &RunInfo,
        sim: Simulation,
    ) -> Result<Self, Error> {
        progress.start(name, scene.stop.max_stress, Some(&sim));
        let mut file = match out {
            Some(d) => Some(match SimulationFile::open_existing(&sim_paths(d, name).0) {
                Ok(f) => f,
                Err(_) => SimulationFile::create(d, info.clone())?,
            }),
            None => None,
        };
        if let Some(f) = &mut file {
            f.set_config_yaml(&info.config_yaml);
            f.set_breakage(&sim.breakage);
            f.write_main(&rows(&sim), Status::Running, "", "")?;
        }
        let interval = scene.output.snapshot_interval;
        let (next_index, snap_len) = replay_schedule(&sim.series, interval);
        // The pair forces of a restored state are recomputed by its next step only.
        Ok(Self {
            name,
            progress,
            interval,
            want: (scene.output.particles, scene.output.contacts),
            ckpt,
            sim,
            file,
            next_index,
            snap_len,
            live: false,
            last_ck: Instant::now(),
        })
    }

    /// A new run: the file is made, the sample prepared, snapshot 0 and the first checkpoint
    /// written. A preparation that fails gives the failed result (recorded in the file)
    /// instead.
    fn prepared(
        name: &'a str,
        scene: &SceneConfig,
        out: Option<&Path>,
        ckpt: Option<PathBuf>,
        progress: &'a dyn Progress,
        info: &RunInfo,
    ) -> Result<Result<Self, SimResult>, Error> {
        progress.start(name, scene.stop.max_stress, None);
        let mut file = match out {
            Some(d) => Some(SimulationFile::create(d, info.clone())?),
            None => None,
        };
        let sim = match Simulation::new(scene.clone()) {
            Ok(s) => s,
            Err(m) => {
                let msg = format!("preparation failed: {m}");
                if let Some(mut f) = file {
                    f.write_main(&[], Status::Failed, &msg, "failed")?;
                    f.consolidate()?;
                }
                let outcome = Outcome::Failed(msg);
                progress.finish(name, &outcome, None);
                return Ok(Err(SimResult {
                    name: name.into(),
                    outcome,
                    last: None,
                }));
            }
        };
        progress.prepared(name, &sim);
        let want = (scene.output.particles, scene.output.contacts);
        if let Some(f) = &mut file {
            f.write_snapshot(&snapshot(&sim, 0, want.0, want.1))?;
            if let Some(ck) = &ckpt {
                sim.save_checkpoint(ck)?;
            }
        }
        Ok(Ok(Self {
            name,
            progress,
            interval: scene.output.snapshot_interval,
            want,
            ckpt,
            sim,
            file,
            next_index: 1,
            snap_len: 0,
            live: true,
            last_ck: Instant::now(),
        }))
    }

    /// Runs one stage (checkpointing between its breakage rounds at most every
    /// [`MID_STAGE_CHECKPOINT_S`]) and writes its output; a stage that fails gives the
    /// failed result.
    fn stage(&mut self) -> Result<Option<SimResult>, Error> {
        // Keep the state before the stage when it has no snapshot yet, so that a failure
        // still leaves a snapshot of the last good stage.
        let before = (self.file.is_some() && self.live && self.sim.series.len() != self.snap_len)
            .then(|| self.sim.clone());
        let prev_level = level(self.sim.recorded_target(), self.interval);
        let mut ck_error = None;
        let rec = {
            let ck_path = self.ckpt.as_deref().filter(|_| self.file.is_some());
            let (name, progress, last_ck) = (self.name, self.progress, &mut self.last_ck);
            let mut between_rounds = |s: &Simulation| {
                let Some(ck) = ck_path else { return };
                if ck_error.is_some() || last_ck.elapsed().as_secs_f64() < MID_STAGE_CHECKPOINT_S {
                    return;
                }
                match s.save_checkpoint(ck) {
                    Ok(()) => {
                        *last_ck = Instant::now();
                        progress.checkpoint(name, s);
                    }
                    Err(e) => ck_error = Some(e),
                }
            };
            self.sim.run_stage_with(&mut between_rounds).cloned()
        };
        if let Some(e) = ck_error {
            return Err(Error::input(format!("mid-stage checkpoint: {e}")));
        }
        self.live = true;
        match rec {
            Some(r) => {
                self.stage_output(&r, prev_level)?;
                Ok(None)
            }
            None => self.failed(before.as_ref()).map(Some),
        }
    }

    /// After stage `r` (begun at snapshot level `prev_level`): the snapshot if due, the main file with the whole series, then the
    /// checkpoint (this order is what makes a kill at any moment resumable).
    fn stage_output(&mut self, r: &StageRecord, prev_level: u64) -> Result<(), Error> {
        self.progress.stage(self.name, r, &self.sim);
        let done = self.sim.is_done();
        let Some(f) = &mut self.file else {
            return Ok(());
        };
        f.set_breakage(&self.sim.breakage);
        if level(r.target, self.interval) > prev_level || done {
            f.write_snapshot(&snapshot(
                &self.sim,
                self.next_index,
                self.want.0,
                self.want.1,
            ))?;
            self.next_index += 1;
            self.snap_len = self.sim.series.len();
        }
        if done {
            let reason = self.sim.stop.as_ref().map(|s| s.name()).unwrap_or("");
            f.write_main(&rows(&self.sim), Status::Done, "", reason)?;
        } else {
            f.write_main(&rows(&self.sim), Status::Running, "", "")?;
            if let Some(ck) = &self.ckpt {
                self.sim.save_checkpoint(ck)?;
                self.last_ck = Instant::now();
            }
        }
        Ok(())
    }

    /// A failed stage: the snapshot of the state before it (if it had none), the file marked
    /// failed and consolidated, the checkpoint removed.
    fn failed(&mut self, before: Option<&Simulation>) -> Result<SimResult, Error> {
        let msg = match &self.sim.stop {
            Some(StopReason::Failed(m)) => m.clone(),
            other => format!("stage failed ({other:?})"),
        };
        if let Some(mut f) = self.file.take() {
            f.set_breakage(&self.sim.breakage);
            if let Some(b) = before {
                f.write_snapshot(&snapshot(b, self.next_index, self.want.0, self.want.1))?;
            }
            f.write_main(&rows(&self.sim), Status::Failed, &msg, "failed")?;
            let h5 = f.consolidate()?;
            export_paraview(&h5)?;
        }
        if let Some(ck) = &self.ckpt {
            remove_if_exists(ck)?;
        }
        let outcome = Outcome::Failed(msg);
        let last = self.sim.series.last().cloned();
        self.progress.finish(self.name, &outcome, last.as_ref());
        Ok(SimResult {
            name: self.name.into(),
            outcome,
            last,
        })
    }

    /// The end of a finished run: the file consolidated, its ParaView file written, the
    /// checkpoint removed.
    fn finish(self) -> Result<SimResult, Error> {
        if let Some(f) = self.file {
            let h5 = f.consolidate()?;
            export_paraview(&h5)?;
        }
        if let Some(ck) = &self.ckpt {
            remove_if_exists(ck)?;
        }
        let reason = self
            .sim
            .stop
            .as_ref()
            .map(|s| s.name())
            .unwrap_or("")
            .to_string();
        let outcome = Outcome::Done(reason);
        let last = self.sim.series.last().cloned();
        self.progress.finish(self.name, &outcome, last.as_ref());
        Ok(SimResult {
            name: self.name.into(),
            outcome,
            last,
        })
    }
}

/// Number of threads for `requested` (0 = all cores).
pub fn thread_count(requested: usize) -> usize {
    if requested > 0 {
        requested
    } else {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    }
}

/// Runs a campaign into `opts.out`: checks the folder, writes `campaign.yaml` and
/// `manifest.json`, skips finished simulations, resumes interrupted ones from their
/// checkpoints and runs the others. With `opts.only`, does so for that one simulation,
/// without taking the folder lock: other processes may run the others at the same time.
/// Every simulation is run under its [`SimLock`]; one whose lock another process holds is
/// skipped (`Skipped("running in another process: host pid")`).
///
/// Threads: `T = opts.threads` (0 = all cores) are split over `W = min(T, simulations to
/// run)` workers, each with its own rayon pool of T / W threads (the first T mod W workers
/// get one more); a worker runs one simulation at a time, taking the next in expansion order.
/// Separate pools keep a simulation from being stalled by another one stolen into its
/// parallel loops; results do not depend on the thread count.
pub fn run_campaign(
    c: &Campaign,
    source_text: &str,
    opts: &RunOptions,
    progress: &dyn Progress,
) -> Result<RunSummary, Error> {
    let out = &opts.out;
    let n = c.simulations.len();
    if let Some(i) = opts.only {
        if i >= n {
            return Err(Error::input(format!(
                "simulation index {i}: the campaign {} has {n} simulations (0..={})",
                c.name,
                n.saturating_sub(1)
            )));
        }
        if opts.restart {
            return Err(Error::input(
                "--restart cannot be given with --sim: other processes may be running \
                 the campaign's other simulations in this folder",
            ));
        }
    }
    let old = check_folder(c, out, opts.restart, opts.extend)?;
    // With --extend, the stop limits the folder's simulations ran under.
    let stored_stop: Vec<_> = if opts.extend && old.is_some() {
        Campaign::load(&out.join(CAMPAIGN_COPY))
            .map(|(s, _)| s.simulations.iter().map(|x| x.scene.stop.clone()).collect())
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    fs::create_dir_all(out)
        .map_err(|e| Error::input(format!("{}: cannot create: {e}", out.display())))?;
    // A whole-campaign run holds the folder (one machine); a run of one simulation only
    // holds that simulation's lock, beside the others.
    let _lock = match opts.only {
        None => Some(FolderLock::acquire(out)?),
        Some(_) => None,
    };
    if opts.restart {
        let mut names: Vec<String> = c.simulations.iter().map(|s| s.name.clone()).collect();
        if let Some(m) = &old {
            names.extend(m.simulations.iter().map(|s| s.name.clone()));
        }
        for n in &names {
            if let Err(holder) = SimLock::try_acquire(out, n)? {
                return Err(Error::input(format!(
                    "--restart: simulation {n} is being run by another process ({holder}); \
                     stop it first"
                )));
            }
            remove_sim_files(out, n)?;
        }
        remove_if_exists(&out.join(MANIFEST))?;
    }
    write_manifest(out, c, source_text)?;

    let selected: Vec<usize> = match opts.only {
        Some(i) => vec![i],
        None => (0..n).collect(),
    };
    let results: Mutex<Vec<Option<SimResult>>> = Mutex::new(vec![None; n]);
    let mut locks: Vec<Option<SimLock>> = (0..n).map(|_| None).collect();
    let mut todo = Vec::new();
    let mut skipped = Vec::new();
    for &i in &selected {
        let s = &c.simulations[i];
        let lock = match SimLock::try_acquire(out, &s.name)? {
            Ok(l) => l,
            Err(holder) => {
                skipped.push((
                    i,
                    Outcome::Skipped(format!("running in another process: {holder}")),
                ));
                continue;
            }
        };
        match finished_outcome(out, &s.name)? {
            Some((Outcome::Skipped(m), _))
                if stored_stop.get(i).is_some_and(|x| *x != s.scene.stop) =>
            {
                skipped.push((
                    i,
                    Outcome::Skipped(format!(
                        "{m}; finished under the earlier stop limits, not continued: a finished \
                         simulation keeps no checkpoint"
                    )),
                ))
            }
            Some((o, _)) => skipped.push((i, o)),
            None => {
                todo.push(i);
                locks[i] = Some(lock);
            }
        }
    }
    let locks = Mutex::new(locks);
    progress.begin(selected.len(), skipped.len());
    for (i, o) in skipped {
        let name = &c.simulations[i].name;
        progress.finish(name, &o, None);
        results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(SimResult {
            name: name.clone(),
            outcome: o,
            last: None,
        });
    }
    let threads = thread_count(opts.threads);
    let workers = threads.min(todo.len());
    let next = AtomicUsize::new(0);
    let mut pool_error = None;
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let per = threads / workers + usize::from(w < threads % workers);
                let (todo, next, results, locks) = (&todo, &next, &results, &locks);
                scope.spawn(move || -> Result<(), Error> {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(per)
                        .thread_name(move |k| format!("dembreak-w{w}-{k}"))
                        .build()
                        .map_err(|e| Error::input(e.to_string()))?;
                    loop {
                        let k = next.fetch_add(1, Ordering::SeqCst);
                        let Some(&i) = todo.get(k) else {
                            return Ok(());
                        };
                        let s = &c.simulations[i];
                        let r =
                            pool.install(|| run_simulation(&s.name, &s.scene, Some(out), progress));
                        results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                        drop(locks.lock().unwrap_or_else(|e| e.into_inner())[i].take());
                    }
                })
            })
            .collect();
        for h in handles {
            match h.join() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => pool_error = Some(e),
                Err(_) => pool_error = Some(Error::failed("a worker thread panicked")),
            }
        }
    });
    progress.end();
    if let Some(e) = pool_error {
        return Err(e);
    }
    let mut results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    let results = selected
        .iter()
        .map(|&i| (i, results[i].take()))
        .map(|(i, r)| {
            r.unwrap_or_else(|| SimResult {
                name: c.simulations[i].name.clone(),
                outcome: Outcome::Error("not run".into()),
                last: None,
            })
        })
        .collect();
    Ok(RunSummary {
        out: out.clone(),
        results,
    })
}
