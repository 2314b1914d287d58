//! Sample streams that `sw::compress` made, and helpers to corrupt and decode them (the malformed-stream
//! tests). They are format version 1 streams: the tests address its layout (a 96-byte header, the raw
//! vertex array); version 2's are in malformed_v2.rs.

use std::collections::BTreeMap;

use sw::decode::Event;
use sw::format::{CommandErrorKind, CRC_LEN, HEADER_LEN};
use sw::{compress, decode_all, generate, Decoder, EncodeOptions, FormatError, Header, Mesh, Opcode, StreamError};

pub struct Sample {
    pub name: String,
    pub bytes: Vec<u8>,
}

pub fn encode(mesh: &Mesh, status_bits: bool, max_frontier: usize) -> Vec<u8> {
    let opts = EncodeOptions { status_bits, max_frontier, format_version: 1, ..Default::default() };
    compress(mesh, &opts).expect("generated meshes compress").bytes
}

/// A mesh with faceless vertices, compressed keeping them as isolated records.
pub fn with_isolated(status_bits: bool) -> Vec<u8> {
    let mut m = generate::sphere(3, 5);
    m.positions.extend([[0.25, 0.5, 0.75], [2.0, -1.0, 0.0], [-0.5, 0.5, 0.5]]);
    let opts = EncodeOptions { status_bits, keep_unreferenced: true, format_version: 1, ..Default::default() };
    let bytes = compress(&m, &opts).expect("compresses").bytes;
    assert_eq!(header_of(&bytes).isolated_vertices, 3);
    bytes
}

/// A random soup small enough for bit-flip sweeps whose stream contains OLD commands.
pub fn soup_with_old(status_bits: bool) -> Vec<u8> {
    for seed in 0..200 {
        let bytes = encode(&generate::random_soup(12, 24, seed), status_bits, 1 << 20);
        let d = decode_all(&bytes).unwrap();
        if d.stats.histogram.get(&Opcode::Old).copied().unwrap_or(0) > 0 {
            return bytes;
        }
    }
    panic!("no small random soup produced an OLD command");
}

pub fn coloured_sphere() -> Mesh {
    let mut m = generate::sphere(3, 5);
    m.colors = Some((0..m.positions.len()).map(|i| [(i * 37) as u8, (i * 91) as u8, (i * 13) as u8]).collect());
    m
}

/// Small streams for the full bit-flip sweeps.
pub fn small_samples() -> Vec<Sample> {
    let s = |name: &str, bytes: Vec<u8>| Sample { name: name.to_string(), bytes };
    vec![
        s("empty", encode(&Mesh::default(), false, 1 << 20)),
        s("sphere+status", encode(&generate::sphere(3, 5), true, 1 << 20)),
        s("torus", encode(&generate::torus(6, 3), false, 1 << 20)),
        s("torus_holes+status", encode(&generate::torus_with_holes(8, 4, 1, 2), true, 1 << 20)),
        s("grid_holes", encode(&generate::grid_with_holes(4, 4, 1, 7), false, 1 << 20)),
        s("soup_old", soup_with_old(false)),
        s("soup_old+status", soup_with_old(true)),
        s("sphere_colours", encode(&coloured_sphere(), false, 1 << 20)),
        s("torus_frontier4", encode(&generate::torus_with_holes(8, 4, 1, 2), false, 4)),
        s("sphere_isolated+status", with_isolated(true)),
    ]
}

/// The small samples plus a few larger ones (for prefixes and header corruptions).
pub fn all_samples() -> Vec<Sample> {
    let mut v = small_samples();
    let s = |name: &str, bytes: Vec<u8>| Sample { name: name.to_string(), bytes };
    v.push(s("empty+status", encode(&Mesh::default(), true, 1 << 20)));
    v.push(s("one_quad+status", encode(&generate::grid_with_holes(1, 1, 0, 0), true, 1 << 20)));
    v.push(s("sphere8", encode(&generate::sphere(8, 16), false, 1 << 20)));
    v.push(s("torus_holes16+status", encode(&generate::torus_with_holes(16, 8, 3, 2), true, 1 << 20)));
    v.push(s("soup60", encode(&generate::random_soup(60, 120, 3), false, 1 << 20)));
    v.push(s("sphere_isolated", with_isolated(false)));
    v
}

// ---------------------------------------------------------------------------------------------------
// Helpers

pub fn fix_crc(bytes: &mut [u8]) {
    let n = bytes.len() - CRC_LEN;
    let crc = crc32fast::hash(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
}

pub fn header_of(bytes: &[u8]) -> Header {
    Header::parse(bytes).expect("sample header parses")
}

/// Rewrites the header (keeping the body) and recomputes the CRC.
pub fn with_header(bytes: &[u8], h: &Header) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[..HEADER_LEN].copy_from_slice(&h.to_bytes());
    fix_crc(&mut b);
    b
}

/// Patches raw header bytes at `offset` and recomputes the CRC.
pub fn patch(bytes: &[u8], offset: usize, new: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[offset..offset + new.len()].copy_from_slice(new);
    fix_crc(&mut b);
    b
}

pub fn kind_name(k: &CommandErrorKind) -> String {
    let s = format!("{k:?}");
    s.split([' ', '{', '(']).next().unwrap().to_string()
}

pub fn format_name(e: &FormatError) -> String {
    let s = format!("{e:?}");
    let base = s.split([' ', '{', '(']).next().unwrap().to_string();
    match e {
        FormatError::BadHeader { field, .. } => format!("{base}({field})"),
        _ => base,
    }
}

/// Decodes with the step loop, under a watchdog, checking that a failed decoder stays failed and a
/// finished one stays finished. Returns the header and the face count, or the error.
pub fn step_loop(bytes: &[u8]) -> Result<(Header, u64), StreamError> {
    let mut d = Decoder::new(bytes)?;
    let h = *d.header();
    let limit = 8 * bytes.len() as u64 + 100;
    let mut steps = 0u64;
    let mut faces = 0u64;
    loop {
        steps += 1;
        assert!(steps <= limit, "watchdog: {steps} steps on a {}-byte stream", bytes.len());
        match d.step() {
            Ok(Event::Triangle { .. }) => faces += 1,
            Ok(Event::NullEdge { .. }) => {}
            Ok(Event::Finished) => {
                assert_eq!(d.step(), Ok(Event::Finished), "a finished decoder stays finished");
                return Ok((h, faces));
            }
            Err(e) => {
                for _ in 0..2 {
                    assert_eq!(d.step().as_ref(), Err(&e), "a failed decoder stays failed");
                }
                return Err(e.into());
            }
        }
    }
}

/// Decodes both ways; they must agree. On success the result must be self-consistent with the header.
pub fn decode_checked(bytes: &[u8]) -> Result<(), StreamError> {
    let all = decode_all(bytes);
    let stepped = step_loop(bytes);
    match (&all, &stepped) {
        (Ok(d), Ok((h, faces))) => {
            assert_eq!(d.stats.triangles, h.triangle_count as u64, "triangle count vs header");
            assert_eq!(d.faces.len() as u64, *faces);
            assert_eq!(d.stats.vertices, h.vertex_count as u64);
            assert_eq!(d.mesh.positions.len(), h.vertex_count as usize);
            assert_eq!(d.stats.commands, h.command_count as u64);
            assert_eq!(d.stats.components, h.component_count as u64);
            assert!(d.stats.max_frontier <= h.max_frontier as u64);
            assert!(d.faces.iter().all(|(t, _)| t.iter().all(|&v| v < h.vertex_count)));
            Ok(())
        }
        (Err(a), Err(b)) => {
            assert_eq!(a, b, "decode_all and the step loop disagree");
            all.map(|_| ())
        }
        _ => panic!("decode_all {:?} but the step loop {:?}", all.map(|_| ()), stepped.map(|_| ())),
    }
}

pub fn flip(bytes: &[u8], bit: usize) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[bit / 8] ^= 0x80 >> (bit % 8);
    b
}

pub fn print_histogram(title: &str, h: &BTreeMap<String, u64>) {
    eprintln!("{title}:");
    for (k, n) in h {
        eprintln!("  {k:<32} {n}");
    }
}
