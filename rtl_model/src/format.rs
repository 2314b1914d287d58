//! docs/format.md as constants and pure functions, shared by the stages and the stream builder: the
//! header layout constants, the OLD id width, the REF payload tables and the CRC-32. A leaf module.

/// Header length in bytes (format version 1, and the part every version shares).
pub const HEADER_LEN: u64 = 96;
/// Format version 2's header length in bytes.
pub const HEADER_LEN_V2: u64 = 112;
/// Version 2: vertex records per block of the vertex section.
pub const BLOCK: u32 = 16;
/// Version 2: bits of a channel's residual width in a block header.
pub const WIDTH_BITS: u32 = 5;
/// Version 2: the largest `window_bits` a stream may declare.
pub const MAX_WINDOW_BITS: u8 = 24;
/// Length of the stored CRC-32 at the end of the stream.
pub const CRC_LEN: u64 = 4;
/// Header flag: every face command carries a status bit (STATUS_BITS).
pub const FLAG_STATUS_BITS: u16 = 1;
/// Header flag: vertex records carry a colour.
pub const FLAG_COLOURS: u16 = 2;
/// The largest vertex count: 2^31 - 2 (ids are below 2^31 - 2; 2^31 - 1 stays free).
pub const MAX_VERTICES: u32 = (1 << 31) - 2;

/// Bits of an OLD id for `n` vertices: `max(1, ceil(log2 n))`.
pub fn id_bits(n: u32) -> u32 {
    if n <= 2 {
        1
    } else {
        32 - (n - 1).leading_zeros()
    }
}

/// REF short forms `0s`: (d, kill_right, kill_left).
pub const REF_SHORT: [(i64, u8, u8); 2] = [(-2, 1, 0), (3, 0, 1)];
/// REF near forms `10nnn`.
pub const REF_NEAR: [(i64, u8, u8); 8] =
    [(3, 0, 0), (4, 0, 0), (-3, 1, 0), (4, 0, 1), (5, 0, 1), (-3, 0, 0), (-2, 0, 0), (5, 0, 0)];

// CRC-32 (IEEE 802.3, reflected, the zlib/PNG CRC): the functions the CRC stage's engines use.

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

    #[test]
    fn id_bits_rule() {
        assert_eq!([0, 1, 2, 3, 4, 5, 8, 9].map(id_bits), [1, 1, 1, 2, 2, 3, 3, 4]);
        assert_eq!(id_bits(MAX_VERTICES), 31);
    }
}
