//! Accelerated relaxation of an equilibrium search (`numerics.relaxation: fire`): the FIRE
//! rule of Bitzek et al. (Phys. Rev. Lett. 97, 170201, 2006) on the grains' translational
//! and rotational velocities, with the time step left as it is.
//!
//! Before each step of a search, with F the resultant forces and torques of the last step and
//! v the velocities and spins:
//! - the power P = sum over the grains of F . v + T . w (W);
//! - P > 0 (downhill): each grain's velocity v <- (1 - alpha) v + alpha |v| F / |F|, turned
//!   toward its own force at no more than its speed, and its spin likewise toward its torque,
//!   and after more than [`FIRE_N_MIN`] such steps in a row alpha <- alpha [`FIRE_F_ALPHA`];
//! - P <= 0 (uphill): v <- 0, alpha <- [`FIRE_ALPHA_START`], the count restarts.
//!
//! FIRE also grows the step while downhill; a DEM step is bounded by the contacts' stiffness
//! (the Rayleigh and contact steps), so here it stays the automatic one: what remains is the
//! mixing and the stop on uphill motion, a kinetic damping that keeps only the motion along
//! the forces. Bitzek et al. mix the whole system's vector; here each grain is mixed with its
//! own force, because velocities and spins (m/s, rad/s) and forces and torques (N, N m) do not
//! share units, and a global |v| / |F| ratio over grains of masses 10^4 apart accelerates the
//! light ones without bound (tried: a 2 mm grain thrown at 885 m/s). The rule reads and
//! writes the particle set alone, in slot order with sequential sums, so it is deterministic
//! and independent of the thread count.

use super::ParticleSet;

/// Initial (and reset) mixing factor alpha, dimensionless (Bitzek et al.'s 0.1).
pub const FIRE_ALPHA_START: f64 = 0.1;
/// Factor on alpha after each downhill step past [`FIRE_N_MIN`] (Bitzek et al.'s 0.99).
pub const FIRE_F_ALPHA: f64 = 0.99;
/// Downhill steps before alpha starts to shrink (Bitzek et al.'s 5).
pub const FIRE_N_MIN: u32 = 5;

/// The state of the rule over one search: alpha and the downhill steps in a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fire {
    /// Mixing factor, in (0, FIRE_ALPHA_START].
    pub alpha: f64,
    /// Downhill steps in a row.
    pub downhill: u32,
    /// Steps at which the velocities were zeroed (uphill), for reports.
    pub resets: u64,
}

impl Default for Fire {
    fn default() -> Self {
        Self {
            alpha: FIRE_ALPHA_START,
            downhill: 0,
            resets: 0,
        }
    }
}

impl Fire {
    /// Applies the rule once to `p` (forces and torques of the last step, current velocities).
    pub fn apply(&mut self, p: &mut ParticleSet) {
        let mut power = 0.0;
        for k in 0..p.len() {
            power += dot(p.force[k], p.velocity[k]) + dot(p.torque[k], p.omega[k]);
        }
        if power > 0.0 {
            let a = self.alpha;
            for k in 0..p.len() {
                turn(&mut p.velocity[k], p.force[k], a);
                turn(&mut p.omega[k], p.torque[k], a);
            }
            self.downhill += 1;
            if self.downhill > FIRE_N_MIN {
                self.alpha *= FIRE_F_ALPHA;
            }
        } else {
            for k in 0..p.len() {
                p.velocity[k] = [0.0; 3];
                p.omega[k] = [0.0; 3];
            }
            self.alpha = FIRE_ALPHA_START;
            self.downhill = 0;
            self.resets += 1;
        }
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// v <- (1 - a) v + a |v| f / |f| (unchanged where f = 0).
fn turn(v: &mut [f64; 3], f: [f64; 3], a: f64) {
    let f2 = dot(f, f);
    if f2 > 0.0 {
        let s = a * (dot(*v, *v) / f2).sqrt();
        for c in 0..3 {
            v[c] = (1.0 - a) * v[c] + s * f[c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::particles::NewParticle;

    fn one(v: [f64; 3], f: [f64; 3]) -> ParticleSet {
        let mut p = ParticleSet::new(2650.0, 1.0);
        p.push(NewParticle::at_rest([0.0; 3], 1e-3));
        p.velocity[0] = v;
        p.force[0] = f;
        p
    }

    #[test]
    fn downhill_the_velocity_turns_toward_the_force_at_constant_speed_in_the_limit() {
        let mut p = one([1.0, 1.0, 0.0], [1.0, 0.0, 0.0]);
        let mut fire = Fire::default();
        fire.apply(&mut p);
        // (1 - 0.1) (1, 1, 0) + 0.1 sqrt(2) (1, 0, 0)
        let want = [0.9 + 0.1 * 2f64.sqrt(), 0.9, 0.0];
        for (got, want) in p.velocity[0].iter().zip(want) {
            assert!((got - want).abs() < 1e-15);
        }
        assert_eq!((fire.downhill, fire.resets), (1, 0));
    }

    #[test]
    fn uphill_the_grains_stop_and_the_mixing_restarts() {
        let mut p = one([1.0, 0.0, 0.0], [-1.0, 0.5, 0.0]);
        let mut fire = Fire {
            alpha: 0.05,
            downhill: 9,
            resets: 0,
        };
        fire.apply(&mut p);
        assert_eq!(p.velocity[0], [0.0; 3]);
        assert_eq!(
            fire,
            Fire {
                alpha: FIRE_ALPHA_START,
                downhill: 0,
                resets: 1
            }
        );
    }

    #[test]
    fn alpha_shrinks_only_after_the_first_downhill_steps() {
        let mut p = one([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let mut fire = Fire::default();
        for _ in 0..FIRE_N_MIN {
            fire.apply(&mut p);
        }
        assert_eq!(fire.alpha, FIRE_ALPHA_START);
        fire.apply(&mut p);
        assert_eq!(fire.alpha, FIRE_ALPHA_START * FIRE_F_ALPHA);
    }
}
