//! `area`: one-sided emission from a shape's surface, on the side its normal points to.
//!
//! ```json
//! { "type": "rectangle", "emitter": { "type": "area", "radiance": [1, 1, 1] } }
//! ```
//! | name | type | default | unit |
//! |---|---|---|---|
//! | `radiance` | spectrum (illuminant) | 1 (× D65) | W·m⁻²·sr⁻¹·nm⁻¹ |
//!
//! Sampled as the shape samples itself from a point ([`crate::shape::Shape::sample_direction`]);
//! the front is the side of the sample normal `n` (flip-aware), as Mitsuba's `area`.

use super::{Emitter, LightBounds, LightSample};
use crate::accel::Aggregate;
use crate::geometry::{Vec2, Vec3};
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct AreaLight {
    /// Index of the shape that emits.
    pub shape: u32,
    pub radiance: Spectrum,
}

impl Emitter for AreaLight {
    fn is_delta(&self) -> bool {
        false
    }

    fn sample_li(
        &self,
        aggregate: &Aggregate,
        ref_p: Vec3,
        time: f32,
        wl: &SampledWavelengths,
        u: Vec2,
    ) -> Option<LightSample> {
        let ds = aggregate
            .shape(self.shape)
            .sample_direction(ref_p, time, u)?;
        // One-sided: the light must face the reference point.
        if ds.pdf <= 0.0 || ds.n.dot(ds.wi) >= 0.0 {
            return None;
        }
        Some(LightSample {
            wi: ds.wi,
            dist: ds.dist,
            p: ds.p,
            n: ds.n,
            pdf: ds.pdf,
            li: self.radiance.eval(wl),
            delta: false,
        })
    }

    fn pdf_li(&self, aggregate: &Aggregate, ref_p: Vec3, time: f32, p: Vec3, n: Vec3) -> f32 {
        aggregate.shape(self.shape).pdf_direction(ref_p, time, p, n)
    }

    #[inline]
    fn le(&self, n: Vec3, wo: Vec3, wl: &SampledWavelengths) -> SampledSpectrum {
        if n.dot(wo) > 0.0 {
            self.radiance.eval(wl)
        } else {
            SampledSpectrum::ZERO
        }
    }

    fn power(&self, aggregate: &Aggregate, _scene_radius: f32) -> f32 {
        PI * aggregate.shape(self.shape).area() * self.radiance.mean()
    }

    /// The shape's box (swept over all times if it moves) and its cone of normals (the whole
    /// sphere for a sphere or a moving shape); light leaves each point in the hemisphere
    /// around its normal (θe = π/2), on the front side only.
    fn bounds(&self, aggregate: &Aggregate) -> Option<LightBounds> {
        let shape = aggregate.shape(self.shape);
        let (w, cos_theta_o) = shape.normal_bounds();
        Some(LightBounds {
            bounds: shape.bounds(),
            w,
            phi: self.power(aggregate, 0.0),
            cos_theta_o,
            cos_theta_e: 0.0,
            two_sided: false,
        })
    }
}
