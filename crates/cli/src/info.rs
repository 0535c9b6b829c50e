//! `luxel mesh info`: every topology query and measure of a mesh, as a table or as JSON.

use luxel_geometry::halfedge::HalfEdgeMesh;
use luxel_geometry::normals::{vertex_normals, NormalWeighting};
use luxel_geometry::topology::{analyze, MeshReport};
use luxel_geometry::PolyMesh;
use luxel_io::{MeshFile, MeshFormat};
use serde::Serialize;
use std::io::{self, Write};

/// The JSON document. Field names and order are the stable interface listed in the README;
/// add fields at the end, never rename.
#[derive(Serialize)]
struct InfoJson<'a> {
    file: &'a str,
    format: &'static str,
    vertices: usize,
    referenced_vertices: usize,
    unreferenced_vertices: usize,
    faces: usize,
    triangles: usize,
    quads: usize,
    polygons: usize,
    max_face_size: usize,
    corners: usize,
    edges: usize,
    uvs: usize,
    normals: usize,
    has_vertex_colors: bool,
    lines: usize,
    points: usize,
    objects: usize,
    groups: usize,
    materials: usize,
    boundary_edges: usize,
    boundary_loops: usize,
    non_manifold_edges: usize,
    non_manifold_vertices: usize,
    inconsistently_oriented_edges: usize,
    degenerate_faces: usize,
    duplicate_faces: usize,
    components: usize,
    euler_characteristic: i64,
    genus: Option<i64>,
    manifold: bool,
    closed: bool,
    oriented: bool,
    watertight: bool,
    halfedge: String,
    area: f64,
    signed_volume: f64,
    bbox: Option<Bbox>,
    normals_max_area_angle_deviation_deg: f64,
    lists: Lists<'a>,
    repeated_vertex_faces: usize,
    materials_loaded: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    vertex_normals: Option<VertexNormals>,
}

#[derive(Serialize)]
struct Bbox {
    min: [f32; 3],
    max: [f32; 3],
}

#[derive(Serialize)]
struct Lists<'a> {
    unreferenced_vertices: &'a [u32],
    boundary_edges: &'a [[u32; 2]],
    boundary_loops: &'a [Vec<u32>],
    non_manifold_edges: &'a [[u32; 2]],
    non_manifold_vertices: &'a [u32],
    inconsistently_oriented_edges: &'a [[u32; 2]],
    degenerate_faces: &'a [u32],
    duplicate_faces: &'a [u32],
    repeated_vertex_faces: &'a [u32],
}

#[derive(Serialize)]
struct VertexNormals {
    area: Vec<[f32; 3]>,
    angle: Vec<[f32; 3]>,
}

/// Everything `info` shows, computed once.
struct Facts {
    report: MeshReport,
    triangles: usize,
    quads: usize,
    polygons: usize,
    max_face_size: usize,
    halfedge: String,
    area_normals: Vec<luxel_math::Normal3>,
    angle_normals: Vec<luxel_math::Normal3>,
    max_deviation_deg: f64,
}

fn facts(mesh: &PolyMesh) -> Facts {
    let report = analyze(mesh);
    let (mut triangles, mut quads, mut polygons, mut max_face_size) = (0, 0, 0, 0);
    for f in mesh.faces() {
        match f.len() {
            3 => triangles += 1,
            4 => quads += 1,
            _ => polygons += 1,
        }
        max_face_size = max_face_size.max(f.len());
    }
    let halfedge = match HalfEdgeMesh::from_poly(mesh) {
        Ok(_) => "ok".to_string(),
        Err(e) => e.to_string(),
    };
    let area_normals = vertex_normals(mesh, NormalWeighting::Area);
    let angle_normals = vertex_normals(mesh, NormalWeighting::Angle);
    let max_deviation_deg = area_normals
        .iter()
        .zip(&angle_normals)
        .filter(|(a, b)| a.length_squared() > 0.0 && b.length_squared() > 0.0)
        .map(|(a, b)| f64::from(a.dot(*b).clamp(-1.0, 1.0)).acos().to_degrees())
        .fold(0.0, f64::max);
    Facts {
        report,
        triangles,
        quads,
        polygons,
        max_face_size,
        halfedge,
        area_normals,
        angle_normals,
        max_deviation_deg,
    }
}

fn format_name(f: MeshFormat) -> &'static str {
    f.extension()
}

/// Writes the JSON document (one line plus newline).
pub fn write_json(
    out: &mut dyn Write,
    name: &str,
    file: &MeshFile,
    with_normals: bool,
) -> io::Result<()> {
    let m = &file.mesh;
    let f = facts(m);
    let r = &f.report;
    let doc = InfoJson {
        file: name,
        format: format_name(file.format),
        vertices: r.num_vertices,
        referenced_vertices: r.num_referenced_vertices,
        unreferenced_vertices: r.unreferenced_vertices.len(),
        faces: r.num_faces,
        triangles: f.triangles,
        quads: f.quads,
        polygons: f.polygons,
        max_face_size: f.max_face_size,
        corners: r.num_corners,
        edges: r.num_edges,
        uvs: m.uvs().values().len(),
        normals: m.normals().values().len(),
        has_vertex_colors: m.colors().is_some(),
        lines: m.num_lines(),
        points: m.points().len(),
        objects: m.objects().len(),
        groups: m.groups().len(),
        materials: m.materials().len(),
        boundary_edges: r.boundary_edges.len(),
        boundary_loops: r.boundary_loops.len(),
        non_manifold_edges: r.non_manifold_edges.len(),
        non_manifold_vertices: r.non_manifold_vertices.len(),
        inconsistently_oriented_edges: r.inconsistently_oriented_edges.len(),
        degenerate_faces: r.degenerate_faces.len(),
        duplicate_faces: r.duplicate_faces.len(),
        components: r.num_components,
        euler_characteristic: r.euler_characteristic,
        genus: r.genus,
        manifold: r.is_manifold,
        closed: r.is_closed,
        oriented: r.is_oriented,
        watertight: r.is_watertight,
        halfedge: f.halfedge.clone(),
        area: r.area,
        signed_volume: r.signed_volume,
        bbox: r.bbox.map(|[min, max]| Bbox { min, max }),
        normals_max_area_angle_deviation_deg: f.max_deviation_deg,
        lists: Lists {
            unreferenced_vertices: &r.unreferenced_vertices,
            boundary_edges: &r.boundary_edges,
            boundary_loops: &r.boundary_loops,
            non_manifold_edges: &r.non_manifold_edges,
            non_manifold_vertices: &r.non_manifold_vertices,
            inconsistently_oriented_edges: &r.inconsistently_oriented_edges,
            degenerate_faces: &r.degenerate_faces,
            duplicate_faces: &r.duplicate_faces,
            repeated_vertex_faces: &r.repeated_vertex_faces,
        },
        repeated_vertex_faces: r.repeated_vertex_faces.len(),
        materials_loaded: file.materials.len(),
        vertex_normals: with_normals.then(|| VertexNormals {
            area: f.area_normals.iter().map(|n| n.to_array()).collect(),
            angle: f.angle_normals.iter().map(|n| n.to_array()).collect(),
        }),
    };
    // `From<serde_json::Error> for io::Error` keeps the kind of an I/O error (a closed pipe
    // stays `BrokenPipe`).
    serde_json::to_writer(&mut *out, &doc).map_err(io::Error::from)?;
    out.write_all(b"\n")
}

/// A count, then the first few items with their kind, so that a list is never mistaken for
/// a count: `0`, `1 (face 7)`, `12 (faces 0, 1, 2, 3, 4, ...)`.
fn counted<T: std::fmt::Display>(items: &[T], one: &str, many: &str) -> String {
    const SHOWN: usize = 5;
    if items.is_empty() {
        return "0".into();
    }
    let head: Vec<String> = items.iter().take(SHOWN).map(ToString::to_string).collect();
    let kind = if items.len() == 1 { one } else { many };
    let more = if items.len() > SHOWN { ", ..." } else { "" };
    format!("{} ({kind} {}{more})", items.len(), head.join(", "))
}

/// The loop count, then the first few loop lengths: `0`, `2 (edges per loop: 4, 6)`.
fn loops(sizes: &[usize]) -> String {
    const SHOWN: usize = 5;
    if sizes.is_empty() {
        return "0".into();
    }
    let head: Vec<String> = sizes.iter().take(SHOWN).map(ToString::to_string).collect();
    let more = if sizes.len() > SHOWN { ", ..." } else { "" };
    format!(
        "{} (edges per loop: {}{more})",
        sizes.len(),
        head.join(", ")
    )
}

/// An edge as `a-b`.
struct Edge([u32; 2]);

impl std::fmt::Display for Edge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}-{}", self.0[0], self.0[1])
    }
}

fn edges(e: &[[u32; 2]]) -> String {
    let e: Vec<Edge> = e.iter().copied().map(Edge).collect();
    counted(&e, "edge", "edges")
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// Writes the human-readable table.
pub fn write_table(out: &mut dyn Write, name: &str, file: &MeshFile) -> io::Result<()> {
    let m = &file.mesh;
    let f = facts(m);
    let r = &f.report;
    let mut row = |k: &str, v: String| writeln!(out, "{k:<24}{v}");
    row("file", name.to_string())?;
    row("format", format_name(file.format).to_string())?;
    row(
        "vertices",
        format!(
            "{} ({} referenced, {} unreferenced)",
            r.num_vertices,
            r.num_referenced_vertices,
            r.unreferenced_vertices.len()
        ),
    )?;
    row(
        "faces",
        format!(
            "{} ({} triangles, {} quads, {} larger polygons; largest {})",
            r.num_faces, f.triangles, f.quads, f.polygons, f.max_face_size
        ),
    )?;
    row("edges", r.num_edges.to_string())?;
    row("corners", r.num_corners.to_string())?;
    row(
        "attributes",
        format!(
            "{} uvs, {} normals, vertex colours: {}",
            m.uvs().values().len(),
            m.normals().values().len(),
            yes_no(m.colors().is_some())
        ),
    )?;
    row(
        "elements",
        format!(
            "{} lines, {} points, {} objects, {} groups, {} material ranges, {} materials loaded",
            m.num_lines(),
            m.points().len(),
            m.objects().len(),
            m.groups().len(),
            m.materials().len(),
            file.materials.len()
        ),
    )?;
    row("boundary edges", r.boundary_edges.len().to_string())?;
    let loop_sizes: Vec<usize> = r.boundary_loops.iter().map(Vec::len).collect();
    row("boundary loops", loops(&loop_sizes))?;
    row("non-manifold edges", edges(&r.non_manifold_edges))?;
    row(
        "non-manifold vertices",
        counted(&r.non_manifold_vertices, "vertex", "vertices"),
    )?;
    row("misoriented edges", edges(&r.inconsistently_oriented_edges))?;
    row(
        "degenerate faces",
        counted(&r.degenerate_faces, "face", "faces"),
    )?;
    row(
        "repeated-vertex faces",
        counted(&r.repeated_vertex_faces, "face", "faces"),
    )?;
    row(
        "duplicate faces",
        counted(&r.duplicate_faces, "face", "faces"),
    )?;
    row(
        "unreferenced vertices",
        counted(&r.unreferenced_vertices, "vertex", "vertices"),
    )?;
    row("components", r.num_components.to_string())?;
    row("euler characteristic", r.euler_characteristic.to_string())?;
    row(
        "genus",
        r.genus.map_or(
            "undefined (not manifold and oriented, or a face repeats a vertex)".into(),
            |g| g.to_string(),
        ),
    )?;
    row(
        "manifold/closed",
        format!(
            "manifold: {}, closed: {}, oriented: {}, watertight: {}",
            yes_no(r.is_manifold),
            yes_no(r.is_closed),
            yes_no(r.is_oriented),
            yes_no(r.is_watertight)
        ),
    )?;
    row("half-edge mesh", f.halfedge.clone())?;
    row("surface area", format!("{:.6}", r.area))?;
    row(
        "signed volume",
        format!(
            "{:.6}{}",
            r.signed_volume,
            if r.is_watertight {
                ""
            } else {
                " (not watertight: not a true volume)"
            }
        ),
    )?;
    row(
        "bounding box",
        r.bbox.map_or("empty".into(), |[lo, hi]| {
            format!(
                "[{} {} {}] .. [{} {} {}]",
                lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
            )
        }),
    )?;
    row(
        "vertex normals",
        format!(
            "area- and angle-weighted; they differ by at most {:.3} degrees",
            f.max_deviation_deg
        ),
    )?;
    Ok(())
}
