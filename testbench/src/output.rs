//! Atomic output files: every file the CLI writes goes to a temporary file in the destination's
//! directory first and is renamed into place only when it is complete, so an error (or a panic, or a
//! full disk) never leaves a partial output behind.
//!
//! Also here: [`check_paths`], which every command runs before it reads anything, refuses an output
//! that is the same file as an input or as another output, and an output that exists but is not a
//! regular file; [`commit_together`] renames several staged files so that after any error either
//! all of them or none of them are new; and creating a temporary removes the temporaries that killed
//! processes left next to the same destination.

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
        let mut w = StagedWriter::open(dest)?;
        fill(w.writer())?;
        w.close()
    }

    /// Renames the temporary onto the destination.
    pub fn commit(mut self) -> io::Result<()> {
        fs::rename(&self.tmp, &self.dest)?;
        self.committed = true;
        Ok(())
    }
}

/// A temporary next to its destination, open for writing: for outputs filled together by one
/// producer (a run writing a VCD and an FST), where [`Staged::create`]'s single closure does not fit.
/// Write through [`StagedWriter::writer`] (a fresh file at position 0: `Write + Seek`), then
/// [`StagedWriter::close`] to flush and sync it into a [`Staged`]. Dropping it removes the temporary.
#[derive(Debug)]
pub struct StagedWriter {
    staged: Staged,
    out: BufWriter<File>,
}

impl StagedWriter {
    /// Creates the temporary for `dest` (refusing special files, cleaning stale temporaries).
    pub fn open(dest: &Path) -> io::Result<StagedWriter> {
        refuse_special(dest)?;
        remove_stale_temps(dest);
        let tmp = temp_path(dest, "tmp")?;
        let file = fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        // From here on the temporary exists: `staged` removes it on every early return.
        let staged = Staged { tmp, dest: dest.to_path_buf(), committed: false };
        Ok(StagedWriter { staged, out: BufWriter::new(file) })
    }

    /// The temporary, buffered.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        &mut self.out
    }

    /// Flushes and syncs the temporary: the file is complete, waiting for [`Staged::commit`].
    pub fn close(self) -> io::Result<Staged> {
        let StagedWriter { staged, mut out } = self;
        out.flush()?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(staged)
    }
}

impl StagedWriter {
    /// [`StagedWriter::close`] without the sync: for files a run can write again from its inputs (a
    /// waveform), where waiting for the disk would be most of the run (0.6 s of a 2 s `cde sim --vcd`
    /// writing 663 MB). The rename is atomic all the same: an interrupted run leaves no partial file,
    /// and after a power loss the file is the old one, the new one or (on file systems without
    /// ext4's rename-over-file flush) possibly empty, never a mix.
    pub fn close_unsynced(self) -> io::Result<Staged> {
        let StagedWriter { staged, mut out } = self;
        out.flush()?;
        Ok(staged)
    }
}

/// The producer's end of a pipe of chunks to a consuming thread: full chunks go over (at most a
/// few waiting), and the consumer gives them back emptied, for reuse. The background writer's bytes
/// and the threaded waveform run's samples both travel this way.
pub(crate) struct ChunkPipe<T> {
    full: std::sync::mpsc::SyncSender<Vec<T>>,
    empty: std::sync::mpsc::Receiver<Vec<T>>,
    capacity: usize,
}

/// The consumer's end of a [`ChunkPipe`]: the chunks, in order, and where to give each back.
pub(crate) struct ChunkSource<T> {
    pub(crate) chunks: std::sync::mpsc::Receiver<Vec<T>>,
    give_back: std::sync::mpsc::Sender<Vec<T>>,
}

/// A pipe of chunks of `capacity` elements, `waiting` of them at most in flight.
pub(crate) fn chunk_pipe<T>(capacity: usize, waiting: usize) -> (ChunkPipe<T>, ChunkSource<T>) {
    let (full, chunks) = std::sync::mpsc::sync_channel(waiting);
    let (give_back, empty) = std::sync::mpsc::channel();
    (ChunkPipe { full, empty, capacity }, ChunkSource { chunks, give_back })
}

impl<T> ChunkPipe<T> {
    /// An empty chunk: a given-back one, or a new one.
    pub(crate) fn fresh(&self) -> Vec<T> {
        self.empty.try_recv().unwrap_or_else(|_| Vec::with_capacity(self.capacity))
    }
    /// Sends `buf`'s chunk and leaves an empty one in its place; false once the consumer has stopped.
    pub(crate) fn send(&self, buf: &mut Vec<T>) -> bool {
        let chunk = std::mem::replace(buf, self.fresh());
        self.send_chunk(chunk)
    }
    /// Sends a chunk; false once the consumer has stopped.
    pub(crate) fn send_chunk(&self, chunk: Vec<T>) -> bool {
        self.full.send(chunk).is_ok()
    }
}

impl<T> ChunkSource<T> {
    /// Gives a consumed chunk back (emptied) for reuse.
    pub(crate) fn give_back(&self, mut chunk: Vec<T>) {
        chunk.clear();
        let _ = self.give_back.send(chunk);
    }
}

/// The bytes of a [`write_in_background`] producer: gathered into large chunks and handed to the
/// thread that writes them. Each chunk's bytes start at a [`DIRECT_ALIGN`] boundary of its buffer
/// (after [`lead`] padding bytes, which are never written), so that the writing thread can hand
/// them to the disk without a copy ([`StagedWriter`]'s direct writes).
pub struct BackgroundWriter {
    buf: Vec<u8>,
    /// The padding before the chunk's first byte in `buf`.
    lead: usize,
    pipe: ChunkPipe<u8>,
}

/// The chunk a [`BackgroundWriter`] hands over, and how many may wait.
const CHUNK: usize = 1 << 20;
const CHUNKS_WAITING: usize = 3;
/// The writing thread hands a chunk to the kernel's page cache this much at a time. Larger writes
/// let the kernel back the page cache with large folios, whose allocation (and zeroing) was most of
/// a traced run's time on this project's machines: `cde sim dragon_vrip.bft --vcd`, four rounds,
/// 0.69-0.87 s with 16 KB writes against 0.95-1.70 s with whole 1 MB chunks (system time 0.31-0.44 s
/// against 0.52-1.61 s).
const WRITE_AT_ONCE: usize = 16 << 10;
/// Direct writes (`O_DIRECT`, past the page cache) need their buffer, length and file offset
/// aligned to the device's logical block: 4096 covers the usual 512 and 4096.
const DIRECT_ALIGN: usize = 4096;

/// The padding that puts a chunk's first byte on a [`DIRECT_ALIGN`] boundary of `buf`'s allocation
/// (0 where the pointer cannot be aligned; then the chunk goes through the page cache).
fn lead(buf: &[u8]) -> usize {
    let off = buf.as_ptr().align_offset(DIRECT_ALIGN);
    if off < DIRECT_ALIGN {
        off
    } else {
        0
    }
}

impl BackgroundWriter {
    fn new(pipe: ChunkPipe<u8>) -> Self {
        let mut w = BackgroundWriter { buf: Vec::new(), lead: 0, pipe };
        w.take_fresh();
        w
    }
    /// A fresh (or given-back) chunk buffer, padded to its aligned start.
    fn take_fresh(&mut self) {
        self.buf = self.pipe.fresh();
        self.lead = lead(&self.buf);
        self.buf.resize(self.lead, 0);
    }
    fn hand_over(&mut self) -> io::Result<()> {
        let chunk = std::mem::take(&mut self.buf);
        let sent = self.pipe.send_chunk(chunk);
        self.take_fresh();
        if sent {
            Ok(())
        } else {
            Err(io::Error::other("the writing thread stopped"))
        }
    }
}

impl Write for BackgroundWriter {
    fn write(&mut self, data: &[u8]) -> io::Result<usize> {
        // Within the buffer's capacity (CHUNK + DIRECT_ALIGN): it never moves, so the padding stays right.
        let n = data.len().min(CHUNK - (self.buf.len() - self.lead));
        self.buf.extend_from_slice(&data[..n]);
        if self.buf.len() - self.lead == CHUNK {
            self.hand_over()?;
        }
        Ok(n)
    }

    /// Hands over what is gathered (without waiting for it to be written).
    fn flush(&mut self) -> io::Result<()> {
        if self.buf.len() == self.lead {
            return Ok(());
        }
        self.hand_over()
    }
}

/// Where the writing thread of [`write_in_background`] puts the chunks, in order.
trait ChunkSink: Send {
    fn put(&mut self, data: &[u8]) -> io::Result<()>;
    fn finish(&mut self) -> io::Result<()>;
}

/// Any writer, through the page cache in [`WRITE_AT_ONCE`] pieces.
struct Plain<W>(W);

impl<W: Write + Send> ChunkSink for Plain<W> {
    fn put(&mut self, data: &[u8]) -> io::Result<()> {
        for piece in data.chunks(WRITE_AT_ONCE) {
            self.0.write_all(piece)?;
        }
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        self.0.flush()
    }
}

/// A staged file written with direct writes where its file system takes them: whole aligned blocks
/// go straight from the chunk to the disk (`O_DIRECT`), the rest (the last chunk's tail) through the
/// page cache. On this project's machines buffered writes of a fresh file run at about 0.6 GB/s,
/// most of it the kernel allocating and filling page-cache pages, and direct ones at about 2 GB/s
/// (`dd bs=1M count=600`, with and without `oflag=direct`). A file system that refuses direct writes
/// (tmpfs, or a larger alignment) gets every byte through the page cache instead.
#[cfg(unix)]
struct DirectFile {
    direct: Option<File>,
    plain: File,
    pos: u64,
}

#[cfg(unix)]
impl DirectFile {
    /// The sink for `w`'s temporary, writing from its current end.
    fn open(w: &mut StagedWriter) -> io::Result<DirectFile> {
        use std::io::Seek;
        w.out.flush()?;
        let pos = w.out.get_mut().stream_position()?;
        let plain = w.out.get_ref().try_clone()?;
        Ok(DirectFile { direct: open_direct(&w.staged.tmp), plain, pos })
    }
}

#[cfg(target_os = "linux")]
fn open_direct(path: &Path) -> Option<File> {
    use std::os::unix::fs::OpenOptionsExt;
    fs::OpenOptions::new().write(true).custom_flags(libc::O_DIRECT).open(path).ok()
}

#[cfg(all(unix, not(target_os = "linux")))]
fn open_direct(_: &Path) -> Option<File> {
    None
}

#[cfg(unix)]
impl ChunkSink for DirectFile {
    fn put(&mut self, data: &[u8]) -> io::Result<()> {
        use std::os::unix::fs::FileExt;
        let aligned =
            self.pos.is_multiple_of(DIRECT_ALIGN as u64) && (data.as_ptr() as usize).is_multiple_of(DIRECT_ALIGN);
        let whole = if aligned && self.direct.is_some() { data.len() / DIRECT_ALIGN * DIRECT_ALIGN } else { 0 };
        if let (Some(f), true) = (&self.direct, whole > 0) {
            match f.write_all_at(&data[..whole], self.pos) {
                Ok(()) => self.pos += whole as u64,
                // The file system wants another alignment: the page cache from here on (rewriting
                // whatever part of these bytes got through, at the same place).
                Err(e) if e.kind() == io::ErrorKind::InvalidInput => {
                    self.direct = None;
                    return self.put(data);
                }
                Err(e) => return Err(e),
            }
        }
        for piece in data[whole..].chunks(WRITE_AT_ONCE) {
            self.plain.write_all_at(piece, self.pos)?;
            self.pos += piece.len() as u64;
        }
        Ok(())
    }
    /// Leaves the file's offset at its end (the writes above name their offsets), so that a later
    /// write through the staged writer appends.
    fn finish(&mut self) -> io::Result<()> {
        use std::io::Seek;
        self.plain.seek(io::SeekFrom::Start(self.pos)).map(|_| ())
    }
}

/// Runs `produce` with a writer whose bytes a second thread writes to `out`, so that the producer (a
/// simulation formatting its waveform) computes while the kernel copies the previous chunk: on two
/// cores the write's system time leaves the producer's path. Returns what `produce` returned and
/// whether everything it wrote reached `out` (the first write error; `produce` then saw its writes
/// fail from the next chunk on).
pub fn write_in_background<W: Write + Send, T>(
    out: W,
    produce: impl FnOnce(&mut BackgroundWriter) -> T,
) -> (T, io::Result<()>) {
    run_in_background(Plain(out), produce)
}

/// [`write_in_background`] into a staged file, with direct writes where its file system takes them
/// (see `DirectFile`); the same bytes either way.
pub fn write_staged_in_background<T>(
    out: &mut StagedWriter,
    produce: impl FnOnce(&mut BackgroundWriter) -> T,
) -> (T, io::Result<()>) {
    #[cfg(unix)]
    if let Ok(sink) = DirectFile::open(out) {
        return run_in_background(sink, produce);
    }
    run_in_background(Plain(out.writer()), produce)
}

fn run_in_background<S: ChunkSink, T>(
    mut sink: S,
    produce: impl FnOnce(&mut BackgroundWriter) -> T,
) -> (T, io::Result<()>) {
    std::thread::scope(|s| {
        let (pipe, source) = chunk_pipe(CHUNK + DIRECT_ALIGN, CHUNKS_WAITING);
        let writer = s.spawn(move || -> io::Result<()> {
            for chunk in source.chunks.iter() {
                sink.put(&chunk[lead(&chunk)..])?;
                source.give_back(chunk);
            }
            sink.finish()
        });
        let mut w = BackgroundWriter::new(pipe);
        let t = produce(&mut w);
        let handed = w.flush();
        drop(w);
        let written = writer.join().unwrap_or_else(|_| Err(io::Error::other("the writing thread panicked")));
        (t, written.and(handed))
    })
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Renames every staged file onto its destination so that, after any error, either all the
/// destinations hold their new contents or all hold what they held before (restored from backups).
/// The first file is the primary one (the stream); the others (an index map) belong to it: they are
/// moved out of the way before the primary is renamed and put in place after it, so a kill at any
/// moment never leaves a secondary file next to a primary it does not belong to.
pub fn commit_together(staged: Vec<Staged>) -> io::Result<()> {
    let mut staged = staged.into_iter();
    let Some(primary) = staged.next() else { return Ok(()) };
    let rest: Vec<Staged> = staged.collect();
    // Old secondaries go to hidden backups (a kill leaves them as stale temporaries, cleaned later).
    let mut moved: Vec<(PathBuf, PathBuf)> = Vec::new();
    let restore = |moved: &[(PathBuf, PathBuf)]| {
        for (dest, bak) in moved.iter().rev() {
            let _ = fs::rename(bak, dest);
        }
    };
    for s in &rest {
        if fs::symlink_metadata(&s.dest).is_ok() {
            let bak = temp_path(&s.dest, "bak")?;
            if let Err(e) = fs::rename(&s.dest, &bak) {
                restore(&moved);
                return Err(e);
            }
            moved.push((s.dest.clone(), bak));
        }
    }
    // The old primary stays in place until the rename replaces it; a hard link keeps it for a rollback.
    let primary_bak = if fs::symlink_metadata(&primary.dest).is_ok() {
        let bak = temp_path(&primary.dest, "bak")?;
        fs::hard_link(&primary.dest, &bak).ok().map(|_| bak)
    } else {
        None
    };
    let primary_dest = primary.dest.clone();
    if let Err(e) = primary.commit() {
        restore(&moved);
        if let Some(b) = &primary_bak {
            let _ = fs::remove_file(b);
        }
        return Err(e);
    }
    let mut committed: Vec<PathBuf> = Vec::new();
    for s in rest {
        let dest = s.dest.clone();
        if let Err(e) = s.commit() {
            for d in &committed {
                let _ = fs::remove_file(d);
            }
            restore(&moved);
            match &primary_bak {
                Some(b) => {
                    let _ = fs::rename(b, &primary_dest);
                }
                None => {
                    let _ = fs::remove_file(&primary_dest);
                }
            }
            return Err(e);
        }
        committed.push(dest);
    }
    for (_, bak) in &moved {
        let _ = fs::remove_file(bak);
    }
    if let Some(b) = &primary_bak {
        let _ = fs::remove_file(b);
    }
    Ok(())
}

/// Writes a mesh atomically as binary PLY, ascii OBJ, GLB or glTF (an embedded buffer) by `dest`'s
/// extension (`.ply`, `.obj`, `.glb`, `.gltf`, optionally `.gz`), through [`Staged`] like every other
/// output (so stale temporaries are cleaned and special files refused here too).
pub fn write_mesh(mesh: &sw::Mesh, dest: &Path) -> io::Result<()> {
    let name = dest.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let (base, gz) = match name.strip_suffix(".gz") {
        Some(b) => (b, true),
        None => (name.as_str(), false),
    };
    let writer: fn(&sw::Mesh, &mut &mut dyn Write) -> io::Result<()> = match base.rsplit_once('.') {
        Some((_, "ply")) => |m, w| sw::io::write_ply(m, w),
        Some((_, "obj")) => |m, w| sw::io::write_obj(m, w),
        Some((_, "glb")) => |m, w| sw::io::write_glb(m, w),
        Some((_, "gltf")) => |m, w| sw::io::write_gltf(m, w),
        _ => {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "can only write .ply, .obj, .glb or .gltf (optionally with .gz)",
            ))
        }
    };
    let write = |w: &mut dyn Write| -> io::Result<()> {
        let mut w = w;
        writer(mesh, &mut w)
    };
    write_atomic(dest, |out| {
        if gz {
            let mut enc = flate2::write::GzEncoder::new(out, flate2::Compression::default());
            write(&mut enc)?;
            enc.finish()?;
            Ok(())
        } else {
            write(out)
        }
    })
}

/// Writes `dest` atomically: a temporary file in the same directory, then a rename.
pub fn write_atomic(dest: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    Staged::create(dest, fill)?.commit()
}

/// Writes `bytes` to `dest` atomically.
pub fn write_bytes_atomic(dest: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic(dest, |out| out.write_all(bytes))
}

/// `dir/.name.KIND-PID-N` (KIND `tmp` or `bak`): hidden, unique within this process and, by the pid,
/// across processes.
fn temp_path(dest: &Path, kind: &str) -> io::Result<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let (dir, name) = dir_and_name(dest)?;
    let mut tmp = std::ffi::OsString::from(".");
    tmp.push(name);
    tmp.push(format!(".{kind}-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed)));
    Ok(dir.join(tmp))
}

fn dir_and_name(dest: &Path) -> io::Result<(PathBuf, std::ffi::OsString)> {
    let name = dest.file_name().ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?;
    let dir = match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((dir, name.to_os_string()))
}

/// Removes `dir/.name.tmp-PID-N` and `dir/.name.bak-PID-N` files whose process no longer runs
/// (left by a kill). Only where `/proc` tells which processes run; errors are ignored.
fn remove_stale_temps(dest: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok((dir, name)) = dir_and_name(dest) else { return };
    let Ok(rd) = fs::read_dir(&dir) else { return };
    let prefix = format!(".{}.", name.to_string_lossy());
    for entry in rd.flatten() {
        let file = entry.file_name();
        let file = file.to_string_lossy();
        let Some(rest) = file.strip_prefix(&prefix) else { continue };
        let Some(rest) = rest.strip_prefix("tmp-").or_else(|| rest.strip_prefix("bak-")) else { continue };
        let Some((pid, n)) = rest.split_once('-') else { continue };
        let (Ok(pid), true) = (pid.parse::<u32>(), !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit())) else {
            continue;
        };
        if pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists() {
            continue;
        }
        if entry.file_type().is_ok_and(|t| t.is_file()) {
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// What kind of file `m` is, for an error message.
fn kind_of(m: &fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    let t = m.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// An output that exists must be a regular file (following links): a rename would replace a device,
/// a FIFO or a socket by a regular file.
fn refuse_special(dest: &Path) -> io::Result<()> {
    match fs::metadata(dest) {
        Ok(m) if !m.is_file() => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("it exists and is {}, not a regular file", kind_of(&m)),
        )),
        _ => Ok(()),
    }
}

/// A file's identity: device and inode when it exists, else its canonical path (the canonical
/// directory and the name), so two spellings of one file compare equal.
#[derive(Debug, PartialEq, Eq)]
enum FileId {
    Inode(u64, u64),
    Path(PathBuf),
}

fn file_id(p: &Path) -> Option<FileId> {
    use std::os::unix::fs::MetadataExt as _;
    if let Ok(m) = fs::metadata(p) {
        return Some(FileId::Inode(m.dev(), m.ino()));
    }
    let (dir, name) = dir_and_name(p).ok()?;
    Some(FileId::Path(fs::canonicalize(dir).ok()?.join(name)))
}

/// Refuses outputs that are the same file as an input or as another output (same device and inode,
/// or the same canonical path), and outputs that exist but are not regular files. `in_place` lists
/// (input, output) pairs that may be the same file: the output then replaces the input by a rename
/// once it is complete (`cde edit a.bft -o a.bft`). Returns the offending output and the reason.
///
/// Each file comes with what the command calls it in messages (`"the input"`, `"--index-map"`).
pub fn check_paths(
    inputs: &[(&Path, &str)],
    outputs: &[(&Path, &str)],
    in_place: &[(&Path, &Path)],
) -> Result<(), (PathBuf, String)> {
    for (i, &(path, _)) in outputs.iter().enumerate() {
        if let Err(e) = refuse_special(path) {
            return Err((path.to_path_buf(), e.to_string()));
        }
        let Some(oid) = file_id(path) else { continue };
        for &(inp, role) in inputs {
            let allowed = in_place.iter().any(|&(a, b)| a == inp && b == path);
            if !allowed && file_id(inp).as_ref() == Some(&oid) {
                return Err((path.to_path_buf(), format!("it is the same file as {role} {}", inp.display())));
            }
        }
        for &(other, role) in &outputs[..i] {
            if file_id(other).as_ref() == Some(&oid) {
                return Err((path.to_path_buf(), format!("it is the same file as {role} {}", other.display())));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Everything written through the background writer arrives in order, whatever the write sizes
    /// (one byte, a chunk and a half, a flush between), and the producer's value comes back.
    #[test]
    fn background_writes_arrive_whole_and_in_order() {
        let mut got = Vec::new();
        let (expect, written) = write_in_background(&mut got, |w| write_pieces(w, 40, 7));
        written.unwrap();
        assert!(got == expect, "{} bytes arrived, {} written", got.len(), expect.len());
    }

    /// Pseudo-random pieces of many sizes (one byte, a chunk and a half, whole and partial direct-write
    /// blocks, none), written through `w` with a flush every `flush_every` pieces (0: none); the bytes.
    fn write_pieces(w: &mut BackgroundWriter, rounds: usize, flush_every: usize) -> Vec<u8> {
        let mut expect = Vec::new();
        let mut x = 11u32;
        for round in 0..rounds {
            let len = [1, 13, CHUNK / 2 + 3, CHUNK + CHUNK / 2, 0, DIRECT_ALIGN, 3 * DIRECT_ALIGN - 1][round % 7];
            let piece: Vec<u8> = (0..len)
                .map(|_| {
                    x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                    (x >> 16) as u8
                })
                .collect();
            w.write_all(&piece).unwrap();
            expect.extend_from_slice(&piece);
            if flush_every > 0 && round % flush_every == 0 {
                w.flush().unwrap();
            }
        }
        expect
    }

    /// A staged file written in the background (direct writes where the scratch directory's file
    /// system takes them) holds exactly the bytes written: whole chunks, a last partial one, and
    /// flushes that leave the file's end unaligned (from there on the page cache takes the bytes).
    #[test]
    fn staged_background_writes_arrive_whole() {
        let d = scratch("direct");
        for (i, flush_every) in [0usize, 5, 1].into_iter().enumerate() {
            let p = d.join(format!("w{i}.bin"));
            let mut out = StagedWriter::open(&p).unwrap();
            let (mut expect, written) = write_staged_in_background(&mut out, |w| write_pieces(w, 30, flush_every));
            written.unwrap();
            // A write through the staged writer afterwards appends.
            out.writer().write_all(b"tail").unwrap();
            expect.extend_from_slice(b"tail");
            out.close_unsynced().unwrap().commit().unwrap();
            let got = fs::read(&p).unwrap();
            assert!(got == expect, "flush every {flush_every}: {} bytes arrived, {} written", got.len(), expect.len());
        }
        fs::remove_dir_all(&d).unwrap();
    }

    /// What the direct sink gets, chunk by chunk: whole aligned blocks of a chunk go past the page cache
    /// only while the file's end is aligned; the bytes land in order either way.
    #[cfg(unix)]
    #[test]
    fn direct_sink_keeps_offsets() {
        let d = scratch("sink");
        let p = d.join("s.bin");
        let mut out = StagedWriter::open(&p).unwrap();
        let mut sink = DirectFile::open(&mut out).unwrap();
        // An aligned buffer: a Vec's allocation padded as the background writer pads it.
        let mut buf: Vec<u8> = Vec::with_capacity(4 * DIRECT_ALIGN + DIRECT_ALIGN);
        let l = lead(&buf);
        buf.extend((0..l + 4 * DIRECT_ALIGN).map(|i| (i % 251) as u8));
        let data = &buf[l..];
        sink.put(&data[..2 * DIRECT_ALIGN]).unwrap();
        sink.put(&data[..100]).unwrap();
        sink.put(&data[..2 * DIRECT_ALIGN]).unwrap();
        sink.finish().unwrap();
        assert_eq!(sink.pos, (4 * DIRECT_ALIGN + 100) as u64);
        drop(sink);
        out.close_unsynced().unwrap().commit().unwrap();
        let expect: Vec<u8> = [&data[..2 * DIRECT_ALIGN], &data[..100], &data[..2 * DIRECT_ALIGN]].concat();
        assert!(fs::read(&p).unwrap() == expect);
        fs::remove_dir_all(&d).unwrap();
    }

    /// A sink that fails after `left` bytes.
    struct Failing {
        left: usize,
    }
    impl Write for Failing {
        fn write(&mut self, data: &[u8]) -> io::Result<usize> {
            if self.left == 0 {
                return Err(io::Error::other("disk full"));
            }
            let n = data.len().min(self.left);
            self.left -= n;
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    /// The sink's error comes back (not the producer's view of it), and the producer's writes start
    /// failing soon after instead of running on into a sink that is gone.
    #[test]
    fn background_write_errors_reach_the_caller() {
        let (failed_at, written) = write_in_background(Failing { left: 3 * CHUNK + 5 }, |w| {
            (0..10_000).find(|_| w.write_all(&[0u8; 4096]).is_err())
        });
        assert_eq!(written.unwrap_err().to_string(), "disk full");
        let i = failed_at.expect("the producer saw its writes fail");
        assert!(i * 4096 <= (3 + CHUNKS_WAITING + 3) * CHUNK, "failed only after {i} writes");
    }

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
