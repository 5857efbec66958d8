//! Rigid walls: infinite planes (platens) and the inner surface of a vertical cylinder.
//!
//! Convention for sphere–wall contacts: the wall is of the grain material and infinitely
//! large and heavy, so R* = R and m* = m of the sphere in the Hertz–Mindlin law, and E*, G*
//! are those of two grains. The overlap is delta = r - (distance from the centre to the
//! wall surface); the contact point is on the line through the centre normal to the wall,
//! at distance r - delta/2 from the centre (the middle of the overlap).

use crate::math::{self, Vec3};
use serde::{Deserialize, Serialize};

/// The shape of a wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    /// A plane through `point` whose unit `normal` points into the granular domain.
    Plane {
        /// A point of the plane, m.
        point: Vec3,
        /// Unit normal towards the particles.
        normal: Vec3,
    },
    /// The inside of a cylinder with vertical (z) axis through (`center_x`, `center_y`).
    CylinderInside {
        /// Axis position x, m.
        center_x: f64,
        /// Axis position y, m.
        center_y: f64,
        /// Radius, m.
        radius: f64,
    },
}

/// A wall: its shape, friction, motion and the load the particles put on it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Geometry.
    pub shape: WallShape,
    /// Coulomb friction coefficient between a grain and this wall. 0 = frictionless.
    pub friction: f64,
    /// Translational velocity of the wall, m/s (planes only; applied each step).
    pub velocity: Vec3,
    /// Total force exerted by the particles on the wall in the last step, N.
    pub force: Vec3,
    /// Moment of that force about the wall's reference point (plane: `point`; cylinder: the
    /// axis point at z = 0), N m.
    pub moment: Vec3,
    /// Number of particles touching the wall in the last step.
    pub n_contacts: usize,
    /// Sum over its contacts of the normal contact stiffness dFn/ddelta = 2 E* sqrt(R delta)
    /// in the last step, N/m (read by servo controllers).
    pub stiffness: f64,
}

/// One sphere–wall contact, as computed by [`Wall::contact`].
#[derive(Clone, Copy, Debug)]
pub struct WallContact {
    /// Unit normal from the wall towards the sphere centre.
    pub normal: Vec3,
    /// Overlap, m (> 0).
    pub overlap: f64,
    /// Velocity of the wall surface at the contact point, m/s.
    pub wall_velocity: Vec3,
}

impl Wall {
    /// A frictionless, fixed wall of the given shape.
    pub fn new(shape: WallShape) -> Self {
        Self {
            shape,
            friction: 0.0,
            velocity: [0.0; 3],
            force: [0.0; 3],
            moment: [0.0; 3],
            n_contacts: 0,
            stiffness: 0.0,
        }
    }

    /// A plane through `point` with normal `normal` (normalised here) towards the particles.
    pub fn plane(point: Vec3, normal: Vec3) -> Self {
        let n = math::scale(normal, 1.0 / math::norm(normal));
        Self::new(WallShape::Plane { point, normal: n })
    }

    /// The inside of a vertical cylinder.
    pub fn cylinder(center_x: f64, center_y: f64, radius: f64) -> Self {
        Self::new(WallShape::CylinderInside {
            center_x,
            center_y,
            radius,
        })
    }

    /// Builder: sets the friction coefficient.
    pub fn with_friction(mut self, mu: f64) -> Self {
        self.friction = mu;
        self
    }

    /// Reference point for the moment, m.
    pub fn reference_point(&self) -> Vec3 {
        match self.shape {
            WallShape::Plane { point, .. } => point,
            WallShape::CylinderInside {
                center_x, center_y, ..
            } => [center_x, center_y, 0.0],
        }
    }

    /// Signed distance from `x` to the wall surface, positive on the particle side, m.
    #[inline(always)]
    pub fn distance(&self, x: Vec3) -> f64 {
        match self.shape {
            WallShape::Plane { point, normal } => math::dot(math::sub(x, point), normal),
            WallShape::CylinderInside {
                center_x,
                center_y,
                radius,
            } => {
                let dx = x[0] - center_x;
                let dy = x[1] - center_y;
                radius - (dx * dx + dy * dy).sqrt()
            }
        }
    }

    /// The contact of a sphere (centre `x`, radius `r`) with this wall, if they overlap.
    #[inline(always)]
    pub fn contact(&self, x: Vec3, r: f64) -> Option<WallContact> {
        match self.shape {
            WallShape::Plane { point, normal } => {
                let d = math::dot(math::sub(x, point), normal);
                if d < r {
                    Some(WallContact {
                        normal,
                        overlap: r - d,
                        wall_velocity: self.velocity,
                    })
                } else {
                    None
                }
            }
            WallShape::CylinderInside {
                center_x,
                center_y,
                radius,
            } => {
                let dx = x[0] - center_x;
                let dy = x[1] - center_y;
                let rho2 = dx * dx + dy * dy;
                let lim = radius - r;
                if lim > 0.0 && rho2 <= lim * lim {
                    return None;
                }
                let rho = rho2.sqrt();
                let normal = if rho > 0.0 {
                    [-dx / rho, -dy / rho, 0.0]
                } else {
                    [1.0, 0.0, 0.0]
                };
                Some(WallContact {
                    normal,
                    overlap: r - (radius - rho),
                    wall_velocity: [0.0; 3],
                })
            }
        }
    }

    /// False only when a sphere (centre `x`, radius `r`, m) is certainly farther than `margin`
    /// (m) from touching the wall: the signed distance of the centre to the surface is at least
    /// r + margin. A sphere that may not touch now cannot touch after it and the wall have moved
    /// by less than `margin` together. Non-finite centres may touch (their contact is then
    /// decided by [`Wall::contact`]).
    #[inline]
    pub fn may_touch(&self, x: Vec3, r: f64, margin: f64) -> bool {
        match self.shape {
            WallShape::Plane { point, normal } => {
                let d = math::dot(math::sub(x, point), normal);
                d < r + margin || d.is_nan()
            }
            WallShape::CylinderInside {
                center_x,
                center_y,
                radius,
            } => {
                let dx = x[0] - center_x;
                let dy = x[1] - center_y;
                let lim = radius - r - margin;
                !(lim > 0.0 && dx * dx + dy * dy <= lim * lim)
            }
        }
    }

    /// An upper bound on how far any point of the wall surface has moved since the wall had
    /// shape `reference`, measured along the surface normal, m: for a plane of unchanged normal
    /// |(point - point_ref) · n|, for a cylinder |centre - centre_ref| + |R - R_ref|; infinite
    /// when the plane turned or the kind of wall changed.
    pub fn shift_from(&self, reference: &WallShape) -> f64 {
        match (self.shape, *reference) {
            (
                WallShape::Plane { point, normal },
                WallShape::Plane {
                    point: p0,
                    normal: n0,
                },
            ) if normal == n0 => math::dot(math::sub(point, p0), normal).abs(),
            (
                WallShape::CylinderInside {
                    center_x,
                    center_y,
                    radius,
                },
                WallShape::CylinderInside {
                    center_x: cx0,
                    center_y: cy0,
                    radius: r0,
                },
            ) => (center_x - cx0).hypot(center_y - cy0) + (radius - r0).abs(),
            _ => f64::INFINITY,
        }
    }

    /// Moves the wall by `velocity * dt` (planes; a cylinder does not move).
    pub fn advance(&mut self, dt: f64) {
        if let WallShape::Plane { point, .. } = &mut self.shape {
            *point = math::axpy(*point, dt, self.velocity);
        }
    }

    /// Position of a plane along its normal, `point · normal`, m (cylinders: the radius).
    pub fn offset(&self) -> f64 {
        match self.shape {
            WallShape::Plane { point, normal } => math::dot(point, normal),
            WallShape::CylinderInside { radius, .. } => radius,
        }
    }
}
