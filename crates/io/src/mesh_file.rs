//! Reading and writing mesh files by path, choosing the format from the extension (or, for
//! bytes without a name, from the content).
//!
//! # What a mesh file may make luxel read
//! Only the file the caller names, and, for OBJ, the material libraries its `mtllib`
//! statements name, under these rules (a path inside a file is not trusted):
//! - A material library is resolved relative to the OBJ file's folder (`\` is read as `/`, as
//!   exporters on Windows write it). By default it must stay inside that folder: an absolute
//!   path, a `..` that climbs out of the folder, or a symbolic link that leads out of it is
//!   skipped with a warning naming it. [`MeshReadOptions::allow_outside_paths`] (the CLI's
//!   `--allow-outside-paths`) lifts this for files the user trusts.
//! - It must be a regular file: a device (`/dev/zero`), a FIFO, a socket or a folder is
//!   skipped with a warning, without blocking (it is opened non-blocking, then checked).
//! - It is read up to [`MeshReadOptions::max_material_library_bytes`] (16 MiB by default); a
//!   larger one is skipped with a warning.
//! - Its warnings are capped at [`crate::mtl::MAX_WARNINGS`] per file, then counted.
//! - Each distinct library is read once, and at most [`MAX_MATERIAL_LIBRARIES`] of them per
//!   OBJ file, so that a small file cannot make luxel read a large library again and again.
//!
//! The named mesh file itself may be a regular file or a FIFO (`<(cat a.obj)`); a device or a
//! socket is refused with an error (standard input is read with `-` in the CLI).

use crate::atomic::{write_atomic, WriteError};
use crate::error::Location;
use crate::mtl::{read_mtl, MtlMaterial};
use crate::obj::{read_obj, write_obj, ObjError};
use crate::ply::{read_ply, write_ply, PlyError, PlyWriteOptions};
use luxel_geometry::PolyMesh;
use std::io::{self, Read};
use std::path::{Component, Path, PathBuf};

/// The most distinct material libraries read for one OBJ file; the rest are named in one
/// warning.
pub const MAX_MATERIAL_LIBRARIES: usize = 64;

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply,
}

impl MeshFormat {
    /// The format named by a path's extension (`.obj`, `.ply`, any case), if any.
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Self::Obj),
            "ply" => Some(Self::Ply),
            _ => None,
        }
    }

    /// The format of file contents: PLY if they start with the `ply` magic line (after an
    /// optional UTF-8 byte-order mark), else OBJ.
    #[must_use]
    pub fn sniff(bytes: &[u8]) -> Self {
        let bytes = crate::text::strip_bom(bytes);
        if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
            Self::Ply
        } else {
            Self::Obj
        }
    }

    /// The usual extension, without the dot.
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            Self::Obj => "obj",
            Self::Ply => "ply",
        }
    }

    /// The format's name for messages: `OBJ` or `PLY`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Obj => "OBJ",
            Self::Ply => "PLY",
        }
    }
}

/// A mesh read from a file, with what the reader noticed.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshFile {
    /// The mesh.
    pub mesh: PolyMesh,
    /// The format it was read as.
    pub format: MeshFormat,
    /// Materials from the OBJ's `mtllib` files that could be read (empty for PLY).
    pub materials: Vec<MtlMaterial>,
    /// Warnings, each already prefixed with its file and place (`path:line:col: ...`).
    pub warnings: Vec<String>,
}

/// Options for [`read_mesh_with`]; the default is what [`read_mesh`] does.
#[derive(Clone, Debug)]
pub struct MeshReadOptions {
    /// Read the file as this format whatever its extension (default `None`: by extension).
    pub format: Option<MeshFormat>,
    /// Let `mtllib` paths point outside the OBJ file's folder (absolute paths, `..`, links
    /// that lead out). Default `false`: such libraries are skipped with a warning.
    pub allow_outside_paths: bool,
    /// The largest material library read, in bytes (default 16 MiB); larger ones are skipped
    /// with a warning.
    pub max_material_library_bytes: u64,
}

impl Default for MeshReadOptions {
    fn default() -> Self {
        Self {
            format: None,
            allow_outside_paths: false,
            max_material_library_bytes: 16 << 20,
        }
    }
}

/// Why a mesh file could not be read. `Display` gives `path:line:col: message` (text
/// formats), `path: byte N: message` (binary PLY) or `path: message`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{}: {}", path.display(), crate::describe_io_error(source))]
    Io {
        /// The path.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The path names a folder.
    #[error("{}: is a folder, expected a mesh file", path.display())]
    IsDirectory {
        /// The path.
        path: PathBuf,
    },
    /// The path names a device or a socket, which is no mesh file (and may never end).
    #[error("{}: is {what}, expected a mesh file (use '-' to read standard input)", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// "a character device", "a block device" or "a socket".
        what: &'static str,
    },
    /// The extension names no supported format.
    #[error("{}: unknown mesh format '{ext}': expected .obj or .ply", path.display())]
    UnknownFormat {
        /// The path.
        path: PathBuf,
        /// The extension found (may be empty).
        ext: String,
    },
    /// The OBJ file is malformed.
    #[error("{}", located(path, source.location(), source))]
    Obj {
        /// The path.
        path: PathBuf,
        /// The parse error.
        source: ObjError,
    },
    /// The PLY file is malformed.
    #[error("{}", located(path, Some(source.location()), source))]
    Ply {
        /// The path.
        path: PathBuf,
        /// The parse error.
        source: PlyError,
    },
}

impl ReadError {
    /// The place in the file, where the error has one.
    #[must_use]
    pub fn location(&self) -> Option<Location> {
        match self {
            ReadError::Obj { source, .. } => source.location(),
            ReadError::Ply { source, .. } => Some(source.location()),
            _ => None,
        }
    }
}

/// Joins a path and an error whose `Display` starts with its location: `path:3:4: ...` for
/// text places, `path: byte 9: ...` otherwise.
fn located(path: &Path, loc: Option<Location>, e: &dyn std::fmt::Display) -> String {
    match loc {
        Some(Location::Text { .. }) => format!("{}:{e}", path.display()),
        _ => format!("{}: {e}", path.display()),
    }
}

/// Reads a mesh file with the default [`MeshReadOptions`]: OBJ or PLY by extension, and for
/// OBJ the `mtllib` files inside its folder (see the [module docs](self)).
///
/// # Errors
/// See [`read_mesh_with`].
pub fn read_mesh(path: &Path) -> Result<MeshFile, ReadError> {
    read_mesh_with(path, &MeshReadOptions::default())
}

/// Reads a mesh file. The format is `options.format`, or else the extension's. For OBJ, the
/// material libraries are read under the rules of the [module docs](self); one that is
/// missing, outside the folder, not a regular file, too large or malformed becomes a warning.
///
/// Large regular files are memory-mapped rather than copied, so peak memory stays close to
/// the mesh's own size.
///
/// # Errors
/// [`ReadError`] naming the path and, for malformed content, the place.
pub fn read_mesh_with(path: &Path, options: &MeshReadOptions) -> Result<MeshFile, ReadError> {
    let format = match options.format {
        Some(f) => f,
        None => MeshFormat::from_path(path).ok_or_else(|| {
            if path.is_dir() {
                ReadError::IsDirectory {
                    path: path.to_path_buf(),
                }
            } else {
                ReadError::UnknownFormat {
                    path: path.to_path_buf(),
                    ext: path
                        .extension()
                        .map(|e| e.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                }
            }
        })?,
    };
    let bytes = read_input(path).map_err(|e| e.into_read_error(path))?;
    let mut file = parse_mesh(&bytes, format, path)?;
    drop(bytes);
    if format == MeshFormat::Obj {
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        // Each distinct library once, and at most MAX_MATERIAL_LIBRARIES of them: a small
        // file naming one large library a million times must not read it a million times.
        let mut seen = std::collections::HashSet::new();
        let libs: Vec<String> = file
            .mesh
            .material_libs()
            .iter()
            .filter(|l| seen.insert(l.as_str()))
            .cloned()
            .collect();
        for lib in libs.iter().take(MAX_MATERIAL_LIBRARIES) {
            load_material_library(folder, path, lib, options, &mut file);
        }
        if libs.len() > MAX_MATERIAL_LIBRARIES {
            file.warnings.push(format!(
                "{}: {} more material libraries not read (at most {MAX_MATERIAL_LIBRARIES} per \
                 file)",
                path.display(),
                libs.len() - MAX_MATERIAL_LIBRARIES
            ));
        }
    }
    Ok(file)
}

/// Reads one `mtllib` into `file`'s materials, or explains in a warning why not.
fn load_material_library(
    folder: &Path,
    obj: &Path,
    lib: &str,
    options: &MeshReadOptions,
    file: &mut MeshFile,
) {
    let mtl_path = match resolve_library(folder, lib, options.allow_outside_paths) {
        Ok(p) => p,
        Err(why) => {
            file.warnings.push(format!(
                "{}: material library '{lib}' skipped: {why}",
                obj.display()
            ));
            return;
        }
    };
    let bytes = match read_regular_file(&mtl_path, options.max_material_library_bytes) {
        Ok(b) => b,
        Err(why) => {
            file.warnings.push(format!(
                "{}: material library not read: {why}",
                mtl_path.display()
            ));
            return;
        }
    };
    match read_mtl(&bytes) {
        Ok(d) => {
            file.materials.extend(d.materials);
            let shown = d.warnings.len();
            file.warnings.extend(
                d.warnings
                    .into_iter()
                    .map(|(at, m)| format!("{}:{at}: {m}", mtl_path.display())),
            );
            if d.warning_count > shown {
                file.warnings.push(format!(
                    "{}: {} more warnings not shown",
                    mtl_path.display(),
                    d.warning_count - shown
                ));
            }
        }
        Err(e) => file.warnings.push(format!(
            "{}:{e}; material library not read",
            mtl_path.display()
        )),
    }
}

/// The path of material library `lib` (as written in an OBJ file in `folder`), or why it is
/// not read: it leaves the folder (absolute, `..` above the folder, or a link out of it) and
/// `allow_outside` is false.
fn resolve_library(folder: &Path, lib: &str, allow_outside: bool) -> Result<PathBuf, String> {
    resolve_inside(folder, lib, allow_outside, "the OBJ file's folder")
}

/// The path of `rel`, as written in a file in `folder` (`\` read as `/`), or why it is not
/// read: it leaves `folder` (absolute, `..` above the folder, or a link out of it) and
/// `allow_outside` is false. `place` names the folder in the message.
pub(crate) fn resolve_inside(
    folder: &Path,
    rel: &str,
    allow_outside: bool,
    place: &str,
) -> Result<PathBuf, String> {
    let rel = PathBuf::from(rel.replace('\\', "/"));
    if allow_outside {
        return Ok(folder.join(rel));
    }
    let refuse = |why: &str| {
        Err(format!(
            "{why}, outside {place} (pass --allow-outside-paths to read it)"
        ))
    };
    let mut depth = 0usize;
    for c in rel.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => {
                if depth == 0 {
                    return refuse("its path climbs out with '..'");
                }
                depth -= 1;
            }
            Component::RootDir | Component::Prefix(_) => {
                return refuse("it is an absolute path");
            }
        }
    }
    let path = folder.join(&rel);
    // A link inside the folder may still lead out of it: compare the real paths.
    if let (Ok(real), Ok(real_folder)) = (path.canonicalize(), folder.canonicalize()) {
        if !real.starts_with(&real_folder) {
            return refuse(&format!("it leads to {}", real.display()));
        }
    }
    Ok(path)
}

/// Opens `path` without blocking (a FIFO would otherwise wait for a writer), checks that it is
/// a regular file, and reads at most `limit` bytes of it.
fn read_regular_file(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY);
    }
    let file = options
        .open(path)
        .map_err(|e| crate::describe_io_error(&e))?;
    let meta = file.metadata().map_err(|e| crate::describe_io_error(&e))?;
    if meta.is_dir() {
        return Err("it is a folder".into());
    }
    if !meta.is_file() {
        return Err(format!(
            "it is {}, not a regular file",
            special_kind(&meta).unwrap_or("not a regular file")
        ));
    }
    if meta.len() > limit {
        return Err(format!(
            "it is {} bytes, more than the limit of {limit} bytes for a material library",
            meta.len()
        ));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| crate::describe_io_error(&e))?;
    if bytes.len() as u64 > limit {
        return Err(format!(
            "it grew past the limit of {limit} bytes for a material library while being read"
        ));
    }
    Ok(bytes)
}

/// What a non-regular file is, in words ("a character device", ...), or `None` for a regular
/// file, a folder or a FIFO.
fn special_kind(meta: &std::fs::Metadata) -> Option<&'static str> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
        if t.is_fifo() {
            return Some("a FIFO");
        }
    }
    let _ = meta;
    None
}

/// Parses mesh bytes in the given format; `name` is used in messages (`-` for stdin).
///
/// # Errors
/// [`ReadError::Obj`] or [`ReadError::Ply`] naming `name` and the place.
pub fn parse_mesh(bytes: &[u8], format: MeshFormat, name: &Path) -> Result<MeshFile, ReadError> {
    match format {
        MeshFormat::Obj => {
            let d = read_obj(bytes).map_err(|source| ReadError::Obj {
                path: name.to_path_buf(),
                source,
            })?;
            let mut warnings: Vec<String> = d
                .warnings
                .iter()
                .map(|w| format!("{}:{w}", name.display()))
                .collect();
            if d.warning_count > d.warnings.len() {
                warnings.push(format!(
                    "{}: {} more warnings not shown",
                    name.display(),
                    d.warning_count - d.warnings.len()
                ));
            }
            Ok(MeshFile {
                mesh: d.mesh,
                format,
                materials: Vec::new(),
                warnings,
            })
        }
        MeshFormat::Ply => {
            let mesh = read_ply(bytes).map_err(|source| ReadError::Ply {
                path: name.to_path_buf(),
                source,
            })?;
            Ok(MeshFile {
                mesh,
                format,
                materials: Vec::new(),
                warnings: Vec::new(),
            })
        }
    }
}

/// A file's bytes: memory-mapped when large, read into memory when small.
pub(crate) enum Bytes {
    Mapped(memmap2::Mmap),
    Owned(Vec<u8>),
}

impl core::ops::Deref for Bytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Bytes::Mapped(m) => m,
            Bytes::Owned(v) => v,
        }
    }
}

/// Why [`read_input`] gave no bytes; each reader turns it into its own error type, which
/// names the path.
#[derive(Debug)]
pub(crate) enum InputError {
    /// Opening or reading failed.
    Io(io::Error),
    /// The path names a folder.
    IsDirectory,
    /// The path names a device or a socket ("a character device", ...).
    NotAFile(&'static str),
}

impl InputError {
    /// The mesh reader's error for this failure.
    fn into_read_error(self, path: &Path) -> ReadError {
        let path = path.to_path_buf();
        match self {
            InputError::Io(source) => ReadError::Io { path, source },
            InputError::IsDirectory => ReadError::IsDirectory { path },
            InputError::NotAFile(what) => ReadError::NotAFile { path, what },
        }
    }
}

/// The bytes of a file the caller named: a regular file (mapped when large) or a FIFO (read
/// to its end); a folder, a device or a socket is an error. The mesh and array readers share
/// it.
pub(crate) fn read_input(path: &Path) -> Result<Bytes, InputError> {
    // Check before opening (opening some devices has effects; a FIFO is opened on purpose),
    // and again on the opened file, which may not be the one checked.
    if let Ok(meta) = std::fs::metadata(path) {
        check_input_kind(&meta)?;
    }
    let file = std::fs::File::open(path).map_err(InputError::Io)?;
    let meta = file.metadata().map_err(InputError::Io)?;
    check_input_kind(&meta)?;
    if meta.is_file() && meta.len() >= 1 << 20 {
        // SAFETY: the map is read-only and lives only while the file is parsed. Another
        // process truncating the file meanwhile could fault (SIGBUS); that is the accepted
        // trade-off of mapping, as in ripgrep, for not copying large files into memory.
        let map = unsafe { memmap2::Mmap::map(&file) }.map_err(InputError::Io)?;
        Ok(Bytes::Mapped(map))
    } else {
        let mut v = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
        (&file).read_to_end(&mut v).map_err(InputError::Io)?;
        Ok(Bytes::Owned(v))
    }
}

/// Refuses a folder, a device or a socket as a file to read.
fn check_input_kind(meta: &std::fs::Metadata) -> Result<(), InputError> {
    if meta.is_dir() {
        return Err(InputError::IsDirectory);
    }
    match special_kind(meta).filter(|&w| w != "a FIFO") {
        Some(what) => Err(InputError::NotAFile(what)),
        None => Ok(()),
    }
}

/// Options for [`write_mesh`].
#[derive(Clone, Debug, Default)]
pub struct MeshWriteOptions {
    /// PLY encoding and colour type (ignored for OBJ).
    pub ply: PlyWriteOptions,
}

/// Writes `mesh` to `path` atomically in `format` (see [`write_atomic`]).
///
/// # Errors
/// [`WriteError`] naming the path; a mesh that `format` cannot write faithfully (an OBJ name
/// that would not read back) is refused before the file is touched.
pub fn write_mesh(
    path: &Path,
    mesh: &PolyMesh,
    format: MeshFormat,
    options: &MeshWriteOptions,
) -> Result<(), WriteError> {
    write_atomic(path, |w| encode_mesh(w, mesh, format, options))
}

/// Writes `mesh` in `format` to any writer (for example stdout).
///
/// # Errors
/// Any error of `out`, with its kind kept (a closed pipe is `BrokenPipe`); a mesh the format
/// cannot write is `InvalidInput`, before anything is written.
pub fn encode_mesh(
    out: &mut dyn io::Write,
    mesh: &PolyMesh,
    format: MeshFormat,
    options: &MeshWriteOptions,
) -> io::Result<()> {
    match format {
        MeshFormat::Obj => write_obj(mesh, out).map_err(io::Error::from),
        MeshFormat::Ply => write_ply(mesh, out, &options.ply).map_err(io::Error::from),
    }
}

/// What of `mesh` writing it as `format` would not keep, one item per kind ("3 polylines",
/// "2 groups", ...); empty when nothing is lost. Callers warn with it, so that a conversion
/// never drops data silently.
///
/// PLY has no place for polylines, points, object/group/smoothing-group/material ranges,
/// material libraries or vertex weights; OBJ cannot store vertex weights together with colours,
/// nor alphas without colours.
#[must_use]
pub fn unsupported_by(mesh: &PolyMesh, format: MeshFormat) -> Vec<String> {
    fn count(n: usize, one: &str, many: &str) -> Option<String> {
        match n {
            0 => None,
            1 => Some(format!("1 {one}")),
            n => Some(format!("{n} {many}")),
        }
    }
    let mut out = Vec::new();
    match format {
        MeshFormat::Ply => {
            out.extend(count(mesh.num_lines(), "polyline (l)", "polylines (l)"));
            out.extend(count(mesh.points().len(), "point (p)", "points (p)"));
            out.extend(count(mesh.objects().len(), "object (o)", "objects (o)"));
            out.extend(count(mesh.groups().len(), "group (g)", "groups (g)"));
            out.extend(count(
                mesh.smoothing_groups().len(),
                "smoothing group (s)",
                "smoothing groups (s)",
            ));
            out.extend(count(
                mesh.materials().len(),
                "material range (usemtl)",
                "material ranges (usemtl)",
            ));
            out.extend(count(
                mesh.material_libs().len(),
                "material library (mtllib)",
                "material libraries (mtllib)",
            ));
            if mesh.weights().is_some() {
                out.push("vertex weights (w)".into());
            }
            out.extend(count(
                mesh.edge_sharpness().len(),
                "crease tag (t crease)",
                "crease tags (t crease)",
            ));
            out.extend(count(
                mesh.vertex_sharpness().len(),
                "corner tag (t corner)",
                "corner tags (t corner)",
            ));
        }
        MeshFormat::Obj => {
            if mesh.weights().is_some() && mesh.colors().is_some() {
                out.push("vertex weights (OBJ holds a weight or a colour per vertex)".into());
            }
            if mesh.alphas().is_some() && mesh.colors().is_none() {
                out.push("vertex alphas (OBJ stores alpha only after a colour)".into());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_geometry::{FaceRange, PolyMeshParts};
    use luxel_math::Point3;

    fn triangle_obj(extra: &str) -> String {
        format!("{extra}v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    }

    #[test]
    fn library_paths_outside_the_folder_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let folder = d.path();
        for (lib, why) in [
            ("/etc/passwd", "absolute"),
            ("../x.mtl", "climbs"),
            ("a/../../x.mtl", "climbs"),
            ("..\\..\\x.mtl", "climbs"),
        ] {
            let e = resolve_library(folder, lib, false).unwrap_err();
            assert!(e.contains(why), "{lib}: {e}");
            assert!(e.contains("--allow-outside-paths"), "{e}");
            assert!(resolve_library(folder, lib, true).is_ok());
        }
        assert_eq!(
            resolve_library(folder, "sub/../m.mtl", false).unwrap(),
            folder.join("sub/../m.mtl")
        );
        assert_eq!(
            resolve_library(folder, "tex\\m.mtl", false).unwrap(),
            folder.join("tex/m.mtl")
        );
    }

    #[cfg(unix)]
    #[test]
    fn link_leading_out_of_the_folder_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let inner = d.path().join("obj");
        std::fs::create_dir(&inner).unwrap();
        std::fs::write(d.path().join("secret.mtl"), "newmtl s\n").unwrap();
        std::os::unix::fs::symlink(d.path().join("secret.mtl"), inner.join("m.mtl")).unwrap();
        let e = resolve_library(&inner, "m.mtl", false).unwrap_err();
        assert!(e.contains("it leads to"), "{e}");
        // A link that stays inside is fine.
        std::fs::write(inner.join("real.mtl"), "newmtl r\n").unwrap();
        std::os::unix::fs::symlink(inner.join("real.mtl"), inner.join("ok.mtl")).unwrap();
        assert!(resolve_library(&inner, "ok.mtl", false).is_ok());
    }

    /// The review's reproduction: `mtllib /dev/zero` read until memory ran out, a FIFO hung.
    /// Devices and FIFOs are refused without blocking, large files by size.
    #[cfg(unix)]
    #[test]
    fn mtllib_devices_fifos_and_huge_files_are_not_read() {
        let e = read_regular_file(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.contains("a character device"), "{e}");
        let d = tempfile::tempdir().unwrap();
        let fifo = d.path().join("pipe.mtl");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success());
        if made {
            // No writer: a blocking open would hang here.
            let e = read_regular_file(&fifo, 1 << 20).unwrap_err();
            assert!(e.contains("a FIFO"), "{e}");
        }
        let big = d.path().join("big.mtl");
        std::fs::write(&big, vec![b'#'; 2000]).unwrap();
        let e = read_regular_file(&big, 1000).unwrap_err();
        assert!(e.contains("2000 bytes, more than the limit of 1000"), "{e}");
        assert_eq!(read_regular_file(&big, 2000).unwrap().len(), 2000);
    }

    #[test]
    fn obj_with_hostile_mtllib_reads_with_warnings() {
        let d = tempfile::tempdir().unwrap();
        let obj = d.path().join("m.obj");
        std::fs::write(
            &obj,
            triangle_obj("mtllib /etc/passwd ../up.mtl missing.mtl good.mtl\n"),
        )
        .unwrap();
        std::fs::write(d.path().join("good.mtl"), "newmtl g\nKd 1 0 0\n").unwrap();
        let f = read_mesh(&obj).unwrap();
        assert_eq!(f.materials.len(), 1);
        assert_eq!(f.materials[0].name, "g");
        assert_eq!(f.warnings.len(), 3, "{:#?}", f.warnings);
        assert!(f.warnings[0].contains("'/etc/passwd' skipped: it is an absolute path"));
        assert!(f.warnings[1].contains("'../up.mtl' skipped"));
        assert!(f.warnings[2].contains("missing.mtl: material library not read: no such file"));
    }

    #[test]
    fn mtl_warnings_are_capped_per_file() {
        let d = tempfile::tempdir().unwrap();
        let obj = d.path().join("m.obj");
        std::fs::write(&obj, triangle_obj("mtllib noisy.mtl\n")).unwrap();
        let noisy: String = (0..250).map(|i| format!("bogus{i}\n")).collect();
        std::fs::write(d.path().join("noisy.mtl"), format!("newmtl n\n{noisy}")).unwrap();
        let f = read_mesh(&obj).unwrap();
        assert_eq!(f.warnings.len(), crate::mtl::MAX_WARNINGS + 1);
        assert!(f
            .warnings
            .last()
            .unwrap()
            .ends_with("150 more warnings not shown"));
    }

    /// A small OBJ naming one library many times (or very many libraries) reads each once and
    /// at most MAX_MATERIAL_LIBRARIES in all.
    #[test]
    fn material_libraries_are_read_once_and_capped() {
        let d = tempfile::tempdir().unwrap();
        let obj = d.path().join("m.obj");
        let many: String = (0..100).map(|i| format!(" lib{i}.mtl")).collect();
        std::fs::write(
            &obj,
            triangle_obj(&format!(
                "mtllib good.mtl good.mtl\nmtllib good.mtl{many}\n"
            )),
        )
        .unwrap();
        std::fs::write(d.path().join("good.mtl"), "newmtl g\n").unwrap();
        let f = read_mesh(&obj).unwrap();
        assert_eq!(f.materials.len(), 1, "read once");
        // good.mtl and 63 missing libraries are tried, then one warning for the other 37.
        assert_eq!(
            f.warnings.len(),
            MAX_MATERIAL_LIBRARIES - 1 + 1,
            "{:#?}",
            f.warnings
        );
        assert!(f
            .warnings
            .last()
            .unwrap()
            .ends_with("37 more material libraries not read (at most 64 per file)"));
    }

    #[test]
    fn format_option_overrides_the_extension() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("mesh.txt");
        std::fs::write(&p, triangle_obj("")).unwrap();
        assert!(matches!(
            read_mesh(&p),
            Err(ReadError::UnknownFormat { .. })
        ));
        let options = MeshReadOptions {
            format: Some(MeshFormat::Obj),
            ..MeshReadOptions::default()
        };
        assert_eq!(read_mesh_with(&p, &options).unwrap().mesh.num_faces(), 1);
        let as_ply = MeshReadOptions {
            format: Some(MeshFormat::Ply),
            ..MeshReadOptions::default()
        };
        assert!(matches!(
            read_mesh_with(&p, &as_ply),
            Err(ReadError::Ply { .. })
        ));
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_not_mesh_files() {
        let options = MeshReadOptions {
            format: Some(MeshFormat::Obj),
            ..MeshReadOptions::default()
        };
        let e = read_mesh_with(Path::new("/dev/zero"), &options).unwrap_err();
        assert!(matches!(e, ReadError::NotAFile { .. }), "{e}");
        assert_eq!(
            e.to_string(),
            "/dev/zero: is a character device, expected a mesh file (use '-' to read standard \
             input)"
        );
    }

    #[test]
    fn sniff_skips_a_byte_order_mark() {
        assert_eq!(
            MeshFormat::sniff(b"\xEF\xBB\xBFply\nformat"),
            MeshFormat::Ply
        );
        assert_eq!(MeshFormat::sniff(b"v 1 2 3\n"), MeshFormat::Obj);
    }

    #[test]
    fn unsupported_parts_are_named() {
        let mut p = PolyMeshParts {
            positions: vec![Point3::ZERO; 3],
            ..PolyMeshParts::default()
        };
        p.push_face(&[0, 1, 2]);
        p.push_line(&[0, 1]);
        p.points = vec![2];
        p.groups = vec![
            FaceRange {
                name: "a".into(),
                start: 0,
            },
            FaceRange {
                name: "b".into(),
                start: 1,
            },
        ];
        p.materials = vec![FaceRange {
            name: "m".into(),
            start: 0,
        }];
        p.weights = Some(vec![1.0; 3]);
        p.alphas = Some(vec![1.0; 3]);
        let m = PolyMesh::from_parts(p).unwrap();
        assert_eq!(
            unsupported_by(&m, MeshFormat::Ply),
            [
                "1 polyline (l)",
                "1 point (p)",
                "2 groups (g)",
                "1 material range (usemtl)",
                "vertex weights (w)"
            ]
        );
        assert_eq!(
            unsupported_by(&m, MeshFormat::Obj),
            ["vertex alphas (OBJ stores alpha only after a colour)"]
        );
    }
}
