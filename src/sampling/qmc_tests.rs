//! Checks shared by the samplers that stratify ([`super::ZSobol`], [`super::PaddedSobol`]): nets
//! per pixel, uniform and mutually independent dimensions, dimensions decorrelated within a
//! pixel, and samples that are a pure function of (seed, pixel, index, dimension).

use super::{Sampler, stats};
use glam::{UVec2, Vec2};

/// The 2D draws of samples `0..n` of `pixel` at dimension `dim`.
pub fn points<S: Sampler>(s: &mut S, pixel: UVec2, n: u32, dim: u32) -> Vec<Vec2> {
    (0..n)
        .map(|i| {
            s.start_pixel_sample(pixel, i);
            s.start_dimension(dim);
            s.next_2d()
        })
        .collect()
}

/// One point in each elementary interval [a/2^i, (a+1)/2^i) × [b/2^j, (b+1)/2^j), i + j = m.
pub fn assert_02_net(p: &[Vec2], what: &str) {
    let m = p.len().trailing_zeros();
    assert_eq!(p.len(), 1 << m);
    for i in 0..=m {
        let j = m - i;
        let mut seen = vec![false; 1 << m];
        for q in p {
            let a = (q.x * (1u32 << i) as f32) as usize;
            let b = (q.y * (1u32 << j) as f32) as usize;
            let cell = (a << j) | b;
            assert!(
                !seen[cell],
                "{what}: two points in interval {i}×{j} cell ({a}, {b})"
            );
            seen[cell] = true;
        }
    }
}

/// Samples `0..n` of `pixel` drawn at dimension `dim` in 1D: one in each of `n` strata.
pub fn assert_1d_stratified<S: Sampler>(s: &mut S, pixel: UVec2, n: u32, dim: u32) {
    let mut seen = vec![false; n as usize];
    for i in 0..n {
        s.start_pixel_sample(pixel, i);
        s.start_dimension(dim);
        let j = (s.next_1d() * n as f32) as usize;
        assert!(!seen[j], "{n} samples, dim {dim}: stratum {j} twice");
        seen[j] = true;
    }
}

/// χ² of counts against equal expected counts, and its p-value.
pub fn chi2_uniform(counts: &[u32]) -> f64 {
    let n: u32 = counts.iter().sum();
    let e = n as f64 / counts.len() as f64;
    let x: f64 = counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
    stats::chi2_sf(x, (counts.len() - 1) as f64)
}

/// The first 24 numbers of every sample of a `w × h` film at `spp`, drawn as the integrator
/// draws them (1D and 2D mixed, in order).
fn draw_all<S: Sampler>(s: &mut S, (w, h): (u32, u32), spp: u32) -> Vec<Vec<f32>> {
    let layout = [2u32, 1, 2, 2, 1, 2, 1, 2, 1, 2, 1, 1, 2, 2, 1];
    let mut values = Vec::new();
    for y in 0..h {
        for x in 0..w {
            for i in 0..spp {
                s.start_pixel_sample(UVec2::new(x, y), i);
                let mut v = Vec::new();
                for &k in &layout {
                    if k == 1 {
                        v.push(s.next_1d());
                    } else {
                        let p = s.next_2d();
                        v.extend([p.x, p.y]);
                    }
                }
                values.push(v);
            }
        }
    }
    values
}

/// Every dimension's marginal is uniform, and pairs of different dimensions are independent
/// (a 2D histogram of dimension d against d′ over the samples of a 96 × 64 film), at spp that
/// are and are not powers of two. The same test rejects a pair of equal dimensions.
pub fn assert_uniform_and_independent<S: Sampler>(make: impl Fn(u32) -> S) {
    const BINS: usize = 16;
    for spp in [16u32, 6] {
        let values = draw_all(&mut make(spp), (96, 64), spp);
        let dims = values[0].len();
        for d in 0..dims {
            let mut counts = vec![0u32; 64];
            for v in &values {
                counts[(v[d] * 64.0) as usize] += 1;
            }
            let p = chi2_uniform(&counts);
            assert!(p > 1e-4, "spp {spp} dim {d}: marginal p = {p}");
        }
        let joint = |a: usize, b: usize| {
            let mut counts = vec![0u32; BINS * BINS];
            for v in &values {
                let (i, j) = ((v[a] * BINS as f32) as usize, (v[b] * BINS as f32) as usize);
                counts[i * BINS + j] += 1;
            }
            chi2_uniform(&counts)
        };
        for a in 0..dims {
            for b in a + 1..dims {
                let p = joint(a, b);
                assert!(p > 1e-6, "spp {spp} dims {a}, {b}: joint p = {p}");
            }
        }
        // Power: a dimension against itself is as dependent as can be.
        assert!(joint(3, 3) < 1e-6);
    }
}

/// Different dimensions within one pixel are not tied to each other. Across pixels (the test
/// above) a scramble per pixel hides any tie; within a pixel, padded Sobol' draws are the same
/// few points in every dimension, and only the index permutation of each dimension keeps, say,
/// the light point of one vertex from following the BSDF direction of the last. At 16 spp the
/// first coordinates of two dimensions are each stratified in quarters; in the 4 × 4 grid of
/// those quarters, a pixel's 16 pairs have Σ (count − 1)² = 9.6 on average if the two
/// stratifications are paired at random (hypergeometric cells: 16 · 4 · ¼ · ¾ · 12/15), 12 if
/// each aligned group of 4 samples is paired by its own random permutation (binomial cells:
/// 16 · 4 · ¼ · ¾; a nested index permutation does that), and 48 if one dimension's quarter fixes
/// the other's (the same points in the same order). The mean over 256 pixels, for a few pairs of
/// dimensions, must be near the first two.
pub fn assert_dimensions_decorrelated_within_a_pixel<S: Sampler>(s: &mut S) {
    for (d0, d1) in [(0u32, 2u32), (2, 4), (6, 9), (9, 13), (6, 41)] {
        let mut total = 0.0;
        for p in 0..256 {
            let pixel = UVec2::new(p % 16, p / 16);
            let mut cells = [0i32; 16];
            for i in 0..16 {
                s.start_pixel_sample(pixel, i);
                s.start_dimension(d0);
                let a = (s.next_2d().x * 4.0) as usize;
                s.start_dimension(d1);
                let b = (s.next_2d().x * 4.0) as usize;
                cells[a * 4 + b] += 1;
            }
            total += cells
                .iter()
                .map(|&c| ((c - 1) * (c - 1)) as f64)
                .sum::<f64>();
        }
        let mean = total / 256.0;
        println!("dims {d0}, {d1}: Σ (count − 1)² = {mean:.2} per pixel");
        // Its standard error at random pairing is about 0.3.
        assert!(
            mean < 16.0,
            "dims {d0}, {d1}: Σ (count − 1)² = {mean:.2} per pixel, random pairing gives 9.6–12"
        );
    }
}

/// A draw depends on (seed, pixel, index, dimension) only: not on the order the samples are
/// drawn in or on what was drawn before; and another seed is another scramble.
pub fn assert_pure_function<S: Sampler>(make: impl Fn(u64) -> S) {
    let (mut a, mut b) = (make(9), make(9));
    let draw = |s: &mut S, x: u32, i: u32| {
        s.start_pixel_sample(UVec2::new(x, 3), i);
        s.start_dimension(40);
        (s.next_1d(), s.next_2d())
    };
    let forward: Vec<_> = (0..64).map(|i| draw(&mut a, 7, i)).collect();
    // Interleaved with other pixels, in reverse: the same numbers.
    for i in (0..64).rev() {
        draw(&mut b, 2, i);
        assert_eq!(draw(&mut b, 7, i), forward[i as usize]);
    }
    assert_ne!(draw(&mut make(10), 7, 0), forward[0]);
}
