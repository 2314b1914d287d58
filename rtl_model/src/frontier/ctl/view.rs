//! What the execute stage sees of the frontier (the [`View`] mux over head window, landing reads, tail
//! buffer and REF read registers) and what one cycle does to it (the [`Effect`]). See docs/rtl.md
//! section 3, "FC".

use super::regs::{FcRegs, RMASK};
use crate::ports::RamQ;

/// The entries the execute stage sees: window, landing reads, tail buffer, REF read registers.
pub(super) struct View<'a> {
    pub(super) r: &'a FcRegs,
    pub(super) q: &'a [RamQ; 2],
}

impl View<'_> {
    /// End of the contiguous visible run from the head.
    #[inline]
    pub(super) fn view_end(&self) -> u64 {
        if self.r.rf == self.r.wp {
            self.r.t
        } else {
            self.r.rf
        }
    }
    /// The entry at position `p`, if it is visible this cycle.
    #[inline(always)]
    pub(super) fn at(&self, p: u64) -> Option<u32> {
        let r = self.r;
        // The window first (one compare: below h wraps around to a large offset).
        let i = p.wrapping_sub(r.h);
        if i < r.wv as u64 {
            return Some(r.win[((r.wh + i as u32) & RMASK) as usize]);
        }
        if p < r.h || p >= r.t {
            return None;
        }
        if p >= r.wp {
            return Some(r.tb[((r.th + (p - r.wp) as u32) & RMASK) as usize]);
        }
        let q = &self.q[(p & 1) as usize];
        if q.valid && q.pos == p {
            return Some(q.data);
        }
        None
    }
    /// Position p lies in the RAM-only range (not window, landing or tail buffer).
    #[inline]
    pub(super) fn in_ram(&self, p: u64) -> bool {
        p >= self.r.rf && p < self.r.wp
    }
    /// The tail F[n-1]: always in registers (tail buffer, or the window when the buffer is empty).
    #[inline]
    pub(super) fn tail(&self) -> u32 {
        let r = self.r;
        if r.tl > 0 {
            r.tb[((r.th + r.tl - 1) & RMASK) as usize]
        } else {
            r.win[((r.wh + r.wv.wrapping_sub(1)) & RMASK) as usize]
        }
    }
}

/// What one cycle does to the frontier.
#[derive(Clone, Copy, Default)]
pub(super) struct Effect {
    /// START: the frontier is emptied before the pushes.
    pub(super) clear: bool,
    /// Entries popped from the head.
    pub(super) pops: u64,
    /// Flag writes `(position, new entry)`, `nm` of them.
    pub(super) mods: [(u64, u32); 3],
    pub(super) nm: usize,
    /// Entries pushed at the tail, `np` of them.
    pub(super) push: [u32; 4],
    pub(super) np: usize,
    /// Implicit steps: rotations.
    pub(super) rot: u8,
    /// Implicit steps: compactions.
    pub(super) comp: u8,
}

impl Effect {
    /// A flag write to the entry at `pos`.
    pub(super) fn modify(&mut self, pos: u64, e: u32) {
        self.mods[self.nm] = (pos, e);
        self.nm += 1;
    }
    /// A push at the tail.
    pub(super) fn push(&mut self, e: u32) {
        self.push[self.np] = e;
        self.np += 1;
    }
    /// The entry at `pos` with this cycle's flag writes applied, if visible.
    pub(super) fn entry(&self, v: &View, pos: u64) -> Option<u32> {
        for &(p, e) in &self.mods[..self.nm] {
            if p == pos {
                return Some(e);
            }
        }
        v.at(pos)
    }
}
