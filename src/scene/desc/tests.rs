//! Parsing: located errors for the shapes' split fields, and serialisation round trips.

use crate::scene::{SceneError, parse_str};
use std::path::Path;

fn scene_with_shapes(shapes: &str) -> String {
    format!(
        r#"{{ "sensor": {{ "type": "perspective", "fov": 40, "film": {{ "width": 8, "height": 6 }} }},
            "shapes": [{shapes}] }}"#
    )
}

fn err(shapes: &str) -> SceneError {
    parse_str(&scene_with_shapes(shapes), Path::new("s.json")).unwrap_err()
}

/// The message without serde's " at line L column C" suffix.
fn msg(e: &SceneError) -> &str {
    e.msg.split(" at line ").next().unwrap()
}

#[test]
fn common_and_own_fields_are_both_read() {
    let d = parse_str(
        &scene_with_shapes(
            r#"{ "type": "sphere", "radius": 2, "flip_normals": true, "bsdf": "w",
                 "to_world": [{ "translate": [1, 2, 3] }] },
               { "type": "ply", "filename": "m.ply", "face_normals": true }"#,
        ),
        Path::new("s.json"),
    )
    .unwrap();
    let s = &d.shapes[0];
    assert!(
        s.common.flip_normals
            && matches!(&s.common.to_world, super::ToWorldDesc::Static(v) if v.len() == 1)
    );
    assert!(matches!(&s.kind, super::ShapeKindDesc::Sphere(sp) if sp.radius == 2.0));
    let m = &d.shapes[1];
    assert!(!m.common.flip_normals && m.common.bsdf.is_none());
    assert!(matches!(&m.kind, super::ShapeKindDesc::Ply(f) if f.face_normals && f.flip_tex_coords));
}

#[test]
fn unknown_field_lists_the_fields_of_that_shape_type() {
    let e = err(r#"{ "type": "sphere", "radiuss": 1 }"#);
    assert_eq!(e.path, "shapes[0].radiuss");
    assert_eq!(
        msg(&e),
        "unknown field `radiuss`, expected one of `center`, `radius`, `to_world`, \
         `flip_normals`, `bsdf`, `emitter`"
    );
    let e = err(r#"{ "type": "cube", "radius": 1 }"#);
    assert_eq!(
        msg(&e),
        "unknown field `radius`, expected one of `to_world`, `flip_normals`, `bsdf`, `emitter`"
    );
    let e = err(r#"{ "type": "obj", "filename": "a.obj", "center": [0, 0, 0] }"#);
    assert_eq!(
        msg(&e),
        "unknown field `center`, expected one of `filename`, `face_normals`, \
         `flip_tex_coords`, `to_world`, `flip_normals`, `bsdf`, `emitter`"
    );
}

#[test]
fn errors_inside_common_fields_keep_their_full_path() {
    let e = err(r#"{ "type": "sphere" }, { "type": "cube" },
           { "type": "disk", "to_world": [{ "scale": 2 }, { "rotate": { "axis": [0, 0, 1], "angle": "x" } }] }"#);
    assert_eq!(e.path, "shapes[2].to_world[1].rotate.angle");
    assert!(msg(&e).starts_with("invalid type: string \"x\""), "{e}");
    let e = err(r#"{ "type": "rectangle", "bsdf": { "type": "roughconductor", "alpha": "x" } }"#);
    assert_eq!(e.path, "shapes[0].bsdf.alpha");
    let e = err(r#"{ "type": "ply", "filename": "a.ply", "emitter": { "type": "point" } }"#);
    assert_eq!(e.path, "shapes[0].emitter.type");
}

#[test]
fn the_first_bad_key_is_reported_as_for_one_struct() {
    // serde reads the keys in order (sorted: serde_json's map) and stops at the first error,
    // whichever part the key belongs to; missing fields come last.
    let e = err(r#"{ "type": "sphere", "radius": "big", "to_world": 5, "emitter": 3 }"#);
    assert_eq!(e.path, "shapes[0].emitter");
    let e = err(r#"{ "type": "sphere", "to_world": [{ "scale": "x" }], "zzz": 1 }"#);
    assert_eq!(e.path, "shapes[0].to_world[0].scale");
    let e = err(r#"{ "type": "sphere", "aaa": 1, "bsdf": 3 }"#);
    assert_eq!(e.path, "shapes[0].aaa");
    let e = err(r#"{ "type": "obj", "bsdf": 3 }"#);
    assert_eq!(e.path, "shapes[0].bsdf");
    let e = err(r#"{ "type": "obj", "flip_normals": true }"#);
    assert_eq!(
        (e.path.as_str(), msg(&e)),
        ("shapes[0]", "missing field `filename`")
    );
}

#[test]
fn every_scene_round_trips() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let desc = parse_str(&text, &path).unwrap();
        let once = serde_json::to_string(&desc).unwrap();
        let again = serde_json::to_string(&parse_str(&once, &path).unwrap()).unwrap();
        assert_eq!(once, again, "{}", path.display());
        // Nothing the file states is lost: every value of the file is in the serialised form.
        let file: serde_json::Value = serde_json::from_str(&text).unwrap();
        let ser: serde_json::Value = serde_json::from_str(&once).unwrap();
        assert_contains(&ser, &file, &path.display().to_string());
    }
}

/// `big` has every key of `small` with an equal value (numbers compared as f32).
fn assert_contains(big: &serde_json::Value, small: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (big, small) {
        (Value::Object(b), Value::Object(s)) => {
            for (k, v) in s {
                let bv = b.get(k).unwrap_or_else(|| panic!("{at}.{k} lost"));
                assert_contains(bv, v, &format!("{at}.{k}"));
            }
        }
        (Value::Array(b), Value::Array(s)) => {
            assert_eq!(b.len(), s.len(), "{at}");
            for (i, (bv, sv)) in b.iter().zip(s).enumerate() {
                assert_contains(bv, sv, &format!("{at}[{i}]"));
            }
        }
        (Value::Number(b), Value::Number(s)) => {
            assert_eq!(
                b.as_f64().map(|x| x as f32),
                s.as_f64().map(|x| x as f32),
                "{at}"
            );
        }
        (b, s) => assert_eq!(b, s, "{at}"),
    }
}
