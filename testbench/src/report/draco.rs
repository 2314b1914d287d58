//! Draco as the report's peer for stream size: the Debian `draco_encoder` / `draco_decoder` tools on the
//! very mesh a cde stream decodes to (the same triangles, positions already on cde's 16-bit grid, colours
//! when the stream has them), positions quantized to 16 bits, at compression levels 7 (Draco's default)
//! and 10. Measured only when the tools are installed; the report says so otherwise.

use anyhow::{anyhow, bail, Context as _, Result};
use std::path::Path;
use std::process::Command;

use sw::Mesh;

/// Draco on one mesh.
#[derive(Clone, Debug)]
pub struct DracoRow {
    /// Encoded bytes at `-cl 7` and `-cl 10`, positions at `-qp 16`.
    pub bytes_cl7: u64,
    pub bytes_cl10: u64,
    /// `draco_decoder`'s own decode time of the cl 7 file (it prints whole milliseconds), best of 5, as
    /// M triangles/s.
    pub decode_mtri_per_s: f64,
    pub decode_ms: u64,
    /// Faces in Draco's decoded mesh (it drops faces that its own position deduplication makes
    /// degenerate: not lossless for connectivity where the input has coincident vertices).
    pub faces_back: u64,
}

/// The Draco version line, or None when the tools are not installed.
pub fn available() -> Option<String> {
    let ok = |tool: &str| Command::new(tool).arg("-h").output().is_ok();
    if !(ok("draco_encoder") && ok("draco_decoder")) {
        return None;
    }
    // Debian's package does not print a version; its package manager knows it.
    let v = Command::new("dpkg-query")
        .args(["-W", "-f", "${Version}", "draco"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    Some(match v {
        Some(v) if !v.is_empty() => format!("draco_encoder/draco_decoder (Debian draco {v})"),
        _ => "draco_encoder/draco_decoder".to_string(),
    })
}

/// The mesh as binary PLY with float32 positions (Draco's reader takes float32 or int32) and 8-bit
/// colours.
fn float_ply(mesh: &Mesh) -> Vec<u8> {
    let mut h = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by cde report for draco_encoder\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
        mesh.positions.len()
    );
    if mesh.colors.is_some() {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    h.push_str(&format!("element face {}\nproperty list uchar int vertex_indices\nend_header\n", mesh.triangles.len()));
    let mut b = h.into_bytes();
    for (i, p) in mesh.positions.iter().enumerate() {
        for c in p {
            b.extend_from_slice(&(*c as f32).to_le_bytes());
        }
        if let Some(cs) = &mesh.colors {
            b.extend_from_slice(&cs[i]);
        }
    }
    for t in &mesh.triangles {
        b.push(3);
        for v in t {
            b.extend_from_slice(&(*v as i32).to_le_bytes());
        }
    }
    b
}

fn run(cmd: &mut Command) -> Result<String> {
    let out = cmd.output().with_context(|| format!("cannot run {cmd:?}"))?;
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        bail!("{cmd:?} failed: {}", text.trim());
    }
    Ok(text)
}

/// The face count of a PLY header (to check Draco's round trip).
fn ply_faces(path: &Path) -> Result<u64> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let end = bytes.windows(10).position(|w| w == b"end_header").ok_or_else(|| anyhow!("no PLY header"))?;
    let head = String::from_utf8_lossy(&bytes[..end]);
    head.lines()
        .find_map(|l| l.strip_prefix("element face ").and_then(|n| n.trim().parse().ok()))
        .ok_or_else(|| anyhow!("no face element in {}", path.display()))
}

/// Draco on `mesh`, with its files in `tmp`.
pub fn measure(name: &str, mesh: &Mesh, tmp: &Path) -> Result<DracoRow> {
    let ply = tmp.join(format!("{name}.ply"));
    std::fs::write(&ply, float_ply(mesh)).with_context(|| format!("cannot write {}", ply.display()))?;
    let mut bytes = [0u64; 2];
    for (slot, cl) in bytes.iter_mut().zip(["7", "10"]) {
        let drc = tmp.join(format!("{name}.cl{cl}.drc"));
        run(Command::new("draco_encoder").arg("-i").arg(&ply).arg("-o").arg(&drc).args(["-qp", "16", "-cl", cl]))?;
        *slot = std::fs::metadata(&drc).with_context(|| format!("cannot stat {}", drc.display()))?.len();
    }
    let drc = tmp.join(format!("{name}.cl7.drc"));
    let back = tmp.join(format!("{name}.back.ply"));
    let mut best = u64::MAX;
    for _ in 0..5 {
        let text = run(Command::new("draco_decoder").arg("-i").arg(&drc).arg("-o").arg(&back))?;
        // "Decoded geometry saved to X (13 ms to decode)"
        let ms = text
            .rsplit_once(" ms to decode")
            .and_then(|(a, _)| a.rsplit_once('(').and_then(|(_, n)| n.trim().parse::<u64>().ok()))
            .ok_or_else(|| anyhow!("draco_decoder printed no decode time: {}", text.trim()))?;
        best = best.min(ms);
    }
    let faces = ply_faces(&back)?;
    if faces > mesh.triangles.len() as u64 || faces == 0 && !mesh.triangles.is_empty() {
        bail!("Draco's round trip of {name} has {faces} faces, not {}", mesh.triangles.len());
    }
    for f in [ply, back, tmp.join(format!("{name}.cl7.drc")), tmp.join(format!("{name}.cl10.drc"))] {
        let _ = std::fs::remove_file(f);
    }
    let tris = mesh.triangles.len() as f64;
    Ok(DracoRow {
        bytes_cl7: bytes[0],
        bytes_cl10: bytes[1],
        decode_ms: best,
        faces_back: faces,
        decode_mtri_per_s: if best == 0 { f64::INFINITY } else { tris / (best as f64 / 1000.0) / 1e6 },
    })
}
