//! One time step of the projection method (section 5): predictor, pressure Poisson equation,
//! corrector, move, shift.

pub mod contact;
pub mod ppe;
pub mod stepper;

/// Lind et al. (2012): a particle whose ∇·r falls below this (2 in a full 2D neighbourhood,
/// about 1 on a flat surface) carries the free-surface condition p = 0.
pub const FREE_SURFACE_DIV_R: f64 = 1.5;

/// Shifting diffusion coefficient D = A h U Δt (Skillen et al. 2013 form of Lind's shifting;
/// U the speed relative to the neighbours by default, `config::ShiftSpeed`).
pub const SHIFT_A: f64 = 2.0;

/// Shifting coefficient at particles in tension (p < 0) next to the free surface: round the
/// cavity nose's stagnation point. 0: there the shift only pushes liquid toward the cavity and
/// holds the nose back at every resolution (docs/validation.md, "Shifting in tension").
pub const SHIFT_A_TENSION_NEAR_SURFACE: f64 = 0.0;

/// Largest shift per step, as a fraction of dx (a safety limiter; rarely active).
pub const SHIFT_MAX: f64 = 0.2;

/// How the pressure Poisson system is solved (see docs/performance.md for the measurement).
/// All of them reach the relative residual `solver_tolerance` or fail the step with
/// `Error::SolverFailed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum PpeSolver {
    /// Jacobi-preconditioned CG, warm-started from the last pressure, parallel.
    JacobiCg,
    /// faer sparse LLᵀ with AMD ordering, sequential; its residual is checked.
    Cholesky,
    /// CG warm-started from the last pressure, preconditioned by a two-level cycle (damped
    /// Jacobi around an exact solve on the unknowns aggregated by cells of 2 dx), parallel;
    /// convergence confirmed on the true residual.
    #[default]
    TwoLevelCg,
}
