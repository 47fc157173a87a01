//! What a user reads after each step. All values are finite (the solver stops with an error
//! before it would hand out a NaN). Flow quantities are per unit width of the 2D tube.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Simulated time since the opening [s].
    pub time: f64,
    /// Steps taken so far.
    pub steps: u64,
    /// Outflow rate through the outlet plane [m²/s per unit width].
    pub outflow_rate: f64,
    /// Cavity nose position x_f, distance from the closed end [m]; starts at the tube length.
    pub front_position: f64,
    /// Nose speed c = −dx_f/dt [m/s] (smoothed over the recent history).
    pub front_speed: f64,
    /// Drift Froude number c / √(g d).
    pub froude_number: f64,
    /// The paper's depth-based Froude number, eq. (36) (eq. (40) re-derived when inclined).
    pub froude_number_depth: f64,
    /// Liquid depth h under the cavity at a station behind the nose [m] (0 before a cavity forms).
    pub cavity_depth: f64,
    /// Liquid volume inside the tube (0 ≤ x ≤ L) [m² per unit width].
    pub liquid_volume: f64,
    /// Mean pressure on the closed end wall [Pa].
    pub closed_end_pressure: f64,
    /// Fluid particles currently simulated.
    pub particles: u64,
}
