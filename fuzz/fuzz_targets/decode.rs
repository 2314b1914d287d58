//! Fuzz target for the golden decoder.
//!
//! Every input is used three ways:
//!  1. as a whole stream, fed to `decode_all` and to the `Decoder::step` loop;
//!  2. as a command-stream body behind a valid header and vertex array with a correct CRC, so that the
//!     fuzzer is not stopped by the integrity check: bytes 0..4 are header parameters, the rest is the
//!     command stream;
//!  3. bytes 4.. as a sequence of structured commands, written with the library's own encoder
//!     (`sw::command::write_command`), behind the same header: valid-looking streams that reach deep into
//!     the frontier semantics.
//!
//! In 2 and 3 the header's counts start loose and are fixed up from each `CountMismatch` the decoder
//! reports (a few re-runs), so the END checks and the Ok path are reachable.
//!
//! Parameter bytes (see also `seedgen`):
//!   p0: bit 0 status bits, bit 1 colours, bits 2..=4 padding bits cut from the body's last byte,
//!       bits 5..=7 isolated (faceless) vertices at the end of the vertex array
//!   p1: vertex count, low 8 bits
//!   p2: bits 0..=3 quant_bits - 1, bits 4..=7 vertex count bits 8..=11
//!   p3: max_frontier (0: as large as the header allows, command_count + 3)
//!
//! Every stream of 2 and 3 that decodes is also re-coded as format version 2 (`to_version2`, a window
//! from p3): it must decode to the same mesh and faces, and with one bit of its vertex section flipped
//! it must decode or fail with a typed error.
//!
//! Any panic is a bug: the decoder must return a typed error for every input, a step must consume input
//! (watchdog: steps <= 8 * input bits + 100), a failed decoder stays failed, and an Ok decode must be
//! consistent with its header.

#![no_main]

use libfuzzer_sys::fuzz_target;
use sw::bits::BitWriter;
use sw::command::{write_command, CodeContext, Command, Corner};
use sw::decode::Event;
use sw::format::{id_bits, CommandError, CommandErrorKind, CRC_LEN, HEADER_LEN};
use sw::{decode_all, Decoder, Header, StreamError};

/// Decodes both ways, checking every invariant; panics on any violation.
fn check_stream(bytes: &[u8]) -> Result<(), StreamError> {
    let all = decode_all(bytes);
    let stepped = step_loop(bytes);
    match (&all, &stepped) {
        (Ok(d), Ok((h, faces))) => {
            assert_eq!(d.stats.triangles, h.triangle_count as u64, "triangle count vs header");
            assert_eq!(d.faces.len() as u64, *faces, "decode_all vs step loop faces");
            assert_eq!(d.stats.vertices, h.vertex_count as u64);
            assert_eq!(d.mesh.positions.len(), h.vertex_count as usize);
            assert_eq!(d.stats.commands, h.command_count as u64);
            assert_eq!(d.stats.components, h.component_count as u64);
            assert!(d.stats.max_frontier <= h.max_frontier as u64, "frontier beyond max_frontier");
            assert!(d.faces.iter().all(|(t, _)| t.iter().all(|&v| v < h.vertex_count)), "vertex out of range");
            Ok(())
        }
        (Err(a), Err(b)) => {
            assert_eq!(a, b, "decode_all and the step loop disagree");
            all.map(|_| ())
        }
        // The step loop decodes commands only; a version 2 stream's vertex section is decoded by
        // decode_all (and version2_values, which must fail alike).
        (Err(e @ StreamError::Format(sw::FormatError::BadVertex { .. })), Ok(_)) => {
            assert_eq!(sw::decode::version2_values(bytes).err().as_ref(), Some(e), "vertex section errors disagree");
            all.map(|_| ())
        }
        _ => panic!("decode_all {:?} but the step loop {:?}", all.map(|_| ()), stepped.map(|_| ())),
    }
}

fn step_loop(bytes: &[u8]) -> Result<(Header, u64), StreamError> {
    let mut d = Decoder::new(bytes)?;
    let h = *d.header();
    let limit = 8 * bytes.len() as u64 + 100;
    let mut steps = 0u64;
    let mut faces = 0u64;
    loop {
        steps += 1;
        if steps > limit {
            panic!("watchdog: {steps} steps on a {}-byte stream (a hang)", bytes.len());
        }
        match d.step() {
            Ok(Event::Triangle { .. }) => faces += 1,
            Ok(Event::NullEdge { .. }) => {}
            Ok(Event::Finished) => {
                assert_eq!(d.step(), Ok(Event::Finished), "a finished decoder stays finished");
                return Ok((h, faces));
            }
            Err(e) => {
                let (bit, cmd) = (d.bit(), d.command_index());
                assert_eq!(d.step().as_ref(), Err(&e), "a failed decoder stays failed");
                assert_eq!((d.bit(), d.command_index()), (bit, cmd), "a failed decoder does not move");
                return Err(e.into());
            }
        }
    }
}

struct Params {
    flags: u16,
    pad: u64,
    vertex_count: u32,
    isolated: u32,
    quant_bits: u8,
    max_frontier: u32,
}

impl Params {
    fn new(p: &[u8]) -> Params {
        Params {
            flags: p[0] as u16 & 3,
            pad: (p[0] >> 2 & 7) as u64,
            vertex_count: p[1] as u32 | ((p[2] >> 4) as u32) << 8,
            isolated: (p[0] >> 5) as u32,
            quant_bits: 1 + (p[2] & 15),
            max_frontier: p[3] as u32,
        }
    }
}

/// Builds header + vertex array + `body` (its first `command_bits` bits) + CRC, fixing the header's
/// counts from the decoder's CountMismatch reports. `body_for` re-makes the body when the vertex count
/// (and so the vertex-id width) changes.
fn run_with_header(p: &Params, mut body_for: impl FnMut(&Header) -> (Vec<u8>, u64)) {
    // Fields not set here (any added later) keep a real (empty) stream's values.
    let mut h = base_header();
    h.flags = p.flags;
    h.quant_bits = p.quant_bits;
    h.bbox_min = [-1.0, 0.0, 0.5];
    h.bbox_max = [1.0, 2.0, 0.5];
    h.vertex_count = p.vertex_count;
    h.isolated_vertices = p.isolated.min(p.vertex_count);
    (h.triangle_count, h.command_count, h.component_count, h.max_frontier, h.command_bits) = (0, 0, 0, 0, 0);
    let mut buf = Vec::new();
    for _ in 0..6 {
        let (body, bits) = body_for(&h);
        h.command_bits = bits;
        if h.command_count as u64 > bits || h.command_count == 0 {
            h.command_count = bits.min(u32::MAX as u64) as u32;
        }
        h.triangle_count = h.triangle_count.min(h.command_count);
        h.component_count = h.component_count.min(h.triangle_count);
        let limit = h.command_count.saturating_add(3);
        h.max_frontier = if p.max_frontier == 0 { limit } else { p.max_frontier.min(limit) };

        buf.clear();
        buf.extend_from_slice(&h.to_bytes());
        let varray = h.vertex_array_bytes() as usize;
        buf.extend((0..varray).map(|i| (i as u8).wrapping_mul(151) ^ 0x5a));
        buf.extend_from_slice(&body[..bits.div_ceil(8) as usize]);
        let crc = sw::format::stream_crc(&buf); // crc32fast::hash of everything before the CRC
        buf.extend_from_slice(&crc.to_le_bytes());
        debug_assert!(buf.len() >= HEADER_LEN + CRC_LEN);

        match check_stream(&buf) {
            Ok(()) => {
                version2(&buf, p);
                return;
            }
            Err(StreamError::Command(CommandError { kind: CommandErrorKind::CountMismatch { what, found, .. }, .. })) => {
                let found = found.min(u32::MAX as u64) as u32;
                match what {
                    // Vertices introduced by NEW; the isolated ones follow them in the array.
                    "vertices" => h.vertex_count = found.saturating_add(h.isolated_vertices),
                    "triangles" => h.triangle_count = found,
                    "commands" => h.command_count = found.max(1),
                    "components" => h.component_count = found,
                    _ => return,
                }
            }
            _ => return,
        }
    }
}

/// The stream `v1` (which decodes) as format version 2: the same mesh and faces; and with a bit of its
/// vertex section flipped, a decode or a typed error.
fn version2(v1: &[u8], p: &Params) {
    let h = Header::parse(v1).expect("decoded above");
    let varray = &v1[h.vertex_array_offset()..h.command_offset()];
    let values: Vec<[u32; 6]> = (0..h.vertex_count)
        .map(|i| {
            let (q, c) = sw::decode::read_vertex_record(&h, varray, i).expect("in range");
            let c = c as u32;
            [q[0], q[1], q[2], (c >> 10) & 31, (c >> 5) & 31, c & 31]
        })
        .collect();
    let window = 1 + (p.max_frontier % 24) as u8;
    let v2 = sw::encode::to_version2(v1, &values, window);
    let (a, b) = (decode_all(v1).expect("decoded above"), decode_all(&v2).expect("version 2 of a valid stream"));
    assert!(a.mesh == b.mesh && a.faces == b.faces, "version 2 decodes differently");
    let h2 = Header::parse(&v2).expect("version 2 header");
    let bits = (h2.command_offset() - h2.vertex_array_offset()) * 8;
    if bits > 0 {
        let bit = (v1.len() * 131 + p.vertex_count as usize) % bits;
        let mut x = v2.clone();
        x[h2.vertex_array_offset() + bit / 8] ^= 0x80 >> (bit % 8);
        let n = x.len() - CRC_LEN;
        let crc = sw::format::stream_crc(&x[..n]);
        x[n..].copy_from_slice(&crc.to_le_bytes());
        let _ = check_stream(&x);
    }
}

/// The header of a real stream (of the empty mesh), for the fields the target does not set.
fn base_header() -> Header {
    static BASE: std::sync::OnceLock<Header> = std::sync::OnceLock::new();
    *BASE.get_or_init(|| {
        let bytes = sw::compress(&sw::Mesh::default(), &Default::default()).expect("empty mesh compresses").bytes;
        Header::parse(&bytes).expect("empty stream header parses")
    })
}

/// Mode 3: bytes as structured commands, written by the library's encoder.
fn structured(bytes: &[u8]) -> Vec<Command> {
    let mut cmds = Vec::new();
    let mut i = 0;
    let next = |i: &mut usize| -> u8 {
        let b = bytes.get(*i).copied().unwrap_or(0);
        *i += 1;
        b
    };
    while i < bytes.len() {
        let b = next(&mut i);
        let status = b & 0x80 != 0;
        let cmd = match b & 15 {
            0..=2 | 12 | 13 => Command::New { status },
            3 => Command::CloseRight { status },
            4 => Command::CloseLeft { status },
            5 => Command::CloseBoth { status },
            6 | 14 => Command::Null,
            7 | 8 => {
                let x = next(&mut i) as i8 as i64;
                // Distances 0 and 1 are the current edge and have no code.
                let offset = if x >= 0 { x + 2 } else { x };
                Command::Ref { status, offset, kill_right: b & 0x10 != 0, kill_left: b & 0x20 != 0 }
            }
            9 => {
                let v = u16::from_le_bytes([next(&mut i), next(&mut i)]) as u32;
                Command::Old { status, vertex: v }
            }
            10 | 15 => {
                let mut corners = [Corner::New; 3];
                for (k, c) in corners.iter_mut().enumerate() {
                    if b & (0x10 << k) != 0 {
                        *c = Corner::Old(next(&mut i) as u32);
                    }
                }
                Command::Start { status, corners }
            }
            _ => Command::End,
        };
        cmds.push(cmd);
    }
    if cmds.last() != Some(&Command::End) {
        cmds.push(Command::End);
    }
    cmds
}

fn write_commands(h: &Header, cmds: &[Command]) -> (Vec<u8>, u64) {
    let ctx = CodeContext { status_bits: h.status_bits(), vertex_id_bits: id_bits(h.vertex_count) };
    let mut w = BitWriter::new();
    for c in cmds {
        let c = match *c {
            // Keep ids inside the id width the encoder writes.
            Command::Old { status, vertex } => Command::Old { status, vertex: vertex & mask(ctx.vertex_id_bits) },
            Command::Start { status, corners } => Command::Start {
                status,
                corners: corners.map(|k| match k {
                    Corner::Old(v) => Corner::Old(v & mask(ctx.vertex_id_bits)),
                    Corner::New => Corner::New,
                }),
            },
            c => c,
        };
        write_command(&mut w, &ctx, &c);
    }
    let (bytes, bits) = w.finish();
    (bytes, bits)
}

fn mask(bits: u32) -> u32 {
    if bits >= 32 {
        u32::MAX
    } else {
        (1 << bits) - 1
    }
}

fuzz_target!(|data: &[u8]| {
    // 1. The raw input as a stream.
    let _ = check_stream(data);
    if data.len() < 4 {
        return;
    }
    let p = Params::new(&data[..4]);
    let body = &data[4..];
    // 2. The rest as a raw command stream.
    let bits = (body.len() as u64 * 8).saturating_sub(p.pad);
    run_with_header(&p, |_| (body.to_vec(), bits));
    // 3. The rest as structured commands.
    let cmds = structured(body);
    run_with_header(&p, |h| write_commands(h, &cmds));
});
