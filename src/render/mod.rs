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
use crate::geometry::UVec2;
use crate::integrator::{PathIntegrator, Stats};
use crate::sampling::{Independent, Sampler, ZSobol};
use crate::scene::{Scene, SceneError};
use crate::spectrum::SampledWavelengths;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Tile edge in pixels.
pub const TILE_SIZE: u32 = 16;

pub struct RenderOutput {
    pub film: Film,
    /// Samples per pixel actually rendered.
    pub spp: u32,
    pub stats: Stats,
    pub seconds: f64,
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
) -> (Vec<FilmTile>, Stats) {
    use rayon::prelude::*;
    let rects: Vec<TileRect> = film.tile_rects(TILE_SIZE);
    let results: Vec<(FilmTile, Stats)> = rects
        .par_iter()
        .map(|r| {
            let mut tile = film.tile(r.x0, r.y0, r.x1, r.y1);
            let mut stats = Stats::default();
            let (seed, integrator) = (settings.sample_seed(), &settings.integrator);
            let samples = (s0, s1);
            match settings.sampler {
                SamplerType::Independent => {
                    let mut sampler = Independent::new(seed, camera.width);
                    render_tile(
                        scene,
                        camera,
                        integrator,
                        &mut sampler,
                        &mut tile,
                        samples,
                        &mut stats,
                    );
                }
                SamplerType::ZSobol => {
                    // The spp of the whole render (u32::MAX when a time budget leaves it open),
                    // not of this pass: the index layout must not change between passes.
                    let mut sampler = ZSobol::new(seed, settings.spp, camera.width, camera.height);
                    render_tile(
                        scene,
                        camera,
                        integrator,
                        &mut sampler,
                        &mut tile,
                        samples,
                        &mut stats,
                    );
                }
            }
            progress.tile_done(stats.rays + stats.shadow_rays);
            (tile, stats)
        })
        .collect();
    let mut total = Stats::default();
    let tiles = results
        .into_iter()
        .map(|(t, s)| {
            total += s;
            t
        })
        .collect();
    (tiles, total)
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
) {
    let r = tile.rect();
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            let pixel = UVec2::new(x, y);
            for s in s0..s1 {
                sampler.start_pixel_sample(pixel, s);
                let cs = cam.sample(pixel, sampler);
                let mut wl = SampledWavelengths::sample_visible(cs.u_wavelength);
                let (ray, t_max) = cam.generate_ray(&cs);
                let l = integrator.li(scene, ray, t_max, &mut wl, sampler, stats);
                tile.add_sample(pixel, cs.p_film, &wl, l);
                stats.paths += 1;
            }
        }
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

/// Render `scene` with `opts`, reporting to `progress`. With an animation, the frame
/// `opts.frame`: its shutter replaces the sensor's and its seed is `frame_seed(opts.seed, frame)`.
pub fn render(scene: &Scene, opts: &RenderSettings, progress: &dyn Progress) -> RenderOutput {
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
    let mut film = Film::new(FilmOptions {
        width: scene.camera.width,
        height: scene.camera.height,
        filter: opts.filter,
        spectral_bands: opts.spectral_bands,
    });
    let meter = Meter {
        observer: progress,
        rays: AtomicU64::new(0),
        start,
    };
    let n_tiles = film.tile_rects(TILE_SIZE).len() as u64;
    let mut stats = Stats::default();
    let mut done = 0u32;
    match opts.time_budget {
        None => {
            progress.start(n_tiles, ProgressUnit::Tiles);
            let (tiles, s) = render_pass(scene, camera, opts, &film, (0, opts.spp), &meter);
            film.merge_tiles(tiles);
            stats += s;
            done = opts.spp;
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
                let (tiles, s) = render_pass(scene, camera, opts, &film, (done, done + n), &meter);
                film.merge_tiles(tiles);
                stats += s;
                done += n;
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
        spp: done,
        stats,
        seconds: start.elapsed().as_secs_f64(),
    }
}
