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
        let mut n = CtlNext {
            count: !self.halted(),
            err: None,
            done: false,
            idle: self.idle,
            charged: self.charged,
            inc: PerfInc::default(),
        };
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
                        && i.vtx_fifo_count == 0;
                }
            }
        }
        n.inc = PerfInc::of(i);
        n
    }

    /// The clock edge (in place: the counters are many, the increments few).
    #[inline(always)]
    pub fn commit(&mut self, n: CtlNext) {
        if !n.count {
            return;
        }
        let (p, d) = (&mut self.perf, &n.inc);
        p.cycles += 1;
        match d.slot {
            Slot::Command => p.commands += 1,
            Slot::InputStarvation => p.stall_input_starvation += 1,
            Slot::OutputBackpressure => p.stall_output_backpressure += 1,
            Slot::FrontierHazard => p.stall_frontier_hazard += 1,
            Slot::ImplicitStep => p.stall_implicit_step += 1,
            Slot::VertexWait => p.stall_vertex_wait += 1,
            Slot::Other => p.stall_other += 1,
        }
        let steps = (d.rotations + d.compactions) as u64;
        if steps > 0 {
            p.rotations += d.rotations as u64;
            p.compactions += d.compactions as u64;
            p.implicit_steps += steps;
        }
        p.ref_ram_reads += d.ref_ram_read as u64;
        p.ref_ram_waits += d.ref_wait as u64;
        p.triangles += d.triangle as u64;
        p.suppressed += d.suppressed as u64;
        p.mem_requests += d.mem_request as u64;
        p.vertices += d.vertex as u64;
        p.vertex_wait_cycles += d.vertex_wait as u64;
        p.max_frontier = p.max_frontier.max(d.len_after_cmd);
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
    inc: PerfInc,
}

/// Which cycle counter a cycle goes to: `commands` or a stall cause.
#[derive(Clone, Copy, Debug, Default)]
enum Slot {
    Command,
    InputStarvation,
    OutputBackpressure,
    FrontierHazard,
    ImplicitStep,
    VertexWait,
    #[default]
    Other,
}

/// The performance counters' increments in a cycle.
#[derive(Clone, Copy, Debug, Default)]
struct PerfInc {
    slot: Slot,
    rotations: u8,
    compactions: u8,
    ref_ram_read: bool,
    ref_wait: bool,
    triangle: bool,
    suppressed: bool,
    mem_request: bool,
    vertex: bool,
    vertex_wait: bool,
    len_after_cmd: u64,
}

impl PerfInc {
    #[inline(always)]
    fn of(i: &CtlIn) -> PerfInc {
        let slot = match i.fc.stall {
            Stall::None => Slot::Command,
            Stall::InputStarvation => Slot::InputStarvation,
            // The output FIFO is full: the downstream's fault if it is not ready now, else the FIFO
            // filled while its head waited for vertex records.
            Stall::OutputBackpressure if i.out.vertex_wait || (i.inp.tri_ready && i.vertex_before_triangle) => {
                Slot::VertexWait
            }
            Stall::OutputBackpressure => Slot::OutputBackpressure,
            Stall::FrontierHazard => Slot::FrontierHazard,
            Stall::ImplicitStep => Slot::ImplicitStep,
            Stall::VertexWait => Slot::VertexWait,
            // After END only the drain is left: charge the downstream if it is the cause.
            Stall::Other if i.fc_ended && ((i.out.valid && !i.inp.tri_ready) || (i.vtx.valid && !i.inp.vtx_ready)) => {
                Slot::OutputBackpressure
            }
            Stall::Other => Slot::Other,
        };
        PerfInc {
            slot,
            rotations: i.fc.rotations,
            compactions: i.fc.compactions,
            ref_ram_read: i.fc.stall == Stall::None && i.fc.ref_ram,
            ref_wait: i.fc.ref_wait,
            triangle: i.asm.emit,
            suppressed: i.asm.suppress,
            mem_request: i.mem_req,
            vertex: i.vtx.fire,
            vertex_wait: i.out.vertex_wait,
            len_after_cmd: i.fc.len_after_cmd,
        }
    }
}
