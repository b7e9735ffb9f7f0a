//! White furnace for glass meshes with sharp edges: a smooth dielectric prism, cube or sheared
//! cube inside a constant environment must be invisible at every pixel, edges included.
//!
//! An error near an edge is local (a column of pixels along it), so the image mean cannot see
//! it: every 4×4 block and every pixel column is tested on its own, as a z-score against the
//! per-pixel variances. The zoomed views put pixels of ~3·10⁻⁴ scene units across a convex
//! edge, where a ray spawned into the glass from one face must not start beyond the plane of the
//! next face (it would then hit that face "from outside" and enter the glass a second time,
//! keeping an uncancelled 1/η² — see `geometry::offset_ray_origin`).

mod common;
use common::*;

/// The sRGB of the unit spectrum under Mitsuba's CIE normalisation (docs/conventions.md §2.4).
const UNIT_RGB: [f64; 3] = [1.20609, 0.94918, 0.91017];

const GLASS: &str = r#"{ "type": "dielectric", "int_ior": 1.5, "ext_ior": 1.0 }"#;
const SF11: &str = r#"{ "type": "dielectric", "int_ior": { "type": "sellmeier", "material": "SF11" }, "ext_ior": 1.0 }"#;

/// `shape` (JSON, without its `bsdf`) of `bsdf` in a unit spectral environment, seen from
/// `origin` towards `target` with a `w`×`h` film.
#[allow(clippy::too_many_arguments)]
fn furnace(
    shape: &str,
    bsdf: &str,
    origin: [f32; 3],
    target: [f32; 3],
    up: [f32; 3],
    fov: f32,
    w: u32,
    h: u32,
) -> Job {
    let shape = shape.trim_end().strip_suffix('}').expect("a JSON object");
    load_json(&format!(
        r#"{{
        "integrator": {{ "type": "path", "max_depth": -1 }},
        "sensor": {{ "type": "perspective", "fov": {fov},
            "to_world": [{{ "look_at": {{ "origin": {origin:?}, "target": {target:?}, "up": {up:?} }} }}],
            "film": {{ "width": {w}, "height": {h} }} }},
        "shapes": [{shape}, "bsdf": {bsdf} }}],
        "emitters": [{{ "type": "constant", "radiance": {{ "type": "spectrum", "value": 1 }} }}]
    }}"#
    ))
}

/// Render and check that no 4×4 block and no pixel column of any channel deviates from the
/// environment by more than 5σ, nor the image mean by more than 5σ or 0.5 %.
fn check(name: &str, scene: &Job, spp: u32) {
    let out = render_spp(scene, spp, 11);
    let (w, h) = (out.film.width() as usize, out.film.height() as usize);
    let rgb = out.film.rgb();
    let var = out.film.variance_of_mean();
    let mut failures = Vec::new();
    let mut worst = 0.0f64;
    for k in 0..3 {
        // z of the mean of the pixels selected by `inside`.
        let z_of = |inside: &dyn Fn(usize, usize) -> bool| -> (f64, f64) {
            let (mut s, mut v, mut n) = (0.0f64, 0.0f64, 0usize);
            for y in 0..h {
                for x in 0..w {
                    if inside(x, y) {
                        s += rgb[k][y * w + x] as f64;
                        v += var[k][y * w + x] as f64;
                        n += 1;
                    }
                }
            }
            let mean = s / n as f64;
            let se = v.sqrt() / n as f64;
            (mean / UNIT_RGB[k], (mean - UNIT_RGB[k]) / se.max(1e-12))
        };
        let (rel, z) = z_of(&|_, _| true);
        worst = worst.max(z.abs());
        if z.abs() > 5.0 || (rel - 1.0).abs() > 0.005 {
            failures.push(format!(
                "channel {k}: image mean {rel:.5} of the environment (z = {z:.1})"
            ));
        }
        for bx in (0..w).step_by(4) {
            for by in (0..h).step_by(4) {
                let (rel, z) = z_of(&|x, y| x / 4 == bx / 4 && y / 4 == by / 4);
                worst = worst.max(z.abs());
                if z.abs() > 5.0 {
                    failures.push(format!(
                        "channel {k}: block at ({bx}, {by}) {rel:.5} of the environment (z = {z:.1})"
                    ));
                }
            }
        }
        for col in 0..w {
            let (rel, z) = z_of(&|x, _| x == col);
            worst = worst.max(z.abs());
            if z.abs() > 5.0 {
                failures.push(format!(
                    "channel {k}: column {col} {rel:.5} of the environment (z = {z:.1})"
                ));
            }
        }
    }
    eprintln!("{name}: largest |z| {worst:.2}");
    assert!(failures.is_empty(), "{name}:\n{}", failures.join("\n"));
}

const PRISM: &str = r#"{ "type": "obj", "filename": "meshes/prism.obj", "face_normals": true }"#;

/// The same prism with sharp 60° vertical edges (the scene's has chamfered ones), as an OBJ.
const SHARP_PRISM_OBJ: &str = "v -0.5000000 0.0000000 0.2886751\nv 0.5000000 0.0000000 0.2886751\nv 0.5000000 1.0000000 0.2886751\nv -0.5000000 1.0000000 0.2886751\nv 0.5000000 0.0000000 0.2886751\nv 0.0000000 0.0000000 -0.5773503\nv 0.0000000 1.0000000 -0.5773503\nv 0.5000000 1.0000000 0.2886751\nv 0.0000000 0.0000000 -0.5773503\nv -0.5000000 0.0000000 0.2886751\nv -0.5000000 1.0000000 0.2886751\nv 0.0000000 1.0000000 -0.5773503\nv -0.5000000 0.0000000 0.2886751\nv 0.0000000 0.0000000 -0.5773503\nv 0.5000000 0.0000000 0.2886751\nv -0.5000000 1.0000000 0.2886751\nv 0.5000000 1.0000000 0.2886751\nv 0.0000000 1.0000000 -0.5773503\nf 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\nf 9 10 11\nf 9 11 12\nf 13 14 15\nf 16 17 18\n";

/// The sharp prism written to a scratch file, as a shape JSON with its absolute path.
fn sharp_prism() -> String {
    let dir = scratch("sharp-prism");
    let path = dir.join("prism60.obj");
    std::fs::write(&path, SHARP_PRISM_OBJ).unwrap();
    format!(
        r#"{{ "type": "obj", "filename": {:?}, "face_normals": true }}"#,
        path.display().to_string()
    )
}

/// `scenes/prism_dispersion.json`'s view of its prism, without the slit light.
#[test]
fn prism_vanishes() {
    let sc = furnace(
        PRISM,
        GLASS,
        [2.75, 0.62, 1.52],
        [0.25, 0.5, -0.144],
        [0.0, 1.0, 0.0],
        32.0,
        80,
        50,
    );
    check("prism", &sc, 256);
}

/// The 60° front edge of a sharp prism (x = 0.5, z = 1/(2√3)), seen along the bisector of its
/// two faces with a 0.01-wide field of view: the edge runs down the middle column.
#[test]
fn prism_edge_vanishes() {
    let prism = sharp_prism();
    let b = [0.866_025_4f32, 0.0, 0.5];
    let e = [0.5f32, 0.5, 0.288_675_1];
    let o = [e[0] + 3.0 * b[0], e[1] + 0.1, e[2] + 3.0 * b[2]];
    let target = [e[0] + 1e-4, e[1], e[2]];
    for (name, bsdf) in [("prism edge", GLASS), ("SF11 prism edge", SF11)] {
        let sc = furnace(&prism, bsdf, o, target, [0.0, 1.0, 0.0], 0.19, 32, 32);
        check(name, &sc, 1024);
    }
}

/// A rotated cube: right-angled edges and corners.
#[test]
fn cube_vanishes() {
    let cube = r#"{ "type": "cube", "to_world": [
        { "rotate": { "axis": [1, 2, 3], "angle": 35 } }, { "scale": 0.8 } ] }"#;
    let sc = furnace(
        cube,
        GLASS,
        [0.3, 0.4, 4.0],
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        40.0,
        48,
        48,
    );
    check("cube", &sc, 256);
    // Zoom onto the edge where the faces x = 0.8 and y = 0.8 meet (unrotated here).
    let cube = r#"{ "type": "cube", "to_world": [{ "scale": 0.8 }] }"#;
    let sc = furnace(
        cube,
        GLASS,
        [0.8 + 2.5, 0.8 + 2.5, 0.3],
        [0.8, 0.8, 0.0],
        [0.0, 0.0, 1.0],
        0.2,
        32,
        32,
    );
    check("cube edge", &sc, 1024);
}

/// A cube sheared by x += 2y: the faces x − 2y = ±1 meet y = ±1 at 26.6° (and at 153.4°).
/// The sharp edge y = 1, x = 3 is seen along its bisector, close up.
#[test]
fn sheared_cube_sharp_edge_vanishes() {
    let sheared = r#"{ "type": "cube", "to_world": [{ "matrix": [
        1, 2, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1 ] }] }"#;
    // Outward normals (1, −2, 0)/√5 and (0, 1, 0); their bisector.
    let b = [0.973_249f32, 0.229_753, 0.0];
    let o = [3.0 + 4.0 * b[0], 1.0 + 4.0 * b[1], 0.2];
    let sc = furnace(
        sheared,
        GLASS,
        o,
        [3.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        0.14,
        32,
        32,
    );
    check("sheared cube edge", &sc, 1024);
    let sc = furnace(
        sheared,
        GLASS,
        [1.0, 0.5, 9.0],
        [0.5, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        40.0,
        48,
        48,
    );
    check("sheared cube", &sc, 256);
}
