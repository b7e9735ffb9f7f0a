//! Statistical comparison of a neumann render with a reference (Mitsuba), channel by channel,
//! used by the tests and by `neumann compare OURS.exr REF.exr`.
//!
//! Both images are Monte Carlo estimates with per-pixel variances of the pixel mean (neumann's
//! `var.R …` channels, or a separate variance EXR as Mitsuba's `test_renders.py` keeps). For each
//! channel (default `R, G, B`):
//!
//! - **mean relative difference** `(Σ ours − Σ ref) / Σ ref` over the image, with its standard
//!   error `√(Σ var_ours + Σ var_ref) / Σ ref`;
//! - **block test**: the image is cut into `b × b` blocks (default 8; edge blocks are smaller);
//!   block means `o_b`, `r_b` have variances `Σ var_px / n_px²` (pixels are independent), so
//!   `z_b = (o_b − r_b) / √(var_o,b + var_r,b)` is ≈ N(0, 1) when both estimate the same image.
//!   `Σ z_b²` is tested against χ²(B) (p = Q(B/2, x/2)), and `max |z_b|` against a Bonferroni
//!   bound, `p_max = min(1, B · erfc(|z|max / √2))`. Blocks with zero variance on both sides are
//!   skipped when the values agree and give `z = ±∞` (a failure) when they differ; blocks with an
//!   unknown (NaN) variance — fewer than two samples — are skipped and counted;
//! - **relMSE** `mean((o − r)² / (r² + ε))`, reported only.
//!
//! For an estimator whose samples or pixels are correlated (the `zsobol` sampler),
//! [`compare_replicates`] takes R independent renders (seeds) instead: the variances of the
//! block means and of the image sum come from the spread over the replicates, and each block's
//! Student t (R − 1 degrees of freedom, Welch–Satterthwaite with the reference's) is mapped to
//! the normal z of the same tail probability, so the tests below are unchanged.
//!
//! A channel passes when `p(χ²) > α`, `p_max > α` and `|mean rel. diff| < tolerance` (defaults
//! α = 0.001, 0.5 %), and every pixel of both images is finite.

mod zmap;

pub use zmap::{ZMapMode, write_comparison_png};

use crate::film::{Film, FilmError, Image};
use crate::sampling::stats;
use std::fmt;
use std::path::{Path, PathBuf};

/// Thresholds and layout of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareOptions {
    /// Block edge in pixels.
    pub block_size: usize,
    /// Significance level of the χ² and Bonferroni tests.
    pub alpha: f64,
    /// Largest accepted |mean relative difference| (0.005 = 0.5 %).
    pub max_mean_rel_diff: f64,
    /// ε of relMSE.
    pub rel_mse_epsilon: f64,
    /// Channels to compare.
    pub channels: Vec<String>,
    /// Factors applied to the variances read (e.g. `1/spp` for a file of per-sample variance).
    pub ours_var_scale: f64,
    pub reference_var_scale: f64,
    /// Exposure of the previews in [`write_comparison_png`].
    pub exposure: f32,
    /// What the z-map shows.
    pub zmap: ZMapMode,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self {
            block_size: 8,
            alpha: 0.001,
            max_mean_rel_diff: 0.005,
            rel_mse_epsilon: 1e-2,
            channels: vec!["R".into(), "G".into(), "B".into()],
            ours_var_scale: 1.0,
            reference_var_scale: 1.0,
            exposure: 1.0,
            zmap: ZMapMode::Blocks,
        }
    }
}

/// Why a comparison could not be made (a failed comparison is a [`CompareReport`] instead).
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error(transparent)]
    Io(#[from] FilmError),
    #[error("{}: no channel `{channel}` (channels: {available})", .path.display())]
    MissingChannel {
        path: PathBuf,
        channel: String,
        available: String,
    },
    #[error("image sizes differ: ours {ours_w}×{ours_h}, reference {ref_w}×{ref_h}")]
    SizeMismatch {
        ours_w: usize,
        ours_h: usize,
        ref_w: usize,
        ref_h: usize,
    },
    #[error("{0}")]
    Invalid(String),
}

/// One channel of an estimate: per-pixel means and, if known, the variance of each mean.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateChannel {
    pub name: String,
    pub mean: Vec<f32>,
    pub variance: Option<Vec<f32>>,
}

/// A Monte Carlo image estimate: row-major channels with optional variances of the pixel means.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    pub width: usize,
    pub height: usize,
    pub channels: Vec<EstimateChannel>,
}

impl Estimate {
    /// R, G, B of a film with [`Film::variance_of_mean`] (render it with the box filter).
    pub fn from_film(film: &Film) -> Self {
        let mean = film.rgb();
        let var = film.variance_of_mean();
        let channels = ["R", "G", "B"]
            .iter()
            .zip(mean)
            .zip(var)
            .map(|((n, m), v)| EstimateChannel {
                name: n.to_string(),
                mean: m,
                variance: Some(v),
            })
            .collect();
        Self {
            width: film.width() as usize,
            height: film.height() as usize,
            channels,
        }
    }

    /// Channels `names` of `image`; variances from `variance` (its `var.<c>` or `<c>` channel)
    /// if given, else from the image's own `var.<c>` channels when present.
    pub fn from_image(
        image: &Image,
        image_path: &Path,
        variance: Option<(&Image, &Path)>,
        names: &[String],
    ) -> Result<Self, CompareError> {
        let missing = |img: &Image, path: &Path, c: &str| CompareError::MissingChannel {
            path: path.to_path_buf(),
            channel: c.to_string(),
            available: img.channel_names().join(", "),
        };
        if let Some((v, vp)) = variance
            && (v.width, v.height) != (image.width, image.height)
        {
            return Err(CompareError::Invalid(format!(
                "{}: variance image is {}×{}, the image {}×{}",
                vp.display(),
                v.width,
                v.height,
                image.width,
                image.height
            )));
        }
        let mut channels = Vec::new();
        for c in names {
            let mean = image
                .channel(c)
                .ok_or_else(|| missing(image, image_path, c))?
                .to_vec();
            let variance = match variance {
                Some((v, vp)) => Some(
                    v.variance(c)
                        .or_else(|| v.channel(c))
                        .ok_or_else(|| missing(v, vp, c))?
                        .to_vec(),
                ),
                None => image.variance(c).map(<[f32]>::to_vec),
            };
            channels.push(EstimateChannel {
                name: c.clone(),
                mean,
                variance,
            });
        }
        Ok(Self {
            width: image.width,
            height: image.height,
            channels,
        })
    }

    pub fn channel(&self, name: &str) -> Option<&EstimateChannel> {
        self.channels.iter().find(|c| c.name == name)
    }
}

/// Reads an estimate from an EXR and an optional variance EXR.
pub fn load_estimate(
    path: &Path,
    variance: Option<&Path>,
    names: &[String],
) -> Result<Estimate, CompareError> {
    let img = Image::read_exr(path)?;
    let var = variance.map(Image::read_exr).transpose()?;
    Estimate::from_image(&img, path, var.as_ref().zip(variance), names)
}

/// Compares two EXR files (see the module docs); the variance paths are optional.
pub fn compare_files(
    ours: &Path,
    ours_var: Option<&Path>,
    reference: &Path,
    reference_var: Option<&Path>,
    opts: &CompareOptions,
) -> Result<CompareReport, CompareError> {
    let o = load_estimate(ours, ours_var, &opts.channels)?;
    let r = load_estimate(reference, reference_var, &opts.channels)?;
    compare(&o, &r, opts)
}

/// The statistics of one channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelReport {
    pub name: String,
    pub mean_ours: f64,
    pub mean_ref: f64,
    /// `(Σ ours − Σ ref) / Σ ref`.
    pub mean_rel_diff: f64,
    /// Standard error of `mean_rel_diff` from the variances.
    pub mean_rel_diff_se: f64,
    pub rel_mse: f64,
    /// Blocks entering the tests (the χ² degrees of freedom).
    pub blocks_tested: usize,
    /// Blocks skipped because both variances are 0 and the values agree.
    pub blocks_equal: usize,
    /// Blocks skipped because a variance is unknown (NaN).
    pub blocks_unknown: usize,
    pub chi2: f64,
    pub chi2_p: f64,
    pub max_abs_z: f64,
    /// Block coordinates (column, row) of `max_abs_z`.
    pub max_z_block: (usize, usize),
    pub max_z_p: f64,
    pub nonfinite_ours: usize,
    pub nonfinite_ref: usize,
    /// Variance was missing on one side and taken as 0 (e.g. a converged reference).
    pub ours_has_variance: bool,
    pub ref_has_variance: bool,
    /// Per-block z (row-major, NaN where skipped), for z-maps.
    pub block_z: Vec<f64>,
    pub pass: bool,
    /// Why the channel failed (empty when it passed).
    pub reasons: Vec<String>,
}

/// The outcome of a comparison; `Display` prints a table and the verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareReport {
    pub width: usize,
    pub height: usize,
    pub block_size: usize,
    pub blocks_x: usize,
    pub blocks_y: usize,
    pub alpha: f64,
    pub max_mean_rel_diff: f64,
    pub channels: Vec<ChannelReport>,
    pub pass: bool,
}

impl CompareReport {
    pub fn channel(&self, name: &str) -> Option<&ChannelReport> {
        self.channels.iter().find(|c| c.name == name)
    }
}

/// z of a difference `d` with variance `v`: ±∞ for a difference without variance, 0 for none.
fn z_score(d: f64, v: f64) -> f64 {
    if v > 0.0 {
        d / v.sqrt()
    } else if d == 0.0 {
        0.0
    } else {
        d.signum() * f64::INFINITY
    }
}

/// z of a difference `d` with variance `v` estimated with `nu` degrees of freedom: Student's t
/// `d/√v` mapped to the normal z of the same two-sided tail probability (so that the χ² and
/// Bonferroni tests stay exact for a variance estimated from few replicates); [`z_score`] for
/// ν = ∞.
fn z_score_t(d: f64, v: f64, nu: f64) -> f64 {
    if v.is_nan() || v <= 0.0 || nu == f64::INFINITY {
        return z_score(d, v);
    }
    let t = d / v.sqrt();
    t.signum() * stats::normal_two_sided_quantile(stats::student_t_two_sided_p(t, nu))
}

/// The variance of the mean over replicates of each one's sum over `pixels`: `s² / R`.
fn replicate_var_of_mean(reps: &[&[f32]], pixels: &[usize]) -> f64 {
    let r = reps.len() as f64;
    let sums: Vec<f64> = reps
        .iter()
        .map(|x| pixels.iter().map(|&i| x[i] as f64).sum())
        .collect();
    let mean = sums.iter().sum::<f64>() / r;
    sums.iter().map(|s| (s - mean) * (s - mean)).sum::<f64>() / ((r - 1.0) * r)
}

/// Compares `ours` against `reference` (see the module docs).
pub fn compare(
    ours: &Estimate,
    reference: &Estimate,
    opts: &CompareOptions,
) -> Result<CompareReport, CompareError> {
    compare_impl(ours, None, reference, opts)
}

/// Compares the mean of `replicates` — R ≥ 2 independent estimates of one image, e.g. renders
/// with different seeds of a sampler whose samples are correlated (`zsobol`) — against
/// `reference`. The variance of our block means and image sums comes from their spread over
/// the replicates (s²/R, R − 1 degrees of freedom), never from per-pixel variances: that holds
/// whatever the correlation of the samples and pixels within one replicate. Each block's
/// `t = d/√(v_ours + v_ref)` is mapped to the normal z of the same tail probability under
/// Student's t with the Welch–Satterthwaite degrees of freedom `(R − 1)(v/v_ours)²` (the
/// reference's variance taken as exact), so `Σ z²` is χ²(B) as in [`compare`]. The returned
/// report's variances for ours are the per-pixel s²/R (for z-maps).
pub fn compare_replicates(
    replicates: &[Estimate],
    reference: &Estimate,
    opts: &CompareOptions,
) -> Result<(Estimate, CompareReport), CompareError> {
    let Some(first) = replicates.first() else {
        return Err(CompareError::Invalid("no replicates".into()));
    };
    if replicates.len() < 2 {
        return Err(CompareError::Invalid(
            "the spread of replicates needs at least two".into(),
        ));
    }
    let (w, h) = (first.width, first.height);
    let mut channels = Vec::new();
    for name in &opts.channels {
        let mut reps = Vec::new();
        for e in replicates {
            if (e.width, e.height) != (w, h) {
                return Err(CompareError::Invalid("replicates differ in size".into()));
            }
            let c = e.channel(name).ok_or_else(|| {
                CompareError::Invalid(format!("a replicate has no channel `{name}`"))
            })?;
            reps.push(c.mean.as_slice());
        }
        let r = reps.len() as f64;
        let (mean, variance): (Vec<f32>, Vec<f32>) = (0..w * h)
            .map(|i| {
                let m = reps.iter().map(|x| x[i] as f64).sum::<f64>() / r;
                let v =
                    reps.iter().map(|x| (x[i] as f64 - m).powi(2)).sum::<f64>() / ((r - 1.0) * r);
                (m as f32, v as f32)
            })
            .unzip();
        channels.push(EstimateChannel {
            name: name.clone(),
            mean,
            variance: Some(variance),
        });
    }
    let mean = Estimate {
        width: w,
        height: h,
        channels,
    };
    let report = compare_impl(&mean, Some(replicates), reference, opts)?;
    Ok((mean, report))
}

/// [`compare`], or with `replicates` (of which `ours` is the mean) [`compare_replicates`].
fn compare_impl(
    ours: &Estimate,
    replicates: Option<&[Estimate]>,
    reference: &Estimate,
    opts: &CompareOptions,
) -> Result<CompareReport, CompareError> {
    if (ours.width, ours.height) != (reference.width, reference.height) {
        return Err(CompareError::SizeMismatch {
            ours_w: ours.width,
            ours_h: ours.height,
            ref_w: reference.width,
            ref_h: reference.height,
        });
    }
    if opts.block_size == 0 {
        return Err(CompareError::Invalid("block size must be positive".into()));
    }
    let (w, h, bs) = (ours.width, ours.height, opts.block_size);
    let (bx_n, by_n) = (w.div_ceil(bs), h.div_ceil(bs));
    let mut channels = Vec::new();
    for name in &opts.channels {
        fn get<'e>(
            e: &'e Estimate,
            name: &str,
            which: &str,
        ) -> Result<&'e EstimateChannel, CompareError> {
            e.channel(name).ok_or_else(|| {
                CompareError::Invalid(format!("{which} estimate has no channel `{name}`"))
            })
        }
        let (o, r) = (
            get(ours, name, "our")?,
            get(reference, name, "the reference")?,
        );
        if o.mean.len() != w * h || r.mean.len() != w * h {
            return Err(CompareError::Invalid(format!(
                "channel `{name}` has the wrong size"
            )));
        }
        if o.variance.is_none() && r.variance.is_none() {
            return Err(CompareError::Invalid(format!(
                "no variance for channel `{name}` in either image: the block test needs at least \
                 one (write var.{name} channels or pass a variance file)"
            )));
        }
        let var_at = |c: &EstimateChannel, scale: f64, i: usize| -> f64 {
            c.variance.as_ref().map_or(0.0, |v| v[i] as f64 * scale)
        };
        let finite = |i: usize| o.mean[i].is_finite() && r.mean[i].is_finite();
        // The replicates' values of this channel, when our variances come from their spread.
        let reps: Option<Vec<&[f32]>> = replicates.map(|reps| {
            reps.iter()
                .map(|e| e.channel(name).map_or(&[][..], |c| c.mean.as_slice()))
                .collect()
        });
        // Degrees of freedom of our variance estimates (∞: from many samples per pixel).
        let nu_ours = reps
            .as_ref()
            .map_or(f64::INFINITY, |r| r.len() as f64 - 1.0);
        let nonfinite_ours = o.mean.iter().filter(|v| !v.is_finite()).count();
        let nonfinite_ref = r.mean.iter().filter(|v| !v.is_finite()).count();

        // Whole-image sums over pixels finite in both.
        let (mut so, mut sr, mut svar, mut rmse, mut n) = (0.0, 0.0, 0.0, 0.0, 0usize);
        for i in (0..w * h).filter(|&i| finite(i)) {
            let (a, b) = (o.mean[i] as f64, r.mean[i] as f64);
            so += a;
            sr += b;
            let v = var_at(o, opts.ours_var_scale, i) + var_at(r, opts.reference_var_scale, i);
            if v.is_finite() {
                svar += v;
            }
            rmse += (a - b) * (a - b) / (b * b + opts.rel_mse_epsilon);
            n += 1;
        }
        if let Some(reps) = &reps {
            // The spread of the replicates' image sums (their pixels are correlated).
            let pixels: Vec<usize> = (0..w * h).filter(|&i| finite(i)).collect();
            svar = replicate_var_of_mean(reps, &pixels)
                + pixels
                    .iter()
                    .map(|&i| var_at(r, opts.reference_var_scale, i))
                    .filter(|v| v.is_finite())
                    .sum::<f64>();
        }
        let mean_rel_diff = if sr != 0.0 {
            (so - sr) / sr
        } else if so == 0.0 {
            0.0
        } else {
            (so - sr).signum() * f64::INFINITY
        };
        let mean_rel_diff_se = if sr != 0.0 {
            svar.sqrt() / sr.abs()
        } else {
            f64::NAN
        };

        // Blocks.
        let mut block_z = vec![f64::NAN; bx_n * by_n];
        let (mut tested, mut equal, mut unknown) = (0usize, 0usize, 0usize);
        let (mut chi2, mut max_abs_z, mut max_z_block) = (0.0f64, 0.0f64, (0, 0));
        for by in 0..by_n {
            for bx in 0..bx_n {
                let (mut bo, mut br, mut vo, mut vr, mut m) = (0.0, 0.0, 0.0, 0.0, 0usize);
                let mut pixels = Vec::new();
                for y in by * bs..((by + 1) * bs).min(h) {
                    for x in bx * bs..((bx + 1) * bs).min(w) {
                        let i = y * w + x;
                        if !finite(i) {
                            continue;
                        }
                        bo += o.mean[i] as f64;
                        br += r.mean[i] as f64;
                        vo += var_at(o, opts.ours_var_scale, i);
                        vr += var_at(r, opts.reference_var_scale, i);
                        m += 1;
                        pixels.push(i);
                    }
                }
                if m == 0 {
                    continue;
                }
                if let Some(reps) = &reps {
                    vo = replicate_var_of_mean(reps, &pixels);
                }
                // Welch–Satterthwaite: the reference's variance counts as exact.
                let nu = if vo > 0.0 {
                    nu_ours * ((vo + vr) / vo).powi(2)
                } else {
                    f64::INFINITY
                };
                let m = m as f64;
                let v = (vo + vr) / (m * m);
                if v.is_nan() || v < 0.0 {
                    unknown += 1;
                    continue;
                }
                let d = (bo - br) / m;
                if v == 0.0 && d == 0.0 {
                    equal += 1;
                    block_z[by * bx_n + bx] = 0.0;
                    continue;
                }
                let z = z_score_t(d, v, nu);
                block_z[by * bx_n + bx] = z;
                tested += 1;
                chi2 += z * z;
                if z.abs() > max_abs_z {
                    max_abs_z = z.abs();
                    max_z_block = (bx, by);
                }
            }
        }
        let (chi2_p, max_z_p) = if tested == 0 {
            (1.0, 1.0)
        } else {
            (
                stats::chi2_sf(chi2, tested as f64),
                (tested as f64 * stats::normal_two_sided_p(max_abs_z)).min(1.0),
            )
        };

        let mut reasons = Vec::new();
        if nonfinite_ours > 0 {
            reasons.push(format!("{nonfinite_ours} non-finite pixels in ours"));
        }
        if nonfinite_ref > 0 {
            reasons.push(format!(
                "{nonfinite_ref} non-finite pixels in the reference"
            ));
        }
        // Written as "not above" so that a NaN statistic fails too.
        let above = |p: f64, threshold: f64| p > threshold;
        if !above(chi2_p, opts.alpha) {
            reasons.push(format!("p(χ²) = {chi2_p:.3e} ≤ α = {}", opts.alpha));
        }
        if !above(max_z_p, opts.alpha) {
            reasons.push(format!(
                "max |z| = {max_abs_z:.2} at block {max_z_block:?}: p = {max_z_p:.3e} ≤ α"
            ));
        }
        if !above(opts.max_mean_rel_diff, mean_rel_diff.abs()) {
            reasons.push(format!(
                "mean rel. diff {:+.3} % beyond ±{:.3} %",
                100.0 * mean_rel_diff,
                100.0 * opts.max_mean_rel_diff
            ));
        }
        let n = n.max(1) as f64;
        channels.push(ChannelReport {
            name: name.clone(),
            mean_ours: so / n,
            mean_ref: sr / n,
            mean_rel_diff,
            mean_rel_diff_se,
            rel_mse: rmse / n,
            blocks_tested: tested,
            blocks_equal: equal,
            blocks_unknown: unknown,
            chi2,
            chi2_p,
            max_abs_z,
            max_z_block,
            max_z_p,
            nonfinite_ours,
            nonfinite_ref,
            ours_has_variance: o.variance.is_some(),
            ref_has_variance: r.variance.is_some(),
            block_z,
            pass: reasons.is_empty(),
            reasons,
        });
    }
    let pass = channels.iter().all(|c| c.pass);
    Ok(CompareReport {
        width: w,
        height: h,
        block_size: bs,
        blocks_x: bx_n,
        blocks_y: by_n,
        alpha: opts.alpha,
        max_mean_rel_diff: opts.max_mean_rel_diff,
        channels,
        pass,
    })
}

impl fmt::Display for CompareReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}×{} px, {}×{} px blocks ({}×{}), α = {}, |mean rel. diff| < {:.2} %",
            self.width,
            self.height,
            self.block_size,
            self.block_size,
            self.blocks_x,
            self.blocks_y,
            self.alpha,
            100.0 * self.max_mean_rel_diff
        )?;
        writeln!(
            f,
            "{:<4} {:>12} {:>12} {:>21} {:>9} {:>7} {:>7} {:>9} {:>7} {:>9} {:>9}  verdict",
            "ch",
            "mean ours",
            "mean ref",
            "rel. diff (±1σ)",
            "relMSE",
            "blocks",
            "χ²/dof",
            "p(χ²)",
            "max|z|",
            "at block",
            "p(max)"
        )?;
        for c in &self.channels {
            let rd = format!(
                "{:+.3}% (±{:.3}%)",
                100.0 * c.mean_rel_diff,
                100.0 * c.mean_rel_diff_se
            );
            let dof = if c.blocks_tested > 0 {
                format!("{:.3}", c.chi2 / c.blocks_tested as f64)
            } else {
                "-".into()
            };
            writeln!(
                f,
                "{:<4} {:>12.6e} {:>12.6e} {:>21} {:>9.3e} {:>7} {:>7} {:>9.3e} {:>7.2} {:>9} {:>9.3e}  {}",
                c.name,
                c.mean_ours,
                c.mean_ref,
                rd,
                c.rel_mse,
                c.blocks_tested,
                dof,
                c.chi2_p,
                c.max_abs_z,
                format!("{},{}", c.max_z_block.0, c.max_z_block.1),
                c.max_z_p,
                if c.pass { "ok" } else { "FAIL" }
            )?;
        }
        for c in &self.channels {
            let mut notes = Vec::new();
            if c.blocks_equal > 0 {
                notes.push(format!(
                    "{} blocks equal with zero variance skipped",
                    c.blocks_equal
                ));
            }
            if c.blocks_unknown > 0 {
                notes.push(format!(
                    "{} blocks with unknown variance skipped",
                    c.blocks_unknown
                ));
            }
            if !c.ours_has_variance {
                notes.push("no variance for ours: taken as 0".into());
            }
            if !c.ref_has_variance {
                notes.push("no variance for the reference: taken as 0".into());
            }
            notes.extend(c.reasons.iter().cloned());
            if !notes.is_empty() {
                writeln!(f, "  {}: {}", c.name, notes.join("; "))?;
            }
        }
        write!(f, "verdict: {}", if self.pass { "PASS" } else { "FAIL" })
    }
}

#[cfg(test)]
mod tests;
