//! The scene as the tracer sees it: world-space triangles, the shape each belongs to, and
//! the emitting triangles with their areas for light sampling.

use crate::error::TraceError;
use crate::path::Tracer;
use luxel_accel::{Triangles, WideBvh};
use luxel_math::{Point3, Rgb};
use luxel_scene::{Material, Scene};

/// World-space triangles of a scene with what shading needs per triangle.
#[derive(Clone, Debug)]
pub struct RenderGeometry {
    pub(crate) positions: Vec<Point3>,
    pub(crate) indices: Vec<[u32; 3]>,
    /// Per triangle: its material.
    pub(crate) material: Vec<Material>,
    /// Per triangle: the radiance it emits from its front, if any.
    pub(crate) emission: Vec<Option<Rgb>>,
    /// The emitting triangles (indices) and the running sum of their areas.
    pub(crate) lights: Vec<u32>,
    pub(crate) light_cdf: Vec<f32>,
}

impl RenderGeometry {
    /// Flattens `scene`'s shapes into triangles (degenerate ones are kept and never hit; an
    /// emitter of zero area is never sampled).
    #[must_use]
    pub fn new(scene: &Scene) -> Self {
        let mut g = Self {
            positions: Vec::new(),
            indices: Vec::new(),
            material: Vec::new(),
            emission: Vec::new(),
            lights: Vec::new(),
            light_cdf: Vec::new(),
        };
        let mut area_sum = 0.0f64;
        for shape in scene.shapes() {
            let material = scene.materials()[shape.material];
            let emits = shape
                .emission
                .filter(|l| l.r > 0.0 || l.g > 0.0 || l.b > 0.0);
            for [a, b, c] in shape.triangles() {
                let base = g.positions.len() as u32;
                g.positions.extend([a, b, c]);
                let tri = g.indices.len() as u32;
                g.indices.push([base, base + 1, base + 2]);
                g.material.push(material);
                g.emission.push(emits);
                let area = 0.5 * f64::from((b - a).cross(c - a).length());
                if emits.is_some() && area > 0.0 && area.is_finite() {
                    area_sum += area;
                    g.lights.push(tri);
                    g.light_cdf.push(area_sum as f32);
                }
            }
        }
        g
    }

    /// The number of triangles.
    #[must_use]
    pub fn num_triangles(&self) -> usize {
        self.indices.len()
    }

    /// The total area of the emitting triangles.
    #[must_use]
    pub fn light_area(&self) -> f32 {
        self.light_cdf.last().copied().unwrap_or(0.0)
    }

    /// The tracer over this geometry (builds the BVH).
    ///
    /// # Errors
    /// [`TraceError::Accel`] for more triangles than the BVH indexes.
    pub fn tracer(&self) -> Result<Tracer<'_>, TraceError> {
        let tris = Triangles::new(&self.positions, &self.indices)?;
        let bvh: WideBvh<Triangles<'_>> = WideBvh::build(tris)?;
        Ok(Tracer {
            geometry: self,
            tris,
            bvh,
        })
    }
}
