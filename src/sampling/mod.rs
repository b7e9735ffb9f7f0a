//! Random numbers and warps from the unit square to the domains the renderer samples.
//!
//! Every sample is a pure function of (seed, pixel, sample index): a fresh PCG32 stream is seeded
//! from those, so images are bit-identical at any thread count and one sample can be replayed.

pub mod warp;

#[cfg(test)]
pub mod chi2;

use glam::Vec2;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;

/// The random source of one camera sample: dimensions are drawn in a fixed order.
pub struct Sampler {
    rng: Pcg32,
}

/// SplitMix64 finaliser, to decorrelate nearby (pixel, index) pairs before seeding PCG.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

impl Sampler {
    /// Sampler for sample `index` of pixel `pixel` (a linear pixel index) with a global `seed`.
    #[inline]
    pub fn new(seed: u64, pixel: u64, index: u64) -> Self {
        let state = mix64(seed ^ mix64(pixel.wrapping_mul(0x9e3779b97f4a7c15) ^ mix64(index)));
        let stream = mix64(pixel ^ (seed << 32) ^ 0x5851f42d4c957f2d);
        Self {
            rng: Pcg32::new(state, stream),
        }
    }

    /// A uniform number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        // 24 random mantissa bits: exactly representable, never 1.0.
        (self.rng.random::<u32>() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_1d();
        let y = self.next_1d();
        Vec2::new(x, y)
    }

    /// A fresh generator seeded from this one (for tests and tools).
    pub fn from_u64(seed: u64) -> Self {
        Self {
            rng: Pcg32::seed_from_u64(seed),
        }
    }
}
