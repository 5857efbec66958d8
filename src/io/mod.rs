//! Output of one simulation as HDF5, independent of the simulation code: it takes plain data
//! structures and writes (and reads back) the layout documented in `docs/hdf5-layout.md`.
//!
//! One simulation is one main file `<name>.h5` with
//! - root attributes describing the run ([`RunInfo`], [`Status`], version numbers);
//! - `/series`: one row per recorded stage ([`SeriesRow`]);
//! - `/breakage`: one row per broken grain ([`BreakageRow`]), the breakage record;
//! - `/snapshots/<index>`: full particle, contact and size-class state at chosen stages
//!   ([`Snapshot`]).
//!
//! While a run is in progress each snapshot lives in its own file in the side folder
//! `<name>.h5.d/` and the main file refers to it by an HDF5 external link; every file is
//! written to a temporary name, synced and renamed into place, so that after a crash (even
//! SIGKILL) the main file is readable and each snapshot it refers to is complete.
//! [`SimulationFile::consolidate`] turns a finished run into one self-contained file.
//!
//! Units are SI throughout (m, s, N, Pa, J); every dataset carries a `units` attribute.
//!
//! All HDF5 calls of the process are serialised by the `hdf5` crate under one lock: compute
//! the arrays in parallel, write them from one thread.
//!
//! Rule: `io/` uses nothing of the crate outside `io/` (no `use crate::` of the simulation,
//! the campaigns or the crate's error type). It takes plain values and its own structs
//! ([`RunInfo`] with the scene as YAML text, [`SeriesRow`], [`Snapshot`], the cylinder radius
//! of [`vtkhdf::export`] in metres) and returns its own error, [`OutputError`], which
//! `crate::error::Error` wraps through a `From` impl (`Error::Output`). What needs the
//! scene's settings is read by the caller (`crate::campaign::paraview` for the ParaView
//! file).

mod hdf5_out;
pub mod vtkhdf;

pub use hdf5_out::{
    read_breakage, read_header, read_series, read_snapshot, read_snapshot_file, FileHeader,
    SimulationFile,
};

use std::fmt;
use std::path::{Path, PathBuf};

/// Value of the root attribute `format`.
pub const FORMAT: &str = "dembreak-simulation";
/// Value of the root attribute `format_version`; increased on any incompatible change.
pub const FORMAT_VERSION: i64 = 1;
/// Version of dembreak that writes the files (root attribute `dembreak_version`).
pub const DEMBREAK_VERSION: &str = env!("CARGO_PKG_VERSION");
/// `parent` of a particle that is not a fragment (an original grain): `u64::MAX` = 2^64 - 1.
pub const NO_PARENT: u64 = u64::MAX;

/// Contact-pair id of wall `wall_index`: walls are given the negative ids `-1 - wall_index`
/// (wall 0 is -1, wall 1 is -2, ...), particles their non-negative stable ids.
pub fn wall_contact_id(wall_index: usize) -> i64 {
    -1 - wall_index as i64
}

/// Inverse of [`wall_contact_id`]: the wall index of a negative contact id, `None` for a
/// particle id (>= 0).
pub fn wall_index_of(contact_id: i64) -> Option<usize> {
    (contact_id < 0).then(|| (-1 - contact_id) as usize)
}

/// An error of the HDF5 output, with the file it concerns.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputError {
    /// File or folder concerned.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

impl OutputError {
    /// An error about `path`.
    pub fn new(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Self {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
        }
    }
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for OutputError {}

/// Result of the HDF5 output functions.
pub type Result<T> = std::result::Result<T, OutputError>;

/// Fixed description of a run, written as root attributes of the main file.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// Name of the simulation: the main file is `<name>.h5`. Must be a plain file name
    /// (non-empty, no `/`, no NUL, not `.` or `..`).
    pub name: String,
    /// Breakage criterion used (free text, e.g. "octahedral").
    pub criterion: String,
    /// Seed of the random number generator.
    pub seed: u64,
    /// Weibull modulus m of the particle strengths, dimensionless.
    pub weibull_modulus: f64,
    /// Full resolved configuration, as YAML text.
    pub config_yaml: String,
}

/// State of a run (root attribute `status`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The simulation is in progress (or was killed without a chance to say otherwise).
    Running,
    /// The simulation reached its end.
    Done,
    /// The simulation stopped on an error (see `status_message`).
    Failed,
    /// The simulation was stopped from outside (signal, user).
    Interrupted,
}

impl Status {
    /// The string stored in the file: "running", "done", "failed" or "interrupted".
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Done => "done",
            Status::Failed => "failed",
            Status::Interrupted => "interrupted",
        }
    }

    /// Parses the stored string (inverse of [`Status::as_str`]).
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "running" => Some(Status::Running),
            "done" => Some(Status::Done),
            "failed" => Some(Status::Failed),
            "interrupted" => Some(Status::Interrupted),
            _ => None,
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One recorded stage of the compression (one row of `/series`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesRow {
    /// Vertical (axial) stress sigma_v on the top platen, Pa, compression positive.
    pub sigma_v: f64,
    /// Void ratio e = V_voids / V_solids, dimensionless, with V_solids net of the overlaps
    /// of spheres with each other and with the walls.
    pub void_ratio: f64,
    /// Void ratio with V_solids the plain sum of the sphere volumes (overlaps counted
    /// twice); NaN in files written before it was recorded.
    pub void_ratio_nominal: f64,
    /// Whether the stage ended at equilibrium with no breakage left (false: a wall-clock,
    /// particle-count, time-step or equilibrium-step limit ended it first); true in files
    /// written before it was recorded.
    pub equilibrium: bool,
    /// Axial strain eps_a = (H0 - H) / H0, dimensionless, compression positive.
    pub axial_strain: f64,
    /// Number of particles.
    pub n_particles: u64,
    /// Cumulative number of breakage events since the start.
    pub n_broken: u64,
    /// Mean coordination number (contacts per particle, walls included), dimensionless.
    pub mean_coordination: f64,
    /// Work input per unit solid volume, W / V_s, J/m^3.
    pub work_per_solid_volume: f64,
    /// Total particle surface area, sum of 4 pi r^2, m^2.
    pub surface_area: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Number of time steps done since the start.
    pub steps: u64,
    /// Wall-clock time since the start of the run, s.
    pub wall_s: f64,
}

impl Default for SeriesRow {
    /// Zeros, with `equilibrium` true and `void_ratio_nominal` NaN (not recorded).
    fn default() -> Self {
        Self {
            sigma_v: 0.0,
            void_ratio: 0.0,
            void_ratio_nominal: f64::NAN,
            equilibrium: true,
            axial_strain: 0.0,
            n_particles: 0,
            n_broken: 0,
            mean_coordination: 0.0,
            work_per_solid_volume: 0.0,
            surface_area: 0.0,
            time: 0.0,
            steps: 0,
            wall_s: 0.0,
        }
    }
}

/// What carried the largest normal contact force of a grain that broke
/// ([`BreakageRow::fmax_partner_kind`]; stored as its `u8` code).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum PartnerKind {
    /// No contact (code 0).
    None = 0,
    /// Another grain, not its sibling (code 1).
    Grain = 1,
    /// Its sibling: the other fragment of the same parent, touching it (code 2).
    Sibling = 2,
    /// A wall (code 3).
    Wall = 3,
}

impl PartnerKind {
    /// The kind of code `c` (0-3), `None` for any other code.
    pub fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            0 => Self::None,
            1 => Self::Grain,
            2 => Self::Sibling,
            3 => Self::Wall,
            _ => return None,
        })
    }
}

/// One broken grain: a row of the breakage record (group `/breakage`, one 1-D dataset per
/// field, in the order of breakage). All the grains of one check break together; their rows
/// share `stage`, `round`, `step`, `sigma_v` and `target`, and are in slot order.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BreakageRow {
    /// Index of the stage (the row of `/series` it is recorded in), from 0.
    pub stage: u32,
    /// Breakage round of that stage, from 0 (round k is the check after k rounds of
    /// breakage and separation).
    pub round: u32,
    /// Time step number of the check.
    pub step: u64,
    /// Simulated time of the check, s.
    pub time: f64,
    /// Stable id of the grain.
    pub id: u64,
    /// Id of its parent, [`NO_PARENT`] for an original grain.
    pub parent: u64,
    /// Its generation (0 for an original grain).
    pub generation: u32,
    /// Its diameter, m.
    pub diameter: f64,
    /// Its characteristic stress at the check, Pa (the criterion's: q, p, sigma1 or F/d^2).
    pub char_stress: f64,
    /// Its strength, Pa.
    pub strength: f64,
    /// Its contacts at the check as the criterion counted them (walls included).
    pub coordination: u32,
    /// Its largest normal contact force, N.
    pub fmax: f64,
    /// What carried that force.
    pub fmax_partner_kind: PartnerKind,
    /// Id of what carried it: a particle id (>= 0), [`wall_contact_id`] for a wall (< 0);
    /// -1 also when `fmax_partner_kind` is `None` (then read the kind, not the id).
    pub fmax_partner: i64,
    /// Diameter of the grain that carried it, m; NaN for a wall or no contact.
    pub fmax_partner_diameter: f64,
    /// Normal force of its contact with its sibling, N; 0 when they do not touch or it has
    /// no sibling left (also when the criterion left that contact out,
    /// `procedure.sibling_contact: exclude`: this is the force, not what the criterion saw).
    pub sibling_force: f64,
    /// Whether a `ramp` release of the overlap with its sibling was still active.
    pub release_active: bool,
    /// Vertical stress on the top platen at the check, Pa.
    pub sigma_v: f64,
    /// Target vertical stress of the stage, Pa.
    pub target: f64,
    /// Ids of its two fragments.
    pub fragments: [u64; 2],
}

/// State of every particle at a snapshot (group `particles/`), arrays of length N.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSnapshot {
    /// Stable particle ids.
    pub id: Vec<u64>,
    /// Centre positions, m.
    pub position: Vec<[f64; 3]>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Translational velocities, m/s.
    pub velocity: Vec<[f64; 3]>,
    /// Strength drawn for the breakage criterion, Pa (`inf` for an unbreakable particle).
    pub strength: Vec<f64>,
    /// Average stress tensor of each particle, sigma = (1/V) sum_c x_c (x) f_c, as its upper
    /// triangle (xx, xy, xz, yy, yz, zz), Pa, compression positive.
    pub stress: Vec<[f64; 6]>,
    /// Characteristic stress compared with `strength` by the breakage criterion, Pa.
    pub char_stress: Vec<f64>,
    /// Number of contacts (walls included).
    pub coordination: Vec<u32>,
    /// Id of the particle this one is a fragment of, [`NO_PARENT`] for an original grain.
    pub parent: Vec<u64>,
    /// Number of breakages between the original grain and this particle (0 = original).
    pub generation: Vec<u32>,
}

impl ParticleSnapshot {
    /// Number of particles N.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }
}

/// The contacts at a snapshot (group `contacts/`), arrays of length M.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactSnapshot {
    /// Ids of the two bodies in contact: particle ids (>= 0), or [`wall_contact_id`] for a
    /// wall (always the second member of a particle-wall pair).
    pub pair: Vec<[i64; 2]>,
    /// Magnitude of the normal contact force, N (>= 0).
    pub normal_force: Vec<f64>,
    /// Total contact force exerted on the first body of the pair by the second, N.
    pub force: Vec<[f64; 3]>,
    /// Overlap delta = r_i + r_j - |x_j - x_i| (sphere-wall: r - distance), m.
    pub overlap: Vec<f64>,
}

impl ContactSnapshot {
    /// Number of contacts M.
    pub fn len(&self) -> usize {
        self.pair.len()
    }

    /// Whether there are no contacts.
    pub fn is_empty(&self) -> bool {
        self.pair.is_empty()
    }
}

/// Statistics per particle size class at a snapshot (group `sizes/`), arrays of length K.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SizeClasses {
    /// Diameter of the class (its representative diameter, as chosen by the caller), m.
    pub diameter: Vec<f64>,
    /// Number of particles in the class.
    pub count: Vec<u64>,
    /// Mass of the class over the total mass, dimensionless (sums to 1).
    pub mass_fraction: Vec<f64>,
    /// Mean coordination number of the class, dimensionless.
    pub mean_coordination: Vec<f64>,
    /// Mean characteristic stress of the load-carrying particles of the class (more than one
    /// contact), Pa; NaN when the class has none.
    pub mean_char_stress: Vec<f64>,
    /// Mean strength of the particles of the class, Pa.
    pub mean_strength: Vec<f64>,
}

impl SizeClasses {
    /// Number of classes K.
    pub fn len(&self) -> usize {
        self.diameter.len()
    }

    /// Whether there are no classes.
    pub fn is_empty(&self) -> bool {
        self.diameter.is_empty()
    }
}

/// Full state at one recorded stage (group `/snapshots/<index>`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// Snapshot number, written as a zero-padded decimal of at least 4 digits ("0003").
    pub index: u32,
    /// Vertical stress at the snapshot, Pa.
    pub sigma_v: f64,
    /// Void ratio at the snapshot (solid volume net of overlaps), dimensionless.
    pub void_ratio: f64,
    /// Void ratio with the plain sum of sphere volumes; NaN in older files.
    pub void_ratio_nominal: f64,
    /// Height of the sample, the gap between the platens, m; NaN in older files.
    pub height: f64,
    /// Inner radius of the cylinder, m; NaN in older files.
    pub cylinder_radius: f64,
    /// Time step number at the snapshot.
    pub step: u64,
    /// Simulated time at the snapshot, s.
    pub time: f64,
    /// Particles.
    pub particles: ParticleSnapshot,
    /// Contacts.
    pub contacts: ContactSnapshot,
    /// Size classes.
    pub sizes: SizeClasses,
}

/// Name of snapshot `index` inside `/snapshots`: zero-padded decimal, at least 4 digits.
pub fn snapshot_name(index: u32) -> String {
    format!("{index:04}")
}
