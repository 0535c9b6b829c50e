//! [`PolyMesh`]: a polygon mesh that keeps what an OBJ file holds, and [`TriMesh`], an indexed
//! triangle mesh with one index per corner.
//!
//! Both types keep their fields private and check their invariants when they are built, so a
//! mesh that exists is valid: every index is in range, every face has at least three corners,
//! every attribute has as many values as the elements it belongs to, and every coordinate is
//! finite. Functions that take a mesh therefore never fail or panic on its contents.
//!
//! A [`PolyMesh`] is built from [`PolyMeshParts`] (plain data with public fields, the
//! "builder") with [`PolyMesh::from_parts`], which checks everything and names the first
//! problem; [`PolyMesh::into_parts`] takes a mesh apart again. Where a texture coordinate or a
//! normal lives is explicit ([`Attribute`]): nowhere, one per vertex, or one index per face
//! corner into a separate list.
//!
//! # Example
//! ```
//! use luxel_geometry::{Attribute, MeshError, PolyMesh, PolyMeshParts};
//! use luxel_math::{Point2, Point3};
//!
//! let mut parts = PolyMeshParts::default();
//! parts.positions = vec![Point3::ZERO, Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
//! parts.push_face(&[0, 1, 2]);
//! parts.uvs = Attribute::PerVertex(vec![Point2::new(0.0, 0.0); 3]);
//! let mesh = PolyMesh::from_parts(parts)?;
//! assert_eq!(mesh.face(0), &[0, 1, 2]);
//! assert_eq!(mesh.corner_uv(2), Some(Point2::new(0.0, 0.0)));
//!
//! // Invalid data is refused with the reason, never stored.
//! let mut bad = mesh.into_parts();
//! bad.positions[1].x = f32::NAN;
//! assert!(matches!(PolyMesh::from_parts(bad), Err(MeshError::NonFinite { .. })));
//! # Ok::<(), MeshError>(())
//! ```

use luxel_math::{Normal3, Point2, Point3, Rgb};

/// Marks a corner that has no texture coordinate or no normal in an [`Attribute::PerCorner`]
/// index list (OBJ lets faces in one file differ in which attributes they reference). It is
/// never a valid index: meshes hold at most `u32::MAX` elements of each kind.
pub const NO_INDEX: u32 = u32::MAX;

/// The most elements of one kind (positions, uvs, normals, corners, line vertices, points) a
/// mesh can hold: indices are `u32`, and [`NO_INDEX`] is reserved.
pub const MAX_ELEMENTS: usize = u32::MAX as usize;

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

/// An edge's crease sharpness, for subdivision (OBJ `t crease`, as in OpenSubdiv's shapes).
///
/// The edge runs between two positions, in either order. Sharpness 0 is smooth; an edge of
/// sharpness `s ≥ 1` follows the sharp (boundary) rules for `⌊s⌋` levels, and a fractional
/// part blends sharp and smooth rules; `f32::INFINITY` is sharp at every level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeSharpness {
    /// The edge's two position indices (distinct).
    pub vertices: [u32; 2],
    /// Its sharpness: at least 0, and not NaN (infinity allowed).
    pub sharpness: f32,
}

/// A vertex's corner sharpness, for subdivision (OBJ `t corner`): a corner of sharpness
/// `s ≥ 1` stays where it is for `⌊s⌋` levels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexSharpness {
    /// The position index.
    pub vertex: u32,
    /// Its sharpness: at least 0, and not NaN (infinity allowed).
    pub sharpness: f32,
}

/// Where the values of a per-corner attribute (texture coordinates, normals) live.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Attribute<T> {
    /// The mesh has none.
    #[default]
    None,
    /// One value per position: corner `c` has `values[corner_positions[c]]` (PLY, GPU vertex
    /// buffers). The vector has exactly one entry per position.
    PerVertex(Vec<T>),
    /// Values in their own list, selected per corner (OBJ's `f v/vt/vn`): corner `c` has
    /// `values[indices[c]]`, or none when `indices[c]` is [`NO_INDEX`]. `indices` has exactly
    /// one entry per corner; values no corner selects are allowed.
    PerCorner {
        /// The values.
        values: Vec<T>,
        /// One index into `values` (or [`NO_INDEX`]) per face corner.
        indices: Vec<u32>,
    },
}

impl<T> Attribute<T> {
    /// The stored values (empty for [`Attribute::None`]).
    #[must_use]
    pub fn values(&self) -> &[T] {
        match self {
            Attribute::None => &[],
            Attribute::PerVertex(v) | Attribute::PerCorner { values: v, .. } => v,
        }
    }

    /// True for [`Attribute::None`].
    #[must_use]
    pub fn is_none(&self) -> bool {
        matches!(self, Attribute::None)
    }

    /// The corner indices of an [`Attribute::PerCorner`] attribute.
    #[must_use]
    pub fn corner_indices(&self) -> Option<&[u32]> {
        match self {
            Attribute::PerCorner { indices, .. } => Some(indices),
            _ => None,
        }
    }

    /// The values of an [`Attribute::PerVertex`] attribute (one per position).
    #[must_use]
    pub fn per_vertex(&self) -> Option<&[T]> {
        match self {
            Attribute::PerVertex(v) => Some(v),
            _ => None,
        }
    }

    /// The index into [`Attribute::values`] that corner `c` (at position `position`) selects.
    fn index_of(&self, c: usize, position: u32) -> Option<u32> {
        match self {
            Attribute::None => None,
            Attribute::PerVertex(_) => Some(position),
            Attribute::PerCorner { indices, .. } => {
                indices.get(c).copied().filter(|&i| i != NO_INDEX)
            }
        }
    }
}

/// A polygon mesh with per-corner attribute indices, as OBJ stores it. Its fields are private
/// and always valid; see the [module docs](self).
///
/// Faces are stored compressed: face `f` has corners `face_starts()[f]..face_starts()[f + 1]`,
/// and corner `c` uses position `corner_positions()[c]`.
///
/// **Invariant** (checked by [`PolyMesh::from_parts`]): `face_starts` starts at 0, rises by at
/// least 3 per face and ends at the number of corners; every index is in range; per-vertex
/// attributes (weights, colours, alphas, [`Attribute::PerVertex`]) have one value per
/// position and [`Attribute::PerCorner`] indices one per corner; polylines have at least 2
/// vertices; face ranges are sorted and within the faces; all values are finite; no kind of
/// element exceeds [`MAX_ELEMENTS`].
#[derive(Clone, Debug, PartialEq)]
pub struct PolyMesh {
    /// The data, checked; never handed out mutably.
    p: PolyMeshParts,
}

/// The data of a [`PolyMesh`] with public fields: fill it in (or take a mesh apart with
/// [`PolyMesh::into_parts`]), then check and freeze it with [`PolyMesh::from_parts`]. The
/// fields mean what the accessors of the same name on [`PolyMesh`] document.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyMeshParts {
    /// Vertex positions.
    pub positions: Vec<Point3>,
    /// OBJ's optional `w` per position: `None`, or one per position.
    pub weights: Option<Vec<f32>>,
    /// Vertex colours (linear, usually in `[0, 1]`): `None`, or one per position.
    pub colors: Option<Vec<Rgb>>,
    /// Vertex alphas (PLY `alpha`, OBJ's seventh `v` number): `None`, or one per position.
    pub alphas: Option<Vec<f32>>,
    /// Texture coordinates.
    pub uvs: Attribute<Point2>,
    /// Normals (as stored; not necessarily unit length).
    pub normals: Attribute<Normal3>,
    /// Offsets of each face's corners: faces + 1 entries, starting with 0.
    pub face_starts: Vec<u32>,
    /// Position index of each corner.
    pub corner_positions: Vec<u32>,
    /// Offsets of each polyline's vertices: lines + 1 entries, starting with 0.
    pub line_starts: Vec<u32>,
    /// Position indices of the polyline vertices (OBJ `l`).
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
    /// Crease sharpness of edges (OBJ `t crease`), for subdivision.
    pub edge_sharpness: Vec<EdgeSharpness>,
    /// Corner sharpness of vertices (OBJ `t corner`), for subdivision.
    pub vertex_sharpness: Vec<VertexSharpness>,
}

impl Default for PolyMeshParts {
    fn default() -> Self {
        Self {
            positions: Vec::new(),
            weights: None,
            colors: None,
            alphas: None,
            uvs: Attribute::None,
            normals: Attribute::None,
            face_starts: vec![0],
            corner_positions: Vec::new(),
            line_starts: vec![0],
            line_vertices: Vec::new(),
            points: Vec::new(),
            objects: Vec::new(),
            groups: Vec::new(),
            smoothing_groups: Vec::new(),
            materials: Vec::new(),
            material_libs: Vec::new(),
            edge_sharpness: Vec::new(),
            vertex_sharpness: Vec::new(),
        }
    }
}

impl PolyMeshParts {
    /// Appends a face with position indices `corners`. Where uvs or normals are per corner,
    /// the new corners get [`NO_INDEX`]. Nothing is checked until [`PolyMesh::from_parts`]
    /// (nor does this panic: a face start past `u32::MAX` is recorded as `u32::MAX`, which
    /// the check then refuses).
    pub fn push_face(&mut self, corners: &[u32]) {
        self.corner_positions.extend_from_slice(corners);
        let n = self.corner_positions.len();
        for attr_indices in [
            per_corner_indices(&mut self.uvs),
            per_corner_indices(&mut self.normals),
        ]
        .into_iter()
        .flatten()
        {
            attr_indices.resize(n, NO_INDEX);
        }
        self.face_starts.push(u32::try_from(n).unwrap_or(u32::MAX));
    }

    /// Appends a polyline through the positions `vertices` (checked by
    /// [`PolyMesh::from_parts`]: at least 2).
    pub fn push_line(&mut self, vertices: &[u32]) {
        self.line_vertices.extend_from_slice(vertices);
        self.line_starts
            .push(u32::try_from(self.line_vertices.len()).unwrap_or(u32::MAX));
    }

    /// Number of faces described so far (`face_starts.len() - 1`).
    #[must_use]
    pub fn num_faces(&self) -> usize {
        self.face_starts.len().saturating_sub(1)
    }
}

fn per_corner_indices<T>(a: &mut Attribute<T>) -> Option<&mut Vec<u32>> {
    match a {
        Attribute::PerCorner { indices, .. } => Some(indices),
        _ => None,
    }
}

/// Why mesh data was refused; returned by [`PolyMesh::from_parts`] and the other
/// constructors. Each message names the element and the values involved.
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
    /// A polyline has fewer than two vertices.
    #[error("line {line} has {vertices} vertices; a line needs at least 2")]
    TooFewLineVertices {
        /// Line index.
        line: usize,
        /// Its vertex count.
        vertices: usize,
    },
    /// An index points past the end of its attribute array.
    #[error(
        "{element} {item} references {what} {index}, but the mesh has only {count} (indices \
         start at 0)"
    )]
    IndexOutOfRange {
        /// What holds the index: "face", "line", "point", "crease" or "corner".
        element: &'static str,
        /// Which one (0-based).
        item: usize,
        /// Which attribute: "vertex", "texture coordinate" or "normal".
        what: &'static str,
        /// The offending index.
        index: u32,
        /// How many entries the attribute array has.
        count: usize,
    },
    /// A coordinate, colour, weight or alpha is NaN or infinite.
    #[error("{what} {index} has a non-finite value ({value}); mesh values must be finite")]
    NonFinite {
        /// "position", "texture coordinate", "normal", "weight", "colour" or "alpha".
        what: &'static str,
        /// Its index.
        index: usize,
        /// The offending value.
        value: String,
    },
    /// More elements than 32-bit indices can address.
    #[error(
        "the mesh has {count} {what}; luxel meshes hold at most {} (32-bit indices)",
        MAX_ELEMENTS
    )]
    TooLarge {
        /// Which kind of element ("positions", "corners", ...).
        what: &'static str,
        /// How many there are (or would be).
        count: usize,
    },
    /// The arrays disagree in length, or an offset table is malformed.
    #[error("inconsistent mesh arrays: {0}")]
    Inconsistent(String),
}

impl Default for PolyMesh {
    fn default() -> Self {
        Self::new()
    }
}

impl PolyMesh {
    /// An empty mesh.
    #[must_use]
    pub fn new() -> Self {
        Self::from_parts_unchecked(PolyMeshParts::default())
    }

    /// A mesh from positions and polygons given as lists of position indices.
    ///
    /// # Errors
    /// As [`PolyMesh::from_parts`]: a face with fewer than 3 corners, an index out of range, a
    /// non-finite position.
    pub fn from_polygons<F: AsRef<[u32]>>(
        positions: Vec<Point3>,
        faces: &[F],
    ) -> Result<Self, MeshError> {
        let mut parts = PolyMeshParts {
            positions,
            ..PolyMeshParts::default()
        };
        for f in faces {
            parts.push_face(f.as_ref());
        }
        Self::from_parts(parts)
    }

    /// Checks `parts` against the invariant stated on [`PolyMesh`] and makes it a mesh.
    ///
    /// Takes time linear in the size of the data.
    ///
    /// # Errors
    /// The first problem found, naming the element and the values.
    pub fn from_parts(parts: PolyMeshParts) -> Result<Self, MeshError> {
        validate(&parts)?;
        Ok(Self::from_parts_unchecked(parts))
    }

    /// Builds a mesh from parts that the caller has constructed to be valid (the crate's own
    /// algorithms). Checked in debug builds (and so under the fuzzers).
    pub(crate) fn from_parts_unchecked(parts: PolyMeshParts) -> Self {
        debug_assert_eq!(validate(&parts), Ok(()));
        Self { p: parts }
    }

    /// Takes the mesh apart into its (public) data, to change it and build it again.
    #[must_use]
    pub fn into_parts(self) -> PolyMeshParts {
        self.p
    }

    /// Appends a face with position indices only. Where uvs or normals are per corner, the new
    /// corners get [`NO_INDEX`]; per-vertex attributes need nothing new.
    ///
    /// # Errors
    /// [`MeshError::TooFewCorners`], [`MeshError::IndexOutOfRange`] or
    /// [`MeshError::TooLarge`]; the mesh is unchanged then.
    pub fn push_face(&mut self, corners: &[u32]) -> Result<(), MeshError> {
        let face = self.num_faces();
        if corners.len() < 3 {
            return Err(MeshError::TooFewCorners {
                face,
                corners: corners.len(),
            });
        }
        for &v in corners {
            check_index("face", face, "vertex", v, self.p.positions.len(), false)?;
        }
        let total = self.p.corner_positions.len() + corners.len();
        checked_u32(total, "corners")?;
        self.p.push_face(corners);
        Ok(())
    }

    /// Replaces every position by `f(position)` (a transform, a deformation).
    ///
    /// # Errors
    /// [`MeshError::NonFinite`] if `f` returns a non-finite point; the mesh is unchanged then.
    pub fn map_positions(&mut self, f: impl FnMut(Point3) -> Point3) -> Result<(), MeshError> {
        let moved: Vec<Point3> = self.p.positions.iter().copied().map(f).collect();
        check_points("position", &moved)?;
        self.p.positions = moved;
        Ok(())
    }

    /// Reverses the winding of every face (flips the surface inside out): each face's corners,
    /// with their uv and normal indices, are read backwards from its first corner, so that
    /// the first corner stays first.
    pub fn reverse_faces(&mut self) {
        let starts = &self.p.face_starts;
        let flip = |v: &mut Vec<u32>| {
            for w in starts.windows(2) {
                let face = &mut v[w[0] as usize..w[1] as usize];
                face[1..].reverse();
            }
        };
        flip(&mut self.p.corner_positions);
        for indices in [
            per_corner_indices(&mut self.p.uvs),
            per_corner_indices(&mut self.p.normals),
        ]
        .into_iter()
        .flatten()
        {
            flip(indices);
        }
    }

    /// Number of vertices (positions), referenced or not.
    #[must_use]
    pub fn num_vertices(&self) -> usize {
        self.p.positions.len()
    }

    /// Number of faces.
    #[must_use]
    pub fn num_faces(&self) -> usize {
        self.p.face_starts.len() - 1
    }

    /// Number of face corners (the sum of all face sizes).
    #[must_use]
    pub fn num_corners(&self) -> usize {
        self.p.corner_positions.len()
    }

    /// Number of polylines.
    #[must_use]
    pub fn num_lines(&self) -> usize {
        self.p.line_starts.len() - 1
    }

    /// The corner range of face `f`. Panics if `f >= num_faces()`, like slice indexing.
    #[inline]
    #[must_use]
    pub fn face_corners(&self, f: usize) -> core::ops::Range<usize> {
        self.p.face_starts[f] as usize..self.p.face_starts[f + 1] as usize
    }

    /// The position indices of face `f`. Panics if `f >= num_faces()`, like slice indexing
    /// (see [`PolyMesh::get_face`]).
    #[inline]
    #[must_use]
    pub fn face(&self, f: usize) -> &[u32] {
        &self.p.corner_positions[self.face_corners(f)]
    }

    /// The position indices of face `f`, or `None` if there is no such face.
    #[must_use]
    pub fn get_face(&self, f: usize) -> Option<&[u32]> {
        (f < self.num_faces()).then(|| self.face(f))
    }

    /// Iterates over the faces as slices of position indices.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        self.p
            .face_starts
            .windows(2)
            .map(|w| &self.p.corner_positions[w[0] as usize..w[1] as usize])
    }

    /// The positions of face `f`'s corners. Panics if `f >= num_faces()`.
    pub fn face_points(&self, f: usize) -> impl ExactSizeIterator<Item = Point3> + '_ {
        self.face(f).iter().map(|&i| self.p.positions[i as usize])
    }

    /// Position indices of polyline `i`. Panics if `i >= num_lines()`.
    #[must_use]
    pub fn line(&self, i: usize) -> &[u32] {
        &self.p.line_vertices[self.p.line_starts[i] as usize..self.p.line_starts[i + 1] as usize]
    }

    /// True when every face is a triangle.
    #[must_use]
    pub fn is_triangle_mesh(&self) -> bool {
        self.p.face_starts.windows(2).all(|w| w[1] - w[0] == 3)
    }

    /// Vertex positions, finite.
    #[must_use]
    pub fn positions(&self) -> &[Point3] {
        &self.p.positions
    }

    /// OBJ's `w` per position, if the mesh has them.
    #[must_use]
    pub fn weights(&self) -> Option<&[f32]> {
        self.p.weights.as_deref()
    }

    /// Vertex colours, one per position, if the mesh has them.
    #[must_use]
    pub fn colors(&self) -> Option<&[Rgb]> {
        self.p.colors.as_deref()
    }

    /// Vertex alphas, one per position, if the mesh has them.
    #[must_use]
    pub fn alphas(&self) -> Option<&[f32]> {
        self.p.alphas.as_deref()
    }

    /// Texture coordinates and where they live.
    #[must_use]
    pub fn uvs(&self) -> &Attribute<Point2> {
        &self.p.uvs
    }

    /// Normals (as stored, not necessarily unit length) and where they live.
    #[must_use]
    pub fn normals(&self) -> &Attribute<Normal3> {
        &self.p.normals
    }

    /// The index into `uvs().values()` that corner `c` uses, if any. Panics if
    /// `c >= num_corners()`.
    #[must_use]
    pub fn corner_uv_index(&self, c: usize) -> Option<u32> {
        self.p.uvs.index_of(c, self.p.corner_positions[c])
    }

    /// The texture coordinate of corner `c`, if it has one. Panics if `c >= num_corners()`.
    #[must_use]
    pub fn corner_uv(&self, c: usize) -> Option<Point2> {
        let i = self.corner_uv_index(c)?;
        self.p.uvs.values().get(i as usize).copied()
    }

    /// The index into `normals().values()` that corner `c` uses, if any. Panics if
    /// `c >= num_corners()`.
    #[must_use]
    pub fn corner_normal_index(&self, c: usize) -> Option<u32> {
        self.p.normals.index_of(c, self.p.corner_positions[c])
    }

    /// The stored normal of corner `c`, if it has one. Panics if `c >= num_corners()`.
    #[must_use]
    pub fn corner_normal(&self, c: usize) -> Option<Normal3> {
        let i = self.corner_normal_index(c)?;
        self.p.normals.values().get(i as usize).copied()
    }

    /// Offsets of each face's corners: `num_faces() + 1` entries, starting with 0.
    #[must_use]
    pub fn face_starts(&self) -> &[u32] {
        &self.p.face_starts
    }

    /// Position index of each corner.
    #[must_use]
    pub fn corner_positions(&self) -> &[u32] {
        &self.p.corner_positions
    }

    /// Offsets of each polyline's vertices: `num_lines() + 1` entries, starting with 0.
    #[must_use]
    pub fn line_starts(&self) -> &[u32] {
        &self.p.line_starts
    }

    /// Position indices of all polyline vertices.
    #[must_use]
    pub fn line_vertices(&self) -> &[u32] {
        &self.p.line_vertices
    }

    /// Point elements (OBJ `p`): position indices.
    #[must_use]
    pub fn points(&self) -> &[u32] {
        &self.p.points
    }

    /// Object ranges (`o`).
    #[must_use]
    pub fn objects(&self) -> &[FaceRange] {
        &self.p.objects
    }

    /// Group ranges (`g`).
    #[must_use]
    pub fn groups(&self) -> &[FaceRange] {
        &self.p.groups
    }

    /// Smoothing-group ranges (`s`).
    #[must_use]
    pub fn smoothing_groups(&self) -> &[FaceRange] {
        &self.p.smoothing_groups
    }

    /// Material ranges (`usemtl`).
    #[must_use]
    pub fn materials(&self) -> &[FaceRange] {
        &self.p.materials
    }

    /// Material libraries named by `mtllib`, in file order.
    #[must_use]
    pub fn material_libs(&self) -> &[String] {
        &self.p.material_libs
    }

    /// Crease sharpness of edges (OBJ `t crease`), for subdivision.
    #[must_use]
    pub fn edge_sharpness(&self) -> &[EdgeSharpness] {
        &self.p.edge_sharpness
    }

    /// Corner sharpness of vertices (OBJ `t corner`), for subdivision.
    #[must_use]
    pub fn vertex_sharpness(&self) -> &[VertexSharpness] {
        &self.p.vertex_sharpness
    }

    /// The four kinds of face ranges with their OBJ keywords, in the order OBJ writes them.
    #[must_use]
    pub fn face_range_lists(&self) -> [(&'static str, &[FaceRange]); 4] {
        [
            ("o", &self.p.objects),
            ("g", &self.p.groups),
            ("s", &self.p.smoothing_groups),
            ("usemtl", &self.p.materials),
        ]
    }
}

impl TryFrom<PolyMeshParts> for PolyMesh {
    type Error = MeshError;

    fn try_from(parts: PolyMeshParts) -> Result<Self, MeshError> {
        Self::from_parts(parts)
    }
}

/// Checks the invariant stated on [`PolyMesh`].
fn validate(p: &PolyMeshParts) -> Result<(), MeshError> {
    let nv = p.positions.len();
    let nc = p.corner_positions.len();
    for (what, count) in [
        ("positions", nv),
        ("corners", nc),
        ("texture coordinates", p.uvs.values().len()),
        ("normals", p.normals.values().len()),
        ("line vertices", p.line_vertices.len()),
        ("points", p.points.len()),
        // face_starts holds faces + 1 offsets, each a u32.
        ("faces", p.face_starts.len().saturating_sub(1)),
        ("lines", p.line_starts.len().saturating_sub(1)),
    ] {
        if count > MAX_ELEMENTS {
            return Err(MeshError::TooLarge { what, count });
        }
    }
    check_offsets("face_starts", &p.face_starts, nc)?;
    for (f, w) in p.face_starts.windows(2).enumerate() {
        let corners = (w[1] - w[0]) as usize;
        if corners < 3 {
            return Err(MeshError::TooFewCorners { face: f, corners });
        }
    }
    check_offsets("line_starts", &p.line_starts, p.line_vertices.len())?;
    for (l, w) in p.line_starts.windows(2).enumerate() {
        let vertices = (w[1] - w[0]) as usize;
        if vertices < 2 {
            return Err(MeshError::TooFewLineVertices { line: l, vertices });
        }
    }
    check_points("position", &p.positions)?;
    for (name, len) in [
        ("weights", p.weights.as_ref().map(Vec::len)),
        ("colors", p.colors.as_ref().map(Vec::len)),
        ("alphas", p.alphas.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len.filter(|&l| l != nv) {
            return Err(MeshError::Inconsistent(format!(
                "{name} has {len} entries for {nv} vertices"
            )));
        }
    }
    if let Some(w) = &p.weights {
        check_scalars("weight", w)?;
    }
    if let Some(a) = &p.alphas {
        check_scalars("alpha", a)?;
    }
    if let Some(c) = &p.colors {
        if let Some(i) = c.iter().position(|c| !c.is_finite()) {
            let c = c[i];
            return Err(non_finite("colour", i, [c.r, c.g, c.b]));
        }
    }
    check_attribute(
        "uvs",
        "texture coordinate",
        &p.uvs,
        nv,
        nc,
        &p.face_starts,
        |t: &Point2| [t.x, t.y],
    )?;
    check_attribute(
        "normals",
        "normal",
        &p.normals,
        nv,
        nc,
        &p.face_starts,
        |n: &Normal3| [n.x, n.y, n.z],
    )?;
    if let Some(c) = p.corner_positions.iter().position(|&v| v as usize >= nv) {
        let f = face_of_corner(&p.face_starts, c);
        return Err(out_of_range("face", f, "vertex", p.corner_positions[c], nv));
    }
    if let Some(i) = p.line_vertices.iter().position(|&v| v as usize >= nv) {
        let l = face_of_corner(&p.line_starts, i);
        return Err(out_of_range("line", l, "vertex", p.line_vertices[i], nv));
    }
    if let Some(i) = p.points.iter().position(|&v| v as usize >= nv) {
        return Err(out_of_range("point", i, "vertex", p.points[i], nv));
    }
    for (i, e) in p.edge_sharpness.iter().enumerate() {
        let [a, b] = e.vertices;
        for v in [a, b] {
            if v as usize >= nv {
                return Err(out_of_range("crease", i, "vertex", v, nv));
            }
        }
        if a == b {
            return Err(MeshError::Inconsistent(format!(
                "crease {i} joins vertex {a} to itself"
            )));
        }
        check_sharpness("crease", i, e.sharpness)?;
    }
    for (i, c) in p.vertex_sharpness.iter().enumerate() {
        if c.vertex as usize >= nv {
            return Err(out_of_range("corner", i, "vertex", c.vertex, nv));
        }
        check_sharpness("corner", i, c.sharpness)?;
    }
    let nf = p.face_starts.len() - 1;
    for (name, ranges) in [
        ("objects", &p.objects),
        ("groups", &p.groups),
        ("smoothing_groups", &p.smoothing_groups),
        ("materials", &p.materials),
    ] {
        if ranges.windows(2).any(|w| w[1].start < w[0].start)
            || ranges.last().is_some_and(|r| r.start as usize > nf)
        {
            return Err(MeshError::Inconsistent(format!(
                "{name} ranges are not sorted face starts within the {nf} faces"
            )));
        }
    }
    Ok(())
}

/// A sharpness must be at least 0 and not NaN (infinity means sharp at every level).
fn check_sharpness(what: &str, i: usize, s: f32) -> Result<(), MeshError> {
    if s.is_nan() || s < 0.0 {
        return Err(MeshError::Inconsistent(format!(
            "{what} {i} has sharpness {s}; sharpness must be at least 0"
        )));
    }
    Ok(())
}

/// Checks a CSR offset table: non-empty, starts at 0, non-decreasing, ends at `len`.
fn check_offsets(name: &str, starts: &[u32], len: usize) -> Result<(), MeshError> {
    if starts.first() != Some(&0) {
        return Err(MeshError::Inconsistent(format!("{name} must start with 0")));
    }
    if let Some(i) = starts.windows(2).position(|w| w[1] < w[0]) {
        return Err(MeshError::Inconsistent(format!(
            "{name} decreases after entry {i} ({} > {})",
            starts[i],
            starts[i + 1]
        )));
    }
    let last = starts[starts.len() - 1] as usize;
    if last != len {
        return Err(MeshError::Inconsistent(format!(
            "{name} ends at {last} but there are {len} entries"
        )));
    }
    Ok(())
}

fn check_attribute<T, const N: usize>(
    name: &str,
    what: &'static str,
    attr: &Attribute<T>,
    nv: usize,
    nc: usize,
    face_starts: &[u32],
    coords: impl Fn(&T) -> [f32; N],
) -> Result<(), MeshError> {
    let values = attr.values();
    if let Some(i) = values
        .iter()
        .position(|v| !coords(v).iter().all(|x| x.is_finite()))
    {
        return Err(non_finite(what, i, coords(&values[i])));
    }
    match attr {
        Attribute::None => Ok(()),
        Attribute::PerVertex(v) if v.len() != nv => Err(MeshError::Inconsistent(format!(
            "{name} are per vertex but there are {} of them for {nv} vertices",
            v.len()
        ))),
        Attribute::PerVertex(_) => Ok(()),
        Attribute::PerCorner { values, indices } => {
            if indices.len() != nc {
                return Err(MeshError::Inconsistent(format!(
                    "{name} have {} corner indices for {nc} corners",
                    indices.len()
                )));
            }
            let n = values.len();
            match indices
                .iter()
                .position(|&i| i != NO_INDEX && i as usize >= n)
            {
                Some(c) => Err(out_of_range(
                    "face",
                    face_of_corner(face_starts, c),
                    what,
                    indices[c],
                    n,
                )),
                None => Ok(()),
            }
        }
    }
}

fn check_points(what: &'static str, points: &[Point3]) -> Result<(), MeshError> {
    match points.iter().position(|p| !p.is_finite()) {
        Some(i) => {
            let p = points[i];
            Err(non_finite(what, i, [p.x, p.y, p.z]))
        }
        None => Ok(()),
    }
}

fn check_scalars(what: &'static str, values: &[f32]) -> Result<(), MeshError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(non_finite(what, i, [values[i]])),
        None => Ok(()),
    }
}

fn non_finite<const N: usize>(what: &'static str, index: usize, v: [f32; N]) -> MeshError {
    let shown: Vec<String> = v.iter().map(f32::to_string).collect();
    MeshError::NonFinite {
        what,
        index,
        value: if N == 1 {
            shown.concat()
        } else {
            format!("({})", shown.join(", "))
        },
    }
}

fn out_of_range(
    element: &'static str,
    item: usize,
    what: &'static str,
    index: u32,
    count: usize,
) -> MeshError {
    MeshError::IndexOutOfRange {
        element,
        item,
        what,
        index,
        count,
    }
}

fn check_index(
    element: &'static str,
    item: usize,
    what: &'static str,
    index: u32,
    count: usize,
    allow_none: bool,
) -> Result<(), MeshError> {
    if (allow_none && index == NO_INDEX) || (index as usize) < count {
        Ok(())
    } else {
        Err(out_of_range(element, item, what, index, count))
    }
}

/// The row of a CSR offset table that entry `i` falls in (the face of a corner).
pub(crate) fn face_of_corner(starts: &[u32], i: usize) -> usize {
    starts
        .partition_point(|&s| s as usize <= i)
        .saturating_sub(1)
}

/// `ranges` with each start mapped through `new_start` (the new index of each old face, with
/// one entry past the last face), for algorithms that split or drop faces.
pub(crate) fn remap_ranges(ranges: &[FaceRange], new_start: &[u32]) -> Vec<FaceRange> {
    ranges
        .iter()
        .map(|r| FaceRange {
            name: r.name.clone(),
            start: new_start[r.start as usize],
        })
        .collect()
}

/// Converts a count that a valid mesh bounds (at most [`MAX_ELEMENTS`]) to `u32`.
#[inline]
#[allow(clippy::cast_possible_truncation)]
pub(crate) fn idx(n: usize) -> u32 {
    debug_assert!(n <= MAX_ELEMENTS);
    n as u32
}

/// Converts a length to `u32` or reports [`MeshError::TooLarge`] naming `what`.
pub(crate) fn checked_u32(n: usize, what: &'static str) -> Result<u32, MeshError> {
    u32::try_from(n).map_err(|_| MeshError::TooLarge { what, count: n })
}

/// An indexed triangle mesh: one position (and optional normal and uv) per vertex, three
/// vertex indices per triangle. This is what ray tracers and rasterizers consume. Its fields
/// are private and always valid (indices in range, values finite).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    positions: Vec<Point3>,
    normals: Option<Vec<Normal3>>,
    uvs: Option<Vec<Point2>>,
    indices: Vec<[u32; 3]>,
}

impl TriMesh {
    /// A triangle mesh from positions and triangles (vertex indices, counter-clockwise seen
    /// from the front).
    ///
    /// # Errors
    /// An index out of range, a non-finite position, or more than [`MAX_ELEMENTS`] vertices.
    pub fn new(positions: Vec<Point3>, indices: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        let n = positions.len();
        if n > MAX_ELEMENTS {
            return Err(MeshError::TooLarge {
                what: "positions",
                count: n,
            });
        }
        check_points("position", &positions)?;
        for (f, t) in indices.iter().enumerate() {
            for &i in t {
                check_index("face", f, "vertex", i, n, false)?;
            }
        }
        Ok(Self {
            positions,
            normals: None,
            uvs: None,
            indices,
        })
    }

    /// The mesh with one normal per vertex.
    ///
    /// # Errors
    /// A count that differs from the number of positions, or a non-finite normal.
    pub fn with_normals(mut self, normals: Vec<Normal3>) -> Result<Self, MeshError> {
        check_per_vertex("normals", normals.len(), self.positions.len())?;
        if let Some(i) = normals.iter().position(|n| !n.is_finite()) {
            let n = normals[i];
            return Err(non_finite("normal", i, [n.x, n.y, n.z]));
        }
        self.normals = Some(normals);
        Ok(self)
    }

    /// The mesh with one texture coordinate per vertex.
    ///
    /// # Errors
    /// A count that differs from the number of positions, or a non-finite coordinate.
    pub fn with_uvs(mut self, uvs: Vec<Point2>) -> Result<Self, MeshError> {
        check_per_vertex("uvs", uvs.len(), self.positions.len())?;
        if let Some(i) = uvs
            .iter()
            .position(|t| !(t.x.is_finite() && t.y.is_finite()))
        {
            return Err(non_finite("texture coordinate", i, [uvs[i].x, uvs[i].y]));
        }
        self.uvs = Some(uvs);
        Ok(self)
    }

    /// The triangle mesh of a polygon mesh: every polygon split by ear clipping
    /// ([`crate::triangulate()`]), then uvs and normals made per vertex
    /// ([`crate::unify_corner_attributes`], which splits vertices along seams). A corner
    /// without a uv gets `(0, 0)` and one without a normal the zero normal. Lines, points,
    /// weights, colours, face ranges and material libraries are not kept.
    ///
    /// # Errors
    /// [`MeshError::TooLarge`] when the triangles or the split vertices exceed
    /// [`MAX_ELEMENTS`].
    ///
    /// # Example
    /// ```
    /// use luxel_geometry::{shapes, TriMesh};
    ///
    /// let cube = TriMesh::from_poly(&shapes::unit_cube())?;
    /// assert_eq!(cube.num_triangles(), 12);
    /// assert_eq!(cube.positions().len(), 8);
    /// # Ok::<(), luxel_geometry::MeshError>(())
    /// ```
    pub fn from_poly(mesh: &PolyMesh) -> Result<Self, MeshError> {
        let tri = crate::triangulate::triangulate(mesh)?;
        let unified = crate::unify::unify_corner_attributes(&tri)?;
        let m = unified.into_parts();
        let indices = m
            .corner_positions
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        fn per_vertex<T>(a: Attribute<T>) -> Option<Vec<T>> {
            match a {
                Attribute::PerVertex(v) => Some(v),
                _ => None,
            }
        }
        Ok(Self {
            positions: m.positions,
            normals: per_vertex(m.normals),
            uvs: per_vertex(m.uvs),
            indices,
        })
    }

    /// Number of triangles.
    #[must_use]
    pub fn num_triangles(&self) -> usize {
        self.indices.len()
    }

    /// Vertex positions.
    #[must_use]
    pub fn positions(&self) -> &[Point3] {
        &self.positions
    }

    /// Per-vertex normals, if any.
    #[must_use]
    pub fn normals(&self) -> Option<&[Normal3]> {
        self.normals.as_deref()
    }

    /// Per-vertex texture coordinates, if any.
    #[must_use]
    pub fn uvs(&self) -> Option<&[Point2]> {
        self.uvs.as_deref()
    }

    /// The triangles as vertex indices.
    #[must_use]
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// The three corner positions of triangle `t`, or `None` if there is no such triangle.
    #[must_use]
    pub fn triangle(&self, t: usize) -> Option<[Point3; 3]> {
        let tri = self.indices.get(t)?;
        Some(tri.map(|i| self.positions[i as usize]))
    }

    /// The same mesh as a [`PolyMesh`] (normals and uvs per vertex).
    #[must_use]
    pub fn to_poly(&self) -> PolyMesh {
        let corner_positions: Vec<u32> = self.indices.iter().flatten().copied().collect();
        let parts = PolyMeshParts {
            positions: self.positions.clone(),
            normals: self
                .normals
                .clone()
                .map_or(Attribute::None, Attribute::PerVertex),
            uvs: self
                .uvs
                .clone()
                .map_or(Attribute::None, Attribute::PerVertex),
            face_starts: (0..=self.indices.len()).map(|f| idx(3 * f)).collect(),
            corner_positions,
            ..PolyMeshParts::default()
        };
        PolyMesh::from_parts_unchecked(parts)
    }
}

fn check_per_vertex(name: &str, len: usize, nv: usize) -> Result<(), MeshError> {
    if len == nv {
        Ok(())
    } else {
        Err(MeshError::Inconsistent(format!(
            "{name} has {len} entries for {nv} vertices"
        )))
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
        assert_eq!(m.get_face(1), None);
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

    /// The review's crafted offset table `[0, 10, 3]` made the old validator index past the
    /// corners; every malformed table is now an error.
    #[test]
    fn malformed_face_starts_are_errors_not_panics() {
        let base = quad().into_parts();
        for starts in [
            vec![0, 10, 3],
            vec![],
            vec![1, 4],
            vec![0, 4, 2],
            vec![0, 5],
        ] {
            let mut p = base.clone();
            p.face_starts.clone_from(&starts);
            let e = PolyMesh::from_parts(p).expect_err("malformed offsets");
            assert!(matches!(e, MeshError::Inconsistent(_)), "{starts:?}: {e}");
        }
        let mut p = base.clone();
        p.line_starts = vec![0, 3];
        p.line_vertices = vec![0, 1];
        assert!(PolyMesh::from_parts(p).is_err());
        let mut p = base;
        p.push_line(&[2]);
        assert_eq!(
            PolyMesh::from_parts(p).unwrap_err(),
            MeshError::TooFewLineVertices {
                line: 0,
                vertices: 1
            }
        );
    }

    #[test]
    fn attribute_lengths_and_indices_are_checked() {
        let base = quad().into_parts();
        let mut p = base.clone();
        p.colors = Some(vec![Rgb::WHITE; 3]);
        assert_eq!(
            PolyMesh::from_parts(p).unwrap_err().to_string(),
            "inconsistent mesh arrays: colors has 3 entries for 4 vertices"
        );
        let mut p = base.clone();
        p.uvs = Attribute::PerVertex(vec![Point2::new(0.0, 0.0); 5]);
        assert!(PolyMesh::from_parts(p).is_err());
        let mut p = base.clone();
        p.normals = Attribute::PerCorner {
            values: vec![Normal3::new(0.0, 0.0, 1.0)],
            indices: vec![0, 0, NO_INDEX, 1],
        };
        assert_eq!(
            PolyMesh::from_parts(p).unwrap_err().to_string(),
            "face 0 references normal 1, but the mesh has only 1 (indices start at 0)"
        );
        let mut p = base.clone();
        p.uvs = Attribute::PerCorner {
            values: vec![],
            indices: vec![NO_INDEX; 3],
        };
        assert!(PolyMesh::from_parts(p).is_err());
        let mut p = base.clone();
        p.points = vec![4];
        assert_eq!(
            PolyMesh::from_parts(p).unwrap_err().to_string(),
            "point 0 references vertex 4, but the mesh has only 4 (indices start at 0)"
        );
        let mut p = base;
        p.groups = vec![FaceRange {
            name: "g".into(),
            start: 2,
        }];
        assert!(PolyMesh::from_parts(p).is_err());
    }

    #[test]
    fn non_finite_values_are_refused() {
        let base = quad().into_parts();
        let mut p = base.clone();
        p.positions[2].y = f32::INFINITY;
        assert_eq!(
            PolyMesh::from_parts(p).unwrap_err().to_string(),
            "position 2 has a non-finite value ((1, inf, 0)); mesh values must be finite"
        );
        let mut p = base.clone();
        p.weights = Some(vec![1.0, f32::NAN, 1.0, 1.0]);
        assert!(matches!(
            PolyMesh::from_parts(p),
            Err(MeshError::NonFinite {
                what: "weight",
                index: 1,
                ..
            })
        ));
        let mut p = base;
        p.uvs = Attribute::PerCorner {
            values: vec![Point2::new(f32::NAN, 0.0)],
            indices: vec![NO_INDEX; 4],
        };
        assert!(PolyMesh::from_parts(p).is_err());
        let mut m = quad();
        let before = m.clone();
        assert!(m
            .map_positions(|p| Point3::new(p.x, f32::INFINITY, p.z))
            .is_err());
        assert_eq!(m, before);
        m.map_positions(|p| p + luxel_math::Vector3::new(1.0, 0.0, 0.0))
            .unwrap();
        assert_eq!(m.positions()[0], Point3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn push_face_keeps_the_invariant() {
        let mut m = quad();
        assert!(m.push_face(&[0, 1]).is_err());
        assert!(m.push_face(&[0, 1, 9]).is_err());
        assert_eq!(m.num_faces(), 1);
        let mut p = m.into_parts();
        p.uvs = Attribute::PerCorner {
            values: vec![Point2::new(0.5, 0.5)],
            indices: vec![0; 4],
        };
        let mut m = PolyMesh::from_parts(p).unwrap();
        m.push_face(&[0, 2, 3]).unwrap();
        assert_eq!(m.corner_uv(4), None);
        assert_eq!(m.corner_uv(3), Some(Point2::new(0.5, 0.5)));
    }

    #[test]
    fn reverse_faces_keeps_first_corner_and_attributes() {
        let mut p = quad().into_parts();
        p.uvs = Attribute::PerCorner {
            values: (0..4).map(|i| Point2::new(i as f32, 0.0)).collect(),
            indices: vec![0, 1, 2, 3],
        };
        let mut m = PolyMesh::from_parts(p).unwrap();
        m.reverse_faces();
        assert_eq!(m.face(0), &[0, 3, 2, 1]);
        assert_eq!(m.corner_uv(1), Some(Point2::new(3.0, 0.0)));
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
        assert!(TriMesh::new(vec![Point3::ZERO], vec![[0, 0, 1]]).is_err());
        assert!(t.clone().with_normals(vec![Normal3::ZERO; 2]).is_err());
        let n = t
            .with_normals(vec![Normal3::new(0.0, 0.0, 1.0); 3])
            .unwrap();
        assert_eq!(
            n.to_poly().corner_normal(2),
            Some(Normal3::new(0.0, 0.0, 1.0))
        );
        assert_eq!(n.triangle(1), None);
    }
}
