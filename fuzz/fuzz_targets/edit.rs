//! Fuzz target for the compression-domain editor: (stream, script) pairs.
//!
//! The first byte picks the mode (`data[0] & 3`):
//!
//! * 0, raw: bytes 1..=3 are editor options (see [`options`]), bytes 4..6 a little-endian u16 `n`; the
//!   next `n` bytes (or all that are left) are a stream, the rest is script text (lossy UTF-8).
//!   `parse_script` and `Session::open` must return, never panic; `Session::open` must succeed exactly
//!   when the golden decoder accepts the stream. When both the stream opens and the script parses, its
//!   first 64 ops go through the full oracle check below.
//! * 1..=3, structured: a valid stream of a small generated mesh, and ops decoded from the bytes.
//!   - byte 0, bits 2..: bit 2 status bits, bit 3 colours, bit 4 keep unreferenced vertices,
//!     bits 5..=7 quantization bits (16, 12, 10, 8, 6, 4, 3, 2);
//!   - byte 1: generator (`% 5`, [`sw::generate::GENERATORS`]) and size (`1 + (b / 5) % 10`; at most
//!     about 400 triangles);
//!   - bytes 2, 3: the generator's seed (its top bit also picks format version 2, whose moves are
//!     override records);
//!   - bytes 4..=6: editor options;
//!   - then up to 64 ops, each a selector byte and its operands (see [`decode_op`]): vertex ids are
//!     u16 taken mod (vertex count + 2), so some are out of range; faces can be picked from the
//!     oracle's live or deleted faces so that deletes and re-adds are often valid; positions come from
//!     one byte per axis over a box 10% larger than the quantization box, with NaN, infinities and the
//!     exact box ends as special values.
//!
//! The oracle check ([`check`]): every op is applied to a `Session` and to `GenericEditor`; they must
//! agree on Ok/Err (same error variant); a failed op leaves the stream bytes unchanged; after every op
//! the edited stream decodes with `decode_all` and its live triangles equal the oracle's (as oriented
//! multisets); at the end the positions agree within half a quantization step and `finalize` gives the
//! oracle's mesh through its id map. `apply_script` and `apply_batch` of the same ops on fresh sessions
//! are Ok iff every op was Ok, fail at the first failing op and leave the bytes unchanged, and
//! otherwise end with the same triangles. Finally everything is undone in step with the oracle, back to
//! the original triangles and positions. Any disagreement panics.

#![no_main]

use libfuzzer_sys::fuzz_target;
use std::mem::discriminant;
use sw::edit::generic::GenericEditor;
use sw::edit::script::{parse_script, ScriptError};
use sw::edit::{EditOp, EditOptions, Locate, Session};
use sw::verify::triangle_multiset;
use sw::{compress, decode_all, generate, EncodeOptions};

const MAX_OPS: usize = 64;

/// `EDIT_TRACE=1` prints each input's mesh, options and ops (for turning crashes into tests).
fn trace() -> bool {
    static T: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *T.get_or_init(|| std::env::var_os("EDIT_TRACE").is_some())
}

/// A byte cursor that reads zeros past the end.
struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0 }
    }
    fn done(&self) -> bool {
        self.pos >= self.data.len()
    }
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
}

/// Editor options from three bytes: fine resume points every 1..=50 commands, 1..=4 of them per
/// location-map entry (map interval 1..=200), locate method, recompression threshold (None, 0.5, or
/// 0.00..=0.31); always cross-checking the two locate methods.
fn options(o: [u8; 3]) -> EditOptions {
    let per = 1 + (o[1] >> 6) as usize;
    let jump_interval = 1 + (u16::from_le_bytes([o[0], o[1] & 63]) % 50) as usize;
    let map_interval = per * jump_interval;
    let locate = if o[2] & 1 != 0 { Locate::Paper } else { Locate::Jump };
    let recompress_threshold = match (o[2] >> 1) & 3 {
        0 => None,
        1 => Some(0.5),
        _ => Some((o[2] >> 3) as f64 / 100.0),
    };
    EditOptions { map_interval, jump_interval, locate, recompress_threshold, cross_check: true }
}

/// The quantization box of a stream: `bbox_min ..= bbox_min + (2^bits - 1) * step` per axis.
fn quant_box(h: &sw::Header) -> ([f64; 3], [f64; 3]) {
    let span = h.step() * ((1u64 << h.quant_bits) - 1) as f64;
    (h.bbox_min, [0, 1, 2].map(|i| h.bbox_min[i] + span))
}

fn pos_from(b: u8, lo: f64, hi: f64) -> f64 {
    match b {
        255 => f64::NAN,
        254 => f64::INFINITY,
        253 => f64::NEG_INFINITY,
        252 => lo,
        251 => hi,
        250 => hi + (hi.abs() + 1.0) * 1e-12, // just outside
        _ => lo + (hi - lo) * (b as f64 / 249.0 * 1.2 - 0.1),
    }
}

/// One op from the bytes, with faces picked from the oracle's state.
fn decode_op(r: &mut Bytes, g: &GenericEditor, lo: [f64; 3], hi: [f64; 3]) -> EditOp {
    let nv = g.positions.len() as u32;
    let b = r.u8();
    let id = |r: &mut Bytes| (r.u16() as u32) % (nv + 2);
    let live = || g.live_triangles();
    let dead = || -> Vec<[u32; 3]> { g.faces.iter().zip(&g.alive).filter(|(_, &a)| !a).map(|(t, _)| *t).collect() };
    let pick = |r: &mut Bytes, fs: &[[u32; 3]]| -> Option<[u32; 3]> {
        let k = r.u16() as usize;
        (!fs.is_empty()).then(|| fs[k % fs.len()])
    };
    let rot = |t: [u32; 3], k: u8| {
        let r = (k % 3) as usize;
        [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
    };
    let hi_bits = b >> 3;
    match b & 7 {
        0 => EditOp::DeleteVertex { v: id(r) },
        1 => match pick(r, &live()) {
            Some(t) => EditOp::DeleteVertex { v: t[(hi_bits % 3) as usize] },
            None => EditOp::DeleteVertex { v: id(r) },
        },
        2 => EditOp::DeleteFace { v0: id(r), v1: id(r), v2: id(r) },
        3 => match pick(r, &live()) {
            Some(t) => {
                let t = rot(t, hi_bits);
                // Sometimes the reverse orientation (usually not live).
                let t = if hi_bits & 0x10 != 0 { [t[0], t[2], t[1]] } else { t };
                EditOp::DeleteFace { v0: t[0], v1: t[1], v2: t[2] }
            }
            None => EditOp::DeleteFace { v0: id(r), v1: id(r), v2: id(r) },
        },
        4 => match pick(r, &live()) {
            Some(t) if hi_bits & 0x10 == 0 => {
                let t = rot(t, hi_bits);
                if hi_bits & 8 != 0 {
                    EditOp::DeleteEdge { v0: t[1], v1: t[0] }
                } else {
                    EditOp::DeleteEdge { v0: t[0], v1: t[1] }
                }
            }
            _ => EditOp::DeleteEdge { v0: id(r), v1: id(r) },
        },
        5 => {
            let t = match hi_bits & 3 {
                // Re-add a deleted face (often valid).
                0 | 1 => pick(r, &dead()).map(|t| rot(t, hi_bits >> 2)),
                // A live face reversed, or as it is (a duplicate).
                2 => pick(r, &live()).map(|t| if hi_bits & 4 != 0 { t } else { [t[0], t[2], t[1]] }),
                _ => None,
            };
            let t = t.unwrap_or_else(|| [id(r), id(r), id(r)]);
            EditOp::AddFace { v0: t[0], v1: t[1], v2: t[2] }
        }
        6 => {
            let v = id(r);
            let p = [0, 1, 2].map(|i| pos_from(r.u8(), lo[i], hi[i]));
            EditOp::MoveVertex { v, to: (p[0], p[1], p[2]) }
        }
        _ => {
            if hi_bits & 1 == 0 {
                EditOp::DeleteEdge { v0: id(r), v1: id(r) }
            } else {
                EditOp::AddFace { v0: id(r), v1: id(r), v2: id(r) }
            }
        }
    }
}

fn close(p: f64, q: f64, step: f64) -> bool {
    (p - q).abs() <= step * 0.5 + 1e-9 * (step + p.abs().max(q.abs()))
}

fn live_set(s: &Session) -> std::collections::HashMap<[u32; 3], u32> {
    let m = s.live_mesh().unwrap_or_else(|e| panic!("live_mesh failed: {e}"));
    triangle_multiset(m.triangles)
}

/// The same multiset as a sorted list of canonical triangles (no hashing: the per-op checks are the
/// bulk of an execution).
fn sorted(tris: impl IntoIterator<Item = [u32; 3]>) -> Vec<[u32; 3]> {
    let mut v: Vec<[u32; 3]> = tris.into_iter().map(sw::verify::canonical).collect();
    v.sort_unstable();
    v
}

/// After an op or an undo: the edited stream decodes (live_mesh runs `decode_all` on it) and its live
/// triangles are the oracle's.
fn step_check(what: std::fmt::Arguments, s: &Session, g: &GenericEditor) {
    let m = s.live_mesh().unwrap_or_else(|e| panic!("{what}: edited stream does not decode: {e}"));
    assert!(sorted(m.triangles) == sorted(g.live_triangles()), "{what}: live triangles differ from the oracle");
}

fn assert_positions(what: &str, s: &Session, want: &[[f64; 3]], step: f64) {
    let m = s.live_mesh().unwrap_or_else(|e| panic!("{what}: live_mesh failed: {e}"));
    assert_eq!(m.positions.len(), want.len(), "{what}: vertex count");
    for (v, (p, q)) in m.positions.iter().zip(want).enumerate() {
        for i in 0..3 {
            assert!(close(p[i], q[i], step), "{what}: vertex {v} axis {i}: cde {} oracle {}", p[i], q[i]);
        }
    }
}

/// Where the ops come from: a fixed list (raw mode) or bytes decoded against the oracle's state.
enum Ops<'a> {
    Fixed(Vec<EditOp>),
    Bytes(Bytes<'a>),
}

/// The oracle check of one (valid) stream and its ops; panics on any disagreement.
fn check(stream: &[u8], opts: EditOptions, mut source: Ops) {
    let dec = decode_all(stream).expect("check() is given valid streams");
    let mut s = Session::open(stream, opts.clone()).expect("a valid stream opens");
    let h = *s.header();
    let step = h.step();
    let (lo, hi) = quant_box(&h);
    let mut g = GenericEditor::new(&dec.mesh, (lo, hi));
    let original = triangle_multiset(dec.mesh.triangles.iter().copied());
    let original_positions = dec.mesh.positions.clone();
    assert_eq!(live_set(&s), original, "opened session differs from the stream");

    let mut ops = Vec::new();
    let mut first_err = None;
    let mut applied = 0usize;
    for i in 0..MAX_OPS {
        let op = match &mut source {
            Ops::Fixed(list) => match list.get(i) {
                Some(op) => *op,
                None => break,
            },
            Ops::Bytes(r) => {
                if r.done() {
                    break;
                }
                decode_op(r, &g, lo, hi)
            }
        };
        ops.push(op);
        if trace() {
            eprintln!("op {i}: {op:?}");
        }
        let before = s.bytes().to_vec();
        let a = s.apply(&op);
        let b = g.apply(&op);
        match (&a, &b) {
            (Ok(()), Ok(())) => applied += 1,
            (Err(x), Err(y)) if discriminant(x) == discriminant(y) => {
                assert_eq!(s.bytes(), &before[..], "op {i} {op:?} failed ({x}) but changed the stream");
                first_err.get_or_insert((i, discriminant(x)));
            }
            _ => panic!("op {i} {op:?}: cde {a:?} generic {b:?}"),
        }
        step_check(format_args!("op {i} {op:?}"), &s, &g);
    }
    assert!(live_set(&s) == triangle_multiset(g.live_triangles()), "live triangles differ from the oracle after the ops");
    assert_positions("after the ops", &s, &g.positions, step);

    // Finalize: a plain stream with the oracle's mesh through the id map.
    let (fin, map) = s.clone().finalize().unwrap_or_else(|e| panic!("finalize failed: {e}"));
    let fd = decode_all(&fin).unwrap_or_else(|e| panic!("finalized stream does not decode: {e}"));
    assert!(!fd.mesh.triangles.iter().flatten().any(|&v| v as usize >= fd.mesh.positions.len()));
    let want = triangle_multiset(g.live_triangles().into_iter().map(|t| {
        t.map(|v| {
            let m = map[v as usize];
            assert!(m >= 0, "finalize dropped vertex {v}, which has a live face");
            m as u32
        })
    }));
    assert!(triangle_multiset(fd.mesh.triangles.iter().copied()) == want, "finalized stream differs from the oracle");

    // Whole-or-nothing scripts and batches of the same ops on fresh sessions.
    let final_tris = triangle_multiset(g.live_triangles());
    for batch in [false, true] {
        let mut t = Session::open(stream, opts.clone()).expect("a valid stream opens");
        let fresh = t.bytes().to_vec();
        let r = if batch { t.apply_batch(&ops) } else { t.apply_script(&ops) };
        let what = if batch { "apply_batch" } else { "apply_script" };
        match (r, first_err) {
            (Ok(()), None) => assert!(live_set(&t) == final_tris, "{what}: triangles differ from op-by-op"),
            (Err(ScriptError::Op { index, reason, .. }), Some((k, kind))) => {
                // (sw/tests/edit_regressions.rs: batches once reported a later out-of-range id first.)
                assert!(
                    index == k && discriminant(&reason) == kind,
                    "{what} failed at op {index} ({reason}), op by op the first failure is op {k} ({:?})",
                    ops[k]
                );
                assert_eq!(t.bytes(), &fresh[..], "{what} failed but changed the stream");
            }
            (r, k) => panic!("{what}: {r:?}, but op by op the first failure is {:?}", k.map(|k| k.0)),
        }
    }

    // Undo everything in step with the oracle.
    let mut undone = 0;
    loop {
        let r = s.undo().unwrap_or_else(|e| panic!("undo {undone} failed: {e}"));
        assert_eq!(r, g.undo(), "undo {undone}: cde and oracle disagree on whether there is more to undo");
        if !r {
            break;
        }
        undone += 1;
        step_check(format_args!("undo {undone}"), &s, &g);
    }
    assert_eq!(undone, applied, "undo steps vs applied ops");
    assert!(live_set(&s) == original, "undoing everything does not restore the original triangles");
    assert_positions("after undoing everything", &s, &original_positions, step);
}

fn raw(data: &[u8]) {
    let mut r = Bytes::new(data.get(1..).unwrap_or(&[]));
    let opts = options([r.u8(), r.u8(), r.u8()]);
    let n = r.u16() as usize;
    let rest = data.get(6..).unwrap_or(&[]);
    let (stream, script) = rest.split_at(n.min(rest.len()));
    let text = String::from_utf8_lossy(script);
    let parsed = parse_script(&text);
    let opened = Session::open(stream, opts.clone());
    let decoded = decode_all(stream);
    match (&opened, &decoded) {
        (Ok(_), Ok(_)) | (Err(_), Err(_)) => {}
        _ => panic!("Session::open {:?} but decode_all {:?}", opened.as_ref().map(|_| ()), decoded.as_ref().map(|_| ())),
    }
    if trace() {
        eprintln!("raw: {} stream bytes, {opts:?}, script {text:?}: {:?}", stream.len(), parsed);
    }
    if let (Ok(_), Ok(ops)) = (opened, parsed) {
        let ops: Vec<EditOp> = ops.into_iter().take(MAX_OPS).collect();
        check(stream, opts, Ops::Fixed(ops));
    }
}

fn structured(data: &[u8]) {
    let mut r = Bytes::new(data);
    let b0 = r.u8();
    let status_bits = b0 & 4 != 0;
    let colours = b0 & 8 != 0;
    let keep_unreferenced = b0 & 16 != 0;
    let quant_bits = [16u8, 12, 10, 8, 6, 4, 3, 2][(b0 >> 5) as usize];
    let b1 = r.u8();
    let name = generate::GENERATORS[(b1 % 5) as usize];
    let size = 1 + (b1 / 5) as u32 % 10;
    let seed = r.u16() as u64;
    let opts = options([r.u8(), r.u8(), r.u8()]);
    let mut mesh = generate::by_name(name, size, seed).expect("known generator");
    if colours {
        let n = mesh.positions.len();
        mesh.colors = Some((0..n).map(|i| [(i * 37 + seed as usize) as u8, (i * 91) as u8, (i * 13) as u8]).collect());
    }
    let format_version = 1 + (seed >> 15) as u16;
    let enc = EncodeOptions { status_bits, quant_bits, keep_unreferenced, format_version, ..Default::default() };
    if trace() {
        eprintln!("mesh {name:?} size {size} seed {seed} colours {colours}; {enc:?}; {opts:?}");
    }
    let bytes = compress(&mesh, &enc).unwrap_or_else(|e| panic!("{name}/{size}/{seed}: compress failed: {e}")).bytes;
    check(&bytes, opts, Ops::Bytes(r));
}

fuzz_target!(|data: &[u8]| {
    match data.first() {
        None => {}
        Some(b) if b & 3 == 0 => raw(data),
        Some(_) => structured(data),
    }
});
