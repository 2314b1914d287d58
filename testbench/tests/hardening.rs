//! Issue 11's reproductions, run as a hostile user would run them against the `cde` binary: endless
//! inputs, outputs that are inputs, two outputs written together, special files as outputs, stale
//! temporaries, verdicts on streams both decoders reject, and long simulations. Each fails on the
//! code before the fix.

mod common;

use common::*;
use serde_json::Value;
use std::fs;
use std::path::Path;

/// A small mesh compressed with status bits; returns (mesh path, stream path).
fn fixture(dir: &TempDir) -> (std::path::PathBuf, std::path::PathBuf) {
    let mesh = sw::generate::torus_with_holes(24, 12, 3, 2);
    let obj = write_obj(dir, "m.obj", &mesh);
    let bft = dir.path("a.bft");
    assert_ok(&cde(&[&"compress", &obj, &"-o", &bft, &"--status-bits"]));
    (obj, bft)
}

/// Item 1: `/dev/zero` as a stream, as a mesh (through a link named .obj / .ply), as an edit input
/// and as a hardware run's input is refused at once, in bounded memory (the process runs under a
/// 1 GiB address-space limit: the old code aborted on a 4 GiB allocation).
#[test]
fn endless_inputs_are_refused_in_bounded_memory() {
    let zero = Path::new("/dev/zero");
    if !zero.exists() {
        eprintln!("skip: no /dev/zero here");
        return;
    }
    let dir = TempDir::new("endless");
    let (_, bft) = fixture(&dir);
    let script = dir.path("s.ron");
    fs::write(&script, "[ DeleteVertex(v: 3) ]").unwrap();
    for name in ["z.obj", "z.ply", "z.off", "z.ply.gz"] {
        let link = dir.path(name);
        std::os::unix::fs::symlink(zero, &link).unwrap();
        let o = cde_capped(1024, &[&"compress", &link, &"-o", &dir.path("out.bft")]);
        assert_one_line_error(&o, &link, "");
    }
    let out = dir.path("o.bft");
    let o = cde_capped(1024, &[&"stats", &zero]);
    assert_one_line_error(&o, zero, "not a cde stream");
    let o = cde_capped(1024, &[&"edit", &zero, &"--script", &script, &"-o", &out]);
    assert_one_line_error(&o, zero, "not a cde stream");
    for cmd in ["sim", "verify"] {
        let o = cde_capped(1024, &[&cmd, &zero]);
        assert_one_line_error(&o, zero, "longer than 64 KiB");
    }
    let o = cde_capped(1024, &[&"edit", &bft, &"--script", &zero, &"-o", &out]);
    assert_one_line_error(&o, zero, "");
    let o = cde_capped(1024, &[&"sim", &bft, &"--config", &zero]);
    assert_one_line_error(&o, zero, "");
    assert!(!out.exists());
}

/// Item 1: a stream's read stops at what its header declares plus a bounded slack, and a header that
/// declares more than the cap is refused before anything is read.
#[test]
fn stream_reads_stop_at_the_declared_length() {
    let dir = TempDir::new("declared");
    let (_, bft) = fixture(&dir);
    let good = fs::read(&bft).unwrap();
    // Trailing data within the slack reaches the decoder, which names it.
    let long = dir.path("long.bft");
    let mut b = good.clone();
    b.extend_from_slice(&[0u8; 100]);
    fs::write(&long, &b).unwrap();
    assert_one_line_error(&cde(&[&"stats", &long]), &long, "header implies");
    // Far past the declared length: the read gives up.
    let huge = dir.path("huge.bft");
    let mut b = good.clone();
    b.extend(std::iter::repeat_n(7u8, 1 << 20));
    fs::write(&huge, &b).unwrap();
    assert_one_line_error(&cde(&[&"stats", &huge]), &huge, "goes on past");
    // A forged header that declares ~2^40 bytes: refused from the header alone.
    let forged = dir.path("forged.bft");
    let mut b = good.clone();
    b[88..96].copy_from_slice(&(1u64 << 43).to_le_bytes());
    fs::write(&forged, &b).unwrap();
    assert_one_line_error(&cde(&[&"stats", &forged]), &forged, "--max-input-mib");
    // The cap is a flag: a stream larger than 1 MiB is refused under --max-input-mib 1.
    let mesh = sw::generate::torus_with_holes(700, 500, 0, 1);
    let obj = write_obj(&dir, "big.obj", &mesh);
    let big = dir.path("big.bft");
    assert_ok(&cde(&[&"compress", &obj, &"-o", &big]));
    assert!(fs::metadata(&big).unwrap().len() > 1 << 20);
    assert_ok(&cde(&[&"stats", &big]));
    assert_one_line_error(&cde(&[&"stats", &big, &"--max-input-mib", &"1"]), &big, "--max-input-mib");
    assert_one_line_error(
        &cde(&[&"compress", &obj, &"-o", &dir.path("x.bft"), &"--max-input-mib", &"1"]),
        &obj,
        "--max-input-mib",
    );
}

/// Item 3: every reproduction of an output that is an input (or another output) is refused, with the
/// input unchanged; in-place edit and finalize stay allowed.
#[test]
fn outputs_never_clobber_inputs() {
    let dir = TempDir::new("clobber");
    let (obj, bft) = fixture(&dir);
    let mesh_bytes = fs::read(&obj).unwrap();
    let stream_bytes = fs::read(&bft).unwrap();
    let c = dir.path("c.bft");
    let other = dir.path("other.vcd");
    let cfg = dir.path("hw.ron");
    fs::write(&cfg, rtl_model::Config::default().to_ron()).unwrap();
    // A second spelling of the same file, and a hard link to it.
    let sub = dir.path("sub");
    fs::create_dir(&sub).unwrap();
    let spelled = sub.join("..").join("a.bft");
    let linked = dir.path("hard.bft");
    fs::hard_link(&bft, &linked).unwrap();
    let script = dir.path("s.ron");
    fs::write(&script, "[ DeleteVertex(v: 3) ]").unwrap();
    let cases: Vec<(Vec<&dyn AsRef<std::ffi::OsStr>>, &Path)> = vec![
        (vec![&"compress", &obj, &"-o", &obj], &obj),
        (vec![&"render", &bft, &"-o", &bft], &bft),
        (vec![&"render", &bft, &"-o", &spelled], &spelled),
        (vec![&"sim", &bft, &"--vcd", &bft], &bft),
        (vec![&"sim", &bft, &"--vcd", &other, &"--gtkw", &bft], &bft),
        (vec![&"sim", &bft, &"--config", &cfg, &"--vcd", &cfg], &cfg),
        (vec![&"finalize", &bft, &"-o", &c, &"--index-map", &bft], &bft),
        (vec![&"finalize", &bft, &"-o", &c, &"--index-map", &c], &c),
        (vec![&"compress", &obj, &"-o", &c, &"--index-map", &obj], &obj),
        (vec![&"compress", &obj, &"-o", &c, &"--index-map", &c], &c),
        (vec![&"edit", &bft, &"--script", &script, &"-o", &script], &script),
        (vec![&"render", &linked, &"-o", &bft], &bft),
    ];
    for (args, named) in cases {
        let shown: Vec<String> = args.iter().map(|a| a.as_ref().to_string_lossy().into_owned()).collect();
        let o = cde(&args);
        assert_one_line_error(&o, named, "same file");
        assert_eq!(fs::read(&obj).unwrap(), mesh_bytes, "{shown:?} changed the mesh");
        assert_eq!(fs::read(&bft).unwrap(), stream_bytes, "{shown:?} changed the stream");
        assert!(!c.exists(), "{shown:?} wrote c.bft");
    }
    // In place, by rename, is meant for edit and finalize.
    assert_ok(&cde(&[&"edit", &bft, &"--script", &script, &"-o", &bft]));
    assert_ne!(fs::read(&bft).unwrap(), stream_bytes);
    assert_ok(&cde(&[&"finalize", &bft, &"-o", &bft]));
}

/// Item 4: finalize's stream and index map appear together or not at all.
#[test]
fn finalize_writes_both_outputs_or_neither() {
    let dir = TempDir::new("together");
    let (obj, bft) = fixture(&dir);
    let map = dir.path("map.txt");
    let o = cde(&[&"finalize", &bft, &"-o", &dir.path("nodir/x.bft"), &"--index-map", &map]);
    assert_one_line_error(&o, Path::new("x.bft"), "");
    assert!(!map.exists(), "the map was left without its stream");
    // The same for compress, with the map's directory missing: no stream either.
    let out = dir.path("c.bft");
    let o = cde(&[&"compress", &obj, &"-o", &out, &"--index-map", &dir.path("nodir/map.txt")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!out.exists(), "the stream was left without its map");
    // Both written: the map has one line per input vertex.
    assert_ok(&cde(&[&"finalize", &bft, &"-o", &out, &"--index-map", &map]));
    let header = sw::Header::parse(&fs::read(&bft).unwrap()).unwrap();
    assert_eq!(fs::read_to_string(&map).unwrap().lines().count(), header.vertex_count as usize);
    let names: Vec<String> = dir.entries().into_iter().filter(|n| n.starts_with('.')).collect();
    assert!(names.is_empty(), "temporaries left: {names:?}");
}

/// Item 4 under kill -9: whenever the map exists, its stream does too (and is the new one).
#[test]
fn killed_finalize_never_leaves_a_map_without_its_stream() {
    let dir = TempDir::new("kill");
    let mesh = sw::generate::torus_with_holes(160, 120, 6, 3);
    let obj = write_obj(&dir, "m.obj", &mesh);
    let bft = dir.path("a.bft");
    assert_ok(&cde(&[&"compress", &obj, &"-o", &bft, &"--status-bits"]));
    for i in 0..24u64 {
        let out = dir.path(&format!("x{i}.bft"));
        let map = dir.path(&format!("x{i}.txt"));
        let mut child = std::process::Command::new(CDE)
            .args([Path::new("finalize"), &bft, Path::new("-o"), &out, Path::new("--index-map"), &map])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(5 + 7 * i));
        let _ = child.kill();
        let _ = child.wait();
        if map.exists() {
            assert!(out.exists(), "run {i}: a map without its stream");
        }
    }
}

/// Item 5: an output that exists and is not a regular file is refused (a FIFO, a directory, a link
/// to a character device), and left as it was.
#[test]
fn special_files_are_not_replaced() {
    let dir = TempDir::new("special");
    let (obj, bft) = fixture(&dir);
    let fifo = dir.path("fifo");
    let ok = std::process::Command::new("mkfifo").arg(&fifo).status().map(|s| s.success()).unwrap_or(false);
    let null_link = dir.path("null.bft");
    std::os::unix::fs::symlink("/dev/null", &null_link).unwrap();
    let subdir = dir.path("d.bft");
    fs::create_dir(&subdir).unwrap();
    let mut outs = vec![(null_link.clone(), "a character device"), (subdir.clone(), "a directory")];
    if ok {
        outs.push((fifo.clone(), "a FIFO"));
    } else {
        eprintln!("note: mkfifo unavailable, FIFO case skipped");
    }
    for (out, kind) in &outs {
        assert_one_line_error(&cde(&[&"compress", &obj, &"-o", out]), out, kind);
        assert_one_line_error(&cde(&[&"render", &bft, &"-o", out]), out, kind);
    }
    assert!(fs::symlink_metadata(&null_link).unwrap().file_type().is_symlink());
    assert!(subdir.is_dir());
}

/// Item 6: a write removes the temporaries that dead processes left next to the same output, and
/// keeps those of live ones.
#[test]
fn stale_temporaries_of_dead_processes_are_removed() {
    let dir = TempDir::new("stale");
    let (obj, _) = fixture(&dir);
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = dir.path(&format!(".c.bft.tmp-{dead}-0"));
    let stale_bak = dir.path(&format!(".c.bft.bak-{dead}-3"));
    let live = dir.path(&format!(".c.bft.tmp-{}-0", std::process::id()));
    let unrelated = dir.path(&format!(".other.bft.tmp-{dead}-0"));
    for p in [&stale, &stale_bak, &live, &unrelated] {
        fs::write(p, b"partial").unwrap();
    }
    assert_ok(&cde(&[&"compress", &obj, &"-o", &dir.path("c.bft")]));
    assert!(!stale.exists() && !stale_bak.exists(), "stale temporaries kept: {:?}", dir.entries());
    assert!(live.exists() && unrelated.exists());
}

/// Item 8 at the CLI: a mesh without faces is an error unless --allow-empty.
#[test]
fn empty_meshes_need_allow_empty() {
    let dir = TempDir::new("empty");
    let obj = dir.path("e.obj");
    fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
    let out = dir.path("e.bft");
    assert_one_line_error(&cde(&[&"compress", &obj, &"-o", &out]), &obj, "--allow-empty");
    assert!(!out.exists());
    assert_ok(&cde(&[&"compress", &obj, &"-o", &out, &"--allow-empty"]));
}

/// Item 9: random bytes and empty files are rejected by both decoders: verify says so and fails,
/// unless --expect-error names the code; a FAIL is one line on stderr and nothing on stdout.
#[test]
fn verify_verdicts_on_rejected_streams() {
    let dir = TempDir::new("verdict");
    let (_, bft) = fixture(&dir);
    let empty = dir.path("empty.bft");
    fs::write(&empty, b"").unwrap();
    let mut seed = 0x1234_5678_9abc_def0u64;
    let random = dir.path("random.bft");
    let bytes: Vec<u8> = (0..4096)
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed as u8
        })
        .collect();
    fs::write(&random, &bytes).unwrap();
    for f in [&empty, &random] {
        let line = assert_one_line_error(&cde(&[&"verify", f]), f, "both reject: ");
        assert!(line.contains("header_invalid at cycle"), "{line}");
        let o = cde(&[&"verify", f, &"--expect-error", &"header_invalid"]);
        assert_ok(&o);
        assert!(stdout(&o).contains("PASS: both reject as expected: header_invalid"), "{}", stdout(&o));
        assert_one_line_error(&cde(&[&"verify", f, &"--expect-error", &"integrity"]), f, "expected error integrity");
    }
    // A stream whose CRC is wrong: both reject with the integrity code.
    let crc = dir.path("crc.bft");
    let mut b = fs::read(&bft).unwrap();
    let n = b.len();
    b[n - 1] ^= 0x55;
    fs::write(&crc, &b).unwrap();
    assert_one_line_error(&cde(&[&"verify", &crc]), &crc, "both reject: integrity check failed");
    assert_ok(&cde(&[&"verify", &crc, &"--expect-error", &"integrity"]));
    // A good stream with an expected error fails; a bad code name is a usage error of its own.
    assert_one_line_error(&cde(&[&"verify", &bft, &"--expect-error", &"integrity"]), &bft, "both decoders accept");
    let o = cde(&[&"verify", &bft, &"--expect-error", &"nonsense"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("not an error code"), "{}", stderr(&o));
    // JSON: the verdict and the rejection.
    let o = cde(&[&"verify", &random, &"--json"]);
    assert_eq!(o.status.code(), Some(1));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["pass"], Value::Bool(false));
    assert_eq!(v["both_reject"], Value::Bool(true));
    // A mismatch: one line on stderr, nothing on stdout; --verbose adds the details on stdout.
    let o = cde(&[&"verify", &bft, &"--seed", &"3", &"--inject-golden-fault", &"10"]);
    let line = assert_one_line_error(&o, &bft, "FAIL (seed 3): Triangle #10 at cycle");
    assert!(line.contains("expected ") && line.contains("got "), "{line}");
    let o = cde(&[&"verify", &bft, &"--seed", &"3", &"--inject-golden-fault", &"10", &"--verbose"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("replay: cde verify") && stdout(&o).contains("--seed 3"), "{}", stdout(&o));
    assert_eq!(stderr(&o).lines().count(), 1);
}

/// Item 9: sim's failure is one line on stderr, the table only with --verbose or --json.
#[test]
fn sim_failures_are_one_line_on_stderr() {
    let dir = TempDir::new("simfail");
    let (_, bft) = fixture(&dir);
    let crc = dir.path("crc.bft");
    let mut b = fs::read(&bft).unwrap();
    let n = b.len();
    b[n - 1] ^= 0x55;
    fs::write(&crc, &b).unwrap();
    assert_one_line_error(&cde(&[&"sim", &crc]), &crc, "the hardware stops: error integrity");
    let o = cde(&[&"sim", &crc, &"--verbose"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("cycles"), "{}", stdout(&o));
    let o = cde(&[&"sim", &crc, &"--json"]);
    assert_eq!(o.status.code(), Some(1));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["error"]["code"], "integrity");
}

/// Item 9: error messages are one readable line under 200 characters, without Rust debug text, on
/// inputs that used to print a 1,210-character line or debug structures.
#[test]
fn error_messages_are_short_and_readable() {
    let dir = TempDir::new("messages");
    let (_, bft) = fixture(&dir);
    let script = dir.path("far.ron");
    fs::write(&script, "[ MoveVertex(v: 0, to: (1e308, -1e308, 1e300)) ]").unwrap();
    let out = dir.path("o.bft");
    assert_one_line_error(&cde(&[&"edit", &bft, &"--script", &script, &"-o", &out]), &script, "outside");
    let bad_ron = dir.path("bad.ron");
    fs::write(&bad_ron, "[ DeleteVertex(v: ").unwrap();
    assert_one_line_error(&cde(&[&"edit", &bft, &"--script", &bad_ron, &"-o", &out]), &bad_ron, "");
    assert_one_line_error(&cde(&[&"sim", &bft, &"--config", &bad_ron]), &bad_ron, "");
    // A stream the golden decoder rejects at a command: vectors names the reason in words.
    let cut = dir.path("cut.bft");
    let mut b = fs::read(&bft).unwrap();
    b[100] ^= 0xff;
    let n = b.len();
    let crc = sw::format::stream_crc(&b[..n - 4]);
    b[n - 4..].copy_from_slice(&crc.to_le_bytes());
    fs::write(&cut, &b).unwrap();
    let o = cde(&[&"vectors", &cut, &"-o", &dir.path("vec")]);
    if !o.status.success() {
        assert_one_line_error(&o, &cut, "");
    }
    let junk = dir.path("junk.bft");
    fs::write(&junk, [0xffu8; 50]).unwrap();
    assert_one_line_error(&cde(&[&"vectors", &junk, &"-o", &dir.path("vec2")]), &junk, "");
    assert!(!out.exists());
}

/// Item 10: --max-cycles ends a run as an error; the JSON says so.
#[test]
fn max_cycles_ends_a_run() {
    let dir = TempDir::new("maxcycles");
    let (_, bft) = fixture(&dir);
    assert_one_line_error(&cde(&[&"sim", &bft, &"--max-cycles", &"100"]), &bft, "stopped at --max-cycles 100");
    let o = cde(&[&"sim", &bft, &"--max-cycles", &"100", &"--json"]);
    assert_eq!(o.status.code(), Some(1));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["cycles"], 100);
    assert_eq!(v["stopped_at_max_cycles"], Value::Bool(true));
    let vcd = dir.path("w.vcd");
    assert_one_line_error(
        &cde(&[&"sim", &bft, &"--max-cycles", &"50", &"--vcd", &vcd]),
        &bft,
        "stopped at --max-cycles 50",
    );
    assert_one_line_error(&cde(&[&"verify", &bft, &"--max-cycles", &"100"]), &bft, "stopped at --max-cycles 100");
    // A limit the run does not reach changes nothing.
    let o = cde(&[&"sim", &bft, &"--json", &"--max-cycles", &"100000000"]);
    assert_ok(&o);
    let mut full: Value = serde_json::from_str(&stdout(&cde(&[&"sim", &bft, &"--json"]))).unwrap();
    let mut lim: Value = serde_json::from_str(&stdout(&o)).unwrap();
    // (the wall-clock keys differ from run to run)
    for v in [&mut full, &mut lim] {
        let m = v.as_object_mut().unwrap();
        assert!(m.remove("sim_seconds").is_some() && m.remove("sim_cycles_per_s").is_some());
    }
    assert_eq!(full, lim);
}
