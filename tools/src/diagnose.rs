//! Diagnoses a checkpoint: runs its next stage for at most SECONDS and prints, every check,
//! the particle count, smallest radius, deepest generation, time step, active sibling
//! releases and the neighbour-list rebuild rate.
//! Usage: cargo run --release -p dembreak-tools --bin diagnose -- FILE.ckpt [SECONDS]
use dembreak::oedometer::Simulation;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = std::path::Path::new(&args[1]);
    let secs: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(60.0);
    let mut sim = Simulation::load_checkpoint(path).unwrap();
    sim.config.stop.wall_clock_s = Some(sim.wall_s + secs);
    sim.world.counters.enabled = true;
    if let Ok(f) = std::env::var("SKIN") {
        let mut params = sim.world.params.clone();
        params.skin_factor = f.parse().unwrap();
        sim.world.set_params(params).unwrap();
    }
    if let Ok(n) = std::env::var("STEPS") {
        // Fixed steps of the world alone (no servo, no breakage): a fingerprint of the state.
        let t0 = std::time::Instant::now();
        sim.world.run(n.parse().unwrap()).unwrap();
        let p = &sim.world.particles;
        let mut h: u64 = 0xcbf29ce484222325;
        for x in p.position.iter().chain(p.velocity.iter()).flatten() {
            h = (h ^ x.to_bits()).wrapping_mul(0x100000001b3);
        }
        println!(
            "{n} steps in {:.2} s, rebuilds {}, fingerprint {h:016x}",
            t0.elapsed().as_secs_f64(),
            sim.world.counters.rebuilds
        );
        return;
    }
    let report = |sim: &Simulation, tag: &str| {
        let w = &sim.world;
        let p = &w.particles;
        let rmin = p.radius.iter().copied().fold(f64::INFINITY, f64::min);
        let gmax = p.generation.iter().copied().max().unwrap_or(0);
        let mut hist = vec![0usize; gmax as usize + 1];
        for &g in &p.generation {
            hist[g as usize] += 1;
        }
        println!(
            "{tag}: N {} broken {} r_min {:.3e} gen max {} hist {:?} dt {:.3e} releases {} steps {} rebuilds {}",
            p.len(),
            sim.n_broken,
            rmin,
            gmax,
            hist,
            w.dt,
            w.release.len(),
            w.steps,
            w.counters.rebuilds
        );
    };
    report(&sim, "start");
    let t0 = std::time::Instant::now();
    let rec = sim.run_stage().cloned();
    report(&sim, &format!("after {:.1} s", t0.elapsed().as_secs_f64()));
    if let Some(r) = rec {
        println!(
            "stage: target {:.4e} sigma {:.4e} stage_broken {} timeouts {}",
            r.target, r.sigma_v, r.stage_broken, r.equilibrium_timeouts
        );
    }
    println!("stop {:?}", sim.stop);
    let c = &sim.world.counters;
    for (name, t) in [
        ("integrate", &c.integrate),
        ("neighbour_rebuild", &c.neighbour_rebuild),
        ("pair_forces", &c.pair_forces),
        ("gather", &c.gather),
    ] {
        println!(
            "{name}: {:.2} s over {} calls",
            t.total.as_secs_f64(),
            t.calls
        );
    }
}
