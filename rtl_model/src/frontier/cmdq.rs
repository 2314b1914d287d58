//! CMDQ: decoded commands waiting for the execute stage. See docs/rtl.md section 3.

use crate::ports::CmdqIn;
use crate::types::Cmd;

/// Decoded commands waiting for the execute stage (a small FIFO; `ready` = not full, registered).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CmdQueue {
    q: [Cmd; 8],
    head: u8,
    len: u8,
}

/// The queue's next state: the command pushed and whether the head is popped.
pub struct CmdQueueNext {
    push: Option<Cmd>,
    pop: bool,
}

impl CmdQueue {
    /// Commands queued (`cmdq.count`).
    #[inline]
    pub fn len(&self) -> u32 {
        self.len as u32
    }
    /// No command queued.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Entry `i` from the head (0: the command X attempts this cycle).
    #[inline]
    pub fn get(&self, i: u32) -> Option<&Cmd> {
        if i < self.len as u32 {
            Some(&self.q[((self.head as u32 + i) & 7) as usize])
        } else {
            None
        }
    }
    /// Phase B: the decoder's push and the execute stage's pop.
    #[inline]
    pub fn next(&self, i: &CmdqIn) -> CmdQueueNext {
        CmdQueueNext { push: i.push.copied(), pop: i.pop }
    }
    /// The clock edge.
    #[inline]
    pub fn commit(&mut self, n: CmdQueueNext) {
        self.commit_push(&CmdqIn { push: n.push.as_ref(), pop: n.pop });
    }
    /// The clock edge straight from the inputs ([`CmdQueue::next`] and [`CmdQueue::commit`] in one).
    #[inline]
    pub fn commit_push(&mut self, i: &CmdqIn) {
        if i.pop && self.len > 0 {
            self.head = (self.head + 1) & 7;
            self.len -= 1;
        }
        if let Some(c) = i.push {
            if self.len < 8 {
                self.q[((self.head + self.len) & 7) as usize] = *c;
                self.len += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_queue_fifo_order() {
        let mut q = CmdQueue::default();
        for i in 0..8u64 {
            q.commit(CmdQueueNext { push: Some(Cmd { index: i, ..Default::default() }), pop: false });
        }
        assert_eq!(q.len(), 8);
        q.commit(CmdQueueNext { push: Some(Cmd { index: 99, ..Default::default() }), pop: true });
        assert_eq!(q.get(0).unwrap().index, 1);
        assert_eq!(q.get(7).unwrap().index, 99);
        assert!(q.get(8).is_none());
    }
}
