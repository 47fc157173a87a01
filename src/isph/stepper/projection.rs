//! The projection of a step: the PPE's source corrections, its assembly and solve, and the
//! corrector that applies the pressure gradient.

use super::{copy_onto_ghosts, corrected_gradient, mirror_onto_ghosts, Hydrostatic, Stepper, NONE};
use crate::error::{Error, Result};
use crate::isph::ppe::{SolveStats, AGGREGATE_CELLS_DX, JACOBI_WEIGHT};
use crate::isph::stepper::{Fluid, Params};
use crate::isph::PpeSolver;
use crate::scene::Geometry;
use crate::sph::neighbours::MAX_NEIGHBOURS;
use crate::sph::operators as op;
use crate::sph::par::{grow, SharedMut};
use rayon::prelude::*;

impl Stepper {
    /// Consistent source (Rhie–Chow-type): the last projection changed the divergence by
    /// −(Δt/ρ) D(G p̃) but its PPE assumed −(Δt/ρ) L p̃ (L the compact Brookshaw rows, D∘G the
    /// wide divergence of the corrected gradient). On particle-scale noise the two differ and
    /// the difference (90–96% of the divergence, docs/validation.md) is left in vⁿ: taken as
    /// source again, every step answers it with a pressure ∝ 1/Δt and a velocity kick that does
    /// not remove it. Subtracting it, evaluated with the last pressure (`Stepper::pt`) on the
    /// current neighbourhoods, leaves the source the divergence created since, which the
    /// projection can remove. Zero on a lattice at rest, so the exact equilibria stay exact.
    pub(super) fn subtract_consistent_source(&mut self, fl: &Fluid, geo: &Geometry, prm: &Params) {
        let nf = fl.x.len();
        let vol = prm.volume;
        self.gpx.resize(nf, 0.0);
        self.gpy.resize(nf, 0.0);
        {
            let (cells, pt, minv, fs) = (&self.cells, &self.pt, &self.minv, &self.fs);
            let fit = prm.gradient_about_fit;
            self.gpx[..nf].par_iter_mut().zip(self.gpy[..nf].par_iter_mut()).enumerate().with_min_len(256).for_each(|(i, (gx, gy))| {
                [*gx, *gy] = corrected_gradient(cells.of(i), vol, &minv[i], pt[i], |j| pt[j], fit && fs[i] == 0);
            });
        }
        // ghosts: the gradient of the evenly mirrored p̃ mirrors like a velocity
        mirror_onto_ghosts(geo, &self.gsrc, &self.gkind, &mut self.gpx, &mut self.gpy);
        let (cells, pt, minv, fs, gpx, gpy) = (&self.cells, &self.pt, &self.minv, &self.fs, &self.gpx, &self.gpy);
        let c = fl.last_dt / prm.density;
        self.div[..nf].par_iter_mut().enumerate().with_min_len(256).for_each(|(i, d)| {
            if fs[i] == 0 {
                let nbs = cells.of(i);
                let dg = op::divergence(nbs, vol, gpx[i], gpy[i], gpx, gpy, Some(&minv[i]));
                *d -= c * (op::laplacian(nbs, vol, pt[i], |j| pt[j]) - dg);
            }
        });
    }

    /// The residual's damping (`Method::residual_damping_cfl`): of the divergence the last
    /// projection could not remove, at the particles it solved for then and now, only the
    /// fraction Δt/τ is answered again.
    pub(super) fn damp_residual(&mut self, fl: &Fluid, prm: &Params) {
        let nf = fl.x.len();
        if prm.residual_kept > 0.0 && fl.residual.len() == nf && fl.fs.len() == nf {
            let (fs, old_fs, res, kept) = (&self.fs, &fl.fs, &fl.residual, prm.residual_kept);
            self.div[..nf].par_iter_mut().enumerate().with_min_len(256).for_each(|(i, d)| {
                if fs[i] == 0 && old_fs[i] == 0 {
                    *d -= kept * res[i];
                }
            });
        }
    }

    /// The PPE with Brookshaw's Laplacian, eq. (25), over the particles off the free surface
    /// (a ghost's unknown is its source's; Dirichlet neighbours go to the right-hand side),
    /// warm-started from the last pressure. With the contact cone (`with_cone`) its source term
    /// joins the right-hand side. Returns the number of unknowns.
    pub(super) fn assemble(&mut self, fl: &Fluid, prm: &Params, ph: Hydrostatic, dt: f64, with_cone: bool) -> usize {
        let nf = fl.x.len();
        let vol = prm.volume;
        grow(&mut self.unknown, nf);
        self.row_of.clear();
        for i in 0..nf {
            if self.fs[i] == 0 {
                self.unknown[i] = self.row_of.len() as u32;
                self.row_of.push(i as u32);
            } else {
                self.unknown[i] = NONE;
            }
        }
        let nu = self.row_of.len();
        self.ppe.resize(nu);
        let (cells, unknown, gsrc, div, row_of, dval) = (&self.cells, &self.unknown, &self.gsrc, &self.div, &self.row_of, &self.dval);
        let cb = with_cone.then_some(&self.cb[..]);
        let ppe = &mut self.ppe;
        let stride = MAX_NEIGHBOURS;
        let src_coef = -prm.density / dt;
        let (diag, rhs, sol, count) = (
            SharedMut(ppe.diag.as_mut_ptr()),
            SharedMut(ppe.rhs.as_mut_ptr()),
            SharedMut(ppe.sol.as_mut_ptr()),
            SharedMut(ppe.count.as_mut_ptr()),
        );
        let (cols, vals) = (SharedMut(ppe.cols.as_mut_ptr()), SharedMut(ppe.vals.as_mut_ptr()));
        let p_old = &fl.p;
        (0..nu).into_par_iter().with_min_len(256).for_each(|r| {
            let i = row_of[r] as usize;
            let mut dg = 0.0;
            let mut b = src_coef * div[i] + cb.map_or(0.0, |cb| cb[i]);
            let mut m = 0usize;
            for nb in cells.of(i) {
                let c = op::brookshaw_coefficient(nb, vol);
                let j = nb.j as usize;
                let src = if j < nf { j } else { gsrc[j - nf] as usize };
                if src == i {
                    continue; // p̃ᵢ − p̃ᵢ of its own ghost
                }
                dg += c;
                let col = unknown[src];
                if col == NONE {
                    b += c * dval[src]; // a Dirichlet neighbour (or its ghost)
                } else {
                    // SAFETY: row r owns slots r*stride..r*stride+stride; m < stride since
                    // a row has at most MAX_NEIGHBOURS neighbours.
                    unsafe {
                        cols.write(r * stride + m, col);
                        vals.write(r * stride + m, -c);
                    }
                    m += 1;
                }
            }
            unsafe {
                diag.write(r, dg);
                rhs.write(r, b);
                sol.write(r, p_old[i] - ph.at(fl.x[i], fl.y[i]));
                count.write(r, m as u32);
            }
        });
        nu
    }

    /// Solves the assembled PPE with the chosen solver; a solve that does not reach the
    /// tolerance is `Error::SolverFailed`.
    pub(super) fn solve(&mut self, fl: &Fluid, prm: &Params, (step, time): (u64, f64)) -> Result<SolveStats> {
        let nu = self.row_of.len();
        let max_iter = 20_000usize.max(4 * (nu as f64).sqrt() as usize);
        let stats: SolveStats = match prm.ppe_solver {
            PpeSolver::JacobiCg => self.ppe.solve_cg(prm.tolerance, max_iter),
            PpeSolver::TwoLevelCg => {
                let ppe = &mut self.ppe;
                ppe.px.clear();
                ppe.py.clear();
                ppe.px.extend(self.row_of.iter().map(|&i| fl.x[i as usize]));
                ppe.py.extend(self.row_of.iter().map(|&i| fl.y[i as usize]));
                ppe.solve_two_level(AGGREGATE_CELLS_DX * prm.dx, JACOBI_WEIGHT, prm.tolerance, max_iter)
            }
            PpeSolver::Cholesky => match self.direct.solve(&mut self.ppe) {
                Ok(()) => {
                    let rr = self.ppe.relative_residual();
                    SolveStats { iterations: 1, relative_residual: rr, converged: rr <= prm.tolerance }
                }
                Err(_) => SolveStats { iterations: 0, relative_residual: f64::INFINITY, converged: false },
            },
        };
        if !stats.converged {
            return Err(Error::SolverFailed { step, time, iterations: stats.iterations, relative_residual: stats.relative_residual });
        }
        Ok(stats)
    }

    /// The split pressure of every particle (solved or given), then of the ghosts (copied).
    pub(super) fn gather_pressures(&mut self, nf: usize) {
        self.ap.clear();
        for i in 0..nf {
            let u = self.unknown[i];
            self.ap.push(if u == NONE { self.dval[i] } else { self.ppe.sol[u as usize] });
        }
        copy_onto_ghosts(&self.gsrc, &mut self.ap);
    }

    /// Corrector, eq. (29)-(31): the new velocity from the corrected pressure gradient (with the
    /// contact cone's exact part, `with_cone`), and the new position it carries the particle to.
    pub(super) fn correct(&mut self, fl: &Fluid, prm: &Params, dt: f64, with_cone: bool) {
        let nf = fl.x.len();
        let vol = prm.volume;
        for v in [&mut self.nx, &mut self.ny, &mut self.nu, &mut self.nv] {
            grow(v, nf);
        }
        let (cells, ap, au, av, minv, fs, gmiss) = (&self.cells, &self.ap, &self.au, &self.av, &self.minv, &self.fs, &self.gmiss);
        let cg = with_cone.then(|| (&self.cgx[..], &self.cgy[..]));
        let fit = prm.gradient_about_fit;
        let c = dt / prm.density;
        self.nx[..nf]
            .par_iter_mut()
            .zip(self.ny[..nf].par_iter_mut())
            .zip(self.nu[..nf].par_iter_mut().zip(self.nv[..nf].par_iter_mut()))
            .enumerate()
            .with_min_len(256)
            .for_each(|(i, ((x, y), (u, v)))| {
                let mut gp = corrected_gradient(cells.of(i), vol, &minv[i], ap[i], |j| ap[j], fit && fs[i] == 0);
                if let Some((cgx, cgy)) = cg {
                    // G(p̃ − S) + ∇S
                    gp[0] += cgx[i];
                    gp[1] += cgy[i];
                }
                *u = au[i] - c * gp[0];
                *v = av[i] - c * gp[1];
                if gmiss[i] != [0.0; 2] {
                    *u += gmiss[i][0] * dt;
                    *v += gmiss[i][1] * dt;
                }
                *x = fl.x[i] + *u * dt;
                *y = fl.y[i] + *v * dt;
            });
    }

    /// The divergence this projection leaves (→ `Fluid::residual`), on the neighbourhoods and
    /// operators it used, at the particles it solved for.
    pub(super) fn store_residual(&mut self, geo: &Geometry, nf: usize, vol: f64) {
        self.res_u.clear();
        self.res_v.clear();
        self.res_u.extend_from_slice(&self.nu[..nf]);
        self.res_v.extend_from_slice(&self.nv[..nf]);
        mirror_onto_ghosts(geo, &self.gsrc, &self.gkind, &mut self.res_u, &mut self.res_v);
        grow(&mut self.res, nf);
        let (cells, ru, rv, minv, fs) = (&self.cells, &self.res_u, &self.res_v, &self.minv, &self.fs);
        self.res[..nf].par_iter_mut().enumerate().with_min_len(256).for_each(|(i, r)| {
            *r = if fs[i] != 0 { 0.0 } else { op::divergence(cells.of(i), vol, ru[i], rv[i], ru, rv, Some(&minv[i])) };
        });
    }
}
