//! The walls and particles stage of the force pass (see the module documentation of
//! [`super`]): per fixed chunk of particles in parallel, the wall contacts (wall by wall,
//! testing only the particles listed near the wall at the last neighbour-list rebuild),
//! gravity, local damping and the second half kick, and the problems found (non-finite
//! values, escaped particles).
//!
//! Invariants: a particle adds its wall contacts in wall order after its pair sums; wall
//! loads are summed per chunk, then over chunks in chunk order, so they do not depend on the
//! number of threads; the problem reported is the same whatever the number of threads (a
//! non-finite own state first, else the lowest slot with a problem).

use super::{wall_stride, Acc, ForcePass, Law, PassState, PassStep};
use super::{MIN_CHUNKS_PER_TASK, PARTICLE_CHUNK};
use crate::dynamics::contact_model::{Body, ContactModel};
use crate::dynamics::{IntegrationParameters, ParticleSet};
use crate::geometry::Wall;
use crate::math::*;
use crate::pipeline::error::StepError;
use rayon::prelude::*;

/// Per-chunk partial wall loads of the force pass.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct WallAcc {
    force: Vec3,
    moment: Vec3,
    contacts: usize,
    stiffness: f64,
}

/// A problem the force pass found at a particle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Problem {
    /// None.
    #[default]
    None,
    /// A non-finite force or torque.
    NonFiniteLoad,
    /// The particle lies wholly beyond a wall.
    Escape,
    /// A non-finite own position, velocity or spin: the source of a NaN that spreads through
    /// contacts within the step.
    NonFiniteState,
}

#[derive(Clone, Copy, Debug, Default)]
pub(super) struct ChunkFlag {
    /// Lowest slot with a problem in the chunk, and the problem (at one slot an escape is
    /// reported before a non-finite force; [`Problem::NonFiniteState`] is reported before the
    /// others at any slot).
    slot: usize,
    kind: Problem,
    wall: usize,
}

impl ForcePass {
    /// Lists, per chunk of particles and wall, the particles that may touch the wall before
    /// the next rebuild: those within `skin` (m) of it now ([`Wall::may_touch`]). The others
    /// cannot touch it while they and the wall each move less than skin/2, which the rebuild
    /// criterion ensures; their sphere–wall history in `wall_shear` is cleared (they do not
    /// touch now).
    pub(crate) fn list_wall_candidates(
        &mut self,
        particles: &ParticleSet,
        walls: &[Wall],
        skin: f64,
        wall_shear: &mut [Vec3],
    ) {
        let n = particles.len();
        let n_walls = walls.len();
        let stride = wall_stride(walls);
        let has_shear = wall_shear.len() == n * stride;
        let (pos, radius) = (&particles.position, &particles.radius);
        self.wall_cand.clear();
        self.wall_cand_start.clear();
        self.wall_cand_start.push(0);
        for c in 0..n.div_ceil(PARTICLE_CHUNK) {
            let slots = c * PARTICLE_CHUNK..((c + 1) * PARTICLE_CHUNK).min(n);
            let mut fq = 0;
            for wall in walls {
                for i in slots.clone() {
                    if wall.may_touch(pos[i], radius[i], skin) {
                        self.wall_cand.push(i as u32);
                    } else if wall.friction > 0.0 && has_shear {
                        wall_shear[i * stride + fq] = [0.0; 3];
                    }
                }
                if wall.friction > 0.0 {
                    fq += 1;
                }
                self.wall_cand_start.push(self.wall_cand.len() as u32);
            }
        }
        debug_assert_eq!(
            self.wall_cand_start.len(),
            n.div_ceil(PARTICLE_CHUNK) * n_walls + 1
        );
    }
}

/// Contacts of one wall with its candidate particles `cand` (slots) in one chunk whose first
/// slot is `base`: adds to the particles' sums `acc` (chunk slots), the chunk's load on the
/// wall `aw` and the chunk's `flag`; updates the sphere–wall history `wsh` (chunk slots ×
/// `stride`, column `fq` for a frictional wall, `usize::MAX` otherwise).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn wall_contacts<L: ContactModel, const FRICTION: bool, const VISCOUS: bool>(
    wall: &Wall,
    wi: usize,
    fq: usize,
    stride: usize,
    cand: &[u32],
    base: usize,
    law: &L,
    dt: f64,
    bodies: &[Body],
    acc: &mut [Acc],
    wsh: &mut [Vec3],
    aw: &mut WallAcc,
    flag: &mut ChunkFlag,
) {
    for &slot in cand {
        let i = slot as usize;
        let k = i - base;
        let b = &bodies[k];
        let (x, r) = (b.x, b.r);
        let Some(cw) = wall.contact(x, r) else {
            if FRICTION && fq != usize::MAX {
                wsh[k * stride + fq] = [0.0; 3];
            }
            continue;
        };
        let delta = cw.overlap;
        // Lost only when wholly beyond the wall (a half-space): a centre just past it is
        // pushed back along the inward normal.
        if delta > 2.0 * r && (flag.kind == Problem::None || i < flag.slot) {
            *flag = ChunkFlag {
                slot: i,
                kind: Problem::Escape,
                wall: wi,
            };
        }
        let shear = (FRICTION && fq != usize::MAX).then(|| &mut wsh[k * stride + fq]);
        let wf = law.wall::<FRICTION, VISCOUS>(b, &cw, wall.friction, dt, shear);
        let a = &mut acc[k];
        if FRICTION && fq != usize::MAX {
            a.t = add(a.t, wf.torque);
        }
        a.f = add(a.f, wf.force);
        let cp = axpy(x, -wf.arm, cw.normal);
        aw.force = sub(aw.force, wf.force);
        aw.moment = sub(aw.moment, cross(sub(cp, wall.reference_point()), wf.force));
        aw.contacts += 1;
        aw.stiffness += wf.stiffness;
    }
}

impl ForcePass {
    /// Walls, gravity, local damping and the second half kick, per chunk of particles, from
    /// the pair sums in `acc`; writes the particles' force, torque, velocity and spin.
    // Not inlined: one call per step, and profiles show the stage by name.
    #[inline(never)]
    pub(super) fn finish_impl<
        const FRICTION: bool,
        const VISCOUS: bool,
        const DAMP: bool,
        const GRAV: bool,
    >(
        &mut self,
        s: &mut PassState<'_>,
        law: &Law,
        params: &IntegrationParameters,
        at: PassStep,
    ) -> Result<(), StepError> {
        let dt = at.dt;
        let n = s.particles.len();
        let n_walls = s.walls.len();
        let n_chunks = n.div_ceil(PARTICLE_CHUNK);
        let stride = wall_stride(s.walls);
        self.wall_acc.clear();
        let wall_chunk = n_walls.max(1);
        self.wall_acc
            .resize(n_chunks * wall_chunk, WallAcc::default());
        self.flags.clear();
        self.flags.resize(n_chunks, ChunkFlag::default());
        if s.wall_shear.len() != n * stride {
            s.wall_shear.resize(n * stride, [0.0; 3]);
        }
        assert!(n_walls <= 16, "at most 16 walls are supported");
        // Index of each wall among the frictional walls (usize::MAX if frictionless).
        let mut fric_slot = [usize::MAX; 16];
        let mut q = 0;
        for (w, wall) in s.walls.iter().enumerate() {
            if wall.friction > 0.0 {
                fric_slot[w] = q;
                q += 1;
            }
        }
        let law = *law;
        let pair_dt = at.pair_dt;
        let alpha = params.local_damping;
        let g = params.gravity.unwrap_or([0.0; 3]);
        let h = 0.5 * dt;
        let walls = &*s.walls;
        let (cand, cand_start) = (&self.wall_cand, &self.wall_cand_start);
        let bodies = &self.bodies;
        let p = &mut *s.particles;
        let (mass, inv_mass, inv_inertia) = (&p.mass, &p.inv_mass, &p.inv_inertia);
        p.force
            .par_chunks_mut(PARTICLE_CHUNK)
            .zip(p.torque.par_chunks_mut(PARTICLE_CHUNK))
            .zip(p.velocity.par_chunks_mut(PARTICLE_CHUNK))
            .zip(p.omega.par_chunks_mut(PARTICLE_CHUNK))
            .zip(self.acc.par_chunks_mut(PARTICLE_CHUNK))
            .zip(s.wall_shear.par_chunks_mut(PARTICLE_CHUNK * stride))
            .zip(self.wall_acc.par_chunks_mut(wall_chunk))
            .zip(self.flags.par_iter_mut())
            .with_min_len(MIN_CHUNKS_PER_TASK)
            .enumerate()
            .for_each(
                move |(c, (((((((fs, ts), vs), ws), accs), wsh), wacc), flag))| {
                    let base = c * PARTICLE_CHUNK;
                    let m = fs.len();
                    let bs = &bodies[base..base + m];
                    for (wi, (wall, aw)) in walls.iter().zip(wacc.iter_mut()).enumerate() {
                        let e = c * n_walls + wi;
                        let list = &cand[cand_start[e] as usize..cand_start[e + 1] as usize];
                        wall_contacts::<Law, FRICTION, VISCOUS>(
                            wall,
                            wi,
                            fric_slot[wi],
                            stride,
                            list,
                            base,
                            &law,
                            pair_dt,
                            bs,
                            accs,
                            wsh,
                            aw,
                            flag,
                        );
                    }
                    let range = base..base + m;
                    let (mass, inv_mass, inv_inertia) = (
                        &mass[range.clone()],
                        &inv_mass[range.clone()],
                        &inv_inertia[range],
                    );
                    let (ts, vs, ws, accs) = (&mut ts[..m], &mut vs[..m], &mut ws[..m], &accs[..m]);
                    for k in 0..m {
                        let mut f = accs[k].f;
                        let mut t = accs[k].t;
                        let v = bs[k].v;
                        let w = bs[k].w;
                        if GRAV {
                            f = axpy(f, mass[k], g);
                        }
                        if DAMP {
                            for d in 0..3 {
                                f[d] -= alpha * f[d].abs() * sign(v[d]);
                                t[d] -= alpha * t[d].abs() * sign(w[d]);
                            }
                        }
                        fs[k] = f;
                        ts[k] = t;
                        let vn = axpy(v, h * inv_mass[k], f);
                        let wn = axpy(w, h * inv_inertia[k], t);
                        vs[k] = vn;
                        ws[k] = wn;
                        // A non-finite force or torque makes the new velocity or spin non-finite
                        // (v + (h/m) F with finite h/m, also for h = 0), and a sum of finite
                        // values of physical size stays finite: one test covers all five vectors.
                        let x = bs[k].x;
                        let probe = (vn[0] + vn[1] + vn[2])
                            + (wn[0] + wn[1] + wn[2])
                            + (x[0] + x[1] + x[2]);
                        let i = base + k;
                        if !probe.is_finite() {
                            // A grain whose own position, velocity or spin was already
                            // non-finite before its forces (the source) is reported before
                            // the grains it made non-finite through their contacts.
                            let own = !(is_finite(x) && is_finite(v) && is_finite(w));
                            let kind = if own {
                                Problem::NonFiniteState
                            } else {
                                Problem::NonFiniteLoad
                            };
                            let replace = match (kind, flag.kind) {
                                (_, Problem::None) => true,
                                (Problem::NonFiniteState, Problem::NonFiniteState)
                                | (
                                    Problem::NonFiniteLoad,
                                    Problem::NonFiniteLoad | Problem::Escape,
                                ) => i < flag.slot,
                                (Problem::NonFiniteState, _) => true,
                                _ => false,
                            };
                            if replace {
                                *flag = ChunkFlag {
                                    slot: i,
                                    kind,
                                    wall: 0,
                                };
                            }
                        }
                    }
                },
            );
        for (wi, wall) in s.walls.iter_mut().enumerate() {
            let mut f = [0.0; 3];
            let mut m = [0.0; 3];
            let mut cnt = 0;
            let mut k = 0.0;
            for c in 0..n_chunks {
                let a = &self.wall_acc[c * n_walls + wi];
                f = add(f, a.force);
                m = add(m, a.moment);
                cnt += a.contacts;
                k += a.stiffness;
            }
            wall.stiffness = k;
            wall.force = f;
            wall.moment = m;
            wall.n_contacts = cnt;
        }
        let source = self
            .flags
            .iter()
            .find(|f| f.kind == Problem::NonFiniteState);
        if let Some(fl) = source.or_else(|| self.flags.iter().find(|f| f.kind != Problem::None)) {
            let id = s.particles.id[fl.slot];
            return Err(match fl.kind {
                Problem::NonFiniteLoad => StepError::NonFinite {
                    id,
                    step: at.step,
                    what: "force or torque",
                },
                Problem::NonFiniteState => StepError::NonFinite {
                    id,
                    step: at.step,
                    what: "position, velocity or spin",
                },
                Problem::Escape | Problem::None => StepError::Escaped {
                    id,
                    step: at.step,
                    wall: fl.wall,
                },
            });
        }
        Ok(())
    }
}

#[inline(always)]
pub(in crate::pipeline) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
