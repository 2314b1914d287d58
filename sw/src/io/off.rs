//! OFF (Geomview Object File Format), ascii.
//!
//! Accepted: a header keyword `OFF` with the optional prefixes `ST`, `C` and `N` (`COFF`, `NOFF`,
//! `CNOFF`, `STOFF`, ...), or no keyword at all; the counts `vertices faces [edges]` on the
//! keyword's line or a later one; `#` comments anywhere. Each vertex is `x y z`, then normals if
//! `N`, then a colour if `C` (3 or 4 values, integers 0..255 or floats 0..1); anything else on a
//! vertex line is ignored. Each face is a corner count, that many indices from 0, and optionally a
//! colour on the same line, which is ignored. Not supported: `4OFF`, `nOFF`, `OFF BINARY`.

use super::lex::{self, Cursor};
use super::{check_finite, fail, FaceSink, Fail, Parsed, MAX_VERTICES};

pub(super) fn read(data: &[u8]) -> Result<Parsed, Fail> {
    let mut cur = Cursor::new(data);
    let first = cur.next_token().ok_or_else(|| fail("empty file"))?;

    let keyword = parse_keyword(first);
    let (has_normals, has_colors, first_count) = match keyword {
        Some(Keyword { four_d: true, .. }) => return Err(Fail::Unsupported("4OFF (4D vertices)".into())),
        Some(Keyword { n_dim: true, .. }) => return Err(Fail::Unsupported("nOFF (n-dimensional vertices)".into())),
        Some(k) => (k.normals, k.colors, None),
        // No keyword: the file starts with the counts.
        None if lex::parse_u64(first).is_some() => (false, false, Some(first)),
        None => {
            return Err(fail(format!(
                "does not start with an OFF header (found {:?})",
                lex::show(first)
            )))
        }
    };

    let count = |cur: &mut Cursor, tok: Option<&[u8]>, what: &str| -> Result<u64, Fail> {
        let tok = match tok {
            Some(t) => t,
            None => cur
                .next_token()
                .ok_or_else(|| fail(format!("file ends before the {what} count")))?,
        };
        if tok.eq_ignore_ascii_case(b"BINARY") {
            return Err(Fail::Unsupported("binary OFF".into()));
        }
        lex::parse_u64(tok)
            .ok_or_else(|| fail(format!("line {}: bad {what} count {:?}", cur.line_no(), lex::show(tok))))
    };
    let nv = count(&mut cur, first_count, "vertex")?;
    let nf = count(&mut cur, None, "face")?;
    // The edge count is optional in practice; it is only taken from the face count's line.
    let _edges = cur.next_on_line();
    cur.skip_line();
    if nv > MAX_VERTICES {
        return Err(Fail::Unsupported(format!("{nv} vertices (at most {MAX_VERTICES})")));
    }
    let (nv, nf) = (nv as usize, usize::try_from(nf).unwrap_or(usize::MAX));

    // A vertex takes at least 6 bytes ("0 0 0\n"), a face at least 8 ("3 0 1 2\n").
    let mut positions = Vec::with_capacity(nv.min(data.len() / 6));
    let mut colors: Option<Vec<[u8; 3]>> = has_colors.then(|| Vec::with_capacity(nv.min(data.len() / 6)));
    let coords = if has_normals { 6 } else { 3 };
    let mut xyz = [0.0; 6];
    for i in 0..nv {
        for (k, slot) in xyz[..coords].iter_mut().enumerate() {
            let tok = cur
                .next_token()
                .ok_or_else(|| fail(format!("file ends in vertex {i} of {nv}")))?;
            *slot = lex::parse_f64(tok).ok_or_else(|| {
                fail(format!(
                    "line {}: vertex {i}: bad number {:?} (value {k})",
                    cur.line_no(),
                    lex::show(tok)
                ))
            })?;
        }
        positions.push([xyz[0], xyz[1], xyz[2]]);
        if let Some(c) = &mut colors {
            match parse_color(&mut cur) {
                Some(rgb) => c.push(rgb),
                // A vertex without a colour: keep none rather than guess.
                None => colors = None,
            }
        }
        cur.skip_line();
    }
    check_finite(&positions)?;

    let mut faces = FaceSink::with_capacity(nf.min(data.len() / 8));
    let mut poly: Vec<u32> = Vec::new();
    for f in 0..nf {
        let tok = cur
            .next_token()
            .ok_or_else(|| fail(format!("file ends before face {f} of {nf}")))?;
        let corners = lex::parse_u64(tok).ok_or_else(|| {
            fail(format!(
                "line {}: face {f}: bad corner count {:?}",
                cur.line_no(),
                lex::show(tok)
            ))
        })?;
        poly.clear();
        for _ in 0..corners {
            let tok = cur
                .next_token()
                .ok_or_else(|| fail(format!("file ends in face {f} of {nf}")))?;
            let v = lex::parse_i64(tok).ok_or_else(|| {
                fail(format!(
                    "line {}: face {f}: bad vertex index {:?}",
                    cur.line_no(),
                    lex::show(tok)
                ))
            })?;
            if v < 0 || v as u64 >= nv as u64 {
                return Err(Fail::FaceIndex {
                    face: f,
                    vertex: v,
                    vertex_count: nv,
                });
            }
            poly.push(v as u32);
        }
        faces.push(&poly);
        // Per-face colour, if any.
        cur.skip_line();
    }
    Ok(Parsed {
        positions,
        colors,
        faces,
    })
}

#[derive(Debug, Default, PartialEq)]
struct Keyword {
    texture: bool,
    colors: bool,
    normals: bool,
    four_d: bool,
    n_dim: bool,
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

/// A vertex colour from the rest of the line: 3 values (a 4th, alpha, is ignored), integers
/// 0..255 or, when any of them has a `.` or an exponent, floats 0..1.
fn parse_color(cur: &mut Cursor) -> Option<[u8; 3]> {
    let toks = [cur.next_on_line()?, cur.next_on_line()?, cur.next_on_line()?];
    let float = toks.iter().any(|t| t.iter().any(|b| matches!(b, b'.' | b'e' | b'E')));
    let mut rgb = [0u8; 3];
    for (c, t) in rgb.iter_mut().zip(toks) {
        let v = lex::parse_f64(t)?;
        let v = if float { v * 255.0 } else { v };
        *c = v.round().clamp(0.0, 255.0) as u8;
    }
    Some(rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keywords() {
        assert_eq!(parse_keyword(b"OFF"), Some(Keyword::default()));
        assert_eq!(
            parse_keyword(b"COFF"),
            Some(Keyword {
                colors: true,
                ..Default::default()
            })
        );
        assert_eq!(
            parse_keyword(b"STCNOFF"),
            Some(Keyword {
                texture: true,
                colors: true,
                normals: true,
                ..Default::default()
            })
        );
        assert_eq!(parse_keyword(b"NCOFF"), None);
        assert_eq!(parse_keyword(b"OF"), None);
        assert_eq!(parse_keyword(b"XOFF"), None);
    }
}
