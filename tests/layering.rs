//! The library's modules form layers: each may use only modules of lower layers, so there is no
//! import circle and no edge running back up (shape → accel, scene → integrator, …). Test code
//! inside a module counts too. The layers, lowest first:
//!
//! | rank | modules | |
//! |---|---|---|
//! | 0 | `geometry`, `sampling` | vectors, frames, rays; random numbers, warps, statistics |
//! | 1 | `anim` | keyframed transforms (what moving shapes, lights and cameras read) |
//! | 2 | `spectrum`, `shape`, `camera` | spectra; shapes and their hits; the camera sample |
//! | 3 | `texture`, `film`, `accel` | spectra over surfaces; the film; the aggregate over shapes |
//! | 4 | `bsdf`, `light`, `compare` | scattering; emitters (sampled through the aggregate); image statistics |
//! | 5 | `scene` | the world and its description |
//! | 6 | `integrator` | estimators over a scene |
//! | 7 | `render` | settings, the render loop |
//! | 8 | `validation` | scenes rendered and compared with Mitsuba |

mod common;
use std::collections::BTreeMap;
use std::path::Path;

const LAYERS: &[(&str, u32)] = &[
    ("geometry", 0),
    ("sampling", 0),
    ("anim", 1),
    ("spectrum", 2),
    ("shape", 2),
    ("camera", 2),
    ("texture", 3),
    ("film", 3),
    ("accel", 3),
    ("bsdf", 4),
    ("light", 4),
    ("compare", 4),
    ("scene", 5),
    ("integrator", 6),
    ("render", 7),
    ("validation", 8),
];

/// Every `crate::<module>` named in the code (not the comments) of the files under `dir`.
fn references(dir: &Path, out: &mut Vec<(String, usize, String)>) {
    let entries = std::fs::read_dir(dir).unwrap();
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            references(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let text = std::fs::read_to_string(&p).unwrap();
            for (i, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                let mut rest = code;
                while let Some(k) = rest.find("crate::") {
                    rest = &rest[k + 7..];
                    let name: String = rest
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    out.push((p.display().to_string(), i + 1, name));
                }
            }
        }
    }
}

#[test]
fn modules_use_only_lower_layers() {
    let src = common::repo().join("src");
    let rank: BTreeMap<&str, u32> = LAYERS.iter().copied().collect();
    // Every library module has a layer.
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    for line in lib.lines().filter(|l| l.starts_with("pub mod ")) {
        let m = line.trim_start_matches("pub mod ").trim_end_matches(';');
        assert!(
            rank.contains_key(m),
            "module `{m}` has no layer in tests/layering.rs"
        );
    }
    let mut bad = Vec::new();
    for (m, r) in LAYERS {
        let mut refs = Vec::new();
        let dir = src.join(m);
        if dir.is_dir() {
            references(&dir, &mut refs);
        }
        for (file, line, used) in refs {
            if let Some(&u) = rank.get(used.as_str())
                && used != *m
                && u >= *r
            {
                bad.push(format!(
                    "{file}:{line}: `{m}` (layer {r}) uses `{used}` (layer {u})"
                ));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "edges running up or sideways:\n{}",
        bad.join("\n")
    );
}
