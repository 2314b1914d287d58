//! The top level: stages, the two-phase clock, the error register, counters and the watchdog.
//!
//! Every cycle has three phases. (A) Each stage computes its combinational outputs from the current
//! registers of all stages and the inputs; nothing it reads is another stage's combinational output.
//! (B) Each stage computes its next registers from the current registers and phase A's outputs.
//! (C) All stages commit. Neither (A) nor (B) reads anything written in the same phase, so the order in
//! which stages are evaluated within a phase cannot change the result (see `clock_in_order`).

use crate::config::Config;
pub use crate::control::{Control, CtlNext};
use crate::crc::CrcUnit;
use crate::decoder::Decoder;
use crate::fetch::{Fetch, Memory, StreamId, WordFifo};
use crate::frontier::{CmdQueue, FcPlan, FrontierCtl, FrontierRam};
use crate::header::HeaderUnit;
use crate::output::{Assembly, TriFifo, VertexChannel};
use crate::ports::{
    AsmEdgeIn, AsmIn, AsmOut, CmdqIn, CrcIn, CtlIn, DecIn, DecOut, FcIn, FetchEdgeIn, FetchIn, FetchOut, FifoIn, Hdr,
    HdrIn, HdrOut, MemEdgeIn, MemIn, MemOut, OfifoEdgeIn, OfifoIn, OutPort, VtxIn, VtxOut,
};
use crate::types::{Cycle, ErrorCode, ErrorInfo, Inputs, Outputs, Perf, Triangle, VertexRecord};

/// Phase A outputs: every wire between stages in one cycle.
#[derive(Clone, Copy, Debug)]
pub struct Wires {
    /// This cycle's inputs.
    pub inp: Inputs,
    /// FETCH: the memory request issued.
    pub fetch: FetchOut,
    /// MEM: the memory response returned.
    pub mem: MemOut,
    /// DEC's outputs.
    pub dec: DecOut,
    /// FC's plan: outputs and next registers.
    pub fc: FcPlan,
    /// ASM's outputs.
    pub asm: AsmOut,
    /// OFIFO: the triangle port.
    pub out: OutPort,
    /// VTX: the vertex port.
    pub vtx: VtxOut,
}

impl Wires {
    /// The wires before phase A: no transfers, the frontier controller's plan holding its registers.
    #[inline]
    pub(crate) fn hold(inp: Inputs, m: &Model) -> Wires {
        Wires {
            inp,
            fetch: FetchOut::default(),
            mem: MemOut::default(),
            dec: DecOut::default(),
            fc: FcPlan::hold(&m.fc.regs),
            asm: AsmOut::default(),
            out: OutPort::default(),
            vtx: VtxOut::default(),
        }
    }
}

/// Registered signals read by most stages: HDR's checked header and CTL's halt.
struct Common<'a> {
    hdr: Option<&'a Hdr>,
    halted: bool,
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
    /// Version 2's override-stream word FIFO.
    pub(crate) rfifo: WordFifo,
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
    /// Scratch for [`Model::clock_probed`]'s samples, kept between cycles. Not state.
    pub(crate) probe_buf: Vec<u64>,
}

/// The stages, for evaluation-order experiments (`clock_in_order`).
pub const STAGES: [&str; 13] =
    ["mem", "fetch", "hdr", "crc", "cfifo", "vfifo", "rfifo", "dec", "cmdq", "fc", "asm", "out", "vtx"];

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
            rfifo: WordFifo::new(c.ovr_fifo_words, StreamId::Override),
            dec: Decoder::default(),
            cmdq: CmdQueue::default(),
            fc: FrontierCtl::default(),
            fram: FrontierRam::new(c.frontier.depth),
            asm: Assembly::default(),
            ofifo: TriFifo::new(c.out_fifo),
            vtx: VertexChannel::new(c.vtx_out_fifo, c.vertex_window_bits),
            ctl: Control::default(),
            scratch: None,
            probe_buf: Vec::new(),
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

    // The stages' inputs, from the other stages' registers and outputs: the only wiring there is.

    /// The registered signals most stages read, once a cycle.
    #[inline]
    fn common(&self) -> Common<'_> {
        Common { hdr: self.hdr.checked(), halted: self.ctl.halted() }
    }

    #[inline]
    fn mem_in(&self) -> MemIn<'_> {
        MemIn { image: &self.image, word_bytes: self.cfg.mem.word_bytes }
    }
    #[inline]
    fn fetch_in<'a>(&'a self, inp: &Inputs, c: &Common<'a>) -> FetchIn<'a> {
        FetchIn {
            halted: c.halted,
            mem_ready: inp.mem_ready,
            hdr: c.hdr,
            cfifo_count: self.cfifo.len(),
            vfifo_count: self.vfifo.len(),
            rfifo_count: self.rfifo.len(),
            hdr_more: self.hdr.more(),
            word_bytes: self.cfg.mem.word_bytes,
            max_outstanding: self.cfg.mem.max_outstanding,
            cmd_fifo_words: self.cfg.cmd_fifo_words,
            vtx_fifo_words: self.cfg.vtx_fifo_words,
            ovr_fifo_words: self.cfg.ovr_fifo_words,
        }
    }
    #[inline]
    fn hdr_in<'a>(&'a self, w: &'a Wires) -> HdrIn<'a> {
        HdrIn {
            rsp: w.mem.rsp.as_ref(),
            stream_len: self.image.len() as u64,
            word_bytes: self.cfg.mem.word_bytes,
            depth: self.cfg.frontier.depth,
            read_latency: self.cfg.mem.read_latency,
            window_bits: self.cfg.vertex_window_bits,
        }
    }
    #[inline]
    fn crc_in<'a>(&'a self, w: &'a Wires, c: &Common<'a>) -> CrcIn<'a> {
        CrcIn { hdr: c.hdr, rsp: w.mem.rsp.as_ref(), word_bytes: self.cfg.mem.word_bytes }
    }
    #[inline]
    fn dec_in<'a>(&'a self, c: &Common<'a>) -> DecIn<'a> {
        DecIn {
            hdr: c.hdr,
            halted: c.halted,
            cmdq_ready: self.cmdq.len() < self.cfg.cmd_queue,
            cfifo: self.cfifo.front_ref(),
            word_bytes: self.cfg.mem.word_bytes,
        }
    }
    #[inline]
    fn fc_in<'a>(&'a self, asm: &AsmIn, c: &Common<'a>) -> FcIn<'a> {
        FcIn {
            hdr: c.hdr,
            halted: c.halted,
            cmd: self.cmdq.get(0),
            cmd_next: self.cmdq.get(1),
            ram_q: &self.fram.q,
            // Version 2: a face also needs room for its introductions at the vertex channel.
            asm_ready: self.asm.ready(asm) && self.vtx.intro_room(c.hdr),
            cfg: &self.cfg.frontier,
        }
    }
    #[inline]
    fn asm_in(&self) -> AsmIn {
        AsmIn { ofifo_count: self.ofifo.len(), out_fifo: self.cfg.out_fifo }
    }
    #[inline]
    fn ofifo_in(&self, inp: &Inputs, c: &Common) -> OfifoIn {
        OfifoIn {
            halted: c.halted,
            tri_ready: inp.tri_ready,
            vtx_delivered: self.vtx.delivered,
            vertex_before_triangle: self.cfg.vertex_before_triangle,
        }
    }
    #[inline]
    fn vtx_in<'a>(&'a self, inp: &Inputs, c: &Common<'a>) -> VtxIn<'a> {
        VtxIn {
            hdr: c.hdr,
            halted: c.halted,
            vtx_ready: inp.vtx_ready,
            vfifo: self.vfifo.front_ref(),
            rfifo: self.rfifo.front_ref(),
            intro: None,
            word_bytes: self.cfg.mem.word_bytes,
        }
    }
    /// VTX's inputs at the clock edge: FC's face of this cycle as well.
    #[inline]
    fn vtx_edge_in<'a>(vtx_in: &VtxIn<'a>, w: &'a Wires) -> VtxIn<'a> {
        VtxIn { intro: w.fc.out.tri.as_ref(), ..*vtx_in }
    }
    #[inline]
    /// CTL's inputs; they borrow only HDR's registers and the wires, so that CTL can commit while
    /// they live.
    fn ctl_in<'a>(&self, hdr: HdrOut<'a>, w: &'a Wires) -> CtlIn<'a> {
        CtlIn {
            inp: w.inp,
            cycle: self.cycle,
            mem_req: w.fetch.req.is_some(),
            mem_rsp: w.mem.rsp.is_some(),
            hdr,
            crc: self.crc.out(hdr.hdr),
            dec: &w.dec,
            dec_pos: self.dec.pos,
            fc: &w.fc.out,
            fc_cmds: self.fc.regs.cmds,
            fc_ended: self.fc.regs.ended,
            asm: &w.asm,
            asm_empty: self.asm.slot.is_none(),
            out: &w.out,
            ofifo_empty: self.ofifo.is_empty(),
            vtx: &w.vtx,
            vtx_delivered: self.vtx.delivered,
            vtx_fifo_count: self.vtx.fifo_len(),
            budget: self.budget(),
            watchdog_idle_cycles: self.cfg.watchdog_idle_cycles,
            vertex_before_triangle: self.cfg.vertex_before_triangle,
        }
    }
    #[inline]
    fn fetch_edge(w: &Wires) -> FetchEdgeIn {
        FetchEdgeIn { rsp_stream: w.mem.rsp.map(|r| r.stream) }
    }
    #[inline]
    fn fifo_in(w: &Wires, pop: bool) -> FifoIn<'_> {
        FifoIn { rsp: w.mem.rsp.as_ref(), pop }
    }
    #[inline]
    fn cmdq_in(w: &Wires) -> CmdqIn<'_> {
        CmdqIn { push: w.dec.push.as_ref(), pop: w.fc.out.pop_cmd }
    }

    /// One cycle into `w` (built by [`Wires::hold`], or a previous cycle's with the frontier
    /// controller's plan rearmed): phase A in a fixed order, every stage writing its outputs in place;
    /// then `between` sees the registers and the wires before the clock edge; then phases B and C.
    /// Each phase A input is built once and read by both phases.
    #[inline(always)]
    pub(crate) fn step(&mut self, w: &mut Wires, between: impl FnOnce(&Model, &Wires)) {
        let inp = w.inp;
        let c = self.common();
        let fetch_in = self.fetch_in(&inp, &c);
        let dec_in = self.dec_in(&c);
        let asm_in = self.asm_in();
        let vtx_in = self.vtx_in(&inp, &c);
        // Phase A.
        w.fetch = self.fetch.comb(&fetch_in);
        w.mem = self.mem.comb(&self.mem_in());
        w.dec = DecOut::default();
        self.dec.comb_into(&dec_in, &mut w.dec);
        self.fc.comb_into(&self.fc_in(&asm_in, &c), &mut w.fc);
        w.asm = self.asm.comb(&asm_in);
        w.out = self.ofifo.comb(&self.ofifo_in(&inp, &c));
        w.vtx = self.vtx.comb(&vtx_in);
        let w = &*w;
        between(self, w);
        // Phase B.
        let mem = self.mem.next(&MemEdgeIn { req: w.fetch.req });
        let fetch = self.fetch.next(&fetch_in, &w.fetch, &Self::fetch_edge(w));
        let hdr = self.hdr.next(&self.hdr_in(w));
        let crc = self.crc.next(&self.crc_in(w, &c));
        let dec = self.dec.next(&dec_in, &w.dec);
        let fc = self.fc.next(&w.fc);
        let asm = self.asm.next(&asm_in, &AsmEdgeIn { load: w.fc.out.tri.as_ref() });
        let out = self.ofifo.next(&w.out, &OfifoEdgeIn { push: self.asm.emitted(&w.asm) });
        let vtx = self.vtx.next(&Self::vtx_edge_in(&vtx_in, w), &w.vtx);
        let ctl_in = self.ctl_in(self.hdr.out(), w);
        let ctl = self.ctl.next(&ctl_in);
        // Phase C (CTL first: its counters add the increments its inputs show).
        self.ctl.commit(ctl, &ctl_in);
        self.mem.commit(mem);
        self.fetch.commit(fetch);
        if let Some(h) = hdr {
            self.hdr = h;
        }
        if let Some(c) = crc {
            self.crc = c;
        }
        self.cfifo.commit_push(&Self::fifo_in(w, w.dec.take));
        self.vfifo.commit_push(&Self::fifo_in(w, w.vtx.take));
        self.rfifo.commit_push(&Self::fifo_in(w, w.vtx.take_ovr));
        self.dec.commit(dec);
        self.cmdq.commit_push(&Self::cmdq_in(w));
        self.fc.commit(fc);
        self.fram.commit(&w.fc.out.ports);
        self.ofifo.commit(out);
        self.asm.commit(asm);
        self.vtx.commit(vtx);
        self.cycle.0 += 1;
    }

    /// The cycle's transfers at the ports (before the clock edge: they read the registers that drive
    /// them); `done` and `error` are filled in after the edge by [`Model::registered`].
    #[inline]
    pub(crate) fn transfers(&self, w: &Wires) -> Outputs {
        Outputs {
            tri: if w.out.fire { self.ofifo.front() } else { None },
            vtx: if w.vtx.fire { self.vtx.front() } else { None },
            suppressed: self.asm.suppressed(&w.asm),
            retired: w.fc.out.retired,
            done: false,
            error: false,
        }
    }

    /// `done` and `error` after the clock edge.
    #[inline]
    pub(crate) fn registered(&self, mut o: Outputs) -> Outputs {
        let c = self.ctl.out();
        o.done = c.done;
        o.error = c.error;
        o
    }

    /// Applies a synchronous reset when `inp.rst` is set (then the cycle is over); for the clocks.
    #[inline]
    pub(crate) fn reset_if(&mut self, inp: &Inputs) -> bool {
        self.scratch = None;
        if inp.rst {
            self.reset();
        }
        inp.rst
    }

    /// One clock cycle. The returned transfers happened in this cycle; `done` and `error` are the
    /// registers after its clock edge.
    #[inline(always)]
    pub fn clock(&mut self, inp: Inputs) -> Outputs {
        if self.reset_if(&inp) {
            return Outputs::default();
        }
        let mut w = Wires::hold(inp, self);
        let mut o = Outputs::default();
        self.step(&mut w, |m, w| o = m.transfers(w));
        self.registered(o)
    }

    /// One clock cycle with the stages of phase A and of phase B evaluated in the given orders
    /// (permutations of `0..STAGES.len()`). For tests: the result must not depend on them.
    pub fn clock_in_order(&mut self, inp: Inputs, order_a: &[usize], order_b: &[usize]) -> Outputs {
        if self.reset_if(&inp) {
            return Outputs::default();
        }
        let w = self.comb_in_order(inp, order_a);
        let c = self.common();
        let (mut n_mem, mut n_fetch, mut n_hdr, mut n_crc, mut n_cf, mut n_vf) = (None, None, None, None, None, None);
        let mut n_rf = None;
        let (mut n_dec, mut n_q, mut n_fc, mut n_asm, mut n_out, mut n_vtx) = (None, None, None, None, None, None);
        for &s in order_b {
            match STAGES[s] {
                "mem" => n_mem = Some(self.mem.next(&MemEdgeIn { req: w.fetch.req })),
                "fetch" => n_fetch = Some(self.fetch.next(&self.fetch_in(&w.inp, &c), &w.fetch, &Self::fetch_edge(&w))),
                "hdr" => n_hdr = Some(self.hdr.next(&self.hdr_in(&w))),
                "crc" => n_crc = Some(self.crc.next(&self.crc_in(&w, &c))),
                "cfifo" => n_cf = Some(self.cfifo.next(&Self::fifo_in(&w, w.dec.take))),
                "vfifo" => n_vf = Some(self.vfifo.next(&Self::fifo_in(&w, w.vtx.take))),
                "rfifo" => n_rf = Some(self.rfifo.next(&Self::fifo_in(&w, w.vtx.take_ovr))),
                "dec" => n_dec = Some(self.dec.next(&self.dec_in(&c), &w.dec)),
                "cmdq" => n_q = Some(self.cmdq.next(&Self::cmdq_in(&w))),
                "fc" => n_fc = Some(self.fc.next(&w.fc)),
                "asm" => n_asm = Some(self.asm.next(&self.asm_in(), &AsmEdgeIn { load: w.fc.out.tri.as_ref() })),
                "out" => n_out = Some(self.ofifo.next(&w.out, &OfifoEdgeIn { push: self.asm.emitted(&w.asm) })),
                "vtx" => n_vtx = Some(self.vtx.next(&Self::vtx_edge_in(&self.vtx_in(&w.inp, &c), &w), &w.vtx)),
                _ => unreachable!(),
            }
        }
        let ctl_in = self.ctl_in(self.hdr.out(), &w);
        let ctl = self.ctl.next(&ctl_in);
        let o = self.transfers(&w);
        let e = "order_b names every stage";
        self.ctl.commit(ctl, &ctl_in);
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
        self.rfifo.commit(n_rf.expect(e));
        self.dec.commit(n_dec.expect(e));
        self.cmdq.commit(n_q.expect(e));
        self.fc.commit(n_fc.expect(e));
        self.fram.commit(&w.fc.out.ports);
        self.ofifo.commit(n_out.expect(e));
        self.asm.commit(n_asm.expect(e));
        self.vtx.commit(n_vtx.expect(e));
        self.cycle.0 += 1;
        self.registered(o)
    }

    /// Phase A with the stages evaluated in `order` (for [`Model::clock_in_order`]).
    fn comb_in_order(&self, inp: Inputs, order: &[usize]) -> Wires {
        let c = self.common();
        let (mut fetch, mut mem, mut dec, mut fc, mut asm, mut out, mut vtx) =
            (None, None, None, None, None, None, None);
        for &s in order {
            match STAGES[s] {
                "fetch" => fetch = Some(self.fetch.comb(&self.fetch_in(&inp, &c))),
                "mem" => mem = Some(self.mem.comb(&self.mem_in())),
                "dec" => dec = Some(self.dec.comb(&self.dec_in(&c))),
                "fc" => fc = Some(self.fc.comb(&self.fc_in(&self.asm_in(), &c))),
                "asm" => asm = Some(self.asm.comb(&self.asm_in())),
                "out" => out = Some(self.ofifo.comb(&self.ofifo_in(&inp, &c))),
                "vtx" => vtx = Some(self.vtx.comb(&self.vtx_in(&inp, &c))),
                _ => {} // registered-output-only stages
            }
        }
        let e = "order_a names every stage";
        Wires {
            inp,
            fetch: fetch.expect(e),
            mem: mem.expect(e),
            dec: dec.expect(e),
            fc: fc.expect(e),
            asm: asm.expect(e),
            out: out.expect(e),
            vtx: vtx.expect(e),
        }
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
            self.step(&mut w, |m, w| {
                if collect {
                    res.record(&m.transfers(w));
                }
            });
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

impl RunResult {
    /// Appends a cycle's transfers (triangle, suppressed face, vertex record).
    pub fn record(&mut self, o: &Outputs) {
        self.triangles.extend(o.tri);
        self.suppressed.extend(o.suppressed);
        self.vertices.extend(o.vtx);
    }
}

/// Decodes a stream on a model with configuration `cfg` and an always-ready downstream.
pub fn simulate(cfg: &Config, stream: &[u8], collect: bool) -> Result<RunResult, crate::config::ConfigError> {
    let mut m = Model::new(cfg, stream)?;
    Ok(m.run(|_| (true, true), collect))
}
