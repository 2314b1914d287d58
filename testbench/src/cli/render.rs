//! `cde render`: a PNG of the triangles that the golden decoder or the cycle model emits.

use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

use testbench::files::{cannot, check_paths, load_config, read_stream, write_file};
use testbench::progress::with_spinner;
use testbench::render::{self, Source, View};

use super::say;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input stream (.bft).
    input: PathBuf,
    /// Output image (.png).
    #[arg(short = 'o', long = "output", value_name = "OUT.png")]
    output: PathBuf,
    /// Which decoder's triangles to draw.
    #[arg(long, value_enum, default_value = "golden")]
    from: From,
    /// Camera and shading, e.g. `az=30,el=20,zoom=1.2,size=800x600,shade=lambert`.
    #[arg(long, value_name = "VIEW", long_help = render::VIEW_SYNTAX)]
    view: Option<String>,
    /// Hardware parameters for `--from model` (RON).
    #[arg(long, value_name = "HW.ron")]
    config: Option<PathBuf>,
}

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

/// Decodes the input with the golden decoder or the model (`--config`, the defaults otherwise),
/// renders it with `--view` (see [`render::VIEW_SYNTAX`]) and writes the PNG atomically.
pub fn run(a: Args) -> Result<ExitCode> {
    let (input, output, config) = (a.input.as_path(), a.output.as_path(), a.config.as_deref());
    let view = match &a.view {
        Some(s) => View::parse(s).map_err(|e| anyhow::anyhow!("--view: {e} (see cde render --help)"))?,
        None => View::default(),
    };
    check_paths(&[(Some(input), "the input"), (config, "the --config file")], &[(Some(output), "the output")], &[])?;
    let bytes = read_stream(input)?;
    let source = match a.from {
        From::Golden => Source::Golden,
        From::Model => Source::Model,
    };
    let scene = match source {
        Source::Golden => render::golden_scene(&bytes).map_err(|e| cannot("decode", input, e))?,
        Source::Model => {
            let cfg = load_config(config)?;
            with_spinner(format!("simulating {}", input.display()), || render::model_scene(&cfg, &bytes)).map_err(
                |e| match e {
                    render::SceneError::Config(_) => cannot("read", config.unwrap_or(input), e),
                    _ => cannot("decode", input, e),
                },
            )?
        }
    };
    let (img, stats) = render::render_with_stats(&scene.positions, &scene.triangles, &view);
    let png = render::encode_png(&img);
    write_file(output, &png)?;
    let skipped = if stats.skipped() > 0 {
        format!(", {} skipped (bad vertex id or position)", stats.skipped())
    } else {
        String::new()
    };
    say!(
        "{}: {}x{} from the {}, {} triangles ({} front, {} back{skipped}), {} deleted faces left out, {:.1}% of pixels covered; {} bytes",
        output.display(),
        img.width,
        img.height,
        match source {
            Source::Golden => "golden decoder",
            Source::Model => "hardware model",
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
