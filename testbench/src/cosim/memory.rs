//! The memory the co-simulation's design reads the stream from: the same pipeline as the cycle model's
//! MEM (docs/rtl.md section 3): a request accepted in cycle c (`mem_req_valid`, which already includes
//! `mem_ready`) returns in cycle c + `read_latency`, in order, one a cycle; words are `word_bytes`
//! wide, MSB-aligned in 128 bits, bytes past the stream read as 0.

use rtl_model::fetch::read_word;

/// A response: (stream id, word address, data).
pub type Rsp = (u8, u64, u128);

/// The memory pipeline.
#[derive(Clone, Debug)]
pub struct MemoryModel {
    pipe: Vec<Option<(u8, u64)>>,
    head: usize,
    word_bytes: u32,
    in_flight: u32,
}

impl MemoryModel {
    /// An empty memory of `read_latency` (>= 1) cycles and `word_bytes` wide words.
    pub fn new(read_latency: u32, word_bytes: u32) -> MemoryModel {
        MemoryModel { pipe: vec![None; read_latency.max(1) as usize], head: 0, word_bytes, in_flight: 0 }
    }

    /// This cycle's response.
    #[inline]
    pub fn rsp(&self, image: &[u8]) -> Option<Rsp> {
        self.pipe[self.head].map(|(s, a)| (s, a, read_word(image, a, self.word_bytes)))
    }

    /// Requests in flight.
    pub fn in_flight(&self) -> u32 {
        self.in_flight
    }

    /// The clock edge: this cycle's accepted request enters the pipeline.
    #[inline]
    pub fn edge(&mut self, req: Option<(u8, u64)>) {
        let out = self.pipe[self.head].is_some() as u32;
        self.in_flight = self.in_flight + req.is_some() as u32 - out;
        self.pipe[self.head] = req;
        self.head = (self.head + 1) % self.pipe.len();
    }
}
