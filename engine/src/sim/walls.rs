//! Rigid geometric walls (planes, cylinders about z) and the distance to them.

use glam::DVec3;

/// A rigid geometric wall. Walls act on free particles only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Wall {
    /// A flat wall: the half space `(x - point) . normal >= 0` is the inside.
    Plane {
        /// A point on the plane, m.
        point: DVec3,
        /// Unit normal pointing into the domain.
        normal: DVec3,
    },
    /// A cylinder of radius `radius` (m) about the z axis; the domain is inside
    /// it (`inside = true`, distance `radius - rho`) or outside it.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Whether the domain is inside the cylinder.
        inside: bool,
    },
}

impl Wall {
    /// A flat wall through `point` with unit `normal` into the domain.
    pub fn plane(point: DVec3, normal: DVec3) -> Wall {
        Wall::Plane { point, normal }
    }

    /// Distance (m) of a point from the wall (positive inside the domain) and
    /// the unit normal into the domain there.
    #[inline(always)]
    pub fn distance(&self, x: DVec3) -> (f64, DVec3) {
        match *self {
            Wall::Plane { point, normal } => ((x - point).dot(normal), normal),
            Wall::Cylinder { radius, inside } => {
                let rho = (x.x * x.x + x.y * x.y).sqrt();
                let radial = if rho > 0.0 {
                    DVec3::new(x.x / rho, x.y / rho, 0.0)
                } else {
                    DVec3::X
                };
                if inside {
                    (radius - rho, -radial)
                } else {
                    (rho - radius, radial)
                }
            }
        }
    }
}
