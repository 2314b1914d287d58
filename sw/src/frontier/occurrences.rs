//! The occurrence table: where each vertex stands on the frontier, so that the encoder's REF can name its
//! nearest entry (`encode/nearest.rs`). The frontier updates the table on every push and pop once
//! [`super::Frontier::with_tracking`] installed it; nothing but the encoder installs it.
//!
//! A vertex on the frontier once is two numbers (its count and the push number of its entry). A vertex
//! on it several times also has the push numbers of all its entries, oldest first, in a small list:
//! the frontier pops in push order, so a pop always removes the vertex's oldest entry and a push adds its
//! newest. The REF search then looks at those few entries instead of scanning the whole frontier (which
//! made the encoder's cost per triangle grow with the frontier, so with the mesh).

use std::collections::VecDeque;

/// No list: the vertex stands on the frontier at most once.
const NONE: u32 = u32::MAX;

/// Per-vertex occurrence tracking (encoder only): how many times a vertex stands on the frontier, the
/// push number of its newest occurrence, and for a vertex there more than once, every occurrence.
#[derive(Clone, Debug, Default)]
pub struct Occurrences {
    /// Per vertex, one record: a push or pop touches one cache line of it (three parallel arrays were
    /// three cache misses per frontier update on large meshes).
    vertex: Vec<Record>,
    /// The lists: push numbers of a vertex's entries, oldest first.
    lists: Vec<VecDeque<u64>>,
    /// Lists not in use (kept for their allocation).
    free: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
struct Record {
    /// Push number of the vertex's newest entry (meaningful while `count` is above 0).
    last_push: u64,
    /// Entries of the vertex on the frontier.
    count: u32,
    /// Its list in `lists` while `count` is 2 or more, else `NONE`.
    slot: u32,
}

impl Occurrences {
    /// A table for `vertices` vertices, none on the frontier.
    pub fn new(vertices: usize) -> Self {
        Occurrences {
            vertex: crate::hugepage::filled(vertices, Record { last_push: 0, count: 0, slot: NONE }),
            lists: Vec::new(),
            free: Vec::new(),
        }
    }

    /// Entries of `v` on the frontier (0 for a vertex outside the table).
    #[inline]
    pub fn count(&self, v: u32) -> u32 {
        self.vertex.get(v as usize).map_or(0, |r| r.count)
    }

    /// Push number of the newest entry of `v` (meaningful while its count is above 0).
    #[inline]
    pub fn last_push(&self, v: u32) -> u64 {
        self.vertex.get(v as usize).map_or(0, |r| r.last_push)
    }

    /// Hints the processor to load the record of `v`, which the encoder will read soon.
    #[inline(always)]
    pub fn prefetch(&self, v: u32) {
        if let Some(r) = self.vertex.get(v as usize) {
            crate::prefetch::read(r);
        }
    }

    /// The push numbers of every entry of `v`, oldest first, when it stands on the frontier two or more
    /// times (`None` otherwise: then `last_push` is its one entry, if `count` is 1).
    pub fn entries(&self, v: u32) -> Option<&VecDeque<u64>> {
        match self.vertex.get(v as usize) {
            Some(r) if r.slot != NONE => Some(&self.lists[r.slot as usize]),
            _ => None,
        }
    }

    /// Vertex `v` was pushed as the entry with push number `p`.
    #[inline]
    pub(crate) fn pushed(&mut self, v: u32, p: u64) {
        let Some(r) = self.vertex.get_mut(v as usize) else { return };
        r.count += 1;
        match r.count {
            1 => {}
            2 => {
                let s = match self.free.pop() {
                    Some(s) => s,
                    None => {
                        self.lists.push(VecDeque::new());
                        (self.lists.len() - 1) as u32
                    }
                };
                let l = &mut self.lists[s as usize];
                l.clear();
                l.push_back(r.last_push);
                l.push_back(p);
                r.slot = s;
            }
            _ => self.lists[r.slot as usize].push_back(p),
        }
        r.last_push = p;
    }

    /// Vertex `v`, on the frontier nowhere, was pushed as the entry with push number `p`: its record is
    /// written, not read.
    #[inline]
    pub(crate) fn pushed_first(&mut self, v: u32, p: u64) {
        if let Some(r) = self.vertex.get_mut(v as usize) {
            debug_assert_eq!(r.count, 0, "a first push of a vertex on the frontier");
            *r = Record { last_push: p, count: 1, slot: NONE };
        }
    }

    /// Vertex `v`'s oldest entry was popped and `v` pushed again as entry `p`: [`Self::popped`] then
    /// [`Self::pushed`], as one update (its count does not change; its list, if any, rotates).
    #[inline]
    pub(crate) fn repushed(&mut self, v: u32, p: u64) {
        let Some(r) = self.vertex.get_mut(v as usize) else { return };
        debug_assert!(r.count >= 1, "a pop of a vertex not on the frontier");
        if r.count >= 2 {
            let l = &mut self.lists[r.slot as usize];
            l.pop_front();
            l.push_back(p);
        }
        r.last_push = p;
    }

    /// An entry of vertex `v` was popped (its oldest: the frontier pops in push order).
    #[inline]
    pub(crate) fn popped(&mut self, v: u32) {
        let Some(r) = self.vertex.get_mut(v as usize) else { return };
        r.count -= 1;
        if r.count >= 1 {
            let s = r.slot;
            self.lists[s as usize].pop_front();
            if r.count == 1 {
                // one entry left: the newest, already in last_push
                r.slot = NONE;
                self.free.push(s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::VecDeque;

    /// Against a plain FIFO of (vertex, push number): random pushes and pops in push order.
    #[test]
    fn lists_match_a_scan_of_the_fifo() {
        let mut rng = crate::generate::SplitMix64(3);
        let nv = 12u32;
        let mut t = Occurrences::new(nv as usize);
        let mut fifo: VecDeque<(u32, u64)> = VecDeque::new();
        let mut next = 0u64;
        for _ in 0..20_000 {
            if fifo.is_empty() || rng.below(100) < 55 {
                let v = rng.below(nv as u64) as u32;
                t.pushed(v, next);
                fifo.push_back((v, next));
                next += 1;
            } else {
                let (v, _) = fifo.pop_front().unwrap();
                t.popped(v);
            }
            for v in 0..nv {
                let on: Vec<u64> = fifo.iter().filter(|e| e.0 == v).map(|e| e.1).collect();
                assert_eq!(t.count(v) as usize, on.len());
                if let Some(&last) = on.last() {
                    assert_eq!(t.last_push(v), last);
                }
                match t.entries(v) {
                    Some(l) => assert_eq!(l.iter().copied().collect::<Vec<_>>(), on),
                    None => assert!(on.len() <= 1),
                }
            }
        }
        // Lists are reused, not leaked.
        assert!(t.lists.len() <= nv as usize);
    }
}
