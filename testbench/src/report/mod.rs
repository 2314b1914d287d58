//! `cde report`: measures everything docs/results.md shows, in one run, into plain data
//! ([`measure`] → [`Report`]), then writes it as markdown with its plots and renders ([`write`]).
//! Every number comes from the run; figures of the paper shown beside them are labelled as the paper's.
//!
//! * [`compression`]: Table 1 (mesh characteristics) and compression against meshopt; format version 2
//!   against [`draco`].
//! * [`editing`]: Tables 2 and 3, Figures 5 and 6, add-face at scale.
//! * [`figure7`]: editors in capped processes on subdivided dragon_vrip.
//! * [`model`]: the cycle model on every configuration.
//! * [`markdown`], [`plots`]: the rendering. [`machine`]: CPU, memory, load.

pub mod compression;
pub mod draco;
pub mod editing;
pub mod figure7;
pub mod machine;
pub mod markdown;
pub mod model;
pub mod plots;

use anyhow::{anyhow, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

use sw::edit::{EditOptions, Locate};

use crate::files::{cannot, read_text, write_file};
use crate::input::MAX_CONFIG_BYTES;
use crate::progress::with_spinner;
use crate::render::{stream_png, Source};

/// The meshes of the paper's evaluation and the awkward one with the deepest frontier after dragon.
pub const EDIT_MESHES: [&str; 4] = ["paper/bun_zipper", "paper/horse", "paper/dragon_vrip", "awkward/turbineblade"];

/// What `cde report` measures and where it writes.
pub struct ReportOptions {
    /// The mesh set, as given (shown in the report) and canonical (read).
    pub meshes_shown: String,
    pub meshes: PathBuf,
    /// The markdown output; plots go to its directory's `img/`.
    pub out: PathBuf,
    /// Stride over faces, vertices and edges for Table 3 with jumps (1 = every one).
    pub stride: usize,
    /// Stride for the paper's method (slower per op).
    pub paper_stride: usize,
    /// Regions per batch size for Figure 6.
    pub regions: usize,
    /// Subdivision levels of dragon_vrip for Figure 7 (0 = skip).
    pub levels: u32,
    /// Memory cap per editor process in Figure 7, GiB.
    pub cap_gib: u64,
    /// The `cde` binary that Figure 7 runs in capped processes.
    pub cde: PathBuf,
}

impl ReportOptions {
    /// The directory of the markdown output.
    pub fn docs(&self) -> PathBuf {
        self.out.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."))
    }
    /// The hand-recorded results appended to the report (never written over).
    pub fn recorded(&self) -> PathBuf {
        self.docs().join("results-recorded.md")
    }
}

/// Where and when the report was measured.
pub struct Conditions {
    pub started_utc: String,
    pub cpu: String,
    pub cpus: usize,
    pub memory: String,
    pub load_start: String,
    pub load_end: String,
    pub seconds: f64,
}

/// The bun_zipper render pair: its plain stream, and the stream after the demo's edit script.
pub struct Renders {
    pub before: Vec<u8>,
    pub after: Vec<u8>,
    pub deleted_vertices: usize,
    pub added_faces: usize,
    pub moved_vertices: usize,
}

/// Everything one `cde report` run measured.
pub struct Report {
    pub conditions: Conditions,
    pub compressed: Vec<compression::Compressed>,
    /// The Draco tools measured beside format version 2, or None when they are not installed.
    pub draco: Option<String>,
    pub jumps: editing::Tables,
    pub addface: Option<editing::AddFaceScale>,
    pub paper: editing::Tables,
    /// Empty when `levels` is 0.
    pub figure7: Vec<figure7::Fig7>,
    pub model: model::ModelTable,
    pub renders: Option<Renders>,
    /// The recorded FPGA synthesis results (`docs/fpga/CONFIG.json`, written by `rtl_model/hdl/synth.sh
    /// CONFIG.ron --json`), by configuration name; shown beside the model's cycles.
    pub fpga: Vec<(String, serde_json::Value)>,
    /// docs/results-recorded.md, appended as it is.
    pub recorded: Option<String>,
}

/// Finds each of [`EDIT_MESHES`] under `dir` (with any mesh extension): (short name, path).
pub fn find_meshes(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let mut paths = Vec::new();
    for n in EDIT_MESHES {
        let found = ["", ".ply.gz", ".ply", ".obj.gz", ".obj", ".off.gz", ".off"]
            .iter()
            .map(|ext| dir.join(format!("{n}{ext}")))
            .find(|p| p.is_file());
        let p = found.ok_or_else(|| anyhow!("mesh {n} not found under {}", dir.display()))?;
        paths.push((n.rsplit('/').next().unwrap_or(n).to_string(), p));
    }
    Ok(paths)
}

/// Table 2, 3 and Figures 5, 6 with one locate method.
fn editing_tables(paths: &[(String, PathBuf)], stride: usize, regions: usize, locate: Locate) -> editing::Tables {
    let load_start = machine::uptime();
    let tag = if locate == Locate::Jump { "jumps" } else { "paper's method" };
    let rows = paths
        .iter()
        .map(|(name, p)| {
            with_spinner(format!("editing {name} ({tag})"), || editing::measure(name, p, stride, regions, locate))
        })
        .collect();
    editing::Tables { rows, stride, regions, locate, load_start, load_end: machine::uptime() }
}

/// The demo's edit script on bun_zipper, for the renders.
fn renders(compressed: &[compression::Compressed]) -> Result<Option<Renders>> {
    let Some(c) = compressed.iter().find(|c| c.name == "bun_zipper") else { return Ok(None) };
    let (name, mesh) = (&c.name, &c.decoded);
    let h = sw::Header::parse(&c.stream).map_err(|e| anyhow!("{name}: {e}"))?;
    let toward = crate::render::Camera::new(&crate::render::View::default(), &mesh.positions).toward;
    let plan = crate::demo::builtin_script(mesh, (h.bbox_min, h.bbox_max), Some(toward));
    let sb = sw::compress(mesh, &sw::EncodeOptions { status_bits: true, ..Default::default() })
        .map_err(|e| anyhow!("{e}"))?;
    let mut s = sw::edit::Session::open(&sb.bytes, EditOptions::default()).map_err(|e| anyhow!("{e}"))?;
    s.apply_script(&plan.ops).map_err(|e| anyhow!("{e}"))?;
    Ok(Some(Renders {
        before: c.stream.clone(),
        after: s.bytes().to_vec(),
        deleted_vertices: plan.deleted_vertices,
        added_faces: plan.added_faces,
        moved_vertices: plan.moved_vertices,
    }))
}

/// Measures everything the report shows.
pub fn measure(o: &ReportOptions) -> Result<Report> {
    let t_all = Instant::now();
    let started_utc = machine::now_utc();
    let load_start = machine::uptime();
    let paths = find_meshes(&o.meshes)?;
    let draco = draco::available();
    let tmp = std::env::temp_dir().join(format!("cde-report-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| cannot("create", &tmp, e))?;
    let mut compressed = Vec::new();
    for (name, p) in &paths {
        let mesh = crate::files::load_mesh(p, false)?.mesh;
        let mut c = compression::measure(name, &mesh)?;
        if draco.is_some() {
            let row = with_spinner(format!("Draco on {name}"), || draco::measure(name, &c.decoded, &tmp))?;
            c.row.draco = Some(row);
        }
        compressed.push(c);
    }
    let jumps = editing_tables(&paths, o.stride, o.regions, Locate::Jump);
    let addface = paths.iter().find(|p| p.0 == "dragon_vrip").map(|(name, p)| {
        with_spinner(format!("add-face at scale on {name}"), || editing::addface_scale(name, p, 100_000, 1_000, 9))
    });
    let paper = editing_tables(&paths, o.paper_stride, o.regions, Locate::Paper);
    let mut fig7 = Vec::new();
    if o.levels > 0 {
        let dragon = paths
            .iter()
            .find(|p| p.0 == "dragon_vrip")
            .map(|p| p.1.clone())
            .ok_or_else(|| anyhow!("dragon_vrip not found"))?;
        fig7 = figure7::measure(&o.cde, &dragon, o.levels, o.cap_gib, &tmp)?;
    }
    let cfg_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces/configs");
    let mut model = model::measure(compressed.iter().map(|c| (c.name.as_str(), c.stream.as_slice())), &cfg_dir)?;
    if let Some(c) = compressed.iter().find(|c| c.name == "dragon_vrip") {
        model.traced = Some(model::traced(&o.cde, &c.stream, &tmp)?);
    }
    let _ = std::fs::remove_dir_all(&tmp);
    let renders = renders(&compressed)?;
    let recorded = read_text(&o.recorded(), MAX_CONFIG_BYTES).ok();
    let fpga = model::fpga_records(&o.docs().join("fpga"));
    let conditions = Conditions {
        started_utc,
        cpu: machine::cpu_model(),
        cpus: machine::cpus(),
        memory: machine::mem_total(),
        load_start,
        load_end: machine::uptime(),
        seconds: t_all.elapsed().as_secs_f64(),
    };
    Ok(Report { conditions, compressed, draco, jumps, addface, paper, figure7: fig7, model, renders, fpga, recorded })
}

/// Writes the report's markdown to `o.out`, its plots and renders under `img/` beside it.
pub fn write(o: &ReportOptions, r: &Report) -> Result<()> {
    let img = o.docs().join("img");
    std::fs::create_dir_all(&img).map_err(|e| cannot("create", &img, e))?;
    use plots::{plot_lines, Plot};
    let fig5 = Plot {
        title: "Figure 5: CDE delete-vertex latency (jumps)",
        xlabel: "latency (µs, log)",
        ylabel: "ops within (%)",
        logx: true,
        logy: false,
    };
    plot_lines(&img.join("fig5_delete_vertex_cdf.svg"), &fig5, &plots::fig5_series(&r.jumps.rows))?;
    let fig6 = Plot {
        title: "Figure 6: delete-vertex in batches of k vertices of one region",
        xlabel: "batch size k (log)",
        ylabel: "µs per delete-vertex",
        logx: true,
        logy: false,
    };
    plot_lines(&img.join("fig6_batching.svg"), &fig6, &plots::fig6_series(&r.jumps.rows, &r.paper.rows))?;
    if !r.figure7.is_empty() {
        let title = format!("Figure 7: peak resident memory per editor process ({} GiB cap)", o.cap_gib);
        let fig7 = Plot {
            title: &title,
            xlabel: "triangles (log)",
            ylabel: "peak resident MiB (log)",
            logx: true,
            logy: true,
        };
        plot_lines(&img.join("fig7_memory.svg"), &fig7, &plots::fig7_series(&r.figure7))?;
    }
    if let Some(rd) = &r.renders {
        for (bytes, source, name) in
            [(&rd.before, Source::Golden, "bunny_before.png"), (&rd.after, Source::Model, "bunny_after_model.png")]
        {
            let p = img.join(name);
            write_file(
                &p,
                &stream_png(bytes, source, None).map_err(|e| anyhow!("cannot render {}: {e}", p.display()))?,
            )?;
        }
    }
    write_file(&o.out, markdown::report(o, r).as_bytes())
}
