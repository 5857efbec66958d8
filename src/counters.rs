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

/// How the pair-force pass split the listed pairs between its parallel tasks, summed over
/// the splits it made (one per neighbour list, thread count or particle count; none while
/// the pass runs as one task). Counted whether or not timing is enabled.
///
/// With T tasks the pass evaluates the *cross* pairs (whose particles lie in different
/// segments of the particle array) first, in T equal runs, then each segment's *internal*
/// pairs. So `busiest_internal / (pairs - cross)` is the busiest segment's share of the
/// second phase (1/T when balanced).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PairSplit {
    /// Splits made.
    pub splits: u64,
    /// Tasks (segments) of the last split.
    pub tasks: u64,
    /// Listed pairs.
    pub pairs: u64,
    /// Cross pairs.
    pub cross: u64,
    /// Internal pairs of the segment with the most.
    pub busiest_internal: u64,
}

impl PairSplit {
    /// Adds the split `s` to these sums.
    pub fn add(&mut self, s: &PairSplit) {
        self.splits += s.splits;
        self.tasks = s.tasks;
        self.pairs += s.pairs;
        self.cross += s.cross;
        self.busiest_internal += s.busiest_internal;
    }

    /// Fraction of the listed pairs that were cross pairs (`None` before a split).
    pub fn cross_fraction(&self) -> Option<f64> {
        (self.pairs > 0).then(|| self.cross as f64 / self.pairs as f64)
    }

    /// The busiest segment's share of the internal pairs (`None` before a split or without
    /// internal pairs).
    pub fn busiest_share(&self) -> Option<f64> {
        let internal = self.pairs - self.cross;
        (internal > 0).then(|| self.busiest_internal as f64 / internal as f64)
    }
}

/// Busy time of the tasks of a parallel region, summed over the times it ran (timed only
/// when timing is enabled). Unlike wall seconds, their ratio does not depend on how fast the
/// machine happens to run: `sum / (tasks × slowest)` is the region's load balance (1 when
/// every task is as busy as the slowest), and the region's wall time less `slowest` is what
/// it spent waking, joining and waiting for threads.
#[derive(Clone, Copy, Debug, Default)]
pub struct TaskBusy {
    /// Times the region ran on several tasks.
    pub regions: u64,
    /// Tasks of the last run.
    pub tasks: u64,
    /// Sum over the runs of the slowest task's busy time.
    pub slowest: Duration,
    /// Sum over the runs of all tasks' busy times.
    pub sum: Duration,
}

impl TaskBusy {
    /// Adds one run of `tasks` tasks whose slowest was busy `slowest` and all `sum`.
    pub fn add(&mut self, tasks: usize, slowest: Duration, sum: Duration) {
        self.regions += 1;
        self.tasks = tasks as u64;
        self.slowest += slowest;
        self.sum += sum;
    }

    /// `sum / (tasks × slowest)`: 1 when balanced, 1/T when one task did everything
    /// (`None` before a run).
    pub fn balance(&self) -> Option<f64> {
        let d = self.tasks as f64 * self.slowest.as_secs_f64();
        (self.regions > 0 && d > 0.0).then(|| self.sum.as_secs_f64() / d)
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
    /// Of `pair_forces`: the first phase on several tasks, the cross pairs (evaluated
    /// apart, see [`PairSplit`]). The rest of `pair_forces` is the segments' phase.
    pub pair_cross: Timer,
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
    /// How the pair pass split its pairs between parallel tasks, summed over its splits.
    pub pair_split: PairSplit,
    /// Busy time of the pair pass's first-phase tasks (cross pairs), when split.
    pub cross_tasks: TaskBusy,
    /// Busy time of the pair pass's second-phase tasks (segments), when split.
    pub segment_tasks: TaskBusy,
    /// Number of steps.
    pub steps: u64,
    /// Sum over the steps of the number of particles stepped (particle-steps).
    pub particle_steps: u64,
    /// Steps at which the fines' impact guard bound some fine's inertia factor
    /// ([`crate::pipeline::World::set_fines_impact_guard`]).
    pub fines_bounded_steps: u64,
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
