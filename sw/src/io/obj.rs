//! Wavefront OBJ, ascii: `v` and `f` statements; everything else (`vt`, `vn`, groups, materials,
//! lines, points, free-form geometry) is ignored.
//!
//! This is a small hand-written parser rather than `tobj`, because `tobj` 4 (a) renumbers
//! positions per object/group/material in order of first use, which drops unreferenced vertices
//! and duplicates vertices shared between groups, so the file's `v` indices are lost, and
//! (b) parses coordinates as `f32` unless its `use_f64` feature is on. Here a vertex is a `v`
//! record: the `n`-th `v` line is vertex `n - 1`, whatever `vt`/`vn` the faces pair it with.
//!
//! Faces: each corner is `v`, `v/vt`, `v//vn` or `v/vt/vn`; only `v` is used. Positive indices
//! count from 1, negative ones back from the latest `v` line (resolved where the face appears).
//! Positive indices may refer to vertices defined later in the file. `v x y z w` ignores `w`;
//! `v x y z r g b` gives a colour (0..1, or 0..255 if any component in the file exceeds 1), used
//! only when every vertex has one.

use std::io::{self, Write};

use super::lex;
use super::{check_finite, check_mesh_for_writing, fail, FaceSink, Fail, Parsed, MAX_VERTICES};
use crate::mesh::Mesh;

pub(super) fn read(data: &[u8]) -> Result<Parsed, Fail> {
    let mut positions: Vec<[f64; 3]> = Vec::new();
    // Raw colours while every vertex so far has had one.
    let mut colors: Option<Vec<[f64; 3]>> = Some(Vec::new());
    let mut faces = FaceSink::default();
    let mut poly: Vec<u32> = Vec::new();
    // Faces with forward references: (face, largest 1-based index), checked at the end.
    let mut forward: Vec<(usize, u64)> = Vec::new();

    for (line_no, line) in lex::lines(data) {
        let mut toks = lex::tokens(lex::strip_comment(line));
        match toks.next() {
            Some(b"v") => {
                let mut p = [0.0; 3];
                for (k, c) in p.iter_mut().enumerate() {
                    let tok = toks
                        .next()
                        .ok_or_else(|| fail(format!("line {line_no}: vertex has fewer than 3 coordinates")))?;
                    *c = lex::parse_f64(tok).ok_or_else(|| {
                        fail(format!(
                            "line {line_no}: bad vertex coordinate {k}: {:?}",
                            lex::show(tok)
                        ))
                    })?;
                }
                positions.push(p);
                let extra: [Option<&[u8]>; 3] = [toks.next(), toks.next(), toks.next()];
                if let Some(c) = &mut colors {
                    match extra {
                        [Some(r), Some(g), Some(b)] => {
                            match (lex::parse_f64(r), lex::parse_f64(g), lex::parse_f64(b)) {
                                (Some(r), Some(g), Some(b)) => c.push([r, g, b]),
                                _ => return Err(fail(format!("line {line_no}: bad vertex colour"))),
                            }
                        }
                        _ => colors = None,
                    }
                }
            }
            Some(b"f") => {
                let face = faces.next_face();
                let nv = positions.len();
                poly.clear();
                let mut max_forward = 0u64;
                for corner in toks {
                    let v_tok = corner.split(|&b| b == b'/').next().unwrap_or(corner);
                    let v = lex::parse_i64(v_tok).ok_or_else(|| {
                        fail(format!(
                            "line {line_no}: face {face}: bad corner {:?}",
                            lex::show(corner)
                        ))
                    })?;
                    let index = match v {
                        0 => {
                            return Err(fail(format!(
                                "line {line_no}: face {face} has vertex index 0 (OBJ counts from 1)"
                            )))
                        }
                        v if v > 0 => {
                            let i = v as u64 - 1;
                            if i >= MAX_VERTICES {
                                return Err(Fail::FaceIndex {
                                    face,
                                    vertex: v,
                                    vertex_count: nv,
                                });
                            }
                            if i >= nv as u64 {
                                max_forward = max_forward.max(v as u64);
                            }
                            i
                        }
                        v => match (nv as i64).checked_add(v) {
                            Some(i) if i >= 0 => i as u64,
                            _ => {
                                return Err(Fail::FaceIndex {
                                    face,
                                    vertex: v,
                                    vertex_count: nv,
                                })
                            }
                        },
                    };
                    poly.push(index as u32);
                }
                if max_forward > 0 {
                    forward.push((face, max_forward));
                }
                faces.push(&poly);
            }
            _ => {}
        }
    }

    let nv = positions.len();
    if nv as u64 > MAX_VERTICES {
        return Err(Fail::Unsupported(format!("{nv} vertices (at most {MAX_VERTICES})")));
    }
    if let Some(&(face, v)) = forward.iter().find(|&&(_, v)| v > nv as u64) {
        return Err(Fail::FaceIndex {
            face,
            vertex: v as i64,
            vertex_count: nv,
        });
    }
    check_finite(&positions)?;
    let colors = colors.filter(|c| !c.is_empty()).map(|c| {
        let max = c.iter().flatten().fold(0.0f64, |m, &v| m.max(v));
        let scale = if max > 1.0 { 1.0 } else { 255.0 };
        c.iter()
            .map(|rgb| rgb.map(|v| (v * scale).round().clamp(0.0, 255.0) as u8))
            .collect()
    });
    Ok(Parsed {
        positions,
        colors,
        faces,
    })
}

/// Writes `mesh` as ascii OBJ: `v x y z` (with `r g b` in 0..1 when the mesh has colours) using
/// Rust's shortest round-trip formatting of `f64`, then `f a b c` with 1-based indices.
pub fn write_obj(mesh: &Mesh, out: &mut impl Write) -> io::Result<()> {
    check_mesh_for_writing(mesh)?;
    let mut w = io::BufWriter::new(out);
    writeln!(
        w,
        "# written by cde-sw: {} vertices, {} triangles",
        mesh.positions.len(),
        mesh.triangles.len()
    )?;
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
        writeln!(
            w,
            "f {} {} {}",
            u64::from(t[0]) + 1,
            u64::from(t[1]) + 1,
            u64::from(t[2]) + 1
        )?;
    }
    w.flush()
}
