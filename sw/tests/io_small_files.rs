//! Tests of `sw::io` on small files in each format: OFF variants, face index errors, OBJ and PLY features.

use sw::io::{read_mesh_bytes, MeshFormat};
use sw::Mesh;

mod common;
use common::mesh_io::*;

#[test]
fn off_variants() {
    let m = ok("sq.off", SQUARE_OFF);
    assert_eq!(m.format, MeshFormat::Off);
    assert_eq!((m.faces_read, m.faces_skipped, m.polygons_fanned), (3, 1, 1));
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
    assert_eq!(m.mesh.vertex_count(), 5);

    // Counts on the keyword line, comments everywhere, no edge count, face colours, CRLF.
    let m = ok("a.off", "# c\nOFF 3 1 # counts\r\n0 0 0 # v0\r\n1 0 0\r\n# between\n0 1 0\r\n3 0 1 2 255 0 0\r\n");
    assert_eq!((m.mesh.vertex_count(), m.mesh.triangles.clone()), (3, vec![[0, 1, 2]]));
    // Counts alone on a line after the keyword, with blank lines.
    assert_eq!(ok("a.off", "OFF\n\n3 1 0\n\n0 0 0\n1 0 0\n0 1 0\n\n3 2 1 0\n").mesh.triangles, vec![[2, 1, 0]]);
    // No keyword at all.
    assert_eq!(ok("a.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").mesh.vertex_count(), 3);
    // COFF with integer and float colours; NOFF with normals.
    let m = ok("c.off", "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 128 0 255\n0 1 0 1 2 3\n3 0 1 2\n");
    assert_eq!(m.mesh.colors, Some(vec![[255, 0, 0], [0, 128, 0], [1, 2, 3]]));
    let m = ok("c.off", "COFF\n2 0 0\n0 0 0 1.0 0.5 0 1\n1 0 0 0 0 1e0\n");
    assert_eq!(m.mesh.colors, Some(vec![[255, 128, 0], [0, 0, 255]]));
    assert_eq!(ok("c.off", "COFF\n2 0 0\n0 0 0 1 2 3\n1 0 0\n").mesh.colors, None);
    let m = ok("n.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n");
    assert_eq!(m.mesh.positions[2], [0.0, 1.0, 0.0]);
    assert_eq!(m.mesh.colors, None);
    // Comments after the faces are fine; anything else there is an error.
    assert_eq!(ok("a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# end\n\n").faces_read, 1);
    assert!(err("a.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# end\n1 2 3 garbage\n")
        .contains("line 8: unexpected \"1\" after the last face"));

    assert!(err("x.off", b"4OFF\n1 0 0\n0 0 0 0\n").contains("unsupported"));
    assert!(err("x.off", b"OFF BINARY\n").contains("unsupported"));
    assert!(err("x.off", b"PLY\n3 1 0\n").contains("OFF header"));
}

#[test]
fn face_index_errors_name_the_face() {
    let off = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 7\n";
    assert_eq!(err("bad.off", off.as_bytes()), "bad.off: face 1 refers to vertex 7 but there are 4 vertices");
    assert_eq!(
        err("bad.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
        "bad.off: face 0 refers to vertex -1 but there are 3 vertices"
    );
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
               element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 3 1\n";
    assert_eq!(err("horse.ply", ply.as_bytes()), "horse.ply: face 1 refers to vertex 3 but there are 3 vertices");
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n";
    assert_eq!(err("m.obj", obj.as_bytes()), "m.obj: face 1 refers to vertex 4 but there are 3 vertices");
    assert_eq!(
        err("m.obj", b"v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n"),
        "m.obj: face 0 refers to vertex -3 but there are 2 vertices"
    );
    assert!(err("m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n").contains("index 0"));
}

#[test]
fn obj_features() {
    // vt/vn forms, negative indices, a forward reference, a polygon, a 2-corner face, comments,
    // groups and materials (ignored), and a `w` coordinate (ignored).
    let text = "# test\nmtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0 1.0\nv 1 1 0\nvt 0 0\nvn 0 0 1\n\
                g a\nusemtl m\nf 1/1/1 2/1/1 3/1/1\ng b\nf -3//1 -1//1 4//1 # late\nf 1/1 2/1\n\
                v 0 1 0\nf 1 2 3 4 \r\nl 1 2\n";
    let m = ok("t.obj", text);
    assert_eq!(m.format, MeshFormat::Obj);
    assert_eq!(m.mesh.vertex_count(), 4);
    assert_eq!((m.faces_read, m.faces_skipped, m.polygons_fanned), (4, 1, 1));
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.mesh.colors, None);
    // Colours: 0..1 floats, or 0..255 when a value exceeds 1; none unless every vertex has one.
    let m = ok("c.obj", "v 0 0 0 1 0 0.5\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n");
    assert_eq!(m.mesh.colors, Some(vec![[255, 0, 128], [0, 255, 0], [0, 0, 255]]));
    let m = ok("c.obj", "v 0 0 0 255 0 128\nv 1 0 0 0 2 0\nf 1 2 1\n");
    assert_eq!(m.mesh.colors, Some(vec![[255, 0, 128], [0, 2, 0]]));
    assert_eq!(ok("c.obj", "v 0 0 0 1 0 0\nv 1 0 0\n").mesh.colors, None);
    // Full f64 precision (tobj would give f32).
    assert_eq!(ok("p.obj", "v 0.1 0.2 0.30000000000000004\n").mesh.positions[0], [0.1, 0.2, 0.30000000000000004]);
    // Latin-1 bytes in a comment or group name are fine.
    let m = read_mesh_bytes("l.obj", b"# caf\xe9\ng \xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert_eq!(m.mesh.triangle_count(), 1);
    // An empty file is an empty mesh.
    assert_eq!(ok("e.obj", "").mesh, Mesh::default());

    assert!(err("m.obj", b"v 0 0\n").contains("line 1"));
    assert!(err("m.obj", b"v 0 0 zero\n").contains("line 1"));
    assert!(err("m.obj", b"v 0 0 0\nf 1 a 1\n").contains("line 2"));
    assert!(err("m.obj", b"v 0 0 nan\n").contains("non-finite"));
    assert!(err("m.obj", b"v 0 0 0\nf 1 1 99999999999999999999\n").contains("bad corner"));
    assert!(err("m.obj", b"v 0 0 0\nf 1 1 9999999999\n").contains("refers to vertex 9999999999"));
}

#[test]
fn ply_features() {
    let xyz = "property float x\nproperty float y\nproperty float z\n";
    // Float colours, extra properties, and an element before the vertices.
    let text = "ply\nformat ascii 1.0\nelement camera 1\nproperty float view_px\nproperty list uchar float k\n\
                element vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty float confidence\n\
                property float red\nproperty float green\nproperty float blue\n\
                element face 3\nproperty uchar flags\nproperty list uchar uint vertex_index\nproperty float q\n\
                element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n\
                7.5 2 1 2\n0.1 0 0 0.5 1 0 0.5\n1 0 0 0.5 0 1 0\n1 1 0 0.5 0 0 1\n0 1 0 0.5 0.2 0.2 0.2\n\
                1 4 0 1 2 3 9\n0 2 0 1 0\n0 3 3 2 1 0\n0 1\n";
    let m = ok("f.ply", text);
    assert_eq!(m.format, MeshFormat::Ply);
    assert_eq!(m.mesh.positions[0], [0.1, 0.0, 0.0]);
    assert_eq!(m.mesh.colors, Some(vec![[255, 0, 128], [0, 255, 0], [0, 0, 255], [51, 51, 51]]));
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]]);
    assert_eq!((m.faces_read, m.faces_skipped, m.polygons_fanned), (3, 1, 1));

    // CRLF line ends and no face element (a point cloud).
    let m = ok("p.ply", "ply\r\nformat ascii 1.0\r\nelement vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nend_header\r\n1 2 3\r\n4 5 6\r\n");
    assert_eq!((m.mesh.vertex_count(), m.mesh.triangle_count()), (2, 0));
    // Last record without a newline.
    assert_eq!(ok("n.ply", &ascii_ply(xyz, "0 0 0\n1 0 0\n0 1 0\n", "3 0 1 2", 3, 1)).mesh.triangle_count(), 1);

    // Big endian, written by hand: double coordinates, short list counts, ushort indices.
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n\
                  property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list short ushort vertex_indices\nend_header\n".to_vec();
    for (i, p) in [[0.1, 0.2, 0.3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]].iter().enumerate() {
        for c in p {
            b.extend_from_slice(&f64::to_be_bytes(*c));
        }
        b.extend_from_slice(&[i as u8, 2 * i as u8, 255]);
    }
    b.extend_from_slice(&3i16.to_be_bytes());
    for v in [2u16, 1, 0] {
        b.extend_from_slice(&v.to_be_bytes());
    }
    let m = read_mesh_bytes("be.ply", &b).unwrap();
    assert_eq!(m.mesh.positions[0], [0.1, 0.2, 0.3]);
    assert_eq!(m.mesh.colors, Some(vec![[0, 0, 255], [1, 2, 255], [2, 4, 255]]));
    assert_eq!(m.mesh.triangles, vec![[2, 1, 0]]);

    assert!(err(
        "x.ply",
        b"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .contains("no vertex element"));
    assert!(err("x.ply", ascii_ply("property float x\nproperty float y\n", "", "", 0, 0).as_bytes()).contains("no z"));
    assert!(err("x.ply", ascii_ply(xyz, "0 0 inf\n", "", 1, 0).as_bytes()).contains("x.ply"));
}
