//! Test vectors for an external HDL testbench (`cde vectors`): the stream as a `$readmemh` file and the
//! outputs the decoder must produce, from the golden decoder, with the cycle counts the cycle model
//! gives. Pure: the files' contents as strings; the CLI writes them. Layout: docs/vectors.md.

use crate::golden::{Golden, GoldenEnd};
use rtl_model::Config;
use std::fmt::Write as _;

/// The files of one vector set: (file name, contents).
pub struct Vectors {
    pub files: Vec<(&'static str, String)>,
    pub summary: Summary,
}

/// The counts `expected.txt` and `counts.hex` carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Summary {
    pub bytes: u64,
    pub triangles: u64,
    pub suppressed: u64,
    pub vertices: u64,
    pub commands: u64,
    /// The cycle model's cycles with the downstream always ready (the configuration's).
    pub cycles: u64,
    /// CRC-32 of the live triangles' vertex ids in order (little-endian u32s), as `cde verify` prints.
    pub checksum: u32,
}

/// One `$readmemh` word a line, `digits` hex digits, after a `//` header comment.
fn hex_lines(comment: &str, digits: usize, words: impl IntoIterator<Item = u128>) -> String {
    let mut s = format!("// {comment}\n");
    for w in words {
        let _ = writeln!(s, "{:0width$x}", w, width = digits);
    }
    s
}

/// Builds the vectors of `bytes` for the hardware `cfg`. Fails when the golden decoder rejects the
/// stream or the model does not finish it (vectors are for streams the hardware must take).
pub fn vectors(bytes: &[u8], cfg: &Config) -> Result<Vectors, String> {
    let g = Golden::decode(bytes);
    if g.end != GoldenEnd::Decoded {
        return Err(format!("the golden decoder does not decode the stream: {}", g.end));
    }
    let run = rtl_model::simulate(cfg, bytes, false).map_err(|e| e.to_string())?;
    if let Some(e) = run.error {
        return Err(format!("the hardware stops: {e}"));
    }
    let mut crc = crc32fast::Hasher::new();
    for t in &g.live {
        for v in t.v {
            crc.update(&v.to_le_bytes());
        }
    }
    let summary = Summary {
        bytes: bytes.len() as u64,
        triangles: g.live.len() as u64,
        suppressed: g.suppressed.len() as u64,
        vertices: g.vertices.len() as u64,
        commands: g.commands.len() as u64,
        cycles: run.perf.cycles,
        checksum: crc.finalize(),
    };
    let tri = |t: &rtl_model::Triangle| (t.v[0] as u128) << 64 | (t.v[1] as u128) << 32 | t.v[2] as u128;
    let files = vec![
        (
            "stream.hex",
            hex_lines(
                "the stream, one byte a line (reg [7:0] stream [0:BYTES-1])",
                2,
                bytes.iter().map(|&b| b as u128),
            ),
        ),
        (
            "triangles.hex",
            hex_lines(
                "live triangles in output order: {v0, v1, v2}, 32 bits each (reg [95:0])",
                24,
                g.live.iter().map(tri),
            ),
        ),
        (
            "suppressed.hex",
            hex_lines(
                "faces the status-bit filter drops, in order: {v0, v1, v2} (reg [95:0])",
                24,
                g.suppressed.iter().map(tri),
            ),
        ),
        (
            "vertices.hex",
            hex_lines(
                "vertex channel in order: {x, y, z, colour}, 16 bits each (reg [63:0])",
                16,
                g.vertices.iter().map(|v| {
                    (v.q[0] as u128) << 48 | (v.q[1] as u128) << 32 | (v.q[2] as u128) << 16 | v.colour as u128
                }),
            ),
        ),
        (
            "counts.hex",
            hex_lines(
                "bytes, triangles, suppressed, vertices, commands, cycles, checksum (reg [63:0] counts [0:6])",
                16,
                [
                    summary.bytes,
                    summary.triangles,
                    summary.suppressed,
                    summary.vertices,
                    summary.commands,
                    summary.cycles,
                    summary.checksum as u64,
                ]
                .map(|x| x as u128),
            ),
        ),
        (
            "expected.txt",
            format!(
                "bytes {}\ntriangles {}\nsuppressed {}\nvertices {}\ncommands {}\ncycles {}\nchecksum {:08x}\n",
                summary.bytes,
                summary.triangles,
                summary.suppressed,
                summary.vertices,
                summary.commands,
                summary.cycles,
                summary.checksum
            ),
        ),
    ];
    Ok(Vectors { files, summary })
}
