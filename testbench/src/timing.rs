//! In-process decode timing for `cde stats --timing`: the golden decoder's connectivity decode (its
//! whole-stream loop `Decoder::run_with`, every face command's triangle collected into a preallocated
//! Vec, as the criterion bench `sw/benches/codec.rs` measures it) and, as its peer in the same run, meshoptimizer's index
//! codec (`meshopt::decode_index_buffer`) on the same triangles, vertex-cache then vertex-fetch
//! optimised as meshoptimizer's users feed it. Each is the best of `runs` timed runs, so a time slice
//! lost to another process does not count against either. The JSON keys are a public interface.

use serde::Serialize;
use std::hint::black_box;
use std::time::{Duration, Instant};

use sw::{Decoder, Opcode};

/// What `--timing` adds to `cde stats --json`.
#[derive(Clone, Debug, Serialize)]
pub struct DecodeTiming {
    /// Connectivity decode of the stream, M triangles/s (best run).
    pub decode_mtri_per_s: f64,
    /// meshoptimizer's index decoder on the same triangles, M triangles/s (best run, same process).
    pub peer_meshopt_decode_mtri_per_s: f64,
    /// decode_mtri_per_s / peer_meshopt_decode_mtri_per_s.
    pub decode_vs_meshopt: f64,
    /// The meshopt index buffer's size, for the bits it spends against the stream's connectivity.
    pub peer_meshopt_bytes: u64,
    pub peer_meshopt_bits_per_triangle: f64,
    /// Timed runs of each (the best counts).
    pub timing_runs: u32,
    /// Triangles decoded per run (face commands, deleted ones included).
    pub timing_triangles: u64,
}

/// Errors of the timing run: the stream decodes (the caller decoded it once already) but the peer may
/// refuse the triangles.
#[derive(Debug, thiserror::Error)]
pub enum TimingError {
    #[error(transparent)]
    Header(#[from] sw::FormatError),
    #[error(transparent)]
    Command(#[from] sw::format::CommandError),
    #[error("meshoptimizer's index codec refused the triangles: {0}")]
    Meshopt(String),
}

/// One connectivity decode: the step loop, triangles into a Vec sized from the decoder's own count.
fn decode_connectivity(bytes: &[u8], triangles: usize) -> Result<Vec<[u32; 3]>, TimingError> {
    let mut d = Decoder::new(bytes)?;
    let mut out = Vec::with_capacity(triangles);
    d.run_with(|op, v, _| {
        if op != Opcode::Null {
            out.push(v)
        }
    })?;
    Ok(out)
}

fn best_of<T>(runs: u32, mut f: impl FnMut() -> T) -> Duration {
    let mut best = Duration::MAX;
    for _ in 0..runs {
        let t = Instant::now();
        black_box(f());
        best = best.min(t.elapsed());
    }
    best
}

fn mtri_per_s(triangles: u64, d: Duration) -> f64 {
    triangles as f64 / d.as_secs_f64().max(1e-9) / 1e6
}

/// Times the stream's connectivity decode and meshoptimizer's on the same triangles, `runs` times each
/// (at least 1). `positions` are the decoded vertices (for meshopt's vertex-fetch ordering); the
/// triangles come from the first decode itself, so both codecs see exactly the same faces.
pub fn measure(bytes: &[u8], positions: &[[f64; 3]], runs: u32) -> Result<DecodeTiming, TimingError> {
    let runs = runs.max(1);
    let first = decode_connectivity(bytes, 0)?;
    let n = first.len();
    // Degenerate faces cannot come out of a valid stream, but the peer's optimisers assume none.
    let flat: Vec<u32> = first.iter().flatten().copied().collect();
    let nv = positions.len().max(flat.iter().map(|&i| i as usize + 1).max().unwrap_or(0));
    let mut idx = meshopt::optimize_vertex_cache(&flat, nv);
    let mut pos: Vec<[f32; 3]> = (0..nv).map(|i| positions.get(i).map_or([0.0; 3], |p| p.map(|c| c as f32))).collect();
    let used = meshopt::optimize_vertex_fetch_in_place(&mut idx, &mut pos);
    let encoded = meshopt::encode_index_buffer(&idx, used).map_err(|e| TimingError::Meshopt(e.to_string()))?;
    let back: Vec<u32> =
        meshopt::decode_index_buffer(&encoded, idx.len()).map_err(|e| TimingError::Meshopt(e.to_string()))?;
    // The codec may rotate a triangle's corners (winding kept): compare each at its smallest corner.
    let canon = |t: &[u32]| {
        let r = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
        [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
    };
    if back.len() != idx.len() || back.chunks(3).zip(idx.chunks(3)).any(|(a, b)| canon(a) != canon(b)) {
        return Err(TimingError::Meshopt("its decode does not give back the encoded triangles".into()));
    }
    drop(first);

    let ours = best_of(runs, || decode_connectivity(bytes, n).map(|v| v.len()).unwrap_or(0));
    let peer = best_of(runs, || meshopt::decode_index_buffer::<u32>(&encoded, idx.len()).map(|v| v.len()).unwrap_or(0));
    let t = n as u64;
    let (a, b) = (mtri_per_s(t, ours), mtri_per_s(t, peer));
    Ok(DecodeTiming {
        decode_mtri_per_s: a,
        peer_meshopt_decode_mtri_per_s: b,
        decode_vs_meshopt: if b > 0.0 { a / b } else { 0.0 },
        peer_meshopt_bytes: encoded.len() as u64,
        peer_meshopt_bits_per_triangle: if t == 0 { 0.0 } else { encoded.len() as f64 * 8.0 / t as f64 },
        timing_runs: runs,
        timing_triangles: t,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measures_both_codecs_on_the_same_triangles() {
        let mesh = sw::generate::torus(12, 9);
        let enc = sw::compress(&mesh, &sw::EncodeOptions::default()).unwrap();
        let dec = sw::decode_all(&enc.bytes).unwrap();
        let t = measure(&enc.bytes, &dec.mesh.positions, 2).unwrap();
        assert_eq!(t.timing_triangles, dec.stats.triangles);
        assert!(t.decode_mtri_per_s > 0.0 && t.peer_meshopt_decode_mtri_per_s > 0.0);
        assert!(t.peer_meshopt_bytes > 0);
        assert_eq!(t.timing_runs, 2);
    }

    #[test]
    fn a_broken_stream_is_an_error_not_a_panic() {
        let mesh = sw::generate::torus(5, 5);
        let mut bytes = sw::compress(&mesh, &sw::EncodeOptions::default()).unwrap().bytes;
        let n = bytes.len();
        bytes.truncate(n - 3);
        assert!(measure(&bytes, &[], 1).is_err());
    }
}
