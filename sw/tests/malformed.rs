//! Malformed streams: every corruption of a real compressed stream is rejected with a typed error, never a
//! panic, a hang or a header-sized allocation; a decoder that failed stays failed.
//!
//! No bit pattern of a command is written here: every corruption starts from a stream `sw::compress` made,
//! so the tests survive changes to the code table. Where a corruption should get past the integrity check,
//! the CRC-32 is recomputed (crc32fast over all bytes but the last 4, stored little-endian in the last 4).
//!
//! Header corruptions are in `malformed_headers.rs`.

use std::collections::BTreeMap;

use sw::decode::Event;
use sw::format::{CommandError, CommandErrorKind, CRC_LEN, HEADER_LEN};
use sw::{decode_all, generate, Decoder, FormatError, Header, Mesh, Opcode, StreamError};

mod common;
use common::streams::*;

#[test]
fn unmodified_samples_decode() {
    for s in all_samples() {
        decode_checked(&s.bytes).unwrap_or_else(|e| panic!("{}: {e}", s.name));
    }
    let soup = decode_all(&soup_with_old(false)).unwrap();
    assert!(soup.stats.histogram[&Opcode::Old] > 0);
    let empty = decode_all(&encode(&Mesh::default(), false, 1 << 20)).unwrap();
    assert_eq!(empty.stats.triangles, 0);
}

#[test]
fn every_strict_prefix_is_rejected() {
    for s in all_samples() {
        let n = s.bytes.len();
        for len in 0..n {
            let p = &s.bytes[..len];
            let e = decode_checked(p).expect_err(&format!("{}: prefix of {len} bytes decoded", s.name));
            match e {
                StreamError::Format(FormatError::TooShort { len: l }) => {
                    assert!(len < HEADER_LEN + CRC_LEN && l == len, "{}: {len}: {e}", s.name)
                }
                StreamError::Format(FormatError::LengthMismatch { actual, expected }) => {
                    assert!(len >= HEADER_LEN + CRC_LEN, "{}: {len}: {e}", s.name);
                    assert_eq!((actual, expected), (len as u64, n as u64), "{}", s.name);
                }
                e => panic!("{}: prefix of {len} bytes: unexpected {e}", s.name),
            }
        }
    }
}

/// Cuts the command stream (header's command_bits lowered to match, CRC recomputed): the decoder must
/// report the cut inside the command stream, never decode it.
#[test]
fn every_truncated_command_stream_is_rejected() {
    let mut hist = BTreeMap::<String, u64>::new();
    for s in all_samples() {
        let h = header_of(&s.bytes);
        let coff = h.command_offset();
        for bits in 0..h.command_bits {
            let mut hh = h;
            hh.command_bits = bits;
            let cmd_bytes = bits.div_ceil(8) as usize;
            let mut b = s.bytes[..coff + cmd_bytes].to_vec();
            b.extend_from_slice(&[0; CRC_LEN]);
            b[..HEADER_LEN].copy_from_slice(&hh.to_bytes());
            fix_crc(&mut b);
            let e = decode_checked(&b).expect_err(&format!("{}: {bits} command bits decoded", s.name));
            let name = match &e {
                StreamError::Command(c) => kind_name(&c.kind),
                StreamError::Format(f @ FormatError::BadHeader { .. }) => format_name(f),
                e => panic!("{}: cut at {bits}: unexpected {e}", s.name),
            };
            *hist.entry(name).or_default() += 1;
        }
    }
    print_histogram("truncated command streams", &hist);
    assert!(hist.contains_key("Truncated"), "{hist:?}");
}

#[test]
fn bit_flips_with_stale_crc_fail_the_integrity_check() {
    let mut hist = BTreeMap::<String, u64>::new();
    for s in small_samples() {
        for bit in 0..s.bytes.len() * 8 {
            let b = flip(&s.bytes, bit);
            let e = decode_checked(&b).expect_err(&format!("{}: flip {bit} decoded with a stale CRC", s.name));
            let StreamError::Format(f) = &e else { panic!("{}: flip {bit}: {e}", s.name) };
            if bit >= HEADER_LEN * 8 {
                assert!(matches!(f, FormatError::CrcMismatch { .. }), "{}: flip {bit}: {e}", s.name);
            }
            *hist.entry(format_name(f)).or_default() += 1;
        }
    }
    print_histogram("single-bit flips, CRC left stale", &hist);
}

#[test]
fn bit_flips_with_recomputed_crc_are_typed_errors_or_consistent() {
    let mut cmd_hist = BTreeMap::<String, u64>::new();
    let mut other_hist = BTreeMap::<String, u64>::new();
    for s in small_samples() {
        let h = header_of(&s.bytes);
        let cmd_start = h.command_offset() * 8;
        let cmd_end = cmd_start + h.command_bits as usize;
        for bit in 0..(s.bytes.len() - CRC_LEN) * 8 {
            let mut b = flip(&s.bytes, bit);
            fix_crc(&mut b);
            let r = decode_checked(&b);
            let in_commands = (cmd_start..cmd_end).contains(&bit);
            let name = match &r {
                Ok(()) => "Ok".to_string(),
                Err(StreamError::Command(c)) => kind_name(&c.kind),
                Err(StreamError::Format(f)) => {
                    assert!(
                        !matches!(f, FormatError::CrcMismatch { .. }),
                        "{}: flip {bit}: CRC was recomputed",
                        s.name
                    );
                    format_name(f)
                }
            };
            if in_commands {
                assert!(!matches!(r, Err(StreamError::Format(_))), "{}: command flip {bit}: {r:?}", s.name);
                *cmd_hist.entry(name).or_default() += 1;
            } else {
                if bit >= HEADER_LEN * 8 {
                    // Vertex array and padding bits carry no structure: the stream still decodes.
                    assert!(r.is_ok(), "{}: flip {bit} outside the header and commands: {r:?}", s.name);
                }
                *other_hist.entry(name).or_default() += 1;
            }
        }
    }
    print_histogram("single-bit flips in the command stream, CRC recomputed", &cmd_hist);
    print_histogram("single-bit flips elsewhere, CRC recomputed", &other_hist);
    let kinds = cmd_hist.keys().filter(|k| *k != "Ok").count();
    assert!(kinds >= 5, "only {kinds} distinct command error kinds: {cmd_hist:?}");
    for k in ["Truncated", "CountMismatch"] {
        assert!(cmd_hist.contains_key(k), "no {k} among {cmd_hist:?}");
    }
    let structural = [
        "BadOpcode",
        "RefOutOfRange",
        "OldOutOfRange",
        "TooManyVertices",
        "FrontierTooShort",
        "NoComponent",
        "UnexpectedStart",
    ];
    assert!(structural.iter().filter(|k| cmd_hist.contains_key(**k)).count() >= 2, "{cmd_hist:?}");
}

#[test]
fn failed_decoder_stays_failed() {
    // A command error: the first error repeats on every later step, unchanged.
    let s = encode(&generate::torus_with_holes(8, 4, 1, 2), true, 1 << 20);
    let h = header_of(&s);
    let mut hh = h;
    hh.max_frontier = 3;
    let b = with_header(&s, &hh);
    let mut d = Decoder::new(&b).unwrap();
    let first = loop {
        match d.step() {
            Ok(Event::Finished) => panic!("decoded with a lowered max_frontier"),
            Ok(_) => {}
            Err(e) => break e,
        }
    };
    assert!(matches!(first.kind, CommandErrorKind::FrontierOverflow { .. }));
    let (bit, cmd) = (d.bit(), d.command_index());
    for _ in 0..10 {
        assert_eq!(d.step(), Err(first.clone()));
    }
    assert_eq!((d.bit(), d.command_index()), (bit, cmd), "a failed decoder does not move");

    // Every flipped command bit that fails: same error again.
    let cmd_start = h.command_offset() * 8;
    let mut failures = 0;
    for bit in cmd_start..cmd_start + h.command_bits as usize {
        let mut b = flip(&s, bit);
        fix_crc(&mut b);
        let mut d = Decoder::new(&b).unwrap();
        for _ in 0..8 * b.len() + 100 {
            match d.step() {
                Ok(Event::Finished) => break,
                Ok(_) => {}
                Err(e) => {
                    failures += 1;
                    assert_eq!(d.step(), Err(e.clone()));
                    assert_eq!(d.step(), Err(e));
                    break;
                }
            }
        }
    }
    assert!(failures > 10);
}

/// Random command-stream bodies behind a valid header (counts fixed up from CountMismatch so the
/// END checks are reached): a deterministic miniature of the fuzz target's raw-body mode.
#[test]
fn random_command_bodies_are_typed_errors_or_consistent() {
    use sw::command::{write_command, CodeContext, Command, Corner};
    let mut rng = generate::SplitMix64(0xbad_c0de);
    let mut hist = BTreeMap::<String, u64>::new();
    for _ in 0..4000 {
        let p = rng.next_u64();
        let vertex_count = (p >> 16) as u32 % 20;
        let params = BodyParams {
            flags: p as u16 & 3,
            quant_bits: 1 + (p >> 8) as u8 % 16,
            vertex_count,
            isolated: if p >> 44 & 3 == 0 { (p >> 48) as u32 % (vertex_count + 1) } else { 0 },
            max_frontier: (p >> 24) as u32 % 12,
        };
        // Mostly behind a seed triangle (written by the library's encoder): otherwise nearly every body
        // would only meet NoComponent.
        let mut w = sw::bits::BitWriter::new();
        if p >> 40 & 3 != 0 {
            let ctx = CodeContext { status_bits: params.flags & sw::format::FLAG_STATUS_BITS != 0, vertex_id_bits: 1 };
            write_command(&mut w, &ctx, &Command::Start { status: false, corners: [Corner::New; 3] });
        }
        for _ in 0..1 + rng.below(24) {
            w.write(rng.next_u64() & 0xff, 8);
        }
        let (body, len) = w.finish();
        let bits = len.saturating_sub((p >> 32) % 8);
        let r = body_stream_decode(&params, |_| (body.clone(), bits));
        *hist.entry(r).or_default() += 1;
    }
    print_histogram("random command bodies", &hist);
    assert!(hist.len() >= 4, "{hist:?}");
}

/// Random sequences of well-formed commands, written by the library's own encoder, behind a valid
/// header: they get past the prefix codes and exercise the frontier semantics (the fuzz target's
/// structured mode).
#[test]
fn random_command_sequences_are_typed_errors_or_consistent() {
    use sw::command::{write_command, CodeContext, Command, Corner};
    let mut rng = generate::SplitMix64(0x5eed_f00d);
    let mut hist = BTreeMap::<String, u64>::new();
    for _ in 0..6000 {
        let p = rng.next_u64();
        let params = BodyParams {
            flags: p as u16 & 1,
            quant_bits: 4,
            vertex_count: 3 + (p >> 8) as u32 % 24,
            isolated: if p >> 40 & 3 == 0 { 1 + (p >> 44) as u32 % 3 } else { 0 },
            max_frontier: if p >> 16 & 1 == 0 { 0 } else { 3 + (p >> 20) as u32 % 8 },
        };
        let n = 1 + rng.below(40) as usize;
        let mut cmds = Vec::with_capacity(n + 2);
        for i in 0..n {
            let status = rng.below(4) == 0;
            let c = match rng.below(if i == 0 { 1 } else { 20 }) {
                0 => {
                    let mut corners = [Corner::New; 3];
                    for c in &mut corners {
                        if rng.below(6) == 0 {
                            *c = Corner::Old(rng.below(4) as u32);
                        }
                    }
                    Command::Start { status, corners }
                }
                1..=7 => Command::New { status },
                8 | 9 => Command::CloseRight { status },
                10 | 11 => Command::CloseLeft { status },
                12 => Command::CloseBoth { status },
                13 | 14 => Command::Null,
                15 | 16 => {
                    // Distances 0 and 1 are the current edge and have no code.
                    let m = rng.below(8) as i64;
                    let offset = if rng.below(2) == 0 { m + 2 } else { -(m + 1) };
                    Command::Ref { status, offset, kill_right: rng.below(3) == 0, kill_left: rng.below(3) == 0 }
                }
                17 | 18 => Command::Old { status, vertex: rng.below(6) as u32 },
                _ => Command::End,
            };
            cmds.push(c);
        }
        cmds.push(Command::End);
        let r = body_stream_decode(&params, |h| {
            let ctx = CodeContext { status_bits: h.status_bits(), vertex_id_bits: h.vertex_id_bits() };
            let mut w = sw::bits::BitWriter::new();
            for c in &cmds {
                let c = match *c {
                    Command::Old { status, vertex } => {
                        Command::Old { status, vertex: vertex & ((1 << ctx.vertex_id_bits) - 1) }
                    }
                    c => c,
                };
                write_command(&mut w, &ctx, &c);
            }
            w.finish()
        });
        *hist.entry(r).or_default() += 1;
    }
    print_histogram("random command sequences", &hist);
    assert!(hist.len() >= 6, "{hist:?}");
    assert!(hist.contains_key("Ok"), "{hist:?}");
}

struct BodyParams {
    flags: u16,
    quant_bits: u8,
    vertex_count: u32,
    /// Faceless vertices at the end of the vertex array (at most vertex_count).
    isolated: u32,
    /// 0: as large as the header allows (command_count + 3).
    max_frontier: u32,
}

/// Builds header + vertex array + a command body (`body_for` returns its bytes and bit length; it is
/// called again when the vertex count, and so the vertex-id width, changes) + CRC, as the fuzz target
/// does, and decodes it, fixing the header's counts from CountMismatch errors. Returns the outcome.
fn body_stream_decode(p: &BodyParams, mut body_for: impl FnMut(&Header) -> (Vec<u8>, u64)) -> String {
    // Fields not set here (any added later) keep a real empty stream's values.
    let mut h = header_of(&encode(&Mesh::default(), false, 1 << 20));
    h.flags = p.flags;
    h.quant_bits = p.quant_bits;
    h.bbox_min = [0.0; 3];
    h.bbox_max = [1.0; 3];
    h.vertex_count = p.vertex_count;
    h.isolated_vertices = p.isolated.min(p.vertex_count);
    (h.triangle_count, h.command_count, h.component_count, h.max_frontier, h.command_bits) = (0, 0, 0, 0, 0);
    let mut last = String::new();
    for _ in 0..6 {
        let (body, bits) = body_for(&h);
        h.command_bits = bits;
        if h.command_count as u64 > bits || h.command_count == 0 {
            h.command_count = bits as u32;
        }
        h.triangle_count = h.triangle_count.min(h.command_count);
        h.component_count = h.component_count.min(h.triangle_count);
        let limit = h.command_count + 3;
        h.max_frontier = if p.max_frontier == 0 { limit } else { p.max_frontier.min(limit) };
        let mut b = h.to_bytes().to_vec();
        b.resize(HEADER_LEN + h.vertex_array_bytes() as usize, 0x5a);
        b.extend_from_slice(&body[..bits.div_ceil(8) as usize]);
        b.extend_from_slice(&[0; CRC_LEN]);
        fix_crc(&mut b);
        match decode_checked(&b) {
            Ok(()) => return "Ok".into(),
            Err(StreamError::Command(CommandError {
                kind: CommandErrorKind::CountMismatch { what, found, .. },
                ..
            })) => {
                last = format!("CountMismatch({what})");
                let found = found as u32;
                match what {
                    // Vertices introduced by NEW: the isolated ones follow them.
                    "vertices" => h.vertex_count = found + h.isolated_vertices,
                    "triangles" => h.triangle_count = found,
                    "commands" => h.command_count = found.max(1),
                    "components" => h.component_count = found,
                    _ => return last,
                }
            }
            Err(StreamError::Command(c)) => return kind_name(&c.kind),
            Err(StreamError::Format(f)) => return format_name(&f),
        }
    }
    last
}

/// Inputs the fuzzer found (whole streams, hex). None so far; each must be rejected or decode consistently.
#[test]
fn fuzz_regressions() {
    let cases: &[&str] = &[];
    for hex in cases {
        let bytes: Vec<u8> =
            (0..hex.len()).step_by(2).map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap()).collect();
        let _ = decode_checked(&bytes);
    }
}
