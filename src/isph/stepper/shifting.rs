//! Particle shifting (Lind et al. 2012, with Skillen et al. 2013's D = A h U Δt): after the
//! corrector each particle moves down the gradient of the particle concentration, which keeps
//! the distribution ordered. Only the free-surface particles lose the component along the
//! surface normal (the W-weighted mean normal of the free-surface particles around them);
//! particles below the surface shift fully. Removing the normal shift also from every particle
//! with a free-surface neighbour (two to three rows) left the rows under the surface free to
//! cluster in the normal direction: a particle was driven into its neighbours while its own
//! pressure spike exerted no force on it (a spike has no difference-form gradient at its own
//! particle) and the run blew up within 0.1 s at 10 across d, C = 0.05; with the normal removed
//! at the surface only it ran to the end. `ShiftNormalRemoval::NearSurface` removes it there
//! too: at C = 0.2 the nose is then faster at 28 across d (no shift toward the surface from the
//! kernel's truncation), but a coarse long tube diverges late (docs/validation.md, "Shifting
//! strength"). Where the liquid is in tension (p < 0) next to the free surface, in practice the
//! particles round the nose's stagnation point, the shift takes its own coefficient, 0 by
//! default: there it only pushed liquid toward the cavity and held the nose back at every
//! resolution (docs/validation.md, "Shifting in tension"). Elsewhere, the resting liquid in
//! tension ahead of the nose included, A keeps the layers ordered.

use super::{Hydrostatic, Stepper};
use crate::isph::stepper::{Fluid, Params};
use crate::isph::SHIFT_MAX;
use crate::sph::neighbours::Nb;
use rayon::prelude::*;

impl Stepper {
    /// Shifts the corrector's new positions (`Stepper::nx`, `ny`) by the step's shift.
    pub(super) fn shift(&mut self, fl: &Fluid, prm: &Params, ph: Hydrostatic, dt: f64) {
        let nf = fl.x.len();
        let k = &prm.kernel;
        let (cells, fs, gcx, gcy) = (&self.cells, &self.fs, &self.gcx, &self.gcy);
        let (h, dx) = (k.h, prm.dx);
        let (nu_, nv_, ap) = (&self.nu, &self.nv, &self.ap);
        let (near_surface, relative) = (prm.shift_normal_near_surface, prm.shift_relative_speed);
        self.nx[..nf].par_iter_mut().zip(self.ny[..nf].par_iter_mut()).enumerate().with_min_len(256).for_each(|(i, (x, y))| {
            // Disorder grows with the particles' motion relative to each other, not with
            // their speed in the tube's frame: a layer in uniform motion needs no shift, and
            // the |u| form kept diffusing the nose's face and the layer under the cavity.
            let speed = if relative {
                let (ui, vi) = (nu_[i], nv_[i]);
                let du2 = |nb: &Nb| {
                    let j = nb.j as usize;
                    (nu_[j] - ui) * (nu_[j] - ui) + (nv_[j] - vi) * (nv_[j] - vi)
                };
                cells.of(i).iter().filter(|nb| (nb.j as usize) < nf).map(du2).fold(0.0, f64::max).sqrt()
            } else {
                (nu_[i] * nu_[i] + nv_[i] * nv_[i]).sqrt()
            };
            // in tension next to the free surface (round the nose's stagnation point) its own
            // coefficient
            let tension_at_surface =
                ap[i] + ph.at(fl.x[i], fl.y[i]) < 0.0 && cells.of(i).iter().any(|nb| (nb.j as usize) < nf && fs[nb.j as usize] != 0);
            let a = if tension_at_surface { prm.shift_coefficient_tension_near_surface } else { prm.shift_coefficient };
            let dcoef = a * h * speed * dt;
            if dcoef == 0.0 {
                return;
            }
            let (mut sx, mut sy) = (-dcoef * gcx[i], -dcoef * gcy[i]);
            // surface normal: ∇C points into the liquid; average the normals of the
            // free-surface particles around (and including) i.
            let (mut mx, mut my, mut near) = (0.0, 0.0, false);
            let normal = |j: usize| {
                let l = (gcx[j] * gcx[j] + gcy[j] * gcy[j]).sqrt();
                if l > 0.0 {
                    (-gcx[j] / l, -gcy[j] / l)
                } else {
                    (0.0, 0.0)
                }
            };
            if fs[i] != 0 {
                let (a, b) = normal(i);
                mx += k.w(0.0) * a;
                my += k.w(0.0) * b;
                near = true;
            }
            if fs[i] != 0 || near_surface {
                for nb in cells.of(i) {
                    let j = nb.j as usize;
                    if j < nf && fs[j] != 0 {
                        let (a, b) = normal(j);
                        mx += nb.w * a;
                        my += nb.w * b;
                        near = true;
                    }
                }
            }
            if near {
                let l = (mx * mx + my * my).sqrt();
                if l > 0.0 {
                    let (a, b) = (mx / l, my / l);
                    let dn = sx * a + sy * b;
                    sx -= dn * a;
                    sy -= dn * b;
                }
            }
            let s = (sx * sx + sy * sy).sqrt();
            let cap = SHIFT_MAX * dx;
            if s > cap {
                sx *= cap / s;
                sy *= cap / s;
            }
            *x += sx;
            *y += sy;
        });
    }
}
