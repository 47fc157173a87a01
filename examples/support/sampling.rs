//! How the examples sample a run: they step freely and record at the first step past each
//! sample instant. Cutting the last step short to land on the instant would change the run
//! (≈ 13% more steps at 0.05 √(d/g)), so the examples would no longer match the bench driver.

use pipe_isph::Solver;

/// Steps until the solver's time reaches `t` or passes it.
pub fn step_past(solver: &mut Solver, t: f64) -> pipe_isph::Result<()> {
    while solver.time() < t {
        solver.step()?;
    }
    Ok(())
}
