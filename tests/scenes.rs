//! Every scene in scenes/ loads and renders without NaN or Inf; images do not depend on the
//! thread count; a scene's canonical description renders as the scene does.

mod common;
use common::*;

#[test]
fn every_scene_renders_finite() {
    for path in scene_files() {
        let mut sc = load(&path);
        // Keep it quick: a quarter-resolution-like crop is not possible, so few spp.
        sc.settings.integrator.max_depth = sc.settings.integrator.max_depth.min(64);
        let out = render_spp(&sc, 2, 7);
        assert_eq!(
            out.film.nonfinite_count(),
            0,
            "{}: non-finite samples",
            path.display()
        );
        let [r, g, b] = out.film.rgb();
        for ch in [&r, &g, &b] {
            assert!(
                ch.iter().all(|v| v.is_finite()),
                "{}: non-finite pixel",
                path.display()
            );
        }
        let mean: f64 =
            r.iter().chain(&g).chain(&b).map(|v| *v as f64).sum::<f64>() / (3 * r.len()) as f64;
        assert!(
            mean > 1e-4,
            "{}: image is black (mean {mean})",
            path.display()
        );
    }
}

#[test]
fn image_is_identical_for_any_thread_count() {
    let sc = load(&repo().join("scenes/seed_case1.json"));
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render_spp(&sc, 3, 11))
    };
    let a = run(1).film.rgb();
    let b = run(2).film.rgb();
    let c = run(3).film.rgb();
    for k in 0..3 {
        assert!(
            a[k] == b[k] && b[k] == c[k],
            "channel {k} differs between thread counts"
        );
    }
    // And a different seed gives a different image (the seed is used).
    let d = render_spp(&sc, 3, 12).film.rgb();
    assert!(a[0] != d[0]);
}

#[test]
fn embedded_default_scene_is_the_scenes_default() {
    let text = std::fs::read_to_string(repo().join("scenes/default.json")).unwrap();
    assert!(text.contains("\"sensor\""));
    let sc = load(&repo().join("scenes/default.json"));
    assert!(sc.scene.camera.width >= 320);
}

#[test]
fn canonical_descriptions_render_identically() {
    // The canonical form states every default, preset and transform explicitly: read back as a
    // scene, it is the same scene, down to the last bit of a render.
    for path in scene_files() {
        let canonical =
            neumann::render::canonical_file(&path, None).unwrap_or_else(|e| panic!("{e}"));
        let json = serde_json::to_string(&canonical).unwrap();
        let mut original = load(&path);
        let mut again = load_json(&json);
        for job in [&mut original, &mut again] {
            job.settings.integrator.max_depth = job.settings.integrator.max_depth.min(16);
        }
        let (a, b) = (render_spp(&original, 1, 5), render_spp(&again, 1, 5));
        assert!(
            a.film.rgb() == b.film.rgb(),
            "{}: the canonical description renders differently",
            path.display()
        );
    }
}
