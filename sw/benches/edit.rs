//! Compression-domain editing speed: one primitive plus its undo, per op, on the paper meshes.
//!
//! Run with `cargo bench -p cde-sw --bench edit`. Without the real meshes the benches print why and
//! skip (under `CI=true` they panic, as `sw::corpus::meshes_or_skip` does).
//!
//! For each mesh a session is opened once per locate method (the default options, i.e. jumps, and
//! `Locate::Paper`). Each measured iteration applies one primitive to the next target of a fixed,
//! seeded sequence of faces of the decoded stream, then undoes it: delete-vertex (a corner of the
//! face), delete-face, delete-edge (an edge of the face), move-vertex (a corner, to the face's
//! centroid) and add-face (the face reversed, which is not live). Undoing a delete or a move restores
//! the stream bit for bit; undoing an add-face leaves the appended component behind with its status bit
//! set, so the add-face bench restarts from a clone of the opened session (outside the timing) after
//! every pass over the targets.
//!
//! `addface_scale/dragon_vrip` (issue 11 item 7): the per-op time of add-face at 1k and at 100k
//! appended faces. 100,000 random add-face ops (`script::random_add_faces`, fixed seed) are drawn; the
//! last 1,000 are the measured batch, applied (without undo) to a clone of either the opened session
//! (`appended_0`: 0 to 1,000 components appended during the batch) or the session after the first
//! 99,000 (`appended_99000`), a fresh clone per 1,000 ops whose first op is untimed (a clone's vectors
//! have no spare capacity: that op reallocates them). The two per-op times should be within 1.5x of
//! each other. `cargo bench -p cde-sw --bench edit -- addface_scale`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use std::time::{Duration, Instant};
use sw::edit::{script, EditOp, EditOptions, Locate, Session};
use sw::generate::SplitMix64;

const MESHES: [(&str, &str); 2] =
    [("bun_zipper", "paper/bun_zipper.ply.gz"), ("dragon_vrip", "paper/dragon_vrip.ply.gz")];

/// Targets per sequence (faces picked with a fixed seed).
const TARGETS: usize = 256;

struct Case {
    name: &'static str,
    stream: Vec<u8>,
    /// Live triangles of the stream (session vertex ids equal stream ids right after opening).
    faces: Vec<[u32; 3]>,
    positions: Vec<[f64; 3]>,
}

fn load_cases() -> Option<Vec<Case>> {
    sw::corpus::meshes_or_skip("benches/edit")?;
    let mut cases = Vec::new();
    for (name, rel) in MESHES {
        let path = match sw::corpus::mesh_path(rel) {
            Ok(p) => p,
            Err(why) => {
                if std::env::var("CI").as_deref() == Ok("true") {
                    panic!("benches/edit: {why}; CI=true requires the real mesh set");
                }
                eprintln!("benches/edit: skipping {name}: {why}");
                continue;
            }
        };
        let mesh = sw::io::read_mesh_file(&path).expect("read mesh").mesh;
        let stream = sw::compress(&mesh, &sw::EncodeOptions::default()).expect("compress").bytes;
        let dec = sw::decode_all(&stream).expect("decode");
        println!(
            "{name}: {} triangles, {} vertices, {} stream bytes",
            dec.mesh.triangles.len(),
            dec.mesh.positions.len(),
            stream.len()
        );
        cases.push(Case { name, stream, faces: dec.mesh.triangles, positions: dec.mesh.positions });
    }
    Some(cases)
}

/// The ops of one bench kind over the fixed target sequence.
fn ops(kind: &str, case: &Case) -> Vec<EditOp> {
    let mut rng = SplitMix64(0x5eed_0000 + case.faces.len() as u64);
    (0..TARGETS)
        .map(|_| {
            let t = case.faces[rng.below(case.faces.len() as u64) as usize];
            let r = rng.below(3) as usize;
            let (a, b, c) = (t[r], t[(r + 1) % 3], t[(r + 2) % 3]);
            match kind {
                "delete_vertex" => EditOp::DeleteVertex { v: a },
                "delete_face" => EditOp::DeleteFace { v0: a, v1: b, v2: c },
                "delete_edge" => EditOp::DeleteEdge { v0: a, v1: b },
                "move_vertex" => {
                    let p = [0, 1, 2].map(|i| t.iter().map(|&v| case.positions[v as usize][i]).sum::<f64>() / 3.0);
                    EditOp::MoveVertex { v: a, to: (p[0], p[1], p[2]) }
                }
                "add_face" => EditOp::AddFace { v0: a, v1: c, v2: b },
                _ => unreachable!("unknown op kind {kind}"),
            }
        })
        .collect()
}

const KINDS: [&str; 5] = ["delete_vertex", "delete_face", "delete_edge", "move_vertex", "add_face"];

fn benches(c: &mut Criterion) {
    let Some(cases) = load_cases() else { return };
    for case in &cases {
        let mut g = c.benchmark_group(format!("edit/{}", case.name));
        g.sample_size(10).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_millis(1500));
        g.throughput(Throughput::Elements(1));
        for (label, locate) in [("jump", Locate::Jump), ("paper", Locate::Paper)] {
            let opts = EditOptions { locate, ..Default::default() };
            let opened = Session::open(&case.stream, opts).expect("open");
            for kind in KINDS {
                let ops = ops(kind, case);
                // Every target is valid on the opened session, and op + undo restores the live mesh.
                let mut check = opened.clone();
                for op in &ops {
                    check.apply(op).unwrap_or_else(|e| panic!("{}: {op:?}: {e}", case.name));
                    assert!(check.undo().unwrap());
                }
                if kind != "add_face" {
                    assert_eq!(check.bytes(), opened.bytes(), "{kind}: op + undo restores the stream");
                }
                g.bench_function(BenchmarkId::new(kind, label), |b| {
                    b.iter_custom(|iters| {
                        let mut s = opened.clone();
                        let mut spent = Duration::ZERO;
                        let mut i = 0u64;
                        while i < iters {
                            let n = (iters - i).min(TARGETS as u64) as usize;
                            let t = Instant::now();
                            for op in &ops[..n] {
                                s.apply(black_box(op)).unwrap();
                                s.undo().unwrap();
                            }
                            spent += t.elapsed();
                            i += n as u64;
                            if kind == "add_face" {
                                s = opened.clone(); // drop the appended components (untimed)
                            }
                        }
                        black_box(s.bytes().len());
                        spent
                    })
                });
            }
        }
        g.finish();
    }
}

/// Add-face per-op time on a session holding 0 vs 99,000 appended components (see the module doc).
fn addface_scale(c: &mut Criterion) {
    let Some(cases) = load_cases() else { return };
    let Some(case) = cases.iter().find(|c| c.name == "dragon_vrip") else { return };
    const OPS: usize = 100_000;
    const BATCH: usize = 1_000;
    let ops = script::random_add_faces(case.positions.len() as u32, &case.faces, OPS, 0xadd_0011_0007);
    let opened = Session::open(&case.stream, EditOptions::default()).expect("open");
    let mut grown = opened.clone();
    for op in &ops[..OPS - BATCH] {
        grown.apply(op).unwrap_or_else(|e| panic!("{op:?}: {e}"));
    }
    assert_eq!(grown.appended_components(), (OPS - BATCH) as u64);
    let batch = &ops[OPS - BATCH..];
    let mut g = c.benchmark_group(format!("addface_scale/{}", case.name));
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(1));
    for (label, base) in [("appended_0", &opened), ("appended_99000", &grown)] {
        g.bench_function(label, |b| {
            b.iter_custom(|iters| {
                let mut spent = Duration::ZERO;
                let mut i = 0u64;
                while i < iters {
                    let n = (iters - i).min(BATCH as u64 - 1) as usize;
                    // Untimed: the copy, and its first op, which reallocates the copy's vectors (a
                    // clone has no spare capacity; the session in use pays that once per doubling).
                    let mut s = base.clone();
                    s.apply(&batch[0]).unwrap();
                    let t = Instant::now();
                    for op in &batch[1..=n] {
                        s.apply(black_box(op)).unwrap();
                    }
                    spent += t.elapsed();
                    black_box(s.bytes().len());
                    i += n as u64;
                }
                spent
            })
        });
    }
    g.finish();
}

criterion_group!(edit, benches, addface_scale);
criterion_main!(edit);
