//! Fuzz target for the mesh readers (`sw::io`).
//!
//! The first byte picks how the rest is read:
//!   bits 0..=1  format: 0 `.ply`, 1 `.obj`, 2 `.off`, 3 `.ply` (PLY has the most structure)
//!   bit  2      the name ends in `.gz`
//!   bit  3      feed the rest as it is (raw gzip, or raw bytes named `.gz`); when clear, the target
//!               gzips the rest itself if the name ends in `.gz`, so the fuzzer reaches the parsers
//!               behind the decompressor
//!   bits 4..=5  reader chunk size for `read_mesh_from`: 1, 3, 4096 bytes, or all at once
//!   bit  6      `allow_empty`
//!   bit  7      a 4 KiB cap instead of 1 MiB (the cap's edge)
//!
//! Checked: no panic; memory stays bounded (run with `-rss_limit_mb`); `read_mesh_from` in chunks
//! and `read_mesh_bytes_with` on the whole input agree (the incremental sniffer never changes what
//! is accepted, nor the mesh); what is accepted has triangles in range, finite coordinates,
//! consistent counts and a face unless `allow_empty`; it compresses with the default options (or
//! is refused for a reason a valid mesh may have: a box that overflows `f64`, a size beyond the
//! format) and decodes back to the triangle count the compressor reports.

#![no_main]

use std::io::Read;

use libfuzzer_sys::fuzz_target;
use sw::encode::EncodeError;
use sw::io::{read_mesh_bytes_with, read_mesh_from, ReadLimits};

/// Gives the data in pieces of at most `n` bytes.
struct Pieces<'a> {
    data: &'a [u8],
    n: usize,
}

impl Read for Pieces<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let k = self.n.min(buf.len()).min(self.data.len());
        buf[..k].copy_from_slice(&self.data[..k]);
        self.data = &self.data[k..];
        Ok(k)
    }
}

/// A gzip member holding `data` in stored (uncompressed) deflate blocks: no compressor needed,
/// and the decompressor still runs in full (header, blocks, CRC and length check).
fn gzip_stored(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 255];
    let mut chunks = data.chunks(0xffff).peekable();
    if chunks.peek().is_none() {
        out.extend_from_slice(&[1, 0, 0, 0xff, 0xff]);
    }
    while let Some(c) = chunks.next() {
        out.push(chunks.peek().is_none() as u8);
        let len = c.len() as u16;
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(&(!len).to_le_bytes());
        out.extend_from_slice(c);
    }
    out.extend_from_slice(&sw::format::stream_crc(data).to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out
}

fuzz_target!(|input: &[u8]| {
    let Some((&p, rest)) = input.split_first() else { return };
    let ext = ["ply", "obj", "off", "ply"][(p & 3) as usize];
    let named_gz = p & 4 != 0;
    let raw = p & 8 != 0;
    let piece = [1, 3, 4096, usize::MAX][(p >> 4 & 3) as usize];
    let limits = ReadLimits {
        max_bytes: if p & 0x80 != 0 { 4 << 10 } else { 1 << 20 },
        allow_empty: p & 0x40 != 0,
    };
    let name = format!("fuzz.{ext}{}", if named_gz { ".gz" } else { "" });
    let gzipped;
    let data: &[u8] = if named_gz && !raw {
        gzipped = gzip_stored(rest);
        &gzipped
    } else {
        rest
    };

    let whole = read_mesh_bytes_with(&name, data, &limits);
    let chunked = read_mesh_from(&name, Pieces { data, n: piece }, &limits);
    let loaded = match (whole, chunked) {
        (Ok(a), Ok(b)) => {
            assert_eq!(a, b, "whole and chunked reads differ");
            a
        }
        (Err(a), Err(b)) => {
            for e in [a.to_string(), b.to_string()] {
                assert!(e.starts_with(&format!("{name}: ")), "{e}");
                assert!(!e.contains('\n'), "multi-line error {e:?}");
            }
            return;
        }
        (a, b) => panic!(
            "whole read {:?} but chunked ({piece}) {:?}",
            a.map(|m| m.mesh.triangle_count()).map_err(|e| e.to_string()),
            b.map(|m| m.mesh.triangle_count()).map_err(|e| e.to_string())
        ),
    };

    let m = &loaded.mesh;
    let n = m.positions.len();
    assert!(m.triangles.iter().flatten().all(|&v| (v as usize) < n), "index out of range");
    assert!(m.positions.iter().flatten().all(|c| c.is_finite()), "non-finite coordinate");
    assert!(m.colors.as_ref().is_none_or(|c| c.len() == n), "colour count");
    assert!(limits.allow_empty || !m.triangles.is_empty(), "faceless mesh without allow_empty");
    assert!(loaded.faces_skipped <= loaded.faces_read && loaded.polygons_fanned <= loaded.faces_read);
    assert!(loaded.input_bytes <= limits.max_bytes);
    assert!(m.triangles.len() >= loaded.faces_read - loaded.faces_skipped);

    match sw::compress(m, &Default::default()) {
        Ok(enc) => {
            let dec = sw::decode_all(&enc.bytes).unwrap_or_else(|e| panic!("compressed stream does not decode: {e}"));
            assert_eq!(dec.stats.triangles, enc.stats.triangles as u64, "decoded triangles vs compressor");
            assert_eq!(dec.faces.len(), enc.stats.triangles, "decoded faces vs compressor");
            assert!(dec.mesh.positions.iter().flatten().all(|c| c.is_finite()), "decoded non-finite");
        }
        Err(EncodeError::ExtentOverflow { .. } | EncodeError::GridOverflow { .. } | EncodeError::TooLarge { .. }) => {}
        Err(e) => panic!("an accepted mesh does not compress: {e}"),
    }
});
