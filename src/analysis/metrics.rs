//! Metric functions on plain arrays: straight-line fits, the yield point of a compression
//! curve, the normal compression line, the fractal dimension of a size distribution and the
//! work–surface proportionality. Definitions and methods: `docs/analysis.md`.
//!
//! Logarithms are decimal (log10); slopes of log–log fits do not depend on the base.

use crate::breakage::SizeEffect;

/// Least-squares straight line y = intercept + slope x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    /// Slope dy/dx (units of y over units of x).
    pub slope: f64,
    /// Value of the line at x = 0 (units of y).
    pub intercept: f64,
    /// Coefficient of determination R^2 = 1 - SS_res / SS_tot, SS_tot about the mean of y;
    /// 1 when y is constant and fitted exactly.
    pub r2: f64,
    /// Number of points used.
    pub n: usize,
}

/// Ordinary least-squares line through the finite points (x_i, y_i); `None` with fewer than
/// two finite points or when every x is equal.
///
/// slope = sum (x - xm)(y - ym) / sum (x - xm)^2, intercept = ym - slope xm.
pub fn linear_fit(x: &[f64], y: &[f64]) -> Option<LineFit> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect();
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let xm = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let ym = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for &(a, b) in &pts {
        sxx += (a - xm) * (a - xm);
        sxy += (a - xm) * (b - ym);
        syy += (b - ym) * (b - ym);
    }
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = ym - slope * xm;
    let ss_res: f64 = pts
        .iter()
        .map(|&(a, b)| (b - intercept - slope * a).powi(2))
        .sum();
    Some(LineFit {
        slope,
        intercept,
        r2: r_squared(ss_res, syy),
        n,
    })
}

/// R^2 = 1 - ss_res / ss_tot; 1 when both vanish (a constant fitted exactly), 0 when only the
/// total does (a constant missed).
fn r_squared(ss_res: f64, ss_tot: f64) -> f64 {
    if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else if ss_res <= f64::EPSILON {
        1.0
    } else {
        0.0
    }
}

/// Least-squares proportionality y = slope x (a line through the origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProportionalFit {
    /// slope = sum x y / sum x^2 (units of y over units of x).
    pub slope: f64,
    /// R^2 = 1 - sum (y - slope x)^2 / sum (y - mean y)^2 (SS_tot about the mean, so a
    /// proportionality is not credited for the mean of y; can be negative).
    pub r2: f64,
    /// Number of points used.
    pub n: usize,
}

/// Proportional fit y = slope x over the finite points; `None` with fewer than two points or
/// when every x is zero.
pub fn proportional_fit(x: &[f64], y: &[f64]) -> Option<ProportionalFit> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect();
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let sxx: f64 = pts.iter().map(|p| p.0 * p.0).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = pts.iter().map(|p| p.0 * p.1).sum::<f64>() / sxx;
    let ym = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let ss_res: f64 = pts.iter().map(|p| (p.1 - slope * p.0).powi(2)).sum();
    let ss_tot: f64 = pts.iter().map(|p| (p.1 - ym).powi(2)).sum();
    Some(ProportionalFit {
        slope,
        r2: r_squared(ss_res, ss_tot),
        n,
    })
}

/// Smallest number of points of a compression curve for a yield search.
pub const YIELD_MIN_POINTS: usize = 6;
/// Smallest number of points on each side of the kink (the kink point counts on both).
pub const YIELD_MIN_SIDE: usize = 3;
/// A kink is a yield only if the post-yield compression slope exceeds the pre-yield one by
/// this factor ...
pub const YIELD_MIN_SLOPE_RATIO: f64 = 2.0;
/// ... and by at least this much (slopes of log10 e against log10 sigma_v).
pub const YIELD_MIN_SLOPE_JUMP: f64 = 0.05;

/// The yield point of a compression curve: kink of the best continuous two-segment fit of
/// log10 e against log10 sigma_v over the curve up to twice the kink ([`yield_point`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YieldFit {
    /// Yield stress sigma_y, Pa (the kink).
    pub sigma_y: f64,
    /// Void ratio of the fit at the kink, e_y.
    pub e_y: f64,
    /// Compression slope before yield, -d log e / d log sigma_v (positive when e falls).
    pub pre_slope: f64,
    /// Compression slope after yield, -d log e / d log sigma_v.
    pub post_slope: f64,
    /// Root-mean-square residual of the two-segment fit, in log10 e.
    pub rms: f64,
    /// Number of points used.
    pub n: usize,
    /// Whether the curve reaches [`YIELD_SPAN`] times the yield stress, so that the value no
    /// longer moves as the curve is extended.
    pub span_reached: bool,
}

/// Fits y = a + b1 min(x - xk, 0) + b2 max(x - xk, 0) by least squares for a fixed kink xk;
/// returns (sse, a, b1, b2).
fn hinge_fit(x: &[f64], y: &[f64], xk: f64) -> Option<(f64, f64, f64, f64)> {
    // Normal equations of the basis (1, u, v), u = min(dx, 0), v = max(dx, 0) (u v = 0).
    let (mut n, mut su, mut sv, mut suu, mut svv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut sy, mut suy, mut svy) = (0.0, 0.0, 0.0);
    for (&xi, &yi) in x.iter().zip(y) {
        let d = xi - xk;
        let (u, v) = if d < 0.0 { (d, 0.0) } else { (0.0, d) };
        n += 1.0;
        su += u;
        sv += v;
        suu += u * u;
        svv += v * v;
        sy += yi;
        suy += u * yi;
        svy += v * yi;
    }
    // | n  su  sv  | |a |   | sy  |
    // | su suu 0   | |b1| = | suy |
    // | sv 0   svv | |b2|   | svy |
    if suu <= 0.0 || svv <= 0.0 {
        return None;
    }
    let det = n - su * su / suu - sv * sv / svv;
    if det.abs() <= 1e-14 * n {
        return None;
    }
    let a = (sy - su * suy / suu - sv * svy / svv) / det;
    let b1 = (suy - su * a) / suu;
    let b2 = (svy - sv * a) / svv;
    let sse = x
        .iter()
        .zip(y)
        .map(|(&xi, &yi)| {
            let d = xi - xk;
            let f = a + if d < 0.0 { b1 * d } else { b2 * d };
            (yi - f).powi(2)
        })
        .sum();
    Some((sse, a, b1, b2))
}

/// How far past the kink the yield fit looks: the two-segment fit is made over the stages up
/// to `YIELD_SPAN` times the kink it finds.
pub const YIELD_SPAN: f64 = 2.0;

/// Yield point of a compression curve (sigma_v in Pa, void ratio e): the onset of the normal
/// compression line on the log e - log sigma_v plot (the paper's yield, "the onset of
/// significant crushing").
///
/// Rule (`docs/analysis.md`): with the points (log10 sigma_v, log10 e) sorted by stress
/// (sigma_v > 0, e > 0, finite), the two-segment fit of [`kink_fit`] is made over the first t
/// points, t = [`YIELD_MIN_POINTS`], [`YIELD_MIN_POINTS`] + 1, ...; the yield is its kink at
/// the first t whose last stress is at least [`YIELD_SPAN`] times that kink. So the yield
/// uses the curve up to twice itself and nothing beyond: points added past that do not move
/// it (the fit over the whole curve drifts as the NCL bends). When no t qualifies (the curve
/// ends before twice its kink), the kink of the whole curve is returned with
/// `span_reached = false`. The kink may fall between recorded stages.
pub fn yield_point(sigma_v: &[f64], e: &[f64]) -> Option<YieldFit> {
    let mut pts: Vec<(f64, f64)> = sigma_v
        .iter()
        .zip(e)
        .filter(|(s, v)| **s > 0.0 && **v > 0.0 && s.is_finite() && v.is_finite())
        .map(|(s, v)| (s.log10(), v.log10()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let span = YIELD_SPAN.log10();
    for t in YIELD_MIN_POINTS..=pts.len() {
        if let Some(f) = kink_fit(&pts[..t]) {
            if pts[t - 1].0 >= f.sigma_y.log10() + span {
                return Some(YieldFit {
                    span_reached: true,
                    ..f
                });
            }
        }
    }
    kink_fit(&pts)
}

/// The two-segment fit of [`yield_point`] over the points `pts` = (log10 sigma_v, log10 e),
/// sorted by stress.
///
/// Method: the continuous two-segment line y = y_k + s1 min(x - x_k, 0) + s2 max(x - x_k, 0)
/// is fitted by least squares for every kink x_k between the third point and the third from
/// last (so at least [`YIELD_MIN_SIDE`] points lie on each side), over a grid of 2000 kinks
/// refined by golden-section search; the best kink is returned: sigma_y = 10^x_k,
/// e_y = 10^y_k. `None` with fewer than [`YIELD_MIN_POINTS`] points, or when the post-yield
/// slope -s2 is not both [`YIELD_MIN_SLOPE_RATIO`] times and [`YIELD_MIN_SLOPE_JUMP`] more than
/// the pre-yield slope -s1 (no marked steepening: an elastic curve).
fn kink_fit(pts: &[(f64, f64)]) -> Option<YieldFit> {
    if pts.len() < YIELD_MIN_POINTS {
        return None;
    }
    let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let n = x.len();
    let (lo, hi) = (x[YIELD_MIN_SIDE - 1], x[n - YIELD_MIN_SIDE]);
    if hi <= lo {
        return None;
    }
    let sse = |xk: f64| hinge_fit(&x, &y, xk).map_or(f64::INFINITY, |f| f.0);
    const GRID: usize = 2000;
    let h = (hi - lo) / GRID as f64;
    let (mut best, mut best_sse) = (lo, f64::INFINITY);
    for i in 0..=GRID {
        let xk = lo + h * i as f64;
        let s = sse(xk);
        if s < best_sse {
            best = xk;
            best_sse = s;
        }
    }
    // Golden-section refinement within one grid step either side.
    let (mut a, mut b) = ((best - h).max(lo), (best + h).min(hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (sse(c), sse(d));
    for _ in 0..60 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = sse(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = sse(d);
        }
    }
    let refined = 0.5 * (a + b);
    if sse(refined) < best_sse {
        best = refined;
    }
    let (s, yk, b1, b2) = hinge_fit(&x, &y, best)?;
    let (pre, post) = (-b1, -b2);
    if !(post > YIELD_MIN_SLOPE_RATIO * pre.max(0.0) && post - pre >= YIELD_MIN_SLOPE_JUMP) {
        return None;
    }
    Some(YieldFit {
        sigma_y: 10f64.powf(best),
        e_y: 10f64.powf(yk),
        pre_slope: pre,
        post_slope: post,
        rms: (s / n as f64).sqrt(),
        n,
        span_reached: false,
    })
}

/// Straight-line fit of log10 e against log10 sigma_v over the points with
/// sigma_v >= `sigma_from` (Pa), sigma_v > 0 and e > 0 (the normal compression line beyond
/// yield when `sigma_from` is the yield stress). The returned slope is the compression slope
/// -d log e / d log sigma_v (positive when e falls); `None` with fewer than 3 points.
pub fn ncl_fit(sigma_v: &[f64], e: &[f64], sigma_from: f64) -> Option<LineFit> {
    ncl_fit_between(sigma_v, e, sigma_from, f64::INFINITY)
}

/// Upper end of the matched NCL range of [`SimulationSummary::ncl_slope_short`], in units of
/// the yield stress: the NCL is fitted from sigma_y to 1.4 sigma_y, the shortest post-yield
/// range of the paper study's Weibull-modulus sweep (Fmax/d^2 at m = 5, seed 1: 8.2 to
/// 11.5 MPa), so that runs of every modulus are compared over the same range.
///
/// [`SimulationSummary::ncl_slope_short`]: crate::analysis::SimulationSummary::ncl_slope_short
pub const NCL_SHORT_SPAN: f64 = 1.4;

/// [`ncl_fit`] over the points with `sigma_from` <= sigma_v <= `sigma_to` (Pa) only; `None`
/// with fewer than 3 such points (with sigma_v > 0 and e > 0) or when they share one stress.
pub fn ncl_fit_between(
    sigma_v: &[f64],
    e: &[f64],
    sigma_from: f64,
    sigma_to: f64,
) -> Option<LineFit> {
    let (x, y): (Vec<f64>, Vec<f64>) = sigma_v
        .iter()
        .zip(e)
        .filter(|(s, v)| **s >= sigma_from && **s <= sigma_to && **s > 0.0 && **v > 0.0)
        .map(|(s, v)| (s.log10(), v.log10()))
        .unzip();
    if x.len() < 3 {
        return None;
    }
    linear_fit(&x, &y).map(|f| LineFit {
        slope: -f.slope,
        ..f
    })
}

/// Slope of the compression law (paper eq. 7), 1 / (2 b), with b the size-effect exponent of
/// the strength, sigma0 ~ d^(-b): b = 3/m (volume), 2/m (surface); dimensionless. `None`
/// without a size effect (b = 0) or for a non-positive modulus.
pub fn compression_law_slope(weibull_modulus: f64, size_effect: SizeEffect) -> Option<f64> {
    if weibull_modulus <= 0.0 || !weibull_modulus.is_finite() {
        return None;
    }
    let b = match size_effect {
        SizeEffect::Volume => 3.0 / weibull_modulus,
        SizeEffect::Surface => 2.0 / weibull_modulus,
        SizeEffect::None => return None,
    };
    Some(1.0 / (2.0 * b))
}

/// The size class index k = round(3 log2(d0 / d)) (class diameter d0 2^(-k/3)); one
/// definition, that of the snapshots' `/sizes` (`oedometer::snapshot::size_class`).
pub use crate::oedometer::snapshot::size_class;

/// Size classes of a population of diameters (m): (class diameters d0 2^(-k/3) in descending
/// order, counts), only classes that hold particles.
pub fn size_class_counts(d0: f64, diameters: &[f64]) -> (Vec<f64>, Vec<u64>) {
    let mut counts = std::collections::BTreeMap::<u32, u64>::new();
    for &d in diameters.iter().filter(|d| **d > 0.0 && d.is_finite()) {
        *counts.entry(size_class(d0, d)).or_default() += 1;
    }
    counts
        .into_iter()
        .map(|(k, c)| (d0 * (-(k as f64) / 3.0).exp2(), c))
        .unzip()
}

/// Smallest particle count of a size class in a fractal range.
pub const FRACTAL_MIN_COUNT: u64 = 10;
/// Smallest number of adjacent size classes of a fractal range.
pub const FRACTAL_MIN_CLASSES: usize = 3;
/// Smallest R^2 of the straight line over a fractal range.
pub const FRACTAL_MIN_R2: f64 = 0.98;
/// Largest distance of a class from the line over a fractal range, in log10 of its count
/// (0.1: a factor 1.26).
pub const FRACTAL_MAX_RESIDUAL: f64 = 0.1;

/// Fractal dimension of a size distribution over its straight range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FractalFit {
    /// D = -slope of log10 n_k against log10 d_k over the range, dimensionless.
    pub d: f64,
    /// Intercept a of that line, log10 n = a - D log10 d (d in m).
    pub intercept: f64,
    /// R^2 of that line.
    pub r2: f64,
    /// Number of size classes in the range.
    pub n_classes: usize,
    /// Diameter of the finest class of the range, m.
    pub d_min: f64,
    /// Diameter of the coarsest class of the range, m.
    pub d_max: f64,
}

/// The size classes (diameter in m, count) whose diameter is finite and > 0, coarsest first.
fn classes_coarse_first(diameter: &[f64], count: &[u64]) -> Vec<(f64, u64)> {
    let mut classes: Vec<(f64, u64)> = diameter
        .iter()
        .zip(count)
        .filter(|(d, _)| **d > 0.0 && d.is_finite())
        .map(|(&d, &c)| (d, c))
        .collect();
    classes.sort_by(|a, b| b.0.total_cmp(&a.0));
    classes
}

/// Fractal dimension D of a discrete size distribution given as classes (diameter in m, any
/// order; count), with classes a factor 2^(1/3) apart (those of the two-way split; a class
/// missing from the list holds no particle).
///
/// Rule (`docs/analysis.md`): with n_k the count of class k (k = 0 the coarsest listed, k + 1 a
/// factor 2^(1/3) finer), a fractal population has n_k ~ d_k^(-D), the same power as N(>= d)
/// (paper, Fig. 5). The fit uses only
/// - classes no finer than the most populated one: the finer ones are still being filled by
///   breakage, their counts fall with d;
/// - runs of at least [`FRACTAL_MIN_CLASSES`] adjacent classes, each holding at least
///   [`FRACTAL_MIN_COUNT`] particles;
/// - lines of D > 0 (counts rising towards the finer classes), as a fractal population's are.
///   A falling run is a fine tail still being filled; it can come before the most populated
///   class when a cascade of re-breaking fragments piles dust far below it (a paper-study run
///   with the fines' inertia scaled: 9 461 fragments of 0.2 um, the peak, under a falling
///   tail of six classes from 0.31 to 0.10 mm, which gave D = -3.21 before this rule).
///
/// Among those runs, the straight range is the longest whose least-squares line of
/// log10 n_k against log10 d_k has R^2 >= [`FRACTAL_MIN_R2`] and every class within
/// [`FRACTAL_MAX_RESIDUAL`] of the line (ties: the larger R^2, then the finer run). The most
/// populated class is sought below the coarsest class. A coarse
/// class left over by breakage (the unbroken original grains) lies off the line and so
/// outside the range. `Err` with the reason when no run qualifies: a mono-disperse or barely
/// crushed sample, or a uniform one (its counts curve over any three classes).
pub fn fractal_dimension(diameter: &[f64], count: &[u64]) -> Result<FractalFit, NoFractalFit> {
    let classes = classes_coarse_first(diameter, count);
    let Some(&(d_top, _)) = classes.first() else {
        return Err(NoFractalFit::NoParticles);
    };
    // Class index from the coarsest listed class. The most populated class below the
    // coarsest (the coarsest of equals) ends the candidates: the coarsest holds the original
    // grains, whose count says nothing about how far the fine classes are filled.
    let index = |d: f64| (3.0 * (d_top / d).log2()).round() as i64;
    let peak = (1..classes.len()).fold(0, |best, i| {
        if best == 0 || classes[i].1 > classes[best].1 {
            i
        } else {
            best
        }
    });
    let cand = &classes[..=peak];
    let populated = classes.iter().filter(|c| c.1 >= FRACTAL_MIN_COUNT).count();
    if populated < FRACTAL_MIN_CLASSES {
        return Err(NoFractalFit::TooFewClasses);
    }
    let mut best: Option<FractalFit> = None;
    for a in 0..cand.len() {
        for b in a + FRACTAL_MIN_CLASSES - 1..cand.len() {
            let run = &cand[a..=b];
            let adjacent = run.windows(2).all(|w| index(w[1].0) == index(w[0].0) + 1);
            if !adjacent || run.iter().any(|c| c.1 < FRACTAL_MIN_COUNT) {
                continue;
            }
            let x: Vec<f64> = run.iter().map(|c| c.0.log10()).collect();
            let y: Vec<f64> = run.iter().map(|c| (c.1 as f64).log10()).collect();
            let Some(f) = linear_fit(&x, &y) else {
                continue;
            };
            let max_res = x
                .iter()
                .zip(&y)
                .map(|(xi, yi)| (yi - f.intercept - f.slope * xi).abs())
                .fold(0.0, f64::max);
            if f.slope >= 0.0 || f.r2 < FRACTAL_MIN_R2 || max_res > FRACTAL_MAX_RESIDUAL {
                continue;
            }
            let fit = FractalFit {
                d: -f.slope,
                intercept: f.intercept,
                r2: f.r2,
                n_classes: run.len(),
                d_min: run[run.len() - 1].0,
                d_max: run[0].0,
            };
            if best.is_none_or(|g| (fit.n_classes, fit.r2) >= (g.n_classes, g.r2)) {
                best = Some(fit);
            }
        }
    }
    best.ok_or(NoFractalFit::NotStraight {
        peak_diameter: classes[peak].0,
    })
}

/// Why a size distribution has no fractal dimension ([`fractal_dimension`]); the message is
/// the reason `summary` reports.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum NoFractalFit {
    /// No particle of a finite diameter > 0.
    #[error("no particles")]
    NoParticles,
    /// Fewer than [`FRACTAL_MIN_CLASSES`] classes hold [`FRACTAL_MIN_COUNT`] particles (a
    /// mono-disperse or barely crushed sample).
    #[error("fewer than {FRACTAL_MIN_CLASSES} size classes hold >= {FRACTAL_MIN_COUNT} particles")]
    TooFewClasses,
    /// No qualifying run of classes is straight enough.
    #[error(
        "no run of {FRACTAL_MIN_CLASSES} or more adjacent classes (>= {FRACTAL_MIN_COUNT} \
         particles each, no finer than the most populated class, d = {:.3} mm) is straight \
         (R^2 >= {FRACTAL_MIN_R2}, residuals <= {FRACTAL_MAX_RESIDUAL} in log10 count)",
        peak_diameter * 1e3
    )]
    NotStraight {
        /// Diameter of the most populated class (the finest a run may reach), m.
        peak_diameter: f64,
    },
}

/// The cost of a run in particle-steps at the end of each recorded stage, cumulative:
/// entry k = sum over stages i <= k of N_i (steps_i - steps_(i-1)), with N_i the particle
/// count recorded at stage i (`/series/n_particles`), steps_i the time steps since the start
/// at its end (`/series/steps`) and steps_(-1) = 0. Dimensionless (particles x steps); it does
/// not depend on the machine or its load, unlike the wall-clock time. Empty for no stage.
///
/// The sums are made in integers and rounded once to f64, so they are exact below 2^53
/// (about 9e15 particle-steps). The two arrays are read up to the shorter one.
pub fn particle_steps(n_particles: &[u64], steps: &[u64]) -> Vec<f64> {
    let mut prev = 0i128;
    let mut total = 0i128;
    n_particles
        .iter()
        .zip(steps)
        .map(|(&n, &st)| {
            total += n as i128 * (st as i128 - prev);
            prev = st as i128;
            total as f64
        })
        .collect()
}

/// Fractal dimension D by the older, cumulative rule: the least-squares slope of
/// ln N(>= d) against ln d, N(>= d_k) the number of particles in class k and every coarser
/// class, over the classes holding at least [`FRACTAL_MIN_COUNT`] particles (at least
/// [`FRACTAL_MIN_CLASSES`] of them); D = -slope, dimensionless. Classes are (diameter in m,
/// any order; count); classes of a diameter that is not finite and > 0 are left out. `None`
/// with too few classes.
///
/// Unlike [`fractal_dimension`] it takes every populated class, the under-filled fine tail and
/// the leftover original grains included (`docs/analysis.md`); it is kept because the
/// committed speed-against-error tables compare runs cut short by a guard with it.
pub fn fractal_dimension_cumulative(diameter: &[f64], count: &[u64]) -> Option<f64> {
    let classes = classes_coarse_first(diameter, count);
    let mut above = 0u64;
    let (x, y): (Vec<f64>, Vec<f64>) = classes
        .iter()
        .filter_map(|&(d, c)| {
            above += c;
            (c >= FRACTAL_MIN_COUNT).then(|| (d.ln(), (above as f64).ln()))
        })
        .unzip();
    if x.len() < FRACTAL_MIN_CLASSES {
        return None;
    }
    linear_fit(&x, &y).map(|f| -f.slope)
}

/// Linear interpolation of y at `x0` on the points (x_i, y_i) sorted by x; clamped to the
/// first / last value outside; `None` for no finite point.
pub fn interpolate(x: &[f64], y: &[f64], x0: f64) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let first = *pts.first()?;
    let last = *pts.last()?;
    if x0 <= first.0 {
        return Some(first.1);
    }
    if x0 >= last.0 {
        return Some(last.1);
    }
    let k = pts.partition_point(|p| p.0 <= x0);
    let (a, b) = (pts[k - 1], pts[k]);
    if b.0 == a.0 {
        return Some(a.1);
    }
    Some(a.1 + (b.1 - a.1) * (x0 - a.0) / (b.0 - a.0))
}

/// Mean and sample standard deviation (n - 1 in the denominator) of the finite values:
/// (mean, std, n); std is `None` for fewer than two values, both for none.
pub fn mean_std(values: &[f64]) -> (Option<f64>, Option<f64>, usize) {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    if n == 0 {
        return (None, None, 0);
    }
    let m = v.iter().sum::<f64>() / n as f64;
    let std =
        (n >= 2).then(|| (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt());
    (Some(m), std, n)
}
