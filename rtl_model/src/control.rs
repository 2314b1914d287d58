//! CTL: the error register, the done flag, the performance counters and the watchdog.

use crate::ports::{CtlIn, CtlOut};
use crate::types::{ErrorCode, ErrorInfo, Perf, Stall};

/// CTL's registers: the error register, done, counters and watchdog.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Control {
    /// The sticky error register.
    pub err: ErrorInfo,
    /// `done`: the stream decoded, checked and delivered.
    pub done: bool,
    /// The performance counters.
    pub perf: Perf,
    /// Cycles since the last progress anywhere.
    pub idle: u64,
    /// Cycles charged against the watchdog budget (all but those the downstream or the memory stalls).
    pub charged: u64,
}

impl Control {
    /// `done` or an error: everything halts.
    #[inline]
    pub fn halted(&self) -> bool {
        self.done || self.err.code != ErrorCode::None
    }

    /// The outputs.
    #[inline]
    pub fn out(&self) -> CtlOut {
        CtlOut { halted: self.halted(), done: self.done, error: self.err.code != ErrorCode::None }
    }

    /// Phase B: the next registers (error register, done, watchdog) and the counters' increments;
    /// once halted everything holds.
    #[inline(always)]
    pub fn next(&self, i: &CtlIn) -> CtlNext {
        let mut n = CtlNext { count: !self.halted(), err: None, done: false, idle: self.idle, charged: self.charged };
        if self.halted() {
            return n;
        }
        let progress = i.mem_rsp
            || i.dec.push.is_some()
            || i.fc.stall == Stall::None
            || i.fc.rotations + i.fc.compactions > 0
            || i.asm.emit
            || i.asm.suppress
            || i.out.fire
            || i.vtx.record.is_some()
            || i.vtx.fire
            || i.crc.zero_feed
            || i.hdr.active;
        n.idle = if progress { 0 } else { self.idle + 1 };
        // Cycles the environment holds the decoder (downstream back-pressure, a busy memory) are not
        // charged against the cycle budget.
        let pressured = (i.out.valid & !i.inp.tri_ready) | (i.vtx.valid & !i.inp.vtx_ready) | !i.inp.mem_ready;
        if !pressured {
            n.charged += 1;
        }
        let set = |code: ErrorCode, command: u64, bit: u64, detail: u64| {
            Some(ErrorInfo { code, cycle: i.cycle, command, bit, detail })
        };
        // Sources in priority order (at most one can be new in a cycle but the order is fixed anyway).
        if let Some((code, detail)) = i.hdr.error {
            n.err = set(code, 0, 0, detail);
        } else if let Some((code, cmd, bit, d)) = i.fc.error {
            n.err = set(code, cmd, bit, d);
        } else if let Some((code, d)) = i.vtx.error {
            n.err = set(code, i.fc_cmds, i.dec_pos, d);
        } else if n.idle > i.watchdog_idle_cycles || n.charged > i.budget {
            n.err = set(ErrorCode::Watchdog, i.fc_cmds, i.dec_pos, n.charged);
        } else if i.fc_ended {
            if let (Some(h), Some(crc)) = (i.hdr.hdr, i.crc.result) {
                if crc != i.crc.stored {
                    let detail = ((crc as u64) << 32) | i.crc.stored as u64;
                    n.err = set(ErrorCode::Integrity, i.fc_cmds, i.dec_pos, detail);
                } else {
                    // done: END retired, CRC good, every triangle and vertex record delivered.
                    n.done = i.asm_empty
                        && i.ofifo_empty
                        && !i.asm.emit
                        && i.vtx_delivered == h.vertex_count as u64
                        && i.vtx_fifo_count == 0
                        && !i.vtx.busy;
                }
            }
        }
        n
    }

    /// The clock edge: the registers take `n`; the counters add this cycle's increments, read from
    /// the same inputs `n` was computed from (`current + increments`: no copy of the counters).
    #[inline(always)]
    pub fn commit(&mut self, n: CtlNext, i: &CtlIn) {
        if !n.count {
            return;
        }
        count(&mut self.perf, i);
        self.idle = n.idle;
        self.charged = n.charged;
        if let Some(e) = n.err {
            self.err = e;
        }
        self.done = n.done;
    }
}

/// CTL's next state: the registers' next values and the counters' increments.
#[derive(Clone, Copy, Debug)]
pub struct CtlNext {
    count: bool,
    err: Option<ErrorInfo>,
    done: bool,
    idle: u64,
    charged: u64,
}

/// The performance counters' increments of a cycle.
#[inline(always)]
fn count(p: &mut Perf, i: &CtlIn) {
    p.cycles += 1;
    match i.fc.stall {
        Stall::None => p.commands += 1,
        Stall::InputStarvation => p.stall_input_starvation += 1,
        // The output FIFO is full: the downstream's fault if it is not ready now, else the FIFO
        // filled while its head waited for vertex records.
        Stall::OutputBackpressure if i.out.vertex_wait || (i.inp.tri_ready && i.vertex_before_triangle) => {
            p.stall_vertex_wait += 1
        }
        Stall::OutputBackpressure => p.stall_output_backpressure += 1,
        Stall::FrontierHazard => p.stall_frontier_hazard += 1,
        Stall::ImplicitStep => p.stall_implicit_step += 1,
        Stall::VertexWait => p.stall_vertex_wait += 1,
        Stall::Other => {
            // After END only the drain is left: charge the downstream if it is the cause.
            if i.fc_ended && ((i.out.valid && !i.inp.tri_ready) || (i.vtx.valid && !i.inp.vtx_ready)) {
                p.stall_output_backpressure += 1
            } else {
                p.stall_other += 1
            }
        }
    }
    let steps = (i.fc.rotations + i.fc.compactions) as u64;
    if steps > 0 {
        p.rotations += i.fc.rotations as u64;
        p.compactions += i.fc.compactions as u64;
        p.implicit_steps += steps;
    }
    p.ref_ram_reads += (i.fc.stall == Stall::None && i.fc.ref_ram) as u64;
    p.ref_ram_waits += i.fc.ref_wait as u64;
    p.triangles += i.asm.emit as u64;
    p.suppressed += i.asm.suppress as u64;
    p.mem_requests += i.mem_req as u64;
    p.vertices += i.vtx.fire as u64;
    p.vertex_wait_cycles += i.out.vertex_wait as u64;
    p.max_frontier = p.max_frontier.max(i.fc.len_after_cmd);
}
