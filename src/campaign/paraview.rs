//! The ParaView files (`<name>.vtkhdf`) of a folder's simulations: the half of the export
//! that knows the scene. The writer, [`crate::io::vtkhdf`], takes the cylinder radius as a
//! plain value; here it is read, with whether the snapshots hold particle arrays
//! (`output.particles`), from the scene each simulation file records (its `config_yaml`, a
//! [`SceneConfig`]).
//!
//! Invariants: a ParaView file is made from what its HDF5 file references (for a running or
//! killed simulation, every finished snapshot), through a temporary file renamed into place;
//! in a folder, a file that cannot be exported does not keep the others from being written.

use crate::error::Error;
use crate::io::{self, OutputError};
use crate::oedometer::SceneConfig;
use std::fs;
use std::path::{Path, PathBuf};

/// Writes the ParaView file (`<name>.vtkhdf`, [`io::vtkhdf`]) of the finished simulation file
/// `h5`, when it has snapshots with particle arrays (otherwise there is nothing to show).
pub fn export_paraview(h5: &Path) -> Result<(), Error> {
    let header = io::read_header(h5)?;
    let scene = serde_yaml::from_str::<SceneConfig>(&header.info.config_yaml).ok();
    let Some(scene) = scene.filter(|c| c.output.particles) else {
        return Ok(());
    };
    if header.snapshots.is_empty() {
        return Ok(());
    }
    io::vtkhdf::export(h5, scene.sample.cylinder_diameter / 2.0)
        .map(|_| ())
        .map_err(|e| Error::input(format!("ParaView file: {e}")))
}

/// Writes the ParaView file of the simulation file `h5` (finished or not) with the cylinder
/// radius of the scene it records ([`io::vtkhdf::export`]): its path and number of time
/// steps.
pub fn export_file(h5: &Path) -> Result<(PathBuf, usize), OutputError> {
    let header = io::read_header(h5)?;
    let scene: SceneConfig = serde_yaml::from_str(&header.info.config_yaml)
        .map_err(|e| OutputError::new(h5, format!("config_yaml: {e}")))?;
    io::vtkhdf::export(h5, scene.sample.cylinder_diameter / 2.0)
}

/// What [`export_folder`] did: the ParaView files written, with their time-step counts, and
/// the messages of the simulation files that could not be exported.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExportReport {
    /// `(path of the .vtkhdf file, number of time steps)`, in file-name order.
    pub written: Vec<(PathBuf, usize)>,
    /// One message per simulation file that failed.
    pub failed: Vec<String>,
}

/// `dembreak export DIR`: writes the ParaView file of every `*.h5` simulation file of `DIR`
/// (a campaign folder or a `dembreak sim --out` folder). A folder without simulation files is
/// an error; a file that fails is listed in the report and the others are still written.
pub fn export_folder(dir: &Path) -> Result<ExportReport, Error> {
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "h5"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Error::input(format!(
            "{}: no simulation files (*.h5)",
            dir.display()
        )));
    }
    let mut report = ExportReport::default();
    for h5 in &files {
        match export_file(h5) {
            Ok(w) => report.written.push(w),
            Err(e) => report.failed.push(e.to_string()),
        }
    }
    Ok(report)
}
