//! External memory, the fetch unit (three read streams on one memory port) and the word FIFOs.

pub use crate::bits::wrap;
use crate::ports::{FetchEdgeIn, FetchIn, FetchOut, FifoIn, FifoOut, MemEdgeIn, MemIn, MemOut, Word};
pub use crate::ports::{MemReq, MemRsp, StreamId};

/// Reads `w` bytes at word address `addr` of the image, MSB-aligned.
#[inline]
pub fn read_word(image: &[u8], addr: u64, w: u32) -> u128 {
    let start = addr.saturating_mul(w as u64);
    if w == 8 && start.saturating_add(8) <= image.len() as u64 {
        let s = start as usize;
        let mut a = [0u8; 8];
        a.copy_from_slice(&image[s..s + 8]);
        return (u64::from_be_bytes(a) as u128) << 64;
    }
    let mut x: u128 = 0;
    for i in 0..w as u64 {
        let b = match start.checked_add(i) {
            Some(a) if a < image.len() as u64 => image[a as usize],
            _ => 0,
        };
        x |= (b as u128) << (120 - 8 * i);
    }
    x
}

/// The external memory: a pipeline of `read_latency` stages accepting one request a cycle.
#[derive(Clone, Debug)]
pub struct Memory {
    /// Slot `head` holds the request issued `read_latency` cycles ago.
    pipe: Vec<Option<MemReq>>,
    head: usize,
    /// Requests in flight (for the probe).
    in_flight: u32,
}

/// The memory pipeline's next state: the request entering it and the count in flight.
pub struct MemNext {
    slot: Option<MemReq>,
    in_flight: u32,
}

impl Memory {
    /// A memory of `latency` cycles (at least 1), empty.
    pub fn new(latency: u32) -> Memory {
        Memory { pipe: vec![None; latency.max(1) as usize], head: 0, in_flight: 0 }
    }
    /// Requests in flight.
    #[inline]
    pub fn in_flight(&self) -> u32 {
        self.in_flight
    }
    /// This cycle's response (the request issued `read_latency` cycles ago).
    #[inline]
    pub fn comb(&self, i: &MemIn) -> MemOut {
        MemOut {
            rsp: self.pipe[self.head].map(|r| MemRsp {
                stream: r.stream,
                addr: r.addr,
                data: read_word(i.image, r.addr, i.word_bytes),
            }),
        }
    }
    /// Phase B: this cycle's request enters the pipeline.
    #[inline]
    pub fn next(&self, e: &MemEdgeIn) -> MemNext {
        let out = self.pipe[self.head].is_some() as u32;
        MemNext { slot: e.req, in_flight: self.in_flight + e.req.is_some() as u32 - out }
    }
    /// The clock edge.
    #[inline]
    pub fn commit(&mut self, n: MemNext) {
        self.pipe[self.head] = n.slot;
        self.head += 1;
        if self.head == self.pipe.len() {
            self.head = 0;
        }
        self.in_flight = n.in_flight;
    }
}

/// The fetch unit: address generators for the header, the command stream and the vertex array, with
/// credit-based flow control into the word FIFOs and a round-robin arbiter onto the memory port.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fetch {
    /// Header stream: next word address.
    pub hdr_next: u64,
    /// Header stream: end word address (exclusive).
    pub hdr_end: u64,
    /// The command and vertex streams have been set up from the checked header.
    pub started: bool,
    /// Command stream: next word address.
    pub cmd_next: u64,
    /// Command stream: end word address (exclusive).
    pub cmd_end: u64,
    /// Vertex stream: next word address.
    pub vtx_next: u64,
    /// Vertex stream: end word address (exclusive).
    pub vtx_end: u64,
    /// Override stream (version 2): next word address.
    pub ovr_next: u64,
    /// Override stream: end word address (exclusive).
    pub ovr_end: u64,
    /// Override-stream requests in flight (its FIFO's credit).
    pub in_flight_ovr: u32,
    /// The last grant went to the override stream (round-robin state, with `rr_vtx`).
    pub rr_ovr: bool,
    /// Requests in flight, all streams.
    pub in_flight: u32,
    /// Command-stream requests in flight (its FIFO's credit).
    pub in_flight_cmd: u32,
    /// Vertex-stream requests in flight (its FIFO's credit).
    pub in_flight_vtx: u32,
    /// The last grant went to the vertex stream (round-robin state).
    pub rr_vtx: bool,
}

impl Fetch {
    /// The reset state for a `word_bytes` wide bus: the header stream first.
    pub fn reset(word_bytes: u32) -> Fetch {
        // rr_vtx starts set: on the first tie the command stream goes first.
        Fetch { hdr_end: 96 / word_bytes as u64, rr_vtx: true, ..Default::default() }
    }

    /// The header stream's end: 96 bytes, 112 once HDR has seen a version 2 header.
    #[inline]
    fn hdr_end(&self, i: &FetchIn) -> u64 {
        if i.hdr_more {
            self.hdr_end.max(112 / i.word_bytes as u64)
        } else {
            self.hdr_end
        }
    }

    /// Phase A: the request issued this cycle, if any (credit and round-robin).
    #[inline]
    pub fn comb(&self, i: &FetchIn) -> FetchOut {
        FetchOut { req: if i.mem_ready { self.request(i) } else { None } }
    }

    /// The request the arbiter picks, before the bus's `mem_ready`.
    #[inline]
    fn request(&self, i: &FetchIn) -> Option<MemReq> {
        if i.halted || self.in_flight >= i.max_outstanding {
            return None;
        }
        if self.hdr_next < self.hdr_end(i) {
            return Some(MemReq { stream: StreamId::Header, addr: self.hdr_next });
        }
        if !self.started {
            return None;
        }
        let cmd_ok = self.cmd_next < self.cmd_end && i.cfifo_count + self.in_flight_cmd < i.cmd_fifo_words;
        let vtx_ok = self.vtx_next < self.vtx_end && i.vfifo_count + self.in_flight_vtx < i.vtx_fifo_words;
        let ovr_ok = self.ovr_next < self.ovr_end && i.rfifo_count + self.in_flight_ovr < i.ovr_fifo_words;
        // Round robin: after the command stream the vertex stream, then the override stream, then the
        // command stream again (with no override stream, the command and vertex streams alternate).
        let order = if self.rr_ovr {
            [StreamId::Command, StreamId::Vertex, StreamId::Override]
        } else if self.rr_vtx {
            [StreamId::Override, StreamId::Command, StreamId::Vertex]
        } else {
            [StreamId::Vertex, StreamId::Override, StreamId::Command]
        };
        let pick = order.into_iter().find(|s| match s {
            StreamId::Command => cmd_ok,
            StreamId::Vertex => vtx_ok,
            StreamId::Override => ovr_ok,
            StreamId::Header => false,
        })?;
        Some(match pick {
            StreamId::Vertex => MemReq { stream: StreamId::Vertex, addr: self.vtx_next },
            StreamId::Override => MemReq { stream: StreamId::Override, addr: self.ovr_next },
            _ => MemReq { stream: StreamId::Command, addr: self.cmd_next },
        })
    }

    /// Phase B: the events of the cycle that move the address generators and counters (applied at the
    /// clock edge by [`Fetch::commit`]).
    #[inline]
    pub fn next(&self, i: &FetchIn, o: &FetchOut, e: &FetchEdgeIn) -> FetchNext {
        let mut n = FetchNext { setup: None, issued: o.req.map(|r| r.stream), returned: e.rsp_stream };
        if !self.started {
            if let Some(h) = i.hdr {
                let wb = i.word_bytes as u64;
                // The vertex stream starts at byte 96 in both versions (the CRC's engine V takes a
                // version 2 header's last 16 bytes from it).
                let ovr_end = h.len - 4;
                n.setup = Some(StreamSetup {
                    vtx_next: 96 / wb,
                    vtx_end: if h.cmd_off > 96 { h.cmd_off.div_ceil(wb) } else { 96 / wb },
                    cmd_next: h.cmd_off / wb,
                    cmd_end: h.len.div_ceil(wb),
                    ovr_next: h.ovr_off / wb,
                    ovr_end: if h.override_count > 0 { ovr_end.div_ceil(wb) } else { h.ovr_off / wb },
                });
            }
        }
        n
    }

    /// The clock edge.
    #[inline]
    pub fn commit(&mut self, n: FetchNext) {
        if let Some(s) = n.setup {
            self.started = true;
            self.vtx_next = s.vtx_next;
            self.vtx_end = s.vtx_end;
            self.cmd_next = s.cmd_next;
            self.cmd_end = s.cmd_end;
            self.ovr_next = s.ovr_next;
            self.ovr_end = s.ovr_end;
        }
        if let Some(stream) = n.issued {
            self.in_flight += 1;
            match stream {
                StreamId::Header => self.hdr_next += 1,
                StreamId::Command => {
                    self.cmd_next += 1;
                    self.in_flight_cmd += 1;
                    self.rr_vtx = false;
                    self.rr_ovr = false;
                }
                StreamId::Vertex => {
                    self.vtx_next += 1;
                    self.in_flight_vtx += 1;
                    self.rr_vtx = true;
                    self.rr_ovr = false;
                }
                StreamId::Override => {
                    self.ovr_next += 1;
                    self.in_flight_ovr += 1;
                    self.rr_vtx = false;
                    self.rr_ovr = true;
                }
            }
        }
        if let Some(stream) = n.returned {
            self.in_flight -= 1;
            match stream {
                StreamId::Command => self.in_flight_cmd -= 1,
                StreamId::Vertex => self.in_flight_vtx -= 1,
                StreamId::Override => self.in_flight_ovr -= 1,
                StreamId::Header => {}
            }
        }
    }
}

/// The command and vertex address generators' start and end, set up once the header has checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StreamSetup {
    /// Vertex stream: first word address.
    pub vtx_next: u64,
    /// Vertex stream: end word address (exclusive).
    pub vtx_end: u64,
    /// Command stream: first word address.
    pub cmd_next: u64,
    /// Command stream: end word address (exclusive).
    pub cmd_end: u64,
    /// Override stream: first word address.
    pub ovr_next: u64,
    /// Override stream: end word address (exclusive; empty without overrides).
    pub ovr_end: u64,
}

/// The fetch unit's next state as the events of the cycle: the streams set up, the request issued
/// (its stream), the response returned (its stream).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FetchNext {
    /// The command and vertex streams are set up this cycle.
    pub setup: Option<StreamSetup>,
    /// A request issued this cycle (its stream).
    pub issued: Option<StreamId>,
    /// A response returned this cycle (its stream).
    pub returned: Option<StreamId>,
}

/// A word FIFO (ring buffer) between the memory return path and a consumer.
#[derive(Clone, Debug)]
pub struct WordFifo {
    buf: Vec<Word>,
    head: usize,
    len: u32,
    stream: StreamId,
}

/// A word FIFO's next state: the word pushed and whether the front is popped.
pub struct FifoNext {
    push: Option<Word>,
    pop: bool,
}

impl WordFifo {
    /// An empty FIFO of `cap` words for `stream`'s responses.
    pub fn new(cap: u32, stream: StreamId) -> WordFifo {
        WordFifo { buf: vec![(0, 0); cap as usize], head: 0, len: 0, stream }
    }
    /// Words held.
    #[inline]
    pub fn len(&self) -> u32 {
        self.len
    }
    /// No word held.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The front word `(address, data)`.
    #[inline]
    pub fn front(&self) -> Option<Word> {
        if self.len > 0 {
            Some(self.buf[self.head])
        } else {
            None
        }
    }
    /// The front word in place (`valid` and the data).
    #[inline]
    pub fn front_ref(&self) -> Option<&Word> {
        if self.len > 0 {
            self.buf.get(self.head)
        } else {
            None
        }
    }
    /// The outputs: count and front word.
    #[inline]
    pub fn out(&self) -> FifoOut {
        FifoOut { count: self.len, front: self.front() }
    }
    /// Phase B: the response's word pushed when it is this FIFO's stream, the front popped.
    #[inline]
    pub fn next(&self, i: &FifoIn) -> FifoNext {
        let push = match i.rsp {
            Some(r) if r.stream == self.stream => Some((r.addr, r.data)),
            _ => None,
        };
        FifoNext { push, pop: i.pop && self.len > 0 }
    }
    /// The clock edge.
    #[inline]
    pub fn commit(&mut self, n: FifoNext) {
        let rsp = n.push.map(|(addr, data)| MemRsp { stream: self.stream, addr, data });
        self.commit_push(&FifoIn { rsp: rsp.as_ref(), pop: n.pop });
    }
    /// The clock edge straight from the inputs ([`WordFifo::next`] and [`WordFifo::commit`] in one).
    #[inline]
    pub fn commit_push(&mut self, i: &FifoIn) {
        let cap = self.buf.len();
        if i.pop && self.len > 0 {
            self.head = if self.head + 1 == cap { 0 } else { self.head + 1 };
            self.len -= 1;
        }
        if let Some(r) = i.rsp {
            // Credits guarantee room; a word that found none would be a model bug, so it is dropped
            // rather than overwriting (the equivalence tests would catch the loss).
            if r.stream == self.stream && (self.len as usize) < cap {
                let tail = wrap(self.head + self.len as usize, cap);
                self.buf[tail] = (r.addr, r.data);
                self.len += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_msb_aligned_and_zero_past_the_image() {
        let img = [1u8, 2, 3, 4, 5];
        assert_eq!(read_word(&img, 0, 4), 0x0102_0304u128 << 96);
        assert_eq!(read_word(&img, 1, 4), 0x0500_0000u128 << 96);
        assert_eq!(read_word(&img, u64::MAX, 16), 0);
        let img8: Vec<u8> = (0..16).collect();
        assert_eq!(read_word(&img8, 1, 8), 0x0809_0a0b_0c0d_0e0fu128 << 64);
    }

    #[test]
    fn word_fifo_order_and_capacity() {
        let mut f = WordFifo::new(2, StreamId::Command);
        f.commit(FifoNext { push: Some((1, 10)), pop: false });
        f.commit(FifoNext { push: Some((2, 20)), pop: false });
        f.commit(FifoNext { push: Some((3, 30)), pop: false }); // full: dropped (credits prevent it)
        assert_eq!((f.len(), f.front()), (2, Some((1, 10))));
        f.commit(FifoNext { push: Some((3, 30)), pop: true });
        assert_eq!(f.front(), Some((2, 20)));
        f.commit(FifoNext { push: None, pop: true });
        assert_eq!(f.front(), Some((3, 30)));
    }
}
