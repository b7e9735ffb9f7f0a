//! White-furnace tests: lossless objects inside a uniform environment are invisible, so every
//! pixel must equal the environment's radiance (Kajiya's equation with a constant solution).

mod common;
use common::*;

/// A scene with one unit sphere of `bsdf` inside a constant spectral environment of value 1;
/// `sensor` holds extra sensor fields (`"name": value, `).
fn furnace_with(bsdf: &str, sensor: &str) -> Job {
    load_json(&format!(
        r#"{{
        "integrator": {{ "type": "path", "max_depth": -1 }},
        "sensor": {{ "type": "perspective", "fov": 30, {sensor}
            "to_world": [{{ "look_at": {{ "origin": [0, 0, 4], "target": [0, 0, 0], "up": [0, 1, 0] }} }}],
            "film": {{ "width": 24, "height": 24 }} }},
        "shapes": [{{ "type": "sphere", "radius": 1, "bsdf": {bsdf} }}],
        "emitters": [{{ "type": "constant", "radiance": {{ "type": "spectrum", "value": 1 }} }}]
    }}"#
    ))
}

/// The sRGB of the unit spectrum under Mitsuba's CIE normalisation (docs/conventions.md §2.4).
const UNIT_RGB: [f64; 3] = [1.20609, 0.94918, 0.91017];

fn furnace(bsdf: &str) -> Job {
    furnace_with(bsdf, "")
}

fn check(name: &str, bsdf: &str) {
    check_job(name, &furnace(bsdf));
}

/// Every channel's image mean is the unit spectrum's sRGB within 5σ and 1 %; returns the render.
fn check_job(name: &str, sc: &Job) -> neumann::render::RenderOutput {
    let out = render_spp(sc, 64, 3);
    let rgb = out.film.rgb();
    let var = out.film.variance_of_mean();
    for k in 0..3 {
        let n = rgb[k].len() as f64;
        let mean: f64 = rgb[k].iter().map(|v| *v as f64).sum::<f64>() / n;
        // Standard error of the image mean from the per-pixel variances (independent pixels).
        let se = (var[k].iter().map(|v| *v as f64).sum::<f64>()).sqrt() / n;
        let z = (mean - UNIT_RGB[k]) / se.max(1e-12);
        assert!(
            z.abs() < 5.0 && (mean / UNIT_RGB[k] - 1.0).abs() < 0.01,
            "{name}: channel {k} mean {mean} vs {} (z = {z:.2}, se {se:.2e})",
            UNIT_RGB[k]
        );
    }
    out
}

#[test]
fn diffuse_albedo_one_sphere_vanishes() {
    check("diffuse", r#"{ "type": "diffuse", "reflectance": 1 }"#);
}

#[test]
fn smooth_dielectric_sphere_vanishes() {
    check(
        "dielectric",
        r#"{ "type": "dielectric", "int_ior": 1.5, "ext_ior": 1.0 }"#,
    );
}

#[test]
fn dispersive_dielectric_sphere_vanishes() {
    check(
        "sellmeier",
        r#"{ "type": "dielectric", "int_ior": { "type": "sellmeier", "material": "SF11" }, "ext_ior": 1.0 }"#,
    );
}

#[test]
fn perfect_mirror_sphere_vanishes() {
    check("mirror", r#"{ "type": "conductor", "material": "none" }"#);
}

/// An open shutter makes every camera sample draw a time; in a static scene that changes
/// nothing but the random numbers, so the furnace still vanishes.
#[test]
fn an_open_shutter_in_a_static_scene_changes_nothing() {
    let diffuse = r#"{ "type": "diffuse", "reflectance": 1 }"#;
    let job = furnace_with(diffuse, r#""shutter_open": 0.25, "shutter_close": 0.75,"#);
    assert_eq!(
        (
            job.scene.camera.shutter_open,
            job.scene.camera.shutter_close
        ),
        (0.25, 0.75)
    );
    let open = check_job("open shutter", &job).film.rgb();
    // And the time is drawn: the image differs from the closed-shutter render of the same seed.
    assert_ne!(render_spp(&furnace(diffuse), 64, 3).film.rgb()[0], open[0]);
}
