//! Bounded, incremental reading of a mesh file's bytes.
//!
//! [`collect`] reads a [`Read`] in chunks of [`CHUNK`] bytes, decompressing gzip on the way, into a
//! buffer that never grows past the cap ([`ReadLimits::max_bytes`]): the compressed bytes count
//! against the cap as well, so a gzip stream that decompresses to nothing forever also ends. Each
//! chunk goes through a [`Sniffer`], which rejects the input as soon as its bytes cannot be the
//! format: the PLY magic line and header (line by line as they arrive), binary data in a text
//! format (OBJ, OFF, an ascii PLY body, glTF JSON), the first token of an OFF file, and the start of
//! a glTF file (the GLB magic and version, or a JSON object).

use std::io::{self, Read};

use super::gltf::GLB_MAGIC;
use super::lex;
use super::{fail, first_binary, malformed, off, ply, Fail, MeshFormat, MeshIoError, ReadLimits};

/// Bytes asked of the reader at a time.
pub(super) const CHUNK: usize = 64 << 10;

pub(super) const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// The longest first token an OFF file can start with (a keyword or the vertex count).
const MAX_OFF_FIRST_TOKEN: usize = 64;

/// Checks a mesh input's bytes as they arrive. Every byte is looked at a bounded number of times,
/// however the input is cut into chunks.
pub(super) struct Sniffer {
    format: MeshFormat,
    state: State,
    /// Bytes of the buffer already checked for binary data (in the states that check it).
    seen: usize,
}

enum State {
    /// PLY: before the end of the magic line.
    PlyMagic,
    /// PLY: in the header; `line` is where the current line starts, `scanned` how far it has been
    /// searched for its end.
    PlyHeader { parser: ply::HeaderParser, line: usize, scanned: usize },
    /// OFF: looking for the first token; `pos` is the next byte to look at.
    OffFirst { scan: OffScan, pos: usize },
    /// glTF: before the bytes that tell a GLB (its magic and header) from JSON (`{`).
    GltfStart,
    /// Only the text check is left (OBJ, OFF after its first token, an ascii PLY body).
    Text,
    /// Nothing more to check here (a binary PLY body).
    Done,
}

#[derive(Clone, Copy)]
enum OffScan {
    Blank,
    Comment,
    Token(usize),
}

const BOM: &[u8] = b"\xef\xbb\xbf";

impl Sniffer {
    pub(super) fn new(format: MeshFormat) -> Self {
        let state = match format {
            MeshFormat::Ply => State::PlyMagic,
            MeshFormat::Obj => State::Text,
            MeshFormat::Off => State::OffFirst { scan: OffScan::Blank, pos: 0 },
            MeshFormat::Gltf | MeshFormat::Glb => State::GltfStart,
        };
        Sniffer { format, state, seen: 0 }
    }

    /// Checks `buf`, everything read so far (it only grows between calls); `eof` when it is all.
    pub(super) fn feed(&mut self, buf: &[u8], eof: bool) -> Result<(), Fail> {
        loop {
            match &mut self.state {
                State::PlyMagic => match ply::magic_len(buf)? {
                    Some(n) => {
                        self.seen = n;
                        self.state = State::PlyHeader { parser: ply::HeaderParser::new(), line: n, scanned: n }
                    }
                    // Too short to tell yet (the parser reports a short file).
                    None => return Ok(()),
                },
                State::PlyHeader { parser, line, scanned } => {
                    while let Some(len) = buf[*scanned..].iter().position(|&b| b == b'\n') {
                        let end = *scanned + len;
                        parser.line(&buf[*line..end])?;
                        *line = end + 1;
                        *scanned = end + 1;
                        if parser.done() {
                            break;
                        }
                    }
                    if !parser.done() {
                        // The line so far (complete lines were checked by the parser).
                        if let Some(i) = first_binary(&buf[*scanned..]) {
                            let at = *scanned + i;
                            return Err(fail(format!("binary data at byte {at} in the PLY header")));
                        }
                        *scanned = buf.len();
                        return Ok(());
                    }
                    // The body: an ascii one is text, checked from its start.
                    let body = *line;
                    let ascii = parser.is_ascii();
                    self.state = if ascii { State::Text } else { State::Done };
                    self.seen = body;
                }
                State::OffFirst { scan, pos } => {
                    if *pos == 0 {
                        if buf.len() < BOM.len() && BOM.starts_with(buf) && !eof {
                            return Ok(());
                        }
                        if buf.starts_with(BOM) {
                            *pos = BOM.len();
                        }
                    }
                    let mut token = None;
                    while *pos < buf.len() {
                        let (i, b) = (*pos, buf[*pos]);
                        match *scan {
                            OffScan::Blank if b == b'#' => *scan = OffScan::Comment,
                            OffScan::Blank if b.is_ascii_whitespace() => {}
                            OffScan::Blank => *scan = OffScan::Token(i),
                            OffScan::Comment if b == b'\n' => *scan = OffScan::Blank,
                            OffScan::Comment => {}
                            OffScan::Token(s) if b.is_ascii_whitespace() || b == b'#' => {
                                token = Some(&buf[s..i]);
                                break;
                            }
                            OffScan::Token(s) if i - s >= MAX_OFF_FIRST_TOKEN => {
                                token = Some(&buf[s..=i]);
                                break;
                            }
                            OffScan::Token(_) => {}
                        }
                        *pos += 1;
                    }
                    if token.is_none() && eof {
                        if let OffScan::Token(s) = *scan {
                            token = Some(&buf[s..]);
                        }
                    }
                    match token {
                        Some(t) if !off::is_header_token(t) => {
                            return Err(fail(format!("does not start with an OFF header (found {:?})", lex::show(t))))
                        }
                        Some(_) => self.state = State::Text,
                        // Still in a comment or the first token: the text check so far.
                        None => return self.text(buf),
                    }
                }
                State::GltfStart => {
                    if buf.starts_with(GLB_MAGIC) {
                        if buf.len() < 12 {
                            // Too short to tell yet (the parser reports a short file).
                            return Ok(());
                        }
                        let version = u32::from_le_bytes([buf[4], buf[5], buf[6], buf[7]]);
                        if version != 2 {
                            return Err(Fail::Unsupported(format!("GLB version {version} (only glTF 2.0 is read)")));
                        }
                        self.state = State::Done;
                        continue;
                    }
                    if !eof && (GLB_MAGIC.starts_with(buf) || (buf.len() < BOM.len() && BOM.starts_with(buf))) {
                        return Ok(());
                    }
                    let from = if buf.starts_with(BOM) { BOM.len() } else { 0 };
                    match buf[from..].iter().position(|b| !b.is_ascii_whitespace()) {
                        Some(i) if buf[from + i] == b'{' => self.state = State::Text,
                        Some(i) => {
                            return Err(fail(format!(
                            "starts with neither the GLB magic glTF nor a JSON object (found byte 0x{:02x} at byte {})",
                            buf[from + i],
                            from + i
                        )))
                        }
                        // Blank so far: the text check.
                        None => return self.text(buf),
                    }
                }
                State::Text => return self.text(buf),
                State::Done => return Ok(()),
            }
        }
    }

    /// Checks the bytes not checked yet for binary data.
    fn text(&mut self, buf: &[u8]) -> Result<(), Fail> {
        let from = self.seen.min(buf.len());
        self.seen = buf.len();
        match first_binary(&buf[from..]) {
            None => Ok(()),
            Some(i) => {
                let what = match self.format {
                    MeshFormat::Obj => "an OBJ file",
                    MeshFormat::Off => "an OFF file",
                    MeshFormat::Ply => "an ascii PLY body",
                    MeshFormat::Gltf | MeshFormat::Glb => "a glTF JSON file",
                };
                let at = from + i;
                Err(fail(format!("binary data (byte 0x{:02x}) at byte {at}, not {what}", buf[at])))
            }
        }
    }
}

/// The underlying reader, counting what it gives and keeping its own error apart from the
/// decompressor's. It stops (with an error) after `limit` + 1 bytes.
struct Tracked<R> {
    inner: R,
    consumed: u64,
    limit: u64,
    over: bool,
    error: Option<io::Error>,
}

impl<R: Read> Read for Tracked<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.consumed > self.limit {
            self.over = true;
            return Err(io::Error::other("input cap reached"));
        }
        let want = (buf.len() as u64).min(self.limit.saturating_add(1) - self.consumed) as usize;
        loop {
            match self.inner.read(&mut buf[..want]) {
                Ok(n) => {
                    self.consumed += n as u64;
                    return Ok(n);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    let kind = e.kind();
                    self.error = Some(e);
                    return Err(io::Error::new(kind, "read failed"));
                }
            }
        }
    }
}

/// Reads all of `reader` within `limits.max_bytes`, gunzipping it when it starts with the gzip
/// magic bytes, checking the bytes with a [`Sniffer`] chunk by chunk. Returns the (decompressed)
/// bytes and whether they were gzipped.
pub(super) fn collect(
    name: &str,
    format: MeshFormat,
    named_gz: bool,
    reader: impl Read,
    limits: &ReadLimits,
) -> Result<(Vec<u8>, bool), MeshIoError> {
    let max = limits.max_bytes;
    let mut src = Tracked { inner: reader, consumed: 0, limit: max, over: false, error: None };
    let too_large = |decompressed: bool| MeshIoError::TooLarge { file: name.to_owned(), max_bytes: max, decompressed };
    let io_error = |source: io::Error| MeshIoError::Io { file: name.to_owned(), source };

    // Enough of the start to tell gzip from the rest.
    let mut head = [0u8; 2];
    let mut got = 0;
    while got < head.len() {
        match src.read(&mut head[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) => return Err(src.error.take().map_or_else(|| io_error(e), io_error)),
        }
    }
    let head = &head[..got];
    let gzipped = head == GZIP_MAGIC;
    if named_gz && !gzipped {
        return Err(malformed(name, "named .gz but does not start with the gzip magic bytes 1f 8b"));
    }
    if src.over {
        return Err(too_large(false));
    }

    let mut sniffer = Sniffer::new(format);
    let mut buf: Vec<u8> = Vec::new();
    let mut chunk = vec![0u8; CHUNK];
    let result = if gzipped {
        let mut gz = flate2::read::MultiGzDecoder::new(io::Cursor::new(head).chain(&mut src));
        fill(&mut gz, &mut buf, &mut chunk, max, &mut sniffer)
    } else {
        fill(&mut io::Cursor::new(head).chain(&mut src), &mut buf, &mut chunk, max, &mut sniffer)
    };
    match result {
        Ok(Filled::All) => {}
        Ok(Filled::Over) => return Err(too_large(gzipped)),
        Err(Stop::Sniffed(f)) => return Err(f.into_error(name)),
        Err(Stop::Read(e)) => {
            return Err(if src.over {
                too_large(false)
            } else if let Some(e) = src.error.take() {
                io_error(e)
            } else if gzipped {
                malformed(name, format!("gzip data is corrupt or truncated: {e}"))
            } else {
                io_error(e)
            });
        }
    }
    if src.over {
        return Err(too_large(false));
    }
    sniffer.feed(&buf, true).map_err(|f| f.into_error(name))?;
    Ok((buf, gzipped))
}

enum Filled {
    /// The input ended within the cap.
    All,
    /// The input goes on past the cap.
    Over,
}

enum Stop {
    Sniffed(Fail),
    Read(io::Error),
}

/// Reads `r` into `buf` until it ends or `buf` holds `max` bytes, feeding the sniffer each chunk.
/// `buf`'s capacity never exceeds `max`.
fn fill(
    r: &mut impl Read,
    buf: &mut Vec<u8>,
    chunk: &mut [u8],
    max: u64,
    sniffer: &mut Sniffer,
) -> Result<Filled, Stop> {
    loop {
        let room = max - buf.len() as u64;
        if room == 0 {
            // Full: the input must end here.
            let mut probe = [0u8; 1];
            return loop {
                match r.read(&mut probe) {
                    Ok(0) => break Ok(Filled::All),
                    Ok(_) => break Ok(Filled::Over),
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) => break Err(Stop::Read(e)),
                }
            };
        }
        let want = (chunk.len() as u64).min(room) as usize;
        let n = match r.read(&mut chunk[..want]) {
            Ok(0) => return Ok(Filled::All),
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Stop::Read(e)),
        };
        if buf.capacity() - buf.len() < n {
            // Double, but never past the cap.
            let target = (buf.capacity().max(CHUNK) as u64 * 2).min(max).max((buf.len() + n) as u64);
            buf.reserve_exact(target as usize - buf.len());
        }
        buf.extend_from_slice(&chunk[..n]);
        sniffer.feed(buf, false).map_err(Stop::Sniffed)?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sniff(format: MeshFormat, data: &[u8]) -> Result<(), Fail> {
        let mut s = Sniffer::new(format);
        // Byte by byte, as the slowest reader would give it.
        for n in 1..=data.len() {
            s.feed(&data[..n], false)?;
        }
        s.feed(data, true)
    }

    #[test]
    fn sniffer_accepts_valid_starts() {
        sniff(MeshFormat::Ply, b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n").unwrap();
        sniff(MeshFormat::Ply, b"ply\r\nformat binary_little_endian 1.0\r\nend_header\r\n\x00\x01\xff").unwrap();
        sniff(MeshFormat::Off, b"# c\n\nOFF\n3 1 0\n").unwrap();
        sniff(MeshFormat::Off, b"\xef\xbb\xbfCOFF 3 1\n").unwrap();
        sniff(MeshFormat::Off, b"3 1 0\n").unwrap();
        sniff(MeshFormat::Off, b"OFF#x\n").unwrap();
        sniff(MeshFormat::Obj, b"# caf\xe9\nv 0 0 0\r\n\x0c").unwrap();
        sniff(MeshFormat::Gltf, b"\xef\xbb\xbf \n{\"asset\": {}}").unwrap();
        sniff(MeshFormat::Glb, b"glTF\x02\x00\x00\x00\x00\x01\x00\x00JSON\x00\x01\xff").unwrap();
        sniff(MeshFormat::Glb, b"{}").unwrap();
    }

    #[test]
    fn sniffer_rejects_early() {
        let err = |f, d: &[u8]| match sniff(f, d) {
            Err(Fail::Malformed(m)) => m,
            other => panic!("{other:?}"),
        };
        assert_eq!(err(MeshFormat::Obj, b"v 0 0 0\n\x00"), "binary data (byte 0x00) at byte 8, not an OBJ file");
        assert!(err(MeshFormat::Ply, b"ply\nformat ascii 1.0\nend_header\n1 2\x01").contains("ascii PLY body"));
        assert!(err(MeshFormat::Ply, b"plx").contains("magic"));
        assert!(err(MeshFormat::Ply, b"ply\nformat ascii 1.0\nbogus line\n").contains("unknown keyword"));
        assert!(err(MeshFormat::Ply, b"ply\nformat ascii 1.0\ncomment \x00").contains("PLY header"));
        assert!(err(MeshFormat::Off, b"vvvv\n").contains("OFF header"));
        assert!(err(MeshFormat::Off, &[b'7'; 100]).contains("OFF header"));
        assert!(err(MeshFormat::Glb, b"ply\n").contains("GLB magic"));
        assert!(err(MeshFormat::Gltf, b"  {\"a\": \x00").contains("glTF JSON"));
        assert!(matches!(sniff(MeshFormat::Glb, b"glTF\x01\x00\x00\x00...."), Err(Fail::Unsupported(_))));
    }
}
