//! Tests of `sw::io` on the real mesh set: every file against its SOURCES.md counts, OBJ against `tobj` as
//! an independent oracle, load time and writer round trips. Writers, small files and malformed input are
//! in `io_writers.rs`, `io_small_files.rs` and `io_malformed.rs`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use sw::io::{read_mesh_bytes, read_mesh_file, LoadedMesh};

mod common;
use common::mesh_io::*;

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
        first.replace(',', "").parse().unwrap_or_else(|_| panic!("bad count {s:?} in SOURCES.md"))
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
        let &(nv, nf) = expected.get(&rel).unwrap_or_else(|| panic!("{rel} is not in SOURCES.md"));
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
    for rel in ["paper/bun_zipper.ply.gz", "awkward/spider.ply", "awkward/turbineblade.ply.gz", "awkward/beetle.obj"] {
        assert!(load(&dir, rel).mesh.colors.is_none(), "{rel} has no vertex colours");
    }

    // A face with a repeated vertex is kept (draco_deg_faces has one).
    let deg = load(&dir, "edgecases/draco_deg_faces.obj");
    assert_eq!(deg.mesh.triangles.iter().filter(|t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2]).count(), 1);
    // Unreferenced vertices stay: 114 v records, 97 used.
    let nm = load(&dir, "edgecases/draco_test_nm.obj");
    let mut used = vec![false; nm.mesh.vertex_count()];
    nm.mesh.triangles.iter().flatten().for_each(|&v| used[v as usize] = true);
    assert_eq!((nm.mesh.vertex_count(), used.iter().filter(|&&u| u).count()), (114, 97));

    // Spot values straight from the files.
    let cube = load(&dir, "edgecases/cgal_cube-shuffled.off");
    assert_eq!(cube.mesh.positions[1], [-1.0, 1.0, -1.0]);
    assert_eq!(cube.mesh.triangles[0], [3, 1, 0]);
    let b9 = load(&dir, "awkward/b9_mesh.off.gz");
    assert_eq!(b9.mesh.positions[0], [-27.28214092287622, -24.079727561885825, -9.598219350036809]);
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
        let opts = tobj::LoadOptions { single_index: false, triangulate: false, ..Default::default() };
        let (models, _) = tobj::load_obj_buf(&mut &text[..], &opts, |_| Err(tobj::LoadError::OpenFileFailed)).unwrap();
        // Rebuild tobj's faces as corner positions, in file order, fanned like ours.
        let mut theirs: Vec<[[f32; 3]; 3]> = Vec::new();
        for m in &models {
            let mesh = &m.mesh;
            let pos = |i: u32| -> [f32; 3] {
                let i = i as usize * 3;
                [mesh.positions[i], mesh.positions[i + 1], mesh.positions[i + 2]]
            };
            let arities: Vec<u32> =
                if mesh.face_arities.is_empty() { vec![3; mesh.indices.len() / 3] } else { mesh.face_arities.clone() };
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
                    assert!((a - b).abs() <= 1e-6 * a.abs().max(1.0), "{name}: triangle {t} corner {k}: {a} vs {b}");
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
