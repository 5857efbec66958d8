//! Weibull strengths with a size effect (paper eq. 6) and a reproducible per-particle stream of
//! uniform numbers.

use super::criteria::Criterion;
use crate::error::InvalidValue;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Weibull modulus of the silica sand of the paper, m = 3.3.
pub const PAPER_MODULUS: f64 = 3.3;

/// How the characteristic strength sigma0 scales with the particle diameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SizeEffect {
    /// Bulk (volume-initiated) fracture: sigma0 ~ d^(-3/m) (paper eq. 6).
    Volume,
    /// Surface-initiated fracture: sigma0 ~ d^(-2/m).
    Surface,
    /// No size effect: sigma0 constant.
    None,
}

/// A Weibull distribution of particle strengths with a size effect.
///
/// Survival probability of a particle of diameter d under characteristic stress sigma:
/// Ps = exp(-(sigma / sigma0(d))^m), with sigma0(d) = sigma0_ref (d / d_ref)^e and
/// e = -3/m ([`SizeEffect::Volume`]), -2/m ([`SizeEffect::Surface`]) or 0 ([`SizeEffect::None`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeibullStrength {
    /// Weibull modulus m, dimensionless, finite and > 0 (3.3 in the paper).
    pub modulus: f64,
    /// Characteristic (37 % survival) strength at the reference diameter, Pa, finite and > 0.
    pub sigma0_ref: f64,
    /// Reference diameter, m, finite and > 0 (2 mm in the paper).
    pub d_ref: f64,
    /// Size scaling of sigma0.
    pub size_effect: SizeEffect,
}

impl WeibullStrength {
    /// A validated distribution (see [`Self::validate`]).
    pub fn new(
        modulus: f64,
        sigma0_ref: f64,
        d_ref: f64,
        size_effect: SizeEffect,
    ) -> Result<Self, InvalidValue> {
        let w = Self {
            modulus,
            sigma0_ref,
            d_ref,
            size_effect,
        };
        w.validate()?;
        Ok(w)
    }

    /// The strengths against `criterion` of grains whose diametric strength F/d^2 at `d_ref` (m)
    /// is `fmax_strength` (Pa): sigma0_ref = `criterion.reference_strength(fmax_strength)`.
    /// With [`super::EXPERIMENTAL_STRENGTH_2MM`], [`super::REFERENCE_DIAMETER`] and
    /// [`PAPER_MODULUS`] this is the paper's setting.
    pub fn for_criterion(
        criterion: Criterion,
        fmax_strength: f64,
        d_ref: f64,
        modulus: f64,
        size_effect: SizeEffect,
    ) -> Result<Self, InvalidValue> {
        Self::new(
            modulus,
            criterion.reference_strength(fmax_strength),
            d_ref,
            size_effect,
        )
    }

    /// Checks the parameters; the error names the field (without a section: the caller adds
    /// it), its value and the allowed range.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let check = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(InvalidValue::new(name, v, "must be finite and > 0"))
            }
        };
        check("modulus", self.modulus)?;
        check("sigma0_ref", self.sigma0_ref)?;
        check("d_ref", self.d_ref)?;
        Ok(())
    }

    /// Size-effect exponent e of sigma0 ~ d^e: -3/m, -2/m or 0.
    pub fn size_exponent(&self) -> f64 {
        match self.size_effect {
            SizeEffect::Volume => -3.0 / self.modulus,
            SizeEffect::Surface => -2.0 / self.modulus,
            SizeEffect::None => 0.0,
        }
    }

    /// Characteristic strength of a particle of diameter `d` (m), Pa:
    /// sigma0(d) = sigma0_ref (d / d_ref)^e (paper eq. 6 for e = -3/m).
    pub fn sigma0(&self, d: f64) -> f64 {
        match self.size_effect {
            SizeEffect::None => self.sigma0_ref,
            _ => self.sigma0_ref * (d / self.d_ref).powf(self.size_exponent()),
        }
    }

    /// Strength of a particle of diameter `d` (m) for the uniform number `u` in (0, 1), Pa:
    /// sigma = sigma0(d) (-ln u)^(1/m), the inverse of [`Self::survival`] (Ps(sigma) = u).
    /// `u` must lie in the open interval (u = 0 gives infinity, u = 1 gives 0); use
    /// [`strength_uniform`] for a reproducible one.
    pub fn sample(&self, d: f64, u: f64) -> f64 {
        debug_assert!(
            u > 0.0 && u < 1.0,
            "Weibull sample needs u in (0,1), got {u}"
        );
        self.sigma0(d) * (-u.ln()).powf(1.0 / self.modulus)
    }

    /// Strength of particle `particle_id` of diameter `d` (m) in the run seeded by `seed`, Pa:
    /// `self.sample(d, strength_uniform(seed, particle_id))`.
    pub fn draw(&self, d: f64, seed: u64, particle_id: u64) -> f64 {
        self.sample(d, strength_uniform(seed, particle_id))
    }

    /// Survival probability of a particle of diameter `d` (m) under characteristic stress
    /// `sigma` (Pa): Ps = exp(-(sigma / sigma0(d))^m); 1 for sigma <= 0.
    pub fn survival(&self, sigma: f64, d: f64) -> f64 {
        if sigma <= 0.0 {
            return 1.0;
        }
        (-(sigma / self.sigma0(d)).powf(self.modulus)).exp()
    }
}

/// Domain tag of the strength stream in the generator key, so other streams keyed by the same
/// run seed are unrelated to it.
const STRENGTH_STREAM_TAG: [u8; 16] = *b"dembreak:weibull";

/// Uniform number in the open interval (0, 1) attached to particle `particle_id` of the run
/// seeded by `seed`.
///
/// Counter-based: a ChaCha8 generator is keyed by (seed, particle_id, a fixed tag) and its first
/// 64-bit output x gives u = (floor(x / 2^11) + 1/2) / 2^53, so 2^-54 <= u <= 1 - 2^-54.
/// The value depends only on `(seed, particle_id)`: never on scheduling, thread count, or how
/// many other particles were drawn before; distinct pairs give distinct ChaCha keys, hence
/// independent streams.
pub fn strength_uniform(seed: u64, particle_id: u64) -> f64 {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&particle_id.to_le_bytes());
    key[16..].copy_from_slice(&STRENGTH_STREAM_TAG);
    let mut rng = ChaCha8Rng::from_seed(key);
    let x = rng.next_u64();
    ((x >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}
