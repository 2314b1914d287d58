//! Malformed streams: every corruption of a real compressed stream is rejected with a typed error, never a
//! panic, a hang or a header-sized allocation; a decoder that failed stays failed.
//!
//! No bit pattern of a command is written here: every corruption starts from a stream `sw::compress` made,
//! so the tests survive changes to the code table. Where a corruption should get past the integrity check,
//! the CRC-32 is recomputed (crc32fast over all bytes but the last 4, stored little-endian in the last 4).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;

use sw::decode::Event;
use sw::format::{CommandError, CommandErrorKind, CRC_LEN, HEADER_LEN};
use sw::{compress, decode_all, generate, Decoder, EncodeOptions, FormatError, Header, Mesh, Opcode, StreamError};

// ---------------------------------------------------------------------------------------------------
// Allocation tracking: the largest single allocation requested on the current thread (tests run on
// parallel threads, so a global counter would see the other tests).

struct Tracking;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    let _ = LARGEST.try_with(|l| l.set(l.get().max(size)));
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Tracking = Tracking;

/// Runs `f` and returns its result with the largest single allocation it made on this thread.
fn largest_alloc<R>(f: impl FnOnce() -> R) -> (R, usize) {
    LARGEST.with(|l| l.set(0));
    let r = f();
    (r, LARGEST.with(|l| l.get()))
}

// ---------------------------------------------------------------------------------------------------
// Sample streams

struct Sample {
    name: String,
    bytes: Vec<u8>,
}

fn encode(mesh: &Mesh, status_bits: bool, max_frontier: usize) -> Vec<u8> {
    let opts = EncodeOptions { status_bits, max_frontier, ..Default::default() };
    compress(mesh, &opts).expect("generated meshes compress").bytes
}

/// A mesh with faceless vertices, compressed keeping them as isolated records.
fn with_isolated(status_bits: bool) -> Vec<u8> {
    let mut m = generate::sphere(3, 5);
    m.positions.extend([[0.25, 0.5, 0.75], [2.0, -1.0, 0.0], [-0.5, 0.5, 0.5]]);
    let opts = EncodeOptions { status_bits, keep_unreferenced: true, ..Default::default() };
    let bytes = compress(&m, &opts).expect("compresses").bytes;
    assert_eq!(header_of(&bytes).isolated_vertices, 3);
    bytes
}

/// A random soup small enough for bit-flip sweeps whose stream contains OLD commands.
fn soup_with_old(status_bits: bool) -> Vec<u8> {
    for seed in 0..200 {
        let bytes = encode(&generate::random_soup(12, 24, seed), status_bits, 1 << 20);
        let d = decode_all(&bytes).unwrap();
        if d.stats.histogram.get(&Opcode::Old).copied().unwrap_or(0) > 0 {
            return bytes;
        }
    }
    panic!("no small random soup produced an OLD command");
}

fn coloured_sphere() -> Mesh {
    let mut m = generate::sphere(3, 5);
    m.colors = Some((0..m.positions.len()).map(|i| [(i * 37) as u8, (i * 91) as u8, (i * 13) as u8]).collect());
    m
}

/// Small streams for the full bit-flip sweeps.
fn small_samples() -> Vec<Sample> {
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
fn all_samples() -> Vec<Sample> {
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

fn fix_crc(bytes: &mut [u8]) {
    let n = bytes.len() - CRC_LEN;
    let crc = crc32fast::hash(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
}

fn header_of(bytes: &[u8]) -> Header {
    Header::parse(bytes).expect("sample header parses")
}

/// Rewrites the header (keeping the body) and recomputes the CRC.
fn with_header(bytes: &[u8], h: &Header) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[..HEADER_LEN].copy_from_slice(&h.to_bytes());
    fix_crc(&mut b);
    b
}

/// Patches raw header bytes at `offset` and recomputes the CRC.
fn patch(bytes: &[u8], offset: usize, new: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[offset..offset + new.len()].copy_from_slice(new);
    fix_crc(&mut b);
    b
}

fn kind_name(k: &CommandErrorKind) -> String {
    let s = format!("{k:?}");
    s.split([' ', '{', '(']).next().unwrap().to_string()
}

fn format_name(e: &FormatError) -> String {
    let s = format!("{e:?}");
    let base = s.split([' ', '{', '(']).next().unwrap().to_string();
    match e {
        FormatError::BadHeader { field, .. } => format!("{base}({field})"),
        _ => base,
    }
}

/// Decodes with the step loop, under a watchdog, checking that a failed decoder stays failed and a
/// finished one stays finished. Returns the header and the face count, or the error.
fn step_loop(bytes: &[u8]) -> Result<(Header, u64), StreamError> {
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
fn decode_checked(bytes: &[u8]) -> Result<(), StreamError> {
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

fn flip(bytes: &[u8], bit: usize) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[bit / 8] ^= 0x80 >> (bit % 8);
    b
}

fn print_histogram(title: &str, h: &BTreeMap<String, u64>) {
    eprintln!("{title}:");
    for (k, n) in h {
        eprintln!("  {k:<32} {n}");
    }
}

// ---------------------------------------------------------------------------------------------------
// Tests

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
                    assert!(!matches!(f, FormatError::CrcMismatch { .. }), "{}: flip {bit}: CRC was recomputed", s.name);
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
    let structural = ["BadOpcode", "RefOutOfRange", "OldOutOfRange", "TooManyVertices", "FrontierTooShort", "NoComponent", "UnexpectedStart"];
    assert!(structural.iter().filter(|k| cmd_hist.contains_key(**k)).count() >= 2, "{cmd_hist:?}");
}

#[test]
fn bad_magic_is_rejected() {
    for s in all_samples() {
        for i in 0..4 {
            let mut b = s.bytes.clone();
            b[i] ^= 0x20;
            assert!(matches!(Decoder::new(&b), Err(FormatError::BadMagic { .. })), "{}", s.name);
            fix_crc(&mut b);
            assert!(matches!(decode_all(&b), Err(StreamError::Format(FormatError::BadMagic { .. }))), "{}", s.name);
        }
        let b = patch(&s.bytes, 0, b"CDEA");
        assert!(matches!(Decoder::new(&b), Err(FormatError::BadMagic { found }) if &found == b"CDEA"));
    }
}

#[test]
fn future_and_past_versions_are_rejected() {
    for s in all_samples() {
        let v = u16::from_le_bytes([s.bytes[4], s.bytes[5]]);
        for bad in [v + 1, v.wrapping_sub(1), u16::MAX] {
            let b = patch(&s.bytes, 4, &bad.to_le_bytes());
            assert_eq!(Decoder::new(&b).err(), Some(FormatError::UnsupportedVersion { found: bad }), "{}", s.name);
        }
    }
}

#[test]
fn reserved_flag_bits_and_bytes_are_rejected() {
    for s in all_samples() {
        let flags = u16::from_le_bytes([s.bytes[6], s.bytes[7]]);
        for bit in 0..16 {
            let f = flags | 1 << bit;
            if (sw::format::FLAG_STATUS_BITS | sw::format::FLAG_COLOURS) & 1 << bit != 0 {
                continue; // a known flag
            }
            let b = patch(&s.bytes, 6, &f.to_le_bytes());
            assert!(
                matches!(Decoder::new(&b), Err(FormatError::BadHeader { field: "flags", .. })),
                "{}: flag bit {bit}: {:?}",
                s.name,
                Decoder::new(&b).err()
            );
        }
        for off in 9..16 {
            let b = patch(&s.bytes, off, &[1]);
            assert!(matches!(Decoder::new(&b), Err(FormatError::BadHeader { field: "reserved", .. })), "{}: byte {off}", s.name);
        }
        // isolated_vertices (bytes 84..88) above vertex_count is a header error.
        let b = patch(&s.bytes, 84, &u32::MAX.to_le_bytes());
        assert!(
            matches!(Decoder::new(&b), Err(FormatError::BadHeader { field: "isolated_vertices", .. })),
            "{}: isolated_vertices",
            s.name
        );
    }
}

#[test]
fn quant_bits_out_of_range_are_rejected() {
    for s in all_samples() {
        for q in [0u8, 17, 32, 255] {
            let b = patch(&s.bytes, 8, &[q]);
            assert_eq!(
                Decoder::new(&b).err().map(|e| format_name(&e)),
                Some("BadHeader(quant_bits)".to_string()),
                "{}: quant_bits {q}",
                s.name
            );
        }
    }
}

#[test]
fn non_finite_or_inverted_bbox_is_rejected() {
    let bbox = |b: &[u8]| -> String { Decoder::new(b).err().map(|e| format_name(&e)).unwrap_or_else(|| "Ok".into()) };
    for s in all_samples() {
        let h = header_of(&s.bytes);
        for axis in 0..3 {
            for bad in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut hh = h;
                hh.bbox_min[axis] = bad;
                assert_eq!(bbox(&with_header(&s.bytes, &hh)), "BadHeader(bbox)", "{}: min[{axis}] = {bad}", s.name);
                let mut hh = h;
                hh.bbox_max[axis] = bad;
                assert_eq!(bbox(&with_header(&s.bytes, &hh)), "BadHeader(bbox)", "{}: max[{axis}] = {bad}", s.name);
            }
            // A signalling-NaN bit pattern too.
            let b = patch(&s.bytes, 16 + 8 * axis, &0x7ff0_0000_0000_0001u64.to_le_bytes());
            assert_eq!(bbox(&b), "BadHeader(bbox)", "{}", s.name);
            // min > max.
            let mut hh = h;
            hh.bbox_min[axis] = h.bbox_max[axis] + 1.0;
            assert_eq!(bbox(&with_header(&s.bytes, &hh)), "BadHeader(bbox)", "{}: min > max on {axis}", s.name);
            let mut hh = h;
            std::mem::swap(&mut hh.bbox_min[axis], &mut hh.bbox_max[axis]);
            if hh.bbox_min[axis] > hh.bbox_max[axis] {
                assert_eq!(bbox(&with_header(&s.bytes, &hh)), "BadHeader(bbox)", "{}: swapped {axis}", s.name);
            }
        }
    }
}

/// Header fields that would size huge buffers or overflow a length computation: rejected quickly and
/// without any large allocation.
#[test]
fn hostile_headers_are_rejected_without_allocating() {
    // The tracker sees allocations.
    let (v, largest) = largest_alloc(|| vec![1u8; 1 << 20]);
    assert!(largest >= v.len());
    let t0 = std::time::Instant::now();
    let mut hist = BTreeMap::<String, u64>::new();
    for s in all_samples() {
        let h = header_of(&s.bytes);
        let mut cases: Vec<(String, Header)> = Vec::new();
        let mut case = |name: &str, f: &dyn Fn(&mut Header)| {
            let mut hh = h;
            f(&mut hh);
            cases.push((name.to_string(), hh));
        };
        for v in [0x7fff_fffe, 0x7fff_ffff, 0x8000_0000, u32::MAX, u32::MAX - 1, h.vertex_count + 1] {
            case(&format!("vertex_count={v:#x}"), &|hh| hh.vertex_count = v);
        }
        if h.vertex_count > 0 {
            case("vertex_count-1", &|hh| hh.vertex_count -= 1);
        }
        for v in [h.vertex_count + 1, u32::MAX, 0x7fff_fffe] {
            case(&format!("isolated_vertices={v:#x}"), &|hh| hh.isolated_vertices = v);
        }
        case("isolated_vertices=vertex_count", &|hh| hh.isolated_vertices = hh.vertex_count);
        case("isolated_vertices+1", &|hh| hh.isolated_vertices += 1);
        if h.isolated_vertices > 0 {
            case("isolated_vertices-1", &|hh| hh.isolated_vertices -= 1);
        }
        case("vertex_count=MAX,q16,colours", &|hh| {
            hh.vertex_count = 0x7fff_fffe;
            hh.quant_bits = 16;
            hh.flags |= sw::format::FLAG_COLOURS;
        });
        for v in [u32::MAX, u32::MAX / 2, h.command_count + 1] {
            case(&format!("triangle_count={v:#x}"), &|hh| hh.triangle_count = v);
            case(&format!("command_count={v:#x}"), &|hh| hh.command_count = v);
            case(&format!("component_count={v:#x}"), &|hh| hh.component_count = v);
        }
        for v in [u32::MAX, u32::MAX / 2, h.command_count + 4] {
            case(&format!("max_frontier={v:#x}"), &|hh| hh.max_frontier = v);
        }
        case("all_counts=MAX", &|hh| {
            hh.vertex_count = u32::MAX;
            hh.triangle_count = u32::MAX;
            hh.command_count = u32::MAX;
            hh.component_count = u32::MAX;
            hh.max_frontier = u32::MAX;
            hh.command_bits = u64::MAX;
        });
        case("counts=MAX,bits=MAX", &|hh| {
            hh.triangle_count = u32::MAX;
            hh.command_count = u32::MAX;
            hh.max_frontier = u32::MAX;
            hh.command_bits = u64::MAX;
        });
        // Values that overflow a naive length computation ((bits + 7) / 8, header + array + bytes + crc,
        // lengths in 32 bits).
        for bits in [
            u64::MAX,
            u64::MAX - 1,
            u64::MAX - 6,
            u64::MAX - 7,
            1 << 63,
            1 << 61,
            (1 << 32) + h.command_bits,
            h.command_bits.wrapping_add(1u64 << 35),
            h.command_bits + 8,
            h.command_bits.saturating_sub(8),
            h.command_bits + 64,
        ] {
            case(&format!("command_bits={bits:#x}"), &|hh| hh.command_bits = bits);
        }
        for (name, hh) in cases {
            if hh == h {
                continue; // e.g. isolated_vertices = vertex_count = 0 on the empty mesh
            }
            let b = with_header(&s.bytes, &hh);
            let (r, largest) = largest_alloc(|| decode_checked(&b));
            let e = r.expect_err(&format!("{}: {name} decoded", s.name));
            assert!(largest < 1 << 16, "{}: {name}: allocated {largest} bytes at once for a {}-byte stream", s.name, b.len());
            let key = match &e {
                StreamError::Format(f) => format_name(f),
                StreamError::Command(c) => kind_name(&c.kind),
            };
            *hist.entry(key).or_default() += 1;
        }
    }
    print_histogram("hostile headers", &hist);
    assert!(t0.elapsed().as_secs() < 5, "hostile headers took {:?}", t0.elapsed());
}

#[test]
fn lowered_max_frontier_overflows() {
    let mut checked = 0;
    for s in all_samples() {
        let h = header_of(&s.bytes);
        let real = decode_all(&s.bytes).unwrap().stats.max_frontier as u32;
        if real == 0 {
            continue; // empty mesh: no frontier at all
        }
        assert!(real <= h.max_frontier);
        for max in 0..real {
            let mut hh = h;
            hh.max_frontier = max;
            let b = with_header(&s.bytes, &hh);
            match decode_checked(&b) {
                Err(StreamError::Command(CommandError { kind: CommandErrorKind::FrontierOverflow { len, max: m }, .. })) => {
                    assert_eq!(m, max, "{}", s.name);
                    assert!(len > max && len <= real.max(3), "{}: len {len} max {max}", s.name);
                }
                r => panic!("{}: max_frontier {max} below the real {real}: {r:?}", s.name),
            }
            checked += 1;
        }
        // Exactly the real frontier still decodes.
        let mut hh = h;
        hh.max_frontier = real;
        decode_checked(&with_header(&s.bytes, &hh)).unwrap_or_else(|e| panic!("{}: max_frontier = real: {e}", s.name));
    }
    assert!(checked > 20);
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
                    Command::Old { status, vertex } => Command::Old { status, vertex: vertex & ((1 << ctx.vertex_id_bits) - 1) },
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
            Err(StreamError::Command(CommandError { kind: CommandErrorKind::CountMismatch { what, found, .. }, .. })) => {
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
        let bytes: Vec<u8> = (0..hex.len()).step_by(2).map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap()).collect();
        let _ = decode_checked(&bytes);
    }
}
