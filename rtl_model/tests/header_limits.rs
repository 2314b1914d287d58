//! Header fields at their limits (docs/results-recorded.md, "Mutation testing of the cycle model"):
//! every header field exactly at its limit and one past it, accepted and rejected exactly where
//! docs/format.md section 1 (and `sw::Header::parse`) draws the line, and the derived fields and the
//! watchdog budget of docs/rtl.md section 5 exactly.

use rtl_model::header::{check_header, MAX_VERTICES};
use rtl_model::types::HeaderCheck;
use rtl_model::ErrorCode;

/// The header fields, and a 96-byte header with the length they imply.
#[derive(Clone, Copy, Debug)]
struct H {
    flags: u16,
    quant_bits: u8,
    bbox: [f64; 6],
    vertex_count: u32,
    triangle_count: u32,
    command_count: u32,
    component_count: u32,
    max_frontier: u32,
    isolated: u32,
    command_bits: u64,
}

impl H {
    /// A consistent small header (a tetrahedron's counts).
    fn base() -> H {
        H {
            flags: 0,
            quant_bits: 16,
            bbox: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            vertex_count: 4,
            triangle_count: 4,
            command_count: 5,
            component_count: 1,
            max_frontier: 4,
            isolated: 0,
            command_bits: 20,
        }
    }
    fn bytes(&self) -> [u8; 112] {
        let mut b = [0u8; 112];
        b[0..4].copy_from_slice(b"CDEB");
        b[4..6].copy_from_slice(&1u16.to_le_bytes());
        b[6..8].copy_from_slice(&self.flags.to_le_bytes());
        b[8] = self.quant_bits;
        for (i, x) in self.bbox.iter().enumerate() {
            b[16 + 8 * i..24 + 8 * i].copy_from_slice(&x.to_le_bytes());
        }
        let f = [
            self.vertex_count,
            self.triangle_count,
            self.command_count,
            self.component_count,
            self.max_frontier,
            self.isolated,
        ];
        for (i, x) in f.iter().enumerate() {
            b[64 + 4 * i..68 + 4 * i].copy_from_slice(&x.to_le_bytes());
        }
        b[88..96].copy_from_slice(&self.command_bits.to_le_bytes());
        b
    }
    fn record_bits(&self) -> u64 {
        3 * self.quant_bits as u64 + if self.flags & 2 != 0 { 16 } else { 0 }
    }
    /// The stream length docs/format.md derives from the fields.
    fn len(&self) -> u64 {
        96 + (self.vertex_count as u64 * self.record_bits()).div_ceil(8) + self.command_bits.div_ceil(8) + 4
    }
    fn check_with(&self, depth: u32) -> Result<rtl_model::header::Hdr, (ErrorCode, u64)> {
        check_header(&self.bytes(), self.len(), depth, 16, 8, 12)
    }
    fn check(&self) -> Result<rtl_model::header::Hdr, (ErrorCode, u64)> {
        self.check_with(1 << 24)
    }
}

fn rejects(h: H, why: HeaderCheck) {
    assert_eq!(h.check().map(|_| ()), Err((ErrorCode::HeaderInvalid, why as u64)), "{h:?}");
}

fn accepts(h: H) -> rtl_model::header::Hdr {
    match h.check() {
        Ok(x) => x,
        Err(e) => panic!("{h:?} rejected: {e:?}"),
    }
}

#[test]
fn vertex_count_at_its_limit() {
    // 2^31 - 2 is the largest vertex count (ids 0 ..= 2^31 - 3, and 2^31 - 1 stays free); the length
    // check runs after the count check, so the huge implied length is passed as the DMA length.
    let mut h = H::base();
    h.vertex_count = MAX_VERTICES;
    assert_eq!(MAX_VERTICES, (1 << 31) - 2);
    let x = accepts(h);
    assert_eq!((x.vertex_count, x.id_bits, x.traversed), (MAX_VERTICES, 31, MAX_VERTICES));
    assert_eq!(x.cmd_off, 96 + (MAX_VERTICES as u64 * 48).div_ceil(8));
    h.vertex_count = MAX_VERTICES + 1;
    rejects(h, HeaderCheck::VertexCount);
    h.vertex_count = u32::MAX;
    rejects(h, HeaderCheck::VertexCount);
}

#[test]
fn quant_bits_and_flags_at_their_limits() {
    for q in [1u8, 2, 15, 16] {
        let mut h = H::base();
        h.quant_bits = q;
        let x = accepts(h);
        assert_eq!((x.quant_bits, x.record_bits), (q, 3 * q as u32));
        h.flags = 2;
        assert_eq!(accepts(h).record_bits, 3 * q as u32 + 16);
    }
    for q in [0u8, 17, 255] {
        let mut h = H::base();
        h.quant_bits = q;
        rejects(h, HeaderCheck::QuantBits);
    }
    for f in [0u16, 1, 2, 3] {
        let mut h = H::base();
        h.flags = f;
        let x = accepts(h);
        assert_eq!((x.flags, x.status_bits(), x.colours()), (f, f & 1 != 0, f & 2 != 0));
    }
    for f in [4u16, 5, 8, 0x8000] {
        let mut h = H::base();
        h.flags = f;
        rejects(h, HeaderCheck::Flags);
    }
}

#[test]
fn bounding_box_min_equal_to_max_is_accepted() {
    for i in 0..3 {
        let mut h = H::base();
        h.bbox[i] = 0.5;
        h.bbox[3 + i] = 0.5;
        accepts(h);
        h.bbox[3 + i] = 0.5 - f64::EPSILON;
        rejects(h, HeaderCheck::BboxOrder);
        h.bbox[3 + i] = f64::MAX;
        accepts(h);
        h.bbox[i] = f64::MIN;
        accepts(h);
        h.bbox[3 + i] = f64::INFINITY;
        rejects(h, HeaderCheck::BboxNotFinite);
    }
}

#[test]
fn counts_at_their_limits() {
    // isolated == vertex_count (nothing traversed) is accepted, one more is not.
    let mut h = H::base();
    h.isolated = h.vertex_count;
    assert_eq!(accepts(h).traversed, 0);
    h.isolated = h.vertex_count + 1;
    rejects(h, HeaderCheck::Isolated);
    let mut h = H::base();
    h.vertex_count = 0;
    h.isolated = 0;
    assert_eq!((accepts(h).traversed, accepts(h).id_bits), (0, 1));
    h.isolated = 1;
    rejects(h, HeaderCheck::Isolated);

    // command_count == command_bits (one bit per command) is accepted, one more is not.
    let mut h = H::base();
    h.command_bits = h.command_count as u64;
    accepts(h);
    h.command_bits = h.command_count as u64 - 1;
    rejects(h, HeaderCheck::CommandCount);

    // triangle_count == command_count is accepted, one more is not.
    let mut h = H::base();
    h.triangle_count = h.command_count;
    accepts(h);
    h.triangle_count = h.command_count + 1;
    rejects(h, HeaderCheck::TriangleCount);

    // component_count == triangle_count is accepted, one more is not.
    let mut h = H::base();
    h.component_count = h.triangle_count;
    accepts(h);
    h.component_count = h.triangle_count + 1;
    rejects(h, HeaderCheck::ComponentCount);

    // max_frontier == command_count + 3 is accepted, + 4 is not; also at the u32 edge (the sum is
    // taken in 64 bits).
    let mut h = H::base();
    h.max_frontier = h.command_count + 3;
    assert_eq!(accepts(h).limit, h.command_count as u64 + 3);
    h.max_frontier = h.command_count + 4;
    rejects(h, HeaderCheck::MaxFrontier);
    let mut h = H::base();
    h.command_count = u32::MAX;
    h.triangle_count = 4;
    h.command_bits = u32::MAX as u64;
    h.max_frontier = u32::MAX;
    assert_eq!(
        h.check_with(1 << 24).map(|_| ()),
        Err((ErrorCode::FrontierOverflow, ((u32::MAX as u64) << 32) | 1 << 24))
    );

    // max_frontier == the RAM depth is accepted (limit = depth), one more overflows the RAM.
    let mut h = H::base();
    h.command_count = 100;
    h.command_bits = 200;
    h.max_frontier = 64;
    assert_eq!(h.check_with(64).map(|x| x.limit), Ok(64));
    assert_eq!(h.check_with(128).map(|x| x.limit), Ok(64));
    h.max_frontier = 65;
    assert_eq!(h.check_with(64).map(|_| ()), Err((ErrorCode::FrontierOverflow, (65 << 32) | 64)));
}

#[test]
fn stream_length_at_its_limits() {
    // The shortest stream: header and CRC, nothing else (all counts zero) is accepted by the header
    // check; 99 bytes are too short. One byte more or less than the implied length is a length error.
    let mut h = H::base();
    h.vertex_count = 0;
    h.triangle_count = 0;
    h.command_count = 0;
    h.component_count = 0;
    h.max_frontier = 0;
    h.command_bits = 0;
    assert_eq!(h.len(), 100);
    assert!(check_header(&h.bytes(), 100, 4096, 16, 8, 12).is_ok());
    assert_eq!(
        check_header(&h.bytes(), 99, 4096, 16, 8, 12).map(|_| ()),
        Err((ErrorCode::HeaderInvalid, HeaderCheck::TooShort as u64))
    );
    let h = H::base();
    for d in [-1i64, 1] {
        let len = (h.len() as i64 + d) as u64;
        assert_eq!(
            check_header(&h.bytes(), len, 4096, 16, 8, 12).map(|_| ()),
            Err((ErrorCode::HeaderInvalid, HeaderCheck::Length as u64))
        );
    }
    // Partial bytes round up: 3 vertices of 3 x 1 bit = 9 bits = 2 bytes; 9 command bits = 2 bytes.
    let mut h = H::base();
    h.quant_bits = 1;
    h.vertex_count = 3;
    h.command_bits = 9;
    assert_eq!(h.len(), 96 + 2 + 2 + 4);
    assert_eq!(check_header(&h.bytes(), 104, 4096, 16, 8, 12).map(|x| x.cmd_off), Ok(98));
    assert!(check_header(&h.bytes(), 103, 4096, 16, 8, 12).is_err());
}

#[test]
fn watchdog_budget_is_the_documented_formula() {
    // docs/rtl.md section 5: 65536 + 2 (L + 4) (len / W + 16) + 32 command_bits + 2 vertex_count.
    for (l, w) in [(16u32, 8u32), (1, 1), (64, 16), (7, 2)] {
        for (vc, bits) in [(4u32, 20u64), (1000, 12345), (0, 0)] {
            let mut h = H::base();
            h.vertex_count = vc;
            h.isolated = 0;
            h.command_bits = bits.max(h.command_count as u64);
            if bits == 0 {
                h.vertex_count = 0;
                h.triangle_count = 0;
                h.command_count = 0;
                h.component_count = 0;
                h.max_frontier = 0;
            }
            let len = h.len();
            let x = check_header(&h.bytes(), len, 4096, l, w, 12).unwrap();
            let want =
                65536 + 2 * (l as u64 + 4) * (len / w as u64 + 16) + 32 * h.command_bits + 2 * h.vertex_count as u64;
            assert_eq!(x.budget, want, "L {l} W {w} {h:?}");
            assert_eq!(x.len, len);
        }
    }
    // Saturating, never wrapping.
    let mut h = H::base();
    h.command_bits = u64::MAX / 4;
    assert_eq!(check_header(&h.bytes(), h.len(), 4096, 16, 8, 12).unwrap().budget, u64::MAX);
}
