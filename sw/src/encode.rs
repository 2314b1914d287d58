//! The BFT compressor: a breadth-first traversal over directed half-edges that takes dirty input
//! (non-manifold edges and vertices, duplicates, inconsistent orientation) and loses no triangle.
//!
//! Every triangle the traversal cannot reach from the frontier is picked up later as the seed of a new
//! component, so any choice the traversal makes (a forced NULL under a frontier limit, a twin kill) costs
//! bits, never triangles.

mod nearest;

use crate::bits::BitWriter;
use crate::command::{write_command, CodeContext, Command, Corner, Opcode};
use crate::format::{self, Header, CRC_LEN, FLAG_COLOURS, FLAG_STATUS_BITS, HEADER_LEN, MAX_VERTICES};
use crate::frontier::Frontier;
use crate::mesh::Mesh;
use std::collections::BTreeMap;
use thiserror::Error;

#[derive(Clone, Debug)]
/// Options of the compressor.
pub struct EncodeOptions {
    /// Bits per quantized coordinate (1..=16).
    pub quant_bits: u8,
    /// Largest frontier the stream may need (the decoder's RAM depth); at least 3.
    pub max_frontier: usize,
    /// Give every face command a status bit (all clear), as the editor and the hardware need.
    pub status_bits: bool,
    /// Keep unreferenced vertices as isolated records at the end of the vertex array (recompression in
    /// an editing session keeps faceless vertices this way) instead of dropping them.
    pub keep_unreferenced: bool,
    /// Format version to write: 1 (raw vertex records) or 2 (predicted vertex section).
    pub format_version: u16,
    /// Version 2: how far back, in vertices, predictions may reach (`2^window_bits`, 1..=24).
    pub window_bits: u8,
}

impl Default for EncodeOptions {
    fn default() -> Self {
        EncodeOptions {
            quant_bits: 16,
            max_frontier: 1 << 20,
            status_bits: false,
            keep_unreferenced: false,
            format_version: format::VERSION,
            window_bits: crate::positions::DEFAULT_WINDOW_BITS,
        }
    }
}

/// Why a mesh could not be compressed.
#[derive(Debug, Error, Clone, PartialEq)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum EncodeError {
    #[error("quantization bits {0} out of range 1..=16")]
    /// Quantization bits out of 1..=16.
    QuantBits(u8),
    #[error("format version {0} is not 1 or 2")]
    /// A format version this crate cannot write.
    FormatVersion(u16),
    #[error("position window of 2^{0} vertices out of range (window bits 1..=24)")]
    /// Window bits out of 1..=24.
    WindowBits(u8),
    #[error("max frontier {0} is below 3 (a seed triangle needs three entries)")]
    /// Frontier limit below 3.
    MaxFrontier(usize),
    #[error("face {face} refers to vertex {vertex}, but there are {count} vertices")]
    /// Face `face` names vertex `vertex`, not below the vertex count `count`.
    VertexOutOfRange { face: usize, vertex: u32, count: usize },
    #[error("vertex {vertex} has a non-finite coordinate")]
    /// Vertex `vertex` has a non-finite coordinate.
    NonFinite { vertex: usize },
    #[error("{what} {count} exceeds the format's limit")]
    /// Too many of `what` (`count`) for the format.
    TooLarge { what: &'static str, count: u64 },
    /// The box's extent on `axis` (0 = x) is beyond `f64`: the stream could not hold it.
    #[error(
        "the bounding box's extent overflows f64: on the {} axis it spans {min:e} to {max:e}",
        AXES[*.axis]
    )]
    /// The bounding box's extent on `axis` (`min`..`max`) is not finite.
    ExtentOverflow { axis: usize, min: f64, max: f64 },
    /// The quantization grid on `axis` (which spans the largest extent from the axis's minimum)
    /// would end beyond `f64`, so the largest quantized values would decode to infinity.
    #[error(
        "the quantization grid overflows f64: on the {} axis it would span {extent:e} (the largest extent) from {min:e}",
        AXES[*.axis]
    )]
    /// The quantization grid on `axis` (from `min`, `extent` wide) does not fit.
    GridOverflow { axis: usize, min: f64, extent: f64 },
}

const AXES: [char; 3] = ['x', 'y', 'z'];

/// Checks that the quantization grid on the box `lo`..`hi` can be coded ([`format::grid_step`]).
/// Returns the step.
fn check_grid(lo: [f64; 3], hi: [f64; 3], bits: u8) -> Result<f64, EncodeError> {
    format::grid_step(lo, hi, bits).map_err(|o| match o {
        format::GridOverflow::Extent(axis) => EncodeError::ExtentOverflow { axis, min: lo[axis], max: hi[axis] },
        format::GridOverflow::Grid { axis, extent } => EncodeError::GridOverflow { axis, min: lo[axis], extent },
    })
}

/// Statistics of one compression.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct EncodeStats {
    /// Vertices of the input mesh.
    pub input_vertices: usize,
    /// Triangles of the input mesh.
    pub input_triangles: usize,
    /// Vertices in the stream.
    pub vertices: usize,
    /// Triangles in the stream.
    pub triangles: usize,
    /// Degenerate triangles (a repeated vertex) dropped.
    pub degenerate_dropped: usize,
    /// Vertices without a face dropped.
    pub unreferenced_dropped: usize,
    /// Components (STARTs).
    pub components: usize,
    /// Commands, START and END included.
    pub commands: usize,
    /// Largest frontier length reached.
    pub max_frontier: usize,
    /// NULLs emitted on an edge that still had a triangle because the frontier was at its limit.
    pub forced_nulls: usize,
    /// Bits of the command stream.
    pub connectivity_bits: u64,
    /// Commands per opcode.
    pub histogram: BTreeMap<Opcode, u64>,
    /// REF distances (signed), for the format's rationale.
    pub ref_offsets: BTreeMap<i64, u64>,
    /// Twin kills set on REFs.
    pub twin_kills: u64,
    /// (offset, kill_right, kill_left) joint counts.
    pub ref_joint: BTreeMap<(i64, bool, bool), u64>,
}

impl EncodeStats {
    /// Connectivity bits per triangle (0 without triangles).
    pub fn bits_per_triangle(&self) -> f64 {
        if self.triangles == 0 {
            0.0
        } else {
            self.connectivity_bits as f64 / self.triangles as f64
        }
    }
}

/// A compressed stream plus what the compressor saw.
#[derive(Clone, Debug)]
pub struct Encoded {
    /// The stream.
    pub bytes: Vec<u8>,
    /// What the compressor counted.
    pub stats: EncodeStats,
    /// For each input vertex, its index in the stream's vertex array, or -1 when dropped.
    pub index_map: Vec<i64>,
}

/// The REF statistics ([`EncodeStats::ref_offsets`], [`EncodeStats::ref_joint`]) while the traversal
/// runs: a dense array for the offsets within [`RefCounts::NEAR`] of the head or tail, which are nearly
/// all of them (two map updates per REF showed in the encoder's profile), the maps for the rest.
struct RefCounts {
    near: Vec<u64>,
}

impl Default for RefCounts {
    fn default() -> Self {
        RefCounts { near: vec![0; (2 * Self::NEAR as usize + 1) * 4] }
    }
}

impl RefCounts {
    const NEAR: i64 = 64;

    #[inline]
    fn add(&mut self, d: i64, kill_right: bool, kill_left: bool, stats: &mut EncodeStats) {
        if d.abs() <= Self::NEAR {
            self.near[((d + Self::NEAR) as usize) * 4 + 2 * kill_right as usize + kill_left as usize] += 1;
        } else {
            *stats.ref_offsets.entry(d).or_default() += 1;
            *stats.ref_joint.entry((d, kill_right, kill_left)).or_default() += 1;
        }
    }

    /// Adds the dense counts to the maps (only offsets that occurred get an entry, as before).
    fn fold_into(self, stats: &mut EncodeStats) {
        for (i, &n) in self.near.iter().enumerate().filter(|&(_, &n)| n > 0) {
            let d = (i / 4) as i64 - Self::NEAR;
            *stats.ref_offsets.entry(d).or_default() += n;
            *stats.ref_joint.entry((d, i & 2 != 0, i & 1 != 0)).or_default() += n;
        }
    }
}

/// A flag per face or vertex, read for every half-edge the traversal looks at: plain words and shifts
/// (bitvec's indexing computes a general bit address on every read).
struct Flags(Vec<u64>);

impl Flags {
    fn new(n: usize) -> Self {
        Flags(vec![0; n.div_ceil(64)])
    }

    #[inline(always)]
    fn get(&self, i: usize) -> bool {
        self.0[i >> 6] >> (i & 63) & 1 != 0
    }

    #[inline(always)]
    fn set(&mut self, i: usize) {
        self.0[i >> 6] |= 1 << (i & 63);
    }
}

/// Outgoing half-edges of every vertex in CSR form, each with its face and the face's third vertex side
/// by side: the traversal's lookups are cache misses on large meshes, so a lookup reads one place (the
/// face's corners are not read again; they were 18% of the encoder's time on dragon_vrip).
struct HalfEdges {
    start: Vec<u32>,
    edges: Vec<HalfEdge>,
}

#[derive(Clone, Copy, Default)]
struct HalfEdge {
    to: u32,
    face: u32,
    /// The face's vertex after `to` (so the face is (from, to, third)).
    third: u32,
}

impl HalfEdges {
    fn new(vertices: usize, tris: &[[u32; 3]]) -> Self {
        let mut start = crate::hugepage::filled(vertices + 1, 0u32);
        for t in tris {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..vertices {
            start[i + 1] += start[i];
        }
        // Each list filled from its end (`start[a + 1]`, moved down a slot per half-edge), the faces
        // taken last to first: the same order as filling forward from a copy of `start`, without the
        // copy. `start[a + 1]` ends at a's first slot.
        let mut edges = crate::hugepage::filled(tris.len() * 3, HalfEdge::default());
        for (f, t) in tris.iter().enumerate().rev() {
            for i in (0..3).rev() {
                let a = t[i] as usize;
                start[a + 1] -= 1;
                let slot = start[a + 1] as usize;
                edges[slot] = HalfEdge { to: t[(i + 1) % 3], face: f as u32, third: t[(i + 2) % 3] };
            }
        }
        // The fill moved each vertex's end down to its start: shift back to starts with a final end.
        start.rotate_left(1);
        start[vertices] = (tris.len() * 3) as u32;
        HalfEdges { start, edges }
    }

    /// Hints the processor to load where `v`'s half-edges start.
    #[inline(always)]
    fn prefetch_start(&self, v: u32) {
        if let Some(s) = self.start.get(v as usize) {
            crate::prefetch::read(s);
        }
    }

    /// Hints the processor to load `v`'s half-edges (reads `start`, so after [`Self::prefetch_start`]).
    #[inline(always)]
    fn prefetch_edges(&self, v: u32) {
        if let Some(h) = self.start.get(v as usize).and_then(|&s| self.edges.get(s as usize)) {
            crate::prefetch::read(h);
        }
    }

    /// An unvisited face containing the directed edge a -> b, and its third vertex.
    #[inline]
    fn find(&self, a: u32, b: u32, visited: &Flags) -> Option<(u32, u32)> {
        let (s, e) = (self.start[a as usize] as usize, self.start[a as usize + 1] as usize);
        self.edges[s..e].iter().find(|h| h.to == b && !visited.get(h.face as usize)).map(|h| (h.face, h.third))
    }
}

/// Compresses `mesh` into a BFT stream.
pub fn compress(mesh: &Mesh, opts: &EncodeOptions) -> Result<Encoded, EncodeError> {
    compress_on_grid(mesh, opts, None)
}

/// As [`compress`], on a given quantization box (min, max) instead of the mesh's own bounding box, so a
/// recompression keeps every quantized coordinate. Positions must lie inside the box.
pub fn compress_on_grid(
    mesh: &Mesh,
    opts: &EncodeOptions,
    grid: Option<([f64; 3], [f64; 3])>,
) -> Result<Encoded, EncodeError> {
    if !(1..=16).contains(&opts.quant_bits) {
        return Err(EncodeError::QuantBits(opts.quant_bits));
    }
    if opts.max_frontier < 3 {
        return Err(EncodeError::MaxFrontier(opts.max_frontier));
    }
    if !(1..=format::LATEST_VERSION).contains(&opts.format_version) {
        return Err(EncodeError::FormatVersion(opts.format_version));
    }
    if opts.format_version >= 2 && !(1..=crate::positions::MAX_WINDOW_BITS).contains(&opts.window_bits) {
        return Err(EncodeError::WindowBits(opts.window_bits));
    }
    let nv = mesh.positions.len();
    let mut stats = EncodeStats { input_vertices: nv, input_triangles: mesh.triangles.len(), ..Default::default() };

    // Drop faces with a repeated vertex; check indices. Without any such face the input's own faces
    // are traversed (a copy is 12 bytes a face of fresh pages to fault in).
    let degenerate = |t: &[u32; 3]| t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    for (f, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            if v as usize >= nv {
                return Err(EncodeError::VertexOutOfRange { face: f, vertex: v, count: nv });
            }
        }
        stats.degenerate_dropped += degenerate(t) as usize;
    }
    let tris: std::borrow::Cow<[[u32; 3]]> = if stats.degenerate_dropped == 0 {
        std::borrow::Cow::Borrowed(&mesh.triangles)
    } else {
        std::borrow::Cow::Owned(mesh.triangles.iter().filter(|t| !degenerate(t)).copied().collect())
    };
    if tris.len() as u64 > u32::MAX as u64 / 2 || nv as u64 > MAX_VERTICES as u64 {
        return Err(EncodeError::TooLarge { what: "mesh size", count: tris.len().max(nv) as u64 });
    }
    let mut referenced = vec![false; nv];
    for t in tris.iter() {
        for &v in t {
            referenced[v as usize] = true;
        }
    }
    let unreferenced = referenced.iter().filter(|&&r| !r).count();
    if !opts.keep_unreferenced {
        stats.unreferenced_dropped = unreferenced;
    }
    let kept = |v: usize| opts.keep_unreferenced || referenced[v];

    let (mut lo, mut hi) = bounding_box(mesh, kept)?;
    if let Some((gmin, gmax)) = grid {
        lo = gmin;
        hi = gmax;
    }
    let grid_step = check_grid(lo, hi, opts.quant_bits)?;

    // The traversal meets every referenced vertex (each is a corner of a kept face), so the stream's
    // vertex count, and with it the width of OLD's vertex id, is known before it: the commands are
    // written as the traversal makes them.
    let vcount = (nv - if opts.keep_unreferenced { 0 } else { unreferenced }) as u32;
    let ctx = CodeContext { status_bits: opts.status_bits, vertex_id_bits: format::id_bits(vcount.max(1)) };
    let mut w = BitWriter::with_capacity(tris.len() / 2 + 16);
    let mut traversal = traverse(nv, &tris, opts.max_frontier, &mut stats, &mut w, &ctx);
    let traversed = traversal.order.len();
    if opts.keep_unreferenced {
        traversal.order.extend((0..nv as u32).filter(|&v| !referenced[v as usize]));
    }
    let isolated = (traversal.order.len() - traversed) as u32;
    debug_assert_eq!(traversal.order.len() as u32, vcount, "the traversal numbers every referenced vertex");
    let (cmd_bytes, cmd_bits) = w.finish();
    stats.connectivity_bits = cmd_bits;
    stats.vertices = vcount as usize;
    stats.triangles = tris.len();
    stats.commands = traversal.commands;

    let header = Header {
        version: 1,
        window_bits: 0,
        vertex_bits: 0,
        override_count: 0,
        flags: if opts.status_bits { FLAG_STATUS_BITS } else { 0 }
            | if mesh.colors.is_some() { FLAG_COLOURS } else { 0 },
        quant_bits: opts.quant_bits,
        bbox_min: lo,
        bbox_max: hi,
        vertex_count: vcount,
        triangle_count: tris.len() as u32,
        command_count: traversal.commands as u32,
        component_count: stats.components as u32,
        max_frontier: stats.max_frontier as u32,
        isolated_vertices: isolated,
        command_bits: cmd_bits,
    };
    let step = header.step();
    debug_assert_eq!(step.to_bits(), grid_step.to_bits(), "check_grid computes the header's step");
    let varray = vertex_array(mesh, &traversal.order, lo, step, opts.quant_bits);
    debug_assert_eq!(varray.len() as u64, header.vertex_array_bytes());

    let mut bytes = Vec::with_capacity(HEADER_LEN + varray.len() + cmd_bytes.len() + 4);
    bytes.extend_from_slice(&header.to_bytes());
    bytes.extend_from_slice(&varray);
    bytes.extend_from_slice(&cmd_bytes);
    let crc = format::stream_crc(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    if opts.format_version >= 2 {
        let values = stream_values(mesh, &traversal.order, lo, step, opts.quant_bits);
        bytes = to_version2(&bytes, &values, opts.window_bits);
    }

    let mut index_map = crate::hugepage::filled(nv, -1i64);
    for (i, &v) in traversal.order.iter().enumerate() {
        index_map[v as usize] = i as i64;
    }
    Ok(Encoded { bytes, stats, index_map })
}

/// Bounding box of the vertices `kept` accepts (all zero when there are none).
fn bounding_box(mesh: &Mesh, kept: impl Fn(usize) -> bool) -> Result<([f64; 3], [f64; 3]), EncodeError> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (v, p) in mesh.positions.iter().enumerate() {
        if !kept(v) {
            continue;
        }
        for i in 0..3 {
            if !p[i].is_finite() {
                return Err(EncodeError::NonFinite { vertex: v });
            }
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    if lo[0] > hi[0] {
        lo = [0.0; 3];
        hi = [0.0; 3];
    }
    Ok((lo, hi))
}

/// The vertex array: the records of the input vertices `order` in that order, quantized from `lo` in
/// steps of `step` with `quant_bits` bits, plus a packed colour when the mesh has colours.
fn vertex_array(mesh: &Mesh, order: &[u32], lo: [f64; 3], step: f64, quant_bits: u8) -> Vec<u8> {
    let record_bits = 3 * quant_bits as usize + if mesh.colors.is_some() { 16 } else { 0 };
    let mut vw = BitWriter::with_capacity((order.len() * record_bits).div_ceil(8) + 8);
    for (i, &v) in order.iter().enumerate() {
        prefetch_position(mesh, order, i);
        let p = mesh.positions[v as usize];
        // The three coordinates (at most 48 bits) in one write.
        let q = |i: usize| format::quantize(p[i], lo[i], step, quant_bits) as u64;
        let b = quant_bits as u32;
        vw.write((q(0) << (2 * b)) | (q(1) << b) | q(2), 3 * b);
        if let Some(c) = &mesh.colors {
            vw.write(format::pack_colour(c[v as usize]) as u64, 16);
        }
    }
    vw.finish().0
}

/// How many vertex records ahead [`vertex_array`] and [`stream_values`] prefetch a position.
const PREFETCH_AHEAD: usize = 16;

/// Stream order is a random walk over the input's positions: asks for the one `PREFETCH_AHEAD`
/// records after record `i`.
#[inline(always)]
fn prefetch_position(mesh: &Mesh, order: &[u32], i: usize) {
    if let Some(p) = order.get(i + PREFETCH_AHEAD).and_then(|&u| mesh.positions.get(u as usize)) {
        crate::prefetch::read(p);
    }
}

/// The quantized channels of the stream's vertices, in stream order.
fn stream_values(mesh: &Mesh, order: &[u32], lo: [f64; 3], step: f64, bits: u8) -> Vec<crate::positions::Values> {
    order
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            prefetch_position(mesh, order, i);
            let p = mesh.positions[v as usize];
            let q = |i: usize| format::quantize(p[i], lo[i], step, bits);
            let c = mesh.colors.as_ref().map_or([0; 3], |c| c[v as usize].map(|x| (x >> 3) as u32));
            [q(0), q(1), q(2), c[0], c[1], c[2]]
        })
        .collect()
}

/// Rewrites a version 1 stream as version 2: the vertex section predicted from the faces the golden
/// decoder meets in the version 1 stream (the commands are the same in both versions).
pub fn to_version2(v1: &[u8], values: &[crate::positions::Values], window_bits: u8) -> Vec<u8> {
    use crate::positions::{encode_section, Introductions};
    let mut d = crate::Decoder::new(v1).expect("the encoder's own stream");
    let h = *d.header();
    let mut intro = Introductions::with_capacity(values.len());
    d.run_with(|op, v, _| intro.face(op, v)).expect("the encoder's own stream");
    let (section, bits) = encode_section(values, intro.predictors(), crate::positions::channels(&h), window_bits);
    let h2 = Header { version: 2, window_bits, vertex_bits: bits, ..h };
    let cmds = &v1[h.command_offset()..h.command_offset() + h.command_bytes() as usize];
    let mut out = Vec::with_capacity(h2.header_len() + section.len() + cmds.len() + CRC_LEN);
    out.extend_from_slice(&h2.to_vec());
    out.extend_from_slice(&section);
    out.extend_from_slice(cmds);
    let crc = format::stream_crc(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

struct Traversal {
    /// Commands written.
    commands: usize,
    /// Input vertex of each stream vertex, in first-appearance order.
    order: Vec<u32>,
}

/// The corners of a component's seed: NEW for a vertex the traversal has not met (which it numbers
/// next), OLD with its stream id otherwise.
fn seed_corners(seed: [u32; 3], stream_id: &mut [u32], numbered: &mut Flags, order: &mut Vec<u32>) -> [Corner; 3] {
    let mut corners = [Corner::New; 3];
    for (c, &v) in corners.iter_mut().zip(&seed) {
        if !numbered.get(v as usize) {
            numbered.set(v as usize);
            stream_id[v as usize] = order.len() as u32;
            order.push(v);
        } else {
            *c = Corner::Old(stream_id[v as usize]);
        }
    }
    corners
}

/// Traverses the faces, writing each command to `out` as it is made (in `ctx`'s code).
fn traverse(
    nv: usize,
    tris: &[[u32; 3]],
    max_frontier: usize,
    stats: &mut EncodeStats,
    out: &mut BitWriter,
    ctx: &CodeContext,
) -> Traversal {
    let he = HalfEdges::new(nv, tris);
    // A bit per face (a byte each was 8x the cache footprint of these random reads).
    let mut visited = Flags::new(tris.len());
    let mut stream_id = crate::hugepage::filled(nv, u32::MAX);
    // Whether a vertex has its stream id: the question asked of every face's third vertex, from a bit
    // per vertex (55 KB on dragon_vrip, cache-resident) rather than its id (1.7 MB, a miss each).
    let mut numbered = Flags::new(nv);
    let mut order: Vec<u32> = Vec::new();
    let mut commands = 0usize;
    let mut fr = Frontier::with_tracking(nv);
    let mut next_seed = 0usize;
    // Per opcode (an array: a map lookup per command showed in the encoder's profile).
    let mut hist = [0u64; 9];
    let mut ref_counts = RefCounts::default();

    let mut emit = |commands: &mut usize, c: Command| {
        hist[c.opcode() as usize] += 1;
        *commands += 1;
        write_command(out, ctx, &c);
    };

    loop {
        // Seed the next component from the first unvisited face.
        while next_seed < tris.len() && visited.get(next_seed) {
            next_seed += 1;
        }
        if next_seed == tris.len() {
            break;
        }
        let seed = tris[next_seed];
        visited.set(next_seed);
        stats.components += 1;
        let corners = seed_corners(seed, &mut stream_id, &mut numbered, &mut order);
        emit(&mut commands, Command::Start { status: false, corners });
        fr.seed(seed);

        loop {
            fr.settle();
            if fr.live() == 0 {
                break;
            }
            let a = fr.vertex(0);
            let b = fr.vertex(1);
            // Most commands advance the head by one: F[2], F[3] and F[4] start the next edges, whose
            // half-edges are cache misses on a large mesh; ask for them now, and for where F[5]'s
            // start (read by the next command's requests). One command ahead was too late: the
            // traversal waited on the first half-edge's load 20% of its time.
            let len = fr.len();
            if len > 5 {
                he.prefetch_start(fr.vertex(5));
                he.prefetch_edges(fr.vertex(4));
                he.prefetch_edges(fr.vertex(3));
            } else if len > 3 {
                he.prefetch_start(fr.vertex(3));
            }
            if len > 2 {
                he.prefetch_edges(fr.vertex(2));
                // ... and the occurrence record its pop will update.
                fr.prefetch_occurrences(fr.vertex(2));
            }
            let Some((f, w)) = he.find(a, b, &visited) else {
                emit(&mut commands, Command::Null);
                fr.null();
                continue;
            };
            let grows = |fr: &Frontier| fr.len() >= max_frontier;
            // w's occurrence record and half-edges are read next for an old w (REF search, twin
            // kills): let those misses overlap the one of its stream id.
            fr.prefetch_occurrences(w);
            he.prefetch_start(w);
            if !numbered.get(w as usize) {
                if grows(&fr) {
                    stats.forced_nulls += 1;
                    emit(&mut commands, Command::Null);
                    fr.null();
                    continue;
                }
                visited.set(f as usize);
                numbered.set(w as usize);
                stream_id[w as usize] = order.len() as u32;
                order.push(w);
                emit(&mut commands, Command::New { status: false });
                fr.extend_new(w);
                continue;
            }
            if len == 3 && fr.vertex(2) == w && !fr.is_dead(1) && !fr.is_dead(2) {
                visited.set(f as usize);
                emit(&mut commands, Command::CloseBoth { status: false });
                fr.close_both();
                continue;
            }
            if len >= 3 && fr.vertex(2) == w && !fr.is_dead(1) {
                visited.set(f as usize);
                emit(&mut commands, Command::CloseRight { status: false });
                fr.close_right();
                continue;
            }
            if len >= 3 && fr.vertex(len - 1) == w && !fr.tail_dead() {
                visited.set(f as usize);
                emit(&mut commands, Command::CloseLeft { status: false });
                fr.close_left();
                continue;
            }
            if grows(&fr) {
                stats.forced_nulls += 1;
                emit(&mut commands, Command::Null);
                fr.null();
                continue;
            }
            visited.set(f as usize);
            if let Some(d) = nearest::nearest_offset(&fr, w) {
                let k = crate::frontier::offset_from_signed(d, len).expect("nearest offset is a valid REF");
                // Twin kills: the new edge a -> w against w -> F[k+1] == a, and the new w -> b against
                // F[k-1] == b -> w, when neither side still has an unvisited triangle.
                let next = fr.vertex((k + 1) % len);
                let kill_right = next == a
                    && !fr.is_dead(k)
                    && he.find(a, w, &visited).is_none()
                    && he.find(w, a, &visited).is_none();
                let kill_left = fr.vertex(k - 1) == b
                    && !fr.is_dead(k - 1)
                    && k - 1 != 0
                    && he.find(w, b, &visited).is_none()
                    && he.find(b, w, &visited).is_none();
                stats.twin_kills += kill_right as u64 + kill_left as u64;
                ref_counts.add(d, kill_right, kill_left, stats);
                emit(&mut commands, Command::Ref { status: false, offset: d, kill_right, kill_left });
                fr.reference(k, kill_right, kill_left);
            } else {
                emit(&mut commands, Command::Old { status: false, vertex: stream_id[w as usize] });
                fr.extend(w);
            }
        }
        stats.max_frontier = stats.max_frontier.max(fr.max_len());
    }
    emit(&mut commands, Command::End);
    ref_counts.fold_into(stats);
    stats.max_frontier = stats.max_frontier.max(fr.max_len());
    // Decoder-side vertex ids: the encoder's frontier held input ids; commands carry stream ids already.
    stats.histogram =
        Opcode::ALL.iter().filter(|op| hist[**op as usize] > 0).map(|op| (*op, hist[*op as usize])).collect();
    Traversal { commands, order }
}
