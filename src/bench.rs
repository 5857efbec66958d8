//! Benchmarks (see `dembreak bench` and `docs/benchmark.md`): fixed oedometer scenes timed
//! over fixed numbers of steps, one rayon pool per thread count.
//!
//! For each scene the world is built and warmed up (untimed), then for each thread count t a
//! clone of the warmed world runs the timed steps inside
//! `rayon::ThreadPoolBuilder::new().num_threads(t)` via `pool.install(|| world.run(n))`.
//! The timed steps are split into a few equal chunks; only the `run` calls are timed, and the
//! contacts are counted between chunks (outside the timing). Reported:
//! - particle-steps per second = N × timed steps / wall seconds of the timed runs;
//! - contacts per second = mean contacts × timed steps / wall seconds, where a contact is a
//!   touching sphere pair or a sphere touching a wall, averaged over the chunk ends;
//! - mean contacts per particle = (2 × touching pairs + wall contacts) / N, same average;
//! - the platen stress at the end, Pa (a sanity check of the mechanics).
//!
//! The stage timers of [`crate::counters::Counters`] are collected in a separate, shorter,
//! untimed run on one thread ([`profile_scene`]).

use crate::counters::Counters;
use crate::pipeline::{StepError, World};
use crate::scenes;
use serde::Serialize;
use std::time::{Duration, Instant};

/// A benchmark scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scene {
    /// (a) The peers' oedometer of 857 monodisperse 2 mm spheres ([`scenes::peer_oedometer`]).
    Peer857,
    /// (b) The same oedometer scaled to 20 000 spheres.
    Peer20000,
    /// (c) About 20 000 polydisperse spheres, 2 mm to 0.125 mm (16:1), fractal counts D = 2.5
    /// ([`scenes::poly_oedometer`]).
    Poly16,
    /// (d) Scene c plus 10 000 finer grains down to 0.0625 mm (32:1)
    /// ([`scenes::poly32_oedometer`]).
    Poly32,
    /// (nN) A generated jittered simple-cubic box of N monodisperse 2 mm spheres
    /// ([`scenes::lattice_box`] of [`scenes::LatticeSpec::benchmark`]).
    Lattice(usize),
}

/// The scenes of the scaling benchmark: lattice boxes of 1e3, 1e4 and 1e5 spheres.
pub const SCALING_SCENES: [Scene; 3] = [
    Scene::Lattice(1_000),
    Scene::Lattice(10_000),
    Scene::Lattice(100_000),
];

/// The scenes of the size-range benchmark: 1:1 (b and the 1e4 lattice), 16:1 (c), 32:1 (d).
pub const SIZE_RANGE_SCENES: [Scene; 4] = [
    Scene::Peer20000,
    Scene::Lattice(10_000),
    Scene::Poly16,
    Scene::Poly32,
];

impl Scene {
    /// The stored scenes a, b, c (the default of `dembreak bench`).
    pub const ALL: [Scene; 3] = [Scene::Peer857, Scene::Peer20000, Scene::Poly16];

    /// Parses a comma-separated list of `a`, `b`, `c`, `d`, `nN` (a lattice box of N spheres,
    /// N an integer such as `n10000` or `n1e4`), `all` (a, b, c), `scaling` (n1e3, n1e4,
    /// n1e5) and `sizes` (b, n1e4, c, d). Duplicates are dropped.
    pub fn parse_list(s: &str) -> Result<Vec<Scene>, String> {
        let mut out = Vec::new();
        for t in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            match t {
                "a" => out.push(Scene::Peer857),
                "b" => out.push(Scene::Peer20000),
                "c" => out.push(Scene::Poly16),
                "d" => out.push(Scene::Poly32),
                "all" => out.extend_from_slice(&Scene::ALL),
                "scaling" => out.extend_from_slice(&SCALING_SCENES),
                "sizes" => out.extend_from_slice(&SIZE_RANGE_SCENES),
                _ => {
                    let n = t
                        .strip_prefix('n')
                        .and_then(|v| v.parse::<f64>().ok())
                        .filter(|v| v.fract() == 0.0 && *v >= 1.0 && *v <= 1e8)
                        .ok_or_else(|| {
                            format!(
                                "scene `{t}`: expected a, b, c, d, nN (e.g. n1e4), all, scaling or sizes"
                            )
                        })?;
                    out.push(Scene::Lattice(n as usize));
                }
            }
        }
        if out.is_empty() {
            return Err("no scene given: expected a, b, c, d, nN, all, scaling or sizes".into());
        }
        let mut seen = Vec::new();
        out.retain(|s| {
            let new = !seen.contains(s);
            seen.push(*s);
            new
        });
        Ok(out)
    }

    /// The key used in outputs (`a`, `b`, `c`, `d`, `n1000`, ...).
    pub fn key(self) -> String {
        match self {
            Scene::Peer857 => "a".into(),
            Scene::Peer20000 => "b".into(),
            Scene::Poly16 => "c".into(),
            Scene::Poly32 => "d".into(),
            Scene::Lattice(n) => format!("n{n}"),
        }
    }

    /// A short human description.
    pub fn description(self) -> String {
        match self {
            Scene::Peer857 => "peer oedometer, 857 x 2 mm".into(),
            Scene::Peer20000 => "peer oedometer, 20000 x 2 mm".into(),
            Scene::Poly16 => "polydisperse 2-0.125 mm, D = 2.5".into(),
            Scene::Poly32 => "polydisperse 2-0.0625 mm (c + 10000 fines)".into(),
            Scene::Lattice(n) => format!("jittered cubic lattice box, {n} x 2 mm"),
        }
    }

    /// Builds the scene at its starting state (static, stressed packing).
    pub fn build(self) -> Result<World, String> {
        match self {
            Scene::Peer857 => scenes::peer_oedometer(857),
            Scene::Peer20000 => scenes::peer_oedometer(20000),
            Scene::Poly16 => scenes::poly_oedometer(),
            Scene::Poly32 => scenes::poly32_oedometer(),
            Scene::Lattice(n) => scenes::lattice_box(&scenes::LatticeSpec::benchmark(n)?),
        }
    }

    /// Untimed warm-up steps before the timed phase (the peers' protocol for a and b; 1 000
    /// for a lattice box, over which its jitter relaxes).
    pub fn warmup_steps(self) -> u64 {
        match self {
            Scene::Peer857 | Scene::Peer20000 => 5_000,
            Scene::Poly16 | Scene::Poly32 => 2_000,
            Scene::Lattice(_) => 1_000,
        }
    }

    /// Timed steps (the peers' protocol for a and b; for a lattice box of N spheres
    /// 2e7 / N particle-steps, clamped to 200..50 000 steps).
    pub fn timed_steps(self) -> u64 {
        match self {
            Scene::Peer857 => 50_000,
            Scene::Peer20000 | Scene::Poly16 | Scene::Poly32 => 5_000,
            Scene::Lattice(n) => (2e7 / n.max(1) as f64).clamp(200.0, 50_000.0) as u64,
        }
    }

    /// Steps of the untimed stage-timer run.
    pub fn profile_steps(self) -> u64 {
        match self {
            Scene::Peer857 => 5_000,
            Scene::Peer20000 | Scene::Poly16 | Scene::Poly32 => 500,
            Scene::Lattice(n) => (2e6 / n.max(1) as f64).clamp(50.0, 5_000.0) as u64,
        }
    }

    /// Timed chunks (contacts are counted between them): 20 for scene a, 10 otherwise.
    pub fn chunks(self) -> u64 {
        if self == Scene::Peer857 {
            20
        } else {
            10
        }
    }
}

/// One timed run: a scene at one thread count.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchResult {
    /// Scene key (`a`, `b`, `c`).
    pub scene: String,
    /// Human description of the scene.
    pub description: String,
    /// Threads of the rayon pool.
    pub threads: usize,
    /// Number of particles N.
    pub particles: usize,
    /// Largest over smallest particle diameter.
    pub size_ratio: f64,
    /// Untimed warm-up steps run before.
    pub warmup_steps: u64,
    /// Timed steps.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Wall-clock seconds of the timed steps.
    pub wall_s: f64,
    /// N × steps / wall_s.
    pub particle_steps_per_s: f64,
    /// Mean contacts (touching pairs + sphere–wall contacts) × steps / wall_s.
    pub contacts_per_s: f64,
    /// Mean contacts per particle, (2 touching pairs + wall contacts) / N, averaged over the
    /// timed phase.
    pub mean_contacts: f64,
    /// CPU seconds (user + system, all threads of the process) used during the timed steps,
    /// from `/proc/self/stat` (Linux; `null` elsewhere). On a quiet machine it is close to
    /// threads × wall_s; less means other processes took the cores.
    pub cpu_s: Option<f64>,
    /// N × steps / cpu_s: throughput per CPU second, a fairer figure than
    /// `particle_steps_per_s` when the machine is shared (`null` without `cpu_s`).
    pub particle_steps_per_cpu_s: Option<f64>,
    /// Mean number of listed (Verlet) pairs over the timed phase.
    pub listed_pairs: f64,
    /// Neighbour-list rebuilds during the timed phase.
    pub rebuilds: u64,
    /// Top-platen stress at the start of the timed phase, Pa (compression positive).
    pub start_stress_pa: f64,
    /// Top-platen stress at the end of the timed phase, Pa (compression positive).
    pub end_stress_pa: f64,
}

/// What [`run_bench`] runs.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    /// Scenes, in order.
    pub scenes: Vec<Scene>,
    /// Thread counts, in order.
    pub threads: Vec<usize>,
    /// Overrides the timed steps of every scene.
    pub steps: Option<u64>,
    /// Overrides the warm-up steps of every scene.
    pub warmup: Option<u64>,
    /// Collect the stage timers in a separate untimed run (see [`profile_scene`]).
    pub profile: bool,
}

impl Default for BenchOptions {
    /// All scenes, thread counts 1 and the number of available cores (if more than one),
    /// the scenes' own step counts, stage timers on.
    fn default() -> Self {
        Self {
            scenes: Scene::ALL.to_vec(),
            threads: default_threads(),
            steps: None,
            warmup: None,
            profile: true,
        }
    }
}

/// Thread counts 1 and `std::thread::available_parallelism()` (when above 1).
pub fn default_threads() -> Vec<usize> {
    let n = std::thread::available_parallelism().map_or(1, |n| n.get());
    if n > 1 {
        vec![1, n]
    } else {
        vec![1]
    }
}

/// Contacts now: touching sphere pairs plus sphere–wall contacts (from the last force
/// evaluation).
pub fn contact_count(world: &World) -> usize {
    world.pairs.n_touching() + world.walls.iter().map(|w| w.n_contacts).sum::<usize>()
}

/// Largest over smallest particle radius (1 for a monodisperse scene).
pub fn size_ratio(world: &World) -> f64 {
    world.particles.max_radius() / world.particles.min_radius()
}

/// CPU time (user + system) of the whole process so far, s: fields 14 and 15 of
/// `/proc/self/stat`, in clock ticks of 1/100 s (Linux's USER_HZ). `None` where unavailable.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is parenthesised and may hold spaces: split after it.
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // rest starts at field 3, so fields 14 and 15 are at indices 11 and 12.
    let ut: f64 = f.get(11)?.parse().ok()?;
    let st: f64 = f.get(12)?.parse().ok()?;
    Some((ut + st) / 100.0)
}

fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("thread pool of {threads}: {e}"))
}

/// Runs `steps` untimed steps in a pool of `threads` threads.
pub fn warm_up(world: &mut World, threads: usize, steps: u64) -> Result<(), String> {
    pool(threads)?
        .install(|| world.run(steps))
        .map_err(|e| e.to_string())
}

/// Times `steps` steps of `world` in a pool of `threads` threads, in `chunks` equal runs
/// (contacts are counted after each, outside the timing).
pub fn time_scene(
    scene: Scene,
    world: &mut World,
    threads: usize,
    steps: u64,
    warmup_steps: u64,
    chunks: u64,
) -> Result<BenchResult, String> {
    let pool = pool(threads)?;
    let chunks = chunks.clamp(1, steps.max(1));
    let start_stress = scenes::platen_stress(world);
    let rebuilds0 = world.counters.rebuilds;
    let (mut contacts, mut listed, mut touching_ends) = (0.0f64, 0.0f64, 0.0f64);
    let mut wall = Duration::ZERO;
    let mut cpu = Some(0.0);
    let n = world.particles.len();
    pool.install(|| -> Result<(), StepError> {
        let mut done = 0;
        for c in 0..chunks {
            let m = (steps * (c + 1)) / chunks - done;
            let c0 = process_cpu_seconds();
            let t0 = Instant::now();
            world.run(m)?;
            wall += t0.elapsed();
            cpu = match (cpu, c0, process_cpu_seconds()) {
                (Some(c), Some(a), Some(b)) => Some(c + (b - a)),
                _ => None,
            };
            done += m;
            let pairs = world.pairs.n_touching();
            let wallc: usize = world.walls.iter().map(|w| w.n_contacts).sum();
            contacts += (pairs + wallc) as f64;
            touching_ends += (2 * pairs + wallc) as f64;
            listed += world.pairs.len() as f64;
        }
        Ok(())
    })
    .map_err(|e| e.to_string())?;
    let k = chunks as f64;
    let wall_s = wall.as_secs_f64();
    Ok(BenchResult {
        scene: scene.key(),
        description: scene.description(),
        threads,
        particles: n,
        size_ratio: size_ratio(world),
        warmup_steps,
        steps,
        dt_s: world.dt,
        wall_s,
        particle_steps_per_s: n as f64 * steps as f64 / wall_s,
        contacts_per_s: contacts / k * steps as f64 / wall_s,
        mean_contacts: touching_ends / k / n as f64,
        cpu_s: cpu,
        particle_steps_per_cpu_s: cpu.map(|c| n as f64 * steps as f64 / c),
        listed_pairs: listed / k,
        rebuilds: world.counters.rebuilds - rebuilds0,
        start_stress_pa: start_stress,
        end_stress_pa: scenes::platen_stress(world),
    })
}

/// Stage timers of a separate untimed run.
#[derive(Clone, Debug)]
pub struct Profile {
    /// Scene key.
    pub scene: String,
    /// Threads of the pool.
    pub threads: usize,
    /// Particles.
    pub particles: usize,
    /// Steps run.
    pub steps: u64,
    /// Wall seconds of the whole run (with the timers on).
    pub wall_s: f64,
    /// The stage timers.
    pub counters: Counters,
}

impl Profile {
    /// Particle-steps per second of the profiled run (timers on).
    pub fn particle_steps_per_s(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.wall_s
    }

    /// A multi-line table: per stage seconds, microseconds per step, share of the wall time;
    /// `untimed_rate` (particle-steps/s of the timed run at the same thread count) gives the
    /// overhead of the timers.
    pub fn table(&self, untimed_rate: Option<f64>) -> String {
        let c = &self.counters;
        let steps = self.steps.max(1) as f64;
        let mut stages = vec![
            ("integrate (kick, drift, walls)", c.integrate.seconds()),
            ("neighbour rebuild", c.neighbour_rebuild.seconds()),
            ("pair forces", c.pair_forces.seconds()),
            ("walls + second kick", c.gather.seconds()),
        ];
        let counted: f64 = stages.iter().map(|s| s.1).sum();
        stages.push(("other (outside the timers)", self.wall_s - counted));
        let mut out = format!(
            "stage timers, scene {} ({} particles), {} thread(s), {} steps, {:.3e} particle-steps/s with timers on",
            self.scene,
            self.particles,
            self.threads,
            self.steps,
            self.particle_steps_per_s()
        );
        if let Some(r) = untimed_rate {
            out.push_str(&format!(" ({r:.3e} in the timed run without timers)"));
        }
        out.push('\n');
        for (name, s) in stages {
            out.push_str(&format!(
                "  {name:<32} {s:>9.4} s {:>10.2} us/step {:>6.1} %  {:>7.1} ns/particle-step\n",
                s / steps * 1e6,
                s / self.wall_s * 100.0,
                s / (steps * self.particles as f64) * 1e9
            ));
        }
        let rb = c.rebuilds.max(1);
        out.push_str(&format!(
            "  neighbour rebuilds {} (one per {:.0} steps, {:.1} us each)\n",
            c.rebuilds,
            steps / rb as f64,
            c.neighbour_rebuild.seconds() / rb as f64 * 1e6
        ));
        out
    }
}

/// Runs `steps` steps of a clone of `world` on `threads` threads with the stage timers on.
pub fn profile_scene(
    scene: Scene,
    world: &World,
    threads: usize,
    steps: u64,
) -> Result<Profile, String> {
    let mut w = world.clone();
    w.counters = Counters {
        enabled: true,
        ..Counters::default()
    };
    let pool = pool(threads)?;
    let t0 = Instant::now();
    pool.install(|| w.run(steps)).map_err(|e| e.to_string())?;
    let wall_s = t0.elapsed().as_secs_f64();
    Ok(Profile {
        scene: scene.key(),
        threads,
        particles: w.particles.len(),
        steps,
        wall_s,
        counters: w.counters,
    })
}

/// Everything [`run_bench`] measured.
#[derive(Clone, Debug, Default)]
pub struct BenchReport {
    /// One result per scene × thread count, in run order.
    pub results: Vec<BenchResult>,
    /// One stage-timer profile per scene (one thread).
    pub profiles: Vec<Profile>,
}

/// Runs the benchmark: per scene, build, warm up (on the largest thread count, untimed),
/// then time a clone of the warmed world at each thread count, then (if asked) profile one
/// thread. `on_result` / `on_profile` are called as results arrive.
pub fn run_bench(
    opts: &BenchOptions,
    mut on_result: impl FnMut(&BenchResult),
    mut on_profile: impl FnMut(&Profile, Option<f64>),
) -> Result<BenchReport, String> {
    let mut report = BenchReport::default();
    let max_t = opts.threads.iter().copied().max().unwrap_or(1).max(1);
    for &scene in &opts.scenes {
        let mut world = scene.build()?;
        let warm = opts.warmup.unwrap_or(scene.warmup_steps());
        let steps = opts.steps.unwrap_or(scene.timed_steps());
        warm_up(&mut world, max_t, warm)?;
        let chunks = scene.chunks();
        for &t in &opts.threads {
            let mut w = world.clone();
            let r = time_scene(scene, &mut w, t.max(1), steps, warm, chunks)?;
            on_result(&r);
            report.results.push(r);
        }
        if opts.profile {
            let p = profile_scene(scene, &world, 1, scene.profile_steps().min(steps.max(1)))?;
            let base = report
                .results
                .iter()
                .find(|r| r.scene == scene.key() && r.threads == 1)
                .map(|r| r.particle_steps_per_s);
            on_profile(&p, base);
            report.profiles.push(p);
        }
    }
    Ok(report)
}

/// Header of the aligned table printed by `dembreak bench` (see [`table_row`]).
pub fn table_header() -> String {
    format!(
        "{:<5} {:>6} {:>6} {:>4} {:>7} {:>9} {:>6} {:>12} {:>13} {:>11} {:>9} {:>9} {:>8}",
        "scene",
        "N",
        "dmax/d",
        "thr",
        "steps",
        "wall s",
        "cpu %",
        "p-steps/s",
        "p-steps/cpu-s",
        "contacts/s",
        "cont/part",
        "end MPa",
        "rebuilds"
    )
}

/// One aligned table row (`cpu %` = cpu_s / (threads × wall_s): the share of its cores the
/// run actually got).
pub fn table_row(r: &BenchResult) -> String {
    format!(
        "{:<5} {:>6} {:>6.1} {:>4} {:>7} {:>9.3} {:>6} {:>12.3e} {:>13} {:>11.3e} {:>9.2} {:>9.3} {:>8}",
        r.scene,
        r.particles,
        r.size_ratio,
        r.threads,
        r.steps,
        r.wall_s,
        r.cpu_s.map_or("-".to_string(), |c| format!(
            "{:.0}",
            100.0 * c / (r.wall_s * r.threads as f64)
        )),
        r.particle_steps_per_s,
        r.particle_steps_per_cpu_s
            .map_or("-".to_string(), |c| format!("{c:.3e}")),
        r.contacts_per_s,
        r.mean_contacts,
        r.end_stress_pa / 1e6,
        r.rebuilds
    )
}

impl BenchResult {
    /// Wall nanoseconds per particle-step, 1e9 / `particle_steps_per_s`.
    pub fn ns_per_particle_step(&self) -> f64 {
        1e9 / self.particle_steps_per_s
    }

    /// Wall nanoseconds per contact-step, 1e9 / `contacts_per_s` (a contact being a touching
    /// pair or a sphere–wall contact, each counted once).
    pub fn ns_per_contact_step(&self) -> f64 {
        1e9 / self.contacts_per_s
    }

    /// CPU nanoseconds (all threads) per particle-step, cpu_s × 1e9 / (N × steps): on a shared
    /// machine a steadier figure than the wall time for one thread (NaN without `cpu_s`).
    pub fn cpu_ns_per_particle_step(&self) -> f64 {
        self.cpu_s.map_or(f64::NAN, |c| {
            c * 1e9 / (self.particles as f64 * self.steps as f64)
        })
    }

    /// CPU nanoseconds per contact-step, cpu_s × 1e9 / (contacts × steps) (NaN without `cpu_s`).
    pub fn cpu_ns_per_contact_step(&self) -> f64 {
        self.cpu_ns_per_particle_step() * self.particle_steps_per_s / self.contacts_per_s
    }

    /// Wall nanoseconds per listed-pair-step, wall_s × 1e9 / (listed pairs × steps).
    pub fn ns_per_listed_pair_step(&self) -> f64 {
        self.wall_s * 1e9 / (self.listed_pairs * self.steps as f64)
    }
}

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
) -> Result<Vec<Series>, String> {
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

fn pct(s: &Spread) -> String {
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

/// Value standing for "on but numerically zero" in [`run_features`]: a coefficient of 1e-20
/// changes a force by 1e-20 of itself (under the 1.1e-16 rounding of an f64) while keeping
/// every intermediate a normal number (no slow subnormal arithmetic).
pub const NUMERICALLY_ZERO: f64 = 1e-20;

/// How one variant of [`run_features`] sets up the warmed world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum FeatureVariant {
    /// The scene as built (gravity, viscous damping and friction on, no local damping, no
    /// per-step output).
    Reference,
    /// Gravity `None`: the kernels without the gravity term.
    GravityOff,
    /// Gravity `Some([0, 0, 0])`: the gravity kernel adding m × 0.
    GravityZero,
    /// Restitution 1 (viscous coefficient c = 0): the kernels without the dashpot.
    ViscousOff,
    /// c = [`NUMERICALLY_ZERO`]: the dashpot kernels with a negligible force.
    ViscousZero,
    /// Local damping alpha = [`NUMERICALLY_ZERO`] (the reference has alpha = 0, off).
    LocalDampingZero,
    /// Local damping alpha = 0.05, for scale.
    LocalDampingOn,
    /// Grain friction 0: the kernels without tangential forces and shear history.
    FrictionOff,
    /// Grain friction [`NUMERICALLY_ZERO`]: the frictional kernels, Coulomb-capped to ~0.
    FrictionZero,
    /// Per-step output through an empty per-step hook (`World::run_with`); the reference
    /// (`World::run`) has none.
    OutputEmptyHook,
    /// Per-step output: the hook records time, platen force and contact count every step.
    OutputHistory,
    /// Gravity, viscous damping, friction and local damping all off.
    AllOff,
    /// Gravity, viscous damping, friction and local damping all numerically zero.
    AllZero,
}

impl FeatureVariant {
    /// Every variant, in run order of round 0.
    pub const ALL: [FeatureVariant; 13] = [
        FeatureVariant::Reference,
        FeatureVariant::GravityOff,
        FeatureVariant::GravityZero,
        FeatureVariant::ViscousOff,
        FeatureVariant::ViscousZero,
        FeatureVariant::LocalDampingZero,
        FeatureVariant::LocalDampingOn,
        FeatureVariant::FrictionOff,
        FeatureVariant::FrictionZero,
        FeatureVariant::OutputEmptyHook,
        FeatureVariant::OutputHistory,
        FeatureVariant::AllOff,
        FeatureVariant::AllZero,
    ];

    /// The (OFF, numerically-zero ON) pairs compared by [`features_table`], with a label.
    pub const PAIRS: [(&'static str, FeatureVariant, FeatureVariant); 6] = [
        (
            "gravity",
            FeatureVariant::GravityOff,
            FeatureVariant::GravityZero,
        ),
        (
            "viscous damping",
            FeatureVariant::ViscousOff,
            FeatureVariant::ViscousZero,
        ),
        (
            "local damping",
            FeatureVariant::Reference,
            FeatureVariant::LocalDampingZero,
        ),
        (
            "friction",
            FeatureVariant::FrictionOff,
            FeatureVariant::FrictionZero,
        ),
        (
            "per-step output",
            FeatureVariant::Reference,
            FeatureVariant::OutputEmptyHook,
        ),
        (
            "all four physics",
            FeatureVariant::AllOff,
            FeatureVariant::AllZero,
        ),
    ];

    /// A short label.
    pub fn label(self) -> &'static str {
        match self {
            FeatureVariant::Reference => "reference (scene as built)",
            FeatureVariant::GravityOff => "gravity off",
            FeatureVariant::GravityZero => "gravity on, g = 0",
            FeatureVariant::ViscousOff => "viscous off (c = 0)",
            FeatureVariant::ViscousZero => "viscous on, c = 1e-20",
            FeatureVariant::LocalDampingZero => "local damping on, alpha = 1e-20",
            FeatureVariant::LocalDampingOn => "local damping on, alpha = 0.05",
            FeatureVariant::FrictionOff => "friction off (mu = 0)",
            FeatureVariant::FrictionZero => "friction on, mu = 1e-20",
            FeatureVariant::OutputEmptyHook => "per-step hook, empty",
            FeatureVariant::OutputHistory => "per-step hook, history",
            FeatureVariant::AllOff => "all four off",
            FeatureVariant::AllZero => "all four on, numerically 0",
        }
    }

    /// Applies the variant to `w` (a clone of the warmed scene).
    pub fn apply(self, w: &mut World) -> Result<(), String> {
        use FeatureVariant as V;
        let (mut grav, mut visc, mut fric, mut damp) = (None, None, None, None);
        match self {
            V::Reference | V::OutputEmptyHook | V::OutputHistory => {}
            V::GravityOff => grav = Some(None),
            V::GravityZero => grav = Some(Some([0.0; 3])),
            V::ViscousOff => visc = Some(0.0),
            V::ViscousZero => visc = Some(NUMERICALLY_ZERO),
            V::LocalDampingZero => damp = Some(NUMERICALLY_ZERO),
            V::LocalDampingOn => damp = Some(0.05),
            V::FrictionOff => fric = Some(0.0),
            V::FrictionZero => fric = Some(NUMERICALLY_ZERO),
            V::AllOff => (grav, visc, fric, damp) = (Some(None), Some(0.0), Some(0.0), Some(0.0)),
            V::AllZero => {
                (grav, visc, fric, damp) = (
                    Some(Some([0.0; 3])),
                    Some(NUMERICALLY_ZERO),
                    Some(NUMERICALLY_ZERO),
                    Some(NUMERICALLY_ZERO),
                )
            }
        }
        if let Some(mu) = fric {
            let mut m = w.material.clone();
            m.friction = mu;
            w.set_material(m)?;
        }
        // After set_material, which re-derives the contact law from the material.
        if let Some(c) = visc {
            w.law.damping_c = c;
        }
        if grav.is_some() || damp.is_some() {
            let mut p = w.params.clone();
            if let Some(g) = grav {
                p.gravity = g;
            }
            if let Some(a) = damp {
                p.local_damping = a;
            }
            w.set_params(p)?;
        }
        Ok(())
    }

    /// Runs `n` steps of `w` the way the variant asks (with or without a per-step hook).
    pub fn run(self, w: &mut World, n: u64) -> Result<(), StepError> {
        match self {
            FeatureVariant::OutputEmptyHook => w.run_with(n, |_| {}),
            FeatureVariant::OutputHistory => {
                let mut hist: Vec<(f64, f64, usize)> = Vec::with_capacity(n as usize);
                let r = w.run_with(n, |w| {
                    hist.push((w.time, w.walls[1].force[2], contact_count(w)));
                });
                std::hint::black_box(&hist);
                r
            }
            _ => w.run(n),
        }
    }
}

/// One timed run of [`run_features`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FeatureRun {
    /// The variant.
    pub variant: FeatureVariant,
    /// Its label.
    pub label: String,
    /// Round (0-based).
    pub round: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall seconds of the timed steps.
    pub wall_s: f64,
    /// Wall ns per particle-step.
    pub ns_per_particle_step: f64,
    /// CPU seconds (user + system, whole process) of the timed steps (`None` off Linux).
    pub cpu_s: Option<f64>,
    /// CPU ns per particle-step (NaN without `cpu_s`): with one thread, the work of the step
    /// without the time other processes held the core.
    pub cpu_ns_per_particle_step: f64,
    /// Mean contacts per particle at the end.
    pub mean_contacts: f64,
}

/// Times every [`FeatureVariant`] on clones of the warmed `scene` on `threads` threads:
/// per round and variant, the variant is applied to a clone, 20 untimed steps absorb the
/// neighbour rebuild and pair-constant update it may trigger, then `steps` steps are timed.
/// The variant order is rotated by one and reversed on odd rounds.
pub fn run_features(
    scene: Scene,
    threads: usize,
    steps: u64,
    warmup: u64,
    rounds: usize,
    mut on_run: impl FnMut(&FeatureRun),
) -> Result<Vec<FeatureRun>, String> {
    let mut base = scene.build()?;
    warm_up(&mut base, threads, warmup)?;
    let pool = pool(threads)?;
    let n = base.particles.len() as f64;
    let mut out = Vec::new();
    let k = FeatureVariant::ALL.len();
    for round in 0..rounds.max(1) {
        let mut order: Vec<FeatureVariant> = (0..k)
            .map(|i| FeatureVariant::ALL[(i + round) % k])
            .collect();
        if round % 2 == 1 {
            order.reverse();
        }
        for v in order {
            let mut w = base.clone();
            v.apply(&mut w)?;
            let (wall, cpu) = pool
                .install(|| -> Result<(f64, Option<f64>), StepError> {
                    v.run(&mut w, 20)?;
                    let c0 = process_cpu_seconds();
                    let t0 = Instant::now();
                    v.run(&mut w, steps)?;
                    let wall = t0.elapsed().as_secs_f64();
                    Ok((wall, c0.zip(process_cpu_seconds()).map(|(a, b)| b - a)))
                })
                .map_err(|e| e.to_string())?;
            let r = FeatureRun {
                variant: v,
                label: v.label().into(),
                round,
                steps,
                wall_s: wall,
                ns_per_particle_step: wall * 1e9 / (n * steps as f64),
                cpu_s: cpu,
                cpu_ns_per_particle_step: cpu.map_or(f64::NAN, |c| c * 1e9 / (n * steps as f64)),
                mean_contacts: w.mean_contacts(),
            };
            on_run(&r);
            out.push(r);
        }
    }
    Ok(out)
}

/// Spread of `f` over the runs of `variant`.
pub fn feature_spread(
    runs: &[FeatureRun],
    variant: FeatureVariant,
    f: impl Fn(&FeatureRun) -> f64,
) -> Spread {
    Spread::of(
        &runs
            .iter()
            .filter(|r| r.variant == variant)
            .map(f)
            .collect::<Vec<_>>(),
    )
}

/// The table of [`run_features`]: every variant's median wall and CPU ns per particle-step
/// with their spreads, then per feature the OFF time over the numerically-zero ON time
/// (median of the per-round ratios, and their range; CPU time and wall time): below 1,
/// switching the feature off removes work. The OFF path is the kernel compiled without the
/// feature's code, i.e. what a build without the feature would run.
pub fn features_table(runs: &[FeatureRun]) -> String {
    let rounds = runs.iter().map(|r| r.round).max().map_or(0, |m| m + 1);
    let mut out = format!(
        "features: ns per particle-step, median of {rounds} round(s) (cpu = CPU time of the process, wall = wall clock)\n{:<34} {:>9} {:>13} {:>8} {:>9} {:>13} {:>8}\n",
        "variant", "cpu ns/p", "range", "spread%", "wall ns/p", "range", "spread%"
    );
    for v in FeatureVariant::ALL {
        let c = feature_spread(runs, v, |r| r.cpu_ns_per_particle_step);
        let s = feature_spread(runs, v, |r| r.ns_per_particle_step);
        out.push_str(&format!(
            "{:<34} {:>9.1} {:>13} {:>8} {:>9.1} {:>13} {:>8}\n",
            v.label(),
            c.median,
            format!("{:.1}..{:.1}", c.min, c.max),
            pct(&c),
            s.median,
            format!("{:.1}..{:.1}", s.min, s.max),
            pct(&s)
        ));
    }
    out.push_str(&format!(
        "\n{:<18} {:<28} {:<32} {:>9} {:>11} {:>9} {:>11}\n",
        "feature", "OFF", "ON, numerically zero", "cpu OFF/ON", "range", "wall OFF/ON", "range"
    ));
    for (name, off, on) in FeatureVariant::PAIRS {
        let ratios = |f: &dyn Fn(&FeatureRun) -> f64| {
            Spread::of(
                &(0..rounds)
                    .filter_map(|k| {
                        let a = runs.iter().find(|r| r.round == k && r.variant == off)?;
                        let b = runs.iter().find(|r| r.round == k && r.variant == on)?;
                        Some(f(a) / f(b))
                    })
                    .collect::<Vec<_>>(),
            )
        };
        let c = ratios(&|r| r.cpu_ns_per_particle_step);
        let s = ratios(&|r| r.wall_s);
        out.push_str(&format!(
            "{:<18} {:<28} {:<32} {:>9.3} {:>11} {:>9.3} {:>11}\n",
            name,
            off.label(),
            on.label(),
            c.median,
            format!("{:.3}..{:.3}", c.min, c.max),
            s.median,
            format!("{:.3}..{:.3}", s.min, s.max)
        ));
    }
    out
}

/// A `kB` field of `/proc/self/status` (e.g. `VmHWM`, the peak resident set, or `VmRSS`),
/// in KiB; `None` where unavailable (not Linux).
pub fn proc_status_kib(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| {
        l.strip_prefix(field)
            .is_some_and(|rest| rest.starts_with(':'))
    })?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Memory of one scene, measured in a process of its own ([`memory_child`]).
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct MemoryPoint {
    /// Scene key.
    pub scene: String,
    /// Particles N.
    pub particles: usize,
    /// Contacts (touching pairs + sphere–wall contacts, each once) at the end.
    pub contacts: usize,
    /// Listed (Verlet) pairs at the end.
    pub listed_pairs: usize,
    /// Steps run after the build.
    pub steps: u64,
    /// Peak resident set of the process (build and steps), KiB (`VmHWM`).
    pub vm_hwm_kib: u64,
    /// Resident set at the end, KiB (`VmRSS`).
    pub vm_rss_kib: u64,
}

/// In this process: builds `scene`, runs `steps` steps on one thread and reads the peak and
/// current resident sets. Meant for a fresh process (peak RSS is process-wide).
pub fn memory_child(scene: Scene, steps: u64) -> Result<MemoryPoint, String> {
    let mut w = scene.build()?;
    warm_up(&mut w, 1, steps)?;
    let hwm = proc_status_kib("VmHWM").ok_or("no VmHWM in /proc/self/status")?;
    let rss = proc_status_kib("VmRSS").ok_or("no VmRSS in /proc/self/status")?;
    Ok(MemoryPoint {
        scene: scene.key(),
        particles: w.particles.len(),
        contacts: contact_count(&w),
        listed_pairs: w.pairs.len(),
        steps,
        vm_hwm_kib: hwm,
        vm_rss_kib: rss,
    })
}

/// Runs [`memory_child`] for each scene in a process of its own: `exe bench --memory-child
/// KEY --steps STEPS` (its last stdout line is the JSON [`MemoryPoint`]).
pub fn memory_run(
    exe: &std::path::Path,
    scenes: &[Scene],
    steps: u64,
    mut on_point: impl FnMut(&MemoryPoint),
) -> Result<Vec<MemoryPoint>, String> {
    let mut out = Vec::new();
    for s in scenes {
        let o = std::process::Command::new(exe)
            .args([
                "bench",
                "--memory-child",
                &s.key(),
                "--steps",
                &steps.to_string(),
            ])
            .output()
            .map_err(|e| format!("{}: {e}", exe.display()))?;
        if !o.status.success() {
            return Err(format!(
                "memory child for scene {}: {}",
                s.key(),
                String::from_utf8_lossy(&o.stderr)
            ));
        }
        let text = String::from_utf8_lossy(&o.stdout);
        let line = text.lines().last().unwrap_or("");
        let p: MemoryPoint =
            serde_json::from_str(line).map_err(|e| format!("memory child output `{line}`: {e}"))?;
        on_point(&p);
        out.push(p);
    }
    Ok(out)
}

/// Least-squares line y = intercept + slope x.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LinearFit {
    /// Slope dy/dx.
    pub slope: f64,
    /// Value at x = 0.
    pub intercept: f64,
    /// Coefficient of determination R^2.
    pub r2: f64,
}

impl LinearFit {
    /// The least-squares line through (`x`, `y`) (NaN fields for fewer than two distinct x).
    pub fn of(x: &[f64], y: &[f64]) -> Self {
        let n = x.len().min(y.len()) as f64;
        let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
        let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
        let slope = sxy / sxx;
        Self {
            slope,
            intercept: my - slope * mx,
            r2: if syy > 0.0 {
                sxy * sxy / (sxx * syy)
            } else {
                1.0
            },
        }
    }
}

/// The memory fits of [`memory_table`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MemoryFits {
    /// Peak RSS (bytes) against N over the lattice scenes: slope = bytes per particle.
    pub per_particle: LinearFit,
    /// Peak RSS (bytes) against contacts over the lattice scenes: slope = bytes per contact.
    pub per_contact: LinearFit,
    /// Peak RSS (bytes) against listed pairs over the lattice scenes: bytes per listed pair.
    pub per_listed_pair: LinearFit,
}

/// Fits of the peak RSS over the lattice points (`n...` scenes; None for fewer than two).
pub fn memory_fits(points: &[MemoryPoint]) -> Option<MemoryFits> {
    let l: Vec<&MemoryPoint> = points.iter().filter(|p| p.scene.starts_with('n')).collect();
    if l.len() < 2 {
        return None;
    }
    let y: Vec<f64> = l.iter().map(|p| p.vm_hwm_kib as f64 * 1024.0).collect();
    let col = |f: &dyn Fn(&MemoryPoint) -> usize| l.iter().map(|p| f(p) as f64).collect::<Vec<_>>();
    Some(MemoryFits {
        per_particle: LinearFit::of(&col(&|p| p.particles), &y),
        per_contact: LinearFit::of(&col(&|p| p.contacts), &y),
        per_listed_pair: LinearFit::of(&col(&|p| p.listed_pairs), &y),
    })
}

/// Table of the memory points, then the fits over the lattice scenes; every scene's peak
/// RSS above the fitted intercept is also given per particle.
pub fn memory_table(points: &[MemoryPoint]) -> String {
    let fits = memory_fits(points);
    let base = fits.map_or(0.0, |f| f.per_particle.intercept);
    let mut out = format!(
        "memory: peak RSS (VmHWM) of one process per scene\n{:<7} {:>8} {:>9} {:>9} {:>11} {:>11} {:>14}\n",
        "scene", "N", "contacts", "pairs", "VmHWM MiB", "VmRSS MiB", "(HWM-c0)/N B"
    );
    for p in points {
        out.push_str(&format!(
            "{:<7} {:>8} {:>9} {:>9} {:>11.1} {:>11.1} {:>14.0}\n",
            p.scene,
            p.particles,
            p.contacts,
            p.listed_pairs,
            p.vm_hwm_kib as f64 / 1024.0,
            p.vm_rss_kib as f64 / 1024.0,
            (p.vm_hwm_kib as f64 * 1024.0 - base) / p.particles as f64
        ));
    }
    if let Some(f) = fits {
        out.push_str(&format!(
            "fit over the lattice scenes: peak RSS = {:.1} MiB + {:.0} B x N (R^2 = {:.5}) = {:.1} MiB + {:.0} B x contacts = {:.1} MiB + {:.0} B x listed pairs\n",
            f.per_particle.intercept / 1048576.0,
            f.per_particle.slope,
            f.per_particle.r2,
            f.per_contact.intercept / 1048576.0,
            f.per_contact.slope,
            f.per_listed_pair.intercept / 1048576.0,
            f.per_listed_pair.slope
        ));
    }
    out
}
