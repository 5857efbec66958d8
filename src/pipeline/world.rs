//! The [`World`]: particles, walls, contacts and the time-stepping pipeline.
//!
//! One step of velocity Verlet:
//! 1. half kick and drift: v += dt/2 F/m, w += dt/2 T/I, x += dt v;
//! 2. walls move by their velocity;
//! 3. the neighbour list is rebuilt if any particle moved more than skin/2 since the last
//!    build (or the particle set changed);
//! 4. pair forces (Hertz–Mindlin), added to both particles of each listed pair as it is
//!    evaluated, pairs in ascending order (see [`super::force_pass`] for the parallel split);
//! 5. per particle in parallel: wall contacts, gravity, local damping, then the second half
//!    kick.
//!
//! Every sum is taken in a fixed order (per particle: its pairs in ascending order, then the
//! walls in order; wall loads: fixed-chunk partial sums in chunk order), so results are
//! bitwise identical for any number of threads.
//!
//! Features a scene does not use are compiled out of the hot loops: the pair and gather
//! kernels are monomorphised on friction, viscous damping, local damping and gravity.
//!
//! The `World` owns the state sets (particles, walls, pairs and their history, sibling
//! releases, time) and the neighbour list; the force pass ([`super::force_pass::ForcePass`])
//! owns its scratch buffers and is handed the state sets for each pass. The dependency goes
//! one way: this module uses the force pass, the force pass does not know the `World`.

use super::error::StepError;
use super::force_pass::{
    self, sign, Body, ForcePass, PassState, PassStep, MIN_CHUNKS_PER_TASK, PARTICLE_CHUNK,
};
pub use super::release::SiblingRelease;
use crate::counters::Counters;
use crate::dynamics::contact_law::ContactLaw;
use crate::dynamics::integration::{
    fines_inertia_factor, impact_factor_bound, SKIN_FLOOR_FRACTION,
};
use crate::dynamics::particles::NewParticle;
use crate::dynamics::{IntegrationParameters, Material, ParticleSet};
use crate::error::InvalidValue;
use crate::geometry::{HierarchicalGrid, PairKey, PairList, Wall, WallShape};
use crate::math::*;
use rayon::prelude::*;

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
    /// Sibling pairs whose initial overlap is being released.
    pub release: Vec<SiblingRelease>,
    /// The force pass with its workspace.
    pub(super) pass: ForcePass,
    grid: HierarchicalGrid,
    skin: f64,
    ref_pos: Vec<Vec3>,
    /// Wall shapes at the last neighbour-list build.
    wall_ref: Vec<WallShape>,
    needs_rebuild: bool,
    max_disp2: f64,
    key_scratch: Vec<PairKey>,
    disp_partial: Vec<f64>,
    /// Whether each step bounds the fines' inertia factor by the impact condition
    /// ([`World::set_fines_impact_guard`]). Default true. Held here, not in
    /// [`IntegrationParameters`], whose positional encoding is part of the checkpoint layout;
    /// a simulation sets it from its configuration.
    fines_impact_guard: bool,
    /// The largest fines inertia factor ([`World::set_fines_max_factor`]); infinite by
    /// default. Held here for the same reason as `fines_impact_guard`.
    fines_max_factor: f64,
}

impl World {
    /// An empty world. Fails with the offending field (`material.*`, `params.*`,
    /// `walls[k].*`) if a parameter is out of range.
    pub fn new(
        material: Material,
        params: IntegrationParameters,
        walls: Vec<Wall>,
    ) -> Result<Self, InvalidValue> {
        material.validate().map_err(|e| e.in_section("material"))?;
        params.validate().map_err(|e| e.in_section("params"))?;
        for (k, w) in walls.iter().enumerate() {
            if !(w.friction >= 0.0 && w.friction.is_finite()) {
                return Err(InvalidValue::new(
                    format!("walls[{k}].friction"),
                    w.friction,
                    "must be a finite number >= 0",
                ));
            }
        }
        let law = ContactLaw::new(&material);
        let mut particles = ParticleSet::new(material.density, params.density_scale);
        particles.fines_inertia_radius = params.fines_inertia_radius();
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
            release: Vec::new(),
            pass: ForcePass::default(),
            grid: HierarchicalGrid::default(),
            skin: 0.0,
            ref_pos: Vec::new(),
            wall_ref: Vec::new(),
            needs_rebuild: true,
            max_disp2: 0.0,
            key_scratch: Vec::new(),
            disp_partial: Vec::new(),
            fines_impact_guard: true,
            fines_max_factor: f64::INFINITY,
        };
        w.update_time_step();
        Ok(w)
    }

    /// True when some contact needs tangential history (grain or wall friction > 0).
    pub fn has_friction(&self) -> bool {
        force_pass::has_friction(&self.law, &self.walls)
    }

    /// Columns of [`World::wall_shear`] per particle (the frictional walls, at least 1).
    pub(super) fn wall_stride(&self) -> usize {
        force_pass::wall_stride(&self.walls)
    }

    /// The automatic time step: dt_safety × Rayleigh step of the smallest particle, with the
    /// scaled density; or the fixed one. Zero when there are no particles. With fines inertia
    /// scaling (reference radius r_ref) the smallest particle's step is that of
    /// max(r_min, r_ref): the factor sqrt of [`fines_inertia_factor`], exactly 1 when off.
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
            * fines_inertia_factor(
                self.particles.min_radius(),
                self.params.fines_inertia_radius(),
            )
            .sqrt()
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
        self.pass.particles_changed();
        self.update_time_step();
    }

    /// Reorders particles so that particles close in space are mostly close in memory (the
    /// pair pass then works on a few cache-resident blocks at a time). Contact history follows
    /// the particles; ties keep the current order.
    ///
    /// - Size ratio r_max / r_min <= 2: by the cells of a grid of edge 2 r_max, z, then y, then
    ///   x (every particle's partners lie within the neighbouring layers of cells);
    /// - wider size ranges: along a Morton (Z-order) curve through cells of edge 2 r_min, which
    ///   keeps locality at every scale (coarse cells would hold thousands of fines in arbitrary
    ///   order).
    pub fn sort_spatially(&mut self) {
        let n = self.particles.len();
        if n < 2 {
            return;
        }
        let (r_min, r_max) = (self.particles.min_radius(), self.particles.max_radius());
        let morton = r_max > 2.0 * r_min;
        let h = 2.0 * if morton { r_min } else { r_max };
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
                // Cell coordinates, 21 bits per axis (farther cells share the last one).
                let c = [0, 1, 2].map(|a| (((x[a] - lo[a]) / h) as u64).min((1 << 21) - 1));
                let key = if morton {
                    morton3(c)
                } else {
                    (c[2] << 42) | (c[1] << 21) | c[0]
                };
                (key, k as u32)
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
        // skin = max(skin_factor d_min, SKIN_FLOOR_FRACTION d_max) (`IntegrationParameters`).
        self.skin = (self.params.skin_factor * 2.0 * self.particles.min_radius())
            .max(SKIN_FLOOR_FRACTION * 2.0 * self.particles.max_radius());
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
        self.pass.list_wall_candidates(
            &self.particles,
            &self.walls,
            self.skin,
            &mut self.wall_shear,
        );
        self.wall_ref.clear();
        self.wall_ref.extend(self.walls.iter().map(|w| w.shape));
        self.pass.neighbours_rebuilt();
        self.needs_rebuild = false;
        self.max_disp2 = 0.0;
        self.counters.rebuilds += 1;
        if let Some(t0) = t0 {
            self.counters.neighbour_rebuild.total += t0.elapsed();
            self.counters.neighbour_rebuild.calls += 1;
        }
    }

    /// True when the neighbour list (pairs and wall candidates) must be rebuilt before the
    /// next force evaluation: the particle set changed, a particle moved more than skin/2
    /// since the last build, or a wall moved more than skin/2 (or was added or replaced).
    pub(super) fn list_is_stale(&self) -> bool {
        let half_skin = 0.5 * self.skin;
        self.needs_rebuild
            || self.max_disp2 > half_skin * half_skin
            || self.pairs.incidence_start.len() != self.particles.len() + 1
            || self.walls.len() != self.wall_ref.len()
            || self.walls.iter().zip(&self.wall_ref).any(|(w, r)| {
                let shift = w.shift_from(r);
                shift > half_skin || shift.is_nan()
            })
    }

    /// Evaluates forces at the current positions without moving anything (used after
    /// building a scene so the first step starts from consistent forces).
    pub fn compute_forces(&mut self) -> Result<(), StepError> {
        if self.list_is_stale() {
            self.rebuild_neighbours();
        }
        self.pass.load_bodies(&self.particles);
        self.force_pass(0.0)
    }

    /// The force pass of a step whose second half kick has `dt` seconds (0: forces only):
    /// the pass's workspace handed this world's state sets.
    fn force_pass(&mut self, dt: f64) -> Result<(), StepError> {
        self.force_pass_with_step(self.dt, dt)
    }

    /// [`World::force_pass`] with the tangential increments taken over `pair_dt` seconds.
    fn force_pass_with_step(&mut self, pair_dt: f64, dt: f64) -> Result<(), StepError> {
        let state = PassState {
            particles: &mut self.particles,
            pairs: &mut self.pairs,
            walls: &mut self.walls,
            wall_shear: &mut self.wall_shear,
            release: &mut self.release,
        };
        let at = PassStep {
            pair_dt,
            dt,
            step: self.steps + 1,
        };
        self.pass
            .run(state, &self.law, &self.params, at, &mut self.counters)
    }

    /// Advances the world by one time step of [`World::dt`] seconds, or less where the
    /// fines' impact guard binds ([`World::set_fines_impact_guard`]).
    pub fn step(&mut self) -> Result<(), StepError> {
        let dt = self.guarded_time_step();
        self.counters.steps += 1;
        self.counters.particle_steps += self.particles.len() as u64;
        let t0 = self.counters.enabled.then(std::time::Instant::now);
        self.kick_drift(dt);
        for w in &mut self.walls {
            w.advance(dt);
        }
        if let Some(t0) = t0 {
            self.counters.integrate.total += t0.elapsed();
            self.counters.integrate.calls += 1;
        }
        if self.list_is_stale() {
            self.rebuild_neighbours();
        }
        let r = self.force_pass_with_step(dt, dt);
        self.time += dt;
        self.steps += 1;
        r
    }

    /// Turns the fines' impact guard on or off (on by default; it acts only with fines
    /// inertia scaling, `params.fines_inertia_diameter`). On, every step starts by bounding
    /// each fine's inertia factor by the impact condition at the fastest approach, v_max +
    /// max(v_max, v_wall) with v_max the largest particle speed and v_wall the fastest wall's
    /// (two grains head-on, or a grain and a moving platen)
    /// ([`crate::dynamics::integration::impact_factor_bound`]: a fine hit at that speed is
    /// overlapped by at most one radius, so it can neither be run through nor pass through a
    /// wall), and takes the step as the smaller of [`World::dt`] and the automatic step of
    /// the bounded inertia. Where the bound is above every fine's factor (grains slower than
    /// the condition's speed) the step and the inverses are bitwise those without the guard.
    /// A fine whose bound rises keeps its momentum, so the bound's changes never add kinetic
    /// energy ([`ParticleSet::bound_fines_inertia`]). The bound follows the state
    /// (velocities, radii and the inverses in use) and is recomputed at every step, so a
    /// world restored from its state continues exactly. Off, a fine keeps its factor
    /// (d_ref / d)^2 whatever hits it (docs/physics.md, the impact condition).
    pub fn set_fines_impact_guard(&mut self, on: bool) {
        self.fines_impact_guard = on;
    }

    /// The step this step takes: [`World::dt`], bounded by the fines' impact guard (which
    /// first sets the fines' integration inverses, see [`World::set_fines_impact_guard`]).
    fn guarded_time_step(&mut self) -> f64 {
        let r_ref = self.particles.fines_inertia_radius;
        let bounded = self.fines_impact_guard || self.fines_max_factor.is_finite();
        if !bounded || r_ref <= 0.0 || self.particles.is_empty() {
            return self.dt;
        }
        let mut cap = self.fines_max_factor;
        if self.fines_impact_guard {
            let v = self.particles.max_speed();
            let v_wall = self
                .walls
                .iter()
                .map(|w| norm(w.velocity))
                .fold(0.0, f64::max);
            cap = cap.min(impact_factor_bound(
                self.law.e_star,
                self.particles.density,
                self.particles.density_scale,
                v + v.max(v_wall),
            ));
        }
        if !self.particles.bound_fines_inertia(cap) {
            return self.dt;
        }
        self.counters.fines_bounded_steps += 1;
        let r_min = self.particles.min_radius();
        let bounded = self.params.dt_safety
            * self.material.rayleigh_time_step(r_min)
            * self.params.density_scale.sqrt()
            * fines_inertia_factor(r_min, r_ref).min(cap).sqrt();
        self.dt.min(bounded)
    }

    /// Bounds every fine's inertia factor by `max_factor` (>= 1; infinite: no bound, the
    /// default of a world), at every step like the impact guard and with it
    /// ([`World::set_fines_impact_guard`]): a fine finer than d_ref / sqrt(max_factor) is
    /// integrated with the factor `max_factor`, so its step, and the world's, follows its size
    /// again, sqrt(max_factor) times longer than unscaled. Not part of the stored state; a
    /// simulation sets it from `numerics.fines_inertia_max_factor`.
    pub fn set_fines_max_factor(&mut self, max_factor: f64) {
        self.fines_max_factor = max_factor.max(1.0);
    }

    /// Splits the pair-force pass into `segments` parallel tasks whatever the pool's thread
    /// count (`None`, the default: one per thread; either way at most one per
    /// `MIN_CHUNKS_PER_TASK` chunks of particles). A benchmark's knob: the results do not
    /// depend on the split, bit for bit, only the cost. More segments than threads run the
    /// two-phase scheme's tasks one after another, which measures its own cost on one core
    /// (`dembreak bench --scene crush --segments 2`).
    pub fn set_pair_segments(&mut self, segments: Option<usize>) {
        self.pass.segments_override = segments;
    }

    /// Replaces the grain material (e.g. friction restored after sample preparation).
    pub fn set_material(&mut self, material: Material) -> Result<(), InvalidValue> {
        material.validate().map_err(|e| e.in_section("material"))?;
        self.particles.density = material.density;
        self.law = ContactLaw::new(&material);
        self.material = material;
        self.needs_rebuild = true;
        self.update_time_step();
        Ok(())
    }

    /// Replaces the integration parameters (density scale and time step are re-derived).
    pub fn set_params(&mut self, params: IntegrationParameters) -> Result<(), InvalidValue> {
        params.validate().map_err(|e| e.in_section("params"))?;
        if params.density_scale != self.particles.density_scale
            || params.fines_inertia_radius() != self.particles.fines_inertia_radius
        {
            self.particles
                .set_inertia_scaling(params.density_scale, params.fines_inertia_radius());
        }
        self.params = params;
        self.needs_rebuild = true;
        self.update_time_step();
        Ok(())
    }

    /// Runs `n` steps calling `hook` before each (e.g. a servo setting a wall velocity),
    /// stopping at the first error. Runs on a rayon worker thread, like [`World::run`].
    pub fn run_with(
        &mut self,
        n: u64,
        mut hook: impl FnMut(&mut World) + Send,
    ) -> Result<(), StepError> {
        rayon::scope(|_| {
            for _ in 0..n {
                hook(self);
                self.step()?;
            }
            Ok(())
        })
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

    /// First half kick and drift: v += dt/2 F/m, w += dt/2 T/I, x += dt v. The positions go
    /// to the particle set; the mid-step velocities and spins only to the packed copy the
    /// force pass reads ([`Body`]), whose second half kick writes the particle set's. Also
    /// clears the pair-force accumulators and tracks the largest displacement since the last
    /// neighbour-list build.
    // Not inlined: one call per step, and profiles show the stage by name.
    #[inline(never)]
    fn kick_drift(&mut self, dt: f64) {
        let p = &mut self.particles;
        let n = p.len();
        let n_chunks = n.div_ceil(PARTICLE_CHUNK);
        self.disp_partial.clear();
        self.disp_partial.resize(n_chunks, 0.0);
        let (bodies, accs) = self.pass.kick_buffers(n);
        let h = 0.5 * dt;
        let ref_pos = &self.ref_pos;
        let has_ref = ref_pos.len() == n;
        let (radius, inv_mass, inv_inertia, force, torque) =
            (&p.radius, &p.inv_mass, &p.inv_inertia, &p.force, &p.torque);
        let (velocity, omega) = (&p.velocity, &p.omega);
        p.position
            .par_chunks_mut(PARTICLE_CHUNK)
            .zip(bodies.par_chunks_mut(PARTICLE_CHUNK))
            .zip(accs.par_chunks_mut(PARTICLE_CHUNK))
            .zip(self.disp_partial.par_iter_mut())
            .with_min_len(MIN_CHUNKS_PER_TASK)
            .enumerate()
            .for_each(move |(c, (((xs, bs), accs), dmax))| {
                let base = c * PARTICLE_CHUNK;
                let m = xs.len();
                let range = base..base + m;
                let (radius, inv_mass, inv_inertia) = (
                    &radius[range.clone()],
                    &inv_mass[range.clone()],
                    &inv_inertia[range.clone()],
                );
                let (force, torque) = (&force[range.clone()], &torque[range.clone()]);
                let (vs, ws) = (&velocity[range.clone()], &omega[range.clone()]);
                let refs = if has_ref { &ref_pos[range] } else { &[][..] };
                let (bs, accs) = (&mut bs[..m], &mut accs[..m]);
                let mut dm = 0.0f64;
                for k in 0..m {
                    let im = inv_mass[k];
                    let v = axpy(vs[k], h * im, force[k]);
                    let w = axpy(ws[k], h * inv_inertia[k], torque[k]);
                    let x = axpy(xs[k], dt, v);
                    xs[k] = x;
                    bs[k] = Body {
                        x,
                        r: radius[k],
                        v,
                        inv_m: im,
                        w,
                        _pad: 0.0,
                    };
                    accs[k] = Default::default();
                    if has_ref {
                        // Like f64::max, a NaN displacement is ignored here (a NaN position is
                        // reported by the force pass).
                        let d2 = norm2(sub(x, refs[k]));
                        if d2 > dm {
                            dm = d2;
                        }
                    }
                }
                *dmax = dm;
            });
        let m = self.disp_partial.iter().copied().fold(0.0, f64::max);
        self.max_disp2 = if has_ref { m } else { f64::INFINITY };
    }

    /// Elastic energy stored in all contacts, grain–grain and grain–wall: Hertz normal energy
    /// (8/15) E* sqrt(R*) delta^(5/2) plus the tangential spring energy (1/2) kt |s|^2,
    /// kt = 8 G* sqrt(R* delta), J.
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
        let stride = self.wall_stride();
        let has_wall_shear = self.wall_shear.len() == p.len() * stride;
        for i in 0..p.len() {
            let mut n_fric = 0usize;
            for w in &self.walls {
                let fq = n_fric;
                if w.friction > 0.0 {
                    n_fric += 1;
                }
                if let Some(c) = w.contact(p.position[i], p.radius[i]) {
                    e += self.law.hertz_energy(p.radius[i], c.overlap);
                    if w.friction > 0.0 && has_wall_shear {
                        let kt = 8.0 * self.law.g_star * (p.radius[i] * c.overlap).sqrt();
                        e += 0.5 * kt * norm2(self.wall_shear[i * stride + fq]);
                    }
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
                let v = p.velocity[i];
                for (fd, vd) in f.iter_mut().zip(v) {
                    *fd /= 1.0 - alpha * sign(*fd) * sign(vd);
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

/// Spreads the low 21 bits of `v` to every third bit (bit b goes to bit 3b).
fn spread_bits3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Morton (Z-order) index of cell `c` = (x, y, z), 21 bits per axis: bits interleaved as
/// ... z1 y1 x1 z0 y0 x0.
fn morton3(c: [u64; 3]) -> u64 {
    spread_bits3(c[0]) | (spread_bits3(c[1]) << 1) | (spread_bits3(c[2]) << 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(morton3([1, 0, 0]), 1);
        assert_eq!(morton3([0, 1, 0]), 2);
        assert_eq!(morton3([0, 0, 1]), 4);
        assert_eq!(morton3([3, 5, 6]), 0b110_101_011);
        let m = (1u64 << 21) - 1;
        assert_eq!(morton3([m, m, m]), (1u64 << 63) - 1);
        // Along one axis the order is the coordinate order.
        assert!((0..100).all(|k| morton3([k, 7, 3]) < morton3([k + 1, 7, 3])));
    }

    #[test]
    fn the_skin_follows_the_finest_grain_until_the_floor_of_the_largest_takes_over() {
        let mut w = World::new(
            Material::default(),
            IntegrationParameters::default(),
            Vec::new(),
        )
        .unwrap();
        let grain = |x: f64, r: f64| NewParticle::at_rest([x, 0.0, 0.0], r);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
        // One size: skin_factor (0.1) x d.
        w.add_particles(&[grain(0.0, 1e-3), grain(3e-3, 1e-3)]);
        w.rebuild_neighbours();
        assert!(close(w.skin(), 0.1 * 2e-3), "{}", w.skin());
        // d_max / d_min = 8 (< 10): still 0.1 d_min.
        w.add_particles(&[grain(6e-3, 0.125e-3)]);
        w.rebuild_neighbours();
        assert!(close(w.skin(), 0.1 * 0.25e-3), "{}", w.skin());
        // d_max / d_min = 100: the floor, 0.01 d_max, not 0.1 d_min.
        w.add_particles(&[grain(8e-3, 0.01e-3)]);
        w.rebuild_neighbours();
        assert!(close(w.skin(), SKIN_FLOOR_FRACTION * 2e-3), "{}", w.skin());
    }
}
