//! Helpers of the readers' strictness and limits tests: limits, readers that count, trickle or never
//! end, error messages checked against the project's standard, small PLY files.

use std::io::{self, Read};

use sw::io::{read_mesh_bytes, LoadedMesh, MeshIoError, ReadLimits};

pub const MIB: u64 = 1 << 20;

pub fn limits(max_bytes: u64) -> ReadLimits {
    ReadLimits { max_bytes, allow_empty: false }
}

/// A reader that counts the bytes it gave.
pub struct Counting<R> {
    pub inner: R,
    pub given: u64,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.given += n as u64;
        Ok(n)
    }
}

/// A reader that gives `data` one byte per call.
pub struct Trickle<'a>(pub &'a [u8]);

impl Read for Trickle<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match (self.0.split_first(), buf.first_mut()) {
            (Some((&b, rest)), Some(slot)) => {
                *slot = b;
                self.0 = rest;
                Ok(1)
            }
            _ => Ok(0),
        }
    }
}

/// A reader that gives `prefix`, then repeats `data` forever.
pub struct Cycle {
    pub prefix: Vec<u8>,
    pub data: Vec<u8>,
    pub at: usize,
}

impl Cycle {
    pub fn new(prefix: &[u8], data: &[u8]) -> Cycle {
        Cycle { prefix: prefix.to_vec(), data: data.to_vec(), at: 0 }
    }
}

impl Read for Cycle {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        for b in buf.iter_mut() {
            *b = if self.at < self.prefix.len() {
                self.prefix[self.at]
            } else {
                self.data[(self.at - self.prefix.len()) % self.data.len()]
            };
            self.at += 1;
        }
        Ok(buf.len())
    }
}

/// The error's message, checked against the project's standard: one line, under 200 characters,
/// starting with the name, no Debug text.
pub fn message(name: &str, r: Result<LoadedMesh, MeshIoError>) -> String {
    match r {
        Ok(m) => panic!(
            "{name}: expected an error, got {} vertices, {} triangles",
            m.mesh.vertex_count(),
            m.mesh.triangle_count()
        ),
        Err(e) => {
            let s = e.to_string();
            assert!(s.starts_with(&format!("{name}: ")), "{s}");
            assert!(!s.contains('\n') && s.len() < 200, "{s:?} ({} chars)", s.len());
            assert!(!s.contains("{ ") && !s.contains("kind:"), "Debug text in {s:?}");
            s
        }
    }
}

pub fn bytes_err(name: &str, data: &[u8]) -> String {
    message(name, read_mesh_bytes(name, data))
}

pub fn bytes_ok(name: &str, data: &[u8]) -> LoadedMesh {
    read_mesh_bytes(name, data).unwrap_or_else(|e| panic!("{e}"))
}

pub const XYZ: &str = "property float x\nproperty float y\nproperty float z\n";
pub const FACE_LIST: &str = "property list uchar int vertex_indices\n";

pub fn ascii_ply(nv: usize, nf: usize, body: &str) -> String {
    format!("ply\nformat ascii 1.0\nelement vertex {nv}\n{XYZ}element face {nf}\n{FACE_LIST}end_header\n{body}")
}

pub const TETRA_BODY: &str = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n";

/// A small binary PLY: 3 vertices, 1 face.
pub fn binary_ply(big_endian: bool) -> Vec<u8> {
    let fmt = if big_endian { "binary_big_endian" } else { "binary_little_endian" };
    let mut b =
        format!("ply\nformat {fmt} 1.0\nelement vertex 3\n{XYZ}element face 1\n{FACE_LIST}end_header\n").into_bytes();
    for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            b.extend_from_slice(&if big_endian { c.to_be_bytes() } else { c.to_le_bytes() });
        }
    }
    b.push(3);
    for v in [0i32, 1, 2] {
        b.extend_from_slice(&if big_endian { v.to_be_bytes() } else { v.to_le_bytes() });
    }
    b
}
