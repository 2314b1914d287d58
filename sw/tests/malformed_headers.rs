//! Malformed stream headers: bad magic, versions, reserved bits, quantization, bounding boxes, hostile
//! counts (rejected without a header-sized allocation) and a lowered frontier limit. The corruptions of
//! the command stream are in `malformed.rs`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;

use sw::format::{CommandError, CommandErrorKind};
use sw::{decode_all, Decoder, FormatError, Header, StreamError};

mod common;
use common::streams::*;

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
        assert_eq!(u16::from_le_bytes([s.bytes[4], s.bytes[5]]), 1);
        for bad in [0, sw::format::LATEST_VERSION + 1, u16::MAX] {
            let b = patch(&s.bytes, 4, &bad.to_le_bytes());
            assert_eq!(Decoder::new(&b).err(), Some(FormatError::UnsupportedVersion { found: bad }), "{}", s.name);
        }
        // A version 1 stream read as version 2 has no window and the wrong layout: a header error.
        let b = patch(&s.bytes, 4, &2u16.to_le_bytes());
        assert!(matches!(Decoder::new(&b), Err(FormatError::BadHeader { .. })), "{}", s.name);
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
            assert!(
                matches!(Decoder::new(&b), Err(FormatError::BadHeader { field: "reserved", .. })),
                "{}: byte {off}",
                s.name
            );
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

/// A finite box whose extent or quantization grid overflows `f64` (the encoder refuses such a box): the
/// connectivity and the quantized records do not depend on it, so the header parses (as the hardware's
/// does), but the decoders that produce positions refuse the stream instead of giving infinite
/// coordinates; the largest grids that fit decode to finite positions.
#[test]
fn bbox_whose_grid_overflows_gives_no_positions() {
    let verdict = |b: &[u8]| -> String {
        let d = Decoder::new(b).expect("the header parses");
        let h = *d.header();
        let grid_ok = sw::format::grid_step(h.bbox_min, h.bbox_max, h.quant_bits).is_ok();
        if h.version == 1 && h.vertex_count > 0 {
            assert_eq!(d.position(0).is_some(), grid_ok, "Decoder::position agrees with decode_all");
        }
        for decode in [sw::decode_all, sw::decode_mesh] {
            if let Err(e) = decode(b) {
                return format!("{e}");
            }
        }
        let d = sw::decode_all(b).unwrap();
        assert!(d.mesh.positions.iter().flatten().all(|c| c.is_finite()), "a position decoded to infinity");
        "Ok".into()
    };
    for s in all_samples() {
        let h = header_of(&s.bytes);
        for axis in 0..3 {
            // The extent itself overflows.
            let mut hh = h;
            hh.bbox_min[axis] = -f64::MAX;
            hh.bbox_max[axis] = f64::MAX;
            let v = verdict(&with_header(&s.bytes, &hh));
            assert!(v.contains("extent overflows"), "{}: extent on {axis}: {v}", s.name);
            // A finite extent on another axis, laid from near f64::MAX on this one.
            let other = (axis + 1) % 3;
            let mut hh = h;
            hh.bbox_min = [0.0; 3];
            hh.bbox_max = [0.0; 3];
            hh.bbox_max[other] = f64::MAX / 2.0;
            hh.bbox_min[axis] = f64::MAX * 0.75;
            hh.bbox_max[axis] = f64::MAX * 0.75;
            let v = verdict(&with_header(&s.bytes, &hh));
            assert!(v.contains("quantization grid overflows"), "{}: grid on {axis}: {v}", s.name);
            // The same extent from 0 fits.
            hh.bbox_min[axis] = 0.0;
            hh.bbox_max[axis] = 0.0;
            assert_eq!(verdict(&with_header(&s.bytes, &hh)), "Ok", "{}: fitting grid on {axis}", s.name);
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
            assert!(
                largest < 1 << 16,
                "{}: {name}: allocated {largest} bytes at once for a {}-byte stream",
                s.name,
                b.len()
            );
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
                Err(StreamError::Command(CommandError {
                    kind: CommandErrorKind::FrontierOverflow { len, max: m },
                    ..
                })) => {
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
