//! The scoreboard: the cycle model's outputs against the golden decoder's, event by event — live
//! triangles in order with their vertex ids and command index, the faces the status-bit filter
//! suppressed, the vertex channel, and how the run ends. Pure: no I/O; the CLI prints the report.

use rtl_model::{Config, Cycle, ErrorCode, ErrorInfo, Inputs, Model, Outputs, Perf, Triangle, VertexRecord};
use serde::Serialize;

use crate::coverage::Coverage;
// The golden record and the stimulus are the scoreboard's inputs; their paths here stay public.
pub use crate::golden::{op_of, Golden, GoldenCommand, GoldenEnd};
pub use crate::stimulus::{random_config, ReadyPattern, Stimulus};

/// Which output the mismatch is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    Triangle,
    Suppressed,
    Vertex,
    /// How the run ended (done, error, the error's command).
    End,
}

/// The first difference between the model and the golden decoder.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mismatch {
    pub channel: Channel,
    pub cycle: u64,
    /// Index of the event on its channel (the n-th triangle, ...).
    pub index: u64,
    /// The command the event belongs to, and its bit offset in the command stream.
    pub command: Option<u64>,
    pub bit: Option<u64>,
    pub expected: String,
    pub actual: String,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?} #{} at cycle {}", self.channel, self.index, self.cycle)?;
        if let Some(c) = self.command {
            write!(f, ", command {c}")?;
        }
        if let Some(b) = self.bit {
            write!(f, ", bit {b}")?;
        }
        write!(f, ": expected {}, got {}", self.expected, self.actual)
    }
}

fn show_tri(t: &Triangle) -> String {
    format!("{} ({}, {}, {}) of command {}", t.op.name(), t.v[0], t.v[1], t.v[2], t.command)
}

fn show_vtx(v: &VertexRecord) -> String {
    format!("vertex {} ({}, {}, {}) colour {:#06x}", v.index, v.q[0], v.q[1], v.q[2], v.colour)
}

/// Compares a run's outputs with the golden events as they happen.
#[derive(Clone, Debug)]
pub struct Scoreboard<'g> {
    g: &'g Golden,
    tri: usize,
    sup: usize,
    vtx: usize,
    mismatch: Option<Mismatch>,
}

impl<'g> Scoreboard<'g> {
    pub fn new(g: &'g Golden) -> Self {
        Scoreboard { g, tri: 0, sup: 0, vtx: 0, mismatch: None }
    }

    pub fn mismatch(&self) -> Option<&Mismatch> {
        self.mismatch.as_ref()
    }

    fn fail(
        &mut self,
        channel: Channel,
        cycle: Cycle,
        index: usize,
        command: Option<u64>,
        expected: String,
        actual: String,
    ) {
        if self.mismatch.is_none() {
            let bit = command.and_then(|c| self.g.bit_of(c));
            self.mismatch =
                Some(Mismatch { channel, cycle: cycle.0, index: index as u64, command, bit, expected, actual });
        }
    }

    /// Checks the outputs of the cycle `cycle`; returns false once a mismatch is recorded.
    pub fn observe(&mut self, cycle: Cycle, o: &Outputs) -> bool {
        if self.mismatch.is_some() {
            return false;
        }
        if let Some(t) = o.tri {
            match self.g.live.get(self.tri) {
                Some(e) if *e == t => {}
                Some(e) => self.fail(Channel::Triangle, cycle, self.tri, Some(e.command), show_tri(e), show_tri(&t)),
                None => self.fail(
                    Channel::Triangle,
                    cycle,
                    self.tri,
                    Some(t.command),
                    "no more triangles".into(),
                    show_tri(&t),
                ),
            }
            self.tri += 1;
        }
        if let Some(t) = o.suppressed {
            match self.g.suppressed.get(self.sup) {
                Some(e) if *e == t => {}
                Some(e) => self.fail(Channel::Suppressed, cycle, self.sup, Some(e.command), show_tri(e), show_tri(&t)),
                None => self.fail(
                    Channel::Suppressed,
                    cycle,
                    self.sup,
                    Some(t.command),
                    "no more deleted faces".into(),
                    show_tri(&t),
                ),
            }
            self.sup += 1;
        }
        if let Some(v) = o.vtx {
            match self.g.vertices.get(self.vtx) {
                Some(e) if *e == v => {}
                Some(e) => self.fail(Channel::Vertex, cycle, self.vtx, None, show_vtx(e), show_vtx(&v)),
                None => {
                    self.fail(Channel::Vertex, cycle, self.vtx, None, "no more vertex records".into(), show_vtx(&v))
                }
            }
            self.vtx += 1;
        }
        self.mismatch.is_none()
    }

    /// Checks how the run ended: `done` with every golden event delivered, or the error the golden
    /// decoder predicts.
    ///
    /// With `hardware_limit`, a run the golden decoder completes may instead stop with a frontier
    /// overflow (the RAM is shallower than the stream's frontier) or the watchdog (configured shorter
    /// than the memory latency): limits of the hardware, not decoding errors.
    pub fn finish(
        &mut self,
        cycle: Cycle,
        done: bool,
        error: Option<ErrorInfo>,
        hardware_limit: bool,
    ) -> Option<&Mismatch> {
        if self.mismatch.is_some() {
            return self.mismatch.as_ref();
        }
        let g = self.g;
        let show_err = |e: &Option<ErrorInfo>| match e {
            Some(e) => e.to_string(),
            None if done => "done".to_string(),
            None => "neither done nor error".to_string(),
        };
        let delivered = |s: &Self| s.tri == g.live.len() && s.sup == g.suppressed.len() && s.vtx == g.vertices.len();
        match &g.end {
            GoldenEnd::Decoded => {
                let limit = error.is_some_and(|e| matches!(e.code, ErrorCode::FrontierOverflow | ErrorCode::Watchdog));
                if hardware_limit && limit {
                    // Stopped by a limit: what it delivered before was checked event by event.
                } else if !done || error.is_some() {
                    let cmd = error.map(|e| e.command);
                    self.fail(Channel::End, cycle, 0, cmd, "done".into(), show_err(&error));
                } else if !delivered(self) {
                    let expected = format!(
                        "{} triangles, {} deleted, {} vertices",
                        g.live.len(),
                        g.suppressed.len(),
                        g.vertices.len()
                    );
                    let actual = format!("{} triangles, {} deleted, {} vertices", self.tri, self.sup, self.vtx);
                    self.fail(Channel::End, cycle, 0, None, expected, actual);
                }
            }
            GoldenEnd::Vertex { vertex, message } => match error {
                Some(e) if e.code == ErrorCode::VertexInvalid && g.vertex_errors.contains(&e.detail) => {}
                other => self.fail(
                    Channel::End,
                    cycle,
                    0,
                    None,
                    format!("vertex_invalid at vertex {vertex} ({message})"),
                    show_err(&other),
                ),
            },
            GoldenEnd::Rejected(msg) => match error {
                Some(e) if matches!(e.code, ErrorCode::HeaderInvalid | ErrorCode::Integrity) => {}
                other => self.fail(Channel::End, cycle, 0, None, format!("header error ({msg})"), show_err(&other)),
            },
            GoldenEnd::Integrity(msg) => match error {
                Some(e) if e.code == ErrorCode::Integrity => {}
                Some(e) if e.code == ErrorCode::VertexInvalid && g.vertex_errors.contains(&e.detail) => {}
                other => self.fail(Channel::End, cycle, 0, None, format!("integrity error ({msg})"), show_err(&other)),
            },
            GoldenEnd::Command { command, message, .. } => match error {
                Some(e) if e.code != ErrorCode::VertexInvalid && e.command == *command => {}
                Some(e) if e.code == ErrorCode::VertexInvalid && g.vertex_errors.contains(&e.detail) => {}
                other => self.fail(
                    Channel::End,
                    cycle,
                    0,
                    Some(*command),
                    format!("error at command {command} ({message})"),
                    show_err(&other),
                ),
            },
        }
        self.mismatch.as_ref()
    }

    /// Events delivered so far: (triangles, suppressed, vertices).
    pub fn delivered(&self) -> (usize, usize, usize) {
        (self.tri, self.sup, self.vtx)
    }
}
/// One run of the model under the scoreboard.
#[derive(Clone, Debug)]
pub struct Verdict {
    pub perf: Perf,
    pub done: bool,
    pub error: Option<ErrorInfo>,
    pub mismatch: Option<Mismatch>,
    pub coverage: Coverage,
    /// Checksum of the live triangles in order (CRC-32 of their vertex ids, little-endian).
    pub checksum: u32,
    pub triangles: u64,
}

impl Verdict {
    pub fn passed(&self) -> bool {
        self.mismatch.is_none()
    }
}

/// Runs the model on `bytes` with `cfg` and the stimulus, scoring every cycle against `g`. Stops at the
/// model's done/error (the watchdog bounds the run) or at the first mismatch.
pub fn verify(
    cfg: &Config,
    bytes: &[u8],
    g: &Golden,
    stim: &Stimulus,
    hardware_limit: bool,
) -> Result<Verdict, rtl_model::ConfigError> {
    verify_bounded(cfg, bytes, g, stim, hardware_limit, u64::MAX, &mut |_, _| {})
}

/// [`verify`] that stops after `max_cycles` cycles (the verdict then has neither `done` nor an error,
/// and the scoreboard's end-of-run checks are not made), calling `tick(cycle, commands retired)` every
/// 2^20 cycles.
pub fn verify_bounded(
    cfg: &Config,
    bytes: &[u8],
    g: &Golden,
    stim: &Stimulus,
    hardware_limit: bool,
    max_cycles: u64,
    tick: &mut dyn FnMut(u64, u64),
) -> Result<Verdict, rtl_model::ConfigError> {
    let mut m = Model::new(cfg, bytes)?;
    let mut sb = Scoreboard::new(g);
    let mut cov = Coverage::default();
    let mut pat = stim.pattern();
    let mut crc = crc32fast::Hasher::new();
    let mut triangles = 0;
    loop {
        let cycle = m.cycle();
        if cycle.0 >= max_cycles {
            let cov = cov; // not finished: no end-of-run bins
            return Ok(Verdict {
                perf: *m.perf(),
                done: false,
                error: None,
                mismatch: sb.mismatch().cloned(),
                coverage: cov,
                checksum: crc.finalize(),
                triangles,
            });
        }
        if cycle.0 & ((1 << 20) - 1) == 0 && cycle.0 > 0 {
            tick(cycle.0, m.perf().commands);
        }
        let (tri_ready, vtx_ready, mem_ready) = pat.next_cycle();
        let o = m.clock(Inputs { rst: false, tri_ready, vtx_ready, mem_ready });
        cov.observe(g, &o);
        if let Some(t) = o.tri {
            triangles += 1;
            for v in t.v {
                crc.update(&v.to_le_bytes());
            }
        }
        if !sb.observe(cycle, &o) || o.done || o.error {
            break;
        }
    }
    let (done, error) = (m.done(), m.error());
    sb.finish(m.cycle(), done, error, hardware_limit);
    cov.finish(m.perf(), cfg, error);
    Ok(Verdict {
        perf: *m.perf(),
        done,
        error,
        mismatch: sb.mismatch().cloned(),
        coverage: cov,
        checksum: crc.finalize(),
        triangles,
    })
}
