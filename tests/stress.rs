//! The stress scenes of `scenes/stress/` (scenes/README.md, "Stress scenes"): scenes built to make
//! one of the integrator's strategies fail (validation/stability/README.md says which and why).
//!
//! * Every stress scene renders without a NaN or an infinity under every strategy.
//! * MIS is never much worse than the better single strategy: at equal spp its relMSE against
//!   the Mitsuba reference is at most [`MIS_FACTOR`] times the smaller of `bsdf`'s and `nee`'s,
//!   on every stress scene with a reference; and each scene does stress a strategy (the worse
//!   one has at least [`STRESSED`] times MIS's relMSE), or the scene would test nothing.
//! * The corridor built at 1e-4 and at 1e4 scale (tools/scale_scene.py) is the unit-scale
//!   corridor within noise: each scaled render passes the block z / χ² test, and a z-test of each
//!   channel's mean, against the unit corridor's Mitsuba reference and against neumann's own
//!   unit-scale render (independent seeds); a copy 3 % brighter fails. The renders at 1e4 and at
//!   unit scale are those of the Mitsuba test, made once.
//! * Every stress scene that Mitsuba can render has a reference and passes the block test of
//!   tests/mitsuba.rs against it; the one that Mitsuba cannot render (its fixed ray offset is
//!   larger than the 1e-4 corridor's walls are apart) is named here.

mod common;
use common::*;
use neumann::compare::{CompareOptions, CompareReport, Estimate, compare, load_estimate};
use neumann::integrator::{PathIntegrator, Strategy};
use neumann::render::{RenderOutput, RenderSettings, SamplerType, Silent};
use neumann::validation as cases;
use std::path::PathBuf;
use std::sync::OnceLock;

/// MIS's relMSE at equal spp is at most this times the better single strategy's. Measured at
/// 64 spp, seeds 11, 12, 13: at most 1.00 (tiny_light, where MIS is NEE: a BSDF sample hits the
/// 1 cm light so rarely that its MIS weight is ~0), 0.88–0.93 on the corridor, 0.05–0.82
/// elsewhere; validation/stability/README.md has the same at 4–1024 spp.
const MIS_FACTOR: f64 = 1.1;
/// On every stress scene the worse single strategy has at least this times MIS's relMSE.
const STRESSED: f64 = 1.5;

fn stress_scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join("scenes/stress"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

/// `job` rendered as [`render_spp`] does, with `strategy`.
fn render_with(job: &Job, strategy: Strategy, spp: u32, seed: u64) -> RenderOutput {
    let settings = RenderSettings {
        spp,
        seed,
        sampler: SamplerType::Independent,
        integrator: PathIntegrator {
            strategy,
            ..job.settings.integrator
        },
        ..job.settings.clone()
    };
    neumann::render::render(&job.scene, &settings, &Silent)
}

const STRATEGIES: [(Strategy, &str); 3] = [
    (Strategy::Mis, "mis"),
    (Strategy::Bsdf, "bsdf"),
    (Strategy::Nee, "nee"),
];

#[test]
fn every_stress_scene_is_finite_under_every_strategy() {
    let scenes = stress_scenes();
    assert!(
        scenes.len() >= 9,
        "scenes/stress has {} scenes",
        scenes.len()
    );
    for path in &scenes {
        let job = load(path);
        for (strategy, label) in STRATEGIES {
            let out = render_with(&job, strategy, 8, 7);
            let what = format!("{} under {label}", path.display());
            assert_eq!(out.film.nonfinite_count(), 0, "{what}: non-finite samples");
            for ch in out.film.rgb() {
                assert!(ch.iter().all(|v| v.is_finite()), "{what}: non-finite pixel");
            }
            for ch in out.film.variance_of_mean() {
                assert!(
                    ch.iter().all(|v| v.is_finite()),
                    "{what}: non-finite variance"
                );
            }
        }
    }
}

/// relMSE of `ours` against `reference`, mean over R, G, B.
fn rel_mse(ours: &Estimate, reference: &Estimate) -> f64 {
    let r = compare(ours, reference, &CompareOptions::default()).unwrap();
    r.channels.iter().map(|c| c.rel_mse).sum::<f64>() / r.channels.len() as f64
}

#[test]
fn mis_is_within_a_small_factor_of_the_best_single_strategy() {
    let (all, _) = cases::list(&repo()).unwrap();
    let stress: Vec<_> = all
        .iter()
        .filter(|c| c.name.starts_with("stress/") && !c.name.contains("_x"))
        .collect();
    assert!(stress.len() >= 7, "{} stress references", stress.len());
    let mut table = String::from("| scene | mis | bsdf | nee | mis / best | worst / mis |\n");
    let mut failures = Vec::new();
    for case in stress {
        let opts = CompareOptions::default();
        let reference =
            load_estimate(&case.reference, Some(&case.reference_var), &opts.channels).unwrap();
        let job = load(&case.scene);
        let e: Vec<f64> = STRATEGIES
            .iter()
            .map(|&(s, _)| {
                let out = render_with(&job, s, 64, 11);
                rel_mse(&Estimate::from_film(&out.film), &reference)
            })
            .collect();
        let (mis, best, worst) = (e[0], e[1].min(e[2]), e[1].max(e[2]));
        table += &format!(
            "| {} | {:.3e} | {:.3e} | {:.3e} | {:.2} | {:.1} |\n",
            case.name,
            e[0],
            e[1],
            e[2],
            mis / best,
            worst / mis
        );
        if mis > MIS_FACTOR * best {
            failures.push(format!(
                "{}: mis relMSE {mis:.3e} > {MIS_FACTOR} × best single {best:.3e}",
                case.name
            ));
        }
        if worst < STRESSED * mis {
            failures.push(format!(
                "{}: no strategy is stressed (worst {worst:.3e} < {STRESSED} × mis {mis:.3e})",
                case.name
            ));
        }
    }
    println!("{table}");
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
}

/// The block test, without the fixed 0.5 % bound on the mean difference (a 512-spp corridor is
/// noisier than that): each channel's mean difference must instead be within 4 standard errors.
fn agree_within_noise(a: &Estimate, b: &Estimate) -> (bool, CompareReport) {
    let opts = CompareOptions {
        max_mean_rel_diff: f64::INFINITY,
        ..CompareOptions::default()
    };
    let r = compare(a, b, &opts).unwrap();
    let means_agree = r
        .channels
        .iter()
        .all(|c| c.mean_rel_diff.abs() <= 4.0 * c.mean_rel_diff_se);
    (r.pass && means_agree, r)
}

fn scaled(mut e: Estimate, k: f32) -> Estimate {
    for c in &mut e.channels {
        c.mean.iter_mut().for_each(|v| *v *= k);
        if let Some(var) = &mut c.variance {
            var.iter_mut().for_each(|v| *v *= k * k);
        }
    }
    e
}

/// The Mitsuba comparison of every stress scene with a reference (at its test spp of
/// validation/test_spp.json, seed `TEST_SEED`), made once for the tests that need it.
fn mitsuba_outcomes() -> &'static [cases::Outcome] {
    static OUTCOMES: OnceLock<Vec<cases::Outcome>> = OnceLock::new();
    OUTCOMES.get_or_init(|| {
        let (all, _) = cases::list(&repo()).unwrap();
        all.iter()
            .filter(|c| c.name.starts_with("stress/"))
            .map(|c| cases::run(c, None, 1.0).unwrap())
            .collect()
    })
}

fn outcome(name: &str) -> &'static cases::Outcome {
    mitsuba_outcomes()
        .iter()
        .find(|o| o.case.name == name)
        .unwrap_or_else(|| panic!("no Mitsuba outcome for {name}"))
}

#[test]
fn the_corridor_at_1e_minus_4_and_1e4_scale_is_the_unit_corridor() {
    let unit = outcome("stress/corridor");
    let large = outcome("stress/corridor_x1e4");
    // The same spp as the unit corridor's test render, with another seed.
    let spp = unit.spp;
    let out = render_spp(
        &load(&repo().join("scenes/stress/corridor_x1e-4.json")),
        spp,
        2,
    );
    assert_eq!(out.film.nonfinite_count(), 0, "1e-4: non-finite samples");
    let small = Estimate::from_film(&out.film);
    for (what, ours, against) in [
        (
            "1e-4 against the unit corridor's Mitsuba reference",
            &small,
            &unit.reference,
        ),
        ("1e-4 against neumann's unit corridor", &small, &unit.ours),
        (
            "1e4 against the unit corridor's Mitsuba reference",
            &large.ours,
            &unit.reference,
        ),
    ] {
        let (ok, report) = agree_within_noise(ours, against);
        println!("{what}, {spp} spp:\n{report}");
        assert!(ok, "{what}: the scaled corridor differs:\n{report}");
        // The power of the test: 3 % more light (a leak, say) is seen.
        let (ok, report) = agree_within_noise(&scaled(ours.clone(), 1.03), against);
        assert!(!ok, "{what}: × 1.03 passed:\n{report}");
    }
}

#[test]
fn every_stress_scene_mitsuba_can_render_agrees_with_mitsuba() {
    let (_, without) = cases::list(&repo()).unwrap();
    // Every stress scene has a reference, except those Mitsuba cannot render.
    let missing: Vec<&String> = without
        .iter()
        .filter(|n| n.starts_with("stress/"))
        .collect();
    // ... which validation/no_reference.json lists, with why.
    let excused = cases::no_reference(&repo()).unwrap();
    let expected: Vec<&String> = excused
        .keys()
        .filter(|n| n.starts_with("stress/"))
        .collect();
    assert_eq!(
        missing, expected,
        "stress scenes without a Mitsuba reference (validation/references/stress/)"
    );
    let outcomes = mitsuba_outcomes();
    assert_eq!(outcomes.len() + missing.len(), stress_scenes().len());
    let table = cases::summary_table(outcomes);
    println!("{table}");
    let failed: Vec<&str> = outcomes
        .iter()
        .filter(|o| !o.report.pass && o.case.pending.is_none())
        .map(|o| o.case.name.as_str())
        .collect();
    assert!(
        failed.is_empty(),
        "stress scenes disagree with Mitsuba: {failed:?}\n{table}"
    );
}

/// The caustic of the glass sphere under the point light is unreachable for a unidirectional
/// path tracer (scenes/README.md): under the area light of the same power the floor in the
/// sphere's shadow holds a caustic, under the point light it holds only the sky's light. Both
/// renderers agree (the Mitsuba test above covers both scenes); this checks that the difference
/// is the caustic, not a shadow that failed: the area light's shadow region is much brighter.
#[test]
fn the_point_light_caustic_is_absent_and_the_area_light_caustic_is_not() {
    let dir = repo().join("scenes/stress");
    let mean_in = |file: &str| -> f64 {
        let out = render_spp(&load(&dir.join(file)), 64, 5);
        let [r, g, b] = out.film.rgb();
        let w = out.film.width() as usize;
        // The caustic's box on the floor, inside the sphere's shadow (pixels of the 160×120 view).
        let (x0, x1, y0, y1) = (48, 72, 64, 80);
        let mut s = 0.0;
        for y in y0..y1 {
            for x in x0..x1 {
                let i = y * w + x;
                s += (0.2126 * r[i] + 0.7152 * g[i] + 0.0722 * b[i]) as f64;
            }
        }
        s / ((x1 - x0) * (y1 - y0)) as f64
    };
    let (area, point) = (mean_in("caustic_area.json"), mean_in("caustic_point.json"));
    println!("mean luminance in the shadow: area light {area:.4}, point light {point:.4}");
    assert!(
        area > 3.0 * point,
        "area light {area} vs point light {point}"
    );
}
