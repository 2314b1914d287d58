//! The vertex instance table and the location entries of the appended region (paper §4: add-face).
//!
//! Add-face appends a one-face component, `START(OLD a, OLD b, OLD c)` and three NULLs, before END.
//! Every such component has the same length in bits and the same frontier effect, so the decoder's
//! state before the START of the i-th one follows from the state before the first by arithmetic: the
//! appended region has a location entry per component, computed rather than stored, and a lookup in
//! it resumes right at the component it needs (no decoding of the components before it).
//!
//! The instance table keeps the explicit instances found by the indexing pass in a sorted vector and
//! those added since in per-vertex lists behind a hash table, so an add-face updates it in O(1).

use super::MapEntry;
use crate::decode::ResumePoint;
use std::collections::HashMap;

/// Vertex instance table: (stream vertex id, command index) of every explicit instance beyond the
/// first (OLD commands and OLD corners of START).
#[derive(Clone, Debug, Default)]
pub(super) struct InstanceTable {
    /// Found by the indexing pass, sorted.
    indexed: Vec<(u32, u64)>,
    /// The corners of components appended since (their commands come after every indexed one), as
    /// one list per vertex threaded through `chain`: the vertex's newest instance.
    heads: HashMap<u32, u32>,
    /// (command, index of the same vertex's previous instance or NONE), in the order appended.
    chain: Vec<(u64, u32)>,
}

const NONE: u32 = u32::MAX;

impl InstanceTable {
    /// A table of the instances found by the indexing pass (sorted here).
    pub(super) fn indexed(mut found: Vec<(u32, u64)>) -> Self {
        found.sort_unstable();
        InstanceTable { indexed: found, heads: HashMap::new(), chain: Vec::new() }
    }

    /// Records an instance of `v` in an appended component starting at command `c`.
    /// (Commands grow from one append to the next, so each vertex's list is in stream order, newest
    /// first.)
    pub(super) fn insert_appended(&mut self, v: u32, c: u64) {
        let i =
            u32::try_from(self.chain.len()).ok().filter(|&i| i != NONE).expect("fewer than 2^32 - 1 appended corners");
        let prev = self.heads.insert(v, i).unwrap_or(NONE);
        self.chain.push((c, prev));
    }

    /// Command indices of the explicit instances of stream vertex `s`: those found by the indexing
    /// pass in stream order, then the appended ones, newest first.
    pub(super) fn of(&self, s: u32) -> impl Iterator<Item = u64> + '_ {
        let lo = self.indexed.partition_point(|&(v, _)| v < s);
        let indexed = self.indexed[lo..].iter().take_while(move |&&(v, _)| v == s).map(|&(_, c)| c);
        let mut next = self.heads.get(&s).copied().unwrap_or(NONE);
        let appended = std::iter::from_fn(move || {
            let (c, prev) = *self.chain.get(next as usize)?;
            next = prev;
            Some(c)
        });
        indexed.chain(appended)
    }

    /// Bytes held: 16 per instance, and about 10 per vertex with appended ones for the hash table.
    pub(super) fn bytes(&self) -> usize {
        let e = std::mem::size_of::<(u32, u64)>();
        self.indexed.len() * e + self.chain.len() * e + self.heads.capacity() * 9
    }
}

/// The appended region: the components add-face appended since the indexing pass, all of the form
/// START(OLD, OLD, OLD), NULL, NULL, NULL.
///
/// Frontier effect of one: its START drops the entries left on the frontier (all dead: a component
/// ends when no live edge remains) and pushes its three corners live; each NULL pops the live head and
/// pushes it back dead. So before the first START the frontier holds whatever the indexed stream left
/// (`first`), and before every later one exactly three dead entries; six entries are pushed per
/// component, the first three leave live, the last three dead.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct AppendedRegion {
    /// The decoder's state before the first appended START (the indexed stream's END).
    first: ResumePoint,
    /// The tail entry's dead flag at `first`.
    first_tail_dead: bool,
    /// Components appended.
    count: u64,
    /// Bits of one component (START with three OLD corners, three NULLs), set by the first append.
    width: u64,
}

/// Commands of one appended component.
const COMMANDS: u64 = 4;
/// Frontier entries one appended component pushes.
const PUSHES: u64 = 6;

impl AppendedRegion {
    /// An empty region after the indexed stream, whose END the decoder reaches in state `end`.
    pub(super) fn new(end: ResumePoint, tail_dead: bool) -> Self {
        AppendedRegion { first: end, first_tail_dead: tail_dead, count: 0, width: 0 }
    }

    pub(super) fn count(&self) -> u64 {
        self.count
    }

    /// Location entry `i`: the decoder's state before the START of appended component `i` (`i ==
    /// count`: before END).
    pub(super) fn entry(&self, i: u64) -> MapEntry {
        let f = self.first;
        let (pops, frontier_len, tail_dead) = if i == 0 {
            (f.pops, f.frontier_len, self.first_tail_dead)
        } else {
            (f.pops + f.frontier_len as u64 + 3 + PUSHES * (i - 1), 3, true)
        };
        let command = f.command + COMMANDS * i;
        MapEntry {
            point: ResumePoint {
                bit: f.bit + self.width * i,
                command,
                frontier_len,
                pops,
                next_vertex: f.next_vertex,
                in_component: false,
            },
            component_start: command,
            tail_dead,
        }
    }

    /// Bit offset of the START of the appended component whose START is command `c`; None when `c`
    /// starts no appended component.
    pub(super) fn start_bit(&self, c: u64) -> Option<u64> {
        let d = c.checked_sub(self.first.command)?;
        (d % COMMANDS == 0 && d / COMMANDS < self.count).then(|| self.first.bit + self.width * (d / COMMANDS))
    }

    /// Frontier pushes before the next appended START (= entries that have left the frontier once
    /// that START has run).
    pub(super) fn pushes_at_end(&self) -> u64 {
        let e = self.entry(self.count).point;
        e.pops + e.frontier_len as u64
    }

    /// Whether a component of `width` bits may follow: every one has the same width (which the
    /// fixed-width encoding of START(OLD, OLD, OLD) and NULL guarantees).
    pub(super) fn fits(&self, width: u64) -> bool {
        self.count == 0 || self.width == width
    }

    /// Records one more component of `width` bits (see [`Self::fits`]).
    pub(super) fn push(&mut self, width: u64) {
        debug_assert!(self.fits(width));
        self.width = width;
        self.count += 1;
    }

    /// The last component `i` whose entry satisfies `pred` (monotone: true up to some component, then
    /// false), None when the first does not.
    pub(super) fn last_where(&self, pred: impl Fn(&MapEntry) -> bool) -> Option<u64> {
        if self.count == 0 || !pred(&self.entry(0)) {
            return None;
        }
        // Invariant: pred(entry(lo)), and every entry from hi on fails (or does not exist).
        let (mut lo, mut hi) = (0, self.count);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if pred(&self.entry(mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(lo)
    }
}
