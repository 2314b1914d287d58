//! The frontier: one circular buffer changed only by pops at the head and pushes at the tail, every other
//! access a read (or a dead-flag write) at an offset from the head. Entries are vertex ids; the top bit
//! of an entry is its dead-edge flag (the edge from the entry to the next one has no unvisited triangle).
//!
//! The transitions here are the format's semantics; the encoder and the golden decoder both run them.

/// An entry whose vertex is unknown (the paper's dummy frontier, -1).
pub const UNKNOWN: u32 = 0x7fff_ffff;
const DEAD: u32 = 0x8000_0000;
/// No entry holds this value as its vertex (vertices are entries without the dead flag).
const NO_VERTEX: u32 = u32::MAX;

/// Per-vertex occurrence tracking (encoder only): how many times a vertex stands on the frontier and the
/// push number of its newest occurrence.
#[derive(Clone, Debug, Default)]
pub struct Occurrences {
    pub count: Vec<u32>,
    pub last_push: Vec<u64>,
}

/// Entries live at `buf[push_number & mask]`: the head is push number `pops`, the tail `pushes - 1`, so an
/// entry's position is `push_number - pops`, exactly as in hardware with free-running pointers.
#[derive(Clone, Debug)]
pub struct Frontier {
    buf: Vec<u32>,
    mask: u64,
    live: usize,
    pushes: u64,
    pops: u64,
    max_len: usize,
    track: Option<Occurrences>,
    /// When set, the dead flag of every popped entry, indexed by push number from `pop_log_base`.
    pop_log: Option<bitvec::vec::BitVec<u64>>,
    pop_log_base: u64,
    watch: Option<Watch>,
    /// Any of the hooks above is set: the hot path tests one flag.
    hooked: bool,
    /// Every push and pop goes through the hooks (tracking, pop log, a watch of several vertices);
    /// otherwise only those of `watch_v`, the one watched vertex (the editor's windows).
    hook_all: bool,
    watch_v: u32,
    /// For a dummy frontier: which slots differ from the placeholder.
    written: Option<Written>,
}

/// The slots of a dummy frontier's buffer that no longer hold the placeholder (unknown vertex, dead).
#[derive(Clone, Debug)]
struct Written {
    /// Push numbers written exactly at creation and by refills.
    exact: (u64, u64),
    tail: u64,
    /// Push number of the first push after creation (later pushes write from here on).
    pushes: u64,
    planted: Vec<usize>,
    /// The buffer was reallocated: every slot may differ.
    whole: bool,
}

/// A frontier buffer kept between dummy frontiers (an editor's resumes), every slot holding the
/// placeholder (unknown vertex, dead flag) so a new dummy frontier writes only its exact region.
#[derive(Clone, Debug, Default)]
pub struct DummyBuffer {
    buf: Vec<u32>,
}

impl DummyBuffer {
    pub fn new() -> Self {
        Self::default()
    }
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.buf.len() * 4
    }
}

/// Counts how many times each of a few watched vertices stands on the frontier (an editor waiting for a
/// vertex to leave it).
#[derive(Clone, Debug, Default)]
pub struct Watch {
    /// Sorted vertex ids.
    pub ids: Vec<u32>,
    pub counts: Vec<u32>,
    /// Pushes seen per watched vertex.
    pub pushes: Vec<u32>,
    /// Push numbers of each watched vertex's entries still on the frontier (those pushed while
    /// watching, plus those present when the watch started).
    pub entries: Vec<Vec<u64>>,
    /// Every push and pop of a watched vertex's entry while watching: (push number, popped?).
    pub log: Vec<(u64, bool)>,
}

impl Watch {
    pub fn new(mut ids: Vec<u32>) -> Self {
        ids.sort_unstable();
        ids.dedup();
        let n = ids.len();
        Watch { ids, counts: vec![0; n], pushes: vec![0; n], entries: vec![Vec::new(); n], log: Vec::new() }
    }
    /// Watches one vertex whose entries on the frontier are exactly `entries`, reusing the allocations.
    pub fn reset_known(&mut self, v: u32, entries: &[u64]) {
        self.ids.clear();
        self.ids.push(v);
        self.counts.clear();
        self.counts.push(entries.len() as u32);
        self.pushes.clear();
        self.pushes.push(0);
        self.entries.truncate(1);
        if self.entries.is_empty() {
            self.entries.push(Vec::new());
        }
        self.entries[0].clear();
        self.entries[0].extend_from_slice(entries);
        self.log.clear();
    }
    pub fn count(&self, v: u32) -> Option<u32> {
        self.ids.binary_search(&v).ok().map(|i| self.counts[i])
    }
}

impl Default for Frontier {
    fn default() -> Self {
        Self::new()
    }
}

impl Frontier {
    pub fn new() -> Self {
        Frontier {
            buf: vec![0; 64],
            mask: 63,
            live: 0,
            pushes: 0,
            pops: 0,
            max_len: 0,
            track: None,
            pop_log: None,
            pop_log_base: 0,
            watch: None,
            hooked: false,
            hook_all: false,
            watch_v: NO_VERTEX,
            written: None,
        }
    }

    /// A frontier that also tracks where each of `vertices` vertices stands (for the encoder).
    pub fn with_tracking(vertices: usize) -> Self {
        let mut f = Self::new();
        f.track = Some(Occurrences { count: vec![0; vertices], last_push: vec![0; vertices] });
        f.rehook();
        f
    }

    /// The paper's dummy frontier: `len` entries of unknown vertex whose head is push number `pops` (so
    /// positions and push numbers line up with the stream's), dead flags from a packed bit array (bit p
    /// of `dead` = entry with push number p, LSB first in each word), with the tail's flag given apart;
    /// reuses `buf`'s allocation.
    pub fn dummy_from_bits(pops: u64, len: usize, dead: &[u64], tail_dead: bool, buf: DummyBuffer) -> Self {
        Self::dummy_partial(pops, len, dead, tail_dead, len, buf)
    }

    /// As [`Self::dummy_from_bits`], writing only the first `filled` entries (and the tail) exactly; the
    /// others hold unknown vertices flagged dead until [`Self::refill`] writes them. The live count is
    /// exact from the start (a popcount), and a dead placeholder agrees with the exit-flag reading of
    /// every later kill (only entries that leave dead are ever killed), so the placeholders are safe as
    /// long as they are refilled before they reach the head.
    ///
    /// The cost is O(filled + len / 64), not O(len): `buf` already holds placeholders everywhere (see
    /// [`DummyBuffer`]) and only the exact region is written.
    pub fn dummy_partial(pops: u64, len: usize, dead: &[u64], tail_dead: bool, filled: usize, buf: DummyBuffer) -> Self {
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
        let mut q = pops;
        while q < end {
            let run = (end - q).min(64 - q % 64);
            let word = dead.get((q / 64) as usize).copied().unwrap_or(0) >> (q % 64);
            let bits = if run == 64 { word } else { word & ((1u64 << run) - 1) };
            live += run as usize - bits.count_ones() as usize;
            q += run;
        }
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
        Frontier {
            buf,
            mask,
            live,
            pushes: pops + len as u64,
            pops,
            max_len: 0,
            track: None,
            pop_log: None,
            pop_log_base: 0,
            watch: None,
            hooked: false,
            hook_all: false,
            watch_v: NO_VERTEX,
            written: Some(Written { exact: (pops, fill_end), tail: end, pushes: pops + len as u64, planted: Vec::new(), whole: false }),
        }
    }

    /// Writes the exact dead flags of the entries with push numbers in `from..to` (keeping their
    /// vertices), leaving the live count alone: see [`Self::dummy_partial`].
    pub fn refill(&mut self, from: u64, to: u64, dead: &[u64]) {
        for p in from.max(self.pops)..to.min(self.pushes) {
            let d = dead.get((p / 64) as usize).is_some_and(|w| (w >> (p % 64)) & 1 != 0);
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

    /// Push number of the entry at offset `k`.
    pub fn push_number(&self, k: usize) -> u64 {
        self.pops + k as u64
    }

    #[inline(always)]
    pub fn len(&self) -> usize {
        (self.pushes - self.pops) as usize
    }
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.pushes == self.pops
    }
    /// Entries whose edge is live.
    #[inline(always)]
    pub fn live(&self) -> usize {
        self.live
    }
    pub fn pushes(&self) -> u64 {
        self.pushes
    }
    pub fn pops(&self) -> u64 {
        self.pops
    }
    /// Largest length reached, tracked only while a hook (encoder tracking, pop log, watch) is set; the
    /// golden decoder keeps its own maximum.
    pub fn max_len(&self) -> usize {
        self.max_len
    }
    pub fn occurrences(&self) -> Option<&Occurrences> {
        self.track.as_ref()
    }

    #[inline(always)]
    fn slot(&self, k: usize) -> usize {
        ((self.pops + k as u64) & self.mask) as usize
    }
    #[inline(always)]
    fn raw(&self, k: usize) -> u32 {
        self.buf[self.slot(k)]
    }
    /// Vertex at offset `k` from the head (`k < len`).
    #[inline(always)]
    pub fn vertex(&self, k: usize) -> u32 {
        self.raw(k) & !DEAD
    }
    #[inline(always)]
    pub fn is_dead(&self, k: usize) -> bool {
        self.raw(k) & DEAD != 0
    }
    #[inline(always)]
    pub fn tail_dead(&self) -> bool {
        self.is_dead(self.len() - 1)
    }

    #[inline(always)]
    pub fn set_dead(&mut self, k: usize) {
        let i = self.slot(k);
        if self.buf[i] & DEAD == 0 {
            self.buf[i] |= DEAD;
            self.live -= 1;
        }
    }
    #[inline(always)]
    fn set_live(&mut self, k: usize) {
        let i = self.slot(k);
        if self.buf[i] & DEAD != 0 {
            self.buf[i] &= !DEAD;
            self.live += 1;
        }
    }

    #[inline(always)]
    pub fn push(&mut self, v: u32, dead: bool) {
        if self.len() == self.buf.len() {
            self.grow();
        }
        let i = (self.pushes & self.mask) as usize;
        self.buf[i] = v | if dead { DEAD } else { 0 };
        self.live += !dead as usize;
        self.pushes += 1;
        if self.hooked && (self.hook_all || v == self.watch_v) {
            self.track_push(v);
        }
    }

    /// Pops the head; returns (vertex, dead).
    #[inline(always)]
    pub fn pop(&mut self) -> (u32, bool) {
        debug_assert!(!self.is_empty());
        let e = self.buf[(self.pops & self.mask) as usize];
        self.pops += 1;
        let dead = e & DEAD != 0;
        self.live -= !dead as usize;
        let v = e & !DEAD;
        if self.hooked && (self.hook_all || v == self.watch_v) {
            self.track_pop(v, dead);
        }
        (v, dead)
    }

    /// Starts logging the dead flag of every entry as it leaves the frontier (the editor's record of
    /// which entries a dummy frontier holds dead).
    pub fn log_pops(&mut self) {
        self.pop_log = Some(bitvec::vec::BitVec::new());
        self.pop_log_base = self.pops;
        self.rehook();
    }

    /// Starts watching one vertex whose entries on the frontier are exactly those with the given push
    /// numbers (no scan of the frontier).
    pub fn set_watch_known(&mut self, v: u32, entries: Vec<u64>) {
        let mut w = Watch::new(vec![v]);
        w.counts[0] = entries.len() as u32;
        w.entries[0] = entries;
        self.watch = Some(w);
        self.rehook();
    }

    /// Starts a prepared watch (see [`Watch::reset_known`]).
    pub fn install_watch(&mut self, w: Watch) {
        self.watch = Some(w);
        self.rehook();
    }

    fn rehook(&mut self) {
        let single = self.watch.as_ref().and_then(|w| (w.ids.len() == 1).then(|| w.ids[0]));
        self.hook_all = self.track.is_some() || self.pop_log.is_some() || (self.watch.is_some() && single.is_none());
        self.watch_v = single.unwrap_or(NO_VERTEX);
        self.hooked = self.hook_all || self.watch.is_some();
    }

    /// Ends the watch, giving it back for reuse.
    pub fn take_watch(&mut self) -> Option<Watch> {
        let w = self.watch.take();
        self.rehook();
        w
    }

    /// Starts counting the entries of the given vertices (those already on the frontier included).
    pub fn set_watch(&mut self, ids: Vec<u32>) {
        let mut w = Watch::new(ids);
        for k in 0..self.len() {
            if let Ok(i) = w.ids.binary_search(&self.vertex(k)) {
                w.counts[i] += 1;
                w.entries[i].push(self.push_number(k));
            }
        }
        self.watch = Some(w);
        self.rehook();
    }

    pub fn watch(&self) -> Option<&Watch> {
        self.watch.as_ref()
    }

    /// Whether the entry at offset `k` has a live edge on either side (its own, or the previous
    /// entry's, which for the head is the tail's).
    pub fn has_live_incident_edge(&self, k: usize) -> bool {
        let prev = if k == 0 { self.len() - 1 } else { k - 1 };
        !self.is_dead(k) || !self.is_dead(prev)
    }

    /// Whether any watched vertex still has an entry with a live incident edge: only such an entry can
    /// take part in a later face (a REF never names an entry whose both edges are dead).
    pub fn watched_live(&self) -> bool {
        let Some(w) = &self.watch else { return false };
        w.entries.iter().flatten().any(|&p| self.has_live_incident_edge((p - self.pops) as usize))
    }

    /// The pop log: bit `p - base` is entry `p`'s flag when popped.
    pub fn take_pop_log(&mut self) -> Option<(u64, bitvec::vec::BitVec<u64>)> {
        self.pop_log.take().map(|l| (self.pop_log_base, l))
    }

    #[cold]
    fn track_push(&mut self, v: u32) {
        // Called after the push: the entry's push number is pushes - 1.
        let p = self.pushes - 1;
        self.max_len = self.max_len.max(self.len());
        if let Some(w) = &mut self.watch {
            if let Ok(i) = w.ids.binary_search(&v) {
                w.counts[i] += 1;
                w.pushes[i] += 1;
                w.entries[i].push(p);
                w.log.push((p, false));
            }
        }
        if let Some(t) = &mut self.track {
            if let Some(c) = t.count.get_mut(v as usize) {
                *c += 1;
                t.last_push[v as usize] = p;
            }
        }
    }

    #[cold]
    fn track_pop(&mut self, v: u32, dead: bool) {
        if let Some(l) = &mut self.pop_log {
            l.push(dead);
        }
        if let Some(w) = &mut self.watch {
            if let Ok(i) = w.ids.binary_search(&v) {
                w.counts[i] -= 1;
                let p = self.pops - 1;
                w.entries[i].retain(|&e| e != p);
                w.log.push((p, true));
            }
        }
        if let Some(t) = &mut self.track {
            if let Some(c) = t.count.get_mut(v as usize) {
                *c -= 1;
            }
        }
    }

    #[cold]
    fn grow(&mut self) {
        let mut nb = vec![0u32; self.buf.len() * 2];
        let nmask = nb.len() as u64 - 1;
        for p in self.pops..self.pushes {
            nb[(p & nmask) as usize] = self.buf[(p & self.mask) as usize];
        }
        self.buf = nb;
        self.mask = nmask;
        if let Some(w) = &mut self.written {
            w.whole = true;
        }
    }

    /// Empties the frontier (a new component starts). Counts the dropped entries as pops.
    pub fn clear(&mut self) {
        while !self.is_empty() {
            self.pop();
        }
    }

    /// Offset of the occurrence of tracked vertex `v` nearest the head or tail, as a signed distance
    /// (`k` from the head if `k <= len/2`, else `k - len`). None when `v` is not on the frontier.
    /// Only occurrences with a live incident edge are candidates: an editor stops following a vertex
    /// once none of its entries has one, so a REF must never name such an entry (OLD is used instead).
    pub fn nearest_offset(&self, v: u32) -> Option<i64> {
        let t = self.track.as_ref()?;
        match t.count[v as usize] {
            0 => None,
            1 => {
                let k = (t.last_push[v as usize] - self.pops) as usize;
                self.has_live_incident_edge(k).then(|| signed_offset(k, self.len()))
            }
            _ => (2..self.len())
                .filter(|&k| self.vertex(k) == v && self.has_live_incident_edge(k))
                .map(|k| signed_offset(k, self.len()))
                .min_by_key(|d| (d.unsigned_abs(), *d < 0)),
        }
    }

    // ---- the format's transitions ------------------------------------------------------------------

    /// One implicit step while the head's edge is dead: drop the head when the tail's edge is dead too
    /// (compaction), else rotate it to the tail. Returns false when the head is live (nothing done).
    #[inline(always)]
    pub fn skip_dead_head(&mut self) -> bool {
        if self.is_empty() || !self.is_dead(0) {
            return false;
        }
        if self.tail_dead() {
            self.pop();
        } else {
            let (v, _) = self.pop();
            self.push(v, true);
        }
        true
    }

    /// Runs implicit steps until the head is live or no live edge remains.
    #[inline(always)]
    pub fn settle(&mut self) {
        // A live edge means a non-empty frontier, so the head can be read without a length check.
        while self.live > 0 && self.is_dead(0) {
            if self.hooked && (self.hook_all || self.vertex(0) == self.watch_v) {
                self.skip_dead_head();
                continue;
            }
            // Dead entries leave and arrive dead, so the live count does not change.
            let head = self.buf[(self.pops & self.mask) as usize];
            if !self.tail_dead() {
                // Rotate: the same slot count, so no growth is needed (a full buffer writes the head's
                // own slot with its own value).
                self.buf[(self.pushes & self.mask) as usize] = head;
                self.pushes += 1;
            }
            self.pops += 1;
        }
    }

    /// NEW / OLD: triangle (a, b, w) with w pushed after a.
    #[inline(always)]
    pub fn extend(&mut self, w: u32) {
        let (a, _) = self.pop();
        self.push(a, false);
        self.push(w, false);
    }

    /// REF: w = F[k]; optional twin kills of (w -> F[k+1], new a -> w) and (F[k-1] -> w, new w -> b).
    #[inline(always)]
    pub fn reference(&mut self, k: usize, kill_right: bool, kill_left: bool) -> u32 {
        let w = self.vertex(k);
        if kill_right {
            self.set_dead(k);
        }
        if kill_left {
            self.set_dead(k - 1);
        }
        let (a, _) = self.pop();
        self.push(a, kill_right);
        self.push(w, kill_left);
        w
    }

    /// CLOSE_RIGHT: triangle (a, b, F[2]); the new edge a -> F[2].
    #[inline(always)]
    pub fn close_right(&mut self) {
        let (a, _) = self.pop();
        self.pop();
        self.push(a, false);
    }

    /// CLOSE_LEFT: triangle (a, b, tail); the tail's edge becomes tail -> b.
    #[inline(always)]
    pub fn close_left(&mut self) {
        self.pop();
        let t = self.len() - 1;
        self.set_live(t);
    }

    /// CLOSE_BOTH: triangle (a, b, c) fills a three-entry frontier.
    pub fn close_both(&mut self) {
        self.clear();
    }

    /// NULL: the current edge has no unvisited triangle.
    #[inline(always)]
    pub fn null(&mut self) {
        let (a, _) = self.pop();
        self.push(a, true);
    }

    /// START: the seed triangle (v0, v1, v2) gives the frontier [v0, v2, v1].
    pub fn seed(&mut self, v: [u32; 3]) {
        self.clear();
        self.push(v[0], false);
        self.push(v[2], false);
        self.push(v[1], false);
    }
}

/// Signed REF distance of offset `k` on a frontier of `len`.
#[inline]
pub fn signed_offset(k: usize, len: usize) -> i64 {
    if k <= len / 2 {
        k as i64
    } else {
        k as i64 - len as i64
    }
}

/// Inverse of [`signed_offset`]; None when out of range for a REF (offsets 0 and 1 are the current edge).
#[inline]
pub fn offset_from_signed(d: i64, len: usize) -> Option<usize> {
    let k = if d >= 0 { d } else { d + len as i64 };
    if k >= 2 && (k as usize) < len && signed_offset(k as usize, len) == d {
        Some(k as usize)
    } else {
        None
    }
}
