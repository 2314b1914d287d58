//! The mesh readers' strictness (issue 11, item 8): a reader accepts only what its format allows. Every
//! reproduction from the issue is here; each passed (wrongly) before. Bounded reading (item 1) is in
//! `bounded_reading.rs`.

use sw::io::{read_mesh_bytes, read_mesh_bytes_with, read_mesh_from, MeshIoError, ReadLimits};

mod common;
use common::mesh_io::gzip;
use common::readers::*;

// ---------------------------------------------------------------------------------------------
// Item 8: strict parsing. Each of these was accepted before.

#[test]
fn ply_body_must_match_the_header() {
    // The case: the header declares 2 vertices, the body holds 4 and 2 faces. The vertex
    // lines 3 and 4 used to be read as faces ("0 1 0": no corners) and the rest ignored.
    let text = ascii_ply(2, 2, TETRA_BODY);
    let msg = bytes_err("short.ply", text.as_bytes());
    assert_eq!(msg, "short.ply: line 12: face 0 has more values than the header declares");

    // Extra tokens on a record, in vertices and in faces.
    let msg = bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("1 0 0", "1 0 0 7", 1)).as_bytes());
    assert_eq!(msg, "x.ply: line 11: vertex 1 has more values than the header declares");
    let msg = bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("3 0 2 1", "3 0 2 1 3", 1)).as_bytes());
    assert!(msg.contains("face 0 has more values"), "{msg}");
    // Too few values, and a list shorter than its count.
    assert!(bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("1 0 0", "1 0", 1)).as_bytes())
        .contains("vertex 1 has fewer values"));
    assert!(bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("3 0 2 1", "4 0 2 1", 1)).as_bytes())
        .contains("face 0"));
    // A value that is not of its type.
    assert!(bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("3 0 2 1", "3 0 2 1.5", 1)).as_bytes())
        .contains("bad int value \"1.5\""));
    assert!(bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("3 0 2 1", "256 0 2 1", 1)).as_bytes())
        .contains("bad uchar value \"256\""));

    // Trailing garbage after the last element.
    let msg = bytes_err("t.ply", ascii_ply(4, 2, &format!("{TETRA_BODY}garbage\n")).as_bytes());
    assert_eq!(msg, "t.ply: line 16: data after the last element the header declares");
    // Trailing whitespace is fine.
    assert_eq!(
        bytes_ok("t.ply", ascii_ply(4, 2, &format!("{TETRA_BODY}\n \r\n\n")).as_bytes()).mesh.triangle_count(),
        2
    );

    // Binary: trailing bytes are an error, except one line end.
    for big in [false, true] {
        let b = binary_ply(big);
        assert_eq!(bytes_ok("b.ply", &b).mesh.triangle_count(), 1);
        for end in [&b"\n"[..], b"\r\n"] {
            assert_eq!(bytes_ok("b.ply", &[&b[..], end].concat()).mesh.triangle_count(), 1);
        }
        for junk in [&b"\n\n"[..], b"x", b"\0\0\0\0"] {
            let msg = bytes_err("b.ply", &[&b[..], junk].concat());
            assert_eq!(msg, format!("b.ply: {} bytes after the last element the header declares", junk.len()));
        }
    }
}

#[test]
fn ply_header_is_strict() {
    let body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    for (header, want) in [
        ("ply extra\nformat ascii 1.0\n", "PLY magic line"),
        ("ply\nformat ascii 2.0\n", "unsupported: PLY version \"2.0\""),
        ("ply\nformat ascii 1.0\nbogus\n", "unknown keyword \"bogus\""),
        ("ply\nformat ascii 1.0\n\n", "empty line"),
        ("ply\nformat ascii 1.0\nformat ascii 1.0\n", "a second format line"),
        ("ply\nformat ascii 1.0\nproperty float x\n", "property before any element"),
        ("ply\nformat ascii 1.0\nelement vertex 3 4\n", "expected element <name> <count>"),
    ] {
        let text = format!("{header}element vertex 3\n{XYZ}element face 1\n{FACE_LIST}end_header\n{body}");
        let msg = bytes_err("h.ply", text.as_bytes());
        assert!(msg.contains(want), "{header:?}: {msg}");
    }
    let dup = format!(
        "ply\nformat ascii 1.0\nelement vertex 3\n{XYZ}property float x\nelement face 1\n{FACE_LIST}end_header\n{body}"
    );
    assert!(bytes_err("h.ply", dup.as_bytes()).contains("a second property \"x\""));
    let no_format = format!("ply\nelement vertex 3\n{XYZ}end_header\n{body}");
    assert!(bytes_err("h.ply", no_format.as_bytes()).contains("no format line"));
}

#[test]
fn random_bytes_are_not_an_obj() {
    // The case: 4 KB of random bytes named .obj gave an empty stream.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let bytes: Vec<u8> = (0..4096)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as u8
        })
        .collect();
    let msg = bytes_err("r.obj", &bytes);
    assert!(msg.contains("binary data") && msg.contains("not an OBJ file"), "{msg}");
    // Also through the allow-everything limits and gzip.
    let lax = ReadLimits { allow_empty: true, ..Default::default() };
    assert!(message("r.obj", read_mesh_bytes_with("r.obj", &bytes, &lax)).contains("binary data"));
    assert!(message("r.obj.gz", read_mesh_bytes_with("r.obj.gz", &gzip(&bytes), &lax)).contains("binary data"));
    // One NUL in an otherwise fine file.
    assert_eq!(
        bytes_err("n.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\0f 1 2 3\n"),
        "n.obj: binary data (byte 0x00) at byte 24, not an OBJ file"
    );
    assert!(bytes_err("n.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\x01\n").contains("not an OFF file"));
    let ply = ascii_ply(4, 2, TETRA_BODY).replace("3 0 1 3", "3 0 1 3\x7f");
    assert!(bytes_err("n.ply", ply.as_bytes()).contains("not an ascii PLY body"));
}

#[test]
fn obj_corners_must_be_well_formed() {
    let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    // The case.
    let msg = bytes_err("c.obj", format!("{head}f 1/ 2/x/ 3//\n").as_bytes());
    assert_eq!(msg, "c.obj: line 4: face 0: bad corner \"1/\" (expected v, v/vt, v//vn or v/vt/vn)");
    for bad in ["2/x/", "3//", "1/2/3/4", "1//x", "/1", "1x", "1/1.5", ""] {
        let line = format!("{head}f 1 2 {bad} 3\n");
        if bad.is_empty() {
            continue;
        }
        assert!(bytes_err("c.obj", line.as_bytes()).contains("bad corner"), "{bad}");
    }
    for good in ["f 1 2 3", "f 1/1 2/2 3/3", "f 1//1 2//2 3//3", "f 1/1/1 2/2/2 3/3/3", "f -3/-1 -2/-1 -1/-1"] {
        assert_eq!(bytes_ok("c.obj", format!("{head}{good}\n").as_bytes()).mesh.triangles, vec![[0, 1, 2]], "{good}");
    }
    // Vertices: 3, 4 (w) or 6 (colour) values only.
    for bad in ["v 0 0 0 1 1", "v 0 0 0 1 1 1 1", "v 0 0 0 x"] {
        assert!(bytes_err("v.obj", format!("{bad}\n{head}f 1 2 3\n").as_bytes()).contains("line 1"), "{bad}");
    }
    assert_eq!(bytes_ok("w.obj", format!("v 0 0 0 1\n{head}f 1 2 3\n").as_bytes()).mesh.vertex_count(), 4);
}

#[test]
fn obj_unknown_statements_are_counted() {
    let text = "# c\nmtllib a.mtl\no x\ng y\ns 1\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
                frobnicate 1 2\nf 1 2 3\nl 1 2\nwhatever\nfrobnicate again\n";
    let m = bytes_ok("u.obj", text.as_bytes());
    assert_eq!(m.statements_skipped, 3);
    assert_eq!(m.first_skipped, Some((12, "frobnicate".to_string())));
    assert_eq!(m.mesh.triangle_count(), 1);
    let m = bytes_ok("k.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\ng a\nf 1 2 3\n");
    assert_eq!((m.statements_skipped, m.first_skipped), (0, None));
}

#[test]
fn off_counts_and_trailing_tokens_are_strict() {
    let ok_text = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(bytes_ok("o.off", ok_text.as_bytes()).mesh.triangle_count(), 1);
    for (bad, want) in [
        ("OFF\n3 1 0 9\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "unexpected \"9\" after the counts"),
        ("OFF\n3 1 x\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "bad edge count"),
        ("OFF\n3 1 0\n0 0 0 5\n1 0 0\n0 1 0\n3 0 1 2\n", "vertex 0 has 1 values after its coordinates"),
        ("OFF\n3 1 0\n0 0 0 1 0 0 0 1 0\n3 0 1 2\n", "vertex 0 has 6 values"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 9 9\n", "face 0 has 2 unexpected values"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 red\n", "face 0 has 1 unexpected values"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", "after the last face"),
        ("COFF\n3 1 0\n0 0 0 1 2\n1 0 0\n0 1 0\n3 0 1 2\n", "expected a colour (3 or 4 values)"),
        ("COFF\n3 1 0\n0 0 0 1 2 x\n1 0 0\n0 1 0\n3 0 1 2\n", "bad number \"x\""),
    ] {
        let msg = bytes_err("o.off", bad.as_bytes());
        assert!(msg.contains(want), "{bad:?}: {msg}");
    }
    // What the format allows: face colours (1, 3 or 4 values), vertex colours with COFF, texture
    // coordinates with STOFF, comments anywhere.
    for good in [
        "OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 7\n",
        "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 0.5 0.5 0.5 1 # rgba\n",
        "COFF\n3 1 0\n0 0 0 1 2 3\n1 0 0 1 2 3 255\n0 1 0 9 9 9\n3 0 1 2\n",
        "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n",
        "STCOFF\n3 1 0\n0 0 0 1 2 3 0 0\n1 0 0 1 2 3 4 1 0\n0 1 0 0 1\n3 0 1 2\n",
    ] {
        assert_eq!(bytes_ok("o.off", good.as_bytes()).mesh.triangle_count(), 1, "{good:?}");
    }
}

#[test]
fn a_mesh_without_faces_needs_allow_empty() {
    let allow = ReadLimits { allow_empty: true, ..Default::default() };
    let cases: [(&str, &[u8], usize); 5] = [
        ("e.obj", b"", 0),
        ("p.obj", b"v 0 0 0\nv 1 0 0\n", 0),
        ("s.obj", b"v 0 0 0\nv 1 0 0\nf 1 2\n", 1),
        ("p.off", b"OFF\n2 0 0\n0 0 0\n1 0 0\n", 0),
        (
            "p.ply",
            b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n",
            0,
        ),
    ];
    for (name, data, skipped) in cases {
        let msg = message(name, read_mesh_from(name, data, &ReadLimits::default()));
        if skipped == 0 {
            assert_eq!(msg, format!("{name}: no faces (use --allow-empty to accept a mesh without faces)"));
        } else {
            assert_eq!(
                msg,
                format!("{name}: no faces with 3 or more corners (1 skipped) (use --allow-empty to accept a mesh without faces)")
            );
        }
        assert!(matches!(read_mesh_bytes_with(name, data, &ReadLimits::default()), Err(MeshIoError::Empty { .. })));
        let m = read_mesh_from(name, data, &allow).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.mesh.triangle_count(), 0);
        // The permissive pure form accepts it, as it always did.
        assert_eq!(read_mesh_bytes(name, data).unwrap().mesh, m.mesh);
    }
}

/// The `read_mesh` fuzz target's hand seeds (fuzz/corpus/read_mesh/seed-*) are meshes its first
/// byte's settings accept, so the fuzzer starts from inputs that reach every reader's end.
#[test]
fn fuzz_seeds_are_accepted() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/read_mesh");
    let Ok(entries) = std::fs::read_dir(&dir) else { return };
    let mut seen = 0;
    for e in entries {
        let path = e.unwrap().path();
        if !path.file_name().unwrap().to_string_lossy().starts_with("seed-") {
            continue;
        }
        let input = std::fs::read(&path).unwrap();
        let (&p, rest) = input.split_first().unwrap();
        // The target's first byte: format, .gz, raw, (chunking), allow_empty, small cap.
        let ext = ["ply", "obj", "off", "ply"][(p & 3) as usize];
        let named_gz = p & 4 != 0;
        let data = if named_gz && p & 8 == 0 { gzip(rest) } else { rest.to_vec() };
        let name = format!("seed.{ext}{}", if named_gz { ".gz" } else { "" });
        let limits =
            ReadLimits { max_bytes: if p & 0x80 != 0 { 4 << 10 } else { 1 << 20 }, allow_empty: p & 0x40 != 0 };
        read_mesh_bytes_with(&name, &data, &limits).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        seen += 1;
    }
    assert!(seen >= 10, "{seen} seeds in {}", dir.display());
}
