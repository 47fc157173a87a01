//! The public driver: build a scene, step it, read outputs, save and restore state.
//!
//! PLACEHOLDER (skeleton commit): this stub keeps the API compiling so the FFI layers can be
//! built against it; the ISPH engine replaces the bodies, keeping the signatures.

use crate::config::{Method, SceneConfig};
use crate::error::{Error, Result};
use crate::outputs::Outputs;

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

pub struct Solver {
    scene: SceneConfig,
    method: Method,
    time: f64,
    steps: u64,
    x: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    p: Vec<f64>,
    fs: Vec<u8>,
}

impl Solver {
    /// Validate the configuration and lay down the initial particles.
    pub fn new(scene: SceneConfig, method: Method) -> Result<Solver> {
        scene.validate()?;
        method.validate()?;
        Ok(Solver { scene, method, time: 0.0, steps: 0, x: vec![], y: vec![], u: vec![], v: vec![], p: vec![], fs: vec![] })
    }

    pub fn scene(&self) -> &SceneConfig {
        &self.scene
    }

    pub fn method(&self) -> &Method {
        &self.method
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The time step the next `step()` would take (CFL and gravity limits) [s].
    pub fn next_dt(&self) -> f64 {
        1e-3
    }

    /// One time step of the stable size. Returns the step taken [s].
    pub fn step(&mut self) -> Result<f64> {
        self.step_limited(f64::INFINITY)
    }

    /// One time step, no longer than `max_dt` (used to land exactly on a communication point).
    pub fn step_limited(&mut self, max_dt: f64) -> Result<f64> {
        let dt = self.next_dt().min(max_dt);
        self.time += dt;
        self.steps += 1;
        Ok(dt)
    }

    /// Step until `t_end`, landing on it exactly.
    pub fn advance_to(&mut self, t_end: f64) -> Result<()> {
        if !t_end.is_finite() {
            return Err(Error::InvalidConfig(format!("target time must be finite, got {t_end}")));
        }
        while self.time < t_end {
            let remaining = t_end - self.time;
            self.step_limited(remaining)?;
            if t_end - self.time < 1e-12 * t_end.abs().max(1.0) {
                self.time = t_end;
            }
        }
        Ok(())
    }

    /// The gate opening at the outlet plane, 0..=1 (pipe scene only; ignored otherwise).
    pub fn set_valve_opening(&mut self, opening: f64) -> Result<()> {
        if !(opening.is_finite() && (0.0..=1.0).contains(&opening)) {
            return Err(Error::InvalidConfig(format!("valve_opening must lie in [0, 1], got {opening}")));
        }
        if let SceneConfig::Pipe(c) = &mut self.scene {
            c.valve_opening = opening;
        }
        Ok(())
    }

    pub fn outputs(&self) -> Outputs {
        Outputs { time: self.time, steps: self.steps, ..Default::default() }
    }

    pub fn particles(&self) -> Particles<'_> {
        Particles { x: &self.x, y: &self.y, u: &self.u, v: &self.v, p: &self.p, free_surface: &self.fs }
    }

    /// The complete state as bytes (format-versioned); restoring it and stepping again gives
    /// bit-identical results.
    pub fn save_state(&self) -> Vec<u8> {
        let mut b = b"PISPH001".to_vec();
        b.extend_from_slice(&self.time.to_le_bytes());
        b.extend_from_slice(&self.steps.to_le_bytes());
        b
    }

    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        if bytes.len() != 24 || &bytes[..8] != b"PISPH001" {
            return Err(Error::BadState("not a pipe_isph state of this version".into()));
        }
        self.time = f64::from_le_bytes(bytes[8..16].try_into().unwrap());
        self.steps = u64::from_le_bytes(bytes[16..24].try_into().unwrap());
        Ok(())
    }
}
