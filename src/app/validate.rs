//! `neumann validate`: render every scene that has a Mitsuba reference, compare it
//! ([`neumann::validation`]), print the table and write `validation/report.md` with
//! `validation/report/<scene>.png` (neumann | Mitsuba | z-map).

use neumann::compare::{CompareOptions, write_comparison_png};
use neumann::render::SamplerType;
use neumann::validation::{self as cases, Outcome, TEST_SEED};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct ValidateArgs {
    /// Repository root (where scenes/ and validation/ are).
    #[arg(long, default_value = ".")]
    pub repo: PathBuf,
    /// Only these scenes (names without .json).
    #[arg(long)]
    pub scene: Vec<String>,
    /// Override the test spp of every scene (with a sampler other than independent: of each
    /// replicate).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Sampler of the test renders: independent (one render; our variance from its samples),
    /// or zsobol or paddedsobol (--replicates renders with different seeds; our variance from
    /// their spread).
    #[arg(long, value_enum, default_value = "independent")]
    pub sampler: super::SamplerArg,
    /// Renders with different seeds per scene, for a sampler other than independent.
    #[arg(long, default_value_t = 16)]
    pub replicates: u32,
}

/// Validates, prints the table and writes the report; `Ok(true)` when every scene agrees (scenes
/// listed in `validation/pending.json` are reported but, as in the test suite, not failed).
pub fn run(a: &ValidateArgs) -> Result<bool, String> {
    if a.spp == Some(0) {
        return Err("--spp must be >= 1".into());
    }
    if a.replicates < 2 {
        return Err("--replicates must be >= 2".into());
    }
    let (cases, all_without) = cases::list(&a.repo)?;
    let excused = cases::no_reference(&a.repo)?;
    // Scenes without a reference and without a recorded reason: a full run fails for them.
    let without: Vec<String> = (all_without.iter())
        .filter(|n| !excused.contains_key(*n))
        .cloned()
        .collect();
    // Every scene asked for must exist and have a reference: a misspelt name is an error, not
    // an empty run that passes.
    for name in &a.scene {
        if cases.iter().any(|c| &c.name == name) {
            continue;
        }
        let scenes = a.repo.join("scenes");
        return Err(if all_without.contains(name) {
            format!(
                "--scene {name}: {} has no Mitsuba reference in {} (make one with \
                 tools/mitsuba_reference.py)",
                scenes.join(format!("{name}.json")).display(),
                a.repo.join("validation/references").display()
            )
        } else {
            let all: Vec<&str> = (cases.iter().map(|c| c.name.as_str()))
                .chain(all_without.iter().map(String::as_str))
                .collect();
            format!(
                "--scene {name}: no scene {name}.json in {} (scenes: {})",
                scenes.display(),
                all.join(", ")
            )
        });
    }
    let selected: Vec<_> = (cases.iter())
        .filter(|c| a.scene.is_empty() || a.scene.contains(&c.name))
        .collect();
    if selected.is_empty() {
        return Err(format!(
            "no scene to validate: no scene in {} has a reference in {}",
            a.repo.join("scenes").display(),
            a.repo.join("validation/references").display()
        ));
    }
    let mut outcomes = Vec::new();
    for c in selected {
        eprintln!("neumann: validating {} ...", c.name);
        outcomes.push(match SamplerType::from(a.sampler) {
            SamplerType::Independent => cases::run(c, a.spp, 1.0)?,
            s => cases::run_replicates(c, s, a.spp, a.replicates)?,
        });
    }
    println!("{}", cases::summary_table(&outcomes));
    let full = a.scene.is_empty();
    if full {
        write_report(&a.repo, &outcomes, &without, &excused)?;
    } else {
        eprintln!(
            "neumann: a partial run (--scene): {} is left as it was",
            a.repo.join("validation/report.md").display()
        );
    }
    // A scene without a reference is not validated, so a full run with one does not pass.
    if full && !without.is_empty() {
        eprintln!(
            "neumann: not validated, no Mitsuba reference: {}",
            without.join(", ")
        );
    }
    Ok(
        (outcomes.iter()).all(|o| o.report.pass || o.case.pending.is_some())
            && (!full || without.is_empty()),
    )
}

/// Write `validation/report.md` and `validation/report/<scene>.png`.
fn write_report(
    repo: &Path,
    outcomes: &[Outcome],
    without: &[String],
    excused: &std::collections::BTreeMap<String, String>,
) -> Result<(), String> {
    let dir = repo.join("validation/report");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut md = String::new();
    let _ = writeln!(md, "# Validation report: neumann vs Mitsuba 3.9.1\n");
    let _ = writeln!(
        md,
        "Generated by `cargo run --release -- validate`. Each scene is rendered by neumann at the \
         spp shown (seed {TEST_SEED:#x}) and compared with its reference in `validation/references/` \
         (block test over 8×8-pixel blocks: z_b = (ours_b − ref_b)/√(var_ours_b + var_ref_b), Σz_b² \
         against χ²(B), max |z_b| against a Bonferroni bound, α = 0.001; and |mean rel diff| < 0.5 % \
         per channel). Images: neumann | Mitsuba | z-map (blue −4σ … red +4σ).\n"
    );
    let _ = writeln!(md, "{}", cases::summary_table(outcomes));
    let all = outcomes.iter().all(|o| o.report.pass);
    let _ = writeln!(
        md,
        "Overall: **{}**\n",
        if all {
            "all scenes pass"
        } else {
            "not all scenes pass"
        }
    );
    let scalar: Vec<&str> = outcomes
        .iter()
        .filter(|o| {
            o.case
                .reference_meta
                .as_ref()
                .is_some_and(|m| m.variance_unreliable())
        })
        .map(|o| o.case.name.as_str())
        .collect();
    if !scalar.is_empty() {
        let _ = writeln!(
            md,
            "Warning: the references of {} were rendered with Mitsuba's `scalar_spectral`, whose \
             per-pixel random streams are correlated, so their variance is unreliable \
             (`validation/README.md`, \"Mitsuba's scalar RNG\"); render them with `llvm_ad_spectral`.\n",
            scalar
                .iter()
                .map(|s| format!("`{s}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let pending: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| o.case.pending.is_some())
        .collect();
    if !pending.is_empty() {
        let _ = writeln!(
            md,
            "Known disagreements under investigation (`validation/pending.json`):\n"
        );
        for o in pending {
            let _ = writeln!(
                md,
                "- `{}`: {}",
                o.case.name,
                o.case.pending.as_deref().unwrap_or("")
            );
        }
        let _ = writeln!(md);
    }
    for o in outcomes {
        let png = dir.join(format!("{}.png", o.case.name));
        write_comparison_png(&png, &o.ours, &o.reference, &CompareOptions::default())
            .map_err(|e| e.to_string())?;
        let reference = o
            .case
            .reference_meta
            .as_ref()
            .map(|m| format!("; reference {}", m.describe()))
            .unwrap_or_default();
        let _ = writeln!(
            md,
            "## {}\n\nneumann {} spp in {:.1} s{reference}; verdict **{}**.\n\n![{}](report/{}.png)\n",
            o.case.name,
            match o.replicates {
                1 => o.spp.to_string(),
                r => format!("{} × {r} seeds ({})", o.spp, o.sampler.name()),
            },
            o.seconds,
            if o.report.pass { "pass" } else { "FAIL" },
            o.case.name,
            o.case.name
        );
    }
    if !without.is_empty() {
        let _ = writeln!(
            md,
            "## Scenes without a Mitsuba reference (not validated: the run fails)\n\n{}\n\nSee `validation/README.md` for how references are made.",
            without
                .iter()
                .map(|s| format!("`{s}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !excused.is_empty() {
        let _ = writeln!(
            md,
            "## Scenes Mitsuba cannot render (`validation/no_reference.json`)\n"
        );
        for (name, why) in excused {
            let _ = writeln!(md, "- `{name}`: {why}");
        }
        let _ = writeln!(md);
    }
    let path = repo.join("validation/report.md");
    neumann::film::write_file_atomic(&path, md.as_bytes()).map_err(|e| e.to_string())
}
