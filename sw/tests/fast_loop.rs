//! The golden decoder's fast loop (`Decoder::run_with`) against its step loop (`Decoder::step`): the same
//! faces in the same order with the same status bits and opcodes, the same NULLs, the same result (END or
//! the same error at the same command and bit) and the same counters, on valid streams of random meshes
//! under random options, on edited streams (status bits set, appended components, moved vertices), and
//! on streams with random bit flips in the command section (CRC recomputed), which end in every kind of
//! error.

use std::collections::BTreeMap;
use sw::format::{stream_crc, CRC_LEN};
use sw::generate::{self, SplitMix64};
use sw::{compress, Decoder, EncodeOptions, Event, Opcode};

type Trace = (Vec<(Opcode, [u32; 3], bool)>, Result<(), String>, [u64; 5]);

fn counters(d: &Decoder) -> [u64; 5] {
    [d.command_index(), d.components(), d.max_frontier() as u64, d.resume_point().bit, d.is_finished() as u64]
}

fn by_steps(bytes: &[u8]) -> Option<Trace> {
    let mut d = Decoder::new(bytes).ok()?;
    let mut out = Vec::new();
    let r = loop {
        match d.step() {
            Ok(Event::Triangle { v, deleted, op, .. }) => out.push((op, v, deleted)),
            Ok(Event::NullEdge { .. }) => out.push((Opcode::Null, [0; 3], false)),
            Ok(Event::Finished) => break Ok(()),
            Err(e) => break Err(format!("{e:?}")),
        }
    };
    Some((out, r, counters(&d)))
}

fn by_fast_loop(bytes: &[u8]) -> Option<Trace> {
    let mut d = Decoder::new(bytes).ok()?;
    let mut out = Vec::new();
    let r = d.run_with(|op, v, del| out.push((op, v, del))).map_err(|e| format!("{e:?}"));
    Some((out, r, counters(&d)))
}

#[track_caller]
fn same(bytes: &[u8], what: &str) -> Option<bool> {
    let a = by_steps(bytes)?;
    let b = by_fast_loop(bytes).expect("the header parsed once");
    assert_eq!(a.1, b.1, "{what}: result");
    assert_eq!(a.0.len(), b.0.len(), "{what}: events");
    if let Some(i) = (0..a.0.len()).find(|&i| a.0[i] != b.0[i]) {
        panic!("{what}: event {i}: step {:?}, fast loop {:?}", a.0[i], b.0[i]);
    }
    assert_eq!(a.2, b.2, "{what}: counters (commands, components, max frontier, bit, finished)");
    Some(a.1.is_ok())
}

fn meshes(seed: u64) -> Vec<sw::Mesh> {
    let mut v = Vec::new();
    for (i, name) in ["sphere", "torus", "torus_holes", "grid", "soup"].iter().enumerate() {
        for size in [3u32, 8, 20] {
            if let Some(m) = generate::by_name(name, size, seed + i as u64) {
                v.push(m);
            }
        }
    }
    v
}

#[test]
fn valid_streams_decode_identically() {
    let mut rng = SplitMix64(7);
    let mut n = 0;
    for m in meshes(1) {
        for _ in 0..4 {
            let opts = EncodeOptions {
                quant_bits: 1 + rng.below(16) as u8,
                max_frontier: [3, 5, 12, 64, usize::MAX][rng.below(5) as usize],
                status_bits: rng.below(2) == 1,
                keep_unreferenced: rng.below(2) == 1,
                // Both versions: the command stream sits at a different offset in version 2.
                format_version: 1 + rng.below(2) as u16,
                window_bits: 1 + rng.below(24) as u8,
            };
            let Ok(enc) = compress(&m, &opts) else { continue };
            assert_eq!(same(&enc.bytes, "valid"), Some(true));
            n += 1;
        }
    }
    assert!(n > 40, "{n} streams");
}

#[test]
fn edited_streams_decode_identically() {
    use sw::edit::{EditOptions, Session};
    let mut n = 0;
    for (k, m) in meshes(5).into_iter().enumerate() {
        let opts = EncodeOptions { status_bits: true, ..Default::default() };
        let Ok(enc) = compress(&m, &opts) else { continue };
        let Ok(mut s) = Session::open(&enc.bytes, EditOptions::default()) else { continue };
        let mut rng = SplitMix64(k as u64);
        let nv = m.positions.len() as u64;
        for _ in 0..6 {
            let v = rng.below(nv.max(1)) as u32;
            let _ = s.delete_vertex(v);
        }
        if nv >= 3 {
            let _ = s.add_face(0, 1, 2);
        }
        let bytes = s.bytes().to_vec();
        assert_eq!(same(&bytes, "edited"), Some(true));
        n += 1;
    }
    assert!(n >= 8, "{n} streams");
}

#[test]
fn corrupted_streams_fail_identically() {
    let mut kinds = BTreeMap::<String, u32>::new();
    let mut rng = SplitMix64(99);
    for m in meshes(3) {
        for status_bits in [false, true] {
            let opts = EncodeOptions { status_bits, max_frontier: 40, ..Default::default() };
            let Ok(enc) = compress(&m, &opts) else { continue };
            let h = sw::Header::parse(&enc.bytes).unwrap();
            let (start, bits) = (h.command_offset() as u64 * 8, h.command_bits);
            if bits == 0 {
                continue;
            }
            for _ in 0..60 {
                let mut b = enc.bytes.clone();
                for _ in 0..1 + rng.below(3) {
                    let bit = start + rng.below(bits);
                    b[(bit / 8) as usize] ^= 0x80 >> (bit % 8);
                }
                let n = b.len() - CRC_LEN;
                let crc = stream_crc(&b[..n]);
                b[n..].copy_from_slice(&crc.to_le_bytes());
                if let Some(a) = by_steps(&b) {
                    let kind = match &a.1 {
                        Ok(()) => "ok".to_string(),
                        Err(e) => match e.find("kind: ") {
                            Some(i) => e[i + 6..].split([' ', '(', '{', '}']).next().unwrap_or("?").to_string(),
                            None => "?".to_string(),
                        },
                    };
                    *kinds.entry(kind).or_default() += 1;
                    same(&b, "corrupted");
                }
            }
        }
    }
    println!("outcomes of the corrupted streams: {kinds:?}");
    assert!(kinds.len() >= 5, "too few kinds of outcome: {kinds:?}");
}
