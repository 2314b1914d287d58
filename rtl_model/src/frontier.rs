//! The frontier controller: the command queue, the frontier RAM (two banks of a simple dual-port block
//! RAM) and the execute stage with its register windows. See docs/rtl.md for the timing.

use crate::config::FrontierConfig;
use crate::header::Hdr;
use crate::model::{Model, Wires};
use crate::types::{cmdflag, Cmd, ErrorCode, Op, Stall, Triangle};

/// The dead-edge flag of a frontier entry (the edge from it to the next entry has no unvisited face).
pub const DEAD: u32 = 1 << 31;
pub const ID: u32 = DEAD - 1;
/// Register arrays are 16 entries; the configured window and buffer use a prefix of them.
const RING: u32 = 16;
const RMASK: u32 = RING - 1;

// ---------------------------------------------------------------------------------------------------
// Command queue

/// Decoded commands waiting for the execute stage (a small FIFO; `ready` = not full, registered).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CmdQueue {
    q: [Cmd; 8],
    head: u8,
    len: u8,
}

pub struct CmdQueueNext {
    push: Option<Cmd>,
    pop: bool,
}

impl CmdQueue {
    #[inline]
    pub fn len(&self) -> u32 {
        self.len as u32
    }
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    #[inline]
    pub fn get(&self, i: u32) -> Option<&Cmd> {
        if i < self.len as u32 {
            Some(&self.q[((self.head as u32 + i) & 7) as usize])
        } else {
            None
        }
    }
    #[inline]
    pub fn next(&self, w: &Wires) -> CmdQueueNext {
        CmdQueueNext { push: w.dec.push, pop: w.fc.pop_cmd }
    }
    #[inline]
    pub fn commit(&mut self, n: CmdQueueNext) {
        self.commit_push(n.push.as_ref(), n.pop);
    }
    /// The clock edge with the pushed command taken straight from the decoder's output wire.
    #[inline]
    pub fn commit_push(&mut self, push: Option<&Cmd>, pop: bool) {
        if pop && self.len > 0 {
            self.head = (self.head + 1) & 7;
            self.len -= 1;
        }
        if let Some(c) = push {
            if self.len < 8 {
                self.q[((self.head + self.len) & 7) as usize] = *c;
                self.len += 1;
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// Frontier RAM

/// A bank's read data register.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RamQ {
    pub valid: bool,
    /// Frontier position (push number) the read was for: the tag the controller matches.
    pub pos: u64,
    pub data: u32,
    /// The read collided with a write to the same address and took the written data.
    pub bypass: bool,
}

/// This cycle's port operations: per bank one read (port B) and one write (port A).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RamPorts {
    pub rd: [Option<u64>; 2],
    pub wr: [Option<(u64, u32)>; 2],
}

/// Two banks (even and odd positions) of depth/2 entries of 32 bits `{dead, id[30:0]}`, each a simple
/// dual-port block RAM with a one-cycle read latency, READ_FIRST on a same-address collision, and a
/// collision bypass in front of the read data register (so the controller sees the new data).
#[derive(Clone, Debug)]
pub struct FrontierRam {
    banks: [Vec<u32>; 2],
    pub q: [RamQ; 2],
    mask: u64,
}

impl FrontierRam {
    pub fn new(depth: u32) -> FrontierRam {
        FrontierRam {
            banks: [vec![0; depth as usize / 2], vec![0; depth as usize / 2]],
            q: [RamQ::default(); 2],
            mask: depth as u64 - 1,
        }
    }
    /// The word address of a position within its bank.
    #[inline]
    pub fn addr(&self, pos: u64) -> usize {
        ((pos & self.mask) >> 1) as usize
    }
    #[inline]
    pub fn commit(&mut self, p: &RamPorts) {
        for b in 0..2 {
            match p.rd[b] {
                Some(pos) => {
                    let a = self.addr(pos);
                    let mut data = self.banks[b][a];
                    let mut bypass = false;
                    if let Some((wpos, wd)) = p.wr[b] {
                        if self.addr(wpos) == a {
                            data = wd;
                            bypass = true;
                        }
                    }
                    self.q[b] = RamQ { valid: true, pos, data, bypass };
                }
                None => self.q[b].valid = false,
            }
            if let Some((wpos, wd)) = p.wr[b] {
                let a = self.addr(wpos);
                self.banks[b][a] = wd;
            }
        }
    }
    pub fn clear(&mut self) {
        for b in &mut self.banks {
            b.iter_mut().for_each(|x| *x = 0);
        }
        self.q = [RamQ::default(); 2];
    }
}

// ---------------------------------------------------------------------------------------------------
// Execute stage

/// The frontier controller's registers. Positions are push numbers: F[i] is at position `h + i`.
/// `[h, h+wv)` head window, `[h+wv, rf)` refill reads landing this cycle (in the RAM read registers),
/// `[rf, wp)` RAM only, `[wp, t)` tail buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FcRegs {
    pub h: u64,
    pub t: u64,
    pub rf: u64,
    pub wp: u64,
    pub win: [u32; RING as usize],
    pub wh: u32,
    pub wv: u32,
    pub tb: [u32; RING as usize],
    pub th: u32,
    pub tl: u32,
    /// Entries whose edge is live.
    pub live: u64,
    /// next_vertex: the id the next NEW introduces.
    pub nv: u32,
    pub tris: u64,
    pub comps: u64,
    pub cmds: u64,
    /// END has retired.
    pub ended: bool,
}

impl FcRegs {
    /// `*self = *n`, field by field (kept inline: no call to memcpy on every clock edge).
    #[inline(always)]
    fn copy_from(&mut self, n: &FcRegs) {
        let FcRegs { h, t, rf, wp, win, wh, wv, tb, th, tl, live, nv, tris, comps, cmds, ended } = *n;
        self.h = h;
        self.t = t;
        self.rf = rf;
        self.wp = wp;
        self.win = win;
        self.wh = wh;
        self.wv = wv;
        self.tb = tb;
        self.th = th;
        self.tl = tl;
        self.live = live;
        self.nv = nv;
        self.tris = tris;
        self.comps = comps;
        self.cmds = cmds;
        self.ended = ended;
    }
}

impl Default for FcRegs {
    fn default() -> Self {
        FcRegs {
            h: 0,
            t: 0,
            rf: 0,
            wp: 0,
            win: [0; RING as usize],
            wh: 0,
            wv: 0,
            tb: [0; RING as usize],
            th: 0,
            tl: 0,
            live: 0,
            nv: 0,
            tris: 0,
            comps: 0,
            cmds: 0,
            ended: false,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrontierCtl {
    pub regs: FcRegs,
}

/// The execute stage's combinational outputs and next state.
#[derive(Clone, Copy, Debug)]
pub struct FcPlan {
    pub regs: FcRegs,
    pub ports: RamPorts,
    pub pop_cmd: bool,
    pub retired: Option<(u64, Op)>,
    pub tri: Option<Triangle>,
    pub stall: Stall,
    /// (code, command index, bit, detail).
    pub error: Option<(ErrorCode, u64, u64, u64)>,
    pub rotations: u8,
    pub compactions: u8,
    /// The retired REF's target came from the RAM (read a cycle ahead).
    pub ref_ram: bool,
    /// The REF waits for its target to be read from the RAM.
    pub ref_wait: bool,
    /// Frontier length after the retired command, before implicit steps (for max_frontier).
    pub len_after_cmd: u64,
}

impl FcPlan {
    /// [`FcPlan::hold`] for a plan whose next registers already equal the registers.
    #[inline]
    pub fn rearm(&mut self) {
        self.ports = RamPorts::default();
        self.pop_cmd = false;
        self.retired = None;
        self.tri = None;
        self.stall = Stall::Other;
        self.error = None;
        self.rotations = 0;
        self.compactions = 0;
        self.ref_ram = false;
        self.ref_wait = false;
        self.len_after_cmd = 0;
    }

    /// The plan of a cycle in which nothing happens: the registers hold.
    #[inline]
    pub fn hold(r: &FcRegs) -> FcPlan {
        FcPlan {
            regs: *r,
            ports: RamPorts::default(),
            pop_cmd: false,
            retired: None,
            tri: None,
            stall: Stall::Other,
            error: None,
            rotations: 0,
            compactions: 0,
            ref_ram: false,
            ref_wait: false,
            len_after_cmd: 0,
        }
    }
}

/// The entries the execute stage sees: window, landing reads, tail buffer, REF read registers.
struct View<'a> {
    r: &'a FcRegs,
    q: &'a [RamQ; 2],
}

impl View<'_> {
    /// End of the contiguous visible run from the head.
    #[inline]
    fn view_end(&self) -> u64 {
        if self.r.rf == self.r.wp {
            self.r.t
        } else {
            self.r.rf
        }
    }
    #[inline(always)]
    fn at(&self, p: u64) -> Option<u32> {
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
    fn in_ram(&self, p: u64) -> bool {
        p >= self.r.rf && p < self.r.wp
    }
    /// The tail F[n-1]: always in registers (tail buffer, or the window when the buffer is empty).
    #[inline]
    fn tail(&self) -> u32 {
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
struct Effect {
    clear: bool,
    pops: u64,
    mods: [(u64, u32); 3],
    nm: usize,
    push: [u32; 4],
    np: usize,
    rot: u8,
    comp: u8,
}

impl Effect {
    fn modify(&mut self, pos: u64, e: u32) {
        self.mods[self.nm] = (pos, e);
        self.nm += 1;
    }
    fn push(&mut self, e: u32) {
        self.push[self.np] = e;
        self.np += 1;
    }
    fn entry(&self, v: &View, pos: u64) -> Option<u32> {
        for &(p, e) in &self.mods[..self.nm] {
            if p == pos {
                return Some(e);
            }
        }
        v.at(pos)
    }
}

enum Halt {
    Stall(Stall),
    Fault(ErrorCode, u64),
}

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

/// Implicit steps: pop dead heads while a live edge exists, rotating the first one to the tail unless
/// the tail is dead too (compaction). At most `max` steps, and only over visible entries.
#[inline(always)]
fn skip(v: &View, ex: &mut Effect, mut tail_dead: bool, live: u64, max: u32) {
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

struct ExecOut {
    live: u64,
    nv: u32,
    tri: Option<Triangle>,
    start: bool,
    ended: bool,
    /// Dead flag of the tail after the command.
    tail_dead: bool,
    ref_ram: bool,
}

impl FrontierCtl {
    /// Executes `c` against the current registers (no state changes: the effect is returned).
    #[allow(clippy::too_many_arguments)]
    fn exec(
        &self,
        v: &View,
        c: &Cmd,
        h: &Hdr,
        asm_ready: bool,
        tb_free: u32,
        ex: &mut Effect,
        ref_wait: &mut bool,
    ) -> Result<ExecOut, Halt> {
        let r = v.r;
        let n = r.t - r.h;
        let live = r.live;
        let fault = |code: ErrorCode, d: u64| Err(Halt::Fault(code, d));
        let tri = |a: u32, b: u32, w: u32| Triangle {
            v: [a & ID, b & ID, w & ID],
            op: c.op,
            command: c.index,
            deleted: c.status(),
        };
        let mut o = ExecOut { live, nv: r.nv, tri: None, start: false, ended: false, tail_dead: false, ref_ram: false };
        let overflow = |len: u64| (len << 32) | h.limit.min(u32::MAX as u64);
        match c.op {
            Op::Fault => return fault(c.fault, c.d as u64),
            Op::End => {
                if live > 0 {
                    return fault(ErrorCode::Sequence, Op::End as u64);
                }
                if r.nv != h.traversed {
                    return fault(ErrorCode::CountMismatch, 1);
                }
                if r.tris != h.triangle_count as u64 {
                    return fault(ErrorCode::CountMismatch, 2);
                }
                if r.cmds + 1 != h.command_count as u64 {
                    return fault(ErrorCode::CountMismatch, 3);
                }
                if r.comps != h.component_count as u64 {
                    return fault(ErrorCode::CountMismatch, 4);
                }
                if c.d != 0 {
                    return fault(ErrorCode::TrailingBits, c.d as u64);
                }
                o.ended = true;
                return Ok(o);
            }
            Op::Start => {
                if live > 0 {
                    return fault(ErrorCode::Sequence, Op::Start as u64);
                }
                let mut vs = [0u32; 3];
                let mut nv = r.nv;
                for (i, slot) in vs.iter_mut().enumerate() {
                    if c.flags & (cmdflag::CORNER_OLD0 << i) != 0 {
                        let id = c.ids[i];
                        if !(id < nv || (id >= h.traversed && id < h.vertex_count)) {
                            return fault(ErrorCode::VertexRange, id as u64);
                        }
                        *slot = id;
                    } else {
                        if nv >= h.traversed {
                            return fault(ErrorCode::VertexRange, nv as u64);
                        }
                        *slot = nv;
                        nv += 1;
                    }
                }
                if vs[0] == vs[1] || vs[0] == vs[2] {
                    return fault(ErrorCode::DegenerateSeed, vs[0] as u64);
                }
                if vs[1] == vs[2] {
                    return fault(ErrorCode::DegenerateSeed, vs[1] as u64);
                }
                if 3 > h.limit {
                    return fault(ErrorCode::FrontierOverflow, overflow(3));
                }
                if !asm_ready {
                    return Err(Halt::Stall(Stall::OutputBackpressure));
                }
                ex.clear = true;
                ex.push(vs[0]);
                ex.push(vs[2]);
                ex.push(vs[1]);
                o.nv = nv;
                o.live = 3;
                o.start = true;
                o.tri = Some(tri(vs[0], vs[1], vs[2]));
                return Ok(o);
            }
            _ => {}
        }
        // Commands on the current edge.
        if live == 0 {
            return fault(ErrorCode::Sequence, c.op as u64);
        }
        // Structural checks first: they need no entry data.
        let mut k = 0;
        match c.op {
            Op::New => {
                if r.nv >= h.traversed {
                    return fault(ErrorCode::VertexRange, r.nv as u64);
                }
                if n + 1 > h.limit {
                    return fault(ErrorCode::FrontierOverflow, overflow(n + 1));
                }
            }
            Op::Old => {
                let id = c.ids[0];
                if !(id < r.nv || (id >= h.traversed && id < h.vertex_count)) {
                    return fault(ErrorCode::VertexRange, id as u64);
                }
                if n + 1 > h.limit {
                    return fault(ErrorCode::FrontierOverflow, overflow(n + 1));
                }
            }
            Op::CloseRight | Op::CloseLeft if n < 3 => return fault(ErrorCode::FrontierUnderflow, n),
            Op::CloseBoth if n != 3 => return fault(ErrorCode::FrontierUnderflow, n),
            Op::Ref => {
                match ref_k(c.d, n) {
                    Some(kk) => k = kk,
                    None => return fault(ErrorCode::RefOutOfRange, c.d as u64),
                }
                if n + 1 > h.limit {
                    return fault(ErrorCode::FrontierOverflow, overflow(n + 1));
                }
            }
            _ => {}
        }
        let hazard = Err(Halt::Stall(Stall::FrontierHazard));
        let Some(a) = v.at(r.h) else { return hazard };
        let face = c.op.is_face();
        let b = if face {
            match v.at(r.h + 1) {
                Some(b) => b,
                None => return hazard,
            }
        } else {
            0
        };
        // Entries beyond the current edge.
        let mut third = 0;
        let mut left = 0;
        match c.op {
            Op::CloseRight | Op::CloseBoth => match v.at(r.h + 2) {
                Some(x) => third = x,
                None => return hazard,
            },
            Op::Ref => {
                let kl = c.flags & cmdflag::KILL_LEFT != 0;
                match v.at(r.h + k) {
                    Some(x) => third = x,
                    None => {
                        *ref_wait = true;
                        return hazard;
                    }
                }
                if kl {
                    match v.at(r.h + k - 1) {
                        Some(x) => left = x,
                        None => {
                            *ref_wait = true;
                            return hazard;
                        }
                    }
                }
                o.ref_ram = v.in_ram(r.h + k) || (kl && v.in_ram(r.h + k - 1));
            }
            _ => {}
        }
        if tb_free < 3 {
            return hazard;
        }
        if face && !asm_ready {
            return Err(Halt::Stall(Stall::OutputBackpressure));
        }
        let a_id = a & ID;
        match c.op {
            Op::New | Op::Old => {
                let w = if c.op == Op::New {
                    o.nv += 1;
                    r.nv
                } else {
                    c.ids[0]
                };
                ex.pops = 1;
                ex.push(a_id);
                ex.push(w);
                o.live = live + 1;
                o.tri = Some(tri(a, b, w));
                o.tail_dead = false;
            }
            Op::CloseRight => {
                ex.pops = 2;
                ex.push(a_id);
                o.live = live - (b & DEAD == 0) as u64;
                o.tri = Some(tri(a, b, third));
                o.tail_dead = false;
            }
            Op::CloseLeft => {
                let t = v.tail();
                ex.pops = 1;
                if t & DEAD != 0 {
                    ex.modify(r.t - 1, t & ID);
                }
                o.live = live - 1 + (t & DEAD != 0) as u64;
                o.tri = Some(tri(a, b, t));
                o.tail_dead = false;
            }
            Op::CloseBoth => {
                ex.pops = 3;
                o.live = live - 1 - (b & DEAD == 0) as u64 - (third & DEAD == 0) as u64;
                o.tri = Some(tri(a, b, third));
            }
            Op::Null => {
                ex.pops = 1;
                ex.push(a_id | DEAD);
                o.live = live - 1;
                o.tail_dead = true;
            }
            Op::Ref => {
                let kr = c.flags & cmdflag::KILL_RIGHT != 0;
                let kl = c.flags & cmdflag::KILL_LEFT != 0;
                let mut l = live;
                if kr {
                    if third & DEAD == 0 {
                        l -= 1;
                    }
                    ex.modify(r.h + k, third | DEAD);
                }
                if kl {
                    if left & DEAD == 0 {
                        l -= 1;
                    }
                    ex.modify(r.h + k - 1, left | DEAD);
                }
                ex.pops = 1;
                l -= 1;
                ex.push(a_id | if kr { DEAD } else { 0 });
                ex.push((third & ID) | if kl { DEAD } else { 0 });
                l += (!kr) as u64 + (!kl) as u64;
                o.live = l;
                o.tri = Some(tri(a, b, third));
                o.tail_dead = kl;
            }
            _ => {}
        }
        Ok(o)
    }

    #[inline]
    pub fn comb(&self, m: &Model) -> FcPlan {
        let mut plan = FcPlan::hold(&self.regs);
        self.comb_into(m, &mut plan);
        plan
    }

    /// Phase A, computed into `plan`, which must hold [`FcPlan::hold`] of the current registers (the
    /// model builds the wires in place: no copy of the plan).
    pub fn comb_into(&self, m: &Model, plan: &mut FcPlan) {
        let r = &self.regs;
        let Some(h) = m.hdr.checked() else {
            return;
        };
        if m.ctl.halted() || r.ended {
            return;
        }
        let cfg = &m.cfg.frontier;
        let v = View { r, q: &m.fram.q };
        let tb_free = cfg.tail_buffer - r.tl;
        let asm_ready = m.asm.ready(m);

        let mut ex = Effect::default();
        let mut retired = false;
        let head_dead = if r.live > 0 { v.at(r.h).map(|e| e & DEAD != 0) } else { Some(false) };
        match head_dead {
            None => plan.stall = Stall::FrontierHazard,
            Some(true) => {
                if tb_free >= 1 {
                    skip(&v, &mut ex, v.tail() & DEAD != 0, r.live, cfg.max_skip);
                    plan.stall = Stall::ImplicitStep;
                } else {
                    plan.stall = Stall::FrontierHazard;
                }
            }
            Some(false) => match m.cmdq.get(0) {
                None => plan.stall = Stall::InputStarvation,
                Some(c) => match self.exec(&v, c, h, asm_ready, tb_free, &mut ex, &mut plan.ref_wait) {
                    Err(Halt::Stall(s)) => plan.stall = s,
                    Err(Halt::Fault(code, d)) => {
                        plan.error = Some((code, c.index, c.bit, d));
                        plan.stall = Stall::Other;
                        return;
                    }
                    Ok(o) => {
                        retired = true;
                        plan.stall = Stall::None;
                        plan.pop_cmd = true;
                        plan.retired = Some((c.index, c.op));
                        plan.tri = o.tri;
                        plan.ref_ram = o.ref_ram;
                        plan.regs.cmds += 1;
                        plan.regs.nv = o.nv;
                        plan.regs.live = o.live;
                        if o.tri.is_some() {
                            plan.regs.tris += 1;
                        }
                        if o.start {
                            plan.regs.comps += 1;
                        }
                        plan.regs.ended = o.ended;
                        plan.len_after_cmd = if ex.clear { ex.np as u64 } else { r.t - r.h + ex.np as u64 - ex.pops };
                        if !o.start && !o.ended {
                            let td =
                                if ex.np > 0 { o.tail_dead } else { v.tail() & DEAD != 0 && c.op != Op::CloseLeft };
                            skip(&v, &mut ex, td, o.live, cfg.max_skip);
                        }
                    }
                },
            },
        }
        plan.rotations = ex.rot;
        plan.compactions = ex.comp;
        apply(r, &m.fram.q, &ex, cfg, &mut plan.regs, &mut plan.ports);
        let next_cmd = m.cmdq.get(if retired { 1 } else { 0 });
        reads(&mut plan.regs, &mut plan.ports, next_cmd, cfg.head_window);
    }

    /// F[i] as the execute stage sees it this cycle (window, landing RAM read, tail buffer, REF read
    /// register), if it is in registers; for the probe.
    pub fn view_entry(&self, q: &[RamQ; 2], i: u64) -> Option<u32> {
        View { r: &self.regs, q }.at(self.regs.h + i)
    }
    /// The tail entry F[n-1] (always in registers), if the frontier is not empty.
    pub fn tail_entry(&self) -> Option<u32> {
        if self.regs.t > self.regs.h {
            Some(View { r: &self.regs, q: &[RamQ::default(); 2] }.tail())
        } else {
            None
        }
    }

    /// Phase B: the next registers were computed with the plan; committing copies them.
    #[inline]
    pub fn next<'w>(&self, w: &'w Wires) -> &'w FcRegs {
        &w.fc.regs
    }
    #[inline]
    pub fn commit(&mut self, n: &FcRegs) {
        self.regs.copy_from(n);
    }
}

/// Window, tail buffer and RAM bookkeeping for one cycle's effect.
#[inline(always)]
fn apply(r: &FcRegs, q: &[RamQ; 2], ex: &Effect, cfg: &FrontierConfig, n: &mut FcRegs, ports: &mut RamPorts) {
    let wcap = cfg.head_window;
    if ex.clear {
        n.h = r.t;
        n.rf = r.t;
        n.wp = r.t;
        n.wv = 0;
        n.tl = 0;
    } else {
        let mut qd = [q[0].data, q[1].data];
        let land_lo = r.h + r.wv as u64;
        let land_hi = r.rf;
        for &(pos, e) in &ex.mods[..ex.nm] {
            if pos < land_lo {
                n.win[((r.wh + (pos - r.h) as u32) & RMASK) as usize] = e;
            } else if pos < land_hi {
                qd[(pos & 1) as usize] = e;
            } else if pos >= r.wp {
                n.tb[((r.th + (pos - r.wp) as u32) & RMASK) as usize] = e;
            } else {
                // An entry read from the RAM for a REF: write the new flag back.
                ports.wr[(pos & 1) as usize] = Some((pos, e));
            }
        }
        let nh = r.h + ex.pops;
        let dw = (ex.pops.min(r.wv as u64)) as u32;
        n.wh = (r.wh + dw) & RMASK;
        n.wv = r.wv - dw;
        for pos in land_lo..land_hi {
            if pos >= nh {
                n.win[((n.wh + n.wv) & RMASK) as usize] = qd[(pos & 1) as usize];
                n.wv += 1;
            }
        }
        n.h = nh;
        if nh > r.wp {
            // Pops reached into the tail buffer (a short frontier, all in registers).
            let d = (nh - r.wp) as u32;
            n.th = (r.th + d) & RMASK;
            n.tl = r.tl - d;
            n.wp = nh;
        }
        n.rf = r.rf.max(nh);
        if n.rf == n.wp {
            // Nothing in the RAM: the window takes entries straight from the tail buffer.
            while n.wv < wcap && n.tl > 0 {
                n.win[((n.wh + n.wv) & RMASK) as usize] = n.tb[n.th as usize];
                n.wv += 1;
                n.th = (n.th + 1) & RMASK;
                n.tl -= 1;
                n.wp += 1;
            }
            n.rf = n.wp;
        }
    }
    for &e in &ex.push[..ex.np] {
        n.tb[((n.th + n.tl) & RMASK) as usize] = e;
        n.tl += 1;
    }
    n.t = r.t + ex.np as u64;
    // Write-back: the tail buffer keeps `tail_keep` entries; the rest go to the RAM, two a cycle at most
    // (consecutive positions, so one per bank), after the REF flag writes. Not while the window could
    // still take them directly.
    if !(n.rf == n.wp && n.wv < wcap) {
        for _ in 0..2 {
            let b = (n.wp & 1) as usize;
            if n.tl > cfg.tail_keep && ports.wr[b].is_none() {
                ports.wr[b] = Some((n.wp, n.tb[n.th as usize]));
                n.th = (n.th + 1) & RMASK;
                n.tl -= 1;
                n.wp += 1;
            } else {
                break;
            }
        }
    }
}

/// RAM reads for the next cycle: first a REF's target (read a cycle ahead, from the next state), then
/// window refills in order, one per free bank.
fn reads(n: &mut FcRegs, ports: &mut RamPorts, next_cmd: Option<&Cmd>, wcap: u32) {
    if let Some(c) = next_cmd {
        if c.op == Op::Ref {
            let len = n.t - n.h;
            if n.wv as u64 >= len.min(3) {
                if let Some(k) = ref_k(c.d, len) {
                    let p = n.h + k;
                    if p >= n.rf && p < n.wp {
                        ports.rd[(p & 1) as usize] = Some(p);
                    }
                    if c.flags & cmdflag::KILL_LEFT != 0 && p > n.rf && p - 1 < n.wp {
                        ports.rd[((p - 1) & 1) as usize] = Some(p - 1);
                    }
                }
            }
        }
    }
    let mut pos = n.rf;
    while pos < n.wp && pos - n.h < wcap as u64 && pos - n.rf < 2 {
        let b = (pos & 1) as usize;
        match ports.rd[b] {
            None => ports.rd[b] = Some(pos),
            Some(p) if p == pos => {}
            _ => break,
        }
        pos += 1;
    }
    n.rf = pos;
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

    #[test]
    fn ram_read_latency_and_collision_bypass() {
        let mut ram = FrontierRam::new(16);
        // Write positions 4 (bank 0) and 5 (bank 1).
        ram.commit(&RamPorts { rd: [None, None], wr: [Some((4, 40)), Some((5, 50))] });
        assert!(!ram.q[0].valid && !ram.q[1].valid);
        // Read both: data appears after the edge.
        ram.commit(&RamPorts { rd: [Some(4), Some(5)], wr: [None, None] });
        assert_eq!((ram.q[0].data, ram.q[1].data, ram.q[0].pos), (40, 50, 4));
        // Read and write the same address in one cycle: READ_FIRST plus bypass = the new data.
        ram.commit(&RamPorts { rd: [Some(4), None], wr: [Some((4, 41 | DEAD)), None] });
        assert_eq!(ram.q[0], RamQ { valid: true, pos: 4, data: 41 | DEAD, bypass: true });
        assert!(!ram.q[1].valid);
        // Positions 16 apart share an address (depth 16).
        ram.commit(&RamPorts { rd: [Some(20), None], wr: [None, None] });
        assert_eq!((ram.q[0].data, ram.q[0].pos, ram.q[0].bypass), (41 | DEAD, 20, false));
    }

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

    #[test]
    fn apply_keeps_window_and_tail_buffer_contiguous() {
        // A frontier of 20 entries: window 0..4, RAM 4..14, tail buffer 14..20; pop 2, push 1.
        let cfg = FrontierConfig { depth: 64, head_window: 4, tail_buffer: 8, tail_keep: 2, max_skip: 4 };
        let mut r = FcRegs { h: 0, t: 20, rf: 4, wp: 14, wv: 4, tl: 6, live: 20, ..Default::default() };
        for i in 0..4 {
            r.win[i] = i as u32;
        }
        for i in 0..6 {
            r.tb[i] = 14 + i as u32;
        }
        let mut ex = Effect { pops: 2, ..Default::default() };
        ex.push(100);
        let mut n = r;
        let mut ports = RamPorts::default();
        apply(&r, &[RamQ::default(); 2], &ex, &cfg, &mut n, &mut ports);
        assert_eq!((n.h, n.t, n.wv, n.rf), (2, 21, 2, 4));
        assert_eq!((n.win[n.wh as usize], n.win[(n.wh as usize + 1) & 15]), (2, 3));
        // Drain: tail buffer 7 > keep 2, two a cycle.
        assert_eq!(ports.wr, [Some((14, 14)), Some((15, 15))]);
        assert_eq!((n.wp, n.tl), (16, 5));
        reads(&mut n, &mut ports, None, cfg.head_window);
        assert_eq!(ports.rd, [Some(4), Some(5)]);
        assert_eq!(n.rf, 6);
    }
}
