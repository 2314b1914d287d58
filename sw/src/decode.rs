//! The golden decoder: the simple, readable reference that the cycle model and the editor are judged
//! against. Sans-IO: [`Decoder::step`] yields one event per command; [`decode_all`] collects them.
//! Every read is fallible, nothing is sized from an unchecked header field, and a decoder that hit an
//! error stays failed.

use crate::bits::BitReader;
use crate::command::{parse_head, parse_payload, CodeContext, Command, Corner, Opcode};
use crate::format::{self, CommandError, CommandErrorKind, FormatError, Header, StreamError, CRC_LEN};
use crate::frontier::{offset_from_signed, Frontier};
use crate::mesh::Mesh;

/// One decoded event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum Event {
    /// A face. `deleted` is its status bit: a deleted face updates the frontier but is not rendered.
    Triangle { v: [u32; 3], deleted: bool, op: Opcode, command: u64, bit: u64 },
    /// A NULL: the current edge has no unvisited triangle.
    NullEdge { command: u64, bit: u64 },
    /// End of the stream; every later `step` returns `Finished` again.
    Finished,
}

/// The decoder's state between commands.
#[derive(Clone, Debug)]
pub struct Decoder<'a> {
    header: Header,
    ctx: CodeContext,
    reader: BitReader<'a>,
    vertex_bytes: &'a [u8],
    frontier: Frontier,
    next_vertex: u32,
    command: u64,
    triangles: u64,
    deleted: u64,
    components: u64,
    /// Components seeded by three vertices seen before (what add-face appends).
    old_seeds: u64,
    in_component: bool,
    finished: bool,
    failed: Option<CommandError>,
    /// Finished or failed: `step` has nothing more to decode.
    halted: bool,
    /// Resumed mid-stream: the whole-stream counts cannot be checked at END.
    partial: bool,
    /// Largest frontier length reached.
    max_frontier: u32,
}

/// Where a resumed decode starts: the decoder's state before a command, as a location map records it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ResumePoint {
    /// Bit offset of the command in the command stream.
    pub bit: u64,
    /// Index of the command.
    pub command: u64,
    /// Frontier length and push/pop counts before the command (implicit steps not yet run).
    pub frontier_len: u32,
    /// Pops so far (the push number of the head).
    pub pops: u64,
    /// Index of the next vertex a NEW introduces.
    pub next_vertex: u32,
    /// Whether the command lies inside a component (after its START).
    pub in_component: bool,
}

impl<'a> Decoder<'a> {
    /// Resumes decoding mid-stream on a dummy frontier (the paper's incremental decompression):
    /// `frontier` holds `point.frontier_len` entries, of unknown vertex unless the caller knows better.
    /// The header is parsed but the CRC is not checked (the caller holds a stream it verified).
    pub fn resume(bytes: &'a [u8], point: &ResumePoint, frontier: Frontier) -> Result<Self, FormatError> {
        let header = Header::parse(bytes)?;
        let body = &bytes[..bytes.len() - CRC_LEN];
        let (voff, coff) = (header.vertex_array_offset(), header.command_offset());
        let ctx = CodeContext { status_bits: header.status_bits(), vertex_id_bits: header.vertex_id_bits() };
        Ok(Decoder {
            header,
            ctx,
            reader: BitReader::at(&body[coff..], header.command_bits, point.bit),
            vertex_bytes: &body[voff..coff],
            frontier,
            next_vertex: point.next_vertex,
            command: point.command,
            triangles: 0,
            deleted: 0,
            components: 0,
            old_seeds: 0,
            in_component: point.in_component,
            finished: false,
            failed: None,
            halted: false,
            partial: true,
            max_frontier: 0,
        })
    }

    /// The state before the next command, for a location map.
    pub fn resume_point(&self) -> ResumePoint {
        ResumePoint {
            bit: self.reader.pos(),
            command: self.command,
            frontier_len: self.frontier.len() as u32,
            pops: self.frontier.pops(),
            next_vertex: self.next_vertex,
            in_component: self.in_component,
        }
    }

    /// Ends the decoder, handing back its frontier (an editor reuses the allocation).
    pub fn into_frontier(self) -> Frontier {
        self.frontier
    }

    /// Runs the implicit steps that the next `step` would run first (idempotent).
    pub fn settle(&mut self) {
        self.frontier.settle();
    }

    /// Mutable access to the frontier (an editor plants known vertices or watches some).
    pub fn frontier_mut(&mut self) -> &mut Frontier {
        &mut self.frontier
    }

    /// Whether END has been decoded.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// Validates the header, lengths and the CRC-32, then positions at the first command.
    pub fn new(bytes: &'a [u8]) -> Result<Self, FormatError> {
        let header = Header::parse(bytes)?;
        let body = &bytes[..bytes.len() - CRC_LEN];
        let stored = u32::from_le_bytes(bytes[bytes.len() - CRC_LEN..].try_into().unwrap());
        let computed = format::stream_crc(body);
        if stored != computed {
            return Err(FormatError::CrcMismatch { stored, computed });
        }
        let voff = header.vertex_array_offset();
        let coff = header.command_offset();
        let ctx = CodeContext { status_bits: header.status_bits(), vertex_id_bits: header.vertex_id_bits() };
        Ok(Decoder {
            header,
            ctx,
            reader: BitReader::new(&body[coff..], header.command_bits),
            vertex_bytes: &body[voff..coff],
            frontier: Frontier::new(),
            next_vertex: 0,
            command: 0,
            triangles: 0,
            deleted: 0,
            components: 0,
            old_seeds: 0,
            in_component: false,
            finished: false,
            failed: None,
            halted: false,
            partial: false,
            max_frontier: 0,
        })
    }

    /// The stream's header.
    pub fn header(&self) -> &Header {
        &self.header
    }
    /// Bit offset of the next command in the command stream.
    pub fn bit(&self) -> u64 {
        self.reader.pos()
    }
    /// Index of the next command.
    pub fn command_index(&self) -> u64 {
        self.command
    }
    /// The decoder's frontier.
    pub fn frontier(&self) -> &Frontier {
        &self.frontier
    }
    /// Vertices introduced so far.
    pub fn vertices_seen(&self) -> u32 {
        self.next_vertex
    }
    /// Components started so far.
    pub fn components(&self) -> u64 {
        self.components
    }
    /// Components whose START has three OLD corners.
    pub fn old_seeded_components(&self) -> u64 {
        self.old_seeds
    }

    /// Quantized coordinates (and 5:5:5 colour word, 0 without colours) of stream vertex `i` of a version
    /// 1 stream (a version 2 record depends on the vertices before it: [`decode_all`] decodes them).
    pub fn vertex_record(&self, i: u32) -> Option<([u32; 3], u16)> {
        if self.header.version >= 2 {
            return None;
        }
        read_vertex_record(&self.header, self.vertex_bytes, i)
    }

    /// Decoded position of stream vertex `i` of a version 1 stream (None also when the header's
    /// quantization grid overflows f64, as [`decode_all`] refuses it: the position would be infinite).
    pub fn position(&self, i: u32) -> Option<[f64; 3]> {
        let h = &self.header;
        let step = format::grid_step(h.bbox_min, h.bbox_max, h.quant_bits).ok()?;
        let (q, _) = self.vertex_record(i)?;
        Some([0, 1, 2].map(|k| format::dequantize(q[k], h.bbox_min[k], step)))
    }

    #[cold]
    fn fail(&mut self, bit: u64, kind: CommandErrorKind) -> CommandError {
        let e = CommandError { bit, command: self.command, kind };
        self.failed = Some(e.clone());
        self.halted = true;
        e
    }

    /// Decodes the next command.
    #[inline]
    pub fn step(&mut self) -> Result<Event, CommandError> {
        if self.halted {
            return match &self.failed {
                Some(e) => Err(e.clone()),
                None => Ok(Event::Finished),
            };
        }
        // Implicit steps: dead heads are skipped or dropped without a command.
        self.frontier.settle();
        if self.in_component && self.frontier.live() == 0 {
            self.in_component = false;
        }
        let bit = self.reader.pos();
        // One dispatch on the opcode: the frequent payload-free commands go straight to their transition;
        // the others parse their payload (pure, on a copy of the reader) first.
        // Parsing advances the reader; after an error the decoder is failed for good, so where the
        // reader stopped no longer matters.
        let result = parse_head(&mut self.reader, &self.ctx).and_then(|(op, status)| match op {
            Opcode::New => self.new_cmd(status, bit),
            Opcode::CloseRight => self.close_right(status, bit),
            Opcode::CloseLeft => self.close_left(status, bit),
            Opcode::Null => self.null(bit),
            Opcode::Ref => match parse_payload(&mut self.reader, &self.ctx, op, status)? {
                Command::Ref { offset, kill_right, kill_left, .. } => {
                    self.reference(offset, kill_right, kill_left, status, bit)
                }
                _ => unreachable!("a REF opcode parses to a REF"),
            },
            _ => {
                let cmd = parse_payload(&mut self.reader, &self.ctx, op, status)?;
                self.apply(cmd, bit)
            }
        });
        match result {
            Ok(ev) => {
                self.command += 1;
                Ok(ev)
            }
            Err(kind) => {
                // Nothing left where a command should start: the END is missing.
                let kind = if matches!(kind, CommandErrorKind::Truncated { left: 0, .. }) && self.reader.pos() == bit {
                    CommandErrorKind::MissingEnd
                } else {
                    kind
                };
                Err(self.fail(bit, kind))
            }
        }
    }

    /// Decodes every remaining command to the END, calling `on(op, triangle, deleted)` for each face
    /// command in stream order (deleted faces included) and `on(Opcode::Null, [0; 3], false)` for each
    /// NULL; returns the first error as [`Decoder::step`] would. The same transitions as `step`, in a
    /// loop that keeps the frontier and the bit position in locals for the frequent commands (NEW,
    /// CLOSE_RIGHT, CLOSE_LEFT, NULL and the short and near REF forms) and hands every other command,
    /// and every command that would fail, to `step` itself, so errors and rare commands have one
    /// implementation. A frontier with hooks (an editor's watch, the encoder's tracking) or a dummy
    /// frontier's bookkeeping always takes `step`.
    pub fn run_with(&mut self, mut on: impl FnMut(Opcode, [u32; 3], bool)) -> Result<(), CommandError> {
        loop {
            if self.halted || self.frontier.hooked || self.frontier.tracks_written() {
                return self.run_slow(&mut on);
            }
            if self.ctx.status_bits {
                self.run_fast::<true>(&mut on);
            } else {
                self.run_fast::<false>(&mut on);
            }
            // One command through `step`: a rare or failing one, the component's end, the stream's last bits.
            match self.step()? {
                Event::Triangle { v, deleted, op, .. } => on(op, v, deleted),
                Event::NullEdge { .. } => on(Opcode::Null, [0; 3], false),
                Event::Finished => return Ok(()),
            }
        }
    }

    /// The fast loop of [`Decoder::run_with`]: decodes the frequent commands from the current one on
    /// and stops, with the decoder's state written back, before the first command it leaves to `step`
    /// (any other form, any check that might fail, the end of a component, the stream's last 64 bits).
    /// `STATUS`: the stream has status bits (a loop for each, so that the other has no status logic).
    ///
    /// The state lives in locals. The command bits come from a 64-bit window that is reloaded only when
    /// fewer than [`FAST_MAX_BITS`] of it are left, so that a command's start depends on the previous
    /// command's length through a shift, not a load. Every command but a general REF fits in those
    /// bits; a general REF that runs past the window reloads it at the command. The frontier's growth
    /// checks run only when its length reaches a new maximum (the buffer's capacity and the header's
    /// limit are both at least every maximum reached so far).
    #[inline(always)]
    fn run_fast<const STATUS: bool>(&mut self, on: &mut impl FnMut(Opcode, [u32; 3], bool)) {
        use crate::command::{REF_NEAR, REF_SHORT};
        use crate::frontier::DEAD;
        if !self.in_component {
            return;
        }
        let traversed = self.header.traversed_vertices();
        let max_frontier = self.header.max_frontier as u64;
        let (data, pos, limit) = self.reader.raw();
        // A window may be loaded at `pos` while its 64 bits lie inside both the bytes and the stream.
        let Some(last_window) = limit.min(data.len() as u64 * 8).checked_sub(64) else { return };
        let f = &mut self.frontier;
        let buf = &mut f.buf[..];
        // The buffer's length is a power of two, so `n & mask` is in bounds.
        if !buf.len().is_power_of_two() {
            return;
        }
        let mask = buf.len() - 1;
        // A length above both the header's limit and the buffer's capacity takes `step`.
        let grow_limit = max_frontier.min(buf.len() as u64);
        let (mut pops, mut pushes, mut live) = (f.pops, f.pushes, f.live);
        let mut next_vertex = self.next_vertex;
        // Faces are the commands but the NULLs.
        let (mut command, mut nulls, mut deleted) = (self.command, 0u64, self.deleted);
        let command0 = command;
        // The largest length reached (at most the capacity); a longer one is checked against the
        // header's limit and the capacity first.
        let mut max_len = (self.max_frontier as u64).min(grow_limit);
        if pos > last_window {
            return;
        }
        // The window's bits not yet decoded, `avail` of them, end at bit `window_end`: the position of
        // the next command is `window_end - avail`.
        let (mut w, mut avail) = fast_window(data, pos);
        let mut window_end = pos + avail as u64;
        loop {
            if avail < FAST_MAX_BITS {
                let pos = window_end - avail as u64;
                if pos > last_window {
                    break;
                }
                (w, avail) = fast_window(data, pos);
                window_end = pos + avail as u64;
            }
            // Implicit steps (Frontier::settle without hooks); a component whose edges are all dead
            // ends in `step`.
            if live == 0 {
                break;
            }
            let mut a = buf[pops as usize & mask];
            while a & DEAD != 0 {
                if buf[pushes.wrapping_sub(1) as usize & mask] & DEAD == 0 {
                    buf[pushes as usize & mask] = a;
                    pushes += 1;
                }
                pops += 1;
                a = buf[pops as usize & mask];
            }
            let len = pushes - pops;
            // The opcode is the count of leading ones: NEW, CLOSE_RIGHT, CLOSE_LEFT, REF, NULL.
            let rank = (!w).leading_zeros();
            if rank > 4 || len < 3 {
                break;
            }
            let has_status = STATUS && rank != 4;
            let status = has_status && (w << (rank + 1)) >> 63 != 0;
            let head_len = rank + 1 + has_status as u32;
            let b = buf[(pops + 1) as usize & mask] & !DEAD;
            let (op, third, used) = match rank {
                0 => {
                    if !reach(len + 1, &mut max_len, grow_limit) {
                        break;
                    }
                    if next_vertex >= traversed {
                        break;
                    }
                    let v = next_vertex;
                    next_vertex += 1;
                    // extend: pop a, push a, push v (a is live: the head after the implicit steps)
                    buf[pushes as usize & mask] = a;
                    buf[(pushes + 1) as usize & mask] = v;
                    pushes += 2;
                    pops += 1;
                    live += 1;
                    (Opcode::New, v, head_len)
                }
                1 => {
                    let e1 = buf[(pops + 1) as usize & mask];
                    let v = buf[(pops + 2) as usize & mask] & !DEAD;
                    // pop a, pop b, push a
                    live -= (e1 & DEAD == 0) as usize;
                    buf[pushes as usize & mask] = a;
                    pushes += 1;
                    pops += 2;
                    (Opcode::CloseRight, v, head_len)
                }
                2 => {
                    let ti = pushes.wrapping_sub(1) as usize & mask;
                    let t = buf[ti];
                    // pop a; the tail's edge becomes live
                    pops += 1;
                    if t & DEAD != 0 {
                        buf[ti] = t & !DEAD;
                    } else {
                        live -= 1;
                    }
                    (Opcode::CloseLeft, t & !DEAD, head_len)
                }
                3 => {
                    // the short `0s`, near `10nnn` and general `11 R L S gamma(m)` forms
                    let p = w << head_len;
                    let (form_len, (offset, kill_right, kill_left)) = if p >> 63 == 0 {
                        (2, REF_SHORT[((p >> 62) & 1) as usize])
                    } else if (p >> 62) & 1 == 0 {
                        (5, REF_NEAR[((p >> 59) & 7) as usize])
                    } else {
                        // gamma(m): `zeros` zeros, then m's `zeros + 1` bits (its top bit set, so m >= 1)
                        let g = p << 5;
                        let zeros = g.leading_zeros();
                        if zeros > FAST_GAMMA_ZEROS {
                            break;
                        }
                        let form_len = 5 + 2 * zeros + 1;
                        if head_len + form_len > avail {
                            // Past the window: decode it again from a window reloaded at this command.
                            let pos = window_end - avail as u64;
                            if avail >= 64 - 7 || pos > last_window {
                                break;
                            }
                            (w, avail) = fast_window(data, pos);
                            window_end = pos + avail as u64;
                            continue;
                        }
                        let m = ((g << zeros) >> (63 - zeros)) as i64;
                        let offset = if (p >> 59) & 1 != 0 { -m } else { m + 1 };
                        (form_len, (offset, (p >> 61) & 1 != 0, (p >> 60) & 1 != 0))
                    };
                    let Some(k) = offset_from_signed(offset, len as usize) else { break };
                    if !reach(len + 1, &mut max_len, grow_limit) {
                        break;
                    }
                    let k = k as u64;
                    let sk = (pops + k) as usize & mask;
                    let v = buf[sk] & !DEAD;
                    if kill_right && buf[sk] & DEAD == 0 {
                        buf[sk] |= DEAD;
                        live -= 1;
                    }
                    let sk1 = (pops + k - 1) as usize & mask;
                    if kill_left && buf[sk1] & DEAD == 0 {
                        buf[sk1] |= DEAD;
                        live -= 1;
                    }
                    // pop a (live), push a (dead if kill_right), push v (dead if kill_left)
                    buf[pushes as usize & mask] = a | if kill_right { DEAD } else { 0 };
                    buf[(pushes + 1) as usize & mask] = v | if kill_left { DEAD } else { 0 };
                    pushes += 2;
                    pops += 1;
                    live = live - 1 + !kill_right as usize + !kill_left as usize;
                    (Opcode::Ref, v, head_len + form_len)
                }
                _ => {
                    // NULL: pop a, push a dead
                    buf[pushes as usize & mask] = a | DEAD;
                    pushes += 1;
                    pops += 1;
                    live -= 1;
                    w <<= head_len;
                    avail -= head_len;
                    command += 1;
                    nulls += 1;
                    on(Opcode::Null, [0; 3], false);
                    continue;
                }
            };
            w <<= used;
            avail -= used;
            command += 1;
            deleted += status as u64;
            on(op, [a, b, third], status);
        }
        // Hand the state back.
        f.pops = pops;
        f.pushes = pushes;
        f.live = live;
        self.reader.set_pos(window_end - avail as u64);
        self.next_vertex = next_vertex;
        self.command = command;
        self.triangles += command - command0 - nulls;
        self.deleted = deleted;
        self.max_frontier = self.max_frontier.max(max_len as u32);
    }

    /// [`Decoder::run_with`] through `step` alone.
    fn run_slow(&mut self, on: &mut impl FnMut(Opcode, [u32; 3], bool)) -> Result<(), CommandError> {
        loop {
            match self.step()? {
                Event::Triangle { v, deleted, op, .. } => on(op, v, deleted),
                Event::NullEdge { .. } => on(Opcode::Null, [0; 3], false),
                Event::Finished => return Ok(()),
            }
        }
    }

    #[inline(always)]
    fn new_vertex(&mut self) -> Result<u32, CommandErrorKind> {
        if self.next_vertex >= self.header.traversed_vertices() {
            return Err(CommandErrorKind::TooManyVertices {
                index: self.next_vertex,
                count: self.header.traversed_vertices(),
            });
        }
        self.next_vertex += 1;
        Ok(self.next_vertex - 1)
    }

    fn old_vertex(&self, vertex: u32) -> Result<u32, CommandErrorKind> {
        let isolated_from = self.header.traversed_vertices();
        if vertex >= self.header.vertex_count || (vertex >= self.next_vertex && vertex < isolated_from) {
            return Err(CommandErrorKind::OldOutOfRange { vertex, seen: self.next_vertex });
        }
        Ok(vertex)
    }

    #[inline(always)]
    fn check_growth(&mut self) -> Result<(), CommandErrorKind> {
        let len = self.frontier.len() as u32 + 1;
        if len > self.header.max_frontier {
            return Err(CommandErrorKind::FrontierOverflow { len, max: self.header.max_frontier });
        }
        self.max_frontier = self.max_frontier.max(len);
        Ok(())
    }

    /// Largest frontier length reached so far.
    pub fn max_frontier(&self) -> u32 {
        self.max_frontier
    }

    fn need(&self, op: &'static str, need: u32) -> Result<(), CommandErrorKind> {
        let len = self.frontier.len() as u32;
        if len < need {
            return Err(CommandErrorKind::FrontierTooShort { op, need, len });
        }
        Ok(())
    }

    /// The current edge (a, b), in a component.
    #[inline(always)]
    fn current_edge(&self, op: Opcode) -> Result<(u32, u32), CommandErrorKind> {
        if !self.in_component {
            return Err(CommandErrorKind::NoComponent);
        }
        let len = self.frontier.len();
        if len < 2 {
            return Err(CommandErrorKind::FrontierTooShort { op: op.name(), need: 2, len: len as u32 });
        }
        Ok((self.frontier.vertex(0), self.frontier.vertex(1)))
    }

    #[inline(always)]
    fn new_cmd(&mut self, status: bool, bit: u64) -> Result<Event, CommandErrorKind> {
        let (a, b) = self.current_edge(Opcode::New)?;
        self.check_growth()?;
        let w = self.new_vertex()?;
        self.frontier.extend(w);
        Ok(self.face([a, b, w], status, Opcode::New, bit))
    }

    #[inline(always)]
    fn close_right(&mut self, status: bool, bit: u64) -> Result<Event, CommandErrorKind> {
        let (a, b) = self.current_edge(Opcode::CloseRight)?;
        self.need("CLOSE_RIGHT", 3)?;
        let w = self.frontier.vertex(2);
        self.frontier.close_right();
        Ok(self.face([a, b, w], status, Opcode::CloseRight, bit))
    }

    #[inline(always)]
    fn close_left(&mut self, status: bool, bit: u64) -> Result<Event, CommandErrorKind> {
        let (a, b) = self.current_edge(Opcode::CloseLeft)?;
        self.need("CLOSE_LEFT", 3)?;
        let w = self.frontier.vertex(self.frontier.len() - 1);
        self.frontier.close_left();
        Ok(self.face([a, b, w], status, Opcode::CloseLeft, bit))
    }

    #[inline(always)]
    fn null(&mut self, bit: u64) -> Result<Event, CommandErrorKind> {
        self.current_edge(Opcode::Null)?;
        self.frontier.null();
        Ok(Event::NullEdge { command: self.command, bit })
    }

    #[inline(always)]
    fn reference(
        &mut self,
        offset: i64,
        kill_right: bool,
        kill_left: bool,
        status: bool,
        bit: u64,
    ) -> Result<Event, CommandErrorKind> {
        let (a, b) = self.current_edge(Opcode::Ref)?;
        let len = self.frontier.len();
        let k = offset_from_signed(offset, len).ok_or(CommandErrorKind::RefOutOfRange { offset, len: len as u32 })?;
        self.check_growth()?;
        let w = self.frontier.reference(k, kill_right, kill_left);
        Ok(self.face([a, b, w], status, Opcode::Ref, bit))
    }

    /// Applies a parsed command: the only state change.
    fn apply(&mut self, cmd: Command, bit: u64) -> Result<Event, CommandErrorKind> {
        let op = cmd.opcode();
        let status = cmd.status();
        match cmd {
            Command::New { .. } => self.new_cmd(status, bit),
            Command::CloseRight { .. } => self.close_right(status, bit),
            Command::CloseLeft { .. } => self.close_left(status, bit),
            Command::End => {
                if self.in_component {
                    return Err(CommandErrorKind::UnexpectedStart { what: "END" });
                }
                self.check_end()?;
                self.finished = true;
                self.halted = true;
                Ok(Event::Finished)
            }
            Command::Start { corners, .. } => {
                if self.in_component {
                    return Err(CommandErrorKind::UnexpectedStart { what: "START" });
                }
                let mut v = [0u32; 3];
                for (slot, c) in v.iter_mut().zip(corners) {
                    *slot = match c {
                        Corner::New => self.new_vertex()?,
                        Corner::Old(x) => self.old_vertex(x)?,
                    };
                }
                seed_check(v)?;
                if self.header.max_frontier < 3 {
                    return Err(CommandErrorKind::FrontierOverflow { len: 3, max: self.header.max_frontier });
                }
                self.frontier.seed(v);
                self.max_frontier = self.max_frontier.max(3);
                self.in_component = true;
                self.components += 1;
                self.old_seeds += corners.iter().all(|c| matches!(c, Corner::Old(_))) as u64;
                Ok(self.face(v, status, op, bit))
            }
            Command::Null => self.null(bit),
            Command::Old { vertex, .. } => {
                let (a, b) = self.current_edge(op)?;
                self.check_growth()?;
                let w = self.old_vertex(vertex)?;
                self.frontier.extend(w);
                Ok(self.face([a, b, w], status, op, bit))
            }
            Command::Ref { offset, kill_right, kill_left, .. } => {
                self.reference(offset, kill_right, kill_left, status, bit)
            }
            Command::CloseBoth { .. } => {
                let (a, b) = self.current_edge(op)?;
                let len = self.frontier.len();
                if len != 3 {
                    return Err(CommandErrorKind::FrontierTooShort {
                        op: "CLOSE_BOTH (exactly)",
                        need: 3,
                        len: len as u32,
                    });
                }
                let w = self.frontier.vertex(2);
                self.frontier.close_both();
                Ok(self.face([a, b, w], status, op, bit))
            }
        }
    }

    #[inline(always)]
    fn face(&mut self, v: [u32; 3], deleted: bool, op: Opcode, bit: u64) -> Event {
        let command = self.command;
        self.triangles += 1;
        self.deleted += deleted as u64;
        Event::Triangle { v, deleted, op, command, bit }
    }

    fn check_end(&self) -> Result<(), CommandErrorKind> {
        if self.partial {
            return Ok(());
        }
        let h = &self.header;
        let checks = [
            ("vertices", self.next_vertex as u64, h.traversed_vertices() as u64),
            ("triangles", self.triangles, h.triangle_count as u64),
            ("commands", self.command + 1, h.command_count as u64),
            ("components", self.components, h.component_count as u64),
        ];
        for (what, found, expected) in checks {
            if found != expected {
                return Err(CommandErrorKind::CountMismatch { what, found, expected });
            }
        }
        if self.reader.left() != 0 {
            return Err(CommandErrorKind::TrailingBits(self.reader.left()));
        }
        Ok(())
    }
}

/// Reads vertex record `i` from a vertex array.
pub fn read_vertex_record(h: &Header, bytes: &[u8], i: u32) -> Option<([u32; 3], u16)> {
    if i >= h.vertex_count {
        return None;
    }
    let rb = h.vertex_record_bits();
    let mut r = BitReader::at(bytes, bytes.len() as u64 * 8, i as u64 * rb);
    let q = h.quant_bits as u32;
    let x = r.read(q).ok()? as u32;
    let y = r.read(q).ok()? as u32;
    let z = r.read(q).ok()? as u32;
    let c = if h.colours() { r.read(16).ok()? as u16 } else { 0 };
    Some(([x, y, z], c))
}

/// Decoded positions and, with colours, 8-bit RGB colours, in stream order.
pub type Vertices = (Vec<[f64; 3]>, Option<Vec<[u8; 3]>>);

/// Every vertex's decoded position (and colour), in stream order, from a version 1 vertex array.
pub fn decode_vertices(h: &Header, bytes: &[u8]) -> Vertices {
    decode_vertices_with(h, bytes, true)
}

/// [`decode_vertices`], with the 128-bit window (`fast`) or bit by bit throughout (the reference the
/// tests compare it with).
fn decode_vertices_with(h: &Header, bytes: &[u8], fast: bool) -> (Vec<[f64; 3]>, Option<Vec<[u8; 3]>>) {
    let n = h.vertex_count as usize;
    let step = h.step();
    let mut positions = crate::hugepage::with_capacity(n);
    let mut colors = h.colours().then(|| Vec::with_capacity(n));
    let q = h.quant_bits as u32;
    let rb = h.vertex_record_bits();
    // Whole records from one 128-bit big-endian window while 16 bytes remain (every record is at most
    // 64 bits, so it fits after the window's bit shift of at most 7); the rest bit by bit below.
    let mut i = 0usize;
    let qmask = (1u128 << q) - 1;
    while fast && i < n {
        let bit = i as u64 * rb;
        let byte = (bit >> 3) as usize;
        if byte + 16 > bytes.len() {
            break;
        }
        let w = u128::from_be_bytes(bytes[byte..byte + 16].try_into().unwrap()) << (bit & 7);
        let mut p = [0.0; 3];
        for (k, slot) in p.iter_mut().enumerate() {
            let v = ((w >> (128 - q * (k as u32 + 1))) & qmask) as u32;
            *slot = format::dequantize(v, h.bbox_min[k], step);
        }
        positions.push(p);
        if let Some(cs) = &mut colors {
            cs.push(format::unpack_colour((w >> (128 - 3 * q - 16)) as u16));
        }
        i += 1;
    }
    let mut r = BitReader::at(bytes, bytes.len() as u64 * 8, i as u64 * rb);
    for _ in i..n {
        // The array's length was validated against the header, so these reads cannot run out.
        let mut p = [0.0; 3];
        for (k, slot) in p.iter_mut().enumerate() {
            *slot = format::dequantize(r.read(q).unwrap_or(0) as u32, h.bbox_min[k], step);
        }
        positions.push(p);
        if let Some(cs) = &mut colors {
            cs.push(format::unpack_colour(r.read(16).unwrap_or(0) as u16));
        }
    }
    (positions, colors)
}

/// The positions (and colours) of a version 2 stream: its vertex section decoded with the predictors
/// that its faces give, then its override section applied.
fn decode_v2_vertices(
    h: &Header,
    stream: &[u8],
    section: &[u8],
    preds: &[crate::positions::Predictor],
) -> Result<Vertices, FormatError> {
    use crate::positions as pos;
    let (mut values, overrides) = v2_sections(h, stream, section, preds)?;
    pos::apply_overrides(&mut values, &overrides);
    let step = h.step();
    let positions = values.iter().map(|v| [0, 1, 2].map(|k| format::dequantize(v[k], h.bbox_min[k], step))).collect();
    let colors =
        h.colours().then(|| values.iter().map(|v| format::unpack_colour(pos::record_of_values(v).1)).collect());
    Ok((positions, colors))
}

/// A version 2 stream's coded vertex values (before overrides) and its override records, after a checked
/// decode of the whole stream.
pub fn version2_values(
    bytes: &[u8],
) -> Result<(Vec<crate::positions::Values>, Vec<crate::positions::Override>), StreamError> {
    use crate::positions as pos;
    let mut d = Decoder::new(bytes)?;
    let h = *d.header();
    let mut intro = pos::Introductions::with_capacity((h.vertex_count as usize).min(bytes.len() * 8));
    d.run_with(|op, v, _| intro.face(op, v))?;
    Ok(v2_sections(&h, bytes, d.vertex_bytes, intro.predictors())?)
}

/// A version 2 stream's vertex section (`section`, decoded with the faces' predictors) and its override
/// records.
fn v2_sections(
    h: &Header,
    stream: &[u8],
    section: &[u8],
    preds: &[crate::positions::Predictor],
) -> Result<(Vec<crate::positions::Values>, Vec<crate::positions::Override>), FormatError> {
    use crate::positions as pos;
    let values = pos::decode_section(h, section, preds)?;
    Ok((values, pos::decode_overrides(h, pos::override_section(h, stream))?))
}

/// A whole decoded stream.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Decoded {
    /// Vertices in stream order; live triangles only (deleted faces left out).
    pub mesh: Mesh,
    /// Every face command's triangle with its status bit, in stream order.
    pub faces: Vec<([u32; 3], bool)>,
    /// What the decoder counted.
    pub stats: DecodeStats,
}

#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
/// Counts of one full decode.
pub struct DecodeStats {
    /// Vertex records.
    pub vertices: u64,
    /// Faceless vertices at the end of the vertex array.
    pub isolated: u64,
    /// Face commands (live and deleted).
    pub triangles: u64,
    /// Face commands with their status bit set.
    pub deleted: u64,
    /// Commands, START and END included.
    pub commands: u64,
    /// Components.
    pub components: u64,
    /// One-face components seeded by three old vertices: what add-face appends.
    pub appended_components: u64,
    /// Status bits in the stream (one per face command when the header flag is set).
    pub status_bits: u64,
    /// Largest frontier length reached.
    pub max_frontier: u64,
    /// Bits of the command stream.
    pub connectivity_bits: u64,
    /// Commands per opcode.
    pub histogram: std::collections::BTreeMap<Opcode, u64>,
    /// Face commands with their status bit set, per opcode.
    pub deleted_histogram: std::collections::BTreeMap<Opcode, u64>,
}

/// Decodes a whole stream.
pub fn decode_all(bytes: &[u8]) -> Result<Decoded, StreamError> {
    decode_with(bytes, true)
}

/// As [`decode_all`] without the per-face list ([`Decoded::faces`] stays empty): the mesh and the
/// counts, which is all a mesh writer or `cde stats` needs. A cold process pays for every page it
/// touches first, and the list is 16 bytes per face (14 MB on dragon_vrip) written once and not read.
pub fn decode_mesh(bytes: &[u8]) -> Result<Decoded, StreamError> {
    decode_with(bytes, false)
}

fn decode_with(bytes: &[u8], keep_faces: bool) -> Result<Decoded, StreamError> {
    let d = Decoder::new(bytes)?;
    let h = *d.header();
    // Positions on a grid whose far points are beyond f64 would come out infinite: a stream no encoder
    // writes (it refuses such a box). The connectivity and the quantized records do not depend on it,
    // so the header parser (and the hardware) accept it; the positions are refused here.
    if let Err(o) = format::grid_step(h.bbox_min, h.bbox_max, h.quant_bits) {
        let (axis, reason) = match o {
            format::GridOverflow::Extent(a) => (a, "bounding box extent overflows f64: positions would be infinite"),
            format::GridOverflow::Grid { axis, .. } => {
                (axis, "quantization grid overflows f64: positions would be infinite")
            }
        };
        return Err(FormatError::BadHeader { field: "bbox", value: axis as u64, reason }.into());
    }
    let v2 = h.version >= 2;
    // A version 1 vertex array does not depend on the commands: a large one is decoded on a second
    // thread while this one runs the connectivity (about 5 and 24 ms on dragon_vrip).
    let vertex_bytes = d.vertex_bytes;
    std::thread::scope(|scope| {
        let v1_vertices = (!v2 && h.vertex_count >= PARALLEL_VERTICES)
            .then(|| scope.spawn(move || decode_vertices(&h, vertex_bytes)));
        // One loop for each kind of output, so that the per-face work tests no flag.
        match (keep_faces, v2) {
            (false, false) => decode_commands::<false, false>(d, bytes, v1_vertices),
            (false, true) => decode_commands::<false, true>(d, bytes, v1_vertices),
            (true, false) => decode_commands::<true, false>(d, bytes, v1_vertices),
            (true, true) => decode_commands::<true, true>(d, bytes, v1_vertices),
        }
    })
}

/// The longest command [`Decoder::run_fast`] decodes but a general REF: a near REF (4 code bits, a
/// status bit, 5 of payload). Its window is reloaded when fewer bits than this are left in it.
const FAST_MAX_BITS: u32 = 10;

/// Whether the frontier may grow to `len`: at most the largest length reached so far (`max_len`), or
/// within `limit` (the header's limit and the buffer's capacity), when it becomes the new largest.
#[inline(always)]
fn reach(len: u64, max_len: &mut u64, limit: u64) -> bool {
    if len > *max_len {
        if len > limit {
            return false;
        }
        *max_len = len;
    }
    true
}

/// The 64 bits from bit `pos` of `data` on (8 bytes from `pos / 8` in bounds), left-aligned, and how
/// many of them are the stream's (at least 57). Out of line: inlined, its arithmetic is hoisted into
/// every command of [`Decoder::run_fast`] rather than the one in about 17 that reloads.
#[inline(never)]
fn fast_window(data: &[u8], pos: u64) -> (u64, u32) {
    let byte = (pos >> 3) as usize;
    let w = u64::from_be_bytes(data[byte..byte + 8].try_into().unwrap()) << (pos & 7);
    (w, 64 - (pos & 7) as u32)
}

/// The longest gamma code [`Decoder::run_fast`] decodes itself: `zeros` zeros and `zeros + 1` bits,
/// with the REF's head and 5 form bits within a window's 57 (longer ones take `step`).
const FAST_GAMMA_ZEROS: u32 = 23;

/// Vertices from which a version 1 vertex array is decoded beside the commands.
const PARALLEL_VERTICES: u32 = 1 << 16;

/// The rest of [`decode_with`]: the commands, then the vertices (`v1_vertices`: being decoded on a
/// second thread). `KEEP_FACES`: fill [`Decoded::faces`]; `V2`: a version 2 stream, whose vertex
/// section is decoded with the predictors the faces give.
fn decode_commands<const KEEP_FACES: bool, const V2: bool>(
    mut d: Decoder<'_>,
    bytes: &[u8],
    v1_vertices: Option<std::thread::ScopedJoinHandle<'_, Vertices>>,
) -> Result<Decoded, StreamError> {
    let h = *d.header();
    let cap = (h.triangle_count as usize).min(bytes.len() * 8);
    let mut faces = crate::hugepage::with_capacity(if KEEP_FACES { cap } else { 0 });
    let mut triangles = crate::hugepage::with_capacity(cap);
    let mut stats = DecodeStats { connectivity_bits: h.command_bits, ..Default::default() };
    let mut hist = [0u64; 9];
    let mut del_hist = [0u64; 9];
    let v2 = V2;
    let mut intro =
        crate::positions::Introductions::with_capacity(if V2 { cap.min(h.vertex_count as usize) } else { 0 });
    // Face commands are counted from the histogram afterwards.
    d.run_with(|op, v, deleted| {
        if V2 {
            intro.face(op, v);
        }
        hist[op as usize] += 1;
        if op != Opcode::Null {
            if KEEP_FACES {
                faces.push((v, deleted));
            }
            if !deleted {
                triangles.push(v);
            }
            del_hist[op as usize] += deleted as u64;
        }
    })?;
    let face_count: u64 = Opcode::ALL.iter().filter(|&&op| op != Opcode::Null).map(|&op| hist[op as usize]).sum();
    hist[Opcode::End as usize] += 1;
    let (positions, colors) = if v2 {
        decode_v2_vertices(&h, bytes, d.vertex_bytes, intro.predictors())?
    } else {
        match v1_vertices {
            Some(t) => t.join().unwrap_or_else(|p| std::panic::resume_unwind(p)),
            None => decode_vertices(&h, d.vertex_bytes),
        }
    };
    stats.vertices = h.vertex_count as u64;
    stats.isolated = h.isolated_vertices as u64;
    stats.triangles = face_count;
    stats.deleted = face_count - triangles.len() as u64;
    stats.commands = d.command_index();
    stats.components = d.components();
    stats.appended_components = d.old_seeded_components();
    stats.status_bits = if h.status_bits() { stats.triangles } else { 0 };
    stats.max_frontier = d.max_frontier() as u64;
    for op in Opcode::ALL {
        if hist[op as usize] > 0 {
            stats.histogram.insert(op, hist[op as usize]);
        }
        if del_hist[op as usize] > 0 {
            stats.deleted_histogram.insert(op, del_hist[op as usize]);
        }
    }
    Ok(Decoded { mesh: Mesh { positions, colors, triangles }, faces, stats })
}

/// START's seed check, shared by every decoder of the dummy or real frontier: the three corners of a
/// component's first face must be distinct vertices ([`CommandErrorKind::DegenerateSeed`] names the
/// repeated one).
pub(crate) fn seed_check(v: [u32; 3]) -> Result<(), CommandErrorKind> {
    if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
        let vertex = if v[0] == v[1] || v[0] == v[2] { v[0] } else { v[1] };
        return Err(CommandErrorKind::DegenerateSeed { vertex });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// decode_mesh is decode_all without the face list: the same mesh and counts, on a stream with
    /// deleted faces, in both format versions.
    #[test]
    fn decode_mesh_is_decode_all_without_faces() {
        let mesh = crate::generate::torus(9, 7);
        for version in 1..=crate::format::LATEST_VERSION {
            let opts = crate::EncodeOptions { status_bits: true, format_version: version, ..Default::default() };
            let enc = crate::compress(&mesh, &opts).unwrap();
            let mut s = crate::edit::Session::open(&enc.bytes, Default::default()).unwrap();
            for v in [3, 17, 40] {
                s.delete_vertex(v).unwrap();
            }
            let all = decode_all(s.bytes()).unwrap();
            assert!(all.stats.deleted > 0, "the edits delete faces");
            let m = decode_mesh(s.bytes()).unwrap();
            assert!(m.faces.is_empty());
            assert_eq!(Decoded { faces: all.faces.clone(), ..m }, all, "version {version}");
        }
    }

    /// The windowed vertex decode against the bit-by-bit one, every quantization, with and without
    /// colours, on random bytes (every record value occurs) of every length near the window's end.
    /// A version 1 vertex array large enough to be decoded on the second thread gives the positions
    /// and colours that the decoder's per-record reads give, with and without the face list.
    #[test]
    fn parallel_vertex_decode_matches_the_records() {
        let mut mesh = crate::generate::torus(300, 230);
        assert!(mesh.positions.len() as u32 >= PARALLEL_VERTICES);
        mesh.colors = Some((0..mesh.positions.len()).map(|i| [i as u8, (i >> 8) as u8, 9]).collect());
        let opts = crate::EncodeOptions { format_version: 1, ..Default::default() };
        let enc = crate::compress(&mesh, &opts).unwrap();
        let d = Decoder::new(&enc.bytes).unwrap();
        let n = d.header().vertex_count;
        let want: Vec<[f64; 3]> = (0..n).map(|i| d.position(i).unwrap()).collect();
        let want_colours: Vec<[u8; 3]> = (0..n).map(|i| format::unpack_colour(d.vertex_record(i).unwrap().1)).collect();
        for got in [decode_all(&enc.bytes).unwrap(), decode_mesh(&enc.bytes).unwrap()] {
            assert!(got.mesh.positions == want, "positions differ");
            assert_eq!(got.mesh.colors.as_deref(), Some(&want_colours[..]));
            assert_eq!(got.mesh.triangles.len(), enc.stats.triangles);
        }
    }

    #[test]
    fn windowed_vertex_decode_matches_bit_by_bit() {
        let mesh = crate::generate::torus(6, 5);
        let mut rng = crate::generate::SplitMix64(11);
        for colours in [false, true] {
            for q in 1..=16u8 {
                let mut m = mesh.clone();
                if colours {
                    m.colors = Some((0..m.positions.len()).map(|i| [i as u8, 7, 200]).collect());
                }
                let opts = crate::EncodeOptions { quant_bits: q, ..Default::default() };
                let enc = crate::compress(&m, &opts).unwrap();
                let h = Header::parse(&enc.bytes).unwrap();
                let len = h.vertex_array_bytes() as usize;
                let mut bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
                for cut in [0usize, 1, 7, 15, 16, 17] {
                    let mut hh = h;
                    let keep = len.saturating_sub(cut);
                    hh.vertex_count = ((keep as u64 * 8) / h.vertex_record_bits()) as u32;
                    bytes.truncate(keep);
                    assert_eq!(
                        decode_vertices_with(&hh, &bytes, true),
                        decode_vertices_with(&hh, &bytes, false),
                        "q {q}, colours {colours}, cut {cut}"
                    );
                }
            }
        }
    }
}
