//! Lock-step co-simulation: a Verilated RTL design and the cycle model (`rtl_model`) decode the same
//! stream from one memory model under one seeded stimulus (back-pressure, memory jitter), and every
//! cycle every output and every probe signal the model's VCD carries is compared (docs/cosim.md).
//!
//! * [`verilate`]: builds a design into a cached shared library (Verilator + the C++ compiler).
//! * [`rtl`]: loads it and reads / drives its signals by name.
//! * [`memory`]: the memory pipeline both sides see.
//! * [`bugs`]: the bug zoo, realistic RTL bugs behind defines that co-simulation must catch.

pub mod bugs;
pub mod memory;
pub mod rtl;
pub mod speed;
pub mod verilate;
pub mod wave;
pub mod workloads;

use memory::MemoryModel;
use rtl::{Handle, Rtl};
use rtl_model::{signals, Config, Inputs, Model, Outputs};
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::stimulus::Stimulus;

/// Where the design comes from and how it is built.
#[derive(Clone, Debug)]
pub struct DesignSpec {
    /// The design's directory (the reference RTL: `rtl_model/hdl`).
    pub hdl_dir: PathBuf,
    /// Its top module (`cde_decoder`).
    pub top: String,
    /// A bug of the zoo to build in (its define), for `--bug N`.
    pub bug: Option<u32>,
    /// The build cache.
    pub cache_dir: PathBuf,
    /// Build quickly, simulate slower (`verilate::BuildSpec::quick`).
    pub quick: bool,
}

impl Default for DesignSpec {
    fn default() -> Self {
        DesignSpec {
            hdl_dir: verilate::default_hdl_dir(),
            top: "cde_decoder".into(),
            bug: None,
            cache_dir: verilate::default_cache_dir(),
            quick: false,
        }
    }
}

/// Builds the design for `cfg` (cached) and returns the library's path.
pub fn build(spec: &DesignSpec, cfg: &Config) -> Result<PathBuf, verilate::BuildError> {
    let mut defines = Vec::new();
    if let Some(b) = spec.bug {
        defines.push((format!("CDE_BUG_{b}"), String::new()));
    }
    verilate::build(&verilate::BuildSpec {
        hdl_dir: spec.hdl_dir.clone(),
        top: spec.top.clone(),
        cfg_header: crate::hdl_params::header(cfg, "the co-simulation's configuration"),
        defines,
        trace: false,
        public: true,
        ports: Vec::new(),
        quick: spec.quick,
        cache_dir: spec.cache_dir.clone(),
    })
}

/// The top's ports the harness drives and compares (docs/cosim.md lists them; all are required).
struct Ports {
    rst: Handle,
    tri_ready: Handle,
    vtx_ready: Handle,
    mem_ready: Handle,
    stream_len: Handle,
    rsp_valid: Handle,
    rsp_stream: Handle,
    rsp_addr: Handle,
    rsp_data: Handle,
    req_valid: Handle,
    req_stream: Handle,
    req_addr: Handle,
    /// tri_valid, tri_v0, tri_v1, tri_v2, tri_op, tri_command
    tri: [Handle; 6],
    /// vtx_valid, vtx_index, vtx_x, vtx_y, vtx_z, vtx_colour
    vtx: [Handle; 6],
    /// suppressed_valid, suppressed_v0..2, suppressed_op, suppressed_command
    sup: [Handle; 6],
    /// retired_valid, retired_index, retired_op
    ret: [Handle; 3],
    done: Handle,
    error: Handle,
}

const TRI: [&str; 6] = ["tri_valid", "tri_v0", "tri_v1", "tri_v2", "tri_op", "tri_command"];
const VTX: [&str; 6] = ["vtx_valid", "vtx_index", "vtx_x", "vtx_y", "vtx_z", "vtx_colour"];
const SUP: [&str; 6] =
    ["suppressed_valid", "suppressed_v0", "suppressed_v1", "suppressed_v2", "suppressed_op", "suppressed_command"];
const RET: [&str; 3] = ["retired_valid", "retired_index", "retired_op"];

/// The top's input ports and output ports, by name (docs/cosim.md).
pub fn port_names() -> Vec<&'static str> {
    let mut v = vec![
        "clk",
        "rst",
        "tri_ready",
        "vtx_ready",
        "mem_ready",
        "stream_len",
        "mem_rsp_valid",
        "mem_rsp_stream",
        "mem_rsp_addr",
        "mem_rsp_data",
        "mem_req_valid",
        "mem_req_stream",
        "mem_req_addr",
    ];
    v.extend(TRI);
    v.extend(VTX);
    v.extend(SUP);
    v.extend(RET);
    v.extend(["done", "error"]);
    v
}

/// A loaded design with its ports and probes resolved.
pub struct Design {
    rtl: Rtl,
    ports: Ports,
    /// (index into `signals()`, handle) of every probe the design has.
    probes: Vec<(usize, Handle)>,
    probe_ids: Vec<std::ffi::c_int>,
    /// The final signals the design has ([`FINAL_NAMES`] index, handle), resolved once.
    finals: Vec<(usize, Handle)>,
    /// Probe names the design does not have (skipped, with a note).
    pub missing_probes: Vec<&'static str>,
    top: String,
}

impl Design {
    /// Loads the library and resolves the top's ports (an error names a missing one) and the probes.
    pub fn load(lib: &std::path::Path, top: &str) -> Result<Design, String> {
        let mut rtl = Rtl::load(lib)?;
        let scopes = rtl.scopes();
        // Verilator names scopes `<prefix>.<name>` with the prefix `TOP`: the top's ports are in
        // `TOP.TOP`, the top instance is `TOP.<top>`.
        let port_scope = if scopes.iter().any(|s| s == "TOP.TOP") || scopes.is_empty() { "TOP.TOP" } else { "TOP" };
        let mut port =
            |n: &str| rtl.find(port_scope, n).ok_or_else(|| format!("the design's top {top} has no port {n}"));
        let arr6 = |f: &mut dyn FnMut(&str) -> Result<Handle, String>, n: [&str; 6]| -> Result<[Handle; 6], String> {
            Ok([f(n[0])?, f(n[1])?, f(n[2])?, f(n[3])?, f(n[4])?, f(n[5])?])
        };
        let ports = Ports {
            rst: port("rst")?,
            tri_ready: port("tri_ready")?,
            vtx_ready: port("vtx_ready")?,
            mem_ready: port("mem_ready")?,
            stream_len: port("stream_len")?,
            rsp_valid: port("mem_rsp_valid")?,
            rsp_stream: port("mem_rsp_stream")?,
            rsp_addr: port("mem_rsp_addr")?,
            rsp_data: port("mem_rsp_data")?,
            req_valid: port("mem_req_valid")?,
            req_stream: port("mem_req_stream")?,
            req_addr: port("mem_req_addr")?,
            tri: arr6(&mut port, TRI)?,
            vtx: arr6(&mut port, VTX)?,
            sup: arr6(&mut port, SUP)?,
            ret: [port(RET[0])?, port(RET[1])?, port(RET[2])?],
            done: port("done")?,
            error: port("error")?,
        };
        // The top instance's scope: `TOP.<top>` (or `<top>`).
        let base =
            if scopes.iter().any(|s| s == &format!("TOP.{top}")) { format!("TOP.{top}") } else { top.to_string() };
        let mut probes = Vec::new();
        let mut missing = Vec::new();
        for (i, s) in signals().iter().enumerate() {
            match find_probe(&mut rtl, &base, s.name) {
                Some(h) => probes.push((i, h)),
                None => missing.push(s.name),
            }
        }
        let probe_ids = probes.iter().map(|(_, h)| h.id).collect();
        let finals = (0..FINAL_NAMES.len()).filter_map(|i| Some((i, rtl.find(&base, FINAL_NAMES[i])?))).collect();
        Ok(Design { rtl, ports, probes, probe_ids, finals, missing_probes: missing, top: top.to_string() })
    }

    /// The probes the design has, as names.
    pub fn probe_names(&self) -> Vec<&'static str> {
        self.probes.iter().map(|&(i, _)| signals()[i].name).collect()
    }

    /// The top module's name.
    pub fn top(&self) -> &str {
        &self.top
    }
}

/// Probe `a.b.c` is the signal `c` of the instance `a.b` under the top, else the top's own signal
/// `a_b_c` (scopes that are not modules: `mem.req_valid` is the port `mem_req_valid`).
fn find_probe(rtl: &mut Rtl, base: &str, name: &str) -> Option<Handle> {
    if let Some((scope, var)) = name.rsplit_once('.') {
        if let Some(h) = rtl.find(&format!("{base}.{scope}"), var) {
            return Some(h);
        }
    }
    rtl.find(base, &name.replace('.', "_"))
}

/// The first difference between the design and the model.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Divergence {
    /// The cycle (counted from the first after reset).
    pub cycle: u64,
    /// The signal: a probe name, or an output (`out:tri`, `out:done`, ...).
    pub signal: String,
    /// The design's value.
    pub rtl: u64,
    /// The model's value.
    pub model: u64,
    /// The command at the head of the model's command queue then (index, opcode name), if any.
    pub command: Option<(u64, &'static str)>,
}

/// What a co-simulation run found.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CosimResult {
    /// Cycles simulated in lock-step.
    pub cycles: u64,
    /// 0 or 1: the run stops at the first divergence.
    pub divergences: u64,
    pub first_divergence: Option<Divergence>,
    /// The model's final state: done, or the error register's code.
    pub done: bool,
    pub error_code: u8,
    /// Probes compared, and those the design lacks (skipped).
    pub probes_compared: usize,
    pub probes_missing: Vec<&'static str>,
    /// Seconds spent in each simulator.
    pub rtl_seconds: f64,
    pub model_seconds: f64,
    /// The model's probe values of the last cycles, and the design's (for waveforms of a failure).
    #[serde(skip)]
    pub window: Vec<(u64, Vec<u64>, Vec<u64>)>,
}

impl CosimResult {
    pub fn rtl_cycles_per_s(&self) -> f64 {
        rate(self.cycles, self.rtl_seconds)
    }
    pub fn model_cycles_per_s(&self) -> f64 {
        rate(self.cycles, self.model_seconds)
    }
}

fn rate(c: u64, s: f64) -> f64 {
    if s > 0.0 {
        c as f64 / s
    } else {
        0.0
    }
}

/// Options of one run.
#[derive(Clone, Debug)]
pub struct CosimOptions {
    /// Give up after this many cycles (a divergence `out:max_cycles` if the model is not done).
    pub max_cycles: u64,
    /// Keep the probe values of this many cycles before a divergence (and as many after, up to 16).
    pub window: u64,
}

impl Default for CosimOptions {
    fn default() -> Self {
        CosimOptions { max_cycles: 1 << 34, window: 0 }
    }
}

fn opname(v: u64) -> &'static str {
    crate::vcd_out::op_name(v).unwrap_or("?")
}

/// Runs the design and the model in lock-step on `stream` until the model is done or stops with an
/// error (plus a cycle to compare the registered `done` / `error`), or until the first divergence.
pub fn run(d: &mut Design, cfg: &Config, stream: &[u8], stim: &Stimulus, opts: &CosimOptions) -> CosimResult {
    let sigs = signals();
    let mut model = match Model::new(cfg, stream) {
        Ok(m) => m,
        Err(e) => {
            return CosimResult {
                first_divergence: Some(Divergence {
                    cycle: 0,
                    signal: format!("config: {e}"),
                    rtl: 0,
                    model: 0,
                    command: None,
                }),
                divergences: 1,
                ..Default::default()
            }
        }
    };
    let mut mem = MemoryModel::new(cfg.mem.read_latency, cfg.mem.word_bytes);
    let p = &d.ports;
    let rtl = &mut d.rtl;
    // Reset: one cycle with rst high (the model is created in its reset state).
    rtl.set(p.stream_len, stream.len() as u64);
    rtl.set(p.rst, 1);
    for h in [p.tri_ready, p.vtx_ready, p.mem_ready] {
        rtl.set(h, 1);
    }
    rtl.set(p.rsp_valid, 0);
    rtl.clk(false);
    rtl.eval();
    rtl.clk(true);
    rtl.eval();
    rtl.set(p.rst, 0);

    let mut res =
        CosimResult { probes_compared: d.probes.len(), probes_missing: d.missing_probes.clone(), ..Default::default() };
    let mut pattern = stim.pattern();
    let mut mvals: Vec<u64> = Vec::with_capacity(sigs.len());
    let mut rvals = vec![0u64; d.probes.len()];
    let mut ring: std::collections::VecDeque<(u64, Vec<u64>, Vec<u64>)> = Default::default();
    let (mut t_rtl, mut t_model) = (Duration::ZERO, Duration::ZERO);
    let mut after = 0u64;
    let head_ix = sigs.iter().position(|s| s.name == "cmdq.head_index");
    let head_op = sigs.iter().position(|s| s.name == "cmdq.head_opcode");
    let cmdq_count = sigs.iter().position(|s| s.name == "cmdq.count");
    let mut cycle = 0u64;
    loop {
        let (tri_ready, vtx_ready, mem_ready) = pattern.next_cycle();
        let inp = Inputs { rst: false, tri_ready, vtx_ready, mem_ready };
        // The model.
        let t0 = Instant::now();
        let mo: Outputs = model.clock_probed(inp, &mut |_, v| {
            mvals.clear();
            mvals.extend_from_slice(v)
        });
        let t1 = Instant::now();
        // The design: inputs, settle with the clock low, sample, rising edge.
        rtl.set(p.tri_ready, tri_ready as u64);
        rtl.set(p.vtx_ready, vtx_ready as u64);
        rtl.set(p.mem_ready, mem_ready as u64);
        match mem.rsp(stream) {
            Some((s, a, data)) => {
                rtl.set(p.rsp_valid, 1);
                rtl.set(p.rsp_stream, s as u64);
                rtl.set(p.rsp_addr, a);
                rtl.set_wide(p.rsp_data, data);
            }
            None => {
                rtl.set(p.rsp_valid, 0);
                rtl.set(p.rsp_stream, 0);
                rtl.set(p.rsp_addr, 0);
                rtl.set_wide(p.rsp_data, 0);
            }
        }
        rtl.clk(false);
        rtl.eval();
        rtl.get_many(&d.probe_ids, &mut rvals);
        let ro = read_outputs(rtl, p, tri_ready, vtx_ready);
        let req = (rtl.get(p.req_valid) != 0).then(|| (rtl.get(p.req_stream) as u8, rtl.get(p.req_addr)));
        rtl.clk(true);
        rtl.eval();
        let done = rtl.get(p.done) != 0;
        let error = rtl.get(p.error) != 0;
        mem.edge(req);
        t_rtl += t1.elapsed();
        t_model += t1 - t0;

        if opts.window > 0 {
            if ring.len() as u64 >= opts.window {
                ring.pop_front();
            }
            ring.push_back((cycle, mvals.clone(), rvals.clone()));
        }
        if res.first_divergence.is_none() {
            let mut div: Option<(String, u64, u64)> = None;
            for (j, &(i, h)) in d.probes.iter().enumerate() {
                let w = sigs[i].width.min(h.width as u8);
                let mask = if w >= 64 { u64::MAX } else { (1u64 << w) - 1 };
                let (r, m) = (rvals[j] & mask, mvals[i] & mask);
                if r != m {
                    div = Some((sigs[i].name.to_string(), r, m));
                    break;
                }
            }
            if div.is_none() {
                div = compare_outputs(&mo, &ro, done, error);
            }
            if let Some((signal, r, m)) = div {
                let command = match (head_ix, head_op, cmdq_count) {
                    (Some(a), Some(b), Some(c)) if mvals[c] > 0 => Some((mvals[a], opname(mvals[b]))),
                    _ => None,
                };
                res.first_divergence = Some(Divergence { cycle, signal, rtl: r, model: m, command });
                res.divergences = 1;
            }
        }
        cycle += 1;
        if res.first_divergence.is_some() {
            after += 1;
            if after > opts.window.min(16) {
                break;
            }
        }
        let halted = model.done() || model.error().is_some();
        if halted && res.first_divergence.is_none() {
            break;
        }
        if cycle >= opts.max_cycles {
            if res.first_divergence.is_none() {
                res.first_divergence =
                    Some(Divergence { cycle, signal: "out:max_cycles".into(), rtl: 0, model: 0, command: None });
                res.divergences = 1;
            }
            break;
        }
    }
    res.cycles = cycle;
    res.done = model.done();
    res.error_code = model.error().map_or(0, |e| e.code as u8);
    if res.first_divergence.is_none() {
        // The final error register and counters, if the design shows them as top-level signals.
        if let Some(dv) = compare_final(rtl, &d.finals, &model, cycle) {
            res.first_divergence = Some(dv);
            res.divergences = 1;
        }
    }
    res.rtl_seconds = t_rtl.as_secs_f64();
    res.model_seconds = t_model.as_secs_f64();
    res.window = ring.into_iter().collect();
    res
}

/// The design's port values of a cycle, as the model's `Outputs` (transfers: valid and ready).
fn read_outputs(rtl: &Rtl, p: &Ports, tri_ready: bool, vtx_ready: bool) -> [u64; 22] {
    let mut o = [0u64; 22];
    let tri_fire = rtl.get(p.tri[0]) != 0 && tri_ready;
    let vtx_fire = rtl.get(p.vtx[0]) != 0 && vtx_ready;
    let sup = rtl.get(p.sup[0]) & 1 != 0;
    // Each bundle: its valid at `base`, its payload after it, read only when it transfers.
    for (base, fire, hs) in [(0, tri_fire, &p.tri), (6, vtx_fire, &p.vtx), (12, sup, &p.sup)] {
        o[base] = fire as u64;
        if fire {
            for (slot, &h) in o[base + 1..base + 6].iter_mut().zip(&hs[1..]) {
                *slot = rtl.get(h);
            }
        }
    }
    o[18] = rtl.get(p.ret[0]) & 1;
    if o[18] != 0 {
        o[19] = rtl.get(p.ret[1]);
        o[20] = rtl.get(p.ret[2]);
    }
    o
}

const OUT_NAMES: [&str; 21] = [
    "out:tri_valid",
    "out:tri_v0",
    "out:tri_v1",
    "out:tri_v2",
    "out:tri_op",
    "out:tri_command",
    "out:vtx_valid",
    "out:vtx_index",
    "out:vtx_x",
    "out:vtx_y",
    "out:vtx_z",
    "out:vtx_colour",
    "out:suppressed_valid",
    "out:suppressed_v0",
    "out:suppressed_v1",
    "out:suppressed_v2",
    "out:suppressed_op",
    "out:suppressed_command",
    "out:retired_valid",
    "out:retired_index",
    "out:retired_op",
];

/// The model's `Outputs` in the same layout as [`read_outputs`].
fn model_outputs(o: &Outputs) -> [u64; 22] {
    let mut m = [0u64; 22];
    let tri = |t: &rtl_model::Triangle, m: &mut [u64]| {
        m[0] = 1;
        m[1] = t.v[0] as u64;
        m[2] = t.v[1] as u64;
        m[3] = t.v[2] as u64;
        m[4] = t.op as u64;
        m[5] = t.command & 0xffff_ffff;
    };
    if let Some(t) = &o.tri {
        tri(t, &mut m[0..6]);
    }
    if let Some(v) = &o.vtx {
        m[6] = 1;
        m[7] = v.index as u64;
        m[8] = v.q[0] as u64;
        m[9] = v.q[1] as u64;
        m[10] = v.q[2] as u64;
        m[11] = v.colour as u64;
    }
    if let Some(t) = &o.suppressed {
        tri(t, &mut m[12..18]);
    }
    if let Some((i, op)) = o.retired {
        m[18] = 1;
        m[19] = i & 0xffff_ffff;
        m[20] = op as u64;
    }
    m
}

fn compare_outputs(mo: &Outputs, ro: &[u64; 22], done: bool, error: bool) -> Option<(String, u64, u64)> {
    let m = model_outputs(mo);
    let widths = [1, 32, 32, 32, 4, 32, 1, 32, 16, 16, 16, 16, 1, 32, 32, 32, 4, 32, 1, 32, 4];
    for k in 0..21 {
        let mask = (1u64 << widths[k]) - 1;
        if (ro[k] & mask) != (m[k] & mask) {
            return Some((OUT_NAMES[k].to_string(), ro[k] & mask, m[k] & mask));
        }
    }
    if done != mo.done {
        return Some(("out:done".into(), done as u64, mo.done as u64));
    }
    if error != mo.error {
        return Some(("out:error".into(), error as u64, mo.error as u64));
    }
    None
}

/// The error register's fields and the performance counters compared after the last cycle, where the
/// design has them as top-level signals (`err_<field>`, `perf_<field>`).
const FINAL_NAMES: [&str; 24] = [
    "err_code",
    "err_cycle",
    "err_command",
    "err_bit",
    "err_detail",
    "perf_cycles",
    "perf_commands",
    "perf_triangles",
    "perf_suppressed",
    "perf_stall_input_starvation",
    "perf_stall_output_backpressure",
    "perf_stall_frontier_hazard",
    "perf_stall_implicit_step",
    "perf_stall_vertex_wait",
    "perf_stall_other",
    "perf_implicit_steps",
    "perf_rotations",
    "perf_compactions",
    "perf_ref_ram_reads",
    "perf_ref_ram_waits",
    "perf_mem_requests",
    "perf_vertices",
    "perf_max_frontier",
    "perf_vertex_wait_cycles",
];

/// The model's values of [`FINAL_NAMES`], in order.
fn final_values(model: &Model) -> [u64; 24] {
    let e = model.error().unwrap_or_default();
    let p = model.perf();
    [
        e.code as u64,
        e.cycle.0,
        e.command,
        e.bit,
        e.detail,
        p.cycles,
        p.commands,
        p.triangles,
        p.suppressed,
        p.stall_input_starvation,
        p.stall_output_backpressure,
        p.stall_frontier_hazard,
        p.stall_implicit_step,
        p.stall_vertex_wait,
        p.stall_other,
        p.implicit_steps,
        p.rotations,
        p.compactions,
        p.ref_ram_reads,
        p.ref_ram_waits,
        p.mem_requests,
        p.vertices,
        p.max_frontier,
        p.vertex_wait_cycles,
    ]
}

/// After the last cycle (after its clock edge): the final signals the design has (`finals`: index into
/// [`FINAL_NAMES`], handle) against the model's.
fn compare_final(rtl: &Rtl, finals: &[(usize, Handle)], model: &Model, cycle: u64) -> Option<Divergence> {
    let want = final_values(model);
    for &(i, h) in finals {
        let w = h.width.min(64);
        let mask = if w >= 64 { u64::MAX } else { (1u64 << w) - 1 };
        let (r, m) = (rtl.get(h) & mask, want[i] & mask);
        if r != m {
            return Some(Divergence {
                cycle,
                signal: format!("final:{}", FINAL_NAMES[i]),
                rtl: r,
                model: m,
                command: None,
            });
        }
    }
    None
}

/// Designs built and loaded once per configuration, for runs over many configurations.
pub struct Pool {
    spec: DesignSpec,
    designs: std::collections::HashMap<String, Design>,
}

impl Pool {
    /// An empty pool building designs as `spec` says.
    pub fn new(spec: DesignSpec) -> Pool {
        Pool { spec, designs: Default::default() }
    }

    /// The design for `cfg` (built, or found in the cache, the first time).
    pub fn design(&mut self, cfg: &Config) -> Result<&mut Design, String> {
        let key = cfg.to_ron();
        if !self.designs.contains_key(&key) {
            let lib = build(&self.spec, cfg).map_err(|e| e.to_string())?;
            let d = Design::load(&lib, &self.spec.top)?;
            self.designs.insert(key.clone(), d);
        }
        Ok(self.designs.get_mut(&key).expect("inserted above"))
    }

    /// Runs `w` on its configuration's design.
    pub fn run(&mut self, w: &workloads::Workload, opts: &CosimOptions) -> Result<CosimResult, String> {
        let d = self.design(&w.config)?;
        Ok(run(d, &w.config, &w.stream, &w.stimulus, opts))
    }
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "cycle {}: {} is {:#x} in the RTL, {:#x} in the model",
            self.cycle, self.signal, self.rtl, self.model
        )?;
        if let Some((i, op)) = self.command {
            write!(f, " (command {i}, {op}, at the head of the queue)")?;
        }
        Ok(())
    }
}
