//! The mesh readers' limits and strictness (issue 11, items 1 and 8): reading is bounded and
//! incremental (an endless or huge input fails fast within the cap), and a reader accepts only
//! what its format allows. Every reproduction from the issue is here; each passed (wrongly) before.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use sw::io::{
    read_mesh_bytes, read_mesh_bytes_with, read_mesh_file, read_mesh_file_with, read_mesh_from, LoadedMesh, MeshIoError,
    ReadLimits, DEFAULT_MAX_INPUT_BYTES,
};

// ---------------------------------------------------------------------------------------------
// Memory tracking: the peak of live bytes allocated on the current thread.

struct Tracking;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn add(delta: isize) {
    let _ = LIVE.try_with(|l| {
        let v = l.get() + delta;
        l.set(v);
        let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
    });
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as isize);
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as isize);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        add(new_size as isize - layout.size() as isize);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        add(-(layout.size() as isize));
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Tracking = Tracking;

/// Runs `f`; returns its result, the peak of extra live bytes it allocated on this thread, and
/// how long it took.
fn measured<R>(f: impl FnOnce() -> R) -> (R, usize, Duration) {
    let base = LIVE.with(|l| l.get());
    PEAK.with(|p| p.set(base));
    let t = Instant::now();
    let r = f();
    let dt = t.elapsed();
    (r, (PEAK.with(|p| p.get()) - base).max(0) as usize, dt)
}

// ---------------------------------------------------------------------------------------------
// Helpers

const MIB: u64 = 1 << 20;

fn limits(max_bytes: u64) -> ReadLimits {
    ReadLimits {
        max_bytes,
        allow_empty: false,
    }
}

/// A reader that counts the bytes it gave.
struct Counting<R> {
    inner: R,
    given: u64,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.given += n as u64;
        Ok(n)
    }
}

/// A reader that gives `data` one byte per call.
struct Trickle<'a>(&'a [u8]);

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
struct Cycle {
    prefix: Vec<u8>,
    data: Vec<u8>,
    at: usize,
}

impl Cycle {
    fn new(prefix: &[u8], data: &[u8]) -> Cycle {
        Cycle {
            prefix: prefix.to_vec(),
            data: data.to_vec(),
            at: 0,
        }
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

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

/// The error's message, checked against the project's standard: one line, under 200 characters,
/// starting with the name, no Debug text.
fn message(name: &str, r: Result<LoadedMesh, MeshIoError>) -> String {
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

fn bytes_err(name: &str, data: &[u8]) -> String {
    message(name, read_mesh_bytes(name, data))
}

fn bytes_ok(name: &str, data: &[u8]) -> LoadedMesh {
    read_mesh_bytes(name, data).unwrap_or_else(|e| panic!("{e}"))
}

const XYZ: &str = "property float x\nproperty float y\nproperty float z\n";
const FACE_LIST: &str = "property list uchar int vertex_indices\n";

fn ascii_ply(nv: usize, nf: usize, body: &str) -> String {
    format!("ply\nformat ascii 1.0\nelement vertex {nv}\n{XYZ}element face {nf}\n{FACE_LIST}end_header\n{body}")
}

const TETRA_BODY: &str = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n";

/// A small binary PLY: 3 vertices, 1 face.
fn binary_ply(big_endian: bool) -> Vec<u8> {
    let fmt = if big_endian { "binary_big_endian" } else { "binary_little_endian" };
    let mut b = format!("ply\nformat {fmt} 1.0\nelement vertex 3\n{XYZ}element face 1\n{FACE_LIST}end_header\n").into_bytes();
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

// ---------------------------------------------------------------------------------------------
// Item 1: bounded, incremental reading

#[test]
fn endless_readers_fail_fast_within_the_cap() {
    let cap = MIB;
    let too_large = "input is larger than the 1 MiB cap (raise it with --max-input-mib)";
    let ascii_head = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n";
    let binary_head = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n";
    // (name, prefix, endless unit, what the error says)
    let cases: Vec<(&str, &[u8], &[u8], &str)> = vec![
        // As std::io::repeat(0) and repeat(b'v') would give, under every name.
        ("z.obj", b"", b"\0", "binary data (byte 0x00) at byte 0, not an OBJ file"),
        ("z.off", b"", b"\0", "binary data (byte 0x00) at byte 0, not an OFF file"),
        ("z.ply", b"", b"\0", "does not start with the PLY magic line"),
        ("z.obj.gz", b"", b"\0", "named .gz but does not start with the gzip magic bytes"),
        ("v.ply", b"", b"v", "does not start with the PLY magic line"),
        ("v.off", b"", b"v", "does not start with an OFF header"),
        ("7.off", b"", b"7", "does not start with an OFF header"),
        ("p.ply", b"", b"ply\n", "line 2 of the PLY header: a second magic line"),
        ("j.ply", ascii_head, b"\0", "not an ascii PLY body"),
        ("n.ply", b"ply\nformat ascii 1.0\n", b"comment x\0", "binary data"),
        // Text that could go on being the format: the cap ends it.
        ("v.obj", b"", b"v", too_large),
        ("l.obj", b"", b"v 0 0 0\n", too_large),
        ("c.off", b"", b"#", too_large),
        ("h.ply", b"ply\nformat ascii 1.0\n", b"comment endless header\n", too_large),
        ("b.ply", ascii_head, b"0\n", too_large),
        ("bb.ply", binary_head, b"\0", too_large),
    ];
    for (name, prefix, unit, want) in cases {
        let mut reader = Counting {
            inner: Cycle::new(prefix, unit),
            given: 0,
        };
        let (r, peak, dt) = measured(|| read_mesh_from(name, &mut reader, &limits(cap)));
        let msg = message(name, r);
        assert!(msg.contains(want), "{name}: {msg}");
        assert!(peak as u64 <= cap + 256 * 1024, "{name}: peak {peak} bytes for a {cap}-byte cap");
        assert!(dt < Duration::from_secs(2), "{name}: {dt:?}");
        if want == too_large {
            assert!(reader.given <= cap + 2, "{name}: read {} bytes", reader.given);
        } else {
            assert!(reader.given <= 64 * 1024 + 2, "{name}: read {} bytes before giving up", reader.given);
        }
    }
    // std::io::repeat itself, with the default cap: the first chunk decides.
    for name in ["r.obj", "r.off", "r.ply", "r.ply.gz"] {
        let (r, peak, _) = measured(|| read_mesh_from(name, io::repeat(0), &ReadLimits::default()));
        message(name, r);
        assert!(peak < 1 << 20, "{name}: peak {peak}");
    }
    let msg = message("r.obj", read_mesh_from("r.obj", io::repeat(b'v'), &limits(cap)));
    assert!(msg.ends_with(too_large), "{msg}");
}

#[test]
fn gzip_is_capped_after_decompression_and_before() {
    let cap = MIB;
    // A bomb: 64 MiB of OBJ text in about 64 KiB.
    let text: Vec<u8> = b"v 0 0 0\n".iter().copied().cycle().take(64 << 20).collect();
    let bomb = gzip(&text);
    assert!(bomb.len() < 1 << 20);
    let (r, peak, _) = measured(|| read_mesh_from("bomb.obj.gz", &bomb[..], &limits(cap)));
    let msg = message("bomb.obj.gz", r);
    assert_eq!(
        msg,
        "bomb.obj.gz: decompressed input is larger than the 1 MiB cap (raise it with --max-input-mib)"
    );
    assert!(peak as u64 <= cap + 512 * 1024, "peak {peak}");
    // The same through the pure entry point.
    let msg = message("bomb.obj.gz", read_mesh_bytes_with("bomb.obj.gz", &bomb, &limits(cap)));
    assert!(msg.contains("decompressed input is larger"), "{msg}");

    // A bomb of zeros is binary data: rejected after the first chunk.
    let zeros = gzip(&vec![0u8; 128 << 20]);
    let mut reader = Counting { inner: &zeros[..], given: 0 };
    let msg = message("z.obj.gz", read_mesh_from("z.obj.gz", &mut reader, &limits(cap)));
    assert!(msg.contains("binary data (byte 0x00) at byte 0, not an OBJ file"), "{msg}");
    assert!(reader.given <= 64 << 10 && zeros.len() > 100 << 10, "read {} of {}", reader.given, zeros.len());

    // Empty gzip members forever decompress to nothing: the compressed bytes are capped too.
    let empty_member = gzip(b"");
    let (r, peak, dt) = measured(|| {
read_mesh_from("e.obj.gz", Cycle::new(b"", &empty_member), &limits(cap))
    });
    assert_eq!(
        message("e.obj.gz", r),
        "e.obj.gz: input is larger than the 1 MiB cap (raise it with --max-input-mib)"
    );
    assert!(peak < 1 << 20 && dt < Duration::from_secs(5), "peak {peak}, {dt:?}");
}

#[test]
fn the_cap_is_exact() {
    let text = ascii_ply(4, 2, TETRA_BODY);
    let n = text.len() as u64;
    for read in [
        |name: &str, b: &[u8], l: &ReadLimits| read_mesh_from(name, b, l),
        |name: &str, b: &[u8], l: &ReadLimits| read_mesh_bytes_with(name, b, l),
    ] {
        assert_eq!(read("t.ply", text.as_bytes(), &limits(n)).unwrap().mesh.triangle_count(), 2);
        let msg = message("t.ply", read("t.ply", text.as_bytes(), &limits(n - 1)));
        assert_eq!(
            msg,
            format!("t.ply: input is larger than the {}-byte cap (raise it with --max-input-mib)", n - 1)
        );
        let gz = gzip(text.as_bytes());
        assert_eq!(read("t.ply.gz", &gz, &limits(n)).unwrap().mesh.triangle_count(), 2);
        assert!(message("t.ply.gz", read("t.ply.gz", &gz, &limits(n - 1))).contains("decompressed input is larger"));
    }
    assert_eq!(ReadLimits::default().max_bytes, DEFAULT_MAX_INPUT_BYTES);
    assert_eq!(DEFAULT_MAX_INPUT_BYTES, 4 << 30);
    assert!(!ReadLimits::default().allow_empty);
}

#[test]
fn chunking_does_not_change_the_result() {
    let inputs: Vec<(&str, Vec<u8>)> = vec![
        ("a.ply", ascii_ply(4, 2, TETRA_BODY).into_bytes()),
        ("le.ply", binary_ply(false)),
        ("be.ply", binary_ply(true)),
        ("c.off", b"\xef\xbb\xbf# comment\nCOFF 3 1\n0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9 255\n3 0 1 2 1 1 1\n".to_vec()),
        ("o.obj", b"# caf\xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n".to_vec()),
    ];
    for (name, data) in &inputs {
        let whole = bytes_ok(name, data);
        let trickled = read_mesh_from(name, Trickle(data), &ReadLimits::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(trickled, whole, "{name}");
        let gz = gzip(data);
        let gz_name = format!("{name}.gz");
        let unzipped = read_mesh_from(&gz_name, Trickle(&gz), &ReadLimits::default()).unwrap();
        assert_eq!(unzipped.mesh, whole.mesh, "{gz_name}");
        assert!(unzipped.gzipped && !whole.gzipped);
        assert_eq!(unzipped.input_bytes, data.len() as u64);
    }
}

#[test]
fn read_errors_are_io_errors() {
    struct Failing(usize);
    impl Read for Failing {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            if self.0 == 0 {
                return Err(io::Error::other("disk on fire"));
            }
            let n = buf.len().min(self.0);
            buf[..n].fill(b' ');
            self.0 -= n;
            Ok(n)
        }
    }
    for name in ["f.obj", "f.obj.gz"] {
        for after in [0, 1, 100_000] {
            let r = read_mesh_from(name, Failing(after), &ReadLimits::default());
            let msg = message(name, r);
            // Gzip: the spaces are not a gzip stream, so only a failure before the two magic bytes
            // are in is an I/O one.
            if name.ends_with(".gz") && after > 1 {
                assert!(msg.contains("gzip magic"), "{msg}");
            } else {
                assert_eq!(msg, format!("{name}: disk on fire"));
            }
        }
    }
    // A gzip stream whose source fails half-way: the source's error, not "corrupt gzip".
    let gz = gzip(&b"v 0 0 0\n".repeat(100_000));
    let r = read_mesh_from("h.obj.gz", (&gz[..gz.len() / 2]).chain(Failing(0)), &ReadLimits::default());
    assert_eq!(message("h.obj.gz", r), "h.obj.gz: disk on fire");
}

#[test]
fn files_that_are_endless_devices_fail_fast() {
    let zero = std::path::Path::new("/dev/zero");
    if !zero.exists() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("cde-sw-strict-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["z.obj", "z.ply", "z.off", "z.ply.gz", "z.off.gz"] {
        let link = dir.join(name);
        #[cfg(unix)]
        std::os::unix::fs::symlink(zero, &link).unwrap();
        let shown = link.to_string_lossy().into_owned();
        // The default 4 GiB cap: the first chunk decides.
        let (r, peak, dt) = measured(|| read_mesh_file(&link));
        message(&shown, r);
        assert!(peak < 1 << 20, "{name}: peak {peak}");
        assert!(dt < Duration::from_secs(2), "{name}: {dt:?}");
    }
    // /dev/zero named as a text format that a NUL cannot start... and a missing file.
    let e = read_mesh_file_with(&dir.join("missing.obj"), &ReadLimits::default()).unwrap_err();
    assert!(matches!(e, MeshIoError::Io { .. }), "{e}");
    let e = read_mesh_file(&dir.join("x.stl")).unwrap_err();
    assert!(matches!(e, MeshIoError::Unsupported { .. }), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// Item 8: strict parsing. Each of these was accepted before.

#[test]
fn ply_body_must_match_the_header() {
    // The case: the header declares 2 vertices, the body holds 4 and 2 faces. The vertex
    // lines 3 and 4 used to be read as faces ("0 1 0": no corners) and the rest ignored.
    let text = ascii_ply(2, 2, TETRA_BODY);
    let msg = bytes_err("short.ply", text.as_bytes());
    assert_eq!(msg, "short.ply: line 12: face 0 has more values than the header declares");

    // Extra tokens on a record, in vertices and in faces.
    let msg = bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("1 0 0", "1 0 0 7", 1)).as_bytes());
    assert_eq!(msg, "x.ply: line 11: vertex 1 has more values than the header declares");
    let msg = bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("3 0 2 1", "3 0 2 1 3", 1)).as_bytes());
    assert!(msg.contains("face 0 has more values"), "{msg}");
    // Too few values, and a list shorter than its count.
    assert!(bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("1 0 0", "1 0", 1)).as_bytes()).contains("vertex 1 has fewer values"));
    assert!(bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("3 0 2 1", "4 0 2 1", 1)).as_bytes()).contains("face 0"));
    // A value that is not of its type.
    assert!(bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("3 0 2 1", "3 0 2 1.5", 1)).as_bytes()).contains("bad int value \"1.5\""));
    assert!(bytes_err("x.ply", ascii_ply(4, 2, &TETRA_BODY.replacen("3 0 2 1", "256 0 2 1", 1)).as_bytes()).contains("bad uchar value \"256\""));

    // Trailing garbage after the last element.
    let msg = bytes_err("t.ply", ascii_ply(4, 2, &format!("{TETRA_BODY}garbage\n")).as_bytes());
    assert_eq!(msg, "t.ply: line 16: data after the last element the header declares");
    // Trailing whitespace is fine.
    assert_eq!(bytes_ok("t.ply", ascii_ply(4, 2, &format!("{TETRA_BODY}\n \r\n\n")).as_bytes()).mesh.triangle_count(), 2);

    // Binary: trailing bytes are an error, except one line end.
    for big in [false, true] {
        let b = binary_ply(big);
        assert_eq!(bytes_ok("b.ply", &b).mesh.triangle_count(), 1);
        for end in [&b"\n"[..], b"\r\n"] {
            assert_eq!(bytes_ok("b.ply", &[&b[..], end].concat()).mesh.triangle_count(), 1);
        }
        for junk in [&b"\n\n"[..], b"x", b"\0\0\0\0"] {
            let msg = bytes_err("b.ply", &[&b[..], junk].concat());
            assert_eq!(msg, format!("b.ply: {} bytes after the last element the header declares", junk.len()));
        }
    }
}

#[test]
fn ply_header_is_strict() {
    let body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    for (header, want) in [
        ("ply extra\nformat ascii 1.0\n", "PLY magic line"),
        ("ply\nformat ascii 2.0\n", "unsupported: PLY version \"2.0\""),
        ("ply\nformat ascii 1.0\nbogus\n", "unknown keyword \"bogus\""),
        ("ply\nformat ascii 1.0\n\n", "empty line"),
        ("ply\nformat ascii 1.0\nformat ascii 1.0\n", "a second format line"),
        ("ply\nformat ascii 1.0\nproperty float x\n", "property before any element"),
        ("ply\nformat ascii 1.0\nelement vertex 3 4\n", "expected element <name> <count>"),
    ] {
        let text = format!("{header}element vertex 3\n{XYZ}element face 1\n{FACE_LIST}end_header\n{body}");
        let msg = bytes_err("h.ply", text.as_bytes());
        assert!(msg.contains(want), "{header:?}: {msg}");
    }
    let dup = format!("ply\nformat ascii 1.0\nelement vertex 3\n{XYZ}property float x\nelement face 1\n{FACE_LIST}end_header\n{body}");
    assert!(bytes_err("h.ply", dup.as_bytes()).contains("a second property \"x\""));
    let no_format = format!("ply\nelement vertex 3\n{XYZ}end_header\n{body}");
    assert!(bytes_err("h.ply", no_format.as_bytes()).contains("no format line"));
}

#[test]
fn random_bytes_are_not_an_obj() {
    // The case: 4 KB of random bytes named .obj gave an empty stream.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let bytes: Vec<u8> = (0..4096)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as u8
        })
        .collect();
    let msg = bytes_err("r.obj", &bytes);
    assert!(msg.contains("binary data") && msg.contains("not an OBJ file"), "{msg}");
    // Also through the allow-everything limits and gzip.
    let lax = ReadLimits {
        allow_empty: true,
        ..Default::default()
    };
    assert!(message("r.obj", read_mesh_bytes_with("r.obj", &bytes, &lax)).contains("binary data"));
    assert!(message("r.obj.gz", read_mesh_bytes_with("r.obj.gz", &gzip(&bytes), &lax)).contains("binary data"));
    // One NUL in an otherwise fine file.
    assert_eq!(
        bytes_err("n.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\0f 1 2 3\n"),
        "n.obj: binary data (byte 0x00) at byte 24, not an OBJ file"
    );
    assert!(bytes_err("n.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\x01\n").contains("not an OFF file"));
    let ply = ascii_ply(4, 2, TETRA_BODY).replace("3 0 1 3", "3 0 1 3\x7f");
    assert!(bytes_err("n.ply", ply.as_bytes()).contains("not an ascii PLY body"));
}

#[test]
fn obj_corners_must_be_well_formed() {
    let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    // The case.
    let msg = bytes_err("c.obj", format!("{head}f 1/ 2/x/ 3//\n").as_bytes());
    assert_eq!(
        msg,
        "c.obj: line 4: face 0: bad corner \"1/\" (expected v, v/vt, v//vn or v/vt/vn)"
    );
    for bad in ["2/x/", "3//", "1/2/3/4", "1//x", "/1", "1x", "1/1.5", ""] {
        let line = format!("{head}f 1 2 {bad} 3\n");
        if bad.is_empty() {
            continue;
        }
        assert!(bytes_err("c.obj", line.as_bytes()).contains("bad corner"), "{bad}");
    }
    for good in ["f 1 2 3", "f 1/1 2/2 3/3", "f 1//1 2//2 3//3", "f 1/1/1 2/2/2 3/3/3", "f -3/-1 -2/-1 -1/-1"] {
        assert_eq!(bytes_ok("c.obj", format!("{head}{good}\n").as_bytes()).mesh.triangles, vec![[0, 1, 2]], "{good}");
    }
    // Vertices: 3, 4 (w) or 6 (colour) values only.
    for bad in ["v 0 0 0 1 1", "v 0 0 0 1 1 1 1", "v 0 0 0 x"] {
        assert!(bytes_err("v.obj", format!("{bad}\n{head}f 1 2 3\n").as_bytes()).contains("line 1"), "{bad}");
    }
    assert_eq!(bytes_ok("w.obj", format!("v 0 0 0 1\n{head}f 1 2 3\n").as_bytes()).mesh.vertex_count(), 4);
}

#[test]
fn obj_unknown_statements_are_counted() {
    let text = "# c\nmtllib a.mtl\no x\ng y\ns 1\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
                frobnicate 1 2\nf 1 2 3\nl 1 2\nwhatever\nfrobnicate again\n";
    let m = bytes_ok("u.obj", text.as_bytes());
    assert_eq!(m.statements_skipped, 3);
    assert_eq!(m.first_skipped, Some((12, "frobnicate".to_string())));
    assert_eq!(m.mesh.triangle_count(), 1);
    let m = bytes_ok("k.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\ng a\nf 1 2 3\n");
    assert_eq!((m.statements_skipped, m.first_skipped), (0, None));
}

#[test]
fn off_counts_and_trailing_tokens_are_strict() {
    let ok_text = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(bytes_ok("o.off", ok_text.as_bytes()).mesh.triangle_count(), 1);
    for (bad, want) in [
        ("OFF\n3 1 0 9\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "unexpected \"9\" after the counts"),
        ("OFF\n3 1 x\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "bad edge count"),
        ("OFF\n3 1 0\n0 0 0 5\n1 0 0\n0 1 0\n3 0 1 2\n", "vertex 0 has 1 values after its coordinates"),
        ("OFF\n3 1 0\n0 0 0 1 0 0 0 1 0\n3 0 1 2\n", "vertex 0 has 6 values"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 9 9\n", "face 0 has 2 unexpected values"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 red\n", "face 0 has 1 unexpected values"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", "after the last face"),
        ("COFF\n3 1 0\n0 0 0 1 2\n1 0 0\n0 1 0\n3 0 1 2\n", "expected a colour (3 or 4 values)"),
        ("COFF\n3 1 0\n0 0 0 1 2 x\n1 0 0\n0 1 0\n3 0 1 2\n", "bad number \"x\""),
    ] {
        let msg = bytes_err("o.off", bad.as_bytes());
        assert!(msg.contains(want), "{bad:?}: {msg}");
    }
    // What the format allows: face colours (1, 3 or 4 values), vertex colours with COFF, texture
    // coordinates with STOFF, comments anywhere.
    for good in [
        "OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 7\n",
        "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 0.5 0.5 0.5 1 # rgba\n",
        "COFF\n3 1 0\n0 0 0 1 2 3\n1 0 0 1 2 3 255\n0 1 0 9 9 9\n3 0 1 2\n",
        "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n",
        "STCOFF\n3 1 0\n0 0 0 1 2 3 0 0\n1 0 0 1 2 3 4 1 0\n0 1 0 0 1\n3 0 1 2\n",
    ] {
        assert_eq!(bytes_ok("o.off", good.as_bytes()).mesh.triangle_count(), 1, "{good:?}");
    }
}

#[test]
fn a_mesh_without_faces_needs_allow_empty() {
    let allow = ReadLimits {
        allow_empty: true,
        ..Default::default()
    };
    let cases: [(&str, &[u8], usize); 5] = [
        ("e.obj", b"", 0),
        ("p.obj", b"v 0 0 0\nv 1 0 0\n", 0),
        ("s.obj", b"v 0 0 0\nv 1 0 0\nf 1 2\n", 1),
        ("p.off", b"OFF\n2 0 0\n0 0 0\n1 0 0\n", 0),
        (
            "p.ply",
            b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n",
            0,
        ),
    ];
    for (name, data, skipped) in cases {
        let msg = message(name, read_mesh_from(name, data, &ReadLimits::default()));
        if skipped == 0 {
            assert_eq!(msg, format!("{name}: no faces (use --allow-empty to accept a mesh without faces)"));
        } else {
            assert_eq!(
                msg,
                format!("{name}: no faces with 3 or more corners (1 skipped) (use --allow-empty to accept a mesh without faces)")
            );
        }
        assert!(matches!(read_mesh_bytes_with(name, data, &ReadLimits::default()), Err(MeshIoError::Empty { .. })));
        let m = read_mesh_from(name, data, &allow).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.mesh.triangle_count(), 0);
        // The permissive pure form accepts it, as it always did.
        assert_eq!(read_mesh_bytes(name, data).unwrap().mesh, m.mesh);
    }
}

/// The `read_mesh` fuzz target's hand seeds (fuzz/corpus/read_mesh/seed-*) are meshes its first
/// byte's settings accept, so the fuzzer starts from inputs that reach every reader's end.
#[test]
fn fuzz_seeds_are_accepted() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/read_mesh");
    let Ok(entries) = std::fs::read_dir(&dir) else { return };
    let mut seen = 0;
    for e in entries {
        let path = e.unwrap().path();
        if !path.file_name().unwrap().to_string_lossy().starts_with("seed-") {
            continue;
        }
        let input = std::fs::read(&path).unwrap();
        let (&p, rest) = input.split_first().unwrap();
        // The target's first byte: format, .gz, raw, (chunking), allow_empty, small cap.
        let ext = ["ply", "obj", "off", "ply"][(p & 3) as usize];
        let named_gz = p & 4 != 0;
        let data = if named_gz && p & 8 == 0 { gzip(rest) } else { rest.to_vec() };
        let name = format!("seed.{ext}{}", if named_gz { ".gz" } else { "" });
        let limits = ReadLimits {
            max_bytes: if p & 0x80 != 0 { 4 << 10 } else { 1 << 20 },
            allow_empty: p & 0x40 != 0,
        };
        read_mesh_bytes_with(&name, &data, &limits).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        seen += 1;
    }
    assert!(seen >= 10, "{seen} seeds in {}", dir.display());
}
