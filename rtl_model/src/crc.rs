//! CRC-32 (IEEE 802.3, reflected, the zlib/PNG CRC) as the stream checker computes it: two engines fed
//! word by word from the memory return path, combined at the end (see docs/rtl.md, "Integrity").

const fn make_table() -> [u32; 256] {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
}

/// The CRC-32 byte table (reflected polynomial 0xEDB88320).
pub static TABLE: [u32; 256] = make_table();

const fn make_slices() -> [[u32; 256]; 8] {
    let t0 = make_table();
    let mut t = [[0u32; 256]; 8];
    t[0] = t0;
    let mut k = 1;
    while k < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = t[k - 1][i];
            t[k][i] = (prev >> 8) ^ t0[(prev & 0xff) as usize];
            i += 1;
        }
        k += 1;
    }
    t
}

/// Slicing-by-8 tables: eight bytes a step (a model speed-up; hardware uses an XOR tree per word).
static SLICE: [[u32; 256]; 8] = make_slices();

/// Advances a raw state over the 8 bytes of `x`, first byte in the top 8 bits.
#[inline]
pub fn update8(s: u32, x: u64) -> u32 {
    let b = x.to_be_bytes();
    let lo = s ^ u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    SLICE[7][(lo & 0xff) as usize]
        ^ SLICE[6][((lo >> 8) & 0xff) as usize]
        ^ SLICE[5][((lo >> 16) & 0xff) as usize]
        ^ SLICE[4][(lo >> 24) as usize]
        ^ SLICE[3][b[4] as usize]
        ^ SLICE[2][b[5] as usize]
        ^ SLICE[1][b[6] as usize]
        ^ SLICE[0][b[7] as usize]
}

/// Advances a raw state over the bytes `[from, to)` of an MSB-aligned word.
#[inline]
pub fn update_word(mut s: u32, data: u128, from: u64, to: u64) -> u32 {
    let mut i = from;
    while i + 8 <= to {
        s = update8(s, (data << (8 * i as u32) >> 64) as u64);
        i += 8;
    }
    while i < to {
        s = TABLE[((s ^ (data >> (120 - 8 * i as u32)) as u32) & 0xff) as usize] ^ (s >> 8);
        i += 1;
    }
    s
}

/// Advances a raw CRC state (no init or xor-out applied) over bytes.
#[inline]
pub fn update(mut s: u32, bytes: &[u8]) -> u32 {
    for &b in bytes {
        s = TABLE[((s ^ b as u32) & 0xff) as usize] ^ (s >> 8);
    }
    s
}

/// Advances a raw state over `n` zero bytes.
#[inline]
pub fn update_zeros(mut s: u32, n: u64) -> u32 {
    let mut k = n;
    while k >= 8 {
        s = update8(s, 0);
        k -= 8;
    }
    for _ in 0..k {
        s = TABLE[(s & 0xff) as usize] ^ (s >> 8);
    }
    s
}

/// The CRC-32 of a byte string (for tests and stream builders).
pub fn crc32(bytes: &[u8]) -> u32 {
    update(0xFFFF_FFFF, bytes) ^ 0xFFFF_FFFF
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn word_update_matches_bytes() {
        let bytes: Vec<u8> = (0..16u32).map(|i| (i * 37 + 5) as u8).collect();
        let mut data = 0u128;
        for (i, &b) in bytes.iter().enumerate() {
            data |= (b as u128) << (120 - 8 * i);
        }
        for from in 0..16u64 {
            for to in from..=16 {
                let want = update(0x1234_5678, &bytes[from as usize..to as usize]);
                assert_eq!(update_word(0x1234_5678, data, from, to), want, "{from}..{to}");
            }
        }
        assert_eq!(update_zeros(7, 21), update(7, &[0; 21]));
    }

    #[test]
    fn split_and_combine_equals_whole() {
        // CRC(A || B) = advance(CRC_raw(A), |B| zeros) ^ CRC_raw_from_zero(B): the two-engine checker.
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 + i / 13) as u8).collect();
        for split in [0usize, 1, 96, 500, 999, 1000] {
            let (a, b) = data.split_at(split);
            let va = update(0xFFFF_FFFF, a);
            let vc = update(0, b);
            let combined = update_zeros(va, b.len() as u64) ^ vc;
            assert_eq!(combined ^ 0xFFFF_FFFF, crc32(&data), "split {split}");
        }
    }
}

use crate::fetch::StreamId;
use crate::model::{Model, Wires};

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
    /// `Some(computed)` once every byte has been seen and combined.
    #[inline]
    pub fn result(&self, m: &Model) -> Option<u32> {
        let h = m.hdr.checked()?;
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
    pub fn next(&self, m: &Model, w: &Wires) -> Option<CrcUnit> {
        let hdr = m.hdr.checked();
        let zero_work = self.v_complete && self.zeros_left > 0;
        let completes = !self.v_complete && hdr.is_some_and(|h| self.v_bytes == h.cmd_off);
        if w.mem.is_none() && !zero_work && !completes {
            return None;
        }
        let mut n = *self;
        let wb = m.cfg.mem.word_bytes as u64;
        if let Some(r) = w.mem {
            let base = r.addr * wb;
            // The word's bytes [lo, hi) that fall in [from, to), as offsets in the word.
            let clip = |from: u64, to: u64| -> (u64, u64) {
                let lo = from.max(base).min(base + wb);
                let hi = to.min(base + wb).max(lo);
                (lo - base, hi - base)
            };
            match r.stream {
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
                let k = self.zeros_left.min(wb);
                n.v = update_zeros(self.v, k);
                n.zeros_left -= k;
            }
        }
        Some(n)
    }
}
