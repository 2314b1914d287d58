//! The paper's Tables 2 and 3 and Figures 5 and 6, measured on this machine (for `cde report`):
//! - Table 2: data bytes of the half-edge editor, the adjacency ("generic") editor and the CDE session,
//!   counted from their structures at open (before any edit).
//! - Table 3: average latency of delete-face / delete-vertex / delete-edge applied to each face, vertex and
//!   edge (every N-th with `--stride N`), each undone before the next; only `apply` is timed.
//! - Figure 5: CDE latency percentiles per primitive.
//! - Figure 6: per-op latency of delete-vertex in batches of 1..32 vertices of one region (BFS over the
//!   faces from a random vertex), R random regions per batch size.
use std::path::Path;
use std::time::Instant;
use sw::edit::generic::GenericEditor;
use sw::edit::halfedge::HalfEdgeEditor;
use sw::edit::{EditOp, EditOptions, Locate, Session};
use sw::generate::SplitMix64;

/// Batch sizes of Figure 6.
pub const BATCHES: [usize; 6] = [1, 2, 4, 8, 16, 32];

/// Latencies (µs) of successful ops, errors, and CDE commands decoded over the successful ops.
#[derive(Default)]
pub struct Run {
    pub lat: Vec<f64>,
    pub errors: usize,
    pub commands: u64,
}

impl Run {
    pub fn avg(&self) -> f64 {
        self.lat.iter().sum::<f64>() / self.lat.len().max(1) as f64
    }
    pub fn q(&self, p: f64) -> f64 {
        let mut l = self.lat.clone();
        l.sort_by(|a, b| a.partial_cmp(b).unwrap());
        if l.is_empty() {
            return f64::NAN;
        }
        l[(((l.len() - 1) as f64) * p).round() as usize]
    }
    pub fn max(&self) -> f64 {
        self.lat.iter().copied().fold(f64::NAN, f64::max)
    }
    pub fn share_within(&self, us: f64) -> f64 {
        100.0 * self.lat.iter().filter(|&&x| x <= us).count() as f64 / self.lat.len().max(1) as f64
    }
    pub fn per_op_commands(&self) -> f64 {
        self.commands as f64 / self.lat.len().max(1) as f64
    }
}

/// Times each op on editor `e` (`apply` says whether it succeeded and the CDE commands it decoded),
/// undoing each success before the next, untimed; failures are counted, not timed.
fn time_ops<E>(
    e: &mut E,
    ops: &[EditOp],
    apply: impl Fn(&mut E, &EditOp) -> Option<u64>,
    undo: impl Fn(&mut E),
) -> Run {
    let mut r = Run::default();
    for op in ops {
        let t = Instant::now();
        let res = apply(e, op);
        let dt = t.elapsed().as_secs_f64() * 1e6;
        match res {
            Some(commands) => {
                r.lat.push(dt);
                r.commands += commands;
                undo(e);
            }
            None => r.errors += 1,
        }
    }
    r
}

fn time_cde(s: &mut Session, ops: &[EditOp]) -> Run {
    time_ops(
        s,
        ops,
        |s, op| {
            let c0 = s.stats.commands_decoded;
            s.apply(op).ok().map(|()| s.stats.commands_decoded - c0)
        },
        |s| assert!(s.undo().expect("undo")),
    )
}

fn time_generic(g: &mut GenericEditor, ops: &[EditOp]) -> Run {
    time_ops(g, ops, |g, op| g.apply(op).ok().map(|()| 0), |g| assert!(g.undo()))
}

fn time_halfedge(h: &mut HalfEdgeEditor, ops: &[EditOp]) -> Run {
    time_ops(h, ops, |h, op| h.apply(op).ok().map(|()| 0), |h| assert!(h.undo()))
}

pub struct Mem {
    pub he_aux: usize,
    pub he_peak: usize,
    pub adj_aux: usize,
    pub adj_peak: usize,
    pub cde_aux: usize,
    pub cde_peak: usize,
    pub stream: usize,
    pub map_entries: usize,
    pub multi_fan: usize,
}

pub struct Row {
    pub name: String,
    pub vertices: usize,
    pub triangles: usize,
    pub edges: usize,
    pub mem: Mem,
    /// [face, vertex, edge] for CDE, generic, half-edge.
    pub cde: [Run; 3],
    pub gen: [Run; 3],
    pub he: [Run; 3],
    /// Per batch size: (CDE µs per op, CDE commands per op, generic µs per op, failed ops share).
    pub batch: Vec<(f64, f64, f64, f64)>,
    /// The same session on the format version 2 stream of the mesh (same vertex ids): its stream
    /// bytes, auxiliary and peak data, and the delete-face / delete-vertex / delete-edge runs.
    pub v2: V2Edit,
    pub seconds: f64,
}

/// The CDE editor on a format version 2 stream.
pub struct V2Edit {
    pub stream: usize,
    pub cde_aux: usize,
    pub cde_peak: usize,
    pub cde: [Run; 3],
}

/// `k` vertices of one region: breadth-first over the faces from `seed`, in visiting order.
fn region(g: &GenericEditor, seed: u32, k: usize) -> Vec<u32> {
    let mut out = vec![seed];
    let mut seen = std::collections::HashSet::from([seed]);
    let mut i = 0;
    while i < out.len() && out.len() < k {
        let v = out[i];
        i += 1;
        for &f in &g.adjacency[v as usize] {
            for &u in &g.faces[f as usize] {
                if out.len() < k && seen.insert(u) {
                    out.push(u);
                }
            }
        }
    }
    out
}

/// Measures one mesh: memory at open, every `stride`-th face, vertex and edge deleted, timed and
/// undone, on the CDE session (with `locate`), the adjacency editor and the half-edge editor; and
/// `regions` batches of each size.
pub fn measure(name: &str, path: &Path, stride: usize, regions: usize, locate: Locate) -> Row {
    let t0 = Instant::now();
    let input = sw::io::read_mesh_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).mesh;
    let enc = sw::compress(&input, &sw::EncodeOptions { format_version: 1, ..Default::default() }).expect("compress");
    // Version 2 has version 1's commands, so the same vertex ids.
    let enc2 = sw::compress(&input, &sw::EncodeOptions { format_version: 2, ..Default::default() }).expect("compress");
    // The editors work on the decoded mesh, so that all three use the stream's vertex ids.
    let mesh = sw::decode_all(&enc.bytes).expect("decode").mesh;
    drop(input);
    let opts = EditOptions { recompress_threshold: None, locate, ..Default::default() };
    let mut s = Session::open(&enc.bytes, opts.clone()).expect("open");
    let h = *s.header();
    let span = h.step() * ((1u64 << h.quant_bits) - 1) as f64;
    let bounds = (h.bbox_min, [0, 1, 2].map(|i| h.bbox_min[i] + span));
    let mut g = GenericEditor::new(&mesh, bounds);
    let mut he = HalfEdgeEditor::new(&mesh, bounds);

    let adj_peak = g.data_bytes();
    let adj_aux = adj_peak - g.positions.len() * 12 - g.faces.len() * 12 - g.alive.len();
    let mem = Mem {
        he_aux: he.auxiliary_bytes(),
        he_peak: he.data_bytes(),
        adj_aux,
        adj_peak,
        cde_aux: s.auxiliary_bytes(),
        cde_peak: s.bytes().len() + s.auxiliary_bytes(),
        stream: s.bytes().len(),
        map_entries: s.location_map().len(),
        multi_fan: he.multi_fan_vertices(),
    };

    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(mesh.triangles.len() * 3);
    for t in &mesh.triangles {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            if a != b {
                edges.push((a.min(b), a.max(b)));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let face_ops: Vec<EditOp> =
        mesh.triangles.iter().step_by(stride).map(|t| EditOp::DeleteFace { v0: t[0], v1: t[1], v2: t[2] }).collect();
    let vertex_ops: Vec<EditOp> =
        (0..mesh.positions.len() as u32).step_by(stride).map(|v| EditOp::DeleteVertex { v }).collect();
    let edge_ops: Vec<EditOp> = edges.iter().step_by(stride).map(|&(v0, v1)| EditOp::DeleteEdge { v0, v1 }).collect();
    let sets = [&face_ops, &vertex_ops, &edge_ops];

    let cde = sets.map(|ops| time_cde(&mut s, ops));
    let gen = sets.map(|ops| time_generic(&mut g, ops));
    let hed = sets.map(|ops| time_halfedge(&mut he, ops));
    let v2 = {
        let mut s2 = Session::open(&enc2.bytes, opts.clone()).expect("open version 2");
        let (stream, cde_aux) = (s2.bytes().len(), s2.auxiliary_bytes());
        let cde = sets.map(|ops| time_cde(&mut s2, ops));
        V2Edit { stream, cde_aux, cde_peak: stream + cde_aux, cde }
    };

    // Batching: R random regions per batch size, the same regions for CDE and generic.
    let mut batch = Vec::new();
    let nv = mesh.positions.len() as u64;
    for &k in &BATCHES {
        let mut rng = SplitMix64(0xba7c4 + k as u64);
        let (mut cde_t, mut gen_t, mut cmds, mut ops, mut failed) = (0.0, 0.0, 0u64, 0usize, 0usize);
        for _ in 0..regions {
            let seed = rng.below(nv) as u32;
            let all: Vec<EditOp> = region(&g, seed, k).into_iter().map(|v| EditOp::DeleteVertex { v }).collect();
            // The generic editor applies them one by one; the batch keeps the ones that succeed there
            // (a later vertex can lose all its faces to an earlier delete), so the batch applies whole.
            let t = Instant::now();
            let gres: Vec<bool> = all.iter().map(|op| g.apply(op).is_ok()).collect();
            gen_t += t.elapsed().as_secs_f64() * 1e6;
            for _ in gres.iter().filter(|&&ok| ok) {
                assert!(g.undo());
            }
            let vs: Vec<EditOp> = all.iter().zip(&gres).filter(|(_, &ok)| ok).map(|(op, _)| *op).collect();
            let c0 = s.stats.commands_decoded;
            let t = Instant::now();
            s.apply_batch(&vs).expect("the batch applies whole");
            cde_t += t.elapsed().as_secs_f64() * 1e6;
            cmds += s.stats.commands_decoded - c0;
            for _ in &vs {
                assert!(s.undo().expect("undo"));
            }
            ops += vs.len();
            failed += all.len() - vs.len();
        }
        let n = ops.max(1) as f64;
        batch.push((cde_t / n, cmds as f64 / n, gen_t / n, 100.0 * failed as f64 / n));
    }

    Row {
        name: name.to_string(),
        vertices: mesh.positions.len(),
        triangles: mesh.triangles.len(),
        edges: edges.len(),
        mem,
        cde,
        gen,
        he: hed,
        batch,
        v2,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

/// Add-face at scale (issue 11 item 7): `ops` random add-faces applied in order to one session with the
/// default options (as `cde edit` applies a script), timed as a whole; and the per-op time of the last
/// `batch` of them applied to a copy of the opened session (0 to `batch` components appended) and to a
/// copy of the session holding all the others, best of `reps` each, alternating (so that another job's
/// time slice does not pass for growth).
pub struct AddFaceScale {
    pub name: String,
    pub ops: usize,
    pub batch: usize,
    pub reps: usize,
    /// Seconds for all the ops, in order.
    pub total_s: f64,
    /// µs per op of the batch on the opened session and on the grown one.
    pub first_us: f64,
    pub last_us: f64,
    /// Commands decoded per op of the batch, on each.
    pub first_commands: f64,
    pub last_commands: f64,
    pub recompressions: u64,
}

pub fn addface_scale(name: &str, path: &Path, ops: usize, batch: usize, reps: usize) -> AddFaceScale {
    let input = sw::io::read_mesh_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).mesh;
    let enc = sw::compress(&input, &Default::default()).expect("compress");
    let mesh = sw::decode_all(&enc.bytes).expect("decode").mesh;
    let all = sw::edit::script::random_add_faces(mesh.positions.len() as u32, &mesh.triangles, ops, 0xadd_0011_0007);
    let batch = batch.clamp(1, ops.max(1));
    let (head, tail) = all.split_at(ops - batch);
    let opened = Session::open(&enc.bytes, EditOptions::default()).expect("open");
    let apply = |s: &mut Session, ops: &[EditOp]| {
        let t = Instant::now();
        for op in ops {
            s.apply(op).expect("a random add-face applies");
        }
        t.elapsed().as_secs_f64()
    };
    let mut s = opened.clone();
    let mut total_s = apply(&mut s, head);
    let grown = s.clone();
    total_s += apply(&mut s, tail);
    let recompressions = s.stats.recompressions;
    // The batch on a fresh copy of each, `reps` times, alternating (so that a busy spell of the machine
    // hits both); the best time of each, and its commands decoded per op. The batch's first op runs
    // untimed: a copy's vectors have no spare capacity, so it reallocates the stream, the undo list and
    // the instance table (a cost the session in use pays once per doubling).
    let (mut first_us, mut last_us, mut first_commands, mut last_commands) = (f64::INFINITY, f64::INFINITY, 0.0, 0.0);
    let timed = &tail[1.min(tail.len())..];
    for _ in 0..reps.max(1) {
        for (base, us, commands) in
            [(&opened, &mut first_us, &mut first_commands), (&grown, &mut last_us, &mut last_commands)]
        {
            let mut s = base.clone();
            apply(&mut s, &tail[..1.min(tail.len())]);
            let c0 = s.stats.commands_decoded;
            *us = us.min(apply(&mut s, timed) * 1e6 / timed.len().max(1) as f64);
            *commands = (s.stats.commands_decoded - c0) as f64 / timed.len().max(1) as f64;
        }
    }
    AddFaceScale {
        name: name.to_string(),
        ops,
        batch,
        reps,
        total_s,
        first_us,
        last_us,
        first_commands,
        last_commands,
        recompressions,
    }
}

/// Tables 2 and 3 and Figures 5 and 6 measured on a set of meshes, with the conditions of the run.
pub struct Tables {
    pub rows: Vec<Row>,
    /// Every `stride`-th face, vertex and edge was edited.
    pub stride: usize,
    /// Regions per batch size (Figure 6).
    pub regions: usize,
    pub locate: Locate,
    /// `uptime` before and after the measurements.
    pub load_start: String,
    pub load_end: String,
}
