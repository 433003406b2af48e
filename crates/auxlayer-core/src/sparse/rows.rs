//! The compressed rows of a matrix, borrowed: what the sliced copy and the order of
//! locality are built from, so that neither needs the matrix type (which holds them).

/// The rows of an `n x n` matrix in compressed sparse rows, as `Csr` stores them.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rows<'a> {
    pub(super) n: usize,
    pub(super) row_start: &'a [usize],
    pub(super) col: &'a [u32],
    pub(super) val: &'a [f64],
}

impl Rows<'_> {
    /// Number of stored entries.
    pub(super) fn nnz(&self) -> usize {
        self.val.len()
    }

    /// Number of entries in row `i`.
    pub(super) fn row_len(&self, i: usize) -> usize {
        self.row_start[i + 1] - self.row_start[i]
    }
}
