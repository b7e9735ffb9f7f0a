//! `point`: an isotropic point light.
//!
//! ```json
//! { "type": "point", "position": [0, 4, 0], "intensity": 10 }
//! ```
//! | name | type | default | unit |
//! |---|---|---|---|
//! | `position` | [x, y, z] | [0, 0, 0] | m |
//! | `intensity` | spectrum (illuminant) | 1 (× D65) | W·sr⁻¹·nm⁻¹ |
//! | `to_world` | transform, static or keyed | identity | places `position` (object space) |
//!
//! A delta light: invisible to camera and BSDF rays, no MIS. A static `to_world` is applied to
//! `position` when the scene is built; keys move it at each path's time.

use super::{Emitter, LightBounds, LightSample};
use crate::accel::Aggregate;
use crate::anim::AnimatedTransform;
use crate::geometry::{Aabb, Vec2, Vec3};
use crate::spectrum::{SampledWavelengths, Spectrum};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct PointLight {
    /// World position, or object-space position when `motion` is given.
    pub position: Vec3,
    pub intensity: Spectrum,
    pub motion: Option<Box<AnimatedTransform>>,
}

impl PointLight {
    /// The world position at `time`.
    #[inline]
    pub fn position_at(&self, time: f32) -> Vec3 {
        match &self.motion {
            None => self.position,
            Some(m) => m.at_or_nearest(time).point(self.position),
        }
    }
}

impl Emitter for PointLight {
    fn is_delta(&self) -> bool {
        true
    }

    fn sample_li(
        &self,
        _aggregate: &Aggregate,
        ref_p: Vec3,
        time: f32,
        wl: &SampledWavelengths,
        _u: Vec2,
    ) -> Option<LightSample> {
        let position = self.position_at(time);
        let d = position - ref_p;
        let dist2 = d.length_squared();
        if dist2 <= 0.0 {
            return None;
        }
        let dist = dist2.sqrt();
        Some(LightSample {
            wi: d / dist,
            dist,
            p: position,
            n: Vec3::ZERO,
            pdf: 1.0,
            li: self.intensity.eval(wl) / dist2,
            delta: true,
        })
    }

    fn pdf_li(&self, _: &Aggregate, _: Vec3, _: f32, _: Vec3, _: Vec3) -> f32 {
        0.0
    }

    fn power(&self, _aggregate: &Aggregate, _scene_radius: f32) -> f32 {
        4.0 * PI * self.intensity.mean()
    }

    /// Its position (a moving light: the box swept over its keys), emitting every way.
    fn bounds(&self, aggregate: &Aggregate) -> Option<LightBounds> {
        let at = Aabb::from_point(self.position);
        let bounds = match &self.motion {
            None => at,
            Some(m) => m.motion_bounds(&at),
        };
        Some(LightBounds::isotropic(bounds, self.power(aggregate, 0.0)))
    }
}
