//! The output arrays of a build: rows written in parallel at disjoint positions, and the
//! enlarged rows (their own, larger supports) spliced in after the loop, in place.

use crate::neighbours::splice_in_place;
use crate::sparse::SparsityPattern;
use std::sync::Arc;

/// A raw pointer to an array that parallel workers fill at disjoint positions.
#[derive(Clone, Copy)]
pub(crate) struct Disjoint<T>(pub(crate) *mut T);

// SAFETY: the pointer is only dereferenced through `range`, whose callers guarantee that no
// two threads touch the same elements.
unsafe impl<T: Send> Send for Disjoint<T> {}
unsafe impl<T: Send> Sync for Disjoint<T> {}

impl<T> Disjoint<T> {
    /// The elements `r` of the array as a mutable slice.
    ///
    /// # Safety
    /// `r` lies within the array, the array outlives the slice, and no other reference to these
    /// elements exists while the slice lives.
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn range(&self, r: std::ops::Range<usize>) -> &mut [T] {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts_mut(self.0.add(r.start), r.len()) }
    }
}
/// An enlarged row: its index, columns and the weights of every output, output after output.
pub(crate) type OwnRow = (usize, Vec<usize>, Vec<f64>);

/// The pattern and weights of a build with its enlarged rows spliced in, in place where the
/// pattern is not shared (a support built by the build) and the rows only grow.
pub(crate) fn merge(
    base: Arc<SparsityPattern>,
    mut values: Vec<Vec<f64>>,
    own_rows: Vec<OwnRow>,
) -> (Arc<SparsityPattern>, Vec<Vec<f64>>) {
    if own_rows.is_empty() {
        return (base, values);
    }
    let base = Arc::try_unwrap(base).unwrap_or_else(|shared| (*shared).clone());
    let (nrows, ncols, mut row_ptr, mut col_idx) = base.into_parts();
    let replaced: Vec<(usize, usize)> = own_rows.iter().map(|(i, c, _)| (*i, c.len())).collect();
    let old_ptr = row_ptr.clone();
    splice_in_place(&mut row_ptr, &mut [&mut col_idx], &replaced, |k, _, dst| {
        dst.copy_from_slice(&own_rows[k].1)
    });
    let mut arrays: Vec<&mut Vec<f64>> = values.iter_mut().collect();
    let mut ptr = old_ptr;
    splice_in_place(&mut ptr, &mut arrays, &replaced, |k, a, dst| {
        let l = dst.len();
        dst.copy_from_slice(&own_rows[k].2[a * l..(a + 1) * l])
    });
    // The rows spliced in are gathered rows, sorted and distinct.
    let pattern = SparsityPattern::new_trusted(nrows, ncols, row_ptr, col_idx);
    (Arc::new(pattern), values)
}
