//! Shapes: triangles (rectangles, cubes, meshes) and analytic spheres and disks.

use luxel_math::{Normal3, Point3, Rgb, Transform, Vector3};
use std::sync::Arc;

/// The most triangles one mesh may have (`2^31`; the tracer indexes all of a scene's
/// triangles with `u32`).
pub const MAX_MESH_TRIANGLES: usize = 1 << 31;

/// A triangle mesh in its own space: positions, index triples and optional per-vertex
/// shading normals. Checked when made ([`TriangleMesh::new`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleMesh {
    positions: Vec<Point3>,
    indices: Vec<[u32; 3]>,
    normals: Option<Vec<Normal3>>,
}

impl TriangleMesh {
    /// A mesh of `positions` and the triangles `indices` into them, with one shading normal
    /// per position or none.
    ///
    /// # Errors
    /// A message for an index out of range, a non-finite position or normal, a normal count
    /// other than the position count, no triangles, or more than [`MAX_MESH_TRIANGLES`].
    pub fn new(
        positions: Vec<Point3>,
        indices: Vec<[u32; 3]>,
        normals: Option<Vec<Normal3>>,
    ) -> Result<Self, String> {
        if indices.is_empty() {
            return Err("the mesh has no triangles".into());
        }
        if indices.len() > MAX_MESH_TRIANGLES || positions.len() > u32::MAX as usize {
            return Err(format!(
                "the mesh has {} triangles and {} vertices: at most {MAX_MESH_TRIANGLES} and {}",
                indices.len(),
                positions.len(),
                u32::MAX
            ));
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(format!("vertex {i} is not finite"));
        }
        let n = positions.len();
        for (t, tri) in indices.iter().enumerate() {
            if let Some(&bad) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(format!(
                    "triangle {t} refers to vertex {bad}, but there are {n} vertices"
                ));
            }
        }
        if let Some(ns) = &normals {
            if ns.len() != n {
                return Err(format!(
                    "{} normals for {n} vertices: there must be one per vertex",
                    ns.len()
                ));
            }
            if let Some(i) = ns.iter().position(|v| !v.is_finite()) {
                return Err(format!("normal {i} is not finite"));
            }
        }
        Ok(Self {
            positions,
            indices,
            normals,
        })
    }

    /// The vertex positions.
    #[must_use]
    pub fn positions(&self) -> &[Point3] {
        &self.positions
    }

    /// The triangles, as index triples into [`Self::positions`].
    #[must_use]
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// The per-vertex shading normals, if any.
    #[must_use]
    pub fn normals(&self) -> Option<&[Normal3]> {
        self.normals.as_deref()
    }
}

/// A shape's geometry in its own space.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// The square `[-1, 1]²` in the `z = 0` plane, facing `+z` (Mitsuba's `rectangle`).
    Rectangle,
    /// The cube `[-1, 1]³`, facing outward (Mitsuba's `cube`).
    Cube,
    /// The unit sphere around the origin, facing outward (Mitsuba's `sphere`). Its
    /// `to_world` must be a similarity (rotation, uniform scale, translation, possibly a
    /// mirror): an ellipsoid is refused.
    Sphere,
    /// The unit disk in the `z = 0` plane, facing `+z` (Mitsuba's `disk`). Its `to_world`
    /// must map it to a round disk (the images of `x` and `y` orthogonal and of one
    /// length): an ellipse is refused.
    Disk,
    /// A triangle mesh (from an OBJ or PLY file, or made in code), each triangle facing the
    /// side its winding turns counter-clockwise.
    Mesh(Arc<TriangleMesh>),
}

/// A sphere or disk in world space, as the tracer intersects it analytically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Analytic {
    /// A sphere; its front faces outward unless `inward`.
    Sphere {
        /// Centre.
        center: Point3,
        /// Radius, `> 0`.
        radius: f32,
        /// The front faces the centre (`flip_normals`).
        inward: bool,
    },
    /// A round disk, its front facing `normal`.
    Disk {
        /// Centre.
        center: Point3,
        /// Unit normal of the front.
        normal: Normal3,
        /// Radius, `> 0`.
        radius: f32,
    },
}

/// A shape placed in the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// Its geometry.
    pub geometry: Geometry,
    /// Object to world.
    pub to_world: Transform,
    /// Index of its material in the scene.
    pub material: usize,
    /// Radiance emitted from its front side, for an area light.
    pub emission: Option<Rgb>,
    /// Turn the shape's front to the other side (Mitsuba's `flip_normals`): a cube then
    /// faces inward.
    pub flip_normals: bool,
    /// The material applies on both sides (Mitsuba's `twosided` BSDF): seen from the back,
    /// the surface reflects as from the front. Emission stays on the front only.
    pub two_sided: bool,
}

/// The rectangle's corners, counter-clockwise seen from `+z`.
const RECT: [[f32; 3]; 4] = [
    [-1.0, -1.0, 0.0],
    [1.0, -1.0, 0.0],
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
];

/// The scale of a similarity transform's linear part (`|M x| = s |x|` for every `x`), or
/// `None` if it is not one, within a relative tolerance of `1e-4` (so that matrices written
/// with seven digits pass).
fn similarity_scale(axes: [Vector3; 3]) -> Option<f32> {
    let lens = axes.map(Vector3::length);
    let s = (lens[0] + lens[1] + lens[2]) / 3.0;
    if !(s.is_finite() && s > 0.0) {
        return None;
    }
    let tol = 1e-4;
    let same = lens.iter().all(|l| (l - s).abs() <= tol * s);
    let orth = [(0, 1), (0, 2), (1, 2)]
        .iter()
        .all(|&(i, j)| axes[i].dot(axes[j]).abs() <= tol * s * s);
    (same && orth).then_some(s)
}

impl Shape {
    /// The number of triangles [`Self::triangles`] gives (0 for spheres and disks).
    #[must_use]
    pub fn num_triangles(&self) -> usize {
        match &self.geometry {
            Geometry::Rectangle => 2,
            Geometry::Cube => 12,
            Geometry::Sphere | Geometry::Disk => 0,
            Geometry::Mesh(m) => m.indices().len(),
        }
    }

    /// The sphere or disk in world space, or `None` for a triangle shape.
    ///
    /// # Errors
    /// A message when `to_world` is not a similarity for a sphere, or does not keep a disk
    /// round.
    pub fn analytic(&self) -> Result<Option<Analytic>, String> {
        let t = &self.to_world;
        let axes = [Vector3::X, Vector3::Y, Vector3::Z].map(|a| t.transform_vector(a));
        let center = t.transform_point(Point3::ORIGIN);
        match self.geometry {
            Geometry::Sphere => {
                let radius = similarity_scale(axes).ok_or_else(|| {
                    "sphere: to_world must be a rotation, uniform scale and translation (an \
                     ellipsoid is not a sphere)"
                        .to_string()
                })?;
                Ok(Some(Analytic::Sphere {
                    center,
                    radius,
                    inward: self.flip_normals,
                }))
            }
            Geometry::Disk => {
                // The in-plane axes must stay orthogonal and of one length; the normal is the
                // inverse transpose's image of z, whatever the scale along it.
                let third = axes[0]
                    .cross(axes[1])
                    .try_normalize()
                    .unwrap_or(Vector3::ZERO)
                    * axes[0].length();
                let radius = similarity_scale([axes[0], axes[1], third]).ok_or_else(|| {
                    "disk: to_world must keep the disk round (an ellipse is not supported; use \
                     a mesh)"
                        .to_string()
                })?;
                let n = t.transform_normal(Normal3::new(0.0, 0.0, 1.0)).normalize();
                let normal = if self.flip_normals { -n } else { n };
                if !normal.is_finite() {
                    return Err("disk: to_world is degenerate".into());
                }
                Ok(Some(Analytic::Disk {
                    center,
                    normal,
                    radius,
                }))
            }
            _ => Ok(None),
        }
    }

    /// The shape's triangles in world space (none for spheres and disks), each wound
    /// counter-clockwise seen from its front, so that `(b - a) x (c - a)` is the front normal
    /// (also under a `to_world` that mirrors: the winding is then reversed, as the normal
    /// transforms by the inverse transpose).
    #[must_use]
    pub fn triangles(&self) -> Vec<[Point3; 3]> {
        let local: Vec<[[f32; 3]; 3]> = match &self.geometry {
            Geometry::Rectangle => vec![[RECT[0], RECT[1], RECT[2]], [RECT[0], RECT[2], RECT[3]]],
            Geometry::Cube => cube_triangles(),
            Geometry::Sphere | Geometry::Disk => Vec::new(),
            Geometry::Mesh(m) => m
                .indices()
                .iter()
                .map(|t| {
                    t.map(|i| {
                        let p = m.positions()[i as usize];
                        [p.x, p.y, p.z]
                    })
                })
                .collect(),
        };
        let flip = self.to_world.swaps_handedness() != self.flip_normals;
        local
            .into_iter()
            .map(|t| {
                let [a, b, c] = t.map(|p| self.to_world.transform_point(Point3::from(p)));
                if flip {
                    [a, c, b]
                } else {
                    [a, b, c]
                }
            })
            .collect()
    }
}

/// The cube's twelve triangles, two per face, facing outward.
fn cube_triangles() -> Vec<[[f32; 3]; 3]> {
    let mut out = Vec::with_capacity(12);
    // Each face: its axis, its side, and two in-face axes ordered so that u x v = outward.
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let (u, v) = if side > 0.0 {
                ((axis + 1) % 3, (axis + 2) % 3)
            } else {
                ((axis + 2) % 3, (axis + 1) % 3)
            };
            let corner = |su: f32, sv: f32| {
                let mut p = [0.0; 3];
                p[axis] = side;
                p[u] = su;
                p[v] = sv;
                p
            };
            let q = [
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0),
            ];
            out.push([q[0], q[1], q[2]]);
            out.push([q[0], q[2], q[3]]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Vector3;

    fn normal(t: &[Point3; 3]) -> Vector3 {
        (t[1] - t[0]).cross(t[2] - t[0])
    }

    #[test]
    fn the_rectangle_faces_plus_z_and_has_area_four() {
        let s = Shape {
            geometry: Geometry::Rectangle,
            to_world: Transform::IDENTITY,
            material: 0,
            emission: None,
            flip_normals: false,
            two_sided: false,
        };
        let tris = s.triangles();
        let area: f32 = tris.iter().map(|t| 0.5 * normal(t).length()).sum();
        assert!((area - 4.0).abs() < 1e-6);
        for t in &tris {
            assert!(normal(t).z > 0.0);
        }
    }

    #[test]
    fn the_cube_is_closed_faces_outward_and_has_area_twenty_four() {
        let s = Shape {
            geometry: Geometry::Cube,
            to_world: Transform::IDENTITY,
            material: 0,
            emission: None,
            flip_normals: false,
            two_sided: false,
        };
        let tris = s.triangles();
        assert_eq!(tris.len(), 12);
        let area: f32 = tris.iter().map(|t| 0.5 * normal(t).length()).sum();
        assert!((area - 24.0).abs() < 1e-5);
        // Outward: the normal points away from the centre (divergence theorem: volume 8).
        let volume: f32 = tris
            .iter()
            .map(|t| {
                let c = Vector3::new(t[0].x, t[0].y, t[0].z);
                c.dot(normal(t)) / 6.0
            })
            .sum();
        assert!((volume - 8.0).abs() < 1e-5, "volume {volume}");
    }

    #[test]
    fn a_mirroring_transform_keeps_the_front_where_the_normal_goes() {
        let s = Shape {
            geometry: Geometry::Rectangle,
            to_world: Transform::scale(1.0, 1.0, -1.0),
            material: 0,
            emission: None,
            flip_normals: false,
            two_sided: false,
        };
        // The normal (0, 0, 1) maps by the inverse transpose to (0, 0, -1).
        for t in &s.triangles() {
            assert!(normal(t).z < 0.0);
        }
    }
}
