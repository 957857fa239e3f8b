//! # hfdem-sparse: sparse symmetric positive definite solves
//!
//! The implicit updates of hfdem lead to one kind of linear system: `A x = b` with `A` a
//! network Laplacian plus a positive diagonal,
//!
//! ```text
//! A_ii = d_i + sum_j w_ij,   A_ij = -w_ij   (w_ij > 0, d_i > 0),
//! ```
//!
//! symmetric positive definite (and an M-matrix). [`SpdSystem`] holds it as its diagonal and
//! its list of couplings `(a, b, w)`. Two users:
//!
//! - `hfdem-hydro`, the backward-Euler fluid pressure over the stiff domains of the pore
//!   network, `(V_i / K_f) P_i + dt sum_j c_ij (P_i - P_j) = b_i` (its `solve` module is this
//!   crate);
//! - `hfdem-thermal`, the backward-Euler heat conduction between the particles' reservoirs,
//!   `(m_i c_i / dt) T_i + sum_p G_p (T_i - T_j) = b_i` (held temperatures as Dirichlet rows).
//!
//! ## Methods
//!
//! - [`SpdSystem::solve`]: Jacobi-preconditioned conjugate gradients, matrix-free from the list
//!   of couplings. The Jacobi preconditioner takes out the large spread of domain volumes (a
//!   borehole is 10^4 times a pore); it is cheap while the diagonal `V / K_f` matters, but when
//!   `dt c / (V / K_f)` is large (very low viscosity, wide channels) the system is nearly a pure
//!   Laplacian and the iterations grow with the network's diameter squared.
//! - [`DirectSolver`]: sparse Cholesky `A = L L^T` with an approximate-minimum-degree (AMD)
//!   ordering (faer 0.23's supernodal/simplicial factorisation). Its cost does not depend on the
//!   conditioning; the ordering and symbolic factorisation are kept while the couplings'
//!   pattern (the `(a, b)` sequence, in order) is unchanged, and only the numeric factorisation
//!   is redone each solve.
//! - Pattern changes with keyed unknowns ([`DirectSolver::solve_keyed`], e.g. the hydro domain
//!   numbers): the last elimination order is carried over to the new unknowns by key (the new
//!   ones last) instead of computing a fresh AMD ordering, as long as the factor's fill (entries
//!   of `L` per entry of `A`) stays within `FILL_SLACK` = 1.25 times that of the last fresh
//!   ordering; past it a fresh ordering is computed. Any permutation gives the same
//!   factorisation up to round-off, only its fill differs.
//!
//! Everything runs on one thread (`Par::Seq` in every faer call), so the bits of a solution do
//! not depend on the thread count of the run.
//!
//! `hfdem-hydro`'s pressure stage (`stage::pressure`) tries conjugate gradients within an
//! iteration budget and falls back to the direct solve; `hfdem-thermal`'s conduction stage
//! uses the direct solve alone.
#![warn(missing_docs)]

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// A symmetric system `A x = b` given by its diagonal and off-diagonal couplings
/// `A_ab = A_ba = -w`.
#[derive(Debug, Clone, Default)]
pub struct SpdSystem {
    /// Diagonal entries (> 0).
    pub diag: Vec<f64>,
    /// Couplings `(a, b, w)`: `A_ab = A_ba = -w`, `w > 0`.
    pub couplings: Vec<(u32, u32, f64)>,
    /// Right-hand side.
    pub rhs: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    ap: Vec<f64>,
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

    fn apply(diag: &[f64], couplings: &[(u32, u32, f64)], x: &[f64], y: &mut [f64]) {
        for i in 0..x.len() {
            y[i] = diag[i] * x[i];
        }
        for &(a, b, w) in couplings {
            y[a as usize] -= w * x[b as usize];
            y[b as usize] -= w * x[a as usize];
        }
    }

    /// Solves in place from the guess in `x`; stops when every Jacobi correction `|r_i / A_ii|`
    /// is below `tol * max(|x|_inf, scale)`. Returns the iterations, or `Err(iterations)` when
    /// `max_iter` pass without convergence.
    pub fn solve(
        &mut self,
        x: &mut [f64],
        tol: f64,
        scale: f64,
        max_iter: usize,
    ) -> Result<u32, u32> {
        let n = x.len();
        self.r.clear();
        self.r.resize(n, 0.0);
        self.z.clear();
        self.z.resize(n, 0.0);
        self.p.clear();
        self.p.resize(n, 0.0);
        self.ap.clear();
        self.ap.resize(n, 0.0);
        Self::apply(&self.diag, &self.couplings, x, &mut self.ap);
        let mut rz = 0.0;
        for i in 0..n {
            self.r[i] = self.rhs[i] - self.ap[i];
            self.z[i] = self.r[i] / self.diag[i];
            self.p[i] = self.z[i];
            rz += self.r[i] * self.z[i];
        }
        let converged = |z: &[f64], x: &[f64]| {
            let xm = x.iter().fold(scale, |m, v| m.max(v.abs()));
            z.iter().all(|c| c.abs() <= tol * xm)
        };
        for it in 0..max_iter {
            if converged(&self.z, x) {
                return Ok(it as u32);
            }
            Self::apply(&self.diag, &self.couplings, &self.p, &mut self.ap);
            let pap: f64 = self.p.iter().zip(&self.ap).map(|(a, b)| a * b).sum();
            if !(pap > 0.0) {
                return Err(it as u32);
            }
            let alpha = rz / pap;
            let mut rz_new = 0.0;
            for i in 0..n {
                x[i] += alpha * self.p[i];
                self.r[i] -= alpha * self.ap[i];
                self.z[i] = self.r[i] / self.diag[i];
                rz_new += self.r[i] * self.z[i];
            }
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                self.p[i] = self.z[i] + beta * self.p[i];
            }
        }
        if converged(&self.z, x) {
            Ok(max_iter as u32)
        } else {
            Err(max_iter as u32)
        }
    }
}

/// Why the direct solve failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DirectError {
    /// The matrix is not numerically positive definite.
    NotPositiveDefinite,
    /// The symbolic analysis failed (out of memory or index overflow).
    Symbolic(String),
}

/// How much more fill (entries of `L` per entry of `A`) than the last fresh ordering a reused
/// ordering may give before a fresh one is computed.
const FILL_SLACK: f64 = 1.25;

/// Sparse Cholesky solver of an [`SpdSystem`], keeping the ordering, the symbolic factorisation
/// and all buffers between solves while the couplings' pattern stays the same.
///
/// When the pattern changes and the caller names its unknowns by stable keys
/// ([`DirectSolver::solve_keyed`]: the domain numbers), the last elimination order is carried
/// over to the new unknowns by key (the new ones last) instead of computing a new
/// approximate-minimum-degree ordering, as long as the factor's fill stays within
/// `FILL_SLACK` of the last fresh ordering's; any permutation gives the same factorisation up to
/// round-off, only its fill differs.
#[derive(Default)]
pub struct DirectSolver {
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
    /// The analysis's `(column, row, coupling)` entries, kept to reuse the allocation.
    entries: Vec<(usize, usize, usize)>,
    l_values: Vec<f64>,
    mem: Option<MemBuffer>,
    /// The caller's key of each unknown in the last analysis's elimination order (empty when
    /// the caller gave no keys).
    order_keys: Vec<u32>,
    /// Entries of `L` per entry of `A` of the last fresh ordering.
    fresh_fill: f64,
    /// Scratch: the unknown of each key, and the carried-over permutation.
    key_unknown: Vec<u32>,
    perm_fwd: Vec<usize>,
    perm_inv: Vec<usize>,
    /// Symbolic analyses done (pattern changes).
    pub analyses: u64,
    /// Of those, the ones that computed a fresh (approximate-minimum-degree) ordering.
    pub orderings: u64,
}

impl Clone for DirectSolver {
    /// A fresh solver (the analysis is redone at the next solve; the counters start at 0).
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for DirectSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DirectSolver")
            .field("n", &self.n)
            .field("couplings", &self.pairs.len())
            .field("analyses", &self.analyses)
            .finish()
    }
}

impl DirectSolver {
    /// Builds the compressed upper triangle of `sys`'s pattern, its value slots and the
    /// symbolic factorisation (`keys`: see [`DirectSolver::solve_keyed`]).
    fn analyse(&mut self, sys: &SpdSystem, keys: Option<&[u32]>) -> Result<(), DirectError> {
        let n = sys.diag.len();
        self.n = n;
        self.pairs.clear();
        self.pairs
            .extend(sys.couplings.iter().map(|&(a, b, _)| (a, b)));
        // entries per column j: the diagonal, then every coupling whose larger index is j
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
                self.col_ptr[col + 1] = self.row_idx.len();
                last = (col, row);
            }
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
        let carry = keys.filter(|_| !self.order_keys.is_empty());
        if let Some(keys) = carry {
            self.carry_order(keys);
        }
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let nnz = self.row_idx.len() as f64;
        let analyse = |ordering| {
            factorize_symbolic_cholesky(
                pattern,
                Side::Upper,
                ordering,
                CholeskySymbolicParams::default(),
            )
            .map_err(|e| DirectError::Symbolic(format!("{e:?}")))
        };
        let mut carried = None;
        if carry.is_some() {
            let perm = PermRef::new_checked(&self.perm_fwd, &self.perm_inv, n);
            let sym = analyse(SymmetricOrdering::Custom(perm))?;
            if (sym.len_val() as f64) <= FILL_SLACK * self.fresh_fill * nnz {
                carried = Some(sym);
            }
        }
        let symbolic = match carried {
            Some(sym) => sym,
            None => {
                let sym = analyse(SymmetricOrdering::Amd)?;
                self.fresh_fill = sym.len_val() as f64 / nnz;
                self.orderings += 1;
                sym
            }
        };
        self.order_keys.clear();
        if let (Some(keys), Some(perm)) = (keys, symbolic.perm()) {
            self.order_keys
                .extend(perm.arrays().0.iter().map(|&u| keys[u]));
        }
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

    /// The last elimination order carried over to the unknowns named by `keys`: the keys still
    /// present in their old order, then the new ones in their index order.
    fn carry_order(&mut self, keys: &[u32]) {
        const NONE: u32 = u32::MAX;
        let n = keys.len();
        let top = keys.iter().copied().max().map_or(0, |k| k as usize + 1);
        self.key_unknown.clear();
        self.key_unknown.resize(top, NONE);
        for (u, &k) in keys.iter().enumerate() {
            self.key_unknown[k as usize] = u as u32;
        }
        self.perm_fwd.clear();
        self.perm_inv.clear();
        self.perm_inv.resize(n, usize::MAX);
        for &k in &self.order_keys {
            let u = self.key_unknown.get(k as usize).copied().unwrap_or(NONE);
            if u != NONE && self.perm_inv[u as usize] == usize::MAX {
                self.perm_inv[u as usize] = self.perm_fwd.len();
                self.perm_fwd.push(u as usize);
            }
        }
        for u in 0..n {
            if self.perm_inv[u] == usize::MAX {
                self.perm_inv[u] = self.perm_fwd.len();
                self.perm_fwd.push(u);
            }
        }
    }

    /// Solves `sys` into `x` (its guess is not used). The analysis is redone only when the
    /// number of unknowns or the couplings' `(a, b)` sequence changed.
    pub fn solve(&mut self, sys: &SpdSystem, x: &mut [f64]) -> Result<(), DirectError> {
        self.solve_keyed(sys, None, x)
    }

    /// [`DirectSolver::solve`] with `keys[u]`, a stable name of unknown `u` (distinct, e.g. its
    /// domain number), so that a changed pattern can reuse the last elimination order.
    pub fn solve_keyed(
        &mut self,
        sys: &SpdSystem,
        keys: Option<&[u32]>,
        x: &mut [f64],
    ) -> Result<(), DirectError> {
        let same = self.symbolic.is_some()
            && self.n == sys.diag.len()
            && self.pairs.len() == sys.couplings.len()
            && self
                .pairs
                .iter()
                .zip(&sys.couplings)
                .all(|(p, c)| p.0 == c.0 && p.1 == c.1);
        if !same {
            self.analyse(sys, keys)?;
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
        let stack = MemStack::new(mem);
        let llt = symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                stack,
                Default::default(),
            )
            .map_err(|_| DirectError::NotPositiveDefinite)?;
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
    fn solves_a_chain_with_a_huge_volume_contrast() {
        // 50 domains in a chain, the first 1e4 times the others
        let n = 50;
        let mut s = SpdSystem::default();
        s.reset(n);
        for i in 0..n {
            s.diag[i] = if i == 0 { 1e-10 } else { 1e-14 };
        }
        let w = 1e-9;
        for i in 0..n - 1 {
            s.couplings.push((i as u32, i as u32 + 1, w));
            s.diag[i] += w;
            s.diag[i + 1] += w;
        }
        for i in 0..n {
            s.rhs[i] = (i as f64).sin() * 1e-8;
        }
        let mut x = vec![0.0; n];
        let it = s.solve(&mut x, 1e-12, 1.0, 10_000).unwrap();
        assert!(it > 0);
        let mut y = vec![0.0; n];
        SpdSystem::apply(&s.diag, &s.couplings, &x, &mut y);
        for i in 0..n {
            assert!(
                (y[i] - s.rhs[i]).abs()
                    <= 1e-9 * s.diag[i] * x.iter().fold(1.0f64, |m, v| m.max(v.abs()))
            );
        }
    }

    /// A 2D grid network with a tiny diagonal (the low-viscosity limit) and a duplicated
    /// coupling: the direct solve satisfies the system to round-off, agrees with conjugate
    /// gradients, and reuses its analysis while the pattern is unchanged.
    #[test]
    fn direct_solve_matches_conjugate_gradients_on_a_stiff_grid() {
        let (nx, ny) = (30usize, 20usize);
        let n = nx * ny;
        let mut s = SpdSystem::default();
        s.reset(n);
        for i in 0..n {
            s.diag[i] = 1e-16 * (1.0 + (i % 7) as f64);
        }
        let link = |s: &mut SpdSystem, a: usize, b: usize, w: f64| {
            s.couplings.push((a as u32, b as u32, w));
            s.diag[a] += w;
            s.diag[b] += w;
        };
        for y in 0..ny {
            for x in 0..nx {
                let i = y * nx + x;
                let w = 1e-9 * (1.0 + ((x * 3 + y * 5) % 11) as f64);
                if x + 1 < nx {
                    link(&mut s, i, i + 1, w);
                }
                if y + 1 < ny {
                    link(&mut s, i + nx, i, w);
                }
            }
        }
        // two channels between the same pair of domains
        link(&mut s, 0, 1, 2e-9);
        for i in 0..n {
            s.rhs[i] = ((i as f64) * 0.37).sin() * 1e-12;
        }
        let mut direct = DirectSolver::default();
        let mut x = vec![0.0; n];
        direct.solve(&s, &mut x).unwrap();
        let mut y = vec![0.0; n];
        SpdSystem::apply(&s.diag, &s.couplings, &x, &mut y);
        let xm = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            assert!(
                (y[i] - s.rhs[i]).abs() <= 1e-10 * s.diag[i] * xm,
                "residual {} at {i}",
                y[i] - s.rhs[i]
            );
        }
        let mut xc = vec![0.0; n];
        s.solve(&mut xc, 1e-13, 1.0, 100 * n).unwrap();
        for i in 0..n {
            assert!((xc[i] - x[i]).abs() <= 1e-9 * xm, "{} vs {}", xc[i], x[i]);
        }
        // new values, same pattern: no new analysis, the new solution
        for c in &mut s.couplings {
            c.2 *= 2.0;
        }
        for i in 0..n {
            s.diag[i] *= 2.0;
        }
        let mut x2 = vec![0.0; n];
        direct.solve(&s, &mut x2).unwrap();
        assert_eq!(direct.analyses, 1);
        for i in 0..n {
            assert!((x2[i] - 0.5 * x[i]).abs() <= 1e-9 * xm);
        }
        // a changed pattern is analysed again
        s.couplings.pop();
        s.diag[0] -= 4e-9;
        s.diag[1] -= 4e-9;
        direct.solve(&s, &mut x2).unwrap();
        assert_eq!(direct.analyses, 2);
    }

    /// A grid network without node `hole` (`None`: the whole grid), unknowns named by key
    /// `7 i + 3` of their grid index `i`.
    fn grid_without(nx: usize, ny: usize, hole: Option<usize>) -> (SpdSystem, Vec<u32>) {
        let index: Vec<Option<usize>> = {
            let mut u = 0;
            (0..nx * ny)
                .map(|i| {
                    (Some(i) != hole).then(|| {
                        u += 1;
                        u - 1
                    })
                })
                .collect()
        };
        let n = index.iter().flatten().count();
        let mut s = SpdSystem::default();
        s.reset(n);
        let mut keys = vec![0u32; n];
        for (i, u) in index.iter().enumerate() {
            if let Some(u) = *u {
                s.diag[u] = 1e-16;
                s.rhs[u] = ((i as f64) * 0.37).sin() * 1e-12;
                keys[u] = 7 * i as u32 + 3;
            }
        }
        for y in 0..ny {
            for x in 0..nx {
                let i = y * nx + x;
                let mut link = |j: usize| {
                    if let (Some(a), Some(b)) = (index[i], index[j]) {
                        let w = 1e-9 * (1.0 + ((x * 3 + y * 5) % 11) as f64);
                        s.couplings.push((a as u32, b as u32, w));
                        s.diag[a] += w;
                        s.diag[b] += w;
                    }
                };
                if x + 1 < nx {
                    link(i + 1);
                }
                if y + 1 < ny {
                    link(i + nx);
                }
            }
        }
        (s, keys)
    }

    fn assert_solves(s: &SpdSystem, x: &[f64]) {
        let mut y = vec![0.0; x.len()];
        SpdSystem::apply(&s.diag, &s.couplings, x, &mut y);
        let xm = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..x.len() {
            assert!((y[i] - s.rhs[i]).abs() <= 1e-10 * s.diag[i] * xm);
        }
    }

    /// A changed pattern whose unknowns keep their keys reuses the last elimination order (no
    /// fresh ordering) and still solves the system; without keys a fresh ordering is made.
    #[test]
    fn a_changed_pattern_carries_the_order_over_by_key() {
        let (nx, ny) = (30, 20);
        let (s1, k1) = grid_without(nx, ny, None);
        let (s2, k2) = grid_without(nx, ny, Some(317));
        let mut direct = DirectSolver::default();
        let mut x = vec![0.0; s1.diag.len()];
        direct.solve_keyed(&s1, Some(&k1), &mut x).unwrap();
        assert_solves(&s1, &x);
        let fresh = direct.symbolic.as_ref().unwrap().len_val();
        let mut x2 = vec![0.0; s2.diag.len()];
        direct.solve_keyed(&s2, Some(&k2), &mut x2).unwrap();
        assert_solves(&s2, &x2);
        assert_eq!((direct.analyses, direct.orderings), (2, 1));
        // the carried order's fill is that of a fresh ordering of nearly the same graph
        let carried = direct.symbolic.as_ref().unwrap().len_val();
        assert!(
            carried as f64 <= 1.1 * fresh as f64,
            "{carried} against {fresh}"
        );
        let mut plain = DirectSolver::default();
        plain.solve(&s1, &mut x).unwrap();
        plain.solve(&s2, &mut x2).unwrap();
        assert_eq!((plain.analyses, plain.orderings), (2, 2));
    }

    /// A 1D chain with a known solution, solved three times with one analysis, then with one
    /// coupling fewer (a new analysis); an indefinite matrix is refused.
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
        let mut chol = DirectSolver::default();
        let mut x = vec![0.0; n];
        for _ in 0..3 {
            chol.solve(&sys, &mut x).unwrap();
            for i in 0..n {
                assert!((x[i] - exact[i]).abs() < 1e-9 * exact[i], "{i}: {}", x[i]);
            }
        }
        assert_eq!(chol.analyses, 1);
        // a clone is a fresh solver that gives the same solution
        let mut fresh = chol.clone();
        assert_eq!(fresh.analyses, 0);
        let mut y = vec![0.0; n];
        fresh.solve(&sys, &mut y).unwrap();
        assert_eq!(x, y);
        sys.couplings.pop();
        sys.diag[n - 2] -= w;
        sys.diag[n - 1] -= w;
        chol.solve(&sys, &mut x).unwrap();
        assert_eq!(chol.analyses, 2);
        // an indefinite matrix is refused
        sys.diag[3] = -1.0;
        assert_eq!(
            chol.solve(&sys, &mut x),
            Err(DirectError::NotPositiveDefinite)
        );
    }

    #[test]
    fn direct_solve_rejects_an_indefinite_matrix() {
        let mut s = SpdSystem::default();
        s.reset(2);
        s.diag[0] = 1.0;
        s.diag[1] = 1.0;
        s.couplings.push((0, 1, 2.0));
        let mut x = vec![0.0; 2];
        assert_eq!(
            DirectSolver::default().solve(&s, &mut x),
            Err(DirectError::NotPositiveDefinite)
        );
    }
}
