//! FC: the frontier controller (execute stage X): its registers, its plan (combinational outputs and
//! next state) and phase A, which runs the command (`exec`), the implicit steps and the
//! bookkeeping (`bookkeeping`). See docs/rtl.md section 3, "FC".

mod bookkeeping;
mod exec;
mod view;

pub use exec::ref_k;

use super::ram::{RamPorts, RamQ};
use super::{DEAD, RING};
use crate::model::{Model, Wires};
use crate::types::{ErrorCode, Op, Stall, Triangle};
use bookkeeping::{apply, reads};
use exec::{skip, Exec, Halt};
use view::{Effect, View};

/// The frontier controller's registers. Positions are push numbers: F[i] is at position `h + i`.
/// `[h, h+wv)` head window, `[h+wv, rf)` refill reads landing this cycle (in the RAM read registers),
/// `[rf, wp)` RAM only, `[wp, t)` tail buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FcRegs {
    /// Head position: F[0] is at `h`.
    pub h: u64,
    /// Tail position + 1: F[n-1] is at `t - 1`, `n = t - h`.
    pub t: u64,
    /// Refill pointer: `[h+wv, rf)` are the refill reads landing this cycle.
    pub rf: u64,
    /// Write-back pointer: `[rf, wp)` are in the RAM only, `[wp, t)` in the tail buffer.
    pub wp: u64,
    /// Head window registers (a ring; F[0] at `wh`).
    pub win: [u32; RING as usize],
    /// Head window: ring index of F[0].
    pub wh: u32,
    /// Head window: valid entries.
    pub wv: u32,
    /// Tail buffer registers (a ring; the oldest entry, at position `wp`, at `th`).
    pub tb: [u32; RING as usize],
    /// Tail buffer: ring index of the oldest entry.
    pub th: u32,
    /// Tail buffer: valid entries.
    pub tl: u32,
    /// Entries whose edge is live.
    pub live: u64,
    /// next_vertex: the id the next NEW introduces.
    pub nv: u32,
    /// Triangles enumerated (for END's count check).
    pub tris: u64,
    /// Components started (for END's count check).
    pub comps: u64,
    /// Commands retired (for END's count check).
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

/// FC: the frontier controller (execute stage X).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrontierCtl {
    /// The controller's registers.
    pub regs: FcRegs,
}

/// The execute stage's combinational outputs and next state.
#[derive(Clone, Copy, Debug)]
pub struct FcPlan {
    /// The next registers.
    pub regs: FcRegs,
    /// The frontier RAM's port operations this cycle.
    pub ports: RamPorts,
    /// The command at the queue's head retires: pop it.
    pub pop_cmd: bool,
    /// Debug port: the command retired (index, opcode).
    pub retired: Option<(u64, Op)>,
    /// The face sent to the assembly register.
    pub tri: Option<Triangle>,
    /// The stall cause (`Stall::None` when a command retired).
    pub stall: Stall,
    /// (code, command index, bit, detail).
    pub error: Option<(ErrorCode, u64, u64, u64)>,
    /// Implicit steps that rotated a dead head to the tail this cycle.
    pub rotations: u8,
    /// Implicit steps that compacted a dead head away this cycle.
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

/// What a retired command does to the controller's counters, besides its [`Effect`].
struct ExecOut {
    /// The live-edge count after the command.
    live: u64,
    /// next_vertex after the command.
    nv: u32,
    /// The face sent to the assembly register.
    tri: Option<Triangle>,
    /// A START: a component begins.
    start: bool,
    /// END retired.
    ended: bool,
    /// Dead flag of the tail after the command.
    tail_dead: bool,
    /// A REF whose target (or killed neighbour) came from the RAM.
    ref_ram: bool,
}

impl FrontierCtl {
    /// Phase A into a fresh plan (see [`FrontierCtl::comb_into`]).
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
                Some(c) => match (Exec { v: &v, c, h, asm_ready, tb_free }).run(&mut ex, &mut plan.ref_wait) {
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
    /// The clock edge: the registers take the plan's next values.
    #[inline]
    pub fn commit(&mut self, n: &FcRegs) {
        self.regs.copy_from(n);
    }
}
