//! Fixed scenes: the benchmark oedometer shared with the peer codes, loaded from the dense
//! packings shipped in `data/packings/`.

use crate::dynamics::particles::NewParticle;
use crate::dynamics::{IntegrationParameters, Material};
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
pub fn read_packing(dir: &Path, name: &str) -> Result<Packing, String> {
    let plain = dir.join(format!("{name}.xyzr"));
    let gz = dir.join(format!("{name}.xyzr.gz"));
    let text = if plain.exists() {
        std::fs::read_to_string(&plain).map_err(|e| format!("{}: {e}", plain.display()))?
    } else {
        let f = std::fs::File::open(&gz).map_err(|e| format!("{}: {e}", gz.display()))?;
        let mut s = String::new();
        flate2::read::GzDecoder::new(f)
            .read_to_string(&mut s)
            .map_err(|e| format!("{}: {e}", gz.display()))?;
        s
    };
    let mut spheres = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|t| t.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{name}.xyzr line {}: {e}", ln + 1))?;
        if v.is_empty() {
            continue;
        }
        if v.len() != 4 {
            return Err(format!("{name}.xyzr line {}: expected x y z r", ln + 1));
        }
        spheres.push([v[0], v[1], v[2], v[3]]);
    }
    let zt = dir.join(format!("{name}.ztop"));
    let z_top = std::fs::read_to_string(&zt)
        .map_err(|e| format!("{}: {e}", zt.display()))?
        .trim()
        .parse::<f64>()
        .map_err(|e| format!("{}: {e}", zt.display()))?;
    Ok(Packing { spheres, z_top })
}

/// The peers' benchmark oedometer (see `docs/benchmark.md`): the packing of `n` = 857 or
/// 20 000 spheres of 2 mm in a frictionless cylinder (radius 10 mm, scaled by
/// (n/857)^(1/3)), fixed bottom plane, top platen moving down at an axial strain rate of
/// 1 /s; G = 28 GPa, nu = 0.25, rho = 2650 kg/m3, grain friction 0.5, restitution 0.5,
/// gravity on, dt = 0.2 × Rayleigh step = 2.107e-7 s.
pub fn peer_oedometer(n: usize) -> Result<World, String> {
    let (name, rc) = match n {
        857 => ("dense857", 0.01),
        20000 => ("dense20000", 0.028577),
        _ => return Err(format!("peer scene: n = {n}: only 857 and 20000 exist")),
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
    let mut w = World::new(material, params, walls)?;
    let ps: Vec<NewParticle> = pk
        .spheres
        .iter()
        .map(|s| NewParticle::at_rest([s[0], s[1], s[2]], s[3]))
        .collect();
    w.add_particles(&ps);
    w.sort_spatially();
    w.compute_forces().map_err(|e| e.to_string())?;
    Ok(w)
}
