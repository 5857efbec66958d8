//! Shared helpers of the core verification tests: Hertz impact theory, materials, and the
//! measurement of one impact from the sampled overlap.
#![allow(dead_code)]

use dembreak::dynamics::particles::NewParticle;
use dembreak::{Material, World};

/// The silica of the oedometer study: G = 28 GPa, nu = 0.25, rho = 2650 kg/m3.
pub fn silica(friction: f64, restitution: Option<f64>) -> Material {
    Material {
        shear_modulus: 28.0e9,
        poisson_ratio: 0.25,
        density: 2650.0,
        friction,
        restitution,
    }
}

/// A much softer, lighter material (a stiff polymer): G = 0.1 GPa, nu = 0.4, rho = 1200 kg/m3.
pub fn soft(friction: f64, restitution: Option<f64>) -> Material {
    Material {
        shear_modulus: 0.1e9,
        poisson_ratio: 0.4,
        density: 1200.0,
        friction,
        restitution,
    }
}

/// Mass of a sphere of radius `r` (m) and density `rho` (kg/m3), kg.
pub fn sphere_mass(rho: f64, r: f64) -> f64 {
    rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

/// E* = E / (2 (1 - nu^2)), E = 2 G (1 + nu): the effective modulus of two grains of one
/// material (and of a grain on a wall of the grain material), Pa.
pub fn e_star(m: &Material) -> f64 {
    let e = 2.0 * m.shear_modulus * (1.0 + m.poisson_ratio);
    e / (2.0 * (1.0 - m.poisson_ratio * m.poisson_ratio))
}

/// Hertz's solution of an undamped normal impact.
#[derive(Clone, Copy, Debug)]
pub struct Hertz {
    /// Effective modulus E*, Pa.
    pub e_star: f64,
    /// Effective radius R* = R1 R2 / (R1 + R2) (wall: R), m.
    pub r_star: f64,
    /// Effective mass m* = m1 m2 / (m1 + m2) (wall: m), kg.
    pub m_star: f64,
    /// Relative approach speed, m/s.
    pub v: f64,
}

impl Hertz {
    /// Maximum overlap delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), m.
    pub fn delta_max(&self) -> f64 {
        (15.0 * self.m_star * self.v * self.v / (16.0 * self.e_star * self.r_star.sqrt())).powf(0.4)
    }

    /// Contact duration t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5), s.
    ///
    /// (2.868 = 2 (15/16)^(2/5) sqrt(pi) Gamma(7/5) / Gamma(9/10) = 2.8683 rounded: the
    /// rounding is 1e-4 relative, far below the 1 % tolerance.)
    pub fn contact_time(&self) -> f64 {
        2.868
            * (self.m_star * self.m_star / (self.r_star * self.e_star * self.e_star * self.v))
                .powf(0.2)
    }
}

/// What was measured over one impact.
#[derive(Clone, Copy, Debug)]
pub struct Impact {
    /// Time the overlap became positive (linear interpolation between steps), s.
    pub t_start: f64,
    /// Time it became non-positive again (linear interpolation), s.
    pub t_end: f64,
    /// Largest overlap (parabola through the three samples around the largest one), m.
    pub delta_max: f64,
    /// Normal approach speed before the impact, m/s (> 0).
    pub v_in: f64,
    /// Normal separation speed after the impact, m/s (> 0 for a rebound).
    pub v_out: f64,
    /// Steps taken.
    pub steps: u64,
}

impl Impact {
    /// Contact duration, s.
    pub fn duration(&self) -> f64 {
        self.t_end - self.t_start
    }

    /// Measured coefficient of restitution v_out / v_in.
    pub fn restitution(&self) -> f64 {
        self.v_out / self.v_in
    }
}

/// Steps `w` through one impact. `overlap(w)` is the overlap computed from the positions
/// (negative: gap) and `approach(w)` the normal approach speed (negative after a rebound).
/// `each_step` sees the world after every step. Stops a few steps after the contact ends.
pub fn measure_impact(
    w: &mut World,
    overlap: impl Fn(&World) -> f64,
    approach: impl Fn(&World) -> f64,
    mut each_step: impl FnMut(&World),
    max_steps: u64,
) -> Impact {
    let v_in = approach(w);
    let mut prev = (w.time, overlap(w));
    assert!(prev.1 < 0.0, "start with a gap");
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let mut t_start = None;
    let mut t_end = None;
    let mut after = 0;
    for _ in 0..max_steps {
        w.step().expect("step");
        each_step(w);
        let cur = (w.time, overlap(w));
        if t_start.is_none() && cur.1 > 0.0 {
            t_start = Some(crossing(prev, cur));
        }
        if t_start.is_some() && t_end.is_none() {
            if cur.1 > 0.0 {
                samples.push(cur);
            } else {
                t_end = Some(crossing(prev, cur));
            }
        }
        if t_end.is_some() {
            after += 1;
            if after > 5 {
                break;
            }
        }
        prev = cur;
    }
    let (t_start, t_end) = (
        t_start.expect("no contact"),
        t_end.expect("contact never ended"),
    );
    Impact {
        t_start,
        t_end,
        delta_max: parabolic_peak(&samples),
        v_in,
        v_out: -approach(w),
        steps: w.steps,
    }
}

/// Time at which the linear interpolant between samples `a` and `b` crosses zero.
fn crossing(a: (f64, f64), b: (f64, f64)) -> f64 {
    a.0 + (b.0 - a.0) * a.1 / (a.1 - b.1)
}

/// Peak of the parabola through the largest sample and its two neighbours (uniform spacing).
fn parabolic_peak(s: &[(f64, f64)]) -> f64 {
    let k = (0..s.len())
        .max_by(|&a, &b| s[a].1.total_cmp(&s[b].1))
        .expect("samples");
    if k == 0 || k + 1 == s.len() {
        return s[k].1;
    }
    let (a, b, c) = (s[k - 1].1, s[k].1, s[k + 1].1);
    let curv = a - 2.0 * b + c;
    if curv >= 0.0 {
        return b;
    }
    b - (a - c) * (a - c) / (8.0 * curv)
}

/// Relative error (measured - expected) / expected.
pub fn rel(measured: f64, expected: f64) -> f64 {
    (measured - expected) / expected
}

/// A sphere at `position` moving with `velocity`.
pub fn moving(position: [f64; 3], velocity: [f64; 3], radius: f64) -> NewParticle {
    NewParticle {
        velocity,
        ..NewParticle::at_rest(position, radius)
    }
}
