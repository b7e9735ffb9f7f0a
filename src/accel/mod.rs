//! Ray-tracing acceleration: all shapes of a scene in one BVH (the [`Aggregate`]).
//!
//! # Contract
//! ```text
//! let agg = Aggregate::new(shapes);                         // builds the BVH in parallel (rayon)
//! agg.intersect(&ray, t_max) -> Option<SurfaceInteraction>  // closest hit with 0 < t < t_max
//! agg.intersect_preliminary(&ray, t_max) -> Option<PreliminaryIntersection>
//! agg.occluded(&ray, t_max) -> bool                         // any hit, early exit
//! agg.shape(i) -> &Shape;  agg.bounds() -> Aabb;  agg.shapes() -> &[Shape]
//! ```
//! * `t` is measured in units of `ray.d`, which need not be unit length.
//! * The aggregate depends on shapes, never the reverse: each shape hands it its primitives
//!   ([`Shape::primitive`]: a triangle's vertices, a sphere, a disk) to bound and intersect, and
//!   turns the closest [`PreliminaryIntersection`] into a [`SurfaceInteraction`]
//!   ([`Shape::compute_surface_interaction`]).
//! * **`t_min` is 0, strictly excluded.** Rays leaving a surface must start at
//!   [`SurfaceInteraction::spawn_origin`]`(d)`, pushed off by the hit's own error bound
//!   [`SurfaceInteraction::offset`]; the tests check that such a ray never re-hits the surface it left
//!   (triangles, spheres from inside and outside, disks, at coordinates up to 10⁴), and that near
//!   a sharp convex mesh edge it starts beyond the plane of the adjacent face only within a few
//!   ulps of the edge. For a shadow ray to a point at distance `dist` along a unit direction,
//!   pass `t_max = dist · (1 − ShadowEpsilon)` as Mitsuba does (`ShadowEpsilon = 10 ·
//!   RAY_EPSILON`), with the far end offset too if it lies on a surface.
//! * [`SurfaceInteraction`] normals follow the [`crate::shape`] conventions (flip-aware,
//!   independent of the ray's side); `shape` is the index into the `Vec<Shape>` given to
//!   [`Aggregate::new`].
//! * Rays carry a time; the static BVH ignores it (see *Motion blur* below).
//!
//! # Structure (see [`bvh`])
//! A binary BVH built with binned SAH (top levels split in parallel with `rayon::join`, large
//! nodes binned in parallel), collapsed into 8-wide nodes flattened depth-first (256 bytes: 8
//! child boxes in SoA form, tested 4 at a time with SSE), leaves of ≤ 8 primitives stored
//! contiguously in leaf order with the triangle vertices pre-gathered (36 bytes each). Spheres
//! and disks are primitives of the same tree (leaves holding one take a flagged slow path, so
//! triangle-only leaves pay nothing). Traversal: fixed-size uninitialised stack (no
//! allocation), nearest child first, far children culled on pop against the closest hit, per-ray
//! inverse direction with the octant baked into monomorphised loops, pbrt's robust slab test
//! (far distance × (1 + 2γ₃)), and the watertight triangle test of Woop et al. 2013.
//! The 8-wide collapse was chosen by measurement over binary (64-byte sibling pairs, i.e. two
//! 32-byte nodes per cache line), 4- and 16-wide layouts; see [`bvh`].
//!
//! # Motion blur (next issue; not implemented)
//! Shapes will get keyframed `to_world` over the shutter, read through one interpolation
//! helper at `ray.time`. The plan is a **two-level structure that static scenes never enter**:
//! * Static shapes stay exactly as now, in world space in the main BVH (no time in the node
//!   format, no per-ray branch on time).
//! * Each animated shape gets its own BVH built once in **object space** (the same builder and
//!   node format), and becomes one primitive of kind `INSTANCE` in the main BVH, whose box is
//!   the object box swept over the shutter: the union of the object box transformed at each
//!   keyframe, padded for rotation between keys (bound the arc of each corner, or sub-sample the
//!   interval as pbrt's `AnimatedTransform::MotionBounds`), so traversal stays conservative.
//! * Hitting an `INSTANCE` leaf interpolates the transform at `ray.time`, moves the ray to
//!   object space, traverses the object BVH, and maps the hit back (normals with the inverse
//!   transpose of the interpolated matrix). The kind test already sits in the leaf loop's cold
//!   path next to spheres and disks, so the static fast path is unchanged.
//! * Deforming meshes (per-vertex keyframes) would instead store per-node boxes at K time
//!   samples and lerp them at `ray.time` (Psychopath's scheme) in a separate BVH type.
//! * Emitter sampling of moving shapes takes the time as an extra argument; `Shape::sample_*`
//!   will gain a `time` parameter only for the animated variant.

pub mod bvh;

pub use bvh::{BuildParams, Bvh, BvhStats};

use crate::geometry::{Aabb, Ray};
use crate::shape::{PreliminaryIntersection, Shape, SurfaceInteraction};

/// The immutable, traceable geometry of a scene: its shapes and their BVH. `Sync`.
pub struct Aggregate {
    shapes: Vec<Shape>,
    bvh: Bvh,
}

impl Aggregate {
    /// Build the BVH over all shapes (in parallel on the rayon pool).
    pub fn new(shapes: Vec<Shape>) -> Aggregate {
        Self::with_params(shapes, &BuildParams::default())
    }

    /// [`Aggregate::new`] with explicit BVH build settings (for tuning and benchmarks).
    pub fn with_params(shapes: Vec<Shape>, params: &BuildParams) -> Aggregate {
        let bvh = Bvh::build_with(&shapes, params);
        Aggregate { shapes, bvh }
    }

    /// Closest hit with `0 < t < t_max`, with its surface data.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<SurfaceInteraction> {
        let raw = self.bvh.intersect_raw(ray, t_max)?;
        let hit = self.bvh.preliminary(&raw);
        Some(self.shapes[hit.shape as usize].compute_surface_interaction(ray, &hit))
    }

    /// Closest hit with `0 < t < t_max`, without surface data.
    #[inline]
    pub fn intersect_preliminary(&self, ray: &Ray, t_max: f32) -> Option<PreliminaryIntersection> {
        self.bvh.intersect(ray, t_max)
    }

    /// Whether anything is hit with `0 < t < t_max` (any hit, early exit).
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.bvh.occluded(ray, t_max)
    }

    #[inline]
    pub fn shape(&self, i: u32) -> &Shape {
        &self.shapes[i as usize]
    }

    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Bounds of all shapes (empty for an empty scene).
    pub fn bounds(&self) -> Aabb {
        self.bvh.bounds()
    }

    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }
}

#[cfg(test)]
mod tests;
