//! Rough dielectric interface (Mitsuba `roughdielectric`): microfacet reflection and refraction
//! of Walter et al. 2007, "Microfacet Models for Refraction through Rough Surfaces", two-sided.
//!
//! With η the relative IOR in the direction of travel (η = int/ext when cos θi > 0, else its
//! inverse) and m the generalised half vector normalize(wi + η' wo) (η' = 1 for reflection, η for
//! refraction) turned to +z, `eval` (cosine included, radiance mode) is
//! * reflection: F(wi·m)·D(m)·G / (4 |cos θi|) · specular_reflectance;
//! * refraction: (1 − F)·D·G·|wi·m|·|wo·m| / (|cos θi|·(wi·m + η wo·m)²) · specular_transmittance
//!   (Walter's η² numerator cancels the 1/η² radiance compression).
//!
//! Sampling picks m (visible normals of the incident side, or D·cos θm with Walter's widened
//! roughness when `sample_visible` is false), then reflection with probability F(wi·m), else
//! refraction, exactly as Mitsuba; the weight is eval/pdf (see `bsdf/mod.rs` on how this differs
//! from Mitsuba when `sample_visible` is false). `BsdfSample::eta` is η on refraction, 1 on
//! reflection. A dispersive IOR uses the hero wavelength.
//!
//! ```json
//! { "type": "roughdielectric", "distribution": "ggx", "alpha": 0.2, "int_ior": "bk7", "ext_ior": 1.0 }
//! ```
//! | name | type | default |
//! |---|---|---|
//! | `distribution` | `"beckmann"` or `"ggx"` | `"beckmann"` |
//! | `alpha` or `alpha_u` + `alpha_v` | float (clamped ≥ 1e-4) | 0.1 |
//! | `sample_visible` | bool (sampling only) | true |
//! | `int_ior`, `ext_ior` | float or preset name; must differ | `"bk7"`, `"air"` |
//! | `specular_reflectance`, `specular_transmittance` | spectrum or texture (bounded) | 1 |

use super::fresnel::{fresnel_dielectric, reflect, refract};
use super::ior::Ior;
use super::microfacet::{Microfacet, MicrofacetDistribution, walter_sampling_scale};
use super::{BsdfFlags, BsdfSample, Bxdf};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct RoughDielectric {
    pub distribution: MicrofacetDistribution,
    pub alpha_u: f32,
    pub alpha_v: f32,
    pub sample_visible: bool,
    pub int_ior: Ior,
    pub ext_ior: Ior,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
}

impl RoughDielectric {
    /// Relative IOR η = int/ext at the hero wavelength.
    #[inline]
    pub fn eta(&self, wl: &SampledWavelengths) -> f32 {
        let l = wl.lambda[0];
        let eta = self.int_ior.eval(l) / self.ext_ior.eval(l);
        debug_assert!(eta != 1.0, "roughdielectric needs int_ior ≠ ext_ior");
        eta
    }

    #[inline]
    pub fn is_dispersive(&self) -> bool {
        self.int_ior.is_dispersive() || self.ext_ior.is_dispersive()
    }

    #[inline]
    fn distr(&self) -> Microfacet {
        Microfacet::new(self.distribution, self.alpha_u, self.alpha_v)
    }

    /// The distribution normals are sampled from.
    #[inline]
    fn sampling_distr(&self, d: Microfacet, cos_theta_i: f32) -> Microfacet {
        if self.sample_visible {
            d
        } else {
            d.scaled(walter_sampling_scale(cos_theta_i))
        }
    }

    /// The scalar value of either lobe (without the specular multiplier), for facet m.
    /// `eta` is the relative IOR in the direction of travel.
    #[inline]
    fn lobe_value(
        d: &Microfacet,
        wi: Vec3,
        wo: Vec3,
        m: Vec3,
        f: f32,
        eta: f32,
        reflect: bool,
    ) -> f32 {
        let dm = d.d(m);
        if dm == 0.0 {
            return 0.0;
        }
        let g = d.g(wi, wo, m);
        if reflect {
            f * dm * g / (4.0 * wi.z.abs())
        } else {
            let (wim, wom) = (wi.dot(m), wo.dot(m));
            let denom = wim + eta * wom;
            ((1.0 - f) * dm * g * wim * wom / (wi.z * denom * denom)).abs()
        }
    }

    /// dω_m/dω_o.
    #[inline]
    fn jacobian(wi: Vec3, wo: Vec3, m: Vec3, eta: f32, reflect: bool) -> f32 {
        let wom = wo.dot(m);
        if reflect {
            1.0 / (4.0 * wom.abs())
        } else {
            let denom = wi.dot(m) + eta * wom;
            (eta * eta * wom / (denom * denom)).abs()
        }
    }

    fn eval_pdf_impl(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        wi: Vec3,
        wo: Vec3,
        want_value: bool,
    ) -> (SampledSpectrum, f32) {
        let (ci, co) = (wi.z, wo.z);
        if ci == 0.0 || co == 0.0 {
            return (SampledSpectrum::ZERO, 0.0);
        }
        let eta_rel = self.eta(wl);
        let reflect = ci * co > 0.0;
        let eta = if ci > 0.0 { eta_rel } else { 1.0 / eta_rel };
        let m = wi + wo * if reflect { 1.0 } else { eta };
        let len = m.length();
        if len.is_nan() || len <= 0.0 {
            return (SampledSpectrum::ZERO, 0.0);
        }
        let m = m * (len.recip().copysign(m.z));
        let (wim, wom) = (wi.dot(m), wo.dot(m));
        let f = fresnel_dielectric(wim, eta_rel).f;
        let d = self.distr();
        // Facets seen from the wrong side contribute nothing (G1 = 0 there too).
        let pdf = if wim * ci > 0.0 && wom * co > 0.0 {
            let sd = self.sampling_distr(d, ci);
            let pm = sd.pdf(wi * ci.signum(), m, self.sample_visible);
            pm * if reflect { f } else { 1.0 - f } * Self::jacobian(wi, wo, m, eta, reflect)
        } else {
            0.0
        };
        if !want_value {
            return (SampledSpectrum::ZERO, pdf);
        }
        let v = Self::lobe_value(&d, wi, wo, m, f, eta, reflect);
        if v == 0.0 {
            return (SampledSpectrum::ZERO, pdf);
        }
        let spec = if reflect {
            &self.specular_reflectance
        } else {
            &self.specular_transmittance
        };
        (spec.eval(uv, wl) * v, pdf)
    }
}

impl Bxdf for RoughDielectric {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::SMOOTH
            .two_lobes()
            .dispersive_if(self.is_dispersive())
    }

    fn eval(&self, wl: &SampledWavelengths, uv: Vec2, wi: Vec3, wo: Vec3) -> SampledSpectrum {
        self.eval_pdf(wl, uv, wi, wo).0
    }

    fn pdf(&self, wl: &SampledWavelengths, uv: Vec2, wi: Vec3, wo: Vec3) -> f32 {
        self.eval_pdf_impl(wl, uv, wi, wo, false).1
    }

    /// `(eval, pdf)` sharing the half vector, Fresnel and distribution.
    fn eval_pdf(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        wi: Vec3,
        wo: Vec3,
    ) -> (SampledSpectrum, f32) {
        self.eval_pdf_impl(wl, uv, wi, wo, true)
    }

    fn sample(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        let ci = wi.z;
        if ci == 0.0 {
            return None;
        }
        let eta_rel = self.eta(wl);
        let d = self.distr();
        let sd = self.sampling_distr(d, ci);
        let (m, pdf_m) = sd.sample(wi * ci.signum(), u2, self.sample_visible);
        let wim = wi.dot(m);
        // A back-facing facet (only without visible-normal sampling) has G1 = 0.
        if pdf_m <= 0.0 || wim * ci <= 0.0 {
            return None;
        }
        let fr = fresnel_dielectric(wim, eta_rel);
        let reflect_lobe = u1 < fr.f;
        let (wo, lobe_p, eta, spec) = if reflect_lobe {
            let wo = reflect(wi, m);
            if wo.z * ci <= 0.0 {
                return None;
            }
            (wo, fr.f, 1.0, &self.specular_reflectance)
        } else {
            let wo = refract(wi, m, fr.cos_theta_t, fr.eta_ti);
            if wo.z * ci >= 0.0 || 1.0 - fr.f <= 0.0 {
                return None;
            }
            (wo, 1.0 - fr.f, fr.eta_it, &self.specular_transmittance)
        };
        let jac_eta = if reflect_lobe { 1.0 } else { fr.eta_it };
        let pdf = pdf_m * lobe_p * Self::jacobian(wi, wo, m, jac_eta, reflect_lobe);
        let v = Self::lobe_value(&d, wi, wo, m, fr.f, jac_eta, reflect_lobe);
        if !pdf.is_finite() || pdf <= 0.0 || v == 0.0 {
            return None;
        }
        Some(BsdfSample {
            wo,
            pdf,
            weight: spec.eval(uv, wl) * (v / pdf),
            eta,
            delta: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::Bsdf;
    use crate::bsdf::ior::sellmeier_preset;
    use crate::bsdf::tests::{check_sample_consistency, chi2_bsdf, incident_directions};
    use crate::sampling::Rng;
    use crate::spectrum::Spectrum;

    fn rough(
        distribution: MicrofacetDistribution,
        alpha_u: f32,
        alpha_v: f32,
        sample_visible: bool,
    ) -> RoughDielectric {
        RoughDielectric {
            distribution,
            alpha_u,
            alpha_v,
            sample_visible,
            int_ior: Ior::Constant(1.5),
            ext_ior: Ior::Constant(1.0),
            specular_reflectance: Spectrum::Constant(1.0).into(),
            specular_transmittance: Spectrum::Constant(1.0).into(),
        }
    }

    const ROUGHNESS: [(f32, f32); 4] = [(0.05, 0.05), (0.2, 0.2), (0.6, 0.6), (0.1, 0.4)];
    /// Sampling all normals shares D and the φ warp with eval: fewer roughnesses suffice.
    const ROUGHNESS_ALL_NORMALS: [(f32, f32); 2] = [(0.6, 0.6), (0.1, 0.4)];

    /// Every roughness at every incidence, from outside and inside: one χ² run each.
    fn chi2_all(distribution: MicrofacetDistribution, sample_visible: bool) {
        let roughness: &[(f32, f32)] = if sample_visible {
            &ROUGHNESS
        } else {
            &ROUGHNESS_ALL_NORMALS
        };
        for &(au, av) in roughness {
            chi2_bsdf(
                &format!("roughdielectric {distribution:?} vis={sample_visible} α=({au},{av})"),
                &Bsdf::RoughDielectric(rough(distribution, au, av, sample_visible)),
                &incident_directions(true),
            );
        }
    }

    #[test]
    fn chi2_beckmann_visible() {
        chi2_all(MicrofacetDistribution::Beckmann, true);
    }
    #[test]
    fn chi2_beckmann_all_normals() {
        chi2_all(MicrofacetDistribution::Beckmann, false);
    }
    #[test]
    fn chi2_ggx_visible() {
        chi2_all(MicrofacetDistribution::Ggx, true);
    }
    #[test]
    fn chi2_ggx_all_normals() {
        chi2_all(MicrofacetDistribution::Ggx, false);
    }

    #[test]
    fn sample_weight_matches_eval_over_pdf() {
        let wl = SampledWavelengths::fixed([450.0, 550.0, 650.0, 750.0]);
        for kind in [
            MicrofacetDistribution::Beckmann,
            MicrofacetDistribution::Ggx,
        ] {
            for visible in [true, false] {
                for (au, av) in ROUGHNESS {
                    let b = RoughDielectric {
                        specular_reflectance: Spectrum::Constant(0.8).into(),
                        specular_transmittance: Spectrum::Constant(0.6).into(),
                        ..rough(kind, au, av, visible)
                    };
                    for wi in incident_directions(true) {
                        check_sample_consistency(
                            &format!("{kind:?} {visible} {au} {av} {wi}"),
                            3000,
                            |u1, u2| b.sample(&wl, Vec2::ZERO, wi, u1, u2),
                            |wo| b.eval(&wl, Vec2::ZERO, wi, wo),
                            |wo| b.pdf(&wl, Vec2::ZERO, wi, wo),
                            |wo| b.eval_pdf(&wl, Vec2::ZERO, wi, wo),
                        );
                    }
                }
            }
        }
    }

    /// Reflection is symmetric; refraction satisfies f(wi→wo)/f(wo→wi) = (η_i/η_o)² in radiance
    /// mode (Veach 1997, §5.2: the unscaled BTDF satisfies f(i→o)/η_o² = f(o→i)/η_i²).
    #[test]
    fn generalised_reciprocity() {
        let wl = SampledWavelengths::fixed([550.0; 4]);
        let mut rng = Rng::from_u64(9);
        for kind in [
            MicrofacetDistribution::Beckmann,
            MicrofacetDistribution::Ggx,
        ] {
            let b = rough(kind, 0.3, 0.5, true);
            let (mut n_r, mut n_t) = (0, 0);
            for _ in 0..40_000 {
                let wi = crate::sampling::warp::square_to_uniform_sphere(rng.next_2d());
                let wo = crate::sampling::warp::square_to_uniform_sphere(rng.next_2d());
                let f_io = b.eval(&wl, Vec2::ZERO, wi, wo)[0] / wo.z.abs();
                let f_oi = b.eval(&wl, Vec2::ZERO, wo, wi)[0] / wi.z.abs();
                // Skip values that are 0 or deep in the tails (where exp underflows unevenly).
                if f_io.max(f_oi) < 1e-6 {
                    continue;
                }
                // Near-grazing facets are ill-conditioned in f32 (the refraction partner of a
                // grazing direction is near total internal reflection): skip |w·m| < 0.02.
                let eta = if wi.z > 0.0 { 1.5 } else { 1.0 / 1.5 };
                let m = if wi.z * wo.z > 0.0 {
                    wi + wo
                } else {
                    wi + eta * wo
                }
                .normalize();
                if wi.dot(m).abs().min(wo.dot(m).abs()) < 0.02 {
                    continue;
                }
                let ratio = if wi.z * wo.z > 0.0 {
                    n_r += 1;
                    1.0
                } else {
                    n_t += 1;
                    // η_i/η_o with wi on the exterior side when wi.z > 0.
                    if wi.z > 0.0 { 1.0 / 1.5f32 } else { 1.5 }
                };
                let expect = f_oi * ratio * ratio;
                assert!(
                    (f_io - expect).abs() <= 1e-3 * f_io.max(expect),
                    "{kind:?} {wi} {wo}: {f_io} vs {expect}"
                );
            }
            assert!(n_r > 5000 && n_t > 1000, "{n_r} {n_t}");
        }
    }

    /// White furnace: E[weight · η_it²] (η² undoes the radiance compression of refraction) is
    /// the fraction of energy neither absorbed nor lost to masking: ≤ 1 always, ≈ 1 for a nearly
    /// smooth interface; and the reflected fraction then approaches the smooth Fresnel F(θi).
    #[test]
    fn energy_is_conserved() {
        let wl = SampledWavelengths::fixed([550.0; 4]);
        for kind in [
            MicrofacetDistribution::Beckmann,
            MicrofacetDistribution::Ggx,
        ] {
            for (alpha, cos, min_energy) in
                [(0.01, 0.8, 0.999), (0.01, -0.9, 0.999), (0.5, 0.5, 0.85)]
            {
                let b = rough(kind, alpha, alpha, true);
                let wi = Vec3::new((1.0f32 - cos * cos).sqrt(), 0.0, cos);
                let mut rng = Rng::from_u64(21);
                let n = 200_000;
                let (mut energy, mut refl) = (0.0f64, 0.0f64);
                for _ in 0..n {
                    if let Some(s) = b.sample(&wl, Vec2::ZERO, wi, rng.next_1d(), rng.next_2d()) {
                        let e = (s.weight[0] * s.eta * s.eta) as f64;
                        energy += e;
                        if s.wo.z * wi.z > 0.0 {
                            refl += e;
                        }
                    }
                }
                let (energy, refl) = (energy / n as f64, refl / n as f64);
                assert!(
                    energy < 1.0 + 2e-3 && energy > min_energy,
                    "{kind:?} {alpha} {cos}: {energy}"
                );
                if alpha < 0.05 {
                    let f = fresnel_dielectric(cos, 1.5).f as f64;
                    assert!((refl - f).abs() < 3e-3, "{kind:?} {cos}: {refl} vs {f}");
                }
            }
        }
    }

    #[test]
    fn dispersive_ior_uses_the_hero_wavelength() {
        let b = RoughDielectric {
            int_ior: sellmeier_preset("sf11").unwrap(),
            ..rough(MicrofacetDistribution::Ggx, 0.1, 0.1, true)
        };
        assert!(
            b.is_dispersive()
                && !rough(MicrofacetDistribution::Ggx, 0.1, 0.1, true).is_dispersive()
        );
        let blue = SampledWavelengths::fixed([450.0, 700.0, 700.0, 700.0]);
        let red = SampledWavelengths::fixed([700.0, 450.0, 450.0, 450.0]);
        assert!(b.eta(&blue) > b.eta(&red) + 0.02);
        let wi = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
        let s = b
            .sample(&blue, Vec2::ZERO, wi, 0.99, Vec2::new(0.3, 0.6))
            .unwrap();
        assert!(s.wo.z < 0.0 && (s.eta - b.eta(&blue)).abs() < 1e-6);
    }
}
