//! Oracle tests: the half-edge editor against the generic indexed-mesh editor, op by op, on generated and
//! real (dirty) meshes.
use sw::edit::{generic::GenericEditor, halfedge::HalfEdgeEditor, EditError, EditOp};
use sw::generate::{self, SplitMix64};
use sw::verify::{canonical, triangle_multiset};
use sw::Mesh;

/// A random op: mostly valid ones picked from the oracle's live state, some invalid (as edit_oracle.rs).
fn random_op(g: &GenericEditor, rng: &mut SplitMix64, lo: [f64; 3], hi: [f64; 3]) -> EditOp {
    let nv = g.positions.len() as u64;
    let live: Vec<[u32; 3]> = g.live_triangles();
    let pick_face = |rng: &mut SplitMix64| live.get(rng.below(live.len().max(1) as u64) as usize).copied();
    let v = |rng: &mut SplitMix64| rng.below(nv + 2) as u32; // sometimes out of range
    match rng.below(13) {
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
        8 => match pick_face(rng) {
            // A live face again (DuplicateFace), or flipped (a new, inconsistently oriented face).
            Some(t) if rng.below(2) == 0 => EditOp::AddFace { v0: t[1], v1: t[2], v2: t[0] },
            Some(t) => EditOp::AddFace { v0: t[0], v1: t[2], v2: t[1] },
            None => EditOp::DeleteFace { v0: v(rng), v1: v(rng), v2: v(rng) },
        },
        9 => EditOp::DeleteFace { v0: v(rng), v1: v(rng), v2: v(rng) },
        _ => {
            let p = [0, 1, 2].map(|i| lo[i] + (hi[i] - lo[i]) * (rng.unit() * 1.2 - 0.1));
            EditOp::MoveVertex { v: v(rng), to: (p[0], p[1], p[2]) }
        }
    }
}

/// An order-independent fingerprint of a multiset of oriented triangles: count and a wrapping sum of a
/// 64-bit mix of each canonical triangle. Equal multisets give equal fingerprints.
fn fingerprint(tris: &[[u32; 3]]) -> (usize, u64) {
    let mut s = 0u64;
    for &t in tris {
        let c = canonical(t);
        let mut r = SplitMix64((c[0] as u64) << 42 ^ (c[1] as u64) << 21 ^ c[2] as u64 ^ 0x5eed);
        s = s.wrapping_add(r.next_u64());
    }
    (tris.len(), s)
}

fn bounds(mesh: &Mesh) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &mesh.positions {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    if mesh.positions.is_empty() {
        return ([0.0; 3], [1.0; 3]);
    }
    (lo, hi)
}

struct Check {
    /// Compare exact multisets every this many ops (fingerprints are compared after every op).
    exact_every: usize,
    /// Run the half-edge editor's structural validation every this many ops.
    validate_every: usize,
}

fn same_state(name: &str, g: &GenericEditor, h: &HalfEdgeEditor, exact: bool, validate: bool) -> Result<(), String> {
    let (a, b) = (g.live_triangles(), h.live_triangles());
    if fingerprint(&a) != fingerprint(&b)
        || (exact && triangle_multiset(a.iter().copied()) != triangle_multiset(b.iter().copied()))
    {
        return Err(format!("{name}: live triangles differ: generic {} half-edge {}", a.len(), b.len()));
    }
    if validate {
        h.validate().map_err(|e| format!("{name}: half-edge structure: {e}"))?;
    }
    Ok(())
}

/// Runs a random script on both editors, checking them after every op and every undo. Returns the number
/// of primitives that succeeded.
fn run(name: &str, mesh: &Mesh, seed: u64, ops: usize, c: &Check) -> Result<usize, String> {
    let (lo, hi) = bounds(mesh);
    let mut g = GenericEditor::new(mesh, (lo, hi));
    let mut h = HalfEdgeEditor::new(mesh, (lo, hi));
    let original = triangle_multiset(mesh.triangles.iter().copied());
    let half_edges = h.half_edges.len();
    same_state(&format!("{name} at open"), &g, &h, true, true)?;
    let mut rng = SplitMix64(seed);
    let mut applied = 0;
    for i in 0..ops {
        let op = random_op(&g, &mut rng, lo, hi);
        let a = g.apply(&op);
        let b = h.apply(&op);
        if a != b {
            return Err(format!("{name} op {i} {op:?}: generic {a:?} half-edge {b:?}"));
        }
        applied += a.is_ok() as usize;
        if let (EditOp::MoveVertex { v, .. }, Ok(())) = (op, &a) {
            let (p, q) = (g.positions[v as usize], h.positions[v as usize]);
            if (0..3).any(|k| (p[k] as f32) != q[k]) {
                return Err(format!("{name} op {i}: vertex {v} at {p:?} vs {q:?}"));
            }
        }
        same_state(&format!("{name} after op {i} {op:?}"), &g, &h, i % c.exact_every == 0, i % c.validate_every == 0)?;
    }
    same_state(&format!("{name} after the script"), &g, &h, true, true)?;
    let mut u = 0;
    loop {
        let (a, b) = (g.undo(), h.undo());
        if a != b {
            return Err(format!("{name}: undo {u}: generic {a} half-edge {b}"));
        }
        if !a {
            break;
        }
        same_state(&format!("{name} after undo {u}"), &g, &h, u % c.exact_every == 0, u % c.validate_every == 0)?;
        u += 1;
    }
    if triangle_multiset(h.live_triangles()) != original || h.half_edges.len() != half_edges {
        return Err(format!("{name}: undo of the whole script does not restore the original"));
    }
    h.validate().map_err(|e| format!("{name} after undoing everything: {e}"))?;
    for (v, (p, q)) in mesh.positions.iter().zip(&h.positions).enumerate() {
        if p.map(|x| x as f32) != *q {
            return Err(format!("{name}: vertex {v} not restored: {q:?}"));
        }
    }
    Ok(applied)
}

#[test]
fn halfedge_matches_generic_on_generated_meshes() {
    let c = Check { exact_every: 1, validate_every: 1 };
    let mut total = 0;
    for (k, name) in generate::GENERATORS.iter().enumerate() {
        for size in [2u32, 3, 6, 12, 20] {
            for seed in 0..4u64 {
                let mesh = generate::by_name(name, size, seed * 7 + k as u64).unwrap();
                total +=
                    run(&format!("{name}/{size}/{seed}"), &mesh, seed * 1000 + size as u64 * 31 + k as u64, 150, &c)
                        .unwrap();
            }
        }
    }
    eprintln!("{total} primitives applied");
    assert!(total > 5000);
}

#[test]
fn halfedge_matches_generic_on_long_scripts() {
    // Long scripts on small meshes reach states far from the input: most faces deleted and re-added,
    // many flipped and duplicated faces.
    let c = Check { exact_every: 1, validate_every: 1 };
    let mut total = 0;
    for (k, name) in generate::GENERATORS.iter().enumerate() {
        let mesh = generate::by_name(name, 4, k as u64).unwrap();
        total += run(&format!("{name}/4 long"), &mesh, 99 + k as u64, 1500, &c).unwrap();
    }
    assert!(total > 3000);
}

fn tri_mesh(n: u32, tris: &[[u32; 3]]) -> Mesh {
    Mesh {
        positions: (0..n).map(|i| [i as f64, (i * i % 7) as f64, 0.0]).collect(),
        colors: None,
        triangles: tris.to_vec(),
    }
}

#[test]
fn twins_follow_the_pairing_rule_on_dirty_edges() {
    // Edge 0-1 carries three faces: 0->1 twice (one a duplicate) and 1->0 once: nothing pairs.
    let mesh = tri_mesh(5, &[[0, 1, 2], [1, 0, 3], [0, 1, 4], [0, 1, 2]]);
    let mut h = HalfEdgeEditor::new(&mesh, ([-1.0; 3], [100.0; 3]));
    h.validate().unwrap();
    assert!(h.half_edges[0].twin().is_none() && h.half_edges[3].twin().is_none());
    // Delete one 0-1-2 copy and the 0-1-4 face: 0->1 (face 0 or 3) and 1->0 (face 1) now pair.
    h.apply(&EditOp::DeleteFace { v0: 1, v1: 2, v2: 0 }).unwrap();
    h.apply(&EditOp::DeleteFace { v0: 4, v1: 0, v2: 1 }).unwrap();
    h.validate().unwrap();
    let live01 = h.live_triangles();
    assert_eq!(live01.len(), 2);
    let f1_01 = h.face_edge[1]; // 1->0 of face 1
    assert!(h.half_edges[f1_01 as usize].twin().is_some());
    // Inconsistent orientation: two faces both 0->1 never pair.
    let mut h2 = HalfEdgeEditor::new(&tri_mesh(4, &[[0, 1, 2], [0, 1, 3]]), ([-1.0; 3], [100.0; 3]));
    assert!(h2.half_edges.iter().all(|e| e.twin().is_none()));
    assert_eq!(
        h2.apply(&EditOp::AddFace { v0: 1, v1: 2, v2: 0 }),
        Err(EditError::DuplicateFace { v0: 1, v1: 2, v2: 0 })
    );
    assert_eq!(
        h2.apply(&EditOp::AddFace { v0: 1, v1: 1, v2: 0 }),
        Err(EditError::RepeatedVertex { v0: 1, v1: 1, v2: 0 })
    );
    assert_eq!(h2.apply(&EditOp::DeleteVertex { v: 9 }), Err(EditError::VertexOutOfRange { v: 9, count: 4 }));
    assert_eq!(h2.apply(&EditOp::DeleteEdge { v0: 2, v1: 3 }), Err(EditError::NoSuchEdge { v0: 2, v1: 3 }));
    h2.apply(&EditOp::DeleteEdge { v0: 1, v1: 0 }).unwrap();
    assert_eq!(h2.apply(&EditOp::DeleteVertex { v: 0 }), Err(EditError::NoLiveFace { v: 0 }));
    assert!(h2.undo());
    assert_eq!(h2.live_triangles().len(), 2);
    h2.validate().unwrap();
}

#[test]
fn deleting_inside_a_fan_splits_it_and_undo_joins_it() {
    // A closed fan of 6 faces around vertex 0 (a hexagon), plus a degenerate face.
    let ring = [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5], [0, 5, 6], [0, 6, 1], [2, 2, 3]];
    let mut h = HalfEdgeEditor::new(&tri_mesh(7, &ring), ([-1.0; 3], [100.0; 3]));
    h.validate().unwrap();
    assert_eq!(h.multi_fan_vertices(), 2); // vertices 2 and 3: the degenerate face's own corners
    let before = h.data_bytes();
    h.apply(&EditOp::DeleteFace { v0: 0, v1: 1, v2: 2 }).unwrap(); // the closed fan opens: still one fan
    h.apply(&EditOp::DeleteFace { v0: 0, v1: 3, v2: 4 }).unwrap(); // now two fans at 0
    h.validate().unwrap();
    assert_eq!(h.multi_fan_vertices(), 3);
    h.apply(&EditOp::DeleteVertex { v: 2 }).unwrap(); // takes [0,2,3] and the degenerate [2,2,3]
    assert_eq!(h.live_triangles().len(), 3);
    h.validate().unwrap();
    while h.undo() {}
    h.validate().unwrap();
    assert_eq!(h.multi_fan_vertices(), 2);
    assert_eq!(triangle_multiset(h.live_triangles()), triangle_multiset(ring));
    assert!(h.data_bytes() >= before);
}

#[test]
fn halfedge_matches_generic_on_real_meshes() {
    let Some(files) = sw::corpus::meshes_or_skip("halfedge_matches_generic_on_real_meshes") else { return };
    let mut total = 0;
    let mut used = 0;
    for (k, path) in files.iter().enumerate() {
        // The big ones (> 100k triangles) are all > 2 MB on disk; do not spend time reading them.
        if std::fs::metadata(path).map(|m| m.len()).unwrap_or(0) > 2_000_000 {
            continue;
        }
        let mesh = sw::io::read_mesh_file(path).unwrap().mesh;
        if mesh.triangles.len() >= 100_000 {
            continue;
        }
        // Fingerprints after every op on all; exact multisets and structural validation as often as
        // the mesh size allows.
        let small = mesh.triangles.len() <= 5_000;
        let c = if small {
            Check { exact_every: 1, validate_every: 5 }
        } else {
            Check { exact_every: 25, validate_every: 75 }
        };
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let t0 = std::time::Instant::now();
        total += run(&name, &mesh, 1000 + k as u64, 300, &c).unwrap();
        used += 1;
        if std::env::var("ORACLE_TIME").is_ok() {
            eprintln!("{name}: {} triangles, {:.2} s", mesh.triangles.len(), t0.elapsed().as_secs_f64());
        }
    }
    eprintln!("{total} primitives applied on {used} real meshes");
    assert!(used >= 20, "only {used} real meshes under 100k triangles");
    assert!(total > 3000);
}
