//! The encoder's REF search: the frontier entry of a vertex nearest the head or the tail, from the
//! frontier's occurrence table.

use crate::frontier::{signed_offset, Frontier};

/// Offset of the occurrence of tracked vertex `v` nearest the head or tail of `f`, as a signed distance
/// (`k` from the head if `k <= len/2`, else `k - len`). None when `v` is not on the frontier (or `f` tracks
/// no occurrences). Only occurrences with a live incident edge are candidates: an editor stops following
/// a vertex once none of its entries has one, so a REF must never name such an entry (OLD is used instead).
/// Ties cannot happen (one signed distance is one offset); the smallest |d| wins, the positive on equal |d|.
pub fn nearest_offset(f: &Frontier, v: u32) -> Option<i64> {
    let t = f.occurrences()?;
    match t.count(v) {
        0 => None,
        1 => {
            let k = (t.last_push(v) - f.pops()) as usize;
            f.has_live_incident_edge(k).then(|| signed_offset(k, f.len()))
        }
        _ => t
            .entries(v)?
            .iter()
            .map(|&p| (p - f.pops()) as usize)
            .filter(|&k| k >= 2 && f.has_live_incident_edge(k))
            .map(|k| signed_offset(k, f.len()))
            .min_by_key(|d| (d.unsigned_abs(), *d < 0)),
    }
}
