//! The sparsity pattern of the Jacobian in compressed sparse columns (CSC), computed once per
//! mesh. Every pair of dofs of one element couples (MODEL.md §2: P2 u with P1 p, η, c on the same
//! triangles), so the pattern is the union of the element blocks and structurally symmetric.

use faer::sparse::SymbolicSparseColMatRef;
use std::ops::Range;

/// The CSC pattern of J: column c holds the rows `row_idx[col_ptr[c]..col_ptr[c + 1]]`, sorted.
#[derive(Debug, Clone)]
pub struct Pattern {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl Pattern {
    /// The pattern over `ndof` dofs of `n_elements` element blocks, `dofs(e)[..nloc]` the global
    /// dofs of element e.
    pub(crate) fn of_elements<const M: usize>(
        ndof: usize,
        nloc: usize,
        n_elements: usize,
        dofs: impl Fn(usize) -> [usize; M],
    ) -> Pattern {
        let mut pairs: Vec<u64> = Vec::with_capacity(n_elements * nloc * nloc);
        for e in 0..n_elements {
            let d = dofs(e);
            for &c in &d[..nloc] {
                for &r in &d[..nloc] {
                    pairs.push(((c as u64) << 32) | r as u64);
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut col_ptr = vec![0usize; ndof + 1];
        let mut row_idx = Vec::with_capacity(pairs.len());
        for p in &pairs {
            col_ptr[(p >> 32) as usize + 1] += 1;
            row_idx.push((p & 0xffff_ffff) as usize);
        }
        drop(pairs);
        for k in 0..ndof {
            col_ptr[k + 1] += col_ptr[k];
        }
        Pattern { col_ptr, row_idx }
    }

    /// Number of unknowns (rows and columns).
    pub(crate) fn ndof(&self) -> usize {
        self.col_ptr.len() - 1
    }

    /// Number of stored entries.
    pub(crate) fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Column pointers: the entries of column c are `col_ptr()[c]..col_ptr()[c + 1]`.
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }

    /// Row index of each entry.
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// The entries of column `c`.
    #[inline]
    pub(crate) fn column(&self, c: usize) -> Range<usize> {
        self.col_ptr[c]..self.col_ptr[c + 1]
    }

    /// The value index of entry (r, c), if the pattern holds it.
    pub(crate) fn position(&self, r: usize, c: usize) -> Option<usize> {
        let col = self.column(c);
        let start = col.start;
        self.row_idx[col].binary_search(&r).ok().map(|p| start + p)
    }

    /// The pattern as faer sees it.
    pub(crate) fn faer(&self) -> SymbolicSparseColMatRef<'_, usize> {
        let n = self.ndof();
        SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx)
    }

    /// r ← r − A x for the matrix A with values `vals` in this pattern, and m ← |A| |x|: the
    /// sum of the magnitudes of the products in each row, the scale of the rounding error of that
    /// row of A x.
    pub(crate) fn sub_mul_magnitude(&self, vals: &[f64], x: &[f64], r: &mut [f64], m: &mut [f64]) {
        m.fill(0.0);
        for c in 0..self.ndof() {
            let xc = x[c];
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                let (i, v) = (self.row_idx[k], vals[k] * xc);
                r[i] -= v;
                m[i] += v.abs();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two overlapping "elements" {0, 1} and {1, 2}: the union of their blocks, sorted per
    /// column, with the positions and the product of a matrix in it.
    #[test]
    fn union_of_element_blocks() {
        let p = Pattern::of_elements(3, 2, 2, |e| [e, e + 1]);
        assert_eq!(p.col_ptr(), &[0, 2, 5, 7]);
        assert_eq!(p.row_idx(), &[0, 1, 0, 1, 2, 1, 2]);
        assert_eq!((p.ndof(), p.nnz()), (3, 7));
        assert_eq!(p.position(2, 1), Some(4));
        assert_eq!(p.position(2, 0), None);
        let vals = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        let (mut r, mut m) = (vec![0.0; 3], vec![0.0; 3]);
        p.sub_mul_magnitude(&vals, &[1.0, 1.0, 1.0], &mut r, &mut m);
        assert_eq!(r, vec![-4.0, -12.0, -12.0]);
        assert_eq!(m, vec![4.0, 12.0, 12.0]);
        let mut r = vec![0.0; 3];
        p.sub_mul_magnitude(&vals, &[1.0, -1.0, 1.0], &mut r, &mut m);
        assert_eq!(r, vec![2.0, -4.0, -2.0]);
        assert_eq!(m, vec![4.0, 12.0, 12.0]);
    }
}
