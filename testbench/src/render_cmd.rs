//! `cde render`: a PNG of the triangles that the golden decoder or the cycle model emits.

use crate::output::write_bytes_atomic;
use crate::{cannot, say};
use anyhow::Result;
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;
use testbench::render::{self, View};

/// Whose triangles to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum From {
    /// The golden decoder (sw).
    #[default]
    Golden,
    /// The cycle model of the hardware decoder, with its own vertex records.
    Model,
}

impl std::fmt::Display for From {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            From::Golden => "golden",
            From::Model => "model",
        })
    }
}

/// Decodes `input` with the golden decoder or the model (`config`, the defaults otherwise), renders it
/// with `view` (see [`render::VIEW_SYNTAX`]) and writes `output` atomically.
pub fn cmd_render(input: &Path, output: &Path, from: From, view: Option<&str>, config: Option<&Path>) -> Result<ExitCode> {
    let view = match view {
        Some(s) => View::parse(s).map_err(|e| anyhow::anyhow!("--view: {e} (see cde render --help)"))?,
        None => View::default(),
    };
    crate::check_paths(&[(Some(input), "the input"), (config, "the --config file")], &[(Some(output), "the output")], &[])?;
    let bytes = crate::read_stream(input)?;
    let scene = match from {
        From::Golden => render::golden_scene(&bytes).map_err(|e| cannot("decode", input, e))?,
        From::Model => {
            let cfg = crate::verify_cmd::load_config(config)?;
            crate::progress::with_spinner(format!("simulating {}", input.display()), || render::model_scene(&cfg, &bytes))
                .map_err(|e| match e {
                    render::SceneError::Config(_) => cannot("read", config.unwrap_or(input), e),
                    _ => cannot("decode", input, e),
                })?
        }
    };
    let (img, stats) = render::render_with_stats(&scene.positions, &scene.triangles, &view);
    let png = render::encode_png(&img);
    write_bytes_atomic(output, &png).map_err(|e| cannot("write", output, e))?;
    let skipped = if stats.skipped() > 0 { format!(", {} skipped (bad vertex id or position)", stats.skipped()) } else { String::new() };
    say!(
        "{}: {}x{} from the {}, {} triangles ({} front, {} back{skipped}), {} deleted faces left out, {:.1}% of pixels covered; {} bytes",
        output.display(),
        img.width,
        img.height,
        match from {
            From::Golden => "golden decoder",
            From::Model => "hardware model",
        },
        stats.triangles,
        stats.front,
        stats.back,
        scene.deleted,
        100.0 * stats.covered as f64 / (img.width as f64 * img.height as f64),
        png.len()
    );
    Ok(ExitCode::SUCCESS)
}
