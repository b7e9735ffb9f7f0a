//! Anisotropic Beckmann and GGX microfacet distributions: D, Smith shadowing–masking, and
//! sampling of normals (all normals or visible normals), as Mitsuba 3's `microfacet.h` defines them.
//!
//! * D is normalised so that ∫ D(m) cos θm dω = 1; it is set to 0 where D·cos θm ≤ 1e-20.
//! * [`Microfacet::g1`] is Mitsuba's: exact for GGX, the rational approximation of Walter et al.
//!   2007 (< 0.35 % error) for Beckmann, 0 when the direction sees the back of the facet; G is the
//!   separable product G1(wi)·G1(wo) (docs/conventions.md §6.5). These enter `eval`.
//! * Visible-normal sampling draws m with density D_wi(m) = G1(wi)·max(0, wi·m)·D(m)/cos θi. The
//!   G1 there is the visible-area normalisation, so [`Microfacet::pdf`] uses the *exact* Smith G1
//!   (erf form for Beckmann) to be the true density of [`Microfacet::sample`]; Mitsuba's pdf uses
//!   the approximation, which differs by < 0.35 % (see the note in `bsdf/mod.rs`).
//! * GGX visible normals: Heitz 2018, "Sampling the GGX Distribution of Visible Normals" (JCGT 7(4)).
//!   Beckmann visible normals: Heitz & d'Eon 2014 (stretch, sample the slope for α = 1, unstretch)
//!   with the slope CDF inverted by Newton's method in the erf domain (Jakob 2014, "An Improved
//!   Visible Normal Sampling Routine for the Beckmann Distribution"), from a guess interpolated
//!   in a table of roots.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Which normal distribution a rough BSDF uses (Mitsuba's `distribution`, default Beckmann).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MicrofacetDistribution {
    #[default]
    Beckmann,
    Ggx,
}

/// A distribution with its roughness, built per evaluation (it is only three words).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Microfacet {
    pub kind: MicrofacetDistribution,
    pub alpha_u: f32,
    pub alpha_v: f32,
}

/// 1/√π.
const INV_SQRT_PI: f32 = 0.564_189_6;

impl Microfacet {
    /// Roughness is clamped to ≥ 1e-4 as in Mitsuba.
    #[inline]
    pub fn new(kind: MicrofacetDistribution, alpha_u: f32, alpha_v: f32) -> Self {
        Self {
            kind,
            alpha_u: alpha_u.max(1e-4),
            alpha_v: alpha_v.max(1e-4),
        }
    }

    /// The same distribution with both roughnesses multiplied by `s`.
    #[inline]
    pub fn scaled(self, s: f32) -> Self {
        Self {
            alpha_u: self.alpha_u * s,
            alpha_v: self.alpha_v * s,
            ..self
        }
    }

    /// Normal distribution D(m) (per steradian of m).
    #[inline]
    pub fn d(&self, m: Vec3) -> f32 {
        let ct2 = m.z * m.z;
        let (xu, yv) = (m.x / self.alpha_u, m.y / self.alpha_v);
        let a_uv = self.alpha_u * self.alpha_v;
        let d = match self.kind {
            MicrofacetDistribution::Beckmann => {
                exp_or_zero(-(xu * xu + yv * yv) / ct2) / (PI * a_uv * ct2 * ct2)
            }
            MicrofacetDistribution::Ggx => {
                let t = xu * xu + yv * yv + ct2;
                1.0 / (PI * a_uv * t * t)
            }
        };
        // Mitsuba: "prevent potential numerical issues in other stages of the model".
        if d * m.z > 1e-20 { d } else { 0.0 }
    }

    /// α² tan²θ of direction `v` projected on this distribution's roughness.
    #[inline]
    fn alpha2_tan2(&self, v: Vec3) -> f32 {
        let xy = (self.alpha_u * v.x).powi(2) + (self.alpha_v * v.y).powi(2);
        xy / (v.z * v.z)
    }

    /// Mitsuba's Smith G1 for direction `v` and facet `m` (Beckmann: rational approximation).
    #[inline]
    pub fn g1(&self, v: Vec3, m: Vec3) -> f32 {
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        let t2 = self.alpha2_tan2(v);
        if t2 == 0.0 {
            return 1.0;
        }
        match self.kind {
            MicrofacetDistribution::Beckmann => {
                let a = 1.0 / t2.sqrt();
                if a >= 1.6 {
                    1.0
                } else {
                    (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
                }
            }
            MicrofacetDistribution::Ggx => 2.0 / (1.0 + (1.0 + t2).sqrt()),
        }
    }

    /// Separable Smith shadowing–masking G1(wi)·G1(wo).
    #[inline]
    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.g1(wi, m) * self.g1(wo, m)
    }

    /// Exact Smith G1 = 1/(1 + Λ(v)) without the facet-side test: the fraction of the projected
    /// microsurface visible from `v` (v.z > 0), which normalises the visible-normal density.
    #[inline]
    pub fn g1_exact(&self, v: Vec3) -> f32 {
        let t2 = self.alpha2_tan2(v);
        if t2 == 0.0 {
            return 1.0;
        }
        match self.kind {
            MicrofacetDistribution::Beckmann => {
                // Λ = (erf(a) − 1)/2 + exp(−a²)/(2a√π), a = 1/(α tan θ) (Walter et al. 2007).
                let a = 1.0 / t2.sqrt();
                let lambda = 0.5 * (INV_SQRT_PI * exp_or_zero(-a * a) / a - erfc(a));
                1.0 / (1.0 + lambda)
            }
            MicrofacetDistribution::Ggx => 2.0 / (1.0 + (1.0 + t2).sqrt()),
        }
    }

    /// Density of [`Microfacet::sample`] for normal `m` given `wi` (wi.z > 0), per steradian of m.
    #[inline]
    pub fn pdf(&self, wi: Vec3, m: Vec3, visible: bool) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        if visible {
            let wm = wi.dot(m);
            if wm <= 0.0 || wi.z <= 0.0 {
                return 0.0;
            }
            self.d(m) * self.g1_exact(wi) * wm / wi.z
        } else {
            self.d(m) * m.z
        }
    }

    /// Sample a microfacet normal: visible normals from `wi` (which must have wi.z > 0) when
    /// `visible`, else proportionally to D(m)·cos θm. Returns (m, pdf of m); pdf 0 means failure.
    #[inline]
    pub fn sample(&self, wi: Vec3, u: Vec2, visible: bool) -> (Vec3, f32) {
        let m = if visible {
            match self.kind {
                MicrofacetDistribution::Ggx => self.sample_visible_ggx(wi, u),
                MicrofacetDistribution::Beckmann => self.sample_visible_beckmann(wi, u),
            }
        } else {
            self.sample_all(u)
        };
        if !m.is_finite() || m.z <= 0.0 {
            return (Vec3::Z, 0.0);
        }
        (m, self.pdf(wi, m, visible))
    }

    /// m with density D(m)·cos θm: the azimuth from the elliptical slope distribution, then
    /// tan²θ by inverting the radial CDF (both distributions have elliptically symmetric slopes).
    fn sample_all(&self, u: Vec2) -> Vec3 {
        let (s, c) = (2.0 * PI * u.y).sin_cos();
        // tan φ = (αv/αu) tan(2πu): φ has density α_φ²/(2π αu αv), as the slope marginal needs.
        let phi_dir = Vec2::new(self.alpha_u * c, self.alpha_v * s).normalize();
        let (cos_phi, sin_phi) = (phi_dir.x, phi_dir.y);
        let alpha2 = 1.0 / ((cos_phi / self.alpha_u).powi(2) + (sin_phi / self.alpha_v).powi(2));
        let tan2 = match self.kind {
            MicrofacetDistribution::Beckmann => -alpha2 * (1.0 - u.x).ln(),
            MicrofacetDistribution::Ggx => alpha2 * u.x / (1.0 - u.x),
        };
        let cos_theta = 1.0 / (1.0 + tan2).sqrt();
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
    }

    /// Heitz 2018: in the stretched (α = 1) configuration the visible normals are uniform on the
    /// projected hemisphere, i.e. a disk with one half squashed by (1 + cos θ)/2.
    fn sample_visible_ggx(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let vh = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize();
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 {
            Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
        } else {
            Vec3::X
        };
        let t2 = vh.cross(t1);
        let r = u.x.sqrt();
        let (sp, cp) = (2.0 * PI * u.y).sin_cos();
        let p1 = r * cp;
        let s = 0.5 * (1.0 + vh.z);
        let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * (r * sp);
        let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
        Vec3::new(self.alpha_u * nh.x, self.alpha_v * nh.y, nh.z.max(0.0)).normalize()
    }

    /// Heitz & d'Eon 2014 for Beckmann: stretch wi to α = 1, sample the visible slope there,
    /// rotate to wi's azimuth and unstretch.
    fn sample_visible_beckmann(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let w = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize();
        let r = (w.x * w.x + w.y * w.y).sqrt();
        let (cos_phi, sin_phi) = if r > 0.0 {
            (w.x / r, w.y / r)
        } else {
            (1.0, 0.0)
        };
        let slope = beckmann_visible_slope_11(w.z, u);
        let sx = (cos_phi * slope.x - sin_phi * slope.y) * self.alpha_u;
        let sy = (sin_phi * slope.x + cos_phi * slope.y) * self.alpha_v;
        Vec3::new(-sx, -sy, 1.0).normalize()
    }
}

/// Visible slope (x̃, ỹ) of the α = 1 Beckmann surface seen from θi with azimuth 0.
///
/// With m ∝ (−x̃, −ỹ, 1) the projected area is ∝ (1 − x̃ tan θi) for x̃ < cot θi, so ỹ is Gaussian
/// (variance ½) and x̃ has the unnormalised CDF, in terms of X = erf(x̃),
/// `C(X) = 1 + X + tan θi/√π · exp(−erfinv(X)²)` on X ∈ [−1, erf(cot θi)], which is increasing
/// and concave (C'(X) = 1 − x̃ tan θi). Newton's method on a concave increasing function lands
/// left of the root after one step and then converges monotonically, from the guess of
/// [`SlopeCdf::guess`].
fn beckmann_visible_slope_11(cos_theta_i: f32, u: Vec2) -> Vec2 {
    let u = u.clamp(Vec2::splat(1e-6), Vec2::splat(1.0 - 1e-6));
    let cdf = SlopeCdf::new(cos_theta_i);
    let x = cdf.newton(u.x, cdf.guess(u.x), 5, 1e-5);
    Vec2::new(erfinv(x), erfinv(2.0 * u.y - 1.0))
}

/// What the slope CDF of [`beckmann_visible_slope_11`] needs of θi, computed once per sample
/// for the guess and the Newton steps alike.
struct SlopeCdf {
    tan_theta_i: f32,
    /// tan θi / √π.
    c: f32,
    /// erf(cot θi), the upper end of X.
    x_max: f32,
    /// C(x_max) = 1 + erf(cot θi) + tan θi/√π · exp(−cot² θi).
    total: f32,
    /// The guess table's row coordinate, tan θi / (1 + tan θi) = sin θi / (sin θi + cos θi)
    /// ∈ [0, 1]: the root is close to linear in tan θi at normal incidence and in cos θi at
    /// grazing ones, as this is.
    row: f32,
}

impl SlopeCdf {
    #[inline]
    fn new(cos_theta_i: f32) -> Self {
        let sin_theta_i = (1.0 - cos_theta_i * cos_theta_i).max(0.0).sqrt();
        let tan_theta_i = sin_theta_i / cos_theta_i;
        let cot_theta_i = cos_theta_i / sin_theta_i;
        let c = INV_SQRT_PI * tan_theta_i;
        let x_max = erf(cot_theta_i);
        // The product is 0 at normal incidence.
        let tail = if sin_theta_i > 0.0 {
            c * exp_or_zero(-cot_theta_i * cot_theta_i)
        } else {
            0.0
        };
        SlopeCdf {
            tan_theta_i,
            c,
            x_max,
            total: 1.0 + x_max + tail,
            row: sin_theta_i / (sin_theta_i + cos_theta_i.clamp(0.0, 1.0)),
        }
    }

    /// The root X of `C(X) = u · C(x_max)` by Newton's method from `x`: at most `steps`
    /// steps, stopping after one shorter than `tol`.
    #[inline]
    fn newton(&self, u: f32, mut x: f32, steps: u32, tol: f32) -> f32 {
        let target = u * self.total;
        const X_MIN: f32 = -1.0 + 1e-7;
        for _ in 0..steps {
            x = x.clamp(X_MIN, self.x_max);
            let s = erfinv(x);
            let value = 1.0 + x + self.c * (-s * s).exp() - target;
            let deriv = 1.0 - s * self.tan_theta_i;
            if deriv <= 0.0 {
                break;
            }
            let step = value / deriv;
            x -= step;
            if step.abs() < tol {
                break;
            }
        }
        x.clamp(X_MIN, self.x_max)
    }

    /// The root to f32 resolution: Newton's method from the grazing guess until a step is under
    /// 1e-7 (what the guess table holds, and what its test measures guesses against).
    fn root(&self, u: f32) -> f32 {
        self.newton(u, self.grazing_guess(u), 50, 1e-7)
    }

    /// The inverse at θi = π/2 (C ∝ exp(−x̃²), x̃ < 0) mapped onto [−1, x_max]: a guess for any
    /// θi, from which three Newton steps reach 5e-5 in X and four f32 resolution (the table's
    /// entries are computed from it).
    #[inline]
    fn grazing_guess(&self, u: f32) -> f32 {
        self.x_max - (self.x_max + 1.0) * erf((-u.ln()).sqrt())
    }

    /// Whether [`SlopeCdf::guess`] interpolates its table at `u`.
    #[inline]
    fn guess_from_table(&self, u: f32) -> bool {
        const T1: f32 = 1.0 / (GUESS_T - 1) as f32;
        self.row <= 1.0 - 1.0 / (GUESS_ROWS - 1) as f32 && u <= 1.0 - T1 * T1
    }

    /// The root of [`SlopeCdf::newton`] interpolated bilinearly in a table of exact roots over
    /// (`row`, √(1 − u)): within ~1e-3 of it, so that about two Newton steps reach the
    /// tolerance (3.1 on average from the grazing-angle guess, up to 4; tested). A path's
    /// Beckmann samples took a fifth of features_lens's time, most of it in those steps'
    /// `erfinv` and `exp`. Only a guess: the steps after it decide the root, so the table
    /// changes no density.
    fn guess(&self, u: f32) -> f32 {
        // Near grazing angles (the table's last row interval) and for u near 1 (its first
        // column interval) the grazing guess does better: it is exact in the limit θi → π/2,
        // and starts closer where C' vanishes at the root and Newton's steps shrink only
        // linearly.
        if !self.guess_from_table(u) {
            return self.grazing_guess(u);
        }
        static TABLE: std::sync::OnceLock<Box<[[f32; GUESS_T]; GUESS_ROWS]>> =
            std::sync::OnceLock::new();
        let table = TABLE.get_or_init(|| {
            let mut t = Box::new([[0.0f32; GUESS_T]; GUESS_ROWS]);
            for (i, row) in t.iter_mut().enumerate() {
                // Row r: tan θi = r / (1 − r). The last row, θi = π/2, is never interpolated
                // (see `guess_from_table`).
                let r = i as f32 / (GUESS_ROWS - 1) as f32;
                let cdf =
                    SlopeCdf::new(((1.0 - r) / ((1.0 - r) * (1.0 - r) + r * r).sqrt()).max(1e-6));
                for (k, x) in row.iter_mut().enumerate() {
                    let tk = k as f32 / (GUESS_T - 1) as f32;
                    let u = (1.0 - tk * tk).clamp(1e-6, 1.0 - 1e-6);
                    *x = cdf.root(u);
                }
            }
            t
        });
        let fi = (self.row * (GUESS_ROWS - 1) as f32).min((GUESS_ROWS - 1) as f32);
        let fk = ((1.0 - u).max(0.0).sqrt() * (GUESS_T - 1) as f32).min((GUESS_T - 1) as f32);
        let (i0, k0) = (
            (fi as usize).min(GUESS_ROWS - 2),
            (fk as usize).min(GUESS_T - 2),
        );
        let (a, b) = (fi - i0 as f32, fk - k0 as f32);
        let row = |i: usize| table[i][k0] * (1.0 - b) + table[i][k0 + 1] * b;
        row(i0) * (1.0 - a) + row(i0 + 1) * a
    }
}

/// Rows of [`SlopeCdf::guess`]'s table (`SlopeCdf::row` from 0 to 1).
const GUESS_ROWS: usize = 33;
/// Columns (√(1 − u) from 0 to 1: X behaves as x_max − k√(1 − u) near u = 1, so it is close to
/// linear in this coordinate there).
const GUESS_T: usize = 65;

/// Complementary error function, fractional error < 1.2e-7 everywhere (the Chebyshev fit
/// `erfcc` of Numerical Recipes, §6.2).
#[inline]
#[allow(clippy::excessive_precision)]
pub fn erfc(x: f32) -> f32 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -1.265_512_2
        + t * (1.000_023_7
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * exp_or_zero(-z * z + poly);
    if x >= 0.0 { r } else { 2.0 - r }
}

/// `exp(a)`, with the arguments whose f32 result is exactly 0 answered without the call: libm's
/// `expf` takes a slow path for them (an underflow exception raised, `errno` set), which was 1 %
/// of a Beckmann scene's time: D and Λ underflow at grazing slopes, the visible-normal
/// sampling's `erf(cot θ)` and `exp(−cot² θ)` near normal incidence. Below −104 the exact value
/// is under half the least subnormal (e⁻¹⁰⁴ ≈ 6.8e−46), so 0 is what `expf` rounds it to: the
/// same results bit for bit.
#[inline(always)]
fn exp_or_zero(a: f32) -> f32 {
    if a < -104.0 { 0.0 } else { a.exp() }
}

/// Error function (absolute error ~1e-7).
#[inline]
pub fn erf(x: f32) -> f32 {
    1.0 - erfc(x)
}

/// Inverse error function on (−1, 1): Giles 2010, "Approximating the erfinv function" (single
/// precision branch), ±∞ at ±1.
#[inline]
#[allow(clippy::excessive_precision)]
pub fn erfinv(x: f32) -> f32 {
    let w = -((1.0 - x) * (1.0 + x)).ln();
    let p = if w < 5.0 {
        let w = w - 2.5;
        let mut p = 2.810_226_4e-8;
        p = 3.432_739_4e-7 + p * w;
        p = -3.523_387_7e-6 + p * w;
        p = -4.391_506_5e-6 + p * w;
        p = 0.000_218_580_87 + p * w;
        p = -0.001_253_725 + p * w;
        p = -0.004_177_681_6 + p * w;
        p = 0.246_640_73 + p * w;
        1.501_409_4 + p * w
    } else {
        let w = w.sqrt() - 3.0;
        let mut p = -0.000_200_214_26;
        p = 0.000_100_950_56 + p * w;
        p = 0.001_349_343_2 + p * w;
        p = -0.003_673_428_4 + p * w;
        p = 0.005_739_507_7 + p * w;
        p = -0.007_622_461 + p * w;
        p = 0.009_438_870_5 + p * w;
        p = 1.001_674_1 + p * w;
        2.832_976_8 + p * w
    };
    p * x
}

/// Mitsuba's sampling-roughness widening for rough dielectrics without visible-normal sampling
/// (Walter et al. 2007, §5.3): α is scaled by 1.2 − 0.2·√|cos θi|.
#[inline]
pub fn walter_sampling_scale(cos_theta_i: f32) -> f32 {
    1.2 - 0.2 * cos_theta_i.abs().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;

    #[test]
    fn exp_or_zero_is_exp_bit_for_bit() {
        // Every f32 from −120 to −80 (where expf goes subnormal, then 0), and some beyond.
        let (lo, hi) = ((-80.0f32).to_bits(), (-120.0f32).to_bits());
        let mut zeros = 0;
        for b in lo..=hi {
            let a = f32::from_bits(b);
            assert_eq!(exp_or_zero(a).to_bits(), a.exp().to_bits(), "{a}");
            zeros += (a.exp() == 0.0) as u32;
        }
        assert!(
            zeros > 0 && zeros < hi - lo,
            "the sweep crosses the underflow"
        );
        for a in [f32::NEG_INFINITY, -1e30, -104.0, 0.0, 1.0, f32::NAN] {
            assert_eq!(exp_or_zero(a).to_bits(), a.exp().to_bits(), "{a}");
        }
    }

    #[test]
    fn erf_family_matches_reference_values() {
        // erf(0.5) = 0.5204998778, erf(1) = 0.8427007929, erf(2) = 0.9953222650,
        // erfc(3) = 2.209049700e-5.
        assert!((erf(0.5) - 0.520_499_9).abs() < 2e-7);
        assert!((erf(1.0) - 0.842_700_8).abs() < 2e-7);
        assert!((erf(-2.0) + 0.995_322_3).abs() < 2e-7);
        assert!((erfc(3.0) / 2.209_049_7e-5 - 1.0).abs() < 1e-5);
        for i in -99..100 {
            let x = i as f32 / 100.0;
            let y = erfinv(x);
            assert!((erf(y) - x).abs() < 5e-7, "{x}: {}", erf(y));
        }
        assert_eq!(erfinv(0.0), 0.0);
    }

    #[test]
    fn rational_g1_is_close_to_exact_smith() {
        let beck = Microfacet::new(MicrofacetDistribution::Beckmann, 0.3, 0.3);
        let ggx = Microfacet::new(MicrofacetDistribution::Ggx, 0.3, 0.3);
        let mut worst = 0.0f32;
        for i in 1..90 {
            let t = i as f32 * PI / 180.0;
            let v = Vec3::new(t.sin(), 0.0, t.cos());
            let (a, e) = (beck.g1(v, Vec3::Z), beck.g1_exact(v));
            worst = worst.max((a / e - 1.0).abs());
            assert!((ggx.g1(v, Vec3::Z) - ggx.g1_exact(v)).abs() < 1e-6);
        }
        // Walter et al. quote < 0.35 % for the approximation.
        assert!(worst < 4e-3 && worst > 1e-5, "{worst}");
    }

    /// ∫ D(m) cos θm dω = 1 and ∫ G1(wi, m) max(0, wi·m) D(m) dω = cos θi: the projected area of
    /// the microsurface equals that of the macrosurface, with exact G1 (midpoint rule in (θ, φ)).
    #[test]
    fn distributions_are_normalised() {
        for kind in [
            MicrofacetDistribution::Beckmann,
            MicrofacetDistribution::Ggx,
        ] {
            for (au, av) in [(0.1, 0.1), (0.5, 0.5), (0.2, 0.6)] {
                let d = Microfacet::new(kind, au, av);
                let wi = Vec3::new(0.6, 0.3, 0.742_6).normalize();
                let (nt, np) = (2000, 400);
                let (mut norm, mut proj) = (0.0f64, 0.0f64);
                for i in 0..nt {
                    // θ stretched towards 0 (t²) to resolve narrow lobes.
                    let t = (i as f64 + 0.5) / nt as f64;
                    let theta = t * t * std::f64::consts::FRAC_PI_2;
                    let dtheta = 2.0 * t * std::f64::consts::FRAC_PI_2 / nt as f64;
                    for j in 0..np {
                        let phi = (j as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
                        let m = Vec3::new(
                            (theta.sin() * phi.cos()) as f32,
                            (theta.sin() * phi.sin()) as f32,
                            theta.cos() as f32,
                        );
                        let dw = theta.sin() * dtheta * 2.0 * std::f64::consts::PI / np as f64;
                        norm += (d.d(m) * m.z) as f64 * dw;
                        proj += (d.d(m) * wi.dot(m).max(0.0)) as f64 * dw;
                    }
                }
                assert!((norm - 1.0).abs() < 2e-3, "{kind:?} {au} {av}: {norm}");
                let g1 = d.g1_exact(wi) as f64;
                assert!(
                    (proj * g1 / wi.z as f64 - 1.0).abs() < 2e-3,
                    "{kind:?}: {proj}"
                );
            }
        }
    }

    #[test]
    fn sampled_normals_are_valid() {
        let mut rng = Rng::from_u64(7);
        for kind in [
            MicrofacetDistribution::Beckmann,
            MicrofacetDistribution::Ggx,
        ] {
            let d = Microfacet::new(kind, 0.3, 0.05);
            for wi in [Vec3::Z, Vec3::new(0.99, 0.0, 0.141).normalize()] {
                for visible in [true, false] {
                    for _ in 0..10_000 {
                        let (m, pdf) = d.sample(wi, rng.next_2d(), visible);
                        assert!(pdf > 0.0 && pdf.is_finite(), "{kind:?} {visible} {m}");
                        assert!((m.length() - 1.0).abs() < 1e-4 && m.z > 0.0);
                        if visible {
                            assert!(wi.dot(m) >= 0.0);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn beckmann_guess_is_near_the_root_so_few_newton_steps_follow() {
        // The table's guess against the root reached from the grazing guess with many steps, at
        // random angles and numbers (the ends of u included): within 2e-3, the sampler's steps
        // from it at least as close to that root as the old guess's, and about two on average.
        let mut rng = Rng::from_u64(11);
        let (mut worst, mut steps) = (0.0f32, 0u32);
        let n = 20_000;
        for i in 0..n {
            let c = match i % 100 {
                0 => 1e-4,
                1 => 1.0,
                _ => rng.next_1d().max(1e-4),
            };
            let u = match i % 50 {
                0 => 1e-6,
                1 => 1.0 - 1e-6,
                _ => rng.next_1d().clamp(1e-6, 1.0 - 1e-6),
            };
            let cdf = SlopeCdf::new(c);
            let root = cdf.root(u);
            let guess = cdf.guess(u);
            if cdf.guess_from_table(u) {
                worst = worst.max((guess - root).abs());
            }
            let mut x = guess;
            for k in 1..=5 {
                let next = cdf.newton(u, x, 1, 0.0);
                let done = (next - x).abs() < 1e-5;
                x = next;
                if done || k == 5 {
                    steps += k;
                    break;
                }
            }
            // As close to the root as the steps from the grazing guess got, within the stopping
            // rule's own tolerance (a step under 1e-5: near u = 1, where C' vanishes at the
            // root, Newton's steps shrink only linearly and either start may stop that short).
            let x = cdf.newton(u, guess, 5, 1e-5);
            let old = cdf.newton(u, cdf.grazing_guess(u), 5, 1e-5);
            assert!(
                (x - root).abs() <= (old - root).abs() + 1e-5,
                "cos {c} u {u}: {x} against {root} (from the grazing guess {old})"
            );
        }
        assert!(worst < 2e-3, "guess off by {worst}");
        // 1.97 here; 3.08 from the grazing guess on the same numbers.
        assert!(
            steps as f32 / (n as f32) < 2.2,
            "{} steps a sample",
            steps as f32 / n as f32
        );
    }
}
