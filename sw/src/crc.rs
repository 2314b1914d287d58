//! In-place updates of the stream's CRC-32: the CRC is linear, so flipping bits changes it by the CRC of
//! the flip pattern alone. The shift over the bytes after a change is a multiplication by x^(8n) mod P,
//! which `crc32fast`'s `combine` (zlib's crc32_combine) does in O(log n).

use crc32fast::Hasher;

const POLY: u32 = 0xEDB8_8320;

/// CRC register of the single byte `x` from a zero register (the table entry of the reflected CRC).
fn byte_term(x: u8) -> u32 {
    let mut r = x as u32;
    for _ in 0..8 {
        r = if r & 1 != 0 { (r >> 1) ^ POLY } else { r >> 1 };
    }
    r
}

/// Multiplies a CRC register by x^(8n) mod P: the effect of n zero bytes.
fn shift(r: u32, n: u64) -> u32 {
    let mut h = Hasher::new_with_initial_len(r, 0);
    h.combine(&Hasher::new_with_initial_len(0, n));
    h.finalize()
}

/// The change to the CRC-32 of a `len`-byte message when byte `at` is XORed with `x`.
pub fn delta(len: u64, at: u64, x: u8) -> u32 {
    debug_assert!(at < len);
    if x == 0 {
        return 0;
    }
    shift(byte_term(x), len - at - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delta_matches_recomputation() {
        let mut msg: Vec<u8> = (0..5000u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
        let mut crc = crc32fast::hash(&msg);
        for (at, x) in [(0usize, 1u8), (4999, 0x80), (1234, 0xff), (2500, 0x10), (17, 0x42)] {
            crc ^= delta(msg.len() as u64, at as u64, x);
            msg[at] ^= x;
            assert_eq!(crc, crc32fast::hash(&msg), "flip at {at}");
        }
    }
}
