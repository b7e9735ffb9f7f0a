//! Long renders lose nothing: `--checkpoint SECONDS` writes the film state
//! ([`neumann::film::StateInfo`], `src/film/state.rs`) beside the output (`-o out/a.exr` →
//! `out/a.ckpt`) at that interval, between passes, and when the render is stopped by SIGINT or
//! SIGTERM; `--resume out/a.ckpt` continues it with its seed and sampler layout, so the result is
//! the straight render's (the same samples, added in the same passes). A stopped render, with or
//! without checkpoints, writes the image of its complete passes under the output name, with its
//! true spp in the header; a second Ctrl-C exits at once.

use neumann::film::{Film, Fnv64, FrameInfo, OutputColor, SampleRange, StateInfo, TileRect};
use neumann::integrator::Stats;
use neumann::render::{RenderSettings, Resume, SamplerType};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// Installs the SIGINT/SIGTERM handler: the first signal asks the render to stop after its
/// complete passes ([`neumann::render::request_stop`]); the second exits at once (code 130).
pub fn install_stop_handler() {
    static SIGNALS: AtomicU32 = AtomicU32::new(0);
    // Fails only if a handler is already installed (a second render in this process).
    let _ = ctrlc::set_handler(|| {
        if SIGNALS.fetch_add(1, Ordering::SeqCst) == 0 {
            neumann::render::request_stop();
            eprintln!(
                "\nneumann: stopping: finishing with the complete passes (interrupt again to quit \
                 at once, losing the render)"
            );
        } else {
            std::process::exit(130);
        }
    });
}

/// Where the checkpoint of an output goes: its extension replaced by `.ckpt`.
pub fn path_for(output: &Path) -> PathBuf {
    output.with_extension("ckpt")
}

/// Digest of what the image depends on in the scene: its canonical description (so whitespace
/// and key order do not matter) and the bytes of every file it reads.
pub fn scene_digest(scene: &Path, inputs: &[PathBuf]) -> Result<String, String> {
    let desc = neumann::render::canonical_file(scene, None).map_err(|e| e.to_string())?;
    let mut h = Fnv64::default();
    h.update(&serde_json::to_vec(&desc).map_err(|e| e.to_string())?);
    for p in inputs {
        let bytes = std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()))?;
        h.update(&(bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Ok(h.hex())
}

/// What the state of a render of `settings` records when its film holds the samples
/// `[settings.first_sample, end)` of `window`: a checkpoint, or a piece of a farm render.
pub struct Record<'a> {
    pub settings: &'a RenderSettings,
    pub scene_file: &'a Path,
    pub digest: &'a str,
    /// The frame's seed, fps and shutter, for an animated scene.
    pub animation: Option<FrameInfo>,
    pub color: OutputColor,
    pub variance: bool,
    pub window: TileRect,
}

impl Record<'_> {
    pub fn info(&self, end: u32, stats: &Stats, seconds: f64) -> StateInfo {
        let s = self.settings;
        StateInfo {
            version: neumann::film::VERSION.into(),
            scene_digest: self.digest.into(),
            scene_file: self.scene_file.display().to_string(),
            sampler: s.sampler.name().into(),
            layout_spp: s.sampler_spp(),
            frame: s.frame,
            animation: self.animation,
            color: self.color,
            variance: self.variance,
            seconds,
            paths: stats.paths,
            rays: stats.rays,
            shadow_rays: stats.shadow_rays,
            ranges: vec![SampleRange {
                seed: s.seed,
                start: s.first_sample,
                end,
                window: self.window,
                id: String::new(),
            }],
        }
    }
}

/// What the command line asked for that a resumed render must agree with.
pub struct Asked {
    pub seed: Option<u64>,
    pub sampler: Option<SamplerType>,
    pub spectral_bands: u32,
}

/// Loads `ckpt` to continue a render of `settings` (which the checkpoint's seed, sampler and
/// layout then replace): refused, with one line, if it is of another scene, resolution,
/// version or set of channels, or if the flags contradict it.
pub fn load(
    ckpt: &Path,
    settings: &mut RenderSettings,
    asked: &Asked,
    width: u32,
    height: u32,
    digest: &str,
) -> Result<Resume, String> {
    let (film, info) = Film::read_state(ckpt).map_err(|e| format!("--resume: {e}"))?;
    let refuse = |why: String| Err(format!("--resume {}: {why}", ckpt.display()));
    if info.version != neumann::film::VERSION {
        return refuse(format!(
            "written by neumann {}, this is {}",
            info.version,
            neumann::film::VERSION
        ));
    }
    if info.scene_digest != digest {
        return refuse(format!(
            "a checkpoint of another scene ({}), or the scene or its meshes changed since",
            info.scene_file
        ));
    }
    let o = film.options();
    if (o.width, o.height) != (width, height) {
        return refuse(format!(
            "a {}×{} film, the scene's is {width}×{height}",
            o.width, o.height
        ));
    }
    let range = match info.single() {
        Some(r) if r.start == 0 && film.is_full_frame() => r.clone(),
        _ => {
            return refuse(
                "a piece of a farm render (a sample range or crop), not a checkpoint: merge                  pieces with `neumann merge`"
                    .into(),
            );
        }
    };
    if film.options().spectral_bands != asked.spectral_bands {
        return refuse(format!(
            "has {} spectral bands: give --spectral-bands {} as the render it continues",
            film.options().spectral_bands,
            film.options().spectral_bands
        ));
    }
    if film.filter() != settings.filter {
        return refuse("another reconstruction filter than the scene's".into());
    }
    let Some(sampler) = SamplerType::from_name(&info.sampler) else {
        return refuse(format!("unknown sampler `{}`", info.sampler));
    };
    if asked.seed.is_some_and(|s| s != range.seed) {
        return refuse(format!(
            "rendered with seed {}: drop --seed, or give that one",
            range.seed
        ));
    }
    if asked.sampler.is_some_and(|s| s != sampler) {
        return refuse(format!(
            "rendered with the {} sampler: drop --sampler, or give that one",
            info.sampler
        ));
    }
    if info.frame != settings.frame {
        return refuse(format!("holds frame {}", info.frame));
    }
    // zsobol's sample indices depend on the spp it was laid out for: a resumed render keeps
    // that layout, and cannot go past it.
    if sampler == SamplerType::ZSobol && settings.time_budget.is_some() {
        settings.spp = settings.spp.min(info.layout_spp);
    } else if sampler == SamplerType::ZSobol && settings.spp > info.layout_spp {
        return refuse(format!(
            "a zsobol render laid out for {} spp cannot continue to {} (render with --sampler \
             independent, or a --time-budget, to extend a render without limit)",
            info.layout_spp, settings.spp
        ));
    }
    settings.seed = range.seed;
    settings.sampler = sampler;
    settings.layout_spp = Some(info.layout_spp);
    Ok(Resume {
        film,
        spp: range.end,
        stats: Stats {
            paths: info.paths,
            rays: info.rays,
            shadow_rays: info.shadow_rays,
            nonfinite_rays: 0,
        },
        seconds: info.seconds,
    })
}
