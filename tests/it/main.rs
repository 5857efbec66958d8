//! dembreak's integration tests, in one binary (one link of the library, HDF5 and rayon, one
//! process): `cargo test --test it` runs them all, `cargo test --test it MODULE::` one
//! module, e.g. `cargo test --test it hard_cases::`. Each former test file is a module; what
//! they share is in [`common`], including the lock that keeps the tests that write HDF5
//! files or spawn processes apart while they run in parallel threads of this one process.

mod common;

mod analysis;
mod bench_smoke;
mod breakage_math;
mod campaign;
mod cluster;
mod core_containment;
mod core_determinism;
mod core_energy;
mod core_impact;
mod core_stress;
mod equilibrium;
mod fines_inertia;
mod hard_cases;
mod io_hdf5;
mod oedometer;
mod paraview;
mod procedure;
mod release;
mod slurm;
