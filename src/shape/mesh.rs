//! Triangle meshes: plain flat arrays in world space (a triangle is `(mesh, index)`), Mitsuba's built-in
//! `rectangle` and `cube`, and the area distribution used to sample them.

use super::{
    PositionSample, PreliminaryIntersection, Primitive, ShapeError, ShapeType, SurfaceInteraction,
};
use crate::geometry::{Aabb, Ray, Transform, length_any, normalize_any};
use crate::sampling::warp;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// A triangle mesh in world space. Counter-clockwise triangles face the viewer
/// (geometric normal `(p1−p0)×(p2−p0)`). `normals` and `uvs` have one entry per position.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    pub uvs: Option<Vec<Vec2>>,
    pub indices: Vec<[u32; 3]>,
    pub flip_normals: bool,
}

/// Mitsuba's `obj`/`ply` parameters (see the table in [`crate::shape`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshOptions {
    pub to_world: Transform,
    pub face_normals: bool,
    pub flip_normals: bool,
    pub flip_tex_coords: bool,
}

impl MeshOptions {
    /// Mitsuba's `obj` defaults (`flip_tex_coords = true`).
    pub const OBJ: MeshOptions = MeshOptions {
        to_world: Transform::IDENTITY,
        face_normals: false,
        flip_normals: false,
        flip_tex_coords: true,
    };
    /// Mitsuba's `ply` defaults (`flip_tex_coords = false`).
    pub const PLY: MeshOptions = MeshOptions {
        flip_tex_coords: false,
        ..Self::OBJ
    };
}

/// Angle between two unit vectors, accurate near 0 and π (Mitsuba's `unit_angle`).
#[inline]
fn unit_angle(a: Vec3, b: Vec3) -> f32 {
    if a.dot(b) < 0.0 {
        PI - 2.0 * ((a + b).length() * 0.5).min(1.0).asin()
    } else {
        2.0 * ((a - b).length() * 0.5).min(1.0).asin()
    }
}

impl Mesh {
    /// Mitsuba's `rectangle`: [−1,1]² at z = 0, two triangles `(1,2,0)`, `(1,3,2)` over the
    /// vertices `(−1,−1), (1,−1), (−1,1), (1,1)` with uv `(0,0), (1,0), (0,1), (1,1)`, and vertex
    /// normals `normalize(to_world.normal(+z))`.
    pub fn rectangle(to_world: &Transform) -> Mesh {
        let n = normalize_any(to_world.normal(Vec3::Z));
        let mut positions = Vec::with_capacity(4);
        let mut uvs = Vec::with_capacity(4);
        for i in 0..4u32 {
            let (xf, yf) = ((i & 1) as f32, ((i & 2) >> 1) as f32);
            positions.push(to_world.point(Vec3::new(2.0 * xf - 1.0, 2.0 * yf - 1.0, 0.0)));
            uvs.push(Vec2::new(xf, yf));
        }
        Mesh {
            positions,
            normals: Some(vec![n; 4]),
            uvs: Some(uvs),
            indices: vec![[1, 2, 0], [1, 3, 2]],
            flip_normals: false,
        }
    }

    /// Mitsuba's `cube`: [−1,1]³ with 24 vertices (4 per face), flat outward per-face normals
    /// (transformed by the inverse transpose), per-face uvs, 12 triangles; in Mitsuba's order.
    pub fn cube(to_world: &Transform) -> Mesh {
        const V: [[f32; 3]; 24] = [
            [1., -1., -1.],
            [1., -1., 1.],
            [-1., -1., 1.],
            [-1., -1., -1.],
            [1., 1., -1.],
            [-1., 1., -1.],
            [-1., 1., 1.],
            [1., 1., 1.],
            [1., -1., -1.],
            [1., 1., -1.],
            [1., 1., 1.],
            [1., -1., 1.],
            [1., -1., 1.],
            [1., 1., 1.],
            [-1., 1., 1.],
            [-1., -1., 1.],
            [-1., -1., 1.],
            [-1., 1., 1.],
            [-1., 1., -1.],
            [-1., -1., -1.],
            [1., 1., -1.],
            [1., -1., -1.],
            [-1., -1., -1.],
            [-1., 1., -1.],
        ];
        const N: [[f32; 3]; 6] = [
            [0., -1., 0.],
            [0., 1., 0.],
            [1., 0., 0.],
            [0., 0., 1.],
            [-1., 0., 0.],
            [0., 0., -1.],
        ];
        const UV: [[f32; 2]; 4] = [[0., 1.], [1., 1.], [1., 0.], [0., 0.]];
        let positions = V.iter().map(|&p| to_world.point(Vec3::from(p))).collect();
        let normals = (0..24)
            .map(|i| normalize_any(to_world.normal(Vec3::from(N[i / 4]))))
            .collect();
        let uvs = (0..24).map(|i| Vec2::from(UV[i % 4])).collect();
        let indices = (0..6u32)
            .flat_map(|f| {
                let b = 4 * f;
                [[b, b + 1, b + 2], [b + 3, b, b + 2]]
            })
            .collect();
        Mesh {
            positions,
            normals: Some(normals),
            uvs: Some(uvs),
            indices,
            flip_normals: false,
        }
    }

    /// Apply `t`: positions as points, normals by the inverse transpose, renormalised.
    /// (Like Mitsuba, a mirroring transform is not compensated: it flips the geometric normal.)
    pub fn transform(&mut self, t: &Transform) {
        if t.is_identity() {
            return;
        }
        for p in &mut self.positions {
            *p = t.point(*p);
        }
        if let Some(ns) = &mut self.normals {
            for n in ns.iter_mut() {
                *n = normalize_any(t.normal(*n));
            }
        }
    }

    /// Smooth vertex normals, each the sum of the unit normals of the incident faces weighted by
    /// the face's angle at the vertex (Thürmer & Wüthrich 1998), as Mitsuba's
    /// `recompute_vertex_normals`; degenerate faces contribute nothing, and a vertex whose sum
    /// vanishes gets Mitsuba's placeholder `(1, 0, 0)`.
    pub fn compute_vertex_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for f in &self.indices {
            let [i0, i1, i2] = f.map(|i| i as usize);
            let (Some(&v0), Some(&v1), Some(&v2)) = (
                self.positions.get(i0),
                self.positions.get(i1),
                self.positions.get(i2),
            ) else {
                continue; // invalid index: `validate` reports it
            };
            let n = (v1 - v0).cross(v2 - v0);
            let len2 = n.length_squared();
            let n = if len2.is_finite() && len2 >= f32::MIN_POSITIVE {
                n / len2.sqrt()
            } else {
                // |n|² under- or overflowed: a triangle of extreme size, not a degenerate one.
                normalize_any(n)
            };
            if n == Vec3::ZERO || !n.is_finite() {
                continue;
            }
            let v = [v0, v1, v2];
            for j in 0..3 {
                let a = normalize_any(v[(j + 1) % 3] - v[j]);
                let b = normalize_any(v[(j + 2) % 3] - v[j]);
                acc[f[j] as usize] += n * unit_angle(a, b);
            }
        }
        for n in &mut acc {
            let len = n.length();
            *n = if len != 0.0 && len.is_finite() {
                *n / len
            } else {
                Vec3::X
            };
        }
        self.normals = Some(acc);
    }

    /// Mitsuba's load-time processing, given the data as read from a file (normals as in the
    /// file, or `None`): apply `to_world`, drop or compute vertex normals, set `flip_normals`.
    pub fn apply_options(&mut self, opts: &MeshOptions) {
        if opts.face_normals {
            self.normals = None;
        }
        self.transform(&opts.to_world);
        if !opts.face_normals && self.normals.is_none() {
            self.compute_vertex_normals();
        }
        self.flip_normals = opts.flip_normals;
    }

    pub fn bounds(&self) -> Aabb {
        self.positions.iter().fold(Aabb::EMPTY, |b, &p| b.grow(p))
    }

    /// No vertex normals, or every vertex normal of every non-degenerate triangle within about
    /// 0.06° of the triangle's geometric normal `normalize((p1−p0)×(p2−p0))` (cos ≥ 1 − 2⁻²¹, the
    /// resolution of an f32 dot product near 1): what `rectangle` and `cube` carry after any
    /// `to_world`, and flat-shaded files. Interpolating such normals only adds rounding.
    pub fn normals_are_flat(&self) -> bool {
        let Some(ns) = &self.normals else {
            return true;
        };
        self.indices.iter().all(|&[i0, i1, i2]| {
            let [i0, i1, i2] = [i0, i1, i2].map(|i| i as usize);
            let ng = normalize_any(
                (self.positions[i1] - self.positions[i0])
                    .cross(self.positions[i2] - self.positions[i0]),
            );
            ng == Vec3::ZERO
                || [i0, i1, i2]
                    .iter()
                    .all(|&i| ns[i].dot(ng) >= 1.0 - 1.0 / (1 << 21) as f32)
        })
    }

    /// `Err(reason)` unless the mesh can be traced and sampled safely: at least one triangle,
    /// finite positions, indices in range, attribute arrays of the right length, finite
    /// non-zero normals and finite uvs.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if self.indices.is_empty() {
            return Err("mesh has no triangles".into());
        }
        if n > u32::MAX as usize || self.indices.len() > u32::MAX as usize {
            return Err("mesh too large (more than 2³² vertices or triangles)".into());
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(format!(
                "vertex {i} has a non-finite position {:?}",
                self.positions[i]
            ));
        }
        for (f, tri) in self.indices.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(format!(
                    "triangle {f} references vertex {i}, but there are {n}"
                ));
            }
        }
        if let Some(ns) = &self.normals {
            if ns.len() != n {
                return Err(format!("{} normals for {n} vertices", ns.len()));
            }
            if let Some(i) = ns
                .iter()
                .position(|v| !v.is_finite() || v.length_squared() == 0.0)
            {
                return Err(format!("vertex {i} has an invalid normal {:?}", ns[i]));
            }
        }
        if let Some(uvs) = &self.uvs {
            if uvs.len() != n {
                return Err(format!("{} uvs for {n} vertices", uvs.len()));
            }
            if let Some(i) = uvs.iter().position(|v| !v.is_finite()) {
                return Err(format!("vertex {i} has a non-finite uv {:?}", uvs[i]));
            }
        }
        Ok(())
    }

    /// Whether the mesh is the closed, consistently wound boundary of a solid, and which way
    /// its winding normals `(p1−p0)×(p2−p0)` point: `Some(true)` outward, `Some(false)`
    /// inward, `None` when it bounds no solid (open, non-manifold, inconsistently wound, a
    /// degenerate face, or components wound opposite ways).
    ///
    /// Vertices are welded by exact position (meshes duplicate them at uv and normal seams);
    /// then every edge must join exactly two faces, which traverse it in opposite directions
    /// (an orientable closed 2-manifold), and each edge-connected component's signed volume
    /// `Σ p0·(p1×p2)/6` (Gauss; positive when the normals point outward) must have the sign
    /// of every other's, clear of rounding. A ray leaving such a surface into the solid (the side its normal
    /// points away from, for `Some(true)`) must cross the surface again before reaching any
    /// point outside the solid. Cost: sorting 3 edges per face (about 16 bytes each, freed
    /// on return).
    pub fn closed_orientation(&self) -> Option<bool> {
        let n = self.indices.len();
        if !(4..1 << 31).contains(&n) {
            return None;
        }
        // Weld: each vertex's canonical id, the first vertex with its exact position (+0.0
        // added so that −0 and +0 weld).
        let key = |i: u32| {
            let p = self.positions[i as usize] + Vec3::ZERO;
            (p.x.to_bits(), p.y.to_bits(), p.z.to_bits())
        };
        let mut order: Vec<u32> = (0..self.positions.len() as u32).collect();
        order.sort_unstable_by_key(|&i| key(i));
        let mut canon = vec![0u32; self.positions.len()];
        for w in 0..order.len() {
            let i = order[w];
            canon[i as usize] = if w > 0 && key(order[w - 1]) == key(i) {
                canon[order[w - 1] as usize]
            } else {
                i
            };
        }
        // Undirected edges with their direction and face.
        let mut edges: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * n);
        for (f, tri) in self.indices.iter().enumerate() {
            let v = tri.map(|i| canon[i as usize]);
            if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
                return None;
            }
            for k in 0..3 {
                let (a, b) = (v[k], v[(k + 1) % 3]);
                // The face index with the direction in its lowest bit.
                edges.push((a.min(b), a.max(b), ((f as u32) << 1) | (a < b) as u32));
            }
        }
        edges.sort_unstable();
        // Union–find over faces joined by an edge.
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let up = parent[parent[x as usize] as usize];
                parent[x as usize] = up;
                x = up;
            }
            x
        }
        // Sorted, an edge's entries are adjacent: exactly two per edge, opposite directions.
        let mut k = 0;
        while k < edges.len() {
            let e0 = edges[k];
            let same = |e: &(u32, u32, u32)| (e.0, e.1) == (e0.0, e0.1);
            let Some(e1) = edges.get(k + 1).filter(|e| same(e)) else {
                return None;
            };
            if (e0.2 & 1) == (e1.2 & 1) || edges.get(k + 2).is_some_and(same) {
                return None;
            }
            let (a, b) = (find(&mut parent, e0.2 >> 1), find(&mut parent, e1.2 >> 1));
            parent[a as usize] = b;
            k += 2;
        }
        // Each component's volume about a point of its own (the first vertex of its root
        // face: the sum is the same about any point, and near the solid it does not cancel
        // for a small solid far from the origin), with the sum of the terms' magnitudes: a
        // volume within rounding of zero decides nothing.
        let mut volume = vec![(0.0f64, 0.0f64); n];
        for f in 0..n {
            let root = find(&mut parent, f as u32) as usize;
            let o = self.triangle(root)[0].as_dvec3();
            let [p0, p1, p2] = self.triangle(f).map(|p| p.as_dvec3() - o);
            let term = p0.dot(p1.cross(p2));
            volume[root].0 += term;
            volume[root].1 += term.abs();
        }
        let mut sign = 0.0f64;
        for f in 0..n {
            if parent[f] == f as u32 {
                let (v, magnitude) = volume[f];
                if v.abs() <= 1e-9 * magnitude || v * sign < 0.0 {
                    return None;
                }
                sign = v;
            }
        }
        Some(sign > 0.0)
    }

    #[inline]
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        self.indices[i].map(|k| self.positions[k as usize])
    }

    pub fn triangle_area(&self, i: usize) -> f32 {
        let [p0, p1, p2] = self.triangle(i);
        0.5 * length_any((p1 - p0).cross(p2 - p0))
    }

    /// Uniform point by area (Mitsuba's `Mesh::sample_position`): `u.y` picks a triangle from
    /// the area CDF and is then reused; `n` is the interpolated vertex normal if any. A mesh
    /// that is one [`Parallelogram`] maps `u` onto it directly (Mitsuba's `rectangle`).
    pub(crate) fn sample_area(&self, cdf: &AreaCdf, u: Vec2) -> PositionSample {
        if let Some(q) = &cdf.parallelogram {
            let (p, uv) = q.at(u);
            let ng = if self.flip_normals { -q.ng } else { q.ng };
            return PositionSample {
                p,
                n: ng,
                ng,
                uv,
                pdf: cdf.inv_total,
            };
        }
        let (f, uy) = cdf.sample_reuse(u.y);
        let [i0, i1, i2] = self.indices[f].map(|i| i as usize);
        let (p0, p1, p2) = (self.positions[i0], self.positions[i1], self.positions[i2]);
        let (e0, e1) = (p1 - p0, p2 - p0);
        let b = warp::square_to_uniform_triangle(Vec2::new(u.x, uy));
        let b0 = 1.0 - b.x - b.y;
        let p = p0 + e0 * b.x + e1 * b.y;
        let uv = match &self.uvs {
            Some(t) => t[i0] * b0 + t[i1] * b.x + t[i2] * b.y,
            None => b,
        };
        let mut ng = normalize_any(e0.cross(e1));
        let mut n = match self.normals.as_ref().filter(|_| !cdf.flat) {
            Some(ns) => {
                let n = (ns[i0] * b0 + ns[i1] * b.x + ns[i2] * b.y).normalize_or_zero();
                if n == Vec3::ZERO { ng } else { n }
            }
            None => ng,
        };
        if self.flip_normals {
            ng = -ng;
            n = -n;
        }
        PositionSample {
            p,
            n,
            ng,
            uv,
            pdf: cdf.inv_total,
        }
    }
}

/// Cumulative distribution of triangle areas, normalised (`cdf[0] = 0`, `cdf[n] = 1`), and
/// whether the mesh's vertex normals can be ignored.
#[derive(Clone, Debug)]
pub struct AreaCdf {
    cdf: Vec<f32>,
    pub total: f64,
    pub inv_total: f32,
    /// The mesh has no vertex normals, or each equals its triangles' geometric normal to f32
    /// precision ([`Mesh::normals_are_flat`]: `rectangle`, `cube`, flat-shaded OBJ/PLY): hits and
    /// samples then take the geometric normal as shading normal and skip the interpolation.
    pub flat: bool,
    /// The mesh is one parallelogram (a `rectangle`, a quad), sampled in one affine step.
    pub parallelogram: Option<Parallelogram>,
}

/// A flat mesh of two triangles that tile the parallelogram `p0 + s·es + t·et`, (s, t) ∈ [0, 1]²,
/// wound alike, with vertex uvs affine over it (`uv0 + s·uv_s + t·uv_t`): a `rectangle`, or a quad
/// from a file. Sampled as Mitsuba samples its `rectangle` (`p = to_world(2u − 1)`, `uv = u`):
/// `(s, t) = u`, instead of a triangle picked by `u.y` and a triangle warp. The density is the
/// same uniform 1/A, and a hit at the sampled point reports the sampled uv and normal, since
/// both triangles interpolate the same affine uv and share the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parallelogram {
    p0: Vec3,
    es: Vec3,
    et: Vec3,
    uv0: Vec2,
    uv_s: Vec2,
    uv_t: Vec2,
    /// Unit geometric normal, `es × et` (both triangles' winding), before `flip_normals`.
    ng: Vec3,
}

impl Parallelogram {
    /// The parallelogram `mesh` is, if it is one: two triangles sharing an edge (by vertex
    /// index) and wound alike, whose fourth corner closes the parallelogram in position and in
    /// uv to within rounding (1e-5 of the coordinates' magnitude), with uvs and flat normals.
    pub fn of(mesh: &Mesh, flat: bool) -> Option<Self> {
        let [a, b]: [[u32; 3]; 2] = mesh.indices.as_slice().try_into().ok()?;
        let uvs = mesh.uvs.as_ref()?;
        if !flat {
            return None;
        }
        // The vertex of a triangle that the other lacks (exactly one: they share an edge).
        let lone = |t: [u32; 3], o: [u32; 3]| {
            let mut it = (0..3).filter(|&k| !o.contains(&t[k]));
            match (it.next(), it.next()) {
                (Some(k), None) => Some(k),
                _ => None,
            }
        };
        let (ka, kb) = (lone(a, b)?, lone(b, a)?);
        // a = (o1, c1, c2) in its winding; b must be (o2, c2, c1) to face the same way.
        let (o1, c1, c2) = (a[ka], a[(ka + 1) % 3], a[(ka + 2) % 3]);
        let o2 = b[kb];
        if (b[(kb + 1) % 3], b[(kb + 2) % 3]) != (c2, c1) {
            return None;
        }
        let closes = |v: [Vec3; 4]| {
            let scale = v.iter().fold(0.0f32, |m, p| m.max(p.abs().max_element()));
            (v[3] - (v[1] + v[2] - v[0])).abs().max_element() <= 1e-5 * scale
        };
        let [po1, pc1, pc2, po2] = [o1, c1, c2, o2].map(|i| mesh.positions[i as usize]);
        let [to1, tc1, tc2, to2] = [o1, c1, c2, o2].map(|i| uvs[i as usize].extend(0.0));
        if !closes([po1, pc1, pc2, po2]) || !closes([to1, tc1, tc2, to2]) {
            return None;
        }
        let (es, et) = (pc1 - po1, pc2 - po1);
        let ng = normalize_any(es.cross(et));
        (ng != Vec3::ZERO).then_some(Parallelogram {
            p0: po1,
            es,
            et,
            uv0: to1.truncate(),
            uv_s: (tc1 - to1).truncate(),
            uv_t: (tc2 - to1).truncate(),
            ng,
        })
    }

    /// The point and uv at parallelogram coordinates `u`.
    #[inline]
    pub fn at(&self, u: Vec2) -> (Vec3, Vec2) {
        (
            self.p0 + self.es * u.x + self.et * u.y,
            self.uv0 + self.uv_s * u.x + self.uv_t * u.y,
        )
    }
}

impl AreaCdf {
    pub fn new(mesh: &Mesh) -> Self {
        let n = mesh.indices.len();
        let mut cdf = Vec::with_capacity(n + 1);
        cdf.push(0.0f32);
        let mut acc = 0.0f64;
        let mut running = Vec::with_capacity(n);
        for i in 0..n {
            acc += mesh.triangle_area(i) as f64;
            running.push(acc);
        }
        let total = acc;
        if total > 0.0 {
            cdf.extend(running.iter().map(|&a| (a / total) as f32));
            cdf[n] = 1.0;
        }
        let flat = mesh.normals_are_flat();
        AreaCdf {
            cdf,
            total,
            inv_total: (1.0 / total) as f32,
            flat,
            parallelogram: Parallelogram::of(mesh, flat),
        }
    }

    /// Triangle `i` with `cdf[i] ≤ u < cdf[i+1]` (never a zero-area one), and `u` rescaled to
    /// [0, 1) within it.
    #[inline]
    pub fn sample_reuse(&self, u: f32) -> (usize, f32) {
        let n = self.cdf.len() - 1;
        let i = self.cdf[1..].partition_point(|&c| c <= u).min(n - 1);
        let (lo, hi) = (self.cdf[i], self.cdf[i + 1]);
        let r = ((u - lo) / (hi - lo)).clamp(0.0, 1.0 - f32::EPSILON / 2.0);
        (i, if r.is_finite() { r } else { 0.0 })
    }
}

impl ShapeType for Mesh {
    type Cache = AreaCdf;

    fn prepare(&self) -> Result<(AreaCdf, f32, Aabb), ShapeError> {
        self.validate().map_err(ShapeError::InvalidMesh)?;
        let cdf = AreaCdf::new(self);
        if !cdf.total.is_finite() {
            return Err(ShapeError::InvalidMesh(
                "its surface area overflows 32-bit floats (a triangle's edges longer than about 4e9 make its area's square infinite)".into(),
            ));
        }
        if cdf.total <= 0.0 {
            return Err(ShapeError::InvalidMesh(
                "zero surface area (all triangles degenerate)".into(),
            ));
        }
        let area = cdf.total as f32;
        Ok((cdf, area, self.bounds()))
    }

    fn primitive_count(&self) -> usize {
        self.indices.len()
    }

    /// Triangle `i`; `None` when it is exactly degenerate (no ray can hit it).
    #[inline]
    fn primitive(&self, _: &AreaCdf, i: usize) -> Option<Primitive> {
        let [p0, p1, p2] = self.triangle(i);
        // Not exactly degenerate: |n|² > 0, or a non-zero n whose square underflows.
        let n = (p1 - p0).cross(p2 - p0);
        (n.length_squared() > 0.0 || (n.is_finite() && n != Vec3::ZERO))
            .then_some(Primitive::Triangle([p0, p1, p2]))
    }

    #[inline]
    fn surface_interaction(
        &self,
        cache: &AreaCdf,
        _ray: &Ray,
        hit: &PreliminaryIntersection,
        // A mesh's uv is a barycentric interpolation, and its ∂p/∂u derives from it.
        _uv: bool,
    ) -> SurfaceInteraction {
        let normals = self.normals.as_deref().filter(|_| !cache.flat);
        super::triangle::interaction(self, normals, hit.prim, hit.tri, hit.t, hit.b1, hit.b2)
    }

    /// A mesh's `uv` is interpolated whether wanted or not (no trigonometry to save).
    fn sample_position(&self, cdf: &AreaCdf, u: Vec2, _uv: bool) -> PositionSample {
        self.sample_area(cdf, u)
    }
}
