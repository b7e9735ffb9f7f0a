//! The command line: outputs, header attributes, channels, progressive rendering.

mod common;
use common::*;
use neumann::film::{ExrCompression, Image};
use std::process::Command;

const SCENE: &str = r#"{
  "sensor": { "type": "perspective", "fov": 40,
    "to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],
    "film": { "width": 16, "height": 12 }, "sampler": { "sample_count": 3, "seed": 9 } },
  "shapes": [ { "type": "sphere", "radius": 1, "bsdf": { "type": "diffuse", "reflectance": { "type": "rgb", "value": [0.8, 0.3, 0.1] } } } ],
  "emitters": [ { "type": "constant", "radiance": 1 } ]
}"#;

fn run(dir: &std::path::Path, args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn exr_records_the_render() {
    let dir = scratch("meta");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    run(&dir, &["render", "s.json", "-q"]);
    let img = Image::read_exr(dir.join("s.exr")).unwrap();
    assert_eq!(img.meta("neumann.spp").and_then(|v| v.as_f64()), Some(3.0));
    assert_eq!(img.meta("neumann.seed").and_then(|v| v.as_str()), Some("9"));
    assert!(
        img.meta("neumann.renderTime")
            .and_then(|v| v.as_f64())
            .is_some_and(|t| t > 0.0)
    );
    assert_eq!(
        img.meta("neumann.sceneFile").and_then(|v| v.as_str()),
        Some("s.json")
    );
    assert!(img.meta("neumann.version").is_some());
    assert!(img.rgb().is_some());
}

#[test]
fn exr_compression_is_chosen_and_lossless() {
    let dir = scratch("compression");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    run(&dir, &["render", "s.json", "-q", "-o", "none.exr"]);
    let plain = Image::read_exr(dir.join("none.exr")).unwrap();
    assert_eq!(plain.compression, ExrCompression::None);
    for (flag, want) in [("zip", ExrCompression::Zip), ("piz", ExrCompression::Piz)] {
        let out = format!("{flag}.exr");
        let args = [
            "render",
            "s.json",
            "-q",
            "-o",
            &out,
            "--exr-compression",
            flag,
        ];
        run(&dir, &args);
        let img = Image::read_exr(dir.join(&out)).unwrap();
        assert_eq!(img.compression, want);
        assert_eq!(img.channels, plain.channels, "{flag}");
    }
}

#[test]
fn xyz_spectral_and_variance_channels() {
    let dir = scratch("channels");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    run(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "-o",
            "x.exr",
            "--channels",
            "xyz",
            "--spectral-bands",
            "10",
            "--variance",
            "--spp",
            "4",
        ],
    );
    let img = Image::read_exr(dir.join("x.exr")).unwrap();
    for c in ["X", "Y", "Z", "var.X", "var.Y", "var.Z"] {
        assert!(
            img.channel(c).is_some(),
            "missing {c}: {:?}",
            img.channel_names()
        );
    }
    let bands = img.spectral();
    assert_eq!(bands.len(), 10);
    assert!(
        (bands[0].0 - 383.5).abs() < 1e-3,
        "first band centre {}",
        bands[0].0
    );
    // The environment (flat D65 × 1) seen directly in a corner pixel: Y ≈ 1.
    let y = img.channel("Y").unwrap()[0];
    assert!((y - 1.0).abs() < 0.05, "corner Y = {y}");
}

#[test]
fn stats_report_load_build_and_render_times() {
    // tools/scaling.py reads these two lines; keep their shape.
    let dir = scratch("stats");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args(["render", "s.json", "-q", "--stats", "--spp", "2"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let load = err
        .lines()
        .find(|l| l.starts_with("neumann: stats: scene load "))
        .unwrap_or_else(|| panic!("no load line in {err}"));
    assert!(
        load.contains(" s, BVH build ")
            && load.ends_with(" leaves)")
            && load.contains("(1 primitives,"),
        "{load}"
    );
    let counters = err
        .lines()
        .find(|l| l.starts_with("neumann: stats: paths 384 rays "))
        .unwrap_or_else(|| panic!("no counters line in {err}"));
    assert!(
        counters.contains(" shadow rays ") && counters.contains(", render "),
        "{counters}"
    );
}

#[test]
fn seed_and_spp_flags_override_the_scene() {
    let dir = scratch("flags");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    run(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "-o",
            "a.exr",
            "--seed",
            "1",
            "--spp",
            "2",
            "--threads",
            "1",
        ],
    );
    run(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "-o",
            "b.exr",
            "--seed",
            "1",
            "--spp",
            "2",
            "--threads",
            "2",
        ],
    );
    let a = Image::read_exr(dir.join("a.exr")).unwrap();
    let b = Image::read_exr(dir.join("b.exr")).unwrap();
    assert_eq!(a.channel("R"), b.channel("R"));
    assert_eq!(a.meta("neumann.spp").and_then(|v| v.as_f64()), Some(2.0));
}

#[test]
fn time_budget_renders_progressively() {
    let dir = scratch("time");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    run(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "-o",
            "t.exr",
            "--time-budget",
            "0.5",
            "--preview",
            "t.png",
        ],
    );
    let img = Image::read_exr(dir.join("t.exr")).unwrap();
    let spp = img.meta("neumann.spp").and_then(|v| v.as_f64()).unwrap();
    // A 16×12 image renders thousands of spp in half a second; the scene's 3 is not the limit.
    assert!(spp > 3.0, "spp reached: {spp}");
    let t = img
        .meta("neumann.renderTime")
        .and_then(|v| v.as_f64())
        .unwrap();
    assert!(t >= 0.5, "stopped early: {t} s");
    assert!(dir.join("t.png").is_file());
}

#[test]
fn compare_finds_both_variance_files() {
    // Two references (mean EXR + `.var.exr` beside it), e.g. from disjoint Mitsuba seeds: both
    // variances are found, so identical images pass with z = 0, and a 1 % brighter copy fails.
    let dir = std::env::temp_dir().join(format!("neumann-cli-cmp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let refs = repo().join("validation/references");
    for (from, to) in [
        ("seed_case1.exr", "a.exr"),
        ("seed_case1.var.exr", "a.var.exr"),
    ] {
        std::fs::copy(refs.join(from), dir.join(to)).unwrap();
    }
    let compare = |ours: &str| {
        Command::new(env!("CARGO_BIN_EXE_neumann"))
            .args(["compare", ours])
            .arg(refs.join("seed_case1.exr"))
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let out = compare("a.exr");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(!text.contains("no variance"), "{text}");
    let mut img = Image::read_exr(&dir.join("a.exr")).unwrap();
    img.channels
        .iter_mut()
        .for_each(|(_, d)| d.iter_mut().for_each(|v| *v *= 1.01));
    img.write_exr(&dir.join("b.exr")).unwrap();
    std::fs::copy(dir.join("a.var.exr"), dir.join("b.var.exr")).unwrap();
    let out = compare("b.exr");
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn scene_canonical_prints_the_full_description() {
    let dir = scratch("canonical");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args(["scene", "--canonical", "s.json"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The scene's values, the defaults it left out, and the sensor's look_at as a matrix.
    assert_eq!(c["sensor"]["sampler"]["seed"], 9);
    assert_eq!(c["sensor"]["fov_axis"], "x");
    assert_eq!(c["sensor"]["film"]["rfilter"]["type"], "box");
    assert_eq!(c["integrator"]["max_depth"], -1);
    let m = &c["sensor"]["to_world"][0]["matrix"];
    assert_eq!(m[2][3], 5.0, "{m}");
    assert_eq!(m[3], serde_json::json!([0.0, 0.0, 0.0, 1.0]));
    assert_eq!(c["shapes"][0]["flip_normals"], false);
    // It is a scene file itself.
    std::fs::write(dir.join("c.json"), &out.stdout).unwrap();
    run(&dir, &["render", "c.json", "-q"]);

    // Refused as a render refuses it: one line, exit 2 (here the render settings' own check).
    let bad = SCENE.replace(
        "\"height\": 12 }",
        "\"height\": 12, \"rfilter\": { \"type\": \"gaussian\", \"stddev\": -1 } }",
    );
    std::fs::write(dir.join("bad.json"), bad).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args(["scene", "--canonical", "bad.json"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(out.stdout.is_empty());
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.json: sensor.film.rfilter.stddev: must be > 0"),
        "{err}"
    );
}

#[test]
fn sampler_flag_overrides_the_scene_and_variance_warns_for_zsobol() {
    let dir = scratch("sampler");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    let render = |out: &str, extra: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_neumann"))
            .args(["render", "s.json", "-q", "-o", out])
            .args(extra)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let quiet = render("i.exr", &["--sampler", "independent", "--variance"]);
    assert!(quiet.is_empty(), "independent --variance: {quiet}");
    let warned = render("z.exr", &["--sampler", "zsobol", "--variance"]);
    let lines: Vec<&str> = warned.lines().collect();
    assert_eq!(lines.len(), 1, "one line: {warned}");
    assert!(
        lines[0].contains("warning") && lines[0].contains("zsobol"),
        "{warned}"
    );
    assert!(render("z2.exr", &["--sampler", "zsobol"]).is_empty());
    // The flag changes the image, and `zsobol` is the sampler of a scene that names none.
    let (i, z) = (
        Image::read_exr(dir.join("i.exr")).unwrap(),
        Image::read_exr(dir.join("z.exr")).unwrap(),
    );
    assert_ne!(i.channel("R"), z.channel("R"));
    render("d.exr", &[]);
    let d = Image::read_exr(dir.join("d.exr")).unwrap();
    assert_eq!(z.channel("R"), d.channel("R"));
    // paddedsobol: warned for --variance as well, and another image again.
    let warned = render("p.exr", &["--sampler", "paddedsobol", "--variance"]);
    assert!(
        warned.contains("warning") && warned.contains("paddedsobol"),
        "{warned}"
    );
    let p = Image::read_exr(dir.join("p.exr")).unwrap();
    assert!(p.channel("R") != z.channel("R") && p.channel("R") != i.channel("R"));
}

#[test]
fn command_line_errors_are_one_line_naming_the_help_to_read() {
    let dir = scratch("clap");
    let cases: &[(&[&str], &str)] = &[
        (
            &["render", "--bogus", "s.json"],
            "unexpected argument '--bogus'",
        ),
        (
            &["render", "s.json", "--spp", "abc"],
            "invalid value 'abc' for '--spp",
        ),
        (
            &["render", "s.json", "--channels", "foo"],
            "possible values: rgb, xyz",
        ),
        (
            &["render", "--threads"],
            "a value is required for '--threads",
        ),
        (&["merge"], "required arguments were not provided: <PIECES>"),
        (&["frob"], "unrecognized subcommand 'frob'"),
        (
            &["compare", "a.exr"],
            "required arguments were not provided",
        ),
    ];
    for (args, needle) in cases {
        let r = neumann_at(&dir, args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{args:?}: {}", r.stderr);
        assert!(
            r.stderr.starts_with("neumann: ") && r.stderr.contains(needle),
            "{args:?}: {}",
            r.stderr
        );
        let sub = match args[0] {
            "frob" => "`neumann --help`".to_string(),
            s => format!("`neumann {s} --help`"),
        };
        assert!(r.stderr.contains(&sub), "{args:?}: {}", r.stderr);
    }
    // Help and version still print as usual, with exit 0.
    for args in [&["--help"][..], &["--version"], &["merge", "--help"]] {
        let r = neumann_at(&dir, args);
        assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
    }
}
