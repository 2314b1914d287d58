//! `cde demo`: the product end to end on one mesh — compress and check the round trip, open the stream
//! for editing and apply the built-in script ([`script`]), then undo its last step; check the edit
//! against the plain indexed-mesh editor; run the cycle model on the edited stream under random
//! back-pressure against the golden decoder; and write the streams, a VCD (an FST with
//! [`DemoOptions::wave`]) with its GTKWave save file, renders before and after, and a summary to the
//! output directory.

pub mod script;

pub use script::{builtin_script, ScriptPlan};

use anyhow::{anyhow, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use sw::edit::generic::GenericEditor;
use sw::edit::{EditOptions, Session};
use sw::{EncodeOptions, Encoded, Header, Mesh};

use crate::files::{cannot, write_file};
use crate::golden::Golden;
use crate::progress::{bar, with_spinner};
use crate::render::{stream_png, Source};
use crate::scoreboard::verify;
use crate::stats::StreamReport;
use crate::stimulus::Stimulus;
use crate::vcd_out::WaveFormat;
use crate::wave::WaveFiles;

/// Seed of the demo's back-pressure (printed; the same seed replays the run with `cde verify`).
pub const DEMO_SEED: u64 = 2026;
/// Cycles of waveform the demo writes: from this many before the first deleted face.
const VCD_LEAD: u64 = 1000;
const VCD_CYCLES: u64 = 4000;

/// The files the demo writes into its directory (the GTKWave filters beside them too).
pub const OUTPUTS: [&str; 7] =
    ["plain.bft", "edited.bft", "edited.vcd", "edited.gtkw", "before.png", "after.png", "summary.txt"];

/// The built-in demo mesh: a genus-1 torus with square holes (boundary loops), about 245k triangles.
pub fn demo_mesh() -> (String, Mesh) {
    let (n, m, holes, size) = (384, 320, 48, 4);
    let name = format!("generated torus_with_holes({n}, {m}, {holes}, {size})");
    (name, sw::generate::torus_with_holes(n, m, holes, size))
}

/// Every path the demo writes under `out`.
pub fn output_paths(out: &Path) -> Vec<PathBuf> {
    output_paths_with(out, &DemoOptions::default())
}

/// How the demo writes its outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DemoOptions {
    /// The waveform's format: `edited.vcd` (default) or `edited.fst` (`cde demo --fst`).
    pub wave: WaveFormat,
}

/// Every path the demo writes under `out` with `opts` (with FST, `edited.fst` instead of `edited.vcd`).
pub fn output_paths_with(out: &Path, opts: &DemoOptions) -> Vec<PathBuf> {
    let wave = wave_name(opts.wave);
    OUTPUTS
        .iter()
        .map(|&n| if n == "edited.vcd" { wave.as_str() } else { n })
        .map(|n| out.join(n))
        .chain(crate::wave::filter_paths(&out.join("edited.gtkw")))
        .collect()
}

fn wave_name(f: WaveFormat) -> String {
    format!("edited.{}", f.extension())
}

/// How the demo went.
pub struct DemoOutcome {
    /// Every check passed.
    pub pass: bool,
    pub summary: PathBuf,
    pub gtkw: PathBuf,
}

/// The summary's lines: each is passed to `print` as it is made, and kept for summary.txt.
struct Notes<'a> {
    lines: Vec<String>,
    print: &'a mut dyn FnMut(&str),
}

impl Notes<'_> {
    fn note(&mut self, s: String) {
        (self.print)(&s);
        self.lines.push(s);
    }
}

fn canonical(t: [u32; 3]) -> [u32; 3] {
    let i = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
    [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
}

fn multiset(tris: impl IntoIterator<Item = [u32; 3]>) -> HashMap<[u32; 3], u32> {
    let mut m = HashMap::new();
    for t in tris {
        *m.entry(canonical(t)).or_insert(0) += 1;
    }
    m
}

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// Runs the demo on `mesh` (named `name` in the summary), writing into `out`; `print` gets each line of
/// the summary as it is made.
pub fn run(name: &str, mesh: &Mesh, out: &Path, print: &mut dyn FnMut(&str)) -> Result<DemoOutcome> {
    run_with(name, mesh, out, &DemoOptions::default(), print)
}

/// [`run`] with output options.
pub fn run_with(
    name: &str,
    mesh: &Mesh,
    out: &Path,
    opts: &DemoOptions,
    print: &mut dyn FnMut(&str),
) -> Result<DemoOutcome> {
    let total = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| cannot("create", out, e))?;
    let mut n = Notes { lines: Vec::new(), print };
    let (enc, dec, mut pass) = compress_step(name, mesh, &mut n)?;
    write_file(&out.join("plain.bft"), &enc.bytes)?;
    let (edited, edit_ok) = edit_step(name, &enc, &dec, &mut n)?;
    write_file(&out.join("edited.bft"), &edited)?;
    pass &= edit_ok;
    pass &= model_step(&edited, out, opts.wave, &mut n)?;
    let (before, after) = (out.join("before.png"), out.join("after.png"));
    with_spinner("6/6 rendering", || -> Result<()> {
        for (bytes, source, p) in [(&enc.bytes, Source::Golden, &before), (&edited, Source::Model, &after)] {
            write_file(
                p,
                &stream_png(bytes, source, None).map_err(|e| anyhow!("cannot render {}: {e}", p.display()))?,
            )?;
        }
        Ok(())
    })?;
    n.note(format!(
        "  renders        {} (golden decoder, before), {} (cycle model, after)",
        before.display(),
        after.display()
    ));
    n.note(format!("demo: {} in {:.1} s", if pass { "PASS" } else { "FAIL" }, total.elapsed().as_secs_f64()));
    let summary = out.join("summary.txt");
    write_file(&summary, (n.lines.join("\n") + "\n").as_bytes())?;
    Ok(DemoOutcome { pass, summary, gtkw: out.join("edited.gtkw") })
}

/// Step 1: compress, decode and check the round trip.
fn compress_step(name: &str, mesh: &Mesh, n: &mut Notes) -> Result<(Encoded, sw::Decoded, bool)> {
    let opts = EncodeOptions::default();
    let t = Instant::now();
    let enc: Encoded = with_spinner("1/6 compressing", || sw::compress(mesh, &opts))
        .map_err(|e| anyhow!("cannot compress {name}: {e}"))?;
    let encode_time = t.elapsed();
    let t = Instant::now();
    let dec = with_spinner("1/6 decoding", || sw::decode_all(&enc.bytes))
        .map_err(|e| anyhow!("cannot decode the stream of {name}: {e}"))?;
    let decode_time = t.elapsed();
    let round_trip =
        with_spinner("1/6 checking the round trip", || sw::verify::check_round_trip(mesh, &enc, &dec, opts.quant_bits));
    let header = Header::parse(&enc.bytes).map_err(|e| anyhow!("cannot read the stream of {name}: {e}"))?;
    let r = StreamReport::new(enc.bytes.len() as u64, &header, &dec.stats);
    let s = &enc.stats;
    let raw = 12 * s.vertices as u64 + 12 * s.triangles as u64;
    let mtri = |d: Duration| s.triangles as f64 / d.as_secs_f64().max(1e-9) / 1e6;
    n.note(format!("demo: {name}"));
    n.note(format!("  input          {} vertices, {} triangles", s.input_vertices, s.input_triangles));
    n.note(format!(
        "  dropped        {} degenerate faces, {} unreferenced vertices",
        s.degenerate_dropped, s.unreferenced_dropped
    ));
    n.note(format!("  stream         {} vertices, {} triangles, {} components", r.vertices, r.triangles, r.components));
    n.note(format!(
        "  size           {} bytes (vertex array {}, commands {}); raw indexed mesh {} bytes ({:.1}x)",
        r.bytes,
        r.vertex_array_bytes,
        r.command_bytes,
        raw,
        raw as f64 / r.bytes.max(1) as f64
    ));
    n.note(format!(
        "  connectivity   {} bits = {:.3} bits/triangle; max frontier {}",
        r.connectivity_bits, r.bits_per_triangle, r.max_frontier
    ));
    n.note(format!(
        "  encode / decode {:.1} ms ({:.1} Mtri/s) / {:.1} ms ({:.1} Mtri/s)",
        encode_time.as_secs_f64() * 1e3,
        mtri(encode_time),
        decode_time.as_secs_f64() * 1e3,
        mtri(decode_time)
    ));
    let pass = match &round_trip {
        Ok(()) => {
            n.note("  round trip: PASS".into());
            true
        }
        Err(why) => {
            n.note(format!("  round trip: FAIL: {}", why.replace(['\n', '\r'], " ")));
            false
        }
    };
    Ok((enc, dec, pass))
}

/// Steps 2 and 3: the built-in script in the compressed domain, then undo of its last step; the same
/// on the plain indexed-mesh editor, compared. Returns the edited stream and whether they agree.
fn edit_step(name: &str, enc: &Encoded, dec: &sw::Decoded, n: &mut Notes) -> Result<(Vec<u8>, bool)> {
    let header = Header::parse(&enc.bytes).map_err(|e| anyhow!("cannot read the stream of {name}: {e}"))?;
    let bounds = (header.bbox_min, header.bbox_max);
    let toward = crate::render::Camera::new(&crate::render::View::default(), &dec.mesh.positions).toward;
    let plan = with_spinner("2/6 planning the edit", || builtin_script(&dec.mesh, bounds, Some(toward)));
    let mut session = Session::open(&enc.bytes, EditOptions::default())
        .map_err(|e| anyhow!("cannot open the stream of {name} for editing: {e}"))?;
    let mut lat: Vec<f64> = Vec::with_capacity(plan.ops.len());
    let pb = bar(plan.ops.len() as u64, "2/6 editing");
    for (i, op) in plan.ops.iter().enumerate() {
        let t = Instant::now();
        session.apply(op).map_err(|e| anyhow!("demo edit op {i} ({op:?}) failed: {e}"))?;
        lat.push(us(t.elapsed()));
        pb.inc(1);
    }
    pb.finish_and_clear();
    let t = Instant::now();
    let undone = session.undo().map_err(|e| anyhow!("demo undo failed: {e}"))?;
    let undo_us = us(t.elapsed());
    let edited = session.bytes().to_vec();
    lat.sort_by(f64::total_cmp);
    let mean = lat.iter().sum::<f64>() / lat.len().max(1) as f64;
    n.note(format!(
        "  edit           {} ops: {} vertices deleted, {} faces added, {} vertices moved, then undo of the last ({})",
        plan.ops.len(),
        plan.deleted_vertices,
        plan.added_faces,
        plan.moved_vertices,
        if undone { "done" } else { "nothing to undo" }
    ));
    n.note(format!(
        "  edit latency   mean {:.1} us, max {:.1} us per op; undo {:.1} us; stream {} -> {} bytes",
        mean,
        lat.last().copied().unwrap_or(0.0),
        undo_us,
        enc.bytes.len(),
        edited.len()
    ));
    let check = with_spinner("3/6 checking the edit against the indexed-mesh editor", || -> Result<bool> {
        let mut g = GenericEditor::new(&dec.mesh, bounds);
        for op in &plan.ops {
            g.apply(op).map_err(|e| anyhow!("the indexed-mesh editor rejects {op:?}: {e}"))?;
        }
        g.undo();
        let got = sw::decode_all(&edited).map_err(|e| anyhow!("the edited stream does not decode: {e}"))?;
        Ok(multiset(got.mesh.triangles.iter().copied()) == multiset(g.live_triangles()))
    })?;
    n.note(format!(
        "  editor check   {}",
        if check { "PASS (same triangles as the indexed-mesh editor)" } else { "FAIL" }
    ));
    Ok((edited, check))
}

/// Steps 4 and 5: the cycle model under random back-pressure against the golden decoder, and the
/// waveform around the first deleted face. Returns whether the scoreboard passed.
fn model_step(edited: &[u8], out: &Path, format: WaveFormat, n: &mut Notes) -> Result<bool> {
    let cfg = rtl_model::Config::default();
    let stim = Stimulus::random(DEMO_SEED);
    let golden = Golden::decode(edited);
    let v = with_spinner("4/6 running the cycle model against the golden decoder", || {
        verify(&cfg, edited, &golden, &stim, false)
    })
    .map_err(|e| anyhow!("hardware config: {e}"))?;
    n.note(format!(
        "  cycle model    {} cycles, {:.3} commands/cycle, {} triangles, {} suppressed, back-pressure seed {}: {}",
        v.perf.cycles,
        v.perf.commands_per_cycle(),
        v.triangles,
        v.perf.suppressed,
        stim.seed,
        match &v.mismatch {
            None => "PASS".to_string(),
            Some(m) => format!("FAIL: {m}"),
        }
    ));
    let first_cut = golden.suppressed.first().map(|t| t.command).unwrap_or(0);
    let (wave, gtkw) = (out.join(wave_name(format)), out.join("edited.gtkw"));
    let from = first_cut.saturating_sub(VCD_LEAD);
    let window = Some((from, from + VCD_CYCLES));
    let files = match format {
        WaveFormat::Vcd => WaveFiles { vcd: Some(&wave), fst: None, gtkw: Some(&gtkw) },
        WaveFormat::Fst => WaveFiles { vcd: None, fst: Some(&wave), gtkw: Some(&gtkw) },
    };
    with_spinner("5/6 writing the waveform", || {
        crate::wave::write_wave_files(&cfg, edited, &stim, window, None, &files)
    })?;
    n.note(format!(
        "  waveform       {} (cycles {}..{}), save file {}",
        wave.display(),
        from,
        from + VCD_CYCLES,
        gtkw.display()
    ));
    Ok(v.passed())
}
