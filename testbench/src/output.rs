//! Atomic output files: every file the CLI writes goes to a temporary file in the destination's
//! directory first and is renamed into place only when it is complete, so an error (or a panic, or a
//! full disk) never leaves a partial output behind.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A complete file waiting in a temporary next to its destination. Dropping it without
/// [`Staged::commit`] removes the temporary.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

impl Staged {
    /// Writes a temporary file next to `dest` with `fill`, flushed and synced to disk.
    pub fn create(dest: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<Staged> {
        let tmp = temp_path(dest)?;
        let file = fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        // From here on the temporary exists: `staged` removes it on every early return.
        let staged = Staged { tmp, dest: dest.to_path_buf(), committed: false };
        let mut out = BufWriter::new(file);
        fill(&mut out)?;
        out.flush()?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(staged)
    }

    /// Renames the temporary onto the destination.
    pub fn commit(mut self) -> io::Result<()> {
        fs::rename(&self.tmp, &self.dest)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `dest` atomically: a temporary file in the same directory, then a rename.
pub fn write_atomic(dest: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    Staged::create(dest, fill)?.commit()
}

/// Writes `bytes` to `dest` atomically.
pub fn write_bytes_atomic(dest: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic(dest, |out| out.write_all(bytes))
}

/// `dir/.name.tmp-PID-N`: hidden, unique within this process and, by the pid, across processes.
fn temp_path(dest: &Path) -> io::Result<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = dest
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?;
    let dir = match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut tmp = std::ffi::OsString::from(".");
    tmp.push(name);
    tmp.push(format!(".tmp-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed)));
    Ok(dir.join(tmp))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cde-output-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn writes_and_replaces() {
        let d = scratch("ok");
        let p = d.join("a.bin");
        write_bytes_atomic(&p, b"one").unwrap();
        write_bytes_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(entries(&d), vec!["a.bin".to_string()]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn failure_leaves_nothing() {
        let d = scratch("fail");
        let p = d.join("a.bin");
        let err = write_atomic(&p, |out| {
            out.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(err.is_err());
        assert!(entries(&d).is_empty());
        // A staged file that is never committed disappears too.
        let s = Staged::create(&p, |out| out.write_all(b"x")).unwrap();
        drop(s);
        assert!(entries(&d).is_empty());
        // Renaming onto a directory fails and cleans up.
        fs::create_dir(d.join("dir")).unwrap();
        assert!(write_bytes_atomic(&d.join("dir"), b"x").is_err());
        assert_eq!(entries(&d), vec!["dir".to_string()]);
        fs::remove_dir_all(&d).unwrap();
    }
}
