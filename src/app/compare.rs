//! `neumann compare OURS.exr REF.exr`: the block test from the command line.

use super::outputs::{Format, Named};
use neumann::compare::{CompareOptions, compare_files, load_estimate, write_comparison_png};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// Our render (EXR; variance from --ours-var, else its `var.*` channels, else OURS with
    /// `.var.exr` if it exists).
    pub ours: PathBuf,
    /// The reference render (EXR).
    pub reference: PathBuf,
    /// Variance-of-the-mean EXR for our render.
    #[arg(long)]
    pub ours_var: Option<PathBuf>,
    /// Variance-of-the-mean EXR for the reference (default: REF with `.var.exr` if it exists).
    #[arg(long)]
    pub ref_var: Option<PathBuf>,
    /// Block edge in pixels.
    #[arg(long, default_value_t = 8)]
    pub block: usize,
    /// Significance level.
    #[arg(long, default_value_t = 0.001)]
    pub alpha: f64,
    /// Largest accepted |mean relative difference| per channel.
    #[arg(long, default_value_t = 0.005)]
    pub max_mean_rel_diff: f64,
    /// Write neumann | reference | z-map as a PNG.
    #[arg(long, value_name = "OUT.png")]
    pub png: Option<PathBuf>,
    /// Instead of the statistical test, check that the two are the same image up to
    /// floating-point rounding: every channel of every pixel within this relative difference
    /// (of the larger of the two values, or of 1e-3 × the channel's mean magnitude where both
    /// are smaller), with the same channels and size. E.g. a merge of a render's sample ranges
    /// against the single render.
    #[arg(long, value_name = "REL")]
    pub max_pixel_rel_diff: Option<f64>,
}

/// Runs the comparison and prints the report; `Ok(true)` when the images agree.
pub fn run(a: &CompareArgs) -> Result<bool, String> {
    if a.block == 0 {
        return Err("--block must be >= 1".into());
    }
    if !(a.alpha > 0.0 && a.alpha < 1.0) {
        return Err(format!("--alpha must be in (0, 1), got {}", a.alpha));
    }
    if let Some(tol) = a.max_pixel_rel_diff {
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(format!(
                "--max-pixel-rel-diff must be a number >= 0, got {tol}"
            ));
        }
        return pixel_diff(a, tol);
    }
    let opts = CompareOptions {
        block_size: a.block,
        alpha: a.alpha,
        max_mean_rel_diff: a.max_mean_rel_diff,
        ..Default::default()
    };
    let ref_var = a.ref_var.clone().or_else(|| sibling_variance(&a.reference));
    // Our render carries its variance as channels (`render --variance`); a render written
    // without them (e.g. a second Mitsuba reference) may have a `.var.exr` beside it.
    let ours_var = match (&a.ours_var, sibling_variance(&a.ours)) {
        (Some(v), _) => Some(v.clone()),
        (None, Some(sib)) => {
            let probe = load_estimate(&a.ours, None, &opts.channels).map_err(|e| e.to_string())?;
            probe
                .channels
                .iter()
                .all(|c| c.variance.is_none())
                .then_some(sib)
        }
        (None, None) => None,
    };
    if let Some(png) = &a.png {
        let mut inputs = vec![Named::new("OURS", &a.ours), Named::new("REF", &a.reference)];
        inputs.extend(
            ours_var
                .as_deref()
                .map(|p| Named::new("the variance of OURS", p)),
        );
        inputs.extend(
            ref_var
                .as_deref()
                .map(|p| Named::new("the variance of REF", p)),
        );
        super::outputs::check(&inputs, &[Named::writing("--png", png, Format::Png)])?;
    }
    let report = compare_files(
        &a.ours,
        ours_var.as_deref(),
        &a.reference,
        ref_var.as_deref(),
        &opts,
    )
    .map_err(|e| e.to_string())?;
    println!("{report}");
    if let Some(png) = &a.png {
        let o = load_estimate(&a.ours, ours_var.as_deref(), &opts.channels)
            .map_err(|e| e.to_string())?;
        let r = load_estimate(&a.reference, ref_var.as_deref(), &opts.channels)
            .map_err(|e| e.to_string())?;
        write_comparison_png(png, &o, &r, &opts).map_err(|e| e.to_string())?;
    }
    Ok(report.pass)
}

/// `X.var.exr` beside `X.exr`, if it exists.
fn sibling_variance(image: &std::path::Path) -> Option<PathBuf> {
    let stem = image.file_stem()?.to_str()?;
    let p = image.with_file_name(format!("{stem}.var.exr"));
    p.is_file().then_some(p)
}

/// `--max-pixel-rel-diff`: the same image up to rounding, channel by channel.
fn pixel_diff(a: &CompareArgs, tol: f64) -> Result<bool, String> {
    use neumann::film::Image;
    let ours = Image::read_exr(&a.ours).map_err(|e| e.to_string())?;
    let reference = Image::read_exr(&a.reference).map_err(|e| e.to_string())?;
    if (ours.width, ours.height) != (reference.width, reference.height) {
        return Err(format!(
            "{} is {}×{}, {} is {}×{}",
            a.ours.display(),
            ours.width,
            ours.height,
            a.reference.display(),
            reference.width,
            reference.height
        ));
    }
    let (mut n0, mut n1) = (ours.channel_names(), reference.channel_names());
    n0.sort();
    n1.sort();
    if n0 != n1 {
        return Err(format!(
            "{} has the channels {}, {} has {}",
            a.ours.display(),
            n0.join(", "),
            a.reference.display(),
            n1.join(", ")
        ));
    }
    let mut pass = true;
    for name in n0 {
        let (x, r) = (
            ours.channel(name).unwrap(),
            reference.channel(name).unwrap(),
        );
        let finite = r.iter().filter(|v| v.is_finite());
        let mean =
            finite.clone().map(|v| v.abs() as f64).sum::<f64>() / finite.count().max(1) as f64;
        let floor = 1e-3 * mean;
        let (mut worst, mut at, mut over) = (0.0f64, 0usize, 0usize);
        for (i, (&p, &q)) in x.iter().zip(r).enumerate() {
            let (p, q) = (p as f64, q as f64);
            let d = if p.is_nan() && q.is_nan() {
                0.0
            } else {
                (p - q).abs() / p.abs().max(q.abs()).max(floor).max(f64::MIN_POSITIVE)
            };
            let d = if d.is_nan() { f64::INFINITY } else { d };
            if d > tol {
                over += 1;
            }
            if d > worst {
                (worst, at) = (d, i);
            }
        }
        let (px, py) = (at % ours.width, at / ours.width);
        println!(
            "{name:>10}: max relative difference {worst:.3e} at pixel ({px}, {py}); {over} \
             pixels above {tol:e}"
        );
        pass &= over == 0;
    }
    println!(
        "{}",
        if pass {
            "PASS: the same image up to rounding"
        } else {
            "FAIL"
        }
    );
    Ok(pass)
}
