//! Atomic output: every file luxel writes goes to a temporary file in the same folder first and
//! is renamed over the target only once it is complete, so an error or a kill never leaves a
//! half-written output.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output file could not be written. `Display` starts with the path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// The folder the output should go in does not exist.
    #[error("{}: cannot write: the folder '{}' does not exist", path.display(), folder.display())]
    NoFolder {
        /// The output path.
        path: PathBuf,
        /// Its parent folder.
        folder: PathBuf,
    },
    /// The output path names a folder.
    #[error("{}: cannot write: it is a folder", path.display())]
    IsDirectory {
        /// The output path.
        path: PathBuf,
    },
    /// The operating system refused or failed (permission denied, disk full, ...).
    #[error("{}: cannot write: {}", path.display(), crate::describe_io_error(source))]
    Io {
        /// The output path.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The data could not be encoded (for example an image with zero width).
    #[error("{}: cannot write: {message}", path.display())]
    Encode {
        /// The output path.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
}

/// Writes a file atomically: `fill` writes the contents into a buffered temporary file in
/// `path`'s folder, which is then flushed, synced and renamed to `path`. If `fill` fails, the
/// temporary file is removed and `path` is left as it was.
///
/// The new file gets mode 0644 on Unix (a temporary file is created 0600).
///
/// # Errors
/// [`WriteError`] naming `path`; an error that `fill` returns becomes [`WriteError::Io`].
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let io_err = |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    if path.is_dir() {
        return Err(WriteError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !folder.is_dir() {
        return Err(WriteError::NoFolder {
            path: path.to_path_buf(),
            folder,
        });
    }
    let tmp = tempfile::Builder::new()
        .prefix(".luxel-")
        .suffix(".tmp")
        .tempfile_in(&folder)
        .map_err(io_err)?;
    {
        let mut w = BufWriter::with_capacity(1 << 16, tmp.as_file());
        fill(&mut w).map_err(io_err)?;
        w.flush().map_err(io_err)?;
    }
    tmp.as_file().sync_all().map_err(io_err)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(io_err)?;
    }
    tmp.persist(path).map_err(|e| io_err(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }

    #[test]
    fn writes_whole_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.txt");
        write_atomic(&p, |w| w.write_all(b"hello")).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hello");
        assert_eq!(leftovers(d.path()), vec!["out.txt".to_string()]);
    }

    #[test]
    fn failure_leaves_old_file_and_no_temp() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.txt");
        std::fs::write(&p, b"old").unwrap();
        let r = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(matches!(r, Err(WriteError::Io { .. })));
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(leftovers(d.path()), vec!["out.txt".to_string()]);
    }

    #[test]
    fn missing_folder_and_folder_target_are_errors() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("nope").join("out.txt");
        let e = write_atomic(&p, |w| w.write_all(b"x")).unwrap_err();
        assert!(matches!(e, WriteError::NoFolder { .. }), "{e}");
        assert!(e.to_string().contains("does not exist"));
        let e = write_atomic(d.path(), |w| w.write_all(b"x")).unwrap_err();
        assert!(matches!(e, WriteError::IsDirectory { .. }), "{e}");
    }
}
