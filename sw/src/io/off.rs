//! OFF (Geomview Object File Format), ascii.
//!
//! Accepted: a header keyword `OFF` with the optional prefixes `ST`, `C` and `N` (`COFF`, `NOFF`,
//! `CNOFF`, `STOFF`, ...), or no keyword at all; the counts `vertices faces [edges]` on the
//! keyword's line or a later one (the edge count, if any, on the face count's line, and nothing
//! else after it); `#` comments anywhere. Each vertex is `x y z`, then normals if `N`, then on the
//! same line a colour if `C` (3 or 4 values, integers 0..255 or floats 0..1; a vertex without one
//! drops the colours) and texture coordinates if `ST` (2 values); nothing else. Each face is a
//! corner count, that many indices from 0, and optionally a colour on the same line (1, 3 or 4
//! values), which is ignored. After the last face only comments and blanks may follow. Not
//! supported: `4OFF`, `nOFF`, `OFF BINARY`. A leading UTF-8 byte order mark is skipped.

use super::lex::{self, Cursor};
use super::{check_finite, fail, FaceSink, Fail, Parsed, MAX_VERTICES};

pub(super) fn read(data: &[u8]) -> Result<Parsed, Fail> {
    let data = data.strip_prefix(b"\xef\xbb\xbf").unwrap_or(data);
    let mut cur = Cursor::new(data);
    let first = cur.next_token().ok_or_else(|| fail("empty file"))?;

    let keyword = parse_keyword(first);
    let (has_normals, has_colors, has_texture, first_count) = match keyword {
        Some(Keyword { four_d: true, .. }) => return Err(Fail::Unsupported("4OFF (4D vertices)".into())),
        Some(Keyword { n_dim: true, .. }) => return Err(Fail::Unsupported("nOFF (n-dimensional vertices)".into())),
        Some(k) => (k.normals, k.colors, k.texture, None),
        // No keyword: the file starts with the counts.
        None if lex::parse_u64(first).is_some() => (false, false, false, Some(first)),
        None => return Err(fail(format!("does not start with an OFF header (found {:?})", lex::show(first)))),
    };

    let (nv, nf) = read_counts(&mut cur, first_count)?;
    let (nv, nf) = (nv as usize, usize::try_from(nf).unwrap_or(usize::MAX));
    let (positions, colors) = read_vertices(&mut cur, nv, has_normals, has_colors, has_texture, data.len())?;
    check_finite(&positions)?;
    let faces = read_faces(&mut cur, nv, nf, data.len())?;
    if let Some(tok) = cur.next_token() {
        return Err(fail(format!(
            "line {}: unexpected {:?} after the last face (the header declares {nv} vertices and {nf} faces)",
            cur.line_no(),
            lex::show(tok)
        )));
    }
    Ok(Parsed::new(positions, colors, faces))
}

/// The vertex and face counts (the first of them already read when the file has no keyword) and the
/// optional edge count, which must end the line.
fn read_counts(cur: &mut Cursor, first_count: Option<&[u8]>) -> Result<(u64, u64), Fail> {
    let count = |cur: &mut Cursor, tok: Option<&[u8]>, what: &str| -> Result<u64, Fail> {
        let tok = match tok {
            Some(t) => t,
            None => cur.next_token().ok_or_else(|| fail(format!("file ends before the {what} count")))?,
        };
        if tok.eq_ignore_ascii_case(b"BINARY") {
            return Err(Fail::Unsupported("binary OFF".into()));
        }
        lex::parse_u64(tok)
            .ok_or_else(|| fail(format!("line {}: bad {what} count {:?}", cur.line_no(), lex::show(tok))))
    };
    let nv = count(cur, first_count, "vertex")?;
    let nf = count(cur, None, "face")?;
    // The edge count is optional in practice; it is only taken from the face count's line.
    if let Some(tok) = cur.next_on_line() {
        if lex::parse_u64(tok).is_none() {
            return Err(fail(format!("line {}: bad edge count {:?}", cur.line_no(), lex::show(tok))));
        }
    }
    if let Some(tok) = cur.next_on_line() {
        return Err(fail(format!("line {}: unexpected {:?} after the counts", cur.line_no(), lex::show(tok))));
    }
    if nv > MAX_VERTICES {
        return Err(Fail::Unsupported(format!("{nv} vertices (at most {MAX_VERTICES})")));
    }
    Ok((nv, nf))
}

/// Per-vertex colours, when every vertex has one.
type Colors = Option<Vec<[u8; 3]>>;

/// The vertex records: coordinates, normals if `has_normals`, a colour if `has_colors` and texture
/// coordinates if `has_texture`; `data_len` bounds the allocation.
fn read_vertices(
    cur: &mut Cursor,
    nv: usize,
    has_normals: bool,
    has_colors: bool,
    has_texture: bool,
    data_len: usize,
) -> Result<(Vec<[f64; 3]>, Colors), Fail> {
    // A vertex takes at least 6 bytes ("0 0 0\n"), a face at least 2 ("0\n").
    let mut positions = Vec::with_capacity(nv.min(data_len / 6));
    let mut colors: Option<Vec<[u8; 3]>> = has_colors.then(|| Vec::with_capacity(nv.min(data_len / 6)));
    let coords = if has_normals { 6 } else { 3 };
    let texture = if has_texture { 2 } else { 0 };
    let mut xyz = [0.0; 6];
    let mut rest: Vec<&[u8]> = Vec::with_capacity(8);
    for i in 0..nv {
        for (k, slot) in xyz[..coords].iter_mut().enumerate() {
            let tok = cur.next_token().ok_or_else(|| fail(format!("file ends in vertex {i} of {nv}")))?;
            *slot = lex::parse_f64(tok).ok_or_else(|| {
                fail(format!("line {}: vertex {i}: bad number {:?} (value {k})", cur.line_no(), lex::show(tok)))
            })?;
        }
        positions.push([xyz[0], xyz[1], xyz[2]]);
        rest_of_line(cur, &mut rest);
        let colour_len = rest.len().wrapping_sub(texture);
        let allowed = matches!((has_colors, colour_len), (_, 0) | (true, 3 | 4));
        if !allowed || rest.len() < texture {
            let expected = match (has_colors, has_texture) {
                (false, false) => "nothing",
                (true, false) => "a colour (3 or 4 values)",
                (false, true) => "texture coordinates (2 values)",
                (true, true) => "a colour (3 or 4 values) and texture coordinates (2 values)",
            };
            return Err(fail(format!(
                "line {}: vertex {i} has {} values after its coordinates (expected {expected})",
                cur.line_no(),
                rest.len()
            )));
        }
        if let Some(t) = rest.iter().find(|t| lex::parse_f64(t).is_none()) {
            return Err(fail(format!("line {}: vertex {i}: bad number {:?}", cur.line_no(), lex::show(t))));
        }
        if let Some(c) = &mut colors {
            match colour_len {
                // A vertex without a colour: keep none rather than guess.
                0 => colors = None,
                _ => c.push(parse_color(&rest[..3])),
            }
        }
    }
    Ok((positions, colors))
}

/// The face records, each a corner count, that many indices and an optional (ignored) colour.
fn read_faces(cur: &mut Cursor, nv: usize, nf: usize, data_len: usize) -> Result<FaceSink, Fail> {
    let mut faces = FaceSink::with_capacity(nf.min(data_len / 8));
    let mut poly: Vec<u32> = Vec::new();
    let mut rest: Vec<&[u8]> = Vec::with_capacity(8);
    for f in 0..nf {
        let tok = cur.next_token().ok_or_else(|| fail(format!("file ends before face {f} of {nf}")))?;
        let corners = lex::parse_u64(tok)
            .ok_or_else(|| fail(format!("line {}: face {f}: bad corner count {:?}", cur.line_no(), lex::show(tok))))?;
        poly.clear();
        for _ in 0..corners {
            let tok = cur.next_token().ok_or_else(|| fail(format!("file ends in face {f} of {nf}")))?;
            let v = lex::parse_i64(tok).ok_or_else(|| {
                fail(format!("line {}: face {f}: bad vertex index {:?}", cur.line_no(), lex::show(tok)))
            })?;
            if v < 0 || v as u64 >= nv as u64 {
                return Err(Fail::FaceIndex { face: f, vertex: v, vertex_count: nv });
            }
            poly.push(v as u32);
        }
        faces.push(&poly);
        // Per-face colour, if any: a colour map index, RGB or RGBA.
        rest_of_line(cur, &mut rest);
        if !matches!(rest.len(), 0 | 1 | 3 | 4) || rest.iter().any(|t| lex::parse_f64(t).is_none()) {
            return Err(fail(format!(
                "line {}: face {f} has {} unexpected values after its {corners} corners (a face colour has 1, 3 or 4 numbers)",
                cur.line_no(),
                rest.len()
            )));
        }
    }
    Ok(faces)
}

/// The tokens left on the current line (at most 8 are kept; the count goes on to 9 for more).
fn rest_of_line<'a>(cur: &mut Cursor<'a>, out: &mut Vec<&'a [u8]>) {
    out.clear();
    while let Some(t) = cur.next_on_line() {
        if out.len() > 8 {
            cur.skip_line();
            break;
        }
        out.push(t);
    }
}

#[derive(Debug, Default, PartialEq)]
struct Keyword {
    texture: bool,
    colors: bool,
    normals: bool,
    four_d: bool,
    n_dim: bool,
}

/// Whether an OFF file may start with `tok`: a keyword (supported or not) or the vertex count.
pub(super) fn is_header_token(tok: &[u8]) -> bool {
    parse_keyword(tok).is_some() || lex::parse_u64(tok).is_some()
}

/// Parses `[ST][C][N][4][n]OFF`.
fn parse_keyword(tok: &[u8]) -> Option<Keyword> {
    let mut rest = tok.strip_suffix(b"OFF")?;
    let mut k = Keyword::default();
    let mut take = |prefix: &[u8], flag: &mut bool| {
        if let Some(r) = rest.strip_prefix(prefix) {
            rest = r;
            *flag = true;
        }
    };
    take(b"ST", &mut k.texture);
    take(b"C", &mut k.colors);
    take(b"N", &mut k.normals);
    take(b"4", &mut k.four_d);
    take(b"n", &mut k.n_dim);
    rest.is_empty().then_some(k)
}

/// A vertex colour from 3 numbers (an alpha after them is ignored): integers 0..255 or, when any
/// of them has a `.` or an exponent, floats 0..1.
fn parse_color(toks: &[&[u8]]) -> [u8; 3] {
    let float = toks.iter().any(|t| t.iter().any(|b| matches!(b, b'.' | b'e' | b'E')));
    let mut rgb = [0u8; 3];
    for (c, t) in rgb.iter_mut().zip(toks) {
        let v = lex::parse_f64(t).unwrap_or(0.0);
        let v = if float { v * 255.0 } else { v };
        *c = v.round().clamp(0.0, 255.0) as u8;
    }
    rgb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keywords() {
        assert_eq!(parse_keyword(b"OFF"), Some(Keyword::default()));
        assert_eq!(parse_keyword(b"COFF"), Some(Keyword { colors: true, ..Default::default() }));
        assert_eq!(
            parse_keyword(b"STCNOFF"),
            Some(Keyword { texture: true, colors: true, normals: true, ..Default::default() })
        );
        assert_eq!(parse_keyword(b"NCOFF"), None);
        assert_eq!(parse_keyword(b"OF"), None);
        assert_eq!(parse_keyword(b"XOFF"), None);
    }
}
