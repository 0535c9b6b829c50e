//! Mitsuba 3 XML scenes: a subset of Mitsuba's scene format, read into a checked
//! [`luxel_scene::Scene`] ([`read_xml_scene`], [`parse_xml_scene`]).
//!
//! Mitsuba's own documentation ("Scene file format" and the plugin reference) is the
//! reference for what each element means; luxel reads the part of it listed here, with
//! Mitsuba's defaults, and refuses everything else with the file, the line and the reason
//! (`scene.xml:12: <bsdf type="roughplastic">: not supported (supported: diffuse, ...)`).
//! As in Mitsuba, a parameter that the plugin does not use is an error, not silently
//! ignored. A scene that this module accepts renders in Mitsuba 3 to the same picture, up
//! to the differences listed below.
//!
//! ```xml
//! <scene version="3.0.0">
//!   <default name="spp" value="64"/>
//!   <sensor type="perspective">
//!     <float name="fov" value="39.3"/>
//!     <transform name="to_world">
//!       <lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/>
//!     </transform>
//!     <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
//!     <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/></film>
//!   </sensor>
//!   <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
//!   <shape type="rectangle"><ref id="white"/>
//!     <emitter type="area"><rgb name="radiance" value="10"/></emitter>
//!   </shape>
//! </scene>
//! ```
//!
//! # The document
//!
//! - The root is `<scene version="M.m.p">` with major version 3 (or 2, whose format for
//!   this subset is the same); other versions, and a version not of three numbers, are
//!   errors.
//! - `<default name="n" value="v"/>` (anywhere) defines the parameter `n` for the
//!   attributes of the elements after it; `$n` in any attribute value is replaced by its
//!   value. As in Mitsuba, the first definition of a name counts and later ones are
//!   ignored, and a `$n` with no definition before it is an error. Unlike Mitsuba, which
//!   replaces substrings, `$` takes the longest run of letters, digits and `_` after it as
//!   the name (so `$spp2` is the parameter `spp2`, never `$spp` followed by `2`); a `$`
//!   not followed by such a character stays as it is; a substituted value is not scanned
//!   again. All attribute values after substitution total at most [`MAX_EXPANDED_BYTES`].
//! - `<include>` is refused: a scene cannot make luxel read other files than its meshes.
//! - DTDs (`<!DOCTYPE ...>`) and entities other than XML's five predefined ones and
//!   character references are refused ("DTDs and entities are not supported"), so no
//!   document expands to more than its own size.
//! - Comments and whitespace are ignored; other text inside an element is an error.
//!   Elements and attributes with a namespace are errors.
//! - At most [`MAX_XML_DEPTH`] levels of nesting and [`MAX_XML_NODES`] XML nodes; reading
//!   takes time linear in the size of the document (meshes aside).
//!
//! # Properties
//!
//! Each property element has a `name`; a name given twice in one element is an error.
//!
//! | element | value |
//! |---|---|
//! | `<float name value>` | a finite number (`1`, `-2.5`, `1e-3`; not `nan`, `inf`, `0x10`) |
//! | `<integer name value>` | a whole number (`-1`, `64`; not `4.0`, `+4`); accepted where a float is expected |
//! | `<boolean name value>` | `true` or `false` (any case) |
//! | `<string name value>` | text |
//! | `<rgb name value>` | `"r, g, b"`, `"r g b"`, or one number for grey (linear RGB) |
//! | `<spectrum name value>` | one number only (a uniform spectrum); wavelength lists and files are refused |
//! | `<point name value>`, `<vector name value>` | `value="x, y, z"` (or one number for all three), or `x`, `y`, `z` attributes (missing ones 0) |
//! | `<transform name>` | the operations below, in order |
//!
//! Wherever a colour is expected, a `float` or `integer` (grey) or a `spectrum` is
//! accepted too; where a float is expected, an `integer`; `point` and `vector` are
//! interchangeable (Mitsuba stores both as three numbers).
//!
//! Transform operations compose in order, each applied after the ones before it
//! (`M = op_n ··· op_1`):
//!
//! | operation | attributes |
//! |---|---|
//! | `<translate>` | `x`, `y`, `z` (missing ones 0) or `value` (one or three numbers) |
//! | `<rotate>` | the axis as `x`, `y`, `z` or `value` (three numbers; not zero), and `angle` in degrees (right-hand rule). As in Mitsuba, the axis is not normalized: one longer than 1 also scales (give a unit axis) |
//! | `<scale>` | `x`, `y`, `z` (missing ones 1) or `value` (one or three numbers) |
//! | `<matrix>` | `value`: 16 numbers (4 x 4) or 9 (3 x 3, no translation), row by row |
//! | `<lookat>` | `origin`, `target`, optional `up`: local `+z` toward the target, `+y` up, `+x` to the left. Without `up`, Mitsuba's choice: the first vector of the orthonormal basis around the viewing direction (Duff et al. 2017) |
//!
//! A transform that ends up singular (a scale by 0) or not finite is an error (Mitsuba
//! accepts a scale by 0).
//!
//! # Objects
//!
//! Objects are elements with a `type`, an optional `id` and an optional `name` (the name of
//! a nested object is accepted and ignored). Every `id` in the document is unique.
//!
//! ## `<sensor>` (exactly one)
//!
//! `perspective` and `thinlens`:
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `fov` (float) | from `focal_length` | field of view in degrees, `(0, 180)` |
//! | `fov_axis` (string) | `x` | what `fov` spans: `x`, `y`, `diagonal`, `smaller`, `larger` (only with `fov`) |
//! | `focal_length` (string) | `50mm` | instead of `fov`: the focal length of a 35 mm camera, `"<f>mm"` or `"<f>"`, giving a diagonal field of view of `2 atan(√(36² + 24²) / 2f)` |
//! | `near_clip`, `far_clip` (float) | 0.01, 10000 | accepted and checked (`0 < near < far`), but luxel does not clip: rays start at the camera (Mitsuba starts them on the near plane) and have no end |
//! | `to_world` (transform) | identity | camera to world; rotation and translation only (Mitsuba's rule: rows orthonormal within 1e-3) |
//! | `aperture_radius` (float, `thinlens` only, required) | – | radius of the lens, `>= 0` |
//! | `focus_distance` (float, `thinlens` only) | `far_clip` | distance of the plane in focus, `> 0` |
//!
//! Nested, at most one each:
//!
//! - `<film type="hdrfilm">`: `width` and `height` (integers, default 768 x 576; each 1 to
//!   [`luxel_scene::MAX_FILM_SIDE`], at most [`luxel_scene::MAX_FILM_PIXELS`] in all),
//!   `pixel_format` (`rgb` or `rgba`, accepted; luxel's images are RGB), and at most one
//!   `<rfilter>`: `box`, `tent` (`radius`, default 1), `gaussian` (`stddev`, default 0.5).
//!   Without `<rfilter>`, Mitsuba's default: `gaussian` with σ = 0.5. Without `<film>`, all
//!   defaults.
//! - `<sampler type="independent">`: `sample_count` (integer, default 4, at most
//!   [`luxel_scene::MAX_SPP`]); `seed` (integer)
//!   is accepted and ignored (luxel's random numbers depend on the render's own seed).
//!
//! ## `<integrator>` (at most one; default `path`)
//!
//! | type | parameter | default | meaning |
//! |---|---|---|---|
//! | `path` | `max_depth` (integer) | -1 | longest path; -1 is unbounded, read as [`luxel_scene::MAX_PATH_DEPTH`]; 0 is refused (luxel's depth is at least 1) |
//! | | `rr_depth` (integer) | 5 | path length from which Russian roulette starts, `> 0` |
//! | | `hide_emitters` (boolean) | false | only `false` |
//! | `direct` | `emitter_samples`, `bsdf_samples` (integers) | 1 | light and BSDF samples per camera sample |
//! | | `shading_samples` (integer) | – | sets both (not together with them) |
//! | | `hide_emitters` (boolean) | false | only `false` |
//!
//! ## `<bsdf>` (top level, or nested in a shape or a `twosided`)
//!
//! A shape or a `twosided` may instead hold `<ref id="..."/>` (an optional `name` is
//! ignored): it names any BSDF with that `id`, wherever it is in the file, before or after.
//! A reference to something else than a BSDF is an error. Every top-level BSDF is read,
//! used or not.
//!
//! | type | parameters (defaults) |
//! |---|---|
//! | `diffuse` | `reflectance` (0.5) |
//! | `dielectric` | `int_ior` (`bk7`, 1.5046), `ext_ior` (`air`, 1.000277): a float or one of Mitsuba's names (below); `specular_reflectance`, `specular_transmittance` only 1 |
//! | `conductor` | `material` (`none`) or `eta` (0) and `k` (1); `specular_reflectance` (1). `none` without `eta` and `k` is Mitsuba's default, a perfect mirror, read as luxel's `mirror` |
//! | `roughconductor` | `distribution` (`beckmann`; or `ggx`), `alpha` (0.1) or both `alpha_u` and `alpha_v`, `material`/`eta`/`k` as `conductor` (`none`: η = 0, k = 1, a rough surface that reflects everything), `specular_reflectance` (1), `sample_visible` (only `true`) |
//! | `roughdielectric` | `distribution`, `alpha` or `alpha_u` and `alpha_v`, `int_ior`, `ext_ior` as above; `sample_visible` only `true`; `specular_reflectance`, `specular_transmittance` only 1 |
//! | `plastic` | `diffuse_reflectance` (0.5), `specular_reflectance` (1), `int_ior` (`polypropylene`, 1.49), `ext_ior` (`air`), `nonlinear` (false) |
//! | `twosided` | one nested `<bsdf>` or `<ref>` (or two that are the same): the shapes using it are two-sided ([`luxel_scene::Shape::two_sided`]), with the inner material; two different inner BSDFs are refused (luxel has one material per shape) |
//!
//! Named indices of refraction (any case), as in Mitsuba: vacuum 1, helium 1.000036,
//! hydrogen 1.000132, air 1.000277, carbon dioxide 1.00045, water 1.333, acetone 1.36,
//! ethanol 1.361, carbon tetrachloride 1.461, glycerol 1.4729, benzene 1.501, silicone oil
//! 1.52045, bromine 1.661, water ice 1.31, fused quartz 1.458, pyrex 1.47, acrylic glass
//! 1.49, polypropylene 1.49, bk7 1.5046, sodium chloride 1.544, amber 1.55, pet 1.575,
//! diamond 2.419. Conductor `material` names are those of luxel's metal table
//! (`luxel_scene::materials::metal`: Mitsuba's names such as `Au`, `Ag`, `Al`, `Cu`).
//!
//! ## `<shape>`
//!
//! | type | parameters |
//! |---|---|
//! | `rectangle`, `cube`, `disk` | `to_world`, `flip_normals` |
//! | `sphere` | `center` (point, 0), `radius` (float, 1, `> 0`), `to_world`, `flip_normals`; the sphere is `to_world · translate(center) · scale(radius)` of the unit sphere |
//! | `obj`, `ply` | `filename` (required), `face_normals` (false), `flip_normals`, `to_world` |
//!
//! A mesh file that several shapes name is read once and shared.
//!
//! Every shape may hold one `<bsdf>` or `<ref id>` (default: Mitsuba's `diffuse` with
//! reflectance 0.5, or 0 — black — for a shape that emits, as Mitsuba does) and one
//! `<emitter type="area">` with `radiance` (default 1), emitted from the front side.
//! Mesh files are read by [`crate::scene_mesh::load_scene_mesh`]: the path is relative to
//! the scene file's folder and may not leave it (unless
//! [`SceneReadOptions::allow_outside_paths`]), and only regular `.obj` and `.ply` files are
//! opened. A `to_world` of a sphere must be a similarity and one of a disk must keep it
//! round (luxel's analytic shapes).
//!
//! ## `<emitter>` (top level)
//!
//! | type | parameters (defaults) |
//! |---|---|
//! | `point` | `position` (point, 0) or `to_world` (its origin), `intensity` (1) |
//! | `directional` | `direction` (vector, `+z`) or `to_world` (its `+z`), `irradiance` (1) |
//! | `constant` | `radiance` (1): the environment (at most one) |
//!
//! `area` belongs inside a shape. Other emitters, sensors, films, filters, samplers,
//! integrators, BSDFs, shapes, textures, media and every other element are errors.
//!
//! # Differences from Mitsuba, in short
//!
//! Besides the subset: luxel refuses what Mitsuba accepts silently or differently — text
//! inside elements, a second sensor, an `area` emitter outside a shape or another emitter
//! inside one, a singular transform, `max_depth` 0, two different BSDFs in a `twosided`,
//! and versions other than 2 and 3 (Mitsuba upgrades older files). Parameters are
//! substituted by name, not by substring. Cameras do not clip at `near_clip` and
//! `far_clip`. The sampler's `seed` is ignored. Numbers are read as `f32` (Mitsuba reads
//! some as `f64`), so a field of view or an index may differ in its last bit.

use crate::scene_mesh::{load_scene_mesh, SceneReadOptions};
use crate::scene_toml::SceneReadError;
use luxel_math::{Frame, Point3, Rgb, Transform, Vector3};
use luxel_scene::{
    Camera, Conductor, Dielectric, Diffuse, DirectSettings, Distribution, Film, Filter, FovAxis,
    FresnelModel, Geometry, Integrator, Light, Material, Microfacet, Mirror, PathSettings, Plastic,
    RoughConductor, RoughDielectric, Scene, SceneError, SceneParts, Shape, TriangleMesh,
};
use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// The deepest nesting of elements read (the scene element is level 1).
pub const MAX_XML_DEPTH: usize = 64;

/// The most XML nodes (elements, text, comments) a document may have.
pub const MAX_XML_NODES: u32 = 1_000_000;

/// The most bytes all attribute values may total after `$name` substitution (16 MiB).
pub const MAX_EXPANDED_BYTES: usize = 1 << 24;

/// Where a problem is (a byte offset into the document) and what it is.
struct Fail {
    at: Option<usize>,
    msg: String,
}

type R<T> = Result<T, Fail>;

fn fail<T>(at: usize, msg: impl Into<String>) -> R<T> {
    Err(Fail {
        at: Some(at),
        msg: msg.into(),
    })
}

/// A property's value, parsed when the document is read.
#[derive(Clone, Debug)]
enum Value {
    Float(f32),
    Integer(i64),
    Boolean(bool),
    Str(String),
    Color(Rgb),
    Point(Vector3),
    Vector(Vector3),
    Transform(Transform),
}

/// A property element: `<float name="fov" value="40"/>`.
struct Prop {
    /// The element's tag (`float`, `rgb`, ...).
    tag: &'static str,
    name: String,
    value: Value,
    at: usize,
}

impl Prop {
    fn describe(&self) -> String {
        format!("<{} name=\"{}\">", self.tag, self.name)
    }
}

/// What an object element holds besides its properties.
enum Child {
    /// A nested object, by index into the arena.
    Object(usize),
    /// `<ref id="..."/>`.
    Ref { id: String, at: usize },
}

/// An object element: `<bsdf type="diffuse" id="white">`.
struct Node {
    tag: &'static str,
    kind: String,
    at: usize,
    props: Vec<Prop>,
    children: Vec<Child>,
}

impl Node {
    fn describe(&self) -> String {
        if self.tag == "scene" {
            "<scene>".into()
        } else {
            format!("<{} type=\"{}\">", self.tag, self.kind)
        }
    }
}

/// The object elements, with the tag each is read as.
const OBJECT_TAGS: [&str; 8] = [
    "sensor",
    "film",
    "rfilter",
    "sampler",
    "integrator",
    "bsdf",
    "shape",
    "emitter",
];

/// The property elements.
const PROPERTY_TAGS: [&str; 9] = [
    "float",
    "integer",
    "boolean",
    "string",
    "rgb",
    "spectrum",
    "point",
    "vector",
    "transform",
];

/// The attributes of one element after substitution; at most a handful, looked up by scan.
struct Attrs {
    values: Vec<(&'static str, String)>,
}

impl Attrs {
    fn get(&self, name: &str) -> Option<&str> {
        self.values
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.as_str())
    }

    fn has(&self, name: &str) -> bool {
        self.get(name).is_some()
    }
}

/// Reads the XML tree into the arena of [`Node`]s, substituting `$name` parameters in
/// document order, checking tags and attributes and parsing property values.
struct Builder {
    /// `<default>` parameters.
    params: HashMap<String, String>,
    /// Attribute bytes produced by substitution so far.
    expanded: usize,
    nodes: Vec<Node>,
    /// Every `id`: the node and the element's offset.
    ids: HashMap<String, (usize, usize)>,
    /// Text offsets of line starts, for messages that name another line.
    line_starts: Vec<usize>,
}

fn too_long() -> String {
    format!("parameter substitution makes the attribute values longer than {MAX_EXPANDED_BYTES} bytes in all")
}

fn is_param_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

impl Builder {
    fn line_of(&self, offset: usize) -> usize {
        self.line_starts.partition_point(|&s| s <= offset)
    }

    /// `value` with every `$name` replaced by its parameter.
    fn substitute<'v>(&mut self, value: &'v str, at: usize) -> R<Cow<'v, str>> {
        if !value.contains('$') {
            return Ok(Cow::Borrowed(value));
        }
        let bytes = value.as_bytes();
        let mut out = String::with_capacity(value.len());
        let mut i = 0;
        while i < bytes.len() {
            // Copy up to the next '$' (an ASCII byte, so the slices stay on char boundaries).
            let next = memchr::memchr(b'$', &bytes[i..]).map_or(bytes.len(), |p| i + p);
            out.push_str(&value[i..next]);
            if next == bytes.len() {
                break;
            }
            let start = next + 1;
            let end = start
                + bytes[start..]
                    .iter()
                    .take_while(|&&c| is_param_char(c))
                    .count();
            if end == start {
                out.push('$');
                i = start;
                continue;
            }
            let name = &value[start..end];
            let Some(v) = self.params.get(name) else {
                return fail(
                    at,
                    format!("undefined parameter ${name} (define it with <default name=\"{name}\" value=\"...\"/> before this element)"),
                );
            };
            if out.len() + v.len() > MAX_EXPANDED_BYTES {
                return fail(at, too_long());
            }
            out.push_str(v);
            i = end;
        }
        self.expanded = self.expanded.saturating_add(out.len());
        if self.expanded > MAX_EXPANDED_BYTES {
            return fail(at, too_long());
        }
        Ok(Cow::Owned(out))
    }

    /// The element's attributes, each in `allowed`, substituted.
    fn attrs(
        &mut self,
        el: roxmltree::Node<'_, '_>,
        what: &str,
        allowed: &[&'static str],
    ) -> R<Attrs> {
        let at = el.range().start;
        let mut values = Vec::new();
        for a in el.attributes() {
            if a.namespace().is_some() {
                return fail(
                    at,
                    format!(
                        "{what}: attribute \"{}\" has a namespace, which is not supported",
                        a.name()
                    ),
                );
            }
            let Some(&name) = allowed.iter().find(|&&n| n == a.name()) else {
                return fail(
                    at,
                    format!(
                        "{what}: unexpected attribute \"{}\" (allowed: {})",
                        a.name(),
                        allowed.join(", ")
                    ),
                );
            };
            let v = self.substitute(a.value(), at)?.into_owned();
            values.push((name, v));
        }
        Ok(Attrs { values })
    }

    fn check_tag(el: roxmltree::Node<'_, '_>) -> R<()> {
        if el.tag_name().namespace().is_some() {
            return fail(
                el.range().start,
                format!(
                    "<{}>: elements with a namespace are not supported",
                    el.tag_name().name()
                ),
            );
        }
        Ok(())
    }

    /// Reads the root element.
    fn scene(&mut self, root: roxmltree::Node<'_, '_>) -> R<usize> {
        Self::check_tag(root)?;
        let at = root.range().start;
        if root.tag_name().name() != "scene" {
            return fail(
                at,
                format!(
                    "<{}>: the root element must be <scene version=\"3.0.0\">",
                    root.tag_name().name()
                ),
            );
        }
        let a = self.attrs(root, "<scene>", &["version"])?;
        let Some(version) = a.get("version") else {
            return fail(
                at,
                "<scene>: the version attribute is missing (version=\"3.0.0\")",
            );
        };
        check_version(version).map_err(|m| Fail {
            at: Some(at),
            msg: format!("<scene version=\"{version}\">: {m}"),
        })?;
        self.object_body(root, "scene", String::new(), 1)
    }

    /// Reads an object element (its attributes are read by the caller).
    fn object(&mut self, el: roxmltree::Node<'_, '_>, tag: &'static str, depth: usize) -> R<usize> {
        let at = el.range().start;
        let what = format!("<{tag}>");
        let a = self.attrs(el, &what, &["type", "id", "name"])?;
        let Some(kind) = a.get("type") else {
            return fail(at, format!("<{tag}>: the type attribute is missing"));
        };
        let kind = kind.to_string();
        let idx = self.object_body(el, tag, kind, depth)?;
        if let Some(id) = a.get("id") {
            if id.is_empty() {
                return fail(
                    at,
                    format!("{}: the id is empty", self.nodes[idx].describe()),
                );
            }
            if let Some(&(_, first)) = self.ids.get(id) {
                return fail(
                    at,
                    format!(
                        "duplicate id \"{id}\" (first on line {})",
                        self.line_of(first)
                    ),
                );
            }
            self.ids.insert(id.to_string(), (idx, at));
        }
        Ok(idx)
    }

    fn object_body(
        &mut self,
        el: roxmltree::Node<'_, '_>,
        tag: &'static str,
        kind: String,
        depth: usize,
    ) -> R<usize> {
        let at = el.range().start;
        let idx = self.nodes.len();
        self.nodes.push(Node {
            tag,
            kind,
            at,
            props: Vec::new(),
            children: Vec::new(),
        });
        let mut props: Vec<Prop> = Vec::new();
        let mut names: HashMap<String, usize> = HashMap::new();
        let mut children = Vec::new();
        for c in el.children() {
            if !c.is_element() {
                check_text(c, || self.nodes[idx].describe())?;
                continue;
            }
            Self::check_tag(c)?;
            let c_at = c.range().start;
            if depth + 1 > MAX_XML_DEPTH {
                return fail(
                    c_at,
                    format!("elements are nested more than {MAX_XML_DEPTH} levels deep"),
                );
            }
            let name = c.tag_name().name();
            if let Some(&t) = OBJECT_TAGS.iter().find(|&&t| t == name) {
                let child = self.object(c, t, depth + 1)?;
                children.push(Child::Object(child));
            } else if let Some(&t) = PROPERTY_TAGS.iter().find(|&&t| t == name) {
                let p = self.property(c, t, depth + 1)?;
                if let Some(&first) = names.get(&p.name) {
                    return fail(
                        c_at,
                        format!(
                            "{}: parameter \"{}\" is given twice (first on line {})",
                            p.describe(),
                            p.name,
                            self.line_of(first)
                        ),
                    );
                }
                names.insert(p.name.clone(), c_at);
                props.push(p);
            } else {
                match name {
                    "ref" => {
                        let a = self.attrs(c, "<ref>", &["id", "name"])?;
                        let Some(id) = a.get("id") else {
                            return fail(c_at, "<ref>: the id attribute is missing");
                        };
                        no_children(c, "<ref>")?;
                        children.push(Child::Ref {
                            id: id.to_string(),
                            at: c_at,
                        });
                    }
                    "default" => self.default(c)?,
                    "include" => {
                        return fail(
                            c_at,
                            "<include>: not supported (a scene cannot make luxel read other \
                             files than its meshes)",
                        )
                    }
                    "scene" => return fail(c_at, "<scene>: only the root element may be a scene"),
                    other => {
                        return fail(
                            c_at,
                            format!(
                                "<{other}>: not supported (supported: {}, {}, ref, default)",
                                OBJECT_TAGS.join(", "),
                                PROPERTY_TAGS.join(", ")
                            ),
                        )
                    }
                }
            }
        }
        let node = &mut self.nodes[idx];
        node.props = props;
        node.children = children;
        Ok(idx)
    }

    /// `<default name value/>`: the first definition of a name counts (as in Mitsuba).
    fn default(&mut self, el: roxmltree::Node<'_, '_>) -> R<()> {
        let at = el.range().start;
        let a = self.attrs(el, "<default>", &["name", "value"])?;
        no_children(el, "<default>")?;
        let (Some(name), Some(value)) = (a.get("name"), a.get("value")) else {
            return fail(at, "<default>: needs a name and a value");
        };
        if name.is_empty() || !name.bytes().all(is_param_char) {
            return fail(
                at,
                format!("<default name=\"{name}\">: a parameter name is letters, digits and _"),
            );
        }
        if !self.params.contains_key(name) {
            self.params.insert(name.to_string(), value.to_string());
        }
        Ok(())
    }

    fn property(
        &mut self,
        el: roxmltree::Node<'_, '_>,
        tag: &'static str,
        depth: usize,
    ) -> R<Prop> {
        let at = el.range().start;
        let allowed: &[&str] = match tag {
            "point" | "vector" => &["name", "value", "x", "y", "z"],
            "transform" => &["name"],
            _ => &["name", "value"],
        };
        let a = self.attrs(el, &format!("<{tag}>"), allowed)?;
        let Some(name) = a.get("name") else {
            return fail(at, format!("<{tag}>: the name attribute is missing"));
        };
        let name = name.to_string();
        let what = format!("<{tag} name=\"{name}\">");
        if tag != "transform" {
            no_children(el, &what)?;
        }
        let need_value = |a: &Attrs| -> R<String> {
            a.get("value").map(str::to_string).ok_or_else(|| Fail {
                at: Some(at),
                msg: format!("{what}: the value attribute is missing"),
            })
        };
        let bad = |m: String| Fail {
            at: Some(at),
            msg: format!("{what}: {m}"),
        };
        let value = match tag {
            "float" => Value::Float(parse_float(&need_value(&a)?).map_err(bad)?),
            "integer" => Value::Integer(parse_int(&need_value(&a)?).map_err(bad)?),
            "boolean" => Value::Boolean(parse_bool(&need_value(&a)?).map_err(bad)?),
            "string" => Value::Str(need_value(&a)?),
            "rgb" => {
                let v = parse_floats(&need_value(&a)?).map_err(bad)?;
                match v[..] {
                    [g] => Value::Color(Rgb::splat(g)),
                    [r, g, b] => Value::Color(Rgb::new(r, g, b)),
                    _ => {
                        return Err(bad(format!(
                            "an RGB value is one number or three, not {}",
                            v.len()
                        )))
                    }
                }
            }
            "spectrum" => {
                let s = need_value(&a)?;
                if s.contains(':') || parse_floats(&s).is_ok_and(|v| v.len() != 1) {
                    return Err(bad(
                        "only a single uniform value is supported (not wavelength:value pairs)"
                            .into(),
                    ));
                }
                Value::Color(Rgb::splat(parse_float(&s).map_err(bad)?))
            }
            "point" | "vector" => {
                let v = xyz_or_value(&a, 0.0).map_err(bad)?;
                if tag == "point" {
                    Value::Point(v)
                } else {
                    Value::Vector(v)
                }
            }
            _ => Value::Transform(self.transform(el, &what, depth)?),
        };
        Ok(Prop {
            tag,
            name,
            value,
            at,
        })
    }

    /// The operations of a `<transform>`, composed in order.
    fn transform(&mut self, el: roxmltree::Node<'_, '_>, what: &str, depth: usize) -> R<Transform> {
        let mut t: Option<Transform> = None;
        for c in el.children() {
            if !c.is_element() {
                check_text(c, || what.to_string())?;
                continue;
            }
            Self::check_tag(c)?;
            let at = c.range().start;
            if depth + 1 > MAX_XML_DEPTH {
                return fail(
                    at,
                    format!("elements are nested more than {MAX_XML_DEPTH} levels deep"),
                );
            }
            let op = c.tag_name().name();
            let op_what = format!("<{op}>");
            let bad = |m: String| Fail {
                at: Some(at),
                msg: format!("{what}: <{op}>: {m}"),
            };
            let step = match op {
                "translate" => {
                    let a = self.attrs(c, &op_what, &["x", "y", "z", "value"])?;
                    Transform::translate(xyz_or_value(&a, 0.0).map_err(bad)?)
                }
                "scale" => {
                    let a = self.attrs(c, &op_what, &["x", "y", "z", "value"])?;
                    let s = xyz_or_value(&a, 1.0).map_err(bad)?;
                    Transform::scale(s.x, s.y, s.z)
                }
                "rotate" => {
                    let a = self.attrs(c, &op_what, &["x", "y", "z", "value", "angle"])?;
                    let axis = if a.has("value") {
                        let v = parse_floats(a.get("value").unwrap_or_default()).map_err(bad)?;
                        match v[..] {
                            [x, y, z] => Vector3::new(x, y, z),
                            _ => {
                                return Err(bad(format!(
                                    "the axis (value) is three numbers, not {}",
                                    v.len()
                                )))
                            }
                        }
                    } else {
                        xyz_or_value(&a, 0.0).map_err(bad)?
                    };
                    let Some(angle) = a.get("angle") else {
                        return Err(bad("the angle attribute (degrees) is missing".into()));
                    };
                    let angle = parse_float(angle).map_err(bad)?;
                    if axis == Vector3::ZERO || !axis.is_finite() {
                        return Err(bad("the rotation axis cannot be zero".into()));
                    }
                    rotation(axis, angle)
                        .ok_or_else(|| bad("the rotation is singular or not finite".into()))?
                }
                "matrix" => {
                    let a = self.attrs(c, &op_what, &["value"])?;
                    let Some(v) = a.get("value") else {
                        return Err(bad("the value attribute is missing".into()));
                    };
                    let v = parse_floats(v).map_err(bad)?;
                    let rows: [f32; 16] = match v[..] {
                        [a, b, c, d, e, f, g, h, i] => {
                            [a, b, c, 0.0, d, e, f, 0.0, g, h, i, 0.0, 0.0, 0.0, 0.0, 1.0]
                        }
                        _ => v.as_slice().try_into().map_err(|_| {
                            bad(format!(
                                "a matrix has 16 or 9 numbers (row by row), not {}",
                                v.len()
                            ))
                        })?,
                    };
                    luxel_scene::builtin::transform_from_rows(rows)
                        .ok_or_else(|| bad("the matrix is singular".into()))?
                }
                "lookat" => {
                    let a = self.attrs(c, &op_what, &["origin", "target", "up"])?;
                    look_at(&a).map_err(bad)?
                }
                other => {
                    return fail(
                        at,
                        format!(
                            "{what}: <{other}>: not a transform operation (translate, rotate, \
                             scale, matrix, lookat)"
                        ),
                    )
                }
            };
            no_children(c, &op_what)?;
            t = Some(match t {
                None => step,
                Some(t) => step * t,
            });
        }
        let t = t.unwrap_or(Transform::IDENTITY);
        let m = t.matrix();
        if !m.is_finite() || !t.inverse_matrix().is_finite() || m.determinant() == 0.0 {
            return fail(
                el.range().start,
                format!("{what}: the transform is singular (a scale by 0?) or not finite"),
            );
        }
        Ok(t)
    }
}

/// Mitsuba's `<rotate>`: Rodrigues' formula `R = cos θ I + sin θ [a]× + (1 − cos θ) a aᵀ`
/// with the axis `a` as given. Mitsuba does not normalize it, so an axis longer than 1
/// scales as well as rotates; luxel does the same, so that a file means the same in both.
fn rotation(a: Vector3, degrees: f32) -> Option<Transform> {
    let (s, c) = degrees.to_radians().sin_cos();
    let k = 1.0 - c;
    let rows = [
        c + k * a.x * a.x,
        k * a.x * a.y - s * a.z,
        k * a.x * a.z + s * a.y,
        0.0,
        k * a.x * a.y + s * a.z,
        c + k * a.y * a.y,
        k * a.y * a.z - s * a.x,
        0.0,
        k * a.x * a.z - s * a.y,
        k * a.y * a.z + s * a.x,
        c + k * a.z * a.z,
        0.0,
        0.0,
        0.0,
        0.0,
        1.0,
    ];
    luxel_scene::builtin::transform_from_rows(rows)
}

/// Whitespace and comments are fine between elements; other text is not.
fn check_text(c: roxmltree::Node<'_, '_>, what: impl FnOnce() -> String) -> R<()> {
    if c.is_text() && !c.text().unwrap_or_default().trim().is_empty() {
        return fail(
            c.range().start,
            format!(
                "{}: unexpected text (values go in value attributes)",
                what()
            ),
        );
    }
    Ok(())
}

fn no_children(el: roxmltree::Node<'_, '_>, what: &str) -> R<()> {
    for c in el.children() {
        if c.is_element() {
            return fail(
                c.range().start,
                format!("{what} cannot hold <{}>", c.tag_name().name()),
            );
        }
        check_text(c, || what.to_string())?;
    }
    Ok(())
}

/// Accepts `M.m.p` with major version 2 or 3.
fn check_version(v: &str) -> Result<(), String> {
    let parts: Vec<&str> = v.split('.').collect();
    let numeric = parts.len() == 3
        && parts
            .iter()
            .all(|p| !p.is_empty() && p.len() <= 9 && p.bytes().all(|b| b.is_ascii_digit()));
    if !numeric {
        return Err("a version is three numbers, such as 3.0.0".into());
    }
    match parts[0].parse::<u32>() {
        Ok(2 | 3) => Ok(()),
        _ => Err(format!(
            "version {v} is not supported (luxel reads Mitsuba 3 scenes, and Mitsuba 2's: 3.x.y or 2.x.y)"
        )),
    }
}

/// A finite number. Rust's grammar (as strtod's, less hexadecimal): `1`, `-2.5`, `.5`,
/// `1e-3`; surrounding whitespace is ignored.
fn parse_float(s: &str) -> Result<f32, String> {
    let t = s.trim();
    match t.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("\"{t}\" is not a finite number")),
        Err(_) => Err(format!("\"{t}\" is not a number")),
    }
}

/// Numbers separated by commas and/or whitespace.
fn parse_floats(s: &str) -> Result<Vec<f32>, String> {
    let v: Vec<f32> = s
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(parse_float)
        .collect::<Result<_, _>>()?;
    if v.is_empty() {
        return Err("no numbers".into());
    }
    Ok(v)
}

/// A whole number: an optional `-` and decimal digits.
fn parse_int(s: &str) -> Result<i64, String> {
    let t = s.trim();
    let digits = t.strip_prefix('-').unwrap_or(t);
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return Err(format!("\"{t}\" is not a whole number"));
    }
    t.parse::<i64>().map_err(|_| format!("{t} is out of range"))
}

fn parse_bool(s: &str) -> Result<bool, String> {
    let t = s.trim();
    if t.eq_ignore_ascii_case("true") {
        Ok(true)
    } else if t.eq_ignore_ascii_case("false") {
        Ok(false)
    } else {
        Err(format!("\"{t}\" is not true or false"))
    }
}

/// `x`, `y`, `z` attributes (missing ones `missing`) or `value` (one or three numbers).
fn xyz_or_value(a: &Attrs, missing: f32) -> Result<Vector3, String> {
    let any_xyz = a.has("x") || a.has("y") || a.has("z");
    if let Some(v) = a.get("value") {
        if any_xyz {
            return Err("give value or x, y, z, not both".into());
        }
        let v = parse_floats(v)?;
        return match v[..] {
            [s] => Ok(Vector3::new(s, s, s)),
            [x, y, z] => Ok(Vector3::new(x, y, z)),
            _ => Err(format!("value is one number or three, not {}", v.len())),
        };
    }
    let c = |n: &str| a.get(n).map_or(Ok(missing), parse_float);
    Ok(Vector3::new(c("x")?, c("y")?, c("z")?))
}

fn vector3(s: &str) -> Result<Vector3, String> {
    let v = parse_floats(s)?;
    match v[..] {
        [x, y, z] => Ok(Vector3::new(x, y, z)),
        _ => Err(format!("\"{s}\" is not three numbers")),
    }
}

/// Mitsuba's look-at: `+z` toward the target, `+y` up, `+x` to the image's left.
fn look_at(a: &Attrs) -> Result<Transform, String> {
    let (Some(o), Some(t)) = (a.get("origin"), a.get("target")) else {
        return Err("needs origin and target".into());
    };
    let origin = vector3(o).map_err(|m| format!("origin: {m}"))?;
    let target = vector3(t).map_err(|m| format!("target: {m}"))?;
    let dir = (target - origin)
        .try_normalize()
        .ok_or("origin and target are the same point")?;
    let up = match a.get("up") {
        Some(u) => vector3(u).map_err(|m| format!("up: {m}"))?,
        // Mitsuba's choice without an up vector: the first tangent of the frame around the
        // viewing direction.
        None => Frame::from_z(dir).x,
    };
    let left = up
        .cross(dir)
        .try_normalize()
        .ok_or("up is zero or parallel to the viewing direction")?;
    let new_up = dir.cross(left);
    let m = glam::Mat4::from_cols(
        [left.x, left.y, left.z, 0.0].into(),
        [new_up.x, new_up.y, new_up.z, 0.0].into(),
        [dir.x, dir.y, dir.z, 0.0].into(),
        [origin.x, origin.y, origin.z, 1.0].into(),
    );
    Transform::from_matrix(m).ok_or_else(|| "not finite".to_string())
}

/// Mitsuba's named indices of refraction (`ior.h`: Hecht, *Optics*, at about 589 nm).
const IOR_TABLE: [(&str, f32); 23] = [
    ("vacuum", 1.0),
    ("helium", 1.000_036),
    ("hydrogen", 1.000_132),
    ("air", 1.000_277),
    ("carbon dioxide", 1.000_45),
    ("water", 1.333),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.520_45),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.47),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.575),
    ("diamond", 2.419),
];

/// The index of refraction Mitsuba names `name` (any case).
fn named_ior(name: &str) -> Option<f32> {
    IOR_TABLE
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name.trim()))
        .map(|&(_, v)| v)
}

/// One object's properties and children, each taken at most once by the code that reads
/// its plugin; whatever is left is an error, as Mitsuba's "unreferenced property".
struct Bag<'n> {
    node: &'n Node,
    used: Vec<bool>,
    used_children: Vec<bool>,
}

impl<'n> Bag<'n> {
    fn new(node: &'n Node) -> Self {
        Self {
            node,
            used: vec![false; node.props.len()],
            used_children: vec![false; node.children.len()],
        }
    }

    fn what(&self) -> String {
        self.node.describe()
    }

    fn err<T>(&self, m: impl std::fmt::Display) -> R<T> {
        fail(self.node.at, format!("{}: {m}", self.what()))
    }

    fn take(&mut self, name: &str) -> Option<&'n Prop> {
        let i = self.node.props.iter().position(|p| p.name == name)?;
        self.used[i] = true;
        Some(&self.node.props[i])
    }

    fn has(&self, name: &str) -> bool {
        self.node.props.iter().any(|p| p.name == name)
    }

    fn wrong_type<T>(&self, p: &Prop, expected: &str) -> R<T> {
        fail(
            p.at,
            format!(
                "{}: {} of {} is {expected}, not <{}>",
                p.describe(),
                p.name,
                self.what(),
                p.tag
            ),
        )
    }

    fn float(&mut self, name: &str) -> R<Option<f32>> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Float(v) => Ok(Some(v)),
            // Integers as large as i64 round to the nearest f32, which is finite.
            #[allow(clippy::cast_precision_loss)]
            Value::Integer(v) => Ok(Some(v as f32)),
            _ => self.wrong_type(p, "a <float>"),
        }
    }

    fn float_or(&mut self, name: &str, default: f32) -> R<f32> {
        Ok(self.float(name)?.unwrap_or(default))
    }

    fn int(&mut self, name: &str) -> R<Option<(i64, &'n Prop)>> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Integer(v) => Ok(Some((v, p))),
            _ => self.wrong_type(p, "an <integer>"),
        }
    }

    /// An integer in `lo..=hi` (as `u32`), or `default`.
    fn uint(&mut self, name: &str, default: u32, lo: i64, hi: i64) -> R<u32> {
        let Some((v, p)) = self.int(name)? else {
            return Ok(default);
        };
        if v < lo || v > hi {
            return fail(
                p.at,
                format!("{}: {v} is out of range ({lo} to {hi})", p.describe()),
            );
        }
        u32::try_from(v).or_else(|_| fail(p.at, format!("{}: {v} is out of range", p.describe())))
    }

    fn boolean(&mut self, name: &str, default: bool) -> R<bool> {
        let Some(p) = self.take(name) else {
            return Ok(default);
        };
        match p.value {
            Value::Boolean(v) => Ok(v),
            _ => self.wrong_type(p, "a <boolean>"),
        }
    }

    /// A boolean that luxel supports only at Mitsuba's default.
    fn boolean_only(&mut self, name: &str, only: bool) -> R<()> {
        let at = self
            .node
            .props
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.at);
        if self.boolean(name, only)? != only {
            return fail(
                at.unwrap_or(self.node.at),
                format!(
                    "{}: {name} = {} is not supported (only {only})",
                    self.what(),
                    !only
                ),
            );
        }
        Ok(())
    }

    fn string(&mut self, name: &str) -> R<Option<(&'n str, &'n Prop)>> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match &p.value {
            Value::Str(s) => Ok(Some((s.as_str(), p))),
            _ => self.wrong_type(p, "a <string>"),
        }
    }

    fn color(&mut self, name: &str) -> R<Option<Rgb>> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Color(c) => Ok(Some(c)),
            Value::Float(v) => Ok(Some(Rgb::splat(v))),
            #[allow(clippy::cast_precision_loss)]
            Value::Integer(v) => Ok(Some(Rgb::splat(v as f32))),
            _ => self.wrong_type(p, "an <rgb>, <spectrum> or <float>"),
        }
    }

    fn color_or(&mut self, name: &str, default: f32) -> R<Rgb> {
        Ok(self.color(name)?.unwrap_or(Rgb::splat(default)))
    }

    /// A colour that luxel supports only as 1 (Mitsuba's default).
    fn color_one(&mut self, name: &str) -> R<()> {
        let at = self
            .node
            .props
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.at);
        if let Some(c) = self.color(name)? {
            if c != Rgb::WHITE {
                return fail(
                    at.unwrap_or(self.node.at),
                    format!("{}: {name} other than 1 is not supported", self.what()),
                );
            }
        }
        Ok(())
    }

    fn point(&mut self, name: &str) -> R<Option<Vector3>> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Point(v) | Value::Vector(v) => Ok(Some(v)),
            _ => self.wrong_type(p, "a <point> or <vector>"),
        }
    }

    fn transform(&mut self, name: &str) -> R<Option<(Transform, usize)>> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Transform(t) => Ok(Some((t, p.at))),
            _ => self.wrong_type(p, "a <transform>"),
        }
    }

    /// An index of refraction: a float or one of Mitsuba's names.
    fn ior(&mut self, name: &str, default: f32) -> R<f32> {
        let Some(p) = self.take(name) else {
            return Ok(default);
        };
        match &p.value {
            Value::Float(v) => Ok(*v),
            #[allow(clippy::cast_precision_loss)]
            Value::Integer(v) => Ok(*v as f32),
            Value::Str(s) => named_ior(s).map_or_else(
                || {
                    fail(
                        p.at,
                        format!(
                            "{}: no index of refraction is named \"{s}\" (known: {})",
                            p.describe(),
                            IOR_TABLE.map(|(n, _)| n).join(", ")
                        ),
                    )
                },
                Ok,
            ),
            _ => self.wrong_type(p, "a <float> or <string>"),
        }
    }

    /// The nested objects of one tag.
    fn objects(&mut self, tag: &str, nodes: &[Node]) -> Vec<usize> {
        let mut out = Vec::new();
        for (i, c) in self.node.children.iter().enumerate() {
            if let Child::Object(k) = *c {
                if nodes[k].tag == tag {
                    self.used_children[i] = true;
                    out.push(k);
                }
            }
        }
        out
    }

    /// At most one nested object of `tag`.
    fn object(&mut self, tag: &str, nodes: &[Node]) -> R<Option<usize>> {
        let all = self.objects(tag, nodes);
        if let Some(&second) = all.get(1) {
            return fail(
                nodes[second].at,
                format!("{}: only one <{tag}> is allowed here", self.what()),
            );
        }
        Ok(all.first().copied())
    }

    /// The nested BSDFs and references to BSDFs, in order.
    fn bsdfs(&mut self, nodes: &[Node]) -> Vec<BsdfUse<'n>> {
        let mut out = Vec::new();
        for (i, c) in self.node.children.iter().enumerate() {
            match c {
                Child::Object(k) if nodes[*k].tag == "bsdf" => {
                    self.used_children[i] = true;
                    out.push(BsdfUse::Nested(*k));
                }
                Child::Ref { id, at } => {
                    self.used_children[i] = true;
                    out.push(BsdfUse::Ref(id, *at));
                }
                Child::Object(_) => {}
            }
        }
        out
    }

    /// Everything not taken is an error.
    fn finish(&self, nodes: &[Node]) -> R<()> {
        if let Some(i) = self.used.iter().position(|&u| !u) {
            let p = &self.node.props[i];
            return fail(
                p.at,
                format!(
                    "{}: {} has no parameter \"{}\" (or does not use it here)",
                    p.describe(),
                    self.what(),
                    p.name
                ),
            );
        }
        if let Some(i) = self.used_children.iter().position(|&u| !u) {
            return match self.node.children[i] {
                Child::Object(k) => fail(
                    nodes[k].at,
                    format!(
                        "{}: not allowed inside {}",
                        nodes[k].describe(),
                        self.what()
                    ),
                ),
                Child::Ref { ref id, at } => fail(
                    at,
                    format!(
                        "<ref id=\"{id}\">: not allowed inside {} (only shapes and twosided BSDFs refer to BSDFs)",
                        self.what()
                    ),
                ),
            };
        }
        Ok(())
    }
}

/// A BSDF given to a shape or a `twosided`: nested, or by reference.
enum BsdfUse<'n> {
    Nested(usize),
    Ref(&'n str, usize),
}

/// How far a BSDF element has been read.
#[derive(Clone, Copy)]
enum BsdfState {
    Unread,
    Reading,
    /// Its material's index and whether it is two-sided.
    Done(usize, bool),
}

/// The nodes the scene's parts came from, to put Scene::new's complaints on their lines.
#[derive(Default)]
struct Origins {
    sensor: Option<usize>,
    film: Option<usize>,
    rfilter: Option<usize>,
    sampler: Option<usize>,
    integrator: Option<usize>,
    materials: Vec<usize>,
    shapes: Vec<usize>,
    lights: Vec<usize>,
    environment: Option<usize>,
}

/// Turns the arena of nodes into scene parts.
struct Reader<'a> {
    nodes: &'a [Node],
    ids: &'a HashMap<String, (usize, usize)>,
    line_starts: &'a [usize],
    path: &'a Path,
    options: &'a SceneReadOptions,
    materials: Vec<Material>,
    bsdf_state: Vec<BsdfState>,
    default_grey: Option<usize>,
    default_black: Option<usize>,
    origins: Origins,
    /// Meshes read so far, by file name and `face_normals`: a file that several shapes name
    /// is read once and shared.
    meshes: HashMap<(String, bool), Arc<TriangleMesh>>,
}

/// The Mitsuba default film.
const DEFAULT_FILM: (u32, u32) = (768, 576);

impl<'a> Reader<'a> {
    fn line_of(&self, offset: usize) -> usize {
        self.line_starts.partition_point(|&s| s <= offset)
    }

    /// The scene's children, read in document order (so that the first error in the file
    /// is the one reported); a reference to a BSDF later in the file reads that BSDF then.
    fn scene(&mut self) -> R<SceneParts> {
        let nodes = self.nodes;
        let root = &nodes[0];
        let b = Bag::new(root);
        // Properties directly in <scene> are errors (the children's names are checked as
        // they come).
        if let Some(p) = root.props.first() {
            return fail(
                p.at,
                format!("{}: <scene> has no parameter \"{}\"", p.describe(), p.name),
            );
        }
        let mut sensor = None;
        let mut integrator = None;
        let mut shapes = Vec::new();
        let mut lights = Vec::new();
        let mut environment = None;
        for c in &root.children {
            let k = match *c {
                Child::Object(k) => k,
                Child::Ref { ref id, at } => {
                    return fail(
                        at,
                        format!(
                            "<ref id=\"{id}\">: not allowed inside <scene> (only shapes and \
                             twosided BSDFs refer to BSDFs)"
                        ),
                    )
                }
            };
            match nodes[k].tag {
                "sensor" => {
                    if sensor.is_some() {
                        return fail(
                            nodes[k].at,
                            "<sensor>: only one sensor per scene is supported",
                        );
                    }
                    sensor = Some(self.sensor(k)?);
                }
                "integrator" => {
                    if integrator.is_some() {
                        return fail(
                            nodes[k].at,
                            "<integrator>: only one integrator can be specified per scene",
                        );
                    }
                    integrator = Some(self.integrator(k)?);
                }
                // Every top-level BSDF is read, used or not (as in Mitsuba).
                "bsdf" => {
                    self.bsdf(k)?;
                }
                "shape" => {
                    shapes.push(self.shape(k)?);
                    self.origins.shapes.push(k);
                }
                "emitter" => match self.emitter(k)? {
                    Emitted::Light(l) => {
                        lights.push(l);
                        self.origins.lights.push(k);
                    }
                    Emitted::Environment(c) => {
                        if environment.is_some() {
                            return fail(
                                nodes[k].at,
                                "<emitter type=\"constant\">: only one constant emitter is supported",
                            );
                        }
                        environment = Some(c);
                        self.origins.environment = Some(k);
                    }
                },
                _ => {
                    return fail(
                        nodes[k].at,
                        format!("{}: not allowed inside {}", nodes[k].describe(), b.what()),
                    )
                }
            }
        }
        let Some((camera, film, spp)) = sensor else {
            return fail(
                root.at,
                "<scene>: there is no <sensor> (luxel needs one camera)",
            );
        };
        Ok(SceneParts {
            camera,
            film,
            integrator: integrator.unwrap_or(Integrator::Path(PathSettings {
                max_depth: luxel_scene::MAX_PATH_DEPTH,
                rr_depth: 5,
            })),
            spp,
            materials: std::mem::take(&mut self.materials),
            shapes,
            lights,
            environment,
        })
    }

    fn sensor(&mut self, k: usize) -> R<(Camera, Film, u32)> {
        let nodes = self.nodes;
        let n = &nodes[k];
        self.origins.sensor = Some(k);
        let mut b = Bag::new(n);
        let thin = match n.kind.as_str() {
            "perspective" => false,
            "thinlens" => true,
            _ => return b.err("not supported (supported: perspective, thinlens)"),
        };
        let fov_at = n.props.iter().find(|p| p.name == "fov").map(|p| p.at);
        let fov = b.float("fov")?;
        let focal = b.string("focal_length")?;
        let axis = b.string("fov_axis")?;
        let (fov_degrees, fov_axis) = match (fov, focal) {
            (Some(_), Some((_, p))) => {
                return fail(
                    p.at,
                    format!("{}: give fov or focal_length, not both", b.what()),
                )
            }
            (Some(fov), None) => {
                let fov_axis = match axis {
                    None => FovAxis::X,
                    Some((a, p)) => match a.to_ascii_lowercase().as_str() {
                        "x" => FovAxis::X,
                        "y" => FovAxis::Y,
                        "diagonal" => FovAxis::Diagonal,
                        "smaller" => FovAxis::Smaller,
                        "larger" => FovAxis::Larger,
                        _ => {
                            return fail(
                                p.at,
                                format!(
                                    "{}: fov_axis \"{a}\" is not x, y, diagonal, smaller or larger",
                                    p.describe()
                                ),
                            )
                        }
                    },
                };
                if !(fov > 0.0 && fov < 180.0) {
                    return fail(
                        fov_at.unwrap_or(n.at),
                        format!(
                            "{}: fov {fov}: must be strictly between 0 and 180 degrees",
                            b.what()
                        ),
                    );
                }
                (fov, fov_axis)
            }
            (None, focal) => {
                if let Some((_, p)) = axis {
                    return fail(
                        p.at,
                        format!(
                            "{}: fov_axis goes with fov, not with focal_length",
                            p.describe()
                        ),
                    );
                }
                let (text, at) = focal.map_or(("50mm", n.at), |(s, p)| (s, p.at));
                let number = text.trim().strip_suffix("mm").unwrap_or(text.trim());
                let f = match parse_float(number) {
                    Ok(f) if f > 0.0 => f64::from(f),
                    _ => {
                        return fail(
                            at,
                            format!(
                            "{}: focal_length \"{text}\" is not a positive length such as \"50mm\"",
                            b.what()
                        ),
                        )
                    }
                };
                // The diagonal of 35 mm film (36 x 24 mm) seen from the focal length.
                let diagonal = (36.0f64 * 36.0 + 24.0 * 24.0).sqrt();
                #[allow(clippy::cast_possible_truncation)]
                let fov = (2.0 * (diagonal / (2.0 * f)).atan()).to_degrees() as f32;
                (fov, FovAxis::Diagonal)
            }
        };
        let near = b.float_or("near_clip", 0.01)?;
        let far = b.float_or("far_clip", 10_000.0)?;
        if !(near > 0.0 && far > near) {
            return b.err(format!(
                "near_clip {near} and far_clip {far}: need 0 < near_clip < far_clip"
            ));
        }
        let to_world = match b.transform("to_world")? {
            None => Transform::IDENTITY,
            Some((t, at)) => {
                if has_scale(&t) {
                    return fail(
                        at,
                        format!(
                            "{}: to_world has a scale or shear; a camera's to_world must be a rotation and translation (as in Mitsuba)",
                            b.what()
                        ),
                    );
                }
                t
            }
        };
        let camera = if thin {
            let Some(aperture_radius) = b.float("aperture_radius")? else {
                return b.err("aperture_radius is required");
            };
            let focus_distance = b.float_or("focus_distance", far)?;
            Camera::ThinLens {
                to_world,
                fov_degrees,
                fov_axis,
                aperture_radius,
                focus_distance,
            }
        } else {
            Camera::Perspective {
                to_world,
                fov_degrees,
                fov_axis,
            }
        };
        let film = match b.object("film", nodes)? {
            Some(f) => self.film(f)?,
            None => Film {
                width: DEFAULT_FILM.0,
                height: DEFAULT_FILM.1,
                filter: Filter::Gaussian { stddev: 0.5 },
            },
        };
        let spp = match b.object("sampler", nodes)? {
            Some(s) => self.sampler(s)?,
            None => 4,
        };
        b.finish(nodes)?;
        Ok((camera, film, spp))
    }

    fn film(&mut self, k: usize) -> R<Film> {
        let nodes = self.nodes;
        let n = &nodes[k];
        self.origins.film = Some(k);
        let mut b = Bag::new(n);
        if n.kind != "hdrfilm" {
            return b.err("not supported (supported: hdrfilm)");
        }
        let max = i64::from(luxel_scene::MAX_FILM_SIDE);
        let width = b.uint("width", DEFAULT_FILM.0, 1, max)?;
        let height = b.uint("height", DEFAULT_FILM.1, 1, max)?;
        if let Some((f, p)) = b.string("pixel_format")? {
            if !matches!(f.to_ascii_lowercase().as_str(), "rgb" | "rgba") {
                return fail(
                    p.at,
                    format!(
                        "{}: pixel_format \"{f}\" is not supported (rgb, rgba)",
                        p.describe()
                    ),
                );
            }
        }
        let filter = match b.object("rfilter", nodes)? {
            Some(r) => self.rfilter(r)?,
            None => Filter::Gaussian { stddev: 0.5 },
        };
        b.finish(nodes)?;
        Ok(Film {
            width,
            height,
            filter,
        })
    }

    fn rfilter(&mut self, k: usize) -> R<Filter> {
        let n = &self.nodes[k];
        self.origins.rfilter = Some(k);
        let mut b = Bag::new(n);
        let f = match n.kind.as_str() {
            "box" => Filter::Box,
            "tent" => Filter::Tent {
                radius: b.float_or("radius", 1.0)?,
            },
            "gaussian" => Filter::Gaussian {
                stddev: b.float_or("stddev", 0.5)?,
            },
            _ => return b.err("not supported (supported: box, tent, gaussian)"),
        };
        b.finish(self.nodes)?;
        Ok(f)
    }

    fn sampler(&mut self, k: usize) -> R<u32> {
        let n = &self.nodes[k];
        self.origins.sampler = Some(k);
        let mut b = Bag::new(n);
        if n.kind != "independent" {
            return b.err("not supported (supported: independent)");
        }
        let spp = b.uint("sample_count", 4, 1, i64::from(luxel_scene::MAX_SPP))?;
        // The seed is accepted for compatibility; luxel's streams come from the render's
        // own seed.
        b.int("seed")?;
        b.finish(self.nodes)?;
        Ok(spp)
    }

    fn integrator(&mut self, k: usize) -> R<Integrator> {
        let n = &self.nodes[k];
        self.origins.integrator = Some(k);
        let mut b = Bag::new(n);
        let max_strategy = i64::from(luxel_scene::MAX_STRATEGY_SAMPLES);
        let integrator = match n.kind.as_str() {
            "path" => {
                let max_depth = match b.int("max_depth")? {
                    None | Some((-1, _)) => luxel_scene::MAX_PATH_DEPTH,
                    Some((d, p)) => u32::try_from(d)
                        .ok()
                        .filter(|&d| (1..=luxel_scene::MAX_PATH_DEPTH).contains(&d))
                        .map_or_else(
                            || {
                                fail(
                                    p.at,
                                    format!(
                                        "{}: {d}: must be -1 (unbounded) or 1 to {}",
                                        p.describe(),
                                        luxel_scene::MAX_PATH_DEPTH
                                    ),
                                )
                            },
                            Ok,
                        )?,
                };
                let rr_depth = b.uint("rr_depth", 5, 1, i64::from(u32::MAX))?;
                b.boolean_only("hide_emitters", false)?;
                Integrator::Path(PathSettings {
                    max_depth,
                    rr_depth,
                })
            }
            "direct" => {
                let shading_at = n
                    .props
                    .iter()
                    .find(|p| p.name == "shading_samples")
                    .map(|p| p.at);
                let shading = if b.has("shading_samples") {
                    Some(b.uint("shading_samples", 1, 0, max_strategy)?)
                } else {
                    None
                };
                if shading.is_some() && (b.has("emitter_samples") || b.has("bsdf_samples")) {
                    return fail(
                        shading_at.unwrap_or(n.at),
                        format!(
                            "{}: give shading_samples or emitter_samples and bsdf_samples, not both",
                            b.what()
                        ),
                    );
                }
                let d = shading.unwrap_or(1);
                let emitter_samples = b.uint("emitter_samples", d, 0, max_strategy)?;
                let bsdf_samples = b.uint("bsdf_samples", d, 0, max_strategy)?;
                b.boolean_only("hide_emitters", false)?;
                Integrator::Direct(DirectSettings {
                    emitter_samples,
                    bsdf_samples,
                })
            }
            _ => return b.err("not supported (supported: path, direct)"),
        };
        b.finish(self.nodes)?;
        Ok(integrator)
    }

    /// The node a `<ref id>` names, which must be a BSDF.
    fn resolve(&self, id: &str, at: usize) -> R<usize> {
        let Some(&(k, def_at)) = self.ids.get(id) else {
            return fail(at, format!("<ref id=\"{id}\">: no element has id \"{id}\""));
        };
        if self.nodes[k].tag != "bsdf" {
            return fail(
                at,
                format!(
                    "<ref id=\"{id}\">: refers to {} on line {}, which is not a <bsdf>",
                    self.nodes[k].describe(),
                    self.line_of(def_at)
                ),
            );
        }
        Ok(k)
    }

    fn bsdf_use(&mut self, u: &BsdfUse<'_>) -> R<(usize, bool)> {
        match *u {
            BsdfUse::Nested(k) => self.bsdf(k),
            BsdfUse::Ref(id, at) => {
                let k = self.resolve(id, at)?;
                self.bsdf(k)
            }
        }
    }

    /// The material of a BSDF element (read once) and whether it is two-sided.
    fn bsdf(&mut self, k: usize) -> R<(usize, bool)> {
        match self.bsdf_state[k] {
            BsdfState::Done(m, t) => return Ok((m, t)),
            BsdfState::Reading => {
                return fail(
                    self.nodes[k].at,
                    format!("{}: refers to itself", self.nodes[k].describe()),
                )
            }
            BsdfState::Unread => {}
        }
        self.bsdf_state[k] = BsdfState::Reading;
        let nodes = self.nodes;
        let n = &nodes[k];
        let done = if n.kind == "twosided" {
            let mut b = Bag::new(n);
            let inner = b.bsdfs(nodes);
            b.finish(nodes)?;
            if inner.is_empty() || inner.len() > 2 {
                return b.err(format!(
                    "needs one nested <bsdf> or <ref> (or two that are the same), not {}",
                    inner.len()
                ));
            }
            let mut got = Vec::new();
            for u in &inner {
                let (m, two) = self.bsdf_use(u)?;
                if two {
                    return b.err("a twosided BSDF inside a twosided BSDF is not supported");
                }
                got.push(m);
            }
            if let [a, c] = got[..] {
                if a != c && self.materials[a] != self.materials[c] {
                    return b.err(
                        "two different inner BSDFs are not supported (luxel has one material per \
                         shape; give one, used on both sides)",
                    );
                }
            }
            (got[0], true)
        } else {
            let m = self.material(n)?;
            self.materials.push(m);
            self.origins.materials.push(k);
            (self.materials.len() - 1, false)
        };
        self.bsdf_state[k] = BsdfState::Done(done.0, done.1);
        Ok(done)
    }

    /// A one-sided BSDF element as a material.
    fn material(&self, n: &Node) -> R<Material> {
        let mut b = Bag::new(n);
        let m =
            match n.kind.as_str() {
                "diffuse" => Material::Diffuse(Diffuse {
                    reflectance: b.color_or("reflectance", 0.5)?,
                }),
                "dielectric" => {
                    let int_ior = b.ior("int_ior", 1.5046)?;
                    let ext_ior = b.ior("ext_ior", 1.000_277)?;
                    b.color_one("specular_reflectance")?;
                    b.color_one("specular_transmittance")?;
                    Material::Dielectric(Dielectric {
                        int_ior,
                        ext_ior,
                        ..Dielectric::default()
                    })
                }
                "conductor" => {
                    let specular_reflectance = b.color_or("specular_reflectance", 1.0)?;
                    match conductor_ior(&mut b)? {
                        None => Material::Mirror(Mirror {
                            reflectance: specular_reflectance,
                        }),
                        Some((eta, k)) => Material::Conductor(Conductor {
                            eta,
                            k,
                            specular_reflectance,
                            fresnel: FresnelModel::Exact,
                        }),
                    }
                }
                "roughconductor" => {
                    let microfacet = microfacet(&mut b)?;
                    let specular_reflectance = b.color_or("specular_reflectance", 1.0)?;
                    let (eta, k) = conductor_ior(&mut b)?.unwrap_or((Rgb::BLACK, Rgb::WHITE));
                    Material::RoughConductor(RoughConductor {
                        microfacet,
                        eta,
                        k,
                        specular_reflectance,
                        fresnel: FresnelModel::Exact,
                    })
                }
                "roughdielectric" => {
                    let microfacet = microfacet(&mut b)?;
                    let int_ior = b.ior("int_ior", 1.5046)?;
                    let ext_ior = b.ior("ext_ior", 1.000_277)?;
                    b.color_one("specular_reflectance")?;
                    b.color_one("specular_transmittance")?;
                    Material::RoughDielectric(RoughDielectric {
                        microfacet,
                        int_ior,
                        ext_ior,
                    })
                }
                "plastic" => Material::Plastic(Plastic {
                    diffuse_reflectance: b.color_or("diffuse_reflectance", 0.5)?,
                    specular_reflectance: b.color_or("specular_reflectance", 1.0)?,
                    int_ior: b.ior("int_ior", 1.49)?,
                    ext_ior: b.ior("ext_ior", 1.000_277)?,
                    nonlinear: b.boolean("nonlinear", false)?,
                }),
                _ => return b.err(
                    "not supported (supported: diffuse, dielectric, conductor, roughconductor, \
                     roughdielectric, plastic, twosided)",
                ),
            };
        b.finish(self.nodes)?;
        Ok(m)
    }

    fn shape(&mut self, k: usize) -> R<Shape> {
        let nodes = self.nodes;
        let n = &nodes[k];
        let mut b = Bag::new(n);
        let kind = n.kind.as_str();
        if !matches!(
            kind,
            "rectangle" | "cube" | "sphere" | "disk" | "obj" | "ply"
        ) {
            return b.err("not supported (supported: rectangle, cube, sphere, disk, obj, ply)");
        }
        let mut to_world = b
            .transform("to_world")?
            .map_or(Transform::IDENTITY, |(t, _)| t);
        let flip_normals = b.boolean("flip_normals", false)?;
        let mut mesh_file = None;
        if kind == "sphere" {
            let center = b.point("center")?.unwrap_or(Vector3::ZERO);
            let radius_at = n.props.iter().find(|p| p.name == "radius").map(|p| p.at);
            let radius = b.float_or("radius", 1.0)?;
            if radius <= 0.0 {
                return fail(
                    radius_at.unwrap_or(n.at),
                    format!("{}: radius {radius} must be > 0", b.what()),
                );
            }
            to_world =
                to_world * Transform::translate(center) * Transform::scale(radius, radius, radius);
        }
        if kind == "obj" || kind == "ply" {
            let Some((filename, _)) = b.string("filename")? else {
                return b.err("filename is required");
            };
            let face_normals = b.boolean("face_normals", false)?;
            mesh_file = Some((filename, face_normals));
        }
        let bsdfs = b.bsdfs(nodes);
        if bsdfs.len() > 1 {
            return b.err("only one <bsdf> or <ref> per shape");
        }
        let emitter = b.object("emitter", nodes)?;
        b.finish(nodes)?;
        let emission = match emitter {
            None => None,
            Some(e) => Some(self.area(e)?),
        };
        let (material, two_sided) = match bsdfs.first() {
            Some(u) => self.bsdf_use(u)?,
            None => (self.default_material(emission.is_some()), false),
        };
        let geometry = match kind {
            "rectangle" => Geometry::Rectangle,
            "cube" => Geometry::Cube,
            "sphere" => Geometry::Sphere,
            "disk" => Geometry::Disk,
            _ => {
                let (filename, face_normals) = mesh_file.unwrap_or_default();
                let key = (filename.to_string(), face_normals);
                let mesh = match self.meshes.get(&key) {
                    Some(m) => Arc::clone(m),
                    None => {
                        let m = load_scene_mesh(self.path, filename, face_normals, self.options)
                            .or_else(|m| b_err(n, m))?;
                        self.meshes.insert(key, Arc::clone(&m));
                        m
                    }
                };
                Geometry::Mesh(mesh)
            }
        };
        Ok(Shape {
            geometry,
            to_world,
            material,
            emission,
            flip_normals,
            two_sided,
        })
    }

    /// Mitsuba's default BSDF: diffuse 0.5, or black for a shape that emits.
    fn default_material(&mut self, emits: bool) -> usize {
        let slot = if emits {
            self.default_black
        } else {
            self.default_grey
        };
        if let Some(m) = slot {
            return m;
        }
        let reflectance = Rgb::splat(if emits { 0.0 } else { 0.5 });
        self.materials
            .push(Material::Diffuse(Diffuse { reflectance }));
        self.origins.materials.push(0);
        let m = self.materials.len() - 1;
        if emits {
            self.default_black = Some(m);
        } else {
            self.default_grey = Some(m);
        }
        m
    }

    /// An `area` emitter in a shape: its radiance.
    fn area(&self, k: usize) -> R<Rgb> {
        let n = &self.nodes[k];
        let mut b = Bag::new(n);
        if n.kind != "area" {
            return b.err("not supported inside a shape (only area)");
        }
        let radiance = b.color_or("radiance", 1.0)?;
        b.finish(self.nodes)?;
        Ok(radiance)
    }

    fn emitter(&self, k: usize) -> R<Emitted> {
        let n = &self.nodes[k];
        let mut b = Bag::new(n);
        let e = match n.kind.as_str() {
            "point" => {
                let position = b.point("position")?;
                let to_world = b.transform("to_world")?;
                let position = match (position, to_world) {
                    (Some(_), Some(_)) => return b.err("give position or to_world, not both"),
                    (Some(p), None) => p,
                    (None, Some((t, _))) => t.transform_point(Point3::ORIGIN).to_vector(),
                    (None, None) => Vector3::ZERO,
                };
                Emitted::Light(Light::Point {
                    position: Point3::new(position.x, position.y, position.z),
                    intensity: b.color_or("intensity", 1.0)?,
                })
            }
            "directional" => {
                let direction = b.point("direction")?;
                let to_world = b.transform("to_world")?;
                let direction = match (direction, to_world) {
                    (Some(_), Some(_)) => return b.err("give direction or to_world, not both"),
                    (Some(d), None) => d,
                    (None, Some((t, _))) => t.transform_vector(Vector3::Z),
                    (None, None) => Vector3::Z,
                };
                Emitted::Light(Light::Directional {
                    direction,
                    irradiance: b.color_or("irradiance", 1.0)?,
                })
            }
            "constant" => Emitted::Environment(b.color_or("radiance", 1.0)?),
            "area" => {
                return b.err("an area emitter belongs inside a <shape>");
            }
            _ => {
                return b.err(
                    "not supported (supported: area in a shape; point, directional, constant)",
                )
            }
        };
        b.finish(self.nodes)?;
        Ok(e)
    }
}

fn b_err<T>(n: &Node, m: impl std::fmt::Display) -> R<T> {
    fail(n.at, format!("{}: {m}", n.describe()))
}

/// What a top-level emitter adds.
enum Emitted {
    Light(Light),
    Environment(Rgb),
}

/// Mitsuba's camera rule: the rows of the 3 x 3 part orthonormal within 1e-3.
fn has_scale(t: &Transform) -> bool {
    let m = t.matrix();
    let rows = [m.row(0), m.row(1), m.row(2)].map(|r| glam::Vec3::new(r.x, r.y, r.z));
    (0..3).any(|i| {
        (i..3).any(|j| {
            let want = if i == j { 1.0 } else { 0.0 };
            (rows[i].dot(rows[j]) - want).abs() > 1e-3
        })
    })
}

/// The conductor's complex index of refraction from `material` or `eta` and `k`, or `None`
/// for Mitsuba's default `material="none"` without `eta` and `k` (a perfect mirror).
fn conductor_ior(b: &mut Bag<'_>) -> R<Option<(Rgb, Rgb)>> {
    let material = b.string("material")?;
    let eta = b.color("eta")?;
    let k = b.color("k")?;
    match material {
        Some((name, p)) if name != "none" => {
            if eta.is_some() || k.is_some() {
                return fail(
                    p.at,
                    format!("{}: give material or eta and k, not both", b.what()),
                );
            }
            match luxel_scene::metal(name) {
                Some(ior) => Ok(Some(ior)),
                None => fail(
                    p.at,
                    format!(
                        "{}: no conductor is named \"{name}\" (known: none, {})",
                        p.describe(),
                        luxel_scene::METAL_NAMES.join(", ")
                    ),
                ),
            }
        }
        _ => {
            if eta.is_none() && k.is_none() {
                Ok(None)
            } else {
                Ok(Some((eta.unwrap_or(Rgb::BLACK), k.unwrap_or(Rgb::WHITE))))
            }
        }
    }
}

/// A rough material's facets: `distribution`, `alpha` or `alpha_u` and `alpha_v`, and
/// `sample_visible` (only `true`).
fn microfacet(b: &mut Bag<'_>) -> R<Microfacet> {
    let distribution = match b.string("distribution")? {
        None => Distribution::Beckmann,
        Some((d, p)) => match d.to_ascii_lowercase().as_str() {
            "beckmann" => Distribution::Beckmann,
            "ggx" => Distribution::Ggx,
            _ => {
                return fail(
                    p.at,
                    format!(
                        "{}: distribution \"{d}\" is not beckmann or ggx",
                        p.describe()
                    ),
                )
            }
        },
    };
    let alpha = b.float("alpha")?;
    let alpha_u = b.float("alpha_u")?;
    let alpha_v = b.float("alpha_v")?;
    let (alpha_u, alpha_v) = match (alpha, alpha_u, alpha_v) {
        (a, None, None) => {
            let a = a.unwrap_or(0.1);
            (a, a)
        }
        (None, Some(u), Some(v)) => (u, v),
        (Some(_), _, _) => return b.err("give alpha or alpha_u and alpha_v, not both"),
        _ => return b.err("give both alpha_u and alpha_v"),
    };
    b.boolean_only("sample_visible", true)?;
    Ok(Microfacet {
        distribution,
        alpha_u,
        alpha_v,
    })
}

/// Converts the line-less failure into the public error.
fn to_error(f: Fail, path: &Path, line_starts: &[usize]) -> SceneReadError {
    SceneReadError {
        path: path.to_path_buf(),
        line: f.at.map(|at| line_starts.partition_point(|&s| s <= at)),
        message: f.msg,
    }
}

/// Byte offsets where lines start (the 1-based line of `offset` is the number of starts at
/// or before it).
fn line_starts(text: &str) -> Vec<usize> {
    let mut starts = vec![0];
    starts.extend(memchr::memchr_iter(b'\n', text.as_bytes()).map(|i| i + 1));
    starts
}

/// Parses a Mitsuba XML scene's text; `path` names it in errors and is where mesh paths
/// start from.
///
/// # Errors
/// [`SceneReadError`] with the line of the first problem: malformed XML, a DTD or entity,
/// an element, plugin type or parameter outside the supported subset (see the [module
/// documentation](self)), a wrong value type or unparsable number, an undefined or
/// duplicate id, a mesh that cannot be read, or a scene that [`Scene::new`] refuses.
pub fn parse_xml_scene(
    text: &str,
    path: &Path,
    options: &SceneReadOptions,
) -> Result<Scene, SceneReadError> {
    let starts = line_starts(text);
    let err = |line: Option<usize>, message: String| SceneReadError {
        path: path.to_path_buf(),
        line,
        message,
    };
    let parse_options = roxmltree::ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_XML_NODES,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, parse_options).map_err(|e| {
        use roxmltree::Error as E;
        match e {
            E::DtdDetected => {
                let at = text.find("<!DOCTYPE").unwrap_or(0);
                err(
                    Some(starts.partition_point(|&s| s <= at)),
                    "DTDs and entities are not supported (<!DOCTYPE ...>)".into(),
                )
            }
            E::UnknownEntityReference(name, pos) => err(
                Some(pos.row as usize),
                format!("&{name};: DTDs and entities are not supported (only &lt; &gt; &amp; &apos; &quot; and character references)"),
            ),
            E::NodesLimitReached => err(
                None,
                format!("the document has more than {MAX_XML_NODES} XML nodes"),
            ),
            other => err(Some(other.pos().row as usize), format!("malformed XML: {other}")),
        }
    })?;
    let mut builder = Builder {
        params: HashMap::new(),
        expanded: 0,
        nodes: Vec::new(),
        ids: HashMap::new(),
        line_starts: starts,
    };
    let built = builder.scene(doc.root_element());
    let starts = std::mem::take(&mut builder.line_starts);
    built.map_err(|f| to_error(f, path, &starts))?;
    let mut reader = Reader {
        nodes: &builder.nodes,
        ids: &builder.ids,
        line_starts: &starts,
        path,
        options,
        materials: Vec::new(),
        bsdf_state: vec![BsdfState::Unread; builder.nodes.len()],
        default_grey: None,
        default_black: None,
        origins: Origins::default(),
        meshes: HashMap::new(),
    };
    let parts = reader.scene().map_err(|f| to_error(f, path, &starts))?;
    let o = reader.origins;
    Scene::new(parts).map_err(|e| {
        let at = match &e {
            SceneError::Camera(_) => o.sensor,
            SceneError::FilmSize { .. } => o.film.or(o.sensor),
            SceneError::Filter(_) => o.rfilter.or(o.film).or(o.sensor),
            SceneError::SampleCount(_) => o.sampler.or(o.sensor),
            SceneError::PathDepth(_) | SceneError::Integrator(_) => o.integrator,
            SceneError::Material { index, .. } => o.materials.get(*index).copied(),
            SceneError::MissingMaterial { shape, .. }
            | SceneError::Radiance { shape }
            | SceneError::Shape { shape, .. } => o.shapes.get(*shape).copied(),
            SceneError::Light { index } => o.lights.get(*index).copied(),
            SceneError::Environment => o.environment,
            _ => None,
        };
        let (at, msg) = match at {
            Some(k) => (
                Some(builder.nodes[k].at),
                format!("{}: {e}", builder.nodes[k].describe()),
            ),
            None => (None, e.to_string()),
        };
        to_error(Fail { at, msg }, path, &starts)
    })
}

/// Reads the Mitsuba XML scene file at `path` (at most [`MAX_SCENE_BYTES`](crate::scene_toml::MAX_SCENE_BYTES); a regular file
/// or a FIFO).
///
/// # Errors
/// [`SceneReadError`]: the file cannot be read, is too large, is not UTF-8, or
/// [`parse_xml_scene`] refuses it.
pub fn read_xml_scene(path: &Path, options: &SceneReadOptions) -> Result<Scene, SceneReadError> {
    let text = crate::scene_toml::read_scene_text(path)?;
    parse_xml_scene(&text, path, options)
}
