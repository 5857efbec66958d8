use dembreak::oedometer::{SceneConfig, Simulation};
fn main() {
    let mut cfg = SceneConfig::default();
    if let Some(path) = std::env::args().nth(1) {
        cfg = serde_yaml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    }
    let t = std::time::Instant::now();
    let mut sim = Simulation::new(cfg).unwrap();
    println!(
        "prep: {:?} in {:.1}s dt {:.3e}",
        sim.prep,
        t.elapsed().as_secs_f64(),
        sim.world.dt
    );
    while !sim.is_done() {
        if let Some(r) = sim.run_stage() {
            println!("target {:.3} MPa sigma {:.3} e {:.4} n {} broken {} (+{}) Z {:.2} steps {} wall {:.1}s dt {:.2e} kepk {:.2e} to {}",
              r.target/1e6, r.sigma_v/1e6, r.void_ratio, r.n_particles, r.n_broken, r.stage_broken, r.mean_coordination, r.steps, r.wall_s, r.dt, r.release_ke_peak, r.equilibrium_timeouts);
        }
    }
    println!("stop: {:?}", sim.stop);
}
