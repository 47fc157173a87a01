//! What to simulate (the scene) and how (the method). Validated before anything is allocated.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Which ISPH scheme to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Scheme {
    /// The paper as published: PPE source from the plain SPH divergence, eq. (24),
    /// mirror pressure copied, eq. (26).
    Paper,
    /// The default: PPE source from the trace of the renormalised velocity gradient and
    /// hydrostatically corrected wall-ghost pressure (see docs/method.md for why).
    Corrected,
}

/// Numerical method settings, shared by every scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Method {
    pub scheme: Scheme,
    /// Lind et al. (2012) particle shifting.
    pub shifting: bool,
    /// Coefficient A of the shifting D = A h U Δt (U: `shift_speed`; Skillen et al. 2013 use 1
    /// to 6 with U = |u|). Default 2
    /// (`isph::SHIFT_A`): it keeps the coarse, long-running layers ordered (with 0.5 the coarse
    /// long tube diverges, with 1 its nose never reaches the closed end). With A also round the nose the nose was held back at every resolution; that
    /// is `shift_coefficient_tension_near_surface`'s business (docs/validation.md, "Shifting
    /// strength" and "Shifting in tension").
    #[serde(default = "default_shift")]
    pub shift_coefficient: f64,
    /// Coefficient A of the shifting at particles in tension (p < 0) with a free-surface
    /// neighbour: in this flow the ring of particles round the cavity nose's stagnation point.
    /// Default 0 (`isph::SHIFT_A_TENSION_NEAR_SURFACE`): with A there the shift pushes them
    /// toward the cavity and holds the nose back by an amount that does not fall with
    /// refinement; with 0 Fr converges on Benjamin's ½ and every scene still runs
    /// (docs/validation.md, "Shifting in tension").
    #[serde(default = "default_shift_tension")]
    pub shift_coefficient_tension_near_surface: f64,
    /// Which particles lose the shift's component along the free-surface normal.
    #[serde(default)]
    pub shift_normal_removal: ShiftNormalRemoval,
    /// Courant number: dt = cfl * dx / max|u| (plus a gravity limit). Default 0.2
    /// (`DEFAULT_CFL`). Since the residual damping (`residual_damping_cfl`) a step below it
    /// gives the same nose within 0.0021 in Fr (14 and 20 across d); a step above it damps less (docs/validation.md,
    /// "The time step was a damping rate").
    pub cfl: f64,
    /// Corrected scheme: take out of the PPE source the divergence the last projection could
    /// not act on (a Rhie–Chow-type consistent source, docs/method.md). Default off: measured
    /// +0.003–0.006 in Fr, but with nothing left to correct the particles' own divergence the
    /// layer under the cavity expands (h/d 0.52 instead of 0.50 on the default scene,
    /// docs/validation.md, "Consistent source").
    #[serde(default)]
    pub consistent_source: bool,
    /// Corrected scheme: the pressure cone of the corner where the cavity's free surface meets
    /// the top wall is handled exactly, the kernel sums see only the smooth rest
    /// (`isph::contact`). Default on: it takes the nose's deficit out (Fr 0.48 → 0.49–0.50 at
    /// 20 across d); off, the nose runs 4% slow at 20 across d and 2% at 28
    /// (docs/validation.md, "The nose lands").
    #[serde(default = "default_true")]
    pub contact_cone: bool,
    /// Corrected scheme: the pressure gradient at a particle whose pressure is solved for is
    /// taken about the least-squares plane through its neighbours' pressures, not about its own
    /// (`sph::operators::neighbour_fit`). Both are exact for linear fields; the difference is
    /// that a pressure spike then exerts no force on its own particle. Where the kernel is cut
    /// (next to the free surface) the own-value form pushes a particle with a spike into the
    /// liquid, which compresses it and raises the spike: a loop whose gain per step does not
    /// shrink with Δt, so a smaller step diverged sooner. Default on (docs/validation.md, "The
    /// spike's push on itself").
    #[serde(default = "default_true")]
    pub gradient_about_neighbour_fit: bool,
    /// Corrected scheme: a free-surface particle, a depth δ inside the surface, carries the
    /// pressure −δ ∂p/∂n that the last step's normal pressure gradient gives there (p = 0
    /// on the surface), not the hydrostatic ρ (−g·n)⁺ δ of gravity alone. The two agree at
    /// rest; on the nose's curved face the centripetal acceleration is of the order of g, and
    /// the hydrostatic value left the layer under the cavity 5% thick at 20 across d and the
    /// nose's unexplained rest R twice as large. Default on (docs/validation.md, "The surface
    /// pressure from its gradient").
    #[serde(default = "default_true")]
    pub surface_pressure_from_gradient: bool,
    /// Corrected scheme (default on since the twentieth session): the depth of a free-surface
    /// particle's centre below the surface is V/(2s), s its spacing from its surface
    /// neighbours along the surface, not half the lattice's row dy/2. A particle of volume V
    /// with its neighbours s apart fills V/s normal to the surface; the two agree on the
    /// lattice at rest. On the horizontal tube it makes the nose's rest R fall with N again
    /// (+0.0012 at 56 across d against +0.0045) and the nose converge on ½ (0.4998 and 0.4997
    /// at 40 and 56 across d, where the half row runs 0.5008 and 0.5034); the tank at rest and
    /// the dam break's energy come closer to exact. Its 80° divergence of the nineteenth
    /// session was the landing's slivers (docs/validation.md, "The surface depth from the
    /// spacing, the default").
    #[serde(default = "default_true")]
    pub surface_depth_from_spacing: bool,
    /// The speed in the shift's D = A h U Δt.
    #[serde(default)]
    pub shift_speed: ShiftSpeed,
    /// Corrected scheme: the Courant number C_τ of the time τ over which the divergence the
    /// approximate projection leaves behind is projected again. The corrected gradient and
    /// Brookshaw's Laplacian are not exact partners, so 90–96% of the particle-scale divergence
    /// survives a projection; a step that takes all of it as PPE source again answers it with a
    /// pressure ∝ 1/Δt and a velocity kick. One kick per step made the damping of that noise,
    /// and with it the nose's speed, grow as the step shrank (Fr rose with ln C). A step of
    /// Δt < τ instead keeps the fraction 1 − Δt/τ of that divergence out of its source, so the
    /// damping acts at the rate 1/τ whatever Δt is; τ is the step (U + g τ) τ = C_τ dx gives.
    /// Default 0.2, the default `cfl`, so the default run is the one it was; 0 projects all of it
    /// every step, the scheme before (docs/validation.md, "The time step was a damping rate").
    /// Not applied with `consistent_source`, which takes its own estimate of that divergence out.
    #[serde(default = "default_residual_damping_cfl")]
    pub residual_damping_cfl: f64,
    /// Relative residual the pressure solve must reach.
    pub solver_tolerance: f64,
    /// Worker threads for the particle loops and the solve (0 = all cores).
    pub threads: usize,
}

/// Where the shift's normal component is removed (docs/method.md step 10).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShiftNormalRemoval {
    /// At the free-surface particles only (default: every scene stable, docs/validation.md).
    #[default]
    Surface,
    /// Also at every particle with a free-surface neighbour (Khayyer et al. 2017's optimised
    /// shifting): no shift toward the surface from the kernel's truncation, +0.014 in Fr at 28
    /// across d, but a coarse long tube (10 across d, L/d 20) diverges late in the draining.
    NearSurface,
}

/// The speed U in the shift's D = A h U Δt.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShiftSpeed {
    /// The largest speed relative to a fluid neighbour (default): Galilean invariant, no shift
    /// in uniform motion. With the contact cone the layer under the cavity then keeps
    /// Benjamin's depth (h/d 0.502 at 20 and 28 across d against 0.534 and 0.512 with |u|).
    #[default]
    Relative,
    /// The particle's own |u| (Skillen et al. 2013).
    Absolute,
}

fn default_true() -> bool {
    true
}

/// The default Courant number of the step (`Method::cfl`).
pub const DEFAULT_CFL: f64 = 0.2;

fn default_residual_damping_cfl() -> f64 {
    DEFAULT_CFL
}

fn default_shift() -> f64 {
    crate::isph::SHIFT_A
}

fn default_shift_tension() -> f64 {
    crate::isph::SHIFT_A_TENSION_NEAR_SURFACE
}

impl Default for Method {
    fn default() -> Self {
        Method {
            scheme: Scheme::Corrected,
            shifting: true,
            consistent_source: false,
            shift_coefficient: crate::isph::SHIFT_A,
            shift_coefficient_tension_near_surface: crate::isph::SHIFT_A_TENSION_NEAR_SURFACE,
            shift_normal_removal: ShiftNormalRemoval::Surface,
            contact_cone: true,
            gradient_about_neighbour_fit: true,
            surface_pressure_from_gradient: true,
            surface_depth_from_spacing: true,
            shift_speed: ShiftSpeed::Relative,
            cfl: DEFAULT_CFL,
            residual_damping_cfl: default_residual_damping_cfl(),
            solver_tolerance: 1e-6,
            threads: 0,
        }
    }
}

/// The pipe-emptying scene, in the tube frame: x from the closed end (0) to the open end (L),
/// y from the bottom wall (0) to the top wall (d). Gravity g (sin θ, −cos θ).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PipeConfig {
    /// Tube length L [m].
    pub length: f64,
    /// Tube height d [m] (the paper's d).
    pub height: f64,
    /// Inclination θ [deg], 0 (horizontal) to 90 (vertical), open end lower.
    pub inclination_deg: f64,
    /// Particles across d (the lattice row count is made odd, see scene::pipe).
    pub particles_per_height: u32,
    /// Density ρ [kg/m³].
    pub density: f64,
    /// Gravity g [m/s²].
    pub gravity: f64,
    /// Gate at the outlet plane, open from the bottom wall up to valve_opening·d (0..=1).
    pub valve_opening: f64,
    /// Length of the simulated outlet region beyond x = L and below y = 0, in units of d (at
    /// least one kernel support is kept). In d, not in h: the jet's fall in it sets the largest
    /// speed and so the time step, which must not change with the resolution
    /// (docs/validation.md, "The outlet region sets the time step").
    pub outlet_region: f64,
}

impl Default for PipeConfig {
    fn default() -> Self {
        PipeConfig {
            length: 1.0,
            height: 0.05,
            inclination_deg: 0.0,
            particles_per_height: 20,
            density: 1000.0,
            gravity: 9.81,
            valve_opening: 1.0,
            outlet_region: 0.45,
        }
    }
}

/// A closed tank at rest (hydrostatic validation): water depth `depth` in a box `width` wide.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TankConfig {
    pub width: f64,
    pub depth: f64,
    pub particles_per_depth: u32,
    pub density: f64,
    pub gravity: f64,
}

/// Martin & Moyce / Koshizuka & Oka dam break: a column `a` wide and 2a high at the left of a
/// tank `tank_length` long (4a in Koshizuka & Oka).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamBreakConfig {
    pub column_width: f64,
    pub tank_length: f64,
    pub particles_per_width: u32,
    pub density: f64,
    pub gravity: f64,
}

/// The scenes this engine knows. Nothing else.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SceneConfig {
    Pipe(PipeConfig),
    Tank(TankConfig),
    DamBreak(DamBreakConfig),
}

/// Largest particle count a scene may ask for (about 1.5 GB of solver state at ~10 kB/particle
/// including the sparse matrix); beyond it the configuration is refused, not attempted.
pub const MAX_PARTICLES: f64 = 2.0e6;

/// The span of a positive magnitude in SI units (a length, a density, gravity): far beyond it
/// the pressure scale ρ g d over- or underflows and the solve fails with a NaN that names
/// nothing.
pub const MAGNITUDE_SPAN: (f64, f64) = (1e-9, 1e9);

/// A positive magnitude within `MAGNITUDE_SPAN` (also the FFI's check of its positive reals).
pub(crate) fn positive(name: &str, v: f64) -> Result<()> {
    let (lo, hi) = MAGNITUDE_SPAN;
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else if v.is_finite() && v > 0.0 {
        Err(Error::InvalidConfig(format!("{name} must lie in [{lo:e}, {hi:e}] (SI units), got {v:e}")))
    } else {
        Err(Error::InvalidConfig(format!("{name} must be a positive finite number, got {v}")))
    }
}

fn count(name: &str, n: u32, min: u32) -> Result<()> {
    if n >= min {
        Ok(())
    } else {
        Err(Error::InvalidConfig(format!("{name} must be at least {min}, got {n}")))
    }
}

fn within(name: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Error::InvalidConfig(format!("{name} must lie in [{lo}, {hi}], got {v}")))
    }
}

fn particle_budget(estimate: f64) -> Result<()> {
    if estimate <= MAX_PARTICLES {
        Ok(())
    } else {
        Err(Error::InvalidConfig(format!(
            "the scene needs about {estimate:.3e} particles, more than the {MAX_PARTICLES:.0e} this \
             build allows in memory; lower the resolution or the size"
        )))
    }
}

impl Method {
    pub fn validate(&self) -> Result<()> {
        within("cfl", self.cfl, 1e-4, 1.0)?;
        within("residual_damping_cfl", self.residual_damping_cfl, 0.0, 1.0)?;
        within("shift_coefficient", self.shift_coefficient, 0.0, 10.0)?;
        within("shift_coefficient_tension_near_surface", self.shift_coefficient_tension_near_surface, 0.0, 10.0)?;
        within("solver_tolerance", self.solver_tolerance, 1e-12, 1e-2)?;
        if self.threads > 1024 {
            return Err(Error::InvalidConfig(format!("threads must be at most 1024, got {}", self.threads)));
        }
        Ok(())
    }
}

impl SceneConfig {
    /// Rough particle count (fluid only), for the memory check before allocation.
    pub fn estimated_particles(&self) -> f64 {
        match self {
            SceneConfig::Pipe(c) => {
                let n = c.particles_per_height as f64;
                n * n * 1.16 * (c.length / c.height)
            }
            SceneConfig::Tank(c) => {
                let n = c.particles_per_depth as f64;
                n * n * 1.16 * (c.width / c.depth)
            }
            SceneConfig::DamBreak(c) => {
                let n = c.particles_per_width as f64;
                2.0 * n * n * 1.16
            }
        }
    }

    pub fn validate(&self) -> Result<()> {
        match self {
            SceneConfig::Pipe(c) => {
                positive("tube_length", c.length)?;
                positive("tube_height", c.height)?;
                positive("density", c.density)?;
                positive("gravity", c.gravity)?;
                within("inclination", c.inclination_deg, 0.0, 90.0)?;
                within("valve_opening", c.valve_opening, 0.0, 1.0)?;
                positive("outlet_region", c.outlet_region)?;
                within("outlet_region", c.outlet_region, 0.0, 10.0)?;
                count("particles_per_height", c.particles_per_height, 4)?;
                if c.length < 2.0 * c.height {
                    return Err(Error::InvalidConfig(format!(
                        "tube_length ({} m) must be at least twice tube_height ({} m)",
                        c.length, c.height
                    )));
                }
            }
            SceneConfig::Tank(c) => {
                positive("width", c.width)?;
                positive("depth", c.depth)?;
                positive("density", c.density)?;
                positive("gravity", c.gravity)?;
                count("particles_per_depth", c.particles_per_depth, 4)?;
                let two_spacings = 2.0 * c.depth / c.particles_per_depth as f64;
                if c.width < two_spacings {
                    return Err(Error::InvalidConfig(format!(
                        "width ({} m) must hold at least two particles across ({two_spacings} m at this resolution)",
                        c.width
                    )));
                }
            }
            SceneConfig::DamBreak(c) => {
                positive("column_width", c.column_width)?;
                positive("tank_length", c.tank_length)?;
                positive("density", c.density)?;
                positive("gravity", c.gravity)?;
                count("particles_per_width", c.particles_per_width, 4)?;
                if c.tank_length <= c.column_width {
                    return Err(Error::InvalidConfig("tank_length must exceed column_width".into()));
                }
            }
        }
        particle_budget(self.estimated_particles())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert!(SceneConfig::Pipe(PipeConfig::default()).validate().is_ok());
        assert!(Method::default().validate().is_ok());
    }

    #[test]
    fn bad_values_are_refused_with_a_message() {
        let bad = [
            PipeConfig { length: -1.0, ..Default::default() },
            PipeConfig { height: 0.0, ..Default::default() },
            PipeConfig { height: f64::NAN, ..Default::default() },
            PipeConfig { inclination_deg: 91.0, ..Default::default() },
            PipeConfig { particles_per_height: 0, ..Default::default() },
            PipeConfig { particles_per_height: 100_000, ..Default::default() },
            PipeConfig { valve_opening: 1.5, ..Default::default() },
            PipeConfig { outlet_region: 0.0, ..Default::default() },
            PipeConfig { outlet_region: f64::NAN, ..Default::default() },
            PipeConfig { gravity: 1e300, ..Default::default() },
            PipeConfig { height: 1e-300, length: 1e-299, ..Default::default() },
            PipeConfig { density: 1e-12, ..Default::default() },
        ];
        for c in bad {
            match SceneConfig::Pipe(c.clone()).validate() {
                Err(Error::InvalidConfig(m)) => assert!(!m.is_empty()),
                other => panic!("{c:?} gave {other:?}"),
            }
        }
        // a tank narrower than two particles across
        let narrow = TankConfig { width: 1e-3, depth: 0.1, particles_per_depth: 10, density: 1000.0, gravity: 9.81 };
        assert!(matches!(SceneConfig::Tank(narrow).validate(), Err(Error::InvalidConfig(m)) if m.contains("two particles")));
        // a tolerance below the solve's round-off floor (7.9e-15 at 20 across d)
        assert!(Method { solver_tolerance: 1e-13, ..Default::default() }.validate().is_err());
    }
}
