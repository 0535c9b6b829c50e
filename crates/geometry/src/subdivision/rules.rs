//! The crease rules Loop and Catmull-Clark share (OpenSubdiv's uniform crease method).
//!
//! Every edge has a sharpness `s` (boundary edges are infinitely sharp). An edge point uses
//! the sharp rule (the midpoint) where `s ≥ 1`, the scheme's smooth rule where `s = 0`, and
//! `s · sharp + (1 − s) · smooth` between; both child edges get `s − 1`.
//!
//! A vertex's rule follows from its own (corner) sharpness and the number of its edges with
//! `s > 0`: a sharp vertex is a *corner* and stays put; otherwise no sharp edge or one (a
//! *dart*) is *smooth*, two make a *crease* (`3/4 p + 1/8 (a + b)`, `a` and `b` the vertices
//! across the two sharp edges), three or more a *corner*. When the rule at this level (from
//! the sharpness values) differs from the rule its child will have (from the values less
//! one), the vertex point blends the two: `w · parent + (1 − w) · child`, `w` the mean
//! sharpness of the edges (and vertex) whose sharpness falls to zero at this level.

/// Which rule moves a vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Rule {
    /// The scheme's smooth rule (no sharp edge, or a single one: a dart).
    Smooth,
    /// The crease rule along the two sharp edges to these vertices.
    Crease([u32; 2]),
    /// Stays put.
    Corner,
}

/// What the vertex rules need to know about a vertex's edges, gathered over all edges.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct VertexEdges {
    /// The number of edges at the vertex.
    pub valence: u32,
    /// Edges with sharpness > 0 and the first two vertices across them.
    pub sharp: u32,
    pub sharp_nb: [u32; 2],
    /// Edges with sharpness > 1 (sharp in the child), and the first two across them.
    pub child_sharp: u32,
    pub child_nb: [u32; 2],
    /// Sum and count of the sharpness of the edges whose sharpness is in (0, 1].
    pub fading_sum: f32,
    pub fading: u32,
}

impl VertexEdges {
    /// Adds an edge of sharpness `s` (infinite on a boundary) to the vertex across it.
    #[inline]
    pub fn add(&mut self, s: f32, other: u32) {
        self.valence += 1;
        if s > 0.0 {
            if (self.sharp as usize) < 2 {
                self.sharp_nb[self.sharp as usize] = other;
            }
            self.sharp += 1;
            if s > 1.0 {
                if (self.child_sharp as usize) < 2 {
                    self.child_nb[self.child_sharp as usize] = other;
                }
                self.child_sharp += 1;
            } else {
                self.fading_sum += s;
                self.fading += 1;
            }
        }
    }

    /// The rules at this level and at the child's, and the weight of this level's rule.
    pub fn rules(&self, corner: f32) -> (Rule, Rule, f64) {
        let rule = |corner: f32, count: u32, nb: [u32; 2]| {
            if corner > 0.0 {
                Rule::Corner
            } else {
                match count {
                    0 | 1 => Rule::Smooth,
                    2 => Rule::Crease(nb),
                    _ => Rule::Corner,
                }
            }
        };
        let parent = rule(corner, self.sharp, self.sharp_nb);
        let child = rule(corner - 1.0, self.child_sharp, self.child_nb);
        if parent == child || parent == Rule::Smooth {
            return (parent, parent, 1.0);
        }
        let (mut sum, mut count) = (f64::from(self.fading_sum), self.fading);
        if corner > 0.0 && corner <= 1.0 {
            sum += f64::from(corner);
            count += 1;
        }
        let w = if count == 0 {
            1.0
        } else {
            (sum / f64::from(count)).min(1.0)
        };
        (parent, child, w)
    }
}

/// The new position of vertex data `p` (stride `d`) under `rule`, into `out`; `smooth`
/// writes the scheme's smooth rule.
#[inline]
pub(crate) fn apply_rule(
    rule: Rule,
    p: &[f64],
    data: &[f64],
    out: &mut [f64],
    smooth: &dyn Fn(&mut [f64]),
) {
    let d = p.len();
    match rule {
        Rule::Corner => out.copy_from_slice(p),
        Rule::Crease([a, b]) => {
            let (a, b) = (&data[a as usize * d..][..d], &data[b as usize * d..][..d]);
            for j in 0..d {
                out[j] = 0.75 * p[j] + 0.125 * (a[j] + b[j]);
            }
        }
        Rule::Smooth => smooth(out),
    }
}

/// The vertex point of vertex `v` (data stride `d`): the rules from `edges` and the
/// vertex's corner sharpness, blended where they change at this level.
#[inline]
pub(crate) fn vertex_point(
    v: usize,
    edges: &VertexEdges,
    corner: f32,
    data: &[f64],
    out: &mut [f64],
    smooth: &dyn Fn(&mut [f64]),
) {
    let d = out.len();
    let p = &data[v * d..][..d];
    let (parent, child, w) = edges.rules(corner);
    apply_rule(parent, p, data, out, smooth);
    if parent != child && w < 1.0 {
        let mut c = [0f64; super::MAX_STRIDE];
        let c = &mut c[..d];
        apply_rule(child, p, data, c, smooth);
        for j in 0..d {
            out[j] = w * out[j] + (1.0 - w) * c[j];
        }
    }
}

/// The sharpness of a child edge or vertex: one less, at least 0 (infinity stays).
#[inline]
pub(crate) fn child_sharpness(s: f32) -> f32 {
    (s - 1.0).max(0.0)
}
