//! Tests of `sw::io`'s writers: round trips, the choice of PLY coordinate type, invalid meshes, and
//! writing by file extension.

use std::path::PathBuf;

use sw::io::{
    read_mesh_file, read_mesh_file_with, write_mesh_file, write_obj, write_ply, MeshFormat, MeshIoError, ReadLimits,
};
use sw::Mesh;

mod common;
use common::mesh_io::*;

#[test]
fn writers_round_trip() {
    for m in sample_meshes() {
        assert_eq!(round_trip_ply(&m), m);
        assert_eq!(round_trip_obj(&m), m);
    }
}

#[test]
fn ply_writer_uses_float_when_exact() {
    let meshes = sample_meshes();
    let mut buf = Vec::new();
    write_ply(&meshes[1], &mut buf).unwrap();
    let text = String::from_utf8_lossy(&buf);
    assert!(text.contains("property float x\n") && text.contains("property list uchar int vertex_indices\n"));
    assert!(text.starts_with("ply\nformat binary_little_endian 1.0\n"));
    buf.clear();
    write_ply(&meshes[2], &mut buf).unwrap();
    assert!(String::from_utf8_lossy(&buf).contains("property double x\n"));
}

#[test]
fn writers_reject_invalid_meshes() {
    let bad_index = Mesh { positions: vec![[0.0; 3]; 3], colors: None, triangles: vec![[0, 1, 3]] };
    let bad_colors = Mesh { colors: Some(vec![[0; 3]]), triangles: vec![], ..bad_index.clone() };
    let nan = Mesh { positions: vec![[f64::NAN, 0.0, 0.0]], colors: None, triangles: vec![] };
    for m in [bad_index, bad_colors, nan] {
        assert!(write_ply(&m, &mut Vec::new()).is_err());
        assert!(write_obj(&m, &mut Vec::new()).is_err());
    }
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("cde-sw-io-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn write_mesh_file_by_extension() {
    let tmp = TempDir::new("write");
    let meshes = sample_meshes();
    for (i, m) in meshes.iter().enumerate() {
        for ext in ["ply", "obj", "ply.gz", "OBJ.GZ"] {
            let path = tmp.0.join(format!("m{i}.{ext}"));
            write_mesh_file(m, &path).unwrap();
            // Twice: the second write replaces the first.
            write_mesh_file(m, &path).unwrap();
            // The empty mesh needs `allow_empty`.
            let r = read_mesh_file_with(&path, &ReadLimits { allow_empty: true, ..Default::default() }).unwrap();
            if m.triangles.is_empty() {
                let e = read_mesh_file(&path).unwrap_err();
                assert!(matches!(e, MeshIoError::Empty { .. }), "{e}");
            }
            assert_eq!(&r.mesh, m, "{}", path.display());
            assert_eq!(r.gzipped, ext.ends_with("gz") || ext.ends_with("GZ"));
            assert_eq!(r.format, if ext.starts_with("ply") { MeshFormat::Ply } else { MeshFormat::Obj });
        }
    }
    // No temporary files left behind.
    let names: Vec<String> =
        std::fs::read_dir(&tmp.0).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    assert_eq!(names.len(), meshes.len() * 4);

    let e = write_mesh_file(&meshes[1], &tmp.0.join("m.off")).unwrap_err();
    assert!(matches!(e, MeshIoError::Unsupported { .. }), "{e}");
    let e = write_mesh_file(&meshes[1], &tmp.0.join("no/such/dir/m.ply")).unwrap_err();
    assert!(matches!(e, MeshIoError::Io { .. }) && e.to_string().contains("m.ply"), "{e}");
    let e = read_mesh_file(&tmp.0.join("missing.ply")).unwrap_err();
    assert!(e.to_string().starts_with(&tmp.0.join("missing.ply").to_string_lossy().into_owned()), "{e}");
}
