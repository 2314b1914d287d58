//! Oracle tests: the compression-domain editor against the generic indexed-mesh editor, op by op.
use proptest::prelude::*;
use std::mem::discriminant;
use sw::edit::{generic::GenericEditor, EditOp, EditOptions, Session};
use sw::generate::{self, SplitMix64};
use sw::verify::triangle_multiset;
use sw::{compress, decode_all, EncodeOptions, Mesh};

/// A random op: mostly valid ones picked from the oracle's live state, some invalid.
fn random_op(g: &GenericEditor, rng: &mut SplitMix64, lo: [f64; 3], hi: [f64; 3]) -> EditOp {
    let nv = g.positions.len() as u64;
    let live: Vec<[u32; 3]> = g.live_triangles();
    let pick_face = |rng: &mut SplitMix64| live.get(rng.below(live.len().max(1) as u64) as usize).copied();
    let v = |rng: &mut SplitMix64| rng.below(nv + 2) as u32; // sometimes out of range
    match rng.below(12) {
        0 | 1 => match pick_face(rng) {
            Some(t) => EditOp::DeleteVertex { v: t[rng.below(3) as usize] },
            None => EditOp::DeleteVertex { v: v(rng) },
        },
        2 | 3 => match pick_face(rng) {
            Some(t) => {
                let r = rng.below(3) as usize;
                EditOp::DeleteFace { v0: t[r], v1: t[(r + 1) % 3], v2: t[(r + 2) % 3] }
            }
            None => EditOp::DeleteFace { v0: v(rng), v1: v(rng), v2: v(rng) },
        },
        4 | 5 => match pick_face(rng) {
            Some(t) => {
                let r = rng.below(3) as usize;
                EditOp::DeleteEdge { v0: t[(r + 1) % 3], v1: t[r] }
            }
            None => EditOp::DeleteEdge { v0: v(rng), v1: v(rng) },
        },
        6 | 7 => {
            // Re-add a deleted face (often valid), or a random one.
            if rng.below(2) == 0 {
                let dead: Vec<[u32; 3]> = g.faces.iter().zip(&g.alive).filter(|(_, &a)| !a).map(|(t, _)| *t).collect();
                if let Some(t) = dead.get(rng.below(dead.len().max(1) as u64) as usize) {
                    return EditOp::AddFace { v0: t[0], v1: t[1], v2: t[2] };
                }
            }
            EditOp::AddFace { v0: v(rng), v1: v(rng), v2: v(rng) }
        }
        8 => EditOp::DeleteFace { v0: v(rng), v1: v(rng), v2: v(rng) },
        _ => {
            let p = [0, 1, 2].map(|i| lo[i] + (hi[i] - lo[i]) * (rng.unit() * 1.2 - 0.1));
            EditOp::MoveVertex { v: v(rng), to: (p[0], p[1], p[2]) }
        }
    }
}

fn compare(name: &str, s: &Session, g: &GenericEditor, step: f64) -> Result<(), String> {
    let m = s.live_mesh().map_err(|e| e.to_string())?;
    let a = triangle_multiset(m.triangles.iter().copied());
    let b = triangle_multiset(g.live_triangles());
    if a != b {
        return Err(format!(
            "{name}: live triangles differ: cde {} generic {}",
            m.triangles.len(),
            g.live_triangles().len()
        ));
    }
    if m.positions.len() != g.positions.len() {
        return Err(format!("{name}: vertex count {} vs {}", m.positions.len(), g.positions.len()));
    }
    for (v, (p, q)) in m.positions.iter().zip(&g.positions).enumerate() {
        for i in 0..3 {
            if (p[i] - q[i]).abs() > step * 0.5 + 1e-9 * step.max(1e-300) {
                return Err(format!("{name}: vertex {v} axis {i}: cde {} generic {}", p[i], q[i]));
            }
        }
    }
    Ok(())
}

/// Runs a random script on both editors and checks them after every op, after undo and finalize.
fn run(name: &str, mesh: &Mesh, seed: u64, ops: usize, opts: EditOptions) -> Result<usize, String> {
    run_checked(name, mesh, seed, ops, opts, 1, 1)
}

/// As `run`, on a stream of format `version`.
fn run_version(
    name: &str,
    mesh: &Mesh,
    seed: u64,
    ops: usize,
    opts: EditOptions,
    version: u16,
) -> Result<usize, String> {
    run_checked(name, mesh, seed, ops, opts, 1, version)
}

/// As `run`, comparing the full meshes every `every` ops (and at the end), on a stream of format `version`.
fn run_checked(
    name: &str,
    mesh: &Mesh,
    seed: u64,
    ops: usize,
    opts: EditOptions,
    every: usize,
    version: u16,
) -> Result<usize, String> {
    let eopts = EncodeOptions { format_version: version, ..EncodeOptions::default() };
    let enc = compress(mesh, &eopts).map_err(|e| e.to_string())?;
    let dec = decode_all(&enc.bytes).map_err(|e| e.to_string())?;
    let mut s = Session::open(&enc.bytes, opts).map_err(|e| e.to_string())?;
    let h = *s.header();
    let step = h.step();
    let span = step * ((1u64 << h.quant_bits) - 1) as f64;
    let hi = [0, 1, 2].map(|i| h.bbox_min[i] + span);
    let mut g = GenericEditor::new(&dec.mesh, (h.bbox_min, hi));
    let original = triangle_multiset(dec.mesh.triangles.iter().copied());
    let mut rng = SplitMix64(seed);
    let mut applied = 0;
    for i in 0..ops {
        let op = random_op(&g, &mut rng, h.bbox_min, hi);
        if std::env::var("ORACLE_TRACE").is_ok() {
            eprintln!("op {i}: {op:?}");
        }
        let a = s.apply(&op);
        let b = g.apply(&op);
        match (&a, &b) {
            (Ok(()), Ok(())) => applied += 1,
            (Err(x), Err(y)) if discriminant(x) == discriminant(y) => {}
            _ => return Err(format!("{name} op {i} {op:?}: cde {a:?} generic {b:?}")),
        }
        if i % every == 0 || i + 1 == ops {
            compare(&format!("{name} after op {i} {op:?}"), &s, &g, step)?;
            // Every stream the editor holds is a valid stream for the golden decoder (CRC included).
            decode_all(s.bytes()).map_err(|e| format!("{name} op {i}: edited stream does not decode: {e}"))?;
        }
    }
    // Finalize: a plain stream whose mesh equals the oracle's, through the reported id map.
    let (fin, map) = s.clone().finalize().map_err(|e| e.to_string())?;
    let fd = decode_all(&fin).map_err(|e| e.to_string())?;
    assert!(!fd.stats.histogram.is_empty());
    assert_eq!(sw::Header::parse(&fin).unwrap().version, version, "{name}: finalize keeps the format version");
    assert_eq!(sw::Header::parse(&fin).unwrap().override_count, 0, "{name}: finalize folds the overrides");
    let want = triangle_multiset(g.live_triangles().into_iter().map(|t| t.map(|v| map[v as usize] as u32)));
    if triangle_multiset(fd.mesh.triangles.iter().copied()) != want {
        return Err(format!("{name}: finalized stream differs from the oracle"));
    }
    // Undo everything, in step with the oracle: the original triangles again.
    let mut u = 0;
    while s.undo().map_err(|e| e.to_string())? {
        assert!(g.undo(), "{name}: oracle has fewer undo steps");
        if u % every == 0 {
            compare(&format!("{name} after undo {u}"), &s, &g, step)?;
        }
        u += 1;
    }
    let m = s.live_mesh().map_err(|e| e.to_string())?;
    if triangle_multiset(m.triangles.iter().copied()) != original {
        return Err(format!("{name}: undo of the whole script does not restore the original"));
    }
    Ok(applied)
}

#[test]
fn cde_matches_generic_on_generated_meshes() {
    let mut total = 0;
    for (k, name) in ["sphere", "torus", "torus_holes", "grid", "soup"].iter().enumerate() {
        for size in [3u32, 6, 12] {
            let mesh = generate::by_name(name, size, k as u64).unwrap();
            for thresh in [None, Some(0.3)] {
                for version in [1, 2] {
                    let opts = EditOptions { recompress_threshold: thresh, cross_check: true, ..Default::default() };
                    let name = format!("{name}/{size}/{thresh:?}/v{version}");
                    total += run_version(&name, &mesh, size as u64 * 31 + k as u64, 60, opts, version).unwrap();
                }
            }
        }
    }
    eprintln!("{total} primitives applied");
    assert!(total > 500);
}

proptest! {
    // PROPTEST_CASES overrides the default count (for long runs).
    #![proptest_config(ProptestConfig { cases: std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(48), ..ProptestConfig::default() })]
    #[test]
    fn cde_matches_generic_under_proptest(kind in 0usize..5, size in 2u32..10, seed in any::<u64>(), k in 1usize..40, fine in 1usize..5, recompress in any::<bool>(), version in 1u16..=2) {
        let name = generate::GENERATORS[kind];
        let mesh = generate::by_name(name, size, seed).unwrap();
        // Location-map entries every k * fine commands, fine resume points every k.
        let opts = EditOptions { map_interval: k * fine, jump_interval: k, recompress_threshold: recompress.then_some(0.25), cross_check: true, ..Default::default() };
        run_version(name, &mesh, seed, 40, opts, version).map_err(TestCaseError::fail)?;
    }
}

#[test]
fn script_applies_whole_or_not_at_all() {
    let mesh = generate::torus(10, 6);
    let enc = compress(&mesh, &EncodeOptions::default()).unwrap();
    let mut s = Session::open(&enc.bytes, EditOptions::default()).unwrap();
    let before = s.bytes().to_vec();
    let ops = sw::edit::script::parse_script("[ DeleteVertex(v: 3), DeleteVertex(v: 3) ]").unwrap();
    let err = s.apply_script(&ops).unwrap_err();
    assert!(err.to_string().starts_with("op 1"), "{err}");
    assert_eq!(s.bytes(), &before[..]);
}

#[test]
fn regression_undo_across_recompression() {
    let mesh = generate::by_name("sphere", 6, 4632146493830005919).unwrap();
    let opts =
        EditOptions { map_interval: 1, recompress_threshold: Some(0.25), cross_check: true, ..Default::default() };
    run("sphere", &mesh, 4632146493830005919, 40, opts).unwrap();
}

#[test]
fn cde_matches_generic_on_real_meshes() {
    let Some(files) = sw::corpus::meshes_or_skip("cde_matches_generic_on_real_meshes") else { return };
    let mut total = 0;
    for (k, path) in files.iter().enumerate() {
        let mesh = sw::io::read_mesh_file(path).unwrap().mesh;
        let big = mesh.triangles.len() > 50_000;
        let opts = EditOptions {
            recompress_threshold: (k % 3 == 0).then_some(0.002),
            cross_check: !big,
            ..Default::default()
        };
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        for version in [1, 2] {
            let (ops, every) = if big { (120, 40) } else { (80, 1) };
            total +=
                run_checked(&format!("{name}/v{version}"), &mesh, k as u64, ops, opts.clone(), every, version).unwrap();
        }
    }
    eprintln!("{total} primitives applied on {} real meshes", files.len());
    assert!(total > 1000);
}

#[test]
fn regression_jump_undo_after_recompression() {
    let mesh = generate::by_name("sphere", 4, 10346037747283621785).unwrap();
    let opts =
        EditOptions { map_interval: 19, recompress_threshold: Some(0.25), cross_check: true, ..Default::default() };
    run("sphere", &mesh, 10346037747283621785, 40, opts).unwrap();
}

#[test]
fn paper_method_matches_generic() {
    for name in ["torus_holes", "soup", "grid"] {
        let mesh = generate::by_name(name, 10, 7).unwrap();
        for version in [1, 2] {
            let opts =
                EditOptions { locate: sw::edit::Locate::Paper, recompress_threshold: Some(0.3), ..Default::default() };
            run_version(&format!("paper/{name}/v{version}"), &mesh, 99, 80, opts, version).unwrap();
        }
    }
}

#[test]
fn batches_match_sequential_deletes() {
    let mesh = generate::torus_with_holes(40, 20, 3, 2);
    let enc = compress(&mesh, &EncodeOptions::default()).unwrap();
    let mut rng = SplitMix64(5);
    for size in [1usize, 2, 4, 8, 16, 32] {
        let mut a = Session::open(&enc.bytes, EditOptions::default()).unwrap();
        let mut b = a.clone();
        let start = rng.below(700) as u32;
        // A region: consecutive ids are introduced near each other.
        let ops: Vec<EditOp> = (0..size as u32).map(|k| EditOp::DeleteVertex { v: start + 2 * k }).collect();
        let ra = a.apply_batch(&ops);
        let rb = b.apply_script(&ops);
        assert_eq!(ra.is_ok(), rb.is_ok(), "size {size}: {ra:?} vs {rb:?}");
        let ta = triangle_multiset(a.live_mesh().unwrap().triangles);
        let tb = triangle_multiset(b.live_mesh().unwrap().triangles);
        assert_eq!(ta, tb, "size {size}");
        // Every op of the batch is one undo step.
        for _ in 0..size {
            assert!(a.undo().unwrap());
        }
        assert_eq!(
            triangle_multiset(a.live_mesh().unwrap().triangles),
            triangle_multiset(decode_all(&enc.bytes).unwrap().mesh.triangles)
        );
    }
    // A failing op in a batch leaves the session untouched, byte for byte and with no undo step left,
    // whether the batch rolls back by undoing (deletes and moves) or from a copy (add-face), with
    // either locate method.
    let h = sw::Header::parse(&enc.bytes).unwrap();
    let to = (h.bbox_min[0], h.bbox_min[1], h.bbox_min[2]);
    let batches: Vec<Vec<EditOp>> = vec![
        vec![EditOp::DeleteVertex { v: 3 }, EditOp::DeleteVertex { v: 3 }],
        vec![
            EditOp::DeleteVertex { v: 3 },
            EditOp::MoveVertex { v: 9, to },
            EditOp::DeleteFace { v0: 0, v1: 0, v2: 1 },
        ],
        vec![
            EditOp::MoveVertex { v: 9, to },
            EditOp::DeleteVertex { v: 5 },
            EditOp::DeleteVertex { v: 6 },
            EditOp::DeleteVertex { v: u32::MAX },
        ],
        vec![EditOp::DeleteVertex { v: 3 }, EditOp::AddFace { v0: 1, v1: 2, v2: 300 }, EditOp::DeleteVertex { v: 3 }],
    ];
    for locate in [sw::edit::Locate::Jump, sw::edit::Locate::Paper] {
        for ops in &batches {
            let mut s = Session::open(&enc.bytes, EditOptions { locate, ..Default::default() }).unwrap();
            let before = s.bytes().to_vec();
            let err = s.apply_batch(ops).unwrap_err();
            assert!(err.to_string().starts_with(&format!("op {}", ops.len() - 1)), "{locate:?} {ops:?}: {err}");
            assert_eq!(s.bytes(), &before[..], "{locate:?} {ops:?}");
            assert!(!s.can_undo(), "{locate:?} {ops:?}");
        }
    }
}
