//! Pieces of a farm render (`render --samples K/N`, `--crop`) and `neumann merge`, on the
//! binary: the merge of a render's sample ranges is the single render up to rounding, crop
//! windows assemble the full frame bit for bit, merge is idempotent and refines progressively,
//! and every piece of something else is refused with one line.
#![cfg(unix)]

mod common;
use common::*;
use neumann::film::Image;
use std::path::Path;

/// 64×48 with the Gaussian filter (windows overlap through its margin), an area light and
/// glass: every channel the film has, in few seconds.
const SCENE: &str = r#"{
  "sensor": { "type": "perspective", "fov": 40,
    "to_world": [{ "look_at": { "origin": [0, 1, 5], "target": [0, 0, 0], "up": [0, 1, 0] } }],
    "film": { "width": 64, "height": 48, "rfilter": { "type": "gaussian", "stddev": 0.75 } },
    "sampler": { "type": "independent", "sample_count": 16, "seed": 3 } },
  "integrator": { "type": "path", "max_depth": 5 },
  "shapes": [
    { "type": "sphere", "radius": 1, "bsdf": { "type": "dielectric" } },
    { "type": "rectangle", "to_world": [{ "scale": [4, 4, 1] }, { "rotate": { "axis": [1, 0, 0], "angle": -90 } },
      { "translate": [0, -1, 0] }], "bsdf": { "type": "diffuse", "reflectance": 0.6 } },
    { "type": "sphere", "radius": 0.3, "to_world": [{ "translate": [1.5, 2, 1] }],
      "emitter": { "type": "area", "radiance": 20 } } ],
  "emitters": [ { "type": "constant", "radiance": 0.2 } ]
}"#;

fn setup(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("s.json"), SCENE).unwrap();
    dir
}

/// `neumann` with the words of `cmd` (no quoting: the tests' names have no spaces).
fn runw(dir: &Path, cmd: &str) -> Run {
    neumann_at(dir, &cmd.split_whitespace().collect::<Vec<_>>())
}

/// [`ok`] with the words of `cmd`.
fn okw(dir: &Path, cmd: &str) -> Run {
    ok(dir, &cmd.split_whitespace().collect::<Vec<_>>())
}

fn ok(dir: &Path, args: &[&str]) -> Run {
    let r = neumann_at(dir, args);
    assert_eq!(r.code, Some(0), "neumann {args:?}: {}", r.stderr);
    r
}

/// Exit 2 with one line naming `needle`, and nothing written under `out`.
fn refused(dir: &Path, args: &[&str], needle: &str, out: &str) {
    let r = neumann_at(dir, args);
    assert_eq!(r.code, Some(2), "neumann {args:?}: {}", r.stderr);
    assert_eq!(r.stderr.lines().count(), 1, "{args:?}: {}", r.stderr);
    assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
    assert!(!dir.join(out).exists(), "{args:?} wrote {out}");
}

/// The largest relative difference over every channel and pixel (of the larger value, floored
/// at 1e-3 of the channel's mean magnitude, as `compare --max-pixel-rel-diff`).
fn max_rel_diff(a: &Path, b: &Path) -> f64 {
    let (a, b) = (Image::read_exr(a).unwrap(), Image::read_exr(b).unwrap());
    assert_eq!((a.width, a.height), (b.width, b.height));
    let (mut na, mut nb) = (a.channel_names(), b.channel_names());
    na.sort();
    nb.sort();
    assert_eq!(na, nb);
    let mut worst = 0.0f64;
    for n in na {
        let (x, y) = (a.channel(n).unwrap(), b.channel(n).unwrap());
        let mean = y.iter().map(|v| v.abs() as f64).sum::<f64>() / y.len() as f64;
        for (&p, &q) in x.iter().zip(y) {
            let (p, q) = (p as f64, q as f64);
            if p.is_nan() && q.is_nan() {
                continue;
            }
            let d = (p - q).abs() / p.abs().max(q.abs()).max(1e-3 * mean).max(1e-300);
            worst = worst.max(if d.is_nan() { f64::INFINITY } else { d });
        }
    }
    worst
}

/// The same image: pixels bit for bit and header attributes (EXR files of the same image can
/// differ in bytes: the exr crate writes attributes in hash-map order).
fn same_image(a: &Path, b: &Path) -> bool {
    let (a, b) = (Image::read_exr(a).unwrap(), Image::read_exr(b).unwrap());
    let bits = |i: &Image| -> Vec<(String, Vec<u32>)> {
        (i.channels.iter())
            .map(|(n, v)| (n.clone(), v.iter().map(|x| x.to_bits()).collect()))
            .collect()
    };
    (a.width, a.height, &a.metadata, bits(&a)) == (b.width, b.height, &b.metadata, bits(&b))
}

fn spp_of(exr: &Path) -> f64 {
    let img = Image::read_exr(exr).unwrap();
    img.meta("neumann.spp").and_then(|v| v.as_f64()).unwrap()
}

#[test]
fn sample_ranges_merge_into_the_single_render() {
    let dir = setup("ranges");
    let common = ["--spp", "16", "--spectral-bands", "4", "--variance", "-q"];
    for sampler in ["independent", "zsobol", "paddedsobol"] {
        let with = |extra: &[&str]| -> Vec<String> {
            let mut v: Vec<String> = ["render", "s.json", "--sampler", sampler]
                .iter()
                .chain(&common)
                .map(|s| s.to_string())
                .collect();
            v.extend(extra.iter().map(|s| s.to_string()));
            v
        };
        let run = |extra: &[&str]| {
            let v = with(extra);
            ok(&dir, &v.iter().map(String::as_str).collect::<Vec<_>>());
        };
        run(&["-o", "full.exr"]);
        for k in 1..=4 {
            // Different thread counts: a piece does not depend on them.
            let (samples, out, t) = (format!("{k}/4"), format!("p{k}.piece"), format!("{k}"));
            run(&["--samples", &samples, "-o", &out, "--threads", &t]);
        }
        okw(
            &dir,
            "merge p3.piece p1.piece p4.piece p2.piece -o merged.exr -q",
        );
        let d = max_rel_diff(&dir.join("merged.exr"), &dir.join("full.exr"));
        assert!(d <= 1e-5, "{sampler}: merged vs single render: {d:e}");
        assert_eq!(spp_of(&dir.join("merged.exr")), 16.0);
        // The command line's check agrees; and it fails where a range is missing (the test can
        // fail: three ranges are an unbiased 12-spp image, not this one).
        let r = runw(
            &dir,
            "compare merged.exr full.exr --max-pixel-rel-diff 1e-5",
        );
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        okw(&dir, "merge p1.piece p2.piece p3.piece -o three.exr -q");
        assert_eq!(spp_of(&dir.join("three.exr")), 12.0);
        assert!(max_rel_diff(&dir.join("three.exr"), &dir.join("full.exr")) > 1e-2);
        let r = runw(&dir, "compare three.exr full.exr --max-pixel-rel-diff 1e-5");
        assert_eq!(r.code, Some(1), "{}", r.stderr);
        // Whatever the order of the pieces on the command line, the same bits.
        okw(
            &dir,
            "merge p1.piece p2.piece p3.piece p4.piece -o again.exr -q",
        );
        assert!(
            same_image(&dir.join("again.exr"), &dir.join("merged.exr")),
            "{sampler}"
        );
    }
}

#[test]
fn crop_windows_assemble_the_full_render_bit_for_bit() {
    let dir = setup("crop");
    let r = |extra: &[&str]| {
        let mut v = vec!["render", "s.json", "--spp", "8", "-q"];
        v.extend(extra);
        ok(&dir, &v);
    };
    r(&["-o", "full.exr"]);
    r(&["--crop", "0,21,0,48", "-o", "a.piece"]);
    r(&["--crop", "21,64,0,17", "-o", "b.piece", "--threads", "1"]);
    r(&["--crop", "21,64,17,48", "-o", "c.piece"]);
    okw(&dir, "merge a.piece b.piece c.piece -o tiles.exr -q");
    assert_eq!(
        max_rel_diff(&dir.join("tiles.exr"), &dir.join("full.exr")),
        0.0,
        "windows are the full frame's sums, bit for bit"
    );
    // Windows and sample ranges combined: one window in two sample ranges.
    r(&[
        "--crop",
        "21,64,17,48",
        "--samples",
        "1/2",
        "-o",
        "c1.piece",
    ]);
    r(&[
        "--crop",
        "21,64,17,48",
        "--samples",
        "2/2",
        "-o",
        "c2.piece",
    ]);
    okw(
        &dir,
        "merge a.piece b.piece c1.piece c2.piece -o mixed.exr -q",
    );
    assert!(max_rel_diff(&dir.join("mixed.exr"), &dir.join("full.exr")) <= 1e-5);
    // A window missing: merged with a warning, its pixels black.
    let m = okw(&dir, "merge a.piece b.piece -o part.exr");
    assert!(m.stderr.contains("in no piece's window"), "{}", m.stderr);
}

#[test]
fn merge_is_idempotent_and_refines_progressively() {
    let dir = setup("refine");
    for k in 1..=4 {
        let (s, o) = (format!("{k}/4"), format!("p{k}.piece"));
        ok(&dir, &["render", "s.json", "--samples", &s, "-o", &o, "-q"]);
    }
    okw(
        &dir,
        "merge p1.piece p2.piece p3.piece p4.piece -o all.exr -q",
    );
    // Day 1: two ranges; day 2: the merged state with the other two.
    okw(&dir, "merge p1.piece p2.piece --state m12.piece -q");
    okw(
        &dir,
        "merge m12.piece p3.piece p4.piece -o refined.exr --state m.piece -q",
    );
    assert!(max_rel_diff(&dir.join("refined.exr"), &dir.join("all.exr")) <= 1e-5);
    // Merging what a state already holds changes nothing, bit for bit.
    okw(&dir, "merge m.piece -o m.exr --state m1.piece -q");
    let r = okw(&dir, "merge m.piece p2.piece m12.piece -o m_again.exr");
    assert!(r.stderr.contains("already merged"), "{}", r.stderr);
    let bytes = |n: &str| std::fs::read(dir.join(n)).unwrap();
    assert!(same_image(&dir.join("m.exr"), &dir.join("m_again.exr")));
    assert!(
        bytes("m1.piece") == bytes("m.piece"),
        "a state merged alone is itself"
    );
    // A requeued task writes the same piece (renders are deterministic at any thread count; only
    // its render time differs), which is merged once.
    okw(
        &dir,
        "render s.json --samples 1/4 -o p1_rerun.piece --threads 1 -q",
    );
    let header = |n: &str| neumann::film::Film::read_state_header(&dir.join(n)).unwrap();
    let (h1, h2) = (header("p1.piece"), header("p1_rerun.piece"));
    assert_eq!(h1.checksum, h2.checksum, "the same sums, bit for bit");
    assert_eq!(h1.info.ranges, h2.info.ranges);
    okw(
        &dir,
        "merge p1.piece p1_rerun.piece p2.piece p3.piece p4.piece -o rq.exr -q",
    );
    assert!(same_image(&dir.join("rq.exr"), &dir.join("all.exr")));
    // Two states sharing a piece: neither holds the other, so the shared samples would count
    // twice; refused.
    okw(&dir, "merge p2.piece p3.piece --state m23.piece -q");
    refused(
        &dir,
        &["merge", "m12.piece", "m23.piece", "-o", "x.exr"],
        "overlap: both hold samples 4..8",
        "x.exr",
    );
    let r = runw(&dir, "merge m12.piece p1_rerun.piece -o y.exr");
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

/// `path`'s state header with `field` (a JSON string value) replaced.
fn rewrite_header(path: &Path, from: &str, to: &str) {
    let bytes = std::fs::read(path).unwrap();
    let magic = b"neumann film state\n".len();
    let len = u64::from_le_bytes(bytes[magic..magic + 8].try_into().unwrap()) as usize;
    let json = String::from_utf8(bytes[magic + 8..magic + 8 + len].to_vec()).unwrap();
    assert!(json.contains(from), "{json}");
    let json = json.replace(from, to);
    let mut out = bytes[..magic].to_vec();
    out.extend((json.len() as u64).to_le_bytes());
    out.extend(json.as_bytes());
    out.extend(&bytes[magic + 8 + len..]);
    std::fs::write(path, out).unwrap();
}

/// `merge a.piece OTHER -o o.exr` is refused with `needle`.
fn with_a(dir: &Path, other: &str, needle: &str) {
    refused(
        dir,
        &["merge", "a.piece", other, "-o", "o.exr"],
        needle,
        "o.exr",
    );
}

#[test]
fn merge_refuses_pieces_of_other_renders() {
    let dir = setup("refuse");
    let r = |args: &[&str]| {
        let mut v = vec!["render"];
        v.extend(args);
        v.push("-q");
        ok(&dir, &v);
    };
    r(&["s.json", "--samples", "1/2", "-o", "a.piece"]);
    r(&["s.json", "--samples", "2/2", "-o", "b.piece"]);
    // Another scene: the light changed.
    let variant = |name: &str, from: &str, to: &str| {
        std::fs::write(dir.join(name), SCENE.replace(from, to)).unwrap();
    };
    variant("t.json", "\"radiance\": 20", "\"radiance\": 21");
    r(&["t.json", "--samples", "2/2", "-o", "other.piece"]);
    with_a(&dir, "other.piece", "different scenes");
    // Another resolution.
    variant("u.json", "\"width\": 64", "\"width\": 60");
    r(&["u.json", "--samples", "2/2", "-o", "res.piece"]);
    with_a(&dir, "res.piece", "64×48 and 60×48");
    // Overlapping sample ranges: 1/2 is samples 0..8, 2/4 is 4..8.
    r(&["s.json", "--samples", "2/4", "-o", "q.piece"]);
    with_a(&dir, "q.piece", "overlap: both hold samples 4..8");
    // Another version.
    std::fs::copy(dir.join("b.piece"), dir.join("v.piece")).unwrap();
    let v = format!("\"version\":\"{}\"", env!("CARGO_PKG_VERSION"));
    rewrite_header(&dir.join("v.piece"), &v, "\"version\":\"0.0.1\"");
    with_a(&dir, "v.piece", "written by neumann");
    // Another sampler, another channel set.
    r(&[
        "s.json",
        "--samples",
        "2/2",
        "--sampler",
        "zsobol",
        "-o",
        "z.piece",
    ]);
    with_a(&dir, "z.piece", "samplers");
    r(&[
        "s.json",
        "--samples",
        "2/2",
        "--channels",
        "xyz",
        "-o",
        "xyz.piece",
    ]);
    with_a(&dir, "xyz.piece", "channels");
    // Not a piece, a damaged one, the output over an input.
    r(&["s.json", "--spp", "2", "-o", "img.exr"]);
    with_a(&dir, "img.exr", "not a neumann film state");
    let bytes = std::fs::read(dir.join("b.piece")).unwrap();
    std::fs::write(dir.join("cut.piece"), &bytes[..bytes.len() - 100]).unwrap();
    with_a(&dir, "cut.piece", "cut.piece");
    refused(
        &dir,
        &["merge", "a.piece", "b.piece", "-o", "a.piece"],
        "a.piece",
        "o.exr",
    );
    refused(
        &dir,
        &["merge", "a.piece", "b.piece"],
        "-o OUT.exr, --state",
        "o.exr",
    );
    refused(
        &dir,
        &["merge", "a.piece", "--state", "m.exr"],
        "name it .piece",
        "m.exr",
    );
    // Nothing above touched the pieces.
    assert!(std::fs::read(dir.join("b.piece")).unwrap() == bytes);
    okw(&dir, "merge a.piece b.piece -o o.exr -q");
}

/// An animated scene of 4 frames.
fn animated() -> String {
    SCENE.replacen(
        "\"integrator\"",
        "\"animation\": { \"fps\": 24, \"frames\": 4 },\n  \"integrator\"",
        1,
    )
}

#[test]
fn frames_are_pieces_too_and_frames_do_not_mix() {
    let dir = scratch("frames");
    std::fs::write(dir.join("a.json"), animated()).unwrap();
    let r = |cmd: &str| okw(&dir, &format!("render a.json --spp 4 -q {cmd}"));
    r("--frames 1..3 --samples 1/2 -o f_%04d.s1.piece");
    r("--frames 1..3 --samples 2/2 -o f_%04d.s2.piece");
    r("--frames 1..3 -o f_%04d.exr");
    for f in ["0001", "0002"] {
        let (a, b) = (format!("f_{f}.s1.piece"), format!("f_{f}.s2.piece"));
        let out = format!("m_{f}.exr");
        ok(&dir, &["merge", &a, &b, "-o", &out, "-q"]);
        let d = max_rel_diff(&dir.join(&out), &dir.join(format!("f_{f}.exr")));
        assert!(d <= 1e-5, "frame {f}: {d:e}");
        let img = Image::read_exr(dir.join(&out)).unwrap();
        let frame = img.meta("neumann.frame").and_then(|v| v.as_f64());
        assert_eq!(frame, Some(f.parse::<f64>().unwrap()));
    }
    refused(
        &dir,
        &["merge", "f_0001.s1.piece", "f_0002.s2.piece", "-o", "x.exr"],
        "frames 1 and 2",
        "x.exr",
    );
    // A rerun skips the complete pieces (and writes the previews it is newly asked for, of
    // the pieces' windows); another range under a piece's name is an error.
    okw(
        &dir,
        "render a.json --spp 4 --frames 1..3 --samples 1/2 -o f_%04d.s1.piece --preview f_%04d.png",
    );
    assert!(dir.join("f_0001.png").is_file() && dir.join("f_0002.png").is_file());
    let again = r("--frames 1..3 --samples 1/2 -o f_%04d.s1.piece");
    assert!(again.stderr.is_empty(), "{}", again.stderr);
    let wrong = runw(
        &dir,
        "render a.json --spp 4 --frames 1..3 --samples 2/2 -o f_%04d.s1.piece -q",
    );
    assert_eq!(wrong.code, Some(2), "{}", wrong.stderr);
    assert!(
        wrong.stderr.contains("is another piece"),
        "{}",
        wrong.stderr
    );
}

#[test]
fn bad_piece_flags_are_refused_before_rendering() {
    let dir = setup("flags");
    let cases: &[(&[&str], &str)] = &[
        (&["--samples", "0/4"], "--samples must be K/N"),
        (&["--samples", "5/4"], "--samples must be K/N"),
        (&["--samples", "1/0"], "--samples must be K/N"),
        (&["--samples", "two/4"], "--samples must be K/N"),
        (&["--samples", "1/17"], "would leave some empty"),
        (&["--crop", "0,65,0,48"], "--crop must be X0,X1,Y0,Y1"),
        (&["--crop", "10,10,0,48"], "--crop must be X0,X1,Y0,Y1"),
        (&["--crop", "0,10,0"], "--crop must be X0,X1,Y0,Y1"),
        (&["--samples", "1/2", "-o", "out.exr"], "name it .piece"),
        (
            &["--samples", "1/2", "--time-budget", "5"],
            "give --spp, not --time-budget",
        ),
        (
            &["--crop", "0,8,0,8", "--checkpoint", "5"],
            "--checkpoint does not go with",
        ),
        (
            &["--samples", "1/2", "--pixel", "3,3"],
            "--pixel does not go with",
        ),
    ];
    for (extra, needle) in cases {
        let mut v = vec!["render", "s.json"];
        v.extend(*extra);
        refused(&dir, &v, needle, "s_s1of2.piece");
        assert!(!dir.join("out.exr").exists());
    }
    // The default name says what the piece is.
    okw(
        &dir,
        "render s.json --samples 1/2 --crop 0,8,0,8 --spp 2 -q",
    );
    assert!(dir.join("s_s1of2_crop0-8x0-8.piece").is_file());
}

#[test]
fn farm_logs_get_plain_progress_lines_and_killed_tasks_leave_nothing() {
    let dir = setup("log");
    // stderr is a pipe here, as in a batch job's log.
    let r = okw(&dir, "render s.json --samples 1/2 --spp 64 -o p.piece");
    let lines: Vec<&str> = r.stderr.lines().filter(|l| l.contains(" %, ")).collect();
    assert!(lines.len() >= 2, "{}", r.stderr);
    assert!(
        lines
            .iter()
            .all(|l| l.contains("Mrays/s") && l.contains("ETA")),
        "{}",
        r.stderr
    );
    assert!(lines.last().unwrap().contains("100 %"), "{}", r.stderr);
    // SIGKILL mid-render: nothing under the final name (a requeue simply reruns the task).
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_neumann"))
        .args([
            "render",
            "s.json",
            "--samples",
            "1/2",
            "--spp",
            "100000",
            "-o",
            "k.piece",
            "-q",
        ])
        .current_dir(&dir)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(800));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!dir.join("k.piece").exists());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("k.piece"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}
