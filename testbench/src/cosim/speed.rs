//! Simulation speed side by side in one run: the Verilated RTL (untraced, and writing its own VCD of
//! every signal) against the cycle model (untraced, and writing the VCD of its probes), on the same
//! stream with the downstream and the memory always ready (`cde cosim IN.bft --speed`).
//!
//! The RTL builds for this are not the co-simulation's: without public signals (Verilator optimises
//! freely; the harness reaches only the top's ports, through a generated table), so the figures are
//! those of a plain Verilator testbench.

use rtl_model::{Config, Model};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

use super::memory::MemoryModel;
use super::rtl::{Handle, Rtl};
use super::{port_names, verilate, DesignSpec};

/// One simulator's figure.
#[derive(Clone, Debug, Serialize)]
pub struct SpeedRow {
    /// What ran (`rtl_model untraced`, `Verilated RTL with VCD`, ...).
    pub what: String,
    pub cycles: u64,
    pub seconds: f64,
    pub cycles_per_s: f64,
    /// The VCD's size in bytes (traced runs).
    pub vcd_bytes: Option<u64>,
}

fn row(what: &str, cycles: u64, seconds: f64, vcd: Option<&Path>) -> SpeedRow {
    SpeedRow {
        what: what.into(),
        cycles,
        seconds,
        cycles_per_s: if seconds > 0.0 { cycles as f64 / seconds } else { 0.0 },
        vcd_bytes: vcd.and_then(|p| std::fs::metadata(p).ok()).map(|m| m.len()),
    }
}

/// Runs the design alone to `done` or `error` (or `max` cycles); returns the cycles.
fn run_rtl(rtl: &mut Rtl, stream: &[u8], cfg: &Config, max: u64) -> Result<u64, String> {
    let mut h = |n: &str| rtl.find("TOP.TOP", n).ok_or_else(|| format!("no port {n}"));
    let (rst, tri_ready, vtx_ready, mem_ready, len) =
        (h("rst")?, h("tri_ready")?, h("vtx_ready")?, h("mem_ready")?, h("stream_len")?);
    let (rv, rs, ra, rd): (Handle, Handle, Handle, Handle) =
        (h("mem_rsp_valid")?, h("mem_rsp_stream")?, h("mem_rsp_addr")?, h("mem_rsp_data")?);
    let (qv, qs, qa) = (h("mem_req_valid")?, h("mem_req_stream")?, h("mem_req_addr")?);
    let (done, error) = (h("done")?, h("error")?);
    let mut mem = MemoryModel::new(cfg.mem.read_latency, cfg.mem.word_bytes);
    rtl.set(len, stream.len() as u64);
    for p in [tri_ready, vtx_ready, mem_ready, rst] {
        rtl.set(p, 1);
    }
    rtl.clk(false);
    rtl.eval();
    rtl.clk(true);
    rtl.eval();
    rtl.set(rst, 0);
    let mut c = 0;
    while c < max {
        match mem.rsp(stream) {
            Some((s, a, d)) => {
                rtl.set(rv, 1);
                rtl.set(rs, s as u64);
                rtl.set(ra, a);
                rtl.set_wide(rd, d);
            }
            None => rtl.set(rv, 0),
        }
        rtl.clk(false);
        rtl.eval();
        let req = (rtl.get(qv) != 0).then(|| (rtl.get(qs) as u8, rtl.get(qa)));
        rtl.clk(true);
        rtl.eval();
        mem.edge(req);
        c += 1;
        if rtl.get(done) != 0 || rtl.get(error) != 0 {
            break;
        }
    }
    Ok(c)
}

/// The four figures on `stream` with `cfg`; traced runs write their VCDs into `dir`.
pub fn measure(spec: &DesignSpec, cfg: &Config, stream: &[u8], dir: &Path) -> Result<Vec<SpeedRow>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let build = |trace: bool| {
        verilate::build(&verilate::BuildSpec {
            hdl_dir: spec.hdl_dir.clone(),
            top: spec.top.clone(),
            cfg_header: crate::hdl_params::header(cfg, "the speed measurement's configuration"),
            defines: Vec::new(),
            trace,
            public: false,
            ports: port_names().iter().map(|s| s.to_string()).collect(),
            quick: false,
            cache_dir: spec.cache_dir.clone(),
        })
        .map_err(|e| e.to_string())
    };
    let (plain, traced) = (build(false)?, build(true)?);
    let mut rows = Vec::new();
    // The model, untraced (Model::run, as `cde sim` runs it).
    let mut m = Model::new(cfg, stream).map_err(|e| e.to_string())?;
    let t = Instant::now();
    let r = m.run(|_| (true, true), false);
    rows.push(row("rtl_model, untraced", r.perf.cycles, t.elapsed().as_secs_f64(), None));
    let max = r.perf.cycles + 16;
    // The model with the VCD of every probe (`cde sim --vcd`).
    let mvcd = dir.join("model.vcd");
    let t = Instant::now();
    let run =
        crate::wave::write_vcd_files(cfg, stream, &crate::stimulus::Stimulus::ALWAYS_READY, None, None, &mvcd, None)
            .map_err(|e| e.to_string())?;
    rows.push(row("rtl_model, VCD of every probe", run.result.perf.cycles, t.elapsed().as_secs_f64(), Some(&mvcd)));
    // The Verilated RTL, untraced.
    let mut rtl = Rtl::load(&plain)?;
    let t = Instant::now();
    let c = run_rtl(&mut rtl, stream, cfg, max)?;
    rows.push(row("Verilated RTL, untraced", c, t.elapsed().as_secs_f64(), None));
    drop(rtl);
    // The Verilated RTL with Verilator's VCD of every signal.
    let rvcd = dir.join("rtl.vcd");
    let mut rtl = Rtl::load(&traced)?;
    if !rtl.trace_open(&rvcd) {
        return Err(format!("cannot open {}", rvcd.display()));
    }
    let t = Instant::now();
    let c = run_rtl(&mut rtl, stream, cfg, max)?;
    rtl.trace_close();
    rows.push(row("Verilated RTL, VCD of every signal", c, t.elapsed().as_secs_f64(), Some(&rvcd)));
    Ok(rows)
}
