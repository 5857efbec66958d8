//! Fixed scenes: the benchmark oedometer shared with the peer codes, loaded from the dense
//! packings shipped in `data/packings/`, the polydisperse oedometers (16:1 stored, 32:1
//! derived from it) and the generated jittered-lattice boxes of the scaling benchmark.

use crate::dynamics::particles::NewParticle;
use crate::dynamics::{IntegrationParameters, Material};
use crate::error::Error;
use crate::geometry::walls::WallShape;
use crate::geometry::Wall;
use crate::pipeline::World;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Directory of the shipped packings (`data/packings` of the source tree).
pub fn packing_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/packings")
}

/// A packing: sphere centres and radii (m) and the platen height it was pressed to (m).
#[derive(Clone, Debug)]
pub struct Packing {
    /// (x, y, z, r) per sphere, m.
    pub spheres: Vec<[f64; 4]>,
    /// Height of the top platen, m.
    pub z_top: f64,
}

/// Reads `<name>.xyzr` (or `<name>.xyzr.gz`) and `<name>.ztop` from `dir`.
pub fn read_packing(dir: &Path, name: &str) -> Result<Packing, Error> {
    let plain = dir.join(format!("{name}.xyzr"));
    let gz = dir.join(format!("{name}.xyzr.gz"));
    let text = if plain.exists() {
        std::fs::read_to_string(&plain).map_err(|e| Error::io(&plain, e))?
    } else {
        let f = std::fs::File::open(&gz).map_err(|e| Error::io(&gz, e))?;
        let mut s = String::new();
        flate2::read::GzDecoder::new(f)
            .read_to_string(&mut s)
            .map_err(|e| Error::io(&gz, e))?;
        s
    };
    let mut spheres = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|t| t.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| Error::input(format!("{name}.xyzr line {}: {e}", ln + 1)))?;
        if v.is_empty() {
            continue;
        }
        if v.len() != 4 {
            return Err(Error::input(format!(
                "{name}.xyzr line {}: expected x y z r",
                ln + 1
            )));
        }
        spheres.push([v[0], v[1], v[2], v[3]]);
    }
    let zt = dir.join(format!("{name}.ztop"));
    let z_top = std::fs::read_to_string(&zt)
        .map_err(|e| Error::io(&zt, e))?
        .trim()
        .parse::<f64>()
        .map_err(|e| Error::input(format!("{}: {e}", zt.display())))?;
    Ok(Packing { spheres, z_top })
}

/// The peers' benchmark oedometer (see `docs/benchmark.md`): the packing of `n` = 857 or
/// 20 000 spheres of 2 mm in a frictionless cylinder (radius 10 mm, scaled by
/// (n/857)^(1/3)), fixed bottom plane, top platen moving down at an axial strain rate of
/// 1 /s; G = 28 GPa, nu = 0.25, rho = 2650 kg/m3, grain friction 0.5, restitution 0.5,
/// gravity on, dt = 0.2 × Rayleigh step = 2.107e-7 s.
pub fn peer_oedometer(n: usize) -> Result<World, Error> {
    let (name, rc) = match n {
        857 => ("dense857", 0.01),
        20000 => ("dense20000", 0.028577),
        _ => {
            return Err(Error::input(format!(
                "peer scene: n = {n}: only 857 and 20000 exist"
            )))
        }
    };
    let pk = read_packing(&packing_dir(), name)?;
    let material = Material {
        restitution: Some(0.5),
        ..Material::default()
    };
    let params = IntegrationParameters {
        gravity: Some([0.0, 0.0, -9.81]),
        ..IntegrationParameters::default()
    };
    let mut top = Wall::plane([0.0, 0.0, pk.z_top], [0.0, 0.0, -1.0]);
    top.velocity = [0.0, 0.0, -pk.z_top];
    let walls = vec![
        Wall::plane([0.0; 3], [0.0, 0.0, 1.0]),
        top,
        Wall::cylinder(0.0, 0.0, rc),
    ];
    world_from_packing(&pk, material, params, walls)
}

/// Writes `<name>.xyzr.gz` (one sphere per line: x y z r, m) and `<name>.ztop` (platen
/// height, m) into `dir`. Positions keep 9 significant digits (0.1 nm at the scale of the
/// oedometer, under 1e-3 of the smallest contact overlap), radii are written exactly.
pub fn write_packing(dir: &Path, name: &str, pk: &Packing) -> Result<(), Error> {
    use std::io::Write;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = dir.join(format!("{name}.xyzr.gz"));
    let f = std::fs::File::create(&path).map_err(|e| Error::io(&path, e))?;
    let mut gz = flate2::write::GzEncoder::new(f, flate2::Compression::best());
    let mut text = String::with_capacity(pk.spheres.len() * 64);
    for s in &pk.spheres {
        text.push_str(&format!(
            "{:.8e} {:.8e} {:.8e} {:e}\n",
            s[0], s[1], s[2], s[3]
        ));
    }
    gz.write_all(text.as_bytes())
        .and_then(|_| gz.finish().map(|_| ()))
        .map_err(|e| Error::io(&path, e))?;
    let zt = dir.join(format!("{name}.ztop"));
    std::fs::write(&zt, format!("{:e}\n", pk.z_top)).map_err(|e| Error::io(&zt, e))
}

/// Compressive stress on a plane wall, Pa: -(F · n) / `area`, with F the force exerted by the
/// particles on the wall and n its normal into the domain (compression positive).
pub fn wall_stress(wall: &Wall, area: f64) -> f64 {
    match wall.shape {
        WallShape::Plane { normal, .. } => -crate::math::dot(wall.force, normal) / area,
        WallShape::CylinderInside { .. } => f64::NAN,
    }
}

/// Radius of the first cylinder wall of `world`, m (NaN if there is none).
pub fn cylinder_radius(world: &World) -> f64 {
    world
        .walls
        .iter()
        .find_map(|w| match w.shape {
            WallShape::CylinderInside { radius, .. } => Some(radius),
            _ => None,
        })
        .unwrap_or(f64::NAN)
}

/// Horizontal cross-section of the sample of a scene built by this module, m2: pi R^2 with R
/// the radius of its cylinder wall, or for a box of planes (no cylinder) the product of the
/// spans between its planes of normal ±x and ±y (NaN if neither exists).
pub fn platen_area(world: &World) -> f64 {
    let rc = cylinder_radius(world);
    if rc.is_finite() {
        return std::f64::consts::PI * rc * rc;
    }
    let span = |axis: usize| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for w in &world.walls {
            if let WallShape::Plane { point, normal } = w.shape {
                if normal[axis].abs() > 1.0 - 1e-12 {
                    lo = lo.min(point[axis]);
                    hi = hi.max(point[axis]);
                }
            }
        }
        hi - lo
    };
    let a = span(0) * span(1);
    if a > 0.0 && a.is_finite() {
        a
    } else {
        f64::NAN
    }
}

/// Vertical stress on the top platen (wall 1) of a scene built by this module, Pa
/// (compression positive): the platen force over [`platen_area`].
pub fn platen_stress(world: &World) -> f64 {
    wall_stress(&world.walls[1], platen_area(world))
}

/// Radius of the oedometer cylinder of the polydisperse benchmark packing `poly16`, m.
pub const POLY16_CYLINDER_RADIUS: f64 = 4.0e-3;

/// Recipe of a polydisperse oedometer packing (see [`make_poly_packing`]).
///
/// Size class k = 0..`n_classes` has diameter d_k = `d_max` 2^(-k/3) and a number of grains
/// N_k = round(C 2^(D k / 3)) (a fractal distribution of dimension D = `fractal_dimension`:
/// the number of grains larger than d grows as d^(-D)), with C chosen so that the total is
/// about `n_target`.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyPackingSpec {
    /// Wanted total number of grains (the rounded class counts sum to about this).
    pub n_target: usize,
    /// Largest diameter, m.
    pub d_max: f64,
    /// Number of size classes (13 gives d_max / d_min = 2^4 = 16).
    pub n_classes: usize,
    /// Fractal dimension D of the counts, dimensionless.
    pub fractal_dimension: f64,
    /// Radius of the oedometer cylinder, m.
    pub cylinder_radius: f64,
    /// Solid fraction at which the grains are inserted (sets the height of the tall
    /// insertion cylinder), dimensionless.
    pub insertion_fraction: f64,
    /// Vertical stress the top platen presses the frictionless sample to, Pa.
    pub target_stress: f64,
    /// Largest platen speed, in smallest radii per time step.
    pub max_speed: f64,
    /// Gain alpha of the stress servo, dimensionless in (0, 1]: the fraction of the stress
    /// error the platen would remove per servo update if only its own contacts deformed.
    pub servo_gain: f64,
    /// Cundall local damping used while pressing, dimensionless in [0, 1).
    pub local_damping: f64,
    /// Relative tolerance on the platen stress for equilibrium.
    pub stress_tolerance: f64,
    /// Unbalanced-force ratio below which the pressed sample counts as static.
    pub unbalanced_tolerance: f64,
    /// Largest number of pressing steps before giving up.
    pub max_steps: u64,
    /// Steps run at the end with friction and restitution restored and the platen fixed.
    pub settle_steps: u64,
    /// Seed of the insertion (ChaCha8 stream), so the packing is reproducible.
    pub seed: u64,
}

impl PolyPackingSpec {
    /// The recipe of `data/packings/poly16`: about 20 000 grains, 2 mm to 0.125 mm (16:1),
    /// D = 2.5, cylinder radius [`POLY16_CYLINDER_RADIUS`], pressed to 5 MPa.
    pub fn poly16() -> Self {
        Self {
            n_target: 20_000,
            d_max: 2.0e-3,
            n_classes: 13,
            fractal_dimension: 2.5,
            cylinder_radius: POLY16_CYLINDER_RADIUS,
            insertion_fraction: 0.50,
            target_stress: 5.0e6,
            max_speed: 2.0e-3,
            servo_gain: 0.5,
            local_damping: 0.7,
            stress_tolerance: 0.02,
            unbalanced_tolerance: 1.0e-2,
            max_steps: 300_000,
            settle_steps: 2_000,
            seed: 16,
        }
    }

    /// (diameter m, count) of each size class: d_k = d_max 2^(-k/3),
    /// N_k = round(n_target 2^(D k/3) / sum_j 2^(D j/3)).
    pub fn size_classes(&self) -> Vec<(f64, usize)> {
        let w: Vec<f64> = (0..self.n_classes)
            .map(|k| (self.fractal_dimension * k as f64 / 3.0).exp2())
            .collect();
        let total: f64 = w.iter().sum();
        w.iter()
            .enumerate()
            .map(|(k, wk)| {
                (
                    self.d_max * (-(k as f64) / 3.0).exp2(),
                    (self.n_target as f64 * wk / total).round() as usize,
                )
            })
            .collect()
    }
}

/// Random sequential insertion, largest grains first, of the grains of `spec` into a
/// cylinder of radius `spec.cylinder_radius` and height H0 = V_s / (phi0 pi R^2) (V_s the
/// solid volume, phi0 = `spec.insertion_fraction`): each grain takes the first uniformly
/// drawn position (ChaCha8 seeded by `spec.seed`) that overlaps no grain placed before and
/// no wall. Returns the packing (z_top = H0).
pub fn insert_poly_grains(spec: &PolyPackingSpec) -> Result<Packing, Error> {
    let classes = spec.size_classes();
    let mut radii: Vec<f64> = Vec::new();
    for &(d, n) in &classes {
        radii.extend(std::iter::repeat_n(0.5 * d, n));
    }
    let vs: f64 = radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
        .sum();
    let rc = spec.cylinder_radius;
    let h0 = vs / (spec.insertion_fraction * std::f64::consts::PI * rc * rc);
    let spheres = insert_into_cylinder(Vec::new(), &radii, rc, h0, spec.seed)
        .map_err(|e| Error::input(format!("{e} at solid fraction {}", spec.insertion_fraction)))?;
    Ok(Packing { spheres, z_top: h0 })
}

/// Random sequential insertion of spheres of radii `radii` (m, in order) into the cylinder
/// x^2 + y^2 <= (`rc` - r)^2, r <= z <= `h` - r, around the spheres `existing` (x, y, z, r):
/// each sphere takes the first uniformly drawn position (ChaCha8 seeded by `seed`: x, y, z per
/// try) that overlaps no sphere placed before and no wall. Returns `existing` followed by the
/// new spheres.
pub fn insert_into_cylinder(
    existing: Vec<[f64; 4]>,
    radii: &[f64],
    rc: f64,
    h0: f64,
    seed: u64,
) -> Result<Vec<[f64; 4]>, Error> {
    use rand::{Rng, SeedableRng};
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    if !(rc > r_max && h0 > 2.0 * r_max) {
        return Err(Error::input(format!(
            "insertion: cylinder radius {rc} m and height {h0} m cannot hold a grain of radius {r_max} m"
        )));
    }
    // Uniform grid of cells of edge h; each grain is listed in every cell its bounding box touches.
    let r_min = radii
        .iter()
        .copied()
        .chain(existing.iter().map(|s| s[3]))
        .fold(f64::INFINITY, f64::min);
    let h = 4.0 * r_min;
    let lo = [-rc, -rc, 0.0];
    let dims = [
        (2.0 * rc / h).ceil() as usize + 1,
        (2.0 * rc / h).ceil() as usize + 1,
        (h0 / h).ceil() as usize + 1,
    ];
    let cell_of = |x: f64, a: usize| (((x - lo[a]) / h).floor().max(0.0) as usize).min(dims[a] - 1);
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
    let mut spheres = existing;
    spheres.reserve(radii.len());
    let register = |cells: &mut Vec<Vec<u32>>, n: usize, p: [f64; 3], r: f64| {
        let (a, b) = (
            [0, 1, 2].map(|k| cell_of(p[k] - r, k)),
            [0, 1, 2].map(|k| cell_of(p[k] + r, k)),
        );
        for cz in a[2]..=b[2] {
            for cy in a[1]..=b[1] {
                for cx in a[0]..=b[0] {
                    cells[(cz * dims[1] + cy) * dims[0] + cx].push(n as u32);
                }
            }
        }
    };
    for (n, s) in spheres.iter().enumerate() {
        register(&mut cells, n, [s[0], s[1], s[2]], s[3]);
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    const MAX_TRIES: usize = 1_000_000;
    for (m, &r) in radii.iter().enumerate() {
        let n = spheres.len();
        let mut placed = false;
        for _ in 0..MAX_TRIES {
            let lim = rc - r;
            let x = lim * (2.0 * rng.gen::<f64>() - 1.0);
            let y = lim * (2.0 * rng.gen::<f64>() - 1.0);
            let z = r + (h0 - 2.0 * r) * rng.gen::<f64>();
            if x * x + y * y > lim * lim {
                continue;
            }
            let p = [x, y, z];
            let (a, b) = (
                [0, 1, 2].map(|k| cell_of(p[k] - r, k)),
                [0, 1, 2].map(|k| cell_of(p[k] + r, k)),
            );
            let mut free = true;
            'search: for cz in a[2]..=b[2] {
                for cy in a[1]..=b[1] {
                    for cx in a[0]..=b[0] {
                        for &q in &cells[(cz * dims[1] + cy) * dims[0] + cx] {
                            let s = spheres[q as usize];
                            let d2 = (s[0] - x).powi(2) + (s[1] - y).powi(2) + (s[2] - z).powi(2);
                            if d2 < (s[3] + r).powi(2) {
                                free = false;
                                break 'search;
                            }
                        }
                    }
                }
            }
            if !free {
                continue;
            }
            register(&mut cells, n, p, r);
            spheres.push([x, y, z, r]);
            placed = true;
            break;
        }
        if !placed {
            return Err(Error::input(format!(
                "insertion: no room for grain {m} (radius {r} m) after {MAX_TRIES} tries"
            )));
        }
    }
    Ok(spheres)
}

/// An oedometer of `pk` in a cylinder of radius `rc`: bottom plane z = 0 (wall 0), top platen
/// at `pk.z_top` (wall 1, fixed), cylinder (wall 2), all frictionless.
fn oedometer_world(
    pk: &Packing,
    rc: f64,
    material: Material,
    params: IntegrationParameters,
) -> Result<World, Error> {
    let walls = vec![
        Wall::plane([0.0; 3], [0.0, 0.0, 1.0]),
        Wall::plane([0.0, 0.0, pk.z_top], [0.0, 0.0, -1.0]),
        Wall::cylinder(0.0, 0.0, rc),
    ];
    world_from_packing(pk, material, params, walls)
}

/// A world of `walls` holding the packing's spheres at rest, spatially sorted, with its
/// forces computed (ready to step).
fn world_from_packing(
    pk: &Packing,
    material: Material,
    params: IntegrationParameters,
    walls: Vec<Wall>,
) -> Result<World, Error> {
    let mut w = World::new(material, params, walls)?;
    let ps: Vec<NewParticle> = pk
        .spheres
        .iter()
        .map(|s| NewParticle::at_rest([s[0], s[1], s[2]], s[3]))
        .collect();
    w.add_particles(&ps);
    w.sort_spatially();
    w.compute_forces()?;
    Ok(w)
}

/// The packing as it is now in `world` (slot order), with the top platen height.
fn packing_of(world: &World) -> Packing {
    let p = &world.particles;
    Packing {
        spheres: (0..p.len())
            .map(|k| {
                let x = p.position[k];
                [x[0], x[1], x[2], p.radius[k]]
            })
            .collect(),
        z_top: world.walls[1].offset().abs(),
    }
}

/// Builds a dense, stressed polydisperse packing:
/// 1. [`insert_poly_grains`] into a tall cylinder;
/// 2. with frictionless grains (G, nu, rho of [`Material::default`]), no gravity and Cundall
///    local damping, the top platen is servo-controlled towards the target stress: every 5
///    steps its speed is set to v = alpha A (sigma_target - sigma) / (5 dt sum kn), capped at
///    `max_speed` smallest radii per step (A the platen area, sum kn the normal stiffness
///    2 E* sqrt(r delta) of its contacts; v = cap while nothing touches it), until the stress
///    is within `stress_tolerance` of the target and the unbalanced-force ratio below
///    `unbalanced_tolerance` at three checks 500 steps apart;
/// 3. friction 0.5, restitution 0.5 and gravity are restored, the platen is fixed and
///    `settle_steps` steps are run without local damping.
///
/// `log` receives progress lines. Deterministic for a given spec (any thread count).
pub fn make_poly_packing(
    spec: &PolyPackingSpec,
    mut log: impl FnMut(&str),
) -> Result<Packing, Error> {
    let loose = insert_poly_grains(spec)?;
    log(&format!(
        "inserted {} grains in a cylinder R = {} m, H0 = {:.4e} m",
        loose.spheres.len(),
        spec.cylinder_radius,
        loose.z_top
    ));
    let material = Material {
        friction: 0.0,
        ..Material::default()
    };
    let params = IntegrationParameters {
        local_damping: spec.local_damping,
        ..IntegrationParameters::default()
    };
    let mut w = oedometer_world(&loose, spec.cylinder_radius, material, params)?;
    let r_min = w.particles.min_radius();
    let dt = w.dt;
    let v_max = spec.max_speed * r_min / dt;
    let target = spec.target_stress;
    let area = std::f64::consts::PI * spec.cylinder_radius.powi(2);
    let e_star = w.law.e_star;
    // Servo update interval, steps; the unbalanced force is checked every CHECK steps.
    const CHUNK: u64 = 5;
    const CHECK: u64 = 500;
    let mut calm = 0;
    let mut steps = 0u64;
    loop {
        let sigma = platen_stress(&w);
        let h = w.walls[1].offset().abs();
        // Normal stiffness of the platen contacts, sum of kn = 2 E* sqrt(r delta), N/m.
        let k_sum: f64 = (0..w.particles.len())
            .filter_map(|i| {
                let r = w.particles.radius[i];
                w.walls[1]
                    .contact(w.particles.position[i], r)
                    .map(|c| 2.0 * e_star * (r * c.overlap).sqrt())
            })
            .sum();
        let v = if k_sum > 0.0 {
            (spec.servo_gain * area * (target - sigma) / (k_sum * dt * CHUNK as f64))
                .clamp(-v_max, v_max)
        } else {
            v_max
        };
        w.walls[1].velocity = [0.0, 0.0, -v];
        if steps.is_multiple_of(CHECK) {
            let e = 1.0 - sigma / target;
            let ufr = w.unbalanced_force_ratio();
            if steps.is_multiple_of(20 * CHECK) {
                log(&format!(
                    "step {steps}: stress {sigma:.4e} Pa, H = {h:.5e} m, unbalanced {ufr:.2e}, contacts/particle {:.2}",
                    w.mean_contacts()
                ));
            }
            if e.abs() < spec.stress_tolerance && ufr < spec.unbalanced_tolerance {
                calm += 1;
                if calm >= 3 {
                    break;
                }
            } else {
                calm = 0;
            }
        }
        if steps >= spec.max_steps {
            return Err(Error::input(format!(
                "packing: not static after {steps} steps (stress {sigma:.3e} Pa, target {target:.3e})"
            )));
        }
        w.run(CHUNK)?;
        steps += CHUNK;
    }
    let pressed = packing_of(&w);
    log(&format!(
        "step {steps}: pressed to {:.4e} Pa, H = {:.5e} m, solid fraction {:.4}",
        platen_stress(&w),
        pressed.z_top,
        w.particles.solid_volume()
            / (std::f64::consts::PI * spec.cylinder_radius.powi(2) * pressed.z_top)
    ));
    let mut w = oedometer_world(
        &pressed,
        spec.cylinder_radius,
        benchmark_material(),
        benchmark_params(),
    )?;
    w.run(spec.settle_steps)?;
    log(&format!(
        "settled {} steps with friction: stress {:.4e} Pa, contacts/particle {:.2}",
        spec.settle_steps,
        platen_stress(&w),
        w.mean_contacts()
    ));
    Ok(packing_of(&w))
}

/// The grain material of the benchmark scenes: [`Material::default`] (G = 28 GPa, nu = 0.25,
/// rho = 2650 kg/m3, friction 0.5) with restitution 0.5.
pub fn benchmark_material() -> Material {
    Material {
        restitution: Some(0.5),
        ..Material::default()
    }
}

/// Integration parameters of the benchmark scenes: automatic dt = 0.2 × Rayleigh step of the
/// smallest grain, gravity -9.81 m/s2 along z, no local damping.
pub fn benchmark_params() -> IntegrationParameters {
    IntegrationParameters {
        gravity: Some([0.0, 0.0, -9.81]),
        ..IntegrationParameters::default()
    }
}

/// The polydisperse benchmark oedometer (scene c of `docs/benchmark.md`): the packing
/// `data/packings/poly16` (about 20 000 grains, d = 2 mm × 2^(-k/3), k = 0..12, fractal
/// counts D = 2.5) in a frictionless cylinder of radius [`POLY16_CYLINDER_RADIUS`], fixed
/// bottom plane, top platen moving down at an axial strain rate of 1 /s (v = z_top × 1 /s);
/// the material and integration of [`peer_oedometer`]: dt = 0.2 × Rayleigh step of the
/// smallest grain (0.125 mm).
pub fn poly_oedometer() -> Result<World, Error> {
    let pk = read_packing(&packing_dir(), "poly16")?;
    let mut w = oedometer_world(
        &pk,
        POLY16_CYLINDER_RADIUS,
        benchmark_material(),
        benchmark_params(),
    )?;
    w.walls[1].velocity = [0.0, 0.0, -pk.z_top];
    Ok(w)
}

/// Recipe of a jittered simple-cubic packing of equal spheres in a box of six frictionless
/// planes (the generated monodisperse scenes of the scaling benchmark, see
/// [`lattice_packing`]). Lengths relative to the diameter d are dimensionless.
#[derive(Clone, Debug, PartialEq)]
pub struct LatticeSpec {
    /// Sites along x, y, z (N = product).
    pub dims: [usize; 3],
    /// Sphere diameter d, m.
    pub diameter: f64,
    /// Lattice spacing s = d (1 - `squeeze`): the nominal overlap of neighbours, relative to d.
    pub squeeze: f64,
    /// Each coordinate of each centre is shifted by a uniform draw in [-a, a], a = `jitter` d.
    pub jitter: f64,
    /// Nominal overlap of a boundary sphere with its wall, relative to d.
    pub wall_squeeze: f64,
    /// Seed of the jitter (ChaCha8 stream), so the packing is reproducible.
    pub seed: u64,
}

impl LatticeSpec {
    /// The benchmark recipe for `n` spheres of 2 mm: sites [`lattice_dims`]`(n)`, jitter
    /// a = 2e-3 d (4 um), squeeze 1.106 a / d and wall squeeze 0.8 a / d, so that before any
    /// motion a neighbour pair (centre offset along the bond: triangular on [-2a, 2a]) and a
    /// wall contact (uniform on [-a, a]) each touch with probability 0.9, i.e. about
    /// 6 × 0.9 = 5.4 contacts per sphere (walls included) at overlaps of a few um (MPa
    /// stresses with the benchmark material). Seed 1.
    pub fn benchmark(n: usize) -> Result<Self, Error> {
        let dims = lattice_dims(n).ok_or_else(|| {
            Error::input(format!(
                "lattice: {n} spheres do not make a box of aspect <= 2"
            ))
        })?;
        let jitter = 2.0e-3;
        Ok(Self {
            dims,
            diameter: 2.0e-3,
            squeeze: 1.106 * jitter,
            jitter,
            wall_squeeze: 0.8 * jitter,
            seed: 1,
        })
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.dims.iter().product()
    }

    /// True when the lattice has no site.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Inner size of the box, m: L_a = 2 (r - e_w d) + (n_a - 1) s along each axis a.
    pub fn box_size(&self) -> [f64; 3] {
        let d = self.diameter;
        let s = d * (1.0 - self.squeeze);
        let r = 0.5 * d;
        self.dims
            .map(|n| 2.0 * (r - self.wall_squeeze * d) + (n.max(1) - 1) as f64 * s)
    }
}

/// The most cube-like box n_x × n_y × n_z = `n` with n_x <= n_y <= n_z and n_z <= 2 n_x
/// (e.g. 1000 = 10 × 10 × 10, 10 000 = 20 × 20 × 25, 100 000 = 40 × 50 × 50); `None` if
/// there is none.
pub fn lattice_dims(n: usize) -> Option<[usize; 3]> {
    let mut best: Option<[usize; 3]> = None;
    let mut a = 1;
    while a * a * a <= n {
        if n.is_multiple_of(a) {
            let m = n / a;
            let mut b = a;
            while b * b <= m {
                if m.is_multiple_of(b) {
                    let c = m / b;
                    if c <= 2 * a && best.is_none_or(|o| c - a < o[2] - o[0]) {
                        best = Some([a, b, c]);
                    }
                }
                b += 1;
            }
        }
        a += 1;
    }
    best
}

/// The spheres of `spec`: site (i, j, k) at x_a = r - e_w d + i_a s + u_a, u_a uniform in
/// [-a, a] (ChaCha8 seeded by `spec.seed`, drawn x, y, z per site, x fastest), in the box
/// [0, L_x] × [0, L_y] × [0, L_z] of [`LatticeSpec::box_size`]. z_top = L_z.
pub fn lattice_packing(spec: &LatticeSpec) -> Packing {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let d = spec.diameter;
    let (r, s, a) = (0.5 * d, d * (1.0 - spec.squeeze), spec.jitter * d);
    let x0 = r - spec.wall_squeeze * d;
    let [nx, ny, nz] = spec.dims;
    let mut spheres = Vec::with_capacity(spec.len());
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let mut c = [0.0; 3];
                for (ax, idx) in [i, j, k].into_iter().enumerate() {
                    c[ax] = x0 + idx as f64 * s + a * (2.0 * rng.gen::<f64>() - 1.0);
                }
                spheres.push([c[0], c[1], c[2], r]);
            }
        }
    }
    Packing {
        spheres,
        z_top: spec.box_size()[2],
    }
}

/// A scene of [`lattice_packing`]: the box of six frictionless planes, in the order bottom
/// z = 0 (wall 0), top platen z = L_z (wall 1, fixed), x = 0, x = L_x, y = 0, y = L_y; the
/// benchmark material and integration ([`benchmark_material`], [`benchmark_params`]: gravity
/// on, dt = 0.2 × Rayleigh step = 2.107e-7 s for 2 mm). Forces are evaluated once.
pub fn lattice_box(spec: &LatticeSpec) -> Result<World, Error> {
    let pk = lattice_packing(spec);
    let [lx, ly, lz] = spec.box_size();
    let walls = vec![
        Wall::plane([0.0; 3], [0.0, 0.0, 1.0]),
        Wall::plane([0.0, 0.0, lz], [0.0, 0.0, -1.0]),
        Wall::plane([0.0; 3], [1.0, 0.0, 0.0]),
        Wall::plane([lx, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        Wall::plane([0.0; 3], [0.0, 1.0, 0.0]),
        Wall::plane([0.0, ly, 0.0], [0.0, -1.0, 0.0]),
    ];
    world_from_packing(&pk, benchmark_material(), benchmark_params(), walls)
}

/// Extra grains of the 32:1 packing (see [`poly32_packing`]).
pub const POLY32_EXTRA_GRAINS: usize = 10_000;

/// The 32:1 polydisperse packing: `poly16` (classes k = 0..12, 2 to 0.125 mm) plus
/// [`POLY32_EXTRA_GRAINS`] grains of the next three classes k = 13, 14, 15 (d = 2 mm ×
/// 2^(-k/3): 0.099, 0.079, 0.0625 mm; 2 mm / 0.0625 mm = 32), split in the fractal ratio
/// 2^(2.5 k/3) of poly16 (1683, 2997, 5320 grains), inserted largest first by
/// [`insert_into_cylinder`] (seed 32) into the pores of the pressed poly16 packing, inside
/// its cylinder and below its platen. The new fines touch nothing: like the 45 % of poly16's
/// grains that carry no load, they are rattlers.
pub fn poly32_packing() -> Result<Packing, Error> {
    let pk = read_packing(&packing_dir(), "poly16")?;
    let w: Vec<f64> = (13..16).map(|k| (2.5 * k as f64 / 3.0).exp2()).collect();
    let total: f64 = w.iter().sum();
    let mut counts: Vec<usize> = w
        .iter()
        .map(|wk| (POLY32_EXTRA_GRAINS as f64 * wk / total).round() as usize)
        .collect();
    // Rounding may miss the total by one: the finest class takes the difference.
    let sum: usize = counts.iter().sum();
    counts[2] = counts[2] + POLY32_EXTRA_GRAINS - sum;
    let mut radii = Vec::with_capacity(POLY32_EXTRA_GRAINS);
    for (k, &n) in (13..16).zip(&counts) {
        radii.extend(std::iter::repeat_n(1.0e-3 * (-(k as f64) / 3.0).exp2(), n));
    }
    let spheres = insert_into_cylinder(pk.spheres, &radii, POLY16_CYLINDER_RADIUS, pk.z_top, 32)?;
    Ok(Packing {
        spheres,
        z_top: pk.z_top,
    })
}

/// The 32:1 polydisperse oedometer (scene d of `docs/benchmark.md`): [`poly32_packing`] with
/// the walls, material, integration and platen motion of [`poly_oedometer`]; dt = 0.2 ×
/// Rayleigh step of the 0.0625 mm grains (6.6e-9 s).
pub fn poly32_oedometer() -> Result<World, Error> {
    let pk = poly32_packing()?;
    let mut w = oedometer_world(
        &pk,
        POLY16_CYLINDER_RADIUS,
        benchmark_material(),
        benchmark_params(),
    )?;
    w.walls[1].velocity = [0.0, 0.0, -pk.z_top];
    Ok(w)
}
