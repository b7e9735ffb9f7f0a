//! Choosing a light and sampling it, per call.
//! * `light_sampler/{power,uniform,bvh}/{sample,pmf}`: the three rules of
//!   `integrator.light_sampler` over 1,024 area lights (small rectangles of random size,
//!   orientation and RGB radiance scattered through a 10 × 5 × 10 box), queried at shading
//!   points uniform in the box with random normals. `pmf` is asked for the light `sample`
//!   returned, as MIS asks.
//! * `area_light/{rectangle,sphere}/sample_li`: one area light's `sample_li` from reference
//!   points in a box around it (a two-triangle mesh samples by area, a sphere by the cone it
//!   subtends).

mod common;

use common::BATCH;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use neumann::accel::Aggregate;
use neumann::geometry::{Aabb, Mat4, Transform, Vec3};
use neumann::light::{AreaLight, Emitter, Light, LightSampler, LightSamplerKind};
use neumann::sampling::Rng;
use neumann::shape::{Mesh, Shape};
use neumann::spectrum::{SampledWavelengths, Spectrum};
use std::hint::black_box;

const LIGHTS: usize = 1024;

fn many_lights(rng: &mut Rng) -> (Aggregate, Vec<Light>, Aabb) {
    let region = Aabb::new(Vec3::new(-5.0, 0.0, -5.0), Vec3::new(5.0, 5.0, 5.0));
    let shapes: Vec<Shape> = common::points_in(region, LIGHTS, rng)
        .into_iter()
        .map(|p| {
            let axis = common::directions(1, rng)[0];
            let m = Mat4::from_translation(p)
                * Mat4::from_axis_angle(axis, std::f32::consts::TAU * rng.next_1d())
                * Mat4::from_scale(Vec3::splat(0.02 + 0.1 * rng.next_1d()));
            let t = Transform::new(m).expect("invertible");
            Shape::mesh(Mesh::rectangle(&t)).expect("a valid rectangle")
        })
        .collect();
    let lights = (0..LIGHTS as u32)
        .map(|shape| {
            let rgb = [rng.next_1d(), rng.next_1d(), rng.next_1d()].map(|v| 10.0 * v + 0.1);
            Light::Area(AreaLight {
                shape,
                radiance: Spectrum::from_rgb_illuminant(rgb),
            })
        })
        .collect();
    (Aggregate::new(shapes), lights, region)
}

fn samplers(c: &mut Criterion) {
    let mut rng = Rng::from_u64(11);
    let (agg, lights, region) = many_lights(&mut rng);
    let (_, radius) = agg.bounds().bounding_sphere();
    let powers: Vec<f32> = lights.iter().map(|l| l.power(&agg, radius)).collect();
    let bounds: Vec<_> = lights.iter().map(|l| l.bounds(&agg)).collect();
    let p = common::points_in(region, BATCH, &mut rng);
    let n = common::directions(BATCH, &mut rng);
    let u: Vec<f32> = (0..BATCH).map(|_| rng.next_1d()).collect();
    let mut g = c.benchmark_group("light_sampler");
    g.throughput(Throughput::Elements(BATCH as u64));
    for (name, kind) in [
        ("power", LightSamplerKind::Power),
        ("uniform", LightSamplerKind::Uniform),
        ("bvh", LightSamplerKind::Bvh),
    ] {
        let ls = LightSampler::new(kind, &powers, &bounds);
        let picked: Vec<usize> = (0..BATCH)
            .map(|i| ls.sample(p[i], n[i], u[i]).map_or(0, |s| s.0))
            .collect();
        g.bench_function(format!("{name}/sample"), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for i in 0..BATCH {
                    if let Some((_, pmf)) = black_box(&ls).sample(p[i], n[i], u[i]) {
                        acc += pmf;
                    }
                }
                acc
            })
        });
        g.bench_function(format!("{name}/pmf"), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for i in 0..BATCH {
                    acc += black_box(&ls).pmf(p[i], n[i], picked[i]);
                }
                acc
            })
        });
    }
    g.finish();
}

fn sample_li(c: &mut Criterion) {
    let mut rng = Rng::from_u64(12);
    let rect = Transform::new(
        Mat4::from_translation(Vec3::new(0.0, 2.0, 0.0))
            * Mat4::from_axis_angle(Vec3::X, std::f32::consts::FRAC_PI_2)
            * Mat4::from_scale(Vec3::splat(0.5)),
    )
    .expect("invertible");
    let shapes = vec![
        Shape::mesh(Mesh::rectangle(&rect)).expect("a valid rectangle"),
        Shape::sphere(Vec3::new(0.0, 2.0, 0.0), 0.5, false).expect("a valid sphere"),
    ];
    let agg = Aggregate::new(shapes);
    let radiance = Spectrum::from_rgb_illuminant([10.0, 8.0, 6.0]);
    // Reference points below the lights (the rectangle faces down, +z rotated to −y).
    let region = Aabb::new(Vec3::new(-3.0, -1.0, -3.0), Vec3::new(3.0, 1.0, 3.0));
    let refs = common::points_in(region, BATCH, &mut rng);
    let u = common::uniform_2d(BATCH, &mut rng);
    let wl: Vec<SampledWavelengths> = (0..BATCH)
        .map(|_| SampledWavelengths::sample_visible(rng.next_1d()))
        .collect();
    let mut g = c.benchmark_group("area_light");
    g.throughput(Throughput::Elements(BATCH as u64));
    for (name, shape) in [("rectangle", 0), ("sphere", 1)] {
        let light = Light::Area(AreaLight {
            shape,
            radiance: radiance.clone(),
        });
        g.bench_function(format!("{name}/sample_li"), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for i in 0..BATCH {
                    if let Some(s) = black_box(&light).sample_li(&agg, refs[i], 0.0, &wl[i], u[i]) {
                        acc += s.pdf;
                    }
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
    targets = samplers, sample_li
}
criterion_main!(benches);
