//! Average stress tensor of a particle and its principal decomposition (paper eq. 4).

use crate::math::*;
use nalgebra::{Matrix3, SymmetricEigen};

/// Average (Cauchy) stress tensor of a sphere from its contacts, Pa, compression positive,
/// symmetrised, as the upper triangle `[xx, xy, xz, yy, yz, zz]` (the layout of
/// [`crate::pipeline::loads::ParticleLoads::stress`]):
///
/// sigma_ij = -(1/V) sum_c (x_c - x_p)_i F_j^c,   V = (4/3) pi r^3,
///
/// then sigma_sym = (sigma + sigma^T) / 2.
///
/// - `center`: particle centre x_p, m;
/// - `radius`: particle radius r, m (sets the volume V);
/// - `contacts`: `(x_c, F^c)` pairs, the contact point (m) and the force exerted on the particle
///   at that point (N). Contacts are summed in the order given, so the result is deterministic.
///
/// A sphere squeezed by a diametric pair F (forces pointing to the centre) gets
/// sigma1 = F d / V = (6/pi) F / d^2 along the load axis. The run computes the same sum with
/// [`StressSum`] from the contact arms ([`crate::pipeline::World::particle_loads`]).
pub fn stress_from_contacts(center: Vec3, radius: f64, contacts: &[(Vec3, Vec3)]) -> [f64; 6] {
    let mut s = StressSum::default();
    for &(xc, f) in contacts {
        s.add(sub(xc, center), f);
    }
    s.tensor(radius)
}

/// The sum of [`stress_from_contacts`], contact by contact: sum_c b_c (x) F^c over the arms
/// b_c = x_c - x_p (m) and forces F^c (N), turned into the symmetrised average stress (Pa)
/// by [`StressSum::tensor`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StressSum {
    s: [[f64; 3]; 3],
}

impl StressSum {
    /// Adds a contact of arm `b` (m, from the centre to the contact point) and force `f` on
    /// the particle (N).
    #[inline]
    pub fn add(&mut self, b: Vec3, f: Vec3) {
        for (row, ba) in self.s.iter_mut().zip(b) {
            for (x, fc) in row.iter_mut().zip(f) {
                *x += ba * fc;
            }
        }
    }

    /// The average stress tensor of a sphere of radius `radius` (m) with the contacts added,
    /// upper triangle `[xx, xy, xz, yy, yz, zz]`, Pa, compression positive.
    pub fn tensor(&self, radius: f64) -> [f64; 6] {
        let v = 4.0 / 3.0 * std::f64::consts::PI * radius * radius * radius;
        let q = -1.0 / v;
        let s = &self.s;
        let sym = |a: usize, b: usize| 0.5 * q * (s[a][b] + s[b][a]);
        [
            sym(0, 0),
            sym(0, 1),
            sym(0, 2),
            sym(1, 1),
            sym(1, 2),
            sym(2, 2),
        ]
    }
}

/// Largest compressive normal contact force among `contacts`, N:
/// max_c max(0, -F^c . n_c), n_c = (x_c - x_p) / |x_c - x_p| the outward normal at the contact.
///
/// This is the `Fmax` of the Fmax/d^2 criterion for contacts given as in
/// [`stress_from_contacts`]; it is 0 for a particle without compressive contacts. Contacts at
/// the centre itself (zero arm) are ignored.
pub fn max_normal_force(center: Vec3, contacts: &[(Vec3, Vec3)]) -> f64 {
    let mut fmax = 0.0f64;
    for &(xc, f) in contacts {
        let b = sub(xc, center);
        let l = norm(b);
        if l > 0.0 {
            fmax = fmax.max(-dot(f, b) / l);
        }
    }
    fmax
}

/// Expands the upper triangle `[xx, xy, xz, yy, yz, zz]` into a symmetric 3x3 array.
#[inline]
pub fn full_tensor(s: [f64; 6]) -> [[f64; 3]; 3] {
    [[s[0], s[1], s[2]], [s[1], s[3], s[4]], [s[2], s[4], s[5]]]
}

/// Two eigenvalues are treated as equal when they differ by less than this fraction of the
/// largest |eigenvalue|; their directions are then chosen by a fixed rule (see
/// [`principal_stresses`]).
pub const DEGENERACY_TOLERANCE: f64 = 1e-10;

/// Principal stresses and directions of a symmetric stress tensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Principal {
    /// Principal stresses sigma1 >= sigma2 >= sigma3, Pa (compression positive).
    pub values: [f64; 3],
    /// Unit principal directions matching `values` (`directions[2]` is the minor principal
    /// direction n3, the splitting axis of the breakage model). Mutually orthogonal to round-off;
    /// each is signed so that its largest-magnitude component is positive.
    pub directions: [Vec3; 3],
}

impl Principal {
    /// The tensor sum_k sigma_k n_k n_k^T, as `[xx, xy, xz, yy, yz, zz]`, Pa.
    pub fn tensor(&self) -> [f64; 6] {
        let mut out = [0.0; 6];
        let idx = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
        for k in 0..3 {
            let n = self.directions[k];
            for (o, &(a, b)) in out.iter_mut().zip(idx.iter()) {
                *o += self.values[k] * n[a] * n[b];
            }
        }
        out
    }
}

/// Flips `v` so that its largest-magnitude component (the first one on ties) is positive.
fn canonical_sign(v: Vec3) -> Vec3 {
    let mut k = 0;
    for a in 1..3 {
        if v[a].abs() > v[k].abs() {
            k = a;
        }
    }
    if v[k] < 0.0 {
        scale(v, -1.0)
    } else {
        v
    }
}

/// A fixed orthonormal pair spanning the plane perpendicular to the unit vector `u`: the
/// coordinate axis least aligned with `u` (first on ties), made orthogonal to `u`, then
/// `u x` that.
fn canonical_perpendicular(u: Vec3) -> (Vec3, Vec3) {
    let mut k = 0;
    for a in 1..3 {
        if u[a].abs() < u[k].abs() {
            k = a;
        }
    }
    let mut e = [0.0; 3];
    e[k] = 1.0;
    let v = axpy(e, -dot(e, u), u);
    let v = scale(v, 1.0 / norm(v));
    (v, cross(u, v))
}

/// Refines approximate orthonormal eigenvectors `vecs` (one per row) of the symmetric `a` by
/// cyclic Jacobi rotations of B = V^T A V until its off-diagonal terms vanish to round-off, and
/// returns the diagonal of B (the eigenvalues matching the refined `vecs`).
///
/// nalgebra's implicit-QR [`SymmetricEigen`] can leave eigenvectors accurate to only ~1e-11
/// (its 2x2 deflation step), which is visible in the stress residual; B is then already nearly
/// diagonal and one or two sweeps restore full precision.
#[allow(clippy::needless_range_loop)] // index notation mirrors the matrix algebra
fn jacobi_polish(a: &[[f64; 3]; 3], vecs: &mut [Vec3; 3]) -> [f64; 3] {
    let mut b = [[0.0f64; 3]; 3];
    for p in 0..3 {
        for q in 0..3 {
            let av = [dot(a[0], vecs[q]), dot(a[1], vecs[q]), dot(a[2], vecs[q])];
            b[p][q] = dot(vecs[p], av);
        }
    }
    for p in 0..3 {
        for q in 0..p {
            let m = 0.5 * (b[p][q] + b[q][p]);
            b[p][q] = m;
            b[q][p] = m;
        }
    }
    for _sweep in 0..10 {
        let mut rotated = false;
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            let apq = b[p][q];
            if apq == 0.0 || apq.abs() <= 1e-3 * f64::EPSILON * (b[p][p].abs() + b[q][q].abs()) {
                b[p][q] = 0.0;
                b[q][p] = 0.0;
                continue;
            }
            rotated = true;
            // Rotation (c, s) zeroing b[p][q] (Jacobi): t = sgn(theta)/(|theta| + sqrt(theta^2+1)).
            let theta = (b[q][q] - b[p][p]) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // B <- J^T B J with J the rotation in the (p, q) plane; V <- V J.
            for k in 0..3 {
                let (bkp, bkq) = (b[k][p], b[k][q]);
                b[k][p] = c * bkp - s * bkq;
                b[k][q] = s * bkp + c * bkq;
            }
            for k in 0..3 {
                let (bpk, bqk) = (b[p][k], b[q][k]);
                b[p][k] = c * bpk - s * bqk;
                b[q][k] = s * bpk + c * bqk;
            }
            b[p][q] = 0.0;
            b[q][p] = 0.0;
            let (vp, vq) = (vecs[p], vecs[q]);
            vecs[p] = sub(scale(vp, c), scale(vq, s));
            vecs[q] = add(scale(vp, s), scale(vq, c));
        }
        if !rotated {
            break;
        }
    }
    [b[0][0], b[1][1], b[2][2]]
}

/// Principal stresses sigma1 >= sigma2 >= sigma3 (Pa) and unit directions of the symmetric
/// tensor `s` = `[xx, xy, xz, yy, yz, zz]`, by nalgebra's [`SymmetricEigen`] refined to
/// round-off by Jacobi rotations.
///
/// Deterministic for every input, including repeated eigenvalues (two eigenvalues count as
/// equal within [`DEGENERACY_TOLERANCE`] times the largest |eigenvalue|):
/// - all three equal (isotropic, or zero, tensor): the coordinate axes x, y, z;
/// - two equal: the distinct direction as computed, and in the degenerate plane the fixed pair
///   of `canonical_perpendicular` (coordinate axis least aligned with the distinct direction,
///   projected), so the minor axis of e.g. a uniaxially loaded sphere does not depend on the
///   solver's arbitrary choice;
/// - ties in the sort keep the solver's order; every direction is signed so that its
///   largest-magnitude component is positive.
///
/// Non-finite input gives non-finite values (the caller should check).
pub fn principal_stresses(s: [f64; 6]) -> Principal {
    let t = full_tensor(s);
    let m = Matrix3::from_fn(|a, b| t[a][b]);
    if !m.iter().all(|x| x.is_finite()) {
        return Principal {
            values: [f64::NAN; 3],
            directions: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        };
    }
    let eig = SymmetricEigen::new(m);
    let mut vecs = [[0.0f64; 3]; 3];
    for (k, v) in vecs.iter_mut().enumerate() {
        let c = eig.eigenvectors.column(k);
        *v = [c[0], c[1], c[2]];
    }
    let vals = jacobi_polish(&t, &mut vecs);
    let mut pairs: [(f64, Vec3); 3] = [(0.0, [0.0; 3]); 3];
    for (k, p) in pairs.iter_mut().enumerate() {
        *p = (vals[k], scale(vecs[k], 1.0 / norm(vecs[k])));
    }
    // Stable sort, descending.
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let values = [pairs[0].0, pairs[1].0, pairs[2].0];
    let mut dirs = [pairs[0].1, pairs[1].1, pairs[2].1];

    let scale_ = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let tol = DEGENERACY_TOLERANCE * scale_;
    let eq01 = values[0] - values[1] <= tol;
    let eq12 = values[1] - values[2] <= tol;
    if eq01 && eq12 {
        dirs = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    } else if eq12 {
        let (v, w) = canonical_perpendicular(dirs[0]);
        dirs[1] = v;
        dirs[2] = w;
    } else if eq01 {
        let (v, w) = canonical_perpendicular(dirs[2]);
        dirs[0] = v;
        dirs[1] = w;
    }
    Principal {
        values,
        directions: [
            canonical_sign(dirs[0]),
            canonical_sign(dirs[1]),
            canonical_sign(dirs[2]),
        ],
    }
}
