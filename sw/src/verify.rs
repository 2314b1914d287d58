//! Independent round-trip check: the decoded triangles against the input mesh, as multisets with
//! orientation, and the decoded positions against the input within half a quantization step.

use crate::decode::Decoded;
use crate::encode::Encoded;
use crate::mesh::Mesh;
use std::collections::HashMap;

/// A triangle in canonical rotation (smallest index first), orientation kept.
pub fn canonical(t: [u32; 3]) -> [u32; 3] {
    let i = (0..3).min_by_key(|&i| t[i]).unwrap();
    [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
}

/// Multiset of oriented triangles.
pub fn triangle_multiset(tris: impl IntoIterator<Item = [u32; 3]>) -> HashMap<[u32; 3], u32> {
    let mut m = HashMap::new();
    for t in tris {
        *m.entry(canonical(t)).or_insert(0) += 1;
    }
    m
}

/// Checks a decode against the input it was compressed from. Returns a description of the first
/// difference.
pub fn check_round_trip(input: &Mesh, enc: &Encoded, dec: &Decoded, quant_bits: u8) -> Result<(), String> {
    // Expected: every non-degenerate input triangle, mapped to stream ids.
    let map = &enc.index_map;
    let mut expected = Vec::new();
    for t in &input.triangles {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        let m = t.map(|v| map[v as usize]);
        if m.iter().any(|&x| x < 0) {
            return Err(format!("triangle {t:?} uses a vertex the index map dropped"));
        }
        expected.push(m.map(|x| x as u32));
    }
    let want = triangle_multiset(expected);
    let got = triangle_multiset(dec.mesh.triangles.iter().copied());
    if want != got {
        let missing = want.iter().find(|(k, v)| got.get(*k) != Some(v));
        let extra = got.iter().find(|(k, v)| want.get(*k) != Some(v));
        return Err(format!(
            "triangle multisets differ: {} expected, {} decoded; first missing {:?}, first extra {:?}",
            want.values().sum::<u32>(),
            got.values().sum::<u32>(),
            missing,
            extra
        ));
    }
    // Exactly one output vertex per referenced input vertex.
    let kept = map.iter().filter(|&&x| x >= 0).count();
    if kept != dec.mesh.positions.len() {
        return Err(format!("{} kept vertices but {} decoded", kept, dec.mesh.positions.len()));
    }
    let mut used = vec![false; dec.mesh.positions.len()];
    for t in &dec.mesh.triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let isolated = dec.stats.isolated as usize;
    if let Some(v) = used[..used.len() - isolated].iter().position(|u| !u) {
        return Err(format!("decoded vertex {v} is used by no triangle and is not isolated"));
    }
    // Positions within half a step (plus a rounding allowance far below the step).
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (v, p) in input.positions.iter().enumerate() {
        if map[v] >= 0 {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
    }
    let ext = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    let step = ext / ((1u64 << quant_bits) - 1) as f64;
    let tol = step / 2.0 + ext * 1e-12;
    for (v, p) in input.positions.iter().enumerate() {
        if map[v] < 0 {
            continue;
        }
        let q = dec.mesh.positions[map[v] as usize];
        for i in 0..3 {
            if (p[i] - q[i]).abs() > tol {
                return Err(format!("vertex {v} axis {i}: input {} decoded {} (tolerance {tol})", p[i], q[i]));
            }
        }
    }
    Ok(())
}
