//! Writing and reading the HDF5 files of one simulation (layout: `docs/hdf5-layout.md`).
//!
//! Crash safety: no file that a reader may open is ever modified in place. Each file is
//! written under a temporary name in the same folder, closed, `fsync`ed, renamed over its
//! final name (atomic on POSIX file systems) and the folder is `fsync`ed. A snapshot file is
//! in place before the main file that links to it, so the main file on disk is always
//! complete, and so is every snapshot it refers to.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use hdf5::file::FileCloseDegree;
use hdf5::types::VarLenUnicode;
use hdf5::{Extent, File, Group, H5Type, IndexType, IterationOrder, LinkType, Location};

use super::{
    snapshot_name, BreakageRow, ContactSnapshot, OutputError, ParticleSnapshot, PartnerKind,
    Result, RunInfo, SeriesRow, SizeClasses, Snapshot, Status, DEMBREAK_VERSION, FORMAT,
    FORMAT_VERSION,
};

/// Deflate (zlib) level of every dataset, 0-9.
const DEFLATE_LEVEL: u8 = 4;
/// Target size of one chunk, bytes: the chunk holds `CHUNK_BYTES / row size` rows (at least
/// one, at most the number of rows, and at least one even for an empty dataset).
const CHUNK_BYTES: usize = 256 * 1024;

/// Attaches the path (and what was being done) to the errors of HDF5 and of the file system.
trait At<T> {
    fn at(self, path: &Path, what: &str) -> Result<T>;
}

impl<T> At<T> for hdf5::Result<T> {
    fn at(self, path: &Path, what: &str) -> Result<T> {
        self.map_err(|e| OutputError::new(path, format!("{what}: {e}")))
    }
}

impl<T> At<T> for std::io::Result<T> {
    fn at(self, path: &Path, what: &str) -> Result<T> {
        self.map_err(|e| OutputError::new(path, format!("{what}: {e}")))
    }
}

// ---------------------------------------------------------------------------------------
// Low-level helpers.
// ---------------------------------------------------------------------------------------

/// Creates (truncating) an HDF5 file whose close releases every object in it.
fn create_h5(path: &Path) -> hdf5::Result<File> {
    File::with_options()
        .with_fapl(|p| p.fclose_degree(FileCloseDegree::Strong))
        .create(path)
}

/// Opens an HDF5 file read-only.
fn open_h5(path: &Path) -> hdf5::Result<File> {
    File::with_options()
        .with_fapl(|p| p.fclose_degree(FileCloseDegree::Strong))
        .open(path)
}

/// Writes a scalar variable-length UTF-8 string attribute.
fn put_str(loc: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v = VarLenUnicode::from_str(value)
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e}")))?;
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&v)
}

/// Writes a scalar numeric attribute.
fn put_num<T: H5Type>(loc: &Location, name: &str, value: T) -> hdf5::Result<()> {
    loc.new_attr::<T>().create(name)?.write_scalar(&value)
}

/// Reads a scalar string attribute.
fn get_str(loc: &Location, name: &str) -> hdf5::Result<String> {
    let v: VarLenUnicode = loc.attr(name)?.read_scalar()?;
    Ok(v.as_str().to_owned())
}

/// Reads a scalar f64 attribute added to the layout later: NaN when absent (older files).
fn get_num_or_nan(loc: &Location, name: &str) -> hdf5::Result<f64> {
    if loc.attr_names()?.iter().any(|a| a == name) {
        get_num(loc, name)
    } else {
        Ok(f64::NAN)
    }
}

/// Reads a scalar numeric attribute (converted to `T`).
fn get_num<T: H5Type>(loc: &Location, name: &str) -> hdf5::Result<T> {
    loc.attr(name)?.read_scalar()
}

/// Writes `data` (row-major, `cols` values per row; `cols = 0` for a 1-D dataset) as a
/// chunked, shuffled and deflated dataset with a `units` attribute. The first dimension is
/// unlimited so that empty arrays get a valid chunk shape (>= 1).
fn put_array<T: H5Type>(
    g: &Group,
    name: &str,
    data: &[T],
    cols: usize,
    units: &str,
) -> hdf5::Result<()> {
    let rows = data.len().checked_div(cols).unwrap_or(data.len());
    let row_bytes = std::mem::size_of::<T>() * cols.max(1);
    let chunk_rows = rows.clamp(1, (CHUNK_BYTES / row_bytes).max(1));
    let builder = g.new_dataset::<T>().shuffle().deflate(DEFLATE_LEVEL);
    let ds = if cols == 0 {
        builder
            .chunk([chunk_rows])
            .shape([Extent::resizable(rows)])
            .create(name)?
    } else {
        builder
            .chunk([chunk_rows, cols])
            .shape([Extent::resizable(rows), Extent::fixed(cols)])
            .create(name)?
    };
    if !data.is_empty() {
        ds.write_raw(data)?;
    }
    put_str(&ds, "units", units)
}

/// Writes a 1-D dataset.
fn put_1d<T: H5Type>(g: &Group, name: &str, data: &[T], units: &str) -> hdf5::Result<()> {
    put_array(g, name, data, 0, units)
}

/// Writes an N x C dataset.
fn put_rows<T: H5Type, const C: usize>(
    g: &Group,
    name: &str,
    data: &[[T; C]],
    units: &str,
) -> hdf5::Result<()> {
    put_array(g, name, data.as_flattened(), C, units)
}

/// Reads a 1-D dataset (converted to `T`).
fn get_1d<T: H5Type>(g: &Group, name: &str) -> hdf5::Result<Vec<T>> {
    let ds = g.dataset(name)?;
    let shape = ds.shape();
    if shape.len() != 1 {
        return Err(format!("dataset {name}: expected 1-D, found shape {shape:?}").into());
    }
    if shape[0] == 0 {
        return Ok(Vec::new());
    }
    ds.read_raw()
}

/// Reads an N x C dataset (converted to `T`).
fn get_rows<T: H5Type + Copy + Default, const C: usize>(
    g: &Group,
    name: &str,
) -> hdf5::Result<Vec<[T; C]>> {
    let ds = g.dataset(name)?;
    let shape = ds.shape();
    if shape.len() != 2 || shape[1] != C {
        return Err(format!("dataset {name}: expected shape (N, {C}), found {shape:?}").into());
    }
    if shape[0] == 0 {
        return Ok(Vec::new());
    }
    let flat: Vec<T> = ds.read_raw()?;
    Ok(flat
        .chunks_exact(C)
        .map(|c| {
            let mut row = [T::default(); C];
            row.copy_from_slice(c);
            row
        })
        .collect())
}

/// `fsync`s a file or a folder.
fn sync_path(path: &Path) -> Result<()> {
    fs::File::open(path)
        .and_then(|f| f.sync_all())
        .at(path, "fsync")
}

/// Writes an HDF5 file atomically: `fill` writes the content into `tmp`, which is then
/// closed, synced and renamed to `dest`, and the folder of `dest` is synced.
fn write_atomic(tmp: &Path, dest: &Path, fill: impl FnOnce(&File) -> Result<()>) -> Result<()> {
    if tmp.exists() {
        fs::remove_file(tmp).at(tmp, "removing stale temporary file")?;
    }
    {
        let file = create_h5(tmp).at(tmp, "creating file")?;
        let filled = fill(&file);
        let closed = file.close().at(tmp, "closing file");
        if let Err(e) = filled.and(closed) {
            let _ = fs::remove_file(tmp);
            return Err(e);
        }
    }
    sync_path(tmp)?;
    fs::rename(tmp, dest).at(dest, "renaming the temporary file into place")?;
    let dir = dest.parent().filter(|d| !d.as_os_str().is_empty());
    sync_path(dir.unwrap_or(Path::new(".")))
}

/// Temporary name of `dest`: `.<file name>.tmp` in the same folder.
fn tmp_name(dest: &Path) -> PathBuf {
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    dest.with_file_name(format!(".{name}.tmp"))
}

// ---------------------------------------------------------------------------------------
// Layout writers and readers.
// ---------------------------------------------------------------------------------------

/// Root attributes of the main file.
fn write_root_attrs(
    file: &File,
    info: &RunInfo,
    status: Status,
    message: &str,
    stop_reason: &str,
) -> hdf5::Result<()> {
    put_str(file, "format", FORMAT)?;
    put_num(file, "format_version", FORMAT_VERSION)?;
    put_str(file, "dembreak_version", DEMBREAK_VERSION)?;
    put_str(file, "name", &info.name)?;
    put_str(file, "criterion", &info.criterion)?;
    put_num(file, "seed", info.seed)?;
    put_num(file, "weibull_modulus", info.weibull_modulus)?;
    put_str(file, "config_yaml", &info.config_yaml)?;
    put_str(file, "status", status.as_str())?;
    put_str(file, "status_message", message)?;
    put_str(file, "stop_reason", stop_reason)
}

/// The `/series` group.
fn write_series(file: &File, rows: &[SeriesRow]) -> hdf5::Result<()> {
    let g = file.create_group("series")?;
    let col = |f: fn(&SeriesRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let icol = |f: fn(&SeriesRow) -> u64| rows.iter().map(f).collect::<Vec<u64>>();
    put_1d(&g, "sigma_v", &col(|r| r.sigma_v), "Pa")?;
    put_1d(&g, "void_ratio", &col(|r| r.void_ratio), "1")?;
    put_1d(
        &g,
        "void_ratio_nominal",
        &col(|r| r.void_ratio_nominal),
        "1",
    )?;
    let eq: Vec<u8> = rows.iter().map(|r| u8::from(r.equilibrium)).collect();
    put_1d(&g, "equilibrium", &eq, "1")?;
    put_1d(&g, "axial_strain", &col(|r| r.axial_strain), "1")?;
    put_1d(&g, "n_particles", &icol(|r| r.n_particles), "1")?;
    put_1d(&g, "n_broken", &icol(|r| r.n_broken), "1")?;
    put_1d(&g, "mean_coordination", &col(|r| r.mean_coordination), "1")?;
    put_1d(
        &g,
        "work_per_solid_volume",
        &col(|r| r.work_per_solid_volume),
        "J/m3",
    )?;
    put_1d(&g, "surface_area", &col(|r| r.surface_area), "m2")?;
    put_1d(&g, "time", &col(|r| r.time), "s")?;
    put_1d(&g, "steps", &icol(|r| r.steps), "1")?;
    put_1d(&g, "wall_s", &col(|r| r.wall_s), "s")
}

/// Reads the `/series` group.
fn read_series_group(file: &File) -> hdf5::Result<Vec<SeriesRow>> {
    let g = file.group("series")?;
    let sigma_v: Vec<f64> = get_1d(&g, "sigma_v")?;
    let n = sigma_v.len();
    let f = |name: &str| -> hdf5::Result<Vec<f64>> {
        let v: Vec<f64> = get_1d(&g, name)?;
        if v.len() != n {
            return Err(format!("series/{name}: {} rows, sigma_v has {n}", v.len()).into());
        }
        Ok(v)
    };
    let u = |name: &str| -> hdf5::Result<Vec<u64>> {
        let v: Vec<u64> = get_1d(&g, name)?;
        if v.len() != n {
            return Err(format!("series/{name}: {} rows, sigma_v has {n}", v.len()).into());
        }
        Ok(v)
    };
    let (void_ratio, axial_strain) = (f("void_ratio")?, f("axial_strain")?);
    // Columns added later: absent from older files.
    let void_ratio_nominal = if g.link_exists("void_ratio_nominal") {
        f("void_ratio_nominal")?
    } else {
        vec![f64::NAN; n]
    };
    let equilibrium: Vec<bool> = if g.link_exists("equilibrium") {
        let v: Vec<u8> = get_1d(&g, "equilibrium")?;
        if v.len() != n {
            return Err(format!("series/equilibrium: {} rows, sigma_v has {n}", v.len()).into());
        }
        v.iter().map(|&b| b != 0).collect()
    } else {
        vec![true; n]
    };
    let (n_particles, n_broken) = (u("n_particles")?, u("n_broken")?);
    let mean_coordination = f("mean_coordination")?;
    let work = f("work_per_solid_volume")?;
    let (surface_area, time, steps, wall_s) =
        (f("surface_area")?, f("time")?, u("steps")?, f("wall_s")?);
    Ok((0..n)
        .map(|i| SeriesRow {
            sigma_v: sigma_v[i],
            void_ratio: void_ratio[i],
            void_ratio_nominal: void_ratio_nominal[i],
            equilibrium: equilibrium[i],
            axial_strain: axial_strain[i],
            n_particles: n_particles[i],
            n_broken: n_broken[i],
            mean_coordination: mean_coordination[i],
            work_per_solid_volume: work[i],
            surface_area: surface_area[i],
            time: time[i],
            steps: steps[i],
            wall_s: wall_s[i],
        })
        .collect())
}

/// The `/breakage` group: the breakage record, one 1-D dataset per field of [`BreakageRow`]
/// (`fragments` is N x 2).
fn write_breakage(file: &File, rows: &[BreakageRow]) -> hdf5::Result<()> {
    let g = file.create_group("breakage")?;
    let f = |f: fn(&BreakageRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let u = |f: fn(&BreakageRow) -> u64| rows.iter().map(f).collect::<Vec<u64>>();
    let u32c = |f: fn(&BreakageRow) -> u32| rows.iter().map(f).collect::<Vec<u32>>();
    let u8c = |f: fn(&BreakageRow) -> u8| rows.iter().map(f).collect::<Vec<u8>>();
    put_1d(&g, "stage", &u32c(|r| r.stage), "1")?;
    put_1d(&g, "round", &u32c(|r| r.round), "1")?;
    put_1d(&g, "step", &u(|r| r.step), "1")?;
    put_1d(&g, "time", &f(|r| r.time), "s")?;
    put_1d(&g, "id", &u(|r| r.id), "1")?;
    put_1d(&g, "parent", &u(|r| r.parent), "1")?;
    put_1d(&g, "generation", &u32c(|r| r.generation), "1")?;
    put_1d(&g, "diameter", &f(|r| r.diameter), "m")?;
    put_1d(&g, "char_stress", &f(|r| r.char_stress), "Pa")?;
    put_1d(&g, "strength", &f(|r| r.strength), "Pa")?;
    put_1d(&g, "coordination", &u32c(|r| r.coordination), "1")?;
    put_1d(&g, "fmax", &f(|r| r.fmax), "N")?;
    put_1d(
        &g,
        "fmax_partner_kind",
        &u8c(|r| r.fmax_partner_kind as u8),
        "1",
    )?;
    let partner: Vec<i64> = rows.iter().map(|r| r.fmax_partner).collect();
    put_1d(&g, "fmax_partner", &partner, "1")?;
    put_1d(
        &g,
        "fmax_partner_diameter",
        &f(|r| r.fmax_partner_diameter),
        "m",
    )?;
    put_1d(&g, "sibling_force", &f(|r| r.sibling_force), "N")?;
    put_1d(
        &g,
        "release_active",
        &u8c(|r| u8::from(r.release_active)),
        "1",
    )?;
    put_1d(&g, "sigma_v", &f(|r| r.sigma_v), "Pa")?;
    put_1d(&g, "target", &f(|r| r.target), "Pa")?;
    let frags: Vec<[u64; 2]> = rows.iter().map(|r| r.fragments).collect();
    put_rows(&g, "fragments", &frags, "1")
}

/// Reads the `/breakage` group; an empty record for a file written before it existed.
fn read_breakage_group(file: &File) -> hdf5::Result<Vec<BreakageRow>> {
    if !file.link_exists("breakage") {
        return Ok(Vec::new());
    }
    let g = file.group("breakage")?;
    let id: Vec<u64> = get_1d(&g, "id")?;
    let n = id.len();
    fn col<T: H5Type>(g: &Group, name: &str, n: usize) -> hdf5::Result<Vec<T>> {
        let v: Vec<T> = get_1d(g, name)?;
        if v.len() != n {
            return Err(format!("breakage/{name}: {} rows, id has {n}", v.len()).into());
        }
        Ok(v)
    }
    let stage: Vec<u32> = col(&g, "stage", n)?;
    let round: Vec<u32> = col(&g, "round", n)?;
    let step: Vec<u64> = col(&g, "step", n)?;
    let time: Vec<f64> = col(&g, "time", n)?;
    let parent: Vec<u64> = col(&g, "parent", n)?;
    let generation: Vec<u32> = col(&g, "generation", n)?;
    let diameter: Vec<f64> = col(&g, "diameter", n)?;
    let char_stress: Vec<f64> = col(&g, "char_stress", n)?;
    let strength: Vec<f64> = col(&g, "strength", n)?;
    let coordination: Vec<u32> = col(&g, "coordination", n)?;
    let fmax: Vec<f64> = col(&g, "fmax", n)?;
    let kind: Vec<u8> = col(&g, "fmax_partner_kind", n)?;
    let partner: Vec<i64> = col(&g, "fmax_partner", n)?;
    let partner_d: Vec<f64> = col(&g, "fmax_partner_diameter", n)?;
    let sibling_force: Vec<f64> = col(&g, "sibling_force", n)?;
    let release_active: Vec<u8> = col(&g, "release_active", n)?;
    let sigma_v: Vec<f64> = col(&g, "sigma_v", n)?;
    let target: Vec<f64> = col(&g, "target", n)?;
    let fragments: Vec<[u64; 2]> = get_rows(&g, "fragments")?;
    if fragments.len() != n {
        return Err(format!("breakage/fragments: {} rows, id has {n}", fragments.len()).into());
    }
    (0..n)
        .map(|i| {
            let k = PartnerKind::from_code(kind[i]).ok_or_else(|| {
                hdf5::Error::from(format!(
                    "breakage/fmax_partner_kind: row {i} holds {}, allowed 0-3",
                    kind[i]
                ))
            })?;
            Ok(BreakageRow {
                stage: stage[i],
                round: round[i],
                step: step[i],
                time: time[i],
                id: id[i],
                parent: parent[i],
                generation: generation[i],
                diameter: diameter[i],
                char_stress: char_stress[i],
                strength: strength[i],
                coordination: coordination[i],
                fmax: fmax[i],
                fmax_partner_kind: k,
                fmax_partner: partner[i],
                fmax_partner_diameter: partner_d[i],
                sibling_force: sibling_force[i],
                release_active: release_active[i] != 0,
                sigma_v: sigma_v[i],
                target: target[i],
                fragments: fragments[i],
            })
        })
        .collect()
}

/// Two arrays of a snapshot that must have one row per item but do not.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{array} has {rows} rows, {reference} has {reference_rows}")]
pub struct RowMismatch {
    /// The array (`particles/radius`).
    pub array: String,
    /// Its rows.
    pub rows: usize,
    /// The array that sets the count (`particles/id`).
    pub reference: &'static str,
    /// Its rows.
    pub reference_rows: usize,
}

/// Checks that the arrays of a snapshot have consistent lengths.
fn validate_snapshot(s: &Snapshot) -> std::result::Result<(), RowMismatch> {
    let p = &s.particles;
    let n = p.id.len();
    let lens = [
        ("position", p.position.len()),
        ("radius", p.radius.len()),
        ("velocity", p.velocity.len()),
        ("strength", p.strength.len()),
        ("stress", p.stress.len()),
        ("char_stress", p.char_stress.len()),
        ("coordination", p.coordination.len()),
        ("parent", p.parent.len()),
        ("generation", p.generation.len()),
    ];
    for (name, len) in lens {
        if len != n {
            return Err(RowMismatch {
                array: format!("particles/{name}"),
                rows: len,
                reference: "particles/id",
                reference_rows: n,
            });
        }
    }
    let c = &s.contacts;
    let m = c.pair.len();
    for (name, len) in [
        ("normal_force", c.normal_force.len()),
        ("force", c.force.len()),
        ("overlap", c.overlap.len()),
    ] {
        if len != m {
            return Err(RowMismatch {
                array: format!("contacts/{name}"),
                rows: len,
                reference: "contacts/pair",
                reference_rows: m,
            });
        }
    }
    let z = &s.sizes;
    let k = z.diameter.len();
    for (name, len) in [
        ("count", z.count.len()),
        ("mass_fraction", z.mass_fraction.len()),
        ("mean_coordination", z.mean_coordination.len()),
        ("mean_char_stress", z.mean_char_stress.len()),
        ("mean_strength", z.mean_strength.len()),
    ] {
        if len != k {
            return Err(RowMismatch {
                array: format!("sizes/{name}"),
                rows: len,
                reference: "sizes/diameter",
                reference_rows: k,
            });
        }
    }
    Ok(())
}

/// Writes a snapshot into group `g` (the root of a snapshot file, or `/snapshots/<index>` of
/// a consolidated file).
fn write_snapshot_group(g: &Group, s: &Snapshot) -> hdf5::Result<()> {
    put_num(g, "index", s.index)?;
    put_num(g, "sigma_v", s.sigma_v)?;
    put_num(g, "void_ratio", s.void_ratio)?;
    put_num(g, "void_ratio_nominal", s.void_ratio_nominal)?;
    put_num(g, "height", s.height)?;
    put_num(g, "cylinder_radius", s.cylinder_radius)?;
    put_num(g, "step", s.step)?;
    put_num(g, "time", s.time)?;

    let p = &s.particles;
    let gp = g.create_group("particles")?;
    put_1d(&gp, "id", &p.id, "1")?;
    put_rows(&gp, "position", &p.position, "m")?;
    put_1d(&gp, "radius", &p.radius, "m")?;
    put_rows(&gp, "velocity", &p.velocity, "m/s")?;
    put_1d(&gp, "strength", &p.strength, "Pa")?;
    put_rows(&gp, "stress", &p.stress, "Pa")?;
    put_1d(&gp, "char_stress", &p.char_stress, "Pa")?;
    put_1d(&gp, "coordination", &p.coordination, "1")?;
    put_1d(&gp, "parent", &p.parent, "1")?;
    put_1d(&gp, "generation", &p.generation, "1")?;

    let c = &s.contacts;
    let gc = g.create_group("contacts")?;
    put_rows(&gc, "pair", &c.pair, "1")?;
    put_1d(&gc, "normal_force", &c.normal_force, "N")?;
    put_rows(&gc, "force", &c.force, "N")?;
    put_1d(&gc, "overlap", &c.overlap, "m")?;

    let z = &s.sizes;
    let gz = g.create_group("sizes")?;
    put_1d(&gz, "diameter", &z.diameter, "m")?;
    put_1d(&gz, "count", &z.count, "1")?;
    put_1d(&gz, "mass_fraction", &z.mass_fraction, "1")?;
    put_1d(&gz, "mean_coordination", &z.mean_coordination, "1")?;
    put_1d(&gz, "mean_char_stress", &z.mean_char_stress, "Pa")?;
    put_1d(&gz, "mean_strength", &z.mean_strength, "Pa")
}

/// Reads a snapshot from group `g`.
fn read_snapshot_group(g: &Group) -> hdf5::Result<Snapshot> {
    let gp = g.group("particles")?;
    let particles = ParticleSnapshot {
        id: get_1d(&gp, "id")?,
        position: get_rows(&gp, "position")?,
        radius: get_1d(&gp, "radius")?,
        velocity: get_rows(&gp, "velocity")?,
        strength: get_1d(&gp, "strength")?,
        stress: get_rows(&gp, "stress")?,
        char_stress: get_1d(&gp, "char_stress")?,
        coordination: get_1d(&gp, "coordination")?,
        parent: get_1d(&gp, "parent")?,
        generation: get_1d(&gp, "generation")?,
    };
    let gc = g.group("contacts")?;
    let contacts = ContactSnapshot {
        pair: get_rows(&gc, "pair")?,
        normal_force: get_1d(&gc, "normal_force")?,
        force: get_rows(&gc, "force")?,
        overlap: get_1d(&gc, "overlap")?,
    };
    let gz = g.group("sizes")?;
    let sizes = SizeClasses {
        diameter: get_1d(&gz, "diameter")?,
        count: get_1d(&gz, "count")?,
        mass_fraction: get_1d(&gz, "mass_fraction")?,
        mean_coordination: get_1d(&gz, "mean_coordination")?,
        mean_char_stress: get_1d(&gz, "mean_char_stress")?,
        mean_strength: get_1d(&gz, "mean_strength")?,
    };
    let s = Snapshot {
        index: get_num(g, "index")?,
        sigma_v: get_num(g, "sigma_v")?,
        void_ratio: get_num(g, "void_ratio")?,
        void_ratio_nominal: get_num_or_nan(g, "void_ratio_nominal")?,
        height: get_num_or_nan(g, "height")?,
        cylinder_radius: get_num_or_nan(g, "cylinder_radius")?,
        step: get_num(g, "step")?,
        time: get_num(g, "time")?,
        particles,
        contacts,
        sizes,
    };
    validate_snapshot(&s).map_err(|e| hdf5::Error::from(e.to_string()))?;
    Ok(s)
}

// ---------------------------------------------------------------------------------------
// Public readers.
// ---------------------------------------------------------------------------------------

/// What the main file says about a run, apart from the series and the snapshots' content.
#[derive(Clone, Debug, PartialEq)]
pub struct FileHeader {
    /// The run description.
    pub info: RunInfo,
    /// `format_version` of the file.
    pub format_version: i64,
    /// Version of dembreak that wrote the file.
    pub dembreak_version: String,
    /// State of the run when the file was last written.
    pub status: Status,
    /// Free-text detail of the status (the error of a failed run, ...).
    pub status_message: String,
    /// Why the simulation stopped (empty while running).
    pub stop_reason: String,
    /// Indices of the snapshots the file refers to, ascending.
    pub snapshots: Vec<u32>,
    /// Whether the snapshots are stored inside the file (after
    /// [`SimulationFile::consolidate`]) rather than as external links to the side folder
    /// (true when there are no snapshots).
    pub consolidated: bool,
}

fn read_header_of(file: &File) -> hdf5::Result<FileHeader> {
    let format = get_str(file, "format")?;
    if format != FORMAT {
        return Err(format!("format is {format:?}, expected {FORMAT:?}").into());
    }
    let format_version: i64 = get_num(file, "format_version")?;
    if format_version > FORMAT_VERSION {
        return Err(format!(
            "format_version {format_version} is newer than this dembreak reads ({FORMAT_VERSION})"
        )
        .into());
    }
    let status = get_str(file, "status")?;
    let status = Status::parse(&status).ok_or_else(|| format!("unknown status {status:?}"))?;
    let info = RunInfo {
        name: get_str(file, "name")?,
        criterion: get_str(file, "criterion")?,
        seed: get_num(file, "seed")?,
        weibull_modulus: get_num(file, "weibull_modulus")?,
        config_yaml: get_str(file, "config_yaml")?,
    };
    let links = file
        .group("snapshots")?
        .links(IndexType::Name, IterationOrder::Increasing)?;
    let mut snapshots = Vec::with_capacity(links.len());
    let mut n_hard = 0;
    for (name, link) in &links {
        let index: u32 = name
            .parse()
            .map_err(|_| format!("snapshots/{name}: not a decimal index"))?;
        snapshots.push(index);
        if link.link_type == LinkType::Hard {
            n_hard += 1;
        }
    }
    snapshots.sort_unstable();
    Ok(FileHeader {
        info,
        format_version,
        dembreak_version: get_str(file, "dembreak_version")?,
        status,
        status_message: get_str(file, "status_message")?,
        stop_reason: get_str(file, "stop_reason")?,
        snapshots,
        consolidated: n_hard == links.len(),
    })
}

/// Reads the root attributes and the list of snapshots of a main file (linked or
/// consolidated).
pub fn read_header(path: &Path) -> Result<FileHeader> {
    let file = open_h5(path).at(path, "opening")?;
    read_header_of(&file).at(path, "reading the root attributes")
}

/// Reads `/series` of a main file: one [`SeriesRow`] per recorded stage.
pub fn read_series(path: &Path) -> Result<Vec<SeriesRow>> {
    let file = open_h5(path).at(path, "opening")?;
    read_series_group(&file).at(path, "reading /series")
}

/// Reads snapshot `index` of a main file, following the external link of a running (not yet
/// consolidated) run.
pub fn read_snapshot(path: &Path, index: u32) -> Result<Snapshot> {
    let file = open_h5(path).at(path, "opening")?;
    let name = format!("snapshots/{}", snapshot_name(index));
    let g = file.group(&name).at(path, &format!("opening {name}"))?;
    let s = read_snapshot_group(&g).at(path, &format!("reading {name}"))?;
    if s.index != index {
        return Err(OutputError::new(
            path,
            format!("{name} holds snapshot index {}", s.index),
        ));
    }
    Ok(s)
}

/// Reads the breakage record `/breakage` of a main file (empty for a file written before
/// the record existed).
pub fn read_breakage(path: &Path) -> Result<Vec<BreakageRow>> {
    let file = open_h5(path).at(path, "opening")?;
    read_breakage_group(&file).at(path, "reading /breakage")
}

/// Reads a standalone snapshot file (`<name>.h5.d/snap-<index>.h5`).
pub fn read_snapshot_file(path: &Path) -> Result<Snapshot> {
    let file = open_h5(path).at(path, "opening")?;
    read_snapshot_group(&file).at(path, "reading the snapshot")
}

// ---------------------------------------------------------------------------------------
// Writer.
// ---------------------------------------------------------------------------------------

/// The output of one simulation in progress: main file `<dir>/<name>.h5`, snapshots in the
/// side folder `<dir>/<name>.h5.d/snap-<index>.h5` until [`SimulationFile::consolidate`].
///
/// It keeps the last series and status in memory so that each write can rewrite the main
/// file whole (it is small: root attributes, the series and one link per snapshot).
#[derive(Clone, Debug)]
pub struct SimulationFile {
    dir: PathBuf,
    info: RunInfo,
    series: Vec<SeriesRow>,
    breakage: Vec<BreakageRow>,
    status: Status,
    status_message: String,
    stop_reason: String,
    snapshots: BTreeSet<u32>,
}

fn check_name(dir: &Path, name: &str) -> Result<()> {
    let bad = name.is_empty()
        || name == "."
        || name == ".."
        || name.contains('/')
        || name.contains('\\')
        || name.contains('\0');
    if bad {
        return Err(OutputError::new(
            dir,
            format!("invalid simulation name {name:?} (must be a plain file name)"),
        ));
    }
    Ok(())
}

impl SimulationFile {
    /// Starts a fresh run: writes `<dir>/<name>.h5` with status "running", no series rows and
    /// no snapshots, replacing any previous file of that name and its side folder. Creates
    /// `dir` if needed.
    pub fn create(dir: &Path, info: RunInfo) -> Result<Self> {
        check_name(dir, &info.name)?;
        fs::create_dir_all(dir).at(dir, "creating the output folder")?;
        let sim = Self {
            dir: dir.to_path_buf(),
            info,
            series: Vec::new(),
            breakage: Vec::new(),
            status: Status::Running,
            status_message: String::new(),
            stop_reason: String::new(),
            snapshots: BTreeSet::new(),
        };
        // The new main file (no links) first, so that a crash never leaves an old main file
        // whose snapshots were already deleted.
        sim.rewrite_main()?;
        let side = sim.side_dir();
        if side.exists() {
            fs::remove_dir_all(&side).at(&side, "removing the previous side folder")?;
        }
        Ok(sim)
    }

    /// Reopens the run of main file `path` to continue it (resume): reads the run
    /// description, the series, the status and the snapshot list, and removes temporary files
    /// left by an interrupted write. Snapshot files in the side folder that the main file
    /// does not refer to are ignored (a later snapshot of the same index replaces them).
    ///
    /// Fails for a consolidated file (a finished run).
    pub fn open_existing(path: &Path) -> Result<Self> {
        let header = read_header(path)?;
        if header.consolidated && !header.snapshots.is_empty() {
            return Err(OutputError::new(
                path,
                "the run is consolidated (finished); it cannot be continued",
            ));
        }
        let series = read_series(path)?;
        let breakage = read_breakage(path)?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let expected = format!("{}.h5", header.info.name);
        let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned());
        if file_name.as_deref() != Some(expected.as_str()) {
            return Err(OutputError::new(
                path,
                format!("file name does not match the run name (expected {expected})"),
            ));
        }
        let sim = Self {
            dir,
            info: header.info,
            series,
            breakage,
            status: header.status,
            status_message: header.status_message,
            stop_reason: header.stop_reason,
            snapshots: header.snapshots.into_iter().collect(),
        };
        sim.remove_temporaries()?;
        Ok(sim)
    }

    /// Removes the temporary files of interrupted writes (main and snapshots).
    fn remove_temporaries(&self) -> Result<()> {
        let main_tmp = tmp_name(&self.main_path());
        if main_tmp.exists() {
            fs::remove_file(&main_tmp).at(&main_tmp, "removing a temporary file")?;
        }
        let side = self.side_dir();
        if side.is_dir() {
            for entry in fs::read_dir(&side).at(&side, "listing")? {
                let entry = entry.at(&side, "listing")?;
                let name = entry.file_name().to_string_lossy().into_owned();
                if name.starts_with(".snap-") && name.ends_with(".tmp") {
                    let p = entry.path();
                    fs::remove_file(&p).at(&p, "removing a temporary file")?;
                }
            }
        }
        Ok(())
    }

    /// The main file, `<dir>/<name>.h5`.
    pub fn main_path(&self) -> PathBuf {
        self.dir.join(format!("{}.h5", self.info.name))
    }

    /// The side folder of the snapshots, `<dir>/<name>.h5.d`.
    pub fn side_dir(&self) -> PathBuf {
        self.dir.join(format!("{}.h5.d", self.info.name))
    }

    /// Path of the file of snapshot `index`, `<dir>/<name>.h5.d/snap-<index>.h5`.
    pub fn snapshot_path(&self, index: u32) -> PathBuf {
        self.side_dir()
            .join(format!("snap-{}.h5", snapshot_name(index)))
    }

    /// File name of snapshot `index` relative to the main file's folder, as stored in the
    /// external link.
    fn snapshot_link_target(&self, index: u32) -> String {
        format!("{}.h5.d/snap-{}.h5", self.info.name, snapshot_name(index))
    }

    /// Replaces the scene recorded in the root attribute `config_yaml` (from the next write
    /// of the main file on): an extended campaign continues under new stop limits.
    pub fn set_config_yaml(&mut self, yaml: &str) {
        self.info.config_yaml = yaml.to_owned();
    }

    /// The run description.
    pub fn info(&self) -> &RunInfo {
        &self.info
    }

    /// The series as last written.
    pub fn series(&self) -> &[SeriesRow] {
        &self.series
    }

    /// The breakage record as last written (or set).
    pub fn breakage(&self) -> &[BreakageRow] {
        &self.breakage
    }

    /// Replaces the breakage record, written with the main file from its next write on
    /// ([`SimulationFile::write_main`], a snapshot, [`SimulationFile::consolidate`]).
    pub fn set_breakage(&mut self, rows: &[BreakageRow]) {
        self.breakage.clear();
        self.breakage.extend_from_slice(rows);
    }

    /// The status as last written.
    pub fn status(&self) -> Status {
        self.status
    }

    /// Indices of the snapshots written so far, ascending.
    pub fn snapshot_indices(&self) -> Vec<u32> {
        self.snapshots.iter().copied().collect()
    }

    /// Writes snapshot `s` to its own file (atomically; a snapshot of the same index is
    /// replaced), then rewrites the main file, with the series and status of the last
    /// [`SimulationFile::write_main`], so that it links to the new snapshot.
    pub fn write_snapshot(&mut self, s: &Snapshot) -> Result<()> {
        let dest = self.snapshot_path(s.index);
        validate_snapshot(s).map_err(|e| OutputError::new(&dest, e.to_string()))?;
        let side = self.side_dir();
        fs::create_dir_all(&side).at(&side, "creating the side folder")?;
        write_atomic(&tmp_name(&dest), &dest, |file| {
            write_snapshot_group(file, s).at(&dest, "writing the snapshot")
        })?;
        self.snapshots.insert(s.index);
        self.rewrite_main()
    }

    /// Rewrites the main file (atomically) with the whole series `rows`, the status, its
    /// message and the stop reason, and links to every snapshot written so far.
    pub fn write_main(
        &mut self,
        rows: &[SeriesRow],
        status: Status,
        message: &str,
        stop_reason: &str,
    ) -> Result<()> {
        self.series.clear();
        self.series.extend_from_slice(rows);
        self.status = status;
        self.status_message = message.to_owned();
        self.stop_reason = stop_reason.to_owned();
        self.rewrite_main()
    }

    fn rewrite_main(&self) -> Result<()> {
        let dest = self.main_path();
        write_atomic(&tmp_name(&dest), &dest, |file| {
            self.write_main_body(file)
                .at(&dest, "writing the main file")?;
            let g = file
                .create_group("snapshots")
                .at(&dest, "creating /snapshots")?;
            for &index in &self.snapshots {
                g.link_external(
                    &self.snapshot_link_target(index),
                    "/",
                    &snapshot_name(index),
                )
                .at(&dest, "linking a snapshot")?;
            }
            Ok(())
        })
    }

    fn write_main_body(&self, file: &File) -> hdf5::Result<()> {
        write_root_attrs(
            file,
            &self.info,
            self.status,
            &self.status_message,
            &self.stop_reason,
        )?;
        write_series(file, &self.series)?;
        write_breakage(file, &self.breakage)
    }

    /// Turns the run into one self-contained main file: writes (atomically) the root
    /// attributes, the series and every snapshot copied in as a group `/snapshots/<index>`,
    /// then removes the side folder. Returns the main file's path. Call it after the final
    /// [`SimulationFile::write_main`] (status "done", "failed" or "interrupted").
    ///
    /// A crash in between leaves either the linked layout or the consolidated file (with, at
    /// worst, a stale side folder that nothing refers to).
    pub fn consolidate(self) -> Result<PathBuf> {
        let dest = self.main_path();
        write_atomic(&tmp_name(&dest), &dest, |file| {
            self.write_main_body(file)
                .at(&dest, "writing the main file")?;
            let g = file
                .create_group("snapshots")
                .at(&dest, "creating /snapshots")?;
            for &index in &self.snapshots {
                let snap = read_snapshot_file(&self.snapshot_path(index))?;
                let name = snapshot_name(index);
                let gs = g
                    .create_group(&name)
                    .at(&dest, "creating a snapshot group")?;
                write_snapshot_group(&gs, &snap).at(&dest, &format!("copying snapshot {name}"))?;
            }
            Ok(())
        })?;
        let side = self.side_dir();
        if side.exists() {
            fs::remove_dir_all(&side).at(&side, "removing the side folder")?;
        }
        Ok(dest)
    }
}
