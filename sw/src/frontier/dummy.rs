//! The paper's dummy frontier: the frontier an editor resumes decoding on mid-stream, with the right
//! length, push numbers and dead flags but unknown vertices (except those the editor plants).
//!
//! The dead flags come from the exit flags: a packed bit array, bit p set when the entry with push number
//! p left the frontier dead (LSB first in each word), recorded by the editor's indexing pass. This is the
//! whole API the editor uses to build, advance and give back a dummy frontier.

use super::{Frontier, DEAD, UNKNOWN};

/// Entries a head-exact dummy frontier writes exactly at a time.
const FILL_STEP: u64 = 32;

/// The slots of a dummy frontier's buffer that no longer hold the placeholder (unknown vertex, dead).
#[derive(Clone, Debug)]
pub(super) struct Written {
    /// Push numbers written exactly at creation and by refills.
    exact: (u64, u64),
    /// Push number of the tail, written apart.
    tail: u64,
    /// A head-exact dummy frontier (see [`Frontier::dummy_head_exact`]) extends its exact region once
    /// its head has passed this push number.
    guard: u64,
    /// Push number of the first push after creation (later pushes write from here on).
    pushes: u64,
    planted: Vec<usize>,
    /// The buffer was reallocated: every slot may differ.
    pub(super) whole: bool,
}

/// A frontier buffer kept between dummy frontiers (an editor's resumes), every slot holding the
/// placeholder (unknown vertex, dead flag) so a new dummy frontier writes only its exact region.
#[derive(Clone, Debug, Default)]
pub struct DummyBuffer {
    buf: Vec<u32>,
}

impl DummyBuffer {
    /// An empty buffer (the first dummy frontier allocates).
    pub fn new() -> Self {
        Self::default()
    }
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.buf.len() * 4
    }
}

/// Bit `p` of the exit flags (set: the entry with push number p left the frontier dead).
fn exit_dead_at(dead: &[u64], p: u64) -> bool {
    dead.get((p / 64) as usize).is_some_and(|w| (w >> (p % 64)) & 1 != 0)
}

/// Entries with push numbers in `from..to` whose exit flag is live.
fn live_count(dead: &[u64], from: u64, to: u64) -> u64 {
    let mut n = 0;
    let mut q = from;
    while q < to {
        let run = (to - q).min(64 - q % 64);
        let word = dead.get((q / 64) as usize).copied().unwrap_or(0) >> (q % 64);
        let bits = if run == 64 { word } else { word & ((1u64 << run) - 1) };
        n += run - bits.count_ones() as u64;
        q += run;
    }
    n
}

/// The largest head push number h >= `from` for which `h..to` still holds four entries that leave live
/// (`from` - 1 when none does, so the first check extends the region).
fn fourth_last_live(dead: &[u64], from: u64, to: u64) -> u64 {
    let mut seen = 0;
    let mut p = to;
    while p > from {
        p -= 1;
        if !exit_dead_at(dead, p) {
            seen += 1;
            if seen == 4 {
                return p;
            }
        }
    }
    from.wrapping_sub(1)
}

/// Where the exact region of a head-exact dummy frontier whose head is push number `pops` ends when it
/// grows past `from`: in steps of [`FILL_STEP`] (at most to `end`, the tail) until it holds at least four
/// entries that leave live, since settling pops the dead run before a live head and a step pops at most
/// three more.
fn exact_end(dead: &[u64], pops: u64, from: u64, end: u64) -> u64 {
    let mut to = (from + FILL_STEP).min(end);
    while to < end && live_count(dead, pops, to) < 4 {
        to = (to + FILL_STEP).min(end);
    }
    to
}

impl Frontier {
    /// The paper's dummy frontier: `len` entries of unknown vertex whose head is push number `pops` (so
    /// positions and push numbers line up with the stream's), dead flags from a packed bit array (bit p
    /// of `dead` = entry with push number p, LSB first in each word), with the tail's flag given apart;
    /// reuses `buf`'s allocation.
    pub fn dummy(pops: u64, len: usize, dead: &[u64], tail_dead: bool, buf: DummyBuffer) -> Self {
        Self::dummy_partial(pops, len, dead, tail_dead, len, buf)
    }

    /// A dummy frontier (as [`Self::dummy`]) on which only the head region about to be popped is written
    /// exactly, in steps of 32 entries: the cost of a resume does not grow with the frontier's length.
    /// Call [`Self::keep_head_exact`] before each step so the region stays ahead of the head.
    pub fn dummy_head_exact(pops: u64, len: usize, dead: &[u64], tail_dead: bool, buf: DummyBuffer) -> Self {
        let end = pops + (len as u64).saturating_sub(1);
        let filled_to = exact_end(dead, pops, pops, end);
        let mut f = Self::dummy_partial(pops, len, dead, tail_dead, (filled_to - pops) as usize, buf);
        if let Some(w) = &mut f.written {
            w.guard = fourth_last_live(dead, pops, filled_to);
        }
        f
    }

    /// Extends the exact region of a [`Self::dummy_head_exact`] frontier once its head has come close to
    /// the region's end (`dead` the same exit flags it was made from); does nothing on any other frontier.
    pub fn keep_head_exact(&mut self, dead: &[u64]) {
        let Some(w) = &self.written else { return };
        let (filled_to, end) = (w.exact.1, w.tail);
        if filled_to < end && self.pops > w.guard {
            let pops = self.pops;
            let to = exact_end(dead, pops, filled_to, end);
            self.refill(filled_to, to, dead);
            if let Some(w) = &mut self.written {
                w.guard = fourth_last_live(dead, pops, to);
            }
        }
    }

    /// As [`Self::dummy`], writing only the first `filled` entries (and the tail) exactly; the
    /// others hold unknown vertices flagged dead until `refill` writes them. The live count is
    /// exact from the start (a popcount), and a dead placeholder agrees with the exit-flag reading of
    /// every later kill (only entries that leave dead are ever killed), so the placeholders are safe as
    /// long as they are refilled before they reach the head.
    ///
    /// The cost is O(filled + len / 64), not O(len): `buf` already holds placeholders everywhere (see
    /// [`DummyBuffer`]) and only the exact region is written.
    fn dummy_partial(pops: u64, len: usize, dead: &[u64], tail_dead: bool, filled: usize, buf: DummyBuffer) -> Self {
        let need = (len + 64).next_power_of_two().max(64);
        let mut buf = buf.buf;
        if buf.len() < need {
            buf.clear();
            buf.resize(need, UNKNOWN | DEAD);
        }
        let cap = buf.len();
        let mask = cap as u64 - 1;
        // The entries occupy at most two contiguous runs of the ring buffer; fill them word by word.
        let mut live = 0usize;
        let mut p = pops;
        let end = pops + len.saturating_sub(1) as u64; // the tail is set apart
        let fill_end = end.min(pops + filled as u64);
        // Exact live count over the whole dummy range.
        live += live_count(dead, pops, end) as usize;
        while p < fill_end {
            let slot = (p & mask) as usize;
            let run = (fill_end - p).min(cap as u64 - slot as u64).min(64 - p % 64) as usize;
            let word = dead.get((p / 64) as usize).copied().unwrap_or(0) >> (p % 64);
            for (i, e) in buf[slot..slot + run].iter_mut().enumerate() {
                *e = UNKNOWN | (((word >> i) & 1) as u32) << 31;
            }
            p += run as u64;
        }
        if len > 0 {
            buf[(end & mask) as usize] = UNKNOWN | if tail_dead { DEAD } else { 0 };
            live += !tail_dead as usize;
        }
        let mut f = Frontier::from_buffer(buf, pops, len);
        f.live = live;
        f.written = Some(Written {
            exact: (pops, fill_end),
            tail: end,
            guard: u64::MAX,
            pushes: pops + len as u64,
            planted: Vec::new(),
            whole: false,
        });
        f
    }

    /// Writes the exact dead flags of the entries with push numbers in `from..to` (keeping their
    /// vertices), leaving the live count alone: see `dummy_partial`.
    fn refill(&mut self, from: u64, to: u64, dead: &[u64]) {
        for p in from.max(self.pops)..to.min(self.pushes) {
            let d = exit_dead_at(dead, p);
            let i = (p & self.mask) as usize;
            self.buf[i] = (self.buf[i] & !DEAD) | if d { DEAD } else { 0 };
        }
        if let Some(w) = &mut self.written {
            w.exact.1 = w.exact.1.max(to);
        }
    }

    /// Gives back the buffer of a dummy frontier for reuse, its written slots reset to placeholders.
    pub fn into_dummy_buffer(self) -> DummyBuffer {
        let mut buf = self.buf;
        let cap = buf.len() as u64;
        let mask = self.mask;
        let reset = |buf: &mut Vec<u32>, from: u64, to: u64| {
            if to.saturating_sub(from) >= cap {
                buf.fill(UNKNOWN | DEAD);
            } else {
                for p in from..to {
                    buf[(p & mask) as usize] = UNKNOWN | DEAD;
                }
            }
        };
        match self.written {
            Some(w) if !w.whole => {
                reset(&mut buf, w.exact.0, w.exact.1);
                reset(&mut buf, w.tail, w.tail + 1);
                reset(&mut buf, w.pushes, self.pushes);
                for slot in w.planted {
                    buf[slot] = UNKNOWN | DEAD;
                }
            }
            _ => buf.fill(UNKNOWN | DEAD),
        }
        DummyBuffer { buf }
    }

    /// Puts a known vertex id into the entry at offset `k`, keeping its dead flag (an editor that knows
    /// which vertex a dummy entry holds).
    pub fn plant(&mut self, k: usize, v: u32) {
        let i = self.slot(k);
        self.buf[i] = (self.buf[i] & DEAD) | (v & !DEAD);
        if let Some(w) = &mut self.written {
            w.planted.push(i);
        }
    }
}
