//! The [`World`]: particles, walls, contacts and the time-stepping pipeline.
//!
//! One step of velocity Verlet:
//! 1. half kick and drift: v += dt/2 F/m, w += dt/2 T/I, x += dt v;
//! 2. walls move by their velocity;
//! 3. the neighbour list is rebuilt if any particle moved more than skin/2 since the last
//!    build (or the particle set changed);
//! 4. pair forces (Hertz–Mindlin), one result per listed pair, in parallel;
//! 5. gather, per particle in parallel: pair forces through the incidence lists, wall
//!    contacts, gravity, local damping, then the second half kick.
//!
//! Parallel loops run over fixed-size chunks and every sum is taken in a fixed order
//! (per particle: its pairs in ascending order; walls: chunk partial sums in chunk order), so
//! results are bitwise identical for any number of threads.
//!
//! Features a scene does not use are compiled out of the hot loops: the pair and gather
//! kernels are monomorphised on friction, viscous damping, local damping and gravity.

use super::error::StepError;
use crate::counters::Counters;
use crate::dynamics::contact_law::ContactLaw;
use crate::dynamics::particles::NewParticle;
use crate::dynamics::{IntegrationParameters, Material, ParticleSet};
use crate::geometry::pairs::PairForce;
use crate::geometry::{HierarchicalGrid, PairList, Wall};
use crate::math::*;
use rayon::prelude::*;

/// Particles per parallel task in the integration and gather passes.
pub(crate) const PARTICLE_CHUNK: usize = 256;
/// Pairs per chunk in the pair-force pass.
const PAIR_CHUNK: usize = 1024;
/// Fewest chunks a parallel task takes (small scenes run on one thread, without
/// synchronisation; the split never changes results, only who computes them).
const MIN_CHUNKS_PER_TASK: usize = 4;

/// Per-chunk partial results of the gather pass.
#[derive(Clone, Copy, Debug, Default)]
struct WallAcc {
    force: Vec3,
    moment: Vec3,
    contacts: usize,
}

#[derive(Clone, Copy, Debug, Default)]
struct ChunkFlag {
    /// Lowest slot with a problem in the chunk, and the problem (0 none, 1 non-finite, 2 escape).
    slot: usize,
    kind: u8,
    wall: usize,
}

/// A scene and its state.
#[derive(Clone, Debug)]
pub struct World {
    /// The grains.
    pub particles: ParticleSet,
    /// The walls, in a fixed order (their index is their id in outputs).
    pub walls: Vec<Wall>,
    /// Grain material.
    pub material: Material,
    /// Integration parameters.
    pub params: IntegrationParameters,
    /// Derived contact-law constants.
    pub law: ContactLaw,
    /// Listed sphere–sphere pairs and their history.
    pub pairs: PairList,
    /// Tangential history of sphere–wall contacts, `wall_shear[p * stride + q]` for the q-th
    /// frictional wall; zero-sized stride 1 when no wall has friction.
    pub wall_shear: Vec<Vec3>,
    /// Current time step, s.
    pub dt: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Stage timers.
    pub counters: Counters,
    grid: HierarchicalGrid,
    skin: f64,
    ref_pos: Vec<Vec3>,
    needs_rebuild: bool,
    max_disp2: f64,
    key_scratch: Vec<u64>,
    wall_acc: Vec<WallAcc>,
    flags: Vec<ChunkFlag>,
    disp_partial: Vec<f64>,
}

impl World {
    /// An empty world. Fails with a message naming the offending field if a parameter is out
    /// of range.
    pub fn new(
        material: Material,
        params: IntegrationParameters,
        walls: Vec<Wall>,
    ) -> Result<Self, String> {
        material.validate()?;
        params.validate()?;
        for (k, w) in walls.iter().enumerate() {
            if !(w.friction >= 0.0 && w.friction.is_finite()) {
                return Err(format!(
                    "walls[{k}].friction = {}: must be a finite number >= 0",
                    w.friction
                ));
            }
        }
        let law = ContactLaw::new(&material);
        let particles = ParticleSet::new(material.density, params.density_scale);
        let mut w = Self {
            particles,
            walls,
            material,
            params,
            law,
            pairs: PairList::default(),
            wall_shear: Vec::new(),
            dt: 0.0,
            time: 0.0,
            steps: 0,
            counters: Counters::default(),
            grid: HierarchicalGrid::default(),
            skin: 0.0,
            ref_pos: Vec::new(),
            needs_rebuild: true,
            max_disp2: 0.0,
            key_scratch: Vec::new(),
            wall_acc: Vec::new(),
            flags: Vec::new(),
            disp_partial: Vec::new(),
        };
        w.update_time_step();
        Ok(w)
    }

    /// True when some contact needs tangential history (grain or wall friction > 0).
    pub fn has_friction(&self) -> bool {
        self.law.friction > 0.0 || self.walls.iter().any(|w| w.friction > 0.0)
    }

    fn wall_stride(&self) -> usize {
        self.walls
            .iter()
            .filter(|w| w.friction > 0.0)
            .count()
            .max(1)
    }

    /// The automatic time step: dt_safety × Rayleigh step of the smallest particle, with the
    /// scaled density; or the fixed one. Zero when there are no particles.
    pub fn automatic_time_step(&self) -> f64 {
        if let Some(dt) = self.params.dt_fixed {
            return dt;
        }
        if self.particles.is_empty() {
            return 0.0;
        }
        self.params.dt_safety
            * self
                .material
                .rayleigh_time_step(self.particles.min_radius())
            * self.params.density_scale.sqrt()
    }

    /// Recomputes [`World::dt`] from the current particles.
    pub fn update_time_step(&mut self) {
        self.dt = self.automatic_time_step();
    }

    /// Verlet skin used by the last neighbour-list build, m.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Adds particles (ids are assigned in order), then updates the time step.
    pub fn add_particles(&mut self, new: &[NewParticle]) {
        self.modify_particles(None, new);
    }

    /// Removes the particles whose `keep` flag is false (if given), then appends `new`.
    /// Contact history of the surviving pairs is kept; the neighbour list is rebuilt at the
    /// next step and the time step recomputed now.
    pub fn modify_particles(&mut self, keep: Option<&[bool]>, new: &[NewParticle]) {
        let stride = self.wall_stride();
        if let Some(keep) = keep {
            let map = self.particles.retain(keep);
            self.pairs.remap(&map);
            if self.wall_shear.len() == keep.len() * stride {
                let mut ws = Vec::with_capacity(self.particles.len() * stride);
                for (old, &k) in keep.iter().enumerate() {
                    if k {
                        ws.extend_from_slice(&self.wall_shear[old * stride..(old + 1) * stride]);
                    }
                }
                self.wall_shear = ws;
            }
        }
        for p in new {
            self.particles.push(p.clone());
        }
        self.wall_shear
            .resize(self.particles.len() * stride, [0.0; 3]);
        self.needs_rebuild = true;
        self.update_time_step();
    }

    /// Reorders particles by the cells of a coarse grid (z, then y, then x), so that
    /// neighbours are close in memory. Contact history follows the particles.
    pub fn sort_spatially(&mut self) {
        let n = self.particles.len();
        if n < 2 {
            return;
        }
        let h = 2.0 * self.particles.max_radius();
        let pos = &self.particles.position;
        let mut lo = [f64::INFINITY; 3];
        for x in pos {
            for a in 0..3 {
                lo[a] = lo[a].min(x[a]);
            }
        }
        let mut keyed: Vec<(u64, u32)> = pos
            .iter()
            .enumerate()
            .map(|(k, x)| {
                let c = [0, 1, 2].map(|a| ((x[a] - lo[a]) / h) as u64);
                ((c[2] << 42) | (c[1] << 21) | c[0], k as u32)
            })
            .collect();
        keyed.sort_unstable();
        let order: Vec<u32> = keyed.iter().map(|e| e.1).collect();
        let stride = self.wall_stride();
        let map = self.particles.permute(&order);
        self.pairs.remap(&map);
        if self.wall_shear.len() == n * stride {
            let mut ws = vec![[0.0; 3]; n * stride];
            for (old, &new) in map.iter().enumerate() {
                let (o, nw) = (old * stride, new as usize * stride);
                ws[nw..nw + stride].copy_from_slice(&self.wall_shear[o..o + stride]);
            }
            self.wall_shear = ws;
        }
        self.needs_rebuild = true;
    }

    /// Rebuilds the neighbour list now.
    pub fn rebuild_neighbours(&mut self) {
        let t0 = self.counters.enabled.then(std::time::Instant::now);
        let n = self.particles.len();
        self.skin = self.params.skin_factor * 2.0 * self.particles.min_radius();
        if n == 0 {
            self.skin = 0.0;
        }
        self.grid.build(
            &self.particles.position,
            &self.particles.radius,
            self.skin,
            &mut self.key_scratch,
        );
        let keep = self.has_friction();
        self.pairs.replace(&mut self.key_scratch, n, keep);
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(&self.particles.position);
        self.needs_rebuild = false;
        self.max_disp2 = 0.0;
        self.counters.rebuilds += 1;
        if let Some(t0) = t0 {
            self.counters.neighbour_rebuild.total += t0.elapsed();
            self.counters.neighbour_rebuild.calls += 1;
        }
    }

    /// Evaluates forces at the current positions without moving anything (used after
    /// building a scene so the first step starts from consistent forces).
    pub fn compute_forces(&mut self) -> Result<(), StepError> {
        if self.needs_rebuild || self.pairs.incidence_start.len() != self.particles.len() + 1 {
            self.rebuild_neighbours();
        }
        self.pair_pass();
        self.gather_pass(0.0)
    }

    /// Advances the world by one time step of [`World::dt`] seconds.
    pub fn step(&mut self) -> Result<(), StepError> {
        let dt = self.dt;
        self.counters.steps += 1;
        let t0 = self.counters.enabled.then(std::time::Instant::now);
        self.kick_drift(dt);
        for w in &mut self.walls {
            w.advance(dt);
        }
        if let Some(t0) = t0 {
            self.counters.integrate.total += t0.elapsed();
            self.counters.integrate.calls += 1;
        }
        let half_skin = 0.5 * self.skin;
        if self.needs_rebuild
            || self.max_disp2 > half_skin * half_skin
            || self.pairs.incidence_start.len() != self.particles.len() + 1
        {
            self.rebuild_neighbours();
        }
        let t1 = self.counters.enabled.then(std::time::Instant::now);
        self.pair_pass();
        if let Some(t1) = t1 {
            self.counters.pair_forces.total += t1.elapsed();
            self.counters.pair_forces.calls += 1;
        }
        let t2 = self.counters.enabled.then(std::time::Instant::now);
        let r = self.gather_pass(dt);
        if let Some(t2) = t2 {
            self.counters.gather.total += t2.elapsed();
            self.counters.gather.calls += 1;
        }
        self.time += dt;
        self.steps += 1;
        r
    }

    /// Runs `n` steps, stopping at the first error.
    ///
    /// The loop runs on a worker thread of the current rayon pool, so the parallel passes of
    /// each step start there instead of being injected from outside (which costs a thread
    /// wake-up per pass).
    pub fn run(&mut self, n: u64) -> Result<(), StepError> {
        rayon::scope(|_| {
            for _ in 0..n {
                self.step()?;
            }
            Ok(())
        })
    }

    fn kick_drift(&mut self, dt: f64) {
        let p = &mut self.particles;
        let n = p.len();
        let n_chunks = n.div_ceil(PARTICLE_CHUNK);
        self.disp_partial.clear();
        self.disp_partial.resize(n_chunks, 0.0);
        let h = 0.5 * dt;
        let ref_pos = &self.ref_pos;
        let has_ref = ref_pos.len() == n;
        p.position
            .par_chunks_mut(PARTICLE_CHUNK)
            .zip(p.velocity.par_chunks_mut(PARTICLE_CHUNK))
            .zip(p.omega.par_chunks_mut(PARTICLE_CHUNK))
            .zip(self.disp_partial.par_iter_mut())
            .with_min_len(MIN_CHUNKS_PER_TASK)
            .enumerate()
            .for_each(|(c, (((xs, vs), ws), dmax))| {
                let base = c * PARTICLE_CHUNK;
                let mut m = 0.0f64;
                for k in 0..xs.len() {
                    let g = base + k;
                    let im = p.inv_mass[g];
                    let ii = p.inv_inertia[g];
                    let v = axpy(vs[k], h * im, p.force[g]);
                    vs[k] = v;
                    ws[k] = axpy(ws[k], h * ii, p.torque[g]);
                    let x = axpy(xs[k], dt, v);
                    xs[k] = x;
                    if has_ref {
                        m = m.max(norm2(sub(x, ref_pos[g])));
                    }
                }
                *dmax = m;
            });
        let m = self.disp_partial.iter().copied().fold(0.0, f64::max);
        self.max_disp2 = if has_ref { m } else { f64::INFINITY };
    }

    fn pair_pass(&mut self) {
        let fr = self.law.friction > 0.0 || self.walls.iter().any(|w| w.friction > 0.0);
        let visc = self.law.damping_c > 0.0;
        match (fr, visc) {
            (false, false) => self.pair_pass_impl::<false, false>(),
            (false, true) => self.pair_pass_impl::<false, true>(),
            (true, false) => self.pair_pass_impl::<true, false>(),
            (true, true) => self.pair_pass_impl::<true, true>(),
        }
    }

    fn pair_pass_impl<const FRICTION: bool, const VISCOUS: bool>(&mut self) {
        let p = &self.particles;
        let law = self.law;
        let dt = self.dt;
        let keys = &self.pairs.keys;
        if FRICTION {
            self.pairs
                .out
                .par_chunks_mut(PAIR_CHUNK)
                .zip(self.pairs.shear.par_chunks_mut(PAIR_CHUNK))
                .with_min_len(MIN_CHUNKS_PER_TASK)
                .enumerate()
                .for_each(|(c, (outs, shears))| {
                    let base = c * PAIR_CHUNK;
                    for k in 0..outs.len() {
                        let key = keys[base + k];
                        outs[k] = pair_force::<FRICTION, VISCOUS>(p, &law, dt, key, &mut shears[k]);
                    }
                });
        } else {
            self.pairs
                .out
                .par_chunks_mut(PAIR_CHUNK)
                .with_min_len(MIN_CHUNKS_PER_TASK)
                .enumerate()
                .for_each(|(c, outs)| {
                    let base = c * PAIR_CHUNK;
                    let mut dummy = [0.0; 3];
                    for k in 0..outs.len() {
                        let key = keys[base + k];
                        outs[k] = pair_force::<FRICTION, VISCOUS>(p, &law, dt, key, &mut dummy);
                    }
                });
        }
    }

    fn gather_pass(&mut self, dt: f64) -> Result<(), StepError> {
        let fr = self.has_friction();
        let visc = self.law.damping_c > 0.0;
        let damp = self.params.local_damping > 0.0;
        let grav = self.params.gravity.is_some();
        macro_rules! go {
            ($($f:literal $v:literal $d:literal $g:literal),*) => {
                match (fr, visc, damp, grav) {
                    $(($f, $v, $d, $g) => self.gather_impl::<$f, $v, $d, $g>(dt),)*
                }
            };
        }
        go!(
            false false false false, false false false true, false false true false,
            false false true true, false true false false, false true false true,
            false true true false, false true true true, true false false false,
            true false false true, true false true false, true false true true,
            true true false false, true true false true, true true true false,
            true true true true
        )
    }

    fn gather_impl<
        const FRICTION: bool,
        const VISCOUS: bool,
        const DAMP: bool,
        const GRAV: bool,
    >(
        &mut self,
        dt: f64,
    ) -> Result<(), StepError> {
        let n = self.particles.len();
        let n_walls = self.walls.len();
        let n_chunks = n.div_ceil(PARTICLE_CHUNK);
        let stride = self.wall_stride();
        self.wall_acc.clear();
        let wall_chunk = n_walls.max(1);
        self.wall_acc
            .resize(n_chunks * wall_chunk, WallAcc::default());
        self.flags.clear();
        self.flags.resize(n_chunks, ChunkFlag::default());
        if self.wall_shear.len() != n * stride {
            self.wall_shear.resize(n * stride, [0.0; 3]);
        }
        // Index of each wall among the frictional walls (usize::MAX if frictionless).
        let mut fric_slot = [usize::MAX; 16];
        {
            let mut q = 0;
            for (w, wall) in self.walls.iter().enumerate() {
                if wall.friction > 0.0 && w < 16 {
                    fric_slot[w] = q;
                    q += 1;
                }
            }
        }
        assert!(n_walls <= 16, "at most 16 walls are supported");
        let law = self.law;
        let alpha = self.params.local_damping;
        let g = self.params.gravity.unwrap_or([0.0; 3]);
        let h = 0.5 * dt;
        let walls = &self.walls;
        let pairs = &self.pairs;
        let p = &mut self.particles;
        let (pos, radius, mass, inv_mass, inv_inertia) =
            (&p.position, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia);
        p.force
            .par_chunks_mut(PARTICLE_CHUNK)
            .zip(p.torque.par_chunks_mut(PARTICLE_CHUNK))
            .zip(p.velocity.par_chunks_mut(PARTICLE_CHUNK))
            .zip(p.omega.par_chunks_mut(PARTICLE_CHUNK))
            .zip(self.wall_shear.par_chunks_mut(PARTICLE_CHUNK * stride))
            .zip(self.wall_acc.par_chunks_mut(wall_chunk))
            .zip(self.flags.par_iter_mut())
            .with_min_len(MIN_CHUNKS_PER_TASK)
            .enumerate()
            .for_each(|(c, ((((((fs, ts), vs), ws), wsh), acc), flag))| {
                let base = c * PARTICLE_CHUNK;
                for k in 0..fs.len() {
                    let i = base + k;
                    let x = pos[i];
                    let r = radius[i];
                    let mut f = [0.0; 3];
                    let mut t = [0.0; 3];
                    let a = pairs.incidence_start[i] as usize;
                    let b = pairs.incidence_start[i + 1] as usize;
                    for &e in &pairs.incidence[a..b] {
                        let o = &pairs.out[(e >> 1) as usize];
                        if e & 1 == 0 {
                            f = add(f, o.force);
                            if FRICTION {
                                t = axpy(t, o.arm_i, o.torque_dir);
                            }
                        } else {
                            f = sub(f, o.force);
                            if FRICTION {
                                t = axpy(t, o.arm_j, o.torque_dir);
                            }
                        }
                    }
                    let v = vs[k];
                    let w = ws[k];
                    for (wi, wall) in walls.iter().enumerate() {
                        let fq = fric_slot[wi];
                        let Some(cw) = wall.contact(x, r) else {
                            if FRICTION && fq != usize::MAX {
                                wsh[k * stride + fq] = [0.0; 3];
                            }
                            continue;
                        };
                        let delta = cw.overlap;
                        if delta > r && flag.kind == 0 {
                            *flag = ChunkFlag {
                                slot: i,
                                kind: 2,
                                wall: wi,
                            };
                        }
                        let nrm = cw.normal;
                        let sqrt_rd = (r * delta).sqrt();
                        let fel = law.hertz_k * sqrt_rd * delta;
                        let arm = r - 0.5 * delta;
                        let mut fnorm = fel;
                        let mut ft = [0.0; 3];
                        if VISCOUS || FRICTION {
                            let mut vrel = sub(v, cw.wall_velocity);
                            if FRICTION {
                                vrel = sub(vrel, scale(cross(w, nrm), arm));
                            }
                            let vn = dot(vrel, nrm);
                            if VISCOUS {
                                let m_eff = 1.0 / inv_mass[i];
                                let kn = 2.0 * law.e_star * sqrt_rd;
                                fnorm = (fnorm - law.damping_c * (m_eff * kn).sqrt() * vn).max(0.0);
                            }
                            if FRICTION && fq != usize::MAX {
                                let vt = sub(vrel, scale(nrm, vn));
                                let sref = &mut wsh[k * stride + fq];
                                let s = rotate_history(*sref, nrm);
                                let s = axpy(s, dt, vt);
                                let kt = 8.0 * law.g_star * sqrt_rd;
                                let (fts, s) = coulomb(s, kt, wall.friction * fel);
                                *sref = s;
                                // Force on the sphere opposes its displacement relative to the wall.
                                ft = scale(fts, -1.0);
                                t = add(t, cross(scale(nrm, -arm), ft));
                            }
                        }
                        let fw = axpy(ft, fnorm, nrm);
                        f = add(f, fw);
                        let cp = axpy(x, -arm, nrm);
                        let aw = &mut acc[wi];
                        aw.force = sub(aw.force, fw);
                        aw.moment = sub(aw.moment, cross(sub(cp, wall.reference_point()), fw));
                        aw.contacts += 1;
                    }
                    if GRAV {
                        f = axpy(f, mass[i], g);
                    }
                    if DAMP {
                        for d in 0..3 {
                            f[d] -= alpha * f[d].abs() * sign(v[d]);
                            t[d] -= alpha * t[d].abs() * sign(w[d]);
                        }
                    }
                    fs[k] = f;
                    ts[k] = t;
                    let vn = axpy(v, h * inv_mass[i], f);
                    let wn = axpy(w, h * inv_inertia[i], t);
                    vs[k] = vn;
                    ws[k] = wn;
                    if flag.kind == 0
                        && !(is_finite(f) && is_finite(t) && is_finite(vn) && is_finite(x))
                    {
                        *flag = ChunkFlag {
                            slot: i,
                            kind: 1,
                            wall: 0,
                        };
                    }
                }
            });
        for (wi, wall) in self.walls.iter_mut().enumerate() {
            let mut f = [0.0; 3];
            let mut m = [0.0; 3];
            let mut cnt = 0;
            for c in 0..n_chunks {
                let a = &self.wall_acc[c * n_walls + wi];
                f = add(f, a.force);
                m = add(m, a.moment);
                cnt += a.contacts;
            }
            wall.force = f;
            wall.moment = m;
            wall.n_contacts = cnt;
        }
        if let Some(fl) = self.flags.iter().find(|f| f.kind != 0) {
            let id = self.particles.id[fl.slot];
            return Err(match fl.kind {
                1 => StepError::NonFinite {
                    id,
                    step: self.steps + 1,
                    what: "force, velocity or position",
                },
                _ => StepError::Escaped {
                    id,
                    step: self.steps + 1,
                    wall: fl.wall,
                },
            });
        }
        Ok(())
    }

    /// Elastic energy stored in all contacts: Hertz normal energy plus the tangential spring
    /// energy (1/2) kt |s|^2, J.
    pub fn elastic_energy(&self) -> f64 {
        let mut e = 0.0;
        let p = &self.particles;
        for (k, o) in self.pairs.out.iter().enumerate() {
            if o.overlap > 0.0 {
                let (i, j) = (self.pairs.i(k), self.pairs.j(k));
                let r_eff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                e += self.law.hertz_energy(r_eff, o.overlap);
                if !self.pairs.shear.is_empty() {
                    let kt = 8.0 * self.law.g_star * (r_eff * o.overlap).sqrt();
                    e += 0.5 * kt * norm2(self.pairs.shear[k]);
                }
            }
        }
        for i in 0..p.len() {
            for w in &self.walls {
                if let Some(c) = w.contact(p.position[i], p.radius[i]) {
                    e += self.law.hertz_energy(p.radius[i], c.overlap);
                }
            }
        }
        e
    }

    /// Kinetic (translational + rotational, true masses) plus elastic plus gravitational
    /// potential energy, J.
    pub fn total_energy(&self) -> f64 {
        let mut e = self.particles.kinetic_energy() + self.elastic_energy();
        if let Some(g) = self.params.gravity {
            for i in 0..self.particles.len() {
                e -= self.particles.mass[i] * dot(g, self.particles.position[i]);
            }
        }
        e
    }

    /// Mean number of contacts per particle (pairs counted at both ends, walls once), from
    /// the last force evaluation.
    pub fn mean_contacts(&self) -> f64 {
        let n = self.particles.len();
        if n == 0 {
            return 0.0;
        }
        let walls: usize = self.walls.iter().map(|w| w.n_contacts).sum();
        (2 * self.pairs.n_touching() + walls) as f64 / n as f64
    }

    /// Unbalanced-force ratio: mean |resultant force| over mean |contact normal force|,
    /// from the last force evaluation (the local-damping reduction is undone exactly).
    pub fn unbalanced_force_ratio(&self) -> f64 {
        let p = &self.particles;
        let alpha = self.params.local_damping;
        let mut res = 0.0;
        for i in 0..p.len() {
            let mut f = p.force[i];
            if alpha > 0.0 {
                for (fd, vd) in f.iter_mut().zip(p.velocity[i]) {
                    let s = sign(*fd) * sign(vd);
                    *fd /= 1.0 - alpha * s;
                }
            }
            res += norm(f);
        }
        let mut cf = 0.0;
        let mut nc = 0usize;
        for o in &self.pairs.out {
            if o.overlap > 0.0 {
                cf += o.normal_force;
                nc += 1;
            }
        }
        if nc == 0 || p.is_empty() {
            return f64::INFINITY;
        }
        (res / p.len() as f64) / (cf / nc as f64)
    }
}

#[inline(always)]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Projects a tangential history vector onto the plane normal to `n`, keeping its length
/// (the contact plane rotates with the grains).
#[inline(always)]
fn rotate_history(s: Vec3, n: Vec3) -> Vec3 {
    let sn = dot(s, n);
    if sn == 0.0 {
        return s;
    }
    let old = norm2(s);
    let s2 = sub(s, scale(n, sn));
    let new = norm2(s2);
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

/// Hertz–Mindlin force of one listed pair `key = (i << 32) | j`; updates its tangential
/// history `shear` (displacement of j relative to i at the contact, m).
#[inline(always)]
fn pair_force<const FRICTION: bool, const VISCOUS: bool>(
    p: &ParticleSet,
    law: &ContactLaw,
    dt: f64,
    key: u64,
    shear: &mut Vec3,
) -> PairForce {
    let i = (key >> 32) as usize;
    let j = (key & 0xffff_ffff) as usize;
    let xi = p.position[i];
    let xj = p.position[j];
    let d = sub(xj, xi);
    let dist2 = norm2(d);
    let ri = p.radius[i];
    let rj = p.radius[j];
    let sum = ri + rj;
    if dist2 >= sum * sum {
        if FRICTION {
            *shear = [0.0; 3];
        }
        return PairForce::default();
    }
    let dist = dist2.sqrt();
    let nrm = scale(d, 1.0 / dist);
    let delta = sum - dist;
    let r_eff = ri * rj / sum;
    let sqrt_rd = (r_eff * delta).sqrt();
    let fel = law.hertz_k * sqrt_rd * delta;
    let arm_i = ri - 0.5 * delta;
    let arm_j = rj - 0.5 * delta;
    let mut fnorm = fel;
    let mut ft_i = [0.0; 3];
    let mut tdir = [0.0; 3];
    if VISCOUS || FRICTION {
        let mut vrel = sub(p.velocity[j], p.velocity[i]);
        if FRICTION {
            let wi = p.omega[i];
            let wj = p.omega[j];
            vrel = sub(
                vrel,
                add(scale(cross(wj, nrm), arm_j), scale(cross(wi, nrm), arm_i)),
            );
        }
        let vn = dot(vrel, nrm);
        if VISCOUS {
            let m_eff = 1.0 / (p.inv_mass[i] + p.inv_mass[j]);
            let kn = 2.0 * law.e_star * sqrt_rd;
            fnorm = (fnorm - law.damping_c * (m_eff * kn).sqrt() * vn).max(0.0);
        }
        if FRICTION {
            let vt = sub(vrel, scale(nrm, vn));
            let s = rotate_history(*shear, nrm);
            let s = axpy(s, dt, vt);
            let kt = 8.0 * law.g_star * sqrt_rd;
            let (f, s) = coulomb(s, kt, law.friction * fel);
            *shear = s;
            ft_i = f;
            tdir = cross(nrm, ft_i);
        }
    }
    PairForce {
        force: axpy(ft_i, -fnorm, nrm),
        torque_dir: tdir,
        arm_i,
        arm_j,
        normal_force: fnorm,
        overlap: delta,
    }
}
