//! The force pass of a step: sphere–sphere contacts scattered onto the particles, then walls,
//! body forces, local damping and the second half kick.
//!
//! **Pairs.** The listed pairs are evaluated in ascending pair order (sorted keys (i, j),
//! i < j) and each pair's force and torques are added to its two particles as soon as it is
//! evaluated, so every particle sums its pair contributions in ascending pair order:
//! - on one thread, a single loop over the pairs;
//! - on T threads, the particles are cut into T segments of whole chunks, chosen so that the
//!   segments' internal pairs are balanced ([`Segments::balanced_bounds`]). A pair whose second
//!   particle lies in a later segment than its first (a *cross* pair) is evaluated first, all
//!   of them in parallel, in T runs (their history copied out, then back by the segment that
//!   owns it); then the segments run in parallel, each adding first the cross pairs that end
//!   in it (their indices are below those of all its own pairs, whose first particle lies in
//!   the segment) and then its own pairs in order, taking the cross ones from the first phase.
//!
//!   Slots follow space after a spatial sort, but fragments take new slots at the end of the
//!   array, so after much crushing a third of the pairs of a two-way split are cross pairs
//!   (33-38 % in the late window of `bench --scene crush`; counted in
//!   [`crate::counters::PairSplit`]). Cut by the segment of their first particle, all of them
//!   fell to the first task; they are now cut into runs of their own.
//!
//!   **Balance by measured time.** A pair costs more when its spheres touch than when they
//!   are only listed, so equal pair counts are not equal work (in that window the segment of
//!   the early, large grains took 57 % of the second phase with 50 % of its pairs). Each
//!   task therefore adds its busy time to its segment's or run's total, and the next split
//!   (at the next neighbour-list build) weights each chunk's pairs by the measured cost per
//!   pair of the segment that held it, and cuts the cross runs where the measured time per
//!   pair, taken as constant within each former run, integrates to equal shares
//!   ([`Segments::cross_runs`]). A split without a measurement (the first, or after a change
//!   of thread count) balances pair counts. The split depends on timing, so it differs from
//!   run to run, but the results do not depend on the split (next paragraph).
//!
//! Either way each particle's sum is taken over the same terms in the same order, so results
//! are bitwise identical for any number of threads. (They are also those of the earlier
//! scheme, one force record per pair summed per particle in ascending pair order: pairs that
//! do not touch added exact zeros to sums that start at +0.)
//!
//! Every pair also leaves its [`PairForce`](crate::geometry::pairs::PairForce) record (zero
//! when not touching) for the analyses that read contacts after a step (particle stresses,
//! energies, contact counts).
//!
//! **Walls and particles.** Then, per fixed chunk of particles in parallel: the wall contacts
//! (wall by wall, testing only the particles listed near the wall at the last neighbour-list
//! rebuild), gravity, local damping and the second half kick. Wall loads are summed per chunk,
//! then over chunks in chunk order.
//!
//! **State and workspace.** Like a stage of rapier's pipeline, the pass is a struct that owns
//! its workspace ([`ForcePass`]: the packed particles, the pair-force accumulators, the
//! per-pair constants, the parallel split, the near-wall candidate lists, the per-chunk wall
//! loads and problem flags, the released pairs of this step) and is handed the state sets it
//! works on ([`PassState`]: particles, pairs, walls, sphere–wall history, sibling releases),
//! the contact law and the integration parameters by the [`super::World`] that owns them. The
//! workspace holds nothing a checkpoint needs: everything in it is rebuilt from the state
//! (the packed particles each step, the rest at a neighbour-list build), so the pass does not
//! depend on the `World` and a restored world steps bitwise as one that never stopped.
//!
//! **Files.** The module is cut along those seams: [`segments`] holds the parallel split of
//! the pairs (segments, cross runs, their measured busy time), [`pairs`] the pair stage (the
//! sibling releases of the step, the per-pair constants, the evaluation and the scatter in
//! ascending pair order, on one thread or in the two phases), and [`finish`] the walls and
//! particles stage (the near-wall candidate lists, the wall contacts, body forces, local
//! damping, the second half kick and the problems found). This file holds the pass itself:
//! its state sets, its workspace and [`ForcePass::run`], which calls the two stages with
//! their features chosen once (monomorphised switches). The stages are methods of
//! [`ForcePass`] on its own workspace; none of them knows the `World`.

mod finish;
mod pairs;
mod segments;

use super::error::StepError;
use super::release::SiblingRelease;
use crate::counters::Counters;
pub(crate) use crate::dynamics::contact_law::PairConst;
pub(crate) use crate::dynamics::contact_model::Body;
use crate::dynamics::{IntegrationParameters, ParticleSet};
use crate::geometry::{PairList, Wall};
use crate::math::*;
pub(super) use finish::sign;
use finish::{ChunkFlag, WallAcc};
use segments::Segments;

/// The contact law of the pass: the `World`'s law, whose kernels the pass calls through
/// [`ContactModel`](crate::dynamics::contact_model::ContactModel) (a second law is a new type
/// implementing it, and this alias).
pub(crate) type Law = crate::dynamics::ContactLaw;

/// Particles per parallel task in the integration and gather passes.
pub(crate) const PARTICLE_CHUNK: usize = 256;
/// Fewest particle chunks a parallel task takes (small scenes run on one thread, without
/// synchronisation; the split never changes results, only who computes them).
pub(super) const MIN_CHUNKS_PER_TASK: usize = 4;

/// True when some contact needs tangential history (grain friction of `law` or a wall's
/// friction > 0).
pub(crate) fn has_friction(law: &Law, walls: &[Wall]) -> bool {
    law.friction > 0.0 || walls.iter().any(|w| w.friction > 0.0)
}

/// Columns of the sphere–wall history per particle: the number of frictional walls, at
/// least 1.
pub(crate) fn wall_stride(walls: &[Wall]) -> usize {
    walls.iter().filter(|w| w.friction > 0.0).count().max(1)
}

/// The state sets one force pass reads and writes, borrowed from the `World` that owns them.
pub(crate) struct PassState<'a> {
    /// The grains: the pass reads their masses and ids, and writes force, torque, velocity
    /// and spin (positions were moved by the first half kick).
    pub particles: &'a mut ParticleSet,
    /// The listed pairs: the pass writes their records and tangential history.
    pub pairs: &'a mut PairList,
    /// The walls: the pass writes their loads (force, moment, contacts, stiffness).
    pub walls: &'a mut [Wall],
    /// Sphere–wall tangential history, `wall_shear[p * stride + q]` for the q-th frictional
    /// wall ([`wall_stride`]), m.
    pub wall_shear: &'a mut Vec<Vec3>,
    /// Sibling releases in progress: advanced by one step, ended ones dropped.
    pub release: &'a mut Vec<SiblingRelease>,
}

/// The step a force pass belongs to.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PassStep {
    /// Time step of the contact kernels (viscous damping, history increments), s: the
    /// world's current step, also when only forces are evaluated.
    pub pair_dt: f64,
    /// Time step of the second half kick, s (0: forces only, nothing moves).
    pub dt: f64,
    /// Number of the step being taken (1 for the first), reported in a [`StepError`].
    pub step: u64,
}

/// The force pass and its workspace (see the module documentation). Every buffer is
/// scratch: rebuilt from the state it is handed, never saved.
#[derive(Clone, Debug)]
pub(crate) struct ForcePass {
    /// Packed copy of the particle fields the pass reads, loaded by the first half kick.
    bodies: Vec<Body>,
    /// Pair force and torque sums of each particle (cleared by the first half kick).
    acc: Vec<Acc>,
    /// Contact-law constants of each listed pair, and the (list version, law) they are for.
    pair_k: Vec<PairConst>,
    pair_k_stamp: Option<(u64, Law)>,
    /// How the pairs are split between parallel tasks.
    segments: Segments,
    /// Particles that may touch each wall before the next rebuild, per chunk and wall:
    /// `wall_cand[wall_cand_start[c * n_walls + w]..wall_cand_start[c * n_walls + w + 1]]`.
    wall_cand: Vec<u32>,
    wall_cand_start: Vec<u32>,
    /// Per-chunk partial wall loads, `wall_acc[c * n_walls + w]`.
    wall_acc: Vec<WallAcc>,
    /// The first problem found in each chunk of particles.
    flags: Vec<ChunkFlag>,
    /// (pair, allowance) of the released sibling pairs in this force evaluation, by pair.
    release_pairs: Vec<(usize, f64)>,
    /// Set when the releases' pair indices must be looked up again (the pairs or the
    /// particles changed).
    release_dirty: bool,
    /// Counts neighbour-list builds (keys the parallel split and the pair constants).
    list_version: u64,
    /// Segments of the pair pass whatever the pool's threads (`None`: one per thread, capped
    /// by the chunks); set by [`super::World::set_pair_segments`], a benchmark's knob.
    pub(super) segments_override: Option<usize>,
}

impl Default for ForcePass {
    fn default() -> Self {
        Self {
            bodies: Vec::new(),
            acc: Vec::new(),
            pair_k: Vec::new(),
            pair_k_stamp: None,
            segments: Segments::default(),
            wall_cand: Vec::new(),
            wall_cand_start: Vec::new(),
            wall_acc: Vec::new(),
            flags: Vec::new(),
            release_pairs: Vec::new(),
            release_dirty: true,
            list_version: 0,
            segments_override: None,
        }
    }
}

/// Sum of the pair forces (N) and torques (N m) on one particle.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Acc {
    pub f: Vec3,
    pub t: Vec3,
}

impl ForcePass {
    /// Clears the pair-force accumulators and sizes the packed particle copy for `n`
    /// particles, and hands both to the first half kick, which fills the copy.
    pub(crate) fn kick_buffers(&mut self, n: usize) -> (&mut [Body], &mut [Acc]) {
        self.bodies.resize(n, Body::default());
        self.acc.resize(n, Acc::default());
        (&mut self.bodies, &mut self.acc)
    }

    /// Loads the packed particle copy and clears the accumulators as the first half kick
    /// does, without moving anything (for a force evaluation at rest).
    pub(crate) fn load_bodies(&mut self, p: &ParticleSet) {
        self.bodies.clear();
        self.bodies.extend((0..p.len()).map(|i| Body {
            x: p.position[i],
            r: p.radius[i],
            v: p.velocity[i],
            inv_m: p.inv_mass[i],
            w: p.omega[i],
            _pad: 0.0,
        }));
        self.acc.clear();
        self.acc.resize(p.len(), Acc::default());
    }

    /// The neighbour list was rebuilt: the parallel split, the pair constants and the
    /// releases' pair indices are made again at the next pass.
    pub(crate) fn neighbours_rebuilt(&mut self) {
        self.list_version += 1;
        self.release_dirty = true;
    }

    /// Particles were added or removed: the releases' pair indices are looked up again.
    pub(crate) fn particles_changed(&mut self) {
        self.release_dirty = true;
    }

    /// Pair forces, walls, body forces, damping and the second half kick (`at.dt` = 0:
    /// forces only) on the state sets `s`, from the packed particles and cleared accumulators
    /// left by the first half kick ([`ForcePass::kick_buffers`] or
    /// [`ForcePass::load_bodies`]), with the contact law `law` and the damping and gravity of
    /// `params`; stage timers into `counters` when they are enabled. See the module
    /// documentation.
    pub(crate) fn run(
        &mut self,
        mut s: PassState<'_>,
        law: &Law,
        params: &IntegrationParameters,
        at: PassStep,
        counters: &mut Counters,
    ) -> Result<(), StepError> {
        self.prepare_release(&mut s, law);
        let fr = has_friction(law, s.walls);
        let visc = law.damping_c > 0.0;
        let rel = !self.release_pairs.is_empty();
        let t1 = counters.enabled.then(std::time::Instant::now);
        let pdt = at.pair_dt;
        match (fr, visc, rel) {
            (false, false, false) => {
                self.pair_scatter::<false, false, false>(&mut s, law, pdt, counters)
            }
            (false, true, false) => {
                self.pair_scatter::<false, true, false>(&mut s, law, pdt, counters)
            }
            (true, false, false) => {
                self.pair_scatter::<true, false, false>(&mut s, law, pdt, counters)
            }
            (true, true, false) => {
                self.pair_scatter::<true, true, false>(&mut s, law, pdt, counters)
            }
            (false, false, true) => {
                self.pair_scatter::<false, false, true>(&mut s, law, pdt, counters)
            }
            (false, true, true) => {
                self.pair_scatter::<false, true, true>(&mut s, law, pdt, counters)
            }
            (true, false, true) => {
                self.pair_scatter::<true, false, true>(&mut s, law, pdt, counters)
            }
            (true, true, true) => self.pair_scatter::<true, true, true>(&mut s, law, pdt, counters),
        }
        if let Some(t1) = t1 {
            counters.pair_forces.total += t1.elapsed();
            counters.pair_forces.calls += 1;
        }
        if let Some(split) = self.segments.fresh.take() {
            counters.pair_split.add(&split);
        }
        let t2 = counters.enabled.then(std::time::Instant::now);
        let damp = params.local_damping > 0.0;
        let grav = params.gravity.is_some();
        macro_rules! go {
            ($($f:literal $v:literal $d:literal $g:literal),*) => {
                match (fr, visc, damp, grav) {
                    $(($f, $v, $d, $g) => {
                        self.finish_impl::<$f, $v, $d, $g>(&mut s, law, params, at)
                    })*
                }
            };
        }
        let r = go!(
            false false false false, false false false true, false false true false,
            false false true true, false true false false, false true false true,
            false true true false, false true true true, true false false false,
            true false false true, true false true false, true false true true,
            true true false false, true true false true, true true true false,
            true true true true
        );
        if let Some(t2) = t2 {
            counters.gather.total += t2.elapsed();
            counters.gather.calls += 1;
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::particles::NewParticle;
    use crate::dynamics::Material;
    use crate::pipeline::World;
    use rand::{Rng, SeedableRng};

    /// Lattice spacing of the test packing, m.
    const H: f64 = 1.97e-3;

    /// 16 × 16 × 20 = 5120 polydisperse frictional, damped spheres (radius 0.975 to 1 mm) on a
    /// jittered cubic lattice of spacing `H`, so that about half the neighbours overlap (by up
    /// to 30 um), with random velocities and spins; gravity if asked. With `scrambled` the
    /// spheres take their slots in random order (as fragments do after much crushing), so
    /// that about half the pairs of a two-way split are cross pairs.
    fn packed_world(walls: Vec<Wall>, gravity: bool, scrambled: bool) -> World {
        let material = Material {
            friction: 0.5,
            restitution: Some(0.5),
            ..Material::default()
        };
        let params = IntegrationParameters {
            gravity: gravity.then_some([0.0, 0.0, -9.81]),
            ..IntegrationParameters::default()
        };
        let mut w = World::new(material, params, walls).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut ps = Vec::new();
        for a in 0..16 {
            for b in 0..16 {
                for c in 0..20 {
                    let jitter = [0, 1, 2].map(|_| rng.gen_range(-1e-5..1e-5));
                    let x = add([a as f64, b as f64, c as f64 + 0.6].map(|q| H * q), jitter);
                    let mut p = NewParticle::at_rest(x, 1e-3 * rng.gen_range(0.975..1.0));
                    p.velocity = [0, 1, 2].map(|_| rng.gen_range(-0.05..0.05));
                    p.omega = [0, 1, 2].map(|_| rng.gen_range(-50.0..50.0));
                    ps.push(p);
                }
            }
        }
        if scrambled {
            for k in (1..ps.len()).rev() {
                ps.swap(k, rng.gen_range(0..=k));
            }
        }
        w.add_particles(&ps);
        w.compute_forces().unwrap();
        w
    }

    fn in_pool(w: &mut World, threads: usize, steps: u64) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| w.run(steps)).unwrap();
    }

    fn bits(v: &[Vec3]) -> Vec<[u64; 3]> {
        v.iter().map(|x| x.map(f64::to_bits)).collect()
    }

    /// The scatter sums equal, bit for bit, the per-particle sums of the pair records taken in
    /// ascending pair order through the incidence lists (no walls, no body forces, `dt` = 0),
    /// whether the pass ran on one segment or on several.
    #[test]
    fn scatter_equals_ordered_sum_of_records() {
        for threads in [1, 4] {
            let mut w = packed_world(Vec::new(), false, false);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| w.compute_forces()).unwrap();
            assert_eq!(
                w.pass.segments.count(),
                threads,
                "segments for {threads} threads"
            );
            if threads > 1 {
                assert!(!w.pass.segments.cross.is_empty(), "no cross pair to test");
            }
            let touching = w.pairs.n_touching();
            assert!(touching > w.particles.len(), "only {touching} contacts");
            let pr = &w.pairs;
            for i in 0..w.particles.len() {
                let (mut f, mut t) = ([0.0; 3], [0.0; 3]);
                let r = w.particles.radius[i];
                let e = &pr.incidence
                    [pr.incidence_start[i] as usize..pr.incidence_start[i + 1] as usize];
                for &e in e {
                    let o = &pr.out[(e >> 1) as usize];
                    if e & 1 == 0 {
                        f = add(f, o.force);
                    } else {
                        f = sub(f, o.force);
                    }
                    t = axpy(t, o.arm(r), o.torque_dir);
                }
                assert_eq!(
                    bits(&[f, t]),
                    bits(&[w.particles.force[i], w.particles.torque[i]])
                );
            }
        }
    }

    /// With walls (one frictional) and gravity, 1, 3 and 4 threads give bitwise identical
    /// trajectories over 100 steps, in spatial slot order and in random slot order.
    #[test]
    fn segments_do_not_change_results() {
        for scrambled in [false, true] {
            segments_do_not_change_results_in(scrambled);
        }
    }

    /// In random slot order about half the pairs of a two-way split are cross pairs; the
    /// first phase gives each task an equal run of them, and the split is counted.
    #[test]
    fn cross_pairs_of_a_scrambled_packing_are_shared_equally_between_tasks() {
        let mut w = packed_world(Vec::new(), false, true);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        w.counters = Counters::default();
        pool.install(|| {
            w.rebuild_neighbours();
            w.compute_forces()
        })
        .unwrap();
        let sp = w.counters.pair_split;
        assert_eq!((sp.splits, sp.tasks), (1, 2), "{sp:?}");
        assert_eq!(sp.pairs, w.pairs.keys.len() as u64);
        let cf = sp.cross_fraction().unwrap();
        assert!((0.4..0.6).contains(&cf), "cross fraction {cf}");
        // A first split (no time measured yet) gives equal runs; later ones follow the
        // measured time (`cross_runs_give_each_task_an_equal_share_of_the_measured_time`).
        let mut seg = Segments::default();
        seg.plan(&w.pairs.keys, w.particles.len(), 2, 1);
        let tb = &seg.cross_tb;
        let (a, b) = (tb[1] - tb[0], tb[2] - tb[1]);
        assert!(a.abs_diff(b) <= 1, "runs of {a} and {b} cross pairs");
        // With two segments every cross pair starts in the first.
        assert_eq!(seg.cross_bounds[1], seg.cross.len());
    }

    /// Two segments forced in a one-thread pool (the benchmark's `--segments 2`) run the
    /// two-phase scheme one task after the other, with the results of the single loop.
    #[test]
    fn forced_segments_on_one_thread_give_the_single_loops_results() {
        let base = packed_world(Vec::new(), false, true);
        let mut plain = base.clone();
        in_pool(&mut plain, 1, 50);
        assert_eq!(plain.pass.segments.count(), 1);
        let mut forced = base.clone();
        forced.set_pair_segments(Some(2));
        in_pool(&mut forced, 1, 50);
        assert_eq!(forced.pass.segments.count(), 2);
        assert!(bits(&plain.particles.position) == bits(&forced.particles.position));
        assert!(bits(&plain.particles.force) == bits(&forced.particles.force));
        assert!(bits(&plain.pairs.shear) == bits(&forced.pairs.shear));
        assert!(plain.pairs.out == forced.pairs.out);
    }

    fn segments_do_not_change_results_in(scrambled: bool) {
        // Each wall slightly overlaps the outermost spheres: bottom, top, a side plane and a
        // cylinder around the lattice (corner column at 15/sqrt(2) H from the axis).
        let c = 7.5 * H;
        let walls = vec![
            Wall::plane([0.0, 0.0, 0.6 * H - 0.98e-3], [0.0, 0.0, 1.0]).with_friction(0.3),
            Wall::plane([0.0, 0.0, 19.6 * H + 0.98e-3], [0.0, 0.0, -1.0]),
            Wall::plane([-0.98e-3, 0.0, 0.0], [1.0, 0.0, 0.0]),
            Wall::cylinder(c, c, c * 2f64.sqrt() + 0.99e-3),
        ];
        let base = packed_world(walls, true, scrambled);
        let mut runs = Vec::new();
        for threads in [1, 3, 4] {
            let mut w = base.clone();
            in_pool(&mut w, threads, 100);
            assert_eq!(w.pass.segments.count(), threads);
            runs.push(w);
        }
        let a = &runs[0];
        assert!(
            a.walls.iter().all(|w| w.n_contacts > 0),
            "a wall has no contact"
        );
        for b in &runs[1..] {
            let (pa, pb) = (&a.particles, &b.particles);
            assert!(bits(&pa.position) == bits(&pb.position));
            assert!(bits(&pa.velocity) == bits(&pb.velocity));
            assert!(bits(&pa.omega) == bits(&pb.omega));
            assert!(bits(&pa.force) == bits(&pb.force));
            assert!(bits(&pa.torque) == bits(&pb.torque));
            assert!(bits(&a.pairs.shear) == bits(&b.pairs.shear));
            assert!(bits(&a.wall_shear) == bits(&b.wall_shear));
            assert!(a.pairs.out == b.pairs.out);
            for (wa, wb) in a.walls.iter().zip(&b.walls) {
                assert!(bits(&[wa.force, wa.moment]) == bits(&[wb.force, wb.moment]));
            }
        }
    }
}
