//! One FMU instance: the FMI 2.0 Co-Simulation state machine, logging, parameter and output
//! dispatch through the variable table, stepping, and FMU state. Free of raw pointers: the
//! exports (exports.rs) convert C arguments and call these methods inside a panic guard.

use super::guid::GUID;
use super::types::*;
use super::variables::{self as vars, vr, Causality, Type, Variable};
use crate::config::{Method, PipeConfig, SceneConfig, Scheme};
use crate::error::Error;
use crate::outputs::Outputs;
use crate::solver::Solver;
use bincode::Options;
use serde::{Deserialize, Serialize};
use std::ffi::CString;

/// States of the FMI 2.0 Co-Simulation state machine (section 4.2.4), as bits for masks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MState {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepInProgress = 8,
    StepFailed = 16,
    StepCanceled = 32,
    Terminated = 64,
    Error = 128,
    Fatal = 256,
}

/// Which states each function may be called in.
pub mod allowed {
    use super::MState::*;
    const fn m(s: super::MState) -> u32 {
        s as u32
    }
    pub const ANY_BUT_FATAL: u32 = m(Instantiated)
        | m(InitializationMode)
        | m(StepComplete)
        | m(StepInProgress)
        | m(StepFailed)
        | m(StepCanceled)
        | m(Terminated)
        | m(Error);
    pub const SET_DEBUG_LOGGING: u32 = ANY_BUT_FATAL;
    pub const SETUP_EXPERIMENT: u32 = m(Instantiated);
    pub const ENTER_INIT: u32 = m(Instantiated);
    pub const EXIT_INIT: u32 = m(InitializationMode);
    pub const TERMINATE: u32 = m(StepComplete) | m(StepFailed);
    pub const RESET: u32 = ANY_BUT_FATAL;
    pub const GET: u32 = m(InitializationMode) | m(StepComplete) | m(StepFailed) | m(StepCanceled) | m(Terminated) | m(Error);
    pub const SET: u32 = m(Instantiated) | m(InitializationMode) | m(StepComplete);
    pub const FMU_STATE: u32 =
        m(Instantiated) | m(InitializationMode) | m(StepComplete) | m(StepFailed) | m(StepCanceled) | m(Terminated) | m(Error);
    pub const DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const SET_INPUT_DERIVATIVES: u32 = m(Instantiated) | m(InitializationMode) | m(StepComplete);
    pub const GET_OUTPUT_DERIVATIVES: u32 = m(StepComplete) | m(StepFailed) | m(StepCanceled) | m(Terminated) | m(Error);
    pub const DO_STEP: u32 = m(StepComplete);
    pub const CANCEL_STEP: u32 = m(StepInProgress);
    pub const GET_STATUS: u32 = m(StepComplete) | m(StepInProgress) | m(StepFailed) | m(StepCanceled) | m(Terminated);
}

/// Log categories, by their index in [`vars::LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug)]
pub enum Category {
    Error = 0,
    Warning = 1,
    Discard = 2,
    Progress = 3,
    All = 4,
}

/// A value crossing the boundary, tagged with its FMI base type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// The parameters and the input: everything a master can set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub pipe: PipeConfig,
    pub method: Method,
    pub tube_width: f64,
}

impl Params {
    /// The start values of the variable table.
    pub fn from_table() -> Params {
        let mut p = Params { pipe: PipeConfig::default(), method: Method::default(), tube_width: 1.0 };
        for v in vars::VARIABLES.iter().filter(|v| v.causality != Causality::Output) {
            let start = v.start.expect("parameters and inputs have a start value");
            let value = match v.ty {
                Type::Real => Value::Real(start),
                Type::Integer => Value::Integer(start as i32),
                Type::Boolean => Value::Boolean(start != 0.0),
            };
            p.set(v, value).expect("table start values are valid");
        }
        p
    }

    /// Check `value` against the variable's type and range, then store it.
    pub fn set(&mut self, var: &Variable, value: Value) -> Result<(), String> {
        check(var, value)?;
        match (var.vr, value) {
            (vr::TUBE_LENGTH, Value::Real(x)) => self.pipe.length = x,
            (vr::TUBE_HEIGHT, Value::Real(x)) => self.pipe.height = x,
            (vr::TUBE_WIDTH, Value::Real(x)) => self.tube_width = x,
            (vr::INCLINATION, Value::Real(x)) => self.pipe.inclination_deg = x,
            (vr::PARTICLES_PER_HEIGHT, Value::Integer(n)) => self.pipe.particles_per_height = n as u32,
            (vr::DENSITY, Value::Real(x)) => self.pipe.density = x,
            (vr::GRAVITY, Value::Real(x)) => self.pipe.gravity = x,
            (vr::SCHEME, Value::Integer(n)) => self.method.scheme = if n == vars::SCHEME_PAPER { Scheme::Paper } else { Scheme::Corrected },
            (vr::SHIFTING, Value::Boolean(b)) => self.method.shifting = b,
            (vr::CONTACT_CONE, Value::Boolean(b)) => self.method.contact_cone = b,
            (vr::CFL, Value::Real(x)) => self.method.cfl = x,
            (vr::SOLVER_TOLERANCE, Value::Real(x)) => self.method.solver_tolerance = x,
            (vr::THREADS, Value::Integer(n)) => self.method.threads = n as usize,
            (vr::VALVE_OPENING, Value::Real(x)) => self.pipe.valve_opening = x,
            _ => return Err(format!("{} cannot be set", var.name)),
        }
        Ok(())
    }

    /// The value of a parameter or of the input.
    pub fn get(&self, var: &Variable) -> Option<Value> {
        Some(match var.vr {
            vr::TUBE_LENGTH => Value::Real(self.pipe.length),
            vr::TUBE_HEIGHT => Value::Real(self.pipe.height),
            vr::TUBE_WIDTH => Value::Real(self.tube_width),
            vr::INCLINATION => Value::Real(self.pipe.inclination_deg),
            vr::PARTICLES_PER_HEIGHT => Value::Integer(self.pipe.particles_per_height.min(i32::MAX as u32) as i32),
            vr::DENSITY => Value::Real(self.pipe.density),
            vr::GRAVITY => Value::Real(self.pipe.gravity),
            vr::SCHEME => Value::Integer(match self.method.scheme {
                Scheme::Paper => vars::SCHEME_PAPER,
                Scheme::Corrected => vars::SCHEME_CORRECTED,
            }),
            vr::SHIFTING => Value::Boolean(self.method.shifting),
            vr::CONTACT_CONE => Value::Boolean(self.method.contact_cone),
            vr::CFL => Value::Real(self.method.cfl),
            vr::SOLVER_TOLERANCE => Value::Real(self.method.solver_tolerance),
            vr::THREADS => Value::Integer(self.method.threads.min(i32::MAX as usize) as i32),
            vr::VALVE_OPENING => Value::Real(self.pipe.valve_opening),
            _ => return None,
        })
    }

    pub fn scene(&self) -> SceneConfig {
        SceneConfig::Pipe(self.pipe.clone())
    }

    /// Same solver configuration, the valve (an input) aside.
    fn same_structure(&self, other: &Params) -> bool {
        let mut a = self.pipe.clone();
        a.valve_opening = other.pipe.valve_opening;
        a == other.pipe && self.method == other.method
    }
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Real => "Real",
        Type::Integer => "Integer",
        Type::Boolean => "Boolean",
    }
}

/// Type and range check of one value against the table (the core's validate() does the
/// cross-field checks when the solver is built).
pub fn check(var: &Variable, value: Value) -> Result<(), String> {
    let x = match (var.ty, value) {
        (Type::Real, Value::Real(x)) => x,
        (Type::Integer, Value::Integer(n)) => n as f64,
        (Type::Boolean, Value::Boolean(_)) => return Ok(()),
        (t, v) => return Err(format!("{} is a {} variable, cannot take {:?}", var.name, type_name(t), v)),
    };
    if !x.is_finite() {
        return Err(format!("{} must be a finite number, got {}", var.name, x));
    }
    if var.positive {
        // the core's check of its magnitudes, also for tube_width, which only scales the outputs
        crate::config::positive(var.name, x).map_err(|e| e.to_string())?;
    }
    if let Some(min) = var.min {
        if x < min {
            return Err(format!("{} must be at least {}, got {}", var.name, min, x));
        }
    }
    if let Some(max) = var.max {
        if x > max {
            return Err(format!("{} must be at most {}, got {}", var.name, max, x));
        }
    }
    Ok(())
}

/// The value of an output, from the core's outputs (flow per unit width times tube_width).
pub fn output_value(var: &Variable, o: &Outputs, tube_width: f64) -> Option<Value> {
    Some(match var.vr {
        vr::OUTFLOW_RATE => Value::Real(o.outflow_rate * tube_width),
        vr::FRONT_POSITION => Value::Real(o.front_position),
        vr::FRONT_SPEED => Value::Real(o.front_speed),
        vr::FROUDE_NUMBER => Value::Real(o.froude_number),
        vr::FROUDE_NUMBER_DEPTH => Value::Real(o.froude_number_depth),
        vr::CAVITY_DEPTH => Value::Real(o.cavity_depth),
        vr::LIQUID_VOLUME => Value::Real(o.liquid_volume * tube_width),
        vr::CLOSED_END_PRESSURE => Value::Real(o.closed_end_pressure),
        vr::PARTICLE_COUNT => Value::Integer(o.particles.min(i32::MAX as u64) as i32),
        _ => return None,
    })
}

/// A failure: the status to return and the message to log.
#[derive(Debug)]
pub struct Failure {
    pub status: fmi2Status,
    pub message: String,
}

impl Failure {
    pub fn error(message: impl Into<String>) -> Failure {
        Failure { status: FMI2_ERROR, message: message.into() }
    }
}

pub type Res<T> = Result<T, Failure>;

const INSTANCE_MAGIC: u64 = 0x5049_5350_4846_4d55; // "PISPHFMU"
const STATE_MAGIC: u64 = 0x5049_5350_4853_5441; // "PISPHSTA"

/// Serialized FMU states start with these bytes, then the format version and the GUID.
pub const SERIAL_MAGIC: &[u8; 8] = b"PISPHFMU";
/// Bumped whenever `Snapshot` changes.
pub const SERIAL_VERSION: u32 = 2;

/// Everything of an instance a master can roll back to.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Snapshot {
    state: MState,
    params: Params,
    t0: f64,
    stop_time: Option<f64>,
    outputs: Outputs,
    last_successful_time: f64,
    last_do_step_status: i32,
    solver: Option<Vec<u8>>,
}

/// What an fmi2FMUstate points to.
pub struct FmuState {
    magic: u64,
    snap: Snapshot,
}

impl FmuState {
    pub fn is_valid(&self) -> bool {
        self.magic == STATE_MAGIC
    }
}

impl Drop for FmuState {
    fn drop(&mut self) {
        self.magic = 0;
    }
}

fn bincode_options() -> impl bincode::Options {
    bincode::DefaultOptions::new().with_fixint_encoding().with_little_endian()
}

/// The serialized form: magic, version, GUID, then the snapshot (bincode).
pub fn serialize_state(s: &FmuState) -> Res<Vec<u8>> {
    let mut out = SERIAL_MAGIC.to_vec();
    out.extend_from_slice(&SERIAL_VERSION.to_le_bytes());
    out.extend_from_slice(GUID.as_bytes());
    let body = bincode_options().serialize(&s.snap).map_err(|e| Failure::error(format!("cannot serialize the FMU state: {e}")))?;
    out.extend_from_slice(&body);
    Ok(out)
}

/// Parse a serialized state, refusing anything this build did not write.
pub fn deserialize_state(bytes: &[u8]) -> Res<FmuState> {
    let head = SERIAL_MAGIC.len() + 4 + GUID.len();
    if bytes.len() < head || &bytes[..8] != SERIAL_MAGIC {
        return Err(Failure::error("not a serialized pipe_isph FMU state (bad magic)"));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != SERIAL_VERSION {
        return Err(Failure::error(format!("serialized FMU state has format version {version}, this FMU reads version {SERIAL_VERSION}")));
    }
    if &bytes[12..head] != GUID.as_bytes() {
        return Err(Failure::error("serialized FMU state was written by an FMU with another GUID"));
    }
    let body = &bytes[head..];
    let snap: Snapshot = bincode_options()
        .with_limit(body.len() as u64)
        .reject_trailing_bytes()
        .deserialize(body)
        .map_err(|e| Failure::error(format!("serialized FMU state is corrupt: {e}")))?;
    Ok(FmuState { magic: STATE_MAGIC, snap })
}

pub struct Instance {
    magic: u64,
    pub name: CString,
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    /// One bit per log category.
    log_mask: u32,
    pub state: MState,
    params: Params,
    /// Start time of the experiment: the core's t = 0 is the opening.
    t0: f64,
    stop_time: Option<f64>,
    solver: Option<Solver>,
    /// Outputs at the last communication point (finite, checked).
    outputs: Outputs,
    last_successful_time: f64,
    last_do_step_status: fmi2Status,
}

const ALL_CATEGORIES: u32 = (1 << vars::LOG_CATEGORIES.len()) - 1;
const DEFAULT_CATEGORIES: u32 = (1 << Category::Error as u32) | (1 << Category::Warning as u32) | (1 << Category::Discard as u32);

impl Instance {
    pub fn new(name: CString, functions: &fmi2CallbackFunctions, logging_on: bool) -> Instance {
        Instance {
            magic: INSTANCE_MAGIC,
            name,
            logger: functions.logger,
            env: functions.component_environment,
            log_mask: if logging_on { ALL_CATEGORIES } else { DEFAULT_CATEGORIES },
            state: MState::Instantiated,
            params: Params::from_table(),
            t0: 0.0,
            stop_time: None,
            solver: None,
            outputs: Outputs::default(),
            last_successful_time: 0.0,
            last_do_step_status: FMI2_OK,
        }
    }

    pub fn is_valid(&self) -> bool {
        self.magic == INSTANCE_MAGIC
    }

    pub fn invalidate(&mut self) {
        self.magic = 0;
    }

    /// Pass `message` to the master's logger if `category` (or logAll) is on.
    pub fn log(&self, status: fmi2Status, category: Category, message: &str) {
        let on = self.log_mask & ((1 << category as u32) | (1 << Category::All as u32)) != 0;
        if on {
            call_logger(self.logger, self.env, &self.name, status, vars::LOG_CATEGORIES[category as usize].0, message);
        }
    }

    pub fn progress(&self, message: &str) {
        self.log(FMI2_OK, Category::Progress, message);
    }

    /// Check the state mask of a function; outside it: "illegal call sequence".
    pub fn allowed(&self, function: &str, mask: u32) -> Res<()> {
        if self.state as u32 & mask != 0 {
            Ok(())
        } else {
            Err(Failure::error(format!("{function}: illegal call sequence (called in state {:?})", self.state)))
        }
    }

    /// Log a failure and move the state machine: Error → error state, Fatal → fatal.
    pub fn fail(&mut self, function: &str, f: Failure) -> fmi2Status {
        let category = match f.status {
            FMI2_WARNING => Category::Warning,
            FMI2_DISCARD => Category::Discard,
            _ => Category::Error,
        };
        let message = if f.message.starts_with(function) { f.message } else { format!("{function}: {}", f.message) };
        self.log(f.status, category, &message);
        match f.status {
            FMI2_ERROR => self.state = MState::Error,
            FMI2_FATAL => self.state = MState::Fatal,
            _ => {}
        }
        f.status
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Res<()> {
        if categories.is_empty() {
            self.log_mask = if on { ALL_CATEGORIES } else { 0 };
            return Ok(());
        }
        for c in categories {
            let Some(i) = vars::LOG_CATEGORIES.iter().position(|(n, _)| n == c) else {
                return Err(Failure::error(format!(
                    "unknown log category {c:?}; declared: {}",
                    vars::LOG_CATEGORIES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                )));
            };
            let bits = if i == Category::All as usize { ALL_CATEGORIES } else { 1 << i };
            if on {
                self.log_mask |= bits;
            } else {
                self.log_mask &= !bits;
            }
        }
        Ok(())
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Res<()> {
        if !start.is_finite() {
            return Err(Failure::error(format!("startTime must be finite, got {start}")));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(Failure::error(format!("stopTime must be finite and >= startTime, got {stop}")));
            }
        }
        if let Some(t) = tolerance {
            self.progress(&format!(
                "tolerance {t} noted; the pressure solve uses the solver_tolerance parameter ({})",
                self.params.method.solver_tolerance
            ));
        }
        self.t0 = start;
        self.stop_time = stop;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Res<()> {
        self.state = MState::InitializationMode;
        Ok(())
    }

    /// Build the solver from the parameters if not built yet (lazily, since parameters may still
    /// change in initialisation mode).
    fn ensure_solver(&mut self) -> Res<()> {
        if self.solver.is_some() {
            return Ok(());
        }
        let solver = Solver::new(self.params.scene(), self.params.method.clone())
            .map_err(|e| Failure::error(format!("cannot build the solver: {e}")))?;
        let outputs = solver.outputs();
        check_outputs(&outputs)?;
        self.progress(&format!(
            "solver built: {} particles, L = {} m, d = {} m, {} particles across d",
            outputs.particles, self.params.pipe.length, self.params.pipe.height, self.params.pipe.particles_per_height
        ));
        self.solver = Some(solver);
        self.outputs = outputs;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Res<()> {
        self.ensure_solver()?;
        self.last_successful_time = 0.0;
        self.state = MState::StepComplete;
        Ok(())
    }

    pub fn terminate(&mut self) -> Res<()> {
        self.state = MState::Terminated;
        Ok(())
    }

    /// Back to the state right after fmi2Instantiate, start values included (logging settings
    /// are kept).
    pub fn reset(&mut self) -> Res<()> {
        self.state = MState::Instantiated;
        self.params = Params::from_table();
        self.t0 = 0.0;
        self.stop_time = None;
        self.solver = None;
        self.outputs = Outputs::default();
        self.last_successful_time = 0.0;
        self.last_do_step_status = FMI2_OK;
        Ok(())
    }

    fn variable(vr: fmi2ValueReference, ty: Type) -> Res<&'static Variable> {
        let var = vars::by_vr(vr).ok_or_else(|| Failure::error(format!("no variable has value reference {vr}")))?;
        if var.ty != ty {
            return Err(Failure::error(format!(
                "{} (value reference {vr}) is a {} variable, not {}",
                var.name,
                type_name(var.ty),
                type_name(ty)
            )));
        }
        Ok(var)
    }

    pub fn get(&mut self, vr: fmi2ValueReference, ty: Type) -> Res<Value> {
        let var = Self::variable(vr, ty)?;
        let value = if var.causality == Causality::Output {
            if self.state == MState::InitializationMode {
                self.ensure_solver()?;
            }
            output_value(var, &self.outputs, self.params.tube_width)
        } else {
            self.params.get(var)
        };
        let value = value.ok_or_else(|| Failure::error(format!("{} has no getter", var.name)))?;
        if let Value::Real(x) = value {
            if !x.is_finite() {
                return Err(Failure::error(format!("{} is not finite ({x}); refusing to hand it out", var.name)));
            }
        }
        Ok(value)
    }

    pub fn set(&mut self, vr: fmi2ValueReference, value: Value) -> Res<()> {
        let ty = match value {
            Value::Real(_) => Type::Real,
            Value::Integer(_) => Type::Integer,
            Value::Boolean(_) => Type::Boolean,
        };
        let var = Self::variable(vr, ty)?;
        match var.causality {
            Causality::Output => return Err(Failure::error(format!("{} is an output and cannot be set", var.name))),
            Causality::Parameter if self.state == MState::StepComplete => {
                return Err(Failure::error(format!("{} is a fixed parameter: set it before fmi2ExitInitializationMode", var.name)))
            }
            _ => {}
        }
        self.params.set(var, value).map_err(Failure::error)?;
        match var.causality {
            Causality::Input => {
                if let (Some(s), Value::Real(x)) = (self.solver.as_mut(), value) {
                    s.set_valve_opening(x).map_err(|e| Failure::error(e.to_string()))?;
                }
            }
            // a structural parameter changed in initialisation mode: rebuild lazily
            Causality::Parameter => self.solver = None,
            Causality::Output => unreachable!(),
        }
        Ok(())
    }

    /// Current time in the master's frame.
    fn now(&self) -> f64 {
        self.t0 + self.solver.as_ref().map_or(0.0, |s| s.time())
    }

    pub fn do_step(&mut self, tc: f64, h: f64) -> Res<()> {
        if !(tc.is_finite() && h.is_finite()) {
            return Err(Failure::error(format!("communication point {tc} and step {h} must be finite")));
        }
        if h <= 0.0 {
            return Err(Failure::error(format!("communicationStepSize must be positive, got {h}")));
        }
        let now = self.now();
        if (tc - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(Failure::error(format!("currentCommunicationPoint {tc} differs from the FMU's time {now}")));
        }
        let target = tc + h;
        if let Some(stop) = self.stop_time {
            if target > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(Failure::error(format!("step to {target} goes beyond stopTime {stop}")));
            }
        }
        let t0 = self.t0;
        let solver = self.solver.as_mut().ok_or_else(|| Failure::error("no solver (internal error)"))?;
        let result = solver.advance_to(target - t0).and_then(|()| {
            let o = solver.outputs();
            match check_outputs(&o) {
                Ok(()) => Ok(o),
                Err(f) => Err(Error::Diverged { step: o.steps, time: o.time, what: f.message }),
            }
        });
        match result {
            Ok(o) => {
                self.outputs = o;
                self.last_successful_time = target - t0;
                self.last_do_step_status = FMI2_OK;
                self.progress(&format!(
                    "t = {:.6} s: front_position = {:.6} m, froude_number = {:.4}, outflow_rate = {:.6e} m3/s, {} particles, {} steps",
                    target,
                    o.front_position,
                    o.froude_number,
                    o.outflow_rate * self.params.tube_width,
                    o.particles,
                    o.steps
                ));
                Ok(())
            }
            Err(e @ (Error::Diverged { .. } | Error::SolverFailed { .. })) => {
                self.state = MState::StepFailed;
                self.last_do_step_status = FMI2_DISCARD;
                Err(Failure {
                    status: FMI2_DISCARD,
                    message: format!("step from {tc} to {target} discarded: {e}; last successful time {}", t0 + self.last_successful_time),
                })
            }
            Err(e) => Err(Failure::error(e.to_string())),
        }
    }

    pub fn last_successful_time(&self) -> f64 {
        self.t0 + self.last_successful_time
    }

    pub fn last_do_step_status(&self) -> fmi2Status {
        self.last_do_step_status
    }

    pub fn get_fmu_state(&self) -> FmuState {
        FmuState {
            magic: STATE_MAGIC,
            snap: Snapshot {
                state: self.state,
                params: self.params.clone(),
                t0: self.t0,
                stop_time: self.stop_time,
                outputs: self.outputs,
                last_successful_time: self.last_successful_time,
                last_do_step_status: self.last_do_step_status,
                solver: self.solver.as_ref().map(|s| s.save_state()),
            },
        }
    }

    pub fn set_fmu_state(&mut self, s: &FmuState) -> Res<()> {
        let snap = &s.snap;
        if matches!(snap.state, MState::Fatal) {
            return Err(Failure::error("cannot restore a state saved in the fatal state"));
        }
        let solver = match &snap.solver {
            None => None,
            Some(bytes) => {
                let reuse = self.solver.is_some() && self.params.same_structure(&snap.params);
                let mut solver = match self.solver.take() {
                    Some(s) if reuse => s,
                    _ => Solver::new(snap.params.scene(), snap.params.method.clone())
                        .map_err(|e| Failure::error(format!("cannot rebuild the solver of the saved state: {e}")))?,
                };
                solver.restore_state(bytes).map_err(|e| Failure::error(e.to_string()))?;
                solver.set_valve_opening(snap.params.pipe.valve_opening).map_err(|e| Failure::error(e.to_string()))?;
                Some(solver)
            }
        };
        self.solver = solver;
        self.state = snap.state;
        self.params = snap.params.clone();
        self.t0 = snap.t0;
        self.stop_time = snap.stop_time;
        self.outputs = snap.outputs;
        self.last_successful_time = snap.last_successful_time;
        self.last_do_step_status = snap.last_do_step_status;
        self.progress(&format!("FMU state restored at t = {}", self.now()));
        Ok(())
    }

    pub fn update_fmu_state(&self, s: &mut FmuState) {
        *s = self.get_fmu_state();
    }
}

/// The core promises finite outputs; the adapter checks anyway (no NaN is handed out).
fn check_outputs(o: &Outputs) -> Res<()> {
    let fields = [
        ("outflow_rate", o.outflow_rate),
        ("front_position", o.front_position),
        ("front_speed", o.front_speed),
        ("froude_number", o.froude_number),
        ("froude_number_depth", o.froude_number_depth),
        ("cavity_depth", o.cavity_depth),
        ("liquid_volume", o.liquid_volume),
        ("closed_end_pressure", o.closed_end_pressure),
    ];
    for (name, x) in fields {
        if !x.is_finite() {
            return Err(Failure::error(format!("output {name} is not finite ({x}) at t = {}", o.time)));
        }
    }
    Ok(())
}

/// Call the master's logger with the message as data ("%s"), never as a format.
pub(crate) fn call_logger(
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance: &CString,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let category = CString::new(category).unwrap_or_default();
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the logger comes from the master's fmi2CallbackFunctions; all strings are valid
    // NUL-terminated C strings that outlive the call.
    unsafe { logger(env, instance.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), message.as_ptr()) }
}
