//! Every scene renders bit-identically to the recorded hashes (tests/data/render_hashes.txt):
//! restructuring that claims to preserve behaviour must keep every image, channel and variance
//! estimate exactly. Each scene is rendered at 4 spp with a fixed seed, under its own strategy
//! and under the two single strategies, and under each sampler, and the developed RGB, XYZ, 4 spectral bands and the
//! variance of the mean are hashed (FNV-1a over the f32 bits).
//!
//! The renderer calls libm (`sinf`, `expf`, `powf`, …), whose results glibc may pick by CPU
//! (FMA variants). The file also records a fingerprint of those functions; on a machine whose
//! libm rounds differently the hashes cannot be compared, and the test says so and stops.
//! Re-record after an intended change of the images with `NEUMANN_BLESS=1 cargo test --test
//! render_hashes`, and say why in the commit.

mod common;
use common::*;
use neumann::film::OutputColor;
use neumann::integrator::Strategy;
use neumann::render::{RenderSettings, SamplerType, Silent, render};
use std::collections::BTreeMap;
use std::fmt::Write;

const SPP: u32 = 4;
const SEED: u64 = 0x5eed;
const BANDS: u32 = 4;

struct Fnv(u64);
impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf29ce484222325)
    }
    fn f32s(&mut self, v: &[f32]) {
        for x in v {
            for b in x.to_bits().to_le_bytes() {
                self.0 = (self.0 ^ b as u64).wrapping_mul(0x100000001b3);
            }
        }
    }
}

/// A hash of the libm functions the renderer uses, over a fixed set of arguments.
fn libm_fingerprint() -> u64 {
    let mut h = Fnv::new();
    let mut x = 0.123_456_7f32;
    for i in 0..20_000 {
        // A deterministic spread of arguments over several decades.
        x = (x * 3.7 + 0.31).fract();
        let a = x * 20.0 - 10.0;
        let p = x * 1e3 + 1e-6 * i as f32;
        h.f32s(&[
            a.sin(),
            a.cos(),
            a.tan(),
            a.exp(),
            p.ln(),
            p.log2(),
            p.powf(x),
            p.cbrt(),
            x.acos(),
            x.asin(),
            a.atan2(x + 0.1),
            a.sinh(),
            a.cosh(),
            a.tanh(),
            p.sqrt(),
        ]);
    }
    h.0
}

fn render_hash(
    path: &std::path::Path,
    strategy: Option<Strategy>,
    sampler: Option<SamplerType>,
) -> u64 {
    let job = load(path);
    let mut settings = RenderSettings {
        spp: SPP,
        seed: SEED,
        spectral_bands: BANDS,
        ..job.settings
    };
    if let Some(s) = strategy {
        settings.integrator.strategy = s;
    }
    if let Some(s) = sampler {
        settings.sampler = s;
    }
    let out = render(&job.scene, &settings, &Silent);
    let mut h = Fnv::new();
    for color in [OutputColor::Rgb, OutputColor::Xyz] {
        for ch in out.film.color(color) {
            h.f32s(&ch);
        }
        for ch in out.film.variance_of_mean_in(color) {
            h.f32s(&ch);
        }
    }
    for (centre, band) in out.film.spectral() {
        h.f32s(&[centre]);
        h.f32s(&band);
    }
    h.0
}

fn current() -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("libm".into(), format!("{:016x}", libm_fingerprint()));
    for path in scene_files() {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        for (tag, s) in [
            ("scene", None),
            ("bsdf", Some(Strategy::Bsdf)),
            ("nee", Some(Strategy::Nee)),
        ] {
            m.insert(
                format!("{name}/{tag}"),
                format!("{:016x}", render_hash(&path, s, None)),
            );
        }
        // Every sampler, under the scene's own strategy (the scene's own sampler is one of them:
        // its image is the `scene` one, recorded twice).
        for sampler in [
            SamplerType::Independent,
            SamplerType::ZSobol,
            SamplerType::PaddedSobol,
        ] {
            m.insert(
                format!("{name}/sampler_{}", sampler.name()),
                format!("{:016x}", render_hash(&path, None, Some(sampler))),
            );
        }
    }
    m
}

#[test]
fn every_scene_renders_bit_identically_to_the_recorded_hashes() {
    let file = repo().join("tests/data/render_hashes.txt");
    let now = current();
    if std::env::var_os("NEUMANN_BLESS").is_some() {
        let mut s =
            String::from("# key hash (tests/render_hashes.rs; NEUMANN_BLESS=1 re-records)\n");
        for (k, v) in &now {
            writeln!(s, "{k} {v}").unwrap();
        }
        std::fs::write(&file, s).unwrap();
        return;
    }
    let text = std::fs::read_to_string(&file).expect("tests/data/render_hashes.txt");
    let recorded: BTreeMap<String, String> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (k, v) = l.split_once(' ').expect("`key hash` lines");
            (k.to_string(), v.trim().to_string())
        })
        .collect();
    if recorded.get("libm") != now.get("libm") {
        eprintln!(
            "render_hashes: SKIPPED — this machine's libm rounds differently from the one the \
             hashes were recorded on (fingerprint {} vs {}); the images cannot be compared bit \
             for bit here",
            now["libm"],
            recorded.get("libm").map_or("none", |s| s.as_str())
        );
        return;
    }
    let mut bad = Vec::new();
    for (k, v) in &now {
        match recorded.get(k) {
            Some(r) if r == v => {}
            Some(r) => bad.push(format!("{k}: recorded {r}, now {v}")),
            None => bad.push(format!("{k}: not recorded (now {v})")),
        }
    }
    for k in recorded.keys() {
        if !now.contains_key(k) {
            bad.push(format!("{k}: recorded but no longer rendered"));
        }
    }
    assert!(bad.is_empty(), "images changed:\n{}", bad.join("\n"));
}
