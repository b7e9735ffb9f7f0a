//! `zsobol`: Owen-scrambled Sobol' points in Morton order across pixels (pbrt-v4's
//! `ZSobolSampler`; Ahmed & Wonka, "Screen-Space Blue-Noise Diffusion of Monte Carlo Sampling
//! Error via Hierarchical Ordering of Pixels", SIGGRAPH Asia 2020).
//!
//! ```json
//! "sampler": { "type": "zsobol", "sample_count": 64, "seed": 0 }
//! ```
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `sample_count` | integer ≥ 1 | 4 | samples per pixel; a power of two stratifies best |
//! | `seed` | integer | 0 | picks the randomisation: different seeds are independent scrambles |
//!
//! **Every draw is a 2D (or 1D) Sobol' point of dimensions (0, 1) (or 0).** One camera sample
//! is one index `i` of the Sobol' sequence; the draw at sampler dimension `d` (see
//! [`super::dims`]) is point `π_d(i)` of dimensions (0, 1), with both coordinates
//! Owen-scrambled ([`sobol::nested_uniform_scramble`]) by seeds hashed from `(seed, d)`. The two
//! coordinates of a 2D draw are then a scrambled (0, 2)-sequence over the samples of a pixel:
//! at 2^m spp the pixel's points have one point in every elementary interval of area 2^−m, for
//! the film position, the light point, the BSDF direction of each vertex alike. Different
//! dimensions are decorrelated by their different scrambles and index permutations `π_d`
//! (padding, as pbrt), so no generator matrices beyond the first two are needed.
//!
//! **The index.** Sample `s` of pixel `p` is `(morton(p) << log2 spp) | s` — the pixels in
//! Z-order, each with its block of 2^⌈log2 spp⌉ consecutive indices — permuted by `π_d`, which
//! applies to each base-4 digit (pixel bits and sample bits alike) one of the 24 permutations of
//! {0, 1, 2, 3}, chosen by a hash of the more significant digits and of `(seed, d)` (with a
//! single bit as the lowest digit when log2 spp is odd; pbrt-v4 `ZSobolSampler::GetSampleIndex`).
//! Being nested, `π_d` maps each aligned block of 4^k indices onto an aligned block: a pixel's
//! samples are still one aligned block (so a net), and so are the samples of each aligned
//! 2^k × 2^k square of pixels — which spreads the error of neighbouring pixels like blue noise
//! at power-of-two spp, while the random digit choice hides the Z-order's structure.
//!
//! **Other sample counts** are unbiased but less well stratified (pbrt warns as well): the
//! pixel's `spp` samples are the first `spp` of its block of 2^⌈log2 spp⌉ (pbrt rounds down and
//! lets a pixel's last samples overlap the next pixel's block; rounding up keeps every pixel's
//! points distinct). A render with a time budget and no `--spp` has no known count: each pixel
//! then owns a block of 2^32 indices, stratified within the pixel, with no blue noise across.
//! (Sobol' coordinates have 32 bits, so past 2^32 indices in all dimension 0 repeats across
//! pixels, as in pbrt: harmless, since each pixel's permuted block lands elsewhere in it.)
//!
//! **Error estimates.** The samples of a pixel are not independent, so the
//! per-pixel sample variance (`--variance`, the block test of `crate::compare`) does not estimate
//! the variance of the mean; independent seeds do (`crate::validation::run_replicates`).

use super::{Sampler, mix64, sobol};
use glam::{UVec2, Vec2};

/// The 24 permutations of {0, 1, 2, 3}, each packed as four 2-bit images (digit k → bits 2k…2k+1),
/// enumerated by their Lehmer code.
const PERMUTATIONS: [u8; 24] = {
    let mut out = [0u8; 24];
    let mut p = 0;
    while p < 24 {
        let mut avail = [0u8, 1, 2, 3];
        let mut n = 4;
        let mut code = p;
        let mut packed = 0u8;
        let mut k = 0;
        while k < 4 {
            let f = [6, 2, 1, 1][k];
            let j = code / f;
            code %= f;
            packed |= avail[j] << (2 * k);
            // Remove avail[j].
            let mut t = j;
            while t + 1 < n {
                avail[t] = avail[t + 1];
                t += 1;
            }
            n -= 1;
            k += 1;
        }
        out[p] = packed;
        p += 1;
    }
    out
};

/// Owen-scrambled Sobol' points in randomised Morton order (see the module doc).
#[derive(Clone, Debug)]
pub struct ZSobol {
    /// The seed, hashed.
    seed: u64,
    /// ⌈log2 spp⌉: the sample bits of the index.
    log2_spp: u32,
    /// Base-4 digits of the index (the lowest one a single bit when `log2_spp` is odd).
    digits: u32,
    /// `(morton(pixel) << log2_spp) | sample` of the current camera sample.
    morton_index: u64,
    /// The sampler dimension of the next draw.
    dimension: u32,
    /// `π_d` of the pixel digits (those above the sample digits) depends on the pixel and `d`
    /// only, and the render loop draws all samples of a pixel in a row: a direct-mapped memo of
    /// it and of `d`'s key, per dimension and tagged with the pixel, saves most of the
    /// per-digit hashes and the key's.
    memo: Box<[Memo; MEMO]>,
}

/// One entry of [`ZSobol::memo`].
#[derive(Clone, Copy, Debug)]
struct Memo {
    /// The pixel's Morton code (`u64::MAX`: empty; codes have at most 32 bits).
    pixel: u64,
    dim: u32,
    key: u64,
    /// `π_d` of the pixel digits, in place.
    prefix: u64,
    /// The Morton index above the lowest sample digit (pixel and higher sample digits), and
    /// `π_d` of those higher sample digits: samples are drawn in order, so only the lowest
    /// digit changes from one sample to the next, three times in four.
    mid_tag: u64,
    mid: u64,
}

const EMPTY_MEMO: Memo = Memo {
    pixel: u64::MAX,
    dim: 0,
    key: 0,
    prefix: 0,
    mid_tag: u64::MAX,
    mid: 0,
};

/// Entries of [`ZSobol::memo`] (a power of two).
const MEMO: usize = 128;

impl ZSobol {
    /// For `spp` samples per pixel (`u32::MAX`: unknown, as with a time budget) on a film of
    /// `width × height` pixels (at most 65536 on a side).
    pub fn new(seed: u64, spp: u32, width: u32, height: u32) -> Self {
        let log2_spp = if spp > 1 << 31 {
            32
        } else {
            spp.max(1).next_power_of_two().trailing_zeros()
        };
        let log2_res = width
            .max(height)
            .max(1)
            .next_power_of_two()
            .trailing_zeros();
        assert!(
            log2_res <= 16,
            "zsobol: a film side is at most 65536 pixels"
        );
        Self {
            seed: mix64(seed ^ 0x2503_50b0_5a3c_9d1f),
            log2_spp,
            digits: log2_res + log2_spp.div_ceil(2),
            morton_index: 0,
            dimension: 0,
            memo: Box::new([EMPTY_MEMO; MEMO]),
        }
    }

    /// The key of sampler dimension `dim`: seeds its scrambles and its index permutation.
    #[inline]
    fn key(&self, dim: u32) -> u64 {
        mix64(self.seed ^ (dim as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15))
    }

    /// The key of dimension `dim` and `π_d` of the current Morton index (module doc), with the
    /// digits above the lowest taken from [`ZSobol::memo`] when they are unchanged.
    #[inline]
    fn sample_index(&mut self, dim: u32) -> (u64, u64) {
        // The sample digits are the lowest ⌈log2 spp / 2⌉ (the lowest a single bit when log2 spp
        // is odd); the pixel digits above them start at bit log2 spp.
        let sample_digits = self.log2_spp.div_ceil(2);
        let low_digits = sample_digits.min(1);
        let low_bits = if low_digits == 0 {
            0
        } else {
            2 - (self.log2_spp & 1)
        };
        let m = self.morton_index;
        let pixel = m.checked_shr(self.log2_spp).unwrap_or(0);
        let mid_tag = m >> low_bits;
        let slot = dim as usize & (MEMO - 1);
        let mut e = self.memo[slot];
        if e.pixel != pixel || e.dim != dim {
            let key = self.key(dim);
            e = Memo {
                pixel,
                dim,
                key,
                prefix: self.permute_digits(key as u32, sample_digits, self.digits),
                mid_tag: u64::MAX,
                mid: 0,
            };
        }
        if e.mid_tag != mid_tag {
            e.mid_tag = mid_tag;
            e.mid = self.permute_digits(e.key as u32, low_digits, sample_digits);
        }
        self.memo[slot] = e;
        let low = self.permute_digits(e.key as u32, 0, low_digits);
        (e.key, e.prefix | e.mid | low)
    }

    /// The digits `lo..hi` of the current Morton index, each permuted as `π` permutes it (by a
    /// hash of the more significant digits and of the dimension's `key`), in place.
    #[inline]
    fn permute_digits(&self, key: u32, lo: u32, hi: u32) -> u64 {
        let m = self.morton_index;
        let odd = self.log2_spp & 1;
        let mut index = 0u64;
        for i in lo.max(odd)..hi {
            let shift = 2 * i - odd;
            let digit = (m >> shift) & 3;
            let higher = m.checked_shr(shift + 2).unwrap_or(0);
            // One of the 24 permutations, uniformly (to within 24/2^32) by the high half.
            let h = hash32(fold(higher) ^ key) as u64;
            let p = PERMUTATIONS[((h * 24) >> 32) as usize];
            index |= (((p >> (2 * digit)) & 3) as u64) << shift;
        }
        if odd == 1 && lo == 0 {
            index |= (m & 1) ^ (hash32(fold(m >> 1) ^ key) >> 31) as u64;
        }
        index
    }
}

/// A 32-bit integer hash, Wellons's `lowbias32` (github.com/skeeto/hash-prospector: two
/// multiplies, bias 0.17): cheap enough for the per-digit choice of [`ZSobol::sample_index`],
/// which vectorises over the digits in 32-bit lanes.
#[inline]
fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// The higher digits of an index as 32 bits: themselves below 2^32 (every film up to 4096² at
/// 256 spp); folded above, where a rare collision only repeats a permutation choice.
#[inline]
fn fold(x: u64) -> u32 {
    (x ^ (x >> 32).wrapping_mul(0x9e37_79b9)) as u32
}

/// Morton code of a pixel: the bits of x and y interleaved, x in the even bits.
#[inline]
fn morton2(x: u32, y: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut v = v as u64 & 0xffff_ffff;
        v = (v | (v << 16)) & 0x0000_ffff_0000_ffff;
        v = (v | (v << 8)) & 0x00ff_00ff_00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        (v | (v << 1)) & 0x5555_5555_5555_5555
    }
    spread(x) | (spread(y) << 1)
}

impl Sampler for ZSobol {
    #[inline]
    fn start_pixel_sample(&mut self, pixel: UVec2, index: u32) {
        let morton = morton2(pixel.x, pixel.y);
        self.morton_index = (morton << self.log2_spp) | index as u64;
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
        let (key, i) = self.sample_index(dim);
        let xr = sobol::MATRICES.sample_bits_reversed(i, 0);
        sobol::to_unit_f32(sobol::owen_scramble_reversed(xr, key as u32))
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let dim = self.dimension;
        self.dimension = dim.wrapping_add(2);
        let (key, i) = self.sample_index(dim);
        let m = &sobol::MATRICES;
        let (x, y) = sobol::owen_scramble_reversed_pair(
            m.sample_bits_reversed(i, 0),
            key as u32,
            m.sample_bits_reversed(i, 1),
            (key >> 32) as u32,
        );
        Vec2::new(sobol::to_unit_f32(x), sobol::to_unit_f32(y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::qmc_tests::*;

    #[test]
    fn the_24_permutations_are_distinct_bijections() {
        let mut seen = std::collections::BTreeSet::new();
        for p in PERMUTATIONS {
            let img: Vec<u8> = (0..4).map(|d| (p >> (2 * d)) & 3).collect();
            let mut s = img.clone();
            s.sort();
            assert_eq!(s, [0, 1, 2, 3]);
            seen.insert(img);
        }
        assert_eq!(seen.len(), 24);
    }

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(morton2(0, 0), 0);
        assert_eq!(morton2(1, 0), 1);
        assert_eq!(morton2(0, 1), 2);
        assert_eq!(morton2(3, 3), 15);
        assert_eq!(morton2(0b101, 0b011), 0b01_10_11);
        assert_eq!(morton2(65535, 65535), u32::MAX as u64);
    }

    #[test]
    fn each_2d_draw_is_a_0_2_net_at_power_of_two_spp() {
        for m in [0u32, 1, 2, 3, 5, 8, 10] {
            let spp = 1 << m;
            for seed in [0u64, 7] {
                let mut s = ZSobol::new(seed, spp, 640, 480);
                for pixel in [UVec2::new(0, 0), UVec2::new(17, 300), UVec2::new(639, 479)] {
                    for dim in [0u32, 3, 6, 9, 13, 1000] {
                        let p = points(&mut s, pixel, spp, dim);
                        assert_02_net(&p, &format!("m {m} seed {seed} {pixel} dim {dim}"));
                    }
                }
            }
        }
    }

    #[test]
    fn each_1d_draw_is_stratified_at_power_of_two_spp() {
        for m in [1u32, 4, 7] {
            let mut s = ZSobol::new(3, 1 << m, 64, 64);
            for dim in [2u32, 5, 12] {
                assert_1d_stratified(&mut s, UVec2::new(5, 9), 1 << m, dim);
            }
        }
    }

    #[test]
    fn aligned_pixel_squares_are_stratified_together() {
        // The Morton order: at 1 spp the 16 pixels of an aligned 4×4 square share one aligned
        // block of 16 indices, so their 1D draws fall one in each sixteenth; at 4 spp the same
        // holds for the 16 samples of an aligned 2×2 square, and at 2 spp for the 32 of a 4×4.
        for (spp, side) in [(1u32, 4u32), (4, 2), (2, 4)] {
            let mut s = ZSobol::new(11, spp, 256, 256);
            for (x0, y0) in [(0, 0), (8, 4), (100, 200)] {
                let (x0, y0) = (x0 / side * side, y0 / side * side);
                for dim in [2u32, 7] {
                    let n = (side * side * spp) as usize;
                    let mut seen = vec![false; n];
                    for y in y0..y0 + side {
                        for x in x0..x0 + side {
                            for i in 0..spp {
                                s.start_pixel_sample(UVec2::new(x, y), i);
                                s.start_dimension(dim);
                                let j = (s.next_1d() * n as f32) as usize;
                                assert!(!seen[j], "spp {spp} ({x0},{y0}) dim {dim}: {j} twice");
                                seen[j] = true;
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn dimensions_are_uniform_and_mutually_independent() {
        assert_uniform_and_independent(|spp| ZSobol::new(5, spp, 96, 64));
    }

    #[test]
    fn dimensions_are_decorrelated_within_a_pixel() {
        assert_dimensions_decorrelated_within_a_pixel(&mut ZSobol::new(2, 16, 16, 16));
    }

    #[test]
    fn samples_are_a_pure_function_of_pixel_index_and_dimension() {
        assert_pure_function(|seed| ZSobol::new(seed, 64, 32, 32));
    }

    #[test]
    fn unknown_and_odd_counts_keep_pixels_apart() {
        // A pixel's samples never reach the next pixel's block: with 6 spp (rounded up to 8) and
        // with an unknown count (2^32 per pixel), every (pixel, sample) has its own index.
        for spp in [6u32, u32::MAX] {
            let mut s = ZSobol::new(1, spp, 8, 8);
            let mut seen = std::collections::HashSet::new();
            for y in 0..8 {
                for x in 0..8 {
                    for i in 0..6 {
                        s.start_pixel_sample(UVec2::new(x, y), i);
                        assert!(seen.insert(s.sample_index(4).1), "spp {spp}: ({x},{y}) {i}");
                    }
                }
            }
        }
        assert_eq!(ZSobol::new(0, u32::MAX, 8, 8).log2_spp, 32);
        assert_eq!(ZSobol::new(0, 1 << 31, 8, 8).log2_spp, 31);
        assert_eq!(ZSobol::new(0, 6, 8, 8).log2_spp, 3);
    }
}
