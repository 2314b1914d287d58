//! Compression-domain editing (paper §4): edit a mesh while it stays a BFT stream.
//!
//! A [`Session`] holds the stream (with a status bit per face command), a location map of one entry per
//! K commands, the dead flag each frontier entry carries when it reaches the head (so a dummy frontier
//! has the right flags), and the vertex instance table. Deletes flip status bits in place; add-face
//! appends a one-face component; move-vertex rewrites a vertex record. The CRC-32 is updated from the
//! changed bytes only. Nothing here does I/O.

pub mod generic;
pub mod halfedge;
mod instances;
pub mod script;

use crate::bits::BitWriter;
use crate::command::{parse_command, write_command, CodeContext, Command, Corner, Opcode};
use crate::decode::{decode_all, Decoder, Event, ResumePoint};
use crate::encode::EncodeOptions;
use crate::format::{self, Header, StreamError, CRC_LEN, FLAG_STATUS_BITS};
use crate::frontier::{DummyBuffer, Frontier, UNKNOWN};
use crate::mesh::Mesh;
use bitvec::vec::BitVec;
use instances::{AppendedRegion, InstanceTable};
pub use script::EditOp;
use thiserror::Error;

/// How an edit finds its target mesh point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Locate {
    /// The paper's method: decode from the substream of the vertex's first appearance until the vertex
    /// has left the frontier.
    Paper,
    /// Jumps by frontier position: follow each frontier entry of the vertex by its push number, resuming
    /// only where that entry is touched (its push, its turn at the head, and the REFs that name it).
    #[default]
    Jump,
}

#[derive(Clone, Debug)]
pub struct EditOptions {
    /// Commands per location-map entry (the paper's 100).
    pub map_interval: usize,
    /// Commands per fine resume point of the jump method, between two location-map entries (stored as
    /// 8-byte deltas from the entry before; the paper's method does not use them). Must divide
    /// `map_interval`; otherwise, or when 0, jumps resume at location-map entries only.
    pub jump_interval: usize,
    pub locate: Locate,
    /// Recompress when deleted faces plus appended components exceed this share of all face commands.
    pub recompress_threshold: Option<f64>,
    /// Locate every target with both methods and fail with [`EditError::Corrupt`] if they disagree
    /// (for tests: the paper's method checks the jumps).
    pub cross_check: bool,
}

impl Default for EditOptions {
    fn default() -> Self {
        EditOptions { map_interval: 100, jump_interval: 25, locate: Locate::Jump, recompress_threshold: Some(0.5), cross_check: false }
    }
}

/// One location-map entry: the decoder's state before command `point.command`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapEntry {
    pub point: ResumePoint,
    /// Command index of the START of the component the point lies in (resuming there gives a frontier
    /// with every vertex known).
    pub component_start: u64,
    /// The tail entry's dead flag at that point (the only flag of a dummy frontier that is not the
    /// entry's flag when it reaches the head).
    pub tail_dead: bool,
}

/// A fine resume point of the jump method: the decoder's state before a command between two
/// location-map entries, as deltas from the entry before it (8 bytes instead of a full entry, so a
/// 4x finer grid costs less than half the location map).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct FineEntry {
    bit: u16,
    pops: u16,
    frontier_len: i16,
    vertices: u8,
    /// FINE_* flags.
    flags: u8,
}

const FINE_IN_COMPONENT: u8 = 1;
const FINE_TAIL_DEAD: u8 = 2;
/// The deltas did not fit: resume at an earlier point.
const FINE_ABSENT: u8 = 0x80;

impl FineEntry {
    fn new(base: &ResumePoint, p: &ResumePoint, tail_dead: bool) -> FineEntry {
        let fields = (
            u16::try_from(p.bit - base.bit),
            u16::try_from(p.pops - base.pops),
            i16::try_from(p.frontier_len as i64 - base.frontier_len as i64),
            u8::try_from(p.next_vertex - base.next_vertex),
        );
        match fields {
            (Ok(bit), Ok(pops), Ok(frontier_len), Ok(vertices)) => FineEntry {
                bit,
                pops,
                frontier_len,
                vertices,
                flags: if p.in_component { FINE_IN_COMPONENT } else { 0 } | if tail_dead { FINE_TAIL_DEAD } else { 0 },
            },
            _ => FineEntry { bit: 0, pops: 0, frontier_len: 0, vertices: 0, flags: FINE_ABSENT },
        }
    }
}

/// Where a window resumes: a location-map entry or a fine point.
#[derive(Clone, Copy, Debug)]
struct Checkpoint {
    point: ResumePoint,
    tail_dead: bool,
}

/// Errors of an edit primitive (the script layer adds the op's index).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EditError {
    #[error("vertex {v} out of range (the session has {count} vertices)")]
    VertexOutOfRange { v: u32, count: u32 },
    #[error("vertex {v} has no live face")]
    NoLiveFace { v: u32 },
    #[error("no live face has the edge {v0}-{v1}")]
    NoSuchEdge { v0: u32, v1: u32 },
    #[error("no live face ({v0}, {v1}, {v2}) in that cyclic order")]
    NoSuchFace { v0: u32, v1: u32, v2: u32 },
    #[error("face ({v0}, {v1}, {v2}) repeats a vertex")]
    RepeatedVertex { v0: u32, v1: u32, v2: u32 },
    #[error("face ({v0}, {v1}, {v2}) is already live with that orientation")]
    DuplicateFace { v0: u32, v1: u32, v2: u32 },
    #[error(
        "position ({}, {}, {}) lies outside the stream's quantization box ({}, {}, {})..({}, {}, {})",
        script::Coord(*x), script::Coord(*y), script::Coord(*z),
        script::Coord(min[0]), script::Coord(min[1]), script::Coord(min[2]),
        script::Coord(max[0]), script::Coord(max[1]), script::Coord(max[2])
    )]
    OutsideBox { x: f64, y: f64, z: f64, min: [f64; 3], max: [f64; 3] },
    #[error("stream: {0}")]
    Stream(#[from] StreamError),
    #[error("the session's stream is corrupt: {0}")]
    Corrupt(String),
}

/// What the undo of one primitive needs.
#[derive(Clone, Debug)]
enum Undo {
    /// Status bits set by a delete (absolute bit positions in the command stream), valid in `epoch`.
    Deleted { bits: Vec<u64>, faces: Vec<[u32; 3]>, epoch: u32 },
    /// A face appended by add-face: its status bit, valid in `epoch`.
    Added { bit: u64, face: [u32; 3], epoch: u32 },
    /// A vertex record before a move.
    Moved { v: u32, record: ([u32; 3], u16) },
}

/// Entries a jump window's dummy frontier writes exactly at a time.
const JUMP_FILL: u64 = 32;

/// Bit `p` of the exit-flag words (set: the entry with push number p left the frontier dead).
fn exit_dead_at(dead: &[u64], p: u64) -> bool {
    dead.get((p / 64) as usize).is_some_and(|w| (w >> (p % 64)) & 1 != 0)
}

/// Entries with push numbers in `from..to` whose exit flag is live.
fn live_count(dead: &[u64], from: u64, to: u64) -> u64 {
    let mut n = 0;
    let mut q = from;
    while q < to {
        let run = (to - q).min(64 - q % 64);
        let word = dead.get((q / 64) as usize).copied().unwrap_or(0) >> (q % 64);
        let bits = if run == 64 { word } else { word & ((1u64 << run) - 1) };
        n += run - bits.count_ones() as u64;
        q += run;
    }
    n
}

/// The largest head push number h >= `from` for which `h..to` still holds four entries that leave live
/// (`from` - 1 when none does, so the first check extends the region).
fn fourth_last_live(dead: &[u64], from: u64, to: u64) -> u64 {
    let mut seen = 0;
    let mut p = to;
    while p > from {
        p -= 1;
        if !exit_dead_at(dead, p) {
            seen += 1;
            if seen == 4 {
                return p;
            }
        }
    }
    from.wrapping_sub(1)
}

/// Scratch of the jump method, kept between primitives so a delete allocates nothing in steady state.
#[derive(Clone, Debug, Default)]
struct JumpScratch {
    /// Appearance windows: (location-map entry, command that introduces the vertex or 0).
    starts: Vec<(Checkpoint, u64)>,
    /// Push numbers of every entry of the vertex discovered so far, sorted.
    known: Vec<u64>,
    /// Entries whose turn at the head has been decoded.
    pop_done: Vec<u64>,
    /// (entry, first command, end command): intervals during which a window knew the entry.
    spans: Vec<(u64, u64, u64)>,
    /// REF commands already decoded.
    ref_done: Vec<u64>,
    /// Known entries none of whose REFs is pending any more.
    ref_clean: Vec<u64>,
    /// Instances in appended components (START command indices).
    appended: Vec<u64>,
    planted: Vec<u64>,
    /// (entry, command since which the current window knows it).
    since: Vec<(u64, u64)>,
    watch: crate::frontier::Watch,
}

impl JumpScratch {
    fn clear(&mut self) {
        self.starts.clear();
        self.known.clear();
        self.pop_done.clear();
        self.spans.clear();
        self.ref_done.clear();
        self.ref_clean.clear();
        self.appended.clear();
    }
}

/// Where a jump window may stop.
#[derive(Clone, Copy, Debug)]
enum JumpStop {
    /// Once this command has run.
    Command(u64),
    /// Once the entry with this push number has left the frontier.
    Popped(u64),
    /// Once the vertex has been pushed (its first appearance).
    Appeared,
}

/// A face met by incremental decompression.
#[derive(Clone, Copy, Debug)]
struct Met {
    v: [u32; 3],
    /// Index of the command that enumerated it.
    command: u64,
    /// Met in a window opened at an explicit instance: its unknown corners may be any vertex. (In a
    /// first-appearance window of v, unknown corners predate v and so have smaller ids.)
    from_instance: bool,
    deleted: bool,
    /// Absolute position of the status bit in the command stream.
    status_bit: u64,
    /// `next_vertex` where the window resumed: an unknown corner is a vertex of its dummy frontier,
    /// introduced before that point, so by NEW (an id below this) or by an explicit instance (which
    /// names an id below it too, or one of the faceless range at `traversed_vertices` and above).
    unknown_below: u32,
}

impl Met {
    /// Whether stream vertex `o` may be one of the face's corners.
    fn may_hold(&self, o: u32, traversed: u32) -> bool {
        self.v.contains(&o) || (self.v.contains(&UNKNOWN) && (o < self.unknown_below || o >= traversed))
    }
}

/// Counters of what the session did, for measurements.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SessionStats {
    pub commands_decoded: u64,
    pub resumes: u64,
    pub recompressions: u64,
}

/// An editing session over one BFT stream.
#[derive(Clone, Debug)]
pub struct Session {
    bytes: Vec<u8>,
    header: Header,
    opts: EditOptions,
    map: Vec<MapEntry>,
    /// Fine resume points, `fine_per` between two location-map entries (see [`FineEntry`]).
    fine: Vec<FineEntry>,
    fine_interval: u64,
    fine_per: usize,
    /// Bit p: dead flag of the frontier entry with push number p when it left the frontier.
    exit_dead: BitVec<u64>,
    /// Vertex instance table: every explicit instance of a vertex beyond its first.
    instances: InstanceTable,
    /// The components appended since the indexing pass, with their (computed) location entries.
    tail: AppendedRegion,
    /// Side index of the targets positions cannot foresee: (push number of the entry a REF names,
    /// command index of the REF), sorted.
    refs: Vec<(u64, u64)>,
    /// CRC-32 of the bytes before `prefix_len` (everything up to the byte where END starts).
    prefix_crc: u32,
    prefix_len: usize,
    /// CRC of the bytes from `prefix_len` to the CRC field, and the factor that carries a CRC over
    /// them: the stream's CRC is `shift(tail_factor, prefix_crc) ^ tail_crc`.
    tail_crc: u32,
    tail_factor: u32,
    /// Bit offset of END in the command stream.
    end_bit: u64,
    /// Session vertex id -> stream vertex id, and back; None while they are equal.
    to_stream: Option<Vec<u32>>,
    to_session: Option<Vec<u32>>,
    deleted_faces: u64,
    epoch: u32,
    undo: Vec<Undo>,
    /// A frontier buffer kept between resumes.
    spare: DummyBuffer,
    jump: JumpScratch,
    pub stats: SessionStats,
}

fn corrupt(e: impl std::fmt::Display) -> EditError {
    EditError::Corrupt(e.to_string())
}

/// Re-serializes a stream's commands with a status bit per face command (all clear).
fn with_status_bits(bytes: &[u8]) -> Result<Vec<u8>, StreamError> {
    let mut d = Decoder::new(bytes)?;
    let h = *d.header();
    if h.status_bits() {
        return Ok(bytes.to_vec());
    }
    let ctx = CodeContext { status_bits: false, vertex_id_bits: h.vertex_id_bits() };
    let out_ctx = CodeContext { status_bits: true, ..ctx };
    let cmds = &bytes[h.command_offset()..bytes.len() - CRC_LEN];
    // Validate the whole stream with the golden decoder first, then re-serialize command by command.
    while d.step()? != Event::Finished {}
    let mut r = crate::bits::BitReader::new(cmds, h.command_bits);
    let mut w = BitWriter::new();
    loop {
        let cmd = parse_command(&mut r, &ctx).map_err(|kind| {
            StreamError::Command(format::CommandError { bit: r.pos(), command: 0, kind })
        })?;
        write_command(&mut w, &out_ctx, &cmd);
        if cmd == Command::End {
            break;
        }
    }
    let (cbytes, cbits) = w.finish();
    let nh = Header { flags: h.flags | FLAG_STATUS_BITS, command_bits: cbits, ..h };
    Ok(assemble(&nh, &bytes[h.vertex_array_offset()..h.command_offset()], &cbytes))
}

fn assemble(h: &Header, varray: &[u8], cmds: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(format::HEADER_LEN + varray.len() + cmds.len() + CRC_LEN);
    out.extend_from_slice(&h.to_bytes());
    out.extend_from_slice(varray);
    out.extend_from_slice(cmds);
    let crc = format::stream_crc(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn is_degenerate(t: [u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
}

/// Same triangle, same cyclic order (any rotation).
pub fn same_oriented(a: [u32; 3], b: [u32; 3]) -> bool {
    (0..3).any(|r| a[0] == b[r] && a[1] == b[(r + 1) % 3] && a[2] == b[(r + 2) % 3])
}

impl Session {
    /// Opens a stream for editing: gives it status bits if it has none, and builds the location map,
    /// the exit flags and the vertex instance table in one decoding pass.
    pub fn open(bytes: &[u8], opts: EditOptions) -> Result<Session, StreamError> {
        let bytes = with_status_bits(bytes)?;
        let header = Header::parse(&bytes)?;
        let mut s = Session {
            bytes,
            header,
            opts,
            map: Vec::new(),
            fine: Vec::new(),
            fine_interval: 0,
            fine_per: 0,
            exit_dead: BitVec::new(),
            instances: InstanceTable::default(),
            tail: AppendedRegion::default(),
            refs: Vec::new(),
            prefix_crc: 0,
            prefix_len: 0,
            tail_crc: 0,
            tail_factor: 0,
            end_bit: 0,
            to_stream: None,
            to_session: None,
            deleted_faces: 0,
            epoch: 0,
            undo: Vec::new(),
            spare: DummyBuffer::new(),
            jump: JumpScratch::default(),
            stats: SessionStats::default(),
        };
        s.index()?;
        Ok(s)
    }

    /// The one pass that builds the location map, exit flags and instance table.
    fn index(&mut self) -> Result<(), StreamError> {
        let k = self.opts.map_interval.max(1) as u64;
        let jf = self.opts.jump_interval as u64;
        let fine_interval = if jf > 0 && jf < k && k % jf == 0 { jf } else { k };
        let mut d = Decoder::new(&self.bytes)?;
        d.frontier_mut().log_pops();
        let mut map: Vec<MapEntry> = Vec::new();
        let mut fine = Vec::new();
        let mut instances = Vec::new();
        let mut deleted = 0;
        let end_bit;
        let end_state;
        let mut component_start = 0;
        let mut refs = Vec::new();
        let ctx = CodeContext { status_bits: true, vertex_id_bits: self.header.vertex_id_bits() };
        loop {
            d.settle();
            let p = d.resume_point();
            if p.command % fine_interval == 0 {
                let f = d.frontier();
                let tail_dead = !f.is_empty() && f.tail_dead();
                if p.command % k == 0 {
                    map.push(MapEntry { point: p, component_start, tail_dead });
                } else {
                    let base = &map.last().expect("command 0 has an entry").point;
                    fine.push(FineEntry::new(base, &p, tail_dead));
                }
            }
            let ev = d.step()?;
            match ev {
                Event::Triangle { deleted: del, op, bit, command, .. } => {
                    deleted += del as u64;
                    if op == Opcode::Start {
                        component_start = command;
                    }
                    if matches!(op, Opcode::Old | Opcode::Start | Opcode::Ref) {
                        let cmds = self.command_bytes();
                        let mut r = crate::bits::BitReader::at(cmds, self.header.command_bits, bit);
                        match parse_command(&mut r, &ctx) {
                            Ok(Command::Old { vertex, .. }) => instances.push((vertex, command)),
                            Ok(Command::Ref { offset, .. }) => {
                                let k = crate::frontier::offset_from_signed(offset, p.frontier_len as usize)
                                    .expect("the decoder accepted this REF");
                                refs.push((p.pops + k as u64, command));
                            }
                            Ok(Command::Start { corners, .. }) => {
                                for c in corners {
                                    if let Corner::Old(v) = c {
                                        instances.push((v, command));
                                    }
                                }
                            }
                            _ => {}
                        }
                    }
                }
                Event::Finished => {
                    end_bit = p.bit;
                    let f = d.frontier();
                    end_state = (p, !f.is_empty() && f.tail_dead());
                    break;
                }
                Event::NullEdge { .. } => {}
            }
        }
        // Entries still on the frontier at END never reach the head again; log them as they are.
        let f = d.frontier_mut();
        while !f.is_empty() {
            f.pop();
        }
        let (base, log) = f.take_pop_log().expect("pop log enabled above");
        debug_assert_eq!(base, 0);
        refs.sort_unstable();
        self.refs = refs;
        self.map = map;
        self.fine = fine;
        self.fine_interval = fine_interval;
        self.fine_per = (k / fine_interval) as usize - 1;
        self.exit_dead = log;
        self.instances = InstanceTable::indexed(instances);
        self.tail = AppendedRegion::new(end_state.0, end_state.1);
        self.deleted_faces = deleted;
        self.end_bit = end_bit;
        self.prefix_len = self.header.command_offset() + (end_bit / 8) as usize;
        self.prefix_crc = crc32fast::hash(&self.bytes[..self.prefix_len]);
        self.retail();
        Ok(())
    }

    fn command_bytes(&self) -> &[u8] {
        &self.bytes[self.header.command_offset()..self.bytes.len() - CRC_LEN]
    }

    /// The edited stream (with status bits).
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }
    pub fn header(&self) -> &Header {
        &self.header
    }
    pub fn location_map(&self) -> &[MapEntry] {
        &self.map
    }
    pub fn vertex_count(&self) -> u32 {
        self.header.vertex_count
    }
    pub fn locate(&self) -> Locate {
        self.opts.locate
    }
    pub fn deleted_faces(&self) -> u64 {
        self.deleted_faces
    }
    /// Components appended since the stream was opened or last recompressed.
    pub fn appended_components(&self) -> u64 {
        self.tail.count()
    }

    /// Bytes of editor data beyond the stream: location map, exit flags, instance table, id maps.
    pub fn auxiliary_bytes(&self) -> usize {
        self.map.len() * std::mem::size_of::<MapEntry>()
            + self.fine.len() * std::mem::size_of::<FineEntry>()
            + self.spare.bytes()
            + self.exit_dead.as_raw_slice().len() * 8
            + self.instances.bytes()
            + self.refs.len() * std::mem::size_of::<(u64, u64)>()
            + self.to_stream.as_ref().map_or(0, |m| m.len() * 8)
    }

    /// Share of face commands that are deleted or appended.
    pub fn overhead(&self) -> f64 {
        let faces = self.header.triangle_count.max(1) as f64;
        (self.deleted_faces + self.tail.count()) as f64 / faces
    }

    fn stream_id(&self, v: u32) -> Result<u32, EditError> {
        if v >= self.header.vertex_count {
            return Err(EditError::VertexOutOfRange { v, count: self.header.vertex_count });
        }
        Ok(self.to_stream.as_ref().map_or(v, |m| m[v as usize]))
    }
    fn session_id(&self, s: u32) -> u32 {
        if s == UNKNOWN {
            return s;
        }
        self.to_session.as_ref().map_or(s, |m| m[s as usize])
    }

    // ---- incremental decompression ---------------------------------------------------------------

    /// Location entries: the location map's (one per `map_interval` commands of the indexed stream),
    /// then one per appended component (computed, see [`AppendedRegion`]).
    fn entries(&self) -> usize {
        self.map.len() + self.tail.count() as usize
    }

    /// Location entry `j` (see [`Self::entries`]).
    fn entry(&self, j: usize) -> MapEntry {
        match j.checked_sub(self.map.len()) {
            None => self.map[j],
            Some(i) => self.tail.entry(i as u64),
        }
    }

    /// The last location entry that `pred` accepts (`pred` monotone over the entries: true up to some
    /// entry, false after it), entry 0 when none does.
    fn last_entry_where(&self, pred: impl Fn(&MapEntry) -> bool) -> usize {
        match self.tail.last_where(&pred) {
            Some(i) => self.map.len() + i as usize,
            None => self.map.partition_point(|e| pred(e)).saturating_sub(1),
        }
    }

    /// A decoder resumed at location entry `j` on a dummy frontier with the right dead flags.
    fn resume_at(&self, j: usize, buf: DummyBuffer) -> Result<Decoder<'_>, EditError> {
        let e = self.entry(j);
        let p = e.point;
        let f = Frontier::dummy_from_bits(p.pops, p.frontier_len as usize, self.exit_dead.as_raw_slice(), e.tail_dead, buf);
        Decoder::resume(&self.bytes, &p, f).map_err(|e| EditError::Stream(e.into()))
    }

    /// As [`Self::resume_at`] at a checkpoint, writing only the first `filled` dummy entries exactly.
    fn resume_partial(&self, cp: &Checkpoint, filled: usize, buf: DummyBuffer) -> Result<Decoder<'_>, EditError> {
        let p = cp.point;
        let f = Frontier::dummy_partial(p.pops, p.frontier_len as usize, self.exit_dead.as_raw_slice(), cp.tail_dead, filled, buf);
        Decoder::resume(&self.bytes, &p, f).map_err(|e| EditError::Stream(e.into()))
    }

    /// Fine point `i` (1-based) after location-map entry `j`, if stored (never in the appended region).
    fn fine_point(&self, j: usize, i: usize) -> Option<Checkpoint> {
        if j >= self.map.len() {
            return None;
        }
        let f = *self.fine.get(j * self.fine_per + i - 1)?;
        if f.flags & FINE_ABSENT != 0 {
            return None;
        }
        let b = self.map[j].point;
        Some(Checkpoint {
            point: ResumePoint {
                bit: b.bit + f.bit as u64,
                command: b.command + i as u64 * self.fine_interval,
                frontier_len: (b.frontier_len as i64 + f.frontier_len as i64) as u32,
                pops: b.pops + f.pops as u64,
                next_vertex: b.next_vertex + f.vertices as u32,
                in_component: f.flags & FINE_IN_COMPONENT != 0,
            },
            tail_dead: f.flags & FINE_TAIL_DEAD != 0,
        })
    }

    /// The latest checkpoint at or after location entry `j` (and before entry `j + 1`) that `ok`
    /// accepts, the entry itself when no fine point does.
    fn latest_checkpoint(&self, j: usize, ok: impl Fn(&ResumePoint) -> bool) -> Checkpoint {
        if j < self.map.len() {
            for i in (1..=self.fine_per).rev() {
                if let Some(cp) = self.fine_point(j, i) {
                    if ok(&cp.point) {
                        return cp;
                    }
                }
            }
        }
        let e = self.entry(j);
        Checkpoint { point: e.point, tail_dead: e.tail_dead }
    }

    /// The latest checkpoint before stream vertex `s` first appears.
    fn checkpoint_of_vertex(&self, s: u32) -> Checkpoint {
        self.latest_checkpoint(self.entry_of_vertex(s), |p| p.next_vertex <= s)
    }

    /// The latest checkpoint at or before command `c`.
    fn checkpoint_of_command(&self, c: u64) -> Checkpoint {
        self.latest_checkpoint(self.entry_of_command(c), |p| p.command <= c)
    }

    /// The latest checkpoint from which the entry with push number `e` and the two before it all reach
    /// the head (pops + 2 <= e).
    fn checkpoint_before_head(&self, e: u64) -> Checkpoint {
        let j = self.last_entry_where(|m| m.point.pops + 2 <= e);
        self.latest_checkpoint(j, |p| p.pops + 2 <= e)
    }

    /// Location-map entry of the substream holding stream vertex `s`'s first appearance (`s` below
    /// the traversed vertices, so never in the appended region, which introduces no vertex).
    fn entry_of_vertex(&self, s: u32) -> usize {
        self.map.partition_point(|e| e.point.next_vertex <= s).saturating_sub(1)
    }

    /// Location entry of the substream (or appended component) holding command `c`.
    fn entry_of_command(&self, c: u64) -> usize {
        self.last_entry_where(|e| e.point.command <= c)
    }

    /// Every face that uses stream vertex `s` (live and deleted), by incremental decompression: from
    /// its first appearance until it has left the frontier, and likewise from each explicit instance.
    fn faces_of(&mut self, targets: &[u32]) -> Result<Vec<Met>, EditError> {
        if self.opts.locate == Locate::Jump && targets.len() == 1 {
            let jumped = self.faces_of_jump(targets[0])?;
            if self.opts.cross_check {
                let paper = self.faces_of_paper(targets)?;
                let mut a: Vec<u64> = jumped.iter().map(|m| m.command).collect();
                let mut b: Vec<u64> = paper.iter().map(|m| m.command).collect();
                a.sort_unstable();
                b.sort_unstable();
                if a != b {
                    return Err(corrupt(format!("locate methods disagree on vertex {}: jump {a:?}, paper {b:?}", targets[0])));
                }
            }
            return Ok(jumped);
        }
        self.faces_of_paper(targets)
    }

    /// The jump method for one stream vertex `s`: every frontier entry of `s` is followed by its push
    /// number. An entry takes part in faces only (a) right after its push, while it is the tail (NEW,
    /// REF or OLD that pushed it, CLOSE_LEFT), (b) when it and the two entries before it reach the head
    /// (as F[0], F[1] or F[2]), and (c) when a REF names it — so the editor resumes at the location-map
    /// entry just before each of those moments, with the known entries of `s` planted in the dummy
    /// frontier, and follows the entries those moments create.
    fn faces_of_jump(&mut self, s: u32) -> Result<Vec<Met>, EditError> {
        let mut js = std::mem::take(&mut self.jump);
        js.clear();
        let r = self.faces_of_jump_in(s, &mut js);
        self.jump = js;
        r
    }

    fn faces_of_jump_in(&mut self, s: u32, js: &mut JumpScratch) -> Result<Vec<Met>, EditError> {
        let mut out: Vec<Met> = Vec::new();
        if s < self.header.traversed_vertices() {
            js.starts.push((self.checkpoint_of_vertex(s), 0));
        }
        // An instance in an appended component is that component's one face, read from its START
        // without decoding (its frontier entries take part in no other face).
        for c in self.instances.of(s) {
            if self.tail.start_bit(c).is_some() {
                js.appended.push(c);
            } else {
                js.starts.push((self.checkpoint_of_command(c), c));
            }
        }
        // Appearance windows: until the command that introduces s has run.
        for i in 0..js.starts.len() {
            let (cp, until) = js.starts[i];
            let stop = if until == 0 { JumpStop::Appeared } else { JumpStop::Command(until) };
            self.jump_window(s, &cp, stop, js, &mut out)?;
        }
        loop {
            // Entries whose turn at the head has not been decoded, oldest first; then REFs naming known
            // entries outside the windows that knew them.
            // Every discovered entry needs its turn at the head decoded, even one that a later
            // window saw leave the frontier (that window may have begun after e-2 was at the head).
            if let Some(&e) = js.known.iter().find(|e| !js.pop_done.contains(e)) {
                let cp = self.checkpoint_before_head(e);
                self.jump_window(s, &cp, JumpStop::Popped(e), js, &mut out)?;
                js.pop_done.push(e);
                continue;
            }
            // An entry found with no pending REF stays so (REFs done and spans only grow), so each
            // entry's REFs are looked up in the side index until then only.
            let mut pending = None;
            'find: for &e in &js.known {
                if js.ref_clean.contains(&e) {
                    continue;
                }
                let lo = self.refs.partition_point(|&(t, _)| t < e);
                for &(_, c) in self.refs[lo..].iter().take_while(|&&(t, _)| t == e) {
                    if !js.ref_done.contains(&c) && !js.spans.iter().any(|&(x, a, b)| x == e && a <= c && c < b) {
                        pending = Some(c);
                        break 'find;
                    }
                }
                js.ref_clean.push(e);
            }
            let Some(c) = pending else { break };
            js.ref_done.push(c);
            let cp = self.checkpoint_of_command(c);
            self.jump_window(s, &cp, JumpStop::Command(c), js, &mut out)?;
        }
        js.appended.sort_unstable();
        for &c in &js.appended {
            if !out.iter().any(|o| o.command == c) {
                out.push(self.appended_face(c)?);
            }
        }
        Ok(out)
    }

    /// The face of the appended component whose START is command `c` (in the appended region), read
    /// from the START's corners.
    fn appended_face(&self, c: u64) -> Result<Met, EditError> {
        let bit = self.tail.start_bit(c).ok_or_else(|| corrupt(format!("command {c} starts no appended component")))?;
        let ctx = CodeContext { status_bits: true, vertex_id_bits: self.header.vertex_id_bits() };
        let mut r = crate::bits::BitReader::at(self.command_bytes(), self.header.command_bits, bit);
        match parse_command(&mut r, &ctx) {
            Ok(Command::Start { status, corners: [Corner::Old(a), Corner::Old(b), Corner::Old(d)] }) => Ok(Met {
                v: [a, b, d],
                command: c,
                from_instance: true,
                deleted: status,
                status_bit: bit + Opcode::Start.code_len() as u64,
                unknown_below: 0,
            }),
            other => Err(corrupt(format!("appended component at command {c} does not start with START(OLD, OLD, OLD): {other:?}"))),
        }
    }

    /// One resumed window of the jump method; see [`Self::faces_of_jump`].
    fn jump_window(&mut self, s: u32, cp: &Checkpoint, stop: JumpStop, js: &mut JumpScratch, out: &mut Vec<Met>) -> Result<(), EditError> {
        let buf = std::mem::take(&mut self.spare);
        let p = cp.point;
        let dummy_end = p.pops + (p.frontier_len as u64).saturating_sub(1);
        let words = self.exit_dead.as_raw_slice();
        // Only the head region this window will pop is written exactly (see Frontier::dummy_partial),
        // extended as the window advances so that it always holds at least four entries that leave
        // live: settling pops the dead run before a live head, and a step pops at most three more.
        let mut filled_to = (p.pops + JUMP_FILL).min(dummy_end);
        while filled_to < dummy_end && live_count(words, p.pops, filled_to) < 4 {
            filled_to = (filled_to + JUMP_FILL).min(dummy_end);
        }
        let mut guard = fourth_last_live(words, p.pops, filled_to);
        let mut d = self.resume_partial(cp, (filled_to - p.pops) as usize, buf)?;
        let first_cmd = p.command;
        let start_pops = p.pops;
        let pushes0 = p.pops + p.frontier_len as u64;
        // Plant the known entries of s that stand on the frontier here: entry e stands on it exactly
        // while pops <= e < pushes. `known` holds every entry ever discovered.
        js.planted.clear();
        let lo = js.known.partition_point(|&e| e < p.pops);
        js.planted.extend(js.known[lo..].iter().copied().take_while(|&e| e < pushes0));
        for &e in &js.planted {
            d.frontier_mut().plant((e - p.pops) as usize, s);
        }
        let mut watch = std::mem::take(&mut js.watch);
        watch.reset_known(s, &js.planted);
        d.frontier_mut().install_watch(watch);
        js.since.clear();
        js.since.extend(js.planted.iter().map(|&e| (e, first_cmd)));
        let mut decoded = 0u64;
        let mut logged = 0usize;
        loop {
            if filled_to < dummy_end && d.frontier().pops() > guard {
                let words = self.exit_dead.as_raw_slice();
                let pops = d.frontier().pops();
                let mut to = (filled_to + JUMP_FILL).min(dummy_end);
                while to < dummy_end && live_count(words, pops, to) < 4 {
                    to = (to + JUMP_FILL).min(dummy_end);
                }
                d.frontier_mut().refill(filled_to, to, words);
                filled_to = to;
                guard = fourth_last_live(words, pops, filled_to);
            }
            let cmd_before = d.command_index();
            let ev = d.step().map_err(|e| EditError::Stream(e.into()))?;
            decoded += 1;
            if let Event::Triangle { v, deleted, op, bit, command } = ev {
                if v.contains(&s) && !out.iter().any(|o| o.command == command) {
                    out.push(Met {
                        v,
                        command,
                        deleted,
                        status_bit: bit + op.code_len() as u64,
                        from_instance: false,
                        unknown_below: p.next_vertex,
                    });
                }
            }
            let f = d.frontier();
            let w = f.watch().expect("watch set above");
            for &(e, popped) in &w.log[logged..] {
                if popped {
                    if let Some(i) = js.since.iter().position(|&(x, _)| x == e) {
                        let (_, a) = js.since.swap_remove(i);
                        js.spans.push((e, a, cmd_before + 1));
                    }
                    // Its turn at the head was decoded here if the window began early enough.
                    if start_pops + 2 <= e && !js.pop_done.contains(&e) {
                        js.pop_done.push(e);
                    }
                } else {
                    if let Err(i) = js.known.binary_search(&e) {
                        js.known.insert(i, e);
                    }
                    js.since.push((e, cmd_before));
                }
            }
            logged = w.log.len();
            if ev == Event::Finished {
                break;
            }
            let done = match stop {
                JumpStop::Command(c) => d.command_index() > c,
                JumpStop::Popped(e) => f.pops() > e,
                JumpStop::Appeared => w.pushes[0] > 0,
            };
            // An entry of s pushed here stays interesting while it is the tail (CLOSE_LEFT).
            let tail_is_s = !f.is_empty() && w.entries[0].contains(&(f.pushes() - 1));
            if done && !tail_is_s {
                break;
            }
        }
        let end = d.command_index();
        for &(e, a) in &js.since {
            js.spans.push((e, a, end));
        }
        let mut f = d.into_frontier();
        js.watch = f.take_watch().unwrap_or_default();
        self.spare = f.into_dummy_buffer();
        self.stats.commands_decoded += decoded;
        self.stats.resumes += 1;
        Ok(())
    }

    fn faces_of_paper(&mut self, targets: &[u32]) -> Result<Vec<Met>, EditError> {
        // Sites: (location-map entry to resume at, command the window must get past): the first
        // appearance, and every explicit instance.
        let mut sites: Vec<(usize, u64)> = Vec::new();
        // Instances in appended components: their one face each, read without decoding.
        let mut appended: Vec<u64> = Vec::new();
        let traversed = self.header.traversed_vertices();
        for &s in targets {
            if s < traversed {
                sites.push((self.entry_of_vertex(s), 0));
            }
            for c in self.instances.of(s) {
                if self.tail.start_bit(c).is_some() {
                    appended.push(c);
                } else {
                    sites.push((self.entry_of_command(c), c));
                }
            }
        }
        sites.sort_unstable();
        appended.sort_unstable();
        appended.dedup();
        // Merge sites that lie close together into one window (a batch over a region shares one
        // decompression). A window must get past every merged site: an instance's command, or the end
        // of the substream holding a first appearance.
        let end_of = |j: usize| if j + 1 < self.entries() { self.entry(j + 1).point.command } else { u64::MAX };
        let gap = 4 * self.opts.map_interval.max(1) as u64;
        let mut windows: Vec<(usize, u64, bool)> = Vec::new();
        for &(j, c) in &sites {
            let (until, instance) = if c == 0 { (end_of(j), false) } else { (c, true) };
            match windows.last_mut() {
                Some(w) if self.entry(j).point.command <= w.1.saturating_add(gap) => {
                    w.1 = w.1.max(until);
                    w.2 |= instance;
                }
                _ => windows.push((j, until, instance)),
            }
        }
        let mut out: Vec<Met> = Vec::new();
        for (j, until, instance) in windows {
            let met = self.window(j, targets, until, instance)?;
            for m in met {
                if !out.iter().any(|o| o.status_bit == m.status_bit) {
                    out.push(m);
                }
            }
        }
        for c in appended {
            let m = self.appended_face(c)?;
            if !out.iter().any(|o| o.status_bit == m.status_bit) {
                out.push(m);
            }
        }
        Ok(out)
    }

    /// Decodes from entry `j`, past command `until`, until every target vertex that appeared has left
    /// the frontier again. Returns the faces using any target and the command index where it stopped.
    fn window(&mut self, j: usize, targets: &[u32], until: u64, instance: bool) -> Result<Vec<Met>, EditError> {
        let buf = std::mem::take(&mut self.spare);
        let unknown_below = self.entry(j).point.next_vertex;
        let mut d = self.resume_at(j, buf)?;
        d.frontier_mut().set_watch(targets.to_vec());
        let mut met = Vec::new();
        let mut decoded = 0u64;
        let mut appeared = false;
        loop {
            let ev = d.step().map_err(|e| EditError::Stream(e.into()))?;
            decoded += 1;
            match ev {
                Event::Triangle { v, deleted, op, bit, command } => {
                    if v.iter().any(|x| targets.contains(x)) {
                        appeared = true;
                        met.push(Met {
                            v,
                            command,
                            deleted,
                            status_bit: bit + op.code_len() as u64,
                            from_instance: instance,
                            unknown_below,
                        });
                    }
                }
                Event::NullEdge { .. } => {}
                Event::Finished => break,
            }
            let f = d.frontier();
            if f.watch().expect("watch set above").pushes.iter().any(|&p| p > 0) {
                appeared = true;
            }
            if appeared && d.command_index() > until && !f.watched_live() {
                break;
            }
        }
        self.spare = d.into_frontier().into_dummy_buffer();
        self.stats.commands_decoded += decoded;
        self.stats.resumes += 1;
        Ok(met)
    }

    /// Gives faces met in instance windows with corners on the dummy frontier their real vertices, by decoding from the
    /// start of their component (where the frontier is empty, so every vertex is known).
    fn resolve(&mut self, met: &mut [Met]) -> Result<(), EditError> {
        for m in met.iter_mut().filter(|m| m.from_instance && m.v.contains(&UNKNOWN)) {
            let cs = self.entry(self.entry_of_command(m.command)).component_start;
            let mut d = self.resume_at(self.entry_of_command(cs), DummyBuffer::new())?;
            let mut decoded = 0;
            loop {
                let ev = d.step().map_err(|e| EditError::Stream(e.into()))?;
                decoded += 1;
                match ev {
                    Event::Triangle { v, command, .. } if command == m.command => {
                        m.v = v;
                        break;
                    }
                    Event::Finished => return Err(corrupt("face vanished while resolving its corners")),
                    _ => {}
                }
            }
            drop(d);
            self.stats.commands_decoded += decoded;
            self.stats.resumes += 1;
        }
        Ok(())
    }

    /// Live faces using `target` whose corners are all known (resolving the others).
    /// Live faces that use every vertex of `all` (stream ids), with those vertices known: the paper's
    /// method decodes from the smallest one's first appearance (the others come later, so they are
    /// known); jumps follow each vertex and join the faces they meet by command index.
    fn live_faces_with(&mut self, all: &[u32]) -> Result<Vec<Met>, EditError> {
        let target = *all.iter().min().expect("at least one vertex");
        if self.opts.locate == Locate::Paper {
            let mut met: Vec<Met> = self.faces_of(&[target])?.into_iter().filter(|m| !m.deleted).collect();
            self.resolve(&mut met)?;
            return Ok(met.into_iter().filter(|m| all.iter().all(|x| m.v.contains(x))).collect());
        }
        let mut met: Vec<Met> = self.faces_of(&[target])?.into_iter().filter(|m| !m.deleted).collect();
        let mut others: Vec<u32> = all.iter().copied().filter(|&x| x != target).collect();
        others.sort_unstable();
        others.dedup();
        // A face that cannot hold one of the others is not among that vertex's faces; when every face
        // left holds all of them as known corners, their lookups would change nothing. (So a duplicate
        // check of a face of three unrelated vertices pays one lookup, not three.)
        let traversed = self.header.traversed_vertices();
        met.retain(|m| others.iter().all(|&o| m.may_hold(o, traversed)));
        if met.iter().all(|m| !m.v.contains(&UNKNOWN)) {
            return Ok(met);
        }
        for o in others {
            let theirs = self.faces_of(&[o])?;
            met.retain_mut(|m| match theirs.iter().find(|t| t.command == m.command) {
                Some(t) => {
                    for i in 0..3 {
                        if m.v[i] == UNKNOWN {
                            m.v[i] = t.v[i];
                        }
                    }
                    true
                }
                None => false,
            });
        }
        Ok(met)
    }

    // ---- in-place changes --------------------------------------------------------------------------

    /// Flips the status bit at absolute command-stream bit `bit`, updating the CRC.
    /// Flips several status bits with one CRC update.
    fn flip_status_many(&mut self, bits: &[u64]) {
        let coff = self.header.command_offset();
        let mut changes: Vec<(u64, u8)> = Vec::with_capacity(bits.len());
        let mut tail_touched = false;
        for &bit in bits {
            let at = coff + (bit / 8) as usize;
            let mask = 0x80u8 >> (bit % 8);
            if self.bytes[at] & mask != 0 {
                self.deleted_faces -= 1;
            } else {
                self.deleted_faces += 1;
            }
            self.bytes[at] ^= mask;
            if at < self.prefix_len {
                changes.push((at as u64, mask));
            } else {
                tail_touched = true;
            }
        }
        changes.sort_unstable_by_key(|c| c.0);
        self.prefix_crc ^= crate::crc::delta_many(self.prefix_len as u64, &changes);
        if tail_touched {
            self.retail();
        }
        self.write_crc();
    }

    fn flip_status(&mut self, bit: u64) {
        let at = self.header.command_offset() + (bit / 8) as usize;
        let mask = 0x80u8 >> (bit % 8);
        let was = self.bytes[at] & mask != 0;
        self.bytes[at] ^= mask;
        if was {
            self.deleted_faces -= 1;
        } else {
            self.deleted_faces += 1;
        }
        self.patched(at, mask);
    }

    /// Bookkeeping after byte `at` was XORed with `x`.
    fn patched(&mut self, at: usize, x: u8) {
        if at < self.prefix_len {
            self.prefix_crc ^= crate::crc::delta(self.prefix_len as u64, at as u64, x);
        } else {
            self.retail();
        }
        self.write_crc();
    }

    /// Recomputes the tail's CRC and shift factor after the bytes past the prefix changed.
    fn retail(&mut self) {
        let end = self.bytes.len() - CRC_LEN;
        self.tail_crc = crc32fast::hash(&self.bytes[self.prefix_len..end]);
        self.tail_factor = crate::crc::shift_factor((end - self.prefix_len) as u64);
    }

    fn write_crc(&mut self) {
        let end = self.bytes.len() - CRC_LEN;
        let crc = crate::crc::shift(self.tail_factor, self.prefix_crc) ^ self.tail_crc;
        self.bytes[end..].copy_from_slice(&crc.to_le_bytes());
    }

    /// Writes a header field range and updates the CRC.
    fn set_header(&mut self, h: Header) {
        let nb = h.to_bytes();
        for (i, &b) in nb.iter().enumerate() {
            let x = self.bytes[i] ^ b;
            if x != 0 {
                self.bytes[i] = b;
                self.prefix_crc ^= crate::crc::delta(self.prefix_len as u64, i as u64, x);
            }
        }
        self.header = h;
    }

    // ---- the primitives ----------------------------------------------------------------------------

    /// Applies one primitive; on error nothing has changed.
    pub fn apply(&mut self, op: &EditOp) -> Result<(), EditError> {
        self.apply_in_place(op)?;
        self.maybe_recompress()
    }

    /// [`Self::apply`] without the automatic recompression.
    pub(crate) fn apply_in_place(&mut self, op: &EditOp) -> Result<(), EditError> {
        match *op {
            EditOp::MoveVertex { v, to } => self.move_vertex(v, [to.0, to.1, to.2]),
            EditOp::DeleteVertex { v } => self.delete_vertex(v),
            EditOp::DeleteEdge { v0, v1 } => self.delete_edge(v0, v1),
            EditOp::DeleteFace { v0, v1, v2 } => self.delete_face(v0, v1, v2),
            EditOp::AddFace { v0, v1, v2 } => self.add_face(v0, v1, v2),
        }
    }

    /// Undo steps recorded so far.
    pub(crate) fn undo_depth(&self) -> usize {
        self.undo.len()
    }

    /// Recompresses if the overhead passed the threshold.
    pub(crate) fn recompress_if_due(&mut self) -> Result<(), EditError> {
        self.maybe_recompress()
    }

    fn delete_met(&mut self, met: Vec<Met>) {
        let bits: Vec<u64> = met.iter().map(|m| m.status_bit).collect();
        let faces = met.iter().map(|m| m.v.map(|x| self.session_id(x))).collect();
        self.flip_status_many(&bits);
        self.undo.push(Undo::Deleted { bits, faces, epoch: self.epoch });
    }

    pub fn delete_vertex(&mut self, v: u32) -> Result<(), EditError> {
        let s = self.stream_id(v)?;
        let met: Vec<Met> = self.faces_of(&[s])?.into_iter().filter(|m| !m.deleted && m.v.contains(&s)).collect();
        if met.is_empty() {
            return Err(EditError::NoLiveFace { v });
        }
        self.delete_met(met);
        Ok(())
    }

    /// Deletes vertices one after another (each an undo step) after locating all of them in one shared
    /// window, without the automatic recompression. On error returns the index of the failing vertex;
    /// earlier ones stay applied (the batch layer undoes them).
    pub fn delete_vertices(&mut self, vs: &[u32]) -> Result<(), (usize, EditError)> {
        // Ids are checked in order, as a script would meet them: an out-of-range id fails at its own op.
        let ss: Vec<Result<u32, EditError>> = vs.iter().map(|&v| self.stream_id(v)).collect();
        let mut targets: Vec<u32> = ss.iter().filter_map(|r| r.as_ref().ok().copied()).collect();
        targets.sort_unstable();
        targets.dedup();
        let met = if targets.is_empty() { Vec::new() } else { self.faces_of_paper(&targets).map_err(|e| (0, e))? };
        let mut taken = vec![false; met.len()];
        for (k, r) in ss.into_iter().enumerate() {
            let s = r.map_err(|e| (k, e))?;
            let mine: Vec<usize> = (0..met.len()).filter(|&i| !taken[i] && !met[i].deleted && met[i].v.contains(&s)).collect();
            if mine.is_empty() {
                return Err((k, EditError::NoLiveFace { v: vs[k] }));
            }
            for &i in &mine {
                taken[i] = true;
            }
            self.delete_met(mine.into_iter().map(|i| met[i]).collect());
        }
        Ok(())
    }

    pub fn delete_edge(&mut self, v0: u32, v1: u32) -> Result<(), EditError> {
        let (s0, s1) = (self.stream_id(v0)?, self.stream_id(v1)?);
        let met: Vec<Met> =
            self.live_faces_with(&[s0, s1])?.into_iter().filter(|m| m.v.contains(&s0) && m.v.contains(&s1)).collect();
        if met.is_empty() || s0 == s1 {
            return Err(EditError::NoSuchEdge { v0, v1 });
        }
        self.delete_met(met);
        Ok(())
    }

    /// The live faces equal to (s0, s1, s2) with that orientation.
    fn find_face(&mut self, t: [u32; 3]) -> Result<Vec<Met>, EditError> {
        Ok(self.live_faces_with(&t)?.into_iter().filter(|m| same_oriented(m.v, t)).collect())
    }

    pub fn delete_face(&mut self, v0: u32, v1: u32, v2: u32) -> Result<(), EditError> {
        let t = [self.stream_id(v0)?, self.stream_id(v1)?, self.stream_id(v2)?];
        let mut met = self.find_face(t)?;
        if met.is_empty() {
            return Err(EditError::NoSuchFace { v0, v1, v2 });
        }
        met.truncate(1);
        self.delete_met(met);
        Ok(())
    }

    pub fn add_face(&mut self, v0: u32, v1: u32, v2: u32) -> Result<(), EditError> {
        let t = [self.stream_id(v0)?, self.stream_id(v1)?, self.stream_id(v2)?];
        if is_degenerate(t) {
            return Err(EditError::RepeatedVertex { v0, v1, v2 });
        }
        if !self.find_face(t)?.is_empty() {
            return Err(EditError::DuplicateFace { v0, v1, v2 });
        }
        let bit = self.append_face(t)?;
        self.undo.push(Undo::Added { bit, face: [v0, v1, v2], epoch: self.epoch });
        Ok(())
    }

    /// Appends START(OLD t0, OLD t1, OLD t2) and three NULLs before END; returns the status bit's position.
    fn append_face(&mut self, t: [u32; 3]) -> Result<u64, EditError> {
        let h = self.header;
        let ctx = CodeContext { status_bits: true, vertex_id_bits: h.vertex_id_bits() };
        let start = Command::Start { status: false, corners: t.map(Corner::Old) };
        let mut w = BitWriter::new();
        // Re-write the partial byte where END starts, then START and END.
        let e = self.end_bit;
        let coff = h.command_offset();
        let first = coff + (e / 8) as usize;
        let keep = (e % 8) as u32;
        if keep > 0 {
            w.write((self.bytes[first] >> (8 - keep)) as u64, keep);
        }
        // A one-face component: its seed, then a NULL for each of the three frontier edges.
        write_command(&mut w, &ctx, &start);
        for _ in 0..3 {
            write_command(&mut w, &ctx, &Command::Null);
        }
        let new_end = e + w.bit_len() - keep as u64;
        let width = new_end - e;
        if !self.tail.fits(width) {
            return Err(corrupt("appended components differ in length"));
        }
        write_command(&mut w, &ctx, &Command::End);
        let (tail, _) = w.finish();
        let status_bit = e + Opcode::Start.code_len() as u64;
        let nh = Header {
            triangle_count: h.triangle_count + 1,
            command_count: h.command_count + 4,
            component_count: h.component_count + 1,
            command_bits: new_end + Opcode::End.code_len() as u64,
            max_frontier: h.max_frontier.max(3),
            ..h
        };
        if nh.triangle_count == u32::MAX || nh.stream_len().is_none() {
            return Err(corrupt("stream too large to append to"));
        }
        self.set_header(nh);
        self.bytes.truncate(first);
        self.bytes.extend_from_slice(&tail);
        self.bytes.extend_from_slice(&[0; CRC_LEN]);
        // The prefix CRC now extends over the bytes before the new END.
        let new_prefix = coff + (new_end / 8) as usize;
        let add = crc32fast::hash(&self.bytes[self.prefix_len..new_prefix]);
        self.prefix_crc = crate::crc::combine(self.prefix_crc, add, (new_prefix - self.prefix_len) as u64);
        self.prefix_len = new_prefix;
        self.end_bit = new_end;
        self.retail();
        self.write_crc();
        // The appended START is a new instance of each corner, and a new location entry.
        let c = (h.command_count - 1) as u64; // the START took END's index
        debug_assert_eq!(self.tail.entry(self.tail.count()).point.command, c);
        debug_assert_eq!(self.tail.entry(self.tail.count()).point.bit, e);
        for v in t {
            self.instances.insert_appended(v, c);
        }
        // Exit flags of its six entries (the seed's three leave live under the NULLs, which push them
        // back dead), so that a dummy frontier at a later START reads them.
        debug_assert_eq!(self.exit_dead.len() as u64, self.tail.pushes_at_end());
        self.exit_dead.extend([false, false, false, true, true, true]);
        self.tail.push(width);
        Ok(status_bit)
    }

    pub fn move_vertex(&mut self, v: u32, to: [f64; 3]) -> Result<(), EditError> {
        let s = self.stream_id(v)?;
        let h = self.header;
        let step = h.step();
        let span = step * ((1u64 << h.quant_bits) - 1) as f64;
        // The quantization box: every axis spans min .. min + (2^bits - 1) * step.
        let inside = |i: usize| to[i].is_finite() && to[i] >= h.bbox_min[i] && to[i] <= h.bbox_min[i] + span;
        if !(0..3).all(inside) {
            let max = [0, 1, 2].map(|i| h.bbox_min[i] + span);
            return Err(EditError::OutsideBox { x: to[0], y: to[1], z: to[2], min: h.bbox_min, max });
        }
        let q = [0, 1, 2].map(|i| format::quantize(to[i], h.bbox_min[i], step, h.quant_bits));
        let old = self.record(s);
        self.write_record(s, (q, old.1));
        self.undo.push(Undo::Moved { v, record: old });
        Ok(())
    }

    fn record(&self, s: u32) -> ([u32; 3], u16) {
        let h = &self.header;
        crate::decode::read_vertex_record(h, &self.bytes[h.vertex_array_offset()..h.command_offset()], s)
            .expect("vertex id checked")
    }

    fn write_record(&mut self, s: u32, rec: ([u32; 3], u16)) {
        let h = self.header;
        let qb = h.quant_bits as u32;
        let base = (h.vertex_array_offset() as u64) * 8 + s as u64 * h.vertex_record_bits();
        let mut w = BitWriter::new();
        for q in rec.0 {
            w.write(q as u64, qb);
        }
        if h.colours() {
            w.write(rec.1 as u64, 16);
        }
        let (bits, n) = w.finish();
        let (first, last) = ((base / 8) as usize, ((base + n - 1) / 8) as usize);
        let old: Vec<u8> = self.bytes[first..=last].to_vec();
        for i in 0..n {
            let b = (bits[(i / 8) as usize] >> (7 - i % 8)) & 1;
            let p = base + i;
            let mask = 0x80u8 >> (p % 8);
            let at = (p / 8) as usize;
            self.bytes[at] = if b != 0 { self.bytes[at] | mask } else { self.bytes[at] & !mask };
        }
        for (i, o) in old.iter().enumerate() {
            let x = o ^ self.bytes[first + i];
            if x != 0 {
                self.prefix_crc ^= crate::crc::delta(self.prefix_len as u64, (first + i) as u64, x);
            }
        }
        self.write_crc();
    }

    // ---- undo ------------------------------------------------------------------------------------

    /// Undoes the last primitive; false when there is nothing to undo.
    pub fn undo(&mut self) -> Result<bool, EditError> {
        let Some(u) = self.undo.pop() else { return Ok(false) };
        match u {
            Undo::Deleted { bits, faces, epoch } => {
                if epoch == self.epoch {
                    self.flip_status_many(&bits);
                } else {
                    // The stream was recompressed since: put the faces back as appended components.
                    for f in faces {
                        let t = [self.stream_id(f[0])?, self.stream_id(f[1])?, self.stream_id(f[2])?];
                        self.append_face(t)?;
                    }
                }
            }
            Undo::Added { bit, face, epoch } => {
                if epoch == self.epoch {
                    self.flip_status(bit);
                } else {
                    let t = [self.stream_id(face[0])?, self.stream_id(face[1])?, self.stream_id(face[2])?];
                    let met = self.find_face(t)?;
                    if let Some(m) = met.first() {
                        self.flip_status(m.status_bit);
                    }
                }
            }
            Undo::Moved { v, record } => {
                let s = self.stream_id(v)?;
                self.write_record(s, record);
            }
        }
        Ok(true)
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    // ---- recompression -----------------------------------------------------------------------------

    fn maybe_recompress(&mut self) -> Result<(), EditError> {
        if let Some(t) = self.opts.recompress_threshold {
            if self.overhead() > t {
                self.recompress()?;
            }
        }
        Ok(())
    }

    /// Gives this epoch's undo records the full vertex triples of their faces (a window may have met a
    /// face with corners on the dummy frontier), so they survive a recompression.
    fn resolve_undo_faces(&mut self) -> Result<(), EditError> {
        let epoch = self.epoch;
        let needed = self.undo.iter().any(|u| matches!(u, Undo::Deleted { epoch: e, faces, .. } if *e == epoch && faces.iter().any(|f| f.contains(&UNKNOWN))));
        if !needed {
            return Ok(());
        }
        let mut by_bit = std::collections::HashMap::new();
        let mut d = Decoder::new(&self.bytes).map_err(|e| EditError::Stream(e.into()))?;
        loop {
            match d.step().map_err(|e| EditError::Stream(e.into()))? {
                Event::Triangle { v, op, bit, .. } => {
                    by_bit.insert(bit + op.code_len() as u64, v);
                }
                Event::NullEdge { .. } => {}
                Event::Finished => break,
            }
        }
        let to_session = self.to_session.clone();
        let sid = |x: u32| to_session.as_ref().map_or(x, |m| m[x as usize]);
        for u in &mut self.undo {
            if let Undo::Deleted { bits, faces, epoch: e } = u {
                if *e == epoch {
                    *faces = bits.iter().map(|b| by_bit[b].map(sid)).collect();
                }
            }
        }
        Ok(())
    }

    /// Decodes the live mesh with session vertex ids (faceless vertices included).
    pub fn live_mesh(&self) -> Result<Mesh, EditError> {
        let d = decode_all(&self.bytes)?;
        let n = d.mesh.positions.len();
        let mut positions = vec![[0.0; 3]; n];
        let mut colors = d.mesh.colors.as_ref().map(|_| vec![[0u8; 3]; n]);
        for s in 0..n {
            let v = self.session_id(s as u32) as usize;
            positions[v] = d.mesh.positions[s];
            if let (Some(c), Some(dc)) = (&mut colors, &d.mesh.colors) {
                c[v] = dc[s];
            }
        }
        let triangles = d.mesh.triangles.iter().map(|t| t.map(|x| self.session_id(x))).collect();
        Ok(Mesh { positions, colors, triangles })
    }

    /// Recompresses the live mesh on the same quantization grid, keeping session vertex ids.
    pub fn recompress(&mut self) -> Result<(), EditError> {
        self.resolve_undo_faces()?;
        let mesh = self.live_mesh()?;
        let enc = self.encode_on_grid(&mesh, true, true)?;
        // Stream id of each session vertex.
        let to_stream: Vec<u32> = enc.index_map.iter().map(|&x| x as u32).collect();
        let mut to_session = vec![0u32; to_stream.len()];
        for (v, &s) in to_stream.iter().enumerate() {
            to_session[s as usize] = v as u32;
        }
        let identity = to_stream.iter().enumerate().all(|(v, &s)| v as u32 == s);
        self.bytes = enc.bytes;
        self.header = Header::parse(&self.bytes).map_err(|e| EditError::Stream(e.into()))?;
        self.to_stream = (!identity).then_some(to_stream);
        self.to_session = (!identity).then_some(to_session);
        self.epoch += 1;
        self.stats.recompressions += 1;
        self.index().map_err(EditError::Stream)?;
        Ok(())
    }

    /// Compresses `mesh` on this stream's grid (its bounding box and quantization bits).
    fn encode_on_grid(&self, mesh: &Mesh, status_bits: bool, keep: bool) -> Result<crate::encode::Encoded, EditError> {
        let h = self.header;
        let opts = EncodeOptions {
            quant_bits: h.quant_bits,
            max_frontier: (h.max_frontier as usize).max(1 << 20),
            status_bits,
            keep_unreferenced: keep,
        };
        crate::encode::compress_on_grid(mesh, &opts, Some((h.bbox_min, h.bbox_max))).map_err(corrupt)
    }

    /// Ends the session: recompresses without status bits and drops faceless vertices. Returns the
    /// stream and, for each session vertex id, its id in the final stream (-1 when dropped).
    pub fn finalize(self) -> Result<(Vec<u8>, Vec<i64>), EditError> {
        let mesh = self.live_mesh()?;
        let enc = self.encode_on_grid(&mesh, false, false)?;
        Ok((enc.bytes, enc.index_map))
    }
}


