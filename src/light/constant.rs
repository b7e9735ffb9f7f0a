//! `constant`: uniform radiance from every direction at infinity (an environment).
//!
//! ```json
//! { "type": "constant", "radiance": 0.5 }
//! ```
//! | name | type | default | unit |
//! |---|---|---|---|
//! | `radiance` | spectrum (illuminant) | 1 (× D65) | W·m⁻²·sr⁻¹·nm⁻¹ |
//!
//! Sampled uniformly over the sphere (Mitsuba's `constant`); occluded by everything.

use super::{Emitter, LightSample};
use crate::accel::Aggregate;
use crate::geometry::{Vec2, Vec3};
use crate::sampling::warp;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct ConstantLight {
    pub radiance: Spectrum,
}

impl Emitter for ConstantLight {
    fn is_delta(&self) -> bool {
        false
    }

    fn is_environment(&self) -> bool {
        true
    }

    fn sample_li(
        &self,
        _aggregate: &Aggregate,
        _ref_p: Vec3,
        _time: f32,
        wl: &SampledWavelengths,
        u: Vec2,
    ) -> Option<LightSample> {
        let wi = warp::square_to_uniform_sphere(u);
        Some(LightSample {
            wi,
            dist: f32::INFINITY,
            p: Vec3::ZERO,
            n: Vec3::ZERO,
            pdf: warp::UNIFORM_SPHERE_PDF,
            li: self.radiance.eval(wl),
            delta: false,
        })
    }

    fn pdf_li(&self, _: &Aggregate, _: Vec3, _: f32, _: Vec3, _: Vec3) -> f32 {
        warp::UNIFORM_SPHERE_PDF
    }

    #[inline]
    fn eval_environment(&self, _d: Vec3, wl: &SampledWavelengths) -> SampledSpectrum {
        self.radiance.eval(wl)
    }

    /// The power a sphere of the scene's radius receives: 4π² R² L̄.
    fn power(&self, _aggregate: &Aggregate, scene_radius: f32) -> f32 {
        4.0 * PI * PI * scene_radius * scene_radius * self.radiance.mean()
    }

    fn infinite_importance(&self) -> f32 {
        PI * PI * self.radiance.mean()
    }
}
