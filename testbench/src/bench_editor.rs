//! One editor measured on its own (`cde bench-editor`, hidden; `cde report`'s Figure 7 runs it in a
//! process of its own, so that its peak resident memory is its own and a memory cap (`ulimit -v`) stops
//! only it): open time, counted data, peak resident memory and delete-vertex latency.

use anyhow::{anyhow, Result};
use std::path::Path;
use std::time::Instant;

use sw::edit::generic::GenericEditor;
use sw::edit::halfedge::HalfEdgeEditor;
use sw::edit::{EditOp, EditOptions, Session};
use sw::generate::SplitMix64;

use crate::files::{cannot, check_paths, load_mesh, read_stream, write_file};

/// Peak resident set size of this process (VmHWM), in bytes.
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn load_subdivided(input: &Path, levels: u32) -> Result<sw::Mesh> {
    let mut m = load_mesh(input, false)?.mesh;
    for _ in 0..levels {
        m = sw::mesh::subdivide_midpoint(&m);
    }
    Ok(m)
}

/// A stream written by [`prepare`].
pub struct Prepared {
    pub triangles: usize,
    pub vertices: usize,
    pub bytes: usize,
}

/// Writes the stream of `input` subdivided `levels` times (the CDE editor's input).
pub fn prepare(input: &Path, levels: u32, out: &Path) -> Result<Prepared> {
    check_paths(&[(Some(input), "the input")], &[(Some(out), "the --prepare output")], &[])?;
    let m = load_subdivided(input, levels)?;
    let enc = sw::compress(&m, &Default::default()).map_err(|e| anyhow!("cannot compress {}: {e}", input.display()))?;
    write_file(out, &enc.bytes)?;
    Ok(Prepared { triangles: enc.stats.triangles, vertices: enc.stats.vertices, bytes: enc.bytes.len() })
}

/// Times `ops` delete-vertex primitives on random vertices (each undone), returning latencies in µs.
fn time_ops(n_vertices: u32, ops: usize, seed: u64, mut apply: impl FnMut(&EditOp) -> bool) -> Vec<f64> {
    let mut r = SplitMix64(seed);
    let mut lat = Vec::with_capacity(ops);
    let mut tries = 0;
    while lat.len() < ops && tries < ops * 4 {
        tries += 1;
        let op = EditOp::DeleteVertex { v: r.below(n_vertices.max(1) as u64) as u32 };
        let t = Instant::now();
        if apply(&op) {
            lat.push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    lat.sort_by(f64::total_cmp);
    lat
}

/// Opens `input` with `editor` (`cde`: a stream; `adjacency` or `halfedge`: a mesh, subdivided `levels`
/// times) and times `ops` delete-vertex primitives on random vertices (`seed`), each undone. The JSON
/// keys are read by `cde report`.
pub fn bench(editor: &str, input: &Path, levels: u32, ops: usize, seed: u64) -> Result<serde_json::Value> {
    let t0 = Instant::now();
    let (triangles, vertices, data_bytes, lat, open_s) = match editor {
        "cde" => {
            let bytes = read_stream(input)?;
            let t = Instant::now();
            let mut s = Session::open(&bytes, EditOptions { recompress_threshold: None, ..Default::default() })
                .map_err(|e| cannot("read", input, e))?;
            drop(bytes);
            let open_s = t.elapsed().as_secs_f64();
            let h = *s.header();
            let data = s.bytes().len() + s.auxiliary_bytes();
            let lat = time_ops(h.vertex_count, ops, seed, |op| {
                let ok = s.apply(op).is_ok();
                if ok {
                    let _ = s.undo();
                }
                ok
            });
            (h.triangle_count as u64, h.vertex_count as u64, data, lat, open_s)
        }
        "adjacency" | "halfedge" => {
            let m = load_subdivided(input, levels)?;
            let (tri, ver) = (m.triangles.len() as u64, m.positions.len() as u64);
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for p in &m.positions {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
            let t = Instant::now();
            if editor == "adjacency" {
                let mut g = GenericEditor::new(&m, (lo, hi));
                drop(m);
                let open_s = t.elapsed().as_secs_f64();
                let data = g.data_bytes();
                let lat = time_ops(ver as u32, ops, seed, |op| {
                    let ok = g.apply(op).is_ok();
                    if ok {
                        g.undo();
                    }
                    ok
                });
                (tri, ver, data, lat, open_s)
            } else {
                let mut h = HalfEdgeEditor::new(&m, (lo, hi));
                drop(m);
                let open_s = t.elapsed().as_secs_f64();
                let data = h.data_bytes();
                let lat = time_ops(ver as u32, ops, seed, |op| {
                    let ok = h.apply(op).is_ok();
                    if ok {
                        h.undo();
                    }
                    ok
                });
                (tri, ver, data, lat, open_s)
            }
        }
        other => anyhow::bail!("unknown editor {other} (cde, adjacency, halfedge)"),
    };
    let q = |p: f64| if lat.is_empty() { 0.0 } else { lat[((lat.len() - 1) as f64 * p) as usize] };
    let mean = lat.iter().sum::<f64>() / lat.len().max(1) as f64;
    let o = serde_json::json!({
        "editor": editor,
        "triangles": triangles,
        "vertices": vertices,
        "data_bytes": data_bytes,
        "peak_rss_bytes": peak_rss_bytes(),
        "open_seconds": open_s,
        "ops": lat.len(),
        "mean_us": mean,
        "p50_us": q(0.5),
        "p99_us": q(0.99),
        "max_us": lat.last().copied().unwrap_or(0.0),
        "seconds": t0.elapsed().as_secs_f64(),
    });
    Ok(o)
}
