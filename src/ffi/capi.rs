//! The project's own C API, `pipe_isph_*`. include/pipe_isph.h is generated from this file
//! alone by cbindgen (a test regenerates it and compares with the checked-in copy).
//!
//! Usage: make a config (defaults), change values by name (the FMU's parameter names), create a
//! handle from it, advance it to a time, read the outputs and the particles, save and restore
//! the state, free it. Every function returns a status; the reason of the last failure is
//! text from `pipe_isph_last_error` (or `pipe_isph_config_last_error` when creation failed).
//! No panic unwinds into the caller and no NaN is handed out. There is no global state: handles
//! are independent, and one handle may be used by one thread at a time.
#![allow(clippy::missing_safety_doc)]

use super::fmi2::instance::{check, Params, Value};
use super::fmi2::variables::{self as vars, Causality, Type};
use crate::error::Error;
use crate::outputs::Outputs;
use crate::solver::Solver;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

/// Result of every call.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PipeIsphStatus {
    /// Success.
    Ok = 0,
    /// A NULL pointer, an unknown name, a buffer too small, a value of the wrong kind.
    InvalidArgument = 1,
    /// The configuration was refused (out of range, not finite, too many particles).
    InvalidConfig = 2,
    /// The simulation diverged (a NaN or runaway quantity); the handle should be restored or freed.
    Diverged = 3,
    /// The pressure solve did not reach its tolerance.
    SolverFailed = 4,
    /// A saved state this build cannot restore.
    BadState = 5,
    /// An internal error (a caught panic). Free the handle.
    Internal = 6,
}

/// A configuration under construction: defaults, changed by name.
pub struct PipeIsphConfig {
    params: Params,
    last_error: CString,
}

/// A running simulation.
pub struct PipeIsph {
    solver: Solver,
    tube_width: f64,
    last_error: CString,
}

/// What the simulation shows after a step. Same names and units as the FMU's outputs: flows
/// are for the whole tube width (`tube_width`), not per unit width.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PipeIsphOutputs {
    /// Simulated time since the opening [s].
    pub time: f64,
    /// Time steps taken.
    pub steps: u64,
    /// Volume flow rate through the outlet plane [m3/s].
    pub outflow_rate: f64,
    /// Cavity nose position from the closed end [m] (starts at tube_length).
    pub front_position: f64,
    /// Nose speed [m/s].
    pub front_speed: f64,
    /// Drift Froude number c / sqrt(g d) [-].
    pub froude_number: f64,
    /// Depth-based Froude number, the paper's eq. (36) [-].
    pub froude_number_depth: f64,
    /// Liquid depth under the cavity behind the nose [m].
    pub cavity_depth: f64,
    /// Liquid volume inside the tube [m3].
    pub liquid_volume: f64,
    /// Mean pressure on the closed end [Pa].
    pub closed_end_pressure: f64,
    /// Fluid particles simulated.
    pub particles: u64,
}

fn to_c_outputs(o: &Outputs, w: f64) -> PipeIsphOutputs {
    PipeIsphOutputs {
        time: o.time,
        steps: o.steps,
        outflow_rate: o.outflow_rate * w,
        front_position: o.front_position,
        front_speed: o.front_speed,
        froude_number: o.froude_number,
        froude_number_depth: o.froude_number_depth,
        cavity_depth: o.cavity_depth,
        liquid_volume: o.liquid_volume * w,
        closed_end_pressure: o.closed_end_pressure,
        particles: o.particles,
    }
}

fn status_of(e: &Error) -> PipeIsphStatus {
    match e {
        Error::InvalidConfig(_) => PipeIsphStatus::InvalidConfig,
        Error::Diverged { .. } => PipeIsphStatus::Diverged,
        Error::SolverFailed { .. } => PipeIsphStatus::SolverFailed,
        Error::BadState(_) => PipeIsphStatus::BadState,
    }
}

type Fail = (PipeIsphStatus, String);

fn arg(msg: impl Into<String>) -> Fail {
    (PipeIsphStatus::InvalidArgument, msg.into())
}

fn core(e: Error) -> Fail {
    (status_of(&e), e.to_string())
}

fn cstring(s: String) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// Run `body` with a panic guard, recording a failure in `last_error`.
fn guarded<T>(target: *mut T, last_error: fn(&mut T) -> &mut CString, body: impl FnOnce(&mut T) -> Result<(), Fail>) -> PipeIsphStatus {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller passes a pointer this library returned, or NULL.
        let Some(t) = (unsafe { target.as_mut() }) else { return PipeIsphStatus::InvalidArgument };
        let result = catch_unwind(AssertUnwindSafe(|| body(&mut *t)));
        let (status, message) = match result {
            Ok(Ok(())) => return PipeIsphStatus::Ok,
            Ok(Err(f)) => f,
            Err(_) => (PipeIsphStatus::Internal, "internal error (a panic was caught)".to_string()),
        };
        *last_error(t) = cstring(message);
        status
    }))
    .unwrap_or(PipeIsphStatus::Internal)
}

fn cfg_err(c: &mut PipeIsphConfig) -> &mut CString {
    &mut c.last_error
}

fn sim_err(s: &mut PipeIsph) -> &mut CString {
    &mut s.last_error
}

unsafe fn name_of<'a>(name: *const c_char) -> Result<&'a str, Fail> {
    if name.is_null() {
        return Err(arg("name is NULL"));
    }
    CStr::from_ptr(name).to_str().map_err(|_| arg("name is not valid UTF-8"))
}

fn settable(name: &str) -> Result<&'static vars::Variable, Fail> {
    vars::by_name(name).filter(|v| v.causality != Causality::Output).ok_or_else(|| {
        let names: Vec<_> = vars::VARIABLES.iter().filter(|v| v.causality != Causality::Output).map(|v| v.name).collect();
        arg(format!("unknown parameter {name:?}; known: {}", names.join(", ")))
    })
}

/// The library version, e.g. "0.1.0".
#[no_mangle]
pub extern "C" fn pipe_isph_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

/// A new configuration with the defaults (horizontal tube 1 m long, 0.05 m high, 1 m wide,
/// 20 particles across, water, the corrected scheme with shifting). Free it with
/// `pipe_isph_config_free`.
#[no_mangle]
pub extern "C" fn pipe_isph_config_new() -> *mut PipeIsphConfig {
    catch_unwind(|| Box::into_raw(Box::new(PipeIsphConfig { params: Params::from_table(), last_error: CString::default() })))
        .unwrap_or(ptr::null_mut())
}

/// Free a configuration (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_config_free(config: *mut PipeIsphConfig) {
    if !config.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(config))));
    }
}

/// Set a parameter by its name: tube_length, tube_height, tube_width [m], inclination [deg],
/// particles_per_height, density [kg/m3], gravity [m/s2], scheme (0 paper, 1 corrected),
/// shifting (0 or 1), contact_cone (0 or 1), cfl, solver_tolerance, threads, valve_opening
/// (0 to 1). Integer and boolean parameters take an integral value. Out-of-range values are refused here; the
/// cross checks (tube_length >= 2 tube_height, the particle budget) when the handle is made.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_config_set(config: *mut PipeIsphConfig, name: *const c_char, value: f64) -> PipeIsphStatus {
    guarded(config, cfg_err, |c| {
        let var = settable(name_of(name)?)?;
        let v = match var.ty {
            Type::Real => Value::Real(value),
            Type::Integer if value.fract() == 0.0 && value.abs() <= i32::MAX as f64 => Value::Integer(value as i32),
            Type::Boolean if value == 0.0 || value == 1.0 => Value::Boolean(value == 1.0),
            _ => return Err((PipeIsphStatus::InvalidConfig, format!("{} takes an integral value, got {value}", var.name))),
        };
        check(var, v).map_err(|m| (PipeIsphStatus::InvalidConfig, m))?;
        c.params.set(var, v).map_err(|m| (PipeIsphStatus::InvalidConfig, m))
    })
}

/// Read a parameter by its name into `*value`.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_config_get(config: *mut PipeIsphConfig, name: *const c_char, value: *mut f64) -> PipeIsphStatus {
    guarded(config, cfg_err, |c| {
        let var = settable(name_of(name)?)?;
        let out = value.as_mut().ok_or_else(|| arg("value is NULL"))?;
        *out = match c.params.get(var) {
            Some(Value::Real(x)) => x,
            Some(Value::Integer(n)) => n as f64,
            Some(Value::Boolean(b)) => b as i32 as f64,
            None => return Err(arg(format!("{} has no value", var.name))),
        };
        Ok(())
    })
}

/// Why the last call on this configuration failed ("" if none). Valid until the next call.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_config_last_error(config: *const PipeIsphConfig) -> *const c_char {
    match config.as_ref() {
        Some(c) => c.last_error.as_ptr(),
        None => c"config is NULL".as_ptr(),
    }
}

/// Validate the configuration and lay down the particles (the tube full and at rest, its end
/// just opened). NULL on failure, with the reason in `pipe_isph_config_last_error(config)`.
/// The configuration is not consumed: free it with `pipe_isph_config_free`.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_new(config: *mut PipeIsphConfig) -> *mut PipeIsph {
    let mut made: *mut PipeIsph = ptr::null_mut();
    crate::ffi::pin_library();
    let status = guarded(config, cfg_err, |c| {
        let solver = Solver::new(c.params.scene(), c.params.method.clone()).map_err(core)?;
        made = Box::into_raw(Box::new(PipeIsph { solver, tube_width: c.params.tube_width, last_error: CString::default() }));
        Ok(())
    });
    if status == PipeIsphStatus::Ok {
        made
    } else {
        ptr::null_mut()
    }
}

/// Free a simulation (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_free(sim: *mut PipeIsph) {
    if !sim.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(sim))));
    }
}

/// Why the last call on this simulation failed ("" if none). Valid until the next call.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_last_error(sim: *const PipeIsph) -> *const c_char {
    match sim.as_ref() {
        Some(s) => s.last_error.as_ptr(),
        None => c"sim is NULL".as_ptr(),
    }
}

/// Step until the simulated time is exactly `time` [s] (no-op if already there or past it).
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_advance_to(sim: *mut PipeIsph, time: f64) -> PipeIsphStatus {
    guarded(sim, sim_err, |s| {
        if !time.is_finite() {
            return Err(arg(format!("time must be finite, got {time}")));
        }
        s.solver.advance_to(time).map_err(core)
    })
}

/// One time step of the stable size; its length [s] into `*dt` (may be NULL).
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_step(sim: *mut PipeIsph, dt: *mut f64) -> PipeIsphStatus {
    guarded(sim, sim_err, |s| {
        let taken = s.solver.step().map_err(core)?;
        if let Some(d) = dt.as_mut() {
            *d = taken;
        }
        Ok(())
    })
}

/// Move the gate in the outlet plane: open from the bottom wall up to opening * tube_height
/// (0 closed, 1 fully open). Takes effect from the next step.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_set_valve_opening(sim: *mut PipeIsph, opening: f64) -> PipeIsphStatus {
    guarded(sim, sim_err, |s| s.solver.set_valve_opening(opening).map_err(core))
}

/// The current outputs into `*out`.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_outputs(sim: *mut PipeIsph, out: *mut PipeIsphOutputs) -> PipeIsphStatus {
    guarded(sim, sim_err, |s| {
        let dst = out.as_mut().ok_or_else(|| arg("out is NULL"))?;
        let o = to_c_outputs(&s.solver.outputs(), s.tube_width);
        let reals = [
            o.time,
            o.outflow_rate,
            o.front_position,
            o.front_speed,
            o.froude_number,
            o.froude_number_depth,
            o.cavity_depth,
            o.liquid_volume,
            o.closed_end_pressure,
        ];
        if reals.iter().any(|x| !x.is_finite()) {
            return Err((PipeIsphStatus::Diverged, "an output is not finite; refusing to hand it out".into()));
        }
        *dst = o;
        Ok(())
    })
}

/// Fluid particles currently simulated (0 if sim is NULL).
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_particle_count(sim: *const PipeIsph) -> usize {
    catch_unwind(AssertUnwindSafe(|| sim.as_ref().map_or(0, |s| s.solver.particles().x.len()))).unwrap_or(0)
}

/// Copy the particle arrays (positions x, y [m], velocities u, v [m/s], pressure p [Pa], and
/// free_surface: 1 where the particle carries p = 0) into caller buffers of `capacity`
/// elements. Any pointer may be NULL to skip that array. The count copied goes to `*count`
/// (may be NULL); a capacity below `pipe_isph_particle_count` is refused.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_particles(
    sim: *mut PipeIsph,
    x: *mut f64,
    y: *mut f64,
    u: *mut f64,
    v: *mut f64,
    p: *mut f64,
    free_surface: *mut u8,
    capacity: usize,
    count: *mut usize,
) -> PipeIsphStatus {
    guarded(sim, sim_err, |s| {
        let parts = s.solver.particles();
        let n = parts.x.len();
        if capacity < n {
            return Err(arg(format!("capacity {capacity} is below the {n} particles")));
        }
        unsafe fn copy<T: Copy>(dst: *mut T, src: &[T]) {
            if !dst.is_null() {
                ptr::copy_nonoverlapping(src.as_ptr(), dst, src.len());
            }
        }
        copy(x, parts.x);
        copy(y, parts.y);
        copy(u, parts.u);
        copy(v, parts.v);
        copy(p, parts.p);
        copy(free_surface, parts.free_surface);
        if let Some(c) = count.as_mut() {
            *c = n;
        }
        Ok(())
    })
}

/// Save the complete state (format-versioned bytes). `*size` gets the size needed; with
/// `buffer` NULL only the size is reported, otherwise `capacity` must be at least that size.
/// Restoring it and stepping again gives bit-identical results.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_save_state(sim: *mut PipeIsph, buffer: *mut u8, capacity: usize, size: *mut usize) -> PipeIsphStatus {
    guarded(sim, sim_err, |s| {
        let bytes = s.solver.save_state();
        if let Some(sz) = size.as_mut() {
            *sz = bytes.len();
        }
        if buffer.is_null() {
            return if size.is_null() { Err(arg("buffer and size are both NULL")) } else { Ok(()) };
        }
        if capacity < bytes.len() {
            return Err(arg(format!("capacity {capacity} is below the {} bytes of the state", bytes.len())));
        }
        ptr::copy_nonoverlapping(bytes.as_ptr(), buffer, bytes.len());
        Ok(())
    })
}

/// Restore a state saved by `pipe_isph_save_state` from a simulation of the same configuration.
/// Foreign or corrupt bytes are refused with PIPE_ISPH_STATUS_BAD_STATE.
#[no_mangle]
pub unsafe extern "C" fn pipe_isph_restore_state(sim: *mut PipeIsph, buffer: *const u8, size: usize) -> PipeIsphStatus {
    guarded(sim, sim_err, |s| {
        if buffer.is_null() {
            return Err(arg("buffer is NULL"));
        }
        let bytes = std::slice::from_raw_parts(buffer, size);
        s.solver.restore_state(bytes).map_err(core)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_inside_a_call_is_a_status_and_a_message() {
        let cfg = pipe_isph_config_new();
        let status = guarded(cfg, cfg_err, |_| panic!("boom"));
        assert_eq!(status, PipeIsphStatus::Internal);
        let msg = unsafe { CStr::from_ptr(pipe_isph_config_last_error(cfg)) }.to_str().unwrap().to_owned();
        assert!(msg.contains("panic"), "{msg}");
        unsafe { pipe_isph_config_free(cfg) };
    }
}
