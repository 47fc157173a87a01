//! The C API in process: names, statuses, messages, NULL handling, state round trip.
//! (examples/c and examples/cpp exercise the same through the generated header.)

use pipe_isph::ffi::capi::*;
use pipe_isph::ffi::fmi2::variables::{self as vars, Causality};
use std::ffi::{CStr, CString};
use std::ptr;

fn text(p: *const std::ffi::c_char) -> String {
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

#[test]
fn every_parameter_name_reads_its_start_value() {
    let cfg = pipe_isph_config_new();
    for v in vars::VARIABLES.iter().filter(|v| v.causality != Causality::Output) {
        let name = CString::new(v.name).unwrap();
        let mut x = f64::NAN;
        assert_eq!(unsafe { pipe_isph_config_get(cfg, name.as_ptr(), &mut x) }, PipeIsphStatus::Ok, "{}", v.name);
        assert_eq!(Some(x), v.start, "{}", v.name);
        assert_eq!(unsafe { pipe_isph_config_set(cfg, name.as_ptr(), x) }, PipeIsphStatus::Ok, "{}", v.name);
    }
    unsafe { pipe_isph_config_free(cfg) };
}

#[test]
fn invalid_values_give_a_status_and_a_message() {
    let cfg = pipe_isph_config_new();
    let cases: &[(&std::ffi::CStr, f64)] = &[
        (c"tube_length", -1.0),
        (c"tube_height", f64::NAN),
        (c"inclination", 91.0),
        (c"particles_per_height", 0.0),
        (c"shifting", 0.5),
        (c"valve_opening", 1.01),
        (c"cfl", 0.0),
        (c"tube_width", 1e-300),
        (c"gravity", 1e300),
    ];
    for (name, value) in cases {
        assert_eq!(unsafe { pipe_isph_config_set(cfg, name.as_ptr(), *value) }, PipeIsphStatus::InvalidConfig);
        let msg = text(unsafe { pipe_isph_config_last_error(cfg) });
        assert!(msg.contains(name.to_str().unwrap()), "{msg}");
    }
    assert_eq!(unsafe { pipe_isph_config_set(cfg, c"bogus".as_ptr(), 1.0) }, PipeIsphStatus::InvalidArgument);
    assert_eq!(unsafe { pipe_isph_config_set(cfg, ptr::null(), 1.0) }, PipeIsphStatus::InvalidArgument);
    // the particle budget is checked before anything is allocated
    assert_eq!(unsafe { pipe_isph_config_set(cfg, c"particles_per_height".as_ptr(), 1e6) }, PipeIsphStatus::Ok);
    assert!(unsafe { pipe_isph_new(cfg) }.is_null());
    assert!(text(unsafe { pipe_isph_config_last_error(cfg) }).contains("particles"));
    unsafe { pipe_isph_config_free(cfg) };
}

#[test]
fn null_handles_are_refused() {
    unsafe {
        assert_eq!(pipe_isph_advance_to(ptr::null_mut(), 1.0), PipeIsphStatus::InvalidArgument);
        assert_eq!(pipe_isph_outputs(ptr::null_mut(), ptr::null_mut()), PipeIsphStatus::InvalidArgument);
        assert_eq!(pipe_isph_particle_count(ptr::null()), 0);
        assert!(pipe_isph_new(ptr::null_mut()).is_null());
        pipe_isph_free(ptr::null_mut());
        pipe_isph_config_free(ptr::null_mut());
    }
}

#[test]
fn advance_outputs_and_state_round_trip() {
    unsafe {
        let cfg = pipe_isph_config_new();
        assert_eq!(pipe_isph_config_set(cfg, c"particles_per_height".as_ptr(), 8.0), PipeIsphStatus::Ok);
        let sim = pipe_isph_new(cfg);
        pipe_isph_config_free(cfg);
        assert!(!sim.is_null());
        assert_eq!(pipe_isph_advance_to(sim, 0.05), PipeIsphStatus::Ok);
        let mut size = 0;
        assert_eq!(pipe_isph_save_state(sim, ptr::null_mut(), 0, &mut size), PipeIsphStatus::Ok);
        let mut buf = vec![0u8; size];
        assert_eq!(pipe_isph_save_state(sim, buf.as_mut_ptr(), size - 1, &mut size), PipeIsphStatus::InvalidArgument);
        assert_eq!(pipe_isph_save_state(sim, buf.as_mut_ptr(), size, &mut size), PipeIsphStatus::Ok);
        let mut a = PipeIsphOutputs::default();
        let mut b = PipeIsphOutputs::default();
        assert_eq!(pipe_isph_advance_to(sim, 0.1), PipeIsphStatus::Ok);
        assert_eq!(pipe_isph_outputs(sim, &mut a), PipeIsphStatus::Ok);
        assert_eq!(a.time, 0.1);
        assert_eq!(pipe_isph_restore_state(sim, buf.as_ptr(), buf.len()), PipeIsphStatus::Ok);
        assert_eq!(pipe_isph_advance_to(sim, 0.1), PipeIsphStatus::Ok);
        assert_eq!(pipe_isph_outputs(sim, &mut b), PipeIsphStatus::Ok);
        assert_eq!(a, b);
        assert_eq!(pipe_isph_restore_state(sim, b"junk".as_ptr(), 4), PipeIsphStatus::BadState);
        assert!(!text(pipe_isph_last_error(sim)).is_empty());
        let n = pipe_isph_particle_count(sim);
        let mut x = vec![0.0; n];
        let mut count = 99;
        assert_eq!(
            pipe_isph_particles(
                sim,
                x.as_mut_ptr(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                n,
                &mut count
            ),
            PipeIsphStatus::Ok
        );
        assert_eq!(count, n);
        pipe_isph_free(sim);
    }
}
