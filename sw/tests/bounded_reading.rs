//! The mesh readers' limits (issue 11, item 1): reading is bounded and incremental (an endless or huge
//! input fails fast within the cap). Every reproduction from the issue is here; each passed (wrongly)
//! before.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::{self, Read};
use std::time::{Duration, Instant};

use sw::io::{
    read_mesh_bytes_with, read_mesh_file, read_mesh_file_with, read_mesh_from, MeshIoError, ReadLimits,
    DEFAULT_MAX_INPUT_BYTES,
};

mod common;
use common::mesh_io::gzip;
use common::readers::*;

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
        let mut reader = Counting { inner: Cycle::new(prefix, unit), given: 0 };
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
    assert_eq!(msg, "bomb.obj.gz: decompressed input is larger than the 1 MiB cap (raise it with --max-input-mib)");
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
    let (r, peak, dt) = measured(|| read_mesh_from("e.obj.gz", Cycle::new(b"", &empty_member), &limits(cap)));
    assert_eq!(message("e.obj.gz", r), "e.obj.gz: input is larger than the 1 MiB cap (raise it with --max-input-mib)");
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
        assert_eq!(msg, format!("t.ply: input is larger than the {}-byte cap (raise it with --max-input-mib)", n - 1));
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
        (
            "c.off",
            b"\xef\xbb\xbf# comment\nCOFF 3 1\n0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9 255\n3 0 1 2 1 1 1\n".to_vec(),
        ),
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
