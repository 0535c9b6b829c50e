//! [`PolyMesh`]: a polygon mesh that keeps what an OBJ file holds, and [`TriMesh`], an indexed
//! triangle mesh with one index per corner.

use luxel_math::{Normal3, Point2, Point3, Rgb};

/// Marks a corner that has no texture coordinate or no normal (OBJ lets faces in one file
/// differ in which attributes they reference).
pub const NO_INDEX: u32 = u32::MAX;

/// A named run of faces: an OBJ `o`, `g`, `s` or `usemtl` statement.
///
/// In a list of ranges, each starts at `start` and runs to the next range's `start` (the last
/// one runs to the end of the mesh). Ranges are sorted by `start`; a range may be empty.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FaceRange {
    /// The statement's argument as written (for `g`, all names on the line; for `s`, the group
    /// number or `off`).
    pub name: String,
    /// Index of the first face of the range.
    pub start: u32,
}

/// A polygon mesh with per-corner attribute indices, as OBJ stores it.
///
/// Faces are stored compressed: face `f` has corners `face_starts[f]..face_starts[f + 1]`, and
/// corner `c` references position `corner_positions[c]`, texture coordinate `corner_uvs[c]`
/// (if that vector is not empty) and normal `corner_normals[c]` (if not empty). A corner
/// attribute index may be [`NO_INDEX`]. Per-vertex colours, weights and alphas are either empty
/// or one per position.
///
/// **Invariant** (checked by [`PolyMesh::validate`]): `face_starts` starts at 0, is
/// non-decreasing, ends at `corner_positions.len()`; every face has at least 3 corners; every
/// index is in range.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyMesh {
    /// Vertex positions.
    pub positions: Vec<Point3>,
    /// OBJ's optional `w` per position: empty, or one per position.
    pub weights: Vec<f32>,
    /// Vertex colours (linear, usually in `[0, 1]`): empty, or one per position.
    pub colors: Vec<Rgb>,
    /// Vertex alphas in `[0, 1]` (PLY `alpha`): empty, or one per position.
    pub alphas: Vec<f32>,
    /// Texture coordinates.
    pub uvs: Vec<Point2>,
    /// Normals (as stored; not necessarily unit length).
    pub normals: Vec<Normal3>,
    /// Offsets of each face's corners; `faces + 1` entries starting with 0.
    pub face_starts: Vec<u32>,
    /// Position index of each corner.
    pub corner_positions: Vec<u32>,
    /// Texture-coordinate index of each corner, or empty when no face has any.
    pub corner_uvs: Vec<u32>,
    /// Normal index of each corner, or empty when no face has any.
    pub corner_normals: Vec<u32>,
    /// Polylines (OBJ `l`): line `i` has vertices `line_vertices[line_starts[i]..line_starts[i+1]]`.
    pub line_starts: Vec<u32>,
    /// Position indices of the polyline vertices.
    pub line_vertices: Vec<u32>,
    /// Point elements (OBJ `p`): position indices.
    pub points: Vec<u32>,
    /// Object ranges (`o`).
    pub objects: Vec<FaceRange>,
    /// Group ranges (`g`).
    pub groups: Vec<FaceRange>,
    /// Smoothing-group ranges (`s`).
    pub smoothing_groups: Vec<FaceRange>,
    /// Material ranges (`usemtl`).
    pub materials: Vec<FaceRange>,
    /// Material libraries named by `mtllib`, in file order.
    pub material_libs: Vec<String>,
}

impl Default for PolyMesh {
    fn default() -> Self {
        Self::new()
    }
}

/// What is wrong with a mesh's indices; returned by [`PolyMesh::validate`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// A face has fewer than three corners.
    #[error("face {face} has {corners} corners; a face needs at least 3")]
    TooFewCorners {
        /// Face index.
        face: usize,
        /// Its corner count.
        corners: usize,
    },
    /// An index points past the end of its attribute array.
    #[error(
        "face {face} references {what} {index}, but the mesh has only {count} (indices start at 0)"
    )]
    IndexOutOfRange {
        /// Face (or line, or point) index.
        face: usize,
        /// Which attribute: "vertex", "texture coordinate" or "normal".
        what: &'static str,
        /// The offending index.
        index: u32,
        /// How many entries the attribute array has.
        count: usize,
    },
    /// The arrays disagree in length or `face_starts` is not a valid offset table.
    #[error("inconsistent mesh arrays: {0}")]
    Inconsistent(String),
}

impl PolyMesh {
    /// An empty mesh.
    #[must_use]
    pub fn new() -> Self {
        Self {
            positions: Vec::new(),
            weights: Vec::new(),
            colors: Vec::new(),
            alphas: Vec::new(),
            uvs: Vec::new(),
            normals: Vec::new(),
            face_starts: vec![0],
            corner_positions: Vec::new(),
            corner_uvs: Vec::new(),
            corner_normals: Vec::new(),
            line_starts: vec![0],
            line_vertices: Vec::new(),
            points: Vec::new(),
            objects: Vec::new(),
            groups: Vec::new(),
            smoothing_groups: Vec::new(),
            materials: Vec::new(),
            material_libs: Vec::new(),
        }
    }

    /// A mesh from positions and polygons given as lists of position indices.
    ///
    /// # Errors
    /// Returns an error if a face has fewer than 3 corners or an index is out of range.
    pub fn from_polygons<F: AsRef<[u32]>>(
        positions: Vec<Point3>,
        faces: &[F],
    ) -> Result<Self, MeshError> {
        let mut m = Self::new();
        m.positions = positions;
        for f in faces {
            m.push_face(f.as_ref());
        }
        m.validate()?;
        Ok(m)
    }

    /// Appends a face with position indices only. Attribute indices of the new corners are
    /// [`NO_INDEX`] where the mesh has per-corner uv or normal indices.
    pub fn push_face(&mut self, corners: &[u32]) {
        self.corner_positions.extend_from_slice(corners);
        if !self.corner_uvs.is_empty() {
            self.corner_uvs
                .resize(self.corner_positions.len(), NO_INDEX);
        }
        if !self.corner_normals.is_empty() {
            self.corner_normals
                .resize(self.corner_positions.len(), NO_INDEX);
        }
        self.face_starts.push(to_u32(self.corner_positions.len()));
    }

    /// Number of vertices (positions), referenced or not.
    #[must_use]
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces.
    #[must_use]
    pub fn num_faces(&self) -> usize {
        self.face_starts.len().saturating_sub(1)
    }

    /// Number of face corners (the sum of all face sizes).
    #[must_use]
    pub fn num_corners(&self) -> usize {
        self.corner_positions.len()
    }

    /// Number of polylines.
    #[must_use]
    pub fn num_lines(&self) -> usize {
        self.line_starts.len().saturating_sub(1)
    }

    /// The corner range of face `f`. Panics if `f >= num_faces()`.
    #[inline]
    #[must_use]
    pub fn face_corners(&self, f: usize) -> core::ops::Range<usize> {
        self.face_starts[f] as usize..self.face_starts[f + 1] as usize
    }

    /// The position indices of face `f`. Panics if `f >= num_faces()`.
    #[inline]
    #[must_use]
    pub fn face(&self, f: usize) -> &[u32] {
        &self.corner_positions[self.face_corners(f)]
    }

    /// Iterates over the faces as slices of position indices.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        self.face_starts
            .windows(2)
            .map(|w| &self.corner_positions[w[0] as usize..w[1] as usize])
    }

    /// Position indices of polyline `i`. Panics if `i >= num_lines()`.
    #[must_use]
    pub fn line(&self, i: usize) -> &[u32] {
        &self.line_vertices[self.line_starts[i] as usize..self.line_starts[i + 1] as usize]
    }

    /// True when every face is a triangle.
    #[must_use]
    pub fn is_triangle_mesh(&self) -> bool {
        self.face_starts.windows(2).all(|w| w[1] - w[0] == 3)
    }

    /// Checks the invariant stated on [`PolyMesh`].
    ///
    /// # Errors
    /// The first problem found, naming the face and index.
    pub fn validate(&self) -> Result<(), MeshError> {
        let nc = self.corner_positions.len();
        if self.face_starts.first() != Some(&0) {
            return Err(MeshError::Inconsistent(
                "face_starts must start with 0".into(),
            ));
        }
        if *self.face_starts.last().unwrap_or(&0) as usize != nc {
            return Err(MeshError::Inconsistent(format!(
                "face_starts ends at {} but there are {nc} corners",
                self.face_starts.last().unwrap_or(&0)
            )));
        }
        for (name, len) in [
            ("corner_uvs", self.corner_uvs.len()),
            ("corner_normals", self.corner_normals.len()),
        ] {
            if len != 0 && len != nc {
                return Err(MeshError::Inconsistent(format!(
                    "{name} has {len} entries for {nc} corners"
                )));
            }
        }
        let nv = self.positions.len();
        for (name, len) in [
            ("weights", self.weights.len()),
            ("colors", self.colors.len()),
            ("alphas", self.alphas.len()),
        ] {
            if len != 0 && len != nv {
                return Err(MeshError::Inconsistent(format!(
                    "{name} has {len} entries for {nv} vertices"
                )));
            }
        }
        for f in 0..self.num_faces() {
            let (a, b) = (self.face_starts[f], self.face_starts[f + 1]);
            if b < a {
                return Err(MeshError::Inconsistent(format!(
                    "face_starts decreases at face {f}"
                )));
            }
            if b - a < 3 {
                return Err(MeshError::TooFewCorners {
                    face: f,
                    corners: (b - a) as usize,
                });
            }
            for c in a as usize..b as usize {
                check_index(f, "vertex", self.corner_positions[c], nv, false)?;
                if let Some(&t) = self.corner_uvs.get(c) {
                    check_index(f, "texture coordinate", t, self.uvs.len(), true)?;
                }
                if let Some(&n) = self.corner_normals.get(c) {
                    check_index(f, "normal", n, self.normals.len(), true)?;
                }
            }
        }
        if self.line_starts.first() != Some(&0)
            || *self.line_starts.last().unwrap_or(&0) as usize != self.line_vertices.len()
            || self.line_starts.windows(2).any(|w| w[1] < w[0])
        {
            return Err(MeshError::Inconsistent(
                "line_starts is not an offset table".into(),
            ));
        }
        for (l, &v) in self.line_vertices.iter().enumerate() {
            check_index(l, "vertex", v, nv, false)?;
        }
        for (p, &v) in self.points.iter().enumerate() {
            check_index(p, "vertex", v, nv, false)?;
        }
        for (name, ranges) in [
            ("objects", &self.objects),
            ("groups", &self.groups),
            ("smoothing_groups", &self.smoothing_groups),
            ("materials", &self.materials),
        ] {
            if ranges.windows(2).any(|w| w[1].start < w[0].start)
                || ranges
                    .last()
                    .is_some_and(|r| r.start as usize > self.num_faces())
            {
                return Err(MeshError::Inconsistent(format!(
                    "{name} ranges are not sorted face starts"
                )));
            }
        }
        Ok(())
    }

    /// The positions of face `f`'s corners.
    pub fn face_points(&self, f: usize) -> impl ExactSizeIterator<Item = Point3> + '_ {
        self.face(f).iter().map(|&i| self.positions[i as usize])
    }
}

fn check_index(
    face: usize,
    what: &'static str,
    index: u32,
    count: usize,
    allow_none: bool,
) -> Result<(), MeshError> {
    if (allow_none && index == NO_INDEX) || (index as usize) < count {
        Ok(())
    } else {
        Err(MeshError::IndexOutOfRange {
            face,
            what,
            index,
            count,
        })
    }
}

/// Converts a length to `u32`, the index type of luxel meshes. Panics beyond `u32::MAX`, which
/// no mesh that fits in memory with 32-bit indices reaches.
#[inline]
#[must_use]
pub fn to_u32(n: usize) -> u32 {
    u32::try_from(n).expect("mesh has more than u32::MAX elements")
}

/// An indexed triangle mesh: one position (and optional normal and uv) per vertex, three
/// vertex indices per triangle. This is what ray tracers and rasterizers consume.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<Point3>,
    /// Per-vertex normals: empty, or one per position.
    pub normals: Vec<Normal3>,
    /// Per-vertex texture coordinates: empty, or one per position.
    pub uvs: Vec<Point2>,
    /// Triangles as vertex indices, counter-clockwise seen from the front.
    pub indices: Vec<[u32; 3]>,
}

impl TriMesh {
    /// A triangle mesh from positions and triangles.
    ///
    /// # Errors
    /// Returns an error if an index is out of range.
    pub fn new(positions: Vec<Point3>, indices: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        let n = positions.len();
        for (f, t) in indices.iter().enumerate() {
            for &i in t {
                check_index(f, "vertex", i, n, false)?;
            }
        }
        Ok(Self {
            positions,
            normals: Vec::new(),
            uvs: Vec::new(),
            indices,
        })
    }

    /// Number of triangles.
    #[must_use]
    pub fn num_triangles(&self) -> usize {
        self.indices.len()
    }

    /// The three corner positions of triangle `t`.
    #[must_use]
    pub fn triangle(&self, t: usize) -> [Point3; 3] {
        self.indices[t].map(|i| self.positions[i as usize])
    }

    /// The same mesh as a [`PolyMesh`] (normals and uvs become per-corner indices equal to the
    /// position indices).
    #[must_use]
    pub fn to_poly(&self) -> PolyMesh {
        let mut m = PolyMesh::new();
        m.positions.clone_from(&self.positions);
        m.corner_positions = self.indices.iter().flatten().copied().collect();
        m.face_starts = (0..=self.indices.len()).map(|f| to_u32(3 * f)).collect();
        if !self.normals.is_empty() {
            m.normals.clone_from(&self.normals);
            m.corner_normals.clone_from(&m.corner_positions);
        }
        if !self.uvs.is_empty() {
            m.uvs.clone_from(&self.uvs);
            m.corner_uvs.clone_from(&m.corner_positions);
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> PolyMesh {
        let p = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        PolyMesh::from_polygons(p, &[[0u32, 1, 2, 3]]).unwrap()
    }

    #[test]
    fn faces_are_compressed_rows() {
        let m = quad();
        assert_eq!(m.num_faces(), 1);
        assert_eq!(m.face(0), &[0, 1, 2, 3]);
        assert_eq!(m.faces().count(), 1);
        assert!(!m.is_triangle_mesh());
    }

    #[test]
    fn validate_rejects_bad_indices_and_small_faces() {
        let p = vec![Point3::ZERO; 3];
        let e = PolyMesh::from_polygons(p.clone(), &[[0u32, 1, 3]]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "face 0 references vertex 3, but the mesh has only 3 (indices start at 0)"
        );
        let e = PolyMesh::from_polygons(p, &[vec![0u32, 1]]).unwrap_err();
        assert!(matches!(
            e,
            MeshError::TooFewCorners {
                face: 0,
                corners: 2
            }
        ));
    }

    #[test]
    fn trimesh_to_poly_keeps_triangles() {
        let t = TriMesh::new(
            vec![
                Point3::ZERO,
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let m = t.to_poly();
        assert!(m.is_triangle_mesh());
        assert_eq!(m.face(0), &[0, 1, 2]);
        m.validate().unwrap();
        assert!(TriMesh::new(vec![Point3::ZERO], vec![[0, 0, 1]]).is_err());
    }
}
