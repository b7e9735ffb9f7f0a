use super::*;
use crate::geometry::{Aabb, Transform, Vec3};
use crate::sampling::Rng;
use glam::{Mat4, Quat};

fn close(a: &Mat4, b: &Mat4, tol: f32) -> bool {
    a.to_cols_array()
        .iter()
        .zip(b.to_cols_array())
        .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
}

fn random_trs(rng: &mut Rng) -> Mat4 {
    let axis = Vec3::new(
        rng.next_1d() - 0.5,
        rng.next_1d() - 0.5,
        rng.next_1d() - 0.5,
    );
    let q = Quat::from_axis_angle(axis.normalize(), rng.next_1d() * 6.0);
    let s = Vec3::new(
        0.2 + rng.next_1d() * 3.0,
        0.2 + rng.next_1d(),
        0.5 + rng.next_1d() * 2.0,
    );
    let t = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 20.0 - 10.0;
    Mat4::from_scale_rotation_translation(s, q, t)
}

#[test]
fn decomposition_recomposes_the_matrix() {
    let mut rng = Rng::from_u64(3);
    for _ in 0..200 {
        let m = random_trs(&mut rng);
        let d = Decomposed::new(&m).unwrap();
        assert!(close(&d.matrix().as_mat4(), &m, 1e-5), "{m:?}");
        // The rotation is proper and the stretch symmetric positive definite for T·R·S input.
        assert!((DMat3::from_quat(d.rotation).determinant() - 1.0).abs() < 1e-9);
        let s = d.stretch;
        assert!(
            (s - s.transpose())
                .to_cols_array()
                .iter()
                .all(|v| v.abs() < 1e-6)
        );
    }
    // A mirror keeps its reflection in the stretch.
    let m = Mat4::from_scale(Vec3::new(-1.0, 2.0, 1.0)) * Mat4::from_rotation_z(0.3);
    let d = Decomposed::new(&m).unwrap();
    assert!(close(&d.matrix().as_mat4(), &m, 1e-6));
    assert!(d.stretch.determinant() < 0.0);
    // Singular and non-affine matrices are refused.
    assert!(Decomposed::new(&Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0))).is_none());
    let mut p = Mat4::IDENTITY;
    p.x_axis.w = 0.5;
    assert!(Decomposed::new(&p).is_none());
}

#[test]
fn translation_rotation_and_scale_interpolate_separately() {
    let a = Mat4::IDENTITY;
    let b = Mat4::from_translation(Vec3::new(2.0, 0.0, 0.0))
        * Mat4::from_rotation_y(90f32.to_radians())
        * Mat4::from_scale(Vec3::new(3.0, 1.0, 1.0));
    let anim = AnimatedTransform::new(&[(0.0, a), (1.0, b)]).unwrap();
    let half = anim.at(0.5).unwrap();
    let expect = Mat4::from_translation(Vec3::new(1.0, 0.0, 0.0))
        * Mat4::from_rotation_y(45f32.to_radians())
        * Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0));
    assert!(close(&half.m, &expect, 1e-5), "{:?}", half.m);
    // The inverse comes along.
    assert!(close(&(half.m * half.inv), &Mat4::IDENTITY, 1e-5));
    // Constant angular speed: a quarter of the way is a quarter of the angle (slerp, not nlerp).
    let q = anim.decomposed_at(0.25).rotation;
    let angle = 2.0 * q.w.abs().min(1.0).acos();
    assert!(
        (angle.to_degrees() - 22.5).abs() < 1e-6,
        "{}",
        angle.to_degrees()
    );
}

#[test]
fn held_outside_the_keys_and_exact_at_them() {
    let k0 = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
    let k1 = Mat4::from_rotation_x(1.0) * Mat4::from_scale(Vec3::splat(2.0));
    let k2 = Mat4::from_translation(Vec3::new(-4.0, 0.0, 1.0));
    let anim = AnimatedTransform::new(&[(1.0, k0), (2.0, k1), (4.0, k2)]).unwrap();
    assert_eq!(anim.time_range(), (1.0, 4.0));
    for (t, m) in [(-5.0, k0), (1.0, k0), (2.0, k1), (4.0, k2), (9.0, k2)] {
        assert!(close(&anim.at(t).unwrap().m, &m, 1e-6), "t = {t}");
    }
    // Between the second and third key only those two matter.
    let d = anim.decomposed_at(3.0);
    let (a, b) = (Decomposed::new(&k1).unwrap(), Decomposed::new(&k2).unwrap());
    assert_eq!(d, a.lerp(&b, 0.5));
}

#[test]
fn equal_keys_are_the_static_transform() {
    let mut rng = Rng::from_u64(8);
    for _ in 0..20 {
        let m = random_trs(&mut rng);
        let anim = AnimatedTransform::new(&[(0.0, m), (0.5, m), (1.0, m)]).unwrap();
        for t in [0.0, 0.1, 0.37, 0.5, 0.9, 1.0] {
            assert!(close(&anim.at(t).unwrap().m, &m, 1e-5));
        }
    }
}

#[test]
fn shortest_arc_is_taken() {
    // −170° about z written as +190°: the keys' quaternions may have either sign.
    let a = Mat4::from_rotation_z(0.0);
    let b = Mat4::from_rotation_z(190f32.to_radians());
    let anim = AnimatedTransform::new(&[(0.0, a), (1.0, b)]).unwrap();
    let m = anim.at(0.5).unwrap().m;
    let expect = Mat4::from_rotation_z(-85f32.to_radians());
    assert!(close(&m, &expect, 1e-5), "{m:?}");
}

#[test]
fn bad_keys_are_refused_naming_the_key() {
    let i = Mat4::IDENTITY;
    assert_eq!(
        AnimatedTransform::new(&[(0.0, i)]),
        Err(AnimError::TooFewKeys(1))
    );
    assert!(matches!(
        AnimatedTransform::new(&[(0.0, i), (f32::NAN, i)]),
        Err(AnimError::NonFiniteTime { key: 1, .. })
    ));
    assert!(matches!(
        AnimatedTransform::new(&[(0.0, i), (1.0, i), (1.0, i)]),
        Err(AnimError::NotIncreasing { key: 2, .. })
    ));
    assert!(matches!(
        AnimatedTransform::new(&[(1.0, i), (0.5, i)]),
        Err(AnimError::NotIncreasing { key: 1, .. })
    ));
    let flat = Mat4::from_scale(Vec3::new(1.0, 1.0, 0.0));
    assert_eq!(
        AnimatedTransform::new(&[(0.0, i), (1.0, flat)]),
        Err(AnimError::Singular { key: 1 })
    );
    let half = Mat4::from_rotation_y(std::f32::consts::PI);
    let e = AnimatedTransform::new(&[(0.0, i), (1.0, Mat4::from_rotation_y(1.0)), (2.0, half)]);
    assert!(
        e.is_ok(),
        "two steps of less than a half turn each are fine"
    );
    let e = AnimatedTransform::new(&[(0.0, i), (1.0, half)]).unwrap_err();
    assert!(matches!(e, AnimError::HalfTurn { key: 1, .. }), "{e:?}");
    assert!(e.to_string().contains("add a key"), "{e}");
}

#[test]
fn mirroring_between_keys_is_refused_and_errors_locate_themselves() {
    let i = Mat4::IDENTITY;
    let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    let e = AnimatedTransform::new(&[(0.0, i), (1.0, mirror)]).unwrap_err();
    assert_eq!(e, AnimError::MirrorFlip { key: 1 });
    assert_eq!(e.location(), "keys[1].to_world");
    assert!(e.reason().starts_with("mirrors"), "{}", e.reason());
    // Both mirrored is a mirrored object that moves: fine.
    let moved = Mat4::from_translation(Vec3::X) * mirror;
    assert!(AnimatedTransform::new(&[(0.0, mirror), (1.0, moved)]).is_ok());
    let e = AnimatedTransform::new(&[(0.0, i), (0.0, i)]).unwrap_err();
    assert_eq!(e.location(), "keys[1].time");
    assert!(
        e.reason().starts_with("times must increase"),
        "{}",
        e.reason()
    );
    assert_eq!(AnimError::TooFewKeys(0).location(), "keys");
}

#[test]
fn motion_bounds_contain_the_object_at_every_time() {
    let mut rng = Rng::from_u64(21);
    for case in 0..60 {
        let n = 2 + case % 3;
        let mut keys = Vec::new();
        let mut m = random_trs(&mut rng);
        for k in 0..n {
            keys.push((k as f32 * 0.7, m));
            // Next key: less than a half turn away.
            let axis = Vec3::new(
                rng.next_1d() - 0.5,
                rng.next_1d() - 0.5,
                rng.next_1d() + 0.1,
            );
            let turn = Mat4::from_axis_angle(axis.normalize(), rng.next_1d() * 2.8);
            let shift = Mat4::from_translation(Vec3::splat(rng.next_1d() * 4.0 - 2.0));
            m = shift * m * turn * Mat4::from_scale(Vec3::splat(0.5 + rng.next_1d()));
        }
        let anim = AnimatedTransform::new(&keys).unwrap();
        let b = Aabb::new(Vec3::new(-1.0, -0.5, 0.2), Vec3::new(0.3, 2.0, 1.5));
        let mb = anim.motion_bounds(&b);
        let (t0, t1) = anim.time_range();
        for j in 0..400 {
            let t = t0 - 0.2 + (t1 - t0 + 0.4) * (j as f32 / 399.0);
            let x =
                b.min + (b.max - b.min) * Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d());
            let p = anim.at(t).unwrap().point(x);
            assert!(
                p.cmpge(mb.min).all() && p.cmple(mb.max).all(),
                "case {case}: {p} at t = {t} outside {mb:?}"
            );
        }
        // Conservative, not absurd: no wider than the keys' boxes grown by the full radius.
        let r = b.min.abs().max(b.max.abs()).length() * 3.0 * 2.0;
        let loose = keys.iter().fold(Aabb::EMPTY, |acc, (_, m)| {
            acc.union(Transform::new(*m).unwrap().bounds(&b))
        });
        assert!(mb.extent().max_element() <= loose.extent().max_element() + 2.0 * r);
    }
    // Translation only: exactly the union of the two keys' boxes (up to rounding).
    let a = Mat4::IDENTITY;
    let c = Mat4::from_translation(Vec3::new(3.0, 0.0, 0.0));
    let anim = AnimatedTransform::new(&[(0.0, a), (1.0, c)]).unwrap();
    let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
    let mb = anim.motion_bounds(&b);
    assert!((mb.min - Vec3::ZERO).abs().max_element() < 1e-5);
    assert!((mb.max - Vec3::new(4.0, 1.0, 1.0)).abs().max_element() < 1e-5);
}

#[test]
fn motion_is_static_or_keyed() {
    let t = Transform::new(Mat4::from_translation(Vec3::Y)).unwrap();
    let s = Motion::Static(t);
    assert!(!s.is_animated());
    assert_eq!(s.at(123.0), t);
    let a = Motion::Animated(AnimatedTransform::new(&[(0.0, Mat4::IDENTITY), (2.0, t.m)]).unwrap());
    assert!(a.is_animated());
    assert!(close(
        &a.at(1.0).m,
        &Mat4::from_translation(Vec3::Y * 0.5),
        1e-6
    ));
}
