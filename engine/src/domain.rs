//! Periodic boundaries and the image transforms of pairs across them.
//!
//! A pair that interacts across a periodic boundary is evaluated with the
//! second particle replaced by its image: `x_j' = R x_j + t`, with `R` a
//! rotation about z (angular periodicity) or the identity (translation).
//! Velocities and spins are rotated by `R`; the forces found for the second
//! particle are rotated back by `R^-1`.

use glam::DVec3;
use std::f64::consts::PI;

/// A rigid transform `x -> R_z(angle) x + shift`, stored with its cosine and sine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// cos of the rotation angle about z.
    pub cos: f64,
    /// sin of the rotation angle about z.
    pub sin: f64,
    /// Translation after the rotation, m.
    pub shift: DVec3,
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        cos: 1.0,
        sin: 0.0,
        shift: DVec3::ZERO,
    };

    /// A rotation about the z axis by `angle` (rad).
    pub fn rotation(angle: f64) -> Transform {
        let (sin, cos) = if angle == 0.0 {
            (0.0, 1.0)
        } else {
            angle.sin_cos()
        };
        Transform {
            cos,
            sin,
            shift: DVec3::ZERO,
        }
    }

    /// A translation.
    pub fn translation(shift: DVec3) -> Transform {
        Transform {
            shift,
            ..Transform::IDENTITY
        }
    }

    /// Rotate a vector (no translation).
    #[inline(always)]
    pub fn rotate(&self, v: DVec3) -> DVec3 {
        DVec3::new(
            self.cos * v.x - self.sin * v.y,
            self.sin * v.x + self.cos * v.y,
            v.z,
        )
    }

    /// Rotate a vector by the inverse rotation.
    #[inline(always)]
    pub fn rotate_back(&self, v: DVec3) -> DVec3 {
        DVec3::new(
            self.cos * v.x + self.sin * v.y,
            -self.sin * v.x + self.cos * v.y,
            v.z,
        )
    }

    /// Apply to a point.
    #[inline(always)]
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.rotate(p) + self.shift
    }

    /// Whether this transform rotates.
    #[inline(always)]
    pub fn rotates(&self) -> bool {
        self.sin != 0.0 || self.cos != 1.0
    }
}

/// The periodicity of the simulated domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Boundary {
    /// No periodicity.
    Open,
    /// Periodic in x over `[0, lx)` and in y over `[0, ly)` (m).
    PeriodicXY {
        /// Period in x, m.
        lx: f64,
        /// Period in y, m.
        ly: f64,
    },
    /// Angular periodicity about the z axis: the sector `0 <= psi < 2 pi / n`.
    /// `n = 1` is the full cell (no boundary).
    Sector {
        /// Number of sectors in the full circle.
        n: u32,
    },
}

impl Boundary {
    /// The sector angle in rad (`2 pi` unless a sector).
    pub fn sector_angle(&self) -> f64 {
        match self {
            Boundary::Sector { n } => 2.0 * PI / f64::from(*n),
            _ => 2.0 * PI,
        }
    }

    /// The image transforms: index 0 is the identity, the others map a particle
    /// to one of its periodic images.
    pub fn images(&self) -> Vec<Transform> {
        match *self {
            Boundary::Open | Boundary::Sector { n: 1 } => vec![Transform::IDENTITY],
            Boundary::PeriodicXY { lx, ly } => {
                let mut v = vec![Transform::IDENTITY];
                for sy in -1..=1 {
                    for sx in -1..=1 {
                        if sx != 0 || sy != 0 {
                            v.push(Transform::translation(DVec3::new(
                                f64::from(sx) * lx,
                                f64::from(sy) * ly,
                                0.0,
                            )));
                        }
                    }
                }
                v
            }
            Boundary::Sector { .. } => {
                let a = self.sector_angle();
                vec![
                    Transform::IDENTITY,
                    Transform::rotation(a),
                    Transform::rotation(-a),
                ]
            }
        }
    }

    /// The image index that brings a point back into the primary domain, or 0
    /// when it is already inside. For a sector, a point is inside when
    /// `0 <= psi < angle` (psi from atan2, in `[0, 2 pi)`).
    pub fn wrap_image(&self, p: DVec3) -> usize {
        match *self {
            Boundary::Open | Boundary::Sector { n: 1 } => 0,
            Boundary::PeriodicXY { lx, ly } => {
                let sx = if p.x < 0.0 {
                    1
                } else if p.x >= lx {
                    -1
                } else {
                    0
                };
                let sy = if p.y < 0.0 {
                    1
                } else if p.y >= ly {
                    -1
                } else {
                    0
                };
                if sx == 0 && sy == 0 {
                    0
                } else {
                    // Same ordering as in `images`.
                    let idx = (sy + 1) * 3 + (sx + 1);
                    (if idx > 4 { idx } else { idx + 1 }) as usize
                }
            }
            Boundary::Sector { .. } => {
                let a = self.sector_angle();
                let psi = angle_of(p);
                if psi < a {
                    0
                } else if psi >= 2.0 * PI - 0.5 * (2.0 * PI - a) {
                    // Just below psi = 0 (it went backwards): rotate forward.
                    1
                } else {
                    2
                }
            }
        }
    }

    /// Image offset of an image index: (k, 0) for a rotation by k sector
    /// angles, (sx, sy) for a translation by (sx lx, sy ly).
    fn offset(&self, img: u8) -> (i32, i32) {
        match *self {
            Boundary::Open | Boundary::Sector { n: 1 } => (0, 0),
            Boundary::Sector { .. } => match img {
                1 => (1, 0),
                2 => (-1, 0),
                _ => (0, 0),
            },
            Boundary::PeriodicXY { .. } => {
                if img == 0 {
                    return (0, 0);
                }
                let idx = if img > 4 { img as i32 } else { img as i32 - 1 };
                (idx % 3 - 1, idx / 3 - 1)
            }
        }
    }

    fn index(&self, off: (i32, i32)) -> Option<u8> {
        match *self {
            Boundary::Open | Boundary::Sector { n: 1 } => (off == (0, 0)).then_some(0),
            Boundary::Sector { .. } => match off {
                (0, 0) => Some(0),
                (1, 0) => Some(1),
                (-1, 0) => Some(2),
                _ => None,
            },
            Boundary::PeriodicXY { .. } => {
                if off == (0, 0) {
                    return Some(0);
                }
                if off.0.abs() > 1 || off.1.abs() > 1 {
                    return None;
                }
                let idx = (off.1 + 1) * 3 + (off.0 + 1);
                Some(if idx > 4 { idx as u8 } else { idx as u8 + 1 })
            }
        }
    }

    /// The image index of a pair after its particles were wrapped: a pair
    /// interacting through image `img` continues through
    /// `img + wrap_i - wrap_j` (as offsets); `None` if that is not a nearest
    /// image.
    pub fn compose(&self, img: u8, wrap_i: u8, wrap_j: u8) -> Option<u8> {
        let (a, b, c) = (self.offset(img), self.offset(wrap_i), self.offset(wrap_j));
        self.index((a.0 + b.0 - c.0, a.1 + b.1 - c.1))
    }

    /// Whether a point of the primary domain could need images beyond the
    /// nearest ones for interaction range `range` (the domain is narrower
    /// than the range there).
    pub fn too_narrow_at(&self, p: DVec3, range: f64) -> bool {
        match *self {
            Boundary::Open | Boundary::Sector { n: 1 } => false,
            Boundary::PeriodicXY { lx, ly } => lx < range || ly < range,
            Boundary::Sector { .. } => {
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                // Chord of one sector at this radius.
                2.0 * rho * (0.5 * self.sector_angle()).sin() < range
            }
        }
    }

    /// The images of a point that may lie within `cut` of the primary domain,
    /// as image indices (identity excluded).
    pub fn ghost_images(&self, p: DVec3, cut: f64, out: &mut Vec<u8>) {
        out.clear();
        match *self {
            Boundary::Open | Boundary::Sector { n: 1 } => {}
            Boundary::PeriodicXY { lx, ly } => {
                let sxs: &[i32] = if p.x < cut {
                    &[0, 1]
                } else if p.x > lx - cut {
                    &[0, -1]
                } else {
                    &[0]
                };
                let sys: &[i32] = if p.y < cut {
                    &[0, 1]
                } else if p.y > ly - cut {
                    &[0, -1]
                } else {
                    &[0]
                };
                for &sy in sys {
                    for &sx in sxs {
                        if sx != 0 || sy != 0 {
                            let idx = (sy + 1) * 3 + (sx + 1);
                            out.push(if idx > 4 { idx as u8 } else { idx as u8 + 1 });
                        }
                    }
                }
            }
            Boundary::Sector { .. } => {
                let a = self.sector_angle();
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                let psi = angle_of(p);
                // Distance to the face psi = 0 and to the face psi = a (half planes).
                let d0 = half_plane_distance(rho, psi);
                let d1 = half_plane_distance(rho, a - psi);
                if d0 < cut {
                    out.push(1);
                }
                if d1 < cut {
                    out.push(2);
                }
            }
        }
    }
}

/// Angle of a point about z in `[0, 2 pi)`.
#[inline]
pub fn angle_of(p: DVec3) -> f64 {
    let a = p.y.atan2(p.x);
    if a < 0.0 {
        a + 2.0 * PI
    } else {
        a
    }
}

fn half_plane_distance(rho: f64, dpsi: f64) -> f64 {
    if dpsi.cos() >= 0.0 {
        rho * dpsi.sin().abs()
    } else {
        rho
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodic_wrap_image_brings_point_inside() {
        let b = Boundary::PeriodicXY { lx: 1.0, ly: 2.0 };
        let images = b.images();
        for p in [
            DVec3::new(-0.1, 0.5, 0.0),
            DVec3::new(1.1, 2.1, 0.3),
            DVec3::new(0.5, -0.2, 0.0),
            DVec3::new(-0.1, -0.1, 0.0),
        ] {
            let q = images[b.wrap_image(p)].apply(p);
            assert!(q.x >= 0.0 && q.x < 1.0 && q.y >= 0.0 && q.y < 2.0, "{q}");
        }
    }

    #[test]
    fn sector_wrap_image_brings_point_inside() {
        let b = Boundary::Sector { n: 12 };
        let images = b.images();
        let a = b.sector_angle();
        for psi in [-0.1, a + 0.05, 0.2] {
            let p = DVec3::new(psi.cos(), psi.sin(), 0.0) * 0.05;
            let q = images[b.wrap_image(p)].apply(p);
            let s = angle_of(q);
            assert!(s < a, "{psi} -> {s}");
        }
    }

    #[test]
    fn image_composition_follows_the_wraps() {
        let b = Boundary::PeriodicXY { lx: 1.0, ly: 1.0 };
        let images = b.images();
        // j seen through image +x; then j wraps by -x: the pair becomes direct.
        let img = b.index((1, 0)).unwrap();
        let wrap_j = b.index((-1, 0)).unwrap();
        assert_eq!(b.compose(img, 0, wrap_j), b.index((2, 0)));
        assert_eq!(b.compose(img, 0, b.index((1, 0)).unwrap()), Some(0));
        for k in 0..9u8 {
            assert_eq!(b.index(b.offset(k)), Some(k));
            let _ = images[k as usize];
        }
        let s = Boundary::Sector { n: 12 };
        assert_eq!(s.compose(1, 1, 0), None);
        assert_eq!(s.compose(1, 0, 1), Some(0));
        assert_eq!(s.compose(0, 2, 0), Some(2));
    }

    #[test]
    fn rotation_round_trip() {
        let t = Transform::rotation(0.3);
        let v = DVec3::new(0.1, -0.4, 2.0);
        assert!((t.rotate_back(t.rotate(v)) - v).length() < 1e-15);
    }
}
