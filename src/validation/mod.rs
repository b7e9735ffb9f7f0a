//! The scenes validated against Mitsuba 3: each scene of `scenes/` with a reference in
//! `validation/references/`, rendered by neumann and compared with the block z / χ² test of
//! [`crate::compare`]. `neumann validate` writes the report of these outcomes; `tests/mitsuba.rs`
//! fails on them.
//!
//! A scene in a subdirectory of `scenes/` (`scenes/stress/veach_mis.json`) is the case
//! `stress/veach_mis`, with its reference in the same subdirectory of `validation/references/`
//! and its test spp under that name.
//!
//! The spp of neumann's test render per scene is in `validation/test_spp.json`
//! (`{"scene": spp}`, default [`DEFAULT_TEST_SPP`]); our variance of the mean comes from the
//! per-pixel second moment of the box-filtered samples. That needs independent samples, so
//! [`run`] renders with the `independent` sampler whatever the scene states.
//!
//! A sampler whose samples are correlated (`zsobol`) is validated by [`run_replicates`]: R
//! renders with different seeds (independent randomisations), their mean compared with the
//! reference by [`crate::compare::compare_replicates`], whose variances come from the spread
//! over the seeds.

use crate::compare::{CompareOptions, CompareReport, Estimate, load_estimate};
use crate::render::{RenderSettings, SamplerType, Silent, render};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub const DEFAULT_TEST_SPP: u32 = 64;
/// Seed of the test renders (the references use Mitsuba's own seeds).
pub const TEST_SEED: u64 = 0x5eed;

/// One scene with a Mitsuba reference.
#[derive(Clone, Debug)]
pub struct Case {
    pub name: String,
    pub scene: PathBuf,
    pub reference: PathBuf,
    pub reference_var: PathBuf,
    pub test_spp: u32,
    /// Why the scene does not yet agree, from `validation/pending.json` (`{"scene": "reason"}`):
    /// a known, documented disagreement under investigation. Pending scenes are still rendered,
    /// compared and reported, but do not fail the test suite.
    pub pending: Option<String>,
    /// What `validation/references/<scene>.json` says of the reference, if it exists.
    pub reference_meta: Option<ReferenceMeta>,
}

/// The provenance of a reference (its `.json` written by `tools/mitsuba_reference.py`).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceMeta {
    pub variant: String,
    pub spp: u64,
    pub passes: u64,
    pub bands: Option<u64>,
    /// The frame of an animated scene's sequence the reference shows (its shutter).
    pub frame: Option<u32>,
}

impl ReferenceMeta {
    /// Reads the fields it knows; `None` when the file is missing or is not such a record.
    pub fn read(path: &Path) -> Option<Self> {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
        Some(Self {
            variant: v.get("variant")?.as_str()?.to_owned(),
            spp: v.get("spp")?.as_u64()?,
            passes: v.get("passes")?.as_u64()?,
            bands: v
                .get("bands")
                .and_then(|b| b.get("count"))
                .and_then(|c| c.as_u64()),
            // The tool records it as `motion.frame` (null for a scene without frames).
            frame: v
                .get("motion")
                .and_then(|m| m.get("frame"))
                .and_then(|f| f.as_u64())
                .and_then(|f| u32::try_from(f).ok()),
        })
    }

    /// Mitsuba's scalar renderer seeds pixels with correlated PCG32 streams, so the variance of
    /// such a reference is unreliable (validation/README.md, "Mitsuba's scalar RNG").
    pub fn variance_unreliable(&self) -> bool {
        self.variant.starts_with("scalar")
    }

    pub fn describe(&self) -> String {
        let bands = self
            .bands
            .map(|n| format!(", sum of {n} bands"))
            .unwrap_or_default();
        let frame = self
            .frame
            .map(|f| format!(", frame {f}"))
            .unwrap_or_default();
        format!(
            "{} spp, {} passes{bands}{frame}, {}",
            self.spp, self.passes, self.variant
        )
    }
}

/// The scenes of `repo/scenes` that have a reference, and those that have none.
pub fn list(repo: &Path) -> Result<(Vec<Case>, Vec<String>), String> {
    let refs = repo.join("validation/references");
    let spp_file = repo.join("validation/test_spp.json");
    let spp: BTreeMap<String, u32> = match std::fs::read_to_string(&spp_file) {
        Ok(s) => serde_json::from_str(&s).map_err(|e| format!("{}: {e}", spp_file.display()))?,
        Err(_) => BTreeMap::new(),
    };
    let pending_file = repo.join("validation/pending.json");
    let pending: BTreeMap<String, String> = match std::fs::read_to_string(&pending_file) {
        Ok(s) => {
            serde_json::from_str(&s).map_err(|e| format!("{}: {e}", pending_file.display()))?
        }
        Err(_) => BTreeMap::new(),
    };
    let names = scene_names(&repo.join("scenes"))?;
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for name in names {
        let reference = refs.join(format!("{name}.exr"));
        let reference_var = refs.join(format!("{name}.var.exr"));
        if reference.is_file() && reference_var.is_file() {
            with.push(Case {
                test_spp: spp.get(&name).copied().unwrap_or(DEFAULT_TEST_SPP),
                pending: pending.get(&name).cloned(),
                reference_meta: ReferenceMeta::read(&refs.join(format!("{name}.json"))),
                scene: repo.join("scenes").join(format!("{name}.json")),
                reference,
                reference_var,
                name,
            });
        } else {
            without.push(name);
        }
    }
    Ok((with, without))
}

/// The scenes Mitsuba cannot render, with why and how each is checked instead, from
/// `validation/no_reference.json` (`{"scene": "reason"}`): a full `neumann validate` does not
/// fail for their missing reference, and reports the reasons. An entry for a scene that does
/// not exist, or that has a reference, is an error (a stale excuse hides nothing).
pub fn no_reference(repo: &Path) -> Result<BTreeMap<String, String>, String> {
    let file = repo.join("validation/no_reference.json");
    let excused: BTreeMap<String, String> = match std::fs::read_to_string(&file) {
        Ok(s) => serde_json::from_str(&s).map_err(|e| format!("{}: {e}", file.display()))?,
        Err(_) => BTreeMap::new(),
    };
    let (with, without) = list(repo)?;
    for name in excused.keys() {
        if with.iter().any(|c| &c.name == name) {
            return Err(format!(
                "{}: `{name}` has a reference now: remove it from the file",
                file.display()
            ));
        }
        if !without.contains(name) {
            return Err(format!(
                "{}: `{name}` is not a scene in {}",
                file.display(),
                repo.join("scenes").display()
            ));
        }
    }
    Ok(excused)
}

/// The scene names of `dir`, sorted: `x` for `dir/x.json` and `sub/x` for `dir/sub/x.json` (one
/// level of subdirectories).
fn scene_names(dir: &Path) -> Result<Vec<String>, String> {
    let entries = |d: &Path| -> Result<Vec<PathBuf>, String> {
        Ok(std::fs::read_dir(d)
            .map_err(|e| format!("{}: {e}", d.display()))?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .collect())
    };
    let stem = |p: &Path| -> Option<String> {
        p.extension()
            .is_some_and(|e| e == "json")
            .then(|| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .flatten()
    };
    let mut names = Vec::new();
    for p in entries(dir)? {
        if p.is_dir() {
            let sub = p
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            names.extend(
                entries(&p)?
                    .iter()
                    .filter_map(|q| stem(q))
                    .map(|s| format!("{sub}/{s}")),
            );
        } else if let Some(s) = stem(&p) {
            names.push(s);
        }
    }
    names.sort();
    Ok(names)
}

/// The outcome of one case.
pub struct Outcome {
    pub case: Case,
    /// Samples per pixel of each render.
    pub spp: u32,
    pub sampler: SamplerType,
    /// Renders averaged (1: one render, its variance from its samples; R > 1: R seeds, the
    /// variance from their spread).
    pub replicates: u32,
    pub seconds: f64,
    pub report: CompareReport,
    pub ours: Estimate,
    pub reference: Estimate,
}

/// The scene of `case` and its settings for a test render at `spp` with `sampler`.
fn load(
    case: &Case,
    spp: u32,
    sampler: SamplerType,
) -> Result<(crate::scene::Scene, RenderSettings), String> {
    let (mut sc, settings) = crate::render::load_file(&case.scene).map_err(|e| e.to_string())?;
    // The comparison is with Mitsuba's numerics as well as its physics: its fixed ray offset
    // moves hard edges by a fraction of a pixel, which the references resolve.
    sc.aggregate.use_mitsuba_ray_offset();
    // An animated scene is rendered at the reference's frame (its shutter, its frame seed).
    let frame = case.reference_meta.as_ref().and_then(|m| m.frame);
    if frame.is_some() && settings.animation.is_none() {
        return Err(format!(
            "{}: the reference is of a frame, but the scene has no animation block",
            case.name
        ));
    }
    let settings = RenderSettings {
        spp,
        seed: TEST_SEED,
        sampler,
        frame: frame.unwrap_or(settings.frame),
        ..settings
    };
    Ok((sc, settings))
}

/// Multiplies an estimate's means by `scale` (and its variances by `scale²`).
fn scaled(mut e: Estimate, scale: f32) -> Estimate {
    if scale != 1.0 {
        for c in &mut e.channels {
            c.mean.iter_mut().for_each(|v| *v *= scale);
            if let Some(var) = &mut c.variance {
                var.iter_mut().for_each(|v| *v *= scale * scale);
            }
        }
    }
    e
}

fn reference(case: &Case) -> Result<Estimate, String> {
    let opts = CompareOptions::default();
    load_estimate(&case.reference, Some(&case.reference_var), &opts.channels)
        .map_err(|e| e.to_string())
}

/// Render `case` with neumann at `spp` (default: the case's) and compare with its reference.
/// `scale` multiplies our image (1 for the real test; ≠ 1 to show the test's power). The
/// sampler is `independent` whatever the scene says: the block test takes our variance from the
/// spread of each pixel's samples, which must be independent.
pub fn run(case: &Case, spp: Option<u32>, scale: f32) -> Result<Outcome, String> {
    let spp = spp.unwrap_or(case.test_spp);
    let (sc, settings) = load(case, spp, SamplerType::Independent)?;
    let out = render(&sc, &settings, &Silent);
    let ours = scaled(Estimate::from_film(&out.film), scale);
    let reference = reference(case)?;
    let report = crate::compare::compare(&ours, &reference, &CompareOptions::default())
        .map_err(|e| format!("{}: {e}", case.name))?;
    Ok(Outcome {
        case: case.clone(),
        spp,
        sampler: SamplerType::Independent,
        replicates: 1,
        seconds: out.seconds,
        report,
        ours,
        reference,
    })
}

/// R renders of `case` with `sampler` at `spp`, seeds `TEST_SEED + 1 …`: independent
/// randomisations of one estimator.
pub struct Replicates {
    pub case: Case,
    pub spp: u32,
    pub sampler: SamplerType,
    pub estimates: Vec<Estimate>,
    pub seconds: f64,
}

/// Render the replicates of [`Replicates`] (`replicates` ≥ 2).
pub fn render_replicates(
    case: &Case,
    sampler: SamplerType,
    spp: u32,
    replicates: u32,
) -> Result<Replicates, String> {
    if replicates < 2 {
        return Err("the spread over seeds needs at least 2 replicates".into());
    }
    let (sc, settings) = load(case, spp, sampler)?;
    let (mut estimates, mut seconds) = (Vec::new(), 0.0);
    for r in 0..replicates {
        let settings = RenderSettings {
            seed: TEST_SEED + 1 + r as u64,
            ..settings.clone()
        };
        let out = render(&sc, &settings, &Silent);
        seconds += out.seconds;
        estimates.push(Estimate::from_film(&out.film));
    }
    Ok(Replicates {
        case: case.clone(),
        spp,
        sampler,
        estimates,
        seconds,
    })
}

/// Compare the mean of `reps` (each scaled by `scale`) with the case's reference, the variance of
/// ours from the spread over the seeds ([`crate::compare::compare_replicates`]).
pub fn compare_replicates(reps: &Replicates, scale: f32) -> Result<Outcome, String> {
    let estimates: Vec<Estimate> = reps
        .estimates
        .iter()
        .map(|e| scaled(e.clone(), scale))
        .collect();
    let reference = reference(&reps.case)?;
    let (ours, report) =
        crate::compare::compare_replicates(&estimates, &reference, &CompareOptions::default())
            .map_err(|e| format!("{}: {e}", reps.case.name))?;
    Ok(Outcome {
        case: reps.case.clone(),
        spp: reps.spp,
        sampler: reps.sampler,
        replicates: reps.estimates.len() as u32,
        seconds: reps.seconds,
        report,
        ours,
        reference,
    })
}

/// [`render_replicates`] then [`compare_replicates`]: the validation of a sampler whose
/// samples are correlated, at `spp` (default: the case's) per render.
pub fn run_replicates(
    case: &Case,
    sampler: SamplerType,
    spp: Option<u32>,
    replicates: u32,
) -> Result<Outcome, String> {
    let reps = render_replicates(case, sampler, spp.unwrap_or(case.test_spp), replicates)?;
    compare_replicates(&reps, 1.0)
}

/// One table row per channel: scene, channel, mean rel diff, χ²/B, p, worst block.
pub fn summary_table(outcomes: &[Outcome]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| scene | spp | channel | mean rel diff | χ²/B | p(χ²) | max abs z (block) | Bonferroni p | verdict |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for o in outcomes {
        for c in &o.report.channels {
            let spp = match o.replicates {
                1 => o.spp.to_string(),
                r => format!("{} × {r} seeds ({})", o.spp, o.sampler.name()),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:+.3}% ± {:.3}% | {:.3} | {:.3} | {:.2} ({}, {}) | {:.3} | {} |",
                o.case.name,
                spp,
                c.name,
                100.0 * c.mean_rel_diff,
                100.0 * c.mean_rel_diff_se,
                c.chi2 / c.blocks_tested.max(1) as f64,
                c.chi2_p,
                c.max_abs_z,
                c.max_z_block.0,
                c.max_z_block.1,
                c.max_z_p,
                match (c.pass, &o.case.pending) {
                    (true, _) => "pass",
                    (false, None) => "FAIL",
                    (false, Some(_)) => "FAIL (pending)",
                }
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("neumann-cases-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_missing_reference_is_excused_only_with_a_reason_that_holds() {
        let repo = std::env::temp_dir().join(format!("neumann-excused-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&repo);
        let put = |p: &str, text: &str| {
            let p = repo.join(p);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        };
        put("scenes/a.json", "{}");
        put("scenes/stress/b.json", "{}");
        put("validation/references/a.exr", "");
        put("validation/references/a.var.exr", "");
        let (with, without) = list(&repo).unwrap();
        assert_eq!((with.len(), without), (1, vec!["stress/b".to_string()]));
        assert!(no_reference(&repo).unwrap().is_empty());
        put("validation/no_reference.json", r#"{"stress/b": "why"}"#);
        assert_eq!(no_reference(&repo).unwrap()["stress/b"], "why");
        put("validation/no_reference.json", r#"{"a": "why"}"#);
        let e = no_reference(&repo).unwrap_err();
        assert!(e.contains("has a reference now"), "{e}");
        put("validation/no_reference.json", r#"{"c": "why"}"#);
        let e = no_reference(&repo).unwrap_err();
        assert!(e.contains("is not a scene"), "{e}");
        std::fs::remove_dir_all(&repo).unwrap();
    }

    #[test]
    fn reference_meta_reads_the_tool_record() {
        let p = write(
            "banded.json",
            r#"{"variant": "llvm_ad_spectral", "spp": 6400, "passes": 16, "bands": {"count": 200}}"#,
        );
        let m = ReferenceMeta::read(&p).unwrap();
        assert_eq!(m.bands, Some(200));
        assert!(!m.variance_unreliable());
        assert_eq!(
            m.describe(),
            "6400 spp, 16 passes, sum of 200 bands, llvm_ad_spectral"
        );
        let p = write(
            "plain.json",
            r#"{"variant": "scalar_spectral", "spp": 1024, "passes": 16, "bands": null}"#,
        );
        let m = ReferenceMeta::read(&p).unwrap();
        assert_eq!((m.bands, m.frame), (None, None));
        assert!(m.variance_unreliable());
        let p = write(
            "frame.json",
            r#"{"variant": "llvm_ad_spectral", "spp": 512, "passes": 16, "bands": null, "motion": {"frame": 12}}"#,
        );
        let m = ReferenceMeta::read(&p).unwrap();
        assert_eq!(m.frame, Some(12));
        assert_eq!(
            m.describe(),
            "512 spp, 16 passes, frame 12, llvm_ad_spectral"
        );
        // Not a record of the tool, or not JSON: no metadata, not an error.
        assert_eq!(
            ReferenceMeta::read(&write("other.json", r#"{"spp": 3}"#)),
            None
        );
        assert_eq!(ReferenceMeta::read(&write("bad.json", "{")), None);
        assert_eq!(ReferenceMeta::read(&p.with_file_name("missing.json")), None);
    }

    #[test]
    fn the_committed_references_are_found_with_their_records() {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
        let (cases, _) = list(repo).unwrap();
        let cornell = cases.iter().find(|c| c.name == "cornell_box").unwrap();
        let m = cornell.reference_meta.as_ref().unwrap();
        assert_eq!(m.variant, "llvm_ad_spectral");
        assert!(m.passes >= 2);
        // A scene of a subdirectory, with its reference in the same subdirectory.
        let veach = cases.iter().find(|c| c.name == "stress/veach_mis").unwrap();
        assert!(veach.scene.ends_with("scenes/stress/veach_mis.json"));
        assert!(
            veach
                .reference
                .ends_with("validation/references/stress/veach_mis.exr")
        );
        assert!(veach.reference_meta.is_some());
    }
}
