//! The pressure Poisson equation as a sparse symmetric positive definite system A p = b
//! (Brookshaw rows of eq. (25) with the Dirichlet particles eliminated and wall ghosts folded
//! onto their sources), stored row-wise with a fixed stride (ELLPACK: each row written by one
//! worker), solved by Jacobi-preconditioned CG warm-started from the last pressure.
//! All reductions go through `sph::par::sum`: bit-identical on any thread count.

use crate::sph::neighbours::MAX_NEIGHBOURS;
use crate::sph::par;
use rayon::prelude::*;

#[derive(Default, Clone)]
pub struct Ppe {
    pub n: usize,
    pub diag: Vec<f64>,
    pub cols: Vec<u32>,
    pub vals: Vec<f64>,
    pub count: Vec<u32>,
    pub rhs: Vec<f64>,
    pub sol: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    q: Vec<f64>,
    partials: Vec<f64>,
}

/// Outcome of a solve.
#[derive(Clone, Copy, Debug)]
pub struct SolveStats {
    pub iterations: usize,
    pub relative_residual: f64,
    pub converged: bool,
}

impl Ppe {
    /// Size the buffers for n unknowns (grows only).
    pub fn resize(&mut self, n: usize) {
        self.n = n;
        for v in [&mut self.diag, &mut self.rhs, &mut self.sol, &mut self.r, &mut self.z, &mut self.d, &mut self.q] {
            if v.len() < n {
                v.resize(n, 0.0);
            }
        }
        if self.count.len() < n {
            self.count.resize(n, 0);
        }
        if self.cols.len() < n * MAX_NEIGHBOURS {
            self.cols.resize(n * MAX_NEIGHBOURS, 0);
            self.vals.resize(n * MAX_NEIGHBOURS, 0.0);
        }
    }

    /// y = A x for row i.
    #[inline]
    fn row_times(&self, i: usize, x: &[f64]) -> f64 {
        let base = i * MAX_NEIGHBOURS;
        let m = self.count[i] as usize;
        let mut s = self.diag[i] * x[i];
        for (c, v) in self.cols[base..base + m].iter().zip(&self.vals[base..base + m]) {
            s += v * x[*c as usize];
        }
        s
    }

    /// Number of stored off-diagonal entries.
    pub fn nnz(&self) -> usize {
        self.count[..self.n].iter().map(|&c| c as usize).sum::<usize>() + self.n
    }

    /// Jacobi-preconditioned CG from the initial guess in `sol`; ‖b − A x‖ ≤ tol ‖b‖.
    pub fn solve_cg(&mut self, tol: f64, max_iter: usize) -> SolveStats {
        let n = self.n;
        const MIN_LEN: usize = 512;
        let bnorm = par::sum(&mut self.partials, n, |i| self.rhs[i] * self.rhs[i]).sqrt();
        if n == 0 || bnorm == 0.0 {
            self.sol[..n].iter_mut().for_each(|x| *x = 0.0);
            return SolveStats { iterations: 0, relative_residual: 0.0, converged: true };
        }
        {
            let mut r = std::mem::take(&mut self.r);
            let me = &*self;
            r[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, ri)| {
                *ri = me.rhs[i] - me.row_times(i, &me.sol);
            });
            self.r = r;
        }
        {
            let (r, z, d, diag) = (&self.r, &mut self.z, &mut self.d, &self.diag);
            z[..n].par_iter_mut().zip(d[..n].par_iter_mut()).enumerate().with_min_len(MIN_LEN).for_each(|(i, (zi, di))| {
                *zi = r[i] / diag[i];
                *di = *zi;
            });
        }
        let mut rz = par::sum(&mut self.partials, n, |i| self.r[i] * self.z[i]);
        let mut rr = par::sum(&mut self.partials, n, |i| self.r[i] * self.r[i]);
        let mut it = 0;
        while rr.sqrt() > tol * bnorm {
            if it >= max_iter || !rr.is_finite() {
                return SolveStats { iterations: it, relative_residual: rr.sqrt() / bnorm, converged: false };
            }
            {
                let mut q = std::mem::take(&mut self.q);
                let me = &*self;
                q[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, qi)| {
                    *qi = me.row_times(i, &me.d);
                });
                self.q = q;
            }
            let dq = par::sum(&mut self.partials, n, |i| self.d[i] * self.q[i]);
            let alpha = rz / dq;
            {
                let (sol, r, z, d, q, diag) = (&mut self.sol, &mut self.r, &mut self.z, &self.d, &self.q, &self.diag);
                sol[..n]
                    .par_iter_mut()
                    .zip(r[..n].par_iter_mut())
                    .zip(z[..n].par_iter_mut())
                    .enumerate()
                    .with_min_len(MIN_LEN)
                    .for_each(|(i, ((xi, ri), zi))| {
                        *xi += alpha * d[i];
                        *ri -= alpha * q[i];
                        *zi = *ri / diag[i];
                    });
            }
            let rz_new = par::sum(&mut self.partials, n, |i| self.r[i] * self.z[i]);
            rr = par::sum(&mut self.partials, n, |i| self.r[i] * self.r[i]);
            let beta = rz_new / rz;
            rz = rz_new;
            {
                let (d, z) = (&mut self.d, &self.z);
                d[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, di)| {
                    *di = z[i] + beta * *di;
                });
            }
            it += 1;
        }
        SolveStats { iterations: it, relative_residual: rr.sqrt() / bnorm, converged: true }
    }
}
