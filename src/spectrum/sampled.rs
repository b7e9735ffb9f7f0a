//! Eight-wavelength spectral samples (hero wavelength sampling, Wilkie et al. 2014).
//!
//! Every camera path carries [`N_LAMBDA`] = 8 wavelengths, twice Mitsuba 3's four: the same
//! estimator with more lanes, for less colour noise per path (docs/conventions.md §1.1). They are
//! drawn from one random number `u` as Mitsuba's spectral variants draw theirs: lane k uses
//! `u_k = u + k/8` (wrapped to [0,1)) and the inverse CDF of the visible-importance density of
//! Radziszewski et al. (docs/conventions.md §1.3), so every lane is marginally distributed with
//! that density. At a dispersive interface the path splits (`crate::integrator::path`);
//! `terminate_secondary` keeps only the hero lane (lane 0), as pbrt-v4's `TerminateSecondary`.

use glam::Vec4;
use std::ops::{Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Sub};

/// Number of wavelengths carried per path.
pub const N_LAMBDA: usize = 8;
/// Lower end of the spectral range (nm), Mitsuba's `MI_CIE_MIN`.
pub const LAMBDA_MIN: f32 = 360.0;
/// Upper end of the spectral range (nm), Mitsuba's `MI_CIE_MAX`.
pub const LAMBDA_MAX: f32 = 830.0;

/// A spectral quantity at the path's eight wavelengths, as two 4-wide SIMD vectors (lanes 0–3,
/// then 4–7); the kernels written for four lanes run on each half ([`SampledSpectrum::map4`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampledSpectrum(pub [Vec4; 2]);

impl SampledSpectrum {
    pub const ZERO: Self = Self([Vec4::ZERO; 2]);
    pub const ONE: Self = Self([Vec4::ONE; 2]);

    #[inline]
    pub fn splat(v: f32) -> Self {
        Self([Vec4::splat(v); 2])
    }
    /// Lane 0 set to `v`, the others 0.
    #[inline]
    pub fn lane0(v: f32) -> Self {
        Self([Vec4::new(v, 0.0, 0.0, 0.0), Vec4::ZERO])
    }
    #[inline]
    pub fn from_array(a: [f32; N_LAMBDA]) -> Self {
        Self([
            Vec4::new(a[0], a[1], a[2], a[3]),
            Vec4::new(a[4], a[5], a[6], a[7]),
        ])
    }
    #[inline]
    pub fn to_array(self) -> [f32; N_LAMBDA] {
        let (a, b) = (self.0[0], self.0[1]);
        [a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w]
    }
    /// Lane k set to `v[k % M]` (for tests and tables given at fewer lanes).
    pub fn cyclic<const M: usize>(v: [f32; M]) -> Self {
        Self::from_fn(|k| v[k % M])
    }
    #[inline]
    pub fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
        Self::from_array(std::array::from_fn(f))
    }
    #[inline]
    pub fn map(self, f: impl FnMut(f32) -> f32) -> Self {
        Self::from_array(self.to_array().map(f))
    }
    /// A 4-lane kernel applied to each half.
    #[inline(always)]
    pub fn map4(self, mut f: impl FnMut(Vec4) -> Vec4) -> Self {
        Self([f(self.0[0]), f(self.0[1])])
    }
    /// A 4-lane kernel of two spectra applied to each half.
    #[inline(always)]
    pub fn zip4(self, o: Self, mut f: impl FnMut(Vec4, Vec4) -> Vec4) -> Self {
        Self([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }
    #[inline]
    pub fn max_component(self) -> f32 {
        self.0[0].max(self.0[1]).max_element()
    }
    #[inline]
    pub fn min_component(self) -> f32 {
        self.0[0].min(self.0[1]).min_element()
    }
    #[inline]
    pub fn sum(self) -> f32 {
        (self.0[0] + self.0[1]).element_sum()
    }
    #[inline]
    pub fn average(self) -> f32 {
        self.sum() * (1.0 / N_LAMBDA as f32)
    }
    #[inline]
    pub fn is_black(self) -> bool {
        self.0[0] == Vec4::ZERO && self.0[1] == Vec4::ZERO
    }
    #[inline]
    pub fn is_finite(self) -> bool {
        self.0[0].is_finite() && self.0[1].is_finite()
    }
    #[inline]
    pub fn sqrt(self) -> Self {
        self.map4(|v| v.max(Vec4::ZERO).map(f32::sqrt))
    }
    #[inline]
    pub fn exp(self) -> Self {
        self.map(f32::exp)
    }
    #[inline]
    pub fn abs(self) -> Self {
        self.map4(Vec4::abs)
    }
    #[inline]
    pub fn clamp_zero(self) -> Self {
        self.map4(|v| v.max(Vec4::ZERO))
    }
    /// `self` in the lanes where `pdf` > 0 (the active lanes), 0 elsewhere.
    #[inline]
    pub fn active(self, pdf: Self) -> Self {
        self.zip4(pdf, |v, p| Vec4::select(p.cmpgt(Vec4::ZERO), v, Vec4::ZERO))
    }
    /// Division that yields 0 where the divisor is 0 (for pdf-weighted sums with terminated lanes).
    #[inline]
    pub fn safe_div(self, d: Self) -> Self {
        Self::from_fn(|i| if d[i] != 0.0 { self[i] / d[i] } else { 0.0 })
    }
}

impl Index<usize> for SampledSpectrum {
    type Output = f32;
    #[inline]
    fn index(&self, i: usize) -> &f32 {
        &self.0[i / 4].as_ref()[i % 4]
    }
}
impl IndexMut<usize> for SampledSpectrum {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut f32 {
        &mut self.0[i / 4].as_mut()[i % 4]
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl $tr for SampledSpectrum {
            type Output = Self;
            #[inline]
            fn $f(self, o: Self) -> Self { Self([self.0[0] $op o.0[0], self.0[1] $op o.0[1]]) }
        }
        impl $tr<f32> for SampledSpectrum {
            type Output = Self;
            #[inline]
            fn $f(self, o: f32) -> Self { Self([self.0[0] $op o, self.0[1] $op o]) }
        }
        impl $atr for SampledSpectrum {
            #[inline]
            fn $af(&mut self, o: Self) { *self = *self $op o; }
        }
        impl $atr<f32> for SampledSpectrum {
            #[inline]
            fn $af(&mut self, o: f32) { *self = *self $op o; }
        }
    };
}
binop!(Add, add, AddAssign, add_assign, +);
binop!(Mul, mul, MulAssign, mul_assign, *);
binop!(Div, div, DivAssign, div_assign, /);
impl Sub for SampledSpectrum {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1]])
    }
}
impl Mul<SampledSpectrum> for f32 {
    type Output = SampledSpectrum;
    #[inline]
    fn mul(self, o: SampledSpectrum) -> SampledSpectrum {
        o * self
    }
}

/// The wavelengths of a path and the density each was drawn with (per nm).
/// A lane whose pdf is 0 has been terminated and contributes nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledWavelengths {
    pub lambda: SampledSpectrum,
    pub pdf: SampledSpectrum,
}

/// Mitsuba's visible-importance wavelength density (docs/conventions.md §1.3):
/// `pdf(λ) = 0.003939804229326285 / cosh²(0.0072 (λ − 538))` on [360, 830].
#[inline]
pub fn visible_pdf(lambda: f32) -> f32 {
    if !(LAMBDA_MIN..=LAMBDA_MAX).contains(&lambda) {
        return 0.0;
    }
    let c = (0.0072 * (lambda - 538.0)).cosh();
    0.003939804229326285 / (c * c)
}

/// Inverse CDF of [`visible_pdf`]: u = 0 → 360 nm, u = 1 → 830 nm.
#[inline]
pub fn sample_visible(u: f32) -> f32 {
    538.0 - 138.888889 * (0.8569106254698279 - 1.8275019724092267 * u).atanh()
}

/// Natural logarithm of four positive, finite, normal numbers (Cephes' `logf`: the exponent
/// split off, the mantissa taken to [√½, √2), a degree-8 polynomial for `log1p` there; within
/// 2 ulp of `f32::ln`, tested). The wavelength sampling's eight logarithms per camera sample
/// were a libm call each.
#[inline]
pub fn ln4(x: Vec4) -> Vec4 {
    use glam::{IVec4, UVec4};
    let bits = UVec4::from_array(x.to_array().map(f32::to_bits));
    // x = m · 2^e with m ∈ [0.5, 1).
    let e = (bits >> UVec4::splat(23)).as_ivec4() - IVec4::splat(126);
    let m = (bits & UVec4::splat(0x007f_ffff)) | UVec4::splat(0x3f00_0000);
    let m = Vec4::from_array(m.to_array().map(f32::from_bits));
    // Below √½, double m (and lower e) so that f = m − 1 lies in [√½ − 1, √2 − 1).
    let low = m.cmplt(Vec4::splat(std::f32::consts::FRAC_1_SQRT_2));
    let f = Vec4::select(low, m + m, m) - Vec4::ONE;
    let ef = e.as_vec4() - Vec4::select(low, Vec4::ONE, Vec4::ZERO);
    let z = f * f;
    let mut p = Vec4::splat(7.037_683_6e-2);
    for c in [
        -1.151_461e-1,
        1.167_699_9e-1,
        -1.242_014_1e-1,
        1.424_932_3e-1,
        -1.666_805_8e-1,
        2.000_071_5e-1,
        -2.499_999_4e-1,
        3.333_333e-1,
    ] {
        p = p * f + Vec4::splat(c);
    }
    let mut y = f * z * p;
    y += -2.121_944_4e-4 * ef;
    y += -0.5 * z;
    f + y + 0.693_359_4 * ef
}

impl SampledWavelengths {
    /// Draw the [`N_LAMBDA`] wavelengths from one uniform number, stratified by shifting
    /// (docs/conventions.md §1.2).
    pub fn sample_visible(u: f32) -> Self {
        let uk = SampledSpectrum::from_fn(|k| {
            let uk = u + k as f32 / N_LAMBDA as f32;
            if uk > 1.0 { uk - 1.0 } else { uk }
        });
        // With a = 0.85691… − 1.82750…·u, λ = 538 − 138.888889·atanh(a) and, since
        // 0.0072 · 138.888889 = 1, cosh²(0.0072(λ − 538)) = cosh²(atanh a) = 1/(1 − a²):
        // the pdf needs no transcendental function beyond the one logarithm of atanh, taken
        // on four lanes at once (`ln4`).
        let a = uk.map4(|u| Vec4::splat(0.8569106254698279) - 1.8275019724092267 * u);
        let lambda = a.map4(|a| {
            let l =
                Vec4::splat(538.0) - 138.888889 * (0.5 * ln4((Vec4::ONE + a) / (Vec4::ONE - a)));
            l.clamp(Vec4::splat(LAMBDA_MIN), Vec4::splat(LAMBDA_MAX))
        });
        let pdf = a.map4(|a| 0.003939804229326285 * (Vec4::ONE - a * a));
        Self { lambda, pdf }
    }

    /// Equal-weight wavelengths with pdf 1, for tests that evaluate spectra at given λ: lane k
    /// at `lambda[k % M]`.
    pub fn fixed<const M: usize>(lambda: [f32; M]) -> Self {
        Self {
            lambda: SampledSpectrum::cyclic(lambda),
            pdf: SampledSpectrum::ONE,
        }
    }

    #[inline]
    pub fn hero(&self) -> f32 {
        self.lambda[0]
    }

    /// Keep only the hero wavelength (after a wavelength-dependent refraction). The hero lane is
    /// still distributed with its own density, so dividing its pdf by N keeps the estimator
    /// `(1/N) Σ_k L_k / pdf_k` unbiased with the other lanes zeroed (pbrt-v4, §4.6.5).
    pub fn terminate_secondary(&mut self) {
        if self.secondary_terminated() {
            return;
        }
        self.pdf = SampledSpectrum::lane0(self.pdf[0] / N_LAMBDA as f32);
    }

    #[inline]
    pub fn secondary_terminated(&self) -> bool {
        (1..N_LAMBDA).all(|k| self.pdf[k] == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2;

    #[test]
    fn visible_pdf_matches_mitsuba_values() {
        // docs/conventions.md §1.3: pdf(360)=1.0468e-3, pdf(538)=3.9398e-3, pdf(830)=2.2832e-4.
        assert!((visible_pdf(360.0) - 1.0468e-3).abs() < 1e-6);
        assert!((visible_pdf(538.0) - 3.9398e-3).abs() < 1e-6);
        assert!((visible_pdf(830.0) - 2.2832e-4).abs() < 1e-7);
    }

    #[test]
    fn visible_pdf_integrates_to_one() {
        let n = 47000;
        let h = (LAMBDA_MAX - LAMBDA_MIN) as f64 / n as f64;
        let s: f64 = (0..n)
            .map(|i| visible_pdf(LAMBDA_MIN + (i as f64 + 0.5) as f32 * h as f32) as f64 * h)
            .sum();
        assert!((s - 1.0).abs() < 1e-4, "{s}");
    }

    #[test]
    fn shifted_sampling_matches_mitsuba() {
        // docs/conventions.md §1.2: Mitsuba's four lanes at u = 0.1 were λ = (424.34, 507.33,
        // 571.94, 657.50), shifted by quarters of u; ours are the even lanes (shifts 0, 2/8,
        // 4/8, 6/8), and the odd lanes are the eighths between them.
        for (u, expect, tol) in [
            (0.1, [424.34, 507.33, 571.94, 657.50], 0.02),
            (0.9, [686.0, 445.4, 520.4, 585.8], 0.1),
        ] {
            let wl = SampledWavelengths::sample_visible(u);
            for k in 0..4 {
                let got = wl.lambda[2 * k];
                assert!((got - expect[k]).abs() < tol, "u {u} lane {}: {got}", 2 * k);
            }
            for k in (1..N_LAMBDA).step_by(2) {
                let uk = (u + k as f32 / N_LAMBDA as f32).fract();
                let want = sample_visible(uk);
                assert!(
                    (wl.lambda[k] - want).abs() < 0.02,
                    "u {u} lane {k}: {}",
                    wl.lambda[k]
                );
            }
        }
    }

    #[test]
    fn inverse_cdf_is_consistent_with_pdf() {
        // d(λ)/du must equal 1/pdf(λ).
        for i in 1..100 {
            let u = i as f32 / 100.0;
            let du = 1e-3;
            let dl = (sample_visible(u + du) - sample_visible(u - du)) / (2.0 * du);
            let l = sample_visible(u);
            assert!((dl * visible_pdf(l) - 1.0).abs() < 2e-3, "u={u}");
        }
    }

    #[test]
    fn closed_form_pdf_matches_the_density() {
        for i in 0..=1000 {
            let u = i as f32 / 1000.0 * 0.999_999;
            let wl = SampledWavelengths::sample_visible(u);
            assert!((wl.lambda[0] - sample_visible(u)).abs() < 0.05);
            for k in 0..N_LAMBDA {
                let (l, p) = (wl.lambda[k], wl.pdf[k]);
                assert!(
                    (p / visible_pdf(l) - 1.0).abs() < 1e-4,
                    "λ={l}: {p} vs {}",
                    visible_pdf(l)
                );
            }
        }
    }

    /// Every lane follows the visible density (the χ² driver on a 1-D histogram of 5 nm bins).
    /// Each sample takes a lane at random, so that all eight shifts are tested while the samples
    /// stay independent (the lanes of one `u` are stratified, not independent).
    #[test]
    fn chi2_sample_visible() {
        chi2::assert_chi2(
            "wavelengths sample_visible",
            &chi2::Line::new(LAMBDA_MIN, LAMBDA_MAX, 94),
            &chi2::Chi2Config::default(),
            |rng| {
                let wl = SampledWavelengths::sample_visible(rng.next_1d());
                Some(wl.lambda[(rng.next_1d() * N_LAMBDA as f32) as usize])
            },
            visible_pdf,
        );
        // Power: the same samples against a density 1 % steeper in λ are rejected.
        let r = chi2::chi2_test(
            &chi2::Line::new(LAMBDA_MIN, LAMBDA_MAX, 94),
            &chi2::Chi2Config::default(),
            |rng| Some(sample_visible(rng.next_1d())),
            |l| visible_pdf(l) * (1.0 + 0.01 * (l - 595.0) / 235.0),
        );
        assert!(r.p_value < chi2::SIGNIFICANCE, "{r:?}");
    }

    #[test]
    fn ln4_is_within_2_ulp_of_ln() {
        // Every 97th f32 from 2^-20 to 2^20 (the wavelength sampling's (1 + a)/(1 − a) lies in
        // [0.0158, 12.97]), in lanes of four, against libm's correctly rounded-ish `ln`; near
        // x = 1, where ln x → 0, the error is bounded in absolute terms instead.
        let (lo, hi) = ((2.0f32).powi(-20).to_bits(), (2.0f32).powi(20).to_bits());
        let xs: Vec<f32> = (lo..hi).step_by(97).map(f32::from_bits).collect();
        let mut worst = 0i64;
        for q in xs.chunks_exact(4) {
            let got = ln4(Vec4::from_slice(q)).to_array();
            for (k, &x) in q.iter().enumerate() {
                let want = (x as f64).ln() as f32;
                let ulps = (got[k].to_bits() as i64 - want.to_bits() as i64).abs();
                if want.abs() < 1e-3 {
                    assert!(
                        (got[k] - want).abs() < 2e-10,
                        "ln4({x}) = {} vs {want}",
                        got[k]
                    );
                } else {
                    assert!(ulps <= 2, "ln4({x}) = {} vs {want}: {ulps} ulp", got[k]);
                    worst = worst.max(ulps);
                }
            }
        }
        assert!(worst >= 1, "the test compares something");
    }

    #[test]
    fn terminate_secondary_keeps_hero() {
        let mut wl = SampledWavelengths::sample_visible(0.3);
        let p0 = wl.pdf[0];
        wl.terminate_secondary();
        assert!(wl.secondary_terminated());
        assert_eq!(wl.pdf[0], p0 / N_LAMBDA as f32);
        wl.terminate_secondary();
        assert_eq!(wl.pdf[0], p0 / N_LAMBDA as f32);
    }
}
