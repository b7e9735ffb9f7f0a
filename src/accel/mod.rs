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
//! contiguously in leaf order with the triangle vertices pre-gathered in SoA packets of 4
//! (each leaf starts at a packet; its triangles are tested 4 at a time). Spheres
//! and disks are primitives of the same tree (leaves holding one take a flagged slow path, so
//! triangle-only leaves pay nothing). Traversal: fixed-size uninitialised stack (no
//! allocation), nearest child first, far children culled on pop against the closest hit, per-ray
//! inverse direction and, per axis, the near side of the boxes chosen by index (one loop for
//! all octants: eight monomorphised copies cost 11 % of cornell_box's paths/s in instruction
//! cache misses, interleaved A/B 1.108, 95 % 1.051–1.168), pbrt's robust slab test
//! (far distance × (1 + 2γ₃)), and the watertight triangle test of Woop et al. 2013.
//! The 8-wide collapse was chosen by measurement over binary (64-byte sibling pairs, i.e. two
//! 32-byte nodes per cache line), 4- and 16-wide layouts; see [`bvh`].
//!
//! # Motion blur: two levels, entered only by animated shapes
//! A shape with a keyed `to_world` ([`Shape::animated`]) keeps its geometry in object space.
//! * Static shapes stay exactly as before, in world space in the world BVH (no time in the
//!   node format, no per-ray branch on time): a scene without animated shapes runs the same
//!   code as before motion blur existed, behind one predictable `instances.is_empty()` test.
//! * Each animated shape is an **instance**: its own BVH, built once in object space by the
//!   same builder, and a world box swept over all times ([`crate::anim::AnimatedTransform::
//!   motion_bounds`], conservative between keys for rotation).
//! * A ray tests each instance's swept box; on a hit it interpolates the transform at
//!   `ray.time`, moves to object space (an affine map keeps `t`), traverses the object BVH
//!   with the closest `t` so far, and the shape maps the hit back to world space
//!   ([`Shape::compute_surface_interaction`]).
//! * The instances form a list, not a tree: the scenes this renderer is for move a few
//!   objects, and a list costs one box test each. A scene with many moving objects would want
//!   the instances as primitives of the world BVH (an `INSTANCE` leaf kind in the cold path
//!   next to spheres and disks), which the builder's indexed entry point already allows.
//! * Deforming meshes (per-vertex keyframes) would store per-node boxes at K time samples and
//!   lerp them at `ray.time` (Psychopath's scheme) in a separate BVH type; not needed yet.

pub mod bvh;

pub use bvh::{BuildParams, Bvh, BvhStats};

use crate::anim::AnimatedTransform;
use crate::geometry::{Aabb, Ray, Vec3, gamma};
use crate::shape::{PreliminaryIntersection, Shape, SurfaceInteraction, to_object_ray};

/// The immutable, traceable geometry of a scene: its shapes and their BVH. `Sync`.
pub struct Aggregate {
    shapes: Vec<Shape>,
    /// The static shapes, in world space.
    bvh: Bvh,
    /// The animated shapes (see *Motion blur* above).
    instances: Vec<Instance>,
    bounds: Aabb,
    /// Wall-clock seconds [`Aggregate::with_params`] took (all BVHs), for `render --stats`.
    build_seconds: f64,
    /// Spawned rays leave hits at least Mitsuba 3's fixed offset away
    /// ([`Aggregate::use_mitsuba_ray_offset`]); false (the default): the hit's own error bound.
    mitsuba_ray_offset: bool,
}

/// Mitsuba 3's `math::RayEpsilon<float>` (`Epsilon · 1500`, Epsilon = 2⁻²⁴): a spawned ray's origin
/// is moved `(1 + max|p|) · RAY_EPSILON` along the geometric normal (`Interaction::offset_p`).
pub const MITSUBA_RAY_EPSILON: f32 = 1500.0 / 16_777_216.0;

/// An animated shape: its object-space BVH and its world bounds over all times.
struct Instance {
    shape: u32,
    bounds: Aabb,
    bvh: Bvh,
}

impl Aggregate {
    /// Build the BVH over all shapes (in parallel on the rayon pool).
    pub fn new(shapes: Vec<Shape>) -> Aggregate {
        Self::with_params(shapes, &BuildParams::default())
    }

    /// [`Aggregate::new`] with explicit BVH build settings (for tuning and benchmarks).
    pub fn with_params(shapes: Vec<Shape>, params: &BuildParams) -> Aggregate {
        let t0 = std::time::Instant::now();
        type Indexed<'a> = Vec<(u32, &'a Shape)>;
        let (moving, fixed): (Indexed, Indexed) =
            (0..).zip(&shapes).partition(|(_, s)| s.motion().is_some());
        let bvh = Bvh::build_indexed(&fixed, params);
        let instances: Vec<Instance> = moving
            .iter()
            .map(|&(i, s)| Instance {
                shape: i,
                bounds: s.bounds(),
                bvh: Bvh::build_indexed(&[(i, s)], params),
            })
            .collect();
        let bounds = instances
            .iter()
            .fold(bvh.bounds(), |b, inst| b.union(inst.bounds));
        Aggregate {
            shapes,
            bvh,
            instances,
            bounds,
            build_seconds: t0.elapsed().as_secs_f64(),
            mitsuba_ray_offset: false,
        }
    }

    /// Spawn rays as Mitsuba 3 does, at least `(1 + max|p|) · MITSUBA_RAY_EPSILON` off the
    /// surface, instead of at the hit's own floating-point error bound (a few ulps of `p`): for the
    /// comparison with Mitsuba's references only (`crate::validation`). Mitsuba's fixed offset
    /// moves the hard edges its rays resolve — a shadow boundary lies where the shadow ray from a
    /// point raised by the offset grazes the occluder, shifted by about offset · cot(elevation) —
    /// and at the references' precision that shows: on seed_case1 (4096 spp against a
    /// 16,384-spp reference) the mirror sphere's shadow boundary differed by ±0.5–0.7 % in 8×8
    /// blocks (5–6σ, χ²/B 1.07–1.19), and with the offset emulated χ²/B is 0.90–0.96.
    pub fn use_mitsuba_ray_offset(&mut self) {
        self.mitsuba_ray_offset = true;
    }

    /// Closest hit with `0 < t < t_max`, with its surface data.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<SurfaceInteraction> {
        let hit = if self.instances.is_empty() {
            let raw = self.bvh.intersect_raw(ray, t_max)?;
            self.bvh.preliminary(&raw)
        } else {
            self.intersect_with_instances(ray, t_max)?
        };
        let mut its = self.shapes[hit.shape as usize].compute_surface_interaction(ray, &hit);
        if self.mitsuba_ray_offset {
            its.offset = its
                .offset
                .max((1.0 + its.p.abs().max_element()) * MITSUBA_RAY_EPSILON);
        }
        Some(its)
    }

    /// Closest hit with `0 < t < t_max`, without surface data. For an animated shape the hit's
    /// barycentrics and `tri` are in its object space at `ray.time`.
    #[inline]
    pub fn intersect_preliminary(&self, ray: &Ray, t_max: f32) -> Option<PreliminaryIntersection> {
        if self.instances.is_empty() {
            self.bvh.intersect(ray, t_max)
        } else {
            self.intersect_with_instances(ray, t_max)
        }
    }

    /// Whether anything is hit with `0 < t < t_max` (any hit, early exit).
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        if self.bvh.occluded(ray, t_max) {
            return true;
        }
        if self.instances.is_empty() {
            return false;
        }
        let inv_d = safe_recip(ray.d);
        self.instances.iter().any(|inst| {
            hits_box(&inst.bounds, ray.o, inv_d, t_max) && {
                let local = to_object_ray(&self.motion_of(inst).at_or_nearest(ray.time), ray);
                inst.bvh.occluded(&local, t_max)
            }
        })
    }

    #[cold]
    fn intersect_with_instances(&self, ray: &Ray, t_max: f32) -> Option<PreliminaryIntersection> {
        let mut best = self.bvh.intersect(ray, t_max);
        let mut closest = best.map_or(t_max, |h| h.t);
        let inv_d = safe_recip(ray.d);
        for inst in &self.instances {
            if !hits_box(&inst.bounds, ray.o, inv_d, closest) {
                continue;
            }
            let local = to_object_ray(&self.motion_of(inst).at_or_nearest(ray.time), ray);
            if let Some(h) = inst.bvh.intersect(&local, closest) {
                closest = h.t;
                best = Some(h);
            }
        }
        best
    }

    fn motion_of(&self, inst: &Instance) -> &AnimatedTransform {
        self.shapes[inst.shape as usize]
            .motion()
            .expect("instances are the animated shapes")
    }

    #[inline]
    pub fn shape(&self, i: u32) -> &Shape {
        &self.shapes[i as usize]
    }

    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Bounds of all shapes at all times (empty for an empty scene).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The world BVH of the static shapes.
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Wall-clock seconds the build took: the world BVH and every instance's.
    pub fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Number of animated shapes (instances).
    pub fn instance_count(&self) -> usize {
        self.instances.len()
    }
}

/// `1/d` with zero components as ±`f32::MAX`, so that `0 · inv` is 0, never NaN.
#[inline]
fn safe_recip(d: Vec3) -> Vec3 {
    let inv = d.recip();
    Vec3::select(
        inv.is_finite_mask(),
        inv,
        Vec3::splat(f32::MAX).copysign(inv),
    )
}

/// Whether the ray `o + t d` (`inv_d = 1/d`) meets `b` within `[0, t_max)`: the slab test with
/// pbrt's robust far distance (× (1 + 2γ₃)), as the BVH's own.
#[inline]
fn hits_box(b: &Aabb, o: Vec3, inv_d: Vec3, t_max: f32) -> bool {
    let t0 = (b.min - o) * inv_d;
    let t1 = (b.max - o) * inv_d;
    let tn = t0.min(t1).max_element().max(0.0);
    let tf = t0.max(t1).min_element() * (1.0 + 2.0 * gamma(3));
    tn <= tf.min(t_max)
}

#[cfg(test)]
mod tests;
