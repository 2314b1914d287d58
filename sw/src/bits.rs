//! MSB-first bit writer and a fallible bit reader over a byte slice.
//!
//! The reader is hand-rolled rather than built on `bitvec` because the golden decoder's throughput target
//! needs a 64-bit peek window; `bitvec` is used where single bits are flipped in place (the editor).

/// Appends bits MSB-first into bytes.
#[derive(Clone, Debug, Default)]
pub struct BitWriter {
    bytes: Vec<u8>,
    acc: u64,
    acc_bits: u32,
}

impl BitWriter {
    /// An empty writer.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty writer with room for `bytes` bytes.
    pub fn with_capacity(bytes: usize) -> Self {
        BitWriter { bytes: Vec::with_capacity(bytes), ..Self::default() }
    }

    /// Writes the low `n` bits of `value`, most significant first. `n <= 57`.
    #[inline]
    pub fn write(&mut self, value: u64, n: u32) {
        debug_assert!(n <= 57);
        if n == 0 {
            return;
        }
        let v = value & ((1u64 << n) - 1);
        // Fewer than 8 bits wait in `acc`, so at most 64 after the new ones.
        self.acc = (self.acc << n) | v;
        self.acc_bits += n;
        if self.acc_bits >= 8 {
            // The whole bytes, at once: all eight bytes of the left-aligned bits are appended with
            // one store and the length cut back to the whole ones (a push per byte was most of the
            // encoder's vertex-array time).
            let whole = (self.acc_bits / 8) as usize;
            let top = self.acc << (64 - self.acc_bits);
            let len = self.bytes.len();
            self.bytes.extend_from_slice(&top.to_be_bytes());
            self.bytes.truncate(len + whole);
            self.acc_bits -= 8 * whole as u32;
        }
        self.acc &= (1u64 << self.acc_bits) - 1;
    }

    /// Appends one bit.
    pub fn write_bit(&mut self, b: bool) {
        self.write(b as u64, 1);
    }

    /// Writes `n` ones followed by a zero (unless `terminate` is false).
    pub fn write_ones(&mut self, n: u32, terminate: bool) {
        let mut left = n;
        while left > 0 {
            let k = left.min(32);
            self.write((1u64 << k) - 1, k);
            left -= k;
        }
        if terminate {
            self.write(0, 1);
        }
    }

    /// Elias-gamma code of `x >= 1`: (bits-1) zeros, then x in `bits` bits.
    pub fn write_gamma(&mut self, x: u64) {
        debug_assert!(x >= 1);
        let bits = 64 - x.leading_zeros();
        self.write(0, bits - 1);
        if bits > 57 {
            self.write(x >> 32, bits - 32);
            self.write(x & 0xffff_ffff, 32);
        } else {
            self.write(x, bits);
        }
    }

    /// Bits written so far.
    pub fn bit_len(&self) -> u64 {
        self.bytes.len() as u64 * 8 + self.acc_bits as u64
    }

    /// The bytes, the last one zero-padded.
    pub fn finish(mut self) -> (Vec<u8>, u64) {
        let len = self.bit_len();
        if self.acc_bits > 0 {
            self.bytes.push((self.acc << (8 - self.acc_bits)) as u8);
        }
        (self.bytes, len)
    }
}

/// Reads bits MSB-first from `data`, never past `limit` bits. Copyable so that parsing can be done on a
/// copy (pure) and committed by assignment.
#[derive(Clone, Copy, Debug)]
pub struct BitReader<'a> {
    data: &'a [u8],
    pos: u64,
    limit: u64,
}

/// Not enough bits left.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutOfBits {
    /// Bits the read asked for.
    pub needed: u32,
    /// Bits that were left.
    pub left: u64,
}

impl<'a> BitReader<'a> {
    /// `limit` is clamped to the bits `data` holds.
    pub fn new(data: &'a [u8], limit: u64) -> Self {
        BitReader { data, pos: 0, limit: limit.min(data.len() as u64 * 8) }
    }

    /// A reader positioned at bit `pos` (see [`Self::new`] for `limit`).
    pub fn at(data: &'a [u8], limit: u64, pos: u64) -> Self {
        let mut r = Self::new(data, limit);
        r.pos = pos.min(r.limit);
        r
    }

    #[inline]
    /// Bits read so far (the position of the next bit).
    pub fn pos(&self) -> u64 {
        self.pos
    }

    /// The bytes, position and limit (the golden decoder's fast loop keeps them in locals).
    #[inline]
    pub(crate) fn raw(&self) -> (&'a [u8], u64, u64) {
        (self.data, self.pos, self.limit)
    }

    /// Moves to `pos` (at most the limit; the fast loop hands back where it stopped).
    #[inline]
    pub(crate) fn set_pos(&mut self, pos: u64) {
        self.pos = pos.min(self.limit);
    }

    #[inline]
    /// Bits left before the limit.
    pub fn left(&self) -> u64 {
        self.limit - self.pos
    }

    /// The next 64 bits (zero beyond the data), without consuming. At least 57 of them are real bits
    /// when that many are left.
    #[inline]
    pub fn peek64(&self) -> u64 {
        let byte = (self.pos >> 3) as usize;
        let shift = (self.pos & 7) as u32;
        let w = if byte + 8 <= self.data.len() {
            u64::from_be_bytes(self.data[byte..byte + 8].try_into().unwrap())
        } else {
            let mut buf = [0u8; 8];
            let avail = self.data.len().saturating_sub(byte);
            buf[..avail].copy_from_slice(&self.data[byte..byte + avail]);
            u64::from_be_bytes(buf)
        };
        w << shift
    }

    /// Reads `n <= 57` bits.
    #[inline]
    pub fn read(&mut self, n: u32) -> Result<u64, OutOfBits> {
        debug_assert!(n <= 57);
        if (n as u64) > self.left() {
            return Err(OutOfBits { needed: n, left: self.left() });
        }
        if n == 0 {
            return Ok(0);
        }
        let v = self.peek64() >> (64 - n);
        self.pos += n as u64;
        Ok(v)
    }

    #[inline]
    /// Reads one bit.
    pub fn read_bit(&mut self) -> Result<bool, OutOfBits> {
        Ok(self.read(1)? != 0)
    }

    /// Skips `n` bits that `peek64` already examined.
    #[inline]
    pub fn consume(&mut self, n: u32) -> Result<(), OutOfBits> {
        if (n as u64) > self.left() {
            return Err(OutOfBits { needed: n, left: self.left() });
        }
        self.pos += n as u64;
        Ok(())
    }

    /// Elias-gamma code, values up to 2^32.
    pub fn read_gamma(&mut self) -> Result<u64, OutOfBits> {
        let zeros = self.peek64().leading_zeros();
        if zeros > 32 {
            // Longer than any value this format writes: report as needing more bits than exist,
            // or the caller's bad-code check catches a value of 0.
            if self.left() < 65 {
                return Err(OutOfBits { needed: 65, left: self.left() });
            }
            return Ok(0);
        }
        self.consume(zeros)?;
        self.read(zeros + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_read_round_trip() {
        let mut w = BitWriter::new();
        let vals: Vec<(u64, u32)> =
            (0..500).map(|i| ((i * 7919) as u64 % (1 << (i % 40 + 1)), (i % 40 + 1) as u32)).collect();
        for &(v, n) in &vals {
            w.write(v, n);
        }
        for x in 1..300u64 {
            w.write_gamma(x * x);
        }
        let (bytes, len) = w.finish();
        let mut r = BitReader::new(&bytes, len);
        for &(v, n) in &vals {
            assert_eq!(r.read(n).unwrap(), v);
        }
        for x in 1..300u64 {
            assert_eq!(r.read_gamma().unwrap(), x * x);
        }
        assert_eq!(r.left(), 0);
        assert!(r.read(1).is_err());
    }

    #[test]
    fn reader_respects_limit() {
        let bytes = [0xffu8; 4];
        let mut r = BitReader::new(&bytes, 10);
        assert_eq!(r.read(8).unwrap(), 0xff);
        assert_eq!(r.read(3), Err(OutOfBits { needed: 3, left: 2 }));
        assert_eq!(r.read(2).unwrap(), 3);
    }
}
