//! Compression-domain editing (paper §4): edit a mesh while it stays a BFT stream.
//!
//! A [`Session`] holds the stream (with a status bit per face command), a location map of one entry per
//! K commands, the dead flag each frontier entry carries when it reaches the head (so a dummy frontier
//! has the right flags), and the vertex instance table. Deletes flip status bits in place; add-face
//! appends a one-face component; move-vertex rewrites a vertex record. The CRC-32 is updated from the
//! changed bytes only. Nothing here does I/O.

//!
//! Where each part lives: the [`Session`] struct, its options and accessors here; the location map and
//! the indexing pass in `location_map`; locating a vertex's faces in `locate`, by the paper's method in
//! `paper` and by jumps in `jump` (whose windows decode with the window decoder in `window`); applying
//! and undoing changes in `change` (the CRC carries of status-bit flips in `crate::crc::carry`); recompression
//! in `recompress`; the vertex instance table in `instances`.

mod change;
pub mod generic;
pub mod halfedge;
mod instances;
mod jump;
mod locate;
mod location_map;
mod packed;
mod paper;
mod recompress;
pub mod script;
mod window;

use crate::format::{Header, StreamError};
use crate::frontier::{DummyBuffer, UNKNOWN};
use bitvec::vec::BitVec;
use change::Undo;
use instances::{AppendedRegion, InstanceTable};
use jump::JumpScratch;
use location_map::with_status_bits;
pub use location_map::MapEntry;
pub use packed::LocationMap;
use packed::RefIndex;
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
/// How a [`Session`] indexes, locates and recompresses.
pub struct EditOptions {
    /// Commands per location-map entry (the paper's 100).
    pub map_interval: usize,
    /// Commands per fine resume point of the jump method, between two location-map entries (stored as
    /// 8-byte deltas from the entry before; the paper's method does not use them). Must divide
    /// `map_interval`; otherwise, or when 0, jumps resume at location-map entries only.
    pub jump_interval: usize,
    /// Which method locates a vertex's faces.
    pub locate: Locate,
    /// Recompress when deleted faces plus appended components exceed this share of all face commands.
    pub recompress_threshold: Option<f64>,
    /// Locate every target with both methods and fail with [`EditError::Corrupt`] if they disagree
    /// (for tests: the paper's method checks the jumps).
    pub cross_check: bool,
}

impl Default for EditOptions {
    fn default() -> Self {
        EditOptions {
            map_interval: 100,
            jump_interval: 25,
            locate: Locate::Jump,
            recompress_threshold: Some(0.5),
            cross_check: false,
        }
    }
}

/// Errors of an edit primitive (the script layer adds the op's index).
#[derive(Debug, Error, Clone, PartialEq)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum EditError {
    #[error("vertex {v} out of range (the session has {count} vertices)")]
    /// Session vertex `v` is not below the vertex count `count`.
    VertexOutOfRange { v: u32, count: u32 },
    #[error("vertex {v} has no live face")]
    /// Vertex `v` has no live face.
    NoLiveFace { v: u32 },
    #[error("no live face has the edge {v0}-{v1}")]
    /// No live face has the edge `v0`-`v1`.
    NoSuchEdge { v0: u32, v1: u32 },
    #[error("no live face ({v0}, {v1}, {v2}) in that cyclic order")]
    /// No live face (`v0`, `v1`, `v2`) in that cyclic order.
    NoSuchFace { v0: u32, v1: u32, v2: u32 },
    #[error("face ({v0}, {v1}, {v2}) repeats a vertex")]
    /// The face (`v0`, `v1`, `v2`) repeats a vertex.
    RepeatedVertex { v0: u32, v1: u32, v2: u32 },
    #[error("face ({v0}, {v1}, {v2}) is already live with that orientation")]
    /// The face (`v0`, `v1`, `v2`) is already live with that orientation.
    DuplicateFace { v0: u32, v1: u32, v2: u32 },
    #[error(
        "position ({}, {}, {}) lies outside the stream's quantization box ({}, {}, {})..({}, {}, {})",
        script::Coord(*x), script::Coord(*y), script::Coord(*z),
        script::Coord(min[0]), script::Coord(min[1]), script::Coord(min[2]),
        script::Coord(max[0]), script::Coord(max[1]), script::Coord(max[2])
    )]
    /// The position (`x`, `y`, `z`) lies outside the quantization box `min`..`max`.
    OutsideBox { x: f64, y: f64, z: f64, min: [f64; 3], max: [f64; 3] },
    #[error("stream: {0}")]
    /// The stream could not be decoded.
    Stream(#[from] StreamError),
    #[error("the session's stream is corrupt: {0}")]
    /// The session's stream or index is inconsistent (a bug).
    Corrupt(String),
}

/// Counters of what the session did, for measurements.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SessionStats {
    /// Commands decoded by incremental decompression.
    pub commands_decoded: u64,
    /// Resumes (windows opened).
    pub resumes: u64,
    /// Recompressions.
    pub recompressions: u64,
}

/// An editing session over one BFT stream.
#[derive(Clone, Debug)]
pub struct Session {
    bytes: Vec<u8>,
    header: Header,
    opts: EditOptions,
    /// The location map, with the jump method's fine resume points.
    map: LocationMap,
    /// Bit p: dead flag of the frontier entry with push number p when it left the frontier.
    exit_dead: BitVec<u64>,
    /// Vertex instance table: every explicit instance of a vertex beyond its first.
    instances: InstanceTable,
    /// The components appended since the indexing pass, with their (computed) location entries.
    tail: AppendedRegion,
    /// Side index of the targets positions cannot foresee: the REF commands that name an entry before
    /// its head checkpoint.
    refs: RefIndex,
    /// CRC-32 of the bytes before `prefix_len` (everything up to the byte where END starts).
    prefix_crc: u32,
    prefix_len: usize,
    /// CRC of the bytes from `prefix_len` to the CRC field: the stream's CRC is `prefix_crc` carried
    /// over those bytes, XOR `tail_crc`.
    tail_crc: u32,
    /// Bit offset of END in the command stream.
    end_bit: u64,
    /// Session vertex id -> stream vertex id, and back; None while they are equal.
    to_stream: Option<Vec<u32>>,
    to_session: Option<Vec<u32>>,
    deleted_faces: u64,
    epoch: u32,
    undo: Vec<Undo>,
    /// Version 2: the override records (moved vertices), sorted by stream id, as the stream holds them.
    overrides: Vec<crate::positions::Override>,
    /// The golden decoder's dummy-frontier buffer, kept between the paper method's windows (the jump
    /// method's windows keep theirs in `jump`).
    spare: DummyBuffer,
    jump: JumpScratch,
    /// The faces a delete-vertex met, and the byte changes of a status-bit flip (kept between
    /// primitives, so a delete allocates only its undo record).
    met: Vec<locate::Met>,
    crc_changes: Vec<(u64, u8)>,
    /// What the session did so far.
    pub stats: SessionStats,
}

fn corrupt(e: impl std::fmt::Display) -> EditError {
    EditError::Corrupt(e.to_string())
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
            map: LocationMap::default(),
            exit_dead: BitVec::new(),
            instances: InstanceTable::default(),
            tail: AppendedRegion::default(),
            refs: RefIndex::default(),
            prefix_crc: 0,
            prefix_len: 0,
            tail_crc: 0,
            end_bit: 0,
            to_stream: None,
            to_session: None,
            deleted_faces: 0,
            epoch: 0,
            undo: Vec::new(),
            overrides: Vec::new(),
            spare: DummyBuffer::new(),
            jump: JumpScratch::default(),
            met: Vec::new(),
            crc_changes: Vec::new(),
            stats: SessionStats::default(),
        };
        s.index()?;
        s.load_overrides()?;
        Ok(s)
    }

    /// The edited stream (with status bits).
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }
    /// The current header.
    pub fn header(&self) -> &Header {
        &self.header
    }
    /// The location map of the indexed stream.
    pub fn location_map(&self) -> &LocationMap {
        &self.map
    }
    /// Vertices of the session (faceless ones included).
    pub fn vertex_count(&self) -> u32 {
        self.header.vertex_count
    }
    /// The method that locates faces.
    pub fn locate(&self) -> Locate {
        self.opts.locate
    }
    /// Face commands with their status bit set.
    pub fn deleted_faces(&self) -> u64 {
        self.deleted_faces
    }
    /// Components appended since the stream was opened or last recompressed.
    pub fn appended_components(&self) -> u64 {
        self.tail.count()
    }

    /// Bytes of editor data beyond the stream: location map, exit flags, instance table, id maps.
    pub fn auxiliary_bytes(&self) -> usize {
        self.auxiliary_breakdown().iter().map(|&(_, n)| n).sum()
    }

    /// [`Session::auxiliary_bytes`] part by part: (name, bytes), in a fixed order.
    pub fn auxiliary_breakdown(&self) -> [(&'static str, usize); 7] {
        [
            ("location_map", self.map.bytes().0),
            ("fine_points", self.map.bytes().1),
            ("frontier_buffer", self.spare.bytes() + self.jump.bufs.bytes()),
            ("exit_flags", self.exit_dead.as_raw_slice().len() * 8),
            ("instance_table", self.instances.bytes()),
            ("ref_index", self.refs.bytes()),
            ("id_maps", self.to_stream.as_ref().map_or(0, |m| m.len() * 8)),
        ]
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
}
