//! Catmull-Clark subdivision (Catmull and Clark 1978), one level, for any polygon mesh.
//!
//! A face point at each face's centroid; the point on an interior edge is the mean of its two
//! ends and its two faces' points; an old vertex of valence n moves to
//! (Q + 2R + (n − 3)·S)/n, Q the mean of its faces' points, R the mean of its edges'
//! midpoints, S its position. Each corner of an n-gon becomes a quad (corner, next edge
//! point, face point, previous edge point), wound as the face. Sharp edges, boundaries and
//! corners follow the shared crease rules (see `rules.rs`).

use rayon::prelude::*;

use super::attributes;
use super::rules::{self, VertexEdges};
use super::topology::Topology;
use super::Level;

/// One level of Catmull-Clark subdivision.
pub(super) fn step(level: &Level, topo: &Topology, sharpness: &[f32]) -> Level {
    let d = level.layout.stride;
    let nv = level.num_vertices();
    let ne = topo.num_edges();
    let nf = level.num_faces();
    let nc = level.corners.len();
    let data = &level.data;
    let corners = &level.corners;
    let starts = &level.face_starts;
    let row = |v: u32| &data[v as usize * d..][..d];

    let mut face_of = vec![0u32; nc];
    for f in 0..nf {
        face_of[starts[f] as usize..starts[f + 1] as usize].fill(f as u32);
    }

    let mut out = vec![0f64; (nv + ne + nf) * d];
    let (vertex_out, rest) = out.split_at_mut(nv * d);
    let (edge_out, face_out) = rest.split_at_mut(ne * d);

    // Face points: centroids.
    face_out.par_chunks_mut(d).enumerate().for_each(|(f, o)| {
        let (s, e) = (starts[f] as usize, starts[f + 1] as usize);
        o.fill(0.0);
        for &v in &corners[s..e] {
            for (o, x) in o.iter_mut().zip(row(v)) {
                *o += x;
            }
        }
        let inv = 1.0 / (e - s) as f64;
        for o in o.iter_mut() {
            *o *= inv;
        }
    });
    let face_out: &[f64] = face_out;
    let face_point = |f: u32| &face_out[f as usize * d..][..d];

    // Edge points.
    edge_out.par_chunks_mut(d).enumerate().for_each(|(e, o)| {
        let [h0, h1] = topo.edge_he[e];
        let [a, b] = topo.edges[e];
        let (pa, pb) = (row(a), row(b));
        let s = sharpness[e];
        for j in 0..d {
            o[j] = 0.5 * (pa[j] + pb[j]);
        }
        if s < 1.0 {
            let (f0, f1) = (
                face_point(face_of[h0 as usize]),
                face_point(face_of[h1 as usize]),
            );
            let w = f64::from(s);
            for j in 0..d {
                let smooth = 0.25 * (pa[j] + pb[j] + f0[j] + f1[j]);
                o[j] = w * o[j] + (1.0 - w) * smooth;
            }
        }
    });

    // Vertex points: sums of the neighbours and of the faces' points.
    let ve: Vec<VertexEdges> = level.vertex_edges(topo, sharpness);
    let sums = level.neighbour_sums(topo);
    let mut face_sums = vec![0f64; nv * d];
    let mut face_count = vec![0u32; nv];
    for (c, &v) in corners.iter().enumerate() {
        let fp = face_point(face_of[c]);
        let v = v as usize;
        face_count[v] += 1;
        for j in 0..d {
            face_sums[v * d + j] += fp[j];
        }
    }
    vertex_out.par_chunks_mut(d).enumerate().for_each(|(v, o)| {
        let n = ve[v].valence;
        let smooth = |o: &mut [f64]| {
            let p = &data[v * d..][..d];
            // The smooth rule holds where the faces close a fan (as many faces as edges);
            // anywhere else the crease rules have already made the vertex a crease or corner.
            if n < 2 || face_count[v] != n {
                o.copy_from_slice(p);
                return;
            }
            let nf = f64::from(n);
            let (keep, w) = ((nf - 2.0) / nf, 1.0 / (nf * nf));
            let (s, fs) = (&sums[v * d..][..d], &face_sums[v * d..][..d]);
            for j in 0..d {
                o[j] = keep * p[j] + w * (s[j] + fs[j]);
            }
        };
        rules::vertex_point(v, &ve[v], level.corner_sharpness(v), data, o, &smooth);
    });

    // Faces: one quad per corner.
    let mut faces = vec![0u32; 4 * nc];
    let (e0, f0) = (nv as u32, (nv + ne) as u32);
    faces.par_chunks_mut(4).enumerate().for_each(|(c, o)| {
        let f = face_of[c];
        let s = starts[f as usize] as usize;
        let e = starts[f as usize + 1] as usize;
        let prev = if c == s { e - 1 } else { c - 1 };
        o.copy_from_slice(&[
            corners[c],
            e0 + topo.he_edge[c],
            f0 + f,
            e0 + topo.he_edge[prev],
        ]);
    });
    let (creases, corner, pinned) = level.child_tags(topo, sharpness, nv + ne + nf);
    Level {
        layout: level.layout,
        data: out,
        face_starts: (0..=nc as u32).map(|f| 4 * f).collect(),
        corners: faces,
        creases,
        corner,
        pinned,
        uvs: level
            .uvs
            .as_ref()
            .map(|a| attributes::catmull_clark_step(a, topo, starts)),
        normals: level
            .normals
            .as_ref()
            .map(|a| attributes::catmull_clark_step(a, topo, starts)),
    }
}
