//! The golden record: what the golden decoder (sw) makes of a stream, command by command, in the
//! cycle model's terms — each command's kind, bit offset, status bit and component kind, the live and
//! suppressed triangles, the vertex records, and how the decode ends. The scoreboard and the coverage
//! both read it.

use rtl_model::{Op, Triangle, VertexRecord};
use sw::command::{parse_command, CodeContext, Command, Corner};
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
    Command {
        command: u64,
        bit: u64,
        message: String,
    },
    /// Format version 2: the commands decode but the vertex or override section is malformed; the
    /// model must stop with `vertex_invalid` (detail: the vertex, or the override's id).
    Vertex {
        vertex: u64,
        message: String,
    },
}

impl std::fmt::Display for GoldenEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GoldenEnd::Decoded => f.write_str("decoded"),
            GoldenEnd::Rejected(m) => write!(f, "rejected: {m}"),
            GoldenEnd::Integrity(m) => f.write_str(m),
            GoldenEnd::Command { command, bit, message } => write!(f, "command {command} at bit {bit}: {message}"),
            GoldenEnd::Vertex { message, .. } => f.write_str(message),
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
    /// Format version 2: the details (vertex, or override id) of the vertex-section and override-section
    /// errors the golden decoder found; the model may stop at any of them (its vertex channel runs
    /// beside the commands).
    pub vertex_errors: Vec<u64>,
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
                vertex_errors: Vec::new(),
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
            vertex_errors: Vec::new(),
        };
        let mut intro = sw::positions::Introductions::default();
        loop {
            let bit = d.bit();
            match d.step() {
                Ok(Event::Triangle { v, deleted, op, command, bit }) => {
                    intro.face(op, v);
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
                Ok(Event::NullEdge { bit, .. }) => g.commands.push(GoldenCommand {
                    op: Op::Null,
                    bit,
                    status: false,
                    appended: false,
                    instance: false,
                }),
                Ok(Event::Finished) => {
                    g.commands.push(GoldenCommand {
                        op: Op::End,
                        bit,
                        status: false,
                        appended: false,
                        instance: false,
                    });
                    g.end = end_if_ok;
                    break;
                }
                Err(e) => {
                    g.end = GoldenEnd::Command { command: e.command, bit: e.bit, message: e.to_string() };
                    break;
                }
            }
        }
        if h.version >= 2 {
            g.vertices_v2(&h, bytes, intro.predictors());
            return g;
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

    /// Version 2's records: the section decoded with the faces' predictions up to its first error,
    /// the override records before theirs applied. A run delivers a prefix of them.
    fn vertices_v2(&mut self, h: &sw::Header, bytes: &[u8], preds: &[sw::positions::Predictor]) {
        use sw::positions as pos;
        let section = &bytes[h.vertex_array_offset()..h.command_offset()];
        let (mut values, verr) = pos::decode_section_partial(h, section, preds);
        let (overrides, oerr) = pos::decode_overrides_partial(h, pos::override_section(h, bytes));
        let n = values.len();
        for ov in overrides.iter().filter(|ov| (ov.id as usize) < n) {
            values[ov.id as usize][..3].copy_from_slice(&ov.q);
        }
        self.vertices = values
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (q, colour) = pos::record_of_values(v);
                VertexRecord { index: i as u32, q, colour: if h.colours() { colour } else { 0 } }
            })
            .collect();
        let mut first = None;
        for e in [verr, oerr].into_iter().flatten() {
            if let sw::FormatError::BadVertex { vertex, .. } = e {
                self.vertex_errors.push(vertex as u64);
                first.get_or_insert((vertex as u64, e.to_string()));
            }
        }
        if let (GoldenEnd::Decoded, Some((vertex, message))) = (&self.end, first) {
            self.end = GoldenEnd::Vertex { vertex, message };
        }
    }

    /// Bit offset of command `c`, when the golden decoder reached it.
    pub fn bit_of(&self, c: u64) -> Option<u64> {
        self.commands.get(c as usize).map(|k| k.bit)
    }
}
