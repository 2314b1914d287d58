//! The jump method's window decoder: the golden decoder's commands and frontier transitions, run on the
//! paper's dummy frontier for one vertex `s`, with nothing a window does not need (no header parse, no
//! whole-stream counts or checks, no event for a NULL's position).
//!
//! The dummy frontier is held in two parts, so that a resume writes nothing per entry:
//! - the entries that stood on the frontier before the resume point's tail (push numbers below
//!   `tail0`) are never stored: each is an unknown vertex, or `s` if its push number is planted, and its
//!   dead flag is its exit flag. That is the flag the golden decoder's dummy frontier gives it: a dummy
//!   entry is only ever killed if it leaves dead, and only the tail is ever made live again. Of their
//!   live count only "is any live?" is ever asked (by settling and at the end of a component), which
//!   the next live exit flag at or after the head answers;
//! - the resume point's tail (given apart, with its own flag) and every entry pushed since live in a
//!   small ring buffer kept between windows.
//!
//! Pushes and pops of entries holding `s` are logged by push number, as the frontier's watch does for
//! the golden decoder. `EditOptions::cross_check` and the edit oracle tests compare the faces found
//! with the paper's method, which runs the golden decoder itself.

use crate::bits::BitReader;
use crate::command::{parse_head, parse_payload, CodeContext, Command, Corner, Opcode};
use crate::decode::ResumePoint;
use crate::format::{CommandError, CommandErrorKind, Header};
use crate::frontier::{offset_from_signed, UNKNOWN};

/// Dead-edge flag of a ring entry (as in the frontier's buffer).
const DEAD: u32 = 0x8000_0000;

/// The buffers a window reuses: the ring of entries pushed since the resume point and the log of the
/// watched vertex's pushes and pops.
#[derive(Clone, Debug, Default)]
pub(super) struct WindowBuffers {
    ring: Vec<u32>,
    /// (push number, popped?) of every push and pop of an entry holding the watched vertex, in order.
    pub(super) log: Vec<(u64, bool)>,
}

impl WindowBuffers {
    /// Bytes of the ring (the window's frontier; the log is scratch like the jump method's lists).
    pub(super) fn bytes(&self) -> usize {
        self.ring.capacity() * 4
    }
}

/// What one command did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Step {
    /// A face command: its corners, status bit, opcode and the bit where the command starts.
    Face { v: [u32; 3], deleted: bool, op: Opcode, bit: u64 },
    /// A NULL.
    Null,
    /// END.
    End,
}

/// A decoder resumed at a checkpoint on a dummy frontier, watching vertex `s`.
pub(super) struct Window<'a> {
    reader: BitReader<'a>,
    ctx: CodeContext,
    traversed: u32,
    vertex_count: u32,
    max_frontier: u32,
    next_vertex: u32,
    command: u64,
    in_component: bool,
    /// The watched vertex.
    s: u32,
    /// Exit flags (bit p: entry p left the frontier dead).
    exit_dead: &'a [u64],
    /// Push numbers of the dummy entries that hold `s`, sorted, and the range they span (empty: `lo >
    /// hi`), which rules most reads out with two comparisons.
    planted: &'a [u64],
    planted_lo: u64,
    planted_hi: u64,
    /// Push number of the resume point's tail: entries below it are dummy entries.
    tail0: u64,
    pops: u64,
    pushes: u64,
    /// Ring entries on the frontier whose edge is live.
    live_ring: usize,
    /// No dummy entry from `pops` up to this push number has a live edge, and this one does (or it is
    /// `tail0`); behind `pops` once the head has passed it. Settling and the end of a component only ask
    /// whether any edge is live, so the dummy entries' live count is never counted.
    live_dummy: u64,
    ring: &'a mut Vec<u32>,
    mask: u64,
    log: &'a mut Vec<(u64, bool)>,
    /// Pushes of an entry holding `s` so far.
    pub(super) s_pushes: u32,
}

/// Exit flag of entry `p`.
#[inline(always)]
fn exit_dead_at(dead: &[u64], p: u64) -> bool {
    dead.get((p / 64) as usize).is_some_and(|w| (w >> (p % 64)) & 1 != 0)
}

/// The first entry in `from..to` whose exit flag is live (`to` when none is).
fn first_live(dead: &[u64], from: u64, to: u64) -> u64 {
    let mut q = from;
    while q < to {
        let live = !dead.get((q / 64) as usize).copied().unwrap_or(0) >> (q % 64);
        if live != 0 {
            return (q + live.trailing_zeros() as u64).min(to);
        }
        q = (q / 64 + 1) * 64;
    }
    to
}

impl<'a> Window<'a> {
    /// Resumes at `p` (whose tail's dead flag is `tail_dead`) on the command stream `cmds` of a stream
    /// with header `h`, watching `s`, with the dummy entries `planted` (sorted push numbers) holding it.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn resume(
        h: &Header,
        cmds: &'a [u8],
        p: &ResumePoint,
        tail_dead: bool,
        exit_dead: &'a [u64],
        s: u32,
        planted: &'a [u64],
        bufs: &'a mut WindowBuffers,
    ) -> Self {
        // The two cache misses of every resume on a large stream, asked for together: the command
        // bits at the resume point and the exit flags from its head (read last, by `first_live`).
        if let Some(b) = cmds.get((p.bit / 8) as usize) {
            crate::prefetch::read(b);
        }
        if let Some(d) = exit_dead.get((p.pops / 64) as usize) {
            crate::prefetch::read(d);
        }
        let len = p.frontier_len as u64;
        let ring = &mut bufs.ring;
        if ring.len() < 64 {
            ring.resize(64, 0);
        }
        let mask = ring.len() as u64 - 1;
        bufs.log.clear();
        let mut w = Window {
            reader: BitReader::at(cmds, h.command_bits, p.bit),
            ctx: CodeContext { status_bits: h.status_bits(), vertex_id_bits: h.vertex_id_bits() },
            traversed: h.traversed_vertices(),
            vertex_count: h.vertex_count,
            max_frontier: h.max_frontier,
            next_vertex: p.next_vertex,
            command: p.command,
            in_component: p.in_component,
            s,
            exit_dead,
            planted,
            planted_lo: planted.first().copied().unwrap_or(u64::MAX),
            planted_hi: planted.last().copied().unwrap_or(0),
            tail0: p.pops + len.saturating_sub(1),
            pops: p.pops,
            pushes: p.pops + len,
            live_ring: 0,
            live_dummy: 0,
            ring,
            mask,
            log: &mut bufs.log,
            s_pushes: 0,
        };
        if len > 0 {
            let t = w.tail0;
            let v = if planted.binary_search(&t).is_ok() { s } else { UNKNOWN };
            w.ring[(t & mask) as usize] = v | if tail_dead { DEAD } else { 0 };
            w.live_ring = !tail_dead as usize;
        }
        w.live_dummy = first_live(exit_dead, w.pops, w.tail0);
        w
    }

    /// Index of the next command.
    pub(super) fn command_index(&self) -> u64 {
        self.command
    }
    /// Pops so far (the head's push number).
    pub(super) fn pops(&self) -> u64 {
        self.pops
    }
    /// The log of the watched vertex's pushes and pops.
    pub(super) fn log(&self) -> &[(u64, bool)] {
        self.log
    }

    #[inline(always)]
    fn len(&self) -> usize {
        (self.pushes - self.pops) as usize
    }

    /// Vertex and dead flag of entry `p`.
    #[inline(always)]
    fn entry(&self, p: u64) -> (u32, bool) {
        if p < self.tail0 {
            (self.dummy_vertex(p), exit_dead_at(self.exit_dead, p))
        } else {
            let e = self.ring[(p & self.mask) as usize];
            (e & !DEAD, e & DEAD != 0)
        }
    }

    /// Vertex of dummy entry `p`: `s` if planted, else unknown.
    #[inline(always)]
    fn dummy_vertex(&self, p: u64) -> u32 {
        if p >= self.planted_lo && p <= self.planted_hi && self.planted.contains(&p) {
            self.s
        } else {
            UNKNOWN
        }
    }

    /// Dead flag of entry `p`.
    #[inline(always)]
    fn is_dead(&self, p: u64) -> bool {
        if p < self.tail0 {
            exit_dead_at(self.exit_dead, p)
        } else {
            self.ring[(p & self.mask) as usize] & DEAD != 0
        }
    }

    /// Vertex at offset `k` from the head.
    #[inline(always)]
    pub(super) fn vertex(&self, k: usize) -> u32 {
        self.entry(self.pops + k as u64).0
    }

    /// Whether the tail holds `s`.
    pub(super) fn tail_is_s(&self) -> bool {
        self.len() > 0 && self.vertex(self.len() - 1) == self.s
    }

    /// Whether any entry's edge is live.
    #[inline(always)]
    fn has_live(&mut self) -> bool {
        if self.live_ring > 0 {
            return true;
        }
        if self.pops >= self.tail0 {
            return false;
        }
        if self.live_dummy < self.pops {
            self.live_dummy = first_live(self.exit_dead, self.pops, self.tail0);
        }
        self.live_dummy < self.tail0
    }

    #[inline(always)]
    fn pop(&mut self) -> (u32, bool) {
        let p = self.pops;
        let (v, dead) = self.entry(p);
        self.pops += 1;
        if p >= self.tail0 {
            self.live_ring -= !dead as usize;
        }
        if v == self.s {
            self.log.push((self.pops - 1, true));
        }
        (v, dead)
    }

    #[inline(always)]
    fn push(&mut self, v: u32, dead: bool) {
        // Ring entries: the resume point's tail and later ones still on the frontier.
        if self.pushes - self.pops.max(self.tail0) >= self.ring.len() as u64 {
            self.grow();
        }
        self.ring[(self.pushes & self.mask) as usize] = v | if dead { DEAD } else { 0 };
        self.live_ring += !dead as usize;
        if v == self.s {
            self.log.push((self.pushes, false));
            self.s_pushes += 1;
        }
        self.pushes += 1;
    }

    #[cold]
    fn grow(&mut self) {
        let from = self.pops.max(self.tail0);
        let old: Vec<u32> = (from..self.pushes).map(|p| self.ring[(p & self.mask) as usize]).collect();
        let n = self.ring.len() * 2;
        self.ring.resize(n, 0);
        self.mask = n as u64 - 1;
        for (p, e) in (from..self.pushes).zip(old) {
            self.ring[(p & self.mask) as usize] = e;
        }
    }

    /// Kills the edge of the entry at offset `k`. A dummy entry that is killed leaves the frontier dead,
    /// so its flag (its exit flag) is dead already.
    #[inline(always)]
    fn set_dead(&mut self, k: usize) {
        let p = self.pops + k as u64;
        if p >= self.tail0 {
            let i = (p & self.mask) as usize;
            if self.ring[i] & DEAD == 0 {
                self.ring[i] |= DEAD;
                self.live_ring -= 1;
            }
        }
    }

    /// Makes the tail's edge live (the tail is always a ring entry).
    #[inline(always)]
    fn set_tail_live(&mut self) {
        let i = ((self.pushes - 1) & self.mask) as usize;
        if self.ring[i] & DEAD != 0 {
            self.ring[i] &= !DEAD;
            self.live_ring += 1;
        }
    }

    /// The frontier's implicit steps: while the head's edge is dead, drop it when the tail's is dead
    /// too, else rotate it to the tail (dead).
    #[inline(always)]
    fn settle(&mut self) {
        while self.has_live() && self.is_dead(self.pops) {
            let tail_dead = self.is_dead(self.pushes - 1);
            let (v, _) = self.pop();
            if !tail_dead {
                self.push(v, true);
            }
        }
    }

    fn clear(&mut self) {
        while self.pushes > self.pops {
            self.pop();
        }
    }

    fn error(&self, bit: u64, kind: CommandErrorKind) -> CommandError {
        CommandError { bit, command: self.command, kind }
    }

    /// The current edge's ends, in a component.
    #[inline(always)]
    fn current_edge(&self, op: Opcode, need: usize) -> Result<(u32, u32), CommandErrorKind> {
        if !self.in_component {
            return Err(CommandErrorKind::NoComponent);
        }
        let len = self.len();
        if len < need {
            return Err(CommandErrorKind::FrontierTooShort { op: op.name(), need: need as u32, len: len as u32 });
        }
        Ok((self.vertex(0), self.vertex(1)))
    }

    #[inline(always)]
    fn check_growth(&self) -> Result<(), CommandErrorKind> {
        let len = self.len() as u32 + 1;
        if len > self.max_frontier {
            return Err(CommandErrorKind::FrontierOverflow { len, max: self.max_frontier });
        }
        Ok(())
    }

    fn new_vertex(&mut self) -> Result<u32, CommandErrorKind> {
        if self.next_vertex >= self.traversed {
            return Err(CommandErrorKind::TooManyVertices { index: self.next_vertex, count: self.traversed });
        }
        self.next_vertex += 1;
        Ok(self.next_vertex - 1)
    }

    fn old_vertex(&self, vertex: u32) -> Result<u32, CommandErrorKind> {
        if vertex >= self.vertex_count || (vertex >= self.next_vertex && vertex < self.traversed) {
            return Err(CommandErrorKind::OldOutOfRange { vertex, seen: self.next_vertex });
        }
        Ok(vertex)
    }

    /// Decodes the next command, as [`crate::decode::Decoder::step`] does.
    #[inline]
    pub(super) fn step(&mut self) -> Result<Step, CommandError> {
        self.settle();
        if self.in_component && !self.has_live() {
            self.in_component = false;
        }
        let bit = self.reader.pos();
        let r = self.apply(bit);
        match r {
            Ok(step) => {
                self.command += 1;
                Ok(step)
            }
            Err(kind) => Err(self.error(bit, kind)),
        }
    }

    #[inline(always)]
    fn apply(&mut self, bit: u64) -> Result<Step, CommandErrorKind> {
        let (op, status) = parse_head(&mut self.reader, &self.ctx)?;
        let face = |v: [u32; 3]| Step::Face { v, deleted: status, op, bit };
        match op {
            Opcode::New => {
                let (a, b) = self.current_edge(op, 2)?;
                self.check_growth()?;
                let w = self.new_vertex()?;
                self.extend(w);
                Ok(face([a, b, w]))
            }
            Opcode::CloseRight => {
                let (a, b) = self.current_edge(op, 3)?;
                let w = self.vertex(2);
                let (a0, _) = self.pop();
                self.pop();
                self.push(a0, false);
                Ok(face([a, b, w]))
            }
            Opcode::CloseLeft => {
                let (a, b) = self.current_edge(op, 3)?;
                let w = self.vertex(self.len() - 1);
                self.pop();
                self.set_tail_live();
                Ok(face([a, b, w]))
            }
            Opcode::Null => {
                self.current_edge(op, 2)?;
                let (a, _) = self.pop();
                self.push(a, true);
                Ok(Step::Null)
            }
            Opcode::Ref => {
                let Command::Ref { offset, kill_right, kill_left, .. } =
                    parse_payload(&mut self.reader, &self.ctx, op, status)?
                else {
                    unreachable!("a REF opcode parses to a REF")
                };
                let (a, b) = self.current_edge(op, 2)?;
                let len = self.len();
                let k = offset_from_signed(offset, len)
                    .ok_or(CommandErrorKind::RefOutOfRange { offset, len: len as u32 })?;
                self.check_growth()?;
                let w = self.vertex(k);
                if kill_right {
                    self.set_dead(k);
                }
                if kill_left {
                    self.set_dead(k - 1);
                }
                let (a0, _) = self.pop();
                self.push(a0, kill_right);
                self.push(w, kill_left);
                Ok(face([a, b, w]))
            }
            Opcode::Old => {
                let Command::Old { vertex, .. } = parse_payload(&mut self.reader, &self.ctx, op, status)? else {
                    unreachable!("an OLD opcode parses to an OLD")
                };
                let (a, b) = self.current_edge(op, 2)?;
                self.check_growth()?;
                let w = self.old_vertex(vertex)?;
                self.extend(w);
                Ok(face([a, b, w]))
            }
            Opcode::CloseBoth => {
                let (a, b) = self.current_edge(op, 2)?;
                let len = self.len();
                if len != 3 {
                    return Err(CommandErrorKind::FrontierTooShort {
                        op: "CLOSE_BOTH (exactly)",
                        need: 3,
                        len: len as u32,
                    });
                }
                let w = self.vertex(2);
                self.clear();
                Ok(face([a, b, w]))
            }
            Opcode::Start => {
                let Command::Start { corners, .. } = parse_payload(&mut self.reader, &self.ctx, op, status)? else {
                    unreachable!("a START opcode parses to a START")
                };
                if self.in_component {
                    return Err(CommandErrorKind::UnexpectedStart { what: "START" });
                }
                let mut v = [0u32; 3];
                for (slot, c) in v.iter_mut().zip(corners) {
                    *slot = match c {
                        Corner::New => self.new_vertex()?,
                        Corner::Old(x) => self.old_vertex(x)?,
                    };
                }
                crate::decode::seed_check(v)?;
                if self.max_frontier < 3 {
                    return Err(CommandErrorKind::FrontierOverflow { len: 3, max: self.max_frontier });
                }
                self.clear();
                self.push(v[0], false);
                self.push(v[2], false);
                self.push(v[1], false);
                self.in_component = true;
                Ok(face(v))
            }
            Opcode::End => {
                if self.in_component {
                    return Err(CommandErrorKind::UnexpectedStart { what: "END" });
                }
                Ok(Step::End)
            }
        }
    }

    /// NEW / OLD: the head moves to the tail, then `w` is pushed.
    #[inline(always)]
    fn extend(&mut self, w: u32) {
        let (a, _) = self.pop();
        self.push(a, false);
        self.push(w, false);
    }
}
