//! The command decoder: a 256-bit bit aligner fed one word a cycle from the command FIFO, and a prefix
//! decoder that issues up to one command a cycle (opcode by a leading-ones count on the top 9 bits,
//! status bit, payload) into the command queue. Errors become a fault token, so that they reach the
//! error register in command order.

use crate::bits::{top, BitBuf};
pub use crate::format::{REF_NEAR, REF_SHORT};
pub use crate::ports::DecOut;
use crate::ports::{DecIn, Hdr};
use crate::types::{cmdflag, Cmd, ErrorCode, Op};

/// The longest command: START with status bit and three OLD corners of 31-bit ids.
pub const MAX_CMD_BITS: u32 = 8 + 1 + 3 * 32;

/// DEC: the 256-bit bit aligner and the prefix decoder, one command a cycle into the command queue.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Decoder {
    /// The aligner (command bits only, MSB first).
    pub buf: BitBuf,
    /// Command-stream bit offset of the buffer's top bit.
    pub pos: u64,
    /// Index of the next command.
    pub index: u64,
    /// END or a fault has been issued: decoding stops, the FIFO is drained for the CRC checker.
    pub stopped: bool,
}

/// The decoder's verdict on the bits at the top of the aligner.
pub enum Decoded {
    /// Not enough bits yet.
    Wait,
    /// A whole command (or a fault token).
    Cmd(Cmd),
}

/// Decodes the command at the top of `peek` (`buf_len` valid bits, `remaining` bits left in the command
/// stream from there). Pure combinational logic.
#[inline(always)]
pub fn decode(peek: u128, buf_len: u32, remaining: u64, h: &Hdr, index: u64, bit: u64) -> Decoded {
    let avail = (buf_len as u64).min(remaining) as u32;
    let last = avail as u64 == remaining;
    let x = if avail >= 128 { peek } else { peek & !(u128::MAX >> avail) };
    let mut c = Cmd { index, bit, ..Default::default() };
    let fault = |code: ErrorCode, detail: u64| {
        Decoded::Cmd(Cmd { op: Op::Fault, fault: code, d: detail as i64, index, bit, ..Default::default() })
    };
    // `need!(k)`: the command needs `k` bits in all.
    macro_rules! need {
        ($k:expr) => {
            if ($k) > avail {
                return if last { fault(ErrorCode::Truncated, ($k) as u64) } else { Decoded::Wait };
            }
        };
    }
    if avail == 0 && last {
        return fault(ErrorCode::Truncated, 0);
    }
    let ones = (!x).leading_zeros().min(8);
    // Opcode: `ones` ones then a zero, or eight ones (END).
    need!(if ones == 8 { 8 } else { ones + 1 });
    let op = Op::from_rank(ones);
    let mut p = if ones == 8 { 8 } else { ones + 1 };
    c.op = op;
    if op.is_face() && h.status_bits() {
        need!(p + 1);
        if (x << p) >> 127 != 0 {
            c.flags |= cmdflag::STATUS;
        }
        p += 1;
    }
    let bit_at = |p: u32| ((x << p) >> 127) as u32;
    // Most commands have no payload: one well-predicted test instead of a jump on every opcode.
    if op.has_payload() {
        match op {
            Op::Ref => {
                need!(p + 1);
                if bit_at(p) == 0 {
                    need!(p + 2);
                    let (d, kr, kl) = REF_SHORT[bit_at(p + 1) as usize];
                    c.d = d;
                    c.flags |= (kr * cmdflag::KILL_RIGHT) | (kl * cmdflag::KILL_LEFT);
                    p += 2;
                } else {
                    need!(p + 2);
                    if bit_at(p + 1) == 0 {
                        need!(p + 5);
                        let i = top(x << (p + 2), 3) as usize;
                        let (d, kr, kl) = REF_NEAR[i];
                        c.d = d;
                        c.flags |= (kr * cmdflag::KILL_RIGHT) | (kl * cmdflag::KILL_LEFT);
                        p += 5;
                    } else {
                        need!(p + 5);
                        let r = bit_at(p + 2) as u8;
                        let l = bit_at(p + 3) as u8;
                        let s = bit_at(p + 4);
                        p += 5;
                        // Elias-gamma: z zeros, then z + 1 bits of m (its top bit 1).
                        let rest = x << p;
                        let z = rest.leading_zeros().min(avail - p);
                        if z >= 32 {
                            // m >= 2^32 whatever follows: malformed (decided once 32 zeros are seen).
                            return fault(ErrorCode::MalformedCode, z as u64);
                        }
                        need!(p + 2 * z + 1);
                        let m = top(rest << z, z + 1);
                        if m == 0 || m > 1 << 31 {
                            return fault(ErrorCode::MalformedCode, m);
                        }
                        p += 2 * z + 1;
                        c.d = if s == 1 { -(m as i64) } else { m as i64 + 1 };
                        c.flags |= (r * cmdflag::KILL_RIGHT) | (l * cmdflag::KILL_LEFT);
                    }
                }
            }
            Op::Old => {
                need!(p + h.id_bits);
                c.ids[0] = top(x << p, h.id_bits) as u32;
                p += h.id_bits;
            }
            Op::Start => {
                for i in 0..3 {
                    need!(p + 1);
                    if bit_at(p) == 1 {
                        need!(p + 1 + h.id_bits);
                        c.ids[i] = top(x << (p + 1), h.id_bits) as u32;
                        c.flags |= cmdflag::CORNER_OLD0 << i;
                        p += 1 + h.id_bits;
                    } else {
                        p += 1;
                    }
                }
            }
            Op::End => {
                // The bits left after END (must be none).
                c.d = (remaining - p as u64) as i64;
            }
            _ => {}
        }
    }
    c.len = p as u8;
    Decoded::Cmd(c)
}

impl Decoder {
    /// Phase A: the command pushed into the queue and the word taken from the FIFO this cycle.
    #[inline]
    pub fn comb(&self, i: &DecIn) -> DecOut {
        let mut out = DecOut::default();
        self.comb_into(i, &mut out);
        out
    }

    /// Phase A into `out` (which holds no command, no take: [`DecOut::default`]'s values).
    #[inline(always)]
    pub fn comb_into(&self, i: &DecIn, out: &mut DecOut) {
        let Some(h) = i.hdr else { return };
        if i.halted {
            return;
        }
        let mut consumed = 0;
        if !self.stopped {
            let remaining = h.command_bits - self.pos;
            if i.cmdq_ready {
                match decode(self.buf.peek(), self.buf.len(), remaining, h, self.index, self.pos) {
                    Decoded::Wait => out.starved = true,
                    Decoded::Cmd(c) => {
                        consumed = c.len as u32;
                        out.push = Some(c);
                    }
                }
            }
        }
        // Take a word when it fits behind what stays in the aligner (a word is at most 128 bits).
        if i.cfifo.is_some() && (self.stopped || self.buf.len() - consumed <= BitBuf::CAP - 128) {
            out.take = true;
        }
    }

    /// Phase B: what the clock edge does to the registers (the aligner's shift and load, the command
    /// counters).
    #[inline]
    pub fn next(&self, i: &DecIn, o: &DecOut) -> DecNext {
        let mut n = DecNext::default();
        let Some(h) = i.hdr else { return n };
        if let Some(c) = &o.push {
            n.consume = c.len as u32;
            n.issued = true;
            n.stop = matches!(c.op, Op::End | Op::Fault);
        }
        if o.take && !self.stopped {
            if let Some(&(addr, data)) = i.cfifo {
                // Keep the word's command bytes: [cmd_off, cmd_off + ceil(command_bits / 8)).
                let wb = i.word_bytes as u64;
                let base = addr * wb;
                let lo = h.cmd_off.max(base);
                let hi = (h.cmd_off + h.command_bits.div_ceil(8)).min(base + wb);
                if hi > lo {
                    let skip = (lo - base) as u32;
                    n.load_bits = ((hi - lo) * 8) as u32;
                    n.load = data << (8 * skip);
                }
            }
        }
        n
    }

    /// The clock edge: the aligner drops the issued command's bits, then takes the word's.
    #[inline]
    pub fn commit(&mut self, n: DecNext) {
        if n.issued {
            self.buf.consume(n.consume);
            self.pos += n.consume as u64;
            self.index += 1;
            self.stopped |= n.stop;
        }
        if n.load_bits > 0 {
            self.buf.append(n.load, n.load_bits);
        }
    }
}

/// The decoder's next state as the changes the clock edge makes: bits consumed by the issued command,
/// the word loaded behind them, decoding stopped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecNext {
    /// A command (or fault token) was issued: `consume` bits leave the aligner.
    pub issued: bool,
    /// Bits the issued command takes.
    pub consume: u32,
    /// It was END or a fault token.
    pub stop: bool,
    /// Bits loaded into the aligner (MSB-aligned), `load_bits` of them (0: none).
    pub load: u128,
    /// How many of `load`'s bits are valid.
    pub load_bits: u32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::{encode_commands, RefForm, Spec, C};

    fn hdr(status: bool, vc: u32) -> Hdr {
        Hdr { flags: status as u16, vertex_count: vc, id_bits: crate::format::id_bits(vc), ..Default::default() }
    }

    /// Encodes one command with the stream builder and decodes it back.
    fn round(c: C, status: bool, vc: u32) -> Cmd {
        let mut spec = Spec::plain(vc);
        spec.status_bits = status;
        let w = encode_commands(&spec, &[c]);
        let mut x: u128 = 0;
        for (i, &b) in w.bytes.iter().enumerate().take(16) {
            x |= (b as u128) << (120 - 8 * i);
        }
        match decode(x, w.bits as u32, w.bits, &hdr(status, vc), 7, 100) {
            Decoded::Cmd(c) => {
                assert_eq!(c.len as u64, w.bits, "{c:?}");
                assert_eq!((c.index, c.bit), (7, 100));
                c
            }
            Decoded::Wait => panic!("complete command reported incomplete"),
        }
    }

    #[test]
    fn opcodes_and_status_bits() {
        for (c, op) in [
            (C::New { st: true }, Op::New),
            (C::CloseRight { st: false }, Op::CloseRight),
            (C::CloseLeft { st: true }, Op::CloseLeft),
            (C::Null, Op::Null),
            (C::CloseBoth { st: true }, Op::CloseBoth),
            (C::End, Op::End),
        ] {
            for status in [false, true] {
                let d = round(c, status, 10);
                assert_eq!(d.op, op);
                let want =
                    status && matches!(c, C::New { st: true } | C::CloseLeft { st: true } | C::CloseBoth { st: true });
                assert_eq!(d.status(), want, "{c:?}");
            }
        }
    }

    /// Decodes a command written as a string of bits, first bit first (no status bits, 10 vertices).
    fn from_bits(bits: &str) -> Cmd {
        let n = bits.len() as u32;
        let x = bits.bytes().enumerate().fold(0u128, |x, (i, b)| x | (((b - b'0') as u128) << (127 - i)));
        match decode(x, n, n as u64, &hdr(false, 10), 7, 100) {
            Decoded::Cmd(c) => {
                assert_eq!(c.len as u32, n, "{bits}: {c:?}");
                c
            }
            Decoded::Wait => panic!("{bits}: complete command reported incomplete"),
        }
    }

    /// The REF payload forms as docs/format.md section 3.3 writes them, bit by bit: independent of the
    /// stream builder, which encodes with the decoder's own tables (so a wrong entry in `REF_SHORT` or
    /// `REF_NEAR` would round-trip unnoticed).
    #[test]
    fn ref_forms_from_the_spec_bits() {
        let kills = |c: &Cmd| (c.flags & cmdflag::KILL_RIGHT != 0, c.flags & cmdflag::KILL_LEFT != 0);
        // `1110` REF, then `0s`: 0 = (d -2, kill_right), 1 = (d 3, kill_left).
        let c = from_bits("111000");
        assert_eq!((c.op, c.d, kills(&c)), (Op::Ref, -2, (true, false)));
        let c = from_bits("111001");
        assert_eq!((c.op, c.d, kills(&c)), (Op::Ref, 3, (false, true)));
        // `10nnn`: (3), (4), (-3, kill_right), (4, kill_left), (5, kill_left), (-3), (-2), (5).
        let near = [
            (3, false, false),
            (4, false, false),
            (-3, true, false),
            (4, false, true),
            (5, false, true),
            (-3, false, false),
            (-2, false, false),
            (5, false, false),
        ];
        for (n, &(d, kr, kl)) in near.iter().enumerate() {
            let c = from_bits(&format!("111010{n:03b}"));
            assert_eq!((c.op, c.d, kills(&c)), (Op::Ref, d, (kr, kl)), "near form {n}");
        }
        // The worked example of section 5: `111010111` is REF d = 5, no kills.
        assert_eq!(from_bits("111010111").d, 5);
        // `11 R L S gamma(m)`: R=1 L=0 S=1, m = 1 (`1`): d = -1; S=0, m = 2 (`010`): d = 3.
        let c = from_bits("1110111011");
        assert_eq!((c.d, kills(&c)), (-1, (true, false)));
        let c = from_bits("111011010010");
        assert_eq!((c.d, kills(&c)), (3, (false, true)));
    }

    #[test]
    fn ref_forms() {
        for &(d, kr, kl) in REF_SHORT.iter().chain(REF_NEAR.iter()) {
            for form in [RefForm::Auto, RefForm::General] {
                let c = round(C::Ref { d, kr: kr == 1, kl: kl == 1, st: false, form }, false, 10);
                assert_eq!((c.op, c.d), (Op::Ref, d));
                assert_eq!(c.flags & cmdflag::KILL_RIGHT != 0, kr == 1);
                assert_eq!(c.flags & cmdflag::KILL_LEFT != 0, kl == 1);
            }
        }
        for d in [2i64, 6, 100, 1 << 20, (1 << 31) + 1, -1, -7, -(1 << 31)] {
            let c = round(C::Ref { d, kr: true, kl: false, st: true, form: RefForm::General }, true, 10);
            assert_eq!(c.d, d);
            assert!(c.status());
        }
    }

    #[test]
    fn old_and_start_payloads() {
        let c = round(C::Old { id: 1000, st: false }, false, 5000);
        assert_eq!((c.op, c.ids[0]), (Op::Old, 1000));
        let c = round(C::Start { corners: [Some(3), None, Some(4999)], st: true }, true, 5000);
        assert_eq!(c.op, Op::Start);
        assert_eq!((c.ids[0], c.ids[2]), (3, 4999));
        assert_eq!(c.flags & (cmdflag::CORNER_OLD0 * 7), cmdflag::CORNER_OLD0 * 5);
        assert_eq!(c.len, 8 + 1 + (1 + 13) + 1 + (1 + 13));
        // The longest command, START with three 31-bit OLD ids, fits the 128-bit decode window.
        let h = hdr(true, (1 << 31) - 2);
        let mut x: u128 = 0b1_1111_1100_u128 << 119;
        for i in 0..3 {
            x |= ((1u128 << 31) | (1 << 30) | i) << (128 - 9 - 32 * (i as u32 + 1));
        }
        match decode(x, 128, 1 << 40, &h, 0, 0) {
            Decoded::Cmd(c) => {
                assert_eq!((c.op, c.len as u32), (Op::Start, MAX_CMD_BITS));
                assert_eq!(c.ids, [1 << 30, (1 << 30) | 1, (1 << 30) | 2]);
            }
            Decoded::Wait => panic!(),
        }
    }

    #[test]
    fn incomplete_waits_truncated_faults() {
        let h = hdr(false, 10);
        // "1110" REF then "11" general, nothing more: wait for bits, or truncated at the end.
        let x: u128 = 0b111011 << 122;
        assert!(matches!(decode(x, 6, 1000, &h, 0, 0), Decoded::Wait));
        match decode(x, 6, 6, &h, 0, 0) {
            Decoded::Cmd(c) => assert_eq!((c.op, c.fault), (Op::Fault, ErrorCode::Truncated)),
            _ => panic!(),
        }
        // Padding bits past command_bits are not command bits: "0" + padding "1111111" is a NEW.
        let x: u128 = 0b0111_1111 << 120;
        match decode(x, 8, 1, &h, 0, 0) {
            Decoded::Cmd(c) => assert_eq!((c.op, c.len), (Op::New, 1)),
            _ => panic!(),
        }
        // Stream over at a command boundary: END missing.
        match decode(0, 0, 0, &h, 3, 9) {
            Decoded::Cmd(c) => {
                assert_eq!((c.op, c.fault, c.d), (Op::Fault, ErrorCode::Truncated, 0))
            }
            _ => panic!(),
        }
    }

    #[test]
    fn gamma_too_long_is_malformed() {
        let h = hdr(false, 10);
        // REF general, R L S = 000, then 32 zeros.
        let x: u128 = 0b1_1101_1000_u128 << (128 - 9);
        match decode(x, 128, 1 << 20, &h, 0, 0) {
            Decoded::Cmd(c) => assert_eq!((c.op, c.fault), (Op::Fault, ErrorCode::MalformedCode)),
            _ => panic!(),
        }
    }
}
