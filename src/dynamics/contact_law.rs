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

use super::material::Material;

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
