//! The PLY body: records back to back as the header declares them, read one value at a time in either
//! encoding (ascii lines or binary little/big endian), into the mesh's positions, colours and faces.

use super::super::lex;
use super::super::{fail, FaceSink, Fail, Parsed, MAX_VERTICES};
use super::header::{check_counts, parse_header};
use super::{ElementDef, Encoding, Header, Kind, Scalar};

const FACE_LISTS: [&str; 2] = ["vertex_indices", "vertex_index"];
const COLORS: [[&str; 2]; 3] = [["red", "diffuse_red"], ["green", "diffuse_green"], ["blue", "diffuse_blue"]];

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
            return Err(fail(format!("line {}: {element} {i} has more values than the header declares", self.line_no)));
        }
        Ok(())
    }

    fn value(&mut self, s: Scalar, element: &str, i: u64) -> Result<f64, Fail> {
        match self.encoding {
            Encoding::Ascii => {
                let start = self.line.iter().position(|b| !b.is_ascii_whitespace()).ok_or_else(|| {
                    fail(format!("line {}: {element} {i} has fewer values than the header declares", self.line_no))
                })?;
                let line = &self.line[start..];
                let end = line.iter().position(|b| b.is_ascii_whitespace()).unwrap_or(line.len());
                let tok = &line[..end];
                self.line = &line[end..];
                s.parse_ascii(tok).ok_or_else(|| {
                    fail(format!("line {}: {element} {i}: bad {} value {:?}", self.line_no, s.name(), lex::show(tok)))
                })
            }
            Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
                let n = s.size();
                let b =
                    self.data.get(self.at..self.at + n).ok_or_else(|| fail(format!("file ends in {element} {i}")))?;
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
            return Err(fail(format!("{element} {i}: list of {n} values but the file ends sooner")));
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
                    Err(fail(format!("line {line}: data after the last element the header declares")))
                }
            },
            _ if rest.is_empty() || rest == b"\n" || rest == b"\r\n" => Ok(()),
            _ => Err(fail(format!("{} bytes after the last element the header declares", rest.len()))),
        }
    }
}

/// Reads a whole PLY file (header and body).
pub(in crate::io) fn read(data: &[u8]) -> Result<Parsed, Fail> {
    let (header, body_at) = parse_header(data)?;
    let body_len = data.len() - body_at;
    check_counts(&header, body_len)?;

    let vertex_def =
        header.elements.iter().find(|e| e.name == "vertex").ok_or_else(|| fail("PLY header has no vertex element"))?;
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
    let (roles, has_colors) = roles(&header, vertex_def)?;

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
            let mut record = Record { xyz: [0.0; 3], rgb: [0; 3], poly: &mut poly };
            body.record(def, roles, i, nv, &mut faces, &mut record)?;
            let (xyz, rgb) = (record.xyz, record.rgb);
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

/// What each property of each element is used for, and whether the vertices have colours.
fn roles(header: &Header, vertex_def: &ElementDef) -> Result<(Vec<Vec<Role>>, bool), Fail> {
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
    Ok((roles, has_colors))
}

/// The values of one record that the mesh keeps.
struct Record<'p> {
    xyz: [f64; 3],
    rgb: [u8; 3],
    /// A face's vertex indices (the buffer is reused from record to record).
    poly: &'p mut Vec<u32>,
}

impl Body<'_> {
    /// Reads the values of record `i` of element `def` (between [`Self::begin`] and [`Self::end`]).
    fn record(
        &mut self,
        def: &ElementDef,
        roles: &[Role],
        i: u64,
        nv: u64,
        faces: &mut FaceSink,
        rec: &mut Record<'_>,
    ) -> Result<(), Fail> {
        let name = def.name.as_str();
        for (p, &role) in def.properties.iter().zip(roles) {
            match p.kind {
                Kind::Scalar(s) => {
                    let v = self.value(s, name, i)?;
                    match role {
                        Role::Coord(axis) => rec.xyz[axis] = v,
                        Role::Color(c, float) => rec.rgb[c] = color_u8(v, float),
                        _ => {}
                    }
                }
                Kind::List { count, item } => {
                    let n = self.list_count(count, item, name, i)?;
                    if role == Role::Indices {
                        rec.poly.clear();
                        let face = faces.next_face();
                        for _ in 0..n {
                            let v = self.value(item, name, i)?;
                            if v < 0.0 || v >= nv as f64 {
                                return Err(Fail::FaceIndex { face, vertex: v as i64, vertex_count: nv as usize });
                            }
                            rec.poly.push(v as u32);
                        }
                    } else {
                        for _ in 0..n {
                            self.value(item, name, i)?;
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// A colour channel: integers as 0..255 (clamped), floating point as 0..1.
fn color_u8(v: f64, float: bool) -> u8 {
    let v = if float { v * 255.0 } else { v };
    // NaN clamps to NaN, which `as` turns into 0.
    v.round().clamp(0.0, 255.0) as u8
}
