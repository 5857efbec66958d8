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

pub(super) fn pct(s: &Spread) -> String {
    format!("{:.0}", 100.0 * s.relative())
}

/// The summary table of [`run_rounds`]: per scene × threads the medians over the rounds and
/// the relative spread (max - min) / median of the time per particle-step.
pub fn series_table(series: &[Series]) -> String {
    let mut out = format!(
        "{:<7} {:>7} {:>6} {:>4} {:>6} {:>9} {:>9} {:>11} {:>11} {:>9} {:>9} {:>9} {:>7} {:>5} {:>9} {:>8}\n",
        "scene",
        "N",
        "dmax/d",
        "thr",
        "rounds",
        "cont/part",
        "pairs/p",
        "p-steps/s",
        "contacts/s",
        "ns/p-step",
        "ns/c-step",
        "ns/pair",
        "spread%",
        "cpu%",
        "cpu ns/p",
        "spread%"
    );
    for s in series {
        out.push_str(&format!(
            "{:<7} {:>7} {:>6.1} {:>4} {:>6} {:>9.2} {:>9.2} {:>11.3e} {:>11.3e} {:>9.1} {:>9.1} {:>9.1} {:>7} {:>5.0} {:>9.1} {:>8}\n",
            s.scene,
            s.particles,
            s.size_ratio,
            s.threads,
            s.ns_per_particle_step.rounds,
            s.mean_contacts,
            s.listed_pairs_per_particle,
            s.particle_steps_per_s.median,
            s.contacts_per_s.median,
            s.ns_per_particle_step.median,
            s.ns_per_contact_step.median,
            s.ns_per_listed_pair_step.median,
            pct(&s.ns_per_particle_step),
            100.0 * s.cpu_share.median,
            s.cpu_ns_per_particle_step.median,
            pct(&s.cpu_ns_per_particle_step)
        ));
    }
    out
}

/// Scaling with N over the lattice scenes of `series` at thread count `threads`: per N the
/// ns per particle-step and per contact-step, and their ratio to the smallest N (1 = linear
/// cost). Empty if fewer than two lattice scenes ran.
pub fn scaling_table(series: &[Series], threads: usize) -> String {
    let mut l: Vec<&Series> = series
        .iter()
        .filter(|s| s.scene.starts_with('n') && s.threads == threads)
        .collect();
    if l.len() < 2 {
        return String::new();
    }
    l.sort_by_key(|s| s.particles);
    let (p0, c0, q0) = (
        l[0].ns_per_particle_step.median,
        l[0].ns_per_contact_step.median,
        l[0].cpu_ns_per_particle_step.median,
    );
    let mut out = format!(
        "scaling with N ({threads} thread(s), medians; range = min..max over the rounds; rel = over the smallest N; cpu = CPU time)\n{:>8} {:>9} {:>11} {:>11} {:>9} {:>13} {:>9} {:>8} {:>8} {:>9} {:>9} {:>8}\n",
        "N", "cont/part", "p-steps/s", "contacts/s", "ns/p-step", "range", "ns/c-step", "rel p", "rel c", "cpu ns/p", "cpu ns/c", "rel cpu"
    );
    for s in l {
        let p = &s.ns_per_particle_step;
        out.push_str(&format!(
            "{:>8} {:>9.2} {:>11.3e} {:>11.3e} {:>9.1} {:>13} {:>9.1} {:>8.3} {:>8.3} {:>9.1} {:>9.1} {:>8.3}\n",
            s.particles,
            s.mean_contacts,
            s.particle_steps_per_s.median,
            s.contacts_per_s.median,
            p.median,
            format!("{:.1}..{:.1}", p.min, p.max),
            s.ns_per_contact_step.median,
            p.median / p0,
            s.ns_per_contact_step.median / c0,
            s.cpu_ns_per_particle_step.median,
            s.cpu_ns_per_contact_step.median,
            s.cpu_ns_per_particle_step.median / q0
        ));
    }
    out
}

/// Cost per contact against the size range, at thread count `threads`: per scene ns per
/// contact-step, per particle-step and per listed pair, with the ratio of the ns per
/// contact-step to that of the 1:1 reference (scene b if it ran, else the first monodisperse
/// scene). Empty without a monodisperse and a polydisperse scene.
pub fn size_range_table(series: &[Series], threads: usize) -> String {
    let s: Vec<&Series> = series.iter().filter(|s| s.threads == threads).collect();
    let mono = s
        .iter()
        .find(|s| s.scene == "b")
        .or_else(|| s.iter().find(|s| s.size_ratio < 1.0 + 1e-9));
    let (Some(mono), true) = (mono, s.iter().any(|s| s.size_ratio > 1.0 + 1e-9)) else {
        return String::new();
    };
    let (c0, q0) = (
        mono.ns_per_contact_step.median,
        mono.cpu_ns_per_contact_step.median,
    );
    let mut out = format!(
        "cost per contact against the size range ({threads} thread(s), medians; reference 1:1 = scene {}; cpu = CPU time)\n{:<7} {:>7} {:>6} {:>9} {:>9} {:>9} {:>13} {:>9} {:>9} {:>9} {:>9}\n",
        mono.scene, "scene", "N", "dmax/d", "cont/part", "ns/p-step", "ns/c-step", "range", "ns/pair", "c / 1:1", "cpu ns/c", "cpu / 1:1"
    );
    for x in s {
        let c = &x.ns_per_contact_step;
        out.push_str(&format!(
            "{:<7} {:>7} {:>6.1} {:>9.2} {:>9.1} {:>9.1} {:>13} {:>9.1} {:>9.3} {:>9.1} {:>9.3}\n",
            x.scene,
            x.particles,
            x.size_ratio,
            x.mean_contacts,
            x.ns_per_particle_step.median,
            c.median,
            format!("{:.1}..{:.1}", c.min, c.max),
            x.ns_per_listed_pair_step.median,
            c.median / c0,
            x.cpu_ns_per_contact_step.median,
            x.cpu_ns_per_contact_step.median / q0
        ));
    }
    out
}

/// Speed-up of each thread count over one thread, per scene: median wall time per step at 1
/// thread over that at t threads, and the range of the per-round ratios (round k at 1 thread
/// against round k at t threads). Empty if no scene ran at 1 and at more threads.
pub fn speedup_table(series: &[Series]) -> String {
    let mut out = String::new();
    for one in series.iter().filter(|s| s.threads == 1) {
        for many in series
            .iter()
            .filter(|s| s.scene == one.scene && s.threads > 1)
        {
            if out.is_empty() {
                out.push_str(&format!(
                    "speed-up over one thread (median wall time per step at 1 thread / at t threads; range of the per-round ratios; cpu% = share of its t cores the t-thread run got; per-cpu = CPU time per step at 1 thread / at t threads)\n{:<7} {:>7} {:>4} {:>11} {:>11} {:>8} {:>13} {:>11} {:>5} {:>8}\n",
                    "scene", "N", "thr", "p-steps/s 1", "p-steps/s t", "speed-up", "range", "efficiency", "cpu%", "per-cpu"
                ));
            }
            let per_round: Vec<f64> = one
                .runs
                .iter()
                .zip(&many.runs)
                .map(|(a, b)| b.particle_steps_per_s / a.particle_steps_per_s)
                .collect();
            let r = Spread::of(&per_round);
            let sp = many.particle_steps_per_s.median / one.particle_steps_per_s.median;
            out.push_str(&format!(
                "{:<7} {:>7} {:>4} {:>11.3e} {:>11.3e} {:>8.2} {:>13} {:>10.0}% {:>5.0} {:>8.3}\n",
                one.scene,
                one.particles,
                many.threads,
                one.particle_steps_per_s.median,
                many.particle_steps_per_s.median,
                sp,
                format!("{:.2}..{:.2}", r.min, r.max),
                100.0 * sp / many.threads as f64,
                100.0 * many.cpu_share.median,
                one.cpu_ns_per_particle_step.median / many.cpu_ns_per_particle_step.median
            ));
        }
    }
    out
}
