//! Tests of the BSDF contract over all variants, and what the tests of every BSDF share: the
//! incident directions of the suite, the χ² run of a sampler against its pdf, and the
//! sample/eval/pdf consistency check.

use super::*;
use crate::sampling::chi2::{self, Chi2Config, Chi2Result, Domain, Sphere};
use crate::sampling::{Rng, warp};
use crate::spectrum::Spectrum;
use std::hint::black_box;

/// Incident directions of the suite: near-normal, 45° and 85° (grazing), at an azimuth of 30° so
/// that anisotropic lobes are not aligned with the grid; mirrored below the surface too when
/// `with_internal` (two-sided BSDFs seen from inside).
pub(crate) fn incident_directions(with_internal: bool) -> Vec<Vec3> {
    let mut v = Vec::new();
    for theta in [2.0f32, 45.0, 85.0] {
        let (t, p) = (theta.to_radians(), 30f32.to_radians());
        let w = Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
        v.push(w);
        if with_internal {
            v.push(Vec3::new(w.x, w.y, -w.z));
        }
    }
    v
}

/// The χ² test of `b.sample` against `b.pdf` ([`crate::sampling::chi2`], on the default sphere
/// grid) at each incident direction, at 550 nm: one run per direction, named `"{name} wi={wi}"`
/// (the name seeds the run).
pub(crate) fn chi2_bsdf(name: &str, b: &Bsdf, incident: &[Vec3]) -> Vec<Chi2Result> {
    let wl = SampledWavelengths::fixed([550.0; 4]);
    incident
        .iter()
        .map(|&wi| {
            chi2::assert_chi2(
                &format!("{name} wi={wi}"),
                &Sphere::default(),
                &Chi2Config::default(),
                |rng| {
                    b.sample(&wl, Vec2::ZERO, wi, rng.next_1d(), rng.next_2d())
                        .map(|s| s.wo)
                },
                |wo| b.pdf(&wl, Vec2::ZERO, wi, wo),
            )
        })
        .collect()
}

/// For `n` samples: the sample's pdf equals `pdf(wo)`, its weight equals `eval(wo)/pdf`, and
/// `eval_pdf` equals (`eval`, `pdf`). Relative tolerance 1e-3 (the half vector is recomputed
/// from wi and wo, so a few ulps differ).
pub(crate) fn check_sample_consistency(
    name: &str,
    n: usize,
    mut sample: impl FnMut(f32, Vec2) -> Option<BsdfSample>,
    eval: impl Fn(Vec3) -> SampledSpectrum,
    pdf: impl Fn(Vec3) -> f32,
    eval_pdf: impl Fn(Vec3) -> (SampledSpectrum, f32),
) {
    let mut rng = Rng::from_u64(0xc0ffee);
    let mut valid = 0;
    let close = |a: f32, b: f32, tol: f32| (a - b).abs() <= tol * a.abs().max(b.abs()) + 1e-30;
    for _ in 0..n {
        let (u1, u2) = (rng.next_1d(), rng.next_2d());
        let Some(s) = sample(u1, u2) else { continue };
        valid += 1;
        assert!(
            s.pdf > 0.0 && s.pdf.is_finite() && s.weight.is_finite(),
            "{name}: bad sample {s:?}"
        );
        assert!(
            s.weight.min_component() >= 0.0,
            "{name}: negative weight {s:?}"
        );
        assert!(
            (s.wo.length() - 1.0).abs() < 1e-4,
            "{name}: wo not unit {s:?}"
        );
        let p = pdf(s.wo);
        assert!(
            close(s.pdf, p, 2e-3),
            "{name}: sample pdf {} vs pdf() {p} at {}",
            s.pdf,
            s.wo
        );
        let f = eval(s.wo);
        let scale = f.max_component();
        for lane in 0..4 {
            let w = s.weight[lane] * s.pdf;
            assert!(
                (w - f[lane]).abs() <= 2e-3 * scale + 1e-30,
                "{name}: weight·pdf {w} vs eval {} (lane {lane}) at {}",
                f[lane],
                s.wo
            );
        }
        let (f2, p2) = eval_pdf(s.wo);
        assert!(close(p2, p, 1e-5), "{name}: eval_pdf pdf {p2} vs {p}");
        assert!(
            (f2 - f).abs().max_component() <= 1e-5 * scale + 1e-30,
            "{name}: eval_pdf"
        );
    }
    assert!(valid > n / 20, "{name}: only {valid} of {n} samples valid");
}

fn diffuse() -> Bsdf {
    Bsdf::Diffuse(Diffuse {
        reflectance: Spectrum::Constant(0.7).into(),
    })
}

#[test]
fn chi2_diffuse() {
    for r in chi2_bsdf("diffuse", &diffuse(), &incident_directions(false)) {
        assert!((r.integral - 1.0).abs() < 1e-4 && r.success == 1.0, "{r:?}");
    }
}

#[test]
fn diffuse_consistency_reciprocity_and_sidedness() {
    let wl = SampledWavelengths::fixed([450.0, 550.0, 650.0, 750.0]);
    let b = diffuse();
    for wi in incident_directions(false) {
        check_sample_consistency(
            &format!("diffuse {wi}"),
            2000,
            |u1, u2| b.sample(&wl, Vec2::ZERO, wi, u1, u2),
            |wo| b.eval(&wl, Vec2::ZERO, wi, wo),
            |wo| b.pdf(&wl, Vec2::ZERO, wi, wo),
            |wo| b.eval_pdf(&wl, Vec2::ZERO, wi, wo),
        );
    }
    let mut rng = Rng::from_u64(1);
    for _ in 0..100 {
        let wi = warp::square_to_cosine_hemisphere(rng.next_2d());
        let wo = warp::square_to_cosine_hemisphere(rng.next_2d());
        let (a, c) = (
            b.eval(&wl, Vec2::ZERO, wi, wo)[0] / wo.z,
            b.eval(&wl, Vec2::ZERO, wo, wi)[0] / wi.z,
        );
        assert!((a - c).abs() < 1e-6 && (a - 0.7 / std::f32::consts::PI).abs() < 1e-6);
        let below = Vec3::new(wo.x, wo.y, -wo.z);
        assert_eq!(b.eval(&wl, Vec2::ZERO, below, wi), SampledSpectrum::ZERO);
        assert_eq!(b.eval(&wl, Vec2::ZERO, wi, below), SampledSpectrum::ZERO);
        assert!(
            b.sample(&wl, Vec2::ZERO, below, 0.5, rng.next_2d())
                .is_none()
        );
    }
}

#[test]
fn flags_per_variant() {
    use crate::bsdf::ior::{conductor_preset, sellmeier_preset};
    let (eta, k) = conductor_preset("none").unwrap();
    let one = Spectrum::Constant(1.0);
    let conductor = Bsdf::Conductor(Conductor {
        eta: eta.clone(),
        k: k.clone(),
        specular_reflectance: one.clone().into(),
    });
    let rough_conductor = Bsdf::RoughConductor(RoughConductor {
        distribution: MicrofacetDistribution::default(),
        alpha_u: 0.1,
        alpha_v: 0.1,
        sample_visible: true,
        eta,
        k,
        specular_reflectance: one.clone().into(),
    });
    let glass = |int_ior| Dielectric {
        int_ior,
        ext_ior: Ior::Constant(1.0),
        specular_reflectance: one.clone().into(),
        specular_transmittance: one.clone().into(),
    };
    let rough_glass = |int_ior| RoughDielectric {
        distribution: MicrofacetDistribution::Ggx,
        alpha_u: 0.1,
        alpha_v: 0.1,
        sample_visible: true,
        int_ior,
        ext_ior: Ior::Constant(1.0),
        specular_reflectance: one.clone().into(),
        specular_transmittance: one.clone().into(),
    };
    let bk7 = sellmeier_preset("bk7").unwrap();
    assert_eq!(
        MicrofacetDistribution::default(),
        MicrofacetDistribution::Beckmann
    );
    // (BSDF, smooth, dispersive, samples_lobe, samples_direction)
    let cases = [
        (diffuse(), true, false, false, true),
        (conductor, false, false, false, false),
        (rough_conductor, true, false, false, true),
        (
            Bsdf::Dielectric(glass(Ior::Constant(1.5))),
            false,
            false,
            true,
            false,
        ),
        (Bsdf::Dielectric(glass(bk7)), false, true, true, false),
        (
            Bsdf::RoughDielectric(rough_glass(Ior::Constant(1.5))),
            true,
            false,
            true,
            true,
        ),
        (
            Bsdf::RoughDielectric(rough_glass(bk7)),
            true,
            true,
            true,
            true,
        ),
    ];
    let wl = SampledWavelengths::fixed([550.0; 4]);
    let wi = Vec3::new(0.3, 0.2, 0.933).normalize();
    for (b, smooth, dispersive, lobe, direction) in cases {
        assert_eq!(b.has_smooth(), smooth, "{b:?}");
        assert_eq!(b.is_dispersive(), dispersive, "{b:?}");
        assert_eq!(b.flags().samples_lobe, lobe, "{b:?}");
        assert_eq!(b.flags().samples_direction, direction, "{b:?}");
        // The two flags say what `sample` reads, so the integrator may leave the other numbers
        // undrawn: a number it does not read never changes the sample, one it reads does.
        let us = [0.01f32, 0.3, 0.5, 0.97];
        for wi in incident_directions(true) {
            let at = |u1: f32, u2: Vec2| b.sample(&wl, Vec2::ZERO, wi, u1, u2);
            let by_u1: Vec<_> = us.iter().map(|&u1| at(u1, Vec2::new(0.3, 0.7))).collect();
            let by_u2: Vec<_> = us.iter().map(|&u| at(0.5, Vec2::new(u, 1.0 - u))).collect();
            let varies = |v: &[Option<BsdfSample>]| v.iter().any(|x| *x != v[0]);
            if !lobe {
                assert!(!varies(&by_u1), "{b:?} reads u1 at wi = {wi}");
            }
            if !direction {
                assert!(!varies(&by_u2), "{b:?} reads u2 at wi = {wi}");
            }
            if direction && wi.z > 0.0 {
                assert!(varies(&by_u2), "{b:?} ignores u2 at wi = {wi}");
            }
        }
        if lobe {
            // Grazing incidence, where both lobes have weight.
            let wi = incident_directions(false)[2];
            let picks: Vec<_> = us
                .iter()
                .map(|&u1| b.sample(&wl, Vec2::ZERO, wi, u1, Vec2::new(0.3, 0.7)))
                .collect();
            assert!(picks.iter().any(|x| *x != picks[0]), "{b:?} ignores u1");
        }
        // Delta BSDFs: delta samples and zero eval/pdf; the others the opposite.
        let s = b
            .sample(&wl, Vec2::ZERO, wi, 0.5, Vec2::new(0.3, 0.7))
            .unwrap();
        assert_eq!(s.delta, !smooth);
        if !smooth {
            assert_eq!(
                b.eval_pdf(&wl, Vec2::ZERO, wi, s.wo),
                (SampledSpectrum::ZERO, 0.0)
            );
        } else {
            assert!(b.pdf(&wl, Vec2::ZERO, wi, s.wo) > 0.0);
        }
    }
}

#[test]
fn a_bsdf_reads_uv_exactly_when_a_parameter_is_a_texture() {
    use crate::texture::Checkerboard;
    let checker = || -> Texture {
        Checkerboard {
            color0: Spectrum::Constant(0.2),
            color1: Spectrum::Constant(0.8),
            to_uv: glam::Affine2::IDENTITY,
        }
        .into()
    };
    let plain = || -> Texture { Spectrum::Constant(0.5).into() };
    let glass = |r: Texture, t: Texture| {
        Bsdf::Dielectric(Dielectric {
            int_ior: Ior::Constant(1.5),
            ext_ior: Ior::Constant(1.0),
            specular_reflectance: r,
            specular_transmittance: t,
        })
    };
    assert!(!diffuse().reads_uv());
    assert!(
        Bsdf::Diffuse(Diffuse {
            reflectance: checker()
        })
        .reads_uv()
    );
    assert!(!glass(plain(), plain()).reads_uv());
    assert!(glass(plain(), checker()).reads_uv());
    assert!(glass(checker(), plain()).reads_uv());
}

#[test]
#[ignore]
fn bench_samples() {
    let wl = SampledWavelengths::fixed([450.0, 550.0, 650.0, 750.0]);
    let (eta, k) = ior::conductor_preset("Au").unwrap();
    let wi = Vec3::new(0.6, 0.35, 0.707).normalize();
    let grid = Sphere {
        n_theta: 30,
        n_phi: 60,
        ..Sphere::default()
    };
    for (name, b) in [
        (
            "diffuse",
            Bsdf::Diffuse(Diffuse {
                reflectance: Spectrum::Constant(0.5).into(),
            }),
        ),
        (
            "rc beckmann vis Au",
            Bsdf::RoughConductor(RoughConductor {
                distribution: MicrofacetDistribution::Beckmann,
                alpha_u: 0.2,
                alpha_v: 0.2,
                sample_visible: true,
                eta: eta.clone(),
                k: k.clone(),
                specular_reflectance: Spectrum::Constant(1.0).into(),
            }),
        ),
        (
            "rc beckmann vis const",
            Bsdf::RoughConductor(RoughConductor {
                distribution: MicrofacetDistribution::Beckmann,
                alpha_u: 0.2,
                alpha_v: 0.2,
                sample_visible: true,
                eta: Spectrum::Constant(0.2),
                k: Spectrum::Constant(3.0),
                specular_reflectance: Spectrum::Constant(1.0).into(),
            }),
        ),
        (
            "rc ggx vis const",
            Bsdf::RoughConductor(RoughConductor {
                distribution: MicrofacetDistribution::Ggx,
                alpha_u: 0.2,
                alpha_v: 0.2,
                sample_visible: true,
                eta: Spectrum::Constant(0.2),
                k: Spectrum::Constant(3.0),
                specular_reflectance: Spectrum::Constant(1.0).into(),
            }),
        ),
        (
            "rc beckmann all const",
            Bsdf::RoughConductor(RoughConductor {
                distribution: MicrofacetDistribution::Beckmann,
                alpha_u: 0.2,
                alpha_v: 0.2,
                sample_visible: false,
                eta: Spectrum::Constant(0.2),
                k: Spectrum::Constant(3.0),
                specular_reflectance: Spectrum::Constant(1.0).into(),
            }),
        ),
        (
            "rd ggx vis",
            Bsdf::RoughDielectric(RoughDielectric {
                distribution: MicrofacetDistribution::Ggx,
                alpha_u: 0.2,
                alpha_v: 0.2,
                sample_visible: true,
                int_ior: Ior::Constant(1.5),
                ext_ior: Ior::Constant(1.0),
                specular_reflectance: Spectrum::Constant(1.0).into(),
                specular_transmittance: Spectrum::Constant(1.0).into(),
            }),
        ),
        (
            "rd beckmann vis",
            Bsdf::RoughDielectric(RoughDielectric {
                distribution: MicrofacetDistribution::Beckmann,
                alpha_u: 0.2,
                alpha_v: 0.2,
                sample_visible: true,
                int_ior: Ior::Constant(1.5),
                ext_ior: Ior::Constant(1.0),
                specular_reflectance: Spectrum::Constant(1.0).into(),
                specular_transmittance: Spectrum::Constant(1.0).into(),
            }),
        ),
    ] {
        let mut rng = Rng::from_u64(1);
        let n = 1_000_000;
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for _ in 0..n {
            if let Some(s) = b.sample(&wl, Vec2::ZERO, wi, rng.next_1d(), rng.next_2d()) {
                acc += s.weight[0];
            }
        }
        black_box(acc);
        let ts = t.elapsed().as_secs_f64() / n as f64 * 1e9;
        let t = std::time::Instant::now();
        for _ in 0..n {
            let wo = warp::square_to_cosine_hemisphere(rng.next_2d());
            acc += b.eval_pdf(&wl, Vec2::ZERO, wi, wo).1;
        }
        black_box(acc);
        let te = t.elapsed().as_secs_f64() / n as f64 * 1e9;
        let t = std::time::Instant::now();
        let mut c = 0usize;
        for _ in 0..n {
            c += grid
                .bin(warp::square_to_cosine_hemisphere(rng.next_2d()))
                .unwrap_or(0);
        }
        black_box(c);
        let tc = t.elapsed().as_secs_f64() / n as f64 * 1e9;
        eprintln!("{name}: sample {ts:.0} ns, eval_pdf {te:.0} ns, bin {tc:.0} ns");
    }
}
