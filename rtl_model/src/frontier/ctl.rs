//! FC: the frontier controller (execute stage X): its registers, its plan (combinational outputs and
//! next state) and phase A, which runs the command (`exec`), the implicit steps and the
//! bookkeeping (`bookkeeping`). See docs/rtl.md section 3, "FC".

mod bookkeeping;
mod exec;
mod regs;
mod view;

pub use exec::ref_k;
pub use regs::FcRegs;

use crate::ports::{FcIn, FcOut, RamPorts, RamQ, DEAD};
use crate::types::{Op, Stall};
use bookkeeping::{apply, reads};
use exec::{skip, Exec, Halt};
use view::{Effect, View};

/// FC: the frontier controller (execute stage X).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrontierCtl {
    /// The controller's registers.
    pub regs: FcRegs,
}

/// The execute stage's combinational outputs and next registers, computed together in phase A.
#[derive(Clone, Copy, Debug)]
pub struct FcPlan {
    /// The next registers.
    pub regs: FcRegs,
    /// The outputs.
    pub out: FcOut,
}

impl FcPlan {
    /// [`FcPlan::hold`] for a plan whose next registers already equal the registers.
    #[inline]
    pub fn rearm(&mut self) {
        // Field by field: a whole-struct store of the constant becomes a call to memcpy.
        let o = &mut self.out;
        o.ports = RamPorts::default();
        o.pop_cmd = false;
        o.retired = None;
        o.tri = None;
        o.stall = Stall::Other;
        o.error = None;
        o.rotations = 0;
        o.compactions = 0;
        o.ref_ram = false;
        o.ref_wait = false;
        o.len_after_cmd = 0;
    }

    /// The plan of a cycle in which nothing happens: the registers hold.
    #[inline]
    pub fn hold(r: &FcRegs) -> FcPlan {
        FcPlan { regs: *r, out: FcOut::IDLE }
    }
}

impl FrontierCtl {
    /// Phase A into a fresh plan (see [`FrontierCtl::comb_into`]).
    #[inline]
    pub fn comb(&self, i: &FcIn) -> FcPlan {
        let mut plan = FcPlan::hold(&self.regs);
        self.comb_into(i, &mut plan);
        plan
    }

    /// Phase A, computed into `plan`, which must hold [`FcPlan::hold`] of the current registers (the
    /// model builds the wires in place: no copy of the plan).
    pub fn comb_into(&self, i: &FcIn, plan: &mut FcPlan) {
        let r = &self.regs;
        let Some(h) = i.hdr else {
            return;
        };
        if i.halted || r.ended {
            return;
        }
        let cfg = i.cfg;
        let v = View { r, q: i.ram_q };
        let tb_free = cfg.tail_buffer - r.tl;
        let asm_ready = i.asm_ready;
        let FcPlan { regs: nr, out: o } = plan;

        let mut ex = Effect::default();
        let mut retired = false;
        let head_dead = if r.live > 0 { v.at(r.h).map(|e| e & DEAD != 0) } else { Some(false) };
        match head_dead {
            None => o.stall = Stall::FrontierHazard,
            Some(true) => {
                if tb_free >= 1 {
                    skip(&v, &mut ex, v.tail() & DEAD != 0, r.live, cfg.max_skip);
                    o.stall = Stall::ImplicitStep;
                } else {
                    o.stall = Stall::FrontierHazard;
                }
            }
            Some(false) => match i.cmd {
                None => o.stall = Stall::InputStarvation,
                Some(c) => match (Exec { v: &v, c, h, asm_ready, tb_free }).run(&mut ex, &mut o.ref_wait) {
                    Err(Halt::Stall(s)) => o.stall = s,
                    Err(Halt::Fault(code, d)) => {
                        o.error = Some((code, c.index, c.bit, d));
                        o.stall = Stall::Other;
                        return;
                    }
                    Ok(x) => {
                        retired = true;
                        o.stall = Stall::None;
                        o.pop_cmd = true;
                        o.retired = Some((c.index, c.op));
                        o.tri = x.tri;
                        o.ref_ram = x.ref_ram;
                        nr.cmds += 1;
                        nr.nv = x.nv;
                        nr.live = x.live;
                        if x.tri.is_some() {
                            nr.tris += 1;
                        }
                        if x.start {
                            nr.comps += 1;
                        }
                        nr.ended = x.ended;
                        o.len_after_cmd = if ex.clear { ex.np as u64 } else { r.t - r.h + ex.np as u64 - ex.pops };
                        if !x.start && !x.ended {
                            let td =
                                if ex.np > 0 { x.tail_dead } else { v.tail() & DEAD != 0 && c.op != Op::CloseLeft };
                            skip(&v, &mut ex, td, x.live, cfg.max_skip);
                        }
                    }
                },
            },
        }
        o.rotations = ex.rot;
        o.compactions = ex.comp;
        apply(r, i.ram_q, &ex, cfg, nr, &mut o.ports);
        let next_cmd = if retired { i.cmd_next } else { i.cmd };
        reads(nr, &mut o.ports, next_cmd, cfg.head_window);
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
    pub fn next<'p>(&self, plan: &'p FcPlan) -> &'p FcRegs {
        &plan.regs
    }
    /// The clock edge: the registers take the plan's next values.
    #[inline]
    pub fn commit(&mut self, n: &FcRegs) {
        self.regs.copy_from(n);
    }
}
