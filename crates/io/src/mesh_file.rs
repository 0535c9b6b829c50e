//! Reading and writing mesh files by path, choosing the format from the extension (or, for
//! bytes without a name, from the content).

use crate::atomic::{write_atomic, WriteError};
use crate::error::Location;
use crate::mtl::{read_mtl, MtlMaterial};
use crate::obj::{read_obj, write_obj, ObjError};
use crate::ply::{read_ply, write_ply, PlyError, PlyWriteOptions};
use luxel_geometry::PolyMesh;
use std::io;
use std::path::{Path, PathBuf};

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

    /// The format of file contents: PLY if they start with the `ply` magic line, else OBJ.
    #[must_use]
    pub fn sniff(bytes: &[u8]) -> Self {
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

/// Reads a mesh file, choosing OBJ or PLY by extension. For OBJ, the `mtllib` files next to
/// it are read too; one that is missing or malformed becomes a warning.
///
/// Large files are memory-mapped rather than copied, so peak memory stays close to the
/// mesh's own size.
///
/// # Errors
/// [`ReadError`] naming the path and, for malformed content, the place.
pub fn read_mesh(path: &Path) -> Result<MeshFile, ReadError> {
    if path.is_dir() {
        return Err(ReadError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    let format = MeshFormat::from_path(path).ok_or_else(|| ReadError::UnknownFormat {
        path: path.to_path_buf(),
        ext: path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default(),
    })?;
    let bytes = read_bytes(path)?;
    let mut file = parse_mesh(&bytes, format, path)?;
    if format == MeshFormat::Obj {
        let folder = path.parent().unwrap_or(Path::new(""));
        for lib in &file.mesh.material_libs {
            let mtl_path = folder.join(lib);
            match std::fs::read(&mtl_path) {
                Ok(b) => match read_mtl(&b) {
                    Ok(d) => {
                        file.materials.extend(d.materials);
                        file.warnings.extend(
                            d.warnings
                                .into_iter()
                                .map(|(at, m)| format!("{}:{at}: {m}", mtl_path.display())),
                        );
                    }
                    Err(e) => file.warnings.push(format!("{}:{e}", mtl_path.display())),
                },
                Err(e) => file.warnings.push(format!(
                    "{}: material library not read: {}",
                    mtl_path.display(),
                    crate::describe_io_error(&e)
                )),
            }
        }
    }
    Ok(file)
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
enum Bytes {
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

fn read_bytes(path: &Path) -> Result<Bytes, ReadError> {
    let io_err = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    if path.is_dir() {
        return Err(ReadError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    let file = std::fs::File::open(path).map_err(io_err)?;
    let meta = file.metadata().map_err(io_err)?;
    if meta.is_file() && meta.len() >= 1 << 20 {
        // SAFETY: the map is read-only and lives only while the file is parsed. Another
        // process truncating the file meanwhile could fault (SIGBUS); that is the accepted
        // trade-off of mapping, as in ripgrep, for not copying large meshes into memory.
        let map = unsafe { memmap2::Mmap::map(&file) }.map_err(io_err)?;
        Ok(Bytes::Mapped(map))
    } else {
        use std::io::Read;
        let mut v = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
        (&file).read_to_end(&mut v).map_err(io_err)?;
        Ok(Bytes::Owned(v))
    }
}

/// Options for [`write_mesh`].
#[derive(Clone, Debug, Default)]
pub struct MeshWriteOptions {
    /// PLY encoding and colour type (ignored for OBJ).
    pub ply: PlyWriteOptions,
}

/// Writes `mesh` to `path` atomically in `format`.
///
/// # Errors
/// [`WriteError`] naming the path.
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
/// Any error of `out`.
pub fn encode_mesh(
    out: &mut dyn io::Write,
    mesh: &PolyMesh,
    format: MeshFormat,
    options: &MeshWriteOptions,
) -> io::Result<()> {
    match format {
        MeshFormat::Obj => write_obj(mesh, out),
        MeshFormat::Ply => write_ply(mesh, out, &options.ply).map_err(io::Error::other),
    }
}
