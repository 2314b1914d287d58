//! In-place updates of the stream's CRC-32: the CRC is linear, so flipping bits changes it by the CRC of
//! the flip pattern alone. Carrying that pattern over the n bytes that follow it is a multiplication by
//! x^(8n) modulo the CRC polynomial, done here in O(log n) with a table of x^(2^k) (as zlib's
//! crc32_combine does), so an edit costs a few hundred operations however long the stream is.
//! [`carry`] does the same carries by nibble tables, for the editor's per-delete updates.

pub mod carry;

const POLY: u32 = 0xEDB8_8320;

/// a * b modulo the CRC polynomial, in the reflected bit order the CRC uses. Branch-free (the bits of
/// `a` are data, so branching on them mispredicts about half the time).
#[inline]
fn multmodp(a: u32, mut b: u32) -> u32 {
    let mut p = 0u32;
    for i in (0..32).rev() {
        p ^= b & ((a >> i) & 1).wrapping_neg();
        b = (b >> 1) ^ (POLY & (b & 1).wrapping_neg());
    }
    p
}

/// x^(2^k) modulo the polynomial, k = 0..64 (x is 1 << 30 in the reflected order).
fn x2n_table() -> &'static [u32; 64] {
    static TABLE: std::sync::OnceLock<[u32; 64]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [0u32; 64];
        let mut p = 1u32 << 30;
        for slot in t.iter_mut() {
            *slot = p;
            p = multmodp(p, p);
        }
        t
    })
}

/// x^(8 d 256^k) modulo the polynomial for k = 0..6 and d = 0..256: x^(8n) is then a product of one
/// entry per base-256 digit of n (6 multiplications instead of one per bit).
fn digit_table() -> &'static [[u32; 256]; 6] {
    static TABLE: std::sync::OnceLock<Box<[[u32; 256]; 6]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let t2 = x2n_table();
        let mut t = Box::new([[0u32; 256]; 6]);
        for (k, row) in t.iter_mut().enumerate() {
            // x^(8 * 256^k) = x^(2^(3 + 8k)).
            let step = t2[3 + 8 * k];
            let mut p = 1u32 << 31;
            for slot in row.iter_mut() {
                *slot = p;
                p = multmodp(step, p);
            }
        }
        t
    })
}

/// x^(8n) modulo the polynomial.
fn x8nmodp(n: u64) -> u32 {
    debug_assert!(n < 1 << 48);
    let t = digit_table();
    let mut p: Option<u32> = None; // x^0 until the first non-zero digit
    let mut m = n;
    let mut k = 0;
    while m != 0 {
        let d = (m & 255) as usize;
        if d != 0 {
            p = Some(p.map_or(t[k][d], |p| multmodp(t[k][d], p)));
        }
        m >>= 8;
        k += 1;
    }
    p.unwrap_or(1u32 << 31)
}

/// CRC register of the single byte `x` from a zero register (the table entry of the reflected CRC).
fn byte_term(x: u8) -> u32 {
    let mut r = x as u32;
    for _ in 0..8 {
        r = (r >> 1) ^ (POLY & (r & 1).wrapping_neg());
    }
    r
}

/// The change to the CRC-32 of a `len`-byte message when byte `at` is XORed with `x`.
pub fn delta(len: u64, at: u64, x: u8) -> u32 {
    debug_assert!(at < len);
    if x == 0 {
        return 0;
    }
    multmodp(x8nmodp(len - at - 1), byte_term(x))
}

/// The factor that carries a CRC over `n` zero bytes (x^(8n) mod P); apply it with [`shift`].
pub fn shift_factor(n: u64) -> u32 {
    x8nmodp(n)
}

/// Carries `crc` over the bytes a [`shift_factor`] stands for.
pub fn shift(factor: u32, crc: u32) -> u32 {
    multmodp(factor, crc)
}

/// The change to the CRC-32 of a `len`-byte message when each (byte `at`, XOR `x`) pair is applied, for
/// pairs sorted by position: Horner's rule carries the sum from one change to the next, so nearby
/// changes cost a short shift each and only the last one pays the full distance to the end.
pub fn delta_many(len: u64, changes: &[(u64, u8)]) -> u32 {
    let mut acc = 0u32;
    let mut last = None;
    for &(at, x) in changes {
        debug_assert!(at < len && last.is_none_or(|l| l <= at));
        if let Some(l) = last {
            if at != l {
                acc = multmodp(x8nmodp(at - l), acc);
            }
        }
        acc ^= byte_term(x);
        last = Some(at);
    }
    match last {
        Some(l) => multmodp(x8nmodp(len - l - 1), acc),
        None => 0,
    }
}

/// CRC-32 of A followed by B, from crc(A), crc(B) and B's length.
pub fn combine(crc_a: u32, crc_b: u32, len_b: u64) -> u32 {
    multmodp(x8nmodp(len_b), crc_a) ^ crc_b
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

    #[test]
    fn shift_factors_agree_with_repeated_squaring() {
        // x^(8n) by digits against x^(8n) by bits.
        for n in [0u64, 1, 2, 255, 256, 257, 65_535, 65_536, 1 << 20, (1 << 33) + 12_345, (1 << 47) - 1] {
            let t = x2n_table();
            let mut p = 1u32 << 31;
            let (mut m, mut k) = (n, 3);
            while m != 0 {
                if m & 1 != 0 {
                    p = multmodp(t[k & 63], p);
                }
                m >>= 1;
                k += 1;
            }
            assert_eq!(x8nmodp(n), p, "n = {n}");
        }
    }

    #[test]
    fn delta_many_matches_recomputation() {
        let mut msg: Vec<u8> = (0..3000u32).map(|i| (i.wrapping_mul(40503) >> 7) as u8).collect();
        let crc = crc32fast::hash(&msg);
        let changes = [(3u64, 0x10u8), (3, 0x01), (700, 0x80), (701, 0xff), (2999, 0x02)];
        for &(at, x) in &changes {
            msg[at as usize] ^= x;
        }
        assert_eq!(crc ^ delta_many(3000, &changes), crc32fast::hash(&msg));
        assert_eq!(delta_many(3000, &[]), 0);
    }

    #[test]
    fn combine_matches_concatenation() {
        let a: Vec<u8> = (0..777u32).map(|i| (i * 7) as u8).collect();
        let b: Vec<u8> = (0..1234u32).map(|i| (i * 13 + 5) as u8).collect();
        let ab: Vec<u8> = a.iter().chain(&b).copied().collect();
        assert_eq!(combine(crc32fast::hash(&a), crc32fast::hash(&b), b.len() as u64), crc32fast::hash(&ab));
        assert_eq!(combine(crc32fast::hash(&a), crc32fast::hash(&[]), 0), crc32fast::hash(&a));
    }
}
