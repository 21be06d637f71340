//! Small 3-vector type used by the whole engine, and axis-aligned boxes.
//!
//! Owns `Vec3` and its arithmetic, and `Aabb`. All quantities are SI (see `units` in the crate docs);
//! the type itself carries no unit, the field names that hold it do.

use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A Cartesian 3-vector of `f64`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

impl Vec3 {
    /// The zero vector.
    pub const ZERO: Vec3 = Vec3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// Builds a vector from its components.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3 { x, y, z }
    }
    /// Dot product.
    #[inline]
    pub fn dot(self, o: Vec3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product.
    #[inline]
    pub fn cross(self, o: Vec3) -> Vec3 {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    /// Squared Euclidean norm.
    #[inline]
    pub fn norm_sq(self) -> f64 {
        self.dot(self)
    }
    /// Euclidean norm.
    #[inline]
    pub fn norm(self) -> f64 {
        self.norm_sq().sqrt()
    }
    /// True when every component is finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
    /// The component of `self` perpendicular to the unit vector `n`.
    #[inline]
    pub fn reject_from_unit(self, n: Vec3) -> Vec3 {
        self - n * self.dot(n)
    }
    /// Components as an array.
    #[inline]
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
    /// Builds a vector from an array.
    #[inline]
    pub fn from_array(a: [f64; 3]) -> Self {
        Vec3::new(a[0], a[1], a[2])
    }
    /// Component by axis index (0 = x, 1 = y, 2 = z).
    #[inline]
    pub fn axis(self, k: usize) -> f64 {
        match k {
            0 => self.x,
            1 => self.y,
            _ => self.z,
        }
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    #[inline]
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    #[inline]
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    #[inline]
    fn neg(self) -> Vec3 {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}
impl Mul<f64> for Vec3 {
    type Output = Vec3;
    #[inline]
    fn mul(self, s: f64) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}
impl Div<f64> for Vec3 {
    type Output = Vec3;
    #[inline]
    fn div(self, s: f64) -> Vec3 {
        Vec3::new(self.x / s, self.y / s, self.z / s)
    }
}
impl AddAssign for Vec3 {
    #[inline]
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}
impl SubAssign for Vec3 {
    #[inline]
    fn sub_assign(&mut self, o: Vec3) {
        *self = *self - o;
    }
}
impl MulAssign<f64> for Vec3 {
    #[inline]
    fn mul_assign(&mut self, s: f64) {
        *self = *self * s;
    }
}

/// An axis-aligned box, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Lower corner.
    pub min_m: Vec3,
    /// Upper corner.
    pub max_m: Vec3,
}

impl Aabb {
    /// Volume, m³.
    pub fn volume_m3(&self) -> f64 {
        let d = self.max_m - self.min_m;
        d.x * d.y * d.z
    }

    /// True when `p` is inside or on the boundary. Without branches (`&`): scans
    /// over every bubble call it.
    pub fn contains(&self, p: Vec3) -> bool {
        let (lo, hi) = (self.min_m, self.max_m);
        (lo.x <= p.x) & (p.x <= hi.x) & (lo.y <= p.y) & (p.y <= hi.y) & (lo.z <= p.z) & (p.z <= hi.z)
    }

    /// Volume shared with `other`, m³.
    pub fn overlap_volume_m3(&self, other: &Aabb) -> f64 {
        let side = |k: usize| {
            (self.max_m.axis(k).min(other.max_m.axis(k)) - self.min_m.axis(k).max(other.min_m.axis(k)))
                .max(0.0)
        };
        side(0) * side(1) * side(2)
    }

    /// The point of the box (boundary or inside) nearest to `p`.
    pub fn closest_point(&self, p: Vec3) -> Vec3 {
        let c = |k: usize| p.axis(k).clamp(self.min_m.axis(k), self.max_m.axis(k));
        Vec3::new(c(0), c(1), c(2))
    }

    /// Distance from `p` to the box, m (0 inside).
    pub fn distance_m(&self, p: Vec3) -> f64 {
        (p - self.closest_point(p)).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_follows_right_hand_rule() {
        let z = Vec3::new(1.0, 0.0, 0.0).cross(Vec3::new(0.0, 1.0, 0.0));
        assert_eq!(z, Vec3::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn reject_removes_normal_component() {
        let n = Vec3::new(0.0, 0.0, 1.0);
        assert_eq!(
            Vec3::new(1.0, 2.0, 3.0).reject_from_unit(n),
            Vec3::new(1.0, 2.0, 0.0)
        );
    }
}
