//! luxel's file formats.
pub mod atomic;
pub mod error;
pub mod image;
pub mod mesh_file;
pub mod mtl;
pub mod obj;
pub mod ply;
mod text;

pub use atomic::{write_atomic, WriteError};
pub use error::Location;
pub use mesh_file::{
    encode_mesh, parse_mesh, read_mesh, write_mesh, MeshFile, MeshFormat, MeshWriteOptions,
    ReadError,
};
pub use mtl::{read_mtl, MtlData, MtlError, MtlMaterial};
pub use obj::{read_obj, read_obj_with, write_obj, ObjData, ObjError, ObjReadOptions};

/// A short, lower-case description of an I/O error for messages ("no such file or folder",
/// "permission denied"), without the OS error number.
pub(crate) fn describe_io_error(e: &std::io::Error) -> String {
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
