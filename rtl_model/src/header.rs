//! The header unit: captures the 96 header bytes from the memory return path (112 for format version
//! 2, whose last 16 it asks the fetch unit for once it has seen the version), checks them in one cycle
//! (docs/format.md sections 1 and 6.1) and holds the parsed fields for the other stages.

pub use crate::format::{id_bits, CRC_LEN, FLAG_COLOURS, FLAG_STATUS_BITS, HEADER_LEN, HEADER_LEN_V2, MAX_VERTICES};
use crate::format::{BLOCK, MAX_WINDOW_BITS, WIDTH_BITS};
pub use crate::ports::Hdr;
use crate::ports::{HdrIn, HdrOut, StreamId};
use crate::types::{ErrorCode, HeaderCheck};

/// `hdr.state`: collecting, checking, checked (ok or bad).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HdrState {
    /// Collecting header bytes.
    #[default]
    Collect,
    /// All 96 bytes in: the check runs this cycle.
    Check,
    /// The check passed: the fields and the values derived from them.
    Ok(Hdr),
    /// The check failed: (code, detail).
    Bad(ErrorCode, u64),
}

/// HDR: collects the 96 header bytes from the memory responses and checks them in one cycle.
#[derive(Clone, Copy, Debug)]
pub struct HeaderUnit {
    /// The header bytes collected so far.
    pub bytes: [u8; 112],
    /// How many of them have arrived.
    pub got: u32,
    /// Collect, check, ok or bad.
    pub state: HdrState,
}

impl Default for HeaderUnit {
    fn default() -> Self {
        HeaderUnit { bytes: [0; 112], got: 0, state: HdrState::Collect }
    }
}

fn u16le(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}
fn u32le(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}
fn u64le(b: &[u8], o: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[o..o + 8]);
    u64::from_le_bytes(a)
}

/// The header's version field, once its bytes are in.
pub fn version_of(b: &[u8; 112]) -> u16 {
    u16le(b, 4)
}

/// The header checks (combinational in hardware). `len` is the stream length from the DMA descriptor;
/// `window_bits` the window RAM's (version 2).
pub fn check_header(
    b: &[u8; 112],
    len: u64,
    depth: u32,
    mem_latency: u32,
    word_bytes: u32,
    window_bits: u32,
) -> Result<Hdr, (ErrorCode, u64)> {
    let bad = |c: HeaderCheck| Err((ErrorCode::HeaderInvalid, c as u64));
    if len < HEADER_LEN + CRC_LEN {
        return bad(HeaderCheck::TooShort);
    }
    if b[0..4] != *b"CDEB" {
        return bad(HeaderCheck::Magic);
    }
    let version = u16le(b, 4);
    if !(1..=2).contains(&version) {
        return bad(HeaderCheck::Version);
    }
    let v2 = version == 2;
    if v2 && len < HEADER_LEN_V2 + CRC_LEN {
        return bad(HeaderCheck::TooShort);
    }
    let flags = u16le(b, 6);
    if flags & !(FLAG_STATUS_BITS | FLAG_COLOURS) != 0 {
        return bad(HeaderCheck::Flags);
    }
    let quant_bits = b[8];
    if !(1..=16).contains(&quant_bits) {
        return bad(HeaderCheck::QuantBits);
    }
    let window = b[9];
    if (!v2 && window != 0) || b[10..16].iter().any(|&x| x != 0) || (v2 && b[108..112].iter().any(|&x| x != 0)) {
        return bad(HeaderCheck::Reserved);
    }
    if v2 && !(1..=MAX_WINDOW_BITS).contains(&window) {
        return bad(HeaderCheck::Window);
    }
    let f = |i: usize| f64::from_bits(u64le(b, 16 + 8 * i));
    for i in 0..6 {
        if !f(i).is_finite() {
            return bad(HeaderCheck::BboxNotFinite);
        }
    }
    for i in 0..3 {
        if f(3 + i) < f(i) {
            return bad(HeaderCheck::BboxOrder);
        }
    }
    let vertex_count = u32le(b, 64);
    let triangle_count = u32le(b, 68);
    let command_count = u32le(b, 72);
    let component_count = u32le(b, 76);
    let max_frontier = u32le(b, 80);
    let isolated = u32le(b, 84);
    let command_bits = u64le(b, 88);
    if vertex_count > MAX_VERTICES {
        return bad(HeaderCheck::VertexCount);
    }
    if isolated > vertex_count {
        return bad(HeaderCheck::Isolated);
    }
    if command_count as u64 > command_bits {
        return bad(HeaderCheck::CommandCount);
    }
    if triangle_count > command_count {
        return bad(HeaderCheck::TriangleCount);
    }
    if component_count > triangle_count {
        return bad(HeaderCheck::ComponentCount);
    }
    if max_frontier as u64 > command_count as u64 + 3 {
        return bad(HeaderCheck::MaxFrontier);
    }
    let colours = flags & FLAG_COLOURS != 0;
    let record_bits = 3 * quant_bits as u32 + if colours { 16 } else { 0 };
    let ids = id_bits(vertex_count);
    let (vertex_bits, override_count) = if v2 { (u64le(b, 96), u32le(b, 104)) } else { (0, 0) };
    if override_count > vertex_count {
        return bad(HeaderCheck::OverrideCount);
    }
    if v2 {
        // The fewest and most bits vertex_count records can take (block widths alone, every residual
        // at its channel's widest).
        let ch = if colours { 6u64 } else { 3 };
        let heads = (vertex_count as u64).div_ceil(BLOCK as u64) * WIDTH_BITS as u64 * ch;
        let widest = 3 * (quant_bits as u64 + 1) + if colours { 18 } else { 0 };
        if vertex_bits < heads || vertex_bits > heads + vertex_count as u64 * widest {
            return bad(HeaderCheck::VertexBits);
        }
    }
    let head_len = if v2 { HEADER_LEN_V2 } else { HEADER_LEN };
    let va_bytes = if v2 { vertex_bits.div_ceil(8) } else { (vertex_count as u64 * record_bits as u64).div_ceil(8) };
    let cmd_bytes = command_bits.div_ceil(8);
    let ovr_bits = ids + 3 * quant_bits as u32;
    let ovr_bytes = (override_count as u64 * ovr_bits as u64).div_ceil(8);
    let expected = (head_len as u128) + va_bytes as u128 + cmd_bytes as u128 + ovr_bytes as u128 + CRC_LEN as u128;
    if expected != len as u128 {
        return bad(HeaderCheck::Length);
    }
    // The hardware's own limit: a window larger than the window RAM.
    if v2 && window as u32 > window_bits {
        return bad(HeaderCheck::Window);
    }
    // The hardware's own limit: a stream whose frontier needs more entries than the RAM has.
    if max_frontier > depth {
        return Err((ErrorCode::FrontierOverflow, ((max_frontier as u64) << 32) | depth as u64));
    }
    let wb = word_bytes as u64;
    let budget = 65_536u64
        .saturating_add(2 * (mem_latency as u64 + 4) * (len / wb + 16))
        .saturating_add(command_bits.saturating_mul(32))
        .saturating_add(2 * vertex_count as u64);
    let cmd_off = head_len + va_bytes;
    Ok(Hdr {
        version,
        window_bits: if v2 { window } else { 0 },
        vertex_bits,
        override_count,
        vtx_off: head_len,
        ovr_off: cmd_off + cmd_bytes,
        ovr_bits,
        flags,
        quant_bits,
        vertex_count,
        triangle_count,
        command_count,
        component_count,
        max_frontier,
        isolated,
        command_bits,
        record_bits,
        cmd_off,
        len,
        id_bits: ids,
        traversed: vertex_count - isolated,
        limit: (depth as u64).min(max_frontier as u64),
        budget,
    })
}

impl HeaderUnit {
    /// The checked header, once the check has passed.
    #[inline]
    pub fn checked(&self) -> Option<&Hdr> {
        match &self.state {
            HdrState::Ok(h) => Some(h),
            _ => None,
        }
    }

    /// `hdr.more`: 96 bytes in, a version 2 header: the fetch unit goes on to byte 112.
    #[inline]
    pub fn more(&self) -> bool {
        self.state == HdrState::Collect && self.got >= 96 && version_of(&self.bytes) == 2
    }

    /// The outputs (registered).
    #[inline]
    pub fn out(&self) -> HdrOut<'_> {
        HdrOut {
            hdr: self.checked(),
            error: match self.state {
                HdrState::Bad(code, detail) => Some((code, detail)),
                _ => None,
            },
            active: !matches!(self.state, HdrState::Collect | HdrState::Ok(_)),
        }
    }

    /// The next state, or None when it does not change (the common case, saving a copy).
    #[inline]
    pub fn next(&self, i: &HdrIn) -> Option<HeaderUnit> {
        match self.state {
            HdrState::Collect | HdrState::Check => {}
            _ => return None,
        }
        if self.state == HdrState::Collect && !i.rsp.is_some_and(|r| r.stream == StreamId::Header) {
            return None;
        }
        let mut n = *self;
        match self.state {
            HdrState::Collect => {
                if let Some(r) = i.rsp {
                    if r.stream == StreamId::Header {
                        let wb = i.word_bytes as usize;
                        let base = r.addr as usize * wb;
                        for i in 0..wb {
                            let a = base + i;
                            if a < 112 {
                                n.bytes[a] = (r.data >> (120 - 8 * i)) as u8;
                            }
                        }
                        n.got += wb as u32;
                        // Version 1 is checked after 96 bytes; version 2 after 112.
                        let need = if version_of(&n.bytes) == 2 { 112 } else { 96 };
                        if n.got >= need {
                            n.state = HdrState::Check;
                        }
                    }
                }
            }
            HdrState::Check => {
                n.state =
                    match check_header(&self.bytes, i.stream_len, i.depth, i.read_latency, i.word_bytes, i.window_bits)
                    {
                        Ok(h) => HdrState::Ok(h),
                        Err((c, d)) => HdrState::Bad(c, d),
                    }
            }
            _ => {}
        }
        Some(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::{build, Spec, C};

    fn good() -> Vec<u8> {
        build(&Spec::plain(4), &[C::start(), C::new(), C::cl(), C::cb(), C::End])
    }
    fn check(s: &[u8]) -> Result<Hdr, (ErrorCode, u64)> {
        let mut b = [0u8; 112];
        let n = s.len().min(96);
        b[..n].copy_from_slice(&s[..n]);
        check_header(&b, s.len() as u64, 4096, 16, 8, 12)
    }

    #[test]
    fn accepts_a_good_header() {
        let s = good();
        let h = check(&s).unwrap();
        assert_eq!((h.vertex_count, h.triangle_count, h.command_count, h.component_count), (4, 4, 5, 1));
        assert_eq!(h.cmd_off, 96 + 24);
        assert_eq!(h.id_bits, 2);
        assert_eq!(h.limit, 4);
        assert!(h.budget > 65_536);
    }

    #[test]
    fn each_rule() {
        let cases: Vec<(usize, Vec<u8>, HeaderCheck)> = vec![
            (0, b"CDEX".to_vec(), HeaderCheck::Magic),
            (4, 3u16.to_le_bytes().to_vec(), HeaderCheck::Version),
            (6, 4u16.to_le_bytes().to_vec(), HeaderCheck::Flags),
            (8, vec![0], HeaderCheck::QuantBits),
            (8, vec![17], HeaderCheck::QuantBits),
            (12, vec![1], HeaderCheck::Reserved),
            (16, f64::NAN.to_le_bytes().to_vec(), HeaderCheck::BboxNotFinite),
            (40, f64::INFINITY.to_le_bytes().to_vec(), HeaderCheck::BboxNotFinite),
            (40, (-1.0f64).to_le_bytes().to_vec(), HeaderCheck::BboxOrder),
            (64, (u32::MAX).to_le_bytes().to_vec(), HeaderCheck::VertexCount),
            (84, 5u32.to_le_bytes().to_vec(), HeaderCheck::Isolated),
            (72, 1000u32.to_le_bytes().to_vec(), HeaderCheck::CommandCount),
            (68, 6u32.to_le_bytes().to_vec(), HeaderCheck::TriangleCount),
            (76, 5u32.to_le_bytes().to_vec(), HeaderCheck::ComponentCount),
            (80, 9u32.to_le_bytes().to_vec(), HeaderCheck::MaxFrontier),
            (88, 40u64.to_le_bytes().to_vec(), HeaderCheck::Length),
            (88, u64::MAX.to_le_bytes().to_vec(), HeaderCheck::Length),
            (88, 3u64.to_le_bytes().to_vec(), HeaderCheck::CommandCount),
        ];
        for (off, bytes, want) in cases {
            let mut s = good();
            s[off..off + bytes.len()].copy_from_slice(&bytes);
            assert_eq!(check(&s), Err((ErrorCode::HeaderInvalid, want as u64)), "{want:?}");
        }
        assert_eq!(check(&good()[..99]), Err((ErrorCode::HeaderInvalid, HeaderCheck::TooShort as u64)));
        let mut s = good();
        s.push(0);
        assert_eq!(check(&s), Err((ErrorCode::HeaderInvalid, HeaderCheck::Length as u64)));
        // Deeper than the RAM.
        let s = good();
        let mut b = [0u8; 112];
        b[..96].copy_from_slice(&s[..96]);
        assert_eq!(check_header(&b, s.len() as u64, 2, 16, 8, 12), Err((ErrorCode::FrontierOverflow, (4 << 32) | 2)));
    }
}
