//! Watching a few vertices on the frontier: an editor decoding until a vertex has left it, and following
//! the entries of that vertex by push number.

/// Counts how many times each of a few watched vertices stands on the frontier (an editor waiting for a
/// vertex to leave it).
#[derive(Clone, Debug, Default)]
pub struct Watch {
    /// Sorted vertex ids.
    pub ids: Vec<u32>,
    /// Entries of each watched vertex on the frontier.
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
    /// Watches the vertices `ids` (counting from zero).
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
    /// Entries of watched vertex `v` on the frontier (None when not watched).
    pub fn count(&self, v: u32) -> Option<u32> {
        self.ids.binary_search(&v).ok().map(|i| self.counts[i])
    }
}
