//! What every bench shares: criterion's settings (short enough that a whole `cargo bench` takes a
//! few minutes, long enough for stable medians) and reproducible random inputs.

#![allow(dead_code)] // each bench binary uses its own subset

use criterion::Criterion;
use neumann::geometry::{Aabb, Vec2, Vec3};
use neumann::sampling::{Rng, warp};
use std::path::PathBuf;
use std::time::Duration;

/// Inputs per iteration of the per-call kernels (BSDFs, light sampling, spectra): large enough
/// that the loop overhead and criterion's timer resolution vanish, small enough for L1/L2.
pub const BATCH: usize = 1024;

/// Criterion with 1 s of warm-up, 2 s of measurement and 40 samples per bench: a median with a
/// confidence interval of about ±1 % on a quiet machine. `cargo bench -- --measurement-time 10`
/// and friends override these for a careful comparison.
pub fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40)
        .configure_from_args()
}

/// The repository's root (for scenes and meshes).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `n` points uniform in `b`.
pub fn points_in(b: Aabb, n: usize, rng: &mut Rng) -> Vec<Vec3> {
    (0..n)
        .map(|_| b.min + Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * b.extent())
        .collect()
}

/// `n` unit directions uniform on the sphere.
pub fn directions(n: usize, rng: &mut Rng) -> Vec<Vec3> {
    (0..n)
        .map(|_| warp::square_to_uniform_sphere(rng.next_2d()))
        .collect()
}

/// `n` pairs of uniform numbers in [0, 1)².
pub fn uniform_2d(n: usize, rng: &mut Rng) -> Vec<Vec2> {
    (0..n).map(|_| rng.next_2d()).collect()
}
