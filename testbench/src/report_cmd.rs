//! `cde report`: measures everything docs/results.md shows, in one run, and writes it with its plots.
//! Every number comes from this run; figures of the paper shown beside them are labelled as the paper's.

use anyhow::{anyhow, Result};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

use sw::edit::{EditOptions, Locate};
use testbench::measure;

use crate::output::write_bytes_atomic;
use crate::progress::with_spinner;
use crate::{cannot, say};

/// The meshes of the paper's evaluation and the awkward one with the deepest frontier after dragon.
const EDIT_MESHES: [&str; 4] = ["paper/bun_zipper", "paper/horse", "paper/dragon_vrip", "awkward/turbineblade"];
const CONFIGS: [&str; 4] = ["default", "small_frontier", "slow_memory", "narrow_bus"];

pub struct ReportArgs {
    pub meshes: Option<PathBuf>,
    pub out: PathBuf,
    /// Stride over faces, vertices and edges for Table 3 with jumps (1 = every one).
    pub stride: usize,
    /// Stride for the paper's method (slower per op).
    pub paper_stride: usize,
    pub regions: usize,
    /// Subdivision levels of dragon_vrip for Figure 7 (0 = skip).
    pub levels: u32,
    /// Memory cap per editor process in Figure 7, GiB.
    pub cap_gib: u64,
}

fn best_of<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..n {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    (best, last.expect("n >= 1"))
}

fn mem_total() -> String {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("MemTotal:")).map(|l| l.split_whitespace().nth(1).unwrap_or("0").to_string()))
        .and_then(|k| k.parse::<u64>().ok())
        .map(|k| format!("{:.1} GiB", k as f64 / 1048576.0))
        .unwrap_or_else(|| "unknown".into())
}

fn now_utc() -> String {
    Command::new("date").args(["-u", "+%Y-%m-%d %H:%M UTC"]).output().ok().map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string()).unwrap_or_default()
}

/// Union-find for Table 1's components and boundary loops.
struct Dsu(Vec<u32>);
impl Dsu {
    fn new(n: usize) -> Dsu {
        Dsu((0..n as u32).collect())
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            self.0[x as usize] = self.0[self.0[x as usize] as usize];
            x = self.0[x as usize];
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a as usize] = b;
        }
    }
}

/// Table 1: (vertices used, triangles, edges, components, boundary loops) of a decoded mesh.
fn characteristics(m: &sw::Mesh) -> (usize, usize, usize, usize, usize) {
    let n = m.positions.len();
    let mut edges: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::new();
    let mut dsu = Dsu::new(n);
    let mut used = vec![false; n];
    for t in &m.triangles {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            dsu.union(a, b);
            used[a as usize] = true;
        }
    }
    let comps = (0..n as u32).filter(|&v| used[v as usize] && dsu.find(v) == v).count();
    // Boundary loops: components of the graph of edges used by one face.
    let mut bd = Dsu::new(n);
    let mut on = vec![false; n];
    for (&(a, b), &c) in &edges {
        if c == 1 {
            bd.union(a, b);
            on[a as usize] = true;
            on[b as usize] = true;
        }
    }
    let loops = (0..n as u32).filter(|&v| on[v as usize] && bd.find(v) == v).count();
    (used.iter().filter(|&&u| u).count(), m.triangles.len(), edges.len(), comps, loops)
}

fn svg_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}

/// An axis label: 1.5M, 20k, 250, 2.5.
fn human(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 {
        format!("{:.1}M", v / 1e6)
    } else if a >= 1e4 {
        format!("{:.0}k", v / 1e3)
    } else if a >= 10.0 || a == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

/// A line plot (log-log or lin) written as SVG.
#[allow(clippy::too_many_arguments)]
fn plot_lines(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
    logx: bool,
    logy: bool,
) -> Result<()> {
    use plotters::prelude::*;
    let pts: Vec<(f64, f64)> = series.iter().flat_map(|s| s.1.iter().copied()).filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    if pts.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.0), a.1.max(p.0)));
    let (mut y0, mut y1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.1), a.1.max(p.1)));
    if logx {
        x0 = x0.max(1e-9) / 1.5;
        x1 *= 1.5;
    } else {
        x1 += (x1 - x0).max(1e-9) * 0.05;
    }
    if logy {
        y0 = y0.max(1e-9) / 1.5;
        y1 *= 1.5;
    } else {
        y0 = y0.min(0.0);
        y1 += (y1 - y0).max(1e-9) * 0.08;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let mut b = ChartBuilder::on(&root);
        b.caption(title, ("sans-serif", 18)).margin(12).x_label_area_size(42).y_label_area_size(64);
        let colours = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14), RGBColor(140, 86, 75)];
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .max_light_lines(1)
                    .x_desc(xlabel)
                    .y_desc(ylabel)
                    .x_label_formatter(&|v| human(*v))
                    .y_label_formatter(&|v| human(*v))
                    .draw()
                    .map_err(|e| anyhow!("plot: {e}"))?;
                for (i, (name, s)) in series.iter().enumerate() {
                    let c = colours[i % colours.len()];
                    chart
                        .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))
                        .map_err(|e| anyhow!("plot: {e}"))?
                        .label(name.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
                    chart.draw_series(s.iter().map(|&p| Circle::new(p, 3, c.filled()))).map_err(|e| anyhow!("plot: {e}"))?;
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(|e| anyhow!("plot: {e}"))?;
            }};
        }
        match (logx, logy) {
            (true, true) => draw!(b.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()).map_err(|e| anyhow!("plot: {e}"))?),
            (true, false) => draw!(b.build_cartesian_2d((x0..x1).log_scale(), y0..y1).map_err(|e| anyhow!("plot: {e}"))?),
            (false, true) => draw!(b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(|e| anyhow!("plot: {e}"))?),
            (false, false) => draw!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| anyhow!("plot: {e}"))?),
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    write_bytes_atomic(path, svg.as_bytes()).map_err(|e| cannot("write", path, e))
}

/// One editor process of Figure 7, under a memory cap.
struct Fig7 {
    level: u32,
    editor: &'static str,
    triangles: Option<u64>,
    peak: Option<u64>,
    data: Option<u64>,
    mean_us: Option<f64>,
    p99_us: Option<f64>,
    open_s: Option<f64>,
    failure: Option<String>,
}

fn run_capped(args: &[String], cap_gib: u64) -> (Option<serde_json::Value>, String) {
    let exe = std::env::current_exe().map(|p| p.display().to_string()).unwrap_or_else(|_| "cde".into());
    let quoted: Vec<String> = args.iter().map(|a| format!("'{}'", a.replace('\'', "'\\''"))).collect();
    let script = format!("ulimit -v {}; exec '{}' {}", cap_gib * 1024 * 1024, exe, quoted.join(" "));
    match Command::new("bash").arg("-c").arg(&script).output() {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout);
            match text.lines().rev().find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok()) {
                Some(v) => (Some(v), String::new()),
                None => (None, format!("no result ({})", text.trim())),
            }
        }
        Ok(o) => {
            let err = String::from_utf8_lossy(&o.stderr);
            let why = if err.contains("memory allocation") || err.contains("allocation failed") || err.contains("Cannot allocate") {
                format!("out of memory under the {cap_gib} GiB cap")
            } else {
                format!("{} ({})", o.status, err.lines().last().unwrap_or("").trim())
            };
            (None, why)
        }
        Err(e) => (None, format!("cannot run bash: {e}")),
    }
}

fn figure7(dragon: &Path, levels: u32, cap_gib: u64, tmp: &Path) -> Result<Vec<Fig7>> {
    let mut rows = Vec::new();
    for level in 0..=levels {
        let bft = tmp.join(format!("dragon_x{}.bft", 1u64 << (2 * level)));
        let prep = with_spinner(format!("figure 7: compressing dragon_vrip x{}", 1u64 << (2 * level)), || {
            Command::new(std::env::current_exe()?)
                .args(["bench-editor", "--prepare"])
                .arg(&bft)
                .arg("--input")
                .arg(dragon)
                .args(["--subdivide", &level.to_string()])
                .output()
        })?;
        if !prep.status.success() {
            anyhow::bail!("preparing the subdivided dragon failed: {}", String::from_utf8_lossy(&prep.stderr));
        }
        for editor in ["cde", "adjacency", "halfedge"] {
            let input = if editor == "cde" { bft.display().to_string() } else { dragon.display().to_string() };
            let args: Vec<String> = ["bench-editor", "--editor", editor, "--input", &input, "--subdivide", &level.to_string(), "--ops", "2000"]
                .iter()
                .map(|s| s.to_string())
                .collect();
            let (v, why) = with_spinner(format!("figure 7: {editor} on dragon_vrip x{} under {cap_gib} GiB", 1u64 << (2 * level)), || run_capped(&args, cap_gib));
            let g = |k: &str| v.as_ref().and_then(|v| v[k].as_f64());
            rows.push(Fig7 {
                level,
                editor,
                triangles: v.as_ref().and_then(|v| v["triangles"].as_u64()),
                peak: v.as_ref().and_then(|v| v["peak_rss_bytes"].as_u64()),
                data: v.as_ref().and_then(|v| v["data_bytes"].as_u64()),
                mean_us: g("mean_us"),
                p99_us: g("p99_us"),
                open_s: g("open_seconds"),
                failure: v.is_none().then_some(why),
            });
        }
        let _ = std::fs::remove_file(&bft);
    }
    Ok(rows)
}

pub fn cmd_report(a: &ReportArgs) -> Result<ExitCode> {
    let t_all = Instant::now();
    let meshes = match &a.meshes {
        Some(d) => d.clone(),
        None => sw::corpus::meshes_dir().map_err(|e| anyhow!("no mesh directory ({e}): pass --meshes DIR or set CDE_MESHES"))?,
    };
    let meshes = meshes.canonicalize().map_err(|e| cannot("read", &meshes, e))?;
    let docs = a.out.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    let img = docs.join("img");
    // The report appends the hand-recorded results beside it: never write over them.
    let manual = docs.join("results-recorded.md");
    crate::check_paths(&[(Some(&manual), "the hand-recorded results")], &[(Some(&a.out), "the output")], &[])?;
    std::fs::create_dir_all(&img).map_err(|e| cannot("create", &img, e))?;
    let mut md = String::new();
    let load0 = measure::uptime();
    let _ = writeln!(md, "# Measured results\n");
    let _ = writeln!(
        md,
        "Generated by `cde report --meshes {} -o {}` (stride {}, paper's method stride {}, {} regions, Figure 7 up to {} subdivision levels under a {} GiB cap per editor), {}. **Every number here comes from that run**; figures of the paper shown beside them are labelled as the paper's (Pentium II 300 MHz).\n",
        meshes.display(),
        a.out.display(),
        a.stride,
        a.paper_stride,
        a.regions,
        a.levels,
        a.cap_gib,
        now_utc()
    );
    let _ = writeln!(md, "- machine: {}, {} logical CPUs, {} RAM", measure::cpu_model(), std::thread::available_parallelism().map_or(0, |n| n.get()), mem_total());
    let _ = writeln!(md, "- load at start: `{load0}` (a shared machine: other jobs' time slices show in the latency tails)\n");

    // ---- Table 1 and compression -------------------------------------------------------------
    let mut paths = Vec::new();
    for n in EDIT_MESHES {
        let found = ["", ".ply.gz", ".ply", ".obj.gz", ".obj", ".off.gz", ".off"].iter().map(|ext| meshes.join(format!("{n}{ext}"))).find(|p| p.is_file());
        let p = found.ok_or_else(|| anyhow!("mesh {n} not found under {}", meshes.display()))?;
        paths.push((n.rsplit('/').next().unwrap_or(n).to_string(), p));
    }
    let _ = writeln!(md, "## 1. The meshes (the paper's Table 1)\n");
    let _ = writeln!(md, "Counted on the stream's mesh (degenerate faces and unreferenced vertices dropped, as the compressor does).\n");
    let _ = writeln!(md, "| mesh | vertices | triangles | edges | components | boundary loops |\n|---|---:|---:|---:|---:|---:|");
    let mut comp = String::new();
    let _ = writeln!(comp, "| mesh | connectivity bits/triangle | stream bytes | encode M tri/s | decode M tri/s | max frontier | meshopt bits/triangle | meshopt decode M tri/s |\n|---|---:|---:|---:|---:|---:|---:|---:|");
    let mut streams = Vec::new();
    for (name, p) in &paths {
        let mesh = crate::load_mesh(p, false)?.mesh;
        let (te, enc) = with_spinner(format!("compressing {name}"), || best_of(3, || sw::compress(&mesh, &Default::default())));
        let enc = enc.map_err(|e| anyhow!("cannot compress {name}: {e}"))?;
        let (td, dec) = with_spinner(format!("decoding {name}"), || best_of(3, || sw::decode_all(&enc.bytes)));
        let dec = dec.map_err(|e| anyhow!("cannot decode {name}: {e}"))?;
        let (v, t, e, c, l) = characteristics(&dec.mesh);
        let _ = writeln!(md, "| {name} | {v} | {t} | {e} | {c} | {l} |");
        // meshopt on the same triangles, optimised as its authors recommend.
        let flat: Vec<u32> = dec.mesh.triangles.iter().flatten().copied().collect();
        let mut idx = meshopt::optimize_vertex_cache(&flat, dec.mesh.positions.len());
        let mut pos: Vec<[f32; 3]> = dec.mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
        let used = meshopt::optimize_vertex_fetch_in_place(&mut idx, &mut pos);
        let mo = meshopt::encode_index_buffer(&idx, used).map_err(|e| anyhow!("meshopt: {e:?}"))?;
        let (tm, back) = best_of(5, || meshopt::decode_index_buffer::<u32>(&mo, idx.len()));
        let back = back.map_err(|e| anyhow!("meshopt: {e:?}"))?;
        // The codec may rotate a triangle's corners (orientation is kept).
        let rot = |t: &[u32]| {
            let i = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
            [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
        };
        if back.len() != idx.len() || back.chunks(3).zip(idx.chunks(3)).any(|(a, b)| rot(a) != rot(b)) {
            anyhow::bail!("meshopt round trip differs on {name}");
        }
        let tris = enc.stats.triangles as f64;
        let _ = writeln!(
            comp,
            "| {name} | {:.3} | {} | {:.2} | {:.1} | {} | {:.2} | {:.0} |",
            enc.stats.connectivity_bits as f64 / tris,
            enc.bytes.len(),
            tris / te / 1e6,
            tris / td / 1e6,
            enc.stats.max_frontier,
            mo.len() as f64 * 8.0 / tris,
            tris / tm / 1e6
        );
        streams.push((name.clone(), enc.bytes, dec.mesh));
    }
    let _ = writeln!(md, "\n## 2. Compression\n");
    let _ = writeln!(md, "Default settings (16-bit coordinates, no status bits). Encode: `sw::compress`; decode: `sw::decode_all` (connectivity and positions); best of 3 in one process. Peer: the `meshopt` crate's index codec (meshoptimizer) on the same triangles after `optimize_vertex_cache` and `optimize_vertex_fetch`, best of 5. The criterion benches (`cargo bench -p cde-sw --bench codec`) measure the same with statistics.\n");
    md.push_str(&comp);

    // ---- editing -------------------------------------------------------------------------------
    let _ = writeln!(md, "\n## 3. Compression-domain editing: the paper's Tables 2 and 3, Figures 5 and 6\n");
    let mut jump_rows = Vec::new();
    for (name, p) in &paths {
        let r = with_spinner(format!("editing {name} (jumps)"), || measure::measure(name, p, a.stride, a.regions, Locate::Jump));
        jump_rows.push(r);
    }
    let _ = writeln!(md, "### With jumps by frontier position (the default)\n");
    md.push_str(&measure::markdown(&jump_rows, a.stride, a.regions, Locate::Jump).replacen("## Compression-domain editing: Tables 2 and 3, Figures 5 and 6\n", "", 1).replace("\n### ", "\n#### "));
    // Targets of issue 3.
    let dv: Vec<(String, f64, f64)> = jump_rows.iter().map(|r| (r.name.clone(), r.cde[1].avg(), r.cde[1].q(0.999))).collect();
    let small = dv.first().map_or(1.0, |x| x.1);
    let large = dv.iter().find(|x| x.0 == "dragon_vrip").map_or(1.0, |x| x.1);
    let _ = writeln!(md, "\n#### Delete-vertex targets (with jumps)\n");
    let _ = writeln!(md, "| mesh | mean µs (target <= 5) | p99.9 µs (target <= 50) |\n|---|---:|---:|");
    for (n, m, p) in &dv {
        let _ = writeln!(md, "| {n} | {m:.2} {} | {p:.1} {} |", if *m <= 5.0 { "(met)" } else { "(NOT met)" }, if *p <= 50.0 { "(met)" } else { "(NOT met)" });
    }
    let _ = writeln!(md, "\nThe largest mesh's mean is {:.2}x the smallest's (target <= 2x; the paper's grew 8x, from 105 µs on Bunny to 453 µs on Dragon).", large / small);
    if let Some(d) = jump_rows.iter().find(|r| r.name == "dragon_vrip") {
        let pct = 100.0 * d.mem.cde_peak as f64 / d.mem.adj_peak as f64;
        let _ = writeln!(md, "CDE peak data on dragon_vrip: {pct:.1}% of the adjacency editor's (target <= 15%; the paper's 14.6%).");
    }
    // Target of issue 11 item 7.
    if let Some((name, p)) = paths.iter().find(|p| p.0 == "dragon_vrip") {
        let r = with_spinner(format!("add-face at scale on {name}"), || measure::addface_scale(name, p, 100_000, 1_000, 9));
        let _ = writeln!(md, "\n#### Add-face at scale (with jumps)\n");
        md.push_str(&measure::addface_markdown(&[r]));
    }
    // Figure 5 plot: CDF of delete-vertex latency.
    let series: Vec<(String, Vec<(f64, f64)>)> = jump_rows
        .iter()
        .map(|r| {
            let mut l = r.cde[1].lat.clone();
            l.sort_by(f64::total_cmp);
            let n = l.len().max(1);
            let pts = (0..=200).map(|i| {
                let k = ((n - 1) * i / 200).min(n - 1);
                (l.get(k).copied().unwrap_or(0.0).max(0.05), 100.0 * (k + 1) as f64 / n as f64)
            });
            (r.name.clone(), pts.collect())
        })
        .collect();
    plot_lines(&svg_path(&img, "fig5_delete_vertex_cdf.svg"), "Figure 5: CDE delete-vertex latency (jumps)", "latency (µs, log)", "ops within (%)", &series, true, false)?;
    let _ = writeln!(md, "\n![Figure 5](img/fig5_delete_vertex_cdf.svg)\n");

    let _ = writeln!(md, "### The paper's method (decode from the vertex's first appearance until it leaves the frontier)\n");
    let mut paper_rows = Vec::new();
    for (name, p) in &paths {
        let r = with_spinner(format!("editing {name} (paper's method)"), || measure::measure(name, p, a.paper_stride, a.regions, Locate::Paper));
        paper_rows.push(r);
    }
    md.push_str(&measure::markdown(&paper_rows, a.paper_stride, a.regions, Locate::Paper).replacen("## Compression-domain editing: Tables 2 and 3, Figures 5 and 6\n", "", 1).replace("\n### ", "\n#### "));
    let ks: Vec<f64> = measure::BATCHES.iter().map(|&k| k as f64).collect();
    let mut series = Vec::new();
    for (rows, tag) in [(&jump_rows, "jumps"), (&paper_rows, "paper's method")] {
        for r in rows.iter().filter(|r| r.name == "bun_zipper" || r.name == "dragon_vrip") {
            series.push((format!("{} ({tag})", r.name), ks.iter().zip(&r.batch).map(|(&k, b)| (k, b.0)).collect()));
        }
    }
    plot_lines(&svg_path(&img, "fig6_batching.svg"), "Figure 6: delete-vertex in batches of k vertices of one region", "batch size k (log)", "µs per delete-vertex", &series, true, false)?;
    let _ = writeln!(md, "\n![Figure 6](img/fig6_batching.svg)\n");
    let _ = writeln!(md, "The paper's Table 3 (Pentium II 300 MHz): CDE delete-vertex 105 µs (Bunny) to 453 µs (Dragon); its Table 2: CDE peak 14.6-14.7% of adjacency.\n");

    // ---- Figure 7 ------------------------------------------------------------------------------
    if a.levels > 0 {
        let _ = writeln!(md, "## 4. Figure 7 at today's scale: dragon_vrip grown by midpoint subdivision\n");
        let dragon = paths.iter().find(|p| p.0 == "dragon_vrip").map(|p| p.1.clone()).ok_or_else(|| anyhow!("dragon_vrip not found"))?;
        let tmp = std::env::temp_dir().join(format!("cde-report-{}", std::process::id()));
        std::fs::create_dir_all(&tmp).map_err(|e| cannot("create", &tmp, e))?;
        let rows = figure7(&dragon, a.levels, a.cap_gib, &tmp)?;
        let _ = std::fs::remove_dir_all(&tmp);
        let _ = writeln!(md, "Each editor runs in its own process (`cde bench-editor`) under `ulimit -v` of {} GiB: the adjacency and half-edge editors load the mesh and subdivide it themselves (an uncompressed editor holds the mesh anyway); the CDE editor reads the stream, compressed beforehand by another process. Peak resident memory is the process's VmHWM; data is the editor's counted structures; latency is delete-vertex on 2,000 random vertices, each undone.\n", a.cap_gib);
        let _ = writeln!(md, "| subdivision | triangles | editor | peak resident MiB | editor data MiB | open s | delete-vertex mean µs | p99 µs |\n|---|---:|---|---:|---:|---:|---:|---:|");
        let mib = |b: Option<u64>| b.map_or("-".to_string(), |b| format!("{:.0}", b as f64 / 1048576.0));
        let tri_of = |level: u32| rows.iter().filter(|r| r.level == level).find_map(|r| r.triangles);
        for r in &rows {
            let tris = r.triangles.or(tri_of(r.level)).map_or("-".into(), |t| t.to_string());
            match &r.failure {
                None => {
                    let _ = writeln!(
                        md,
                        "| x{} | {tris} | {} | {} | {} | {:.2} | {:.2} | {:.1} |",
                        1u64 << (2 * r.level),
                        r.editor,
                        mib(r.peak),
                        mib(r.data),
                        r.open_s.unwrap_or(0.0),
                        r.mean_us.unwrap_or(0.0),
                        r.p99_us.unwrap_or(0.0)
                    );
                }
                Some(why) => {
                    let _ = writeln!(md, "| x{} | {tris} | {} | **did not fit**: {why} | - | - | - | - |", 1u64 << (2 * r.level), r.editor);
                }
            }
        }
        let series: Vec<(String, Vec<(f64, f64)>)> = ["cde", "adjacency", "halfedge"]
            .iter()
            .map(|e| {
                let pts = rows.iter().filter(|r| r.editor == *e && r.failure.is_none()).filter_map(|r| Some((r.triangles? as f64, r.peak? as f64 / 1048576.0))).collect();
                (e.to_string(), pts)
            })
            .collect();
        plot_lines(&svg_path(&img, "fig7_memory.svg"), &format!("Figure 7: peak resident memory per editor process ({} GiB cap)", a.cap_gib), "triangles (log)", "peak resident MiB (log)", &series, true, true)?;
        let _ = writeln!(md, "\n![Figure 7](img/fig7_memory.svg)\n");
    }

    // ---- cycle model -----------------------------------------------------------------------------
    let _ = writeln!(md, "## 5. The cycle model\n");
    let _ = writeln!(md, "Plain streams, downstream always ready, untraced; stall cycles by cause (docs/rtl.md section 6).\n");
    let _ = writeln!(md, "| mesh | config | cycles | commands/cycle | input starvation | output back-pressure | frontier hazard | implicit step | vertex wait | other | outcome |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    let cfg_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces/configs");
    let mut speed = None;
    for (name, bytes, _) in &streams {
        for c in CONFIGS {
            let p = cfg_dir.join(format!("{c}.ron"));
            let text = std::fs::read_to_string(&p).map_err(|e| cannot("read", &p, e))?;
            let cfg = rtl_model::Config::from_ron(&text).map_err(|e| cannot("read", &p, e))?;
            let (t, r) = with_spinner(format!("simulating {name} on {c}"), || best_of(if c == "default" { 5 } else { 1 }, || rtl_model::simulate(&cfg, bytes, false)));
            let r = r.map_err(|e| anyhow!("{c}: {e}"))?;
            let pf = &r.perf;
            if c == "default" && name == "dragon_vrip" {
                speed = Some((pf.cycles, t));
            }
            let outcome = match r.error {
                None => "done".to_string(),
                Some(e) => format!("{} ({})", e.code.name(), if e.code == rtl_model::ErrorCode::FrontierOverflow { "frontier deeper than the RAM" } else { "error" }),
            };
            let _ = writeln!(
                md,
                "| {name} | {c} | {} | {:.3} | {} | {} | {} | {} | {} | {} | {outcome} |",
                pf.cycles,
                pf.commands_per_cycle(),
                pf.stall_input_starvation,
                pf.stall_output_backpressure,
                pf.stall_frontier_hazard,
                pf.stall_implicit_step,
                pf.stall_vertex_wait,
                pf.stall_other
            );
        }
    }
    if let Some((cycles, t)) = speed {
        let _ = writeln!(md, "\nSimulation speed (untraced, dragon_vrip, default.ron, best of 5 in this run): {:.2} M cycles/s. The criterion bench `CDE_BENCH_STREAM=dragon_vrip.bft cargo bench -p rtl_model --bench sim` measures the same with statistics.", cycles as f64 / t / 1e6);
    }

    // ---- renders -----------------------------------------------------------------------------------
    if let Some((name, bytes, mesh)) = streams.iter().find(|s| s.0 == "bun_zipper") {
        let h = sw::Header::parse(bytes).map_err(|e| anyhow!("{name}: {e}"))?;
        let plan = testbench::demo::builtin_script(mesh, (h.bbox_min, h.bbox_max), Some(testbench::render::Camera::new(&testbench::render::View::default(), &mesh.positions).toward));
        let sb = sw::compress(mesh, &sw::EncodeOptions { status_bits: true, ..Default::default() }).map_err(|e| anyhow!("{e}"))?;
        let mut s = sw::edit::Session::open(&sb.bytes, EditOptions::default()).map_err(|e| anyhow!("{e}"))?;
        s.apply_script(&plan.ops).map_err(|e| anyhow!("{e}"))?;
        let before = img.join("bunny_before.png");
        let after = img.join("bunny_after_model.png");
        crate::demo_cmd::render_stream_png(bytes, crate::render_cmd::From::Golden, None, &before)?;
        crate::demo_cmd::render_stream_png(s.bytes(), crate::render_cmd::From::Model, None, &after)?;
        let _ = writeln!(md, "\n## 6. Renders\n");
        let _ = writeln!(
            md,
            "bun_zipper before the demo's edit script (golden decoder) and after it ({} vertices cut out, {} faces appended, {} vertices moved; drawn from the triangles the cycle model emitted):\n",
            plan.deleted_vertices, plan.added_faces, plan.moved_vertices
        );
        let _ = writeln!(md, "![before](img/bunny_before.png) ![after](img/bunny_after_model.png)\n");
    }

    // ---- recorded by hand ----------------------------------------------------------------------
    if let Ok(text) = crate::input::read_text(&manual, crate::input::MAX_CONFIG_BYTES) {
        let _ = writeln!(md, "\n---\n");
        md.push_str(&text);
    }
    let _ = writeln!(md, "\n---\n\nLoad at end: `{}`; the report took {:.0} s.", measure::uptime(), t_all.elapsed().as_secs_f64());
    write_bytes_atomic(&a.out, md.as_bytes()).map_err(|e| cannot("write", &a.out, e))?;
    say!("wrote {} and its plots under {}", a.out.display(), img.display());
    Ok(ExitCode::SUCCESS)
}
