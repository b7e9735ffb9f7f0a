//! The primitives a shape hands to the aggregate: what to bound and what to intersect.
//!
//! A mesh is one primitive per non-degenerate triangle, a sphere or a disk is one. The
//! aggregate packs them in its own layout and intersects them with [`crate::shape::triangle`],
//! [`Sphere::intersect`] and [`DiskFrame::intersect`]; the shape computes the surface data of a
//! hit afterwards ([`crate::shape::Shape::compute_surface_interaction`]).

use super::{DiskFrame, Sphere};
use crate::geometry::{Aabb, Vec3};

/// One primitive in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    Triangle([Vec3; 3]),
    Sphere {
        center: Vec3,
        radius: f32,
    },
    /// A disk of squared radius `radius2` around `center`, unit normal `n`.
    Disk {
        center: Vec3,
        n: Vec3,
        radius2: f32,
    },
}

impl Primitive {
    /// A bounding box of the primitive.
    pub fn bounds(&self) -> Aabb {
        match *self {
            Primitive::Triangle([a, b, c]) => Aabb::from_point(a).grow(b).grow(c),
            Primitive::Sphere { center, radius } => {
                Aabb::new(center - Vec3::splat(radius), center + Vec3::splat(radius))
            }
            Primitive::Disk { center, n, radius2 } => {
                // Disk of radius r, normal n: half-extent r·sqrt(1 − n_i²) per axis.
                let r = radius2.sqrt();
                let e = (Vec3::ONE - n * n).max(Vec3::ZERO).map(f32::sqrt) * r;
                Aabb::new(center - e, center + e)
            }
        }
    }

    /// `t` in `(0, t_max)` of the closest hit along `o + t d`, with a triangle's barycentrics.
    /// (The aggregate uses its own packed copies; this is the reference it must agree with.)
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
        match *self {
            Primitive::Triangle([a, b, c]) => super::triangle::TriRay::new(o, d).intersect(
                &a.to_array(),
                &b.to_array(),
                &c.to_array(),
                t_max,
            ),
            Primitive::Sphere { center, radius } => {
                Sphere::intersect(center, radius, o, d, t_max).map(|t| (t, 0.0, 0.0))
            }
            Primitive::Disk { center, n, radius2 } => {
                DiskFrame::intersect(center, n, radius2, o, d, t_max).map(|t| (t, 0.0, 0.0))
            }
        }
    }
}
