//! glTF 2.0 reading and writing (`sw::io::gltf`): the files of ../shared/gltf (or $CDE_GLTF) against
//! their SOURCES.md counts, the bunny against its PLY, compression round trips, what our GLB and
//! .gltf writers produce read back by the `gltf` crate (with its validation) and by us, small
//! hand-built documents for each reading rule, and malformed input (errors, never panics).

use std::path::{Path, PathBuf};

use base64::Engine as _;
use sw::io::{read_mesh_bytes, read_mesh_bytes_with, read_mesh_file, write_glb, write_gltf, LoadedMesh, MeshFormat};
use sw::io::{MeshIoError, ReadLimits};
use sw::{compress, decode_all, EncodeOptions, Mesh};

fn dir_or_skip(test: &str) -> Option<PathBuf> {
    sw::corpus::gltf_dir_or_skip(test)
}

fn load(path: &Path) -> LoadedMesh {
    read_mesh_file(path).unwrap_or_else(|e| panic!("{e}"))
}

/// The counts of ../shared/gltf/SOURCES.md: file, format, vertices, triangles.
const SHARED: &[(&str, MeshFormat, usize, usize)] = &[
    ("Box.gltf", MeshFormat::Gltf, 24, 12),
    ("bun_zipper.glb", MeshFormat::Glb, 35_947, 69_451),
    ("teapot.glb", MeshFormat::Glb, 3_644, 6_320),
    ("cheese.gltf", MeshFormat::Gltf, 8_629, 17_786),
];

#[test]
fn shared_files_read_with_their_counts() {
    let Some(dir) = dir_or_skip("shared_files_read_with_their_counts") else { return };
    let sources = std::fs::read_to_string(dir.join("SOURCES.md")).unwrap();
    for &(file, format, v, t) in SHARED {
        assert!(sources.contains(file), "{file} is not in SOURCES.md");
        let m = load(&dir.join(file));
        assert_eq!((m.mesh.positions.len(), m.mesh.triangles.len()), (v, t), "{file}");
        assert_eq!(m.format, format, "{file}");
        assert_eq!(m.faces_read, t, "{file}");
        assert_eq!(m.primitives_skipped, 0, "{file}");
        assert!(m.mesh.colors.is_none(), "{file}");
        let dropped: &[&str] = if file == "Box.gltf" { &["NORMAL"] } else { &[] };
        assert_eq!(m.dropped_attributes, dropped, "{file}");
    }
}

#[test]
fn box_node_matrix_is_applied() {
    let Some(dir) = dir_or_skip("box_node_matrix_is_applied") else { return };
    let m = load(&dir.join("Box.gltf"));
    // Box.gltf's first POSITION is (-0.5, -0.5, 0.5) and its first triangle (0, 1, 2). The root node's
    // matrix [1 0 0 0, 0 0 -1 0, 0 1 0 0, 0 0 0 1] (column-major) maps (x, y, z) to (x, z, -y); the
    // child's is the identity.
    assert_eq!(m.mesh.positions[0], [-0.5, 0.5, 0.5]);
    assert_eq!(m.mesh.triangles[0], [0, 1, 2]);
    // Every vertex: the same map of the untransformed positions as the crate reads them.
    let raw = raw_positions(&std::fs::read(dir.join("Box.gltf")).unwrap());
    assert_eq!(raw.len(), 24);
    for (p, r) in m.mesh.positions.iter().zip(&raw) {
        assert_eq!(*p, [r[0], r[2], -r[1]].map(f64::from));
    }
}

/// The first mesh's POSITION values of a single-buffer .gltf with an embedded buffer, read with the
/// `gltf` crate's own reader (no transform).
fn raw_positions(json: &[u8]) -> Vec<[f32; 3]> {
    let g = gltf::Gltf::from_slice(json).unwrap();
    let buffers: Vec<Vec<u8>> = g
        .buffers()
        .map(|b| match b.source() {
            gltf::buffer::Source::Uri(u) => {
                base64::engine::general_purpose::STANDARD.decode(u.split_once(',').unwrap().1).unwrap()
            }
            gltf::buffer::Source::Bin => g.blob.clone().unwrap(),
        })
        .collect();
    let prim = g.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    reader.read_positions().unwrap().collect()
}

#[test]
fn bunny_glb_equals_its_ply() {
    let Some(dir) = dir_or_skip("bunny_glb_equals_its_ply") else { return };
    let ply = match sw::corpus::mesh_path("paper/bun_zipper.ply.gz") {
        Ok(p) => p,
        Err(why) if std::env::var("CI").as_deref() != Ok("true") => return eprintln!("skipped: {why}"),
        Err(why) => panic!("{why}"),
    };
    let glb = load(&dir.join("bun_zipper.glb"));
    let ply = load(&ply);
    assert_eq!(glb.mesh.positions.len(), ply.mesh.positions.len());
    for (i, (a, b)) in glb.mesh.positions.iter().zip(&ply.mesh.positions).enumerate() {
        assert_eq!(a.map(|c| c as f32), b.map(|c| c as f32), "vertex {i}");
    }
    assert_eq!(glb.mesh.triangles, ply.mesh.triangles);
}

#[test]
fn shared_files_compress_and_round_trip() {
    let Some(dir) = dir_or_skip("shared_files_compress_and_round_trip") else { return };
    for &(file, _, _, t) in SHARED {
        let m = load(&dir.join(file));
        let enc = compress(&m.mesh, &EncodeOptions::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
        let dec = decode_all(&enc.bytes).unwrap_or_else(|e| panic!("{file}: {e}"));
        sw::verify::check_round_trip(&m.mesh, &enc, &dec, 16).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(dec.mesh.triangles.len() + enc.stats.degenerate_dropped, t, "{file}");
        // The decoded mesh through our GLB writer and reader: the same mesh (positions f32-exact).
        let mut bytes = Vec::new();
        write_glb(&dec.mesh, &mut bytes).unwrap();
        let back = read_mesh_bytes("back.glb", &bytes).unwrap();
        assert_eq!(back.mesh, rounded(&dec.mesh), "{file}");
    }
}

/// `m` with its positions rounded to f32, as glTF stores them.
fn rounded(m: &Mesh) -> Mesh {
    Mesh { positions: m.positions.iter().map(|p| p.map(|c| f64::from(c as f32))).collect(), ..m.clone() }
}

// ---------------------------------------------------------------------------------------------
// Our writers, read back.

fn colored_torus() -> Mesh {
    let mut m = sw::generate::torus_with_holes(20, 10, 2, 1);
    m.positions.push([0.1, 0.2, 0.3]); // unreferenced: kept
    let n = m.positions.len();
    m.colors = Some((0..n).map(|i| [(i * 7) as u8, (i * 13) as u8, 255 - i as u8]).collect());
    m
}

/// Checks the GLB container: 4-byte alignment, space-padded JSON, zero-padded BIN.
fn check_glb_layout(bytes: &[u8]) {
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 2);
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize, bytes.len());
    assert_eq!(bytes.len() % 4, 0);
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    assert_eq!(&bytes[16..20], b"JSON");
    assert_eq!(json_len % 4, 0);
    let json = &bytes[20..20 + json_len];
    let text = std::str::from_utf8(json).unwrap();
    assert!(text.trim_end_matches(' ').ends_with('}'), "JSON chunk not space-padded: {text:?}");
    let bin_at = 20 + json_len;
    if bin_at < bytes.len() {
        let bin_len = u32::from_le_bytes(bytes[bin_at..bin_at + 4].try_into().unwrap()) as usize;
        assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
        assert_eq!(bin_len % 4, 0);
        assert_eq!(bin_at + 8 + bin_len, bytes.len());
    }
}

#[test]
fn written_glb_and_gltf_validate_and_read_back() {
    let meshes = [
        ("sphere", sw::generate::sphere(6, 8)),
        ("colored torus", colored_torus()),
        // Beyond u16 indices.
        ("big grid", sw::generate::grid_with_holes(300, 300, 0, 1)),
        ("points only", Mesh { positions: vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], colors: None, triangles: vec![] }),
        ("empty", Mesh::default()),
    ];
    for (what, mesh) in &meshes {
        for glb in [true, false] {
            let mut bytes = Vec::new();
            if glb {
                write_glb(mesh, &mut bytes).unwrap();
                check_glb_layout(&bytes);
            } else {
                write_gltf(mesh, &mut bytes).unwrap();
            }
            // The crate's validating loader accepts it.
            let g = gltf::Gltf::from_slice(&bytes).unwrap_or_else(|e| panic!("{what}: {e}"));
            if let Some(p) = g.meshes().next().and_then(|m| m.primitives().next()) {
                let pos = p.get(&gltf::Semantic::Positions).unwrap();
                assert_eq!(pos.count(), mesh.positions.len());
                let ix = p.indices();
                let short = mesh.positions.len() <= 65535;
                if let Some(ix) = ix {
                    let want = if short { gltf::accessor::DataType::U16 } else { gltf::accessor::DataType::U32 };
                    assert_eq!(ix.data_type(), want, "{what}");
                }
                // The crate's reader gives back our positions and indices.
                let blob = g.blob.clone();
                let data = match g.buffers().next().unwrap().source() {
                    gltf::buffer::Source::Bin => blob.unwrap(),
                    gltf::buffer::Source::Uri(u) => {
                        base64::engine::general_purpose::STANDARD.decode(u.split_once(',').unwrap().1).unwrap()
                    }
                };
                let reader = p.reader(|_| Some(&data[..]));
                let ps: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
                assert_eq!(ps, mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect::<Vec<_>>());
                if let Some(it) = reader.read_indices() {
                    let flat: Vec<u32> = it.into_u32().collect();
                    assert_eq!(flat, mesh.triangles.iter().flatten().copied().collect::<Vec<_>>());
                }
            }
            let name = if glb { "x.glb" } else { "x.gltf" };
            let back = read_mesh_bytes(name, &bytes).unwrap_or_else(|e| panic!("{what}: {e}"));
            // A mesh without triangles is written as a POINTS primitive, which the reader skips.
            let want = if mesh.triangles.is_empty() { Mesh::default() } else { rounded(mesh) };
            assert_eq!(back.mesh, want, "{what} {name}");
            assert_eq!(back.format, if glb { MeshFormat::Glb } else { MeshFormat::Gltf });
            assert!(back.dropped_attributes.is_empty());
            assert_eq!(back.primitives_skipped, usize::from(mesh.triangles.is_empty() && !mesh.positions.is_empty()));
        }
    }
}

#[test]
fn shared_glb_written_back_reads_identically() {
    let Some(dir) = dir_or_skip("shared_glb_written_back_reads_identically") else { return };
    for &(file, ..) in SHARED {
        let m = load(&dir.join(file));
        let tmp = std::env::temp_dir().join(format!("cde-gltf-io-{}-{file}.glb", std::process::id()));
        sw::io::write_mesh_file(&m.mesh, &tmp).unwrap();
        let back = load(&tmp);
        std::fs::remove_file(&tmp).unwrap();
        // The sources are f32: exactly the same mesh.
        assert_eq!(back.mesh, m.mesh, "{file}");
    }
}

#[test]
fn write_refuses_what_f32_cannot_hold() {
    let m = Mesh { positions: vec![[1e300, 0.0, 0.0], [0.0; 3], [1.0; 3]], colors: None, triangles: vec![[0, 1, 2]] };
    let e = write_glb(&m, &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("32-bit float"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Hand-built documents.

fn b64(b: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(b)
}

fn f32s(v: &[[f32; 3]]) -> Vec<u8> {
    v.iter().flatten().flat_map(|c| c.to_le_bytes()).collect()
}

fn u32s(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|c| c.to_le_bytes()).collect()
}

const QUAD: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];

/// A .gltf of one buffer (`bin`, embedded), with `body` the rest of the top-level members.
fn doc(bin: &[u8], body: &str) -> String {
    format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}],{body}}}"#,
        bin.len(),
        b64(bin)
    )
}

/// The quad as two indexed triangles: positions at 0..48, indices at 48..72; `prim` adds members to
/// the primitive, `node` to the node, `rest` top-level members.
fn quad_doc(indices: &[u32], prim: &str, node: &str, rest: &str) -> String {
    let mut bin = f32s(&QUAD);
    bin.extend(u32s(indices));
    let n = indices.len();
    doc(
        &bin,
        &format!(
            r#""bufferViews":[{{"buffer":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":{}}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
                         {{"bufferView":1,"componentType":5125,"count":{n},"type":"SCALAR"}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1{prim}}}]}}],
            "nodes":[{{"mesh":0{node}}}],"scenes":[{{"nodes":[0]}}],"scene":0{rest}"#,
            4 * n
        ),
    )
}

fn ok(name: &str, bytes: impl AsRef<[u8]>) -> LoadedMesh {
    read_mesh_bytes(name, bytes.as_ref()).unwrap_or_else(|e| panic!("{e}"))
}

fn err(name: &str, bytes: impl AsRef<[u8]>) -> String {
    match read_mesh_bytes(name, bytes.as_ref()) {
        Ok(m) => panic!("{name}: read {} vertices, expected an error", m.mesh.positions.len()),
        Err(e) => {
            let s = e.to_string();
            assert!(!s.contains('\n') && s.starts_with(name), "{s:?}");
            s
        }
    }
}

#[test]
fn small_documents_read_as_specified() {
    let m = ok("q.gltf", quad_doc(&[0, 1, 2, 0, 2, 3], "", "", ""));
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.mesh.positions[2], [1.0, 1.0, 0.0]);

    // TRS: translate, and a mirroring scale reverses the triangles.
    let m = ok("q.gltf", quad_doc(&[0, 1, 2, 0, 2, 3], "", r#","translation":[10,0,0],"scale":[-1,1,1]"#, ""));
    assert_eq!(m.mesh.positions[1], [9.0, 0.0, 0.0]);
    assert_eq!(m.mesh.triangles, vec![[0, 2, 1], [0, 3, 2]]);

    // A strip and a fan over the same four vertices.
    let m = ok("q.gltf", quad_doc(&[0, 1, 3, 2], r#","mode":5"#, "", ""));
    assert_eq!(m.mesh.triangles, vec![[0, 1, 3], [1, 2, 3]]);
    let m = ok("q.gltf", quad_doc(&[0, 1, 2, 3], r#","mode":6"#, "", ""));
    assert_eq!(m.mesh.triangles, vec![[1, 2, 0], [2, 3, 0]]);

    // Lines are skipped and counted; with nothing else the mesh is empty.
    let m = ok("q.gltf", quad_doc(&[0, 1, 2, 3], r#","mode":1"#, "", ""));
    assert_eq!((m.primitives_skipped, m.mesh.triangles.len()), (1, 0));
    let lines = quad_doc(&[0, 1, 2, 3], r#","mode":1"#, "", "");
    let e = read_mesh_bytes_with("q.gltf", lines.as_bytes(), &ReadLimits::default());
    assert!(matches!(e, Err(MeshIoError::Empty { .. })), "{e:?}");

    // No indices: sequential (four vertices: 4 is not a multiple of 3, so an error).
    let no_ix = quad_doc(&[0, 1, 2], "", "", "").replace(r#","indices":1"#, "");
    assert!(err("q.gltf", no_ix.as_bytes()).contains("not a multiple of 3"));

    // Parent chain: the parent's translation applies to the child; no scene: every mesh once.
    let chain = quad_doc(&[0, 1, 2], "", "", "").replace(
        r#""nodes":[{"mesh":0}]"#,
        r#""nodes":[{"children":[1],"translation":[0,0,5]},{"mesh":0,"translation":[1,0,0]}]"#,
    );
    assert_eq!(ok("q.gltf", chain.as_bytes()).mesh.positions[0], [1.0, 0.0, 5.0]);
    let no_scene = chain.replace(r#","scenes":[{"nodes":[0]}],"scene":0"#, "");
    assert_eq!(ok("q.gltf", no_scene.as_bytes()).mesh.positions[0], [0.0, 0.0, 0.0]);
    // No default scene: every scene's roots, each once.
    let scenes = chain
        .replace(r#","scene":0"#, "")
        .replace(r#""scenes":[{"nodes":[0]}]"#, r#""scenes":[{"nodes":[0]},{"nodes":[0]}]"#);
    assert_eq!(ok("q.gltf", scenes.as_bytes()).mesh.positions.len(), 4);
    // A node twice: an error, not a loop.
    let cycle = chain.replace(r#"{"mesh":0,"translation":[1,0,0]}"#, r#"{"mesh":0,"children":[0]}"#);
    assert!(err("q.gltf", cycle.as_bytes()).contains("reached twice"));

    // Two nodes placing the mesh: two copies.
    let two = quad_doc(&[0, 1, 2], "", "", "").replace(
        r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#,
        r#""nodes":[{"mesh":0},{"mesh":0,"matrix":[1,0,0,0,0,1,0,0,0,0,1,0,0,7,0,1]}],"scenes":[{"nodes":[0,1]}]"#,
    );
    let m = ok("q.gltf", two.as_bytes());
    assert_eq!((m.mesh.positions.len(), m.mesh.triangles), (8, vec![[0, 1, 2], [4, 5, 6]]));
    assert_eq!(m.mesh.positions[4], [0.0, 7.0, 0.0]);
}

#[test]
fn attributes_colors_sparse_and_quantization() {
    // NORMAL and TEXCOORD_0 dropped; COLOR_0 (normalized u8 VEC4, 4-byte elements) kept as RGB.
    let mut bin = f32s(&QUAD);
    bin.extend(u32s(&[0, 1, 2, 0, 2, 3]));
    bin.extend([255, 0, 0, 9, 0, 255, 0, 9, 0, 0, 255, 9, 10, 20, 30, 9]);
    let body = r#""bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":24},{"buffer":0,"byteOffset":72,"byteLength":16}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                     {"bufferView":1,"componentType":5125,"count":6,"type":"SCALAR"},
                     {"bufferView":2,"componentType":5121,"normalized":true,"count":4,"type":"VEC4"},
                     {"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"},
                     {"bufferView":0,"componentType":5126,"count":4,"type":"VEC2"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"COLOR_0":2,"NORMAL":3,"TEXCOORD_0":4,"_ID":4},"indices":1,
                                  "targets":[{"POSITION":3}]}]}],
        "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0"#;
    let m = ok("c.gltf", doc(&bin, body));
    assert_eq!(m.mesh.colors.as_deref(), Some(&[[255, 0, 0], [0, 255, 0], [0, 0, 255], [10, 20, 30]][..]));
    assert_eq!(m.dropped_attributes, ["NORMAL", "TEXCOORD_0", "_ID", "morph targets"]);

    // Sparse POSITION: vertex 2 replaced.
    let mut bin = f32s(&QUAD);
    bin.extend(u32s(&[0, 1, 2]));
    bin.extend([2u8, 0, 0, 0]);
    bin.extend(f32s(&[[5.0, 5.0, 5.0]]));
    let body = r#""bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":12},
                                 {"buffer":0,"byteOffset":60,"byteLength":4},{"buffer":0,"byteOffset":64,"byteLength":12}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[5,5,5],
                      "sparse":{"count":1,"indices":{"bufferView":2,"componentType":5121},"values":{"bufferView":3}}},
                     {"bufferView":1,"componentType":5125,"count":3,"type":"SCALAR"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#;
    let m = ok("s.gltf", doc(&bin, body));
    assert_eq!(m.mesh.positions[2], [5.0, 5.0, 5.0]);
    assert_eq!(m.mesh.positions[1], [1.0, 0.0, 0.0]);

    // KHR_mesh_quantization: u16 positions (not normalized), u8 indices, 8-byte stride.
    let mut bin = Vec::new();
    for p in [[0u16, 0, 0], [100, 0, 0], [0, 200, 0]] {
        for c in p {
            bin.extend(c.to_le_bytes());
        }
        bin.extend([0, 0]);
    }
    bin.extend([0u8, 1, 2, 0]);
    let body = r#""extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"],
        "bufferViews":[{"buffer":0,"byteLength":24,"byteStride":8},{"buffer":0,"byteOffset":24,"byteLength":3}],
        "accessors":[{"bufferView":0,"componentType":5123,"count":3,"type":"VEC3","min":[0,0,0],"max":[100,200,0]},
                     {"bufferView":1,"componentType":5121,"count":3,"type":"SCALAR"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#;
    let m = ok("k.gltf", doc(&bin, body));
    assert_eq!(m.mesh.positions, vec![[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [0.0, 200.0, 0.0]]);
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2]]);
}

#[test]
fn extensions_are_refused_by_name() {
    let draco =
        r#","extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"]"#;
    for bytes in [
        quad_doc(&[0, 1, 2], "", "", draco),
        // Used by a primitive, not required: refused all the same.
        quad_doc(
            &[0, 1, 2],
            r#","extensions":{"KHR_draco_mesh_compression":{"bufferView":0,"attributes":{"POSITION":0}}}"#,
            "",
            "",
        ),
    ] {
        let e = read_mesh_bytes("d.glb", bytes.as_bytes()).unwrap_err();
        assert!(matches!(e, MeshIoError::Unsupported { .. }), "{e:?}");
        let s = e.to_string();
        assert!(s.contains("KHR_draco_mesh_compression") && s.contains("export it without Draco compression"), "{s}");
    }
    let s = err("m.gltf", quad_doc(&[0, 1, 2], "", "", r#","extensionsRequired":["EXT_meshopt_compression"]"#));
    assert!(s.contains("requires the glTF extension EXT_meshopt_compression"), "{s}");
}

#[test]
fn bad_documents_are_errors() {
    // Index out of range: a typed error naming face and vertex.
    match read_mesh_bytes("q.gltf", quad_doc(&[0, 1, 2, 0, 2, 9], "", "", "").as_bytes()) {
        Err(MeshIoError::FaceIndexOutOfRange { face: 1, vertex: 9, vertex_count: 4, .. }) => {}
        other => panic!("{other:?}"),
    }
    let quad = quad_doc(&[0, 1, 2], "", "", "");
    let cases: &[(&str, String)] = &[
        // Accessor beyond its view; view beyond its buffer; a huge count that is not there.
        ("go past the end of buffer view", quad.replace(r#""count":4,"#, r#""count":5,"#)),
        (
            "goes past the end of buffer",
            quad.replace(r#"{"buffer":0,"byteLength":48}"#, r#"{"buffer":0,"byteLength":4800}"#),
        ),
        ("go past the end", quad.replace(r#""count":4,"#, r#""count":4000000000000,"#)),
        (
            "byteStride",
            quad.replace(r#"{"buffer":0,"byteLength":48}"#, r#"{"buffer":0,"byteLength":48,"byteStride":4}"#),
        ),
        ("POSITION is accessor 7", quad.replace(r#""POSITION":0"#, r#""POSITION":7"#)),
        ("invalid glTF", quad.replace(r#""indices":1"#, r#""indices":3"#)),
        ("invalid glTF", quad.replace(r#","min":[0,0,0]"#, "")),
        ("fewer than its byteLength", quad.replace(r#""byteLength":60,"#, r#""byteLength":90,"#)),
        ("not VEC3", quad.replace(r#""type":"VEC3""#, r#""type":"VEC2""#)),
        ("base64", quad.replace("base64,", "base64,!!")),
        ("not base64", quad.replace(";base64,", ",")),
        (
            "not affine",
            quad.replace(
                r#""nodes":[{"mesh":0}]"#,
                r#""nodes":[{"mesh":0,"matrix":[1,0,0,1,0,1,0,0,0,0,1,0,0,0,0,1]}]"#,
            ),
        ),
        ("http://x/a.bin", quad.replacen("data:application/octet-stream;base64,", "http://x/a.bin#", 1)),
        (
            "only when reading the .gltf from a file",
            quad.replacen("data:application/octet-stream;base64,", "a.bin#", 1),
        ),
        ("glTF version 1.0", r#"{"asset":{"version":"1.0"},"meshes":{"m":{}}}"#.to_string()),
        ("not a glTF 2.0 document", r#"{"asset":{"version":"2.0"},"meshes":5}"#.to_string()),
        ("not valid glTF JSON", r#"{"asset":{"version":"2.0"}"#.to_string()),
        ("not valid glTF JSON", r#"{"asset":{"version":"2.0"}} trailing"#.to_string()),
        ("neither the GLB magic", "[1, 2]".to_string()),
    ];
    for (want, text) in cases {
        let s = err("q.gltf", text.as_bytes());
        assert!(s.contains(want), "want {want:?}: {s}");
    }
    // Non-finite positions.
    let mut bin = f32s(&[[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    bin.extend(u32s(&[0, 1, 2]));
    let body = r#""bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":12}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                     {"bufferView":1,"componentType":5125,"count":3,"type":"SCALAR"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#;
    assert!(err("n.gltf", doc(&bin, body)).contains("non-finite"));
}

#[test]
fn instancing_is_bounded_by_the_cap() {
    // 2000 nodes placing the same mesh make 8000 vertices: refused under a small cap, read under the default.
    let nodes: Vec<String> = (0..2000).map(|_| r#"{"mesh":0}"#.to_string()).collect();
    let roots: Vec<String> = (0..2000).map(|i| i.to_string()).collect();
    let text = quad_doc(&[0, 1, 2], "", "", "").replace(
        r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#,
        &format!(r#""nodes":[{}],"scenes":[{{"nodes":[{}]}}]"#, nodes.join(","), roots.join(",")),
    );
    let small = ReadLimits { max_bytes: 50_000, allow_empty: false };
    let e = read_mesh_bytes_with("i.gltf", text.as_bytes(), &small).unwrap_err().to_string();
    assert!(e.contains("input cap") && e.contains("--max-input-mib"), "{e}");
    assert_eq!(ok("i.gltf", text.as_bytes()).mesh.positions.len(), 8000);
}

#[test]
fn external_buffers_beside_the_file() {
    let dir = std::env::temp_dir().join(format!("cde-gltf-external-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bin = f32s(&QUAD);
    bin.extend(u32s(&[0, 1, 2, 0, 2, 3]));
    std::fs::write(dir.join("quad data.bin"), &bin).unwrap();
    let text = quad_doc(&[0, 1, 2, 0, 2, 3], "", "", "");
    let start = text.find("data:").unwrap();
    let end = start + text[start..].find('"').unwrap();
    let external = format!("{}quad%20data.bin{}", &text[..start], &text[end..]);
    let path = dir.join("quad.gltf");
    std::fs::write(&path, &external).unwrap();
    let m = load(&path);
    assert_eq!(m.mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    // A cap smaller than file + buffer: refused.
    let limits = ReadLimits { max_bytes: external.len() as u64 + 10, allow_empty: false };
    let e = sw::io::read_mesh_file_with(&path, &limits).unwrap_err();
    assert!(matches!(e, MeshIoError::TooLarge { .. }), "{e:?}");
    // Missing or short buffer file: errors naming it.
    std::fs::write(dir.join("quad data.bin"), &bin[..40]).unwrap();
    assert!(read_mesh_file(&path).unwrap_err().to_string().contains("fewer than its byteLength"));
    std::fs::remove_file(dir.join("quad data.bin")).unwrap();
    assert!(read_mesh_file(&path).unwrap_err().to_string().contains("quad data.bin"));
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------------------------------------
// Malformed containers: errors at every length and under byte flips, never a panic.

fn small_glb() -> Vec<u8> {
    let mut m = sw::generate::sphere(3, 4);
    m.colors = Some(vec![[1, 2, 3]; m.positions.len()]);
    let mut bytes = Vec::new();
    write_glb(&m, &mut bytes).unwrap();
    bytes
}

#[test]
fn truncated_glb_is_an_error_at_every_length() {
    let glb = small_glb();
    for n in 0..glb.len() {
        let r = read_mesh_bytes("t.glb", &glb[..n]);
        assert!(r.is_err(), "{n} of {} bytes read", glb.len());
    }
    // Trailing bytes too.
    let mut longer = glb.clone();
    longer.extend([0; 4]);
    assert!(err("t.glb", &longer).contains("after the"));
    if let Ok(dir) = sw::corpus::gltf_dir() {
        let teapot = std::fs::read(dir.join("teapot.glb")).unwrap();
        for n in (0..teapot.len()).step_by(997).chain(teapot.len() - 8..teapot.len()) {
            assert!(read_mesh_bytes("t.glb", &teapot[..n]).is_err(), "{n}");
        }
        let cheese = std::fs::read(dir.join("cheese.gltf")).unwrap();
        for n in (0..cheese.len()).step_by(4099) {
            assert!(read_mesh_bytes("c.gltf", &cheese[..n]).is_err(), "{n}");
        }
    }
}

#[test]
fn flipped_bytes_never_panic() {
    let glb = small_glb();
    for i in 0..glb.len() {
        for x in [0x01u8, 0x80, 0xff] {
            let mut b = glb.clone();
            b[i] ^= x;
            let _ = read_mesh_bytes("f.glb", &b);
        }
    }
    let gltf = {
        let mut v = Vec::new();
        write_gltf(&sw::generate::sphere(3, 4), &mut v).unwrap();
        v
    };
    for i in 0..gltf.len() {
        let mut b = gltf.clone();
        b[i] = b"0:9\"{}[],-"[i % 10];
        let _ = read_mesh_bytes("f.gltf", &b);
    }
}

#[test]
fn names_pick_glb_or_json_by_content() {
    let glb = small_glb();
    assert_eq!(ok("x.gltf", &glb).format, MeshFormat::Glb);
    let mut json = Vec::new();
    write_gltf(&sw::generate::sphere(3, 4), &mut json).unwrap();
    assert_eq!(ok("x.glb", &json).format, MeshFormat::Gltf);
    // gzip too, as for every format.
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut gz, &glb).unwrap();
    let gz = gz.finish().unwrap();
    let m = ok("x.glb.gz", &gz);
    assert!(m.gzipped && m.format == MeshFormat::Glb);
    // GLB version 1 and garbage after a GLB magic.
    let mut v1 = glb.clone();
    v1[4] = 1;
    assert!(err("x.glb", &v1).contains("GLB version 1"));
    assert!(err("x.glb", b"glTF\x02\x00\x00\x00\x08\x00\x00\x00").contains("too few"));
}
