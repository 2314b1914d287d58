//! PLY: ascii, binary little endian and binary big endian, by a small hand-written reader.
//!
//! The header: the magic line `ply`, one `format ascii|binary_little_endian|binary_big_endian 1.0`
//! line, `comment` and `obj_info` lines, `element <name> <count>` lines each followed by its
//! `property <type> <name>` and `property list <count type> <item type> <name>` lines, and
//! `end_header`. Types: `char uchar short ushort int uint float double` and their sized names
//! (`int8 uint8 int16 uint16 int32 uint32 float32 float64`). Anything else in the header is an error.
//!
//! The `vertex` element needs scalar `x`, `y`, `z` (any numeric type); `red`, `green`, `blue` (or
//! `diffuse_red`, ...) give colours. The `face` element needs an integer list `vertex_indices` (or
//! `vertex_index`). Other elements and properties are read (and so checked) and ignored.
//!
//! The body holds exactly what the header declares:
//! - ascii: one record per line, with exactly one value per scalar property and, for a list, the
//!   count followed by exactly that many values; each value must parse as its property's type
//!   (`float` values are read as `f32`, like a binary file's). After the last record only
//!   whitespace may follow.
//! - binary: records back to back; after the last one nothing may follow except one line end
//!   (`\n` or `\r\n`), which some writers add.
//!
//! Counts in the header are checked against the bytes after it before anything is sized from them.

use std::io::{self, Write};

use super::lex;
use super::{check_mesh_for_writing, fail, FaceSink, Fail, Parsed, MAX_VERTICES};
use crate::mesh::Mesh;

const FACE_LISTS: [&str; 2] = ["vertex_indices", "vertex_index"];
const COLORS: [[&str; 2]; 3] = [
    ["red", "diffuse_red"],
    ["green", "diffuse_green"],
    ["blue", "diffuse_blue"],
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Encoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    fn from_name(tok: &[u8]) -> Option<Scalar> {
        Some(match tok {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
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

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }

    /// An ascii value of this type, as `f64` (exact for every type; `float` goes through `f32`).
    fn parse_ascii(self, tok: &[u8]) -> Option<f64> {
        let t = std::str::from_utf8(tok).ok()?;
        Some(match self {
            Scalar::I8 => t.parse::<i8>().ok()?.into(),
            Scalar::U8 => t.parse::<u8>().ok()?.into(),
            Scalar::I16 => t.parse::<i16>().ok()?.into(),
            Scalar::U16 => t.parse::<u16>().ok()?.into(),
            Scalar::I32 => t.parse::<i32>().ok()?.into(),
            Scalar::U32 => t.parse::<u32>().ok()?.into(),
            Scalar::F32 => t.parse::<f32>().ok()?.into(),
            Scalar::F64 => t.parse::<f64>().ok()?,
        })
    }

    /// A binary value of this type from exactly `self.size()` bytes.
    fn decode(self, b: &[u8], big_endian: bool) -> f64 {
        macro_rules! get {
            ($t:ty) => {{
                let a = b.try_into().expect("caller passes size() bytes");
                if big_endian {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }
            }};
        }
        match self {
            Scalar::I8 => (b[0] as i8).into(),
            Scalar::U8 => b[0].into(),
            Scalar::I16 => get!(i16).into(),
            Scalar::U16 => get!(u16).into(),
            Scalar::I32 => get!(i32).into(),
            Scalar::U32 => get!(u32).into(),
            Scalar::F32 => get!(f32).into(),
            Scalar::F64 => get!(f64),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct PropertyDef {
    name: String,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct ElementDef {
    name: String,
    count: u64,
    properties: Vec<PropertyDef>,
}

impl ElementDef {
    fn property(&self, name: &str) -> Option<(usize, &PropertyDef)> {
        self.properties.iter().enumerate().find(|(_, p)| p.name == name)
    }

    /// The fewest bytes one record can take.
    fn min_record_bytes(&self, encoding: Encoding) -> u64 {
        match encoding {
            // One line per record; a value needs at least one digit and a separator.
            Encoding::Ascii => 2 * self.properties.len() as u64,
            Encoding::BinaryBigEndian | Encoding::BinaryLittleEndian => self
                .properties
                .iter()
                .map(|p| match p.kind {
                    Kind::Scalar(s) => s.size() as u64,
                    Kind::List { count, .. } => count.size() as u64,
                })
                .sum(),
        }
    }
}

#[derive(Clone, Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<ElementDef>,
}

/// Checks the magic line at the start of `data`: `ply`, optional blanks, and a line end. Returns
/// the magic line's length, or `None` if `data` is a prefix of a valid magic line (more is needed).
pub(super) fn magic_len(data: &[u8]) -> Result<Option<usize>, Fail> {
    let bad = || fail("does not start with the PLY magic line \"ply\"");
    for (i, &b) in data.iter().enumerate() {
        match i {
            0..=2 if b != b"ply"[i] => return Err(bad()),
            0..=2 => {}
            _ => match b {
                b'\n' => return Ok(Some(i + 1)),
                b' ' | b'\t' | b'\r' => {}
                _ => return Err(bad()),
            },
        }
    }
    Ok(None)
}

/// Reads a PLY header one line at a time (the incremental reader feeds it as lines arrive).
#[derive(Debug, Default)]
pub(super) struct HeaderParser {
    /// Lines seen, the magic line included.
    lines: usize,
    encoding: Option<Encoding>,
    elements: Vec<ElementDef>,
    done: bool,
}

impl HeaderParser {
    /// Starts after the magic line.
    pub(super) fn new() -> Self {
        HeaderParser {
            lines: 1,
            ..Default::default()
        }
    }

    /// Whether `end_header` has been seen.
    pub(super) fn done(&self) -> bool {
        self.done
    }

    /// Whether the header declares an ascii body (known once the `format` line is read).
    pub(super) fn is_ascii(&self) -> bool {
        self.encoding == Some(Encoding::Ascii)
    }

    /// Parses one header line (without its `\n`).
    pub(super) fn line(&mut self, line: &[u8]) -> Result<(), Fail> {
        self.lines += 1;
        let n = self.lines;
        if self.done {
            return Err(fail(format!("line {n}: header line after end_header")));
        }
        if let Some(i) = super::first_binary(line) {
            return Err(fail(format!(
                "binary data in line {n} of the PLY header (byte {i} of the line)"
            )));
        }
        // Small: the keyword and at most 5 tokens are looked at.
        let mut toks = lex::tokens(line);
        let keyword = toks.next();
        let mut rest = [None; 5];
        let mut extra = 0;
        for t in toks {
            if extra < rest.len() {
                rest[extra] = Some(t);
            }
            extra += 1;
        }
        let bad = |what: &str| fail(format!("line {n} of the PLY header: {what}"));
        let exactly = |k: usize, what: &str| -> Result<(), Fail> {
            if extra == k {
                Ok(())
            } else {
                Err(bad(&format!("expected {what}")))
            }
        };
        match keyword {
            None => return Err(bad("empty line")),
            Some(b"comment" | b"obj_info") => {}
            Some(b"format") => {
                exactly(2, "format <ascii|binary_little_endian|binary_big_endian> 1.0")?;
                if self.encoding.is_some() {
                    return Err(bad("a second format line"));
                }
                let encoding = match rest[0].unwrap_or_default() {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::BinaryLittleEndian,
                    b"binary_big_endian" => Encoding::BinaryBigEndian,
                    other => return Err(bad(&format!("unknown format {:?}", lex::show(other)))),
                };
                let version = rest[1].unwrap_or_default();
                if version != b"1.0" {
                    return Err(Fail::Unsupported(format!(
                        "PLY version {:?} (only 1.0)",
                        lex::show(version)
                    )));
                }
                self.encoding = Some(encoding);
            }
            Some(b"element") => {
                exactly(2, "element <name> <count>")?;
                let name = rest[0].unwrap_or_default();
                let count = rest[1].unwrap_or_default();
                let count = lex::parse_u64(count).ok_or_else(|| {
                    if !count.is_empty() && count.iter().all(u8::is_ascii_digit) {
                        fail(format!("PLY header number {} is too large", lex::show(count)))
                    } else {
                        bad(&format!("bad element count {:?}", lex::show(count)))
                    }
                })?;
                let name = ident(name).ok_or_else(|| bad("bad element name"))?;
                if self.elements.iter().any(|e| e.name == name) {
                    return Err(bad(&format!("a second element {name:?}")));
                }
                self.elements.push(ElementDef {
                    name,
                    count,
                    properties: Vec::new(),
                });
            }
            Some(b"property") => {
                let element = self
                    .elements
                    .last_mut()
                    .ok_or_else(|| bad("property before any element"))?;
                let scalar = |t: Option<&[u8]>| {
                    let t = t.unwrap_or_default();
                    Scalar::from_name(t).ok_or_else(|| bad(&format!("unknown type {:?}", lex::show(t))))
                };
                let (kind, name) = if rest[0] == Some(b"list") {
                    exactly(4, "property list <count type> <item type> <name>")?;
                    let count = scalar(rest[1])?;
                    if count.is_float() {
                        return Err(bad("a list count must have an integer type"));
                    }
                    (
                        Kind::List {
                            count,
                            item: scalar(rest[2])?,
                        },
                        rest[3],
                    )
                } else {
                    exactly(2, "property <type> <name>")?;
                    (Kind::Scalar(scalar(rest[0])?), rest[1])
                };
                let name = ident(name.unwrap_or_default()).ok_or_else(|| bad("bad property name"))?;
                if element.property(&name).is_some() {
                    return Err(bad(&format!("a second property {name:?} in element {:?}", element.name)));
                }
                element.properties.push(PropertyDef { name, kind });
            }
            Some(b"end_header") => {
                exactly(0, "end_header alone")?;
                if self.encoding.is_none() {
                    return Err(fail("PLY header has no format line"));
                }
                self.done = true;
            }
            Some(b"ply") => return Err(bad("a second magic line")),
            Some(other) => return Err(bad(&format!("unknown keyword {:?}", lex::show(other)))),
        }
        Ok(())
    }

    fn finish(self) -> Result<Header, Fail> {
        match (self.done, self.encoding) {
            (true, Some(encoding)) => Ok(Header {
                encoding,
                elements: self.elements,
            }),
            _ => Err(fail("PLY header has no end_header line")),
        }
    }
}

/// A PLY name: printable ASCII without blanks.
fn ident(tok: &[u8]) -> Option<String> {
    (!tok.is_empty() && tok.iter().all(u8::is_ascii_graphic)).then(|| String::from_utf8_lossy(tok).into_owned())
}

/// The header and the offset of the body.
fn parse_header(data: &[u8]) -> Result<(Header, usize), Fail> {
    let mut at = magic_len(data)?.ok_or_else(|| fail("PLY header has no end_header line"))?;
    let mut parser = HeaderParser::new();
    while !parser.done() {
        let Some(len) = data[at..].iter().position(|&b| b == b'\n') else {
            // The last line has no line end: only an error can come of it.
            parser.line(&data[at..])?;
            return Err(fail("PLY header has no end_header line"));
        };
        parser.line(&data[at..at + len])?;
        at += len + 1;
    }
    Ok((parser.finish()?, at))
}

/// Checks that the elements the header declares can fit in the `body_len` bytes after it, so the
/// reader never loops over a count that the input cannot back.
fn check_counts(header: &Header, body_len: usize) -> Result<(), Fail> {
    let mut need: u128 = 0;
    for def in &header.elements {
        let per = def.min_record_bytes(header.encoding).max(1);
        let this = def.count as u128 * per as u128;
        need += this;
        // +1: the last ascii record may lack its newline.
        if need > body_len as u128 + 1 {
            return Err(fail(format!(
                "header declares {} {} elements (at least {this} bytes) but only {body_len} bytes follow the header",
                def.count, def.name
            )));
        }
    }
    Ok(())
}

/// What a property's values are used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Ignore,
    Coord(usize),
    Color(usize, bool),
    Indices,
}

/// Reads the body's values one at a time, in either encoding.
struct Body<'a> {
    data: &'a [u8],
    at: usize,
    encoding: Encoding,
    /// Ascii: the unread part of the current record's line, and the line's number in the file.
    line: &'a [u8],
    line_no: usize,
}

impl<'a> Body<'a> {
    /// Starts a record: ascii moves to the next line.
    fn begin(&mut self, element: &str, i: u64, count: u64) -> Result<(), Fail> {
        if self.encoding != Encoding::Ascii {
            return Ok(());
        }
        if self.at >= self.data.len() {
            return Err(fail(format!("file ends before {element} {i} of {count}")));
        }
        let rest = &self.data[self.at..];
        let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        self.line = &rest[..len];
        self.at += (len + 1).min(rest.len());
        self.line_no += 1;
        Ok(())
    }

    /// Ends a record: an ascii line must hold nothing more.
    fn end(&mut self, element: &str, i: u64) -> Result<(), Fail> {
        if self.encoding == Encoding::Ascii && self.line.iter().any(|b| !b.is_ascii_whitespace()) {
            return Err(fail(format!(
                "line {}: {element} {i} has more values than the header declares",
                self.line_no
            )));
        }
        Ok(())
    }

    fn value(&mut self, s: Scalar, element: &str, i: u64) -> Result<f64, Fail> {
        match self.encoding {
            Encoding::Ascii => {
                let start = self.line.iter().position(|b| !b.is_ascii_whitespace()).ok_or_else(|| {
                    fail(format!(
                        "line {}: {element} {i} has fewer values than the header declares",
                        self.line_no
                    ))
                })?;
                let line = &self.line[start..];
                let end = line.iter().position(|b| b.is_ascii_whitespace()).unwrap_or(line.len());
                let tok = &line[..end];
                self.line = &line[end..];
                s.parse_ascii(tok).ok_or_else(|| {
                    fail(format!(
                        "line {}: {element} {i}: bad {} value {:?}",
                        self.line_no,
                        s.name(),
                        lex::show(tok)
                    ))
                })
            }
            Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
                let n = s.size();
                let b = self
                    .data
                    .get(self.at..self.at + n)
                    .ok_or_else(|| fail(format!("file ends in {element} {i}")))?;
                self.at += n;
                Ok(s.decode(b, self.encoding == Encoding::BinaryBigEndian))
            }
        }
    }

    /// A list's count, checked against what is left of the input.
    fn list_count(&mut self, count: Scalar, item: Scalar, element: &str, i: u64) -> Result<u64, Fail> {
        let v = self.value(count, element, i)?;
        if v < 0.0 {
            return Err(fail(format!("{element} {i}: negative list length {v}")));
        }
        let n = v as u64;
        let left = match self.encoding {
            // Each ascii value takes at least 2 bytes of the line (a digit and a separator).
            Encoding::Ascii => (self.line.len() as u64).div_ceil(2),
            _ => (self.data.len() - self.at) as u64 / item.size() as u64,
        };
        if n > left {
            return Err(fail(format!(
                "{element} {i}: list of {n} values but the file ends sooner"
            )));
        }
        Ok(n)
    }

    /// Checks what follows the last record.
    fn finish(&self) -> Result<(), Fail> {
        let rest = &self.data[self.at.min(self.data.len())..];
        match self.encoding {
            Encoding::Ascii => match rest.iter().position(|b| !b.is_ascii_whitespace()) {
                None => Ok(()),
                Some(p) => {
                    let line = self.line_no + 1 + rest[..p].iter().filter(|&&b| b == b'\n').count();
                    Err(fail(format!(
                        "line {line}: data after the last element the header declares"
                    )))
                }
            },
            _ if rest.is_empty() || rest == b"\n" || rest == b"\r\n" => Ok(()),
            _ => Err(fail(format!(
                "{} bytes after the last element the header declares",
                rest.len()
            ))),
        }
    }
}

pub(super) fn read(data: &[u8]) -> Result<Parsed, Fail> {
    let (header, body_at) = parse_header(data)?;
    let body_len = data.len() - body_at;
    check_counts(&header, body_len)?;

    let vertex_def = header
        .elements
        .iter()
        .find(|e| e.name == "vertex")
        .ok_or_else(|| fail("PLY header has no vertex element"))?;
    for axis in ["x", "y", "z"] {
        match vertex_def.property(axis).map(|(_, p)| p.kind) {
            Some(Kind::Scalar(_)) => {}
            Some(Kind::List { .. }) => return Err(fail(format!("vertex property {axis} is a list"))),
            None => return Err(fail(format!("vertex element has no {axis} property"))),
        }
    }
    let nv = vertex_def.count;
    if nv > MAX_VERTICES {
        return Err(Fail::Unsupported(format!("{nv} vertices (at most {MAX_VERTICES})")));
    }
    // A colour channel: the first of its names that is a scalar property.
    let channels: Vec<Option<usize>> = COLORS
        .iter()
        .map(|names| {
            names.iter().find_map(|n| match vertex_def.property(n) {
                Some((k, p)) if matches!(p.kind, Kind::Scalar(_)) => Some(k),
                _ => None,
            })
        })
        .collect();
    let has_colors = channels.iter().all(Option::is_some);
    let mut roles: Vec<Vec<Role>> = Vec::with_capacity(header.elements.len());
    for def in &header.elements {
        let mut r = vec![Role::Ignore; def.properties.len()];
        match def.name.as_str() {
            "vertex" => {
                for (axis, name) in ["x", "y", "z"].iter().enumerate() {
                    r[def.property(name).expect("checked above").0] = Role::Coord(axis);
                }
                if has_colors {
                    for (c, k) in channels.iter().enumerate() {
                        let k = k.expect("has_colors");
                        let float = matches!(def.properties[k].kind, Kind::Scalar(s) if s.is_float());
                        r[k] = Role::Color(c, float);
                    }
                }
            }
            "face" => {
                let (k, p) = FACE_LISTS
                    .iter()
                    .find_map(|n| def.property(n))
                    .ok_or_else(|| fail("face element has no vertex_indices list"))?;
                match p.kind {
                    Kind::List { item, .. } if item.is_float() => {
                        return Err(fail("face vertex indices are floating-point"))
                    }
                    Kind::List { .. } => r[k] = Role::Indices,
                    Kind::Scalar(_) => return Err(fail("face element has no vertex_indices list")),
                }
            }
            _ => {}
        }
        roles.push(r);
    }

    // Sized by what the body can hold, not by the header alone (checked above anyway).
    let cap = |count: u64, def: &ElementDef| {
        count.min(body_len as u64 / def.min_record_bytes(header.encoding).max(1)) as usize
    };
    let mut positions: Vec<[f64; 3]> = Vec::with_capacity(cap(nv, vertex_def));
    let mut colors: Option<Vec<[u8; 3]>> = has_colors.then(|| Vec::with_capacity(cap(nv, vertex_def)));
    let mut faces = FaceSink::default();
    let mut poly: Vec<u32> = Vec::new();
    let mut body = Body {
        data: &data[body_at..],
        at: 0,
        encoding: header.encoding,
        line: &[],
        line_no: data[..body_at].iter().filter(|&&b| b == b'\n').count(),
    };

    for (def, roles) in header.elements.iter().zip(&roles) {
        let name = def.name.as_str();
        for i in 0..def.count {
            body.begin(name, i, def.count)?;
            let mut xyz = [0.0f64; 3];
            let mut rgb = [0u8; 3];
            for (p, &role) in def.properties.iter().zip(roles) {
                match p.kind {
                    Kind::Scalar(s) => {
                        let v = body.value(s, name, i)?;
                        match role {
                            Role::Coord(axis) => xyz[axis] = v,
                            Role::Color(c, float) => rgb[c] = color_u8(v, float),
                            _ => {}
                        }
                    }
                    Kind::List { count, item } => {
                        let n = body.list_count(count, item, name, i)?;
                        if role == Role::Indices {
                            poly.clear();
                            let face = faces.next_face();
                            for _ in 0..n {
                                let v = body.value(item, name, i)?;
                                if v < 0.0 || v >= nv as f64 {
                                    return Err(Fail::FaceIndex {
                                        face,
                                        vertex: v as i64,
                                        vertex_count: nv as usize,
                                    });
                                }
                                poly.push(v as u32);
                            }
                        } else {
                            for _ in 0..n {
                                body.value(item, name, i)?;
                            }
                        }
                    }
                }
            }
            body.end(name, i)?;
            match name {
                "vertex" => {
                    if !xyz.iter().all(|c| c.is_finite()) {
                        return Err(fail(format!("vertex {i} has a non-finite coordinate {xyz:?}")));
                    }
                    positions.push(xyz);
                    if let Some(c) = &mut colors {
                        c.push(rgb);
                    }
                }
                "face" => faces.push(&poly),
                _ => {}
            }
        }
    }
    body.finish()?;
    Ok(Parsed::new(positions, colors, faces))
}

/// A colour channel: integers as 0..255 (clamped), floating point as 0..1.
fn color_u8(v: f64, float: bool) -> u8 {
    let v = if float { v * 255.0 } else { v };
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn magic_line() {
        assert_eq!(magic_len(b"pl").unwrap(), None);
        assert_eq!(magic_len(b"ply").unwrap(), None);
        assert_eq!(magic_len(b"ply\nformat").unwrap(), Some(4));
        assert_eq!(magic_len(b"ply \r\n").unwrap(), Some(6));
        assert!(magic_len(b"plx").is_err());
        assert!(magic_len(b"ply x\n").is_err());
        assert!(magic_len(b"\nply\n").is_err());
    }

    #[test]
    fn header_lines() {
        let mut p = HeaderParser::new();
        p.line(b"format ascii 1.0\r").unwrap();
        assert!(p.is_ascii());
        p.line(b"comment anything \xe9 goes").unwrap();
        p.line(b"element vertex 3").unwrap();
        p.line(b"property float32 x").unwrap();
        p.line(b"property list uint8 int vertex_indices").unwrap();
        for bad in [
            &b"property float x"[..],
            b"property list float int q",
            b"property float y z",
            b"property quad y",
            b"element vertex 2",
            b"element e -1",
            b"format ascii 1.0",
            b"",
            b"vertex 3",
            b"comment \x00",
        ] {
            assert!(p.line(bad).is_err(), "{:?}", String::from_utf8_lossy(bad));
        }
        assert!(!p.done());
        p.line(b"end_header").unwrap();
        assert!(p.done());
        assert!(p.line(b"comment late").is_err());
    }
}
