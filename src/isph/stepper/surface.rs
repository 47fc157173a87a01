//! The free surface of a step: which particles carry it (∇·r and the scan cone), and the
//! pressure each of them is given, from the surface's depth beyond its centre.

use super::{corrected_gradient, Hydrostatic, Stepper};
use crate::config::Scheme;
use crate::isph::contact::{ContactCone, STAGNATION_REACH_DX};
use crate::isph::stepper::{Fluid, Params};
use crate::isph::FREE_SURFACE_DIV_R;
use crate::sph::neighbours::Nb;
use crate::sph::operators as op;
use crate::sph::par::grow;
use rayon::prelude::*;

impl Stepper {
    /// One pass over the neighbours: ∇·r, the free-surface flags, Chen's correction matrices,
    /// the colour gradient ∇C and the PPE source ∇·v* (0 on the free surface, where p is given).
    pub(super) fn free_surface_and_source(&mut self, fl: &Fluid, prm: &Params) {
        let nf = fl.x.len();
        let (k, g, vol) = (&prm.kernel, prm.gravity, prm.volume);
        grow(&mut self.divr, nf);
        grow(&mut self.fs, nf);
        grow(&mut self.minv, nf);
        grow(&mut self.gmiss, nf);
        grow(&mut self.gcx, nf);
        grow(&mut self.gcy, nf);
        grow(&mut self.div, nf);
        {
            let (cells, au, av) = (&self.cells, &self.au, &self.av);
            let corrected = prm.scheme == Scheme::Corrected;
            self.divr[..nf]
                .par_iter_mut()
                .zip(self.fs[..nf].par_iter_mut())
                .zip(self.minv[..nf].par_iter_mut().zip(self.div[..nf].par_iter_mut()))
                .zip(self.gcx[..nf].par_iter_mut().zip(self.gcy[..nf].par_iter_mut()))
                .zip(self.gmiss[..nf].par_iter_mut())
                .enumerate()
                .with_min_len(256)
                .for_each(|(i, ((((dr, f), (m, d)), (gx, gy)), gm))| {
                    let nbs = cells.of(i);
                    *dr = op::div_r(nbs, vol);
                    let c = op::correction(nbs, vol);
                    *m = c.inverse;
                    // Corrected: gravity acts through the corrected gradient of p̃ = p − ρ g·x,
                    // which resolves ρ g only as far as Γ⁻¹Γ = I; the rest acts directly (all
                    // of g on a lone drop, which would otherwise float)
                    *gm = if corrected { op::apply(&c.unresolved, g) } else { [0.0; 2] };
                    let (mut sx, mut sy) = (0.0, 0.0);
                    for nb in nbs {
                        sx += nb.f * nb.rx;
                        sy += nb.f * nb.ry;
                    }
                    // ∇C = Σ V ∇ᵢWᵢⱼ, pointing into the liquid at a surface
                    *gx = vol * sx;
                    *gy = vol * sy;
                    // Corrected: also a particle whose scan cone ahead is empty (Marrone et al.
                    // 2010). ∇·r alone misses the face of a compressed blob (docs/method.md).
                    *f = (*dr < FREE_SURFACE_DIV_R || (corrected && op::scan_cone_empty(nbs, [*gx, *gy], k.h))) as u8;
                    // PPE source ∇·v*, eq. (24); the corrected scheme takes the trace of the
                    // corrected velocity gradient
                    *d = if *f != 0 { 0.0 } else { op::divergence(nbs, vol, au[i], av[i], au, av, corrected.then_some(&*m)) };
                });
        }
        if nf > 0 && !self.fs[..nf].iter().any(|&f| f != 0) {
            // A closed, full container (e.g. the gate shut): pressure is fixed up to a
            // constant; pin p = 0 at the highest particle (lowest index among equals).
            let mut best = 0;
            for i in 1..nf {
                if -(g[0] * fl.x[i] + g[1] * fl.y[i]) > -(g[0] * fl.x[best] + g[1] * fl.y[best]) {
                    best = i;
                }
            }
            self.fs[best] = 1;
            self.div[best] = 0.0;
        }
    }

    /// Dirichlet values. The free surface lies a depth δ beyond the centres of the surface
    /// particles along the outward normal n = −∇C/|∇C|, and p = 0 there, so a surface particle
    /// carries p = −δ ∂p/∂n: with `from_gradient` the last pressure's gradient carried to the
    /// surface (`Method::surface_pressure_from_gradient`; `Stepper::pst` must hold the split
    /// `Fluid::surface_pressure`). At rest ∂p/∂n = ρ g·n and this is the hydrostatic pressure of the depth
    /// δ, the value without the switch, ρ (−g·n)⁺ δ; on the nose's curved face the centripetal
    /// acceleration, of the order of g there, adds to it, and the hydrostatic value left the
    /// face's pressure off by O(ρ g dy). δ is V/(2s) from the particle's spacing s along the
    /// surface (`surface_depth`, `Method::surface_depth_from_spacing`, the default), or half a
    /// row, dy/2. Never below zero (a falling jet's faces carry 0). Within
    /// STAGNATION_REACH_DX of the contact: the stagnation's Bernoulli pressure. Paper scheme:
    /// p = 0, eq. (27).
    pub(super) fn surface_values(
        &mut self,
        fl: &Fluid,
        prm: &Params,
        ph: Hydrostatic,
        from_gradient: bool,
        stagnation: Option<(ContactCone, f64)>,
    ) {
        let nf = fl.x.len();
        let (g, rho, vol) = (prm.gravity, prm.density, prm.volume);
        // the last step's pressure gradient at the free-surface particles
        if from_gradient {
            grow(&mut self.sgx, nf);
            grow(&mut self.sgy, nf);
            let (cells, pt, minv, fs) = (&self.cells, &self.pst, &self.minv, &self.fs);
            self.sgx[..nf].par_iter_mut().zip(self.sgy[..nf].par_iter_mut()).enumerate().with_min_len(256).for_each(|(i, (gx, gy))| {
                [*gx, *gy] = if fs[i] == 0 {
                    [0.0, 0.0]
                } else {
                    let gp = corrected_gradient(cells.of(i), vol, &minv[i], pt[i], |j| pt[j], false);
                    [gp[0] + rho * g[0], gp[1] + rho * g[1]]
                };
            });
        }
        grow(&mut self.dval, nf);
        let (cells, fs, gcx, gcy, sgx, sgy) = (&self.cells, &self.fs, &self.gcx, &self.gcy, &self.sgx, &self.sgy);
        let half_row = 0.5 * prm.dy;
        let reach = STAGNATION_REACH_DX * prm.dx;
        self.dval[..nf].par_iter_mut().enumerate().with_min_len(256).for_each(|(i, dv)| {
            *dv = if fs[i] == 0 || !ph.split {
                0.0
            } else if let Some((cn, speed)) = stagnation.filter(|(cn, _)| cn.within(fl.x[i], fl.y[i], reach)) {
                cn.stagnation_pressure(fl.x[i], fl.y[i], fl.u[i] + speed, fl.v[i], g, rho) - ph.at(fl.x[i], fl.y[i])
            } else {
                // −∂p/∂n along n = −∇C/|∇C|
                let l = (gcx[i] * gcx[i] + gcy[i] * gcy[i]).sqrt();
                let inward = |gx: f64, gy: f64| if l > 0.0 { (gx * gcx[i] + gy * gcy[i]) / l } else { 0.0 };
                let dp_in = if from_gradient { inward(sgx[i], sgy[i]) } else { rho * inward(g[0], g[1]) };
                let depth = if prm.surface_depth_from_spacing {
                    surface_depth(cells.of(i), fs, nf, gcx[i], gcy[i], vol).unwrap_or(half_row)
                } else {
                    half_row
                };
                dp_in.max(0.0) * depth - ph.at(fl.x[i], fl.y[i])
            };
        });
    }
}

/// Depth of a free-surface particle's centre below the free surface, from its spacing along the
/// surface: a particle of volume V whose surface neighbours stand s apart along the surface
/// fills V/s normal to it, so its centre lies V/(2s) inside. On a lattice at rest s = dx and
/// this is dy/2. Moving normal to the surface leaves s, so it does not feed back on that motion.
/// None without a surface neighbour on either side along the tangent.
fn surface_depth(nbs: &[Nb], fs: &[u8], nf: usize, gcx: f64, gcy: f64, vol: f64) -> Option<f64> {
    let l = gcx.hypot(gcy);
    if l == 0.0 {
        return None;
    }
    // tangent t ⟂ n = −∇C/|∇C|
    let (tx, ty) = (-gcy / l, gcx / l);
    let (mut plus, mut minus) = (f64::INFINITY, f64::INFINITY);
    for nb in nbs {
        let j = nb.j as usize;
        if j >= nf || fs[j] == 0 {
            continue;
        }
        // r_j − r_i along t and n
        let (along, across) = (-(nb.rx * tx + nb.ry * ty), (nb.rx * ty - nb.ry * tx).abs());
        if across > 0.5 * along.abs() {
            continue;
        }
        if along > 0.0 {
            plus = plus.min(along);
        } else {
            minus = minus.min(-along);
        }
    }
    let s = match (plus.is_finite(), minus.is_finite()) {
        (true, true) => 0.5 * (plus + minus),
        (true, false) => plus,
        (false, true) => minus,
        (false, false) => return None,
    };
    Some(0.5 * vol / s)
}
#[cfg(test)]
mod tests {
    use super::surface_depth;
    use crate::sph::neighbours::Nb;

    /// Three rows of a hexagonal lattice, the top one flagged as the free surface, the top row
    /// stretched along itself by `stretch`, all of it turned by `angle`; returns the depth of
    /// the top row's middle particle and dy.
    fn depth_on_rows(stretch: f64, angle: f64) -> (Option<f64>, f64) {
        let (dx, dy) = (1.0, 3f64.sqrt() / 2.0);
        let mut pts = vec![];
        let mut flags = vec![];
        for k in 0..3 {
            for i in -6..=6 {
                let top = k == 2;
                let x = (i as f64 + if k % 2 == 1 { 0.5 } else { 0.0 }) * dx * if top { stretch } else { 1.0 };
                pts.push((x, k as f64 * dy));
                flags.push(u8::from(top));
            }
        }
        let (c, s) = (angle.cos(), angle.sin());
        let pts: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (c * x - s * y, s * x + c * y)).collect();
        let i = flags.iter().position(|&f| f == 1).unwrap() + 6;
        let nbs: Vec<Nb> = (0..pts.len())
            .filter(|&j| j != i)
            .map(|j| Nb { j: j as u32, f: 0.0, rx: pts[i].0 - pts[j].0, ry: pts[i].1 - pts[j].1, w: 0.0 })
            .filter(|nb| nb.rx.hypot(nb.ry) < 3.0 * dx)
            .collect();
        // the colour gradient points into the liquid: down, turned with the rows
        let (gx, gy) = (s, -c);
        (surface_depth(&nbs, &flags, pts.len(), gx, gy, dx * dy), dy)
    }

    #[test]
    fn depth_is_half_a_row_on_the_lattice_and_follows_the_spacing() {
        for angle in [0.0, 0.5, 2.0] {
            let (depth, dy) = depth_on_rows(1.0, angle);
            assert!((depth.unwrap() - 0.5 * dy).abs() < 1e-12, "{depth:?} at {angle} rad");
            // stretched along the surface by 1.25: V/(2s) with s = 1.25 dx
            let (depth, dy) = depth_on_rows(1.25, angle);
            assert!((depth.unwrap() - 0.5 * dy / 1.25).abs() < 1e-12, "{depth:?} at {angle} rad");
        }
        // no flagged neighbour along the surface: no depth from the spacing
        assert_eq!(surface_depth(&[], &[1], 1, 0.0, -1.0, 1.0), None);
    }
}
