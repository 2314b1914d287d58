//! `cde decompress`: a stream decoded into a mesh file.

use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use testbench::files::{cannot, check_paths};
use testbench::progress::with_spinner;

use super::{load_stream, ms, say};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input stream (.bft).
    input: PathBuf,
    /// Output mesh (.obj, .ply, .glb or .gltf with an embedded buffer; optionally .gz).
    #[arg(short = 'o', long = "output", value_name = "OUT.{obj,ply,glb,gltf}")]
    output: PathBuf,
}

/// Whether the mesh writer can write this name (checked before decoding a big stream).
fn writable_mesh_name(path: &Path) -> bool {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let base = name.strip_suffix(".gz").unwrap_or(&name);
    matches!(base.rsplit_once('.'), Some((_, "obj" | "ply" | "glb" | "gltf")))
}

pub fn run(a: Args) -> Result<ExitCode> {
    let (input, output) = (a.input.as_path(), a.output.as_path());
    check_paths(&[(Some(input), "the input")], &[(Some(output), "the output")], &[])?;
    if !writable_mesh_name(output) {
        return Err(cannot(
            "write",
            output,
            "unsupported output format (expected .obj, .ply, .glb or .gltf, optionally .gz)",
        ));
    }
    let (_, dec, decode_time) = load_stream(input)?;
    with_spinner(format!("writing {}", output.display()), || testbench::output::write_mesh(&dec.mesh, output))
        .map_err(|e| cannot("write", output, e))?;
    say!(
        "decompressed {} -> {}: {} vertices, {} triangles",
        input.display(),
        output.display(),
        dec.mesh.positions.len(),
        dec.mesh.triangles.len()
    );
    if dec.stats.deleted > 0 {
        say!("  {} deleted faces left out", dec.stats.deleted);
    }
    say!("  decode time    {}", ms(decode_time));
    Ok(ExitCode::SUCCESS)
}
