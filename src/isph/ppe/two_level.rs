//! CG preconditioned by a two-level cycle (`PpeSolver::TwoLevelCg`, the default): damped
//! Jacobi smoothing around an exact solve on the unknowns aggregated by square cells of 2 dx.

use super::{Ppe, SolveStats, MIN_LEN};
use crate::sph::neighbours::MAX_NEIGHBOURS;
use crate::sph::par;
use crate::sph::par::{grow, SharedMut};
use rayon::prelude::*;

/// Side of the square cells aggregated into one coarse unknown, in particle spacings dx
/// (1.5, 2, 2.5, 3 dx gave 5, 6, 7, 8 iterations at the same cost; docs/performance.md).
pub const AGGREGATE_CELLS_DX: f64 = 2.0;

/// Weight ω of the damped Jacobi smoothing of the two-level cycle (D⁻¹A has eigenvalues in
/// (0, 2] for the diagonally dominant Brookshaw rows; ω < 1 keeps the cycle convergent).
pub const JACOBI_WEIGHT: f64 = 0.8;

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

/// The two-level preconditioned CG: the rows copied contiguous, the aggregates, A P, the
/// factorised coarse matrix and the CG vectors; reused step after step (grow only).
#[derive(Default, Clone)]
pub(super) struct TwoLevel {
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
/// Not a power of two: with 32 every row began on the same few cache sets, and the
/// preconditioner's A P pass and the A_c assembly ran 2× slower (docs/performance.md).
const AP_STRIDE: usize = 24;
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
        let (x0, x1, y0, y1) = crate::sph::neighbours::bounding_box(&px[..n], &py[..n]);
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
        // members in index order within a cell (cell[k] is the cursor of cell k)
        grow(&mut self.members, n);
        grow(&mut self.agg, n);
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
                        // a wide window (an inclined or wide bounding box): merge by search,
                        // then sort the (few) coarse columns
                        let mut cnt = 0usize;
                        for (a, x) in std::iter::once((ak, e.diag[k])).chain(rc.iter().zip(rv).map(|(&j, &x)| (agg[j as usize], x))) {
                            match c[..cnt].iter().position(|&y| y == a) {
                                Some(q) => v[q] += x,
                                None if cnt == AP_STRIDE => return false,
                                None => {
                                    c[cnt] = a;
                                    v[cnt] = x;
                                    cnt += 1;
                                }
                            }
                        }
                        for a in 1..cnt {
                            let (ca, va) = (c[a], v[a]);
                            let mut b = a;
                            while b > 0 && c[b - 1] > ca {
                                c[b] = c[b - 1];
                                v[b] = v[b - 1];
                                b -= 1;
                            }
                            c[b] = ca;
                            v[b] = va;
                        }
                        *m = cnt as u32;
                    }
                }
                true
            })
            .min()
            .unwrap_or(true);
        if !ok {
            return false;
        }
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
    /// z₁ must already be in z (the passes that update r write it: one pass over the vectors
    /// fewer); returns r·z, summed by `par::CHUNK` chunks in order.
    fn precondition(&mut self, e: &Ppe, omega: f64, partials: &mut Vec<f64>) -> f64 {
        let n = e.n;
        let (r, z, w) = (&self.r, &self.z, &mut self.w);
        let m = Rows(&self.ptr, &self.col, &self.val);
        w[..n].par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(k, wk)| *wk = r[k] - m.row(k, z));
        // restriction, in a fixed order
        let rc = &mut self.rc;
        rc[..self.nc].iter_mut().for_each(|x| *x = 0.0);
        for k in 0..n {
            rc[self.agg[k] as usize] += w[k];
        }
        self.coarse_solve();
        let (rc, apc, apv, apn, agg, ww, dinv, r) =
            (&self.rc, &self.ap_col, &self.ap_val, &self.ap_cnt, &self.agg, &self.w, &self.dinv, &self.r);
        let zp = SharedMut(self.z.as_mut_ptr());
        chunk_sum(partials, n, |rg| {
            let mut acc = 0.0;
            for k in rg {
                let b = k * AP_STRIDE;
                let ape = dot4(&apc[b..b + apn[k] as usize], &apv[b..b + apn[k] as usize], rc);
                // SAFETY: each index is read and written by its own chunk only.
                let zk = unsafe {
                    let zk = at(&zp, k);
                    *zk += rc[agg[k] as usize] + omega * dinv[k] * (ww[k] - ape);
                    *zk
                };
                acc += r[k] * zk;
            }
            acc
        })
    }

    /// CG preconditioned by the two-level cycle from the initial guess in e.sol, to
    /// ‖b − A x‖ ≤ tol ‖b‖, confirmed on the true residual.
    fn solve(&mut self, e: &mut Ppe, cells: f64, omega: f64, tol: f64, max_iter: usize) -> SolveStats {
        let n = e.n;
        let bnorm = match e.rhs_norm() {
            Ok(b) => b,
            Err(done) => return done,
        };
        self.aggregate(n, &e.px, &e.py, cells);
        if !self.setup(e) {
            return SolveStats { iterations: 0, relative_residual: f64::INFINITY, converged: false };
        }
        let mut it = 0;
        let converged;
        let mut rr;
        let mut sol = std::mem::take(&mut e.sol);
        let mut partials = std::mem::take(&mut self.partials);
        loop {
            // r = b − A x: at the start, and to confirm convergence on the true residual
            rr = {
                let (m, ee, x, rp, zp, dinv) = (
                    Rows(&self.ptr, &self.col, &self.val),
                    &*e,
                    &sol,
                    SharedMut(self.r.as_mut_ptr()),
                    SharedMut(self.z.as_mut_ptr()),
                    &self.dinv,
                );
                chunk_sum(&mut partials, n, |rg| {
                    let mut acc = 0.0;
                    for i in rg {
                        let ri = ee.rhs[i] - m.row(i, x);
                        // SAFETY: each index is written by its own chunk only.
                        unsafe {
                            rp.write(i, ri);
                            zp.write(i, omega * dinv[i] * ri); // z₁ of the next preconditioning
                        }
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
                let rz_new = self.precondition(e, omega, &mut partials);
                let z = &self.z;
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
                    let (xp, rp, zp, d, q, dinv) = (
                        SharedMut(sol.as_mut_ptr()),
                        SharedMut(self.r.as_mut_ptr()),
                        SharedMut(self.z.as_mut_ptr()),
                        &self.d,
                        &self.q,
                        &self.dinv,
                    );
                    chunk_sum(&mut partials, n, |rg| {
                        let mut acc = 0.0;
                        for i in rg {
                            // SAFETY: each index is read and written by its own chunk only.
                            unsafe {
                                *at(&xp, i) += alpha * d[i];
                                let ri = *at(&rp, i) - alpha * q[i];
                                *at(&rp, i) = ri;
                                zp.write(i, omega * dinv[i] * ri); // z₁ of the next preconditioning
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
        SolveStats { iterations: it, relative_residual: rr.sqrt() / bnorm, converged }
    }
}

impl Ppe {
    /// CG preconditioned by the two-level cycle (`PpeSolver::TwoLevelCg`): aggregates are
    /// square cells of side `cells` (units of px, py), ω the weight of the Jacobi smoothing.
    /// No allocation once the buffers have grown.
    pub fn solve_two_level(&mut self, cells: f64, omega: f64, tol: f64, max_iter: usize) -> SolveStats {
        let mut t = std::mem::take(&mut self.two);
        let s = t.solve(self, cells, omega, tol, max_iter);
        self.two = t;
        s
    }
}
