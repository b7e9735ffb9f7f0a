//! Tests of the shape module: intersection kernels, Mitsuba's built-in meshes, normals, file
//! parsing (and every class of malformed input), and the statistics of surface sampling.

use super::*;
use crate::geometry::{Mat4, Ray, Transform};
use crate::sampling::chi2::{self, Chi2Config, Discrete};
use crate::sampling::{Rng, warp};
use disk::DiskFrame;
use glam::{Vec3, Vec4};
use std::f32::consts::PI;
use triangle::TriRay;

/// The shapes of a test, intersected by testing every primitive they hand over (the same
/// intersectors the BVH uses) and shaded by the shape itself — the shape side of the
/// aggregate's contract, without the aggregate.
struct Shapes(Vec<Shape>);

impl Shapes {
    fn new(shapes: Vec<Shape>) -> Self {
        Shapes(shapes)
    }

    fn shape(&self, i: u32) -> &Shape {
        &self.0[i as usize]
    }

    fn preliminary(&self, ray: &Ray, t_max: f32) -> Option<PreliminaryIntersection> {
        let mut best: Option<PreliminaryIntersection> = None;
        for (si, s) in self.0.iter().enumerate() {
            // An animated shape's primitives are in object space, at the ray's time.
            let local = match s.motion() {
                Some(m) => to_object_ray(&m.at_or_nearest(ray.time), ray),
                None => *ray,
            };
            for i in 0..s.primitive_count() {
                let Some(prim) = s.primitive(i) else { continue };
                let closest = best.map_or(t_max, |b| b.t);
                if let Some((t, b1, b2)) = prim.intersect(local.o, local.d, closest) {
                    let tri = match prim {
                        Primitive::Triangle(v) => v,
                        _ => [Vec3::ZERO; 3],
                    };
                    best = Some(PreliminaryIntersection {
                        t,
                        b1,
                        b2,
                        shape: si as u32,
                        prim: i as u32,
                        tri,
                    });
                }
            }
        }
        best
    }

    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<SurfaceInteraction> {
        let hit = self.preliminary(ray, t_max)?;
        Some(self.shape(hit.shape).compute_surface_interaction(ray, &hit))
    }

    fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.preliminary(ray, t_max).is_some()
    }
}

fn approx(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn tf(m: Mat4) -> Transform {
    Transform::new(m).unwrap()
}

// ---------------------------------------------------------------------------------------------
// Ray–primitive kernels

#[test]
fn sphere_hits_from_outside_inside_and_grazing() {
    let c = Vec3::new(1.0, 2.0, 3.0);
    let r = 0.5;
    // Outside, towards the centre: near root.
    let o = c - Vec3::new(0.0, 0.0, 4.0);
    assert!(approx(
        Sphere::intersect(c, r, o, Vec3::Z, f32::INFINITY).unwrap(),
        3.5,
        1e-6
    ));
    // Unnormalised direction: t in units of d.
    assert!(approx(
        Sphere::intersect(c, r, o, 2.0 * Vec3::Z, f32::INFINITY).unwrap(),
        1.75,
        1e-6
    ));
    // t_max excludes it; behind the origin misses.
    assert!(Sphere::intersect(c, r, o, Vec3::Z, 3.4).is_none());
    assert!(Sphere::intersect(c, r, o, -Vec3::Z, f32::INFINITY).is_none());
    // From inside: the far root.
    let t = Sphere::intersect(c, r, c + Vec3::new(0.1, 0.0, 0.0), Vec3::X, f32::INFINITY).unwrap();
    assert!(approx(t, 0.4, 1e-6));
    // Grazing: just inside the silhouette hits, just outside misses.
    let d = Vec3::Z;
    assert!(
        Sphere::intersect(c, r, o + Vec3::new(r * 0.9999, 0.0, 0.0), d, f32::INFINITY).is_some()
    );
    assert!(
        Sphere::intersect(c, r, o + Vec3::new(r * 1.0001, 0.0, 0.0), d, f32::INFINITY).is_none()
    );
    // A distant, tiny sphere (cancellation-prone): hit at the right distance.
    let t = Sphere::intersect(
        Vec3::new(0.0, 0.0, 1e4),
        1e-2,
        Vec3::ZERO,
        Vec3::Z,
        f32::INFINITY,
    );
    assert!(approx(t.unwrap(), 1e4 - 1e-2, 1e-6));
}

#[test]
fn four_lane_triangle_test_equals_the_scalar_test_lane_by_lane() {
    // Random rays against packets of 4 triangles, with shared edges and vertices (exact-zero
    // edge functions), triangles through the origin, degenerate and far ones, at every t_max:
    // prefilter4 + finish4 (or intersect for the exact-zero lanes) must give the scalar
    // test's result bit for bit, and never drop a lane the scalar test hits.
    let mut rng = Rng::from_u64(11);
    let grid = |rng: &mut Rng| {
        Vec3::new(
            (rng.next_1d() * 4.0).floor() - 2.0,
            (rng.next_1d() * 4.0).floor() - 2.0,
            (rng.next_1d() * 4.0).floor() - 2.0,
        )
    };
    let (mut hits, mut zeros) = (0, 0);
    for case in 0..20_000 {
        let o = if case % 3 == 0 {
            grid(&mut rng)
        } else {
            Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 4.0 - 2.0
        };
        let target = if case % 5 == 0 {
            grid(&mut rng)
        } else {
            Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) - 0.5
        };
        let d = target - o;
        if d.length_squared() == 0.0 {
            continue;
        }
        let r = TriRay::new(o, d);
        let tris: Vec<[[f32; 3]; 3]> = (0..4)
            .map(|k| {
                let v = |rng: &mut Rng| {
                    if (case + k) % 2 == 0 {
                        grid(rng)
                    } else {
                        Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 3.0 - 1.5
                    }
                };
                let a = v(&mut rng);
                let b = if case % 17 == 0 { a } else { v(&mut rng) };
                [a.to_array(), b.to_array(), v(&mut rng).to_array()]
            })
            .collect();
        let mut p = [[Vec4::ZERO; 3]; 3];
        for (k, t) in tris.iter().enumerate() {
            for v in 0..3 {
                for a in 0..3 {
                    p[v][a][k] = t[v][a];
                }
            }
        }
        let t_max = [f32::INFINITY, 1.0, 0.5, 1e-3][case % 4];
        let valid = [0xF, 0x7, 0x1][case % 3];
        let q = r.prefilter4(&p, t_max, valid);
        assert_eq!(q.candidates & q.exact_zero, 0);
        for (k, t) in tris.iter().enumerate() {
            let scalar = r.intersect(&t[0], &t[1], &t[2], t_max);
            let bit = 1 << k;
            let four = if valid & bit == 0 {
                continue;
            } else if q.exact_zero & bit != 0 {
                zeros += 1;
                r.intersect(&t[0], &t[1], &t[2], t_max)
            } else if q.candidates & bit != 0 {
                r.finish4(&q, k, t_max, || *t)
            } else {
                None
            };
            let bits = |h: Option<(f32, f32, f32)>| h.map(|(a, b, c)| [a, b, c].map(f32::to_bits));
            assert_eq!(
                bits(four),
                bits(scalar),
                "case {case} lane {k}: {t:?} o {o} d {d}"
            );
            hits += scalar.is_some() as u32;
        }
    }
    assert!(
        hits > 2_000 && zeros > 100,
        "{hits} hits, {zeros} exact-zero lanes"
    );
}

#[test]
fn four_lane_sphere_roots_equal_the_scalar_test_lane_by_lane() {
    // Random rays against packets of 4 spheres: rays from outside, inside and on the surface
    // (a bounce's offset origin), through the centre (q = 0), tangent, missing, unnormalised
    // directions, tiny and huge radii; at every t_max the root `nearest_root` picks from
    // `roots4` must be `intersect`'s, bit for bit.
    let mut rng = Rng::from_u64(12);
    let v3 = |rng: &mut Rng, s: f32| {
        Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * (2.0 * s) - Vec3::splat(s)
    };
    let (mut hits, mut misses) = (0, 0);
    for case in 0..20_000 {
        let spheres: Vec<(Vec3, f32)> = (0..4)
            .map(|k| {
                let r = [1.0, 0.3, 1e-3, 50.0][(case + k) % 4] * (0.5 + rng.next_1d());
                (v3(&mut rng, 2.0), r)
            })
            .collect();
        let (c0, r0) = spheres[case % 4];
        let (o, d) = match case % 6 {
            // On the first sphere's surface, leaving it or entering it.
            0 => {
                let n = warp::square_to_uniform_sphere(rng.next_2d());
                (c0 + n * r0, v3(&mut rng, 1.0))
            }
            // Through the first sphere's centre, from its centre.
            1 => (c0, v3(&mut rng, 1.0)),
            // Aimed at the first sphere's centre from afar.
            2 => {
                let o = v3(&mut rng, 10.0);
                (o, (c0 - o) * (0.1 + rng.next_1d()))
            }
            _ => (v3(&mut rng, 3.0), v3(&mut rng, 1.0)),
        };
        if d.length_squared() == 0.0 {
            continue;
        }
        let c = [0, 1, 2].map(|a| Vec4::from_array([0, 1, 2, 3].map(|k| spheres[k].0[a])));
        let r = Vec4::from_array([0, 1, 2, 3].map(|k| spheres[k].1));
        let (meets, t0, t1) = Sphere::roots4(c, r, o, d);
        for t_max in [f32::INFINITY, 2.0, 0.5, 1e-4] {
            for (k, &(ck, rk)) in spheres.iter().enumerate() {
                let scalar = Sphere::intersect(ck, rk, o, d, t_max);
                let four = if meets & (1 << k) != 0 {
                    Sphere::nearest_root(t0[k], t1[k], t_max)
                } else {
                    None
                };
                assert_eq!(
                    four.map(f32::to_bits),
                    scalar.map(f32::to_bits),
                    "case {case} lane {k}: centre {ck} r {rk} o {o} d {d} t_max {t_max}"
                );
                if scalar.is_some() {
                    hits += 1
                } else {
                    misses += 1
                }
            }
        }
    }
    assert!(
        hits > 20_000 && misses > 20_000,
        "{hits} hits, {misses} misses"
    );
}

#[test]
fn triangle_watertight_hits_edges_and_grazing() {
    let (p0, p1, p2) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    let r = TriRay::new(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z);
    let (t, b1, b2) = r.intersect(&p0, &p1, &p2, f32::INFINITY).unwrap();
    assert!(approx(t, 1.0, 1e-6) && approx(b1, 0.25, 1e-6) && approx(b2, 0.25, 1e-6));
    // Back side is hit too (no culling), with the same barycentrics.
    let r = TriRay::new(Vec3::new(0.25, 0.25, -1.0), Vec3::Z);
    let (_, b1b, b2b) = r.intersect(&p0, &p1, &p2, f32::INFINITY).unwrap();
    assert!(approx(b1b, b1, 1e-6) && approx(b2b, b2, 1e-6));
    // Misses: outside, behind, beyond t_max, parallel to the plane.
    assert!(
        TriRay::new(Vec3::new(0.8, 0.8, 1.0), -Vec3::Z)
            .intersect(&p0, &p1, &p2, 10.0)
            .is_none()
    );
    assert!(
        TriRay::new(Vec3::new(0.2, 0.2, 1.0), Vec3::Z)
            .intersect(&p0, &p1, &p2, 10.0)
            .is_none()
    );
    assert!(
        TriRay::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z)
            .intersect(&p0, &p1, &p2, 0.99)
            .is_none()
    );
    assert!(
        TriRay::new(Vec3::new(-1.0, 0.2, 0.0), Vec3::X)
            .intersect(&p0, &p1, &p2, 10.0)
            .is_none()
    );
    // Watertight: a ray exactly through the shared diagonal of a quad hits at least one of the
    // two triangles, for many positions along it and odd directions.
    let q = [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let mut rng = Rng::from_u64(3);
    for _ in 0..2000 {
        let s = rng.next_1d();
        let on_edge = Vec3::new(s, s, 0.0); // diagonal from q[0] to q[2]
        let d = Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, -1.0).normalize();
        let o = on_edge - 3.0 * d;
        let r = TriRay::new(o, d);
        let a = r.intersect(&q[0], &q[1], &q[2], f32::INFINITY);
        let b = r.intersect(&q[0], &q[2], &q[3], f32::INFINITY);
        assert!(
            a.is_some() || b.is_some(),
            "ray slipped through the shared edge at s = {s}"
        );
    }
}

#[test]
fn disk_hits_and_rejects_non_uniform_scale() {
    let m = Mat4::from_translation(Vec3::new(0.0, 0.0, 2.0))
        * Mat4::from_rotation_x(PI)
        * Mat4::from_scale(Vec3::splat(0.5));
    let d = Disk::new(tf(m), false).unwrap();
    let f = d.frame().unwrap();
    assert!((f.n - -Vec3::Z).length() < 1e-6 && approx(f.radius, 0.5, 1e-6));
    let r2 = f.radius * f.radius;
    let t = DiskFrame::intersect(f.center, f.n, r2, Vec3::new(0.4, 0.0, 0.0), Vec3::Z, 10.0);
    assert!(approx(t.unwrap(), 2.0, 1e-6));
    assert!(
        DiskFrame::intersect(f.center, f.n, r2, Vec3::new(0.6, 0.0, 0.0), Vec3::Z, 10.0).is_none()
    );
    assert!(DiskFrame::intersect(f.center, f.n, r2, Vec3::ZERO, Vec3::X, 10.0).is_none());
    assert!(
        DiskFrame::intersect(f.center, f.n, r2, Vec3::new(0.1, 0.0, 3.0), Vec3::Z, 10.0).is_none()
    );
    // Non-uniform in-plane scale is an error; a z scale (Mitsuba's flip) is not.
    let e = Disk::new(tf(Mat4::from_scale(Vec3::new(1.0, 2.0, 1.0))), false).unwrap_err();
    assert_eq!(e, ShapeError::DiskNonUniformScale);
    assert!(Disk::new(tf(Mat4::from_scale(Vec3::new(2.0, 2.0, -1.0))), false).is_ok());
    // flip_normals flips ng and ns; uv = (r, φ/2π).
    let s = Shape::new(ShapeKind::Disk(
        Disk::new(Transform::IDENTITY, true).unwrap(),
    ))
    .unwrap();
    let g = Shapes::new(vec![s]);
    let it = g
        .intersect(&Ray::new(Vec3::new(0.0, 0.5, 1.0), -Vec3::Z), f32::INFINITY)
        .unwrap();
    assert_eq!(it.ng, -Vec3::Z);
    assert_eq!(it.ns, -Vec3::Z);
    assert!(approx(it.uv.x, 0.5, 1e-6) && approx(it.uv.y, 0.25, 1e-6));
    assert!(approx(g.shape(0).area(), PI, 1e-6));
}

#[test]
fn sphere_interaction_matches_mitsuba_conventions() {
    let s = Shape::sphere(Vec3::ZERO, 2.0, false).unwrap();
    let flipped = Shape::sphere(Vec3::new(10.0, 0.0, 0.0), 2.0, true).unwrap();
    let g = Shapes::new(vec![s, flipped]);
    let it = g
        .intersect(&Ray::new(Vec3::new(5.0, 0.0, 0.0), -Vec3::X), f32::INFINITY)
        .unwrap();
    assert_eq!(it.shape, 0);
    assert!((it.p - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6);
    assert!((it.ng - Vec3::X).length() < 1e-6 && it.ns == it.ng);
    // φ = 0, θ = π/2; dp/du = 2π r (−y, x, 0).
    assert!(approx(it.uv.x, 0.0, 1e-6) && approx(it.uv.y, 0.5, 1e-6));
    assert!((it.dpdu - Vec3::new(0.0, 4.0 * PI, 0.0)).length() < 1e-4);
    // From inside the flipped sphere: its normal points inward regardless of the ray side.
    let it = g
        .intersect(&Ray::new(Vec3::new(10.0, 0.0, 0.0), Vec3::Y), f32::INFINITY)
        .unwrap();
    assert_eq!(it.shape, 1);
    assert!((it.ng - -Vec3::Y).length() < 1e-6);
}

#[test]
fn a_shape_without_uv_changes_only_its_hits_uv() {
    // Spheres (plain, flipped, rotated) and a disk, hit from many rays: a hit on the shape made
    // `without_uv` is the hit on the shape itself bit for bit, but for uv = 0; a mesh keeps uv.
    let rot = Mat3::from_axis_angle(Vec3::new(0.3, 1.0, -0.2).normalize(), 0.7);
    let rotated = Shape::new(ShapeKind::Sphere(Sphere {
        center: Vec3::new(0.2, -0.1, 0.3),
        radius: 0.8,
        flip_normals: false,
        rotation: Some(rot),
    }))
    .unwrap();
    let disk = Shape::new(ShapeKind::Disk(
        Disk::new(tf(Mat4::from_rotation_x(0.4)), false).unwrap(),
    ))
    .unwrap();
    let shapes = [
        Shape::sphere(Vec3::ZERO, 1.0, false).unwrap(),
        Shape::sphere(Vec3::new(0.1, 0.0, -0.2), 1.3, true).unwrap(),
        rotated,
        disk,
        Shape::mesh(Mesh::rectangle(&Transform::IDENTITY)).unwrap(),
    ];
    let mut rng = Rng::from_u64(31);
    // Shape k's uv with it and without it: zero without, except the mesh's (k = 4), which keeps
    // it; the spheres and the disk need uv the test can see vanish.
    let uv_as_expected = |k: usize, with: Vec2, without: Vec2| {
        let expect = if k == 4 { with } else { Vec2::ZERO };
        assert_eq!(without, expect, "shape {k}");
        if k < 4 {
            assert_ne!(with, Vec2::ZERO, "shape {k}: the test needs points with uv");
        }
    };
    for (k, shape) in shapes.iter().enumerate() {
        let with = Shapes::new(vec![shape.clone()]);
        let without = Shapes::new(vec![shape.clone().without_uv()]);
        let mut hits = 0;
        for _ in 0..2000 {
            let o = warp::square_to_uniform_sphere(rng.next_2d()) * 3.0;
            let target = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) - 0.5;
            let ray = Ray::new(o, (target - o).normalize());
            let (Some(a), Some(b)) = (
                with.intersect(&ray, f32::INFINITY),
                without.intersect(&ray, f32::INFINITY),
            ) else {
                continue;
            };
            hits += 1;
            uv_as_expected(k, a.uv, b.uv);
            let rest = |i: &SurfaceInteraction| (i.t, i.p, i.ng, i.ns, i.dpdu, i.offset);
            assert_eq!(rest(&a), rest(&b), "shape {k}");
        }
        assert!(hits > 300, "shape {k}: {hits} hits");
        // Its samples likewise: by area, and by solid angle from outside and (spheres) inside.
        let (a, b) = (shape, &without.0[0]);
        for i in 0..500 {
            let u = rng.next_2d();
            let (pa, pb) = (a.sample_area(u), b.sample_area(u));
            uv_as_expected(k, pa.uv, pb.uv);
            assert_eq!((pa.p, pa.n, pa.ng, pa.pdf), (pb.p, pb.n, pb.ng, pb.pdf));
            let r = if i % 2 == 0 { 3.0 } else { 0.1 };
            let ref_p = warp::square_to_uniform_sphere(rng.next_2d()) * r;
            match (
                a.sample_direction(ref_p, 0.0, u),
                b.sample_direction(ref_p, 0.0, u),
            ) {
                (Some(da), Some(db)) => {
                    uv_as_expected(k, da.uv, db.uv);
                    let rest = |d: &DirectionSample| (d.p, d.n, d.ng, d.wi, d.dist, d.pdf);
                    assert_eq!(rest(&da), rest(&db), "shape {k}");
                }
                (None, None) => {}
                (x, y) => panic!("shape {k}: {x:?} / {y:?}"),
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Built-in meshes and normals

#[test]
fn rectangle_is_mitsubas_layout() {
    let m = Mesh::rectangle(&Transform::IDENTITY);
    let p: Vec<[f32; 3]> = m.positions.iter().map(|p| p.to_array()).collect();
    assert_eq!(
        p,
        vec![[-1., -1., 0.], [1., -1., 0.], [-1., 1., 0.], [1., 1., 0.]]
    );
    assert_eq!(m.indices, vec![[1, 2, 0], [1, 3, 2]]);
    let uv: Vec<[f32; 2]> = m
        .uvs
        .as_ref()
        .unwrap()
        .iter()
        .map(|v| v.to_array())
        .collect();
    assert_eq!(uv, vec![[0., 0.], [1., 0.], [0., 1.], [1., 1.]]);
    assert_eq!(m.normals.as_ref().unwrap(), &vec![Vec3::Z; 4]);
    for i in 0..2 {
        let [p0, p1, p2] = m.triangle(i);
        assert!(
            (p1 - p0)
                .cross(p2 - p0)
                .normalize()
                .abs_diff_eq(Vec3::Z, 1e-6)
        );
    }
    // Vertex normals go through the inverse transpose: shear keeps them perpendicular.
    let shear = Mat4::from_cols_array(&[
        1., 0., 0., 0., 0.7, 1., 0., 0., 0.3, 0., 2., 0., 0., 0., 0., 1.,
    ]);
    let m = Mesh::rectangle(&tf(shear));
    let n = m.normals.unwrap()[0];
    let [p0, p1, p2] = [m.positions[0], m.positions[1], m.positions[2]];
    assert!(n.dot(p1 - p0).abs() < 1e-6 && n.dot(p2 - p0).abs() < 1e-6);
    let s = Shape::mesh(Mesh::rectangle(&Transform::IDENTITY)).unwrap();
    assert!(approx(s.area(), 4.0, 1e-6));
}

#[test]
fn cube_is_mitsubas_layout() {
    let m = Mesh::cube(&Transform::IDENTITY);
    assert_eq!((m.positions.len(), m.indices.len()), (24, 12));
    assert_eq!(m.indices[0], [0, 1, 2]);
    assert_eq!(m.indices[1], [3, 0, 2]);
    assert_eq!(m.indices[11], [23, 20, 22]);
    assert_eq!(m.positions[7], Vec3::new(1.0, 1.0, 1.0));
    assert_eq!(m.uvs.as_ref().unwrap()[5], Vec2::new(1.0, 1.0));
    let ns = m.normals.as_ref().unwrap();
    for (f, tri) in m.indices.iter().enumerate() {
        let [p0, p1, p2] = m.triangle(f);
        let ng = (p1 - p0).cross(p2 - p0).normalize();
        // Outward, flat, and equal to the stored vertex normals.
        assert!(ng.dot(p0 + p1 + p2) > 0.0);
        for &i in tri {
            assert!(ns[i as usize].abs_diff_eq(ng, 1e-6), "face {f}");
        }
    }
    assert!(approx(Shape::mesh(m).unwrap().area(), 24.0, 1e-6));
}

#[test]
fn flat_vertex_normals_are_recognised_and_smooth_ones_kept() {
    let shear = Mat4::from_cols_array(&[
        1., 0., 0., 0., 0.7, 1., 0., 0., 0.3, 0., 2., 0., 0.1, -3., 5., 1.,
    ]);
    for t in [
        Transform::IDENTITY,
        tf(shear),
        tf(Mat4::from_scale(Vec3::splat(1e-6))),
    ] {
        assert!(Mesh::rectangle(&t).normals_are_flat());
        assert!(Mesh::cube(&t).normals_are_flat());
    }
    // A mirror flips the winding but not the inverse-transposed normals: they are opposite to
    // the geometric normal, so they are not dropped (the shading normal stays theirs).
    let mirror = tf(Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
    assert!(!Mesh::rectangle(&mirror).normals_are_flat());
    // Smooth normals of a shared-vertex cube deviate from every face's normal.
    let mut m = Mesh::cube(&Transform::IDENTITY);
    m.normals = None;
    assert!(m.normals_are_flat());
    let mut smooth = shared_vertex_cube();
    smooth.compute_vertex_normals();
    assert!(!smooth.normals_are_flat());
    // One vertex normal tilted by 0.1°: kept.
    let mut r = Mesh::rectangle(&Transform::IDENTITY);
    let a = 0.1f32.to_radians();
    r.normals.as_mut().unwrap()[2] = Vec3::new(a.sin(), 0.0, a.cos());
    assert!(!r.normals_are_flat());
    // A flat mesh shades with its geometric normal, hit and sample alike.
    let s = Shape::mesh(Mesh::rectangle(&tf(shear))).unwrap();
    let m = Mesh::rectangle(&tf(shear));
    let hit = PreliminaryIntersection {
        t: 1.0,
        b1: 0.3,
        b2: 0.2,
        shape: 0,
        prim: 1,
        tri: m.triangle(1),
    };
    let ray = Ray::new(Vec3::ZERO, Vec3::Z);
    let it = s.compute_surface_interaction(&ray, &hit);
    assert_eq!(it.ns, it.ng);
    let ps = s.sample_area(Vec2::new(0.3, 0.6));
    assert_eq!(ps.n, ps.ng);
}

/// The cube [−1, 1]³ with 8 shared corners and 12 triangles, outward, without normals.
fn shared_vertex_cube() -> Mesh {
    Mesh {
        positions: (0..8)
            .map(|i| {
                Vec3::new(
                    (i & 1) as f32 * 2.0 - 1.0,
                    ((i >> 1) & 1) as f32 * 2.0 - 1.0,
                    ((i >> 2) & 1) as f32 * 2.0 - 1.0,
                )
            })
            .collect(),
        indices: vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6], // z = −1, +1
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7], // y = −1, +1
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5], // x = −1, +1
        ],
        ..Default::default()
    }
}

#[test]
fn angle_weighted_normals_of_a_shared_vertex_cube() {
    // 8 shared corners, 12 triangles: a corner touches 1 or 2 triangles of each face, so only
    // angle weighting (each face contributes π/2) gives the symmetric (±1, ±1, ±1)/√3.
    let mut m = shared_vertex_cube();
    m.compute_vertex_normals();
    for (p, n) in m.positions.iter().zip(m.normals.as_ref().unwrap()) {
        assert!(n.abs_diff_eq(p.normalize(), 1e-6), "{p} → {n}");
    }
    // Under a non-uniform scale, normals computed after the transform (as Mitsuba) differ from
    // transformed ones; apply_options computes them after.
    let mut a = Mesh {
        normals: None,
        ..m.clone()
    };
    let s = tf(Mat4::from_scale(Vec3::new(3.0, 1.0, 1.0)));
    a.apply_options(&MeshOptions {
        to_world: s,
        ..MeshOptions::OBJ
    });
    let mut b = Mesh {
        normals: None,
        ..m.clone()
    };
    b.transform(&s);
    b.compute_vertex_normals();
    assert_eq!(a.normals, b.normals);
}

#[test]
fn mesh_interaction_interpolates_normals_and_uvs() {
    let mut m = Mesh::rectangle(&Transform::IDENTITY);
    m.normals = Some(vec![
        Vec3::new(-1.0, 0.0, 1.0).normalize(),
        Vec3::new(1.0, 0.0, 1.0).normalize(),
        Vec3::new(-1.0, 0.0, 1.0).normalize(),
        Vec3::new(1.0, 0.0, 1.0).normalize(),
    ]);
    m.flip_normals = true;
    let g = Shapes::new(vec![Shape::mesh(m).unwrap()]);
    let it = g
        .intersect(&Ray::new(Vec3::new(0.5, 0.2, 1.0), -Vec3::Z), 2.0)
        .unwrap();
    assert!((it.ng - -Vec3::Z).length() < 1e-6);
    let expect = -Vec3::new(0.5, 0.0, 1.0).normalize(); // halfway at x = 0.5
    assert!((it.ns - expect).length() < 1e-5, "{}", it.ns);
    assert!((it.uv - Vec2::new(0.75, 0.6)).length() < 1e-6);
    assert!((it.dpdu - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-5);
    assert!((it.p - Vec3::new(0.5, 0.2, 0.0)).length() < 1e-6 && approx(it.t, 1.0, 1e-6));
}

// ---------------------------------------------------------------------------------------------
// Re-intersection from an offset origin

#[derive(Clone, Copy, PartialEq)]
enum Rehit {
    /// A single plane: a ray leaving it can never hit it again.
    Never,
    /// Convex and curved: a ray leaving it inwards hits it again, but only after a chord.
    AfterChord,
    /// Anything else: only re-hitting the same triangle is a self-hit.
    OtherPrim,
}

/// Follow chains of rays spawned with `Intersection::spawn_origin` from hits on `shape` (the first hit
/// from outside, later ones from wherever the chain goes, inside included) and check that none
/// is a self-hit.
fn check_no_self_hit(shape: Shape, targets: &[Vec3], seed: u64, kind: Rehit) {
    let scale = shape.bounds().extent().max_element();
    let g = Shapes::new(vec![shape]);
    let mut rng = Rng::from_u64(seed);
    let mut hits = 0;
    for i in 0..2000 {
        let target = targets[i % targets.len()];
        let o = target + 3.0 * scale * warp::square_to_uniform_sphere(rng.next_2d());
        let Some(mut cur) = g.intersect(&Ray::new(o, target - o), f32::INFINITY) else {
            continue;
        };
        hits += 1;
        for _ in 0..6 {
            let d = warp::square_to_uniform_sphere(rng.next_2d());
            if d.dot(cur.ng).abs() < 0.05 {
                continue; // chords of grazing rays on a sphere are legitimately short
            }
            let o2 = cur.spawn_origin(d);
            if kind != Rehit::OtherPrim {
                assert!(
                    !g.occluded(&Ray::new(o2, d), 1e-3 * scale),
                    "occluded self-hit from {}",
                    cur.p
                );
            }
            let Some(h) = g.intersect(&Ray::new(o2, d), f32::INFINITY) else {
                continue;
            };
            match kind {
                Rehit::Never => panic!(
                    "plane re-hit at t = {} from {} (ng {}, d {d})",
                    h.t, cur.p, cur.ng
                ),
                Rehit::AfterChord => {
                    assert!(h.t > 1e-3 * scale, "self-hit at t = {} from {}", h.t, cur.p)
                }
                Rehit::OtherPrim => {
                    assert_ne!(h.prim, cur.prim, "self-hit at t = {} from {}", h.t, cur.p)
                }
            }
            cur = h;
        }
    }
    assert!(hits > 500, "{hits}");
}

#[test]
fn offset_origin_never_self_hits() {
    for (offset, size) in [
        (Vec3::ZERO, 1.0),
        (Vec3::new(1e3, -2e3, 5e2), 10.0),
        (Vec3::splat(1e4), 1.0),
    ] {
        let t = tf(Mat4::from_translation(offset)
            * Mat4::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7)
            * Mat4::from_scale(Vec3::splat(size)));
        let targets: Vec<Vec3> = [-0.7f32, -0.2, 0.3, 0.9]
            .iter()
            .map(|&s| t.point(Vec3::new(s, -s * 0.5, 0.0)))
            .collect();
        check_no_self_hit(
            Shape::mesh(Mesh::rectangle(&t)).unwrap(),
            &targets,
            1,
            Rehit::Never,
        );
        check_no_self_hit(
            Shape::mesh(Mesh::cube(&t)).unwrap(),
            &targets,
            2,
            Rehit::OtherPrim,
        );
        let disk = Shape::new(ShapeKind::Disk(Disk::new(t, false).unwrap())).unwrap();
        check_no_self_hit(disk, &targets[..3], 3, Rehit::Never);
        check_no_self_hit(
            Shape::sphere(offset, size, false).unwrap(),
            &[offset],
            4,
            Rehit::AfterChord,
        );
        check_no_self_hit(
            Shape::sphere(offset, size, true).unwrap(),
            &[offset],
            5,
            Rehit::AfterChord,
        );
    }
}

/// A ray spawned into a solid from a hit near a sharp convex edge must not start beyond the
/// plane of the adjacent face, or it hits that face from outside (a dielectric counts a second
/// entry) or leaves through it unseen. With an offset of the hit point's error bound this can only
/// happen within a few ulps of the edge (the band is `offset · cot α` wide); a scale-relative ε
/// made it 10⁻⁵ wide, a visible loss along the edges of glass prisms in a white furnace.
#[test]
fn spawned_rays_stay_inside_near_sharp_edges() {
    // A cube sheared by x += k·y: its faces y = 1 (A) and x − k·y = 1 (B) meet at α = atan(1/k).
    for (k, shift, seed) in [
        (2.0f32, Vec3::ZERO, 1),
        (5.0, Vec3::ZERO, 2),
        (2.0, Vec3::new(1e3, -2e3, 5e2), 3),
    ] {
        let m = Mat4::from_translation(shift)
            * Mat4::from_cols_array(&[
                1., 0., 0., 0., k, 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.,
            ]);
        let g = Shapes::new(vec![Shape::mesh(Mesh::cube(&tf(m))).unwrap()]);
        let na = Vec3::Y;
        let nb = Vec3::new(1.0, -k, 0.0).normalize();
        let along_b = -Vec3::new(k, 1.0, 0.0).normalize(); // in face B, away from the edge
        let cot = k;
        let mut rng = Rng::from_u64(seed);
        let (mut hits, mut worst) = (0, 0.0f32);
        for i in 0..20_000 {
            let (n, dir) = if i % 2 == 0 {
                (na, -Vec3::X)
            } else {
                (nb, along_b)
            };
            let z = 1.8 * rng.next_1d() - 0.9;
            let edge = shift + Vec3::new(1.0 + k, 1.0, z);
            // Distance from the edge, log-uniform over 10⁻⁹ … 10⁻² of the scene scale.
            let s = 10f32.powf(-9.0 + 7.0 * rng.next_1d()) * (1.0 + shift.abs().max_element());
            let target = edge + s * dir;
            let o = target + 2.0 * (n + 0.5 * warp::square_to_uniform_sphere(rng.next_2d()));
            let Some(h) = g.intersect(&Ray::new(o, target - o), f32::INFINITY) else {
                continue;
            };
            if h.ng.dot(n) < 0.999 {
                continue; // grazed the other face
            }
            hits += 1;
            // Into the solid.
            let mut d = warp::square_to_uniform_sphere(rng.next_2d());
            if d.dot(h.ng) > 0.0 {
                d = -d;
            }
            let inside = match g.intersect(&Ray::new(h.spawn_origin(d), d), f32::INFINITY) {
                Some(h2) => d.dot(h2.ng) > 0.0,
                None => false, // escaped from a closed solid
            };
            if !inside {
                // Distance of the hit from the edge, in units of ε·max|p|·cot α.
                let ulp = f32::EPSILON * h.p.abs().max_element();
                let dist = (h.p - edge).cross(Vec3::Z).length();
                worst = worst.max(dist / (ulp * cot));
            }
        }
        assert!(hits > 15_000, "{hits}");
        assert!(
            worst < 16.0,
            "k = {k}, shift {shift}: a spawned ray left the solid {worst} ε·|p|·cot α from the edge"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Sampling

#[test]
fn mesh_sample_area_is_uniform_by_area() {
    // Triangles of very different areas, and one degenerate, which must never be picked.
    let mut m = crate::shape::procedural::displaced_sphere(3, 7);
    m.positions.push(Vec3::ZERO);
    let last = (m.positions.len() - 1) as u32;
    m.indices.push([last, last, last]);
    let shape = Shape::mesh(m.clone()).unwrap();
    let total = shape.area() as f64;
    let cdf = match &shape.cache {
        ShapeCache::Mesh(c) => c,
        _ => unreachable!(),
    };
    // The triangle chosen follows the areas (the degenerate one has probability 0, so drawing it
    // is an impossible sample). α = 0.001, this test's own level since before the suite's
    // Bonferroni family.
    let cfg = Chi2Config {
        significance: 1e-3,
        ..Default::default()
    };
    let sample = |rng: &mut Rng| {
        let u = rng.next_2d();
        let ps = shape.sample_area(u);
        let (f, _) = cdf.sample_reuse(u.y);
        let [p0, p1, p2] = m.triangle(f);
        // On that triangle, pdf = 1/A.
        let nrm = (p1 - p0).cross(p2 - p0).normalize();
        assert!((ps.p - p0).dot(nrm).abs() < 1e-5);
        assert!(approx(ps.pdf, (1.0 / total) as f32, 1e-5));
        Some(f)
    };
    let area = |f: usize| m.triangle_area(f) as f64 / total;
    let domain = Discrete { n: m.indices.len() };
    chi2::assert_chi2("mesh triangle choice", &domain, &cfg, sample, area);
}

#[test]
fn parallelograms_are_sampled_in_one_step_where_a_hit_reports_the_same_point() {
    let shear = tf(Mat4::from_translation(Vec3::new(3.0, -2.0, 40.0))
        * Mat4::from_cols_array(&[
            1., 0., 0., 0., 0.7, 1., 0., 0., 0.3, 0., 2., 0., 0., 0., 0., 1.,
        ])
        * Mat4::from_rotation_x(0.4));
    let quad = |corner: Vec3| Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, corner],
        normals: None,
        uvs: Some(vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE]),
        indices: vec![[0, 1, 2], [3, 2, 1]],
        flip_normals: false,
    };
    let of = |m: &Mesh| mesh::Parallelogram::of(m, m.normals_are_flat());
    // A rectangle under any affine map, and a quad from a file, are parallelograms.
    for t in [Transform::IDENTITY, shear] {
        assert!(of(&Mesh::rectangle(&t)).is_some());
    }
    assert!(of(&quad(Vec3::new(1.0, 1.0, 0.0))).is_some());
    // Not one: a kite, a fold, opposite windings, no uvs, uvs not affine, three triangles,
    // unshared vertices, vertex normals that are not flat (a mirrored rectangle's).
    assert!(of(&quad(Vec3::new(1.2, 1.0, 0.0))).is_none());
    assert!(of(&quad(Vec3::new(1.0, 1.0, 0.1))).is_none());
    let mut m = quad(Vec3::new(1.0, 1.0, 0.0));
    m.indices[1] = [3, 1, 2];
    assert!(of(&m).is_none());
    let mut m = quad(Vec3::new(1.0, 1.0, 0.0));
    m.uvs = None;
    assert!(of(&m).is_none());
    let mut m = quad(Vec3::new(1.0, 1.0, 0.0));
    m.uvs.as_mut().unwrap()[3] = Vec2::new(1.0, 0.9);
    assert!(of(&m).is_none());
    let mut m = quad(Vec3::new(1.0, 1.0, 0.0));
    m.indices.push([0, 1, 3]);
    assert!(of(&m).is_none());
    let mut m = quad(Vec3::new(1.0, 1.0, 0.0));
    m.positions.extend([Vec3::X, Vec3::Y]);
    m.uvs.as_mut().unwrap().extend([Vec2::X, Vec2::Y]);
    m.indices[1] = [3, 5, 4];
    assert!(of(&m).is_none());
    assert!(
        of(&Mesh::rectangle(&tf(Mat4::from_scale(Vec3::new(
            -1.0, 1.0, 1.0
        )))))
        .is_none()
    );
    // Each sampled point lies on the surface, where a ray meets it with the sampled uv and
    // normal; with `u` Mitsuba's rectangle parameters (uv = u).
    let mut rng = Rng::from_u64(31);
    for flip in [false, true] {
        let mesh = Mesh {
            flip_normals: flip,
            ..Mesh::rectangle(&shear)
        };
        let g = Shapes::new(vec![Shape::mesh(mesh).unwrap()]);
        let s = g.shape(0);
        for _ in 0..2000 {
            let u = rng.next_2d();
            let ps = s.sample_area(u);
            assert!((ps.uv - u).abs().max_element() < 1e-5, "{:?} {u:?}", ps.uv);
            let o = ps.p + ps.ng * 3.0;
            let it = g.intersect(&Ray::new(o, -ps.ng), f32::INFINITY).unwrap();
            assert!((it.p - ps.p).length() < 1e-4, "{:?} {:?}", it.p, ps.p);
            assert!((it.uv - ps.uv).abs().max_element() < 1e-5);
            assert!(it.ng.dot(ps.ng) > 1.0 - 1e-6 && ps.n == ps.ng);
            assert!(approx(ps.pdf, 1.0 / s.area(), 1e-6));
        }
    }
}

#[test]
fn sphere_and_disk_sample_area_means() {
    let mut rng = Rng::from_u64(5);
    let c = Vec3::new(1.0, -2.0, 0.5);
    let s = Shape::sphere(c, 2.0, false).unwrap();
    let t = tf(Mat4::from_translation(c)
        * Mat4::from_rotation_x(0.3)
        * Mat4::from_scale(Vec3::splat(1.5)));
    let d = Shape::new(ShapeKind::Disk(Disk::new(t, false).unwrap())).unwrap();
    let n = 100_000;
    let (mut ms, mut md, mut mr2) = (Vec3::ZERO, Vec3::ZERO, 0.0f32);
    for _ in 0..n {
        let ps = s.sample_area(rng.next_2d());
        assert!(
            approx((ps.p - c).length(), 2.0, 1e-5) && (ps.n - (ps.p - c) / 2.0).length() < 1e-5
        );
        ms += ps.p;
        let pd = d.sample_area(rng.next_2d());
        md += pd.p;
        mr2 += (pd.p - c).length_squared();
        assert!((pd.p - c).dot(pd.n).abs() < 1e-5);
    }
    let n = n as f32;
    assert!((ms / n - c).length() < 0.02);
    assert!((md / n - c).length() < 0.01);
    // E[r²] of a uniform disk of radius R is R²/2.
    assert!(approx(mr2 / n, 1.125, 0.01));
}

/// Shapes and reference points for the pdf tests: each shape is fully visible from its point.
fn pdf_cases() -> Vec<(&'static str, Shape, Vec3)> {
    let t = tf(Mat4::from_translation(Vec3::new(0.2, 0.1, 1.0))
        * Mat4::from_rotation_y(0.4)
        * Mat4::from_scale(Vec3::new(0.7, 0.4, 1.0)));
    let td = tf(Mat4::from_translation(Vec3::new(0.2, 0.1, 1.0))
        * Mat4::from_rotation_y(-0.4)
        * Mat4::from_scale(Vec3::splat(0.6)));
    // A box around the point, off centre: every direction meets one of its twelve triangles.
    let tc = tf(Mat4::from_translation(Vec3::new(0.3, -0.2, 0.1))
        * Mat4::from_rotation_z(0.5)
        * Mat4::from_rotation_x(0.3)
        * Mat4::from_scale(Vec3::new(1.0, 0.7, 1.3)));
    vec![
        (
            "sphere outside",
            Shape::sphere(Vec3::new(0.0, 0.0, 3.0), 1.0, false).unwrap(),
            Vec3::ZERO,
        ),
        (
            "sphere far",
            Shape::sphere(Vec3::new(0.0, 0.0, 300.0), 1.0, false).unwrap(),
            Vec3::ZERO,
        ),
        (
            "sphere inside",
            Shape::sphere(Vec3::new(0.3, 0.0, 0.0), 1.0, false).unwrap(),
            Vec3::ZERO,
        ),
        (
            "rectangle",
            Shape::mesh(Mesh::rectangle(&t)).unwrap(),
            Vec3::ZERO,
        ),
        (
            "flipped rectangle",
            Shape::mesh(Mesh {
                flip_normals: true,
                ..Mesh::rectangle(&t)
            })
            .unwrap(),
            Vec3::ZERO,
        ),
        (
            "disk",
            Shape::new(ShapeKind::Disk(Disk::new(td, true).unwrap())).unwrap(),
            Vec3::ZERO,
        ),
        (
            "cube inside",
            Shape::mesh(Mesh::cube(&tc)).unwrap(),
            Vec3::ZERO,
        ),
        // Animated: keys at t = −1 and 1, queried at t = 0 (between them).
        (
            "moving sphere outside",
            moving(
                ShapeKind::Sphere(Sphere {
                    center: Vec3::new(0.2, 0.0, 0.1),
                    radius: 0.5,
                    flip_normals: false,
                    rotation: None,
                }),
                Mat4::from_translation(Vec3::new(-0.5, 0.0, 2.5))
                    * Mat4::from_scale(Vec3::splat(1.5)),
                Mat4::from_translation(Vec3::new(0.5, 0.3, 3.5)) * Mat4::from_rotation_y(1.2),
            ),
            Vec3::ZERO,
        ),
        (
            "moving sphere inside",
            moving(
                ShapeKind::Sphere(Sphere {
                    center: Vec3::ZERO,
                    radius: 1.0,
                    flip_normals: true,
                    rotation: None,
                }),
                Mat4::from_translation(Vec3::new(-0.2, 0.0, 0.0)),
                Mat4::from_translation(Vec3::new(0.4, 0.1, 0.0))
                    * Mat4::from_rotation_z(0.8)
                    * Mat4::from_scale(Vec3::splat(1.2)),
            ),
            Vec3::ZERO,
        ),
        (
            "moving rectangle",
            moving(
                ShapeKind::Mesh(Mesh::rectangle(&Transform::IDENTITY)),
                t.m,
                Mat4::from_translation(Vec3::new(-0.3, 0.2, 1.5))
                    * Mat4::from_rotation_x(0.5)
                    * Mat4::from_scale(Vec3::new(0.3, 0.9, 1.0)),
            ),
            Vec3::ZERO,
        ),
        (
            "moving disk",
            moving(
                ShapeKind::Disk(Disk::new(Transform::IDENTITY, false).unwrap()),
                td.m,
                Mat4::from_translation(Vec3::new(0.0, -0.3, 1.2))
                    * Mat4::from_rotation_y(0.6)
                    * Mat4::from_scale(Vec3::new(0.5, 0.5, 2.0)),
            ),
            Vec3::ZERO,
        ),
        // Non-uniform scale that differs per face: not uniform by world area, yet its density
        // is known exactly (the area Jacobian per face).
        (
            "moving cube inside",
            moving(
                ShapeKind::Mesh(Mesh::cube(&Transform::IDENTITY)),
                tc.m,
                Mat4::from_translation(Vec3::new(-0.2, 0.1, 0.0))
                    * Mat4::from_rotation_y(1.0)
                    * Mat4::from_scale(Vec3::new(0.6, 1.8, 0.9)),
            ),
            Vec3::ZERO,
        ),
    ]
}

/// `kind` (object space) moving from `a` at t = −1 to `b` at t = 1.
fn moving(kind: ShapeKind, a: Mat4, b: Mat4) -> Shape {
    let keys = crate::anim::AnimatedTransform::new(&[(-1.0, a), (1.0, b)]).unwrap();
    Shape::animated(kind, keys).unwrap()
}

/// At any time an animated shape is its static copy placed by the transform of that time: the
/// same hits (distance, point, normals, uv) and, for the similarities and planar shapes whose
/// world density is uniform either way, the same solid-angle densities.
#[test]
fn animated_shapes_are_their_static_copies_at_each_time() {
    let a = Mat4::from_translation(Vec3::new(-1.0, 0.2, 0.0)) * Mat4::from_rotation_y(-0.6);
    let b = Mat4::from_translation(Vec3::new(1.0, -0.2, 0.5))
        * Mat4::from_rotation_y(0.9)
        * Mat4::from_rotation_x(0.3);
    let stretch = Mat4::from_scale(Vec3::new(0.8, 0.5, 1.3));
    let keys =
        crate::anim::AnimatedTransform::new(&[(0.0, a * stretch), (1.0, b * stretch)]).unwrap();
    let uniform = crate::anim::AnimatedTransform::new(&[
        (0.0, a),
        (1.0, b * Mat4::from_scale(Vec3::splat(1.4))),
    ])
    .unwrap();
    let mut rng = Rng::from_u64(77);
    type Static = fn(&Transform) -> Shape;
    let cases: [(
        &str,
        ShapeKind,
        &crate::anim::AnimatedTransform,
        Static,
        bool,
    ); 4] = [
        (
            "sphere",
            ShapeKind::Sphere(Sphere {
                center: Vec3::new(0.1, 0.2, 0.0),
                radius: 0.7,
                flip_normals: false,
                rotation: None,
            }),
            &uniform,
            |t| {
                Shape::new(ShapeKind::Sphere(Sphere {
                    center: t.point(Vec3::new(0.1, 0.2, 0.0)),
                    radius: 0.7 * t.m.x_axis.truncate().length(),
                    flip_normals: false,
                    // uv in the sphere's own frame, as the scene builder sets it.
                    rotation: Some(Mat3::from_mat4(t.m) * (1.0 / t.m.x_axis.truncate().length())),
                }))
                .unwrap()
            },
            true,
        ),
        (
            "rectangle",
            ShapeKind::Mesh(Mesh::rectangle(&Transform::IDENTITY)),
            &keys,
            |t| Shape::mesh(Mesh::rectangle(t)).unwrap(),
            true,
        ),
        (
            "cube",
            ShapeKind::Mesh(Mesh::cube(&Transform::IDENTITY)),
            &keys,
            |t| Shape::mesh(Mesh::cube(t)).unwrap(),
            false,
        ),
        (
            "disk",
            ShapeKind::Disk(Disk::new(Transform::IDENTITY, false).unwrap()),
            &uniform,
            |t| Shape::new(ShapeKind::Disk(Disk::new(*t, false).unwrap())).unwrap(),
            true,
        ),
    ];
    for (name, kind, motion, make_static, same_pdf) in cases {
        let g = Shapes::new(vec![Shape::animated(kind, motion.clone()).unwrap()]);
        let mut hits = 0;
        for _ in 0..400 {
            let time = rng.next_1d() * 1.4 - 0.2;
            let xf = motion.at(time).unwrap();
            let st = Shapes::new(vec![make_static(&xf)]);
            let target = xf.point(Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, 0.0));
            let o = target + 4.0 * warp::square_to_uniform_sphere(rng.next_2d());
            let ray = Ray {
                o,
                d: target - o,
                time,
            };
            let (Some(h), Some(e)) = (
                g.intersect(&ray, f32::INFINITY),
                st.intersect(&ray, f32::INFINITY),
            ) else {
                assert_eq!(
                    g.occluded(&ray, f32::INFINITY),
                    st.occluded(&ray, f32::INFINITY),
                    "{name}"
                );
                continue;
            };
            hits += 1;
            assert!(approx(h.t, e.t, 1e-4), "{name}: t {} vs {}", h.t, e.t);
            assert!((h.p - e.p).length() < 1e-4, "{name}: p {} vs {}", h.p, e.p);
            assert!(
                (h.ng - e.ng).length() < 1e-4,
                "{name}: ng {} vs {}",
                h.ng,
                e.ng
            );
            assert!(
                (h.ns - e.ns).length() < 1e-4,
                "{name}: ns {} vs {}",
                h.ns,
                e.ns
            );
            assert!(
                (h.uv - e.uv).length() < 1e-4,
                "{name}: uv {} vs {}",
                h.uv,
                e.uv
            );
            assert!(h.offset > 0.0 && h.offset < 1e-3);
            if same_pdf {
                let r = o;
                let (pa, ps) = (
                    g.shape(0).pdf_direction(r, time, h.p, h.ng),
                    st.shape(0).pdf_direction(r, time, e.p, e.ng),
                );
                assert!(approx(pa, ps, 1e-3), "{name}: pdf {pa} vs {ps}");
            }
        }
        assert!(hits > 100, "{name}: {hits}");
    }
}

#[test]
fn sample_direction_pdf_matches_pdf_direction() {
    let mut rng = Rng::from_u64(21);
    for (name, s, r) in pdf_cases() {
        for _ in 0..2000 {
            let ds = s.sample_direction(r, 0.0, rng.next_2d()).unwrap();
            assert!(approx(ds.wi.length(), 1.0, 1e-5));
            assert!((r + ds.wi * ds.dist - ds.p).length() < 1e-3 * ds.dist);
            let pdf = s.pdf_direction(r, 0.0, ds.p, ds.n);
            assert!(approx(ds.pdf, pdf, 1e-3), "{name}: {} vs {pdf}", ds.pdf);
        }
    }
}

/// The sphere grid for shape direction sampling. The densities have hard outlines (the cone of a
/// sphere, the rim of a disk), which quadrature resolves only slowly: a finer grid, more nodes and
/// deeper refinement than for BSDF lobes (∫pdf then within 3e-5 of 1 in every case; ≤ 2e-4 off on
/// the default grid).
const OUTLINES: chi2::Sphere = chi2::Sphere {
    n_theta: 40,
    n_phi: 80,
    quad: 8,
    max_depth: 10,
};

/// The directions drawn follow `pdf_direction` at the point each one meets (the χ² driver on the
/// sphere of directions). The far sphere is left out: its 0.2° cone lies inside one grid cell.
#[test]
fn chi2_sample_direction() {
    for (name, s, r) in pdf_cases().into_iter().filter(|c| c.0 != "sphere far") {
        let g = Shapes::new(vec![s]);
        let s = g.shape(0);
        let pdf = |w| match g.intersect(&Ray::new(r, w), f32::INFINITY) {
            Some(it) => s.pdf_direction(r, 0.0, it.p, it.ng),
            None => 0.0,
        };
        let sample = |rng: &mut Rng| s.sample_direction(r, 0.0, rng.next_2d()).map(|ds| ds.wi);
        let cfg = Chi2Config::default();
        chi2::assert_chi2(&format!("shape {name}"), &OUTLINES, &cfg, sample, pdf);
        // Power: a density 1 % too low (an area 1 % too large) is rejected.
        if name == "disk" {
            let r = chi2::chi2_test(&OUTLINES, &cfg, sample, |w| 0.99 * pdf(w));
            assert!(r.p_value < 1e-12, "{r:?}");
        }
    }
}

#[test]
fn pdf_direction_integrates_to_one_over_the_sphere_of_directions() {
    let mut rng = Rng::from_u64(23);
    for (name, s, r) in pdf_cases() {
        let g = Shapes::new(vec![s]);
        let n = 200_000;
        let mut sum = 0.0f64;
        let mut sum2 = 0.0f64;
        // Importance-sample the cone around the shape for the far sphere, uniform otherwise.
        let far = name == "sphere far";
        for _ in 0..n {
            let (w, q) = if far {
                let cos_max = 0.9999;
                let local = warp::square_to_uniform_cone(rng.next_2d(), cos_max);
                (local, warp::uniform_cone_pdf(cos_max) as f64)
            } else {
                (
                    warp::square_to_uniform_sphere(rng.next_2d()),
                    warp::UNIFORM_SPHERE_PDF as f64,
                )
            };
            let v = match g.intersect(&Ray::new(r, w), f32::INFINITY) {
                Some(it) => g.shape(0).pdf_direction(r, 0.0, it.p, it.ng) as f64 / q,
                None => 0.0,
            };
            sum += v;
            sum2 += v * v;
        }
        let mean = sum / n as f64;
        let err = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
        assert!(
            (mean - 1.0).abs() < 4.0 * err + 2e-3,
            "{name}: ∫pdf = {mean} ± {err}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// OBJ

const OBJ_QUAD: &str = "# a quad with uvs and normals\n\
o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
s off\nusemtl m\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";

#[test]
fn obj_parses_polygons_uvs_normals_and_negative_indices() {
    let m = parse_obj(OBJ_QUAD, "quad.obj", &MeshOptions::OBJ).unwrap();
    assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3]]); // fan (0, i−1, i)
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.normals.as_ref().unwrap(), &vec![Vec3::Z; 4]);
    // flip_tex_coords (default true): v ← 1 − v.
    assert_eq!(m.uvs.as_ref().unwrap()[2], Vec2::new(1.0, 0.0));
    let m = parse_obj(
        OBJ_QUAD,
        "quad.obj",
        &MeshOptions {
            flip_tex_coords: false,
            ..MeshOptions::OBJ
        },
    )
    .unwrap();
    assert_eq!(m.uvs.as_ref().unwrap()[2], Vec2::new(1.0, 1.0));
    // Negative (relative) indices, no normals (computed), vertices shared between faces.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 0\nf 2 4 3\n";
    let m = parse_obj(text, "neg.obj", &MeshOptions::OBJ).unwrap();
    assert_eq!(m.indices, vec![[0, 1, 2], [1, 3, 2]]);
    assert!(m.uvs.is_none());
    assert!(
        m.normals
            .unwrap()
            .iter()
            .all(|n| n.abs_diff_eq(Vec3::Z, 1e-6))
    );
    // face_normals drops normals; a uv seam splits a vertex.
    let text =
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nf 1/1 2/1 3/1\nf 1/2 3/2 2/2\nvn 0 0 1\n";
    let m = parse_obj(
        text,
        "seam.obj",
        &MeshOptions {
            face_normals: true,
            ..MeshOptions::OBJ
        },
    )
    .unwrap();
    assert_eq!(m.positions.len(), 6);
    assert!(m.normals.is_none());
    // to_world and flip_normals are applied.
    let t = tf(Mat4::from_translation(Vec3::X));
    let m = parse_obj(
        OBJ_QUAD,
        "q",
        &MeshOptions {
            to_world: t,
            flip_normals: true,
            ..MeshOptions::OBJ
        },
    )
    .unwrap();
    assert_eq!(m.positions[0], Vec3::X);
    assert!(m.flip_normals);
}

#[test]
fn obj_malformed_inputs_are_errors() {
    let cases = [
        ("v 0 0\nf 1 1 1\n", 1, "3 coordinates"),
        ("v 0 0 zero\n", 1, "cannot parse"),
        ("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 1, "non-finite"),
        ("v 0 0 inf\n", 1, "non-finite"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4, "out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", 4, "out of range"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/5 2 3\n",
            4,
            "texture coordinate index",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//2 2 3\n", 4, "normal index"),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "need ≥ 3"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/x 2 3\n", 4, "cannot parse"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", 4, "malformed"),
        ("vn 0 0 0\n", 1, "zero-length normal"),
    ];
    for (text, line, what) in cases {
        let e = parse_obj(text, "bad.obj", &MeshOptions::OBJ).unwrap_err();
        assert_eq!(e.line, Some(line), "{text:?}: {e}");
        assert!(e.reason.contains(what), "{text:?}: {e}");
        let s = e.to_string();
        assert!(
            s.starts_with(&format!("bad.obj:{line}: ")) && !s.contains('\n'),
            "{s}"
        );
    }
    for text in ["", "# nothing\nv 0 0 0\n"] {
        let e = parse_obj(text, "empty.obj", &MeshOptions::OBJ).unwrap_err();
        assert!(e.reason.contains("no faces"), "{e}");
    }
    let e = load_obj(std::path::Path::new("/nonexistent/x.obj")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/x.obj: mesh file not found"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// PLY

const PLY_ASCII: &str = "ply\nformat ascii 1.0\ncomment a quad and a triangle\n\
element vertex 5\nproperty float x\nproperty float y\nproperty float z\n\
property float nx\nproperty float ny\nproperty float nz\nproperty float s\nproperty float t\n\
property uchar red\n\
element face 2\nproperty list uchar int vertex_indices\nproperty int flags\nend_header\n\
0 0 0 0 0 1 0 0 255\n1 0 0 0 0 1 1 0 0\n1 1 0 0 0 1 1 1 0\n0 1 0 0 0 1 0 1 0\n2 2 0 0 0 1 0.5 0.5 0\n\
4 0 1 2 3 7\n3 1 4 2 0\n";

/// A binary PLY of the same geometry (positions as float, uvs as double, list count uint8,
/// indices uint32), without normals, in either byte order.
fn ply_binary(le: bool, truncate: usize, extra: &[u8]) -> Vec<u8> {
    let fmt = if le {
        "binary_little_endian"
    } else {
        "binary_big_endian"
    };
    let mut b = format!(
        "ply\nformat {fmt} 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n\
         property double u\nproperty double v\nelement face 2\nproperty list uchar uint vertex_indices\nend_header\n"
    )
    .into_bytes();
    let v = [
        [0., 0., 0.],
        [1., 0., 0.],
        [1., 1., 0.],
        [0., 1., 0.],
        [2., 2., 0.],
    ];
    for (i, p) in v.iter().enumerate() {
        for &x in p {
            let x = x as f32;
            b.extend(if le { x.to_le_bytes() } else { x.to_be_bytes() });
        }
        for x in [i as f64 * 0.25, 1.0] {
            b.extend(if le { x.to_le_bytes() } else { x.to_be_bytes() });
        }
    }
    for f in [&[0u32, 1, 2, 3][..], &[1, 4, 2]] {
        b.push(f.len() as u8);
        for &i in f {
            b.extend(if le { i.to_le_bytes() } else { i.to_be_bytes() });
        }
    }
    b.truncate(b.len() - truncate);
    b.extend_from_slice(extra);
    b
}

#[test]
fn ply_parses_ascii_and_binary_with_and_without_normals() {
    let m = parse_ply(PLY_ASCII.as_bytes(), "a.ply", &MeshOptions::PLY).unwrap();
    assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]]);
    assert_eq!(m.normals.as_ref().unwrap(), &vec![Vec3::Z; 5]);
    assert_eq!(m.uvs.as_ref().unwrap()[1], Vec2::new(1.0, 0.0)); // s, t names
    let flipped = parse_ply(
        PLY_ASCII.as_bytes(),
        "a.ply",
        &MeshOptions {
            flip_tex_coords: true,
            ..MeshOptions::PLY
        },
    )
    .unwrap();
    assert_eq!(flipped.uvs.as_ref().unwrap()[1], Vec2::new(1.0, 1.0));
    for le in [true, false] {
        let m = parse_ply(&ply_binary(le, 0, &[]), "b.ply", &MeshOptions::PLY).unwrap();
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]]);
        assert_eq!(m.positions[4], Vec3::new(2.0, 2.0, 0.0));
        assert_eq!(m.uvs.as_ref().unwrap()[2], Vec2::new(0.5, 1.0));
        // No normals in the file: computed (flat plane → +z).
        assert!(
            m.normals
                .unwrap()
                .iter()
                .all(|n| n.abs_diff_eq(Vec3::Z, 1e-6))
        );
    }
}

#[test]
fn ply_malformed_inputs_are_errors() {
    let sub = |from: &str, to: &str| PLY_ASCII.replacen(from, to, 1).into_bytes();
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (b"plx\nformat ascii 1.0\nend_header\n".to_vec(), "not a PLY file"),
        (b"ply\nformat ascii 1.0\nelement vertex 1\n".to_vec(), "end_header"),
        (sub("format ascii 1.0", "format binary_middle_endian 1.0"), "unknown format"),
        (sub("property float x", "property float128 x"), "unknown type"),
        (sub("property float x\n", ""), "lacks x"),
        (sub("vertex_indices", "corners"), "vertex_indices"),
        (sub("element vertex 5", "element vertex -5"), "non-negative"),
        (sub("4 0 1 2 3 7", "4 0 1 2 9 7"), "out of range"),
        (sub("4 0 1 2 3 7", "4 0 1 2 -1 7"), "out of range"),
        (sub("4 0 1 2 3 7", "2 0 1 7"), "need ≥ 3"),
        (sub("1 1 0 0 0 1", "1 nan 0 0 0 1"), "non-finite"),
        (sub("1 1 0 0 0 1", "1 1 0 0 0 0"), "invalid normal"),
        (sub("1 1 0 0 0 1", "1 1 0 0 0 x"), "cannot parse"),
        (sub("4 0 1 2 3 7", "4 0 1.5 2 3 7"), "integer"),
        (sub("element face 2", "element face 3"), "end of file"),
        (sub("element face 2", "element face 1"), "trailing"),
        (sub("element face 2", "element face 0"), "trailing"),
        (ply_binary(true, 3, &[]), "truncated"),
        (ply_binary(false, 30, &[]), "truncated"),
        (ply_binary(true, 0, &[0]), "trailing"),
        (b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n".to_vec(), "no faces"),
        (b"ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\xff".to_vec(), "truncated"),
    ];
    for (bytes, what) in cases {
        let e = parse_ply(&bytes, "bad.ply", &MeshOptions::PLY).unwrap_err();
        let s = e.to_string();
        assert!(e.reason.contains(what), "expected '{what}': {s}");
        assert!(s.starts_with("bad.ply") && !s.contains('\n'), "{s}");
    }
    let e = load_ply(std::path::Path::new("/nonexistent/y.ply")).unwrap_err();
    assert_eq!(e.reason, "mesh file not found");
}

/// Line ends of every system and a UTF-8 byte-order mark read as the plain LF text does, in
/// OBJ and ASCII PLY; a binary PLY's data starts right after its header's own line end.
#[test]
fn text_meshes_read_any_line_end_and_a_bom() {
    let ends = |text: &str| {
        [
            text.replace('\n', "\r\n"),
            text.replace('\n', "\r"),
            format!("\u{feff}{text}"),
            format!("\u{feff}{}", text.replace('\n', "\r")),
        ]
    };
    let want = parse_obj(OBJ_QUAD, "q.obj", &MeshOptions::OBJ).unwrap();
    for t in ends(OBJ_QUAD) {
        assert_eq!(
            parse_obj(&t, "q.obj", &MeshOptions::OBJ).unwrap(),
            want,
            "{t:?}"
        );
    }
    let want = parse_ply(PLY_ASCII.as_bytes(), "a.ply", &MeshOptions::PLY).unwrap();
    for t in ends(PLY_ASCII) {
        assert_eq!(
            parse_ply(t.as_bytes(), "a.ply", &MeshOptions::PLY).unwrap(),
            want,
            "{t:?}"
        );
    }
    // Line numbers in messages count lone CRs too.
    let bad = PLY_ASCII
        .replacen("3 1 4 2 0", "3 1 4 x 0", 1)
        .replace('\n', "\r");
    let e = parse_ply(bad.as_bytes(), "a.ply", &MeshOptions::PLY).unwrap_err();
    assert_eq!(e.line, Some(24), "{e}");
    let bin = ply_binary(true, 0, &[]);
    let want = parse_ply(&bin, "b.ply", &MeshOptions::PLY).unwrap();
    let split = bin.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let (head, data) = bin.split_at(split);
    let head = String::from_utf8(head.to_vec()).unwrap();
    for h in [head.replace('\n', "\r\n"), head.replace('\n', "\r")] {
        let mut b = h.into_bytes();
        b.extend_from_slice(data);
        assert_eq!(parse_ply(&b, "b.ply", &MeshOptions::PLY).unwrap(), want);
    }
}

/// Element counts are checked against the file's size before anything is read: a huge count
/// is refused at once, and an element without properties (records of no bytes) is skipped.
#[test]
fn ply_counts_must_fit_the_file() {
    let t = std::time::Instant::now();
    let huge = PLY_ASCII.replacen("element vertex 5", "element vertex 4000000000000", 1);
    let e = parse_ply(huge.as_bytes(), "h.ply", &MeshOptions::PLY).unwrap_err();
    assert!(
        e.reason
            .contains("element 'vertex' has 4000000000000 records"),
        "{e}"
    );
    let empty = PLY_ASCII.replacen(
        "element face 2",
        "element nothing 18446744073709551615\nelement face 2",
        1,
    );
    parse_ply(empty.as_bytes(), "e.ply", &MeshOptions::PLY).unwrap();
    let bin = String::from_utf8_lossy(&ply_binary(true, 0, &[]))
        .replacen("element face 2", "element face 2000000000", 1)
        .into_bytes();
    let e = parse_ply(&bin, "b.ply", &MeshOptions::PLY).unwrap_err();
    assert!(e.reason.contains("at least 1 bytes each"), "{e}");
    assert!(t.elapsed().as_secs_f32() < 1.0, "{:?}", t.elapsed());
}

#[test]
fn shape_new_validates() {
    assert!(matches!(
        Shape::sphere(Vec3::ZERO, 0.0, false),
        Err(ShapeError::SphereRadius(_))
    ));
    assert!(matches!(
        Shape::sphere(Vec3::ZERO, f32::NAN, false),
        Err(ShapeError::SphereRadius(_))
    ));
    assert!(matches!(
        Shape::sphere(Vec3::splat(f32::INFINITY), 1.0, false),
        Err(ShapeError::SphereCenter(_))
    ));
    let good = Mesh::rectangle(&Transform::IDENTITY);
    let bad = [
        Mesh {
            indices: vec![],
            ..good.clone()
        },
        Mesh {
            indices: vec![[0, 1, 7]],
            ..good.clone()
        },
        Mesh {
            positions: vec![Vec3::NAN; 4],
            ..good.clone()
        },
        Mesh {
            normals: Some(vec![Vec3::Z; 3]),
            ..good.clone()
        },
        Mesh {
            normals: Some(vec![Vec3::ZERO; 4]),
            ..good.clone()
        },
        Mesh {
            uvs: Some(vec![Vec2::NAN; 4]),
            ..good.clone()
        },
        Mesh {
            positions: vec![Vec3::ZERO; 4],
            ..good.clone()
        }, // zero area
    ];
    for m in bad {
        let e = Shape::mesh(m).unwrap_err();
        assert!(
            matches!(e, ShapeError::InvalidMesh(_)) && !e.to_string().contains('\n'),
            "{e}"
        );
    }
}

/// `Mesh::closed_orientation`: the solids (and their winding), and every way of not being one.
#[test]
fn closed_orientation_finds_solids_and_only_solids() {
    let cube = Mesh::cube(&tf(
        Mat4::from_rotation_y(0.3) * Mat4::from_scale(Vec3::new(2.0, 0.5, 1.0))
    ));
    assert_eq!(cube.closed_orientation(), Some(true));
    let flip = |m: &Mesh| Mesh {
        indices: m.indices.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        ..m.clone()
    };
    assert_eq!(flip(&cube).closed_orientation(), Some(false));
    // Every face with its own vertices (as at uv seams): welded by position.
    let mut soup = Mesh::default();
    for f in &cube.indices {
        let k = soup.positions.len() as u32;
        soup.positions.extend(f.map(|i| cube.positions[i as usize]));
        soup.indices.push([k, k + 1, k + 2]);
    }
    assert_eq!(soup.closed_orientation(), Some(true));
    let sphere = procedural::displaced_sphere(12, 2);
    assert!(sphere.closed_orientation().is_some());
    // Two solids wound alike are one closed mesh; wound oppositely, neither side is known.
    let join = |a: &Mesh, b: &Mesh| {
        let mut m = a.clone();
        let k = m.positions.len() as u32;
        m.positions
            .extend(b.positions.iter().map(|p| *p + Vec3::new(5.0, 0.0, 0.0)));
        m.indices.extend(b.indices.iter().map(|f| f.map(|i| i + k)));
        m
    };
    assert_eq!(join(&cube, &cube).closed_orientation(), Some(true));
    assert_eq!(
        join(&flip(&cube), &flip(&cube)).closed_orientation(),
        Some(false)
    );
    assert_eq!(join(&cube, &flip(&cube)).closed_orientation(), None);
    // A millimetre bead a kilometre from the origin: its volume is found about its own point.
    let bead = Mesh::cube(&tf(Mat4::from_translation(Vec3::new(
        1000.0, -2000.0, 500.0,
    )) * Mat4::from_scale(Vec3::splat(1e-3))));
    assert_eq!(bead.closed_orientation(), Some(true));
    assert_eq!(flip(&bead).closed_orientation(), Some(false));
    // Flat, no volume: a closed but collapsed box decides nothing.
    let mut flat = cube.clone();
    flat.positions.iter_mut().for_each(|p| p.z = 0.0);
    assert_eq!(flat.closed_orientation(), None);
    // Open: a face missing; a rectangle.
    let mut open = cube.clone();
    open.indices.pop();
    assert_eq!(open.closed_orientation(), None);
    assert_eq!(
        Mesh::rectangle(&Transform::IDENTITY).closed_orientation(),
        None
    );
    // Inconsistently wound: one face turned.
    let mut turned = cube.clone();
    turned.indices[3].swap(1, 2);
    assert_eq!(turned.closed_orientation(), None);
    // Non-manifold: a third face on an edge; a degenerate face.
    let mut fin = cube.clone();
    let [a, b, _] = fin.indices[0];
    fin.positions.push(Vec3::new(9.0, 9.0, 9.0));
    let c = fin.positions.len() as u32 - 1;
    fin.indices.push([a, b, c]);
    assert_eq!(fin.closed_orientation(), None);
    let mut degenerate = cube.clone();
    degenerate.indices.push([0, 0, 1]);
    assert_eq!(degenerate.closed_orientation(), None);
}

/// `Shape::enters_interior` is only ever true for directions whose ray crosses the shape again:
/// from hits on spheres and closed meshes (both windings, both `flip_normals`), from outside
/// and inside, every sampled direction it calls entering is occluded by the shape itself (what
/// next-event estimation relies on to skip the shadow ray), and both answers occur.
#[test]
fn a_ray_entering_a_closed_shape_meets_it_again() {
    let mut rng = Rng::from_u64(41);
    let knot = procedural::displaced_sphere(16, 5);
    let mut kinds = vec![];
    for flip in [false, true] {
        kinds.push(ShapeKind::Sphere(Sphere {
            center: Vec3::new(0.2, -0.1, 0.3),
            radius: 0.7,
            flip_normals: flip,
            rotation: None,
        }));
        for m in [Mesh::cube(&Transform::IDENTITY), knot.clone()] {
            let inverted = Mesh {
                indices: m.indices.iter().map(|&[a, b, c]| [a, c, b]).collect(),
                ..m.clone()
            };
            for m in [m, inverted] {
                kinds.push(ShapeKind::Mesh(Mesh {
                    flip_normals: flip,
                    ..m
                }));
            }
        }
    }
    for kind in kinds {
        let shape = Shape::new(kind).unwrap().with_interior();
        assert!(shape.ng_outward.is_some());
        let g = Shapes::new(vec![shape]);
        let s = g.shape(0);
        let (mut entering, mut leaving) = (0, 0);
        for i in 0..400 {
            // A hit from outside (every other one) or from the centre of the bounds.
            let d0 = warp::square_to_uniform_sphere(rng.next_2d());
            let c = s.bounds().center();
            let o = if i % 2 == 0 { c - 5.0 * d0 } else { c };
            let Some(its) = g.intersect(&Ray::new(o, d0), f32::INFINITY) else {
                continue;
            };
            for _ in 0..8 {
                let d = warp::square_to_uniform_sphere(rng.next_2d());
                if s.enters_interior(its.ng, d) {
                    entering += 1;
                    let r = Ray::new(its.spawn_origin(d), d);
                    assert!(
                        g.occluded(&r, f32::INFINITY),
                        "{:?}: {r:?} escapes",
                        s.bounds()
                    );
                } else {
                    leaving += 1;
                }
            }
        }
        assert!(entering > 500 && leaving > 500, "{entering} {leaving}");
    }
    // Open shapes never claim an interior.
    let disk = Shape::new(ShapeKind::Disk(Disk {
        to_world: Transform::IDENTITY,
        flip_normals: false,
    }))
    .unwrap()
    .with_interior();
    let rect = Shape::mesh(Mesh::rectangle(&Transform::IDENTITY))
        .unwrap()
        .with_interior();
    for s in [disk, rect] {
        assert!(!s.enters_interior(Vec3::Z, -Vec3::Z) && !s.enters_interior(Vec3::Z, Vec3::Z));
    }
}
