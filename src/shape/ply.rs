//! Stanford PLY loading (Mitsuba's `ply` shape): ASCII, binary little- and big-endian.
//!
//! The `vertex` element needs `x y z`; `nx ny nz` give normals; `u v`, `texture_u texture_v` or
//! `s t` give uvs (Mitsuba's names). The `face` element needs a `vertex_indices` (or
//! `vertex_index`) list; polygons are fan-triangulated (Mitsuba accepts only triangles). Other
//! properties and elements are skipped. Every malformed input is an `Err`: bad header, unknown
//! type, element counts the file's bytes cannot hold (checked before anything is read; records
//! without properties take no bytes and are skipped), more faces than the machine's memory
//! holds with their BVH, truncated data, trailing data, indices out of range, non-finite values,
//! no faces. The header's lines end as its first line does (`\n`, `\r\n` or a lone `\r`), a
//! leading UTF-8 byte-order mark is skipped, and an ASCII body may use any of the three.

use super::{Mesh, MeshError, MeshOptions};
use glam::{Vec2, Vec3};
use std::path::Path;

/// Load a PLY file with Mitsuba's defaults ([`MeshOptions::PLY`]).
pub fn load_ply(path: &Path) -> Result<Mesh, MeshError> {
    load_ply_with(path, &MeshOptions::PLY)
}

pub fn load_ply_with(path: &Path, opts: &MeshOptions) -> Result<Mesh, MeshError> {
    let name = path.display().to_string();
    let bytes = super::input::read_mesh(path)?;
    parse_ply(&bytes, &name, opts)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Ascii,
    Le,
    Be,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum PropType {
    Scalar(Scalar),
    List(Scalar, Scalar),
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<(String, PropType)>,
}

/// The data after the header: binary bytes or ASCII tokens, with positions for messages.
struct Body<'a> {
    fmt: Format,
    data: &'a [u8],
    pos: usize,
    line: usize,
    /// The byte that ends a line (`\r` in a file with classic Mac OS line ends, else `\n`).
    eol: u8,
}

impl<'a> Body<'a> {
    fn next_token(&mut self) -> Option<&'a str> {
        let d = self.data;
        while self.pos < d.len() && d[self.pos].is_ascii_whitespace() {
            if d[self.pos] == self.eol {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < d.len() && !d[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return None;
        }
        std::str::from_utf8(&d[start..self.pos]).ok()
    }

    /// One value as f64 (exact for every PLY type but large 64-bit ones, which PLY lacks).
    #[inline]
    fn read(&mut self, s: Scalar) -> Result<f64, String> {
        if self.fmt == Format::Ascii {
            let tok = self.next_token().ok_or("unexpected end of file")?;
            let x: f64 = tok
                .parse()
                .map_err(|_| format!("cannot parse number '{tok}'"))?;
            if s.is_int() && x.fract() != 0.0 {
                return Err(format!("expected an integer, got '{tok}'"));
            }
            return Ok(x);
        }
        let n = s.size();
        let b = self
            .data
            .get(self.pos..self.pos + n)
            .ok_or("unexpected end of file (truncated binary data)")?;
        self.pos += n;
        let le = self.fmt == Format::Le;
        macro_rules! conv {
            ($t:ty) => {{
                let a = b.try_into().unwrap();
                (if le {
                    <$t>::from_le_bytes(a)
                } else {
                    <$t>::from_be_bytes(a)
                }) as f64
            }};
        }
        Ok(match s {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => conv!(i16),
            Scalar::U16 => conv!(u16),
            Scalar::I32 => conv!(i32),
            Scalar::U32 => conv!(u32),
            Scalar::F32 => conv!(f32),
            Scalar::F64 => conv!(f64),
        })
    }

    fn remaining_bytes(&self) -> usize {
        self.data.len().saturating_sub(self.pos)
    }
}

/// Parse PLY bytes; `name` is used in error messages.
pub fn parse_ply(bytes: &[u8], name: &str, opts: &MeshOptions) -> Result<Mesh, MeshError> {
    let Header {
        fmt,
        elements,
        body_start,
        lines: header_lines,
        eol,
    } = parse_header(bytes, name)?;
    let mut body = Body {
        fmt,
        data: &bytes[body_start..],
        pos: 0,
        line: header_lines + 1,
        eol,
    };
    check_counts(&elements, fmt, bytes.len() - body_start, name)?;
    // Each face is at least a triangle; with the BVH a triangle takes BYTES_PER_TRIANGLE.
    let faces: u64 = elements
        .iter()
        .filter(|e| e.name == "face")
        .map(|e| e.count as u64)
        .sum();
    let memory = super::input::physical_memory();
    let need = faces.saturating_mul(super::input::BYTES_PER_TRIANGLE);
    if need > memory / 2 {
        return Err(MeshError::new(
            name,
            None,
            format!(
                "{faces} faces need about {} with their BVH, more than half of this machine's {} of memory",
                super::input::bytes(need),
                super::input::bytes(memory)
            ),
        ));
    }
    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Option<Vec<Vec3>> = None;
    let mut uvs: Option<Vec<Vec2>> = None;
    let mut indices: Vec<[u32; 3]> = Vec::new();
    let mut seen_vertex = false;
    let mut poly: Vec<u32> = Vec::new();

    for el in &elements {
        let ctx = |body: &Body, rec: usize, r: String| {
            let line = (fmt == Format::Ascii).then_some(body.line);
            MeshError::new(
                name,
                line,
                format!("element '{}' record {} of {}: {r}", el.name, rec, el.count),
            )
        };
        // Never trust the count for allocation: at most one record per remaining byte pair.
        let cap = el.count.min(body.remaining_bytes() / 2 + 1);
        match el.name.as_str() {
            "vertex" if !seen_vertex => {
                seen_vertex = true;
                let find = |n: &str| el.props.iter().position(|(p, _)| p == n);
                let (Some(ix), Some(iy), Some(iz)) = (find("x"), find("y"), find("z")) else {
                    return Err(MeshError::new(name, None, "vertex element lacks x, y or z"));
                };
                let inorm = match (find("nx"), find("ny"), find("nz")) {
                    (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                    _ => None,
                };
                let iuv = [("u", "v"), ("texture_u", "texture_v"), ("s", "t")]
                    .iter()
                    .find_map(|(a, b)| Some([find(a)?, find(b)?]));
                // Map each property index to a slot: 0..3 position, 3..6 normal, 6..8 uv.
                let mut slot = vec![usize::MAX; el.props.len()];
                for (k, &i) in [ix, iy, iz].iter().enumerate() {
                    slot[i] = k;
                }
                if let Some(n) = inorm.filter(|_| !opts.face_normals) {
                    for (k, &i) in n.iter().enumerate() {
                        slot[i] = 3 + k;
                    }
                }
                if let Some(t) = iuv {
                    for (k, &i) in t.iter().enumerate() {
                        slot[i] = 6 + k;
                    }
                }
                for (i, (pname, t)) in el.props.iter().enumerate() {
                    if slot[i] != usize::MAX && !matches!(t, PropType::Scalar(_)) {
                        return Err(MeshError::new(
                            name,
                            None,
                            format!("vertex property '{pname}' is a list"),
                        ));
                    }
                }
                positions.reserve(cap);
                let mut ns = Vec::new();
                let mut ts = Vec::new();
                let want_n = inorm.is_some() && !opts.face_normals;
                for rec in 0..el.count {
                    let mut vals = [0.0f32; 8];
                    for (i, (_, t)) in el.props.iter().enumerate() {
                        let x = read_prop(&mut body, t).map_err(|r| ctx(&body, rec, r))?;
                        if slot[i] != usize::MAX {
                            vals[slot[i]] = x as f32;
                        }
                    }
                    let p = Vec3::new(vals[0], vals[1], vals[2]);
                    if !p.is_finite() {
                        return Err(ctx(&body, rec, format!("non-finite position {p:?}")));
                    }
                    positions.push(p);
                    if want_n {
                        let n = Vec3::new(vals[3], vals[4], vals[5]);
                        if !n.is_finite() || n.length_squared() == 0.0 {
                            return Err(ctx(&body, rec, format!("invalid normal {n:?}")));
                        }
                        ns.push(n);
                    }
                    if iuv.is_some() {
                        let (u, v) = (vals[6], vals[7]);
                        if !(u.is_finite() && v.is_finite()) {
                            return Err(ctx(&body, rec, "non-finite uv".into()));
                        }
                        ts.push(Vec2::new(u, if opts.flip_tex_coords { 1.0 - v } else { v }));
                    }
                }
                normals = want_n.then_some(ns);
                uvs = iuv.map(|_| ts);
            }
            "face" => {
                let Some(li) = el
                    .props
                    .iter()
                    .position(|(p, _)| p == "vertex_indices" || p == "vertex_index")
                else {
                    return Err(MeshError::new(
                        name,
                        None,
                        "face element lacks a vertex_indices/vertex_index list",
                    ));
                };
                let PropType::List(ct, it) = el.props[li].1 else {
                    return Err(MeshError::new(
                        name,
                        None,
                        "face vertex_indices is not a list",
                    ));
                };
                indices.reserve(cap);
                for rec in 0..el.count {
                    for (i, (_, t)) in el.props.iter().enumerate() {
                        if i != li {
                            read_prop(&mut body, t).map_err(|r| ctx(&body, rec, r))?;
                            continue;
                        }
                        let n = read_count(&mut body, ct).map_err(|r| ctx(&body, rec, r))?;
                        if n < 3 {
                            return Err(ctx(
                                &body,
                                rec,
                                format!("face with {n} vertices (need ≥ 3)"),
                            ));
                        }
                        poly.clear();
                        for _ in 0..n {
                            let x = body.read(it).map_err(|r| ctx(&body, rec, r))?;
                            if !(x >= 0.0 && x < positions.len() as f64) {
                                return Err(ctx(
                                    &body,
                                    rec,
                                    format!(
                                        "vertex index {x} out of range ({} vertices read before the faces)",
                                        positions.len()
                                    ),
                                ));
                            }
                            poly.push(x as u32);
                        }
                        for k in 2..poly.len() {
                            indices.push([poly[0], poly[k - 1], poly[k]]);
                        }
                    }
                }
            }
            // Records without properties take no bytes: nothing to read, whatever the count.
            _ if el.props.is_empty() => {}
            _ => {
                for rec in 0..el.count {
                    for (_, t) in &el.props {
                        read_prop(&mut body, t).map_err(|r| ctx(&body, rec, r))?;
                    }
                }
            }
        }
    }
    let trailing = match fmt {
        Format::Ascii => body.next_token().is_some(),
        _ => body.remaining_bytes() > 0,
    };
    if trailing {
        return Err(MeshError::new(
            name,
            (fmt == Format::Ascii).then_some(body.line),
            "trailing data after the last element (counts in the header too small?)",
        ));
    }
    if indices.is_empty() {
        return Err(MeshError::new(name, None, "no faces"));
    }
    let mut mesh = Mesh {
        positions,
        normals,
        uvs,
        indices,
        flip_normals: false,
    };
    mesh.apply_options(opts);
    mesh.validate().map_err(|r| MeshError::new(name, None, r))?;
    Ok(mesh)
}

/// The header's element counts must fit the file: each record takes at least its scalars' and
/// list counts' bytes (binary) or a token and a separator per property (ASCII), so a count that
/// the body cannot hold is refused before anything is read or allocated for it.
fn check_counts(
    elements: &[Element],
    fmt: Format,
    body_len: usize,
    name: &str,
) -> Result<(), MeshError> {
    let mut need: u128 = 0;
    for el in elements {
        let record: u128 = el
            .props
            .iter()
            .map(|(_, t)| match (fmt, t) {
                (Format::Ascii, _) => 2,
                (_, PropType::Scalar(s)) | (_, PropType::List(s, _)) => s.size() as u128,
            })
            .sum();
        need += record * el.count as u128;
        // ASCII: the last token needs no separator after it.
        let need_now = if fmt == Format::Ascii {
            need.saturating_sub(1)
        } else {
            need
        };
        if need_now > body_len as u128 {
            return Err(MeshError::new(
                name,
                None,
                format!(
                    "element '{}' has {} records of at least {record} bytes each, more than the {body_len} bytes after the header hold (count in the header wrong, or the file truncated)",
                    el.name, el.count
                ),
            ));
        }
    }
    Ok(())
}

fn read_count(body: &mut Body, t: Scalar) -> Result<usize, String> {
    let n = body.read(t)?;
    if !(n >= 0.0 && n <= (1 << 24) as f64) {
        return Err(format!("invalid list length {n}"));
    }
    Ok(n as usize)
}

fn read_prop(body: &mut Body, t: &PropType) -> Result<f64, String> {
    match *t {
        PropType::Scalar(s) => body.read(s),
        PropType::List(ct, it) => {
            let n = read_count(body, ct)?;
            for _ in 0..n {
                body.read(it)?;
            }
            Ok(0.0)
        }
    }
}

/// What the header says.
struct Header {
    fmt: Format,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body_start: usize,
    /// Number of header lines.
    lines: usize,
    /// The byte that ends a line.
    eol: u8,
}

/// Read the header. A leading UTF-8 byte-order mark is skipped; the header's lines end as its
/// first line does: `\n`, `\r\n`, or a lone `\r` (classic Mac OS), and binary data starts
/// right after that end on the `end_header` line.
fn parse_header(bytes: &[u8], name: &str) -> Result<Header, MeshError> {
    let err = |line: usize, r: &str| MeshError::new(name, Some(line), r.to_string());
    let mut pos = if bytes.starts_with(b"\xef\xbb\xbf") {
        3
    } else {
        0
    };
    let eol = match bytes[pos..].iter().position(|&b| b == b'\n' || b == b'\r') {
        Some(i) if bytes[pos + i] == b'\r' && bytes.get(pos + i + 1) != Some(&b'\n') => b'\r',
        _ => b'\n',
    };
    let mut lno = 0;
    let mut fmt = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(end) = bytes[pos..].iter().position(|&b| b == eol) else {
            return Err(err(lno + 1, "header not terminated by end_header"));
        };
        let raw = &bytes[pos..pos + end];
        pos += end + 1;
        lno += 1;
        let line = std::str::from_utf8(raw)
            .map_err(|_| err(lno, "header is not ASCII"))?
            .trim();
        let toks: Vec<&str> = line.split_ascii_whitespace().collect();
        if lno == 1 {
            if line != "ply" {
                return Err(err(1, "not a PLY file (first line is not 'ply')"));
            }
            continue;
        }
        match toks.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                fmt = Some(match toks.get(1).copied() {
                    Some("ascii") => Format::Ascii,
                    Some("binary_little_endian") => Format::Le,
                    Some("binary_big_endian") => Format::Be,
                    _ => {
                        return Err(err(
                            lno,
                            "unknown format (ascii, binary_little_endian, binary_big_endian)",
                        ));
                    }
                });
            }
            Some("element") => {
                let (Some(n), Some(c), None) = (toks.get(1), toks.get(2), toks.get(3)) else {
                    return Err(err(lno, "expected 'element <name> <count>'"));
                };
                let count = c
                    .parse::<usize>()
                    .map_err(|_| err(lno, "element count is not a non-negative integer"))?;
                elements.push(Element {
                    name: n.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(err(lno, "property before any element"));
                };
                let ty = |s: &str| {
                    Scalar::parse(s).ok_or_else(|| err(lno, &format!("unknown type '{s}'")))
                };
                let prop = match toks.as_slice() {
                    ["property", "list", c, i, n] => {
                        (n.to_string(), PropType::List(ty(c)?, ty(i)?))
                    }
                    ["property", t, n] => (n.to_string(), PropType::Scalar(ty(t)?)),
                    _ => return Err(err(lno, "malformed property line")),
                };
                if let PropType::List(c, _) = prop.1
                    && !c.is_int()
                {
                    return Err(err(lno, "list count type must be an integer type"));
                }
                el.props.push(prop);
            }
            Some("end_header") => break,
            Some(other) => return Err(err(lno, &format!("unknown header keyword '{other}'"))),
        }
    }
    let fmt = fmt.ok_or_else(|| MeshError::new(name, None, "header has no format line"))?;
    Ok(Header {
        fmt,
        elements,
        body_start: pos,
        lines: lno,
        eol,
    })
}
