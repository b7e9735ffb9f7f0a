//! neumann's BVH against `obvhs` 0.4 (a pure-Rust CWBVH) on the same mesh and the same rays,
//! with interleaved passes so that background load affects both alike.
//!
//! obvhs is a dev-dependency (Cargo.toml), so this builds with the tests and examples;
//! run it with `cargo run --release --example bvh_vs_obvhs [-- RES [RAYS [PASSES]]]`.
//! Both sides compute only what each API returns: neumann a full [`Intersection`] (point,
//! normals, uv, ids), obvhs the distance and primitive id.
//!
//! [`Intersection`]: neumann::accel::Intersection

#[path = "rays.rs"]
mod rays;

use glam::Vec3A;
use neumann::accel::Aggregate;
use neumann::geometry::{Ray, Vec3};
use neumann::shape::{Shape, procedural};
use obvhs::{
    BvhBuildParams, cwbvh::builder::build_cwbvh_from_tris, ray::RayHit, triangle::Triangle,
};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Best-of-`passes` throughput in Mrays/s of `trace` over `rays` on the current rayon pool.
fn mrays(
    rays: &[(Vec3, Vec3)],
    passes: usize,
    trace: &(dyn Fn(Vec3, Vec3) -> bool + Sync),
) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut hits = 0;
    for _ in 0..passes {
        let t0 = Instant::now();
        hits = rays
            .par_chunks(4096)
            .map(|c| c.iter().filter(|(o, d)| trace(*o, *d)).count())
            .sum();
        best = best.min(t0.elapsed().as_secs_f64());
    }
    (rays.len() as f64 / best / 1e6, hits)
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numeric argument"))
        .collect();
    let res = args.first().copied().unwrap_or(289) as u32;
    let n = args.get(1).copied().unwrap_or(2_000_000);
    let passes = args.get(2).copied().unwrap_or(3);
    let side = (n as f64).sqrt() as usize;

    let mesh = procedural::displaced_sphere(res, 1);
    let sets = [
        ("incoherent", rays::incoherent(mesh.bounds(), n, 2)),
        (
            "primary",
            rays::primary(Vec3::new(0.0, 0.0, 3.5), Vec3::ZERO, 40.0, side, side),
        ),
    ];

    let t0 = Instant::now();
    let geo = Aggregate::new(vec![Shape::mesh(mesh.clone()).unwrap()]);
    let t_ours = t0.elapsed();
    let tris: Vec<Triangle> = mesh
        .indices
        .iter()
        .map(|f| {
            let p = f.map(|i| Vec3A::from(mesh.positions[i as usize]));
            Triangle {
                v0: p[0],
                v1: p[1],
                v2: p[2],
            }
        })
        .collect();
    let t0 = Instant::now();
    let bvh = build_cwbvh_from_tris(
        &tris,
        BvhBuildParams::medium_build(),
        &mut Duration::default(),
    );
    let t_obvhs = t0.elapsed();
    // Triangles in BVH order, as obvhs's own examples do for locality.
    let tris: Vec<Triangle> = bvh
        .primitive_indices
        .iter()
        .map(|&i| tris[i as usize])
        .collect();
    println!(
        "{} triangles; build: neumann {:.1} ms, obvhs medium_build {:.1} ms ({} threads)",
        mesh.indices.len(),
        t_ours.as_secs_f64() * 1e3,
        t_obvhs.as_secs_f64() * 1e3,
        rayon::current_num_threads()
    );

    let ours = |o: Vec3, d: Vec3| geo.intersect(&Ray::new(o, d), f32::INFINITY).is_some();
    let ours_any = |o: Vec3, d: Vec3| geo.occluded(&Ray::new(o, d), f32::INFINITY);
    let theirs = |o: Vec3, d: Vec3| {
        let ray = obvhs::ray::Ray::new_inf(Vec3A::from(o), Vec3A::from(d));
        let mut hit = RayHit::none();
        bvh.ray_traverse(ray, &mut hit, |r, id| tris[id].intersect(r))
    };
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for (set, rays) in &sets {
        for (label, pool) in [("all threads", None), ("1 thread", Some(&single))] {
            let run = || {
                let (mut a, mut b, mut c) = ((0.0, 0), (0.0, 0), (0.0, 0));
                for _ in 0..passes {
                    // Interleave single passes; keep each side's best.
                    let x = mrays(rays, 1, &ours);
                    let y = mrays(rays, 1, &ours_any);
                    let z = mrays(rays, 1, &theirs);
                    a = if x.0 > a.0 { x } else { a };
                    b = if y.0 > b.0 { y } else { b };
                    c = if z.0 > c.0 { z } else { c };
                }
                (a, b, c)
            };
            let (a, b, c) = match pool {
                Some(p) => p.install(run),
                None => run(),
            };
            println!(
                "  {set:<10} {label:<11}: neumann {:>5.2} Mrays/s ({} hits), any-hit {:>5.2} | obvhs {:>5.2} Mrays/s ({} hits)",
                a.0, a.1, b.0, c.0, c.1
            );
        }
    }
}
