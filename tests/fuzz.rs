//! Property-based fuzzing of the scene loader and the OBJ and PLY loaders (issue 10, class 7).
//!
//! Each case takes a committed input (every scene of `scenes/`, the meshes of `scenes/meshes/`,
//! and small ASCII and binary PLY copies of the prism so that most cases stay cheap), applies one
//! to five mutations (bit flips, byte edits, truncation, deleted or repeated ranges, inserted
//! tokens, numbers replaced by extremes such as `1e39`, `-0`, `NaN`, `1e-50` or huge integers,
//! string tokens replaced by other names of the schema, duplicated JSON keys, line ends
//! changed), and loads the result. The property: loading returns, within a few seconds, either
//! a scene (a mesh) or an error whose message is one line that starts with the file's name. A
//! panic, a hang or an abort (an allocation the machine cannot hold) fails the test and proptest
//! shrinks the mutations to a minimal case.
//!
//! `cargo test --test fuzz` runs a fixed budget (`NEUMANN_FUZZ_CASES`, default 20000 cases per
//! target, 1/40 of them for the big PLY; about 6 s) from a fixed seed (`NEUMANN_FUZZ_SEED`, default 0); a longer run:
//!
//! ```sh
//! NEUMANN_FUZZ_CASES=1000000 NEUMANN_FUZZ_SEED=7 cargo test --test fuzz -- --nocapture --test-threads 1
//! ```
//!
//! Every crash found is kept in [`regressions`] below.

use neumann::shape::{MeshOptions, parse_obj, parse_ply};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cases() -> u32 {
    std::env::var("NEUMANN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20000)
}

fn runner() -> TestRunner {
    let seed: u64 = std::env::var("NEUMANN_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let config = Config {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes))
}

// ---------------------------------------------------------------------------------------------
// Mutations

/// Numbers a mutation puts in place of a number.
const EXTREMES: &[&str] = &[
    "1e39",
    "-1e39",
    "3.4028236e38",
    "1e-50",
    "-0",
    "0",
    "-1",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e400",
    "18446744073709551616",
    "4294967296",
    "4294967295",
    "2147483648",
    "-9223372036854775809",
    "9999999999999999999999",
    "1e-45",
    "0.125",
    "1e12",
    "0x10",
    "1.",
    ".5",
    "+1",
    // Values that pass the range checks alone, so that a case reaches the builder's products.
    "2",
    "0.5",
    "3",
    "1e-6",
    "1e6",
    "1e17",
    "1e30",
    "179.99",
    "360",
    "1e-30",
];

/// Tokens a mutation inserts or puts in place of a string.
const TOKENS: &[&str] = &[
    "\"NaN\"",
    "null",
    "[]",
    "{}",
    "\"",
    ",",
    "}",
    "]",
    "{",
    ":",
    "\u{feff}",
    "\r",
    "\r\n",
    "\n",
    "\\u0000",
    "\"type\"",
    "\"keys\"",
    "\"to_world\"",
    "\"sphere\"",
    "\"ply\"",
    "\"obj\"",
    "\"thinlens\"",
    "\"gaussian\"",
    "\"spectrum\"",
    "\"blackbody\"",
    "\"checkerboard\"",
    "\"sellmeier\"",
    "\"matrix\"",
    "\"filename\"",
    "\"/dev/zero\"",
    "\"meshes\"",
    "\"../scenes\"",
    "f 1 2 3",
    "f -1 -2 -99",
    "v 1e39 0 0",
    "vn 0 0 0",
    "vt",
    "element vertex 4294967295",
    "element x 18446744073709551615",
    "property list uchar int vertex_indices",
    "property float x",
    "binary_little_endian",
    "binary_big_endian",
    "ascii",
    "end_header",
    "ply",
];

#[derive(Clone, Debug)]
enum Mutation {
    FlipBit(u32, u8),
    SetByte(u32, u8),
    Truncate(u32),
    Delete(u32, u16),
    Repeat(u32, u16),
    Insert(u32, usize),
    Number(u32, usize),
    Word(u32, usize),
    DuplicateKey(u32),
    LineEnds(bool),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    // Mostly edits that keep the JSON well formed (so that a case reaches the builder), some
    // that break it anywhere.
    prop_oneof![
        1 => (any::<u32>(), 0u8..8).prop_map(|(p, b)| Mutation::FlipBit(p, b)),
        1 => (any::<u32>(), any::<u8>()).prop_map(|(p, b)| Mutation::SetByte(p, b)),
        1 => any::<u32>().prop_map(Mutation::Truncate),
        1 => (any::<u32>(), 1u16..64).prop_map(|(p, n)| Mutation::Delete(p, n)),
        1 => (any::<u32>(), 1u16..64).prop_map(|(p, n)| Mutation::Repeat(p, n)),
        2 => (any::<u32>(), 0..TOKENS.len()).prop_map(|(p, t)| Mutation::Insert(p, t)),
        8 => (any::<u32>(), 0..EXTREMES.len()).prop_map(|(k, e)| Mutation::Number(k, e)),
        4 => (any::<u32>(), 0..TOKENS.len()).prop_map(|(k, t)| Mutation::Word(k, t)),
        2 => any::<u32>().prop_map(Mutation::DuplicateKey),
        1 => any::<bool>().prop_map(Mutation::LineEnds),
    ]
}

/// Byte ranges of the tokens matching `is_start`/`is_part` (numbers, strings).
fn spans(
    b: &[u8],
    is_start: impl Fn(u8) -> bool,
    is_part: impl Fn(u8) -> bool,
) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if is_start(b[i]) && (i == 0 || !is_part(b[i - 1])) {
            let s = i;
            i += 1;
            while i < b.len() && is_part(b[i]) {
                i += 1;
            }
            v.push((s, i));
        } else {
            i += 1;
        }
    }
    v
}

fn number_spans(b: &[u8]) -> Vec<(usize, usize)> {
    spans(
        b,
        |c| c.is_ascii_digit() || c == b'-',
        |c| c.is_ascii_digit() || matches!(c, b'.' | b'e' | b'E' | b'-' | b'+'),
    )
}

fn string_spans(b: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'"' {
            let s = i;
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += 1;
            }
            v.push((s, (i + 1).min(b.len())));
        }
        i += 1;
    }
    v
}

fn apply(input: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let mut b = input.to_vec();
    for m in muts {
        let at = |p: u32, len: usize| if len == 0 { 0 } else { p as usize % len };
        match *m {
            Mutation::FlipBit(p, bit) if !b.is_empty() => {
                let i = at(p, b.len());
                b[i] ^= 1 << bit;
            }
            Mutation::SetByte(p, v) if !b.is_empty() => {
                let i = at(p, b.len());
                b[i] = v;
            }
            Mutation::Truncate(p) => {
                let n = at(p, b.len() + 1);
                b.truncate(n);
            }
            Mutation::Delete(p, n) => {
                let i = at(p, b.len() + 1);
                let j = (i + n as usize).min(b.len());
                b.drain(i..j);
            }
            Mutation::Repeat(p, n) => {
                let i = at(p, b.len() + 1);
                let j = (i + n as usize).min(b.len());
                let chunk = b[i..j].to_vec();
                b.splice(j..j, chunk);
            }
            Mutation::Insert(p, t) => {
                let i = at(p, b.len() + 1);
                b.splice(i..i, TOKENS[t].bytes());
            }
            Mutation::Number(k, e) => {
                let s = number_spans(&b);
                if !s.is_empty() {
                    let (i, j) = s[at(k, s.len())];
                    b.splice(i..j, EXTREMES[e].bytes());
                }
            }
            Mutation::Word(k, t) => {
                let s = string_spans(&b);
                if !s.is_empty() {
                    let (i, j) = s[at(k, s.len())];
                    b.splice(i..j, TOKENS[t].bytes());
                } else {
                    // Text meshes: a whitespace-separated word.
                    let w = spans(
                        &b,
                        |c| !c.is_ascii_whitespace(),
                        |c| !c.is_ascii_whitespace(),
                    );
                    if !w.is_empty() {
                        let (i, j) = w[at(k, w.len())];
                        b.splice(i..j, TOKENS[t].bytes());
                    }
                }
            }
            Mutation::DuplicateKey(k) => {
                // `"key": value` up to the next `,` or `}`, stated again in front of itself.
                let keys: Vec<(usize, usize)> = string_spans(&b)
                    .into_iter()
                    .filter(|&(_, j)| {
                        b[j..].iter().find(|c| !c.is_ascii_whitespace()) == Some(&b':')
                    })
                    .collect();
                if !keys.is_empty() {
                    let (i, j) = keys[at(k, keys.len())];
                    let end = b[j..]
                        .iter()
                        .position(|&c| c == b',' || c == b'}')
                        .map_or(b.len(), |e| j + e);
                    let mut pair = b[i..end].to_vec();
                    pair.extend_from_slice(b", ");
                    b.splice(i..i, pair);
                }
            }
            Mutation::LineEnds(cr_only) => {
                let to: &[u8] = if cr_only { b"\r" } else { b"\r\n" };
                let mut out = Vec::with_capacity(b.len());
                for &c in &b {
                    if c == b'\n' {
                        out.extend_from_slice(to);
                    } else {
                        out.push(c);
                    }
                }
                b = out;
            }
            _ => {}
        }
    }
    b
}

// ---------------------------------------------------------------------------------------------
// The property, with a watchdog

/// Cases that loaded (the rest were refused with a message).
static LOADED: AtomicU64 = AtomicU64::new(0);

/// Start time (ms since the test began, + 1) of the case in progress; 0 between cases.
static RUNNING_SINCE: AtomicU64 = AtomicU64::new(0);
static CURRENT: Mutex<Vec<u8>> = Mutex::new(Vec::new());

/// A case that runs longer than this is a hang: the watchdog prints its input and aborts.
const HANG: Duration = Duration::from_secs(20);

fn watchdog() -> Instant {
    static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    let start = *START.get_or_init(Instant::now);
    static SPAWN: std::sync::Once = std::sync::Once::new();
    SPAWN.call_once(|| {
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(200));
                let since = RUNNING_SINCE.load(Ordering::SeqCst);
                if since != 0
                    && start.elapsed().as_millis() as u64 + 1 - since > HANG.as_millis() as u64
                {
                    let input = CURRENT.lock().map(|b| b.clone()).unwrap_or_default();
                    eprintln!(
                        "fuzz: a case ran longer than {HANG:?} (a hang); its input: {:?}",
                        String::from_utf8_lossy(&input)
                    );
                    std::process::abort();
                }
            }
        });
    });
    start
}

/// Run `load` on `input` under the watchdog and check its message: one line naming `name`.
fn property(
    name: &str,
    input: &[u8],
    load: impl FnOnce(&[u8]) -> Result<(), String>,
) -> Result<(), TestCaseError> {
    let start = watchdog();
    *CURRENT.lock().unwrap() = input.to_vec();
    RUNNING_SINCE.store(start.elapsed().as_millis() as u64 + 1, Ordering::SeqCst);
    let result = load(input);
    RUNNING_SINCE.store(0, Ordering::SeqCst);
    if result.is_ok() {
        LOADED.fetch_add(1, Ordering::Relaxed);
    }
    if let Err(msg) = result {
        prop_assert!(
            !msg.chars()
                .any(|c| c.is_control() || matches!(c, '\u{2028}' | '\u{2029}')),
            "message of more than one line (or with control characters): {msg:?}"
        );
        prop_assert!(
            msg.starts_with(name),
            "message does not name {name}: {msg:?}"
        );
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Targets

/// A scratch copy of `scenes/` whose torus knot is the small prism PLY (every scene then builds
/// in milliseconds; the big PLY is fuzzed by itself).
fn scene_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("neumann-fuzz-{}-{test}", std::process::id()));
    std::fs::create_dir_all(d.join("meshes")).unwrap();
    std::fs::copy(
        repo().join("scenes/meshes/prism.obj"),
        d.join("meshes/prism.obj"),
    )
    .unwrap();
    std::fs::write(d.join("meshes/torus_knot.ply"), small_ply(false)).unwrap();
    d
}

fn scene_inputs() -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(repo().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// The prism as a PLY, ASCII or binary little-endian (with normals and a list of faces).
fn small_ply(binary: bool) -> Vec<u8> {
    let text = std::fs::read_to_string(repo().join("scenes/meshes/prism.obj")).unwrap();
    let m = parse_obj(&text, "prism.obj", &MeshOptions::OBJ).unwrap();
    let normals = m.normals.clone().unwrap();
    let mut b = format!(
        "ply\nformat {} 1.0\ncomment the prism of scenes/meshes/prism.obj\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        if binary {
            "binary_little_endian"
        } else {
            "ascii"
        },
        m.positions.len(),
        m.indices.len()
    )
    .into_bytes();
    for (p, n) in m.positions.iter().zip(&normals) {
        if binary {
            for x in p.to_array().iter().chain(&n.to_array()) {
                b.extend(x.to_le_bytes());
            }
        } else {
            b.extend(format!("{} {} {} {} {} {}\n", p.x, p.y, p.z, n.x, n.y, n.z).bytes());
        }
    }
    for t in &m.indices {
        if binary {
            b.push(3);
            for i in t {
                b.extend((*i as i32).to_le_bytes());
            }
        } else {
            b.extend(format!("3 {} {} {}\n", t[0], t[1], t[2]).bytes());
        }
    }
    b
}

fn load_scene(name: &str, dir: &Path, bytes: &[u8]) -> Result<(), String> {
    // The scene reader's own checks of the text (UTF-8) as `scene::read_file` makes them.
    let text = std::str::from_utf8(bytes).map_err(|e| format!("{name}: not UTF-8: {e}"))?;
    neumann::render::load_str(text, Path::new(name), dir)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn load_mesh(name: &str, bytes: &[u8]) -> Result<(), String> {
    let r = if name.ends_with(".obj") {
        parse_obj(&String::from_utf8_lossy(bytes), name, &MeshOptions::OBJ)
    } else {
        parse_ply(bytes, name, &MeshOptions::PLY)
    };
    // A mesh that loads must also pass the shape's own validation.
    match r {
        Ok(m) => neumann::shape::Shape::new(neumann::shape::ShapeKind::Mesh(m))
            .map(|_| ())
            .map_err(|e| format!("{name}: {e}")),
        Err(e) => Err(e.to_string()),
    }
}

fn report(target: &str, executions: &AtomicU64, t: Instant) {
    eprintln!(
        "fuzz {target}: {} executions in {:.1} s ({} loaded in all targets so far)",
        executions.load(Ordering::Relaxed),
        t.elapsed().as_secs_f32(),
        LOADED.load(Ordering::Relaxed)
    );
}

#[test]
fn fuzz_scene_loader() {
    let (t, n) = (Instant::now(), AtomicU64::new(0));
    let dir = scene_dir("scenes");
    let inputs = scene_inputs();
    let strategy = (0..inputs.len(), prop::collection::vec(mutation(), 1..4));
    let result = runner().run(&strategy, |(i, muts)| {
        let (name, bytes) = &inputs[i];
        let input = apply(bytes, &muts);
        n.fetch_add(1, Ordering::Relaxed);
        property(name, &input, |b| load_scene(name, &dir, b))
    });
    report("scenes", &n, t);
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn fuzz_mesh_loaders() {
    let (t, n) = (Instant::now(), AtomicU64::new(0));
    let inputs = [
        (
            "prism.obj",
            std::fs::read(repo().join("scenes/meshes/prism.obj")).unwrap(),
        ),
        ("prism_ascii.ply", small_ply(false)),
        ("prism_binary.ply", small_ply(true)),
    ];
    let strategy = (0..inputs.len(), prop::collection::vec(mutation(), 1..4));
    let result = runner().run(&strategy, |(i, muts)| {
        let (name, bytes) = &inputs[i];
        let input = apply(bytes, &muts);
        n.fetch_add(1, Ordering::Relaxed);
        property(name, &input, |b| load_mesh(name, b))
    });
    report("meshes", &n, t);
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// The committed 2 MB torus knot, mutated: fewer cases (each parses 106k triangles).
#[test]
fn fuzz_big_ply() {
    let (t, n) = (Instant::now(), AtomicU64::new(0));
    let bytes = std::fs::read(repo().join("scenes/meshes/torus_knot.ply")).unwrap();
    let mut r = runner();
    let cases = (r.config().cases / 40).max(10);
    let mut r = TestRunner::new_with_rng(
        Config {
            cases,
            ..r.config().clone()
        },
        r.new_rng(),
    );
    // Mutations of the header (its first 400 bytes) and anywhere.
    let strategy = prop::collection::vec(mutation(), 1..4);
    let result = r.run(&strategy, |muts| {
        let input = apply(&bytes, &muts);
        n.fetch_add(1, Ordering::Relaxed);
        property("torus_knot.ply", &input, |b| load_mesh("torus_knot.ply", b))
    });
    report("torus_knot.ply", &n, t);
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// Every crash the fuzzing found, kept as a case that must load or fail with one line.
#[test]
fn regressions() {
    let dir = scene_dir("regressions");
    let scenes: &[(&str, &str)] = &[
        // Found by the long run (seed 7): a key holding an escaped newline put a line break in
        // the JSON path of the error (`s\nsor.type: duplicate key`).
        (
            "newline_key.json",
            "{ \"s\\nsor\": { \"type\": \"perspective\", \"type\": 1 } }",
        ),
        (
            "newline_unknown.json",
            "{ \"sensor\": { \"type\": \"perspective\" }, \"a\\nb\\r\\u2028\": 1 }",
        ),
        (
            "newline_file.json",
            "{ \"sensor\": { \"type\": \"perspective\" }, \"shapes\": [{ \"type\": \"obj\", \"filename\": \"x\\ny\\u0085.obj\" }] }",
        ),
    ];
    for (name, text) in scenes {
        property(name, text.as_bytes(), |b| load_scene(name, &dir, b)).unwrap();
    }
    let meshes: &[(&str, &[u8])] = &[];
    for (name, bytes) in meshes {
        property(name, bytes, |b| load_mesh(name, b)).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
}
