//! # dembreak
//!
//! A discrete-element engine for crushable granular materials: Hertz–Mindlin spheres between
//! rigid walls, with particle breakage by replacement, built to run criterion studies of
//! one-dimensional (oedometric) compression.
//!
//! The library is organised by pipeline stage:
//! - [`geometry`]: walls, the broad phase (hierarchical grid + Verlet list), contact pairs;
//! - [`dynamics`]: particles (structure of arrays), material, contact law, integration;
//! - [`pipeline`]: the [`pipeline::World`] that steps a scene, and per-particle loads;
//! - [`breakage`]: stress tensor, breakage criteria, Weibull strengths and fragmentation;
//! - [`oedometer`]: the paper's experiment (sample, servo loading, breakage procedure);
//! - [`io`]: HDF5 output of a simulation (series, snapshots, crash-safe writes);
//! - [`campaign`]: campaigns of simulations from YAML (expansion, runner, resume, status);
//! - [`cli`]: the `dembreak` command line (parse, dispatch, render, exit status);
//! - [`analysis`]: metrics of finished simulations read from their HDF5 files (`dembreak summary`);
//! - [`counters`]: timing of each stage;
//! - [`stats`]: order statistics (the median) shared by the measures and the records;
//! - [`error`]: the typed errors (a value outside what is allowed, bad input or a failed
//!   simulation, which chooses the exit status).
//!
//! Units are SI throughout (m, kg, s, N, Pa).

pub mod analysis;
pub mod bench;
pub mod breakage;
pub mod campaign;
pub mod cli;
pub mod counters;
pub mod dynamics;
pub mod error;
pub mod geometry;
pub mod io;
pub mod io_util;
pub mod math;
pub mod oedometer;
pub mod pipeline;
pub mod scenes;
pub mod stats;

pub use dynamics::{IntegrationParameters, Material, ParticleSet};
pub use error::{Error, ErrorKind, InvalidValue};
pub use pipeline::{StepError, World};
