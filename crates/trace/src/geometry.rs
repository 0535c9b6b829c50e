//! The scene as the tracer sees it: world-space triangles and analytic shapes, what each
//! belongs to, and the emitters.

use crate::error::TraceError;
use crate::lights::{AreaSampler, Emitter};
use crate::path::Tracer;
use crate::RectangleSampling;
use luxel_accel::{BvhOptions, Shape as AccelShape, Shapes, Triangles, WideBvh};
use luxel_math::{Normal3, Point3, Rgb, Vector3};
use luxel_scene::{Analytic, Geometry, Light, Material, Scene, Shape};

/// What the tracer keeps of each scene shape.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShapeInfo {
    /// Index into the scene's materials.
    pub material: u32,
    /// The radiance emitted from the front, if any (non-black).
    pub emission: Option<Rgb>,
    /// The emitter made of this shape, if it emits.
    pub emitter: Option<u32>,
    /// The material applies on both sides.
    pub two_sided: bool,
    /// The shape's triangles carry per-vertex shading normals.
    pub smooth: bool,
    /// For an analytic sphere: its front faces inward.
    pub inward: bool,
    /// The direction anisotropic materials align their `x` axis with (projected onto the
    /// tangent plane): the image of the shape's local `x` axis (`y` where that is the
    /// normal); for spheres, their pole axis, crossed with the point's offset from the centre
    /// (the direction of increasing longitude).
    pub tangent: Vector3,
    /// Spheres: the centre, for the tangent.
    pub sphere_center: Option<Point3>,
}

/// World-space geometry of a scene with what shading needs.
#[derive(Clone, Debug)]
pub struct RenderGeometry {
    pub(crate) positions: Vec<Point3>,
    /// Per position: the shading normal (zero where the shape has none).
    pub(crate) normals: Vec<Normal3>,
    pub(crate) indices: Vec<[u32; 3]>,
    /// Per triangle: the scene shape it belongs to.
    pub(crate) tri_shape: Vec<u32>,
    /// Spheres and disks, and the scene shape of each.
    pub(crate) analytic: Vec<AccelShape>,
    pub(crate) analytic_shape: Vec<u32>,
    pub(crate) shapes: Vec<ShapeInfo>,
    pub(crate) materials: Vec<Material>,
    /// Every emitter: area lights, point and directional lights, the environment.
    pub(crate) emitters: Vec<Emitter>,
    /// Emitting triangles of all area lights (each area light owns a range) and the running
    /// sum of their areas within their light.
    pub(crate) light_tris: Vec<LightTriangle>,
    pub(crate) light_cdf: Vec<f32>,
    /// The environment's radiance and its emitter index.
    pub(crate) environment: Option<(Rgb, u32)>,
}

/// Whether `c` emits anything.
fn emits(c: Rgb) -> bool {
    c.r > 0.0 || c.g > 0.0 || c.b > 0.0
}

impl RenderGeometry {
    /// Flattens `scene`'s shapes into world-space triangles and analytic shapes (degenerate
    /// triangles are kept and never hit; an emitter of zero area is never sampled), and
    /// gathers the emitters, rectangles sampled by area.
    #[must_use]
    pub fn new(scene: &Scene) -> Self {
        Self::with_sampling(scene, RectangleSampling::Area)
    }

    /// As [`Self::new`], with rectangular area lights sampled as `rectangles` says.
    #[must_use]
    pub fn with_sampling(scene: &Scene, rectangles: RectangleSampling) -> Self {
        let tri_count: usize = scene.shapes().iter().map(|s| s.num_triangles()).sum();
        let mut g = Self {
            positions: Vec::with_capacity(3 * tri_count.min(1 << 26)),
            normals: Vec::new(),
            indices: Vec::with_capacity(tri_count.min(1 << 26)),
            tri_shape: Vec::with_capacity(tri_count.min(1 << 26)),
            analytic: Vec::new(),
            analytic_shape: Vec::new(),
            shapes: Vec::with_capacity(scene.shapes().len()),
            materials: scene.materials().to_vec(),
            emitters: Vec::new(),
            light_tris: Vec::new(),
            light_cdf: Vec::new(),
            environment: None,
        };
        let mut any_smooth = false;
        for (si, shape) in scene.shapes().iter().enumerate() {
            let si = si as u32;
            let emission = shape.emission.filter(|&l| emits(l));
            let mut info = ShapeInfo {
                material: shape.material as u32,
                emission,
                emitter: None,
                two_sided: shape.two_sided,
                smooth: false,
                inward: false,
                tangent: shape
                    .to_world
                    .transform_vector(Vector3::X)
                    .try_normalize()
                    .unwrap_or(Vector3::X),
                sphere_center: None,
            };
            // Scene::new checked the transforms of spheres and disks.
            if let Ok(Some(a)) = shape.analytic() {
                let (accel, sampler) = match a {
                    Analytic::Sphere {
                        center,
                        radius,
                        inward,
                    } => {
                        info.inward = inward;
                        info.sphere_center = Some(center);
                        info.tangent = shape
                            .to_world
                            .transform_vector(Vector3::Z)
                            .try_normalize()
                            .unwrap_or(Vector3::Z);
                        (
                            AccelShape::Sphere { center, radius },
                            AreaSampler::Sphere {
                                center,
                                radius,
                                inward,
                            },
                        )
                    }
                    Analytic::Disk {
                        center,
                        normal,
                        radius,
                    } => (
                        AccelShape::Disk {
                            center,
                            normal,
                            radius,
                        },
                        AreaSampler::Disk {
                            center,
                            normal,
                            radius,
                        },
                    ),
                };
                g.analytic.push(accel);
                g.analytic_shape.push(si);
                if let Some(radiance) = emission {
                    if sampler.area() > 0.0 && sampler.area().is_finite() {
                        info.emitter = Some(g.emitters.len() as u32);
                        g.emitters.push(Emitter::Area { radiance, sampler });
                    }
                }
                g.shapes.push(info);
                continue;
            }
            let is_mesh = matches!(shape.geometry, Geometry::Mesh(_));
            let tris = if emission.is_some() || !is_mesh {
                shape.triangles()
            } else {
                Vec::new()
            };
            let first_light = g.light_tris.len();
            let mut area_sum = 0.0f64;
            if let Geometry::Mesh(mesh) = &shape.geometry {
                // Shared vertices, with their normals in world space.
                let base = g.positions.len() as u32;
                g.positions.extend(
                    mesh.positions()
                        .iter()
                        .map(|&p| shape.to_world.transform_point(p)),
                );
                let flip = shape.to_world.swaps_handedness() != shape.flip_normals;
                if let Some(ns) = mesh.normals() {
                    any_smooth = true;
                    info.smooth = true;
                    g.normals.resize(base as usize, Normal3::new(0.0, 0.0, 0.0));
                    let sign = if shape.flip_normals { -1.0 } else { 1.0 };
                    g.normals.extend(ns.iter().map(|&n| {
                        let w = shape.to_world.transform_normal(n);
                        w.try_normalize()
                            .map_or(Normal3::new(0.0, 0.0, 0.0), |w| w * sign)
                    }));
                }
                for (t, &[a, b, c]) in mesh.indices().iter().enumerate() {
                    let idx = if flip {
                        [base + a, base + c, base + b]
                    } else {
                        [base + a, base + b, base + c]
                    };
                    g.indices.push(idx);
                    g.tri_shape.push(si);
                    if emission.is_some() {
                        area_sum = push_light(&mut g, tris[t], area_sum);
                    }
                }
            } else {
                for [a, b, c] in tris {
                    let base = g.positions.len() as u32;
                    g.positions.extend([a, b, c]);
                    g.indices.push([base, base + 1, base + 2]);
                    g.tri_shape.push(si);
                    if emission.is_some() {
                        area_sum = push_light(&mut g, [a, b, c], area_sum);
                    }
                }
            }
            if let Some(radiance) = emission {
                let last = g.light_tris.len();
                if last > first_light && area_sum > 0.0 {
                    let (first, end, area) = (first_light as u32, last as u32, area_sum as f32);
                    let sampler = match rectangles {
                        RectangleSampling::SolidAngle => rectangle_sampler(shape, first, end, area),
                        RectangleSampling::Area => None,
                    }
                    .unwrap_or(AreaSampler::Triangles { first, end, area });
                    info.emitter = Some(g.emitters.len() as u32);
                    g.emitters.push(Emitter::Area { radiance, sampler });
                }
            }
            g.shapes.push(info);
        }
        if any_smooth {
            g.normals
                .resize(g.positions.len(), Normal3::new(0.0, 0.0, 0.0));
        } else {
            g.normals = Vec::new();
        }
        for light in scene.lights() {
            g.emitters.push(match *light {
                Light::Point {
                    position,
                    intensity,
                } => Emitter::Point {
                    position,
                    intensity,
                },
                Light::Directional {
                    direction,
                    irradiance,
                } => Emitter::Directional {
                    to_light: -direction.normalize(),
                    irradiance,
                },
            });
        }
        if let Some(env) = scene.environment().filter(|&l| emits(l)) {
            g.environment = Some((env, g.emitters.len() as u32));
            g.emitters.push(Emitter::Environment { radiance: env });
        }
        g
    }

    /// The number of triangles.
    #[must_use]
    pub fn num_triangles(&self) -> usize {
        self.indices.len()
    }

    /// The number of spheres and disks.
    #[must_use]
    pub fn num_analytic(&self) -> usize {
        self.analytic.len()
    }

    /// The number of emitters (area lights count one per shape).
    #[must_use]
    pub fn num_emitters(&self) -> usize {
        self.emitters.len()
    }

    /// The tracer over this geometry (builds the BVHs).
    ///
    /// # Errors
    /// [`TraceError::Accel`] for more triangles than the BVH indexes.
    pub fn tracer(&self) -> Result<Tracer<'_>, TraceError> {
        let tris = Triangles::new(&self.positions, &self.indices)?;
        let bvh: WideBvh<Triangles<'_>> = if self.indices.len() <= SMALL_SCENE_TRIANGLES {
            WideBvh::build_with(
                tris,
                &BvhOptions {
                    max_leaf_size: 2,
                    leaf_block: 1,
                    ..BvhOptions::default()
                },
            )?
        } else {
            WideBvh::build(tris)?
        };
        let shapes = Shapes::new(&self.analytic)?;
        let shape_bvh = if self.analytic.is_empty() {
            None
        } else {
            Some(WideBvh::build(shapes)?)
        };
        Ok(Tracer {
            geometry: self,
            tris,
            bvh,
            shapes,
            shape_bvh,
        })
    }
}

/// An emitting triangle as light sampling needs it: its corners, in the order of its
/// winding, and its unit front normal.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightTriangle {
    pub corners: [Point3; 3],
    pub normal: Normal3,
}

/// Up to this many triangles, the BVH's leaves hold at most two triangles each and the SAH
/// counts them one by one: in a scene this small (the Cornell box has 36) most rays reach a
/// leaf whose four-wide packet would be mostly misses.
const SMALL_SCENE_TRIANGLES: usize = 1024;

/// Adds the triangle with corners `p` to the light triangles, returning the new running area.
fn push_light(g: &mut RenderGeometry, [a, b, c]: [Point3; 3], sum: f64) -> f64 {
    let cross = (b - a).cross(c - a);
    let area = 0.5 * f64::from(cross.length());
    if let (true, Some(n)) = (area > 0.0 && area.is_finite(), cross.try_normalize()) {
        g.light_tris.push(LightTriangle {
            corners: [a, b, c],
            normal: Normal3::new(n.x, n.y, n.z),
        });
        g.light_cdf.push((sum + area) as f32);
        sum + area
    } else {
        sum
    }
}

/// The solid-angle sampler of a rectangle whose `to_world` keeps its right angles.
fn rectangle_sampler(shape: &Shape, first: u32, end: u32, area: f32) -> Option<AreaSampler> {
    if !matches!(shape.geometry, Geometry::Rectangle) {
        return None;
    }
    let t = &shape.to_world;
    let corner = t.transform_point(Point3::new(-1.0, -1.0, 0.0));
    let ex = t.transform_point(Point3::new(1.0, -1.0, 0.0)) - corner;
    let ey = t.transform_point(Point3::new(-1.0, 1.0, 0.0)) - corner;
    let (lx, ly) = (ex.length(), ey.length());
    if !(lx > 0.0 && ly > 0.0 && lx.is_finite() && ly.is_finite()) {
        return None;
    }
    if ex.dot(ey).abs() > 1e-4 * lx * ly {
        return None;
    }
    // The front: the winding normal of the shape's triangles.
    let [a, b, c] = *shape.triangles().first()?;
    let normal = (b - a).cross(c - a).try_normalize()?;
    Some(AreaSampler::Rectangle {
        corner,
        ex,
        ey,
        normal,
        first,
        end,
        area,
    })
}
