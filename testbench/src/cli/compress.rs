//! `cde compress`: a mesh file into a BFT stream, with what the compressor did.

use anyhow::{Context as _, Result};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use sw::io::{LoadedMesh, MeshFormat};
use sw::{EncodeOptions, Encoded, Header};
use testbench::files::{cannot, check_paths, index_map_text, load_mesh, write_stream_and_map};
use testbench::progress::with_spinner;

use super::{ms, plural, say};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input mesh file.
    input: PathBuf,
    /// Output stream (.bft).
    #[arg(short = 'o', long = "output", value_name = "OUT.bft")]
    output: PathBuf,
    /// Bits per quantized coordinate.
    #[arg(long, default_value_t = 16, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=16))]
    quant_bits: u8,
    /// Largest frontier the stream may need (the decoder's RAM depth), at least 3.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(3..))]
    max_frontier: Option<u64>,
    /// Also write, one line per input vertex, its index in the stream's vertex array or -1 if dropped.
    #[arg(long, value_name = "MAP.txt")]
    index_map: Option<PathBuf>,
    /// Give every face command a status bit (as the editor and the hardware need).
    #[arg(long)]
    status_bits: bool,
    /// Accept a mesh without faces (an empty stream); refused otherwise.
    #[arg(long)]
    allow_empty: bool,
    /// Stream format version: 2 (predicted vertex section, about half the bytes of 1; docs/format.md §6)
    /// or 1 (raw 16-bit vertex records, what tools written for version 1 read).
    #[arg(long, default_value_t = sw::format::VERSION, value_name = "1|2", value_parser = clap::value_parser!(u16).range(1..=2))]
    format_version: u16,
    /// Version 2: predictions reach back at most 2^N vertices (the decoder's position window RAM).
    #[arg(long, default_value_t = sw::positions::DEFAULT_WINDOW_BITS, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=24))]
    window_bits: u8,
    /// Print the summary as one JSON object (keys below, a public interface) instead of text.
    #[arg(long)]
    json: bool,
}

/// `cde compress --json`: what the text summary says, as one object.
#[derive(serde::Serialize)]
struct Summary {
    input: String,
    output: String,
    input_format: String,
    input_vertices: u64,
    input_triangles: u64,
    degenerate_dropped: u64,
    unreferenced_dropped: u64,
    vertices: u64,
    triangles: u64,
    components: u64,
    bytes: u64,
    vertex_array_bytes: u64,
    command_bytes: u64,
    commands: u64,
    connectivity_bits: u64,
    bits_per_triangle: f64,
    max_frontier: u64,
    max_frontier_limit: u64,
    forced_nulls: u64,
    quant_bits: u8,
    status_bits: bool,
    format_version: u16,
    /// Bytes of the vertex array or section per vertex.
    position_bytes_per_vertex: f64,
    /// The in-process encode alone (`sw::compress`: no file reading or writing), seconds.
    encode_seconds: f64,
    /// triangles / encode_seconds, in M triangles/s.
    encode_mtri_per_s: f64,
}

fn format_name(m: &LoadedMesh) -> String {
    let f = match m.format {
        MeshFormat::Ply => "PLY",
        MeshFormat::Obj => "OBJ",
        MeshFormat::Off => "OFF",
        MeshFormat::Gltf => "glTF",
        MeshFormat::Glb => "GLB",
    };
    if m.gzipped {
        format!("{f}, gzip")
    } else {
        f.to_string()
    }
}

pub fn run(a: Args) -> Result<ExitCode> {
    let max_frontier = match a.max_frontier {
        Some(n) => usize::try_from(n).unwrap_or(usize::MAX),
        None => EncodeOptions::default().max_frontier,
    };
    let opts = EncodeOptions {
        quant_bits: a.quant_bits,
        max_frontier,
        status_bits: a.status_bits,
        format_version: a.format_version,
        window_bits: a.window_bits,
        ..Default::default()
    };
    let (input, output, index_map) = (a.input.as_path(), a.output.as_path(), a.index_map.as_deref());
    check_paths(
        &[(Some(input), "the input")],
        &[(Some(output), "the output"), (index_map, "the --index-map output")],
        &[],
    )?;
    let loaded = load_mesh(input, a.allow_empty)?;
    let mesh = &loaded.mesh;
    let t = Instant::now();
    let enc = with_spinner(format!("compressing {}", input.display()), || sw::compress(mesh, &opts))
        .map_err(|e| cannot("compress", input, e))?;
    let encode_time = t.elapsed();

    // A limited frontier can split the traversal: count the components it would have had without.
    let unlimited_components = if enc.stats.forced_nulls > 0 {
        let free = EncodeOptions { max_frontier: usize::MAX, ..opts.clone() };
        with_spinner("compressing again without the frontier limit", || sw::compress(mesh, &free))
            .ok()
            .map(|e| e.stats.components)
    } else {
        None
    };

    // Stage every output, then rename them together: after an error none of them is new.
    write_stream_and_map(output, &enc.bytes, index_map, || index_map_text(&enc.index_map))?;

    let header = Header::parse(&enc.bytes).context("compressor produced an invalid header")?;
    if a.json {
        let s = &enc.stats;
        let secs = encode_time.as_secs_f64();
        let summary = Summary {
            input: input.display().to_string(),
            output: output.display().to_string(),
            input_format: format_name(&loaded),
            input_vertices: s.input_vertices as u64,
            input_triangles: s.input_triangles as u64,
            degenerate_dropped: s.degenerate_dropped as u64,
            unreferenced_dropped: s.unreferenced_dropped as u64,
            vertices: s.vertices as u64,
            triangles: s.triangles as u64,
            components: s.components as u64,
            bytes: enc.bytes.len() as u64,
            vertex_array_bytes: header.vertex_array_bytes(),
            command_bytes: header.command_bytes(),
            commands: s.commands as u64,
            connectivity_bits: s.connectivity_bits as u64,
            bits_per_triangle: s.bits_per_triangle(),
            max_frontier: s.max_frontier as u64,
            max_frontier_limit: u64::try_from(opts.max_frontier).unwrap_or(u64::MAX),
            forced_nulls: s.forced_nulls as u64,
            quant_bits: opts.quant_bits,
            status_bits: opts.status_bits,
            format_version: header.version,
            position_bytes_per_vertex: per_vertex(header.vertex_array_bytes(), s.vertices as u64),
            encode_seconds: secs,
            encode_mtri_per_s: if secs > 0.0 { s.triangles as f64 / secs / 1e6 } else { 0.0 },
        };
        say!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(ExitCode::SUCCESS);
    }
    say!("compressed {} -> {}", input.display(), output.display());
    print_input(&loaded, &enc);
    print_stream(&enc, &header, &opts, unlimited_components);
    if let Some(p) = index_map {
        say!("  index map      {} ({} lines)", p.display(), enc.index_map.len());
    }
    say!("  encode time    {}", ms(encode_time));
    Ok(ExitCode::SUCCESS)
}

/// Bytes per vertex (0 without vertices).
fn per_vertex(bytes: u64, vertices: u64) -> f64 {
    if vertices == 0 {
        0.0
    } else {
        bytes as f64 / vertices as f64
    }
}

/// What the reader and the compressor's clean-up did with the input.
fn print_input(loaded: &LoadedMesh, enc: &Encoded) {
    let s = &enc.stats;
    say!("  input          {} vertices, {} triangles ({})", s.input_vertices, s.input_triangles, format_name(loaded));
    if loaded.faces_skipped > 0 || loaded.polygons_fanned > 0 {
        say!(
            "  reader         {} faces with < 3 corners skipped, {} polygons fan-triangulated",
            loaded.faces_skipped,
            loaded.polygons_fanned
        );
    }
    if let Some((line, keyword)) = &loaded.first_skipped {
        say!(
            "  reader         {} unknown statements skipped (the first: `{keyword}` on line {line})",
            loaded.statements_skipped
        );
    }
    if !loaded.dropped_attributes.is_empty() {
        say!("  reader         glTF attributes dropped: {}", loaded.dropped_attributes.join(", "));
    }
    if loaded.primitives_skipped > 0 {
        say!("  reader         {} glTF primitives without triangles skipped", loaded.primitives_skipped);
    }
    say!(
        "  dropped        {} degenerate faces, {} unreferenced vertices",
        s.degenerate_dropped,
        s.unreferenced_dropped
    );
}

/// The stream's size, connectivity and frontier.
fn print_stream(enc: &Encoded, header: &Header, opts: &EncodeOptions, unlimited_components: Option<usize>) {
    let s = &enc.stats;
    say!(
        "  stream         {} vertices, {} triangles, {}",
        s.vertices,
        s.triangles,
        plural(s.components as u64, "component")
    );
    say!(
        "  size           {} bytes (format version {}: vertex {} {} = {:.2} B/vertex, commands {}), {} commands",
        enc.bytes.len(),
        header.version,
        if header.version >= 2 { "section" } else { "array" },
        header.vertex_array_bytes(),
        per_vertex(header.vertex_array_bytes(), s.vertices as u64),
        header.command_bytes(),
        s.commands
    );
    say!("  connectivity   {} bits = {:.3} bits/triangle", s.connectivity_bits, s.bits_per_triangle());
    say!("  max frontier   {} (limit {})", s.max_frontier, opts.max_frontier);
    if s.forced_nulls > 0 {
        let extra = match unlimited_components {
            Some(free) if s.components > free => {
                format!("forced {} new components ({} instead of {})", s.components - free, s.components, free)
            }
            Some(_) => "forced no new components".to_string(),
            None => "may have forced new components".to_string(),
        };
        say!("  forced NULLs   {}: the frontier limit {} {extra}", s.forced_nulls, opts.max_frontier);
    }
}
