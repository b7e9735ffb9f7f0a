//! Sample generation and warps from the unit square to the domains the renderer samples.
//!
//! # The sampler interface
//! A [`Sampler`] gives the random numbers of one camera sample, dimension after dimension:
//! [`Sampler::start_pixel_sample`] positions it at sample `index` of a pixel, then every
//! [`Sampler::next_1d`] / [`Sampler::next_2d`] call consumes the next dimension(s). Every sample is
//! a pure function of (seed, pixel, sample index, dimension), so images are bit-identical at any
//! thread count and one pixel sample can be replayed. [`Independent`] (uniform, independent
//! numbers from a PCG32 stream per pixel sample, Mitsuba's `independent`) is the first
//! implementation; a stratified or Owen-scrambled Sobol' sampler is another `impl Sampler`
//! selected by [`crate::render::SamplerType`], with no change to the integrator.
//!
//! # How a camera sample consumes dimensions
//! The order is fixed by [`crate::camera::Camera::sample`] and the integrator:
//! 1. the camera: film position (2D), wavelengths (1D), then the lens (2D, thin lens only) and the
//!    time (1D, only when the shutter is open for a non-zero interval);
//! 2. at each path vertex, in this order and only when they apply:
//!    - next-event estimation (the strategy uses NEE and the BSDF has a non-delta lobe): the
//!      light choice (1D), then the point on the light (2D);
//!    - BSDF sampling: the lobe (1D), then the direction (2D) — always drawn at a vertex that
//!      continues;
//!    - Russian roulette (from `rr_depth` on): 1D.
//! 3. At a dispersive vertex the path splits into one path per active wavelength lane; the lanes'
//!    sub-paths consume the following dimensions one after the other, lane 0 first.
//!
//! Dimensions are therefore drawn conditionally: the same dimension index can serve different
//! purposes in different paths. That is harmless for independent samples; a low-discrepancy
//! sampler meant to stratify per bounce must give each bounce a fixed budget of dimensions
//! (e.g. pbrt-v4's fixed `Get1D`/`Get2D` order padded with unused draws) — see the note in
//! `integrator/path.rs`.

pub mod stats;
pub mod warp;

#[cfg(test)]
pub mod chi2;

use glam::{UVec2, Vec2};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;

/// The random numbers of one camera sample, drawn dimension by dimension (see the module doc).
pub trait Sampler: Send {
    /// Position the sampler at sample `index` of `pixel`, at dimension 0.
    fn start_pixel_sample(&mut self, pixel: UVec2, index: u32);
    /// The next dimension: a number in [0, 1).
    fn next_1d(&mut self) -> f32;
    /// The next two dimensions.
    fn next_2d(&mut self) -> Vec2;
}

/// SplitMix64 finaliser (a bijection of u64), to decorrelate nearby (pixel, index) pairs before
/// seeding PCG, and frames of a sequence (`render::frame_seed`).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// A uniform random stream (PCG32), for samplers and for tests and tools that need one.
#[derive(Clone, Debug)]
pub struct Rng {
    pcg: Pcg32,
}

impl Rng {
    /// The stream of sample `index` of the pixel with linear index `pixel`, for a global `seed`.
    #[inline]
    pub fn for_pixel_sample(seed: u64, pixel: u64, index: u64) -> Self {
        let state = mix64(seed ^ mix64(pixel.wrapping_mul(0x9e3779b97f4a7c15) ^ mix64(index)));
        let stream = mix64(pixel ^ (seed << 32) ^ 0x5851f42d4c957f2d);
        Self {
            pcg: Pcg32::new(state, stream),
        }
    }

    /// A generator seeded from one number (for tests and tools).
    pub fn from_u64(seed: u64) -> Self {
        Self {
            pcg: Pcg32::seed_from_u64(seed),
        }
    }

    /// A uniform number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        // 24 random mantissa bits: exactly representable, never 1.0.
        (self.pcg.random::<u32>() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_1d();
        let y = self.next_1d();
        Vec2::new(x, y)
    }
}

/// Independent uniform samples (Mitsuba's `independent`): a fresh [`Rng`] stream per pixel
/// sample, seeded from (seed, pixel, index).
#[derive(Clone, Debug)]
pub struct Independent {
    seed: u64,
    /// Film width, to turn a pixel into its linear index.
    width: u32,
    rng: Rng,
}

impl Independent {
    pub fn new(seed: u64, width: u32) -> Self {
        Self {
            seed,
            width,
            rng: Rng::for_pixel_sample(seed, 0, 0),
        }
    }
}

impl Sampler for Independent {
    #[inline]
    fn start_pixel_sample(&mut self, pixel: UVec2, index: u32) {
        let linear = pixel.y as u64 * self.width as u64 + pixel.x as u64;
        self.rng = Rng::for_pixel_sample(self.seed, linear, index as u64);
    }

    #[inline]
    fn next_1d(&mut self) -> f32 {
        self.rng.next_1d()
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        self.rng.next_2d()
    }
}
