//! The four-lane slab test of a wide node: SSE on x86-64 (always available there), plain
//! lane loops elsewhere. Both compute the same thing as [`crate::slab::SlabRay::intersect`]
//! for four boxes: inclusive, with a conservative exit, and NaN distances ignored.

use crate::slab::{exit_scale, SlabRay};

/// Per-ray constants for the four-lane test.
#[derive(Clone, Copy, Debug)]
pub(super) struct LaneRay {
    origin: [f32; 3],
    inv: [f32; 3],
    /// Row of the node's bounds holding each axis' near plane, and far plane.
    near_row: [usize; 3],
    far_row: [usize; 3],
    scale: f32,
}

impl LaneRay {
    pub(super) fn new(slab: &SlabRay) -> Self {
        Self {
            origin: slab.origin,
            inv: slab.inv,
            near_row: [slab.neg[0], 2 + slab.neg[1], 4 + slab.neg[2]],
            far_row: [1 - slab.neg[0], 3 - slab.neg[1], 5 - slab.neg[2]],
            scale: exit_scale(),
        }
    }

    /// Entry distances of the four boxes and the mask of lanes hit within
    /// `[t_min, t_max]` (bit `l` for lane `l`).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(super) fn test(&self, b: &[[f32; 4]; 6], t_min: f32, t_max: f32) -> ([f32; 4], u32) {
        use std::arch::x86_64::*;
        // SAFETY: SSE and SSE2 are part of the x86-64 baseline, so every intrinsic here is
        // available on any x86-64 CPU; the loads read the four initialized `f32`s of a
        // `[f32; 4]` and the store writes four into `out`, both unaligned (no alignment
        // requirement).
        unsafe {
            let mut tn = _mm_set1_ps(t_min);
            let mut tf = _mm_set1_ps(t_max);
            let scale = _mm_set1_ps(self.scale);
            let inv_scale = _mm_set1_ps(1.0 / self.scale);
            for axis in 0..3 {
                let o = _mm_set1_ps(self.origin[axis]);
                let inv = _mm_set1_ps(self.inv[axis]);
                let near_b = _mm_loadu_ps(b[self.near_row[axis]].as_ptr());
                let far_b = _mm_loadu_ps(b[self.far_row[axis]].as_ptr());
                let near = _mm_mul_ps(_mm_sub_ps(near_b, o), inv);
                let tx = _mm_mul_ps(_mm_sub_ps(far_b, o), inv);
                // Widen the exit away from zero on either side (see `slab::widen_exit`).
                let far = _mm_max_ps(_mm_mul_ps(tx, scale), _mm_mul_ps(tx, inv_scale));
                // maxps/minps return the second operand when either is NaN: a NaN distance
                // leaves the running bound as it was.
                tn = _mm_max_ps(near, tn);
                tf = _mm_min_ps(far, tf);
            }
            let mask = _mm_movemask_ps(_mm_cmple_ps(tn, tf)) as u32;
            let mut out = [0f32; 4];
            _mm_storeu_ps(out.as_mut_ptr(), tn);
            (out, mask)
        }
    }

    /// Entry distances of the four boxes and the mask of lanes hit within
    /// `[t_min, t_max]` (bit `l` for lane `l`).
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    pub(super) fn test(&self, b: &[[f32; 4]; 6], t_min: f32, t_max: f32) -> ([f32; 4], u32) {
        let mut tn = [t_min; 4];
        let mut mask = 0;
        for l in 0..4 {
            let mut n = t_min;
            let mut f = t_max;
            for axis in 0..3 {
                let near = (b[self.near_row[axis]][l] - self.origin[axis]) * self.inv[axis];
                let far = crate::slab::widen_exit(
                    (b[self.far_row[axis]][l] - self.origin[axis]) * self.inv[axis],
                    self.scale,
                );
                n = if near > n { near } else { n };
                f = if far < f { far } else { f };
            }
            tn[l] = n;
            if n <= f {
                mask |= 1 << l;
            }
        }
        (tn, mask)
    }
}
