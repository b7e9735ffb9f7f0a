//! `directional`: a distant light, parallel rays of one direction.
//!
//! ```json
//! { "type": "directional", "direction": [0, -1, 0], "irradiance": 2 }
//! ```
//! | name | type | default | unit |
//! |---|---|---|---|
//! | `direction` | [x, y, z] (direction of travel, normalised) | [0, 0, 1] | — |
//! | `irradiance` | spectrum (illuminant) | 1 (× D65) | W·m⁻²·nm⁻¹ perpendicular to the beam |
//! | `to_world` | transform, static or keyed | identity | turns `direction` (object space, as a vector) |
//!
//! A delta light: invisible to camera and BSDF rays, no MIS. A static `to_world` is applied to
//! `direction` when the scene is built; keys turn it at each path's time.

use super::{Emitter, LightSample};
use crate::accel::Aggregate;
use crate::anim::AnimatedTransform;
use crate::geometry::{Vec2, Vec3};
use crate::spectrum::{SampledWavelengths, Spectrum};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct DirectionalLight {
    /// Unit direction the light travels (in object space when `motion` is given).
    pub direction: Vec3,
    pub irradiance: Spectrum,
    pub motion: Option<Box<AnimatedTransform>>,
}

impl DirectionalLight {
    /// The unit world direction of travel at `time`.
    #[inline]
    pub fn direction_at(&self, time: f32) -> Vec3 {
        match &self.motion {
            None => self.direction,
            Some(m) => m.at_or_nearest(time).vector(self.direction).normalize(),
        }
    }
}

impl Emitter for DirectionalLight {
    fn is_delta(&self) -> bool {
        true
    }

    fn sample_li(
        &self,
        _aggregate: &Aggregate,
        _ref_p: Vec3,
        time: f32,
        wl: &SampledWavelengths,
        _u: Vec2,
    ) -> Option<LightSample> {
        Some(LightSample {
            wi: -self.direction_at(time),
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

    fn infinite_importance(&self) -> f32 {
        PI * self.irradiance.mean()
    }
}
