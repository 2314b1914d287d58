//! The top level: stages, the two-phase clock, the error register, counters and the watchdog.
//!
//! Every cycle has three phases. (A) Each stage computes its combinational outputs from the current
//! registers of all stages and the inputs; nothing it reads is another stage's combinational output.
//! (B) Each stage computes its next registers from the current registers and phase A's outputs.
//! (C) All stages commit. Neither (A) nor (B) reads anything written in the same phase, so the order in
//! which stages are evaluated within a phase cannot change the result (see `clock_in_order`).

use crate::config::Config;
use crate::crc::CrcUnit;
use crate::decoder::{DecOut, Decoder};
use crate::fetch::{Fetch, MemReq, MemRsp, Memory, StreamId, WordFifo};
use crate::frontier::{CmdQueue, FcPlan, FrontierCtl, FrontierRam};
use crate::header::{HdrState, HeaderUnit};
use crate::output::{AsmOut, Assembly, OutPort, TriFifo, VertexChannel, VtxOut};
use crate::types::{Cycle, ErrorCode, ErrorInfo, Inputs, Outputs, Perf, Stall, Triangle, VertexRecord};

/// Phase A outputs: every wire between stages in one cycle.
#[derive(Clone, Copy, Debug)]
pub struct Wires {
    /// This cycle's inputs.
    pub inp: Inputs,
    /// FETCH: the memory request issued.
    pub fetch: Option<MemReq>,
    /// The memory response returned.
    pub mem: Option<MemRsp>,
    /// DEC's outputs.
    pub dec: DecOut,
    /// FC's plan: combinational outputs and next registers.
    pub fc: FcPlan,
    /// ASM's outputs.
    pub asm: AsmOut,
    /// The triangle port (output FIFO head).
    pub out: OutPort,
    /// The vertex port.
    pub vtx: VtxOut,
}

impl Wires {
    /// The wires before phase A: no transfers, the frontier controller's plan holding its registers.
    #[inline]
    fn hold(inp: Inputs, m: &Model) -> Wires {
        Wires {
            inp,
            fetch: None,
            mem: None,
            dec: DecOut::default(),
            fc: FcPlan::hold(&m.fc.regs),
            asm: AsmOut::default(),
            out: OutPort::default(),
            vtx: VtxOut::default(),
        }
    }
}

/// Error register, done flag, counters and watchdog.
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
    pub fn halted(&self) -> bool {
        self.done || self.err.code != ErrorCode::None
    }

    /// Phase B: the error register, done and watchdog decisions (the counters' next values are
    /// `current + increments from the wires`, applied in `commit`).
    #[inline(always)]
    fn next(&self, m: &Model, w: &Wires) -> CtlNext {
        let mut n = CtlNext { count: !self.halted(), err: None, done: false, idle: self.idle, charged: self.charged };
        if self.halted() {
            return n;
        }
        let progress = w.mem.is_some()
            || w.dec.push.is_some()
            || w.fc.stall == Stall::None
            || w.fc.rotations + w.fc.compactions > 0
            || w.asm.emit
            || w.asm.suppress
            || w.out.fire
            || w.vtx.record.is_some()
            || w.vtx.fire
            || (m.crc.v_complete && m.crc.zeros_left > 0)
            || !matches!(m.hdr.state, HdrState::Collect | HdrState::Ok(_));
        n.idle = if progress { 0 } else { self.idle + 1 };
        // Cycles the environment holds the decoder (downstream back-pressure, a busy memory) are not
        // charged against the cycle budget.
        let pressured = (w.out.valid & !w.inp.tri_ready) | (w.vtx.valid & !w.inp.vtx_ready) | !w.inp.mem_ready;
        if !pressured {
            n.charged += 1;
        }
        let cyc = m.cycle;
        let set = |code: ErrorCode, command: u64, bit: u64, detail: u64| {
            Some(ErrorInfo { code, cycle: cyc, command, bit, detail })
        };
        // Sources in priority order (at most one can be new in a cycle but the order is fixed anyway).
        if let HdrState::Bad(code, detail) = m.hdr.state {
            n.err = set(code, 0, 0, detail);
        } else if let Some((code, cmd, bit, d)) = w.fc.error {
            n.err = set(code, cmd, bit, d);
        } else if n.idle > m.cfg.watchdog_idle_cycles || n.charged > m.budget() {
            n.err = set(ErrorCode::Watchdog, m.fc.regs.cmds, m.dec.pos, n.charged);
        } else if m.fc.regs.ended {
            if let (Some(h), Some(crc)) = (m.hdr.checked(), m.crc.result(m)) {
                if crc != m.crc.stored() {
                    n.err = set(
                        ErrorCode::Integrity,
                        m.fc.regs.cmds,
                        m.dec.pos,
                        ((crc as u64) << 32) | m.crc.stored() as u64,
                    );
                } else {
                    // done: END retired, CRC good, every triangle and vertex record delivered.
                    n.done = m.asm.slot.is_none()
                        && m.ofifo.is_empty()
                        && !w.asm.emit
                        && m.vtx.delivered == h.vertex_count as u64
                        && m.vtx.fifo_len() == 0;
                }
            }
        }
        n
    }

    #[inline(always)]
    fn commit(&mut self, n: CtlNext, m_ended: bool, vbt: bool, w: &Wires) {
        if !n.count {
            return;
        }
        let p = &mut self.perf;
        p.cycles += 1;
        match w.fc.stall {
            Stall::None => p.commands += 1,
            Stall::InputStarvation => p.stall_input_starvation += 1,
            // The output FIFO is full: the downstream's fault if it is not ready now, else the FIFO
            // filled while its head waited for vertex records.
            Stall::OutputBackpressure if w.out.vertex_wait || (w.inp.tri_ready && vbt) => p.stall_vertex_wait += 1,
            Stall::OutputBackpressure => p.stall_output_backpressure += 1,
            Stall::FrontierHazard => p.stall_frontier_hazard += 1,
            Stall::ImplicitStep => p.stall_implicit_step += 1,
            Stall::VertexWait => p.stall_vertex_wait += 1,
            Stall::Other => {
                // After END only the drain is left: charge the downstream if it is the cause.
                if m_ended && ((w.out.valid && !w.inp.tri_ready) || (w.vtx.valid && !w.inp.vtx_ready)) {
                    p.stall_output_backpressure += 1
                } else {
                    p.stall_other += 1
                }
            }
        }
        let steps = (w.fc.rotations + w.fc.compactions) as u64;
        if steps > 0 {
            p.rotations += w.fc.rotations as u64;
            p.compactions += w.fc.compactions as u64;
            p.implicit_steps += steps;
        }
        p.ref_ram_reads += (w.fc.stall == Stall::None && w.fc.ref_ram) as u64;
        p.ref_ram_waits += w.fc.ref_wait as u64;
        p.triangles += w.asm.emit as u64;
        p.suppressed += w.asm.suppress as u64;
        p.mem_requests += w.fetch.is_some() as u64;
        p.vertices += w.vtx.fire as u64;
        p.vertex_wait_cycles += w.out.vertex_wait as u64;
        p.max_frontier = p.max_frontier.max(w.fc.len_after_cmd);
        self.idle = n.idle;
        self.charged = n.charged;
        if let Some(e) = n.err {
            self.err = e;
        }
        self.done = n.done;
    }
}

/// Control's next-state decisions.
#[derive(Clone, Copy, Debug)]
pub struct CtlNext {
    count: bool,
    err: Option<ErrorInfo>,
    done: bool,
    idle: u64,
    charged: u64,
}

/// The cycle model of the decoder, with its memory holding one stream.
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) cfg: Config,
    /// The memory image: the stream, at address 0 (its length is the DMA descriptor's length).
    pub(crate) image: Vec<u8>,
    pub(crate) cycle: Cycle,
    pub(crate) mem: Memory,
    pub(crate) fetch: Fetch,
    pub(crate) hdr: HeaderUnit,
    pub(crate) crc: CrcUnit,
    pub(crate) cfifo: WordFifo,
    pub(crate) vfifo: WordFifo,
    pub(crate) dec: Decoder,
    pub(crate) cmdq: CmdQueue,
    pub(crate) fc: FrontierCtl,
    pub(crate) fram: FrontierRam,
    pub(crate) asm: Assembly,
    pub(crate) ofifo: TriFifo,
    pub(crate) vtx: VertexChannel,
    pub(crate) ctl: Control,
    /// Scratch for the wires of [`Model::run`]'s cycles, kept between cycles so that the frontier
    /// controller's next-state buffer need not be refilled: after each clock edge it equals the
    /// registers (the edge copies it into them). Not state: any other way of clocking drops it.
    pub(crate) scratch: Option<Box<Wires>>,
}

/// The stages, for evaluation-order experiments (`clock_in_order`).
pub const STAGES: [&str; 12] =
    ["mem", "fetch", "hdr", "crc", "cfifo", "vfifo", "dec", "cmdq", "fc", "asm", "out", "vtx"];

impl Model {
    /// A model in its reset state. The configuration must be valid ([`Config::validate`]).
    pub fn new(cfg: &Config, stream: &[u8]) -> Result<Model, crate::config::ConfigError> {
        cfg.validate()?;
        let c = cfg.clone();
        Ok(Model {
            mem: Memory::new(c.mem.read_latency),
            fetch: Fetch::reset(c.mem.word_bytes),
            hdr: HeaderUnit::default(),
            crc: CrcUnit::default(),
            cfifo: WordFifo::new(c.cmd_fifo_words, StreamId::Command),
            vfifo: WordFifo::new(c.vtx_fifo_words, StreamId::Vertex),
            dec: Decoder::default(),
            cmdq: CmdQueue::default(),
            fc: FrontierCtl::default(),
            fram: FrontierRam::new(c.frontier.depth),
            asm: Assembly::default(),
            ofifo: TriFifo::new(c.out_fifo),
            vtx: VertexChannel::new(c.vtx_out_fifo),
            ctl: Control::default(),
            scratch: None,
            cycle: Cycle(0),
            image: stream.to_vec(),
            cfg: c,
        })
    }

    /// The configuration the model was built with.
    pub fn config(&self) -> &Config {
        &self.cfg
    }
    /// The number of the next cycle (cycles clocked since reset).
    pub fn cycle(&self) -> Cycle {
        self.cycle
    }
    /// `done` (registered): the stream decoded, checked and delivered.
    pub fn done(&self) -> bool {
        self.ctl.done
    }
    /// The error register, if set.
    pub fn error(&self) -> Option<ErrorInfo> {
        if self.ctl.err.code == ErrorCode::None {
            None
        } else {
            Some(self.ctl.err)
        }
    }
    /// The performance counters so far.
    pub fn perf(&self) -> &Perf {
        &self.ctl.perf
    }
    /// The watchdog's cycle budget, derived from the header (or the header fetch alone before it).
    pub fn budget(&self) -> u64 {
        match self.hdr.checked() {
            Some(h) => h.budget,
            None => 4096 + (self.cfg.mem.read_latency as u64 + 4) * (96 / self.cfg.mem.word_bytes as u64 + 4),
        }
    }

    fn reset(&mut self) {
        let fresh = Model::new(&self.cfg, &[]).expect("validated config");
        let image = std::mem::take(&mut self.image);
        *self = fresh;
        self.image = image;
    }

    pub(crate) fn comb_for_probe(&self, inp: Inputs) -> Wires {
        let mut w = Wires::hold(inp, self);
        self.comb(&mut w);
        w
    }

    /// Phase A, fixed order, into `w` (built by [`Wires::hold`]): every stage writes its outputs in
    /// place.
    #[inline]
    fn comb(&self, w: &mut Wires) {
        let inp = w.inp;
        w.fetch = self.fetch.comb(self).filter(|_| inp.mem_ready);
        w.mem = self.mem.comb(self);
        w.dec = DecOut::default();
        self.dec.comb_into(self, &mut w.dec);
        self.fc.comb_into(self, &mut w.fc);
        w.asm = self.asm.comb(self);
        w.out = self.ofifo.comb(self, &inp);
        w.vtx = self.vtx.comb(self, &inp);
    }

    /// Phases B and C.
    #[inline]
    fn update(&mut self, w: &Wires) {
        let ended = self.fc.regs.ended;
        let mem = self.mem.next(w);
        let fetch = self.fetch.next(self, w);
        let hdr = self.hdr.next(self, w);
        let crc = self.crc.next(self, w);
        let dec = self.dec.next(self, w);
        let fc = self.fc.next(w);
        let asm = self.asm.next(self, w);
        let out = self.ofifo.next(&self.asm, w);
        let vtx = self.vtx.next(self, w);
        let ctl = self.ctl.next(self, w);
        self.mem.commit(mem);
        self.fetch.commit(fetch);
        if let Some(h) = hdr {
            self.hdr = h;
        }
        if let Some(c) = crc {
            self.crc = c;
        }
        self.cfifo.commit_push(w.mem.as_ref(), w.dec.take);
        self.vfifo.commit_push(w.mem.as_ref(), w.vtx.take);
        self.dec.commit(dec);
        self.cmdq.commit_push(w.dec.push.as_ref(), w.fc.pop_cmd);
        self.fc.commit(fc);
        self.fram.commit(&w.fc.ports);
        self.ofifo.commit(out);
        self.asm.commit(asm);
        self.vtx.commit(vtx);
        self.ctl.commit(ctl, ended, self.cfg.vertex_before_triangle, w);
        self.cycle.0 += 1;
    }

    /// The cycle's transfers at the ports (before the clock edge: they read the registers that drive
    /// them); `done` and `error` are filled in after the edge by [`Model::registered`].
    #[inline]
    fn transfers(&self, w: &Wires) -> Outputs {
        Outputs {
            tri: if w.out.fire { self.ofifo.front() } else { None },
            vtx: if w.vtx.fire { self.vtx.front() } else { None },
            suppressed: self.asm.suppressed(&w.asm),
            retired: w.fc.retired,
            done: false,
            error: false,
        }
    }

    /// `done` and `error` after the clock edge.
    #[inline]
    fn registered(&self, mut o: Outputs) -> Outputs {
        o.done = self.ctl.done;
        o.error = self.ctl.err.code != ErrorCode::None;
        o
    }

    /// One clock cycle. The returned transfers happened in this cycle; `done` and `error` are the
    /// registers after its clock edge.
    #[inline(always)]
    pub fn clock(&mut self, inp: Inputs) -> Outputs {
        self.scratch = None;
        if inp.rst {
            self.reset();
            return Outputs::default();
        }
        let mut w = Wires::hold(inp, self);
        self.comb(&mut w);
        let o = self.transfers(&w);
        self.update(&w);
        self.registered(o)
    }

    /// One clock cycle, reporting every probe signal's value in this cycle (registers as they were
    /// during the cycle, wires as computed in it) to `sink` before the clock edge.
    pub fn clock_probed(&mut self, inp: Inputs, sink: &mut dyn FnMut(Cycle, &[u64])) -> Outputs {
        self.scratch = None;
        if inp.rst {
            self.reset();
            return Outputs::default();
        }
        let w = self.comb_for_probe(inp);
        let mut vals = Vec::with_capacity(crate::probe::signals().len());
        crate::probe::sample(self, &w, &mut vals);
        sink(self.cycle, &vals);
        let o = self.transfers(&w);
        self.update(&w);
        self.registered(o)
    }

    /// One clock cycle with the stages of phase A and of phase B evaluated in the given orders
    /// (permutations of `0..STAGES.len()`). For tests: the result must not depend on them.
    pub fn clock_in_order(&mut self, inp: Inputs, order_a: &[usize], order_b: &[usize]) -> Outputs {
        self.scratch = None;
        if inp.rst {
            self.reset();
            return Outputs::default();
        }
        let (mut fetch, mut mem, mut dec, mut fc, mut asm, mut out, mut vtx) =
            (None, None, None, None, None, None, None);
        for &s in order_a {
            match STAGES[s] {
                "fetch" => fetch = Some(if inp.mem_ready { self.fetch.comb(self) } else { None }),
                "mem" => mem = Some(self.mem.comb(self)),
                "dec" => dec = Some(self.dec.comb(self)),
                "fc" => fc = Some(self.fc.comb(self)),
                "asm" => asm = Some(self.asm.comb(self)),
                "out" => out = Some(self.ofifo.comb(self, &inp)),
                "vtx" => vtx = Some(self.vtx.comb(self, &inp)),
                _ => {} // registered-output-only stages
            }
        }
        let w = Wires {
            inp,
            fetch: fetch.expect("order_a names every stage"),
            mem: mem.expect("order_a names every stage"),
            dec: dec.expect("order_a names every stage"),
            fc: fc.expect("order_a names every stage"),
            asm: asm.expect("order_a names every stage"),
            out: out.expect("order_a names every stage"),
            vtx: vtx.expect("order_a names every stage"),
        };
        let (mut n_mem, mut n_fetch, mut n_hdr, mut n_crc, mut n_cf, mut n_vf) = (None, None, None, None, None, None);
        let (mut n_dec, mut n_q, mut n_fc, mut n_asm, mut n_out, mut n_vtx) = (None, None, None, None, None, None);
        for &s in order_b {
            match STAGES[s] {
                "mem" => n_mem = Some(self.mem.next(&w)),
                "fetch" => n_fetch = Some(self.fetch.next(self, &w)),
                "hdr" => n_hdr = Some(self.hdr.next(self, &w)),
                "crc" => n_crc = Some(self.crc.next(self, &w)),
                "cfifo" => n_cf = Some(self.cfifo.next(&w, w.dec.take)),
                "vfifo" => n_vf = Some(self.vfifo.next(&w, w.vtx.take)),
                "dec" => n_dec = Some(self.dec.next(self, &w)),
                "cmdq" => n_q = Some(self.cmdq.next(&w)),
                "fc" => n_fc = Some(self.fc.next(&w)),
                "asm" => n_asm = Some(self.asm.next(self, &w)),
                "out" => n_out = Some(self.ofifo.next(&self.asm, &w)),
                "vtx" => n_vtx = Some(self.vtx.next(self, &w)),
                _ => unreachable!(),
            }
        }
        let ctl = self.ctl.next(self, &w);
        let ended = self.fc.regs.ended;
        let o = self.transfers(&w);
        let e = "order_b names every stage";
        self.mem.commit(n_mem.expect(e));
        self.fetch.commit(n_fetch.expect(e));
        if let Some(h) = n_hdr.expect(e) {
            self.hdr = h;
        }
        if let Some(c) = n_crc.expect(e) {
            self.crc = c;
        }
        self.cfifo.commit(n_cf.expect(e));
        self.vfifo.commit(n_vf.expect(e));
        self.dec.commit(n_dec.expect(e));
        self.cmdq.commit(n_q.expect(e));
        self.fc.commit(n_fc.expect(e));
        self.fram.commit(&w.fc.ports);
        self.ofifo.commit(n_out.expect(e));
        self.asm.commit(n_asm.expect(e));
        self.vtx.commit(n_vtx.expect(e));
        self.ctl.commit(ctl, ended, self.cfg.vertex_before_triangle, &w);
        self.cycle.0 += 1;
        self.registered(o)
    }

    /// Runs to `done` or `error` (the watchdog bounds the run) with the downstream's readiness from
    /// `ready(cycle) -> (tri_ready, vtx_ready)`, collecting the outputs when `collect` is set.
    pub fn run(&mut self, ready: impl FnMut(Cycle) -> (bool, bool), collect: bool) -> RunResult {
        self.run_until(ready, collect, u64::MAX)
    }

    /// [`Model::run`] that also returns when the cycle counter reaches `stop` (neither done nor
    /// error then): a caller runs a long simulation in slices, to show progress or to give up after a
    /// number of cycles. The slices of a run add up to the same cycles and outputs as one `run`.
    pub fn run_until(&mut self, mut ready: impl FnMut(Cycle) -> (bool, bool), collect: bool, stop: u64) -> RunResult {
        let mut res = RunResult::default();
        while self.cycle.0 < stop && !self.ctl.halted() {
            // `clock` without the port record when the transfers are not collected.
            let (tri_ready, vtx_ready) = ready(self.cycle);
            let inp = Inputs { rst: false, tri_ready, vtx_ready, mem_ready: true };
            let mut w = match self.scratch.take() {
                Some(mut w) => {
                    w.inp = inp;
                    w.fc.rearm();
                    w
                }
                None => Box::new(Wires::hold(inp, self)),
            };
            self.comb(&mut w);
            if collect {
                let o = self.transfers(&w);
                if let Some(t) = o.tri {
                    res.triangles.push(t);
                }
                if let Some(t) = o.suppressed {
                    res.suppressed.push(t);
                }
                if let Some(v) = o.vtx {
                    res.vertices.push(v);
                }
            }
            self.update(&w);
            self.scratch = Some(w);
        }
        res.perf = self.ctl.perf;
        res.error = self.error();
        res.done = self.ctl.done;
        res
    }
}

/// What a run produced.
#[derive(Clone, Debug, Default)]
pub struct RunResult {
    /// The performance counters at the end.
    pub perf: Perf,
    /// The error register, if set.
    pub error: Option<ErrorInfo>,
    /// The run ended with `done`.
    pub done: bool,
    /// Triangles emitted, in order (when collected).
    pub triangles: Vec<Triangle>,
    /// Deleted faces dropped by the status-bit filter (when collected).
    pub suppressed: Vec<Triangle>,
    /// Vertex records delivered, in order (when collected).
    pub vertices: Vec<VertexRecord>,
}

/// Decodes a stream on a model with configuration `cfg` and an always-ready downstream.
pub fn simulate(cfg: &Config, stream: &[u8], collect: bool) -> Result<RunResult, crate::config::ConfigError> {
    let mut m = Model::new(cfg, stream)?;
    Ok(m.run(|_| (true, true), collect))
}
