//! The samplers that stratify (`zsobol`, `paddedsobol`) in whole renders: unbiased (the mean over
//! seeds agrees with the independent sampler's render, the variance of ours from the spread over
//! seeds), bit-identical at any thread count, and less noisy than `independent` at equal spp.

mod common;
use common::*;
use neumann::compare::{CompareOptions, Estimate, compare_replicates};
use neumann::render::{RenderSettings, SamplerType, Silent, render};
use neumann::sampling::stats;

/// A scene file of scenes/ at `width × height` (its sensor otherwise as it is).
fn at_size(name: &str, width: u32, height: u32) -> Job {
    let text = std::fs::read_to_string(repo().join("scenes").join(format!("{name}.json"))).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let film = &mut v["sensor"]["film"];
    film["width"] = width.into();
    film["height"] = height.into();
    load_json(&v.to_string())
}

fn render_with(job: &Job, sampler: SamplerType, spp: u32, seed: u64) -> Estimate {
    let settings = RenderSettings {
        sampler,
        spp,
        seed,
        ..job.settings.clone()
    };
    Estimate::from_film(&render(&job.scene, &settings, &Silent).film)
}

/// The mean of `reps` renders with `sampler` (seeds 1…reps) against one independent render (its
/// variance from its samples): the block test of `compare_replicates` at α = 0.001, with the
/// χ²/B.
fn against_independent(
    job: &Job,
    sampler: SamplerType,
    (spp, reps): (u32, u32),
    independent_spp: u32,
) -> neumann::compare::CompareReport {
    let independent = render_with(job, SamplerType::Independent, independent_spp, 0x1d);
    let replicates: Vec<Estimate> = (1..=reps as u64)
        .map(|seed| render_with(job, sampler, spp, seed))
        .collect();
    // The block test, and the image mean within its own noise (rather than the validation's
    // fixed 0.5 %, which the noise of a small image at 128 + 512 spp can exceed): its t with
    // the fewest degrees of freedom it can have, R − 1.
    let opts = CompareOptions {
        max_mean_rel_diff: f64::INFINITY,
        ..Default::default()
    };
    let rep = compare_replicates(&replicates, &independent, &opts)
        .unwrap()
        .1;
    for c in &rep.channels {
        let p =
            stats::student_t_two_sided_p(c.mean_rel_diff / c.mean_rel_diff_se, reps as f64 - 1.0);
        assert!(
            p > 1e-3,
            "{}: image mean differs (p = {p:.2e}):\n{rep}",
            c.name
        );
    }
    rep
}

/// Unbiasedness: camera (film, wavelengths), NEE and BSDF draws per vertex and Russian roulette
/// (cornell_box); the thin lens (features_lens); the shutter time (cornell_motion); the per-lane
/// dimensions of a dispersive split (prism_dispersion). Each at 64 × 48-ish pixels: 8 seeds of
/// 16 spp against 512 independent spp.
fn agrees_with_independent_over_seeds(sampler: SamplerType) {
    for (name, w, h) in [
        ("cornell_box", 64, 64),
        ("features_lens", 64, 48),
        ("cornell_motion", 64, 64),
        ("prism_dispersion", 64, 40),
    ] {
        let job = at_size(name, w, h);
        let rep = against_independent(&job, sampler, (16, 8), 512);
        println!("{name}, {}:\n{rep}", sampler.name());
        assert!(
            rep.pass,
            "{name}: {} disagrees with independent:\n{rep}",
            sampler.name()
        );
    }
}

#[test]
fn zsobol_agrees_with_independent_over_seeds() {
    agrees_with_independent_over_seeds(SamplerType::ZSobol);
}

#[test]
fn paddedsobol_agrees_with_independent_over_seeds() {
    agrees_with_independent_over_seeds(SamplerType::PaddedSobol);
}

fn identical_at_any_thread_count(sampler: SamplerType) {
    let job = load(&repo().join("scenes/seed_case1.json"));
    let settings = RenderSettings {
        sampler,
        spp: 4,
        seed: 3,
        ..job.settings.clone()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&job.scene, &settings, &Silent).film.rgb())
    };
    let (a, b, c) = (run(1), run(2), run(3));
    assert!(
        a == b && b == c,
        "{} images differ between thread counts",
        sampler.name()
    );
    // The sampler is in use: independent gives another image, and so does another seed.
    let other = RenderSettings {
        sampler: SamplerType::Independent,
        ..settings.clone()
    };
    assert!(render(&job.scene, &other, &Silent).film.rgb() != a);
    let reseeded = RenderSettings {
        seed: 4,
        ..settings.clone()
    };
    assert!(render(&job.scene, &reseeded, &Silent).film.rgb() != a);
}

#[test]
fn zsobol_is_identical_at_any_thread_count() {
    identical_at_any_thread_count(SamplerType::ZSobol);
}

#[test]
fn paddedsobol_is_identical_at_any_thread_count() {
    identical_at_any_thread_count(SamplerType::PaddedSobol);
}

/// Lower error at equal spp: on cornell_box at 16 spp the relMSE against the Mitsuba reference
/// (mean over R, G, B and two seeds) is 0.61 of independent's for zsobol (measured: 1.15e-2
/// against 1.90e-2, seeds 1–3 within ±3 %) and 0.60 for paddedsobol (1.13e-2); the bound 0.8
/// leaves room for seeds, and fails a sampler that does not stratify.
#[test]
fn stratified_samplers_have_lower_error_than_independent_at_equal_spp() {
    let (cases, _) = neumann::validation::list(&repo()).unwrap();
    let case = cases.iter().find(|c| c.name == "cornell_box").unwrap();
    let opts = CompareOptions::default();
    let reference =
        neumann::compare::load_estimate(&case.reference, Some(&case.reference_var), &opts.channels)
            .unwrap();
    let job = load(&case.scene);
    let rel_mse = |sampler| {
        let e: f64 = (1..=2)
            .map(|seed| {
                let ours = render_with(&job, sampler, 16, seed);
                let rep = neumann::compare::compare(&ours, &reference, &opts).unwrap();
                rep.channels.iter().map(|c| c.rel_mse).sum::<f64>() / 3.0
            })
            .sum();
        e / 2.0
    };
    let independent = rel_mse(SamplerType::Independent);
    for sampler in [SamplerType::ZSobol, SamplerType::PaddedSobol] {
        let ours = rel_mse(sampler);
        let name = sampler.name();
        println!("relMSE at 16 spp: independent {independent:.3e}, {name} {ours:.3e}");
        assert!(
            ours < 0.8 * independent,
            "{name} {ours:.3e} is not clearly below independent {independent:.3e}"
        );
    }
}
