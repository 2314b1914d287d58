//! Format version 2's vertex unpacker (docs/format.md section 6), a part of the vertex channel: block
//! widths and residuals from the vertex stream, the prediction from the window RAM of the last
//! `2^vertex_window_bits` records, the introductions FC's faces announce, and the override records from
//! their own stream, merged by id. One record a cycle: a block's widths are parsed in the cycle of its
//! first record.

use crate::bits::{wrap, BitBuf};
use crate::format::{BLOCK, WIDTH_BITS};
use crate::ports::Hdr;
use crate::types::{ErrorCode, Op, Triangle, VertexRecord};

/// What predicts a vertex (an entry of the introduction FIFO).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Pred {
    /// Introduced by a NEW on the current edge `(a, b)`.
    Edge(u32, u32),
    /// A START corner (or an isolated vertex): the last record decoded.
    #[default]
    Last,
}

/// Depth of the introduction FIFO (FC waits while fewer than 3 entries are free).
pub const INTRO_FIFO: usize = 8;

/// The unpacker's step in a cycle (phase A), applied at the clock edge.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct V2Step {
    /// Vertex-section bits the record (with its block's widths) takes.
    pub consume: u32,
    /// The block's widths.
    pub widths: [u8; 6],
    /// The records left in the block after this one.
    pub block_left: u32,
    /// The record's coded value (x, y, z, r, g, b): into the window RAM and `last`.
    pub value: [u32; 6],
    /// The head of the introduction FIFO is used.
    pub intro_pop: bool,
    /// The pending override record is used.
    pub ovr_used: bool,
}

/// An override record parsed: its bits, the id, the coordinates.
pub type OvrParse = (u32, u32, [u32; 3]);

/// What the unpacker does in a cycle: the record (its step and the record delivered), the override
/// record parsed, an error.
pub type V2Comb = (Option<(V2Step, VertexRecord)>, Option<OvrParse>, Option<(ErrorCode, u64)>);

/// The unpacker's registers.
#[derive(Clone, Debug)]
pub struct V2Unpacker {
    /// Current block's residual widths (`vtx.w_x` ...).
    pub widths: [u8; 6],
    /// Records left in the current block (0: a block's widths come next).
    pub block_left: u32,
    /// Vertex-section bits consumed.
    pub bits_used: u64,
    /// Introductions: predictions of the vertices FC's faces introduced, not yet unpacked.
    intro: [Pred; INTRO_FIFO],
    ihead: usize,
    ilen: usize,
    /// Ids introduced so far (the next NEW corner's id).
    pub introduced: u32,
    /// The window RAM (`2^vertex_window_bits` records, by id modulo its depth).
    window: Vec<[u32; 6]>,
    /// The last record decoded.
    pub last: [u32; 6],
    /// The override stream's aligner.
    pub obuf: BitBuf,
    /// Override records parsed.
    pub ovr_parsed: u32,
    /// The override record parsed and not yet used: (id, coordinates).
    pub pending: Option<(u32, [u32; 3])>,
    /// The last override id parsed (ids must increase).
    pub last_ovr: Option<u32>,
}

/// Sign-extends the low `w` bits of `x`.
#[inline]
fn signed(x: u64, w: u32) -> i64 {
    if w == 0 {
        0
    } else {
        ((x << (64 - w)) as i64) >> (64 - w)
    }
}

impl V2Unpacker {
    /// An unpacker with a window RAM of `2^window_bits` records.
    pub fn new(window_bits: u32) -> V2Unpacker {
        V2Unpacker {
            widths: [0; 6],
            block_left: 0,
            bits_used: 0,
            intro: [Pred::Last; INTRO_FIFO],
            ihead: 0,
            ilen: 0,
            introduced: 0,
            window: vec![[0; 6]; 1 << window_bits],
            last: [0; 6],
            obuf: BitBuf::default(),
            ovr_parsed: 0,
            pending: None,
            last_ovr: None,
        }
    }

    /// `vtx.intro_room`: FC may send a face (a START introduces up to three vertices).
    #[inline]
    pub fn intro_room(&self) -> bool {
        INTRO_FIFO - self.ilen >= 3
    }

    /// The prediction for vertex `w`.
    #[inline]
    fn predict(&self, p: Pred, w: u32, h: &Hdr) -> [u32; 6] {
        let win = 1u64 << h.window_bits;
        let mask = self.window.len() - 1;
        let inside = |x: u32| x < w && (w - x) as u64 <= win;
        let at = |x: u32| self.window[x as usize & mask];
        match p {
            Pred::Edge(a, b) => match (inside(a), inside(b)) {
                (true, true) => {
                    let (pa, pb) = (at(a), at(b));
                    std::array::from_fn(|c| (pa[c] + pb[c]) >> 1)
                }
                (true, false) => at(a),
                (false, true) => at(b),
                (false, false) => self.last,
            },
            Pred::Last => self.last,
        }
    }

    /// Phase A: the record unpacked this cycle (`index` = records produced so far), the override
    /// record parsed, or an error; `room` says the output FIFO can take a record.
    pub fn comb(&self, h: &Hdr, buf: &BitBuf, index: u32, room: bool) -> V2Comb {
        let bad = |d: u64| Some((ErrorCode::VertexInvalid, d));
        // The override unpacker: the next record, once the pending one is used.
        let mut parsed = None;
        if self.pending.is_none() && self.ovr_parsed < h.override_count && self.obuf.len() >= h.ovr_bits {
            let x = self.obuf.peek();
            let id = (x >> (128 - h.id_bits)) as u32;
            let qb = h.quant_bits as u32;
            let f = |k: u32| ((x << (h.id_bits + k * qb)) >> (128 - qb)) as u32;
            if id >= h.vertex_count || self.last_ovr.is_some_and(|l| id <= l) {
                return (None, None, bad(id as u64));
            }
            parsed = Some((h.ovr_bits, id, [f(0), f(1), f(2)]));
        }
        if index >= h.vertex_count {
            if self.bits_used != h.vertex_bits {
                return (None, parsed, bad(index as u64));
            }
            return (None, parsed, None);
        }
        if !room {
            return (None, parsed, None);
        }
        // Whether vertex `index` has an override must be known: the pending record, or none left.
        if self.pending.is_none() && self.ovr_parsed < h.override_count {
            return (None, parsed, None);
        }
        let pred = if index < h.traversed {
            if self.ilen == 0 {
                return (None, parsed, None);
            }
            self.intro[self.ihead]
        } else {
            Pred::Last
        };
        let ch = if h.colours() { 6 } else { 3 };
        let maxw = |c: usize| if c < 3 { h.quant_bits as u32 + 1 } else { 6 };
        let x = buf.peek();
        let mut at = 0u32;
        let mut widths = self.widths;
        if self.block_left == 0 {
            if buf.len() < WIDTH_BITS * ch as u32 && self.bits_used + (WIDTH_BITS * ch as u32) as u64 > h.vertex_bits {
                return (None, parsed, bad(index as u64));
            }
            if buf.len() < WIDTH_BITS * ch as u32 {
                return (None, parsed, None);
            }
            for (c, w) in widths.iter_mut().enumerate().take(ch) {
                let v = ((x << at) >> (128 - WIDTH_BITS)) as u32;
                if v > maxw(c) {
                    return (None, parsed, bad(index as u64));
                }
                *w = v as u8;
                at += WIDTH_BITS;
            }
        }
        let rec: u32 = widths[..ch].iter().map(|&w| w as u32).sum();
        if self.bits_used + (at + rec) as u64 > h.vertex_bits {
            return (None, parsed, bad(index as u64));
        }
        if buf.len() < at + rec {
            return (None, parsed, None);
        }
        let p = self.predict(pred, index, h);
        let mut value = [0u32; 6];
        for c in 0..ch {
            let w = widths[c] as u32;
            let raw = if w == 0 { 0 } else { ((x << at) >> (128 - w)) as u64 };
            at += w;
            let v = p[c] as i64 + signed(raw, w);
            let max = if c < 3 { (1i64 << h.quant_bits) - 1 } else { 31 };
            if !(0..=max).contains(&v) {
                return (None, parsed, bad(index as u64));
            }
            value[c] = v as u32;
        }
        let ovr = self.pending.filter(|o| o.0 == index);
        let q = ovr.map_or([value[0], value[1], value[2]], |o| o.1);
        let colour = if h.colours() { ((value[3] << 10) | (value[4] << 5) | value[5]) as u16 } else { 0 };
        let block_left = if self.block_left == 0 { BLOCK - 1 } else { self.block_left - 1 };
        let step =
            V2Step { consume: at, widths, block_left, value, intro_pop: index < h.traversed, ovr_used: ovr.is_some() };
        (Some((step, VertexRecord { index, q, colour })), parsed, None)
    }

    /// The introductions a face announces: a NEW's vertex, a START's NEW corners (in corner order).
    fn introductions(&self, t: &Triangle, out: &mut [Pred; 3]) -> usize {
        match t.op {
            Op::New => {
                out[0] = Pred::Edge(t.v[0], t.v[1]);
                1
            }
            Op::Start => {
                let mut n = 0;
                for &c in &t.v {
                    if c == self.introduced + n as u32 {
                        out[n] = Pred::Last;
                        n += 1;
                    }
                }
                n
            }
            _ => 0,
        }
    }

    /// The clock edge: the step's record into the window RAM, the FIFO's pop and the face's pushes, the
    /// override record parsed or used, the override words loaded.
    pub fn commit(
        &mut self,
        step: Option<&V2Step>,
        index: u32,
        intro: Option<&Triangle>,
        parsed: Option<OvrParse>,
        ovr_load: (u128, u32),
    ) {
        if let Some(s) = step {
            self.bits_used += s.consume as u64;
            self.widths = s.widths;
            self.block_left = s.block_left;
            let mask = self.window.len() - 1;
            self.window[index as usize & mask] = s.value;
            self.last = s.value;
            if s.intro_pop && self.ilen > 0 {
                self.ihead = wrap(self.ihead + 1, INTRO_FIFO);
                self.ilen -= 1;
            }
            if s.ovr_used {
                self.pending = None;
            }
        }
        if let Some(t) = intro {
            let mut p = [Pred::Last; 3];
            let n = self.introductions(t, &mut p);
            for &e in &p[..n] {
                if self.ilen < INTRO_FIFO {
                    self.intro[wrap(self.ihead + self.ilen, INTRO_FIFO)] = e;
                    self.ilen += 1;
                }
            }
            self.introduced += n as u32;
        }
        if let Some((bits, id, q)) = parsed {
            self.obuf.consume(bits);
            self.ovr_parsed += 1;
            self.pending = Some((id, q));
            self.last_ovr = Some(id);
        }
        if ovr_load.1 > 0 {
            self.obuf.append(ovr_load.0, ovr_load.1);
        }
    }

    /// Override records or the section's end still to check.
    #[inline]
    pub fn busy(&self, h: &Hdr, produced: u32) -> bool {
        self.ovr_parsed < h.override_count
            || self.pending.is_some()
            || (produced == h.vertex_count && self.bits_used != h.vertex_bits)
    }
}
