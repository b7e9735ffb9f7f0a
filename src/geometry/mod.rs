//! Rays, orthonormal frames, bounding boxes and transforms.

mod aabb;
mod frame;
mod transform;

pub use aabb::Aabb;
pub use frame::{Frame, coordinate_system};
pub use glam::{Mat3, Mat4, UVec2, Vec2, Vec3, Vec3A, Vec4};
pub use transform::{
    MIN_INDEPENDENCE, Transform, TransformError, independence, length_any, normalize_any,
};

/// A ray `o + t d`, at time `time` (seconds) inside the shutter interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub time: f32,
}

impl Ray {
    /// Origin and direction finite (a ray from overflowed camera or transform arithmetic is not:
    /// traversal reports no hit for it, and the integrator drops its sample as non-finite).
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.o.is_finite() && self.d.is_finite()
    }
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Self { o, d, time: 0.0 }
    }
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + t * self.d
    }
}

/// Scale-relative offset for spawning rays from spheres and disks, whose intersection routines
/// have no error analysis: `(1 + max|p|) · RAY_EPSILON` ([`surface_epsilon`]).
pub const RAY_EPSILON: f32 = 89.0 * f32::EPSILON * 0.5;

/// `γ_n = n u / (1 − n u)` with `u = 2⁻²⁴`: the relative error bound of `n` successive f32
/// operations (Higham; pbrt-v4 §6.8.1).
#[inline]
pub const fn gamma(n: i32) -> f32 {
    let nu = n as f32 * (f32::EPSILON * 0.5);
    nu / (1.0 - nu)
}

/// The generic spawn offset at `p`: what spheres and disks report as [`Intersection::offset`].
///
/// [`Intersection::offset`]: crate::accel::Intersection::offset
#[inline]
pub fn surface_epsilon(p: Vec3) -> f32 {
    (1.0 + p.abs().max_element()) * RAY_EPSILON
}

/// Start point for a ray leaving a surface at `p` with geometric normal `ng` towards `d`:
/// moved by `offset` along ±ng, where `offset` bounds the distance of the computed `p` from the
/// true surface along `ng`, plus the rounding of this addition (the hit's
/// [`Intersection::offset`]), so the origin is strictly on `d`'s side and the ray cannot re-hit
/// the surface.
///
/// The offset must be as small as it can safely be, not merely "small": near a convex edge with
/// interior angle α, a point at distance `s < offset · cot α` from the edge, pushed into the
/// solid, lands beyond the plane of the other face; the ray then hits that face from outside
/// (a dielectric counts a second entry and keeps an uncancelled 1/η²) or leaves through it
/// unrefracted. With the floating-point error bounds of triangles (pbrt-v4 §6.8.6) that band is
/// a few ulps of `p` wide; with a scale-relative ε of 10⁻⁵ it was a visible loss along the edges
/// of glass prisms in a white furnace.
///
/// [`Intersection::offset`]: crate::accel::Intersection::offset
#[inline]
pub fn offset_ray_origin(p: Vec3, ng: Vec3, d: Vec3, offset: f32) -> Vec3 {
    let off = ng * offset;
    if d.dot(ng) >= 0.0 { p + off } else { p - off }
}

#[inline]
pub fn reflect(wi: Vec3, n: Vec3) -> Vec3 {
    2.0 * wi.dot(n) * n - wi
}

/// The cone of unit `normals` around their mean, widened against rounding; the whole sphere
/// when they do not fit in one. `(Vec3::Z, −1)` for no normals.
pub fn normal_cone(normals: impl Iterator<Item = Vec3> + Clone) -> (Vec3, f32) {
    let w = normals
        .clone()
        .fold(Vec3::ZERO, |s, n| s + n)
        .normalize_or_zero();
    if w == Vec3::ZERO {
        return (Vec3::Z, -1.0);
    }
    let cos = normals.fold(1.0f32, |c, n| c.min(w.dot(n))) - 1e-4;
    if cos <= -1.0 {
        (Vec3::Z, -1.0)
    } else {
        (w, cos)
    }
}
