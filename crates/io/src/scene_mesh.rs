//! The files a scene file names (meshes), resolved and read under the same rules as an OBJ
//! file's `mtllib`: a path inside a scene is not trusted.
//!
//! A path is relative to the scene file's folder (`\` read as `/`) and must stay inside it:
//! an absolute path, a `..` that climbs out, or a symbolic link that leads out is refused
//! unless the caller allows it ([`SceneReadOptions::allow_outside_paths`], the CLI's
//! `--allow-outside-paths`). The file must be a regular file (a device or a FIFO is refused
//! before it is opened, so that a scene cannot make luxel block or read forever), OBJ or PLY
//! by its extension, and at most [`MAX_SCENE_MESH_BYTES`] long.

use crate::mesh_file::{read_mesh_with, resolve_inside, MeshFormat, MeshReadOptions};
use luxel_geometry::normals::{triangle_vertex_normals, NormalWeighting};
use luxel_geometry::TriMesh;
use luxel_scene::TriangleMesh;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The largest mesh file a scene may name (4 GiB).
pub const MAX_SCENE_MESH_BYTES: u64 = 4 << 30;

/// How scene files are read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneReadOptions {
    /// Let paths inside the scene point outside the scene file's folder (absolute paths, `..`,
    /// links that lead out). Default `false`: they are refused.
    pub allow_outside_paths: bool,
}

/// The folder a scene file's relative paths start from.
#[must_use]
pub fn scene_folder(scene: &Path) -> &Path {
    match scene.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// The path of the file `rel` named in the scene file `scene`, or why it is refused.
///
/// # Errors
/// A message when the path leaves the scene's folder and that is not allowed.
pub fn resolve_scene_path(
    scene: &Path,
    rel: &str,
    options: &SceneReadOptions,
) -> Result<PathBuf, String> {
    if rel.is_empty() {
        return Err("the file name is empty".into());
    }
    resolve_inside(
        scene_folder(scene),
        rel,
        options.allow_outside_paths,
        "the scene file's folder",
    )
}

/// Reads the mesh `rel` named in the scene file `scene` (OBJ or PLY by extension) as a
/// triangle mesh: polygons are triangulated, and its vertex normals are kept for smooth
/// shading. Without normals in the file, `smooth` computes them (angle-weighted, as Mitsuba
/// does for meshes without normals); `face_normals` drops them, for flat shading.
///
/// # Errors
/// A message naming the file and the reason: refused path, not a regular file, too large,
/// unknown extension, malformed content (with its line), or an unusable mesh.
pub fn load_scene_mesh(
    scene: &Path,
    rel: &str,
    face_normals: bool,
    options: &SceneReadOptions,
) -> Result<Arc<TriangleMesh>, String> {
    let path = resolve_scene_path(scene, rel, options).map_err(|why| format!("'{rel}': {why}"))?;
    let shown = path.display();
    let format = MeshFormat::from_path(&path)
        .ok_or_else(|| format!("{shown}: a mesh must be a .obj or .ply file"))?;
    let meta = std::fs::metadata(&path)
        .map_err(|e| format!("{shown}: {}", crate::describe_io_error(&e)))?;
    if !meta.is_file() {
        return Err(format!("{shown}: not a regular file"));
    }
    if meta.len() > MAX_SCENE_MESH_BYTES {
        return Err(format!(
            "{shown}: {} bytes, more than the {MAX_SCENE_MESH_BYTES} a scene mesh may have",
            meta.len()
        ));
    }
    let read = MeshReadOptions {
        format: Some(format),
        // Materials of an OBJ are not used by scenes: read none.
        max_material_library_bytes: 0,
        ..MeshReadOptions::default()
    };
    let file = read_mesh_with(&path, &read).map_err(|e| e.to_string())?;
    let tri = TriMesh::from_poly(&file.mesh).map_err(|e| format!("{shown}: {e}"))?;
    let normals = if face_normals {
        None
    } else {
        match tri.normals() {
            Some(n) => Some(n.to_vec()),
            None => Some(triangle_vertex_normals(&tri, NormalWeighting::Angle)),
        }
    };
    let mesh = TriangleMesh::new(tri.positions().to_vec(), tri.indices().to_vec(), normals)
        .map_err(|e| format!("{shown}: {e}"))?;
    Ok(Arc::new(mesh))
}
