//! The pressure Poisson equation as a sparse symmetric positive definite system A p = b
//! (Brookshaw rows of eq. (25) with the Dirichlet particles eliminated and wall ghosts folded
//! onto their sources), stored row-wise with a fixed stride (ELLPACK: each row written by one
//! worker), then solved by one of
//! - `Ppe::solve_pcg`: the rows compacted (sorted, duplicates merged) and renumbered, and CG
//!   warm-started from the last pressure, preconditioned by a two-level cycle (hybrid
//!   Gauss-Seidel smoothing around an exact solve on the unknowns aggregated by small cells)
//!   or by IC(0);
//! - `Ppe::solve_cg`: Jacobi-preconditioned CG on the ELLPACK rows;
//! - `Direct`: faer's sparse Cholesky.
//!
//! All reductions are summed by fixed chunks in a fixed order and every parallel block is
//! fixed by the row count, never by the thread count: bit-identical on any thread count.

use crate::sph::neighbours::MAX_NEIGHBOURS;
use crate::sph::par;
use crate::sph::par::SharedMut;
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
    /// Positions of the unknowns (for the aggregation of `Precond::TwoLevel`).
    pub px: Vec<f64>,
    pub py: Vec<f64>,
    pcg: Pcg,
    two: TwoLevel,
}

/// Preconditioner of `Ppe::solve_pcg`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Precond {
    /// Incomplete Cholesky IC(0) (the factor keeps the pattern of A), natural order,
    /// sequential sweeps.
    Ic0,
    /// Two-level: the unknowns renumbered by square cells of side `cells` (units of px, py;
    /// numbered along the longer side of their bounding box), each cell one aggregate;
    /// forward hybrid Gauss-Seidel, coarse correction A_c⁻¹ = (Pᵀ A P)⁻¹ with P piecewise
    /// constant (exact skyline Cholesky), backward hybrid Gauss-Seidel: a symmetric positive
    /// definite preconditioner. Hybrid: Gauss-Seidel inside fixed blocks of `GS_CHUNK` rows,
    /// Jacobi between blocks (parallel, thread-count independent).
    TwoLevel { cells: f64 },
    /// As TwoLevel with one damped Jacobi sweep (weight ω) before and after the coarse
    /// correction instead of Gauss-Seidel.
    TwoLevelJacobi { cells: f64, omega: f64 },
}

/// Column window of the bitmap merge in `Pcg::compact`.
const WINDOW: usize = 512;

/// Rows of one Gauss-Seidel block of the hybrid smoother.
pub const GS_CHUNK: usize = 512;

/// Compressed sparse rows of the symmetric PPE matrix (all of it, diagonal included).
#[derive(Default, Clone)]
struct Csr {
    ptr: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f64>,
    /// Slot of the diagonal in each row (the lower part is ptr[i]..dpos[i]).
    dpos: Vec<u32>,
}

/// The renumbered system of `solve_pcg` and its preconditioner; reused step after step.
#[derive(Default, Clone)]
struct Pcg {
    csr: Csr,
    /// old (assembly) index → new index, and back
    newof: Vec<u32>,
    oldof: Vec<u32>,
    b: Vec<f64>,
    x: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    q: Vec<f64>,
    w: Vec<f64>,
    /// 1 / aᵢᵢ
    dinv: Vec<f64>,
    /// IC(0): (I + L) D (I + L)ᵀ, L at the lower csr slots, D⁻¹ in `dic`
    lval: Vec<f64>,
    dic: Vec<f64>,
    mark: Vec<u32>,
    coarse: Coarse,
    partials: Vec<f64>,
}

/// The coarse level: aggregate c holds the new rows start[c]..start[c + 1]; A_c = Pᵀ A P as a
/// skyline (row c holds columns first[c]..=c at l[off[c]..off[c + 1]]), factorised in place.
#[derive(Default, Clone)]
struct Coarse {
    nc: usize,
    agg: Vec<u32>,
    start: Vec<u32>,
    cell: Vec<u32>,
    key: Vec<u32>,
    first: Vec<u32>,
    off: Vec<u32>,
    l: Vec<f64>,
    rc: Vec<f64>,
    /// A P by rows (fine row k: coarse columns ap_col[ap_ptr[k]..ap_ptr[k + 1]]), stride
    /// `AP_STRIDE`
    ap_col: Vec<u32>,
    ap_val: Vec<f64>,
    ap_cnt: Vec<u32>,
}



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

fn grow<T: Clone + Default>(v: &mut Vec<T>, n: usize) {
    if v.len() < n {
        v.resize(n, T::default());
    }
}

/// Σ over the row's slots p0..p1 of val·x[col], four partial sums (latency, not bandwidth,
/// bounds a single chain).
#[inline(always)]
fn dot(col: &[u32], val: &[f64], p0: usize, p1: usize, x: &[f64]) -> f64 {
    let (c, v) = (&col[p0..p1], &val[p0..p1]);
    let mut a = [0.0f64; 4];
    let (c4, cr) = c.split_at(c.len() & !3);
    let (v4, vr) = v.split_at(c4.len());
    for (cc, vv) in c4.chunks_exact(4).zip(v4.chunks_exact(4)) {
        for k in 0..4 {
            debug_assert!((cc[k] as usize) < x.len());
            // SAFETY: every column index is < n ≤ x.len() (built by `compact`).
            a[k] += vv[k] * unsafe { *x.get_unchecked(cc[k] as usize) };
        }
    }
    let mut t = 0.0;
    for (cc, vv) in cr.iter().zip(vr) {
        t += vv * unsafe { *x.get_unchecked(*cc as usize) };
    }
    (a[0] + a[1]) + (a[2] + a[3]) + t
}

/// As `dot`, for the columns lo.. of the row read from `x` shifted by lo.
#[inline(always)]
fn dot_shift(col: &[u32], val: &[f64], p0: usize, p1: usize, x: &[f64], lo: usize) -> f64 {
    let mut a = [0.0f64; 2];
    let (c, v) = (&col[p0..p1], &val[p0..p1]);
    let (c2, cr) = c.split_at(c.len() & !1);
    for (k, (cc, vv)) in c2.iter().zip(v).enumerate() {
        debug_assert!((*cc as usize) >= lo && (*cc as usize - lo) < x.len());
        // SAFETY: the caller passes slots whose columns lie in lo..lo + x.len().
        a[k & 1] += vv * unsafe { *x.get_unchecked(*cc as usize - lo) };
    }
    if let (Some(cc), Some(vv)) = (cr.first(), v.last()) {
        a[0] += vv * unsafe { *x.get_unchecked(*cc as usize - lo) };
    }
    a[0] + a[1]
}

/// # Safety
/// i in bounds, and the slot owned by the caller's worker.
#[inline]
unsafe fn at<T>(s: &SharedMut<T>, i: usize) -> *mut T {
    s.0.add(i)
}

/// Σ f(chunk) over the chunks of `par::CHUNK` indices, summed left to right (bit-identical on
/// any thread count); f may write the entries of its own chunk.
fn chunk_sum(partials: &mut Vec<f64>, n: usize, f: impl Fn(std::ops::Range<usize>) -> f64 + Sync) -> f64 {
    let chunks = n.div_ceil(par::CHUNK);
    grow(partials, chunks);
    partials[..chunks].par_iter_mut().enumerate().for_each(|(c, s)| {
        *s = f(c * par::CHUNK..((c + 1) * par::CHUNK).min(n));
    });
    partials[..chunks].iter().sum()
}

const MIN_LEN: usize = 512;

impl Csr {
    #[inline(always)]
    fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        dot(&self.col, &self.val, self.ptr[i] as usize, self.ptr[i + 1] as usize, x)
    }
}

impl Coarse {
    /// Cells of side `size` over the bounding box of (px, py), numbered along its longer side
    /// first; the unknowns sorted by cell (stable): newof/oldof, agg, start.
    fn order(&mut self, n: usize, px: &[f64], py: &[f64], size: f64, newof: &mut Vec<u32>, oldof: &mut Vec<u32>) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..n {
            x0 = x0.min(px[i]);
            x1 = x1.max(px[i]);
            y0 = y0.min(py[i]);
            y1 = y1.max(py[i]);
        }
        // (the neighbour search has bounded the extent already; cap the cell count anyway)
        let size = size.max((x1 - x0).max(y1 - y0) / 1.0e6);
        let ncx = ((x1 - x0) / size) as usize + 1;
        let ncy = ((y1 - y0) / size) as usize + 1;
        let ncell = ncx * ncy;
        grow(&mut self.key, n);
        for i in 0..n {
            let cx = (((px[i] - x0) / size) as usize).min(ncx - 1);
            let cy = (((py[i] - y0) / size) as usize).min(ncy - 1);
            self.key[i] = if ncx >= ncy { cx * ncy + cy } else { cy * ncx + cx } as u32;
        }
        self.cell.clear();
        self.cell.resize(ncell + 1, 0);
        for i in 0..n {
            self.cell[self.key[i] as usize + 1] += 1;
        }
        self.start.clear();
        self.start.push(0);
        for c in 0..ncell {
            let m = self.cell[c + 1];
            self.cell[c + 1] += self.cell[c];
            if m > 0 {
                self.start.push(self.cell[c + 1]);
            }
        }
        self.nc = self.start.len() - 1;
        grow(newof, n);
        grow(oldof, n);
        for i in 0..n {
            let k = &mut self.cell[self.key[i] as usize];
            newof[i] = *k;
            oldof[*k as usize] = i as u32;
            *k += 1;
        }
        grow(&mut self.agg, n);
        for c in 0..self.nc {
            for k in self.start[c]..self.start[c + 1] {
                self.agg[k as usize] = c as u32;
            }
        }
    }

    /// A P by rows, then A_c = Pᵀ (A P) on its skyline and its Cholesky factor in place.
    /// False if a row of A P has more than `AP_STRIDE` coarse columns.
    fn factor(&mut self, csr: &Csr, n: usize) -> bool {
        grow(&mut self.ap_col, n * AP_STRIDE);
        grow(&mut self.ap_val, n * AP_STRIDE);
        grow(&mut self.ap_cnt, n);
        let agg = &self.agg;
        let ok = self.ap_col[..n * AP_STRIDE]
            .par_chunks_mut(AP_STRIDE)
            .zip(self.ap_val[..n * AP_STRIDE].par_chunks_mut(AP_STRIDE))
            .zip(self.ap_cnt[..n].par_iter_mut())
            .enumerate()
            .with_min_len(64)
            .map(|(k, ((c, v), m))| {
                // the row's columns are sorted and agg is non-decreasing in the new numbering:
                // the columns of one aggregate are contiguous (and come out sorted)
                let mut cnt = 0usize;
                for p in csr.ptr[k] as usize..csr.ptr[k + 1] as usize {
                    let a = agg[csr.col[p] as usize];
                    if cnt > 0 && c[cnt - 1] == a {
                        v[cnt - 1] += csr.val[p];
                    } else {
                        if cnt == AP_STRIDE {
                            return false;
                        }
                        c[cnt] = a;
                        v[cnt] = csr.val[p];
                        cnt += 1;
                    }
                }
                *m = cnt as u32;
                true
            })
            .min()
            .unwrap_or(true);
        if !ok {
            return false;
        }
        let nc = self.nc;
        let (start, apc, apv, apn) = (&self.start, &self.ap_col, &self.ap_val, &self.ap_cnt);
        self.first.clear();
        self.first.extend((0..nc).map(|c| (start[c]..start[c + 1]).map(|k| apc[k as usize * AP_STRIDE]).min().unwrap_or(c as u32)));
        self.off.clear();
        self.off.push(0);
        let mut t = 0u32;
        for c in 0..nc {
            t += c as u32 - self.first[c] + 1;
            self.off.push(t);
        }
        self.l.clear();
        self.l.resize(t as usize, 0.0);
        {
            let lp = SharedMut(self.l.as_mut_ptr());
            let (first, off) = (&self.first, &self.off);
            (0..nc).into_par_iter().with_min_len(64).for_each(|c| {
                let (o, f) = (off[c] as usize, first[c] as usize);
                for k in start[c] as usize..start[c + 1] as usize {
                    let base = k * AP_STRIDE;
                    for q in base..base + apn[k] as usize {
                        let b = apc[q] as usize;
                        if b <= c {
                            // SAFETY: coarse row c owns l[off[c]..off[c + 1]]; f ≤ b ≤ c.
                            unsafe { *at(&lp, o + b - f) += apv[q] };
                        }
                    }
                }
            });
        }
        let (first, off, l) = (&self.first, &self.off, &mut self.l);
        for a in 0..nc {
            let (oa, fa) = (off[a] as usize, first[a] as usize);
            for b in fa..=a {
                let (ob, fb) = (off[b] as usize, first[b] as usize);
                let k0 = fa.max(fb);
                let mut s = l[oa + b - fa];
                let (ra, rb) = (&l[oa + k0 - fa..oa + b - fa], &l[ob + k0 - fb..ob + b - fb]);
                s -= ra.iter().zip(rb).map(|(x, y)| x * y).sum::<f64>();
                if b < a {
                    l[oa + b - fa] = s / l[ob + b - fb];
                } else {
                    // A_c is SPD (A SPD, P of full rank); guard against round-off anyway
                    l[oa + a - fa] = if s > 0.0 { s.sqrt() } else { f64::MIN_POSITIVE.sqrt() };
                }
            }
        }
        grow(&mut self.rc, nc);
        true
    }

    /// rc ← A_c⁻¹ rc.
    fn solve(&mut self) {
        let (first, off, l, x) = (&self.first, &self.off, &self.l, &mut self.rc);
        for a in 0..self.nc {
            let (oa, fa) = (off[a] as usize, first[a] as usize);
            let s = x[a] - l[oa..oa + a - fa].iter().zip(&x[fa..a]).map(|(u, v)| u * v).sum::<f64>();
            x[a] = s / l[oa + a - fa];
        }
        for a in (0..self.nc).rev() {
            let (oa, fa) = (off[a] as usize, first[a] as usize);
            let xa = x[a] / l[oa + a - fa];
            x[a] = xa;
            for (xk, lk) in x[fa..a].iter_mut().zip(&l[oa..oa + a - fa]) {
                *xk -= lk * xa;
            }
        }
    }
}

/// Forward hybrid Gauss-Seidel sweep on A x = b from x = 0.
fn gs_forward_zero(csr: &Csr, dinv: &[f64], n: usize, b: &[f64], x: &mut [f64]) {
    x[..n].par_chunks_mut(GS_CHUNK).enumerate().for_each(|(c, out)| {
        let lo = c * GS_CHUNK;
        for i in lo..lo + out.len() {
            let (p0, dp) = (csr.ptr[i] as usize, csr.dpos[i] as usize);
            // columns lo..i of the row (the rest of x is still 0)
            let pl = p0 + csr.col[p0..dp].partition_point(|&j| (j as usize) < lo);
            let s = b[i] - dot_shift(&csr.col, &csr.val, pl, dp, out, lo);
            out[i - lo] = s * dinv[i];
        }
    });
}

/// Backward hybrid Gauss-Seidel sweep on A x = b: x_out starts as x_in; inside a block the
/// sweep uses its own new values, across blocks those of x_in.
fn gs_backward(csr: &Csr, dinv: &[f64], n: usize, b: &[f64], x_in: &[f64], x_out: &mut [f64]) {
    x_out[..n].par_chunks_mut(GS_CHUNK).enumerate().for_each(|(c, out)| {
        let lo = c * GS_CHUNK;
        let hi = lo + out.len();
        out.copy_from_slice(&x_in[lo..hi]);
        for i in (lo..hi).rev() {
            let (p0, p1) = (csr.ptr[i] as usize, csr.ptr[i + 1] as usize);
            let row = &csr.col[p0..p1];
            let pl = p0 + row.partition_point(|&j| (j as usize) < lo);
            let ph = p0 + row.partition_point(|&j| (j as usize) < hi);
            let s = b[i]
                - dot(&csr.col, &csr.val, p0, pl, x_in)
                - dot_shift(&csr.col, &csr.val, pl, ph, out, lo)
                - dot(&csr.col, &csr.val, ph, p1, x_in);
            out[i - lo] += s * dinv[i];
        }
    });
}

impl Pcg {
    /// The ELLPACK rows of `e` renumbered by newof (identity if `renumber` is false), sorted,
    /// duplicates (a neighbour and its wall ghost) merged, diagonal inline. One parallel pass:
    /// each row gets as many slots as it has raw entries + 1; the slots freed by merging are
    /// filled with explicit zeros on the diagonal column, right after the diagonal.
    fn compact(&mut self, e: &Ppe, renumber: bool) {
        let n = e.n;
        let s = MAX_NEIGHBOURS;
        const _: () = assert!(MAX_NEIGHBOURS < 127);
        assert!(n < 1 << 25, "PPE of {n} unknowns: more than the 2^25 the compacted rows index");
        let csr = &mut self.csr;
        csr.ptr.clear();
        csr.ptr.push(0);
        let mut t = 0u32;
        for k in 0..n {
            let old = if renumber { self.oldof[k] as usize } else { k };
            t += e.count[old] + 1;
            csr.ptr.push(t);
        }
        let nnz = t as usize;
        grow(&mut csr.col, nnz);
        grow(&mut csr.val, nnz);
        grow(&mut csr.dpos, n);
        grow(&mut self.dinv, n);
        grow(&mut self.b, n);
        grow(&mut self.x, n);
        let (pc, pv, pd) = (SharedMut(csr.col.as_mut_ptr()), SharedMut(csr.val.as_mut_ptr()), SharedMut(csr.dpos.as_mut_ptr()));
        let ptr = &csr.ptr;
        let (oldof, newof) = (&self.oldof, &self.newof);
        let (count, cols, vals, diag, rhs, sol) = (&e.count, &e.cols, &e.vals, &e.diag, &e.rhs, &e.sol);
        const ROWS: usize = 64;
        self.dinv[..n]
            .par_chunks_mut(ROWS)
            .zip(self.b[..n].par_chunks_mut(ROWS).zip(self.x[..n].par_chunks_mut(ROWS)))
            .enumerate()
            .for_each(|(ch, (dinv, (bs, xs)))| {
                // a row's columns lie within a short window (the renumbering is local): a bitmap
                // over the window sorts and merges them; a sort where the window is too wide
                let mut bits = [0u64; WINDOW / 64];
                let mut acc = [0.0f64; WINDOW];
                let mut keys = [0u32; MAX_NEIGHBOURS];
                for (kk, (di, (bk, xk))) in dinv.iter_mut().zip(bs.iter_mut().zip(xs.iter_mut())).enumerate() {
                    let k = ch * ROWS + kk;
                    let r = if renumber { oldof[k] as usize } else { k };
                    let base = r * s;
                    let m = count[r] as usize;
                    let (rc, rv) = (&cols[base..base + m], &vals[base..base + m]);
                    let map = |c: u32| if renumber { newof[c as usize] } else { c };
                    let (mut lo, mut hi) = (k as u32, k as u32);
                    for (key, &c) in keys.iter_mut().zip(rc) {
                        let c = map(c);
                        *key = c;
                        lo = lo.min(c);
                        hi = hi.max(c);
                    }
                    let mut o = ptr[k] as usize;
                    let end = ptr[k + 1] as usize;
                    // SAFETY: new row k owns the slots ptr[k]..ptr[k + 1] (m + 1 of them); at
                    // most m + 1 distinct columns are written, the rest is padding.
                    unsafe {
                        let emit = |c: u32, v: f64, o: &mut usize| {
                            if c as usize == k {
                                pd.write(k, *o as u32);
                            }
                            pc.write(*o, c);
                            pv.write(*o, v);
                            *o += 1;
                        };
                        if ((hi - lo) as usize) < WINDOW {
                            let mut put = |c: u32, v: f64| {
                                let p = (c - lo) as usize;
                                let (w, b) = (p / 64, 1u64 << (p % 64));
                                if bits[w] & b == 0 {
                                    bits[w] |= b;
                                    acc[p] = v;
                                } else {
                                    acc[p] += v;
                                }
                            };
                            for (&c, &v) in keys[..m].iter().zip(rv) {
                                put(c, v);
                            }
                            put(k as u32, diag[r]);
                            let words = ((hi - lo) as usize) / 64 + 1;
                            for w in 0..words {
                                let mut x = bits[w];
                                bits[w] = 0;
                                while x != 0 {
                                    let p = w * 64 + x.trailing_zeros() as usize;
                                    x &= x - 1;
                                    emit(lo + p as u32, acc[p], &mut o);
                                }
                            }
                        } else {
                            // keys: column·128 + slot (n < 2²⁵)
                            for (a, key) in keys[..m].iter_mut().enumerate() {
                                *key = *key << 7 | a as u32;
                            }
                            keys[m] = (k as u32) << 7 | 127;
                            let ks = &mut keys[..m + 1];
                            ks.sort_unstable();
                            let mut last = u32::MAX;
                            for &key in ks.iter() {
                                let c = key >> 7;
                                let v = if key & 127 == 127 { diag[r] } else { rv[(key & 127) as usize] };
                                if c == last {
                                    *at(&pv, o - 1) += v;
                                } else {
                                    emit(c, v, &mut o);
                                    last = c;
                                }
                            }
                        }
                        // padding: zeros on the last column (the row stays sorted)
                        let lastc = *at(&pc, o - 1);
                        while o < end {
                            pc.write(o, lastc);
                            pv.write(o, 0.0);
                            o += 1;
                        }
                    }
                    *di = 1.0 / diag[r];
                    *bk = rhs[r];
                    *xk = sol[r];
                }
            });
    }

    /// IC(0) in LDLᵀ form (sequential). A pivot that is not positive (impossible for the
    /// M-matrix of the Brookshaw rows, but guarded) is replaced by aᵢᵢ.
    fn factor_ic0(&mut self, n: usize) {
        let Csr { ptr, col, val, dpos } = &self.csr;
        grow(&mut self.lval, ptr[n] as usize);
        grow(&mut self.dic, n);
        grow(&mut self.mark, n);
        let (lval, dic, mark) = (&mut self.lval, &mut self.dic, &mut self.mark);
        for i in 0..n {
            let (a, dp) = (ptr[i] as usize, dpos[i] as usize);
            for p in a..dp {
                mark[col[p] as usize] = p as u32 + 1;
            }
            // t_ik = a_ik − Σ_{j<k} t_ij L_kj, kept in lval during the row
            for p in a..dp {
                let k = col[p] as usize;
                let mut t = val[p];
                for q in ptr[k] as usize..dpos[k] as usize {
                    let m = mark[col[q] as usize];
                    if m != 0 {
                        t -= lval[m as usize - 1] * lval[q];
                    }
                }
                lval[p] = t;
            }
            let mut di = val[dp];
            for p in a..dp {
                let k = col[p] as usize;
                mark[k] = 0;
                let l = lval[p] * dic[k];
                di -= l * lval[p];
                lval[p] = l;
            }
            if !(di > 0.0 && di.is_finite()) {
                di = val[dp];
            }
            dic[i] = 1.0 / di;
        }
    }

    /// z = M⁻¹ r.
    fn precondition(&mut self, kind: Precond, n: usize) {
        let (csr, r, z, w) = (&self.csr, &self.r, &mut self.z, &mut self.w);
        match kind {
            Precond::TwoLevelJacobi { omega, .. } => {
                let (dinv, c) = (&self.dinv, &mut self.coarse);
                // z1 = ω D⁻¹ r; w = r − A z1, restricted
                z[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(k, zk)| *zk = omega * dinv[k] * r[k]);
                let (start, zz) = (&c.start, &*z);
                let wp = SharedMut(w.as_mut_ptr());
                c.rc[..c.nc].par_iter_mut().enumerate().with_min_len(64).for_each(|(a, rc)| {
                    let mut s = 0.0;
                    for k in start[a] as usize..start[a + 1] as usize {
                        let t = r[k] - csr.row_dot(k, zz);
                        // SAFETY: aggregate a owns its rows start[a]..start[a + 1].
                        unsafe { wp.write(k, t) };
                        s += t;
                    }
                    *rc = s;
                });
                c.solve();
                // z += P e + ω D⁻¹ (w − A P e)
                let (rc, apc, apv, apn) = (&c.rc, &c.ap_col, &c.ap_val, &c.ap_cnt);
                let (agg, ww) = (&c.agg, &*w);
                z[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(k, zk)| {
                    let b = k * AP_STRIDE;
                    let mut ape = 0.0;
                    for q in b..b + apn[k] as usize {
                        ape += apv[q] * rc[apc[q] as usize];
                    }
                    *zk += rc[agg[k] as usize] + omega * dinv[k] * (ww[k] - ape);
                });
            }
            Precond::Ic0 => {
                let (lval, dic) = (&self.lval, &self.dic);
                let Csr { ptr, col, dpos, .. } = csr;
                for i in 0..n {
                    let s = r[i] - dot(col, lval, ptr[i] as usize, dpos[i] as usize, w);
                    w[i] = s;
                    z[i] = s * dic[i];
                }
                for i in (0..n).rev() {
                    let zi = z[i];
                    for p in ptr[i] as usize..dpos[i] as usize {
                        z[col[p] as usize] -= lval[p] * zi;
                    }
                }
            }
            Precond::TwoLevel { .. } => {
                let (dinv, c) = (&self.dinv, &mut self.coarse);
                let tt0 = std::time::Instant::now();
                gs_forward_zero(csr, dinv, n, r, z);
                let tt1 = std::time::Instant::now();
                // residual, restricted to the aggregates (contiguous rows)
                let (start, zz) = (&c.start, &*z);
                c.rc[..c.nc].par_iter_mut().enumerate().with_min_len(64).for_each(|(a, rc)| {
                    let mut s = 0.0;
                    for k in start[a] as usize..start[a + 1] as usize {
                        s += r[k] - csr.row_dot(k, zz);
                    }
                    *rc = s;
                });
                let tt2 = std::time::Instant::now();
                c.solve();
                let tt3 = std::time::Instant::now();
                let (agg, rc) = (&c.agg, &c.rc);
                w[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(k, wk)| *wk = zz[k] + rc[agg[k] as usize]);
                let tt4 = std::time::Instant::now();
                gs_backward(csr, dinv, n, r, w, z);
                let tt5 = std::time::Instant::now();
                if std::env::var_os("PPE_DEBUG").is_some() {
                    let f = |a: std::time::Instant, b: std::time::Instant| (b - a).as_secs_f64() * 1e3;
                    eprintln!("  fwd {:.3} res {:.3} coarse {:.3} prol {:.3} bwd {:.3}", f(tt0, tt1), f(tt1, tt2), f(tt2, tt3), f(tt3, tt4), f(tt4, tt5));
                }
            }
        }
    }
}

impl Ppe {
    /// CG preconditioned by `kind` from the initial guess in `sol`, to ‖b − A x‖ ≤ tol ‖b‖
    /// (checked on the true residual at the end). Renumbers (TwoLevel), compacts and sets up
    /// the preconditioner first. No allocation once the buffers have grown.
    pub fn solve_pcg(&mut self, kind: Precond, tol: f64, max_iter: usize) -> SolveStats {
        let mut g = std::mem::take(&mut self.pcg);
        let stats = g.solve(self, kind, tol, max_iter);
        self.pcg = g;
        stats
    }
}

impl Pcg {
    fn solve(&mut self, e: &mut Ppe, kind: Precond, tol: f64, max_iter: usize) -> SolveStats {
        let n = e.n;
        let t0 = std::time::Instant::now();
        let renumber = !matches!(kind, Precond::Ic0);
        if let Precond::TwoLevel { cells } | Precond::TwoLevelJacobi { cells, .. } = kind {
            self.coarse.order(n, &e.px, &e.py, cells, &mut self.newof, &mut self.oldof);
        }
        let t05 = std::time::Instant::now();
        self.compact(e, renumber);
        let t1 = std::time::Instant::now();
        if std::env::var_os("PPE_DEBUG").is_some() { eprintln!("order {:.2}", (t05 - t0).as_secs_f64() * 1e3); }
        let bnorm = par::sum(&mut self.partials, n, |i| self.b[i] * self.b[i]).sqrt();
        if n == 0 || bnorm == 0.0 {
            e.sol[..n].iter_mut().for_each(|x| *x = 0.0);
            return SolveStats { iterations: 0, relative_residual: 0.0, converged: true };
        }
        match kind {
            Precond::Ic0 => self.factor_ic0(n),
            Precond::TwoLevel { .. } | Precond::TwoLevelJacobi { .. } => {
                if !self.coarse.factor(&self.csr, n) {
                    return SolveStats { iterations: 0, relative_residual: f64::INFINITY, converged: false };
                }
            }
        }
        for v in [&mut self.r, &mut self.z, &mut self.d, &mut self.q, &mut self.w] {
            grow(v, n);
        }
        let t2 = std::time::Instant::now();
        let mut it = 0;
        let converged;
        let mut rr;
        loop {
            // r = b − A x (at the start, and to confirm convergence on the true residual)
            rr = {
                let (csr, b, x, rp) = (&self.csr, &self.b, &self.x, SharedMut(self.r.as_mut_ptr()));
                chunk_sum(&mut self.partials, n, |rg| {
                    let mut acc = 0.0;
                    for i in rg {
                        let ri = b[i] - csr.row_dot(i, x);
                        // SAFETY: each index is written by its own chunk only.
                        unsafe { rp.write(i, ri) };
                        acc += ri * ri;
                    }
                    acc
                })
            };
            if rr.sqrt() <= tol * bnorm {
                converged = true;
                break;
            }
            let mut rz = 0.0;
            let mut first = true;
            while rr.sqrt() > tol * bnorm {
                if it >= max_iter || !rr.is_finite() {
                    break;
                }
                self.precondition(kind, n);
                let (r, z) = (&self.r, &self.z);
                let rz_new = par::sum(&mut self.partials, n, |i| r[i] * z[i]);
                if first {
                    self.d[..n].copy_from_slice(&z[..n]);
                    first = false;
                } else {
                    let beta = rz_new / rz;
                    self.d[..n].par_iter_mut().zip(z[..n].par_iter()).with_min_len(MIN_LEN).for_each(|(di, zi)| *di = zi + beta * *di);
                }
                rz = rz_new;
                let dq = {
                    let (csr, d, qp) = (&self.csr, &self.d, SharedMut(self.q.as_mut_ptr()));
                    chunk_sum(&mut self.partials, n, |rg| {
                        let mut acc = 0.0;
                        for i in rg {
                            let v = csr.row_dot(i, d);
                            // SAFETY: each index is written by its own chunk only.
                            unsafe { qp.write(i, v) };
                            acc += d[i] * v;
                        }
                        acc
                    })
                };
                let alpha = rz / dq;
                rr = {
                    let (xp, rp, d, q) = (SharedMut(self.x.as_mut_ptr()), SharedMut(self.r.as_mut_ptr()), &self.d, &self.q);
                    chunk_sum(&mut self.partials, n, |rg| {
                        let mut acc = 0.0;
                        for i in rg {
                            // SAFETY: each index is read and written by its own chunk only.
                            unsafe {
                                *at(&xp, i) += alpha * d[i];
                                let ri = *at(&rp, i) - alpha * q[i];
                                *at(&rp, i) = ri;
                                acc += ri * ri;
                            }
                        }
                        acc
                    })
                };
                it += 1;
            }
            if it >= max_iter || !rr.is_finite() {
                converged = false;
                break;
            }
        }
        // back to the assembly numbering
        {
            let (x, newof) = (&self.x, &self.newof);
            e.sol[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, s)| {
                *s = if renumber { x[newof[i] as usize] } else { x[i] };
            });
        }
        if std::env::var_os("PPE_DEBUG").is_some() {
            let t3 = std::time::Instant::now();
            eprintln!(
                "pcg n {n} nnz {} nc {} compact {:.2} setup {:.2} iterate {:.2} ms ({it} it)",
                self.csr.ptr[n],
                self.coarse.nc,
                (t1 - t0).as_secs_f64() * 1e3,
                (t2 - t1).as_secs_f64() * 1e3,
                (t3 - t2).as_secs_f64() * 1e3
            );
        }
        SolveStats { iterations: it, relative_residual: rr.sqrt() / bnorm, converged }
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

/// The two-level preconditioned CG on the ELLPACK rows (no compaction): reused step after step.
#[derive(Default, Clone)]
struct TwoLevel {
    /// coarse index of each unknown; the unknowns of aggregate c: members[start[c]..start[c + 1]]
    agg: Vec<u32>,
    start: Vec<u32>,
    members: Vec<u32>,
    key: Vec<u32>,
    cell: Vec<u32>,
    nc: usize,
    /// A P by rows, stride `AP_STRIDE`, coarse columns ascending
    ap_col: Vec<u32>,
    ap_val: Vec<f64>,
    ap_cnt: Vec<u32>,
    /// A_c = Pᵀ A P, skyline: row c holds columns first[c]..=c at l[off[c]..off[c + 1]];
    /// factorised in place (LLᵀ)
    first: Vec<u32>,
    off: Vec<u32>,
    l: Vec<f64>,
    rc: Vec<f64>,
    dinv: Vec<f64>,
    /// the ELLPACK rows copied contiguous (the diagonal first; a neighbour and its ghost stay
    /// two entries): streams better than the fixed stride
    ptr: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    q: Vec<f64>,
    w: Vec<f64>,
    partials: Vec<f64>,
}

/// Most coarse columns in a row of A P (cells of 2 dx around a support of 3 dx: ≤ 4 × 4).
const AP_STRIDE: usize = 32;
/// Coarse-index window of the bitmap merge of a row of A P.
const AP_WINDOW: usize = 256;

#[inline(always)]
fn dot4(c: &[u32], v: &[f64], x: &[f64]) -> f64 {
    let mut a = [0.0f64; 4];
    let (c4, cr) = c.split_at(c.len() & !3);
    let (v4, vr) = v.split_at(c4.len());
    for (cc, vv) in c4.chunks_exact(4).zip(v4.chunks_exact(4)) {
        for k in 0..4 {
            debug_assert!((cc[k] as usize) < x.len());
            // SAFETY: every column index is an unknown (< n ≤ x.len()): built by the assembly.
            a[k] += vv[k] * unsafe { *x.get_unchecked(cc[k] as usize) };
        }
    }
    let mut t = 0.0;
    for (cc, vv) in cr.iter().zip(vr) {
        t += vv * unsafe { *x.get_unchecked(*cc as usize) };
    }
    (a[0] + a[1]) + (a[2] + a[3]) + t
}

#[inline(always)]
fn dense_dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0f64; 4];
    let (a4, ar) = a.split_at(a.len() & !3);
    let (b4, br) = b.split_at(a4.len());
    for (x, y) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let t: f64 = ar.iter().zip(br).map(|(x, y)| x * y).sum();
    (s[0] + s[1]) + (s[2] + s[3]) + t
}

impl Ppe {
}

/// Borrowed compressed rows (ptr, col, val).
#[derive(Clone, Copy)]
struct Rows<'a>(&'a [u32], &'a [u32], &'a [f64]);

impl Rows<'_> {
    /// (A x)ᵢ.
    #[inline(always)]
    fn row(&self, i: usize, x: &[f64]) -> f64 {
        let (a, b) = (self.0[i] as usize, self.0[i + 1] as usize);
        dot4(&self.1[a..b], &self.2[a..b], x)
    }
}

impl TwoLevel {
    /// Aggregates: square cells of side `size` over the bounding box of (px, py), numbered
    /// along its longer side first (a narrow skyline of A_c).
    fn aggregate(&mut self, n: usize, px: &[f64], py: &[f64], size: f64) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..n {
            x0 = x0.min(px[i]);
            x1 = x1.max(px[i]);
            y0 = y0.min(py[i]);
            y1 = y1.max(py[i]);
        }
        // (the neighbour search bounds the extent already; bound the cell count anyway)
        let size = size.max((x1 - x0).max(y1 - y0) / 1.0e6);
        let ncx = ((x1 - x0) / size) as usize + 1;
        let ncy = ((y1 - y0) / size) as usize + 1;
        let ncell = ncx * ncy;
        grow(&mut self.key, n);
        for i in 0..n {
            let cx = (((px[i] - x0) / size) as usize).min(ncx - 1);
            let cy = (((py[i] - y0) / size) as usize).min(ncy - 1);
            self.key[i] = if ncx >= ncy { cx * ncy + cy } else { cy * ncx + cx } as u32;
        }
        // counting sort by cell; empty cells dropped
        self.cell.clear();
        self.cell.resize(ncell + 1, 0);
        for i in 0..n {
            self.cell[self.key[i] as usize + 1] += 1;
        }
        self.start.clear();
        self.start.push(0);
        for c in 0..ncell {
            let m = self.cell[c + 1];
            self.cell[c + 1] += self.cell[c];
            if m > 0 {
                self.start.push(self.cell[c + 1]);
            }
        }
        self.nc = self.start.len() - 1;
        // cell → its slot cursor; members in index order within a cell
        grow(&mut self.members, n);
        grow(&mut self.agg, n);
        let mut nc = 0u32;
        let mut prev = u32::MAX;
        for c in 0..ncell {
            // reuse cell[c + 1] as the coarse index of cell c, cell[c] stays the cursor
            if self.cell[c + 1] != self.cell[c] {
                prev = nc;
                nc += 1;
            }
            let _ = prev;
        }
        let _ = nc;
        for i in 0..n {
            let k = self.key[i] as usize;
            let slot = self.cell[k];
            self.members[slot as usize] = i as u32;
            self.cell[k] += 1;
        }
        // coarse index of each member: walk the aggregates
        for c in 0..self.nc {
            for s in self.start[c]..self.start[c + 1] {
                self.agg[self.members[s as usize] as usize] = c as u32;
            }
        }
    }

    /// A P, A_c = Pᵀ A P and its Cholesky factor. False if a row of A P has more than
    /// `AP_STRIDE` coarse columns (cells far too small for the support).
    fn setup(&mut self, e: &Ppe) -> bool {
        let n = e.n;
        grow(&mut self.ap_col, n * AP_STRIDE);
        grow(&mut self.ap_val, n * AP_STRIDE);
        grow(&mut self.ap_cnt, n);
        grow(&mut self.dinv, n);
        self.ptr.clear();
        self.ptr.push(0);
        let mut t = 0u32;
        for k in 0..n {
            t += e.count[k] + 1;
            self.ptr.push(t);
        }
        grow(&mut self.col, t as usize);
        grow(&mut self.val, t as usize);
        let (pc, pv, ptr) = (SharedMut(self.col.as_mut_ptr()), SharedMut(self.val.as_mut_ptr()), &self.ptr);
        let agg = &self.agg;
        let ok = self.ap_col[..n * AP_STRIDE]
            .par_chunks_mut(AP_STRIDE * 64)
            .zip(self.ap_val[..n * AP_STRIDE].par_chunks_mut(AP_STRIDE * 64))
            .zip(self.ap_cnt[..n].par_chunks_mut(64).zip(self.dinv[..n].par_chunks_mut(64)))
            .enumerate()
            .map(|(ch, ((cs, vs), (ms, ds)))| {
                let mut bits = [0u64; AP_WINDOW / 64];
                let mut acc = [0.0f64; AP_WINDOW];
                for (kk, (m, di)) in ms.iter_mut().zip(ds.iter_mut()).enumerate() {
                    let k = ch * 64 + kk;
                    let (c, v) = (&mut cs[kk * AP_STRIDE..(kk + 1) * AP_STRIDE], &mut vs[kk * AP_STRIDE..(kk + 1) * AP_STRIDE]);
                    let base = k * MAX_NEIGHBOURS;
                    let len = e.count[k] as usize;
                    let (rc, rv) = (&e.cols[base..base + len], &e.vals[base..base + len]);
                    *di = 1.0 / e.diag[k];
                    // SAFETY: row k owns the slots ptr[k]..ptr[k + 1] (len + 1 of them).
                    unsafe {
                        let o = ptr[k] as usize;
                        pc.write(o, k as u32);
                        pv.write(o, e.diag[k]);
                        std::ptr::copy_nonoverlapping(rc.as_ptr(), at(&pc, o + 1), len);
                        std::ptr::copy_nonoverlapping(rv.as_ptr(), at(&pv, o + 1), len);
                    }
                    let ak = agg[k];
                    let (mut lo, mut hi) = (ak, ak);
                    for &j in rc {
                        let a = agg[j as usize];
                        lo = lo.min(a);
                        hi = hi.max(a);
                    }
                    if ((hi - lo) as usize) < AP_WINDOW {
                        let mut put = |a: u32, x: f64| {
                            let p = (a - lo) as usize;
                            let (w, b) = (p / 64, 1u64 << (p % 64));
                            if bits[w] & b == 0 {
                                bits[w] |= b;
                                acc[p] = x;
                            } else {
                                acc[p] += x;
                            }
                        };
                        put(ak, e.diag[k]);
                        for (&j, &x) in rc.iter().zip(rv) {
                            put(agg[j as usize], x);
                        }
                        let mut cnt = 0usize;
                        for w in 0..((hi - lo) as usize) / 64 + 1 {
                            let mut x = bits[w];
                            bits[w] = 0;
                            while x != 0 {
                                let p = w * 64 + x.trailing_zeros() as usize;
                                x &= x - 1;
                                if cnt == AP_STRIDE {
                                    bits[w..].iter_mut().for_each(|b| *b = 0);
                                    return false;
                                }
                                c[cnt] = lo + p as u32;
                                v[cnt] = acc[p];
                                cnt += 1;
                            }
                        }
                        *m = cnt as u32;
                    } else {
                        return false;
                    }
                }
                true
            })
            .min()
            .unwrap_or(true);
        if !ok {
            return false;
        }
        let ts0 = std::time::Instant::now();
        let nc = self.nc;
        let (start, members, apc, apv, apn) = (&self.start, &self.members, &self.ap_col, &self.ap_val, &self.ap_cnt);
        self.first.clear();
        self.first.extend((0..nc).map(|c| {
            members[start[c] as usize..start[c + 1] as usize].iter().map(|&k| apc[k as usize * AP_STRIDE]).min().unwrap_or(c as u32)
        }));
        self.off.clear();
        self.off.push(0);
        let mut t = 0u32;
        for c in 0..nc {
            t += c as u32 - self.first[c] + 1;
            self.off.push(t);
        }
        self.l.clear();
        self.l.resize(t as usize, 0.0);
        {
            let lp = SharedMut(self.l.as_mut_ptr());
            let (first, off) = (&self.first, &self.off);
            (0..nc).into_par_iter().with_min_len(64).for_each(|c| {
                let (o, f) = (off[c] as usize, first[c] as usize);
                for &k in &members[start[c] as usize..start[c + 1] as usize] {
                    let base = k as usize * AP_STRIDE;
                    for q in base..base + apn[k as usize] as usize {
                        let b = apc[q] as usize;
                        if b > c {
                            break; // ascending
                        }
                        // SAFETY: coarse row c owns l[off[c]..off[c + 1]]; f ≤ b ≤ c.
                        unsafe { *at(&lp, o + b - f) += apv[q] };
                    }
                }
            });
        }
        let ts1 = std::time::Instant::now();
        let (first, off, l) = (&self.first, &self.off, &mut self.l);
        for a in 0..nc {
            let (oa, fa) = (off[a] as usize, first[a] as usize);
            for b in fa..=a {
                let (ob, fb) = (off[b] as usize, first[b] as usize);
                let k0 = fa.max(fb);
                let s = l[oa + b - fa] - dense_dot(&l[oa + k0 - fa..oa + b - fa], &l[ob + k0 - fb..ob + b - fb]);
                if b < a {
                    l[oa + b - fa] = s / l[ob + b - fb];
                } else {
                    // A_c is SPD (A SPD, P of full rank); guard against round-off anyway
                    l[oa + a - fa] = if s > 0.0 { s.sqrt() } else { f64::MIN_POSITIVE.sqrt() };
                }
            }
        }
        grow(&mut self.rc, nc);
        for v in [&mut self.r, &mut self.z, &mut self.d, &mut self.q, &mut self.w] {
            grow(v, n);
        }
        if std::env::var_os("PPE_DEBUG").is_some() {
            let ts2 = std::time::Instant::now();
            eprintln!("  assemble A_c {:.2} factor {:.2}", (ts1 - ts0).as_secs_f64() * 1e3, (ts2 - ts1).as_secs_f64() * 1e3);
        }
        true
    }

    /// rc ← A_c⁻¹ rc.
    fn coarse_solve(&mut self) {
        let (first, off, l, x) = (&self.first, &self.off, &self.l, &mut self.rc);
        for a in 0..self.nc {
            let (oa, fa) = (off[a] as usize, first[a] as usize);
            let s = x[a] - dense_dot(&l[oa..oa + a - fa], &x[fa..a]);
            x[a] = s / l[oa + a - fa];
        }
        for a in (0..self.nc).rev() {
            let (oa, fa) = (off[a] as usize, first[a] as usize);
            let xa = x[a] / l[oa + a - fa];
            x[a] = xa;
            for (xk, lk) in x[fa..a].iter_mut().zip(&l[oa..oa + a - fa]) {
                *xk -= lk * xa;
            }
        }
    }

    /// z = M⁻¹ r: z₁ = ω D⁻¹ r, w = r − A z₁, e = A_c⁻¹ Pᵀ w, z = z₁ + P e + ω D⁻¹ (w − A P e).
    fn precondition(&mut self, e: &Ppe, omega: f64) {
        let n = e.n;
        if std::env::var_os("PPE_ADD").is_some() {
            let rc = &mut self.rc;
            rc[..self.nc].iter_mut().for_each(|x| *x = 0.0);
            for k in 0..n {
                rc[self.agg[k] as usize] += self.r[k];
            }
            self.coarse_solve();
            let (r, rc, agg, dinv) = (&self.r, &self.rc, &self.agg, &self.dinv);
            self.z[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(k, zk)| *zk = omega * dinv[k] * r[k] + rc[agg[k] as usize]);
            return;
        }
        let (r, z, w, dinv) = (&self.r, &mut self.z, &mut self.w, &self.dinv);
        z[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(k, zk)| *zk = omega * dinv[k] * r[k]);
        let zz = &*z;
        let m = Rows(&self.ptr, &self.col, &self.val);
        w[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(k, wk)| *wk = r[k] - m.row(k, zz));
        // restriction, in a fixed order
        let rc = &mut self.rc;
        rc[..self.nc].iter_mut().for_each(|x| *x = 0.0);
        for k in 0..n {
            rc[self.agg[k] as usize] += w[k];
        }
        self.coarse_solve();
        let (rc, apc, apv, apn, agg, ww, dinv) = (&self.rc, &self.ap_col, &self.ap_val, &self.ap_cnt, &self.agg, &self.w, &self.dinv);
        self.z[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(k, zk)| {
            let b = k * AP_STRIDE;
            let ape = dot4(&apc[b..b + apn[k] as usize], &apv[b..b + apn[k] as usize], rc);
            *zk += rc[agg[k] as usize] + omega * dinv[k] * (ww[k] - ape);
        });
    }

    /// CG preconditioned by the two-level cycle from the initial guess in e.sol, to
    /// ‖b − A x‖ ≤ tol ‖b‖, confirmed on the true residual.
    fn solve(&mut self, e: &mut Ppe, cells: f64, omega: f64, tol: f64, max_iter: usize) -> SolveStats {
        let n = e.n;
        let bnorm = par::sum(&mut self.partials, n, |i| e.rhs[i] * e.rhs[i]).sqrt();
        if n == 0 || bnorm == 0.0 {
            e.sol[..n].iter_mut().for_each(|x| *x = 0.0);
            return SolveStats { iterations: 0, relative_residual: 0.0, converged: true };
        }
        let t0 = std::time::Instant::now();
        self.aggregate(n, &e.px, &e.py, cells);
        let t1 = std::time::Instant::now();
        if !self.setup(e) {
            return SolveStats { iterations: 0, relative_residual: f64::INFINITY, converged: false };
        }
        let t2 = std::time::Instant::now();
        let mut it = 0;
        let converged;
        let mut rr;
        let mut sol = std::mem::take(&mut e.sol);
        let mut partials = std::mem::take(&mut self.partials);
        loop {
            // r = b − A x: at the start, and to confirm convergence on the true residual
            rr = {
                let (m, ee, x, rp) = (Rows(&self.ptr, &self.col, &self.val), &*e, &sol, SharedMut(self.r.as_mut_ptr()));
                chunk_sum(&mut partials, n, |rg| {
                    let mut acc = 0.0;
                    for i in rg {
                        let ri = ee.rhs[i] - m.row(i, x);
                        // SAFETY: each index is written by its own chunk only.
                        unsafe { rp.write(i, ri) };
                        acc += ri * ri;
                    }
                    acc
                })
            };
            if rr.sqrt() <= tol * bnorm {
                converged = true;
                break;
            }
            let mut rz = 0.0;
            let mut first = true;
            while rr.sqrt() > tol * bnorm && it < max_iter && rr.is_finite() {
                self.precondition(e, omega);
                let (r, z) = (&self.r, &self.z);
                let rz_new = par::sum(&mut partials, n, |i| r[i] * z[i]);
                if first {
                    self.d[..n].copy_from_slice(&z[..n]);
                    first = false;
                } else {
                    let beta = rz_new / rz;
                    self.d[..n].par_iter_mut().zip(z[..n].par_iter()).with_min_len(MIN_LEN).for_each(|(di, zi)| *di = zi + beta * *di);
                }
                rz = rz_new;
                let dq = {
                    let (m, d, qp) = (Rows(&self.ptr, &self.col, &self.val), &self.d, SharedMut(self.q.as_mut_ptr()));
                    chunk_sum(&mut partials, n, |rg| {
                        let mut acc = 0.0;
                        for i in rg {
                            let v = m.row(i, d);
                            // SAFETY: each index is written by its own chunk only.
                            unsafe { qp.write(i, v) };
                            acc += d[i] * v;
                        }
                        acc
                    })
                };
                let alpha = rz / dq;
                rr = {
                    let (xp, rp, d, q) = (SharedMut(sol.as_mut_ptr()), SharedMut(self.r.as_mut_ptr()), &self.d, &self.q);
                    chunk_sum(&mut partials, n, |rg| {
                        let mut acc = 0.0;
                        for i in rg {
                            // SAFETY: each index is read and written by its own chunk only.
                            unsafe {
                                *at(&xp, i) += alpha * d[i];
                                let ri = *at(&rp, i) - alpha * q[i];
                                *at(&rp, i) = ri;
                                acc += ri * ri;
                            }
                        }
                        acc
                    })
                };
                it += 1;
            }
            if it >= max_iter || !rr.is_finite() {
                converged = false;
                break;
            }
        }
        e.sol = sol;
        self.partials = partials;
        if std::env::var_os("PPE_DEBUG").is_some() {
            let t3 = std::time::Instant::now();
            let f = |a: std::time::Instant, b: std::time::Instant| (b - a).as_secs_f64() * 1e3;
            eprintln!("two n {n} nc {} profile {} aggregate {:.2} setup {:.2} iterate {:.2} ({it} it)", self.nc, self.l.len(), f(t0, t1), f(t1, t2), f(t2, t3));
        }
        SolveStats { iterations: it, relative_residual: rr.sqrt() / bnorm, converged }
    }
}

impl Ppe {
    /// CG preconditioned by the two-level cycle (`PpeSolver::TwoLevelCg`): aggregates are
    /// square cells of side `cells` (units of px, py), ω the weight of the Jacobi smoothing.
    pub fn solve_two_level(&mut self, cells: f64, omega: f64, tol: f64, max_iter: usize) -> SolveStats {
        let mut t = std::mem::take(&mut self.two);
        let s = t.solve(self, cells, omega, tol, max_iter);
        self.two = t;
        s
    }
}
