//! End-to-end tests of the `cde` binary: they run it as a user would and check files, exit codes and
//! output. Nothing here depends on the format's code table (bit counts are read from `stats --json`).

use std::collections::HashMap;
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;
use sw::Mesh;

mod common;
use common::{assert_ok, cde, stderr, stdout, write_obj, TempDir, CDE};

/// Exit code 1 and exactly one stderr line that starts with `cde:` and names `file`.
#[track_caller]
fn assert_file_error(o: &Output, file: &Path) {
    assert_eq!(o.status.code(), Some(1), "stdout:\n{}\nstderr:\n{}", stdout(o), stderr(o));
    let err = stderr(o);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "expected one stderr line, got {err:?}");
    assert!(lines[0].starts_with("cde: "), "{err:?}");
    let name = file.file_name().unwrap().to_string_lossy();
    assert!(lines[0].contains(&*name), "message does not name {name}: {err:?}");
    assert!(!err.contains("panicked"), "{err:?}");
}

/// A small dirty mesh: a torus with holes plus two degenerate faces and two unreferenced vertices.
fn dirty_mesh() -> Mesh {
    let mut m = sw::generate::torus_with_holes(24, 12, 3, 2);
    let n = m.positions.len() as u32;
    m.triangles.push([0, 0, 1]);
    m.triangles.push([5, 6, 5]);
    m.positions.push([9.0, 9.0, 9.0]);
    m.positions.push([-9.0, 0.5, 0.25]);
    assert_eq!(m.positions.len() as u32, n + 2);
    m
}

fn non_degenerate(m: &Mesh) -> Vec<[u32; 3]> {
    m.triangles.iter().copied().filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]).collect()
}

fn stats_json(bft: &Path) -> Value {
    let o = cde(&[&"stats", &bft, &"--json"]);
    assert_ok(&o);
    serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("stats --json is not JSON ({e}):\n{}", stdout(&o)))
}

fn u(v: &Value, key: &str) -> u64 {
    v[key].as_u64().unwrap_or_else(|| panic!("key {key} missing or not an unsigned integer in {v}"))
}

fn canonical(t: [u32; 3]) -> [u32; 3] {
    let i = (0..3).min_by_key(|&i| t[i]).unwrap();
    [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
}

fn multiset(tris: impl IntoIterator<Item = [u32; 3]>) -> HashMap<[u32; 3], u32> {
    let mut m = HashMap::new();
    for t in tris {
        *m.entry(canonical(t)).or_insert(0) += 1;
    }
    m
}

#[test]
fn compress_stats_decompress_round_trip() {
    let dir = TempDir::new("roundtrip");
    let mesh = dirty_mesh();
    let input = write_obj(&dir, "in.obj", &mesh);
    let bft = dir.path("out.bft");
    let map = dir.path("map.txt");

    let o = cde(&[&"compress", &input, &"-o", &bft, &"--index-map", &map]);
    assert_ok(&o);
    let summary = stdout(&o);
    assert!(summary.contains("2 degenerate faces"), "{summary}");
    let mut used = vec![false; mesh.positions.len()];
    for t in non_degenerate(&mesh) {
        for v in t {
            used[v as usize] = true;
        }
    }
    let unreferenced = used.iter().filter(|u| !**u).count();
    assert!(unreferenced >= 2);
    assert!(summary.contains(&format!("{unreferenced} unreferenced vertices")), "{summary}");

    // Index map: one line per input vertex, stream ids unique and dense, the extra vertices dropped.
    let text = fs::read_to_string(&map).unwrap();
    let ids: Vec<i64> = text.lines().map(|l| l.trim().parse().unwrap()).collect();
    assert_eq!(ids.len(), mesh.positions.len());
    let n = mesh.positions.len();
    assert_eq!(ids[n - 1], -1);
    assert_eq!(ids[n - 2], -1);
    assert_eq!(ids.iter().filter(|&&i| i < 0).count(), unreferenced);
    let mut kept: Vec<i64> = ids.iter().copied().filter(|&i| i >= 0).collect();
    kept.sort();
    assert_eq!(kept, (0..kept.len() as i64).collect::<Vec<_>>());

    // stats --json: the keys, and the counts against the input.
    let s = stats_json(&bft);
    for key in [
        "vertices",
        "triangles",
        "connectivity_bits",
        "bits_per_triangle",
        "max_frontier",
        "components",
        "histogram",
        "bytes",
        "status_bits",
        "live_triangles",
        "deleted_triangles",
        "commands",
        "quant_bits",
    ] {
        assert!(s.get(key).is_some(), "stats --json lacks {key}: {s}");
    }
    let want = non_degenerate(&mesh);
    assert_eq!(u(&s, "triangles"), want.len() as u64);
    assert_eq!(u(&s, "live_triangles"), want.len() as u64);
    assert_eq!(u(&s, "deleted_triangles"), 0);
    assert_eq!(u(&s, "vertices"), kept.len() as u64);
    assert_eq!(u(&s, "bytes"), fs::metadata(&bft).unwrap().len());
    assert_eq!(u(&s, "quant_bits"), 16);
    assert_eq!(s["status_bits"], Value::Bool(false));
    assert!(u(&s, "components") >= 1);
    assert!(u(&s, "max_frontier") >= 3);
    let bpt = s["bits_per_triangle"].as_f64().unwrap();
    let expect = u(&s, "connectivity_bits") as f64 / want.len() as f64;
    assert!((bpt - expect).abs() < 1e-9, "{bpt} vs {expect}");
    let hist = s["histogram"].as_object().unwrap();
    let names: Vec<&str> = sw::Opcode::ALL.iter().map(|op| op.name()).collect();
    for (k, v) in hist {
        assert!(names.contains(&k.as_str()), "unknown opcode {k}");
        assert!(v.as_u64().unwrap() > 0);
    }
    assert_eq!(hist.values().map(|v| v.as_u64().unwrap()).sum::<u64>(), u(&s, "commands"));
    assert_eq!(hist["START"].as_u64(), Some(u(&s, "components")));
    assert_eq!(hist["END"].as_u64(), Some(1));

    // The human table mentions the same numbers.
    let o = cde(&[&"stats", &bft]);
    assert_ok(&o);
    assert!(stdout(&o).contains(&want.len().to_string()));

    // Decompress to OBJ and PLY; both read back to the input's triangles through the index map.
    let expected = multiset(want.iter().map(|t| t.map(|v| ids[v as usize] as u32)));
    for ext in ["obj", "ply"] {
        let out = dir.path(&format!("dec.{ext}"));
        let o = cde(&[&"decompress", &bft, &"-o", &out]);
        assert_ok(&o);
        let back = sw::io::read_mesh_file(&out).unwrap().mesh;
        assert_eq!(back.positions.len(), kept.len(), "{ext}");
        assert_eq!(back.triangles.len(), want.len(), "{ext}");
        assert_eq!(multiset(back.triangles.iter().copied()), expected, "{ext}");
        for (v, &id) in ids.iter().enumerate() {
            if id >= 0 {
                let (p, q) = (mesh.positions[v], back.positions[id as usize]);
                for k in 0..3 {
                    assert!((p[k] - q[k]).abs() < 1e-3, "{ext}: vertex {v} axis {k}: {} vs {}", p[k], q[k]);
                }
            }
        }
    }
    // No temporaries left behind.
    assert!(dir.entries().iter().all(|e| !e.starts_with('.')), "{:?}", dir.entries());
}

#[test]
fn compress_options_show_in_stats() {
    let dir = TempDir::new("options");
    let mesh = sw::generate::sphere(24, 48);
    let input = dir.path("sphere.ply");
    sw::io::write_mesh_file(&mesh, &input).unwrap();
    let bft = dir.path("s.bft");
    let o = cde(&[&"compress", &input, &"-o", &bft, &"--quant-bits", &"10", &"--status-bits"]);
    assert_ok(&o);
    let s = stats_json(&bft);
    assert_eq!(u(&s, "quant_bits"), 10);
    assert_eq!(s["status_bits"], Value::Bool(true));
    assert_eq!(u(&s, "triangles"), mesh.triangles.len() as u64);
    assert_eq!(u(&s, "deleted_triangles"), 0);
}

#[test]
fn frontier_limit_is_reported() {
    let dir = TempDir::new("frontier");
    let mesh = sw::generate::grid_with_holes(40, 40, 0, 1);
    let input = write_obj(&dir, "grid.obj", &mesh);
    let free = dir.path("free.bft");
    let tight = dir.path("tight.bft");
    assert_ok(&cde(&[&"compress", &input, &"-o", &free]));
    let o = cde(&[&"compress", &input, &"-o", &tight, &"--max-frontier", &"8"]);
    assert_ok(&o);
    let (sf, st) = (stats_json(&free), stats_json(&tight));
    assert!(u(&st, "max_frontier") <= 8);
    assert_eq!(u(&st, "triangles"), u(&sf, "triangles"), "a frontier limit costs bits, never triangles");
    if u(&sf, "max_frontier") > 8 {
        let text = stdout(&o);
        assert!(text.contains("forced NULLs"), "{text}");
        if u(&st, "components") > u(&sf, "components") {
            assert!(text.contains("forced") && text.contains("new components"), "{text}");
        }
    }
}

#[test]
fn bad_inputs_fail_with_one_line() {
    let dir = TempDir::new("bad");
    let mesh = sw::generate::torus(16, 8);
    let input = write_obj(&dir, "t.obj", &mesh);
    let good = dir.path("good.bft");
    assert_ok(&cde(&[&"compress", &input, &"-o", &good]));
    let bytes = fs::read(&good).unwrap();

    let garbage = dir.path("garbage.bft");
    fs::write(&garbage, b"this is not a stream at all, just some text that goes on for a while.......\n".repeat(4))
        .unwrap();
    let truncated = dir.path("truncated.bft");
    fs::write(&truncated, &bytes[..bytes.len() - 7]).unwrap();
    let flipped = dir.path("flipped.bft");
    let mut f = bytes.clone();
    let mid = f.len() - 10;
    f[mid] ^= 0x20;
    fs::write(&flipped, &f).unwrap();
    let missing = dir.path("missing.bft");
    let empty = dir.path("empty.bft");
    fs::write(&empty, b"").unwrap();

    for bad in [&garbage, &truncated, &flipped, &missing, &empty] {
        assert_file_error(&cde(&[&"stats", bad]), bad);
        assert_file_error(&cde(&[&"stats", bad, &"--json"]), bad);
        let out = dir.path("never.obj");
        assert_file_error(&cde(&[&"decompress", bad, &"-o", &out]), bad);
        assert!(!out.exists(), "decompress left an output after failing on {}", bad.display());
    }

    // Bad meshes for compress; an existing output is left as it was.
    let bad_ply = dir.path("bad.ply");
    fs::write(&bad_ply, b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n").unwrap();
    let bad_gz = dir.path("bad.obj.gz");
    fs::write(&bad_gz, b"\x1f\x8bnot really gzip").unwrap();
    let wrong_ext = dir.path("mesh.stl");
    fs::write(&wrong_ext, b"solid x\n").unwrap();
    let missing_mesh = dir.path("missing.obj");
    let out = dir.path("kept.bft");
    fs::write(&out, b"old contents").unwrap();
    for bad in [&bad_ply, &bad_gz, &wrong_ext, &missing_mesh, &garbage] {
        let map = dir.path("never.txt");
        assert_file_error(&cde(&[&"compress", bad, &"-o", &out, &"--index-map", &map]), bad);
        assert_eq!(fs::read(&out).unwrap(), b"old contents");
        assert!(!map.exists());
    }
    // Unwritable outputs name the output.
    let nodir = dir.path("no/such/dir/out.bft");
    assert_file_error(&cde(&[&"compress", &input, &"-o", &nodir]), &nodir);
    let stl = dir.path("out.stl");
    assert_file_error(&cde(&[&"decompress", &good, &"-o", &stl]), &stl);
    assert!(!stl.exists());
    assert!(dir.entries().iter().all(|e| !e.starts_with('.')), "temporaries left: {:?}", dir.entries());
}

#[test]
fn usage_errors_exit_2() {
    let dir = TempDir::new("usage");
    let x = dir.path("x.obj");
    for args in [
        vec!["stats", "--bogus", "x.bft"],
        vec!["frobnicate"],
        vec![],
        vec!["compress", "x.obj"],
        vec!["compress", "x.obj", "-o", "y.bft", "--quant-bits", "0"],
        vec!["compress", "x.obj", "-o", "y.bft", "--quant-bits", "17"],
        vec!["compress", "x.obj", "-o", "y.bft", "--max-frontier", "2"],
        vec!["compress", "x.obj", "-o", "y.bft", "--max-frontier", "lots"],
        vec!["decompress", "x.bft"],
    ] {
        let o = Command::new(CDE).args(&args).current_dir(&dir.0).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    assert!(!x.exists());
    let o = cde(&[&"--help"]);
    assert_ok(&o);
    for cmd in ["compress", "decompress", "stats", "demo"] {
        assert!(stdout(&o).contains(cmd), "{}", stdout(&o));
    }
}

#[test]
fn demo_on_a_small_mesh() {
    let dir = TempDir::new("demo");
    let mesh = sw::generate::torus_with_holes(40, 20, 4, 2);
    let input = write_obj(&dir, "small.obj", &mesh);
    let out = dir.path("out");
    let o = cde(&[&"demo", &"--mesh", &input, &"--out", &out]);
    assert_ok(&o);
    let text = stdout(&o);
    for want in ["round trip: PASS", "bits/triangle", "editor check   PASS", "cycle model", "demo: PASS", "gtkwave "] {
        assert!(text.contains(want), "no {want:?} in\n{text}");
    }
    // The streams: plain without status bits, edited with them, both decodable.
    let plain = out.join("plain.bft");
    let s = stats_json(&plain);
    assert_eq!(u(&s, "triangles"), non_degenerate(&mesh).len() as u64);
    assert_eq!(s["status_bits"], Value::Bool(false));
    let e = stats_json(&out.join("edited.bft"));
    assert_eq!(e["status_bits"], Value::Bool(true));
    assert!(u(&e, "deleted_triangles") > 0 && u(&e, "appended_components") > 0, "{e}");
    // The waveform passes the project's checker; the save file names it.
    let vcd = fs::read(out.join("edited.vcd")).unwrap();
    testbench::vcd_check::check_bytes(&vcd).unwrap_or_else(|e| panic!("edited.vcd: {e}"));
    assert!(fs::read_to_string(out.join("edited.gtkw")).unwrap().contains("edited.vcd"));
    // The renders are PNGs of the default size, and the edit shows.
    let decode = |name: &str| {
        let d = png::Decoder::new(std::io::BufReader::new(fs::File::open(out.join(name)).unwrap()));
        let mut r = d.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        (info.width, info.height, buf)
    };
    let (w, h, before) = decode("before.png");
    let (w2, h2, after) = decode("after.png");
    assert_eq!((w, h), (w2, h2));
    assert!(before != after, "the edit changes the picture");
    let summary = fs::read_to_string(out.join("summary.txt")).unwrap();
    assert!(summary.contains("demo: PASS") && summary.contains("edit latency"), "{summary}");
}

#[test]
fn demo_default_mesh_passes() {
    // As the README runs it: no arguments, outputs in ./cde-demo.
    let dir = TempDir::new("demodefault");
    let o = Command::new(CDE).arg("demo").current_dir(&dir.0).output().unwrap();
    assert_ok(&o);
    let text = stdout(&o);
    assert!(text.contains("round trip: PASS") && text.contains("demo: PASS"), "{text}");
    for f in ["plain.bft", "edited.bft", "edited.vcd", "edited.gtkw", "before.png", "after.png", "summary.txt"] {
        assert!(dir.path("cde-demo").join(f).is_file(), "cde-demo/{f} missing");
    }
}

#[test]
fn demo_on_a_bad_mesh_fails() {
    let dir = TempDir::new("demobad");
    let bad = dir.path("bad.off");
    fs::write(&bad, b"OFF\n3 1 0\n0 0 0\n1 0 0\n").unwrap();
    assert_file_error(&cde(&[&"demo", &"--mesh", &bad]), &bad);
}

/// `cde verify` passes on plain and edited streams, with and without back-pressure; `--json` has the
/// documented keys; `--coverage` prints the table; bad inputs are one-line errors.
#[test]
fn verify_passes_and_reports() {
    let dir = TempDir::new("verify");
    let mesh = sw::generate::torus_with_holes(24, 12, 3, 2);
    let obj = write_obj(&dir, "t.obj", &mesh);
    let bft = dir.path("t.bft");
    assert_ok(&cde(&[&"compress", &obj, &"-o", &bft, &"--status-bits"]));
    let script = dir.path("e.ron");
    fs::write(&script, "[ DeleteVertex(v: 10), DeleteVertex(v: 11), AddFace(v0: 1, v1: 50, v2: 90) ]").unwrap();
    let edited = dir.path("e.bft");
    assert_ok(&cde(&[&"edit", &bft, &"--script", &script, &"-o", &edited]));
    for input in [&bft, &edited] {
        let o = cde(&[&"verify", input]);
        assert_ok(&o);
        assert!(stdout(&o).contains("PASS"), "{}", stdout(&o));
        let o = cde(&[&"verify", input, &"--seed", &"12", &"--json"]);
        assert_ok(&o);
        let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_eq!(v["pass"], Value::Bool(true));
        assert_eq!(u(&v, "seed"), 12);
        for k in ["cycles", "triangles", "suppressed", "checksum"] {
            u(&v, k);
        }
        assert!(v["replay"].as_str().unwrap().contains("--seed 12"));
    }
    let o = cde(&[&"verify", &edited, &"--coverage"]);
    assert_ok(&o);
    assert!(stdout(&o).contains("cmd.NEW.status1") && stdout(&o).contains("bins hit"), "{}", stdout(&o));
    // A mismatch (the testbench's self-test corrupts one golden triangle): exit 1, the report names
    // the cycle, command and bit, the replay line carries the seed, and the VCD around it is written.
    let fails = dir.path("fails");
    let o = cde(&[
        &"verify",
        &edited,
        &"--seed",
        &"3",
        &"--vcd-on-fail",
        &fails,
        &"--inject-golden-fault",
        &"100",
        &"--verbose",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    let text = stdout(&o);
    for want in [
        "FAIL (seed 3)",
        "Triangle #100 at cycle",
        ", command ",
        ", bit ",
        "expected ",
        "got ",
        "replay: cde verify",
        "--seed 3",
    ] {
        assert!(text.contains(want), "no {want:?} in {text}");
    }
    let vcd = fails.join("e-seed3.vcd");
    testbench::vcd_check::check_file(&vcd).unwrap_or_else(|e| panic!("{e}"));
    assert!(fails.join("e-seed3.gtkw").is_file());
    let missing = dir.path("nope.bft");
    assert_file_error(&cde(&[&"verify", &missing]), &missing);
    let bad_cfg = dir.path("hw.ron");
    fs::write(&bad_cfg, "(colour: 1)").unwrap();
    assert_file_error(&cde(&[&"verify", &bft, &"--config", &bad_cfg]), &bad_cfg);
}

/// `cde regress` replays the committed cases; `--bless` on a copy writes expectations that then pass;
/// a changed expectation fails with the field named.
#[test]
fn regress_replays_and_blesses() {
    let traces = Path::new(env!("CARGO_MANIFEST_DIR")).join("../traces");
    let o = cde(&[&"regress", &traces.join("cases")]);
    assert_ok(&o);
    assert!(stdout(&o).contains("cases passed"), "{}", stdout(&o));
    let dir = TempDir::new("regress");
    let cases = dir.path("cases");
    fs::create_dir_all(&cases).unwrap();
    std::os::unix::fs::symlink(traces.join("configs"), dir.path("configs")).unwrap();
    let src = fs::read_to_string(traces.join("cases/torus_holes_plain.ron")).unwrap();
    let case = cases.join("c.ron");
    fs::write(
        &case,
        src.replace("expect: Some(", "expect: None, _was: Some(").split(", _was:").next().unwrap().to_string()
            + ",\n)\n",
    )
    .unwrap();
    let o = cde(&[&"regress", &cases]);
    assert_eq!(o.status.code(), Some(1), "an unblessed case fails: {}", stdout(&o));
    assert_ok(&cde(&[&"regress", &cases, &"--bless"]));
    let blessed = fs::read_to_string(&case).unwrap();
    assert_ok(&cde(&[&"regress", &cases]));
    let cycles_line = blessed.lines().find(|l| l.trim_start().starts_with("cycles:")).unwrap().to_string();
    fs::write(&case, blessed.replacen(&cycles_line, "        cycles: 1,", 1)).unwrap();
    let o = cde(&[&"regress", &cases]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("cycles: expected 1, got"), "{}", stdout(&o));
}

#[test]
fn soak_runs_for_its_time_and_summarises() {
    let o = cde(&[&"soak", &"--seconds", &"2", &"--seed", &"5"]);
    assert_ok(&o);
    let out = stdout(&o);
    assert!(out.contains("base seed 5") && out.contains("0 failed"), "{out}");
}

/// `cde sim --vcd --gtkw` writes a checked VCD of the window and a save file naming it.
#[test]
fn sim_writes_a_vcd_window_and_a_save_file() {
    let dir = TempDir::new("simvcd");
    let obj = write_obj(&dir, "t.obj", &sw::generate::torus_with_holes(24, 12, 3, 2));
    let bft = dir.path("t.bft");
    assert_ok(&cde(&[&"compress", &obj, &"-o", &bft]));
    let vcd = dir.path("t.vcd");
    let gtkw = dir.path("t.gtkw");
    assert_ok(&cde(&[&"sim", &bft, &"--vcd", &vcd, &"--gtkw", &gtkw, &"--from-cycle", &"100", &"--to-cycle", &"140"]));
    let text = fs::read_to_string(&vcd).unwrap();
    testbench::vcd_check::check_bytes(text.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    assert!(fs::read_to_string(&gtkw).unwrap().contains("t.vcd"));
    let whole = dir.path("all.vcd");
    assert_ok(&cde(&[&"sim", &bft, &"--vcd", &whole]));
    assert!(fs::metadata(&whole).unwrap().len() > 2 * text.len() as u64, "the window is smaller than the whole run");
    let o = cde(&[&"sim", &bft, &"--vcd", &whole, &"--from-cycle", &"9", &"--to-cycle", &"3"]);
    assert_eq!(o.status.code(), Some(1));
    // A window open on either side runs to the end of the run (or from its start).
    let tail = dir.path("tail.vcd");
    assert_ok(&cde(&[&"sim", &bft, &"--vcd", &tail, &"--from-cycle", &"100"]));
    let t = fs::read_to_string(&tail).unwrap();
    testbench::vcd_check::check_bytes(t.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let head = dir.path("head.vcd");
    assert_ok(&cde(&[&"sim", &bft, &"--vcd", &head, &"--to-cycle", &"140"]));
    let h = fs::read_to_string(&head).unwrap();
    testbench::vcd_check::check_bytes(h.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let all = fs::metadata(&whole).unwrap().len() as usize;
    assert!(t.len() < all && h.len() < all && t.len() > text.len(), "{} {} {} {all}", t.len(), h.len(), text.len());
}

/// The measurement interface scripts read (issue 12): `compress --json` with `encode_seconds`,
/// `stats --json --timing` with both decode rates, `sim --json` with `sim_cycles_per_s`.
#[test]
fn measurement_keys_in_json() {
    let dir = TempDir::new("measure");
    let mesh = sw::generate::torus_with_holes(40, 20, 3, 2);
    let input = write_obj(&dir, "in.obj", &mesh);
    let bft = dir.path("out.bft");
    let o = cde(&[&"compress", &input, &"-o", &bft, &"--json"]);
    assert_ok(&o);
    let c: Value = serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("compress --json: {e}\n{}", stdout(&o)));
    let secs = c["encode_seconds"].as_f64().expect("encode_seconds");
    assert!(secs > 0.0 && secs < 60.0, "{c}");
    let st = stats_json(&bft);
    assert_eq!(u(&c, "triangles"), u(&st, "triangles"));
    assert_eq!(u(&c, "bytes"), fs::metadata(&bft).unwrap().len());
    assert_eq!(u(&c, "connectivity_bits"), u(&st, "connectivity_bits"));
    assert!(st.get("decode_mtri_per_s").is_none(), "timing keys only with --timing: {st}");

    let o = cde(&[&"stats", &bft, &"--json", &"--timing", &"--runs", &"2"]);
    assert_ok(&o);
    let t: Value = serde_json::from_str(&stdout(&o)).unwrap();
    for k in ["decode_mtri_per_s", "peer_meshopt_decode_mtri_per_s"] {
        let v = t[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {t}"));
        assert!(v > 0.0 && v.is_finite(), "{k} = {v}");
    }
    assert_eq!(u(&t, "timing_triangles"), u(&st, "triangles"));
    assert_eq!(u(&t, "timing_runs"), 2);
    assert_eq!(u(&t, "bytes"), u(&st, "bytes"), "the stream's keys stay with --timing");
    let o = cde(&[&"stats", &bft, &"--timing"]);
    assert_ok(&o);
    assert!(stdout(&o).contains("meshoptimizer"), "{}", stdout(&o));

    let o = cde(&[&"sim", &bft, &"--json"]);
    assert_ok(&o);
    let s: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let cps = s["sim_cycles_per_s"].as_f64().expect("sim_cycles_per_s");
    assert!(cps > 0.0 && cps.is_finite());
    let vcd = dir.path("run.vcd");
    let o = cde(&[&"sim", &bft, &"--json", &"--vcd", &vcd]);
    assert_ok(&o);
    let s2: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(s2["sim_cycles_per_s"].as_f64().unwrap() > 0.0);
    assert_eq!(u(&s, "cycles"), u(&s2, "cycles"));
}

#[test]
fn gltf_compress_and_decompress() {
    let Some(gltf_dir) = sw::corpus::gltf_dir_or_skip("gltf_compress_and_decompress") else { return };
    let dir = TempDir::new("gltf");
    let teapot = gltf_dir.join("teapot.glb");
    let (t, t_glb, t_gltf) = (dir.path("T.bft"), dir.path("T.glb"), dir.path("T.gltf"));
    let o = cde(&[&"compress", &teapot, &"-o", &t]);
    assert_ok(&o);
    assert!(stdout(&o).contains("3644 vertices, 6320 triangles (GLB)"), "{}", stdout(&o));
    let want = u(&stats_json(&t), "triangles");
    assert!(want > 6000, "{want}");
    for out in [&t_glb, &t_gltf] {
        let o = cde(&[&"decompress", &t, &"-o", out]);
        assert_ok(&o);
        assert!(&fs::read(out).unwrap()[..4] == b"glTF" || out == &t_gltf);
        // Our GLB (and .gltf) back in: the same triangles.
        let again = dir.path("T2.bft");
        let o = cde(&[&"compress", out, &"-o", &again]);
        assert_ok(&o);
        assert_eq!(u(&stats_json(&again), "triangles"), want, "{}", out.display());
    }
    // Attributes other than positions are reported as dropped.
    let o = cde(&[&"compress", &gltf_dir.join("Box.gltf"), &"-o", &dir.path("B.bft")]);
    assert_ok(&o);
    assert!(stdout(&o).contains("glTF attributes dropped: NORMAL"), "{}", stdout(&o));
    // Draco-compressed geometry: refused with one line naming the extension, and no output.
    let draco = dir.path("draco.gltf");
    fs::write(
        &draco,
        r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],
            "extensionsRequired":["KHR_draco_mesh_compression"],
            "meshes":[{"primitives":[{"attributes":{"POSITION":0},"extensions":{"KHR_draco_mesh_compression":
                {"bufferView":0,"attributes":{"POSITION":0}}}}]}],
            "accessors":[{"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}]}"#,
    )
    .unwrap();
    let bft = dir.path("D.bft");
    let o = cde(&[&"compress", &draco, &"-o", &bft]);
    let line = common::assert_one_line_error(&o, &draco, "KHR_draco_mesh_compression");
    assert!(line.contains("without Draco compression"), "{line}");
    assert!(!bft.exists());
}
