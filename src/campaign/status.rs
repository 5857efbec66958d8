//! The state of every simulation of a campaign folder, read from its files without changing
//! them (`dembreak status DIR`).

use super::runner::{lock_holder, sim_paths, Manifest};
use crate::io::{self, Status};
use std::fmt;
use std::path::Path;

/// Where a simulation stands.
#[derive(Clone, Debug, PartialEq)]
pub enum SimState {
    /// Finished; why it stopped (max_stress, max_particles, ...).
    Done(String),
    /// Failed; the message.
    Failed(String),
    /// Being run by a live dembreak process.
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
            _ => String::new(),
        };
        write!(
            f,
            "{:<28} {:<11} sigma_v {stress} / {:.3} MPa  stages {:4}  N {n:>7}  wall {wall:>10}{detail}",
            self.name,
            self.state.word(),
            self.max_stress / 1e6,
            self.stages,
        )
    }
}

/// The status of every simulation listed in `<dir>/manifest.json`.
pub fn campaign_status(dir: &Path) -> Result<Vec<SimStatus>, String> {
    let m = Manifest::read(dir)?;
    let running = lock_holder(dir).is_some();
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
        };
        if h5.exists() {
            let header = io::read_header(&h5).map_err(|e| e.to_string())?;
            let series = io::read_series(&h5).map_err(|e| e.to_string())?;
            st.stages = series.len();
            if let Some(r) = series.last() {
                st.sigma_v = Some(r.sigma_v);
                st.n_particles = Some(r.n_particles);
                st.wall_s = Some(r.wall_s);
            }
            st.state = match header.status {
                Status::Done => SimState::Done(header.stop_reason),
                Status::Failed => SimState::Failed(header.status_message),
                Status::Running if running => SimState::Running,
                Status::Running | Status::Interrupted => SimState::Interrupted {
                    checkpoint: ck.exists(),
                },
            };
        }
        out.push(st);
    }
    Ok(out)
}
