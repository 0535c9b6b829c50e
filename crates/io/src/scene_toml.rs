//! luxel's TOML scene format (version 1): read into a checked [`luxel_scene::Scene`].
//!
//! The format, every field with its default, is documented in the README ("Scene files").
//! In short:
//!
//! ```toml
//! [camera]                    # type = "perspective" (default) or "thinlens"
//! fov = 39.3077               # degrees, across fov_axis (x, y, smaller, larger, diagonal)
//! look_at = { eye = [0, 0, 3.9], target = [0, 0, 0], up = [0, 1, 0] }
//! [film]
//! width = 256
//! height = 256
//! [integrator]                # type = "path"
//! max_depth = 8
//! [sampler]
//! spp = 64
//! [materials.white]
//! type = "diffuse"
//! reflectance = [0.8, 0.8, 0.8]
//! [[shapes]]
//! type = "rectangle"
//! material = "white"
//! transform = [{ scale = [2, 2, 1] }, { translate = [0, -1, 0] }]
//! ```
//!
//! Unknown tables, fields and types are errors (a misspelt field would otherwise be
//! silently ignored), reported with the file, the line and the reason; so are references to
//! undefined materials and every value the scene checks refuse. A scene file is at most
//! [`MAX_SCENE_BYTES`]; only a regular file or a FIFO is read.

use crate::mesh_file::{read_input, InputError};
use crate::scene_mesh::{load_scene_mesh, SceneReadOptions};
use luxel_math::{Point3, Rgb, Transform, Vector3};
use luxel_scene::{
    metal, Camera, Conductor, Dielectric, Diffuse, DirectSettings, Distribution, Film, Filter,
    FovAxis, FresnelModel, Geometry, Integrator, Light, Material, Microfacet, Mirror, PathSettings,
    Plastic, RoughConductor, RoughDielectric, Scene, SceneParts, Shape, WhittedSettings,
    METAL_NAMES,
};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The largest scene file read (1 MiB: scenes name their meshes, they do not hold them).
pub const MAX_SCENE_BYTES: u64 = 1 << 20;

/// Why a scene file could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct SceneReadError {
    /// The file.
    pub path: PathBuf,
    /// The line (1-based) the problem is on, where known.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    camera: toml::Spanned<RawCamera>,
    #[serde(default)]
    film: RawFilm,
    #[serde(default)]
    integrator: RawIntegrator,
    #[serde(default)]
    sampler: RawSampler,
    #[serde(default)]
    environment: Option<RawEnvironment>,
    #[serde(default)]
    materials: BTreeMap<String, toml::Spanned<RawMaterial>>,
    #[serde(default)]
    shapes: Vec<toml::Spanned<RawShape>>,
    #[serde(default)]
    lights: Vec<toml::Spanned<RawLight>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    #[serde(default = "default_camera_type", rename = "type")]
    kind: String,
    #[serde(default = "default_fov")]
    fov: f32,
    #[serde(default)]
    fov_axis: RawFovAxis,
    #[serde(default)]
    look_at: Option<RawLookAt>,
    #[serde(default)]
    transform: Vec<RawTransform>,
    #[serde(default)]
    aperture_radius: Option<f32>,
    #[serde(default)]
    focus_distance: Option<f32>,
}

fn default_camera_type() -> String {
    "perspective".into()
}

fn default_fov() -> f32 {
    40.0
}

#[derive(Deserialize, Default, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum RawFovAxis {
    #[default]
    X,
    Y,
    Smaller,
    Larger,
    Diagonal,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLookAt {
    eye: [f32; 3],
    target: [f32; 3],
    #[serde(default = "default_up")]
    up: [f32; 3],
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRotate {
    axis: [f32; 3],
    /// Degrees.
    angle: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTransform {
    #[serde(default)]
    translate: Option<[f32; 3]>,
    #[serde(default)]
    rotate: Option<RawRotate>,
    #[serde(default)]
    scale: Option<[f32; 3]>,
    /// Sixteen numbers, row by row.
    #[serde(default)]
    matrix: Option<Vec<f32>>,
    #[serde(default)]
    look_at: Option<RawLookAt>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFilm {
    #[serde(default = "default_side")]
    width: u32,
    #[serde(default = "default_side")]
    height: u32,
    #[serde(default)]
    filter: RawFilter,
}

impl Default for RawFilm {
    fn default() -> Self {
        Self {
            width: default_side(),
            height: default_side(),
            filter: RawFilter::default(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "lowercase")]
enum RawFilter {
    Box,
    Tent {
        #[serde(default = "default_tent_radius")]
        radius: f32,
    },
    Gaussian {
        #[serde(default = "default_stddev")]
        stddev: f32,
    },
}

impl Default for RawFilter {
    fn default() -> Self {
        RawFilter::Gaussian {
            stddev: default_stddev(),
        }
    }
}

fn default_tent_radius() -> f32 {
    1.0
}

fn default_stddev() -> f32 {
    0.5
}

fn default_side() -> u32 {
    256
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawIntegrator {
    #[serde(default, rename = "type")]
    kind: Option<String>,
    #[serde(default)]
    max_depth: Option<u32>,
    #[serde(default)]
    rr_depth: Option<u32>,
    #[serde(default)]
    emitter_samples: Option<u32>,
    #[serde(default)]
    bsdf_samples: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSampler {
    #[serde(default = "default_spp")]
    spp: u32,
}

impl Default for RawSampler {
    fn default() -> Self {
        Self { spp: default_spp() }
    }
}

fn default_spp() -> u32 {
    64
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEnvironment {
    radiance: [f32; 3],
    #[serde(default = "default_scale")]
    scale: f32,
}

fn default_scale() -> f32 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "lowercase")]
enum RawLight {
    Point {
        position: [f32; 3],
        intensity: [f32; 3],
        #[serde(default = "default_scale")]
        scale: f32,
    },
    Directional {
        direction: [f32; 3],
        irradiance: [f32; 3],
        #[serde(default = "default_scale")]
        scale: f32,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "lowercase")]
enum RawMaterial {
    Diffuse {
        #[serde(default = "default_grey")]
        reflectance: [f32; 3],
    },
    Mirror {
        #[serde(default = "default_white")]
        reflectance: [f32; 3],
    },
    Dielectric {
        #[serde(default = "default_int_ior")]
        int_ior: f32,
        #[serde(default = "default_ext_ior")]
        ext_ior: f32,
        #[serde(default)]
        fresnel: RawFresnel,
    },
    Conductor {
        #[serde(flatten)]
        metal: RawMetal,
        #[serde(default)]
        fresnel: RawFresnel,
    },
    RoughConductor {
        #[serde(flatten)]
        metal: RawMetal,
        #[serde(flatten)]
        rough: RawRough,
        #[serde(default)]
        fresnel: RawFresnel,
    },
    RoughDielectric {
        #[serde(flatten)]
        rough: RawRough,
        #[serde(default = "default_int_ior")]
        int_ior: f32,
        #[serde(default = "default_ext_ior")]
        ext_ior: f32,
    },
    Plastic {
        #[serde(default = "default_grey")]
        diffuse_reflectance: [f32; 3],
        #[serde(default = "default_white")]
        specular_reflectance: [f32; 3],
        #[serde(default = "default_plastic_ior")]
        int_ior: f32,
        #[serde(default = "default_ext_ior")]
        ext_ior: f32,
        #[serde(default)]
        nonlinear: bool,
    },
}

#[derive(Deserialize, Default, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum RawFresnel {
    #[default]
    Exact,
    Schlick,
}

impl From<RawFresnel> for FresnelModel {
    fn from(f: RawFresnel) -> Self {
        match f {
            RawFresnel::Exact => FresnelModel::Exact,
            RawFresnel::Schlick => FresnelModel::Schlick,
        }
    }
}

/// A conductor's index: a named metal, or `eta` and `k`.
#[derive(Deserialize)]
struct RawMetal {
    #[serde(default)]
    metal: Option<String>,
    #[serde(default)]
    eta: Option<[f32; 3]>,
    #[serde(default)]
    k: Option<[f32; 3]>,
    #[serde(default = "default_white")]
    specular_reflectance: [f32; 3],
}

impl RawMetal {
    /// `(eta, k)`: the named metal's, the given ones, or a perfect mirror's (η = 0, k = 1).
    fn index(&self) -> Result<(Rgb, Rgb), String> {
        match (&self.metal, self.eta, self.k) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                Err("give metal or eta and k, not both".into())
            }
            (Some(name), None, None) => metal(name).ok_or_else(|| {
                format!(
                    "unknown metal \"{name}\" (known: {})",
                    METAL_NAMES.join(", ")
                )
            }),
            (None, Some(eta), Some(k)) => Ok((rgb(eta), rgb(k))),
            (None, None, None) => Ok((Rgb::BLACK, Rgb::WHITE)),
            (None, _, _) => Err("give both eta and k".into()),
        }
    }
}

/// A microfacet distribution: `alpha`, or `alpha_u` and `alpha_v`.
#[derive(Deserialize)]
struct RawRough {
    #[serde(default)]
    distribution: RawDistribution,
    #[serde(default)]
    alpha: Option<f32>,
    #[serde(default)]
    alpha_u: Option<f32>,
    #[serde(default)]
    alpha_v: Option<f32>,
}

#[derive(Deserialize, Default, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum RawDistribution {
    #[default]
    Ggx,
    Beckmann,
}

impl RawRough {
    fn microfacet(&self) -> Result<Microfacet, String> {
        let distribution = match self.distribution {
            RawDistribution::Ggx => Distribution::Ggx,
            RawDistribution::Beckmann => Distribution::Beckmann,
        };
        let (alpha_u, alpha_v) = match (self.alpha, self.alpha_u, self.alpha_v) {
            (Some(a), None, None) => (a, a),
            (None, Some(u), Some(v)) => (u, v),
            (None, None, None) => (0.1, 0.1),
            (Some(_), _, _) => return Err("give alpha or alpha_u and alpha_v, not both".into()),
            (None, _, _) => return Err("give both alpha_u and alpha_v".into()),
        };
        Ok(Microfacet {
            distribution,
            alpha_u,
            alpha_v,
        })
    }
}

fn default_plastic_ior() -> f32 {
    Plastic::default().int_ior
}

/// The material of a `[materials.NAME]` table.
fn material(m: &RawMaterial) -> Result<Material, String> {
    Ok(match m {
        RawMaterial::Diffuse { reflectance } => Material::Diffuse(Diffuse {
            reflectance: rgb(*reflectance),
        }),
        RawMaterial::Mirror { reflectance } => Material::Mirror(Mirror {
            reflectance: rgb(*reflectance),
        }),
        RawMaterial::Dielectric {
            int_ior,
            ext_ior,
            fresnel,
        } => Material::Dielectric(Dielectric {
            int_ior: *int_ior,
            ext_ior: *ext_ior,
            fresnel: (*fresnel).into(),
        }),
        RawMaterial::Conductor { metal, fresnel } => {
            let (eta, k) = metal.index()?;
            Material::Conductor(Conductor {
                eta,
                k,
                specular_reflectance: rgb(metal.specular_reflectance),
                fresnel: (*fresnel).into(),
            })
        }
        RawMaterial::RoughConductor {
            metal,
            rough,
            fresnel,
        } => {
            let (eta, k) = metal.index()?;
            Material::RoughConductor(RoughConductor {
                microfacet: rough.microfacet()?,
                eta,
                k,
                specular_reflectance: rgb(metal.specular_reflectance),
                fresnel: (*fresnel).into(),
            })
        }
        RawMaterial::RoughDielectric {
            rough,
            int_ior,
            ext_ior,
        } => Material::RoughDielectric(RoughDielectric {
            microfacet: rough.microfacet()?,
            int_ior: *int_ior,
            ext_ior: *ext_ior,
        }),
        RawMaterial::Plastic {
            diffuse_reflectance,
            specular_reflectance,
            int_ior,
            ext_ior,
            nonlinear,
        } => Material::Plastic(Plastic {
            diffuse_reflectance: rgb(*diffuse_reflectance),
            specular_reflectance: rgb(*specular_reflectance),
            int_ior: *int_ior,
            ext_ior: *ext_ior,
            nonlinear: *nonlinear,
        }),
    })
}

fn default_grey() -> [f32; 3] {
    [0.5; 3]
}

fn default_white() -> [f32; 3] {
    [1.0; 3]
}

fn default_int_ior() -> f32 {
    Dielectric::default().int_ior
}

fn default_ext_ior() -> f32 {
    Dielectric::default().ext_ior
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShape {
    #[serde(rename = "type")]
    kind: RawGeometry,
    material: String,
    #[serde(default)]
    transform: Vec<RawTransform>,
    #[serde(default)]
    emission: Option<[f32; 3]>,
    #[serde(default = "default_scale")]
    emission_scale: f32,
    #[serde(default)]
    flip_normals: bool,
    #[serde(default)]
    two_sided: bool,
    /// Spheres: the centre, applied before `transform`.
    #[serde(default)]
    center: Option<[f32; 3]>,
    /// Spheres and disks: the radius, applied before `transform`.
    #[serde(default)]
    radius: Option<f32>,
    /// Meshes: the OBJ or PLY file, relative to the scene file's folder.
    #[serde(default)]
    file: Option<String>,
    /// Meshes: ignore the file's vertex normals and shade flat.
    #[serde(default)]
    face_normals: bool,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum RawGeometry {
    Rectangle,
    Cube,
    Sphere,
    Disk,
    Mesh,
}

fn rgb(c: [f32; 3]) -> Rgb {
    Rgb::new(c[0], c[1], c[2])
}

/// Byte offsets where lines start, for finding the line of an offset in `O(log n)` (a scan
/// per lookup would make a file of many shapes quadratic).
struct Lines(Vec<usize>);

impl Lines {
    fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(memchr::memchr_iter(b'\n', text.as_bytes()).map(|i| i + 1));
        Self(starts)
    }

    /// The 1-based line of byte `offset`.
    fn of(&self, offset: usize) -> usize {
        self.0.partition_point(|&start| start <= offset)
    }
}

/// The transform of a list of steps, applied first to last.
fn compose(steps: &[RawTransform]) -> Result<Transform, String> {
    let mut t = Transform::IDENTITY;
    for (i, s) in steps.iter().enumerate() {
        let given = usize::from(s.translate.is_some())
            + usize::from(s.rotate.is_some())
            + usize::from(s.scale.is_some())
            + usize::from(s.matrix.is_some())
            + usize::from(s.look_at.is_some());
        if given != 1 {
            return Err(format!(
                "transform step {}: give exactly one of translate, rotate, scale, matrix, look_at",
                i + 1
            ));
        }
        let step = if let Some(d) = s.translate {
            Transform::translate(Vector3::new(d[0], d[1], d[2]))
        } else if let Some(r) = &s.rotate {
            let axis = Vector3::new(r.axis[0], r.axis[1], r.axis[2]);
            if !(axis.is_finite() && axis.length() > 0.0 && r.angle.is_finite()) {
                return Err(format!(
                    "transform step {}: rotate needs a nonzero finite axis and a finite angle",
                    i + 1
                ));
            }
            Transform::rotate(axis.normalize(), r.angle.to_radians())
        } else if let Some(k) = s.scale {
            Transform::scale(k[0], k[1], k[2])
        } else if let Some(m) = &s.matrix {
            let rows: [f32; 16] = m.as_slice().try_into().map_err(|_| {
                format!(
                    "transform step {}: a matrix has 16 numbers (row by row), not {}",
                    i + 1,
                    m.len()
                )
            })?;
            luxel_scene::builtin::transform_from_rows(rows).ok_or_else(|| {
                format!(
                    "transform step {}: the matrix is singular or not finite",
                    i + 1
                )
            })?
        } else if let Some(l) = &s.look_at {
            look_at(l).map_err(|m| format!("transform step {}: {m}", i + 1))?
        } else {
            return Err(format!("transform step {}: empty", i + 1));
        };
        t = step * t;
    }
    let m = t.matrix();
    if !m.is_finite() || m.determinant() == 0.0 {
        return Err("the transform is singular (a scale by 0?) or not finite".into());
    }
    Ok(t)
}

/// Mitsuba's look-at: `+z` towards the target, `+y` up, `+x` to the image's left.
fn look_at(l: &RawLookAt) -> Result<Transform, String> {
    let eye = Point3::new(l.eye[0], l.eye[1], l.eye[2]);
    let target = Point3::new(l.target[0], l.target[1], l.target[2]);
    let up = Vector3::new(l.up[0], l.up[1], l.up[2]);
    let dir = (target - eye)
        .try_normalize()
        .ok_or("look_at: eye and target are the same point")?;
    let left = up
        .cross(dir)
        .try_normalize()
        .ok_or("look_at: up is parallel to the viewing direction")?;
    let new_up = dir.cross(left);
    let m = glam_cols([left, new_up, dir], eye);
    Transform::from_matrix(m).ok_or_else(|| "look_at: not finite".to_string())
}

fn glam_cols(axes: [Vector3; 3], origin: Point3) -> glam::Mat4 {
    glam::Mat4::from_cols(
        [axes[0].x, axes[0].y, axes[0].z, 0.0].into(),
        [axes[1].x, axes[1].y, axes[1].z, 0.0].into(),
        [axes[2].x, axes[2].y, axes[2].z, 0.0].into(),
        [origin.x, origin.y, origin.z, 1.0].into(),
    )
}

/// Parses a scene file's text with the default [`SceneReadOptions`]; `path` names it in
/// errors and is where the paths inside it start from.
///
/// # Errors
/// [`SceneReadError`] with the line of the first problem.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene, SceneReadError> {
    parse_scene_with(text, path, &SceneReadOptions::default())
}

/// The integrator of the `[integrator]` table.
fn integrator(r: &RawIntegrator) -> Result<Integrator, String> {
    let kind = r.kind.as_deref().unwrap_or("path");
    let refuse = |field: &str, v: Option<u32>| match v {
        Some(_) => Err(format!(
            "integrator: {field} does not apply to type \"{kind}\""
        )),
        None => Ok(()),
    };
    match kind {
        "path" => {
            refuse("emitter_samples", r.emitter_samples)?;
            refuse("bsdf_samples", r.bsdf_samples)?;
            let d = PathSettings::default();
            Ok(Integrator::Path(PathSettings {
                max_depth: r.max_depth.unwrap_or(d.max_depth),
                rr_depth: r.rr_depth.unwrap_or(d.rr_depth),
            }))
        }
        "direct" => {
            refuse("max_depth", r.max_depth)?;
            refuse("rr_depth", r.rr_depth)?;
            let d = DirectSettings::default();
            Ok(Integrator::Direct(DirectSettings {
                emitter_samples: r.emitter_samples.unwrap_or(d.emitter_samples),
                bsdf_samples: r.bsdf_samples.unwrap_or(d.bsdf_samples),
            }))
        }
        "whitted" => {
            refuse("rr_depth", r.rr_depth)?;
            refuse("emitter_samples", r.emitter_samples)?;
            refuse("bsdf_samples", r.bsdf_samples)?;
            Ok(Integrator::Whitted(WhittedSettings {
                max_depth: r.max_depth.unwrap_or(WhittedSettings::default().max_depth),
            }))
        }
        other => Err(format!(
            "integrator: unknown type \"{other}\" (path, direct or whitted)"
        )),
    }
}

/// A radiance times its scale, refusing a negative or non-finite scale.
fn scaled(c: [f32; 3], scale: f32, what: &str) -> Result<Rgb, String> {
    if !(scale.is_finite() && scale >= 0.0) {
        return Err(format!("{what}: scale {scale} must be finite and >= 0"));
    }
    Ok(rgb(c) * scale)
}

/// The geometry and local transform of a shape table (the sphere's centre and radius, the
/// disk's radius, the mesh's file), checking that no field is given to a type it does not
/// apply to.
fn geometry(
    r: &RawShape,
    path: &Path,
    options: &SceneReadOptions,
) -> Result<(Geometry, Transform), String> {
    let kind = r.kind;
    let name = match kind {
        RawGeometry::Rectangle => "rectangle",
        RawGeometry::Cube => "cube",
        RawGeometry::Sphere => "sphere",
        RawGeometry::Disk => "disk",
        RawGeometry::Mesh => "mesh",
    };
    let refuse = |field: &str, given: bool| {
        if given {
            Err(format!("shape: {field} does not apply to type \"{name}\""))
        } else {
            Ok(())
        }
    };
    refuse("center", r.center.is_some() && kind != RawGeometry::Sphere)?;
    refuse(
        "radius",
        r.radius.is_some() && !matches!(kind, RawGeometry::Sphere | RawGeometry::Disk),
    )?;
    refuse("file", r.file.is_some() && kind != RawGeometry::Mesh)?;
    refuse("face_normals", r.face_normals && kind != RawGeometry::Mesh)?;
    let mut local = Transform::IDENTITY;
    if let Some(radius) = r.radius {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(format!("shape: radius {radius} must be finite and > 0"));
        }
        local = Transform::scale_uniform(radius);
    }
    if let Some(c) = r.center {
        let c = Vector3::new(c[0], c[1], c[2]);
        if !c.is_finite() {
            return Err("shape: center must be finite".into());
        }
        local = Transform::translate(c) * local;
    }
    let g = match kind {
        RawGeometry::Rectangle => Geometry::Rectangle,
        RawGeometry::Cube => Geometry::Cube,
        RawGeometry::Sphere => Geometry::Sphere,
        RawGeometry::Disk => Geometry::Disk,
        RawGeometry::Mesh => {
            let file = r
                .file
                .as_deref()
                .ok_or("shape: a mesh needs file = \"name.obj\" or \"name.ply\"")?;
            Geometry::Mesh(load_scene_mesh(path, file, r.face_normals, options)?)
        }
    };
    Ok((g, local))
}

/// Parses a scene file's text; `path` names it in errors and is where the paths inside it
/// (meshes) start from, under `options`.
///
/// # Errors
/// [`SceneReadError`] with the line of the first problem.
pub fn parse_scene_with(
    text: &str,
    path: &Path,
    options: &SceneReadOptions,
) -> Result<Scene, SceneReadError> {
    let err = |line: Option<usize>, message: String| SceneReadError {
        path: path.to_path_buf(),
        line,
        message,
    };
    let lines = Lines::new(text);
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| lines.of(s.start));
        err(line, e.message().to_string())
    })?;
    let camera_line = Some(lines.of(raw.camera.span().start));
    let c = raw.camera.get_ref();
    let to_world = match (&c.look_at, c.transform.is_empty()) {
        (Some(_), false) => {
            return Err(err(
                camera_line,
                "camera: give look_at or transform, not both".into(),
            ))
        }
        (Some(l), true) => look_at(l).map_err(|m| err(camera_line, format!("camera: {m}")))?,
        (None, _) => compose(&c.transform).map_err(|m| err(camera_line, format!("camera: {m}")))?,
    };
    let fov_axis = match c.fov_axis {
        RawFovAxis::X => FovAxis::X,
        RawFovAxis::Y => FovAxis::Y,
        RawFovAxis::Smaller => FovAxis::Smaller,
        RawFovAxis::Larger => FovAxis::Larger,
        RawFovAxis::Diagonal => FovAxis::Diagonal,
    };
    let camera = match c.kind.as_str() {
        "perspective" => {
            if c.aperture_radius.is_some() || c.focus_distance.is_some() {
                return Err(err(
                    camera_line,
                    "camera: aperture_radius and focus_distance need type = \"thinlens\"".into(),
                ));
            }
            Camera::Perspective {
                to_world,
                fov_degrees: c.fov,
                fov_axis,
            }
        }
        "thinlens" => Camera::ThinLens {
            to_world,
            fov_degrees: c.fov,
            fov_axis,
            aperture_radius: c.aperture_radius.unwrap_or(0.0),
            focus_distance: c.focus_distance.ok_or_else(|| {
                err(
                    camera_line,
                    "camera: a thinlens camera needs focus_distance".into(),
                )
            })?,
        },
        other => {
            return Err(err(
                camera_line,
                format!("camera: unknown type \"{other}\" (perspective or thinlens)"),
            ))
        }
    };
    let integrator = integrator(&raw.integrator).map_err(|m| err(None, m))?;
    let mut names = BTreeMap::new();
    let mut materials = Vec::new();
    for (name, m) in &raw.materials {
        names.insert(name.as_str(), materials.len());
        let line = Some(lines.of(m.span().start));
        materials.push(
            material(m.get_ref()).map_err(|e| err(line, format!("material \"{name}\": {e}")))?,
        );
    }
    let material_lines: Vec<usize> = raw
        .materials
        .values()
        .map(|m| lines.of(m.span().start))
        .collect();
    let shape_lines: Vec<usize> = raw
        .shapes
        .iter()
        .map(|s| lines.of(s.span().start))
        .collect();
    let mut shapes = Vec::new();
    for (s, &line) in raw.shapes.iter().zip(&shape_lines) {
        let line = Some(line);
        let r = s.get_ref();
        let material = *names.get(r.material.as_str()).ok_or_else(|| {
            err(
                line,
                format!("shape: material \"{}\" is not defined", r.material),
            )
        })?;
        let placed = compose(&r.transform).map_err(|m| err(line, format!("shape: {m}")))?;
        let (geometry, local) = geometry(r, path, options).map_err(|m| err(line, m))?;
        let emission = r
            .emission
            .map(|c| scaled(c, r.emission_scale, "shape: emission"))
            .transpose()
            .map_err(|m| err(line, m))?;
        if r.emission.is_none() && r.emission_scale != 1.0 {
            return Err(err(line, "shape: emission_scale needs emission".into()));
        }
        shapes.push(Shape {
            geometry,
            to_world: placed * local,
            material,
            emission,
            flip_normals: r.flip_normals,
            two_sided: r.two_sided,
        });
    }
    let light_lines: Vec<usize> = raw
        .lights
        .iter()
        .map(|l| lines.of(l.span().start))
        .collect();
    let mut lights = Vec::new();
    for (l, &line) in raw.lights.iter().zip(&light_lines) {
        let v = |a: [f32; 3]| Vector3::new(a[0], a[1], a[2]);
        lights.push(match *l.get_ref() {
            RawLight::Point {
                position,
                intensity,
                scale,
            } => Light::Point {
                position: Point3::new(position[0], position[1], position[2]),
                intensity: scaled(intensity, scale, "light").map_err(|m| err(Some(line), m))?,
            },
            RawLight::Directional {
                direction,
                irradiance,
                scale,
            } => Light::Directional {
                direction: v(direction),
                irradiance: scaled(irradiance, scale, "light").map_err(|m| err(Some(line), m))?,
            },
        });
    }
    let environment = raw
        .environment
        .as_ref()
        .map(|e| scaled(e.radiance, e.scale, "environment"))
        .transpose()
        .map_err(|m| err(None, m))?;
    let filter = match raw.film.filter {
        RawFilter::Box => Filter::Box,
        RawFilter::Tent { radius } => Filter::Tent { radius },
        RawFilter::Gaussian { stddev } => Filter::Gaussian { stddev },
    };
    let parts = SceneParts {
        camera,
        film: Film {
            width: raw.film.width,
            height: raw.film.height,
            filter,
        },
        integrator,
        spp: raw.sampler.spp,
        materials,
        shapes,
        lights,
        environment,
    };
    Scene::new(parts).map_err(|e| {
        let line = match &e {
            luxel_scene::SceneError::Camera(_) => camera_line,
            luxel_scene::SceneError::Material { index, .. } => material_lines.get(*index).copied(),
            luxel_scene::SceneError::Radiance { shape }
            | luxel_scene::SceneError::Shape { shape, .. }
            | luxel_scene::SceneError::MissingMaterial { shape, .. } => {
                shape_lines.get(*shape).copied()
            }
            luxel_scene::SceneError::Light { index } => light_lines.get(*index).copied(),
            _ => None,
        };
        err(line, e.to_string())
    })
}

/// Reads the scene file at `path`.
///
/// # Errors
/// [`SceneReadError`]: the file cannot be read, is larger than [`MAX_SCENE_BYTES`], is not
/// UTF-8, or does not describe a valid scene.
pub fn read_scene(path: &Path) -> Result<Scene, SceneReadError> {
    read_scene_with(path, &SceneReadOptions::default())
}

/// Reads the scene file at `path` under `options`.
///
/// # Errors
/// As [`read_scene`].
pub fn read_scene_with(path: &Path, options: &SceneReadOptions) -> Result<Scene, SceneReadError> {
    let text = read_scene_text(path)?;
    parse_scene_with(&text, path, options)
}

/// The text of the scene file at `path`: a regular file or a FIFO, at most
/// [`MAX_SCENE_BYTES`], UTF-8.
pub(crate) fn read_scene_text(path: &Path) -> Result<String, SceneReadError> {
    let err = |message: String| SceneReadError {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let bytes = read_input(path).map_err(|e| match e {
        InputError::Io(e) => err(crate::describe_io_error(&e)),
        InputError::IsDirectory => err("is a folder, not a scene file".into()),
        InputError::NotAFile(what) => err(format!("is {what}, not a scene file")),
    })?;
    if bytes.len() as u64 > MAX_SCENE_BYTES {
        return Err(err(format!(
            "{} bytes: a scene file is at most {MAX_SCENE_BYTES} bytes",
            bytes.len()
        )));
    }
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| err(format!("not UTF-8 text (at byte {})", e.valid_up_to())))?;
    Ok(text.to_owned())
}
