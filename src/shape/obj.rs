//! Wavefront OBJ loading (Mitsuba's `obj` shape).
//!
//! Reads `v x y z [w]`, `vt u [v [w]]`, `vn x y z` and `f` with `v`, `v/vt`, `v//vn`, `v/vt/vn`
//! corners, 1-based or negative (relative) indices; lines may end in `\n`, `\r\n` or `\r`, and a
//! leading UTF-8 byte-order mark is skipped; polygons are fan-triangulated
//! `(0, i−1, i)` as Mitsuba. All groups/objects form one mesh; other statements (`o`, `g`, `s`,
//! `usemtl`, `mtllib`, `l`, `p`, …) are ignored. A vertex is created per distinct
//! `(v, vt, vn)` triple, as Mitsuba, so uv or normal seams split vertices.
//!
//! Normals are used only when every face corner names one; otherwise (and when the file has
//! none) they are computed as in [`crate::shape::Mesh::apply_options`]. Missing uvs on some
//! corners of a file that has uvs are (0, 0).

use super::{Mesh, MeshError, MeshOptions};
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// Load an OBJ file with Mitsuba's defaults ([`MeshOptions::OBJ`]).
pub fn load_obj(path: &Path) -> Result<Mesh, MeshError> {
    load_obj_with(path, &MeshOptions::OBJ)
}

pub fn load_obj_with(path: &Path, opts: &MeshOptions) -> Result<Mesh, MeshError> {
    let name = path.display().to_string();
    let bytes = super::input::read_mesh(path)?;
    if bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff]) {
        return Err(MeshError::new(
            &name,
            None,
            "the file is UTF-16 text; save it as UTF-8 (or ASCII)",
        ));
    }
    let text = String::from_utf8_lossy(&bytes);
    parse_obj(&text, &name, opts)
}

const NONE: u32 = u32::MAX;

/// Parse OBJ text; `name` is used in error messages.
pub fn parse_obj(text: &str, name: &str, opts: &MeshOptions) -> Result<Mesh, MeshError> {
    let mut v: Vec<Vec3> = Vec::new();
    let mut vt: Vec<Vec2> = Vec::new();
    let mut vn: Vec<Vec3> = Vec::new();
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    let mut normals = Vec::new();
    let mut indices: Vec<[u32; 3]> = Vec::new();
    let mut map: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let (mut any_uv, mut all_normals) = (false, true);
    let mut face: Vec<u32> = Vec::new();

    // A UTF-8 byte-order mark is not part of the first statement; any line end is a line end.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for (ln, line) in super::input::lines(text).enumerate() {
        let lno = ln + 1;
        let err = |r: String| MeshError::new(name, Some(lno), r);
        let mut it = line.split_ascii_whitespace();
        let Some(key) = it.next() else { continue };
        match key {
            "v" | "vn" => {
                let mut c = [0.0f32; 3];
                for x in &mut c {
                    let tok = it
                        .next()
                        .ok_or_else(|| err(format!("'{key}' needs 3 coordinates")))?;
                    *x = parse_f32(tok).map_err(&err)?;
                }
                let p = Vec3::from(c);
                if key == "v" {
                    v.push(p);
                } else {
                    if p.length_squared() == 0.0 {
                        return Err(err("zero-length normal".into()));
                    }
                    vn.push(p);
                }
            }
            "vt" => {
                let tok = it
                    .next()
                    .ok_or_else(|| err("'vt' needs a coordinate".into()))?;
                let u = parse_f32(tok).map_err(&err)?;
                let w = match it.next() {
                    Some(t) => parse_f32(t).map_err(&err)?,
                    None => 0.0,
                };
                vt.push(Vec2::new(u, if opts.flip_tex_coords { 1.0 - w } else { w }));
            }
            "f" => {
                face.clear();
                for corner in it {
                    if corner.bytes().filter(|&b| b == b'/').count() > 2 {
                        return Err(err(format!("malformed face corner '{corner}'")));
                    }
                    let mut parts = corner.split('/');
                    let iv = resolve(parts.next(), v.len(), "vertex").map_err(&err)?;
                    let it_ =
                        resolve(parts.next(), vt.len(), "texture coordinate").map_err(&err)?;
                    let in_ = resolve(parts.next(), vn.len(), "normal").map_err(&err)?;
                    if iv == NONE {
                        return Err(err(format!("malformed face corner '{corner}'")));
                    }
                    any_uv |= it_ != NONE;
                    all_normals &= in_ != NONE;
                    let next = positions.len() as u32;
                    let id = *map.entry((iv, it_, in_)).or_insert_with(|| {
                        positions.push(v[iv as usize]);
                        uvs.push(if it_ == NONE {
                            Vec2::ZERO
                        } else {
                            vt[it_ as usize]
                        });
                        normals.push(if in_ == NONE {
                            Vec3::ZERO
                        } else {
                            vn[in_ as usize]
                        });
                        next
                    });
                    face.push(id);
                }
                if face.len() < 3 {
                    return Err(err(format!("face with {} vertices (need ≥ 3)", face.len())));
                }
                for i in 2..face.len() {
                    indices.push([face[0], face[i - 1], face[i]]);
                }
            }
            _ => {}
        }
    }
    if indices.is_empty() {
        return Err(MeshError::new(name, None, "no faces"));
    }
    let mut mesh = Mesh {
        positions,
        normals: (all_normals && !vn.is_empty()).then_some(normals),
        uvs: any_uv.then_some(uvs),
        indices,
        flip_normals: false,
    };
    mesh.apply_options(opts);
    mesh.validate().map_err(|r| MeshError::new(name, None, r))?;
    Ok(mesh)
}

fn parse_f32(tok: &str) -> Result<f32, String> {
    let x: f32 = tok
        .parse()
        .map_err(|_| format!("cannot parse number '{tok}'"))?;
    if !x.is_finite() {
        return Err(format!("non-finite number '{tok}'"));
    }
    Ok(x)
}

/// 0-based index of an OBJ reference (1-based, or negative = relative to the end), `NONE` if
/// the field is absent or empty.
fn resolve(field: Option<&str>, count: usize, what: &str) -> Result<u32, String> {
    let Some(s) = field.filter(|s| !s.is_empty()) else {
        return Ok(NONE);
    };
    let i: i64 = s
        .parse()
        .map_err(|_| format!("cannot parse {what} index '{s}'"))?;
    let idx = if i > 0 { i - 1 } else { count as i64 + i };
    if i == 0 || idx < 0 || idx >= count as i64 {
        return Err(format!(
            "{what} index {i} out of range ({count} defined so far)"
        ));
    }
    Ok(idx as u32)
}
