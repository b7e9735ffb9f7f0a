//! `directional`: a distant light, parallel rays of one direction.
//!
//! ```json
//! { "type": "directional", "direction": [0, -1, 0], "irradiance": 2 }
//! ```
//! | name | type | default | unit |
//! |---|---|---|---|
//! | `direction` | [x, y, z] (direction of travel, normalised) | [0, 0, 1] | — |
//! | `irradiance` | spectrum (illuminant) | 1 (× D65) | W·m⁻²·nm⁻¹ perpendicular to the beam |
//!
//! A delta light: invisible to camera and BSDF rays, no MIS.

use super::{Emitter, LightSample};
use crate::accel::Aggregate;
use crate::geometry::{Vec2, Vec3};
use crate::spectrum::{SampledWavelengths, Spectrum};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct DirectionalLight {
    /// Unit direction the light travels.
    pub direction: Vec3,
    pub irradiance: Spectrum,
}

impl Emitter for DirectionalLight {
    fn is_delta(&self) -> bool {
        true
    }

    fn sample_li(
        &self,
        _aggregate: &Aggregate,
        _ref_p: Vec3,
        _time: f32,
        wl: &SampledWavelengths,
        _u: Vec2,
    ) -> Option<LightSample> {
        Some(LightSample {
            wi: -self.direction,
            dist: f32::INFINITY,
            p: Vec3::ZERO,
            n: Vec3::ZERO,
            pdf: 1.0,
            li: self.irradiance.eval(wl),
            delta: true,
        })
    }

    fn pdf_li(&self, _: &Aggregate, _: Vec3, _: f32, _: Vec3, _: Vec3) -> f32 {
        0.0
    }

    /// The power through the scene's bounding disk.
    fn power(&self, _aggregate: &Aggregate, scene_radius: f32) -> f32 {
        PI * scene_radius * scene_radius * self.irradiance.mean()
    }
}
