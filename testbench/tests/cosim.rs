//! The reference RTL (rtl_model/hdl) against the cycle model, cycle by cycle (docs/cosim.md): it
//! lints clean, compiles under Icarus, and `cde cosim` finds no divergence on the regression cases,
//! on real meshes plain and edited, and on soak runs; every bug of the zoo is caught.
//!
//! Needs Verilator 5 and a C++ compiler (and Icarus for its test). Under `CI=true` a missing tool is
//! a failure; elsewhere the tests skip with a printed reason. `CDE_COSIM_FULL=1` runs every mesh of
//! the corpus under every configuration (the acceptance run recorded in docs/results-recorded.md)
//! instead of the representative part.

use std::path::{Path, PathBuf};
use std::process::Command;
use testbench::cosim::{self, bugs, workloads, CosimOptions, DesignSpec, Pool};

fn have(tool: &str, arg: &str) -> bool {
    Command::new(tool).arg(arg).output().is_ok_and(|o| o.status.success())
}

/// The tools are there, or the test skips (a failure under CI).
fn tools_or_skip(test: &str, tools: &[(&str, &str)]) -> bool {
    for &(t, arg) in tools {
        if !have(t, arg) {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("{test}: {t} is not installed (CI installs it: .ci/run)");
            }
            eprintln!("skipping {test}: {t} is not installed (apt-get install verilator iverilog g++)");
            return false;
        }
    }
    true
}

const VERILATOR: (&str, &str) = ("verilator", "--version");
const CXX: (&str, &str) = ("c++", "--version");

fn spec() -> DesignSpec {
    DesignSpec { cache_dir: PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("rtl-cache"), ..Default::default() }
}

fn hdl() -> PathBuf {
    cosim::verilate::default_hdl_dir()
}

fn configs() -> Vec<(String, rtl_model::Config)> {
    workloads::configs(&workloads::traces_dir().join("configs")).unwrap()
}

fn verilog_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(hdl())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "v"))
        .collect();
    v.sort();
    v
}

fn header_dir(tag: &str, cfg: &rtl_model::Config) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cfg-{tag}"));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("cde_cfg.vh"), testbench::hdl_params::header(cfg, tag)).unwrap();
    d
}

#[test]
fn rtl_lints_clean_with_verilator_for_every_config() {
    if !tools_or_skip("rtl_lints_clean_with_verilator_for_every_config", &[VERILATOR]) {
        return;
    }
    for (name, cfg) in configs() {
        let inc = header_dir(&name, &cfg);
        let out = Command::new("verilator")
            .args(["--lint-only", "-Wall", "--top-module", "cde_decoder"])
            .arg(format!("-I{}", inc.display()))
            .arg(format!("-I{}", hdl().display()))
            .args(verilog_files())
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success() && text.trim().is_empty(), "verilator -Wall on {name}:\n{text}");
    }
}

#[test]
fn rtl_compiles_under_icarus() {
    if !tools_or_skip("rtl_compiles_under_icarus", &[("iverilog", "-V")]) {
        return;
    }
    for (name, cfg) in configs() {
        let inc = header_dir(&format!("icarus-{name}"), &cfg);
        let out = Command::new("iverilog")
            .args(["-g2005", "-s", "cde_decoder", "-o", "/dev/null"])
            .arg(format!("-I{}", inc.display()))
            .arg(format!("-I{}", hdl().display()))
            .args(verilog_files())
            .output()
            .unwrap();
        let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "iverilog on {name}:\n{text}");
    }
}

/// Runs every workload; panics with every divergence found.
fn run_all(pool: &mut Pool, ws: &[workloads::Workload]) -> u64 {
    let mut bad = Vec::new();
    let mut cycles = 0;
    for w in ws {
        let r = pool.run(w, &CosimOptions::default()).unwrap();
        assert!(r.probes_missing.is_empty(), "the reference RTL lacks probes: {:?}", r.probes_missing);
        cycles += r.cycles;
        if let Some(d) = &r.first_divergence {
            bad.push(format!("{} ({}, {:?}): {d}", w.name, w.config_name, w.stimulus));
        }
    }
    assert!(bad.is_empty(), "{} of {} runs diverged:\n{}", bad.len(), ws.len(), bad.join("\n"));
    cycles
}

#[test]
fn cosim_every_regression_case() {
    if !tools_or_skip("cosim_every_regression_case", &[VERILATOR, CXX]) {
        return;
    }
    let t = workloads::traces_dir();
    let ws = workloads::case_workloads(&t.join("cases"), &t.join("configs")).unwrap();
    assert!(ws.len() >= 20);
    let cycles = run_all(&mut Pool::new(spec()), &ws);
    eprintln!("{} regression cases, {cycles} cycles in lock-step, 0 divergences", ws.len());
}

#[test]
fn cosim_meshes_plain_and_edited() {
    if !tools_or_skip("cosim_meshes_plain_and_edited", &[VERILATOR, CXX]) {
        return;
    }
    let Some(files) = sw::corpus::meshes_or_skip("cosim_meshes_plain_and_edited") else { return };
    let full = std::env::var("CDE_COSIM_FULL").is_ok_and(|v| v == "1");
    let all = configs();
    let mut ws = Vec::new();
    for (i, f) in files.iter().enumerate() {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        // The representative part: the paper's bunny on every configuration, the small meshes of the
        // corpus (edge cases, the smaller awkward ones) on two; everything with CDE_COSIM_FULL=1.
        // The bunny runs both format versions, each small mesh one of them (alternating).
        let (pick, both): (Vec<(String, rtl_model::Config)>, bool) = if full || name.starts_with("bun_zipper") {
            (all.clone(), true)
        } else if std::fs::metadata(f).map(|m| m.len()).unwrap_or(u64::MAX) < 200_000 && !name.starts_with("dragon") {
            (
                all.iter().filter(|(n, _)| (i % 2 == 0) == (n == "default" || n == "narrow_bus")).cloned().collect(),
                false,
            )
        } else {
            continue;
        };
        let v2 = (i / 2) % 2 == 1;
        ws.extend(
            workloads::mesh_workloads(f, i as u64, &pick)
                .unwrap()
                .into_iter()
                .filter(|w| both || w.name.contains(" v2 on ") == v2),
        );
    }
    let cycles = run_all(&mut Pool::new(spec()), &ws);
    eprintln!("{} mesh runs (full: {full}), {cycles} cycles in lock-step, 0 divergences", ws.len());
}

#[test]
fn cosim_soak_runs() {
    if !tools_or_skip("cosim_soak_runs", &[VERILATOR, CXX]) {
        return;
    }
    // Two random configurations (two builds); soak streams on both.
    let pool_cfgs: Vec<rtl_model::Config> =
        (0..2).map(|k| testbench::stimulus::random_config(0xc051_0000 + k, 256)).collect();
    let mut ws = Vec::new();
    for s in 0..40u64 {
        let mut w = workloads::soak_workload(1000 + s).unwrap();
        w.config = pool_cfgs[(s % 2) as usize].clone();
        ws.push(w);
    }
    // Short runs: quick builds (unoptimised C++) cost less than they slow down.
    let cycles = run_all(&mut Pool::new(DesignSpec { quick: true, ..spec() }), &ws);
    eprintln!("{} soak runs, {cycles} cycles in lock-step, 0 divergences", ws.len());
}

/// The streams the bug zoo runs on, in order, until a bug is caught: the bunny's plain version 1 stream
/// on default.ron with random back-pressure (most bugs show within a few hundred cycles), the regression
/// cases (those on default.ron first, then by configuration; shortest stream first in each), then the
/// bunny's other streams (edited, and both in version 2: override records).
fn zoo_workloads() -> Vec<workloads::Workload> {
    let t = workloads::traces_dir();
    let cases = workloads::case_workloads(&t.join("cases"), &t.join("configs")).unwrap();
    let cfgs: Vec<(String, rtl_model::Config)> = configs().into_iter().filter(|(n, _)| n == "default").collect();
    let Ok(p) = sw::corpus::mesh_path("paper/bun_zipper.ply.gz") else { return cases };
    let mut bunny = workloads::mesh_workloads(&p, 3, &cfgs).unwrap().into_iter();
    let mut ws: Vec<workloads::Workload> = bunny.next().into_iter().collect();
    // The cases on default.ron first (the design the bunny's run built already), each group shortest
    // first: a bug that only a case shows runs through fewer cycles, and fewer builds, before it.
    let mut cases = cases;
    cases.sort_by_key(|w| (w.config_name != "default", w.config_name.clone(), w.stream.len()));
    ws.extend(cases);
    ws.extend(bunny);
    ws
}

#[test]
fn cosim_bug_zoo_every_bug_is_caught() {
    if !tools_or_skip("cosim_bug_zoo_every_bug_is_caught", &[VERILATOR, CXX]) {
        return;
    }
    assert!(bugs::BUGS.len() >= 12);
    let ws = zoo_workloads();
    let mut missed = Vec::new();
    for b in bugs::BUGS {
        let t = std::time::Instant::now();
        let mut pool = Pool::new(DesignSpec { bug: Some(b.number), quick: true, ..spec() });
        let caught = ws.iter().find_map(|w| {
            let r = pool.run(w, &CosimOptions::default()).unwrap();
            r.first_divergence.map(|d| (w.name.clone(), d))
        });
        let secs = t.elapsed().as_secs_f64();
        match caught {
            Some((w, d)) => {
                eprintln!("bug {:>2} ({}): caught on {w} at {d} ({secs:.1} s with the build)", b.number, b.module)
            }
            None => missed.push(b.number),
        }
    }
    assert!(missed.is_empty(), "bugs not caught: {missed:?}");
}

#[test]
fn cde_cosim_json_keys_and_list_bugs() {
    if !tools_or_skip("cde_cosim_json_keys_and_list_bugs", &[VERILATOR, CXX]) {
        return;
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cosim-cli");
    std::fs::create_dir_all(&dir).unwrap();
    let stream = dir.join("torus.bft");
    let mesh = sw::generate::by_name("torus", 8, 1).unwrap();
    std::fs::write(&stream, sw::compress(&mesh, &Default::default()).unwrap().bytes).unwrap();
    let cde = env!("CARGO_BIN_EXE_cde");
    let cache = spec().cache_dir;
    let out = Command::new(cde)
        .env("CDE_RTL_CACHE", &cache)
        .arg("cosim")
        .arg(&stream)
        .args(["--seed", "5", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["cycles", "divergences", "first_divergence", "rtl_cycles_per_s", "model_cycles_per_s"] {
        assert!(v.get(k).is_some(), "no key {k} in {v}");
    }
    assert_eq!(v["divergences"], 0);
    assert!(v["cycles"].as_u64().unwrap() > 100);
    let out = Command::new(cde).args(["cosim", "--list-bugs"]).output().unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), bugs::BUGS.len());
    // A bug: exit 1, the JSON names the first divergence, and --vcd-on-fail writes the waveforms.
    let waves = dir.join("waves");
    let _ = std::fs::remove_dir_all(&waves);
    let out = Command::new(cde)
        .env("CDE_RTL_CACHE", &cache)
        .arg("cosim")
        .arg(&stream)
        .args(["--seed", "5", "--json", "--bug", "4", "--vcd-on-fail"])
        .arg(&waves)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["divergences"], 1);
    for k in ["cycle", "signal", "rtl", "model"] {
        assert!(v["first_divergence"].get(k).is_some(), "no first_divergence.{k} in {v}");
    }
    for f in ["model.vcd", "rtl.vcd", "cosim.vcd", "cosim.gtkw"] {
        assert!(Path::new(&waves.join(f)).is_file(), "{f} not written");
    }
    let vcd = std::fs::read_to_string(waves.join("cosim.vcd")).unwrap();
    assert!(vcd.contains("$scope module rtl") && vcd.contains("$scope module model"));
}
