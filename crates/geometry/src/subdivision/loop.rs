//! Loop subdivision (Loop 1987; Warren's weights by default), one level.
//!
//! Each triangle (v0, v1, v2), with edge points m0 on v0v1, m1 on v1v2 and m2 on v2v0,
//! becomes (v0, m0, m2), (v1, m1, m0), (v2, m2, m1) and (m0, m1, m2), wound as the
//! triangle. The point on an interior edge AB whose opposite vertices are C and D is
//! 3/8·(A + B) + 1/8·(C + D); an old vertex of valence n moves to (1 − n·β)·p + β·Σ
//! neighbours. Sharp edges, boundaries and corners follow the shared crease rules (see
//! `rules.rs`).

use rayon::prelude::*;

use super::attributes;
use super::rules::{self, VertexEdges};
use super::topology::Topology;
use super::{Level, LoopWeights};
use crate::mesh::NO_INDEX;

/// β for a vertex of valence `n` (> 0).
#[inline]
pub(super) fn beta(weights: LoopWeights, n: u32) -> f64 {
    let nf = f64::from(n);
    match weights {
        LoopWeights::Warren => {
            if n == 3 {
                3.0 / 16.0
            } else {
                3.0 / (8.0 * nf)
            }
        }
        LoopWeights::Loop => {
            let c = 0.375 + 0.25 * (2.0 * std::f64::consts::PI / nf).cos();
            (0.625 - c * c) / nf
        }
    }
}

/// One level of Loop subdivision of a triangle mesh; with `child_topology`, also the
/// child's edges and their sharpness (derived from the parent's, without a search).
pub(super) fn step(
    level: &Level,
    topo: &Topology,
    sharpness: &[f32],
    weights: LoopWeights,
    child_topology: bool,
) -> (Level, Option<(Topology, Vec<f32>)>) {
    let d = level.layout.stride;
    let nv = level.num_vertices();
    let ne = topo.num_edges();
    let nf = level.num_faces();
    let data = &level.data;
    let corners = &level.corners;
    let row = |v: u32| &data[v as usize * d..][..d];

    let mut out = vec![0f64; (nv + ne) * d];
    let (vertex_out, edge_out) = out.split_at_mut(nv * d);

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
            // The corner before `h` in its triangle holds the opposite vertex.
            let opposite = |h: u32| {
                let h = h as usize;
                corners[h - h % 3 + (h + 2) % 3]
            };
            let (pc, pd) = (row(opposite(h0)), row(opposite(h1)));
            let w = f64::from(s);
            for j in 0..d {
                let smooth = 0.375 * (pa[j] + pb[j]) + 0.125 * (pc[j] + pd[j]);
                o[j] = w * o[j] + (1.0 - w) * smooth;
            }
        }
    });

    // Vertex points.
    let ve: Vec<VertexEdges> = level.vertex_edges(topo, sharpness);
    let sums = level.neighbour_sums(topo);
    vertex_out.par_chunks_mut(d).enumerate().for_each(|(v, o)| {
        let n = ve[v].valence;
        let smooth = |o: &mut [f64]| {
            let p = &data[v * d..][..d];
            if n == 0 {
                o.copy_from_slice(p);
                return;
            }
            let b = beta(weights, n);
            let keep = 1.0 - f64::from(n) * b;
            let s = &sums[v * d..][..d];
            for j in 0..d {
                o[j] = keep * p[j] + b * s[j];
            }
        };
        rules::vertex_point(v, &ve[v], level.corner_sharpness(v), data, o, &smooth);
    });

    // Faces.
    let mut faces = vec![0u32; 12 * nf];
    let m0 = nv as u32;
    faces.par_chunks_mut(12).enumerate().for_each(|(f, o)| {
        let v = [corners[3 * f], corners[3 * f + 1], corners[3 * f + 2]];
        let m = [0, 1, 2].map(|k| m0 + topo.he_edge[3 * f + k]);
        o.copy_from_slice(&[
            v[0], m[0], m[2], v[1], m[1], m[0], v[2], m[2], m[1], m[0], m[1], m[2],
        ]);
    });
    let (creases, corner, pinned) = level.child_tags(topo, sharpness, nv + ne);
    let child = child_topology.then(|| refine_topology(topo, corners, sharpness, nv));
    let level = Level {
        layout: level.layout,
        data: out,
        face_starts: (0..=4 * nf as u32).map(|f| 3 * f).collect(),
        corners: faces,
        creases,
        corner,
        pinned,
        uvs: level.uvs.as_ref().map(|a| attributes::loop_step(a, topo)),
        normals: level
            .normals
            .as_ref()
            .map(|a| attributes::loop_step(a, topo)),
    };
    (level, child)
}

/// The edges of the child of a triangle mesh with edges `topo`, and their sharpness, as
/// [`step`] numbers its vertices and faces: straight from the parent's, in parallel.
///
/// Parent edge `e` (vertices a, b) splits into child edges `2e` (a to its edge point m) and
/// `2e + 1` (m to b); the three edges inside parent face `f`, between its edge points, are
/// `2E + 3f + k`, `k` for the one inside corner triangle `k`. Child half-edges are corners of
/// the child faces: triangle `4f + k` is (v_k, m_k, m_(k−1)), `4f + 3` is (m_0, m_1, m_2).
fn refine_topology(
    topo: &Topology,
    corners: &[u32],
    sharpness: &[f32],
    nv: usize,
) -> (Topology, Vec<f32>) {
    let ne = topo.num_edges();
    let nf = corners.len() / 3;
    let (nv, ne32) = (nv as u32, ne as u32);
    // The child edge on vertex v's side of parent edge e.
    let side = |e: u32, v: u32| 2 * e + u32::from(topo.edges[e as usize][0] != v);
    let mut he_edge = vec![0u32; 12 * nf];
    he_edge.par_chunks_mut(12).enumerate().for_each(|(f, o)| {
        let v = [corners[3 * f], corners[3 * f + 1], corners[3 * f + 2]];
        let e = [
            topo.he_edge[3 * f],
            topo.he_edge[3 * f + 1],
            topo.he_edge[3 * f + 2],
        ];
        let inner = 2 * ne32 + 3 * f as u32;
        for k in 0..3 {
            let prev = (k + 2) % 3;
            o[3 * k] = side(e[k], v[k]);
            o[3 * k + 1] = inner + k as u32;
            o[3 * k + 2] = side(e[prev], v[k]);
            // Centre triangle: its edge j is the inner edge of corner triangle j + 1.
            o[9 + k] = inner + ((k + 1) % 3) as u32;
        }
    });
    let child_edges = 2 * ne + 3 * nf;
    let mut edges = vec![[0u32; 2]; child_edges];
    let mut edge_he = vec![[0u32; 2]; child_edges];
    let mut child_sharpness = vec![0f32; child_edges];
    let (split_edges, inner_edges) = edges.split_at_mut(2 * ne);
    let (split_he, inner_he) = edge_he.split_at_mut(2 * ne);
    // Child half-edges of parent half-edge h = 3f + k (v_k to v_(k+1)): v_k to m_k is corner
    // 0 of triangle 4f + k; m_k to v_(k+1) is corner 2 of triangle 4f + k + 1.
    let from_start = |h: u32| 3 * (4 * (h / 3) + h % 3);
    let to_end = |h: u32| 3 * (4 * (h / 3) + (h % 3 + 1) % 3) + 2;
    split_edges
        .par_chunks_mut(2)
        .zip(split_he.par_chunks_mut(2))
        .zip(child_sharpness[..2 * ne].par_chunks_mut(2))
        .enumerate()
        .for_each(|(e, ((ed, he), sh))| {
            let [a, b] = topo.edges[e];
            let [h0, h1] = topo.edge_he[e];
            let m = nv + e as u32;
            ed[0] = [a, m];
            ed[1] = [m, b];
            he[0] = [from_start(h0), NO_INDEX];
            he[1] = [to_end(h0), NO_INDEX];
            if h1 != NO_INDEX {
                if corners[h1 as usize] == b {
                    he[0][1] = to_end(h1);
                    he[1][1] = from_start(h1);
                } else {
                    // The faces disagree in orientation: h1 also runs from a to b.
                    he[0][1] = from_start(h1);
                    he[1][1] = to_end(h1);
                }
            }
            let s = if h1 == NO_INDEX {
                f32::INFINITY
            } else {
                rules::child_sharpness(sharpness[e])
            };
            sh.fill(s);
        });
    inner_edges
        .par_chunks_mut(3)
        .zip(inner_he.par_chunks_mut(3))
        .enumerate()
        .for_each(|(f, (ed, he))| {
            let m = [0, 1, 2].map(|k| nv + topo.he_edge[3 * f + k]);
            let f = f as u32;
            for k in 0..3 {
                ed[k] = [m[k], m[(k + 2) % 3]];
                he[k] = [
                    3 * (4 * f + k as u32) + 1,
                    3 * (4 * f + 3) + ((k + 2) % 3) as u32,
                ];
            }
        });
    let next = (0..12 * nf as u32)
        .into_par_iter()
        .map(|h| h - h % 3 + (h + 1) % 3)
        .collect();
    (
        Topology::from_parts(next, he_edge, edges, edge_he),
        child_sharpness,
    )
}
