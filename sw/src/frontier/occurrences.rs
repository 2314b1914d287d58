//! The occurrence table: where each vertex stands on the frontier, so that the encoder's REF can name its
//! nearest entry (`encode/nearest.rs`). The frontier updates the table on every push and pop once
//! [`super::Frontier::with_tracking`] installed it; nothing but the encoder installs it.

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
