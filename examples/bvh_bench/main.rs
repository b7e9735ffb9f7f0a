//! BVH benchmark: build time and ray throughput (closest hit and any hit) for the Cornell box
//! (36 triangles) and a procedural 1M-triangle mesh, with incoherent and primary-like rays.
//!
//! ```text
//! cargo run --release --example bvh_bench [-- RES [RAYS [PASSES]]]
//! ```
//! `RES` sets the mesh to `12·RES²` triangles (default 289 → 1,002,252); `RAYS` rays per set
//! (default 2,000,000); each throughput is the best of `PASSES` (default 3) passes. Threads:
//! the rayon pool (`RAYON_NUM_THREADS`, default all cores), plus a 1-thread run.

#[path = "rays.rs"]
mod rays;

use neumann::accel::Aggregate;
use neumann::geometry::{Ray, Vec3};
use neumann::shape::{Shape, procedural};
use rayon::prelude::*;
use std::time::Instant;

fn throughput(geo: &Aggregate, rays: &[(Vec3, Vec3)], passes: usize, shadow: bool) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut hits = 0;
    for _ in 0..passes {
        let t0 = Instant::now();
        hits = rays
            .par_chunks(4096)
            .map(|c| {
                c.iter()
                    .filter(|(o, d)| {
                        let r = Ray::new(*o, *d);
                        if shadow {
                            geo.occluded(&r, f32::INFINITY)
                        } else {
                            geo.intersect(&r, f32::INFINITY).is_some()
                        }
                    })
                    .count()
            })
            .sum();
        best = best.min(t0.elapsed().as_secs_f64());
    }
    (rays.len() as f64 / best / 1e6, hits)
}

fn bench(
    name: &str,
    shapes: impl Fn() -> Vec<Shape>,
    sets: &[(&str, Vec<(Vec3, Vec3)>)],
    passes: usize,
) {
    let mut builds = Vec::new();
    let mut geo = None;
    for _ in 0..3 {
        let s = shapes();
        let t0 = Instant::now();
        let g = Aggregate::new(s);
        builds.push(t0.elapsed().as_secs_f64());
        geo = Some(g);
    }
    let geo = geo.unwrap();
    builds.sort_by(f64::total_cmp);
    let st = geo.bvh().stats();
    println!(
        "{name}: {} primitives, build {:.2} ms (median of 3, {} threads), {} nodes, {} leaves, depth {}, SAH {:.2}",
        st.primitives,
        builds[1] * 1e3,
        rayon::current_num_threads(),
        st.interior_nodes,
        st.leaves,
        st.max_depth,
        st.sah_cost
    );
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for (set, rays) in sets {
        let (m, hits) = throughput(&geo, rays, passes, false);
        let (ms, shits) = throughput(&geo, rays, passes, true);
        let (m1, _) = single.install(|| throughput(&geo, rays, passes, false));
        println!(
            "  {set:<11} {:>5.2}M rays: closest {m:>6.2} Mrays/s ({hits} hits), any-hit {ms:>6.2} Mrays/s ({shits}), 1 thread closest {m1:>6.2}",
            rays.len() as f64 / 1e6
        );
    }
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numeric argument"))
        .collect();
    let res = args.first().copied().unwrap_or(289) as u32;
    let n = args.get(1).copied().unwrap_or(2_000_000);
    let passes = args.get(2).copied().unwrap_or(3);

    let cornell = procedural::cornell_box();
    let b = Aggregate::new(procedural::cornell_box()).bounds();
    let side = (n as f64).sqrt() as usize;
    let sets = [
        ("incoherent", rays::incoherent(b, n, 1)),
        (
            "primary",
            rays::primary(Vec3::new(0.0, 0.0, 3.9), Vec3::ZERO, 39.3, side, side),
        ),
    ];
    drop(cornell);
    bench("cornell box", procedural::cornell_box, &sets, passes);

    let t0 = Instant::now();
    let mesh = procedural::displaced_sphere(res, 1);
    let gen_s = t0.elapsed().as_secs_f64();
    let shape = Shape::mesh(mesh.clone()).unwrap();
    let b = shape.bounds();
    println!(
        "displaced sphere: generated {} triangles in {:.0} ms",
        mesh.indices.len(),
        gen_s * 1e3
    );
    let sets = [
        ("incoherent", rays::incoherent(b, n, 2)),
        (
            "primary",
            rays::primary(Vec3::new(0.0, 0.0, 3.5), Vec3::ZERO, 40.0, side, side),
        ),
    ];
    bench(
        "displaced sphere",
        || vec![Shape::mesh(mesh.clone()).unwrap()],
        &sets,
        passes,
    );
}
