//! Files on disk, written and read the careful way, for the command line and the desktop app.
//!
//! Writing ([`Outputs`]): an output that exists must be a plain file of ours to replace — not
//! a FIFO, a device, a directory, a symlink, a read-only or immutable file, one with other hard
//! links, or one of the command's inputs — and every output is checked before any work starts.
//! The bytes go to a temporary file beside each target, created exclusively and registered for
//! removal before it exists; when all are written and synced they are renamed over their
//! targets together, so each target is either the old file or the whole new one, one command's
//! outputs are never mixed with another's, and a failure or a signal
//! ([`remove_partial_files_on_signal`]) leaves no temporary behind.
//!
//! Reading: only regular files (or `-`, standard input), never more than a stated number of
//! bytes.

use std::fs;
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result, bail};

/// What `meta` is, in words, when it is not a regular file.
fn kind_of(meta: &fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_symlink() {
        return "a symbolic link";
    }
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device";
        }
    }
    "not a regular file"
}

/// The directory and file name of an output path.
fn split(path: &Path) -> Result<(PathBuf, &std::ffi::OsStr)> {
    if path == Path::new("-") {
        bail!(
            "will not write a file named `-`: outputs go to files only (standard output carries \
             the summary); name a file"
        );
    }
    if path
        .as_os_str()
        .to_string_lossy()
        .ends_with(['/', std::path::MAIN_SEPARATOR])
    {
        bail!(
            "cannot write {}: it ends in a slash, so it names a directory",
            path.display()
        );
    }
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file name", path.display()))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((dir, name))
}

/// Checks that `path` can be written by [`Outputs`]: its directory exists and takes new files,
/// and whatever is there now is a plain file that may be replaced.
pub fn check_output(path: &Path) -> Result<()> {
    let (dir, _) = split(path)?;
    check_replaceable(path)?;
    let meta = fs::metadata(&dir).with_context(|| {
        format!(
            "cannot write {}: no directory {}",
            path.display(),
            dir.display()
        )
    })?;
    if !meta.is_dir() {
        bail!(
            "cannot write {}: {} is not a directory",
            path.display(),
            dir.display()
        );
    }
    // The one sure test that the directory takes new files: make one (it is removed at once).
    let (probe_file, probe) =
        create_temporary(path, None).with_context(|| format!("cannot write {}", path.display()))?;
    let ours = probe_file.metadata();
    remove_temporary(&probe);
    #[cfg(unix)]
    if let (Ok(ours), Ok(target)) = (ours, fs::symlink_metadata(path)) {
        use std::os::unix::fs::MetadataExt;
        // A new file is owned by the process's effective user: that is who renames.
        if !may_rename_over(meta.mode(), meta.uid(), target.uid(), ours.uid()) {
            bail!(
                "will not replace {}: it belongs to another user in a directory with the sticky \
                 bit ({}), where only its owner may replace it",
                path.display(),
                dir.display()
            );
        }
    }
    #[cfg(not(unix))]
    let _ = ours;
    Ok(())
}

/// Whether a process of effective user `euid` may rename a file over one owned by
/// `file_uid` in a directory of mode `dir_mode` owned by `dir_uid`: not in a sticky directory
/// (`/tmp`) unless it owns the file or the directory, or is root.
#[cfg(unix)]
fn may_rename_over(dir_mode: u32, dir_uid: u32, file_uid: u32, euid: u32) -> bool {
    const STICKY: u32 = 0o1000;
    dir_mode & STICKY == 0 || euid == 0 || euid == file_uid || euid == dir_uid
}

/// Checks that whatever is at `path` now (if anything) is a plain file that may be replaced.
fn check_replaceable(path: &Path) -> Result<()> {
    match fs::symlink_metadata(path) {
        Ok(meta) if !meta.file_type().is_file() => bail!(
            "will not write {}: it is {}, not a regular file",
            path.display(),
            kind_of(&meta)
        ),
        Ok(meta) => {
            if meta.permissions().readonly() {
                bail!("will not replace {}: it is read-only", path.display());
            }
            #[cfg(unix)]
            {
                use std::os::unix::fs::MetadataExt;
                if meta.nlink() > 1 {
                    bail!(
                        "will not replace {}: it has {} hard links, which replacing would break",
                        path.display(),
                        meta.nlink()
                    );
                }
            }
            // Opened for writing without truncating it (nothing changes): an immutable or
            // append-only file, or one on a read-only mount, refuses.
            fs::OpenOptions::new()
                .write(true)
                .open(path)
                .with_context(|| {
                    format!("will not replace {}: it cannot be changed", path.display())
                })?;
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {}
        Err(e) => return Err(e).with_context(|| format!("cannot look at {}", path.display())),
    }
    Ok(())
}

/// Whether `a` and `b` are one file (both must exist); `-` is standard input's file.
fn same_file(a: &Path, b: &Path) -> bool {
    let stdin = |p: &Path| {
        if p == Path::new("-") {
            PathBuf::from("/dev/stdin")
        } else {
            p.to_path_buf()
        }
    };
    match (fs::metadata(stdin(a)), fs::metadata(stdin(b))) {
        #[cfg(unix)]
        (Ok(a), Ok(b)) => {
            use std::os::unix::fs::MetadataExt;
            (a.dev(), a.ino()) == (b.dev(), b.ino())
        }
        #[cfg(not(unix))]
        (Ok(_), Ok(_)) => a.canonicalize().ok() == b.canonicalize().ok(),
        _ => false,
    }
}

/// The outputs of one command, written as one transaction. [`Outputs::plan`] checks them all
/// before any work; [`Outputs::write`] writes each to a temporary beside it; [`Outputs::commit`]
/// renames them all into place, under a lock on their directories (so that two commands
/// writing the same files leave one command's set, not a mix) and with the signal handler kept
/// out until the last rename. Dropped before the commit, it removes its temporaries and
/// replaces nothing.
pub struct Outputs {
    /// The files planned, with the option that names each.
    planned: Vec<(String, PathBuf)>,
    /// Written temporaries: (target, temporary).
    staged: Vec<(PathBuf, PathBuf)>,
}

impl Outputs {
    /// Checks every output ([`check_output`]), that no two name the same file and that none
    /// names one of `inputs` (which writing it would replace).
    pub fn plan(outputs: &[(&str, &Path)], inputs: &[(&str, &Path)]) -> Result<Self> {
        let mut planned: Vec<(String, PathBuf)> = Vec::new();
        let mut seen: Vec<(&str, PathBuf)> = Vec::new();
        for &(option, path) in outputs {
            check_output(path).with_context(|| option.to_string())?;
            let (dir, name) = split(path)?;
            let resolved = dir
                .canonicalize()
                .with_context(|| format!("cannot resolve {}", dir.display()))?
                .join(name);
            if let Some((other, _)) = seen.iter().find(|(_, p)| *p == resolved) {
                bail!("{option} and {other} name the same file {}", path.display());
            }
            if let Some((input, _)) = inputs.iter().find(|(_, i)| same_file(i, path)) {
                bail!(
                    "{option} {} is the file read by {input}: writing it would replace the input",
                    path.display()
                );
            }
            seen.push((option, resolved));
            planned.push((option.to_string(), path.to_path_buf()));
        }
        Ok(Self {
            planned,
            staged: Vec::new(),
        })
    }

    /// Writes the planned output `path` to its temporary (nothing is replaced yet).
    pub fn write(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        let (option, _) = self
            .planned
            .iter()
            .find(|(_, p)| p == path)
            .with_context(|| format!("{} was not among the planned outputs", path.display()))?;
        let option = option.clone();
        // A replaced file keeps its permission bits, less set-user-ID and set-group-ID; a new
        // one gets 0666 less the umask (the system applies it on creation).
        let old = fs::metadata(path).ok();
        let kept = old.as_ref().map(fs::Metadata::permissions);
        let (file, tmp) = create_temporary(path, kept.as_ref())
            .with_context(|| format!("{option}: cannot write {}", path.display()))?;
        self.staged.push((path.to_path_buf(), tmp));
        // And its owner and group, where the process may give them (root may; another user
        // may keep the group if it is one of theirs): otherwise the new file is the process's.
        #[cfg(unix)]
        if let Some(old) = &old {
            use std::os::unix::fs::MetadataExt;
            if std::os::unix::fs::fchown(&file, Some(old.uid()), Some(old.gid())).is_err() {
                let _ = std::os::unix::fs::fchown(&file, None, Some(old.gid()));
            }
        }
        (|| -> Result<()> {
            let mut w = BufWriter::new(&file);
            write(&mut w)?;
            w.flush()?;
            drop(w);
            file.sync_all()?;
            Ok(())
        })()
        .with_context(|| format!("{option}: cannot write {}", path.display()))
    }

    /// Renames every written output into place. If a rename fails, the error says which
    /// outputs were already replaced and which were left as they were.
    pub fn commit(mut self) -> Result<()> {
        let _locks = lock_directories(&self.staged);
        let mut state = lock_state();
        let staged = std::mem::take(&mut self.staged);
        for (i, (target, tmp)) in staged.iter().enumerate() {
            // Between the check and now something else may have appeared there.
            let renamed = check_replaceable(target)
                .and_then(|()| fs::rename(tmp, target).map_err(anyhow::Error::from));
            if let Err(e) = renamed {
                for (_, tmp) in &staged[i..] {
                    let _ = fs::remove_file(tmp);
                }
                state.partial.retain(|p| staged.iter().all(|(_, t)| t != p));
                let targets = |staged: &[(PathBuf, PathBuf)]| listed(staged.iter().map(|(t, _)| t));
                let already = if i == 0 {
                    "no output was replaced".to_string()
                } else {
                    format!("already replaced: {}", targets(&staged[..i]))
                };
                let left = targets(&staged[i..]);
                return Err(e.context(format!(
                    "cannot write {} ({already}; left as they were: {left})",
                    target.display()
                )));
            }
            state.partial.retain(|p| p != tmp);
            state.replaced.push(target.clone());
        }
        Ok(())
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        for (_, tmp) in self.staged.drain(..) {
            remove_temporary(&tmp);
        }
    }
}

/// Writes one file `path` as a transaction of its own ([`Outputs`]).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    let mut outputs = Outputs::plan(&[("output", path)], &[])?;
    outputs.write(path, write)?;
    outputs.commit()
}

/// Locks (advisory, exclusive) each directory the outputs go to, in one order, until dropped.
/// Where a directory cannot be opened or locked within [`LOCK_WAIT`] (another command stuck
/// while it held it) the commit goes on without its lock.
fn lock_directories(staged: &[(PathBuf, PathBuf)]) -> Vec<fs::File> {
    let mut dirs: Vec<PathBuf> = staged
        .iter()
        .filter_map(|(target, _)| split(target).ok()?.0.canonicalize().ok())
        .collect();
    dirs.sort();
    dirs.dedup();
    dirs.iter()
        .filter_map(|dir| {
            let file = fs::File::open(dir).ok()?;
            let start = std::time::Instant::now();
            loop {
                match file.try_lock() {
                    Ok(()) => return Some(file),
                    Err(fs::TryLockError::WouldBlock) if start.elapsed() < LOCK_WAIT => {
                        std::thread::sleep(std::time::Duration::from_millis(10));
                    }
                    Err(_) => return None,
                }
            }
        })
        .collect()
}

/// The longest a commit waits for another command's lock on a directory.
const LOCK_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// Temporaries being written, and the outputs replaced so far, for the signal handler: it
/// takes this lock too, so it never sees a commit half done.
struct State {
    partial: Vec<PathBuf>,
    replaced: Vec<PathBuf>,
}

static STATE: Mutex<State> = Mutex::new(State {
    partial: Vec::new(),
    replaced: Vec::new(),
});

fn lock_state() -> std::sync::MutexGuard<'static, State> {
    STATE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Creates a temporary beside `target`, exclusively, registered for removal on a signal
/// before it exists: its name (this process and a count) is ours alone. Created with
/// `kept`'s permission bits less set-user-ID and set-group-ID, or 0666 less the umask.
fn create_temporary(
    target: &Path,
    kept: Option<&fs::Permissions>,
) -> io::Result<(fs::File, PathBuf)> {
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let (dir, _) = split(target).map_err(io::Error::other)?;
    remove_stale_temporaries(&dir);
    loop {
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".sphere-lab-{}-{n}.partial", std::process::id()));
        lock_state().partial.push(tmp.clone());
        let mut options = fs::OpenOptions::new();
        options.write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            options.mode(0o666);
        }
        match options.open(&tmp) {
            Ok(file) => {
                if let Some(kept) = kept {
                    file.set_permissions(without_set_id(kept))?;
                }
                return Ok((file, tmp));
            }
            Err(e) => {
                lock_state().partial.retain(|p| *p != tmp);
                // A leftover of an earlier process with this one's number: take the next name.
                if e.kind() != io::ErrorKind::AlreadyExists {
                    return Err(e);
                }
            }
        }
    }
}

/// Removes the temporaries in `dir` that processes no longer running left behind (killed by
/// SIGKILL or a power cut, which no handler sees). Where the system cannot say whether a
/// process runs (no `/proc`), nothing is removed.
fn remove_stale_temporaries(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix(".sphere-lab-")?.strip_suffix(".partial"))
            .and_then(|rest| rest.split_once('-'))
            .and_then(|(pid, n)| n.parse::<u64>().ok().and(pid.parse::<u32>().ok()))
        else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = fs::remove_file(entry.path());
        }
    }
}

#[cfg(unix)]
fn without_set_id(kept: &fs::Permissions) -> fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    fs::Permissions::from_mode(kept.mode() & 0o1777)
}

#[cfg(not(unix))]
fn without_set_id(kept: &fs::Permissions) -> fs::Permissions {
    kept.clone()
}

fn remove_temporary(tmp: &Path) {
    let _ = fs::remove_file(tmp);
    lock_state().partial.retain(|p| p != tmp);
}

/// `paths`, comma-separated, as messages show them.
fn listed<'a>(paths: impl IntoIterator<Item = &'a PathBuf>) -> String {
    let shown: Vec<String> = paths.into_iter().map(|p| p.display().to_string()).collect();
    shown.join(", ")
}

/// What the signal handler says and does: removes the temporaries being written and exits
/// with `code`, saying which outputs (if any) had been replaced.
fn on_signal(name: &str, code: i32) -> ! {
    let mut state = lock_state();
    for path in state.partial.drain(..) {
        let _ = fs::remove_file(path);
    }
    if state.replaced.is_empty() {
        crate::note!("{name}: interrupted: no output was written");
    } else {
        crate::note!(
            "{name}: interrupted after writing {}",
            listed(&state.replaced)
        );
    }
    std::process::exit(code);
}

/// On every signal that ends a process by default and can be caught (SIGINT, SIGTERM,
/// SIGHUP, SIGQUIT, SIGUSR1, …), removes the temporaries being written and exits with 130
/// ("interrupted").
#[cfg(unix)]
pub fn remove_partial_files_on_signal() -> Result<()> {
    use signal_hook::consts::signal::*;
    let terminating = [
        SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGXCPU,
        SIGIO, SIGSYS, SIGTRAP,
    ];
    // A write past the file-size limit (`ulimit -f`) then fails with EFBIG, an I/O error
    // reported as one (exit 1), instead of ending the process.
    signal_hook::flag::register(SIGXFSZ, std::sync::Arc::default())
        .context("cannot install the signal handler")?;
    let mut signals = signal_hook::iterator::Signals::new(terminating)
        .context("cannot install the signal handler")?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let name = signal_hook::low_level::signal_name(signal).unwrap_or("signal");
                on_signal(name, 130);
            }
        })
        .context("cannot install the signal handler")?;
    Ok(())
}

/// On Ctrl-C, removes the temporaries being written and exits with 130.
#[cfg(not(unix))]
pub fn remove_partial_files_on_signal() -> Result<()> {
    ctrlc::set_handler(|| on_signal("SIGINT", 130)).context("cannot install the signal handler")
}

/// Reads the text of `path` (`-` for standard input), a regular file of at most `limit`
/// bytes; `what` names the document in messages ("scenario", "sweep spec", …).
pub fn read_bounded(path: &Path, limit: usize, what: &str) -> Result<String> {
    let mut bytes = Vec::new();
    let label = if path == Path::new("-") {
        io::stdin()
            .lock()
            .take(limit as u64 + 1)
            .read_to_end(&mut bytes)
            .context("cannot read standard input")?;
        "standard input".to_string()
    } else {
        // Looked at before opening: opening a FIFO would wait for a writer.
        let meta = fs::metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
        if !meta.is_file() {
            bail!("cannot read {}: it is {}", path.display(), kind_of(&meta));
        }
        let file =
            fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        file.take(limit as u64 + 1)
            .read_to_end(&mut bytes)
            .with_context(|| format!("cannot read {}", path.display()))?;
        path.display().to_string()
    };
    if bytes.len() > limit {
        bail!("{label} is more than the {limit} bytes a {what} may be");
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{label} is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// Writes to standard error, ignoring a stream that cannot take it (`2>/dev/full`, a closed
/// descriptor): what is said there is for a person, and the exit code still tells how the
/// command ended, where `eprintln!` would panic.
pub fn say(args: std::fmt::Arguments) {
    let _ = io::stderr().write_fmt(args);
}

/// [`say`] a line: `eprintln!` that never panics.
#[macro_export]
macro_rules! note {
    ($($arg:tt)*) => {
        $crate::files::say(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `text` with control characters (newlines, escapes) shown as escapes, for echoing anything
/// that came from a file or the command line to a terminal.
pub fn printable(text: &str) -> String {
    text.chars()
        .flat_map(|c| {
            let escaped: Vec<char> = if c.is_control() {
                c.escape_default().collect()
            } else {
                vec![c]
            };
            escaped
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printable_escapes_newlines_and_escapes() {
        assert_eq!(printable("a\nb\u{1b}[31m"), "a\\nb\\u{1b}[31m");
        assert_eq!(printable("θ̇ ok"), "θ̇ ok");
    }

    #[test]
    fn writes_replace_plain_files_only() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.csv");
        write_atomically(&out, |w| Ok(w.write_all(b"one")?)).unwrap();
        write_atomically(&out, |w| Ok(w.write_all(b"two")?)).unwrap();
        assert_eq!(fs::read_to_string(&out).unwrap(), "two");
        assert!(write_atomically(dir.path(), |_| Ok(())).is_err());
        // A failing writer leaves the old file and no temporary.
        assert!(write_atomically(&out, |_| bail!("no")).is_err());
        assert_eq!(fs::read_to_string(&out).unwrap(), "two");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn a_sticky_directory_lets_only_owners_replace() {
        let (sticky, plain) = (0o41777, 0o40777);
        assert!(may_rename_over(plain, 0, 1000, 1001));
        assert!(
            !may_rename_over(sticky, 0, 1000, 1001),
            "another's file in /tmp"
        );
        assert!(may_rename_over(sticky, 0, 1001, 1001), "one's own file");
        assert!(
            may_rename_over(sticky, 1001, 1000, 1001),
            "one's own directory"
        );
        assert!(may_rename_over(sticky, 0, 1000, 0), "root");
    }
}
