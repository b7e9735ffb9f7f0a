//! Frame sequences: `render --frames A..B` with frame patterns, each frame's shutter, seed and
//! header, resuming a stopped sequence, refusing what neumann did not write, and the animated
//! preview (`neumann animate`).

mod common;
use common::*;
use neumann::film::{Image, MetaValue, frame_keys};
use neumann::render::frame_seed;
use std::path::Path;
use std::process::Command;

/// A static scene with an animation block: frames differ only by their seeds (noise).
const SCENE: &str = r#"{
  "sensor": { "type": "perspective", "fov": 40,
    "to_world": [{ "look_at": { "origin": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],
    "film": { "width": 12, "height": 8 }, "sampler": { "sample_count": 2, "seed": 9 } },
  "shapes": [ { "type": "sphere", "radius": 1, "bsdf": { "type": "diffuse" } },
              { "type": "rectangle", "to_world": [{ "translate": [0, 3, 0] }, { "rotate": { "axis": [1, 0, 0], "angle": 90 } }],
                "emitter": { "type": "area", "radiance": 4 } } ],
  "emitters": [ { "type": "constant", "radiance": 0.5 } ],
  "animation": { "fps": 10, "frames": 4, "start": 1 }
}"#;

use common::neumann_at as neumann;

fn ok(dir: &Path, args: &[&str]) -> String {
    let r = neumann(dir, args);
    assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
    r.stderr
}

/// A scratch directory holding `s.json` (SCENE) and an empty `out/`.
fn setup(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    std::fs::create_dir(dir.join("out")).unwrap();
    dir
}

fn meta_f64(img: &Image, key: &str) -> f64 {
    img.meta(key)
        .and_then(|v| v.as_f64())
        .unwrap_or_else(|| panic!("no {key}"))
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const RENDER: [&str; 7] = [
    "render",
    "s.json",
    "--frames",
    "1..4",
    "-o",
    "out/frame_%04d.exr",
    "--preview=out/frame_%04d.png",
];

#[test]
fn frames_carry_their_shutter_seed_and_number() {
    let dir = setup("frames");
    let log = ok(&dir, &RENDER);
    assert_eq!(
        files(&dir.join("out")),
        [
            "frame_0001.exr",
            "frame_0001.png",
            "frame_0002.exr",
            "frame_0002.png",
            "frame_0003.exr",
            "frame_0003.png"
        ]
    );
    // Without a terminal: one line per frame with the sequence's progress and ETA.
    for (i, f) in [(1, 1), (2, 2), (3, 3)] {
        let want = format!("frame {i}/3 (#{f}): 2 spp");
        assert!(log.contains(&want), "{want:?} not in {log}");
    }
    assert!(
        log.contains("sequence 33 %, ETA") && log.contains("sequence 100 %"),
        "{log}"
    );
    let mut pixels = Vec::new();
    for f in 1..4u32 {
        let img = Image::read_exr(dir.join(format!("out/frame_{f:04}.exr"))).unwrap();
        assert_eq!((img.width, img.height), (12, 8));
        assert_eq!(meta_f64(&img, frame_keys::FRAME), f as f64);
        assert_eq!(meta_f64(&img, frame_keys::FPS), 10.0);
        // start 1, 10 fps, 180°: frame f's shutter is [1 + f/10, 1 + f/10 + 1/20].
        let open = meta_f64(&img, frame_keys::SHUTTER_OPEN);
        let close = meta_f64(&img, frame_keys::SHUTTER_CLOSE);
        assert_eq!(open, (1.0 + f as f64 / 10.0) as f32 as f64, "frame {f}");
        assert_eq!(
            close,
            (1.0 + f as f64 / 10.0 + 0.05) as f32 as f64,
            "frame {f}"
        );
        // The base seed is recorded as before; the frame's own seed beside it.
        assert_eq!(img.meta("neumann.seed"), Some(&MetaValue::Text("9".into())));
        assert_eq!(
            img.meta(frame_keys::FRAME_SEED),
            Some(&MetaValue::Text(frame_seed(9, f).to_string()))
        );
        pixels.push(img.channel("R").unwrap().to_vec());
    }
    // The scene does not move, so only the seeds make the frames differ — and they do.
    assert_ne!(pixels[0], pixels[1]);
    assert_ne!(pixels[1], pixels[2]);
    assert_ne!(frame_seed(9, 1), frame_seed(9, 2));
}

#[test]
fn a_rerun_skips_complete_frames_and_renders_a_deleted_one() {
    let dir = setup("resume");
    ok(&dir, &RENDER);
    let out = dir.join("out");
    let read = |f: u32| std::fs::read(out.join(format!("frame_{f:04}.exr"))).unwrap();
    let before: Vec<Vec<u8>> = (1..4).map(read).collect();
    let mtime = |f: &str| std::fs::metadata(out.join(f)).unwrap().modified().unwrap();
    let (t1, t3) = (mtime("frame_0001.exr"), mtime("frame_0003.exr"));
    // As if the sequence had been stopped during frame 2 (and a preview lost).
    std::fs::remove_file(out.join("frame_0002.exr")).unwrap();
    std::fs::remove_file(out.join("frame_0003.png")).unwrap();
    let log = ok(&dir, &RENDER);
    assert!(
        log.contains("frame 1: out/frame_0001.exr is complete, skipped")
            && log.contains("frame 3: out/frame_0003.exr is complete, skipped"),
        "{log}"
    );
    assert!(
        log.contains("wrote its missing preview out/frame_0003.png"),
        "{log}"
    );
    assert!(log.contains("frame 1/1 (#2)"), "{log}");
    assert!(log.contains("1 rendered, 2 skipped"), "{log}");
    assert_eq!((mtime("frame_0001.exr"), mtime("frame_0003.exr")), (t1, t3));
    // The re-rendered frame is the one the first run made (its own seed: deterministic).
    std::fs::write(dir.join("old.exr"), &before[1]).unwrap();
    let old = Image::read_exr(dir.join("old.exr")).unwrap();
    let new = Image::read_exr(out.join("frame_0002.exr")).unwrap();
    assert_eq!(new.channel("R"), old.channel("R"));
    assert_eq!(read(1), before[0]);
    // The preview made from the EXR is the preview the render writes.
    let rendered = std::fs::read(out.join("frame_0001.png")).unwrap();
    std::fs::remove_file(out.join("frame_0001.png")).unwrap();
    ok(&dir, &RENDER);
    assert_eq!(std::fs::read(out.join("frame_0001.png")).unwrap(), rendered);
    // Nothing left to do, and no temporary file anywhere.
    let log = ok(&dir, &RENDER);
    assert!(log.contains("all 3 complete, nothing to render"), "{log}");
    assert!(
        files(&out).iter().all(|f| !f.ends_with(".tmp")),
        "{:?}",
        files(&out)
    );
}

#[test]
fn what_neumann_did_not_write_for_the_frame_is_refused_before_rendering() {
    let dir = setup("foreign");
    ok(
        &dir,
        &["render", "s.json", "--frames", "0", "-o", "out/f0.exr"],
    );
    // (what, how the file under frame 2's name is made, what the error says)
    type Case<'a> = (&'a str, &'a dyn Fn(&Path), &'a str);
    let cases: [Case; 5] = [
        (
            "junk",
            &|p| std::fs::write(p, b"half a file").unwrap(),
            "exists but is not a readable EXR",
        ),
        (
            "another frame",
            &|p| {
                std::fs::copy(dir.join("out/f0.exr"), p)
                    .map(|_| ())
                    .unwrap()
            },
            "exists but holds frame 0, not 2",
        ),
        (
            "no frame attribute",
            &|p| {
                let mut img = Image::new(12, 8);
                img.push_channel("R", vec![0.0; 96]);
                img.write_exr(p).unwrap();
            },
            "no neumann.frame attribute",
        ),
        (
            "another size",
            &|p| {
                let mut img = Image::read_exr(dir.join("out/f0.exr")).unwrap();
                img = img.downscaled(6, 4);
                img.set_meta(frame_keys::FRAME, MetaValue::I32(2));
                img.write_exr(p).unwrap();
            },
            "exists but is 6×4, not the film's 12×8",
        ),
        (
            "another seed",
            &|p| {
                let mut img = Image::read_exr(dir.join("out/f0.exr")).unwrap();
                img.set_meta(frame_keys::FRAME, MetaValue::I32(2));
                img.write_exr(p).unwrap();
            },
            "frame 2 was rendered with another seed",
        ),
    ];
    for (what, make, expect) in cases {
        let target = dir.join("out/s_0002.exr");
        make(&target);
        let before = std::fs::read(&target).unwrap();
        let r = neumann(
            &dir,
            &[
                "render",
                "s.json",
                "--frames",
                "0..4",
                "-o",
                "out/s_%04d.exr",
            ],
        );
        assert_eq!(r.code, Some(2), "{what}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{what}: {}", r.stderr);
        assert!(
            r.stderr.contains("out/s_0002.exr") && r.stderr.contains(expect),
            "{what}: {}",
            r.stderr
        );
        assert!(
            r.stderr.contains("remove it to render frame 2"),
            "{}",
            r.stderr
        );
        assert_eq!(
            std::fs::read(&target).unwrap(),
            before,
            "{what}: overwritten"
        );
        // Refused before rendering: no other frame was written.
        assert_eq!(files(&dir.join("out")), ["f0.exr", "s_0002.exr"], "{what}");
    }
    // The frame itself, but asked for with other channels: not silently mixed into the sequence.
    let r = neumann(
        &dir,
        &[
            "render",
            "s.json",
            "--frames",
            "0",
            "-o",
            "out/f0.exr",
            "--channels",
            "xyz",
        ],
    );
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains(
            "out/f0.exr: exists with the channels B, G, R, but this render writes X, Y, Z"
        ),
        "{}",
        r.stderr
    );
}

#[test]
fn without_frames_an_animated_scene_renders_frame_0() {
    let dir = setup("frame0");
    ok(&dir, &["render", "s.json", "-q"]);
    ok(
        &dir,
        &[
            "render", "s.json", "-q", "--frames", "0..1", "-o", "f_%d.exr",
        ],
    );
    let a = Image::read_exr(dir.join("s.exr")).unwrap();
    let b = Image::read_exr(dir.join("f_0.exr")).unwrap();
    assert_eq!(meta_f64(&a, frame_keys::FRAME), 0.0);
    assert_eq!(meta_f64(&a, frame_keys::SHUTTER_OPEN), 1.0);
    assert_eq!(a.channel("R"), b.channel("R"));
    // A pattern without --frames is frame 0's name, replaced as render always replaces.
    ok(&dir, &["render", "s.json", "-q", "-o", "g_%03d.exr"]);
    ok(&dir, &["render", "s.json", "-q", "-o", "g_%03d.exr"]);
    assert!(dir.join("g_000.exr").is_file());
    // The default name of a sequence numbers the scene's name.
    ok(&dir, &["render", "s.json", "-q", "--frames", "2..4"]);
    assert!(dir.join("s_0002.exr").is_file() && dir.join("s_0003.exr").is_file());
}

#[test]
fn the_time_budget_applies_per_frame() {
    let dir = setup("budget");
    ok(
        &dir,
        &[
            "render",
            "s.json",
            "-q",
            "--frames",
            "0..2",
            "--time-budget",
            "0.2",
            "-o",
            "out/b%d.exr",
        ],
    );
    for f in 0..2 {
        let img = Image::read_exr(dir.join(format!("out/b{f}.exr"))).unwrap();
        assert!(meta_f64(&img, "neumann.renderTime") >= 0.2, "frame {f}");
        assert!(meta_f64(&img, "neumann.spp") > 2.0, "frame {f}");
    }
}

#[test]
fn the_sensor_shutter_is_replaced_with_a_warning() {
    let dir = scratch("shutter-warning");
    let json = SCENE.replace(
        r#""film": { "width": 12"#,
        r#""shutter_open": 0.5, "shutter_close": 0.75, "film": { "width": 12"#,
    );
    std::fs::write(dir.join("s.json"), json).unwrap();
    let log = ok(
        &dir,
        &["render", "s.json", "-q", "--frames", "3", "-o", "x.exr"],
    );
    assert_eq!(log.lines().count(), 1, "{log}");
    assert!(
        log.contains("warning: s.json: sensor.shutter_open/shutter_close (0.5, 0.75) are replaced"),
        "{log}"
    );
    let img = Image::read_exr(dir.join("x.exr")).unwrap();
    assert_eq!(meta_f64(&img, frame_keys::SHUTTER_OPEN), 1.3f32 as f64);
}

#[test]
fn the_canonical_form_carries_the_animation_with_its_defaults() {
    let dir = scratch("canonical-animation");
    let json = SCENE.replace(r#", "start": 1"#, "");
    std::fs::write(dir.join("s.json"), json).unwrap();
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
    assert_eq!(
        c["animation"],
        serde_json::json!({ "fps": 10.0, "frames": 4, "shutter_angle": 180.0, "start": 0.0 })
    );
    // Still a scene: it renders frame 0 as the original does.
    std::fs::write(dir.join("c.json"), &out.stdout).unwrap();
    ok(&dir, &["render", "s.json", "-q"]);
    ok(&dir, &["render", "c.json", "-q"]);
    let a = Image::read_exr(dir.join("s.exr")).unwrap();
    let b = Image::read_exr(dir.join("c.exr")).unwrap();
    assert_eq!(a.channel("R"), b.channel("R"));
}

#[test]
fn animate_writes_the_previews_as_an_apng() {
    let dir = setup("animate");
    ok(&dir, &RENDER);
    ok(
        &dir,
        &[
            "animate",
            "out/frame_%04d.exr",
            "--frames",
            "1..4",
            "-o",
            "a.png",
        ],
    );
    let decode = |p: &Path| {
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
        let mut reader = dec.read_info().unwrap();
        let mut frames = Vec::new();
        let n = reader.info().animation_control.map_or(1, |a| a.num_frames);
        let mut delay = None;
        for _ in 0..n {
            let mut buf = vec![0; reader.output_buffer_size().unwrap()];
            let info = reader.next_frame(&mut buf).unwrap();
            delay = reader
                .info()
                .frame_control
                .map(|fc| (fc.delay_num, fc.delay_den));
            frames.push((info.width, info.height, buf));
        }
        (frames, delay)
    };
    let (frames, delay) = decode(&dir.join("a.png"));
    assert_eq!(frames.len(), 3);
    assert_eq!(
        delay,
        Some((1, 10)),
        "the scene's 10 fps, from the frames' header"
    );
    // Tone-mapped exactly as the --preview PNGs.
    for (i, f) in (1..4).enumerate() {
        let (still, _) = decode(&dir.join(format!("out/frame_{f:04}.png")));
        assert_eq!(frames[i], still[0], "frame {f}");
    }
    // Shrunk (area average, aspect kept) and at another rate.
    ok(
        &dir,
        &[
            "animate",
            "out/frame_%04d.exr",
            "--frames",
            "1..3",
            "-o",
            "b.png",
            "--width",
            "6",
            "--fps",
            "5",
        ],
    );
    let (small, delay) = decode(&dir.join("b.png"));
    assert_eq!(
        (small.len(), small[0].0, small[0].1, delay),
        (2, 6, 4, Some((1, 5)))
    );

    // Missing frames and mismatched sizes are refused, writing nothing.
    for (args, expect) in [
        (
            &["--frames", "0..3"][..],
            "out/frame_0000.exr: frame 0 is missing",
        ),
        (
            &["--frames", "1..4", "--width", "13"],
            "--width: 13 is wider than the frames",
        ),
        (
            &["--frames", "1..4", "--fps", "0"],
            "--fps: the frame rate must be > 0",
        ),
    ] {
        let mut a = vec!["animate", "out/frame_%04d.exr", "-o", "c.png"];
        a.extend_from_slice(args);
        let r = neumann(&dir, &a);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
        assert!(r.stderr.contains(expect), "{args:?}: {}", r.stderr);
    }
    let mut img = Image::read_exr(dir.join("out/frame_0002.exr")).unwrap();
    img = img.downscaled(6, 4);
    img.write_exr(dir.join("out/frame_0002.exr")).unwrap();
    let r = neumann(
        &dir,
        &[
            "animate",
            "out/frame_%04d.exr",
            "--frames",
            "1..4",
            "-o",
            "c.png",
        ],
    );
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr
            .contains("out/frame_0002.exr: frame 2 is 6×4, but frame 1 is 12×8"),
        "{}",
        r.stderr
    );
    assert!(!dir.join("c.png").exists());
    let r = neumann(
        &dir,
        &[
            "animate",
            "out/frame.exr",
            "--frames",
            "1..4",
            "-o",
            "c.png",
        ],
    );
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr
            .contains("PATTERN: `out/frame.exr` has no frame number"),
        "{}",
        r.stderr
    );
}
