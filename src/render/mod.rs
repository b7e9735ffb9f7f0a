//! The render loop: tiles on rayon, progressive passes, deterministic at any thread count.
//!
//! Every camera sample is a pure function of (seed, pixel, sample index) (see `sampling`), tiles
//! are merged into the film in a fixed order, and passes are added in order, so an image depends
//! on the seed and the pass schedule only, never on the number of threads.

mod animation;
mod progress;
mod settings;

pub use animation::{Animation, frame_seed};
pub use progress::{Progress, ProgressUnit, Silent};
pub use settings::{RenderSettings, SamplerType};

use crate::camera::Camera;
use crate::film::{Film, FilmOptions, FilmTile, TileRect};
use crate::geometry::{UVec2, Vec2};
use crate::integrator::{PathIntegrator, Stats};
use crate::sampling::{Independent, PaddedSobol, Sampler, ZSobol};
use crate::scene::{Scene, SceneError};
use crate::spectrum::{N_LAMBDA, SampledSpectrum, SampledWavelengths};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Tile edge in pixels.
pub const TILE_SIZE: u32 = 16;

pub struct RenderOutput {
    pub film: Film,
    /// Samples per pixel actually rendered.
    pub spp: u32,
    pub stats: Stats,
    pub seconds: f64,
    /// The first [`FIRST_NONFINITE`] samples the film dropped as NaN or infinite, in pixel order
    /// (row, column, sample index): what `render --pixel X,Y --sample N` replays.
    pub nonfinite_samples: Vec<PixelSample>,
    /// Stopped by [`request_stop`] before reaching its spp or budget (the film holds `spp`
    /// complete samples per pixel).
    pub interrupted: bool,
}

/// One camera sample: its pixel and sample index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct PixelSample {
    pub y: u32,
    pub x: u32,
    pub sample: u32,
}

/// How many dropped samples a render lists.
pub const FIRST_NONFINITE: usize = 8;

/// Keeps the first [`FIRST_NONFINITE`] of `lists` in pixel order: the same whatever the
/// thread count, since each tile's list is its first ones in that order.
fn first_nonfinite(lists: impl IntoIterator<Item = Vec<PixelSample>>) -> Vec<PixelSample> {
    let mut all: Vec<PixelSample> = lists.into_iter().flatten().collect();
    all.sort_unstable();
    all.truncate(FIRST_NONFINITE);
    all
}

/// Render one pass: samples `[s0, s1)` of every pixel, through `camera` (the scene's, or a copy
/// with a sequence frame's shutter).
fn render_pass(
    scene: &Scene,
    camera: &Camera,
    settings: &RenderSettings,
    film: &Film,
    (s0, s1): (u32, u32),
    progress: &Meter,
) -> Option<(Vec<FilmTile>, Stats, Vec<PixelSample>)> {
    use rayon::prelude::*;
    let rects: Vec<TileRect> = film.tile_rects(TILE_SIZE);
    let results: Vec<(FilmTile, Stats, Vec<PixelSample>)> = rects
        .par_iter()
        .map(|r| {
            if stop_requested() {
                return None;
            }
            let mut tile = film.tile(r.x0, r.y0, r.x1, r.y1);
            let mut stats = Stats::default();
            let mut bad = Vec::new();
            let (seed, integrator) = (settings.sample_seed(), &settings.integrator);
            let samples = (s0, s1);
            // One monomorphised tile loop per sampler type (no dynamic dispatch per draw).
            macro_rules! tile_with {
                ($sampler:expr) => {
                    render_tile(
                        scene,
                        camera,
                        integrator,
                        &mut $sampler,
                        &mut tile,
                        samples,
                        &mut stats,
                        &mut bad,
                    )
                };
            }
            match settings.sampler {
                SamplerType::Independent => tile_with!(Independent::new(seed, camera.width)),
                // The spp of the whole render (u32::MAX when a time budget leaves it open), not
                // of this pass: the index layout must not change between passes.
                SamplerType::ZSobol => tile_with!(ZSobol::new(
                    seed,
                    settings.sampler_spp(),
                    camera.width,
                    camera.height
                )),
                SamplerType::PaddedSobol => tile_with!(PaddedSobol::new(seed, camera.width)),
            }
            if stop_requested() {
                return None;
            }
            progress.tile_done(stats.rays + stats.shadow_rays);
            Some((tile, stats, bad))
        })
        .collect::<Option<_>>()?;
    let mut total = Stats::default();
    let mut bad = Vec::new();
    let tiles = results
        .into_iter()
        .map(|(t, s, b)| {
            total += s;
            bad.push(b);
            t
        })
        .collect();
    Some((tiles, total, first_nonfinite(bad)))
}

/// Samples `[s0, s1)` of every pixel of `tile`.
fn render_tile<S: Sampler>(
    scene: &Scene,
    cam: &Camera,
    integrator: &PathIntegrator,
    sampler: &mut S,
    tile: &mut FilmTile,
    (s0, s1): (u32, u32),
    stats: &mut Stats,
    nonfinite: &mut Vec<PixelSample>,
) {
    let r = tile.rect();
    for y in r.y0..r.y1 {
        if stop_requested() {
            return;
        }
        for x in r.x0..r.x1 {
            let pixel = UVec2::new(x, y);
            for s in s0..s1 {
                let (wl, l, p_film) = sampler.draw(scene, cam, integrator, pixel, s, stats);
                if !tile.add_sample(pixel, p_film, &wl, l) && nonfinite.len() < FIRST_NONFINITE {
                    nonfinite.push(PixelSample { y, x, sample: s });
                }
            }
        }
    }
}

/// One camera sample replayed by [`render_pixel`]: its wavelengths and the radiance the
/// integrator returned for them.
#[derive(Clone, Copy, Debug)]
pub struct SampleRecord {
    pub sample: u32,
    /// The path's wavelengths (nm) and their pdfs; a secondary wavelength terminated by a
    /// dispersive interface has pdf 0.
    pub lambda: [f32; N_LAMBDA],
    pub pdf: [f32; N_LAMBDA],
    pub radiance: [f32; N_LAMBDA],
    /// Whether the film kept it (false: NaN or infinite, dropped).
    pub kept: bool,
}

/// Samples `[s0, s1)` of one pixel, on the calling thread, exactly as a full render draws
/// them (every sample is a pure function of seed, pixel and sample index, and the sampler's
/// layout is the settings' spp): a sample that was NaN in a render is NaN here too, and can be
/// followed under a debugger (pbrt's `--pixel`). Returns the film with that pixel's samples
/// splatted, and each sample.
pub fn render_pixel(
    scene: &Scene,
    opts: &RenderSettings,
    pixel: UVec2,
    (s0, s1): (u32, u32),
) -> (RenderOutput, Vec<SampleRecord>) {
    let start = Instant::now();
    let mut camera = scene.camera.clone();
    if let Some((open, close)) = opts.shutter() {
        camera.shutter_open = open;
        camera.shutter_close = close;
    }
    let mut film = Film::new(FilmOptions {
        width: camera.width,
        height: camera.height,
        filter: opts.filter,
        spectral_bands: opts.spectral_bands,
    });
    let mut tile = film.tile(pixel.x, pixel.y, pixel.x + 1, pixel.y + 1);
    let mut stats = Stats::default();
    let seed = opts.sample_seed();
    let mut sampler: Box<dyn SampleDraw> = match opts.sampler {
        SamplerType::Independent => Box::new(Independent::new(seed, camera.width)),
        SamplerType::ZSobol => Box::new(ZSobol::new(
            seed,
            opts.sampler_spp(),
            camera.width,
            camera.height,
        )),
        SamplerType::PaddedSobol => Box::new(PaddedSobol::new(seed, camera.width)),
    };
    let arr = SampledSpectrum::to_array;
    let records: Vec<SampleRecord> = (s0..s1)
        .map(|s| {
            let (wl, l, p_film) =
                sampler.draw(scene, &camera, &opts.integrator, pixel, s, &mut stats);
            SampleRecord {
                sample: s,
                lambda: arr(wl.lambda),
                pdf: arr(wl.pdf),
                radiance: arr(l),
                kept: tile.add_sample(pixel, p_film, &wl, l),
            }
        })
        .collect();
    film.merge_tiles(vec![tile]);
    let out = RenderOutput {
        film,
        spp: s1 - s0,
        stats,
        seconds: start.elapsed().as_secs_f64(),
        nonfinite_samples: (records.iter().filter(|r| !r.kept))
            .take(FIRST_NONFINITE)
            .map(|r| PixelSample {
                y: pixel.y,
                x: pixel.x,
                sample: r.sample,
            })
            .collect(),
        interrupted: false,
    };
    (out, records)
}

/// One camera sample through any sampler: what [`render_tile`] and [`render_pixel`] do per
/// sample, so a replayed sample is the rendered one.
trait SampleDraw {
    fn draw(
        &mut self,
        scene: &Scene,
        cam: &Camera,
        integrator: &PathIntegrator,
        pixel: UVec2,
        s: u32,
        stats: &mut Stats,
    ) -> (SampledWavelengths, SampledSpectrum, Vec2);
}

impl<S: Sampler> SampleDraw for S {
    #[inline(always)]
    fn draw(
        &mut self,
        scene: &Scene,
        cam: &Camera,
        integrator: &PathIntegrator,
        pixel: UVec2,
        s: u32,
        stats: &mut Stats,
    ) -> (SampledWavelengths, SampledSpectrum, Vec2) {
        self.start_pixel_sample(pixel, s);
        let cs = cam.sample(pixel, self);
        let mut wl = SampledWavelengths::sample_visible(cs.u_wavelength);
        let (ray, t_max) = cam.generate_ray(&cs);
        let l = integrator.li(scene, ray, t_max, &mut wl, self, stats);
        stats.paths += 1;
        (wl, l, cs.p_film)
    }
}

/// Counts rays for the rate shown by a [`Progress`] observer.
struct Meter<'a> {
    observer: &'a dyn Progress,
    rays: AtomicU64,
    start: Instant,
}

impl Meter<'_> {
    fn tile_done(&self, rays: u64) {
        let total = self.rays.fetch_add(rays, Ordering::Relaxed) + rays;
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        self.observer.tile_done(total as f64 / secs);
    }
}

/// Load a scene file: the world and the settings it states.
pub fn load_file(path: &Path) -> Result<(Scene, RenderSettings), SceneError> {
    let (desc, scene) = crate::scene::load_file(path)?;
    Ok((scene, RenderSettings::from_desc(&desc, path)?))
}

/// The canonical description of a scene file ([`crate::scene::canonical`]: every default filled
/// in, presets and transforms resolved), after the checks [`load_file`] makes, in its order.
/// With `at_time`, the static scene at that time ([`crate::scene::canonical_at`]).
pub fn canonical_file(
    path: &Path,
    at_time: Option<f32>,
) -> Result<crate::scene::desc::SceneDesc, SceneError> {
    let desc = crate::scene::read_file(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let canonical = match at_time {
        None => crate::scene::canonical(&desc, path, base)?,
        Some(t) => crate::scene::canonical_at(&desc, path, base, t)?,
    };
    RenderSettings::from_desc(&desc, path)?;
    Ok(canonical)
}

/// Parse a scene from JSON text (relative mesh paths resolve against `base_dir`): the world and
/// the settings it states.
pub fn load_str(
    json: &str,
    file: &Path,
    base_dir: &Path,
) -> Result<(Scene, RenderSettings), SceneError> {
    let desc = crate::scene::parse_str(json, file)?;
    let settings = RenderSettings::from_desc(&desc, file)?;
    Ok((crate::scene::build(&desc, file, base_dir)?, settings))
}

/// Paths per pass of a fixed-spp render: passes are where a render can stop with a consistent
/// image (Ctrl-C) and where checkpoints are written, so they are kept to a few seconds.
pub const PASS_PATHS: u64 = 1 << 22;

/// The spp of each pass of a fixed-spp render of `pixels` pixels: a power of two near
/// [`PASS_PATHS`] / pixels. A function of the image size only, so the pass schedule, and with it
/// the image, is the same at any thread count.
pub fn fixed_pass_spp(pixels: u64) -> u32 {
    let n = (PASS_PATHS / pixels.max(1)).max(1);
    (1u64 << n.ilog2()).min(1 << 16) as u32
}

static STOP: AtomicBool = AtomicBool::new(false);

/// Asks the running render to stop at the end of its last complete pass (what a SIGINT handler
/// calls): the pass in flight is abandoned, so the film holds whole passes only.
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
}

/// Whether [`request_stop`] was called (and not cleared since).
pub fn stop_requested() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// Clears a stop request (tests, or a program that renders again after a stop).
pub fn clear_stop() {
    STOP.store(false, Ordering::SeqCst);
}

/// A render that starts from an earlier film state and is told of each pass.
#[derive(Default)]
pub struct RenderControl<'a> {
    /// Continue from this film (a checkpoint's), which holds samples `[0, spp)` of every pixel;
    /// the render adds samples from `spp` on, up to the settings' spp or budget.
    pub resume: Option<Resume>,
    /// Called after every complete pass with the film and the end of the samples it holds
    /// (`[settings.first_sample, end)` of every pixel).
    pub after_pass: Option<&'a mut (dyn FnMut(&Film, u32, &Stats) + Send)>,
}

/// The state a resumed render starts from.
pub struct Resume {
    pub film: Film,
    pub spp: u32,
    pub stats: Stats,
    /// Render time already spent on it, seconds.
    pub seconds: f64,
}

/// Render `scene` with `opts`, reporting to `progress`. With an animation, the frame
/// `opts.frame`: its shutter replaces the sensor's and its seed is `frame_seed(opts.seed, frame)`.
pub fn render(scene: &Scene, opts: &RenderSettings, progress: &dyn Progress) -> RenderOutput {
    render_controlled(scene, opts, progress, RenderControl::default())
}

/// [`render`], from a resumed state and with a callback after each pass. Stops early, with
/// whole passes only, when [`request_stop`] is called ([`RenderOutput::interrupted`]).
pub fn render_controlled(
    scene: &Scene,
    opts: &RenderSettings,
    progress: &dyn Progress,
    mut control: RenderControl,
) -> RenderOutput {
    let start = Instant::now();
    let framed;
    let camera = match opts.shutter() {
        Some((open, close)) => {
            let mut c = scene.camera.clone();
            c.shutter_open = open;
            c.shutter_close = close;
            framed = c;
            &framed
        }
        None => &scene.camera,
    };
    // `done`: the film holds samples [opts.first_sample, done) of every pixel.
    let (mut film, mut done, mut stats, earlier) = match control.resume.take() {
        Some(r) => (r.film, r.spp, r.stats, r.seconds),
        None => {
            let options = FilmOptions {
                width: scene.camera.width,
                height: scene.camera.height,
                filter: opts.filter,
                spectral_bands: opts.spectral_bands,
            };
            let film = match opts.window {
                Some(w) => Film::with_window(options, w),
                None => Film::new(options),
            };
            (film, opts.first_sample, Stats::default(), 0.0)
        }
    };
    let first = opts.first_sample.min(done);
    let meter = Meter {
        observer: progress,
        rays: AtomicU64::new(0),
        start,
    };
    let n_tiles = film.tile_rects(TILE_SIZE).len() as u64;
    // The frame's pixels, also for a window: its passes are then the full frame's, and so are
    // its sums (Film::with_window).
    let pixels = scene.camera.width as u64 * scene.camera.height as u64;
    let mut bad = Vec::new();
    let mut interrupted = false;
    // One pass: samples [done, done + n); false if it was abandoned for a stop request.
    let mut pass = |film: &mut Film, done: &mut u32, n: u32, stats: &mut Stats| {
        let Some((tiles, s, b)) =
            render_pass(scene, camera, opts, film, (*done, *done + n), &meter)
        else {
            return false;
        };
        film.merge_tiles(tiles);
        *stats += s;
        *done += n;
        bad.push(b);
        if let Some(f) = control.after_pass.as_mut() {
            f(film, *done, stats);
        }
        true
    };
    match opts.time_budget {
        None => {
            let chunk = fixed_pass_spp(pixels);
            let left = opts.spp.saturating_sub(done);
            progress.start(n_tiles * left.div_ceil(chunk) as u64, ProgressUnit::Tiles);
            while done < opts.spp {
                let n = chunk.min(opts.spp - done);
                if !pass(&mut film, &mut done, n, &mut stats) {
                    interrupted = true;
                    break;
                }
            }
            progress.finish();
        }
        Some(budget) => {
            // Progressive passes: start with 1 spp and size later passes to ~1/8 of the budget.
            progress.start(
                (budget.as_secs_f64() * 10.0) as u64,
                ProgressUnit::Deciseconds,
            );
            let mut chunk = 1u32;
            while done < opts.spp {
                let n = chunk.min(opts.spp - done);
                let t0 = Instant::now();
                if !pass(&mut film, &mut done, n, &mut stats) {
                    interrupted = true;
                    break;
                }
                let elapsed = start.elapsed();
                progress.set_position((elapsed.as_secs_f64() * 10.0) as u64);
                if elapsed >= budget {
                    break;
                }
                let per_spp = t0.elapsed().as_secs_f64() / n as f64;
                let left = (budget - elapsed).as_secs_f64();
                let target = (budget.as_secs_f64() / 8.0).min(left);
                chunk = ((target / per_spp.max(1e-9)) as u32).clamp(1, 1 << 16);
                // Never overshoot the budget by more than one estimated pass.
                chunk = chunk.min(((left / per_spp.max(1e-9)).ceil() as u32).max(1));
            }
            progress.finish();
        }
    }
    RenderOutput {
        film,
        spp: done - first,
        stats,
        seconds: earlier + start.elapsed().as_secs_f64(),
        nonfinite_samples: first_nonfinite(bad),
        interrupted,
    }
}
