//! Helpers shared by the end-to-end tests that run the `cde` binary.
#![allow(dead_code)]

pub mod waves;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const CDE: &str = env!("CARGO_BIN_EXE_cde");

/// A fresh directory under the system temp dir, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        use std::sync::atomic::{AtomicU64, Ordering};
        static N: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos();
        let dir = std::env::temp_dir().join(format!(
            "cde-t-{tag}-{}-{nanos}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    /// Names in the directory, sorted (temporaries start with a dot and show up here).
    pub fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(&self.0).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

pub fn cde(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    Command::new(CDE).args(args.iter().map(|a| a.as_ref())).output().expect("run cde")
}

/// Runs `cde` with its address space capped at `mib` MiB (`ulimit -v`), so an unbounded read
/// aborts instead of filling the machine.
pub fn cde_capped(mib: u64, args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {} && exec \"$0\" \"$@\"", mib * 1024))
        .arg(CDE)
        .args(args.iter().map(|a| a.as_ref()))
        .output()
        .expect("run cde under sh")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
pub fn assert_ok(o: &Output) {
    assert!(o.status.success(), "cde failed: {:?}\nstdout:\n{}\nstderr:\n{}", o.status, stdout(o), stderr(o));
}

/// Exit code 1, nothing on stdout, and one readable stderr line under 200 characters that starts
/// with `cde:`, names `file` and contains `want`; returns the line.
#[track_caller]
pub fn assert_one_line_error(o: &Output, file: &Path, want: &str) -> String {
    assert_eq!(o.status.code(), Some(1), "stdout:\n{}\nstderr:\n{}", stdout(o), stderr(o));
    let err = stderr(o);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "expected one stderr line, got {err:?}");
    let line = lines[0];
    assert!(line.starts_with("cde: "), "{err:?}");
    // The directories of the test's temporary paths are not the message's: count without them.
    let name = file.file_name().unwrap().to_string_lossy();
    let mut short = line.to_string();
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        short = short.replace(&format!("{}/", dir.display()), "");
    }
    short = short.replace(&std::env::temp_dir().display().to_string(), "");
    assert!(short.chars().count() < 200, "{} characters: {line}", short.chars().count());
    assert!(line.contains(&*name), "message does not name {name}: {line}");
    assert!(line.contains(want), "message does not say {want:?}: {line}");
    for debug in ["{ ", "(\"", "Error {", "kind:", "panicked"] {
        assert!(!line.contains(debug), "Rust debug text {debug:?} in {line}");
    }
    assert!(o.stdout.is_empty(), "stdout should be empty on an error, got {}", stdout(o));
    line.to_string()
}

/// Writes a mesh as OBJ for the binary to read.
pub fn write_obj(dir: &TempDir, name: &str, mesh: &sw::Mesh) -> PathBuf {
    let p = dir.path(name);
    let mut f = fs::File::create(&p).unwrap();
    sw::io::write_obj(mesh, &mut f).unwrap();
    p
}
