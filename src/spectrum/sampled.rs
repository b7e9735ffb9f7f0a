//! Four-wavelength spectral samples (hero wavelength sampling, Wilkie et al. 2014).
//!
//! Every camera path carries [`N_LAMBDA`] wavelengths. They are drawn from one random number `u`
//! exactly as Mitsuba 3's spectral variants do: lane k uses `u_k = u + k/4` (wrapped to [0,1)) and
//! the inverse CDF of the visible-importance density of Radziszewski et al. (docs/conventions.md §1.3), so every
//! lane is marginally distributed with that density. A dispersive interface keeps only the hero
//! lane (lane 0) from then on, as pbrt-v4's `TerminateSecondary` does.

use glam::Vec4;
use std::ops::{Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Sub};

/// Number of wavelengths carried per path.
pub const N_LAMBDA: usize = 4;
/// Lower end of the spectral range (nm), Mitsuba's `MI_CIE_MIN`.
pub const LAMBDA_MIN: f32 = 360.0;
/// Upper end of the spectral range (nm), Mitsuba's `MI_CIE_MAX`.
pub const LAMBDA_MAX: f32 = 830.0;

/// A spectral quantity at the path's four wavelengths, as one SIMD vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampledSpectrum(pub Vec4);

impl SampledSpectrum {
    pub const ZERO: Self = Self(Vec4::ZERO);
    pub const ONE: Self = Self(Vec4::ONE);

    #[inline]
    pub fn splat(v: f32) -> Self {
        Self(Vec4::splat(v))
    }
    #[inline]
    pub fn new(a: f32, b: f32, c: f32, d: f32) -> Self {
        Self(Vec4::new(a, b, c, d))
    }
    #[inline]
    pub fn from_fn(mut f: impl FnMut(usize) -> f32) -> Self {
        Self(Vec4::new(f(0), f(1), f(2), f(3)))
    }
    #[inline]
    pub fn map(self, mut f: impl FnMut(f32) -> f32) -> Self {
        Self(Vec4::new(
            f(self.0.x),
            f(self.0.y),
            f(self.0.z),
            f(self.0.w),
        ))
    }
    #[inline]
    pub fn max_component(self) -> f32 {
        self.0.max_element()
    }
    #[inline]
    pub fn min_component(self) -> f32 {
        self.0.min_element()
    }
    #[inline]
    pub fn average(self) -> f32 {
        self.0.element_sum() * 0.25
    }
    #[inline]
    pub fn is_black(self) -> bool {
        self.0 == Vec4::ZERO
    }
    #[inline]
    pub fn is_finite(self) -> bool {
        self.0.is_finite()
    }
    #[inline]
    pub fn sqrt(self) -> Self {
        Self(self.0.max(Vec4::ZERO).map(f32::sqrt))
    }
    #[inline]
    pub fn exp(self) -> Self {
        self.map(f32::exp)
    }
    #[inline]
    pub fn clamp_zero(self) -> Self {
        Self(self.0.max(Vec4::ZERO))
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
        &self.0.as_ref()[i]
    }
}
impl IndexMut<usize> for SampledSpectrum {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut f32 {
        &mut self.0.as_mut()[i]
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl $tr for SampledSpectrum {
            type Output = Self;
            #[inline]
            fn $f(self, o: Self) -> Self { Self(self.0 $op o.0) }
        }
        impl $tr<f32> for SampledSpectrum {
            type Output = Self;
            #[inline]
            fn $f(self, o: f32) -> Self { Self(self.0 $op o) }
        }
        impl $atr for SampledSpectrum {
            #[inline]
            fn $af(&mut self, o: Self) { self.0 = self.0 $op o.0; }
        }
        impl $atr<f32> for SampledSpectrum {
            #[inline]
            fn $af(&mut self, o: f32) { self.0 = self.0 $op o; }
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
        Self(self.0 - o.0)
    }
}
impl Mul<SampledSpectrum> for f32 {
    type Output = SampledSpectrum;
    #[inline]
    fn mul(self, o: SampledSpectrum) -> SampledSpectrum {
        SampledSpectrum(self * o.0)
    }
}

/// The four wavelengths of a path and the density each was drawn with (per nm).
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

impl SampledWavelengths {
    /// Draw four wavelengths from one uniform number, stratified by shifting (docs/conventions.md §1.2).
    pub fn sample_visible(u: f32) -> Self {
        let mut lambda = SampledSpectrum::ZERO;
        let mut pdf = SampledSpectrum::ZERO;
        for k in 0..N_LAMBDA {
            let mut uk = u + k as f32 / N_LAMBDA as f32;
            if uk > 1.0 {
                uk -= 1.0;
            }
            // With a = 0.85691… − 1.82750…·u, λ = 538 − 138.888889·atanh(a) and, since
            // 0.0072 · 138.888889 = 1, cosh²(0.0072(λ − 538)) = cosh²(atanh a) = 1/(1 − a²):
            // the pdf needs no transcendental function beyond the one logarithm of atanh.
            let a = 0.8569106254698279 - 1.8275019724092267 * uk;
            let l = 538.0 - 138.888889 * (0.5 * ((1.0 + a) / (1.0 - a)).ln());
            lambda[k] = l.clamp(LAMBDA_MIN, LAMBDA_MAX);
            pdf[k] = 0.003939804229326285 * (1.0 - a * a);
        }
        Self { lambda, pdf }
    }

    /// Equal-weight wavelengths with pdf 1, for tests that evaluate spectra at given λ.
    pub fn fixed(lambda: [f32; 4]) -> Self {
        Self {
            lambda: SampledSpectrum(Vec4::from_array(lambda)),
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
        self.pdf = SampledSpectrum::new(self.pdf[0] / N_LAMBDA as f32, 0.0, 0.0, 0.0);
    }

    #[inline]
    pub fn secondary_terminated(&self) -> bool {
        self.pdf[1] == 0.0 && self.pdf[2] == 0.0 && self.pdf[3] == 0.0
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
        // docs/conventions.md §1.2: u=0.1 gave λ=(424.34, 507.33, 571.94, 657.50).
        let wl = SampledWavelengths::sample_visible(0.1);
        let expect = [424.34, 507.33, 571.94, 657.50];
        for k in 0..4 {
            assert!(
                (wl.lambda[k] - expect[k]).abs() < 0.02,
                "{k}: {}",
                wl.lambda[k]
            );
        }
        let wl = SampledWavelengths::sample_visible(0.9);
        let expect = [686.0, 445.4, 520.4, 585.8];
        for k in 0..4 {
            assert!(
                (wl.lambda[k] - expect[k]).abs() < 0.1,
                "{k}: {}",
                wl.lambda[k]
            );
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
            for k in 0..4 {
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
    /// Each sample takes a lane at random, so that all four shifts are tested while the samples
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
    fn terminate_secondary_keeps_hero() {
        let mut wl = SampledWavelengths::sample_visible(0.3);
        let p0 = wl.pdf[0];
        wl.terminate_secondary();
        assert!(wl.secondary_terminated());
        assert_eq!(wl.pdf[0], p0 / 4.0);
        wl.terminate_secondary();
        assert_eq!(wl.pdf[0], p0 / 4.0);
    }
}
