//! The FMI 2.0 adapter, in process, through the exported functions themselves: the variable
//! table against the core's defaults, the state machine, logging as data, enums checked,
//! FMU state versioning. (The pytest suite drives the packed FMU through fmpy.)

use pipe_isph::ffi::fmi2::exports::*;
use pipe_isph::ffi::fmi2::types::*;
use pipe_isph::ffi::fmi2::variables::{self as vars, vr, Causality, Type};
use pipe_isph::ffi::fmi2::GUID;
use pipe_isph::{Method, PipeConfig};
use std::ffi::{c_void, CStr, CString};
use std::ptr;
use std::sync::Mutex;

/// Messages received by the logger, per environment (each test passes its own).
struct Log {
    messages: Mutex<Vec<(fmi2Status, String, String)>>,
}

/// The logger, as the FMU calls it: format "%s" and one string argument. (Stable Rust cannot
/// define a C-variadic function; on x86-64 and aarch64 Linux a call with one variadic pointer
/// argument passes it where this fixed sixth parameter is read.)
unsafe extern "C" fn logger_fixed(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
    text: fmi2String,
) {
    let log = &*(env as *const Log);
    let format = CStr::from_ptr(message).to_str().unwrap();
    assert_eq!(format, "%s", "messages must be passed as data");
    log.messages.lock().unwrap().push((
        status,
        CStr::from_ptr(category).to_string_lossy().into_owned(),
        CStr::from_ptr(text).to_string_lossy().into_owned(),
    ));
}

struct Fmu {
    c: fmi2Component,
    log: Box<Log>,
    _functions: Box<fmi2CallbackFunctions>,
}

impl Fmu {
    fn new() -> Fmu {
        Self::try_new(GUID, FMI2_CO_SIMULATION).0.expect("instantiate")
    }

    fn try_new(guid: &str, kind: fmi2Type) -> (Option<Fmu>, Vec<String>) {
        let log = Box::new(Log { messages: Mutex::new(vec![]) });
        let functions = Box::new(fmi2CallbackFunctions {
            // SAFETY: see logger_fixed
            logger: Some(unsafe {
                std::mem::transmute::<
                    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, fmi2String),
                    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
                >(logger_fixed)
            }),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*log as *const Log as *mut c_void,
        });
        let guid = CString::new(guid).unwrap();
        let c = unsafe { fmi2Instantiate(c"test".as_ptr(), kind, guid.as_ptr(), c"".as_ptr(), &*functions, FMI2_FALSE, FMI2_FALSE) };
        let errors = log.messages.lock().unwrap().iter().map(|m| m.2.clone()).collect();
        if c.is_null() {
            (None, errors)
        } else {
            (Some(Fmu { c, log, _functions: functions }), errors)
        }
    }

    fn errors(&self) -> Vec<String> {
        self.log.messages.lock().unwrap().iter().filter(|m| m.0 >= FMI2_ERROR).map(|m| m.2.clone()).collect()
    }

    fn init(&self, ppd: i32) {
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0), FMI2_OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), FMI2_OK);
            assert_eq!(fmi2SetInteger(self.c, &vr::PARTICLES_PER_HEIGHT, 1, &ppd), FMI2_OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), FMI2_OK, "{:?}", self.errors());
        }
    }

    fn real(&self, r: u32) -> (fmi2Status, f64) {
        let mut x = f64::NAN;
        let s = unsafe { fmi2GetReal(self.c, &r, 1, &mut x) };
        (s, x)
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) }
    }
}

#[test]
fn type_aliases_are_the_standards_c_types() {
    // fmi2TypesPlatform.h: double, int, int (Boolean), unsigned int, char, const char*
    let _: fmi2Real = 0f64;
    let _: fmi2Integer = 0i32;
    let _: fmi2Boolean = 0i32;
    let _: fmi2ValueReference = 0u32;
    let _: fmi2Byte = 0 as std::ffi::c_char;
    let _: fmi2String = ptr::null::<std::ffi::c_char>();
    assert_eq!(std::mem::size_of::<fmi2CallbackFunctions>(), 5 * std::mem::size_of::<usize>());
}

#[test]
fn table_starts_are_the_core_defaults() {
    let p = PipeConfig::default();
    let m = Method::default();
    let start = |name: &str| vars::by_name(name).unwrap().start.unwrap();
    assert_eq!(start("tube_length"), p.length);
    assert_eq!(start("tube_height"), p.height);
    assert_eq!(start("inclination"), p.inclination_deg);
    assert_eq!(start("particles_per_height"), p.particles_per_height as f64);
    assert_eq!(start("density"), p.density);
    assert_eq!(start("gravity"), p.gravity);
    assert_eq!(start("valve_opening"), p.valve_opening);
    assert_eq!(start("shifting"), m.shifting as i32 as f64);
    assert_eq!(start("cfl"), m.cfl);
    assert_eq!(start("solver_tolerance"), m.solver_tolerance);
    assert_eq!(start("threads"), m.threads as f64);
    let scheme = if m.scheme == pipe_isph::Scheme::Paper { vars::SCHEME_PAPER } else { vars::SCHEME_CORRECTED };
    assert_eq!(start("scheme"), scheme as f64);
}

#[test]
fn value_references_and_names_are_unique() {
    let mut vrs: Vec<_> = vars::VARIABLES.iter().map(|v| v.vr).collect();
    let mut names: Vec<_> = vars::VARIABLES.iter().map(|v| v.name).collect();
    vrs.sort();
    vrs.dedup();
    names.sort();
    names.dedup();
    assert_eq!(vrs.len(), vars::VARIABLES.len());
    assert_eq!(names.len(), vars::VARIABLES.len());
}

#[test]
fn every_variable_reads_back_in_initialization_mode() {
    let f = Fmu::new();
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), FMI2_OK);
        for v in vars::VARIABLES {
            let (status, value) = match v.ty {
                Type::Real => {
                    let mut x = f64::NAN;
                    (fmi2GetReal(f.c, &v.vr, 1, &mut x), x)
                }
                Type::Integer => {
                    let mut n = -7;
                    (fmi2GetInteger(f.c, &v.vr, 1, &mut n), n as f64)
                }
                Type::Boolean => {
                    let mut b = -7;
                    (fmi2GetBoolean(f.c, &v.vr, 1, &mut b), b as f64)
                }
            };
            assert_eq!(status, FMI2_OK, "{}: {:?}", v.name, f.errors());
            assert!(value.is_finite(), "{}", v.name);
            if v.causality != Causality::Output {
                assert_eq!(Some(value), v.start, "{}", v.name);
            }
        }
    }
}

#[test]
fn foreign_guid_and_model_exchange_are_refused_with_a_message() {
    let (f, errors) = Fmu::try_new("{not-this-one}", FMI2_CO_SIMULATION);
    assert!(f.is_none());
    assert!(errors[0].contains("GUID"), "{errors:?}");
    let (f, errors) = Fmu::try_new(GUID, FMI2_MODEL_EXCHANGE);
    assert!(f.is_none() && !errors.is_empty());
    let (f, errors) = Fmu::try_new(GUID, 42);
    assert!(f.is_none() && errors[0].contains("42"));
    assert!(unsafe { fmi2Instantiate(c"x".as_ptr(), 1, c"".as_ptr(), c"".as_ptr(), ptr::null(), 0, 0) }.is_null());
}

#[test]
fn null_component_is_an_error_not_a_crash() {
    unsafe {
        assert_eq!(fmi2DoStep(ptr::null_mut(), 0.0, 0.1, FMI2_TRUE), FMI2_ERROR);
        assert_eq!(fmi2Reset(ptr::null_mut()), FMI2_ERROR);
        fmi2FreeInstance(ptr::null_mut());
    }
}

#[test]
fn illegal_call_sequences_are_refused_and_logged() {
    let f = Fmu::new();
    unsafe {
        assert_eq!(fmi2ExitInitializationMode(f.c), FMI2_ERROR);
        assert!(f.errors().last().unwrap().contains("illegal call sequence"));
        // the error state allows only reset, free and getters
        assert_eq!(fmi2EnterInitializationMode(f.c), FMI2_ERROR);
        assert_eq!(fmi2Reset(f.c), FMI2_OK);
        f.init(8);
        assert_eq!(fmi2DoStep(f.c, 0.0, 0.01, FMI2_TRUE), FMI2_OK);
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), FMI2_ERROR);
        assert_eq!(fmi2Reset(f.c), FMI2_OK);
        f.init(8);
        assert_eq!(fmi2CancelStep(f.c), FMI2_ERROR, "there is never a step in progress");
    }
}

#[test]
fn do_step_lands_exactly_on_the_communication_point() {
    let f = Fmu::new();
    f.init(8);
    let mut t = 0.0;
    for h in [0.013, 0.002, 0.0301, 1e-5] {
        assert_eq!(unsafe { fmi2DoStep(f.c, t, h, FMI2_TRUE) }, FMI2_OK, "{:?}", f.errors());
        t += h;
        let mut last = 0.0;
        unsafe { fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut last) };
        assert_eq!(last, t);
    }
    // a communication point other than the FMU's time is refused
    assert_eq!(unsafe { fmi2DoStep(f.c, t + 0.5, 0.01, FMI2_TRUE) }, FMI2_ERROR);
}

#[test]
fn status_kinds_are_checked() {
    let f = Fmu::new();
    f.init(8);
    unsafe {
        assert_eq!(fmi2DoStep(f.c, 0.0, 0.01, FMI2_TRUE), FMI2_OK);
        let mut b = 7;
        assert_eq!(fmi2GetBooleanStatus(f.c, FMI2_TERMINATED, &mut b), FMI2_OK);
        assert_eq!(b, FMI2_FALSE);
        let mut n = 0;
        assert_eq!(fmi2GetIntegerStatus(f.c, FMI2_DO_STEP_STATUS, &mut n), FMI2_DISCARD);
        let mut x = 0.0;
        assert_eq!(fmi2GetRealStatus(f.c, 17, &mut x), FMI2_ERROR);
    }
}

#[test]
fn parameters_are_checked_on_set_and_fixed_after_initialisation() {
    let f = Fmu::new();
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), FMI2_OK);
        assert_eq!(fmi2SetReal(f.c, &vr::TUBE_HEIGHT, 1, &f64::NAN), FMI2_ERROR);
        assert!(f.errors().last().unwrap().contains("tube_height"));
        assert_eq!(fmi2Reset(f.c), FMI2_OK);
        // a Real set on an Integer variable, an output, an unknown reference
        assert_eq!(fmi2SetReal(f.c, &vr::PARTICLES_PER_HEIGHT, 1, &10.0), FMI2_ERROR);
        assert_eq!(fmi2Reset(f.c), FMI2_OK);
        assert_eq!(fmi2SetReal(f.c, &vr::FRONT_POSITION, 1, &1.0), FMI2_ERROR);
        assert_eq!(fmi2Reset(f.c), FMI2_OK);
        assert_eq!(fmi2SetReal(f.c, &777, 1, &1.0), FMI2_ERROR);
        assert_eq!(fmi2Reset(f.c), FMI2_OK);
        f.init(8);
        assert_eq!(fmi2SetReal(f.c, &vr::VALVE_OPENING, 1, &0.5), FMI2_OK, "the input is settable");
        assert_eq!(f.real(vr::VALVE_OPENING), (FMI2_OK, 0.5));
        assert_eq!(fmi2SetReal(f.c, &vr::TUBE_LENGTH, 1, &2.0), FMI2_ERROR, "a fixed parameter is not");
    }
}

#[test]
fn tube_width_scales_flows() {
    let a = Fmu::new();
    let b = Fmu::new();
    a.init(8);
    unsafe {
        assert_eq!(fmi2SetupExperiment(b.c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(b.c), FMI2_OK);
        assert_eq!(fmi2SetInteger(b.c, &vr::PARTICLES_PER_HEIGHT, 1, &8), FMI2_OK);
        assert_eq!(fmi2SetReal(b.c, &vr::TUBE_WIDTH, 1, &3.0), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(b.c), FMI2_OK);
        assert_eq!(fmi2DoStep(a.c, 0.0, 0.05, FMI2_TRUE), FMI2_OK);
        assert_eq!(fmi2DoStep(b.c, 0.0, 0.05, FMI2_TRUE), FMI2_OK);
    }
    for r in [vr::OUTFLOW_RATE, vr::LIQUID_VOLUME] {
        assert_eq!(b.real(r).1, 3.0 * a.real(r).1);
    }
    assert_eq!(a.real(vr::FRONT_POSITION), b.real(vr::FRONT_POSITION));
}

#[test]
fn serialized_states_are_versioned_and_foreign_bytes_refused() {
    let f = Fmu::new();
    f.init(8);
    unsafe {
        assert_eq!(fmi2DoStep(f.c, 0.0, 0.02, FMI2_TRUE), FMI2_OK);
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(f.c, &mut s), FMI2_OK);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(f.c, s, &mut size), FMI2_OK);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr(), size), FMI2_OK);
        assert_eq!(&bytes[..8].iter().map(|&b| b as u8).collect::<Vec<_>>(), b"PISPHFMU");
        // too small a buffer
        assert_eq!(fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr(), size - 1), FMI2_ERROR);
        assert_eq!(fmi2Reset(f.c), FMI2_OK);
        // another format version
        let mut other = bytes.clone();
        other[8] = 99;
        let mut t: fmi2FMUstate = ptr::null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(f.c, other.as_ptr(), other.len(), &mut t), FMI2_ERROR);
        assert!(f.errors().last().unwrap().contains("version"));
        assert!(t.is_null());
        assert_eq!(fmi2Reset(f.c), FMI2_OK);
        // the genuine bytes restore, into the instantiated state
        assert_eq!(fmi2DeSerializeFMUstate(f.c, bytes.as_ptr(), bytes.len(), &mut t), FMI2_OK);
        assert_eq!(fmi2SetFMUstate(f.c, t), FMI2_OK, "{:?}", f.errors());
        let mut last = 0.0;
        assert_eq!(fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut last), FMI2_OK);
        assert_eq!(last, 0.02);
        assert_eq!(fmi2DoStep(f.c, 0.02, 0.02, FMI2_TRUE), FMI2_OK);
        for st in [&mut s, &mut t] {
            assert_eq!(fmi2FreeFMUstate(f.c, st), FMI2_OK);
            assert!(st.is_null());
        }
        // a pointer that is not a state of ours
        let mut junk = [0u64; 8];
        assert_eq!(fmi2SetFMUstate(f.c, junk.as_mut_ptr() as fmi2FMUstate), FMI2_ERROR);
    }
}

#[test]
fn debug_logging_honours_categories() {
    let f = Fmu::new();
    let progress = |f: &Fmu| f.log.messages.lock().unwrap().iter().filter(|m| m.1 == "logProgress").count();
    unsafe {
        let cats = [c"logProgress".as_ptr()];
        assert_eq!(fmi2SetDebugLogging(f.c, FMI2_TRUE, 1, cats.as_ptr()), FMI2_OK);
        f.init(8);
        assert_eq!(fmi2DoStep(f.c, 0.0, 0.01, FMI2_TRUE), FMI2_OK);
        let n = progress(&f);
        assert!(n > 0);
        assert_eq!(fmi2SetDebugLogging(f.c, FMI2_FALSE, 0, ptr::null()), FMI2_OK);
        assert_eq!(fmi2DoStep(f.c, 0.01, 0.01, FMI2_TRUE), FMI2_OK);
        assert_eq!(progress(&f), n);
        // with everything off, even errors are silent, but still returned
        assert_eq!(fmi2DoStep(f.c, 5.0, 0.01, FMI2_TRUE), FMI2_ERROR);
        assert!(f.errors().is_empty());
    }
}

#[test]
fn strings_are_not_variables_here() {
    let f = Fmu::new();
    f.init(8);
    let mut s: fmi2String = ptr::null();
    unsafe {
        assert_eq!(fmi2GetString(f.c, ptr::null(), 0, ptr::null_mut()), FMI2_OK);
        assert_eq!(fmi2GetString(f.c, &vr::TUBE_LENGTH, 1, &mut s), FMI2_ERROR);
    }
}

#[test]
fn version_and_platform() {
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(), "default");
    }
}
