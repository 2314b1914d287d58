//! `cde demo`: the product end to end on one mesh — compress, check the round trip, open the stream
//! for editing and apply the built-in script (then undo its last step), check the edit against the
//! plain indexed-mesh editor, run the cycle model on the edited stream under random back-pressure
//! against the golden decoder, and write the streams, a VCD with its GTKWave save file, renders before
//! and after, and a summary to DIR.

use anyhow::{anyhow, Result};
use std::collections::HashMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use sw::edit::generic::GenericEditor;
use sw::edit::{EditOptions, Session};
use sw::{EncodeOptions, Encoded, Header, Mesh};
use testbench::scoreboard::{verify, Golden, Stimulus};

use crate::output::write_bytes_atomic;
use crate::progress::{bar, with_spinner};
use crate::report::StreamReport;
use crate::{cannot, say};

/// Seed of the demo's back-pressure (printed; the same seed replays the run with `cde verify`).
const DEMO_SEED: u64 = 2026;
/// Cycles of waveform the demo writes: from this many before the first deleted face.
const VCD_LEAD: u64 = 1000;
const VCD_CYCLES: u64 = 4000;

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

pub fn cmd_demo(mesh_path: Option<&Path>, out: &Path) -> Result<ExitCode> {
    let total = Instant::now();
    let outs: Vec<PathBuf> = ["plain.bft", "edited.bft", "edited.vcd", "edited.gtkw", "before.png", "after.png", "summary.txt"]
        .iter()
        .map(|n| out.join(n))
        .chain(crate::wave::filter_paths(&out.join("edited.gtkw")))
        .collect();
    let outs: Vec<(Option<&Path>, &str)> = outs.iter().map(|p| (Some(p.as_path()), "a demo output")).collect();
    crate::check_paths(&[(mesh_path, "the --mesh input")], &outs, &[])?;
    let (name, mesh): (String, Mesh) = match mesh_path {
        Some(p) => (p.display().to_string(), crate::load_mesh(p, false)?.mesh),
        None => with_spinner("generating the demo mesh", crate::demo_mesh),
    };
    std::fs::create_dir_all(out).map_err(|e| cannot("create", out, e))?;
    let mut summary: Vec<String> = Vec::new();
    let mut note = |s: String| {
        say!("{s}");
        summary.push(s);
    };
    let mut pass = true;

    // 1. Compress and check the round trip.
    let opts = EncodeOptions::default();
    let t = Instant::now();
    let enc: Encoded = with_spinner("1/6 compressing", || sw::compress(&mesh, &opts)).map_err(|e| anyhow!("cannot compress {name}: {e}"))?;
    let encode_time = t.elapsed();
    let t = Instant::now();
    let dec = with_spinner("1/6 decoding", || sw::decode_all(&enc.bytes)).map_err(|e| anyhow!("cannot decode the stream of {name}: {e}"))?;
    let decode_time = t.elapsed();
    let round_trip = with_spinner("1/6 checking the round trip", || sw::verify::check_round_trip(&mesh, &enc, &dec, opts.quant_bits));
    let header = Header::parse(&enc.bytes).map_err(|e| anyhow!("cannot read the stream of {name}: {e}"))?;
    let r = StreamReport::new(enc.bytes.len() as u64, &header, &dec.stats);
    let s = &enc.stats;
    let raw = 12 * s.vertices as u64 + 12 * s.triangles as u64;
    let mtri = |d: Duration| s.triangles as f64 / d.as_secs_f64().max(1e-9) / 1e6;
    note(format!("demo: {name}"));
    note(format!("  input          {} vertices, {} triangles", s.input_vertices, s.input_triangles));
    note(format!("  dropped        {} degenerate faces, {} unreferenced vertices", s.degenerate_dropped, s.unreferenced_dropped));
    note(format!("  stream         {} vertices, {} triangles, {} components", r.vertices, r.triangles, r.components));
    note(format!(
        "  size           {} bytes (vertex array {}, commands {}); raw indexed mesh {} bytes ({:.1}x)",
        r.bytes,
        r.vertex_array_bytes,
        r.command_bytes,
        raw,
        raw as f64 / r.bytes.max(1) as f64
    ));
    note(format!("  connectivity   {} bits = {:.3} bits/triangle; max frontier {}", r.connectivity_bits, r.bits_per_triangle, r.max_frontier));
    note(format!("  encode / decode {:.1} ms ({:.1} Mtri/s) / {:.1} ms ({:.1} Mtri/s)", encode_time.as_secs_f64() * 1e3, mtri(encode_time), decode_time.as_secs_f64() * 1e3, mtri(decode_time)));
    match &round_trip {
        Ok(()) => note("  round trip: PASS".into()),
        Err(why) => {
            pass = false;
            note(format!("  round trip: FAIL: {}", why.replace(['\n', '\r'], " ")));
        }
    }
    let plain = out.join("plain.bft");
    write_bytes_atomic(&plain, &enc.bytes).map_err(|e| cannot("write", &plain, e))?;

    // 2. Edit in the compressed domain: the built-in script, then undo its last step.
    let bounds = (header.bbox_min, header.bbox_max);
    let plan = with_spinner("2/6 planning the edit", || testbench::demo::builtin_script(&dec.mesh, bounds, Some(testbench::render::Camera::new(&testbench::render::View::default(), &dec.mesh.positions).toward)));
    let mut session = Session::open(&enc.bytes, EditOptions::default()).map_err(|e| anyhow!("cannot open the stream of {name} for editing: {e}"))?;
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
    let edited_path = out.join("edited.bft");
    write_bytes_atomic(&edited_path, &edited).map_err(|e| cannot("write", &edited_path, e))?;
    lat.sort_by(f64::total_cmp);
    let mean = lat.iter().sum::<f64>() / lat.len().max(1) as f64;
    note(format!(
        "  edit           {} ops: {} vertices deleted, {} faces added, {} vertices moved, then undo of the last ({})",
        plan.ops.len(),
        plan.deleted_vertices,
        plan.added_faces,
        plan.moved_vertices,
        if undone { "done" } else { "nothing to undo" }
    ));
    note(format!(
        "  edit latency   mean {:.1} us, max {:.1} us per op; undo {:.1} us; stream {} -> {} bytes",
        mean,
        lat.last().copied().unwrap_or(0.0),
        undo_us,
        enc.bytes.len(),
        edited.len()
    ));
    // The same script on the plain indexed-mesh editor.
    let check = with_spinner("3/6 checking the edit against the indexed-mesh editor", || -> Result<bool> {
        let mut g = GenericEditor::new(&dec.mesh, bounds);
        for op in &plan.ops {
            g.apply(op).map_err(|e| anyhow!("the indexed-mesh editor rejects {op:?}: {e}"))?;
        }
        g.undo();
        let got = sw::decode_all(&edited).map_err(|e| anyhow!("the edited stream does not decode: {e}"))?;
        Ok(multiset(got.mesh.triangles.iter().copied()) == multiset(g.live_triangles()))
    })?;
    pass &= check;
    note(format!("  editor check   {}", if check { "PASS (same triangles as the indexed-mesh editor)" } else { "FAIL" }));

    // 3. The cycle model under random back-pressure against the golden decoder.
    let cfg = rtl_model::Config::default();
    let stim = Stimulus::random(DEMO_SEED);
    let golden = Golden::decode(&edited);
    let v = with_spinner("4/6 running the cycle model against the golden decoder", || verify(&cfg, &edited, &golden, &stim, false))
        .map_err(|e| anyhow!("hardware config: {e}"))?;
    pass &= v.passed();
    note(format!(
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

    // 4. The waveform around the first deleted face.
    let first_cut = golden.suppressed.first().map(|t| t.command).unwrap_or(0);
    let vcd = out.join("edited.vcd");
    let gtkw = out.join("edited.gtkw");
    let from = first_cut.saturating_sub(VCD_LEAD);
    let window = Some((from, from + VCD_CYCLES));
    with_spinner("5/6 writing the waveform", || crate::wave::write_vcd_files(&cfg, &edited, &stim, window, None, &vcd, Some(&gtkw)))?;
    note(format!("  waveform       {} (cycles {}..{}), save file {}", vcd.display(), from, from + VCD_CYCLES, gtkw.display()));

    // 5. Renders before (golden decoder) and after (what the cycle model emitted).
    let before = out.join("before.png");
    let after = out.join("after.png");
    with_spinner("6/6 rendering", || -> Result<()> {
        crate::demo_cmd::render_stream_png(&enc.bytes, crate::render_cmd::From::Golden, None, &before)?;
        crate::demo_cmd::render_stream_png(&edited, crate::render_cmd::From::Model, None, &after)?;
        Ok(())
    })?;
    note(format!("  renders        {} (golden decoder, before), {} (cycle model, after)", before.display(), after.display()));
    note(format!("demo: {} in {:.1} s", if pass { "PASS" } else { "FAIL" }, total.elapsed().as_secs_f64()));
    let sum = out.join("summary.txt");
    write_bytes_atomic(&sum, (summary.join("\n") + "\n").as_bytes()).map_err(|e| cannot("write", &sum, e))?;
    say!("open the waveform with:  gtkwave {}", gtkw.display());
    if pass {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("cde: demo: a check failed for {name} (see {})", sum.display());
        Ok(ExitCode::FAILURE)
    }
}

/// Renders the triangles of `bytes` as the golden decoder or the cycle model (default config) emits
/// them, with the default view, to the PNG `out` (atomically).
pub fn render_stream_png(bytes: &[u8], from: crate::render_cmd::From, view: Option<&testbench::render::View>, out: &Path) -> Result<()> {
    use testbench::render;
    let scene = match from {
        crate::render_cmd::From::Golden => render::golden_scene(bytes),
        crate::render_cmd::From::Model => render::model_scene(&rtl_model::Config::default(), bytes),
    }
    .map_err(|e| anyhow!("cannot render {}: {e}", out.display()))?;
    let v = view.cloned().unwrap_or_default();
    let img = render::render(&scene.positions, &scene.triangles, &v);
    write_bytes_atomic(out, &render::encode_png(&img)).map_err(|e| cannot("write", out, e))
}
