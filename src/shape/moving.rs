//! Shapes under a keyframed `to_world` ([`crate::anim::AnimatedTransform`]).
//!
//! An animated shape is built in **object space** (its `to_world` left out) and keeps its keys;
//! every query interpolates the transform at the ray's or sample's time and maps between the
//! two spaces (pbrt-v4's `TransformedPrimitive` with an `AnimatedTransform`):
//!
//! * hits: the world ray is taken to object space (an affine map keeps the ray parameter `t`),
//!   intersected there, and the surface data mapped back — points by `M`, normals by `M⁻ᵀ`,
//!   the spawn offset as derived in [`to_world_interaction`];
//! * area samples: drawn in object space with density `p₀` per object area; an affine map
//!   scales area by `J = |det M|·|M⁻ᵀ n₀|` at a point of unit object normal `n₀`, so the world
//!   density is `p₀ / J` — exact for any affine `M`, non-uniform scale included (the sample
//!   is then not uniform by world area, but its density is known, which is all MIS needs);
//! * a sphere samples the cone it subtends (solid angle). Its keys allow only uniform scale, so
//!   `M` is a similarity at every time (lerped uniform stretches stay uniform), which keeps
//!   solid angles: the object-space density is the world one.

use super::{DirectionSample, PositionSample, SurfaceInteraction, area_pdf_to_solid_angle};
use crate::geometry::{Mat3, Ray, Transform, Vec3, gamma};

/// The world ray in object space under `xf` (same `t` parameterisation, same time): what the
/// aggregate traverses an animated shape's BVH with, and the shape computes its hit from.
#[inline]
pub fn to_object_ray(xf: &Transform, ray: &Ray) -> Ray {
    Ray {
        o: xf.inv.transform_point3(ray.o),
        d: xf.inv.transform_vector3(ray.d),
        time: ray.time,
    }
}

/// Area scale factor `J = |det M|·|M⁻ᵀ n₀|` at an object point of unit normal `n₀`.
#[inline]
fn area_scale(xf: &Transform, n_obj: Vec3) -> f32 {
    Mat3::from_mat4(xf.m).determinant().abs() * xf.normal(n_obj).length()
}

/// Map an object-space hit to world space.
///
/// The spawn offset: `offset₀` bounds the object point's error along `n₀`. For an error `e`,
/// the world error `M e` has the component `n·M e = (Mᵀn)·e = (n₀·e) / |M⁻ᵀ n₀|` along the
/// world normal `n = M⁻ᵀn₀ / |M⁻ᵀn₀|`, so the offset maps to `offset₀ / |M⁻ᵀ n₀|`. To it adds
/// the rounding of `M p₀` in `f32`, `γ₃(|M||p₀| + |t|)` per component (pbrt-v4 §6.8.3), counted
/// twice: a spawned ray is taken back to object space by `M⁻¹`, which rounds as much again.
pub(super) fn to_world_interaction(xf: &Transform, it: &SurfaceInteraction) -> SurfaceInteraction {
    let ng_raw = xf.normal(it.ng);
    let ng = ng_raw.normalize();
    let m3 = Mat3::from_mat4(xf.m);
    let abs = Mat3::from_cols(m3.x_axis.abs(), m3.y_axis.abs(), m3.z_axis.abs());
    let rounding = 2.0 * gamma(3) * (abs * it.p.abs() + xf.m.w_axis.truncate().abs());
    let offset = (1.0 + 2.0 * gamma(3)) * it.offset / ng_raw.length() + ng.abs().dot(rounding);
    SurfaceInteraction {
        t: it.t,
        p: xf.point(it.p),
        ng,
        ns: xf.normal(it.ns).normalize(),
        dpdu: xf.vector(it.dpdu),
        uv: it.uv,
        shape: it.shape,
        prim: it.prim,
        offset,
    }
}

/// Map an object-space area sample to world space (density per world area).
pub(super) fn to_world_position(xf: &Transform, ps: &PositionSample) -> PositionSample {
    PositionSample {
        p: xf.point(ps.p),
        n: xf.normal(ps.n).normalize(),
        ng: xf.normal(ps.ng).normalize(),
        uv: ps.uv,
        pdf: ps.pdf / area_scale(xf, ps.ng),
    }
}

/// Map an object-space direction sample (solid angle, under a similarity) to world space as
/// seen from the world point `ref_p`.
pub(super) fn to_world_direction(
    xf: &Transform,
    ref_p: Vec3,
    ds: &DirectionSample,
) -> Option<DirectionSample> {
    let p = xf.point(ds.p);
    let d = p - ref_p;
    let dist = d.length();
    if !(dist > 0.0 && dist.is_finite()) {
        return None;
    }
    Some(DirectionSample {
        p,
        n: xf.normal(ds.n).normalize(),
        ng: xf.normal(ds.ng).normalize(),
        uv: ds.uv,
        wi: d / dist,
        dist,
        pdf: ds.pdf,
    })
}

/// The world solid-angle density of an area sample at the world point `p` with unit normal
/// `n`, given the object-space area density `pdf_obj`: `J = |det M| / |Mᵀ n|` there (the
/// inverse of [`area_scale`]'s relation, since `n₀ ∝ Mᵀ n`).
pub(super) fn area_pdf_direction(
    xf: &Transform,
    pdf_obj: f32,
    ref_p: Vec3,
    p: Vec3,
    n: Vec3,
) -> f32 {
    let m3 = Mat3::from_mat4(xf.m);
    let j = m3.determinant().abs() / (m3.transpose() * n).length();
    area_pdf_to_solid_angle(pdf_obj / j, ref_p, p, n)
}

/// The object-space point and unit normal of a world point and normal.
#[inline]
pub(super) fn to_object_point_normal(xf: &Transform, p: Vec3, n: Vec3) -> (Vec3, Vec3) {
    let n_obj = (Mat3::from_mat4(xf.m).transpose() * n).normalize();
    (xf.inv.transform_point3(p), n_obj)
}
