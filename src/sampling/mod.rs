//! Sample generation and warps from the unit square to the domains the renderer samples.
//!
//! # The sampler interface
//! A [`Sampler`] gives the random numbers of one camera sample, dimension after dimension:
//! [`Sampler::start_pixel_sample`] positions it at sample `index` of a pixel, then every
//! [`Sampler::next_1d`] / [`Sampler::next_2d`] call consumes the next dimension(s), and
//! [`Sampler::start_dimension`] moves to a given dimension of the layout [`dims`]. Every sample
//! is a pure function of (seed, pixel, sample index, dimension), so images are bit-identical at
//! any thread count and one pixel sample can be replayed. The implementations, selected by
//! [`crate::render::SamplerType`] (`sensor.sampler.type`, or `render --sampler`):
//! - [`Independent`] (`independent`): uniform, independent numbers from a PCG32 stream per
//!   pixel sample (Mitsuba's `independent`, and its default). It ignores `start_dimension`: its
//!   dimensions follow one another whatever they are used for.
//! - [`ZSobol`] (`zsobol`, a scene's default, as pbrt-v4's): Owen-scrambled Sobol' points in
//!   Morton order across pixels (pbrt-v4's `ZSobolSampler`; [`zsobol`]): every 2D draw is a
//!   scrambled (0, 2)-sequence over the samples of a pixel, so the film position, the light
//!   point and the BSDF direction of each bounce are each stratified; the error is spread like
//!   blue noise across pixels at power-of-two spp.
//! - [`PaddedSobol`] (`paddedsobol`): the same kind of points per pixel, each pixel randomised
//!   on its own (Burley 2020's shuffled, scrambled Sobol'; [`padded_sobol`]): no blue noise, but
//!   a cheaper draw (one hash of (pixel, dimension) instead of a permutation of every digit of
//!   a Morton index), for the lowest error per second.
//!
//! The samples of the last two are not independent: only the spread over seeds estimates their
//! error (`crate::validation::run_replicates`), not the per-pixel variance.
//!
//! # How a camera sample consumes dimensions
//! The order is fixed by [`crate::camera::Camera::sample`] and the integrator, and every
//! purpose starts at the fixed dimension [`dims`] gives it:
//! 1. the camera ([`dims::FILM`] …): film position (2D), wavelengths (1D), then the lens (2D,
//!    thin lens only) and the time (1D, only when the shutter is open for a non-zero interval);
//! 2. at each path vertex ([`dims::vertex`] of its depth), in this order and only when they
//!    apply:
//!    - next-event estimation (the strategy uses NEE and the BSDF has a non-delta lobe): one
//!      unused dimension, then the light choice and the point on the light from one 2D draw
//!      (the choice's coordinate remapped within the chosen light's probability is the point's
//!      first coordinate: `LightSampler::sample_with_share`) — [`dims::Slot::Nee`];
//!    - BSDF sampling: the lobe (1D), then the direction (2D) — always drawn at a vertex that
//!      continues — [`dims::Slot::Bsdf`];
//!    - Russian roulette (from `rr_depth` on): 1D — [`dims::Slot::Roulette`].
//! 3. At a dispersive vertex the path splits into one path per active wavelength lane of one
//!    parity, picked by a 1D draw at that vertex's (otherwise unused) first NEE dimension; lane
//!    k's sub-path takes its vertices' dimensions from its own lane `k + 1` of the layout (the
//!    unsplit path is lane 0), so the sub-paths never share a number.
//!
//! A number that nothing would read — the unused NEE dimension, the point on a delta light,
//! the lobe of a one-lobe BSDF, the direction of a delta one — is skipped rather than drawn
//! ([`Sampler::skip_1d`], [`Sampler::skip_2d`]): its dimensions are consumed all the same, so
//! every later draw is what it was.
//!
//! Draws are conditional (a vertex without NEE draws 3 or 4 numbers, one with it 6 or 7), so for
//! [`Independent`] the same dimension index can serve different purposes in different paths;
//! that is harmless for independent numbers, and its stream — every image rendered with it — is
//! as it was before the layout existed. A sampler that stratifies across samples needs each
//! purpose at the same dimension in every sample: `start_dimension` gives it that, leaving the
//! dimensions of a skipped purpose unused (pbrt-v4's fixed `Get1D`/`Get2D` order, padded).
//!
//! Unbiasedness does not depend on it: with independent random scrambles per dimension, the
//! numbers of one camera sample are independent and uniform whichever dimensions are drawn, as
//! long as no dimension is drawn twice — which the layout guarantees (a vertex draws at most
//! [`dims::VERTEX`] numbers, and lanes are disjoint).

pub mod padded_sobol;
#[cfg(test)]
mod qmc_tests;
pub mod sobol;
pub mod stats;
pub mod warp;
pub mod zsobol;

pub use padded_sobol::PaddedSobol;
pub use zsobol::ZSobol;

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
    /// Continue at dimension `dim` of the current sample (a position of [`dims`]). Samplers whose
    /// dimensions are independent of one another ignore it (the default).
    #[inline]
    fn start_dimension(&mut self, dim: u32) {
        let _ = dim;
    }
    /// Consume the dimension [`Sampler::next_1d`] would, without computing its number (for a
    /// draw the estimator would not read): every later draw is what it would have been.
    #[inline]
    fn skip_1d(&mut self) {
        self.next_1d();
    }
    /// Consume the two dimensions [`Sampler::next_2d`] would, as [`Sampler::skip_1d`].
    #[inline]
    fn skip_2d(&mut self) {
        self.next_2d();
    }
}

/// Where each purpose's draws start in a camera sample (see the module doc): the camera's
/// dimensions first, then [`VERTEX`](dims::VERTEX) per path vertex, for each of
/// [`LANES`](dims::LANES) lanes (the unsplit path and the eight single-wavelength sub-paths of a
/// dispersive split).
pub mod dims {
    /// Film position (2D).
    pub const FILM: u32 = 0;
    /// The wavelengths' number (1D).
    pub const WAVELENGTH: u32 = 2;
    /// Point on the lens (2D, thin lens only).
    pub const LENS: u32 = 3;
    /// Time in the shutter interval (1D, open shutter only).
    pub const TIME: u32 = 5;
    /// Dimensions of the camera.
    pub const CAMERA: u32 = 6;
    /// Dimensions of one path vertex: NEE 1 + 2, BSDF 1 + 2, Russian roulette 1.
    pub const VERTEX: u32 = 7;
    /// Lane 0 (the path as traced from the camera) and lanes 1…8 (the sub-path of wavelength
    /// lane k = 0…7 after a dispersive split): `1 + N_LAMBDA`, which the integrator asserts.
    pub const LANES: u32 = 9;

    /// The draws of a path vertex, at their offsets in its [`VERTEX`] dimensions.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Slot {
        /// Unused (1D; the light choice before it shared the point's 2D draw), then the light
        /// choice and the point on the light (2D: the choice's number remapped is the point's
        /// first coordinate).
        Nee = 0,
        /// Lobe (1D), direction (2D).
        Bsdf = 3,
        /// Russian roulette (1D).
        Roulette = 6,
    }

    /// The first dimension of `slot` at the vertex reached after `depth` segments, in `lane`.
    /// Wraps (harmlessly: dimensions are only hashed) past ~10^8 bounces.
    #[inline]
    pub fn vertex(depth: u32, lane: u32, slot: Slot) -> u32 {
        debug_assert!(lane < LANES);
        CAMERA
            .wrapping_add(
                depth
                    .wrapping_mul(LANES)
                    .wrapping_add(lane)
                    .wrapping_mul(VERTEX),
            )
            .wrapping_add(slot as u32)
    }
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

    /// Advance the stream past `n` numbers (PCG's state step alone, its output unused).
    #[inline]
    pub fn skip(&mut self, n: u64) {
        self.pcg.advance(n);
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

    #[inline]
    fn skip_1d(&mut self) {
        self.rng.skip(1);
    }

    #[inline]
    fn skip_2d(&mut self) {
        self.rng.skip(2);
    }
}

#[cfg(test)]
mod tests {
    use super::dims::{self, Slot};

    #[test]
    fn the_dimension_layout_never_reuses_a_dimension() {
        // Every (depth, lane) vertex's draws — NEE 3, BSDF 3, roulette 1 — and the camera's 6
        // occupy disjoint dimensions.
        let mut used = std::collections::BTreeMap::new();
        for d in 0..dims::CAMERA {
            used.insert(d, "camera".to_string());
        }
        for depth in 0..64 {
            for lane in 0..dims::LANES {
                for (slot, n) in [(Slot::Nee, 3), (Slot::Bsdf, 3), (Slot::Roulette, 1)] {
                    let first = dims::vertex(depth, lane, slot);
                    for d in first..first + n {
                        let who = format!("{depth}/{lane}/{slot:?}");
                        if let Some(prev) = used.insert(d, who.clone()) {
                            panic!("dimension {d}: {prev} and {who}");
                        }
                    }
                }
            }
        }
        // And nothing is left unused between them: the layout is dense.
        let n = used.len() as u32;
        assert_eq!(*used.keys().last().unwrap(), n - 1);
        assert_eq!(dims::LENS + 2, dims::TIME);
        assert_eq!(dims::TIME + 1, dims::CAMERA);
    }

    #[test]
    fn a_skipped_draw_leaves_every_later_draw_unchanged() {
        use super::{Independent, PaddedSobol, Sampler, ZSobol};
        use glam::{UVec2, Vec2};
        // A camera sample's draws (1D or 2D, some at a new dimension of the layout), drawn in
        // full and then with every other one skipped: the draws kept must be bit for bit the
        // same, for each sampler, in several pixels and samples.
        let script: [(u32, Option<u32>); 9] = [
            (2, None),
            (1, None),
            (1, Some(6)),
            (2, None),
            (1, Some(9)),
            (2, None),
            (1, None),
            (2, Some(13)),
            (1, None),
        ];
        let run = |s: &mut dyn Sampler, pixel: UVec2, index: u32, skip: bool| -> Vec<Vec2> {
            s.start_pixel_sample(pixel, index);
            let mut out = Vec::new();
            for (k, &(n, dim)) in script.iter().enumerate() {
                if let Some(d) = dim {
                    s.start_dimension(d);
                }
                if skip && k % 2 == 1 {
                    if n == 1 {
                        s.skip_1d()
                    } else {
                        s.skip_2d()
                    }
                    continue;
                }
                out.push(if n == 1 {
                    Vec2::new(s.next_1d(), -1.0)
                } else {
                    s.next_2d()
                });
            }
            out
        };
        let mut samplers: Vec<Box<dyn Sampler>> = vec![
            Box::new(Independent::new(3, 40)),
            Box::new(PaddedSobol::new(3, 40)),
            Box::new(ZSobol::new(3, 16, 40, 30)),
        ];
        for s in samplers.iter_mut() {
            for (pixel, index) in [
                (UVec2::new(0, 0), 0),
                (UVec2::new(7, 21), 5),
                (UVec2::new(39, 29), 15),
            ] {
                let full = run(s.as_mut(), pixel, index, false);
                let kept: Vec<Vec2> = full.iter().step_by(2).copied().collect();
                assert_eq!(
                    run(s.as_mut(), pixel, index, true),
                    kept,
                    "{pixel} #{index}"
                );
            }
        }
    }
}
