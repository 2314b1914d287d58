//! Functional coverage of the cycle model: which kinds of command it retired (each face command with
//! its status bit set and clear), component starts, appended components and vertex-instance
//! references, every stall cause, the frontier RAM near full, and every code of the error register.

use crate::golden::Golden;
use rtl_model::{Config, ErrorCode, ErrorInfo, Op, Outputs, Perf};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The frontier counts as near full from this share of the RAM depth (7/8).
pub const NEAR_FULL_NUM: u64 = 7;
pub const NEAR_FULL_DEN: u64 = 8;

const FACE_OPS: [Op; 7] = [Op::New, Op::CloseRight, Op::CloseLeft, Op::Ref, Op::Old, Op::CloseBoth, Op::Start];

/// The error register's codes (all but `None`).
fn error_codes() -> &'static [ErrorCode] {
    &crate::vcd_out::ERRORS[1..]
}

/// Every bin's name, in the order the table prints them.
pub fn bin_names() -> Vec<String> {
    let mut v = Vec::new();
    for op in FACE_OPS {
        v.push(format!("cmd.{}.status0", op.name()));
        v.push(format!("cmd.{}.status1", op.name()));
    }
    v.push("cmd.NULL".into());
    v.push("cmd.END".into());
    v.push("component.start".into());
    v.push("component.appended".into());
    v.push("vertex.instance".into());
    for s in ["input_starvation", "output_backpressure", "frontier_hazard", "implicit_step", "vertex_wait", "other"] {
        v.push(format!("stall.{s}"));
    }
    v.push("frontier.ref_ram_read".into());
    v.push("frontier.near_full".into());
    for &e in error_codes() {
        v.push(format!("error.{}", e.name()));
    }
    v
}

/// Hit counts per bin.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Coverage {
    pub bins: BTreeMap<String, u64>,
}

impl Coverage {
    fn hit(&mut self, bin: String, n: u64) {
        if n > 0 {
            *self.bins.entry(bin).or_default() += n;
        }
    }

    /// Counts the command the model retired in this cycle (its kind and status bit from the golden
    /// decoder's record of that command).
    pub fn observe(&mut self, g: &Golden, o: &Outputs) {
        let Some((c, op)) = o.retired else { return };
        match op {
            Op::Null | Op::End => self.hit(format!("cmd.{}", op.name()), 1),
            _ => {
                let k = g.commands.get(c as usize);
                let status = k.is_some_and(|k| k.status);
                self.hit(format!("cmd.{}.status{}", op.name(), status as u8), 1);
                if op == Op::Start {
                    self.hit("component.start".into(), 1);
                }
                if k.is_some_and(|k| k.appended) {
                    self.hit("component.appended".into(), 1);
                }
                if k.is_some_and(|k| k.instance) {
                    self.hit("vertex.instance".into(), 1);
                }
            }
        }
    }

    /// Adds the run's counters: stalls, RAM reads, the frontier's high-water mark, the error code.
    pub fn finish(&mut self, p: &Perf, cfg: &Config, error: Option<ErrorInfo>) {
        self.hit("stall.input_starvation".into(), p.stall_input_starvation);
        self.hit("stall.output_backpressure".into(), p.stall_output_backpressure);
        self.hit("stall.frontier_hazard".into(), p.stall_frontier_hazard);
        self.hit("stall.implicit_step".into(), p.stall_implicit_step);
        self.hit("stall.vertex_wait".into(), p.stall_vertex_wait);
        self.hit("stall.other".into(), p.stall_other);
        self.hit("frontier.ref_ram_read".into(), p.ref_ram_reads);
        let depth = cfg.frontier.depth as u64;
        self.hit("frontier.near_full".into(), (p.max_frontier * NEAR_FULL_DEN >= depth * NEAR_FULL_NUM) as u64);
        if let Some(e) = error {
            if e.code != ErrorCode::None {
                self.hit(format!("error.{}", e.code.name()), 1);
            }
        }
    }

    pub fn merge(&mut self, other: &Coverage) {
        for (k, v) in &other.bins {
            *self.bins.entry(k.clone()).or_default() += v;
        }
    }

    /// Bins never hit.
    pub fn missing(&self) -> Vec<String> {
        bin_names().into_iter().filter(|b| !self.bins.contains_key(b)).collect()
    }

    /// The coverage table as text, one bin a line.
    pub fn table(&self) -> String {
        let names = bin_names();
        let hit = names.iter().filter(|b| self.bins.contains_key(*b)).count();
        let mut s = format!("functional coverage: {hit} of {} bins hit\n", names.len());
        for b in &names {
            let n = self.bins.get(b).copied().unwrap_or(0);
            s.push_str(&format!("  {:<34} {:>12} {}\n", b, n, if n == 0 { "MISSING" } else { "" }));
        }
        s
    }
}
