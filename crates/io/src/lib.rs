//! luxel's file formats, and the only library crate that touches the file system.
//!
//! - Meshes: [`read_mesh`] and [`write_mesh`] pick OBJ or PLY by extension and return a
//!   [`MeshFile`] (the [`PolyMesh`](luxel_geometry::PolyMesh), its materials, and warnings);
//!   the format modules [`obj`], [`mtl`] and [`ply`] parse and write bytes in memory.
//! - Images: [`image`] writes and reads PNG (8-bit sRGB) and EXR (32-bit float, linear).
//! - Arrays: [`npy`] reads and writes NumPy `.npy` arrays ([`NpyArray`]: a shape and C-order
//!   elements of one of seven types), and [`npz`] the `.npz` archives of named arrays that
//!   numpy's `savez` and `savez_compressed` write (reference data such as ray hits).
//! - Scenes: [`scene_xml`] reads a subset of Mitsuba 3's XML scene format into a checked
//!   [`Scene`](luxel_scene::Scene), with the file and line of every error.
//! - Output is atomic ([`write_atomic`]): a temporary file in the target folder, renamed
//!   when complete, so an error or a kill never leaves a half-written file.
//!
//! Parse errors carry their place: [`Location`] is `line:col` for text and a byte offset for
//! binary data, and [`ReadError`]'s message reads `path:line:col: what was expected, what
//! was found`. No input bytes make a parser panic (each has a cargo-fuzz target).
//!
//! # Example
//! ```
//! use luxel_io::{obj, ply};
//!
//! let text = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
//! let mesh = obj::read_obj(text)?.mesh;
//! assert_eq!(mesh.face(0), &[0, 1, 2, 3]);
//!
//! // Non-finite numbers are refused in every reader.
//! let err = ply::read_ply(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
//!     property float y\nproperty float z\nend_header\n0 nan 0\n").unwrap_err();
//! assert_eq!(err.to_string(), "8:3: vertex 0 has y = NaN; mesh values must be finite");
//!
//! // Errors say where and what.
//! let err = obj::read_obj(b"v 0 0 0\nf 1 2\n").unwrap_err();
//! assert_eq!(err.to_string(), "2:2: a face needs at least 3 vertices, found 2");
//!
//! // OBJ to binary PLY and back.
//! let mut bytes = Vec::new();
//! ply::write_ply(&mesh, &mut bytes, &ply::PlyWriteOptions::default())?;
//! assert_eq!(ply::read_ply(&bytes)?.positions(), mesh.positions());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]
pub mod atomic;
pub mod error;
pub mod image;
pub mod mesh_file;
pub mod mtl;
pub mod npy;
pub mod npz;
pub mod obj;
pub mod ply;
pub mod scene_mesh;
pub mod scene_toml;
pub mod scene_xml;
pub mod system;
mod text;

pub use atomic::{write_atomic, WriteError};
pub use error::Location;
pub use mesh_file::{
    encode_mesh, parse_mesh, read_mesh, read_mesh_with, unsupported_by, write_mesh, MeshFile,
    MeshFormat, MeshReadOptions, MeshWriteOptions, ReadError,
};
pub use mtl::{read_mtl, MtlData, MtlError, MtlMaterial};
pub use npy::{
    parse_npy, read_npy_file, write_npy, write_npy_file, NpyArray, NpyData, NpyDtype, NpyError,
    NpyReadError,
};
pub use npz::{parse_npz, read_npz_file, write_npz, write_npz_file, NpzError};
pub use obj::{
    read_obj, read_obj_with, write_obj, ObjData, ObjError, ObjReadOptions, ObjWriteError,
};
pub use system::available_memory;

/// A short, lower-case description of an I/O error for messages ("no such file or folder",
/// "permission denied"), without the OS error number.
#[must_use]
pub fn describe_io_error(e: &std::io::Error) -> String {
    use std::io::ErrorKind as K;
    match e.kind() {
        K::NotFound => "no such file or folder".into(),
        K::PermissionDenied => "permission denied".into(),
        K::IsADirectory => "is a folder".into(),
        K::StorageFull => "no space left on the device".into(),
        K::ReadOnlyFilesystem => "the file system is read-only".into(),
        _ => {
            let s = e.to_string();
            // Strip " (os error N)" that std appends.
            match s.find(" (os error") {
                Some(p) => s[..p].to_string(),
                None => s,
            }
        }
    }
}
