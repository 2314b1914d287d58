//! Malformed version 2 streams: header fields of their own, the vertex section and the override section,
//! cut at every length and flipped bit by bit. Every one is a typed error or a valid decode, never a panic.

use sw::edit::{EditOp, EditOptions, Session};
use sw::format::{FormatError, CRC_LEN, HEADER_LEN_V2};
use sw::{compress, decode_all, generate, EncodeOptions, Header, StreamError};

fn fix_crc(b: &mut [u8]) {
    let n = b.len() - CRC_LEN;
    let crc = crc32fast::hash(&b[..n]);
    b[n..].copy_from_slice(&crc.to_le_bytes());
}

fn patched(bytes: &[u8], at: usize, with: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at..at + with.len()].copy_from_slice(with);
    fix_crc(&mut b);
    b
}

/// Version 2 samples: plain, with colours, with status bits and isolated vertices, with overrides.
fn samples() -> Vec<(String, Vec<u8>)> {
    let v2 = |status_bits, keep| EncodeOptions {
        format_version: 2,
        status_bits,
        keep_unreferenced: keep,
        ..Default::default()
    };
    let mut coloured = generate::sphere(8, 16);
    coloured.colors = Some((0..coloured.positions.len()).map(|i| [i as u8, 200, (3 * i) as u8]).collect());
    let mut isolated = generate::torus_with_holes(16, 8, 3, 2);
    isolated.positions.push([0.5, 0.5, 0.5]);
    let mut out = vec![
        ("sphere8".to_string(), compress(&generate::sphere(8, 16), &v2(false, false)).unwrap().bytes),
        ("coloured".to_string(), compress(&coloured, &v2(false, false)).unwrap().bytes),
        ("isolated+status".to_string(), compress(&isolated, &v2(true, true)).unwrap().bytes),
        ("soup60".to_string(), compress(&generate::random_soup(60, 120, 3), &v2(false, false)).unwrap().bytes),
    ];
    // Moved vertices: an override section of three records.
    let mut s = Session::open(&out[1].1, EditOptions::default()).unwrap();
    let h = *s.header();
    for v in [3, 40, 7] {
        s.apply(&EditOp::MoveVertex { v, to: (h.bbox_min[0], h.bbox_min[1], h.bbox_max[2]) }).unwrap();
    }
    assert_eq!(Header::parse(s.bytes()).unwrap().override_count, 3);
    out.push(("overrides".to_string(), s.bytes().to_vec()));
    out
}

fn decodes_or_fails_cleanly(b: &[u8]) -> Result<(), StreamError> {
    decode_all(b).map(|_| ())
}

#[test]
fn samples_decode() {
    for (name, b) in samples() {
        let h = Header::parse(&b).unwrap();
        assert_eq!(h.version, 2, "{name}");
        decode_all(&b).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn version2_header_fields_are_checked() {
    for (name, b) in samples() {
        for w in [0u8, 25, 255] {
            let x = patched(&b, 9, &[w]);
            assert!(
                matches!(Header::parse(&x), Err(FormatError::BadHeader { field: "window_bits", .. })),
                "{name}: window {w}"
            );
        }
        for at in (10..16).chain(108..112) {
            let x = patched(&b, at, &[1]);
            assert!(
                matches!(Header::parse(&x), Err(FormatError::BadHeader { field: "reserved", .. })),
                "{name}: byte {at}"
            );
        }
        let h = Header::parse(&b).unwrap();
        let x = patched(&b, 104, &(h.vertex_count + 1).to_le_bytes());
        assert!(matches!(Header::parse(&x), Err(FormatError::BadHeader { field: "override_count", .. })), "{name}");
        for vb in [0u64, u64::MAX, h.vertex_bits + 1_000_000] {
            let x = patched(&b, 96, &vb.to_le_bytes());
            assert!(
                matches!(Header::parse(&x), Err(FormatError::BadHeader { field: "vertex_bits", .. })),
                "{name}: {vb}"
            );
        }
        // A declared length needs the whole version 2 header.
        assert!(matches!(Header::declared_len(&b[..100]), Err(FormatError::TooShort { .. })), "{name}");
        assert_eq!(Header::declared_len(&b[..HEADER_LEN_V2]).unwrap(), b.len() as u64, "{name}");
    }
}

#[test]
fn cut_streams_fail_cleanly() {
    for (name, b) in samples() {
        for len in 0..b.len() {
            let mut x = b[..len].to_vec();
            if len >= CRC_LEN {
                fix_crc(&mut x);
            }
            assert!(decodes_or_fails_cleanly(&x).is_err(), "{name}: cut at {len}");
        }
    }
}

#[test]
fn flipped_vertex_and_override_bits_fail_cleanly_or_decode() {
    let mut bad_vertex = 0;
    for (name, b) in samples() {
        let h = Header::parse(&b).unwrap();
        let sections = [(h.vertex_array_offset(), h.command_offset()), (h.override_offset(), b.len() - CRC_LEN)];
        for (lo, hi) in sections {
            for bit in lo * 8..hi * 8 {
                let mut x = b.clone();
                x[bit / 8] ^= 0x80 >> (bit % 8);
                fix_crc(&mut x);
                match decodes_or_fails_cleanly(&x) {
                    Ok(()) => {}
                    Err(StreamError::Format(FormatError::BadVertex { .. })) => bad_vertex += 1,
                    Err(e) => panic!("{name}: bit {bit}: unexpected {e}"),
                }
            }
        }
    }
    // Widths beyond range, values outside the grid, leftover bits and override order are all met.
    assert!(bad_vertex > 100, "{bad_vertex}");
}

#[test]
fn override_ids_must_increase() {
    let (_, b) = samples().pop().unwrap();
    let h = Header::parse(&b).unwrap();
    // Swap the first two records' ids: 3 and 7 (the section is sorted: 3, 7, 40).
    let idb = h.vertex_id_bits() as usize;
    let rec = idb + 3 * h.quant_bits as usize;
    let mut x = b.clone();
    let base = h.override_offset() * 8;
    let get =
        |x: &[u8], at: usize| (0..idb).fold(0u32, |v, i| v << 1 | ((x[(at + i) / 8] >> (7 - (at + i) % 8)) & 1) as u32);
    let put = |x: &mut [u8], at: usize, v: u32| {
        for i in 0..idb {
            let bitpos = at + i;
            let m = 0x80u8 >> (bitpos % 8);
            if v >> (idb - 1 - i) & 1 == 1 {
                x[bitpos / 8] |= m
            } else {
                x[bitpos / 8] &= !m
            }
        }
    };
    let (a, c) = (get(&x, base), get(&x, base + rec));
    assert_eq!((a, c), (3, 7));
    put(&mut x, base, c);
    put(&mut x, base + rec, a);
    fix_crc(&mut x);
    assert!(matches!(decode_all(&x), Err(StreamError::Format(FormatError::BadVertex { .. }))));
}
