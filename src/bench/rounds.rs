//! Repeated rounds of the benchmark scenes in alternating order: medians, spreads and the
//! scaling, size-range and thread speed-up tables.

use super::*;

/// Median, extremes and count of repeated measurements.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// Number of values.
    pub rounds: usize,
    /// Median (mean of the two middle values for an even count).
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (NaN fields if empty).
    pub fn of(values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => v[n / 2],
            _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
        };
        Self {
            rounds: n,
            median,
            min: v.first().copied().unwrap_or(f64::NAN),
            max: v.last().copied().unwrap_or(f64::NAN),
        }
    }

    /// (max - min) / median, the relative spread.
    pub fn relative(&self) -> f64 {
        (self.max - self.min) / self.median
    }
}

/// The repeated runs of one scene at one thread count, with the spreads of their figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Series {
    /// Scene key.
    pub scene: String,
    /// Threads of the pool.
    pub threads: usize,
    /// Particles N.
    pub particles: usize,
    /// d_max / d_min.
    pub size_ratio: f64,
    /// Mean contacts per particle (2 pairs + walls) / N, median over the rounds.
    pub mean_contacts: f64,
    /// Contacts (each once) per particle, median over the rounds: contacts_per_s /
    /// particle_steps_per_s.
    pub contacts_per_particle_once: f64,
    /// Listed (Verlet) pairs per particle, median over the rounds.
    pub listed_pairs_per_particle: f64,
    /// Particle-steps per wall second.
    pub particle_steps_per_s: Spread,
    /// Contact-steps per wall second.
    pub contacts_per_s: Spread,
    /// Wall ns per particle-step.
    pub ns_per_particle_step: Spread,
    /// Wall ns per contact-step.
    pub ns_per_contact_step: Spread,
    /// Wall ns per listed-pair-step.
    pub ns_per_listed_pair_step: Spread,
    /// CPU ns (all threads) per particle-step (NaN without cpu times).
    pub cpu_ns_per_particle_step: Spread,
    /// CPU ns per contact-step (NaN without cpu times).
    pub cpu_ns_per_contact_step: Spread,
    /// Share of its cores the run got, cpu_s / (threads × wall_s) (NaN without cpu times).
    pub cpu_share: Spread,
    /// The single runs, in round order.
    pub runs: Vec<BenchResult>,
}

impl Series {
    /// The series of `runs` (one scene, one thread count; at least one run).
    pub fn of(runs: Vec<BenchResult>) -> Self {
        let f =
            |g: &dyn Fn(&BenchResult) -> f64| Spread::of(&runs.iter().map(g).collect::<Vec<_>>());
        let r0 = &runs[0];
        Self {
            scene: r0.scene.clone(),
            threads: r0.threads,
            particles: r0.particles,
            size_ratio: r0.size_ratio,
            mean_contacts: f(&|r| r.mean_contacts).median,
            contacts_per_particle_once: f(&|r| r.contacts_per_s / r.particle_steps_per_s).median,
            listed_pairs_per_particle: f(&|r| r.listed_pairs / r.particles as f64).median,
            particle_steps_per_s: f(&|r| r.particle_steps_per_s),
            contacts_per_s: f(&|r| r.contacts_per_s),
            ns_per_particle_step: f(&|r| r.ns_per_particle_step()),
            ns_per_contact_step: f(&|r| r.ns_per_contact_step()),
            ns_per_listed_pair_step: f(&|r| r.ns_per_listed_pair_step()),
            cpu_ns_per_particle_step: f(&|r| r.cpu_ns_per_particle_step()),
            cpu_ns_per_contact_step: f(&|r| r.cpu_ns_per_contact_step()),
            cpu_share: f(&|r| {
                r.cpu_s
                    .map_or(f64::NAN, |c| c / (r.wall_s * r.threads as f64))
            }),
            runs,
        }
    }
}

/// Runs `rounds` rounds of timed runs: each scene is built and warmed up once (untimed, on
/// the largest thread count), then every round times a fresh clone of each warmed world at
/// each thread count, the order of the (scene, threads) runs reversed on odd rounds so that
/// slow phases of a shared machine fall on every run alike. `on_result` sees each run.
pub fn run_rounds(
    opts: &BenchOptions,
    rounds: usize,
    mut on_result: impl FnMut(usize, &BenchResult),
) -> Result<Vec<Series>, Error> {
    let max_t = opts.threads.iter().copied().max().unwrap_or(1).max(1);
    let mut warmed = Vec::new();
    for &scene in &opts.scenes {
        let mut world = scene.build()?;
        let warm = opts.warmup.unwrap_or(scene.warmup_steps());
        warm_up(&mut world, max_t, warm)?;
        warmed.push((scene, world, warm));
    }
    let mut jobs = Vec::new();
    for k in 0..warmed.len() {
        for &t in &opts.threads {
            jobs.push((k, t.max(1)));
        }
    }
    let mut runs: Vec<Vec<BenchResult>> = vec![Vec::new(); jobs.len()];
    for round in 0..rounds.max(1) {
        let order: Vec<usize> = if round % 2 == 0 {
            (0..jobs.len()).collect()
        } else {
            (0..jobs.len()).rev().collect()
        };
        for j in order {
            let (k, t) = jobs[j];
            let (scene, world, warm) = &warmed[k];
            let steps = opts.steps.unwrap_or(scene.timed_steps());
            let mut w = world.clone();
            let r = time_scene(*scene, &mut w, t, steps, *warm, scene.chunks())?;
            on_result(round, &r);
            runs[j].push(r);
        }
    }
    Ok(runs.into_iter().map(Series::of).collect())
}
