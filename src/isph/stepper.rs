//! One step: predictor → PPE → corrector → move → shift, for fluid particles 0..n and wall
//! ghosts regenerated every step. Every parallel loop writes only its own particle's result.
//! The phases live in their own files: `surface` (which particles carry the free surface and
//! the pressure they are given), `projection` (the PPE's source, assembly, solve and the
//! corrector), `shifting`, `walls` (reflection and the divergence checks).

mod projection;
mod shifting;
mod surface;
mod walls;

use super::contact::{ContactCone, NoseSpeed, NOSE_SPEED_TIME};
use super::ppe::{Direct, Ppe};
use super::PpeSolver;
use crate::config::Scheme;
use crate::error::{Error, Result};
use crate::scene::Geometry;
use crate::sph::kernel::Wendland;
use crate::sph::neighbours::{CellList, Nb, SearchError};
use crate::sph::operators as op;
use rayon::prelude::*;
use std::time::Instant;

/// The particle state the step advances (owned by the solver; this is what is saved).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Fluid {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub p: Vec<f64>,
    pub fs: Vec<u8>,
    /// Length of the step that produced `p` (0 before the first): the consistent PPE source
    /// of the next step needs it.
    #[serde(default)]
    pub last_dt: f64,
    /// The corrected divergence of `u`, `v` left by the projection that made them, on that
    /// step's neighbourhoods, at the particles whose pressure it solved for (0 at the others);
    /// empty unless `Params::keep_residual`.
    #[serde(default)]
    pub residual: Vec<f64>,
    /// The contact's advance, for the stagnation condition at the nose.
    #[serde(default)]
    pub nose_speed: NoseSpeed,
    /// The pressure the free-surface values take their gradient from
    /// (`Method::surface_pressure_from_gradient`): `p` averaged over time, each step weighted by
    /// its share of the stable step (`Params::step_share`). It is `p` while the steps are the
    /// stable ones. A step cut short to land on a host's instant answers the divergence left
    /// by the step before with a pressure ∝ 1/Δt, and taken whole into the next step's surface
    /// values that pressure slowed the nose by 4% and splashed the surface; weighted by its
    /// share, its impulse counts as that of a stable step (docs/validation.md, "Landing on a
    /// host's instants"). Empty after a stable step: it is then `p`.
    #[serde(default)]
    pub surface_pressure: Vec<f64>,
}

impl Fluid {
    /// The pressure a host is shown (the observer's closed-end pressure, the particles'): after
    /// a step cut short, `surface_pressure`. That step's own p answers, in a fraction of the
    /// time, a divergence left by the steps before, so it grows as 1/Δt (10⁷ ρ g d after
    /// steps of 10⁻¹¹ s) while its impulse p Δt, which moves the liquid, stays finite.
    pub fn reported_pressure(&self) -> &[f64] {
        if self.surface_pressure.len() == self.p.len() {
            &self.surface_pressure
        } else {
            &self.p
        }
    }
}

/// Constants of a run.
#[derive(Clone, Copy, Debug)]
pub struct Params {
    pub kernel: Wendland,
    pub dx: f64,
    /// Row spacing of the initial lattice.
    pub dy: f64,
    pub volume: f64,
    pub density: f64,
    pub gravity: [f64; 2],
    pub scheme: Scheme,
    pub shifting: bool,
    /// Shifting coefficient A (D = A h U Δt).
    pub shift_coefficient: f64,
    /// A at particles in tension (p < 0) with a free-surface neighbour.
    pub shift_coefficient_tension_near_surface: f64,
    /// Shift normal removed also at particles with a free-surface neighbour.
    pub shift_normal_near_surface: bool,
    /// Corrected scheme: PPE source without the divergence the last projection could not act on.
    pub consistent_source: bool,
    /// Corrected scheme: the nose's contact corner handled exactly (`contact`): its cone taken
    /// out of the sums, and the stagnation point imposed on the surface particles round it.
    pub contact_cone: bool,
    /// Corrected scheme: gradients at unknown particles taken about their neighbours' fit.
    pub gradient_about_fit: bool,
    /// Corrected scheme: a free-surface particle's pressure from the last step's normal
    /// pressure gradient carried to the surface beyond it, not from gravity alone.
    pub surface_pressure_from_gradient: bool,
    /// Corrected scheme: a free-surface particle's depth below the surface from its spacing
    /// along the surface, V/(2s), not dy/2.
    pub surface_depth_from_spacing: bool,
    /// The observer's cavity nose x_f after the last step (pipe scenes): the contact corner is
    /// searched next to it only, so that a stray free-surface flag elsewhere on the top wall
    /// (a full tube behind a shut valve) is no corner.
    pub nose: Option<f64>,
    /// The shift's speed is the largest speed relative to a fluid neighbour (Galilean
    /// invariant) instead of the particle's own |u|.
    pub shift_relative_speed: bool,
    pub tolerance: f64,
    pub ppe_solver: PpeSolver,
    /// Speed above which the run is declared diverged [m/s].
    pub runaway_speed: f64,
    /// Store the divergence this step's projection leaves (`Fluid::residual`) for the next.
    pub keep_residual: bool,
    /// Fraction of the stored residual kept out of this step's PPE source, 1 − Δt/τ
    /// (`Method::residual_damping_cfl`); 0 projects all of it again.
    pub residual_kept: f64,
    /// This step's length as a share of the stable step, in (0, 1]: the weight of its
    /// pressure in `Fluid::surface_pressure`.
    pub step_share: f64,
}

/// Wall-clock split of the last step [s].
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    pub neighbours: f64,
    pub assembly: f64,
    pub solve: f64,
    pub update: f64,
    pub iterations: usize,
    pub unknowns: usize,
    pub nnz: usize,
}

/// What one step did besides moving particles.
#[derive(Clone, Copy, Debug, Default)]
pub struct StepReport {
    /// Particles that crossed a wall by less than dx and were reflected back.
    pub wall_corrections: u64,
    /// Particles removed beyond the outlet region.
    pub removed: u64,
    pub solve: Option<SolveStatsCopy>,
}

#[derive(Clone, Copy, Debug, Default)]
pub struct SolveStatsCopy {
    pub iterations: usize,
    pub relative_residual: f64,
}

/// Scratch of a step, reused.
#[derive(Default)]
pub struct Stepper {
    /// the residual divergence of this step (→ `Fluid::residual`), and the new velocity with
    /// its ghosts it is taken from
    res: Vec<f64>,
    res_u: Vec<f64>,
    res_v: Vec<f64>,
    ax: Vec<f64>,
    ay: Vec<f64>,
    au: Vec<f64>,
    av: Vec<f64>,
    ap: Vec<f64>,
    /// ghost g (index nf + g): source and kind
    gsrc: Vec<u32>,
    gkind: Vec<u8>,
    cells: CellList,
    divr: Vec<f64>,
    fs: Vec<u8>,
    minv: Vec<[f64; 4]>,
    /// the part of g the corrected gradient of the hydrostatic ρ g·x misses
    /// (`op::Correction::unresolved` g; 0 in a full neighbourhood and with the paper's scheme)
    gmiss: Vec<[f64; 2]>,
    div: Vec<f64>,
    unknown: Vec<u32>,
    row_of: Vec<u32>,
    ppe: Ppe,
    direct: Direct,
    nx: Vec<f64>,
    ny: Vec<f64>,
    nu: Vec<f64>,
    nv: Vec<f64>,
    gcx: Vec<f64>,
    dval: Vec<f64>,
    gcy: Vec<f64>,
    flag: Vec<u8>,
    pt: Vec<f64>,
    /// the split `Fluid::surface_pressure` (ghosts included), for the free-surface values
    pst: Vec<f64>,
    gpx: Vec<f64>,
    gpy: Vec<f64>,
    /// the last step's pressure gradient at the free-surface particles (0 at the others)
    sgx: Vec<f64>,
    sgy: Vec<f64>,
    /// contact cone: S (particles, then ghosts), ∇S (likewise), and per particle its PPE source
    /// term D(∇S) − L(S) and gradient correction ∇S − G(S)
    cs: Vec<f64>,
    csx: Vec<f64>,
    csy: Vec<f64>,
    cb: Vec<f64>,
    cgx: Vec<f64>,
    cgy: Vec<f64>,
    pub timings: Timings,
    /// Fluid particles of the last completed step (0 after a failed one): its scratch (∇·r,
    /// ∇·v*, new positions) is still valid for diagnostics.
    last_nf: usize,
}

const NONE: u32 = u32::MAX;

/// The hydrostatic part ρ g·x of the Corrected scheme's splitting p = ρ g·x + p̃ (0 with the
/// paper's scheme, where p̃ = p).
#[derive(Clone, Copy)]
struct Hydrostatic {
    rho: f64,
    g: [f64; 2],
    split: bool,
}

impl Hydrostatic {
    #[inline]
    fn at(self, x: f64, y: f64) -> f64 {
        if self.split {
            self.rho * (self.g[0] * x + self.g[1] * y)
        } else {
            0.0
        }
    }
}

/// The corrected gradient Γ⁻¹ Σⱼ V (fⱼ − f̂ᵢ) ∇ᵢWᵢⱼ of eq. (29) at particle i. The reference f̂ᵢ is
/// fᵢ itself, or, with `about_fit` (an unknown of the PPE, `Params::gradient_about_fit`), the
/// neighbours' least-squares plane at xᵢ: exact for linear f either way, but then a spike in f at
/// i pushes only its neighbours, never i itself (docs/method.md step 9).
#[inline]
fn corrected_gradient(nbs: &[Nb], vol: f64, minv: &[f64; 4], fi: f64, f: impl Fn(usize) -> f64, about_fit: bool) -> [f64; 2] {
    op::apply(minv, if about_fit { op::gradient_sum_about_fit(nbs, vol, fi, f) } else { op::gradient_sum(nbs, vol, fi, f) })
}

/// Append to a fluid field (length nf) its ghosts' values: ghost g copies its source's value
/// (a scalar evenly mirrored across the wall).
fn copy_onto_ghosts(gsrc: &[u32], f: &mut Vec<f64>) {
    for &s in gsrc {
        let v = f[s as usize];
        f.push(v);
    }
}

/// Append to a fluid vector field (length nf) its ghosts' values, mirrored across their wall
/// (normal component reversed), as a velocity.
fn mirror_onto_ghosts(geo: &Geometry, gsrc: &[u32], gkind: &[u8], u: &mut Vec<f64>, v: &mut Vec<f64>) {
    for (&s, &kind) in gsrc.iter().zip(gkind) {
        let (a, b) = geo.mirror_velocity(kind as usize, u[s as usize], v[s as usize]);
        u.push(a);
        v.push(b);
    }
}

impl Stepper {
    /// One projection step of length dt. `accept` sees the new positions and velocities before
    /// they are committed and may refuse them (a run-level check, e.g. the pipe's nose
    /// kinematics) with a message. On error the fluid is left as it was before the step.
    pub fn step(
        &mut self,
        fl: &mut Fluid,
        geo: &Geometry,
        prm: &Params,
        (dt, step, time): (f64, u64, f64),
        accept: impl FnOnce(&[f64], &[f64], &[f64], &[f64]) -> std::result::Result<(), String>,
    ) -> Result<StepReport> {
        let t0 = Instant::now();
        self.last_nf = 0;
        let nf = fl.x.len();
        let g = prm.gravity;
        let diverged = |what: String| Error::Diverged { step, time, what };
        // Corrected scheme: hydrostatic splitting p = ρ g·x + p̃. The ghosts copy p̃, which is
        // the hydrostatically corrected ghost pressure p_ghost = p_src + ρ g·(x_ghost − x_src)
        // (dp/dn = ρ g·n on the wall); gravity then acts through the exact corrected gradient
        // of the linear ρ g·x, so the state at rest is an exact discrete equilibrium.
        // Paper scheme: p̃ = p, ghosts copy it, eq. (26).
        let split = prm.scheme == Scheme::Corrected;
        let ph = Hydrostatic { rho: prm.density, g, split };
        // the residual damping is the Corrected scheme's (`Method::residual_damping_cfl`)
        let keep_residual = prm.keep_residual && split;

        // --- ghosts and neighbours ------------------------------------------------------------
        self.place_ghosts(&fl.x, &fl.y, geo, prm.kernel.support);
        self.build_neighbours(nf, geo, &prm.kernel).map_err(|e| match e {
            SearchError::Extent(w, h) => diverged(format!("particles spread over {w:.3e} × {h:.3e} m")),
            SearchError::Crowded(i) => diverged(format!(
                "particle {i} at ({:.5}, {:.5}) m has more than {} neighbours (particles clustered)",
                fl.x[i],
                fl.y[i],
                crate::sph::neighbours::MAX_NEIGHBOURS
            )),
        })?;
        let t1 = Instant::now();

        // --- predictor: v* = vⁿ + g Δt, eq. (23) ------------------------------------------
        // (split: g Δt is carried by the hydrostatic part, v* − g Δt = vⁿ is what is
        // projected; its divergence is that of v*, as ∇·g = 0.) Ghosts: v* mirrored, v·n = 0.
        let gdt = if split { [0.0, 0.0] } else { [g[0] * dt, g[1] * dt] };
        self.au.clear();
        self.av.clear();
        self.au.extend(fl.u.iter().map(|u| u + gdt[0]));
        self.av.extend(fl.v.iter().map(|v| v + gdt[1]));
        mirror_onto_ghosts(geo, &self.gsrc, &self.gkind, &mut self.au, &mut self.av);

        // --- free surface, correction matrices, PPE source ------------------------------------
        self.free_surface_and_source(fl, prm);

        // --- the contact corner's cone, handled exactly (`contact`) ---------------------------
        let cone = if split && prm.contact_cone { self.contact_cone(fl, geo, prm) } else { None };
        // the contact is a stagnation point (`ContactCone::stagnation_pressure`); the top wall
        // lies at y = d, so the nose's speed is averaged over NOSE_SPEED_TIME √(d/g) (kept with
        // the fluid, committed with the step)
        let mut nose_speed = fl.nose_speed;
        let stagnation = cone.and_then(|cn| {
            let tau = NOSE_SPEED_TIME * (cn.yc / g[0].hypot(g[1])).sqrt();
            nose_speed.update(cn.xc, time, tau).map(|speed| (cn, speed))
        });

        // The last step's split pressure p̃ (ghosts included) on the current neighbourhoods (the
        // pressures move with their particles): the consistent source takes gradients of it,
        // the surface values of its time average `Fluid::surface_pressure`.
        let from_gradient = split && prm.surface_pressure_from_gradient && fl.last_dt > 0.0;
        let consistent = split && prm.consistent_source && fl.last_dt > 0.0;
        if consistent {
            self.pt.clear();
            self.pt.extend((0..nf).map(|i| fl.p[i] - ph.at(fl.x[i], fl.y[i])));
            copy_onto_ghosts(&self.gsrc, &mut self.pt);
        }
        if from_gradient {
            let ps = if fl.surface_pressure.len() == nf { &fl.surface_pressure } else { &fl.p };
            self.pst.clear();
            self.pst.extend((0..nf).map(|i| ps[i] - ph.at(fl.x[i], fl.y[i])));
            copy_onto_ghosts(&self.gsrc, &mut self.pst);
        }

        // --- the free surface's pressures, the PPE's source corrections, assembly, solve -------
        self.surface_values(fl, prm, ph, from_gradient, stagnation);
        if consistent {
            self.subtract_consistent_source(fl, geo, prm);
        }
        self.damp_residual(fl, prm);
        let nu = self.assemble(fl, prm, ph, dt, cone.is_some());
        let t2 = Instant::now();
        let stats = self.solve(fl, prm, (step, time))?;
        let t3 = Instant::now();

        // --- corrector, eq. (29)-(31), shifting, walls -------------------------------------------
        self.gather_pressures(nf);
        self.correct(fl, prm, dt, cone.is_some());
        if keep_residual {
            self.store_residual(geo, nf, prm.volume);
        }
        if prm.shifting {
            self.shift(fl, prm, ph, dt);
        }
        let wall_corrections = self.keep_off_walls(fl, geo, prm).map_err(diverged)?;
        accept(&self.nx[..nf], &self.ny[..nf], &self.nu[..nf], &self.nv[..nf]).map_err(diverged)?;

        // --- commit, removing particles that left the region ---------------------------------
        let removed = self.commit(fl, geo, ph, keep_residual, prm.step_share);
        fl.last_dt = dt;
        fl.nose_speed = nose_speed;
        let t4 = Instant::now();
        self.timings = Timings {
            neighbours: (t1 - t0).as_secs_f64(),
            assembly: (t2 - t1).as_secs_f64(),
            solve: (t3 - t2).as_secs_f64(),
            update: (t4 - t3).as_secs_f64(),
            iterations: stats.iterations,
            unknowns: nu,
            nnz: self.ppe.nnz(),
        };
        Ok(StepReport {
            wall_corrections,
            removed,
            solve: Some(SolveStatsCopy { iterations: stats.iterations, relative_residual: stats.relative_residual }),
        })
    }

    /// Writes the step's new state into the fluid, without the particles that left the
    /// region; returns how many left.
    fn commit(&mut self, fl: &mut Fluid, geo: &Geometry, ph: Hydrostatic, keep_residual: bool, share: f64) -> u64 {
        let nf = fl.x.len();
        let mut m = 0;
        fl.fs.resize(nf, 0);
        fl.residual.resize(if keep_residual { nf } else { 0 }, 0.0);
        // A whole stable step (or the first) leaves no average: `surface_pressure` stays empty,
        // which reads as `p`. A step cut short averages into the last one (or into `p`).
        let averaged = share < 1.0 && fl.last_dt > 0.0;
        let had_average = fl.surface_pressure.len() == nf;
        fl.surface_pressure.resize(if averaged { nf } else { 0 }, 0.0);
        for i in 0..nf {
            if geo.keeps(self.nx[i], self.ny[i]) {
                fl.x[m] = self.nx[i];
                fl.y[m] = self.ny[i];
                fl.u[m] = self.nu[i];
                fl.v[m] = self.nv[i];
                let p = self.ap[i] + ph.at(self.nx[i], self.ny[i]);
                if averaged {
                    // read before fl.p[m] (m ≤ i) is overwritten
                    let before = if had_average { fl.surface_pressure[i] } else { fl.p[i] };
                    fl.surface_pressure[m] = before + share * (p - before);
                }
                fl.p[m] = p;
                fl.fs[m] = self.fs[i];
                if keep_residual {
                    fl.residual[m] = self.res[i];
                }
                m += 1;
            }
        }
        self.last_nf = nf;
        for a in [&mut fl.x, &mut fl.y, &mut fl.u, &mut fl.v, &mut fl.p] {
            a.truncate(m);
        }
        fl.fs.truncate(m);
        fl.residual.truncate(m);
        fl.surface_pressure.truncate(m);
        (nf - m) as u64
    }

    /// The contact cone of this step, if there is one: fills S and ∇S on particles and ghosts,
    /// the PPE term D(∇S) − L(S) and the gradient correction ∇S − G(S) (zero where the cone and
    /// its kernel sums do not reach).
    fn contact_cone(&mut self, fl: &Fluid, geo: &Geometry, prm: &Params) -> Option<ContactCone> {
        let top = geo.walls.iter().find(|w| w.axis == 1 && w.side < 0.0)?;
        let nf = fl.x.len();
        let cone = ContactCone::find(&fl.x, &fl.y, &self.fs[..nf], prm.nose?, top.c, top.hi, prm.dy, prm.gravity, prm.density)?;
        let (k, vol) = (&prm.kernel, prm.volume);
        for v in [&mut self.cs, &mut self.csx, &mut self.csy, &mut self.cb, &mut self.cgx, &mut self.cgy] {
            v.clear();
            v.resize(nf, 0.0);
        }
        self.cs.par_iter_mut().zip(self.csx.par_iter_mut().zip(self.csy.par_iter_mut())).enumerate().with_min_len(256).for_each(
            |(i, (s, (sx, sy)))| {
                let (v, g) = cone.at(fl.x[i], fl.y[i]);
                (*s, *sx, *sy) = (v, g[0], g[1]);
            },
        );
        // S is even across the top wall (its apex lies on it), so ghosts copy it and mirror ∇S
        copy_onto_ghosts(&self.gsrc, &mut self.cs);
        mirror_onto_ghosts(geo, &self.gsrc, &self.gkind, &mut self.csx, &mut self.csy);
        let (cells, cs, csx, csy, minv, fs) = (&self.cells, &self.cs, &self.csx, &self.csy, &self.minv, &self.fs);
        let reach = cone.r0 + k.support;
        let fit = prm.gradient_about_fit;
        self.cb.par_iter_mut().zip(self.cgx.par_iter_mut().zip(self.cgy.par_iter_mut())).enumerate().with_min_len(256).for_each(
            |(i, (b, (gx, gy)))| {
                if cone.within(fl.x[i], fl.y[i], reach) {
                    let nbs = cells.of(i);
                    // the corrector's own gradient, so that G(p̃ − S) + ∇S is what it applies
                    let gd = corrected_gradient(nbs, vol, &minv[i], cs[i], |j| cs[j], fit && fs[i] == 0);
                    (*gx, *gy) = (csx[i] - gd[0], csy[i] - gd[1]);
                    *b = op::divergence(nbs, vol, csx[i], csy[i], csx, csy, Some(&minv[i])) - op::laplacian(nbs, vol, cs[i], |j| cs[j]);
                }
            },
        );
        Some(cone)
    }

    /// ∇·r and the PPE source ∇·v* (0 on free-surface particles) of the last completed step,
    /// for the particles it kept, in the order of the fluid after it (diagnostics only).
    pub fn last_step_fields(&self, geo: &Geometry) -> (Vec<f64>, Vec<f64>) {
        (self.kept(geo).map(|i| self.divr[i]).collect(), self.kept(geo).map(|i| self.div[i]).collect())
    }

    /// Velocity change of the corrector (v after it minus v*) of the last completed step, for the
    /// particles it kept (diagnostics only): the whole acceleration times Δt with the hydrostatic
    /// splitting (Corrected, v* = vⁿ), the pressure part only with the paper's scheme.
    pub fn last_step_velocity_change(&self, geo: &Geometry) -> (Vec<f64>, Vec<f64>) {
        (self.kept(geo).map(|i| self.nu[i] - self.au[i]).collect(), self.kept(geo).map(|i| self.nv[i] - self.av[i]).collect())
    }

    /// Indices (in the last completed step's order) of the particles that step kept.
    fn kept<'a>(&'a self, geo: &'a Geometry) -> impl Iterator<Item = usize> + 'a {
        (0..self.last_nf).filter(move |&i| geo.keeps(self.nx[i], self.ny[i]))
    }

    /// Operators on a given particle set, for tests: neighbour lists with the scene's ghosts.
    pub fn neighbours_only(&mut self, x: &[f64], y: &[f64], geo: &Geometry, k: &Wendland) -> &CellList {
        self.place_ghosts(x, y, geo, k.support);
        let _ = self.build_neighbours(x.len(), geo, k);
        &self.cells
    }

    /// Positions of the fluid particles, then of their wall ghosts (with source and kind).
    fn place_ghosts(&mut self, x: &[f64], y: &[f64], geo: &Geometry, support: f64) {
        self.ax.clear();
        self.ay.clear();
        self.ax.extend_from_slice(x);
        self.ay.extend_from_slice(y);
        self.gsrc.clear();
        self.gkind.clear();
        for i in 0..x.len() {
            let (ax, ay, gsrc, gkind) = (&mut self.ax, &mut self.ay, &mut self.gsrc, &mut self.gkind);
            geo.ghosts_of(x[i], y[i], support, |kind, gx, gy| {
                ax.push(gx);
                ay.push(gy);
                gsrc.push(i as u32);
                gkind.push(kind as u8);
            });
        }
    }

    /// Neighbour lists of the nf fluid particles over fluid and ghosts; a ghost counts only
    /// where its wall segment is seen from the particle, with its wall's weight.
    fn build_neighbours(&mut self, nf: usize, geo: &Geometry, k: &Wendland) -> std::result::Result<(), SearchError> {
        let (ax, ay, gsrc, gkind) = (&self.ax, &self.ay, &self.gsrc, &self.gkind);
        self.cells.build(ax, ay, nf, k, |i, j| {
            if j < nf {
                return Some(1.0);
            }
            let s = gsrc[j - nf] as usize;
            let kind = gkind[j - nf] as usize;
            geo.sees(kind, ax[i], ay[i], ax[s], ay[s]).then(|| geo.weight(kind))
        })
    }

    /// All particle positions of the last neighbour build (fluid, then ghosts).
    pub fn all_positions(&self) -> (&[f64], &[f64]) {
        (&self.ax, &self.ay)
    }
}
