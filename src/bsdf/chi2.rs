//! Chi-square goodness-of-fit harness for direction samplers (test only), in the manner of
//! Mitsuba 3's `chi2.py`: a θ×φ grid on the sphere, expected counts from integrating `pdf()` over
//! every cell (Gauss–Legendre), a histogram of `sample()`, low-expectation cells pooled, and
//! Pearson's χ² turned into a p-value with the regularised incomplete gamma function. Samplers
//! that fail (`None`) are counted in an extra "no sample" category whose expectation is
//! 1 − ∫pdf, so a pdf that does not integrate to the sampler's success rate fails too.
//!
//! Significance: 0.01 over the whole suite, Bonferroni-corrected by [`CHI2_RUNS`].

use super::BsdfSample;
use crate::sampling::Rng;
use crate::spectrum::SampledSpectrum;
use glam::{Vec2, Vec3};
use std::f64::consts::PI;

/// Upper bound on the number of χ² runs in the whole test suite (Bonferroni correction).
pub const CHI2_RUNS: usize = 120;
/// Per-run rejection threshold for the p-value.
pub const SIGNIFICANCE: f64 = 0.01 / CHI2_RUNS as f64;
/// Cells expecting fewer samples than this are pooled.
const MIN_EXPECTED: f64 = 5.0;

#[derive(Clone, Copy, Debug)]
pub struct Chi2Config {
    pub n_theta: usize,
    pub n_phi: usize,
    pub samples: usize,
    /// Gauss–Legendre nodes per cell and dimension.
    pub quad: usize,
    pub seed: u64,
}

impl Default for Chi2Config {
    fn default() -> Self {
        Self {
            n_theta: 20,
            n_phi: 40,
            samples: 200_000,
            quad: 6,
            seed: 0x5eed,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Chi2Result {
    pub chi2: f64,
    pub dof: usize,
    pub p_value: f64,
    /// ∫ pdf over the sphere.
    pub integral: f64,
    /// Fraction of `sample` calls that returned a direction.
    pub success: f64,
    /// A sample landed in a cell whose expected count is 0.
    pub impossible: bool,
    /// The worst cells, for diagnosis: (θ index, φ index, observed, expected).
    pub worst: Vec<(usize, usize, f64, f64)>,
}

/// Incident directions of the suite: near-normal, 45° and 85° (grazing), at an azimuth of 30° so
/// that anisotropic lobes are not aligned with the grid; mirrored below the surface too when
/// `with_internal` (two-sided BSDFs seen from inside).
pub fn incident_directions(with_internal: bool) -> Vec<Vec3> {
    let mut v = Vec::new();
    for theta in [2.0f32, 45.0, 85.0] {
        let (t, p) = (theta.to_radians(), 30f32.to_radians());
        let w = Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
        v.push(w);
        if with_internal {
            v.push(Vec3::new(w.x, w.y, -w.z));
        }
    }
    v
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on the Legendre recurrence).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            dp = n as f64 * (x * pn - p0) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

#[inline]
fn direction(theta: f64, phi: f64) -> Vec3 {
    let s = theta.sin();
    Vec3::new(
        (s * phi.cos()) as f32,
        (s * phi.sin()) as f32,
        theta.cos() as f32,
    )
}

/// Gauss–Legendre estimate of ∫ f(θ, φ) sin θ dθ dφ over [t0, t1] × [p0, p1].
fn gl_rect(gl: &[(f64, f64)], f: &impl Fn(Vec3) -> f64, t0: f64, t1: f64, p0: f64, p1: f64) -> f64 {
    let (dt, dp) = (t1 - t0, p1 - p0);
    let mut s = 0.0;
    for &(xt, wt) in gl {
        let theta = t0 + 0.5 * dt * (xt + 1.0);
        let st = theta.sin();
        for &(xp, wp) in gl {
            let phi = p0 + 0.5 * dp * (xp + 1.0);
            s += wt * wp * st * f(direction(theta, phi));
        }
    }
    s * 0.25 * dt * dp
}

/// Adaptive quadrature: accept the 2×2-subdivided estimate when it agrees with the coarse one
/// to `tol`, else recurse with half the tolerance per quarter (narrow lobes of α = 0.05 are far
/// smaller than a cell; a total-internal-reflection edge has an infinite derivative).
fn adaptive_rect(
    gl: &[(f64, f64)],
    f: &impl Fn(Vec3) -> f64,
    (t0, t1, p0, p1): (f64, f64, f64, f64),
    coarse: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let (tm, pm) = (0.5 * (t0 + t1), 0.5 * (p0 + p1));
    let quads = [
        (t0, tm, p0, pm),
        (t0, tm, pm, p1),
        (tm, t1, p0, pm),
        (tm, t1, pm, p1),
    ];
    let parts = quads.map(|(a, b, c, d)| gl_rect(gl, f, a, b, c, d));
    let fine: f64 = parts.iter().sum();
    if depth == 0 || (fine - coarse).abs() <= tol {
        return fine;
    }
    quads
        .iter()
        .zip(parts)
        .map(|(&q, c)| adaptive_rect(gl, f, q, c, 0.5 * tol, depth - 1))
        .sum()
}

/// ∫ over each cell of an `n_theta`×`n_phi` grid (θ ∈ [0, π], φ ∈ [−π, π]) of `f(ω) dω`,
/// adaptively refined until the error of the cell's expected count out of `n` samples is about
/// 0.01 + 0.001·√count: far below its Poisson noise √count, and, summed over all cells, below
/// the noise of the "no sample" category that collects the remainder.
pub fn integrate_cells(
    n_theta: usize,
    n_phi: usize,
    quad: usize,
    n: f64,
    f: impl Fn(Vec3) -> f64,
) -> Vec<f64> {
    let gl = gauss_legendre(quad);
    let (dt, dp) = (PI / n_theta as f64, 2.0 * PI / n_phi as f64);
    let mut cells = vec![0.0; n_theta * n_phi];
    for i in 0..n_theta {
        for j in 0..n_phi {
            let (t0, p0) = (i as f64 * dt, -PI + j as f64 * dp);
            let rect = (t0, t0 + dt, p0, p0 + dp);
            let coarse = gl_rect(&gl, &f, rect.0, rect.1, rect.2, rect.3);
            let tol = (1e-2 + 1e-3 * (coarse.abs() * n).sqrt()) / n;
            cells[i * n_phi + j] = adaptive_rect(&gl, &f, rect, coarse, tol, 6);
        }
    }
    cells
}

/// ∫ f dω over the sphere (adaptive, absolute error ~1e-7).
pub fn integrate_sphere(f: impl Fn(Vec3) -> f64) -> f64 {
    integrate_cells(30, 60, 6, 1e10, f).iter().sum()
}

#[inline]
fn cell_of(w: Vec3, n_theta: usize, n_phi: usize) -> usize {
    use std::f32::consts::PI;
    let w = w.normalize();
    let theta = w.z.clamp(-1.0, 1.0).acos();
    let phi = w.y.atan2(w.x);
    let i = ((theta / PI * n_theta as f32) as usize).min(n_theta - 1);
    let j = (((phi + PI) / (2.0 * PI) * n_phi as f32) as usize).min(n_phi - 1);
    i * n_phi + j
}

/// Run the test: `sample` draws one direction (or fails) from the random source; `pdf` is its
/// claimed solid-angle density.
pub fn chi2_test(
    cfg: &Chi2Config,
    mut sample: impl FnMut(&mut Rng) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f32,
) -> Chi2Result {
    let (nt, np) = (cfg.n_theta, cfg.n_phi);
    let n = cfg.samples as f64;
    let t0 = std::time::Instant::now();
    let expected: Vec<f64> = integrate_cells(nt, np, cfg.quad, n, |w| pdf(w) as f64)
        .iter()
        .map(|e| e * n)
        .collect();
    let integral = expected.iter().sum::<f64>() / n;
    let t_int = t0.elapsed().as_secs_f64();
    let mut observed = vec![0.0f64; nt * np];
    let mut rng = Rng::from_u64(cfg.seed);
    let mut failed = 0.0;
    for _ in 0..cfg.samples {
        match sample(&mut rng) {
            Some(w) if w.is_finite() => observed[cell_of(w, nt, np)] += 1.0,
            Some(_) => {} // non-finite: counted nowhere, so it shows as a deficit
            None => failed += 1.0,
        }
    }
    let t_sample = t0.elapsed().as_secs_f64() - t_int;
    if std::env::var_os("NEUMANN_CHI2_LOG").is_some() {
        eprintln!("chi2 timing: integrate {t_int:.3} s, sample {t_sample:.3} s");
    }
    // Cells plus the "no sample" category.
    let mut bins: Vec<(f64, f64, usize)> = expected
        .iter()
        .zip(&observed)
        .enumerate()
        .map(|(k, (&e, &o))| (e, o, k))
        .collect();
    bins.push((
        (n - expected.iter().sum::<f64>()).max(0.0),
        failed,
        usize::MAX,
    ));
    let impossible = bins.iter().any(|&(e, o, _)| e == 0.0 && o > 0.0);
    bins.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut chi2, mut dof_bins) = (0.0, 0usize);
    let (mut pool_e, mut pool_o) = (0.0, 0.0);
    let mut contrib: Vec<(f64, usize, f64, f64)> = Vec::new();
    for &(e, o, k) in &bins {
        // Every cell expecting < 5 goes into the pool, and the pool keeps absorbing the next
        // smallest cells until it expects ≥ 5 itself.
        if e < MIN_EXPECTED || pool_e < MIN_EXPECTED {
            pool_e += e;
            pool_o += o;
            continue;
        }
        let c = (o - e) * (o - e) / e;
        chi2 += c;
        dof_bins += 1;
        contrib.push((c, k, o, e));
    }
    if pool_e > 0.0 {
        chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        dof_bins += 1;
    }
    let dof = dof_bins.saturating_sub(1).max(1);
    let p_value = if impossible {
        0.0
    } else {
        gamma_q(0.5 * dof as f64, 0.5 * chi2)
    };
    contrib.sort_by(|a, b| b.0.total_cmp(&a.0));
    let worst = contrib
        .iter()
        .take(6)
        .map(|&(_, k, o, e)| {
            if k == usize::MAX {
                (usize::MAX, usize::MAX, o, e)
            } else {
                (k / np, k % np, o, e)
            }
        })
        .collect();
    Chi2Result {
        chi2,
        dof,
        p_value,
        integral,
        success: 1.0 - failed / n,
        impossible,
        worst,
    }
}

/// Run [`chi2_test`] and panic with a diagnosis if the sampler does not follow the pdf.
pub fn assert_chi2(
    name: &str,
    cfg: &Chi2Config,
    sample: impl FnMut(&mut Rng) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f32,
) -> Chi2Result {
    // A seed of its own per named run (FNV-1a of the name), still deterministic.
    let seed = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    let cfg = Chi2Config {
        seed: cfg.seed ^ seed,
        ..*cfg
    };
    let r = chi2_test(&cfg, sample, pdf);
    if std::env::var_os("NEUMANN_CHI2_LOG").is_some() {
        eprintln!(
            "chi2 {name}: p = {:.3e}, χ² = {:.1}, dof = {}, ∫pdf = {:.5}, success = {:.5}",
            r.p_value, r.chi2, r.dof, r.integral, r.success
        );
    }
    assert!(
        r.p_value > SIGNIFICANCE,
        "{name}: χ² test rejected the sampler: p = {:.3e} (threshold {:.1e}), χ² = {:.1}, \
         dof = {}, ∫pdf = {:.5}, success rate = {:.5}, impossible sample = {}; worst cells \
         (θ index, φ index, observed, expected; usize::MAX = no sample): {:?}",
        r.p_value,
        SIGNIFICANCE,
        r.chi2,
        r.dof,
        r.integral,
        r.success,
        r.impossible,
        r.worst
    );
    r
}

/// For `n` samples: the sample's pdf equals `pdf(wo)`, its weight equals `eval(wo)/pdf`, and
/// `eval_pdf` equals (`eval`, `pdf`). Relative tolerance 1e-3 (the half vector is recomputed
/// from wi and wo, so a few ulps differ).
pub fn check_sample_consistency(
    name: &str,
    n: usize,
    mut sample: impl FnMut(f32, Vec2) -> Option<BsdfSample>,
    eval: impl Fn(Vec3) -> SampledSpectrum,
    pdf: impl Fn(Vec3) -> f32,
    eval_pdf: impl Fn(Vec3) -> (SampledSpectrum, f32),
) {
    let mut rng = Rng::from_u64(0xc0ffee);
    let mut valid = 0;
    let close = |a: f32, b: f32, tol: f32| (a - b).abs() <= tol * a.abs().max(b.abs()) + 1e-30;
    for _ in 0..n {
        let (u1, u2) = (rng.next_1d(), rng.next_2d());
        let Some(s) = sample(u1, u2) else { continue };
        valid += 1;
        assert!(
            s.pdf > 0.0 && s.pdf.is_finite() && s.weight.is_finite(),
            "{name}: bad sample {s:?}"
        );
        assert!(
            s.weight.min_component() >= 0.0,
            "{name}: negative weight {s:?}"
        );
        assert!(
            (s.wo.length() - 1.0).abs() < 1e-4,
            "{name}: wo not unit {s:?}"
        );
        let p = pdf(s.wo);
        assert!(
            close(s.pdf, p, 2e-3),
            "{name}: sample pdf {} vs pdf() {p} at {}",
            s.pdf,
            s.wo
        );
        let f = eval(s.wo);
        let scale = f.max_component();
        for lane in 0..4 {
            let w = s.weight[lane] * s.pdf;
            assert!(
                (w - f[lane]).abs() <= 2e-3 * scale + 1e-30,
                "{name}: weight·pdf {w} vs eval {} (lane {lane}) at {}",
                f[lane],
                s.wo
            );
        }
        let (f2, p2) = eval_pdf(s.wo);
        assert!(close(p2, p, 1e-5), "{name}: eval_pdf pdf {p2} vs {p}");
        assert!(
            (f2 - f).0.abs().max_element() <= 1e-5 * scale + 1e-30,
            "{name}: eval_pdf"
        );
    }
    assert!(valid > n / 20, "{name}: only {valid} of {n} samples valid");
}

// The χ² survival function Q(dof/2, χ²/2) comes from the image comparison's statistics, so the
// BSDF tests and the Mitsuba comparison share one incomplete-gamma implementation.
pub use crate::compare::stats::{gamma_q, ln_gamma};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp;

    #[test]
    fn ln_gamma_known_values() {
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-13);
        assert!((ln_gamma(10.5) - 1_133_278.388_948_441_f64.ln()).abs() < 1e-10);
        assert!(ln_gamma(1.0).abs() < 1e-14 && ln_gamma(2.0).abs() < 1e-14);
    }

    #[test]
    fn gamma_q_known_values() {
        // Q(1, x) = e^{−x};  Q(1/2, x) = erfc(√x).
        for x in [0.1, 1.0, 3.0, 20.0] {
            assert!((gamma_q(1.0, x) - (-x).exp()).abs() < 1e-13);
        }
        assert!((gamma_q(0.5, 1.0) - 0.157_299_207_050_285_13).abs() < 1e-12); // erfc(1)
        // χ² critical values: p = 0.05 at 3.841459 (1 dof), 18.307038 (10 dof), 124.342113
        // (100 dof); p = 0.01 at 1.0 · 6.634897 (1 dof).
        let p = |chi2: f64, dof: f64| gamma_q(0.5 * dof, 0.5 * chi2);
        assert!((p(3.841_459, 1.0) - 0.05).abs() < 1e-6);
        assert!((p(18.307_038, 10.0) - 0.05).abs() < 1e-6);
        assert!((p(124.342_113, 100.0) - 0.05).abs() < 1e-6);
        assert!((p(6.634_897, 1.0) - 0.01).abs() < 1e-6);
        // Both branches agree across the switch at x = a + 1.
        let a = 7.3;
        assert!((gamma_q(a, a + 1.0 - 1e-9) - gamma_q(a, a + 1.0 + 1e-9)).abs() < 1e-8);
        assert_eq!(gamma_q(3.0, 0.0), 1.0);
        assert!(gamma_q(3.0, 1e4) < 1e-300);
    }

    #[test]
    fn gauss_legendre_is_exact_for_polynomials() {
        let gl = gauss_legendre(6);
        let w: f64 = gl.iter().map(|&(_, w)| w).sum();
        assert!((w - 2.0).abs() < 1e-14);
        // ∫ x^10 over [−1, 1] = 2/11 (degree ≤ 11 is exact with 6 nodes).
        let s: f64 = gl.iter().map(|&(x, w)| w * x.powi(10)).sum();
        assert!((s - 2.0 / 11.0).abs() < 1e-14);
        assert!((integrate_sphere(|_| 1.0) - 4.0 * PI).abs() < 1e-10);
    }

    /// The harness accepts a correct sampler and rejects slightly wrong ones: it can fail.
    #[test]
    fn harness_has_power() {
        let cfg = Chi2Config::default();
        let good = chi2_test(
            &cfg,
            |r| Some(warp::square_to_cosine_hemisphere(r.next_2d())),
            warp::cosine_hemisphere_pdf,
        );
        assert!(good.p_value > SIGNIFICANCE, "{good:?}");
        assert!((good.integral - 1.0).abs() < 1e-4);
        // Uniform-sphere samples against the cosine pdf.
        let bad = chi2_test(
            &cfg,
            |r| Some(warp::square_to_uniform_sphere(r.next_2d())),
            warp::cosine_hemisphere_pdf,
        );
        assert!(bad.p_value < 1e-12 && bad.impossible, "{bad:?}");
        // A slight distortion of the cosine lobe (pdf ∝ cos^1.1) is detected.
        let bad = chi2_test(
            &cfg,
            |r| Some(warp::square_to_cosine_hemisphere(r.next_2d())),
            |w| {
                if w.z > 0.0 {
                    2.1 / (2.0 * PI as f32) * w.z.powf(1.1)
                } else {
                    0.0
                }
            },
        );
        assert!(bad.p_value < SIGNIFICANCE, "{bad:?}");
        // A sampler that fails 1 % of the time against a pdf that integrates to 1.
        let bad = chi2_test(
            &cfg,
            |r| {
                let u = r.next_2d();
                (u.x > 0.01).then(|| warp::square_to_cosine_hemisphere(r.next_2d()))
            },
            warp::cosine_hemisphere_pdf,
        );
        assert!(bad.p_value < SIGNIFICANCE, "{bad:?}");
    }
}

#[cfg(test)]
mod bench {
    use super::*;
    use crate::bsdf::*;
    use crate::sampling::warp;
    use crate::spectrum::{SampledWavelengths, Spectrum};
    use std::hint::black_box;

    #[test]
    #[ignore]
    fn bench_samples() {
        let wl = SampledWavelengths::fixed([450.0, 550.0, 650.0, 750.0]);
        let (eta, k) = ior::conductor_preset("Au").unwrap();
        let wi = Vec3::new(0.6, 0.35, 0.707).normalize();
        for (name, b) in [
            (
                "diffuse",
                Bsdf::Diffuse(Diffuse {
                    reflectance: Spectrum::Constant(0.5),
                }),
            ),
            (
                "rc beckmann vis Au",
                Bsdf::RoughConductor(RoughConductor {
                    distribution: MicrofacetDistribution::Beckmann,
                    alpha_u: 0.2,
                    alpha_v: 0.2,
                    sample_visible: true,
                    eta: eta.clone(),
                    k: k.clone(),
                    specular_reflectance: Spectrum::Constant(1.0),
                }),
            ),
            (
                "rc beckmann vis const",
                Bsdf::RoughConductor(RoughConductor {
                    distribution: MicrofacetDistribution::Beckmann,
                    alpha_u: 0.2,
                    alpha_v: 0.2,
                    sample_visible: true,
                    eta: Spectrum::Constant(0.2),
                    k: Spectrum::Constant(3.0),
                    specular_reflectance: Spectrum::Constant(1.0),
                }),
            ),
            (
                "rc ggx vis const",
                Bsdf::RoughConductor(RoughConductor {
                    distribution: MicrofacetDistribution::Ggx,
                    alpha_u: 0.2,
                    alpha_v: 0.2,
                    sample_visible: true,
                    eta: Spectrum::Constant(0.2),
                    k: Spectrum::Constant(3.0),
                    specular_reflectance: Spectrum::Constant(1.0),
                }),
            ),
            (
                "rc beckmann all const",
                Bsdf::RoughConductor(RoughConductor {
                    distribution: MicrofacetDistribution::Beckmann,
                    alpha_u: 0.2,
                    alpha_v: 0.2,
                    sample_visible: false,
                    eta: Spectrum::Constant(0.2),
                    k: Spectrum::Constant(3.0),
                    specular_reflectance: Spectrum::Constant(1.0),
                }),
            ),
            (
                "rd ggx vis",
                Bsdf::RoughDielectric(RoughDielectric {
                    distribution: MicrofacetDistribution::Ggx,
                    alpha_u: 0.2,
                    alpha_v: 0.2,
                    sample_visible: true,
                    int_ior: Ior::Constant(1.5),
                    ext_ior: Ior::Constant(1.0),
                    specular_reflectance: Spectrum::Constant(1.0),
                    specular_transmittance: Spectrum::Constant(1.0),
                }),
            ),
            (
                "rd beckmann vis",
                Bsdf::RoughDielectric(RoughDielectric {
                    distribution: MicrofacetDistribution::Beckmann,
                    alpha_u: 0.2,
                    alpha_v: 0.2,
                    sample_visible: true,
                    int_ior: Ior::Constant(1.5),
                    ext_ior: Ior::Constant(1.0),
                    specular_reflectance: Spectrum::Constant(1.0),
                    specular_transmittance: Spectrum::Constant(1.0),
                }),
            ),
        ] {
            let mut rng = Rng::from_u64(1);
            let n = 1_000_000;
            let t = std::time::Instant::now();
            let mut acc = 0.0;
            for _ in 0..n {
                if let Some(s) = b.sample(&wl, wi, rng.next_1d(), rng.next_2d()) {
                    acc += s.weight[0];
                }
            }
            black_box(acc);
            let ts = t.elapsed().as_secs_f64() / n as f64 * 1e9;
            let t = std::time::Instant::now();
            for _ in 0..n {
                let wo = warp::square_to_cosine_hemisphere(rng.next_2d());
                acc += b.eval_pdf(&wl, wi, wo).1;
            }
            black_box(acc);
            let te = t.elapsed().as_secs_f64() / n as f64 * 1e9;
            let t = std::time::Instant::now();
            let mut c = 0usize;
            for _ in 0..n {
                c += cell_of(warp::square_to_cosine_hemisphere(rng.next_2d()), 30, 60);
            }
            black_box(c);
            let tc = t.elapsed().as_secs_f64() / n as f64 * 1e9;
            eprintln!("{name}: sample {ts:.0} ns, eval_pdf {te:.0} ns, bin {tc:.0} ns");
        }
    }
}
