use glam::{Mat3, Mat4, Vec3};

/// An affine transform with its inverse, and the normal matrix (inverse transpose).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub m: Mat4,
    pub inv: Mat4,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Self = Self {
        m: Mat4::IDENTITY,
        inv: Mat4::IDENTITY,
    };

    /// `None` if the matrix is singular or not finite.
    pub fn new(m: Mat4) -> Option<Self> {
        let det = m.determinant();
        if !det.is_finite() || det.abs() < 1e-20 || !m.is_finite() {
            return None;
        }
        Some(Self {
            m,
            inv: m.inverse(),
        })
    }
    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.m.transform_point3(p)
    }
    #[inline]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        self.m.transform_vector3(v)
    }
    /// Transform a normal with the inverse transpose (not normalised).
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        Mat3::from_mat4(self.inv).transpose() * n
    }
    /// `self · o` (apply `o` first).
    pub fn then_apply_after(&self, o: &Transform) -> Transform {
        Transform {
            m: self.m * o.m,
            inv: o.inv * self.inv,
        }
    }
    /// A box containing `b` transformed (the box of its eight transformed corners).
    pub fn bounds(&self, b: &crate::geometry::Aabb) -> crate::geometry::Aabb {
        if b.is_empty() {
            return *b;
        }
        (0..8).fold(crate::geometry::Aabb::EMPTY, |acc, i| {
            let c = Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            acc.grow(self.point(c))
        })
    }
    pub fn is_identity(&self) -> bool {
        self.m == Mat4::IDENTITY
    }
    /// Mitsuba's `look_at(origin, target, up)`: camera-local +x = left = normalize(up × d),
    /// +y = d × left, +z = d = normalize(target − origin) (docs/conventions.md §9.2). `None` when degenerate.
    pub fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Option<Transform> {
        let d = (target - origin).normalize_or_zero();
        let left = up.normalize_or_zero().cross(d);
        if d == Vec3::ZERO || left.length() < 1e-6 {
            return None;
        }
        let left = left.normalize();
        let new_up = d.cross(left);
        let m = Mat4::from_cols(
            left.extend(0.0),
            new_up.extend(0.0),
            d.extend(0.0),
            origin.extend(1.0),
        );
        Transform::new(m)
    }
}
