//! PLY via `ply-rs-bw`: ascii, binary little endian and binary big endian.
//!
//! The `vertex` element needs scalar `x`, `y`, `z` (any numeric type); `red`, `green`, `blue`
//! (or `diffuse_red`, ...) give colours. The `face` element needs an integer list `vertex_indices`
//! (or `vertex_index`). Other elements and properties are read past and ignored; elements after
//! both of these are not read at all.
//!
//! `ply-rs-bw` does not pre-allocate from header counts, but it loops over them, and an element
//! with no properties costs no input; it also panics on a header number that does not fit in
//! `u64`. So the header is checked first: numbers must fit, and the declared elements must fit in
//! the bytes after the header.

use std::io::{self, Write};

use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{ElementDef, Encoding, Header, Property, PropertyAccess, PropertyType, ScalarType};

use super::{check_finite, check_mesh_for_writing, fail, FaceSink, Fail, Parsed, MAX_VERTICES};
use crate::mesh::Mesh;

const FACE_LISTS: [&str; 2] = ["vertex_indices", "vertex_index"];
const COLORS: [[&str; 2]; 3] = [
    ["red", "diffuse_red"],
    ["green", "diffuse_green"],
    ["blue", "diffuse_blue"],
];

pub(super) fn read(data: &[u8]) -> Result<Parsed, Fail> {
    precheck_header(data)?;
    // Belt and braces: the header check above covers the panics known in ply-rs-bw 1.0.
    match std::panic::catch_unwind(|| read_checked(data)) {
        Ok(r) => r,
        Err(_) => Err(fail("the PLY parser panicked on this input")),
    }
}

fn read_checked(data: &[u8]) -> Result<Parsed, Fail> {
    let mut reader: &[u8] = data;
    let header = Parser::<Skip>::new()
        .read_header(&mut reader)
        .map_err(|e| fail(format!("bad PLY header: {}", one_line(&e))))?;
    check_counts(&header, reader.len())?;

    let vertex_def = header
        .elements
        .get("vertex")
        .ok_or_else(|| fail("PLY header has no vertex element"))?;
    for axis in ["x", "y", "z"] {
        match vertex_def.properties.get(axis).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(_)) => {}
            Some(PropertyType::List(..)) => return Err(fail(format!("vertex property {axis} is a list"))),
            None => return Err(fail(format!("vertex element has no {axis} property"))),
        }
    }
    let has_colors = COLORS.iter().all(|names| {
        names
            .iter()
            .any(|n| matches!(vertex_def.properties.get(*n), Some(p) if matches!(p.data_type, PropertyType::Scalar(_))))
    });
    if vertex_def.count as u64 > MAX_VERTICES {
        return Err(Fail::Unsupported(format!(
            "{} vertices (at most {MAX_VERTICES})",
            vertex_def.count
        )));
    }
    if let Some(face_def) = header.elements.get("face") {
        let list = face_def
            .properties
            .iter()
            .find(|(name, _)| FACE_LISTS.contains(&name.as_str()));
        match list.map(|(_, p)| &p.data_type) {
            Some(PropertyType::List(_, ScalarType::Float | ScalarType::Double)) => {
                return Err(fail("face vertex indices are floating-point"))
            }
            Some(PropertyType::List(..)) => {}
            _ => return Err(fail("face element has no vertex_indices list")),
        }
    }

    let mut vertices: Option<Vec<VertexRecord>> = None;
    let mut faces: Option<Vec<FaceRecord>> = None;
    let face_wanted = header.elements.contains_key("face");
    for (name, def) in &header.elements {
        if vertices.is_some() && (faces.is_some() || !face_wanted) {
            break;
        }
        // ply-rs numbers payload lines from 0 within each element: say "record".
        let what = |e: io::Error| {
            let msg = one_line(&e);
            let msg = msg.strip_prefix("Line ").map_or(msg.clone(), |r| format!("record {r}"));
            fail(format!("in {name} data: {msg}"))
        };
        match name.as_str() {
            "vertex" => {
                vertices = Some(
                    Parser::<VertexRecord>::new()
                        .read_payload_for_element(&mut reader, def, &header)
                        .map_err(what)?,
                )
            }
            "face" => {
                faces = Some(
                    Parser::<FaceRecord>::new()
                        .read_payload_for_element(&mut reader, def, &header)
                        .map_err(what)?,
                )
            }
            _ => {
                Parser::<Skip>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(what)?;
            }
        }
    }

    let vertices = vertices.unwrap_or_default();
    let positions: Vec<[f64; 3]> = vertices.iter().map(|v| v.xyz).collect();
    check_finite(&positions)?;
    let colors = has_colors.then(|| vertices.iter().map(|v| v.rgb).collect());
    drop(vertices);

    let nv = positions.len();
    let faces_in = faces.unwrap_or_default();
    let mut faces = FaceSink::with_capacity(faces_in.len());
    let mut poly: Vec<u32> = Vec::new();
    for (f, rec) in faces_in.iter().enumerate() {
        poly.clear();
        let ok = match &rec.indices {
            Some(Property::ListChar(l)) => push_checked(&mut poly, l.iter().map(|&v| i64::from(v)), nv),
            Some(Property::ListUChar(l)) => push_checked(&mut poly, l.iter().map(|&v| i64::from(v)), nv),
            Some(Property::ListShort(l)) => push_checked(&mut poly, l.iter().map(|&v| i64::from(v)), nv),
            Some(Property::ListUShort(l)) => push_checked(&mut poly, l.iter().map(|&v| i64::from(v)), nv),
            Some(Property::ListInt(l)) => push_checked(&mut poly, l.iter().map(|&v| i64::from(v)), nv),
            Some(Property::ListUInt(l)) => push_checked(&mut poly, l.iter().map(|&v| i64::from(v)), nv),
            _ => return Err(fail(format!("face {f} has no integer vertex index list"))),
        };
        if let Err(vertex) = ok {
            return Err(Fail::FaceIndex {
                face: f,
                vertex,
                vertex_count: nv,
            });
        }
        faces.push(&poly);
    }
    Ok(Parsed {
        positions,
        colors,
        faces,
    })
}

/// Appends indices to `poly`, or returns the first one outside `0..nv`.
fn push_checked(poly: &mut Vec<u32>, indices: impl Iterator<Item = i64>, nv: usize) -> Result<(), i64> {
    for v in indices {
        if v < 0 || v as u64 >= nv as u64 {
            return Err(v);
        }
        poly.push(v as u32);
    }
    Ok(())
}

/// ply-rs errors span several lines (with the offending line quoted); keep them on one.
fn one_line(e: &io::Error) -> String {
    let s = e.to_string();
    let s: Vec<&str> = s.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    let s = s.join("; ");
    if s.len() > 300 {
        let mut end = 300;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}...", &s[..end])
    } else {
        s
    }
}

/// Checks what ply-rs-bw would choke on in the header: the magic line, and numbers in `element`
/// and `format` lines that do not fit in `u64` (its grammar unwraps the parse).
fn precheck_header(data: &[u8]) -> Result<(), Fail> {
    let magic_ok = data
        .strip_prefix(b"ply")
        .is_some_and(|r| r.first().is_some_and(|&b| matches!(b, b'\n' | b'\r' | b' ' | b'\t')));
    if !magic_ok {
        return Err(fail("does not start with the PLY magic line \"ply\""));
    }
    for line in data.split(|&b| b == b'\n') {
        let line = line.trim_ascii();
        if line == b"end_header" {
            return Ok(());
        }
        if line.starts_with(b"element") || line.starts_with(b"format") {
            for run in line.split(|b| !b.is_ascii_digit()).filter(|r| !r.is_empty()) {
                if super::lex::parse_u64(run).is_none() {
                    return Err(fail(format!(
                        "PLY header number {} is too large",
                        super::lex::show(run)
                    )));
                }
            }
        }
    }
    Err(fail("PLY header has no end_header line"))
}

/// Checks that the elements the header declares can fit in the `body_len` bytes after it, so the
/// parser never loops over a count that the input cannot back.
fn check_counts(header: &Header, body_len: usize) -> Result<(), Fail> {
    let mut need: u128 = 0;
    for (name, def) in &header.elements {
        let per = min_record_bytes(def, header.encoding).max(1);
        let this = def.count as u128 * per as u128;
        need += this;
        // +1: the last ascii record may lack its newline.
        if need > body_len as u128 + 1 {
            return Err(fail(format!(
                "header declares {} {name} elements (at least {this} bytes) but only {body_len} bytes follow the header",
                def.count
            )));
        }
    }
    Ok(())
}

/// The fewest bytes one record of `def` can take.
fn min_record_bytes(def: &ElementDef, encoding: Encoding) -> u64 {
    match encoding {
        // One line per record; a property needs at least one digit and a separator.
        Encoding::Ascii => 2 * def.properties.len() as u64,
        Encoding::BinaryBigEndian | Encoding::BinaryLittleEndian => def
            .properties
            .values()
            .map(|p| match &p.data_type {
                PropertyType::Scalar(s) => scalar_size(s),
                PropertyType::List(count, _) => scalar_size(count),
            })
            .sum(),
    }
}

fn scalar_size(s: &ScalarType) -> u64 {
    match s {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// An element whose data is read past and dropped.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

struct VertexRecord {
    xyz: [f64; 3],
    rgb: [u8; 3],
}

impl PropertyAccess for VertexRecord {
    fn new() -> Self {
        VertexRecord {
            xyz: [0.0; 3],
            rgb: [0; 3],
        }
    }

    fn set_property(&mut self, name: String, property: Property) {
        match name.as_str() {
            "x" => self.xyz[0] = scalar_f64(&property),
            "y" => self.xyz[1] = scalar_f64(&property),
            "z" => self.xyz[2] = scalar_f64(&property),
            "red" | "diffuse_red" => self.rgb[0] = color_u8(&property),
            "green" | "diffuse_green" => self.rgb[1] = color_u8(&property),
            "blue" | "diffuse_blue" => self.rgb[2] = color_u8(&property),
            _ => {}
        }
    }
}

struct FaceRecord {
    indices: Option<Property>,
}

impl PropertyAccess for FaceRecord {
    fn new() -> Self {
        FaceRecord { indices: None }
    }

    fn set_property(&mut self, name: String, property: Property) {
        if FACE_LISTS.contains(&name.as_str()) {
            self.indices = Some(property);
        }
    }
}

/// A scalar property as `f64`; lists (rejected by the header check) give NaN.
fn scalar_f64(p: &Property) -> f64 {
    match *p {
        Property::Char(v) => v.into(),
        Property::UChar(v) => v.into(),
        Property::Short(v) => v.into(),
        Property::UShort(v) => v.into(),
        Property::Int(v) => v.into(),
        Property::UInt(v) => v.into(),
        Property::Float(v) => v.into(),
        Property::Double(v) => v,
        _ => f64::NAN,
    }
}

/// A colour channel: integers as 0..255 (clamped), floating point as 0..1.
fn color_u8(p: &Property) -> u8 {
    let v = match *p {
        Property::Float(v) => f64::from(v) * 255.0,
        Property::Double(v) => v * 255.0,
        _ => scalar_f64(p),
    };
    // NaN clamps to NaN, which `as` turns into 0.
    v.round().clamp(0.0, 255.0) as u8
}

/// Writes `mesh` as binary little-endian PLY: `float x y z` (`double` if some coordinate is not
/// exactly representable as `f32`, so that nothing is lost), `uchar red green blue` when the mesh
/// has colours, and faces as `list uchar int vertex_indices`.
pub fn write_ply(mesh: &Mesh, out: &mut impl Write) -> io::Result<()> {
    check_mesh_for_writing(mesh)?;
    if mesh.positions.len() as u64 > i32::MAX as u64 + 1 {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "too many vertices for int PLY indices",
        ));
    }
    let double = !mesh.positions.iter().flatten().all(|&c| f64::from(c as f32) == c);
    let coord = if double { "double" } else { "float" };
    let mut w = io::BufWriter::new(out);
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment written by cde-sw\nelement vertex {}\n\
         property {coord} x\nproperty {coord} y\nproperty {coord} z\n",
        mesh.positions.len()
    )?;
    if mesh.colors.is_some() {
        w.write_all(b"property uchar red\nproperty uchar green\nproperty uchar blue\n")?;
    }
    write!(
        w,
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.triangles.len()
    )?;
    for (i, p) in mesh.positions.iter().enumerate() {
        for &c in p {
            if double {
                w.write_all(&c.to_le_bytes())?;
            } else {
                w.write_all(&(c as f32).to_le_bytes())?;
            }
        }
        if let Some(colors) = &mesh.colors {
            w.write_all(&colors[i])?;
        }
    }
    for t in &mesh.triangles {
        let mut rec = [3u8; 13];
        for (k, &v) in t.iter().enumerate() {
            rec[1 + 4 * k..5 + 4 * k].copy_from_slice(&(v as i32).to_le_bytes());
        }
        w.write_all(&rec)?;
    }
    w.flush()
}
