//! Motion blur end to end: what a moving object or camera must look like once integrated over
//! the shutter, checked against closed forms and against the static scene.

mod common;
use common::*;
use neumann::compare::{CompareOptions, Estimate, compare};

/// An emitting rectangle whose left edge sweeps from x = −1 to x = 1 during the shutter [0, 1],
/// seen head-on by a camera whose view spans x ∈ [−2, 2] on the plane z = 0 (64 columns of
/// 1/16). A point x is covered for the fraction clamp((x + 1)/2, 0, 1) of the shutter, so the
/// pixel columns integrate that ramp over their footprint (box filter): a linear ramp from
/// black to the emitter's radiance across the middle half of the image.
fn moving_edge_scene(keys_extra: &str) -> String {
    let rect = |x: f32| format!(r#"[{{ "translate": [{x}, 0, 0] }}, {{ "scale": [10, 10, 1] }}]"#);
    format!(
        r#"{{
        "integrator": {{ "type": "path", "max_depth": 1 }},
        "sensor": {{ "type": "perspective", "fov": {fov}, "fov_axis": "x",
            "shutter_open": 0, "shutter_close": 1,
            "to_world": [{{ "look_at": {{ "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] }} }}],
            "film": {{ "width": 64, "height": 8 }} }},
        "shapes": [{{ "type": "rectangle",
            "to_world": {{ "keys": [{{ "time": 0, "to_world": {k0} }}, {keys_extra}{{ "time": 1, "to_world": {k1} }}] }},
            "emitter": {{ "type": "area", "radiance": 1 }} }}]
    }}"#,
        fov = 2.0 * (2.0f64 / 5.0).atan().to_degrees(),
        k0 = rect(9.0),
        k1 = rect(11.0),
    )
}

/// The time-and-pixel average of the coverage of column `i`: ∫ clamp((x + 1)/2, 0, 1) dx over
/// the column's footprint, divided by its width (exact for a piecewise-linear integrand by the
/// midpoint rule on a fine grid).
fn expected_coverage(i: usize) -> f64 {
    let (x0, w) = (-2.0 + i as f64 / 16.0, 1.0 / 16.0);
    let n = 4096;
    (0..n)
        .map(|k| {
            let x = x0 + w * (k as f64 + 0.5) / n as f64;
            ((x + 1.0) / 2.0).clamp(0.0, 1.0)
        })
        .sum::<f64>()
        / n as f64
}

fn check_ramp(name: &str, json: &str) {
    let spp = 256;
    let out = render_spp(&load_json(json), spp, 11);
    let (rgb, var) = (out.film.rgb(), out.film.variance_of_mean());
    let (w, h) = (64usize, 8usize);
    // Column means and their variances (from the film's per-pixel variance of the mean, which
    // holds the time sampling's and the wavelength sampling's noise alike).
    let column = |i: usize| {
        let m = (0..h).map(|y| rgb[1][y * w + i] as f64).sum::<f64>() / h as f64;
        let v = (0..h).map(|y| var[1][y * w + i] as f64).sum::<f64>() / (h * h) as f64;
        (m, v)
    };
    // The last 8 columns are covered at every instant: the emitter's radiance.
    let (full, full_var) = (56..w)
        .map(column)
        .fold((0.0, 0.0), |a, (m, v)| (a.0 + m / 8.0, a.1 + v / 64.0));
    assert!(full > 0.5, "{name}: the emitter is not seen ({full})");
    let mut chi2 = 0.0;
    for i in 0..w {
        let (mean, v) = column(i);
        let p = expected_coverage(i);
        let d = mean - p * full;
        if p == 0.0 {
            assert_eq!(mean, 0.0, "{name}: column {i} sees the emitter");
            continue;
        }
        let z = d / (v + p * p * full_var).sqrt();
        chi2 += z * z;
        assert!(
            z.abs() < 5.0,
            "{name}: column {i}: {mean} vs {} (z = {z:.2})",
            p * full
        );
    }
    // 48 columns see the emitter; χ²(48) exceeds 95 with probability < 1e-4.
    assert!(chi2 < 95.0, "{name}: χ² = {chi2:.1} over the ramp");
}

#[test]
fn a_moving_edge_blurs_into_the_linear_ramp() {
    check_ramp("two keys", &moving_edge_scene(""));
    // A key in the middle on the same line changes nothing (constant speed throughout).
    check_ramp(
        "three keys",
        &moving_edge_scene(
            r#"{ "time": 0.5, "to_world": [{ "translate": [10, 0, 0] }, { "scale": [10, 10, 1] }] }, "#,
        ),
    );
}

/// The camera moving instead of the emitter: the same relative motion, the same ramp.
#[test]
fn a_moving_camera_blurs_a_static_edge_the_same_way() {
    let look = |x: f32| {
        format!(
            r#"[{{ "look_at": {{ "origin": [{x}, 0, 5], "target": [{x}, 0, 0], "up": [0, 1, 0] }} }}]"#
        )
    };
    // Camera moving by −2 in x over the shutter = the scene moving by +2 relative to it; the
    // rectangle's edge sits at x = 1 (where the static-camera case ends).
    let json = moving_edge_scene("")
        .replace(
            r#"[{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }]"#,
            &format!(
                r#"{{ "keys": [{{ "time": 0, "to_world": {} }}, {{ "time": 1, "to_world": {} }}] }}"#,
                look(2.0),
                look(0.0)
            ),
        )
        .replace(
            r#"{ "keys": [{ "time": 0, "to_world": [{ "translate": [9, 0, 0] }, { "scale": [10, 10, 1] }] }, { "time": 1, "to_world": [{ "translate": [11, 0, 0] }, { "scale": [10, 10, 1] }] }] }"#,
            r#"[{ "translate": [11, 0, 0] }, { "scale": [10, 10, 1] }]"#,
        );
    assert!(json.contains(r#""origin": [2, 0, 5]"#) && !json.contains("[9, 0, 0]"));
    check_ramp("moving camera", &json);
}

/// A small Cornell-like box: `tw(i)` is the `to_world` of its i-th shape.
fn box_scene(tw: impl Fn(&str) -> String, shutter: &str) -> String {
    let shapes = [
        (
            r#"[{ "translate": [0, 0.99, 0] }, { "rotate": { "axis": [1, 0, 0], "angle": 90 } }, { "scale": 0.3 }]"#,
            r#""emitter": { "type": "area", "radiance": 8 }"#,
        ),
        (
            r#"[{ "translate": [0, -1, 0] }, { "rotate": { "axis": [1, 0, 0], "angle": -90 } }]"#,
            r#""bsdf": { "type": "diffuse", "reflectance": 0.7 }"#,
        ),
        (
            r#"[{ "translate": [0, 0, -1] }]"#,
            r#""bsdf": { "type": "diffuse", "reflectance": 0.5 }"#,
        ),
        (
            r#"[{ "translate": [0.3, -0.6, 0.2] }, { "rotate": { "axis": [0, 1, 0], "angle": 30 } }, { "scale": [0.3, 0.4, 0.2] }]"#,
            r#""bsdf": { "type": "diffuse", "reflectance": 0.8 }"#,
        ),
    ];
    let kinds = ["rectangle", "rectangle", "rectangle", "cube"];
    let list: Vec<String> = shapes
        .iter()
        .zip(kinds)
        .map(|((chain, rest), kind)| {
            format!(
                r#"{{ "type": "{kind}", "to_world": {}, {rest} }}"#,
                tw(chain)
            )
        })
        .collect();
    format!(
        r#"{{
        "integrator": {{ "type": "path", "max_depth": 5 }},
        "sensor": {{ "type": "perspective", "fov": 45, {shutter}
            "to_world": [{{ "look_at": {{ "origin": [0, 0, 3.5], "target": [0, 0, 0], "up": [0, 1, 0] }} }}],
            "film": {{ "width": 32, "height": 32 }} }},
        "shapes": [{}],
        "emitters": [{{ "type": "point", "position": [-0.5, 0.5, 1], "intensity": 0.5 }}]
    }}"#,
        list.join(", ")
    )
}

/// Keys that are all equal are the static transform: the same image within noise (every shape,
/// the emitter included, goes through the animated path).
#[test]
fn equal_keys_render_the_static_scene() {
    let stat = box_scene(|c| c.to_string(), "");
    let keyed = box_scene(
        |c| {
            format!(
                r#"{{ "keys": [{{ "time": 0, "to_world": {c} }}, {{ "time": 0.4, "to_world": {c} }}, {{ "time": 1, "to_world": {c} }}] }}"#
            )
        },
        r#""shutter_open": 0, "shutter_close": 1,"#,
    );
    let a = load_json(&stat);
    let b = load_json(&keyed);
    assert_eq!(b.scene.aggregate.instance_count(), 4);
    assert_eq!(a.scene.aggregate.instance_count(), 0);
    let ra = render_spp(&a, 256, 1);
    let rb = render_spp(&b, 256, 2);
    // Within noise: the block test, and each channel's mean difference within 4σ (at 256 spp
    // the image means' own noise is ~0.6 %, so a fixed 0.5 % bound would test nothing).
    let opts = CompareOptions {
        block_size: 4,
        max_mean_rel_diff: f64::INFINITY,
        ..CompareOptions::default()
    };
    let report = compare(
        &Estimate::from_film(&rb.film),
        &Estimate::from_film(&ra.film),
        &opts,
    )
    .unwrap();
    assert!(report.pass, "{report}");
    for c in &report.channels {
        assert!(c.mean_rel_diff.abs() < 4.0 * c.mean_rel_diff_se, "{report}");
    }
    // The same render, keyed or not, is no image of a moved scene: moving the cube is seen.
    let moved = box_scene(
        |c| {
            if c.contains("0.3, -0.6") {
                let c2 = c.replace("[0.3, -0.6, 0.2]", "[-0.3, -0.6, 0.2]");
                format!(
                    r#"{{ "keys": [{{ "time": 0, "to_world": {c} }}, {{ "time": 1, "to_world": {c2} }}] }}"#
                )
            } else {
                c.to_string()
            }
        },
        r#""shutter_open": 0, "shutter_close": 1,"#,
    );
    let rm = render_spp(&load_json(&moved), 256, 3);
    let report = compare(
        &Estimate::from_film(&rm.film),
        &Estimate::from_film(&ra.film),
        &opts,
    )
    .unwrap();
    assert!(!report.pass, "a moved cube must be seen: {report}");
}
