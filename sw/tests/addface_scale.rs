//! Add-face at scale (issue 11, item 7): the work of one add-face must not grow with the number of
//! components appended before it. Each appended component is a START(OLD, OLD, OLD) and three NULLs
//! after the indexed stream; a lookup that meets one (an explicit instance of a vertex, in the vertex
//! instance table) must resume at that component instead of decoding every appended component before
//! it. The bound is checked with the session's work counters (commands decoded), not with a clock.

use sw::edit::generic::GenericEditor;
use sw::edit::{EditError, EditOp, EditOptions, Locate, Session};
use sw::generate::{self, SplitMix64};
use sw::verify::triangle_multiset;
use sw::{compress, decode_all, EncodeOptions, Mesh};

fn random_adds(nv: u32, faces: &[[u32; 3]], n: usize, seed: u64) -> Vec<EditOp> {
    sw::edit::script::random_add_faces(nv, faces, n, seed)
}

fn stream_of(mesh: &Mesh) -> (Vec<u8>, Mesh) {
    let enc = compress(mesh, &EncodeOptions::default()).unwrap();
    let dec = decode_all(&enc.bytes).unwrap();
    (enc.bytes, dec.mesh)
}

/// Commands decoded and resumes per add-face, batch by batch, while appended components accumulate:
/// every batch stays within 1.5x of the first (plus a little slack). On the code before the fix every
/// lookup of an appended instance decoded all appended components before it, so the count grew with
/// the number appended: with jumps the second batch decoded 931 commands per add-face, the first 224.
#[test]
fn addface_work_stays_bounded_as_components_are_appended() {
    // About 20,000 vertices, so that a few thousand random faces give each vertex few instances (the
    // windows an instance needs are the legitimate growth).
    let mesh = generate::by_name("sphere", 100, 0).unwrap();
    let (bytes, dec) = stream_of(&mesh);
    let nv = dec.positions.len() as u32;
    for (locate, batches) in [(Locate::Jump, 8), (Locate::Paper, 4)] {
        const BATCH: usize = 400;
        let ops = random_adds(nv, &dec.triangles, BATCH * batches, 0xadd_face);
        let opts = EditOptions { locate, recompress_threshold: None, ..Default::default() };
        let mut s = Session::open(&bytes, opts).unwrap();
        let mut first = None;
        for (b, batch) in ops.chunks(BATCH).enumerate() {
            let (c0, r0) = (s.stats.commands_decoded, s.stats.resumes);
            for op in batch {
                s.apply(op).unwrap_or_else(|e| panic!("{locate:?} {op:?}: {e}"));
            }
            let commands = (s.stats.commands_decoded - c0) as f64 / BATCH as f64;
            let resumes = (s.stats.resumes - r0) as f64 / BATCH as f64;
            let (c1, r1) = *first.get_or_insert((commands, resumes));
            eprintln!("{locate:?}: batch {b} ({} appended before it): {commands:.1} commands decoded and {resumes:.2} resumes per add-face", b * BATCH);
            assert!(
                commands <= 1.5 * c1 + 8.0 && resumes <= 1.5 * r1 + 1.0,
                "{locate:?}: batch {b}, after {} appended components: {commands:.1} commands and {resumes:.2} resumes per add-face, the first batch {c1:.1} and {r1:.2}",
                b * BATCH
            );
        }
        assert_eq!(s.appended_components(), (BATCH * batches) as u64);
        // The stream still decodes (CRC included) and holds every added face.
        let live = s.live_mesh().unwrap();
        assert_eq!(live.triangles.len(), dec.triangles.len() + BATCH * batches);
    }
}

/// Lookups in the appended region agree with a session opened afresh on the same stream, which indexes
/// the appended components with ordinary location-map entries: the same ops give the same bytes.
#[test]
fn appended_region_lookups_match_a_reopened_session() {
    let mesh = generate::by_name("torus", 6, 3).unwrap();
    let (bytes, dec) = stream_of(&mesh);
    let nv = dec.positions.len() as u32;
    for locate in [Locate::Jump, Locate::Paper] {
        for (map_interval, jump_interval) in [(100, 25), (8, 2), (1, 0)] {
            let opts =
                EditOptions { locate, map_interval, jump_interval, recompress_threshold: None, cross_check: true };
            let mut s = Session::open(&bytes, opts.clone()).unwrap();
            // Many instances per vertex: 300 faces over few vertices.
            let adds = random_adds(nv, &dec.triangles, 300, 7 + map_interval as u64);
            for op in &adds {
                s.apply(op).unwrap();
            }
            let mut r = Session::open(s.bytes(), opts.clone()).unwrap();
            assert_eq!(r.bytes(), s.bytes());
            let mut rng = SplitMix64(99);
            for i in 0..120 {
                let op = match i % 4 {
                    0 => EditOp::DeleteVertex { v: rng.below(nv as u64) as u32 },
                    1 => match adds[rng.below(adds.len() as u64) as usize] {
                        EditOp::AddFace { v0, v1, v2 } => EditOp::DeleteFace { v0: v1, v1: v2, v2: v0 },
                        _ => unreachable!(),
                    },
                    2 => match adds[rng.below(adds.len() as u64) as usize] {
                        EditOp::AddFace { v0, v1, .. } => EditOp::DeleteEdge { v0: v1, v1: v0 },
                        _ => unreachable!(),
                    },
                    _ => adds[rng.below(adds.len() as u64) as usize],
                };
                let (a, b) = (s.apply(&op), r.apply(&op));
                assert_eq!(a, b, "{locate:?} k={map_interval}: op {i} {op:?}");
                assert_eq!(s.bytes(), r.bytes(), "{locate:?} k={map_interval}: op {i} {op:?}");
                if i % 10 == 9 {
                    assert_eq!(s.undo().unwrap(), r.undo().unwrap());
                    assert_eq!(s.bytes(), r.bytes(), "{locate:?} k={map_interval}: undo after op {i}");
                }
            }
        }
    }
}

/// Many appended components, then deletes, re-adds, undo and a rolled-back batch, against the plain
/// indexed-mesh editor.
#[test]
fn many_appended_components_match_the_generic_editor() {
    let mesh = generate::by_name("grid", 9, 5).unwrap();
    let (bytes, dec) = stream_of(&mesh);
    let nv = dec.positions.len() as u32;
    for locate in [Locate::Jump, Locate::Paper] {
        let opts =
            EditOptions { locate, map_interval: 12, jump_interval: 4, recompress_threshold: None, cross_check: true };
        let mut s = Session::open(&bytes, opts).unwrap();
        let h = *s.header();
        let span = h.step() * ((1u64 << h.quant_bits) - 1) as f64;
        let mut g = GenericEditor::new(&dec, (h.bbox_min, [0, 1, 2].map(|i| h.bbox_min[i] + span)));
        let adds = random_adds(nv, &dec.triangles, 400, 11);
        let mut rng = SplitMix64(5);
        let check = |s: &Session, g: &GenericEditor, what: &str| {
            let m = s.live_mesh().unwrap();
            assert_eq!(
                triangle_multiset(m.triangles.iter().copied()),
                triangle_multiset(g.live_triangles()),
                "{locate:?}: {what}"
            );
        };
        for (i, op) in adds.iter().enumerate() {
            assert_eq!(s.apply(op).is_ok(), g.apply(op).is_ok(), "{locate:?}: add {i}");
            // Now and then a delete around the faces added so far, or an undo.
            match rng.below(6) {
                0 => {
                    let v = rng.below(nv as u64) as u32;
                    let op = EditOp::DeleteVertex { v };
                    let (a, b) = (s.apply(&op), g.apply(&op));
                    assert_eq!(a.is_ok(), b.is_ok(), "{locate:?}: {op:?}: {a:?} vs {b:?}");
                }
                1 => {
                    let EditOp::AddFace { v0, v1, v2 } = adds[rng.below(i as u64 + 1) as usize] else { unreachable!() };
                    let op = EditOp::DeleteFace { v0: v2, v1: v0, v2: v1 };
                    let (a, b) = (s.apply(&op), g.apply(&op));
                    assert_eq!(a.is_ok(), b.is_ok(), "{locate:?}: {op:?}: {a:?} vs {b:?}");
                }
                2 => {
                    assert_eq!(s.undo().unwrap(), g.undo(), "{locate:?}: undo after add {i}");
                }
                _ => {}
            }
            if i % 50 == 49 {
                check(&s, &g, &format!("after add {i}"));
            }
        }
        // A face live again is a duplicate; a batch that ends in a failing op leaves everything as it was.
        let live = s.live_mesh().unwrap().triangles;
        let t = live[live.len() - 1];
        assert!(matches!(
            s.apply(&EditOp::AddFace { v0: t[1], v1: t[2], v2: t[0] }),
            Err(EditError::DuplicateFace { .. })
        ));
        let before = s.bytes().to_vec();
        let mut batch = random_adds(nv, &g.live_triangles(), 50, 12);
        batch.push(EditOp::AddFace { v0: t[0], v1: t[1], v2: t[2] });
        assert!(s.apply_batch(&batch).is_err());
        assert_eq!(s.bytes(), &before[..]);
        for op in &batch[..50] {
            assert_eq!(s.apply(op).is_ok(), g.apply(op).is_ok(), "{locate:?}: {op:?} after the rollback");
        }
        check(&s, &g, "after the rollback");
        // Undo everything: the original mesh.
        while s.undo().unwrap() {
            assert!(g.undo());
        }
        check(&s, &g, "after undoing everything");
        assert_eq!(
            triangle_multiset(s.live_mesh().unwrap().triangles.iter().copied()),
            triangle_multiset(dec.triangles.iter().copied())
        );
    }
}
