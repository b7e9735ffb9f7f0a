//! `paddedsobol`: shuffled, Owen-scrambled Sobol' points per pixel, padded across dimensions
//! (Burley, "Practical Hash-based Owen Scrambling", JCGT 9(4), 2020, §4–5; pbrt-v4's
//! `PaddedSobolSampler` is the same construction with a random instead of a nested shuffle).
//!
//! ```json
//! "sampler": { "type": "paddedsobol", "sample_count": 64, "seed": 0 }
//! ```
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `sample_count` | integer ≥ 1 | 4 | samples per pixel; a power of two stratifies best |
//! | `seed` | integer | 0 | picks the randomisation: different seeds are independent scrambles |
//!
//! **Every draw is a 2D (or 1D) Sobol' point of dimensions (0, 1) (or 0)**, as in
//! [`super::zsobol`]; what differs is the index. Sample `s` of a pixel, at sampler dimension
//! `d`, is point `σ_a(s)` of the sequence, where `σ_a` is a nested uniform scramble of the index
//! bits ([`sobol::nested_uniform_scramble`]: each bit flipped by a hash of the bits above it),
//! and the point's coordinates are then Owen-scrambled by seeds `b`, `c`; `a, b, c` are hashed
//! from `(seed, pixel, d)`. Being nested, `σ_a` maps every aligned block of 2^k indices onto an
//! aligned block, so the first 2^k samples of a pixel are a (0, k, 2)-net in every 2D draw — at
//! every power-of-two stage of a progressive render, and with `sample_count` unknown (a time
//! budget). Different dimensions are decorrelated by their independent shuffles and scrambles
//! (padding: only the first two generator matrices are needed).
//!
//! **Against `zsobol`.** Equally stratified points in each pixel, but the pixels randomised
//! independently: no Morton order across them, so no blue-noise spread of the error, and none
//! of the correlation between neighbouring pixels that the reconstruction filter's overlap
//! could turn into a slightly lower error (measured at 64 spp: relMSE 0.3–2 % above zsobol's on
//! five validation scenes). A draw costs one 64-bit hash, three Owen hash chains and four table
//! look-ups instead of a permutation of every base-4 digit of a Morton index: about 0.93 of
//! zsobol's time per sample.
//!
//! **Other sample counts** are unbiased but less well stratified: a pixel's `spp` samples are
//! the first `spp` of its sequence, each power-of-two prefix of which is a net.
//!
//! **Error estimates.** The samples of a pixel are not independent, so the per-pixel sample
//! variance does not estimate the variance of the mean; independent seeds do
//! (`crate::validation::run_replicates`).

use super::{Sampler, mix64, sobol};
use glam::{UVec2, Vec2};

/// Shuffled Owen-scrambled Sobol' points per pixel (see the module doc).
#[derive(Clone, Debug)]
pub struct PaddedSobol {
    /// The seed, hashed.
    seed: u64,
    /// Film width, to turn a pixel into its linear index.
    width: u32,
    /// The hash of the seed and the current pixel.
    pixel_key: u64,
    /// The current sample index, bit-reversed (what the index scramble takes).
    index_reversed: u32,
    /// The sampler dimension of the next draw.
    dimension: u32,
}

impl PaddedSobol {
    pub fn new(seed: u64, width: u32) -> Self {
        Self {
            seed: mix64(seed ^ 0x7a1d_c0b3_e4f1_2c6d),
            width,
            pixel_key: 0,
            index_reversed: 0,
            dimension: 0,
        }
    }

    /// The seeds of dimension `dim` (of the current pixel), and the shuffled index.
    #[inline]
    fn shuffled(&self, dim: u32) -> (u64, u32) {
        let key = mix64(self.pixel_key ^ (dim as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let index = sobol::owen_scramble_reversed(self.index_reversed, key as u32);
        (key, index)
    }
}

impl Sampler for PaddedSobol {
    #[inline]
    fn start_pixel_sample(&mut self, pixel: UVec2, index: u32) {
        let linear = pixel.y as u64 * self.width as u64 + pixel.x as u64;
        self.pixel_key = mix64(self.seed ^ linear.wrapping_mul(0xd134_2543_de82_ef95));
        self.index_reversed = index.reverse_bits();
        self.dimension = 0;
    }

    #[inline]
    fn start_dimension(&mut self, dim: u32) {
        self.dimension = dim;
    }

    #[inline]
    fn skip_1d(&mut self) {
        self.dimension = self.dimension.wrapping_add(1);
    }

    #[inline]
    fn skip_2d(&mut self) {
        self.dimension = self.dimension.wrapping_add(2);
    }

    #[inline]
    fn next_1d(&mut self) -> f32 {
        let dim = self.dimension;
        self.dimension = dim.wrapping_add(1);
        let (key, i) = self.shuffled(dim);
        // Dimension 0 bit-reversed is the index itself.
        sobol::to_unit_f32(sobol::owen_scramble_reversed(i, (key >> 32) as u32))
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let dim = self.dimension;
        self.dimension = dim.wrapping_add(2);
        let (key, i) = self.shuffled(dim);
        let y_seed = (key.wrapping_mul(0xbf58_476d_1ce4_e5b9) >> 32) as u32;
        let yr = sobol::MATRICES.sample_bits_reversed(i as u64, 1);
        let (x, y) = sobol::owen_scramble_reversed_pair(i, (key >> 32) as u32, yr, y_seed);
        Vec2::new(sobol::to_unit_f32(x), sobol::to_unit_f32(y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::qmc_tests::*;

    #[test]
    fn each_2d_draw_is_a_0_2_net_at_every_power_of_two_prefix() {
        // The whole pixel at 2^10 spp, and each of its power-of-two prefixes (a progressive
        // render's stages, or a time budget's unknown count): nested shuffling keeps them nets.
        for seed in [0u64, 7] {
            let mut s = PaddedSobol::new(seed, 640);
            for pixel in [UVec2::new(0, 0), UVec2::new(17, 300), UVec2::new(639, 479)] {
                for dim in [0u32, 3, 6, 9, 13, 1000] {
                    let p = points(&mut s, pixel, 1 << 10, dim);
                    for m in [0u32, 1, 2, 3, 5, 8, 10] {
                        let what = format!("seed {seed} {pixel} dim {dim}, first 2^{m}");
                        assert_02_net(&p[..1 << m], &what);
                    }
                }
            }
        }
    }

    #[test]
    fn each_1d_draw_is_stratified_at_power_of_two_spp() {
        let mut s = PaddedSobol::new(3, 64);
        for m in [1u32, 4, 7] {
            for dim in [2u32, 5, 12] {
                assert_1d_stratified(&mut s, UVec2::new(5, 9), 1 << m, dim);
            }
        }
    }

    #[test]
    fn dimensions_are_uniform_and_mutually_independent() {
        assert_uniform_and_independent(|_| PaddedSobol::new(5, 96));
    }

    #[test]
    fn dimensions_are_decorrelated_within_a_pixel() {
        assert_dimensions_decorrelated_within_a_pixel(&mut PaddedSobol::new(2, 16));
    }

    #[test]
    fn samples_are_a_pure_function_of_pixel_index_and_dimension() {
        assert_pure_function(|seed| PaddedSobol::new(seed, 32));
    }

    #[test]
    fn pixels_are_scrambled_apart() {
        // Neighbouring pixels (and the same pixel of two film widths' rows) draw other points.
        let mut s = PaddedSobol::new(1, 8);
        let mut seen = std::collections::HashSet::new();
        for y in 0..8 {
            for x in 0..8 {
                let p = points(&mut s, UVec2::new(x, y), 4, 6);
                assert!(seen.insert(format!("{p:?}")), "({x},{y})");
            }
        }
    }
}
