//! Sobol' points (Sobol' 1967) and their randomisation by nested uniform (Owen) scrambling.
//!
//! Dimension `d` of the Sobol' sequence is `x_d(i) = C_d ⊗ i`: the bits of the index `i` (least
//! significant first) times a binary generator matrix `C_d` over GF(2), read as a binary fraction
//! with the most significant bit first. Column k of `C_d` is the direction number
//! `v_k = m_k / 2^k`, with odd `m_k < 2^k` from the recurrence of the primitive polynomial
//! `x^s + a_1 x^{s−1} + … + a_{s−1} x + 1` of that dimension (Bratley & Fox 1988, eq. 2):
//!
//! `m_k = 2 a_1 m_{k−1} ⊕ 2² a_2 m_{k−2} ⊕ … ⊕ 2^{s−1} a_{s−1} m_{k−s+1} ⊕ 2^s m_{k−s} ⊕ m_{k−s}`
//!
//! started from the initial `m_1 … m_s`. Dimension 0 is the van der Corput sequence (`C = I`);
//! dimensions 1…[`DIMENSIONS`]−1 take their polynomials and initial values from Joe & Kuo's
//! `new-joe-kuo-6.21201` table (S. Joe and F. Y. Kuo, "Constructing Sobol sequences with better
//! two-dimensional projections", SIAM J. Sci. Comput. 30, 2008), its rows d = 2…[`DIMENSIONS`].
//! The points are generated in the natural index order (not Gray-code order), so that any
//! aligned block of 2^m consecutive indices is a (t, m, s)-net; dimensions (0, 1) are a
//! (0, 2)-sequence: every aligned block of 2^m points has exactly one point in each elementary
//! interval of area 2^−m.
//!
//! Randomisation: [`nested_uniform_scramble`] is Owen's (1995) nested uniform scrambling
//! approximated by a hash — Laine & Karras's (2011) observation that `x ⊕= x · even` and
//! `x += c` on the bit-reversed value flip each bit by a function of the more significant bits
//! only, with the constants of Burley ("Practical Hash-based Owen Scrambling", JCGT 9(4), 2020,
//! §3). Every such map is a nested permutation, so scrambled nets stay nets, and with a random
//! seed every point is uniform on [0, 1).

/// Dimensions with a generator matrix.
pub const DIMENSIONS: usize = 20;

/// Bits of the index: enough for a Morton-ordered pixel index with 2^32 samples per pixel
/// ([`super::ZSobol`]).
const INDEX_BITS: usize = 64;

/// Joe & Kuo's `new-joe-kuo-6.21201`, rows d = 2…20: (s, a, m_1…m_s) — the degree of the
/// primitive polynomial, its inner coefficients a_1…a_{s−1} as the bits of `a` (a_1 the most
/// significant), and the initial direction integers.
const JOE_KUO: [(u32, u32, &[u64]); DIMENSIONS - 1] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
];

/// The generator matrices: column k of dimension d is the direction number `v_{k+1}` as a 32-bit
/// binary fraction (its bits beyond 2^−32 dropped).
pub struct Matrices {
    columns: [[u32; INDEX_BITS]; DIMENSIONS],
}

/// The table, computed at compile time.
pub static MATRICES: Matrices = Matrices::new();

/// Dimension 1 (every 2D draw's second coordinate) by bytes of the index: `DIM1_BYTES[b][v]` is
/// the XOR of the columns 8b…8b+7 selected by the bits of v, so `C_1 ⊗ i` is 8 look-ups.
static DIM1_BYTES: [[u32; 256]; 8] = {
    let c = &MATRICES.columns[1];
    let mut t = [[0u32; 256]; 8];
    let mut b = 0;
    while b < 8 {
        let mut v = 1;
        while v < 256 {
            // v with its lowest set bit cleared, plus that bit's column.
            let low = (v as u32).trailing_zeros() as usize;
            t[b][v] = t[b][v & (v - 1)] ^ c[8 * b + low];
            v += 1;
        }
        b += 1;
    }
    t
};

/// [`DIM1_BYTES`] with every entry bit-reversed: since reversal commutes with ⊕, `C_1 ⊗ i`
/// reversed is the ⊕ of these, which is what [`owen_scramble_reversed`] takes.
static DIM1_BYTES_REVERSED: [[u32; 256]; 8] = {
    let mut t = DIM1_BYTES;
    let mut b = 0;
    while b < 8 {
        let mut v = 0;
        while v < 256 {
            t[b][v] = t[b][v].reverse_bits();
            v += 1;
        }
        b += 1;
    }
    t
};

/// `⊕_b tables[b][byte b of index]`: a matrix product by byte tables. The high bytes of a zsobol
/// index are zero unless the film and spp are huge, so they are skipped then.
#[inline]
fn xor_of_bytes(index: u64, tables: &[[u32; 256]; 8]) -> u32 {
    let b = index.to_le_bytes();
    let used = if index >> 32 == 0 { 4 } else { 8 };
    let mut v = 0;
    for (k, t) in tables[..used].iter().enumerate() {
        v ^= t[b[k] as usize];
    }
    v
}

impl Matrices {
    const fn new() -> Self {
        let mut columns = [[0u32; INDEX_BITS]; DIMENSIONS];
        // Dimension 0: v_k = 2^−k, the identity matrix (van der Corput).
        let mut k = 0;
        while k < 32 {
            columns[0][k] = 1 << (31 - k);
            k += 1;
        }
        let mut d = 0;
        while d < DIMENSIONS - 1 {
            let (s, a, init) = JOE_KUO[d];
            let s = s as usize;
            // m_k for k = 1…INDEX_BITS (at k − 1), integers < 2^k: a u128 holds k ≤ 64.
            let mut m = [0u128; INDEX_BITS];
            let mut k = 0;
            while k < INDEX_BITS {
                m[k] = if k < s {
                    init[k] as u128
                } else {
                    let mut v = m[k - s] ^ (m[k - s] << s);
                    let mut j = 1;
                    while j < s {
                        if (a >> (s - 1 - j)) & 1 == 1 {
                            v ^= m[k - j] << j;
                        }
                        j += 1;
                    }
                    v
                };
                // v_{k+1} = m_{k+1} / 2^{k+1}: its first 32 fraction bits.
                let bits = k + 1;
                columns[d + 1][k] = if bits <= 32 {
                    (m[k] << (32 - bits)) as u32
                } else {
                    (m[k] >> (bits - 32)) as u32
                };
                k += 1;
            }
            d += 1;
        }
        Self { columns }
    }

    /// [`Matrices::sample_bits`] bit-reversed (what scrambling works on): for dimension 0 that is
    /// the index itself, for dimension 1 byte tables of reversed columns; one reversal fewer
    /// each way than reversing `sample_bits`.
    #[inline]
    pub fn sample_bits_reversed(&self, index: u64, dim: usize) -> u32 {
        match dim {
            0 => index as u32,
            1 => xor_of_bytes(index, &DIM1_BYTES_REVERSED),
            _ => self.sample_bits(index, dim).reverse_bits(),
        }
    }

    /// Dimension `dim` of point `index` as a 32-bit binary fraction: `C_dim ⊗ index`.
    #[inline]
    pub fn sample_bits(&self, index: u64, dim: usize) -> u32 {
        if dim == 0 {
            // The radical inverse: the identity matrix, whose columns past 32 are 0.
            return (index as u32).reverse_bits();
        }
        if dim == 1 {
            return xor_of_bytes(index, &DIM1_BYTES);
        }
        let c = &self.columns[dim];
        let (mut v, mut i) = (0u32, index);
        // Over the set bits only, lowest first.
        while i != 0 {
            v ^= c[i.trailing_zeros() as usize];
            i &= i - 1;
        }
        v
    }
}

/// Owen scrambling by hash (Burley 2020, §3, after Laine & Karras 2011): reverse the bits, so
/// that the most significant digit is the least significant, apply maps whose change of each bit
/// depends on lower bits only (`x += seed`; `x ⊕= x · c` with even c), and reverse back. Each
/// bit of the result is the input bit flipped by a function of the seed and the more significant
/// input bits: a nested uniform scramble.
#[inline]
pub fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    owen_scramble_reversed(x.reverse_bits(), seed)
}

/// [`nested_uniform_scramble`] of the value whose bit reversal is `xr` (as
/// [`Matrices::sample_bits_reversed`] gives it), so the first reversal is skipped.
#[inline]
pub fn owen_scramble_reversed(xr: u32, seed: u32) -> u32 {
    owen_hash(xr, seed).reverse_bits()
}

/// [`owen_scramble_reversed`] of two values at once: one 64-bit reversal instead of two 32-bit
/// ones (x86 has no bit-reversal instruction; each costs ~15 shifts and masks).
#[inline]
pub fn owen_scramble_reversed_pair(xr: u32, x_seed: u32, yr: u32, y_seed: u32) -> (u32, u32) {
    // Reversing 64 bits reverses each half and swaps them.
    let v = ((owen_hash(yr, y_seed) as u64) << 32) | owen_hash(xr, x_seed) as u64;
    let r = v.reverse_bits();
    ((r >> 32) as u32, r as u32)
}

/// The bit-reversed domain's part of the scramble (Burley 2020, listing 2, after Laine & Karras
/// 2011): each bit flipped by a function of the seed and the bits below it.
#[inline]
fn owen_hash(xr: u32, seed: u32) -> u32 {
    let mut x = xr.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^ x.wrapping_mul(0x8d22_f6e6)
}

/// A 32-bit binary fraction as an `f32` in [0, 1): its 24 leading bits, exactly (never 1.0).
#[inline]
pub fn to_unit_f32(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(index: u64, dim: usize) -> f64 {
        MATRICES.sample_bits(index, dim) as f64 / 4_294_967_296.0
    }

    #[test]
    fn reversed_sample_bits_and_scramble_match_the_plain_ones() {
        for n in 0..20_000u64 {
            let h = crate::sampling::mix64(n);
            // Small indices, and indices using all 64 bits.
            let index = if n % 2 == 0 { n } else { h };
            let seed = (h >> 17) as u32;
            for dim in [0, 1, 2, 7] {
                let x = MATRICES.sample_bits(index, dim);
                assert_eq!(MATRICES.sample_bits_reversed(index, dim), x.reverse_bits());
                assert_eq!(
                    owen_scramble_reversed(x.reverse_bits(), seed),
                    nested_uniform_scramble(x, seed)
                );
                let (y, y_seed) = (h as u32, seed ^ 0x5bd1_e995);
                assert_eq!(
                    owen_scramble_reversed_pair(x.reverse_bits(), seed, y, y_seed),
                    (
                        owen_scramble_reversed(x.reverse_bits(), seed),
                        owen_scramble_reversed(y, y_seed)
                    )
                );
            }
        }
    }

    #[test]
    fn dimension_0_is_van_der_corput() {
        // The radical inverse in base 2: i = 1, 2, 3, 4, 5, 6 → 1/2, 1/4, 3/4, 1/8, 5/8, 3/8.
        let expect = [0.0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875];
        for (i, e) in expect.iter().enumerate() {
            assert_eq!(point(i as u64, 0), *e, "index {i}");
        }
        let i = 0b1011_0001u64;
        assert_eq!(point(i, 0), 0b1000_1101 as f64 / 256.0);
    }

    #[test]
    fn dimensions_1_and_2_are_the_standard_sobol_dimensions() {
        // Dimension 1 (polynomial x + 1, m = 1, 3, 5, 15, …) and dimension 2 (x² + x + 1,
        // m = 1, 3, 3, …) in natural order. The first 8 points of dimensions 0–1 are those of
        // SciPy's unscrambled `Sobol(d=2).random_base2(m=3)` (which is in Gray-code order, a
        // permutation within each block of 2^m): (0,0) (.5,.5) (.75,.25) (.25,.75) (.375,.375)
        // (.875,.875) (.625,.125) (.125,.625).
        let d1 = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        let d2 = [0.0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125];
        for i in 0..8 {
            assert_eq!(point(i as u64, 1), d1[i], "dim 1, index {i}");
            assert_eq!(point(i as u64, 2), d2[i], "dim 2, index {i}");
        }
        let m = &MATRICES;
        // m_k of dimension 1: m_k = m_{k−1} ⊕ 2 m_{k−1}, so v_4 = 15/16, v_5 = 17/32.
        assert_eq!(m.columns[1][3], 15 << 28);
        assert_eq!(m.columns[1][4], 17 << 27);
        // Direction numbers are odd integers over 2^k: the bit at 2^−k is always set.
        for d in 0..DIMENSIONS {
            for k in 0..32 {
                assert_eq!((m.columns[d][k] >> (31 - k)) & 1, 1, "dim {d}, column {k}");
                let below = (m.columns[d][k] as u64) << (k + 1) & 0xffff_ffff;
                assert_eq!(below, 0, "dim {d}, column {k}: bits below 2^−(k+1)");
            }
        }
    }

    #[test]
    fn the_fast_paths_of_dimensions_0_and_1_are_the_matrix_product() {
        let mut rng = crate::sampling::Rng::from_u64(8);
        for n in 0..10_000u64 {
            // Indices of every size up to 64 bits.
            let r = ((rng.next_1d() as f64 * 2f64.powi(24)) as u64) << 40
                | ((rng.next_1d() as f64 * 2f64.powi(24)) as u64) << 16
                | n;
            let index = r >> (n % 64);
            for dim in [0, 1] {
                let c = &MATRICES.columns[dim];
                let mut v = 0u32;
                for (k, col) in c.iter().enumerate() {
                    if (index >> k) & 1 == 1 {
                        v ^= col;
                    }
                }
                assert_eq!(
                    MATRICES.sample_bits(index, dim),
                    v,
                    "dim {dim}, index {index:#x}"
                );
            }
        }
    }

    /// Each dimension alone is a (0, 1)-sequence: every aligned block of 2^m points has one point
    /// in each interval [j/2^m, (j+1)/2^m) — a property of every nonsingular upper-triangular
    /// generator matrix, so it checks the whole table.
    #[test]
    fn every_dimension_is_a_0_1_sequence() {
        for d in 0..DIMENSIONS {
            for m in [1u32, 4, 8] {
                for block in [0u64, 3, 1 << 20] {
                    let mut seen = vec![false; 1 << m];
                    for i in 0..1u64 << m {
                        let x = MATRICES.sample_bits((block << m) + i, d);
                        let j = (x >> (32 - m)) as usize;
                        assert!(!seen[j], "dim {d}, m {m}, block {block}: stratum {j} twice");
                        seen[j] = true;
                    }
                }
            }
        }
    }

    #[test]
    fn the_scramble_is_nested() {
        // Two inputs that agree on their k leading bits still agree on them after the scramble,
        // and the scramble is a bijection of the values with the same leading bits.
        let mut rng = crate::sampling::Rng::from_u64(3);
        for _ in 0..2000 {
            let seed = (rng.next_1d() * 16_777_216.0) as u32 ^ 0x9e37_79b9;
            let x = (rng.next_1d() * 16_777_216.0) as u32 * 256;
            let k = (rng.next_1d() * 31.0) as u32 + 1;
            let y = (x & (u32::MAX << (32 - k))) | ((rng.next_1d() * 16_777_216.0) as u32 >> k);
            let (sx, sy) = (
                nested_uniform_scramble(x, seed),
                nested_uniform_scramble(y, seed),
            );
            assert_eq!(sx >> (32 - k), sy >> (32 - k), "k = {k}");
        }
        let seed = 0x1234_5678;
        let mut seen = vec![false; 1 << 12];
        for x in 0..1u32 << 12 {
            let s = nested_uniform_scramble(x << 20, seed) >> 20;
            assert!(!seen[s as usize]);
            seen[s as usize] = true;
        }
    }
}
