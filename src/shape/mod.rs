//! Shapes: analytic spheres and disks, triangle meshes (built-in rectangle and cube, OBJ and PLY
//! files), and how to sample points on them for next-event estimation.
//!
//! # Contract
//! * Everything is in **world space**. A [`Shape`] is built once with [`Shape::new`], which
//!   validates it (never panics on bad data) and precomputes what sampling needs (a mesh's area
//!   CDF, a disk's frame). The lead's scene code attaches materials and emitters by the shape's
//!   index in the `Vec<Shape>` handed to [`crate::accel::Aggregate::new`]; the aggregate reads
//!   each shape's [`Shape::primitive`]s and asks the shape for the [`SurfaceInteraction`] of a hit.
//! * Except an **animated** shape ([`Shape::animated`]): its geometry and primitives stay in object
//!   space under keys, its [`Shape::bounds`] are swept over all times, and every query that takes
//!   a time (hits through the ray's, `sample_direction`, `pdf_direction`) answers in world space
//!   at that time (`shape/moving.rs`).
//! * Normals (docs/conventions.md §5.1): a triangle's geometric normal is `normalize((p1−p0)×(p2−p0))`, so
//!   counter-clockwise winding is the front; the shading normal is the interpolated vertex normal
//!   (or the geometric normal when the mesh has none); spheres and disks have shading normal =
//!   geometric normal = the analytic outward normal. `flip_normals` negates both.
//!   Normals never depend on the side a ray comes from.
//! * uv: meshes interpolate their vertex uvs, or use the barycentrics `(b1, b2)` when they have
//!   none; spheres use `(φ/2π, θ/π)` with θ from +z; disks use `(r, φ/2π)` (all as Mitsuba).
//! * Sampling ([`Shape::sample_area`], [`Shape::sample_direction`], [`Shape::pdf_direction`])
//!   follows Mitsuba's `Shape::sample_direction`: uniform by area, converted to solid angle with
//!   `dist² / |cos|`, except a sphere seen from outside, which samples its visible cone. The
//!   normal `n` of a sample is **Mitsuba's `ps.n`**: for a mesh with vertex normals it is the
//!   interpolated *shading* normal, otherwise the geometric one; flip-aware. It is the normal
//!   used in the `dist²/|cos|` conversion and for an area light's one-sidedness. `ng` (the
//!   geometric normal) is given as well. Mitsuba's path integrator passes the hit's
//!   *geometric* normal to `pdf_direction` when a BSDF ray hits an emitter; do the same to agree.
//!
//! ```text
//! Shape::new(ShapeKind::Sphere(Sphere { center, radius, flip_normals, rotation: None }))  -> Result<Shape, ShapeError>
//! Shape::new(ShapeKind::Disk(Disk::new(to_world, flip_normals)?))        // unit disk z=0, normal +z
//! Shape::new(ShapeKind::Mesh(Mesh::rectangle(&to_world)))                // Mitsuba's `rectangle`
//! Shape::new(ShapeKind::Mesh(Mesh::cube(&to_world)))                     // Mitsuba's `cube`
//! Shape::new(ShapeKind::Mesh(load_obj(path)?))                           // or load_obj_with(path, &MeshOptions{..})
//! Shape::animated(kind_in_object_space, AnimatedTransform::new(&keys)?)   // moving (swept bounds)
//! shape.bounds() -> Aabb;  shape.area() -> f32
//! shape.sample_area(u) -> PositionSample { p, n, ng, uv, pdf /* area */ }
//! shape.sample_direction(ref_p, time, u) -> Option<DirectionSample { p, n, ng, uv, wi, dist, pdf /* solid angle */ }>
//! shape.pdf_direction(ref_p, time, p, n) -> f32   // solid angle
//! shape.primitive(i) -> Option<Primitive>         // what the aggregate bounds and intersects
//! shape.compute_surface_interaction(&ray, &PreliminaryIntersection) -> SurfaceInteraction
//! shape.with_interior().enters_interior(its.ng, d) -> bool  // d goes into the solid a sphere
//!                                                 // or closed mesh bounds (Mesh::closed_orientation)
//! ```
//!
//! # Mesh options (Mitsuba's `obj`/`ply` parameters)
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | `to_world` | transform | identity | applied to positions; normals by the inverse transpose, renormalised |
//! | `face_normals` | bool | false | drop the file's vertex normals; flat shading |
//! | `flip_normals` | bool | false | negate geometric and shading normals |
//! | `flip_tex_coords` | bool | true (obj), false (ply) | `v ← 1 − v` |
//!
//! Without normals in the file and with `face_normals = false`, smooth angle-weighted vertex
//! normals are computed **after** `to_world` (Thürmer & Wüthrich 1998, as Mitsuba).

pub mod disk;
pub mod input;
pub mod interaction;
pub mod mesh;
mod moving;
pub mod obj;
pub mod ply;
pub mod primitive;
pub mod procedural;
pub mod sphere;
pub mod triangle;

pub use disk::{Disk, DiskFrame};
pub use interaction::{PreliminaryIntersection, SurfaceInteraction};
pub use mesh::{Mesh, MeshOptions};
pub use moving::to_object_ray;
pub use obj::{load_obj, load_obj_with, parse_obj};
pub use ply::{load_ply, load_ply_with, parse_ply};
pub use primitive::Primitive;
pub use sphere::Sphere;

use crate::anim::AnimatedTransform;
use crate::geometry::{Aabb, Mat3, Ray};
use glam::{Vec2, Vec3};
use std::fmt;

/// A point sampled on a shape's surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionSample {
    pub p: Vec3,
    /// Mitsuba's sample normal: interpolated shading normal for meshes with vertex normals,
    /// else the geometric normal; unit, flip-aware.
    pub n: Vec3,
    /// Unit geometric normal, flip-aware.
    pub ng: Vec3,
    pub uv: Vec2,
    /// Density per unit area (1 / total area).
    pub pdf: f32,
}

/// A point sampled on a shape as seen from a reference point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionSample {
    pub p: Vec3,
    /// Same convention as [`PositionSample::n`].
    pub n: Vec3,
    pub ng: Vec3,
    pub uv: Vec2,
    /// Unit direction from the reference point to `p`.
    pub wi: Vec3,
    /// Distance from the reference point to `p`.
    pub dist: f32,
    /// Density per unit solid angle at the reference point.
    pub pdf: f32,
}

/// Why a shape could not be built. One line, no file: see [`MeshError`] for loading.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ShapeError {
    #[error("sphere: radius must be finite and > 0 (got {0})")]
    SphereRadius(f32),
    #[error("sphere: center must be finite (got {0:?})")]
    SphereCenter(Vec3),
    #[error(
        "disk: to_world must map the unit disk to a circle (no non-uniform scale or shear in the disk plane, as Mitsuba)"
    )]
    DiskNonUniformScale,
    #[error("disk: to_world is singular or not finite")]
    DiskDegenerate,
    #[error("mesh: {0}")]
    InvalidMesh(String),
}

/// Why a mesh file could not be loaded. `Display` is one line: `file:line: reason` (or
/// `file: reason` when no line applies, e.g. in binary PLY data, where the reason names the record).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshError {
    pub file: String,
    pub line: Option<usize>,
    pub reason: String,
}

impl MeshError {
    pub(crate) fn new(file: &str, line: Option<usize>, reason: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line,
            reason: reason.into(),
        }
    }
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // One line whatever the file's name or a token quoted in the reason holds.
        let one_line = |s: &str| -> String {
            s.chars()
                .map(|c| {
                    if c.is_control() || matches!(c, '\u{2028}' | '\u{2029}') {
                        c.escape_default().to_string()
                    } else {
                        c.to_string()
                    }
                })
                .collect()
        };
        let (file, reason) = (one_line(&self.file), one_line(&self.reason));
        match self.line {
            Some(l) => write!(f, "{file}:{l}: {reason}"),
            None => write!(f, "{file}: {reason}"),
        }
    }
}

impl std::error::Error for MeshError {}

/// What every shape type provides to [`Shape`]. `Cache` is what [`ShapeType::prepare`]
/// precomputes once (a disk's world frame, a mesh's area CDF) and every query is handed back.
pub trait ShapeType {
    type Cache: Clone + std::fmt::Debug;

    /// Validate the shape and precompute `(cache, surface area, bounds)`; never panics.
    fn prepare(&self) -> Result<(Self::Cache, f32, Aabb), ShapeError>;

    /// Number of primitive slots the aggregate asks for (triangles of a mesh; 1 by default).
    fn primitive_count(&self) -> usize {
        1
    }

    /// Primitive `i` for the aggregate to bound and intersect; `None` if no ray can hit it.
    fn primitive(&self, cache: &Self::Cache, i: usize) -> Option<Primitive>;

    /// The surface data of a hit (`shape`/`prim` ids are filled in by [`Shape`]). With `uv`
    /// false nothing reads the surface coordinates, and a shape whose coordinates cost
    /// trigonometry (sphere, disk) leaves them zero; every other field is unchanged.
    fn surface_interaction(
        &self,
        cache: &Self::Cache,
        ray: &Ray,
        hit: &PreliminaryIntersection,
        uv: bool,
    ) -> SurfaceInteraction;

    /// A point uniformly distributed by area; `pdf` = 1 / area.
    /// With `uv` false nothing reads the sample's surface coordinates (the shape's hits have
    /// none either: [`Shape::without_uv`]), and a shape whose coordinates cost trigonometry
    /// leaves them zero.
    fn sample_position(&self, cache: &Self::Cache, u: Vec2, uv: bool) -> PositionSample;

    /// A point as seen from `ref_p` with its solid-angle density; by default an area sample
    /// converted to solid angle (Mitsuba's `Shape::sample_direction`).
    fn sample_direction(
        &self,
        cache: &Self::Cache,
        ref_p: Vec3,
        u: Vec2,
        uv: bool,
    ) -> Option<DirectionSample> {
        area_to_direction(ref_p, self.sample_position(cache, u, uv))
    }

    /// The density of [`ShapeType::sample_direction`] for the point `p` with normal `n`;
    /// `area` is the shape's surface area.
    fn pdf_direction(&self, _cache: &Self::Cache, area: f32, ref_p: Vec3, p: Vec3, n: Vec3) -> f32 {
        area_pdf_to_solid_angle(1.0 / area, ref_p, p, n)
    }

    /// Whether [`ShapeType::sample_direction`] is its own solid-angle strategy rather than the
    /// default area sample (then an animated shape must be a similarity at every time).
    fn samples_solid_angle(&self) -> bool {
        false
    }
}

/// Declares [`ShapeKind`], its private cache and [`Shape`]'s dispatch from one list of arms.
macro_rules! shapes {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        /// The geometry of one shape.
        #[derive(Clone, Debug, PartialEq)]
        pub enum ShapeKind {
            $($variant($ty)),*
        }

        /// Precomputed, immutable per-shape data for sampling and shading.
        #[derive(Clone, Debug)]
        enum ShapeCache {
            $($variant(<$ty as ShapeType>::Cache)),*
        }

        impl ShapeKind {
            fn prepare(&self) -> Result<(ShapeCache, f32, Aabb), ShapeError> {
                match self {
                    $(ShapeKind::$variant(s) => {
                        let (c, area, bounds) = s.prepare()?;
                        Ok((ShapeCache::$variant(c), area, bounds))
                    })*
                }
            }
        }

        /// `$body` with `$s` the shape and `$c` its cache.
        macro_rules! with_cache {
            ($shape:expr, |$s:ident, $c:ident| $body:expr) => {
                match (&$shape.kind, &$shape.cache) {
                    $((ShapeKind::$variant($s), ShapeCache::$variant($c)) => $body,)*
                    #[allow(unreachable_patterns)]
                    _ => unreachable!("shape cache matches its kind by construction"),
                }
            };
        }
    };
}

shapes! {
    Sphere(Sphere),
    Disk(Disk),
    Mesh(Mesh),
}

/// A validated shape with its sampling data. Build with [`Shape::new`] (static, world space) or
/// [`Shape::animated`] (object space under keys); immutable afterwards.
#[derive(Clone, Debug)]
pub struct Shape {
    kind: ShapeKind,
    cache: ShapeCache,
    area: f32,
    bounds: Aabb,
    /// Keys of an animated shape, whose `kind` is then in object space (see `shape/moving.rs`).
    motion: Option<Box<Moving>>,
    /// Hits compute the surface coordinates (see [`Shape::without_uv`]).
    uv: bool,
    /// Set by [`Shape::with_interior`] for a closed surface: `Some(true)` when a hit's `ng`
    /// points out of the solid it bounds, `Some(false)` when into it.
    ng_outward: Option<bool>,
}

#[derive(Clone, Debug)]
struct Moving {
    keys: AnimatedTransform,
    /// The area of the object-space geometry.
    object_area: f32,
}

impl Shape {
    /// Validate `kind` and precompute its sampling data (for a mesh: the area CDF, built once).
    pub fn new(kind: ShapeKind) -> Result<Shape, ShapeError> {
        let (cache, area, bounds) = kind.prepare()?;
        Ok(Shape {
            kind,
            cache,
            area,
            bounds,
            motion: None,
            uv: true,
            ng_outward: None,
        })
    }

    /// A shape whose object-space geometry `kind` moves with `motion`. Its [`Shape::bounds`]
    /// hold it at every time; its [`Shape::area`] is the area at the first key (exact when the
    /// motion scales uniformly; it only weighs the light's share of NEE samples). A sphere's
    /// keys must scale uniformly (the scene builder checks each key, as for a static sphere).
    pub fn animated(kind: ShapeKind, motion: AnimatedTransform) -> Result<Shape, ShapeError> {
        let (cache, area_obj, bounds_obj) = kind.prepare()?;
        let det = Mat3::from_mat4(motion.key_matrix(0)).determinant().abs();
        Ok(Shape {
            kind,
            cache,
            area: area_obj * det.powf(2.0 / 3.0),
            bounds: motion.motion_bounds(&bounds_obj),
            motion: Some(Box::new(Moving {
                keys: motion,
                object_area: area_obj,
            })),
            uv: true,
            ng_outward: None,
        })
    }

    /// This shape, its hits and samples without surface coordinates: nothing will read them
    /// (its BSDF has no texture, and an emitter's radiance is not textured), so a sphere's or
    /// disk's `uv` (an `atan2`, and an `acos` for the sphere) is left zero. Every other field
    /// of a hit or sample is as before.
    pub fn without_uv(mut self) -> Shape {
        self.uv = false;
        self
    }

    /// This shape, knowing whether it bounds a solid (a sphere; a closed, consistently wound
    /// mesh: [`Mesh::closed_orientation`]), so that [`Shape::enters_interior`] can answer. For
    /// the shapes under a transmissive BSDF (the scene builder), the only ones whose next-event
    /// directions can point into them; a moving shape is left as it is.
    pub fn with_interior(mut self) -> Shape {
        if self.motion.is_none() {
            self.ng_outward = match &self.kind {
                ShapeKind::Sphere(s) => Some(!s.flip_normals),
                ShapeKind::Mesh(m) => m.closed_orientation().map(|out| out != m.flip_normals),
                ShapeKind::Disk(_) => None,
            };
        }
        self
    }

    /// Whether a ray from a hit on this shape with geometric normal `ng` (the hit's own,
    /// flip-aware) along `d` enters the solid the shape bounds (false unless
    /// [`Shape::with_interior`] found one). Such a ray crosses the shape again before it
    /// reaches any point outside the shape's bounds: a shadow ray to such a point is occluded
    /// without tracing it.
    #[inline]
    pub fn enters_interior(&self, ng: Vec3, d: Vec3) -> bool {
        match self.ng_outward {
            Some(true) => d.dot(ng) < 0.0,
            Some(false) => d.dot(ng) > 0.0,
            None => false,
        }
    }

    /// The keys of an animated shape (`None` for a static one).
    #[inline]
    pub fn motion(&self) -> Option<&AnimatedTransform> {
        self.motion.as_ref().map(|m| &m.keys)
    }

    pub fn sphere(center: Vec3, radius: f32, flip_normals: bool) -> Result<Shape, ShapeError> {
        Self::new(ShapeKind::Sphere(Sphere {
            center,
            radius,
            flip_normals,
            rotation: None,
        }))
    }

    pub fn mesh(mesh: Mesh) -> Result<Shape, ShapeError> {
        Self::new(ShapeKind::Mesh(mesh))
    }

    #[inline]
    pub fn kind(&self) -> &ShapeKind {
        &self.kind
    }

    /// Number of primitive slots: triangles for a mesh, 1 otherwise.
    pub fn primitive_count(&self) -> usize {
        with_cache!(self, |s, _c| s.primitive_count())
    }

    /// Primitive `i` (< [`Shape::primitive_count`]) for the aggregate to bound and intersect;
    /// `None` for an exactly degenerate triangle, which no ray can hit. In object space for
    /// an animated shape.
    #[inline]
    pub fn primitive(&self, i: usize) -> Option<Primitive> {
        with_cache!(self, |s, c| s.primitive(c, i))
    }

    /// The surface data of the hit `hit` of `ray` on this shape (Mitsuba's
    /// `compute_surface_interaction`). For an animated shape `hit` is the object-space hit
    /// of `ray` at `ray.time` (as [`crate::accel::Aggregate`] finds it); the result is in
    /// world space.
    #[inline]
    pub fn compute_surface_interaction(
        &self,
        ray: &Ray,
        hit: &PreliminaryIntersection,
    ) -> SurfaceInteraction {
        let uv = self.uv;
        let mut it = match &self.motion {
            None => with_cache!(self, |s, c| s.surface_interaction(c, ray, hit, uv)),
            Some(m) => {
                let xf = m.keys.at_or_nearest(ray.time);
                let local = moving::to_object_ray(&xf, ray);
                let it = with_cache!(self, |s, c| s.surface_interaction(c, &local, hit, uv));
                moving::to_world_interaction(&xf, &it)
            }
        };
        it.shape = hit.shape;
        it.prim = hit.prim;
        it
    }

    /// World bounds; for an animated shape, over all times.
    #[inline]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// A cone (unit axis, cosine of its half-angle) holding every normal the surface emits
    /// along, shading normals included: a disk's normal, a mesh's face and vertex normals;
    /// the whole sphere (cosine −1) for a sphere and for any moving shape.
    pub fn normal_bounds(&self) -> (Vec3, f32) {
        const SPHERE: (Vec3, f32) = (Vec3::Z, -1.0);
        if self.motion.is_some() {
            return SPHERE;
        }
        match (&self.kind, &self.cache) {
            (ShapeKind::Disk(d), ShapeCache::Disk(f)) => {
                (if d.flip_normals { -f.n } else { f.n }, 1.0)
            }
            (ShapeKind::Mesh(m), _) => {
                let sign = if m.flip_normals { -1.0 } else { 1.0 };
                let faces = (0..m.indices.len()).filter_map(move |i| {
                    let [p0, p1, p2] = m.triangle(i);
                    let n = (p1 - p0).cross(p2 - p0).normalize_or_zero();
                    (n != Vec3::ZERO).then_some(sign * n)
                });
                let vertices = m
                    .normals
                    .iter()
                    .flatten()
                    .map(|n| n.normalize_or_zero())
                    .filter(|n| *n != Vec3::ZERO)
                    .map(move |n| sign * n);
                crate::geometry::normal_cone(faces.chain(vertices))
            }
            _ => SPHERE,
        }
    }

    /// Total surface area (of an animated shape: see [`Shape::animated`]).
    #[inline]
    pub fn area(&self) -> f32 {
        self.area
    }

    /// A point uniformly distributed by area; `pdf` = 1 / area. Static shapes only (in object
    /// space for an animated one).
    pub fn sample_area(&self, u: Vec2) -> PositionSample {
        with_cache!(self, |s, c| s.sample_position(c, u, self.uv))
    }

    /// A point on the shape as seen from `ref_p`, with its solid-angle density. `None` when the
    /// density is zero or undefined (`ref_p` on the sampled point, or the point seen edge-on).
    /// `time` is the path's time (static shapes ignore it).
    pub fn sample_direction(&self, ref_p: Vec3, time: f32, u: Vec2) -> Option<DirectionSample> {
        let Some(m) = &self.motion else {
            return with_cache!(self, |s, c| ShapeType::sample_direction(
                s, c, ref_p, u, self.uv
            ));
        };
        let xf = m.keys.at_or_nearest(time);
        with_cache!(self, |s, c| {
            if s.samples_solid_angle() {
                let ref_obj = xf.inv.transform_point3(ref_p);
                let ds = ShapeType::sample_direction(s, c, ref_obj, u, self.uv)?;
                moving::to_world_direction(&xf, ref_p, &ds)
            } else {
                let ps = s.sample_position(c, u, self.uv);
                area_to_direction(ref_p, moving::to_world_position(&xf, &ps))
            }
        })
    }

    /// The solid-angle density [`Shape::sample_direction`] has for returning the point `p` with
    /// normal `n` (as seen from `ref_p`).
    pub fn pdf_direction(&self, ref_p: Vec3, time: f32, p: Vec3, n: Vec3) -> f32 {
        let Some(m) = &self.motion else {
            return with_cache!(self, |s, c| ShapeType::pdf_direction(
                s, c, self.area, ref_p, p, n
            ));
        };
        let xf = m.keys.at_or_nearest(time);
        with_cache!(self, |s, c| {
            let area_obj = m.object_area;
            if s.samples_solid_angle() {
                let ref_obj = xf.inv.transform_point3(ref_p);
                let (p_obj, n_obj) = moving::to_object_point_normal(&xf, p, n);
                ShapeType::pdf_direction(s, c, area_obj, ref_obj, p_obj, n_obj)
            } else {
                moving::area_pdf_direction(&xf, 1.0 / area_obj, ref_p, p, n)
            }
        })
    }
}

/// Convert an area sample to a direction sample from `ref_p` (Mitsuba's `Shape::sample_direction`).
#[inline]
pub(crate) fn area_to_direction(ref_p: Vec3, ps: PositionSample) -> Option<DirectionSample> {
    let d = ps.p - ref_p;
    let dist2 = d.length_squared();
    let dist = dist2.sqrt();
    let wi = d / dist;
    let cos = wi.dot(ps.n).abs();
    let pdf = ps.pdf * dist2 / cos;
    if !(pdf.is_finite() && pdf > 0.0) {
        return None;
    }
    Some(DirectionSample {
        p: ps.p,
        n: ps.n,
        ng: ps.ng,
        uv: ps.uv,
        wi,
        dist,
        pdf,
    })
}

#[inline]
pub(crate) fn area_pdf_to_solid_angle(pdf_area: f32, ref_p: Vec3, p: Vec3, n: Vec3) -> f32 {
    let d = p - ref_p;
    let dist2 = d.length_squared();
    let cos = d.dot(n).abs() / dist2.sqrt();
    let pdf = pdf_area * dist2 / cos;
    if pdf.is_finite() { pdf } else { 0.0 }
}

#[cfg(test)]
mod tests;
