//! Lambertian reflector (Mitsuba `diffuse`): `f = ρ/π`, one-sided.
//!
//! ```json
//! { "type": "diffuse", "reflectance": { "type": "rgb", "value": [0.8, 0.2, 0.2] } }
//! ```
//! | name | type | default |
//! |---|---|---|
//! | `reflectance` | spectrum or texture (bounded in [0, 1]) | 0.5 |

use super::{BsdfFlags, BsdfSample, Bxdf};
use crate::sampling::warp;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use crate::texture::Texture;
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

#[derive(Clone, Debug, PartialEq)]
pub struct Diffuse {
    pub reflectance: Texture,
}

impl Bxdf for Diffuse {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::SMOOTH
    }

    fn eval(&self, wl: &SampledWavelengths, uv: Vec2, wi: Vec3, wo: Vec3) -> SampledSpectrum {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return SampledSpectrum::ZERO;
        }
        self.reflectance.eval(uv, wl) * (FRAC_1_PI * wo.z)
    }

    fn pdf(&self, _wl: &SampledWavelengths, _uv: Vec2, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        warp::cosine_hemisphere_pdf(wo)
    }

    fn sample(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        wi: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let wo = warp::square_to_cosine_hemisphere(u2);
        let pdf = warp::cosine_hemisphere_pdf(wo);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample {
            wo,
            pdf,
            // (ρ/π · cos θo) / (cos θo / π) = ρ
            weight: self.reflectance.eval(uv, wl),
            eta: 1.0,
            delta: false,
        })
    }
}
