//! Smooth dielectric interface (Mitsuba `dielectric`): specular reflection and refraction, the
//! lobe chosen with probability F (exact Fresnel, total internal reflection included), two-sided.
//!
//! Radiance is carried, so the refracted weight is scaled by (η_i/η_t)² = 1/η² on entering.
//! `BsdfSample::eta` is η_t/η_i (η on entering, 1/η on leaving), as Mitsuba's `bsdf_sample.eta`.
//! With a dispersive [`Ior`], η is that of the hero wavelength `wl.lambda[0]`; the integrator has
//! terminated the other lanes beforehand (see `bsdf/mod.rs`).
//!
//! ```json
//! { "type": "dielectric", "int_ior": "bk7", "ext_ior": 1.0 }
//! { "type": "dielectric", "int_ior": { "sellmeier": "sf11" } }
//! ```
//! | name | type | default |
//! |---|---|---|
//! | `int_ior` | float or preset name ([`super::ior::DIELECTRIC_PRESETS`]) | `"bk7"` (1.5046) |
//! | `ext_ior` | float or preset name | `"air"` (1.000277) |
//! | `specular_reflectance` | spectrum or texture (bounded) | 1 |
//! | `specular_transmittance` | spectrum or texture (bounded) | 1 |

use super::fresnel::{fresnel_dielectric, reflect_z};
use super::ior::Ior;
use super::{BsdfFlags, BsdfSample, Bxdf};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct Dielectric {
    pub int_ior: Ior,
    pub ext_ior: Ior,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
}

impl Dielectric {
    /// Relative IOR η = int/ext at the hero wavelength.
    #[inline]
    pub fn eta(&self, wl: &SampledWavelengths) -> f32 {
        let l = wl.lambda[0];
        self.int_ior.eval(l) / self.ext_ior.eval(l)
    }

    #[inline]
    pub fn is_dispersive(&self) -> bool {
        self.int_ior.is_dispersive() || self.ext_ior.is_dispersive()
    }
}

impl Bxdf for Dielectric {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA
            .two_lobes()
            .dispersive_if(self.is_dispersive())
    }

    /// Delta lobes only: zero for any given pair of directions.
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
        u1: f32,
        _u2: Vec2,
    ) -> Option<BsdfSample> {
        let fr = fresnel_dielectric(wi.z, self.eta(wl));
        if u1 < fr.f {
            Some(BsdfSample {
                wo: reflect_z(wi),
                pdf: fr.f,
                // (F · ρ_s) / F
                weight: self.specular_reflectance.eval(uv, wl),
                eta: 1.0,
                delta: true,
            })
        } else {
            let pdf = 1.0 - fr.f;
            if pdf <= 0.0 {
                return None;
            }
            Some(BsdfSample {
                wo: Vec3::new(-fr.eta_ti * wi.x, -fr.eta_ti * wi.y, fr.cos_theta_t),
                pdf,
                // ((1 − F) · τ_s / η_it²) / (1 − F): radiance is compressed into a smaller solid
                // angle on entering the denser medium.
                weight: self.specular_transmittance.eval(uv, wl) * (fr.eta_ti * fr.eta_ti),
                eta: fr.eta_it,
                delta: true,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::ior::{dielectric_preset, sellmeier_preset};
    use crate::geometry::Frame;
    use crate::sampling::Rng;
    use crate::spectrum::Spectrum;

    fn glass(eta: f32) -> Dielectric {
        Dielectric {
            int_ior: Ior::Constant(eta),
            ext_ior: Ior::Constant(1.0),
            specular_reflectance: Spectrum::Constant(1.0).into(),
            specular_transmittance: Spectrum::Constant(1.0).into(),
        }
    }

    /// Lobe frequencies follow F, and weight × (η_it² when refracted) is 1 for every sample, so
    /// R + T = 1: the interface conserves energy, from either side, through total internal
    /// reflection.
    #[test]
    fn lobes_follow_fresnel_and_conserve_energy() {
        let b = Dielectric {
            int_ior: Ior::Constant(dielectric_preset("bk7").unwrap()),
            ext_ior: Ior::Constant(dielectric_preset("air").unwrap()),
            ..glass(1.0)
        };
        let wl = SampledWavelengths::fixed([500.0; 4]);
        let eta = b.eta(&wl);
        assert!((eta - 1.50418).abs() < 5e-6);
        let mut rng = Rng::from_u64(5);
        for cos in [0.95f32, 0.6, 0.2, -0.95, -0.8, -0.7, -0.2] {
            let wi = Vec3::new((1.0 - cos * cos).sqrt(), 0.0, cos);
            let f = fresnel_dielectric(cos, eta).f;
            let n = 100_000;
            let (mut reflected, mut energy) = (0usize, 0.0f64);
            for _ in 0..n {
                let s = b
                    .sample(&wl, Vec2::ZERO, wi, rng.next_1d(), rng.next_2d())
                    .unwrap();
                assert!(s.delta && (s.wo.length() - 1.0).abs() < 1e-5);
                if s.wo.z * wi.z > 0.0 {
                    reflected += 1;
                    assert_eq!((s.eta, s.pdf), (1.0, f));
                    assert_eq!(s.wo, Vec3::new(-wi.x, -wi.y, wi.z));
                    energy += s.weight[0] as f64;
                } else {
                    let expect_eta = if cos > 0.0 { eta } else { 1.0 / eta };
                    assert!((s.eta - expect_eta).abs() < 1e-6);
                    assert!((s.pdf - (1.0 - f)).abs() < 1e-6);
                    // Snell's law on the tangential components.
                    assert!((s.wo.x * s.eta + wi.x).abs() < 1e-5);
                    energy += (s.weight[0] * s.eta * s.eta) as f64;
                }
            }
            let frac = reflected as f64 / n as f64;
            let sd = (f as f64 * (1.0 - f as f64) / n as f64).sqrt();
            assert!(
                (frac - f as f64).abs() <= 5.0 * sd + 1e-9,
                "{cos}: {frac} vs {f}"
            );
            assert!((energy / n as f64 - 1.0).abs() < 1e-5, "{cos}: {energy}");
        }
        // Beyond the critical angle (41.7° inside bk7) everything is reflected.
        let wi = Vec3::new(0.8, 0.0, -0.6);
        for i in 0..100 {
            let s = b
                .sample(&wl, Vec2::ZERO, wi, i as f32 / 100.0, Vec2::ZERO)
                .unwrap();
            assert!(s.wo.z < 0.0 && s.pdf == 1.0 && s.weight[0] == 1.0);
        }
        assert_eq!(b.eval(&wl, Vec2::ZERO, wi, wi), SampledSpectrum::ZERO);
        assert_eq!(b.pdf(&wl, Vec2::ZERO, wi, wi), 0.0);
    }

    #[test]
    fn specular_multipliers_and_refraction_weight() {
        let b = Dielectric {
            specular_reflectance: Spectrum::Constant(0.5).into(),
            specular_transmittance: Spectrum::Constant(0.25).into(),
            ..glass(1.5)
        };
        let wl = SampledWavelengths::fixed([500.0; 4]);
        let r = b.sample(&wl, Vec2::ZERO, Vec3::Z, 0.0, Vec2::ZERO).unwrap();
        assert_eq!((r.weight[0], r.pdf), (0.5, fresnel_dielectric(1.0, 1.5).f));
        let t = b
            .sample(&wl, Vec2::ZERO, Vec3::Z, 0.999, Vec2::ZERO)
            .unwrap();
        assert!((t.weight[1] - 0.25 / 2.25).abs() < 1e-6 && t.wo == -Vec3::Z && t.eta == 1.5);
        let t = b
            .sample(&wl, Vec2::ZERO, -Vec3::Z, 0.999, Vec2::ZERO)
            .unwrap();
        assert!((t.weight[1] - 0.25 * 2.25).abs() < 1e-5 && t.wo == Vec3::Z);
        assert!((t.eta - 1.0 / 1.5).abs() < 1e-7);
    }

    /// Refract a ray through a 60° prism of dispersive BK7 with the BSDF (entering one face,
    /// leaving the other, each in its own shading frame), find the minimum deviation over the
    /// angle of incidence, and compare with Snell's law: δ_min = 2 asin(n sin(A/2)) − A.
    #[test]
    fn prism_minimum_deviation_matches_snell() {
        let bk7 = Dielectric {
            int_ior: sellmeier_preset("bk7").unwrap(),
            ext_ior: Ior::Constant(1.0),
            ..glass(1.0)
        };
        assert!(bk7.is_dispersive() && !glass(1.5).is_dispersive());
        let apex = 60f32.to_radians();
        let half = 0.5 * apex;
        // Faces in the xy plane: outward normals at ±(90° − A/2) from +y (apex up).
        let n1 = Vec3::new(-half.cos(), half.sin(), 0.0);
        let n2 = Vec3::new(half.cos(), half.sin(), 0.0);
        let (f1, f2) = (Frame::from_normal(n1), Frame::from_normal(n2));
        let transmit = |f: &Frame, d: Vec3, wl: &SampledWavelengths| -> (Vec3, f32) {
            let s = bk7
                .sample(wl, Vec2::ZERO, f.to_local(-d), 1.0 - 1e-7, Vec2::ZERO)
                .unwrap();
            assert!(s.wo.z * f.to_local(-d).z < 0.0, "not refracted");
            (f.to_world(s.wo), s.eta)
        };
        let mut deltas = Vec::new();
        for lambda in [486.13f32, 656.27] {
            let wl = SampledWavelengths::fixed([lambda, 400.0, 500.0, 600.0]);
            let deviation = |theta1: f32| -> f32 {
                // Incoming direction at angle θ1 to the inward normal −n1, bent towards the base.
                let inward = -n1;
                let up = Vec3::Z.cross(inward); // in-plane perpendicular
                let d0 = (inward * theta1.cos() + up * theta1.sin()).normalize();
                let (d1, e1) = transmit(&f1, d0, &wl);
                let (d2, e2) = transmit(&f2, d1, &wl);
                assert!((e1 * e2 - 1.0).abs() < 1e-5, "η in × η out = 1");
                d0.dot(d2).clamp(-1.0, 1.0).acos()
            };
            // Golden-section search for the minimum over θ1 ∈ [35°, 75°].
            let (mut a, mut b) = (35f32.to_radians(), 75f32.to_radians());
            let g = 0.5 * (5f32.sqrt() - 1.0);
            for _ in 0..60 {
                let (c, d) = (b - g * (b - a), a + g * (b - a));
                if deviation(c) < deviation(d) {
                    b = d;
                } else {
                    a = c;
                }
            }
            let dmin = deviation(0.5 * (a + b));
            let n = bk7.eta(&wl);
            let expect = 2.0 * (n * half.sin()).asin() - apex;
            assert!(
                (dmin - expect).abs() < 2e-4, // 0.01°
                "λ = {lambda}: δ_min = {}° vs Snell {}°",
                dmin.to_degrees(),
                expect.to_degrees()
            );
            // At minimum deviation the passage is symmetric: θ1 = asin(n sin(A/2)).
            let theta1 = 0.5 * (a + b);
            assert!((theta1 - (n * half.sin()).asin()).abs() < 2e-3);
            deltas.push(dmin);
        }
        // Blue is deviated more than red: 39.13° vs 38.42° for N-BK7.
        assert!((deltas[0] - deltas[1]).to_degrees() > 0.6, "{deltas:?}");
    }
}
