//! Files on disk, written and read the careful way, for the command line and the desktop app.
//!
//! Writing: an output that exists must be a plain file of ours to replace — not a FIFO, a
//! device, a directory, a symlink, a read-only file or one with other hard links. The bytes go
//! to a temporary file created exclusively, with a random name, in the target's directory; it
//! is flushed, synced and renamed over the target, so the target is always either the old file
//! or the whole new one, two writers never mix, and a failure (or Ctrl-C, SIGTERM, see
//! [`remove_partial_files_on_signal`]) leaves nothing behind. [`check_outputs`] checks every
//! output before any work starts.
//!
//! Reading: only regular files (or `-`, standard input), never more than a stated number of
//! bytes.

use std::fs;
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result, bail};

/// Temporary files being written, removed if a signal ends the process.
static PARTIAL: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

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
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file name", path.display()))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((dir, name))
}

/// Checks that `path` can be written by [`write_atomically`]: its directory exists and takes
/// new files, and whatever is there now is a plain file that may be replaced.
pub fn check_output(path: &Path) -> Result<()> {
    let (dir, _) = split(path)?;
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
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {}
        Err(e) => return Err(e).with_context(|| format!("cannot look at {}", path.display())),
    }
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
    temporary_in(&dir).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Checks every output with [`check_output`] and that no two name the same file.
pub fn check_outputs(paths: &[(&str, &Path)]) -> Result<()> {
    let mut seen: Vec<(&str, PathBuf)> = Vec::new();
    for &(option, path) in paths {
        check_output(path).with_context(|| option.to_string())?;
        let (dir, name) = split(path)?;
        let resolved = dir
            .canonicalize()
            .with_context(|| format!("cannot resolve {}", dir.display()))?
            .join(name);
        if let Some((other, _)) = seen.iter().find(|(_, p)| *p == resolved) {
            bail!("{option} and {other} name the same file {}", path.display());
        }
        seen.push((option, resolved));
    }
    Ok(())
}

fn temporary_in(dir: &Path) -> io::Result<tempfile::NamedTempFile> {
    tempfile::Builder::new()
        .prefix(".sphere-lab-")
        .suffix(".partial")
        .tempfile_in(dir)
}

/// Writes `path` through a temporary file beside it (see the module docs).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    check_output(path)?;
    let (dir, _) = split(path)?;
    let tmp = temporary_in(&dir).with_context(|| format!("cannot write {}", path.display()))?;
    let tmp_path = tmp.path().to_path_buf();
    // Temporaries are private (0600); the result gets the old file's mode, or an ordinary one.
    let mode = match fs::metadata(path) {
        Ok(meta) => meta.permissions(),
        Err(_) => ordinary_permissions(tmp.as_file())?,
    };
    tmp.as_file()
        .set_permissions(mode)
        .with_context(|| format!("cannot write {}", path.display()))?;
    lock_partial().push(tmp_path.clone());
    let result = (|| -> Result<()> {
        let mut w = BufWriter::new(tmp.as_file());
        write(&mut w)?;
        w.flush()?;
        drop(w);
        tmp.as_file().sync_all()?;
        // Between the first check and now something else may have appeared there.
        check_output(path)?;
        tmp.persist(path).map_err(|e| e.error)?;
        Ok(())
    })();
    lock_partial().retain(|p| *p != tmp_path);
    result.with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(unix)]
fn ordinary_permissions(_: &fs::File) -> Result<fs::Permissions> {
    use std::os::unix::fs::PermissionsExt;
    Ok(fs::Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn ordinary_permissions(file: &fs::File) -> Result<fs::Permissions> {
    Ok(file.metadata()?.permissions())
}

fn lock_partial() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PARTIAL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// On SIGINT or SIGTERM, removes the temporary files being written and exits with 130.
pub fn remove_partial_files_on_signal() -> Result<()> {
    ctrlc::set_handler(|| {
        for path in lock_partial().drain(..) {
            let _ = fs::remove_file(path);
        }
        eprintln!("interrupted: no output was written");
        std::process::exit(130);
    })
    .context("cannot install the signal handler")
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
}
