//! Ray–triangle intersection: the watertight test of Woop, Benthin & Wald, "Watertight
//! Ray/Triangle Intersection", JCGT 2(1), 2013. A ray never slips between two triangles that share
//! an edge, and a hit on a shared edge is reported once per side consistently. Edge functions
//! that come out exactly 0 in f32 are recomputed in f64 (as pbrt-v4 does).
//!
//! `t` is accepted in `(0, t_max)`, conservatively: a hit whose f32 `t` is within its rounding
//! error bound δt (pbrt-v4 §6.8.7) is re-decided in f64, so a hit behind the origin is never
//! reported, while a surface genuinely that close (the adjacent face at a sharp edge) is still
//! found. Rays leaving a triangle start at [`SurfaceInteraction::spawn_origin`], pushed off by
//! [`SurfaceInteraction::offset`], the error bound of the hit point along the normal (pbrt-v4 §6.8.6):
//! together the two bounds guarantee that such a ray cannot re-hit the triangle, with an offset
//! of a few ulps of `p` rather than a scale-relative ε, which matters at sharp convex edges (see
//! [`crate::geometry::offset_ray_origin`]).

use super::Mesh;
use super::SurfaceInteraction;
use crate::geometry::{coordinate_system, gamma};
use glam::{Vec2, Vec3, Vec4};

/// Per-ray constants of the watertight test: the axis permutation that makes `kz` the dominant
/// direction axis, and the shear that maps the direction to +z.
#[derive(Clone, Copy, Debug)]
pub struct TriRay {
    o: [f32; 3],
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
}

/// Four triangles' state between [`TriRay::prefilter4`] and [`TriRay::finish4`]: lane masks and
/// the per-lane values the scalar test would hold at that point.
#[derive(Clone, Copy, Debug)]
pub struct Quad {
    /// Lanes that may hit: finish each with [`TriRay::finish4`].
    pub candidates: u32,
    /// Lanes with an edge function exactly 0 in f32: decide each with [`TriRay::intersect`].
    pub exact_zero: u32,
    u: Vec4,
    v: Vec4,
    w: Vec4,
    det: Vec4,
    tt: Vec4,
    max_x: Vec4,
    max_y: Vec4,
    max_z: Vec4,
}

impl TriRay {
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = match kz {
            0 => (1, 2),
            1 => (2, 0),
            _ => (0, 1),
        };
        let d = d.to_array();
        // Keep the winding (and so the sign of det) independent of the permutation.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d[kz];
        Self {
            o: o.to_array(),
            kx,
            ky,
            kz,
            sx: d[kx] * sz,
            sy: d[ky] * sz,
            sz,
        }
    }

    #[inline(always)]
    fn get(v: &[f32; 3], k: usize) -> f32 {
        debug_assert!(k < 3);
        // SAFETY: kx, ky, kz are set in `new` to values in 0..3 and never changed.
        unsafe { *v.get_unchecked(k) }
    }

    /// `Some((t, b1, b2))` for a hit with `0 < t < t_max`; `b1`, `b2` are the barycentric
    /// weights of `p1` and `p2`.
    #[inline(always)]
    pub fn intersect(
        &self,
        p0: &[f32; 3],
        p1: &[f32; 3],
        p2: &[f32; 3],
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let g = Self::get;
        // Vertices relative to the origin, permuted, then sheared so the ray is the +z axis.
        let az = g(p0, kz) - g(&self.o, kz);
        let bz = g(p1, kz) - g(&self.o, kz);
        let cz = g(p2, kz) - g(&self.o, kz);
        let ax = (g(p0, kx) - g(&self.o, kx)) - self.sx * az;
        let ay = (g(p0, ky) - g(&self.o, ky)) - self.sy * az;
        let bx = (g(p1, kx) - g(&self.o, kx)) - self.sx * bz;
        let by = (g(p1, ky) - g(&self.o, ky)) - self.sy * bz;
        let cx = (g(p2, kx) - g(&self.o, kx)) - self.sx * cz;
        let cy = (g(p2, ky) - g(&self.o, ky)) - self.sy * cz;
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            // Exactly on an edge in f32: decide in f64, where these products are exact.
            let (ax, ay, bx, by, cx, cy) = (
                ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64,
            );
            u = (cx * by - cy * bx) as f32;
            v = (ax * cy - ay * cx) as f32;
            w = (bx * ay - by * ax) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let tt = (u * az + v * bz + w * cz) * self.sz;
        // Reject t = tt/det ∉ (0, t_max) before dividing; the far test has a little slack so
        // that it never rejects what the exact test below accepts (a result independent of the
        // order in which primitives are tested, even for coplanar stacks).
        let far = t_max * det * (1.0 + 4.0 * f32::EPSILON);
        if det > 0.0 {
            if tt <= 0.0 || tt > far {
                return None;
            }
        } else if tt >= 0.0 || tt < far {
            return None;
        }
        let inv = 1.0 / det;
        let mut t = tt * inv;
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        let max3 = |a: f32, b: f32, c: f32| a.abs().max(b.abs()).max(c.abs());
        let dt = t_error_bound(
            [
                max3(ax, bx, cx),
                max3(ay, by, cy),
                max3(az, bz, cz) * self.sz.abs(),
            ],
            max3(u, v, w),
            inv.abs(),
        );
        if t <= dt {
            // The hit might lie behind the origin: the origin is within rounding of this plane,
            // as for a ray leaving this triangle or a coplanar neighbour, or close to it, as for
            // a ray leaving the adjacent face of an edge. Decide in f64 rather than rejecting:
            // the f32 bound is ~10⁻⁵ of the scene scale, and near a convex edge rejecting every
            // hit that close lets rays slip out through the adjacent face.
            t = self.t_f64(p0, p1, p2).filter(|&t| t < t_max)?;
        }
        Some((t, v * inv, w * inv))
    }

    /// The first half of [`TriRay::intersect`] for four triangles at once, `p[vertex][axis]`
    /// holding lane k's coordinates: the same f32 operations in the same order, so lane by lane
    /// the same values. Returns the lanes (of `valid`) that pass the edge and distance tests
    /// before the division, and those whose edge functions need the f64 path (an exact 0),
    /// which [`TriRay::intersect`] must decide; [`TriRay::finish4`] completes a candidate.
    #[inline(always)]
    pub fn prefilter4(&self, p: &[[Vec4; 3]; 3], t_max: f32, valid: u32) -> Quad {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let o = self.o;
        let rel = |v: usize, k: usize| p[v][k] - Vec4::splat(Self::get(&o, k));
        let (az, bz, cz) = (rel(0, kz), rel(1, kz), rel(2, kz));
        let (sx, sy) = (Vec4::splat(self.sx), Vec4::splat(self.sy));
        let ax = rel(0, kx) - sx * az;
        let ay = rel(0, ky) - sy * az;
        let bx = rel(1, kx) - sx * bz;
        let by = rel(1, ky) - sy * bz;
        let cx = rel(2, kx) - sx * cz;
        let cy = rel(2, ky) - sy * cz;
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let exact_zero = (u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero)).bitmask() & valid;
        // Edge functions of mixed signs. Lanes with an exact zero are decided apart, and a NaN
        // lane, whatever its sign bits, never hits (its det, hence t, is NaN in `finish4`), so
        // on every lane that can hit the sign bits decide as `intersect`'s comparisons do.
        let (su, sv, sw) = (
            u.is_negative_bitmask(),
            v.is_negative_bitmask(),
            w.is_negative_bitmask(),
        );
        let outside = (su ^ sv) | (su ^ sw);
        let det = u + v + w;
        let tt = (u * az + v * bz + w * cz) * Vec4::splat(self.sz);
        let far = Vec4::splat(t_max) * det * Vec4::splat(1.0 + 4.0 * f32::EPSILON);
        // As `intersect`'s branches, negated forms included, so NaNs fall the same way.
        let pos = det.cmpgt(zero);
        let reject_pos = tt.cmple(zero) | tt.cmpgt(far);
        let reject_neg = tt.cmpge(zero) | tt.cmplt(far);
        let pm = pos.bitmask();
        let reject = (reject_pos.bitmask() & pm) | (reject_neg.bitmask() & !pm);
        let keep = !(outside | det.cmpeq(zero).bitmask() | reject) & valid & !exact_zero;
        let amax = |a: Vec4, b: Vec4, c: Vec4| a.abs().max(b.abs()).max(c.abs());
        Quad {
            candidates: keep,
            exact_zero,
            u,
            v,
            w,
            det,
            tt,
            max_x: amax(ax, bx, cx),
            max_y: amax(ay, by, cy),
            max_z: amax(az, bz, cz) * Vec4::splat(self.sz.abs()),
        }
    }

    /// The second half of [`TriRay::intersect`] for candidate `lane` of `q`, against the current
    /// `t_max`: what `intersect` returns for that triangle (`tri` gives its vertices for the
    /// rare f64 re-decision of a hit within rounding of the origin).
    #[inline(always)]
    pub fn finish4(
        &self,
        q: &Quad,
        lane: usize,
        t_max: f32,
        tri: impl FnOnce() -> [[f32; 3]; 3],
    ) -> Option<(f32, f32, f32)> {
        let (det, tt) = (q.det[lane], q.tt[lane]);
        let inv = 1.0 / det;
        let mut t = tt * inv;
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        let (u, v, w) = (q.u[lane], q.v[lane], q.w[lane]);
        let max_e = u.abs().max(v.abs()).max(w.abs());
        let dt = t_error_bound(
            [q.max_x[lane], q.max_y[lane], q.max_z[lane]],
            max_e,
            inv.abs(),
        );
        if t <= dt {
            let [p0, p1, p2] = tri();
            t = self.t_f64(&p0, &p1, &p2).filter(|&t| t < t_max)?;
        }
        Some((t, v * inv, w * inv))
    }

    /// `t` of the hit recomputed in f64 from the same inputs (the shear constants taken as
    /// exact), if it is positive beyond doubt: the error of the f64 result is ~2⁻²⁹ of the f32
    /// bound, far below the spawn offset, so a ray leaving a triangle from
    /// [`SurfaceInteraction::spawn_origin`] never re-hits it or a coplanar neighbour.
    #[cold]
    #[inline(never)]
    fn t_f64(&self, p0: &[f32; 3], p1: &[f32; 3], p2: &[f32; 3]) -> Option<f32> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let o = self.o.map(f64::from);
        let (sx, sy, sz) = (self.sx as f64, self.sy as f64, self.sz as f64);
        let rel = |p: &[f32; 3]| {
            let z = p[kz] as f64 - o[kz];
            (
                (p[kx] as f64 - o[kx]) - sx * z,
                (p[ky] as f64 - o[ky]) - sy * z,
                z,
            )
        };
        let ((ax, ay, az), (bx, by, bz), (cx, cy, cz)) = (rel(p0), rel(p1), rel(p2));
        let (u, v, w) = (cx * by - cy * bx, ax * cy - ay * cx, bx * ay - by * ax);
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t = (u * az + v * bz + w * cz) * sz / det;
        let max3 = |a: f64, b: f64, c: f64| a.abs().max(b.abs()).max(c.abs());
        let max_z = max3(az, bz, cz) * sz.abs();
        let (max_x, max_y, max_e) = (max3(ax, bx, cx), max3(ay, by, cy), max3(u, v, w));
        // The same bound as `t_error_bound`, for f64's unit roundoff.
        let g = |n: f64| n * (f64::EPSILON * 0.5) / (1.0 - n * (f64::EPSILON * 0.5));
        let (dx, dy, dz) = (
            g(5.0) * (max_x + max_z),
            g(5.0) * (max_y + max_z),
            g(3.0) * max_z,
        );
        let de = 2.0 * (g(2.0) * max_x * max_y + dy * max_x + dx * max_y);
        let dt = 3.0 * (g(3.0) * max_e * max_z + de * max_z + dz * max_e) / det.abs();
        (t > dt && t as f32 > 0.0).then_some(t as f32)
    }
}

/// Bound on the rounding error of the f32 watertight test's `t` (pbrt-v4 §6.8.7), from the
/// largest magnitudes of the sheared vertex coordinates (x, y, and z scaled by `sz`), of the
/// edge functions, and `1/|det|`.
#[inline(always)]
fn t_error_bound([max_x, max_y, max_z]: [f32; 3], max_e: f32, inv_det: f32) -> f32 {
    let dz = gamma(3) * max_z;
    let dx = gamma(5) * (max_x + max_z);
    let dy = gamma(5) * (max_y + max_z);
    let de = 2.0 * (gamma(2) * max_x * max_y + dy * max_x + dx * max_y);
    3.0 * (gamma(3) * max_e * max_z + de * max_z + dz * max_e) * inv_det
}

/// Surface data of triangle `prim` of `mesh`, whose vertices are `[p0, p1, p2]` (passed in:
/// the BVH has them in cache), at barycentrics `(b1, b2)` (Mitsuba's
/// `Mesh::compute_surface_interaction`): position re-interpolated from the vertices, geometric
/// normal `normalize((p1−p0)×(p2−p0))`, interpolated shading normal, uv or barycentric uv.
/// `normals`: the mesh's vertex normals, or `None` to shade with the geometric normal (a mesh
/// whose normals are flat, [`Mesh::normals_are_flat`]). The index buffer is read only when there
/// are normals or uvs.
pub(crate) fn interaction(
    mesh: &Mesh,
    normals: Option<&[Vec3]>,
    prim: u32,
    [p0, p1, p2]: [Vec3; 3],
    t: f32,
    b1: f32,
    b2: f32,
) -> SurfaceInteraction {
    let b0 = 1.0 - b1 - b2;
    let p = p0 * b0 + p1 * b1 + p2 * b2;
    let dp0 = p1 - p0;
    let dp1 = p2 - p0;
    let mut ng = dp0.cross(dp1).normalize_or_zero();
    if ng == Vec3::ZERO {
        // A triangle so small (or large) that |n|² under- or overflows f32.
        ng = crate::geometry::normalize_any(dp0.cross(dp1));
    }
    if ng == Vec3::ZERO {
        ng = Vec3::Z; // unreachable for hits: degenerate triangles are not in the BVH
    }
    // Error of the interpolated p, per component: γ₇ Σ|bᵢ pᵢ| (pbrt-v4 §6.8.6; it also covers
    // b0 = 1 − b1 − b2 not summing to exactly 1). Errors in the barycentrics move p within the
    // plane, which no offset along the normal needs to cover. Projected on ng, with γ₉ for γ₇:
    // the two extra roundings of `p ± ng·offset` itself, so the spawned origin is strictly on
    // its side without rounding it away from p (pbrt's next-float step).
    let offset = gamma(9)
        * ng.abs()
            .dot((p0 * b0).abs() + (p1 * b1).abs() + (p2 * b2).abs());
    let mut uv = Vec2::new(b1, b2);
    let mut dpdu = dp0;
    let idx = || mesh.indices[prim as usize].map(|i| i as usize);
    if let Some(uvs) = &mesh.uvs {
        let [i0, i1, i2] = idx();
        let (uv0, uv1, uv2) = (uvs[i0], uvs[i1], uvs[i2]);
        uv = uv0 * b0 + uv1 * b1 + uv2 * b2;
        let duv0 = uv1 - uv0;
        let duv1 = uv2 - uv0;
        let det = duv0.x * duv1.y - duv0.y * duv1.x;
        dpdu = if det != 0.0 {
            (duv1.y * dp0 - duv0.y * dp1) / det
        } else {
            coordinate_system(ng).0
        };
    }
    let mut ns = ng;
    if let Some(normals) = normals {
        let [i0, i1, i2] = idx();
        let n = normals[i0] * b0 + normals[i1] * b1 + normals[i2] * b2;
        let n = n.normalize_or_zero();
        if n != Vec3::ZERO {
            ns = n;
        }
    }
    if mesh.flip_normals {
        ng = -ng;
        ns = -ns;
    }
    SurfaceInteraction {
        t,
        p,
        ng,
        ns,
        dpdu,
        uv,
        shape: 0,
        prim,
        offset,
    }
}
