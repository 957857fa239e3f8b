//! Jacobi-preconditioned conjugate gradients for the backward-Euler pressure system.
//!
//! The system `(V_i / K_f) P_i + dt sum_j c_ij (P_i - P_j) = b_i` over the stiff domains is
//! symmetric positive definite (a network Laplacian plus a positive diagonal), so conjugate
//! gradients converge; the Jacobi preconditioner takes out the large spread of domain volumes
//! (a borehole is 10^4 times a pore). The matrix is applied matrix-free from the list of
//! couplings, which is rebuilt without allocation each step. Kept here rather than taken from a
//! sparse-algebra crate: the whole solver is this one loop over our own channel list.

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
}
