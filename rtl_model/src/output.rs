//! Triangle assembly (the status-bit filter), the triangle output FIFO and the vertex channel.

use crate::bits::{wrap, BitBuf};
use crate::ports::{AsmEdgeIn, AsmIn, Hdr, OfifoEdgeIn, OfifoIn, VtxIn, Word};
pub use crate::ports::{AsmOut, OutPort, VtxOut};
use crate::types::{Op, Triangle, VertexRecord};
pub use crate::vsection::{V2Step, V2Unpacker};

/// Triangle assembly: one register behind the execute stage. A live face moves on into the output
/// FIFO; a deleted one (status bit set) is dropped here and counted as suppressed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Assembly {
    /// The assembly register `{v0, v1, v2, deleted, op, command}`; empty when None.
    pub slot: Option<Triangle>,
}

impl Assembly {
    /// The slot empties this cycle (registered state only, so the execute stage may use it).
    #[inline]
    fn moves(&self, i: &AsmIn) -> bool {
        match self.slot {
            Some(t) => t.deleted || i.ofifo_count < i.out_fifo,
            None => false,
        }
    }
    /// `asm.ready` towards the execute stage.
    #[inline]
    pub fn ready(&self, i: &AsmIn) -> bool {
        self.slot.is_none() || self.moves(i)
    }
    /// Phase A: the face moves on (emitted or suppressed) this cycle.
    #[inline]
    pub fn comb(&self, i: &AsmIn) -> AsmOut {
        let moves = self.moves(i);
        let deleted = self.slot.is_some_and(|t| t.deleted);
        AsmOut { emit: moves & !deleted, suppress: moves & deleted, ready: self.slot.is_none() || moves }
    }
    /// The face that goes into the output FIFO this cycle.
    #[inline]
    pub fn emitted(&self, o: &AsmOut) -> Option<&Triangle> {
        if o.emit {
            self.slot.as_ref()
        } else {
            None
        }
    }
    /// The face the status-bit filter drops this cycle.
    #[inline]
    pub fn suppressed(&self, o: &AsmOut) -> Option<Triangle> {
        if o.suppress {
            self.slot
        } else {
            None
        }
    }
    /// Phase B: load the execute stage's face, clear, or hold.
    #[inline]
    pub fn next<'w>(&self, i: &AsmIn, e: &AsmEdgeIn<'w>) -> AsmNext<'w> {
        match e.load {
            Some(t) => AsmNext::Load(t),
            None if self.moves(i) => AsmNext::Clear,
            None => AsmNext::Hold,
        }
    }
    /// The clock edge.
    #[inline]
    pub fn commit(&mut self, n: AsmNext) {
        match n {
            AsmNext::Load(t) => self.slot = Some(*t),
            AsmNext::Clear => self.slot = None,
            AsmNext::Hold => {}
        }
    }
}

/// The assembly register's next state: the execute stage's face (from its wire), empty, or as it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AsmNext<'w> {
    /// Load the execute stage's face (taken from its wire).
    Load(&'w Triangle),
    /// Empty: the face moved on.
    Clear,
    /// As it is.
    Hold,
}

/// The triangle output FIFO; its read side is the model's triangle port (`out.valid` / `out.ready`).
#[derive(Clone, Debug)]
pub struct TriFifo {
    buf: Vec<Triangle>,
    head: usize,
    len: u32,
}

/// The output FIFO's next state: the face pushed and whether the head is popped.
pub struct TriFifoNext<'a> {
    /// The face the assembly register emits (its register content).
    push: Option<&'a Triangle>,
    pop: bool,
}

impl TriFifo {
    /// An empty FIFO of `cap` triangles.
    pub fn new(cap: u32) -> TriFifo {
        TriFifo { buf: vec![Triangle::default(); cap as usize], head: 0, len: 0 }
    }
    /// Triangles held (`ofifo.count`).
    #[inline]
    pub fn len(&self) -> u32 {
        self.len
    }
    /// No triangle held.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The triangle at the head.
    #[inline]
    pub fn front(&self) -> Option<Triangle> {
        if self.len > 0 {
            Some(self.buf[self.head])
        } else {
            None
        }
    }
    /// Phase A: the triangle port (valid, held for its vertices, transfer).
    #[inline]
    pub fn comb(&self, i: &OfifoIn) -> OutPort {
        let mut o = OutPort::default();
        if i.halted {
            return o;
        }
        if self.len > 0 {
            let t = &self.buf[self.head];
            let maxv = t.v[0].max(t.v[1]).max(t.v[2]) as u64;
            if i.vertex_before_triangle && maxv >= i.vtx_delivered {
                o.vertex_wait = true;
            } else {
                o.valid = true;
                o.fire = i.tri_ready;
            }
        }
        o
    }
    /// Phase B: the assembly register's face pushed, the head popped when it transferred.
    #[inline]
    pub fn next<'a>(&self, o: &OutPort, e: &OfifoEdgeIn<'a>) -> TriFifoNext<'a> {
        TriFifoNext { push: e.push, pop: o.fire }
    }
    /// The clock edge.
    #[inline]
    pub fn commit(&mut self, n: TriFifoNext) {
        let cap = self.buf.len();
        if n.pop && self.len > 0 {
            self.head = if self.head + 1 == cap { 0 } else { self.head + 1 };
            self.len -= 1;
        }
        if let Some(t) = n.push {
            if (self.len as usize) < cap {
                self.buf[wrap(self.head + self.len as usize, cap)] = *t;
                self.len += 1;
            }
        }
    }
}

/// The vertex channel: unpacks the vertex array (fetched on its own stream) one record a cycle into its
/// output FIFO, whose read side is the model's vertex port (`vtx.valid` / `vtx.ready`). A version 2
/// stream's records go through the [`V2Unpacker`] (predictions, overrides).
#[derive(Clone, Debug)]
pub struct VertexChannel {
    /// Version 2's unpacker.
    pub v2: V2Unpacker,
    /// The unpacker's 256-bit aligner (vertex-array bits, MSB first).
    pub buf: BitBuf,
    /// Records unpacked.
    pub produced: u32,
    /// Records delivered downstream.
    pub delivered: u64,
    fifo: Vec<VertexRecord>,
    head: usize,
    len: u32,
}

/// The vertex channel's next state as the changes the clock edge makes.
pub struct VtxNext {
    /// A record was unpacked: `consume` bits leave the aligner and the record enters the FIFO.
    consume: u32,
    push: Option<VertexRecord>,
    /// Bits loaded into the aligner behind them (MSB-aligned), `load_bits` of them (0: none).
    load: u128,
    load_bits: u32,
    /// The head record was delivered.
    pop: bool,
    /// Version 2: the unpacker's step, the face whose introductions it takes, the override record
    /// parsed and the override word loaded.
    step: Option<V2Step>,
    intro: Option<Triangle>,
    parsed: Option<(u32, u32, [u32; 3])>,
    ovr_load: (u128, u32),
}

impl VertexChannel {
    /// A channel with an output FIFO of `cap` records and a version 2 window RAM of
    /// `2^window_bits` records.
    pub fn new(cap: u32, window_bits: u32) -> VertexChannel {
        VertexChannel {
            v2: V2Unpacker::new(window_bits),
            buf: BitBuf::default(),
            produced: 0,
            delivered: 0,
            fifo: vec![VertexRecord::default(); cap as usize],
            head: 0,
            len: 0,
        }
    }
    /// Records in the output FIFO.
    #[inline]
    pub fn fifo_len(&self) -> u32 {
        self.len
    }
    /// The record at the head of the output FIFO.
    #[inline]
    pub fn front(&self) -> Option<VertexRecord> {
        if self.len > 0 {
            Some(self.fifo[self.head])
        } else {
            None
        }
    }
    /// Phase A: the record unpacked, the word taken, the vertex port (valid, transfer).
    #[inline]
    pub fn comb(&self, i: &VtxIn) -> VtxOut {
        let mut o = VtxOut::default();
        let Some(h) = i.hdr else { return o };
        if h.v2() {
            return self.comb_v2(i, h);
        }
        if i.halted || (self.produced == h.vertex_count && self.len == 0 && i.vfifo.is_none()) {
            return o;
        }
        let rb = h.record_bits;
        let mut used = 0;
        if self.produced < h.vertex_count && self.buf.len() >= rb && self.len < self.fifo.len() as u32 {
            // A record is at most 64 bits (3 x 16 + 16): all its fields are in the top 64 bits.
            let x = (self.buf.peek() >> 64) as u64;
            let qb = h.quant_bits as u32;
            let field = |at: u32, w: u32| (x << at) >> (64 - w);
            let q = [field(0, qb) as u32, field(qb, qb) as u32, field(2 * qb, qb) as u32];
            let colour = if h.colours() { field(3 * qb, 16) as u16 } else { 0 };
            o.record = Some(VertexRecord { index: self.produced, q, colour });
            used = rb;
        }
        if i.vfifo.is_some() && self.buf.len() - used <= BitBuf::CAP - 128 {
            o.take = true;
        }
        if self.len > 0 {
            o.valid = true;
            o.fire = i.vtx_ready;
        }
        o
    }
    /// Version 2's phase A: the unpacker's step, the words taken, the vertex port.
    fn comb_v2(&self, i: &VtxIn, h: &Hdr) -> VtxOut {
        let mut o = VtxOut::default();
        if i.halted {
            return o;
        }
        let room = self.len < self.fifo.len() as u32;
        let (step, parsed, error) = self.v2.comb(h, &self.buf, self.produced, room);
        o.busy = self.v2.busy(h, self.produced);
        if error.is_some() {
            o.error = error;
            return o;
        }
        let used = step.map_or(0, |s| s.0.consume);
        if let Some((s, r)) = step {
            o.v2 = Some(s);
            o.record = Some(r);
        }
        o.ovr_parse = parsed;
        if i.vfifo.is_some() && self.buf.len() - used <= BitBuf::CAP - 128 {
            o.take = true;
        }
        let oused = parsed.map_or(0, |p| p.0);
        if i.rfifo.is_some() && self.v2.obuf.len() - oused <= BitBuf::CAP - 128 {
            o.take_ovr = true;
        }
        if self.len > 0 {
            o.valid = true;
            o.fire = i.vtx_ready;
        }
        o
    }

    /// `vtx.intro_room`: the introduction FIFO can take a face's (always, in version 1).
    #[inline]
    pub fn intro_room(&self, h: Option<&Hdr>) -> bool {
        !h.is_some_and(|h| h.v2()) || self.v2.intro_room()
    }

    /// The word's bytes in `[from, to)`, MSB-aligned, and how many bits they are.
    #[inline]
    fn window_of(word: Option<&Word>, wb: u32, from: u64, to: u64) -> (u128, u32) {
        let Some(&(addr, data)) = word else { return (0, 0) };
        let wb = wb as u64;
        let base = addr * wb;
        let lo = base.max(from);
        let hi = (base + wb).min(to);
        if hi > lo {
            (data << (8 * (lo - base) as u32), ((hi - lo) * 8) as u32)
        } else {
            (0, 0)
        }
    }

    /// The next state, or None when nothing changes this cycle (the channel idles once the vertex
    /// array has been delivered).
    #[inline]
    pub fn next(&self, i: &VtxIn, o: &VtxOut) -> Option<VtxNext> {
        let intro = match (i.hdr, i.intro) {
            (Some(h), Some(t)) if h.v2() && matches!(t.op, Op::New | Op::Start) => Some(*t),
            _ => None,
        };
        if o.record.is_none() && !o.take && !o.fire && !o.take_ovr && o.ovr_parse.is_none() && intro.is_none() {
            return None;
        }
        let mut n = VtxNext {
            consume: 0,
            push: o.record,
            load: 0,
            load_bits: 0,
            pop: o.fire,
            step: o.v2,
            intro,
            parsed: o.ovr_parse,
            ovr_load: (0, 0),
        };
        if o.record.is_some() {
            n.consume = match o.v2 {
                Some(s) => s.consume,
                None => i.hdr.map_or(0, |h| h.record_bits),
            };
        }
        if let Some(h) = i.hdr {
            if o.take {
                (n.load, n.load_bits) = Self::window_of(i.vfifo, i.word_bytes, h.vtx_off, h.cmd_off);
            }
            if o.take_ovr {
                let end = h.ovr_off + (h.override_count as u64 * h.ovr_bits as u64).div_ceil(8);
                n.ovr_load = Self::window_of(i.rfifo, i.word_bytes, h.ovr_off, end);
            }
        }
        Some(n)
    }
    /// The clock edge: the aligner drops the unpacked record's bits and takes the word's, the output
    /// FIFO pops and pushes.
    #[inline]
    pub fn commit(&mut self, n: Option<VtxNext>) {
        let Some(n) = &n else { return };
        if n.step.is_some() || n.intro.is_some() || n.parsed.is_some() || n.ovr_load.1 > 0 {
            self.v2.commit(n.step.as_ref(), self.produced, n.intro.as_ref(), n.parsed, n.ovr_load);
        }
        if n.push.is_some() {
            self.buf.consume(n.consume);
            self.produced += 1;
        }
        if n.load_bits > 0 {
            self.buf.append(n.load, n.load_bits);
        }
        self.delivered += n.pop as u64;
        let cap = self.fifo.len();
        if n.pop && self.len > 0 {
            self.head = if self.head + 1 == cap { 0 } else { self.head + 1 };
            self.len -= 1;
        }
        if let Some(r) = n.push {
            if (self.len as usize) < cap {
                self.fifo[wrap(self.head + self.len as usize, cap)] = r;
                self.len += 1;
            }
        }
    }
}
