//! Tests of `sw::io` on malformed input: it must be an error, quickly, without a panic.

use std::time::Instant;

use sw::io::{read_mesh_bytes, write_obj, write_ply};

mod common;
use common::mesh_io::*;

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
    for (name, full) in
        [("t.ply", ply_bin.clone()), ("t.ply", ply_ascii.into_bytes()), ("t.off", off.as_bytes().to_vec())]
    {
        read_mesh_bytes(name, &full).unwrap();
        // Every cut before the end of the last value is an error (all values here are one
        // digit, or binary, so no shorter prefix is a different valid file).
        let needed = full.len() - full.iter().rev().take_while(|b| b.is_ascii_whitespace()).count();
        for n in 0..needed {
            assert!(read_mesh_bytes(name, &full[..n]).is_err(), "{name} cut at {n} of {} should fail", full.len());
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
    err("h.off", b"OFF\n3 99999999999999999999 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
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
        ("m.off", b"COFF 3 1\n0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9\n3 0 1 2 1 1 1\n".to_vec()),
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
                let byte =
                    if next() % 2 == 0 { interesting[(next() as usize) % interesting.len()] } else { next() as u8 };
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
