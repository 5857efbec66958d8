//! Broad phase: a hierarchical grid that lists every pair of spheres closer than
//! r_i + r_j + skin.
//!
//! Level l has cubic cells of edge h_l = h_0 2^l with h_0 = 2 r_min + skin; a sphere lives
//! on the lowest level whose cells are at least 2 r + skin wide. Each sphere searches its
//! own level (the 27-cell neighbourhood, partners with a higher slot only) and every higher
//! level (a box of half-width r + r_max(level) + skin, which spans 3 or 4 cells per axis),
//! so a pair is found exactly once, from its smaller member, and the cost per sphere is about
//! 27 cells per level whatever the size ratio. A single grid sized to the largest grain would
//! instead put (d_max / d_min)^3 fines in a cell.
//!
//! Cells are stored densely per level (a counting sort over the bounding box of the
//! particles), and the cells of one grid row are contiguous, so a search visits one
//! contiguous run of particle slots per row.

use super::pairs::PairKey;
use crate::math::Vec3;
use rayon::prelude::*;

/// Particles per parallel task of the search; fixed so results never depend on threads.
const SEARCH_CHUNK: usize = 512;
/// Largest number of cells one level may hold; coarser cells are used beyond it.
const MAX_CELLS_PER_LEVEL: usize = 1 << 25;
/// Most cells per particle of a level (a dense monodisperse packing has about 1-2 cells of
/// 2 r + skin per grain, so this never enlarges the cells of a well-populated level).
const CELLS_PER_ITEM: usize = 8;
/// Fewest cells a level may be given by the per-particle cap.
const MIN_CELLS_PER_LEVEL: usize = 64;

#[derive(Clone, Debug, Default)]
struct Level {
    /// Cell edge, m.
    cell: f64,
    inv_cell: f64,
    dims: [usize; 3],
    /// cell_start[c]..cell_start[c+1] indexes `items` for cell c (flat, x fastest).
    cell_start: Vec<u32>,
    /// Particle slots sorted by cell.
    items: Vec<u32>,
    /// Largest radius on this level, m.
    r_max: f64,
    /// Number of particles on this level.
    count: usize,
}

/// Reusable hierarchical grid (buffers are kept between builds: no allocation in steady state).
#[derive(Clone, Debug, Default)]
pub struct HierarchicalGrid {
    levels: Vec<Level>,
    level_of: Vec<u8>,
    cell_of: Vec<u32>,
    origin: Vec3,
    chunk_keys: Vec<Vec<PairKey>>,
}

impl HierarchicalGrid {
    /// Number of levels used by the last build.
    pub fn n_levels(&self) -> usize {
        self.levels.len()
    }

    /// Lists every pair (i < j) with |x_i - x_j| < r_i + r_j + skin into `keys`, sorted
    /// ascending.
    pub fn build(&mut self, pos: &[Vec3], radius: &[f64], skin: f64, keys: &mut Vec<PairKey>) {
        keys.clear();
        let n = pos.len();
        if n < 2 {
            return;
        }
        let r_min = radius.iter().copied().fold(f64::INFINITY, f64::min);
        let r_max = radius.iter().copied().fold(0.0, f64::max);
        let h0 = 2.0 * r_min + skin;
        let mut n_levels = 1usize;
        while h0 * (1u64 << (n_levels - 1)) as f64 <= 2.0 * r_max + skin {
            n_levels += 1;
        }
        // Bounding box of the finite centres. A non-finite centre (a diverged particle, which
        // the step reports as an error) must not size the grid: it lands in a border cell and
        // finds no partner.
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for x in pos {
            for a in 0..3 {
                if x[a].is_finite() {
                    lo[a] = lo[a].min(x[a]);
                    hi[a] = hi[a].max(x[a]);
                }
            }
        }
        for a in 0..3 {
            if lo[a] > hi[a] {
                (lo[a], hi[a]) = (0.0, 0.0);
            }
        }
        self.origin = lo;
        self.levels.resize_with(n_levels, Level::default);
        // Level of every particle: the lowest whose nominal cell h_0 2^l is at least
        // 2 r + skin wide.
        self.level_of.resize(n, 0);
        for lev in self.levels.iter_mut() {
            lev.r_max = 0.0;
            lev.count = 0;
        }
        for (k, &r) in radius.iter().enumerate() {
            let need = 2.0 * r + skin;
            let mut l = 0usize;
            while l + 1 < n_levels && h0 * ((1u64 << l) as f64) < need {
                l += 1;
            }
            let lev = &mut self.levels[l];
            lev.r_max = lev.r_max.max(r);
            lev.count += 1;
            self.level_of[k] = l as u8;
        }
        // Cells of each level: the nominal size, enlarged (by 1.5x steps) until the level has
        // at most CELLS_PER_ITEM cells per particle on it (and MAX_CELLS_PER_LEVEL). Larger
        // cells never lose a pair; they only keep a sparse level (a few fines spread over the
        // whole sample) from costing a dense grid of the sample's volume at every rebuild.
        for (l, lev) in self.levels.iter_mut().enumerate() {
            let cap = (CELLS_PER_ITEM * lev.count).clamp(MIN_CELLS_PER_LEVEL, MAX_CELLS_PER_LEVEL);
            let mut cell = h0 * (1u64 << l) as f64;
            loop {
                let dims = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / cell) as usize + 1);
                if dims[0] * dims[1] * dims[2] <= cap {
                    lev.dims = dims;
                    break;
                }
                cell *= 1.5;
            }
            lev.cell = cell;
            lev.inv_cell = 1.0 / cell;
        }
        // Cell of every particle.
        self.cell_of.resize(n, 0);
        for (k, x) in pos.iter().enumerate() {
            let lev = &self.levels[self.level_of[k] as usize];
            let c =
                [0, 1, 2].map(|a| (((x[a] - lo[a]) * lev.inv_cell) as usize).min(lev.dims[a] - 1));
            self.cell_of[k] = ((c[2] * lev.dims[1] + c[1]) * lev.dims[0] + c[0]) as u32;
        }
        // Counting sort per level.
        for lev in self.levels.iter_mut() {
            let nc = lev.dims[0] * lev.dims[1] * lev.dims[2];
            lev.cell_start.clear();
            lev.cell_start.resize(nc + 1, 0);
            lev.items.clear();
            lev.items.resize(lev.count, 0);
        }
        for k in 0..n {
            let lev = &mut self.levels[self.level_of[k] as usize];
            lev.cell_start[self.cell_of[k] as usize + 1] += 1;
        }
        for lev in self.levels.iter_mut() {
            for c in 1..lev.cell_start.len() {
                lev.cell_start[c] += lev.cell_start[c - 1];
            }
        }
        {
            let mut fill: Vec<Vec<u32>> = self
                .levels
                .iter()
                .map(|l| l.cell_start[..l.cell_start.len() - 1].to_vec())
                .collect();
            for k in 0..n {
                let l = self.level_of[k] as usize;
                let c = self.cell_of[k] as usize;
                let slot = fill[l][c];
                self.levels[l].items[slot as usize] = k as u32;
                fill[l][c] += 1;
            }
        }
        // Search, in fixed chunks of particles.
        let n_chunks = n.div_ceil(SEARCH_CHUNK);
        self.chunk_keys.resize_with(n_chunks, Vec::new);
        let levels = &self.levels;
        let level_of = &self.level_of;
        let origin = self.origin;
        self.chunk_keys
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, out)| {
                out.clear();
                let start = c * SEARCH_CHUNK;
                let end = (start + SEARCH_CHUNK).min(n);
                for i in start..end {
                    search_one(i, pos, radius, skin, levels, level_of, origin, out);
                }
            });
        let total: usize = self.chunk_keys.iter().map(|v| v.len()).sum();
        keys.reserve(total);
        for v in &self.chunk_keys {
            keys.extend_from_slice(v);
        }
        keys.par_sort_unstable();
    }
}

#[allow(clippy::too_many_arguments)]
#[inline]
fn search_one(
    i: usize,
    pos: &[Vec3],
    radius: &[f64],
    skin: f64,
    levels: &[Level],
    level_of: &[u8],
    origin: Vec3,
    out: &mut Vec<PairKey>,
) {
    let xi = pos[i];
    let ri = radius[i];
    let li = level_of[i] as usize;
    for (l, lev) in levels.iter().enumerate().skip(li) {
        if lev.count == 0 {
            continue;
        }
        let reach = ri + lev.r_max + skin;
        let mut cl = [0usize; 3];
        let mut ch = [0usize; 3];
        let mut empty = false;
        for a in 0..3 {
            let lo = ((xi[a] - reach - origin[a]) * lev.inv_cell).floor();
            let hi = ((xi[a] + reach - origin[a]) * lev.inv_cell).floor();
            let max = (lev.dims[a] - 1) as f64;
            if hi < 0.0 || lo > max {
                empty = true;
                break;
            }
            cl[a] = lo.max(0.0) as usize;
            ch[a] = hi.min(max) as usize;
        }
        if empty {
            continue;
        }
        let same = l == li;
        for cz in cl[2]..=ch[2] {
            for cy in cl[1]..=ch[1] {
                let row = (cz * lev.dims[1] + cy) * lev.dims[0];
                let a = lev.cell_start[row + cl[0]] as usize;
                let b = lev.cell_start[row + ch[0] + 1] as usize;
                for &j in &lev.items[a..b] {
                    let j = j as usize;
                    if same && j <= i {
                        continue;
                    }
                    let xj = pos[j];
                    let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
                    let cut = ri + radius[j] + skin;
                    if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut {
                        out.push(PairKey::ordered(i, j));
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn brute(pos: &[Vec3], radius: &[f64], skin: f64) -> Vec<PairKey> {
        let mut v = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let d = crate::math::norm(crate::math::sub(pos[i], pos[j]));
                if d < radius[i] + radius[j] + skin {
                    v.push(PairKey::new(i, j));
                }
            }
        }
        v
    }

    #[test]
    fn matches_brute_force_for_wide_size_range() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 1500;
        let pos: Vec<Vec3> = (0..n)
            .map(|_| [rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>()])
            .collect();
        let radius: Vec<f64> = (0..n)
            .map(|_| 0.005 * 2f64.powf(-rng.gen_range(0..16) as f64 / 3.0))
            .collect();
        let mut g = HierarchicalGrid::default();
        let mut keys = Vec::new();
        // A skin below the smallest diameter (3.1e-4 m) spreads the 32:1 size range over
        // 6 levels (h_0 = 2 r_min + skin); a large one leaves 4.
        for (skin, levels) in [(0.0002, 6), (0.002, 4)] {
            g.build(&pos, &radius, skin, &mut keys);
            assert_eq!(g.n_levels(), levels, "skin {skin}");
            assert_eq!(keys, brute(&pos, &radius, skin), "skin {skin}");
        }
    }

    #[test]
    fn a_sparse_fine_level_gets_coarse_cells_and_loses_no_pair() {
        // 400 grains of 1 mm and 5 fines of 10 um in a 20 mm box: the fines' nominal cells
        // (2 r_min + skin = 21 um) would give ~9e8 cells over the box (capped at 2^25);
        // the per-particle cap gives their level at most max(8 x 5, 64) cells.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut pos: Vec<Vec3> = Vec::new();
        let mut radius = Vec::new();
        for k in 0..405 {
            pos.push([
                0.02 * rng.gen::<f64>(),
                0.02 * rng.gen::<f64>(),
                0.02 * rng.gen::<f64>(),
            ]);
            radius.push(if k < 400 { 5e-4 } else { 5e-6 });
        }
        let mut g = HierarchicalGrid::default();
        let mut keys = Vec::new();
        g.build(&pos, &radius, 1e-6, &mut keys);
        assert_eq!(keys, brute(&pos, &radius, 1e-6));
        let l0 = &g.levels[0];
        assert_eq!(l0.count, 5);
        assert!(l0.dims.iter().product::<usize>() <= 64, "{:?}", l0.dims);
        for lev in &g.levels {
            let cells: usize = lev.dims.iter().product();
            assert!(cells <= (CELLS_PER_ITEM * lev.count).max(MIN_CELLS_PER_LEVEL));
        }
    }
}
