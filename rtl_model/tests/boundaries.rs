//! Boundaries the other tests leave open (docs/results-recorded.md, "Mutation testing of the cycle
//! model"):
//!
//! - every header field exactly at its limit and one past it, accepted and rejected exactly where
//!   docs/format.md section 1 (and `sw::Header::parse`) draws the line, and the derived fields and the
//!   watchdog budget of docs/rtl.md section 5 exactly;
//! - frontiers far deeper than the head window (300+ entries against windows of 4 to 16), so that REF
//!   targets come from the RAM, dead runs are skipped through refilled entries and the tail buffer
//!   writes back under back-pressure: the triangles against an independent list-based frontier written
//!   from docs/format.md, and every cycle count and counter against the golden record
//!   `tests/data/deep_frontier_perf.ron` (re-bless on purpose only:
//!   `CDE_BLESS=1 cargo test -p rtl_model --test boundaries`).

mod common;

use std::collections::VecDeque;

use common::Pattern;
use rtl_model::crc::crc32;
use rtl_model::header::{check_header, MAX_VERTICES};
use rtl_model::stream::{build, RefForm, Spec, C};
use rtl_model::types::HeaderCheck;
use rtl_model::{Config, ErrorCode, Inputs, Model};

// ---------------------------------------------------------------------------------------------------
// Header fields at their limits

/// The header fields, and a 96-byte header with the length they imply.
#[derive(Clone, Copy, Debug)]
struct H {
    flags: u16,
    quant_bits: u8,
    bbox: [f64; 6],
    vertex_count: u32,
    triangle_count: u32,
    command_count: u32,
    component_count: u32,
    max_frontier: u32,
    isolated: u32,
    command_bits: u64,
}

impl H {
    /// A consistent small header (a tetrahedron's counts).
    fn base() -> H {
        H {
            flags: 0,
            quant_bits: 16,
            bbox: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            vertex_count: 4,
            triangle_count: 4,
            command_count: 5,
            component_count: 1,
            max_frontier: 4,
            isolated: 0,
            command_bits: 20,
        }
    }
    fn bytes(&self) -> [u8; 96] {
        let mut b = [0u8; 96];
        b[0..4].copy_from_slice(b"CDEB");
        b[4..6].copy_from_slice(&1u16.to_le_bytes());
        b[6..8].copy_from_slice(&self.flags.to_le_bytes());
        b[8] = self.quant_bits;
        for (i, x) in self.bbox.iter().enumerate() {
            b[16 + 8 * i..24 + 8 * i].copy_from_slice(&x.to_le_bytes());
        }
        let f = [self.vertex_count, self.triangle_count, self.command_count, self.component_count, self.max_frontier, self.isolated];
        for (i, x) in f.iter().enumerate() {
            b[64 + 4 * i..68 + 4 * i].copy_from_slice(&x.to_le_bytes());
        }
        b[88..96].copy_from_slice(&self.command_bits.to_le_bytes());
        b
    }
    fn record_bits(&self) -> u64 {
        3 * self.quant_bits as u64 + if self.flags & 2 != 0 { 16 } else { 0 }
    }
    /// The stream length docs/format.md derives from the fields.
    fn len(&self) -> u64 {
        96 + (self.vertex_count as u64 * self.record_bits()).div_ceil(8) + self.command_bits.div_ceil(8) + 4
    }
    fn check_with(&self, depth: u32) -> Result<rtl_model::header::Hdr, (ErrorCode, u64)> {
        check_header(&self.bytes(), self.len(), depth, 16, 8)
    }
    fn check(&self) -> Result<rtl_model::header::Hdr, (ErrorCode, u64)> {
        self.check_with(1 << 24)
    }
}

fn rejects(h: H, why: HeaderCheck) {
    assert_eq!(h.check().map(|_| ()), Err((ErrorCode::HeaderInvalid, why as u64)), "{h:?}");
}

fn accepts(h: H) -> rtl_model::header::Hdr {
    match h.check() {
        Ok(x) => x,
        Err(e) => panic!("{h:?} rejected: {e:?}"),
    }
}

#[test]
fn vertex_count_at_its_limit() {
    // 2^31 - 2 is the largest vertex count (ids 0 ..= 2^31 - 3, and 2^31 - 1 stays free); the length
    // check runs after the count check, so the huge implied length is passed as the DMA length.
    let mut h = H::base();
    h.vertex_count = MAX_VERTICES;
    assert_eq!(MAX_VERTICES, (1 << 31) - 2);
    let x = accepts(h);
    assert_eq!((x.vertex_count, x.id_bits, x.traversed), (MAX_VERTICES, 31, MAX_VERTICES));
    assert_eq!(x.cmd_off, 96 + (MAX_VERTICES as u64 * 48).div_ceil(8));
    h.vertex_count = MAX_VERTICES + 1;
    rejects(h, HeaderCheck::VertexCount);
    h.vertex_count = u32::MAX;
    rejects(h, HeaderCheck::VertexCount);
}

#[test]
fn quant_bits_and_flags_at_their_limits() {
    for q in [1u8, 2, 15, 16] {
        let mut h = H::base();
        h.quant_bits = q;
        let x = accepts(h);
        assert_eq!((x.quant_bits, x.record_bits), (q, 3 * q as u32));
        h.flags = 2;
        assert_eq!(accepts(h).record_bits, 3 * q as u32 + 16);
    }
    for q in [0u8, 17, 255] {
        let mut h = H::base();
        h.quant_bits = q;
        rejects(h, HeaderCheck::QuantBits);
    }
    for f in [0u16, 1, 2, 3] {
        let mut h = H::base();
        h.flags = f;
        let x = accepts(h);
        assert_eq!((x.flags, x.status_bits(), x.colours()), (f, f & 1 != 0, f & 2 != 0));
    }
    for f in [4u16, 5, 8, 0x8000] {
        let mut h = H::base();
        h.flags = f;
        rejects(h, HeaderCheck::Flags);
    }
}

#[test]
fn bounding_box_min_equal_to_max_is_accepted() {
    for i in 0..3 {
        let mut h = H::base();
        h.bbox[i] = 0.5;
        h.bbox[3 + i] = 0.5;
        accepts(h);
        h.bbox[3 + i] = 0.5 - f64::EPSILON;
        rejects(h, HeaderCheck::BboxOrder);
        h.bbox[3 + i] = f64::MAX;
        accepts(h);
        h.bbox[i] = f64::MIN;
        accepts(h);
        h.bbox[3 + i] = f64::INFINITY;
        rejects(h, HeaderCheck::BboxNotFinite);
    }
}

#[test]
fn counts_at_their_limits() {
    // isolated == vertex_count (nothing traversed) is accepted, one more is not.
    let mut h = H::base();
    h.isolated = h.vertex_count;
    assert_eq!(accepts(h).traversed, 0);
    h.isolated = h.vertex_count + 1;
    rejects(h, HeaderCheck::Isolated);
    let mut h = H::base();
    h.vertex_count = 0;
    h.isolated = 0;
    assert_eq!((accepts(h).traversed, accepts(h).id_bits), (0, 1));
    h.isolated = 1;
    rejects(h, HeaderCheck::Isolated);

    // command_count == command_bits (one bit per command) is accepted, one more is not.
    let mut h = H::base();
    h.command_bits = h.command_count as u64;
    accepts(h);
    h.command_bits = h.command_count as u64 - 1;
    rejects(h, HeaderCheck::CommandCount);

    // triangle_count == command_count is accepted, one more is not.
    let mut h = H::base();
    h.triangle_count = h.command_count;
    accepts(h);
    h.triangle_count = h.command_count + 1;
    rejects(h, HeaderCheck::TriangleCount);

    // component_count == triangle_count is accepted, one more is not.
    let mut h = H::base();
    h.component_count = h.triangle_count;
    accepts(h);
    h.component_count = h.triangle_count + 1;
    rejects(h, HeaderCheck::ComponentCount);

    // max_frontier == command_count + 3 is accepted, + 4 is not; also at the u32 edge (the sum is
    // taken in 64 bits).
    let mut h = H::base();
    h.max_frontier = h.command_count + 3;
    assert_eq!(accepts(h).limit, h.command_count as u64 + 3);
    h.max_frontier = h.command_count + 4;
    rejects(h, HeaderCheck::MaxFrontier);
    let mut h = H::base();
    h.command_count = u32::MAX;
    h.triangle_count = 4;
    h.command_bits = u32::MAX as u64;
    h.max_frontier = u32::MAX;
    assert_eq!(h.check_with(1 << 24).map(|_| ()), Err((ErrorCode::FrontierOverflow, ((u32::MAX as u64) << 32) | 1 << 24)));

    // max_frontier == the RAM depth is accepted (limit = depth), one more overflows the RAM.
    let mut h = H::base();
    h.command_count = 100;
    h.command_bits = 200;
    h.max_frontier = 64;
    assert_eq!(h.check_with(64).map(|x| x.limit), Ok(64));
    assert_eq!(h.check_with(128).map(|x| x.limit), Ok(64));
    h.max_frontier = 65;
    assert_eq!(h.check_with(64).map(|_| ()), Err((ErrorCode::FrontierOverflow, (65 << 32) | 64)));
}

#[test]
fn stream_length_at_its_limits() {
    // The shortest stream: header and CRC, nothing else (all counts zero) is accepted by the header
    // check; 99 bytes are too short. One byte more or less than the implied length is a length error.
    let mut h = H::base();
    h.vertex_count = 0;
    h.triangle_count = 0;
    h.command_count = 0;
    h.component_count = 0;
    h.max_frontier = 0;
    h.command_bits = 0;
    assert_eq!(h.len(), 100);
    assert!(check_header(&h.bytes(), 100, 4096, 16, 8).is_ok());
    assert_eq!(check_header(&h.bytes(), 99, 4096, 16, 8).map(|_| ()), Err((ErrorCode::HeaderInvalid, HeaderCheck::TooShort as u64)));
    let h = H::base();
    for d in [-1i64, 1] {
        let len = (h.len() as i64 + d) as u64;
        assert_eq!(check_header(&h.bytes(), len, 4096, 16, 8).map(|_| ()), Err((ErrorCode::HeaderInvalid, HeaderCheck::Length as u64)));
    }
    // Partial bytes round up: 3 vertices of 3 x 1 bit = 9 bits = 2 bytes; 9 command bits = 2 bytes.
    let mut h = H::base();
    h.quant_bits = 1;
    h.vertex_count = 3;
    h.command_bits = 9;
    assert_eq!(h.len(), 96 + 2 + 2 + 4);
    assert_eq!(check_header(&h.bytes(), 104, 4096, 16, 8).map(|x| x.cmd_off), Ok(98));
    assert!(check_header(&h.bytes(), 103, 4096, 16, 8).is_err());
}

#[test]
fn watchdog_budget_is_the_documented_formula() {
    // docs/rtl.md section 5: 65536 + 2 (L + 4) (len / W + 16) + 32 command_bits + 2 vertex_count.
    for (l, w) in [(16u32, 8u32), (1, 1), (64, 16), (7, 2)] {
        for (vc, bits) in [(4u32, 20u64), (1000, 12345), (0, 0)] {
            let mut h = H::base();
            h.vertex_count = vc;
            h.isolated = 0;
            h.command_bits = bits.max(h.command_count as u64);
            if bits == 0 {
                h.vertex_count = 0;
                h.triangle_count = 0;
                h.command_count = 0;
                h.component_count = 0;
                h.max_frontier = 0;
            }
            let len = h.len();
            let x = check_header(&h.bytes(), len, 4096, l, w).unwrap();
            let want = 65536 + 2 * (l as u64 + 4) * (len / w as u64 + 16) + 32 * h.command_bits + 2 * h.vertex_count as u64;
            assert_eq!(x.budget, want, "L {l} W {w} {h:?}");
            assert_eq!(x.len, len);
        }
    }
    // Saturating, never wrapping.
    let mut h = H::base();
    h.command_bits = u64::MAX / 4;
    assert_eq!(check_header(&h.bytes(), h.len(), 4096, 16, 8).unwrap().budget, u64::MAX);
}

/// Runs a stream to the end with everything ready; the error code, if any.
fn outcome(cfg: &Config, s: &[u8]) -> Result<u64, (ErrorCode, u64)> {
    let mut m = Model::new(cfg, s).unwrap();
    for _ in 0..200_000 {
        let o = m.clock(Inputs { rst: false, tri_ready: true, vtx_ready: true, mem_ready: true });
        if o.done {
            return Ok(m.perf().triangles);
        }
        if o.error {
            let e = m.error().unwrap();
            return Err((e.code, e.detail));
        }
    }
    panic!("no end");
}

#[test]
fn whole_streams_at_the_limits() {
    let cfg = Config::default();
    // Every vertex isolated: END alone; the records are still delivered.
    let mut spec = Spec::plain(5);
    spec.isolated = 5;
    let s = build(&spec, &[C::End]);
    let mut m = Model::new(&cfg, &s).unwrap();
    let r = m.run(|_| (true, true), true);
    assert!(r.done, "{:?}", r.error);
    assert_eq!((r.perf.vertices, r.perf.triangles, r.perf.commands), (5, 0, 1));
    // One isolated vertex more than there are: rejected at the header.
    spec.isolated = 6;
    let s = build(&spec, &[C::End]);
    assert_eq!(outcome(&cfg, &s), Err((ErrorCode::HeaderInvalid, HeaderCheck::Isolated as u64)));

    // A frontier reaching exactly the header's max_frontier decodes; one entry less overflows at the
    // NEW that reaches it. The seed alone needs 3.
    let cmds = [C::start(), C::new(), C::new(), C::Null, C::Null, C::Null, C::Null, C::Null, C::End];
    for (mf, want) in [(5u32, Ok(3)), (6, Ok(3)), (4, Err((ErrorCode::FrontierOverflow, (5 << 32) | 4)))] {
        let mut spec = Spec::plain(5);
        spec.max_frontier = Some(mf);
        assert_eq!(outcome(&cfg, &build(&spec, &cmds)), want, "max_frontier {mf}");
    }
    let seed = [C::start(), C::Null, C::Null, C::Null, C::End];
    for (mf, want) in [(3u32, Ok(1)), (2, Err((ErrorCode::FrontierOverflow, (3 << 32) | 2)))] {
        let mut spec = Spec::plain(3);
        spec.max_frontier = Some(mf);
        assert_eq!(outcome(&cfg, &build(&spec, &seed)), want, "max_frontier {mf}");
    }
    // max_frontier equal to the RAM depth (small_frontier: 512) decodes; 513 overflows at the header.
    let mut small = Config::default();
    small.frontier.depth = 512;
    small.frontier.head_window = 8;
    small.frontier.tail_buffer = 8;
    small.frontier.tail_keep = 2;
    small.frontier.max_skip = 2;
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), 509));
    cmds.extend(std::iter::repeat_n(C::Null, 512));
    cmds.push(C::End);
    let spec = Spec::plain(512);
    assert_eq!(outcome(&small, &build(&spec, &cmds)), Ok(510));
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), 510));
    cmds.extend(std::iter::repeat_n(C::Null, 513));
    cmds.push(C::End);
    assert_eq!(outcome(&small, &build(&Spec::plain(513), &cmds)), Err((ErrorCode::FrontierOverflow, (513 << 32) | 512)));
    // A REF at the exact edge of the canonical range (d = n/2, and -(n - n/2 - 1)), far in the RAM.
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), 97)); // n = 100
    cmds.push(C::rf(50));
    cmds.push(C::rf(-49)); // n = 101: k = 52 > 50
    cmds.extend(std::iter::repeat_n(C::Null, 102));
    cmds.push(C::End);
    assert_eq!(outcome(&cfg, &build(&Spec::plain(100), &cmds)), Ok(100));
    for (i, d) in [(98, 51i64), (99, -51)] {
        let mut c = cmds.clone();
        c[i] = C::Ref { d, kr: false, kl: false, st: false, form: RefForm::General };
        let e = outcome(&cfg, &build(&Spec::plain(100), &c));
        assert_eq!(e, Err((ErrorCode::RefOutOfRange, d as u64)), "d {d}");
    }
}

// ---------------------------------------------------------------------------------------------------
// Deep frontiers

/// docs/format.md's frontier as a plain list: (vertex id, dead edge), F[0] first.
struct Frontier {
    f: VecDeque<(u32, bool)>,
    nv: u32,
    tris: Vec<[u32; 3]>,
}

impl Frontier {
    fn new() -> Frontier {
        Frontier { f: VecDeque::new(), nv: 0, tris: vec![] }
    }
    fn live(&self) -> usize {
        self.f.iter().filter(|e| !e.1).count()
    }
    fn len(&self) -> usize {
        self.f.len()
    }
    /// Applies one command (no checks: the streams below are built to be valid), then the implicit
    /// steps.
    fn exec(&mut self, c: &C) {
        let f = &mut self.f;
        match *c {
            C::Start { .. } => {
                let (a, b, w) = (self.nv, self.nv + 1, self.nv + 2);
                self.nv += 3;
                self.tris.push([a, b, w]);
                f.clear();
                f.extend([(a, false), (w, false), (b, false)]);
                return;
            }
            C::New { .. } => {
                let (a, b) = (f[0].0, f[1].0);
                let w = self.nv;
                self.nv += 1;
                self.tris.push([a, b, w]);
                f.pop_front();
                f.push_back((a, false));
                f.push_back((w, false));
            }
            C::CloseRight { .. } => {
                let (a, b, x) = (f[0].0, f[1].0, f[2].0);
                self.tris.push([a, b, x]);
                f.pop_front();
                f.pop_front();
                f.push_back((a, false));
            }
            C::CloseLeft { .. } => {
                let (a, b) = (f[0].0, f[1].0);
                let t = f.len() - 1;
                self.tris.push([a, b, f[t].0]);
                f[t].1 = false;
                f.pop_front();
            }
            C::Null => {
                let a = f.pop_front().unwrap().0;
                f.push_back((a, true));
            }
            C::Ref { d, kr, kl, .. } => {
                let n = f.len() as i64;
                let k = if d > 0 { d } else { n + d } as usize;
                let (a, b, x) = (f[0].0, f[1].0, f[k].0);
                self.tris.push([a, b, x]);
                if kr {
                    f[k].1 = true;
                }
                if kl {
                    f[k - 1].1 = true;
                }
                f.pop_front();
                f.push_back((a, kr));
                f.push_back((x, kl));
            }
            C::End => return,
            _ => unimplemented!(),
        }
        // Implicit steps: dead heads leave while a live edge exists; the first rotates to the tail
        // unless the tail is dead (then it is compacted away).
        while self.live() > 0 && self.f[0].1 {
            let e = self.f.pop_front().unwrap();
            if !self.f.back().unwrap().1 {
                self.f.push_back(e);
            }
        }
    }
}

/// A deep-frontier stream: the commands, closed with as many NULLs as there are live edges, END, and
/// the triangles the list frontier produces.
struct Case {
    name: &'static str,
    cmds: Vec<C>,
    tris: Vec<[u32; 3]>,
    vertices: u32,
    max_len: usize,
}

fn case(name: &'static str, body: &[C]) -> Case {
    let mut f = Frontier::new();
    let mut cmds = body.to_vec();
    let mut max_len = 0;
    for c in &cmds {
        f.exec(c);
        max_len = max_len.max(f.len());
    }
    while f.live() > 0 {
        cmds.push(C::Null);
        f.exec(&C::Null);
    }
    cmds.push(C::End);
    Case { name, cmds, tris: f.tris, vertices: f.nv, max_len }
}

fn r(d: i64, kr: bool, kl: bool) -> C {
    C::Ref { d, kr, kl, st: false, form: RefForm::Auto }
}

fn cases() -> Vec<Case> {
    let mut v = vec![];
    // REFs far into a 300-entry frontier, back to back and interleaved with NEWs, on both sides of the
    // window edge (16 and 8), with and without kills (killed pairs straddling window and RAM).
    let mut b = vec![C::start()];
    b.extend(std::iter::repeat_n(C::new(), 297));
    for (i, &(d, kr, kl)) in [
        (16i64, false, false),
        (17, true, false),
        (8, false, true),
        (9, true, true),
        (120, false, false),
        (121, true, true),
        (-100, false, false),
        (-140, true, false),
        (150, false, true),
        (4, false, false),
        (5, true, true),
        (-2, false, false),
        (60, true, true),
        (61, true, true),
        (62, false, false),
        (-30, true, true),
        (33, false, false),
        (34, true, false),
    ]
    .iter()
    .enumerate()
    {
        b.push(r(d, kr, kl));
        if i % 3 == 2 {
            b.push(C::new());
        }
    }
    v.push(case("deep_refs", &b));

    // Dead runs deep in the frontier: kills far out, then NULL runs, so that long runs of dead entries
    // come to the head through the RAM and the refill (rotations and compactions of RAM entries).
    let mut b = vec![C::start()];
    b.extend(std::iter::repeat_n(C::new(), 317));
    for d in [40i64, 42, 44, 46, 48, 50, 52, 54, 100, 101, 102, 103, 130, 140, 150] {
        b.push(r(d, true, true));
    }
    b.extend(std::iter::repeat_n(C::Null, 25));
    b.extend(std::iter::repeat_n(C::new(), 10));
    b.extend(std::iter::repeat_n(C::Null, 60));
    b.extend(std::iter::repeat_n(C::new(), 40));
    v.push(case("deep_dead_runs", &b));

    // Shrinking a deep frontier: CLOSE_RIGHT and CLOSE_LEFT pop the window faster than one entry a
    // cycle, so the refill from the RAM must keep up; REFs in between read from the draining RAM.
    let mut b = vec![C::start()];
    b.extend(std::iter::repeat_n(C::new(), 260));
    for i in 0..120 {
        b.push(match i % 6 {
            0 | 1 | 3 => C::cr(),
            2 => C::cl(),
            4 => r(20 + (i as i64 % 40), false, i % 12 == 4),
            _ => C::new(),
        });
    }
    v.push(case("deep_shrink", &b));
    v
}

fn configs() -> Vec<(&'static str, Config)> {
    let d = Config::default();
    let mut small = d.clone();
    small.frontier.depth = 512;
    small.frontier.head_window = 8;
    small.frontier.tail_buffer = 8;
    small.frontier.tail_keep = 2;
    small.frontier.max_skip = 2;
    let mut tiny = d.clone();
    tiny.frontier.depth = 512;
    tiny.frontier.head_window = 4;
    tiny.frontier.tail_buffer = 6;
    tiny.frontier.tail_keep = 1;
    tiny.frontier.max_skip = 1;
    tiny.cmd_queue = 2;
    tiny.cmd_fifo_words = 2;
    tiny.vtx_fifo_words = 2;
    tiny.out_fifo = 2;
    tiny.vtx_out_fifo = 2;
    tiny.mem.max_outstanding = 2;
    tiny.mem.read_latency = 3;
    let mut wide = d.clone();
    wide.frontier.head_window = 16;
    wide.frontier.tail_buffer = 6;
    wide.frontier.tail_keep = 3;
    wide.frontier.max_skip = 16;
    wide.mem.word_bytes = 2;
    wide.vertex_before_triangle = false;
    vec![("default", d), ("small_frontier", small), ("tiny", tiny), ("wide_window", wide)]
}


#[test]
fn deep_frontiers_decode_and_match_the_golden_timing() {
    let mut text = String::from(
        "// Generated by rtl_model/tests/boundaries.rs (deep_frontiers_decode_and_match_the_golden_timing);\n// re-bless on purpose with CDE_BLESS=1. (case, config, (tri, vtx, mem ready per 256), CRC-32 of the\n// (command, cycle) retire sequence, CRC-32 of the (triangle, cycle) output sequence, perf).\n[\n",
    );
    for c in cases() {
        assert!(c.max_len > 250, "{}: the frontier must be far deeper than any window", c.name);
        let s = build(&Spec::plain(c.vertices), &c.cmds);
        for (cname, cfg) in configs() {
            for (tri, vtx, mem) in [(256u64, 256u64, 256u64), (100, 180, 170), (220, 40, 256)] {
                let mut m = Model::new(&cfg, &s).unwrap();
                let mut p = Pattern(0xdee9 ^ tri ^ (vtx << 9) ^ (mem << 18));
                let (mut ret, mut out) = (Vec::new(), Vec::new());
                let mut tris = Vec::new();
                loop {
                    let cyc = m.cycle().0;
                    let o = m.clock(Inputs { rst: false, tri_ready: p.bit(tri), vtx_ready: p.bit(vtx), mem_ready: p.bit(mem) });
                    if let Some((i, op)) = o.retired {
                        ret.extend_from_slice(&i.to_le_bytes());
                        ret.push(op as u8);
                        ret.extend_from_slice(&cyc.to_le_bytes());
                    }
                    if let Some(t) = o.tri {
                        tris.push(t.v);
                        for x in t.v {
                            out.extend_from_slice(&x.to_le_bytes());
                        }
                        out.extend_from_slice(&cyc.to_le_bytes());
                    }
                    if o.done || o.error {
                        break;
                    }
                    assert!(cyc < 1_000_000, "{} {cname}: no end", c.name);
                }
                assert!(m.done(), "{} {cname}: {:?}", c.name, m.error());
                assert_eq!(tris, c.tris, "{} {cname} {tri}/{vtx}/{mem}: triangles", c.name);
                let perf = m.perf();
                assert_eq!(perf.max_frontier, c.max_len as u64, "{} {cname}", c.name);
                assert_eq!(perf.vertices, c.vertices as u64, "{} {cname}", c.name);
                text.push_str(&format!(
                    "    (\"{}\", \"{cname}\", ({tri}, {vtx}, {mem}), 0x{:08x}, 0x{:08x}, {}),\n",
                    c.name,
                    crc32(&ret),
                    crc32(&out),
                    ron::to_string(perf).unwrap()
                ));
            }
        }
    }
    text.push_str("]\n");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/deep_frontier_perf.ron");
    if std::env::var("CDE_BLESS").is_ok() {
        std::fs::write(&path, &text).unwrap();
    }
    let want = std::fs::read_to_string(&path).unwrap_or_default();
    if want != text {
        let diff: Vec<String> = want.lines().zip(text.lines()).filter(|(a, b)| a != b).take(3).map(|(a, b)| format!("expected {a}\n     got {b}")).collect();
        panic!("timing differs from {} (re-bless on purpose with CDE_BLESS=1):\n{}", path.display(), diff.join("\n"));
    }
}

// ---------------------------------------------------------------------------------------------------
// The watchdog, on purpose

/// The environment stops one input for good at cycle `from`: the model hangs, and the idle watchdog
/// (1024 cycles) fires. The error register (cycle, command, bit, cycles charged) and every counter
/// depend on the exact cycle of the last progress, i.e. on each of the idle detector's progress terms
/// and on which cycles are charged; against the golden record `tests/data/watchdog_perf.ron`.
#[test]
fn watchdog_fires_at_the_golden_cycle_when_an_input_stops() {
    let mut text = String::from(
        "// Generated by rtl_model/tests/boundaries.rs (watchdog_fires_at_the_golden_cycle_when_an_input_stops);\n// re-bless on purpose with CDE_BLESS=1. (input stopped, from cycle, error register, perf).\n[\n",
    );
    let mut cfg = Config::default();
    cfg.watchdog_idle_cycles = 1024;
    cfg.out_fifo = 2;
    cfg.vtx_out_fifo = 2;
    let mut cmds = vec![C::start()];
    cmds.extend(std::iter::repeat_n(C::new(), 60));
    cmds.push(C::rf(30));
    cmds.extend(std::iter::repeat_n(C::Null, 64));
    cmds.push(C::End);
    let s = build(&Spec::plain(63), &cmds);
    for which in ["tri", "vtx", "mem", "tri+vtx"] {
        for from in [0u64, 12, 27, 29, 40, 47, 48, 49, 50, 52, 56, 64, 80, 100] {
            let mut m = Model::new(&cfg, &s).unwrap();
            loop {
                let c = m.cycle().0;
                let on = c < from;
                let inp = match which {
                    "tri" => Inputs { rst: false, tri_ready: on, vtx_ready: true, mem_ready: true },
                    "vtx" => Inputs { rst: false, tri_ready: true, vtx_ready: on, mem_ready: true },
                    "mem" => Inputs { rst: false, tri_ready: true, vtx_ready: true, mem_ready: on },
                    _ => Inputs { rst: false, tri_ready: on, vtx_ready: on, mem_ready: true },
                };
                let o = m.clock(inp);
                if o.done || o.error {
                    break;
                }
                assert!(c < 100_000, "{which} from {from}: no end");
            }
            let Some(e) = m.error() else {
                // The memory stopped after the whole stream was fetched.
                assert!(which == "mem" && from >= 64 && m.done(), "{which} from {from}: finished");
                text.push_str(&format!("    (\"{which}\", {from}, \"done\", {}),\n", ron::to_string(m.perf()).unwrap()));
                continue;
            };
            assert_eq!(e.code, ErrorCode::Watchdog, "{which} from {from}");
            let shown = e.to_string();
            assert!(shown.contains("watchdog") && shown.contains(&format!("cycle {}", e.cycle.0)), "{shown}");
            text.push_str(&format!(
                "    (\"{which}\", {from}, ({}, {}, {}, {}), {}),\n",
                e.cycle.0,
                e.command,
                e.bit,
                e.detail,
                ron::to_string(m.perf()).unwrap()
            ));
        }
    }
    text.push_str("]\n");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/watchdog_perf.ron");
    if std::env::var("CDE_BLESS").is_ok() {
        std::fs::write(&path, &text).unwrap();
    }
    let want = std::fs::read_to_string(&path).unwrap_or_default();
    if want != text {
        let diff: Vec<String> = want.lines().zip(text.lines()).filter(|(a, b)| a != b).take(3).map(|(a, b)| format!("expected {a}\n     got {b}")).collect();
        panic!("watchdog timing differs from {} (re-bless on purpose with CDE_BLESS=1):\n{}", path.display(), diff.join("\n"));
    }
}

#[test]
fn small_pure_functions() {
    use rtl_model::{Cycle, ErrorInfo, Op, Perf};
    assert_eq!(Perf::default().commands_per_cycle(), 0.0);
    let p = Perf { cycles: 8, commands: 2, ..Default::default() };
    assert_eq!(p.commands_per_cycle(), 0.25);
    assert_eq!(Cycle(1234).to_string(), "1234");
    let e = ErrorInfo { code: ErrorCode::RefOutOfRange, cycle: Cycle(77), command: 5, bit: 123, detail: 0x2a };
    let shown = e.to_string();
    assert!(shown.starts_with("error ref_out_of_range (code 5) at cycle 77, command 5, bit 123, detail 0x2a"), "{shown}");
    let names = [Op::New, Op::CloseRight, Op::CloseLeft, Op::Ref, Op::Null, Op::Old, Op::CloseBoth, Op::Start, Op::End, Op::Fault].map(Op::name);
    assert_eq!(names, ["NEW", "CLOSE_RIGHT", "CLOSE_LEFT", "REF", "NULL", "OLD", "CLOSE_BOTH", "START", "END", "FAULT"]);
    for (t, v, mm) in [(true, false, false), (false, true, false), (false, false, true), (true, true, true)] {
        let i = Inputs::from((t, v, mm));
        assert_eq!((i.rst, i.tri_ready, i.vtx_ready, i.mem_ready), (false, t, v, mm));
    }
}

#[test]
fn closes_and_old_at_their_limits() {
    let cfg = Config::default();
    // CLOSE_RIGHT and CLOSE_LEFT on exactly three entries are fine; on two they underflow.
    for c in [C::cr(), C::cl()] {
        let s = build(&Spec::plain(3), &[C::start(), c, C::Null, C::Null, C::End]);
        assert_eq!(outcome(&cfg, &s), Ok(2), "{c:?}");
        let s = build(&Spec::plain(3), &[C::start(), C::cr(), c, C::End]);
        assert_eq!(outcome(&cfg, &s), Err((ErrorCode::FrontierUnderflow, 2)), "{c:?}");
    }
    // OLD on a frontier well below its limit, and at it.
    let mut cmds = vec![C::start(), C::new(), C::cl(), C::cb()];
    cmds.push(C::Start { corners: [Some(0), Some(1), None], st: false });
    cmds.push(C::Old { id: 2, st: false });
    cmds.extend(std::iter::repeat_n(C::Null, 4));
    cmds.push(C::End);
    for (mf, want) in [(Some(10), Ok(6)), (None, Ok(6)), (Some(3), Err((ErrorCode::FrontierOverflow, (4 << 32) | 3)))] {
        let mut spec = Spec::plain(5);
        spec.max_frontier = mf;
        assert_eq!(outcome(&cfg, &build(&spec, &cmds)), want, "max_frontier {mf:?}");
    }
}

#[test]
fn ref_growing_to_the_limit() {
    // START then REF -1: four entries; max_frontier 4 decodes, 3 overflows at the REF.
    let cfg = Config::default();
    let cmds = [C::start(), C::rf(-1), C::Null, C::Null, C::Null, C::Null, C::End];
    for (mf, want) in [(4u32, Ok(2)), (3, Err((ErrorCode::FrontierOverflow, (4 << 32) | 3)))] {
        let mut spec = Spec::plain(3);
        spec.max_frontier = Some(mf);
        assert_eq!(outcome(&cfg, &build(&spec, &cmds)), want, "max_frontier {mf}");
    }
}

#[test]
fn ref_magnitude_at_the_gamma_limit() {
    // General-form REF magnitudes: 2^31 is a code (out of range here), 2^31 + 1 is malformed.
    let cfg = Config::default();
    for (d, want) in [(-(1i64 << 31), ErrorCode::RefOutOfRange), (-(1i64 << 31) - 1, ErrorCode::MalformedCode), (1 << 31 | 2, ErrorCode::MalformedCode)] {
        let cmds = [C::start(), C::Ref { d, kr: false, kl: false, st: false, form: RefForm::General }, C::Null, C::Null, C::Null, C::Null, C::End];
        let e = outcome(&cfg, &build(&Spec::plain(3), &cmds)).unwrap_err();
        assert_eq!(e.0, want, "d {d}");
        if want == ErrorCode::MalformedCode {
            assert_eq!(e.1, (1u64 << 31) + 1, "d {d}");
        }
    }
}
