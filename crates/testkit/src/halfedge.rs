//! The invariants of a [`HalfEdgeMesh`], checked from its public queries only: the one copy
//! of the checker that the geometry unit tests, the corpus tests and the property tests share.

use luxel_geometry::{HalfEdgeMesh, PolyMesh};

/// Checks every invariant listed in the `luxel_geometry::halfedge` module docs, and that the
/// half-edge mesh has the faces of `source` (same vertices, in the same order, from the same
/// first corner). Returns the first broken invariant, naming the half-edge, face or vertex.
///
/// # Errors
/// A message for the first invariant that does not hold.
pub fn check_half_edge_mesh(m: &HalfEdgeMesh, source: &PolyMesh) -> Result<(), String> {
    let nh = u32::try_from(m.num_half_edges()).map_err(|e| e.to_string())?;
    let fail = |what: String| Err(what);
    for h in 0..nh {
        if m.next(m.prev(h)) != h || m.prev(m.next(h)) != h {
            return fail(format!("half-edge {h}: next and prev are not inverse"));
        }
        if m.twin(m.twin(h)) != h || m.twin(h) == h {
            return fail(format!(
                "half-edge {h}: twin is not an involution without fixed point"
            ));
        }
        if m.origin(m.twin(h)) != m.dest(h) {
            return fail(format!(
                "half-edge {h}: its twin does not start where it ends"
            ));
        }
        if m.face(m.next(h)) != m.face(h) {
            return fail(format!("half-edge {h}: next lies in another face"));
        }
        if m.is_boundary_half_edge(h) && m.face(m.twin(h)).is_none() {
            return fail(format!("boundary half-edge {h} has a boundary twin"));
        }
    }
    if m.num_faces() != source.num_faces() {
        return fail(format!(
            "{} faces, the source has {}",
            m.num_faces(),
            source.num_faces()
        ));
    }
    for f in 0..source.num_faces() {
        let fu = u32::try_from(f).map_err(|e| e.to_string())?;
        let verts: Vec<u32> = m.face_vertices(fu).collect();
        if verts != source.face(f) {
            return fail(format!(
                "face {f}: vertices {verts:?}, the source has {:?}",
                source.face(f)
            ));
        }
        if m.face_half_edges(fu).any(|h| m.face(h) != Some(fu)) {
            return fail(format!(
                "face {f}: a half-edge of its cycle names another face"
            ));
        }
    }
    // Boundary half-edges form closed loops under next: every one is reached from a loop
    // start, and loops visit only boundary half-edges.
    let mut outgoing = vec![0usize; m.num_vertices()];
    for h in 0..nh {
        outgoing[m.origin(h) as usize] += 1;
    }
    for (v, &count) in outgoing.iter().enumerate() {
        let vu = u32::try_from(v).map_err(|e| e.to_string())?;
        let ring: Vec<u32> = m.vertex_outgoing(vu).collect();
        if ring.len() != count {
            return fail(format!(
                "vertex {v}: rotating around it visits {} of its {} outgoing half-edges (more \
                 than one fan?)",
                ring.len(),
                count
            ));
        }
        if ring.iter().any(|&h| m.origin(h) != vu) {
            return fail(format!(
                "vertex {v}: its ring holds a half-edge starting elsewhere"
            ));
        }
        match m.vertex_half_edge(vu) {
            None if count > 0 => {
                return fail(format!("vertex {v} has half-edges but no vertex half-edge"));
            }
            Some(h) if m.origin(h) != vu => {
                return fail(format!("vertex {v}: its half-edge {h} starts elsewhere"));
            }
            _ => {}
        }
        let on_boundary = ring.iter().any(|&h| m.is_boundary_half_edge(h));
        if on_boundary != m.is_boundary_vertex(vu) {
            return fail(format!(
                "vertex {v}: is_boundary_vertex says {}, its ring says {on_boundary}",
                m.is_boundary_vertex(vu)
            ));
        }
        if on_boundary && ring.last().is_some_and(|&h| !m.is_boundary_half_edge(h)) {
            return fail(format!(
                "boundary vertex {v}: its ring does not end with the boundary half-edge"
            ));
        }
    }
    Ok(())
}
