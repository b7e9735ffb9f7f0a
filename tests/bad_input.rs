//! Bad input gets one clear line naming the file and the JSON path, exit code 2, no panic, and
//! never a clobbered or half-written output. One test per class of bad input.

mod common;
use common::*;
use std::path::{Path, PathBuf};

const GOOD: &str = r#"{
  "sensor": { "type": "perspective", "fov": 40,
    "to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],
    "film": { "width": 8, "height": 6 }, "sampler": { "sample_count": 1 } },
  "shapes": [ { "type": "sphere", "radius": 1, "bsdf": { "type": "roughconductor", "alpha": 0.2 } } ],
  "emitters": [ { "type": "constant", "radiance": 1 } ]
}"#;

fn neumann(args: &[&str], dir: &Path) -> Run {
    neumann_timed(dir, args, 120)
}

/// Run the binary, failing the test instead of hanging if it runs longer than `secs`.
fn neumann_timed(dir: &Path, args: &[&str], secs: u64) -> Run {
    use std::io::Read;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if start.elapsed().as_secs() > secs {
            let _ = child.kill();
            let _ = child.wait();
            panic!("neumann {args:?} still running after {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    Run {
        code: status.code(),
        stderr: reader.join().unwrap(),
    }
}

/// Run `neumann render SCENE` in `dir` and check a bad-input failure: exit 2, no panic, one
/// line containing every `expect`, within 60 s (no hang, no reading of an endless stream).
fn expect_render_error(dir: &Path, scene: &str, expect: &[&str]) -> String {
    let r = neumann_timed(dir, &["render", scene, "-o", "out.exr", "-q"], 60);
    assert_eq!(r.code, Some(2), "{scene}: exit code; stderr: {}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{scene}: {}", r.stderr);
    assert_eq!(r.stderr.lines().count(), 1, "{scene}: {:?}", r.stderr);
    for e in expect {
        assert!(r.stderr.contains(e), "{scene}: {e:?} not in {:?}", r.stderr);
    }
    r.stderr
}

/// Write `json` as `bad.json` in a scratch dir, render it to an existing `out.exr`, and check
/// the failure: exit 2, one line containing every `expect`, and `out.exr` untouched.
fn expect_scene_error(name: &str, json: &str, expect: &[&str]) -> String {
    let dir = scratch(name);
    std::fs::write(dir.join("bad.json"), json).unwrap();
    std::fs::write(dir.join("out.exr"), b"previous output").unwrap();
    let r = neumann(&["render", "bad.json", "-o", "out.exr", "-q"], &dir);
    assert_eq!(r.code, Some(2), "{name}: exit code; stderr: {}", r.stderr);
    assert!(
        !r.stderr.contains("panicked"),
        "{name}: panicked: {}",
        r.stderr
    );
    let lines: Vec<&str> = r.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{name}: expected one line, got {:?}", lines);
    for e in expect {
        assert!(
            r.stderr.contains(e),
            "{name}: {:?} not in {:?}",
            e,
            r.stderr
        );
    }
    assert_eq!(
        std::fs::read(dir.join("out.exr")).unwrap(),
        b"previous output",
        "{name}: output clobbered"
    );
    let leftovers: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            !p.ends_with("bad.json")
                && !p.ends_with("out.exr")
                && p.extension().is_none_or(|e| e != "ply" && e != "obj")
        })
        .collect();
    assert!(
        leftovers.is_empty(),
        "{name}: left files behind: {leftovers:?}"
    );
    r.stderr
}

#[test]
fn good_scene_renders() {
    let dir = scratch("good");
    std::fs::write(dir.join("good.json"), GOOD).unwrap();
    let r = neumann(
        &[
            "render",
            "good.json",
            "-o",
            "o.exr",
            "-q",
            "--preview",
            "o.png",
        ],
        &dir,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let img = neumann::film::Image::read_exr(dir.join("o.exr")).unwrap();
    assert_eq!((img.width, img.height), (8, 6));
    assert!(dir.join("o.png").is_file());
}

#[test]
fn malformed_json() {
    let s = expect_scene_error(
        "syntax",
        "{ \"sensor\": { \"type\": \"perspective\", ",
        &["bad.json", "invalid JSON"],
    );
    assert!(s.contains("line"), "{s}");
}

#[test]
fn unknown_field() {
    let j = GOOD.replace("\"radius\": 1", "\"radius\": 1, \"radiuss\": 2");
    expect_scene_error(
        "unknown-field",
        &j,
        &["bad.json", "shapes[0]", "unknown field `radiuss`"],
    );
}

#[test]
fn bad_light_sampler() {
    let j = GOOD.replace(
        "\"emitters\"",
        "\"integrator\": { \"type\": \"path\", \"light_sampler\": \"bhv\" },\n  \"emitters\"",
    );
    expect_scene_error(
        "light-sampler",
        &j,
        &[
            "bad.json",
            "integrator.light_sampler",
            "bhv",
            "bvh",
            "power",
            "uniform",
        ],
    );
}

#[test]
fn unknown_type_lists_valid_ones() {
    let j = GOOD.replace("roughconductor", "roughconductr");
    expect_scene_error(
        "unknown-type",
        &j,
        &["shapes[0].bsdf.type", "roughconductr", "roughconductor"],
    );
}

#[test]
fn out_of_range_value() {
    let j = GOOD.replace("\"alpha\": 0.2", "\"alpha\": -1");
    expect_scene_error(
        "range",
        &j,
        &["bad.json: shapes[0].bsdf.alpha: must be > 0, got -1"],
    );
}

#[test]
fn reflectance_above_one() {
    let j = GOOD.replace(
        "{ \"type\": \"roughconductor\", \"alpha\": 0.2 }",
        "{ \"type\": \"diffuse\", \"reflectance\": { \"type\": \"rgb\", \"value\": [0.5, 1.2, 0.1] } }",
    );
    expect_scene_error(
        "reflectance",
        &j,
        &["shapes[0].bsdf.reflectance.value", "[0, 1]"],
    );
}

/// GOOD with its sphere's BSDF taken from `bsdfs.floor`, which is `bsdf`.
fn with_floor(bsdf: &str) -> String {
    GOOD.replace(
        "{ \"type\": \"roughconductor\", \"alpha\": 0.2 }",
        "\"floor\"",
    )
    .replace(
        "\"emitters\":",
        &format!("\"bsdfs\": {{ \"floor\": {bsdf} }},\n  \"emitters\":"),
    )
}

#[test]
fn bad_checkerboards() {
    let checker = |fields: &str| {
        with_floor(&format!(
            r#"{{ "type": "diffuse", "reflectance": {{ "type": "checkerboard", {fields} }} }}"#
        ))
    };
    let cases: [(&str, String, &[&str]); 8] = [
        (
            "checker-unknown-field",
            checker(r#""colour0": 0.5"#),
            &[
                "bad.json: bsdfs.floor.reflectance.colour0: unknown field `colour0`, \
                 expected one of `color0`, `color1`, `to_uv`",
            ],
        ),
        (
            "checker-rgb-above-one",
            checker(r#""color0": { "type": "rgb", "value": [0.2, 1.5, 0.2] }"#),
            &[
                "bad.json: bsdfs.floor.reflectance.color0.value: an RGB reflectance must be in [0, 1]",
            ],
        ),
        (
            "checker-negative",
            checker(r#""color1": -0.1"#),
            &["bad.json: bsdfs.floor.reflectance.color1: must be >= 0, got -0.1"],
        ),
        (
            "checker-blackbody",
            checker(r#""color1": { "type": "blackbody", "temperature": 3000 }"#),
            &["bsdfs.floor.reflectance.color1: a blackbody is only valid as emission"],
        ),
        (
            "checker-color-kind",
            checker(r#""color0": [0.1, 0.2, 0.3]"#),
            &["bsdfs.floor.reflectance.color0", "got an array"],
        ),
        (
            "checker-to-uv-step",
            checker(r#""to_uv": [{ "translate": [1, 0, 0] }, { "scale": [2, 0, 1] }]"#),
            &["bsdfs.floor.reflectance.to_uv[1].scale: must be finite and non-zero"],
        ),
        (
            "checker-unknown-type",
            with_floor(r#"{ "type": "diffuse", "reflectance": { "type": "checker" } }"#),
            &[
                "bsdfs.floor.reflectance.type: unknown spectrum or texture type `checker`; \
                 valid types: rgb, spectrum, blackbody, d65, checkerboard",
            ],
        ),
        (
            "checker-specular",
            with_floor(
                r#"{ "type": "dielectric", "specular_transmittance": { "type": "checkerboard", "color0": 2 } }"#,
            ),
            &["bsdfs.floor.specular_transmittance.color0: a reflectance must be in [0, 1], got 2"],
        ),
    ];
    for (name, json, expect) in &cases {
        expect_scene_error(name, json, expect);
    }
    // The scene without the fault renders.
    let dir = scratch("checker-good");
    std::fs::write(dir.join("good.json"), checker(r#""color1": 0.9"#)).unwrap();
    let r = neumann(&["render", "good.json", "-o", "o.exr", "-q"], &dir);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

#[test]
fn wrong_value_type() {
    let j = GOOD.replace("\"width\": 8", "\"width\": \"eight\"");
    expect_scene_error("type", &j, &["sensor.film.width", "invalid type"]);
}

#[test]
fn missing_required_field() {
    let j = r#"{ "shapes": [] }"#;
    expect_scene_error("missing", j, &["bad.json", "missing field `sensor`"]);
}

#[test]
fn unknown_reference() {
    let j = GOOD.replace(
        "{ \"type\": \"roughconductor\", \"alpha\": 0.2 }",
        "\"nope\"",
    );
    expect_scene_error("ref", &j, &["shapes[0].bsdf", "unknown bsdf id `nope`"]);
}

#[test]
fn missing_mesh_file() {
    let j = GOOD.replace(
        "{ \"type\": \"sphere\", \"radius\": 1,",
        "{ \"type\": \"ply\", \"filename\": \"nothere.ply\",",
    );
    expect_scene_error("mesh-missing", &j, &["shapes[0].filename", "nothere.ply"]);
}

#[test]
fn malformed_mesh_files() {
    let dir_name = "mesh-bad";
    let cases: [(&str, &[u8]); 4] = [
        ("trunc.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\x00\x00"),
        ("header.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n0\n0\n"),
        ("index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        ("nan.obj", b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
    ];
    for (file, bytes) in cases {
        let ty = if file.ends_with("ply") { "ply" } else { "obj" };
        let j = GOOD.replace(
            "{ \"type\": \"sphere\", \"radius\": 1,",
            &format!("{{ \"type\": \"{ty}\", \"filename\": \"{file}\","),
        );
        let dir = scratch(&format!("{dir_name}-{file}"));
        std::fs::write(dir.join(file), bytes).unwrap();
        std::fs::write(dir.join("bad.json"), &j).unwrap();
        std::fs::write(dir.join("out.exr"), b"previous output").unwrap();
        let r = neumann(&["render", "bad.json", "-o", "out.exr", "-q"], &dir);
        assert_eq!(r.code, Some(2), "{file}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{file}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{file}: {}", r.stderr);
        assert!(
            r.stderr.contains("shapes[0].filename") && r.stderr.contains(file),
            "{file}: {}",
            r.stderr
        );
        assert_eq!(
            std::fs::read(dir.join("out.exr")).unwrap(),
            b"previous output"
        );
    }
}

#[test]
fn missing_scene_file() {
    let dir = scratch("noscene");
    let r = neumann(&["render", "absent.json", "-q"], &dir);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr.contains("absent.json") && r.stderr.lines().count() == 1,
        "{}",
        r.stderr
    );
}

#[test]
fn bad_cli_flags() {
    let dir = scratch("cli");
    std::fs::write(dir.join("good.json"), GOOD).unwrap();
    for args in [
        &["render", "good.json", "--spp", "0"][..],
        &["render", "good.json", "--spp", "many"],
        &["render", "good.json", "--time-budget", "-3"],
        // The wall-clock budget was `--time` before scene time existed; the old name is refused.
        &["render", "good.json", "--time", "5"],
        &["render", "good.json", "--threads", "0"],
        &["render", "good.json", "--bogus"],
        &["render", "good.json", "--channels", "cmyk"],
        &["render", "good.json", "--sampler", "sobol"],
        &["validate", "--sampler", "halton"],
        &["render", "good.json", "-o", "no/such/dir/x.exr"],
        &["frobnicate"],
    ] {
        let r = neumann(args, &dir);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{args:?}: {}", r.stderr);
    }
}

#[test]
fn unwritable_output_keeps_previous_file() {
    // The output path is a directory: nothing is written and the directory is untouched.
    let dir = scratch("outdir");
    std::fs::write(dir.join("good.json"), GOOD).unwrap();
    std::fs::create_dir(dir.join("taken.exr")).unwrap();
    let r = neumann(&["render", "good.json", "-o", "taken.exr", "-q"], &dir);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(dir.join("taken.exr").is_dir());
}

#[test]
fn shutter_closing_before_it_opens() {
    let json = GOOD.replace(
        r#""film": { "width": 8"#,
        r#""shutter_open": 1.5, "shutter_close": 0.5, "film": { "width": 8"#,
    );
    expect_scene_error(
        "shutter",
        &json,
        &[
            "bad.json",
            "sensor.shutter_close",
            "must be >= shutter_open (1.5), got 0.5",
        ],
    );
}

/// Keyed `to_world`s: each bad key named by its JSON path, wherever keys are accepted.
#[test]
fn bad_transform_keys() {
    let key = |t: &str, steps: &str| format!(r#"{{ "time": {t}, "to_world": [{steps}] }}"#);
    let id = r#"{ "translate": [0, 0, 0] }"#;
    let keys = |ks: &[String]| format!(r#"{{ "keys": [{}] }}"#, ks.join(", "));
    let sphere = |tw: &str| {
        GOOD.replace(
            r#"{ "type": "sphere", "radius": 1,"#,
            &format!(r#"{{ "type": "sphere", "radius": 1, "to_world": {tw},"#),
        )
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "keys_out_of_order",
            sphere(&keys(&[key("1", id), key("0.5", id)])),
            vec!["shapes[0].to_world.keys[1].time", "increase strictly", "0.5 after 1"],
        ),
        (
            "keys_duplicate_time",
            sphere(&keys(&[key("0", id), key("1", id), key("1", id)])),
            vec!["shapes[0].to_world.keys[2].time", "increase strictly"],
        ),
        (
            "one_key",
            sphere(&keys(&[key("0", id)])),
            vec!["shapes[0].to_world.keys", "at least two keys, got 1"],
        ),
        (
            "no_keys",
            sphere(&keys(&[])),
            vec!["shapes[0].to_world.keys", "at least two keys, got 0"],
        ),
        (
            "non_finite_time",
            sphere(&keys(&[key("0", id), key("1e39", id)])),
            vec!["shapes[0].to_world.keys[1].time", "finite"],
        ),
        (
            "zero_scale_at_a_key",
            sphere(&keys(&[key("0", id), key("1", r#"{ "scale": 0 }"#)])),
            vec!["shapes[0].to_world.keys[1].to_world[0].scale", "non-zero"],
        ),
        (
            "half_turn_between_keys",
            sphere(&keys(&[
                key("0", id),
                key("1", r#"{ "rotate": { "axis": [0, 1, 0], "angle": 180 } }"#),
            ])),
            vec!["shapes[0].to_world.keys[1].to_world", "half turn", "add a key"],
        ),
        (
            "more_than_a_half_turn",
            sphere(&keys(&[
                key("0", r#"{ "rotate": { "axis": [1, 0, 0], "angle": 0 } }"#),
                key("1", r#"{ "rotate": { "axis": [1, 0, 0], "angle": 200 } }"#),
            ])),
            vec!["shapes[0].to_world.keys[1].to_world[0].rotate.angle", "turns by 200°", "half turn"],
        ),
        (
            "mirror_between_keys",
            GOOD.replace(
                r#""shapes": [ { "type": "sphere", "radius": 1,"#,
                &format!(
                    r#""shapes": [ {{ "type": "cube", "to_world": {},"#,
                    keys(&[key("0", id), key("1", r#"{ "scale": [-1, 1, 1] }"#)])
                ),
            ),
            vec!["shapes[0].to_world.keys[1].to_world", "mirrors"],
        ),
        (
            "sphere_key_non_uniform",
            sphere(&keys(&[key("0", id), key("1", r#"{ "scale": [1, 2, 1] }"#)])),
            vec!["shapes[0].to_world.keys[1].to_world", "uniform scale"],
        ),
        (
            "unknown_key_field",
            sphere(r#"{ "keys": [{ "time": 0, "to_world": [], "speed": 2 }, { "time": 1, "to_world": [] }] }"#),
            vec!["shapes[0].to_world.keys[0]", "speed"],
        ),
        (
            "key_without_time",
            sphere(r#"{ "keys": [{ "to_world": [] }, { "time": 1, "to_world": [] }] }"#),
            vec!["shapes[0].to_world.keys[0]", "time"],
        ),
        (
            "unknown_field_beside_keys",
            sphere(r#"{ "keys": [], "interpolation": "linear" }"#),
            vec!["shapes[0].to_world", "interpolation"],
        ),
        (
            "to_world_not_a_list_or_keys",
            sphere(r#""spin""#),
            vec!["shapes[0].to_world", "keys"],
        ),
        (
            "camera_key_with_scale",
            GOOD.replace(
                r#""to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],"#,
                &format!(
                    r#""to_world": {},"#,
                    keys(&[
                        key("0", r#"{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }"#),
                        key("1", r#"{ "scale": 2 }"#),
                    ])
                ),
            ),
            vec!["sensor.to_world.keys[1].to_world", "scale"],
        ),
        (
            "point_light_keys_out_of_order",
            GOOD.replace(
                r#"{ "type": "constant", "radiance": 1 }"#,
                &format!(
                    r#"{{ "type": "point", "to_world": {} }}"#,
                    keys(&[key("2", id), key("1", id)])
                ),
            ),
            vec!["emitters[0].to_world.keys[1].time", "increase strictly"],
        ),
    ];
    for (name, json, expect) in cases {
        let mut e = vec!["bad.json"];
        e.extend(expect);
        expect_scene_error(name, &json, &e);
    }
}

#[test]
fn bad_animation_block() {
    for (i, (block, expect)) in [
        (
            r#"{ "fps": 24, "frames": 0 }"#,
            "bad.json: animation.frames: must be >= 1, got 0",
        ),
        (
            r#"{ "fps": 24, "frames": -2 }"#,
            "bad.json: animation.frames: must be >= 1, got -2",
        ),
        (
            r#"{ "fps": 0, "frames": 4 }"#,
            "bad.json: animation.fps: must be > 0, got 0",
        ),
        (
            r#"{ "fps": 24, "frames": 4, "shutter_angle": 400 }"#,
            "bad.json: animation.shutter_angle: must be in [0, 360] degrees, got 400",
        ),
        (
            r#"{ "fps": 24, "frames": 4, "start": -1e40 }"#,
            "bad.json: animation.start: must be finite: -1e40 is beyond the range of 32-bit floats",
        ),
        (
            r#"{ "fps": 24 }"#,
            "bad.json: animation: missing field `frames`",
        ),
        (
            r#"{ "frames": 3 }"#,
            "bad.json: animation: missing field `fps`",
        ),
        (
            r#"{ "fps": 24, "frames": 2.5 }"#,
            "bad.json: animation.frames: invalid type",
        ),
        (
            r#"{ "fps": 24, "frames": 4, "shutter": 90 }"#,
            "bad.json: animation.shutter: unknown field `shutter`",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let json = GOOD.replacen('{', &format!("{{ \"animation\": {block},"), 1);
        expect_scene_error(&format!("animation-{i}"), &json, &[expect]);
    }
}

#[test]
fn bad_frame_flags() {
    let dir = scratch("frame-flags");
    std::fs::write(dir.join("good.json"), GOOD).unwrap();
    let anim = GOOD.replacen('{', r#"{ "animation": { "fps": 24, "frames": 3 },"#, 1);
    std::fs::write(dir.join("anim.json"), anim).unwrap();
    for (args, expect) in [
        (
            &["good.json", "--frames", "0..2"][..],
            "--frames: good.json has no `animation` block",
        ),
        (
            &["anim.json", "--frames", "0..5"],
            "--frames: 0..5 is outside the scene's frames 0..3",
        ),
        (&["anim.json", "--frames", "3"], "--frames: 3..4 is outside"),
        (
            &["anim.json", "--frames", "2..1"],
            "--frames: the range 2..1 is empty",
        ),
        (
            &["anim.json", "--frames", "x"],
            "--frames: expected a frame range",
        ),
        (
            &["anim.json", "--frames", "0..2", "-o", "out.exr"],
            "-o: `out.exr` has no frame number",
        ),
        (
            &[
                "anim.json",
                "--frames",
                "0..2",
                "-o",
                "f%d.exr",
                "--preview",
                "p.png",
            ],
            "--preview: `p.png` has no frame number",
        ),
        (
            &["anim.json", "--frames", "0..2", "-o", "f%d_%02d.exr"],
            "-o: `f%d_%02d.exr` has two frame numbers",
        ),
        (
            &["anim.json", "-o", "f%s.exr"],
            "-o: `%s` in `f%s.exr` is not a frame number",
        ),
        (
            &[
                "anim.json",
                "--frames",
                "1",
                "-o",
                "f%d.exr",
                "--preview",
                "p%x.png",
            ],
            "--preview: `%x` in `p%x.png` is not a frame number",
        ),
    ] {
        let mut a = vec!["render", "-q"];
        a.extend_from_slice(args);
        let r = neumann(&a, &dir);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{args:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(expect), "{args:?}: {}", r.stderr);
    }
    let mut left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    left.sort();
    assert_eq!(left, ["anim.json", "good.json"], "nothing may be written");
}

// ---------------------------------------------------------------------------------------------
// Issue 10, class 1: a scene file is one JSON document, and no object states a key twice.

#[test]
fn content_after_the_scene_object() {
    for (i, tail) in [
        " {}",
        "\n]",
        " \"sensor\"",
        "\n{ \"shapes\": [] }",
        " 0",
        " x",
    ]
    .iter()
    .enumerate()
    {
        expect_scene_error(
            &format!("trailing-{i}"),
            &format!("{GOOD}{tail}"),
            &[
                "bad.json: invalid JSON: content after the scene object",
                "line",
            ],
        );
    }
    // Trailing whitespace is fine.
    let dir = scratch("trailing-ws");
    std::fs::write(dir.join("good.json"), format!("{GOOD}\n\n \t\r\n")).unwrap();
    let r = neumann(&["render", "good.json", "-o", "o.exr", "-q"], &dir);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

#[test]
fn duplicate_keys_anywhere() {
    let sphere =
        r#"{ "type": "sphere", "radius": 1, "bsdf": { "type": "roughconductor", "alpha": 0.2 } }"#;
    let shape = |s: &str| GOOD.replace(sphere, s);
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "top",
            GOOD.replacen("\"shapes\"", "\"shapes\": [],\n  \"shapes\"", 1),
            "shapes",
        ),
        (
            "shape-field",
            shape(r#"{ "type": "sphere", "radius": 1, "radius": 2 }"#),
            "shapes[0].radius",
        ),
        (
            "shape-type",
            shape(r#"{ "type": "sphere", "type": "cube" }"#),
            "shapes[0].type",
        ),
        (
            "bsdf-field",
            shape(
                r#"{ "type": "sphere", "bsdf": { "type": "roughconductor", "alpha": 0.2, "alpha": 0.3 } }"#,
            ),
            "shapes[0].bsdf.alpha",
        ),
        (
            "bsdf-type",
            shape(r#"{ "type": "sphere", "bsdf": { "type": "diffuse", "type": "conductor" } }"#),
            "shapes[0].bsdf.type",
        ),
        (
            "spectrum-field",
            shape(
                r#"{ "type": "sphere", "emitter": { "type": "area", "radiance": { "type": "blackbody", "temperature": 3000, "temperature": 6500 } } }"#,
            ),
            "shapes[0].emitter.radiance.temperature",
        ),
        (
            "texture-field",
            shape(
                r#"{ "type": "sphere", "bsdf": { "type": "diffuse", "reflectance": { "type": "checkerboard", "color0": 0.1, "color0": 0.9 } } }"#,
            ),
            "shapes[0].bsdf.reflectance.color0",
        ),
        (
            "ior",
            shape(
                r#"{ "type": "sphere", "bsdf": { "type": "dielectric", "int_ior": { "type": "sellmeier", "material": "SF11", "material": "BK7" } } }"#,
            ),
            "shapes[0].bsdf.int_ior.material",
        ),
        (
            "transform-step",
            shape(
                r#"{ "type": "sphere", "to_world": [{ "translate": [1, 0, 0], "translate": [2, 0, 0] }] }"#,
            ),
            "shapes[0].to_world[0].translate",
        ),
        (
            "keys",
            shape(
                r#"{ "type": "sphere", "to_world": { "keys": [{ "time": 0, "to_world": [], "time": 1 }, { "time": 2, "to_world": [] }] } }"#,
            ),
            "shapes[0].to_world.keys[0].time",
        ),
        (
            "mesh",
            shape(r#"{ "type": "obj", "filename": "a.obj", "filename": "b.obj" }"#),
            "shapes[0].filename",
        ),
        (
            "look-at",
            GOOD.replace(r#""up": [0, 1, 0]"#, r#""up": [0, 1, 0], "up": [1, 0, 0]"#),
            "sensor.to_world[0].look_at.up",
        ),
        (
            "film",
            GOOD.replace(r#""width": 8,"#, r#""width": 8, "width": 16,"#),
            "sensor.film.width",
        ),
        (
            "emitter",
            GOOD.replace(r#""radiance": 1 }"#, r#""radiance": 1, "radiance": 2 }"#),
            "emitters[0].radiance",
        ),
        (
            "named-spectra",
            GOOD.replacen('{', r#"{ "spectra": { "s": 0.5, "s": 0.7 },"#, 1),
            "spectra.s",
        ),
        (
            "named-bsdfs",
            GOOD.replacen(
                '{',
                r#"{ "bsdfs": { "b": { "type": "diffuse" }, "b": { "type": "conductor" } },"#,
                1,
            ),
            "bsdfs.b",
        ),
        (
            "animation",
            GOOD.replacen(
                '{',
                r#"{ "animation": { "fps": 24, "frames": 2, "fps": 30 },"#,
                1,
            ),
            "animation.fps",
        ),
        (
            "integrator",
            GOOD.replacen(
                '{',
                r#"{ "integrator": { "type": "path", "max_depth": 3, "max_depth": 4 },"#,
                1,
            ),
            "integrator.max_depth",
        ),
        (
            // The same key written with an escape is the same key.
            "escaped",
            shape(r#"{ "type": "sphere", "radius": 1, "rad\u0069us": 2 }"#),
            "shapes[0].radius",
        ),
    ];
    for (name, json, path) in &cases {
        let key = path.rsplit(['.', ']']).next().unwrap();
        expect_scene_error(
            &format!("dup-{name}"),
            json,
            &[&format!("bad.json: {path}: duplicate key `{key}`")],
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 10, class 2: every file a scene names is a regular file of a bounded size.

fn mkfifo(path: &Path) {
    let ok = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "mkfifo {}", path.display());
}

/// A sparse file of `len` bytes: as large as it says, without taking the disk.
fn sparse(path: &Path, len: u64) {
    std::fs::File::create(path).unwrap().set_len(len).unwrap();
}

#[test]
fn scene_path_that_is_not_a_regular_file() {
    let dir = scratch("scene-kinds");
    std::fs::create_dir(dir.join("adir.json")).unwrap();
    mkfifo(&dir.join("fifo.json"));
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.json")).unwrap();
    sparse(&dir.join("huge.json"), 300 << 20);
    for (scene, expect) in [
        ("/dev/zero", "is a character device, not a regular file"),
        ("zero.json", "is a character device, not a regular file"),
        ("adir.json", "is a directory, not a regular file"),
        ("fifo.json", "is a named pipe (FIFO), not a regular file"),
        (
            "huge.json",
            "it is 300.0 MiB, more than the 256.0 MiB allowed",
        ),
        ("absent.json", "scene file not found"),
    ] {
        expect_render_error(&dir, scene, &[scene, expect]);
    }
    // `scene --canonical` reads the scene the same way.
    let r = neumann_timed(&dir, &["scene", "--canonical", "/dev/zero"], 60);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("character device"), "{}", r.stderr);
}

#[test]
fn mesh_path_that_is_not_a_regular_file() {
    let dir = scratch("mesh-kinds");
    std::fs::create_dir(dir.join("adir.ply")).unwrap();
    mkfifo(&dir.join("fifo.obj"));
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.ply")).unwrap();
    let max = neumann::shape::input::mesh_max_bytes();
    sparse(&dir.join("huge.ply"), max + 1);
    for (ty, file, expect) in [
        (
            "ply",
            "/dev/zero",
            "is a character device, not a regular file",
        ),
        (
            "obj",
            "/dev/urandom",
            "is a character device, not a regular file",
        ),
        (
            "ply",
            "zero.ply",
            "is a character device, not a regular file",
        ),
        ("ply", "adir.ply", "is a directory, not a regular file"),
        (
            "obj",
            "fifo.obj",
            "is a named pipe (FIFO), not a regular file",
        ),
        ("ply", "huge.ply", "more than the"),
        ("obj", "absent.obj", "mesh file not found"),
    ] {
        let json = GOOD.replace(
            "{ \"type\": \"sphere\", \"radius\": 1,",
            &format!("{{ \"type\": \"{ty}\", \"filename\": \"{file}\","),
        );
        std::fs::write(dir.join("bad.json"), json).unwrap();
        expect_render_error(
            &dir,
            "bad.json",
            &["bad.json: shapes[0].filename", file, expect],
        );
    }
}

#[test]
fn ply_counts_beyond_the_file() {
    let dir = scratch("ply-counts");
    let head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
    let tri: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .chain([3u8])
        .chain([0u32, 1, 2].iter().flat_map(|i| i.to_le_bytes()))
        .collect();
    let face = "element face 1\nproperty list uchar int vertex_indices\n";
    let cases: [(&str, String, Option<&str>); 3] = [
        // An element without properties and a huge count: nothing to read, loads at once.
        (
            "empty.ply",
            format!("{head}element marker 18446744073709551615\n{face}end_header\n"),
            None,
        ),
        (
            "vertices.ply",
            format!("{head}{face}end_header\n").replace("vertex 3", "vertex 3000000000000"),
            Some("element 'vertex' has 3000000000000 records of at least 12 bytes"),
        ),
        (
            "faces.ply",
            format!("{head}{face}end_header\n").replace("face 1", "face 99999999999"),
            Some("element 'face' has 99999999999 records"),
        ),
    ];
    for (file, header, expect) in cases {
        let mut bytes = header.into_bytes();
        bytes.extend_from_slice(&tri);
        std::fs::write(dir.join(file), &bytes).unwrap();
        let json = GOOD.replace(
            "{ \"type\": \"sphere\", \"radius\": 1,",
            &format!("{{ \"type\": \"ply\", \"filename\": \"{file}\","),
        );
        std::fs::write(dir.join("s.json"), json).unwrap();
        match expect {
            Some(e) => {
                expect_render_error(&dir, "s.json", &["s.json: shapes[0].filename", file, e]);
            }
            None => {
                let r = neumann_timed(&dir, &["render", "s.json", "-o", "o.exr", "-q"], 60);
                assert_eq!(r.code, Some(0), "{file}: {}", r.stderr);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 10, class 3: encodings and line ends.

#[test]
fn scene_encodings() {
    let dir = scratch("scene-enc");
    // A UTF-8 byte-order mark and CRLF line ends are accepted, and render the same image.
    std::fs::write(dir.join("plain.json"), GOOD).unwrap();
    std::fs::write(
        dir.join("bom.json"),
        format!("\u{feff}{}", GOOD.replace('\n', "\r\n")),
    )
    .unwrap();
    std::fs::write(dir.join("cr.json"), GOOD.replace('\n', "\r")).unwrap();
    let mut images = Vec::new();
    for scene in ["plain.json", "bom.json", "cr.json"] {
        let r = neumann(&["render", scene, "-o", "o.exr", "-q", "--seed", "3"], &dir);
        assert_eq!(r.code, Some(0), "{scene}: {}", r.stderr);
        images.push(
            neumann::film::Image::read_exr(dir.join("o.exr"))
                .unwrap()
                .channels,
        );
    }
    assert!(images.iter().all(|i| *i == images[0]));
    // What is not UTF-8 is refused with what it is.
    let utf16: Vec<u8> = [0xff, 0xfe]
        .into_iter()
        .chain(GOOD.encode_utf16().flat_map(|u| u.to_le_bytes()))
        .collect();
    std::fs::write(dir.join("utf16.json"), utf16).unwrap();
    let mut latin1 = GOOD.as_bytes().to_vec();
    latin1.splice(2..2, *b"\"n\xe9\": 1, ");
    std::fs::write(dir.join("latin1.json"), latin1).unwrap();
    expect_render_error(
        &dir,
        "utf16.json",
        &["utf16.json: the scene file is UTF-16 text; save it as UTF-8"],
    );
    expect_render_error(
        &dir,
        "latin1.json",
        &["latin1.json: the scene file is not UTF-8 text (byte 0xe9 at offset 4)"],
    );
}

#[test]
fn mesh_encodings_and_line_ends() {
    let dir = scratch("mesh-enc");
    let obj = "# a quad\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";
    let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n-1 -1 0\n1 -1 0\n1 1 0\n-1 1 0\n4 0 1 2 3\n";
    let variants = |t: &str| {
        [
            ("lf", t.to_string()),
            ("crlf", t.replace('\n', "\r\n")),
            ("cr", t.replace('\n', "\r")),
            ("bom", format!("\u{feff}{t}")),
            ("bom-cr", format!("\u{feff}{}", t.replace('\n', "\r"))),
        ]
    };
    for (ty, text) in [("obj", obj), ("ply", ply)] {
        let mut images = Vec::new();
        for (v, t) in variants(text) {
            let file = format!("{v}.{ty}");
            std::fs::write(dir.join(&file), t).unwrap();
            let json = GOOD
                .replace(
                    "{ \"type\": \"sphere\", \"radius\": 1,",
                    &format!("{{ \"type\": \"{ty}\", \"filename\": \"{file}\", \"to_world\": [{{ \"rotate\": {{ \"axis\": [1, 0, 0], \"angle\": 20 }} }}],"),
                );
            std::fs::write(dir.join("m.json"), json).unwrap();
            let r = neumann(
                &["render", "m.json", "-o", "o.exr", "-q", "--seed", "5"],
                &dir,
            );
            assert_eq!(r.code, Some(0), "{file}: {}", r.stderr);
            images.push((
                file,
                neumann::film::Image::read_exr(dir.join("o.exr"))
                    .unwrap()
                    .channels,
            ));
        }
        for (file, img) in &images {
            assert!(*img == images[0].1, "{file} renders unlike {}", images[0].0);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 10, class 4: numeric messages say what is wrong, and scale does not make a transform
// singular.

/// `scenes/cornell_box.json` with every length multiplied by `s` (shapes' `to_world` prefixed
/// with a scale, the camera's position and clip distances scaled), at 16×16.
fn cornell_scaled(s: f32) -> String {
    use serde_json::{Value, json};
    let text = std::fs::read_to_string(repo().join("scenes/cornell_box.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    let scale = |x: &mut Value| *x = json!(x.as_f64().unwrap() as f32 * s);
    let sensor = &mut v["sensor"];
    for k in ["near_clip", "far_clip"] {
        scale(&mut sensor[k]);
    }
    let look = &mut sensor["to_world"][0]["look_at"];
    for k in ["origin", "target"] {
        for x in look[k].as_array_mut().unwrap() {
            scale(x);
        }
    }
    sensor["film"]["width"] = json!(16);
    sensor["film"]["height"] = json!(16);
    for shape in v["shapes"].as_array_mut().unwrap() {
        let tw = shape["to_world"].as_array_mut().unwrap();
        tw.insert(0, json!({ "scale": s }));
    }
    serde_json::to_string(&v).unwrap()
}

/// The Cornell box renders the same image at every uniform scale the renderer's f32 arithmetic
/// holds (its mean within 1 %, in fact to 7 digits); at 1e13 it lies beyond the scene extent of
/// ±1e12 and is refused instead of rendering black.
#[test]
fn uniform_scale_of_any_size_is_not_singular() {
    let dir = scratch("scaled");
    let mean = |s: f32| {
        let file = format!("s{s:e}.json");
        std::fs::write(dir.join(&file), cornell_scaled(s)).unwrap();
        let r = neumann(&["render", &file, "-o", "o.exr", "-q", "--spp", "16"], &dir);
        assert_eq!(r.code, Some(0), "scale {s}: {}", r.stderr);
        let img = neumann::film::Image::read_exr(dir.join("o.exr")).unwrap();
        let (_, r) = &img.channels.iter().find(|(n, _)| n == "R").unwrap();
        r.iter().sum::<f32>() / r.len() as f32
    };
    std::fs::write(dir.join("huge.json"), cornell_scaled(1e13)).unwrap();
    expect_render_error(
        &dir,
        "huge.json",
        &["huge.json: shapes[0]: lies beyond ±1e12"],
    );
    let base = mean(1.0);
    for s in [1e-12, 1e-9, 1e-6, 1e-3, 1e3, 1e6, 1e9, 1e11] {
        let m = mean(s);
        assert!(
            (m / base - 1.0).abs() < 0.01,
            "scale {s}: mean {m} against {base}"
        );
    }
}

#[test]
fn degenerate_transforms_are_still_singular() {
    let sphere = r#"{ "type": "sphere", "radius": 1,"#;
    for (i, (tw, expect)) in [
        (
            r#"[{ "scale": [1, 1, 0] }]"#,
            "shapes[0].to_world[0].scale: must be finite and non-zero",
        ),
        (
            r#"[{ "matrix": [1, 1, 0, 0, 0, 1e-9, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1] }]"#,
            "shapes[0].to_world: the transform is singular: its axes are coplanar",
        ),
        (
            r#"[{ "matrix": [[1, 2, 3, 0], [2, 4, 6, 0], [1, 1, 1, 0], [0, 0, 0, 1]] }]"#,
            "shapes[0].to_world: the transform is singular",
        ),
        (
            r#"[{ "scale": 1e30 }, { "scale": 1e30 }]"#,
            "shapes[0].to_world: the transform is not finite",
        ),
        (
            r#"[{ "scale": 1e-30 }, { "scale": 1e-9 }]"#,
            "shapes[0].to_world: the transform's inverse overflows",
        ),
        (
            r#"[{ "scale": 1e-30 }, { "scale": 1e-20 }]"#,
            "shapes[0].to_world: the transform is singular: an axis has length 0",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let json = GOOD.replace(sphere, &format!(r#"{{ "type": "cube", "to_world": {tw},"#));
        expect_scene_error(&format!("singular-{i}"), &json, &["bad.json", expect]);
    }
}

#[test]
fn numbers_beyond_f32_say_finite() {
    for (i, (from, to, path)) in [
        ("\"radius\": 1", "\"radius\": 1e39", "shapes[0].radius"),
        ("\"alpha\": 0.2", "\"alpha\": -4e38", "shapes[0].bsdf.alpha"),
        ("\"fov\": 40", "\"fov\": 1e300", "sensor.fov"),
        ("\"width\": 8", "\"width\": 1e39", "sensor.film.width"),
        (
            "[0, 0, 5]",
            "[0, 0, 5e38]",
            "sensor.to_world[0].look_at.origin[2]",
        ),
        (
            "\"radiance\": 1",
            "\"radiance\": 3.5e38",
            "emitters[0].radiance",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let json = GOOD.replace(from, to);
        expect_scene_error(
            &format!("f32-{i}"),
            &json,
            &[&format!("bad.json: {path}: must be finite: ")],
        );
    }
    let json = GOOD.replace("\"radius\": 1", "\"radius\": 1e-50");
    expect_scene_error(
        "f32-tiny",
        &json,
        &["bad.json: shapes[0].radius: 1e-50 is too small for a 32-bit float"],
    );
}

// ---------------------------------------------------------------------------------------------
// Issue 10, class 5: quantities derived from valid fields (camera products, light powers, the
// scene's extent) must stay finite, or the scene is refused before it can make a NaN ray.

/// GOOD with the sensor given `fields` and the type `ty`.
fn sensor(ty: &str, fields: &str) -> String {
    GOOD.replace(
        r#""type": "perspective", "fov": 40,"#,
        &format!(r#""type": "{ty}", {fields}"#),
    )
}

#[test]
fn camera_products_that_overflow() {
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "far",
            sensor("perspective", r#""fov": 90, "far_clip": 3e38,"#),
            "sensor.far_clip: 3e38 times the corner rays' length per unit depth (1.6008e0) overflows",
        ),
        (
            "lens-far-default-focus",
            sensor("thinlens", r#""fov": 120, "aperture_radius": 0.1, "far_clip": 1e38,"#),
            "sensor.focus_distance: 1e38 times the corner rays' 1/cos θ",
        ),
        (
            "focus",
            sensor("thinlens", r#""fov": 90, "aperture_radius": 0.1, "focus_distance": 3e38,"#),
            "sensor.focus_distance",
        ),
        (
            "aperture",
            sensor("thinlens", r#""fov": 40, "aperture_radius": 1e30, "focus_distance": 1,"#),
            "sensor.",
        ),
        (
            "aperture-far",
            sensor("thinlens", r#""fov": 40, "aperture_radius": 1e25, "focus_distance": 1e-10, "near_clip": 1e-12,"#),
            "sensor.",
        ),
        (
            "near",
            sensor("thinlens", r#""fov": 40, "aperture_radius": 1e10, "focus_distance": 1e-10, "near_clip": 1,"#),
            "sensor.near_clip",
        ),
        (
            "focal-length",
            sensor("perspective", r#""focal_length": "1e-30mm","#),
            "sensor.focal_length: gives a 8×6 film the half-angle tangents",
        ),
        (
            "far-away",
            GOOD.replace("[0, 0, 5]", "[0, 0, 1e30]"),
            "sensor.to_world: places the camera at",
        ),
        (
            "far-away-key",
            GOOD.replace(
                r#""to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],"#,
                r#""to_world": { "keys": [
                    { "time": 0, "to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }] },
                    { "time": 1, "to_world": [{ "look_at": { "origin": [0, 0, 1e25], "target": [0, 0, 0], "up": [0, 1, 0] } }] }] },"#,
            ),
            "sensor.to_world: places the camera at",
        ),
    ];
    for (name, json, expect) in &cases {
        expect_scene_error(&format!("camera-{name}"), json, &["bad.json", expect]);
    }
}

#[test]
fn scene_extent_and_light_power() {
    let sphere = r#"{ "type": "sphere", "radius": 1,"#;
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "shape-far",
            GOOD.replace(sphere, r#"{ "type": "sphere", "center": [1e20, 0, 0],"#),
            "shapes[0]: lies beyond ±1e12",
        ),
        (
            "mesh-huge",
            GOOD.replace(sphere, r#"{ "type": "cube", "to_world": [{ "scale": 1e13 }],"#),
            "shapes[0]: lies beyond ±1e12 (its bounds reach 1e13)",
        ),
        (
            "mesh-far",
            GOOD.replace(sphere, r#"{ "type": "cube", "to_world": [{ "translate": [0, -3e12, 0] }],"#),
            "shapes[0]: lies beyond ±1e12 (its bounds reach 3e12)",
        ),
        (
            "point-far",
            GOOD.replace(
                r#"{ "type": "constant", "radiance": 1 }"#,
                r#"{ "type": "point", "position": [0, 1e25, 0] }"#,
            ),
            "emitters[0]: lies beyond ±1e12",
        ),
        (
            "area-power",
            GOOD.replace(
                sphere,
                r#"{ "type": "sphere", "radius": 1e11, "emitter": { "type": "area", "radiance": 1e20 },"#,
            ),
            "shapes[0].emitter.radiance: the light's power",
        ),
    ];
    for (name, json, expect) in &cases {
        expect_scene_error(&format!("extent-{name}"), json, &["bad.json", expect]);
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 10, class 6: valid-looking values that would silently give a wrong image.

#[test]
fn tiny_gaussian_and_overflowing_emission() {
    let light = r#"{ "type": "constant", "radiance": 1 }"#;
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "stddev",
            GOOD.replace(r#""height": 6 }"#, r#""height": 6, "rfilter": { "type": "gaussian", "stddev": 0.01 } }"#),
            "sensor.film.rfilter.stddev: gaussian stddev must be in [0.125, 3.75] px",
        ),
        (
            "point",
            GOOD.replace(light, r#"{ "type": "point", "intensity": 1e31 }"#),
            "emitters[0].intensity: the emitted spectrum peaks at",
        ),
        (
            "d65-scale",
            GOOD.replace(light, r#"{ "type": "constant", "radiance": { "type": "d65", "scale": 3e38 } }"#),
            "emitters[0].radiance.scale: the emitted spectrum is inf",
        ),
        (
            "blackbody",
            GOOD.replace(light, r#"{ "type": "directional", "irradiance": { "type": "blackbody", "temperature": 1e30 } }"#),
            "emitters[0].irradiance: the emitted spectrum",
        ),
        (
            "rgb",
            GOOD.replace(light, r#"{ "type": "constant", "radiance": { "type": "rgb", "value": [3e38, 0, 0] } }"#),
            "emitters[0].radiance.value: the emitted spectrum",
        ),
        (
            "tabulated",
            GOOD.replace(light, r#"{ "type": "constant", "radiance": { "type": "spectrum", "value": [[400, 1], [500.5, 2e30], [600, 1]] } }"#),
            "emitters[0].radiance.value: the emitted spectrum peaks at 2e30 at 500.5 nm",
        ),
        (
            "named",
            GOOD.replace(light, r#"{ "type": "constant", "radiance": "hot" }"#)
                .replacen('{', r#"{ "spectra": { "hot": { "type": "d65", "scale": 2e30 } },"#, 1),
            "spectra.hot.scale: the emitted spectrum peaks at",
        ),
    ];
    for (name, json, expect) in &cases {
        expect_scene_error(&format!("silent-{name}"), json, &["bad.json", expect]);
    }
    // At the bounds: accepted.
    let dir = scratch("silent-ok");
    let ok = GOOD
        .replace(
            light,
            r#"{ "type": "point", "intensity": 1e20, "position": [0, 0, 1e11] }"#,
        )
        .replace(
            r#""height": 6 }"#,
            r#""height": 6, "rfilter": { "type": "gaussian", "stddev": 0.125 } }"#,
        );
    std::fs::write(dir.join("ok.json"), ok).unwrap();
    let r = neumann(&["render", "ok.json", "-o", "o.exr", "-q"], &dir);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

#[test]
fn mesh_the_machine_cannot_hold() {
    use std::io::Write;
    let dir = scratch("mesh-memory");
    // A binary PLY whose faces (one byte each at least: an empty list) fit in the file, but
    // whose triangles with their BVH would not fit in memory; the body is a sparse file.
    let faces =
        neumann::shape::input::physical_memory() / 2 / neumann::shape::input::BYTES_PER_TRIANGLE
            + 1;
    let header = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n"
    );
    let path = dir.join("big.ply");
    let mut f = std::fs::File::create(&path).unwrap();
    f.write_all(header.as_bytes()).unwrap();
    f.set_len(header.len() as u64 + faces).unwrap();
    let json = GOOD.replace(
        "{ \"type\": \"sphere\", \"radius\": 1,",
        "{ \"type\": \"ply\", \"filename\": \"big.ply\",",
    );
    std::fs::write(dir.join("s.json"), json).unwrap();
    expect_render_error(
        &dir,
        "s.json",
        &[
            "s.json: shapes[0].filename",
            "big.ply",
            &format!("{faces} faces need about"),
            "more than half of this machine's",
        ],
    );
}

/// Found by fuzzing: a key holding an escaped newline (or another control character) must not
/// break the one-line message.
#[test]
fn control_characters_in_keys_stay_on_one_line() {
    let json = GOOD.replacen('{', r#"{ "a\nb\r\u2028": 1,"#, 1);
    let e = expect_scene_error(
        "key-newline",
        &json,
        &["bad.json: a\\nb\\r\\u{2028}: unknown field"],
    );
    assert!(!e.trim_end().contains(['\n', '\r']), "{e:?}");
}

#[test]
fn numbers_beyond_f64_and_odd_lengths() {
    let json = GOOD.replace("\"radius\": 1", "\"radius\": 1e400");
    expect_scene_error(
        "f64",
        &json,
        &["bad.json: shapes[0].radius: must be finite: the number is beyond the range of floats"],
    );
    let json = GOOD.replace("\"fov\": 40,", "\"focal_length\": \"1e39mm\",");
    expect_scene_error(
        "focal-inf",
        &json,
        &["bad.json: sensor.focal_length: expected a finite length > 0"],
    );
    let dir = scratch("obj-utf16");
    let obj: Vec<u8> = [0xff, 0xfe]
        .into_iter()
        .chain(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
                .encode_utf16()
                .flat_map(|u| u.to_le_bytes()),
        )
        .collect();
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    let json = GOOD.replace(
        "{ \"type\": \"sphere\", \"radius\": 1,",
        "{ \"type\": \"obj\", \"filename\": \"m.obj\",",
    );
    std::fs::write(dir.join("s.json"), json).unwrap();
    expect_render_error(
        &dir,
        "s.json",
        &[
            "s.json: shapes[0].filename",
            "m.obj: the file is UTF-16 text",
        ],
    );
}

/// serde's derived readers also take a struct from an array of its field values in declaration
/// order (`"film": [64, 64]` was a 64×64 film, and a whole scene could be an array). Every
/// object of every committed scene, at any depth, written as the array of its values must be
/// refused, naming the file and that object's JSON path.
#[test]
fn objects_written_as_arrays() {
    use serde_json::Value;
    fn objects(
        v: &Value,
        path: &str,
        out: &mut Vec<(Vec<PathStep>, String)>,
        at: &mut Vec<PathStep>,
    ) {
        match v {
            Value::Object(m) => {
                out.push((at.clone(), path.to_string()));
                for (k, x) in m {
                    at.push(PathStep::Key(k.clone()));
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    objects(x, &p, out, at);
                    at.pop();
                }
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    at.push(PathStep::Index(i));
                    objects(x, &format!("{path}[{i}]"), out, at);
                    at.pop();
                }
            }
            _ => {}
        }
    }
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in ["scenes", "scenes/stress"] {
        for e in std::fs::read_dir(repo().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "json") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 15, "{files:?}");
    let mut cases = 0;
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let doc: Value = serde_json::from_str(&text).unwrap();
        let mut found = Vec::new();
        objects(&doc, "", &mut found, &mut Vec::new());
        for (steps, path) in found {
            let mut bad = doc.clone();
            let target = steps.iter().fold(&mut bad, |v, s| match s {
                PathStep::Key(k) => &mut v[k.as_str()],
                PathStep::Index(i) => &mut v[*i],
            });
            let values: Vec<Value> = target.as_object().unwrap().values().cloned().collect();
            *target = Value::Array(values);
            let json = serde_json::to_string(&bad).unwrap();
            let name = Path::new("as_array.json");
            let err = match neumann::scene::load_str(&json, name, file.parent().unwrap()) {
                Ok(_) => panic!("{}: {path:?} as an array was accepted", file.display()),
                Err(e) => e.to_string(),
            };
            assert_eq!(err.lines().count(), 1, "{err}");
            let at = if path.is_empty() {
                "as_array.json: ".to_string()
            } else {
                format!("as_array.json: {path}")
            };
            assert!(err.contains(&at), "{}: {path:?}: {err}", file.display());
            cases += 1;
        }
    }
    assert!(cases > 300, "{cases} cases");
    // And through the command line, with its exit code.
    let j = GOOD.replace(
        r#""film": { "width": 8, "height": 6 }"#,
        r#""film": [8, 6]"#,
    );
    assert_ne!(j, GOOD);
    expect_scene_error(
        "film_array",
        &j,
        &["bad.json", "sensor.film", "expected an object"],
    );
}

#[derive(Clone)]
enum PathStep {
    Key(String),
    Index(usize),
}
