//! The scoreboard: the cycle model's outputs against the golden decoder's, event by event — live
//! triangles in order with their vertex ids and command index, the faces the status-bit filter
//! suppressed, the vertex channel, and how the run ends. Pure: no I/O; the CLI prints the report.

use rtl_model::{Config, Cycle, ErrorCode, ErrorInfo, Inputs, Model, Op, Outputs, Perf, Triangle, VertexRecord};
use serde::{Deserialize, Serialize};
use sw::command::{parse_command, CodeContext, Command, Corner};
use sw::generate::SplitMix64;
use sw::{Event, Opcode};

/// The model's name for a golden opcode.
pub fn op_of(o: Opcode) -> Op {
    match o {
        Opcode::New => Op::New,
        Opcode::CloseRight => Op::CloseRight,
        Opcode::CloseLeft => Op::CloseLeft,
        Opcode::Ref => Op::Ref,
        Opcode::Null => Op::Null,
        Opcode::Old => Op::Old,
        Opcode::CloseBoth => Op::CloseBoth,
        Opcode::Start => Op::Start,
        Opcode::End => Op::End,
    }
}

/// One command as the golden decoder saw it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GoldenCommand {
    pub op: Op,
    /// Bit offset in the command stream.
    pub bit: u64,
    /// The status bit (face commands of streams with status bits).
    pub status: bool,
    /// A START whose corners are all explicit instances (OLD): an appended component (add-face).
    pub appended: bool,
    /// The command refers to an explicit vertex instance (OLD, or a START with an OLD corner).
    pub instance: bool,
}

/// How the golden decoder ended.
#[derive(Clone, Debug, PartialEq)]
pub enum GoldenEnd {
    Decoded,
    /// Rejected before any command (header, length): the model must reject it too.
    Rejected(String),
    /// The stored CRC-32 is wrong. The model checks it as the stream streams past, so it may emit the
    /// stream's triangles before it raises the integrity error: the expected events are those of the
    /// stream with its CRC recomputed.
    Integrity(String),
    /// Failed at a command: the model must fail at the same command.
    Command { command: u64, bit: u64, message: String },
}

impl std::fmt::Display for GoldenEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GoldenEnd::Decoded => f.write_str("decoded"),
            GoldenEnd::Rejected(m) => write!(f, "rejected: {m}"),
            GoldenEnd::Integrity(m) => f.write_str(m),
            GoldenEnd::Command { command, bit, message } => write!(f, "command {command} at bit {bit}: {message}"),
        }
    }
}

/// What the golden decoder says a stream holds.
#[derive(Clone, Debug)]
pub struct Golden {
    pub live: Vec<Triangle>,
    pub suppressed: Vec<Triangle>,
    pub vertices: Vec<VertexRecord>,
    /// Every command decoded, by index.
    pub commands: Vec<GoldenCommand>,
    pub end: GoldenEnd,
    /// The header's max_frontier (0 when the header was rejected).
    pub max_frontier: u32,
}

impl Golden {
    /// Decodes `bytes` with the golden decoder.
    pub fn decode(bytes: &[u8]) -> Golden {
        match sw::Decoder::new(bytes) {
            Ok(_) => Self::decode_checked(bytes, GoldenEnd::Decoded),
            Err(sw::FormatError::CrcMismatch { stored, computed }) => {
                let mut fixed = bytes.to_vec();
                let n = fixed.len();
                fixed[n - 4..].copy_from_slice(&computed.to_le_bytes());
                let msg = format!("integrity check failed: stored CRC-32 {stored:08x}, computed {computed:08x}");
                let mut g = Self::decode_checked(&fixed, GoldenEnd::Integrity(msg.clone()));
                if g.end == GoldenEnd::Decoded {
                    g.end = GoldenEnd::Integrity(msg);
                }
                g
            }
            Err(e) => Golden {
                live: Vec::new(),
                suppressed: Vec::new(),
                vertices: Vec::new(),
                commands: Vec::new(),
                end: GoldenEnd::Rejected(e.to_string()),
                max_frontier: 0,
            },
        }
    }

    fn decode_checked(bytes: &[u8], end_if_ok: GoldenEnd) -> Golden {
        let mut d = sw::Decoder::new(bytes).expect("checked by the caller");
        let h = *d.header();
        let ctx = CodeContext { status_bits: h.status_bits(), vertex_id_bits: h.vertex_id_bits() };
        let cmds = &bytes[h.command_offset()..bytes.len() - sw::format::CRC_LEN];
        let mut g = Golden {
            live: Vec::new(),
            suppressed: Vec::new(),
            vertices: Vec::new(),
            commands: Vec::new(),
            end: GoldenEnd::Decoded,
            max_frontier: h.max_frontier,
        };
        loop {
            let bit = d.bit();
            match d.step() {
                Ok(Event::Triangle { v, deleted, op, command, bit }) => {
                    let t = Triangle { v, op: op_of(op), command, deleted };
                    if deleted {
                        g.suppressed.push(t);
                    } else {
                        g.live.push(t);
                    }
                    let (mut appended, mut instance) = (false, op == Opcode::Old);
                    if op == Opcode::Start {
                        let mut r = sw::bits::BitReader::at(cmds, h.command_bits, bit);
                        if let Ok(Command::Start { corners, .. }) = parse_command(&mut r, &ctx) {
                            let old = corners.iter().filter(|c| matches!(c, Corner::Old(_))).count();
                            appended = old == 3;
                            instance = old > 0;
                        }
                    }
                    g.commands.push(GoldenCommand { op: op_of(op), bit, status: deleted, appended, instance });
                }
                Ok(Event::NullEdge { bit, .. }) => {
                    g.commands.push(GoldenCommand { op: Op::Null, bit, status: false, appended: false, instance: false })
                }
                Ok(Event::Finished) => {
                    g.commands.push(GoldenCommand { op: Op::End, bit, status: false, appended: false, instance: false });
                    g.end = end_if_ok;
                    break;
                }
                Err(e) => {
                    g.end = GoldenEnd::Command { command: e.command, bit: e.bit, message: e.to_string() };
                    break;
                }
            }
        }
        // The vertex channel streams the whole array whatever the commands do (a run that fails
        // delivers a prefix of it).
        {
            for i in 0..h.vertex_count {
                if let Some((q, colour)) = d.vertex_record(i) {
                    g.vertices.push(VertexRecord { index: i, q, colour });
                }
            }
        }
        g
    }

    /// Bit offset of command `c`, when the golden decoder reached it.
    pub fn bit_of(&self, c: u64) -> Option<u64> {
        self.commands.get(c as usize).map(|k| k.bit)
    }
}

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

    fn fail(&mut self, channel: Channel, cycle: Cycle, index: usize, command: Option<u64>, expected: String, actual: String) {
        if self.mismatch.is_none() {
            let bit = command.and_then(|c| self.g.bit_of(c));
            self.mismatch = Some(Mismatch { channel, cycle: cycle.0, index: index as u64, command, bit, expected, actual });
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
                None => self.fail(Channel::Triangle, cycle, self.tri, Some(t.command), "no more triangles".into(), show_tri(&t)),
            }
            self.tri += 1;
        }
        if let Some(t) = o.suppressed {
            match self.g.suppressed.get(self.sup) {
                Some(e) if *e == t => {}
                Some(e) => self.fail(Channel::Suppressed, cycle, self.sup, Some(e.command), show_tri(e), show_tri(&t)),
                None => {
                    self.fail(Channel::Suppressed, cycle, self.sup, Some(t.command), "no more deleted faces".into(), show_tri(&t))
                }
            }
            self.sup += 1;
        }
        if let Some(v) = o.vtx {
            match self.g.vertices.get(self.vtx) {
                Some(e) if *e == v => {}
                Some(e) => self.fail(Channel::Vertex, cycle, self.vtx, None, show_vtx(e), show_vtx(&v)),
                None => self.fail(Channel::Vertex, cycle, self.vtx, None, "no more vertex records".into(), show_vtx(&v)),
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
    pub fn finish(&mut self, cycle: Cycle, done: bool, error: Option<ErrorInfo>, hardware_limit: bool) -> Option<&Mismatch> {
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
                    let expected = format!("{} triangles, {} deleted, {} vertices", g.live.len(), g.suppressed.len(), g.vertices.len());
                    let actual = format!("{} triangles, {} deleted, {} vertices", self.tri, self.sup, self.vtx);
                    self.fail(Channel::End, cycle, 0, None, expected, actual);
                }
            }
            GoldenEnd::Rejected(msg) => match error {
                Some(e) if matches!(e.code, ErrorCode::HeaderInvalid | ErrorCode::Integrity) => {}
                other => self.fail(Channel::End, cycle, 0, None, format!("header error ({msg})"), show_err(&other)),
            },
            GoldenEnd::Integrity(msg) => match error {
                Some(e) if e.code == ErrorCode::Integrity => {}
                other => self.fail(Channel::End, cycle, 0, None, format!("integrity error ({msg})"), show_err(&other)),
            },
            GoldenEnd::Command { command, message, .. } => match error {
                Some(e) if e.command == *command => {}
                other => self.fail(Channel::End, cycle, 0, Some(*command), format!("error at command {command} ({message})"), show_err(&other)),
            },
        }
        self.mismatch.as_ref()
    }

    /// Events delivered so far: (triangles, suppressed, vertices).
    pub fn delivered(&self) -> (usize, usize, usize) {
        (self.tri, self.sup, self.vtx)
    }
}

/// The seeded stimulus of a run: how often each downstream port is ready, in runs of random length
/// (bursts of back-pressure, as a real consumer gives). The same seed gives the same pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stimulus {
    pub seed: u64,
    /// Probability (per 256) that the triangle port is ready in a run; 256 = always ready.
    pub tri_ready: u32,
    pub vtx_ready: u32,
    /// Mean run length in cycles (1 = independent every cycle).
    pub burst: u32,
    /// Probability (per 256) that the memory accepts a request in a run (latency jitter); 256, the
    /// default, = always.
    #[serde(default = "always_ready")]
    pub mem_ready: u32,
}

fn always_ready() -> u32 {
    256
}

impl Stimulus {
    pub const ALWAYS_READY: Stimulus = Stimulus { seed: 0, tri_ready: 256, vtx_ready: 256, burst: 1, mem_ready: 256 };

    /// A random back-pressure and memory-jitter pattern drawn from `seed`.
    pub fn random(seed: u64) -> Stimulus {
        let mut r = SplitMix64(seed ^ 0x5717_0000);
        Stimulus {
            seed,
            tri_ready: 64 + r.below(193) as u32,
            vtx_ready: 64 + r.below(193) as u32,
            burst: 1 + r.below(16) as u32,
            mem_ready: 96 + r.below(161) as u32,
        }
    }

    /// The ready pattern: call once per cycle, in order.
    pub fn pattern(&self) -> ReadyPattern {
        ReadyPattern { s: *self, rng: SplitMix64(self.seed), left: [0; 3], state: [true; 3] }
    }
}

/// A [`Stimulus`] unrolled cycle by cycle.
#[derive(Clone, Debug)]
pub struct ReadyPattern {
    s: Stimulus,
    rng: SplitMix64,
    left: [u32; 3],
    state: [bool; 3],
}

impl ReadyPattern {
    /// (tri_ready, vtx_ready, mem_ready) for the next cycle.
    pub fn next(&mut self) -> (bool, bool, bool) {
        let p = [self.s.tri_ready, self.s.vtx_ready, self.s.mem_ready];
        for i in 0..3 {
            if p[i] >= 256 {
                self.state[i] = true;
                continue;
            }
            if self.left[i] == 0 {
                self.state[i] = (self.rng.below(256) as u32) < p[i];
                self.left[i] = 1 + self.rng.below(2 * self.s.burst.max(1) as u64 - 1) as u32;
            }
            self.left[i] -= 1;
        }
        (self.state[0], self.state[1], self.state[2])
    }
}

/// A random hardware configuration (valid, with a RAM deep enough for a frontier of `min_depth`).
pub fn random_config(seed: u64, min_depth: u32) -> Config {
    let mut r = SplitMix64(seed ^ 0xc0f1_9000);
    let mut c = Config::default();
    c.mem.word_bytes = [1, 2, 4, 8, 16][r.below(5) as usize];
    c.mem.read_latency = 1 + r.below(48) as u32;
    c.mem.max_outstanding = 1 + r.below(24) as u32;
    c.cmd_fifo_words = 2 + r.below(30) as u32;
    c.vtx_fifo_words = 2 + r.below(40) as u32;
    c.cmd_queue = 2 + r.below(7) as u32;
    let depth_min = min_depth.max(8).next_power_of_two();
    c.frontier.depth = (depth_min << r.below(3)).min(1 << 24);
    c.frontier.head_window = 4 + r.below(13) as u32;
    c.frontier.tail_buffer = 6 + r.below(11) as u32;
    c.frontier.tail_keep = 1 + r.below(c.frontier.tail_buffer as u64 - 3) as u32;
    c.frontier.max_skip = 1 + r.below(16) as u32;
    c.out_fifo = 2 + r.below(30) as u32;
    c.vtx_out_fifo = 2 + r.below(30) as u32;
    c.vertex_before_triangle = r.below(2) == 0;
    debug_assert!(c.validate().is_ok(), "{c:?}");
    c
}

/// One run of the model under the scoreboard.
#[derive(Clone, Debug)]
pub struct Verdict {
    pub perf: Perf,
    pub done: bool,
    pub error: Option<ErrorInfo>,
    pub mismatch: Option<Mismatch>,
    pub coverage: crate::coverage::Coverage,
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
pub fn verify(cfg: &Config, bytes: &[u8], g: &Golden, stim: &Stimulus, hardware_limit: bool) -> Result<Verdict, rtl_model::ConfigError> {
    verify_bounded(cfg, bytes, g, stim, hardware_limit, u64::MAX, &mut |_| {})
}

/// [`verify`] that stops after `max_cycles` cycles (the verdict then has neither `done` nor an error,
/// and the scoreboard's end-of-run checks are not made), calling `tick(cycle)` every 2^20 cycles.
pub fn verify_bounded(
    cfg: &Config,
    bytes: &[u8],
    g: &Golden,
    stim: &Stimulus,
    hardware_limit: bool,
    max_cycles: u64,
    tick: &mut dyn FnMut(u64),
) -> Result<Verdict, rtl_model::ConfigError> {
    let mut m = Model::new(cfg, bytes)?;
    let mut sb = Scoreboard::new(g);
    let mut cov = crate::coverage::Coverage::default();
    let mut pat = stim.pattern();
    let mut crc = crc32fast::Hasher::new();
    let mut triangles = 0;
    loop {
        let cycle = m.cycle();
        if cycle.0 >= max_cycles {
            let cov = cov; // not finished: no end-of-run bins
            return Ok(Verdict { perf: *m.perf(), done: false, error: None, mismatch: sb.mismatch().cloned(), coverage: cov, checksum: crc.finalize(), triangles });
        }
        if cycle.0 & ((1 << 20) - 1) == 0 && cycle.0 > 0 {
            tick(cycle.0);
        }
        let (tri_ready, vtx_ready, mem_ready) = pat.next();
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
    Ok(Verdict { perf: *m.perf(), done, error, mismatch: sb.mismatch().cloned(), coverage: cov, checksum: crc.finalize(), triangles })
}
