//! The probe interface: every signal a waveform viewer shows, with its hierarchical name and width, and
//! its value in a cycle. The model does no I/O; the testbench turns samples into VCD.

use crate::header::HdrState;
use crate::model::{Model, Wires};
use crate::types::{Cycle, Inputs, Outputs};
use std::sync::OnceLock;

/// One probe signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signal {
    /// Hierarchical name, scopes separated by dots (`frontier.head`).
    pub name: &'static str,
    /// Width in bits (1 ..= 64).
    pub width: u8,
}

const BANK0: [&str; 8] = [
    "fram.b0.rd_en",
    "fram.b0.rd_addr",
    "fram.b0.wr_en",
    "fram.b0.wr_addr",
    "fram.b0.wr_data",
    "fram.b0.q_valid",
    "fram.b0.q",
    "fram.b0.bypass",
];
const BANK1: [&str; 8] = [
    "fram.b1.rd_en",
    "fram.b1.rd_addr",
    "fram.b1.wr_en",
    "fram.b1.wr_addr",
    "fram.b1.wr_data",
    "fram.b1.q_valid",
    "fram.b1.q",
    "fram.b1.bypass",
];

fn b(x: bool) -> u64 {
    x as u64
}

/// Visits every signal in a fixed order with its value: scope by scope, in pipeline order.
fn visit(m: &Model, w: &Wires, f: &mut impl FnMut(&'static str, u8, u64)) {
    visit_fetch(m, w, f);
    visit_decoder(m, w, f);
    visit_frontier(m, w, f);
    visit_output(m, w, f);
    visit_ctl(m, f);
}

/// Clock, top-level status, memory port, FETCH, HDR and CRC.
fn visit_fetch(m: &Model, w: &Wires, f: &mut impl FnMut(&'static str, u8, u64)) {
    f("clk.cycle", 64, m.cycle.0);
    f("top.done", 1, b(m.ctl.done));
    f("top.error", 1, b(m.ctl.err.code as u8 != 0));
    // memory port
    f("mem.req_valid", 1, b(w.fetch.req.is_some()));
    f("mem.req_ready", 1, b(w.inp.mem_ready));
    f("mem.req_stream", 2, w.fetch.req.map_or(0, |r| r.stream as u64));
    f("mem.req_addr", 32, w.fetch.req.map_or(0, |r| r.addr));
    f("mem.rsp_valid", 1, b(w.mem.rsp.is_some()));
    f("mem.rsp_stream", 2, w.mem.rsp.map_or(0, |r| r.stream as u64));
    f("mem.rsp_addr", 32, w.mem.rsp.map_or(0, |r| r.addr));
    f("mem.rsp_data_hi", 64, w.mem.rsp.map_or(0, |r| (r.data >> 64) as u64));
    f("mem.outstanding", 16, m.mem.in_flight() as u64);
    f("fetch.cmd_addr", 32, m.fetch.cmd_next);
    f("fetch.vtx_addr", 32, m.fetch.vtx_next);
    f("fetch.started", 1, b(m.fetch.started));
    // header and CRC
    let hs = match m.hdr.state {
        HdrState::Collect => 0,
        HdrState::Check => 1,
        HdrState::Ok(_) => 2,
        HdrState::Bad(..) => 3,
    };
    f("hdr.state", 2, hs);
    f("hdr.bytes", 8, m.hdr.got as u64);
    f("crc.v", 32, m.crc.v as u64);
    f("crc.c", 32, m.crc.c as u64);
    f("crc.zeros_left", 32, m.crc.zeros_left);
    f("crc.stored", 32, m.crc.stored as u64);
}

/// CFIFO, DEC and CMDQ.
fn visit_decoder(m: &Model, w: &Wires, f: &mut impl FnMut(&'static str, u8, u64)) {
    f("cfifo.count", 11, m.cfifo.len() as u64);
    f("cfifo.valid", 1, b(!m.cfifo.is_empty()));
    f("cfifo.pop", 1, b(w.dec.take && !m.cfifo.is_empty()));
    f("dec.buf_bits", 9, m.dec.buf.len() as u64);
    f("dec.bitpos", 40, m.dec.pos);
    f("dec.index", 32, m.dec.index);
    f("dec.valid", 1, b(w.dec.push.is_some()));
    f("dec.ready", 1, b(m.cmdq.len() < m.cfg.cmd_queue));
    f("dec.starved", 1, b(w.dec.starved));
    f("dec.opcode", 4, w.dec.push.map_or(0, |c| c.op as u64));
    f("dec.status", 1, w.dec.push.map_or(0, |c| b(c.status())));
    f("dec.len", 7, w.dec.push.map_or(0, |c| c.len as u64));
    f("dec.stopped", 1, b(m.dec.stopped));
    f("cmdq.count", 4, m.cmdq.len() as u64);
    let c0 = m.cmdq.get(0);
    f("cmdq.head_opcode", 4, c0.map_or(0, |c| c.op as u64));
    f("cmdq.head_index", 32, c0.map_or(0, |c| c.index));
}

/// FC, the frontier registers as the execute stage sees them, and FRAM's two banks.
fn visit_frontier(m: &Model, w: &Wires, f: &mut impl FnMut(&'static str, u8, u64)) {
    let r = &m.fc.regs;
    let pos_mask = m.cfg.frontier.depth as u64 - 1;
    f("fc.retire", 1, b(w.fc.out.retired.is_some()));
    f("fc.retire_opcode", 4, w.fc.out.retired.map_or(0, |x| x.1 as u64));
    f("fc.stall_cause", 3, w.fc.out.stall as u64);
    f("fc.steps", 5, (w.fc.out.rotations + w.fc.out.compactions) as u64);
    f("fc.rotate", 1, b(w.fc.out.rotations > 0));
    f("fc.compact", 5, w.fc.out.compactions as u64);
    f("fc.ref_wait", 1, b(w.fc.out.ref_wait));
    f("frontier.head", 24, r.h & pos_mask);
    f("frontier.tail", 24, r.t & pos_mask);
    f("frontier.len", 25, r.t - r.h);
    f("frontier.live", 25, r.live);
    f("frontier.next_vertex", 32, r.nv as u64);
    // F[0], F[1], F[2] and the tail as the execute stage sees them (window / landing read / tail buffer
    // mux); `_valid` low when the entry is only in the RAM.
    for (i, names) in [
        (0u64, ["frontier.f0", "frontier.f0_dead", "frontier.f0_valid"]),
        (1, ["frontier.f1", "frontier.f1_dead", "frontier.f1_valid"]),
        (2, ["frontier.f2", "frontier.f2_dead", "frontier.f2_valid"]),
    ] {
        let e = m.fc.view_entry(&m.fram.q, i);
        let v = e.unwrap_or(0) as u64;
        f(names[0], 31, v & 0x7fff_ffff);
        f(names[1], 1, v >> 31);
        f(names[2], 1, b(e.is_some()));
    }
    let t = m.fc.tail_entry().unwrap_or(0) as u64;
    f("frontier.ft", 31, t & 0x7fff_ffff);
    f("frontier.ft_dead", 1, t >> 31);
    f("frontier.win_count", 6, r.wv as u64);
    f("frontier.tb_count", 6, r.tl as u64);
    f("frontier.refill_ptr", 24, r.rf & pos_mask);
    f("frontier.wb_ptr", 24, r.wp & pos_mask);
    for (bank, nm) in [(0usize, &BANK0), (1, &BANK1)] {
        let p = &w.fc.out.ports;
        let q = &m.fram.q[bank];
        f(nm[0], 1, b(p.rd[bank].is_some()));
        f(nm[1], 24, p.rd[bank].map_or(0, |x| m.fram.addr(x) as u64));
        f(nm[2], 1, b(p.wr[bank].is_some()));
        f(nm[3], 24, p.wr[bank].map_or(0, |x| m.fram.addr(x.0) as u64));
        f(nm[4], 32, p.wr[bank].map_or(0, |x| x.1 as u64));
        f(nm[5], 1, b(q.valid));
        f(nm[6], 32, q.data as u64);
        f(nm[7], 1, b(q.bypass));
    }
}

/// ASM, OFIFO and the triangle port, VFIFO and the vertex port.
fn visit_output(m: &Model, w: &Wires, f: &mut impl FnMut(&'static str, u8, u64)) {
    f("asm.valid", 1, b(m.asm.slot.is_some()));
    f("asm.ready", 1, b(w.asm.ready));
    f("asm.deleted", 1, m.asm.slot.map_or(0, |t| b(t.deleted)));
    f("asm.suppress", 1, b(w.asm.suppress));
    f("ofifo.count", 11, m.ofifo.len() as u64);
    let head = m.ofifo.front().unwrap_or_default();
    f("out.valid", 1, b(w.out.valid));
    f("out.ready", 1, b(w.inp.tri_ready));
    f("out.vertex_wait", 1, b(w.out.vertex_wait));
    f("out.tri_v0", 32, head.v[0] as u64);
    f("out.tri_v1", 32, head.v[1] as u64);
    f("out.tri_v2", 32, head.v[2] as u64);
    f("vfifo.count", 11, m.vfifo.len() as u64);
    f("vtx.unpack_bits", 9, m.vtx.buf.len() as u64);
    f("vtx.produced", 32, m.vtx.produced as u64);
    f("vtx.valid", 1, b(w.vtx.valid));
    f("vtx.ready", 1, b(w.inp.vtx_ready));
    let vr = if w.vtx.fire { m.vtx.front().unwrap_or_default() } else { Default::default() };
    f("vtx.index", 32, vr.index as u64);
    f("vtx.x", 16, vr.q[0] as u64);
    f("vtx.y", 16, vr.q[1] as u64);
    f("vtx.z", 16, vr.q[2] as u64);
    f("vtx.colour", 16, vr.colour as u64);
}

/// CTL: the error register and counters.
fn visit_ctl(m: &Model, f: &mut impl FnMut(&'static str, u8, u64)) {
    f("err.code", 4, m.ctl.err.code as u64);
    f("err.cycle", 64, m.ctl.err.cycle.0);
    f("err.command", 32, m.ctl.err.command);
    f("err.detail", 64, m.ctl.err.detail);
    f("perf.commands", 32, m.ctl.perf.commands);
    f("perf.triangles", 32, m.ctl.perf.triangles);
    f("perf.suppressed", 32, m.ctl.perf.suppressed);
}

impl Model {
    /// One clock cycle, reporting every probe signal's value in this cycle (registers as they were
    /// during the cycle, wires as computed in it) to `sink` before the clock edge.
    pub fn clock_probed(&mut self, inp: Inputs, sink: &mut dyn FnMut(Cycle, &[u64])) -> Outputs {
        if self.reset_if(&inp) {
            return Outputs::default();
        }
        let mut w = Wires::hold(inp, self);
        let mut o = Outputs::default();
        // The sample buffer is kept between cycles (scratch, as `Model::scratch`).
        let mut vals = std::mem::take(&mut self.probe_buf);
        self.step(&mut w, |m, w| {
            sample(m, w, &mut vals);
            sink(m.cycle, &vals);
            o = m.transfers(w);
        });
        self.probe_buf = vals;
        self.registered(o)
    }
}

/// Every probe signal, in the order [`sample`] reports values.
pub fn signals() -> &'static [Signal] {
    static S: OnceLock<Vec<Signal>> = OnceLock::new();
    S.get_or_init(|| {
        let mut m = Model::new(&crate::config::Config::default(), &[]).expect("default config is valid");
        let mut w = Wires::hold(Inputs::default(), &m);
        let mut v = Vec::new();
        m.step(&mut w, |m, w| visit(m, w, &mut |name, width, _| v.push(Signal { name, width })));
        v
    })
}

/// The signals' values in the cycle whose wires are `w` (before its clock edge).
pub fn sample(m: &Model, w: &Wires, out: &mut Vec<u64>) {
    out.clear();
    visit(m, w, &mut |_, width, v| out.push(if width >= 64 { v } else { v & ((1u64 << width) - 1) }));
}
