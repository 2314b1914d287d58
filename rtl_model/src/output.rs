//! Triangle assembly (the status-bit filter), the triangle output FIFO and the vertex channel.

use crate::bits::{wrap, BitBuf};
use crate::ports::{AsmEdgeIn, AsmIn, OfifoEdgeIn, OfifoIn, VtxIn};
pub use crate::ports::{AsmOut, OutPort, VtxOut};
use crate::types::{Triangle, VertexRecord};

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
/// output FIFO, whose read side is the model's vertex port (`vtx.valid` / `vtx.ready`).
#[derive(Clone, Debug)]
pub struct VertexChannel {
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
}

impl VertexChannel {
    /// A channel with an output FIFO of `cap` records.
    pub fn new(cap: u32) -> VertexChannel {
        VertexChannel {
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
    /// The next state, or None when nothing changes this cycle (the channel idles once the vertex
    /// array has been delivered).
    #[inline]
    pub fn next(&self, i: &VtxIn, o: &VtxOut) -> Option<VtxNext> {
        if o.record.is_none() && !o.take && !o.fire {
            return None;
        }
        let mut n = VtxNext { consume: 0, push: o.record, load: 0, load_bits: 0, pop: o.fire };
        if o.record.is_some() {
            n.consume = i.hdr.map_or(0, |h| h.record_bits);
        }
        if o.take {
            if let (Some(h), Some(&(addr, data))) = (i.hdr, i.vfifo) {
                let wb = i.word_bytes as u64;
                let base = addr * wb;
                let lo = base.max(96);
                let hi = (base + wb).min(h.cmd_off);
                if hi > lo {
                    n.load = data << (8 * (lo - base) as u32);
                    n.load_bits = ((hi - lo) * 8) as u32;
                }
            }
        }
        Some(n)
    }
    /// The clock edge: the aligner drops the unpacked record's bits and takes the word's, the output
    /// FIFO pops and pushes.
    #[inline]
    pub fn commit(&mut self, n: Option<VtxNext>) {
        let Some(n) = n else { return };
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
