//! Agreement with Mitsuba 3.9.1: every scene of scenes/ with a reference in
//! validation/references passes the block z / χ² test (p > 0.001) with |mean rel diff| < 0.5 %
//! per channel, and the test has the power to reject a render scaled by 1.01. The stress scenes
//! of scenes/stress/ (references in validation/references/stress/) are tested the same way by
//! tests/stress.rs.

mod common;
use neumann::render::SamplerType;
use neumann::validation as cases;

#[test]
fn every_scene_agrees_with_mitsuba() {
    let (all, _) = cases::list(&common::repo()).unwrap();
    // The scenes of subdirectories (scenes/stress/) have their own test file.
    let all: Vec<_> = all.into_iter().filter(|c| !c.name.contains('/')).collect();
    assert!(!all.is_empty(), "no references in validation/references");
    let outcomes: Vec<_> = all
        .iter()
        .map(|c| cases::run(c, None, 1.0).unwrap())
        .collect();
    let table = cases::summary_table(&outcomes);
    println!("{table}");
    for c in all.iter().filter(|c| {
        c.reference_meta
            .as_ref()
            .is_some_and(|m| m.variance_unreliable())
    }) {
        println!(
            "warning: {}: reference rendered with scalar_spectral, whose variance is unreliable \
             (validation/README.md, \"Mitsuba's scalar RNG\")",
            c.name
        );
    }
    // Scenes in validation/pending.json are known, documented disagreements: reported, not failed.
    for o in outcomes.iter().filter(|o| o.case.pending.is_some()) {
        let state = if o.report.pass {
            "now passes: remove it from validation/pending.json"
        } else {
            "still disagrees"
        };
        println!("pending {}: {state}", o.case.name);
    }
    let failed: Vec<&str> = outcomes
        .iter()
        .filter(|o| !o.report.pass && o.case.pending.is_none())
        .map(|o| o.case.name.as_str())
        .collect();
    assert!(
        failed.is_empty(),
        "scenes disagree with Mitsuba: {failed:?}\n{table}"
    );
}

#[test]
fn a_one_percent_brighter_render_fails() {
    let (all, _) = cases::list(&common::repo()).unwrap();
    let case = all
        .iter()
        .find(|c| c.name == "cornell_box")
        .expect("cornell_box reference");
    let o = cases::run(case, None, 1.01).unwrap();
    assert!(!o.report.pass, "a ×1.01 render passed:\n{}", o.report);
}

/// A correlated sampler against Mitsuba: instead of one render's per-pixel variances, 16 renders
/// with different seeds (32 spp each) and the variance from their spread
/// (`validation::run_replicates`), on the scenes `names`; the same replicates 1 % brighter fail
/// on the first.
fn agrees_with_mitsuba_over_seeds(sampler: SamplerType, names: &[&str]) {
    let (all, _) = cases::list(&common::repo()).unwrap();
    for (k, name) in names.iter().enumerate() {
        let case = all.iter().find(|c| c.name == *name).expect("reference");
        let reps = cases::render_replicates(case, sampler, 32, 16).unwrap();
        let o = cases::compare_replicates(&reps, 1.0).unwrap();
        println!("{}", cases::summary_table(std::slice::from_ref(&o)));
        let s = sampler.name();
        assert!(
            o.report.pass,
            "{name}: {s} disagrees with Mitsuba:\n{}",
            o.report
        );
        if k == 0 {
            let o = cases::compare_replicates(&reps, 1.01).unwrap();
            assert!(!o.report.pass, "a ×1.01 {s} mean passed:\n{}", o.report);
        }
    }
}

/// zsobol on cornell_box and metals.
#[test]
fn zsobol_agrees_with_mitsuba_over_seeds() {
    agrees_with_mitsuba_over_seeds(SamplerType::ZSobol, &["cornell_box", "metals"]);
}

/// paddedsobol on metals (conductors, the light BVH over an environment and small lights) and
/// seed_case1 (a point light, glass).
#[test]
fn paddedsobol_agrees_with_mitsuba_over_seeds() {
    agrees_with_mitsuba_over_seeds(SamplerType::PaddedSobol, &["metals", "seed_case1"]);
}
