//! The PLY writer.

use std::io::{self, Write};

use super::super::check_mesh_for_writing;
use crate::mesh::Mesh;

/// Writes `mesh` as binary little-endian PLY: `float x y z` (`double` if some coordinate is not
/// exactly representable as `f32`, so that nothing is lost), `uchar red green blue` when the mesh
/// has colours, and faces as `list uchar int vertex_indices`.
pub fn write_ply(mesh: &Mesh, out: &mut impl Write) -> io::Result<()> {
    check_mesh_for_writing(mesh)?;
    if mesh.positions.len() as u64 > i32::MAX as u64 + 1 {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "too many vertices for int PLY indices"));
    }
    let double = !mesh.positions.iter().flatten().all(|&c| f64::from(c as f32) == c);
    let coord = if double { "double" } else { "float" };
    let mut w = io::BufWriter::new(out);
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment written by cde-sw\nelement vertex {}\n\
         property {coord} x\nproperty {coord} y\nproperty {coord} z\n",
        mesh.positions.len()
    )?;
    if mesh.colors.is_some() {
        w.write_all(b"property uchar red\nproperty uchar green\nproperty uchar blue\n")?;
    }
    write!(w, "element face {}\nproperty list uchar int vertex_indices\nend_header\n", mesh.triangles.len())?;
    for (i, p) in mesh.positions.iter().enumerate() {
        for &c in p {
            if double {
                w.write_all(&c.to_le_bytes())?;
            } else {
                w.write_all(&(c as f32).to_le_bytes())?;
            }
        }
        if let Some(colors) = &mesh.colors {
            w.write_all(&colors[i])?;
        }
    }
    for t in &mesh.triangles {
        let mut rec = [3u8; 13];
        for (k, &v) in t.iter().enumerate() {
            rec[1 + 4 * k..5 + 4 * k].copy_from_slice(&(v as i32).to_le_bytes());
        }
        w.write_all(&rec)?;
    }
    w.flush()
}
