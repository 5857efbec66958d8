//! Where an equilibrium search's steps go: an optional record of every search of a run
//! (`Simulation::search_trace`), for the crushing benchmark (`dembreak bench --scene crush`)
//! and studies of the stage procedure.
//!
//! Invariants: the record only reads the state at the checks a search makes anyway (every
//! `loading.check_interval` steps), so a run with it equals one without it, bitwise; it is off
//! by default (`None`: one branch per check) and not part of checkpoints. Step counts are
//! those of the checks, so they are multiples of `check_interval`; they depend on the state
//! alone, not on the machine's speed, so they can be measured on a loaded machine.

use crate::stats::median;
use serde::Serialize;

/// Which search it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchKind {
    /// The servo to the stage's target: after the stress increment, or after a round
    /// (`procedure.check: equilibrium`), or to re-apply the target after a relaxed check
    /// found nothing.
    Target,
    /// A settling with the platen as in the rounds, to the unbalanced-force tolerance only
    /// (`procedure.check: at_rest`).
    Rest,
}

/// One equilibrium search, as its checks saw it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchTrace {
    /// Which search.
    pub kind: SearchKind,
    /// Whether a breakage round came just before it (false: the stage's first search, after
    /// the stress increment, or a search re-applying the target).
    pub after_round: bool,
    /// Steps of the search.
    pub steps: u64,
    /// Steps to the first check with the platen stress within `loading.stress_tolerance` of
    /// the target (`None`: never; always `None` for [`SearchKind::Rest`]).
    pub steps_to_stress: Option<u64>,
    /// Steps to the first check with the unbalanced-force ratio within its tolerance.
    pub steps_to_unbalanced: Option<u64>,
    /// Steps to the check of the largest kinetic energy (integrated masses) of the search.
    pub steps_to_ke_peak: u64,
    /// Checks made.
    pub checks: u64,
    /// Of those, the checks at which the platen moved at `loading.max_platen_speed`.
    pub checks_at_speed_cap: u64,
    /// Whether the search reached its equilibrium (false: a step limit or the deadline).
    pub reached: bool,
}

impl SearchTrace {
    /// A search of `kind` about to start.
    pub fn start(kind: SearchKind, after_round: bool) -> Self {
        Self {
            kind,
            after_round,
            steps: 0,
            steps_to_stress: None,
            steps_to_unbalanced: None,
            steps_to_ke_peak: 0,
            checks: 0,
            checks_at_speed_cap: 0,
            reached: false,
        }
    }

    /// Records a check after `steps` steps of the search: whether the stress and the
    /// unbalanced-force tests held, the kinetic energy `ke` (J) against the largest so far
    /// `ke_peak` (updated), and whether the platen ran at its speed cap.
    pub fn check(
        &mut self,
        steps: u64,
        stress_ok: bool,
        unbalanced_ok: bool,
        ke: f64,
        ke_peak: &mut f64,
        at_cap: bool,
    ) {
        self.steps = steps;
        self.checks += 1;
        if stress_ok && self.steps_to_stress.is_none() {
            self.steps_to_stress = Some(steps);
        }
        if unbalanced_ok && self.steps_to_unbalanced.is_none() {
            self.steps_to_unbalanced = Some(steps);
        }
        if ke > *ke_peak {
            *ke_peak = ke;
            self.steps_to_ke_peak = steps;
        }
        if at_cap {
            self.checks_at_speed_cap += 1;
        }
    }

    /// Which tolerance was met last, so bound the search: `"stress"`, `"unbalanced"`, `"both"`
    /// (at the same check), or `None` if the search did not reach its equilibrium.
    pub fn binding(&self) -> Option<&'static str> {
        if !self.reached {
            return None;
        }
        match (self.steps_to_stress, self.steps_to_unbalanced) {
            (Some(s), Some(u)) if s > u => Some("stress"),
            (Some(s), Some(u)) if u > s => Some("unbalanced"),
            (Some(_), Some(_)) => Some("both"),
            (None, Some(_)) => Some("unbalanced"),
            _ => None,
        }
    }
}

/// The searches of one kind, summarised ([`summarize`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchGroup {
    /// `stage` (the stage's first search, after the increment, or a search re-applying the
    /// target), `after_round` (to the target after a breakage round) or `rest`.
    pub group: &'static str,
    /// Searches.
    pub searches: usize,
    /// Their steps in all.
    pub steps: u64,
    /// Median steps of a search.
    pub median_steps: f64,
    /// Median steps to the stress tolerance (over the searches that met it).
    pub median_steps_to_stress: Option<f64>,
    /// Median steps to the unbalanced-force tolerance (over the searches that met it).
    pub median_steps_to_unbalanced: Option<f64>,
    /// Median steps to the kinetic energy's peak.
    pub median_steps_to_ke_peak: f64,
    /// Searches bound by the stress tolerance (met last).
    pub bound_by_stress: usize,
    /// Searches bound by the unbalanced-force tolerance.
    pub bound_by_unbalanced: usize,
    /// Searches whose two tolerances were met at the same check.
    pub bound_by_both: usize,
    /// Searches that did not reach equilibrium.
    pub not_reached: usize,
    /// Share of all their checks at which the platen ran at its speed cap.
    pub speed_cap_share: f64,
}

/// Whether a search belongs to a group.
type Selects = fn(&SearchTrace) -> bool;

/// The searches of `traces` in three groups (those with at least one search): the stage's
/// first searches, the searches to the target after a round, the settlings at rest.
pub fn summarize(traces: &[SearchTrace]) -> Vec<SearchGroup> {
    let groups: [(&'static str, Selects); 3] = [
        ("stage", |t| t.kind == SearchKind::Target && !t.after_round),
        ("after_round", |t| {
            t.kind == SearchKind::Target && t.after_round
        }),
        ("rest", |t| t.kind == SearchKind::Rest),
    ];
    groups
        .iter()
        .filter_map(|(name, keep)| {
            let g: Vec<&SearchTrace> = traces.iter().filter(|t| keep(t)).collect();
            if g.is_empty() {
                return None;
            }
            let bound = |b: &str| g.iter().filter(|t| t.binding() == Some(b)).count();
            let checks: u64 = g.iter().map(|t| t.checks).sum();
            let capped: u64 = g.iter().map(|t| t.checks_at_speed_cap).sum();
            Some(SearchGroup {
                group: name,
                searches: g.len(),
                steps: g.iter().map(|t| t.steps).sum(),
                median_steps: median(g.iter().map(|t| t.steps as f64))?,
                median_steps_to_stress: median(
                    g.iter().filter_map(|t| t.steps_to_stress.map(|s| s as f64)),
                ),
                median_steps_to_unbalanced: median(
                    g.iter()
                        .filter_map(|t| t.steps_to_unbalanced.map(|s| s as f64)),
                ),
                median_steps_to_ke_peak: median(g.iter().map(|t| t.steps_to_ke_peak as f64))?,
                bound_by_stress: bound("stress"),
                bound_by_unbalanced: bound("unbalanced"),
                bound_by_both: bound("both"),
                not_reached: g.iter().filter(|t| !t.reached).count(),
                speed_cap_share: if checks > 0 {
                    capped as f64 / checks as f64
                } else {
                    0.0
                },
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn searches_are_grouped_and_their_medians_and_bounds_counted() {
        let mk = |kind, after, steps, s: Option<u64>, u: Option<u64>, reached| SearchTrace {
            kind,
            after_round: after,
            steps,
            steps_to_stress: s,
            steps_to_unbalanced: u,
            steps_to_ke_peak: steps / 2,
            checks: steps / 100,
            checks_at_speed_cap: steps / 200,
            reached,
        };
        let t = vec![
            mk(SearchKind::Target, false, 1000, Some(900), Some(1000), true),
            mk(SearchKind::Target, true, 3000, Some(3000), Some(1000), true),
            mk(SearchKind::Target, true, 1000, Some(1000), Some(1000), true),
            mk(SearchKind::Target, true, 5000, Some(200), None, false),
        ];
        let g = summarize(&t);
        assert_eq!(g.len(), 2);
        assert_eq!((g[0].group, g[0].searches, g[0].steps), ("stage", 1, 1000));
        assert_eq!(g[0].bound_by_unbalanced, 1);
        let a = &g[1];
        assert_eq!((a.group, a.searches, a.steps), ("after_round", 3, 9000));
        assert_eq!(a.median_steps, 3000.0);
        assert_eq!(a.median_steps_to_stress, Some(1000.0));
        assert_eq!(a.median_steps_to_unbalanced, Some(1000.0));
        assert_eq!(a.median_steps_to_ke_peak, 1500.0);
        assert_eq!(
            (a.bound_by_stress, a.bound_by_unbalanced, a.bound_by_both),
            (1, 0, 1)
        );
        assert_eq!(a.not_reached, 1);
        assert_eq!(
            a.speed_cap_share,
            (15 + 5 + 25) as f64 / (30 + 10 + 50) as f64
        );
        assert!(summarize(&[]).is_empty());
    }

    #[test]
    fn the_later_of_the_two_tolerances_binds_the_search() {
        let mut t = SearchTrace::start(SearchKind::Target, true);
        let mut peak = 0.0;
        t.check(100, false, true, 2.0, &mut peak, true);
        t.check(200, true, false, 5.0, &mut peak, true);
        t.check(300, true, true, 1.0, &mut peak, false);
        t.reached = true;
        assert_eq!(t.steps, 300);
        assert_eq!(t.checks, 3);
        assert_eq!(t.checks_at_speed_cap, 2);
        assert_eq!(t.steps_to_unbalanced, Some(100));
        assert_eq!(t.steps_to_stress, Some(200));
        assert_eq!(t.steps_to_ke_peak, 200);
        assert_eq!(peak, 5.0);
        assert_eq!(t.binding(), Some("stress"));
        let mut u = SearchTrace::start(SearchKind::Rest, false);
        u.check(100, false, true, 0.0, &mut 0.0, false);
        assert_eq!(u.binding(), None);
        u.reached = true;
        assert_eq!(u.binding(), Some("unbalanced"));
    }
}
