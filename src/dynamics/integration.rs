//! Integration parameters: time step, damping, body forces, neighbour skin.

use crate::error::InvalidValue;
use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Floor of the Verlet-list skin as a fraction of the largest diameter present (see
/// [`IntegrationParameters::skin_factor`]). A constant, not a setting: the skin is a pure
/// speed choice, and a new field would change the checkpoint layout. 0.01 was chosen by the
/// crushing benchmark (docs/benchmark.md, "The skin floor").
pub const SKIN_FLOOR_FRACTION: f64 = 0.01;

/// How the engine advances in time. Every field states its unit and default.
///
/// The integrator is velocity Verlet (kick–drift–force–kick), second order and symplectic:
/// with damping off and a fixed time step the total energy is conserved to O(dt^2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegrationParameters {
    /// Safety factor on the Rayleigh time step of the smallest particle present:
    /// dt = dt_safety × pi r_min sqrt(rho_s / G) / (0.1631 nu + 0.8766), where rho_s is the
    /// (possibly scaled) density. Dimensionless, in (0, 1]. Default 0.2.
    pub dt_safety: f64,
    /// A fixed time step, s, that overrides the automatic choice. Default `None` (automatic,
    /// recomputed whenever the particle set changes).
    pub dt_fixed: Option<f64>,
    /// Density (mass) scaling factor: translational and rotational inertia are multiplied by
    /// it, so the stable time step grows by its square root. Body forces (gravity) keep the
    /// true mass. For quasi-static loading only; 1 means off. Dimensionless, >= 1. Default 1.
    pub density_scale: f64,
    /// Cundall's local non-viscous damping coefficient alpha: each component of the resultant
    /// force and torque on a grain is reduced by alpha |F_i| sign(v_i). 0 turns it off.
    /// Dimensionless, in [0, 1). Default 0.
    pub local_damping: f64,
    /// Gravitational acceleration, m/s2. `None` turns gravity off. Default `None`.
    pub gravity: Option<Vec3>,
    /// Verlet-list skin as a fraction of the smallest diameter present: pairs closer than
    /// r_i + r_j + skin are listed, and the list is rebuilt when any particle has moved more
    /// than skin / 2 since the last build. The skin is
    /// max(`skin_factor` d_min, [`SKIN_FLOOR_FRACTION`] d_max): the floor matters only once
    /// the finest fragments are more than ten times finer than the largest grain (at the
    /// default 0.1), where a skin tied to them alone makes every micrometre of a large grain's
    /// motion a rebuild. The skin changes no result, only the cost (docs/physics.md,
    /// "Determinism"; docs/benchmark.md, "The skin floor"). Dimensionless, > 0. Default 0.1.
    pub skin_factor: f64,
    /// Inertia scaling of the fines: a particle of diameter d below this reference diameter
    /// d_ref is integrated with its translational and rotational inertia multiplied by
    /// (d_ref / d)^2 (on top of `density_scale`), so that its Rayleigh time step equals that
    /// of a particle of diameter d_ref; the automatic time step is then set by
    /// max(d_min, d_ref), not by the smallest fragment. Body forces (gravity) and every
    /// reported mass and energy keep the true masses. For quasi-static loading only (see
    /// docs/physics.md, "Inertia scaling of the fines"), and where grains move fast (the
    /// fragments of the paper's full-force release) only while a scaled fine hit at speed v
    /// stays on its side of the contact, (5 pi / 4 rho_eff v^2 / E*)^(2/5) < 1 with rho_eff
    /// its integration density (the impact condition there). m, finite and > 0; `None` turns it
    /// off (the integration is then exactly that without the option). Default `None`.
    pub fines_inertia_diameter: Option<f64>,
}

impl Default for IntegrationParameters {
    fn default() -> Self {
        Self {
            dt_safety: 0.2,
            dt_fixed: None,
            density_scale: 1.0,
            local_damping: 0.0,
            gravity: None,
            skin_factor: 0.1,
            fines_inertia_diameter: None,
        }
    }
}

impl IntegrationParameters {
    /// Checks the ranges of every field; the error names the field (without a section: the
    /// caller adds `numerics.`), its value and what is allowed.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if !(self.dt_safety > 0.0 && self.dt_safety <= 1.0) {
            return Err(InvalidValue::new(
                "dt_safety",
                self.dt_safety,
                "must lie in (0, 1]",
            ));
        }
        if let Some(dt) = self.dt_fixed {
            if !(dt > 0.0 && dt.is_finite()) {
                return Err(InvalidValue::new(
                    "dt_fixed",
                    dt,
                    "must be a finite positive time step (s)",
                ));
            }
        }
        if !(self.density_scale >= 1.0 && self.density_scale.is_finite()) {
            return Err(InvalidValue::new(
                "density_scale",
                self.density_scale,
                "must be a finite number >= 1",
            ));
        }
        if !(self.local_damping >= 0.0 && self.local_damping < 1.0) {
            return Err(InvalidValue::new(
                "local_damping",
                self.local_damping,
                "must lie in [0, 1)",
            ));
        }
        if let Some(g) = self.gravity {
            if !crate::math::is_finite(g) {
                return Err(InvalidValue::new(
                    "gravity",
                    format!("{g:?}"),
                    "must be finite (m/s2)",
                ));
            }
        }
        if !(self.skin_factor > 0.0 && self.skin_factor.is_finite()) {
            return Err(InvalidValue::new(
                "skin_factor",
                self.skin_factor,
                "must be a finite positive number",
            ));
        }
        if let Some(d) = self.fines_inertia_diameter {
            if !(d > 0.0 && d.is_finite()) {
                return Err(InvalidValue::new(
                    "fines_inertia_diameter",
                    d,
                    "must be a finite diameter > 0 (m), or null (off)",
                ));
            }
        }
        Ok(())
    }

    /// Radius below which the fines' inertia is scaled, m: half of
    /// [`IntegrationParameters::fines_inertia_diameter`], 0 when the option is off.
    pub fn fines_inertia_radius(&self) -> f64 {
        self.fines_inertia_diameter.map_or(0.0, |d| 0.5 * d)
    }
}

/// Inertia factor of a particle of radius `r` under fines inertia scaling with reference
/// radius `r_ref` (0 = off): (r_ref / r)^2 when r < r_ref, else exactly 1. The integration
/// mass and moment of inertia are multiplied by it (and by the density scale).
#[inline]
pub fn fines_inertia_factor(r: f64, r_ref: f64) -> f64 {
    if r < r_ref {
        let q = r_ref / r;
        q * q
    } else {
        1.0
    }
}

/// The largest fines inertia factor that keeps a fine on its side of a contact hit at
/// `v_impact` (m/s): E* / (5 pi / 4 rho s v^2), with `e_star` the contact's effective
/// modulus E* (Pa), `density` rho (kg/m3) and `density_scale` s. At that factor the fine's
/// integration density rho_eff = rho s f gives a Hertz impact whose peak overlap is one
/// radius, delta_max / r = (5 pi / 4 rho_eff v^2 / E*)^(2/5) = 1 (docs/physics.md, "Inertia
/// scaling of the fines", the impact condition). Infinite when `v_impact` is 0; never below 1
/// (a grain's own inertia is never reduced).
pub fn impact_factor_bound(e_star: f64, density: f64, density_scale: f64, v_impact: f64) -> f64 {
    let q = 1.25 * std::f64::consts::PI * density * density_scale * v_impact * v_impact;
    if q > 0.0 {
        (e_star / q).max(1.0)
    } else {
        f64::INFINITY
    }
}
