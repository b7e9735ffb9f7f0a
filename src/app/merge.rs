//! `neumann merge PIECES… -o OUT.exr [--state MERGED.piece]`: the pieces of a farm render
//! ([`super::pieces`]) added up into one image.
//!
//! Every piece's header is read and checked before any sum is added: all must be of the same
//! scene (digest of its description and files), frame, resolution, filter, spectral bands,
//! sampler and layout, channels and neumann version, and no two may hold a common sample (the
//! same seed, pixel and sample index); each refusal is one line naming the files. A piece whose
//! sample ranges are all already held, identically (same id: the checksum of the file they were
//! first written in), by another input is merged once: a requeued task's rerun writes the same
//! piece, and a merged state given again with its own pieces changes nothing. So merge is
//! idempotent, and the pieces are added in an order fixed by their ranges, not by the command
//! line, so that the same set of pieces gives the same bits. Sums are weighted by their filter
//! weights, i.e. by sample count; windows are placed in the frame; the variance of the mean
//! comes from the pooled second moments. `--state` writes the merged film state, which a later
//! merge takes with more pieces (a reference refined across days).

use super::outputs::{Format, Named, check};
use crate::Failure;
use neumann::film::{
    ExrCompression, ExrOptions, Film, FilmOptions, MetaValue, RenderInfo, SampleRange, StateHeader,
    StateInfo,
};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Pieces: film states written by `render --samples K/N` or `--crop`, or by `merge --state`.
    #[arg(required = true, value_name = "PIECES")]
    pub pieces: Vec<PathBuf>,
    /// The merged image (EXR, with the channels the pieces' render asked for).
    #[arg(short, long, value_name = "OUT.exr")]
    pub output: Option<PathBuf>,
    /// Also write the merged film state: a piece that a later merge takes with more pieces.
    #[arg(long, value_name = "MERGED.piece")]
    pub state: Option<PathBuf>,
    /// Also write an sRGB PNG preview.
    #[arg(long, value_name = "OUT.png")]
    pub preview: Option<PathBuf>,
    /// Pixel compression of the EXR (as `render --exr-compression`).
    #[arg(long, value_enum, default_value = "none")]
    pub exr_compression: ExrCompression,
    /// Exposure multiplier for the PNG preview.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// Print nothing but errors and warnings.
    #[arg(short, long)]
    pub quiet: bool,
}

/// A piece given on the command line, with its header.
struct Piece {
    path: PathBuf,
    header: StateHeader,
}

/// The pieces to add, in the order to add them, and the ones skipped as already held.
#[derive(Debug)]
pub struct Plan {
    pub add: Vec<usize>,
    /// (skipped, the input that holds its ranges)
    pub skipped: Vec<(usize, usize)>,
}

pub fn run(a: &MergeArgs) -> Result<(), Failure> {
    let write_failed = |e: neumann::film::FilmError| Failure {
        msg: e.to_string(),
        code: 1,
    };
    check_and_merge(a, write_failed)
}

fn check_and_merge(
    a: &MergeArgs,
    write_failed: impl Fn(neumann::film::FilmError) -> Failure,
) -> Result<(), Failure> {
    if a.output.is_none() && a.state.is_none() {
        return Err("merge needs -o OUT.exr, --state MERGED.piece, or both".into());
    }
    if !(a.exposure.is_finite() && a.exposure > 0.0) {
        return Err(format!("--exposure must be > 0, got {}", a.exposure).into());
    }
    let inputs: Vec<Named> = (a.pieces.iter())
        .map(|p| Named::new("a piece", p))
        .collect();
    let mut outputs = Vec::new();
    for (flag, path, format) in [
        ("-o", &a.output, Format::Exr),
        ("--state", &a.state, Format::Piece),
        ("--preview", &a.preview, Format::Png),
    ] {
        outputs.extend(path.as_deref().map(|p| Named::writing(flag, p, format)));
    }
    check(&inputs, &outputs)?;

    let pieces: Vec<Piece> = (a.pieces.iter())
        .map(|p| {
            Film::read_state_header(p)
                .map(|header| Piece {
                    path: p.clone(),
                    header,
                })
                .map_err(|e| e.to_string())
        })
        .collect::<Result<_, _>>()?;
    check_compatible(&pieces)?;
    let plan = plan(&pieces)?;
    let first = &pieces[plan.add[0]].header;
    let options = first.options;
    let bytes = Film::peak_bytes(&options, &ExrOptions::default())
        + (plan.add.iter())
            .map(|&i| {
                let h = &pieces[i].header;
                Film::peak_bytes(
                    &FilmOptions {
                        width: h.window.width(),
                        height: h.window.height(),
                        ..options
                    },
                    &ExrOptions::default(),
                )
            })
            .max()
            .unwrap_or(0);
    super::limits::check_memory(
        &format!("merging into the {}×{} film", options.width, options.height),
        bytes,
    )?;

    let mut film = Film::new(options);
    let mut info = StateInfo {
        seconds: 0.0,
        paths: 0,
        rays: 0,
        shadow_rays: 0,
        ranges: Vec::new(),
        ..first.info.clone()
    };
    for &i in &plan.add {
        let p = &pieces[i];
        let (piece, pinfo) = Film::read_state(&p.path).map_err(|e| e.to_string())?;
        if pinfo != p.header.info || piece.window() != p.header.window {
            return Err(format!("{}: changed while it was being merged", p.path.display()).into());
        }
        film.merge_film(&piece);
        info.seconds += pinfo.seconds;
        info.paths += pinfo.paths;
        info.rays += pinfo.rays;
        info.shadow_rays += pinfo.shadow_rays;
        info.ranges.extend(pinfo.ranges);
    }
    info.ranges.sort();
    let coverage = Coverage::of(&info.ranges, options.width, options.height);
    let say = |msg: String| {
        if !a.quiet {
            eprintln!("neumann: {msg}");
        }
    };
    for &(s, by) in &plan.skipped {
        say(format!(
            "{}: already merged (its samples are {}'s), counted once",
            pieces[s].path.display(),
            pieces[by].path.display()
        ));
    }
    if coverage.uncovered > 0 {
        eprintln!(
            "neumann: warning: {} of the {}×{} pixels are in no piece's window: they are black",
            coverage.uncovered, options.width, options.height
        );
    }
    if coverage.min != coverage.max {
        eprintln!(
            "neumann: warning: the pixels hold between {} and {} samples: the pieces cover the \
             frame unevenly",
            coverage.min, coverage.max
        );
    }
    if film.nonfinite_count() > 0 {
        eprintln!(
            "neumann: warning: the pieces dropped {} NaN or infinite samples (the renders listed \
             them)",
            film.nonfinite_count()
        );
    }
    if let Some(p) = &a.state {
        film.write_state(p, &info).map_err(&write_failed)?;
    }
    if let Some(p) = &a.preview {
        film.write_png(p, a.exposure).map_err(&write_failed)?;
    }
    if let Some(p) = &a.output {
        film.write_exr(
            p,
            &exr_options(&info, &coverage, film.options(), a.exr_compression),
        )
        .map_err(&write_failed)?;
    }
    let written: Vec<String> = [&a.output, &a.state, &a.preview]
        .into_iter()
        .flatten()
        .map(|p| p.display().to_string())
        .collect();
    say(format!(
        "merged {} ({}{}): {} spp per pixel{} over {}×{}{} -> {}",
        count(plan.add.len(), "piece"),
        count(info.ranges.len(), "sample range"),
        match plan.skipped.len() {
            0 => String::new(),
            n => format!(", {n} already merged"),
        },
        coverage.min,
        if coverage.min != coverage.max {
            format!(" (up to {})", coverage.max)
        } else {
            String::new()
        },
        options.width,
        options.height,
        match &info.animation {
            Some(f) => format!(", frame {}", f.frame),
            None => String::new(),
        },
        written.join(", ")
    ));
    Ok(())
}

/// The EXR of a merged state: the channels its render asked for, and its header attributes
/// (spp: the fewest samples any covered pixel holds; every seed; the summed render time).
fn exr_options(
    info: &StateInfo,
    coverage: &Coverage,
    options: &FilmOptions,
    compression: ExrCompression,
) -> ExrOptions {
    let mut seeds: Vec<u64> = info.ranges.iter().map(|r| r.seed).collect();
    seeds.dedup();
    let render = RenderInfo {
        spp: coverage.min,
        seed: seeds.first().copied().unwrap_or(0),
        render_time_s: info.seconds,
        scene_file: info.scene_file.clone(),
        frame: info.animation,
    };
    let mut metadata = render.metadata();
    if seeds.len() > 1 {
        let all: Vec<String> = seeds.iter().map(|s| s.to_string()).collect();
        for (k, v) in metadata.iter_mut() {
            if k == "neumann.seed" {
                *v = MetaValue::Text(all.join(","));
            }
        }
    }
    metadata.push((
        "neumann.pieces".into(),
        MetaValue::int(info.ranges.len() as i64),
    ));
    ExrOptions {
        color: info.color,
        spectral: options.spectral_bands > 0,
        variance: info.variance,
        metadata,
        compression,
    }
}

/// The samples per pixel the ranges give, over the frame.
struct Coverage {
    /// Fewest and most samples of a pixel in some window.
    min: u32,
    max: u32,
    /// Pixels in no window.
    uncovered: u64,
}

impl Coverage {
    fn of(ranges: &[SampleRange], width: u32, height: u32) -> Self {
        let mut spp = vec![0u64; width as usize * height as usize];
        for r in ranges {
            for y in r.window.y0..r.window.y1 {
                let row = y as usize * width as usize;
                for s in &mut spp[row + r.window.x0 as usize..row + r.window.x1 as usize] {
                    *s += r.spp() as u64;
                }
            }
        }
        let covered = spp.iter().copied().filter(|&s| s > 0);
        let min = covered.clone().min().unwrap_or(0);
        let max = covered.max().unwrap_or(0);
        Coverage {
            min: min.min(u32::MAX as u64) as u32,
            max: max.min(u32::MAX as u64) as u32,
            uncovered: spp.iter().filter(|&&s| s == 0).count() as u64,
        }
    }
}

/// Refuses pieces that are not of one render: one line naming the first piece and the other.
fn check_compatible(pieces: &[Piece]) -> Result<(), String> {
    let (p0, h0) = (&pieces[0].path, &pieces[0].header);
    for p in &pieces[1..] {
        let h = &p.header;
        let (i0, i) = (&h0.info, &h.info);
        let differ = |what: String| {
            Err(format!(
                "{} and {}: {what}; pieces of one image only can be merged",
                p0.display(),
                p.path.display()
            ))
        };
        if i.version != i0.version {
            return differ(format!(
                "written by neumann {} and {}",
                i0.version, i.version
            ));
        }
        let (o0, o) = (&h0.options, &h.options);
        if (o.width, o.height) != (o0.width, o0.height) {
            return differ(format!(
                "frames of {}×{} and {}×{} pixels",
                o0.width, o0.height, o.width, o.height
            ));
        }
        if i.frame != i0.frame {
            return differ(format!("frames {} and {}", i0.frame, i.frame));
        }
        if i.scene_digest != i0.scene_digest {
            return differ(format!(
                "pieces of different scenes ({} and {}, or the scene or its meshes changed \
                 between the renders)",
                i0.scene_file, i.scene_file
            ));
        }
        if o.filter != o0.filter || o.spectral_bands != o0.spectral_bands {
            return differ("another reconstruction filter or number of spectral bands".into());
        }
        if i.sampler != i0.sampler {
            return differ(format!("the {} and {} samplers", i0.sampler, i.sampler));
        }
        if i.sampler == "zsobol" && i.layout_spp != i0.layout_spp {
            return differ(format!(
                "zsobol laid out for {} and {} spp (its sample indices depend on it)",
                i0.layout_spp, i.layout_spp
            ));
        }
        if (i.color, i.variance) != (i0.color, i0.variance) {
            return differ("renders asking for different channels (--channels, --variance)".into());
        }
    }
    Ok(())
}

/// Which pieces to add and in which order; refuses overlapping samples.
fn plan(pieces: &[Piece]) -> Result<Plan, String> {
    // Pieces holding more ranges first, so that a merged state is kept and the pieces it
    // already holds are recognised as such; then a fixed order by their ranges.
    let key = |i: usize| {
        let r = &pieces[i].header.info.ranges;
        (std::cmp::Reverse(r.len()), r.iter().min().cloned(), i)
    };
    let mut order: Vec<usize> = (0..pieces.len()).collect();
    order.sort_by_key(|&i| key(i));
    let mut held: Vec<(SampleRange, usize)> = Vec::new();
    let mut add = Vec::new();
    let mut skipped = Vec::new();
    for i in order {
        let ranges = &pieces[i].header.info.ranges;
        let known: Vec<Option<usize>> = (ranges.iter())
            .map(|r| held.iter().find(|(h, _)| h == r).map(|(_, by)| *by))
            .collect();
        if let Some(Some(by)) = known.first()
            && known.iter().all(|k| k.is_some())
        {
            skipped.push((i, *by));
            continue;
        }
        for r in ranges {
            if let Some((h, by)) = held.iter().find(|(h, _)| r.overlaps(h)) {
                return Err(format!(
                    "{} and {} overlap: both hold samples {}..{} of pixels [{}] at seed {} (merge \
                     disjoint sample ranges or windows only)",
                    pieces[*by].path.display(),
                    pieces[i].path.display(),
                    h.start.max(r.start),
                    h.end.min(r.end),
                    overlap_text(&h.window, &r.window),
                    r.seed
                ));
            }
        }
        held.extend(ranges.iter().map(|r| (r.clone(), i)));
        add.push(i);
    }
    // The sums are added in an order fixed by the ranges, whatever the command line's order.
    add.sort_by_key(|&i| pieces[i].header.info.ranges.iter().min().cloned());
    Ok(Plan { add, skipped })
}

/// The common pixels of two windows, as `X0,X1,Y0,Y1`.
fn overlap_text(a: &neumann::film::TileRect, b: &neumann::film::TileRect) -> String {
    format!(
        "{},{},{},{}",
        a.x0.max(b.x0),
        a.x1.min(b.x1),
        a.y0.max(b.y0),
        a.y1.min(b.y1)
    )
}

/// "1 piece", "3 pieces".
fn count(n: usize, what: &str) -> String {
    match n {
        1 => format!("1 {what}"),
        n => format!("{n} {what}s"),
    }
}
