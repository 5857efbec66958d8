//! Progress reporting of running simulations: terminal progress bars (indicatif), plain log
//! lines (one per event, flushed; for logs and pipes), or nothing.

use crate::oedometer::{Simulation, StageRecord, StopReason};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::collections::HashMap;
use std::io::Write;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How a simulation's run ended, as reported to a [`Progress`].
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Finished; the stop reason name (max_stress, max_particles, ...).
    Done(String),
    /// Failed; the message.
    Failed(String),
    /// Stopped by an output or checkpoint error (resumable); the message.
    Error(String),
    /// Already finished before this run (done or failed); skipped.
    Skipped(String),
}

/// Receives the events of running simulations, from any thread.
pub trait Progress: Send + Sync {
    /// The campaign starts: `total` simulations, of which `skipped` are already finished.
    fn begin(&self, _total: usize, _skipped: usize) {}
    /// A simulation starts: fresh (preparing the sample) or resumed from a checkpoint.
    fn start(&self, _name: &str, _max_stress: f64, _resumed: Option<&Simulation>) {}
    /// The sample of a fresh simulation is prepared.
    fn prepared(&self, _name: &str, _sim: &Simulation) {}
    /// A stage was recorded.
    fn stage(&self, _name: &str, _record: &StageRecord, _sim: &Simulation) {}
    /// A checkpoint was saved inside a stage (between two breakage rounds); `sim.stage`
    /// holds the stage's progress.
    fn checkpoint(&self, _name: &str, _sim: &Simulation) {}
    /// A simulation ended (or was skipped).
    fn finish(&self, _name: &str, _outcome: &Outcome, _last: Option<&StageRecord>) {}
    /// The campaign ended.
    fn end(&self) {}
}

/// No reporting.
pub struct NoProgress;

impl Progress for NoProgress {}

/// One plain line per event on standard output, each prefixed by the elapsed wall time and
/// flushed at once.
pub struct LogProgress {
    t0: Instant,
    out: Mutex<std::io::Stdout>,
}

impl Default for LogProgress {
    fn default() -> Self {
        Self {
            t0: Instant::now(),
            out: Mutex::new(std::io::stdout()),
        }
    }
}

/// The fixed part of a stage line: stage number, stresses (MPa), void ratio, particles,
/// breakages and time step.
pub fn stage_line(r: &StageRecord, stage: usize) -> String {
    format!(
        "stage {stage:4}  target {:8.3} MPa  sigma_v {:8.3} MPa  e {:.4}  N {:6}  broken {:6} (+{})  dt {:.3e} s",
        r.target / 1e6,
        r.sigma_v / 1e6,
        r.void_ratio,
        r.n_particles,
        r.n_broken,
        r.stage_broken,
        r.dt
    )
}

/// The state of a stage in progress at a mid-stage checkpoint: target, rounds and breakages
/// so far, particles and time step.
pub fn mid_stage_line(sim: &Simulation) -> String {
    let (rounds, broken) = sim
        .stage
        .as_ref()
        .map(|p| (p.rounds, sim.n_broken - p.broken_before))
        .unwrap_or((0, 0));
    format!(
        "stage {:4}  target {:8.3} MPa  in progress: {rounds} breakage rounds, +{broken} broken, N {}, dt {:.3e} s, wall {:.1} s (checkpoint saved)",
        sim.series.len() + 1,
        sim.target / 1e6,
        sim.world.particles.len(),
        sim.world.dt,
        sim.wall_s
    )
}

impl LogProgress {
    fn line(&self, name: &str, text: &str) {
        let mut out = self.out.lock().unwrap_or_else(|e| e.into_inner());
        let _ = writeln!(
            out,
            "[{:9.1} s] {name}: {text}",
            self.t0.elapsed().as_secs_f64()
        );
        let _ = out.flush();
    }
}

fn outcome_text(o: &Outcome, last: Option<&StageRecord>) -> String {
    let tail = last
        .map(|r| {
            format!(
                ": sigma_v {:.3} MPa, N {}, broken {}, wall {:.1} s",
                r.sigma_v / 1e6,
                r.n_particles,
                r.n_broken,
                r.wall_s
            )
        })
        .unwrap_or_default();
    match o {
        Outcome::Done(reason) if reason == StopReason::WallClock.name() => format!(
            "stopped by the wall-clock guard (stop.wall_clock_s): where it ended depends on the \
             machine's speed, not comparable with other runs{tail}"
        ),
        Outcome::Done(reason) => format!("done ({reason}){tail}"),
        Outcome::Failed(m) => format!("FAILED: {m}{tail}"),
        Outcome::Error(m) => format!("ERROR (resumable): {m}"),
        Outcome::Skipped(s) => format!("skipped (already {s})"),
    }
}

impl Progress for LogProgress {
    fn begin(&self, total: usize, skipped: usize) {
        self.line(
            "campaign",
            &format!("{total} simulations, {skipped} already finished"),
        );
    }

    fn start(&self, name: &str, max_stress: f64, resumed: Option<&Simulation>) {
        match resumed {
            Some(s) => self.line(
                name,
                &format!(
                    "resumed from checkpoint at target {:.3} MPa ({} stages{}, N {}), up to {:.3} MPa",
                    s.target / 1e6,
                    s.series.len(),
                    s.stage
                        .as_ref()
                        .map(|p| format!(", next one in progress after {} breakage rounds", p.rounds))
                        .unwrap_or_default(),
                    s.world.particles.len(),
                    max_stress / 1e6
                ),
            ),
            None => self.line(
                name,
                &format!("preparing the sample (loading to {:.3} MPa)", max_stress / 1e6),
            ),
        }
    }

    fn prepared(&self, name: &str, sim: &Simulation) {
        self.line(
            name,
            &format!(
                "prepared: N {}, e {:.4}, sigma_v {:.3} MPa, mean coordination {:.2}, {} steps, {:.1} s",
                sim.world.particles.len(),
                sim.prep.void_ratio,
                sim.prep.sigma_v / 1e6,
                sim.prep.mean_coordination,
                sim.prep.steps,
                sim.wall_s
            ),
        );
    }

    fn stage(&self, name: &str, r: &StageRecord, sim: &Simulation) {
        self.line(name, &stage_line(r, sim.series.len()));
    }

    fn checkpoint(&self, name: &str, sim: &Simulation) {
        self.line(name, &mid_stage_line(sim));
    }

    fn finish(&self, name: &str, o: &Outcome, last: Option<&StageRecord>) {
        self.line(name, &outcome_text(o, last));
    }
}

/// Terminal progress bars: one per running simulation (stress reached / largest stress, in
/// kPa, with particles, breakages and time step) and an overall bar over the summed stress of
/// all simulations, with the estimated time left.
pub struct BarProgress {
    multi: MultiProgress,
    overall: ProgressBar,
    bars: Mutex<HashMap<String, (ProgressBar, u64)>>,
    lens: HashMap<String, u64>,
}

/// Stress in the integer units of the bars, kPa.
fn kpa(x: f64) -> u64 {
    (x / 1e3).max(0.0).round() as u64
}

impl BarProgress {
    /// Bars for a campaign of simulations given as (name, largest target stress in Pa).
    pub fn new(sims: &[(String, f64)]) -> Self {
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stdout());
        let lens: HashMap<String, u64> = sims
            .iter()
            .map(|(n, s)| (n.clone(), kpa(*s).max(1)))
            .collect();
        let total: u64 = lens.values().sum();
        let overall = multi.add(ProgressBar::new(total.max(1)));
        overall.set_style(
            ProgressStyle::with_template(
                "{prefix:>20} [{bar:40.green/white}] {percent:>3}% {elapsed_precise} ETA {eta_precise} {msg}",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        overall.set_prefix("campaign");
        overall.enable_steady_tick(Duration::from_millis(500));
        Self {
            multi,
            overall,
            bars: Mutex::new(HashMap::new()),
            lens,
        }
    }

    fn bar_style() -> ProgressStyle {
        ProgressStyle::with_template(
            "{prefix:>20} [{bar:30.cyan/blue}] {pos:>6}/{len:6} kPa {elapsed:>6} {msg}",
        )
        .expect("template")
        .progress_chars("=> ")
    }
}

impl Progress for BarProgress {
    fn begin(&self, total: usize, skipped: usize) {
        self.overall
            .set_message(format!("{total} simulations, {skipped} finished before"));
    }

    fn start(&self, name: &str, max_stress: f64, resumed: Option<&Simulation>) {
        let len = kpa(max_stress).max(1);
        let bar = self
            .multi
            .insert_before(&self.overall, ProgressBar::new(len));
        bar.set_style(Self::bar_style());
        bar.set_prefix(name.to_string());
        bar.enable_steady_tick(Duration::from_millis(500));
        let pos = resumed.map(|s| kpa(s.target).min(len)).unwrap_or(0);
        bar.set_position(pos);
        self.overall.inc(pos);
        bar.set_message(match resumed {
            Some(s) => format!("resumed, N {}", s.world.particles.len()),
            None => "preparing".to_string(),
        });
        self.bars
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(name.to_string(), (bar, len));
    }

    fn prepared(&self, name: &str, sim: &Simulation) {
        if let Some((bar, _)) = self
            .bars
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(name)
        {
            bar.set_message(format!("prepared, N {}", sim.world.particles.len()));
        }
    }

    fn stage(&self, name: &str, r: &StageRecord, _sim: &Simulation) {
        if let Some((bar, len)) = self
            .bars
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(name)
        {
            let pos = kpa(r.target).min(*len);
            self.overall.inc(pos.saturating_sub(bar.position()));
            bar.set_position(pos);
            bar.set_message(format!(
                "N {} broken {} dt {:.2e} s",
                r.n_particles, r.n_broken, r.dt
            ));
        }
    }

    fn checkpoint(&self, name: &str, sim: &Simulation) {
        if let Some((bar, _)) = self
            .bars
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(name)
        {
            let rounds = sim.stage.as_ref().map(|p| p.rounds).unwrap_or(0);
            bar.set_message(format!(
                "N {} broken {} dt {:.2e} s, stage in progress ({rounds} rounds)",
                sim.world.particles.len(),
                sim.n_broken,
                sim.world.dt
            ));
        }
    }

    fn finish(&self, name: &str, o: &Outcome, last: Option<&StageRecord>) {
        let entry = self
            .bars
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(name);
        match entry {
            Some((bar, len)) => {
                self.overall.inc(len.saturating_sub(bar.position()));
                bar.finish_and_clear();
                self.multi.remove(&bar);
            }
            None => {
                // Skipped: counts as complete.
                self.overall.inc(self.lens.get(name).copied().unwrap_or(0));
            }
        }
        let _ = self
            .multi
            .println(format!("{name}: {}", outcome_text(o, last)));
    }

    fn end(&self) {
        self.overall.finish();
    }
}
