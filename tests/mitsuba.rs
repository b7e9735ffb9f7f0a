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

/// The `zsobol` sampler against Mitsuba: its samples are correlated, so instead of one render's
/// per-pixel variances the test takes 8 renders with different seeds (32 spp each) and the
/// variance from their spread (`validation::run_replicates`); cornell_box and metals pass, and
/// the same replicates 1 % brighter fail.
#[test]
fn zsobol_agrees_with_mitsuba_over_seeds() {
    let (all, _) = cases::list(&common::repo()).unwrap();
    for name in ["cornell_box", "metals"] {
        let case = all.iter().find(|c| c.name == name).expect("reference");
        let reps = cases::render_replicates(case, SamplerType::ZSobol, 32, 8).unwrap();
        let o = cases::compare_replicates(&reps, 1.0).unwrap();
        println!("{}", cases::summary_table(std::slice::from_ref(&o)));
        assert!(
            o.report.pass,
            "{name}: zsobol disagrees with Mitsuba:\n{}",
            o.report
        );
        if name == "cornell_box" {
            let o = cases::compare_replicates(&reps, 1.01).unwrap();
            assert!(!o.report.pass, "a ×1.01 zsobol mean passed:\n{}", o.report);
        }
    }
}

/// The `paddedsobol` sampler against Mitsuba, as zsobol above (8 seeds × 32 spp): metals
/// (conductors, the light BVH over an environment and small lights) and seed_case1 (a point
/// light, glass), where the bench runs it; the replicates 1 % brighter fail on metals.
#[test]
fn paddedsobol_agrees_with_mitsuba_over_seeds() {
    let (all, _) = cases::list(&common::repo()).unwrap();
    for name in ["metals", "seed_case1"] {
        let case = all.iter().find(|c| c.name == name).expect("reference");
        let reps = cases::render_replicates(case, SamplerType::PaddedSobol, 32, 8).unwrap();
        let o = cases::compare_replicates(&reps, 1.0).unwrap();
        println!("{}", cases::summary_table(std::slice::from_ref(&o)));
        assert!(
            o.report.pass,
            "{name}: paddedsobol disagrees with Mitsuba:\n{}",
            o.report
        );
        if name == "metals" {
            let o = cases::compare_replicates(&reps, 1.01).unwrap();
            assert!(
                !o.report.pass,
                "a ×1.01 paddedsobol mean passed:\n{}",
                o.report
            );
        }
    }
}
