//! The backward-Euler conduction system and its sparse Cholesky solver.
//!
//! Backward Euler of thesis Eq. 2.28 over a step `dt`:
//!
//! ```text
//! (m_i c_i / dt) T_i' + sum_p G_p (T_i' - T_j') = (m_i c_i / dt) T_i + Q_v,i     (free i)
//! T_i' = T_held,i                                                                (held i)
//! ```
//!
//! A held particle's row is a Dirichlet row: its unknown is known, so its couplings move to the
//! right-hand sides of its free neighbours (`+ G_p T_held`), and the matrix stays symmetric: a
//! positive diagonal `m c / dt` plus a network Laplacian over the free particles, symmetric
//! positive definite. It is solved by sparse Cholesky `A = L L^T` (faer 0.23,
//! approximate-minimum-degree ordering); the ordering and the symbolic factorisation are kept
//! while the couplings' pattern (the free-free pipes, in pipe order) is unchanged, and only the
//! numeric factorisation is redone each step. Sequential (`Par::Seq`), so the bits do not depend
//! on the thread count. The same scheme as `hfdem-hydro`'s direct pressure solve, without its
//! order carrying over pattern changes.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// A symmetric system `A x = b` given by its diagonal and off-diagonal couplings
/// `A_ab = A_ba = -w`, with buffers kept between steps.
#[derive(Debug, Clone, Default)]
pub(crate) struct SpdSystem {
    /// Diagonal entries (> 0).
    pub diag: Vec<f64>,
    /// Couplings `(a, b, w)`, `a < b`: `A_ab = A_ba = -w`, `w > 0`.
    pub couplings: Vec<(u32, u32, f64)>,
    /// Right-hand side.
    pub rhs: Vec<f64>,
}

impl SpdSystem {
    /// Empties the system for `n` unknowns, keeping the buffers.
    pub fn reset(&mut self, n: usize) {
        self.diag.clear();
        self.diag.resize(n, 0.0);
        self.rhs.clear();
        self.rhs.resize(n, 0.0);
        self.couplings.clear();
    }
}

/// Why the solve failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum SolveError {
    /// The matrix is not numerically positive definite.
    NotPositiveDefinite,
    /// The symbolic analysis failed (out of memory or index overflow).
    Symbolic(String),
}

/// Sparse Cholesky solver keeping the ordering, the symbolic factorisation and all buffers
/// between solves while the couplings' pattern stays the same.
#[derive(Default)]
pub(crate) struct Cholesky {
    /// The couplings' `(a, b)` of the last analysed system, in their order.
    pairs: Vec<(u32, u32)>,
    n: usize,
    /// Upper triangle (diagonal included) in compressed columns.
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// Value slot of each coupling (input order) and of each diagonal entry.
    coupling_slot: Vec<usize>,
    diag_slot: Vec<usize>,
    symbolic: Option<SymbolicCholesky<usize>>,
    entries: Vec<(usize, usize, usize)>,
    l_values: Vec<f64>,
    mem: Option<MemBuffer>,
    /// Symbolic analyses done (pattern changes).
    pub analyses: u64,
}

impl std::fmt::Debug for Cholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cholesky")
            .field("n", &self.n)
            .field("couplings", &self.pairs.len())
            .field("analyses", &self.analyses)
            .finish()
    }
}

impl Clone for Cholesky {
    /// A fresh solver (the factorisation is redone at the next solve).
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl Cholesky {
    /// Builds the compressed upper triangle of `sys`'s pattern, its value slots and the
    /// symbolic factorisation.
    fn analyse(&mut self, sys: &SpdSystem) -> Result<(), SolveError> {
        let n = sys.diag.len();
        self.n = n;
        self.pairs.clear();
        self.pairs
            .extend(sys.couplings.iter().map(|&(a, b, _)| (a, b)));
        // entries per column: the diagonal, then every coupling whose larger index is the column
        let mut entries = std::mem::take(&mut self.entries);
        entries.clear();
        for j in 0..n {
            entries.push((j, j, usize::MAX));
        }
        for (k, &(a, b)) in self.pairs.iter().enumerate() {
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            entries.push((hi as usize, lo as usize, k));
        }
        entries.sort_unstable();
        self.col_ptr.clear();
        self.col_ptr.resize(n + 1, 0);
        self.row_idx.clear();
        self.coupling_slot.clear();
        self.coupling_slot.resize(self.pairs.len(), 0);
        self.diag_slot.clear();
        self.diag_slot.resize(n, 0);
        let mut last = (usize::MAX, usize::MAX);
        for &(col, row, k) in &entries {
            if (col, row) != last {
                self.row_idx.push(row);
                last = (col, row);
            }
            self.col_ptr[col + 1] = self.row_idx.len();
            let slot = self.row_idx.len() - 1;
            if k == usize::MAX {
                self.diag_slot[col] = slot;
            } else {
                self.coupling_slot[k] = slot;
            }
        }
        self.entries = entries;
        self.values.clear();
        self.values.resize(self.row_idx.len(), 0.0);
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let symbolic = factorize_symbolic_cholesky(
            pattern,
            Side::Upper,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
        self.l_values.clear();
        self.l_values.resize(symbolic.len_val(), 0.0);
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        self.mem = Some(MemBuffer::new(req));
        self.symbolic = Some(symbolic);
        self.analyses += 1;
        Ok(())
    }

    /// Solves `sys` into `x`. The analysis is redone only when the number of unknowns or the
    /// couplings' `(a, b)` sequence changed.
    pub fn solve(&mut self, sys: &SpdSystem, x: &mut [f64]) -> Result<(), SolveError> {
        let same = self.symbolic.is_some()
            && self.n == sys.diag.len()
            && self.pairs.len() == sys.couplings.len()
            && self
                .pairs
                .iter()
                .zip(&sys.couplings)
                .all(|(p, c)| p.0 == c.0 && p.1 == c.1);
        if !same {
            self.analyse(sys)?;
        }
        self.values.fill(0.0);
        for (j, &d) in sys.diag.iter().enumerate() {
            self.values[self.diag_slot[j]] += d;
        }
        for (k, &(_, _, w)) in sys.couplings.iter().enumerate() {
            self.values[self.coupling_slot[k]] -= w;
        }
        let (Some(symbolic), Some(mem)) = (&self.symbolic, &mut self.mem) else {
            unreachable!("analysed above");
        };
        let n = self.n;
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let a = SparseColMatRef::new(pattern, &self.values);
        let llt = symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(mem),
                Default::default(),
            )
            .map_err(|_| SolveError::NotPositiveDefinite)?;
        x.copy_from_slice(&sys.rhs);
        let rhs = MatMut::from_column_major_slice_mut(x, n, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(mem));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_chain_and_keeps_its_analysis() {
        // 1D chain: diag 1 + 2w (ends 1 + w), couplings w; x = 1..n must reproduce A x
        let (n, w) = (30usize, 1e3);
        let mut sys = SpdSystem::default();
        sys.reset(n);
        for i in 0..n {
            sys.diag[i] = 1.0;
        }
        for i in 0..n - 1 {
            sys.diag[i] += w;
            sys.diag[i + 1] += w;
            sys.couplings.push((i as u32, i as u32 + 1, w));
        }
        let exact: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        for i in 0..n {
            sys.rhs[i] = sys.diag[i] * exact[i];
        }
        for &(a, b, w) in &sys.couplings {
            sys.rhs[a as usize] -= w * exact[b as usize];
            sys.rhs[b as usize] -= w * exact[a as usize];
        }
        let mut chol = Cholesky::default();
        let mut x = vec![0.0; n];
        for _ in 0..3 {
            chol.solve(&sys, &mut x).unwrap();
            for i in 0..n {
                assert!((x[i] - exact[i]).abs() < 1e-9 * exact[i], "{i}: {}", x[i]);
            }
        }
        assert_eq!(chol.analyses, 1);
        sys.couplings.pop();
        sys.diag[n - 2] -= w;
        sys.diag[n - 1] -= w;
        chol.solve(&sys, &mut x).unwrap();
        assert_eq!(chol.analyses, 2);
        // an indefinite matrix is refused
        sys.diag[3] = -1.0;
        assert_eq!(
            chol.solve(&sys, &mut x),
            Err(SolveError::NotPositiveDefinite)
        );
    }
}
