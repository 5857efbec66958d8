//! Overlaps a fragment inherits from a contact whose own overlap was being released.
//!
//! A fragment lies inside its parent, so its overlap with any neighbour is at most the
//! parent's overlap with it (|x_f - x_n| >= |x_p - x_n| - (r_p - r_f), hence
//! delta_fn <= delta_pn), and with a smaller effective radius it carries less force. The
//! bound does not help where the parent's contact was itself under a sibling release: two
//! siblings still squeezed together overlap by up to 1.18 r, and their contact force is held
//! at the release's cap only by that release. When one of them (or both) breaks, the
//! fragments inherit part of that overlap with the sibling (or with its fragments) in a new,
//! unreleased pair, whose full Hertz force would throw them out of the sample in a few steps.
//! [`inherited_overlaps`] lists those pairs so that the caller releases them in turn, with the
//! cap of the release they come from.

use crate::math::*;
use std::collections::HashMap;

/// A pair of particles (stable ids) whose overlap must be released: overlap in m, the force
/// cap inherited in N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InheritedOverlap {
    /// First particle id.
    pub id_a: u64,
    /// Second particle id.
    pub id_b: u64,
    /// Overlap r_a + r_b - |x_b - x_a| at breakage, m (> 0).
    pub overlap: f64,
    /// Force cap of the release it comes from, N.
    pub force_cap: f64,
}

/// For every active release `(id_a, id_b, force_cap)` with a broken member, the overlapping
/// pairs between the fragments of the broken member(s) and the other member (or its
/// fragments, if it broke too). `fragments` maps a broken id to its fragments' (id, centre,
/// radius); `survivor(id)` gives the centre and radius of an unbroken particle. Order:
/// releases in the given order, then fragment order, so the result is deterministic.
pub fn inherited_overlaps(
    releases: &[(u64, u64, f64)],
    fragments: &HashMap<u64, [(u64, Vec3, f64); 2]>,
    survivor: impl Fn(u64) -> Option<(Vec3, f64)>,
) -> Vec<InheritedOverlap> {
    let side = |id: u64| -> Vec<(u64, Vec3, f64)> {
        match fragments.get(&id) {
            Some(f) => f.to_vec(),
            None => survivor(id)
                .map(|(x, r)| vec![(id, x, r)])
                .unwrap_or_default(),
        }
    };
    let mut out = Vec::new();
    for &(a, b, cap) in releases {
        if !fragments.contains_key(&a) && !fragments.contains_key(&b) {
            continue;
        }
        for &(ia, xa, ra) in &side(a) {
            for &(ib, xb, rb) in &side(b) {
                let overlap = ra + rb - norm(sub(xb, xa));
                if overlap > 0.0 {
                    out.push(InheritedOverlap {
                        id_a: ia,
                        id_b: ib,
                        overlap,
                        force_cap: cap,
                    });
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::breakage::fragment::{fragment_radius, split_in_two};

    #[test]
    fn fragments_of_a_released_pair_inherit_its_overlap_and_cap() {
        // Two siblings of r = 1 mm overlapping by 1 mm along x; a survivor far away.
        let r = 1e-3;
        let xa = [0.0, 0.0, 0.0];
        let xb = [1e-3, 0.0, 0.0];
        let releases = [(1, 2, 5.0), (3, 4, 7.0)];
        // Only 1 breaks, along z: both its fragments still overlap 2.
        let [(f1, rf), (f2, _)] = split_in_two(xa, r, [0.0, 0.0, 1.0]);
        let mut frags = HashMap::new();
        frags.insert(1, [(10, f1, rf), (11, f2, rf)]);
        let survivor = |id: u64| match id {
            2 => Some((xb, r)),
            3 | 4 => Some(([1.0, 0.0, 0.0], r)),
            _ => None,
        };
        let got = inherited_overlaps(&releases, &frags, survivor);
        assert_eq!(got.len(), 2);
        for (g, id) in got.iter().zip([10, 11]) {
            assert_eq!((g.id_a, g.id_b, g.force_cap), (id, 2, 5.0));
            let d = norm(sub(xb, if id == 10 { f1 } else { f2 }));
            assert!((g.overlap - (rf + r - d)).abs() < 1e-15);
            assert!(g.overlap > 0.0 && g.overlap <= 1e-3 + 1e-15);
        }
        // Both break: the four cousin pairs that overlap are listed, none with a survivor.
        let [(g1, _), (g2, _)] = split_in_two(xb, r, [0.0, 0.0, 1.0]);
        frags.insert(2, [(12, g1, rf), (13, g2, rf)]);
        let got = inherited_overlaps(&releases, &frags, survivor);
        assert!(!got.is_empty() && got.len() <= 4);
        assert!(got.iter().all(|g| g.id_a >= 10 && g.id_b >= 12));
        assert!((fragment_radius(r) - rf).abs() < 1e-18);
        // A release with no broken member gives nothing.
        let none = inherited_overlaps(&[(3, 4, 7.0)], &frags, survivor);
        assert!(none.is_empty());
    }
}
