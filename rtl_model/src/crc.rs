//! CRC: the stream checker, two CRC-32 engines fed word by word from the memory return path, combined
//! at the end (see docs/rtl.md, "Integrity"). The CRC-32 functions are in [`crate::format`].

pub use crate::format::{crc32, update, update8, update_word, update_zeros, TABLE};
use crate::ports::{CrcIn, CrcOut, Hdr, StreamId};

/// Version 2: bytes of zero feed a cycle while at least that many are left.
pub const ZERO_FEED_V2: u64 = 256;

/// The stream checker. Engine V runs over the header and the vertex array (the bytes before the command
/// stream) from the CRC's init value; engine C over the command stream from 0; once V has seen all its
/// bytes it keeps running over zero bytes, one word a cycle, as many as the command stream has. By
/// linearity `V ^ C` is then the CRC register after the whole stream (docs/rtl.md, "Integrity").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CrcUnit {
    /// Engine V's CRC register (`crc.v`).
    pub v: u32,
    /// Engine C's CRC register (`crc.c`).
    pub c: u32,
    /// Bytes engine V has taken (header and vertex array).
    pub v_bytes: u64,
    /// Bytes engine C has taken.
    pub c_bytes: u64,
    /// Zero bytes engine V has still to run over (set once V is complete).
    pub zeros_left: u64,
    /// Engine V has taken all its bytes.
    pub v_complete: bool,
    /// The stored CRC-32 (the stream's last 4 bytes), as collected so far.
    pub stored: u32,
    /// How many of the stored CRC's bytes have arrived.
    pub stored_bytes: u32,
}

impl Default for CrcUnit {
    fn default() -> Self {
        CrcUnit {
            v: 0xFFFF_FFFF,
            c: 0,
            v_bytes: 0,
            c_bytes: 0,
            zeros_left: 0,
            v_complete: false,
            stored: 0,
            stored_bytes: 0,
        }
    }
}

impl CrcUnit {
    /// The outputs (registered; `hdr`: HDR's checked header, [`CrcIn::hdr`]).
    #[inline]
    pub fn out(&self, hdr: Option<&Hdr>) -> CrcOut {
        CrcOut { result: self.result(hdr), stored: self.stored, zero_feed: self.v_complete && self.zeros_left > 0 }
    }
    /// `Some(computed)` once every byte has been seen and combined.
    #[inline]
    pub fn result(&self, hdr: Option<&Hdr>) -> Option<u32> {
        let h = hdr?;
        let c_total = h.len - 4 - h.cmd_off;
        if self.v_complete && self.zeros_left == 0 && self.c_bytes == c_total && self.stored_bytes == 4 {
            Some(self.v ^ self.c ^ 0xFFFF_FFFF)
        } else {
            None
        }
    }
    /// The stored CRC-32.
    #[inline]
    pub fn stored(&self) -> u32 {
        self.stored
    }

    /// The next state, or None when nothing changes this cycle.
    #[inline]
    pub fn next(&self, i: &CrcIn) -> Option<CrcUnit> {
        let hdr = i.hdr;
        let zero_work = self.v_complete && self.zeros_left > 0;
        let completes = !self.v_complete && hdr.is_some_and(|h| self.v_bytes == h.cmd_off);
        if i.rsp.is_none() && !zero_work && !completes {
            return None;
        }
        let mut n = *self;
        let wb = i.word_bytes as u64;
        if let Some(r) = i.rsp {
            let base = r.addr * wb;
            // The word's bytes [lo, hi) that fall in [from, to), as offsets in the word.
            let clip = |from: u64, to: u64| -> (u64, u64) {
                let lo = from.max(base).min(base + wb);
                let hi = to.min(base + wb).max(lo);
                (lo - base, hi - base)
            };
            match r.stream {
                // The command stream's words carry the same bytes.
                StreamId::Override => {}
                StreamId::Header => {
                    let (a, b) = clip(0, 96);
                    n.v = update_word(n.v, r.data, a, b);
                    n.v_bytes += b - a;
                }
                StreamId::Vertex => {
                    if let Some(h) = hdr {
                        let (a, b) = clip(96, h.cmd_off);
                        n.v = update_word(n.v, r.data, a, b);
                        n.v_bytes += b - a;
                    }
                }
                StreamId::Command => {
                    if let Some(h) = hdr {
                        let (a, b) = clip(h.cmd_off, h.len - 4);
                        n.c = update_word(n.c, r.data, a, b);
                        n.c_bytes += b - a;
                        let (a, b) = clip(h.len - 4, h.len);
                        for i in a..b {
                            let byte = (r.data >> (120 - 8 * i as u32)) as u8;
                            n.stored |= (byte as u32) << (8 * (base + i + 4 - h.len));
                            n.stored_bytes += 1;
                        }
                    }
                }
            }
        }
        if let Some(h) = hdr {
            if completes {
                n.v_complete = true;
                n.zeros_left = h.len - 4 - h.cmd_off;
            } else if zero_work {
                // Version 2's vertex section streams in step with the commands, so engine V completes
                // only near END: its zero feed runs 256 bytes a cycle (one fixed 32 x 32 GF(2) matrix,
                // the same cost as a word's), the remainder a word a cycle. Version 1 keeps a word a
                // cycle (its vertex array completes early and the feed overlaps the decode).
                let step = if h.v2() && self.zeros_left >= ZERO_FEED_V2 { ZERO_FEED_V2 } else { wb };
                let k = self.zeros_left.min(step);
                n.v = update_zeros(self.v, k);
                n.zeros_left -= k;
            }
        }
        Some(n)
    }
}
