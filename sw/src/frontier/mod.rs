//! The frontier: one circular buffer changed only by pops at the head and pushes at the tail, every other
//! access a read (or a dead-flag write) at an offset from the head. Entries are vertex ids; the top bit
//! of an entry is its dead-edge flag (the edge from the entry to the next one has no unvisited triangle).
//!
//! The transitions here are the format's semantics; the encoder and the golden decoder both run them.

/// An entry whose vertex is unknown (the paper's dummy frontier, -1).
pub const UNKNOWN: u32 = 0x7fff_ffff;
pub(crate) const DEAD: u32 = 0x8000_0000;
/// No entry holds this value as its vertex (vertices are entries without the dead flag).
const NO_VERTEX: u32 = u32::MAX;

mod dummy;
mod watch;

mod occurrences;

pub use dummy::DummyBuffer;
use dummy::Written;
pub use occurrences::Occurrences;
pub use watch::Watch;

/// Entries live at `buf[push_number & mask]`: the head is push number `pops`, the tail `pushes - 1`, so an
/// entry's position is `push_number - pops`, exactly as in hardware with free-running pointers.
///
/// `repr(C)` with the three counters that every transition updates (`pushes`, `pops`, `live`) apart
/// from each other: laid out side by side, LLVM merges two increments into one 16-byte read-modify-write,
/// whose read waits for the 8-byte store of the transition before (a failed store forward, 12% of the
/// encoder's traversal on dragon_vrip).
#[derive(Clone, Debug)]
#[repr(C)]
pub struct Frontier {
    pub(crate) buf: Vec<u32>,
    pub(crate) pushes: u64,
    pub(crate) mask: u64,
    pub(crate) pops: u64,
    max_len: usize,
    pub(crate) live: usize,
    track: Option<Occurrences>,
    /// When set, the dead flag of every popped entry, indexed by push number from `pop_log_base`.
    pop_log: Option<bitvec::vec::BitVec<u64>>,
    pop_log_base: u64,
    watch: Option<Watch>,
    /// Any of the hooks above is set: the hot path tests one flag.
    pub(crate) hooked: bool,
    /// Every push and pop goes through the hooks (tracking, pop log, a watch of several vertices);
    /// otherwise only those of `watch_v`, the one watched vertex (the editor's windows).
    hook_all: bool,
    watch_v: u32,
    /// For a dummy frontier: which slots differ from the placeholder.
    written: Option<Written>,
}

impl Default for Frontier {
    fn default() -> Self {
        Self::new()
    }
}

impl Frontier {
    /// An empty frontier.
    pub fn new() -> Self {
        Self::from_buffer(vec![0; 64], 0, 0)
    }

    /// A frontier on `buf` (a power-of-two length) with no hook, whose head is push number `pops` and
    /// which holds `len` entries (the caller writes them and sets the live count).
    fn from_buffer(buf: Vec<u32>, pops: u64, len: usize) -> Self {
        Frontier {
            mask: buf.len() as u64 - 1,
            buf,
            live: 0,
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
            written: None,
        }
    }

    /// A frontier that also tracks where each of `vertices` vertices stands (for the encoder).
    pub fn with_tracking(vertices: usize) -> Self {
        let mut f = Self::new();
        f.track = Some(Occurrences::new(vertices));
        f.rehook();
        f
    }

    /// Push number of the entry at offset `k`.
    pub fn push_number(&self, k: usize) -> u64 {
        self.pops + k as u64
    }

    #[inline(always)]
    /// Entries on the frontier.
    pub fn len(&self) -> usize {
        (self.pushes - self.pops) as usize
    }
    #[inline(always)]
    /// Whether the frontier has no entry.
    pub fn is_empty(&self) -> bool {
        self.pushes == self.pops
    }
    /// Entries whose edge is live.
    #[inline(always)]
    pub fn live(&self) -> usize {
        self.live
    }
    /// Pushes so far (the tail's push number + 1).
    pub fn pushes(&self) -> u64 {
        self.pushes
    }
    /// Pops so far (the head's push number).
    pub fn pops(&self) -> u64 {
        self.pops
    }
    /// Largest length reached, tracked only while a hook (encoder tracking, pop log, watch) is set; the
    /// golden decoder keeps its own maximum.
    pub fn max_len(&self) -> usize {
        self.max_len
    }
    /// Whether a dummy frontier's slot bookkeeping is on (the golden decoder's fast loop then steps).
    #[inline]
    pub(crate) fn tracks_written(&self) -> bool {
        self.written.is_some()
    }
    /// The encoder's occurrence table, when tracking (see [`Self::with_tracking`]).
    pub fn occurrences(&self) -> Option<&Occurrences> {
        self.track.as_ref()
    }

    /// Hints the processor to load `v`'s occurrence record, when tracking.
    #[inline(always)]
    pub fn prefetch_occurrences(&self, v: u32) {
        if let Some(t) = &self.track {
            t.prefetch(v);
        }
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
    /// Whether the entry at offset `k` has its dead flag.
    pub fn is_dead(&self, k: usize) -> bool {
        self.raw(k) & DEAD != 0
    }
    #[inline(always)]
    /// Whether the tail has its dead flag.
    pub fn tail_dead(&self) -> bool {
        self.is_dead(self.len() - 1)
    }

    #[inline(always)]
    /// Sets the dead flag of the entry at offset `k`.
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
    /// Pushes `v` at the tail with the dead flag `dead`.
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

    /// The watch, when one is set.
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
            t.pushed(v, p);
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
            t.popped(v);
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

    /// [`Self::extend`] for a vertex `w` that has never stood on the frontier (the encoder's NEW). With
    /// the occurrence table as the only hook, the head's pop and push are one update of its record
    /// (the count stays), and `w`'s record is written without being read: it is a cache miss on a
    /// large mesh that nothing needs to wait for.
    #[inline(always)]
    pub fn extend_new(&mut self, w: u32) {
        if self.watch.is_some() || self.pop_log.is_some() || self.track.is_none() || self.written.is_some() {
            return self.extend(w);
        }
        if self.len() >= self.buf.len() {
            self.grow();
        }
        let e = self.buf[(self.pops & self.mask) as usize];
        self.pops += 1;
        let a = e & !DEAD;
        // pop a, push a (live), push w (live): one more live edge if a's was dead
        self.live += 1 + (e & DEAD != 0) as usize;
        let pa = self.pushes;
        self.buf[(pa & self.mask) as usize] = a;
        self.buf[((pa + 1) & self.mask) as usize] = w;
        self.pushes = pa + 2;
        self.max_len = self.max_len.max(self.len());
        if let Some(t) = &mut self.track {
            t.repushed(a, pa);
            t.pushed_first(w, pa + 1);
        }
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
