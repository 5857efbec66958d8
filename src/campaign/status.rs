//! The state of every simulation of a campaign folder, read from its files without changing
//! them (`dembreak status DIR`).

use super::lock::sim_lock_holder;
use super::manifest::Manifest;
use super::runner::sim_paths;
use crate::error::Error;
use crate::io::{self, Status};
use crate::oedometer::Simulation;
use std::fmt;
use std::path::Path;

/// Where a simulation stands.
#[derive(Clone, Debug, PartialEq)]
pub enum SimState {
    /// Finished; why it stopped (max_stress, max_particles, ...).
    Done(String),
    /// Failed; the message.
    Failed(String),
    /// Being run by a live dembreak process (one holds its lock, `.locks/<name>.lock`).
    Running,
    /// Started but not running now: killed or stopped. `checkpoint` tells whether it resumes
    /// from a checkpoint (false: it restarts from the beginning).
    Interrupted {
        /// A checkpoint exists.
        checkpoint: bool,
    },
    /// Not started.
    Pending,
}

impl SimState {
    /// One word: done, failed, running, interrupted, pending.
    pub fn word(&self) -> &'static str {
        match self {
            SimState::Done(_) => "done",
            SimState::Failed(_) => "failed",
            SimState::Running => "running",
            SimState::Interrupted { .. } => "interrupted",
            SimState::Pending => "pending",
        }
    }
}

/// A stage caught between two of its breakage rounds by the simulation's last (mid-stage)
/// checkpoint: what a resume starts from, ahead of the recorded stages.
#[derive(Clone, Debug, PartialEq)]
pub struct StageInProgress {
    /// Target vertical stress of the stage, Pa.
    pub target: f64,
    /// Breakage rounds (equilibrium, breakage, separation) done in the stage.
    pub rounds: u64,
    /// Breakages in the stage so far.
    pub broken: u64,
    /// Particles now.
    pub n_particles: usize,
    /// Time step now, s.
    pub dt: f64,
    /// Wall-clock seconds of computation behind the checkpoint, s.
    pub wall_s: f64,
}

/// The status of one simulation of a campaign folder.
#[derive(Clone, Debug, PartialEq)]
pub struct SimStatus {
    /// Simulation name.
    pub name: String,
    /// Its state.
    pub state: SimState,
    /// Recorded stages.
    pub stages: usize,
    /// Last recorded vertical stress, Pa.
    pub sigma_v: Option<f64>,
    /// Largest target stress, Pa.
    pub max_stress: f64,
    /// Last recorded particle count.
    pub n_particles: Option<u64>,
    /// Wall-clock time spent so far, s.
    pub wall_s: Option<f64>,
    /// The stage in progress in the checkpoint of an unfinished simulation, if its last
    /// checkpoint was written inside a stage.
    pub in_stage: Option<StageInProgress>,
    /// Why the checkpoint of an unfinished simulation could not be read, if it could not.
    pub checkpoint_error: Option<String>,
    /// The process running it (`host pid`, from its lock), while one is.
    pub holder: Option<String>,
}

impl fmt::Display for SimStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let stress = match self.sigma_v {
            Some(s) => format!("{:8.3}", s / 1e6),
            None => format!("{:>8}", "-"),
        };
        let n = self
            .n_particles
            .map(|n| n.to_string())
            .unwrap_or_else(|| "-".into());
        let wall = self
            .wall_s
            .map(|w| format!("{w:.1} s"))
            .unwrap_or_else(|| "-".into());
        let detail = match &self.state {
            SimState::Done(r) => format!(" ({r})"),
            SimState::Failed(m) => format!(": {m}"),
            SimState::Interrupted { checkpoint: true } => " (resumes from its checkpoint)".into(),
            SimState::Interrupted { checkpoint: false } => {
                " (no checkpoint: restarts from the beginning)".into()
            }
            SimState::Running => match &self.holder {
                Some(h) => format!(" (by {h})"),
                None => String::new(),
            },
            _ => String::new(),
        };
        write!(
            f,
            "{:<28} {:<11} sigma_v {stress} / {:.3} MPa  stages {:4}  N {n:>7}  wall {wall:>10}{detail}",
            self.name,
            self.state.word(),
            self.max_stress / 1e6,
            self.stages,
        )?;
        if let Some(p) = &self.in_stage {
            write!(
                f,
                "; checkpoint inside stage {}: target {:.3} MPa, {} breakage rounds, +{} broken, \
                 N {}, dt {:.3e} s, wall {:.1} s",
                self.stages + 1,
                p.target / 1e6,
                p.rounds,
                p.broken,
                p.n_particles,
                p.dt,
                p.wall_s
            )?;
        }
        if let Some(e) = &self.checkpoint_error {
            write!(f, "; checkpoint unreadable: {e}")?;
        }
        Ok(())
    }
}

/// The status of every simulation listed in `<dir>/manifest.json`.
pub fn campaign_status(dir: &Path) -> Result<Vec<SimStatus>, Error> {
    let m = Manifest::read(dir)?;
    let mut out = Vec::new();
    for s in &m.simulations {
        let (h5, ck) = sim_paths(dir, &s.name);
        let mut st = SimStatus {
            name: s.name.clone(),
            state: SimState::Pending,
            stages: 0,
            sigma_v: None,
            max_stress: s.max_stress,
            n_particles: None,
            wall_s: None,
            in_stage: None,
            checkpoint_error: None,
            holder: sim_lock_holder(dir, &s.name),
        };
        // A held lock marks a started simulation as running; one not started yet (no file)
        // stays pending, also when a process has queued it (holds its lock).
        let running = st.holder.is_some();
        if h5.exists() {
            let header = io::read_header(&h5)?;
            let series = io::read_series(&h5)?;
            st.stages = series.len();
            if let Some(r) = series.last() {
                st.sigma_v = Some(r.sigma_v);
                st.n_particles = Some(r.n_particles);
                st.wall_s = Some(r.wall_s);
            }
            st.state = match header.status {
                Status::Done => SimState::Done(header.stop_reason),
                Status::Failed => SimState::Failed(header.status_message),
                Status::Running | Status::Interrupted if running => SimState::Running,
                Status::Running | Status::Interrupted => SimState::Interrupted {
                    checkpoint: ck.exists(),
                },
            };
            let unfinished = matches!(st.state, SimState::Running | SimState::Interrupted { .. });
            if unfinished && ck.exists() {
                match checkpoint_stage(&ck) {
                    Ok(p) => st.in_stage = p,
                    Err(e) => st.checkpoint_error = Some(e.to_string()),
                }
            }
        }
        out.push(st);
    }
    Ok(out)
}

/// The stage in progress saved in the checkpoint file `ck`, if it was written inside a stage
/// (None: written between two stages). Reads the file only.
pub fn checkpoint_stage(ck: &Path) -> Result<Option<StageInProgress>, Error> {
    let sim = Simulation::load_checkpoint(ck)?;
    Ok(sim.stage.as_ref().map(|p| StageInProgress {
        target: sim.target,
        rounds: p.rounds,
        broken: sim.n_broken.saturating_sub(p.broken_before),
        n_particles: sim.world.particles.len(),
        dt: sim.world.dt,
        wall_s: sim.wall_s,
    }))
}
