//! The execute stage's command execution: one function per command kind, each making its structural
//! checks first (they need no entry data, so a bad command faults at once), then waiting for the
//! entries it needs, then for room (tail buffer, assembly register), and returning its [`Effect`]
//! on the frontier. Nothing here changes state: it is phase A, computed from the registers only.
//! Also the implicit-step unit ([`skip`]). See docs/rtl.md section 3, "FC".

use super::view::{Effect, View};
use crate::ports::{Hdr, DEAD, ID};
use crate::types::{cmdflag, Cmd, ErrorCode, Op, Stall, Triangle};

/// What a retired command does to the controller's counters, besides its [`Effect`].
pub(super) struct ExecOut {
    /// The live-edge count after the command.
    pub(super) live: u64,
    /// next_vertex after the command.
    pub(super) nv: u32,
    /// The face sent to the assembly register.
    pub(super) tri: Option<Triangle>,
    /// A START: a component begins.
    pub(super) start: bool,
    /// END retired.
    pub(super) ended: bool,
    /// Dead flag of the tail after the command.
    pub(super) tail_dead: bool,
    /// A REF whose target (or killed neighbour) came from the RAM.
    pub(super) ref_ram: bool,
}

/// Why a command does not retire this cycle.
pub(super) enum Halt {
    Stall(Stall),
    Fault(ErrorCode, u64),
}

/// A stall for an entry that is not in registers yet (or for room in the tail buffer).
const HAZARD: Halt = Halt::Stall(Stall::FrontierHazard);

/// k for a REF's signed distance d on a frontier of n entries, if canonical and in range.
pub fn ref_k(d: i64, n: u64) -> Option<u64> {
    let n = n as i64;
    let k = if d > 0 {
        if d > n / 2 {
            return None;
        }
        d
    } else {
        let k = n + d;
        if k <= n / 2 {
            return None;
        }
        k
    };
    if k < 2 || k > n - 1 {
        None
    } else {
        Some(k as u64)
    }
}

/// An id an OLD (or an OLD corner of START) may name: introduced already (below `nv`) or isolated.
#[inline]
fn introduced(h: &Hdr, id: u32, nv: u32) -> bool {
    id < nv || (id >= h.traversed && id < h.vertex_count)
}

/// One command against the current registers and what the stage sees of them.
pub(super) struct Exec<'a> {
    pub(super) v: &'a View<'a>,
    pub(super) c: &'a Cmd,
    pub(super) h: &'a Hdr,
    /// The assembly register can take a face this cycle.
    pub(super) asm_ready: bool,
    /// Free entries in the tail buffer.
    pub(super) tb_free: u32,
}

impl Exec<'_> {
    /// Executes the command (no state changes: the effect is returned in `ex`). A small dispatcher:
    /// START, END and fault tokens need no live edge; every other command works on the current edge.
    #[inline(always)]
    pub(super) fn run(&self, ex: &mut Effect, ref_wait: &mut bool) -> Result<ExecOut, Halt> {
        let c = self.c;
        match c.op {
            Op::Fault => Err(Halt::Fault(c.fault, c.d as u64)),
            Op::End => self.end(),
            Op::Start => self.start(ex),
            _ if self.v.r.live == 0 => Err(Halt::Fault(ErrorCode::Sequence, c.op as u64)),
            Op::New => self.new_vertex(ex),
            Op::Old => self.old_vertex(ex),
            Op::CloseRight => self.close_right(ex),
            Op::CloseLeft => self.close_left(ex),
            Op::CloseBoth => self.close_both(ex),
            Op::Null => self.null(ex),
            Op::Ref => self.reference(ex, ref_wait),
        }
    }

    /// The outputs of a command that changes nothing but the command count.
    #[inline(always)]
    fn out(&self) -> ExecOut {
        let r = self.v.r;
        ExecOut { live: r.live, nv: r.nv, tri: None, start: false, ended: false, tail_dead: false, ref_ram: false }
    }

    /// The face `(a, b, w)` of this command (the ids without their dead flags).
    #[inline(always)]
    fn tri(&self, a: u32, b: u32, w: u32) -> Option<Triangle> {
        let c = self.c;
        Some(Triangle { v: [a & ID, b & ID, w & ID], op: c.op, command: c.index, deleted: c.status() })
    }

    /// The frontier length n = t - h.
    #[inline(always)]
    fn n(&self) -> u64 {
        self.v.r.t - self.v.r.h
    }

    /// The overflow fault's detail: `length << 32 | limit`.
    #[inline(always)]
    fn overflow(&self, len: u64) -> Halt {
        Halt::Fault(ErrorCode::FrontierOverflow, (len << 32) | self.h.limit.min(u32::MAX as u64))
    }

    /// A command that grows the frontier by one entry must stay within `min(depth, max_frontier)`.
    #[inline(always)]
    fn check_grow(&self) -> Result<(), Halt> {
        let n = self.n();
        if n + 1 > self.h.limit {
            return Err(self.overflow(n + 1));
        }
        Ok(())
    }

    /// F[i], if it is visible this cycle; a `frontier_hazard` stall otherwise.
    #[inline(always)]
    fn entry(&self, i: u64) -> Result<u32, Halt> {
        self.v.at(self.v.r.h + i).ok_or(HAZARD)
    }

    /// The current edge: F[0] and F[1].
    #[inline(always)]
    fn edge(&self) -> Result<(u32, u32), Halt> {
        let a = self.entry(0)?;
        let b = self.entry(1)?;
        Ok((a, b))
    }

    /// The room a command needs besides its entries: 3 free tail-buffer entries and, for a face, the
    /// assembly register.
    #[inline(always)]
    fn room(&self, face: bool) -> Result<(), Halt> {
        if self.tb_free < 3 {
            return Err(HAZARD);
        }
        if face && !self.asm_ready {
            return Err(Halt::Stall(Stall::OutputBackpressure));
        }
        Ok(())
    }

    /// END: no live edge, every count as the header says, no bits after it.
    fn end(&self) -> Result<ExecOut, Halt> {
        let (r, h, c) = (self.v.r, self.h, self.c);
        let mismatch = |which: u64| Err(Halt::Fault(ErrorCode::CountMismatch, which));
        if r.live > 0 {
            return Err(Halt::Fault(ErrorCode::Sequence, Op::End as u64));
        }
        if r.nv != h.traversed {
            return mismatch(1);
        }
        if r.tris != h.triangle_count as u64 {
            return mismatch(2);
        }
        if r.cmds + 1 != h.command_count as u64 {
            return mismatch(3);
        }
        if r.comps != h.component_count as u64 {
            return mismatch(4);
        }
        if c.d != 0 {
            return Err(Halt::Fault(ErrorCode::TrailingBits, c.d as u64));
        }
        Ok(ExecOut { ended: true, ..self.out() })
    }

    /// START: a new component; the frontier is cleared and takes the seed's three corners (new vertices
    /// or OLD corners).
    fn start(&self, ex: &mut Effect) -> Result<ExecOut, Halt> {
        let (r, h, c) = (self.v.r, self.h, self.c);
        if r.live > 0 {
            return Err(Halt::Fault(ErrorCode::Sequence, Op::Start as u64));
        }
        let mut vs = [0u32; 3];
        let mut nv = r.nv;
        for (i, slot) in vs.iter_mut().enumerate() {
            if c.flags & (cmdflag::CORNER_OLD0 << i) != 0 {
                let id = c.ids[i];
                if !introduced(h, id, nv) {
                    return Err(Halt::Fault(ErrorCode::VertexRange, id as u64));
                }
                *slot = id;
            } else {
                if nv >= h.traversed {
                    return Err(Halt::Fault(ErrorCode::VertexRange, nv as u64));
                }
                *slot = nv;
                nv += 1;
            }
        }
        if vs[0] == vs[1] || vs[0] == vs[2] {
            return Err(Halt::Fault(ErrorCode::DegenerateSeed, vs[0] as u64));
        }
        if vs[1] == vs[2] {
            return Err(Halt::Fault(ErrorCode::DegenerateSeed, vs[1] as u64));
        }
        if 3 > h.limit {
            return Err(self.overflow(3));
        }
        if !self.asm_ready {
            return Err(Halt::Stall(Stall::OutputBackpressure));
        }
        ex.clear = true;
        ex.push(vs[0]);
        ex.push(vs[2]);
        ex.push(vs[1]);
        Ok(ExecOut { nv, live: 3, start: true, tri: self.tri(vs[0], vs[1], vs[2]), ..self.out() })
    }

    /// NEW and OLD after their checks: the face (F[0], F[1], w); F[0] pops and F[0], w are pushed.
    #[inline(always)]
    fn grow_face(&self, ex: &mut Effect, w: u32, nv: u32) -> Result<ExecOut, Halt> {
        let (a, b) = self.edge()?;
        self.room(true)?;
        ex.pops = 1;
        ex.push(a & ID);
        ex.push(w);
        Ok(ExecOut { live: self.v.r.live + 1, nv, tri: self.tri(a, b, w), tail_dead: false, ..self.out() })
    }

    /// NEW: the face with vertex `next_vertex`, which it introduces.
    fn new_vertex(&self, ex: &mut Effect) -> Result<ExecOut, Halt> {
        let r = self.v.r;
        if r.nv >= self.h.traversed {
            return Err(Halt::Fault(ErrorCode::VertexRange, r.nv as u64));
        }
        self.check_grow()?;
        self.grow_face(ex, r.nv, r.nv + 1)
    }

    /// OLD: the face with an already introduced (or isolated) vertex.
    fn old_vertex(&self, ex: &mut Effect) -> Result<ExecOut, Halt> {
        let r = self.v.r;
        let id = self.c.ids[0];
        if !introduced(self.h, id, r.nv) {
            return Err(Halt::Fault(ErrorCode::VertexRange, id as u64));
        }
        self.check_grow()?;
        self.grow_face(ex, id, r.nv)
    }

    /// CLOSE_RIGHT: the face (F[0], F[1], F[2]); F[0] and F[1] pop, F[0] is pushed.
    fn close_right(&self, ex: &mut Effect) -> Result<ExecOut, Halt> {
        let n = self.n();
        if n < 3 {
            return Err(Halt::Fault(ErrorCode::FrontierUnderflow, n));
        }
        let (a, b) = self.edge()?;
        let third = self.entry(2)?;
        self.room(true)?;
        ex.pops = 2;
        ex.push(a & ID);
        let live = self.v.r.live - (b & DEAD == 0) as u64;
        Ok(ExecOut { live, tri: self.tri(a, b, third), tail_dead: false, ..self.out() })
    }

    /// CLOSE_LEFT: the face (F[0], F[1], F[n-1]); F[0] pops and the tail's edge becomes live.
    fn close_left(&self, ex: &mut Effect) -> Result<ExecOut, Halt> {
        let (r, v) = (self.v.r, self.v);
        let n = self.n();
        if n < 3 {
            return Err(Halt::Fault(ErrorCode::FrontierUnderflow, n));
        }
        let (a, b) = self.edge()?;
        self.room(true)?;
        let t = v.tail();
        ex.pops = 1;
        if t & DEAD != 0 {
            ex.modify(r.t - 1, t & ID);
        }
        let live = r.live - 1 + (t & DEAD != 0) as u64;
        Ok(ExecOut { live, tri: self.tri(a, b, t), tail_dead: false, ..self.out() })
    }

    /// CLOSE_BOTH: the last face of a three-entry frontier; all three pop.
    fn close_both(&self, ex: &mut Effect) -> Result<ExecOut, Halt> {
        let n = self.n();
        if n != 3 {
            return Err(Halt::Fault(ErrorCode::FrontierUnderflow, n));
        }
        let (a, b) = self.edge()?;
        let third = self.entry(2)?;
        self.room(true)?;
        ex.pops = 3;
        let live = self.v.r.live - 1 - (b & DEAD == 0) as u64 - (third & DEAD == 0) as u64;
        Ok(ExecOut { live, tri: self.tri(a, b, third), ..self.out() })
    }

    /// NULL: no face; F[0] pops and is pushed with a dead edge.
    fn null(&self, ex: &mut Effect) -> Result<ExecOut, Halt> {
        let a = self.entry(0)?;
        self.room(false)?;
        ex.pops = 1;
        ex.push((a & ID) | DEAD);
        Ok(ExecOut { live: self.v.r.live - 1, tail_dead: true, ..self.out() })
    }

    /// REF: the face (F[0], F[1], F[k]), k from the signed distance d; with kill_right F[k]'s edge and
    /// with kill_left F[k-1]'s edge die. F[0] pops, F[0] and F[k] are pushed. F[k] (and F[k-1]) may be in
    /// the RAM: then the REF waits for them (`ref_wait`) unless they were read a cycle ahead.
    fn reference(&self, ex: &mut Effect, ref_wait: &mut bool) -> Result<ExecOut, Halt> {
        let (r, v, c) = (self.v.r, self.v, self.c);
        let Some(k) = ref_k(c.d, self.n()) else {
            return Err(Halt::Fault(ErrorCode::RefOutOfRange, c.d as u64));
        };
        self.check_grow()?;
        let (a, b) = self.edge()?;
        let kr = c.flags & cmdflag::KILL_RIGHT != 0;
        let kl = c.flags & cmdflag::KILL_LEFT != 0;
        let Some(third) = v.at(r.h + k) else {
            *ref_wait = true;
            return Err(HAZARD);
        };
        let mut left = 0;
        if kl {
            let Some(x) = v.at(r.h + k - 1) else {
                *ref_wait = true;
                return Err(HAZARD);
            };
            left = x;
        }
        let ref_ram = v.in_ram(r.h + k) || (kl && v.in_ram(r.h + k - 1));
        self.room(true)?;
        let mut live = r.live;
        if kr {
            if third & DEAD == 0 {
                live -= 1;
            }
            ex.modify(r.h + k, third | DEAD);
        }
        if kl {
            if left & DEAD == 0 {
                live -= 1;
            }
            ex.modify(r.h + k - 1, left | DEAD);
        }
        ex.pops = 1;
        live -= 1;
        ex.push((a & ID) | if kr { DEAD } else { 0 });
        ex.push((third & ID) | if kl { DEAD } else { 0 });
        live += (!kr) as u64 + (!kl) as u64;
        Ok(ExecOut { live, tri: self.tri(a, b, third), tail_dead: kl, ref_ram, ..self.out() })
    }
}

/// Implicit steps: pop dead heads while a live edge exists, rotating the first one to the tail unless
/// the tail is dead too (compaction). At most `max` steps, and only over visible entries.
#[inline(always)]
pub(super) fn skip(v: &View, ex: &mut Effect, mut tail_dead: bool, live: u64, max: u32) {
    if live == 0 {
        return;
    }
    let end = v.view_end();
    for _ in 0..max {
        let pos = v.r.h + ex.pops;
        if pos >= end {
            break;
        }
        let Some(e) = ex.entry(v, pos) else { break };
        if e & DEAD == 0 {
            break;
        }
        if tail_dead {
            ex.comp += 1;
        } else {
            ex.push(e);
            ex.rot += 1;
            tail_dead = true;
        }
        ex.pops += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ref_offsets_canonical_and_in_range() {
        // n = 7: k 2..=3 coded positive, 4..=6 negative.
        assert_eq!([2, 3, 4].map(|d| ref_k(d, 7)), [Some(2), Some(3), None]);
        assert_eq!([-1, -3, -4, -5].map(|d| ref_k(d, 7)), [Some(6), Some(4), None, None]);
        // n = 8: k = 4 is positive (4 <= 8/2).
        assert_eq!((ref_k(4, 8), ref_k(-4, 8)), (Some(4), None));
        // n = 3: only the tail, d = -1; n = 2: nothing.
        assert_eq!((ref_k(-1, 3), ref_k(2, 3), ref_k(-1, 2)), (Some(2), None, None));
        assert_eq!(ref_k(1, 10), None);
        assert_eq!(ref_k(i64::from(i32::MIN), 10), None);
        assert_eq!(ref_k((1 << 31) + 1, 10), None);
    }
}
