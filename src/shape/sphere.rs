//! Analytic sphere (Mitsuba's `sphere` with `center` and `radius`; a uniform-scale `to_world` is
//! folded into them by the scene converter).
//!
//! | name | type | default | unit |
//! |---|---|---|---|
//! | `center` | point | (0,0,0) | world |
//! | `radius` | float | 1 | world |
//! | `flip_normals` | bool | false | |
//! | `rotation` | orthonormal 3×3 | none (identity) | orientation of the sphere's own frame: uv is that of the direction taken back to it (Mitsuba's sphere uv is in object space, so it turns with a rotation in `to_world`) |

use super::SurfaceInteraction;
use super::{
    DirectionSample, PositionSample, PreliminaryIntersection, Primitive, ShapeError, ShapeType,
};
use crate::geometry::{Aabb, Frame, RAY_EPSILON, Ray, surface_epsilon};
use crate::sampling::warp;
use glam::{Mat3, Vec2, Vec3, Vec4};
use std::f32::consts::{FRAC_1_PI, PI};

/// A sphere in world space; normals point outward unless `flip_normals`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    pub flip_normals: bool,
    /// The orientation of the object frame in which uv is measured (`None`: the world's).
    pub rotation: Option<Mat3>,
}

impl Sphere {
    pub(crate) fn validate(&self) -> Result<(), ShapeError> {
        if !self.center.is_finite() {
            return Err(ShapeError::SphereCenter(self.center));
        }
        if !(self.radius > 0.0 && self.radius.is_finite()) {
            return Err(ShapeError::SphereRadius(self.radius));
        }
        Ok(())
    }

    pub fn area(&self) -> f32 {
        4.0 * PI * self.radius * self.radius
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            self.center - Vec3::splat(self.radius),
            self.center + Vec3::splat(self.radius),
        )
    }

    #[inline]
    fn sign(&self) -> f32 {
        if self.flip_normals { -1.0 } else { 1.0 }
    }

    /// Nearest root `t` in `(0, t_max)` of `|o + t d − c| = r`, `d` not necessarily unit.
    ///
    /// The discriminant is computed from the distance of the centre to the ray's line
    /// (Hearn & Baker; pbrt-v4 §6.8.1), which avoids the cancellation of `b² − 4ac` for
    /// distant or tiny spheres; the near root is taken as `c/q` so that a ray leaving the
    /// surface from an offset origin gets a small root with a reliable sign.
    #[inline]
    pub fn intersect(center: Vec3, radius: f32, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
        let f = o - center;
        let a = d.dot(d);
        let b = -f.dot(d); // t = (b ± sqrt(a·disc)) / a
        let l = f + (b / a) * d;
        let disc = (radius - l.length()) * (radius + l.length());
        if disc.is_nan() || disc < 0.0 {
            return None;
        }
        let c = f.dot(f) - radius * radius;
        let q = b + (a * disc).sqrt().copysign(b);
        let (mut t0, mut t1) = (c / q, q / a);
        if q == 0.0 {
            // Ray through the centre with the origin on it: both roots are ±sqrt(disc/a).
            t0 = -(disc / a).sqrt();
            t1 = -t0;
        }
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        Self::nearest_root(t0, t1, t_max)
    }

    /// The root [`Sphere::intersect`] returns of the ordered roots `t0 ≤ t1`: the nearer one in
    /// `(0, t_max)`.
    #[inline(always)]
    pub fn nearest_root(t0: f32, t1: f32, t_max: f32) -> Option<f32> {
        if t0 > 0.0 && t0 < t_max {
            Some(t0)
        } else if t1 > 0.0 && t1 < t_max {
            Some(t1)
        } else {
            None
        }
    }

    /// [`Sphere::intersect`] for four spheres at once (lane k: centre `(cx, cy, cz)[k]`, radius
    /// `r[k]`), before the choice of a root: the lanes whose line meets the sphere, and their
    /// ordered roots `t0 ≤ t1`. The same f32 operations in the same order, so lane by lane the
    /// values `intersect` computes; [`Sphere::nearest_root`] then gives its result.
    #[inline(always)]
    pub fn roots4(c: [Vec4; 3], r: Vec4, o: Vec3, d: Vec3) -> (u32, Vec4, Vec4) {
        let splat = Vec4::splat;
        let (fx, fy, fz) = (splat(o.x) - c[0], splat(o.y) - c[1], splat(o.z) - c[2]);
        let (dx, dy, dz) = (splat(d.x), splat(d.y), splat(d.z));
        // glam's Vec3 dot: (x·x' + y·y') + z·z'.
        let a = splat(d.dot(d));
        let b = -((fx * dx + fy * dy) + fz * dz);
        let ba = b / a;
        let (lx, ly, lz) = (fx + ba * dx, fy + ba * dy, fz + ba * dz);
        let len = ((lx * lx + ly * ly) + lz * lz).sqrt();
        let disc = (r - len) * (r + len);
        // `!(disc is NaN || disc < 0)`.
        let meets = disc.cmpge(Vec4::ZERO).bitmask();
        let cc = ((fx * fx + fy * fy) + fz * fz) - r * r;
        let q = b + (a * disc).sqrt().copysign(b);
        let through = q.cmpeq(Vec4::ZERO);
        let centre = -(disc / a).sqrt();
        let t0 = Vec4::select(through, centre, cc / q);
        let t1 = Vec4::select(through, -centre, q / a);
        // `if t0 > t1 { swap }`.
        let swap = t0.cmpgt(t1);
        (
            meets,
            Vec4::select(swap, t1, t0),
            Vec4::select(swap, t0, t1),
        )
    }

    /// Surface data at the hit `o + t d` (Mitsuba: re-projected onto the sphere); `uv` zero
    /// unless `want_uv`.
    pub(crate) fn interaction(
        &self,
        o: Vec3,
        d: Vec3,
        t: f32,
        want_uv: bool,
    ) -> SurfaceInteraction {
        let mut n = (o + t * d - self.center).normalize_or_zero();
        if n == Vec3::ZERO {
            n = Vec3::Z;
        }
        let p = self.center + self.radius * n;
        let (uv, dpdu) = self.uv_dpdu(n, want_uv);
        let ng = n * self.sign();
        SurfaceInteraction {
            t,
            p,
            ng,
            ns: ng,
            dpdu,
            uv,
            shape: 0,
            prim: 0,
            offset: surface_epsilon(p),
        }
    }

    /// `uv = (φ/2π, θ/π)` (zero unless `want_uv`) and `∂p/∂u = 2π r (−y, x, 0)` of the unit
    /// direction `n`, measured in the sphere's own frame (`rotation`ᵀ·n; ∂p/∂u turned back to
    /// the world).
    fn uv_dpdu(&self, n: Vec3, want_uv: bool) -> (Vec2, Vec3) {
        let local = match self.rotation {
            None => n,
            Some(r) => r.transpose() * n,
        };
        let uv = if want_uv {
            let theta = local.z.clamp(-1.0, 1.0).acos();
            let mut phi = local.y.atan2(local.x);
            if phi < 0.0 {
                phi += 2.0 * PI;
            }
            Vec2::new(phi * (0.5 * FRAC_1_PI), theta * FRAC_1_PI)
        } else {
            Vec2::ZERO
        };
        let dpdu = Vec3::new(-local.y, local.x, 0.0) * (2.0 * PI * self.radius);
        match self.rotation {
            None => (uv, dpdu),
            Some(r) => (uv, r * dpdu),
        }
    }

    pub(crate) fn sample_area(&self, u: Vec2, want_uv: bool) -> PositionSample {
        let n = warp::square_to_uniform_sphere(u);
        let (uv, _) = self.uv_dpdu(n, want_uv);
        let ng = n * self.sign();
        PositionSample {
            p: self.center + self.radius * n,
            n: ng,
            ng,
            uv,
            pdf: 1.0 / self.area(),
        }
    }

    /// Mitsuba's threshold for "outside": `|ref − c| > r (1 ∓ ε)`, looser for flipped spheres.
    #[inline]
    fn is_outside(&self, dc2: f32) -> bool {
        let adj = self.radius
            * if self.flip_normals {
                1.0 + RAY_EPSILON
            } else {
                1.0 - RAY_EPSILON
            };
        dc2 > adj * adj
    }

    /// Outside: uniform in the cone of directions the sphere subtends (its visible cap);
    /// inside: uniform by area, converted to solid angle.
    pub(crate) fn sample_cone(
        &self,
        ref_p: Vec3,
        u: Vec2,
        want_uv: bool,
    ) -> Option<DirectionSample> {
        let dc_v = self.center - ref_p;
        let dc2 = dc_v.length_squared();
        if !self.is_outside(dc2) {
            return super::area_to_direction(ref_p, self.sample_area(u, want_uv));
        }
        let inv_dc = dc2.sqrt().recip();
        let sin_max = self.radius * inv_dc;
        let sin2_max = sin_max * sin_max;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        // Small cones: 1 − cos θ cancels; use sin²θ ≈ sin²θmax·u (Taylor) below sin²(1.5°).
        let sin2_theta = if sin2_max > 0.000_685_23 {
            let c = (cos_max - 1.0) * u.x + 1.0;
            1.0 - c * c
        } else {
            sin2_max * u.x
        };
        let cos_theta = (1.0 - sin2_theta).max(0.0).sqrt();
        // Angle at the centre between (ref − c) and the sampled point (law of sines/cosines).
        let cos_alpha =
            sin2_theta / sin_max + cos_theta * (1.0 - sin2_theta / sin2_max).max(0.0).sqrt();
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        let phi = u.y * 2.0 * PI;
        let frame = Frame::from_normal(-dc_v * inv_dc);
        let nl = frame.to_world(Vec3::new(
            phi.cos() * sin_alpha,
            phi.sin() * sin_alpha,
            cos_alpha,
        ));
        let p = self.center + self.radius * nl;
        let d = p - ref_p;
        let dist = d.length();
        if dist.is_nan() || dist <= 0.0 {
            return None;
        }
        let pdf = cone_pdf(sin2_max, cos_max);
        if !(pdf.is_finite() && pdf > 0.0) {
            return None;
        }
        let (uv, _) = self.uv_dpdu(nl, want_uv);
        let ng = nl * self.sign();
        Some(DirectionSample {
            p,
            n: ng,
            ng,
            uv,
            wi: d / dist,
            dist,
            pdf,
        })
    }

    pub(crate) fn pdf_cone(&self, ref_p: Vec3, p: Vec3, n: Vec3) -> f32 {
        let dc2 = (self.center - ref_p).length_squared();
        if self.is_outside(dc2) {
            let sin2_max = self.radius * self.radius / dc2;
            let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
            let pdf = cone_pdf(sin2_max, cos_max);
            if pdf.is_finite() { pdf } else { 0.0 }
        } else {
            super::area_pdf_to_solid_angle(1.0 / self.area(), ref_p, p, n)
        }
    }
}

/// `1 / (2π (1 − cos θmax))`, with `1 − cos θmax = sin²θmax / (1 + cos θmax)` to stay accurate for
/// distant spheres (where `cos θmax` rounds to 1).
#[inline]
fn cone_pdf(sin2_max: f32, cos_max: f32) -> f32 {
    (1.0 + cos_max) / (2.0 * PI * sin2_max)
}

impl ShapeType for Sphere {
    type Cache = ();

    fn prepare(&self) -> Result<((), f32, Aabb), ShapeError> {
        self.validate()?;
        Ok(((), self.area(), self.bounds()))
    }

    fn primitive(&self, _: &(), _i: usize) -> Option<Primitive> {
        Some(Primitive::Sphere {
            center: self.center,
            radius: self.radius,
        })
    }

    #[inline]
    fn surface_interaction(
        &self,
        _: &(),
        ray: &Ray,
        hit: &PreliminaryIntersection,
        uv: bool,
    ) -> SurfaceInteraction {
        self.interaction(ray.o, ray.d, hit.t, uv)
    }

    fn sample_position(&self, _: &(), u: Vec2, uv: bool) -> PositionSample {
        self.sample_area(u, uv)
    }

    /// Seen from outside, the visible cone is sampled (Mitsuba's `sphere`).
    fn sample_direction(&self, _: &(), ref_p: Vec3, u: Vec2, uv: bool) -> Option<DirectionSample> {
        self.sample_cone(ref_p, u, uv)
    }

    fn pdf_direction(&self, _: &(), _area: f32, ref_p: Vec3, p: Vec3, n: Vec3) -> f32 {
        self.pdf_cone(ref_p, p, n)
    }

    fn samples_solid_angle(&self) -> bool {
        true
    }
}
