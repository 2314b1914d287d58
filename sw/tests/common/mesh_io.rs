//! Small meshes and helpers shared by the `sw::io` tests: writer round trips, reading in-memory files,
//! gzip.

use std::io::Write;

use sw::io::{read_mesh_bytes, write_obj, write_ply, LoadedMesh, MeshIoError};
use sw::Mesh;

pub fn round_trip_ply(m: &Mesh) -> Mesh {
    let mut buf = Vec::new();
    write_ply(m, &mut buf).unwrap();
    let r = read_mesh_bytes("rt.ply", &buf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((r.faces_read, r.polygons_fanned, r.faces_skipped), (m.triangle_count(), 0, 0));
    r.mesh
}

pub fn round_trip_obj(m: &Mesh) -> Mesh {
    let mut buf = Vec::new();
    write_obj(m, &mut buf).unwrap();
    let r = read_mesh_bytes("rt.obj", &buf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.faces_read, m.triangle_count());
    r.mesh
}

pub fn sample_meshes() -> Vec<Mesh> {
    let tetra = Mesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        colors: None,
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    };
    // Coordinates that f32 cannot hold (so PLY switches to double), extremes, -0, an unused
    // vertex and a degenerate triangle.
    let awkward = Mesh {
        positions: vec![
            [0.1, -0.2, 1.0 / 3.0],
            [1e300, -1e-300, f64::MIN_POSITIVE],
            [-0.0, 123456789.12345679, f64::MAX],
            [5.0, 5.0, 5.0],
            [2.5, -7.25, 1e-7],
        ],
        colors: None,
        triangles: vec![[0, 1, 2], [2, 1, 0], [0, 0, 2], [4, 2, 0]],
    };
    let colored = Mesh { colors: Some(vec![[0, 0, 0], [255, 128, 1], [7, 254, 255], [10, 20, 30]]), ..tetra.clone() };
    // An f32-exact mesh with a grid of colours over all byte values.
    let n = 300;
    let grid = Mesh {
        positions: (0..n).map(|i| [i as f64 * 0.25, (i % 17) as f64, -(i as f64) * 0.5]).collect(),
        colors: Some((0..n).map(|i| [(i % 256) as u8, (255 - i % 256) as u8, (i * 7 % 256) as u8]).collect()),
        triangles: (0..n as u32 - 2).map(|i| [i, i + 1, i + 2]).collect(),
    };
    vec![Mesh::default(), tetra, awkward, colored, grid]
}

pub fn read(name: &str, text: &str) -> Result<LoadedMesh, MeshIoError> {
    read_mesh_bytes(name, text.as_bytes())
}

pub fn ok(name: &str, text: &str) -> LoadedMesh {
    read(name, text).unwrap_or_else(|e| panic!("{e}"))
}

pub fn err(name: &str, bytes: &[u8]) -> String {
    match read_mesh_bytes(name, bytes) {
        Ok(m) => panic!("{name}: expected an error, got {} v {} t", m.mesh.vertex_count(), m.mesh.triangle_count()),
        Err(e) => {
            let s = e.to_string();
            assert!(s.starts_with(&format!("{name}: ")), "{s}");
            s
        }
    }
}

pub const SQUARE_OFF: &str = "OFF\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n9 9 9\n4 0 1 2 3\n3 0 1 2\n2 0 1\n";

pub fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

pub fn ascii_ply(vertex_props: &str, vertices: &str, faces: &str, nv: usize, nf: usize) -> String {
    format!(
        "ply\nformat ascii 1.0\ncomment test\nelement vertex {nv}\n{vertex_props}element face {nf}\n\
         property list uchar int vertex_indices\nend_header\n{vertices}{faces}"
    )
}
