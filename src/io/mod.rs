//! Output files: written to a temporary file beside the target, then renamed,
//! so a failed run leaves no half file and never replaces a good one; the
//! bounded readers of every input are in `read.rs`.
//!
//! Temporary files being written are registered, so that an interrupt
//! (Ctrl-C: the binary calls [`interrupt`] from its handler) removes them
//! and can say which outputs are complete.
//!
//! Testing hook: with the environment variable
//! `GEARSCOPE_INJECT_DISK_FULL_AFTER_BYTES=N`, outputs fail with
//! "No space left on device" once N bytes have been written by the process,
//! over all its outputs together, as on a disk that fills.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

mod read;
pub use read::*;

/// Temporary files currently being written.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Outputs completed so far (renamed onto their targets or written through),
/// counted under the registry's lock.
static COMPLETED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Set under the registry's lock once the command has its result
/// ([`finish`]): a termination signal after it is ignored.
static FINISHED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// What a termination signal found when it stopped the process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stopped {
    /// Temporaries being written, removed.
    pub removed: usize,
    /// Outputs completed before the signal (their targets hold them whole).
    pub completed: usize,
}

/// For the thread that handles a termination signal: `None` once the
/// command has its result ([`finish`]; the signal is ignored and the program
/// exits as it would have), else remove every temporary still being written
/// and say how many, with the outputs already complete; the caller exits
/// then. The registry stays locked until the process exits, so no writer
/// creates a temporary after the removal (a temporary is created and
/// registered under the lock) and no set is renamed half (a commit renames
/// under the lock): an interrupt comes before the first rename of a set or
/// after its last.
pub fn interrupt() -> Option<Stopped> {
    let mut list = pending_list();
    if FINISHED.load(std::sync::atomic::Ordering::SeqCst) {
        return None;
    }
    let removed = list.len();
    for p in list.drain(..) {
        let _ = std::fs::remove_file(p);
    }
    let completed = COMPLETED.load(std::sync::atomic::Ordering::SeqCst);
    // Never unlocked: the caller exits.
    std::mem::forget(list);
    test_hook_handled();
    Some(Stopped { removed, completed })
}

/// The command has its result (its outputs committed, or its error decided):
/// a termination signal from now on is ignored ([`interrupt`] returns
/// `None`) and the program exits with the command's own status. Waits for a
/// signal being handled: if [`interrupt`] came first, it never returns (the
/// signal's thread exits the process).
pub fn finish() {
    let _list = pending_list();
    FINISHED.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Testing hook: with `GEARSCOPE_TEST_SIGNAL_AT=commit:N` the process sends
/// itself signal N right after an output set is committed (the window a late
/// Ctrl-C falls in), `finish:N` right after [`finish`]; the hook then waits
/// (up to 10 s) until the signal was handled, so that what the program does
/// with it is deterministic.
pub fn test_signal_hook(at: &str) {
    let Ok(v) = std::env::var("GEARSCOPE_TEST_SIGNAL_AT") else {
        return;
    };
    let Some(sig) = v
        .strip_prefix(at)
        .and_then(|r| r.strip_prefix(':'))
        .and_then(|n| n.trim().parse::<i32>().ok())
    else {
        return;
    };
    #[cfg(unix)]
    {
        // SAFETY: signalling our own process.
        unsafe {
            libc::kill(libc::getpid(), sig);
        }
        let t0 = std::time::Instant::now();
        while !HOOK_HANDLED.load(std::sync::atomic::Ordering::SeqCst)
            && t0.elapsed() < std::time::Duration::from_secs(10)
        {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
    }
    #[cfg(not(unix))]
    let _ = sig;
}

/// Set when a signal was handled (for [`test_signal_hook`]'s wait).
static HOOK_HANDLED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The signal's thread has decided what to do with a signal (ignored it, or
/// is about to exit).
pub fn test_hook_handled() {
    HOOK_HANDLED.store(true, std::sync::atomic::Ordering::SeqCst);
}

fn pending_list() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

/// The writer an output is filled through: buffered, and failing like a full
/// disk when the testing hook asks for it.
pub struct Output {
    inner: std::io::BufWriter<std::fs::File>,
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        take_injected(buf.len() as u64)?;
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

fn disk_full() -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::StorageFull, "No space left on device")
}

/// Bytes the testing hook still lets the process write (`None`: no hook).
static INJECTED_LEFT: Mutex<Option<Option<u64>>> = Mutex::new(None);

/// Charge `n` bytes to the testing hook's budget; a full disk once it is spent.
fn take_injected(n: u64) -> std::io::Result<()> {
    let mut left = match INJECTED_LEFT.lock() {
        Ok(l) => l,
        Err(p) => p.into_inner(),
    };
    let left = left.get_or_insert_with(|| {
        std::env::var("GEARSCOPE_INJECT_DISK_FULL_AFTER_BYTES")
            .ok()
            .and_then(|v| v.trim().parse().ok())
    });
    match left {
        None => Ok(()),
        Some(b) if *b < n => Err(disk_full()),
        Some(b) => {
            *b -= n;
            Ok(())
        }
    }
}

/// An output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The folder of the output does not exist.
    #[error("output `{path}`: folder `{dir}` does not exist")]
    NoFolder { path: PathBuf, dir: PathBuf },
    /// The output names a folder (or another thing no file can replace).
    #[error("output `{path}`: is {what}; give a file name")]
    NotAFile { path: PathBuf, what: &'static str },
    /// The output's name leaves no room for its temporary name.
    #[error(
        "output `{path}`: its name has {len} bytes; allowed up to {max} (the temporary `.NAME.PID.part` written first must fit the file system's {NAME_MAX} bytes)"
    )]
    NameTooLong {
        path: PathBuf,
        len: usize,
        max: usize,
    },
    /// Creating, writing, syncing or renaming failed (permissions, full disk, ...).
    #[error("output `{path}`: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// The longest file name (bytes) of the usual file systems (ext4, XFS, btrfs, tmpfs, APFS).
pub const NAME_MAX: usize = 255;

/// Bytes the temporary name adds to the target's: `.`, `.`, the process id
/// (at most 10 digits) and `.part`.
const TEMP_EXTRA: usize = 1 + 1 + 10 + 5;

/// How an output is written.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Target {
    /// A regular file (or none yet) at this path: temporary file and rename.
    /// A symbolic link is followed: the file it points to is replaced, the link stays.
    File(PathBuf),
    /// A character device or a FIFO (`/dev/null`, `/dev/stdout`, a named
    /// pipe): written through in place, never replaced by a rename.
    Through(PathBuf),
}

/// Where and how `path` is written; a folder, a socket or a block device is refused.
fn target(path: &Path) -> Result<Target, OutputError> {
    let not_a_file = |what| OutputError::NotAFile {
        path: path.to_path_buf(),
        what,
    };
    // Follow symbolic links: the metadata of what the path finally names.
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        // Nothing there yet (or a dangling link: written as a new file beside it).
        Err(_) => return Ok(Target::File(path.to_path_buf())),
    };
    let ft = meta.file_type();
    if ft.is_dir() {
        return Err(not_a_file("a folder"));
    }
    // `/dev/stdout`, `/dev/fd/N`, `/proc/self/fd/N` name an open descriptor:
    // even where it is a regular file (`> out.txt`), replacing that file by a
    // rename would leave the descriptor on the unlinked old one.
    if path.starts_with("/dev") || path.starts_with("/proc") {
        return Ok(Target::Through(path.to_path_buf()));
    }
    if ft.is_file() {
        let real = if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        } else {
            path.to_path_buf()
        };
        return Ok(Target::File(real));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_char_device() || ft.is_fifo() {
            return Ok(Target::Through(path.to_path_buf()));
        }
        if ft.is_block_device() {
            return Err(not_a_file("a block device"));
        }
        if ft.is_socket() {
            return Err(not_a_file("a socket"));
        }
    }
    Err(not_a_file("not a regular file"))
}

/// Check, before any work is spent on it, that `path` can be written: its
/// folder exists, it is not a folder, and its name leaves room for the temporary.
pub fn check_writable_target(path: &Path) -> Result<(), OutputError> {
    match target(path)? {
        Target::Through(_) => Ok(()),
        Target::File(real) => {
            let dir = parent_dir(&real);
            if !dir.is_dir() {
                return Err(OutputError::NoFolder {
                    path: path.to_path_buf(),
                    dir,
                });
            }
            let len = real.file_name().map_or(0, |n| n.len());
            if len + TEMP_EXTRA > NAME_MAX {
                return Err(OutputError::NameTooLong {
                    path: path.to_path_buf(),
                    len,
                    max: NAME_MAX - TEMP_EXTRA,
                });
            }
            Ok(())
        }
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The temporary name used while `path` is being written.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    parent_dir(path).join(format!(".{name}.{}.part", std::process::id()))
}

/// A registered temporary file, removed (and unregistered) when dropped
/// unless it was renamed: an error or a panic inside the callback leaves no `.part`.
struct Pending {
    tmp: PathBuf,
    renamed: bool,
    registered: bool,
}

impl Pending {
    /// Create the temporary `tmp` and register it, both under the
    /// registry's lock (so [`interrupt`] sees every temporary that exists).
    fn create(tmp: PathBuf) -> std::io::Result<(Pending, std::fs::File)> {
        let mut list = pending_list();
        let file = std::fs::File::create(&tmp)?;
        list.push(tmp.clone());
        drop(list);
        let pending = Pending {
            tmp,
            renamed: false,
            registered: true,
        };
        Ok((pending, file))
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if !self.renamed {
            let _ = std::fs::remove_file(&self.tmp);
        }
        if self.registered {
            pending_list().retain(|q| q != &self.tmp);
        }
    }
}

/// Write the temporary `file` through `fill` and sync it to disk (the part
/// of an atomic write before its rename).
fn write_temp<F>(file: std::fs::File, fill: F) -> std::io::Result<()>
where
    F: FnOnce(&mut Output) -> std::io::Result<()>,
{
    let mut w = Output {
        inner: std::io::BufWriter::new(file),
    };
    fill(&mut w)?;
    w.flush()?;
    let file = w.inner.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()
}

/// Write `path` through `fill`, atomically (temporary file, fsync, rename).
/// A symbolic link to a file replaces the file it points to (the link
/// stays); a character device or FIFO (`/dev/null`, `/dev/stdout`, a named
/// pipe) is written through in place, never replaced.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut Output) -> std::io::Result<()>,
{
    check_writable_target(path)?;
    let io_err = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let real = match target(path)? {
        Target::Through(dev) => {
            let result = (|| {
                // Appending: `/dev/stdout` redirected to a file keeps what was printed before.
                let file = std::fs::OpenOptions::new().append(true).open(&dev)?;
                let mut w = Output {
                    inner: std::io::BufWriter::new(file),
                };
                fill(&mut w)?;
                w.flush()
            })();
            if result.is_ok() {
                let _list = pending_list();
                COMPLETED.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            }
            return result.map_err(io_err);
        }
        Target::File(real) => real,
    };
    // A set of one: renamed under the registry's lock, counted complete.
    let (pending, file) = Pending::create(temp_path(&real)).map_err(io_err)?;
    write_temp(file, fill).map_err(io_err)?;
    let set = OutputSet {
        done: vec![(pending, real, path.to_path_buf())],
    };
    set.commit()
}

/// A fill of one output of a set.
pub type Fill<'a> = Box<dyn FnOnce(&mut Output) -> std::io::Result<()> + 'a>;

/// Write several outputs as one set: every temporary is written and synced
/// first, and only when all are complete are they renamed (in order), so a
/// full disk or an error in any leaves every target as it was (the old
/// `sweep.csv` beside the old `sweep.jsonl`, never the new beside the old).
/// A device or FIFO in the set is written through at its turn.
pub fn write_set_atomic(outputs: Vec<(&Path, Fill<'_>)>) -> Result<(), OutputError> {
    for (p, _) in &outputs {
        check_writable_target(p)?;
    }
    let mut set = OutputSet::default();
    for (path, fill) in outputs {
        set.write(path, fill)?;
    }
    set.commit()
}

/// The outputs of one command, all or nothing: each is written to its
/// temporary as it is ready ([`OutputSet::write`]), and only
/// [`OutputSet::commit`], after the last, renames them onto their targets.
/// Dropped without a commit (an error, a full disk, a panic) or interrupted
/// (SIGINT, SIGTERM, SIGHUP: [`interrupt`]), it leaves every target as
/// it was. A device or FIFO is written through at its turn (it cannot be
/// renamed onto).
#[derive(Default)]
pub struct OutputSet {
    done: Vec<(Pending, PathBuf, PathBuf)>,
}

impl OutputSet {
    /// Write `path` through `fill` into its temporary.
    pub fn write<F>(&mut self, path: &Path, fill: F) -> Result<(), OutputError>
    where
        F: FnOnce(&mut Output) -> std::io::Result<()>,
    {
        check_writable_target(path)?;
        let real = match target(path)? {
            Target::Through(_) => return write_atomic(path, fill),
            Target::File(real) => real,
        };
        let io_err = |source| OutputError::Io {
            path: path.to_path_buf(),
            source,
        };
        let (pending, file) = Pending::create(temp_path(&real)).map_err(io_err)?;
        write_temp(file, fill).map_err(io_err)?;
        self.done.push((pending, real, path.to_path_buf()));
        Ok(())
    }

    /// Write `bytes` as `path` into its temporary.
    pub fn write_bytes(&mut self, path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        self.write(path, |w| w.write_all(bytes))
    }

    /// Rename every temporary onto its target, in the order written, under
    /// the registry's lock: a termination signal ([`interrupt`]) comes
    /// before the first rename (every target old) or after the last (every
    /// target new), never between.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let mut list = pending_list();
        for (pending, real, path) in &mut self.done {
            if let Err(source) = std::fs::rename(&pending.tmp, &*real) {
                let path = path.clone();
                drop(list);
                return Err(OutputError::Io { path, source });
            }
            pending.renamed = true;
            list.retain(|q| q != &pending.tmp);
            pending.registered = false;
            COMPLETED.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        }
        drop(list);
        test_signal_hook("commit");
        Ok(())
    }
}

/// Write bytes atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Write a string atomically.
pub fn write_string_atomic(path: &Path, text: &str) -> Result<(), OutputError> {
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        write_string_atomic(&p, "good\n").unwrap();
        let e = write_atomic(&p, |w| {
            w.write_all(b"half")?;
            Err(disk_full())
        })
        .unwrap_err();
        assert!(e.to_string().contains("No space left on device"), "{e}");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "good\n");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let pending = PENDING.lock().unwrap_or_else(|e| e.into_inner());
        assert!(!pending.iter().any(|q| q.starts_with(dir.path())));
    }

    #[test]
    fn a_panic_in_the_callback_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        let r = std::panic::catch_unwind(|| {
            let _ = write_atomic(&p, |w| {
                w.write_all(b"half")?;
                panic!("callback panics");
            });
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        assert!(
            !PENDING
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .iter()
                .any(|q| q.starts_with(dir.path()))
        );
    }

    #[test]
    fn a_folder_and_a_name_too_long_for_its_temporary_are_refused_before_writing() {
        let dir = tempfile::tempdir().unwrap();
        let e = check_writable_target(dir.path()).unwrap_err();
        assert!(matches!(e, OutputError::NotAFile { .. }), "{e}");
        assert!(e.to_string().contains("a folder"), "{e}");
        let long = dir.path().join("a".repeat(250));
        let e = check_writable_target(&long).unwrap_err();
        assert!(
            e.to_string().contains("250 bytes; allowed up to 238"),
            "{e}"
        );
        assert!(check_writable_target(&dir.path().join("a".repeat(238))).is_ok());
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_written_through_and_a_link_keeps_pointing_at_its_file() {
        use std::os::unix::fs::FileTypeExt;
        write_string_atomic(Path::new("/dev/null"), "through\n").unwrap();
        let m = std::fs::symlink_metadata("/dev/null").unwrap();
        assert!(m.file_type().is_char_device());
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.json");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.json");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_string_atomic(&link, "new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[cfg(unix)]
    #[test]
    fn a_stream_is_read_up_to_the_limit_and_refused_beyond() {
        let e = read_bounded(Path::new("/dev/zero"), 1 << 20, "test limit").unwrap_err();
        assert!(
            e.to_string()
                .contains("a character device of more than 1048576 bytes"),
            "{e}"
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.toml");
        std::fs::write(&p, "\u{feff}a = 1\n").unwrap();
        assert_eq!(read_text_bounded(&p, 100, "t").unwrap(), "a = 1\n");
        let e = read_bounded(&p, 4, "t").unwrap_err();
        assert!(
            e.to_string().contains("a file of 9 bytes; allowed up to 4"),
            "{e}"
        );
    }

    #[cfg(unix)]
    #[test]
    fn lines_are_read_within_the_line_bound_and_the_whole_bound() {
        // One endless line stops at the line's bound, whatever the whole's.
        let mut l =
            lines_bounded(Path::new("/dev/zero"), (u64::MAX, "all"), (1000, "one")).unwrap();
        let e = l.next().unwrap().unwrap_err().to_string();
        assert!(
            e.contains("line 1 is longer than 1000 bytes") && e.contains("(one)"),
            "{e}"
        );
        assert!(l.next().is_none());
        assert!(l.bytes_read() <= 1002, "{}", l.bytes_read());
        // The whole's bound, nearer than the line's.
        let mut l = lines_bounded(Path::new("/dev/zero"), (300, "all"), (1000, "one")).unwrap();
        let e = l.next().unwrap().unwrap_err().to_string();
        assert!(
            e.contains("a character device of more than 300 bytes; allowed up to 300"),
            "{e}"
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.jsonl");
        // A byte-order mark (3 bytes, counted in the line) and `\r\n` removed.
        std::fs::write(&p, "\u{feff}head\r\n\nrow 1\n12345").unwrap();
        let lines: Vec<String> = lines_bounded(&p, (100, "a"), (7, "b"))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(lines, ["head", "", "row 1", "12345"]);
        std::fs::write(&p, "head\n\nrow 1\n1234").unwrap();
        let e = lines_bounded(&p, (100, "a"), (4, "b"))
            .unwrap()
            .find_map(Result::err)
            .unwrap();
        assert!(
            e.to_string().contains("line 3 is longer than 4 bytes"),
            "{e}"
        );
        let e = lines_bounded(&p, (10, "a"), (5, "b")).err().unwrap();
        assert!(
            e.to_string()
                .contains("a file of 16 bytes; allowed up to 10"),
            "{e}"
        );
    }

    #[test]
    fn a_set_fails_whole_and_keeps_every_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("t.csv"), dir.path().join("t.jsonl"));
        write_string_atomic(&a, "old a").unwrap();
        write_string_atomic(&b, "old b").unwrap();
        let e = write_set_atomic(vec![
            (
                a.as_path(),
                Box::new(|w: &mut Output| w.write_all(b"new a")),
            ),
            (b.as_path(), Box::new(|_: &mut Output| Err(disk_full()))),
        ])
        .unwrap_err();
        assert!(e.to_string().contains("t.jsonl"), "{e}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "old b");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        write_set_atomic(vec![
            (
                a.as_path(),
                Box::new(|w: &mut Output| w.write_all(b"new a")),
            ),
            (
                b.as_path(),
                Box::new(|w: &mut Output| w.write_all(b"new b")),
            ),
        ])
        .unwrap();
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
