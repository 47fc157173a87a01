//! The 34 functions of FMI 2.0 (common and Co-Simulation) under their plain names. Each one
//! converts its C arguments, checks the state mask, and runs the instance method inside a
//! panic guard: nothing unwinds into the master, every failure is a status plus a logged
//! message. The prototype check (xtask test) compiles these signatures, via cbindgen, against
//! the standard's fmi2Functions.h.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::guid::GUID;
use super::instance::{allowed, call_logger, deserialize_state, serialize_state, Failure, FmuState, Instance, Res, Value};
use super::types::*;
use super::variables::Type;
use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// The instance behind a component pointer, if it is one of ours and alive.
unsafe fn instance<'a>(c: fmi2Component) -> Option<&'a mut Instance> {
    if c.is_null() {
        return None;
    }
    let i = &mut *(c as *mut Instance);
    i.is_valid().then_some(i)
}

/// State check, panic guard, status and logging around one call.
fn guard(c: fmi2Component, function: &str, mask: u32, body: impl FnOnce(&mut Instance) -> Res<()>) -> fmi2Status {
    let outer = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the master passes the pointer fmi2Instantiate returned (checked by magic).
        let Some(inst) = (unsafe { instance(c) }) else { return FMI2_ERROR };
        if let Err(f) = inst.allowed(function, mask) {
            return inst.fail(function, f);
        }
        let result = catch_unwind(AssertUnwindSafe(|| body(&mut *inst)));
        match result {
            Ok(Ok(())) => FMI2_OK,
            Ok(Err(f)) => inst.fail(function, f),
            Err(p) => inst.fail(function, Failure::error(format!("internal error (panic): {}", panic_message(&*p)))),
        }
    }));
    outer.unwrap_or(FMI2_ERROR)
}

/// A C array as a slice; NULL is allowed only when empty.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(Failure::error(format!("{what} is NULL but {n} elements were announced")))
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Res<&'a mut [T]> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(Failure::error(format!("{what} is NULL but {n} elements were announced")))
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

unsafe fn string(s: fmi2String, what: &str) -> Res<String> {
    if s.is_null() {
        return Err(Failure::error(format!("{what} is NULL")));
    }
    CStr::from_ptr(s).to_str().map(str::to_owned).map_err(|_| Failure::error(format!("{what} is not valid UTF-8")))
}

unsafe fn fmu_state<'a>(s: fmi2FMUstate) -> Res<&'a mut FmuState> {
    if s.is_null() {
        return Err(Failure::error("FMUstate is NULL"));
    }
    let st = &mut *(s as *mut FmuState);
    if st.is_valid() {
        Ok(st)
    } else {
        Err(Failure::error("FMUstate was not made by this FMU or was already freed"))
    }
}

// ---------------------------------------------------------------- inquiry, logging, lifetime

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const fmi2Char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const fmi2Char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    guard(c, "fmi2SetDebugLogging", allowed::SET_DEBUG_LOGGING, |i| {
        let cats = slice(categories, nCategories, "categories")?.iter().map(|&s| string(s, "a category")).collect::<Res<Vec<_>>>()?;
        i.set_debug_logging(loggingOn != FMI2_FALSE, &cats)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let _ = (fmuResourceLocation, visible);
    catch_unwind(|| {
        if functions.is_null() {
            return ptr::null_mut();
        }
        let f = &*functions;
        let name = if instanceName.is_null() { CString::default() } else { CStr::from_ptr(instanceName).to_owned() };
        let refuse = |message: &str| {
            call_logger(f.logger, f.component_environment, &name, FMI2_ERROR, "logStatusError", &format!("fmi2Instantiate: {message}"));
            ptr::null_mut()
        };
        if name.as_bytes().is_empty() {
            return refuse("instanceName must be a non-empty string");
        }
        if fmuType != FMI2_CO_SIMULATION {
            return refuse(&format!("fmuType {fmuType} is not supported: this FMU implements Co-Simulation (fmi2CoSimulation = 1) only"));
        }
        if fmuGUID.is_null() {
            return refuse("fmuGUID is NULL");
        }
        let guid = CStr::from_ptr(fmuGUID).to_string_lossy();
        if guid != GUID {
            return refuse(&format!(
                "fmuGUID {guid} does not match this binary's GUID {GUID}: the modelDescription.xml belongs to another build"
            ));
        }
        crate::ffi::pin_library();
        let inst = Box::new(Instance::new(name, f, loggingOn != FMI2_FALSE));
        inst.progress(&format!("instantiated (GUID {GUID})"));
        Box::into_raw(inst) as fmi2Component
    })
    .unwrap_or(ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_unwind(|| {
        if let Some(i) = instance(c) {
            i.invalidate();
            drop(Box::from_raw(c as *mut Instance));
        }
    });
}

// ---------------------------------------------------------------- initialisation and end

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    guard(c, "fmi2SetupExperiment", allowed::SETUP_EXPERIMENT, |i| {
        i.setup_experiment(
            (toleranceDefined != FMI2_FALSE).then_some(tolerance),
            startTime,
            (stopTimeDefined != FMI2_FALSE).then_some(stopTime),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2EnterInitializationMode", allowed::ENTER_INIT, |i| i.enter_initialization_mode())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2ExitInitializationMode", allowed::EXIT_INIT, |i| i.exit_initialization_mode())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2Terminate", allowed::TERMINATE, |i| i.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2Reset", allowed::RESET, |i| i.reset())
}

// ---------------------------------------------------------------- get and set

unsafe fn get_values<T>(
    i: &mut Instance,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    ty: Type,
    convert: impl Fn(Value) -> T,
) -> Res<()> {
    let vrs = slice(vr, nvr, "vr")?;
    let out = slice_mut(value, nvr, "value")?;
    for (k, &r) in vrs.iter().enumerate() {
        out[k] = convert(i.get(r, ty)?);
    }
    Ok(())
}

unsafe fn set_values<T: Copy>(
    i: &mut Instance,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    convert: impl Fn(T) -> Value,
) -> Res<()> {
    let vrs = slice(vr, nvr, "vr")?;
    let vals = slice(value, nvr, "value")?;
    for (&r, &v) in vrs.iter().zip(vals) {
        i.set(r, convert(v))?;
    }
    Ok(())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status {
    guard(c, "fmi2GetReal", allowed::GET, |i| {
        get_values(i, vr, nvr, value, Type::Real, |v| match v {
            Value::Real(x) => x,
            _ => 0.0,
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    guard(c, "fmi2GetInteger", allowed::GET, |i| {
        get_values(i, vr, nvr, value, Type::Integer, |v| match v {
            Value::Integer(n) => n,
            _ => 0,
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    guard(c, "fmi2GetBoolean", allowed::GET, |i| {
        get_values(i, vr, nvr, value, Type::Boolean, |v| match v {
            Value::Boolean(true) => FMI2_TRUE,
            _ => FMI2_FALSE,
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status {
    guard(c, "fmi2GetString", allowed::GET, |_| {
        let vrs = slice(vr, nvr, "vr")?;
        slice_mut(value, nvr, "value")?;
        match vrs.first() {
            None => Ok(()),
            Some(r) => Err(Failure::error(format!("no String variable has value reference {r}"))),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status {
    guard(c, "fmi2SetReal", allowed::SET, |i| set_values(i, vr, nvr, value, Value::Real))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    guard(c, "fmi2SetInteger", allowed::SET, |i| set_values(i, vr, nvr, value, Value::Integer))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    guard(c, "fmi2SetBoolean", allowed::SET, |i| set_values(i, vr, nvr, value, |b| Value::Boolean(b != FMI2_FALSE)))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    guard(c, "fmi2SetString", allowed::SET, |_| {
        let vrs = slice(vr, nvr, "vr")?;
        slice(value, nvr, "value")?;
        match vrs.first() {
            None => Ok(()),
            Some(r) => Err(Failure::error(format!("no String variable has value reference {r}"))),
        }
    })
}

// ---------------------------------------------------------------- FMU state

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guard(c, "fmi2GetFMUstate", allowed::FMU_STATE, |i| {
        if FMUstate.is_null() {
            return Err(Failure::error("FMUstate is NULL"));
        }
        if (*FMUstate).is_null() {
            *FMUstate = Box::into_raw(Box::new(i.get_fmu_state())) as fmi2FMUstate;
        } else {
            i.update_fmu_state(fmu_state(*FMUstate)?);
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    guard(c, "fmi2SetFMUstate", allowed::FMU_STATE, |i| i.set_fmu_state(fmu_state(FMUstate)?))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guard(c, "fmi2FreeFMUstate", allowed::FMU_STATE, |_| {
        if FMUstate.is_null() || (*FMUstate).is_null() {
            return Ok(());
        }
        fmu_state(*FMUstate)?;
        drop(Box::from_raw(*FMUstate as *mut FmuState));
        *FMUstate = ptr::null_mut();
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    guard(c, "fmi2SerializedFMUstateSize", allowed::FMU_STATE, |_| {
        if size.is_null() {
            return Err(Failure::error("size is NULL"));
        }
        *size = serialize_state(fmu_state(FMUstate)?)?.len();
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    guard(c, "fmi2SerializeFMUstate", allowed::FMU_STATE, |_| {
        let bytes = serialize_state(fmu_state(FMUstate)?)?;
        if size < bytes.len() {
            return Err(Failure::error(format!(
                "buffer of {size} bytes is too small for the {} bytes fmi2SerializedFMUstateSize reports",
                bytes.len()
            )));
        }
        let out = slice_mut(serializedState, bytes.len(), "serializedState")?;
        for (o, b) in out.iter_mut().zip(&bytes) {
            *o = *b as fmi2Byte;
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    guard(c, "fmi2DeSerializeFMUstate", allowed::FMU_STATE, |_| {
        if FMUstate.is_null() {
            return Err(Failure::error("FMUstate is NULL"));
        }
        let bytes = slice(serializedState as *const u8, size, "serializedState")?;
        let parsed = deserialize_state(bytes)?;
        if (*FMUstate).is_null() {
            *FMUstate = Box::into_raw(Box::new(parsed)) as fmi2FMUstate;
        } else {
            *fmu_state(*FMUstate)? = parsed;
        }
        Ok(())
    })
}

// ---------------------------------------------------------------- capabilities not offered

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown);
    guard(c, "fmi2GetDirectionalDerivative", allowed::DIRECTIONAL_DERIVATIVE, |_| {
        Err(Failure::error("directional derivatives are not provided (providesDirectionalDerivative = false)"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    guard(c, "fmi2SetRealInputDerivatives", allowed::SET_INPUT_DERIVATIVES, |_| {
        Err(Failure::error("input derivatives are not used (canInterpolateInputs = false)"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    guard(c, "fmi2GetRealOutputDerivatives", allowed::GET_OUTPUT_DERIVATIVES, |_| {
        Err(Failure::error("output derivatives are not provided (maxOutputDerivativeOrder = 0)"))
    })
}

// ---------------------------------------------------------------- stepping and status

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    let _ = noSetFMUStatePriorToCurrentPoint;
    guard(c, "fmi2DoStep", allowed::DO_STEP, |i| i.do_step(currentCommunicationPoint, communicationStepSize))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // fmi2DoStep never returns fmi2Pending, so there is never a step to cancel: the mask
    // refuses every call with "illegal call sequence".
    guard(c, "fmi2CancelStep", allowed::CANCEL_STEP, |_| Ok(()))
}

fn check_kind(s: fmi2StatusKind) -> Res<()> {
    if (FMI2_DO_STEP_STATUS..=FMI2_TERMINATED).contains(&s) {
        Ok(())
    } else {
        Err(Failure::error(format!("{s} is not an fmi2StatusKind (0 to 3)")))
    }
}

fn discard(what: &str) -> Failure {
    Failure { status: FMI2_DISCARD, message: format!("{what} is not available from this FMU") }
}

unsafe fn out<'a, T>(p: *mut T) -> Res<&'a mut T> {
    p.as_mut().ok_or_else(|| Failure::error("value is NULL"))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    guard(c, "fmi2GetStatus", allowed::GET_STATUS, |i| {
        check_kind(s)?;
        let v = out(value)?;
        match s {
            FMI2_DO_STEP_STATUS => {
                *v = i.last_do_step_status();
                Ok(())
            }
            _ => Err(discard("this fmi2Status status kind")),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    guard(c, "fmi2GetRealStatus", allowed::GET_STATUS, |i| {
        check_kind(s)?;
        let v = out(value)?;
        match s {
            FMI2_LAST_SUCCESSFUL_TIME => {
                *v = i.last_successful_time();
                Ok(())
            }
            _ => Err(discard("this fmi2Real status kind")),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    guard(c, "fmi2GetIntegerStatus", allowed::GET_STATUS, |_| {
        check_kind(s)?;
        out(value)?;
        Err(discard("an fmi2Integer status"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    guard(c, "fmi2GetBooleanStatus", allowed::GET_STATUS, |_| {
        check_kind(s)?;
        let v = out(value)?;
        match s {
            FMI2_TERMINATED => {
                // the FMU never asks the master to end the simulation
                *v = FMI2_FALSE;
                Ok(())
            }
            _ => Err(discard("this fmi2Boolean status kind")),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    guard(c, "fmi2GetStringStatus", allowed::GET_STATUS, |_| {
        check_kind(s)?;
        let v = out(value)?;
        *v = c"".as_ptr();
        Err(discard("an fmi2String status (no asynchronous step is ever pending)"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffi::fmi2::instance::MState;

    fn instance() -> fmi2Component {
        let functions = fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: ptr::null_mut(),
        };
        let guid = CString::new(GUID).unwrap();
        let c = unsafe { fmi2Instantiate(c"t".as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), ptr::null(), &functions, 0, 0) };
        assert!(!c.is_null());
        c
    }

    #[test]
    fn a_panic_inside_a_call_is_an_error_status_and_the_error_state() {
        let c = instance();
        let status = guard(c, "fmi2Test", allowed::ANY_BUT_FATAL, |_| panic!("boom"));
        assert_eq!(status, FMI2_ERROR);
        assert_eq!(unsafe { &*(c as *mut Instance) }.state, MState::Error);
        assert_eq!(unsafe { fmi2Reset(c) }, FMI2_OK);
        unsafe { fmi2FreeInstance(c) };
    }
}
