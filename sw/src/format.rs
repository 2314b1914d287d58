//! The BFT stream container: header, vertex array, command-stream layout, the prefix codes and the errors.
//! `docs/format.md` is the specification; this module is its executable form.

use thiserror::Error;

/// The stream's magic bytes.
pub const MAGIC: [u8; 4] = *b"CDEB";
/// The format version this crate writes by default: 2, the predicted vertex section (docs/format.md
/// section 6). Version 1 is still read everywhere and written on request (`EncodeOptions::format_version`,
/// `cde compress --format-version 1`).
pub const VERSION: u16 = 2;
/// The newest format version this crate reads and writes.
pub const LATEST_VERSION: u16 = 2;
/// Bytes of the version 1 header, and of the part every version shares.
pub const HEADER_LEN: usize = 96;
/// Bytes of the version 2 header: the version 1 fields, then the vertex-section length and the override count.
pub const HEADER_LEN_V2: usize = 112;
/// The longest header of any version: what a reader reads before it knows the version.
pub const MAX_HEADER_LEN: usize = HEADER_LEN_V2;
/// Bytes of the CRC-32 at the end of the stream.
pub const CRC_LEN: usize = 4;

/// Header flag: every face command carries a status bit.
pub const FLAG_STATUS_BITS: u16 = 1 << 0;
/// Header flag: vertex records carry a 16-bit colour.
pub const FLAG_COLOURS: u16 = 1 << 1;
const KNOWN_FLAGS: u16 = FLAG_STATUS_BITS | FLAG_COLOURS;

/// Vertex ids are below this bound; the top bit of a frontier entry is its dead-edge flag.
pub const MAX_VERTICES: u32 = (1 << 31) - 2;

/// The decoded header. Every field is validated against the stream's real length before it sizes anything.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Header {
    /// Format version: 1 (vertex array of raw records) or 2 (predicted vertex section, overrides).
    pub version: u16,
    /// FLAG_* bits.
    pub flags: u16,
    /// Bits per quantized coordinate.
    pub quant_bits: u8,
    /// Lower corner of the quantization box.
    pub bbox_min: [f64; 3],
    /// Upper corner of the quantization box.
    pub bbox_max: [f64; 3],
    /// Vertex records in the vertex array.
    pub vertex_count: u32,
    /// Face-enumerating commands in the stream (live and deleted).
    pub triangle_count: u32,
    /// Commands in the stream, START and END included, implicit skips excluded.
    pub command_count: u32,
    /// Components (STARTs).
    pub component_count: u32,
    /// Largest frontier length the stream reaches (hardware checks it against its RAM depth).
    pub max_frontier: u32,
    /// Faceless vertices stored at the end of the vertex array, introduced by no NEW (an editing session
    /// keeps vertices whose faces were all deleted). OLD may name them at any time.
    pub isolated_vertices: u32,
    /// Length of the command stream in bits.
    pub command_bits: u64,
    /// Version 2: predictions reach back at most `2^window_bits` vertices (0 in version 1).
    pub window_bits: u8,
    /// Version 2: length of the vertex section in bits (0 in version 1, whose array length follows from
    /// the counts).
    pub vertex_bits: u64,
    /// Version 2: override records after the command stream (0 in version 1).
    pub override_count: u32,
}

impl Header {
    /// Whether face commands carry a status bit.
    pub fn status_bits(&self) -> bool {
        self.flags & FLAG_STATUS_BITS != 0
    }
    /// Whether vertex records carry a colour.
    pub fn colours(&self) -> bool {
        self.flags & FLAG_COLOURS != 0
    }
    /// Bits per vertex record: three coordinates and, with colours, a 16-bit word holding 5:5:5 RGB.
    pub fn vertex_record_bits(&self) -> u64 {
        3 * self.quant_bits as u64 + if self.colours() { 16 } else { 0 }
    }
    /// Bytes of the header.
    pub fn header_len(&self) -> usize {
        if self.version >= 2 {
            HEADER_LEN_V2
        } else {
            HEADER_LEN
        }
    }
    /// Bytes of the vertex array (version 1) or vertex section (version 2).
    pub fn vertex_array_bytes(&self) -> u64 {
        if self.version >= 2 {
            self.vertex_bits.div_ceil(8)
        } else {
            (self.vertex_count as u64 * self.vertex_record_bits()).div_ceil(8)
        }
    }
    /// Byte offset of the vertex array.
    pub fn vertex_array_offset(&self) -> usize {
        self.header_len()
    }
    /// Byte offset of the command stream.
    pub fn command_offset(&self) -> usize {
        self.header_len() + self.vertex_array_bytes() as usize
    }
    /// Bytes of the override section (version 2; none in version 1).
    pub fn override_bytes(&self) -> u64 {
        (self.override_count as u64 * (self.vertex_id_bits() as u64 + 3 * self.quant_bits as u64)).div_ceil(8)
    }
    /// Byte offset of the override section, right after the command stream.
    pub fn override_offset(&self) -> usize {
        self.command_offset() + self.command_bytes() as usize
    }
    /// Bytes of the command stream.
    pub fn command_bytes(&self) -> u64 {
        self.command_bits.div_ceil(8)
    }
    /// Total stream length implied by the header, or None on overflow.
    pub fn stream_len(&self) -> Option<u64> {
        (self.header_len() as u64)
            .checked_add(self.vertex_array_bytes())?
            .checked_add(self.command_bytes())?
            .checked_add(self.override_bytes())?
            .checked_add(CRC_LEN as u64)
    }
    /// Vertices that NEW commands introduce (the rest are isolated).
    pub fn traversed_vertices(&self) -> u32 {
        self.vertex_count - self.isolated_vertices
    }
    /// Width of an OLD vertex-id payload: enough bits for any id below `vertex_count`.
    pub fn vertex_id_bits(&self) -> u32 {
        id_bits(self.vertex_count)
    }
    /// Quantization step: the bounding box's largest extent / (2^bits - 1).
    pub fn step(&self) -> f64 {
        let ext = (0..3).map(|i| self.bbox_max[i] - self.bbox_min[i]).fold(0.0, f64::max);
        ext / ((1u64 << self.quant_bits) - 1) as f64
    }

    /// A version 1 header's 96 bytes (the shared part of a later version's).
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut b = [0u8; HEADER_LEN];
        b[0..4].copy_from_slice(&MAGIC);
        b[4..6].copy_from_slice(&self.version.to_le_bytes());
        b[6..8].copy_from_slice(&self.flags.to_le_bytes());
        b[8] = self.quant_bits;
        b[9] = self.window_bits;
        for i in 0..3 {
            b[16 + 8 * i..24 + 8 * i].copy_from_slice(&self.bbox_min[i].to_le_bytes());
            b[40 + 8 * i..48 + 8 * i].copy_from_slice(&self.bbox_max[i].to_le_bytes());
        }
        b[64..68].copy_from_slice(&self.vertex_count.to_le_bytes());
        b[68..72].copy_from_slice(&self.triangle_count.to_le_bytes());
        b[72..76].copy_from_slice(&self.command_count.to_le_bytes());
        b[76..80].copy_from_slice(&self.component_count.to_le_bytes());
        b[80..84].copy_from_slice(&self.max_frontier.to_le_bytes());
        b[84..88].copy_from_slice(&self.isolated_vertices.to_le_bytes());
        b[88..96].copy_from_slice(&self.command_bits.to_le_bytes());
        b
    }

    /// The header's bytes in its version's layout: 96 bytes in version 1, 112 in version 2.
    pub fn to_vec(&self) -> Vec<u8> {
        let mut b = self.to_bytes().to_vec();
        if self.version >= 2 {
            b.extend_from_slice(&self.vertex_bits.to_le_bytes());
            b.extend_from_slice(&self.override_count.to_le_bytes());
            b.extend_from_slice(&[0; 4]);
        }
        b
    }

    /// Parses and validates a header against the length of the whole stream.
    pub fn parse(bytes: &[u8]) -> Result<Header, FormatError> {
        if bytes.len() < HEADER_LEN + CRC_LEN {
            return Err(FormatError::TooShort { len: bytes.len() });
        }
        let h = Self::parse_fields(bytes)?;
        let expected = h.stream_len().ok_or(bad("command_bits", h.command_bits, "length overflows"))?;
        if expected != bytes.len() as u64 {
            return Err(FormatError::LengthMismatch { actual: bytes.len() as u64, expected });
        }
        h.check_counts()
    }

    /// The stream length that a header declares, from the header's bytes alone (at least
    /// [`HEADER_LEN`] of them, [`MAX_HEADER_LEN`] for every version): the fields that come before the
    /// length are validated as [`Header::parse`] does. A reader uses it to stop reading an input that
    /// cannot be a stream (wrong magic) or that goes on past what its header declares.
    pub fn declared_len(prefix: &[u8]) -> Result<u64, FormatError> {
        if prefix.len() < HEADER_LEN {
            return Err(FormatError::TooShort { len: prefix.len() });
        }
        let h = Self::parse_fields(prefix)?;
        h.stream_len().ok_or(bad("command_bits", h.command_bits, "length overflows"))
    }

    /// The fields of the header (`bytes` holds at least [`HEADER_LEN`] bytes; a version 2 header that
    /// does not fit is too short), with the checks that need nothing but the header.
    fn parse_fields(bytes: &[u8]) -> Result<Header, FormatError> {
        let u16_at = |o: usize| u16::from_le_bytes([bytes[o], bytes[o + 1]]);
        let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap());
        let f64_at = |o: usize| f64::from_bits(u64_at(o));
        if bytes[0..4] != MAGIC {
            return Err(FormatError::BadMagic { found: bytes[0..4].try_into().unwrap() });
        }
        let version = u16_at(4);
        if !(1..=LATEST_VERSION).contains(&version) {
            return Err(FormatError::UnsupportedVersion { found: version });
        }
        let flags = u16_at(6);
        if flags & !KNOWN_FLAGS != 0 {
            return Err(bad("flags", flags as u64, "reserved flag bits are set"));
        }
        let quant_bits = bytes[8];
        if !(1..=16).contains(&quant_bits) {
            return Err(bad("quant_bits", quant_bits as u64, "must be 1..=16"));
        }
        let window_bits = bytes[9];
        if version == 1 && window_bits != 0 || bytes[10..16].iter().any(|&x| x != 0) {
            return Err(bad("reserved", 0, "reserved header bytes must be zero"));
        }
        if version >= 2 && !(1..=crate::positions::MAX_WINDOW_BITS).contains(&window_bits) {
            return Err(bad("window_bits", window_bits as u64, "must be 1..=24"));
        }
        let v2 = version >= 2;
        if v2 && bytes.len() < HEADER_LEN_V2 {
            return Err(FormatError::TooShort { len: bytes.len() });
        }
        if v2 && bytes[108..112].iter().any(|&x| x != 0) {
            return Err(bad("reserved", 0, "reserved header bytes must be zero"));
        }
        let h = Header {
            version,
            window_bits,
            vertex_bits: if v2 { u64_at(96) } else { 0 },
            override_count: if v2 { u32_at(104) } else { 0 },
            flags,
            quant_bits,
            bbox_min: [f64_at(16), f64_at(24), f64_at(32)],
            bbox_max: [f64_at(40), f64_at(48), f64_at(56)],
            vertex_count: u32_at(64),
            triangle_count: u32_at(68),
            command_count: u32_at(72),
            component_count: u32_at(76),
            max_frontier: u32_at(80),
            isolated_vertices: u32_at(84),
            command_bits: u64_at(88),
        };
        for i in 0..3 {
            let (lo, hi) = (h.bbox_min[i], h.bbox_max[i]);
            if !lo.is_finite() || !hi.is_finite() || lo > hi {
                return Err(bad("bbox", i as u64, "bounding box must be finite with min <= max"));
            }
        }
        if h.vertex_count > MAX_VERTICES {
            return Err(bad("vertex_count", h.vertex_count as u64, "exceeds 2^31 - 2"));
        }
        if h.isolated_vertices > h.vertex_count {
            return Err(bad("isolated_vertices", h.isolated_vertices as u64, "more than vertex_count"));
        }
        if h.version >= 2 {
            if h.override_count > h.vertex_count {
                return Err(bad("override_count", h.override_count as u64, "more than vertex_count"));
            }
            let (lo, hi) = crate::positions::section_bounds(&h);
            if h.vertex_bits < lo || h.vertex_bits > hi {
                return Err(bad("vertex_bits", h.vertex_bits, "outside what vertex_count records can take"));
            }
        }
        Ok(h)
    }

    /// The checks of the counts against each other (after the length check).
    fn check_counts(self) -> Result<Header, FormatError> {
        let h = self;
        // Every command costs at least one bit; every face command at least one; a component at least
        // its START; the frontier grows by at most one entry per command beyond the seed's three.
        if h.command_count as u64 > h.command_bits {
            return Err(bad("command_count", h.command_count as u64, "more commands than command bits"));
        }
        if h.triangle_count > h.command_count || h.component_count > h.triangle_count {
            return Err(bad("triangle_count", h.triangle_count as u64, "inconsistent with command count"));
        }
        if h.max_frontier as u64 > h.command_count as u64 + 3 {
            return Err(bad("max_frontier", h.max_frontier as u64, "larger than the commands can build"));
        }
        Ok(h)
    }
}

/// Why a quantization grid cannot be coded ([`grid_step`]), with the axis (0 = x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GridOverflow {
    /// The box's extent on this axis is beyond `f64`.
    Extent(usize),
    /// The grid's last point on this axis, `min + (2^bits - 1) * step`, is beyond `f64`.
    Grid {
        /// The axis.
        axis: usize,
        /// The largest extent, which sets the step.
        extent: f64,
    },
}

/// The quantization step of the box `lo`..`hi` (finite, `lo <= hi`) with `bits`-bit values (1..=16),
/// the largest extent over `2^bits - 1` as [`Header::step`] computes it, if the grid fits in `f64`:
/// the largest extent finite and on every axis the grid's last point too. Every quantized value then
/// decodes to a finite coordinate ([`dequantize`] is monotonic in `q`), also the ones an editor may
/// write anywhere in the box. The encoder refuses a box that does not fit; the decoders that produce
/// positions refuse a stream that declares one (the connectivity and the quantized records, which the
/// hardware delivers, do not depend on it).
pub fn grid_step(lo: [f64; 3], hi: [f64; 3], bits: u8) -> Result<f64, GridOverflow> {
    let max_q = (1u32 << bits) - 1;
    if let Some(axis) = (0..3).find(|&i| !(hi[i] - lo[i]).is_finite()) {
        return Err(GridOverflow::Extent(axis));
    }
    let extent = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    let step = extent / max_q as f64;
    match (0..3).find(|&i| !dequantize(max_q, lo[i], step).is_finite()) {
        Some(axis) => Err(GridOverflow::Grid { axis, extent }),
        None => Ok(step),
    }
}

fn bad(field: &'static str, value: u64, reason: &'static str) -> FormatError {
    FormatError::BadHeader { field, value, reason }
}

/// Bits needed to name any id below `n` (at least 1).
pub fn id_bits(n: u32) -> u32 {
    (32 - n.saturating_sub(1).leading_zeros()).max(1)
}

/// CRC-32 (IEEE) of everything before the trailing 4 bytes.
pub fn stream_crc(bytes_without_crc: &[u8]) -> u32 {
    crc32fast::hash(bytes_without_crc)
}

/// Errors in the container: header, lengths, integrity.
#[derive(Debug, Error, Clone, PartialEq)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum FormatError {
    #[error("stream is {len} bytes, shorter than the {} bytes of header and CRC", HEADER_LEN + CRC_LEN)]
    /// Shorter (`len` bytes) than a header and CRC.
    TooShort { len: usize },
    #[error("bad magic {found:02x?} at byte 0, expected \"CDEB\"")]
    /// The magic bytes are `found`.
    BadMagic { found: [u8; 4] },
    #[error("unsupported stream version {found} at byte 4 (this build reads versions 1 to {LATEST_VERSION})")]
    /// Version `found` is not this crate's.
    UnsupportedVersion { found: u16 },
    #[error("header field {field} = {value}: {reason}")]
    /// Header field `field` has the invalid value `value` (`reason`).
    BadHeader { field: &'static str, value: u64, reason: &'static str },
    #[error("stream is {actual} bytes but its header implies {expected}")]
    /// The stream's length `actual` is not the `expected` one the header gives.
    LengthMismatch { actual: u64, expected: u64 },
    #[error("vertex {vertex} at bit {bit} of its section: {reason}")]
    /// A version 2 vertex or override section is malformed at `bit` (from the section's start), in the
    /// record of `vertex` (an override's index when its id is unreadable).
    BadVertex { vertex: u32, bit: u64, reason: &'static str },
    #[error("integrity check failed: stored CRC-32 {stored:08x}, computed {computed:08x}")]
    /// The `stored` CRC-32 is not the `computed` one.
    CrcMismatch { stored: u32, computed: u32 },
}

/// What went wrong inside the command stream.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum CommandErrorKind {
    #[error("stream ends inside a command (needed {needed} bits, {left} left)")]
    /// The command needs `needed` bits, only `left` are left.
    Truncated { needed: u32, left: u64 },
    #[error("unknown opcode prefix")]
    /// No opcode has this code.
    BadOpcode,
    #[error("NEW vertex {index} but the vertex array holds {count}")]
    /// A NEW introduces vertex `index`, but the vertex array holds only `count`.
    TooManyVertices { index: u32, count: u32 },
    #[error("OLD refers to vertex {vertex}, which has not appeared ({seen} have) and is not isolated")]
    /// OLD names vertex `vertex`, but only `seen` have been introduced.
    OldOutOfRange { vertex: u32, seen: u32 },
    #[error("REF offset {offset} outside the frontier of length {len}")]
    /// REF offset `offset` is out of range on a frontier of `len`.
    RefOutOfRange { offset: i64, len: u32 },
    #[error("{op} needs a frontier of at least {need} entries, it has {len}")]
    /// `op` needs a frontier of `need` entries, it has `len`.
    FrontierTooShort { op: &'static str, need: u32, len: u32 },
    #[error("frontier grows to {len}, beyond the header's max_frontier {max}")]
    /// The frontier would reach `len`, beyond the header's maximum `max`.
    FrontierOverflow { len: u32, max: u32 },
    #[error("{what} inside a component (the frontier still has a live edge)")]
    /// `what` (START or END) inside a component: the frontier still has a live edge.
    UnexpectedStart { what: &'static str },
    #[error("face command outside a component (expected START or END)")]
    /// A face command before the first START.
    NoComponent,
    #[error("seed triangle repeats vertex {vertex}")]
    /// A START's corners repeat vertex `vertex`.
    DegenerateSeed { vertex: u32 },
    #[error("END reached with counts {found} but header says {expected} ({what})")]
    /// The stream has `found` of `what`, the header says `expected`.
    CountMismatch { what: &'static str, found: u64, expected: u64 },
    #[error("{0} bits of data after END")]
    /// Bits after END.
    TrailingBits(u64),
    #[error("END missing: command stream ends at a command boundary without END")]
    /// The command stream has no END.
    MissingEnd,
}

/// An error in the command stream, with its position.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("command {command} at bit {bit}: {kind}")]
pub struct CommandError {
    /// Bit offset of the command from the start of the command stream.
    pub bit: u64,
    /// Index of the command (implicit skips are not commands).
    pub command: u64,
    /// What is wrong.
    pub kind: CommandErrorKind,
}

/// Any decode error.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StreamError {
    #[error(transparent)]
    /// The header or the stream's framing is bad.
    Format(#[from] FormatError),
    #[error(transparent)]
    /// A command is bad.
    Command(#[from] CommandError),
}

// ---------------------------------------------------------------------------------------------------
// Geometry

/// Quantizes a coordinate onto the stream's grid: `((x - min) / step)` rounded half away from zero,
/// clamped to `0..=2^bits - 1` (0 for NaN or a bad step).
///
/// The rounding is done by hand: `f64::round` is a libm call on baseline x86-64 (three per vertex in
/// the encoder). For `0 < y < 2^16` the integer part `t` is exact, and so is `y - t` (Sterbenz), so
/// comparing the fraction with 0.5 gives exactly `y.round()`; `tests::quantize_rounds_as_f64_round`
/// checks it against the library's.
#[inline]
pub fn quantize(x: f64, min: f64, step: f64, bits: u8) -> u32 {
    let max_q = ((1u64 << bits) - 1) as f64;
    if step <= 0.0 || !step.is_finite() {
        return 0;
    }
    let y = (x - min) / step;
    // Negative, zero or NaN: round() gives at most 0, and the clamp (or the cast of NaN) 0.
    if y.is_nan() || y <= 0.0 {
        return 0;
    }
    if y >= max_q {
        return max_q as u32;
    }
    let t = y as u32;
    t + (y - t as f64 >= 0.5) as u32
}

/// The coordinate of quantized value `q` on an axis from `min` in steps of `step`.
pub fn dequantize(q: u32, min: f64, step: f64) -> f64 {
    min + q as f64 * step
}

/// 8-bit RGB to the 15-bit 5:5:5 colour word.
pub fn pack_colour(c: [u8; 3]) -> u16 {
    ((c[0] as u16 >> 3) << 10) | ((c[1] as u16 >> 3) << 5) | (c[2] as u16 >> 3)
}

/// A 16-bit RGB565 colour as 8-bit RGB.
pub fn unpack_colour(w: u16) -> [u8; 3] {
    let e = |x: u16| ((x & 31) << 3 | (x & 31) >> 2) as u8;
    [e(w >> 10), e(w >> 5), e(w)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand rounding of `quantize` against `f64::round` and the clamp: values at and near every
    /// half step, both ends of the grid, outside it, NaN and infinities, and random ones, every width.
    #[test]
    fn quantize_rounds_as_f64_round() {
        fn reference(x: f64, min: f64, step: f64, bits: u8) -> u32 {
            let max_q = ((1u64 << bits) - 1) as f64;
            if step <= 0.0 || !step.is_finite() {
                return 0;
            }
            ((x - min) / step).round().clamp(0.0, max_q) as u32
        }
        let mut rng = crate::generate::SplitMix64(99);
        let mut ys = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, 0.5, -0.5, 0.49999999999999994];
        for k in 0..70_000u32 {
            let h = k as f64 * 0.5;
            ys.extend([h, -h, f64::from_bits(h.to_bits() + 1), f64::from_bits(h.to_bits().saturating_sub(1))]);
        }
        for _ in 0..100_000 {
            ys.push((rng.next_u64() as f64 / u64::MAX as f64) * 140_000.0 - 70_000.0);
            ys.push(f64::from_bits(rng.next_u64()));
        }
        for bits in [1u8, 2, 7, 8, 12, 15, 16] {
            for &(min, step) in &[(0.0, 1.0), (-3.25, 0.001), (1e-3, 7.5e-5), (0.0, 0.0), (0.0, f64::NAN)] {
                for &y in &ys {
                    // Grid coordinates y as positions (and the raw values themselves).
                    let scaled = if step > 0.0 { y * step + min } else { y };
                    for x in [scaled, y] {
                        assert_eq!(quantize(x, min, step, bits), reference(x, min, step, bits), "x {x}, bits {bits}");
                    }
                }
            }
        }
    }
}
