//! The encoder's occurrence table: where each vertex stands on the frontier, so that a REF can name its
//! nearest entry. The frontier updates the table on every push and pop once
//! [`Frontier::with_tracking`] installed it; nothing but the encoder uses it.

use crate::frontier::{signed_offset, Frontier};

/// Per-vertex occurrence tracking (encoder only): how many times a vertex stands on the frontier and the
/// push number of its newest occurrence.
#[derive(Clone, Debug, Default)]
pub struct Occurrences {
    /// Entries of each vertex on the frontier.
    pub count: Vec<u32>,
    /// Push number of each vertex's newest entry (meaningful while its count is above 0).
    pub last_push: Vec<u64>,
}

impl Occurrences {
    /// A table for `vertices` vertices, none on the frontier.
    pub fn new(vertices: usize) -> Self {
        Occurrences { count: vec![0; vertices], last_push: vec![0; vertices] }
    }

    /// Vertex `v` was pushed as the entry with push number `p`.
    #[inline]
    pub(crate) fn pushed(&mut self, v: u32, p: u64) {
        if let Some(c) = self.count.get_mut(v as usize) {
            *c += 1;
            self.last_push[v as usize] = p;
        }
    }

    /// An entry of vertex `v` was popped.
    #[inline]
    pub(crate) fn popped(&mut self, v: u32) {
        if let Some(c) = self.count.get_mut(v as usize) {
            *c -= 1;
        }
    }
}

/// Offset of the occurrence of tracked vertex `v` nearest the head or tail of `f`, as a signed distance
/// (`k` from the head if `k <= len/2`, else `k - len`). None when `v` is not on the frontier (or `f` tracks
/// no occurrences). Only occurrences with a live incident edge are candidates: an editor stops following
/// a vertex once none of its entries has one, so a REF must never name such an entry (OLD is used instead).
pub fn nearest_offset(f: &Frontier, v: u32) -> Option<i64> {
    let t = f.occurrences()?;
    match t.count[v as usize] {
        0 => None,
        1 => {
            let k = (t.last_push[v as usize] - f.pops()) as usize;
            f.has_live_incident_edge(k).then(|| signed_offset(k, f.len()))
        }
        _ => (2..f.len())
            .filter(|&k| f.vertex(k) == v && f.has_live_incident_edge(k))
            .map(|k| signed_offset(k, f.len()))
            .min_by_key(|d| (d.unsigned_abs(), *d < 0)),
    }
}
