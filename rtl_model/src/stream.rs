//! A stream builder written from docs/format.md, for hand-built test streams and the benchmark's
//! synthetic input. It encodes commands as given; it does not check that they make sense.

use crate::format::{crc32, id_bits, FLAG_COLOURS, FLAG_STATUS_BITS, REF_NEAR, REF_SHORT};

/// MSB-first bit writer.
#[derive(Clone, Debug, Default)]
pub struct BitWriter {
    /// The bytes written (the last one padded with zeros).
    pub bytes: Vec<u8>,
    /// Bits written.
    pub bits: u64,
}

impl BitWriter {
    /// Appends the low `n` bits of `v`, most significant first.
    pub fn put(&mut self, v: u64, n: u32) {
        for i in (0..n).rev() {
            let bit = (v >> i) & 1;
            if self.bits.is_multiple_of(8) {
                self.bytes.push(0);
            }
            if bit != 0 {
                let last = self.bytes.len() - 1;
                self.bytes[last] |= 0x80 >> (self.bits % 8);
            }
            self.bits += 1;
        }
    }
}

/// How a REF payload is coded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefForm {
    /// The shortest form that exists (as the encoder does).
    Auto,
    /// Always `11 R L S gamma(m)`.
    General,
}

/// A command to encode. `st` is the status bit (written only in streams with STATUS_BITS).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum C {
    /// NEW.
    New {
        /// The status bit.
        st: bool,
    },
    /// CLOSE_RIGHT.
    CloseRight {
        /// The status bit.
        st: bool,
    },
    /// CLOSE_LEFT.
    CloseLeft {
        /// The status bit.
        st: bool,
    },
    /// REF.
    Ref {
        /// The signed distance d.
        d: i64,
        /// kill_right.
        kr: bool,
        /// kill_left.
        kl: bool,
        /// The status bit.
        st: bool,
        /// Which payload form to write.
        form: RefForm,
    },
    /// NULL.
    Null,
    /// OLD.
    Old {
        /// The vertex id.
        id: u32,
        /// The status bit.
        st: bool,
    },
    /// CLOSE_BOTH.
    CloseBoth {
        /// The status bit.
        st: bool,
    },
    /// START. Corners: None = NEW, Some(id) = OLD.
    Start {
        /// The three corners.
        corners: [Option<u32>; 3],
        /// The status bit.
        st: bool,
    },
    /// END.
    End,
}

impl C {
    /// NEW, status bit clear.
    // `new` names the command NEW here, not a constructor: a `Default` for C would mean nothing.
    #[allow(clippy::new_without_default)]
    pub fn new() -> C {
        C::New { st: false }
    }
    /// CLOSE_RIGHT, status bit clear.
    pub fn cr() -> C {
        C::CloseRight { st: false }
    }
    /// CLOSE_LEFT, status bit clear.
    pub fn cl() -> C {
        C::CloseLeft { st: false }
    }
    /// CLOSE_BOTH, status bit clear.
    pub fn cb() -> C {
        C::CloseBoth { st: false }
    }
    /// START with three NEW corners, status bit clear.
    pub fn start() -> C {
        C::Start { corners: [None; 3], st: false }
    }
    /// REF d without kills, status bit clear, the shortest form.
    pub fn rf(d: i64) -> C {
        C::Ref { d, kr: false, kl: false, st: false, form: RefForm::Auto }
    }
    fn rank(&self) -> u32 {
        match self {
            C::New { .. } => 0,
            C::CloseRight { .. } => 1,
            C::CloseLeft { .. } => 2,
            C::Ref { .. } => 3,
            C::Null => 4,
            C::Old { .. } => 5,
            C::CloseBoth { .. } => 6,
            C::Start { .. } => 7,
            C::End => 8,
        }
    }
    fn status(&self) -> Option<bool> {
        match *self {
            C::New { st }
            | C::CloseRight { st }
            | C::CloseLeft { st }
            | C::Ref { st, .. }
            | C::Old { st, .. }
            | C::CloseBoth { st }
            | C::Start { st, .. } => Some(st),
            C::Null | C::End => None,
        }
    }
}

/// Everything but the commands.
#[derive(Clone, Debug)]
pub struct Spec {
    /// STATUS_BITS: every face command carries a status bit.
    pub status_bits: bool,
    /// Vertex records carry a colour.
    pub colours: bool,
    /// Bits per quantized coordinate.
    pub quant_bits: u8,
    /// Vertex records (x, y, z, colour), `vertex_count` of them.
    pub records: Vec<([u32; 3], u16)>,
    /// The last `isolated` records are isolated vertices.
    pub isolated: u32,
    /// The header's max_frontier; None: an upper bound computed from the commands.
    pub max_frontier: Option<u32>,
}

impl Spec {
    /// `n` vertices with distinct small coordinates, 16-bit, no colours, no status bits.
    pub fn plain(n: u32) -> Spec {
        Spec {
            status_bits: false,
            colours: false,
            quant_bits: 16,
            records: (0..n).map(|i| ([i, i * 3 % 65536, 65535 - i % 65536], 0)).collect(),
            isolated: 0,
            max_frontier: None,
        }
    }
}

/// The command bits alone.
pub fn encode_commands(spec: &Spec, cmds: &[C]) -> BitWriter {
    let mut w = BitWriter::default();
    let ib = id_bits(spec.records.len() as u32);
    for c in cmds {
        let r = c.rank();
        if r == 8 {
            w.put(0xff, 8);
        } else {
            w.put(((1u64 << r) - 1) << 1, r + 1);
        }
        if spec.status_bits {
            if let Some(st) = c.status() {
                w.put(st as u64, 1);
            }
        }
        match *c {
            C::Ref { d, kr, kl, form, .. } => {
                let key = (d, kr as u8, kl as u8);
                let short = REF_SHORT.iter().position(|&x| x == key);
                let near = REF_NEAR.iter().position(|&x| x == key);
                match (form, short, near) {
                    (RefForm::Auto, Some(i), _) => w.put(i as u64, 2),
                    (RefForm::Auto, None, Some(i)) => {
                        w.put(0b10, 2);
                        w.put(i as u64, 3);
                    }
                    _ => {
                        w.put(0b11, 2);
                        w.put(kr as u64, 1);
                        w.put(kl as u64, 1);
                        let (s, m) = if d < 0 { (1, (-d) as u64) } else { (0, (d - 1).max(0) as u64) };
                        w.put(s, 1);
                        let z = 63 - m.max(1).leading_zeros();
                        w.put(0, z);
                        w.put(m, z + 1);
                    }
                }
            }
            C::Old { id, .. } => w.put(id as u64, ib),
            C::Start { corners, .. } => {
                for c in corners {
                    match c {
                        None => w.put(0, 1),
                        Some(id) => {
                            w.put(1, 1);
                            w.put(id as u64, ib);
                        }
                    }
                }
            }
            _ => {}
        }
    }
    w
}

/// A complete stream: header, vertex array, commands, CRC-32.
pub fn build(spec: &Spec, cmds: &[C]) -> Vec<u8> {
    let cw = encode_commands(spec, cmds);
    let vc = spec.records.len() as u32;
    let triangles = cmds.iter().filter(|c| c.status().is_some()).count() as u32;
    let components = cmds.iter().filter(|c| matches!(c, C::Start { .. })).count() as u32;
    // Upper bound of the frontier length (compaction only shortens it).
    let mut n: i64 = 0;
    let mut max = 0;
    for c in cmds {
        n = match c {
            C::Start { .. } => 3,
            C::New { .. } | C::Old { .. } | C::Ref { .. } => n + 1,
            C::CloseRight { .. } | C::CloseLeft { .. } => n - 1,
            C::CloseBoth { .. } => 0,
            C::Null | C::End => n,
        };
        max = max.max(n);
    }
    let max_frontier = spec.max_frontier.unwrap_or(max.max(0) as u32);
    let mut va = BitWriter::default();
    let qb = spec.quant_bits as u32;
    for (q, col) in &spec.records {
        for &x in q {
            va.put(x as u64, qb);
        }
        if spec.colours {
            va.put(*col as u64, 16);
        }
    }
    let mut out = Vec::new();
    out.extend_from_slice(b"CDEB");
    out.extend_from_slice(&1u16.to_le_bytes());
    let flags = if spec.status_bits { FLAG_STATUS_BITS } else { 0 } | if spec.colours { FLAG_COLOURS } else { 0 };
    out.extend_from_slice(&flags.to_le_bytes());
    out.push(spec.quant_bits);
    out.extend_from_slice(&[0; 7]);
    for x in [0.0f64, 0.0, 0.0, 1.0, 1.0, 1.0] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    for x in [vc, triangles, cmds.len() as u32, components, max_frontier, spec.isolated] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out.extend_from_slice(&cw.bits.to_le_bytes());
    debug_assert_eq!(out.len(), 96);
    out.extend_from_slice(&va.bytes);
    out.extend_from_slice(&cw.bytes);
    let crc = crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Recomputes the CRC-32 in the last four bytes (after editing a stream in place).
pub fn fix_crc(stream: &mut [u8]) {
    if stream.len() >= 4 {
        let n = stream.len() - 4;
        let c = crc32(&stream[..n]);
        stream[n..].copy_from_slice(&c.to_le_bytes());
    }
}

/// A synthetic stream of `k` tetrahedra (START NEW CLOSE_LEFT CLOSE_BOTH each, then END), as in the
/// first worked example of docs/format.md: for benchmarks and smoke tests.
pub fn synthetic_tetrahedra(k: u32) -> Vec<u8> {
    let mut cmds = Vec::with_capacity(4 * k as usize + 1);
    for _ in 0..k {
        cmds.extend_from_slice(&[C::start(), C::new(), C::cl(), C::cb()]);
    }
    cmds.push(C::End);
    let mut spec = Spec::plain(4 * k);
    spec.max_frontier = Some(4);
    build(&spec, &cmds)
}
