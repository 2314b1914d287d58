//! Building a Verilog design into a shared library the harness loads: Verilator 5 turns it into C++,
//! the system C++ compiler builds that with Verilator's runtime and `shim.cpp` (a small C ABI), and
//! the result is cached by a hash of everything that went into it.
//!
//! Why not a crate: `marlin` (the Rust-native Verilator harness) wants Verilator >= 5.025 and does not
//! build its library with the 5.006 that Debian (and so CI) installs; and `cde cosim --bug N` or
//! `--hdl DIR` build a design chosen at run time, which a `build.rs` cannot. So this module runs the
//! tools itself, and `libloading` loads the result.

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::process::Command;
use thiserror::Error;

/// The C ABI shim, compiled into every build.
const SHIM: &str = include_str!("shim.cpp");

/// What to build.
#[derive(Clone, Debug)]
pub struct BuildSpec {
    /// Directory of the design's `.v` / `.sv` / `.vh` files (all `.v` and `.sv` files are read,
    /// except `*_tb.v`).
    pub hdl_dir: PathBuf,
    /// The top module's name.
    pub top: String,
    /// The parameter header's text (written as `cde_cfg.vh` ahead of `hdl_dir` on the include path).
    pub cfg_header: String,
    /// Verilog defines (`+define+NAME=VALUE`), e.g. a bug of the zoo.
    pub defines: Vec<(String, String)>,
    /// Build with VCD tracing (`--trace`).
    pub trace: bool,
    /// Make every signal public (`--public-flat-rw`) so that probes can be read by name; without it
    /// only the ports listed in `ports` are reachable (through a generated table), and Verilator
    /// optimises freely: the build for speed measurements.
    pub public: bool,
    /// The top's ports reachable without `public` (their names).
    pub ports: Vec<String>,
    /// Compile the design's C++ at [`QUICK_CXX_OPT`] instead of [`CXX_OPT`]: builds in about 80% of
    /// the time, simulates at about 60% of the speed (for short runs such as the bug zoo's).
    pub quick: bool,
    /// Where builds are cached.
    pub cache_dir: PathBuf,
}

/// A build that failed: which tool, and the end of its output.
#[derive(Debug, Error)]
pub enum BuildError {
    #[error("cannot run {tool}: {reason} (install Verilator 5 and a C++ compiler: apt-get install verilator g++)")]
    Missing { tool: String, reason: String },
    #[error("{tool} failed on the design in {dir}: {tail}")]
    Failed { tool: String, dir: String, tail: String },
    #[error("cannot read the design in {dir}: {reason}")]
    Design { dir: String, reason: String },
    #[error("cannot write the build cache {dir}: {reason}")]
    Cache { dir: String, reason: String },
}

/// The default cache: `$CDE_RTL_CACHE`, else `$XDG_CACHE_HOME/cde/rtl`, else `~/.cache/cde/rtl`,
/// else the system temporary directory.
pub fn default_cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CDE_RTL_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("cde/rtl");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache/cde/rtl");
    }
    std::env::temp_dir().join("cde-rtl")
}

/// The reference RTL's directory in this source tree (`rtl_model/hdl`), or `$CDE_HDL`.
pub fn default_hdl_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CDE_HDL") {
        return PathBuf::from(d);
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../rtl_model/hdl")
}

fn design_files(dir: &Path) -> Result<Vec<PathBuf>, BuildError> {
    let err = |e: std::io::Error| BuildError::Design { dir: dir.display().to_string(), reason: e.to_string() };
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).map_err(err)? {
        let p = e.map_err(err)?.path();
        let name = p.file_name().and_then(|s| s.to_str()).unwrap_or("").to_string();
        let ext = p.extension().and_then(|s| s.to_str()).unwrap_or("");
        if matches!(ext, "v" | "sv" | "vh" | "svh") && !name.ends_with("_tb.v") {
            v.push(p);
        }
    }
    v.sort();
    if !v.iter().any(|p| matches!(p.extension().and_then(|s| s.to_str()), Some("v" | "sv"))) {
        return Err(BuildError::Design { dir: dir.display().to_string(), reason: "no .v or .sv file".into() });
    }
    Ok(v)
}

fn tool_output(cmd: &mut Command, tool: &str, dir: &Path) -> Result<(), BuildError> {
    let out = cmd.output().map_err(|e| BuildError::Missing { tool: tool.into(), reason: e.to_string() })?;
    if out.status.success() {
        return Ok(());
    }
    let text = format!("{}{}", String::from_utf8_lossy(&out.stderr), String::from_utf8_lossy(&out.stdout));
    // The first error lines say most; keep the message one line.
    let lines: Vec<&str> =
        text.lines().filter(|l| l.contains("Error") || l.contains("error")).take(3).collect::<Vec<_>>();
    let tail =
        if lines.is_empty() { text.lines().rev().take(3).collect::<Vec<_>>().join(" | ") } else { lines.join(" | ") };
    Err(BuildError::Failed { tool: tool.into(), dir: dir.display().to_string(), tail })
}

/// Verilator's include directory (`verilator --getenv VERILATOR_ROOT`/include).
fn verilator_root() -> Result<PathBuf, BuildError> {
    let out = Command::new("verilator")
        .args(["--getenv", "VERILATOR_ROOT"])
        .output()
        .map_err(|e| BuildError::Missing { tool: "verilator".into(), reason: e.to_string() })?;
    let root = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if root.is_empty() {
        return Err(BuildError::Missing { tool: "verilator".into(), reason: "no VERILATOR_ROOT".into() });
    }
    Ok(PathBuf::from(root))
}

/// `verilator --version`, part of the cache key.
pub fn verilator_version() -> Result<String, BuildError> {
    let out = Command::new("verilator")
        .arg("--version")
        .output()
        .map_err(|e| BuildError::Missing { tool: "verilator".into(), reason: e.to_string() })?;
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn cxx() -> String {
    std::env::var("CXX").unwrap_or_else(|_| "c++".into())
}

/// The C++ optimisation of a design's build. Verilator's wide signals (the 896-bit header register,
/// the vertex unpacker's 512-bit window) are `VlWide` arrays whose every word access is a call to a
/// one-line member function unless it is inlined: at `-O0` or plain `-O1` that call was 50% of a
/// lock-step run, which went at about 4,500 cycles/s (bun_zipper, `cde cosim`). Measured on this
/// 2-core host, build (with the Verilator runtime) and lock-step speed: `-O1` 18 s, 4,600 cycles/s;
/// `-O1 -finline-small-functions` 21 s, 66,000 cycles/s; `-O2` 27 s, 115,000 cycles/s.
pub const CXX_OPT: &str = "-O2";

/// The C++ optimisation of a quick build ([`BuildSpec::quick`]).
pub const QUICK_CXX_OPT: &str = "-O1 -finline-small-functions";

fn cxx_opt(quick: bool) -> &'static str {
    if quick {
        QUICK_CXX_OPT
    } else {
        CXX_OPT
    }
}

/// At most [`MAX_BUILDS`] builds at a time in a process, and one per design: parallel callers (tests)
/// that want the same design wait for its build and find it in the cache instead of building it
/// twice. Two at a time keep both cores busy: a build spends its first seconds in Verilator alone (one
/// core) and its last in the two largest C++ files.
struct BuildSlots {
    /// Builds running, and each design's lock by its cache path.
    running: std::sync::Mutex<(usize, DesignLocks)>,
    freed: std::sync::Condvar,
}

type DesignLocks = std::collections::BTreeMap<String, std::sync::Arc<std::sync::Mutex<()>>>;

const MAX_BUILDS: usize = 2;

static SLOTS: BuildSlots = BuildSlots {
    running: std::sync::Mutex::new((0, std::collections::BTreeMap::new())),
    freed: std::sync::Condvar::new(),
};

/// A held build slot; dropping it frees the slot.
struct Slot;

impl Drop for Slot {
    fn drop(&mut self) {
        let mut g = SLOTS.running.lock().unwrap_or_else(|e| e.into_inner());
        g.0 -= 1;
        SLOTS.freed.notify_all();
    }
}

/// The lock of the design whose cache key is `key` (held while it is looked up and built).
fn design_lock(key: &str) -> std::sync::Arc<std::sync::Mutex<()>> {
    let mut g = SLOTS.running.lock().unwrap_or_else(|e| e.into_inner());
    g.1.entry(key.to_string()).or_default().clone()
}

/// Waits for a free build slot.
fn build_slot() -> Slot {
    let mut g = SLOTS.running.lock().unwrap_or_else(|e| e.into_inner());
    while g.0 >= MAX_BUILDS {
        g = SLOTS.freed.wait(g).unwrap_or_else(|e| e.into_inner());
    }
    g.0 += 1;
    Slot
}

/// Builds (or finds in the cache) the shared library of `spec`; returns its path.
pub fn build(spec: &BuildSpec) -> Result<PathBuf, BuildError> {
    let files = design_files(&spec.hdl_dir)?;
    let version = verilator_version()?;
    let mut h = DefaultHasher::new();
    for f in &files {
        f.file_name().hash(&mut h);
        std::fs::read(f)
            .map_err(|e| BuildError::Design { dir: spec.hdl_dir.display().to_string(), reason: e.to_string() })?
            .hash(&mut h);
    }
    (
        &spec.top,
        &spec.cfg_header,
        &spec.defines,
        spec.trace,
        spec.quick,
        cxx_opt(spec.quick),
        spec.public,
        &spec.ports,
        SHIM,
        &version,
        cxx(),
    )
        .hash(&mut h);
    let key = format!("{}-{:016x}", spec.top, h.finish());
    let done = spec.cache_dir.join(&key);
    let lib = done.join("libcde_rtl.so");
    let this_design = design_lock(&format!("{}/{key}", spec.cache_dir.display()));
    let _this_design = this_design.lock().unwrap_or_else(|e| e.into_inner());
    if lib.is_file() {
        return Ok(lib);
    }
    let _slot = build_slot();
    let cache_err =
        |e: std::io::Error| BuildError::Cache { dir: spec.cache_dir.display().to_string(), reason: e.to_string() };
    std::fs::create_dir_all(&spec.cache_dir).map_err(cache_err)?;
    // Build in a private directory, then rename it into place: concurrent builds of the same key
    // (parallel tests) each finish their own and the first rename wins.
    let work = spec.cache_dir.join(format!(".{key}.{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(work.join("inc")).map_err(cache_err)?;
    std::fs::write(work.join("inc/cde_cfg.vh"), &spec.cfg_header).map_err(cache_err)?;
    std::fs::write(work.join("shim.cpp"), SHIM).map_err(cache_err)?;
    std::fs::write(work.join("ports.inc"), ports_table(spec)).map_err(cache_err)?;
    let result = build_in(spec, &files, &work);
    if let Err(e) = result {
        let _ = std::fs::remove_dir_all(&work);
        return Err(e);
    }
    match std::fs::rename(&work, &done) {
        Ok(()) => {}
        Err(_) if lib.is_file() => {
            let _ = std::fs::remove_dir_all(&work);
        }
        Err(e) => return Err(cache_err(e)),
    }
    Ok(lib)
}

fn build_in(spec: &BuildSpec, files: &[PathBuf], work: &Path) -> Result<(), BuildError> {
    let obj = work.join("obj");
    let mut v = Command::new("verilator");
    v.args(["--cc", "-O3", "--x-assign", "0", "--x-initial", "0", "--prefix", "Vtop"])
        .arg("--top-module")
        .arg(&spec.top)
        .arg("-Mdir")
        .arg(&obj)
        .arg(format!("-I{}", work.join("inc").display()))
        .arg(format!("-I{}", spec.hdl_dir.display()))
        .arg("-Wno-fatal")
        .arg("-Wno-lint")
        .arg("-Wno-style");
    if spec.trace {
        v.arg("--trace");
    }
    if spec.public {
        v.arg("--public-flat-rw");
    }
    for (k, val) in &spec.defines {
        if val.is_empty() {
            v.arg(format!("+define+{k}"));
        } else {
            v.arg(format!("+define+{k}={val}"));
        }
    }
    for f in files.iter().filter(|p| matches!(p.extension().and_then(|s| s.to_str()), Some("v" | "sv"))) {
        v.arg(f);
    }
    tool_output(&mut v, "verilator", &spec.hdl_dir)?;
    let root = verilator_root()?;
    let inc = root.join("include");
    let mut sources: Vec<PathBuf> = std::fs::read_dir(&obj)
        .map_err(|e| BuildError::Cache { dir: obj.display().to_string(), reason: e.to_string() })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|s| s.to_str()) == Some("cpp"))
        .collect();
    sources.sort();
    sources.push(work.join("shim.cpp"));
    let opt = cxx_opt(spec.quick);
    let objects: Vec<PathBuf> = sources.iter().enumerate().map(|(i, _)| obj.join(format!("o{i}.o"))).collect();
    compile_all(
        &sources,
        &objects,
        &[obj.clone(), work.to_path_buf(), inc.clone(), inc.join("vltstd")],
        opt,
        spec.trace,
        &spec.hdl_dir,
    )?;
    let mut all = objects;
    all.extend(runtime_objects(spec, &inc)?);
    let mut l = Command::new(cxx());
    l.args(["-shared", "-o"]).arg(work.join("libcde_rtl.so")).args(&all).arg("-lpthread");
    tool_output(&mut l, "the linker", &spec.hdl_dir)
}

/// The C++ table of the ports reachable without public signals: `PORT(name)` lines for shim.cpp
/// (none in a public build, where every signal is in the symbol table).
fn ports_table(spec: &BuildSpec) -> String {
    let mut s = String::from("// generated by cde: the top's ports the harness reaches directly\n");
    if !spec.public {
        for p in &spec.ports {
            s.push_str(&format!("PORT({p})\n"));
        }
    }
    s
}

/// Compiles `sources` into `objects`, as many at a time as there are cores (up to 4).
fn compile_all(
    sources: &[PathBuf],
    objects: &[PathBuf],
    includes: &[PathBuf],
    opt: &str,
    trace: bool,
    dir: &Path,
) -> Result<(), BuildError> {
    let jobs = std::thread::available_parallelism().map_or(2, |n| n.get()).clamp(1, 4);
    let chunks: Vec<Vec<usize>> = (0..jobs).map(|j| (j..sources.len()).step_by(jobs).collect()).collect();
    let results: Vec<Result<(), BuildError>> = std::thread::scope(|s| {
        let hs: Vec<_> = chunks
            .iter()
            .map(|idx| {
                s.spawn(move || {
                    for &i in idx {
                        let mut c = Command::new(cxx());
                        c.args(["-std=c++17", "-fPIC", "-w", "-c"]);
                        c.args(opt.split_whitespace());
                        for d in includes {
                            c.arg(format!("-I{}", d.display()));
                        }
                        if trace {
                            c.arg("-DVM_TRACE=1").arg("-DCDE_TRACE=1");
                        }
                        c.arg(&sources[i]).arg("-o").arg(&objects[i]);
                        tool_output(&mut c, "the C++ compiler", dir)?;
                    }
                    Ok(())
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap_or(Ok(()))).collect()
    });
    results.into_iter().collect()
}

/// Verilator's runtime (`verilated.cpp`, its threads and VCD parts) compiled once per Verilator
/// version, compiler and trace setting, and shared by every design's build.
fn runtime_objects(spec: &BuildSpec, inc: &Path) -> Result<Vec<PathBuf>, BuildError> {
    let mut names = vec!["verilated", "verilated_threads"];
    if spec.trace {
        names.push("verilated_vcd_c");
    }
    let mut h = DefaultHasher::new();
    (verilator_version()?, cxx(), spec.trace, inc).hash(&mut h);
    let dir = spec.cache_dir.join(format!("runtime-{:016x}", h.finish()));
    let objects: Vec<PathBuf> = names.iter().map(|n| dir.join(format!("{n}.o"))).collect();
    if objects.iter().all(|o| o.is_file()) {
        return Ok(objects);
    }
    let cache_err = |e: std::io::Error| BuildError::Cache { dir: dir.display().to_string(), reason: e.to_string() };
    let work = spec.cache_dir.join(format!(".runtime.{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).map_err(cache_err)?;
    let sources: Vec<PathBuf> = names.iter().map(|n| inc.join(format!("{n}.cpp"))).collect();
    let tmp: Vec<PathBuf> = names.iter().map(|n| work.join(format!("{n}.o"))).collect();
    compile_all(&sources, &tmp, &[inc.to_path_buf(), inc.join("vltstd")], "-O2", spec.trace, &spec.hdl_dir)?;
    if std::fs::rename(&work, &dir).is_err() {
        // Another build got there first.
        let _ = std::fs::remove_dir_all(&work);
    }
    if objects.iter().all(|o| o.is_file()) {
        Ok(objects)
    } else {
        Err(BuildError::Cache { dir: dir.display().to_string(), reason: "the runtime objects are missing".into() })
    }
}
