//! The Hertz–Mindlin contact law with Coulomb sliding and optional viscous normal damping.
//!
//! For two spheres of radii R1, R2 and masses m1, m2 of one material (walls: R2, m2 → ∞,
//! i.e. R* = R1, m* = m1, the wall taken to be of the grain material):
//!
//! - R* = R1 R2 / (R1 + R2), m* = m1 m2 / (m1 + m2),
//! - normal force Fn = (4/3) E* sqrt(R*) delta^(3/2), delta the overlap (m),
//! - tangential stiffness kt = 8 G* sqrt(R* delta) acting on the accumulated tangential
//!   displacement s of the contact (Ft = -kt s), capped by Coulomb: |Ft| <= mu Fn,
//! - viscous normal damping Fd = -gamma_n v_n with gamma_n = c sqrt(m* kn'),
//!   kn' = dFn/ddelta = 2 E* sqrt(R* delta). The dimensionless c is chosen so that a binary
//!   impact rebounds with the requested restitution coefficient (see
//!   [`damping_coefficient_for_restitution`]). The total normal force is kept >= 0 (no
//!   attraction).

use super::contact_model::{Body, Contact, ContactModel, WallForce};
use super::material::Material;
use crate::geometry::walls::WallContact;
use crate::math::*;

/// Precomputed constants of the contact law of one scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Effective Young's modulus E*, Pa.
    pub e_star: f64,
    /// Effective shear modulus G*, Pa.
    pub g_star: f64,
    /// (4/3) E*, Pa: Fn = hertz_k sqrt(R*) delta^(3/2).
    pub hertz_k: f64,
    /// Grain–grain friction coefficient mu.
    pub friction: f64,
    /// Dimensionless viscous damping coefficient c (0: no viscous damping).
    pub damping_c: f64,
}

impl ContactLaw {
    /// The contact law of a material.
    pub fn new(mat: &Material) -> Self {
        let e_star = mat.effective_young();
        let damping_c = match mat.restitution {
            Some(e) if e < 1.0 => damping_coefficient_for_restitution(e),
            _ => 0.0,
        };
        Self {
            e_star,
            g_star: mat.effective_shear(),
            hertz_k: 4.0 / 3.0 * e_star,
            friction: mat.friction,
            damping_c,
        }
    }

    /// Hertz normal force (N) at overlap `delta` (m) and effective radius `r_eff` (m).
    #[inline(always)]
    pub fn hertz_force(&self, r_eff: f64, delta: f64) -> f64 {
        self.hertz_k * (r_eff * delta).sqrt() * delta
    }

    /// Elastic energy stored in a Hertz contact: (8/15) E* sqrt(R*) delta^(5/2), J.
    #[inline]
    pub fn hertz_energy(&self, r_eff: f64, delta: f64) -> f64 {
        8.0 / 15.0 * self.e_star * (r_eff * delta).sqrt() * delta * delta
    }
}

/// Contact-law constants of one listed pair, computed at each neighbour-list build from
/// R* = r_i r_j / (r_i + r_j) and m* = 1 / (1/m_i + 1/m_j) (integration masses), so that the
/// force evaluation needs no division beyond the unit normal's:
/// - `hertz` = (4/3) E* sqrt(R*), N/m^(3/2): Fn = hertz delta^(3/2), kt = (6 G*/E*) hertz
///   delta^(1/2) (= 8 G* sqrt(R* delta));
/// - `damp` = c sqrt(2 E* m* sqrt(R*)), kg/(s m^(1/4)): gamma_n = c sqrt(m* kn') = damp
///   delta^(1/4), kn' = 2 E* sqrt(R* delta).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct PairConst {
    pub hertz: f64,
    pub damp: f64,
}

/// The scene-wide inputs of a step's pair evaluations.
#[derive(Clone, Copy, Debug)]
pub(crate) struct HertzStep {
    /// Grain–grain friction coefficient.
    friction: f64,
    /// 6 G*/E* = kt / (hertz delta^(1/2)).
    kt_per_hertz: f64,
    /// Time step for the tangential displacement increment, s.
    dt: f64,
}

impl ContactModel for ContactLaw {
    type PairConst = PairConst;
    type Step = HertzStep;

    #[inline(always)]
    fn pair_const(&self, ri: f64, rj: f64, inv_mi: f64, inv_mj: f64) -> PairConst {
        let r_eff = ri * rj / (ri + rj);
        let m_eff = 1.0 / (inv_mi + inv_mj);
        PairConst {
            hertz: self.hertz_k * r_eff.sqrt(),
            damp: self.damping_c * (2.0 * self.e_star * m_eff * r_eff.sqrt()).sqrt(),
        }
    }

    #[inline(always)]
    fn step(&self, dt: f64) -> HertzStep {
        HertzStep {
            friction: self.friction,
            kt_per_hertz: 8.0 * self.g_star / self.hertz_k,
            dt,
        }
    }

    /// Hertz–Mindlin contact of spheres i < j. With n the unit normal from i to j,
    /// delta = r_i + r_j - |x_j - x_i| - allowance:
    /// Fn = max(hertz delta^(3/2) - damp delta^(1/4) v_n, 0), v_n = (v_j - v_i)·n; the
    /// tangential velocity of j relative to i at the contact point is
    /// v_t = (v_j - v_i) - n v_n - (a_i w_i + a_j w_j) × n, with arms a = r - delta/2; the
    /// history (displacement of j relative to i at the contact, m) is rotated into the contact
    /// plane, incremented by v_t dt and capped by Coulomb (|kt s| <= mu hertz delta^(3/2)).
    /// The force on i is kt s - Fn n.
    #[inline(always)]
    fn pair<const FRICTION: bool, const VISCOUS: bool>(
        kern: &HertzStep,
        pk: &PairConst,
        bi: &Body,
        bj: &Body,
        shear: &mut Vec3,
        allowance: f64,
    ) -> Option<Contact> {
        let d = sub(bj.x, bi.x);
        let dist2 = norm2(d);
        let (ri, rj) = (bi.r, bj.r);
        let sum = ri + rj;
        if dist2 >= sum * sum {
            if FRICTION {
                *shear = [0.0; 3];
            }
            return None;
        }
        let dist = dist2.sqrt();
        let delta = sum - dist - allowance;
        if delta <= 0.0 {
            if FRICTION {
                *shear = [0.0; 3];
            }
            return None;
        }
        let nrm = scale(d, 1.0 / dist);
        let sqrt_d = delta.sqrt();
        let fel = pk.hertz * sqrt_d * delta;
        let arm_i = ri - 0.5 * delta;
        let arm_j = rj - 0.5 * delta;
        let mut fnorm = fel;
        let mut ft_i = [0.0; 3];
        let mut tdir = [0.0; 3];
        if VISCOUS || FRICTION {
            let dv = sub(bj.v, bi.v);
            let vn = dot(dv, nrm);
            if VISCOUS {
                fnorm = (fel - pk.damp * sqrt_d.sqrt() * vn).max(0.0);
            }
            if FRICTION {
                let spin = cross(axpy(scale(bi.w, arm_i), arm_j, bj.w), nrm);
                let vt = sub(axpy(dv, -vn, nrm), spin);
                let s = axpy(rotate_history(*shear, nrm), kern.dt, vt);
                let kt = kern.kt_per_hertz * pk.hertz * sqrt_d;
                let (f, s) = coulomb(s, kt, kern.friction * fel);
                *shear = s;
                ft_i = f;
                tdir = cross(nrm, ft_i);
            }
        }
        Some(Contact {
            force: axpy(ft_i, -fnorm, nrm),
            torque_dir: tdir,
            arm_i,
            arm_j,
            normal_force: fnorm,
            overlap: delta,
        })
    }

    /// Hertz–Mindlin contact of a sphere with a wall (R* = r, m* = m): the normal force with
    /// viscous damping on the relative normal velocity (with `FRICTION`, of the contact
    /// point), and with a history the tangential spring capped by Coulomb with the wall's
    /// friction, opposing the sphere's displacement relative to the wall.
    #[inline(always)]
    fn wall<const FRICTION: bool, const VISCOUS: bool>(
        &self,
        b: &Body,
        cw: &WallContact,
        wall_friction: f64,
        dt: f64,
        shear: Option<&mut Vec3>,
    ) -> WallForce {
        let (r, delta, nrm) = (b.r, cw.overlap, cw.normal);
        let sqrt_rd = (r * delta).sqrt();
        let fel = self.hertz_k * sqrt_rd * delta;
        let arm = r - 0.5 * delta;
        let kn = 2.0 * self.e_star * sqrt_rd;
        let mut fnorm = fel;
        let mut ft = [0.0; 3];
        let mut torque = [0.0; 3];
        if VISCOUS || FRICTION {
            let mut vrel = sub(b.v, cw.wall_velocity);
            if FRICTION {
                vrel = sub(vrel, scale(cross(b.w, nrm), arm));
            }
            let vn = dot(vrel, nrm);
            if VISCOUS {
                let m_eff = 1.0 / b.inv_m;
                fnorm = (fnorm - self.damping_c * (m_eff * kn).sqrt() * vn).max(0.0);
            }
            if let Some(sref) = shear.filter(|_| FRICTION) {
                let vt = sub(vrel, scale(nrm, vn));
                let s = rotate_history(*sref, nrm);
                let s = axpy(s, dt, vt);
                let kt = 8.0 * self.g_star * sqrt_rd;
                let (fts, s) = coulomb(s, kt, wall_friction * fel);
                *sref = s;
                // Force on the sphere opposes its displacement relative to the wall.
                ft = scale(fts, -1.0);
                torque = cross(scale(nrm, -arm), ft);
            }
        }
        WallForce {
            force: axpy(ft, fnorm, nrm),
            torque,
            arm,
            stiffness: kn,
        }
    }
}

/// Projects a tangential history vector onto the plane normal to the unit vector `n`,
/// keeping its length (the contact plane rotates with the grains): s' = (s - n (s·n))
/// sqrt(|s|^2 / (|s|^2 - (s·n)^2)).
#[inline(always)]
fn rotate_history(s: Vec3, n: Vec3) -> Vec3 {
    let sn = dot(s, n);
    if sn == 0.0 {
        return s;
    }
    let old = norm2(s);
    let s2 = sub(s, scale(n, sn));
    let new = old - sn * sn;
    if new > 0.0 {
        scale(s2, (old / new).sqrt())
    } else {
        s2
    }
}

/// Tangential spring force kt s capped at `cap` (= mu Fn); returns (kt s, s) with s reduced
/// to the sliding limit when the cap is reached.
#[inline(always)]
fn coulomb(s: Vec3, kt: f64, cap: f64) -> (Vec3, Vec3) {
    let f = scale(s, kt);
    let f2 = norm2(f);
    if f2 > cap * cap {
        if cap <= 0.0 {
            return ([0.0; 3], [0.0; 3]);
        }
        let q = cap / f2.sqrt();
        (scale(f, q), scale(s, q))
    } else {
        (f, s)
    }
}

/// The damping coefficient c of the physics reference: c = -2 sqrt(5/6) beta,
/// beta = ln(e) / sqrt(ln^2 e + pi^2). It gives a restitution close to, but not exactly, `e`
/// for the Hertz law with damping ∝ delta^(1/4); it is the starting point of the calibration.
pub fn damping_coefficient_formula(e: f64) -> f64 {
    let l = e.ln();
    let beta = l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt();
    -2.0 * (5.0f64 / 6.0).sqrt() * beta
}

/// Restitution of a binary Hertz impact with damping coefficient `c`, from the dimensionless
/// equation of motion of the overlap.
///
/// With delta = delta0 x and t = t0 tau (t0^2 = m* / (k delta0^(1/2)), k = (4/3) E* sqrt(R*)),
/// m* delta'' = -k delta^(3/2) - c sqrt(m* 2 E* sqrt(R* delta)) delta' becomes
/// x'' = -x^(3/2) - c sqrt(3/2) x^(1/4) x', whose solution does not depend on the impact
/// speed: the restitution is a function of c alone. The force is kept >= 0 as in the engine.
/// Integrated with classical RK4, 20 000 steps over the contact.
pub fn restitution_for_damping_coefficient(c: f64) -> f64 {
    let a = c * 1.5f64.sqrt();
    let acc = |x: f64, v: f64| -> f64 {
        let xp = x.max(0.0);
        let f = xp * xp.sqrt() + a * xp.sqrt().sqrt() * v;
        -f.max(0.0)
    };
    // Undamped contact duration in these units is about 3.2185 (x_max = (5/4)^(2/5)).
    let h = 4.0 / 20_000.0;
    let (mut x, mut v) = (0.0f64, 1.0f64);
    for _ in 0..200_000 {
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if xn <= 0.0 && vn < 0.0 {
            // Linear interpolation of the crossing; the velocity is nearly constant there.
            return -(v + (vn - v) * (x / (x - xn)));
        }
        if vn >= 0.0 && xn <= 0.0 {
            return 0.0;
        }
        x = xn;
        v = vn;
    }
    0.0
}

/// The damping coefficient c for which a binary impact rebounds with restitution `e` in (0, 1),
/// found by bisection on [`restitution_for_damping_coefficient`] (monotone in c) to 1e-10.
pub fn damping_coefficient_for_restitution(e: f64) -> f64 {
    assert!(e > 0.0 && e < 1.0, "restitution {e} outside (0, 1)");
    let mut lo = 0.0f64;
    let mut hi = 4.0 * damping_coefficient_formula(e).max(0.1);
    while restitution_for_damping_coefficient(hi) > e {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if restitution_for_damping_coefficient(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-10 {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undamped_dimensionless_impact_is_elastic() {
        assert!((restitution_for_damping_coefficient(0.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn calibration_inverts_the_restitution() {
        for e in [0.3, 0.5, 0.9] {
            let c = damping_coefficient_for_restitution(e);
            assert!((restitution_for_damping_coefficient(c) - e).abs() < 1e-6);
        }
    }
}
