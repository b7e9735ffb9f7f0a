//! What a command may write, and the flags that would waste or lose a render: every refusal is
//! exit code 2 and one line naming the flag or file, before any rendering; no output ever
//! replaces an input, a device, a FIFO or another output.

mod common;
use common::*;
use neumann::film::Image;
use std::path::Path;
use std::time::{Duration, Instant};

const SCENE: &str = r#"{
  "sensor": { "type": "perspective", "fov": 40,
    "to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],
    "film": { "width": 16, "height": 12, "rfilter": { "type": "box" } },
    "sampler": { "type": "independent", "sample_count": 4, "seed": 9 } },
  "shapes": [ { "type": "sphere", "radius": 1, "bsdf": { "type": "diffuse" } } ],
  "emitters": [ { "type": "constant", "radiance": 1 } ]
}"#;

/// A refusal: exit 2, one line, containing every one of `expect`.
fn refused(r: &Run, expect: &[&str]) {
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    let msg = r.stderr.trim_end();
    assert_eq!(msg.lines().count(), 1, "not one line: {msg}");
    for e in expect {
        assert!(msg.contains(e), "`{e}` not in: {msg}");
    }
}

fn setup(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    dir
}

#[cfg(unix)]
#[test]
fn special_files_are_never_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = setup("special");
    for (out, what) in [("/dev/null", "character device"), (".", "directory")] {
        let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", out]);
        refused(&r, &["-o", out, what]);
    }
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // A FIFO is refused at once (opening it would block) and stays a FIFO.
    let fifo = dir.join("f.exr");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let r = neumann_at(&dir, &["render", "s.json", "-q", "--preview", "f.exr"]);
    refused(&r, &["--preview", "f.exr", "FIFO"]);
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    // A link to a device is refused; a link to a file is written through and stays a link.
    std::os::unix::fs::symlink("/dev/null", dir.join("null.exr")).unwrap();
    let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", "null.exr"]);
    refused(&r, &["null.exr", "character device"]);
    std::fs::write(dir.join("real.exr"), b"old").unwrap();
    std::os::unix::fs::symlink("real.exr", dir.join("link.exr")).unwrap();
    let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", "link.exr"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let link = std::fs::symlink_metadata(dir.join("link.exr")).unwrap();
    assert!(link.file_type().is_symlink());
    assert!(Image::read_exr(dir.join("real.exr")).is_ok());
}

#[test]
fn an_output_never_replaces_an_input_or_another_output() {
    let dir = setup("inputs");
    let scene_before = std::fs::read(dir.join("s.json")).unwrap();
    for out in ["s.json", "./s.json", "../inputs/s.json"] {
        let sub = dir.join("sub");
        std::fs::create_dir_all(&sub).unwrap();
        let (cwd, scene) = if out.starts_with("..") {
            (sub.as_path(), "../s.json")
        } else {
            (dir.as_path(), "s.json")
        };
        let out = if out.starts_with("..") {
            "../s.json"
        } else {
            out
        };
        let r = neumann_at(cwd, &["render", scene, "-q", "-o", out]);
        refused(&r, &["-o", "the scene file"]);
    }
    #[cfg(unix)]
    {
        std::fs::hard_link(dir.join("s.json"), dir.join("hard.exr")).unwrap();
        let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", "hard.exr"]);
        refused(&r, &["hard.exr", "the scene file"]);
    }
    assert_eq!(std::fs::read(dir.join("s.json")).unwrap(), scene_before);
    let r = neumann_at(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "-o",
            "a.exr",
            "--preview",
            "./a.exr",
        ],
    );
    refused(&r, &["--preview", "same file as -o"]);
    assert!(!dir.join("a.exr").exists());

    // A mesh the scene reads.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(dir.join("tri.obj"), obj).unwrap();
    let with_mesh = SCENE.replace(
        r#"{ "type": "sphere", "radius": 1, "bsdf": { "type": "diffuse" } }"#,
        r#"{ "type": "obj", "filename": "tri.obj" }"#,
    );
    std::fs::write(dir.join("m.json"), with_mesh).unwrap();
    let r = neumann_at(&dir, &["render", "m.json", "-q", "--preview", "tri.obj"]);
    refused(&r, &["--preview", "a mesh file", "tri.obj"]);
    assert_eq!(std::fs::read_to_string(dir.join("tri.obj")).unwrap(), obj);

    // compare --png over one of the images it reads, animate -o over a frame.
    let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", "x.exr"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let r = neumann_at(&dir, &["compare", "x.exr", "x.exr", "--png", "x.exr"]);
    refused(&r, &["--png", "OURS"]);
    assert!(Image::read_exr(dir.join("x.exr")).is_ok());
}

#[test]
fn an_unwritable_place_is_refused_before_rendering() {
    let dir = setup("unwritable");
    for (out, expect) in [
        ("missing/a.exr", "does not exist"),
        ("/proc/neumann-test.exr", "cannot create a file in /proc"),
    ] {
        let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", out]);
        refused(&r, &["-o", expect]);
    }
    // A name as long as the file system allows renders: the temporary name is shortened.
    let long = format!("{}.exr", "n".repeat(251));
    let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", &long]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(Image::read_exr(dir.join(&long)).is_ok());
    // One byte more than the limit: refused before rendering.
    let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", &format!("x{long}")]);
    refused(&r, &["-o"]);
}

#[test]
fn a_scene_path_in_any_script_is_recorded_in_the_header() {
    let dir = scratch("unicode").join("сцена");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("場景.json"), SCENE).unwrap();
    let r = neumann_at(&dir, &["render", "場景.json", "-q"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let img = Image::read_exr(dir.join("場景.exr")).unwrap();
    assert_eq!(
        img.meta("neumann.sceneFile").and_then(|v| v.as_str()),
        Some("場景.json")
    );
}

#[test]
fn flags_that_would_waste_or_lose_a_render() {
    let dir = setup("flags");
    let t = Instant::now();
    let r = neumann_at(&dir, &["render", "s.json", "-q", "--threads", "100000"]);
    refused(&r, &["--threads", "100000"]);
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t.elapsed()
    );
    let r = neumann_at(&dir, &["render", "s.json", "-q", "--time-budget", "1e300"]);
    refused(&r, &["--time-budget"]);
    let r = neumann_at(
        &dir,
        &["render", "s.json", "-q", "--variance", "--spp", "1"],
    );
    refused(&r, &["--variance", "--spp"]);
    std::fs::write(
        dir.join("one.json"),
        SCENE.replace(r#""sample_count": 4"#, r#""sample_count": 1"#),
    )
    .unwrap();
    let r = neumann_at(&dir, &["render", "one.json", "-q", "--variance"]);
    refused(&r, &["--variance", "one.json"]);
    assert!(!dir.join("s.exr").exists() && !dir.join("one.exr").exists());
}

#[test]
fn a_film_larger_than_memory_is_refused_before_allocating() {
    let dir = scratch("memory");
    let big = SCENE.replace(
        r#""width": 16, "height": 12"#,
        r#""width": 32768, "height": 32768"#,
    );
    std::fs::write(dir.join("big.json"), big).unwrap();
    let r = neumann_at(&dir, &["render", "big.json", "-q", "--spp", "1"]);
    // 32768² pixels hold about 100 GiB of film: refused on any machine with less.
    let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let avail_kb: u64 = (meminfo.lines())
        .find(|l| l.starts_with("MemAvailable:"))
        .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        .unwrap_or(0);
    if avail_kb > 0 && avail_kb < 100 << 20 {
        refused(&r, &["big.json", "32768×32768", "GiB", "available"]);
    }
}

#[test]
fn a_replayed_pixel_is_the_rendered_pixel() {
    let dir = setup("pixel");
    let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", "full.exr"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let r = neumann_at(
        &dir,
        &["render", "s.json", "-q", "--pixel", "7,5", "-o", "one.exr"],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let (full, one) = (
        Image::read_exr(dir.join("full.exr")).unwrap(),
        Image::read_exr(dir.join("one.exr")).unwrap(),
    );
    let (fr, or) = (full.rgb().unwrap(), one.rgb().unwrap());
    let i = 5 * 16 + 7;
    for c in 0..3 {
        assert_eq!(fr[c][i], or[c][i], "channel {c}");
        assert!(fr[c][i] > 0.0);
    }
    let lit = (0..16 * 12).filter(|&j| or[0][j] != 0.0).count();
    assert_eq!(lit, 1, "only the replayed pixel is rendered (box filter)");
    // Without -o nothing is written; a pixel outside the film or a sample beyond spp is refused.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args(["render", "s.json", "--pixel", "7,5", "--sample", "2"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("pixel (7, 5) sample 2:"), "{text}");
    assert!(!dir.join("s.exr").exists());
    let r = neumann_at(&dir, &["render", "s.json", "--pixel", "16,0"]);
    refused(&r, &["--pixel", "16,0"]);
    let r = neumann_at(
        &dir,
        &["render", "s.json", "--pixel", "1,1", "--sample", "4"],
    );
    refused(&r, &["--sample", "4"]);
}

/// A minimal repository for `validate --repo`: one scene, no reference.
fn validation_repo(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    std::fs::create_dir_all(dir.join("validation/references")).unwrap();
    std::fs::write(dir.join("scenes/a.json"), SCENE).unwrap();
    std::fs::write(dir.join("validation/report.md"), "the full report\n").unwrap();
    dir
}

#[test]
fn validate_never_reports_success_for_nothing() {
    let dir = validation_repo("validate");
    let repo = dir.to_str().unwrap();
    let report = || std::fs::read_to_string(Path::new(repo).join("validation/report.md")).unwrap();
    // No scene has a reference: nothing to validate is an error.
    let r = neumann_at(&dir, &["validate", "--repo", repo]);
    refused(&r, &["no scene to validate"]);
    // A misspelt scene, and a scene without a reference, named with --scene.
    let r = neumann_at(&dir, &["validate", "--repo", repo, "--scene", "cornel"]);
    refused(&r, &["--scene cornel", "no scene", "a"]);
    let r = neumann_at(&dir, &["validate", "--repo", repo, "--scene", "a"]);
    refused(&r, &["--scene a", "no Mitsuba reference"]);
    assert_eq!(report(), "the full report\n");
    // With a reference for `a` (its own render, so it agrees) and a second scene without one:
    // a partial run passes without touching the report, a full run fails on the missing one.
    let r = neumann_at(
        &dir,
        &[
            "render",
            "scenes/a.json",
            "-q",
            "--spp",
            "64",
            "--seed",
            "77",
            "--variance",
            "-o",
            "validation/references/a.exr",
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let img = Image::read_exr(dir.join("validation/references/a.exr")).unwrap();
    let var: Vec<(String, Vec<f32>)> = ["R", "G", "B"]
        .iter()
        .map(|c| {
            let v = img.channel(&format!("var.{c}")).unwrap().to_vec();
            (c.to_string(), v)
        })
        .collect();
    let mut v = Image::new(img.width, img.height);
    v.channels = var;
    v.write_exr(dir.join("validation/references/a.var.exr"))
        .unwrap();
    std::fs::write(dir.join("scenes/b.json"), SCENE).unwrap();
    let r = neumann_at(&dir, &["validate", "--repo", repo, "--scene", "a"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(report(), "the full report\n");
    let r = neumann_at(&dir, &["validate", "--repo", repo]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(r.stderr.contains("no Mitsuba reference: b"), "{}", r.stderr);
    assert!(report().contains("without a Mitsuba reference"));
}

/// An output whose extension names another format than the one written to it is refused:
/// `-o out.png` would have been an OpenEXR file named `.png`. Names without an extension, or
/// with one that names no format, are taken as given; the case of the extension does not matter.
#[test]
fn an_output_named_for_another_format_is_refused() {
    let dir = setup("formats");
    std::fs::write(dir.join("out.png"), b"previous").unwrap();
    for (args, expect) in [
        (
            &["-o", "out.png"][..],
            &["-o out.png", "OpenEXR", "name it .exr"][..],
        ),
        (&["-o", "out.JPG"], &["-o out.JPG", "OpenEXR", ".jpg"]),
        (
            &["-o", "a.exr", "--preview", "p.exr"],
            &["--preview p.exr", "PNG", "name it .png"],
        ),
        (
            &["-o", "a.tiff", "--crop", "0,8,0,6"],
            &["-o a.tiff", "film state", "name it .piece"],
        ),
        (
            &["-o", "a.piece"],
            &["-o a.piece", "OpenEXR", "name it .exr"],
        ),
    ] {
        let mut a = vec!["render", "s.json", "-q"];
        a.extend_from_slice(args);
        refused(&neumann_at(&dir, &a), expect);
    }
    assert_eq!(std::fs::read(dir.join("out.png")).unwrap(), b"previous");
    for (args, out) in [
        (&["-o", "plain"][..], "plain"),
        (&["-o", "upper.EXR", "--preview", "p.APNG"], "upper.EXR"),
        (&["-o", "v.2", "--crop", "0,8,0,6"], "v.2"),
    ] {
        let mut a = vec!["render", "s.json", "-q"];
        a.extend_from_slice(args);
        let r = neumann_at(&dir, &a);
        assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
        assert!(dir.join(out).is_file(), "{out}");
    }
    // The other commands' outputs alike.
    let r = neumann_at(&dir, &["merge", "v.2", "-o", "m.png"]);
    refused(&r, &["-o m.png", "OpenEXR"]);
    let r = neumann_at(&dir, &["merge", "v.2", "--state", "m.exr"]);
    refused(&r, &["--state m.exr", "film state"]);
    let r = neumann_at(&dir, &["compare", "plain", "plain", "--png", "z.exr"]);
    refused(&r, &["--png z.exr", "PNG"]);
}
