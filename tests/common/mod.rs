//! Helpers shared by the integration tests.
#![allow(dead_code)]

use neumann::render::{self, RenderOutput, RenderSettings, Silent};
use neumann::scene::Scene;
use std::path::{Path, PathBuf};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn scene_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

/// A loaded scene file: the world and the settings it states.
pub struct Job {
    pub scene: Scene,
    pub settings: RenderSettings,
}

pub fn load(path: &Path) -> Job {
    let (scene, settings) = render::load_file(path).unwrap_or_else(|e| panic!("{e}"));
    Job { scene, settings }
}

pub fn load_json(json: &str) -> Job {
    let (scene, settings) = render::load_str(json, Path::new("test.json"), &repo().join("scenes"))
        .unwrap_or_else(|e| panic!("{e}"));
    Job { scene, settings }
}

/// Render `job` at `spp` samples per pixel with `seed` and the `independent` sampler (its other
/// settings as the scene states): the tests' z-tests use the film's per-pixel variance, which is
/// the variance of the mean only for independent samples (a scene without a sampler type gets
/// `zsobol`; tests/qmc_samplers.rs tests that one over seeds).
pub fn render_spp(job: &Job, spp: u32, seed: u64) -> RenderOutput {
    let settings = RenderSettings {
        spp,
        seed,
        sampler: neumann::render::SamplerType::Independent,
        ..job.settings.clone()
    };
    render::render(&job.scene, &settings, &Silent)
}

/// A scratch directory unique to the calling test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("neumann-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// What a run of the `neumann` binary reported.
pub struct Run {
    pub code: Option<i32>,
    pub stderr: String,
}

/// Run the `neumann` binary with `args` in `dir`.
pub fn neumann_at(dir: &Path, args: &[&str]) -> Run {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    Run {
        code: out.status.code(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}
