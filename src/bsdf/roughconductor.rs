//! Rough conductor (Mitsuba `roughconductor`): Cook–Torrance microfacet reflection with the exact
//! conductor Fresnel term, one-sided.
//!
//! `eval` = F(wi·h)·D(h)·G1(wi)G1(wo) / (4 cos θi) · specular_reflectance, with h = (wi + wo)/|·|.
//!
//! ```json
//! { "type": "roughconductor", "material": "Cu", "distribution": "ggx", "alpha": 0.2 }
//! ```
//! | name | type | default |
//! |---|---|---|
//! | `distribution` | `"beckmann"` or `"ggx"` | `"beckmann"` |
//! | `alpha` or `alpha_u` + `alpha_v` | float (no remapping; clamped ≥ 1e-4) | 0.1 |
//! | `sample_visible` | bool (sampling only) | true |
//! | `material` or `eta` + `k` | preset name / spectra | `"none"` (η = 0, k = 1) |
//! | `specular_reflectance` | spectrum or texture (bounded) | 1 |

use super::fresnel::{fresnel_conductor, reflect};
use super::microfacet::{Microfacet, MicrofacetDistribution};
use super::{BsdfFlags, BsdfSample, Bxdf};
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct RoughConductor {
    pub distribution: MicrofacetDistribution,
    pub alpha_u: f32,
    pub alpha_v: f32,
    pub sample_visible: bool,
    pub eta: Spectrum,
    pub k: Spectrum,
    pub specular_reflectance: Texture,
}

impl RoughConductor {
    #[inline]
    fn distr(&self) -> Microfacet {
        Microfacet::new(self.distribution, self.alpha_u, self.alpha_v)
    }

    /// F·specular_reflectance at cos(wi, h), with each spectrum evaluated once.
    #[inline]
    fn fresnel(&self, wl: &SampledWavelengths, uv: Vec2, cos_i_h: f32) -> SampledSpectrum {
        fresnel_conductor(cos_i_h, self.eta.eval(wl), self.k.eval(wl))
            * self.specular_reflectance.eval(uv, wl)
    }

    /// Solid-angle density of wo, given the half vector h (valid configuration assumed).
    #[inline]
    fn pdf_h(&self, d: &Microfacet, wi: Vec3, wo: Vec3, h: Vec3) -> f32 {
        // dω_h/dω_o = 1/(4 wo·h).
        d.pdf(wi, h, self.sample_visible) / (4.0 * wo.dot(h))
    }

    /// Scalar part D·G/(4 cos θi) of the value.
    #[inline]
    fn dg(d: &Microfacet, wi: Vec3, wo: Vec3, h: Vec3) -> f32 {
        let dh = d.d(h);
        if dh == 0.0 {
            return 0.0;
        }
        dh * d.g(wi, wo, h) / (4.0 * wi.z)
    }
}

impl Bxdf for RoughConductor {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::SMOOTH
    }

    fn eval(&self, wl: &SampledWavelengths, uv: Vec2, wi: Vec3, wo: Vec3) -> SampledSpectrum {
        self.eval_pdf(wl, uv, wi, wo).0
    }

    fn pdf(&self, _wl: &SampledWavelengths, _uv: Vec2, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let h = (wi + wo).normalize();
        if wi.dot(h) <= 0.0 || wo.dot(h) <= 0.0 {
            return 0.0;
        }
        self.pdf_h(&self.distr(), wi, wo, h)
    }

    /// `(eval, pdf)` sharing the half vector and the distribution.
    fn eval_pdf(
        &self,
        wl: &SampledWavelengths,
        uv: Vec2,
        wi: Vec3,
        wo: Vec3,
    ) -> (SampledSpectrum, f32) {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return (SampledSpectrum::ZERO, 0.0);
        }
        let h = (wi + wo).normalize();
        let d = self.distr();
        let pdf = if wi.dot(h) > 0.0 && wo.dot(h) > 0.0 {
            self.pdf_h(&d, wi, wo, h)
        } else {
            0.0
        };
        let dg = Self::dg(&d, wi, wo, h);
        if dg == 0.0 {
            return (SampledSpectrum::ZERO, pdf);
        }
        (self.fresnel(wl, uv, wi.dot(h)) * dg, pdf)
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
        let d = self.distr();
        let (m, pdf_m) = d.sample(wi, u2, self.sample_visible);
        if pdf_m <= 0.0 {
            return None;
        }
        let wo = reflect(wi, m);
        // wi·m ≤ 0 forces wo.z ≤ 0 (wi + wo ∥ m), so this also rejects back-facing facets.
        if wo.z <= 0.0 {
            return None;
        }
        let pdf = pdf_m / (4.0 * wo.dot(m));
        let dg = Self::dg(&d, wi, wo, m);
        if pdf.is_nan() || pdf <= 0.0 || dg == 0.0 {
            return None;
        }
        Some(BsdfSample {
            wo,
            pdf,
            weight: self.fresnel(wl, uv, wi.dot(m)) * (dg / pdf),
            eta: 1.0,
            delta: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::Bsdf;
    use crate::bsdf::ior::conductor_preset;
    use crate::bsdf::tests::{check_sample_consistency, chi2_bsdf, incident_directions};
    use crate::sampling::Rng;
    use crate::sampling::chi2::{self, Chi2Config, Sphere};

    pub(crate) fn rough(
        distribution: MicrofacetDistribution,
        alpha_u: f32,
        alpha_v: f32,
        sample_visible: bool,
    ) -> RoughConductor {
        let (eta, k) = conductor_preset("Au").unwrap();
        RoughConductor {
            distribution,
            alpha_u,
            alpha_v,
            sample_visible,
            eta,
            k,
            specular_reflectance: Spectrum::Constant(1.0).into(),
        }
    }

    const ROUGHNESS: [(f32, f32); 4] = [(0.05, 0.05), (0.2, 0.2), (0.6, 0.6), (0.1, 0.4)];
    /// Sampling all normals shares D and the φ warp with eval: fewer roughnesses suffice.
    const ROUGHNESS_ALL_NORMALS: [(f32, f32); 2] = [(0.6, 0.6), (0.1, 0.4)];

    /// Every roughness at every incidence: one χ² run each.
    fn chi2_all(distribution: MicrofacetDistribution, sample_visible: bool) {
        let roughness: &[(f32, f32)] = if sample_visible {
            &ROUGHNESS
        } else {
            &ROUGHNESS_ALL_NORMALS
        };
        for &(au, av) in roughness {
            // Directions do not depend on η, k: constants keep the 10⁵ samples cheap.
            let b = RoughConductor {
                eta: Spectrum::Constant(0.2),
                k: Spectrum::Constant(3.0),
                ..rough(distribution, au, av, sample_visible)
            };
            chi2_bsdf(
                &format!("roughconductor {distribution:?} vis={sample_visible} α=({au},{av})"),
                &Bsdf::RoughConductor(b),
                &incident_directions(false),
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

    /// weight = eval/pdf, pdf = pdf(wo), and eval_pdf agrees with eval and pdf.
    #[test]
    fn sample_weight_matches_eval_over_pdf() {
        let wl = SampledWavelengths::fixed([450.0, 550.0, 650.0, 750.0]);
        for kind in [
            MicrofacetDistribution::Beckmann,
            MicrofacetDistribution::Ggx,
        ] {
            for visible in [true, false] {
                for (au, av) in ROUGHNESS {
                    let b = rough(kind, au, av, visible);
                    for wi in incident_directions(false) {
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

    /// f(wi, wo) = f(wo, wi): eval/|cos θo| is symmetric.
    #[test]
    fn eval_is_reciprocal() {
        let wl = SampledWavelengths::fixed([450.0, 550.0, 650.0, 750.0]);
        let mut rng = Rng::from_u64(3);
        for kind in [
            MicrofacetDistribution::Beckmann,
            MicrofacetDistribution::Ggx,
        ] {
            let b = rough(kind, 0.15, 0.45, true);
            let mut tested = 0;
            for _ in 0..2000 {
                let wi = crate::sampling::warp::square_to_cosine_hemisphere(rng.next_2d());
                let wo = crate::sampling::warp::square_to_cosine_hemisphere(rng.next_2d());
                let f1 = b.eval(&wl, Vec2::ZERO, wi, wo) / wo.z;
                let f2 = b.eval(&wl, Vec2::ZERO, wo, wi) / wi.z;
                let scale = f1.max_component().max(1e-3);
                assert!(
                    (f1 - f2).abs().max_component() < 1e-4 * scale,
                    "{kind:?} {wi} {wo}: {f1:?} {f2:?}"
                );
                tested += (f1.max_component() > 0.0) as usize;
            }
            assert!(tested > 1500);
        }
    }

    /// One-sided: black from below, and nothing transmitted.
    #[test]
    fn one_sided() {
        let wl = SampledWavelengths::fixed([550.0; 4]);
        let b = rough(MicrofacetDistribution::Ggx, 0.3, 0.3, true);
        let up = Vec3::new(0.3, 0.0, 0.954).normalize();
        let down = Vec3::new(-0.3, 0.0, -0.954).normalize();
        assert_eq!(b.eval(&wl, Vec2::ZERO, down, up), SampledSpectrum::ZERO);
        assert_eq!(b.eval(&wl, Vec2::ZERO, up, down), SampledSpectrum::ZERO);
        assert_eq!(b.pdf(&wl, Vec2::ZERO, up, down), 0.0);
        assert!(
            b.sample(&wl, Vec2::ZERO, down, 0.5, Vec2::splat(0.3))
                .is_none()
        );
        assert!(
            b.eval(&wl, Vec2::ZERO, up, Vec3::new(-0.3, 0.0, 0.954).normalize())
                .max_component()
                > 0.0
        );
    }

    /// The visible-normal pdf of the reflection lobe integrates to ≤ 1, to 1 − (mass reflected
    /// below the horizon); with the "none" preset (R = 1) the albedo is ≤ 1 and close to 1 for a
    /// nearly smooth surface, and the value matches Mitsuba's closed form at one configuration.
    #[test]
    fn albedo_and_pdf_mass() {
        let wl = SampledWavelengths::fixed([550.0; 4]);
        let (eta, k) = conductor_preset("none").unwrap();
        for kind in [
            MicrofacetDistribution::Beckmann,
            MicrofacetDistribution::Ggx,
        ] {
            for (alpha, theta_deg, min_albedo) in [(0.05, 0.0, 0.995), (0.6, 60.0, 0.6)] {
                let b = RoughConductor {
                    distribution: kind,
                    alpha_u: alpha,
                    alpha_v: alpha,
                    sample_visible: true,
                    eta: eta.clone(),
                    k: k.clone(),
                    specular_reflectance: Spectrum::Constant(1.0).into(),
                };
                let t = (theta_deg as f32).to_radians();
                let wi = Vec3::new(t.sin(), 0.0, t.cos());
                let mass = chi2::integrate_sphere(|wo| b.pdf(&wl, Vec2::ZERO, wi, wo) as f64);
                assert!(mass <= 1.0 + 1e-3 && mass > 0.7, "{kind:?} {alpha}: {mass}");
                let mut rng = Rng::from_u64(11);
                let n = 200_000;
                let (mut sum, mut valid) = (0.0f64, 0usize);
                for _ in 0..n {
                    if let Some(s) = b.sample(&wl, Vec2::ZERO, wi, rng.next_1d(), rng.next_2d()) {
                        sum += s.weight[0] as f64;
                        valid += 1;
                    }
                }
                let albedo = sum / n as f64;
                assert!(
                    albedo <= 1.0 + 1e-3 && albedo > min_albedo,
                    "{kind:?} {alpha}: {albedo}"
                );
                // The fraction of valid samples is the pdf's mass.
                let frac = valid as f64 / n as f64;
                assert!(
                    (frac - mass).abs() < 5e-3,
                    "{kind:?} {alpha}: {frac} vs {mass}"
                );
            }
        }
        // Spot value against the formula, written out: F·D·G/(4 cos θi) with F = 1.
        let b = RoughConductor {
            distribution: MicrofacetDistribution::Ggx,
            alpha_u: 0.3,
            alpha_v: 0.3,
            sample_visible: true,
            eta,
            k,
            specular_reflectance: Spectrum::Constant(1.0).into(),
        };
        let wi = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
        let wo = Vec3::new(-0.2, 0.1, (1.0 - 0.05f32).sqrt());
        let h = (wi + wo).normalize();
        let a2 = 0.09f32;
        let d = a2 / (std::f32::consts::PI * (h.z * h.z * (a2 - 1.0) + 1.0).powi(2));
        let g1 = |v: Vec3| {
            let t2 = (1.0 - v.z * v.z) / (v.z * v.z);
            2.0 / (1.0 + (1.0 + a2 * t2).sqrt())
        };
        let expect = d * g1(wi) * g1(wo) / (4.0 * wi.z);
        let got = b.eval(&wl, Vec2::ZERO, wi, wo)[0];
        assert!((got / expect - 1.0).abs() < 1e-4, "{got} vs {expect}");
    }

    /// Why `pdf` uses the exact Smith G1 for Beckmann visible normals: with Mitsuba's rational
    /// G1 in the density (its `pdf`), the χ² test rejects the sampler at grazing incidence
    /// (p ≈ 1e-60 at 85°, α = 0.6), while the exact one passes. This also shows the harness
    /// resolves a 0.3 % error in a lobe.
    #[test]
    fn beckmann_visible_pdf_needs_exact_g1() {
        let wl = SampledWavelengths::fixed([550.0; 4]);
        let b = RoughConductor {
            eta: Spectrum::Constant(0.0),
            k: Spectrum::Constant(1.0),
            ..rough(MicrofacetDistribution::Beckmann, 0.6, 0.6, true)
        };
        let d = b.distr();
        let wi = incident_directions(false)[2];
        let sample = |rng: &mut Rng| {
            b.sample(&wl, Vec2::ZERO, wi, rng.next_1d(), rng.next_2d())
                .map(|s| s.wo)
        };
        let (grid, cfg) = (Sphere::default(), Chi2Config::default());
        let mitsuba = chi2::chi2_test(&grid, &cfg, sample, |wo| {
            b.pdf(&wl, Vec2::ZERO, wi, wo) * d.g1(wi, Vec3::Z) / d.g1_exact(wi)
        });
        assert!(mitsuba.p_value < 1e-20, "{mitsuba:?}");
        chi2::assert_chi2("exact G1", &grid, &cfg, sample, |wo| {
            b.pdf(&wl, Vec2::ZERO, wi, wo)
        });
    }
}
