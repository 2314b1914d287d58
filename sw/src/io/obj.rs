//! Wavefront OBJ, ascii: `v` and `f` statements are read; the specification's other statements
//! (`vt`, `vn`, groups, materials, lines, points, free-form geometry, ...) are skipped, and so are
//! unknown statements, which are counted ([`super::LoadedMesh::statements_skipped`]). Binary data
//! is an error (the incremental reader checks that before this parser runs).
//!
//! This is a small hand-written parser rather than `tobj`, because `tobj` 4 (a) renumbers
//! positions per object/group/material in order of first use, which drops unreferenced vertices
//! and duplicates vertices shared between groups, so the file's `v` indices are lost, and
//! (b) parses coordinates as `f32` unless its `use_f64` feature is on. Here a vertex is a `v`
//! record: the `n`-th `v` line is vertex `n - 1`, whatever `vt`/`vn` the faces pair it with.
//!
//! Vertices: `v x y z`, `v x y z w` (`w` ignored) or `v x y z r g b` (a colour, 0..1, or 0..255 if
//! any component in the file exceeds 1, used only when every vertex has one); any other number of
//! values is an error.
//!
//! Faces: each corner is `v`, `v/vt`, `v//vn` or `v/vt/vn` with integers (anything else, such as
//! `1/` or `2/x/`, is an error); only `v` is used. Positive indices count from 1, negative ones
//! back from the latest `v` line (resolved where the face appears). Positive indices may refer to
//! vertices defined later in the file. A leading UTF-8 byte order mark is skipped.

use std::io::{self, Write};

use super::lex;
use super::{check_finite, check_mesh_for_writing, fail, FaceSink, Fail, Parsed, MAX_VERTICES};
use crate::mesh::Mesh;

/// Statements of the OBJ specification that this reader does not use; they are skipped without
/// being counted. Any other keyword is an unknown statement: skipped and counted.
const IGNORED: &[&[u8]] = &[
    b"vt",
    b"vn",
    b"vp",
    b"g",
    b"o",
    b"s",
    b"mg",
    b"usemtl",
    b"mtllib",
    b"l",
    b"p",
    b"cstype",
    b"deg",
    b"bmat",
    b"step",
    b"curv",
    b"curv2",
    b"surf",
    b"parm",
    b"trim",
    b"hole",
    b"scrv",
    b"sp",
    b"end",
    b"con",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"lod",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
    b"maplib",
    b"usemap",
    b"call",
    b"csh",
];

pub(super) fn read(data: &[u8]) -> Result<Parsed, Fail> {
    let data = data.strip_prefix(b"\xef\xbb\xbf").unwrap_or(data);
    let mut positions: Vec<[f64; 3]> = Vec::new();
    // Raw colours while every vertex so far has had one.
    let mut colors: Option<Vec<[f64; 3]>> = Some(Vec::new());
    let mut faces = FaceSink::default();
    let mut poly: Vec<u32> = Vec::new();
    // Faces with forward references: (face, largest 1-based index), checked at the end.
    let mut forward: Vec<(usize, u64)> = Vec::new();
    let mut statements_skipped = 0usize;
    let mut first_skipped: Option<(usize, String)> = None;

    for (line_no, line) in lex::lines(data) {
        let mut toks = lex::tokens(lex::strip_comment(line));
        match toks.next() {
            Some(b"v") => {
                let (vals, n) = vertex_values(toks, line_no)?;
                positions.push([vals[0], vals[1], vals[2]]);
                if let Some(c) = &mut colors {
                    match n {
                        6 => c.push([vals[3], vals[4], vals[5]]),
                        _ => colors = None,
                    }
                }
            }
            Some(b"f") => {
                let face = faces.next_face();
                let nv = positions.len();
                let max_forward = face_corners(toks, line_no, face, nv, &mut poly)?;
                if max_forward > 0 {
                    forward.push((face, max_forward));
                }
                faces.push(&poly);
            }
            Some(k) if IGNORED.contains(&k) => {}
            Some(k) => {
                statements_skipped += 1;
                if first_skipped.is_none() {
                    first_skipped = Some((line_no, lex::show(k)));
                }
            }
            None => {}
        }
    }

    let nv = positions.len();
    if nv as u64 > MAX_VERTICES {
        return Err(Fail::Unsupported(format!("{nv} vertices (at most {MAX_VERTICES})")));
    }
    if let Some(&(face, v)) = forward.iter().find(|&&(_, v)| v > nv as u64) {
        return Err(Fail::FaceIndex { face, vertex: v as i64, vertex_count: nv });
    }
    check_finite(&positions)?;
    let colors = colors.filter(|c| !c.is_empty()).map(|c| {
        let max = c.iter().flatten().fold(0.0f64, |m, &v| m.max(v));
        let scale = if max > 1.0 { 1.0 } else { 255.0 };
        c.iter().map(|rgb| rgb.map(|v| (v * scale).round().clamp(0.0, 255.0) as u8)).collect()
    });
    Ok(Parsed { statements_skipped, first_skipped, ..Parsed::new(positions, colors, faces) })
}

/// The values of a `v` statement (at most 6 kept) and how many there are, checked: x y z, x y z w or
/// x y z r g b.
fn vertex_values<'a>(toks: impl Iterator<Item = &'a [u8]>, line_no: usize) -> Result<([f64; 6], usize), Fail> {
    let mut vals = [0.0f64; 6];
    let mut n = 0usize;
    for tok in toks {
        if n < vals.len() {
            vals[n] = lex::parse_f64(tok)
                .ok_or_else(|| fail(format!("line {line_no}: bad vertex coordinate {n}: {:?}", lex::show(tok))))?;
        }
        n += 1;
    }
    match n {
        0..=2 => return Err(fail(format!("line {line_no}: vertex has fewer than 3 coordinates"))),
        3 | 4 | 6 => {}
        _ => {
            return Err(fail(format!("line {line_no}: vertex has {n} values (expected x y z, x y z w or x y z r g b)")))
        }
    }
    Ok((vals, n))
}

/// The corners of an `f` statement (face `face`, `nv` vertices so far) into `poly`, as 0-based indices;
/// returns the largest 1-based forward reference (0 when none), checked once all vertices are read.
fn face_corners<'a>(
    toks: impl Iterator<Item = &'a [u8]>,
    line_no: usize,
    face: usize,
    nv: usize,
    poly: &mut Vec<u32>,
) -> Result<u64, Fail> {
    poly.clear();
    let mut max_forward = 0u64;
    for corner in toks {
        let bad = || {
            fail(format!(
                "line {line_no}: face {face}: bad corner {:?} (expected v, v/vt, v//vn or v/vt/vn)",
                lex::show(corner)
            ))
        };
        let v = parse_corner(corner).ok_or_else(bad)?;
        let index = match v {
            0 => return Err(fail(format!("line {line_no}: face {face} has vertex index 0 (OBJ counts from 1)"))),
            v if v > 0 => {
                let i = v as u64 - 1;
                if i >= MAX_VERTICES {
                    return Err(Fail::FaceIndex { face, vertex: v, vertex_count: nv });
                }
                if i >= nv as u64 {
                    max_forward = max_forward.max(v as u64);
                }
                i
            }
            v => match (nv as i64).checked_add(v) {
                Some(i) if i >= 0 => i as u64,
                _ => return Err(Fail::FaceIndex { face, vertex: v, vertex_count: nv }),
            },
        };
        poly.push(index as u32);
    }
    Ok(max_forward)
}

/// The vertex index of a face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`, every part an integer.
fn parse_corner(corner: &[u8]) -> Option<i64> {
    let mut parts = corner.split(|&b| b == b'/');
    let v = lex::parse_i64(parts.next()?)?;
    match (parts.next(), parts.next(), parts.next()) {
        (None, None, None) => {}
        (Some(vt), None, None) => {
            lex::parse_i64(vt)?;
        }
        (Some(vt), Some(vn), None) => {
            if !vt.is_empty() {
                lex::parse_i64(vt)?;
            }
            lex::parse_i64(vn)?;
        }
        _ => return None,
    }
    Some(v)
}

/// Writes `mesh` as ascii OBJ: `v x y z` (with `r g b` in 0..1 when the mesh has colours) using
/// Rust's shortest round-trip formatting of `f64`, then `f a b c` with 1-based indices.
pub fn write_obj(mesh: &Mesh, out: &mut impl Write) -> io::Result<()> {
    check_mesh_for_writing(mesh)?;
    let mut w = io::BufWriter::new(out);
    writeln!(w, "# written by cde-sw: {} vertices, {} triangles", mesh.positions.len(), mesh.triangles.len())?;
    match &mesh.colors {
        Some(colors) => {
            for (p, c) in mesh.positions.iter().zip(colors) {
                let [r, g, b] = c.map(|v| f64::from(v) / 255.0);
                writeln!(w, "v {} {} {} {r} {g} {b}", p[0], p[1], p[2])?;
            }
        }
        None => {
            for p in &mesh.positions {
                writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
            }
        }
    }
    for t in &mesh.triangles {
        writeln!(w, "f {} {} {}", u64::from(t[0]) + 1, u64::from(t[1]) + 1, u64::from(t[2]) + 1)?;
    }
    w.flush()
}
