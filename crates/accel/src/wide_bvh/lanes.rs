//! The slab test of a wide node's 4 or 8 boxes: SSE on x86-64 (always available there),
//! AVX where the CPU has it, plain lane loops elsewhere. All compute the same thing as
//! [`crate::slab::SlabRay::intersect`] for each box: inclusive, with a conservative exit,
//! and NaN distances ignored.

use crate::slab::{exit_scale, SlabRay};

/// Per-ray constants for the lane tests.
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

    /// Entry distances of the `W` (a multiple of 4) boxes and the mask of lanes hit
    /// within `[t_min, t_max]` (bit `l` for lane `l`).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(super) fn test<const W: usize>(
        &self,
        b: &[[f32; W]; 6],
        t_min: f32,
        t_max: f32,
    ) -> ([f32; W], u32) {
        use std::arch::x86_64::*;
        let mut out = [0f32; W];
        let mut mask = 0;
        // SAFETY: SSE and SSE2 are part of the x86-64 baseline, so every intrinsic here is
        // available on any x86-64 CPU; with `W` a multiple of 4 (checked at compile time),
        // each load reads four initialized `f32`s at `4 c .. 4 c + 4` of a `[f32; W]` and
        // each store writes four into `out` there, unaligned (no alignment requirement).
        unsafe {
            const { assert!(W % 4 == 0) };
            let scale = _mm_set1_ps(self.scale);
            let inv_scale = _mm_set1_ps(1.0 / self.scale);
            for c in 0..W / 4 {
                let mut tn = _mm_set1_ps(t_min);
                let mut tf = _mm_set1_ps(t_max);
                for axis in 0..3 {
                    let o = _mm_set1_ps(self.origin[axis]);
                    let inv = _mm_set1_ps(self.inv[axis]);
                    let near_b = _mm_loadu_ps(b[self.near_row[axis]].as_ptr().add(4 * c));
                    let far_b = _mm_loadu_ps(b[self.far_row[axis]].as_ptr().add(4 * c));
                    let near = _mm_mul_ps(_mm_sub_ps(near_b, o), inv);
                    let tx = _mm_mul_ps(_mm_sub_ps(far_b, o), inv);
                    // Widen the exit away from zero on either side (see `slab::widen_exit`).
                    let far = _mm_max_ps(_mm_mul_ps(tx, scale), _mm_mul_ps(tx, inv_scale));
                    // maxps/minps return the second operand when either is NaN: a NaN
                    // distance leaves the running bound as it was.
                    tn = _mm_max_ps(near, tn);
                    tf = _mm_min_ps(far, tf);
                }
                mask |= (_mm_movemask_ps(_mm_cmple_ps(tn, tf)) as u32) << (4 * c);
                _mm_storeu_ps(out.as_mut_ptr().add(4 * c), tn);
            }
        }
        (out, mask)
    }

    /// [`Self::test`] with 256-bit AVX registers, eight lanes per instruction; for a `W`
    /// that is not a multiple of 8, [`Self::test`] itself.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline]
    pub(super) unsafe fn test_avx<const W: usize>(
        &self,
        b: &[[f32; W]; 6],
        t_min: f32,
        t_max: f32,
    ) -> ([f32; W], u32) {
        use std::arch::x86_64::*;
        if W % 8 != 0 {
            return self.test(b, t_min, t_max);
        }
        let mut out = [0f32; W];
        let mut mask = 0;
        // SAFETY: the caller guarantees AVX; with `W` a multiple of 8, each load reads eight
        // initialized `f32`s at `8 c .. 8 c + 8` of a `[f32; W]` and each store writes eight
        // into `out` there, unaligned (no alignment requirement).
        unsafe {
            let scale = _mm256_set1_ps(self.scale);
            let inv_scale = _mm256_set1_ps(1.0 / self.scale);
            for c in 0..W / 8 {
                let mut tn = _mm256_set1_ps(t_min);
                let mut tf = _mm256_set1_ps(t_max);
                for axis in 0..3 {
                    let o = _mm256_set1_ps(self.origin[axis]);
                    let inv = _mm256_set1_ps(self.inv[axis]);
                    let near_b = _mm256_loadu_ps(b[self.near_row[axis]].as_ptr().add(8 * c));
                    let far_b = _mm256_loadu_ps(b[self.far_row[axis]].as_ptr().add(8 * c));
                    let near = _mm256_mul_ps(_mm256_sub_ps(near_b, o), inv);
                    let tx = _mm256_mul_ps(_mm256_sub_ps(far_b, o), inv);
                    let far = _mm256_max_ps(_mm256_mul_ps(tx, scale), _mm256_mul_ps(tx, inv_scale));
                    // As in the SSE form, max/min return the second operand on a NaN.
                    tn = _mm256_max_ps(near, tn);
                    tf = _mm256_min_ps(far, tf);
                }
                let hit = _mm256_cmp_ps::<_CMP_LE_OQ>(tn, tf);
                mask |= (_mm256_movemask_ps(hit) as u32) << (8 * c);
                _mm256_storeu_ps(out.as_mut_ptr().add(8 * c), tn);
            }
        }
        (out, mask)
    }

    /// Entry distances of the `W` boxes and the mask of lanes hit within `[t_min, t_max]`
    /// (bit `l` for lane `l`).
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    pub(super) fn test<const W: usize>(
        &self,
        b: &[[f32; W]; 6],
        t_min: f32,
        t_max: f32,
    ) -> ([f32; W], u32) {
        let mut tn = [t_min; W];
        let mut mask = 0;
        for l in 0..W {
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
