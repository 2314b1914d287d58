//! Tests of `sw::io`: every file of the real mesh set against its SOURCES.md counts, OBJ against
//! `tobj` as an independent oracle, writer round trips, and malformed input.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use sw::io::{
    read_mesh_bytes, read_mesh_file, read_mesh_file_with, write_mesh_file, write_obj, write_ply, LoadedMesh, MeshFormat,
    MeshIoError, ReadLimits,
};
use sw::Mesh;

// ---------------------------------------------------------------------------------------------
// The real mesh set

/// The mesh directory, or `None` (after saying why) when it is absent outside CI.
fn mesh_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("CDE_MESHES") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/meshes"),
    };
    if dir.join("SOURCES.md").is_file() {
        return Some(dir);
    }
    let msg = format!("mesh set not found at {} (set CDE_MESHES)", dir.display());
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{msg}");
    }
    eprintln!("skipping: {msg}");
    None
}

/// `path -> (vertices, faces)` from the summary table of SOURCES.md.
fn expected_counts(dir: &Path) -> BTreeMap<String, (usize, usize)> {
    let text = std::fs::read_to_string(dir.join("SOURCES.md")).unwrap();
    let num = |s: &str| -> usize {
        let first = s.split_whitespace().next().unwrap();
        first
            .replace(',', "")
            .parse()
            .unwrap_or_else(|_| panic!("bad count {s:?} in SOURCES.md"))
    };
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let Some(rest) = line.strip_prefix("| `") else { continue };
        let cols: Vec<&str> = rest.split('|').map(str::trim).collect();
        let path = cols[0].trim_end_matches('`');
        out.insert(path.to_owned(), (num(cols[1]), num(cols[2])));
    }
    out
}

fn mesh_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e != "md") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn load(dir: &Path, rel: &str) -> LoadedMesh {
    read_mesh_file(&dir.join(rel)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn real_meshes_match_sources_md() {
    let Some(dir) = mesh_dir() else { return };
    let expected = expected_counts(&dir);
    assert_eq!(expected.len(), 32, "SOURCES.md summary table rows");
    let files = mesh_files(&dir);
    assert_eq!(files.len(), 32, "mesh files under {}", dir.display());
    for path in &files {
        let rel = path.strip_prefix(&dir).unwrap().to_string_lossy().replace('\\', "/");
        let &(nv, nf) = expected
            .get(&rel)
            .unwrap_or_else(|| panic!("{rel} is not in SOURCES.md"));
        let t = Instant::now();
        let m = read_mesh_file(path).unwrap_or_else(|e| panic!("{e}"));
        let ms = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "{rel:45} {:?}{} v {:7} faces {:7} tris {:7} fanned {:5} skipped {} colours {:5} {ms:8.1} ms",
            m.format,
            if m.gzipped { "+gz" } else { "" },
            m.mesh.vertex_count(),
            m.faces_read,
            m.mesh.triangle_count(),
            m.polygons_fanned,
            m.faces_skipped,
            m.mesh.colors.is_some(),
        );
        assert_eq!(m.mesh.vertex_count(), nv, "{rel}: vertices");
        assert_eq!(m.faces_read, nf, "{rel}: faces");
        assert_eq!(m.faces_skipped, 0, "{rel}: skipped faces");
        assert!(m.mesh.triangle_count() >= nf, "{rel}: triangles");
        if m.polygons_fanned == 0 {
            assert_eq!(m.mesh.triangle_count(), nf, "{rel}: triangles");
        }
        assert_eq!(m.gzipped, rel.ends_with(".gz"), "{rel}");
        let n = m.mesh.vertex_count() as u32;
        assert!(m.mesh.triangles.iter().flatten().all(|&v| v < n), "{rel}: index range");
        if let Some(c) = &m.mesh.colors {
            assert_eq!(c.len(), m.mesh.vertex_count(), "{rel}: colours");
        }
    }
}

#[test]
fn real_mesh_details() {
    let Some(dir) = mesh_dir() else { return };
    // beast: 124 triangles, 32228 quads, 10 pentagons, 2 hexagons.
    let beast = load(&dir, "awkward/beast.obj.gz");
    assert_eq!(beast.polygons_fanned, 32228 + 10 + 2);
    assert_eq!(beast.mesh.triangle_count(), 124 + 2 * 32228 + 3 * 10 + 4 * 2);
    let quads = load(&dir, "edgecases/cgal_quads_to_stitch.off");
    assert_eq!((quads.polygons_fanned, quads.mesh.triangle_count()), (8, 16));
    // The first quad "4  5 6 3 4" fans to (5,6,3), (5,3,4).
    assert_eq!(&quads.mesh.triangles[..2], &[[5, 6, 3], [5, 3, 4]]);
    assert_eq!(quads.mesh.positions[1], [0.75, 0.0, 0.0]);

    // Colours: horse (binary big endian, uint8 rgb) and cycloidal (uchar rgba).
    for rel in ["paper/horse.ply.gz", "awkward/cycloidal.ply.gz"] {
        assert!(load(&dir, rel).mesh.colors.is_some(), "{rel} has vertex colours");
    }
    for rel in [
        "paper/bun_zipper.ply.gz",
        "awkward/spider.ply",
        "awkward/turbineblade.ply.gz",
        "awkward/beetle.obj",
    ] {
        assert!(load(&dir, rel).mesh.colors.is_none(), "{rel} has no vertex colours");
    }

    // A face with a repeated vertex is kept (draco_deg_faces has one).
    let deg = load(&dir, "edgecases/draco_deg_faces.obj");
    assert_eq!(
        deg.mesh
            .triangles
            .iter()
            .filter(|t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
            .count(),
        1
    );
    // Unreferenced vertices stay: 114 v records, 97 used.
    let nm = load(&dir, "edgecases/draco_test_nm.obj");
    let mut used = vec![false; nm.mesh.vertex_count()];
    nm.mesh
        .triangles
        .iter()
        .flatten()
        .for_each(|&v| used[v as usize] = true);
    assert_eq!((nm.mesh.vertex_count(), used.iter().filter(|&&u| u).count()), (114, 97));

    // Spot values straight from the files.
    let cube = load(&dir, "edgecases/cgal_cube-shuffled.off");
    assert_eq!(cube.mesh.positions[1], [-1.0, 1.0, -1.0]);
    assert_eq!(cube.mesh.triangles[0], [3, 1, 0]);
    let b9 = load(&dir, "awkward/b9_mesh.off.gz");
    assert_eq!(
        b9.mesh.positions[0],
        [-27.28214092287622, -24.079727561885825, -9.598219350036809]
    );
}

/// Every OBJ in the set, face by face, against `tobj` (which renumbers vertices and uses f32).
#[test]
fn obj_faces_match_tobj() {
    let Some(dir) = mesh_dir() else { return };
    for path in mesh_files(&dir) {
        let name = path.to_string_lossy().into_owned();
        if !(name.ends_with(".obj") || name.ends_with(".obj.gz")) {
            continue;
        }
        let ours = read_mesh_file(&path).unwrap();
        let mut text = Vec::new();
        let raw = std::fs::read(&path).unwrap();
        if name.ends_with(".gz") {
            std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&raw[..]), &mut text).unwrap();
        } else {
            text = raw;
        }
        let opts = tobj::LoadOptions {
            single_index: false,
            triangulate: false,
            ..Default::default()
        };
        let (models, _) = tobj::load_obj_buf(&mut &text[..], &opts, |_| Err(tobj::LoadError::OpenFileFailed)).unwrap();
        // Rebuild tobj's faces as corner positions, in file order, fanned like ours.
        let mut theirs: Vec<[[f32; 3]; 3]> = Vec::new();
        for m in &models {
            let mesh = &m.mesh;
            let pos = |i: u32| -> [f32; 3] {
                let i = i as usize * 3;
                [mesh.positions[i], mesh.positions[i + 1], mesh.positions[i + 2]]
            };
            let arities: Vec<u32> = if mesh.face_arities.is_empty() {
                vec![3; mesh.indices.len() / 3]
            } else {
                mesh.face_arities.clone()
            };
            let mut at = 0;
            for a in arities {
                let poly = &mesh.indices[at..at + a as usize];
                at += a as usize;
                for k in 1..poly.len().saturating_sub(1) {
                    theirs.push([pos(poly[0]), pos(poly[k]), pos(poly[k + 1])]);
                }
            }
        }
        let m = &ours.mesh;
        assert_eq!(m.triangle_count(), theirs.len(), "{name}: triangles");
        for (t, (tri, their)) in m.triangles.iter().zip(&theirs).enumerate() {
            for k in 0..3 {
                let p = m.positions[tri[k] as usize];
                for c in 0..3 {
                    let (a, b) = (p[c], f64::from(their[k][c]));
                    assert!(
                        (a - b).abs() <= 1e-6 * a.abs().max(1.0),
                        "{name}: triangle {t} corner {k}: {a} vs {b}"
                    );
                }
            }
        }
    }
}

/// Load time of the biggest file (ascii PLY, gzip). Run with `--release --nocapture` to see it.
#[test]
fn dragon_load_time() {
    let Some(dir) = mesh_dir() else { return };
    let path = dir.join("paper/dragon_vrip.ply.gz");
    let bytes = std::fs::read(&path).unwrap();
    let t = Instant::now();
    let m = read_mesh_bytes("dragon_vrip.ply.gz", &bytes).unwrap();
    let dt = t.elapsed();
    println!(
        "dragon_vrip.ply.gz: {} v, {} t in {:.3} s",
        m.mesh.vertex_count(),
        m.mesh.triangle_count(),
        dt.as_secs_f64()
    );
    // The same without gzip, to separate decompression from parsing.
    let t = Instant::now();
    let mut text = Vec::new();
    std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&bytes[..]), &mut text).unwrap();
    let unzip = t.elapsed();
    let t = Instant::now();
    let plain = read_mesh_bytes("dragon_vrip.ply", &text).unwrap();
    println!(
        "  gunzip {:.3} s, parse {:.3} s ({} MB ascii)",
        unzip.as_secs_f64(),
        t.elapsed().as_secs_f64(),
        text.len() >> 20
    );
    assert_eq!(plain.mesh, m.mesh);
    assert_eq!((m.mesh.vertex_count(), m.mesh.triangle_count()), (437_645, 871_414));
}

/// Real meshes through both writers and back.
#[test]
fn real_mesh_round_trips() {
    let Some(dir) = mesh_dir() else { return };
    for rel in [
        "paper/horse.ply.gz",
        "awkward/beast.obj.gz",
        "awkward/cycloidal.ply.gz",
        "awkward/b9_mesh.off.gz",
        "edgecases/cgal_quads_to_stitch.off",
    ] {
        let m = load(&dir, rel).mesh;
        assert_eq!(round_trip_ply(&m), m, "{rel} via PLY");
        assert_eq!(round_trip_obj(&m), m, "{rel} via OBJ");
    }
}

// ---------------------------------------------------------------------------------------------
// Writers

fn round_trip_ply(m: &Mesh) -> Mesh {
    let mut buf = Vec::new();
    write_ply(m, &mut buf).unwrap();
    let r = read_mesh_bytes("rt.ply", &buf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (r.faces_read, r.polygons_fanned, r.faces_skipped),
        (m.triangle_count(), 0, 0)
    );
    r.mesh
}

fn round_trip_obj(m: &Mesh) -> Mesh {
    let mut buf = Vec::new();
    write_obj(m, &mut buf).unwrap();
    let r = read_mesh_bytes("rt.obj", &buf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.faces_read, m.triangle_count());
    r.mesh
}

fn sample_meshes() -> Vec<Mesh> {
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
    let colored = Mesh {
        colors: Some(vec![[0, 0, 0], [255, 128, 1], [7, 254, 255], [10, 20, 30]]),
        ..tetra.clone()
    };
    // An f32-exact mesh with a grid of colours over all byte values.
    let n = 300;
    let grid = Mesh {
        positions: (0..n)
            .map(|i| [i as f64 * 0.25, (i % 17) as f64, -(i as f64) * 0.5])
            .collect(),
        colors: Some(
            (0..n)
                .map(|i| [(i % 256) as u8, (255 - i % 256) as u8, (i * 7 % 256) as u8])
                .collect(),
        ),
        triangles: (0..n as u32 - 2).map(|i| [i, i + 1, i + 2]).collect(),
    };
    vec![Mesh::default(), tetra, awkward, colored, grid]
}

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
    let bad_index = Mesh {
        positions: vec![[0.0; 3]; 3],
        colors: None,
        triangles: vec![[0, 1, 3]],
    };
    let bad_colors = Mesh {
        colors: Some(vec![[0; 3]]),
        triangles: vec![],
        ..bad_index.clone()
    };
    let nan = Mesh {
        positions: vec![[f64::NAN, 0.0, 0.0]],
        colors: None,
        triangles: vec![],
    };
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
            assert_eq!(
                r.format,
                if ext.starts_with("ply") {
                    MeshFormat::Ply
                } else {
                    MeshFormat::Obj
                }
            );
        }
    }
    // No temporary files left behind.
    let names: Vec<String> = std::fs::read_dir(&tmp.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    assert_eq!(names.len(), meshes.len() * 4);

    let e = write_mesh_file(&meshes[1], &tmp.0.join("m.off")).unwrap_err();
    assert!(matches!(e, MeshIoError::Unsupported { .. }), "{e}");
    let e = write_mesh_file(&meshes[1], &tmp.0.join("no/such/dir/m.ply")).unwrap_err();
    assert!(
        matches!(e, MeshIoError::Io { .. }) && e.to_string().contains("m.ply"),
        "{e}"
    );
    let e = read_mesh_file(&tmp.0.join("missing.ply")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with(&tmp.0.join("missing.ply").to_string_lossy().into_owned()),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// Small files in each format

fn read(name: &str, text: &str) -> Result<LoadedMesh, MeshIoError> {
    read_mesh_bytes(name, text.as_bytes())
}

fn ok(name: &str, text: &str) -> LoadedMesh {
    read(name, text).unwrap_or_else(|e| panic!("{e}"))
}

fn err(name: &str, bytes: &[u8]) -> String {
    match read_mesh_bytes(name, bytes) {
        Ok(m) => panic!(
            "{name}: expected an error, got {} v {} t",
            m.mesh.vertex_count(),
            m.mesh.triangle_count()
        ),
        Err(e) => {
            let s = e.to_string();
            assert!(s.starts_with(&format!("{name}: ")), "{s}");
            s
        }
    }
}

const SQUARE_OFF: &str = "OFF\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n9 9 9\n4 0 1 2 3\n3 0 1 2\n2 0 1\n";

#[test]
fn off_variants() {
    let m = ok("sq.off", SQUARE_OFF);
    assert_eq!(m.format, MeshFormat::Off);
    assert_eq!((m.faces_read, m.faces_skipped, m.polygons_fanned), (3, 1, 1));
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
    assert_eq!(m.mesh.vertex_count(), 5);

    // Counts on the keyword line, comments everywhere, no edge count, face colours, CRLF.
    let m = ok(
        "a.off",
        "# c\nOFF 3 1 # counts\r\n0 0 0 # v0\r\n1 0 0\r\n# between\n0 1 0\r\n3 0 1 2 255 0 0\r\n",
    );
    assert_eq!((m.mesh.vertex_count(), m.mesh.triangles.clone()), (3, vec![[0, 1, 2]]));
    // Counts alone on a line after the keyword, with blank lines.
    assert_eq!(
        ok("a.off", "OFF\n\n3 1 0\n\n0 0 0\n1 0 0\n0 1 0\n\n3 2 1 0\n")
            .mesh
            .triangles,
        vec![[2, 1, 0]]
    );
    // No keyword at all.
    assert_eq!(
        ok("a.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").mesh.vertex_count(),
        3
    );
    // COFF with integer and float colours; NOFF with normals.
    let m = ok(
        "c.off",
        "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 128 0 255\n0 1 0 1 2 3\n3 0 1 2\n",
    );
    assert_eq!(m.mesh.colors, Some(vec![[255, 0, 0], [0, 128, 0], [1, 2, 3]]));
    let m = ok("c.off", "COFF\n2 0 0\n0 0 0 1.0 0.5 0 1\n1 0 0 0 0 1e0\n");
    assert_eq!(m.mesh.colors, Some(vec![[255, 128, 0], [0, 0, 255]]));
    assert_eq!(ok("c.off", "COFF\n2 0 0\n0 0 0 1 2 3\n1 0 0\n").mesh.colors, None);
    let m = ok("n.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n");
    assert_eq!(m.mesh.positions[2], [0.0, 1.0, 0.0]);
    assert_eq!(m.mesh.colors, None);
    // Comments after the faces are fine; anything else there is an error.
    assert_eq!(
        ok("a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# end\n\n").faces_read,
        1
    );
    assert!(err(
        "a.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# end\n1 2 3 garbage\n"
    )
    .contains("line 8: unexpected \"1\" after the last face"));

    assert!(err("x.off", b"4OFF\n1 0 0\n0 0 0 0\n").contains("unsupported"));
    assert!(err("x.off", b"OFF BINARY\n").contains("unsupported"));
    assert!(err("x.off", b"PLY\n3 1 0\n").contains("OFF header"));
}

#[test]
fn face_index_errors_name_the_face() {
    let off = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 7\n";
    assert_eq!(
        err("bad.off", off.as_bytes()),
        "bad.off: face 1 refers to vertex 7 but there are 4 vertices"
    );
    assert_eq!(
        err("bad.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
        "bad.off: face 0 refers to vertex -1 but there are 3 vertices"
    );
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
               element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 3 1\n";
    assert_eq!(
        err("horse.ply", ply.as_bytes()),
        "horse.ply: face 1 refers to vertex 3 but there are 3 vertices"
    );
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n";
    assert_eq!(
        err("m.obj", obj.as_bytes()),
        "m.obj: face 1 refers to vertex 4 but there are 3 vertices"
    );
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
    assert_eq!(
        ok("p.obj", "v 0.1 0.2 0.30000000000000004\n").mesh.positions[0],
        [0.1, 0.2, 0.30000000000000004]
    );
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

fn ascii_ply(vertex_props: &str, vertices: &str, faces: &str, nv: usize, nf: usize) -> String {
    format!(
        "ply\nformat ascii 1.0\ncomment test\nelement vertex {nv}\n{vertex_props}element face {nf}\n\
         property list uchar int vertex_indices\nend_header\n{vertices}{faces}"
    )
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
    assert_eq!(
        m.mesh.colors,
        Some(vec![[255, 0, 128], [0, 255, 0], [0, 0, 255], [51, 51, 51]])
    );
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]]);
    assert_eq!((m.faces_read, m.faces_skipped, m.polygons_fanned), (3, 1, 1));

    // CRLF line ends and no face element (a point cloud).
    let m = ok("p.ply", "ply\r\nformat ascii 1.0\r\nelement vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nend_header\r\n1 2 3\r\n4 5 6\r\n");
    assert_eq!((m.mesh.vertex_count(), m.mesh.triangle_count()), (2, 0));
    // Last record without a newline.
    assert_eq!(
        ok("n.ply", &ascii_ply(xyz, "0 0 0\n1 0 0\n0 1 0\n", "3 0 1 2", 3, 1))
            .mesh
            .triangle_count(),
        1
    );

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
    assert!(err(
        "x.ply",
        ascii_ply("property float x\nproperty float y\n", "", "", 0, 0).as_bytes()
    )
    .contains("no z"));
    assert!(err("x.ply", ascii_ply(xyz, "0 0 inf\n", "", 1, 0).as_bytes()).contains("x.ply"));
}

// ---------------------------------------------------------------------------------------------
// Malformed input: must be an error, quickly, without a panic.

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

#[test]
fn truncated_files_are_errors() {
    let tetra = &sample_meshes()[3];
    let mut ply_bin = Vec::new();
    write_ply(tetra, &mut ply_bin).unwrap();
    let ply_ascii = ascii_ply(
        "property float x\nproperty float y\nproperty float z\n",
        "0 0 0\n1 0 0\n0 1 0\n0 0 1\n",
        "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
        4,
        4,
    );
    let off = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    for (name, full) in [
        ("t.ply", ply_bin.clone()),
        ("t.ply", ply_ascii.into_bytes()),
        ("t.off", off.as_bytes().to_vec()),
    ] {
        read_mesh_bytes(name, &full).unwrap();
        // Every cut before the end of the last value is an error (all values here are one
        // digit, or binary, so no shorter prefix is a different valid file).
        let needed = full.len() - full.iter().rev().take_while(|b| b.is_ascii_whitespace()).count();
        for n in 0..needed {
            assert!(
                read_mesh_bytes(name, &full[..n]).is_err(),
                "{name} cut at {n} of {} should fail",
                full.len()
            );
        }
        let gz = gzip(&full);
        let gz_name = format!("{name}.gz");
        read_mesh_bytes(&gz_name, &gz).unwrap();
        for n in 0..gz.len() {
            assert!(read_mesh_bytes(&gz_name, &gz[..n]).is_err(), "{gz_name} cut at {n}");
        }
    }
    // OBJ has no counts, so a cut at a line boundary is a valid smaller mesh; cuts must not panic.
    let mut obj = Vec::new();
    write_obj(tetra, &mut obj).unwrap();
    for n in 0..obj.len() {
        let _ = read_mesh_bytes("t.obj", &obj[..n]);
    }
}

#[test]
fn garbage_is_rejected() {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for len in [0usize, 1, 2, 3, 10, 100, 1000, 100_000] {
        let bytes: Vec<u8> = (0..len).map(|_| next() as u8).collect();
        for name in ["g.ply", "g.off", "g.ply.gz", "g.off.gz", "g.obj.gz"] {
            err(name, &bytes);
        }
        let _ = read_mesh_bytes("g.obj", &bytes);
        // Garbage behind valid magic bytes.
        let mut ply = b"ply\n".to_vec();
        ply.extend_from_slice(&bytes);
        err("g.ply", &ply);
        let mut gz = vec![0x1f, 0x8b];
        gz.extend_from_slice(&bytes);
        err("g.ply", &gz);
        let mut off = b"OFF\n".to_vec();
        off.extend_from_slice(&bytes);
        err("g.off", &off);
    }
    err("g.stl", b"solid x\n");
    err("g", b"ply\n");
    // Gzip magic without .gz is still decompressed; .gz without the magic is an error.
    let gz = gzip(SQUARE_OFF.as_bytes());
    assert_eq!(read_mesh_bytes("sq.off", &gz).unwrap().faces_read, 3);
    assert!(err("sq.off.gz", SQUARE_OFF.as_bytes()).contains("gzip"));
}

#[test]
fn hostile_header_counts_fail_fast() {
    let t = Instant::now();
    let xyz = "property float x\nproperty float y\nproperty float z\n";
    let face_list = "element face 1\nproperty list uchar int vertex_indices\n";
    for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let hostile = [
            format!("ply\nformat {format} 1.0\nelement vertex 4000000000\n{xyz}{face_list}end_header\n0 0 0\n"),
            format!("ply\nformat {format} 1.0\nelement vertex 1\n{xyz}element face 4000000000\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n"),
            // Elements with no properties cost no input at all.
            format!("ply\nformat {format} 1.0\nelement junk 18446744073709551615\nelement vertex 1\n{xyz}end_header\n0 0 0\n"),
            format!("ply\nformat {format} 1.0\nelement vertex 99999999999999999999999999\n{xyz}end_header\n"),
            format!("ply\nformat {format} 99999999999999999999999.0\nelement vertex 1\n{xyz}end_header\n"),
            format!("ply\nformat {format} 1.0\nelement vertex 1\n{xyz}"),
        ];
        for h in &hostile {
            err("h.ply", h.as_bytes());
        }
    }
    // A binary face whose list count claims 4 billion corners.
    let mut b = format!("ply\nformat binary_little_endian 1.0\nelement vertex 3\n{xyz}element face 1\nproperty list uint int vertex_indices\nend_header\n").into_bytes();
    b.extend_from_slice(&[0u8; 36]);
    b.extend_from_slice(&u32::MAX.to_le_bytes());
    b.extend_from_slice(&[0u8; 12]);
    err("h.ply", &b);
    // OFF counts and a face corner count far beyond the data.
    err("h.off", b"OFF\n4000000000 4000000000 0\n0 0 0\n");
    err("h.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n");
    err("h.off", b"OFF\n99999999999999999999999 1 0\n");
    err(
        "h.off",
        b"OFF\n3 99999999999999999999 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    );
    assert!(t.elapsed().as_secs_f64() < 2.0, "hostile inputs took {:?}", t.elapsed());
}

/// Random byte edits of valid files in every format: any result is fine except a panic.
#[test]
fn mutated_files_never_panic() {
    let grid = &sample_meshes()[4];
    let mut ply_bin = Vec::new();
    write_ply(grid, &mut ply_bin).unwrap();
    let mut obj = Vec::new();
    write_obj(grid, &mut obj).unwrap();
    let ply_ascii = ascii_ply(
        "property float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n",
        "0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9\n0 0 1 10 11 12\n",
        "3 0 2 1\n4 0 1 3 2\n3 0 3 2\n3 1 2 3\n",
        4,
        4,
    );
    let inputs: Vec<(&str, Vec<u8>)> = vec![
        ("m.ply", ply_bin),
        ("m.ply", ply_ascii.into_bytes()),
        ("m.obj", obj),
        ("m.off", SQUARE_OFF.as_bytes().to_vec()),
        (
            "m.off",
            b"COFF 3 1\n0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9\n3 0 1 2 1 1 1\n".to_vec(),
        ),
    ];
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let interesting = b"0123456789 \n-+.e#/\xff\x00";
    for (name, data) in &inputs {
        for _ in 0..3000 {
            let mut d = data.clone();
            for _ in 0..1 + next() % 4 {
                let at = (next() as usize) % d.len().max(1);
                let byte = if next() % 2 == 0 {
                    interesting[(next() as usize) % interesting.len()]
                } else {
                    next() as u8
                };
                match next() % 4 {
                    0 if !d.is_empty() => {
                        d.remove(at);
                    }
                    1 => d.insert(at.min(d.len()), byte),
                    _ if !d.is_empty() => d[at] = byte,
                    _ => {}
                }
            }
            if let Err(e) = read_mesh_bytes(name, &d) {
                assert!(!e.to_string().contains("panicked"), "{e}");
            }
        }
    }
}
