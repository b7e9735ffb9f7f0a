//! BSDF `sample` and `eval` in the local shading frame, per call, for the three BSDFs most paths
//! meet: `diffuse` (an RGB reflectance), `roughconductor` (GGX, α = 0.2, copper's tabulated η and
//! k) and `roughdielectric` (GGX, α = 0.2, η = 1.5046 against air). Each iteration runs the same
//! `BATCH` inputs: incident directions cosine-distributed on the upper hemisphere, wavelengths
//! drawn as a camera sample draws them; `eval` takes outgoing directions uniform on the sphere
//! (so the dielectric evaluates reflection and transmission, the one-sided BSDFs their early-out
//! below the horizon as often as a path does). Throughput in calls/s.

mod common;

use common::BATCH;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use neumann::bsdf::{
    Bsdf, Bxdf, Diffuse, Ior, MicrofacetDistribution, RoughConductor, RoughDielectric, ior,
};
use neumann::geometry::{Vec2, Vec3};
use neumann::sampling::{Rng, warp};
use neumann::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};
use std::hint::black_box;

fn bsdfs() -> Vec<(&'static str, Bsdf)> {
    let one = || Spectrum::Constant(1.0).into();
    let (eta, k) = ior::conductor_preset("Cu").expect("copper is a preset");
    vec![
        (
            "diffuse",
            Bsdf::Diffuse(Diffuse {
                reflectance: Spectrum::from_rgb_reflectance([0.7, 0.4, 0.2]).into(),
            }),
        ),
        (
            "roughconductor",
            Bsdf::RoughConductor(RoughConductor {
                distribution: MicrofacetDistribution::Ggx,
                alpha_u: 0.2,
                alpha_v: 0.2,
                sample_visible: true,
                eta,
                k,
                specular_reflectance: one(),
            }),
        ),
        (
            "roughdielectric",
            Bsdf::RoughDielectric(RoughDielectric {
                distribution: MicrofacetDistribution::Ggx,
                alpha_u: 0.2,
                alpha_v: 0.2,
                sample_visible: true,
                int_ior: Ior::Constant(1.5046),
                ext_ior: Ior::Constant(1.0),
                specular_reflectance: one(),
                specular_transmittance: one(),
            }),
        ),
    ]
}

struct Inputs {
    wl: Vec<SampledWavelengths>,
    wi: Vec<Vec3>,
    wo: Vec<Vec3>,
    u1: Vec<f32>,
    u2: Vec<Vec2>,
}

fn inputs() -> Inputs {
    let mut rng = Rng::from_u64(3);
    Inputs {
        wl: (0..BATCH)
            .map(|_| SampledWavelengths::sample_visible(rng.next_1d()))
            .collect(),
        wi: (0..BATCH)
            .map(|_| warp::square_to_cosine_hemisphere(rng.next_2d()))
            .collect(),
        wo: common::directions(BATCH, &mut rng),
        u1: (0..BATCH).map(|_| rng.next_1d()).collect(),
        u2: common::uniform_2d(BATCH, &mut rng),
    }
}

fn bench(c: &mut Criterion) {
    let x = inputs();
    let mut g = c.benchmark_group("bsdf");
    g.throughput(Throughput::Elements(BATCH as u64));
    for (name, bsdf) in bsdfs() {
        g.bench_function(format!("{name}/sample"), |b| {
            b.iter(|| {
                let mut acc = SampledSpectrum::ZERO;
                for i in 0..BATCH {
                    if let Some(s) =
                        black_box(&bsdf).sample(&x.wl[i], Vec2::ZERO, x.wi[i], x.u1[i], x.u2[i])
                    {
                        acc += s.weight;
                    }
                }
                acc
            })
        });
        g.bench_function(format!("{name}/eval"), |b| {
            b.iter(|| {
                let mut acc = SampledSpectrum::ZERO;
                for i in 0..BATCH {
                    acc += black_box(&bsdf).eval(&x.wl[i], Vec2::ZERO, x.wi[i], x.wo[i]);
                }
                acc
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = bench
}
criterion_main!(benches);
