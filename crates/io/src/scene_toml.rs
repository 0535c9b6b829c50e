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
use luxel_math::{Point3, Rgb, Transform, Vector3};
use luxel_scene::{
    Camera, Dielectric, Diffuse, Film, FovAxis, Geometry, Material, Mirror, PathSettings, Scene,
    SceneParts, Shape,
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
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFilm {
    #[serde(default = "default_side")]
    width: u32,
    #[serde(default = "default_side")]
    height: u32,
}

impl Default for RawFilm {
    fn default() -> Self {
        Self {
            width: default_side(),
            height: default_side(),
        }
    }
}

fn default_side() -> u32 {
    256
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIntegrator {
    #[serde(default = "default_integrator", rename = "type")]
    kind: String,
    #[serde(default = "default_max_depth")]
    max_depth: u32,
    #[serde(default = "default_rr_depth")]
    rr_depth: u32,
}

impl Default for RawIntegrator {
    fn default() -> Self {
        Self {
            kind: default_integrator(),
            max_depth: default_max_depth(),
            rr_depth: default_rr_depth(),
        }
    }
}

fn default_integrator() -> String {
    "path".into()
}

fn default_max_depth() -> u32 {
    PathSettings::default().max_depth
}

fn default_rr_depth() -> u32 {
    PathSettings::default().rr_depth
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
    },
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
    #[serde(default)]
    flip_normals: bool,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum RawGeometry {
    Rectangle,
    Cube,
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
            + usize::from(s.matrix.is_some());
        if given != 1 {
            return Err(format!(
                "transform step {}: give exactly one of translate, rotate, scale, matrix",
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
        } else {
            unreachable!("exactly one step kind is given")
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

/// Parses a scene file's text; `path` names it in errors.
///
/// # Errors
/// [`SceneReadError`] with the line of the first problem.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene, SceneReadError> {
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
    if raw.integrator.kind != "path" {
        return Err(err(
            None,
            format!(
                "integrator: unknown type \"{}\" (path is the one so far)",
                raw.integrator.kind
            ),
        ));
    }
    let mut names = BTreeMap::new();
    let mut materials = Vec::new();
    for (name, m) in &raw.materials {
        names.insert(name.as_str(), materials.len());
        materials.push(match m.get_ref() {
            RawMaterial::Diffuse { reflectance } => Material::Diffuse(Diffuse {
                reflectance: rgb(*reflectance),
            }),
            RawMaterial::Mirror { reflectance } => Material::Mirror(Mirror {
                reflectance: rgb(*reflectance),
            }),
            RawMaterial::Dielectric { int_ior, ext_ior } => Material::Dielectric(Dielectric {
                int_ior: *int_ior,
                ext_ior: *ext_ior,
            }),
        });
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
        let to_world = compose(&r.transform).map_err(|m| err(line, format!("shape: {m}")))?;
        shapes.push(Shape {
            geometry: match r.kind {
                RawGeometry::Rectangle => Geometry::Rectangle,
                RawGeometry::Cube => Geometry::Cube,
            },
            to_world,
            material,
            emission: r.emission.map(rgb),
            flip_normals: r.flip_normals,
        });
    }
    let parts = SceneParts {
        camera,
        film: Film {
            width: raw.film.width,
            height: raw.film.height,
        },
        integrator: PathSettings {
            max_depth: raw.integrator.max_depth,
            rr_depth: raw.integrator.rr_depth,
        },
        spp: raw.sampler.spp,
        materials,
        shapes,
        environment: raw.environment.map(|e| rgb(e.radiance)),
    };
    Scene::new(parts).map_err(|e| {
        let line = match &e {
            luxel_scene::SceneError::Camera(_) => camera_line,
            luxel_scene::SceneError::Material { index, .. } => material_lines.get(*index).copied(),
            luxel_scene::SceneError::Radiance { shape }
            | luxel_scene::SceneError::MissingMaterial { shape, .. } => {
                shape_lines.get(*shape).copied()
            }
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
    parse_scene(text, path)
}
