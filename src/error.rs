//! One error type for the whole core: every failure is a value with a message, never a panic.

use std::fmt;

/// What went wrong, with enough context for a user to act on it.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// A configuration value is out of range, not finite, or too large for memory.
    InvalidConfig(String),
    /// The simulation produced a non-finite or runaway quantity.
    Diverged {
        step: u64,
        time: f64,
        /// The quantity and where, e.g. "velocity of particle 1203 at (0.41, 0.02) m is NaN".
        what: String,
    },
    /// The pressure Poisson solve did not reach its tolerance.
    SolverFailed { step: u64, time: f64, iterations: usize, relative_residual: f64 },
    /// A saved state that this build cannot restore.
    BadState(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidConfig(m) => write!(f, "invalid configuration: {m}"),
            Error::Diverged { step, time, what } => {
                write!(f, "simulation diverged at step {step} (t = {time:.6} s): {what}")
            }
            Error::SolverFailed { step, time, iterations, relative_residual } => write!(
                f,
                "pressure solve failed at step {step} (t = {time:.6} s): relative residual \
                 {relative_residual:.3e} after {iterations} iterations"
            ),
            Error::BadState(m) => write!(f, "cannot restore state: {m}"),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;
