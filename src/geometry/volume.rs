//! Volumes of overlapping spheres: the lens two spheres share and the cap a sphere pushes
//! through a wall, for a solid volume that counts every point of solid once.
//!
//! Invariants: every function returns a volume in m3 between zero and the volume of the
//! smaller body involved, continuous in its arguments (a lens grows from zero at first
//! touch to the whole smaller sphere when it lies inside the other).

use super::walls::Wall;
use crate::math::*;
use std::f64::consts::PI;

/// Volume of a sphere of radius `r` (m), (4/3) pi r^3, m3.
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

/// Volume shared by two spheres of radii `r1`, `r2` (m) whose centres are `dist` (m) apart,
/// m3: zero when they do not overlap (dist >= r1 + r2), the smaller sphere when it lies
/// inside the other (dist <= |r1 - r2|), else the lens
///
///   V = pi (r1 + r2 - dist)^2 (dist^2 + 2 dist (r1 + r2) - 3 (r1 - r2)^2) / (12 dist).
pub fn lens_volume(r1: f64, r2: f64, dist: f64) -> f64 {
    if dist >= r1 + r2 {
        return 0.0;
    }
    if dist <= (r1 - r2).abs() {
        return sphere_volume(r1.min(r2));
    }
    let h = r1 + r2 - dist;
    PI * h * h * (dist * dist + 2.0 * dist * (r1 + r2) - 3.0 * (r1 - r2).powi(2)) / (12.0 * dist)
}

/// Volume of the cap of a sphere of radius `r` (m) cut off by a plane at depth `h` (m, the
/// overlap with the plane), pi h^2 (3 r - h) / 3, m3; clamped to [0, 2 r].
pub fn cap_volume(r: f64, h: f64) -> f64 {
    let h = h.clamp(0.0, 2.0 * r);
    PI * h * h * (3.0 * r - h) / 3.0
}

/// Solid volume of a set of spheres, m3: the sum of the sphere volumes (`nominal`) and that
/// sum net of the overlaps (`net`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolidVolume {
    /// Sum of the sphere volumes, each shared lens counted twice, m3.
    pub nominal: f64,
    /// Sum of the lens volumes of the overlapping pairs, m3.
    pub lenses: f64,
    /// Sum of the caps the spheres push through the walls (outside the cell), m3.
    pub wall_caps: f64,
}

impl SolidVolume {
    /// The solid inside the walls counted once (to first order: a point shared by three
    /// spheres is taken away three times instead of twice), nominal - lenses - wall caps, m3.
    pub fn net(&self) -> f64 {
        self.nominal - self.lenses - self.wall_caps
    }
}

/// The [`SolidVolume`] of spheres (centres `position` in m, `radius` in m) with the candidate
/// pairs `pairs` (slot indices; pairs that do not overlap count nothing, so a neighbour list
/// that holds every touching pair will do) inside `walls`.
///
/// A wall cap is that of a plane at the sphere's overlap with the wall; for the inside of a
/// cylinder of radius R this undercounts by a relative O(overlap / R) (1e-3 for an overlap
/// of 10 um in a 10 mm cylinder).
pub fn solid_volume(
    position: &[Vec3],
    radius: &[f64],
    pairs: impl IntoIterator<Item = (usize, usize)>,
    walls: &[Wall],
) -> SolidVolume {
    let nominal = radius.iter().map(|&r| sphere_volume(r)).sum();
    let lenses = pairs
        .into_iter()
        .map(|(i, j)| {
            let d = norm(sub(position[j], position[i]));
            lens_volume(radius[i], radius[j], d)
        })
        .sum();
    let mut wall_caps = 0.0;
    for (x, &r) in position.iter().zip(radius) {
        for w in walls {
            if let Some(c) = w.contact(*x, r) {
                wall_caps += cap_volume(r, c.overlap);
            }
        }
    }
    SolidVolume {
        nominal,
        lenses,
        wall_caps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lens_grows_from_nothing_to_the_smaller_sphere() {
        let (r1, r2) = (1.0, 0.5);
        assert_eq!(lens_volume(r1, r2, 1.5), 0.0);
        assert!((lens_volume(r1, r2, 0.5) - sphere_volume(0.5)).abs() < 1e-15);
        // Continuous at internal tangency, and monotonic in between.
        let just = lens_volume(r1, r2, 0.5 + 1e-9);
        assert!((just - sphere_volume(0.5)).abs() < 1e-8);
        let mut last = f64::INFINITY;
        for k in 1..100 {
            let v = lens_volume(r1, r2, 0.5 + k as f64 * 0.01);
            assert!(v < last && v > 0.0);
            last = v;
        }
        // Two equal spheres at distance d: two caps of height r - d/2 each.
        let (r, d) = (1.0, 1.2);
        let two_caps = 2.0 * cap_volume(r, r - 0.5 * d);
        assert!((lens_volume(r, r, d) - two_caps).abs() < 1e-14);
        // A hemisphere and a whole sphere from the cap.
        assert!((cap_volume(1.0, 1.0) - 0.5 * sphere_volume(1.0)).abs() < 1e-15);
        assert!((cap_volume(1.0, 5.0) - sphere_volume(1.0)).abs() < 1e-15);
    }
}
