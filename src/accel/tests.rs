//! Tests of the acceleration structure: the BVH must agree exactly with brute force.

use super::*;
use crate::geometry::Vec3;
use crate::geometry::{Mat4, Transform};
use crate::sampling::{Rng, warp};
use crate::shape::{Disk, Mesh, Shape, ShapeKind, procedural};

/// Closest hit by testing every primitive each shape hands over: `(t, shape, prim)`.
fn brute_force(shapes: &[Shape], o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, u32, u32)> {
    let mut best: Option<(f32, u32, u32)> = None;
    let mut closest = t_max;
    for (si, s) in shapes.iter().enumerate() {
        for i in 0..s.primitive_count() {
            let Some(prim) = s.primitive(i) else { continue };
            if let Some((t, _, _)) = prim.intersect(o, d, t_max).filter(|h| h.0 < closest) {
                closest = t;
                best = Some((t, si as u32, i as u32));
            }
        }
    }
    best
}

/// Asserts that the aggregate's closest hit (distance, shape, primitive) and its any-hit
/// answer are brute force's for the ray; whether it hit.
fn agrees_with_brute_force(
    shapes: &[Shape],
    geo: &Aggregate,
    o: Vec3,
    d: Vec3,
    t_max: f32,
) -> bool {
    let want = brute_force(shapes, o, d, t_max);
    let got = geo.intersect(&Ray::new(o, d), t_max);
    match (want, got) {
        (None, None) => {}
        (Some((t, s, p)), Some(it)) => {
            assert_eq!((it.shape, it.prim, it.t), (s, p, t), "ray {o} {d}");
        }
        (w, g) => panic!("ray {o} {d}: brute force {w:?}, bvh {g:?}"),
    }
    assert_eq!(
        geo.occluded(&Ray::new(o, d), t_max),
        want.is_some(),
        "ray {o} {d}"
    );
    want.is_some()
}

/// A random soup of triangles of mixed sizes, some spheres and disks, in a unit-ish cube.
fn random_scene(seed: u64, tris: usize) -> Vec<Shape> {
    let mut rng = Rng::from_u64(seed);
    let mut v3 = |s: f32| Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * s;
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for i in 0..tris {
        let size = if i % 10 == 0 { 0.5 } else { 0.05 };
        let c = v3(2.0) - Vec3::ONE;
        for _ in 0..3 {
            positions.push(c + (v3(2.0) - Vec3::ONE) * size);
        }
        let b = 3 * i as u32;
        indices.push([b, b + 1, b + 2]);
    }
    let mut shapes = vec![
        Shape::mesh(Mesh {
            positions,
            indices,
            ..Default::default()
        })
        .unwrap(),
    ];
    for _ in 0..5 {
        let c = v3(2.0) - Vec3::ONE;
        let r = 0.02 + v3(0.2).x;
        shapes.push(Shape::sphere(c, r, false).unwrap());
        let m = Mat4::from_translation(v3(2.0) - Vec3::ONE)
            * Mat4::from_axis_angle((v3(2.0) - Vec3::ONE).normalize(), 1.3)
            * Mat4::from_scale(Vec3::splat(0.3));
        shapes.push(
            Shape::new(ShapeKind::Disk(
                Disk::new(Transform::new(m).unwrap(), false).unwrap(),
            ))
            .unwrap(),
        );
    }
    shapes.push(Shape::mesh(procedural::displaced_sphere(4, seed)).unwrap());
    shapes
}

fn random_ray(rng: &mut Rng) -> (Vec3, Vec3) {
    let o = (Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 2.0 - Vec3::ONE) * 1.5;
    let mut d = warp::square_to_uniform_sphere(rng.next_2d());
    // Some axis-aligned and axis-parallel directions (zero components in the slab test).
    match (rng.next_1d() * 8.0) as u32 {
        0 => d = Vec3::X * d.x.signum(),
        1 => d = Vec3::new(0.0, d.y, d.z).normalize(),
        2 => d = Vec3::new(d.x, -0.0, 0.0).normalize(),
        _ => {}
    }
    (o, d)
}

#[test]
fn bvh_matches_brute_force_on_random_scenes() {
    for seed in 0..3 {
        let shapes = random_scene(seed, 3000);
        let geo = Aggregate::new(shapes.clone());
        let mut rng = Rng::from_u64(100 + seed);
        let mut hits = 0;
        for _ in 0..3000 {
            let (o, d) = random_ray(&mut rng);
            let t_max = if rng.next_1d() < 0.3 {
                0.5 + rng.next_1d()
            } else {
                f32::INFINITY
            };
            hits += agrees_with_brute_force(&shapes, &geo, o, d, t_max) as u32;
        }
        assert!(hits > 1000, "{hits}");
        let st = geo.bvh().stats();
        assert!(st.max_leaf_size as usize <= bvh::MAX_LEAF && st.primitives > 3000);
    }
}

#[test]
fn bvh_matches_brute_force_on_sphere_clusters() {
    // Leaves of spheres only (tested 4 at a time): clusters of small spheres, concentric
    // shells and a sphere inside another, with a few triangles and disks in other leaves;
    // rays from anywhere, including from sphere surfaces.
    let mut rng = Rng::from_u64(21);
    let v3 = |rng: &mut Rng, s: f32| {
        Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * (2.0 * s) - Vec3::splat(s)
    };
    let mut shapes = random_scene(7, 20);
    let mut centres = Vec::new();
    for _ in 0..12 {
        let cluster = v3(&mut rng, 1.0);
        for _ in 0..10 {
            let c = cluster + v3(&mut rng, 0.15);
            let r = 0.01 + 0.05 * rng.next_1d();
            shapes.push(Shape::sphere(c, r, false).unwrap());
            centres.push((c, r));
        }
    }
    for k in 1..4 {
        shapes.push(Shape::sphere(Vec3::new(0.3, -0.2, 0.1), 0.1 * k as f32, k == 2).unwrap());
    }
    let geo = Aggregate::new(shapes.clone());
    let mut hits = 0;
    for i in 0..20_000 {
        let (o, d) = if i % 4 == 0 {
            let (c, r) = centres[i / 4 % centres.len()];
            let n = warp::square_to_uniform_sphere(rng.next_2d());
            (c + n * r, warp::square_to_uniform_sphere(rng.next_2d()))
        } else {
            random_ray(&mut rng)
        };
        let t_max = [f32::INFINITY, 0.7, 0.05][i % 3];
        hits += agrees_with_brute_force(&shapes, &geo, o, d, t_max) as u32;
    }
    assert!(hits > 5_000, "{hits}");
}

#[test]
fn a_non_finite_ray_hits_nothing() {
    // Overflowed camera or transform arithmetic gives such rays: no hit, no panic, in the
    // static BVH and through the moving instances' path alike.
    let geo = Aggregate::new(random_scene(7, 500));
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let origins = [
        Vec3::new(nan, 0.0, 0.0),
        Vec3::splat(inf),
        Vec3::new(0.0, -inf, 0.0),
    ];
    let dirs = [
        Vec3::new(0.0, 0.0, nan),
        Vec3::new(inf, 0.0, 0.0),
        Vec3::splat(nan),
    ];
    for (o, d) in origins
        .iter()
        .flat_map(|o| dirs.iter().map(move |d| (*o, *d)))
    {
        for (o, d) in [(o, Vec3::Z), (Vec3::ZERO, d), (o, d)] {
            for t_max in [f32::INFINITY, 1.0, nan] {
                let r = Ray::new(o, d);
                assert!(geo.intersect(&r, t_max).is_none(), "{o} {d} {t_max}");
                assert!(!geo.occluded(&r, t_max), "{o} {d} {t_max}");
            }
        }
    }
    // A finite ray with a NaN t_max hits nothing either, a finite one still hits.
    let r = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
    assert!(geo.intersect(&r, nan).is_none());
    assert!(geo.intersect(&r, f32::INFINITY).is_some());
}

#[test]
fn bvh_handles_degenerate_inputs() {
    // Empty scene.
    let geo = Aggregate::new(vec![]);
    assert!(
        geo.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), f32::INFINITY)
            .is_none()
    );
    assert!(!geo.occluded(&Ray::new(Vec3::ZERO, Vec3::Z), f32::INFINITY));
    assert!(geo.bounds().is_empty());
    // One triangle: the root is a leaf.
    let geo = Aggregate::new(vec![
        Shape::mesh(Mesh::rectangle(&Transform::IDENTITY)).unwrap(),
    ]);
    let it = geo
        .intersect(&Ray::new(Vec3::new(0.1, 0.1, 1.0), -Vec3::Z), f32::INFINITY)
        .unwrap();
    assert_eq!(it.t, 1.0);
    // Many triangles with the same centroid (no SAH split possible) and stacked copies: the
    // median fallback must still give leaves ≤ MAX_LEAF and correct hits.
    let mut m = Mesh::default();
    for k in 0..200u32 {
        let z = (k / 2) as f32 * 0.01;
        let s = 1.0 + (k % 7) as f32;
        m.positions.extend([
            Vec3::new(-s, -s, z),
            Vec3::new(2.0 * s, -s, z),
            Vec3::new(-s, 2.0 * s, z),
        ]);
        m.indices.push([3 * k, 3 * k + 1, 3 * k + 2]);
    }
    let shapes = vec![Shape::mesh(m).unwrap()];
    let geo = Aggregate::new(shapes.clone());
    assert!(geo.bvh().stats().max_leaf_size as usize <= bvh::MAX_LEAF);
    let mut rng = Rng::from_u64(9);
    for _ in 0..500 {
        let o = Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, 5.0);
        let d = Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, -1.0);
        let want = brute_force(&shapes, o, d, f32::INFINITY).unwrap();
        let got = geo.intersect(&Ray::new(o, d), f32::INFINITY).unwrap();
        assert_eq!(got.t, want.0);
    }
    // Degenerate (zero-area) triangles are left out and never hit.
    let mut m = Mesh::rectangle(&Transform::IDENTITY);
    m.indices.push([0, 0, 1]);
    let geo = Aggregate::new(vec![Shape::mesh(m).unwrap()]);
    assert_eq!(geo.bvh().stats().primitives, 2);
}

#[test]
fn closed_mesh_is_watertight() {
    // Rays from inside a closed, finely tessellated mesh must all hit it, including rays aimed
    // exactly at its vertices (where 6 triangles meet).
    let m = procedural::displaced_sphere(24, 3);
    let verts = m.positions.clone();
    let geo = Aggregate::new(vec![Shape::mesh(m).unwrap()]);
    let mut rng = Rng::from_u64(4);
    for o in [Vec3::ZERO, Vec3::new(0.1, -0.2, 0.05)] {
        for i in 0..20_000 {
            let d = if i % 2 == 0 {
                warp::square_to_uniform_sphere(rng.next_2d())
            } else {
                verts[(i / 2) % verts.len()] - o
            };
            assert!(
                geo.intersect(&Ray::new(o, d), f32::INFINITY).is_some(),
                "leak along {d}"
            );
            assert!(geo.occluded(&Ray::new(o, d), f32::INFINITY));
        }
    }
}

#[test]
fn intersection_reports_shape_and_prim_indices() {
    let shapes = procedural::cornell_box();
    assert_eq!(
        shapes.iter().map(|s| s.primitive_count()).sum::<usize>(),
        36
    );
    let geo = Aggregate::new(shapes);
    // Straight up from the floor's centre hits the light (shape 7) before the ceiling.
    let it = geo
        .intersect(&Ray::new(Vec3::new(0.0, -0.5, 0.0), Vec3::Y), f32::INFINITY)
        .unwrap();
    assert_eq!(it.shape, 7);
    assert!((it.p.y - 0.99).abs() < 1e-6 && it.ng.y < 0.0, "{it:?}");
    // Towards −z from the front: the back wall (shape 2) faces +z.
    let it = geo
        .intersect(&Ray::new(Vec3::new(0.9, 0.9, 3.0), -Vec3::Z), f32::INFINITY)
        .unwrap();
    assert_eq!(it.shape, 2);
    assert!(it.prim < 2 && (it.ng - Vec3::Z).length() < 1e-6);
    let b = geo.bounds();
    // The tall box pokes 1 cm through the floor, as in Mitsuba's scene.
    assert!(
        b.min.abs_diff_eq(Vec3::new(-1.0, -1.01, -1.0), 1e-6) && b.max.abs_diff_eq(Vec3::ONE, 1e-6),
        "{b:?}"
    );
}

#[test]
fn geometry_is_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Aggregate>();
    check::<Shape>();
}

/// Animated shapes (instances beside the static BVH) agree exactly with brute force over every
/// shape at the ray's time, closest hit and any hit alike; their swept bounds hold them at every
/// time, so no hit is culled.
#[test]
fn instances_match_brute_force_at_each_time() {
    use crate::anim::AnimatedTransform;
    use crate::shape::{Sphere, to_object_ray};
    let mut shapes = random_scene(7, 500);
    let keys = |a: Mat4, b: Mat4| AnimatedTransform::new(&[(0.0, a), (0.5, b), (1.0, a)]).unwrap();
    let spin = |deg: f32| Mat4::from_rotation_y(deg.to_radians());
    shapes.push(
        Shape::animated(
            ShapeKind::Mesh(procedural::displaced_sphere(3, 1)),
            keys(
                Mat4::from_translation(Vec3::new(-0.5, 0.0, 0.0))
                    * Mat4::from_scale(Vec3::splat(0.3)),
                Mat4::from_translation(Vec3::new(0.6, 0.2, 0.1))
                    * spin(150.0)
                    * Mat4::from_scale(Vec3::new(0.2, 0.4, 0.3)),
            ),
        )
        .unwrap(),
    );
    shapes.push(
        Shape::animated(
            ShapeKind::Sphere(Sphere {
                center: Vec3::new(0.2, 0.0, 0.0),
                radius: 0.2,
                flip_normals: false,
                rotation: None,
            }),
            keys(
                Mat4::IDENTITY,
                Mat4::from_translation(Vec3::new(0.0, -0.8, 0.3)) * spin(90.0),
            ),
        )
        .unwrap(),
    );
    shapes.push(
        Shape::animated(
            ShapeKind::Mesh(Mesh::cube(&Transform::IDENTITY)),
            keys(
                Mat4::from_scale(Vec3::splat(0.25)),
                spin(170.0) * Mat4::from_scale(Vec3::new(0.5, 0.1, 0.25)),
            ),
        )
        .unwrap(),
    );
    let geo = Aggregate::new(shapes.clone());
    assert_eq!(geo.instance_count(), 3);
    let mut rng = Rng::from_u64(5);
    let (mut hits, mut moving_hits) = (0, 0);
    for _ in 0..6000 {
        let (o, d) = random_ray(&mut rng);
        let time = rng.next_1d() * 1.2 - 0.1;
        let ray = Ray { o, d, time };
        let t_max = if rng.next_1d() < 0.3 {
            0.5 + rng.next_1d()
        } else {
            f32::INFINITY
        };
        // Brute force: every shape in its own space at the ray's time.
        let mut want: Option<(f32, u32, u32)> = None;
        for (si, s) in shapes.iter().enumerate() {
            let local = match s.motion() {
                Some(m) => to_object_ray(&m.at_or_nearest(time), &ray),
                None => ray,
            };
            if let Some((t, _, p)) = brute_force(std::slice::from_ref(s), local.o, local.d, t_max) {
                if want.is_none_or(|w| t < w.0) {
                    want = Some((t, si as u32, p));
                }
            }
        }
        let got = geo.intersect(&ray, t_max);
        assert_eq!(
            geo.occluded(&ray, t_max),
            want.is_some(),
            "occluded, ray {o} {d} at {time}"
        );
        match (want, got) {
            (None, None) => {}
            (Some((t, s, p)), Some(it)) => {
                hits += 1;
                moving_hits += (s as usize >= shapes.len() - 3) as u32;
                assert_eq!((it.shape, it.prim), (s, p), "ray {o} {d} at {time}");
                assert_eq!(it.t, t);
                assert!(
                    geo.bounds().grow(it.p) == geo.bounds(),
                    "hit outside the bounds"
                );
            }
            (w, g) => panic!(
                "ray {o} {d} at {time}: brute force {w:?}, aggregate {:?}",
                g.map(|i| i.t)
            ),
        }
    }
    assert!(
        hits > 1000 && moving_hits > 60,
        "{hits} hits, {moving_hits} on moving shapes"
    );
}

#[test]
fn mitsuba_ray_offset_raises_every_hit_to_mitsubas_and_only_when_asked() {
    // Random triangles and spheres, hit from random points towards random points among them:
    // with the emulation every hit's offset is at least Mitsuba's (1 + max|p|)·ε_ray and
    // otherwise its own; without it, the hit's own error bound, far below Mitsuba's at these
    // scales. The hits themselves are the same.
    let shapes = random_scene(11, 300);
    let exact = Aggregate::new(shapes.clone());
    let mut mitsuba = Aggregate::new(shapes);
    mitsuba.use_mitsuba_ray_offset();
    let mut rng = Rng::from_u64(5);
    let (mut hits, mut raised) = (0, 0);
    for _ in 0..4000 {
        let o = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 6.0 - Vec3::splat(3.0);
        let target = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 2.0 - Vec3::ONE;
        let ray = Ray::new(o, (target - o).normalize());
        let (Some(a), Some(b)) = (
            exact.intersect(&ray, f32::INFINITY),
            mitsuba.intersect(&ray, f32::INFINITY),
        ) else {
            continue;
        };
        hits += 1;
        assert_eq!((a.shape, a.prim, a.t, a.p), (b.shape, b.prim, b.t, b.p));
        let floor = (1.0 + a.p.abs().max_element()) * MITSUBA_RAY_EPSILON;
        assert_eq!(b.offset, a.offset.max(floor));
        raised += (a.offset < floor) as u32;
    }
    assert!(
        hits > 1000 && raised > hits / 2,
        "{hits} hits, {raised} raised"
    );
}
