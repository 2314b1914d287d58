//! The editor's packed index on real meshes (../shared/meshes or $CDE_MESHES): the jump method, which
//! reads the location map's fine points and the REF side index (only the REFs before an entry's head
//! checkpoint are kept), finds exactly the faces the paper's method finds, for random vertices, before
//! and after add-face appends components (whose checkpoints move the head of entries left at END).
use sw::edit::{EditOp, EditOptions, Locate, Session};
use sw::{compress, EncodeOptions};

/// A small deterministic generator (splitmix64).
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[test]
fn jump_method_matches_the_paper_method_on_real_meshes() {
    let Some(files) = sw::corpus::meshes_or_skip("jump_method_matches_the_paper_method_on_real_meshes") else {
        return;
    };
    let wanted = ["bun_zipper", "horse", "turbineblade", "beetle", "elephant-with-holes", "cheese"];
    let mut done = 0;
    for path in files.iter().filter(|p| wanted.iter().any(|w| p.display().to_string().contains(w))) {
        let name = path.display().to_string();
        let loaded = sw::io::read_mesh_file(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let enc = compress(&loaded.mesh, &EncodeOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        // cross_check: every located target is located by both methods, and they must agree.
        let opts = EditOptions { locate: Locate::Jump, cross_check: true, ..Default::default() };
        let mut s = Session::open(&enc.bytes, opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let n = s.vertex_count() as u64;
        let mut rng = 20261218u64;
        let mut live = s.live_mesh().unwrap_or_else(|e| panic!("{name}: {e}")).triangles;
        for round in 0..2 {
            for _ in 0..300 {
                let v = (next(&mut rng) % n) as u32;
                match s.delete_vertex(v) {
                    Ok(()) => {
                        s.undo().unwrap_or_else(|e| panic!("{name}: undo: {e}"));
                    }
                    Err(sw::edit::EditError::NoLiveFace { .. }) => {}
                    Err(e) => panic!("{name}: delete-vertex {v} (round {round}): {e}"),
                }
            }
            // Append components on faces of the mesh's own vertices (the add-face of deleted faces),
            // so the entries left on the frontier at END gain later head checkpoints.
            // (A face the encoder dropped, degenerate or repeated, fails as a whole script: skipped.)
            let mut appended = 0;
            while appended < 20 && !live.is_empty() {
                let t = live.swap_remove((next(&mut rng) % live.len() as u64) as usize);
                let ops = [
                    EditOp::DeleteFace { v0: t[0], v1: t[1], v2: t[2] },
                    EditOp::AddFace { v0: t[0], v1: t[1], v2: t[2] },
                ];
                appended += s.apply_script(&ops).is_ok() as usize;
            }
            assert_eq!(appended, 20, "{name}: add-face");
        }
        done += 1;
    }
    assert!(done >= 3, "expected at least 3 of {wanted:?} in the mesh set, found {done}");
}
