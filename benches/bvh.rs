//! Ray–BVH traversal on `scenes/torus_knot.json` (a 106,496-triangle knot on a cube and a
//! ground plane): closest hit with surface data ([`Aggregate::intersect`], what a path vertex
//! costs) and any hit ([`Aggregate::occluded`], a shadow ray), each for
//! * `coherent` rays: the scene camera's rays through the pixel centres of a 128 × 128 window
//!   around the knot, in 8 × 8 tiles (as a tile renderer traces them);
//! * `incoherent` rays: origins uniform in the knot's bounding box, directions uniform on the
//!   sphere (as secondary bounces look).
//!
//! and the BVH build of the knot's scene on one thread (`build`). One thread throughout, so the
//! numbers do not depend on what else the machine runs; throughput is reported in rays/s.

mod common;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use neumann::accel::Aggregate;
use neumann::camera::CameraSample;
use neumann::geometry::{Ray, Vec2};
use neumann::sampling::Rng;
use neumann::scene::Scene;
use std::hint::black_box;

const WINDOW: u32 = 128;

fn load() -> Scene {
    let path = common::repo().join("scenes/torus_knot.json");
    neumann::scene::load_file(&path)
        .unwrap_or_else(|e| panic!("{e}"))
        .1
}

/// The camera's rays through the pixel centres of a `WINDOW²` window centred on the image, in
/// 8 × 8 tiles (row-major tiles, row-major pixels within a tile).
fn coherent(scene: &Scene) -> Vec<Ray> {
    let cam = &scene.camera;
    let (x0, y0) = ((cam.width - WINDOW) / 2, (cam.height - WINDOW) / 2);
    let mut rays = Vec::with_capacity((WINDOW * WINDOW) as usize);
    for ty in (0..WINDOW).step_by(8) {
        for tx in (0..WINDOW).step_by(8) {
            for y in ty..ty + 8 {
                for x in tx..tx + 8 {
                    let cs = CameraSample {
                        p_film: Vec2::new((x0 + x) as f32 + 0.5, (y0 + y) as f32 + 0.5),
                        u_lens: Vec2::ZERO,
                        time: 0.0,
                        u_wavelength: 0.5,
                    };
                    rays.push(cam.generate_ray(&cs).0);
                }
            }
        }
    }
    rays
}

fn incoherent(scene: &Scene, n: usize) -> Vec<Ray> {
    let mut rng = Rng::from_u64(7);
    let knot = scene.aggregate.shape(0).bounds();
    let o = common::points_in(knot, n, &mut rng);
    let d = common::directions(n, &mut rng);
    o.into_iter().zip(d).map(|(o, d)| Ray::new(o, d)).collect()
}

fn traversal(c: &mut Criterion) {
    let scene = load();
    let agg = &scene.aggregate;
    let coherent = coherent(&scene);
    let incoherent = incoherent(&scene, coherent.len());
    let mut g = c.benchmark_group("bvh");
    for (name, rays) in [("coherent", &coherent), ("incoherent", &incoherent)] {
        g.throughput(Throughput::Elements(rays.len() as u64));
        g.bench_function(format!("closest/{name}"), |b| {
            b.iter(|| {
                let mut hits = 0u32;
                for r in rays {
                    hits += agg.intersect(black_box(r), f32::INFINITY).is_some() as u32;
                }
                hits
            })
        });
        g.bench_function(format!("occluded/{name}"), |b| {
            b.iter(|| {
                let mut hits = 0u32;
                for r in rays {
                    hits += agg.occluded(black_box(r), f32::INFINITY) as u32;
                }
                hits
            })
        });
    }
    g.finish();
}

fn build(c: &mut Criterion) {
    let shapes = load().aggregate.shapes().to_vec();
    let n: usize = shapes.iter().map(|s| s.primitive_count()).sum();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let mut g = c.benchmark_group("bvh");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("build/torus_knot", |b| {
        b.iter_batched(
            || shapes.clone(),
            |s| one.install(|| Aggregate::new(s)),
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = traversal, build
}
criterion_main!(benches);
