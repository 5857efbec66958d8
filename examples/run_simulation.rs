//! Tutorial 2: run one oedometer `Simulation` (the paper's procedure) from a scene. A small
//! sample (150 weak grains of 2 mm in a 12 mm cylinder, inertia x1000) is prepared, then
//! loaded in 0.5 MPa stages to 1.5 MPa with breakage; one line per stage. A scene YAML file
//! (the schema of `dembreak sim`, docs/campaign.md) may be given instead.
//!
//!     cargo run --release --example run_simulation [-- SCENE.yaml]

use dembreak::oedometer::{SceneConfig, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = match std::env::args().nth(1) {
        Some(path) => serde_yaml::from_str(&std::fs::read_to_string(path)?)?,
        None => {
            let mut c = SceneConfig::default();
            c.sample.n_particles = 150;
            c.sample.cylinder_diameter = 0.012;
            c.sample.insertion_solid_fraction = 0.2;
            c.loading.stress_increment = 0.5e6;
            c.breakage.fmax_strength = 10e6;
            c.numerics.density_scale = 1000.0;
            c.stop.max_stress = 1.5e6;
            c
        }
    };
    // Checks every value (the error names the key, the value and what is allowed).
    config.validate()?;
    let mut sim = Simulation::new(config)?;
    println!(
        "prepared: {} grains, e0 = {:.4}",
        sim.world.particles.len(),
        sim.prep.void_ratio
    );
    while !sim.is_done() {
        let Some(r) = sim.run_stage() else { break };
        println!(
            "sigma_v {:.3} MPa  e {:.4}  N {}  broken {}",
            r.sigma_v / 1e6,
            r.void_ratio,
            r.n_particles,
            r.n_broken
        );
    }
    println!("stopped: {:?}", sim.stop);
    Ok(())
}
