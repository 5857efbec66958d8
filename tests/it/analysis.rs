//! The analysis metrics on synthetic data with known answers, `dembreak summary`
//! ([`dembreak::cli::summary`]) over a folder of
//! synthetic HDF5 files written with the io writer, and `scripts/figures.py` on that folder.

use std::path::{Path, PathBuf};

use dembreak::analysis::metrics::{interpolate, mean_std};
use dembreak::analysis::{
    compression_law_slope, fractal_dimension, fractal_dimension_cumulative, linear_fit, ncl_fit,
    ncl_fit_between, particle_steps, proportional_fit, size_class_counts, yield_point,
    NCL_SHORT_SPAN,
};
use dembreak::breakage::{Criterion, SizeEffect, WeibullStrength};
use dembreak::cli::summary as summary_main;
use dembreak::io::{
    ContactSnapshot, ParticleSnapshot, RunInfo, SeriesRow, SimulationFile, SizeClasses, Snapshot,
    Status, NO_PARENT,
};
use dembreak::oedometer::SceneConfig;

use crate::common::{python as pyenv, serial};

fn scratch(test: &str) -> PathBuf {
    crate::common::scratch("analysis", test)
}

/// The oedometer's stages: 125 kPa steps up to `n` * 125 kPa, Pa.
fn stages(n: usize) -> Vec<f64> {
    (1..=n).map(|k| 125e3 * k as f64).collect()
}

/// A compression curve made of two straight segments in log10 e against log10 sigma_v,
/// meeting at (sigma_y, e_y), with compression slopes `pre` and `post`.
fn two_segment_loglog(sigma: &[f64], sigma_y: f64, e_y: f64, pre: f64, post: f64) -> Vec<f64> {
    sigma
        .iter()
        .map(|&s| {
            let slope = if s < sigma_y { pre } else { post };
            e_y * (s / sigma_y).powf(-slope)
        })
        .collect()
}

#[test]
fn power_law_gives_slope_half_and_unit_r2() {
    let sigma = stages(160);
    let e: Vec<f64> = sigma.iter().map(|s| 600.0 * s.powf(-0.5)).collect();
    let f = ncl_fit(&sigma, &e, 0.0).unwrap();
    println!("power law: slope {:.12} R2 {:.12} n {}", f.slope, f.r2, f.n);
    assert!((f.slope - 0.5).abs() < 1e-9, "slope {}", f.slope);
    assert!((f.r2 - 1.0).abs() < 1e-9, "R2 {}", f.r2);
    assert_eq!(f.n, 160);
    // Beyond 5 MPa only.
    let g = ncl_fit(&sigma, &e, 5e6).unwrap();
    assert_eq!(g.n, 160 - 39);
    assert!((g.slope - 0.5).abs() < 1e-9);
    // A noisy line loses R^2, and the slope stays within the noise.
    let noisy: Vec<f64> = e
        .iter()
        .enumerate()
        .map(|(i, v)| v * if i % 2 == 0 { 1.05 } else { 0.95 })
        .collect();
    let h = ncl_fit(&sigma, &noisy, 0.0).unwrap();
    println!("noisy power law: slope {:.4} R2 {:.4}", h.slope, h.r2);
    assert!(h.r2 < 0.999 && h.r2 > 0.5, "R2 {}", h.r2);
    assert!((h.slope - 0.5).abs() < 0.02);
    // The law's slope 1/(2b), b = 3/m: 0.55 for m = 3.3.
    let law = compression_law_slope(3.3, SizeEffect::Volume).unwrap();
    assert!((law - 3.3 / 6.0).abs() < 1e-12);
    assert!(compression_law_slope(3.3, SizeEffect::None).is_none());
    assert!(linear_fit(&[1.0], &[2.0]).is_none());
}

/// Class counts of a crushed sample of fractal dimension `dim` in the shapes real runs give:
/// a leftover top class of `n_top` unbroken grains (off the line), then n_k = round(c 2^(k D /
/// 3)) for k = 1..=k_line, then an under-filled fine tail whose counts fall by a factor 3 per
/// class for `tail` classes. Returns (class diameters in m, counts), coarsest first.
fn crushed_psd(
    d0: f64,
    n_top: u64,
    c: f64,
    dim: f64,
    k_line: u32,
    tail: u32,
) -> (Vec<f64>, Vec<u64>) {
    let dk = |k: u32| d0 * (-(k as f64) / 3.0).exp2();
    let (mut d, mut n) = (vec![d0], vec![n_top]);
    for k in 1..=k_line {
        d.push(dk(k));
        n.push((c * (k as f64 * dim / 3.0).exp2()).round() as u64);
    }
    let mut last = *n.last().unwrap() as f64;
    for k in k_line + 1..=k_line + tail {
        last /= 3.0;
        d.push(dk(k));
        n.push(last.round() as u64);
    }
    (d, n)
}

#[test]
fn fractal_dimension_is_found_over_the_straight_range_of_a_crushed_psd() {
    let d0 = 2e-3;
    for dim in [2.0, 2.5, 3.0] {
        // Leftover top class far above the line, 7 classes on it, 4 under-filled ones.
        let (d, n) = crushed_psd(d0, 400, 12.0, dim, 7, 4);
        let f = fractal_dimension(&d, &n).unwrap();
        println!(
            "D {dim}: fitted {:.4}, R2 {:.5}, {} classes, {:.3}-{:.3} mm; counts {n:?}",
            f.d,
            f.r2,
            f.n_classes,
            f.d_min * 1e3,
            f.d_max * 1e3
        );
        assert!((f.d - dim).abs() < 0.05, "D {} for {dim}", f.d);
        // The range is the line: not the top class, not the tail.
        assert_eq!(f.n_classes, 7);
        assert!((f.d_max / (d0 * (-1f64 / 3.0).exp2()) - 1.0).abs() < 1e-12);
        assert!((f.d_min / (d0 * (-7f64 / 3.0).exp2()) - 1.0).abs() < 1e-12);
        // Order of the classes does not matter; so a reversed list gives the same fit.
        let (mut dr, mut nr) = (d.clone(), n.clone());
        dr.reverse();
        nr.reverse();
        assert_eq!(fractal_dimension(&dr, &nr).unwrap(), f);
        // The same from particle diameters binned into classes.
        let diameters: Vec<f64> = d
            .iter()
            .zip(&n)
            .flat_map(|(&dk, &c)| std::iter::repeat_n(dk * 1.01, c as usize))
            .collect();
        let (cd, cn) = size_class_counts(d0, &diameters);
        assert!((fractal_dimension(&cd, &cn).unwrap().d - f.d).abs() < 1e-9);
    }
    // A top class that lies on the line is part of the range.
    let (mut d, mut n) = crushed_psd(d0, 0, 12.0, 2.5, 7, 3);
    n[0] = 12;
    let f = fractal_dimension(&d, &n).unwrap();
    assert_eq!(f.n_classes, 8);
    assert!((f.d - 2.5).abs() < 0.05);
    // An empty class inside the line breaks the run: the longer side is the range.
    d.remove(3);
    n.remove(3);
    let g = fractal_dimension(&d, &n).unwrap();
    assert_eq!(g.n_classes, 4, "{g:?}");

    // A uniform PSD (most particles in a narrow range, the paper's p run): counts of a
    // Gaussian in the class index, sd 1 class, peak 3000. Its log counts curve over any
    // three classes (second difference 0.43): no straight range.
    let d: Vec<f64> = (0..10).map(|k| d0 * (-(k as f64) / 3.0).exp2()).collect();
    let n: Vec<u64> = (0..10)
        .map(|k| (3000.0 * (-0.5 * (k as f64 - 5.0).powi(2)).exp()).round() as u64)
        .collect();
    let e = fractal_dimension(&d, &n).unwrap_err().to_string();
    println!("uniform PSD {n:?}: {e}");
    assert!(e.contains("straight"), "{e}");
    // Mono-disperse, or barely crushed: no D, and the reason says so.
    let e = fractal_dimension(&[d0], &[857]).unwrap_err().to_string();
    assert!(e.contains("fewer than 3"), "{e}");
    let e = fractal_dimension(&[d0, 0.8 * d0, 0.63 * d0], &[800, 50, 9])
        .unwrap_err()
        .to_string();
    assert!(e.contains("fewer than 3"), "{e}");
    // Classes populated but all still filling (the top class the most populated, counts
    // falling with size): no range.
    assert!(fractal_dimension(&d[..4], &[800, 300, 100, 30]).is_err());

    // A cascade's dust (the shape of a fines-scaled paper run at 25 MPa): a line of D 2.5 over
    // 5 classes, a fine tail falling by 3 per class over 6 (five of them holding >= 10, so
    // with the line's last class a perfectly straight falling run of 6), then, far finer,
    // a cluster of dust whose middle class is the most populated of all. The range is the
    // line, not the longer falling tail.
    let (mut d, mut n) = crushed_psd(d0, 400, 200.0, 2.5, 5, 6);
    let k_dust = d.len() as i32 + 12;
    for (j, c) in [800u64, 1600, 9000, 600, 200].into_iter().enumerate() {
        d.push(d0 * (-((k_dust + j as i32) as f64) / 3.0).exp2());
        n.push(c);
    }
    assert_eq!(n.iter().max(), Some(&9000));
    let f = fractal_dimension(&d, &n).unwrap();
    println!("line, tail and dust: {n:?}: {f:?}");
    assert!((f.d - 2.5).abs() < 0.05, "{f:?}");
    assert_eq!(f.n_classes, 5, "{f:?}");
    assert!((f.d_min / (d0 * (-5f64 / 3.0).exp2()) - 1.0).abs() < 1e-12);
}

#[test]
fn two_segment_curve_gives_yield_at_the_kink() {
    let sigma = stages(160); // 0.125 .. 20 MPa
                             // (a) Straight segments in log e - log sigma, kink between two stages.
    let sy = 7.3e6;
    let e = two_segment_loglog(&sigma, sy, 0.70, 0.02, 0.5);
    let y = yield_point(&sigma, &e).unwrap();
    let err = (y.sigma_y - sy).abs() / sy;
    println!(
        "log-log kink: sigma_y {:.4} MPa (true 7.3, rel err {:.2e}), e_y {:.5}, slopes {:.4} / {:.4}",
        y.sigma_y * 1e-6,
        err,
        y.e_y,
        y.pre_slope,
        y.post_slope
    );
    assert!(err < 1e-3, "relative error {err}");
    assert!((y.e_y - 0.70).abs() < 1e-3);
    assert!((y.pre_slope - 0.02).abs() < 1e-3 && (y.post_slope - 0.5).abs() < 1e-3);

    // (b) Straight segments in e - log10 sigma (Casagrande's plot): the kink is not a kink
    // of log e, the NCL bends; the fit still finds it within 10 %.
    let (cs, cc, ey) = (0.02, 0.40, 0.70);
    let e_lin: Vec<f64> = sigma
        .iter()
        .map(|&s| {
            let c = if s < sy { cs } else { cc };
            ey - c * (s / sy).log10()
        })
        .collect();
    let y = yield_point(&sigma, &e_lin).unwrap();
    let err = (y.sigma_y - sy).abs() / sy;
    println!(
        "e-log kink: sigma_y {:.4} MPa (true 7.3, rel err {:.3})",
        y.sigma_y * 1e-6,
        err
    );
    assert!(err < 0.10, "relative error {err}");

    // (c) Few stages: the kink is still found with 3 points either side.
    let few: Vec<f64> = [1e6, 2e6, 4e6, 8e6, 12e6, 16e6, 20e6].to_vec();
    let e_few = two_segment_loglog(&few, 5e6, 0.7, 0.02, 0.5);
    let y = yield_point(&few, &e_few).unwrap();
    println!("7-point kink: sigma_y {:.4} MPa (true 5)", y.sigma_y * 1e-6);
    assert!((y.sigma_y - 5e6).abs() / 5e6 < 1e-3);
    assert!(yield_point(&few[..5], &e_few[..5]).is_none());

    // (d) No yield: a Hertzian (elastic) curve e = e0 - c sigma^(2/3), and a straight line.
    let e_el: Vec<f64> = sigma
        .iter()
        .map(|s| 0.75 - 0.05 * (s / 20e6).powf(2.0 / 3.0))
        .collect();
    assert!(yield_point(&sigma, &e_el).is_none());
    let e_line: Vec<f64> = sigma.iter().map(|s| 0.6 * (s / 1e6).powf(-0.5)).collect();
    assert!(yield_point(&sigma, &e_line).is_none());
}

/// A compression curve with a rounded knee: log10 e follows the elastic line of slope `pre`
/// and bends over a width `w` (in log10 sigma) into the straight NCL of slope `post`; the
/// two straight lines meet at (sigma_y, e_y).
fn rounded_knee(sigma: &[f64], sigma_y: f64, e_y: f64, pre: f64, post: f64, w: f64) -> Vec<f64> {
    sigma
        .iter()
        .map(|&s| {
            let x = (s / sigma_y).log10();
            let soft = w * (x / w).exp().ln_1p();
            10f64.powf(e_y.log10() - pre * x - (post - pre) * soft)
        })
        .collect()
}

#[test]
fn yield_stress_does_not_move_when_the_curve_goes_on() {
    // Knee at 5 MPa, 125 kPa stages to 40 MPa, rounded over w (log10 stress).
    let sy = 5e6;
    let sigma = stages(320);
    let truncated = |e: &[f64], factor: f64| {
        let n = sigma
            .iter()
            .filter(|&&s| s <= factor * sy * (1.0 + 1e-12))
            .count();
        yield_point(&sigma[..n], &e[..n]).unwrap()
    };
    for w in [0.03, 0.05, 0.1] {
        let e = rounded_knee(&sigma, sy, 0.70, 0.02, 0.5, w);
        let found: Vec<_> = [1.5, 2.0, 4.0, 8.0].map(|f| truncated(&e, f)).to_vec();
        println!(
            "knee width {w}: yield to 1.5 / 2 / 4 / 8 x: {:.4} / {:.4} / {:.4} / {:.4} MPa",
            found[0].sigma_y * 1e-6,
            found[1].sigma_y * 1e-6,
            found[2].sigma_y * 1e-6,
            found[3].sigma_y * 1e-6
        );
        // Past twice the yield, further stages leave it exactly where it was.
        assert!(found[1..]
            .iter()
            .all(|y| y.span_reached && y.sigma_y == found[3].sigma_y));
        // Within 10 % of the meeting point of the two straight lines up to a knee of 0.05;
        // a broader knee puts it earlier, inside the knee.
        if w <= 0.05 {
            assert!((found[3].sigma_y / sy - 1.0).abs() < 0.10, "{:?}", found[3]);
        }
        // Short of twice the yield the curve gives the kink of what it has, flagged.
        assert!(!found[0].span_reached);
        if w <= 0.03 {
            assert!((found[0].sigma_y / found[3].sigma_y - 1.0).abs() < 0.02);
        }
    }
    let e = rounded_knee(&sigma, sy, 0.70, 0.02, 0.5, 0.05);
    let y8 = truncated(&e, 8.0).sigma_y;
    // An NCL that bends at high stress (slope rising from 0.5 to 0.8 past 4 sigma_y) does
    // not move it either.
    let bent: Vec<f64> = sigma
        .iter()
        .zip(&e)
        .map(|(&s, &v)| {
            if s > 4.0 * sy {
                v * (s / (4.0 * sy)).powf(-0.3)
            } else {
                v
            }
        })
        .collect();
    assert_eq!(yield_point(&sigma, &bent).unwrap().sigma_y, y8);
}

#[test]
fn work_is_proportional_to_new_surface() {
    let x: Vec<f64> = (0..50).map(|i| 100.0 * i as f64).collect();
    let y: Vec<f64> = x.iter().map(|v| 480.0 * v).collect();
    let f = proportional_fit(&x, &y).unwrap();
    assert!((f.slope - 480.0).abs() < 1e-9 && (f.r2 - 1.0).abs() < 1e-12);
    // An offset line y = 480 x + c is not a proportionality: R^2 drops.
    let y2: Vec<f64> = y.iter().map(|v| v + 1e6).collect();
    let g = proportional_fit(&x, &y2).unwrap();
    println!("offset line: slope {:.1} R2 {:.4}", g.slope, g.r2);
    assert!(g.r2 < 0.9);
    assert_eq!(interpolate(&[1.0, 2.0], &[10.0, 20.0], 1.25), Some(12.5));
    let (m, s, n) = mean_std(&[1.0, 2.0, 3.0, f64::NAN]);
    assert_eq!((m, n), (Some(2.0), 3));
    assert!((s.unwrap() - 1.0).abs() < 1e-12);
}

/// The cost in particle-steps of `scripts/studies/speed_vs_error.py`: each stage's particle
/// count times the steps it took, summed stage by stage.
#[test]
fn the_cost_in_particle_steps_adds_each_stage_s_particles_times_its_steps() {
    assert!(particle_steps(&[], &[]).is_empty());
    assert_eq!(particle_steps(&[857], &[4000]), vec![857.0 * 4000.0]);
    // 10 particles for 100 steps, 20 for 150, 30 for 50.
    assert_eq!(
        particle_steps(&[10, 20, 30], &[100, 250, 300]),
        vec![1000.0, 4000.0, 5500.0]
    );
    // A series cut short in one column is read to the shorter one.
    assert_eq!(
        particle_steps(&[10, 20, 30], &[100, 250]),
        vec![1000.0, 4000.0]
    );
    // Exact in integers: 30 000 particles over 3e11 steps, then one more step.
    let big = particle_steps(&[30_000, 30_000], &[300_000_000_000, 300_000_000_001]);
    assert_eq!(big, vec![9e15, 9e15 + 30_000.0]);
}

/// The older fractal rule kept for the speed-against-error tables: the slope of
/// ln N(>= d) against ln d over the classes of at least 10 grains.
#[test]
fn the_cumulative_fractal_dimension_is_the_slope_of_the_number_coarser_than_each_class() {
    let d0 = 2e-3;
    let d: Vec<f64> = (0..7).map(|k| d0 * (-(k as f64) / 3.0).exp2()).collect();
    // N(>= d_k) = 10 2^k: D = 3 exactly (d_k halves in volume per class); the finest class
    // (4 grains) is under 10, left out of the fit.
    let n = [10, 10, 20, 40, 80, 160, 4];
    let dc = fractal_dimension_cumulative(&d, &n).unwrap();
    assert!((dc - 3.0).abs() < 1e-12, "{dc}");
    // Any order of the classes; the thin fine class does not move it.
    let (rd, rn): (Vec<f64>, Vec<u64>) = d.iter().rev().zip(n.iter().rev()).unzip();
    assert_eq!(fractal_dimension_cumulative(&rd, &rn), Some(dc));
    assert_eq!(fractal_dimension_cumulative(&d[..6], &n[..6]), Some(dc));
    // A thin coarse class is counted in N(>= d) of the finer ones but not fitted: with 5
    // leftover grains on top, the fit is over ln(15 .. 315).
    let mut d2 = vec![2.0 * d0];
    d2.extend(&d);
    let n2 = [5, 10, 10, 20, 40, 80, 160, 4];
    let x: Vec<f64> = d[..6].iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = [15.0f64, 25.0, 45.0, 85.0, 165.0, 325.0]
        .iter()
        .map(|v| v.ln())
        .collect();
    let want = -linear_fit(&x, &y).unwrap().slope;
    let got = fractal_dimension_cumulative(&d2, &n2).unwrap();
    assert!((got - want).abs() < 1e-12, "{got} against {want}");
    // Fewer than 3 classes of 10, one class, none: no D.
    assert_eq!(fractal_dimension_cumulative(&d[..3], &[10, 10, 9]), None);
    assert_eq!(fractal_dimension_cumulative(&[d0], &[857]), None);
    assert_eq!(fractal_dimension_cumulative(&[], &[]), None);
}

/// The NCL over a stress range: the paper study's matched range from the yield to
/// 1.4 times it.
#[test]
fn the_ncl_between_two_stresses_uses_only_the_stages_between_them() {
    let sigma = stages(160);
    // Slope 0.02 below 8 MPa, 0.5 from 8 to 12 MPa, 0.3 beyond.
    let e: Vec<f64> = sigma
        .iter()
        .map(|&s| {
            let (a, b) = (8e6, 12e6);
            let ea = 0.7;
            if s < a {
                ea * (s / a).powf(-0.02)
            } else if s <= b {
                ea * (s / a).powf(-0.5)
            } else {
                ea * (b / a).powf(-0.5) * (s / b).powf(-0.3)
            }
        })
        .collect();
    let f = ncl_fit_between(&sigma, &e, 8e6, NCL_SHORT_SPAN * 8e6).unwrap();
    assert!((f.slope - 0.5).abs() < 1e-9, "{}", f.slope);
    assert_eq!(f.n, 26); // 8.0, 8.125, ..., 11.125 MPa
                         // Open above, it is the NCL fit of the whole rest.
    assert_eq!(
        ncl_fit_between(&sigma, &e, 8e6, f64::INFINITY),
        ncl_fit(&sigma, &e, 8e6)
    );
    // Fewer than 3 stages in the range, one stage, none: no fit.
    assert!(ncl_fit_between(&sigma, &e, 8e6, 8.2e6).is_none());
    assert!(ncl_fit_between(&sigma[..1], &e[..1], 0.0, 1e9).is_none());
    assert!(ncl_fit_between(&[], &[], 0.0, 1e9).is_none());
}

// ---------------------------------------------------------------------------------------
// Synthetic simulation files.
// ---------------------------------------------------------------------------------------

/// Known answers of a synthetic simulation.
struct Synthetic {
    name: String,
    sigma_y: f64,
    /// Mean characteristic stress / initial strength at the snapshot nearest yield.
    normalised_at_yield: f64,
}

const GAMMA: f64 = 500.0; // J/m^2, work per unit new surface
const N_TOP: f64 = 40.0; // particles of the largest class after yield
const D_TRUE: f64 = 2.5;

/// Population (diameters and class index) at stress sigma for yield stress sigma_y:
/// the prepared n0 grains of d0 up to 1.12 sigma_y, then a fractal N(>= d_k) =
/// N_TOP 2^(k D / 3) over K = 1 + floor(6 log2(sigma / sigma_y)) classes.
fn population(sigma: f64, sigma_y: f64, n0: usize) -> Vec<u32> {
    let k_count = if sigma > sigma_y {
        1 + (6.0 * (sigma / sigma_y).log2()).floor() as u32
    } else {
        1
    };
    if k_count == 1 {
        return vec![0; n0];
    }
    let mut cls = Vec::new();
    let mut above = 0u64;
    for k in 0..k_count {
        let n_k = (N_TOP * (k as f64 * D_TRUE / 3.0).exp2()).round() as u64;
        cls.extend(std::iter::repeat_n(k, (n_k - above) as usize));
        above = n_k;
    }
    cls
}

/// Writes `<dir>/<name>.h5`: 160 stages of 125 kPa, log e - log sigma_v two straight
/// segments (slopes 0.02 and 0.5) meeting at sigma_y, work W/V_s = GAMMA (S - S0)/V_s,
/// snapshots every 1 MPa with the [`population`] and characteristic stresses
/// 0.3 sigma0 (sigma / sigma_y) (d0 / d).
fn write_synthetic(dir: &Path, criterion: Criterion, seed: u64, sigma_y: f64) -> Synthetic {
    write_synthetic_stopped(dir, criterion, seed, sigma_y, End::MaxStress)
}

/// How a synthetic run ends.
#[derive(Clone, Copy, PartialEq)]
enum End {
    /// At its last stage, on `stop.max_stress`.
    MaxStress,
    /// Inside a stage, in the middle of an avalanche, on the time-step guard.
    Cut,
    /// At its last stage, on the wall-clock guard (`stop.wall_clock_s`).
    WallClock,
}

/// [`write_synthetic`], and with [`End::Cut`] one more row as a guard leaves it when it stops a run
/// inside a stage in the middle of an avalanche: short of equilibrium, its stress 1.4 times
/// the last stage's (the fragments' release pushing on the platen), e 0.004 higher, 361 more
/// particles (the shape of the paper study's q seed 3: 21.2 MPa in equilibrium, 29.8 recorded).
fn write_synthetic_stopped(
    dir: &Path,
    criterion: Criterion,
    seed: u64,
    sigma_y: f64,
    end: End,
) -> Synthetic {
    let mut cfg = SceneConfig {
        seed,
        ..Default::default()
    };
    cfg.breakage.criterion = criterion;
    let m = cfg.breakage.weibull_modulus;
    let name = format!("{}-m{}-s{}", criterion.name(), m, seed);
    let d0 = cfg.sample.diameter;
    let n0 = cfg.sample.n_particles;
    let weibull = WeibullStrength::for_criterion(
        criterion,
        cfg.breakage.fmax_strength,
        cfg.breakage.reference_diameter,
        m,
        cfg.breakage.size_effect,
    )
    .unwrap();
    let s0 = weibull.sigma0(d0);
    let vs = n0 as f64 * std::f64::consts::PI / 6.0 * d0.powi(3);
    let area0 = n0 as f64 * std::f64::consts::PI * d0 * d0;
    let mut sim = SimulationFile::create(
        dir,
        RunInfo {
            name: name.clone(),
            criterion: criterion.name().into(),
            seed,
            weibull_modulus: m,
            config_yaml: serde_yaml::to_string(&cfg).unwrap(),
        },
    )
    .unwrap();
    let sigma = stages(160);
    let e = two_segment_loglog(&sigma, sigma_y, 0.70, 0.02, 0.5);
    let mut rows = Vec::new();
    let (mut work, mut e_prev, mut s_prev) = (0.0, 0.75, 0.0);
    let mut snap_index = 0u32;
    let mut normalised_at_yield = f64::NAN;
    let mut best = f64::INFINITY;
    for (k, (&s, &ek)) in sigma.iter().zip(&e).enumerate() {
        work += 0.5 * (s + s_prev) * (e_prev - ek).abs();
        (e_prev, s_prev) = (ek, s);
        let cls = population(s, sigma_y, n0);
        let broken = if s > sigma_y {
            (0.5 * n0 as f64 * (s / sigma_y - 1.0)).round() as u64
        } else {
            0
        };
        rows.push(SeriesRow {
            sigma_v: s,
            void_ratio: ek,
            void_ratio_nominal: ek + 0.01,
            equilibrium: true,
            axial_strain: (0.75 - ek) / 1.75,
            n_particles: cls.len() as u64,
            n_broken: broken,
            mean_coordination: 4.5 + 0.5 * s / sigma_y,
            work_per_solid_volume: work,
            surface_area: area0 + vs * work / GAMMA,
            time: 1e-3 * (k + 1) as f64,
            steps: 1000 * (k as u64 + 1),
            wall_s: 2.0 * (k + 1) as f64,
        });
        if (k + 1) % 8 == 0 {
            // A snapshot every 1 MPa.
            let scale = 0.3 * s0 * s / sigma_y;
            if (s - sigma_y).abs() < best {
                best = (s - sigma_y).abs();
                normalised_at_yield = 0.3 * s / sigma_y; // all particles in class 0 here
            }
            let snap = synthetic_snapshot(snap_index, &rows, &cls, d0, scale, &weibull, seed);
            sim.write_snapshot(&snap).unwrap();
            snap_index += 1;
        }
    }
    let stop = if end == End::Cut {
        let last = *rows.last().unwrap();
        rows.push(SeriesRow {
            sigma_v: 1.4 * last.sigma_v,
            void_ratio: last.void_ratio + 0.004,
            void_ratio_nominal: last.void_ratio_nominal + 0.004,
            equilibrium: false,
            n_particles: last.n_particles + 361,
            n_broken: last.n_broken + 361,
            steps: last.steps + 75_000,
            wall_s: last.wall_s + 5.0,
            ..last
        });
        "min_time_step"
    } else if end == End::WallClock {
        "wall_clock"
    } else {
        "max_stress"
    };
    sim.write_main(&rows, Status::Done, "", stop).unwrap();
    sim.consolidate().unwrap();
    Synthetic {
        name,
        sigma_y,
        normalised_at_yield,
    }
}

fn synthetic_snapshot(
    index: u32,
    rows: &[SeriesRow],
    cls: &[u32],
    d0: f64,
    scale: f64,
    weibull: &WeibullStrength,
    seed: u64,
) -> Snapshot {
    let last = rows.last().unwrap();
    let n = cls.len();
    let diam: Vec<f64> = cls
        .iter()
        .map(|&k| d0 * (-(k as f64) / 3.0).exp2())
        .collect();
    let coordination: Vec<u32> = cls.iter().map(|&k| 6u32.saturating_sub(k)).collect();
    let char_stress: Vec<f64> = diam.iter().map(|d| scale * d0 / d).collect();
    let strength: Vec<f64> = diam
        .iter()
        .enumerate()
        .map(|(i, &d)| weibull.draw(d, seed, i as u64))
        .collect();
    let particles = ParticleSnapshot {
        id: (0..n as u64).collect(),
        position: (0..n)
            .map(|i| {
                let t = i as f64 * 2.399;
                let r = 9e-3 * ((i as f64 + 0.5) / n as f64).sqrt();
                [r * t.cos(), r * t.sin(), 20e-3 * (i as f64 / n as f64)]
            })
            .collect(),
        radius: diam.iter().map(|d| 0.5 * d).collect(),
        velocity: vec![[0.0; 3]; n],
        strength: strength.clone(),
        stress: char_stress
            .iter()
            .map(|&c| [c, 0.0, 0.0, c, 0.0, c])
            .collect(),
        char_stress: char_stress.clone(),
        coordination: coordination.clone(),
        parent: cls
            .iter()
            .map(|&k| if k == 0 { NO_PARENT } else { 0 })
            .collect(),
        generation: cls.to_vec(),
    };
    // Size classes.
    let k_max = *cls.iter().max().unwrap();
    let mut sizes = SizeClasses::default();
    let total_r3: f64 = diam.iter().map(|d| d.powi(3)).sum();
    for k in 0..=k_max {
        let members: Vec<usize> = (0..n).filter(|&i| cls[i] == k).collect();
        if members.is_empty() {
            continue;
        }
        let c = members.len() as f64;
        sizes.diameter.push(d0 * (-(k as f64) / 3.0).exp2());
        sizes.count.push(members.len() as u64);
        sizes
            .mass_fraction
            .push(members.iter().map(|&i| diam[i].powi(3)).sum::<f64>() / total_r3);
        sizes
            .mean_coordination
            .push(members.iter().map(|&i| coordination[i] as f64).sum::<f64>() / c);
        let loaded: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&i| coordination[i] > 1)
            .collect();
        sizes.mean_char_stress.push(if loaded.is_empty() {
            f64::NAN
        } else {
            loaded.iter().map(|&i| char_stress[i]).sum::<f64>() / loaded.len() as f64
        });
        sizes
            .mean_strength
            .push(members.iter().map(|&i| strength[i]).sum::<f64>() / c);
    }
    Snapshot {
        index,
        sigma_v: last.sigma_v,
        void_ratio: last.void_ratio,
        void_ratio_nominal: last.void_ratio_nominal,
        height: 0.02,
        cylinder_radius: 0.01,
        step: last.steps,
        time: last.time,
        particles,
        contacts: ContactSnapshot::default(),
        sizes,
    }
}

/// Three synthetic runs: q with seeds 1 and 2 (a group), fmax with seed 1.
fn synthetic_dir(test: &str) -> (PathBuf, Vec<Synthetic>) {
    let dir = scratch(test);
    let sims = vec![
        write_synthetic(&dir, Criterion::Q, 1, 8.3e6),
        write_synthetic(&dir, Criterion::Q, 2, 9.4e6),
        write_synthetic(&dir, Criterion::Fmax, 1, 6.6e6),
    ];
    (dir, sims)
}

const REQUIRED_KEYS: [&str; 14] = [
    "name",
    "criterion",
    "seed",
    "weibull_modulus",
    "yield_stress_pa",
    "yield_normalised_stress",
    "ncl_slope",
    "ncl_r2",
    "fractal_dimension",
    "final_stress_pa",
    "n_particles",
    "n_broken",
    "stop_reason",
    "wall_s",
];

#[test]
fn summary_of_synthetic_files_has_the_keys_and_the_known_answers() {
    let _g = serial();
    let t0 = std::time::Instant::now();
    let (dir, truth) = synthetic_dir("summary");
    // A file that is not a simulation is reported, not fatal.
    std::fs::write(dir.join("junk.h5"), b"not hdf5").unwrap();
    let text = summary_main(&dir, true).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let items = v.as_array().unwrap();
    let sims: Vec<&serde_json::Value> = items.iter().filter(|o| o["group"] == false).collect();
    let groups: Vec<&serde_json::Value> = items.iter().filter(|o| o["group"] == true).collect();
    assert_eq!(sims.len(), 4);
    assert_eq!(groups.len(), 1, "{text}");
    let junk = sims.iter().find(|o| o["name"] == "junk").unwrap();
    assert!(junk["error"].is_string());
    for t in &truth {
        let o = sims.iter().find(|o| o["name"] == t.name.as_str()).unwrap();
        for key in REQUIRED_KEYS {
            assert!(o.get(key).is_some(), "{}: key {key} missing", t.name);
        }
        let f = |k: &str| o[k].as_f64().unwrap_or_else(|| panic!("{k} is {}", o[k]));
        let sy = f("yield_stress_pa");
        println!(
            "{}: sigma_y {:.4} MPa (true {:.2}), normalised {:.4} (true {:.4}), Z_y {:.3}, \
             NCL {:.4} R2 {:.6} law {:.3}, D {:.4} R2 {:.4}, W/dS {:.2} J/m2 R2 {:.6}",
            t.name,
            sy * 1e-6,
            t.sigma_y * 1e-6,
            f("yield_normalised_stress"),
            t.normalised_at_yield,
            f("yield_mean_coordination"),
            f("ncl_slope"),
            f("ncl_r2"),
            f("ncl_law_slope"),
            f("fractal_dimension"),
            f("fractal_r2"),
            f("work_surface_slope_j_m2"),
            f("work_surface_r2"),
        );
        assert!((sy - t.sigma_y).abs() / t.sigma_y < 1e-3);
        assert!((f("yield_normalised_stress") - t.normalised_at_yield).abs() < 1e-9);
        // The mean characteristic stress is 0.3 sigma0 sigma_v / sigma_y before yield: the
        // interpolation at sigma_y gives 0.3.
        assert!((f("yield_normalised_stress_interp") - 0.3).abs() < 1e-9);
        // Z = 4.5 + 0.5 sigma / sigma_y is 5 at yield.
        assert!((f("yield_mean_coordination") - 5.0).abs() < 1e-3);
        assert!((f("ncl_slope") - 0.5).abs() < 1e-9 && (f("ncl_r2") - 1.0).abs() < 1e-9);
        assert!((f("ncl_law_slope") - 0.55).abs() < 1e-12);
        assert!((f("fractal_dimension") - D_TRUE).abs() < 0.05);
        assert!((f("work_surface_slope_j_m2") - GAMMA).abs() < 1e-6 * GAMMA);
        assert!((f("work_surface_r2") - 1.0).abs() < 1e-9);
        assert!((f("final_stress_pa") - 20e6).abs() < 1.0);
        assert_eq!(o["stop_reason"], "max_stress");
        assert_eq!(o["wall_s"].as_f64(), Some(320.0));
        assert_eq!(o["snapshots"].as_array().unwrap().len(), 20);
        // D is defined at every snapshot with >= 3 classes of >= 10 particles.
        let evo = o["snapshots"].as_array().unwrap();
        let last = evo.last().unwrap();
        assert_eq!(last["fractal_dimension"], o["fractal_dimension"]);
        assert!(evo[0]["fractal_dimension"].is_null());
        // The cumulative rule at every snapshot: none before yield (one class), and at the
        // end the slope of N(>= d) = N_TOP 2^(k D / 3), every class of >= 10 grains fitted.
        assert!(evo[0]["fractal_dimension_cumulative"].is_null());
        let dc = last["fractal_dimension_cumulative"].as_f64().unwrap();
        assert!((dc - D_TRUE).abs() < 0.05, "{dc}");
        // The NCL is one straight line of slope 0.5 from the yield on: the matched range
        // (sigma_y to 1.4 sigma_y, 125 kPa stages) gives the same slope.
        assert!((f("ncl_slope_short") - 0.5).abs() < 1e-9);
        let pts = o["ncl_short_points"].as_u64().unwrap() as f64;
        let want = (NCL_SHORT_SPAN - 1.0) * t.sigma_y / 125e3;
        assert!((pts - want).abs() <= 1.0, "{pts} stages, about {want}");
        // The cost: stage k (1000 steps each) times its particle count.
        let by_stage: Vec<f64> = o["particle_steps_by_stage"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(by_stage.len(), 160);
        let n0 = SceneConfig::default().sample.n_particles as f64;
        assert_eq!(by_stage[0], 1000.0 * n0);
        assert_eq!(f("particle_steps"), *by_stage.last().unwrap());
        assert!(by_stage.windows(2).all(|w| w[1] > w[0]));
    }
    let g = groups[0];
    assert_eq!(g["name"], "q-m3.3");
    assert_eq!(g["n_simulations"], 2);
    let mean = g["mean"]["yield_stress_pa"].as_f64().unwrap();
    let std = g["std"]["yield_stress_pa"].as_f64().unwrap();
    let true_std = (8.3e6f64 - 9.4e6).abs() / 2f64.sqrt();
    println!(
        "group q-m3.3: yield {:.4} +- {:.4} MPa (true 8.85 +- {:.4})",
        mean * 1e-6,
        std * 1e-6,
        true_std * 1e-6
    );
    assert!((mean - 8.85e6).abs() / 8.85e6 < 1e-3);
    assert!((std - true_std).abs() / true_std < 0.01);

    // The table names every simulation and the group.
    let table = summary_main(&dir, false).unwrap();
    println!("{table}");
    for t in &truth {
        assert!(table.contains(&t.name));
    }
    assert!(table.contains("q-m3.3 (2 seeds)"));
    // One file alone gives the one object the folder gave for it.
    let one: serde_json::Value = serde_json::from_str(
        &summary_main(&dir.join(format!("{}.h5", truth[0].name)), true).unwrap(),
    )
    .unwrap();
    let one = one.as_array().unwrap();
    assert_eq!(one.len(), 1);
    let in_folder = sims
        .iter()
        .find(|o| o["name"] == truth[0].name.as_str())
        .unwrap();
    assert_eq!(&one[0], *in_folder);
    // An empty folder gives an empty array; a missing one an error.
    let empty = scratch("summary-empty");
    assert_eq!(summary_main(&empty, true).unwrap().trim(), "[]");
    assert!(summary_main(&empty.join("missing"), true).is_err());
    println!("summary test {:.1} s", t0.elapsed().as_secs_f64());
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&empty);
}

/// The figures `scripts/figures.py` writes.
const FIGURES: [&str; 9] = [
    "fig1_compression.png",
    "fig3_normalised_stress.png",
    "fig4_psd.png",
    "fig5_fractal.png",
    "fig6_fractal_evolution.png",
    "fig7_work_surface.png",
    "fig9_coordination.png",
    "fig10_stress_strength.png",
    "fig11_class_stress.png",
];

#[test]
fn figures_script_writes_every_png() {
    let _g = serial();
    if !pyenv::available("h5py, numpy, matplotlib") {
        return;
    }
    let (dir, _) = synthetic_dir("figures");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/figures.py");
    let t0 = std::time::Instant::now();
    let out = pyenv::python()
        .arg(&script)
        .arg(&dir)
        .env("MPLBACKEND", "Agg")
        .env("DEMBREAK_BIN", env!("CARGO_BIN_EXE_dembreak"))
        .output()
        .unwrap();
    println!(
        "figures.py: {:.1} s\n{}{}",
        t0.elapsed().as_secs_f64(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "figures.py failed");
    for f in FIGURES {
        let p = dir.join(f);
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        println!("{f}: {} bytes", bytes.len());
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{f} is not a PNG");
        assert!(bytes.len() > 5000, "{f}: only {} bytes", bytes.len());
    }
    // DEMBREAK_KEEP_FIGURES=1 keeps the folder to look at the figures.
    if std::env::var_os("DEMBREAK_KEEP_FIGURES").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_run_stopped_inside_a_stage_reports_the_stress_it_last_carried_in_equilibrium() {
    let _g = serial();
    let dir = scratch("stopped");
    let whole = write_synthetic_stopped(&dir, Criterion::Q, 1, 8.3e6, End::MaxStress);
    let cut_dir = dir.join("cut");
    std::fs::create_dir_all(&cut_dir).unwrap();
    let cut = write_synthetic_stopped(&cut_dir, Criterion::Q, 1, 8.3e6, End::Cut);
    let one = |d: &Path| -> serde_json::Value {
        let v: serde_json::Value = serde_json::from_str(&summary_main(d, true).unwrap()).unwrap();
        v.as_array().unwrap()[0].clone()
    };
    let (a, b) = (one(&dir), one(&cut_dir));
    assert_eq!(a["name"], whole.name.as_str());
    assert_eq!(b["name"], cut.name.as_str());
    let f =
        |o: &serde_json::Value, k: &str| o[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", o[k]));
    println!(
        "whole: final {} eq {} MPa; cut: final {} eq {} MPa, N {} (eq {}), e {} (eq {})",
        f(&a, "final_stress_pa") * 1e-6,
        f(&a, "equilibrium_stress_pa") * 1e-6,
        f(&b, "final_stress_pa") * 1e-6,
        f(&b, "equilibrium_stress_pa") * 1e-6,
        f(&b, "n_particles"),
        f(&b, "equilibrium_n_particles"),
        f(&b, "final_void_ratio"),
        f(&b, "equilibrium_void_ratio"),
    );
    // A run whose last stage reached equilibrium: the two stresses are the same row's.
    assert_eq!(a["final_stress_pa"], a["equilibrium_stress_pa"]);
    assert_eq!(a["final_void_ratio"], a["equilibrium_void_ratio"]);
    assert_eq!(a["n_particles"], a["equilibrium_n_particles"]);
    assert_eq!(a["n_stages_not_equilibrium"], 0);
    // The cut run: the final figures are the cut row's, the equilibrium ones the whole run's
    // last stage (20 MPa), and the fits, which use equilibrium stages only, do not move.
    assert_eq!(b["n_stages_not_equilibrium"], 1);
    assert_eq!(b["stop_reason"], "min_time_step");
    assert!((f(&b, "final_stress_pa") - 28e6).abs() < 1.0);
    assert_eq!(b["equilibrium_stress_pa"], a["final_stress_pa"]);
    assert_eq!(b["equilibrium_void_ratio"], a["final_void_ratio"]);
    assert_eq!(b["equilibrium_n_particles"], a["n_particles"]);
    assert_eq!(f(&b, "n_particles"), f(&a, "n_particles") + 361.0);
    // The cut stage's cost is counted: its 75 000 steps times its particles, on top of the
    // whole run's stages, which are the same.
    assert_eq!(
        f(&b, "particle_steps"),
        f(&a, "particle_steps") + 75_000.0 * f(&b, "n_particles")
    );
    let stages = |o: &serde_json::Value| o["particle_steps_by_stage"].as_array().unwrap().clone();
    assert_eq!(stages(&b)[..stages(&a).len()], stages(&a)[..]);
    // The matched NCL range is fitted over the stages at equilibrium only.
    assert_eq!(a["ncl_slope_short"], b["ncl_slope_short"]);
    // The largest avalanche: the cut stage's 361 breakages, at its recorded stress; the whole
    // run breaks 0.5 n0 (0.125 / 8.3) = 6-7 grains a stage past its yield.
    assert_eq!(b["max_stage_breakages"], 361);
    assert!((f(&b, "max_stage_breakages_sigma_pa") - 28e6).abs() < 1.0);
    let most = f(&a, "max_stage_breakages");
    assert!((6.0..=7.0).contains(&most), "{most}");
    // A run stopped before 1.4 times its yield (20 MPa in equilibrium, yield near 15 MPa)
    // has a yield and an NCL, but no slope over the matched range.
    let early_dir = dir.join("early");
    std::fs::create_dir_all(&early_dir).unwrap();
    write_synthetic_stopped(&early_dir, Criterion::Q, 1, 15e6, End::Cut);
    let c = one(&early_dir);
    assert!(c["yield_stress_pa"].as_f64().is_some(), "{c}");
    assert!(c["ncl_slope"].as_f64().is_some(), "{c}");
    assert!(
        c["ncl_slope_short"].is_null() && c["ncl_short_points"].is_null(),
        "{c}"
    );
    for k in [
        "yield_stress_pa",
        "ncl_slope",
        "ncl_r2",
        "fractal_dimension",
    ] {
        assert_eq!(a[k], b[k], "{k}");
    }
    // The text table shows both stresses.
    let text = summary_main(&cut_dir, false).unwrap();
    println!("{text}");
    let head: Vec<&str> = text.lines().next().unwrap().split_whitespace().collect();
    let row: Vec<&str> = text.lines().nth(1).unwrap().split_whitespace().collect();
    let col = |name: &str| row[head.iter().position(|h| *h == name).unwrap()];
    assert_eq!(col("sigma_end_MPa"), "28.00");
    assert_eq!(col("sigma_eq_MPa"), "20.00");
    std::fs::remove_dir_all(&dir).ok();
}

/// The paper's p statement counts the mass of the classes below 1.26 mm: the second
/// generation of 2 mm grains (1.2599 mm) and finer, not the first (1.5874 mm).
#[test]
fn the_mass_finer_than_1_26_mm_counts_the_grains_broken_at_least_twice() {
    use dembreak::analysis::summary::{mass_finer_than, PAPER_P_DIAMETER_M};
    let d0: f64 = 2e-3;
    let sizes = SizeClasses {
        diameter: (0..5).map(|k| d0 * (-(k as f64) / 3.0).exp2()).collect(),
        mass_fraction: vec![0.4, 0.25, 0.2, 0.1, 0.05],
        ..SizeClasses::default()
    };
    let m = mass_finer_than(&sizes, PAPER_P_DIAMETER_M).unwrap();
    assert!((m - 0.35).abs() < 1e-12, "{m}");
    // None finer: a plain zero (not -0.0, which JSON would print as such).
    let none = mass_finer_than(&sizes, 0.5e-3).unwrap();
    assert!(none == 0.0 && none.is_sign_positive(), "{none}");
    assert_eq!(mass_finer_than(&SizeClasses::default(), 1e-3), None);
}

/// A run ended by the wall-clock guard stopped where the machine's speed put it: the summary
/// says it is not comparable and leaves it out of its seeds' group, whose mean is then that of
/// the runs that ended on their own limits.
#[test]
fn a_run_ended_by_the_wall_clock_is_not_comparable_and_stays_out_of_its_group() {
    let _g = serial();
    let dir = scratch("wall-clock");
    write_synthetic(&dir, Criterion::Q, 1, 8.3e6);
    write_synthetic(&dir, Criterion::Q, 2, 9.4e6);
    let late = write_synthetic_stopped(&dir, Criterion::Q, 3, 12.0e6, End::WallClock);
    let v: serde_json::Value = serde_json::from_str(&summary_main(&dir, true).unwrap()).unwrap();
    let items = v.as_array().unwrap();
    let sim = |name: &str| items.iter().find(|o| o["name"] == name).unwrap();
    for s in 1..=2 {
        assert_eq!(sim(&format!("q-m3.3-s{s}"))["comparable"], true);
    }
    let o = sim(&late.name);
    assert_eq!(o["comparable"], false, "{o}");
    assert_eq!(o["stop_reason"], "wall_clock");
    let notes = o["notes"].to_string();
    assert!(notes.contains("wall-clock guard"), "{notes}");
    let g = items.iter().find(|o| o["group"] == true).unwrap();
    assert_eq!(g["n_simulations"], 2, "{g}");
    let members: Vec<&str> = g["members"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap())
        .collect();
    assert!(!members.contains(&late.name.as_str()), "{members:?}");
    let mean = g["mean"]["yield_stress_pa"].as_f64().unwrap();
    assert!((mean - 8.85e6).abs() / 8.85e6 < 1e-3, "{mean}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The seed-to-seed N floor of `scripts/studies/speed_vs_error.py` (`n_common_error`) is taken
/// as a paired N error is: at the last stage both series recorded, relative to the second. The
/// cases are the shapes the paper study's references have: runs of different lengths that end
/// in or between avalanches (the longer run's last count must be ignored), equal lengths, and
/// an empty series.
#[test]
fn the_n_floor_between_seeds_compares_counts_at_their_last_common_stage() {
    // A spawned process inherits the HDF5 files other tests hold open, and their locks.
    let _g = serial();
    if !pyenv::available("h5py, numpy, matplotlib") {
        return;
    }
    let code = r#"
import math, sys
sys.path.insert(0, sys.argv[1])
from speed_vs_error import n_common_error
short = {"n_particles": [857, 900, 1200]}
long = {"n_particles": [857, 900, 1000, 30000]}
print(n_common_error(short, long), n_common_error(long, short))
print(n_common_error(long, long), n_common_error({"n_particles": []}, long))
"#;
    let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/studies");
    let out = pyenv::python()
        .args(["-c", code])
        .arg(&scripts)
        .env("MPLBACKEND", "Agg")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    // Stage 3: 1200 against 1000 (the longer run's 30 000 at stage 4 is not compared).
    assert!((v[0] - 0.2).abs() < 1e-12, "{v:?}");
    assert!((v[1] - 200.0 / 1200.0).abs() < 1e-12, "{v:?}");
    assert_eq!(v[2], 0.0, "{v:?}");
    assert!(v[3].is_nan(), "{v:?}");
}

/// `dembreak particles FILE [--snapshot K]`: one entry per particle of the snapshot asked for
/// (the last by default), the run's own criterion giving `particles/char_stress` back, and an
/// error naming the snapshot a file lacks.
#[test]
fn the_particles_command_gives_one_entry_per_particle_of_the_snapshot() {
    let _g = serial();
    let dir = scratch("particles");
    let t = write_synthetic(&dir, Criterion::P, 1, 8.3e6);
    let file = dir.join(format!("{}.h5", t.name));
    let run = |args: &[&str]| {
        crate::common::bin()
            .arg("particles")
            .arg(&file)
            .args(args)
            .output()
            .unwrap()
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", crate::common::text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["snapshot"], 19);
    assert_eq!(v["criterion"], "p");
    let snap = dembreak::io::read_snapshot(&file, 19).unwrap();
    let n = snap.particles.len();
    assert!(n > 857, "{n}");
    let arr = |o: &serde_json::Value| o.as_array().unwrap().clone();
    for key in ["id", "diameter_m", "fmax_n", "minor_axis_nz"] {
        assert_eq!(arr(&v[key]).len(), n, "{key}");
    }
    // The synthetic stress is isotropic, c in every direction: p = c (the stored
    // characteristic stress, the run's criterion), sigma1 = c, q = 0, no minor axis; no
    // contacts, so Fmax/d^2 = 0.
    let p = arr(&v["char_stress_pa"]["p"]);
    for (i, c) in snap.particles.char_stress.iter().enumerate() {
        let got = p[i].as_f64().unwrap();
        assert!((got - c).abs() <= 1e-12 * c, "{i}: {got} against {c}");
    }
    assert!(arr(&v["char_stress_pa"]["q"])
        .iter()
        .all(|q| q.as_f64().unwrap().abs() < 1e-6));
    assert!(arr(&v["minor_axis_nz"]).iter().all(|z| z.is_null()));
    assert!(arr(&v["char_stress_pa"]["fmax"])
        .iter()
        .all(|f| f.as_f64() == Some(0.0)));
    assert_eq!(arr(&v["nominal_strength_pa"]["sigma1"]).len(), n);
    // An earlier snapshot: the prepared grains only.
    let o = run(&["--snapshot", "0"]);
    let v0: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(arr(&v0["id"]).len(), 857);
    // A snapshot the file lacks is bad input (exit 2), named.
    let o = run(&["--snapshot", "99"]);
    assert_eq!(o.status.code(), Some(2), "{}", crate::common::text(&o));
    assert!(crate::common::text(&o).contains("no snapshot 99"));
    std::fs::remove_dir_all(&dir).ok();
}
