//! Warps from [0,1)² to directions and surfaces, each with its density.

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// Concentric map of the square onto the unit disk (Shirley & Chiu 1997).
#[inline]
pub fn square_to_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    // θ = π/4 · (y/x) on the wedges |x| > |y|, π/2 − π/4 · (x/y) on the others, whose (cos θ,
    // sin θ) is (sin a, cos a) of a = π/4 · (x/y): |a| ≤ π/4 either way.
    // Branch-free: which wedge is a coin flip per sample, so a branch would be mispredicted
    // half the time; the selects keep the same operations on the same values.
    let wide = o.x.abs() > o.y.abs();
    let (num, den) = if wide { (o.y, o.x) } else { (o.x, o.y) };
    let (s, c) = sin_cos_quarter_pi((PI / 4.0) * (num / den));
    let (a, b) = if wide { (c, s) } else { (s, c) };
    den * Vec2::new(a, b)
}

/// `(sin a, cos a)` for |a| ≤ π/4 by their Taylor polynomials to degree 9 and 8 (truncation
/// below 2·10⁻⁹, under half an f32 ulp of the results), in Horner form: no libm call on the
/// hot path of every diffuse bounce.
#[inline]
fn sin_cos_quarter_pi(a: f32) -> (f32, f32) {
    let a2 = a * a;
    let s = a
        * (1.0
            + a2 * (-1.0 / 6.0
                + a2 * (1.0 / 120.0 + a2 * (-1.0 / 5040.0 + a2 * (1.0 / 362_880.0)))));
    let c = 1.0 + a2 * (-0.5 + a2 * (1.0 / 24.0 + a2 * (-1.0 / 720.0 + a2 * (1.0 / 40_320.0))));
    (s, c)
}

/// Cosine-weighted hemisphere about +z (Malley's method); pdf = cos θ / π.
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_uniform_disk_concentric(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

#[inline]
pub fn cosine_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z > 0.0 { v.z * FRAC_1_PI } else { 0.0 }
}

/// Uniform direction on the unit sphere; pdf = 1/(4π).
#[inline]
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.y;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.x;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub const UNIFORM_SPHERE_PDF: f32 = 1.0 / (4.0 * PI);

/// Uniform direction in the cone of half-angle acos(cos_max) about +z; pdf = 1/(2π(1 − cos_max)).
#[inline]
pub fn square_to_uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let cos_t = (1.0 - u.y) + u.y * cos_max;
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = 2.0 * PI * u.x;
    Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)
}

#[inline]
pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

/// Uniform barycentrics (b1, b2) on a triangle (Heitz 2019 low-distortion map).
#[inline]
pub fn square_to_uniform_triangle(u: Vec2) -> Vec2 {
    let (mut b0, mut b1);
    if u.y > u.x {
        b0 = u.x / 2.0;
        b1 = u.y - b0;
    } else {
        b1 = u.y / 2.0;
        b0 = u.x - b1;
    }
    // Keep the result inside the triangle for u at the edges.
    b0 = b0.clamp(0.0, 1.0);
    b1 = b1.clamp(0.0, 1.0 - b0);
    Vec2::new(b0, b1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warps_stay_in_domain() {
        for i in 0..64 {
            for j in 0..64 {
                let u = Vec2::new(i as f32 / 63.0, j as f32 / 63.0) * 0.999_999;
                assert!(square_to_uniform_disk_concentric(u).length() <= 1.0 + 1e-6);
                let h = square_to_cosine_hemisphere(u);
                assert!(h.z >= 0.0 && (h.length() - 1.0).abs() < 1e-5);
                let b = square_to_uniform_triangle(u);
                assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
                let c = square_to_uniform_cone(u, 0.8);
                assert!(c.z >= 0.8 - 1e-6);
            }
        }
    }

    #[test]
    fn quarter_pi_sin_cos_matches_libm() {
        let mut worst = 0.0f32;
        for i in 0..=20_000 {
            let a = (i as f32 / 10_000.0 - 1.0) * (PI / 4.0);
            let (s, c) = sin_cos_quarter_pi(a);
            let (s0, c0) = (a as f64).sin_cos();
            worst = worst
                .max((s as f64 - s0).abs() as f32)
                .max((c as f64 - c0).abs() as f32);
        }
        assert!(worst < 1.5e-7, "worst error {worst}");
    }

    #[test]
    fn concentric_disk_keeps_the_wedges_and_the_radius() {
        for &(x, y) in &[
            (0.9, 0.2),
            (0.2, 0.9),
            (-0.7, 0.1),
            (0.1, -0.7),
            (-0.5, -0.5),
            (0.5, 0.5),
        ] {
            let u = Vec2::new(x * 0.5 + 0.5, y * 0.5 + 0.5);
            let d = square_to_uniform_disk_concentric(u);
            let r = f32::max(f32::abs(x), f32::abs(y));
            assert!((d.length() - r).abs() < 1e-6, "{x},{y}: {d}");
            let theta = if x.abs() > y.abs() {
                (PI / 4.0) * (y / x)
            } else {
                PI / 2.0 - (PI / 4.0) * (x / y)
            };
            let radius = if x.abs() > y.abs() { x } else { y };
            let e = radius * Vec2::new(theta.cos(), theta.sin());
            assert!((d - e).length() < 1e-6, "{x},{y}: {d} vs {e}");
        }
    }
}
