//! A 256-bit MSB-first shift register: the bit aligners of the command decoder and the vertex channel;
//! and the ring-index helper of the FIFOs.

/// Bits enter at the bottom (after the `n` valid ones) and leave at the top. Held as four 64-bit
/// limbs, most significant first; the bits past the valid ones are zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BitBuf {
    l: [u64; 4],
    n: u32,
}

impl BitBuf {
    /// Capacity in bits.
    pub const CAP: u32 = 256;

    /// Valid bits held.
    #[inline]
    pub fn len(&self) -> u32 {
        self.n
    }
    /// No valid bit held.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The top 128 bits (valid ones: `min(len, 128)`, the rest zero).
    #[inline]
    pub fn peek(&self) -> u128 {
        ((self.l[0] as u128) << 64) | self.l[1] as u128
    }
    /// Drops the top `k` bits (k <= len, k <= 128).
    #[inline]
    pub fn consume(&mut self, k: u32) {
        debug_assert!(k <= self.n && k <= 128);
        if k == 0 {
            return;
        }
        let mut l = self.l;
        let mut s = k;
        while s >= 64 {
            l = [l[1], l[2], l[3], 0];
            s -= 64;
        }
        if s > 0 {
            l = [
                (l[0] << s) | (l[1] >> (64 - s)),
                (l[1] << s) | (l[2] >> (64 - s)),
                (l[2] << s) | (l[3] >> (64 - s)),
                l[3] << s,
            ];
        }
        self.l = l;
        self.n -= k;
    }
    /// Appends the top `nb` bits of `bits` (MSB-aligned, the rest zero); needs `len + nb <= 256`.
    #[inline]
    pub fn append(&mut self, bits: u128, nb: u32) {
        debug_assert!(nb <= 128 && self.n + nb <= Self::CAP);
        if nb == 0 {
            return;
        }
        let bits = if nb == 128 { bits } else { bits & !(u128::MAX >> nb) };
        let (bh, bl) = ((bits >> 64) as u64, bits as u64);
        // The 192-bit value [bh, bl, 0] shifted right by n % 64, ORed into limbs n / 64 ..; what would
        // fall past the last limb is zero (n + nb <= 256).
        let q = (self.n / 64) as usize;
        let r = self.n % 64;
        let x = if r == 0 { [bh, bl, 0] } else { [bh >> r, (bh << (64 - r)) | (bl >> r), bl << (64 - r)] };
        for (i, v) in x.into_iter().enumerate() {
            if q + i < 4 {
                self.l[q + i] |= v;
            }
        }
        self.n += nb;
    }
}

/// `i mod cap` for `i < 2 cap` (ring indices) without a division.
#[inline]
pub fn wrap(i: usize, cap: usize) -> usize {
    if i >= cap {
        i - cap
    } else {
        i
    }
}

/// The top `k` bits of `x` as an integer (k <= 64).
#[inline]
pub fn top(x: u128, k: u32) -> u64 {
    if k == 0 {
        0
    } else {
        (x >> (128 - k)) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn append_consume_round_trip() {
        let mut b = BitBuf::default();
        // Append 3-bit groups 0..80 and read them back, crossing the 128-bit boundary.
        let mut expect = Vec::new();
        let mut x = 0u64;
        for i in 0..80u64 {
            let v = (i * 5 + 3) & 7;
            expect.push(v);
            if b.len() + 3 > BitBuf::CAP {
                break;
            }
            b.append((v as u128) << 125, 3);
            x += 1;
        }
        assert_eq!(b.len() as u64, 3 * x);
        for &v in expect.iter().take(x as usize) {
            assert_eq!(top(b.peek(), 3), v);
            b.consume(3);
        }
        assert!(b.is_empty());
    }

    #[test]
    fn full_width_appends() {
        let mut b = BitBuf::default();
        b.append(u128::MAX, 128);
        b.append(1u128 << 127, 128);
        assert_eq!(b.len(), 256);
        b.consume(128);
        assert_eq!(b.peek(), 1u128 << 127);
        b.consume(1);
        assert_eq!(b.peek(), 0);
        assert_eq!(b.len(), 127);
    }
}
