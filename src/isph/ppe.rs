//! The pressure Poisson equation as a sparse symmetric positive definite system A p = b
//! (Brookshaw rows of eq. (25) with the Dirichlet particles eliminated and wall ghosts folded
//! onto their sources), stored row-wise with a fixed stride (ELLPACK: each row written by one
//! worker), solved by one of (`PpeSolver`, docs/performance.md):
//! - `Ppe::solve_two_level` (default): CG warm-started from the last pressure, preconditioned
//!   by a two-level cycle: damped Jacobi smoothing around an exact solve on the unknowns
//!   aggregated by square cells of 2 dx;
//! - `Ppe::solve_cg`: Jacobi-preconditioned CG warm-started from the last pressure;
//! - `Direct`: faer's sparse Cholesky.
//!
//! Every parallel loop writes its own rows, every reduction is summed by chunks fixed by the
//! row count (`sph::par`): bit-identical on any thread count.

mod direct;
mod jacobi_cg;
mod two_level;

pub use direct::Direct;
use two_level::TwoLevel;
pub use two_level::{AGGREGATE_CELLS_DX, JACOBI_WEIGHT};

use crate::sph::neighbours::MAX_NEIGHBOURS;
use crate::sph::par;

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
    /// Positions of the unknowns (for the aggregation of the two-level cycle).
    pub px: Vec<f64>,
    pub py: Vec<f64>,
    two: TwoLevel,
}

const MIN_LEN: usize = 512;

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

    /// ‖b‖, or the outcome of a solve that is over before it starts: a b that is not finite
    /// fails, b = 0 (or no unknowns) gives x = 0.
    fn rhs_norm(&mut self) -> Result<f64, SolveStats> {
        let n = self.n;
        let bnorm = par::sum(&mut self.partials, n, |i| self.rhs[i] * self.rhs[i]).sqrt();
        if !bnorm.is_finite() {
            return Err(SolveStats { iterations: 0, relative_residual: f64::NAN, converged: false });
        }
        if n == 0 || bnorm == 0.0 {
            self.sol[..n].iter_mut().for_each(|x| *x = 0.0);
            return Err(SolveStats { iterations: 0, relative_residual: 0.0, converged: true });
        }
        Ok(bnorm)
    }

    /// Number of stored off-diagonal entries.
    pub fn nnz(&self) -> usize {
        self.count[..self.n].iter().map(|&c| c as usize).sum::<usize>() + self.n
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    /// A Brookshaw-like system on a jittered square lattice of m × m points of spacing 1:
    /// off-diagonals −c(r) for neighbours within 3, the diagonal their sum, plus c for every
    /// neighbour the box cuts off (the eliminated Dirichlet values), so A is SPD. b is a
    /// fixed pseudo-random vector.
    fn lattice_system(m: usize) -> Ppe {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let n = m * m;
        let (mut px, mut py) = (Vec::new(), Vec::new());
        for i in 0..n {
            px.push((i % m) as f64 + 0.2 * rnd());
            py.push((i / m) as f64 + 0.2 * rnd());
        }
        let mut e = Ppe::default();
        e.resize(n);
        let c = |r: f64| if r < 3.0 { (1.0 - r / 3.0).powi(3) / r.max(0.5) } else { 0.0 };
        for i in 0..n {
            let (mut diag, mut k) = (0.0, 0usize);
            for j in 0..n {
                let r = (px[j] - px[i]).hypot(py[j] - py[i]);
                if j != i && r < 3.0 {
                    e.cols[i * MAX_NEIGHBOURS + k] = j as u32;
                    e.vals[i * MAX_NEIGHBOURS + k] = -c(r);
                    diag += c(r);
                    k += 1;
                }
            }
            // the missing neighbours beyond the box's edges, as Dirichlet values of 0
            let (ix, iy) = ((i % m) as i64, (i / m) as i64);
            for dy in -2i64..=2 {
                for dx in -2i64..=2 {
                    let (x, y) = (ix + dx, iy + dy);
                    if x < 0 || y < 0 || x >= m as i64 || y >= m as i64 {
                        diag += c(((dx * dx + dy * dy) as f64).sqrt());
                    }
                }
            }
            e.diag[i] = diag;
            e.count[i] = k as u32;
            e.rhs[i] = rnd();
        }
        e.px = px;
        e.py = py;
        e
    }

    #[test]
    fn two_level_cg_solves_to_its_tolerance_and_agrees_with_the_cholesky() {
        let mut e = lattice_system(40);
        let s = e.solve_two_level(2.0, JACOBI_WEIGHT, 1e-8, 1000);
        assert!(s.converged && s.iterations > 0, "{s:?}");
        // the true residual, on the assembled rows (not the solver's copy)
        let true_residual = e.relative_residual();
        assert!(true_residual <= 1e-8, "true residual {true_residual} (reported {})", s.relative_residual);
        let two_level = e.sol[..e.n].to_vec();
        let mut direct = Direct::default();
        direct.solve(&mut e).unwrap();
        let scale = two_level.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let diff = two_level.iter().zip(&e.sol).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(diff <= 1e-6 * scale, "largest difference {diff:e} of {scale:e}");
        // warm-started from the answer it stops at once
        let again = e.solve_two_level(2.0, JACOBI_WEIGHT, 1e-8, 1000);
        assert!(again.converged && again.iterations == 0, "{again:?}");
    }

    #[test]
    fn jacobi_cg_solves_to_its_tolerance() {
        let mut e = lattice_system(20);
        let s = e.solve_cg(1e-8, 5000);
        let true_residual = e.relative_residual();
        assert!(s.converged && true_residual <= 1e-8, "{s:?}, true residual {true_residual}");
    }

    #[test]
    fn aggregates_too_small_for_the_support_are_refused_not_a_panic() {
        // cells of 0.5 spacing: a row's neighbours fall into more coarse cells than a row of
        // A P holds
        let mut e = lattice_system(20);
        let s = e.solve_two_level(0.5, JACOBI_WEIGHT, 1e-8, 1000);
        assert!(!s.converged, "{s:?}");
    }

    #[test]
    fn a_nan_in_the_right_hand_side_is_never_reported_converged() {
        let mut e = lattice_system(20);
        e.rhs[7] = f64::NAN;
        assert!(!e.solve_two_level(2.0, JACOBI_WEIGHT, 1e-8, 1000).converged);
        assert!(!e.solve_cg(1e-8, 1000).converged);
    }
}
