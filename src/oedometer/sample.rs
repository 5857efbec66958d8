//! Preparation of the oedometer sample: random sequential insertion, then frictionless
//! compression by the top platen to the target void ratio, then a hold.

use super::config::SceneConfig;
use crate::dynamics::particles::NewParticle;
use crate::dynamics::Material;
use crate::error::Error;
use crate::geometry::Wall;
use crate::math::Vec3;
use crate::pipeline::World;
use rand::{Rng, SeedableRng};

/// Index of the fixed bottom platen (plane z = 0, normal +z).
pub const WALL_BOTTOM: usize = 0;
/// Index of the top platen (normal -z), moved by the servo.
pub const WALL_TOP: usize = 1;
/// Index of the cylinder wall.
pub const WALL_CYLINDER: usize = 2;

/// What the preparation produced.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PrepReport {
    /// Void ratio of the prepared sample.
    pub void_ratio: f64,
    /// Mean contacts per particle (walls included) at the end of the hold.
    pub mean_coordination: f64,
    /// Vertical stress on the top platen at the end of the hold, Pa.
    pub sigma_v: f64,
    /// Steps spent preparing.
    pub steps: u64,
}

/// Random sequential insertion of `n` non-overlapping spheres of radius `r` in a cylinder of
/// radius `rc` between z = 0 and z = `height`, seeded. Errors if it cannot place them all.
pub fn random_insertion(
    n: usize,
    r: f64,
    rc: f64,
    height: f64,
    seed: u64,
) -> Result<Vec<Vec3>, Error> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5a3d_1e00);
    let cell = 2.0 * r;
    let nx = ((2.0 * rc) / cell).ceil() as usize + 1;
    let nz = (height / cell).ceil() as usize + 1;
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * nx * nz];
    let idx = |x: Vec3| -> (usize, usize, usize) {
        (
            (((x[0] + rc) / cell) as usize).min(nx - 1),
            (((x[1] + rc) / cell) as usize).min(nx - 1),
            ((x[2] / cell) as usize).min(nz - 1),
        )
    };
    let mut pts: Vec<Vec3> = Vec::with_capacity(n);
    let ri = rc - r;
    if ri <= 0.0 || height <= 2.0 * r {
        return Err(Error::input(
            "sample does not fit in the insertion cylinder",
        ));
    }
    let max_tries = 2000 * n as u64 + 10_000;
    let mut tries = 0u64;
    while pts.len() < n {
        tries += 1;
        if tries > max_tries {
            return Err(Error::input(format!(
                "random insertion placed only {} of {n} spheres: lower sample.insertion_solid_fraction",
                pts.len()
            )));
        }
        let x = rng.gen_range(-ri..ri);
        let y = rng.gen_range(-ri..ri);
        if x * x + y * y > ri * ri {
            continue;
        }
        let z = rng.gen_range(r..height - r);
        let p = [x, y, z];
        let (cx, cy, cz) = idx(p);
        let mut ok = true;
        'outer: for gz in cz.saturating_sub(1)..=(cz + 1).min(nz - 1) {
            for gy in cy.saturating_sub(1)..=(cy + 1).min(nx - 1) {
                for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                    for &k in &grid[(gz * nx + gy) * nx + gx] {
                        let q = pts[k as usize];
                        let d2 = (q[0] - x).powi(2) + (q[1] - y).powi(2) + (q[2] - z).powi(2);
                        if d2 < 4.0 * r * r {
                            ok = false;
                            break 'outer;
                        }
                    }
                }
            }
        }
        if ok {
            grid[(cz * nx + cy) * nx + cx].push(pts.len() as u32);
            pts.push(p);
        }
    }
    Ok(pts)
}

/// The oedometer walls: bottom platen at z = 0, top platen at `height`, cylinder of radius
/// `rc`, with the configured friction.
pub fn oedometer_walls(cfg: &SceneConfig, height: f64) -> Vec<Wall> {
    let rc = 0.5 * cfg.sample.cylinder_diameter;
    vec![
        Wall::plane([0.0; 3], [0.0, 0.0, 1.0]).with_friction(cfg.walls.platen_friction),
        Wall::plane([0.0, 0.0, height], [0.0, 0.0, -1.0]).with_friction(cfg.walls.platen_friction),
        Wall::cylinder(0.0, 0.0, rc).with_friction(cfg.walls.cylinder_friction),
    ]
}

/// Gap between the platens, m.
pub fn platen_gap(w: &World) -> f64 {
    w.walls[WALL_TOP].offset().abs() - w.walls[WALL_BOTTOM].offset()
}

/// Index of the bottom platen is [`WALL_BOTTOM`]; the particles push it down (force z < 0).
///
/// Prepares the sample of `cfg` (strengths are not assigned here) and returns the world with
/// the loading material and numerics in place.
pub fn prepare(cfg: &SceneConfig) -> Result<(World, PrepReport), Error> {
    cfg.validate()?;
    let s = &cfg.sample;
    let r = 0.5 * s.diameter;
    let rc = 0.5 * s.cylinder_diameter;
    let area = std::f64::consts::PI * rc * rc;
    let vs = s.n_particles as f64 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let h_target = cfg.initial_height();
    let h_insert = (vs / (area * s.insertion_solid_fraction)).max(h_target + 2.0 * r);
    let pts = random_insertion(s.n_particles, r, rc, h_insert, cfg.seed)?;
    let prep_material = Material {
        friction: 0.0,
        restitution: None,
        ..cfg.material.clone()
    };
    let mut params = cfg.numerics.integration();
    params.local_damping = s.prep_damping;
    params.gravity = None;
    let mut world = World::new(prep_material, params, oedometer_walls(cfg, h_insert))?;
    world.set_fines_impact_guard(cfg.numerics.fines_impact_guard);
    world.set_fines_max_factor(
        cfg.numerics
            .fines_inertia_max_factor
            .unwrap_or(f64::INFINITY),
    );
    let ps: Vec<NewParticle> = pts.iter().map(|&p| NewParticle::at_rest(p, r)).collect();
    world.add_particles(&ps);
    world.sort_spatially();
    world.compute_forces()?;
    let speed = s.prep_platen_speed;
    let mut steps = 0u64;
    // Compression at `prep_platen_speed` to the target height, or until the sample jams
    // (the load reaches the bottom platen, the smaller platen stress exceeds prep_max_stress,
    // with the grains near equilibrium, unbalanced-force ratio below 0.05, so that grains
    // thrown by the platen against the bottom do not count).
    let smax = s.prep_max_stress;
    let sigma_top = |w: &World| w.walls[WALL_TOP].force[2] / area;
    let jammed = |w: &World| {
        sigma_top(w).min(-w.walls[WALL_BOTTOM].force[2] / area) >= smax
            && w.unbalanced_force_ratio() < 0.05
    };
    while platen_gap(&world) > h_target {
        if jammed(&world) {
            // Halt and see whether the load persists (a real jam) or relaxes (a transient).
            world.walls[WALL_TOP].velocity = [0.0; 3];
            world
                .run(2000)
                .map_err(|e| Error::from(e).context("sample preparation"))?;
            steps += 2000;
            if sigma_top(&world).min(-world.walls[WALL_BOTTOM].force[2] / area) >= 0.5 * smax {
                break;
            }
        }
        let chunk = 100u64;
        world
            .run_with(chunk, |w| {
                let gap = platen_gap(w);
                let v = speed.min((gap - h_target) / w.dt).max(0.0);
                w.walls[WALL_TOP].velocity = [0.0, 0.0, -v];
            })
            .map_err(|e| Error::from(e).context("sample preparation"))?;
        steps += chunk;
        if steps > 20_000_000 {
            return Err(Error::failed(format!(
                "sample preparation: the platen did not reach the target height in {steps} steps"
            )));
        }
    }
    world.walls[WALL_TOP].velocity = [0.0; 3];
    // Hold until at rest.
    let mut held = 0u64;
    while held < s.prep_hold_steps {
        world
            .run(500)
            .map_err(|e| Error::from(e).context("sample preparation"))?;
        held += 500;
        let ke = world.particles.kinetic_energy();
        // At rest when the kinetic energy per grain is below 1e-12 J (speeds ~ 1e-4 m/s).
        if ke < 1e-12 * world.particles.len() as f64 {
            break;
        }
    }
    steps += held;
    // A sample jammed above prep_max_stress at rest is let back to it by the loading servo
    // law (the platen may only rise), so it starts loading from a low stress.
    let gain = cfg.loading.servo_gain;
    let mut relax = 0u64;
    while sigma_top(&world) > smax && relax < 400_000 {
        world
            .run_with(100, |w| {
                let top = &w.walls[WALL_TOP];
                let sigma = top.force[2] / area;
                let v = if top.stiffness > 0.0 {
                    (gain * (smax - sigma) * area / (top.stiffness * w.dt)).min(0.0)
                } else {
                    0.0
                };
                w.walls[WALL_TOP].velocity = [0.0, 0.0, -v.max(-speed)];
            })
            .map_err(|e| Error::from(e).context("sample preparation"))?;
        relax += 100;
    }
    steps += relax;
    let gap = platen_gap(&world);
    let report = PrepReport {
        void_ratio: (area * gap - vs) / vs,
        mean_coordination: world.mean_contacts(),
        sigma_v: world.walls[WALL_TOP].force[2] / area,
        steps,
    };
    world.set_material(cfg.material.clone())?;
    world.set_params(cfg.numerics.integration())?;
    world.compute_forces()?;
    Ok((world, report))
}
