//! The four breakage criteria: the characteristic stress a particle's strength is compared with.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Experimental Weibull strength (F/d^2 at 37 % survival) of 2 mm silica sand grains, Pa
/// (McDowell 2002; Table 2 of de Bono & McDowell 2016: 41.7 MPa at 2 mm).
pub const EXPERIMENTAL_STRENGTH_2MM: f64 = 41.7e6;

/// Diameter at which [`EXPERIMENTAL_STRENGTH_2MM`] was measured, m.
pub const REFERENCE_DIAMETER: f64 = 2.0e-3;

/// Which characteristic stress of a particle is compared with its strength.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Criterion {
    /// Octahedral shear stress q = (1/3) sqrt((s1-s2)^2 + (s2-s3)^2 + (s3-s1)^2) (paper eq. 3).
    Q,
    /// Mean stress p = (s1 + s2 + s3) / 3.
    P,
    /// Major principal stress s1.
    Sigma1,
    /// Largest normal contact force over the diameter squared, Fmax / d^2.
    Fmax,
}

impl Criterion {
    /// Every criterion, in the paper's order.
    pub const ALL: [Criterion; 4] = [
        Criterion::Q,
        Criterion::P,
        Criterion::Sigma1,
        Criterion::Fmax,
    ];

    /// The configuration name: `"q"`, `"p"`, `"sigma1"` or `"fmax"` (as serde writes it).
    pub fn name(&self) -> &'static str {
        match self {
            Criterion::Q => "q",
            Criterion::P => "p",
            Criterion::Sigma1 => "sigma1",
            Criterion::Fmax => "fmax",
        }
    }

    /// Characteristic stress of a particle, Pa.
    ///
    /// - `principal`: principal stresses `[s1, s2, s3]`, Pa, compression positive (any order
    ///   for q and p; s1 must be the largest for [`Criterion::Sigma1`]);
    /// - `fmax`: largest normal contact force, N (used by [`Criterion::Fmax`] only);
    /// - `diameter`: particle diameter d, m (used by [`Criterion::Fmax`] only).
    ///
    /// q = (1/3) sqrt((s1-s2)^2 + (s2-s3)^2 + (s3-s1)^2); p = (s1+s2+s3)/3; sigma1 = s1;
    /// F = Fmax / d^2.
    pub fn characteristic_stress(&self, principal: &[f64; 3], fmax: f64, diameter: f64) -> f64 {
        let [s1, s2, s3] = *principal;
        match self {
            Criterion::Q => {
                (1.0 / 3.0) * ((s1 - s2).powi(2) + (s2 - s3).powi(2) + (s3 - s1).powi(2)).sqrt()
            }
            Criterion::P => (s1 + s2 + s3) / 3.0,
            Criterion::Sigma1 => s1,
            Criterion::Fmax => fmax / (diameter * diameter),
        }
    }

    /// Ratio of the characteristic stress to F/d^2 for a sphere under a diametric pair of forces
    /// F (paper eq. 5), dimensionless.
    ///
    /// Derived, not tabulated: [`Self::characteristic_stress`] is applied to the exact stress
    /// state of a sphere of diameter d = 1 m squeezed by F = 1 N: by eq. 4 the only non-zero
    /// principal stress is sigma1 = F d / V = (6/pi) F / d^2 along the load axis, and
    /// Fmax = F. This gives q: (sqrt(2)/3)(6/pi) = 0.900, p: 2/pi = 0.637, sigma1: 6/pi = 1.910,
    /// Fmax: 1.
    pub fn diametric_factor(&self) -> f64 {
        let (f, d) = (1.0, 1.0);
        let volume = std::f64::consts::PI * d * d * d / 6.0;
        let sigma1 = f * d / volume;
        self.characteristic_stress(&[sigma1, 0.0, 0.0], f, d) / (f / (d * d))
    }

    /// Strength against this criterion of a grain whose diametric-crushing strength (F/d^2) is
    /// `fmax_strength`, Pa: `diametric_factor() * fmax_strength`. With
    /// [`EXPERIMENTAL_STRENGTH_2MM`] (41.7 MPa): q 37.5, p 26.5, sigma1 79.6, Fmax 41.7 MPa.
    pub fn reference_strength(&self, fmax_strength: f64) -> f64 {
        self.diametric_factor() * fmax_strength
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Criterion {
    type Err = String;

    /// Parses `"q"`, `"p"`, `"sigma1"` or `"fmax"` (case-insensitive, surrounding blanks ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase();
        Criterion::ALL
            .iter()
            .copied()
            .find(|c| c.name() == t)
            .ok_or_else(|| {
                format!("unknown breakage criterion {s:?}: expected one of q, p, sigma1, fmax")
            })
    }
}
