//! Jakob & Hanika 2019 RGB → spectrum upsampling: sigmoid polynomials and their coefficient table.
//!
//! A colour is represented by three coefficients `c` of a quadratic in λ (nm) pushed through a
//! sigmoid ([`eval_sigmoid`]). The coefficients for every sRGB colour are precomputed on a 3 × 64³
//! grid by our own optimiser (the `rgb2spec_opt` binary, `src/bin/rgb2spec_opt/`) under the
//! same conditions as Mitsuba's `rgb2spec_opt`, and looked up exactly as Mitsuba's
//! `rgb2spec_fetch` does (docs/conventions.md §3.7), so that reflectances and RGB emitters match Mitsuba's.
//!
//! Table file (`data/srgb.rgb2spec`, little-endian), Mitsuba's `srgb.coeff` layout without its
//! trailing forward-model block (either is accepted on reading):
//!
//! | field | type | meaning |
//! |---|---|---|
//! | magic | 4 bytes | `"SPEC"` |
//! | res | u32 | grid resolution (64) |
//! | scale | f32 × res | brightness axis, `smoothstep(smoothstep(k/(res−1)))` |
//! | data | f32 × 3·res³·3 | coefficients at `((((i·res + zi)·res + yi)·res + xi)·3 + c)` |
//!
//! `i` is the index of the largest RGB component, `zi` indexes its value on `scale`, `xi`/`yi` the
//! next two components (cyclically) divided by it, on a uniform grid over [0, 1].

use std::borrow::Cow;
use std::sync::OnceLock;

use super::Spectrum;

/// `S(λ) = max(0, 0.5 + v / (2 √(1 + v²)))` with `v = c0 λ² + c1 λ + c2`, λ in nm (docs/conventions.md §3.5).
#[inline]
pub fn eval_sigmoid(c: [f32; 3], lambda: f32) -> f32 {
    // Plain multiply-adds: `mul_add` is a libm call on baseline x86-64, and the fused rounding
    // would change the value by far less than the table's own error.
    let v = (c[0] * lambda + c[1]) * lambda + c[2];
    if v.is_infinite() {
        return if v > 0.0 { 1.0 } else { 0.0 };
    }
    (0.5 + v / (2.0 * (1.0 + v * v).sqrt())).max(0.0)
}

/// [`eval_sigmoid`] at four wavelengths at once (same operations, lane by lane).
#[inline]
pub fn eval_sigmoid4(c: [f32; 3], lambda: glam::Vec4) -> glam::Vec4 {
    use glam::Vec4;
    let v = (Vec4::splat(c[0]) * lambda + Vec4::splat(c[1])) * lambda + Vec4::splat(c[2]);
    if !v.is_finite() {
        return Vec4::from_array(lambda.to_array().map(|l| eval_sigmoid(c, l)));
    }
    (Vec4::splat(0.5) + v / (2.0 * (Vec4::ONE + v * v).map(f32::sqrt))).max(Vec4::ZERO)
}

/// Little-endian f32s.
fn decode_f32(bytes: &[u8]) -> Vec<f32> {
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

/// Magic bytes at the start of a coefficient table.
pub const MAGIC: &[u8; 4] = b"SPEC";

/// Why a coefficient table could not be read.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum Rgb2SpecError {
    #[error("not an rgb2spec table (magic bytes are not \"SPEC\")")]
    BadMagic,
    #[error("rgb2spec table is truncated: {0} bytes, expected at least {1}")]
    Truncated(usize, usize),
    #[error("rgb2spec table has an invalid resolution {0}")]
    BadResolution(u32),
}

/// A Jakob–Hanika coefficient table: `3 · res³` entries of 3 sigmoid-polynomial coefficients
/// (λ in nm), over the brightness axis `scale` and two uniform chromaticity axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgb2Spec {
    res: usize,
    scale: Vec<f32>,
    /// Borrowed from the binary for the embedded table ([`Rgb2Spec::from_static`]): 9.4 MB
    /// neither decoded nor copied, its pages read only where lookups land.
    data: Cow<'static, [f32]>,
}

impl Rgb2Spec {
    /// A table from its parts; `scale.len() == res` and `data.len() == 9 res³`.
    pub fn new(res: usize, scale: Vec<f32>, data: Vec<f32>) -> Self {
        assert!(res >= 2, "rgb2spec resolution must be at least 2");
        assert_eq!(scale.len(), res);
        assert_eq!(data.len(), 9 * res * res * res);
        Self {
            res,
            scale,
            data: Cow::Owned(data),
        }
    }

    /// Parse a table file (with or without Mitsuba's trailing forward-model block, which is ignored).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, Rgb2SpecError> {
        let (res, n_scale, n_data) = Self::header(bytes)?;
        let from = 8 + 4 * n_scale;
        Ok(Self {
            res,
            scale: decode_f32(&bytes[8..from]),
            data: Cow::Owned(decode_f32(&bytes[from..from + 4 * n_data])),
        })
    }

    /// [`Rgb2Spec::from_bytes`] of bytes that live for the whole run (a table embedded in the
    /// binary): the coefficients are used in place when the host is little-endian and they are
    /// 4-byte aligned, and decoded into a copy otherwise. The same values either way.
    pub fn from_static(bytes: &'static [u8]) -> Result<Self, Rgb2SpecError> {
        let (res, n_scale, n_data) = Self::header(bytes)?;
        let from = 8 + 4 * n_scale;
        let raw = &bytes[from..from + 4 * n_data];
        if !cfg!(target_endian = "little") || raw.as_ptr().align_offset(4) != 0 {
            return Self::from_bytes(bytes);
        }
        // SAFETY: `raw` is 4 · n_data initialised bytes, 4-byte aligned (checked), borrowed for
        // 'static; every bit pattern is a valid f32, and on a little-endian host the file's
        // little-endian floats are the host's.
        let data = unsafe { std::slice::from_raw_parts(raw.as_ptr().cast::<f32>(), n_data) };
        Ok(Self {
            res,
            scale: decode_f32(&bytes[8..from]),
            data: Cow::Borrowed(data),
        })
    }

    /// `(res, scale entries, coefficients)` of a table file, checked against its length.
    fn header(bytes: &[u8]) -> Result<(usize, usize, usize), Rgb2SpecError> {
        if bytes.len() < 8 {
            return Err(Rgb2SpecError::Truncated(bytes.len(), 8));
        }
        if &bytes[..4] != MAGIC {
            return Err(Rgb2SpecError::BadMagic);
        }
        let res32 = u32::from_le_bytes(bytes[4..8].try_into().unwrap());
        if !(2..=1024).contains(&res32) {
            return Err(Rgb2SpecError::BadResolution(res32));
        }
        let res = res32 as usize;
        let n_scale = res;
        let n_data = 9 * res * res * res;
        let need = 8 + 4 * (n_scale + n_data);
        if bytes.len() < need {
            return Err(Rgb2SpecError::Truncated(bytes.len(), need));
        }
        Ok((res, n_scale, n_data))
    }

    /// Serialise in the layout described in the module docs (no forward-model block).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(8 + 4 * (self.scale.len() + self.data.len()));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(self.res as u32).to_le_bytes());
        for v in self.scale.iter().chain(self.data.iter()) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    pub fn res(&self) -> usize {
        self.res
    }

    /// The brightness axis (`res` values from 0 to 1).
    pub fn scale(&self) -> &[f32] {
        &self.scale
    }

    /// All coefficients, indexed as in the module docs.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// The stored coefficients of grid node (block `i`, `zi`, `yi`, `xi`).
    pub fn entry(&self, i: usize, zi: usize, yi: usize, xi: usize) -> [f32; 3] {
        let o = 3 * (((i * self.res + zi) * self.res + yi) * self.res + xi);
        [self.data[o], self.data[o + 1], self.data[o + 2]]
    }

    /// Largest `k ≤ res − 2` with `scale[k] ≤ z` (0 if none), by bisection like `rgb2spec_find_interval`.
    fn find_interval(&self, z: f32) -> usize {
        let last = self.res - 2;
        // `scale[1..=last]` is increasing: count the nodes in it that are ≤ z.
        self.scale[1..=last].partition_point(|&s| s <= z)
    }

    /// Sigmoid coefficients (λ in nm) for an RGB reflectance, exactly as Mitsuba's lookup
    /// (docs/conventions.md §3.7): components are clamped to [0, 1]; greys use the analytic solution;
    /// otherwise trilinear interpolation in the block of the largest component.
    pub fn fetch(&self, rgb: [f32; 3]) -> [f32; 3] {
        // `min` then `max`, like the C macros: NaN becomes 1 (`clamp` would keep the NaN).
        #[allow(clippy::manual_clamp)]
        let rgb = rgb.map(|v| v.min(1.0).max(0.0));

        // Grey: S ≡ v is the sigmoid of the constant (v − ½)/√(v(1 − v)); ±8192 evaluate to
        // exactly 0 and 1 in single precision (infinity would give NaN in the polynomial).
        if rgb[0] == rgb[1] && rgb[1] == rgb[2] {
            let v = rgb[0];
            let c = if v <= 0.0 {
                -8192.0
            } else if v >= 1.0 {
                8192.0
            } else {
                (v - 0.5) / (v * (1.0 - v)).sqrt()
            };
            return [0.0, 0.0, c];
        }

        // Block of the largest component; `>=` so that ties go to the later index.
        let mut i = 0;
        for j in 1..3 {
            if rgb[j] >= rgb[i] {
                i = j;
            }
        }
        let z = rgb[i];
        if z <= 0.0 {
            return [self.data[0], self.data[1], self.data[2]];
        }

        let res = self.res;
        let s = (res - 1) as f32 / z;
        let x = rgb[(i + 1) % 3] * s;
        let y = rgb[(i + 2) % 3] * s;
        let xi = (x as usize).min(res - 2);
        let yi = (y as usize).min(res - 2);
        let zi = self.find_interval(z);

        let x1 = x - xi as f32;
        let x0 = 1.0 - x1;
        let y1 = y - yi as f32;
        let y0 = 1.0 - y1;
        let z1 = (z - self.scale[zi]) / (self.scale[zi + 1] - self.scale[zi]);
        let z0 = 1.0 - z1;

        let (dx, dy, dz) = (3, 3 * res, 3 * res * res);
        let base = 3 * (((i * res + zi) * res + yi) * res + xi);
        let d = &self.data;
        let mut out = [0.0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let b = base + c;
            // Same association as rgb2spec_fetch, so the result is bit-identical to Mitsuba's.
            *o = ((d[b] * x0 + d[b + dx] * x1) * y0 + (d[b + dy] * x0 + d[b + dy + dx] * x1) * y1)
                * z0
                + ((d[b + dz] * x0 + d[b + dz + dx] * x1) * y0
                    + (d[b + dz + dy] * x0 + d[b + dz + dy + dx] * x1) * y1)
                    * z1;
        }
        out
    }
}

/// The sRGB table (CIE 1931 2°, D65, 64³) generated by `cargo run --release --bin rgb2spec_opt`
/// and embedded in the binary: its header and scale read on first use, its coefficients used
/// in place (never decoded into a copy on a little-endian host).
pub fn srgb() -> &'static Rgb2Spec {
    /// 4-byte alignment for the embedded file, so that its floats can be used in place.
    #[repr(C, align(4))]
    struct Aligned<B: ?Sized>(B);
    static TABLE: OnceLock<Rgb2Spec> = OnceLock::new();
    static BYTES: &Aligned<[u8]> = &Aligned(*include_bytes!("../../data/srgb.rgb2spec"));
    TABLE.get_or_init(|| {
        Rgb2Spec::from_static(&BYTES.0).expect("embedded data/srgb.rgb2spec is corrupt")
    })
}

/// Constructors from RGB triples, by role (docs/conventions.md §3.1).
impl Spectrum {
    /// A bounded reflectance-like colour (Mitsuba `srgb`): components outside [0, 1] are clamped
    /// by the lookup, so the scene parser should reject them first (Mitsuba throws).
    pub fn from_rgb_reflectance(rgb: [f32; 3]) -> Spectrum {
        Spectrum::Rgb {
            coeffs: srgb().fetch(rgb),
            scale: 1.0,
            illuminant: false,
        }
    }

    /// An RGB emitter colour (Mitsuba `d65` with a colour, docs/conventions.md §3.8):
    /// `L(λ) = f · D65_norm(λ) · S(λ)` with `f = 2·max(r, g, b)` and `S` fitted to `rgb / f`,
    /// whose largest component is ½. Black (or all non-positive) gives `Constant(0)`.
    pub fn from_rgb_illuminant(rgb: [f32; 3]) -> Spectrum {
        match scaled_fetch(rgb) {
            Some((coeffs, scale)) => Spectrum::Rgb {
                coeffs,
                scale,
                illuminant: true,
            },
            None => Spectrum::Constant(0.0),
        }
    }

    /// An unbounded non-negative colour (pbrt-v4's `RGBUnboundedSpectrum`): `f · S(λ)` with the
    /// same `f = 2·max` scaling as [`Spectrum::from_rgb_illuminant`], without D65.
    pub fn from_rgb_unbounded(rgb: [f32; 3]) -> Spectrum {
        match scaled_fetch(rgb) {
            Some((coeffs, scale)) => Spectrum::Rgb {
                coeffs,
                scale,
                illuminant: false,
            },
            None => Spectrum::Constant(0.0),
        }
    }
}

/// `(fetch(rgb / f), f)` with `f = 2·max(rgb)`, or `None` when `f ≤ 0` (or NaN).
fn scaled_fetch(rgb: [f32; 3]) -> Option<([f32; 3], f32)> {
    let f = 2.0 * rgb[0].max(rgb[1]).max(rgb[2]);
    if f.is_nan() || f <= 0.0 {
        return None;
    }
    Some((srgb().fetch(rgb.map(|v| v / f)), f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::cie::{CIE_Y_NORMALIZATION, d65_norm, rgb_bar};

    #[test]
    fn four_lane_sigmoid_matches_the_scalar_one() {
        let t = srgb();
        for rgb in [
            [0.8, 0.2, 0.1],
            [0.1, 0.9, 0.4],
            [0.5, 0.5, 0.5],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
        ] {
            let c = t.fetch(rgb);
            let l = glam::Vec4::new(361.0, 480.5, 612.25, 829.0);
            let v = eval_sigmoid4(c, l);
            for k in 0..4 {
                assert_eq!(v[k], eval_sigmoid(c, l[k]), "{rgb:?} lane {k}");
            }
        }
    }

    #[test]
    fn grey_shortcut_is_exact() {
        let t = srgb();
        for v in [0.0f32, 1e-6, 0.05, 0.18, 0.5, 0.75, 0.999, 1.0] {
            let c = t.fetch([v, v, v]);
            assert_eq!(c[0], 0.0);
            assert_eq!(c[1], 0.0);
            for l in [360.0, 555.0, 830.0] {
                // Exact in exact arithmetic; in f32, 0.5 − 0.4999… cancels for tiny v.
                let s = eval_sigmoid(c, l);
                assert!((s - v).abs() <= 6e-8 + 4.0 * f32::EPSILON * v, "{v}: {s}");
            }
        }
        assert_eq!(t.fetch([0.0; 3]), [0.0, 0.0, -8192.0]);
        assert_eq!(t.fetch([1.0; 3]), [0.0, 0.0, 8192.0]);
        // Clamping happens before the grey test.
        assert_eq!(t.fetch([1.5, 2.0, 1.0]), [0.0, 0.0, 8192.0]);
        assert_eq!(eval_sigmoid([0.0, 0.0, -8192.0], 500.0), 0.0);
        assert_eq!(eval_sigmoid([0.0, 0.0, 8192.0], 500.0), 1.0);
    }

    #[test]
    fn fetch_interpolates_grid_nodes() {
        // At a node (x, y on the grid, z = scale[k]) trilinear interpolation returns the entry
        // (up to the rounding of x·63/z, which may land just below the node).
        let t = srgb();
        let r = t.res();
        for (i, k, yi, xi) in [
            (0usize, 40usize, 10usize, 20usize),
            (1, 62, 0, 61),
            (2, 25, 31, 7),
        ] {
            let z = t.scale()[k];
            let mut rgb = [0.0f32; 3];
            rgb[i] = z;
            rgb[(i + 1) % 3] = xi as f32 / (r - 1) as f32 * z;
            rgb[(i + 2) % 3] = yi as f32 / (r - 1) as f32 * z;
            let got = t.fetch(rgb);
            let want = t.entry(i, k, yi, xi);
            for c in 0..3 {
                assert!(
                    (got[c] - want[c]).abs() <= 1e-4 * want[c].abs() + 1e-9,
                    "{got:?} {want:?}"
                );
            }
        }
        // Between nodes the result is a convex combination of the 8 neighbours.
        let (a, b) = (t.entry(0, 40, 10, 20), t.entry(0, 40, 10, 21));
        let z = t.scale()[40];
        let mid = t.fetch([z, 20.5 / 63.0 * z, 10.0 / 63.0 * z]);
        for c in 0..3 {
            assert!(
                (mid[c] - 0.5 * (a[c] + b[c])).abs() <= 1e-4 * a[c].abs().max(b[c].abs()),
                "{mid:?}"
            );
        }
    }

    #[test]
    fn fetch_is_bit_identical_to_mitsuba() {
        // mi.traverse(mi.load_dict({'type': 'srgb', 'color': c}))['value'] in Mitsuba 3.9.1
        // (scalar_spectral), as f32 bit patterns; off-node colours exercise all weights.
        let cases = [
            ([0.3f32, 0.6, 0.2], [0xb8d6f033u32, 0x3de4d504, 0xc1f21927]),
            ([0.9, 0.1, 0.45], [0x39656f5c, 0xbe68ebcd, 0x426796a3]),
            ([0.05, 0.02, 0.7], [0x38d5b15c, 0xbe02385a, 0x42145713]),
            ([0.8, 0.8, 0.3], [0xb88b43f4, 0x3d9f2b49, 0xc1af5f04]),
        ];
        for (rgb, want) in cases {
            assert_eq!(srgb().fetch(rgb).map(f32::to_bits), want, "{rgb:?}");
        }
    }

    /// ∫ L(λ) rgb_bar(λ) dλ · K by the midpoint rule at 0.01 nm.
    fn render_rgb(s: &Spectrum) -> [f64; 3] {
        let n = 47_000;
        let h = 470.0 / n as f64;
        let mut acc = [0.0f64; 3];
        for i in 0..n {
            let l = (360.0 + (i as f64 + 0.5) * h) as f32;
            let v = s.eval_one(l) as f64;
            let w = rgb_bar(l);
            acc[0] += v * w.x as f64 * h;
            acc[1] += v * w.y as f64 * h;
            acc[2] += v * w.z as f64 * h;
        }
        acc.map(|v| v * CIE_Y_NORMALIZATION as f64)
    }

    #[test]
    fn red_emitter_renders_like_mitsuba() {
        // Mitsuba 3.9.1's own `{'type': 'd65', 'color': [1, 0, 0]}` evaluated on a 0.1 nm grid
        // and integrated the same way (× linear_rgb_rec / 106.75…) gives
        // (1.0000317, −7.49962e-5, −1.40934e-5), with coefficients fetch((½, 0, 0)) =
        // (1.008e-4, −0.0758821, 8.28725). (docs/conventions.md §3.8: older notes quoted a rendered
        // (0.924, −0.0007, −0.0001), which this spectrum does not integrate to.)
        let s = Spectrum::from_rgb_illuminant([1.0, 0.0, 0.0]);
        let Spectrum::Rgb {
            coeffs,
            scale,
            illuminant,
        } = s.clone()
        else {
            panic!("{s:?}")
        };
        assert!(scale == 2.0 && illuminant);
        let want_c = [1.008e-4f32, -0.0758821, 8.28725];
        for c in 0..3 {
            assert!(
                (coeffs[c] - want_c[c]).abs() <= 1e-5 * want_c[c].abs() + 1e-9,
                "{coeffs:?}"
            );
        }
        let rgb = render_rgb(&s);
        let want = [1.0000317, -7.49962e-5, -1.40934e-5];
        for c in 0..3 {
            assert!((rgb[c] - want[c]).abs() < 2e-6, "{rgb:?} vs {want:?}");
        }
    }

    #[test]
    fn grey_emitter_is_scaled_d65() {
        let s = Spectrum::from_rgb_illuminant([0.3, 0.3, 0.3]);
        for l in [360.0, 480.0, 560.0, 700.0, 830.0] {
            let want = 0.3 * d65_norm(l);
            assert!((s.eval_one(l) - want).abs() <= 1e-6 * want, "{l}");
        }
        let rgb = render_rgb(&s);
        for c in rgb {
            assert!((c - 0.3).abs() < 1e-4, "{rgb:?}");
        }
        assert_eq!(
            Spectrum::from_rgb_illuminant([0.0; 3]),
            Spectrum::Constant(0.0)
        );
        assert_eq!(
            Spectrum::from_rgb_unbounded([-1.0, 0.0, 0.0]),
            Spectrum::Constant(0.0)
        );
    }

    #[test]
    fn unbounded_scales_bright_colours() {
        // (4, 2, 1) as 8 · S with S fitted to (0.5, 0.25, 0.125).
        let s = Spectrum::from_rgb_unbounded([4.0, 2.0, 1.0]);
        let Spectrum::Rgb {
            coeffs,
            scale,
            illuminant,
        } = s
        else {
            panic!()
        };
        assert!(!illuminant && scale == 8.0);
        // The coefficients are those of the scaled-down colour (that they reproduce it is a test
        // of the table, beside its fit in `src/bin/rgb2spec_opt/fit.rs`).
        assert_eq!(coeffs, srgb().fetch([0.5, 0.25, 0.125]));
        let r = Spectrum::from_rgb_reflectance([0.2, 0.4, 0.6]);
        assert!(matches!(
            r,
            Spectrum::Rgb {
                scale: 1.0,
                illuminant: false,
                ..
            }
        ));
    }

    #[test]
    fn file_round_trip_and_errors() {
        let t = Rgb2Spec::new(2, vec![0.0, 1.0], (0..72).map(|v| v as f32).collect());
        let b = t.to_bytes();
        assert_eq!(b.len(), 8 + 4 * (2 + 72));
        assert_eq!(Rgb2Spec::from_bytes(&b).unwrap(), t);
        let mut bad = b.clone();
        bad[0] = b'X';
        assert_eq!(Rgb2Spec::from_bytes(&bad), Err(Rgb2SpecError::BadMagic));
        assert!(matches!(
            Rgb2Spec::from_bytes(&b[..b.len() - 1]),
            Err(Rgb2SpecError::Truncated(..))
        ));
        // A trailing block (Mitsuba's forward model) is ignored.
        let mut long = b.clone();
        long.extend_from_slice(&[0u8; 12]);
        assert_eq!(Rgb2Spec::from_bytes(&long).unwrap(), t);
        // A static table: used in place where aligned (little-endian hosts), the same values
        // as decoded; misaligned bytes are decoded.
        let leaked: &'static [u8] = Box::leak(b.clone().into_boxed_slice());
        let t_static = Rgb2Spec::from_static(leaked).unwrap();
        assert_eq!(t_static, t);
        let mut shifted = vec![0u8];
        shifted.extend_from_slice(&b);
        let shifted: &'static [u8] = Box::leak(shifted.into_boxed_slice());
        assert_eq!(Rgb2Spec::from_static(&shifted[1..]).unwrap(), t);
        assert_eq!(
            Rgb2Spec::from_static(&leaked[..leaked.len() - 1]),
            Err(Rgb2SpecError::Truncated(leaked.len() - 1, leaked.len()))
        );
        // The embedded table, used in place, holds the file's values; and it is Mitsuba's shape.
        let s = srgb();
        let file = include_bytes!("../../data/srgb.rgb2spec");
        assert_eq!(*s, Rgb2Spec::from_bytes(file).unwrap());
        if cfg!(target_endian = "little") {
            assert!(matches!(s.data, Cow::Borrowed(_)));
        }
        assert_eq!(s.res(), 64);
        assert_eq!(s.scale()[0], 0.0);
        assert_eq!(s.scale()[63], 1.0);
        assert!((s.scale()[1] - 1.677e-6).abs() < 1e-9);
    }
}
