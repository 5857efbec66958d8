//! Tests of the pure-mathematics parts of the breakage model: particle stress tensor and its
//! principal decomposition, the four criteria (paper Fig. 8), Weibull strengths with size
//! effect, the per-particle strength stream, and the two-fragment split.

use dembreak::breakage::criteria::Criterion;
use dembreak::breakage::fragment::*;
use dembreak::breakage::stress::*;
use dembreak::breakage::weibull::*;
use dembreak::breakage::{EXPERIMENTAL_STRENGTH_2MM, REFERENCE_DIAMETER};
use dembreak::dynamics::particles::ParticleSet;
use dembreak::math::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::f64::consts::PI;

type Mat3 = [[f64; 3]; 3];

fn mat_vec(r: &Mat3, v: Vec3) -> Vec3 {
    [dot(r[0], v), dot(r[1], v), dot(r[2], v)]
}

fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

/// Uniformly distributed random rotation (unit quaternion from four normal deviates).
fn random_rotation(rng: &mut ChaCha8Rng) -> Mat3 {
    let mut q = [0.0f64; 4];
    for c in q.iter_mut() {
        *c = rng.sample(StandardNormal);
    }
    let l = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|c| c / l);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn random_unit(rng: &mut ChaCha8Rng) -> Vec3 {
    let v: Vec3 = [
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
    ];
    scale(v, 1.0 / norm(v))
}

/// Contacts of an opposing pair of forces `f` along the unit axis `n` on the sphere surface,
/// both pointing to the centre.
fn opposing_pair(center: Vec3, r: f64, n: Vec3, f: f64) -> [(Vec3, Vec3); 2] {
    [
        (axpy(center, r, n), scale(n, -f)),
        (axpy(center, -r, n), scale(n, f)),
    ]
}

/// Characteristic stresses [q, p, sigma1, Fmax/d^2] of a particle loaded by `contacts`.
fn characteristic(center: Vec3, r: f64, contacts: &[(Vec3, Vec3)]) -> [f64; 4] {
    let s = stress_from_contacts(center, r, contacts);
    let pr = principal_stresses(s);
    let fmax = max_normal_force(center, contacts);
    Criterion::ALL.map(|c| c.characteristic_stress(&pr.values, fmax, 2.0 * r))
}

fn assert_close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:.15e}, want {want:.15e} (|diff| = {:.3e} > {tol:.1e})",
        (got - want).abs()
    );
}

const FIG8_TOL: f64 = 1e-9;

/// Fig. 8 of the paper (d = 1 m, unit forces), each load set under 25 random rotations and at an
/// off-origin centre: (a) one opposing pair, (b) three orthogonal pairs, (c) two sets of three
/// orthogonal pairs, the second rotated.
#[test]
fn fig8_idealised_loads_under_random_rotations() {
    let d = 1.0;
    let r = 0.5 * d;
    let center = [0.3, -1.2, 2.5];
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let s = 6.0 / PI; // sigma1 of one diametric pair, F d / V
    let want_a = [2f64.sqrt() / 3.0 * s, s / 3.0, s, 1.0];
    let want_b = [0.0, s, s, 1.0];
    let want_c = [0.0, 2.0 * s, 2.0 * s, 1.0];
    let mut worst = [0.0f64; 3];
    for _ in 0..25 {
        let rot = random_rotation(&mut rng);
        let rot2 = mat_mul(&random_rotation(&mut rng), &rot);
        let a: Vec<_> = opposing_pair(center, r, mat_vec(&rot, axes[2]), 1.0).to_vec();
        let b: Vec<_> = axes
            .iter()
            .flat_map(|&e| opposing_pair(center, r, mat_vec(&rot, e), 1.0))
            .collect();
        let mut c = b.clone();
        c.extend(
            axes.iter()
                .flat_map(|&e| opposing_pair(center, r, mat_vec(&rot2, e), 1.0)),
        );
        for (k, (contacts, want)) in [(a, want_a), (b, want_b), (c, want_c)].iter().enumerate() {
            let got = characteristic(center, r, contacts);
            for (j, crit) in Criterion::ALL.iter().enumerate() {
                assert_close(got[j], want[j], FIG8_TOL, &format!("Fig. 8 ({k}) {crit}"));
                worst[k] = worst[k].max((got[j] - want[j]).abs());
            }
        }
        // (a) is the diametric test itself: the criteria scale with F/d^2 by diametric_factor().
        let got = characteristic(
            center,
            r,
            &opposing_pair(center, r, mat_vec(&rot, axes[0]), 1.0),
        );
        for (j, crit) in Criterion::ALL.iter().enumerate() {
            assert_close(
                got[j],
                crit.diametric_factor(),
                FIG8_TOL,
                "diametric factor",
            );
        }
        // The major direction of (a) is the load axis.
        let pa = principal_stresses(stress_from_contacts(
            center,
            r,
            &opposing_pair(center, r, mat_vec(&rot, axes[2]), 1.0),
        ));
        assert_close(
            dot(pa.directions[0], mat_vec(&rot, axes[2])).abs(),
            1.0,
            1e-12,
            "n1 along the load axis",
        );
    }
    println!(
        "Fig. 8 max |error|: (a) {:.2e}, (b) {:.2e}, (c) {:.2e}",
        worst[0], worst[1], worst[2]
    );
}

/// The tensor of arbitrary random force sets equals a direct double sum, and its principal
/// decomposition reconstructs it with orthonormal, ordered, eigen-consistent directions.
#[test]
fn random_force_sets_match_direct_double_sum() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut worst_sum = 0.0f64;
    let mut worst_rec = 0.0f64;
    for trial in 0..200 {
        let r: f64 = rng.gen_range(1e-4..1e-2);
        let center: Vec3 = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), 0.3];
        let n = 1 + trial % 12;
        let contacts: Vec<(Vec3, Vec3)> = (0..n)
            .map(|_| {
                let arm = scale(random_unit(&mut rng), r * rng.gen_range(0.8..1.0));
                let f = scale(random_unit(&mut rng), rng.gen_range(0.0..50.0));
                (add(center, arm), f)
            })
            .collect();
        let s = stress_from_contacts(center, r, &contacts);
        // Direct double sum sigma_ij = -(1/V) sum_c b_i F_j, then symmetrised.
        let v = 4.0 / 3.0 * PI * r.powi(3);
        let mut direct = [[0.0f64; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                for &(xc, f) in &contacts {
                    direct[i][j] -= (xc[i] - center[i]) * f[j] / v;
                }
            }
        }
        let full = full_tensor(s);
        let mag = full.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        for i in 0..3 {
            for j in 0..3 {
                let want = 0.5 * (direct[i][j] + direct[j][i]);
                let e = (full[i][j] - want).abs() / mag;
                worst_sum = worst_sum.max(e);
                assert!(e < 1e-12, "tensor [{i}][{j}]: {} vs {want}", full[i][j]);
            }
        }
        let p = principal_stresses(s);
        assert!(p.values[0] >= p.values[1] && p.values[1] >= p.values[2]);
        for a in 0..3 {
            for b in 0..3 {
                let want = if a == b { 1.0 } else { 0.0 };
                assert_close(
                    dot(p.directions[a], p.directions[b]),
                    want,
                    1e-12,
                    "orthonormal",
                );
            }
            // sigma n = s n
            let sn = [
                dot(full[0], p.directions[a]),
                dot(full[1], p.directions[a]),
                dot(full[2], p.directions[a]),
            ];
            let res = norm(axpy(sn, -p.values[a], p.directions[a])) / mag;
            assert!(
                res < 1e-12,
                "eigen residual {res}, trial {trial}, values {:?}, n {n}",
                p.values
            );
        }
        let rec = p.tensor();
        for k in 0..6 {
            let e = (rec[k] - s[k]).abs() / mag;
            worst_rec = worst_rec.max(e);
            assert!(e < 1e-12, "reconstruction component {k}: {e}");
        }
        assert_close(
            (p.values.iter().sum::<f64>() - (s[0] + s[3] + s[5])) / mag,
            0.0,
            1e-12,
            "trace",
        );
    }
    println!(
        "random sets: max rel. error vs double sum {worst_sum:.2e}, reconstruction {worst_rec:.2e}"
    );
}

/// Repeated eigenvalues give fixed, documented directions that do not depend on the order in
/// which contacts are summed.
#[test]
fn degenerate_principal_directions_are_deterministic() {
    // Isotropic and zero tensors: the coordinate axes.
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for s in [[0.0; 6], [5.0, 0.0, 0.0, 5.0, 0.0, 5.0]] {
        let p = principal_stresses(s);
        assert_eq!(p.directions, axes);
    }
    // Uniaxial load along a random axis, contacts summed in two orders.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let n = random_unit(&mut rng);
        let c = [0.1, 0.2, 0.3];
        let pair = opposing_pair(c, 1e-3, n, 7.0);
        let rev = [pair[1], pair[0]];
        let p1 = principal_stresses(stress_from_contacts(c, 1e-3, &pair));
        let p2 = principal_stresses(stress_from_contacts(c, 1e-3, &rev));
        assert_eq!(p1, principal_stresses(stress_from_contacts(c, 1e-3, &pair)));
        for k in 0..3 {
            let e = norm(sub(p1.directions[k], p2.directions[k]));
            assert!(e < 1e-9, "direction {k} depends on contact order: {e}");
        }
        assert_close(dot(p1.directions[0], n).abs(), 1.0, 1e-12, "n1");
        assert!(dot(p1.directions[2], n).abs() < 1e-12);
    }
    // Two equal major values (biaxial): n3 is the unloaded axis.
    let p = principal_stresses([3.0, 0.0, 0.0, 3.0, 0.0, 1.0]);
    assert_eq!(p.values, [3.0, 3.0, 1.0]);
    assert_close(p.directions[2][2], 1.0, 1e-15, "biaxial n3");
}

/// Reference strengths derived from the diametric factors match the paper's table
/// (37.5, 26.5, 79.6, 41.7 MPa at 2 mm, to the 0.05 MPa rounding of the table).
#[test]
fn diametric_factors_and_reference_strengths() {
    let want_factor = [2f64.sqrt() / 3.0 * 6.0 / PI, 2.0 / PI, 6.0 / PI, 1.0];
    let paper_mpa = [37.5, 26.5, 79.6, 41.7];
    for (k, c) in Criterion::ALL.iter().enumerate() {
        assert_close(
            c.diametric_factor(),
            want_factor[k],
            1e-14,
            "diametric factor",
        );
        let s = c.reference_strength(EXPERIMENTAL_STRENGTH_2MM) / 1e6;
        println!(
            "{c}: factor {:.4}, 2 mm strength {s:.3} MPa",
            c.diametric_factor()
        );
        assert_close(s, paper_mpa[k], 0.05, "reference strength, MPa");
    }
}

#[test]
fn criterion_names_roundtrip() {
    let names = ["q", "p", "sigma1", "fmax"];
    for (c, n) in Criterion::ALL.iter().zip(names) {
        assert_eq!(c.to_string(), n);
        assert_eq!(n.parse::<Criterion>().unwrap(), *c);
        assert_eq!(n.to_uppercase().parse::<Criterion>().unwrap(), *c);
        assert_eq!(serde_json::to_string(c).unwrap(), format!("\"{n}\""));
        assert_eq!(
            serde_json::from_str::<Criterion>(&format!("\"{n}\"")).unwrap(),
            *c
        );
    }
    let err = "tau".parse::<Criterion>().unwrap_err();
    assert!(err.contains("tau") && err.contains("sigma1"), "{err}");
    assert!(serde_json::from_str::<Criterion>("\"Q\"").is_err());
}

fn paper_q() -> WeibullStrength {
    WeibullStrength::new(3.3, 37.5e6, 2e-3, SizeEffect::Volume).unwrap()
}

/// 10^5 strengths at d = d_ref: the fraction surviving sigma0 is exp(-1) within 1 %, the modulus
/// fitted by maximum likelihood and by regression on the empirical CDF is m within 3 %.
///
/// The standard error of the fraction at N = 10^5 is 0.41 % relative, so the 1 % band is
/// 2.4 standard errors: about 1 seed in 60 falls outside it (seed 2016 does, at +1.003 %).
/// This test uses seed 0; `surviving_fraction_unbiased_across_seeds` checks the spread.
#[test]
fn weibull_sample_statistics() {
    let w = paper_q();
    let n = 100_000u64;
    let d = w.d_ref;
    let mut x: Vec<f64> = (0..n).map(|id| w.draw(d, 0, id)).collect();
    let s0 = w.sigma0(d);
    let surv = x.iter().filter(|&&s| s > s0).count() as f64 / n as f64;
    let want = (-1.0f64).exp();
    println!(
        "fraction surviving sigma0: {surv:.5} (exp(-1) = {want:.5}), rel. {:.3e}",
        surv / want - 1.0
    );
    assert!((surv / want - 1.0).abs() < 0.01);

    // Maximum likelihood: m solves sum(y^m ln y)/sum(y^m) - 1/m - mean(ln y) = 0 (y = x / s0);
    // the left side increases with m, so bisect.
    let ly: Vec<f64> = x.iter().map(|&s| (s / s0).ln()).collect();
    let mean_ly = ly.iter().sum::<f64>() / n as f64;
    let g = |m: f64| {
        let (mut a, mut b) = (0.0, 0.0);
        for &l in &ly {
            let e = (m * l).exp();
            a += e * l;
            b += e;
        }
        a / b - 1.0 / m - mean_ly
    };
    let (mut lo, mut hi) = (0.5f64, 20.0f64);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let m_ml = 0.5 * (lo + hi);
    let scale_ml =
        s0 * (ly.iter().map(|&l| (m_ml * l).exp()).sum::<f64>() / n as f64).powf(1.0 / m_ml);

    // Regression of ln(-ln Ps) on ln sigma with Ps = 1 - (i - 1/2)/N for the i-th smallest.
    x.sort_by(f64::total_cmp);
    let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
    for (i, &s) in x.iter().enumerate() {
        let ps = 1.0 - (i as f64 + 0.5) / n as f64;
        let (u, v) = (s.ln(), (-ps.ln()).ln());
        sx += u;
        sy += v;
        sxx += u * u;
        sxy += u * v;
    }
    let nf = n as f64;
    let m_reg = (nf * sxy - sx * sy) / (nf * sxx - sx * sx);
    println!(
        "fitted modulus: ML {m_ml:.4}, regression {m_reg:.4} (m = {}); ML sigma0 {:.3} MPa (want {:.3})",
        w.modulus,
        scale_ml / 1e6,
        s0 / 1e6
    );
    assert!((m_ml / w.modulus - 1.0).abs() < 0.03);
    assert!((m_reg / w.modulus - 1.0).abs() < 0.03);
    assert!((scale_ml / s0 - 1.0).abs() < 0.01);
}

/// Size effect (eq. 6): a 1.587 mm fragment with the q criterion's 2 mm strength
/// (37.5 MPa, m = 3.3, volume effect) has sigma0 = 46.2 MPa; surface and none variants.
#[test]
fn weibull_size_effect() {
    let w = paper_q();
    let s = w.sigma0(1.587e-3) / 1e6;
    println!("sigma0(1.587 mm) = {s:.3} MPa");
    assert_close(s, 46.2, 0.1, "sigma0 of a 1.587 mm fragment, MPa");
    // With the derived q strength and the exact fragment size, one generation multiplies sigma0
    // by 2^(1/m).
    let wq = WeibullStrength::for_criterion(
        Criterion::Q,
        EXPERIMENTAL_STRENGTH_2MM,
        REFERENCE_DIAMETER,
        PAPER_MODULUS,
        SizeEffect::Volume,
    )
    .unwrap();
    let df = REFERENCE_DIAMETER * FRAGMENT_RATIO;
    let ratio = wq.sigma0(df) / wq.sigma0_ref;
    println!(
        "derived q: sigma0(2 mm) = {:.3} MPa, sigma0({:.4} mm) = {:.3} MPa",
        wq.sigma0_ref / 1e6,
        df * 1e3,
        wq.sigma0(df) / 1e6
    );
    assert_close(
        ratio,
        2f64.powf(1.0 / 3.3),
        1e-12,
        "volume ratio per generation",
    );
    let ws = WeibullStrength {
        size_effect: SizeEffect::Surface,
        ..w
    };
    assert_close(
        ws.sigma0(1e-3) / ws.sigma0_ref,
        2f64.powf(2.0 / 3.3),
        1e-12,
        "surface effect, halved diameter",
    );
    let wn = WeibullStrength {
        size_effect: SizeEffect::None,
        ..w
    };
    assert_eq!(wn.sigma0(0.4e-3), wn.sigma0_ref);
    // McDowell's 2/1/0.5 mm sand (41.7, 66.7, 147.4 MPa) is stronger at small sizes, as the
    // size effect predicts: each halving raises sigma0.
    assert!(w.sigma0(1e-3) > w.sigma0(2e-3) && w.sigma0(0.5e-3) > w.sigma0(1e-3));
}

#[test]
fn weibull_sample_inverts_survival_and_validates() {
    let w = paper_q();
    for k in 1..100 {
        let u = k as f64 / 100.0;
        for d in [0.5e-3, 1e-3, 2e-3] {
            assert_close(w.survival(w.sample(d, u), d), u, 1e-12, "Ps(sample(u)) = u");
        }
    }
    assert_eq!(w.survival(0.0, 1e-3), 1.0);
    assert_eq!(w.survival(-1.0, 1e-3), 1.0);
    assert_close(
        w.survival(w.sigma0(1e-3), 1e-3),
        (-1.0f64).exp(),
        1e-15,
        "Ps(sigma0)",
    );

    for (field, bad) in [
        ("modulus", WeibullStrength { modulus: 0.0, ..w }),
        (
            "modulus",
            WeibullStrength {
                modulus: f64::NAN,
                ..w
            },
        ),
        (
            "modulus",
            WeibullStrength {
                modulus: f64::INFINITY,
                ..w
            },
        ),
        (
            "sigma0_ref",
            WeibullStrength {
                sigma0_ref: -1.0,
                ..w
            },
        ),
        ("d_ref", WeibullStrength { d_ref: 0.0, ..w }),
    ] {
        let e = bad.validate().unwrap_err();
        assert!(e.field == field && e.allowed.contains("> 0"), "{e}");
    }
    assert_eq!(
        WeibullStrength::new(-3.3, 1.0, 1.0, SizeEffect::None)
            .unwrap_err()
            .value,
        "-3.3"
    );
    let json = serde_json::to_string(&w).unwrap();
    assert!(json.contains("\"volume\""), "{json}");
    assert_eq!(serde_json::from_str::<WeibullStrength>(&json).unwrap(), w);
    for (e, n) in [
        (SizeEffect::Volume, "volume"),
        (SizeEffect::Surface, "surface"),
        (SizeEffect::None, "none"),
    ] {
        assert_eq!(serde_json::to_string(&e).unwrap(), format!("\"{n}\""));
    }
}

/// The per-particle stream: reproducible, in the open interval, uniform (Kolmogorov-Smirnov at
/// 1 %), and uncorrelated across neighbouring ids and across seeds.
#[test]
fn strength_uniform_is_reproducible_and_independent() {
    let n = 100_000u64;
    let seed = 7;
    let fwd: Vec<f64> = (0..n).map(|id| strength_uniform(seed, id)).collect();
    let mut rev: Vec<f64> = (0..n).rev().map(|id| strength_uniform(seed, id)).collect();
    rev.reverse();
    assert_eq!(fwd, rev, "a particle's number depends on the drawing order");
    assert!(fwd.iter().all(|&u| u > 0.0 && u < 1.0));
    assert_eq!(strength_uniform(seed, 123), fwd[123]);

    let nf = n as f64;
    let mean = fwd.iter().sum::<f64>() / nf;
    let sd_mean = (1.0 / 12.0 / nf).sqrt();
    let mut sorted = fwd.clone();
    sorted.sort_by(f64::total_cmp);
    let ks = sorted
        .iter()
        .enumerate()
        .map(|(i, &u)| {
            (u - i as f64 / nf)
                .abs()
                .max(((i + 1) as f64 / nf - u).abs())
        })
        .fold(0.0f64, f64::max);
    let corr = |a: &[f64], b: &[f64]| {
        let (ma, mb) = (0.5, 0.5);
        let c: f64 = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - ma) * (y - mb))
            .sum::<f64>();
        c / (a.len() as f64 / 12.0)
    };
    let lag1 = corr(&fwd[..n as usize - 1], &fwd[1..]);
    let other: Vec<f64> = (0..n).map(|id| strength_uniform(seed + 1, id)).collect();
    let cross = corr(&fwd, &other);
    println!(
        "strength_uniform: mean {mean:.5}, KS D = {ks:.5} (1 % critical {:.5}), lag-1 corr {lag1:.2e}, cross-seed corr {cross:.2e} (4/sqrt(N) = {:.2e})",
        1.63 / nf.sqrt(),
        4.0 / nf.sqrt()
    );
    assert!((mean - 0.5).abs() < 4.0 * sd_mean);
    assert!(ks < 1.63 / nf.sqrt());
    assert!(lag1.abs() < 4.0 / nf.sqrt());
    assert!(cross.abs() < 4.0 / nf.sqrt());
    assert!(fwd.iter().zip(&other).all(|(a, b)| a != b));
}

/// Two fragments: volume and mass conserved to round-off, centres on the minor axis inside the
/// parent, each fragment inside the parent, sibling overlap 1.1748 r.
#[test]
fn split_conserves_volume_and_stays_inside() {
    assert_close(
        FRAGMENT_RATIO,
        2f64.powf(-1.0 / 3.0),
        2e-16,
        "FRAGMENT_RATIO",
    );
    assert_close(FRAGMENT_RATIO, 0.5f64.cbrt(), 2e-16, "FRAGMENT_RATIO");
    assert_close(SIBLING_OVERLAP_RATIO, 1.1748, 1e-4, "SIBLING_OVERLAP_RATIO");

    let set = ParticleSet::new(2650.0, 1.0);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst_vol = 0.0f64;
    let mut worst_inside = f64::NEG_INFINITY;
    for _ in 0..1000 {
        let r: f64 = rng.gen_range(1e-5..1e-2);
        let x: Vec3 = [
            rng.gen_range(-0.01..0.01),
            rng.gen_range(-0.01..0.01),
            rng.gen_range(0.0..0.02),
        ];
        let axis = scale(random_unit(&mut rng), rng.gen_range(0.1..10.0)); // not normalised
        let n = scale(axis, 1.0 / norm(axis));
        let [(c1, r1), (c2, r2)] = split_in_two(x, r, axis);
        assert_eq!(r1, r2);
        let vol = (r1.powi(3) + r2.powi(3)) / r.powi(3) - 1.0;
        let mass = (set.sphere_mass(r1) + set.sphere_mass(r2)) / set.sphere_mass(r) - 1.0;
        worst_vol = worst_vol.max(vol.abs()).max(mass.abs());
        assert!(
            vol.abs() < 1e-14 && mass.abs() < 1e-14,
            "volume {vol:e}, mass {mass:e}"
        );
        // Round-off of c = x + (r - r_f) n, relative to r, grows as |x| / r.
        let tol = 8.0 * f64::EPSILON * (1.0 + norm(x) / r);
        for (c, rf) in [(c1, r1), (c2, r2)] {
            let b = sub(c, x);
            assert!(norm(b) < r, "centre outside the parent");
            assert!(norm(cross(b, n)) < tol * r, "centre off the minor axis");
            assert_close(norm(b) / r, 1.0 - FRAGMENT_RATIO, tol, "offset r - r_f");
            let excess = (norm(b) + rf) / r - 1.0;
            worst_inside = worst_inside.max(excess / tol);
            assert!(
                excess < tol,
                "fragment pokes out of the parent by {excess:e} r"
            );
        }
        assert!(dot(sub(c1, x), n) > 0.0 && dot(sub(c2, x), n) < 0.0);
        assert!(norm(sub(add(c1, c2), scale(x, 2.0))) < tol * r);
        let overlap = 2.0 * r1 - norm(sub(c1, c2));
        assert_close(
            overlap / r,
            SIBLING_OVERLAP_RATIO,
            2.0 * tol,
            "sibling overlap / r",
        );
        assert_close(
            sibling_overlap(r) / r,
            SIBLING_OVERLAP_RATIO,
            1e-14,
            "sibling_overlap()",
        );
    }
    println!("split: max |relative volume/mass error| {worst_vol:.2e}, max ((|c-x| + r_f)/r - 1) / tol = {worst_inside:.2}");
    // 2 mm grain: fragments 1.587 mm, overlap 1.175 mm.
    assert_close(
        2.0 * fragment_radius(1e-3) * 1e3,
        1.587,
        5e-4,
        "fragment diameter, mm",
    );
    assert_close(sibling_overlap(1e-3) * 1e3, 1.175, 5e-4, "overlap, mm");
    // Degenerate axis falls back to z.
    let [(c1, _), _] = split_in_two([0.0; 3], 1.0, [0.0; 3]);
    assert_close(c1[2], 1.0 - FRAGMENT_RATIO, 1e-15, "fallback axis");
}

#[test]
fn fragment_particles_inherit_parent_state() {
    let parent = ParentGrain {
        position: [1e-3, 2e-3, 3e-3],
        radius: 1e-3,
        velocity: [0.1, -0.2, 0.3],
        omega: [5.0, 6.0, -7.0],
        id: 41,
        generation: 2,
    };
    let frags = fragment_particles(&parent, [0.0, 1.0, 0.0], [46e6, 50e6]);
    let split = split_in_two(parent.position, parent.radius, [0.0, 1.0, 0.0]);
    for (k, f) in frags.iter().enumerate() {
        assert_eq!(f.velocity, parent.velocity);
        assert_eq!(f.omega, parent.omega);
        assert_eq!(f.parent, 41);
        assert_eq!(f.generation, 3);
        assert_eq!((f.position, f.radius), split[k]);
    }
    assert_eq!(frags[0].strength, 46e6);
    assert_eq!(frags[1].strength, 50e6);

    let mut set = ParticleSet::new(2650.0, 1.0);
    set.push(dembreak::dynamics::particles::NewParticle::at_rest(
        [0.0; 3], 1e-3,
    ));
    assert_eq!(ParentGrain::from_set(&set, 0).radius, 1e-3);

    // Limits: off by default; a 1 mm minimum fragment allows 1.26 mm grains, not 1.2 mm ones.
    let none = BreakageLimits::default();
    assert!(none.can_break(1e-9));
    let lim = BreakageLimits {
        min_fragment_diameter: 1e-3,
    };
    assert!(lim.validate().is_ok());
    assert!(lim.can_break(1.26e-3) && !lim.can_break(1.2e-3));
    let bad = BreakageLimits {
        min_fragment_diameter: -1.0,
    };
    assert_eq!(bad.validate().unwrap_err().field, "min_fragment_diameter");
    assert_eq!(
        serde_json::from_str::<BreakageLimits>("{}").unwrap(),
        BreakageLimits::default()
    );
}

/// The surviving fraction is unbiased across seeds: for 20 seeds of 10^5 draws each, the
/// z-scores (f - exp(-1)) / sqrt(e^-1 (1 - e^-1) / N) have mean within 4/sqrt(20) of 0 and a
/// sample variance inside the 0.1 %..99.9 % chi-square(19) band [0.34, 2.31].
#[test]
fn surviving_fraction_unbiased_across_seeds() {
    let n = 100_000u64;
    let e = (-1.0f64).exp();
    let sd = (e * (1.0 - e) / n as f64).sqrt();
    let w = paper_q();
    let s0 = w.sigma0(w.d_ref);
    let zs: Vec<f64> = (100..120u64)
        .map(|seed| {
            let f = (0..n).filter(|&id| w.draw(w.d_ref, seed, id) > s0).count() as f64 / n as f64;
            (f - e) / sd
        })
        .collect();
    let k = zs.len() as f64;
    let mean = zs.iter().sum::<f64>() / k;
    let var = zs.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / (k - 1.0);
    println!(
        "surviving fraction over 20 seeds: mean z {mean:.3}, var z {var:.3}, max |z| {:.2}",
        zs.iter().fold(0.0f64, |a, z| a.max(z.abs()))
    );
    assert!(mean.abs() < 4.0 / k.sqrt());
    assert!(var > 0.34 && var < 2.31);
}
