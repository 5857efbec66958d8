//! Material constants of the grains (one material per scene) and the derived effective
//! moduli of Hertz–Mindlin contact mechanics.

use crate::error::InvalidValue;
use serde::{Deserialize, Serialize};

/// Elastic and frictional properties of the grains.
///
/// Defaults are those of the silica sand of the oedometer study (G = 28 GPa, nu = 0.25,
/// rho = 2650 kg/m3, grain friction 0.5, no viscous damping).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Shear modulus G of the grain material, Pa. Default 28e9.
    pub shear_modulus: f64,
    /// Poisson's ratio nu, dimensionless, in (-1, 0.5). Default 0.25.
    pub poisson_ratio: f64,
    /// Solid density rho, kg/m3. Default 2650.
    pub density: f64,
    /// Coulomb friction coefficient between grains, dimensionless, >= 0. Default 0.5.
    pub friction: f64,
    /// Normal coefficient of restitution of grain–grain and grain–wall impacts, in (0, 1].
    /// `None` (or 1) turns viscous contact damping off. Default `None`.
    pub restitution: Option<f64>,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            shear_modulus: 28.0e9,
            poisson_ratio: 0.25,
            density: 2650.0,
            friction: 0.5,
            restitution: None,
        }
    }
}

impl Material {
    /// Young's modulus E = 2 G (1 + nu), Pa.
    pub fn young_modulus(&self) -> f64 {
        2.0 * self.shear_modulus * (1.0 + self.poisson_ratio)
    }

    /// Effective Young's modulus of two grains of this material,
    /// E* = E / (2 (1 - nu^2)), Pa. The same value is used for a grain on a wall
    /// (the walls are taken to be of the grain material).
    pub fn effective_young(&self) -> f64 {
        let nu = self.poisson_ratio;
        self.young_modulus() / (2.0 * (1.0 - nu * nu))
    }

    /// Effective shear modulus G* = G / (2 (2 - nu)), Pa.
    pub fn effective_shear(&self) -> f64 {
        self.shear_modulus / (2.0 * (2.0 - self.poisson_ratio))
    }

    /// Rayleigh critical time step of a sphere of radius `r` (m):
    /// dt_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766), s.
    pub fn rayleigh_time_step(&self, r: f64) -> f64 {
        std::f64::consts::PI * r * (self.density / self.shear_modulus).sqrt()
            / (0.1631 * self.poisson_ratio + 0.8766)
    }

    /// Checks the ranges of every field; the error names the field (without a section: the
    /// caller adds `material.`), its value and what is allowed.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if !(self.shear_modulus > 0.0 && self.shear_modulus.is_finite()) {
            return Err(InvalidValue::new(
                "shear_modulus",
                self.shear_modulus,
                "must be a finite positive number (Pa)",
            ));
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(InvalidValue::new(
                "poisson_ratio",
                self.poisson_ratio,
                "must lie in (-1, 0.5)",
            ));
        }
        if !(self.density > 0.0 && self.density.is_finite()) {
            return Err(InvalidValue::new(
                "density",
                self.density,
                "must be a finite positive number (kg/m3)",
            ));
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            return Err(InvalidValue::new(
                "friction",
                self.friction,
                "must be a finite number >= 0",
            ));
        }
        if let Some(e) = self.restitution {
            if !(e > 0.0 && e <= 1.0) {
                return Err(InvalidValue::new(
                    "restitution",
                    e,
                    "must lie in (0, 1] (omit it for no viscous damping)",
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rayleigh_step_of_the_oedometer_grain() {
        // physics.md: 1.05e-6 s for R = 1 mm.
        let dt = Material::default().rayleigh_time_step(1e-3);
        assert!((dt - 1.0535e-6).abs() < 1e-9, "{dt}");
    }
}
