//! MLP inputs: dense rows, or sparse rows with the same number of stored entries per row.
//!
//! The SNN inputs are mostly zeros: the bilinear input `[o, z, vec(o ⊗ z)]` of width
//! `d + K + dK` has only `2d + 1` non-zeros (Swimmer: 17 of 62). Stored sparsely, the first layer
//! costs `O(nnz · width)` per row instead of `O(d_in · width)`, with the same result up to the
//! order of floating-point additions.

/// A batch of MLP input rows.
#[derive(Clone, Copy, Debug)]
pub enum Input<'a> {
    /// Row-major `n × d_in`.
    Dense(&'a [f64]),
    /// Row `r` has the entries `value[r·nnz + j]` at columns `index[r·nnz + j]`, `j < nnz`
    /// (other columns are 0; columns may repeat, entries then add).
    Sparse {
        /// Stored entries per row.
        nnz: usize,
        /// Column of each stored entry.
        index: &'a [u32],
        /// Value of each stored entry.
        value: &'a [f64],
    },
}

impl<'a> Input<'a> {
    /// Rows `start..end` (`width` is the dense row width `d_in`).
    pub fn rows(self, start: usize, end: usize, width: usize) -> Input<'a> {
        match self {
            Input::Dense(x) => Input::Dense(&x[start * width..end * width]),
            Input::Sparse { nnz, index, value } => {
                Input::Sparse { nnz, index: &index[start * nnz..end * nnz], value: &value[start * nnz..end * nnz] }
            }
        }
    }

    /// Number of rows, for dense row width `width`.
    pub fn len(&self, width: usize) -> usize {
        match self {
            Input::Dense(x) => x.len() / width.max(1),
            Input::Sparse { nnz, value, .. } => value.len() / (*nnz).max(1),
        }
    }
}

/// Owned sparse rows (see [`Input::Sparse`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SparseRows {
    /// Stored entries per row.
    pub nnz: usize,
    /// Columns, `n × nnz`.
    pub index: Vec<u32>,
    /// Values, `n × nnz`.
    pub value: Vec<f64>,
}

impl SparseRows {
    /// A borrowed view.
    pub fn view(&self) -> Input<'_> {
        Input::Sparse { nnz: self.nnz, index: &self.index, value: &self.value }
    }
}
