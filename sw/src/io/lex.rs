//! Byte-level helpers shared by the hand-written text parsers (OBJ, OFF).
//!
//! The parsers work on bytes, not `str`: mesh files in the wild carry Latin-1 comments and group
//! names, and only the numeric tokens need to be valid ASCII.

/// Splits `data` into lines on `\n`; a trailing `\r` stays in the line and is treated as whitespace
/// by [`tokens`]. Yields `(line_number, line)` with 1-based line numbers.
pub(super) fn lines(data: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    data.split(|&b| b == b'\n').enumerate().map(|(i, l)| (i + 1, l))
}

/// The part of `line` before the first `#`.
pub(super) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(p) => &line[..p],
        None => line,
    }
}

/// Whitespace-separated tokens of `line`.
pub(super) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty())
}

pub(super) fn parse_f64(tok: &[u8]) -> Option<f64> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

pub(super) fn parse_i64(tok: &[u8]) -> Option<i64> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

pub(super) fn parse_u64(tok: &[u8]) -> Option<u64> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

/// A token for an error message: lossy, and cut short if long.
pub(super) fn show(tok: &[u8]) -> String {
    const MAX: usize = 40;
    let s = String::from_utf8_lossy(&tok[..tok.len().min(MAX)]);
    if tok.len() > MAX {
        format!("{s}...")
    } else {
        s.into_owned()
    }
}

/// A token stream over text with `#` comments, which remembers line boundaries so a caller can
/// drop whatever is left on the current line (per-face colours in OFF, for instance).
pub(super) struct Cursor<'a> {
    rest_of_data: &'a [u8],
    /// Unconsumed part of the current line, comment already removed.
    line: &'a [u8],
    line_no: usize,
}

impl<'a> Cursor<'a> {
    pub(super) fn new(data: &'a [u8]) -> Self {
        Cursor { rest_of_data: data, line: &[], line_no: 0 }
    }

    /// 1-based number of the line the last token came from (0 before the first token).
    pub(super) fn line_no(&self) -> usize {
        self.line_no
    }

    fn next_line(&mut self) -> bool {
        if self.rest_of_data.is_empty() {
            return false;
        }
        let (line, rest) = match self.rest_of_data.iter().position(|&b| b == b'\n') {
            Some(p) => (&self.rest_of_data[..p], &self.rest_of_data[p + 1..]),
            None => (self.rest_of_data, &[][..]),
        };
        self.rest_of_data = rest;
        self.line = strip_comment(line);
        self.line_no += 1;
        true
    }

    /// Next token on the current line only.
    pub(super) fn next_on_line(&mut self) -> Option<&'a [u8]> {
        let start = self.line.iter().position(|b| !b.is_ascii_whitespace())?;
        let line = &self.line[start..];
        let end = line.iter().position(|b| b.is_ascii_whitespace()).unwrap_or(line.len());
        self.line = &line[end..];
        Some(&line[..end])
    }

    /// Next token, moving on to following lines as needed.
    pub(super) fn next_token(&mut self) -> Option<&'a [u8]> {
        loop {
            if let Some(t) = self.next_on_line() {
                return Some(t);
            }
            if !self.next_line() {
                return None;
            }
        }
    }

    /// Drops the rest of the current line.
    pub(super) fn skip_line(&mut self) {
        self.line = &[];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cursor_tracks_lines_and_comments() {
        let mut c = Cursor::new(b"OFF # header\r\n\n 1 2 # three\n3 4\n");
        assert_eq!(c.next_token(), Some(&b"OFF"[..]));
        assert_eq!(c.line_no(), 1);
        assert_eq!(c.next_on_line(), None);
        assert_eq!(c.next_token(), Some(&b"1"[..]));
        assert_eq!(c.line_no(), 3);
        c.skip_line();
        assert_eq!(c.next_token(), Some(&b"3"[..]));
        assert_eq!(c.next_on_line(), Some(&b"4"[..]));
        assert_eq!(c.next_token(), None);
    }

    #[test]
    fn show_cuts_long_tokens() {
        assert_eq!(show(b"abc"), "abc");
        assert_eq!(show(&[b'x'; 50]).len(), 43);
    }
}
