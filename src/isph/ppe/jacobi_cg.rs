//! Jacobi-preconditioned CG (`PpeSolver::JacobiCg`), warm-started from the last pressure.

use super::{Ppe, SolveStats, MIN_LEN};
use crate::sph::par;
use rayon::prelude::*;

impl Ppe {
    /// Jacobi-preconditioned CG from the initial guess in `sol`; ‖b − A x‖ ≤ tol ‖b‖.
    pub fn solve_cg(&mut self, tol: f64, max_iter: usize) -> SolveStats {
        let n = self.n;
        let bnorm = match self.rhs_norm() {
            Ok(b) => b,
            Err(done) => return done,
        };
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
        // a NaN residual stays in the loop, which then reports the failure
        while rr.is_nan() || rr.sqrt() > tol * bnorm {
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
                sol[..n].par_iter_mut().zip(r[..n].par_iter_mut()).zip(z[..n].par_iter_mut()).enumerate().with_min_len(MIN_LEN).for_each(
                    |(i, ((xi, ri), zi))| {
                        *xi += alpha * d[i];
                        *ri -= alpha * q[i];
                        *zi = *ri / diag[i];
                    },
                );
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
