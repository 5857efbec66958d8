//! The ParaView file of a simulation: `<name>.vtkhdf`, a temporal VTKHDF PolyData (VTKHDF
//! 2.0, read natively by VTK 9.3+ and ParaView 5.12+, and by h5py) made from the simulation's
//! HDF5 file (`docs/hdf5-layout.md`), one time step per snapshot. Layout and choices:
//! `docs/hdf5-layout.md` ("ParaView file") and `docs/paraview.md`.
//!
//! Each time step s is one PolyData with, in this order,
//! - points: the N particle centres, then one point per particle-wall contact (the particle
//!   centre projected on the wall), then the outlines of the two platens (two rings of
//!   [`RING_POINTS`] points of the cylinder's radius, at z = 0 and at the top platen);
//! - cells: N vertices (the particles), M lines (the contacts: particle to particle, particle
//!   to its point on the wall), 2 polygons (the platens);
//! - point data: the particle arrays (radius, velocity, stress tensor, char_stress, strength,
//!   char_stress / strength, generation, coordination, id) with neutral values (0, NaN) on the
//!   other points, and `kind`;
//! - cell data: `normal_force`, `force`, `overlap` of the contacts (NaN on the other cells)
//!   and `kind`.
//!
//! Invariants: the first N points and the first N point-data rows of step s are the N
//! particles of snapshot s in file order, with the snapshot's values bit for bit; the lines
//! are the snapshot's contacts in file order. The file is written to a temporary name and
//! renamed into place (a reader sees the old file or the new one, whole). It is made from
//! what the HDF5 file references, so for a killed run it holds every finished snapshot.

use super::{read_header, read_snapshot, wall_index_of, OutputError, Result, Snapshot};
use hdf5::types::FixedAscii;
use hdf5::{File, Group, H5Type};
use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Points on each platen outline (a regular polygon inscribed in the cylinder).
pub const RING_POINTS: usize = 48;
/// `kind` of a point or cell: a particle (point, vertex cell).
pub const KIND_PARTICLE: u8 = 0;
/// `kind` of a line: a contact between two particles.
pub const KIND_PARTICLE_CONTACT: u8 = 1;
/// `kind` of a point or line: a particle-wall contact (the point is on the wall).
pub const KIND_WALL_CONTACT: u8 = 2;
/// `kind` of a point or polygon: a wall (the platen outlines).
pub const KIND_WALL: u8 = 3;

/// Wall positions at a snapshot, from the HDF5 file: the bottom platen is the plane z = 0
/// (fixed), the top platen at z = H, the snapshot's `height` attribute, the cylinder of the
/// snapshot's `cylinder_radius` about the z axis. Files written before those attributes
/// existed give H = V_s (1 + e) / A from their void ratio (then the nominal one, V_s the sum of
/// sphere volumes, A the cross-section) and the scene's radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walls {
    /// z of the bottom platen, m.
    pub bottom_z: f64,
    /// z of the top platen, m.
    pub top_z: f64,
    /// Cylinder radius, m.
    pub radius: f64,
}

/// The walls of snapshot `s` of a scene with cylinder radius `radius` (used when the
/// snapshot does not record its own).
pub fn walls_of(s: &Snapshot, radius: f64) -> Walls {
    let radius = if s.cylinder_radius.is_finite() {
        s.cylinder_radius
    } else {
        radius
    };
    let top_z = if s.height.is_finite() {
        s.height
    } else {
        let vs: f64 = s
            .particles
            .radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
            .sum();
        vs * (1.0 + s.void_ratio) / (std::f64::consts::PI * radius * radius)
    };
    Walls {
        bottom_z: 0.0,
        top_z,
        radius,
    }
}

/// The cells of one topology (vertices, lines, ...) of one step: (point indices, count).
type Cells = Vec<(Vec<i64>, usize)>;

/// One time step's PolyData, flattened.
#[derive(Default)]
struct Step {
    points: Vec<f64>,
    verts: Vec<i64>,
    lines: Vec<i64>,
    polys: Cells,
    pd_f64: Vec<(&'static str, usize, Vec<f64>)>,
    pd_u32: Vec<(&'static str, Vec<u32>)>,
    pd_u64: Vec<(&'static str, Vec<u64>)>,
    pd_kind: Vec<u8>,
    cd_f64: Vec<(&'static str, usize, Vec<f64>)>,
    cd_kind: Vec<u8>,
}

/// The PolyData of one snapshot.
fn step_of(s: &Snapshot, w: &Walls) -> Step {
    let p = &s.particles;
    let n = p.len();
    let index: HashMap<u64, usize> = p.id.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let mut points: Vec<[f64; 3]> = p.position.clone();
    let mut lines = Vec::new();
    let mut line_kind = Vec::new();
    for pair in &s.contacts.pair {
        let i = index.get(&(pair[0] as u64)).copied().unwrap_or(0);
        match wall_index_of(pair[1]) {
            None => {
                let j = index.get(&(pair[1] as u64)).copied().unwrap_or(i);
                lines.push([i as i64, j as i64]);
                line_kind.push(KIND_PARTICLE_CONTACT);
            }
            Some(wall) => {
                let [x, y, z] = p.position.get(i).copied().unwrap_or([0.0; 3]);
                let q = match wall {
                    0 => [x, y, w.bottom_z],
                    1 => [x, y, w.top_z],
                    _ => {
                        let r = (x * x + y * y).sqrt();
                        if r > 0.0 {
                            [x * w.radius / r, y * w.radius / r, z]
                        } else {
                            [w.radius, 0.0, z]
                        }
                    }
                };
                lines.push([i as i64, points.len() as i64]);
                points.push(q);
                line_kind.push(KIND_WALL_CONTACT);
            }
        }
    }
    let n_wall_points = points.len() - n;
    let ring0 = points.len();
    for z in [w.bottom_z, w.top_z] {
        for k in 0..RING_POINTS {
            let a = 2.0 * std::f64::consts::PI * k as f64 / RING_POINTS as f64;
            points.push([w.radius * a.cos(), w.radius * a.sin(), z]);
        }
    }
    let total = points.len();
    let extra = total - n;
    let pad = |v: &[f64], fill: f64| {
        let mut out = v.to_vec();
        out.resize(total, fill);
        out
    };
    let pad3 = |v: &[[f64; 3]]| {
        let mut out = v.as_flattened().to_vec();
        out.resize(total * 3, 0.0);
        out
    };
    // The stress tensor as VTK's 9 components (row-major xx xy xz yx yy yz zx zy zz).
    let mut stress = Vec::with_capacity(total * 9);
    for t in &p.stress {
        let [xx, xy, xz, yy, yz, zz] = *t;
        stress.extend_from_slice(&[xx, xy, xz, xy, yy, yz, xz, yz, zz]);
    }
    stress.resize(total * 9, 0.0);
    let ratio: Vec<f64> = p
        .char_stress
        .iter()
        .zip(&p.strength)
        .map(|(c, s)| c / s)
        .collect();
    let mut kind = vec![KIND_PARTICLE; n];
    kind.extend(std::iter::repeat_n(KIND_WALL_CONTACT, n_wall_points));
    kind.extend(std::iter::repeat_n(KIND_WALL, extra - n_wall_points));
    let u32pad = |v: &[u32]| {
        let mut out = v.to_vec();
        out.resize(total, 0);
        out
    };
    let generation = u32pad(&p.generation);
    let coordination = u32pad(&p.coordination);
    let mut ids = p.id.clone();
    ids.resize(total, u64::MAX);
    // Cells: vertices, lines, polygons (VTK's order for cell data).
    let m = lines.len();
    let ncells = n + m + 2;
    let cpad = |v: &[f64], comps: usize| {
        let mut out = vec![f64::NAN; n * comps];
        out.extend_from_slice(v);
        out.resize(ncells * comps, f64::NAN);
        out
    };
    let mut cd_kind = vec![KIND_PARTICLE; n];
    cd_kind.extend(line_kind);
    cd_kind.extend([KIND_WALL, KIND_WALL]);
    let ring = |k: usize| -> Vec<i64> {
        (0..RING_POINTS)
            .map(|j| (ring0 + k * RING_POINTS + j) as i64)
            .collect()
    };
    Step {
        points: points.as_flattened().to_vec(),
        verts: (0..n as i64).collect(),
        lines: lines.as_flattened().to_vec(),
        polys: vec![(ring(0), RING_POINTS), (ring(1), RING_POINTS)],
        pd_f64: vec![
            ("radius", 1, pad(&p.radius, 0.0)),
            ("velocity", 3, pad3(&p.velocity)),
            ("stress", 9, stress),
            ("char_stress", 1, pad(&p.char_stress, f64::NAN)),
            ("strength", 1, pad(&p.strength, f64::NAN)),
            ("stress_ratio", 1, pad(&ratio, f64::NAN)),
        ],
        pd_u32: vec![("generation", generation), ("coordination", coordination)],
        pd_u64: vec![("id", ids)],
        pd_kind: kind,
        cd_f64: vec![
            ("normal_force", 1, cpad(&s.contacts.normal_force, 1)),
            ("force", 3, cpad(s.contacts.force.as_flattened(), 3)),
            ("overlap", 1, cpad(&s.contacts.overlap, 1)),
        ],
        cd_kind,
    }
}

fn h5err<'a>(path: &'a Path, what: &'a str) -> impl Fn(hdf5::Error) -> OutputError + 'a {
    move |e| OutputError::new(path, format!("{what}: {e}"))
}

/// Writes a dataset of `rows` x `cols` (`cols` 0: 1-D); a non-empty one chunked (about
/// 256 KiB per chunk) with shuffle and deflate (level 4), which VTK reads as any other.
fn put<T: H5Type>(g: &Group, name: &str, data: &[T], cols: usize) -> hdf5::Result<()> {
    let rows = data.len().checked_div(cols).unwrap_or(data.len());
    let mut b = g.new_dataset::<T>();
    if rows > 0 {
        let row_bytes = std::mem::size_of::<T>() * cols.max(1);
        let chunk = rows.clamp(1, (256 * 1024 / row_bytes).max(1));
        b = if cols == 0 {
            b.chunk([chunk])
        } else {
            b.chunk([chunk, cols])
        }
        .shuffle()
        .deflate(4);
    }
    let ds = if cols == 0 {
        b.shape([rows]).create(name)?
    } else {
        b.shape([rows, cols]).create(name)?
    };
    if !data.is_empty() {
        ds.write_raw(data)?;
    }
    Ok(())
}

/// Offsets of the concatenated per-step arrays: 0, then the running sums.
fn starts(sizes: impl Iterator<Item = usize>) -> Vec<i64> {
    let mut out = Vec::new();
    let mut acc = 0i64;
    for s in sizes {
        out.push(acc);
        acc += s as i64;
    }
    out
}

fn write_topology(root: &Group, name: &str, cells: &[Vec<(Vec<i64>, usize)>]) -> hdf5::Result<()> {
    let g = root.create_group(name)?;
    let mut n_cells = Vec::new();
    let mut n_ids = Vec::new();
    let mut offsets = Vec::new();
    let mut conn = Vec::new();
    for step in cells {
        n_cells.push(step.len() as i64);
        let mut o = 0i64;
        offsets.push(0);
        let mut ids = 0;
        for (c, len) in step {
            conn.extend_from_slice(c);
            o += *len as i64;
            ids += *len;
            offsets.push(o);
        }
        n_ids.push(ids as i64);
    }
    put(&g, "NumberOfCells", &n_cells, 0)?;
    put(&g, "NumberOfConnectivityIds", &n_ids, 0)?;
    put(&g, "Offsets", &offsets, 0)?;
    put(&g, "Connectivity", &conn, 0)
}

fn write_file(file: &File, steps: &[Step], times: &[f64]) -> hdf5::Result<()> {
    let root = file.create_group("VTKHDF")?;
    root.new_attr::<i64>()
        .shape([2])
        .create("Version")?
        .write(&[2i64, 0])?;
    let ty = FixedAscii::<8>::from_ascii(b"PolyData").map_err(|e| e.to_string())?;
    root.new_attr::<FixedAscii<8>>()
        .create("Type")?
        .write_scalar(&ty)?;
    let ns = steps.len();
    let npts: Vec<usize> = steps.iter().map(|s| s.points.len() / 3).collect();
    put(
        &root,
        "NumberOfPoints",
        &npts.iter().map(|&x| x as i64).collect::<Vec<_>>(),
        0,
    )?;
    let pts: Vec<f64> = steps
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .collect();
    put(&root, "Points", &pts, 3)?;
    let as_cells = |f: fn(&Step) -> Cells| steps.iter().map(f).collect::<Vec<_>>();
    let verts = as_cells(|s| s.verts.iter().map(|&v| (vec![v], 1)).collect());
    let lines = as_cells(|s| s.lines.chunks(2).map(|c| (c.to_vec(), 2)).collect());
    let polys = as_cells(|s| s.polys.clone());
    let strips = as_cells(|_| Vec::new());
    let topo = [&verts, &lines, &polys, &strips];
    for (name, cells) in ["Vertices", "Lines", "Polygons", "Strips"].iter().zip(topo) {
        write_topology(&root, name, cells)?;
    }
    // Point and cell data, concatenated over the steps.
    let pd = root.create_group("PointData")?;
    let cd = root.create_group("CellData")?;
    let first = &steps[0];
    for (k, (name, comps, _)) in first.pd_f64.iter().enumerate() {
        let v: Vec<f64> = steps
            .iter()
            .flat_map(|s| s.pd_f64[k].2.iter().copied())
            .collect();
        put(&pd, name, &v, if *comps == 1 { 0 } else { *comps })?;
    }
    for (k, (name, _)) in first.pd_u32.iter().enumerate() {
        let v: Vec<u32> = steps
            .iter()
            .flat_map(|s| s.pd_u32[k].1.iter().copied())
            .collect();
        put(&pd, name, &v, 0)?;
    }
    for (k, (name, _)) in first.pd_u64.iter().enumerate() {
        let v: Vec<u64> = steps
            .iter()
            .flat_map(|s| s.pd_u64[k].1.iter().copied())
            .collect();
        put(&pd, name, &v, 0)?;
    }
    let v: Vec<u8> = steps
        .iter()
        .flat_map(|s| s.pd_kind.iter().copied())
        .collect();
    put(&pd, "kind", &v, 0)?;
    for (k, (name, comps, _)) in first.cd_f64.iter().enumerate() {
        let v: Vec<f64> = steps
            .iter()
            .flat_map(|s| s.cd_f64[k].2.iter().copied())
            .collect();
        put(&cd, name, &v, if *comps == 1 { 0 } else { *comps })?;
    }
    let v: Vec<u8> = steps
        .iter()
        .flat_map(|s| s.cd_kind.iter().copied())
        .collect();
    put(&cd, "kind", &v, 0)?;

    // Steps: where each time step's part starts in every concatenated array.
    let st = root.create_group("Steps")?;
    st.new_attr::<i64>()
        .create("NSteps")?
        .write_scalar(&(ns as i64))?;
    put(&st, "Values", times, 0)?;
    let idx: Vec<i64> = (0..ns as i64).collect();
    put(&st, "PartOffsets", &idx, 0)?;
    put(&st, "NumberOfParts", &vec![1i64; ns], 0)?;
    let point_off = starts(npts.iter().copied());
    put(&st, "PointOffsets", &point_off, 0)?;
    let cell_counts = |s: &Step| [s.verts.len(), s.lines.len() / 2, s.polys.len(), 0];
    let id_counts = |s: &Step| {
        [
            s.verts.len(),
            s.lines.len(),
            s.polys.iter().map(|p| p.1).sum(),
            0,
        ]
    };
    let mut cell_off = vec![0i64; ns * 4];
    let mut id_off = vec![0i64; ns * 4];
    for t in 0..4 {
        let c = starts(steps.iter().map(|s| cell_counts(s)[t]));
        let i = starts(steps.iter().map(|s| id_counts(s)[t]));
        for k in 0..ns {
            cell_off[k * 4 + t] = c[k];
            id_off[k * 4 + t] = i[k];
        }
    }
    put(&st, "CellOffsets", &cell_off, 4)?;
    put(&st, "ConnectivityIdOffsets", &id_off, 4)?;
    let pdo = st.create_group("PointDataOffsets")?;
    let cdo = st.create_group("CellDataOffsets")?;
    let names_p = first
        .pd_f64
        .iter()
        .map(|x| x.0)
        .chain(first.pd_u32.iter().map(|x| x.0))
        .chain(first.pd_u64.iter().map(|x| x.0))
        .chain(["kind"]);
    for name in names_p {
        put(&pdo, name, &point_off, 0)?;
    }
    let cells_total = starts(steps.iter().map(|s| cell_counts(s).iter().sum()));
    for name in first.cd_f64.iter().map(|x| x.0).chain(["kind"]) {
        put(&cdo, name, &cells_total, 0)?;
    }
    Ok(())
}

/// Path of the ParaView file of the HDF5 file `h5`: `<name>.vtkhdf` beside it.
pub fn vtkhdf_path(h5: &Path) -> PathBuf {
    h5.with_extension("vtkhdf")
}

/// Writes the ParaView file of the simulation file `h5` (finished or not) to
/// [`vtkhdf_path`]`(h5)`, through a temporary file renamed into place. Returns its path and
/// the number of time steps (snapshots). `radius` is the cylinder radius of the scene, m,
/// for the snapshots that do not record their own ([`walls_of`]); the caller reads it from
/// the scene (this module does not know the scene's settings). A file without snapshots, or
/// whose snapshots have no particle arrays (`output.particles: false`), gets no ParaView file
/// (error).
pub fn export(h5: &Path, radius: f64) -> Result<(PathBuf, usize)> {
    let header = read_header(h5)?;
    let mut steps = Vec::new();
    let mut times = Vec::new();
    for &i in &header.snapshots {
        let s = read_snapshot(h5, i)?;
        if s.particles.is_empty() && s.sizes.count.iter().sum::<u64>() > 0 {
            return Err(OutputError::new(
                h5,
                "its snapshots have no particle arrays (output.particles: false): nothing to \
                 show in ParaView",
            ));
        }
        steps.push(step_of(&s, &walls_of(&s, radius)));
        times.push(s.time);
    }
    if steps.is_empty() {
        return Err(OutputError::new(h5, "no snapshot yet: nothing to export"));
    }
    // Time values must increase; fall back to the snapshot numbers if they do not.
    if !times.windows(2).all(|w| w[1] > w[0]) {
        times = header.snapshots.iter().map(|&i| i as f64).collect();
    }
    let dest = vtkhdf_path(h5);
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dest.with_file_name(format!(".{name}.tmp"));
    let _ = fs::remove_file(&tmp);
    {
        let file = File::create(&tmp).map_err(h5err(&tmp, "creating"))?;
        let r = write_file(&file, &steps, &times).map_err(h5err(&tmp, "writing VTKHDF"));
        let c = file.close().map_err(h5err(&tmp, "closing"));
        if let Err(e) = r.and(c) {
            let _ = fs::remove_file(&tmp);
            return Err(e);
        }
    }
    fs::File::open(&tmp)
        .and_then(|f| f.sync_all())
        .and_then(|()| fs::rename(&tmp, &dest))
        .map_err(|e| OutputError::new(&dest, format!("renaming into place: {e}")))?;
    Ok((dest, steps.len()))
}
