//! Tutorial 1: step a `World` by hand. Two spheres of 1 mm fall under gravity onto a fixed
//! plane, bounce and settle; every 2 000 steps it prints the time, the heights and the energy.
//!
//!     cargo run --release --example step_world

use dembreak::dynamics::particles::NewParticle;
use dembreak::geometry::Wall;
use dembreak::{IntegrationParameters, Material, World};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Silica grains (the defaults: G = 28 GPa, nu = 0.25, rho = 2650 kg/m3, mu = 0.5) with a
    // restitution of 0.5, gravity on, the automatic time step.
    let material = Material {
        restitution: Some(0.5),
        ..Material::default()
    };
    let params = IntegrationParameters {
        gravity: Some([0.0, 0.0, -9.81]),
        ..IntegrationParameters::default()
    };
    // A plane z = 0 with its normal up.
    let walls = vec![Wall::plane([0.0; 3], [0.0, 0.0, 1.0])];
    let mut world = World::new(material, params, walls)?;
    world.add_particles(&[
        NewParticle::at_rest([0.0, 0.0, 2e-3], 1e-3),
        NewParticle::at_rest([0.5e-3, 0.0, 5e-3], 1e-3),
    ]);
    println!("time step {:.3e} s", world.dt);
    for _ in 0..10 {
        world.run(2_000)?;
        let z: Vec<f64> = world.particles.position.iter().map(|x| x[2]).collect();
        println!(
            "t = {:.4} s  z = {:.4} mm, {:.4} mm  energy {:.3e} J",
            world.time,
            z[0] * 1e3,
            z[1] * 1e3,
            world.total_energy()
        );
    }
    Ok(())
}
