//! Per-portal values computed once for one shading point, on the stack for small sets.

/// Portals whose per-point values are kept on the stack; larger sets spill to the heap.
pub(crate) const INLINE_PORTALS: usize = 8;

/// One optional value per portal (`None` where the portal plays no part at the point).
#[derive(Clone, Debug)]
pub(crate) struct PerPortal<T> {
    len: usize,
    inline: [Option<T>; INLINE_PORTALS],
    spilled: Vec<Option<T>>,
}

impl<T: Copy> PerPortal<T> {
    /// `value(i)` for each of `len` portals.
    pub(crate) fn collect(len: usize, mut value: impl FnMut(usize) -> Option<T>) -> Self {
        let mut inline = [None; INLINE_PORTALS];
        let mut spilled = Vec::new();
        if len <= INLINE_PORTALS {
            for (index, slot) in inline.iter_mut().take(len).enumerate() {
                *slot = value(index);
            }
        } else {
            spilled = (0..len).map(value).collect();
        }
        Self { len, inline, spilled }
    }

    /// [`collect`](Self::collect) into `self`, in place: the values are large (a view of
    /// every portal), and a renderer refills them at every shading point.
    pub(crate) fn refill(&mut self, len: usize, mut value: impl FnMut(usize) -> Option<T>) {
        self.len = len;
        if len <= INLINE_PORTALS {
            for (index, slot) in self.inline.iter_mut().take(len).enumerate() {
                *slot = value(index);
            }
            self.spilled.clear();
        } else {
            self.spilled.clear();
            self.spilled.extend((0..len).map(value));
        }
    }

    /// The values, one per portal.
    pub(crate) fn as_slice(&self) -> &[Option<T>] {
        if self.len <= INLINE_PORTALS {
            &self.inline[..self.len]
        } else {
            &self.spilled
        }
    }
}
