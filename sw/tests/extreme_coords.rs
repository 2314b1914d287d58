//! Extreme coordinates (issue 11, item 2): every stream `sw::compress` writes decodes to finite
//! coordinates, in `sw::decode_all` and through an editing session (`Session::open(..).finalize()`,
//! also after moving a vertex to the far corner of the quantization box), whatever the magnitudes:
//! huge, tiny, subnormal, mixed signs, near `f64::MAX`. A box whose grid cannot be represented in
//! `f64` is refused at compress time with a clear error, and only then.

use proptest::prelude::*;
use sw::edit::{EditOptions, Session};
use sw::encode::EncodeError;
use sw::{compress, decode_all, EncodeOptions, Header, Mesh};

/// Whether the grid on the box of the mesh's referenced vertices (what the encoder keeps) is
/// representable, computed independently of the encoder: the extents must be finite and
/// `min + (2^bits - 1) * step` finite on every axis.
fn grid_fits(mesh: &Mesh, bits: u8) -> bool {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in mesh.triangles.iter().flatten().map(|&v| mesh.positions[v as usize]) {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    let ext: Vec<f64> = (0..3).map(|i| hi[i] - lo[i]).collect();
    if ext.iter().any(|e| !e.is_finite()) {
        return false;
    }
    let max_q = ((1u64 << bits) - 1) as f64;
    let step = ext.iter().fold(0.0f64, |m, &e| m.max(e)) / max_q;
    (0..3).all(|i| (lo[i] + max_q * step).is_finite())
}

fn all_finite(m: &Mesh) -> bool {
    m.positions.iter().flatten().all(|c| c.is_finite())
}

/// Compresses `mesh`; if the stream is written, checks that it decodes (directly and through an
/// editing session) to finite coordinates close to the input. Returns whether it was written.
fn check(mesh: &Mesh, bits: u8, status_bits: bool) -> Result<bool, TestCaseError> {
    let opts = EncodeOptions { quant_bits: bits, status_bits, ..Default::default() };
    let fits = grid_fits(mesh, bits);
    let enc = match compress(mesh, &opts) {
        Ok(enc) => enc,
        Err(e @ (EncodeError::ExtentOverflow { .. } | EncodeError::GridOverflow { .. })) => {
            let msg = e.to_string();
            prop_assert!(!fits, "refused a box that fits: {msg}");
            prop_assert!(msg.len() < 200 && !msg.contains('\n'), "{msg}");
            return Ok(false);
        }
        Err(e) => return Err(TestCaseError::fail(format!("unexpected error: {e}"))),
    };
    prop_assert!(fits, "wrote a stream on a box whose grid overflows");

    let dec = decode_all(&enc.bytes).map_err(|e| TestCaseError::fail(format!("decode: {e}")))?;
    prop_assert!(all_finite(&dec.mesh), "non-finite decoded position");
    let h = Header::parse(&enc.bytes).unwrap();
    let step = h.step();
    for (v, &id) in enc.index_map.iter().enumerate() {
        if id < 0 {
            continue;
        }
        let (a, b) = (mesh.positions[v], dec.mesh.positions[id as usize]);
        for i in 0..3 {
            // Half a step, plus the rounding of min + q * step, plus the subnormal step's own
            // rounding (times q; a step that underflows to 0 puts every vertex on the minimum).
            let max_q = ((1u64 << bits) - 1) as f64;
            let tol = 0.5 * step * (1.0 + 1e-9)
                + 4.0 * f64::EPSILON * (a[i].abs().max(b[i].abs()))
                + 2.0 * max_q * f64::from_bits(1);
            prop_assert!(
                (a[i] - b[i]).abs() <= tol || (a[i] - b[i]).abs() <= step,
                "vertex {v} axis {i}: {} decoded as {} (step {step:e})",
                a[i],
                b[i]
            );
        }
    }

    // An editing session reads it and writes a stream that decodes as well.
    let session =
        Session::open(&enc.bytes, EditOptions::default()).map_err(|e| TestCaseError::fail(format!("open: {e}")))?;
    let (bytes, _) = session.finalize().map_err(|e| TestCaseError::fail(format!("finalize: {e}")))?;
    let fin = decode_all(&bytes).map_err(|e| TestCaseError::fail(format!("decode finalized: {e}")))?;
    prop_assert!(all_finite(&fin.mesh));
    prop_assert_eq!(fin.mesh.triangles.len(), dec.mesh.triangles.len());

    // Moving a vertex to the far corner of the quantization box (the largest quantized value on
    // every axis, which the editor accepts) still decodes to finite coordinates.
    if h.vertex_count > 0 {
        let mut s = Session::open(&enc.bytes, EditOptions::default()).unwrap();
        let span = step * ((1u64 << h.quant_bits) - 1) as f64;
        let corner = [0, 1, 2].map(|i| h.bbox_min[i] + span);
        prop_assert!(corner.iter().all(|c| c.is_finite()));
        s.move_vertex(0, corner).map_err(|e| TestCaseError::fail(format!("move to {corner:?}: {e}")))?;
        let (bytes, _) = s.finalize().map_err(|e| TestCaseError::fail(format!("finalize after move: {e}")))?;
        let moved = decode_all(&bytes).map_err(|e| TestCaseError::fail(format!("decode after move: {e}")))?;
        prop_assert!(all_finite(&moved.mesh), "non-finite after moving to the corner");
    }
    Ok(true)
}

/// A coordinate from one of the extreme families.
fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        // Ordinary.
        -10.0f64..10.0,
        // Huge magnitudes, both signs.
        (1.0f64..1.8, 300i32..=308, any::<bool>()).prop_map(|(m, e, neg)| {
            let v = m * 10f64.powi(e);
            let v = if v.is_finite() { v } else { f64::MAX };
            if neg {
                -v
            } else {
                v
            }
        }),
        // Near f64::MAX, a few ulps below, both signs.
        (0u64..1000, any::<bool>()).prop_map(|(k, neg)| {
            let v = f64::from_bits(f64::MAX.to_bits() - k);
            if neg {
                -v
            } else {
                v
            }
        }),
        // Subnormals and the smallest normals.
        (1u64..1 << 20, any::<bool>()).prop_map(|(bits, neg)| {
            let v = f64::from_bits(bits);
            if neg {
                -v
            } else {
                v
            }
        }),
        Just(f64::MIN_POSITIVE),
        Just(-0.0),
        Just(0.0),
        Just(f64::MAX),
        Just(f64::MIN),
        // Anything finite.
        any::<f64>().prop_filter("finite", |v| v.is_finite()),
    ]
}

/// A tiny extent around a possibly huge offset: neighbours in the float grid.
fn tiny_extent_point(base: f64) -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(0u64..8).prop_map(move |d| {
        d.map(|k| {
            let b = base.to_bits();
            f64::from_bits(if base >= 0.0 { b + k } else { b.saturating_sub(k) })
        })
    })
}

fn mesh_from(positions: Vec<[f64; 3]>, tris: Vec<[usize; 3]>) -> Mesh {
    let n = positions.len();
    Mesh {
        positions,
        colors: None,
        triangles: tris
            .into_iter()
            .map(|t| t.map(|v| (v % n) as u32))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect(),
    }
}

fn extreme_mesh() -> impl Strategy<Value = Mesh> {
    let points = prop_oneof![
        prop::collection::vec(prop::array::uniform3(coordinate()), 3..10),
        (coordinate(), 3usize..10)
            .prop_flat_map(|(base, n)| prop::collection::vec(tiny_extent_point(base.clamp(-1e308, 1e308)), n)),
    ];
    (points, prop::collection::vec(prop::array::uniform3(0usize..100), 1..12))
        .prop_map(|(p, t)| mesh_from(p, t))
        .prop_filter("has a triangle", |m| !m.triangles.is_empty())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn every_written_stream_decodes_finite(mesh in extreme_mesh(), bits in prop_oneof![Just(16u8), 1u8..=16], status in any::<bool>()) {
        check(&mesh, bits, status)?;
    }
}

fn tri(p: [[f64; 3]; 3]) -> Mesh {
    Mesh { positions: p.to_vec(), colors: None, triangles: vec![[0, 1, 2]] }
}

#[test]
fn the_issue_case_is_refused_at_compress_time() {
    // printf 'v 9e307 0 0\nv -9e307 0 0\nv 0 1 0\nf 1 2 3\n': the x extent is 1.8e308.
    let m = tri([[9e307, 0.0, 0.0], [-9e307, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let e = compress(&m, &EncodeOptions::default()).unwrap_err();
    assert_eq!(e.to_string(), "the bounding box's extent overflows f64: on the x axis it spans -9e307 to 9e307");
    assert!(matches!(e, EncodeError::ExtentOverflow { axis: 0, .. }));
}

#[test]
fn boxes_near_the_limits() {
    // max = 1.7e308 with min = 0: the grid ends at 1.7e308, fine.
    let m = tri([[0.0, 0.0, 0.0], [1.7e308, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    for bits in 1..=16 {
        assert!(check(&m, bits, false).unwrap(), "bits {bits}");
    }
    // The same from -1.7e308 to 0, and spread over both signs.
    let m = tri([[-1.7e308, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert!(check(&m, 16, true).unwrap());
    let m = tri([[-8e307, -1.0, 0.0], [8e307, 1.0, 0.0], [0.0, 1.0, -8e307]]);
    assert!(check(&m, 16, false).unwrap());

    // A box whose own extents fit but whose grid does not: y sits at 1e308, and every axis spans
    // the x extent (1.7e308) from its minimum.
    let m = tri([[0.0, 1e308, 0.0], [1.7e308, 1e308, 0.0], [0.0, 1e308, 1.0]]);
    let e = compress(&m, &EncodeOptions::default()).unwrap_err();
    assert!(matches!(e, EncodeError::GridOverflow { axis: 1, .. }), "{e}");
    assert_eq!(
        e.to_string(),
        "the quantization grid overflows f64: on the y axis it would span 1.7e308 (the largest extent) from 1e308"
    );
    assert!(!check(&m, 16, false).unwrap());

    // Up to f64::MAX from 0: whatever the rounding of min + q * step gives, never a stream that
    // decodes to infinity.
    for max in [f64::MAX, f64::from_bits(f64::MAX.to_bits() - 1), 1.79e308] {
        let m = tri([[0.0, 0.0, 0.0], [max, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        for bits in 1..=16 {
            check(&m, bits, false).unwrap();
        }
    }
    // From -MAX to MAX: refused.
    let m = tri([[f64::MIN, 0.0, 0.0], [f64::MAX, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert!(matches!(compress(&m, &EncodeOptions::default()), Err(EncodeError::ExtentOverflow { .. })));
}

#[test]
fn tiny_and_subnormal_boxes() {
    let sub = f64::from_bits(1);
    for m in [
        // Subnormal extents: the step underflows to 0 and every vertex decodes to the box minimum.
        tri([[0.0, 0.0, 0.0], [sub, 0.0, 0.0], [0.0, 2.0 * sub, 0.0]]),
        tri([[-sub, sub, 0.0], [sub, -sub, 0.0], [0.0, 0.0, sub]]),
        // A zero extent.
        tri([[1e300, 1e300, 1e300]; 3]),
        // One ulp of extent at a huge offset.
        tri([[1e308, 0.0, 0.0], [f64::from_bits(1e308f64.to_bits() + 1), 0.0, 0.0], [1e308, 0.0, 0.0]]),
        tri([[f64::MIN_POSITIVE, 0.0, 0.0], [2.0 * f64::MIN_POSITIVE, 0.0, 0.0], [0.0, f64::MIN_POSITIVE, 0.0]]),
    ] {
        for bits in [1, 8, 16] {
            assert!(check(&m, bits, false).unwrap(), "{:?}", m.positions);
        }
    }
}

/// The strategy reaches both outcomes, written and refused, often enough to test each.
#[test]
fn the_strategy_reaches_both_outcomes() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut written, mut refused) = (0, 0);
    for _ in 0..600 {
        let mesh = extreme_mesh().new_tree(&mut runner).unwrap().current();
        match check(&mesh, 16, false) {
            Ok(true) => written += 1,
            Ok(false) => refused += 1,
            Err(e) => panic!("{e}"),
        }
    }
    println!("written {written}, refused {refused}");
    assert!(written >= 100 && refused >= 50, "written {written}, refused {refused}");
}
