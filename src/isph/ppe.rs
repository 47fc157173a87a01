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

/// The sparse direct alternative: faer's supernodal/simplicial LLᵀ (AMD ordering), factorised
/// sequentially (isph ppe-solver-findings: faer's parallel supernodal factorisation was slower
/// here). The pattern changes every step, so the symbolic analysis is redone each step.
#[derive(Default, Clone)]
pub struct Direct {
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    val: Vec<f64>,
    row: Vec<(u32, f64)>,
}

impl Direct {
    /// Solve A x = b of `ppe` (result in ppe.sol). Err(message) if the factorisation fails.
    pub fn solve(&mut self, ppe: &mut Ppe) -> Result<(), String> {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
        use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
        use faer::{Conj, Par, Side};
        let n = ppe.n;
        if n == 0 {
            return Ok(());
        }
        // lower triangle, column c = row c of the symmetric A: entries with row index ≥ c
        self.col_ptr.clear();
        self.row_idx.clear();
        self.val.clear();
        self.col_ptr.push(0);
        for r in 0..n {
            self.row.clear();
            self.row.push((r as u32, ppe.diag[r]));
            let base = r * MAX_NEIGHBOURS;
            for m in 0..ppe.count[r] as usize {
                let c = ppe.cols[base + m];
                if c as usize > r {
                    self.row.push((c, ppe.vals[base + m]));
                }
            }
            self.row.sort_unstable_by_key(|e| e.0);
            let mut last = u32::MAX;
            for &(c, v) in &self.row {
                if c == last {
                    *self.val.last_mut().unwrap() += v;
                } else {
                    self.row_idx.push(c);
                    self.val.push(v);
                    last = c;
                }
            }
            self.col_ptr.push(self.row_idx.len() as u32);
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let a = SparseColMatRef::new(sym, &self.val);
        let symbolic = factorize_symbolic_cholesky(sym, Side::Lower, SymmetricOrdering::Amd, Default::default())
            .map_err(|e| format!("symbolic factorisation: {e:?}"))?;
        let mut l = vec![0.0f64; symbolic.len_val()];
        let mut buf = MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
        let llt = symbolic
            .factorize_numeric_llt::<f64>(&mut l, a, Side::Lower, Default::default(), Par::Seq, MemStack::new(&mut buf), Default::default())
            .map_err(|e| format!("numeric factorisation: {e:?}"))?;
        ppe.sol[..n].copy_from_slice(&ppe.rhs[..n]);
        let mut buf2 = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        let rhs = faer::MatMut::from_column_major_slice_mut(&mut ppe.sol[..n], n, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut buf2));
        Ok(())
    }
}

impl Ppe {
    /// ‖b − A x‖ / ‖b‖ of the current solution.
    pub fn relative_residual(&mut self) -> f64 {
        let n = self.n;
        let bnorm = par::sum(&mut self.partials, n, |i| self.rhs[i] * self.rhs[i]).sqrt();
        if bnorm == 0.0 {
            return 0.0;
        }
        let mut p = std::mem::take(&mut self.partials);
        let me = &*self;
        let r = par::sum(&mut p, n, |i| {
            let e = me.rhs[i] - me.row_times(i, &me.sol);
            e * e
        });
        self.partials = p;
        r.sqrt() / bnorm
    }
}
