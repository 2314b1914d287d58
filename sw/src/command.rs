//! BFT commands and their prefix codes. Parsing is pure: it reads a copy of the bit reader and returns the
//! command with the reader advanced; nothing else changes.

use crate::bits::{BitReader, BitWriter, OutOfBits};
use crate::format::CommandErrorKind;

/// The command kinds, in the order of their codes' lengths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub enum Opcode {
    /// Triangle with a new vertex.
    New,
    /// Triangle with the vertex after the current edge (F[2]).
    CloseRight,
    /// Triangle with the tail vertex.
    CloseLeft,
    /// Triangle with a vertex named by its frontier offset.
    Ref,
    /// The current edge has no unvisited triangle.
    Null,
    /// Triangle with a vertex named by its id.
    Old,
    /// The last triangle of a three-entry frontier.
    CloseBoth,
    /// Seed triangle of a new component.
    Start,
    /// End of the stream.
    End,
}

impl Opcode {
    /// Every opcode, in code-table order.
    pub const ALL: [Opcode; 9] = [
        Opcode::New,
        Opcode::CloseRight,
        Opcode::CloseLeft,
        Opcode::Ref,
        Opcode::Null,
        Opcode::Old,
        Opcode::CloseBoth,
        Opcode::Start,
        Opcode::End,
    ];

    /// The opcode's name as the format documents it (`CLOSE_RIGHT`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Opcode::New => "NEW",
            Opcode::CloseRight => "CLOSE_RIGHT",
            Opcode::CloseLeft => "CLOSE_LEFT",
            Opcode::Null => "NULL",
            Opcode::Ref => "REF",
            Opcode::Old => "OLD",
            Opcode::CloseBoth => "CLOSE_BOTH",
            Opcode::Start => "START",
            Opcode::End => "END",
        }
    }

    /// The code: `rank` ones then a zero; the last opcode is `rank` ones with no zero.
    pub fn rank(self) -> u32 {
        self as u32
    }

    /// Length of the opcode's code in bits.
    pub fn code_len(self) -> u32 {
        let r = self.rank();
        if r == MAX_RANK {
            r
        } else {
            r + 1
        }
    }

    /// Commands that enumerate a face carry a status bit right after their opcode.
    pub fn enumerates_face(self) -> bool {
        !matches!(self, Opcode::Null | Opcode::End)
    }
}

const MAX_RANK: u32 = 8;

/// A seed-triangle corner: a vertex appearing for the first time, or one seen before.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    /// A vertex not seen before (the next id).
    New,
    /// A vertex seen before, by id.
    Old(u32),
}

/// One parsed command. `status` is the status bit (true = face deleted); streams without status bits
/// parse it as false.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum Command {
    /// NEW, with its face's status bit.
    New { status: bool },
    /// CLOSE_RIGHT, with its face's status bit.
    CloseRight { status: bool },
    /// CLOSE_LEFT, with its face's status bit.
    CloseLeft { status: bool },
    /// CLOSE_BOTH, with its face's status bit.
    CloseBoth { status: bool },
    /// NULL.
    Null,
    /// Third vertex at signed frontier distance `offset` (from the head if positive, from the tail if
    /// negative); `kill_right` / `kill_left` mark the twin edge pairs dead.
    Ref { status: bool, offset: i64, kill_right: bool, kill_left: bool },
    /// OLD, with its face's status bit and the vertex id.
    Old { status: bool, vertex: u32 },
    /// START, with its face's status bit and the seed's three corners.
    Start { status: bool, corners: [Corner; 3] },
    /// END.
    End,
}

impl Command {
    /// The command's opcode.
    pub fn opcode(&self) -> Opcode {
        match self {
            Command::New { .. } => Opcode::New,
            Command::CloseRight { .. } => Opcode::CloseRight,
            Command::CloseLeft { .. } => Opcode::CloseLeft,
            Command::CloseBoth { .. } => Opcode::CloseBoth,
            Command::Null => Opcode::Null,
            Command::Ref { .. } => Opcode::Ref,
            Command::Old { .. } => Opcode::Old,
            Command::Start { .. } => Opcode::Start,
            Command::End => Opcode::End,
        }
    }

    /// The face's status bit (false for commands without a face).
    pub fn status(&self) -> bool {
        match *self {
            Command::New { status }
            | Command::CloseRight { status }
            | Command::CloseLeft { status }
            | Command::CloseBoth { status }
            | Command::Ref { status, .. }
            | Command::Old { status, .. }
            | Command::Start { status, .. } => status,
            Command::Null | Command::End => false,
        }
    }
}

/// What the parser needs to know about the stream: whether status bits are present and the width of a
/// vertex id.
#[derive(Clone, Copy, Debug)]
pub struct CodeContext {
    /// Face commands carry a status bit.
    pub status_bits: bool,
    /// Bits of an OLD vertex id.
    pub vertex_id_bits: u32,
}

/// The REF payload's short forms, (offset, kill_right, kill_left): measured on the paper's meshes, these
/// cover 60-70% (two-bit codes `0x`) and another 10-15% (five-bit codes `10xxx`) of all REFs.
pub const REF_SHORT: [(i64, bool, bool); 2] = [(-2, true, false), (3, false, true)];
/// The REF payloads with a short code: (signed offset, kill_right, kill_left).
pub const REF_NEAR: [(i64, bool, bool); 8] = [
    (3, false, false),
    (4, false, false),
    (-3, true, false),
    (4, false, true),
    (5, false, true),
    (-3, false, false),
    (-2, false, false),
    (5, false, false),
];

/// REF payload: `0s` short form s; `10nnn` near form n; `11 R L S gamma(m)` general form with twin-kill
/// bits R and L, sign S and magnitude m >= 1 (m = d - 1 from the head, m = -d from the tail).
fn write_ref(w: &mut BitWriter, d: i64, kill_right: bool, kill_left: bool) {
    let key = (d, kill_right, kill_left);
    if let Some(i) = REF_SHORT.iter().position(|&k| k == key) {
        w.write(i as u64, 2);
    } else if let Some(i) = REF_NEAR.iter().position(|&k| k == key) {
        w.write(0b10_000 | i as u64, 5);
    } else {
        w.write(0b11, 2);
        w.write_bit(kill_right);
        w.write_bit(kill_left);
        let (neg, m) = if d < 0 { (true, (-d) as u64) } else { (false, (d - 1) as u64) };
        w.write_bit(neg);
        w.write_gamma(m);
    }
}

/// Parses a REF payload; Ok(None) for a magnitude no frontier can have.
fn read_ref(r: &mut BitReader) -> Result<Option<(i64, bool, bool)>, OutOfBits> {
    if !r.read_bit()? {
        return Ok(Some(REF_SHORT[r.read(1)? as usize]));
    }
    if !r.read_bit()? {
        return Ok(Some(REF_NEAR[r.read(3)? as usize]));
    }
    let kill_right = r.read_bit()?;
    let kill_left = r.read_bit()?;
    let neg = r.read_bit()?;
    let m = r.read_gamma()?;
    if m == 0 || m > (1 << 31) {
        return Ok(None);
    }
    Ok(Some((if neg { -(m as i64) } else { m as i64 + 1 }, kill_right, kill_left)))
}

/// Writes one command.
pub fn write_command(w: &mut BitWriter, ctx: &CodeContext, cmd: &Command) {
    let op = cmd.opcode();
    let r = op.rank();
    // The head in one write: `r` ones, the terminating zero (but after the longest code) and the
    // status bit (MAX_RANK + 1 <= 9 bits).
    let (mut code, mut len) = if r == MAX_RANK { ((1u64 << r) - 1, r) } else { (((1u64 << r) - 1) << 1, r + 1) };
    if op.enumerates_face() && ctx.status_bits {
        code = code << 1 | cmd.status() as u64;
        len += 1;
    }
    w.write(code, len);
    match *cmd {
        Command::Ref { offset, kill_right, kill_left, .. } => write_ref(w, offset, kill_right, kill_left),
        Command::Old { vertex, .. } => w.write(vertex as u64, ctx.vertex_id_bits),
        Command::Start { corners, .. } => {
            for c in corners {
                match c {
                    Corner::New => w.write_bit(false),
                    Corner::Old(v) => {
                        w.write_bit(true);
                        w.write(v as u64, ctx.vertex_id_bits);
                    }
                }
            }
        }
        _ => {}
    }
}

fn trunc(e: OutOfBits) -> CommandErrorKind {
    CommandErrorKind::Truncated { needed: e.needed, left: e.left }
}

/// Parses one command at `r`'s position. Pure: `r` is advanced only on success.
#[inline(always)]
pub fn parse_command(r: &mut BitReader, ctx: &CodeContext) -> Result<Command, CommandErrorKind> {
    let mut c = *r;
    let (op, status) = parse_head(&mut c, ctx)?;
    let cmd = parse_payload(&mut c, ctx, op, status)?;
    *r = c;
    Ok(cmd)
}

/// Parses the opcode and, for a face command in a stream with status bits, the status bit.
#[inline(always)]
pub fn parse_head(c: &mut BitReader, ctx: &CodeContext) -> Result<(Opcode, bool), CommandErrorKind> {
    /// Per leading-ones count: the opcode, its code length, and whether it carries a status bit.
    const HEAD: [(Opcode, u32, bool); 9] = {
        let mut t = [(Opcode::New, 0, false); 9];
        let mut r = 0;
        while r < 9 {
            let op = Opcode::ALL[r];
            let len = if r as u32 == MAX_RANK { r as u32 } else { r as u32 + 1 };
            t[r] = (op, len, !matches!(op, Opcode::Null | Opcode::End));
            r += 1;
        }
        t
    };
    let w = c.peek64();
    let (op, code_len, face) = HEAD[(!w).leading_zeros().min(MAX_RANK) as usize];
    let has_status = ctx.status_bits && face;
    let len = code_len + has_status as u32;
    if len as u64 > c.left() {
        // A cut-off prefix, or a status bit missing after a complete one.
        return Err(trunc(OutOfBits { needed: len, left: c.left() }));
    }
    let status = has_status && (w << code_len) >> 63 != 0;
    c.consume(len).map_err(trunc)?;
    Ok((op, status))
}

/// Parses what follows the opcode (and status bit) of `op`.
#[inline(always)]
pub fn parse_payload(
    c: &mut BitReader,
    ctx: &CodeContext,
    op: Opcode,
    status: bool,
) -> Result<Command, CommandErrorKind> {
    Ok(match op {
        Opcode::New => Command::New { status },
        Opcode::CloseRight => Command::CloseRight { status },
        Opcode::CloseLeft => Command::CloseLeft { status },
        Opcode::CloseBoth => Command::CloseBoth { status },
        Opcode::Null => Command::Null,
        Opcode::End => Command::End,
        Opcode::Ref => {
            let (offset, kill_right, kill_left) = read_ref(c).map_err(trunc)?.ok_or(CommandErrorKind::BadOpcode)?;
            Command::Ref { status, offset, kill_right, kill_left }
        }
        Opcode::Old => {
            let vertex = c.read(ctx.vertex_id_bits).map_err(trunc)? as u32;
            Command::Old { status, vertex }
        }
        Opcode::Start => {
            let mut corners = [Corner::New; 3];
            for corner in &mut corners {
                if c.read_bit().map_err(trunc)? {
                    *corner = Corner::Old(c.read(ctx.vertex_id_bits).map_err(trunc)? as u32);
                }
            }
            Command::Start { status, corners }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_round_trips() {
        for status_bits in [false, true] {
            let ctx = CodeContext { status_bits, vertex_id_bits: 17 };
            let cmds = vec![
                Command::New { status: status_bits },
                Command::CloseRight { status: false },
                Command::CloseLeft { status: status_bits },
                Command::CloseBoth { status: false },
                Command::Null,
                Command::Ref { status: false, offset: 2, kill_right: true, kill_left: false },
                Command::Ref { status: status_bits, offset: -1, kill_right: false, kill_left: true },
                Command::Ref { status: false, offset: -300, kill_right: false, kill_left: false },
                Command::Ref { status: false, offset: 1000, kill_right: true, kill_left: true },
                Command::Ref { status: status_bits, offset: 3, kill_right: false, kill_left: true },
                Command::Ref { status: false, offset: -3, kill_right: false, kill_left: false },
                Command::Ref { status: false, offset: 4, kill_right: true, kill_left: true },
                Command::Old { status: false, vertex: 131_071 },
                Command::Start { status: status_bits, corners: [Corner::New, Corner::Old(5), Corner::New] },
                Command::End,
            ];
            let mut w = BitWriter::new();
            for c in &cmds {
                w.write(0, 0);
                write_command(&mut w, &ctx, c);
            }
            let (bytes, len) = w.finish();
            let mut r = BitReader::new(&bytes, len);
            for c in &cmds {
                assert_eq!(parse_command(&mut r, &ctx).unwrap(), *c);
            }
            assert_eq!(r.left(), 0);
        }
    }
}
