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
    /// Entries of each vertex on the frontier.
    pub count: Vec<u32>,
    /// Push number of each vertex's newest entry (meaningful while its count is above 0).
    pub last_push: Vec<u64>,
    /// Per vertex, its list in `lists` while its count is 2 or more, else `NONE`.
    slot: Vec<u32>,
    /// The lists: push numbers of a vertex's entries, oldest first.
    lists: Vec<VecDeque<u64>>,
    /// Lists not in use (kept for their allocation).
    free: Vec<u32>,
}

impl Occurrences {
    /// A table for `vertices` vertices, none on the frontier.
    pub fn new(vertices: usize) -> Self {
        Occurrences {
            count: vec![0; vertices],
            last_push: vec![0; vertices],
            slot: vec![NONE; vertices],
            lists: Vec::new(),
            free: Vec::new(),
        }
    }

    /// The push numbers of every entry of `v`, oldest first, when it stands on the frontier two or more
    /// times (`None` otherwise: then `last_push` is its one entry, if `count` is 1).
    pub fn entries(&self, v: u32) -> Option<&VecDeque<u64>> {
        match self.slot.get(v as usize) {
            Some(&s) if s != NONE => Some(&self.lists[s as usize]),
            _ => None,
        }
    }

    /// Vertex `v` was pushed as the entry with push number `p`.
    #[inline]
    pub(crate) fn pushed(&mut self, v: u32, p: u64) {
        let i = v as usize;
        let Some(c) = self.count.get_mut(i) else { return };
        *c += 1;
        match *c {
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
                l.push_back(self.last_push[i]);
                l.push_back(p);
                self.slot[i] = s;
            }
            _ => self.lists[self.slot[i] as usize].push_back(p),
        }
        self.last_push[i] = p;
    }

    /// An entry of vertex `v` was popped (its oldest: the frontier pops in push order).
    #[inline]
    pub(crate) fn popped(&mut self, v: u32) {
        let i = v as usize;
        let Some(c) = self.count.get_mut(i) else { return };
        *c -= 1;
        if *c >= 1 {
            let s = self.slot[i];
            let l = &mut self.lists[s as usize];
            l.pop_front();
            if *c == 1 {
                // one entry left: the newest, already in last_push
                self.slot[i] = NONE;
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
                assert_eq!(t.count[v as usize] as usize, on.len());
                if let Some(&last) = on.last() {
                    assert_eq!(t.last_push[v as usize], last);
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
