//! The χ² goodness-of-fit driver for every sampler of the renderer (test only), in the manner of
//! Mitsuba 3's `chi2.py`: the sampler's domain is cut into bins, the expected count of each bin
//! comes from integrating the claimed density over it, a histogram of the samples is compared
//! with it, bins expecting few samples are pooled, and Pearson's χ² is turned into a p-value with
//! the regularised incomplete gamma function. A sampler that fails (`None`) is counted in an extra
//! "no sample" category whose expectation is 1 − ∫pdf, so a pdf that does not integrate to the
//! sampler's success rate fails too.
//!
//! Domains ([`Domain`]): directions on the unit sphere ([`Sphere`], a θ×φ grid, density per
//! steradian: BSDFs, shape and light direction sampling), an interval ([`Line`], density per unit
//! length: wavelengths; Mitsuba's `LineDomain` is the same 1-D histogram, a grid of `res × 1`
//! cells), and finitely many outcomes ([`Discrete`], probabilities: choosing a triangle).
//!
//! Mitsuba's sample functions may return a weight per sample, added to its cell; every sampler
//! here is unweighted (its only "weight" is whether it produced a sample), so a sample function
//! returns `Option<point>`.
//!
//! Significance: 0.01 over the whole suite, Bonferroni-corrected by [`CHI2_RUNS`].
//!
//! Set `NEUMANN_CHI2_LOG=1` to print every run's p-value and timing.

// The χ² survival function Q(dof/2, χ²/2) comes from the image comparison's statistics, so the
// sampler tests and the Mitsuba comparison share one incomplete-gamma implementation.
use super::stats::gamma_q;
use crate::sampling::Rng;
use glam::Vec3;
use std::f64::consts::PI;

/// Upper bound on the number of χ² runs at [`SIGNIFICANCE`] in the whole test suite (Bonferroni
/// correction): 112 BSDF runs (`bsdf/`), 6 shape direction samplers (`shape/tests.rs`), the
/// wavelength sampler (`spectrum/sampled.rs`) and the light sampler's three (`light/sampler.rs`:
/// the power table, the light BVH and its adaptive infinite share) are 122.
pub const CHI2_RUNS: usize = 122;
/// Per-run rejection threshold for the p-value.
pub const SIGNIFICANCE: f64 = 0.01 / CHI2_RUNS as f64;
/// Cells expecting fewer samples than this are pooled.
const MIN_EXPECTED: f64 = 5.0;

/// Where a sampler's points live: how they are binned, and the probability of every bin under a
/// density.
pub trait Domain {
    type Point: Copy;
    /// Number of bins.
    fn bins(&self) -> usize;
    /// The bin of a point; `None` for a point outside the domain (not finite, out of range),
    /// where every density is 0: such a sample is impossible, and rejects the sampler.
    fn bin(&self, p: Self::Point) -> Option<usize>;
    /// ∫ `density` over every bin, accurate enough for expected counts out of `n` samples.
    fn integrate(&self, n: f64, density: &dyn Fn(Self::Point) -> f64) -> Vec<f64>;
    /// A bin's coordinates, for diagnostics.
    fn describe(&self, bin: usize) -> String;
}

/// Unit directions; an `n_theta` × `n_phi` grid over θ ∈ [0, π], φ ∈ [−π, π], each cell
/// integrated with `quad` × `quad` Gauss–Legendre nodes, adaptively refined.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    pub n_theta: usize,
    pub n_phi: usize,
    /// Gauss–Legendre nodes per cell and dimension.
    pub quad: usize,
    /// Most 2×2 subdivisions of a cell. A density with a hard edge (the outline of a shape)
    /// needs more than a lobe: the error of a cell cut by the edge only shrinks with its area.
    pub max_depth: u32,
}

impl Default for Sphere {
    fn default() -> Self {
        Self {
            n_theta: 20,
            n_phi: 40,
            quad: 6,
            max_depth: 6,
        }
    }
}

impl Domain for Sphere {
    type Point = Vec3;

    fn bins(&self) -> usize {
        self.n_theta * self.n_phi
    }

    #[inline]
    fn bin(&self, w: Vec3) -> Option<usize> {
        w.is_finite()
            .then(|| sphere_cell(w, self.n_theta, self.n_phi))
    }

    fn integrate(&self, n: f64, density: &dyn Fn(Vec3) -> f64) -> Vec<f64> {
        integrate_cells(
            self.n_theta,
            self.n_phi,
            self.quad,
            self.max_depth,
            n,
            density,
        )
    }

    fn describe(&self, bin: usize) -> String {
        format!("θ {} φ {}", bin / self.n_phi, bin % self.n_phi)
    }
}

/// The interval [`min`, `max`] in `bins` equal bins, each integrated adaptively with `quad`
/// Gauss–Legendre nodes.
#[derive(Clone, Copy, Debug)]
pub struct Line {
    pub min: f64,
    pub max: f64,
    pub bins: usize,
    pub quad: usize,
}

impl Line {
    pub fn new(min: f32, max: f32, bins: usize) -> Self {
        Self {
            min: min as f64,
            max: max as f64,
            bins,
            quad: 6,
        }
    }
}

impl Domain for Line {
    type Point = f32;

    fn bins(&self) -> usize {
        self.bins
    }

    #[inline]
    fn bin(&self, x: f32) -> Option<usize> {
        let t = (x as f64 - self.min) / (self.max - self.min);
        // `contains` is false for NaN too.
        (0.0..=1.0)
            .contains(&t)
            .then(|| ((t * self.bins as f64) as usize).min(self.bins - 1))
    }

    fn integrate(&self, n: f64, density: &dyn Fn(f32) -> f64) -> Vec<f64> {
        let gl = gauss_legendre(self.quad);
        let h = (self.max - self.min) / self.bins as f64;
        (0..self.bins)
            .map(|i| {
                let (a, b) = (self.min + i as f64 * h, self.min + (i + 1) as f64 * h);
                let coarse = gl_interval(&gl, density, a, b);
                let tol = (1e-2 + 1e-3 * (coarse.abs() * n).sqrt()) / n;
                adaptive_interval(&gl, density, (a, b), coarse, tol, 12)
            })
            .collect()
    }

    fn describe(&self, bin: usize) -> String {
        let h = (self.max - self.min) / self.bins as f64;
        format!(
            "[{}, {})",
            self.min + bin as f64 * h,
            self.min + (bin + 1) as f64 * h
        )
    }
}

/// The outcomes `0..n`; the density is the probability of each.
#[derive(Clone, Copy, Debug)]
pub struct Discrete {
    pub n: usize,
}

impl Domain for Discrete {
    type Point = usize;

    fn bins(&self) -> usize {
        self.n
    }

    #[inline]
    fn bin(&self, k: usize) -> Option<usize> {
        (k < self.n).then_some(k)
    }

    fn integrate(&self, _n: f64, density: &dyn Fn(usize) -> f64) -> Vec<f64> {
        (0..self.n).map(density).collect()
    }

    fn describe(&self, bin: usize) -> String {
        format!("outcome {bin}")
    }
}

/// How many samples a run draws and how it is judged.
#[derive(Clone, Copy, Debug)]
pub struct Chi2Config {
    pub samples: usize,
    pub seed: u64,
    /// Rejection threshold of the p-value: [`SIGNIFICANCE`], unless a test predates the suite's
    /// Bonferroni family and keeps its own.
    pub significance: f64,
}

impl Default for Chi2Config {
    fn default() -> Self {
        Self {
            samples: 200_000,
            seed: 0x5eed,
            significance: SIGNIFICANCE,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Chi2Result {
    pub chi2: f64,
    pub dof: usize,
    pub p_value: f64,
    /// ∫ pdf over the domain.
    pub integral: f64,
    /// Fraction of `sample` calls that returned a point.
    pub success: f64,
    /// Samples outside the domain (not finite, out of range).
    pub outside: usize,
    /// A sample landed outside the domain, or where the density is 0 (in a bin whose expected
    /// count is 0).
    pub impossible: bool,
    /// The worst bins, for diagnosis: (bin, observed, expected).
    pub worst: Vec<(String, f64, f64)>,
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

/// Gauss–Legendre estimate of ∫ f(x) dx over [a, b].
fn gl_interval(gl: &[(f64, f64)], f: &dyn Fn(f32) -> f64, a: f64, b: f64) -> f64 {
    let h = b - a;
    let s: f64 = gl
        .iter()
        .map(|&(x, w)| w * f((a + 0.5 * h * (x + 1.0)) as f32))
        .sum();
    0.5 * h * s
}

/// Adaptive quadrature on an interval: accept the halved estimate when it agrees with the coarse
/// one to `tol`, else recurse with half the tolerance per half.
fn adaptive_interval(
    gl: &[(f64, f64)],
    f: &dyn Fn(f32) -> f64,
    (a, b): (f64, f64),
    coarse: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let m = 0.5 * (a + b);
    let (l, r) = (gl_interval(gl, f, a, m), gl_interval(gl, f, m, b));
    if depth == 0 || (l + r - coarse).abs() <= tol {
        return l + r;
    }
    adaptive_interval(gl, f, (a, m), l, 0.5 * tol, depth - 1)
        + adaptive_interval(gl, f, (m, b), r, 0.5 * tol, depth - 1)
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
fn gl_rect(gl: &[(f64, f64)], f: &dyn Fn(Vec3) -> f64, t0: f64, t1: f64, p0: f64, p1: f64) -> f64 {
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
    f: &dyn Fn(Vec3) -> f64,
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
    max_depth: u32,
    n: f64,
    f: &dyn Fn(Vec3) -> f64,
) -> Vec<f64> {
    let gl = gauss_legendre(quad);
    let (dt, dp) = (PI / n_theta as f64, 2.0 * PI / n_phi as f64);
    let mut cells = vec![0.0; n_theta * n_phi];
    for i in 0..n_theta {
        for j in 0..n_phi {
            let (t0, p0) = (i as f64 * dt, -PI + j as f64 * dp);
            let rect = (t0, t0 + dt, p0, p0 + dp);
            let coarse = gl_rect(&gl, f, rect.0, rect.1, rect.2, rect.3);
            let tol = (1e-2 + 1e-3 * (coarse.abs() * n).sqrt()) / n;
            cells[i * n_phi + j] = adaptive_rect(&gl, f, rect, coarse, tol, max_depth);
        }
    }
    cells
}

/// ∫ f dω over the sphere (adaptive, absolute error ~1e-7).
pub fn integrate_sphere(f: impl Fn(Vec3) -> f64) -> f64 {
    integrate_cells(30, 60, 6, 6, 1e10, &f).iter().sum()
}

#[inline]
fn sphere_cell(w: Vec3, n_theta: usize, n_phi: usize) -> usize {
    use std::f32::consts::PI;
    let w = w.normalize();
    let theta = w.z.clamp(-1.0, 1.0).acos();
    let phi = w.y.atan2(w.x);
    let i = ((theta / PI * n_theta as f32) as usize).min(n_theta - 1);
    let j = (((phi + PI) / (2.0 * PI) * n_phi as f32) as usize).min(n_phi - 1);
    i * n_phi + j
}

/// Run the test: `sample` draws one point of `domain` (or fails) from the random source; `pdf` is
/// its claimed density over the domain.
pub fn chi2_test<D: Domain, P: Into<f64>>(
    domain: &D,
    cfg: &Chi2Config,
    mut sample: impl FnMut(&mut Rng) -> Option<D::Point>,
    pdf: impl Fn(D::Point) -> P,
) -> Chi2Result {
    let n = cfg.samples as f64;
    let t0 = std::time::Instant::now();
    let pdf = |p| pdf(p).into();
    let expected: Vec<f64> = domain.integrate(n, &pdf).iter().map(|e| e * n).collect();
    let integral = expected.iter().sum::<f64>() / n;
    let t_int = t0.elapsed().as_secs_f64();
    let mut observed = vec![0.0f64; domain.bins()];
    let mut rng = Rng::from_u64(cfg.seed);
    let (mut failed, mut outside, mut at_zero) = (0.0, 0usize, 0usize);
    for _ in 0..cfg.samples {
        let Some(p) = sample(&mut rng) else {
            failed += 1.0;
            continue;
        };
        let Some(b) = domain.bin(p) else {
            outside += 1;
            continue;
        };
        observed[b] += 1.0;
        // In a bin that integrates to 0: impossible if the density is 0 at the sample too (else
        // the quadrature missed a sliver of the density at the bin's corner; it is pooled).
        if expected[b] == 0.0 && pdf(p) == 0.0 {
            at_zero += 1;
        }
    }
    let t_sample = t0.elapsed().as_secs_f64() - t_int;
    if std::env::var_os("NEUMANN_CHI2_LOG").is_some() {
        eprintln!("chi2 timing: integrate {t_int:.3} s, sample {t_sample:.3} s");
    }
    // Bins plus the "no sample" category.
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
    let impossible = outside > 0 || at_zero > 0;
    bins.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut chi2, mut dof_bins) = (0.0, 0usize);
    let (mut pool_e, mut pool_o) = (0.0, 0.0);
    let mut contrib: Vec<(f64, usize, f64, f64)> = Vec::new();
    for &(e, o, k) in &bins {
        // Every bin expecting < 5 goes into the pool, and the pool keeps absorbing the next
        // smallest bins until it expects ≥ 5 itself.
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
            let bin = if k == usize::MAX {
                "no sample".to_owned()
            } else {
                domain.describe(k)
            };
            (bin, o, e)
        })
        .collect();
    Chi2Result {
        chi2,
        dof,
        p_value,
        integral,
        success: 1.0 - failed / n,
        outside,
        impossible,
        worst,
    }
}

/// Run [`chi2_test`] and panic with a diagnosis if the sampler does not follow the pdf.
pub fn assert_chi2<D: Domain, P: Into<f64>>(
    name: &str,
    domain: &D,
    cfg: &Chi2Config,
    sample: impl FnMut(&mut Rng) -> Option<D::Point>,
    pdf: impl Fn(D::Point) -> P,
) -> Chi2Result {
    // A seed of its own per named run (FNV-1a of the name), still deterministic.
    let seed = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    let cfg = Chi2Config {
        seed: cfg.seed ^ seed,
        ..*cfg
    };
    let r = chi2_test(domain, &cfg, sample, pdf);
    if std::env::var_os("NEUMANN_CHI2_LOG").is_some() {
        eprintln!(
            "chi2 {name}: p = {:.3e}, χ² = {:.1}, dof = {}, ∫pdf = {:.5}, success = {:.5}",
            r.p_value, r.chi2, r.dof, r.integral, r.success
        );
    }
    assert!(
        r.p_value > cfg.significance,
        "{name}: χ² test rejected the sampler: p = {:.3e} (threshold {:.1e}), χ² = {:.1}, \
         dof = {}, ∫pdf = {:.5}, success rate = {:.5}, impossible sample = {} ({} outside the \
         domain); worst bins (bin, observed, expected): {:?}",
        r.p_value,
        cfg.significance,
        r.chi2,
        r.dof,
        r.integral,
        r.success,
        r.impossible,
        r.outside,
        r.worst
    );
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::stats::ln_gamma;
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
        let line = Line::new(-1.0, 3.0, 8).integrate(1e6, &|x| (x * x) as f64);
        assert!((line.iter().sum::<f64>() - 28.0 / 3.0).abs() < 1e-5);
    }

    /// The driver accepts a correct direction sampler and rejects slightly wrong ones: it can fail.
    #[test]
    fn sphere_has_power() {
        let (d, cfg) = (Sphere::default(), Chi2Config::default());
        let good = chi2_test(
            &d,
            &cfg,
            |r| Some(warp::square_to_cosine_hemisphere(r.next_2d())),
            warp::cosine_hemisphere_pdf,
        );
        assert!(good.p_value > SIGNIFICANCE, "{good:?}");
        assert!((good.integral - 1.0).abs() < 1e-4);
        // Uniform-sphere samples against the cosine pdf.
        let bad = chi2_test(
            &d,
            &cfg,
            |r| Some(warp::square_to_uniform_sphere(r.next_2d())),
            warp::cosine_hemisphere_pdf,
        );
        assert!(bad.p_value < 1e-12 && bad.impossible, "{bad:?}");
        // A slight distortion of the cosine lobe (pdf ∝ cos^1.1) is detected.
        let bad = chi2_test(
            &d,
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
            &d,
            &cfg,
            |r| {
                let u = r.next_2d();
                (u.x > 0.01).then(|| warp::square_to_cosine_hemisphere(r.next_2d()))
            },
            warp::cosine_hemisphere_pdf,
        );
        assert!(bad.p_value < SIGNIFICANCE, "{bad:?}");
    }

    /// The same on an interval: x = √u has density 2x on [0, 1].
    #[test]
    fn line_has_power() {
        let (d, cfg) = (Line::new(0.0, 1.0, 50), Chi2Config::default());
        let pdf = |x: f32| {
            if (0.0..=1.0).contains(&x) {
                2.0 * x
            } else {
                0.0
            }
        };
        let good = chi2_test(&d, &cfg, |r| Some(r.next_1d().sqrt()), pdf);
        assert!(good.p_value > SIGNIFICANCE, "{good:?}");
        assert!((good.integral - 1.0).abs() < 1e-6);
        // Density ∝ x^1.05 against 2x.
        let bad = chi2_test(&d, &cfg, |r| Some(r.next_1d().powf(1.0 / 2.05)), pdf);
        assert!(bad.p_value < SIGNIFICANCE, "{bad:?}");
        // Uniform samples land where 2x expects few, and 1 % of samples fail.
        let bad = chi2_test(&d, &cfg, |r| Some(r.next_1d()), pdf);
        assert!(bad.p_value < 1e-12, "{bad:?}");
        let bad = chi2_test(
            &d,
            &cfg,
            |r| (r.next_1d() > 0.01).then(|| r.next_1d().sqrt()),
            pdf,
        );
        assert!(bad.p_value < SIGNIFICANCE, "{bad:?}");
        // A point outside the interval is impossible.
        let bad = chi2_test(
            &d,
            &cfg,
            |r| {
                Some(if r.next_1d() > 1e-4 {
                    r.next_1d().sqrt()
                } else {
                    2.0
                })
            },
            pdf,
        );
        assert!(
            bad.impossible && bad.outside > 0 && bad.p_value == 0.0,
            "{bad:?}"
        );
    }

    /// And on finitely many outcomes: probabilities (1, 2, …, 40)/820.
    #[test]
    fn discrete_has_power() {
        let (d, cfg) = (Discrete { n: 40 }, Chi2Config::default());
        let total = 820.0;
        let prob = |k: usize| (k + 1) as f64 / total;
        // Inverse CDF by search: the smallest k with (k + 1)(k + 2)/2 > u · 820.
        let draw = |u: f32| (0..40).find(|k| ((k + 1) * (k + 2) / 2) as f64 > u as f64 * total);
        let good = chi2_test(&d, &cfg, |r| draw(r.next_1d()), prob);
        assert!(good.p_value > SIGNIFICANCE, "{good:?}");
        // Two outcomes' probabilities off by 10 %, still summing to 1: (39, 40) → (43, 36).
        let off = |k: usize| match k {
            38 => 43.0 / total,
            39 => 36.0 / total,
            _ => prob(k),
        };
        let bad = chi2_test(&d, &cfg, |r| draw(r.next_1d()), off);
        assert!(bad.p_value < SIGNIFICANCE, "{bad:?}");
        // An outcome of probability 0 drawn is impossible.
        let bad = chi2_test(
            &d,
            &cfg,
            |r| draw(r.next_1d()),
            |k| {
                if k == 0 { 0.0 } else { prob(k) }
            },
        );
        assert!(bad.impossible && bad.p_value == 0.0, "{bad:?}");
    }
}
