//! Ray sets shared by the BVH benchmark and the obvhs comparison (same rays, same order).

use neumann::geometry::{Aabb, Vec3};
use neumann::sampling::{Rng, warp};

/// `n` incoherent rays: origins uniform in `bounds`, directions uniform on the sphere.
pub fn incoherent(bounds: Aabb, n: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut rng = Rng::from_u64(seed);
    (0..n)
        .map(|_| {
            let u = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d());
            let o = bounds.min + u * bounds.extent();
            (o, warp::square_to_uniform_sphere(rng.next_2d()))
        })
        .collect()
}

/// Primary-like coherent rays: a `w × h` pinhole camera at `eye` looking at `target` with a
/// vertical field of view `fov_deg`, one ray per pixel centre, in 8×8 tile order (as a
/// tile-based renderer traces them). Directions are unit length.
pub fn primary(eye: Vec3, target: Vec3, fov_deg: f32, w: usize, h: usize) -> Vec<(Vec3, Vec3)> {
    let fwd = (target - eye).normalize();
    let right = fwd.cross(Vec3::Y).normalize();
    let up = right.cross(fwd);
    let t = (0.5 * fov_deg.to_radians()).tan();
    let aspect = w as f32 / h as f32;
    let mut rays = Vec::with_capacity(w * h);
    for ty in (0..h).step_by(8) {
        for tx in (0..w).step_by(8) {
            for y in ty..(ty + 8).min(h) {
                for x in tx..(tx + 8).min(w) {
                    let sx = (2.0 * (x as f32 + 0.5) / w as f32 - 1.0) * t * aspect;
                    let sy = (1.0 - 2.0 * (y as f32 + 0.5) / h as f32) * t;
                    rays.push((eye, (fwd + sx * right + sy * up).normalize()));
                }
            }
        }
    }
    rays
}
