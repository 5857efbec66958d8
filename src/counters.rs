//! Wall-clock timing of each pipeline stage, in the manner of a physics engine's
//! performance counters. Counting is cheap (two `Instant::now()` per stage per step)
//! and can be switched off entirely.
//!
//! Two levels: the stages of one step ([`Counters::integrate`], `neighbour_rebuild`,
//! `pair_forces`, `gather`), and the phases of a loading stage of the oedometer procedure
//! (`equilibrate`, `separation`, `breakage_check`, `fragmentation`, `output`), which contain
//! the steps they run: a rebuild during a separation phase counts in both
//! `neighbour_rebuild` and `separation`. The phase timers are disjoint from each other.

use std::time::{Duration, Instant};

/// Accumulated time of one pipeline stage.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timer {
    /// Total time spent in the stage.
    pub total: Duration,
    /// Number of times the stage ran.
    pub calls: u64,
}

impl Timer {
    /// Seconds spent in the stage.
    pub fn seconds(&self) -> f64 {
        self.total.as_secs_f64()
    }
}

/// Timers of the stages of [`crate::pipeline::World::step`].
#[derive(Clone, Debug, Default)]
pub struct Counters {
    /// When false, no timing is done (the `Instant::now()` calls are skipped).
    pub enabled: bool,
    /// First half kick and drift of the velocity-Verlet integrator.
    pub integrate: Timer,
    /// Neighbour-list rebuilds (hierarchical grid search and contact-history transfer).
    pub neighbour_rebuild: Timer,
    /// Pair (sphere–sphere) Hertz–Mindlin forces, added to both particles of each pair.
    pub pair_forces: Timer,
    /// Per-particle pass after the pair forces: wall contacts, body forces, damping and the
    /// second half kick (the pair forces are added to the particles by the pair pass).
    pub gather: Timer,
    /// Servo steps to equilibrium, with their equilibrium checks (oedometer stages).
    pub equilibrate: Timer,
    /// Separation steps after a breakage (`breakage.separation_steps`, oedometer stages).
    pub separation: Timer,
    /// Breakage checks: particle stress tensors, principal stresses, criterion against
    /// strength.
    pub breakage_check: Timer,
    /// Replacement of the broken grains by their fragments (strengths, sibling releases,
    /// the new particle set).
    pub fragmentation: Timer,
    /// Output of a stage (snapshots, records, checkpoints), timed by whoever writes it.
    pub output: Timer,
    /// Number of neighbour-list rebuilds.
    pub rebuilds: u64,
    /// Number of steps.
    pub steps: u64,
    /// Sum over the steps of the number of particles stepped (particle-steps).
    pub particle_steps: u64,
}

impl Counters {
    /// Runs `f`, adding its duration to the timer chosen by `pick` when enabled.
    #[inline]
    pub fn time<R>(&mut self, pick: fn(&mut Counters) -> &mut Timer, f: impl FnOnce() -> R) -> R {
        if self.enabled {
            let t0 = Instant::now();
            let r = f();
            let t = pick(self);
            t.total += t0.elapsed();
            t.calls += 1;
            r
        } else {
            f()
        }
    }

    /// The current instant when timing is enabled (to pass to [`Counters::add_since`]).
    #[inline]
    pub fn start(&self) -> Option<Instant> {
        self.enabled.then(Instant::now)
    }

    /// Adds the time since `t0` (from [`Counters::start`]; nothing when `None`) to the timer
    /// chosen by `pick`.
    #[inline]
    pub fn add_since(&mut self, t0: Option<Instant>, pick: fn(&mut Counters) -> &mut Timer) {
        if let Some(t0) = t0 {
            let t = pick(self);
            t.total += t0.elapsed();
            t.calls += 1;
        }
    }

    /// A one-line human summary of the stage times.
    pub fn summary(&self) -> String {
        format!(
            "steps {} rebuilds {} | integrate {:.3}s neighbours {:.3}s pairs {:.3}s gather {:.3}s",
            self.steps,
            self.rebuilds,
            self.integrate.seconds(),
            self.neighbour_rebuild.seconds(),
            self.pair_forces.seconds(),
            self.gather.seconds()
        )
    }
}
