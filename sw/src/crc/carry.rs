//! Table-driven CRC-32 carries: the change of flipped status bits carried to the end of the stream's
//! prefix (the editor's per-delete CRC update).
//!
//! [`crate::crc`] carries a change over n bytes by a product of up to six `x^(8n)` factors, 32 shift
//! steps each; a delete flips a handful of status bits in a stream of megabytes, so that was most of
//! the cost of its CRC update (about 10 full products per delete). Here a carry over 2^k bytes is one
//! multiplication by the constant `x^(8 * 2^k)`, done with eight nibble lookups in that constant's
//! table, so a carry over n bytes costs popcount(n) of them. The tables (16 KiB, shared by all
//! sessions) are built once from [`crate::crc::shift`], and the results are the same.

use std::sync::OnceLock;

/// Carries over up to 2^LEVELS - 1 bytes use the tables; longer ones [`crate::crc::shift`].
const LEVELS: usize = 32;

struct Tables {
    /// `carry[k][j][n]`: the register whose nibble `j` is `n` (the others zero) times `x^(8 * 2^k)`.
    carry: [[[u32; 16]; 8]; LEVELS],
    /// The register of one byte `x` from a zero register.
    byte: [u32; 256],
}

fn tables() -> &'static Tables {
    static TABLES: OnceLock<Box<Tables>> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut t = Box::new(Tables { carry: [[[0; 16]; 8]; LEVELS], byte: [0; 256] });
        for (k, level) in t.carry.iter_mut().enumerate() {
            let f = crate::crc::shift_factor(1 << k);
            for (j, row) in level.iter_mut().enumerate() {
                for (n, e) in row.iter_mut().enumerate() {
                    *e = crate::crc::shift(f, (n as u32) << (4 * j));
                }
            }
        }
        for (x, e) in t.byte.iter_mut().enumerate() {
            *e = crate::crc::delta(1, 0, x as u8);
        }
        t
    })
}

/// `r` carried over `n` bytes (`r * x^(8n)` modulo the CRC polynomial).
fn carry(t: &Tables, r: u32, n: u64) -> u32 {
    if n >> LEVELS != 0 {
        return crate::crc::shift(crate::crc::shift_factor(n), r);
    }
    let (mut r, mut m) = (r, n);
    while m != 0 {
        let level = &t.carry[m.trailing_zeros() as usize];
        r = (0..8).fold(0, |acc, j| acc ^ level[j][((r >> (4 * j)) & 15) as usize]);
        m &= m - 1;
    }
    r
}

/// As [`crate::crc::delta_many`]: the change to the CRC-32 of a `len`-byte message when each (byte
/// `at`, XOR `x`) pair is applied, for pairs sorted by position.
pub fn delta_many(len: u64, changes: &[(u64, u8)]) -> u32 {
    let t = tables();
    let mut acc = 0u32;
    let mut last = None;
    for &(at, x) in changes {
        debug_assert!(at < len && last.is_none_or(|l| l <= at));
        if let Some(l) = last {
            acc = carry(t, acc, at - l);
        }
        acc ^= t.byte[x as usize];
        last = Some(at);
    }
    last.map_or(0, |l| carry(t, acc, len - l - 1))
}

/// `crc` carried over `n` bytes, as `crate::crc::shift(crate::crc::shift_factor(n), crc)`.
pub fn shift(crc: u32, n: u64) -> u32 {
    carry(tables(), crc, n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::SplitMix64;

    #[test]
    fn agrees_with_the_crc_module() {
        let mut rng = SplitMix64(0xc4c_0001);
        for round in 0..300 {
            let len = 1 + rng.below(if round % 3 == 0 { 1 << 40 } else { 1 << 22 });
            let mut changes: Vec<(u64, u8)> =
                (0..rng.below(9)).map(|_| (rng.below(len), 1u8 << rng.below(8))).collect();
            changes.sort_unstable_by_key(|c| c.0);
            assert_eq!(delta_many(len, &changes), crate::crc::delta_many(len, &changes), "{len} {changes:?}");
            let (crc, n) = (rng.below(1 << 32) as u32, rng.below(len));
            assert_eq!(shift(crc, n), crate::crc::shift(crate::crc::shift_factor(n), crc), "{crc} {n}");
        }
    }
}
