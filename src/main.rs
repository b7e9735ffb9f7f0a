//! The `neumann` command line.

mod app;

use app::SamplerArg;
use app::frames::{FramePattern, FrameRange};
use clap::{Parser, Subcommand, ValueEnum};
use neumann::film::{ExrCompression, ExrOptions, FrameInfo, OutputColor, RenderInfo};
use neumann::render::{Progress, RenderOutput, RenderSettings, SamplerType, Silent, render};
use neumann::scene;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

mod progress_bar;

/// The scene `neumann` renders when run without arguments.
const DEFAULT_SCENE: &str = include_str!("../scenes/default.json");

#[derive(Parser)]
#[command(
    name = "neumann",
    version,
    about = "A spectral path tracer validated against Mitsuba 3"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Clone, Copy, ValueEnum)]
enum Channels {
    Rgb,
    Xyz,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene file (JSON).
    scene: PathBuf,
    /// Output EXR (default: the scene's name with .exr, in the working directory; with --frames,
    /// NAME_%04d.exr). For a scene with an `animation` block a frame pattern: %d, %4d or %04d
    /// is the frame number, %% a literal %.
    #[arg(short, long, value_name = "OUT.exr")]
    output: Option<PathBuf>,
    /// Render the frames A to B-1 of the scene's `animation` (N: frame N alone), each to -o with
    /// its number; frames whose EXR is already complete are skipped, so a stopped sequence
    /// resumes. Without it, an animated scene renders frame 0.
    #[arg(long, value_name = "A..B")]
    frames: Option<String>,
    /// Samples per pixel (default: the scene's sampler.sample_count); with --time-budget, the maximum.
    #[arg(long)]
    spp: Option<u32>,
    /// Random seed (default: the scene's sampler.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Sample generator (default: the scene's sampler.type): independent, zsobol (Owen-scrambled
    /// Sobol' in Morton order: lower noise at equal spp, spread as blue noise; best at
    /// power-of-two spp), or paddedsobol (the same points per pixel, pixels randomised apart:
    /// as low a noise per pixel, cheaper per sample).
    #[arg(long, value_enum)]
    sampler: Option<SamplerArg>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Render progressive passes until this many seconds of wall-clock time are spent (per frame).
    #[arg(long, value_name = "SECONDS")]
    time_budget: Option<f64>,
    /// Also write an sRGB PNG preview (a frame pattern, as -o, for an animated scene).
    #[arg(long, value_name = "OUT.png")]
    preview: Option<PathBuf>,
    /// Colour channels of the EXR.
    #[arg(long, value_enum, default_value = "rgb")]
    channels: Channels,
    /// Pixel compression of the EXR, all lossless: none (float32 renders barely compress: ZIP
    /// saved 2–7 % for 12–25 ms per 256² image), zip (OpenEXR's default) or piz.
    #[arg(long, value_enum, default_value = "none")]
    exr_compression: ExrCompression,
    /// Add N equal spectral bands over 360–830 nm as extra channels (OpenEXR spectral layout).
    #[arg(long, value_name = "N", default_value_t = 0)]
    spectral_bands: u32,
    /// Write the per-pixel variance of the mean as extra channels (var.R, var.G, var.B),
    /// estimated from the spread of the pixel's samples: valid for the independent sampler only
    /// (with zsobol or paddedsobol the samples are correlated, and a warning says so).
    #[arg(long)]
    variance: bool,
    /// Write the film state (sums, weights, second moments, spp, seed, scene digest) every
    /// SECONDS, between passes, and on SIGINT/SIGTERM, to the output with the extension .ckpt
    /// (-o out/a.exr -> out/a.ckpt), atomically; removed once the final EXR is written.
    #[arg(long, value_name = "SECONDS")]
    checkpoint: Option<f64>,
    /// Continue the render a checkpoint holds (of this scene, at its seed and sampler) up to
    /// --spp (or the scene's spp, or --time-budget).
    #[arg(long, value_name = "CKPT")]
    resume: Option<PathBuf>,
    /// Render one pixel only, on one thread, and print each of its samples (wavelengths and
    /// radiance): a NaN a render reports can be replayed under a debugger, as pbrt's --pixel.
    /// Writes an image only with -o (the rest of it black).
    #[arg(long, value_name = "X,Y")]
    pixel: Option<String>,
    /// With --pixel: only this sample (0-based index, as a render's NaN warning lists it).
    #[arg(long, value_name = "N", requires = "pixel")]
    sample: Option<u32>,
    /// Render the K-th (1-based) of N disjoint sample ranges of the spp, as a piece of a farm
    /// render: a film state (-o, default SCENE_sKofN.piece) that `neumann merge` adds up with
    /// the others into the image a single render of the spp gives.
    #[arg(long, value_name = "K/N")]
    samples: Option<String>,
    /// Render only the frame's pixels [X0, X1) × [Y0, Y1), as a piece of a farm render (a film
    /// state, as --samples; the merge of the windows is the full frame's image, bit for bit).
    #[arg(long, value_name = "X0,X1,Y0,Y1")]
    crop: Option<String>,
    /// Exposure multiplier for the PNG preview.
    #[arg(long, default_value_t = 1.0)]
    exposure: f32,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
    /// Print ray and path counters, and the scene load time and the BVH build time within it.
    #[arg(long)]
    stats: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to EXR.
    Render(RenderArgs),
    /// Write an animated preview (APNG) of a rendered sequence: the frames' EXRs tone-mapped as
    /// render --preview maps them, optionally shrunk (--width), looping at the scene's fps.
    Animate(app::animate::AnimateArgs),
    /// Compare a render with a reference (block z-test, mean relative difference).
    Compare(app::compare::CompareArgs),
    /// Merge pieces of a farm render (render --samples K/N, --crop) into one image, weighted by
    /// sample count; with --state, also into a film state that later merges can take.
    Merge(app::merge::MergeArgs),
    /// Compare every scene with its Mitsuba reference; write validation/report.md and PNGs.
    Validate(app::validate::ValidateArgs),
    /// Print a scene's canonical description (JSON): every default filled in, presets, references
    /// and transforms resolved, checked as a render checks it.
    Scene {
        /// Scene file (JSON).
        scene: PathBuf,
        /// The canonical description (the only output for now).
        #[arg(long, required = true)]
        canonical: bool,
        /// The static scene at this scene time: every keyed `to_world` interpolated, the
        /// shutter closed there (what the Mitsuba reference tool renders for one instant).
        #[arg(long, value_name = "TIME", value_parser = finite_f32)]
        at_time: Option<f32>,
    },
    /// Print the built-in named spectra: conductor presets (η, k) and Sellmeier glasses.
    Spectra {
        /// As JSON: {name: {eta: [[λ, v], ...], k: [[λ, v], ...]}}.
        #[arg(long)]
        json: bool,
    },
}

struct Failure {
    msg: String,
    code: u8,
}

impl Failure {
    fn user(msg: impl std::fmt::Display) -> Self {
        Self {
            msg: msg.to_string(),
            code: 2,
        }
    }
}

/// A message alone is a refusal of bad input (exit 2).
impl From<String> for Failure {
    fn from(msg: String) -> Self {
        Failure::user(msg)
    }
}

impl From<&str> for Failure {
    fn from(msg: &str) -> Self {
        Failure::user(msg)
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_error(e),
    };
    let result =
        match cli.command {
            None => render_default(),
            Some(Command::Render(args)) => run_render(&args),
            Some(Command::Animate(args)) => app::animate::run(&args).map_err(Failure::user),
            Some(Command::Merge(args)) => app::merge::run(&args),
            Some(Command::Compare(args)) => app::compare::run(&args)
                .map_err(Failure::user)
                .and_then(|ok| {
                    ok.then_some(()).ok_or(Failure {
                        msg: "the images disagree".into(),
                        code: 1,
                    })
                }),
            Some(Command::Scene { scene, at_time, .. }) => print_canonical(&scene, at_time),
            Some(Command::Spectra { json }) => print_spectra(json),
            Some(Command::Validate(args)) => app::validate::run(&args)
                .map_err(Failure::user)
                .and_then(|ok| {
                    ok.then_some(()).ok_or(Failure {
                        msg: "some scenes disagree with Mitsuba (see validation/report.md)".into(),
                        code: 1,
                    })
                }),
        };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("neumann: {}", f.msg);
            ExitCode::from(f.code)
        }
    }
}

/// A command-line error as one line on stderr, exit 2 (clap's own message spans several
/// lines: the error, a tip, the usage); `--help` and `--version` print as clap prints them.
fn clap_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
        || e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    {
        let _ = e.print();
        return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
    }
    let text = e.render().to_string();
    // The message is the paragraph before the first blank line; the usage line says which
    // command's --help to try.
    let message: Vec<&str> = (text.lines())
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    let message = message.join(" ");
    let message = message.strip_prefix("error: ").unwrap_or(&message);
    let usage = (text.lines())
        .find_map(|l| l.trim().strip_prefix("Usage: "))
        .and_then(|u| {
            let words: Vec<&str> = u
                .split_whitespace()
                .take_while(|w| !w.starts_with(['[', '<']))
                .collect();
            (!words.is_empty()).then(|| words.join(" "))
        })
        .unwrap_or_else(|| {
            // Without a usage line (a bad value), the subcommand given, if it is one.
            use clap::CommandFactory;
            let given = std::env::args().nth(1).unwrap_or_default();
            match Cli::command()
                .get_subcommands()
                .any(|c| c.get_name() == given)
            {
                true => format!("neumann {given}"),
                false => "neumann".into(),
            }
        });
    eprintln!("neumann: {message} (see `{usage} --help`)");
    ExitCode::from(2)
}

fn render_default() -> Result<(), Failure> {
    let file = Path::new("<embedded>/scenes/default.json");
    let desc = scene::parse_str(DEFAULT_SCENE, file).map_err(Failure::user)?;
    let settings = RenderSettings::from_desc(&desc, file).map_err(Failure::user)?;
    let sc = scene::build(&desc, file, Path::new(".")).map_err(Failure::user)?;
    use app::outputs::Named;
    let (exr, png) = (Path::new("render.exr"), Path::new("render.png"));
    app::outputs::check(
        &[],
        &[Named::new("render.exr", exr), Named::new("render.png", png)],
    )
    .map_err(Failure::user)?;
    eprintln!("neumann: rendering the default scene to render.exr and render.png");
    app::checkpoint::install_stop_handler();
    let out = render(&sc, &settings, &progress_bar::Bar::default());
    report(&out);
    if out.interrupted && out.spp == 0 {
        return Err(Failure {
            msg: "interrupted before the first pass was complete: nothing written".into(),
            code: 130,
        });
    }
    let info = RenderInfo {
        spp: out.spp,
        seed: settings.seed,
        render_time_s: out.seconds,
        scene_file: file.display().to_string(),
        frame: None,
    };
    let opts = ExrOptions {
        metadata: info.metadata(),
        ..Default::default()
    };
    out.film.write_exr(exr, &opts).map_err(Failure::user)?;
    out.film.write_png(png, 1.0).map_err(Failure::user)?;
    if out.interrupted {
        return Err(Failure {
            msg: format!(
                "interrupted: wrote the {} spp rendered so far to render.exr and render.png",
                out.spp
            ),
            code: 130,
        });
    }
    Ok(())
}

fn report(out: &neumann::render::RenderOutput) {
    let s = &out.stats;
    eprintln!(
        "neumann: {} spp in {:.2} s: {:.2} M paths/s, {:.2} M rays/s",
        out.spp,
        out.seconds,
        s.paths as f64 / out.seconds / 1e6,
        (s.rays + s.shadow_rays) as f64 / out.seconds / 1e6
    );
    warn_nonfinite(out, "");
}

/// The warning for samples the film dropped, with the first few to replay (`--pixel`).
fn warn_nonfinite(out: &RenderOutput, what: &str) {
    let n = out.film.nonfinite_count();
    if n == 0 {
        return;
    }
    let first: Vec<String> = (out.nonfinite_samples.iter())
        .map(|p| format!("({}, {}) #{}", p.x, p.y, p.sample))
        .collect();
    let rays = match out.stats.nonfinite_rays {
        0 => String::new(),
        r => format!(" ({r} of them from rays with a non-finite origin or direction)"),
    };
    eprintln!(
        "neumann: warning: {what}{n} samples were NaN or infinite and were dropped{rays}; first \
         (pixel x, y) #sample: {}; replay one with --pixel X,Y --sample N",
        first.join(", ")
    );
}

fn run_render(a: &RenderArgs) -> Result<(), Failure> {
    if let Some(t) = a.time_budget
        && !(t.is_finite() && t > 0.0)
    {
        return Err(Failure::user(format!(
            "--time-budget must be a positive number of seconds, got {t}"
        )));
    }
    if a.spp == Some(0) {
        return Err(Failure::user("--spp must be >= 1"));
    }
    if let Some(t) = a.time_budget
        && t > app::limits::MAX_TIME_BUDGET
    {
        return Err(Failure::user(format!(
            "--time-budget must be at most {:e} seconds (ten years), got {t:e}",
            app::limits::MAX_TIME_BUDGET
        )));
    }
    if let Some(t) = a.threads
        && !(1..=app::limits::MAX_THREADS).contains(&t)
    {
        return Err(Failure::user(format!(
            "--threads must be in [1, {}], got {t}",
            app::limits::MAX_THREADS
        )));
    }
    if let Some(c) = a.checkpoint
        && !(c.is_finite() && c > 0.0 && c <= app::limits::MAX_TIME_BUDGET)
    {
        return Err(Failure::user(format!(
            "--checkpoint must be a positive number of seconds (at most ten years), got {c}"
        )));
    }
    for (flag, given) in [
        ("--checkpoint", a.checkpoint.is_some()),
        ("--resume", a.resume.is_some()),
    ] {
        if given && a.frames.is_some() {
            return Err(Failure::user(format!(
                "{flag} is for single images: a --frames sequence resumes frame by frame (rerun \
                 the same command)"
            )));
        }
        if given && a.pixel.is_some() {
            return Err(Failure::user(format!("{flag} does not go with --pixel")));
        }
    }
    let samples = (a.samples.as_deref())
        .map(app::pieces::Samples::parse)
        .transpose()
        .map_err(Failure::user)?;
    let is_piece = samples.is_some() || a.crop.is_some();
    if is_piece {
        for (flag, given) in [
            ("--checkpoint", a.checkpoint.is_some()),
            ("--resume", a.resume.is_some()),
            ("--pixel", a.pixel.is_some()),
        ] {
            if given {
                return Err(Failure::user(format!(
                    "{flag} does not go with --samples or --crop: a piece is written whole or \
                     not at all, and a farm reruns a stopped one"
                )));
            }
        }
        if samples.is_some() && a.time_budget.is_some() {
            return Err(Failure::user(
                "--samples splits a fixed number of samples: give --spp, not --time-budget",
            ));
        }
    }
    if a.variance && a.spp == Some(1) && a.time_budget.is_none() {
        return Err(Failure::user(
            "--variance needs --spp 2 or more: the spread of one sample per pixel is undefined",
        ));
    }
    if a.spectral_bands > 470 {
        return Err(Failure::user(format!(
            "--spectral-bands must be in [0, 470], got {}",
            a.spectral_bands
        )));
    }
    if !(a.exposure.is_finite() && a.exposure > 0.0) {
        return Err(Failure::user(format!(
            "--exposure must be > 0, got {}",
            a.exposure
        )));
    }
    let range = a
        .frames
        .as_deref()
        .map(|s| FrameRange::parse(s, "--frames"))
        .transpose()
        .map_err(Failure::user)?;
    // The default output: the scene's name (with its frame number in a sequence).
    let stem = a
        .scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "render".into());
    let t_load = std::time::Instant::now();
    let (sc, settings) = neumann::render::load_file(&a.scene).map_err(Failure::user)?;
    if a.stats {
        let bvh = sc.aggregate.bvh().stats();
        eprintln!(
            "neumann: stats: scene load {:.3} s, BVH build {:.3} s of it ({} primitives, {} nodes, {} leaves)",
            t_load.elapsed().as_secs_f64(),
            sc.aggregate.build_seconds(),
            bvh.primitives,
            bvh.interior_nodes,
            bvh.leaves
        );
    }
    let budget = a.time_budget.map(Duration::from_secs_f64);
    let mut opts = RenderSettings {
        spp: a.spp.unwrap_or(if budget.is_some() {
            u32::MAX
        } else {
            settings.spp
        }),
        seed: a.seed.unwrap_or(settings.seed),
        sampler: a.sampler.map_or(settings.sampler, SamplerType::from),
        time_budget: budget,
        spectral_bands: a.spectral_bands,
        ..settings
    };
    if a.variance && opts.spp < 2 {
        return Err(Failure::user(format!(
            "--variance needs 2 or more samples per pixel: {} renders 1 \
             (sensor.sampler.sample_count); give --spp",
            a.scene.display()
        )));
    }
    if a.variance && !opts.sampler.has_independent_samples() {
        // The spread of correlated samples is not the variance of their mean (sampling::zsobol,
        // sampling::padded_sobol).
        eprintln!(
            "neumann: warning: --variance with the {} sampler: its samples are not independent, \
             so var.* is not the variance of the pixel mean (estimate it from renders with \
             different --seed)",
            opts.sampler.name()
        );
    }
    let crop = (a.crop.as_deref())
        .map(|c| app::pieces::parse_crop(c, sc.camera.width, sc.camera.height))
        .transpose()
        .map_err(Failure::user)?;
    if let Some(s) = samples {
        // Samples [start, end) of the spp, laid out (zsobol) for the whole spp.
        let (start, end) = s.range(opts.spp).map_err(Failure::user)?;
        opts.layout_spp = Some(opts.spp);
        opts.first_sample = start;
        opts.spp = end;
    }
    opts.window = crop;
    let window = crop.unwrap_or(neumann::film::TileRect {
        x0: 0,
        y0: 0,
        x1: sc.camera.width,
        y1: sc.camera.height,
    });
    let film = neumann::film::FilmOptions {
        width: window.width(),
        height: window.height(),
        filter: opts.filter,
        spectral_bands: opts.spectral_bands,
    };
    let bytes = neumann::film::Film::peak_bytes(&film, &exr_options(a));
    app::limits::check_memory(
        &format!(
            "{}: the {}×{} film{}",
            a.scene.display(),
            film.width,
            film.height,
            match opts.spectral_bands {
                0 => String::new(),
                n => format!(" with {n} spectral bands"),
            }
        ),
        bytes,
    )
    .map_err(Failure::user)?;
    let pool = match a.threads {
        Some(t) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| Failure::user(format!("cannot start {t} threads: {e}")))?,
        ),
        None => None,
    };
    let mut inputs = vec![a.scene.clone()];
    inputs.extend(app::outputs::scene_inputs(&a.scene));
    let piece = match is_piece {
        true => Some(PieceJob {
            digest: app::checkpoint::scene_digest(&a.scene, &inputs[1..]).map_err(Failure::user)?,
            window,
        }),
        false => None,
    };
    app::checkpoint::install_stop_handler();
    let job = RenderJob {
        args: a,
        inputs,
        scene: &sc,
        settings: opts,
        pool,
        piece,
    };
    if let Some(p) = &a.pixel {
        // Of an animated scene, frame 0 or the first frame of --frames.
        let settings = RenderSettings {
            frame: range.map_or(0, |r| r.start),
            ..job.settings.clone()
        };
        return job.replay_pixel(p, &settings);
    }
    let Some(anim) = job.settings.animation else {
        if range.is_some() {
            return Err(Failure::user(format!(
                "--frames: {} has no `animation` block",
                a.scene.display()
            )));
        }
        // A single image, as before sequences existed: the names are taken as they are.
        let output = a.output.clone().unwrap_or_else(|| {
            PathBuf::from(match is_piece {
                true => app::pieces::default_name(&stem, samples, crop),
                false => format!("{stem}.exr"),
            })
        });
        return job.render_single(&output, a.preview.as_deref());
    };
    let (open, close) = (sc.camera.shutter_open, sc.camera.shutter_close);
    if open != 0.0 || close != 0.0 {
        eprintln!(
            "neumann: warning: {}: sensor.shutter_open/shutter_close ({open}, {close}) are \
             replaced by each frame's shutter from the `animation` block",
            a.scene.display()
        );
    }
    let output = a.output.clone().unwrap_or_else(|| {
        let stem = stem.replace('%', "%%");
        PathBuf::from(match (range, is_piece) {
            (Some(_), false) => format!("{stem}_%04d.exr"),
            (None, false) => format!("{stem}.exr"),
            (Some(_), true) => app::pieces::default_name(&format!("{stem}_%04d"), samples, crop),
            (None, true) => app::pieces::default_name(&stem, samples, crop),
        })
    });
    let exr = FramePattern::parse(&output, "-o").map_err(Failure::user)?;
    let preview = a
        .preview
        .as_deref()
        .map(|p| FramePattern::parse(p, "--preview"))
        .transpose()
        .map_err(Failure::user)?;
    match range {
        Some(range) => app::sequence::run(&job, anim, range, &exr, preview.as_ref()),
        None => {
            // Frame 0 as a single image, written as `render` always writes (replacing a file).
            let (exr, preview) = (exr.path(0), preview.map(|p| p.path(0)));
            job.render_single(&exr, preview.as_deref())
        }
    }
}

/// A loaded scene with the settings and flags of one `render` command: renders frames and
/// writes their outputs.
struct RenderJob<'a> {
    args: &'a RenderArgs,
    /// The files the render reads (the scene file first, then its meshes): no output may be one.
    inputs: Vec<PathBuf>,
    scene: &'a scene::Scene,
    /// The settings of frame 0 (a sequence sets `frame` for each).
    settings: RenderSettings,
    pool: Option<rayon::ThreadPool>,
    /// A piece of a farm render (`--samples`, `--crop`): written as a film state.
    piece: Option<PieceJob>,
}

/// What a piece's state records besides the render.
struct PieceJob {
    /// The scene's digest ([`app::checkpoint::scene_digest`]).
    digest: String,
    /// The pixels it holds (the frame, without --crop).
    window: neumann::film::TileRect,
}

impl RenderJob<'_> {
    /// The files the render reads, named for messages.
    fn named_inputs(&self) -> Vec<app::outputs::Named<'_>> {
        (self.inputs.iter().enumerate())
            .map(|(i, p)| {
                let what = if i == 0 {
                    "the scene file"
                } else {
                    "a mesh file"
                };
                app::outputs::Named::new(what, p)
            })
            .collect()
    }

    /// Fail before rendering unless a frame's EXR and preview can be written
    /// ([`app::outputs::check`]).
    fn check_outputs(&self, exr: &Path, preview: Option<&Path>) -> Result<(), Failure> {
        use app::outputs::{Format, Named};
        let inputs = self.named_inputs();
        let format = match self.piece {
            Some(_) => Format::Piece,
            None => Format::Exr,
        };
        let mut outputs = vec![Named::writing("-o", exr, format)];
        outputs.extend(preview.map(|p| Named::writing("--preview", p, Format::Png)));
        app::outputs::check(&inputs, &outputs).map_err(Failure::user)
    }

    fn render(&self, settings: &RenderSettings, progress: &dyn Progress) -> RenderOutput {
        match &self.pool {
            Some(p) => p.install(|| render(self.scene, settings, progress)),
            None => render(self.scene, settings, progress),
        }
    }

    /// The render's speed (unless quiet) and counters (with --stats).
    fn report(&self, out: &RenderOutput) {
        if !self.args.quiet || self.args.stats {
            report(out);
        }
        if self.args.variance && out.spp == 1 {
            // A --time-budget that allowed one pass of 1 spp: refused up front otherwise.
            eprintln!(
                "neumann: warning: --variance: only 1 spp was rendered within the budget, so the \
                 var.* channels are NaN (the spread of one sample is undefined)"
            );
        }
        if self.args.stats {
            let s = &out.stats;
            eprintln!(
                "neumann: stats: paths {} rays {} shadow rays {}, render {:.4} s",
                s.paths, s.rays, s.shadow_rays, out.seconds
            );
        }
    }

    /// The header attributes of a render with `settings` (a frame's, in a sequence).
    fn metadata(&self, out: &RenderOutput, settings: &RenderSettings) -> ExrOptions {
        let info = RenderInfo {
            spp: out.spp,
            seed: settings.seed,
            render_time_s: out.seconds,
            scene_file: self.args.scene.display().to_string(),
            frame: frame_info(settings),
        };
        ExrOptions {
            metadata: info.metadata(),
            ..self.exr_options()
        }
    }

    /// The channels the flags ask for (`--channels`, `--spectral-bands`, `--variance`).
    fn exr_options(&self) -> ExrOptions {
        exr_options(self.args)
    }

    /// A single image (a scene without `animation`, or its frame 0): checked, rendered with
    /// checkpoints and resumption as the flags ask, and written, also when it is stopped.
    fn render_single(&self, output: &Path, preview: Option<&Path>) -> Result<(), Failure> {
        use app::checkpoint;
        let a = self.args;
        if self.piece.is_some() {
            return self.render_piece(&self.settings, output, preview);
        }
        let ckpt = a.checkpoint.map(|_| checkpoint::path_for(output));
        let mut settings = self.settings.clone();
        {
            use app::outputs::{Format, Named};
            let mut inputs = self.named_inputs();
            // Continuing the checkpoint that this render will also write is what --resume is
            // for; any other output over the checkpoint is refused.
            let resume = a.resume.as_deref();
            if let Some(r) = resume
                && !ckpt
                    .as_deref()
                    .is_some_and(|c| app::outputs::same_file(c, r))
            {
                inputs.push(Named::new("--resume", r));
            }
            let mut outputs = vec![Named::writing("-o", output, Format::Exr)];
            outputs.extend(preview.map(|p| Named::writing("--preview", p, Format::Png)));
            outputs.extend(ckpt.as_deref().map(|c| Named::new("the checkpoint", c)));
            if let Some(r) = resume {
                for o in &outputs[..outputs.len() - ckpt.is_some() as usize] {
                    if app::outputs::same_file(o.path, r) {
                        return Err(Failure::user(format!(
                            "{} {}: is also the --resume checkpoint",
                            o.what,
                            o.path.display()
                        )));
                    }
                }
            }
            app::outputs::check(&inputs, &outputs).map_err(Failure::user)?;
        }
        let digest = match (&ckpt, &a.resume) {
            (None, None) => String::new(),
            _ => {
                app::checkpoint::scene_digest(&a.scene, &self.inputs[1..]).map_err(Failure::user)?
            }
        };
        let resume = match &a.resume {
            Some(r) => Some(
                checkpoint::load(
                    r,
                    &mut settings,
                    &checkpoint::Asked {
                        seed: a.seed,
                        sampler: a.sampler.map(SamplerType::from),
                        spectral_bands: a.spectral_bands,
                    },
                    self.scene.camera.width,
                    self.scene.camera.height,
                    &digest,
                )
                .map_err(Failure::user)?,
            ),
            None => None,
        };
        if let Some(r) = &resume
            && !a.quiet
        {
            eprintln!(
                "neumann: resuming {} at {} spp (seed {}, {})",
                a.resume.as_ref().unwrap().display(),
                r.spp,
                settings.seed,
                settings.sampler.name()
            );
        }
        let bar = progress_bar::Bar::default();
        let progress: &dyn Progress = if a.quiet { &Silent } else { &bar };
        let mut last = std::time::Instant::now();
        let interval = a.checkpoint.map(Duration::from_secs_f64);
        let t0 = std::time::Instant::now();
        let earlier = resume.as_ref().map_or(0.0, |r| r.seconds);
        let record = self.record(&settings, &digest);
        let write_ckpt =
            |film: &neumann::film::Film, spp: u32, stats: &neumann::integrator::Stats| {
                let Some(c) = &ckpt else { return };
                let info = record.info(spp, stats, earlier + t0.elapsed().as_secs_f64());
                if let Err(e) = film.write_state(c, &info) {
                    eprintln!("neumann: warning: checkpoint not written: {e}");
                }
            };
        let mut after_pass =
            |film: &neumann::film::Film, spp: u32, stats: &neumann::integrator::Stats| {
                if interval.is_some_and(|i| last.elapsed() >= i) {
                    write_ckpt(film, spp, stats);
                    last = std::time::Instant::now();
                }
            };
        let control = neumann::render::RenderControl {
            resume,
            after_pass: Some(&mut after_pass),
        };
        let out = match &self.pool {
            Some(p) => p.install(|| {
                neumann::render::render_controlled(self.scene, &settings, progress, control)
            }),
            None => neumann::render::render_controlled(self.scene, &settings, progress, control),
        };
        self.report(&out);
        if out.interrupted {
            if out.spp == 0 {
                return Err(Failure {
                    msg: "interrupted before the first pass was complete: nothing written".into(),
                    code: 130,
                });
            }
            write_ckpt(&out.film, out.spp, &out.stats);
            self.write(&out, &settings, output, preview)?;
            let resume_hint = match &ckpt {
                Some(c) => format!(
                    "; continue with `neumann render {} --resume {} -o {}`",
                    a.scene.display(),
                    c.display(),
                    output.display()
                ),
                None => String::new(),
            };
            return Err(Failure {
                msg: format!(
                    "interrupted: wrote the {} spp rendered so far to {}{}{resume_hint}",
                    out.spp,
                    output.display(),
                    ckpt.as_ref()
                        .map_or(String::new(), |c| format!(" and {}", c.display()))
                ),
                code: 130,
            });
        }
        self.write(&out, &settings, output, preview)?;
        // The render is whole: its checkpoint (written now, or the one it resumed from under
        // the output's checkpoint name) is not needed any more.
        let own = checkpoint::path_for(output);
        if ckpt.is_some()
            || a.resume
                .as_deref()
                .is_some_and(|r| app::outputs::same_file(r, &own))
        {
            let _ = std::fs::remove_file(&own);
        }
        Ok(())
    }

    /// What the film state of a render with `settings` records (checkpoint or piece).
    fn record<'s>(
        &'s self,
        settings: &'s RenderSettings,
        digest: &'s str,
    ) -> app::checkpoint::Record<'s> {
        let exr = self.exr_options();
        app::checkpoint::Record {
            settings,
            scene_file: &self.args.scene,
            digest,
            animation: frame_info(settings),
            color: exr.color,
            variance: exr.variance,
            window: self.piece.as_ref().map_or(
                neumann::film::TileRect {
                    x0: 0,
                    y0: 0,
                    x1: self.scene.camera.width,
                    y1: self.scene.camera.height,
                },
                |p| p.window,
            ),
        }
    }

    /// A piece of a farm render (`--samples`, `--crop`), checked, rendered and written as a
    /// film state; a stopped piece writes nothing (the farm reruns it).
    fn render_piece(
        &self,
        settings: &RenderSettings,
        output: &Path,
        preview: Option<&Path>,
    ) -> Result<(), Failure> {
        self.check_outputs(output, preview)?;
        let bar = progress_bar::Bar::default();
        let progress: &dyn Progress = if self.args.quiet { &Silent } else { &bar };
        let out = self.render(settings, progress);
        self.report(&out);
        if out.interrupted {
            return Err(Failure {
                msg: format!(
                    "interrupted: a piece is written whole or not at all, so {} was not \
                     written; rerun the command",
                    output.display()
                ),
                code: 130,
            });
        }
        self.write(&out, settings, output, preview)
    }

    /// Whether a sequence frame's output already holds the frame, complete (skipped on rerun).
    fn frame_existing(
        &self,
        path: &Path,
        expected: &app::frames::Expected,
        settings: &RenderSettings,
    ) -> Result<app::frames::Existing, String> {
        use app::frames::Existing;
        let Some(piece) = &self.piece else {
            return app::frames::existing(path, expected);
        };
        let record = self.record(settings, &piece.digest);
        let info = record.info(settings.spp, &Default::default(), 0.0);
        let e = app::pieces::ExpectedPiece {
            frame: settings.frame,
            options: neumann::film::FilmOptions {
                width: self.scene.camera.width,
                height: self.scene.camera.height,
                filter: settings.filter,
                spectral_bands: settings.spectral_bands,
            },
            digest: &piece.digest,
            range: info.ranges[0].clone(),
        };
        Ok(match app::pieces::existing(path, &e)? {
            true => Existing::Complete,
            false => Existing::Absent,
        })
    }

    /// `render --pixel X,Y [--sample N]`: that pixel's samples, printed, and written with -o.
    fn replay_pixel(&self, arg: &str, settings: &RenderSettings) -> Result<(), Failure> {
        let a = self.args;
        let cam = &self.scene.camera;
        let bad = || {
            Failure::user(format!(
                "--pixel must be X,Y with 0 <= X < {} and 0 <= Y < {} (the film), got `{arg}`",
                cam.width, cam.height
            ))
        };
        let (x, y) = arg.split_once(',').ok_or_else(bad)?;
        let (x, y): (u32, u32) = (
            x.trim().parse().map_err(|_| bad())?,
            y.trim().parse().map_err(|_| bad())?,
        );
        if x >= cam.width || y >= cam.height {
            return Err(bad());
        }
        if a.time_budget.is_some() {
            return Err(Failure::user(
                "--pixel replays a fixed number of samples: give --spp, not --time-budget",
            ));
        }
        let spp = settings.spp;
        let samples = match a.sample {
            Some(n) if n >= spp => {
                return Err(Failure::user(format!(
                    "--sample must be below the render's {spp} samples per pixel, got {n}"
                )));
            }
            Some(n) => (n, n + 1),
            None => (0, spp),
        };
        if let Some(o) = &a.output {
            self.check_outputs(o, a.preview.as_deref())?;
        }
        let pixel = neumann::geometry::UVec2::new(x, y);
        let (out, records) = neumann::render::render_pixel(self.scene, settings, pixel, samples);
        let (mut nonfinite, mut sum, mut kept) = (0, [0.0f64; neumann::spectrum::N_LAMBDA], 0);
        for r in &records {
            let shown = a.sample.is_some() || !r.kept || records.len() <= 64;
            if shown {
                println!(
                    "pixel ({x}, {y}) sample {}: λ = {:?} nm, pdf = {:?}, L = {:?}{}",
                    r.sample,
                    r.lambda,
                    r.pdf,
                    r.radiance,
                    if r.kept {
                        ""
                    } else {
                        "  <- non-finite, dropped"
                    }
                );
            }
            if r.kept {
                kept += 1;
                for (s, v) in sum.iter_mut().zip(r.radiance) {
                    *s += v as f64;
                }
            } else {
                nonfinite += 1;
            }
        }
        let mean = sum.map(|s| s / kept.max(1) as f64);
        println!(
            "pixel ({x}, {y}): samples {}..{}, {nonfinite} non-finite, mean L over the kept {kept}: {mean:?}",
            samples.0, samples.1
        );
        match &a.output {
            Some(o) => self.write(&out, settings, o, a.preview.as_deref()),
            None => Ok(()),
        }
    }

    /// The names of the channels a frame's EXR gets, sorted (as an EXR stores them).
    fn channel_names(&self) -> Vec<String> {
        // The film decides the names (spectral bands are named by their centres): ask a 1×1 one.
        let probe = neumann::film::Film::new(neumann::film::FilmOptions {
            width: 1,
            height: 1,
            filter: self.settings.filter,
            spectral_bands: self.settings.spectral_bands,
        });
        let mut names: Vec<String> = probe
            .to_image(&self.exr_options())
            .channel_names()
            .into_iter()
            .map(String::from)
            .collect();
        names.sort();
        names
    }

    /// Writes the preview (if asked for) and then the EXR, each atomically: the EXR comes last,
    /// so a complete EXR means the frame's outputs are all written. A render is never lost to a
    /// failed write: a preview that cannot be written does not stop the EXR, and an EXR that
    /// cannot be written (disk full, a directory removed during the render) is saved under a
    /// rescue name in the temporary directory, and the error says where.
    fn write(
        &self,
        out: &RenderOutput,
        settings: &RenderSettings,
        exr: &Path,
        preview: Option<&Path>,
    ) -> Result<(), Failure> {
        let preview_error = preview.and_then(|p| out.film.write_png(p, self.args.exposure).err());
        if let Some(piece) = &self.piece {
            // A piece: its film state (no rescue copy: a farm reruns a failed task).
            let info = self.record(settings, &piece.digest).info(
                settings.first_sample + out.spp,
                &out.stats,
                out.seconds,
            );
            out.film.write_state(exr, &info).map_err(|e| Failure {
                msg: e.to_string(),
                code: 1,
            })?;
            return match preview_error {
                Some(e) => Err(Failure {
                    msg: format!("{e} (the piece {} was written)", exr.display()),
                    code: 1,
                }),
                None => Ok(()),
            };
        }
        let meta = self.metadata(out, settings);
        if let Err(e) = out.film.write_exr(exr, &meta) {
            let name = exr
                .file_name()
                .map_or("render.exr".into(), |n| n.to_string_lossy());
            let rescue =
                std::env::temp_dir().join(format!("neumann-rescue-{}-{name}", std::process::id()));
            let saved = out.film.write_exr(&rescue, &meta).is_ok()
                || out.film.write_exr(&rescue, &self.exr_options()).is_ok();
            return Err(Failure {
                msg: if saved {
                    format!("{e}; the render was saved to {} instead", rescue.display())
                } else {
                    format!("{e}; saving it to {} failed too", rescue.display())
                },
                code: 1,
            });
        }
        match preview_error {
            Some(e) => Err(Failure {
                msg: format!("{e} (the EXR {} was written)", exr.display()),
                code: 1,
            }),
            None => Ok(()),
        }
    }
}

/// The frame of a sequence `settings` renders: number, seed, fps and shutter (`None` for a
/// scene without `animation`).
fn frame_info(settings: &RenderSettings) -> Option<FrameInfo> {
    settings.animation.map(|a| {
        let (shutter_open, shutter_close) = a.shutter(settings.frame);
        FrameInfo {
            frame: settings.frame,
            frame_seed: settings.sample_seed(),
            fps: a.fps,
            shutter_open,
            shutter_close,
        }
    })
}

/// The channels the flags ask for (`--channels`, `--spectral-bands`, `--variance`).
fn exr_options(a: &RenderArgs) -> ExrOptions {
    ExrOptions {
        color: match a.channels {
            Channels::Rgb => OutputColor::Rgb,
            Channels::Xyz => OutputColor::Xyz,
        },
        spectral: a.spectral_bands > 0,
        variance: a.variance,
        metadata: Vec::new(),
        compression: a.exr_compression,
    }
}

fn print_canonical(scene: &Path, at_time: Option<f32>) -> Result<(), Failure> {
    use std::io::Write;
    let desc = neumann::render::canonical_file(scene, at_time).map_err(Failure::user)?;
    let json = serde_json::to_string_pretty(&desc).expect("a description serialises");
    writeln!(std::io::stdout(), "{json}").map_err(|e| Failure::user(format!("stdout: {e}")))
}

fn print_spectra(json: bool) -> Result<(), Failure> {
    use neumann::bsdf::ior;
    use neumann::spectrum::Spectrum;
    let table = |s: &Spectrum| -> serde_json::Value {
        match s {
            Spectrum::Piecewise(p) => {
                serde_json::json!(
                    p.lambda()
                        .iter()
                        .zip(p.values())
                        .map(|(l, v)| [*l, *v])
                        .collect::<Vec<_>>()
                )
            }
            Spectrum::Constant(v) => serde_json::json!(v),
            other => serde_json::json!(format!("{other:?}")),
        }
    };
    let mut map = serde_json::Map::new();
    for name in ior::CONDUCTOR_PRESETS {
        if let Some((eta, k)) = ior::conductor_preset(name) {
            map.insert(
                name.to_string(),
                serde_json::json!({ "eta": table(&eta), "k": table(&k) }),
            );
        }
    }
    // Dispersive glasses, with their aliases, for the Mitsuba converter's band renders.
    let mut glasses = serde_json::Map::new();
    for name in ior::SELLMEIER_PRESETS
        .iter()
        .chain(&["n-bk7", "fused quartz"])
    {
        if let Some(ior::Ior::Sellmeier { b, c }) = ior::sellmeier_preset(name) {
            glasses.insert(name.to_string(), serde_json::json!({ "B": b, "C": c }));
        }
    }
    map.insert("sellmeier".into(), serde_json::Value::Object(glasses));
    if json {
        println!("{}", serde_json::Value::Object(map));
    } else {
        for name in map.keys() {
            println!("{name}");
        }
    }
    Ok(())
}

/// A finite number (clap value parser: `--at-time nan` is refused with exit 2).
fn finite_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("must be a finite number, got {v}")),
        Err(e) => Err(e.to_string()),
    }
}
