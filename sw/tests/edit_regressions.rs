//! Regressions found by the `edit` fuzz target (fuzz/fuzz_targets/edit.rs), one test per finding.

use sw::edit::script::ScriptError;
use sw::edit::{EditError, EditOp, EditOptions, Locate, Session};
use sw::{compress, generate, EncodeOptions};

/// `apply_batch` must fail at the same op, for the same reason, as `apply_script` ("same semantics").
///
/// Fuzz input (structured mode: sphere size 6 seed 1 with colours, status bits, 16-bit grid;
/// map_interval 121, Locate::Paper, recompress_threshold Some(0.14)), minimised by `cargo fuzz tmin`:
/// `0d 19 01 00 00 78 77 00 00 00 00 00 00 00 ff 00`, i.e. the ops
/// `[DeleteVertex(v: 0), DeleteVertex(v: 0), DeleteVertex(v: 63)]` on a 62-vertex mesh.
/// `apply_script` fails at op 1 (vertex 0 has no live face any more); `apply_batch` with the paper's
/// method runs the three as one shared delete-vertex window, maps every id of the run before locating
/// anything, and reports op 2 (VertexOutOfRange) instead.
#[test]
fn batch_reports_the_first_failing_op_like_a_script() {
    let mesh = generate::by_name("sphere", 6, 1).unwrap();
    let enc = compress(&mesh, &EncodeOptions::default()).unwrap();
    for locate in [Locate::Paper, Locate::Jump] {
        let opts = EditOptions { locate, cross_check: true, ..Default::default() };
        let s = Session::open(&enc.bytes, opts).unwrap();
        let out_of_range = s.vertex_count() + 1;
        let ops =
            [EditOp::DeleteVertex { v: 0 }, EditOp::DeleteVertex { v: 0 }, EditOp::DeleteVertex { v: out_of_range }];
        let (mut a, mut b) = (s.clone(), s.clone());
        let script = a.apply_script(&ops).unwrap_err();
        let batch = b.apply_batch(&ops).unwrap_err();
        let ScriptError::Op { index: si, reason: sr, .. } = &script else { panic!("{script:?}") };
        assert_eq!((*si, sr), (1, &EditError::NoLiveFace { v: 0 }), "{locate:?}: script");
        let ScriptError::Op { index: bi, reason: br, .. } = &batch else { panic!("{batch:?}") };
        assert_eq!((bi, br), (si, sr), "{locate:?}: apply_batch reports {batch} but apply_script {script}");
        // Both leave the session untouched.
        assert_eq!(a.bytes(), s.bytes());
        assert_eq!(b.bytes(), s.bytes());
    }
}
