//! What a ray hit. The aggregate ([`crate::accel`]) finds the closest primitive and reports a
//! [`PreliminaryIntersection`] (distance, barycentrics, ids); the shape that owns the primitive
//! turns it into a [`SurfaceInteraction`] (position, normals, uv, error bound) with
//! [`crate::shape::Shape::compute_surface_interaction`] — Mitsuba's `PreliminaryIntersection` →
//! `compute_surface_interaction` split, so traversal never needs to know how shapes shade.

use crate::geometry::Vec3;
use glam::Vec2;

/// The closest hit as the aggregate found it, before any surface data is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreliminaryIntersection {
    /// Ray parameter of the hit, in units of `ray.d`.
    pub t: f32,
    /// Barycentrics `(b1, b2)` of a triangle hit (0 for spheres and disks).
    pub b1: f32,
    pub b2: f32,
    /// Index of the shape in the list the aggregate was built from.
    pub shape: u32,
    /// Primitive index within the shape (triangle index; 0 for spheres and disks).
    pub prim: u32,
    /// A triangle's vertices exactly as the intersector tested them (the aggregate keeps them
    /// in cache, so the mesh's index buffer need not be read); unused for other primitives.
    pub tri: [Vec3; 3],
}

/// A ray–surface hit with everything shading needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceInteraction {
    /// Ray parameter of the hit, in units of `ray.d`.
    pub t: f32,
    pub p: Vec3,
    /// Unit geometric normal, flip-aware.
    pub ng: Vec3,
    /// Unit shading normal (interpolated vertex normal, or `ng`), flip-aware.
    pub ns: Vec3,
    /// ∂p/∂u of the shape's parameterisation (not normalised).
    pub dpdu: Vec3,
    /// Surface coordinates (Mitsuba's `si.uv`); zero on a sphere or disk made
    /// [`crate::shape::Shape::without_uv`], whose BSDF does not read them.
    pub uv: Vec2,
    /// Index of the shape in the list the aggregate was built from.
    pub shape: u32,
    /// Triangle index within a mesh; 0 for spheres and disks.
    pub prim: u32,
    /// How far along `ng` a ray leaving the hit must start so that it cannot re-hit the surface:
    /// for triangles a bound on the floating-point error of `p` (pbrt-v4 §6.8.6, with the
    /// conservative `t > δt` test of the intersector), for spheres and disks
    /// [`crate::geometry::surface_epsilon`].
    pub offset: f32,
}

impl SurfaceInteraction {
    /// Origin of a ray leaving this hit in direction `d`
    /// ([`crate::geometry::offset_ray_origin`] with this hit's `offset`).
    #[inline]
    pub fn spawn_origin(&self, d: Vec3) -> Vec3 {
        crate::geometry::offset_ray_origin(self.p, self.ng, d, self.offset)
    }
}
