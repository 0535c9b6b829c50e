//! The fixed-capacity traversal stack: no allocation and no initialization per ray (a
//! zero-filled array of a few hundred entries costs more than a short traversal).

use std::mem::MaybeUninit;

/// A stack of at most `N` copies of `T`. Traversals size `N` from the depth bound of their
/// builder, so `push` never exceeds it; if it ever did, the index check would panic rather
/// than write out of bounds.
pub(crate) struct Stack<T: Copy, const N: usize> {
    items: [MaybeUninit<T>; N],
    len: usize,
}

impl<T: Copy, const N: usize> Stack<T, N> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Self {
            items: [const { MaybeUninit::uninit() }; N],
            len: 0,
        }
    }

    #[inline(always)]
    pub(crate) fn push(&mut self, v: T) {
        self.items[self.len].write(v);
        self.len += 1;
    }

    #[inline(always)]
    pub(crate) fn pop(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: `push` wrote every slot below `len` before `len` grew past it, and `pop`
        // only reads slots below the old `len`.
        Some(unsafe { self.items[self.len].assume_init() })
    }
}

#[cfg(test)]
mod tests {
    use super::Stack;

    #[test]
    fn last_in_first_out() {
        let mut s: Stack<(u32, f32), 4> = Stack::new();
        assert_eq!(s.pop(), None);
        s.push((1, 1.0));
        s.push((2, 2.0));
        assert_eq!(s.pop(), Some((2, 2.0)));
        s.push((3, 3.0));
        assert_eq!(s.pop(), Some((3, 3.0)));
        assert_eq!(s.pop(), Some((1, 1.0)));
        assert_eq!(s.pop(), None);
    }

    #[test]
    #[should_panic(expected = "index out of bounds")]
    fn overflow_panics_instead_of_writing_out_of_bounds() {
        let mut s: Stack<u32, 2> = Stack::new();
        for i in 0..3 {
            s.push(i);
        }
    }
}
