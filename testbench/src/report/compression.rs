//! The report's sections 1 and 2: each mesh's characteristics (the paper's Table 1) and its
//! compression, with the meshoptimizer index codec measured beside it on the same triangles.

use anyhow::{anyhow, Result};
use std::time::Instant;

use sw::mesh::Characteristics;
use sw::Mesh;

use crate::progress::with_spinner;

/// One mesh compressed, decoded and measured.
pub struct Compressed {
    pub name: String,
    /// Counted on the stream's mesh (degenerate faces and unreferenced vertices dropped).
    pub characteristics: Characteristics,
    pub row: CompressionRow,
    /// The stream (default options) and the mesh it decodes to.
    pub stream: Vec<u8>,
    pub decoded: Mesh,
}

/// One row of the compression table.
pub struct CompressionRow {
    pub bits_per_triangle: f64,
    pub stream_bytes: usize,
    pub encode_mtri_per_s: f64,
    pub decode_mtri_per_s: f64,
    pub max_frontier: usize,
    pub meshopt_bits_per_triangle: f64,
    pub meshopt_decode_mtri_per_s: f64,
    /// Version 1 vertex-array bytes per vertex.
    pub position_bytes_per_vertex: f64,
    /// The same mesh as a format version 2 stream: bytes, vertex-section bytes per vertex, and its
    /// `decode_all` (best of 3), whose mesh is checked equal to version 1's.
    pub v2_bytes: usize,
    pub v2_position_bytes_per_vertex: f64,
    pub v2_encode_mtri_per_s: f64,
    pub v2_decode_mtri_per_s: f64,
    /// Draco on the decoded mesh, when installed.
    pub draco: Option<super::draco::DracoRow>,
    /// Connectivity decode of the version 1 stream against meshoptimizer's index codec on the same
    /// triangles, as `cde stats --timing` measures them (best of 5 each).
    pub connectivity: crate::timing::DecodeTiming,
}

/// The best time of `n` runs of `f` in seconds, and the last result.
pub fn best_of<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..n {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    (best, last.expect("n >= 1"))
}

/// Compresses `mesh` (best of 3), decodes it (best of 3) and runs the meshopt peer (best of 5).
pub fn measure(name: &str, mesh: &Mesh) -> Result<Compressed> {
    let v1 = sw::EncodeOptions { format_version: 1, ..Default::default() };
    let (te, enc) = with_spinner(format!("compressing {name}"), || best_of(3, || sw::compress(mesh, &v1)));
    let enc = enc.map_err(|e| anyhow!("cannot compress {name}: {e}"))?;
    let (td, dec) = with_spinner(format!("decoding {name}"), || best_of(3, || sw::decode_all(&enc.bytes)));
    let dec = dec.map_err(|e| anyhow!("cannot decode {name}: {e}"))?;
    let (mo_bytes, tm) = meshopt_peer(name, &dec.mesh)?;
    let v2 = sw::EncodeOptions { format_version: 2, ..Default::default() };
    let (te2, enc2) =
        with_spinner(format!("compressing {name} (format version 2)"), || best_of(3, || sw::compress(mesh, &v2)));
    let enc2 = enc2.map_err(|e| anyhow!("cannot compress {name} in version 2: {e}"))?;
    let (td2, dec2) =
        with_spinner(format!("decoding {name} (format version 2)"), || best_of(3, || sw::decode_all(&enc2.bytes)));
    let dec2 = dec2.map_err(|e| anyhow!("cannot decode {name} in version 2: {e}"))?;
    if dec2.mesh != dec.mesh || dec2.faces != dec.faces {
        anyhow::bail!("{name}: the version 2 stream decodes differently from version 1");
    }
    let per_vertex = |b: &[u8]| {
        let h = sw::Header::parse(b).expect("the encoder's own stream");
        h.vertex_array_bytes() as f64 / (h.vertex_count.max(1)) as f64
    };
    let connectivity = with_spinner(format!("timing {name}'s connectivity decode"), || {
        crate::timing::measure(&enc.bytes, &dec.mesh.positions, 5)
    })
    .map_err(|e| anyhow!("cannot time {name}'s decode: {e}"))?;
    let tris = enc.stats.triangles as f64;
    let row = CompressionRow {
        bits_per_triangle: enc.stats.connectivity_bits as f64 / tris,
        stream_bytes: enc.bytes.len(),
        encode_mtri_per_s: tris / te / 1e6,
        decode_mtri_per_s: tris / td / 1e6,
        max_frontier: enc.stats.max_frontier,
        meshopt_bits_per_triangle: mo_bytes as f64 * 8.0 / tris,
        meshopt_decode_mtri_per_s: tris / tm / 1e6,
        position_bytes_per_vertex: per_vertex(&enc.bytes),
        v2_bytes: enc2.bytes.len(),
        v2_position_bytes_per_vertex: per_vertex(&enc2.bytes),
        v2_encode_mtri_per_s: tris / te2 / 1e6,
        v2_decode_mtri_per_s: tris / td2 / 1e6,
        draco: None,
        connectivity,
    };
    let characteristics = sw::mesh::characteristics(&dec.mesh);
    Ok(Compressed { name: name.to_string(), characteristics, row, stream: enc.bytes, decoded: dec.mesh })
}

/// meshopt on the same triangles, optimised as its authors recommend: (encoded bytes, best decode
/// time of 5 in seconds). The round trip is checked.
fn meshopt_peer(name: &str, mesh: &Mesh) -> Result<(usize, f64)> {
    let flat: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
    let mut idx = meshopt::optimize_vertex_cache(&flat, mesh.positions.len());
    let mut pos: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
    let used = meshopt::optimize_vertex_fetch_in_place(&mut idx, &mut pos);
    let mo = meshopt::encode_index_buffer(&idx, used).map_err(|e| anyhow!("meshopt: {e:?}"))?;
    let (tm, back) = best_of(5, || meshopt::decode_index_buffer::<u32>(&mo, idx.len()));
    let back = back.map_err(|e| anyhow!("meshopt: {e:?}"))?;
    // The codec may rotate a triangle's corners (orientation is kept).
    let rot = |t: &[u32]| {
        let i = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
        [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
    };
    if back.len() != idx.len() || back.chunks(3).zip(idx.chunks(3)).any(|(a, b)| rot(a) != rot(b)) {
        anyhow::bail!("meshopt round trip differs on {name}");
    }
    Ok((mo.len(), tm))
}
