//! Analytic disk: Mitsuba's `disk`, the unit disk at the origin in the plane z = 0 with normal +z,
//! placed by `to_world`.
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | `to_world` | transform | identity | no non-uniform scale or shear in the disk plane (Mitsuba's rule); a scale along z (even −1) is harmless |
//! | `flip_normals` | bool | false | normal −z (Mitsuba scales z by −1) |
//!
//! The normal is `normalize(to_world.normal(+z))` (inverse transpose); uv = `(r, φ/2π)`.

use super::SurfaceInteraction;
use super::{PositionSample, PreliminaryIntersection, Primitive, ShapeError, ShapeType};
use crate::geometry::{Aabb, Ray, Transform, surface_epsilon};
use crate::sampling::warp;
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    pub to_world: Transform,
    pub flip_normals: bool,
}

/// World-space frame of a disk, precomputed once by [`crate::shape::Shape::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskFrame {
    pub center: Vec3,
    /// Unit normal before `flip_normals` (what the intersection test uses).
    pub n: Vec3,
    /// Unit images of local x and y.
    pub s: Vec3,
    pub t: Vec3,
    pub radius: f32,
    /// `to_world` itself, so that sampled points are exactly Mitsuba's `to_world · (x, y, 0)`.
    pub to_world: Transform,
    pub half_extent: Vec3,
}

impl Disk {
    /// A validated disk.
    pub fn new(to_world: Transform, flip_normals: bool) -> Result<Disk, ShapeError> {
        let d = Disk {
            to_world,
            flip_normals,
        };
        d.frame()?;
        Ok(d)
    }

    pub(crate) fn frame(&self) -> Result<DiskFrame, ShapeError> {
        let m = &self.to_world;
        let u = m.vector(Vec3::X);
        let v = m.vector(Vec3::Y);
        let c = m.point(Vec3::ZERO);
        let n = crate::geometry::normalize_any(m.normal(Vec3::Z));
        let (lu, lv) = (
            crate::geometry::length_any(u),
            crate::geometry::length_any(v),
        );
        if !(c.is_finite() && lu > 0.0 && lv > 0.0 && lu.is_finite() && lv.is_finite())
            || n == Vec3::ZERO
            || !n.is_finite()
        {
            return Err(ShapeError::DiskDegenerate);
        }
        let tol = 1e-4;
        if (lu - lv).abs() > tol * lu.max(lv) || u.dot(v).abs() > tol * lu * lv {
            return Err(ShapeError::DiskNonUniformScale);
        }
        let half_extent = (u * u + v * v).map(f32::sqrt);
        Ok(DiskFrame {
            center: c,
            n,
            s: u / lu,
            t: v / lv,
            radius: 0.5 * (lu + lv),
            to_world: *m,
            half_extent,
        })
    }
}

impl DiskFrame {
    pub fn area(&self) -> f32 {
        PI * self.radius * self.radius
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            self.center - self.half_extent,
            self.center + self.half_extent,
        )
    }

    /// `t` in `(0, t_max)` where `o + t d` is on the disk (`d` not necessarily unit).
    #[inline]
    pub fn intersect(center: Vec3, n: Vec3, r2: f32, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
        let denom = d.dot(n);
        let t = (center - o).dot(n) / denom;
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        let p = o + t * d - center;
        if p.length_squared() <= r2 {
            Some(t)
        } else {
            None
        }
    }

    /// Polar `uv = (r, φ/2π)` (zero unless `want_uv`) and `∂p/∂u` at the local point `local`.
    fn uv_dpdu(&self, local: Vec2, want_uv: bool) -> (Vec2, Vec3) {
        let r = local.length();
        let inv_r = if r > 0.0 { 1.0 / r } else { 0.0 };
        let uv = if want_uv {
            let mut v = local.y.atan2(local.x) * (0.5 * FRAC_1_PI);
            if v < 0.0 {
                v += 1.0;
            }
            Vec2::new(r, v)
        } else {
            Vec2::ZERO
        };
        let (cos_phi, sin_phi) = (local.x * inv_r, local.y * inv_r);
        let dpdu = (self.s * cos_phi + self.t * sin_phi) * self.radius;
        (uv, dpdu)
    }

    /// Surface data at the hit `o + t d`; `uv` zero unless `want_uv`.
    pub(crate) fn interaction(
        &self,
        flip: bool,
        o: Vec3,
        d: Vec3,
        t: f32,
        want_uv: bool,
    ) -> SurfaceInteraction {
        let mut p = o + t * d;
        // Re-project onto the plane (Mitsuba does the same).
        p += (self.center - p).dot(self.n) * self.n;
        let q = (p - self.center) / self.radius;
        let (uv, dpdu) = self.uv_dpdu(Vec2::new(q.dot(self.s), q.dot(self.t)), want_uv);
        let n = if flip { -self.n } else { self.n };
        SurfaceInteraction {
            t,
            p,
            ng: n,
            ns: n,
            dpdu,
            uv,
            shape: 0,
            prim: 0,
            offset: surface_epsilon(p),
        }
    }

    pub(crate) fn sample_area(&self, u: Vec2, flip: bool, want_uv: bool) -> PositionSample {
        let l = warp::square_to_uniform_disk_concentric(u);
        let p = self.to_world.point(Vec3::new(l.x, l.y, 0.0));
        let (uv, _) = self.uv_dpdu(l, want_uv);
        let n = if flip { -self.n } else { self.n };
        PositionSample {
            p,
            n,
            ng: n,
            uv,
            pdf: 1.0 / self.area(),
        }
    }
}

impl ShapeType for Disk {
    type Cache = DiskFrame;

    fn prepare(&self) -> Result<(DiskFrame, f32, Aabb), ShapeError> {
        let f = self.frame()?;
        Ok((f, f.area(), f.bounds()))
    }

    fn primitive(&self, f: &DiskFrame, _i: usize) -> Option<Primitive> {
        Some(Primitive::Disk {
            center: f.center,
            n: f.n,
            radius2: f.radius * f.radius,
        })
    }

    #[inline]
    fn surface_interaction(
        &self,
        f: &DiskFrame,
        ray: &Ray,
        hit: &PreliminaryIntersection,
        uv: bool,
    ) -> SurfaceInteraction {
        f.interaction(self.flip_normals, ray.o, ray.d, hit.t, uv)
    }

    fn sample_position(&self, f: &DiskFrame, u: Vec2, uv: bool) -> PositionSample {
        f.sample_area(u, self.flip_normals, uv)
    }
}
