//! The golden decoder's edges, on streams written command by command (sw::command::write_command), for
//! the mutants of `sw/src/decode.rs` that the round-trip and malformed-stream tests leave alive
//! (docs/results-recorded.md, "Mutation testing of the golden decoder"): exact errors at each limit,
//! the degenerate-seed cases one by one, and every statistic `decode_all` reports.

use std::collections::BTreeMap;

use sw::bits::BitWriter;
use sw::command::{write_command, CodeContext, Command, Corner};
use sw::decode::{read_vertex_record, Event};
use sw::format::{self, CommandErrorKind, Header};
use sw::{decode_all, Decoder, Opcode, StreamError};

/// A stream: `records` (x, y, z, colour) of `quant_bits` each, the commands, and a header with
/// the counts the commands imply (`patch` may change them afterwards).
struct S {
    status_bits: bool,
    colours: bool,
    quant_bits: u8,
    records: Vec<([u32; 3], u16)>,
    isolated: u32,
    cmds: Vec<Command>,
}

fn new() -> Command {
    Command::New { status: false }
}
fn cr() -> Command {
    Command::CloseRight { status: false }
}
fn cl() -> Command {
    Command::CloseLeft { status: false }
}
fn cb() -> Command {
    Command::CloseBoth { status: false }
}
fn start() -> Command {
    Command::Start { status: false, corners: [Corner::New; 3] }
}

impl S {
    fn plain(n: u32, cmds: Vec<Command>) -> S {
        S {
            status_bits: false,
            colours: false,
            quant_bits: 10,
            records: (0..n).map(|i| ([i, 2 * i + 1, 1023 - i], 0)).collect(),
            isolated: 0,
            cmds,
        }
    }
    fn header(&self, command_bits: u64) -> Header {
        let faces = self.cmds.iter().filter(|c| !matches!(c, Command::Null | Command::End)).count() as u32;
        let comps = self.cmds.iter().filter(|c| matches!(c, Command::Start { .. })).count() as u32;
        // Frontier length bound: 3 at a START, +1 per NEW/OLD/REF, -1 per CLOSE_RIGHT/LEFT.
        let (mut n, mut max) = (0i64, 0i64);
        for c in &self.cmds {
            n = match c {
                Command::Start { .. } => 3,
                Command::New { .. } | Command::Old { .. } | Command::Ref { .. } => n + 1,
                Command::CloseRight { .. } | Command::CloseLeft { .. } => n - 1,
                Command::CloseBoth { .. } => 0,
                _ => n,
            };
            max = max.max(n);
        }
        Header {
            flags: self.status_bits as u16 | (self.colours as u16) << 1,
            quant_bits: self.quant_bits,
            bbox_min: [-1.0, 0.0, 2.0],
            bbox_max: [1.0, 1.0, 3.0],
            vertex_count: self.records.len() as u32,
            triangle_count: faces,
            command_count: self.cmds.len() as u32,
            component_count: comps,
            max_frontier: max as u32,
            isolated_vertices: self.isolated,
            command_bits,
            version: 1,
            window_bits: 0,
            vertex_bits: 0,
            override_count: 0,
        }
    }
    fn bytes_with(&self, patch: impl FnOnce(&mut Header)) -> Vec<u8> {
        let ctx =
            CodeContext { status_bits: self.status_bits, vertex_id_bits: format::id_bits(self.records.len() as u32) };
        let mut w = BitWriter::new();
        for c in &self.cmds {
            write_command(&mut w, &ctx, c);
        }
        let (cbytes, cbits) = w.finish();
        let mut h = self.header(cbits);
        patch(&mut h);
        let mut va = BitWriter::new();
        for (q, col) in &self.records {
            for &x in q {
                va.write(x as u64, self.quant_bits as u32);
            }
            if self.colours {
                va.write(*col as u64, 16);
            }
        }
        let mut out = h.to_bytes().to_vec();
        out.extend_from_slice(&va.finish().0);
        out.extend_from_slice(&cbytes);
        let crc = format::stream_crc(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }
    fn bytes(&self) -> Vec<u8> {
        self.bytes_with(|_| {})
    }
}

fn tetra() -> Vec<Command> {
    vec![start(), new(), cl(), cb()]
}

/// The command error of a stream, as (command index, kind).
fn command_error(bytes: &[u8]) -> (u64, CommandErrorKind) {
    match decode_all(bytes) {
        Err(StreamError::Command(e)) => (e.command, e.kind),
        other => panic!("expected a command error, got {other:?}"),
    }
}

#[test]
fn missing_end_and_truncated_command_are_told_apart() {
    // The stream stops at a command boundary: END missing.
    let s = S::plain(4, tetra());
    assert_eq!(command_error(&s.bytes()), (4, CommandErrorKind::MissingEnd));
    // The stream stops inside a command (a REF's payload cut short): truncated, not a missing END,
    // although no bit is left either way.
    let mut c = vec![start(), new(), new()];
    c.push(Command::Ref { status: false, offset: 2, kill_right: false, kill_left: false });
    let s = S::plain(5, c);
    let ctx = CodeContext { status_bits: false, vertex_id_bits: 3 };
    let mut w = BitWriter::new();
    for c in &s.cmds[..3] {
        write_command(&mut w, &ctx, c);
    }
    let upto = w.bit_len();
    let cut = s.bytes_with(|h| h.command_bits = upto + 5);
    let (i, k) = command_error(&cut);
    assert_eq!(i, 3);
    // The reader ran dry inside the payload (left 0 there too, but not at the command's start).
    assert!(matches!(k, CommandErrorKind::Truncated { .. }), "{k:?}");
}

#[test]
fn each_degenerate_seed_names_its_vertex() {
    // After a tetrahedron (vertices 0..=3), seeds of old vertices.
    let cases = [
        ([Corner::Old(0), Corner::Old(0), Corner::New], 0),
        ([Corner::Old(1), Corner::New, Corner::Old(1)], 1),
        ([Corner::New, Corner::Old(2), Corner::Old(2)], 2),
        ([Corner::Old(3), Corner::Old(3), Corner::Old(3)], 3),
    ];
    for (corners, vertex) in cases {
        let mut c = tetra();
        c.push(Command::Start { status: false, corners });
        c.extend([Command::Null, Command::Null, Command::Null, Command::End]);
        let s = S::plain(5, c);
        assert_eq!(command_error(&s.bytes()), (4, CommandErrorKind::DegenerateSeed { vertex }), "{corners:?}");
    }
    // Three distinct old vertices: a valid seed, counted as an appended component.
    let mut c = tetra();
    c.push(Command::Start { status: false, corners: [Corner::Old(0), Corner::Old(2), Corner::Old(3)] });
    c.extend([Command::Null, Command::Null, Command::Null, Command::End]);
    let d = decode_all(&S::plain(4, c).bytes()).unwrap();
    assert_eq!((d.stats.components, d.stats.appended_components), (2, 1));
    assert_eq!(d.faces[4], ([0, 2, 3], false));
    // Two old corners and a new one: not appended.
    let mut c = tetra();
    c.push(Command::Start { status: false, corners: [Corner::Old(0), Corner::New, Corner::Old(3)] });
    c.extend([Command::Null, Command::Null, Command::Null, Command::End]);
    let d = decode_all(&S::plain(5, c).bytes()).unwrap();
    assert_eq!((d.stats.components, d.stats.appended_components), (2, 0));
    assert_eq!(d.faces[4], ([0, 4, 3], false));
}

#[test]
fn old_vertices_at_the_edges_of_their_range() {
    // 6 vertices, 1 isolated (id 5): after the tetrahedron's START and NEW, ids 0..=3 are seen.
    let run = |id: u32| {
        let c = vec![
            start(),
            new(),
            Command::Old { status: false, vertex: id },
            Command::Null,
            Command::Null,
            Command::Null,
            Command::Null,
            Command::Null,
            Command::End,
        ];
        let mut s = S::plain(6, c);
        s.isolated = 1;
        // Vertex 4 is never introduced, so traversed must be 4: two isolated.
        s.isolated = 2;
        decode_all(&s.bytes())
    };
    // Seen (3 = the last NEW), isolated (4 and 5): accepted.
    for id in [0, 3, 4, 5] {
        assert!(run(id).is_ok(), "OLD {id}: {:?}", run(id).err());
    }
    // vertex_count itself and beyond: rejected.
    for id in [6, 7] {
        assert!(
            matches!(run(id), Err(StreamError::Command(e)) if e.command == 2 && e.kind == CommandErrorKind::OldOutOfRange { vertex: id, seen: 4 }),
            "OLD {id}"
        );
    }
    // Not yet seen, not isolated: rejected (traversed 5, seen 4: id 4 is the next NEW's).
    let c = vec![start(), new(), Command::Old { status: false, vertex: 4 }];
    let mut s = S::plain(6, c);
    s.isolated = 1;
    assert_eq!(command_error(&s.bytes()), (2, CommandErrorKind::OldOutOfRange { vertex: 4, seen: 4 }));
    // A seed corner naming an isolated vertex is accepted; naming an unseen one is not.
    let seeded = |corners: [Corner; 3]| {
        vec![
            start(),
            Command::Null,
            Command::Null,
            Command::Null,
            Command::Start { status: false, corners },
            Command::Null,
            Command::Null,
            Command::Null,
            Command::End,
        ]
    };
    let mut s = S::plain(5, seeded([Corner::Old(0), Corner::Old(4), Corner::Old(2)]));
    s.isolated = 2;
    let d = decode_all(&s.bytes()).unwrap();
    assert_eq!(d.faces[1].0, [0, 4, 2]);
    let mut s = S::plain(5, seeded([Corner::Old(0), Corner::Old(3), Corner::Old(2)]));
    s.isolated = 1;
    assert_eq!(command_error(&s.bytes()), (4, CommandErrorKind::OldOutOfRange { vertex: 3, seen: 3 }));
}

#[test]
fn frontier_at_exactly_max_frontier() {
    // START NEW NEW: 5 entries.
    let c = vec![
        start(),
        new(),
        new(),
        Command::Null,
        Command::Null,
        Command::Null,
        Command::Null,
        Command::Null,
        Command::End,
    ];
    let s = S::plain(5, c);
    let d = decode_all(&s.bytes()).unwrap();
    assert_eq!(d.stats.max_frontier, 5);
    assert_eq!(
        command_error(&s.bytes_with(|h| h.max_frontier = 4)),
        (2, CommandErrorKind::FrontierOverflow { len: 5, max: 4 })
    );
    assert!(decode_all(&s.bytes_with(|h| h.max_frontier = 6)).is_ok());
    // A REF that reaches it: max_frontier 4 with START NEW-less REF.
    let c = vec![
        start(),
        Command::Ref { status: false, offset: -1, kill_right: false, kill_left: false },
        Command::Null,
        Command::Null,
        Command::Null,
        Command::Null,
        Command::End,
    ];
    let s = S::plain(3, c);
    assert_eq!(decode_all(&s.bytes()).unwrap().stats.max_frontier, 4);
    assert_eq!(
        command_error(&s.bytes_with(|h| h.max_frontier = 3)),
        (1, CommandErrorKind::FrontierOverflow { len: 4, max: 3 })
    );
    // The seed alone: 3, and 2 is too small.
    let c = vec![start(), Command::Null, Command::Null, Command::Null, Command::End];
    let s = S::plain(3, c);
    assert_eq!(decode_all(&s.bytes()).unwrap().stats.max_frontier, 3);
    assert_eq!(
        command_error(&s.bytes_with(|h| h.max_frontier = 2)),
        (0, CommandErrorKind::FrontierOverflow { len: 3, max: 2 })
    );
}

#[test]
fn two_entry_frontier_and_close_commands_at_their_minimum() {
    // START then CLOSE_RIGHT leaves two entries with a live edge: NULL works on it, CLOSE_RIGHT and
    // CLOSE_LEFT need three.
    let c = vec![start(), cr(), Command::Null, Command::Null, Command::End];
    let d = decode_all(&S::plain(3, c).bytes()).unwrap();
    assert_eq!(d.faces.len(), 2);
    for (op, name) in [(cr(), "CLOSE_RIGHT"), (cl(), "CLOSE_LEFT")] {
        let c = vec![start(), cr(), op, Command::End];
        let (i, k) = command_error(&S::plain(3, c).bytes());
        assert_eq!((i, k), (2, CommandErrorKind::FrontierTooShort { op: name, need: 3, len: 2 }));
    }
    // Exactly three: CLOSE_RIGHT and CLOSE_LEFT are fine (the tetrahedron's CLOSE_LEFT is on 4).
    let c = vec![start(), cl(), Command::Null, Command::Null, Command::End];
    assert_eq!(decode_all(&S::plain(3, c).bytes()).unwrap().faces.len(), 2);
    let c = vec![start(), new(), cr(), cb(), Command::End];
    assert!(decode_all(&S::plain(4, c).bytes()).is_ok());
}

#[test]
fn every_end_check() {
    let s = S::plain(4, {
        let mut c = tetra();
        c.push(Command::End);
        c
    });
    assert!(decode_all(&s.bytes()).is_ok());
    let mismatch =
        |what: &'static str, found: u64, expected: u64| CommandErrorKind::CountMismatch { what, found, expected };
    let mut s5 = S::plain(5, s.cmds.clone());
    s5.isolated = 0;
    assert_eq!(command_error(&s5.bytes()), (4, mismatch("vertices", 4, 5)));
    assert_eq!(command_error(&s.bytes_with(|h| h.triangle_count = 3)), (4, mismatch("triangles", 4, 3)));
    assert_eq!(command_error(&s.bytes_with(|h| h.command_count = 6)), (4, mismatch("commands", 5, 6)));
    assert_eq!(command_error(&s.bytes_with(|h| h.component_count = 2)), (4, mismatch("components", 1, 2)));
    // Bits after END: the zero padding of the last byte declared as command bits.
    let ok = s.bytes();
    let bits = Header::parse(&ok).unwrap().command_bits;
    assert_ne!(bits % 8, 0);
    let (i, k) = command_error(&s.bytes_with(|h| h.command_bits = bits.div_ceil(8) * 8));
    assert_eq!((i, k), (4, CommandErrorKind::TrailingBits(bits.div_ceil(8) * 8 - bits)));
}

#[test]
fn vertex_records_and_positions_exactly() {
    let mut s = S::plain(3, vec![start(), Command::Null, Command::Null, Command::Null, Command::End]);
    s.colours = true;
    s.quant_bits = 5;
    s.records = vec![([1, 2, 3], 0x7fff), ([31, 0, 17], 0x1234), ([0, 31, 5], 0)];
    let b = s.bytes();
    let d = Decoder::new(&b).unwrap();
    for (i, r) in s.records.iter().enumerate() {
        assert_eq!(d.vertex_record(i as u32), Some(*r), "record {i}");
    }
    assert_eq!(d.vertex_record(3), None);
    let h = *d.header();
    assert_eq!((h.quant_bits, h.vertex_count, h.flags), (5, 3, 2));
    let step = 2.0 / 31.0;
    assert_eq!(d.position(1), Some([-1.0 + 31.0 * step, 0.0, 2.0 + 17.0 * step]));
    assert_eq!(d.position(3), None);
    assert_eq!(read_vertex_record(&h, &b[96..96 + 12], 2), Some(([0, 31, 5], 0)));
    let all = decode_all(&b).unwrap();
    assert_eq!(all.mesh.positions.len(), 3);
    assert_eq!(all.mesh.positions[2], [-1.0, 31.0 * step, 2.0 + 5.0 * step]);
    assert_eq!(all.mesh.colors, Some(vec![[255, 255, 255], format::unpack_colour(0x1234), [0, 0, 0]]));
    // Without colours: no colour list, records read at 3 x quant_bits.
    let mut s = S::plain(3, vec![start(), Command::Null, Command::Null, Command::Null, Command::End]);
    s.quant_bits = 7;
    s.records = vec![([1, 2, 3], 0), ([127, 0, 64], 0), ([9, 8, 7], 0)];
    let b = s.bytes();
    let d = Decoder::new(&b).unwrap();
    assert_eq!(d.vertex_record(1), Some(([127, 0, 64], 0)));
    assert_eq!(d.vertex_record(2), Some(([9, 8, 7], 0)));
    let all = decode_all(&b).unwrap();
    assert_eq!(all.mesh.colors, None);
    assert_eq!(all.mesh.positions[2], [-1.0 + 9.0 * 2.0 / 127.0, 8.0 * 2.0 / 127.0, 2.0 + 7.0 * 2.0 / 127.0]);
}

#[test]
fn every_statistic_of_decode_all() {
    // Status bits: deleted faces of several opcodes.
    let c = vec![
        Command::Start { status: true, corners: [Corner::New; 3] },
        Command::New { status: false },
        Command::New { status: true },
        Command::Ref { status: true, offset: 2, kill_right: false, kill_left: false },
        Command::CloseRight { status: false },
        Command::CloseLeft { status: true },
        Command::Null,
        Command::Null,
        Command::Null,
        Command::Null,
        Command::End,
    ];
    let mut s = S::plain(5, c);
    s.status_bits = true;
    s.records.push(([5, 5, 5], 0));
    s.isolated = 1;
    let b = s.bytes();
    let d = decode_all(&b).unwrap();
    let st = &d.stats;
    let h = Header::parse(&b).unwrap();
    assert_eq!(
        (
            st.vertices,
            st.isolated,
            st.triangles,
            st.deleted,
            st.commands,
            st.components,
            st.appended_components,
            st.status_bits
        ),
        (6, 1, 6, 4, 11, 1, 0, 6)
    );
    assert_eq!(st.connectivity_bits, h.command_bits);
    assert_eq!(st.max_frontier, 6);
    let hist: BTreeMap<Opcode, u64> = [
        (Opcode::Start, 1),
        (Opcode::New, 2),
        (Opcode::Ref, 1),
        (Opcode::CloseRight, 1),
        (Opcode::CloseLeft, 1),
        (Opcode::Null, 4),
        (Opcode::End, 1),
    ]
    .into_iter()
    .collect();
    assert_eq!(st.histogram, hist);
    let del: BTreeMap<Opcode, u64> =
        [(Opcode::Start, 1), (Opcode::New, 1), (Opcode::Ref, 1), (Opcode::CloseLeft, 1)].into_iter().collect();
    assert_eq!(st.deleted_histogram, del);
    assert_eq!(d.faces.iter().filter(|f| f.1).count(), 4);
    assert_eq!(d.mesh.triangles.len(), 2);
    // Without status bits: status_bits 0, nothing deleted, no deleted histogram.
    let mut c = tetra();
    c.push(Command::End);
    let d = decode_all(&S::plain(4, c).bytes()).unwrap();
    assert_eq!((d.stats.status_bits, d.stats.deleted, d.stats.triangles, d.stats.commands), (0, 0, 4, 5));
    assert!(d.stats.deleted_histogram.is_empty());
    assert_eq!(d.stats.histogram.get(&Opcode::End), Some(&1));
    assert_eq!(d.stats.histogram.get(&Opcode::Null), None);
}

#[test]
fn stepping_reports_indices_and_stays_finished() {
    let mut c = tetra();
    c.push(Command::End);
    let b = S::plain(4, c).bytes();
    let mut d = Decoder::new(&b).unwrap();
    let mut seen = vec![];
    loop {
        let i = d.command_index();
        match d.step().unwrap() {
            Event::Triangle { command, v, .. } => {
                assert_eq!(command, i);
                seen.push(v);
            }
            Event::NullEdge { .. } => unreachable!(),
            Event::Finished => break,
        }
    }
    assert_eq!(d.command_index(), 5);
    assert_eq!((d.components(), d.vertices_seen(), d.max_frontier()), (1, 4, 4));
    assert!(d.is_finished());
    assert_eq!(d.step(), Ok(Event::Finished));
    assert_eq!(seen.len(), 4);
}
