//! Atomic output: every file luxel writes goes to a temporary file in the same folder first and
//! is renamed over the target only once it is complete, so an error or a kill never leaves a
//! half-written output.
//!
//! Writing a file this way must not change anything about it but its contents:
//! - **Symbolic links** are followed: the temporary file is made in the folder of the link's
//!   final target and renamed over that target, so the link stays a link (a dangling link gets
//!   its target created).
//! - **Permissions, owner and group** of an existing file are kept. A new file gets the mode a
//!   newly created file gets (0666 less the umask).
//! - **A file the user may not write** is refused (permission denied), as `cp` and shell
//!   redirection refuse it, although the folder would allow the rename.
//! - **Devices, FIFOs and other non-regular files** (`/dev/null`, `/dev/stdout`) are opened
//!   and written in place: a rename would replace the device by a regular file.
//!
//! What a rename cannot keep: a **hard link** is broken (the other names of the old file keep
//! the old contents), and extended attributes and ACLs of the old file are not copied.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The most symbolic links [`write_atomic`] follows for one path, as Linux (`MAXSYMLINKS`).
const MAX_SYMLINKS: usize = 40;

/// Why an output file could not be written. `Display` starts with the path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// The folder the output should go in does not exist. For a symbolic link, this is the
    /// folder of the link's final target.
    #[error("{}: cannot write: the folder '{}' does not exist", path.display(), folder.display())]
    NoFolder {
        /// The output path.
        path: PathBuf,
        /// The folder the file would be created in.
        folder: PathBuf,
    },
    /// The output path names a folder (or a symbolic link to one).
    #[error("{}: cannot write: it is a folder", path.display())]
    IsDirectory {
        /// The output path.
        path: PathBuf,
    },
    /// The output path is a chain of more than 40 symbolic links, or a loop of them.
    #[error("{}: cannot write: too many levels of symbolic links", path.display())]
    SymlinkLoop {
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

/// Writes a file atomically: `fill` writes the contents into a buffered temporary file in the
/// target's folder, which is then flushed, synced and renamed over the target. If `fill`
/// fails, the temporary file is removed and the target is left as it was.
///
/// The target is `path`, or, when `path` is a symbolic link (or a chain of them), the file the
/// links lead to; a relative link is read relative to the folder the link is in. The links
/// stay as they are. See the [module documentation](self) for what is kept of an existing
/// file:
/// - an existing regular file keeps its permission bits (`mode & 0o7777`), and its owner and
///   group where the process may set them (only root may give a file to another user; a
///   failure there is ignored);
/// - a new file gets mode 0666 less the process's umask, like any newly created file;
/// - an existing file that the user may not open for writing is refused;
/// - an existing target that is not a regular file (a character or block device, a FIFO) is
///   opened and written directly, without a temporary file and so without atomicity: if
///   `fill` fails, what it wrote has been written. Opening a FIFO waits for a reader; a socket
///   cannot be opened and is an [`WriteError::Io`].
///
/// A rename breaks a hard link: the file's other names keep the old contents, as with every
/// atomic writer. The checks are made before writing; a file that other processes change at
/// the same time can still be replaced as it is then.
///
/// # Errors
/// [`WriteError`] naming `path`: [`WriteError::IsDirectory`] for a folder,
/// [`WriteError::NoFolder`] when the target's folder does not exist,
/// [`WriteError::SymlinkLoop`] after 40 links, and [`WriteError::Io`] for a file the user
/// may not write or any failure of the system; an error that `fill` returns becomes
/// [`WriteError::Io`] too.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let io_err = |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    // What the path leads to as the kernel sees it. This also covers /proc's "magic" links,
    // such as /dev/stdout -> /proc/self/fd/1 -> "pipe:[1234]", whose text is no path.
    if let Ok(meta) = fs::metadata(path) {
        if !meta.is_dir() && !meta.is_file() {
            return write_in_place(path, fill);
        }
    }
    let (target, existing) = resolve_symlinks(path)?;
    if let Some(meta) = &existing {
        if meta.is_dir() {
            return Err(WriteError::IsDirectory {
                path: path.to_path_buf(),
            });
        }
        if !meta.is_file() {
            return write_in_place(&target, fill);
        }
        // Refuse what the user may not write, although the folder would let the rename
        // replace it. Opening without truncating changes nothing.
        if let Err(e) = OpenOptions::new().write(true).open(&target) {
            if e.kind() == io::ErrorKind::PermissionDenied {
                return Err(io_err(e));
            }
        }
    }
    let folder = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !folder.is_dir() {
        return Err(WriteError::NoFolder {
            path: path.to_path_buf(),
            folder,
        });
    }
    let mut builder = tempfile::Builder::new();
    builder.prefix(".luxel-").suffix(".tmp");
    #[cfg(unix)]
    if existing.is_none() {
        // The kernel applies the umask to the mode given at creation, so the new file gets
        // the mode any new file gets. (A replacement starts at tempfile's 0600 and gets the
        // old file's mode below.)
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(&folder).map_err(io_err)?;
    {
        let mut w = BufWriter::with_capacity(1 << 16, tmp.as_file());
        fill(&mut w).map_err(io_err)?;
        w.flush().map_err(io_err)?;
    }
    tmp.as_file().sync_all().map_err(io_err)?;
    if let Some(meta) = &existing {
        keep_owner_and_mode(tmp.as_file(), meta).map_err(io_err)?;
    }
    tmp.persist(&target).map_err(|e| io_err(e.error))?;
    Ok(())
}

/// Writes to a device, FIFO or pipe directly: a rename would replace it by a regular file (as
/// root, even /dev/null). There is nothing to sync and no atomicity.
fn write_in_place<F>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let io_err = |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = OpenOptions::new()
        .write(true)
        .truncate(true)
        .open(path)
        .map_err(io_err)?;
    let mut w = BufWriter::with_capacity(1 << 16, file);
    fill(&mut w).map_err(io_err)?;
    w.flush().map_err(io_err)
}

/// Follows `path` through symbolic links: returns the final target and its metadata (`None`
/// when it does not exist, as for a dangling link).
fn resolve_symlinks(path: &Path) -> Result<(PathBuf, Option<fs::Metadata>), WriteError> {
    let io_err = |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut current = path.to_path_buf();
    let mut followed = 0;
    loop {
        let meta = match fs::symlink_metadata(&current) {
            Ok(m) => m,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok((current, None)),
            Err(e) => return Err(io_err(e)),
        };
        if !meta.file_type().is_symlink() {
            return Ok((current, Some(meta)));
        }
        if followed == MAX_SYMLINKS {
            return Err(WriteError::SymlinkLoop {
                path: path.to_path_buf(),
            });
        }
        followed += 1;
        let link = fs::read_link(&current).map_err(io_err)?;
        // A relative target is relative to the folder the link is in; joining keeps the
        // folder's own path as it is, so the kernel resolves it as it would the link.
        current = match current.parent() {
            Some(folder) if link.is_relative() => folder.join(link),
            _ => link,
        };
    }
}

/// Gives the new file `file` the owner, group and permission bits of the old one.
#[cfg(unix)]
fn keep_owner_and_mode(file: &File, old: &fs::Metadata) -> io::Result<()> {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    // Only root may change the owner, and a user may set only a group they are in: keep what
    // the system allows. This comes before the mode because a change of owner clears the
    // set-user-ID and set-group-ID bits.
    let _ = std::os::unix::fs::fchown(file, Some(old.uid()), Some(old.gid()));
    // fchmod: the umask does not apply.
    file.set_permissions(fs::Permissions::from_mode(old.mode() & 0o7777))
}

/// Elsewhere there is only a read-only flag to keep, and a read-only target was refused.
#[cfg(not(unix))]
fn keep_owner_and_mode(_file: &File, _old: &fs::Metadata) -> io::Result<()> {
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[cfg(unix)]
    use std::os::unix::fs::{symlink, MetadataExt, PermissionsExt};

    fn leftovers(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[cfg(unix)]
    fn mode(p: &Path) -> u32 {
        std::fs::metadata(p).unwrap().mode() & 0o7777
    }

    #[cfg(unix)]
    fn is_symlink(p: &Path) -> bool {
        std::fs::symlink_metadata(p)
            .unwrap()
            .file_type()
            .is_symlink()
    }

    /// Whether the tests run as root, who may write any file: a new file is owned by the
    /// effective user.
    #[cfg(unix)]
    fn is_root(dir: &Path) -> bool {
        let p = dir.join("whoami");
        std::fs::File::create(&p).unwrap();
        let uid = std::fs::metadata(&p).unwrap().uid();
        std::fs::remove_file(&p).unwrap();
        uid == 0
    }

    /// `/dev/stdout` on a pipe is a link to /proc/self/fd/1, whose text ("pipe:[1234]") is no
    /// path: it is written in place, through the kernel's resolution.
    #[cfg(target_os = "linux")]
    #[test]
    fn dev_stdout_on_a_pipe_is_written_in_place() {
        let d = tempfile::tempdir().unwrap();
        let fifo = d.path().join("pipe");
        if !std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success())
        {
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        // A link whose text names no file, as /proc's magic links do, pointing through the
        // kernel's view to the FIFO: the FIFO is named by the link's metadata.
        let link = d.path().join("out");
        symlink(&fifo, &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"through")).unwrap();
        assert_eq!(reader.join().unwrap(), b"through");
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
    }

    #[test]
    fn writes_whole_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.txt");
        write_atomic(&p, |w| w.write_all(b"hello")).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hello");
        assert_eq!(leftovers(d.path()), ["out.txt"]);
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
        assert_eq!(leftovers(d.path()), ["out.txt"]);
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

    #[cfg(unix)]
    #[test]
    fn overwrite_keeps_permissions() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("secret.txt");
        std::fs::write(&p, b"old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_atomic(&p, |w| w.write_all(b"new")).unwrap();
        assert_eq!(mode(&p), 0o600);
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        // Wider and unusual modes too, the umask notwithstanding.
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o751)).unwrap();
        write_atomic(&p, |w| w.write_all(b"newer")).unwrap();
        assert_eq!(mode(&p), 0o751);
        assert_eq!(std::fs::read(&p).unwrap(), b"newer");
        assert_eq!(leftovers(d.path()), ["secret.txt"]);
    }

    #[cfg(unix)]
    #[test]
    fn overwrite_keeps_owner_and_group_where_allowed() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("owned.txt");
        std::fs::write(&p, b"old").unwrap();
        let (uid, gid) = if is_root(d.path()) {
            // Root may give the file away, and the rewrite must give it back to that owner.
            std::os::unix::fs::chown(&p, Some(1234), Some(5678)).unwrap();
            (1234, 5678)
        } else {
            let m = std::fs::metadata(&p).unwrap();
            (m.uid(), m.gid())
        };
        write_atomic(&p, |w| w.write_all(b"new")).unwrap();
        let m = std::fs::metadata(&p).unwrap();
        assert_eq!((m.uid(), m.gid()), (uid, gid));
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
    }

    #[cfg(unix)]
    #[test]
    fn new_file_follows_umask() {
        let d = tempfile::tempdir().unwrap();
        let reference = d.path().join("reference.txt");
        std::fs::File::create(&reference).unwrap();
        let p = d.path().join("new.txt");
        write_atomic(&p, |w| w.write_all(b"x")).unwrap();
        assert_eq!(mode(&p), mode(&reference));
        // Not tempfile's private 0600, unless the umask really is 077.
        assert_eq!(mode(&p) & 0o600, 0o600);
    }

    #[cfg(unix)]
    #[test]
    fn writes_through_symlink_to_target() {
        let d = tempfile::tempdir().unwrap();
        let target = d.path().join("target.txt");
        let link = d.path().join("link.txt");
        std::fs::write(&target, b"old").unwrap();
        std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o640)).unwrap();
        symlink(&target, &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"new")).unwrap();
        assert!(is_symlink(&link));
        assert_eq!(std::fs::read_link(&link).unwrap(), target);
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert_eq!(mode(&target), 0o640);
        assert_eq!(leftovers(d.path()), ["link.txt", "target.txt"]);
    }

    #[cfg(unix)]
    #[test]
    fn relative_symlink_chain_is_followed() {
        // out.txt -> sub/middle, and sub/middle -> real.txt, relative to sub/.
        let d = tempfile::tempdir().unwrap();
        let sub = d.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        std::fs::write(sub.join("real.txt"), b"old").unwrap();
        symlink("real.txt", sub.join("middle")).unwrap();
        symlink("sub/middle", d.path().join("out.txt")).unwrap();
        write_atomic(&d.path().join("out.txt"), |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(sub.join("real.txt")).unwrap(), b"new");
        assert!(is_symlink(&d.path().join("out.txt")));
        assert!(is_symlink(&sub.join("middle")));
        // The temporary file was made next to the target, and is gone.
        assert_eq!(leftovers(d.path()), ["out.txt", "sub"]);
        assert_eq!(leftovers(&sub), ["middle", "real.txt"]);
    }

    #[cfg(unix)]
    #[test]
    fn dangling_symlink_creates_target() {
        let d = tempfile::tempdir().unwrap();
        let link = d.path().join("link.txt");
        symlink("made.txt", &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"new")).unwrap();
        assert!(is_symlink(&link));
        assert_eq!(std::fs::read(d.path().join("made.txt")).unwrap(), b"new");
        // A dangling link into a missing folder names that folder.
        let far = d.path().join("far.txt");
        symlink("nope/made.txt", &far).unwrap();
        let e = write_atomic(&far, |w| w.write_all(b"x")).unwrap_err();
        match &e {
            WriteError::NoFolder { path, folder } => {
                assert_eq!(path, &far);
                assert_eq!(folder, &d.path().join("nope"));
            }
            _ => panic!("{e}"),
        }
        assert!(is_symlink(&far));
    }

    #[cfg(unix)]
    #[test]
    fn symlink_loop_is_an_error() {
        let d = tempfile::tempdir().unwrap();
        let a = d.path().join("a");
        symlink("b", &a).unwrap();
        symlink("a", d.path().join("b")).unwrap();
        let e = write_atomic(&a, |w| w.write_all(b"x")).unwrap_err();
        assert!(matches!(e, WriteError::SymlinkLoop { .. }), "{e}");
        assert_eq!(
            e.to_string(),
            format!(
                "{}: cannot write: too many levels of symbolic links",
                a.display()
            )
        );
        assert!(is_symlink(&a));
        // 40 links are followed, as by the kernel; the 41st is too many.
        for i in 0..41 {
            symlink(format!("l{}", i + 1), d.path().join(format!("l{i}"))).unwrap();
        }
        let e = write_atomic(&d.path().join("l0"), |w| w.write_all(b"x")).unwrap_err();
        assert!(matches!(e, WriteError::SymlinkLoop { .. }), "{e}");
        write_atomic(&d.path().join("l1"), |w| w.write_all(b"x")).unwrap();
        assert_eq!(std::fs::read(d.path().join("l41")).unwrap(), b"x");
    }

    #[cfg(unix)]
    #[test]
    fn read_only_target_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("ro.txt");
        std::fs::write(&p, b"old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o444)).unwrap();
        let r = write_atomic(&p, |w| w.write_all(b"new"));
        if is_root(d.path()) {
            // Root may write any file, as `cp` would: the contents change, the mode stays.
            r.unwrap();
            assert_eq!(std::fs::read(&p).unwrap(), b"new");
        } else {
            let e = r.unwrap_err();
            match &e {
                WriteError::Io { source, .. } => {
                    assert_eq!(source.kind(), io::ErrorKind::PermissionDenied);
                }
                _ => panic!("{e}"),
            }
            assert!(
                e.to_string().ends_with("cannot write: permission denied"),
                "{e}"
            );
            assert_eq!(std::fs::read(&p).unwrap(), b"old");
        }
        assert_eq!(mode(&p), 0o444);
        assert_eq!(leftovers(d.path()), ["ro.txt"]);
    }

    #[cfg(unix)]
    #[test]
    fn device_target_is_written_directly() {
        use std::os::unix::fs::FileTypeExt;
        let d = tempfile::tempdir().unwrap();
        let link = d.path().join("null");
        symlink("/dev/null", &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"discarded")).unwrap();
        let dev = std::fs::metadata("/dev/null").unwrap();
        assert!(dev.file_type().is_char_device());
        assert!(is_symlink(&link));
        assert_eq!(leftovers(d.path()), ["null"]);
    }

    #[cfg(unix)]
    #[test]
    fn fifo_target_is_written_directly() {
        use std::os::unix::fs::FileTypeExt;
        let d = tempfile::tempdir().unwrap();
        let fifo = d.path().join("pipe");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        // Opening a FIFO for writing waits for a reader.
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write_atomic(&fifo, |w| w.write_all(b"through the pipe")).unwrap();
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
        assert_eq!(leftovers(d.path()), ["pipe"]);
    }
}
