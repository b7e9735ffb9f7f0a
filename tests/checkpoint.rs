//! Long renders lose nothing: checkpoints, resumption, and what a stopped or killed render
//! leaves, tested on child processes.
#![cfg(unix)]

mod common;
use common::*;
use neumann::film::Image;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// 512×512 pixels: passes of 16 spp (render::fixed_pass_spp), each a fraction of a second.
const SCENE: &str = r#"{
  "sensor": { "type": "perspective", "fov": 40,
    "to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],
    "film": { "width": 512, "height": 512, "rfilter": { "type": "box" } },
    "sampler": { "type": "independent", "sample_count": 64, "seed": 5 } },
  "integrator": { "type": "path", "max_depth": 2 },
  "shapes": [ { "type": "sphere", "radius": 1, "bsdf": { "type": "diffuse" } } ],
  "emitters": [ { "type": "constant", "radiance": 1 } ]
}"#;

/// The tests of this file run one at a time: each times its signals against a render that
/// should have the machine to itself.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn spawn(dir: &Path, args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig}");
}

/// Waits until `path` exists (the first checkpoint), at most a minute.
fn wait_for(path: &Path) {
    let t = Instant::now();
    while !path.exists() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn finish(child: Child) -> (Option<i32>, String) {
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn spp_of(path: &Path) -> f64 {
    let img = Image::read_exr(path).unwrap();
    img.meta("neumann.spp").and_then(|v| v.as_f64()).unwrap()
}

#[test]
fn killed_and_resumed_is_the_straight_render() {
    let _serial = serial();
    let dir = scratch("ckpt-resume");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    let r = neumann_at(&dir, &["render", "s.json", "-q", "-o", "straight.exr"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    // Killed (SIGKILL: no chance to clean up) after its first checkpoint...
    let child = spawn(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "-o",
            "a.exr",
            "--checkpoint",
            "0.001",
        ],
    );
    wait_for(&dir.join("a.ckpt"));
    signal(&child, "-KILL");
    let _ = finish(child);
    assert!(
        !dir.join("a.exr").exists(),
        "no partial file under the final name"
    );
    // ... and resumed to the requested spp: the same samples in the same passes.
    let r = neumann_at(
        &dir,
        &[
            "render", "s.json", "-q", "--resume", "a.ckpt", "-o", "a.exr",
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        !dir.join("a.ckpt").exists(),
        "removed once the EXR is written"
    );
    let (a, b) = (
        Image::read_exr(dir.join("a.exr")).unwrap(),
        Image::read_exr(dir.join("straight.exr")).unwrap(),
    );
    assert_eq!(spp_of(&dir.join("a.exr")), 64.0);
    assert_eq!(
        a.rgb().unwrap(),
        b.rgb().unwrap(),
        "bit-identical to the straight render"
    );
}

#[test]
fn a_checkpoint_of_something_else_is_refused() {
    let _serial = serial();
    let dir = scratch("ckpt-refuse");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    let child = spawn(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "-o",
            "a.exr",
            "--checkpoint",
            "0.001",
            "--spp",
            "100000",
        ],
    );
    wait_for(&dir.join("a.ckpt"));
    signal(&child, "-INT");
    let (code, stderr) = finish(child);
    assert_eq!(code, Some(130), "{stderr}");
    let ckpt = std::fs::read(dir.join("a.ckpt")).unwrap();
    // Another scene (here: the same one at another resolution).
    std::fs::write(
        dir.join("t.json"),
        SCENE.replace(r#""width": 512"#, r#""width": 256"#),
    )
    .unwrap();
    let r = neumann_at(
        &dir,
        &["render", "t.json", "--resume", "a.ckpt", "-o", "t.exr"],
    );
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("another scene"), "{}", r.stderr);
    // Another seed than the checkpoint's.
    let r = neumann_at(
        &dir,
        &[
            "render", "s.json", "--resume", "a.ckpt", "-o", "b.exr", "--seed", "6",
        ],
    );
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("seed 5"), "{}", r.stderr);
    // Another version (the header edited), a damaged payload, a truncated file, not a checkpoint.
    let version = format!("\"version\":\"{}\"", neumann::film::VERSION);
    let pos = (ckpt.windows(version.len()))
        .position(|w| w == version.as_bytes())
        .expect("the version in the header");
    let mut other = ckpt.clone();
    other[pos + 11] = b'9';
    let mut flipped = ckpt.clone();
    *flipped.last_mut().unwrap() ^= 1;
    for (name, bytes, expect) in [
        ("v.ckpt", other, "written by neumann 9"),
        ("d.ckpt", flipped, "checksum"),
        ("t.ckpt", ckpt[..ckpt.len() - 100].to_vec(), "truncated"),
        ("n.ckpt", b"{}".to_vec(), "not a neumann film state"),
    ] {
        std::fs::write(dir.join(name), bytes).unwrap();
        let r = neumann_at(&dir, &["render", "s.json", "--resume", name, "-o", "c.exr"]);
        assert_eq!(r.code, Some(2), "{name}: {}", r.stderr);
        assert_eq!(r.stderr.trim_end().lines().count(), 1, "{}", r.stderr);
        assert!(r.stderr.contains(expect), "{name}: {}", r.stderr);
    }
    assert!(!dir.join("c.exr").exists());
}

#[test]
fn an_interrupted_render_writes_what_it_has() {
    let _serial = serial();
    let dir = scratch("ckpt-interrupt");
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    // A plain render (no checkpoints): SIGINT writes the complete passes under the output name.
    let child = spawn(
        &dir,
        &["render", "s.json", "-q", "-o", "a.exr", "--spp", "100000"],
    );
    std::thread::sleep(Duration::from_secs(3));
    signal(&child, "-INT");
    let (code, stderr) = finish(child);
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let spp = spp_of(&dir.join("a.exr"));
    assert!(spp >= 16.0 && spp < 100000.0 && spp % 16.0 == 0.0, "{spp}");
    // SIGTERM too, and with checkpoints it leaves both the image and the checkpoint.
    let child = spawn(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "-o",
            "b.exr",
            "--spp",
            "100000",
            "--checkpoint",
            "100",
        ],
    );
    std::thread::sleep(Duration::from_secs(3));
    signal(&child, "-TERM");
    let (code, stderr) = finish(child);
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("--resume b.ckpt"), "{stderr}");
    let spp = spp_of(&dir.join("b.exr"));
    assert!(spp >= 16.0, "{spp}");
    // The resumed render continues from there, and its first pass adds to the checkpoint's.
    let r = neumann_at(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "--resume",
            "b.ckpt",
            "-o",
            "b.exr",
            "--spp",
            &format!("{}", spp as u32 + 16),
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(spp_of(&dir.join("b.exr")), spp + 16.0);
    // SIGKILL never leaves a partial file under the final name, and an earlier file stays.
    std::fs::write(dir.join("c.exr"), b"earlier").unwrap();
    let child = spawn(
        &dir,
        &["render", "s.json", "-q", "-o", "c.exr", "--spp", "100000"],
    );
    std::thread::sleep(Duration::from_secs(1));
    signal(&child, "-KILL");
    let _ = finish(child);
    assert_eq!(std::fs::read(dir.join("c.exr")).unwrap(), b"earlier");
}

#[test]
fn a_resumed_render_agrees_with_mitsuba() {
    let _serial = serial();
    // cornell_box at 256 spp is four passes of 64 (256² pixels): killed after a checkpoint,
    // resumed, and judged by the block test against the committed Mitsuba reference.
    let repo = repo();
    let dir = scratch("ckpt-mitsuba");
    let scene = repo.join("scenes/cornell_box.json");
    let scene = scene.to_str().unwrap();
    let args = [
        "render",
        scene,
        "-q",
        "-o",
        "c.exr",
        "--spp",
        "256",
        "--sampler",
        "independent",
        "--seed",
        "4242",
        "--variance",
    ];
    let mut with_ckpt = args.to_vec();
    with_ckpt.extend(["--checkpoint", "0.001"]);
    let child = spawn(&dir, &with_ckpt);
    wait_for(&dir.join("c.ckpt"));
    signal(&child, "-KILL");
    let _ = finish(child);
    let mut resumed = args.to_vec();
    resumed.extend(["--resume", "c.ckpt"]);
    let r = neumann_at(&dir, &resumed);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let refs = repo.join("validation/references");
    let report = neumann::compare::compare_files(
        &dir.join("c.exr"),
        None,
        &refs.join("cornell_box.exr"),
        Some(&refs.join("cornell_box.var.exr")),
        &neumann::compare::CompareOptions::default(),
    )
    .unwrap();
    assert!(report.pass, "{report}");
}
