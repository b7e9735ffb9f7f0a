//! Our own fit of the Jakob & Hanika 2019 coefficient table ("A Low-Dimensional Function Space
//! for Efficient Spectral Upsampling", EG 2019), under exactly the conditions of the
//! `rgb2spec_opt` that built Mitsuba 3.9.1's `srgb.coeff` (rgb2spec commit f13d570), so that the
//! two tables agree bit for bit (`tools/check_rgb2spec.py` compares them):
//!
//! - **Colorimetry.** sRGB primaries, CIE 1931 2° x̄ȳz̄ and illuminant D65 at 5 nm over 360–830 nm,
//!   linearly interpolated in `f64`; D65 is divided by 10566.864005283874576 so that its Y is 1.
//!   A candidate spectrum `S` is a *reflectance under D65*: its colour is
//!   `rgb = M_XYZ→sRGB ∫ x̄ȳz̄(λ) D65(λ) S(λ) dλ`, so `S ≡ 1` gives rgb ≈ (1, 1, 1).
//! - **Quadrature.** Simpson's 3/8 rule on 283 = 3·94 + 1 points (three per 5 nm cell), the
//!   per-point `M·x̄ȳz̄·D65·w` folded into `f32` tables in `f64`, padded with zeros to 288.
//! - **Objective.** CIELAB difference (relative to the D65 white point of the same quadrature)
//!   between target and candidate, polynomial on normalised wavelength `t = (λ − 360)/470`.
//! - **Solver.** Levenberg–Marquardt in `f32` with the analytic Jacobian (Mitsuba replaced the
//!   paper's Gauss–Newton with finite differences by this in 2026): ≤ 15 iterations, stop when
//!   the squared residual ≤ 1e-12 or when no damped step (≤ 10 tries; damping starts at 1e-3,
//!   ×10 on failure, ×½ down to 1e-12 on success, give up above 1e12) lowers it.
//! - **Grid and walk.** Block `l` (largest component), `x = i/63`, `y = j/63`, brightness
//!   `b = smoothstep(smoothstep(k/63))`; for each `(l, j, i)` start from c = 0 at `k = res/5` and
//!   walk up to `k = 63`, then restart from 0 at `k = res/5` and walk down to 0, each fit
//!   starting from the previous solution.
//! - **Output.** The `t`-polynomial is rewritten for λ in nm in `f64`, then stored as `f32`.
//!
//! # Why every multiply-add is spelled out
//!
//! In `f32` the solver stops at the rounding-noise floor of the CIELAB residual, so the last
//! ~20 bits of each coefficient depend on the exact sequence of roundings. Mitsuba's wheel was
//! built by GCC 14 with `-O3 -march=haswell -ffp-contract=fast` (Mitsuba's build defaults for
//! PyPI binaries), which fuses most `a·b + c` into FMAs and reorders a few sums; its `cbrtf` is
//! glibc's. A plain transcription therefore agrees with Mitsuba only to a median of ~13 ulps
//! (2% of entries exact). The code below reproduces that build's evaluation order — every fused operation is an
//! explicit `mul_add`, every unfused one a separate `*` and `+` (Rust never contracts on its
//! own), sums run sequentially in index order — and [`cbrt_libm`] reproduces glibc's `cbrtf`.
//! The result is identical to Mitsuba 3.9.1's `srgb.coeff` in every one of its 2.36 M
//! coefficients. The evaluation order of each function is noted where it applies.

// Constants are kept as the reference writes them; index loops mirror its summation order.
#![allow(clippy::excessive_precision, clippy::needless_range_loop)]

use rayon::prelude::*;

use neumann::spectrum::cie::{CIE_D65, CIE_SAMPLES, CIE1931_XYZ, XYZ_TO_SRGB_F64};
use neumann::spectrum::rgb2spec::Rgb2Spec;

/// Linear sRGB → XYZ in `f64` (rows; the values of the renderer's `cie::SRGB_TO_XYZ`), the fit's
/// reference data (`srgb_to_xyz` there).
const SRGB_TO_XYZ_F64: [[f64; 3]; 3] = [
    [0.412453, 0.357580, 0.180423],
    [0.212671, 0.715160, 0.072169],
    [0.019334, 0.119193, 0.950227],
];

/// Fine quadrature points: three per 5 nm cell plus one.
pub const FINE_SAMPLES: usize = (CIE_SAMPLES - 1) * 3 + 1;
/// Padded to a multiple of 16 with zero weights (they add exact zeros to every sum).
pub const FINE_SAMPLES_PAD: usize = FINE_SAMPLES.div_ceil(16) * 16;

/// `D65 / D65_LUMINANCE` has unit Y in the fit's data (the constant of the fit's `cie1931.h`).
const D65_LUMINANCE: f64 = 10566.864005283874576;

/// LM iteration limit per fit.
pub const MAX_ITERATIONS: usize = 15;

/// `3t² − 2t³` in `f32`, as `(t·t)·(3 − 2t)` with `3 − 2t` fused.
#[inline]
pub fn smoothstep(t: f32) -> f32 {
    (t * t) * (-2.0f32).mul_add(t, 3.0)
}

/// The brightness axis of a table of resolution `res`: `smoothstep(smoothstep(k / (res − 1)))`.
pub fn brightness_axis(res: usize) -> Vec<f32> {
    (0..res)
        .map(|k| smoothstep(smoothstep(k as f32 / (res - 1) as f32)))
        .collect()
}

/// Linear interpolation in a 5 nm table in `f64`, clamped to the end cells.
fn interp(value: impl Fn(usize) -> f64, lambda: f64) -> f64 {
    let x = (lambda - 360.0) * ((CIE_SAMPLES - 1) as f64 / (830.0 - 360.0));
    let i = (x as i64).clamp(0, CIE_SAMPLES as i64 - 2) as usize;
    let w = x - i as f64;
    (1.0 - w) * value(i) + w * value(i + 1)
}

/// Rewrite `c0 t² + c1 t + c2`, `t = (λ − 360)/470`, as a polynomial in λ (nm): in `f64`, then
/// rounded to `f32`. With `o = 360`, `s = 1/470`, `k = o·s`:
/// `(c0 s², c1 s − 2 c0 o s², c2 − c1 o s + c0 k²)`, fused as the reference build does.
#[inline(always)]
pub fn coeffs_to_nm(c: [f32; 3]) -> [f32; 3] {
    let (a, b, cc) = (c[0] as f64, c[1] as f64, c[2] as f64);
    let o = 360.0f64;
    let s = 1.0 / (830.0f64 - 360.0);
    let s2 = s * s;
    let k = o * s;
    [
        (a * s2) as f32,
        b.mul_add(s, -((2.0 * a * o) * s2)) as f32,
        (a * k).mul_add(k, (-(b * o)).mul_add(s, cc)) as f32,
    ]
}

/// The cube root as glibc's `cbrtf` computes it (all versions before 2.41; Mitsuba's table
/// was built against glibc 2.28). It is accurate to 1 ulp but not correctly rounded, and
/// Rust's `f32::cbrt` (correctly rounded) differs from it on ~11% of inputs. Method: write
/// x = m·2^e with m ∈ [½, 1); seed u ≈ ∛m with a quadratic in `f64`, rounded to `f32`; one
/// Halley step `u (u³ + 2m) / (2u³ + m)` in `f64` with u³ in `f32`, times ∛2^(e mod 3),
/// rounded to `f32`; then times 2^(e div 3) (C's truncating `%` and `/`). Checked bit for bit
/// against glibc 2.36 on every 7th float of [1e-3, 4). Only positive normal inputs occur here;
/// anything else falls back to `f32::cbrt`.
pub fn cbrt_libm(x: f32) -> f32 {
    if !(x.is_normal() && x > 0.0) {
        return x.cbrt();
    }
    const CBRT2: f64 = 1.2599210498948731648;
    const CBRT4: f64 = 1.5874010519681994748;
    const FACTOR: [f64; 5] = [1.0 / CBRT4, 1.0 / CBRT2, 1.0, CBRT2, CBRT4];
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 126;
    let m = f32::from_bits((bits & 0x007f_ffff) | (126 << 23)) as f64;
    let u = (0.492659620528969547 + (0.697570460207922770 - 0.191502161678719066 * m) * m) as f32;
    let u3 = u * u * u;
    let y = (u as f64 * (u3 as f64 + 2.0 * m) / (2.0 * u3 as f64 + m)
        * FACTOR[(2 + e % 3) as usize]) as f32;
    y * f32::from_bits(((127 + e / 3) as u32) << 23)
}

/// `6/29` and the CIE f(t) pieces, as `f32` constants (the reference folds them in `f32`).
const LAB_D: f32 = (6.0f64 / 29.0) as f32;
const LAB_D3: f32 = LAB_D * LAB_D * LAB_D;
const LAB_3D2: f32 = LAB_D * LAB_D * 3.0;
const LAB_4_29: f32 = (4.0f64 / 29.0) as f32;
const THIRD: f32 = (1.0f64 / 3.0) as f32;

/// CIE f(t) of the L*a*b* transform.
#[inline(always)]
fn lab_f(t: f32) -> f32 {
    if t > LAB_D3 {
        cbrt_libm(t)
    } else {
        t / LAB_3D2 + LAB_4_29
    }
}

/// The fit's forward model: quadrature tables for one colour space (sRGB / D65 here).
#[derive(Clone, Debug)]
pub struct FitModel {
    /// Normalised wavelength `t` of each fine point (padding: t of λ = 0, weight 0).
    t: [f32; FINE_SAMPLES_PAD],
    /// `M_XYZ→RGB · x̄ȳz̄ · D65 · w` per fine point and channel.
    rgb_tbl: [[f32; FINE_SAMPLES_PAD]; 3],
    /// Rows of `M_RGB→XYZ`.
    m: [[f32; 3]; 3],
    /// XYZ of `S ≡ 1` (D65's white point, Y = 1).
    white: [f32; 3],
}

impl FitModel {
    /// sRGB primaries, CIE 1931 2°, D65 (Mitsuba's `srgb.coeff`).
    pub fn srgb() -> Self {
        let n = FINE_SAMPLES;
        let h = (830.0f64 - 360.0) / (n - 1) as f64;
        let mut lambda = [0.0f32; FINE_SAMPLES_PAD];
        let mut rgb_tbl = [[0.0f32; FINE_SAMPLES_PAD]; 3];
        let mut white = [0.0f64; 3];
        for i in 0..n {
            let l = (i as f64).mul_add(h, 360.0);
            let xyz = [0, 1, 2].map(|c| interp(|k| CIE1931_XYZ[k][c], l));
            let illum = interp(|k| CIE_D65[k] / D65_LUMINANCE, l);
            // Simpson 3/8: 1, 3, 3, 2, 3, 3, 2, …, 3, 3, 1 times 3h/8.
            let w = 3.0 / 8.0
                * h
                * match i {
                    0 => 1.0,
                    _ if i == n - 1 => 1.0,
                    _ if (i - 1) % 3 == 2 => 2.0,
                    _ => 3.0,
                };
            lambda[i] = l as f32;
            for (k, row) in XYZ_TO_SRGB_F64.iter().enumerate() {
                let mut acc = 0.0f64;
                for j in 0..3 {
                    acc += row[j] * xyz[j] * illum * w;
                }
                rgb_tbl[k][i] = acc as f32;
            }
            for c in 0..3 {
                white[c] += xyz[c] * illum * w;
            }
        }
        let (lo, inv) = (360.0f32, (1.0f64 / (830.0 - 360.0)) as f32);
        Self {
            t: lambda.map(|l| (l - lo) * inv),
            rgb_tbl,
            m: SRGB_TO_XYZ_F64.map(|r| r.map(|v| v as f32)),
            white: white.map(|v| v as f32),
        }
    }

    #[cfg(test)]
    /// Normalised wavelengths of the fine grid (including padding).
    pub fn fine_t(&self) -> &[f32; FINE_SAMPLES_PAD] {
        &self.t
    }

    #[cfg(test)]
    /// Per-point RGB weights of the fine grid (including zero padding).
    pub fn rgb_table(&self) -> &[[f32; FINE_SAMPLES_PAD]; 3] {
        &self.rgb_tbl
    }

    #[cfg(test)]
    pub fn whitepoint(&self) -> [f32; 3] {
        self.white
    }

    /// CIELAB of an RGB colour relative to the fit's white point (the reference's `cie_lab`:
    /// `X = fma(p2, m02, p0 m00 + p1 m01)`, `L* = fma(116, f(Y), −16)`).
    #[inline(always)]
    pub fn lab(&self, p: [f32; 3]) -> [f32; 3] {
        #[inline(always)]
        fn row(p: [f32; 3], m: [f32; 3]) -> f32 {
            p[2].mul_add(m[2], p[0] * m[0] + p[1] * m[1])
        }
        let (m, w) = (&self.m, &self.white);
        let f = [
            lab_f(row(p, m[0]) / w[0]),
            lab_f(row(p, m[1]) / w[1]),
            lab_f(row(p, m[2]) / w[2]),
        ];
        [
            f[1].mul_add(116.0, -16.0),
            (f[0] - f[1]) * 500.0,
            (f[1] - f[2]) * 200.0,
        ]
    }

    /// CIELAB and its Jacobian with respect to the RGB input (the reference's `cie_lab_jac`,
    /// where both matrix products are fully fused in index order).
    #[inline(always)]
    fn lab_jac(&self, p: [f32; 3]) -> ([f32; 3], [[f32; 3]; 3]) {
        let m = &self.m;
        let wn = self.white;
        let xyz = [dot3(p, m[0]), dot3(p, m[1]), dot3(p, m[2])];
        let mut f = [0.0f32; 3];
        let mut g = [0.0f32; 3]; // f'(t) / w_n
        for k in 0..3 {
            let t = xyz[k] / wn[k];
            if t > LAB_D3 {
                let cr = cbrt_libm(t);
                f[k] = cr;
                g[k] = THIRD / ((cr * cr) * wn[k]);
            } else {
                f[k] = t / LAB_3D2 + LAB_4_29;
                g[k] = 1.0 / (LAB_3D2 * wn[k]);
            }
        }
        let lab = [
            f[1].mul_add(116.0, -16.0),
            (f[0] - f[1]) * 500.0,
            (f[1] - f[2]) * 200.0,
        ];
        // d Lab / d XYZ, then times d XYZ / d RGB.
        let dl = [
            [0.0, 116.0 * g[1], 0.0],
            [500.0 * g[0], -500.0 * g[1], 0.0],
            [0.0, 200.0 * g[1], -200.0 * g[2]],
        ];
        let mut jac = [[0.0f32; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                jac[a][b] = dot3(dl[a], [m[0][b], m[1][b], m[2][b]]);
            }
        }
        (lab, jac)
    }

    /// RGB of the sigmoid spectrum with `t`-coefficients `c`, in `f32` as the fit's
    /// residual-only pass computes it (`s = (x/2)/√(fma(x, x, 1)) + ½`, sums fused).
    #[inline(always)]
    pub fn spectrum_to_rgb(&self, c: [f32; 3]) -> [f32; 3] {
        let mut out = [0.0f32; 3];
        for i in 0..FINE_SAMPLES_PAD {
            let t = self.t[i];
            let x = c[0].mul_add(t, c[1]).mul_add(t, c[2]);
            let s = (x * 0.5) / x.mul_add(x, 1.0).sqrt() + 0.5;
            for j in 0..3 {
                out[j] = self.rgb_tbl[j][i].mul_add(s, out[j]);
            }
        }
        out
    }

    /// RGB, in `f64`, of a spectrum given by *nm* coefficients (as stored in a table) evaluated
    /// with the renderer's `eval_sigmoid` and integrated with the fit's quadrature: what the
    /// fit promised for that entry (the tests hold the renderer's table to it).
    #[cfg(test)]
    pub fn spectrum_to_rgb_nm(&self, c_nm: [f32; 3]) -> [f64; 3] {
        let mut acc = [0.0f64; 3];
        let h = (830.0f64 - 360.0) / (FINE_SAMPLES - 1) as f64;
        for i in 0..FINE_SAMPLES {
            let l = (360.0 + i as f64 * h) as f32;
            let s = neumann::spectrum::rgb2spec::eval_sigmoid(c_nm, l) as f64;
            for (j, a) in acc.iter_mut().enumerate() {
                *a += self.rgb_tbl[j][i] as f64 * s;
            }
        }
        acc
    }

    /// Lab(target) − Lab(model(c)).
    #[inline(always)]
    pub fn residual(&self, c: [f32; 3], target: [f32; 3]) -> [f32; 3] {
        let out = self.lab(self.spectrum_to_rgb(c));
        let want = self.lab(target);
        [want[0] - out[0], want[1] - out[1], want[2] - out[2]]
    }

    /// The residual and its Jacobian d residual / d c, from one pass over the fine grid.
    /// There the reference computes `q = 1/√(fma(x, x, 1))`, `s = fma(x, q, 1)·½`,
    /// `s' = (q·½)(q·q)`, and the chain rule as
    /// `−fma(L[a][2], D[2][b], fma(L[a][0], D[0][b], L[a][1]·D[1][b]))`.
    #[inline(always)]
    pub fn residual_jac(&self, c: [f32; 3], target: [f32; 3]) -> ([f32; 3], [[f32; 3]; 3]) {
        let mut out = [0.0f32; 3];
        let mut d = [[0.0f32; 3]; 3]; // d out[j] / d c[a]
        for i in 0..FINE_SAMPLES_PAD {
            let t = self.t[i];
            let x = c[0].mul_add(t, c[1]).mul_add(t, c[2]);
            let t2 = t * t;
            let q = 1.0 / x.mul_add(x, 1.0).sqrt();
            let s = x.mul_add(q, 1.0) * 0.5;
            let sp = (q * 0.5) * (q * q);
            for j in 0..3 {
                let w = self.rgb_tbl[j][i];
                out[j] = s.mul_add(w, out[j]);
                let wsp = sp * w;
                d[j][0] = t2.mul_add(wsp, d[j][0]);
                d[j][1] = t.mul_add(wsp, d[j][1]);
                d[j][2] += wsp;
            }
        }
        let (out_lab, l) = self.lab_jac(out);
        let want = self.lab(target);
        let res = [
            want[0] - out_lab[0],
            want[1] - out_lab[1],
            want[2] - out_lab[2],
        ];
        let mut jac = [[0.0f32; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                jac[a][b] = -l[a][2].mul_add(d[2][b], l[a][0].mul_add(d[0][b], l[a][1] * d[1][b]));
            }
        }
        (res, jac)
    }

    #[cfg(test)]
    /// Levenberg–Marquardt from the start value in `c` (updated in place), at most
    /// [`MAX_ITERATIONS`] iterations as in the table; returns the final CIELAB residual norm.
    pub fn fit(&self, target: [f32; 3], c: &mut [f32; 3]) -> f32 {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports FMA, checked just above.
            return unsafe { self.fit_fma(target, c) };
        }
        self.fit_iter(target, c, MAX_ITERATIONS)
    }

    #[cfg(test)]
    /// [`FitModel::fit`] compiled with hardware FMA (see [`FitModel::fit_slice_fma`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    fn fit_fma(&self, target: [f32; 3], c: &mut [f32; 3]) -> f32 {
        self.fit_iter(target, c, MAX_ITERATIONS)
    }

    /// [`FitModel::fit`] with an explicit iteration limit.
    #[inline(always)]
    pub fn fit_iter(&self, target: [f32; 3], c: &mut [f32; 3], max_iter: usize) -> f32 {
        let (mut res, mut jac) = self.residual_jac(*c, target);
        let mut cost = sq(res);
        let mut damping = 1e-3f32;

        let mut iter = 0;
        while iter < max_iter && cost > 1e-12 {
            iter += 1;
            // Normal equations J^T J δ = J^T r, each sum fused in index order.
            let mut a = [[0.0f32; 3]; 3];
            let mut g = [0.0f32; 3];
            for p in 0..3 {
                let cp = [jac[0][p], jac[1][p], jac[2][p]];
                for q in 0..3 {
                    a[p][q] = dot3(cp, [jac[0][q], jac[1][q], jac[2][q]]);
                }
                g[p] = dot3(cp, res);
            }

            let mut accepted = false;
            for _ in 0..10 {
                let mut m = a;
                for (k, row) in m.iter_mut().enumerate() {
                    row[k] += damping;
                }
                let Some(step) = solve3(m, g) else {
                    damping *= 10.0; // singular even when damped: damp harder
                    continue;
                };
                let trial = [c[0] - step[0], c[1] - step[1], c[2] - step[2]];
                let trial_cost = sq(self.residual(trial, target));
                if trial_cost < cost {
                    *c = trial;
                    cost = trial_cost;
                    damping = (damping * 0.5).max(1e-12);
                    accepted = true;
                    break;
                }
                damping *= 10.0;
                if damping > 1e12 {
                    break;
                }
            }
            if !accepted {
                break;
            }
            (res, jac) = self.residual_jac(*c, target);
        }
        cost.sqrt()
    }

    /// Fit the coefficients (λ in nm) of every node with `x = i/(res−1)`, `y = j/(res−1)` in block
    /// `l`, walking the brightness axis from `res/5` outward. Returns `[k·res + i] → coeffs`.
    pub fn fit_slice(&self, res: usize, scale: &[f32], l: usize, j: usize) -> Vec<[f32; 3]> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports FMA, checked just above.
            return unsafe { self.fit_slice_fma(res, scale, l, j) };
        }
        self.fit_slice_impl(res, scale, l, j)
    }

    /// [`FitModel::fit_slice`] compiled with hardware FMA. `mul_add` is exact either way (a
    /// software `fmaf` otherwise, ~10× slower), so this changes the speed, never a bit of the
    /// result. Everything below is `#[inline(always)]` and closure-free so that it is compiled
    /// into this function with the feature.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    fn fit_slice_fma(&self, res: usize, scale: &[f32], l: usize, j: usize) -> Vec<[f32; 3]> {
        self.fit_slice_impl(res, scale, l, j)
    }

    #[inline(always)]
    fn fit_slice_impl(&self, res: usize, scale: &[f32], l: usize, j: usize) -> Vec<[f32; 3]> {
        let mut out = vec![[0.0f32; 3]; res * res];
        let y = j as f32 / (res - 1) as f32;
        let start = res / 5;
        for i in 0..res {
            let x = i as f32 / (res - 1) as f32;
            // Up from `start`, then down from `start` again, each from c = 0 (the second fit
            // at `start` overwrites the first).
            let mut c = [0.0f32; 3];
            for step in 0..res + 1 {
                let k = if step < res - start {
                    start + step
                } else {
                    if step == res - start {
                        c = [0.0; 3];
                    }
                    res - step
                };
                let b = scale[k];
                let mut rgb = [0.0f32; 3];
                rgb[l] = b;
                rgb[(l + 1) % 3] = x * b;
                rgb[(l + 2) % 3] = y * b;
                self.fit_iter(rgb, &mut c, MAX_ITERATIONS);
                out[k * res + i] = coeffs_to_nm(c);
            }
        }
        out
    }
}

/// `u·v` summed in index order, fused: `fma(u2, v2, fma(u1, v1, u0·v0))`.
#[inline(always)]
fn dot3(u: [f32; 3], v: [f32; 3]) -> f32 {
    u[2].mul_add(v[2], u[1].mul_add(v[1], u[0] * v[0]))
}

/// Squared norm in the reference's order, which starts from the middle term:
/// `fma(r2, r2, fma(r0, r0, r1·r1))`.
#[inline(always)]
fn sq(r: [f32; 3]) -> f32 {
    r[2].mul_add(r[2], r[0].mul_add(r[0], r[1] * r[1]))
}

/// Solve the 3×3 system `m x = b` by LU decomposition with partial pivoting (Doolittle; a row
/// is swapped in when its |pivot| is strictly larger), every `a − l·u` fused; `None` when a
/// pivot is below 1e-30.
#[inline(always)]
fn solve3(mut m: [[f32; 3]; 3], b: [f32; 3]) -> Option<[f32; 3]> {
    const N: usize = 3;
    let mut perm = [0usize, 1, 2];
    for i in 0..N {
        let mut best = 0.0f32;
        let mut imax = i;
        for (k, row) in m.iter().enumerate().skip(i) {
            if row[i].abs() > best {
                best = row[i].abs();
                imax = k;
            }
        }
        if best < 1e-30 {
            return None;
        }
        if imax != i {
            perm.swap(i, imax);
            m.swap(i, imax);
        }
        for r in i + 1..N {
            m[r][i] /= m[i][i];
            for k in i + 1..N {
                m[r][k] = (-m[r][i]).mul_add(m[i][k], m[r][k]);
            }
        }
    }
    let mut x = [0.0f32; 3];
    for i in 0..N {
        x[i] = b[perm[i]];
        for k in 0..i {
            x[i] = (-m[i][k]).mul_add(x[k], x[i]);
        }
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            x[i] = (-m[i][k]).mul_add(x[k], x[i]);
        }
        x[i] /= m[i][i];
    }
    Some(x)
}

/// Fit the whole `3 · res³` table in parallel (rayon) over the `3 · res` (block, y) slices.
/// `progress` is called once per finished slice.
pub fn optimise(res: usize, progress: impl Fn() + Sync) -> Rgb2Spec {
    assert!(res >= 6, "resolution too small");
    let model = FitModel::srgb();
    let scale = brightness_axis(res);
    let slices: Vec<Vec<[f32; 3]>> = (0..3 * res)
        .into_par_iter()
        .map(|task| {
            let s = model.fit_slice(res, &scale, task / res, task % res);
            progress();
            s
        })
        .collect();
    let mut data = vec![0.0f32; 9 * res * res * res];
    for (task, slice) in slices.iter().enumerate() {
        let (l, j) = (task / res, task % res);
        for k in 0..res {
            for i in 0..res {
                let idx = ((l * res + k) * res + j) * res + i;
                data[3 * idx..3 * idx + 3].copy_from_slice(&slice[k * res + i]);
            }
        }
    }
    Rgb2Spec::new(res, scale, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadrature_and_white_point() {
        let m = FitModel::srgb();
        assert_eq!(FINE_SAMPLES, 283);
        assert_eq!(FINE_SAMPLES_PAD, 288);
        // D65 is normalised to unit luminance by the fit's own data; these are the white point
        // and first weights stored in Mitsuba's srgb.coeff forward-model block.
        let w = m.whitepoint();
        assert_eq!(w, [0.9504712, 1.0, 1.0886647]);
        assert_eq!(
            m.rgb_table()[0][0..3],
            [3.1103767e-7, 1.1966437e-6, 1.4695504e-6]
        );
        assert!(
            m.rgb_table()
                .iter()
                .all(|r| r[FINE_SAMPLES..].iter().all(|&v| v == 0.0))
        );
        // S ≡ ½ (all coefficients 0) gives half the white, sRGB ≈ (½, ½, ½).
        let half = m.spectrum_to_rgb([0.0, 0.0, 0.0]);
        for v in half {
            assert!((v - 0.5).abs() < 1e-3, "{half:?}");
        }
        assert!(m.fine_t()[0] == 0.0 && (m.fine_t()[FINE_SAMPLES - 1] - 1.0).abs() < 2e-7);
    }

    #[test]
    fn brightness_axis_matches_mitsuba() {
        let s = brightness_axis(64);
        assert_eq!(s[0], 0.0);
        assert_eq!(s[63], 1.0);
        // docs/conventions.md §3.6: scale[1] = 1.677e-6 (srgb.coeff holds 1.6770449e-6).
        assert_eq!(s[1], 1.6770449e-6);
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn cbrt_matches_glibc_algorithm() {
        // (x, glibc 2.36 cbrtf(x), correctly rounded ∛x): inputs where glibc is 1 ulp off.
        for (x, glibc, rounded) in [
            (0x3a8312cau32, 0x3dccccfdu32, 0x3dccccfcu32),
            (0x3c66f9ed, 0x3e775f05, 0x3e775f06),
            (0x3e805ee5, 0x3f216ce9, 0x3f216ce8),
            (0x407fffd0, 0x3fcb2fe9, 0x3fcb2fe8),
        ] {
            let x = f32::from_bits(x);
            assert_eq!(cbrt_libm(x).to_bits(), glibc, "{x}");
            assert_eq!(((x as f64).cbrt() as f32).to_bits(), rounded, "{x}");
        }
        for x in [1e-3f32, 0.0088, 0.2, 0.5, 1.0, 1.5, 3.9, 1e20, 3e-30] {
            let got = cbrt_libm(x) as f64;
            assert!(
                (got - (x as f64).cbrt()).abs() <= 1.5 * f32::EPSILON as f64 * got,
                "{x}"
            );
        }
        assert_eq!(cbrt_libm(8.0), 2.0);
        assert_eq!(cbrt_libm(0.0), 0.0);
    }

    #[test]
    fn nm_conversion_is_the_same_polynomial() {
        let c = [3.5f32, -2.25, 0.75];
        let n = coeffs_to_nm(c);
        for l in [360.0f64, 444.4, 555.5, 830.0] {
            let t = (l - 360.0) / 470.0;
            let a = (c[0] as f64 * t + c[1] as f64) * t + c[2] as f64;
            let b = (n[0] as f64 * l + n[1] as f64) * l + n[2] as f64;
            assert!((a - b).abs() < 1e-4, "{l}: {a} vs {b}");
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = FitModel::srgb();
        let target = [0.6, 0.3, 0.1];
        let c = [-1.5f32, 2.0, -0.5];
        let (r, j) = m.residual_jac(c, target);
        let r0 = m.residual(c, target);
        for k in 0..3 {
            assert!((r[k] - r0[k]).abs() < 1e-3 * r0[k].abs().max(1.0));
        }
        for b in 0..3 {
            let h = 1e-2f32;
            let mut cp = c;
            cp[b] += h;
            let mut cm = c;
            cm[b] -= h;
            let (rp, rm) = (m.residual(cp, target), m.residual(cm, target));
            for a in 0..3 {
                let fd = (rp[a] - rm[a]) / (2.0 * h);
                assert!(
                    (fd - j[a][b]).abs() < 2e-2 * j[a][b].abs().max(1.0),
                    "{a}{b}: {fd} vs {}",
                    j[a][b]
                );
            }
        }
    }

    #[test]
    fn lu_solves_with_pivoting() {
        let m = [[0.0f32, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x = [1.0f32, -2.0, 0.5];
        let b = [0, 1, 2].map(|r| (0..3).map(|k| m[r][k] * x[k]).sum::<f32>());
        let got = solve3(m, b).unwrap();
        for k in 0..3 {
            assert!((got[k] - x[k]).abs() < 1e-6, "{got:?}");
        }
        assert!(solve3([[0.0; 3]; 3], b).is_none());
    }

    #[test]
    fn fit_reaches_in_gamut_colours() {
        let m = FitModel::srgb();
        for target in [
            [0.8f32, 0.2, 0.1],
            [0.1, 0.5, 0.3],
            [0.05, 0.05, 0.6],
            [0.9, 0.9, 0.85],
        ] {
            let mut c = [0.0f32; 3];
            // Saturated colours need the walk from mid brightness, as the table does.
            for s in [0.25f32, 0.5, 0.75, 1.0] {
                m.fit(target.map(|v| v * s), &mut c);
            }
            let back = m.spectrum_to_rgb(c);
            for k in 0..3 {
                assert!((back[k] - target[k]).abs() < 1e-4, "{target:?} -> {back:?}");
            }
        }
    }

    #[test]
    fn slices_reproduce_mitsubas_table_bit_for_bit() {
        // Fit a few slices in full and compare with the embedded table, which
        // tools/check_rgb2spec.py verifies to equal Mitsuba 3.9.1's srgb.coeff exactly.
        let t = neumann::spectrum::rgb2spec::srgb();
        let res = t.res();
        let m = FitModel::srgb();
        let scale = brightness_axis(res);
        assert_eq!(scale, t.scale());
        for (l, j) in [(0usize, 0usize), (1, 37), (2, 63)] {
            let s = m.fit_slice(res, &scale, l, j);
            for k in 0..res {
                for i in 0..res {
                    let e = t.entry(l, k, j, i);
                    let got = s[k * res + i];
                    assert!(
                        got.iter().zip(&e).all(|(a, b)| a.to_bits() == b.to_bits()),
                        "block {l} y {j} k {k} x {i}: {got:?} vs {e:?}"
                    );
                }
            }
        }
    }

    // The renderer's table (`data/srgb.rgb2spec`, written by this fit) as the renderer fetches it,
    // against the fit's own forward model: S(λ) as a reflectance under D65 with unit luminance,
    // Simpson 3/8 on the fine grid.

    #[test]
    fn fetched_grid_nodes_reproduce_their_colours() {
        let t = neumann::spectrum::rgb2spec::srgb();
        let r = t.res();
        let m = FitModel::srgb();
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
            let back = m.spectrum_to_rgb_nm(t.fetch(rgb));
            for c in 0..3 {
                assert!(
                    (back[c] - rgb[c] as f64).abs() < 1e-4,
                    "{rgb:?} -> {back:?}"
                );
            }
        }
    }

    #[test]
    fn max_component_ties_go_to_later_index() {
        // (0.5, 0.5, 0.2): block 1 (green), x = b/g, y = r/g.
        let c = neumann::spectrum::rgb2spec::srgb().fetch([0.5, 0.5, 0.2]);
        let back = FitModel::srgb().spectrum_to_rgb_nm(c);
        assert!(
            (back[0] - 0.5).abs() < 1e-3
                && (back[1] - 0.5).abs() < 1e-3
                && (back[2] - 0.2).abs() < 1e-3
        );
    }

    #[test]
    fn round_trip_in_gamut() {
        // fetch → S(λ) → RGB must give the colour back.
        let t = neumann::spectrum::rgb2spec::srgb();
        let m = FitModel::srgb();
        let mut worst = 0.0f64;
        let n = 12;
        for r in 0..=n {
            for g in 0..=n {
                for b in 0..=n {
                    let rgb = [r, g, b].map(|v| v as f32 / n as f32);
                    let back = m.spectrum_to_rgb_nm(t.fetch(rgb));
                    for c in 0..3 {
                        worst = worst.max((back[c] - rgb[c] as f64).abs());
                    }
                }
            }
        }
        assert!(worst < 1e-3, "worst round-trip error {worst}");
    }

    #[test]
    fn unbounded_colours_reproduce_their_scaled_down_colour() {
        // (4, 2, 1) as 8 · S with S fitted to (0.5, 0.25, 0.125): S under the fit's conditions
        // gives the scaled-down colour, so the product is the colour.
        let neumann::spectrum::Spectrum::Rgb { coeffs, scale, .. } =
            neumann::spectrum::Spectrum::from_rgb_unbounded([4.0, 2.0, 1.0])
        else {
            panic!()
        };
        assert_eq!(scale, 8.0);
        let back = FitModel::srgb().spectrum_to_rgb_nm(coeffs);
        let want = [0.5, 0.25, 0.125];
        for c in 0..3 {
            assert!((back[c] - want[c]).abs() < 1e-3, "{back:?}");
        }
    }
}
