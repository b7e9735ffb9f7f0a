//! The render loop: tiles on rayon, progressive passes, deterministic at any thread count.
//!
//! Every camera sample is a pure function of (seed, pixel, sample index) (see `sampling`), tiles
//! are merged into the film in a fixed order, and passes are added in order, so an image depends
//! on the seed and the pass schedule only, never on the number of threads.

mod progress;
mod settings;

pub use progress::{Progress, ProgressUnit, Silent};
pub use settings::{RenderSettings, SamplerType};

use crate::film::{Film, FilmOptions, FilmTile, TileRect};
use crate::geometry::{UVec2, Vec2};
use crate::integrator::{PathIntegrator, Stats};
use crate::sampling::Sampler;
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

/// Render one pass: samples `[s0, s1)` of every pixel.
fn render_pass(
    scene: &Scene,
    integrator: &PathIntegrator,
    film: &Film,
    s0: u32,
    s1: u32,
    seed: u64,
    progress: &Meter,
) -> (Vec<FilmTile>, Stats) {
    use rayon::prelude::*;
    let rects: Vec<TileRect> = film.tile_rects(TILE_SIZE);
    let results: Vec<(FilmTile, Stats)> = rects
        .par_iter()
        .map(|r| {
            let mut tile = film.tile(r.x0, r.y0, r.x1, r.y1);
            let mut stats = Stats::default();
            render_tile(scene, integrator, &mut tile, r, s0, s1, seed, &mut stats);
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

#[allow(clippy::too_many_arguments)]
fn render_tile(
    scene: &Scene,
    integrator: &PathIntegrator,
    tile: &mut FilmTile,
    r: &TileRect,
    s0: u32,
    s1: u32,
    seed: u64,
    stats: &mut Stats,
) {
    let cam = &scene.camera;
    let width = cam.width as u64;
    let lens = cam.needs_lens_sample();
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            let pixel = y as u64 * width + x as u64;
            for s in s0..s1 {
                let mut sampler = Sampler::new(seed, pixel, s as u64);
                // Dimension order (as Mitsuba): pixel offset, wavelengths, then the aperture.
                let pos = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                let mut wl = SampledWavelengths::sample_visible(sampler.next_1d());
                let u_lens = if lens { sampler.next_2d() } else { Vec2::ZERO };
                let (ray, t_max) = cam.generate_ray(pos, u_lens);
                let l = integrator.li(scene, ray, t_max, &mut wl, &mut sampler, stats);
                tile.add_sample(UVec2::new(x, y), pos, &wl, l);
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
pub fn canonical_file(path: &Path) -> Result<crate::scene::desc::SceneDesc, SceneError> {
    let desc = crate::scene::read_file(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let canonical = crate::scene::canonical(&desc, path, base)?;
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

/// Render `scene` with `opts`, reporting to `progress`.
pub fn render(scene: &Scene, opts: &RenderSettings, progress: &dyn Progress) -> RenderOutput {
    let start = Instant::now();
    let mut film = Film::new(FilmOptions {
        width: scene.camera.width,
        height: scene.camera.height,
        filter: opts.filter,
        spectral_bands: opts.spectral_bands,
    });
    let integrator = &opts.integrator;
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
            let (tiles, s) = render_pass(scene, integrator, &film, 0, opts.spp, opts.seed, &meter);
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
                let (tiles, s) =
                    render_pass(scene, integrator, &film, done, done + n, opts.seed, &meter);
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
