//! Smooth conductor (Mitsuba `conductor`): a perfect mirror weighted by the exact unpolarised
//! conductor Fresnel reflectance, one-sided.
//!
//! ```json
//! { "type": "conductor", "material": "Au" }
//! { "type": "conductor", "eta": 0.2, "k": 3.9, "specular_reflectance": 0.9 }
//! ```
//! | name | type | default |
//! |---|---|---|
//! | `material` | preset name ([`super::ior::CONDUCTOR_PRESETS`]) | `"none"` (η = 0, k = 1: R = 1) |
//! | `eta`, `k` | spectrum (unbounded), instead of `material` | 0, 1 |
//! | `specular_reflectance` | spectrum or texture (bounded) | 1 |

use super::fresnel::{fresnel_conductor, reflect_z};
use super::{BsdfFlags, BsdfSample, Bxdf};
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct Conductor {
    /// Real part of the relative complex IOR.
    pub eta: Spectrum,
    /// Imaginary part (extinction coefficient).
    pub k: Spectrum,
    pub specular_reflectance: Texture,
}

impl Conductor {
    /// Reflectance F(cos θi)·specular_reflectance, i.e. the sample weight of the mirror lobe.
    #[inline]
    pub fn reflectance(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        cos_theta_i: f32,
    ) -> SampledSpectrum {
        fresnel_conductor(cos_theta_i, self.eta.eval(wl), self.k.eval(wl))
            * self.specular_reflectance.eval(uv, wl)
    }
}

impl Bxdf for Conductor {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA
    }

    /// Delta lobe only: zero for any given pair of directions.
    #[inline]
    fn eval(&self, _wl: &SampledWavelengths, _uv: Vec2, _wi: Vec3, _wo: Vec3) -> SampledSpectrum {
        SampledSpectrum::ZERO
    }

    #[inline]
    fn pdf(&self, _wl: &SampledWavelengths, _uv: Vec2, _wi: Vec3, _wo: Vec3) -> f32 {
        0.0
    }

    fn sample(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        wi: Vec3,
        _u1: f32,
        _u2: Vec2,
    ) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        Some(BsdfSample {
            wo: reflect_z(wi),
            pdf: 1.0,
            weight: self.reflectance(wl, uv, wi.z),
            eta: 1.0,
            delta: true,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::ior::conductor_preset;

    fn preset(name: &str) -> Conductor {
        let (eta, k) = conductor_preset(name).unwrap();
        Conductor {
            eta,
            k,
            specular_reflectance: Spectrum::Constant(1.0).into(),
        }
    }

    #[test]
    fn none_is_a_perfect_mirror_and_one_sided() {
        let c = preset("none");
        let wl = SampledWavelengths::sample_visible(0.37);
        for z in [1.0f32, 0.5, 0.05] {
            let wi = Vec3::new((1.0 - z * z).sqrt(), 0.0, z);
            let s = c
                .sample(&wl, Vec2::ZERO, wi, 0.5, Vec2::splat(0.5))
                .unwrap();
            assert!((s.weight - SampledSpectrum::ONE).abs().max_component() < 1e-6);
            assert_eq!(s.wo, Vec3::new(-wi.x, -wi.y, wi.z));
            assert!(s.delta && s.pdf == 1.0 && s.eta == 1.0);
            assert_eq!(c.eval(&wl, Vec2::ZERO, wi, s.wo), SampledSpectrum::ZERO);
            assert_eq!(c.pdf(&wl, Vec2::ZERO, wi, s.wo), 0.0);
        }
        assert!(
            c.sample(&wl, Vec2::ZERO, Vec3::new(0.0, 0.6, -0.8), 0.5, Vec2::ZERO)
                .is_none()
        );
        // specular_reflectance multiplies.
        let c = Conductor {
            specular_reflectance: Spectrum::Constant(0.25).into(),
            ..preset("none")
        };
        assert!(
            (c.sample(&wl, Vec2::ZERO, Vec3::Z, 0.0, Vec2::ZERO)
                .unwrap()
                .weight[2]
                - 0.25)
                .abs()
                < 1e-6
        );
    }

    /// Normal-incidence reflectance at 600 nm from the tabulated (n, k):
    /// R = ((n − 1)² + k²)/((n + 1)² + k²): Au (n 0.220, k 3.00) gives 0.916 and Cu (n 0.390,
    /// k 2.94) 0.853, on the steep rise of copper's reflectance between 550 and 650 nm.
    #[test]
    fn gold_and_copper_normal_reflectance_at_600nm() {
        let wl = SampledWavelengths::fixed([600.0, 450.0, 700.0, 600.0]);
        for (name, lo, hi) in [("Au", 0.91, 0.92), ("Cu", 0.85, 0.86)] {
            let c = preset(name);
            let (n, k) = (c.eta.eval_one(600.0), c.k.eval_one(600.0));
            let expect = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
            let r = c.reflectance(&wl, Vec2::ZERO, 1.0);
            assert!((r[0] - expect).abs() < 1e-5, "{name}: {} vs {expect}", r[0]);
            assert!((lo..hi).contains(&r[0]), "{name}: {}", r[0]);
            // Gold and copper reflect red better than blue.
            assert!(r[2] > r[1] + 0.2, "{name}: {r:?}");
        }
        // Silver and aluminium are bright everywhere in the visible.
        for name in ["Ag", "Al"] {
            let r = preset(name).reflectance(&wl, Vec2::ZERO, 1.0);
            assert!(r.min_component() > 0.85, "{name}: {r:?}");
        }
    }
}
