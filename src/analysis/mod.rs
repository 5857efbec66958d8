//! Analysis of finished (or running) simulations from their HDF5 files: the paper's metrics
//! (yield stress, normal compression line, fractal dimension, work against new surface, ...)
//! per simulation, their mean and spread across seeds, and the `dembreak summary` output.
//!
//! - [`metrics`]: the metric functions on plain arrays (fits with their rules);
//! - [`particles`]: per-particle measures of one snapshot the file does not store (the four
//!   criteria's characteristic stresses and nominal strengths, the minor principal axis;
//!   `dembreak particles`);
//! - [`trace`]: the line of descent of the fine breakages, from the breakage record;
//! - [`summary`]: reading a folder of `*.h5` files, per-simulation and per-group summaries,
//!   and their JSON output ([`summary_json`]; `dembreak summary` is [`crate::cli::summary`],
//!   whose text table is [`crate::cli::render::summary_table`]).
//!
//! Every metric's definition and method: `docs/analysis.md`. Units are SI (Pa, J/m^2, s).

pub mod metrics;
pub mod particles;
pub mod summary;
pub mod trace;

pub use metrics::{
    compression_law_slope, fractal_dimension, fractal_dimension_cumulative, linear_fit, ncl_fit,
    ncl_fit_between, particle_steps, proportional_fit, size_class, size_class_counts, yield_point,
    FractalFit, LineFit, ProportionalFit, YieldFit, NCL_SHORT_SPAN,
};
pub use particles::{file_particle_measures, particle_measures, ParticleMeasures};
pub use summary::{
    group_summaries, summarize_dir, summarize_file, summary_json, GroupSummary, SimulationSummary,
    SnapshotMetrics,
};
