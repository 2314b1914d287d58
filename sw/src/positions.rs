//! Format version 2's vertex section and override section (`docs/format.md` §6).
//!
//! Vertices are coded in first-appearance order as residuals from a prediction that needs only vertices
//! decoded before, and only the last `2^window_bits` of them, so that hardware keeps a small window RAM
//! and still produces one vertex record a clock:
//!
//! - a vertex introduced by a NEW on the current edge `(a, b)` is predicted by the midpoint of `a` and `b`
//!   (each coordinate `(a + b) >> 1`), by whichever of them lies inside the window if only one does, or by
//!   the last vertex decoded if neither does;
//! - a vertex introduced by a START corner, and an isolated vertex, is predicted by the last vertex
//!   decoded (vertex `w - 1`; the origin for vertex 0).
//!
//! Records come in blocks of [`BLOCK`]: a 5-bit residual width per channel (x, y, z, and r, g, b with
//! colours), then each record's residuals as two's-complement integers at those widths. Predictions use
//! the coded ("base") positions; a move-vertex never rewrites them but adds an override record after the
//! command stream, so an edit stays local and the neighbours' residuals stay valid.

use crate::bits::{BitReader, BitWriter};
use crate::command::Opcode;
use crate::format::{FormatError, Header};

/// Records per block.
pub const BLOCK: usize = 16;
/// Bits of a channel width in a block header.
pub const WIDTH_BITS: u32 = 5;
/// The window the encoder uses by default (4,096 vertices).
pub const DEFAULT_WINDOW_BITS: u8 = 12;
/// The largest window a stream may declare.
pub const MAX_WINDOW_BITS: u8 = 24;

/// One vertex's channels: x, y, z quantized, then r, g, b as 5-bit values (zero without colours).
pub type Values = [u32; 6];

/// What predicts a vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Predictor {
    /// Introduced by a NEW on the current edge `(a, b)`.
    Edge(u32, u32),
    /// Introduced by a START corner, or isolated: the last vertex decoded.
    Last,
}

/// Collects each traversed vertex's predictor, in id order, from the face events of a decode (or an
/// encode) in stream order. NEW corners of a START take ids in corner order, and a corner is NEW exactly
/// when its id is the next one (OLD ids are below it, isolated ones above every traversed id).
#[derive(Clone, Debug, Default)]
pub struct Introductions {
    preds: Vec<Predictor>,
}

impl Introductions {
    /// Room for `n` vertices (`n` from a checked count).
    pub fn with_capacity(n: usize) -> Self {
        Introductions { preds: crate::hugepage::with_capacity(n) }
    }
    /// One face event.
    #[inline]
    pub fn face(&mut self, op: Opcode, v: [u32; 3]) {
        match op {
            Opcode::New => self.preds.push(Predictor::Edge(v[0], v[1])),
            Opcode::Start => {
                for c in v {
                    if c as usize == self.preds.len() {
                        self.preds.push(Predictor::Last);
                    }
                }
            }
            _ => {}
        }
    }
    /// The predictors, one per traversed vertex.
    pub fn predictors(&self) -> &[Predictor] {
        &self.preds
    }
}

/// Channels a record carries: 3, or 6 with colours.
pub fn channels(h: &Header) -> usize {
    if h.colours() {
        6
    } else {
        3
    }
}

/// The largest width a channel's residual may have: the value range plus a sign bit.
pub fn max_width(h: &Header, channel: usize) -> u32 {
    if channel < 3 {
        h.quant_bits as u32 + 1
    } else {
        6
    }
}

/// The fewest and most bits a vertex section of `h`'s counts can have (block headers alone, and every
/// residual at its largest width).
pub fn section_bounds(h: &Header) -> (u64, u64) {
    let n = h.vertex_count as u64;
    let blocks = n.div_ceil(BLOCK as u64);
    let ch = channels(h);
    let headers = blocks * WIDTH_BITS as u64 * ch as u64;
    let per_record: u64 = (0..ch).map(|c| max_width(h, c) as u64).sum();
    (headers, headers + n * per_record)
}

/// The prediction for vertex `w` from the values decoded so far (`done[..w]`).
#[inline]
fn predict(p: Predictor, w: usize, window: u64, done: &[Values]) -> Values {
    let inside = |x: u32| (w as u64 - x as u64) <= window && (x as usize) < w;
    let last = if w == 0 { [0; 6] } else { done[w - 1] };
    match p {
        Predictor::Edge(a, b) => match (inside(a), inside(b)) {
            (true, true) => {
                let (pa, pb) = (done[a as usize], done[b as usize]);
                std::array::from_fn(|c| (pa[c] + pb[c]) >> 1)
            }
            (true, false) => done[a as usize],
            (false, true) => done[b as usize],
            (false, false) => last,
        },
        Predictor::Last => last,
    }
}

/// The width a signed residual needs (0 for 0).
fn signed_width(r: i64) -> u32 {
    if r == 0 {
        0
    } else if r > 0 {
        65 - r.leading_zeros()
    } else {
        65 - (!r).leading_zeros()
    }
}

/// Writes the vertex section of `values` (id order) with predictors `preds` (traversed vertices; the rest
/// are predicted by the last one). Returns the bytes and the bit length.
pub fn encode_section(values: &[Values], preds: &[Predictor], ch: usize, window_bits: u8) -> (Vec<u8>, u64) {
    let window = 1u64 << window_bits;
    let mut w = BitWriter::new();
    let mut res = [[0i64; 6]; BLOCK];
    for start in (0..values.len()).step_by(BLOCK) {
        let end = (start + BLOCK).min(values.len());
        let mut widths = [0u32; 6];
        for i in start..end {
            let p = predict(preds.get(i).copied().unwrap_or(Predictor::Last), i, window, values);
            for c in 0..ch {
                let r = values[i][c] as i64 - p[c] as i64;
                res[i - start][c] = r;
                widths[c] = widths[c].max(signed_width(r));
            }
        }
        for &wd in &widths[..ch] {
            w.write(wd as u64, WIDTH_BITS);
        }
        for r in &res[..end - start] {
            for c in 0..ch {
                w.write(r[c] as u64, widths[c]);
            }
        }
    }
    w.finish()
}

/// A vertex-section or override-section error.
fn bad(vertex: u32, bit: u64, reason: &'static str) -> FormatError {
    FormatError::BadVertex { vertex, bit, reason }
}

/// Decodes the vertex section (`bytes`, `h.vertex_bits` long) given the traversed vertices' predictors
/// (a checked decode of the command stream made exactly `vertex_count - isolated_vertices` of them).
pub fn decode_section(h: &Header, bytes: &[u8], preds: &[Predictor]) -> Result<Vec<Values>, FormatError> {
    match decode_section_partial(h, bytes, preds) {
        (v, None) => Ok(v),
        (_, Some(e)) => Err(e),
    }
}

/// [`decode_section`] that keeps the records decoded before an error (a hardware decoder delivers
/// them before it stops).
pub fn decode_section_partial(h: &Header, bytes: &[u8], preds: &[Predictor]) -> (Vec<Values>, Option<FormatError>) {
    let mut out: Vec<Values> = crate::hugepage::with_capacity(h.vertex_count as usize);
    let e = decode_section_into(h, bytes, preds, &mut out).err();
    (out, e)
}

fn decode_section_into(
    h: &Header,
    bytes: &[u8],
    preds: &[Predictor],
    out: &mut Vec<Values>,
) -> Result<(), FormatError> {
    let n = h.vertex_count as usize;
    let ch = channels(h);
    let window = 1u64 << h.window_bits;
    let maxv: [u32; 6] = std::array::from_fn(|c| if c < 3 { (1u32 << h.quant_bits) - 1 } else { 31 });
    let mut r = BitReader::new(bytes, h.vertex_bits);
    let cut = |i: usize, r: &BitReader| bad(i as u32, r.pos(), "the vertex section ends inside a record");
    for start in (0..n).step_by(BLOCK) {
        let end = (start + BLOCK).min(n);
        let mut widths = [0u32; 6];
        for (c, slot) in widths.iter_mut().enumerate().take(ch) {
            let at = r.pos();
            let wd = r.read(WIDTH_BITS).map_err(|_| cut(start, &r))? as u32;
            if wd > max_width(h, c) {
                return Err(bad(start as u32, at, "residual width beyond the channel's range"));
            }
            *slot = wd;
        }
        for i in start..end {
            let at = r.pos();
            let p = predict(preds.get(i).copied().unwrap_or(Predictor::Last), i, window, out);
            let mut v = [0u32; 6];
            for c in 0..ch {
                let wd = widths[c];
                let raw = r.read(wd).map_err(|_| cut(i, &r))?;
                // Sign-extend from `wd` bits.
                let res = if wd == 0 { 0 } else { ((raw << (64 - wd)) as i64) >> (64 - wd) };
                let x = p[c] as i64 + res;
                if x < 0 || x > maxv[c] as i64 {
                    return Err(bad(i as u32, at, "a decoded coordinate lies outside the quantization range"));
                }
                v[c] = x as u32;
            }
            out.push(v);
        }
    }
    if r.left() != 0 {
        return Err(bad(n as u32, r.pos(), "bits left over after the last vertex record"));
    }
    Ok(())
}

/// One record of the override section: vertex `id` decodes to position `q` instead of its coded one (its
/// colour stays the coded one: move-vertex changes positions only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Override {
    /// Stream vertex id.
    pub id: u32,
    /// Its quantized coordinates.
    pub q: [u32; 3],
}

/// Bits of one override record: the id, then the three quantized coordinates.
pub fn override_bits(h: &Header) -> u64 {
    h.vertex_id_bits() as u64 + 3 * h.quant_bits as u64
}

/// The override section's bytes of a stream whose header `h` was checked against its length.
pub fn override_section<'a>(h: &Header, stream: &'a [u8]) -> &'a [u8] {
    let o = h.override_offset();
    &stream[o..o + h.override_bytes() as usize]
}

/// Writes override records (strictly increasing ids).
pub fn encode_overrides(h: &Header, overrides: &[Override]) -> Vec<u8> {
    let mut w = BitWriter::new();
    for o in overrides {
        w.write(o.id as u64, h.vertex_id_bits());
        for c in o.q {
            w.write(c as u64, h.quant_bits as u32);
        }
    }
    w.finish().0
}

/// Reads the override section (`h.override_count` records).
pub fn decode_overrides(h: &Header, bytes: &[u8]) -> Result<Vec<Override>, FormatError> {
    match decode_overrides_partial(h, bytes) {
        (v, None) => Ok(v),
        (_, Some(e)) => Err(e),
    }
}

/// [`decode_overrides`] that keeps the records before an error.
pub fn decode_overrides_partial(h: &Header, bytes: &[u8]) -> (Vec<Override>, Option<FormatError>) {
    let mut out: Vec<Override> = Vec::with_capacity(h.override_count as usize);
    let e = decode_overrides_into(h, bytes, &mut out).err();
    (out, e)
}

fn decode_overrides_into(h: &Header, bytes: &[u8], out: &mut Vec<Override>) -> Result<(), FormatError> {
    let n = h.override_count as usize;
    let mut r = BitReader::new(bytes, n as u64 * override_bits(h));
    for k in 0..n {
        let at = r.pos();
        let cut = |_| bad(k as u32, at, "the override section ends inside a record");
        let id = r.read(h.vertex_id_bits()).map_err(cut)? as u32;
        if id >= h.vertex_count || out.last().is_some_and(|o| o.id >= id) {
            return Err(bad(id, at, "override ids must increase and name a vertex of the stream"));
        }
        let mut q = [0u32; 3];
        for c in q.iter_mut() {
            *c = r.read(h.quant_bits as u32).map_err(cut)? as u32;
        }
        out.push(Override { id, q });
    }
    Ok(())
}

/// Values with the overrides applied.
pub fn apply_overrides(values: &mut [Values], overrides: &[Override]) {
    for o in overrides {
        values[o.id as usize][..3].copy_from_slice(&o.q);
    }
}

/// Values as a version 1 record (coordinates and 5:5:5 colour word).
pub fn record_of_values(v: &Values) -> ([u32; 3], u16) {
    ([v[0], v[1], v[2]], ((v[3] << 10) | (v[4] << 5) | v[5]) as u16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_widths() {
        assert_eq!(signed_width(0), 0);
        assert_eq!(signed_width(-1), 1);
        assert_eq!(signed_width(1), 2);
        assert_eq!(signed_width(-2), 2);
        assert_eq!(signed_width(2), 3);
        assert_eq!(signed_width(65535), 17);
        assert_eq!(signed_width(-65535), 17);
    }
}
