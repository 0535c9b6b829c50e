//! Per-corner attributes (OBJ's `vt` and `vn` with their own indices) through subdivision.
//!
//! They are interpolated linearly within each face: an old corner keeps its value, an edge
//! point gets the mean of the values at the edge's two corners in that face, a face point
//! (Catmull-Clark) the mean of the face's corner values. The two faces of an edge share its
//! new value when they share the values at its ends, and each gets its own where they do not:
//! so uv seams stay seams, exactly where they were, and nothing is dropped. A corner without
//! a value ([`NO_INDEX`]) makes the new values that depend on it absent too.

use super::topology::Topology;
use crate::mesh::{idx, NO_INDEX};

/// A per-corner attribute: values and one index per corner.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CornerAttribute<T> {
    pub values: Vec<T>,
    pub indices: Vec<u32>,
}

/// How to combine values: the mean of a list.
pub(crate) trait Mean: Copy {
    fn mean(values: &[Self]) -> Self;
}

impl Mean for luxel_math::Point2 {
    fn mean(v: &[Self]) -> Self {
        let n = v.len() as f64;
        let (x, y) = v.iter().fold((0f64, 0f64), |(x, y), p| {
            (x + f64::from(p.x), y + f64::from(p.y))
        });
        Self::new((x / n) as f32, (y / n) as f32)
    }
}

impl Mean for luxel_math::Normal3 {
    /// The normalized mean (the plain mean where it is zero).
    fn mean(v: &[Self]) -> Self {
        let (mut x, mut y, mut z) = (0f64, 0f64, 0f64);
        for n in v {
            x += f64::from(n.x);
            y += f64::from(n.y);
            z += f64::from(n.z);
        }
        let len = (x * x + y * y + z * z).sqrt();
        let s = if len > 0.0 { 1.0 / len } else { 0.0 };
        Self::new((x * s) as f32, (y * s) as f32, (z * s) as f32)
    }
}

/// The value index of the new point on each half-edge, in its face: one new value per edge
/// where both faces agree on the values at its ends, one per side where they do not.
fn edge_values<T: Mean>(a: &CornerAttribute<T>, topo: &Topology, values: &mut Vec<T>) -> Vec<u32> {
    let mut side = vec![NO_INDEX; a.indices.len()];
    let at = |h: u32| a.indices[h as usize];
    let push = |values: &mut Vec<T>, i: u32, j: u32| {
        if i == NO_INDEX || j == NO_INDEX {
            NO_INDEX
        } else {
            let m = idx(values.len());
            values.push(T::mean(&[values[i as usize], values[j as usize]]));
            m
        }
    };
    for &[h0, h1] in &topo.edge_he {
        let (i0, j0) = (at(h0), at(topo.next[h0 as usize]));
        let k0 = push(values, i0, j0);
        side[h0 as usize] = k0;
        if h1 != NO_INDEX {
            let (i1, j1) = (at(h1), at(topo.next[h1 as usize]));
            side[h1 as usize] = if (i1, j1) == (j0, i0) || (i1, j1) == (i0, j0) {
                k0
            } else {
                push(values, i1, j1)
            };
        }
    }
    side
}

/// The attribute after one Loop step (child faces as `loop_faces` makes them).
pub(crate) fn loop_step<T: Mean>(a: &CornerAttribute<T>, topo: &Topology) -> CornerAttribute<T> {
    let mut values = a.values.clone();
    let side = edge_values(a, topo, &mut values);
    let mut indices = Vec::with_capacity(4 * a.indices.len());
    for f in 0..a.indices.len() / 3 {
        let u = [a.indices[3 * f], a.indices[3 * f + 1], a.indices[3 * f + 2]];
        let s = [side[3 * f], side[3 * f + 1], side[3 * f + 2]];
        indices.extend_from_slice(&[u[0], s[0], s[2], u[1], s[1], s[0], u[2], s[2], s[1]]);
        indices.extend_from_slice(&s);
    }
    CornerAttribute { values, indices }
}

/// The attribute after one Catmull-Clark step (child quads as `catmull_clark` makes them).
pub(crate) fn catmull_clark_step<T: Mean>(
    a: &CornerAttribute<T>,
    topo: &Topology,
    face_starts: &[u32],
) -> CornerAttribute<T> {
    let mut values = a.values.clone();
    let side = edge_values(a, topo, &mut values);
    let mut indices = Vec::with_capacity(4 * a.indices.len());
    let mut corner_values = Vec::new();
    for w in face_starts.windows(2) {
        let (s, e) = (w[0] as usize, w[1] as usize);
        let ids = &a.indices[s..e];
        let centre = if ids.contains(&NO_INDEX) {
            NO_INDEX
        } else {
            corner_values.clear();
            corner_values.extend(ids.iter().map(|&i| values[i as usize]));
            let m = idx(values.len());
            values.push(T::mean(&corner_values));
            m
        };
        let n = e - s;
        for k in 0..n {
            let prev = if k == 0 { n - 1 } else { k - 1 };
            indices.extend_from_slice(&[ids[k], side[s + k], centre, side[s + prev]]);
        }
    }
    CornerAttribute { values, indices }
}
