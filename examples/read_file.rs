//! Tutorial 3: read a simulation's HDF5 file (docs/hdf5-layout.md): its header, its series
//! (one row per stage) and its last snapshot.
//!
//!     cargo run --release --example read_file -- runs/quick/q-m3.3-s1.h5

use dembreak::io::{read_header, read_series, read_snapshot};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(path) = std::env::args().nth(1).map(PathBuf::from) else {
        return Err("usage: read_file FILE.h5".into());
    };
    let header = read_header(&path)?;
    println!(
        "{}: criterion {}, seed {}, status {}",
        header.info.name,
        header.info.criterion,
        header.info.seed,
        header.status.as_str()
    );
    for r in read_series(&path)? {
        println!(
            "sigma_v {:8.3} MPa  e {:.4}  N {}",
            r.sigma_v / 1e6,
            r.void_ratio,
            r.n_particles
        );
    }
    if let Some(&last) = header.snapshots.last() {
        let s = read_snapshot(&path, last)?;
        let r = &s.particles.radius;
        let d_min = r.iter().copied().fold(f64::INFINITY, f64::min) * 2.0;
        println!(
            "snapshot {last}: {} particles, smallest diameter {:.3} mm",
            r.len(),
            d_min * 1e3
        );
    }
    Ok(())
}
