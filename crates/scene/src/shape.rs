//! Shapes, as the triangles a renderer traces.

use luxel_math::{Point3, Rgb, Transform};

/// A shape's geometry in its own space.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// The square `[-1, 1]²` in the `z = 0` plane, facing `+z` (Mitsuba's `rectangle`).
    Rectangle,
    /// The cube `[-1, 1]³`, facing outward (Mitsuba's `cube`).
    Cube,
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
}

/// The rectangle's corners, counter-clockwise seen from `+z`.
const RECT: [[f32; 3]; 4] = [
    [-1.0, -1.0, 0.0],
    [1.0, -1.0, 0.0],
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
];

impl Shape {
    /// The shape's triangles in world space, each wound counter-clockwise seen from its
    /// front, so that `(b - a) x (c - a)` is the front normal (also under a `to_world` that
    /// mirrors: the winding is then reversed, as the normal transforms by the inverse
    /// transpose).
    #[must_use]
    pub fn triangles(&self) -> Vec<[Point3; 3]> {
        let local: Vec<[[f32; 3]; 3]> = match self.geometry {
            Geometry::Rectangle => vec![[RECT[0], RECT[1], RECT[2]], [RECT[0], RECT[2], RECT[3]]],
            Geometry::Cube => cube_triangles(),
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
        };
        // The normal (0, 0, 1) maps by the inverse transpose to (0, 0, -1).
        for t in &s.triangles() {
            assert!(normal(t).z < 0.0);
        }
    }
}
