//! Forward solves with sparse right-hand sides, y = L⁻¹ Pᵀ v, with the factor of a kept
//! symmetric factorization, P L D Lᵀ Pᵀ = S J (LDLᵀ of the row-scaled J, `ldlt.rs`; D = I for
//! the Cholesky factor, J = P L Lᵀ Pᵀ), copied once into [`Triangular`].
//!
//! **Which entries of y are not zero.** Column k of L updates the rows of its structure, all of
//! them ancestors of k in the elimination tree, so y is supported on the tree paths from the
//! rows of v's support to the root (Gilbert–Peierls). faer stores L by supernodes (a run of
//! columns with one dense block: a lower triangle over the supernode's own columns, then the rows
//! below it, `pattern`) or, for small systems, by columns (a supernode of one column each). Here
//! the tree is that of the supernodes: the parent of supernode s is the one holding the first
//! row of its pattern. A forward solve marks the supernodes on the paths from v's support to the
//! root, then processes them in increasing order, each with its dense block; the other columns of
//! L are never read. For the nested-dissection order of a 2-D mesh (`ordering.rs`) a path holds
//! one separator of each level, so a solve costs about the size of the top separator squared
//! against nnz(L) for a full one.
//!
//! That the paths hold every row a solve can reach is the nesting of the supernodes: the pattern
//! of s, less the columns of its parent p, lies in the pattern of p (so the structure of every
//! column of s lies on the path from s). [`Triangular::new`] checks it.
//!
//! **The quadratic forms.** With y_a = L⁻¹ Pᵀ a and y_b = L⁻¹ Pᵀ b,
//! aᵀ (S J)⁻¹ b = y_aᵀ D⁻¹ y_b ([`Triangular::form`]), a sum over the supernodes both solves
//! reached. No iterative refinement: where the LDLᵀ regularized pivots (`ldlt.rs`) the forms are
//! those of the regularized matrix.

use crate::fem::error::{Factorization, LinearError};
use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};

/// No parent: a root of the supernodal elimination tree.
const ROOT: usize = usize::MAX;

/// The factor L (and D) of one symmetric factorization and its permutation, by supernodes.
#[derive(Debug, Clone)]
pub struct Triangular {
    /// Original dof d sits at row `inv[d]` of L.
    inv: Vec<usize>,
    /// Supernode s holds the columns `begin[s]..begin[s + 1]`.
    begin: Vec<usize>,
    /// The rows below the diagonal block of s: `pattern[pattern_ptr[s]..pattern_ptr[s + 1]]`.
    pattern_ptr: Vec<usize>,
    pattern: Vec<usize>,
    /// The dense block of s, column-major, (columns + pattern rows) × columns, from
    /// `values[value_ptr[s]..]`.
    value_ptr: Vec<usize>,
    values: Vec<f64>,
    /// The supernode of each column, and the parent of each supernode ([`ROOT`]: none).
    supernode: Vec<usize>,
    parent: Vec<usize>,
    /// LDLᵀ (unit L, D on the block diagonals) rather than LLᵀ.
    unit: bool,
    /// 1/D of each column (1 for LLᵀ).
    d_inv: Vec<f64>,
}

/// One sparse forward solve: y in the rows of L and the supernodes it reached.
#[derive(Debug, Clone)]
pub struct Reach {
    y: Vec<f64>,
    reached: Vec<bool>,
    list: Vec<usize>,
}

impl Triangular {
    /// The factor in faer's symbolic structure `sym` with numeric `values` of a factorization of
    /// `kind` (Cholesky or LDLᵀ).
    pub(crate) fn new(
        sym: &SymbolicCholesky<usize>,
        values: &[f64],
        kind: Factorization,
    ) -> Result<Triangular, LinearError> {
        let n = sym.nrows();
        let mut begin = vec![0];
        let mut pattern_ptr = vec![0];
        let mut pattern = Vec::new();
        let mut value_ptr = vec![0];
        match sym.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                // One supernode per column; the diagonal is the column's first entry.
                let l = s.factor();
                let (cp, ri) = (l.col_ptr(), l.row_idx());
                for j in 0..n {
                    begin.push(j + 1);
                    pattern.extend_from_slice(&ri[cp[j] + 1..cp[j + 1]]);
                    pattern_ptr.push(pattern.len());
                    value_ptr.push(cp[j + 1]);
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let (sb, se) = (s.supernode_begin(), s.supernode_end());
                let vp = s.col_ptr_for_val();
                for k in 0..s.n_supernodes() {
                    begin.push(se[k]);
                    pattern.extend_from_slice(s.supernode(k).pattern());
                    pattern_ptr.push(pattern.len());
                    value_ptr.push(vp[k + 1]);
                    debug_assert_eq!(
                        vp[k + 1] - vp[k],
                        (se[k] - sb[k]) * (se[k] - sb[k] + pattern_ptr[k + 1] - pattern_ptr[k])
                    );
                }
            }
        }
        let inv = match sym.perm() {
            Some(p) => p.arrays().1.to_vec(),
            None => (0..n).collect(),
        };
        let ns = begin.len() - 1;
        let mut supernode = vec![0; n];
        for s in 0..ns {
            supernode[begin[s]..begin[s + 1]].fill(s);
        }
        let mut tri = Triangular {
            inv,
            begin,
            pattern_ptr,
            pattern,
            value_ptr,
            values: values.to_vec(),
            parent: vec![ROOT; ns],
            supernode,
            unit: kind == Factorization::Ldlt,
            d_inv: vec![1.0; n],
        };
        if tri.values.len() != tri.value_ptr[ns] {
            return Err(LinearError::Missing { kind });
        }
        for s in 0..ns {
            let first = tri.rows(s).iter().copied().min();
            tri.parent[s] = first.map_or(ROOT, |r| tri.supernode[r]);
            if tri.unit {
                let (c0, w) = (tri.begin[s], tri.width(s));
                let m = w + tri.rows(s).len();
                let at = tri.value_ptr[s];
                for c in 0..w {
                    tri.d_inv[c0 + c] = 1.0 / tri.values[at + c * m + c];
                }
            }
        }
        tri.check_nesting(kind)?;
        Ok(tri)
    }

    /// The pattern of each supernode, less its parent's columns, lies in its parent's pattern.
    fn check_nesting(&self, kind: Factorization) -> Result<(), LinearError> {
        let mut stamp = vec![ROOT; self.inv.len()];
        for s in 0..self.parent.len() {
            let p = self.parent[s];
            if p == ROOT {
                continue;
            }
            for &r in self.rows(p) {
                stamp[r] = s;
            }
            let (p0, p1) = (self.begin[p], self.begin[p + 1]);
            if self
                .rows(s)
                .iter()
                .any(|&r| !(p0..p1).contains(&r) && stamp[r] != s)
            {
                return Err(LinearError::Unnested { kind });
            }
        }
        Ok(())
    }

    fn width(&self, s: usize) -> usize {
        self.begin[s + 1] - self.begin[s]
    }

    fn rows(&self, s: usize) -> &[usize] {
        &self.pattern[self.pattern_ptr[s]..self.pattern_ptr[s + 1]]
    }

    fn block(&self, s: usize) -> &[f64] {
        &self.values[self.value_ptr[s]..self.value_ptr[s + 1]]
    }

    /// The number of rows (and columns) of L.
    pub fn dim(&self) -> usize {
        self.inv.len()
    }

    /// The number of supernodes and of stored values (the dense blocks).
    pub fn size(&self) -> (usize, usize) {
        (self.parent.len(), self.values.len())
    }

    /// The columns and the stored values of L the solve `r` read.
    pub fn read_by(&self, r: &Reach) -> (usize, usize) {
        r.list.iter().fold((0, 0), |(c, v), &s| {
            (
                c + self.width(s),
                v + self.value_ptr[s + 1] - self.value_ptr[s],
            )
        })
    }

    /// An empty solve of this factor's size.
    pub fn reach(&self) -> Reach {
        Reach {
            y: vec![0.0; self.dim()],
            reached: vec![false; self.parent.len()],
            list: Vec::new(),
        }
    }

    /// `out` ← y = L⁻¹ Pᵀ v, v given by its entries (original dof, value; repeated dofs add).
    pub fn forward(&self, v: &[(usize, f64)], out: &mut Reach) {
        for &s in &out.list {
            out.y[self.begin[s]..self.begin[s + 1]].fill(0.0);
            out.reached[s] = false;
        }
        out.list.clear();
        for &(d, value) in v {
            let k = self.inv[d];
            out.y[k] += value;
            let mut s = self.supernode[k];
            while s != ROOT && !out.reached[s] {
                out.reached[s] = true;
                out.list.push(s);
                s = self.parent[s];
            }
        }
        out.list.sort_unstable();
        let y = &mut out.y;
        for &s in &out.list {
            let (c0, w) = (self.begin[s], self.width(s));
            let rows = self.rows(s);
            let m = w + rows.len();
            let block = self.block(s);
            for c in 0..w {
                let col = &block[c * m..(c + 1) * m];
                let mut yc = y[c0 + c];
                if yc == 0.0 {
                    continue;
                }
                if !self.unit {
                    yc /= col[c];
                    y[c0 + c] = yc;
                }
                for (r, l) in col[c + 1..w].iter().enumerate() {
                    y[c0 + c + 1 + r] -= l * yc;
                }
                for (&r, l) in rows.iter().zip(&col[w..]) {
                    y[r] -= l * yc;
                }
            }
        }
    }

    /// y_aᵀ D⁻¹ y_b = aᵀ (S J)⁻¹ b for the solves `a` and `b` of [`Triangular::forward`].
    pub fn form(&self, a: &Reach, b: &Reach) -> f64 {
        let (a, b) = if a.list.len() <= b.list.len() {
            (a, b)
        } else {
            (b, a)
        };
        let mut sum = 0.0;
        for &s in a.list.iter().filter(|&&s| b.reached[s]) {
            for k in self.begin[s]..self.begin[s + 1] {
                sum += a.y[k] * self.d_inv[k] * b.y[k];
            }
        }
        sum
    }
}

impl Reach {
    /// y in the rows of L (row k of L is dof `fwd[k]` of the permutation).
    #[cfg(test)]
    pub(crate) fn rows(&self) -> &[f64] {
        &self.y
    }

    /// The supernodes the solve reached.
    pub fn supernodes(&self) -> usize {
        self.list.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
    use faer::linalg::solvers::Solve;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMat, Triplet};
    use faer::{Par, Side};

    /// A small deterministic pseudo-random stream (splitmix64) in [−1, 1).
    struct Stream(u64);
    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// A random symmetric matrix on the 5-point graph of a g × g grid plus random long-range
    /// couplings; diagonal `sign[i] · (row sum of |entries| + 1)`: positive definite for all
    /// signs +, quasi-definite (indefinite, LDLᵀ without pivoting exists) for mixed signs when
    /// the off-diagonal couples only like-signed rows.
    fn matrix(g: usize, sign: &dyn Fn(usize) -> f64, rng: &mut Stream) -> faer::Mat<f64> {
        let n = g * g;
        let mut a = faer::Mat::<f64>::zeros(n, n);
        let mut link = |i: usize, j: usize, v: f64| {
            if sign(i) == sign(j) {
                a[(i, j)] = v;
                a[(j, i)] = v;
            }
        };
        for b in 0..g {
            for c in 0..g {
                let i = b * g + c;
                if c + 1 < g {
                    link(i, i + 1, rng.next());
                }
                if b + 1 < g {
                    link(i, i + g, rng.next());
                }
            }
        }
        for _ in 0..n / 4 {
            let i = ((rng.next() + 1.0) * 0.5 * n as f64) as usize % n;
            let j = ((rng.next() + 1.0) * 0.5 * n as f64) as usize % n;
            if i != j {
                link(i, j, rng.next());
            }
        }
        for i in 0..n {
            let off: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)].abs()).sum();
            a[(i, i)] = sign(i) * (off + 1.0);
        }
        a
    }

    /// The factor of `a` (lower triangle) by faer, forced simplicial or supernodal, in a
    /// reversed order (so that the permutation is not the identity).
    fn factor(
        a: &faer::Mat<f64>,
        kind: Factorization,
        supernodal: bool,
        sign: &[i8],
    ) -> Triangular {
        let n = a.nrows();
        let mut trip = Vec::new();
        for j in 0..n {
            for i in j..n {
                if a[(i, j)] != 0.0 {
                    trip.push(Triplet::new(i, j, a[(i, j)]));
                }
            }
        }
        let m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip).unwrap();
        let fwd: Vec<usize> = (0..n).rev().collect();
        let inv: Vec<usize> = (0..n).rev().collect();
        let perm = faer::perm::PermRef::new_checked(&fwd, &inv, n);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: if supernodal {
                SupernodalThreshold::FORCE_SUPERNODAL
            } else {
                SupernodalThreshold::FORCE_SIMPLICIAL
            },
            ..Default::default()
        };
        let sym = factorize_symbolic_cholesky(
            m.symbolic(),
            Side::Lower,
            SymmetricOrdering::Custom(perm),
            params,
        )
        .unwrap();
        assert_eq!(
            matches!(sym.raw(), SymbolicCholeskyRaw::Supernodal(_)),
            supernodal
        );
        let mut values = vec![0.0; sym.len_val()];
        let req = sym
            .factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default())
            .or(sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
        let mut mem = MemBuffer::new(req);
        match kind {
            Factorization::Cholesky => {
                sym.factorize_numeric_llt(
                    &mut values,
                    m.as_ref(),
                    Side::Lower,
                    Default::default(),
                    Par::Seq,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .unwrap();
            }
            _ => {
                let reg = LdltRegularization {
                    dynamic_regularization_signs: Some(sign),
                    dynamic_regularization_delta: 0.0,
                    dynamic_regularization_epsilon: 0.0,
                };
                sym.factorize_numeric_ldlt(
                    &mut values,
                    m.as_ref(),
                    Side::Lower,
                    reg,
                    Par::Seq,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .unwrap();
            }
        }
        Triangular::new(&sym, &values, kind).unwrap()
    }

    /// Dense L (unit for LDLᵀ) and D of `tri`, from its blocks.
    fn dense(tri: &Triangular) -> (faer::Mat<f64>, Vec<f64>) {
        let n = tri.dim();
        let mut l = faer::Mat::<f64>::zeros(n, n);
        for s in 0..tri.parent.len() {
            let (c0, w) = (tri.begin[s], tri.width(s));
            let rows = tri.rows(s);
            let m = w + rows.len();
            let block = tri.block(s);
            for c in 0..w {
                for r in c..w {
                    l[(c0 + r, c0 + c)] = block[c * m + r];
                }
                for (k, &r) in rows.iter().enumerate() {
                    l[(r, c0 + c)] = block[c * m + w + k];
                }
            }
        }
        let mut d = vec![1.0; n];
        if tri.unit {
            for k in 0..n {
                d[k] = l[(k, k)];
                l[(k, k)] = 1.0;
            }
        }
        (l, d)
    }

    /// On random positive definite (Cholesky, LDLᵀ) and indefinite (LDLᵀ) matrices, stored
    /// simplicial and supernodal: (1) the extracted L D Lᵀ is P A Pᵀ (so the blocks are read
    /// right); (2) the sparse forward solve of a right-hand side with 1–3 entries equals a dense
    /// forward substitution with that L over all rows, to 1e-13, and is zero outside the
    /// supernodes it reached; (3) y_aᵀ D⁻¹ y_b equals aᵀ A⁻¹ b from a dense LU of A, to 1e-12.
    #[test]
    fn sparse_forward_solves_equal_dense_ones() {
        let g = 9;
        let n = g * g;
        let mut rng = Stream(7);
        let plus = |_: usize| 1.0;
        let mixed = |i: usize| if i % 3 == 2 { -1.0 } else { 1.0 };
        let cases: [(&dyn Fn(usize) -> f64, Factorization); 3] = [
            (&plus, Factorization::Cholesky),
            (&plus, Factorization::Ldlt),
            (&mixed, Factorization::Ldlt),
        ];
        for (sign, kind) in cases {
            let a = matrix(g, sign, &mut rng);
            let signs: Vec<i8> = (0..n).rev().map(|i| sign(i) as i8).collect();
            for supernodal in [false, true] {
                let tri = factor(&a, kind, supernodal, &signs);
                let (l, d) = dense(&tri);
                // (1) P A Pᵀ = L D Lᵀ: row k of L is dof n − 1 − k.
                let ld = faer::Mat::<f64>::from_fn(n, n, |i, j| l[(i, j)] * d[j]);
                let lt = l.transpose().to_owned();
                let pap = &ld * &lt;
                let mut err = 0.0f64;
                for i in 0..n {
                    for j in 0..n {
                        err = err.max((pap[(i, j)] - a[(n - 1 - i, n - 1 - j)]).abs());
                    }
                }
                assert!(err < 1e-12, "{kind:?} supernodal={supernodal}: {err:e}");
                let lu = a.partial_piv_lu();
                let mut ra = tri.reach();
                let mut rb = tri.reach();
                for trial in 0..20 {
                    let support = 1 + trial % 3;
                    let entries = |rng: &mut Stream| -> Vec<(usize, f64)> {
                        (0..support)
                            .map(|_| {
                                let d = ((rng.next() + 1.0) * 0.5 * n as f64) as usize % n;
                                (d, rng.next())
                            })
                            .collect()
                    };
                    let va = entries(&mut rng);
                    let vb = entries(&mut rng);
                    tri.forward(&va, &mut ra);
                    tri.forward(&vb, &mut rb);
                    // (2) dense forward substitution of Pᵀ v_a with the same L.
                    let mut x = vec![0.0; n];
                    for &(dof, v) in &va {
                        x[n - 1 - dof] += v;
                    }
                    for c in 0..n {
                        x[c] /= l[(c, c)];
                        for r in c + 1..n {
                            x[r] -= l[(r, c)] * x[c];
                        }
                    }
                    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    for k in 0..n {
                        let on = ra.reached[tri.supernode[k]];
                        assert!(
                            (ra.rows()[k] - x[k]).abs() <= 1e-13 * scale,
                            "{kind:?} supernodal={supernodal} row {k}: {} against {}",
                            ra.rows()[k],
                            x[k]
                        );
                        assert!(on || x[k] == 0.0, "row {k} not reached but {}", x[k]);
                    }
                    // (3) the form against a dense solve with A.
                    let mut b = faer::Mat::<f64>::zeros(n, 1);
                    for &(dof, v) in &vb {
                        b[(dof, 0)] += v;
                    }
                    let x = lu.solve(&b);
                    let exact: f64 = va.iter().map(|&(dof, v)| v * x[(dof, 0)]).sum();
                    let got = tri.form(&ra, &rb);
                    let size = va.iter().map(|e| e.1.abs()).sum::<f64>()
                        * x.col(0).iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    assert!(
                        (got - exact).abs() <= 1e-12 * size,
                        "{kind:?} supernodal={supernodal}: {got} against {exact}"
                    );
                }
            }
        }
    }
}
