//! The public driver: build a scene, step it, read outputs, save and restore state.
//!
//! Each `Solver` owns its rayon thread pool and runs every step inside it; the results are
//! bit-identical whatever the thread count (every parallel loop writes its own particle, every
//! reduction is summed by fixed chunks in a fixed order).

use crate::config::{Method, SceneConfig};
use crate::error::{Error, Result};
use crate::isph::stepper::{Fluid, Params, Stepper, Timings};
pub use crate::isph::PpeSolver;
use crate::observe::Observer;
use crate::outputs::Outputs;
use crate::scene::{self, Geometry, Lattice};
use crate::sph::kernel::Wendland;
use serde::{Deserialize, Serialize};

/// Borrowed particle arrays, for visualisation (same order, same length).
pub struct Particles<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub u: &'a [f64],
    pub v: &'a [f64],
    pub p: &'a [f64],
    /// 1 where the particle carries the free-surface condition p = 0.
    pub free_surface: &'a [u8],
}

/// Smoothing length over particle spacing (the paper's horizontal runs).
pub const H_OVER_DX: f64 = 1.5;

/// Everything a run needs to continue: this is what `save_state` writes.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct State {
    scene: SceneConfig,
    method: Method,
    time: f64,
    steps: u64,
    fluid: Fluid,
    dx: f64,
    dy: f64,
    volume: f64,
    max_speed: f64,
    observer: Option<Observer>,
    wall_corrections: u64,
    removed: u64,
    last_iterations: u64,
    #[serde(default)]
    ppe_solver: PpeSolver,
}

/// Run statistics beyond `Outputs`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Diagnostics {
    /// Particles reflected back after crossing a wall by less than dx, summed over the run.
    pub wall_corrections: u64,
    /// Particles removed beyond the outlet region, summed over the run.
    pub removed: u64,
    /// CG iterations of the last pressure solve.
    pub last_iterations: u64,
    /// Wall time split of the last step.
    pub timings: Timings,
}

pub struct Solver {
    st: State,
    geometry: Geometry,
    stepper: Stepper,
    pool: rayon::ThreadPool,
}

const MAGIC: &[u8; 8] = b"PISPHST\0";
/// Bumped whenever the state's layout changes (6: `Method::gradient_about_neighbour_fit`; 9:
/// `Method::surface_pressure_from_gradient`; 10: `Method::surface_depth_from_spacing`; 11:
/// `Fluid::surface_pressure`; 12: the payload's checksum).
const VERSION: u32 = 12;

/// FNV-1a of the state's payload, stored after it: a state changed in transit (a flipped bit
/// in a particle's position) is refused rather than restored and stepped.
fn checksum(payload: &[u8]) -> u64 {
    crate::fnv::fnv1a(crate::fnv::BASIS, payload)
}

impl Solver {
    /// Validate the configuration and lay down the initial particles.
    pub fn new(scene: SceneConfig, method: Method) -> Result<Solver> {
        scene.validate()?;
        method.validate()?;
        let lat = Lattice::of(&scene);
        let n = lat.x.len();
        let observer = match &scene {
            SceneConfig::Pipe(c) => Some(Observer::new(c, lat.dx, lat.volume)),
            _ => None,
        };
        let fluid = Fluid {
            x: lat.x,
            y: lat.y,
            u: vec![0.0; n],
            v: vec![0.0; n],
            p: vec![0.0; n],
            fs: vec![0; n],
            last_dt: 0.0,
            residual: Vec::new(),
            nose_speed: Default::default(),
            surface_pressure: Vec::new(),
        };
        let geometry = scene::geometry(&scene, H_OVER_DX * lat.dx, lat.dx, lat.dy);
        let pool = build_pool(method.threads)?;
        let mut s = Solver {
            st: State {
                scene,
                method,
                time: 0.0,
                steps: 0,
                fluid,
                dx: lat.dx,
                dy: lat.dy,
                volume: lat.volume,
                max_speed: 0.0,
                observer,
                wall_corrections: 0,
                removed: 0,
                last_iterations: 0,
                ppe_solver: PpeSolver::default(),
            },
            geometry,
            stepper: Stepper::default(),
            pool,
        };
        s.observe();
        Ok(s)
    }

    pub fn scene(&self) -> &SceneConfig {
        &self.st.scene
    }

    pub fn method(&self) -> &Method {
        &self.st.method
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.st.time
    }

    /// Initial particle spacing dx [m] (h = 1.5 dx).
    pub fn spacing(&self) -> f64 {
        self.st.dx
    }

    /// Area carried by each particle [m²].
    pub fn particle_volume(&self) -> f64 {
        self.st.volume
    }

    /// The pipe observer (front history, arrival time); None for the other scenes.
    pub fn observer(&self) -> Option<&Observer> {
        self.st.observer.as_ref()
    }

    /// Choose the pressure solver (default: the faster one as measured, docs/performance.md).
    pub fn set_ppe_solver(&mut self, s: PpeSolver) {
        self.st.ppe_solver = s;
    }

    pub fn diagnostics(&self) -> Diagnostics {
        Diagnostics {
            wall_corrections: self.st.wall_corrections,
            removed: self.st.removed,
            last_iterations: self.st.last_iterations,
            timings: self.stepper.timings,
        }
    }

    fn params(&self) -> Params {
        let scene = &self.st.scene;
        let g = scene::gravity(scene);
        let gmag = (g[0] * g[0] + g[1] * g[1]).sqrt();
        Params {
            kernel: Wendland::new(H_OVER_DX * self.st.dx),
            dx: self.st.dx,
            dy: self.st.dy,
            volume: self.st.volume,
            density: scene::density(scene),
            gravity: g,
            scheme: self.st.method.scheme,
            shifting: self.st.method.shifting,
            consistent_source: self.st.method.consistent_source,
            contact_cone: self.st.method.contact_cone,
            gradient_about_fit: self.st.method.scheme == crate::config::Scheme::Corrected && self.st.method.gradient_about_neighbour_fit,
            surface_pressure_from_gradient: self.st.method.surface_pressure_from_gradient,
            surface_depth_from_spacing: self.st.method.surface_depth_from_spacing,
            nose: self.st.observer.as_ref().map(|o| o.outputs().front_position),
            shift_relative_speed: self.st.method.shift_speed == crate::config::ShiftSpeed::Relative,
            shift_coefficient: self.st.method.shift_coefficient,
            shift_coefficient_tension_near_surface: self.st.method.shift_coefficient_tension_near_surface,
            shift_normal_near_surface: self.st.method.shift_normal_removal == crate::config::ShiftNormalRemoval::NearSurface,
            tolerance: self.st.method.solver_tolerance,
            ppe_solver: self.st.ppe_solver,
            runaway_speed: 20.0 * (gmag * scene::speed_scale_length(scene)).sqrt(),
            keep_residual: false,
            residual_kept: 0.0,
            step_share: 1.0,
        }
    }

    /// The time step the next `step()` would take [s]: no particle may move more than
    /// cfl·dx in it, with the actual largest speed U and gravity g: (U + g Δt) Δt = cfl·dx.
    pub fn next_dt(&self) -> f64 {
        self.step_at_courant(self.st.method.cfl)
    }

    /// The step (U + g Δt) Δt = c·dx gives at the actual largest speed U.
    fn step_at_courant(&self, c: f64) -> f64 {
        let g = scene::gravity(&self.st.scene);
        let gm = (g[0] * g[0] + g[1] * g[1]).sqrt();
        let s = c * self.st.dx;
        let u = self.st.max_speed;
        if gm > 0.0 {
            2.0 * s / (u + (u * u + 4.0 * gm * s).sqrt())
        } else if u > 0.0 {
            s / u
        } else {
            s
        }
    }

    /// One time step of the stable size. Returns the step taken [s].
    pub fn step(&mut self) -> Result<f64> {
        self.step_limited(f64::INFINITY)
    }

    /// One time step, no longer than `max_dt` (used to land exactly on a communication point).
    pub fn step_limited(&mut self, max_dt: f64) -> Result<f64> {
        if !(max_dt > 0.0) {
            return Err(Error::InvalidConfig(format!("max_dt must be positive, got {max_dt}")));
        }
        let stable = self.next_dt();
        let dt = stable.min(max_dt);
        let mut prm = self.params();
        prm.step_share = dt / stable;
        // `Method::residual_damping_cfl`: a step shorter than τ projects only the fraction Δt/τ
        // of the divergence the last projection left. The residual is kept where steps can be
        // shorter than τ: all of them when cfl < C_τ, and those that land on a host's instants
        // (a finite max_dt). Projected whole in a step cut short, it came back as a pressure
        // ∝ 1/Δt that the next step's free-surface values took up (docs/validation.md,
        // "Landing on a host's instants"). Plain steps (`step`, cfl ≥ C_τ) skip its cost.
        let m = &self.st.method;
        let may_be_short = m.residual_damping_cfl > m.cfl || (max_dt.is_finite() && m.residual_damping_cfl > 0.0);
        if prm.scheme == crate::config::Scheme::Corrected && !m.consistent_source && may_be_short {
            prm.keep_residual = true;
            prm.residual_kept = 1.0 - (dt / self.step_at_courant(m.residual_damping_cfl)).min(1.0);
        }
        let (st, stepper, geo) = (&mut self.st, &mut self.stepper, &self.geometry);
        let (step, time) = (st.steps + 1, st.time);
        let (fluid, observer) = (&mut st.fluid, &mut st.observer);
        let mut front = None;
        let report = self.pool.install(|| {
            stepper.step(fluid, geo, &prm, (dt, step, time), |x, y, u, v| {
                if let Some(o) = observer.as_mut() {
                    front = Some(o.checked_front(x, y, u, v, dt)?);
                }
                Ok(())
            })
        })?;
        st.time += dt;
        st.steps += 1;
        st.wall_corrections += report.wall_corrections;
        st.removed += report.removed;
        st.last_iterations = report.solve.map(|s| s.iterations as u64).unwrap_or(0);
        st.max_speed = max_speed(&st.fluid);
        if let (Some(o), Some(front)) = (st.observer.as_mut(), front) {
            // the particles removed in the commit lay beyond the outlet region, outside the
            // observer's grid: the nose of the proposed positions is that of the committed ones
            let f = &st.fluid;
            o.update_with_front(st.time, front, &f.x, &f.y, &f.u, f.reported_pressure());
        }
        Ok(dt)
    }

    fn observe(&mut self) {
        let st = &mut self.st;
        if let Some(o) = st.observer.as_mut() {
            let f = &st.fluid;
            o.update(st.time, &f.x, &f.y, &f.u, &f.v, f.reported_pressure());
        }
    }

    /// Step until `t_end`, landing on it exactly. The time left is shared evenly among the
    /// steps it needs (none longer than the stable step), so that no step is a sliver: a step
    /// much shorter than the one before answers that step's divergence with a pressure ∝ 1/Δt,
    /// which the next step's free-surface values took up; sampled every 0.05 √(d/g), a tube at
    /// 0.5° diverged and one at 80° took 20000 wall reflections (docs/validation.md, "Landing
    /// on a host's instants"). Asked for less than a stable step, it takes what is asked.
    pub fn advance_to(&mut self, t_end: f64) -> Result<()> {
        if !t_end.is_finite() {
            return Err(Error::InvalidConfig(format!("target time must be finite, got {t_end}")));
        }
        while self.st.time < t_end {
            let remaining = t_end - self.st.time;
            if remaining <= 1e-12 * t_end.abs().max(1.0) {
                self.st.time = t_end;
                break;
            }
            let steps = (remaining / self.next_dt()).ceil().max(1.0);
            if !(steps < 1e15) {
                return Err(Error::InvalidConfig(format!(
                    "target time {t_end:e} s lies {remaining:e} s ahead, about {steps:.1e} steps of {:.3e} s: too far to step to",
                    self.next_dt()
                )));
            }
            self.step_limited(remaining / steps)?;
            if t_end - self.st.time < 1e-12 * t_end.abs().max(1.0) {
                self.st.time = t_end;
            }
        }
        Ok(())
    }

    /// The gate opening at the outlet plane, 0..=1 (pipe scene only; ignored otherwise).
    pub fn set_valve_opening(&mut self, opening: f64) -> Result<()> {
        if !(opening.is_finite() && (0.0..=1.0).contains(&opening)) {
            return Err(Error::InvalidConfig(format!("valve_opening must lie in [0, 1], got {opening}")));
        }
        if let SceneConfig::Pipe(c) = &mut self.st.scene {
            if c.valve_opening != opening {
                c.valve_opening = opening;
                if let Some(o) = self.st.observer.as_mut() {
                    o.set_valve_opening(opening);
                }
                self.geometry = scene::geometry(&self.st.scene, H_OVER_DX * self.st.dx, self.st.dx, self.st.dy);
            }
        }
        Ok(())
    }

    pub fn outputs(&self) -> Outputs {
        let st = &self.st;
        let n = st.fluid.x.len();
        let mut o = match &st.observer {
            Some(obs) => obs.outputs(),
            None => Outputs { liquid_volume: n as f64 * st.volume, ..Default::default() },
        };
        (o.time, o.steps, o.particles) = (st.time, st.steps, n as u64);
        for v in [
            &mut o.outflow_rate,
            &mut o.front_position,
            &mut o.front_speed,
            &mut o.froude_number,
            &mut o.froude_number_depth,
            &mut o.cavity_depth,
            &mut o.liquid_volume,
            &mut o.closed_end_pressure,
        ] {
            if !v.is_finite() {
                *v = 0.0;
            }
        }
        o
    }

    /// ∇·r (free-surface indicator) and the PPE source ∇·v* of every particle at the last step,
    /// same order as `particles()` (diagnostics; empty before the first step).
    pub fn last_step_fields(&self) -> (Vec<f64>, Vec<f64>) {
        self.stepper.last_step_fields(&self.geometry)
    }

    /// Length of the last step [s] (diagnostics).
    pub fn last_dt(&self) -> f64 {
        self.st.fluid.last_dt
    }

    /// Velocity change of the last step's corrector, same order as `particles()` (diagnostics;
    /// with the Corrected scheme it is the whole acceleration times `last_dt()`).
    pub fn last_step_velocity_change(&self) -> (Vec<f64>, Vec<f64>) {
        self.stepper.last_step_velocity_change(&self.geometry)
    }

    pub fn particles(&self) -> Particles<'_> {
        let f = &self.st.fluid;
        Particles { x: &f.x, y: &f.y, u: &f.u, v: &f.v, p: f.reported_pressure(), free_surface: &f.fs }
    }

    /// The complete state as bytes: an 8-byte magic, a u32 format version, then the bincode
    /// payload. Restoring it and stepping again gives bit-identical results.
    pub fn save_state(&self) -> Vec<u8> {
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&VERSION.to_le_bytes());
        // serialising plain data into a Vec cannot fail
        b.extend_from_slice(&bincode::serialize(&self.st).unwrap_or_default());
        let sum = checksum(&b[12..]);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err(Error::BadState("not a pipe_isph solver state".into()));
        }
        let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if version != VERSION {
            return Err(Error::BadState(format!("state format version {version}, this build reads {VERSION}")));
        }
        if bytes.len() < 20 {
            return Err(Error::BadState("truncated state".into()));
        }
        let (payload, sum) = bytes[12..].split_at(bytes.len() - 20);
        if sum != checksum(payload).to_le_bytes() {
            return Err(Error::BadState("state does not match its checksum: corrupt or truncated".into()));
        }
        let st: State = bincode::deserialize(payload).map_err(|e| Error::BadState(format!("corrupt or truncated state: {e}")))?;
        if bincode::serialized_size(&st).ok() != Some(payload.len() as u64) {
            return Err(Error::BadState("state has trailing bytes".into()));
        }
        st.scene.validate().map_err(|e| Error::BadState(format!("state holds an invalid scene: {e}")))?;
        st.method.validate().map_err(|e| Error::BadState(format!("state holds an invalid method: {e}")))?;
        let f = &st.fluid;
        let n = f.x.len();
        if [f.y.len(), f.u.len(), f.v.len(), f.p.len(), f.fs.len()].iter().any(|&l| l != n) {
            return Err(Error::BadState("particle arrays of different lengths".into()));
        }
        if !(st.dx > 0.0 && st.dy > 0.0 && st.volume > 0.0 && st.time.is_finite()) {
            return Err(Error::BadState("invalid spacing or time".into()));
        }
        if f.x.iter().chain(&f.y).chain(&f.u).chain(&f.v).chain(&f.p).any(|v| !v.is_finite()) {
            return Err(Error::BadState("non-finite particle data".into()));
        }
        let threads = self.st.method.threads;
        self.st = st;
        self.st.method.threads = threads;
        self.geometry = scene::geometry(&self.st.scene, H_OVER_DX * self.st.dx, self.st.dx, self.st.dy);
        Ok(())
    }
}

fn build_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::InvalidConfig(format!("cannot start {threads} worker threads: {e}")))
}

/// Largest particle speed (max is exact in any order).
fn max_speed(f: &Fluid) -> f64 {
    f.u.iter().zip(&f.v).map(|(u, v)| (u * u + v * v).sqrt()).fold(0.0, f64::max)
}
