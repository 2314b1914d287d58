//! What `cde stats` (and `cde demo`) report about a stream: one struct, printed as a table or as
//! one JSON object. The JSON keys are a public interface.

use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use sw::decode::DecodeStats;
use sw::{Header, Opcode};

/// Statistics of one decoded stream.
#[derive(Clone, Debug, Serialize)]
pub struct StreamReport {
    /// Stream length in bytes.
    pub bytes: u64,
    pub vertices: u64,
    /// Face commands in the stream, live and deleted.
    pub triangles: u64,
    pub live_triangles: u64,
    pub deleted_triangles: u64,
    /// Commands, START and END included.
    pub commands: u64,
    pub components: u64,
    /// One-face components seeded by three old vertices (what the editor's add-face appends).
    pub appended_components: u64,
    /// Status bits in the command stream, and their share of its bits.
    pub status_bit_count: u64,
    pub status_bit_overhead: f64,
    /// Length of the command stream in bits.
    pub connectivity_bits: u64,
    /// connectivity_bits / triangles (0 without triangles).
    pub bits_per_triangle: f64,
    /// Largest frontier the decoder reached.
    pub max_frontier: u64,
    /// The header's max_frontier (the decoder RAM depth the stream asks for).
    pub header_max_frontier: u32,
    pub quant_bits: u8,
    pub status_bits: bool,
    pub colours: bool,
    pub vertex_array_bytes: u64,
    pub command_bytes: u64,
    /// The stream's format version (1 or 2).
    pub format_version: u16,
    /// Bytes of the vertex array (version 1) or vertex section (version 2) per vertex record, colours
    /// included (0 without vertices).
    pub position_bytes_per_vertex: f64,
    /// Version 2: move-vertex override records after the command stream (0 in version 1).
    pub override_records: u32,
    /// Commands per opcode name ("NEW", "CLOSE_RIGHT", ...), only opcodes that occur.
    pub histogram: BTreeMap<String, u64>,
    /// Face commands with their status bit set, per opcode name.
    pub deleted_histogram: BTreeMap<String, u64>,
}

fn by_name(h: &BTreeMap<Opcode, u64>) -> BTreeMap<String, u64> {
    h.iter().map(|(op, n)| (op.name().to_string(), *n)).collect()
}

impl StreamReport {
    pub fn new(bytes: u64, header: &Header, s: &DecodeStats) -> StreamReport {
        StreamReport {
            bytes,
            vertices: s.vertices,
            triangles: s.triangles,
            live_triangles: s.triangles - s.deleted,
            deleted_triangles: s.deleted,
            commands: s.commands,
            components: s.components,
            appended_components: s.appended_components,
            status_bit_count: s.status_bits,
            status_bit_overhead: if s.connectivity_bits == 0 {
                0.0
            } else {
                s.status_bits as f64 / s.connectivity_bits as f64
            },
            connectivity_bits: s.connectivity_bits,
            bits_per_triangle: if s.triangles == 0 { 0.0 } else { s.connectivity_bits as f64 / s.triangles as f64 },
            max_frontier: s.max_frontier,
            header_max_frontier: header.max_frontier,
            quant_bits: header.quant_bits,
            status_bits: header.status_bits(),
            colours: header.colours(),
            vertex_array_bytes: header.vertex_array_bytes(),
            command_bytes: header.command_bytes(),
            format_version: header.version,
            position_bytes_per_vertex: if s.vertices == 0 {
                0.0
            } else {
                header.vertex_array_bytes() as f64 / s.vertices as f64
            },
            override_records: header.override_count,
            histogram: by_name(&s.histogram),
            deleted_histogram: by_name(&s.deleted_histogram),
        }
    }

    /// The human-readable table.
    pub fn table(&self, name: &str) -> String {
        let mut o = String::new();
        let row = |o: &mut String, k: &str, v: String| {
            let _ = writeln!(o, "  {k:<22} {v}");
        };
        let _ = writeln!(o, "{name}");
        row(&mut o, "stream bytes", self.bytes.to_string());
        let vname = if self.format_version >= 2 { "  vertex section" } else { "  vertex array" };
        row(
            &mut o,
            vname,
            format!("{} bytes, {:.2} per vertex", self.vertex_array_bytes, self.position_bytes_per_vertex),
        );
        row(&mut o, "  commands", format!("{} bytes", self.command_bytes));
        if self.override_records > 0 {
            row(&mut o, "  overrides", format!("{} moved vertices", self.override_records));
        }
        row(&mut o, "format version", self.format_version.to_string());
        row(&mut o, "vertices", self.vertices.to_string());
        let tri = if self.deleted_triangles > 0 {
            format!("{} ({} live, {} deleted)", self.triangles, self.live_triangles, self.deleted_triangles)
        } else {
            self.triangles.to_string()
        };
        row(&mut o, "triangles", tri);
        let comps = if self.appended_components > 0 {
            format!("{} ({} appended one-face components)", self.components, self.appended_components)
        } else {
            self.components.to_string()
        };
        row(&mut o, "components", comps);
        row(&mut o, "commands", self.commands.to_string());
        row(&mut o, "connectivity bits", self.connectivity_bits.to_string());
        row(&mut o, "bits/triangle", format!("{:.3}", self.bits_per_triangle));
        row(&mut o, "max frontier", format!("{} (header {})", self.max_frontier, self.header_max_frontier));
        row(&mut o, "quantization", format!("{} bits", self.quant_bits));
        let sb = if self.status_bits {
            format!(
                "yes: {} bits, {:.1}% of the command stream",
                self.status_bit_count,
                100.0 * self.status_bit_overhead
            )
        } else {
            "no".to_string()
        };
        row(&mut o, "status bits", sb);
        row(&mut o, "colours", if self.colours { "yes (5:5:5)" } else { "no" }.to_string());
        let _ = writeln!(o, "  {:<14} {:>12} {:>8}", "opcode", "count", "share");
        let total: u64 = self.histogram.values().sum();
        // Opcode order (shortest code first), not alphabetical.
        for op in Opcode::ALL {
            let Some(&n) = self.histogram.get(op.name()) else { continue };
            let share = if total == 0 { 0.0 } else { 100.0 * n as f64 / total as f64 };
            let deleted = match self.deleted_histogram.get(op.name()) {
                Some(d) => format!("  ({d} deleted)"),
                None => String::new(),
            };
            let _ = writeln!(o, "  {:<14} {n:>12} {share:>7.2}%{deleted}", op.name());
        }
        o
    }
}
