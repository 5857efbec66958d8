//! The line of descent of the fine breakages, from a simulation's breakage record
//! (`/breakage`, [`crate::io::BreakageRow`]): what loaded the fine grains that broke, how soon
//! after their own birth they broke, and in which state of the platen.
//!
//! A row's birth is the row whose `fragments` hold its id (the breakage that made it); a row
//! without one is an original grain, or a fragment made before the record began (a run
//! continued from a checkpoint of layout 6 or earlier): those are left out of the birth
//! measures (`n_fine_with_birth` says how many are in). Rounds after birth are counted within
//! one stage (the rounds of a stage are numbered from 0 at each stage), so they are given for
//! the fragments that broke in the stage of their birth; `fine_same_stage_share` says which
//! share that is.
//!
//! Definitions and method: `docs/analysis.md`, "The breakage record".

use crate::io::{BreakageRow, PartnerKind};
use crate::stats::median;
use serde::Serialize;
use std::collections::HashMap;

/// A grain whose largest force comes from a grain at least this many times its diameter is
/// loaded by "a much larger grain" ([`BreakageTrace::fine_partner_larger_share`]): 2 is three
/// generations of equal-halves breakage (each divides the diameter by 2^(1/3)).
pub const LARGER_PARTNER_RATIO: f64 = 2.0;

/// Shares of the breakages by what carried their largest contact force (summing to 1).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PartnerShares {
    /// Another grain, not the sibling.
    pub grain: f64,
    /// The sibling (the other fragment of the same parent).
    pub sibling: f64,
    /// A wall.
    pub wall: f64,
    /// No contact.
    pub none: f64,
}

/// The breakages of one generation (grains of one size: generation g of the paper's
/// equal-halves split has diameter d0 2^(-g/3)).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct GenerationTrace {
    /// The generation (0: an original grain).
    pub generation: u32,
    /// Rows of that generation.
    pub n: usize,
    /// Median diameter of its broken grains, m.
    pub diameter_m: f64,
    /// What loaded them.
    pub partner: PartnerShares,
    /// Rows whose birth is in the record.
    pub n_with_birth: usize,
    /// Share of those that broke at the very next check after their birth (same stage, one
    /// round later); `None` for generation 0 or without births.
    pub next_round_share: Option<f64>,
    /// Share of those that broke in the stage they were born in.
    pub same_stage_share: Option<f64>,
    /// Median characteristic stress over strength at the check (>= 1).
    pub char_over_strength_median: f64,
    /// Mean coordination as their check counted it.
    pub coordination_mean: f64,
}

/// The trace measures of one record. Shares are in [0, 1]; `None` where no row qualifies.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BreakageTrace {
    /// The diameter below which a breakage is fine, m.
    pub fine_diameter_m: f64,
    /// Rows of the record.
    pub n_breakages: usize,
    /// Rows of a grain finer than `fine_diameter_m`.
    pub n_fine: usize,
    /// Diameter of the finest grain that broke, m.
    pub finest_broken_m: Option<f64>,
    /// Highest generation that broke.
    pub max_generation: Option<u32>,
    /// What loaded every broken grain.
    pub all_partner: Option<PartnerShares>,
    /// What loaded the fine ones.
    pub fine_partner: Option<PartnerShares>,
    /// Share of the fine breakages whose largest force came from a grain at least
    /// [`LARGER_PARTNER_RATIO`] times their diameter.
    pub fine_partner_larger_share: Option<f64>,
    /// Median of (diameter of the grain that carried the largest force) / (own diameter),
    /// over the fine breakages loaded by a grain (sibling included).
    pub fine_partner_ratio_median: Option<f64>,
    /// Share of the fine breakages with a `ramp` release of their sibling overlap still active.
    pub fine_release_active_share: Option<f64>,
    /// Share of the fine breakages whose sibling still touched them (`sibling_force` > 0).
    pub fine_sibling_touching_share: Option<f64>,
    /// Fine breakages whose birth is in the record.
    pub n_fine_with_birth: usize,
    /// Share of those that broke in the stage they were born in.
    pub fine_same_stage_share: Option<f64>,
    /// Share of those that broke at the very next check after their birth (same stage, one
    /// round later).
    pub fine_next_round_share: Option<f64>,
    /// Median number of rounds between birth and breakage, over those that broke in the stage
    /// of their birth.
    pub fine_rounds_after_birth_median: Option<f64>,
    /// Median number of time steps between birth and breakage.
    pub fine_steps_after_birth_median: Option<f64>,
    /// Median of sigma_v / target at the checks that broke fine grains.
    pub fine_sigma_over_target_median: Option<f64>,
    /// Median characteristic stress of the fine grains that broke, Pa.
    pub fine_char_stress_median_pa: Option<f64>,
    /// Median strength of the fine grains that broke, Pa.
    pub fine_strength_median_pa: Option<f64>,
    /// Mean coordination of the fine grains that broke, as their check counted it.
    pub fine_coordination_mean: Option<f64>,
    /// The same measures per generation, in increasing generation (those with rows only).
    pub by_generation: Vec<GenerationTrace>,
}

/// Share of `rows` for which `f` holds; `None` when there are none.
fn share<'a>(rows: &[&'a BreakageRow], f: impl Fn(&'a BreakageRow) -> bool) -> Option<f64> {
    (!rows.is_empty()).then(|| rows.iter().filter(|r| f(r)).count() as f64 / rows.len() as f64)
}

/// The breakages of each generation of `rows`, with `birth` (fragment id -> index in
/// `rows` of the row that made it).
fn by_generation(rows: &[BreakageRow], birth: &HashMap<u64, usize>) -> Vec<GenerationTrace> {
    let mut gens: Vec<u32> = rows.iter().map(|r| r.generation).collect();
    gens.sort_unstable();
    gens.dedup();
    gens.into_iter()
        .filter_map(|g| {
            let of: Vec<&BreakageRow> = rows.iter().filter(|r| r.generation == g).collect();
            let born: Vec<(&BreakageRow, &BreakageRow)> = of
                .iter()
                .filter_map(|r| birth.get(&r.id).map(|&b| (*r, &rows[b])))
                .collect();
            let born_share = |f: &dyn Fn(&BreakageRow, &BreakageRow) -> bool| {
                (!born.is_empty()).then(|| {
                    born.iter().filter(|(r, b)| f(r, b)).count() as f64 / born.len() as f64
                })
            };
            Some(GenerationTrace {
                generation: g,
                n: of.len(),
                diameter_m: median(of.iter().map(|r| r.diameter))?,
                partner: partner_shares(&of)?,
                n_with_birth: born.len(),
                next_round_share: born_share(&|r, b| r.stage == b.stage && r.round == b.round + 1),
                same_stage_share: born_share(&|r, b| r.stage == b.stage),
                char_over_strength_median: median(of.iter().map(|r| r.char_stress / r.strength))?,
                coordination_mean: of.iter().map(|r| f64::from(r.coordination)).sum::<f64>()
                    / of.len() as f64,
            })
        })
        .collect()
}

fn partner_shares(rows: &[&BreakageRow]) -> Option<PartnerShares> {
    let s = |k: PartnerKind| share(rows, |r| r.fmax_partner_kind == k);
    Some(PartnerShares {
        grain: s(PartnerKind::Grain)?,
        sibling: s(PartnerKind::Sibling)?,
        wall: s(PartnerKind::Wall)?,
        none: s(PartnerKind::None)?,
    })
}

/// The trace of `rows` (a breakage record in its order), with breakages of grains finer than
/// `fine_diameter` (m) taken as fine.
pub fn breakage_trace(rows: &[BreakageRow], fine_diameter: f64) -> BreakageTrace {
    // The row that made each fragment.
    let birth: HashMap<u64, usize> = rows
        .iter()
        .enumerate()
        .flat_map(|(k, r)| r.fragments.map(|f| (f, k)))
        .collect();
    let all: Vec<&BreakageRow> = rows.iter().collect();
    let fine: Vec<&BreakageRow> = rows.iter().filter(|r| r.diameter < fine_diameter).collect();
    let born: Vec<(&BreakageRow, &BreakageRow)> = fine
        .iter()
        .filter_map(|r| birth.get(&r.id).map(|&b| (*r, &rows[b])))
        .collect();
    let same: Vec<(&BreakageRow, &BreakageRow)> = born
        .iter()
        .copied()
        .filter(|(r, b)| r.stage == b.stage)
        .collect();
    let n_born = born.len();
    let born_share = |f: &dyn Fn(&BreakageRow, &BreakageRow) -> bool| {
        (n_born > 0).then(|| born.iter().filter(|(r, b)| f(r, b)).count() as f64 / n_born as f64)
    };
    let by_grain = |r: &BreakageRow| {
        matches!(
            r.fmax_partner_kind,
            PartnerKind::Grain | PartnerKind::Sibling
        )
    };
    BreakageTrace {
        fine_diameter_m: fine_diameter,
        n_breakages: rows.len(),
        n_fine: fine.len(),
        finest_broken_m: rows.iter().map(|r| r.diameter).min_by(f64::total_cmp),
        max_generation: rows.iter().map(|r| r.generation).max(),
        all_partner: partner_shares(&all),
        fine_partner: partner_shares(&fine),
        fine_partner_larger_share: share(&fine, |r| {
            by_grain(r) && r.fmax_partner_diameter >= LARGER_PARTNER_RATIO * r.diameter
        }),
        fine_partner_ratio_median: median(
            fine.iter()
                .filter(|r| by_grain(r))
                .map(|r| r.fmax_partner_diameter / r.diameter),
        ),
        fine_release_active_share: share(&fine, |r| r.release_active),
        fine_sibling_touching_share: share(&fine, |r| r.sibling_force > 0.0),
        n_fine_with_birth: n_born,
        fine_same_stage_share: born_share(&|r, b| r.stage == b.stage),
        fine_next_round_share: born_share(&|r, b| r.stage == b.stage && r.round == b.round + 1),
        fine_rounds_after_birth_median: median(
            same.iter()
                .map(|(r, b)| f64::from(r.round) - f64::from(b.round)),
        ),
        fine_steps_after_birth_median: median(
            born.iter()
                .map(|(r, b)| r.step.saturating_sub(b.step) as f64),
        ),
        fine_sigma_over_target_median: median(fine.iter().map(|r| r.sigma_v / r.target)),
        fine_char_stress_median_pa: median(fine.iter().map(|r| r.char_stress)),
        fine_strength_median_pa: median(fine.iter().map(|r| r.strength)),
        fine_coordination_mean: (!fine.is_empty()).then(|| {
            fine.iter().map(|r| f64::from(r.coordination)).sum::<f64>() / fine.len() as f64
        }),
        by_generation: by_generation(rows, &birth),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::NO_PARENT;

    /// A row of grain `id` (diameter d, mm) broken at (stage, round, step) into `frags`, its
    /// largest force from `kind` of diameter `pd` (mm).
    #[allow(clippy::too_many_arguments)]
    fn row(
        id: u64,
        parent: u64,
        generation: u32,
        d_mm: f64,
        (stage, round, step): (u32, u32, u64),
        kind: PartnerKind,
        pd_mm: f64,
        frags: [u64; 2],
    ) -> BreakageRow {
        BreakageRow {
            stage,
            round,
            step,
            time: step as f64 * 1e-6,
            id,
            parent,
            generation,
            diameter: d_mm * 1e-3,
            char_stress: 2e9,
            strength: 1e9,
            coordination: 2 + generation,
            fmax: 1.0,
            fmax_partner_kind: kind,
            fmax_partner: 0,
            fmax_partner_diameter: pd_mm * 1e-3,
            sibling_force: if kind == PartnerKind::Sibling {
                1.0
            } else {
                0.0
            },
            release_active: false,
            sigma_v: 1.0e6 * (1.0 + f64::from(round)),
            target: 1.0e6,
            fragments: frags,
        }
    }

    /// A line of descent: grain 1 (2 mm) breaks in stage 0; its fragment 10 at the next round
    /// (by its sibling); 12, a fragment of 10, two rounds later (by a 3 mm grain); 14, a
    /// fragment of 12, in the next stage (by a wall); and 20, a fine fragment of a grain
    /// broken before the record (no birth row).
    fn lineage() -> Vec<BreakageRow> {
        let c = 2f64.cbrt();
        vec![
            row(
                1,
                NO_PARENT,
                0,
                2.0,
                (0, 0, 100),
                PartnerKind::Grain,
                2.0,
                [10, 11],
            ),
            row(
                10,
                1,
                1,
                2.0 / c,
                (0, 1, 200),
                PartnerKind::Sibling,
                2.0 / c,
                [12, 13],
            ),
            row(
                12,
                10,
                2,
                2.0 / (c * c),
                (0, 3, 400),
                PartnerKind::Grain,
                3.0,
                [14, 15],
            ),
            row(
                14,
                12,
                3,
                1.0,
                (1, 0, 1000),
                PartnerKind::Wall,
                f64::NAN,
                [16, 17],
            ),
            row(
                20,
                9,
                5,
                0.5,
                (1, 0, 1000),
                PartnerKind::Grain,
                0.6,
                [21, 22],
            ),
        ]
    }

    #[test]
    fn the_trace_of_a_known_line_of_descent_counts_each_breakage_where_it_belongs() {
        let rows = lineage();
        // Fine: finer than 1.5 mm, so rows 12 (1.26 mm), 14 (1 mm) and 20 (0.5 mm).
        let t = breakage_trace(&rows, 1.5e-3);
        assert_eq!((t.n_breakages, t.n_fine, t.n_fine_with_birth), (5, 3, 2));
        assert_eq!(t.finest_broken_m, Some(0.5e-3));
        assert_eq!(t.max_generation, Some(5));
        let f = t.fine_partner.unwrap();
        assert_eq!(
            (f.grain, f.sibling, f.wall, f.none),
            (2.0 / 3.0, 0.0, 1.0 / 3.0, 0.0)
        );
        let a = t.all_partner.unwrap();
        assert_eq!(
            (a.grain, a.sibling, a.wall),
            (3.0 / 5.0, 1.0 / 5.0, 1.0 / 5.0)
        );
        // Only 12 is loaded by a grain at least twice its size (3 mm on 1.26 mm).
        assert_eq!(t.fine_partner_larger_share, Some(1.0 / 3.0));
        // Grain partners of the fine rows: 3 / 1.26 = 2.38 and 0.6 / 0.5 = 1.2.
        let m = t.fine_partner_ratio_median.unwrap();
        assert!(
            (m - 0.5 * (1.5 * 2f64.cbrt().powi(2) + 1.2)).abs() < 1e-12,
            "{m}"
        );
        // Births: 12 made by row 10 at round 1 of stage 0, broke at round 3 (2 rounds, 200
        // steps); 14 made at stage 0 round 3, broke in stage 1 (600 steps).
        assert_eq!(t.fine_same_stage_share, Some(0.5));
        assert_eq!(t.fine_next_round_share, Some(0.0));
        assert_eq!(t.fine_rounds_after_birth_median, Some(2.0));
        assert_eq!(t.fine_steps_after_birth_median, Some(400.0));
        // sigma_v / target: 4 (round 3), 1 and 1.
        assert_eq!(t.fine_sigma_over_target_median, Some(1.0));
        assert_eq!(t.fine_char_stress_median_pa, Some(2e9));
        assert_eq!(t.fine_coordination_mean, Some((4.0 + 5.0 + 7.0) / 3.0));
        assert_eq!(t.fine_sibling_touching_share, Some(0.0));
    }

    #[test]
    fn the_sibling_at_the_next_round_is_seen_as_such() {
        let rows = lineage();
        // Everything below 1.8 mm: row 10 (1.59 mm, by its sibling, one round after birth).
        let t = breakage_trace(&rows, 1.8e-3);
        assert_eq!(t.n_fine, 4);
        assert_eq!(t.fine_partner.unwrap().sibling, 0.25);
        assert_eq!(t.fine_sibling_touching_share, Some(0.25));
        assert_eq!(t.fine_next_round_share, Some(1.0 / 3.0));
        assert_eq!(t.fine_rounds_after_birth_median, Some(1.5));
    }

    #[test]
    fn an_empty_record_or_one_without_fines_has_no_fine_measures() {
        let t = breakage_trace(&[], 1e-4);
        assert_eq!((t.n_breakages, t.n_fine), (0, 0));
        assert!(t.all_partner.is_none() && t.fine_partner.is_none());
        assert!(t.finest_broken_m.is_none() && t.fine_rounds_after_birth_median.is_none());
        let t = breakage_trace(&lineage(), 1e-4);
        assert_eq!((t.n_breakages, t.n_fine), (5, 0));
        assert!(t.fine_partner.is_none() && t.fine_coordination_mean.is_none());
        assert!(t.all_partner.is_some());
    }

    #[test]
    fn each_generation_counts_its_own_breakages_and_births() {
        let t = breakage_trace(&lineage(), 1e-4);
        let g: Vec<(u32, usize, usize)> = t
            .by_generation
            .iter()
            .map(|g| (g.generation, g.n, g.n_with_birth))
            .collect();
        assert_eq!(
            g,
            vec![(0, 1, 0), (1, 1, 1), (2, 1, 1), (3, 1, 1), (5, 1, 0)]
        );
        let g1 = &t.by_generation[1];
        assert_eq!(g1.partner.sibling, 1.0);
        assert_eq!(g1.next_round_share, Some(1.0));
        assert_eq!(g1.same_stage_share, Some(1.0));
        // 12 broke two rounds after its birth; 14 in the next stage.
        assert_eq!(t.by_generation[2].next_round_share, Some(0.0));
        assert_eq!(t.by_generation[3].same_stage_share, Some(0.0));
        assert_eq!(t.by_generation[0].next_round_share, None);
        assert_eq!(t.by_generation[3].partner.wall, 1.0);
        assert_eq!(t.by_generation[3].diameter_m, 1e-3);
        assert_eq!(t.by_generation[3].char_over_strength_median, 2.0);
        assert_eq!(t.by_generation[4].coordination_mean, 7.0);
        assert!(breakage_trace(&[], 1e-4).by_generation.is_empty());
    }
}
