//! The PLY header: the magic line, then one line at a time up to `end_header` (the incremental reader
//! feeds [`HeaderParser`] as lines arrive), and the check of its counts against the bytes that follow.

use super::super::lex;
use super::super::{fail, Fail};
use super::{ElementDef, Encoding, Header, Kind, PropertyDef, Scalar};

/// Checks the magic line at the start of `data`: `ply`, optional blanks, and a line end. Returns
/// the magic line's length, or `None` if `data` is a prefix of a valid magic line (more is needed).
pub(in crate::io) fn magic_len(data: &[u8]) -> Result<Option<usize>, Fail> {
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
pub(in crate::io) struct HeaderParser {
    /// Lines seen, the magic line included.
    lines: usize,
    encoding: Option<Encoding>,
    elements: Vec<ElementDef>,
    done: bool,
}

impl HeaderParser {
    /// Starts after the magic line.
    pub(in crate::io) fn new() -> Self {
        HeaderParser { lines: 1, ..Default::default() }
    }

    /// Whether `end_header` has been seen.
    pub(in crate::io) fn done(&self) -> bool {
        self.done
    }

    /// Whether the header declares an ascii body (known once the `format` line is read).
    pub(in crate::io) fn is_ascii(&self) -> bool {
        self.encoding == Some(Encoding::Ascii)
    }

    /// Parses one header line (without its `\n`).
    pub(in crate::io) fn line(&mut self, line: &[u8]) -> Result<(), Fail> {
        self.lines += 1;
        let n = self.lines;
        if self.done {
            return Err(fail(format!("line {n}: header line after end_header")));
        }
        if let Some(i) = super::super::first_binary(line) {
            return Err(fail(format!("binary data in line {n} of the PLY header (byte {i} of the line)")));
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
                    return Err(Fail::Unsupported(format!("PLY version {:?} (only 1.0)", lex::show(version))));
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
                self.elements.push(ElementDef { name, count, properties: Vec::new() });
            }
            Some(b"property") => {
                let element = self.elements.last_mut().ok_or_else(|| bad("property before any element"))?;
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
                    (Kind::List { count, item: scalar(rest[2])? }, rest[3])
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
            (true, Some(encoding)) => Ok(Header { encoding, elements: self.elements }),
            _ => Err(fail("PLY header has no end_header line")),
        }
    }
}

/// A PLY name: printable ASCII without blanks.
fn ident(tok: &[u8]) -> Option<String> {
    (!tok.is_empty() && tok.iter().all(u8::is_ascii_graphic)).then(|| String::from_utf8_lossy(tok).into_owned())
}

/// The header and the offset of the body.
pub(super) fn parse_header(data: &[u8]) -> Result<(Header, usize), Fail> {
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
pub(super) fn check_counts(header: &Header, body_len: usize) -> Result<(), Fail> {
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
