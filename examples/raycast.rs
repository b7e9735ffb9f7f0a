//! Ray-cast throughput of neumann's aggregate (closest hit with its surface interaction, closest
//! hit without it, and any hit) on rays read from files, for `tools/raycast_compare.py`, which
//! writes the rays and times Mitsuba (Embree) on the same ones.
//!
//! ```text
//! cargo run --release --example raycast -- SCENE.json RAYS.bin [RAYS.bin ...]
//! ```
//! A ray file is little-endian f32 `ox oy oz dx dy dz` per ray. Each line printed is
//! `raycast <file> <intersect|preliminary|occluded> <Mrays/s> <hits>`: the best of 4 passes over
//! all rays, on the rayon pool (`RAYON_NUM_THREADS`, default all cores), `t_max` = ∞.

use neumann::geometry::{Ray, Vec3};
use rayon::prelude::*;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: raycast SCENE.json RAYS.bin [RAYS.bin ...]");
        std::process::exit(2);
    }
    let scene = match neumann::scene::load_file(std::path::Path::new(&args[1])) {
        Ok((_, s)) => s,
        Err(e) => {
            eprintln!("raycast: {e}");
            std::process::exit(2);
        }
    };
    for f in &args[2..] {
        let bytes = match std::fs::read(f) {
            Ok(b) if b.len() % 24 == 0 => b,
            Ok(_) => {
                eprintln!("raycast: {f}: not a whole number of 24-byte rays");
                std::process::exit(2);
            }
            Err(e) => {
                eprintln!("raycast: {f}: {e}");
                std::process::exit(2);
            }
        };
        let v: Vec<f32> = bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        let rays: Vec<Ray> = v
            .chunks_exact(6)
            .map(|c| Ray::new(Vec3::new(c[0], c[1], c[2]), Vec3::new(c[3], c[4], c[5])))
            .collect();
        // Each query as a plain function, chosen once per pass rather than per ray.
        type Query = fn(&neumann::accel::Aggregate, &Ray) -> bool;
        let queries: [(&str, Query); 3] = [
            ("intersect", |a, r| a.intersect(r, f32::INFINITY).is_some()),
            ("preliminary", |a, r| {
                a.intersect_preliminary(r, f32::INFINITY).is_some()
            }),
            ("occluded", |a, r| a.occluded(r, f32::INFINITY)),
        ];
        for (kind, query) in queries {
            let mut best = f64::INFINITY;
            let mut hits = 0;
            for _ in 0..4 {
                let t0 = Instant::now();
                hits = rays
                    .par_chunks(4096)
                    .map(|c| c.iter().filter(|r| query(&scene.aggregate, r)).count())
                    .sum();
                best = best.min(t0.elapsed().as_secs_f64());
            }
            let mrays = rays.len() as f64 / best / 1e6;
            println!("raycast {f} {kind} {mrays:.2} {hits}");
        }
    }
}
